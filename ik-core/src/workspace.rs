//! The reachable workspace and how sensitive the tip is to servo error, over grids.
//!
//! What the page draws as the envelope and the heatmap, computed here so the numbers are the same
//! everywhere. Reachability is exactly [`Solver::solve_near`] from the home pose (same pitch
//! policy, same limits); sensitivity comes from the position Jacobian of the pose found.
//!
//! Two kinds of map: [`Solver::map_plane`] over any planar grid (the page's cross-sections
//! through the target), and the 3D envelope ([`EnvelopeGrid`], [`Solver::map_section`]) built from
//! one section in the arm's own plane swept over the base's range. The dexterity map
//! ([`Solver::map_dexterity`], [`Solver::pitch_set`]) gives per point the exact set of tool
//! pitches that reach it within the limits, and its total width.

use glam::Vec3;

use crate::arm::Arm;
use crate::joints::Joints;
use crate::kinematics::batch::BatchStatus;
use crate::kinematics::inverse::Solver;
use crate::kinematics::target::{PitchPolicy, Target};
use crate::math::{PI, sqrt};

mod dexterity;
mod envelope;
mod map_mode;

pub use dexterity::{DexterityMap, DexteritySummary, PitchInterval, PitchSet};
pub use envelope::EnvelopeGrid;
pub use map_mode::MapMode;

/// How far the tip moves per degree of error on each active servo, for one pose (cm/°).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensitivity {
    /// Tip displacement for 1° on base, shoulder, elbow and wrist pitch alone (cm/°).
    pub per_joint: [f32; 4],
    /// Root-sum-square over the four: the typical tip error when each servo is off by 1° in an
    /// independent direction (cm/°). This is the heatmap's value.
    pub combined: f32,
}

impl Arm {
    /// The position Jacobian of the tip (cm/rad): column i is ∂tip/∂θi. For a revolute joint with
    /// unit axis a through point p, the column is a × (tip − p).
    #[must_use]
    pub fn position_jacobian(&self, joints: &Joints) -> [[f32; 3]; 4] {
        let ch = self.forward(joints);
        let tip = ch.tool.origin;
        let column = |axis: Vec3, through: Vec3| axis.cross(tip - through).to_array();
        // The pitch joints turn about −y of the yawed frame: positive angles lift the arm.
        let pitch_axis = -ch.base.y_axis;
        [
            column(Vec3::Z, ch.base.origin),
            column(pitch_axis, ch.shoulder.origin),
            column(pitch_axis, ch.elbow.origin),
            column(pitch_axis, ch.wrist.origin),
        ]
    }

    /// How far the tip moves per degree of servo error at a pose.
    #[must_use]
    pub fn sensitivity(&self, joints: &Joints) -> Sensitivity {
        let j = self.position_jacobian(joints);
        let per_rad = j.map(|c| sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]));
        let per_joint = per_rad.map(|v| v * (PI / 180.0));
        let combined = sqrt(per_joint.iter().map(|v| v * v).sum());
        Sensitivity {
            per_joint,
            combined,
        }
    }
}

/// A rectangular grid of points on a plane: `origin + i·step_u·u + j·step_v·v` for
/// `i < nu`, `j < nv`, row-major with `i` fastest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlaneGrid {
    /// First point (cm).
    pub origin: [f32; 3],
    /// Unit direction of the columns.
    pub u: [f32; 3],
    /// Unit direction of the rows.
    pub v: [f32; 3],
    /// Spacing along `u` and `v` (cm).
    pub step: [f32; 2],
    /// Points along `u` and along `v`.
    pub size: [usize; 2],
}

impl PlaneGrid {
    /// A vertical plane through the base axis at yaw `yaw` (rad): `u` runs outward horizontally
    /// from `-reach` to `reach`, `v` up from `z_min` to `z_max`.
    #[must_use]
    pub fn vertical(yaw: f32, reach: f32, z_min: f32, z_max: f32, size: [usize; 2]) -> Self {
        let (s, c) = crate::math::sin_cos(yaw);
        let span = |n: usize, len: f32| if n > 1 { len / (n - 1) as f32 } else { 0.0 };
        Self {
            origin: [-reach * c, -reach * s, z_min],
            u: [c, s, 0.0],
            v: [0.0, 0.0, 1.0],
            step: [span(size[0], 2.0 * reach), span(size[1], z_max - z_min)],
            size,
        }
    }

    /// A horizontal square at height `z` (cm), `-half` to `half` in x and y.
    #[must_use]
    pub fn horizontal(z: f32, half: f32, size: [usize; 2]) -> Self {
        let span = |n: usize| {
            if n > 1 {
                2.0 * half / (n - 1) as f32
            } else {
                0.0
            }
        };
        Self {
            origin: [-half, -half, z],
            u: [1.0, 0.0, 0.0],
            v: [0.0, 1.0, 0.0],
            step: [span(size[0]), span(size[1])],
            size,
        }
    }

    /// Number of points.
    #[must_use]
    pub fn len(&self) -> usize {
        self.size[0] * self.size[1]
    }

    /// Whether the grid has no points.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The point at column `i`, row `j` (cm).
    #[must_use]
    pub fn point(&self, i: usize, j: usize) -> [f32; 3] {
        let a = i as f32 * self.step[0];
        let b = j as f32 * self.step[1];
        core::array::from_fn(|k| self.origin[k] + a * self.u[k] + b * self.v[k])
    }
}

/// Output of [`Solver::map_plane`]: one entry per grid point.
#[derive(Debug)]
pub struct PlaneMap<'a> {
    /// Whether (and why not) each point is reachable.
    pub status: &'a mut [BatchStatus],
    /// Combined sensitivity (cm/°) where reachable; NaN elsewhere.
    pub sensitivity: &'a mut [f32],
}

/// A grid and its output buffers disagree in length.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MapSizeMismatch {
    /// Points in the grid.
    pub points: usize,
    /// The buffer length found.
    pub buffer: usize,
}

impl core::fmt::Display for MapSizeMismatch {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "workspace map buffers hold {} entries but the grid has {} points; size them to the grid",
            self.buffer, self.points
        )
    }
}

impl core::error::Error for MapSizeMismatch {}

impl Solver {
    /// Reachability and sensitivity over a planar grid, with one pitch policy. Returns the number of
    /// reachable points.
    ///
    /// # Errors
    /// [`MapSizeMismatch`] when a buffer's length differs from the grid's; nothing is written.
    pub fn map_plane(
        &self,
        grid: &PlaneGrid,
        pitch: PitchPolicy,
        out: PlaneMap<'_>,
    ) -> Result<usize, MapSizeMismatch> {
        let n = grid.len();
        for buffer in [out.status.len(), out.sensitivity.len()] {
            if buffer != n {
                return Err(MapSizeMismatch { points: n, buffer });
            }
        }
        let home = self.arm().home.joints;
        let mut reachable = 0;
        for j in 0..grid.size[1] {
            for i in 0..grid.size[0] {
                let idx = j * grid.size[0] + i;
                let p = grid.point(i, j);
                match self.solve_near(
                    Target {
                        x: p[0],
                        y: p[1],
                        z: p[2],
                        pitch,
                    },
                    &home,
                ) {
                    Ok(s) => {
                        reachable += 1;
                        out.status[idx] = BatchStatus::Solved;
                        out.sensitivity[idx] = self.arm().sensitivity(&s.joints).combined;
                    }
                    Err(e) => {
                        out.status[idx] = BatchStatus::from_error(&e);
                        out.sensitivity[idx] = f32::NAN;
                    }
                }
            }
        }
        Ok(reachable)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::deg;

    /// Central differences of FK agree with the analytic Jacobian.
    #[test]
    fn jacobian_matches_finite_differences() {
        let arm = Arm::paper();
        for q in [
            [0.0, 90.0, 0.0, 0.0],
            [30.0, 60.0, -40.0, -50.0],
            [-70.0, 120.0, 35.0, 80.0],
        ] {
            let joints = Joints::from_degrees(q);
            let jac = arm.position_jacobian(&joints);
            let h = 1e-3f32;
            for (col, analytic) in jac.iter().enumerate() {
                let mut a = joints.to_array();
                let mut b = joints.to_array();
                a[col] += h;
                b[col] -= h;
                let ta = arm.tip(&Joints::new(a[0], a[1], a[2], a[3]));
                let tb = arm.tip(&Joints::new(b[0], b[1], b[2], b[3]));
                for k in 0..3 {
                    let numeric = (ta[k] - tb[k]) / (2.0 * h);
                    assert!(
                        (numeric - analytic[k]).abs() < 2e-2,
                        "{q:?} col {col}: {numeric} vs {}",
                        analytic[k]
                    );
                }
            }
        }
    }

    #[test]
    fn upright_sensitivity_is_the_lever_arms() {
        let arm = Arm::paper();
        let s = arm.sensitivity(&Joints::from_degrees([0.0, 90.0, 0.0, 0.0]));
        // Upright, the tip lies on the base axis: base error does not move it; each pitch joint
        // swings it on its lever arm (36.5, 24.5, 12.5 cm) by lever · π/180 per degree.
        assert!(s.per_joint[0].abs() < 1e-5);
        for (got, lever) in s.per_joint[1..].iter().zip([36.5f32, 24.5, 12.5]) {
            assert!((got - lever * deg(1.0)).abs() < 1e-4, "{got} vs {lever}");
        }
    }

    #[test]
    fn sensitivity_grows_with_reach() {
        // The paper's observation, from geometry alone: farther out, the same servo error moves the
        // tip more.
        let arm = Arm::paper();
        let near = arm.solve(Target::new(15.0, 0.0, 15.0)).unwrap();
        let far = arm.solve(Target::new(30.0, 0.0, 10.0)).unwrap();
        assert!(arm.sensitivity(&far.joints).combined > arm.sensitivity(&near.joints).combined);
    }

    #[test]
    fn plane_map_matches_solve() {
        let arm = Arm::paper();
        let solver = Solver::new(&arm);
        let grid = PlaneGrid::vertical(deg(20.0), 40.0, 0.0, 50.0, [21, 11]);
        let mut status = [BatchStatus::Solved; 231];
        let mut sens = [0.0f32; 231];
        let n = solver
            .map_plane(
                &grid,
                PitchPolicy::auto(),
                PlaneMap {
                    status: &mut status,
                    sensitivity: &mut sens,
                },
            )
            .unwrap();
        assert!(n > 20 && n < 231, "{n}");
        for j in 0..11 {
            for i in 0..21 {
                let p = grid.point(i, j);
                let idx = j * 21 + i;
                let ok = arm.solve(Target::new(p[0], p[1], p[2])).is_ok();
                assert_eq!(status[idx].is_solved(), ok, "{p:?}");
                assert_eq!(sens[idx].is_nan(), !ok);
            }
        }
        let mut short = [BatchStatus::Solved; 3];
        let err = solver.map_plane(
            &grid,
            PitchPolicy::auto(),
            PlaneMap {
                status: &mut short,
                sensitivity: &mut sens,
            },
        );
        assert_eq!(
            err,
            Err(MapSizeMismatch {
                points: 231,
                buffer: 3
            })
        );
    }

    #[test]
    fn grids_span_what_they_say() {
        let g = PlaneGrid::horizontal(10.0, 30.0, [4, 3]);
        assert_eq!(g.len(), 12);
        assert_eq!(g.point(0, 0), [-30.0, -30.0, 10.0]);
        let last = g.point(3, 2);
        assert!((last[0] - 30.0).abs() < 1e-5 && (last[1] - 30.0).abs() < 1e-5);
        let v = PlaneGrid::vertical(0.0, 36.0, 0.0, 48.0, [3, 2]);
        let p = v.point(2, 1);
        assert!((p[0] - 36.0).abs() < 1e-5 && p[1].abs() < 1e-5 && (p[2] - 48.0).abs() < 1e-5);
    }
}
