//! What the page's components share, as narrow context (the way the Leptos examples pass state
//! down): each handle is one read-only signal, or the few write halves one job needs.
//! [`App`](super::App) provides each once; a component takes the ones it reads, as in
//! `let PageReadout(readout) = expect_context();`. A signal's one writer gets the writable
//! signal as a prop instead: the arm panel the arm, the target form its boxes, the drive buttons
//! the mode and the sliders their angles.

use std::cell::RefCell;
use std::rc::Rc;
use std::sync::Arc;

use ik_core::workspace::MapMode;
use ik_core::{Arm, Pose};
use leptos::prelude::*;

use crate::i18n::number;
use crate::render::Camera;
use crate::share::LessonAt;
use crate::stage::{Pick, Stage};
use crate::state::{PitchMode, Readout, Request};

/// The page's arm, read-only; the arm panel writes it. The 3D view, the readouts, the maps and
/// the link follow it.
#[derive(Clone, Copy)]
pub struct PageArm(pub ReadSignal<Arm>);

/// The one other writer of the page's arm: the lab's "Use in the page" puts a calibrated arm in
/// (the arm panel takes it into its form and saves it as it saves its own edits).
#[derive(Clone, Copy)]
pub struct ReplaceArm(pub WriteSignal<Arm>);

/// The request in use: each target box's last good value.
#[derive(Clone, Copy)]
pub struct PageRequest(pub Signal<Request>);

/// What ik-core makes of the request on the arm: the pose shown and what is wrong.
#[derive(Clone, Copy)]
pub struct PageReadout(pub Signal<Readout>);

/// Whether the target form or the joint sliders move the arm.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Drive {
    /// Target X, Y, Z solved by ik-core.
    Target,
    /// The four joint sliders, straight into forward kinematics.
    Joints,
}

/// What moves the arm now, read-only.
#[derive(Clone, Copy)]
pub struct PageDrive(pub Signal<Drive>);

/// The joint sliders' angles (°, base first), read-only; joint mode draws the arm at them.
#[derive(Clone, Copy)]
pub struct SliderAngles(pub Signal<[f32; 4]>);

/// The map the workspace panel shows: its select writes it, and so does a lesson's step that
/// asks for a map.
#[derive(Clone, Copy)]
pub struct PageMap(pub RwSignal<MapMode>);

/// A number (one decimal) as a box shows it, in the page's number style. Untracked: a lesson's
/// or a link's effect that places a target does not run again when the language changes.
fn box_number(value: f32) -> String {
    untrack(|| number(value, 1))
}

/// Puts a target and a pitch policy in the target form's boxes, as if typed (a lesson's step
/// setting up where it starts).
#[derive(Clone, Copy)]
pub struct PlaceTarget {
    /// The X, Y and Z boxes' text (cm).
    pub xyz: [WriteSignal<String>; 3],
    /// The pitch policy select.
    pub mode: WriteSignal<PitchMode>,
    /// The pitch box's text (°).
    pub pitch: WriteSignal<String>,
}

impl PlaceTarget {
    /// Writes `target_cm` (when given) into the boxes, and the pitch: `None` leaves it, `Some(None)`
    /// is auto, `Some(Some(deg))` fixed at `deg`. In the page's number style, which the form reads
    /// back as it reads a point.
    pub fn place(self, target_cm: Option<[f32; 3]>, pitch: Option<Option<f32>>) {
        if let Some(t) = target_cm {
            for (w, v) in self.xyz.iter().zip(t) {
                w.set(box_number(v));
            }
        }
        match pitch {
            Some(None) => self.mode.set(PitchMode::Auto),
            Some(Some(deg)) => {
                self.pitch.set(box_number(deg));
                self.mode.set(PitchMode::Fixed);
            }
            None => {}
        }
    }
}

/// Moves the target where the table was clicked, through the target form's X, Y and Z boxes.
#[derive(Clone, Copy)]
pub struct AimTarget {
    /// The X box's text (cm).
    pub x: WriteSignal<String>,
    /// The Y box's text (cm).
    pub y: WriteSignal<String>,
    /// The Z box's text (cm).
    pub z: WriteSignal<String>,
}

impl AimTarget {
    /// Writes the picked place into the boxes, to the millimetre (as fine as a click can aim), in
    /// the page's number style (the form reads either style back).
    pub fn aim(self, pick: Pick) {
        match pick {
            Pick::Across([x, y]) => {
                self.x.set(box_number(x));
                self.y.set(box_number(y));
            }
            Pick::Height(z) => self.z.set(box_number(z)),
        }
    }
}

/// A pose the Programs panel holds the arm at: a program's playback, or a jog.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Held {
    /// All six joints (rad).
    pub pose: Pose,
    /// Whether it comes from a playing trajectory (the 3D view puts the arm on each sample as it
    /// comes) rather than a jog (the view moves there at the animation's speed).
    pub playback: bool,
}

/// The one override of the page's solved pose: while it holds `Some`, the 3D view draws the arm
/// at it and the link streams it to the connected arm (the virtual one or the USB one) instead
/// of the target's pose; `None` hands the arm back to the target form. Only the Programs panel
/// writes it (playback samples and jogs); the 3D view and the connection panel read it.
/// Provided with the link's contexts by `connection::provide_device_link`, which the page's root
/// calls once before any panel.
#[derive(Clone, Copy)]
pub struct ProgramPose(pub RwSignal<Option<Held>>);

/// A share link's visit (`crate::share`, `ui::share`). Provided by the page's root; the share
/// bar writes it, the panels that keep something in the browser read it.
#[derive(Clone, Copy)]
pub struct SharedVisit {
    /// Whether the page shows a link's situation that the student has not kept: while it does,
    /// nothing of the student's own is written to the browser's storage (the arm, the target,
    /// the lessons' progress), so a link never overwrites it; Keep this clears it, and each of
    /// them is saved then.
    pub visiting: RwSignal<bool>,
    /// What the link had wrong, in words, for the notice; the Lessons panel adds its lesson's.
    pub problems: RwSignal<Vec<String>>,
    /// The link's lesson and step for the Lessons panel to open (it opens the panel, and takes
    /// the request back to `None`).
    pub lesson: RwSignal<Option<LessonAt>>,
}

impl SharedVisit {
    /// No visit: the student's own situation.
    #[must_use]
    pub fn new() -> Self {
        Self {
            visiting: RwSignal::new(false),
            problems: RwSignal::new(Vec::new()),
            lesson: RwSignal::new(None),
        }
    }
}

impl Default for SharedVisit {
    fn default() -> Self {
        Self::new()
    }
}

/// A lesson the Lessons panel shows.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LessonShown {
    /// Its id.
    pub id: String,
    /// The step shown, from 0.
    pub step: usize,
    /// Whether it is one the page ships (a link can carry only those), not a teacher's.
    pub shipped: bool,
}

/// The Lessons panel as a share link sees it: whether it is open, and the lesson it shows (its
/// body writes that once loaded).
#[derive(Clone, Copy)]
pub struct PageLesson {
    /// The panel's disclosure is open.
    pub open: RwSignal<bool>,
    /// The lesson shown, once the body is loaded.
    pub shown: RwSignal<Option<LessonShown>>,
}

/// The 3D view's camera, for a share link: read when a link is made, set when one is opened.
/// The view attaches its stage once it has one; a camera asked for before that is put on the
/// stage when it comes.
#[derive(Clone, Copy)]
pub struct PageCamera {
    stage: StoredValue<Option<Rc<RefCell<Stage>>>, LocalStorage>,
    wanted: StoredValue<Option<Camera>>,
}

impl PageCamera {
    /// No view yet.
    #[must_use]
    pub fn new() -> Self {
        Self {
            stage: StoredValue::new_local(None),
            wanted: StoredValue::new(None),
        }
    }

    /// The view's stage, from now on; a camera asked for earlier goes on it now.
    pub fn attach(self, stage: &Rc<RefCell<Stage>>) {
        if let Some(camera) = self.wanted.get_value() {
            stage.borrow_mut().set_camera(camera);
            self.wanted.set_value(None);
        }
        self.stage.set_value(Some(Rc::clone(stage)));
    }

    /// The camera the view shows now (`None`: no view yet).
    #[must_use]
    pub fn camera(self) -> Option<Camera> {
        self.stage
            .with_value(|s| s.as_ref().map(|s| *s.borrow().camera()))
    }

    /// Puts the view's camera at `camera` (when the view comes, if it has not yet).
    pub fn show(self, camera: Camera) {
        let attached = self.stage.with_value(|s| {
            s.as_ref()
                .map(|s| s.borrow_mut().set_camera(camera))
                .is_some()
        });
        if !attached {
            self.wanted.set_value(Some(camera));
        }
    }
}

impl Default for PageCamera {
    fn default() -> Self {
        Self::new()
    }
}

/// A planned program's tool-tip path (cm, start first), for the 3D view to draw beside the tip's
/// trail; `None` while nothing is planned. Only the Programs panel writes it, once per plan (the
/// sampling lives in its lazy chunk: `programs::player::tip_path`); the 3D view reads it. The
/// list is shared, so the view tells a new plan by a pointer comparison.
#[derive(Clone, Copy)]
pub struct PlannedPath(pub RwSignal<Option<Arc<[[f32; 3]]>>>);
