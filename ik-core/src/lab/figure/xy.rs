//! The paper's Figure 2: targets and measured tips in the XY plane (seen from above), an arrow
//! from each target to where the tip went.

use std::format;

use plotters::prelude::Color;

use super::{
    Arrow, Figure, FigureError, FigureKind, Record, Swatch, chart, dot, fixed, label_style, legend,
    padded, palette, place, svg, tick_style,
};
use crate::lab::data::Experiment;

/// The plot's width over its height (px), for one centimetre to be as long along x as along y.
const ASPECT: f64 = 590.0 / 470.0;

/// Figure 2 as SVG: every row's target, and for a measured row its actual position and an arrow
/// from the one to the other (a `<line>`, with a head where it is long enough to carry one).
///
/// # Errors
/// [`FigureError::Nothing`] for an experiment without rows, or plotters' failure.
pub fn xy(experiment: &Experiment) -> Result<Figure, FigureError> {
    let rows = &experiment.rows;
    if rows.is_empty() {
        return Err(FigureError::Nothing {
            kind: FigureKind::Xy,
            measured: false,
        });
    }
    let points = || {
        rows.iter()
            .flat_map(|m| core::iter::once(m.target_cm).chain(m.actual_cm))
    };
    // One scale for both axes: the longer span sets it, the other axis is widened around its
    // middle.
    let (x0, x1) = padded(points().map(|p| f64::from(p[0])), 0.08, 2.0);
    let (y0, y1) = padded(points().map(|p| f64::from(p[1])), 0.08, 2.0);
    let span_y = (y1 - y0).max((x1 - x0) / ASPECT);
    let span_x = span_y * ASPECT;
    let (mx, my) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let (x0, x1) = (mx - span_x / 2.0, mx + span_x / 2.0);
    let (y0, y1) = (my - span_y / 2.0, my + span_y / 2.0);
    let measured = rows.iter().filter(|m| m.actual_cm.is_some()).count();

    let mut record = Record::default();
    let svg = svg(|root| {
        let mut chart = chart(
            root,
            "Target and actual tip positions in the XY plane (Fig. 2)",
            x0..x1,
            y0..y1,
        )?;
        record.plot(&chart, &(x0..x1), &(y0..y1), [("x", "cm"), ("y", "cm")]);
        for m in rows {
            let t = m.target_cm;
            let at = (f64::from(t[0]), f64::from(t[1]));
            record.point(
                &chart,
                m.no,
                at,
                format!("row {}: target {}", m.no, place(t)),
            );
        }
        for m in rows {
            let Some(a) = m.actual_cm else { continue };
            let e = crate::metrics::euclidean_error_f64(m.target_cm, a);
            let text = format!(
                "row {}: actual {}, error {} cm",
                m.no,
                place(a),
                fixed(e, 2)
            );
            record.point(&chart, m.no, (f64::from(a[0]), f64::from(a[1])), text);
        }
        chart
            .configure_mesh()
            .x_desc("x (cm)")
            .y_desc("y (cm)")
            .axis_desc_style(label_style())
            .label_style(tick_style())
            .draw()?;
        chart.draw_series(rows.iter().filter_map(|m| {
            let (t, a) = (m.target_cm, m.actual_cm?);
            Some(Arrow {
                points: [
                    (f64::from(t[0]), f64::from(t[1])),
                    (f64::from(a[0]), f64::from(a[1])),
                ],
                style: palette::ACTUAL.mix(0.8).stroke_width(2),
                head_px: 10.0,
            })
        }))?;
        chart.draw_series(rows.iter().map(|m| {
            let t = m.target_cm;
            dot((f64::from(t[0]), f64::from(t[1])), palette::TARGET)
        }))?;
        chart.draw_series(rows.iter().filter_map(|m| {
            let a = m.actual_cm?;
            Some(dot((f64::from(a[0]), f64::from(a[1])), palette::ACTUAL))
        }))?;
        legend(
            root,
            &[
                (
                    Some(Swatch::Square(palette::TARGET)),
                    format!("target ({})", rows.len()),
                ),
                (
                    Some(Swatch::Square(palette::ACTUAL)),
                    format!("actual ({measured})"),
                ),
                (
                    Some(Swatch::Line(palette::ACTUAL)),
                    "target to actual".into(),
                ),
            ],
        )
    })?;
    record.finish(svg)
}
