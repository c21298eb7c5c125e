//! The page's state as plain data: what the form asks for, and what ik-core makes of it.
//!
//! Nothing here knows about Leptos or the DOM, so it is tested on the host like any library code;
//! the components only wire signals to these functions.

use core::fmt;

use ik_core::math::to_deg;
use ik_core::{Arm, Branch, IkError, PitchPolicy, ServoError, Target};

/// How the tool pitch is chosen, as the form's select offers it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PitchMode {
    /// ik-core's auto pitch: the reaching pitch nearest straight down.
    Auto,
    /// Exactly the angle in the pitch box.
    Fixed,
}

impl PitchMode {
    /// The select option's value (`"auto"`, `"fixed"`).
    #[must_use]
    pub const fn key(self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::Fixed => "fixed",
        }
    }

    /// Parses a select option's value; anything unknown is auto.
    #[must_use]
    pub fn from_key(key: &str) -> Self {
        if key == Self::Fixed.key() {
            Self::Fixed
        } else {
            Self::Auto
        }
    }
}

/// The form's contents, parsed. A box that does not hold a number gives NaN, which ik-core then
/// rejects with its own reason ([`IkError::NotFinite`]), so the page never invents messages.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Request {
    /// Target x (cm).
    pub x: f32,
    /// Target y (cm).
    pub y: f32,
    /// Target z (cm).
    pub z: f32,
    /// Pitch policy chosen in the select.
    pub mode: PitchMode,
    /// The pitch box (°); used only when `mode` is [`PitchMode::Fixed`].
    pub pitch_deg: f32,
}

/// A number box's text as a number: NaN when empty or not a number.
#[must_use]
pub fn parse_number(text: &str) -> f32 {
    text.trim().parse().unwrap_or(f32::NAN)
}

impl Request {
    /// The ik-core target this request means.
    #[must_use]
    pub fn target(&self) -> Target {
        let pitch = match self.mode {
            PitchMode::Auto => PitchPolicy::auto(),
            PitchMode::Fixed => PitchPolicy::fixed_degrees(self.pitch_deg),
        };
        Target::new(self.x, self.y, self.z).with_pitch(pitch)
    }
}

/// A solved pose, in the units the page shows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Base, shoulder, elbow, wrist pitch (°).
    pub joints_deg: [f32; 4],
    /// The six servo pulse widths (µs), base first.
    pub pulses_us: [f32; 6],
    /// The solution branch.
    pub branch: Branch,
    /// The tool pitch reached (°).
    pub pitch_deg: f32,
    /// Where forward kinematics puts the tool tip for these joints (cm): the round trip.
    pub tip_cm: [f32; 3],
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

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Ik(e) => e.fmt(f),
            Self::Servo(e) => e.fmt(f),
        }
    }
}

/// What the readouts show: the last pose that worked, and what is wrong with the current request.
///
/// An unreachable target keeps the previous pose on display (marked stale) rather than blanking
/// it, so the numbers do not flicker while a value is being typed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Readout {
    /// The last reachable request's pose; `None` until one has been reached.
    pub pose: Option<Pose>,
    /// Why the current request has no pose; `None` when `pose` is its pose.
    pub problem: Option<Problem>,
}

impl Readout {
    /// The readout after solving `request`, starting from `previous` (the readout before it).
    ///
    /// Solves from the arm's home pose ([`Arm::solve`]), so a target always shows the same joints
    /// whatever was typed before: what `reachlab solve` prints for it.
    #[must_use]
    pub fn next(previous: Option<&Readout>, arm: &Arm, request: &Request) -> Self {
        let last = previous.and_then(|r| r.pose);
        match solve(arm, request) {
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

/// Solves one request on `arm` and turns the result into display units.
///
/// # Errors
/// The [`Problem`] when ik-core finds no pose or a servo cannot take it.
pub fn solve(arm: &Arm, request: &Request) -> Result<Pose, Problem> {
    let solution = arm.solve(request.target()).map_err(Problem::Ik)?;
    let pulses_us = arm.pulses_us(&solution.joints).map_err(Problem::Servo)?;
    Ok(Pose {
        joints_deg: solution.joints.to_degrees(),
        pulses_us,
        branch: solution.branch,
        pitch_deg: to_deg(solution.pitch),
        tip_cm: arm.tip(&solution.joints),
    })
}

/// A value with `decimals` places, without the "-0.00" that rounding a tiny negative gives.
#[must_use]
pub fn fixed(value: f32, decimals: usize) -> String {
    let text = format!("{value:.decimals$}");
    match text.strip_prefix('-') {
        Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_owned(),
        _ => text,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::defaults;

    fn request(x: f32, y: f32, z: f32) -> Request {
        Request {
            x,
            y,
            z,
            mode: PitchMode::Auto,
            pitch_deg: defaults::PITCH_DEG,
        }
    }

    #[test]
    fn opening_target_is_reachable() {
        let arm = Arm::paper();
        let r = Readout::next(
            None,
            &arm,
            &request(defaults::X_CM, defaults::Y_CM, defaults::Z_CM),
        );
        assert!(r.is_reachable());
        let pose = r.pose.unwrap();
        for (got, want) in pose
            .tip_cm
            .iter()
            .zip([defaults::X_CM, defaults::Y_CM, defaults::Z_CM])
        {
            assert!((got - want).abs() < 1e-3, "tip {:?}", pose.tip_cm);
        }
    }

    #[test]
    fn unreachable_keeps_the_last_pose_and_says_why() {
        let arm = Arm::paper();
        let good = Readout::next(None, &arm, &request(20.0, 0.0, 5.0));
        let bad = Readout::next(Some(&good), &arm, &request(60.0, 0.0, 5.0));
        assert_eq!(bad.pose, good.pose);
        let problem = bad.problem.unwrap();
        assert_eq!(problem.code(), "out_of_reach");
        let want = arm.solve(request(60.0, 0.0, 5.0).target()).unwrap_err();
        assert_eq!(problem.to_string(), want.to_string());
        // And back: a reachable target clears the problem.
        let again = Readout::next(Some(&bad), &arm, &request(20.0, 0.0, 5.0));
        assert_eq!(again, good);
    }

    #[test]
    fn unreachable_first_has_no_pose() {
        let r = Readout::next(None, &Arm::paper(), &request(60.0, 0.0, 5.0));
        assert!(r.pose.is_none());
        assert!(!r.is_reachable());
    }

    #[test]
    fn empty_box_is_ik_cores_not_finite() {
        assert!(parse_number("").is_nan());
        assert!(parse_number("abc").is_nan());
        assert_eq!(parse_number(" 12.5 "), 12.5);
        let r = Readout::next(None, &Arm::paper(), &request(parse_number(""), 0.0, 5.0));
        assert_eq!(r.problem.unwrap().code(), "not_finite");
    }

    #[test]
    fn fixed_pitch_uses_the_box() {
        let mut req = request(20.0, 0.0, 5.0);
        req.mode = PitchMode::Fixed;
        req.pitch_deg = -90.0;
        let pose = solve(&Arm::paper(), &req).unwrap();
        assert!((pose.pitch_deg + 90.0).abs() < 1e-3);
        // Straight up cannot reach a point on the table in front of the base.
        req.pitch_deg = 90.0;
        let problem = solve(&Arm::paper(), &req).unwrap_err();
        assert_eq!(problem.code(), "pitch_infeasible");
    }

    #[test]
    fn pitch_mode_keys_round_trip() {
        for mode in [PitchMode::Auto, PitchMode::Fixed] {
            assert_eq!(PitchMode::from_key(mode.key()), mode);
        }
        assert_eq!(PitchMode::from_key("bogus"), PitchMode::Auto);
    }

    #[test]
    fn fixed_has_no_negative_zero() {
        assert_eq!(fixed(-0.001, 2), "0.00");
        assert_eq!(fixed(-0.01, 2), "-0.01");
        assert_eq!(fixed(1500.0, 1), "1500.0");
        assert_eq!(fixed(-12.345_6, 2), "-12.35");
    }
}
