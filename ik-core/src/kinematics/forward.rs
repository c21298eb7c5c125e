//! Forward kinematics: every joint frame and the tool tip.
//!
//! Frames are glam [`Vec3`]s (the geometry reads as the formulas do); points leave the crate as
//! `[f32; 3]`, the type targets and tips have everywhere else.

use glam::Vec3;

use crate::arm::Arm;
use crate::joints::Joints;
use crate::math::{PI, sin_cos, wrap_angle};

/// A point and orientation in the base frame (cm). `x_axis` runs along the link, `y_axis` is the
/// pitch joints' horizontal axis (yaw-rotated +y), `z_axis = x_axis × y_axis`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Frame {
    /// Origin (cm).
    pub origin: Vec3,
    /// Unit vector along the link.
    pub x_axis: Vec3,
    /// Unit vector along the pitch axes.
    pub y_axis: Vec3,
    /// Unit vector completing the right-handed frame.
    pub z_axis: Vec3,
}

impl Frame {
    /// The same frame rolled by `angle` (rad) about its own x axis (the wrist roll).
    #[must_use]
    pub fn rolled(&self, angle: f32) -> Self {
        let (s, c) = sin_cos(angle);
        let (y, z) = (self.y_axis, self.z_axis);
        Self {
            y_axis: c * y + s * z,
            z_axis: c * z - s * y,
            ..*self
        }
    }
}

/// Every frame of a pose, base to tool tip.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Chain {
    /// Base on the table, turned by the base yaw.
    pub base: Frame,
    /// Shoulder axis, upper arm along x.
    pub shoulder: Frame,
    /// Elbow axis, forearm along x.
    pub elbow: Frame,
    /// Wrist pitch axis, hand along x (roll 0).
    pub wrist: Frame,
    /// Tool tip, same orientation as the hand.
    pub tool: Frame,
}

impl Chain {
    /// The tool-tip position (cm).
    #[must_use]
    pub fn tip(&self) -> [f32; 3] {
        self.tool.origin.to_array()
    }

    /// The five frames in order, base first.
    #[must_use]
    pub fn frames(&self) -> [Frame; 5] {
        [self.base, self.shoulder, self.elbow, self.wrist, self.tool]
    }
}

impl Arm {
    /// Forward kinematics: every joint frame and the tool tip for a pose.
    #[must_use]
    pub fn forward(&self, joints: &Joints) -> Chain {
        let (s1, c1) = sin_cos(joints.base);
        let horizontal = Vec3::new(c1, s1, 0.0);
        let y_axis = Vec3::new(-s1, c1, 0.0);
        // A link raised by `elevation` in the vertical plane through `horizontal`; its z axis is
        // x × y, written out (the same vector, without the cross product's rounding).
        let link_frame = |origin: Vec3, elevation: f32| {
            let (s, c) = sin_cos(elevation);
            Frame {
                origin,
                x_axis: c * horizontal + s * Vec3::Z,
                y_axis,
                z_axis: c * Vec3::Z - s * horizontal,
            }
        };
        let advance = |f: &Frame, len: f32| f.origin + len * f.x_axis;
        let base = Frame {
            origin: Vec3::ZERO,
            x_axis: horizontal,
            y_axis,
            z_axis: Vec3::Z,
        };
        let a2 = joints.shoulder;
        let a3 = a2 + joints.elbow;
        let a4 = a3 + joints.wrist_pitch;
        let shoulder = link_frame(Vec3::new(0.0, 0.0, self.base_height), a2);
        let elbow = link_frame(advance(&shoulder, self.l1), a3);
        let wrist = link_frame(advance(&elbow, self.l2), a4);
        let tool = Frame {
            origin: advance(&wrist, self.l3),
            ..wrist
        };
        Chain {
            base,
            shoulder,
            elbow,
            wrist,
            tool,
        }
    }

    /// The tool pitch of a pose (rad), as [`crate::PitchPolicy`] defines it: measured pointing away
    /// from the base axis. When the tip lies behind the base axis (the arm reaching over its
    /// shoulder) that is 180° minus the joint sum θ2 + θ3 + θ4.
    #[must_use]
    pub fn tool_pitch(&self, joints: &Joints) -> f32 {
        let tip = self.tip(joints);
        let (s1, c1) = sin_cos(joints.base);
        let outward = tip[0] * c1 + tip[1] * s1;
        let sum = joints.shoulder + joints.elbow + joints.wrist_pitch;
        if outward < 0.0 {
            wrap_angle(PI - sum)
        } else {
            wrap_angle(sum)
        }
    }

    /// The tool-tip position (cm) for a pose; the same as `forward(joints).tip()`.
    #[must_use]
    pub fn tip(&self, joints: &Joints) -> [f32; 3] {
        self.forward(joints).tip()
    }
}
