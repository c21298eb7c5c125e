//! The program file: one versioned JSON format for the page, the CLI and the firmware's loader.
//! Centimetres and degrees here, as a person writes them; radians from [`ProgramFile::to_program`]
//! on.
//!
//! ```json
//! {
//!   "format": "reachlab program",
//!   "version": 1,
//!   "name": "touch down",
//!   "limits": { "speed_dps": 60, "accel_dps2": 120, "line_speed_cm_s": 4, "line_accel_cm_s2": 20 },
//!   "waypoints": [
//!     { "name": "ready", "joints_deg": [0, 90, -30, -60, 0, 90] },
//!     { "name": "over the spot", "tip": { "x_cm": 20, "y_cm": 0, "z_cm": 6, "pitch_deg": -90 },
//!       "move": "joint", "dwell_s": 0.5, "gripper_deg": 150 },
//!     { "name": "down", "tip": { "x_cm": 20, "y_cm": 0, "z_cm": 3, "pitch_deg": "auto" },
//!       "move": "line" }
//!   ]
//! }
//! ```
//!
//! | field | meaning |
//! |---|---|
//! | `format` | always `"reachlab program"`: what the file is |
//! | `version` | the format's version, [`PROGRAM_FILE_VERSION`]; a newer one is refused with what to do |
//! | `name` | the program's name (optional) |
//! | `limits` | optional, each field too: every joint's top speed (°/s) and acceleration (°/s²), the tip's along a line (cm/s, cm/s²); defaults [`crate::motion::DEFAULT_SPEED_DPS`], [`super::DEFAULT_ACCEL_DPS2`], [`super::DEFAULT_LINE_SPEED_CM_S`], [`super::DEFAULT_LINE_ACCEL_CM_S2`] |
//! | `waypoints[].name` | what messages call it |
//! | `waypoints[].tip` | a tool-tip target: `x_cm`, `y_cm`, `z_cm`, and `pitch_deg` (−90 points down) or `"auto"` (the default: nearest straight down) |
//! | `waypoints[].joints_deg` | or all six angles (°) in [`crate::Joint::ALL`] order: base, shoulder, elbow, wrist pitch, wrist roll, gripper |
//! | `waypoints[].move` | `"joint"` (default) or `"line"`: how it is reached from the previous one |
//! | `waypoints[].dwell_s` | how long to stay (s, default 0) |
//! | `waypoints[].gripper_deg`, `wrist_roll_deg` | with `tip` only: those joints there; left out, kept from the waypoint before (the first, the arm's home) |
//!
//! Reading is in two steps: [`ProgramFile::from_json`] takes the text (the format and version
//! first, so a newer file is refused for its version, not for a field this build does not know;
//! then the JSON, a mistake given with its line and column; unknown fields are mistakes), and
//! [`ProgramFile::to_program`] checks the values. The page edits a [`ProgramFile`] and writes it
//! back with [`ProgramFile::to_json`].

use std::borrow::ToOwned;
use std::fmt;
use std::string::{String, ToString};
use std::vec::Vec;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::arm::Arm;
use crate::joints::Pose;
use crate::kinematics::target::{MAX_COORDINATE_CM, MAX_PITCH_DEG, PitchPolicy, Target};
use crate::math::deg;

use super::error::PlanError;
use super::trajectory::Trajectory;
use super::waypoint::{Goal, MoveKind, PlanLimits, Waypoint};

/// What the `format` field says.
pub const PROGRAM_FORMAT: &str = "reachlab program";

/// The program file format's version this build writes, and the newest it reads.
pub const PROGRAM_FILE_VERSION: u32 = 1;

/// Longest dwell a waypoint may ask for (s): an hour.
pub const MAX_DWELL_S: f32 = 3600.0;

/// A tool pitch as the file writes it: degrees, or `"auto"`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum PitchFile {
    /// The reaching pitch nearest straight down ([`PitchPolicy::auto`]).
    #[default]
    Auto,
    /// This pitch (°).
    Degrees(f32),
}

impl Serialize for PitchFile {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match *self {
            Self::Auto => s.serialize_str("auto"),
            Self::Degrees(d) => s.serialize_f32(d),
        }
    }
}

impl<'de> Deserialize<'de> for PitchFile {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit;
        impl serde::de::Visitor<'_> for Visit {
            type Value = PitchFile;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a pitch in degrees (-90 points down) or \"auto\"")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<PitchFile, E> {
                if v.eq_ignore_ascii_case("auto") {
                    Ok(PitchFile::Auto)
                } else {
                    Err(E::invalid_value(serde::de::Unexpected::Str(v), &self))
                }
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<PitchFile, E> {
                Ok(PitchFile::Degrees(v as f32))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<PitchFile, E> {
                Ok(PitchFile::Degrees(v as f32))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<PitchFile, E> {
                Ok(PitchFile::Degrees(v as f32))
            }
        }
        d.deserialize_any(Visit)
    }
}

/// A tool-tip target as written (cm, °).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TipFile {
    /// x (cm), forward from the base.
    pub x_cm: f32,
    /// y (cm), to the left.
    pub y_cm: f32,
    /// z (cm), up from the table.
    pub z_cm: f32,
    /// Tool pitch.
    #[serde(default)]
    pub pitch_deg: PitchFile,
}

/// One waypoint as written.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointFile {
    /// What messages call it.
    #[serde(default)]
    pub name: String,
    /// A tool-tip target, or …
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip: Option<TipFile>,
    /// … all six joint angles (°), [`crate::Joint::ALL`] order.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joints_deg: Option<[f32; 6]>,
    /// How it is reached.
    #[serde(rename = "move", default)]
    pub kind: MoveKind,
    /// How long to stay (s).
    #[serde(default)]
    pub dwell_s: f32,
    /// The gripper there (°), with `tip`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gripper_deg: Option<f32>,
    /// The wrist roll there (°), with `tip`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wrist_roll_deg: Option<f32>,
}

/// The limits as written; each left out takes its default.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsFile {
    /// Every joint's top speed (°/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_dps: Option<f32>,
    /// Every joint's top acceleration (°/s²).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accel_dps2: Option<f32>,
    /// The tip's top speed along a line (cm/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub line_speed_cm_s: Option<f32>,
    /// The tip's top acceleration along a line (cm/s²).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub line_accel_cm_s2: Option<f32>,
}

/// A program file, as written.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProgramFile {
    /// Always [`PROGRAM_FORMAT`].
    pub format: String,
    /// The format's version.
    pub version: u32,
    /// The program's name.
    #[serde(default)]
    pub name: String,
    /// Speed and acceleration limits.
    #[serde(default)]
    pub limits: LimitsFile,
    /// The waypoints, in order.
    pub waypoints: Vec<WaypointFile>,
}

/// Only the format and version, everything else ignored: read first.
#[derive(Deserialize)]
struct Probe {
    format: Option<String>,
    version: Option<u32>,
}

/// What is wrong with one waypoint as written.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum WaypointProblem {
    /// Neither `tip` nor `joints_deg`.
    NoGoal,
    /// Both `tip` and `joints_deg`.
    TwoGoals,
    /// `gripper_deg` or `wrist_roll_deg` beside `joints_deg`, which already has them.
    HeldTwice,
    /// A number beyond what the field can mean.
    OutOfBounds {
        /// The field.
        field: &'static str,
        /// The value given.
        value: f32,
        /// The largest magnitude allowed.
        max: f32,
        /// Its unit.
        unit: &'static str,
    },
    /// A negative dwell.
    NegativeDwell,
}

/// Why a program file cannot be used. Each says what is wrong and what to do.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum ProgramError {
    /// The text is not JSON, or a field is missing, unknown or of the wrong type.
    Syntax {
        /// Line (1-based).
        line: usize,
        /// Column (1-based).
        column: usize,
        /// The parser's words.
        message: String,
    },
    /// The `format` field is missing or names something else.
    NotAProgram {
        /// What it says, if anything.
        found: Option<String>,
    },
    /// The file is of a newer format version than this build reads.
    NewerVersion {
        /// Its version.
        found: u32,
    },
    /// The program has no waypoints.
    NoWaypoints,
    /// A limit is not a positive number.
    Limit {
        /// The field.
        field: &'static str,
        /// The value given.
        value: f32,
    },
    /// A waypoint is written wrongly.
    Waypoint {
        /// Its index (0-based).
        index: usize,
        /// Its name.
        name: String,
        /// What is wrong.
        problem: WaypointProblem,
    },
    /// The program is well written but cannot run on this arm.
    Infeasible {
        /// The name of the waypoint it fails at.
        name: String,
        /// Where and why.
        error: PlanError,
    },
}

impl ProgramError {
    /// A short, stable, machine-readable name for the reason.
    #[must_use]
    pub fn code(&self) -> &'static str {
        match self {
            Self::Syntax { .. } => "bad_program_json",
            Self::NotAProgram { .. } => "not_a_program",
            Self::NewerVersion { .. } => "newer_program_version",
            Self::NoWaypoints => "no_waypoints",
            Self::Limit { .. } => "bad_program_limit",
            Self::Waypoint { .. } => "bad_waypoint",
            Self::Infeasible { error, .. } => error.code(),
        }
    }
}

/// `waypoint 3 "lift"`, or `waypoint 3` when it has no name.
struct Named<'a>(usize, &'a str);

impl fmt::Display for Named<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.1.is_empty() {
            write!(f, "waypoint {}", self.0 + 1)
        } else {
            write!(f, "waypoint {} \"{}\"", self.0 + 1, self.1)
        }
    }
}

impl fmt::Display for ProgramError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Syntax {
                line,
                column,
                message,
            } => write!(
                f,
                "program file line {line}, column {column}: {message}; fix it there (the format is in reachlab's program docs, and assets/programs/ has examples)"
            ),
            Self::NotAProgram { found: None } => write!(
                f,
                "this is not a program file: it has no \"format\": \"{PROGRAM_FORMAT}\"; start from an example in assets/programs/"
            ),
            Self::NotAProgram { found: Some(other) } => write!(
                f,
                "this is not a program file: its format is \"{other}\", not \"{PROGRAM_FORMAT}\"; start from an example in assets/programs/"
            ),
            Self::NewerVersion { found } => write!(
                f,
                "this program file is version {found}; this reachlab reads up to version {PROGRAM_FILE_VERSION}: update reachlab to read it"
            ),
            Self::NoWaypoints => {
                f.write_str("the program has no waypoints; add at least one to \"waypoints\"")
            }
            Self::Limit { field, value } => write!(
                f,
                "limits.{field} = {value} is not usable; give a positive number, or leave it out for the default"
            ),
            Self::Waypoint {
                index,
                name,
                problem,
            } => {
                let who = Named(*index, name);
                match *problem {
                    WaypointProblem::NoGoal => write!(
                        f,
                        "{who} says neither where to go nor the joint angles; give \"tip\" (x_cm, y_cm, z_cm, pitch_deg) or \"joints_deg\" (six angles)"
                    ),
                    WaypointProblem::TwoGoals => {
                        write!(f, "{who} gives both \"tip\" and \"joints_deg\"; keep one")
                    }
                    WaypointProblem::HeldTwice => write!(
                        f,
                        "{who} gives \"joints_deg\", which has the wrist roll and gripper already; drop \"gripper_deg\" and \"wrist_roll_deg\""
                    ),
                    WaypointProblem::OutOfBounds {
                        field,
                        value,
                        max,
                        unit,
                    } => write!(
                        f,
                        "{who}: {field} = {value} is beyond ±{max} {unit}; check the unit (centimetres, degrees, seconds)"
                    ),
                    WaypointProblem::NegativeDwell => {
                        write!(f, "{who}: dwell_s is negative; give 0 or more seconds")
                    }
                }
            }
            Self::Infeasible { name, error } => {
                let who = Named(error.waypoint, name);
                match error.location {
                    super::Location::Setup => fmt::Display::fmt(&error.problem, f),
                    location => write!(f, "{who}, {location}: {}", error.problem),
                }
            }
        }
    }
}

impl std::error::Error for ProgramError {}

/// A program checked and in the crate's units, its waypoints' names beside them.
#[derive(Clone, Debug, PartialEq)]
pub struct Program {
    /// The program's name.
    pub name: String,
    /// The limits (defaults filled in).
    pub limits: PlanLimits,
    /// The waypoints (cm, rad).
    pub waypoints: Vec<Waypoint>,
    /// Their names, one per waypoint.
    pub names: Vec<String>,
}

impl Program {
    /// Reads and checks a program file's text: [`ProgramFile::from_json`], then
    /// [`ProgramFile::to_program`].
    ///
    /// # Errors
    /// [`ProgramError`] for the first problem.
    pub fn from_json(text: &str) -> Result<Self, ProgramError> {
        ProgramFile::from_json(text)?.to_program()
    }

    /// Plans the program on `arm` from `current`, the arm's pose now.
    ///
    /// # Errors
    /// [`ProgramError::Infeasible`] naming the waypoint, where and why.
    pub fn plan(&self, arm: &Arm, current: Pose) -> Result<Trajectory, ProgramError> {
        Trajectory::plan(arm, &self.limits, current, &self.waypoints).map_err(|error| {
            let name = self.names.get(error.waypoint).cloned().unwrap_or_default();
            ProgramError::Infeasible { name, error }
        })
    }
}

impl ProgramFile {
    /// Reads a program file's text (a leading byte-order mark is fine).
    ///
    /// # Errors
    /// [`ProgramError::NotAProgram`], [`ProgramError::NewerVersion`] or
    /// [`ProgramError::Syntax`] with the line and column.
    pub fn from_json(text: &str) -> Result<Self, ProgramError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        if let Ok(probe) = serde_json::from_str::<Probe>(text) {
            match probe.format {
                Some(f) if f == PROGRAM_FORMAT => {}
                found => return Err(ProgramError::NotAProgram { found }),
            }
            if let Some(found) = probe.version.filter(|v| *v > PROGRAM_FILE_VERSION) {
                return Err(ProgramError::NewerVersion { found });
            }
        }
        serde_json::from_str(text).map_err(|e| {
            let full = e.to_string();
            // serde_json ends its message with " at line L column C"; the line and column are
            // given on their own.
            let message = match full.rfind(" at line ") {
                Some(i) => full[..i].to_owned(),
                None => full,
            };
            ProgramError::Syntax {
                line: e.line(),
                column: e.column(),
                message,
            }
        })
    }

    /// The file as indented JSON, in the current version.
    #[must_use]
    pub fn to_json(&self) -> String {
        let file = Self {
            format: PROGRAM_FORMAT.to_owned(),
            version: PROGRAM_FILE_VERSION,
            ..self.clone()
        };
        // Plain data with string keys: serde_json cannot fail on it.
        serde_json::to_string_pretty(&file).unwrap_or_default()
    }

    /// The values checked and turned into the crate's units.
    ///
    /// # Errors
    /// [`ProgramError::NoWaypoints`], [`ProgramError::Limit`] or [`ProgramError::Waypoint`].
    pub fn to_program(&self) -> Result<Program, ProgramError> {
        if self.waypoints.is_empty() {
            return Err(ProgramError::NoWaypoints);
        }
        let defaults = PlanLimits::default();
        let l = &self.limits;
        let limit = |field: &'static str, given: Option<f32>, default: f32| match given {
            None => Ok(default),
            Some(v) if v.is_finite() && v > 0.0 => Ok(v),
            Some(value) => Err(ProgramError::Limit { field, value }),
        };
        let speed = limit(
            "speed_dps",
            l.speed_dps,
            crate::math::to_deg(defaults.joints.max_speed[0]),
        )?;
        let accel = limit(
            "accel_dps2",
            l.accel_dps2,
            crate::math::to_deg(defaults.joints.max_accel[0]),
        )?;
        let line_speed = limit("line_speed_cm_s", l.line_speed_cm_s, defaults.line_speed)?;
        let line_accel = limit("line_accel_cm_s2", l.line_accel_cm_s2, defaults.line_accel)?;
        let limits = PlanLimits::uniform_degrees(speed, accel, line_speed, line_accel);
        let mut waypoints = Vec::with_capacity(self.waypoints.len());
        for (index, w) in self.waypoints.iter().enumerate() {
            let waypoint = w.to_waypoint().map_err(|problem| ProgramError::Waypoint {
                index,
                name: w.name.clone(),
                problem,
            })?;
            waypoints.push(waypoint);
        }
        Ok(Program {
            name: self.name.clone(),
            limits,
            waypoints,
            names: self.waypoints.iter().map(|w| w.name.to_string()).collect(),
        })
    }
}

/// `value` when its magnitude is at most `max`.
fn bounded(
    field: &'static str,
    value: f32,
    max: f32,
    unit: &'static str,
) -> Result<f32, WaypointProblem> {
    if value.is_finite() && value.abs() <= max {
        Ok(value)
    } else {
        Err(WaypointProblem::OutOfBounds {
            field,
            value,
            max,
            unit,
        })
    }
}

impl WaypointFile {
    /// The waypoint in the crate's units.
    ///
    /// # Errors
    /// The [`WaypointProblem`].
    pub fn to_waypoint(&self) -> Result<Waypoint, WaypointProblem> {
        let angle = |field, v: f32| bounded(field, v, MAX_PITCH_DEG, "degrees").map(deg);
        let held = |field, v: Option<f32>| v.map(|v| angle(field, v)).transpose();
        let goal = match (&self.tip, &self.joints_deg) {
            (None, None) => return Err(WaypointProblem::NoGoal),
            (Some(_), Some(_)) => return Err(WaypointProblem::TwoGoals),
            (Some(t), None) => {
                let c = |field, v| bounded(field, v, MAX_COORDINATE_CM, "cm");
                let pitch = match t.pitch_deg {
                    PitchFile::Auto => PitchPolicy::auto(),
                    PitchFile::Degrees(d) => PitchPolicy::Fixed(angle("pitch_deg", d)?),
                };
                Goal::Tip {
                    target: Target::new(c("x_cm", t.x_cm)?, c("y_cm", t.y_cm)?, c("z_cm", t.z_cm)?)
                        .with_pitch(pitch),
                    wrist_roll: held("wrist_roll_deg", self.wrist_roll_deg)?,
                    gripper: held("gripper_deg", self.gripper_deg)?,
                }
            }
            (None, Some(j)) => {
                if self.gripper_deg.is_some() || self.wrist_roll_deg.is_some() {
                    return Err(WaypointProblem::HeldTwice);
                }
                let mut rad = [0.0; 6];
                for (r, d) in rad.iter_mut().zip(j) {
                    *r = angle("joints_deg", *d)?;
                }
                Goal::Pose(Pose::from_array(rad))
            }
        };
        if self.dwell_s < 0.0 {
            return Err(WaypointProblem::NegativeDwell);
        }
        let dwell_s = bounded("dwell_s", self.dwell_s, MAX_DWELL_S, "s")?;
        Ok(Waypoint {
            goal,
            kind: self.kind,
            dwell_s,
        })
    }
}
