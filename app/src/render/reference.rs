//! The reference scene the browser tests render offscreen and compare with stored images
//! (`tests/e2e/render.test.mjs`, `tests/e2e/reference/`).
//!
//! Everything is fixed: the paper arm in a fixed pose, a fixed camera (not a [`View`] preset, so
//! that retuning the presets leaves the references alone), a fixed size, a fixed ring of envelope dots
//! (not computed), no trail, ghost or device arm, nothing that depends on time. [`Pose::Moved`] is a visibly different pose the
//! test renders too, to prove that the comparison can fail.
//!
//! In the test-only wasm build (feature `test-hooks`; the shipped page has no such export),
//! `renderReference(pose)` (exported to the page's JS module) starts a renderer on a canvas of
//! its own, draws [`scene`] offscreen and returns the pixels.
//!
//! [`View`]: super::View

use std::rc::Rc;

use ik_core::{Arm, Joints};

use super::camera::Camera;
use super::scene::{EnvelopeDot, Scene, srgb};

/// Width of the reference image (px).
pub const WIDTH: u32 = 320;
/// Height of the reference image (px).
pub const HEIGHT: u32 = 240;

/// The camera: three-quarter view from the front left, close enough that the arm fills much of
/// the picture in both poses.
pub const CAMERA: Camera = Camera {
    yaw: -0.9,
    pitch: 0.45,
    distance: 62.0,
    focus: [12.0, 0.0, 15.0],
};

/// The poses the test renders.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pose {
    /// The pose the stored reference images show.
    Reference,
    /// A clearly different pose: turned to the right instead of the left, reaching higher.
    Moved,
}

impl Pose {
    /// Both poses.
    pub const ALL: [Self; 2] = [Self::Reference, Self::Moved];

    /// The name the page's JS passes (`"reference"`, `"moved"`).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Reference => "reference",
            Self::Moved => "moved",
        }
    }

    /// The pose with that [`name`](Self::name).
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }

    /// Base, shoulder, elbow, wrist pitch.
    fn joints(self) -> Joints {
        match self {
            Self::Reference => Joints::from_degrees([30.0, 60.0, -40.0, -60.0]),
            Self::Moved => Joints::from_degrees([-50.0, 100.0, -70.0, 0.0]),
        }
    }
}

/// The scene for `pose`: the paper arm there, its tool tip marked as a reached target.
#[must_use]
pub fn scene(pose: Pose) -> Scene {
    let arm = Arm::paper();
    let chain = arm.forward(&pose.joints());
    Scene {
        chain,
        wrist_roll: arm.home.wrist_roll,
        gripper_open: 1.0,
        target: Some(chain.tip()),
        reachable: true,
        held: None,
        ghost: None,
        device: None,
        trail: Vec::new(),
        path: None,
        envelope: ring(),
        camera: CAMERA,
    }
}

/// A fixed ring of envelope dots around the base (radius 20 cm, 8 cm up), coloured round the
/// heatmap's ramp: the camera-facing dots the vertex shader spreads, drawn without any solver so
/// the image depends only on the renderer.
fn ring() -> Rc<[EnvelopeDot]> {
    const DOTS: usize = 24;
    (0..DOTS)
        .map(|k| {
            let a = k as f32 / DOTS as f32 * core::f32::consts::TAU;
            let [r, g, b] = crate::maps::colour(k as f32, (DOTS - 1) as f32);
            EnvelopeDot {
                position: [20.0 * a.cos(), 20.0 * a.sin(), 8.0],
                color: srgb(u32::from(r) << 16 | u32::from(g) << 8 | u32::from(b), 1.0),
            }
        })
        .collect()
}

#[cfg(all(target_arch = "wasm32", feature = "test-hooks"))]
mod hook {
    use js_sys::{Object, Reflect, Uint8Array};
    use wasm_bindgen::prelude::*;

    use super::{HEIGHT, Pose, WIDTH, scene};
    use crate::render::Renderer;

    /// Renders the reference scene in `pose` (`"reference"` or `"moved"`) offscreen on a renderer
    /// of its own (WebGPU when the browser has it, else WebGL2) and resolves to
    /// `{ width, height, backend, rgba }`, `rgba` a `Uint8Array` of RGBA8 rows, top row first.
    /// Rejects with a message saying what went wrong.
    #[wasm_bindgen(js_name = renderReference)]
    pub async fn render_reference(pose: String) -> Result<JsValue, JsValue> {
        let pose = Pose::from_name(&pose).ok_or_else(|| {
            JsValue::from_str(&format!(
                "no reference pose `{pose}`: use \"reference\" or \"moved\""
            ))
        })?;
        let canvas: web_sys::HtmlCanvasElement = web_sys::window()
            .and_then(|w| w.document())
            .ok_or("no document to make a canvas in")?
            .create_element("canvas")?
            .dyn_into()?;
        canvas.set_width(WIDTH);
        canvas.set_height(HEIGHT);
        let fail = |e: crate::render::RenderError| JsValue::from_str(&e.to_string());
        let mut renderer = Renderer::new(canvas).await.map_err(fail)?;
        let image = renderer
            .render_offscreen(&scene(pose), WIDTH, HEIGHT)
            .map_err(fail)?
            .read()
            .await
            .map_err(fail)?;
        let out = Object::new();
        Reflect::set(&out, &"width".into(), &image.width.into())?;
        Reflect::set(&out, &"height".into(), &image.height.into())?;
        Reflect::set(&out, &"backend".into(), &renderer.backend().name().into())?;
        Reflect::set(
            &out,
            &"rgba".into(),
            &Uint8Array::from(image.rgba.as_slice()).into(),
        )?;
        Ok(out.into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::Mesh;

    /// Where `p` lands in normalised device coordinates (x, y in −1..1 when in view).
    fn ndc(p: [f32; 3]) -> [f32; 3] {
        CAMERA
            .view_proj(WIDTH as f32 / HEIGHT as f32)
            .project_point3(p.into())
            .to_array()
    }

    #[test]
    fn names_round_trip() {
        for pose in Pose::ALL {
            assert_eq!(Pose::from_name(pose.name()), Some(pose));
        }
        assert_eq!(Pose::from_name("Reference"), None);
        assert_eq!(Pose::from_name(""), None);
    }

    #[test]
    fn scene_is_fixed() {
        for pose in Pose::ALL {
            let scene = scene(pose);
            assert_eq!(scene, super::scene(pose), "{pose:?} is the same every time");
            assert!(scene.trail.is_empty() && scene.ghost.is_none() && scene.device.is_none());
            assert_eq!(scene.envelope.len(), 24);
            assert_eq!(scene.camera, CAMERA);
        }
    }

    #[test]
    fn the_whole_arm_and_the_ring_are_in_view_in_both_poses() {
        for pose in Pose::ALL {
            let scene = scene(pose);
            let mesh = Mesh::moving(&scene);
            let dots = scene.envelope.iter().map(|d| d.position);
            for position in mesh.triangles.iter().map(|v| v.position).chain(dots) {
                let p = ndc(position);
                assert!(
                    p[0].abs() < 0.95 && p[1].abs() < 0.95 && (0.0..1.0).contains(&p[2]),
                    "{pose:?}: {position:?} lands at {p:?}"
                );
            }
        }
    }

    #[test]
    fn the_moved_pose_is_far_from_the_reference() {
        let a = scene(Pose::Reference).chain;
        let b = scene(Pose::Moved).chain;
        for (p, q) in [
            (a.elbow.origin, b.elbow.origin),
            (a.wrist.origin, b.wrist.origin),
            (a.tool.origin, b.tool.origin),
        ] {
            let on_screen = [ndc(p.to_array()), ndc(q.to_array())];
            let apart =
                (on_screen[0][0] - on_screen[1][0]).hypot(on_screen[0][1] - on_screen[1][1]);
            assert!(apart > 0.15, "{p:?} and {q:?} are {apart} apart on screen");
        }
    }
}
