//! The error per axis: for every measured row, how far the tip landed from the target along x,
//! y and z (actual − target), as three bars; the legend gives each axis's RMS. The paper says
//! the deviations are "particularly along the vertical (z) axis": this figure shows whether.

use std::format;
use std::string::String;
use std::vec::Vec;

use plotters::prelude::{Color, PathElement, Rectangle};

use super::{
    Figure, FigureError, FigureKind, Record, Swatch, chart, fixed, label_style, legend, padded,
    palette, svg, tick_style,
};
use crate::lab::data::Experiment;
use crate::lab::stats::{axis_rms, summarize};
use crate::metrics::ReachClasses;

/// Each bar's width, in rows (three side by side per row).
const BAR: f64 = 0.26;

/// The deviation per axis as SVG: per measured row three bars (x, y, z; an SVG `<rect>` each, in
/// [`palette::AXES`]), the zero line, and the RMS of each axis in the legend.
///
/// # Errors
/// [`FigureError::Nothing`] when no row is measured, or plotters' failure.
pub fn axes(experiment: &Experiment, classes: &ReachClasses) -> Result<Figure, FigureError> {
    let (rows, _) = summarize(experiment, classes, 0.0);
    if rows.is_empty() {
        return Err(FigureError::Nothing {
            kind: FigureKind::Axes,
            measured: true,
        });
    }
    let deviations: Vec<[f64; 3]> = rows.iter().map(|r| r.deviation_cm()).collect();
    let (y0, y1) = padded(deviations.iter().flatten().copied().chain([0.0]), 0.06, 1.0);
    let n = rows.len();
    let (x0, x1) = (0.4, n as f64 + 0.6);
    let nos: Vec<u64> = rows.iter().map(|r| r.no).collect();
    let rms = axis_rms(&rows);
    let entries: Vec<(Option<Swatch>, String)> = ["x", "y", "z"]
        .iter()
        .enumerate()
        .map(|(k, axis)| {
            (
                Some(Swatch::Square(palette::AXES[k])),
                format!("{axis}: RMS {} cm", fixed(rms[k], 2)),
            )
        })
        .collect();
    // A row number under each group, when the row count leaves room for them.
    let label = |v: &f64| {
        let i = v.round();
        if (v - i).abs() < 1e-9 && i >= 1.0 && i <= n as f64 {
            format!("{}", nos[i as usize - 1])
        } else {
            String::new()
        }
    };

    let mut record = Record::default();
    let svg = svg(|root| {
        let mut chart = chart(
            root,
            "Deviation along each axis per row (actual - target)",
            x0..x1,
            y0..y1,
        )?;
        chart
            .configure_mesh()
            .x_desc("row (no)")
            .y_desc("actual - target (cm)")
            .x_labels(n.min(25))
            .x_label_formatter(&label)
            .disable_x_mesh()
            .axis_desc_style(label_style())
            .label_style(tick_style())
            .draw()?;
        record.plot(
            &chart,
            &(x0..x1),
            &(y0..y1),
            [("row", ""), ("deviation", "cm")],
        );
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            for (i, d) in deviations.iter().enumerate() {
                let left = (i + 1) as f64 + (k as f64 - 1.5) * BAR;
                let text = format!("row {}: {axis} {} cm", nos[i], fixed(d[k], 2));
                record.bar(&chart, nos[i], (left, 0.0), (left + BAR, d[k]), text);
            }
        }
        chart.draw_series([PathElement::new(
            [(x0, 0.0), (x1, 0.0)],
            plotters::prelude::BLACK.mix(0.6).stroke_width(1),
        )])?;
        for (k, color) in palette::AXES.iter().enumerate() {
            chart.draw_series(deviations.iter().enumerate().map(|(i, d)| {
                let left = (i + 1) as f64 + (k as f64 - 1.5) * BAR;
                Rectangle::new([(left, 0.0), (left + BAR, d[k])], color.filled())
            }))?;
        }
        legend(root, &entries)
    })?;
    record.finish(svg)
}
