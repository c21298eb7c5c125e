//! What a program is made of, in the crate's units (cm, rad): waypoints, how each is reached, and
//! the limits the moves keep to. No names and no allocation: the file layer
//! (`program::file`, feature `program`) keeps the names and turns degrees into these.

use crate::joints::Pose;
use crate::kinematics::target::Target;
use crate::math::deg;
use crate::motion::{DEFAULT_SPEED_DPS, Limits};

/// How the arm travels from the previous waypoint to this one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "lowercase")
)]
pub enum MoveKind {
    /// Joint space: every joint turns from its old angle to its new one along one trapezoidal
    /// profile, all arriving together. The tip's path is a curve.
    #[default]
    Joint,
    /// A straight line of the tool tip in Cartesian space, its pitch, wrist roll and gripper
    /// turning evenly along it; the joints come from IK at every point.
    Line,
}

impl MoveKind {
    /// The name the file uses: `joint` or `line`.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Joint => "joint",
            Self::Line => "line",
        }
    }
}

/// Where a waypoint puts the arm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Goal {
    /// A tool-tip target (cm, with its pitch policy), solved by IK near the previous waypoint's
    /// pose; the wrist roll and gripper (rad) given, or else kept from the previous waypoint (the
    /// first waypoint keeps the arm's held ones, [`crate::Arm::home`]).
    Tip {
        /// The target.
        target: Target,
        /// Wrist roll (rad), if this waypoint sets it.
        wrist_roll: Option<f32>,
        /// Gripper (rad), if this waypoint sets it.
        gripper: Option<f32>,
    },
    /// All six joint angles (rad).
    Pose(Pose),
}

/// One step of a program: where to go, how, and how long to stay.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Waypoint {
    /// Where the arm goes.
    pub goal: Goal,
    /// How it gets there from the previous waypoint. The first waypoint is always reached by the
    /// slow joint move of the safe start, whatever this says.
    pub kind: MoveKind,
    /// How long the arm stays there once it has arrived (s, at least 0).
    pub dwell_s: f32,
}

/// The slowest speed a safe start runs at (°/s): the move from wherever the arm is to the
/// program's first waypoint is capped at this, a third of [`DEFAULT_SPEED_DPS`].
pub const SAFE_START_SPEED_DPS: f32 = 30.0;

/// The acceleration cap of the safe start (°/s²).
pub const SAFE_START_ACCEL_DPS2: f32 = 60.0;

/// The acceleration every joint gets unless a program says otherwise (°/s²): up to the default
/// 90 °/s in half a second.
pub const DEFAULT_ACCEL_DPS2: f32 = 180.0;

/// The tool tip's top speed along a straight line unless a program says otherwise (cm/s).
pub const DEFAULT_LINE_SPEED_CM_S: f32 = 5.0;

/// The tool tip's top acceleration along a straight line unless a program says otherwise
/// (cm/s²).
pub const DEFAULT_LINE_ACCEL_CM_S2: f32 = 20.0;

/// The limits a program's moves keep to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanLimits {
    /// Per-joint speed (rad/s) and acceleration (rad/s²), [`crate::Joint::ALL`] order. An
    /// infinite acceleration means none.
    pub joints: Limits,
    /// Tool-tip speed along a line (cm/s).
    pub line_speed: f32,
    /// Tool-tip acceleration along a line (cm/s²).
    pub line_accel: f32,
}

impl Default for PlanLimits {
    /// [`DEFAULT_SPEED_DPS`], [`DEFAULT_ACCEL_DPS2`], [`DEFAULT_LINE_SPEED_CM_S`],
    /// [`DEFAULT_LINE_ACCEL_CM_S2`].
    fn default() -> Self {
        Self::uniform_degrees(
            f32::from(DEFAULT_SPEED_DPS),
            DEFAULT_ACCEL_DPS2,
            DEFAULT_LINE_SPEED_CM_S,
            DEFAULT_LINE_ACCEL_CM_S2,
        )
    }
}

impl PlanLimits {
    /// The same speed (°/s) and acceleration (°/s²) for every joint, and the line's (cm/s, cm/s²).
    #[must_use]
    pub fn uniform_degrees(
        speed_dps: f32,
        accel_dps2: f32,
        line_cm_s: f32,
        line_cm_s2: f32,
    ) -> Self {
        Self {
            joints: Limits::from_speeds([deg(speed_dps); 6]).with_accel([deg(accel_dps2); 6]),
            line_speed: line_cm_s,
            line_accel: line_cm_s2,
        }
    }

    /// These limits, no faster than the safe start's ([`SAFE_START_SPEED_DPS`],
    /// [`SAFE_START_ACCEL_DPS2`]).
    #[must_use]
    pub fn safe_start(&self) -> Limits {
        let mut l = self.joints;
        for v in &mut l.max_speed {
            *v = v.min(deg(SAFE_START_SPEED_DPS));
        }
        for a in &mut l.max_accel {
            *a = a.min(deg(SAFE_START_ACCEL_DPS2));
        }
        l
    }

    /// Whether every number is usable: the joints' as [`Limits::validate`] has them, the line's
    /// positive and finite.
    #[must_use]
    pub fn is_valid(&self) -> bool {
        let line_ok = |v: f32| v.is_finite() && v > 0.0;
        self.joints.validate().is_ok() && line_ok(self.line_speed) && line_ok(self.line_accel)
    }
}
