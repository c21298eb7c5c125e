//! The lesson file: versioned JSON a teacher writes without Rust, read into a checked [`Lesson`].
//!
//! Everything is checked while the text is read, so a mistake comes back as the reason with its
//! line and column ([`LessonError::Syntax`]): bad JSON, a missing or unknown field, an unknown
//! quantity, an operand of the wrong kind, a tolerance below zero, a text without English, an
//! answer that is not one of the question's choices. The format and version are read first (as
//! for the program file), so a newer lesson is refused for its version and not for a field this
//! build does not know. `docs/LESSONS.md` is the teachers' description of the format.

use std::borrow::ToOwned;
use std::collections::BTreeSet;
use std::fmt;
use std::string::{String, ToString};
use std::vec::Vec;

use serde::de::Error as _;
use serde::{Deserialize, Deserializer};

use crate::arm::{Arm, MAX_LIMIT_DEG};
use crate::joints::Joint;
use crate::kinematics::target::{MAX_COORDINATE_CM, MAX_PITCH_DEG, PitchPolicy, Target};
use crate::math::deg;

use super::check::{Check, CheckResult, Comparison, Test};
use super::quantity::Quantity;
use super::situation::{MapMode, Situation};
use super::text::Text;

/// What a lesson file's `format` field says.
pub const LESSON_FORMAT: &str = "reachlab lesson";

/// What the lesson index's `format` field says.
pub const INDEX_FORMAT: &str = "reachlab lesson index";

/// The lesson format's version this build reads (and the newest).
pub const LESSON_FILE_VERSION: u32 = 1;

/// Most steps a lesson may have: a lesson is a few steps; more is two lessons.
pub const MAX_STEPS: usize = 20;

/// Why a lesson file cannot be used. Each says what is wrong and what to do.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum LessonError {
    /// The text is not JSON, or something in it is missing, unknown or not usable.
    Syntax {
        /// Line of the mistake (from 1).
        line: usize,
        /// Column (from 1).
        column: usize,
        /// What is wrong and what to write instead.
        message: String,
    },
    /// The `format` field is missing or names another kind of file.
    NotALesson {
        /// What it says instead (`None`: no `format` field).
        found: Option<String>,
        /// What it should say: [`LESSON_FORMAT`] or [`INDEX_FORMAT`].
        expected: &'static str,
    },
    /// A version newer than this build reads.
    NewerVersion {
        /// The file's version.
        found: u32,
        /// Line of the version.
        line: usize,
        /// Its column.
        column: usize,
    },
}

impl LessonError {
    /// A short, stable name for the problem.
    #[must_use]
    pub const fn code(&self) -> &'static str {
        match self {
            Self::Syntax { .. } => "bad_lesson_file",
            Self::NotALesson { .. } => "not_a_lesson",
            Self::NewerVersion { .. } => "newer_lesson_version",
        }
    }

    /// The line and column, when the problem has one place.
    #[must_use]
    pub const fn position(&self) -> Option<(usize, usize)> {
        match *self {
            Self::Syntax { line, column, .. } | Self::NewerVersion { line, column, .. } => {
                Some((line, column))
            }
            Self::NotALesson { .. } => None,
        }
    }
}

impl fmt::Display for LessonError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Syntax {
                line,
                column,
                message,
            } => write!(
                f,
                "lesson file line {line}, column {column}: {message}; fix it there (docs/LESSONS.md describes the format, assets/lessons/ has examples)"
            ),
            Self::NotALesson {
                found: None,
                expected,
            } => write!(
                f,
                "this is not a lesson file: it has no \"format\": \"{expected}\"; start from an example in assets/lessons/"
            ),
            Self::NotALesson {
                found: Some(other),
                expected,
            } => write!(
                f,
                "this is not a lesson file: its format is \"{other}\", not \"{expected}\"; start from an example in assets/lessons/"
            ),
            Self::NewerVersion {
                found,
                line,
                column,
            } => write!(
                f,
                "lesson file line {line}, column {column}: version {found} is newer than this reachlab reads (up to {LESSON_FILE_VERSION}); update reachlab, or write the lesson in version {LESSON_FILE_VERSION}"
            ),
        }
    }
}

impl std::error::Error for LessonError {}

/// A tool pitch as a setup gives it: degrees, or `"auto"`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PitchSetting {
    /// Auto pitch, preferring straight down (the page's default).
    Auto,
    /// This fixed pitch (°).
    Fixed(f32),
}

impl<'de> Deserialize<'de> for PitchSetting {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(
            untagged,
            expecting = "a pitch in degrees (-90 points down) or \"auto\""
        )]
        enum Raw {
            Deg(f32),
            Word(String),
        }
        match Raw::deserialize(d)? {
            Raw::Deg(p) if p.is_finite() && p.abs() <= MAX_PITCH_DEG => Ok(Self::Fixed(p)),
            Raw::Deg(p) => Err(D::Error::custom(format_args!(
                "pitch {p} is beyond ±{MAX_PITCH_DEG}°; give degrees (-90 points down, 0 straight out)"
            ))),
            Raw::Word(w) if w == "auto" => Ok(Self::Auto),
            Raw::Word(w) => Err(D::Error::custom(format_args!(
                "pitch \"{w}\" is not a pitch; give degrees (-90 points down) or \"auto\""
            ))),
        }
    }
}

impl<'de> Deserialize<'de> for MapMode {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let key = String::deserialize(d)?;
        MapMode::from_key(&key).ok_or_else(|| {
            D::Error::custom(format_args!(
                "map \"{key}\" is not one of the page's maps: \"sensitivity\", \"dexterity\", \"predicted\""
            ))
        })
    }
}

/// A joint's range as a setup gives it (°).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LimitSetting {
    /// The joint.
    pub joint: Joint,
    /// Lower limit (°).
    pub min_deg: f32,
    /// Upper limit (°).
    pub max_deg: f32,
}

/// What the page sets when a step begins; each part left out keeps what the student has.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Setup {
    /// A target to start from (cm).
    pub target_cm: Option<[f32; 3]>,
    /// A pitch policy to start with.
    pub pitch: Option<PitchSetting>,
    /// Joint ranges to set (°), on top of the arm's own.
    pub limits_deg: Vec<LimitSetting>,
    /// The map to show.
    pub map: Option<MapMode>,
}

impl Setup {
    /// `arm` with this setup's joint ranges.
    #[must_use]
    pub fn arm(&self, arm: &Arm) -> Arm {
        let mut arm = *arm;
        for l in &self.limits_deg {
            arm.limits[l.joint.index()] =
                crate::arm::JointLimit::from_degrees(l.min_deg, l.max_deg);
        }
        arm
    }

    /// `current` with this setup's target and pitch (each kept where the setup has none).
    #[must_use]
    pub fn target(&self, current: Target) -> Target {
        let mut t = current;
        if let Some([x, y, z]) = self.target_cm {
            t = Target { x, y, z, ..t };
        }
        match self.pitch {
            Some(PitchSetting::Auto) => t.with_pitch(PitchPolicy::auto()),
            Some(PitchSetting::Fixed(p)) => t.with_pitch(PitchPolicy::Fixed(deg(p))),
            None => t,
        }
    }
}

impl<'de> Deserialize<'de> for Setup {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Raw {
            target_cm: Option<[f32; 3]>,
            pitch: Option<PitchSetting>,
            #[serde(default)]
            limits_deg: std::collections::BTreeMap<String, [f32; 2]>,
            map: Option<MapMode>,
        }
        let raw = Raw::deserialize(d)?;
        if let Some(t) = raw.target_cm
            && t.iter()
                .any(|c| !(c.is_finite() && c.abs() <= MAX_COORDINATE_CM))
        {
            return Err(D::Error::custom(format_args!(
                "setup target_cm {t:?} is not a target; give [x, y, z] in centimetres"
            )));
        }
        let mut limits_deg = Vec::new();
        for (key, [min_deg, max_deg]) in raw.limits_deg {
            let Some(joint) = Joint::ALL.into_iter().find(|j| j.key() == key) else {
                return Err(D::Error::custom(format_args!(
                    "setup limits_deg names \"{key}\", not a joint; use base, shoulder, elbow, wrist_pitch, wrist_roll or gripper"
                )));
            };
            let usable = min_deg.is_finite()
                && max_deg.is_finite()
                && min_deg <= max_deg
                && min_deg.abs().max(max_deg.abs()) <= MAX_LIMIT_DEG;
            if !usable {
                return Err(D::Error::custom(format_args!(
                    "setup limits_deg.{key} [{min_deg}, {max_deg}] is not a range; give [min, max] in degrees, min first"
                )));
            }
            limits_deg.push(LimitSetting {
                joint,
                min_deg,
                max_deg,
            });
        }
        Ok(Self {
            target_cm: raw.target_cm,
            pitch: raw.pitch,
            limits_deg,
            map: raw.map,
        })
    }
}

/// One choice of a question.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Choice {
    /// What checks call it (`"answer"` is this id when it is picked).
    pub id: String,
    /// What the student reads.
    pub text: Text,
}

/// A multiple-choice question the page shows with the step; the check tests `answer`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Question {
    /// The question.
    pub prompt: Text,
    /// Its choices, in the order shown.
    pub choices: Vec<Choice>,
}

/// One step: read, do, get checked.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// The short explanation shown first.
    pub explanation: Text,
    /// What the student is to do.
    pub task: Text,
    /// What the page shows after a wrong try.
    pub hint: Text,
    /// What the page sets when the step begins.
    pub setup: Setup,
    /// A multiple-choice question, when the step has one.
    pub question: Option<Question>,
    /// When the step is done.
    pub check: Check,
}

/// An id of lowercase letters, digits and `-`.
fn is_id(s: &str) -> bool {
    !s.is_empty()
        && s.len() <= 64
        && s.bytes()
            .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-' || b == b'_')
}

impl<'de> Deserialize<'de> for Step {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Raw {
            explanation: Text,
            task: Text,
            hint: Text,
            #[serde(default)]
            setup: Setup,
            question: Option<Question>,
            check: Check,
        }
        let raw = Raw::deserialize(d)?;
        let ids: Vec<&str> = match &raw.question {
            None => Vec::new(),
            Some(q) => {
                if q.choices.len() < 2 {
                    return Err(D::Error::custom(
                        "this step's question has fewer than two choices; give at least two",
                    ));
                }
                let mut seen = BTreeSet::new();
                for c in &q.choices {
                    if !is_id(&c.id) || c.id == "none" {
                        return Err(D::Error::custom(format_args!(
                            "choice id \"{}\" is not usable; use lowercase letters, digits and - (not \"none\", which means nothing picked)",
                            c.id
                        )));
                    }
                    if !seen.insert(c.id.as_str()) {
                        return Err(D::Error::custom(format_args!(
                            "choice id \"{}\" is given twice; give each choice its own id",
                            c.id
                        )));
                    }
                }
                seen.into_iter().collect()
            }
        };
        let mut comparisons = Vec::new();
        raw.check.comparisons(&mut comparisons);
        for Comparison { quantity, test } in &comparisons {
            let about_answer =
                *quantity == Quantity::Answer || matches!(test, Test::SameAs(Quantity::Answer, _));
            if about_answer && raw.question.is_none() {
                return Err(D::Error::custom(
                    "this step's check tests \"answer\" but the step has no \"question\"; add one with its choices",
                ));
            }
            if let (Quantity::Answer, Test::OneOf(names)) = (quantity, test)
                && let Some(bad) = names.iter().find(|n| !ids.contains(&n.as_str()))
            {
                return Err(D::Error::custom(format_args!(
                    "the check wants answer \"{bad}\", which is not a choice of this step's question (its ids: {})",
                    ids.join(", ")
                )));
            }
        }
        Ok(Self {
            explanation: raw.explanation,
            task: raw.task,
            hint: raw.hint,
            setup: raw.setup,
            question: raw.question,
            check: raw.check,
        })
    }
}

/// A lesson, read and checked: an id, a title and its steps.
#[derive(Clone, Debug, PartialEq)]
pub struct Lesson {
    /// Its id (lowercase letters, digits, `-`): what the page keeps progress under.
    pub id: String,
    /// Its title.
    pub title: Text,
    /// One or two sentences on what it teaches, if given.
    pub summary: Option<Text>,
    /// Its steps, in order.
    pub steps: Vec<Step>,
}

/// `format` and `version` only, read before the rest.
#[derive(Deserialize)]
struct Probe {
    format: Option<String>,
    version: Option<u32>,
}

/// Reads `version` and fails, at its position, when it is newer than this build.
struct VersionGate;

impl<'de> Deserialize<'de> for VersionGate {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        if u32::deserialize(d)? > LESSON_FILE_VERSION {
            Err(D::Error::custom("newer"))
        } else {
            Ok(Self)
        }
    }
}

#[derive(Deserialize)]
struct VersionAt {
    #[serde(rename = "version")]
    _version: Option<VersionGate>,
}

/// serde_json's error as [`LessonError::Syntax`], its position given apart from the message.
fn syntax(e: &serde_json::Error) -> LessonError {
    let full = e.to_string();
    // serde_json ends its message with " at line L column C".
    let message = match full.rfind(" at line ") {
        Some(i) => full[..i].to_owned(),
        None => full,
    };
    LessonError::Syntax {
        line: e.line(),
        column: e.column(),
        message,
    }
}

/// Checks the format and version, then reads `text` as a `T`.
fn read<T: for<'de> Deserialize<'de>>(text: &str, format: &'static str) -> Result<T, LessonError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    if let Ok(probe) = serde_json::from_str::<Probe>(text) {
        if probe.format.as_deref() != Some(format) {
            return Err(LessonError::NotALesson {
                found: probe.format,
                expected: format,
            });
        }
        if let Some(found) = probe.version.filter(|v| *v > LESSON_FILE_VERSION) {
            let (line, column) = match serde_json::from_str::<VersionAt>(text) {
                Err(e) => (e.line(), e.column()),
                Ok(_) => (0, 0),
            };
            return Err(LessonError::NewerVersion {
                found,
                line,
                column,
            });
        }
    }
    serde_json::from_str(text).map_err(|e| syntax(&e))
}

/// The version, checked once the newer ones are refused.
fn version<E: serde::de::Error>(v: u32) -> Result<(), E> {
    if v == LESSON_FILE_VERSION {
        Ok(())
    } else {
        Err(E::custom(format_args!(
            "version {v} is not a lesson version; write \"version\": {LESSON_FILE_VERSION}"
        )))
    }
}

impl<'de> Deserialize<'de> for Lesson {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Raw {
            #[serde(rename = "format")]
            _format: String,
            version: u32,
            id: String,
            title: Text,
            summary: Option<Text>,
            steps: Vec<Step>,
        }
        let raw = Raw::deserialize(d)?;
        version(raw.version)?;
        if !is_id(&raw.id) {
            return Err(D::Error::custom(format_args!(
                "lesson id \"{}\" is not usable; use lowercase letters, digits and -, like \"joint-limits\"",
                raw.id
            )));
        }
        if raw.steps.is_empty() || raw.steps.len() > MAX_STEPS {
            return Err(D::Error::custom(format_args!(
                "the lesson has {} steps; give 1 to {MAX_STEPS}",
                raw.steps.len()
            )));
        }
        Ok(Self {
            id: raw.id,
            title: raw.title,
            summary: raw.summary,
            steps: raw.steps,
        })
    }
}

impl Lesson {
    /// Reads and checks a lesson file's text (a leading byte-order mark is fine).
    ///
    /// # Errors
    /// [`LessonError`]: what is wrong, with the line and column where there is one.
    pub fn from_json(text: &str) -> Result<Self, LessonError> {
        read(text, LESSON_FORMAT)
    }

    /// Checks step `step` (from 0) against the page's situation: a pass, or the part of the check
    /// that failed and why. A step the lesson does not have fails, saying so.
    #[must_use]
    pub fn check(&self, step: usize, situation: &Situation) -> CheckResult {
        match self.steps.get(step) {
            Some(s) => s.check.evaluate(situation),
            None => CheckResult::fail(
                Vec::new(),
                std::format!(
                    "lesson \"{}\" has steps 1 to {}, not {}",
                    self.id,
                    self.steps.len(),
                    step + 1
                ),
            ),
        }
    }
}

/// The shipped lessons' order: `assets/lessons/index.json`, each entry a lesson id whose file is
/// `<id>.json` beside it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LessonIndex {
    /// Lesson ids in the order the page lists them.
    pub lessons: Vec<String>,
}

impl<'de> Deserialize<'de> for LessonIndex {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Raw {
            #[serde(rename = "format")]
            _format: String,
            version: u32,
            lessons: Vec<String>,
        }
        let raw = Raw::deserialize(d)?;
        version(raw.version)?;
        let mut seen = BTreeSet::new();
        for id in &raw.lessons {
            if !is_id(id) || !seen.insert(id) {
                return Err(D::Error::custom(format_args!(
                    "lesson \"{id}\" is listed twice or is not an id; list each lesson's id once"
                )));
            }
        }
        Ok(Self {
            lessons: raw.lessons,
        })
    }
}

impl LessonIndex {
    /// Reads the index's text.
    ///
    /// # Errors
    /// [`LessonError`] with the line and column.
    pub fn from_json(text: &str) -> Result<Self, LessonError> {
        read(text, INDEX_FORMAT)
    }

    /// The file name of each lesson, in order: `<id>.json`.
    pub fn files(&self) -> impl Iterator<Item = String> + '_ {
        self.lessons.iter().map(|id| id.to_string() + ".json")
    }
}
