//! The lab's figures as SVG text, drawn with plotters on its SVG backend: the paper's Figure 2
//! ([`xy`]), Figure 3 ([`reach`]) and the error per axis ([`axes`]). Same input, same bytes; no
//! file, no font, no DOM.
//!
//! # Text without a font backend
//!
//! plotters' SVG backend writes text as `<text>` elements with an anchor (`text-anchor`, `dy`)
//! and leaves the glyphs to whatever shows the SVG, so drawing text needs no font. Laying out a
//! chart does need text sizes (the caption's height, the tick labels' widths), and those plotters
//! takes from its font layer: with `ttf` from the system's fonts through font-kit (none in the
//! browser, and a build dependency on fontconfig on Linux), without it a crude estimate on native
//! targets — and on `wasm32-unknown-unknown`, always, by measuring a `<span>` in the page's DOM,
//! which panics where there is no DOM (a worker, a test under node) and gives other numbers, hence
//! other bytes, than the CLI. So the features are `svg_backend` alone (no `ttf`, no bitmap, no
//! series), and every size the layout asks for comes from [`Svg`], which wraps the SVG backend and
//! answers `estimate_text_size` from the character count (see [`text_size`]): the same numbers on
//! every target. plotters' own legend measures with the font directly, so the legend is drawn
//! here.

mod axes;
mod marks;
mod reach;
mod xy;

use core::fmt;
use std::string::{String, ToString};

use plotters::coord::Shift;
use plotters::element::{Drawable, PointCollection};
use plotters::prelude::{
    Circle, Color, DrawingArea, DrawingAreaErrorKind, IntoFont, PathElement, RGBColor, Rectangle,
    SVGBackend, ShapeStyle, Text, WHITE,
};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
};

use super::data::Experiment;
use super::predicted::RowPrediction;
use crate::metrics::ReachClasses;

pub use axes::axes;
pub use marks::{Figure, Mark, PICK_SLACK_PX, Plot};
pub use reach::reach;
pub use xy::xy;

/// Which figure.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FigureKind {
    /// Figure 2: target and actual in the XY plane, an arrow per row.
    Xy,
    /// Figure 3: error against horizontal reach, with the least-squares trend.
    Reach,
    /// The deviation along x, y and z per row.
    Axes,
}

impl FigureKind {
    /// Every figure.
    pub const ALL: [FigureKind; 3] = [FigureKind::Xy, FigureKind::Reach, FigureKind::Axes];

    /// Stable name: `xy`, `reach`, `axes`.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Xy => "xy",
            Self::Reach => "reach",
            Self::Axes => "axes",
        }
    }

    /// The figure of an experiment as SVG text.
    ///
    /// # Errors
    /// [`FigureError`]: nothing to plot, or plotters failed.
    pub fn draw(
        self,
        experiment: &Experiment,
        classes: &ReachClasses,
    ) -> Result<String, FigureError> {
        self.figure(experiment, classes).map(|f| f.svg)
    }

    /// [`FigureKind::figure`] with the error model's band per row on Figure 3 (the other figures
    /// do not draw it).
    ///
    /// # Errors
    /// [`FigureError`]: nothing to plot, or plotters failed.
    pub fn figure_predicted(
        self,
        experiment: &Experiment,
        classes: &ReachClasses,
        predicted: &[RowPrediction],
    ) -> Result<Figure, FigureError> {
        match self {
            Self::Reach => reach(experiment, classes, Some(predicted)),
            _ => self.figure(experiment, classes),
        }
    }

    /// The figure of an experiment: its SVG, and its plot area and marks for a reader's pointer.
    ///
    /// # Errors
    /// [`FigureError`]: nothing to plot, or plotters failed.
    pub fn figure(
        self,
        experiment: &Experiment,
        classes: &ReachClasses,
    ) -> Result<Figure, FigureError> {
        match self {
            Self::Xy => xy(experiment),
            Self::Reach => reach(experiment, classes, None),
            Self::Axes => axes(experiment, classes),
        }
    }
}

impl fmt::Display for FigureKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Why a figure was not drawn.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum FigureError {
    /// The experiment has no row this figure can show.
    Nothing {
        /// The figure.
        kind: FigureKind,
        /// Whether it needs measured rows (the error figures) or any row (the XY plane).
        measured: bool,
    },
    /// plotters could not draw (its own words).
    Drawing(String),
}

impl fmt::Display for FigureError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Nothing {
                kind,
                measured: true,
            } => write!(
                f,
                "the `{kind}` figure shows measured errors, and no row has an actual position; \
                 fill in actual_x_cm, actual_y_cm and actual_z_cm of the targets measured"
            ),
            Self::Nothing { kind, .. } => {
                write!(f, "the `{kind}` figure has no rows to show; add a target")
            }
            Self::Drawing(why) => write!(f, "could not draw the figure: {why}"),
        }
    }
}

impl core::error::Error for FigureError {}

impl<E: core::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for FigureError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        Self::Drawing(e.to_string())
    }
}

/// The colours, as SVG writes them (`#RRGGBB`), for a reader of the figure (and its tests).
pub mod palette {
    use plotters::prelude::RGBColor;

    /// Targets (Figure 2).
    pub const TARGET: RGBColor = RGBColor(0x1f, 0x77, 0xb4);
    /// Measured positions and the arrows to them (Figure 2).
    pub const ACTUAL: RGBColor = RGBColor(0xd6, 0x27, 0x28);
    /// The trend line (Figure 3).
    pub const TREND: RGBColor = RGBColor(0x44, 0x44, 0x44);
    /// The error model's predicted band (Figure 3).
    pub const PREDICTED: RGBColor = RGBColor(0x17, 0xbe, 0xcf);
    /// The reach classes, vertical, moderate, extended (Figure 3).
    pub const CLASSES: [RGBColor; 3] = [
        RGBColor(0x2c, 0xa0, 0x2c),
        RGBColor(0xff, 0x7f, 0x0e),
        RGBColor(0x94, 0x67, 0xbd),
    ];
    /// The axes x, y, z (the error per axis).
    pub const AXES: [RGBColor; 3] = [
        RGBColor(0x1f, 0x77, 0xb4),
        RGBColor(0x2c, 0xa0, 0x2c),
        RGBColor(0xd6, 0x27, 0x28),
    ];

    /// A colour as SVG's `fill` writes it.
    #[must_use]
    pub fn hex(c: RGBColor) -> std::string::String {
        std::format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
    }
}

/// Every figure's size (px).
pub const SIZE: (u32, u32) = (900, 600);
/// The margin right of the plot (px), where the legend goes: it never covers a point.
const LEGEND_MARGIN: u32 = 250;
/// The font every text uses, and its sizes (plotters' units: SVG writes size / 1.24 px).
const FONT: &str = "sans-serif";
const TITLE_SIZE: f64 = 22.0;
const LABEL_SIZE: f64 = 16.0;
const TICK_SIZE: f64 = 14.0;
/// Radius of a data point (px).
const DOT: u32 = 5;

/// The width and height (px) of `text` at plotters size `size`: SVG writes the font at
/// `size / 1.24` px, and a character of a sans-serif face is about 0.6 of that wide on average
/// (digits 0.55–0.64 em in DejaVu Sans and Arial). Only the layout uses it (label areas, the
/// legend's box); the viewer lays out the glyphs.
#[must_use]
pub fn text_size(text: &str, size: f64) -> (u32, u32) {
    let em = size / 1.24;
    let chars = text.chars().count() as f64;
    ((0.6 * em * chars).round() as u32, em.round() as u32)
}

/// plotters' SVG backend with text sizes from [`text_size`] (see the module's documentation);
/// everything else is the SVG backend's.
pub struct Svg<'a> {
    inner: SVGBackend<'a>,
}

impl<'a> Svg<'a> {
    /// A backend writing an SVG document of `size` (px) into `out`.
    pub fn new(out: &'a mut String, size: (u32, u32)) -> Self {
        Self {
            inner: SVGBackend::with_string(out, size),
        }
    }
}

type Drawn<E> = Result<(), DrawingErrorKind<E>>;

impl DrawingBackend for Svg<'_> {
    type ErrorType = <SVGBackend<'static> as DrawingBackend>::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }

    fn ensure_prepared(&mut self) -> Drawn<Self::ErrorType> {
        self.inner.ensure_prepared()
    }

    fn present(&mut self) -> Drawn<Self::ErrorType> {
        self.inner.present()
    }

    fn draw_pixel(&mut self, point: BackendCoord, color: BackendColor) -> Drawn<Self::ErrorType> {
        self.inner.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Drawn<Self::ErrorType> {
        self.inner.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Drawn<Self::ErrorType> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Drawn<Self::ErrorType> {
        self.inner.draw_path(path, style)
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Drawn<Self::ErrorType> {
        self.inner.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Drawn<Self::ErrorType> {
        self.inner.fill_polygon(vert, style)
    }

    fn draw_text<T: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &T,
        pos: BackendCoord,
    ) -> Drawn<Self::ErrorType> {
        self.inner.draw_text(text, style, pos)
    }

    fn estimate_text_size<T: BackendTextStyle>(
        &self,
        text: &str,
        style: &T,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        Ok(text_size(text, style.size()))
    }
}

/// The drawing area every figure draws on.
type Area<'a> = DrawingArea<Svg<'a>, Shift>;

/// Draws with `paint` on a fresh white canvas of [`SIZE`]; the SVG text.
fn svg(paint: impl FnOnce(&Area<'_>) -> Result<(), FigureError>) -> Result<String, FigureError> {
    let mut out = String::new();
    {
        let root = plotters::prelude::IntoDrawingArea::into_drawing_area(Svg::new(&mut out, SIZE));
        root.fill(&WHITE)?;
        paint(&root)?;
        root.present()?;
    }
    Ok(out)
}

/// What a figure's drawing records besides the SVG: the plot area and the marks.
#[derive(Default)]
struct Record {
    plot: Option<Plot>,
    marks: std::vec::Vec<Mark>,
}

impl Record {
    /// Notes `chart`'s plot area over `x` × `y`, whose quantities and units are `names`.
    fn plot(
        &mut self,
        chart: &Chart<'_, '_>,
        x: &core::ops::Range<f64>,
        y: &core::ops::Range<f64>,
        names: [(&'static str, &'static str); 2],
    ) {
        let (xs, ys) = chart.plotting_area().get_pixel_range();
        self.plot = Some(Plot {
            px: [xs.start, ys.start, xs.end, ys.end],
            x: [x.start, x.end],
            y: [y.start, y.end],
            x_name: names[0],
            y_name: names[1],
        });
    }

    /// A point mark of row `no` at data `at`, [`DOT`] in radius.
    fn point(&mut self, chart: &Chart<'_, '_>, no: u64, at: (f64, f64), text: String) {
        let (x, y) = chart.backend_coord(&at);
        let r = DOT as i32;
        self.marks.push(Mark {
            no,
            center: [x, y],
            half: [r, r],
            text,
        });
    }

    /// A bar mark of row `no` between data corners `a` and `b`.
    fn bar(&mut self, chart: &Chart<'_, '_>, no: u64, a: (f64, f64), b: (f64, f64), text: String) {
        let (a, b) = (chart.backend_coord(&a), chart.backend_coord(&b));
        self.marks.push(Mark {
            no,
            center: [(a.0 + b.0) / 2, (a.1 + b.1) / 2],
            half: [(a.0 - b.0).abs() / 2, (a.1 - b.1).abs() / 2],
            text,
        });
    }

    /// The figure: `svg` with what was recorded.
    fn finish(self, svg: String) -> Result<Figure, FigureError> {
        let plot = self
            .plot
            .ok_or_else(|| FigureError::Drawing("the figure drew no plot area".into()))?;
        Ok(Figure {
            svg,
            plot,
            marks: self.marks,
        })
    }
}

/// A point `[x, y, z]` (cm) in words, one decimal.
fn place(p: [f32; 3]) -> String {
    let [x, y, z] = p.map(|v| fixed(f64::from(v), 1));
    std::format!("({x}, {y}, {z}) cm")
}

/// The chart every figure draws in, over f64 axes.
type Chart<'a, 'b> = plotters::chart::ChartContext<
    'a,
    Svg<'b>,
    plotters::coord::cartesian::Cartesian2d<
        plotters::coord::types::RangedCoordf64,
        plotters::coord::types::RangedCoordf64,
    >,
>;

/// A chart on `root` captioned `title` over `x` × `y` (cm), with room for the legend on the right.
fn chart<'a, 'b>(
    root: &'a Area<'b>,
    title: &str,
    x: core::ops::Range<f64>,
    y: core::ops::Range<f64>,
) -> Result<Chart<'a, 'b>, FigureError> {
    Ok(plotters::chart::ChartBuilder::on(root)
        .caption(title, title_style())
        .margin(20)
        .margin_right(LEGEND_MARGIN)
        .x_label_area_size(50)
        .y_label_area_size(60)
        .build_cartesian_2d(x, y)?)
}

/// A caption's style.
fn title_style() -> plotters::style::TextStyle<'static> {
    (FONT, TITLE_SIZE).into_font().into()
}

/// An axis description's or legend's style.
fn label_style() -> plotters::style::TextStyle<'static> {
    (FONT, LABEL_SIZE).into_font().into()
}

/// A tick label's style.
fn tick_style() -> plotters::style::TextStyle<'static> {
    (FONT, TICK_SIZE).into_font().into()
}

/// A legend's swatch: what the entry's marks look like.
#[derive(Clone, Copy, Debug)]
enum Swatch {
    /// A filled square (points and bars: a square, so that circles in the SVG are data only).
    Square(RGBColor),
    /// A line (a trend, an arrow).
    Line(RGBColor),
}

/// Draws a legend box in the margin right of the plot: per entry a swatch (or none: a line of
/// text that belongs to the entry above) and its text, the box sized by [`text_size`].
fn legend(area: &Area<'_>, entries: &[(Option<Swatch>, String)]) -> Result<(), FigureError> {
    const ROW: i32 = 22;
    const PAD: i32 = 10;
    const SWATCH: i32 = 18;
    let text_w = entries
        .iter()
        .map(|(_, t)| text_size(t, LABEL_SIZE).0 as i32)
        .max()
        .unwrap_or(0);
    let w = PAD + SWATCH + 8 + text_w + PAD;
    let h = PAD + ROW * entries.len() as i32 + PAD / 2;
    let (x0, y0) = (SIZE.0 as i32 - LEGEND_MARGIN as i32 + 12, 70);
    area.draw(&Rectangle::new(
        [(x0, y0), (x0 + w, y0 + h)],
        WHITE.mix(0.9).filled(),
    ))?;
    area.draw(&Rectangle::new(
        [(x0, y0), (x0 + w, y0 + h)],
        ShapeStyle::from(&plotters::prelude::BLACK.mix(0.5)).stroke_width(1),
    ))?;
    let style = label_style().pos(Pos::new(HPos::Left, VPos::Center));
    for (i, (swatch, text)) in entries.iter().enumerate() {
        let cy = y0 + PAD + ROW * i as i32 + ROW / 2;
        let sx = x0 + PAD;
        match swatch {
            Some(Swatch::Square(c)) => area.draw(&Rectangle::new(
                [(sx + 4, cy - 5), (sx + SWATCH - 4, cy + 5)],
                c.filled(),
            ))?,
            Some(Swatch::Line(c)) => area.draw(&PathElement::new(
                [(sx, cy), (sx + SWATCH, cy)],
                Color::stroke_width(c, 2),
            ))?,
            None => {}
        }
        area.draw(&Text::new(
            text.clone(),
            (sx + SWATCH + 8, cy),
            style.clone(),
        ))?;
    }
    Ok(())
}

/// A range `lo..hi` that holds every value with a margin of `pad` of its span, at least `min_span`
/// wide.
fn padded(values: impl IntoIterator<Item = f64>, pad: f64, min_span: f64) -> (f64, f64) {
    let (lo, hi) = values
        .into_iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, min_span);
    }
    let span = (hi - lo).max(min_span);
    let mid = (lo + hi) / 2.0;
    (mid - span * (0.5 + pad), mid + span * (0.5 + pad))
}

/// An arrow from one point to another (data coordinates): a line (an SVG `<line>`, stroked in
/// its colour, unlike the grey grid's lines) and a filled head (a `<polygon>`) where the arrow is
/// long enough on screen to carry one.
struct Arrow {
    points: [(f64, f64); 2],
    style: ShapeStyle,
    head_px: f64,
}

impl<'a> PointCollection<'a, (f64, f64)> for &'a Arrow {
    type Point = &'a (f64, f64);
    type IntoIter = &'a [(f64, f64)];
    fn point_iter(self) -> Self::IntoIter {
        &self.points
    }
}

impl<DB: DrawingBackend> Drawable<DB> for Arrow {
    fn draw<I: Iterator<Item = BackendCoord>>(
        &self,
        mut pos: I,
        backend: &mut DB,
        _: (u32, u32),
    ) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
        let (Some(a), Some(b)) = (pos.next(), pos.next()) else {
            return Ok(());
        };
        backend.draw_line(a, b, &self.style)?;
        let (dx, dy) = (f64::from(b.0 - a.0), f64::from(b.1 - a.1));
        let len = dx.hypot(dy);
        if len < self.head_px * 1.5 {
            return Ok(());
        }
        // The head: a triangle back from the tip, half as wide as long on each side.
        let (ux, uy) = (dx / len, dy / len);
        let (bx, by) = (
            f64::from(b.0) - ux * self.head_px,
            f64::from(b.1) - uy * self.head_px,
        );
        let w = self.head_px * 0.5;
        let corner = |s: f64| {
            (
                (bx - uy * w * s).round() as i32,
                (by + ux * w * s).round() as i32,
            )
        };
        backend.fill_polygon([b, corner(1.0), corner(-1.0)], &self.style.color.filled())
    }
}

/// A data point (an SVG `<circle>`: only data points are circles).
fn dot(at: (f64, f64), color: RGBColor) -> Circle<(f64, f64), u32> {
    Circle::new(at, DOT, color.filled())
}

/// A number for a legend or label, `decimals` places, never `-0.00`.
fn fixed(v: f64, decimals: usize) -> String {
    let s = std::format!("{v:.decimals$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_string(),
        _ => s,
    }
}

#[cfg(test)]
mod tests;

/// How many `tag` elements (filled, or for a `line` stroked, in `color` when given) an SVG
/// holds: a test's count.
#[cfg(test)]
fn count(svg: &str, tag: &str, color: Option<RGBColor>) -> usize {
    let doc = roxmltree::Document::parse(svg).expect("the figure is XML");
    let want = color.map(palette::hex);
    let paint = if tag == "line" { "stroke" } else { "fill" };
    doc.descendants()
        .filter(|n| n.has_tag_name(tag))
        .filter(|n| {
            want.as_deref()
                .is_none_or(|w| n.attribute(paint) == Some(w))
        })
        .count()
}
