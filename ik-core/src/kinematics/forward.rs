//! Forward kinematics: every joint frame and the tool tip.

use crate::arm::Arm;
use crate::joints::Joints;
use crate::math::{PI, sin_cos, wrap_angle};

/// A point and orientation in the base frame (cm). `x_axis` runs along the link, `y_axis` is the
/// pitch joints' horizontal axis (yaw-rotated +y), `z_axis = x_axis × y_axis`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Frame {
    /// Origin (cm).
    pub origin: [f32; 3],
    /// Unit vector along the link.
    pub x_axis: [f32; 3],
    /// Unit vector along the pitch axes.
    pub y_axis: [f32; 3],
    /// Unit vector completing the right-handed frame.
    pub z_axis: [f32; 3],
}

impl Frame {
    /// The same frame rolled by `angle` (rad) about its own x axis (the wrist roll).
    #[must_use]
    pub fn rolled(&self, angle: f32) -> Self {
        let (s, c) = sin_cos(angle);
        let y = self.y_axis;
        let z = self.z_axis;
        Self {
            origin: self.origin,
            x_axis: self.x_axis,
            y_axis: [
                c * y[0] + s * z[0],
                c * y[1] + s * z[1],
                c * y[2] + s * z[2],
            ],
            z_axis: [
                c * z[0] - s * y[0],
                c * z[1] - s * y[1],
                c * z[2] - s * y[2],
            ],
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
        self.tool.origin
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
        let horizontal = [c1, s1, 0.0];
        let y_axis = [-s1, c1, 0.0];
        let up = [0.0, 0.0, 1.0];
        let link_frame = |origin: [f32; 3], elevation: f32| {
            let (s, c) = sin_cos(elevation);
            let x = [c * c1, c * s1, s];
            // x × y for y = (−s1, c1, 0).
            let z = [-s * c1, -s * s1, c];
            Frame {
                origin,
                x_axis: x,
                y_axis,
                z_axis: z,
            }
        };
        let advance = |f: &Frame, len: f32| {
            let o = f.origin;
            let x = f.x_axis;
            [o[0] + len * x[0], o[1] + len * x[1], o[2] + len * x[2]]
        };
        let base = Frame {
            origin: [0.0; 3],
            x_axis: horizontal,
            y_axis,
            z_axis: up,
        };
        let a2 = joints.shoulder;
        let a3 = a2 + joints.elbow;
        let a4 = a3 + joints.wrist_pitch;
        let shoulder = link_frame([0.0, 0.0, self.base_height], a2);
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
