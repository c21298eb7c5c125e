//! Where an experiment's targets come from: the paper's ten, a grid over a region, or one typed.

use core::fmt;

use ik_core::Arm;
use ik_core::lab::{Experiment, read};

use crate::i18n::{t, t_with};
use crate::state::Request;
use crate::state::readout::solve;

/// The paper's Table I — targets and the positions it measured (cm) — as the repository keeps it
/// (`tests/data/`): the lab's built-in example data set, and the source of its ten targets.
pub const PAPER_TABLE_I: &str = include_str!("../../../tests/data/table1-target-vs-actual.csv");

/// The paper's Table I as an experiment (the built-in example).
#[must_use]
pub fn paper_table() -> Experiment {
    // The file is the repository's, read at build time and tested: it always reads.
    read(PAPER_TABLE_I)
        .map(|i| i.experiment)
        .unwrap_or_default()
}

/// The paper's ten targets (cm), in its order.
#[must_use]
pub fn paper_targets() -> Vec<[f32; 3]> {
    paper_table().rows.iter().map(|m| m.target_cm).collect()
}

/// The most targets one grid may plan: more than a person measures in a session by ruler.
pub const MAX_GRID_POINTS: usize = 400;

/// A grid of targets in a horizontal plane: `count[0]` × `count[1]` points evenly from `x[0]` to
/// `x[1]` and `y[0]` to `y[1]` (cm) at height `z` (cm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    /// x from, to (cm).
    pub x: [f32; 2],
    /// y from, to (cm).
    pub y: [f32; 2],
    /// The height (cm).
    pub z: f32,
    /// Points along x and along y (1 = the middle of the range).
    pub count: [usize; 2],
}

/// Why a grid plans nothing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GridError {
    /// A bound that is not a finite number within the page's coordinate range.
    Bound,
    /// No points, or more than [`MAX_GRID_POINTS`].
    Count(usize),
    /// Every point of the grid is out of the arm's reach (with the pitch chosen).
    NothingReachable {
        /// Points tried.
        tried: usize,
    },
}

impl fmt::Display for GridError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let words = match self {
            Self::Bound => t("lab.grid_bound"),
            Self::Count(n) => t_with("lab.grid_count", &[("n", n), ("max", &MAX_GRID_POINTS)]),
            Self::NothingReachable { tried } => {
                t_with("lab.grid_nothing_reachable", &[("n", tried)])
            }
        };
        f.write_str(&words)
    }
}

impl Grid {
    /// Every point of the grid (cm), x fastest.
    ///
    /// # Errors
    /// [`GridError::Bound`] or [`GridError::Count`].
    pub fn points(&self) -> Result<Vec<[f32; 3]>, GridError> {
        let bounds = [self.x[0], self.x[1], self.y[0], self.y[1], self.z];
        if bounds
            .iter()
            .any(|v| !v.is_finite() || v.abs() > ik_core::MAX_COORDINATE_CM)
        {
            return Err(GridError::Bound);
        }
        let [nx, ny] = self.count;
        let n = nx.saturating_mul(ny);
        if n == 0 || n > MAX_GRID_POINTS {
            return Err(GridError::Count(n));
        }
        let at = |range: [f32; 2], n: usize, i: usize| {
            if n == 1 {
                (range[0] + range[1]) / 2.0
            } else {
                range[0] + (range[1] - range[0]) * i as f32 / (n - 1) as f32
            }
        };
        Ok((0..ny)
            .flat_map(|j| (0..nx).map(move |i| (i, j)))
            .map(|(i, j)| [at(self.x, nx, i), at(self.y, ny, j), self.z])
            .collect())
    }

    /// The grid's points the arm reaches with `request`'s pitch policy, and how many it does
    /// not.
    ///
    /// # Errors
    /// As [`Grid::points`], and [`GridError::NothingReachable`].
    pub fn reachable(
        &self,
        arm: &Arm,
        request: &Request,
    ) -> Result<(Vec<[f32; 3]>, usize), GridError> {
        let all = self.points()?;
        let tried = all.len();
        let kept: Vec<[f32; 3]> = all
            .into_iter()
            .filter(|&[x, y, z]| {
                let r = Request {
                    x,
                    y,
                    z,
                    ..*request
                };
                solve(arm, &r).is_ok()
            })
            .collect();
        if kept.is_empty() {
            return Err(GridError::NothingReachable { tried });
        }
        let dropped = tried - kept.len();
        Ok((kept, dropped))
    }
}
