//! What lies under the pointer on a figure: where its plot area is (pixels of the SVG, and the
//! data range it spans) and a [`Mark`] per data point or bar with the words a reader wants there.
//! The page shows them as the pointer moves; the figure's code records them while it draws, from
//! the chart's own coordinate mapping, so a mark sits exactly on what it describes.

use std::string::String;
use std::vec::Vec;

/// Slack around a mark's box (px of the SVG) within which the pointer still picks it: about a
/// finger's worth on a figure shown at its own size.
pub const PICK_SLACK_PX: f64 = 6.0;

/// A figure as drawn: its SVG text, its plot area and its marks.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// The SVG document ([`super::SIZE`] pixels).
    pub svg: String,
    /// Where the data are drawn.
    pub plot: Plot,
    /// A mark per data point or bar, in drawing order.
    pub marks: Vec<Mark>,
}

/// The plot area: its pixel box in the SVG and the data range it spans.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plot {
    /// Left, top, right, bottom edges (px of the SVG).
    pub px: [i32; 4],
    /// The x axis's range at the left and right edges (data units).
    pub x: [f64; 2],
    /// The y axis's range at the bottom and top edges (data units).
    pub y: [f64; 2],
    /// The x axis's quantity and unit (`""` for none), for a readout.
    pub x_name: (&'static str, &'static str),
    /// The y axis's quantity and unit, for a readout.
    pub y_name: (&'static str, &'static str),
}

impl Plot {
    /// The data coordinates at pixel (`px`, `py`) of the SVG, when that is inside the plot area.
    #[must_use]
    pub fn value_at(&self, px: f64, py: f64) -> Option<[f64; 2]> {
        let [l, t, r, b] = self.px.map(f64::from);
        if !(px >= l && px <= r && py >= t && py <= b) || r <= l || b <= t {
            return None;
        }
        let fx = (px - l) / (r - l);
        let fy = (b - py) / (b - t);
        Some([
            self.x[0] + fx * (self.x[1] - self.x[0]),
            self.y[0] + fy * (self.y[1] - self.y[0]),
        ])
    }
}

/// One data point or bar: where it is drawn and what it says.
#[derive(Clone, Debug, PartialEq)]
pub struct Mark {
    /// The row's number (`no`).
    pub no: u64,
    /// The centre (px of the SVG).
    pub center: [i32; 2],
    /// Half its width and height (px): a point's radius, a bar's half extents.
    pub half: [i32; 2],
    /// What a reader wants to know there, with units.
    pub text: String,
}

impl Mark {
    /// How far (px) `(px, py)` is outside the mark's box (0 inside).
    #[must_use]
    pub fn distance(&self, px: f64, py: f64) -> f64 {
        let dx = ((px - f64::from(self.center[0])).abs() - f64::from(self.half[0])).max(0.0);
        let dy = ((py - f64::from(self.center[1])).abs() - f64::from(self.half[1])).max(0.0);
        dx.hypot(dy)
    }
}

impl Figure {
    /// The mark under pixel (`px`, `py`) of the SVG: the nearest within [`PICK_SLACK_PX`] of its
    /// box (the one drawn last on a tie: it is the one on top).
    #[must_use]
    pub fn mark_at(&self, px: f64, py: f64) -> Option<&Mark> {
        self.marks
            .iter()
            .map(|m| (m.distance(px, py), m))
            .filter(|(d, _)| *d <= PICK_SLACK_PX)
            .fold(None::<(f64, &Mark)>, |best, (d, m)| match best {
                Some((bd, _)) if bd < d => best,
                _ => Some((d, m)),
            })
            .map(|(_, m)| m)
    }

    /// In words, what is under pixel (`px`, `py`): a mark's text, else the data coordinates at
    /// the pointer with the axes' names, else nothing (outside the plot).
    #[must_use]
    pub fn describe_at(&self, px: f64, py: f64) -> Option<String> {
        if let Some(m) = self.mark_at(px, py) {
            return Some(m.text.clone());
        }
        let [x, y] = self.plot.value_at(px, py)?;
        let part = |(name, unit): (&str, &str), v: f64| {
            let v = super::fixed(v, 2);
            if unit.is_empty() {
                std::format!("{name} {v}")
            } else {
                std::format!("{name} {v} {unit}")
            }
        };
        Some(std::format!(
            "{}, {}",
            part(self.plot.x_name, x),
            part(self.plot.y_name, y)
        ))
    }
}
