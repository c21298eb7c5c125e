//! Joint names and joint-space poses.

use core::fmt;

use crate::math::{deg, to_deg, wrap_angle};

/// One of the arm's six servos, base first.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Joint {
    /// Base yaw, about the vertical axis (θ1).
    Base,
    /// Shoulder pitch (θ2).
    Shoulder,
    /// Elbow pitch (θ3).
    Elbow,
    /// Wrist pitch (θ4).
    WristPitch,
    /// Wrist roll, about the tool axis; held during IK.
    WristRoll,
    /// Gripper; held during IK.
    Gripper,
}

impl Joint {
    /// All six joints in channel order.
    pub const ALL: [Joint; 6] = [
        Joint::Base,
        Joint::Shoulder,
        Joint::Elbow,
        Joint::WristPitch,
        Joint::WristRoll,
        Joint::Gripper,
    ];

    /// Channel index, 0 (base) to 5 (gripper).
    #[must_use]
    pub const fn index(self) -> usize {
        self as usize
    }

    /// Human name, as used in messages ("base", "wrist pitch", …).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Joint::Base => "base",
            Joint::Shoulder => "shoulder",
            Joint::Elbow => "elbow",
            Joint::WristPitch => "wrist pitch",
            Joint::WristRoll => "wrist roll",
            Joint::Gripper => "gripper",
        }
    }

    /// Identifier without spaces ("wrist_pitch"), as used in files and URDF joint names.
    #[must_use]
    pub const fn key(self) -> &'static str {
        match self {
            Joint::Base => "base",
            Joint::Shoulder => "shoulder",
            Joint::Elbow => "elbow",
            Joint::WristPitch => "wrist_pitch",
            Joint::WristRoll => "wrist_roll",
            Joint::Gripper => "gripper",
        }
    }
}

impl fmt::Display for Joint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The four active joint angles (rad), base first. See the crate docs for the zero and sign of each.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Joints {
    /// θ1: base yaw; 0 faces +x, positive turns toward +y.
    pub base: f32,
    /// θ2: shoulder; angle of the upper arm above the horizontal, 90° is upright.
    pub shoulder: f32,
    /// θ3: elbow; forearm relative to the upper arm, 0 is straight, positive bends upward.
    pub elbow: f32,
    /// θ4: wrist pitch; hand relative to the forearm, 0 is straight, positive bends upward.
    pub wrist_pitch: f32,
}

impl Joints {
    /// Joints from radians.
    #[must_use]
    pub const fn new(base: f32, shoulder: f32, elbow: f32, wrist_pitch: f32) -> Self {
        Self {
            base,
            shoulder,
            elbow,
            wrist_pitch,
        }
    }

    /// Joints from degrees.
    #[must_use]
    pub fn from_degrees(d: [f32; 4]) -> Self {
        Self::new(deg(d[0]), deg(d[1]), deg(d[2]), deg(d[3]))
    }

    /// The four angles in radians, base first.
    #[must_use]
    pub const fn to_array(self) -> [f32; 4] {
        [self.base, self.shoulder, self.elbow, self.wrist_pitch]
    }

    /// The four angles in degrees, base first.
    #[must_use]
    pub fn to_degrees(self) -> [f32; 4] {
        self.to_array().map(to_deg)
    }

    /// The tool pitch these joints give: θ2 + θ3 + θ4, the hand's elevation above the horizontal,
    /// measured in the arm's own vertical plane (facing the base yaw).
    #[must_use]
    pub fn tool_pitch(self) -> f32 {
        wrap_angle(self.shoulder + self.elbow + self.wrist_pitch)
    }

    /// Whether all four angles are finite.
    #[must_use]
    pub fn is_finite(self) -> bool {
        self.to_array().iter().all(|a| a.is_finite())
    }

    /// Squared joint-space distance to `other` (rad²), base yaw taken the short way round.
    /// Used to pick the solution nearest the previous pose.
    #[must_use]
    pub fn distance_squared(self, other: Joints) -> f32 {
        let d0 = wrap_angle(self.base - other.base);
        let d1 = self.shoulder - other.shoulder;
        let d2 = self.elbow - other.elbow;
        let d3 = self.wrist_pitch - other.wrist_pitch;
        d0 * d0 + d1 * d1 + d2 * d2 + d3 * d3
    }
}

/// All six joint angles (rad): the four active joints that IK solves ([`Joints`]) and the wrist
/// roll and gripper it holds. Motion, the servo calibration, the wire conversion, the page and
/// the firmware all pass poses as this one type; [`Pose::to_array`] gives them in
/// [`Joint::ALL`] order for per-joint loops.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Pose {
    /// The four active joints.
    pub joints: Joints,
    /// Wrist roll (rad), about the tool axis.
    pub wrist_roll: f32,
    /// Gripper (rad).
    pub gripper: f32,
}

impl Pose {
    /// A pose from its active joints and the two held ones (rad).
    #[must_use]
    pub const fn new(joints: Joints, wrist_roll: f32, gripper: f32) -> Self {
        Self {
            joints,
            wrist_roll,
            gripper,
        }
    }

    /// Six angles (rad) in [`Joint::ALL`] order.
    #[must_use]
    pub const fn from_array(a: [f32; 6]) -> Self {
        Self::new(Joints::new(a[0], a[1], a[2], a[3]), a[4], a[5])
    }

    /// Six angles (°) in [`Joint::ALL`] order.
    #[must_use]
    pub fn from_degrees(d: [f32; 6]) -> Self {
        Self::from_array(d.map(deg))
    }

    /// The six angles (rad) in [`Joint::ALL`] order.
    #[must_use]
    pub const fn to_array(self) -> [f32; 6] {
        let j = self.joints;
        [
            j.base,
            j.shoulder,
            j.elbow,
            j.wrist_pitch,
            self.wrist_roll,
            self.gripper,
        ]
    }

    /// The six angles (°) in [`Joint::ALL`] order.
    #[must_use]
    pub fn to_degrees(self) -> [f32; 6] {
        self.to_array().map(to_deg)
    }

    /// One joint's angle (rad).
    #[must_use]
    pub const fn get(self, joint: Joint) -> f32 {
        self.to_array()[joint.index()]
    }

    /// This pose with one joint at `angle` (rad).
    #[must_use]
    pub const fn with(self, joint: Joint, angle: f32) -> Self {
        let mut a = self.to_array();
        a[joint.index()] = angle;
        Self::from_array(a)
    }

    /// This pose with new active joints (an IK solution), the wrist roll and gripper kept.
    #[must_use]
    pub const fn with_joints(self, joints: Joints) -> Self {
        Self { joints, ..self }
    }

    /// Whether all six angles are finite.
    #[must_use]
    pub fn is_finite(self) -> bool {
        self.to_array().iter().all(|a| a.is_finite())
    }
}

impl From<[f32; 6]> for Pose {
    fn from(a: [f32; 6]) -> Self {
        Self::from_array(a)
    }
}

impl From<Pose> for [f32; 6] {
    fn from(p: Pose) -> Self {
        p.to_array()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pose_orders_its_joints_as_joint_all() {
        let p = Pose::from_degrees([10.0, 20.0, 30.0, 40.0, 50.0, 60.0]);
        for (i, joint) in Joint::ALL.iter().enumerate() {
            assert!((to_deg(p.get(*joint)) - 10.0 * (i + 1) as f32).abs() < 1e-4);
        }
        assert_eq!(p.joints.to_degrees()[3], p.to_degrees()[3]);
        let moved = p.with(Joint::Gripper, 0.5).with_joints(Joints::default());
        assert_eq!(moved.gripper, 0.5);
        assert_eq!(moved.wrist_roll, p.wrist_roll);
        assert_eq!(moved.joints, Joints::default());
        assert_eq!(Pose::from(p.to_array()), p);
        assert!(!p.with(Joint::Elbow, f32::NAN).is_finite());
    }
}
