//! The named quantities a check may test: what the page shows, and what ik-core computes from it.
//!
//! Each has a fixed name (as the file writes it), a kind (a number in one unit, a yes/no, or one
//! of a fixed set of names) and a meaning, all listed here once: the reader checks a file's names
//! and operands against this table, the docs (`docs/LESSONS.md`) list the same table, and a test
//! holds the two together. Centimetres and degrees, as a student reads them.

use std::borrow::ToOwned;
use std::format;
use std::string::String;
use std::vec::Vec;

use crate::joints::Joint;
use crate::kinematics::target::Branch;

/// The unit a number is in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unit {
    /// Centimetres.
    Cm,
    /// Degrees.
    Deg,
    /// Microseconds (a servo pulse).
    Us,
    /// Centimetres of tip movement per degree of servo error.
    CmPerDeg,
    /// A count (a whole number).
    Count,
}

impl Unit {
    /// How the unit is written after a number ("cm", "°", …).
    #[must_use]
    pub const fn symbol(self) -> &'static str {
        match self {
            Self::Cm => "cm",
            Self::Deg => "°",
            Self::Us => "µs",
            Self::CmPerDeg => "cm/°",
            Self::Count => "",
        }
    }
}

/// The names a name-valued quantity may take.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Names {
    /// One of these.
    Fixed(&'static [&'static str]),
    /// The ids of the step's question's choices (`answer`).
    Choices,
}

/// What kind of value a quantity has, and so which tests apply to it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A number in this unit: `equals`, `at_least`, `at_most`, `between`.
    Number(Unit),
    /// Yes or no: `is` with `true` or `false`.
    Flag,
    /// One of a set of names: `is`, `one_of`.
    Name(Names),
}

/// The four solution branches' names.
pub const BRANCH_NAMES: [&str; 4] = [
    Branch::ALL[0].name(),
    Branch::ALL[1].name(),
    Branch::ALL[2].name(),
    Branch::ALL[3].name(),
];

/// Branch names, and `none` (not reachable).
const BRANCH_OR_NONE: &[&str] = &[
    BRANCH_NAMES[0],
    BRANCH_NAMES[1],
    BRANCH_NAMES[2],
    BRANCH_NAMES[3],
    "none",
];

/// Why a target failed, as [`crate::IkError::code`] says, and `none` (it did not fail).
pub const FAILURE_NAMES: &[&str] = &[
    "none",
    "not_finite",
    "out_of_reach",
    "too_close",
    "pitch_infeasible",
    "joint_limit",
];

/// The joints' keys ([`Joint::key`]), and `none`.
const JOINT_OR_NONE: &[&str] = &[
    "base",
    "shoulder",
    "elbow",
    "wrist_pitch",
    "wrist_roll",
    "gripper",
    "none",
];

/// The page's pitch policies.
pub const PITCH_MODES: &[&str] = &["auto", "fixed"];

/// The page's map modes ([`super::MapMode`]).
pub const MAP_NAMES: &[&str] = &["sensitivity", "dexterity", "predicted"];

/// The four active joints, whose angles IK solves.
const ACTIVE: [Joint; 4] = [
    Joint::Base,
    Joint::Shoulder,
    Joint::Elbow,
    Joint::WristPitch,
];

/// A quantity a check tests.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Quantity {
    /// `target.x_cm`, `target.y_cm`, `target.z_cm`: the target (cm), axis 0, 1 or 2.
    Target(usize),
    /// `pitch.mode`: `auto` or `fixed`.
    PitchMode,
    /// `pitch.deg`: the fixed pitch, or auto's preferred pitch (°).
    PitchDeg,
    /// `reachable`: whether the page's solve found a pose within the limits.
    Reachable,
    /// `failure`: why not ([`FAILURE_NAMES`]).
    Failure,
    /// `failure.joint`: the joint whose limit the failure names, or `none`.
    FailureJoint,
    /// `branch`: the solved pose's branch, or `none`.
    Branch,
    /// `joints.<joint>_deg`: a solved active joint's angle (°).
    JointDeg(Joint),
    /// `tool_pitch_deg`: the solved pose's tool pitch (°).
    ToolPitchDeg,
    /// `limits.<joint>.min_deg`: a joint's lower limit (°).
    LimitMin(Joint),
    /// `limits.<joint>.max_deg`: a joint's upper limit (°).
    LimitMax(Joint),
    /// `limits.<joint>.span_deg`: how wide a joint's range is (°).
    LimitSpan(Joint),
    /// `map`: the map mode shown.
    Map,
    /// `answer`: the choice picked for the step's question, or `none`.
    Answer,
    /// `arm.l1_cm`, `arm.l2_cm`, `arm.l3_cm`, `arm.base_height_cm`: 0–2 a link, 3 the base.
    ArmLength(usize),
    /// `distance.base_cm`: the target's distance from the base's centre on the table (cm).
    DistanceBase,
    /// `distance.axis_cm`: its horizontal distance from the base's turning axis (cm).
    DistanceAxis,
    /// `distance.shoulder_cm`: its distance from the shoulder joint (cm).
    DistanceShoulder,
    /// `reach.max_cm`: the farthest the tip gets from the shoulder, given the elbow's range (cm).
    MaxReach,
    /// `reach.min_cm`: the nearest the tip gets to the shoulder (cm).
    MinReach,
    /// `reachable_at_pitch` with `pitch_deg`: whether the target is reached within the limits at
    /// that fixed tool pitch (°).
    ReachableAtPitch(f32),
    /// `in_limit_branches`: how many of the four branches reach the target within the limits,
    /// with the page's pitch, or with `pitch_deg` when given (°).
    InLimitBranches(Option<f32>),
    /// `pitch_range_deg`: the total width of the tool pitches that reach the target within the
    /// limits (°), as the dexterity map shows; 0 where none does.
    PitchRange,
    /// `sensitivity_cm_per_deg`: how far the tip moves per degree of servo error at the solved
    /// pose, all four servos together (cm/°), as the sensitivity map shows.
    Sensitivity,
    /// `pulse_us.<joint>`: the servo pulse for the solved pose (µs).
    Pulse(Joint),
}

/// One row of the table: the name as written, and what it means.
#[derive(Clone, Copy, Debug)]
pub struct QuantityInfo {
    /// The name, as a file writes it (`<joint>` stands for a joint's key).
    pub name: &'static str,
    /// Its kind.
    pub kind: Kind,
    /// What it means, for the docs and the CLI.
    pub meaning: &'static str,
}

const fn row(name: &'static str, kind: Kind, meaning: &'static str) -> QuantityInfo {
    QuantityInfo {
        name,
        kind,
        meaning,
    }
}

/// Every quantity, as the docs list them.
pub const QUANTITIES: &[QuantityInfo] = &[
    row(
        "target.x_cm",
        Kind::Number(Unit::Cm),
        "the target, forward from the base",
    ),
    row(
        "target.y_cm",
        Kind::Number(Unit::Cm),
        "the target, to the base's left",
    ),
    row(
        "target.z_cm",
        Kind::Number(Unit::Cm),
        "the target, up from the table",
    ),
    row(
        "pitch.mode",
        Kind::Name(Names::Fixed(PITCH_MODES)),
        "the page's tool pitch: auto or fixed",
    ),
    row(
        "pitch.deg",
        Kind::Number(Unit::Deg),
        "the fixed pitch, or auto's preferred one (−90 points down)",
    ),
    row(
        "reachable",
        Kind::Flag,
        "the page's solve found a pose within the limits",
    ),
    row(
        "failure",
        Kind::Name(Names::Fixed(FAILURE_NAMES)),
        "why the target is not reached, or none",
    ),
    row(
        "failure.joint",
        Kind::Name(Names::Fixed(JOINT_OR_NONE)),
        "the joint whose limit the failure names, or none",
    ),
    row(
        "branch",
        Kind::Name(Names::Fixed(BRANCH_OR_NONE)),
        "the solved pose's branch, or none",
    ),
    row(
        "joints.<joint>_deg",
        Kind::Number(Unit::Deg),
        "a solved angle: base, shoulder, elbow, wrist_pitch",
    ),
    row(
        "tool_pitch_deg",
        Kind::Number(Unit::Deg),
        "the solved pose's tool pitch",
    ),
    row(
        "limits.<joint>.min_deg",
        Kind::Number(Unit::Deg),
        "a joint's lower limit (any of the six)",
    ),
    row(
        "limits.<joint>.max_deg",
        Kind::Number(Unit::Deg),
        "a joint's upper limit",
    ),
    row(
        "limits.<joint>.span_deg",
        Kind::Number(Unit::Deg),
        "how wide a joint's range is, max − min",
    ),
    row(
        "map",
        Kind::Name(Names::Fixed(MAP_NAMES)),
        "the map shown: sensitivity, dexterity or predicted",
    ),
    row(
        "answer",
        Kind::Name(Names::Choices),
        "the choice picked for the step's question, or none",
    ),
    row(
        "arm.l1_cm",
        Kind::Number(Unit::Cm),
        "upper arm, shoulder to elbow",
    ),
    row(
        "arm.l2_cm",
        Kind::Number(Unit::Cm),
        "forearm, elbow to wrist",
    ),
    row(
        "arm.l3_cm",
        Kind::Number(Unit::Cm),
        "hand, wrist to tool tip",
    ),
    row(
        "arm.base_height_cm",
        Kind::Number(Unit::Cm),
        "the shoulder's height above the table",
    ),
    row(
        "distance.base_cm",
        Kind::Number(Unit::Cm),
        "the target's distance from the base's centre on the table",
    ),
    row(
        "distance.axis_cm",
        Kind::Number(Unit::Cm),
        "the target's distance from the base's turning axis, across the table",
    ),
    row(
        "distance.shoulder_cm",
        Kind::Number(Unit::Cm),
        "the target's distance from the shoulder joint",
    ),
    row(
        "reach.max_cm",
        Kind::Number(Unit::Cm),
        "the farthest the tip gets from the shoulder",
    ),
    row(
        "reach.min_cm",
        Kind::Number(Unit::Cm),
        "the nearest the tip gets to the shoulder",
    ),
    row(
        "reachable_at_pitch",
        Kind::Flag,
        "the target is reached within the limits at the fixed pitch pitch_deg",
    ),
    row(
        "in_limit_branches",
        Kind::Number(Unit::Count),
        "branches (of 4) that reach the target within the limits; at pitch_deg if given",
    ),
    row(
        "pitch_range_deg",
        Kind::Number(Unit::Deg),
        "total width of the tool pitches that reach the target (the dexterity map)",
    ),
    row(
        "sensitivity_cm_per_deg",
        Kind::Number(Unit::CmPerDeg),
        "tip movement per degree of servo error at the solved pose (the sensitivity map)",
    ),
    row(
        "pulse_us.<joint>",
        Kind::Number(Unit::Us),
        "the servo pulse for the solved pose (any of the six)",
    ),
];

/// The joint with this key ([`Joint::key`]).
fn joint(key: &str) -> Option<Joint> {
    Joint::ALL.into_iter().find(|j| j.key() == key)
}

/// Why a quantity's name or parameter is not usable: a sentence saying what to write instead.
pub type NameProblem = String;

impl Quantity {
    /// The quantity `name` means, with its `pitch_deg` parameter if the check gives one.
    ///
    /// # Errors
    /// A sentence when the name is unknown or the parameter is missing or not wanted.
    pub fn parse(name: &str, pitch_deg: Option<f32>) -> Result<Self, NameProblem> {
        let q = Self::parse_name(name, pitch_deg).ok_or_else(|| unknown(name))?;
        match (q, pitch_deg) {
            (Self::ReachableAtPitch(_), None) => Err(
                "\"reachable_at_pitch\" needs \"pitch_deg\": the fixed tool pitch to try (−90 points down, 0 straight out)"
                    .to_owned(),
            ),
            (Self::ReachableAtPitch(_) | Self::InLimitBranches(_), Some(_)) | (_, None) => Ok(q),
            (_, Some(_)) => Err(format!(
                "\"{name}\" takes no \"pitch_deg\" (only reachable_at_pitch and in_limit_branches do); remove it"
            )),
        }
    }

    /// Why `name` names no quantity at all (whatever its parameter), if it does not: the
    /// reader says so where the name is written, not at the end of its comparison.
    pub(crate) fn unknown_name(name: &str) -> Option<NameProblem> {
        Self::parse_name(name, Some(0.0))
            .is_none()
            .then(|| unknown(name))
    }

    fn parse_name(name: &str, pitch_deg: Option<f32>) -> Option<Self> {
        let q = match name {
            "target.x_cm" => Self::Target(0),
            "target.y_cm" => Self::Target(1),
            "target.z_cm" => Self::Target(2),
            "pitch.mode" => Self::PitchMode,
            "pitch.deg" => Self::PitchDeg,
            "reachable" => Self::Reachable,
            "failure" => Self::Failure,
            "failure.joint" => Self::FailureJoint,
            "branch" => Self::Branch,
            "tool_pitch_deg" => Self::ToolPitchDeg,
            "map" => Self::Map,
            "answer" => Self::Answer,
            "arm.l1_cm" => Self::ArmLength(0),
            "arm.l2_cm" => Self::ArmLength(1),
            "arm.l3_cm" => Self::ArmLength(2),
            "arm.base_height_cm" => Self::ArmLength(3),
            "distance.base_cm" => Self::DistanceBase,
            "distance.axis_cm" => Self::DistanceAxis,
            "distance.shoulder_cm" => Self::DistanceShoulder,
            "reach.max_cm" => Self::MaxReach,
            "reach.min_cm" => Self::MinReach,
            "reachable_at_pitch" => Self::ReachableAtPitch(pitch_deg.unwrap_or(0.0)),
            "in_limit_branches" => Self::InLimitBranches(pitch_deg),
            "pitch_range_deg" => Self::PitchRange,
            "sensitivity_cm_per_deg" => Self::Sensitivity,
            _ => return Self::parse_joint_name(name),
        };
        Some(q)
    }

    fn parse_joint_name(name: &str) -> Option<Self> {
        if let Some(rest) = name.strip_prefix("joints.") {
            let j = joint(rest.strip_suffix("_deg")?)?;
            return ACTIVE.contains(&j).then_some(Self::JointDeg(j));
        }
        if let Some(key) = name.strip_prefix("pulse_us.") {
            return joint(key).map(Self::Pulse);
        }
        let rest = name.strip_prefix("limits.")?;
        let (key, end) = rest.split_once('.')?;
        let j = joint(key)?;
        match end {
            "min_deg" => Some(Self::LimitMin(j)),
            "max_deg" => Some(Self::LimitMax(j)),
            "span_deg" => Some(Self::LimitSpan(j)),
            _ => None,
        }
    }

    /// The name as a file writes it.
    #[must_use]
    pub fn name(&self) -> String {
        let axis = ["x", "y", "z"];
        let arm = ["l1", "l2", "l3", "base_height"];
        match *self {
            Self::Target(i) => format!("target.{}_cm", axis[i.min(2)]),
            Self::ArmLength(i) => format!("arm.{}_cm", arm[i.min(3)]),
            Self::JointDeg(j) => format!("joints.{}_deg", j.key()),
            Self::LimitMin(j) => format!("limits.{}.min_deg", j.key()),
            Self::LimitMax(j) => format!("limits.{}.max_deg", j.key()),
            Self::LimitSpan(j) => format!("limits.{}.span_deg", j.key()),
            Self::Pulse(j) => format!("pulse_us.{}", j.key()),
            Self::ReachableAtPitch(p) => format!("reachable_at_pitch (pitch {p}°)"),
            Self::InLimitBranches(Some(p)) => format!("in_limit_branches (pitch {p}°)"),
            _ => QUANTITIES[self.row()].name.to_owned(),
        }
    }

    /// This quantity's row in [`QUANTITIES`].
    fn row(&self) -> usize {
        match self {
            Self::Target(i) => *i,
            Self::PitchMode => 3,
            Self::PitchDeg => 4,
            Self::Reachable => 5,
            Self::Failure => 6,
            Self::FailureJoint => 7,
            Self::Branch => 8,
            Self::JointDeg(_) => 9,
            Self::ToolPitchDeg => 10,
            Self::LimitMin(_) => 11,
            Self::LimitMax(_) => 12,
            Self::LimitSpan(_) => 13,
            Self::Map => 14,
            Self::Answer => 15,
            Self::ArmLength(i) => 16 + *i,
            Self::DistanceBase => 20,
            Self::DistanceAxis => 21,
            Self::DistanceShoulder => 22,
            Self::MaxReach => 23,
            Self::MinReach => 24,
            Self::ReachableAtPitch(_) => 25,
            Self::InLimitBranches(_) => 26,
            Self::PitchRange => 27,
            Self::Sensitivity => 28,
            Self::Pulse(_) => 29,
        }
    }

    /// Its kind: which tests apply and what their operands must be.
    #[must_use]
    pub fn kind(&self) -> Kind {
        QUANTITIES[self.row()].kind
    }
}

/// "unknown quantity", with the names that share its first part when there are any.
fn unknown(name: &str) -> NameProblem {
    if let Some(j) = joint(name) {
        let k = j.key();
        return format!(
            "unknown quantity \"{name}\"; a joint's quantities are joints.{k}_deg, limits.{k}.min_deg, limits.{k}.max_deg, limits.{k}.span_deg and pulse_us.{k}"
        );
    }
    let head = name.split('.').next().unwrap_or(name);
    let near: Vec<&str> = QUANTITIES
        .iter()
        .map(|q| q.name)
        .filter(|n| n.split('.').next() == Some(head))
        .collect();
    if near.is_empty() {
        format!(
            "unknown quantity \"{name}\"; the quantities are listed in docs/LESSONS.md (target.x_cm, reachable, branch, …)"
        )
    } else {
        format!(
            "unknown quantity \"{name}\"; did you mean one of {}? (<joint> is base, shoulder, elbow, wrist_pitch, wrist_roll or gripper)",
            near.join(", ")
        )
    }
}
