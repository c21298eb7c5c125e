//! Why a target could not be solved.

use core::fmt;

use crate::arm::Joint;
use crate::math::to_deg;

/// The reason a target has no solution. Every unreachable target gets exactly one.
///
/// Lengths are in centimetres and angles in radians (the `Display` text says degrees).
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum IkError {
    /// A coordinate or the requested pitch is NaN or infinite.
    NotFinite,
    /// The target lies farther from the shoulder than the stretched arm reaches.
    OutOfReach {
        /// Distance from the shoulder joint to the target (cm).
        distance_cm: f32,
        /// The arm's largest reach from the shoulder, L1 + L2 + L3 (cm).
        max_reach_cm: f32,
    },
    /// The target lies so close to the shoulder joint that the folded arm cannot get there.
    TooClose {
        /// Distance from the shoulder joint to the target (cm).
        distance_cm: f32,
        /// The smallest distance from the shoulder the arm can reach, given the elbow's range (cm).
        min_reach_cm: f32,
    },
    /// The target is within reach, but not with the requested fixed tool pitch: the wrist would
    /// land beyond the stretched arm or inside the folded one.
    PitchInfeasible {
        /// The requested tool pitch (rad).
        pitch: f32,
        /// The reaching pitch nearest the requested one (rad).
        nearest: f32,
    },
    /// Every geometric solution needs a joint beyond its limits.
    JointLimit {
        /// The joint that would leave its range.
        joint: Joint,
        /// The angle it would need (rad).
        angle: f32,
        /// Its lower limit (rad).
        min: f32,
        /// Its upper limit (rad).
        max: f32,
    },
}

impl IkError {
    /// A short, stable, machine-readable name for the reason (`"out_of_reach"`, …).
    #[must_use]
    pub const fn code(&self) -> &'static str {
        match self {
            Self::NotFinite => "not_finite",
            Self::OutOfReach { .. } => "out_of_reach",
            Self::TooClose { .. } => "too_close",
            Self::PitchInfeasible { .. } => "pitch_infeasible",
            Self::JointLimit { .. } => "joint_limit",
        }
    }
}

impl fmt::Display for IkError {
    /// `{}` for people at a screen; `{:#}` in plain ASCII ("deg" for "°") for a serial console.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let d = crate::arm::degree_sign(f);
        match *self {
            Self::NotFinite => f.write_str(
                "target is not a finite number (NaN or infinity); give x, y, z in cm and the pitch in degrees as ordinary numbers",
            ),
            Self::OutOfReach { distance_cm, max_reach_cm } => write!(
                f,
                "target is {distance_cm:.2} cm from the shoulder, beyond the arm's reach of {max_reach_cm:.2} cm; move it closer"
            ),
            Self::TooClose { distance_cm, min_reach_cm } => write!(
                f,
                "target is {distance_cm:.2} cm from the shoulder, inside the {min_reach_cm:.2} cm the folded arm cannot reach; move it away from the shoulder"
            ),
            Self::PitchInfeasible { pitch, nearest } => write!(
                f,
                "tool pitch {:.1}{d} cannot reach this target; the nearest pitch that can is {:.1}{d} (or use auto pitch)",
                to_deg(pitch),
                to_deg(nearest),
            ),
            Self::JointLimit { joint, angle, min, max } => write!(
                f,
                "{} would need {:.1}{d}, outside its range {:.1}{d} to {:.1}{d}; pick another target or pitch, or widen the limit",
                joint.name(),
                to_deg(angle),
                to_deg(min),
                to_deg(max)
            ),
        }
    }
}

impl core::error::Error for IkError {}
