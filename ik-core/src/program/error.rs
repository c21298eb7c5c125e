//! Why a program cannot run: [`PlanError`], found before the first tick, naming the waypoint,
//! where on the way to it, and what to do.

use core::fmt;

use crate::arm::degree_sign;
use crate::error::IkError;
use crate::joints::Joint;
use crate::kinematics::target::Branch;
use crate::math::to_deg;

use super::waypoint::MoveKind;

/// Where a problem was found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Location {
    /// In the program or the limits as a whole.
    Setup,
    /// At the waypoint itself (its pose).
    Waypoint,
    /// On the way to the waypoint.
    Path {
        /// The kind of move ([`MoveKind::Joint`] for the safe start).
        kind: MoveKind,
        /// How far along it (0–1).
        fraction: f32,
        /// The tool tip there (cm).
        point: [f32; 3],
    },
}

/// What is wrong.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Problem {
    /// The program has no waypoints.
    NoWaypoints,
    /// A speed or acceleration limit is not a positive number.
    InvalidLimits,
    /// The pose the arm starts from is not six finite angles.
    StartNotFinite,
    /// No pose reaches the point within the joint limits (or the pose given breaks one).
    Ik(IkError),
    /// A point of the arm would go below the table (z = 0).
    Table {
        /// Which frame: "shoulder", "elbow", "wrist" or "tool tip".
        frame: &'static str,
        /// The lowest it would go (cm, negative): at the point for a waypoint or a line, over the
        /// whole move for a joint move (whose first point below is the location).
        z_cm: f32,
    },
    /// A joint would jump between two neighbouring points of a line: the IK solution changes
    /// branch there or the line passes a singularity (the base axis, the stretched arm).
    Jump {
        /// The joint.
        joint: Joint,
        /// Its jump (rad).
        step: f32,
    },
    /// The line would have to change IK branch (elbow up/down, front/over) on the way.
    BranchChange {
        /// The branch the line starts on.
        from: Branch,
        /// The branch it would need.
        to: Branch,
    },
    /// The buffer the plan is written into holds fewer segments than the program needs.
    Capacity {
        /// Segments needed.
        needed: usize,
    },
}

/// A program refused before it starts: which waypoint (index in the program), where, and why.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanError {
    /// The waypoint (0-based index) being reached when the problem was found.
    pub waypoint: usize,
    /// Where.
    pub location: Location,
    /// What.
    pub problem: Problem,
}

impl PlanError {
    /// A short, stable, machine-readable name for the problem (`"table"`, `"out_of_reach"`, …).
    #[must_use]
    pub const fn code(&self) -> &'static str {
        match self.problem {
            Problem::NoWaypoints => "no_waypoints",
            Problem::InvalidLimits => "invalid_limits",
            Problem::StartNotFinite => "start_not_finite",
            Problem::Ik(e) => e.code(),
            Problem::Table { .. } => "table",
            Problem::Jump { .. } => "joint_jump",
            Problem::BranchChange { .. } => "branch_change",
            Problem::Capacity { .. } => "capacity",
        }
    }
}

impl fmt::Display for Location {
    /// "at the waypoint", or "on the line to it, 40% of the way, at (20.0, 0.0, 3.0) cm".
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::Setup => Ok(()),
            Self::Waypoint => f.write_str("at the waypoint"),
            Self::Path {
                kind,
                fraction,
                point,
            } => {
                let what = match kind {
                    MoveKind::Joint => "joint move",
                    MoveKind::Line => "straight line",
                };
                write!(
                    f,
                    "on the {what} to it, {:.0}% of the way, tool tip at ({:.1}, {:.1}, {:.1}) cm",
                    100.0 * fraction,
                    point[0],
                    point[1],
                    point[2]
                )
            }
        }
    }
}

impl fmt::Display for Problem {
    /// `{}` with °, `{:#}` in ASCII for a serial console.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let d = degree_sign(f);
        match *self {
            Self::NoWaypoints => f.write_str("the program has no waypoints; add at least one"),
            Self::InvalidLimits => f.write_str(
                "a speed or acceleration limit is not a positive number; give degrees per second (and per second squared) above 0",
            ),
            Self::StartNotFinite => f.write_str(
                "the arm's current pose is not six finite angles; read the pose again before starting",
            ),
            Self::Ik(e) => fmt::Display::fmt(&e, f),
            Self::Table { frame, z_cm } => write!(
                f,
                "the {frame} would go below the table ({:.2} cm under it at the lowest); raise the waypoint, or add one above the table to go round",
                -z_cm
            ),
            Self::Jump { joint, step } => write!(
                f,
                "the {joint} would jump {:.1}{d} at once (the solution changes branch, or the line passes the base axis or the stretched arm); use a joint move here, or move the line away",
                to_deg(step.abs())
            ),
            Self::BranchChange { from, to } => write!(
                f,
                "a straight line cannot change from the {from} pose to {to}; use a joint move here, or add a waypoint where the arm can change over"
            ),
            Self::Capacity { needed } => write!(
                f,
                "the plan needs {needed} segments, more than the space given; give a larger buffer or fewer waypoints"
            ),
        }
    }
}

impl fmt::Display for PlanError {
    /// "waypoint 3, on the straight line to it, …: the tool tip would be 1.0 cm below the table;
    /// …" with the waypoint counted from 1 as a person reads the list. The file layer puts the
    /// waypoint's name in front instead.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.location {
            Location::Setup => fmt::Display::fmt(&self.problem, f),
            _ => {
                write!(f, "waypoint {}, {}: ", self.waypoint + 1, self.location)?;
                fmt::Display::fmt(&self.problem, f)
            }
        }
    }
}

impl core::error::Error for PlanError {}
