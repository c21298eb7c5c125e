//! Joint angle ↔ servo pulse width, for all six channels.
//!
//! A hobby servo turns to an angle set by the width of a pulse repeated every 20 ms. Each channel's
//! mapping is linear:
//!
//! ```text
//! pulse_us = pulse_at_zero_us + direction · us_per_deg · angle_deg
//! ```
//!
//! where `pulse_at_zero_us` is the pulse at which the *joint* (not the servo) reads 0°, and
//! `direction` is −1 when the servo is mounted so that its positive rotation turns the joint negative.
//! The paper's servos map 0°–180° onto 500–2500 µs, so 11.11 µs per degree.

use core::fmt;

use crate::joints::{Joint, Pose};
use crate::math::{deg, to_deg};

/// How one servo channel turns joint angles into pulse widths.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServoChannel {
    /// Pulse width (µs) at which the joint is at 0°.
    pub pulse_at_zero_us: f32,
    /// Pulse change per degree of joint rotation (µs/°), positive.
    pub us_per_deg: f32,
    /// `true` when the servo's positive direction turns the joint negative.
    pub reversed: bool,
    /// Narrowest pulse the servo accepts (µs).
    pub min_us: f32,
    /// Widest pulse the servo accepts (µs).
    pub max_us: f32,
}

/// A pulse or angle that a servo channel cannot take.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum ServoError {
    /// The angle or pulse is NaN or infinite.
    NotFinite {
        /// The channel it was meant for.
        joint: Joint,
    },
    /// The pulse this angle maps to lies outside what the servo accepts.
    PulseOutOfRange {
        /// The channel.
        joint: Joint,
        /// The pulse width the angle maps to (µs).
        pulse_us: f32,
        /// Narrowest accepted pulse (µs).
        min_us: f32,
        /// Widest accepted pulse (µs).
        max_us: f32,
    },
}

impl fmt::Display for ServoError {
    /// `{}` for people at a screen; `{:#}` in plain ASCII for a serial console.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let us = crate::arm::micro_s(f);
        let dash = if f.alternate() { " to " } else { "–" };
        match *self {
            Self::NotFinite { joint } => {
                write!(f, "{joint} servo: angle or pulse is not a finite number")
            }
            Self::PulseOutOfRange {
                joint,
                pulse_us,
                min_us,
                max_us,
            } => write!(
                f,
                "{joint} servo: pulse {pulse_us:.1} {us} is outside its range {min_us:.0}{dash}{max_us:.0} {us}; check the joint limits against the servo calibration"
            ),
        }
    }
}

impl core::error::Error for ServoError {}

/// Tolerance on the pulse range (µs), so an angle on a joint limit never fails on rounding. It covers
/// the IK's limit slack ([`crate::arm::LIMIT_SLACK`], 1e-3 rad ≈ 0.64 µs on a standard servo);
/// pulses inside it are clamped onto the range, a change below the 1.22 µs step of the firmware's
/// PWM.
const PULSE_SLACK_US: f32 = 0.7;

impl ServoChannel {
    /// A standard 500–2500 µs, 180° servo whose joint reads 0° at `pulse_at_zero_us`.
    #[must_use]
    pub const fn standard(pulse_at_zero_us: f32) -> Self {
        Self {
            pulse_at_zero_us,
            us_per_deg: 2000.0 / 180.0,
            reversed: false,
            min_us: 500.0,
            max_us: 2500.0,
        }
    }

    fn signed_us_per_rad(&self) -> f32 {
        let s = self.us_per_deg * (180.0 / core::f32::consts::PI);
        if self.reversed { -s } else { s }
    }

    /// Pulse width (µs) for a joint angle (rad).
    ///
    /// # Errors
    /// [`ServoError`] when the angle is not finite or maps outside `min_us..=max_us`.
    pub fn pulse_us(&self, joint: Joint, angle: f32) -> Result<f32, ServoError> {
        if !angle.is_finite() {
            return Err(ServoError::NotFinite { joint });
        }
        let pulse_us = self.pulse_at_zero_us + self.signed_us_per_rad() * angle;
        if pulse_us < self.min_us - PULSE_SLACK_US || pulse_us > self.max_us + PULSE_SLACK_US {
            return Err(ServoError::PulseOutOfRange {
                joint,
                pulse_us,
                min_us: self.min_us,
                max_us: self.max_us,
            });
        }
        Ok(pulse_us.clamp(self.min_us, self.max_us))
    }

    /// Joint angle (rad) that a pulse width (µs) commands.
    ///
    /// # Errors
    /// [`ServoError`] when the pulse is not finite or outside `min_us..=max_us`.
    pub fn angle(&self, joint: Joint, pulse_us: f32) -> Result<f32, ServoError> {
        if !pulse_us.is_finite() {
            return Err(ServoError::NotFinite { joint });
        }
        if pulse_us < self.min_us - PULSE_SLACK_US || pulse_us > self.max_us + PULSE_SLACK_US {
            return Err(ServoError::PulseOutOfRange {
                joint,
                pulse_us,
                min_us: self.min_us,
                max_us: self.max_us,
            });
        }
        Ok((pulse_us - self.pulse_at_zero_us) / self.signed_us_per_rad())
    }

    /// The joint-angle range (rad) this servo can cover, lowest first.
    #[must_use]
    pub fn angle_range(&self) -> (f32, f32) {
        let a = (self.min_us - self.pulse_at_zero_us) / self.signed_us_per_rad();
        let b = (self.max_us - self.pulse_at_zero_us) / self.signed_us_per_rad();
        if a <= b { (a, b) } else { (b, a) }
    }
}

/// The six channels' calibration, base first.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Calibration {
    /// One mapping per servo, in [`Joint::ALL`] order.
    pub channels: [ServoChannel; 6],
}

impl Calibration {
    /// The paper's arm: six standard servos. The base, elbow, wrist pitch and wrist roll read 0° at
    /// their 90° mid-point (1500 µs); the shoulder reads 0° (horizontal) at its 0° end (500 µs), so
    /// it covers 0°–180°; the gripper's angle is the servo's own (0° at 500 µs).
    #[must_use]
    pub const fn paper() -> Self {
        Self {
            channels: [
                ServoChannel::standard(1500.0),
                ServoChannel::standard(500.0),
                ServoChannel::standard(1500.0),
                ServoChannel::standard(1500.0),
                ServoChannel::standard(1500.0),
                ServoChannel::standard(500.0),
            ],
        }
    }

    /// Pulse widths (µs) for a pose, base first.
    ///
    /// # Errors
    /// The first channel whose angle is not finite or maps outside its pulse range.
    pub fn pulses_us(&self, pose: Pose) -> Result<[f32; 6], ServoError> {
        let angles = pose.to_array();
        let mut out = [0.0; 6];
        for (i, joint) in Joint::ALL.iter().enumerate() {
            out[i] = self.channels[i].pulse_us(*joint, angles[i])?;
        }
        Ok(out)
    }

    /// The pose (rad) six pulse widths (µs, base first) command.
    ///
    /// # Errors
    /// The first channel whose pulse is not finite or outside its range.
    pub fn pose(&self, pulses_us: [f32; 6]) -> Result<Pose, ServoError> {
        let mut out = [0.0; 6];
        for (i, joint) in Joint::ALL.iter().enumerate() {
            out[i] = self.channels[i].angle(*joint, pulses_us[i])?;
        }
        Ok(Pose::from_array(out))
    }
}

/// Degrees to pulse for quick use at a human interface: `pulse_us` for an angle in degrees.
///
/// # Errors
/// As [`ServoChannel::pulse_us`].
pub fn pulse_us_for_degrees(
    channel: &ServoChannel,
    joint: Joint,
    angle_deg: f32,
) -> Result<f32, ServoError> {
    channel.pulse_us(joint, deg(angle_deg))
}

/// Pulse to degrees, for readouts.
///
/// # Errors
/// As [`ServoChannel::angle`].
pub fn degrees_for_pulse_us(
    channel: &ServoChannel,
    joint: Joint,
    pulse_us: f32,
) -> Result<f32, ServoError> {
    channel.angle(joint, pulse_us).map(to_deg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_home_is_all_mid_pulses() {
        let c = Calibration::paper();
        let home = [0.0, deg(90.0), 0.0, 0.0, 0.0, deg(90.0)];
        let p = c.pulses_us(Pose::from_array(home)).unwrap();
        for (i, us) in p.iter().enumerate() {
            assert!((us - 1500.0).abs() < 1e-3, "channel {i}: {us}");
        }
    }

    #[test]
    fn round_trip_and_reversed() {
        let mut ch = ServoChannel::standard(1500.0);
        ch.reversed = true;
        let us = ch.pulse_us(Joint::Elbow, deg(30.0)).unwrap();
        assert!((us - (1500.0 - 30.0 * 2000.0 / 180.0)).abs() < 1e-2);
        let back = ch.angle(Joint::Elbow, us).unwrap();
        assert!((to_deg(back) - 30.0).abs() < 1e-4);
        assert!(ch.angle_range().0 < ch.angle_range().1);
    }

    #[test]
    fn rejects_out_of_range_and_nan() {
        let ch = ServoChannel::standard(1500.0);
        assert!(matches!(
            ch.pulse_us(Joint::Base, deg(95.0)),
            Err(ServoError::PulseOutOfRange { .. })
        ));
        assert_eq!(
            ch.pulse_us(Joint::Base, f32::NAN),
            Err(ServoError::NotFinite { joint: Joint::Base })
        );
        assert!(ch.angle(Joint::Base, 2600.0).is_err());
        // Exactly at the end is fine.
        assert_eq!(ch.pulse_us(Joint::Base, deg(90.0)).unwrap(), 2500.0);
    }
}
