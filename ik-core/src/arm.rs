//! The arm's geometry, joint limits, servo calibration and home pose.

use core::fmt;

pub use crate::joints::Joint;
use crate::joints::{Joints, Pose};
use crate::math::{deg, to_deg};
use crate::servo::Calibration;

pub mod sag;

pub use sag::{Masses, Sag, SagProblem};

/// A joint's allowed range (rad), `min ≤ max`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimit {
    /// Lowest allowed angle (rad).
    pub min: f32,
    /// Highest allowed angle (rad).
    pub max: f32,
}

/// Slack on limit checks (rad, about 0.057°), so a pose exactly on a limit is not rejected over
/// rounding. It is this large because f32 inverse kinematics near a straight elbow is
/// ill-conditioned: a wrist distance off by one rounding step (about 2e-6 cm at 24 cm) moves the
/// elbow angle by up to about 6e-4 rad (the tip stays exact), and the shoulder with it; property
/// tests found poses on the shoulder's 0° limit solved 5.3e-5 rad past it. A hobby servo's
/// resolution is about 0.1°.
pub const LIMIT_SLACK: f32 = 1e-3;

impl JointLimit {
    /// A range from radians.
    #[must_use]
    pub const fn new(min: f32, max: f32) -> Self {
        Self { min, max }
    }

    /// A range from degrees.
    #[must_use]
    pub fn from_degrees(min_deg: f32, max_deg: f32) -> Self {
        Self::new(deg(min_deg), deg(max_deg))
    }

    /// Whether `angle` (rad) lies in the range (with [`LIMIT_SLACK`]).
    #[inline]
    #[must_use]
    pub fn contains(&self, angle: f32) -> bool {
        angle >= self.min - LIMIT_SLACK && angle <= self.max + LIMIT_SLACK
    }

    /// How far outside the range `angle` lies (rad); 0 inside.
    #[inline]
    #[must_use]
    pub fn excess(&self, angle: f32) -> f32 {
        (self.min - angle).max(angle - self.max).max(0.0)
    }
}

/// A tabletop arm with four active joints (base yaw, shoulder, elbow, wrist pitch) plus wrist roll
/// and gripper.
///
/// Lengths in centimetres, angles in radians. The base frame has its origin on the table at the
/// centre of the base, z up. The shoulder axis is `base_height` above it, on the base's yaw axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arm {
    /// Height of the shoulder axis above the base frame's origin, d0 (cm).
    pub base_height: f32,
    /// Upper arm, shoulder to elbow, L1 (cm).
    pub l1: f32,
    /// Forearm, elbow to wrist, L2 (cm).
    pub l2: f32,
    /// Hand, wrist pitch axis to tool tip, L3 (cm).
    pub l3: f32,
    /// Allowed range of each of the six joints, in [`Joint::ALL`] order.
    pub limits: [JointLimit; 6],
    /// Pulse-width mapping of each servo.
    pub calibration: Calibration,
    /// The pose the arm starts from and returns to, all six joints: its four active joints are the
    /// default "previous pose" for solving, and its wrist roll and gripper are held during IK
    /// ([`Arm::held`]).
    pub home: Pose,
    /// Gravity sag of the pitch joints, compensated where joints become pulses
    /// ([`Arm::servo_pose`]); [`Sag::NONE`] for a rigid arm.
    pub sag: Sag,
}

/// Shortest link length an arm may have (cm).
pub const MIN_LENGTH_CM: f32 = 0.1;

/// Longest link length, and highest base, an arm may have (cm): far past any tabletop arm, and
/// within what the wire's configuration carries (0.1 mm steps in a `u16`, up to 655 cm).
pub const MAX_LENGTH_CM: f32 = 500.0;

/// Largest magnitude a joint limit may have (°): what the wire's centidegrees (an `i16`) carry.
pub const MAX_LIMIT_DEG: f32 = 327.0;

/// Widest pulse a servo channel may be configured for (µs): the 20 ms servo period.
pub const MAX_PULSE_US: f32 = 20_000.0;

/// Largest servo gain (µs per degree) the wire carries (thousandths in a `u16`).
pub const MAX_US_PER_DEG: f32 = 65.535;

/// Largest magnitude of a servo's pulse at 0° (µs) the wire carries (an `i16`).
pub const MAX_PULSE_AT_ZERO_US: f32 = 32_767.0;

/// What is wrong with a joint's range.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum LimitProblem {
    /// An end is NaN or infinite.
    NotFinite,
    /// The lower end lies above the upper one.
    Reversed,
    /// The ends are more than a full turn (360°) apart: a pose would have two angles.
    WiderThanTurn,
    /// An end lies beyond ±[`MAX_LIMIT_DEG`].
    TooLarge,
}

/// An arm description that cannot work. Each says which number is wrong and what would do.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum ArmError {
    /// A length is not a finite number of centimetres within its bounds: links
    /// [`MIN_LENGTH_CM`]–[`MAX_LENGTH_CM`], the base height 0–[`MAX_LENGTH_CM`].
    InvalidLength {
        /// Which length ("l1", "base_height", …).
        name: &'static str,
        /// The value given (cm).
        value: f32,
    },
    /// A joint's range is not usable.
    InvalidLimit {
        /// The joint.
        joint: Joint,
        /// Lower end given (rad).
        min: f32,
        /// Upper end given (rad).
        max: f32,
        /// What is wrong with it.
        problem: LimitProblem,
    },
    /// A servo channel's numbers are not usable: µs per degree not in (0, [`MAX_US_PER_DEG`]],
    /// the pulse at 0° beyond ±[`MAX_PULSE_AT_ZERO_US`], or the pulse range not
    /// `0 ≤ min_us < max_us ≤` [`MAX_PULSE_US`].
    InvalidServo {
        /// The channel.
        joint: Joint,
    },
    /// A joint limit maps to a pulse its servo cannot take: the limits ask for more travel than
    /// the servo has, or the calibration is off.
    LimitBeyondServo(crate::servo::ServoError),
    /// The home pose, or a held angle, lies outside the joint's range.
    HomeOutsideLimits {
        /// The joint.
        joint: Joint,
    },
    /// The gravity sag's numbers are not usable.
    Sag(SagProblem),
}

/// The degree sign, or " deg" in the ASCII rendering (`{:#}`) the firmware's console uses.
pub(crate) fn degree_sign(f: &fmt::Formatter<'_>) -> &'static str {
    if f.alternate() { " deg" } else { "°" }
}

/// The micro sign in "µs", or "us" in the ASCII rendering (`{:#}`).
pub(crate) fn micro_s(f: &fmt::Formatter<'_>) -> &'static str {
    if f.alternate() { "us" } else { "µs" }
}

impl fmt::Display for ArmError {
    /// `{}` for people at a screen (°, µs); `{:#}` in plain ASCII for a serial console.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let d = degree_sign(f);
        match *self {
            Self::InvalidLength { name, value } => {
                let lowest = if name == "base_height" {
                    0.0
                } else {
                    MIN_LENGTH_CM
                };
                f.write_fmt(format_args!("arm length {name} = "))?;
                // 3e38 and 1e-25 as written, not as forty digits.
                if value != 0.0 && !(1e-3..1e6).contains(&value.abs()) {
                    write!(f, "{value:e}")?;
                } else {
                    write!(f, "{value}")?;
                }
                write!(f, " cm is not usable; give {lowest} to {MAX_LENGTH_CM} cm")
            }
            Self::InvalidLimit {
                joint,
                min,
                max,
                problem,
            } => {
                let (lo, hi) = (to_deg(min), to_deg(max));
                match problem {
                    LimitProblem::NotFinite => write!(
                        f,
                        "{joint} limits are not finite numbers; give both in degrees"
                    ),
                    LimitProblem::Reversed => write!(
                        f,
                        "{joint} lower limit {lo:.1}{d} lies above its upper limit {hi:.1}{d}; give min no greater than max"
                    ),
                    LimitProblem::WiderThanTurn => write!(
                        f,
                        "{joint} limits {lo:.1}{d} to {hi:.1}{d} span {:.1}{d}, more than a full turn; narrow them to at most 360{d}",
                        hi - lo
                    ),
                    LimitProblem::TooLarge => write!(
                        f,
                        "{joint} limits {lo:.1}{d} to {hi:.1}{d} reach beyond +-{MAX_LIMIT_DEG}{d}; give angles within that"
                    ),
                }
            }
            Self::InvalidServo { joint } => {
                let us = micro_s(f);
                write!(
                    f,
                    "{joint} servo calibration is not usable; us_per_deg must be above 0 and at most {MAX_US_PER_DEG}, pulse_at_zero_us within +-{MAX_PULSE_AT_ZERO_US}, and 0 <= min_us < max_us <= {MAX_PULSE_US} {us}"
                )
            }
            Self::LimitBeyondServo(e) => {
                // The formatter passes on `{:#}`: the inner error renders ASCII when this one does.
                fmt::Display::fmt(&e, f)
            }
            Self::HomeOutsideLimits { joint } => write!(
                f,
                "home pose puts the {joint} outside its limits; move the home angle into the range"
            ),
            Self::Sag(p) => fmt::Display::fmt(&p, f),
        }
    }
}

impl core::error::Error for ArmError {}

impl Default for Arm {
    fn default() -> Self {
        Self::paper()
    }
}

impl Arm {
    /// The paper's arm: d0 = 11 cm, L1 = 12 cm, L2 = 12 cm, L3 = 12.5 cm, on 0°–180° hobby servos.
    ///
    /// The base height follows from the paper's Table I, whose target (0, 0, 47.5) is the arm fully
    /// upright: 47.5 − (12 + 12 + 12.5) = 11 cm. Each servo's 180° travel is mounted to give:
    ///
    /// | joint | range | servo at 90° (1500 µs) means |
    /// |---|---|---|
    /// | base | −90° … 90° | facing +x |
    /// | shoulder | 0° … 180° | upper arm upright |
    /// | elbow | −90° … 90° | forearm in line with the upper arm |
    /// | wrist pitch | −90° … 90° | hand in line with the forearm |
    /// | wrist roll | −90° … 90° | jaws level |
    /// | gripper | 0° … 180° | half open |
    ///
    /// Home is all six servos at 1500 µs: the arm upright.
    #[must_use]
    pub fn paper() -> Self {
        let half = JointLimit::from_degrees(-90.0, 90.0);
        let full = JointLimit::from_degrees(0.0, 180.0);
        Self {
            base_height: 11.0,
            l1: 12.0,
            l2: 12.0,
            l3: 12.5,
            limits: [half, full, half, half, half, full],
            calibration: Calibration::paper(),
            home: Pose::new(Joints::from_degrees([0.0, 90.0, 0.0, 0.0]), 0.0, deg(90.0)),
            sag: Sag::NONE,
        }
    }

    /// The limit of one joint.
    #[must_use]
    pub fn limit(&self, joint: Joint) -> JointLimit {
        self.limits[joint.index()]
    }

    /// Longest reach from the shoulder, L1 + L2 + L3 (cm).
    #[must_use]
    pub fn max_reach(&self) -> f32 {
        self.l1 + self.l2 + self.l3
    }

    /// Checks that the description can work: the one set of rules every way in (the page's arm
    /// panel and file import, the CLI's `--arm`, the firmware's configuration, the URDF) applies.
    ///
    /// # Errors
    /// The first problem found, as an [`ArmError`].
    pub fn validate(&self) -> Result<(), ArmError> {
        for (name, value) in [("l1", self.l1), ("l2", self.l2), ("l3", self.l3)] {
            if !(MIN_LENGTH_CM..=MAX_LENGTH_CM).contains(&value) {
                return Err(ArmError::InvalidLength { name, value });
            }
        }
        if !(0.0..=MAX_LENGTH_CM).contains(&self.base_height) {
            return Err(ArmError::InvalidLength {
                name: "base_height",
                value: self.base_height,
            });
        }
        for joint in Joint::ALL {
            let l = self.limit(joint);
            if let Some(problem) = limit_problem(l) {
                return Err(ArmError::InvalidLimit {
                    joint,
                    min: l.min,
                    max: l.max,
                    problem,
                });
            }
            let s = &self.calibration.channels[joint.index()];
            let ok = s.us_per_deg.is_finite()
                && s.us_per_deg > 0.0
                && s.us_per_deg <= MAX_US_PER_DEG
                && s.pulse_at_zero_us.is_finite()
                && s.pulse_at_zero_us.abs() <= MAX_PULSE_AT_ZERO_US
                && s.min_us.is_finite()
                && s.max_us.is_finite()
                && s.min_us >= 0.0
                && s.min_us < s.max_us
                && s.max_us <= MAX_PULSE_US;
            if !ok {
                return Err(ArmError::InvalidServo { joint });
            }
            // The mapping is linear: both ends inside the pulse range put every angle between
            // them inside it.
            for end in [l.min, l.max] {
                s.pulse_us(joint, end).map_err(ArmError::LimitBeyondServo)?;
            }
        }
        let held = self.home.to_array();
        for joint in Joint::ALL {
            if !self.limit(joint).contains(held[joint.index()]) {
                return Err(ArmError::HomeOutsideLimits { joint });
            }
        }
        self.sag.validate(self).map_err(ArmError::Sag)
    }

    /// The one limit check, for every way a pose arrives (IK, a joint move, the wire, the
    /// page): every joint of `pose` inside its range, within [`LIMIT_SLACK`]. Returns the pose
    /// moved exactly onto the range (a joint the solver placed a hair past a limit lands on it,
    /// so its servo gets the end pulse), or the first joint outside as
    /// [`crate::IkError::JointLimit`].
    ///
    /// # Errors
    /// [`crate::IkError::JointLimit`] naming the joint, the angle and its range.
    pub fn check_limits(&self, pose: &Pose) -> Result<Pose, crate::IkError> {
        let mut angles = pose.to_array();
        for joint in Joint::ALL {
            let l = self.limit(joint);
            let angle = &mut angles[joint.index()];
            if !l.contains(*angle) {
                return Err(crate::IkError::JointLimit {
                    joint,
                    angle: *angle,
                    min: l.min,
                    max: l.max,
                });
            }
            *angle = angle.clamp(l.min, l.max);
        }
        Ok(Pose::from_array(angles))
    }

    /// An IK solution's pose: its four joints with the wrist roll and gripper held during IK.
    #[must_use]
    pub const fn held(&self, joints: Joints) -> Pose {
        self.home.with_joints(joints)
    }

    /// Servo pulse widths (µs) for an IK solution's joints, with wrist roll and gripper at the
    /// held angles ([`Arm::held`]), the gravity sag compensated ([`Arm::servo_pose`]); for any
    /// other pose, [`Arm::pose_pulses_us`].
    ///
    /// # Errors
    /// [`crate::servo::ServoError`] when an angle maps outside a servo's pulse range (with sag,
    /// a pose on a limit may be told a little past it).
    pub fn pulses_us(&self, joints: &Joints) -> Result<[f32; 6], crate::servo::ServoError> {
        self.pose_pulses_us(self.held(*joints))
    }

    /// Servo pulse widths (µs) that land the arm at `pose`: the servo mapping of
    /// [`Arm::servo_pose`].
    ///
    /// # Errors
    /// [`crate::servo::ServoError`] when an angle maps outside a servo's pulse range.
    pub fn pose_pulses_us(&self, pose: Pose) -> Result<[f32; 6], crate::servo::ServoError> {
        self.calibration.pulses_us(self.servo_pose(pose))
    }
}

/// What is wrong with a range, if anything.
fn limit_problem(l: JointLimit) -> Option<LimitProblem> {
    if !(l.min.is_finite() && l.max.is_finite()) {
        return Some(LimitProblem::NotFinite);
    }
    if l.min > l.max {
        return Some(LimitProblem::Reversed);
    }
    // A range wider than a full turn has no single angle per pose.
    if l.max - l.min > 2.0 * core::f32::consts::PI + LIMIT_SLACK {
        return Some(LimitProblem::WiderThanTurn);
    }
    let bound = deg(MAX_LIMIT_DEG) + LIMIT_SLACK;
    if l.min < -bound || l.max > bound {
        return Some(LimitProblem::TooLarge);
    }
    None
}

#[cfg(feature = "serde")]
mod file;
#[cfg(feature = "serde")]
pub use file::{
    ARM_FILE_VERSION, ArmFile, ArmFileVersion, JointFile, NewerVersion, ServoFile, check_version,
};

#[cfg(test)]
mod tests {
    use super::*;
    use std::format;

    #[test]
    fn each_refusal_names_its_cause() {
        let mut arm = Arm::paper();
        arm.l1 = 3e38;
        assert_eq!(
            format!("{}", arm.validate().unwrap_err()),
            "arm length l1 = 3e38 cm is not usable; give 0.1 to 500 cm"
        );
        arm.l1 = 1e-25;
        assert!(format!("{}", arm.validate().unwrap_err()).contains("l1 = 1e-25 cm"));
        let mut arm = Arm::paper();
        arm.base_height = -1.0;
        assert!(format!("{}", arm.validate().unwrap_err()).contains("give 0 to 500 cm"));
        // Wider than a turn: that reason, in degrees, or in ASCII for the console.
        let mut arm = Arm::paper();
        arm.limits[4] = JointLimit::from_degrees(-200.0, 200.0);
        arm.calibration.channels[4].us_per_deg = 1.0;
        let e = arm.validate().unwrap_err();
        assert_eq!(
            format!("{e}"),
            "wrist roll limits -200.0° to 200.0° span 400.0°, more than a full turn; narrow them to at most 360°"
        );
        assert_eq!(
            format!("{e:#}"),
            "wrist roll limits -200.0 deg to 200.0 deg span 400.0 deg, more than a full turn; narrow them to at most 360 deg"
        );
        // Beyond what the wire carries.
        arm.limits[4] = JointLimit::from_degrees(100.0, 330.0);
        arm.calibration.channels[4].pulse_at_zero_us = 1500.0 - 215.0;
        let e = arm.validate().unwrap_err();
        assert!(
            matches!(
                e,
                ArmError::InvalidLimit {
                    problem: LimitProblem::TooLarge,
                    ..
                }
            ),
            "{e}"
        );
        // A limit the servo cannot reach.
        let mut arm = Arm::paper();
        arm.limits[0] = JointLimit::from_degrees(-100.0, 90.0);
        let e = arm.validate().unwrap_err();
        assert!(matches!(e, ArmError::LimitBeyondServo(_)), "{e}");
        assert!(format!("{e:#}").is_ascii());
        // A servo beyond the wire's numbers.
        let mut arm = Arm::paper();
        arm.calibration.channels[2].max_us = 20_001.0;
        assert_eq!(
            arm.validate(),
            Err(ArmError::InvalidServo {
                joint: Joint::Elbow
            })
        );
        assert_eq!(Arm::paper().validate(), Ok(()));
    }
}
