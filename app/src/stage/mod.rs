//! The 3D view's stage: everything the view shows and how it moves, as plain data.
//!
//! A [`Stage`] holds the arm being drawn and where it is heading (an [`Animator`], ik-core's
//! motion code at the firmware's speed), the target marker, the connected device's ghost, the
//! tip's trail ([`trail`]), a planned program's tool-tip path, the envelope's dots and the camera; it turns pointer, wheel and key input into
//! camera moves ([`gestures`]), a click on the table into a new target ([`Pick`]) and a drag of
//! the target's ball or plumb line into a target moved live ([`handle`]); and each frame it hands
//! the renderer one [`Scene`]. No Leptos and no DOM, so all of that is tested on
//! the host.
//!
//! The [`Screen`] draws a stage on the page's canvas with the wgpu renderer, in the wasm build
//! only. The `Viewport` component (`ui/viewport.rs`) owns one of each: its effects push the
//! page's state into the stage, its event handlers forward the canvas's input, and its animation
//! loop calls [`Screen::frame`].

mod animator;
pub mod gestures;
pub mod handle;
mod screen;
pub mod trail;

use std::rc::Rc;
use std::sync::Arc;

use ik_core::{Arm, Joint, Joints, Pose};

pub use self::animator::Animator;
use self::gestures::{Gesture, Pointers};
use self::handle::{Grip, Part};
pub use self::screen::Screen;
use self::trail::Trail;
pub use self::trail::{PROGRAM_TRAIL_POINTS, TRAIL_POINTS};
use crate::render::{Camera, EnvelopeDot, Scene, View};
use crate::state::{Readout, Request, joints_from_sliders};

/// Camera turn per CSS pixel dragged (rad).
const ORBIT_PER_PX: f32 = 0.008;
/// Camera slide per CSS pixel dragged, as a share of its distance.
const PAN_PER_PX: f32 = 0.0015;
/// Zoom per wheel unit: the distance scales by e^(delta × this).
const ZOOM_PER_WHEEL: f64 = 0.0015;
/// Camera turn per arrow key press (rad), and the distance's scale per + press.
const KEY_TURN: f32 = 0.08;
const KEY_ZOOM: f32 = 0.9;

/// Where a click on the table puts the target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Pick {
    /// On the horizontal plane at the target's height: the new X and Y (cm).
    Across([f32; 2]),
    /// On the vertical plane through the base and the target (an alt- or ctrl-click): the new
    /// Z (cm).
    Height(f32),
}

/// What the 3D view shows. See the [module docs](self).
#[derive(Clone, Debug)]
pub struct Stage {
    /// The arm being drawn (the arm panel's).
    arm: Arm,
    camera: Camera,
    animator: Animator,
    /// The target marker (cm); `None` in joint mode or while a box holds no number.
    target: Option<[f32; 3]>,
    reachable: bool,
    /// The pose the connected device reports, if any (its ghost arm).
    device: Option<Joints>,
    /// Recent tip positions (cm), oldest first.
    trail: Trail,
    /// A planned program's tool-tip path (cm), while the Programs panel has one.
    path: Option<Arc<[[f32; 3]]>>,
    /// The envelope's rim dots; empty while hidden.
    envelope: Rc<[EnvelopeDot]>,
    /// Whether the arm has been put on a first pose (it jumps there; later poses animate).
    placed: bool,
    pointers: Pointers,
    /// The target's handle while a pointer holds it: that pointer's id, and the grip.
    grip: Option<(i32, Grip)>,
    /// Whether anything drawn changed since the last [`Stage::drawn`].
    changed: bool,
}

impl Stage {
    /// `arm` standing at its home pose, seen from the opening view.
    #[must_use]
    pub fn new(arm: Arm) -> Self {
        Self {
            arm,
            camera: Camera::preset(View::Home),
            animator: Animator::new(arm.home),
            target: None,
            reachable: true,
            device: None,
            trail: Trail::new(TRAIL_POINTS),
            path: None,
            envelope: Rc::from([]),
            placed: false,
            pointers: Pointers::default(),
            grip: None,
            changed: true,
        }
    }

    /// Draws `arm` from now on, at once; the old arm's trail goes with it.
    pub fn set_arm(&mut self, arm: Arm) {
        if self.arm != arm {
            self.arm = arm;
            self.trail.clear();
            self.changed = true;
        }
    }

    /// Target mode: the marker at the request's target, and the arm heading for the readout's
    /// pose. The first pose is jumped to (the page opens with the arm on its target); an
    /// unreachable target leaves the arm where it is (the readout's pose is then the old one).
    pub fn follow_target(&mut self, request: &Request, readout: &Readout) {
        let target = [request.x, request.y, request.z];
        self.target = target.iter().all(|v| v.is_finite()).then_some(target);
        self.reachable = readout.is_reachable();
        if let (Some(pose), true) = (readout.pose, readout.is_reachable()) {
            // The solution's whole pose: its wrist roll and gripper are the arm's held ones, so
            // a hand a program turned or opened goes back to them.
            if self.placed {
                self.animator.aim(&pose.pose);
            } else {
                self.animator.jump(&pose.pose);
                self.placed = true;
            }
        }
        self.changed = true;
    }

    /// Joint mode: no marker, and the arm put straight on the sliders' angles (°, each brought
    /// into its limits); no trail.
    pub fn follow_sliders(&mut self, degrees: [f32; 4]) {
        self.target = None;
        self.grip = None;
        let joints = joints_from_sliders(&self.arm, degrees);
        // The sliders set the four active joints; the hand is the arm's held one, as IK's.
        self.animator.jump(&self.arm.home.with_joints(joints));
        self.placed = true;
        self.trail.clear();
        self.changed = true;
    }

    /// A pose the Programs panel holds: no target marker; the arm put on a playing program's
    /// sample at once (the trajectory is already smooth, and the view must show it exactly), or
    /// heading for a jog's pose at the animation's speed.
    pub fn follow_program(&mut self, pose: Pose, playback: bool) {
        self.target = None;
        self.grip = None;
        self.reachable = true;
        if playback || !self.placed {
            let tip = self.arm.tip(&pose.joints);
            self.animator.jump(&pose);
            self.placed = true;
            self.lay_trail(tip);
        } else {
            self.animator.aim(&pose);
        }
        self.changed = true;
    }

    /// A planned program's tool-tip path (`None`: nothing planned). A different plan, or none,
    /// starts the trail afresh, so that the trail beside the path is the run's own; while a path
    /// is shown the trail keeps a whole run ([`PROGRAM_TRAIL_POINTS`]).
    pub fn show_path(&mut self, path: Option<Arc<[[f32; 3]]>>) {
        let same = match (&self.path, &path) {
            (Some(a), Some(b)) => Arc::ptr_eq(a, b),
            (None, None) => true,
            _ => false,
        };
        if same {
            return;
        }
        self.trail.clear();
        self.trail.set_cap(if path.is_some() {
            PROGRAM_TRAIL_POINTS
        } else {
            TRAIL_POINTS
        });
        self.path = path;
        self.changed = true;
    }

    /// How many points the trail holds now.
    #[must_use]
    pub fn trail_len(&self) -> usize {
        self.trail.len()
    }

    /// The pose the connected device reports (`None`: no device, no ghost).
    pub fn show_device(&mut self, joints: Option<Joints>) {
        if self.device != joints {
            self.device = joints;
            self.changed = true;
        }
    }

    /// The envelope's dots (empty: hidden).
    pub fn show_envelope(&mut self, dots: Rc<[EnvelopeDot]>) {
        self.envelope = dots;
        self.changed = true;
    }

    /// Puts the camera on a named view.
    pub fn look_from(&mut self, view: View) {
        self.camera = Camera::preset(view);
        self.changed = true;
    }

    /// Puts the camera at `camera` (a share link's view).
    pub fn set_camera(&mut self, camera: Camera) {
        self.camera = camera;
        self.changed = true;
    }

    /// Pointer `id` went down at `at` on a canvas of `size` (CSS px): if it is the first pointer
    /// down and on the target's handle, it grabs it (`height`: Shift held, the ball moves the
    /// target up and down) and this returns true; otherwise see [`Stage::press`].
    pub fn grab(&mut self, id: i32, at: [f64; 2], size: [f64; 2], height: bool) -> bool {
        if self.grip.is_some() || !self.pointers.is_idle() {
            return false;
        }
        let Some(target) = self.target else {
            return false;
        };
        let Some(grip) = Grip::grab(&self.camera, size, at, target, height) else {
            return false;
        };
        self.grip = Some((id, grip));
        self.changed = true;
        true
    }

    /// Pointer `id` went down at `at` (CSS px on the canvas), not on the handle: a camera
    /// gesture starts. While the handle is held, other pointers are ignored: a second finger must
    /// not turn the view under the one dragging it.
    pub fn press(&mut self, id: i32, at: [f64; 2]) {
        if self.grip.is_none() {
            self.pointers.press(id, at);
        }
    }

    /// The part of the target's handle under `at` on a canvas of `size` (CSS px), for the
    /// pointer's shape; `None` when there is none (no target shown, or away from it).
    #[must_use]
    pub fn handle_under(&self, at: [f64; 2], size: [f64; 2]) -> Option<Part> {
        handle::part_under(&self.camera, size, at, self.target?)
    }

    /// Where the target's handle (its ball) is on a canvas of `size` (CSS px); `None` when no
    /// target is shown or it is behind the eye.
    #[must_use]
    pub fn handle_at(&self, size: [f64; 2]) -> Option<[f64; 2]> {
        handle::to_pixel(&self.camera, self.target?, size)
    }

    /// Whether a pointer holds the target's handle.
    #[must_use]
    pub fn is_holding(&self) -> bool {
        self.grip.is_some()
    }

    /// Pointer `id` moved to `at`. Holding the handle, it returns where that puts the target
    /// (the caller writes it into the boxes; the camera stays). Otherwise it orbits, or pans when
    /// `pan` (shift or the right button), or pinch-zooms with a second finger, and returns
    /// `None`.
    pub fn drag(&mut self, id: i32, at: [f64; 2], pan: bool) -> Option<Pick> {
        if let Some((held, grip)) = &self.grip {
            return if *held == id {
                grip.drag(&self.camera, at)
            } else {
                None
            };
        }
        let gesture = self.pointers.drag(id, at, pan)?;
        match gesture {
            Gesture::Orbit([dx, dy]) => self
                .camera
                .orbit(-dx as f32 * ORBIT_PER_PX, dy as f32 * ORBIT_PER_PX),
            Gesture::Pan([dx, dy]) => self
                .camera
                .pan(-dx as f32 * PAN_PER_PX, dy as f32 * PAN_PER_PX),
            Gesture::Pinch(ratio) => self.camera.zoom(ratio as f32),
        }
        self.changed = true;
        None
    }

    /// Pointer `id` came up; returns whether it was a click (then see [`Stage::pick`]). Letting
    /// go of the handle is never a click: the target stays where the drag put it.
    pub fn release(&mut self, id: i32) -> bool {
        if self.let_go(id) {
            return false;
        }
        self.pointers.release(id)
    }

    /// Pointer `id` was cancelled.
    pub fn cancel(&mut self, id: i32) {
        if !self.let_go(id) {
            self.pointers.cancel(id);
        }
    }

    /// Drops the handle if pointer `id` holds it; returns whether it did.
    fn let_go(&mut self, id: i32) -> bool {
        if self.grip.is_some_and(|(held, _)| held == id) {
            self.grip = None;
            self.changed = true;
            return true;
        }
        false
    }

    /// The wheel turned by `delta_y` (the browser's units; positive: towards the user).
    pub fn wheel(&mut self, delta_y: f64) {
        self.camera.zoom((delta_y * ZOOM_PER_WHEEL).exp() as f32);
        self.changed = true;
    }

    /// A key pressed on the focused canvas: arrows turn, + and − zoom, 0 or Home resets the view.
    /// Returns whether the key was one of those.
    pub fn key(&mut self, key: &str) -> bool {
        match key {
            "ArrowLeft" => self.camera.orbit(KEY_TURN, 0.0),
            "ArrowRight" => self.camera.orbit(-KEY_TURN, 0.0),
            "ArrowUp" => self.camera.orbit(0.0, KEY_TURN),
            "ArrowDown" => self.camera.orbit(0.0, -KEY_TURN),
            "+" | "=" => self.camera.zoom(KEY_ZOOM),
            "-" | "_" => self.camera.zoom(1.0 / KEY_ZOOM),
            "0" | "Home" => self.camera = Camera::preset(View::Home),
            _ => return false,
        }
        self.changed = true;
        true
    }

    /// Where a click at `at` on a canvas of `size` (CSS px) puts the target of `request`: on the
    /// horizontal plane at its height, or with `height` on the vertical plane through the base
    /// and it. `None` when the click misses the plane (above the horizon, say).
    #[must_use]
    pub fn pick(
        &self,
        at: [f64; 2],
        size: [f64; 2],
        request: &Request,
        height: bool,
    ) -> Option<Pick> {
        let (ndc, aspect) = handle::to_ndc(at, size)?;
        let r = request;
        if height {
            // X and Y stay: the plane through the base and the target.
            let yaw = if r.x.is_finite() && r.y.is_finite() {
                r.y.atan2(r.x)
            } else {
                0.0
            };
            let hit = self.camera.pick_on_vertical(ndc, aspect, yaw)?;
            Some(Pick::Height(hit[2]))
        } else {
            let z = if r.z.is_finite() { r.z } else { 0.0 };
            let hit = self.camera.pick_on_plane(ndc, aspect, z)?;
            Some(Pick::Across([hit[0], hit[1]]))
        }
    }

    /// Moves the arm on by `seconds` of wall time, laying the trail behind its tip; returns
    /// whether it moved.
    pub fn advance(&mut self, seconds: f32) -> bool {
        if !self.animator.advance(seconds) {
            return false;
        }
        let tip = self.arm.tip(&self.animator.joints());
        self.lay_trail(tip);
        self.changed = true;
        true
    }

    /// Adds `tip` to the trail once it is far enough from the last point.
    fn lay_trail(&mut self, tip: [f32; 3]) {
        self.trail.lay(tip);
    }

    /// Whether the arm is on its way somewhere.
    #[must_use]
    pub fn is_moving(&self) -> bool {
        !self.animator.is_settled()
    }

    /// Whether anything drawn changed since the last [`Stage::drawn`].
    #[must_use]
    pub fn has_changed(&self) -> bool {
        self.changed
    }

    /// The stage as it is now has been drawn.
    pub fn drawn(&mut self) {
        self.changed = false;
    }

    /// The camera.
    #[must_use]
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// What to draw now: the arm from ik-core's forward kinematics (its hand rolled and its
    /// jaws opened as the pose says), where it is heading while it moves, the device's pose, the
    /// marker, the trail, a program's path, the envelope and the camera.
    #[must_use]
    pub fn scene(&self) -> Scene {
        let arm = &self.arm;
        let pose = self.animator.pose();
        Scene {
            chain: arm.forward(&pose.joints),
            wrist_roll: pose.wrist_roll,
            gripper_open: gripper_opening(arm, pose.gripper),
            target: self.target,
            reachable: self.reachable,
            held: self.grip.map(|(_, grip)| grip.moves()),
            ghost: self.is_moving().then(|| arm.forward(&self.animator.goal())),
            device: self.device.map(|j| arm.forward(&j)),
            trail: self.trail.iter().collect(),
            path: self.path.clone(),
            envelope: self.envelope.clone(),
            camera: self.camera,
        }
    }
}

/// How far open the jaws are drawn for a gripper at `angle` (rad): 0 closed at the gripper's
/// lowest limit, 1 wide open at its highest, in proportion between (the paper's arm: 0° closed,
/// 90° — home — half open, 180° open). An angle outside the limits is drawn at the nearer end;
/// limits with no span, or a non-finite angle, draw the jaws half open.
#[must_use]
pub fn gripper_opening(arm: &Arm, angle: f32) -> f32 {
    let limit = arm.limit(Joint::Gripper);
    let share = (angle - limit.min) / (limit.max - limit.min);
    if share.is_finite() {
        share.clamp(0.0, 1.0)
    } else {
        0.5
    }
}

#[cfg(test)]
mod tests;
