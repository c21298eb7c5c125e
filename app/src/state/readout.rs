//! A request solved on the arm: the pose reached ([`Reached`]), or why there is none
//! ([`Problem`]), as the readouts show it ([`Readout`], [`Solved`]).

use core::fmt;

use ik_core::{Arm, Branch, IkError, Joints, Pose, ServoError};

use super::Request;

/// A target reached: the pose and what follows from it. Radians inside; the readouts show
/// degrees, the link sends centidegrees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reached {
    /// All six joints (rad): the solution with the arm's held wrist roll and gripper.
    pub pose: Pose,
    /// The six servo pulse widths (µs), base first.
    pub pulses_us: [f32; 6],
    /// The solution branch.
    pub branch: Branch,
    /// The tool pitch reached (rad).
    pub pitch: f32,
    /// Where forward kinematics puts the tool tip for these joints (cm): the round trip.
    pub tip_cm: [f32; 3],
}

impl Reached {
    /// The four active joints (rad), for solving the next target near this one and for drawing.
    #[must_use]
    pub const fn joints(&self) -> Joints {
        self.pose.joints
    }
}

/// Why the current request has no pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Problem {
    /// ik-core found no pose.
    Ik(IkError),
    /// A pose was found but a servo cannot take it (a calibration that disagrees with the limits).
    Servo(ServoError),
}

impl Problem {
    /// A stable machine-readable name, for tests and styling.
    #[must_use]
    pub const fn code(&self) -> &'static str {
        match self {
            Self::Ik(e) => e.code(),
            Self::Servo(_) => "servo",
        }
    }
}

/// In the page's language: ik-core's own words (which the CLI and the firmware's console print)
/// said again from the catalogs, with the same numbers, so the English is ik-core's exactly.
impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use crate::i18n::{joint_name, number, t, t_with};
        use ik_core::math::to_deg;
        let text = match *self {
            Self::Ik(IkError::NotFinite) => t("ik.not_finite"),
            Self::Ik(IkError::OutOfReach {
                distance_cm,
                max_reach_cm,
            }) => t_with(
                "ik.out_of_reach",
                &[
                    ("distance", &number(distance_cm, 2)),
                    ("reach", &number(max_reach_cm, 2)),
                ],
            ),
            Self::Ik(IkError::TooClose {
                distance_cm,
                min_reach_cm,
            }) => t_with(
                "ik.too_close",
                &[
                    ("distance", &number(distance_cm, 2)),
                    ("reach", &number(min_reach_cm, 2)),
                ],
            ),
            Self::Ik(IkError::PitchInfeasible { pitch, nearest }) => t_with(
                "ik.pitch_infeasible",
                &[
                    ("pitch", &number(to_deg(pitch), 1)),
                    ("nearest", &number(to_deg(nearest), 1)),
                ],
            ),
            Self::Ik(IkError::JointLimit {
                joint,
                angle,
                min,
                max,
            }) => t_with(
                "ik.joint_limit",
                &[
                    ("joint", &joint_name(joint)),
                    ("angle", &number(to_deg(angle), 1)),
                    ("min", &number(to_deg(min), 1)),
                    ("max", &number(to_deg(max), 1)),
                ],
            ),
            Self::Servo(ServoError::NotFinite { joint }) => {
                t_with("ik.servo_not_finite", &[("joint", &joint_name(joint))])
            }
            Self::Servo(ServoError::PulseOutOfRange {
                joint,
                pulse_us,
                min_us,
                max_us,
            }) => t_with(
                "ik.servo_pulse",
                &[
                    ("joint", &joint_name(joint)),
                    ("pulse", &number(pulse_us, 1)),
                    ("min", &number(min_us, 0)),
                    ("max", &number(max_us, 0)),
                ],
            ),
            // A reason a newer ik-core adds, in its own (English) words until the catalogs have it.
            Self::Ik(e) => e.to_string(),
            Self::Servo(e) => e.to_string(),
        };
        f.write_str(&text)
    }
}

/// What the readouts show: the last pose that worked, and what is wrong with the current request.
///
/// An unreachable target keeps the previous pose on display (marked stale) rather than blanking
/// it, so the numbers do not flicker while a value is being typed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Readout {
    /// The last reachable request's pose; `None` until one has been reached.
    pub pose: Option<Reached>,
    /// Why the current request has no pose; `None` when `pose` is its pose.
    pub problem: Option<Problem>,
}

impl Readout {
    /// The readout after solving `request`, starting from `previous` (the readout before it).
    ///
    /// Solves near the last pose ([`Arm::solve_near`], from home before there is one), so that
    /// moving the target never flips the arm to another branch it does not need: the arm on
    /// screen moves the way the real one would be streamed.
    #[must_use]
    pub fn next(previous: Option<&Readout>, arm: &Arm, request: &Request) -> Self {
        let last = previous.and_then(|r| r.pose);
        let near = last.map_or(arm.home.joints, |p| p.joints());
        match solve_near(arm, request, &near) {
            Ok(pose) => Self {
                pose: Some(pose),
                problem: None,
            },
            Err(problem) => Self {
                pose: last,
                problem: Some(problem),
            },
        }
    }

    /// Whether the current request is reachable.
    #[must_use]
    pub fn is_reachable(&self) -> bool {
        self.problem.is_none()
    }
}

/// A readout with the arm it was solved on.
///
/// When the arm changes (the arm panel), the last pose belongs to another arm: its angles, tip and
/// pulses say nothing about the new one. So the new arm solves the target afresh, from its home
/// pose, exactly as ik-core's [`Arm::solve`] does, and shows no stale pose when it cannot reach.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solved {
    /// The arm.
    pub arm: Arm,
    /// What the readouts show for it.
    pub readout: Readout,
}

impl Solved {
    /// The readout for `request` on `arm`, continuing from `previous` when that was the same arm.
    #[must_use]
    pub fn next(previous: Option<&Solved>, arm: &Arm, request: &Request) -> Self {
        let previous = previous.filter(|p| p.arm == *arm).map(|p| &p.readout);
        Self {
            arm: *arm,
            readout: Readout::next(previous, arm, request),
        }
    }
}

/// How far the tool tip of `pose` lies from the target of `request` (cm); `None` while a target
/// box does not hold a number. About zero when the pose reaches the target; for a stale pose,
/// how far the arm falls short.
#[must_use]
pub fn distance_to_target(pose: &Reached, request: &Request) -> Option<f32> {
    let target = [request.x, request.y, request.z];
    if !target.iter().all(|v| v.is_finite()) {
        return None;
    }
    let squares: f32 = (0..3).map(|k| (pose.tip_cm[k] - target[k]).powi(2)).sum();
    Some(squares.sqrt())
}

/// Solves one request on `arm` and turns the result into display units.
///
/// # Errors
/// The [`Problem`] when ik-core finds no pose or a servo cannot take it.
pub fn solve(arm: &Arm, request: &Request) -> Result<Reached, Problem> {
    solve_near(arm, request, &arm.home.joints)
}

/// Solves one request on `arm` for the pose nearest `near`, in display units.
///
/// # Errors
/// The [`Problem`] when ik-core finds no pose or a servo cannot take it.
pub fn solve_near(arm: &Arm, request: &Request, near: &Joints) -> Result<Reached, Problem> {
    let solution = arm
        .solve_near(request.target(), near)
        .map_err(Problem::Ik)?;
    let pulses_us = arm.pulses_us(&solution.joints).map_err(Problem::Servo)?;
    Ok(Reached {
        pose: arm.held(solution.joints),
        pulses_us,
        branch: solution.branch,
        pitch: solution.pitch,
        tip_cm: arm.tip(&solution.joints),
    })
}
