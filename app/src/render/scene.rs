//! What the renderer draws, as plain data: the [`Scene`] the UI fills every frame, the table it
//! stands on and the numbers along the table's axes, and [`srgb`] for the colours in it.
//!
//! No GPU types and no geometry here: [`Mesh`](super::Mesh) turns a scene into triangles and
//! lines, and the [`Camera`] in it is shared with click picking. Positions are in the base frame
//! (cm, z up), as ik-core's forward kinematics gives them. All of it runs and is tested on the
//! host.

use std::rc::Rc;
use std::sync::Arc;

use ik_core::kinematics::forward::Chain;

use super::camera::Camera;

/// Everything one frame shows. The UI fills it; the renderer only reads it.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The displayed pose's frames, from ik-core's forward kinematics.
    pub chain: Chain,
    /// Wrist roll of the displayed pose (rad).
    pub wrist_roll: f32,
    /// Gripper opening, 0 closed to 1 open (the stage maps the gripper's angle onto its limits).
    pub gripper_open: f32,
    /// The target (cm), if there is one to show.
    pub target: Option<[f32; 3]>,
    /// Whether the target is reachable (green) or not (red).
    pub reachable: bool,
    /// How the target's handle moves it while a pointer holds it (`None`: not held).
    pub held: Option<HandleMove>,
    /// Where the arm is heading, drawn as a faint skeleton while it moves.
    pub ghost: Option<Chain>,
    /// The pose a connected device reports, drawn as a violet skeleton.
    pub device: Option<Chain>,
    /// Recent tip positions, oldest first (cm).
    pub trail: Vec<[f32; 3]>,
    /// A planned program's tool-tip path, start first (cm), while one is planned. Shared, not
    /// copied: the renderer rebuilds its lines only when this is a different list.
    pub path: Option<Arc<[[f32; 3]]>>,
    /// The reachable envelope's rim as dots; empty when it is hidden. Shared, not copied, from
    /// frame to frame.
    pub envelope: Rc<[EnvelopeDot]>,
    /// The camera.
    pub camera: Camera,
}

/// How the target's handle, held by a pointer, moves the target; the view marks which.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HandleMove {
    /// Across the horizontal plane at the target's height: X and Y change.
    Across,
    /// Up and down its plumb line: only Z changes.
    Height,
}

/// One dot of the envelope's point cloud.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvelopeDot {
    /// Where (cm).
    pub position: [f32; 3],
    /// Linear RGBA.
    pub color: [f32; 4],
}

/// The table's extent (cm): x from −`TABLE_X_BACK` to `TABLE_X_FRONT`, y ±`TABLE_Y_HALF`, with
/// the base at the origin.
pub(super) const TABLE_X_BACK: f32 = 30.0;
pub(super) const TABLE_X_FRONT: f32 = 50.0;
pub(super) const TABLE_Y_HALF: f32 = 40.0;

/// The numbers along the table's axes: where each sits (cm, on the table) and its text. Every
/// 10 cm along x and y within the table, and the axis names past the ends.
#[must_use]
pub fn axis_labels() -> Vec<([f32; 3], String)> {
    let mut labels = Vec::new();
    let z = 0.05;
    for x in (-(TABLE_X_BACK as i32) + 10..=(TABLE_X_FRONT as i32) - 10).step_by(10) {
        if x != 0 {
            labels.push(([x as f32, -1.5, z], x.to_string()));
        }
    }
    for y in (-(TABLE_Y_HALF as i32) + 10..=(TABLE_Y_HALF as i32) - 10).step_by(10) {
        if y != 0 {
            labels.push(([-1.5, y as f32, z], y.to_string()));
        }
    }
    labels.push(([TABLE_X_FRONT + 3.0, 0.0, z], "x (cm)".to_owned()));
    labels.push(([0.0, TABLE_Y_HALF + 3.0, z], "y (cm)".to_owned()));
    labels
}

/// An sRGB colour (`0xRRGGBB`) with alpha, as linear RGBA for the shader (which writes to an sRGB
/// target).
#[must_use]
pub fn srgb(hex: u32, alpha: f32) -> [f32; 4] {
    let channel = |shift: u32| {
        let c = ((hex >> shift) & 0xff) as f32 / 255.0;
        // The sRGB transfer function (IEC 61966-2-1).
        if c <= 0.040_45 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    [channel(16), channel(8), channel(0), alpha]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::View;

    #[test]
    fn labels_project_where_picking_finds_them() {
        let labels = axis_labels();
        assert!(labels.iter().any(|(_, t)| t == "x (cm)"));
        assert!(labels.iter().any(|(p, t)| t == "40" && p[0] == 40.0));
        assert!(labels.iter().any(|(p, t)| t == "-30" && p[1] == -30.0));
        let aspect = 1.6;
        for view in [View::Home, View::Front, View::Top] {
            let cam = Camera::preset(view);
            for (point, text) in &labels {
                let Some(ndc) = cam.to_viewport(*point, aspect) else {
                    continue;
                };
                let back = cam.pick_on_plane(ndc, aspect, point[2]).unwrap();
                for k in 0..3 {
                    assert!(
                        (back[k] - point[k]).abs() < 0.05,
                        "{view:?} {text}: {back:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn srgb_ends() {
        assert_eq!(srgb(0x000000, 1.0), [0.0, 0.0, 0.0, 1.0]);
        let white = srgb(0xffffff, 0.5);
        assert!((white[0] - 1.0).abs() < 1e-6 && white[3] == 0.5);
    }
}
