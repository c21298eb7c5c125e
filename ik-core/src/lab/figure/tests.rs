use std::format;
use std::string::String;

use super::*;
use crate::lab::file::{read, tests::TABLE1};

fn table1() -> Experiment {
    read(TABLE1).unwrap().experiment
}

fn draw(kind: FigureKind, e: &Experiment) -> String {
    kind.draw(e, &ReachClasses::default()).unwrap()
}

#[test]
fn xy_has_a_target_an_actual_and_an_arrow_per_row() {
    let svg = draw(FigureKind::Xy, &table1());
    assert_eq!(count(&svg, "circle", Some(palette::TARGET)), 10);
    assert_eq!(count(&svg, "circle", Some(palette::ACTUAL)), 10);
    assert_eq!(
        count(&svg, "circle", None),
        20,
        "only data points are circles"
    );
    assert_eq!(
        count(&svg, "line", Some(palette::ACTUAL)),
        10,
        "one arrow per row"
    );
    // Rows 1 and 2 land where they were aimed in XY: no room for a head.
    assert_eq!(count(&svg, "polygon", Some(palette::ACTUAL)), 8);
    assert_eq!(count(&svg, "polygon", None), 8);
    for text in ["x (cm)", "y (cm)", "XY plane", "target (10)", "actual (10)"] {
        assert!(svg.contains(text), "{text} missing");
    }
    // A planned row: its target, no actual, no arrow.
    let mut e = table1();
    e.rows[5].actual_cm = None;
    let svg = draw(FigureKind::Xy, &e);
    assert_eq!(count(&svg, "circle", Some(palette::TARGET)), 10);
    assert_eq!(count(&svg, "circle", Some(palette::ACTUAL)), 9);
    assert_eq!(count(&svg, "line", Some(palette::ACTUAL)), 9);
}

#[test]
fn reach_has_a_point_per_row_and_the_trend_with_its_r_squared() {
    let svg = draw(FigureKind::Reach, &table1());
    assert_eq!(count(&svg, "circle", None), 10);
    let by_class = palette::CLASSES.map(|c| count(&svg, "circle", Some(c)));
    assert_eq!(by_class, [2, 3, 5]);
    // The trend pinned in stats' tests: slope 0.7142, intercept 1.1237, R² 0.9097.
    assert!(svg.contains("e = 0.714 r + 1.124 cm"), "{svg}");
    assert!(svg.contains("R² = 0.910 (n = 10)"));
    assert!(svg.contains("error (cm)") && svg.contains("reach"));
    // Two rows on the base axis: no line, and the legend says why.
    let mut e = table1();
    e.rows.truncate(2);
    let svg = draw(FigureKind::Reach, &e);
    assert!(svg.contains("no trend: needs two reaches") && !svg.contains("R²"));
}

#[test]
fn reach_draws_the_error_models_band_behind_each_row_and_counts_what_it_covers() {
    use crate::Arm;
    use crate::error_model::ErrorModel;
    use crate::lab::predicted::predict;

    let e = table1();
    let (bands, _) = predict(&Arm::paper(), &ErrorModel::HOBBY, &e);
    let classes = ReachClasses::default();
    let plain = FigureKind::Reach.figure(&e, &classes).unwrap();
    let with = FigureKind::Reach
        .figure_predicted(&e, &classes, &bands)
        .unwrap();
    // A bar per row, and the legend's swatch; none without the band.
    assert_eq!(count(&with.svg, "rect", Some(palette::PREDICTED)), 11);
    assert_eq!(count(&plain.svg, "rect", Some(palette::PREDICTED)), 0);
    // Table I's errors are centimetres; the model's spread millimetres: the legend says how many
    // rows it covers, and it is the count the rows give.
    let inside = e
        .rows
        .iter()
        .zip(&bands)
        .filter(|(m, b)| {
            let a = m.actual_cm.unwrap();
            let d: f64 = (0..3)
                .map(|k| (f64::from(a[k]) - f64::from(m.target_cm[k])).powi(2))
                .sum();
            b.covers(d.sqrt())
        })
        .count();
    assert!(
        with.svg.contains(&format!("{inside} of 10 rows inside")),
        "{}",
        with.svg
    );
    // The pointer's text names the band.
    let m = &with.marks[0];
    assert!(
        m.text.contains("predicted") && m.text.contains("median"),
        "{}",
        m.text
    );
    assert!(!plain.marks[0].text.contains("predicted"));
    // The other figures are drawn as without it.
    assert_eq!(
        FigureKind::Xy
            .figure_predicted(&e, &classes, &bands)
            .unwrap(),
        FigureKind::Xy.figure(&e, &classes).unwrap()
    );
}

#[test]
fn axes_has_three_bars_per_row_and_each_axis_rms() {
    let svg = draw(FigureKind::Axes, &table1());
    // Ten bars per axis, and its square in the legend.
    for c in palette::AXES {
        assert_eq!(count(&svg, "rect", Some(c)), 10 + 1, "{}", palette::hex(c));
    }
    // √7, √1.2, √39.8 (stats' tests work them out by hand).
    for text in [
        "x: RMS 2.65 cm",
        "y: RMS 1.10 cm",
        "z: RMS 6.31 cm",
        "actual - target (cm)",
    ] {
        assert!(svg.contains(text), "{text} missing");
    }
}

#[test]
fn figures_are_deterministic_and_refuse_nothing_to_show() {
    let e = table1();
    for kind in FigureKind::ALL {
        let svg = draw(kind, &e);
        assert_eq!(svg, draw(kind, &e), "{kind}");
        assert!(svg.starts_with("<svg") && svg.len() > 2000, "{kind}");
    }
    let mut planned = e.clone();
    planned.rows.iter_mut().for_each(|m| m.actual_cm = None);
    assert!(
        FigureKind::Xy
            .draw(&planned, &ReachClasses::default())
            .is_ok()
    );
    for kind in [FigureKind::Reach, FigureKind::Axes] {
        let err = kind.draw(&planned, &ReachClasses::default()).unwrap_err();
        assert_eq!(
            err,
            FigureError::Nothing {
                kind,
                measured: true
            }
        );
        assert!(err.to_string().contains("fill in actual_x_cm"), "{err}");
    }
    let empty = Experiment::default();
    let err = FigureKind::Xy
        .draw(&empty, &ReachClasses::default())
        .unwrap_err();
    assert!(err.to_string().contains("no rows"), "{err}");
}

#[test]
fn text_sizes_do_not_depend_on_a_font() {
    assert_eq!(text_size("", 16.0), (0, 13));
    // Characters, not bytes: "R²" is two.
    assert_eq!(text_size("R²", 16.0), text_size("R2", 16.0));
    assert_eq!(text_size("0123456789", 16.0), (77, 13));
}

/// Every `tag` element's centre in an SVG, as pixels (`cx`/`cy` of a circle, the middle of a
/// rect), filled in `color`.
fn centres(svg: &str, tag: &str, color: RGBColor) -> std::vec::Vec<[i32; 2]> {
    let doc = roxmltree::Document::parse(svg).expect("the figure is XML");
    let num = |n: &roxmltree::Node<'_, '_>, a: &str| -> i32 {
        n.attribute(a).and_then(|v| v.parse().ok()).unwrap_or(0)
    };
    doc.descendants()
        .filter(|n| n.has_tag_name(tag) && n.attribute("fill") == Some(&*palette::hex(color)))
        .map(|n| match tag {
            "circle" => [num(&n, "cx"), num(&n, "cy")],
            _ => [
                num(&n, "x") + num(&n, "width") / 2,
                num(&n, "y") + num(&n, "height") / 2,
            ],
        })
        .collect()
}

#[test]
fn marks_sit_on_what_they_describe() {
    let e = table1();
    let classes = ReachClasses::default();
    let xy = FigureKind::Xy.figure(&e, &classes).unwrap();
    assert_eq!(xy.marks.len(), 20, "a target and an actual per row");
    let mut drawn = centres(&xy.svg, "circle", palette::TARGET);
    drawn.extend(centres(&xy.svg, "circle", palette::ACTUAL));
    let mut marked: std::vec::Vec<[i32; 2]> = xy.marks.iter().map(|m| m.center).collect();
    drawn.sort_unstable();
    marked.sort_unstable();
    assert_eq!(marked, drawn, "every mark on a circle, every circle marked");
    // Row 3: aimed at (10, 0, 30), landed at (11, 0, 22), 8.06 cm off.
    let actual = &xy.marks[12];
    assert_eq!(actual.no, 3);
    assert_eq!(
        actual.text,
        "row 3: actual (11.0, 0.0, 22.0) cm, error 8.06 cm"
    );
    let [cx, cy] = actual.center.map(f64::from);
    assert_eq!(
        xy.describe_at(cx + 3.0, cy - 2.0).as_deref(),
        Some(&*actual.text)
    );
    // The plot's mapping undoes the chart's: back to (11, 0) within a pixel's worth.
    let [x, y] = xy.plot.value_at(cx, cy).unwrap();
    let per_px = (xy.plot.x[1] - xy.plot.x[0]) / f64::from(xy.plot.px[2] - xy.plot.px[0]);
    assert!(
        (x - 11.0).abs() <= 1.5 * per_px && y.abs() <= 1.5 * per_px,
        "{x} {y}"
    );
    // Off every mark but inside the plot: the coordinates; outside it: nothing.
    let [l, t, r, b] = xy.plot.px.map(f64::from);
    let corner = xy.describe_at(l + 1.0, b - 1.0).unwrap();
    assert!(
        corner.starts_with("x ") && corner.contains(" cm, y "),
        "{corner}"
    );
    assert_eq!(xy.describe_at(l - 10.0, t), None);
    assert_eq!(xy.describe_at(r + 10.0, b), None);

    let reach = FigureKind::Reach.figure(&e, &classes).unwrap();
    assert_eq!(reach.marks.len(), 10);
    assert_eq!(
        reach.marks[2].text,
        "row 3: reach 10.00 cm, error 8.06 cm (extended)"
    );
    let axes = FigureKind::Axes.figure(&e, &classes).unwrap();
    assert_eq!(axes.marks.len(), 30, "three bars per row");
    for (k, c) in palette::AXES.into_iter().enumerate() {
        let mut bars = centres(&axes.svg, "rect", c);
        // The legend's square is a rect of the colour too, and carries no mark.
        bars.retain(|p| p[0] < (super::SIZE.0 - super::LEGEND_MARGIN) as i32);
        let mut marked: std::vec::Vec<[i32; 2]> = axes.marks[k * 10..k * 10 + 10]
            .iter()
            .map(|m| m.center)
            .collect();
        bars.sort_unstable();
        marked.sort_unstable();
        for (a, b) in bars.iter().zip(&marked) {
            assert!(
                (a[0] - b[0]).abs() <= 1 && (a[1] - b[1]).abs() <= 1,
                "{a:?} {b:?}"
            );
        }
        assert_eq!(bars.len(), marked.len());
    }
    assert_eq!(axes.marks[20 + 2].text, "row 3: z -8.00 cm");
}
