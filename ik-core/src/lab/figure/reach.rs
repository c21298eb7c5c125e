//! The paper's Figure 3: positioning error against the target's horizontal reach, each point
//! coloured by its reach class, with the least-squares trend line and its R²; and, when given,
//! the error model's prediction for each row ([`crate::lab::predicted`]) as a bar from its 5th to
//! its 95th percentile with a tick at the median, behind the point.

use std::format;
use std::string::String;
use std::vec::Vec;

use plotters::prelude::{Color, PathElement, Rectangle};

use super::{
    Figure, FigureError, FigureKind, Record, Swatch, chart, dot, fixed, label_style, legend,
    padded, palette, svg, tick_style,
};
use crate::lab::data::Experiment;
use crate::lab::predicted::RowPrediction;
use crate::lab::stats::{class_index, summarize, trend};
use crate::metrics::{ReachClass, ReachClasses};

/// Figure 3 as SVG: a point per measured row, the trend line across the reaches, and in the
/// legend the line's equation and R² (or why there is no line: fewer than two distinct reaches).
/// `predicted`: the band per row (rows without one are drawn without).
///
/// # Errors
/// [`FigureError::Nothing`] when no row is measured, or plotters' failure.
pub fn reach(
    experiment: &Experiment,
    classes: &ReachClasses,
    predicted: Option<&[RowPrediction]>,
) -> Result<Figure, FigureError> {
    let (rows, _) = summarize(experiment, classes, 0.0);
    let band = |no: u64| predicted.and_then(|p| p.iter().find(|b| b.no == no));
    if rows.is_empty() {
        return Err(FigureError::Nothing {
            kind: FigureKind::Reach,
            measured: true,
        });
    }
    let line = trend(&rows);
    let reach = |r: &crate::lab::Assessed| f64::from(r.reach_cm);
    let (_, x1) = padded(rows.iter().map(reach), 0.05, 1.0);
    let x1 = x1.max(1.0);
    let x0 = 0.0;
    // The line's ends count toward the error range, so that all of it shows.
    let ends = line.map(|t| [t.at(x0), t.at(x1)]).unwrap_or_default();
    let tops = rows.iter().filter_map(|r| band(r.no).map(|b| b.p95_cm));
    let errors = rows
        .iter()
        .map(|r| r.error_cm)
        .chain(ends)
        .chain(tops)
        .chain([0.0]);
    let (y0, y1) = padded(errors, 0.05, 1.0);
    // From zero, unless the line runs below it.
    let y0 = if ends.iter().any(|e| *e < 0.0) {
        y0
    } else {
        0.0
    };

    let mut entries: Vec<(Option<Swatch>, String)> = ReachClass::ALL
        .iter()
        .map(|c| {
            let bound = match c {
                ReachClass::Vertical => format!("<= {} cm", classes.vertical_max_cm),
                ReachClass::Moderate => format!("<= {} cm", classes.moderate_max_cm),
                ReachClass::Extended => format!("> {} cm", classes.moderate_max_cm),
            };
            (
                Some(Swatch::Square(palette::CLASSES[class_index(*c)])),
                format!("{c} ({bound})"),
            )
        })
        .collect();
    match line {
        Some(t) => entries.extend([
            (Some(Swatch::Line(palette::TREND)), "least squares".into()),
            (
                None,
                format!(
                    "e = {} r {} {} cm",
                    fixed(t.slope, 3),
                    if t.intercept < 0.0 { "-" } else { "+" },
                    fixed(t.intercept.abs(), 3)
                ),
            ),
            (
                None,
                format!("R² = {} (n = {})", fixed(t.r_squared, 3), t.n),
            ),
        ]),
        None => entries.push((None, "no trend: needs two reaches".into())),
    }
    let covered = rows
        .iter()
        .filter_map(|r| band(r.no).map(|b| b.covers(r.error_cm)))
        .collect::<Vec<_>>();
    if !covered.is_empty() {
        entries.extend([
            (
                Some(Swatch::Square(palette::PREDICTED)),
                "error model: 5-95 %, median".into(),
            ),
            (
                None,
                format!(
                    "{} of {} rows inside",
                    covered.iter().filter(|c| **c).count(),
                    covered.len()
                ),
            ),
        ]);
    }

    let mut record = Record::default();
    let svg = svg(|root| {
        let mut chart = chart(
            root,
            "Positioning error against horizontal reach (Fig. 3)",
            x0..x1,
            y0..y1,
        )?;
        record.plot(
            &chart,
            &(x0..x1),
            &(y0..y1),
            [("reach", "cm"), ("error", "cm")],
        );
        for r in &rows {
            let mut text = format!(
                "row {}: reach {} cm, error {} cm ({})",
                r.no,
                fixed(reach(r), 2),
                fixed(r.error_cm, 2),
                r.class
            );
            if let Some(b) = band(r.no) {
                text.push_str(&format!(
                    "; predicted {}-{} cm, median {}",
                    fixed(b.p05_cm, 2),
                    fixed(b.p95_cm, 2),
                    fixed(b.p50_cm, 2)
                ));
            }
            record.point(&chart, r.no, (reach(r), r.error_cm), text);
        }
        chart
            .configure_mesh()
            .x_desc("horizontal reach sqrt(x² + y²) of the target (cm)")
            .y_desc("error (cm)")
            .axis_desc_style(label_style())
            .label_style(tick_style())
            .draw()?;
        // The bands first, behind the trend and the points; a bar 1.2 % of the axis wide.
        let half = 0.006 * (x1 - x0);
        let bands: Vec<_> = rows
            .iter()
            .filter_map(|r| band(r.no).map(|b| (reach(r), b)))
            .collect();
        chart.draw_series(bands.iter().map(|(x, b)| {
            Rectangle::new(
                [(x - half, b.p05_cm), (x + half, b.p95_cm)],
                palette::PREDICTED.mix(0.45).filled(),
            )
        }))?;
        chart.draw_series(bands.iter().map(|(x, b)| {
            PathElement::new(
                [(x - 2.0 * half, b.p50_cm), (x + 2.0 * half, b.p50_cm)],
                palette::PREDICTED.stroke_width(2),
            )
        }))?;
        if let Some(t) = line {
            chart.draw_series([PathElement::new(
                [(x0, t.at(x0)), (x1, t.at(x1))],
                palette::TREND.mix(0.9).stroke_width(2),
            )])?;
        }
        chart.draw_series(rows.iter().map(|r| {
            dot(
                (reach(r), r.error_cm),
                palette::CLASSES[class_index(r.class)],
            )
        }))?;
        legend(root, &entries)
    })?;
    record.finish(svg)
}
