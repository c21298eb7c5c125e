//! The arm panel's logic: which numbers of the arm a student may change, what a typed value
//! means, and the arm as the JSON file that `reachlab --arm FILE` reads ([`file`]).
//!
//! Plain data, tested on the host; `ui::arm` only wires it to the page. Every check is
//! ik-core's own: [`Arm::validate`] for the lengths, the limits and each servo's pulse range for
//! the limits (a hobby servo cannot be driven past its travel; the CLI and the firmware refuse
//! such an arm the same way), and, for a file, the CLI's reading of the JSON (serde_json into
//! ik-core's `ArmFile`, its format version first). A value that fails leaves the last good arm in
//! use.
//!
//! Units at the interface are the file's: centimetres and degrees.

pub mod file;

use core::fmt;

use ik_core::math::{deg, to_deg};
use ik_core::{Arm, ArmError, Joint, JointLimit, Joints, ServoError};

use crate::i18n::{number, parse_number, t, t_with, with_active};

pub use file::{
    FileError, MAX_FILE_BYTES, check_size, from_file, quoted_name, restore, restore_notice, to_file,
};

/// The joints whose limits the panel edits: the four the solver moves.
pub const JOINTS: [Joint; 4] = [
    Joint::Base,
    Joint::Shoulder,
    Joint::Elbow,
    Joint::WristPitch,
];

/// Where the browser keeps the edited arm (`localStorage`), as the file's JSON.
pub const STORAGE_KEY: &str = "reachlab.arm";

/// The name the exported file downloads as.
pub const FILE_NAME: &str = "arm.json";

/// Slider ends for the base height (cm).
const BASE_HEIGHT_SLIDER: (f32, f32) = (0.0, 30.0);
/// Slider ends for a link length (cm).
const LINK_SLIDER: (f32, f32) = (1.0, 40.0);

/// One number the panel edits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Field {
    /// Height of the shoulder axis above the table, d0 (cm).
    BaseHeight,
    /// Upper arm, shoulder to elbow (cm).
    L1,
    /// Forearm, elbow to wrist (cm).
    L2,
    /// Hand, wrist to tool tip (cm).
    L3,
    /// A joint's lower limit (°).
    Min(Joint),
    /// A joint's upper limit (°).
    Max(Joint),
}

/// The four lengths, in the order the panel shows them.
pub const LENGTHS: [Field; 4] = [Field::BaseHeight, Field::L1, Field::L2, Field::L3];

/// Every field, lengths first, then each joint's min and max.
pub const FIELDS: [Field; 12] = [
    Field::BaseHeight,
    Field::L1,
    Field::L2,
    Field::L3,
    Field::Min(Joint::Base),
    Field::Max(Joint::Base),
    Field::Min(Joint::Shoulder),
    Field::Max(Joint::Shoulder),
    Field::Min(Joint::Elbow),
    Field::Max(Joint::Elbow),
    Field::Min(Joint::WristPitch),
    Field::Max(Joint::WristPitch),
];

/// One line of the panel, where a reason is shown: a length, or a joint's two limits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Row {
    /// The base height.
    BaseHeight,
    /// L1.
    L1,
    /// L2.
    L2,
    /// L3.
    L3,
    /// A joint's limits.
    Joint(Joint),
}

impl Field {
    /// Position in [`FIELDS`].
    #[must_use]
    pub const fn index(self) -> usize {
        match self {
            Self::BaseHeight => 0,
            Self::L1 => 1,
            Self::L2 => 2,
            Self::L3 => 3,
            Self::Min(j) => 4 + 2 * limit_slot(j),
            Self::Max(j) => 5 + 2 * limit_slot(j),
        }
    }

    /// The number box's element id; its slider's is this plus `-range`.
    #[must_use]
    pub const fn id(self) -> &'static str {
        match self {
            Self::BaseHeight => "arm-base-height",
            Self::L1 => "arm-l1",
            Self::L2 => "arm-l2",
            Self::L3 => "arm-l3",
            Self::Min(Joint::Base) => "arm-base-min",
            Self::Max(Joint::Base) => "arm-base-max",
            Self::Min(Joint::Shoulder) => "arm-shoulder-min",
            Self::Max(Joint::Shoulder) => "arm-shoulder-max",
            Self::Min(Joint::Elbow) => "arm-elbow-min",
            Self::Max(Joint::Elbow) => "arm-elbow-max",
            Self::Min(Joint::WristPitch) => "arm-wrist-pitch-min",
            Self::Max(Joint::WristPitch) => "arm-wrist-pitch-max",
            Self::Min(Joint::WristRoll) => "arm-wrist-roll-min",
            Self::Max(Joint::WristRoll) => "arm-wrist-roll-max",
            Self::Min(Joint::Gripper) => "arm-gripper-min",
            Self::Max(Joint::Gripper) => "arm-gripper-max",
        }
    }

    /// The visible label, with its unit, in the page's language.
    #[must_use]
    pub fn label(self) -> String {
        match self {
            Self::BaseHeight => t("arm.field_base_height"),
            Self::L1 => t("arm.field_l1"),
            Self::L2 => t("arm.field_l2"),
            Self::L3 => t("arm.field_l3"),
            Self::Min(Joint::Base) => t("arm.field_base_min"),
            Self::Max(Joint::Base) => t("arm.field_base_max"),
            Self::Min(Joint::Shoulder) => t("arm.field_shoulder_min"),
            Self::Max(Joint::Shoulder) => t("arm.field_shoulder_max"),
            Self::Min(Joint::Elbow) => t("arm.field_elbow_min"),
            Self::Max(Joint::Elbow) => t("arm.field_elbow_max"),
            Self::Min(Joint::WristPitch) => t("arm.field_wrist_pitch_min"),
            Self::Max(Joint::WristPitch) => t("arm.field_wrist_pitch_max"),
            Self::Min(Joint::WristRoll) => t("arm.field_wrist_roll_min"),
            Self::Max(Joint::WristRoll) => t("arm.field_wrist_roll_max"),
            Self::Min(Joint::Gripper) => t("arm.field_gripper_min"),
            Self::Max(Joint::Gripper) => t("arm.field_gripper_max"),
        }
    }

    /// The line of the panel this field sits on.
    #[must_use]
    pub const fn row(self) -> Row {
        match self {
            Self::BaseHeight => Row::BaseHeight,
            Self::L1 => Row::L1,
            Self::L2 => Row::L2,
            Self::L3 => Row::L3,
            Self::Min(j) | Self::Max(j) => Row::Joint(j),
        }
    }

    /// The field's value in `arm`, in the panel's units (cm or °).
    #[must_use]
    pub fn value(self, arm: &Arm) -> f32 {
        match self {
            Self::BaseHeight => arm.base_height,
            Self::L1 => arm.l1,
            Self::L2 => arm.l2,
            Self::L3 => arm.l3,
            Self::Min(j) => to_deg(arm.limit(j).min),
            Self::Max(j) => to_deg(arm.limit(j).max),
        }
    }

    /// Sets the field in `arm` to `value` (cm or °).
    fn set(self, arm: &mut Arm, value: f32) {
        match self {
            Self::BaseHeight => arm.base_height = value,
            Self::L1 => arm.l1 = value,
            Self::L2 => arm.l2 = value,
            Self::L3 => arm.l3 = value,
            Self::Min(j) => arm.limits[j.index()].min = deg(value),
            Self::Max(j) => arm.limits[j.index()].max = deg(value),
        }
    }

    /// Step of the field's slider and spinner arrows (cm or °).
    #[must_use]
    pub const fn step(self) -> f32 {
        match self {
            Self::BaseHeight | Self::L1 | Self::L2 | Self::L3 => 0.5,
            Self::Min(_) | Self::Max(_) => 1.0,
        }
    }

    /// The slider's ends for `arm` (cm or °). A limit's slider spans what its servo can reach,
    /// so dragging never asks for a pulse the servo cannot make; a length's spans a tabletop
    /// arm's, widened to take in the value when a file brought a larger one. A number typed in
    /// the box may go beyond a length's slider.
    #[must_use]
    pub fn slider(self, arm: &Arm) -> (f32, f32) {
        let widen = |(lo, hi): (f32, f32)| {
            let v = self.value(arm);
            if v.is_finite() {
                (lo.min(v.floor()), hi.max(v.ceil()))
            } else {
                (lo, hi)
            }
        };
        match self {
            Self::BaseHeight => widen(BASE_HEIGHT_SLIDER),
            Self::L1 | Self::L2 | Self::L3 => widen(LINK_SLIDER),
            Self::Min(j) | Self::Max(j) => servo_travel_deg(arm, j),
        }
    }
}

/// Position of a joint's limits among the panel's four rows (wrist roll and gripper, which the
/// panel does not show, share the last one so that [`Field::index`] stays in range).
const fn limit_slot(joint: Joint) -> usize {
    match joint {
        Joint::Base => 0,
        Joint::Shoulder => 1,
        Joint::Elbow => 2,
        Joint::WristPitch | Joint::WristRoll | Joint::Gripper => 3,
    }
}

/// The joint angles (°) the joint's servo can reach, rounded inwards to whole degrees so that a
/// slider's end maps inside the pulse range.
#[must_use]
pub fn servo_travel_deg(arm: &Arm, joint: Joint) -> (f32, f32) {
    let (lo, hi) = arm.calibration.channels[joint.index()].angle_range();
    // A thousandth of a degree absorbs the rounding of the µs ↔ rad conversion (−90.00001°).
    let lo = (to_deg(lo) - 1e-3).ceil();
    let hi = (to_deg(hi) + 1e-3).floor();
    if lo.is_finite() && hi.is_finite() && lo <= hi {
        (lo, hi)
    } else {
        (-180.0, 180.0)
    }
}

/// A value in plain numbers, as the sliders and other machine-read places take it: at most two
/// decimals, no trailing zeros, no "-0". What a person reads is [`shown`].
#[must_use]
pub fn short(value: f32) -> String {
    let text = format!("{value:.2}");
    let text = if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.')
    } else {
        &text
    };
    if text == "-0" {
        "0".to_owned()
    } else {
        text.to_owned()
    }
}

/// A value as the panel shows it to a person and writes it into its boxes: [`short`]'s, in the
/// page's number style (`12,5` in Indonesian; `12.5` in English, the same text as [`short`]).
#[must_use]
pub fn shown(value: f32) -> String {
    let text = number(value, 2);
    let decimal = with_active(|a| a.numbers.decimal);
    if text.contains(decimal) {
        text.trim_end_matches('0')
            .trim_end_matches(decimal)
            .to_owned()
    } else {
        text
    }
}

/// A form that does not make a usable arm: why, and on which line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EditError {
    /// Where to show it; `None` when it is about a part of the arm the panel does not edit.
    pub row: Option<Row>,
    /// ik-core's reason, from [`Arm::validate`].
    pub reason: ArmError,
}

impl fmt::Display for EditError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.reason.fmt(f)
    }
}

impl core::error::Error for EditError {}

/// The line of the panel an [`ArmError`] is about.
fn row_of(error: &ArmError) -> Option<Row> {
    let joint_row = |joint: Joint| JOINTS.contains(&joint).then_some(Row::Joint(joint));
    match *error {
        ArmError::InvalidLength { name, .. } => match name {
            "base_height" => Some(Row::BaseHeight),
            "l1" => Some(Row::L1),
            "l2" => Some(Row::L2),
            "l3" => Some(Row::L3),
            _ => None,
        },
        ArmError::InvalidLimit { joint, .. }
        | ArmError::InvalidServo { joint }
        | ArmError::HomeOutsideLimits { joint }
        | ArmError::LimitBeyondServo(
            ServoError::NotFinite { joint } | ServoError::PulseOutOfRange { joint, .. },
        ) => joint_row(joint),
        _ => None,
    }
}

/// Validates `arm` the way the panel does: ik-core's rules ([`Arm::validate`]).
///
/// # Errors
/// The first problem, with the line it belongs to.
pub fn check(arm: &Arm) -> Result<(), EditError> {
    arm.validate().map_err(|e| EditError {
        row: row_of(&e),
        reason: e,
    })
}

/// `angle` moved into `limit`, or left alone when the limit is not a range.
fn clamp_into(angle: f32, limit: JointLimit) -> f32 {
    if limit.min <= limit.max {
        angle.max(limit.min).min(limit.max)
    } else {
        angle
    }
}

/// What the panel's boxes hold: the arm they started from (reset, import, the saved copy) and
/// the text typed into each box since.
///
/// Everything the panel does not edit (servo calibration, wrist roll, gripper) comes from the
/// starting arm unchanged. The home pose follows the edited limits: each home angle is moved
/// into its joint's new range, so narrowing a limit never fails over a pose the panel does not
/// show.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmForm {
    start: Arm,
    typed: [Option<String>; 12],
}

impl ArmForm {
    /// A form showing `start`, nothing typed yet.
    #[must_use]
    pub fn new(start: Arm) -> Self {
        Self {
            start,
            typed: Default::default(),
        }
    }

    /// The arm the form started from.
    #[must_use]
    pub fn start(&self) -> &Arm {
        &self.start
    }

    /// What the box for `field` shows: the text typed, or the starting arm's value.
    #[must_use]
    pub fn text(&self, field: Field) -> String {
        self.typed[field.index()]
            .clone()
            .unwrap_or_else(|| shown(field.value(&self.start)))
    }

    /// Records what was typed (or dragged) into `field`'s box.
    pub fn enter(&mut self, field: Field, text: &str) {
        self.typed[field.index()] = Some(text.to_owned());
    }

    /// The arm the boxes describe.
    ///
    /// # Errors
    /// ik-core's reason when it cannot be used: an empty box or one that is not a number is NaN,
    /// which [`Arm::validate`] refuses like any unusable number.
    pub fn arm(&self) -> Result<Arm, EditError> {
        let mut arm = self.start;
        for field in FIELDS {
            if let Some(text) = &self.typed[field.index()] {
                field.set(&mut arm, parse_number(text));
            }
        }
        let home = arm.home.joints.to_array();
        let home: [f32; 4] = core::array::from_fn(|i| clamp_into(home[i], arm.limit(JOINTS[i])));
        arm.home.joints = Joints::new(home[0], home[1], home[2], home[3]);
        check(&arm)?;
        Ok(arm)
    }
}

/// What the panel says of the arm's gravity sag, which it does not edit (a calibration fits it,
/// an arm file carries it): `None` for a rigid arm.
#[must_use]
pub fn sag_summary(arm: &Arm) -> Option<String> {
    if arm.sag.is_none() {
        return None;
    }
    let [s, e, w] = arm.sag.compliance_deg_per_nm;
    Some(t_with(
        "arm.sag_summary",
        &[
            ("shoulder", &shown(s)),
            ("elbow", &shown(e)),
            ("wrist_pitch", &shown(w)),
            ("payload", &shown(arm.sag.masses.payload_kg * 1000.0)),
        ],
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sag_is_said_only_when_there_is_one_and_kept_through_edits() {
        assert_eq!(sag_summary(&Arm::paper()), None);
        let mut arm = Arm::paper();
        arm.sag.compliance_deg_per_nm = [4.0, 5.5, 3.0];
        arm.sag.masses.payload_kg = 0.2;
        let said = sag_summary(&arm).unwrap();
        assert!(
            said.contains("shoulder 4, elbow 5.5, wrist pitch 3 ° per N·m, with a 200 g payload"),
            "{said}"
        );
        // Typing a length keeps the sag the form started from.
        let mut form = ArmForm::new(arm);
        form.enter(Field::L2, "13");
        let edited = form.arm().unwrap();
        assert_eq!((edited.l2, edited.sag), (13.0, arm.sag));
    }

    #[test]
    fn fields_have_distinct_places_ids_and_labels() {
        for (i, f) in FIELDS.iter().enumerate() {
            assert_eq!(f.index(), i);
            for g in &FIELDS[i + 1..] {
                assert_ne!(f.id(), g.id());
                assert_ne!(f.label(), g.label());
            }
        }
        assert_eq!(Field::L1.label(), "Upper arm L1 (cm)");
    }

    #[test]
    fn an_untouched_form_is_the_arm_it_started_from() {
        let paper = Arm::paper();
        let form = ArmForm::new(paper);
        assert_eq!(form.arm(), Ok(paper));
        assert_eq!(form.text(Field::BaseHeight), "11");
        assert_eq!(form.text(Field::L3), "12.5");
        assert_eq!(form.text(Field::Min(Joint::Base)), "-90");
        assert_eq!(form.text(Field::Max(Joint::Shoulder)), "180");
    }

    #[test]
    fn typing_a_length_changes_that_length_only() {
        let mut form = ArmForm::new(Arm::paper());
        form.enter(Field::L1, " 14.5 ");
        let arm = form.arm().unwrap();
        assert_eq!(arm.l1, 14.5);
        let paper = Arm::paper();
        assert_eq!(
            (arm.l2, arm.l3, arm.base_height),
            (paper.l2, paper.l3, paper.base_height)
        );
        assert_eq!(arm.limits, paper.limits);
        assert_eq!(form.text(Field::L1), " 14.5 ");
    }

    #[test]
    fn empty_and_non_numbers_are_ik_cores_invalid_length() {
        for text in ["", "abc", "-3", "0", "NaN", "inf"] {
            let mut form = ArmForm::new(Arm::paper());
            form.enter(Field::L2, text);
            let e = form.arm().unwrap_err();
            assert_eq!(e.row, Some(Row::L2), "{text:?}");
            assert!(matches!(
                e.reason,
                ArmError::InvalidLength { name: "l2", .. }
            ));
            // ik-core's own words.
            let mut want = Arm::paper();
            want.l2 = parse_number(text);
            assert_eq!(e.to_string(), want.validate().unwrap_err().to_string());
        }
        let mut form = ArmForm::new(Arm::paper());
        form.enter(Field::BaseHeight, "-1");
        assert_eq!(form.arm().unwrap_err().row, Some(Row::BaseHeight));
        // Zero is a usable base height: the shoulder on the table.
        form.enter(Field::BaseHeight, "0");
        assert_eq!(form.arm().unwrap().base_height, 0.0);
    }

    #[test]
    fn a_reversed_limit_is_refused_on_its_joints_row() {
        let mut form = ArmForm::new(Arm::paper());
        form.enter(Field::Min(Joint::Elbow), "40");
        form.enter(Field::Max(Joint::Elbow), "10");
        let e = form.arm().unwrap_err();
        assert_eq!(e.row, Some(Row::Joint(Joint::Elbow)));
        // ik-core's own words.
        let mut want = Arm::paper();
        want.limits[Joint::Elbow.index()] = JointLimit::from_degrees(40.0, 10.0);
        assert_eq!(e.to_string(), want.validate().unwrap_err().to_string());
        assert!(e.to_string().contains("40.0°"), "{e}");
        form.enter(Field::Min(Joint::Elbow), "");
        assert_eq!(form.arm().unwrap_err().row, Some(Row::Joint(Joint::Elbow)));
    }

    #[test]
    fn a_limit_past_the_servo_is_refused_with_the_servos_reason() {
        let mut form = ArmForm::new(Arm::paper());
        form.enter(Field::Max(Joint::Base), "120");
        let e = form.arm().unwrap_err();
        assert_eq!(e.row, Some(Row::Joint(Joint::Base)));
        let ArmError::LimitBeyondServo(servo) = e.reason else {
            panic!("not a servo reason: {e}");
        };
        let want = Arm::paper().calibration.channels[0]
            .pulse_us(Joint::Base, deg(120.0))
            .unwrap_err();
        assert_eq!(servo, want);
        // The slider stops where the servo does.
        assert_eq!(Field::Max(Joint::Base).slider(&Arm::paper()), (-90.0, 90.0));
        assert_eq!(
            Field::Min(Joint::Shoulder).slider(&Arm::paper()),
            (0.0, 180.0)
        );
    }

    #[test]
    fn narrowing_a_limit_past_home_moves_home_inside() {
        let mut form = ArmForm::new(Arm::paper());
        form.enter(Field::Min(Joint::Shoulder), "100");
        let arm = form.arm().unwrap();
        assert_eq!(arm.limit(Joint::Shoulder).min, deg(100.0));
        assert_eq!(arm.home.joints.shoulder, deg(100.0));
        assert_eq!(arm.home.joints.base, Arm::paper().home.joints.base);
        // Widened again, home goes back to where the starting arm had it.
        form.enter(Field::Min(Joint::Shoulder), "0");
        assert_eq!(form.arm().unwrap().home.joints, Arm::paper().home.joints);
    }

    #[test]
    fn length_sliders_take_in_a_large_value() {
        let mut arm = Arm::paper();
        assert_eq!(Field::L1.slider(&arm), LINK_SLIDER);
        arm.l1 = 55.5;
        assert_eq!(Field::L1.slider(&arm), (LINK_SLIDER.0, 56.0));
    }

    #[test]
    fn short_numbers() {
        assert_eq!(short(11.0), "11");
        assert_eq!(short(12.5), "12.5");
        assert_eq!(short(-90.000_01), "-90");
        assert_eq!(short(-0.001), "0");
        assert_eq!(short(1.234_56), "1.23");
        assert_eq!(short(f32::NAN), "NaN");
        // In English (the host's language) the panel shows the same text.
        for v in [
            11.0,
            12.5,
            -90.000_01,
            -0.001,
            1.234_56,
            0.5,
            100.0,
            f32::NAN,
        ] {
            assert_eq!(shown(v), short(v), "{v}");
        }
    }
}
