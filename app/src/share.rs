//! Shareable situations: what the page shows — the arm, the target, the pitch policy, the map,
//! the 3D view's orbit and the lesson step — written into the page's address and read back, plain
//! (no DOM, tested on the host). The page's side (the Copy link button, the notice, Keep this) is
//! `ui::share`.
//!
//! # The format
//!
//! A link is the page's address with the hash `#s=` and then the base64url (RFC 4648 §5, no
//! padding) of one compact JSON object, [`VERSION`] 1:
//!
//! ```json
//! { "v": 1,
//!   "arm": { "version": 1, "base_height_cm": 11.0, "l1_cm": 12.0, … },
//!   "target_cm": [20.0, 0.0, 15.0],
//!   "pitch_deg": -30.0,
//!   "map": "dexterity",
//!   "view": { "yaw_deg": -51.6, "pitch_deg": 25.8, "distance_cm": 82.0, "focus_cm": [12.0, 0.0, 12.0] },
//!   "lesson": { "id": "joint-limits", "step": 2 } }
//! ```
//!
//! - `arm` is the arm file, ik-core's [`ArmFile`] — the one definition of the arm, the file
//!   `reachlab --arm` reads and the arm panel exports —, checked by [`Arm::validate`];
//! - `target_cm` the target (cm) within the target boxes' own bounds (±[`MAX_COORDINATE_CM`]);
//!   `pitch_deg` a fixed tool pitch (°, within ±[`MAX_PITCH_DEG`]), absent for auto;
//! - `map` a [`MapMode`] key; `view` the orbit camera (°, cm); `lesson` a shipped lesson by id
//!   (`assets/lessons/index.json`) and its step, counted from 1 as the page's step buttons are.
//!
//! Every part may be absent; an absent one is the page's default (the paper's arm, the opening
//! target, auto pitch, the sensitivity map, the opening view, no lesson), so a link shows every
//! student the same thing whatever each has saved.
//!
//! Why this shape: a JSON body read with serde keeps one definition of each part, the arm's
//! above all (six joints with limits, home and servo calibration would need a second,
//! hand-written syntax as `key=value` pairs); base64url keeps the link to letters, digits, `-`
//! and `_`, which chat programs and mail clients neither cut nor escape (raw JSON's quotes and
//! braces they do); the hash, unlike a query, never reaches the server and never changes the
//! page's URL for its offline cache, and the page hears it change without a reload.
//!
//! # What a bad link does
//!
//! A link that does not read as a whole — longer than [`MAX_HASH_BYTES`], not base64url, not
//! UTF-8, not this JSON, another version — is refused with a [`LinkError`]: the page shows the
//! student's own situation. A link that reads but has a bad part — an arm that fails
//! [`Arm::validate`], a target or a view out of range, an unknown map, a lesson id that is not a
//! shipped lesson's or a step it lacks — shows that part's default and names it with a
//! [`PartError`]. Either way nothing is saved.

use core::fmt;

use base64::Engine as _;
use base64::engine::general_purpose::URL_SAFE_NO_PAD;
use ik_core::arm::{ArmError, ArmFile};
use ik_core::math::{deg, to_deg};
use ik_core::workspace::MapMode;
use ik_core::{Arm, MAX_COORDINATE_CM, MAX_PITCH_DEG};
use serde::{Deserialize, Serialize};

use crate::arm_edit::file::excerpt;
use crate::defaults;
use crate::i18n::{t, t_with, with_active};
use crate::render::{Camera, View};

/// What starts the hash of a share link (after its `#`).
pub const HASH_KEY: &str = "s=";

/// The format's version, written as `v`; the only one this page reads.
pub const VERSION: u32 = 1;

/// The longest hash read (bytes): 16 KiB. A link the page makes is under 2 KB (the arm file is
/// most of it); sixteen times that leaves room for a hand-written one, and a longer hash — a
/// browser takes megabytes after the `#` — is refused before it is decoded or parsed, so a
/// hostile link costs no more than this much work.
pub const MAX_HASH_BYTES: usize = 16 * 1024;

/// The longest lesson id a link may name (characters); the shipped ids are under 20.
const MAX_LESSON_ID: usize = 64;

/// The most steps a lesson step in a link may count to, before the lesson itself is asked.
const MAX_LESSON_STEP: usize = 999;

/// How far the view's focus may be from the base in a link (cm, along each axis): beyond the
/// reach of any arm the page draws, and short of where the numbers stop meaning anything.
const MAX_FOCUS_CM: f32 = 500.0;

/// The farthest view distance a link may ask (cm); the camera then brings it into its own range.
const MAX_DISTANCE_CM: f32 = 1000.0;

/// How much of a bad value a message quotes (characters).
const QUOTED: usize = 40;

/// The 3D view's orbit camera as a link carries it, in degrees and centimetres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Orbit {
    /// Azimuth of the eye around the focus (°), 0 on +x.
    pub yaw_deg: f32,
    /// Elevation of the eye above the focus (°).
    pub pitch_deg: f32,
    /// Eye–focus distance (cm).
    pub distance_cm: f32,
    /// The point looked at (cm).
    pub focus_cm: [f32; 3],
}

impl Orbit {
    /// The orbit of `camera`.
    #[must_use]
    pub fn of(camera: &Camera) -> Self {
        Self {
            yaw_deg: to_deg(camera.yaw),
            pitch_deg: to_deg(camera.pitch),
            distance_cm: camera.distance,
            focus_cm: camera.focus,
        }
    }

    /// The camera for this orbit, brought into the camera's own ranges by its own moves (its
    /// elevation and distance limits are the camera's business, not the link's).
    #[must_use]
    pub fn camera(&self) -> Camera {
        let mut camera = Camera::preset(View::Home);
        camera.yaw = 0.0;
        camera.pitch = 0.0;
        camera.orbit(deg(self.yaw_deg), deg(self.pitch_deg));
        camera.distance = 1.0;
        camera.zoom(self.distance_cm);
        camera.focus = self.focus_cm;
        camera
    }

    /// The orbit the page opens with.
    #[must_use]
    pub fn opening() -> Self {
        Self::of(&Camera::preset(View::Home))
    }

    fn check(&self) -> Result<(), PartError> {
        let angles = [self.yaw_deg, self.pitch_deg];
        let fine = angles.iter().all(|a| a.is_finite() && a.abs() <= 360.0)
            && self.distance_cm.is_finite()
            && self.distance_cm > 0.0
            && self.distance_cm <= MAX_DISTANCE_CM
            && self
                .focus_cm
                .iter()
                .all(|v| v.is_finite() && v.abs() <= MAX_FOCUS_CM);
        if fine { Ok(()) } else { Err(PartError::View) }
    }
}

/// A shipped lesson and its step, as a link names them.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LessonAt {
    /// The lesson's id, as in `assets/lessons/index.json`.
    pub id: String,
    /// The step, from 1 (the page's step buttons count so).
    pub step: usize,
}

impl LessonAt {
    fn check(&self) -> Result<(), PartError> {
        let id_fine = !self.id.is_empty()
            && self.id.len() <= MAX_LESSON_ID
            && self
                .id
                .bytes()
                .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-' || b == b'_');
        if !id_fine {
            return Err(PartError::LessonId(excerpt(&self.id, QUOTED)));
        }
        if self.step == 0 || self.step > MAX_LESSON_STEP {
            return Err(PartError::LessonStep {
                id: self.id.clone(),
                step: self.step,
                steps: None,
            });
        }
        Ok(())
    }
}

/// A situation: everything a link carries, checked.
#[derive(Clone, Debug, PartialEq)]
pub struct Shared {
    /// The arm.
    pub arm: Arm,
    /// The target (cm).
    pub target_cm: [f32; 3],
    /// The fixed tool pitch (°); `None`: auto.
    pub pitch_deg: Option<f32>,
    /// The workspace map shown.
    pub map: MapMode,
    /// The 3D view.
    pub view: Orbit,
    /// The lesson open, and its step; `None`: none (or a teacher's, which a link cannot carry).
    pub lesson: Option<LessonAt>,
}

impl Default for Shared {
    /// The page's opening situation: the paper's arm, the opening target, auto pitch, the
    /// sensitivity map, the opening view, no lesson.
    fn default() -> Self {
        Self {
            arm: Arm::paper(),
            target_cm: [defaults::X_CM, defaults::Y_CM, defaults::Z_CM],
            pitch_deg: None,
            map: MapMode::default(),
            view: Orbit::opening(),
            lesson: None,
        }
    }
}

/// The JSON object, as written: every part optional (absent: the default).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Body {
    v: u32,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    arm: Option<ArmFile>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    target_cm: Option<[f32; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pitch_deg: Option<f32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    map: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    view: Option<Orbit>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    lesson: Option<LessonAt>,
}

/// Only the version, read first: a link of another version is refused as that, not for a field
/// this page does not know. A number of any kind, so that `-1` or `1.5` is named as a version.
#[derive(Deserialize)]
struct Head {
    v: Option<f64>,
}

/// A link refused as a whole: the page shows the student's own situation.
#[derive(Clone, Debug, PartialEq)]
pub enum LinkError {
    /// The hash is longer than [`MAX_HASH_BYTES`].
    TooLong {
        /// Its length (bytes, or UTF-16 units as the browser counts).
        bytes: usize,
    },
    /// What follows `#s=` is not base64url.
    NotBase64,
    /// It decodes to bytes that are not UTF-8 text.
    NotText,
    /// The text is not the situation's JSON: serde_json's reason, cut short.
    NotJson(String),
    /// The JSON has no version `v`.
    NoVersion,
    /// The JSON is of another version than [`VERSION`].
    Version(f64),
}

impl fmt::Display for LinkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let text = match self {
            Self::TooLong { bytes } => t_with(
                "share.link_too_long",
                &[("bytes", bytes), ("max", &MAX_HASH_BYTES)],
            ),
            Self::NotBase64 => t("share.link_not_base64"),
            Self::NotText => t("share.link_not_text"),
            Self::NotJson(why) => t_with("share.link_not_json", &[("why", why)]),
            Self::NoVersion => t("share.link_no_version"),
            Self::Version(v) => t_with(
                "share.link_version",
                &[("version", &shown(*v)), ("reads", &VERSION)],
            ),
        };
        f.write_str(&text)
    }
}

/// A number from a link as a message quotes it: as written (Rust's shortest form, which reads
/// back the same), with the page's decimal separator (`1,5` in Indonesian).
fn shown(value: impl fmt::Display) -> String {
    let text = value.to_string();
    let decimal = with_active(|a| a.numbers.decimal);
    if decimal == '.' {
        text
    } else {
        text.replace('.', decimal.encode_utf8(&mut [0; 4]))
    }
}

impl core::error::Error for LinkError {}

/// One part of a readable link that was not used: the page shows that part's default.
#[derive(Clone, Debug, PartialEq)]
pub enum PartError {
    /// The arm fails [`Arm::validate`].
    Arm(ArmError),
    /// The target is not three numbers within ±[`MAX_COORDINATE_CM`].
    Target([f32; 3]),
    /// The fixed pitch is not a number within ±[`MAX_PITCH_DEG`].
    Pitch(f32),
    /// The map is not one the page has (the name, cut short).
    Map(String),
    /// The view's angles, distance or focus are not numbers in range.
    View,
    /// The lesson id is not one a shipped lesson could have (cut short).
    LessonId(String),
    /// No shipped lesson has this id.
    NoSuchLesson(String),
    /// The lesson has no such step (`steps`: how many it has, once it is known).
    LessonStep {
        /// The lesson's id.
        id: String,
        /// The step asked for, from 1.
        step: usize,
        /// How many steps the lesson has, if the lesson was found.
        steps: Option<usize>,
    },
}

impl fmt::Display for PartError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let text = match self {
            Self::Arm(e) => t_with("share.part_arm", &[("error", e)]),
            Self::Target([x, y, z]) => t_with(
                "share.part_target",
                &[
                    ("x", &shown(x)),
                    ("y", &shown(y)),
                    ("z", &shown(z)),
                    ("max", &shown(MAX_COORDINATE_CM)),
                ],
            ),
            Self::Pitch(p) => t_with(
                "share.part_pitch",
                &[("pitch", &shown(p)), ("max", &shown(MAX_PITCH_DEG))],
            ),
            Self::Map(name) => t_with("share.part_map", &[("name", name)]),
            Self::View => t("share.part_view"),
            Self::LessonId(id) => t_with("share.part_lesson_id", &[("id", id)]),
            Self::NoSuchLesson(id) => t_with("share.part_no_such_lesson", &[("id", id)]),
            Self::LessonStep { id, step, steps } => match steps {
                Some(n) => t_with(
                    "share.part_lesson_steps",
                    &[("id", id), ("steps", n), ("step", step)],
                ),
                None => t_with("share.part_lesson_step", &[("id", id), ("step", step)]),
            },
        };
        f.write_str(&text)
    }
}

impl core::error::Error for PartError {}

/// A readable link: the situation, with the default in every part that was bad, and why each
/// was.
#[derive(Clone, Debug, PartialEq)]
pub struct Opened {
    /// What to show.
    pub shared: Shared,
    /// The parts not used, in the link's order.
    pub problems: Vec<PartError>,
}

/// The hash for `shared` (with its `#`): what Copy link puts after the page's address.
#[must_use]
pub fn encode(shared: &Shared) -> String {
    let body = Body {
        v: VERSION,
        arm: Some(ArmFile::from(&shared.arm)),
        target_cm: Some(shared.target_cm),
        pitch_deg: shared.pitch_deg,
        map: Some(shared.map.key().to_owned()),
        view: Some(shared.view),
        lesson: shared.lesson.clone(),
    };
    // Numbers, strings and booleans, which serde_json always writes (a non-finite number, which
    // no checked situation holds, as `null`).
    let json = serde_json::to_string(&body).unwrap_or_default();
    format!("#{HASH_KEY}{}", URL_SAFE_NO_PAD.encode(json))
}

/// The student's own target, pitch policy and map, as the page keeps them in the browser: the
/// link's fields of the same names and meaning, and nothing else (the arm and the lessons'
/// progress have records of their own). A struct of its own, not the link's [`Body`]: the page
/// reads this on every load, while the link's reader is in a lazy chunk fetched only for a link.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Kept {
    v: u32,
    target_cm: [f32; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pitch_deg: Option<f32>,
    map: String,
}

/// The kept record for `shared`'s target, pitch policy and map.
#[must_use]
pub fn kept_text(shared: &Shared) -> String {
    let kept = Kept {
        v: VERSION,
        target_cm: shared.target_cm,
        pitch_deg: shared.pitch_deg,
        map: shared.map.key().to_owned(),
    };
    serde_json::to_string(&kept).unwrap_or_default()
}

/// Reads the kept record: the defaults with its target, pitch policy and map.
///
/// # Errors
/// Why the record cannot be used, in words: it does not read, is of another version, or a part
/// is out of range.
pub fn read_kept(text: &str) -> Result<Shared, String> {
    let kept: Kept = serde_json::from_str(text).map_err(|e| json_reason(&e))?;
    if kept.v != VERSION {
        return Err(LinkError::Version(f64::from(kept.v)).to_string());
    }
    let mut shared = Shared::default();
    let checked = check_target(kept.target_cm)
        .and_then(|t| Ok((t, check_pitch(kept.pitch_deg)?, check_map(&kept.map)?)));
    match checked {
        Ok((target, pitch, map)) => {
            shared.target_cm = target;
            shared.pitch_deg = pitch;
            shared.map = map;
            Ok(shared)
        }
        Err(e) => Err(e.to_string()),
    }
}

fn check_target(t: [f32; 3]) -> Result<[f32; 3], PartError> {
    if t.iter()
        .all(|v| v.is_finite() && v.abs() <= MAX_COORDINATE_CM)
    {
        Ok(t)
    } else {
        Err(PartError::Target(t))
    }
}

fn check_pitch(p: Option<f32>) -> Result<Option<f32>, PartError> {
    match p {
        Some(p) if !(p.is_finite() && p.abs() <= MAX_PITCH_DEG) => Err(PartError::Pitch(p)),
        _ => Ok(p),
    }
}

fn check_map(name: &str) -> Result<MapMode, PartError> {
    MapMode::from_key(name).ok_or_else(|| PartError::Map(excerpt(name, QUOTED)))
}

/// The part of a hash that is a share link's (after `#s=`); `None` for any other hash (an
/// anchor, or none), which is not this module's business.
#[must_use]
pub fn payload(hash: &str) -> Option<&str> {
    hash.strip_prefix('#')
        .unwrap_or(hash)
        .strip_prefix(HASH_KEY)
}

/// Reads a hash (with or without its `#`): `None` when it is not a share link.
///
/// # Errors
/// A [`LinkError`] when the link does not read as a whole.
pub fn decode(hash: &str) -> Option<Result<Opened, LinkError>> {
    if hash.len() > MAX_HASH_BYTES {
        return Some(Err(LinkError::TooLong { bytes: hash.len() }));
    }
    let encoded = payload(hash)?;
    Some(decode_payload(encoded))
}

fn decode_payload(encoded: &str) -> Result<Opened, LinkError> {
    let bytes = URL_SAFE_NO_PAD
        .decode(encoded.trim_end_matches('='))
        .map_err(|_| LinkError::NotBase64)?;
    let text = String::from_utf8(bytes).map_err(|_| LinkError::NotText)?;
    read_json(&text)
}

/// serde_json's reason, its quotes cut short (a link may hold a long string).
fn json_reason(e: &serde_json::Error) -> String {
    excerpt(&e.to_string(), 200)
}

/// Reads a link's JSON.
///
/// # Errors
/// A [`LinkError`] when it does not read as a whole.
pub fn read_json(text: &str) -> Result<Opened, LinkError> {
    let head: Head = serde_json::from_str(text).map_err(|e| LinkError::NotJson(json_reason(&e)))?;
    match head.v {
        None => return Err(LinkError::NoVersion),
        Some(v) if v != f64::from(VERSION) => return Err(LinkError::Version(v)),
        Some(_) => {}
    }
    let body: Body = serde_json::from_str(text).map_err(|e| LinkError::NotJson(json_reason(&e)))?;
    Ok(check(body))
}

/// Each part checked on its own: a bad one is the default, and named.
fn check(body: Body) -> Opened {
    let mut shared = Shared::default();
    let mut problems = Vec::new();
    if let Some(file) = body.arm {
        match Arm::try_from(file) {
            Ok(arm) => shared.arm = arm,
            Err(e) => problems.push(PartError::Arm(e)),
        }
    }
    if let Some(t) = body.target_cm {
        match check_target(t) {
            Ok(t) => shared.target_cm = t,
            Err(e) => problems.push(e),
        }
    }
    match check_pitch(body.pitch_deg) {
        Ok(p) => shared.pitch_deg = p,
        Err(e) => problems.push(e),
    }
    if let Some(name) = body.map {
        match check_map(&name) {
            Ok(m) => shared.map = m,
            Err(e) => problems.push(e),
        }
    }
    if let Some(view) = body.view {
        match view.check() {
            Ok(()) => shared.view = view,
            Err(e) => problems.push(e),
        }
    }
    if let Some(lesson) = body.lesson {
        match lesson.check() {
            Ok(()) => shared.lesson = Some(lesson),
            Err(e) => problems.push(e),
        }
    }
    Opened { shared, problems }
}

/// A link's lesson found among the page's lessons.
#[derive(Clone, Debug, PartialEq)]
pub struct Found {
    /// Its index in the list given.
    pub index: usize,
    /// The step to show, from 0.
    pub step: usize,
    /// Why the step is not the link's: it has no such step, and the lesson opens at its first.
    pub problem: Option<PartError>,
}

/// Where a link's lesson is among the page's lessons, given as each one's id and step count
/// (only the shipped ones: a link cannot name a teacher's).
///
/// # Errors
/// [`PartError::NoSuchLesson`] when no lesson has the id.
pub fn find_lesson<'a>(
    lessons: impl IntoIterator<Item = (&'a str, usize)>,
    at: &LessonAt,
) -> Result<Found, PartError> {
    let (index, steps) = lessons
        .into_iter()
        .enumerate()
        .find_map(|(i, (id, steps))| (id == at.id).then_some((i, steps)))
        .ok_or_else(|| PartError::NoSuchLesson(excerpt(&at.id, QUOTED)))?;
    if (1..=steps).contains(&at.step) {
        Ok(Found {
            index,
            step: at.step - 1,
            problem: None,
        })
    } else {
        Ok(Found {
            index,
            step: 0,
            problem: Some(PartError::LessonStep {
                id: at.id.clone(),
                step: at.step,
                steps: Some(steps),
            }),
        })
    }
}

#[cfg(test)]
mod tests;
