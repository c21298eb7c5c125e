//! The set-up wizard's state, as plain data: no DOM, tested on the host.
//!
//! A set-up starts from the configuration the device reports (get-config) and edits a working
//! copy, one joint field at a time ([`edit`]); every accepted edit is applied to the running arm
//! (the link sends it as a set-config), none is stored until the person writes it to the arm.
//! [`changes`] lists what differs from what the arm had, in the units a person reads; [`nudge`]
//! moves one joint a small step inside its limits, to watch what a setting does.

use core::fmt;

use ik_core::Joint;
use ik_core::proto::{ConfigError, ConfigItem, DeviceConfig, JointConfig, WireJoints};

use crate::i18n::{self, t, t_with};

/// The nudge steps offered (°).
pub const NUDGE_STEPS_DEG: [f32; 4] = [-5.0, -1.0, 1.0, 5.0];

/// One joint setting the wizard edits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    /// The pulse at which the joint reads 0° (µs).
    Zero,
    /// Pulse change per degree (µs/°).
    Scale,
    /// A wider pulse turns the joint negative.
    Reversed,
    /// Lowest allowed angle (°).
    Min,
    /// Highest allowed angle (°).
    Max,
    /// The home angle (°).
    Home,
}

impl Field {
    /// Every field, in the wizard's order.
    pub const ALL: [Self; 6] = [
        Self::Zero,
        Self::Scale,
        Self::Reversed,
        Self::Min,
        Self::Max,
        Self::Home,
    ];

    /// What a person reads next to the box, in the page's language.
    #[must_use]
    pub fn label(self) -> String {
        match self {
            Self::Zero => t("setup.field_zero"),
            Self::Scale => t("setup.field_scale"),
            Self::Reversed => t("setup.field_direction"),
            Self::Min => t("setup.field_min"),
            Self::Max => t("setup.field_max"),
            Self::Home => t("setup.field_home"),
        }
    }

    /// The unit shown after the value.
    #[must_use]
    pub const fn unit(self) -> &'static str {
        match self {
            Self::Zero => "µs",
            Self::Scale => "µs/°",
            Self::Reversed => "",
            Self::Min | Self::Max | Self::Home => "°",
        }
    }

    /// The element id of its box in the page.
    #[must_use]
    pub const fn id(self) -> &'static str {
        match self {
            Self::Zero => "setup-zero",
            Self::Scale => "setup-scale",
            Self::Reversed => "setup-reversed",
            Self::Min => "setup-min",
            Self::Max => "setup-max",
            Self::Home => "setup-home",
        }
    }

    /// The field's value in `config`, as its box shows it (in the locale's number style; the
    /// direction in words of the page's language).
    #[must_use]
    pub fn text(self, config: &JointConfig) -> String {
        match self {
            Self::Zero => config.pulse_at_zero_us.to_string(),
            Self::Scale => i18n::number(f32::from(config.us_per_deg_milli) / 1000.0, 3),
            Self::Reversed => {
                if config.reversed {
                    t("setup.reversed")
                } else {
                    t("setup.normal")
                }
            }
            Self::Min => centi(config.min_cdeg),
            Self::Max => centi(config.max_cdeg),
            Self::Home => centi(config.home_cdeg),
        }
    }
}

/// Centidegrees as degrees with two decimals (in the locale's number style).
fn centi(cdeg: i16) -> String {
    i18n::number(f32::from(cdeg) / 100.0, 2)
}

/// A joint's name in the page's language ("base", "wrist pitch", …).
pub use crate::i18n::joint_name;

/// What a field may be, for [`SetupError::OutOfRange`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Range {
    /// A zero pulse: -5000 to 5000 µs.
    Pulse,
    /// Pulse per degree: 0.5 to 60 µs/°.
    Scale,
    /// An angle: -327 to 327°.
    Angle,
    /// The direction: normal or reversed.
    Direction,
}

impl fmt::Display for Range {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = i18n::number;
        let text = match self {
            Self::Pulse => {
                let (lo, hi) = (n(-5000.0, 0), n(5000.0, 0));
                t_with("setup.range_pulse", &[("lo", &lo), ("hi", &hi)])
            }
            Self::Scale => {
                let (lo, hi) = (n(0.5, 1), n(60.0, 0));
                t_with("setup.range_scale", &[("lo", &lo), ("hi", &hi)])
            }
            Self::Angle => {
                let (lo, hi) = (n(-327.0, 0), n(327.0, 0));
                t_with("setup.range_angle", &[("lo", &lo), ("hi", &hi)])
            }
            Self::Direction => t("setup.range_direction"),
        };
        f.write_str(&text)
    }
}

/// Why an edit was not applied; nothing was sent to the arm.
#[derive(Clone, Debug, PartialEq)]
pub enum SetupError {
    /// The box does not hold a number.
    NotANumber {
        /// The field.
        field: Field,
    },
    /// The number is outside what the field can be.
    OutOfRange {
        /// The field.
        field: Field,
        /// What it may be.
        range: Range,
    },
    /// The value is a number, but the arm would not be valid with it.
    Config(ConfigError),
}

impl fmt::Display for SetupError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let text = match self {
            Self::NotANumber { field } => {
                let (name, unit) = (field.label(), field.unit());
                t_with("setup.not_a_number", &[("field", &name), ("unit", &unit)])
            }
            Self::OutOfRange { field, range } => {
                let name = field.label();
                t_with("setup.out_of_range", &[("field", &name), ("range", range)])
            }
            // The device's own reason is ik-core's words.
            Self::Config(e) => t_with("setup.config_refused", &[("reason", e)]),
        };
        f.write_str(&text)
    }
}

impl core::error::Error for SetupError {}

/// A box's text as a number, with a decimal point or comma ([`i18n::parse_number`]).
fn number(field: Field, text: &str) -> Result<f64, SetupError> {
    let v = f64::from(i18n::parse_number(text));
    if v.is_finite() {
        Ok(v)
    } else {
        Err(SetupError::NotANumber { field })
    }
}

fn in_range(field: Field, v: f64, lo: f64, hi: f64, range: Range) -> Result<f64, SetupError> {
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(SetupError::OutOfRange { field, range })
    }
}

/// `config` with `field` of `joint` set from `text` (for [`Field::Reversed`]: `"reversed"` or
/// `"normal"`), checked by the same rules the device applies.
///
/// # Errors
/// [`SetupError`] for a box that is no number, a number out of range, or a configuration the
/// device would refuse; the configuration is then unchanged.
pub fn edit(
    config: &DeviceConfig,
    joint: Joint,
    field: Field,
    text: &str,
) -> Result<DeviceConfig, SetupError> {
    let mut j = config.joints[joint.index()];
    let angle = |text: &str| -> Result<i16, SetupError> {
        let v = in_range(field, number(field, text)?, -327.0, 327.0, Range::Angle)?;
        Ok((v * 100.0).round() as i16)
    };
    match field {
        Field::Zero => {
            let v = in_range(field, number(field, text)?, -5000.0, 5000.0, Range::Pulse)?;
            j.pulse_at_zero_us = v.round() as i16;
        }
        Field::Scale => {
            let v = in_range(field, number(field, text)?, 0.5, 60.0, Range::Scale)?;
            j.us_per_deg_milli = (v * 1000.0).round() as u16;
        }
        Field::Reversed => {
            j.reversed = match text.trim() {
                "reversed" => true,
                "normal" => false,
                _ => {
                    return Err(SetupError::OutOfRange {
                        field,
                        range: Range::Direction,
                    });
                }
            };
        }
        Field::Min => j.min_cdeg = angle(text)?,
        Field::Max => j.max_cdeg = angle(text)?,
        Field::Home => j.home_cdeg = angle(text)?,
    }
    // The park pose must lie inside the limits too; a set-up that narrows them moves it in.
    j.park_cdeg = j
        .park_cdeg
        .clamp(j.min_cdeg.min(j.max_cdeg), j.max_cdeg.max(j.min_cdeg));
    config
        .with_item(&ConfigItem::Joint {
            joint: joint.index() as u8,
            config: j,
        })
        .map_err(SetupError::Config)
}

/// What differs between `from` (what the arm had) and `to`, one line per setting, in the
/// wizard's order: `"base zero pulse: 1500 → 1510 µs"`.
#[must_use]
pub fn changes(from: &DeviceConfig, to: &DeviceConfig) -> Vec<String> {
    let mut out = Vec::new();
    for joint in Joint::ALL {
        let (a, b) = (&from.joints[joint.index()], &to.joints[joint.index()]);
        for field in Field::ALL {
            let (was, now) = (field.text(a), field.text(b));
            if was != now {
                let unit = field.unit();
                let unit = if unit.is_empty() {
                    String::new()
                } else {
                    format!(" {unit}")
                };
                let args: &[(&str, &dyn fmt::Display)] = &[
                    ("joint", &joint_name(joint)),
                    ("field", &field.label()),
                    ("was", &was),
                    ("now", &now),
                    ("unit", &unit),
                ];
                out.push(t_with("setup.change", args));
            }
        }
        if a.park_cdeg != b.park_cdeg {
            let args: &[(&str, &dyn fmt::Display)] = &[
                ("joint", &joint_name(joint)),
                ("was", &centi(a.park_cdeg)),
                ("now", &centi(b.park_cdeg)),
            ];
            out.push(t_with("setup.change_park", args));
        }
    }
    out
}

/// `pose` with `joint` moved by `step_deg`, kept inside the joint's limits in `config`.
#[must_use]
pub fn nudge(pose: WireJoints, config: &DeviceConfig, joint: Joint, step_deg: f32) -> WireJoints {
    let j = config.joints[joint.index()];
    let mut out = pose;
    let moved = i32::from(pose[joint.index()]) + (step_deg * 100.0).round() as i32;
    out[joint.index()] = moved.clamp(i32::from(j.min_cdeg), i32::from(j.max_cdeg)) as i16;
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_edit_applies_one_field_in_wire_units() {
        let paper = DeviceConfig::paper();
        // The paper's base limits span the servo's whole travel: narrow them first, then trim.
        let c = edit(&paper, Joint::Base, Field::Min, "-80").unwrap();
        assert_eq!(c.joints[0].min_cdeg, -8000);
        let c = edit(&c, Joint::Base, Field::Max, "80").unwrap();
        let c = edit(&c, Joint::Base, Field::Zero, " 1510 ").unwrap();
        assert_eq!(c.joints[0].pulse_at_zero_us, 1510);
        let c = edit(&c, Joint::Base, Field::Scale, "10.8").unwrap();
        assert_eq!(c.joints[0].us_per_deg_milli, 10_800);
        let c = edit(&c, Joint::Base, Field::Reversed, "reversed").unwrap();
        assert!(c.joints[0].reversed);
        // Everything else as it was.
        assert_eq!(c.joints[1..], paper.joints[1..]);
        assert_eq!((c.geometry, c.watchdog), (paper.geometry, paper.watchdog));
        assert_eq!(
            changes(&paper, &c),
            [
                "base zero pulse: 1500 → 1510 µs",
                "base pulse per degree: 11.111 → 10.800 µs/°",
                "base direction: normal → reversed",
                "base lower limit: -90.00 → -80.00 °",
                "base upper limit: 90.00 → 80.00 °",
            ]
        );
        assert!(changes(&c, &c).is_empty());
    }

    #[test]
    fn a_bad_edit_says_why_and_changes_nothing() {
        let paper = DeviceConfig::paper();
        for (field, text, says) in [
            (Field::Zero, "", "not a number"),
            (Field::Zero, "NaN", "not a number"),
            (Field::Zero, "inf", "not a number"),
            (Field::Zero, "1e9", "-5000 to 5000 us"),
            (Field::Scale, "0", "0.5 to 60 us/deg"),
            (Field::Min, "400", "-327 to 327 deg"),
            (Field::Reversed, "sideways", "normal or reversed"),
            // A number, but the arm would be invalid: the device's own reason.
            (Field::Min, "60", "home"),
            (Field::Zero, "2400", "pulse"),
        ] {
            let e = edit(&paper, Joint::Base, field, text)
                .unwrap_err()
                .to_string();
            assert!(e.contains(says), "{field:?} {text:?}: {e}");
        }
    }

    #[test]
    fn narrowing_the_limits_keeps_the_park_pose_inside_them() {
        let paper = DeviceConfig::paper();
        // Shoulder: home and park 90°, limits 0–180°.
        let c = edit(&paper, Joint::Shoulder, Field::Home, "60").unwrap();
        let c = edit(&c, Joint::Shoulder, Field::Max, "70").unwrap();
        assert_eq!(c.joints[1].park_cdeg, 7000);
        assert!(
            changes(&paper, &c)
                .iter()
                .any(|l| l.starts_with("shoulder park"))
        );
    }

    #[test]
    fn a_nudge_stays_inside_the_limits() {
        let paper = DeviceConfig::paper();
        let home = [0, 9000, 0, 0, 0, 9000];
        assert_eq!(nudge(home, &paper, Joint::Base, 5.0)[0], 500);
        assert_eq!(nudge(home, &paper, Joint::Base, -1.0)[0], -100);
        let near = [8800, 9000, 0, 0, 0, 9000];
        assert_eq!(nudge(near, &paper, Joint::Base, 5.0)[0], 9000);
        assert_eq!(nudge(near, &paper, Joint::Base, 5.0)[1..], near[1..]);
    }
}
