//! Each measured row of an experiment with the joints it was commanded: the rows a calibration
//! fits and the error model predicts, and the rows left out with the reason.
//!
//! A row's commanded joints are its recorded `joints_deg` when it has them; else the IK solution
//! of its target on the arm given, with the solver's default auto pitch (nearest straight down) —
//! what `reachlab solve` would have sent.

use core::fmt;
use std::vec::Vec;

use crate::arm::Arm;
use crate::joints::Joints;
use crate::lab::data::Experiment;
use crate::{IkError, Solver, Target};

/// Where a row's commanded joints came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Commanded {
    /// The row's own `joints_deg`.
    Recorded,
    /// The IK solution of its target (auto pitch, nearest straight down).
    Solved,
}

/// One measured row ready to fit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observation {
    /// The row's `no`.
    pub no: u64,
    /// The commanded joints (rad).
    pub commanded: Joints,
    /// Where they came from.
    pub source: Commanded,
    /// The measured tip (cm).
    pub actual_cm: [f32; 3],
}

/// A row the fit leaves out, and why.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Skipped {
    /// Not measured yet (no actual position).
    NotMeasured {
        /// The row's `no`.
        no: u64,
    },
    /// No joints recorded, and the arm cannot reach its target.
    Unreachable {
        /// The row's `no`.
        no: u64,
        /// The solver's reason.
        error: IkError,
    },
}

impl fmt::Display for Skipped {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotMeasured { no } => write!(f, "row {no}: not measured yet, left out"),
            Self::Unreachable { no, error } => write!(
                f,
                "row {no}: no joints recorded and its target cannot be solved on this arm ({error}); record j1_deg..j4_deg or give the arm it ran on with --arm"
            ),
        }
    }
}

/// The experiment's measured rows with their commanded joints, and the rows left out.
#[must_use]
pub fn observations(arm: &Arm, experiment: &Experiment) -> (Vec<Observation>, Vec<Skipped>) {
    let solver = Solver::new(arm);
    let mut kept = Vec::new();
    let mut skipped = Vec::new();
    for m in &experiment.rows {
        let Some(actual_cm) = m.actual_cm else {
            skipped.push(Skipped::NotMeasured { no: m.no });
            continue;
        };
        let (commanded, source) = match m.joints_deg {
            Some(d) => (Joints::from_degrees(d), Commanded::Recorded),
            None => {
                let [x, y, z] = m.target_cm;
                match solver.solve_near(Target::new(x, y, z), &arm.home.joints) {
                    Ok(s) => (s.joints, Commanded::Solved),
                    Err(error) => {
                        skipped.push(Skipped::Unreachable { no: m.no, error });
                        continue;
                    }
                }
            }
        };
        kept.push(Observation {
            no: m.no,
            commanded,
            source,
            actual_cm,
        });
    }
    (kept, skipped)
}
