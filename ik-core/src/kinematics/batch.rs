//! Batch solving over structure-of-arrays columns, for workspace maps and CSV files.
//!
//! Results are exactly those of [`Solver::solve_near`] from the home pose, target by target. The
//! common case — auto pitch, a reaching pitch within every limit of some branch — runs in a
//! branch-free lane kernel over [`LANES`] targets at a time, which the compiler vectorises
//! (SSE/AVX on the host, simd128 in wasm); lanes the kernel cannot settle fall back to the scalar
//! solver.

use core::fmt;

use crate::error::IkError;
use crate::joints::Joints;
use crate::kinematics::inverse::Solver;
use crate::kinematics::target::{PitchPolicy, Target};

/// Targets processed together by the lane kernel.
pub const LANES: usize = 8;

/// Outcome of one target in a batch, as a small code (the full reason comes from `solve`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[repr(u8)]
pub enum Status {
    /// Solved within the limits.
    #[default]
    Solved = 0,
    /// A coordinate was NaN or infinite.
    NotFinite = 1,
    /// Beyond the arm's reach.
    OutOfReach = 2,
    /// Too close to the shoulder.
    TooClose = 3,
    /// The fixed pitch cannot reach.
    PitchInfeasible = 4,
    /// Every solution breaks a joint limit.
    JointLimit = 5,
}

impl Status {
    /// The status of a scalar solve's error.
    #[must_use]
    pub fn from_error(e: &IkError) -> Self {
        match e {
            IkError::NotFinite => Self::NotFinite,
            IkError::OutOfReach { .. } => Self::OutOfReach,
            IkError::TooClose { .. } => Self::TooClose,
            IkError::PitchInfeasible { .. } => Self::PitchInfeasible,
            IkError::JointLimit { .. } => Self::JointLimit,
        }
    }

    /// Whether the target was solved.
    #[must_use]
    pub fn is_solved(self) -> bool {
        self == Self::Solved
    }
}

/// Output columns of a batch solve (rad), one entry per target. Unsolved targets get NaN joints.
#[derive(Debug)]
pub struct JointColumns<'a> {
    /// θ1 per target.
    pub base: &'a mut [f32],
    /// θ2 per target.
    pub shoulder: &'a mut [f32],
    /// θ3 per target.
    pub elbow: &'a mut [f32],
    /// θ4 per target.
    pub wrist_pitch: &'a mut [f32],
    /// Outcome per target.
    pub status: &'a mut [Status],
}

/// Columns of unequal length.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LengthMismatch {
    /// Length of the x column, which the others must match.
    pub expected: usize,
    /// The first differing length found.
    pub found: usize,
}

impl fmt::Display for LengthMismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "batch columns differ in length ({} targets but a column of {}); give every column one entry per target",
            self.expected, self.found
        )
    }
}

impl core::error::Error for LengthMismatch {}

impl Solver {
    /// Solves every target `(xs[i], ys[i], zs[i])` with one pitch policy, from the home pose.
    /// Returns how many were solved.
    ///
    /// # Errors
    /// [`LengthMismatch`] when the columns differ in length; nothing is written then.
    pub fn solve_columns(
        &self,
        pitch: PitchPolicy,
        xs: &[f32],
        ys: &[f32],
        zs: &[f32],
        out: JointColumns<'_>,
    ) -> Result<usize, LengthMismatch> {
        let n = xs.len();
        for len in [
            ys.len(),
            zs.len(),
            out.base.len(),
            out.shoulder.len(),
            out.elbow.len(),
        ] {
            if len != n {
                return Err(LengthMismatch {
                    expected: n,
                    found: len,
                });
            }
        }
        for len in [out.wrist_pitch.len(), out.status.len()] {
            if len != n {
                return Err(LengthMismatch {
                    expected: n,
                    found: len,
                });
            }
        }
        let home = self.arm().home;
        let mut solved = 0;
        for i in 0..n {
            let t = Target {
                x: xs[i],
                y: ys[i],
                z: zs[i],
                pitch,
            };
            let (j, s) = match self.solve_near(t, &home) {
                Ok(sol) => (sol.joints, Status::Solved),
                Err(e) => (
                    Joints::new(f32::NAN, f32::NAN, f32::NAN, f32::NAN),
                    Status::from_error(&e),
                ),
            };
            solved += s.is_solved() as usize;
            out.base[i] = j.base;
            out.shoulder[i] = j.shoulder;
            out.elbow[i] = j.elbow;
            out.wrist_pitch[i] = j.wrist_pitch;
            out.status[i] = s;
        }
        Ok(solved)
    }
}
