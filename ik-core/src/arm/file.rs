//! The arm as a file: the JSON (or any serde format) that `--arm FILE` reads, in cm and degrees.

use serde::{Deserialize, Serialize};

use super::{Arm, ArmError, JointLimit};
use crate::joints::{Joint, Joints};
use crate::math::{deg, to_deg};
use crate::servo::{Calibration, ServoChannel};

/// One servo channel's calibration as written in a file.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoFile {
    /// Pulse width (µs) at which the joint reads 0°.
    pub pulse_at_zero_us: f32,
    /// Pulse change per degree (µs/°).
    pub us_per_deg: f32,
    /// The servo turns the joint the negative way.
    #[serde(default)]
    pub reversed: bool,
    /// Narrowest accepted pulse (µs).
    pub min_us: f32,
    /// Widest accepted pulse (µs).
    pub max_us: f32,
}

/// One joint as written in a file.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointFile {
    /// Lower limit (°).
    pub min_deg: f32,
    /// Upper limit (°).
    pub max_deg: f32,
    /// Home angle (°); for wrist roll and gripper, the angle held during IK.
    pub home_deg: f32,
    /// The servo on this joint.
    pub servo: ServoFile,
}

/// The whole arm as written in a file. Convert with `Arm::try_from` (validates) and `ArmFile::from`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmFile {
    /// Shoulder axis height above the base origin (cm).
    pub base_height_cm: f32,
    /// Upper arm length L1 (cm).
    pub l1_cm: f32,
    /// Forearm length L2 (cm).
    pub l2_cm: f32,
    /// Hand length L3, wrist axis to tool tip (cm).
    pub l3_cm: f32,
    /// Base yaw.
    pub base: JointFile,
    /// Shoulder.
    pub shoulder: JointFile,
    /// Elbow.
    pub elbow: JointFile,
    /// Wrist pitch.
    pub wrist_pitch: JointFile,
    /// Wrist roll.
    pub wrist_roll: JointFile,
    /// Gripper.
    pub gripper: JointFile,
}

impl From<ServoChannel> for ServoFile {
    fn from(s: ServoChannel) -> Self {
        Self {
            pulse_at_zero_us: s.pulse_at_zero_us,
            us_per_deg: s.us_per_deg,
            reversed: s.reversed,
            min_us: s.min_us,
            max_us: s.max_us,
        }
    }
}

impl From<ServoFile> for ServoChannel {
    fn from(s: ServoFile) -> Self {
        Self {
            pulse_at_zero_us: s.pulse_at_zero_us,
            us_per_deg: s.us_per_deg,
            reversed: s.reversed,
            min_us: s.min_us,
            max_us: s.max_us,
        }
    }
}

impl From<&Arm> for ArmFile {
    fn from(arm: &Arm) -> Self {
        let held = [
            arm.home.base,
            arm.home.shoulder,
            arm.home.elbow,
            arm.home.wrist_pitch,
            arm.wrist_roll,
            arm.gripper,
        ];
        let j = |joint: Joint| {
            let i = joint.index();
            JointFile {
                min_deg: to_deg(arm.limits[i].min),
                max_deg: to_deg(arm.limits[i].max),
                home_deg: to_deg(held[i]),
                servo: arm.calibration.channels[i].into(),
            }
        };
        Self {
            base_height_cm: arm.base_height,
            l1_cm: arm.l1,
            l2_cm: arm.l2,
            l3_cm: arm.l3,
            base: j(Joint::Base),
            shoulder: j(Joint::Shoulder),
            elbow: j(Joint::Elbow),
            wrist_pitch: j(Joint::WristPitch),
            wrist_roll: j(Joint::WristRoll),
            gripper: j(Joint::Gripper),
        }
    }
}

impl TryFrom<ArmFile> for Arm {
    type Error = ArmError;

    fn try_from(f: ArmFile) -> Result<Self, ArmError> {
        let joints = [
            f.base,
            f.shoulder,
            f.elbow,
            f.wrist_pitch,
            f.wrist_roll,
            f.gripper,
        ];
        let limits = joints.map(|j| JointLimit::from_degrees(j.min_deg, j.max_deg));
        let channels = joints.map(|j| ServoChannel::from(j.servo));
        let arm = Arm {
            base_height: f.base_height_cm,
            l1: f.l1_cm,
            l2: f.l2_cm,
            l3: f.l3_cm,
            limits,
            calibration: Calibration { channels },
            home: Joints::from_degrees([
                f.base.home_deg,
                f.shoulder.home_deg,
                f.elbow.home_deg,
                f.wrist_pitch.home_deg,
            ]),
            wrist_roll: deg(f.wrist_roll.home_deg),
            gripper: deg(f.gripper.home_deg),
        };
        arm.validate()?;
        Ok(arm)
    }
}

impl Serialize for Arm {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        ArmFile::from(self).serialize(s)
    }
}

impl<'de> Deserialize<'de> for Arm {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let file = ArmFile::deserialize(d)?;
        Arm::try_from(file).map_err(serde::de::Error::custom)
    }
}
