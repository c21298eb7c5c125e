//! The target form checked: each box's text read as a number within its bounds or refused with a
//! sentence ([`Refusal`]), the last good value kept ([`Form`]), and the [`Request`] they make.

use core::fmt::Display;

use ik_core::math::{deg, to_deg};
use ik_core::{Arm, Joint, PitchPolicy, Target};

use crate::defaults;
use crate::i18n::{number, t, t_with};

/// How the tool pitch is chosen, as the form's select offers it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PitchMode {
    /// ik-core's auto pitch: the reaching pitch nearest straight down.
    Auto,
    /// Exactly the angle in the pitch box.
    Fixed,
}

impl PitchMode {
    /// The select option's value (`"auto"`, `"fixed"`).
    #[must_use]
    pub const fn key(self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::Fixed => "fixed",
        }
    }

    /// Parses a select option's value; anything unknown is auto.
    #[must_use]
    pub fn from_key(key: &str) -> Self {
        if key == Self::Fixed.key() {
            Self::Fixed
        } else {
            Self::Auto
        }
    }
}

/// The target the form asks for: each box's last good value ([`Form`] keeps a box's refused text
/// out of it), so every coordinate is a finite number within ±[`MAX_COORDINATE_CM`] and the pitch
/// within ±[`MAX_PITCH_DEG`]. What ik-core cannot reach it says why itself.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Request {
    /// Target x (cm).
    pub x: f32,
    /// Target y (cm).
    pub y: f32,
    /// Target z (cm).
    pub z: f32,
    /// Pitch policy chosen in the select.
    pub mode: PitchMode,
    /// The pitch box (°); used only when `mode` is [`PitchMode::Fixed`].
    pub pitch_deg: f32,
}

/// A number box's text as a number, with a point or a comma as its decimal separator: NaN when
/// empty or not a number (app/src/i18n/numbers.rs).
pub use crate::i18n::parse_number;

/// The largest coordinate (cm) and fixed tool pitch (°) the page's boxes take, either way: ik-core's,
/// which the CLI uses too. Within ±[`MAX_PITCH_DEG`], ik-core takes the pitch as the same angle
/// within ±180° ([`pitch_used_deg`]).
pub use ik_core::{MAX_COORDINATE_CM, MAX_PITCH_DEG};

/// How much of a refused box's text a message quotes (characters); the rest is elided.
pub(super) const QUOTED_CHARS: usize = 24;

/// How far past a joint's limit (°) its box still takes a value, as the limit itself: the limits
/// are kept in radians, so 90° typed may be a hair beyond a 90° limit read back in degrees.
const LIMIT_SLACK_DEG: f32 = 1e-3;

/// A box of the page that takes a number: what its messages call it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NumberBox {
    /// Target X (cm).
    X,
    /// Target Y (cm).
    Y,
    /// Target Z (cm).
    Z,
    /// The fixed tool pitch (°).
    Pitch,
    /// A joint-mode box (°).
    Joint(Joint),
}

impl NumberBox {
    /// The target form's boxes, in [`Form::refused`]'s order.
    pub const TARGET: [Self; 4] = [Self::X, Self::Y, Self::Z, Self::Pitch];

    fn is_coordinate(self) -> bool {
        matches!(self, Self::X | Self::Y | Self::Z)
    }

    fn axis(self) -> &'static str {
        match self {
            Self::X => "X",
            Self::Y => "Y",
            Self::Z => "Z",
            _ => "",
        }
    }

    /// The name a sentence starts with: "Target X", "Tool pitch", "Wrist pitch".
    fn title(self) -> String {
        match self {
            Self::Pitch => t("state.title_pitch"),
            Self::Joint(j) => super::joint_title(j),
            _ => t_with("state.title_target", &[("axis", &self.axis())]),
        }
    }

    /// What stays when the box is refused, `kept` being its last good value.
    fn stays(self, kept: f32) -> String {
        let kept = short_number(kept);
        let axis = self.axis();
        let joint = match self {
            Self::Joint(j) => super::joint_word(j),
            _ => String::new(),
        };
        let args: [(&str, &dyn Display); 3] = [("kept", &kept), ("axis", &axis), ("joint", &joint)];
        match self {
            Self::Pitch => t_with("state.stays_pitch", &args),
            Self::Joint(_) => t_with("state.stays_joint", &args),
            _ => t_with("state.stays_target", &args),
        }
    }
}

/// A value as a message quotes it, in the page's number style: at most two decimals, no
/// trailing zeros, no "-0" (as [`crate::arm_edit::short`] writes it with a point).
fn short_number(value: f32) -> String {
    if !value.is_finite() {
        return value.to_string();
    }
    // Two decimals: the last three characters are the separator and two digits.
    let mut chars: Vec<char> = number(value, 2).chars().collect();
    for _ in 0..2 {
        if chars.last() == Some(&'0') {
            chars.pop();
        }
    }
    if chars.last().is_some_and(|c| !c.is_ascii_digit()) {
        chars.pop();
    }
    chars.into_iter().collect()
}

/// Why a number box's text is not used. Quoted text is cut to a few characters.
#[derive(Clone, Debug, PartialEq)]
pub enum Refusal {
    /// Empty. A number box also reads empty while its text is not a number yet ("-", "1e").
    Empty,
    /// Not a number ("NaN", "abc").
    NotANumber(String),
    /// A number outside `min..=max` (±∞ included): the text, and the range (the box's units).
    Outside {
        /// What was typed.
        text: String,
        /// The smallest value taken.
        min: f32,
        /// The largest value taken.
        max: f32,
    },
}

impl Refusal {
    /// A stable machine-readable name, for tests and styling.
    #[must_use]
    pub const fn code(&self) -> &'static str {
        match self {
            Self::Empty => "empty",
            Self::NotANumber(_) => "not_a_number",
            Self::Outside { .. } => "outside",
        }
    }

    /// The sentence shown next to `which`, whose last good value `kept` stays in use.
    #[must_use]
    pub fn message(&self, which: NumberBox, kept: f32) -> String {
        let title = which.title();
        let cm = which.is_coordinate();
        let text = match self {
            Self::NotANumber(text) | Self::Outside { text, .. } => text.as_str(),
            Self::Empty => "",
        };
        let (min, max) = match self {
            Self::Outside { min, max, .. } => (*min, *max),
            _ => (0.0, 0.0),
        };
        // A joint's limits to a tenth of a degree; the target's bounds in whole units.
        let decimals = if matches!(which, NumberBox::Joint(_)) {
            1
        } else {
            0
        };
        let (min, max) = (number(min, 1), number(max, decimals));
        // Every placeholder a message may have; each message takes the ones it names.
        let args: [(&str, &dyn Display); 4] = [
            ("title", &title),
            ("text", &text),
            ("min", &min),
            ("max", &max),
        ];
        let why = match (self, which) {
            (Self::Empty, _) if cm => t_with("state.empty_cm", &args),
            (Self::Empty, _) => t_with("state.empty_deg", &args),
            (Self::NotANumber(_), _) if cm => t_with("state.not_a_number_cm", &args),
            (Self::NotANumber(_), _) => t_with("state.not_a_number_deg", &args),
            (Self::Outside { .. }, NumberBox::Joint(_)) => t_with("state.outside_joint", &args),
            (Self::Outside { .. }, NumberBox::Pitch) => t_with("state.outside_pitch", &args),
            (Self::Outside { .. }, _) => t_with("state.outside_cm", &args),
        };
        format!("{why} {}", which.stays(kept))
    }
}

/// At most [`QUOTED_CHARS`] characters of `text`, an ellipsis for the rest.
fn quoted(text: &str) -> String {
    if text.chars().count() <= QUOTED_CHARS {
        text.to_owned()
    } else {
        let head: String = text.chars().take(QUOTED_CHARS).collect();
        format!("{head}…")
    }
}

/// A box's text as a number within `min..=max`.
///
/// # Errors
/// The [`Refusal`]: empty, not a number (NaN included), or outside the range (±∞ included: a
/// number too large for `f32`, such as `1e39`, reads as infinity).
pub fn read_box(text: &str, min: f32, max: f32) -> Result<f32, Refusal> {
    let text = text.trim();
    if text.is_empty() {
        return Err(Refusal::Empty);
    }
    // A point or a comma as the decimal separator, whatever the page's language.
    match parse_number(text) {
        v if v.is_nan() => Err(Refusal::NotANumber(quoted(text))),
        v if v < min || v > max => Err(Refusal::Outside {
            text: quoted(text),
            min,
            max,
        }),
        v => Ok(v),
    }
}

/// The angle (°) ik-core solves with for a fixed pitch typed as `typed_deg`: the same angle
/// within ±180° (as [`ik_core::Solver`] normalises it, through its sine and cosine).
#[must_use]
pub fn pitch_used_deg(typed_deg: f32) -> f32 {
    let raw = deg(typed_deg);
    let used = if raw.abs() <= core::f32::consts::PI {
        raw
    } else {
        raw.sin().atan2(raw.cos())
    };
    to_deg(used)
}

/// The note under the pitch box when the angle solved with is not the one typed (200° is
/// −160°), so that no message names an angle the user never typed without saying why.
#[must_use]
pub fn pitch_note(typed_deg: f32) -> Option<String> {
    let used = pitch_used_deg(typed_deg);
    ((used - typed_deg).abs() >= 0.05).then(|| {
        let (typed, used) = (short_number(typed_deg), number(used, 1));
        t_with("state.pitch_note", &[("typed", &typed), ("used", &used)])
    })
}

/// The target form's texts, as typed.
#[derive(Clone, Copy, Debug)]
pub struct Typed<'a> {
    /// The X box.
    pub x: &'a str,
    /// The Y box.
    pub y: &'a str,
    /// The Z box.
    pub z: &'a str,
    /// The pitch policy select.
    pub mode: PitchMode,
    /// The pitch box.
    pub pitch: &'a str,
}

/// The target form, checked: the request in use and why each refused box was refused.
///
/// A box whose text is not a plausible number keeps its last good value in the request, so a
/// slip of the keyboard moves nothing: the arm stays, the readouts stay, and the next good value
/// is taken as usual.
#[derive(Clone, Debug, PartialEq)]
pub struct Form {
    /// The request in use: each box's last good value.
    pub request: Request,
    /// Why each box's text (X, Y, Z, pitch: [`NumberBox::TARGET`]) is not in use.
    pub refused: [Option<Refusal>; 4],
}

impl Form {
    /// The form as the page opens: [`crate::defaults`].
    #[must_use]
    pub fn opening() -> Self {
        Self {
            request: Request {
                x: defaults::X_CM,
                y: defaults::Y_CM,
                z: defaults::Z_CM,
                mode: PitchMode::Auto,
                pitch_deg: defaults::PITCH_DEG,
            },
            refused: [None, None, None, None],
        }
    }

    /// The form after `typed`, keeping `previous`'s value (the opening one before there is one)
    /// for each box whose text is refused.
    #[must_use]
    pub fn next(previous: Option<&Self>, typed: &Typed<'_>) -> Self {
        let last = previous.map_or_else(|| Self::opening().request, |f| f.request);
        let c = MAX_COORDINATE_CM;
        let p = MAX_PITCH_DEG;
        let read = [
            read_box(typed.x, -c, c),
            read_box(typed.y, -c, c),
            read_box(typed.z, -c, c),
            read_box(typed.pitch, -p, p),
        ];
        let kept = [last.x, last.y, last.z, last.pitch_deg];
        let mut value = kept;
        let refused = core::array::from_fn(|i| match &read[i] {
            Ok(v) => {
                value[i] = *v;
                None
            }
            Err(r) => Some(r.clone()),
        });
        Self {
            request: Request {
                x: value[0],
                y: value[1],
                z: value[2],
                mode: typed.mode,
                pitch_deg: value[3],
            },
            refused,
        }
    }

    /// The sentence next to `which` (one of [`NumberBox::TARGET`]) while its text is refused.
    #[must_use]
    pub fn message(&self, which: NumberBox) -> Option<String> {
        let i = NumberBox::TARGET.iter().position(|&b| b == which)?;
        let r = &self.request;
        let kept = [r.x, r.y, r.z, r.pitch_deg][i];
        self.refused[i].as_ref().map(|e| e.message(which, kept))
    }
}

/// A joint-mode box's text for joint `joint` of `arm`: the angle (°) if it is a number within
/// the joint's limits. Out of them it is refused, never clamped: the arm stays where it is.
///
/// # Errors
/// The [`Refusal`], with the limits in degrees.
pub fn joint_entry(arm: &Arm, joint: Joint, text: &str) -> Result<f32, Refusal> {
    let limit = arm.limit(joint);
    let (lo, hi) = (to_deg(limit.min), to_deg(limit.max));
    match read_box(text, lo - LIMIT_SLACK_DEG, hi + LIMIT_SLACK_DEG) {
        Ok(v) => Ok(v.clamp(lo, hi)),
        Err(Refusal::Outside { text, .. }) => Err(Refusal::Outside {
            text,
            min: lo,
            max: hi,
        }),
        Err(e) => Err(e),
    }
}

impl Request {
    /// The ik-core target this request means.
    #[must_use]
    pub fn target(&self) -> Target {
        Target::new(self.x, self.y, self.z).with_pitch(self.pitch_policy())
    }

    /// The pitch policy the form asks for.
    #[must_use]
    pub fn pitch_policy(&self) -> PitchPolicy {
        match self.mode {
            PitchMode::Auto => PitchPolicy::auto(),
            PitchMode::Fixed => PitchPolicy::fixed_degrees(self.pitch_deg),
        }
    }
}
