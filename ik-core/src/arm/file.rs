//! The arm as a file: the JSON (or any serde format) that `--arm FILE` reads, in cm and degrees.
//!
//! # Versions
//!
//! The file says which version of the format it is in (`"version": 1`, written first), so that a
//! file kept today still loads when the format grows, and a file from a newer reachlab is refused
//! with a sentence instead of an unknown field:
//!
//! | version | the format |
//! |---|---|
//! | 0 | the first files, before there were versions: no `version` field |
//! | 1 | `"version": 1`, then the same fields as version 0 |
//! | 2 | version 1 and a `sag` object: the pitch joints' compliance and the masses ([`SagFile`]) |
//!
//! [`ArmFile`] reads every version up to [`ARM_FILE_VERSION`] and refuses a newer one with
//! [`NewerVersion`]. It writes the oldest version that carries the arm: 1 for a rigid arm (no
//! `sag`), which every reachlab since versions began reads, and 2 for one with sag. Serde reads a struct's fields in the order the file has them,
//! so an unknown field of a newer format would be refused before a `version` written after it was
//! seen: a reader of a self-describing format (JSON) first reads the file as [`ArmFileVersion`],
//! which takes the version and ignores everything else, and checks it; then reads the
//! [`ArmFile`]. The CLI (`--arm`) and the page's import do that.

use core::fmt;

use serde::{Deserialize, Deserializer, Serialize};

use super::sag::{Masses, Sag};
use super::{Arm, ArmError, JointLimit};
use crate::joints::{Joint, Joints, Pose};
use crate::math::{deg, to_deg};
use crate::servo::{Calibration, ServoChannel};

/// The newest arm file format's version this build reads and writes (see the module's table).
pub const ARM_FILE_VERSION: u32 = 2;

/// The version a rigid arm (no sag) is written in: the format before `sag`.
pub const RIGID_ARM_FILE_VERSION: u32 = 1;

/// An arm file of a format newer than [`ARM_FILE_VERSION`]: written by a newer reachlab.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NewerVersion {
    /// The version the file says it is.
    pub found: u32,
}

impl fmt::Display for NewerVersion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "this arm file is version {}; this reachlab reads up to version {ARM_FILE_VERSION}: update reachlab to read it",
            self.found
        )
    }
}

impl core::error::Error for NewerVersion {}

/// Whether this build reads arm file format `version`.
///
/// # Errors
/// [`NewerVersion`] for a version above [`ARM_FILE_VERSION`].
pub const fn check_version(version: u32) -> Result<(), NewerVersion> {
    if version <= ARM_FILE_VERSION {
        Ok(())
    } else {
        Err(NewerVersion { found: version })
    }
}

/// Only the version of an arm file: every other field is ignored, so this reads the file of any
/// version (in a self-describing format such as JSON). Read it first and [`check`](Self::check)
/// it, then read the [`ArmFile`]: a newer file is then refused for its version, not for a field
/// this build does not know. When a text does not read as this, read it as the [`ArmFile`]
/// anyway, for that reader's reason.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
// serde's messages name the struct: the file a person edits is the arm file.
#[serde(rename = "ArmFile")]
pub struct ArmFileVersion {
    /// The file's `version`; 0 when it has none.
    #[serde(default)]
    pub version: u32,
}

impl ArmFileVersion {
    /// The version, when this build reads it.
    ///
    /// # Errors
    /// [`NewerVersion`] for a version above [`ARM_FILE_VERSION`].
    pub const fn check(self) -> Result<u32, NewerVersion> {
        match check_version(self.version) {
            Ok(()) => Ok(self.version),
            Err(e) => Err(e),
        }
    }
}

/// Reads the `version` field, refusing one newer than [`ARM_FILE_VERSION`] as soon as it is read.
fn known_version<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    let version = u32::deserialize(d)?;
    check_version(version).map_err(serde::de::Error::custom)?;
    Ok(version)
}

/// One servo channel's calibration as written in a file.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoFile {
    /// Pulse width (µs) at which the joint reads 0°.
    pub pulse_at_zero_us: f32,
    /// Pulse change per degree (µs/°).
    pub us_per_deg: f32,
    /// The servo turns the joint the negative way.
    #[serde(default)]
    pub reversed: bool,
    /// Narrowest accepted pulse (µs).
    pub min_us: f32,
    /// Widest accepted pulse (µs).
    pub max_us: f32,
}

/// One joint as written in a file.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointFile {
    /// Lower limit (°).
    pub min_deg: f32,
    /// Upper limit (°).
    pub max_deg: f32,
    /// Home angle (°); for wrist roll and gripper, the angle held during IK.
    pub home_deg: f32,
    /// The servo on this joint.
    pub servo: ServoFile,
}

/// The arm's gravity sag as written in a file (version 2): each pitch joint's compliance and the
/// masses its torque comes from ([`Sag`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SagFile {
    /// Shoulder compliance (° per N·m).
    pub shoulder_deg_per_nm: f32,
    /// Elbow compliance (° per N·m).
    pub elbow_deg_per_nm: f32,
    /// Wrist-pitch compliance (° per N·m).
    pub wrist_pitch_deg_per_nm: f32,
    /// Upper arm, at its midpoint (kg).
    pub upper_arm_kg: f32,
    /// Forearm, at its midpoint (kg).
    pub forearm_kg: f32,
    /// Hand with the wrist-roll and gripper servos and the jaws, at its midpoint (kg).
    pub hand_kg: f32,
    /// Elbow servo, at the elbow axis (kg).
    pub elbow_servo_kg: f32,
    /// Wrist-pitch servo, at the wrist axis (kg).
    pub wrist_servo_kg: f32,
    /// What the gripper holds, at the tip (kg).
    #[serde(default)]
    pub payload_kg: f32,
}

impl From<Sag> for SagFile {
    fn from(s: Sag) -> Self {
        let [shoulder, elbow, wrist] = s.compliance_deg_per_nm;
        let [upper, fore, hand, elbow_servo, wrist_servo, payload] = s.masses.to_array();
        Self {
            shoulder_deg_per_nm: shoulder,
            elbow_deg_per_nm: elbow,
            wrist_pitch_deg_per_nm: wrist,
            upper_arm_kg: upper,
            forearm_kg: fore,
            hand_kg: hand,
            elbow_servo_kg: elbow_servo,
            wrist_servo_kg: wrist_servo,
            payload_kg: payload,
        }
    }
}

impl From<SagFile> for Sag {
    fn from(f: SagFile) -> Self {
        Self {
            compliance_deg_per_nm: [
                f.shoulder_deg_per_nm,
                f.elbow_deg_per_nm,
                f.wrist_pitch_deg_per_nm,
            ],
            masses: Masses::from_array([
                f.upper_arm_kg,
                f.forearm_kg,
                f.hand_kg,
                f.elbow_servo_kg,
                f.wrist_servo_kg,
                f.payload_kg,
            ]),
        }
    }
}

/// The whole arm as written in a file. Convert with `Arm::try_from` (validates) and `ArmFile::from`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmFile {
    /// The format's version: [`ARM_FILE_VERSION`] in a file this build writes, 0 in a file
    /// without one (the first files). A newer one is refused with [`NewerVersion`]'s reason.
    #[serde(default, deserialize_with = "known_version")]
    pub version: u32,
    /// Shoulder axis height above the base origin (cm).
    pub base_height_cm: f32,
    /// Upper arm length L1 (cm).
    pub l1_cm: f32,
    /// Forearm length L2 (cm).
    pub l2_cm: f32,
    /// Hand length L3, wrist axis to tool tip (cm).
    pub l3_cm: f32,
    /// Base yaw.
    pub base: JointFile,
    /// Shoulder.
    pub shoulder: JointFile,
    /// Elbow.
    pub elbow: JointFile,
    /// Wrist pitch.
    pub wrist_pitch: JointFile,
    /// Wrist roll.
    pub wrist_roll: JointFile,
    /// Gripper.
    pub gripper: JointFile,
    /// Gravity sag (version 2); none, a rigid arm, when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sag: Option<SagFile>,
}

impl From<ServoChannel> for ServoFile {
    fn from(s: ServoChannel) -> Self {
        Self {
            pulse_at_zero_us: s.pulse_at_zero_us,
            us_per_deg: s.us_per_deg,
            reversed: s.reversed,
            min_us: s.min_us,
            max_us: s.max_us,
        }
    }
}

impl From<ServoFile> for ServoChannel {
    fn from(s: ServoFile) -> Self {
        Self {
            pulse_at_zero_us: s.pulse_at_zero_us,
            us_per_deg: s.us_per_deg,
            reversed: s.reversed,
            min_us: s.min_us,
            max_us: s.max_us,
        }
    }
}

impl From<&Arm> for ArmFile {
    fn from(arm: &Arm) -> Self {
        let held = arm.home.to_array();
        let j = |joint: Joint| {
            let i = joint.index();
            JointFile {
                min_deg: to_deg(arm.limits[i].min),
                max_deg: to_deg(arm.limits[i].max),
                home_deg: to_deg(held[i]),
                servo: arm.calibration.channels[i].into(),
            }
        };
        let sag = (!arm.sag.is_none()).then(|| SagFile::from(arm.sag));
        Self {
            version: if sag.is_some() {
                ARM_FILE_VERSION
            } else {
                RIGID_ARM_FILE_VERSION
            },
            base_height_cm: arm.base_height,
            l1_cm: arm.l1,
            l2_cm: arm.l2,
            l3_cm: arm.l3,
            base: j(Joint::Base),
            shoulder: j(Joint::Shoulder),
            elbow: j(Joint::Elbow),
            wrist_pitch: j(Joint::WristPitch),
            wrist_roll: j(Joint::WristRoll),
            gripper: j(Joint::Gripper),
            sag,
        }
    }
}

impl TryFrom<ArmFile> for Arm {
    type Error = ArmError;

    /// Every version this build reads has the same fields: the version is not looked at here.
    fn try_from(f: ArmFile) -> Result<Self, ArmError> {
        let joints = [
            f.base,
            f.shoulder,
            f.elbow,
            f.wrist_pitch,
            f.wrist_roll,
            f.gripper,
        ];
        let limits = joints.map(|j| JointLimit::from_degrees(j.min_deg, j.max_deg));
        let channels = joints.map(|j| ServoChannel::from(j.servo));
        let arm = Arm {
            base_height: f.base_height_cm,
            l1: f.l1_cm,
            l2: f.l2_cm,
            l3: f.l3_cm,
            limits,
            calibration: Calibration { channels },
            home: Pose::new(
                Joints::from_degrees([
                    f.base.home_deg,
                    f.shoulder.home_deg,
                    f.elbow.home_deg,
                    f.wrist_pitch.home_deg,
                ]),
                deg(f.wrist_roll.home_deg),
                deg(f.gripper.home_deg),
            ),
            sag: f.sag.map_or(Sag::NONE, Sag::from),
        };
        arm.validate()?;
        Ok(arm)
    }
}

impl Serialize for Arm {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        ArmFile::from(self).serialize(s)
    }
}

impl<'de> Deserialize<'de> for Arm {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let file = ArmFile::deserialize(d)?;
        Arm::try_from(file).map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::string::{String, ToString};

    /// An arm file of the first format (version 0, no `version` field), as `reachlab arm` printed
    /// it: the paper's arm with d0 = 9.5 cm, L1 = 14.5 cm and the elbow's upper limit at 60°.
    const V0: &str = include_str!("../../../tests/data/arm-v0.json");

    fn v0_arm() -> Arm {
        let mut arm = Arm::paper();
        arm.base_height = 9.5;
        arm.l1 = 14.5;
        arm.limits[Joint::Elbow.index()].max = deg(60.0);
        arm
    }

    #[test]
    fn a_file_without_a_version_is_version_0_and_loads() {
        assert!(!V0.contains("version"));
        let file: ArmFile = serde_json::from_str(V0).unwrap();
        assert_eq!(file.version, 0);
        assert_eq!(Arm::try_from(file), Ok(v0_arm()));
        let probe: ArmFileVersion = serde_json::from_str(V0).unwrap();
        assert_eq!(probe.check(), Ok(0));
        // Written again, it is the rigid arm's version with the same fields.
        assert_eq!(
            ArmFile::from(&v0_arm()),
            ArmFile {
                version: RIGID_ARM_FILE_VERSION,
                ..file
            }
        );
    }

    #[test]
    fn a_written_file_is_the_current_version_first_and_round_trips() {
        let arm = v0_arm();
        let text = serde_json::to_string_pretty(&arm).unwrap();
        assert!(
            text.starts_with("{\n  \"version\": 1,\n  \"base_height_cm\": 9.5,"),
            "{text}"
        );
        // Past the version line, the same text as the version-0 file.
        assert_eq!(
            text.replacen("\n  \"version\": 1,", "", 1) + "\n",
            V0,
            "only the version was added"
        );
        let back: Arm = serde_json::from_str(&text).unwrap();
        assert_eq!(back, arm);
        let file: ArmFile = serde_json::from_str(&text).unwrap();
        assert_eq!(file.version, 1);
        assert_eq!(
            serde_json::from_str::<ArmFileVersion>(&text)
                .unwrap()
                .check(),
            Ok(1)
        );
        // An explicit 0 is the first format too.
        let zero = text.replacen("\"version\": 1", "\"version\": 0", 1);
        assert_eq!(serde_json::from_str::<Arm>(&zero).unwrap(), arm);
    }

    /// A file of a made-up version 3: a field this build does not know, and the version last, as
    /// a person editing a file might leave it.
    fn v3(version_first: bool) -> String {
        let text = serde_json::to_string_pretty(&Arm::paper()).unwrap();
        let text = text.replacen("\"version\": 1", "\"colour\": \"red\"", 1);
        if version_first {
            text.replacen('{', "{\n  \"version\": 3,", 1)
        } else {
            text.replacen("\n}", ",\n  \"version\": 3\n}", 1)
        }
    }

    #[test]
    fn an_arm_with_sag_is_version_2_and_round_trips() {
        let mut arm = v0_arm();
        arm.sag = Sag {
            compliance_deg_per_nm: [3.5, -1.25, 4.0],
            masses: Masses {
                payload_kg: 0.2,
                ..Masses::HOBBY
            },
        };
        let text = serde_json::to_string_pretty(&arm).unwrap();
        assert!(text.starts_with("{\n  \"version\": 2,"), "{text}");
        assert!(
            text.contains("\"sag\": {\n    \"shoulder_deg_per_nm\": 3.5,"),
            "{text}"
        );
        assert_eq!(serde_json::from_str::<Arm>(&text).unwrap(), arm);
        // A version-1 reader's fields are all there: past the version and the sag, the rigid
        // arm's text.
        let rigid = serde_json::to_string_pretty(&v0_arm()).unwrap();
        let cut = text.find(",\n  \"sag\"").unwrap();
        assert_eq!(
            text[..cut].replacen("\"version\": 2", "\"version\": 1", 1) + "\n}",
            rigid
        );
        // The payload may be left out (none); an unknown sag field is refused by name.
        let no_payload = text.replace(",\n    \"payload_kg\": 0.2", "");
        let back: Arm = serde_json::from_str(&no_payload).unwrap();
        assert_eq!(back.sag.masses.payload_kg, 0.0);
        let typo = text.replace("\"hand_kg\"", "\"hand_g\"");
        let e = serde_json::from_str::<Arm>(&typo).unwrap_err().to_string();
        assert!(e.starts_with("unknown field `hand_g`"), "{e}");
        // A sag the compensation cannot handle is the arm's error, with the joint.
        let huge = text.replace(
            "\"shoulder_deg_per_nm\": 3.5",
            "\"shoulder_deg_per_nm\": 250.0",
        );
        let e = serde_json::from_str::<Arm>(&huge).unwrap_err().to_string();
        assert!(e.starts_with("shoulder would sag up to"), "{e}");
    }

    #[test]
    fn a_newer_version_is_refused_for_its_version() {
        let message = "this arm file is version 3; this reachlab reads up to version 2: update reachlab to read it";
        assert_eq!(NewerVersion { found: 3 }.to_string(), message);
        for first in [true, false] {
            let text = v3(first);
            // The probe reads the version wherever it is, past fields it does not know.
            let probe: ArmFileVersion = serde_json::from_str(&text).unwrap();
            assert_eq!(probe.check(), Err(NewerVersion { found: 3 }));
            let e = serde_json::from_str::<ArmFile>(&text)
                .unwrap_err()
                .to_string();
            if first {
                // Read first, the version stops the file by itself.
                assert!(e.starts_with(message), "{e}");
                assert!(e.ends_with("at line 2 column 14"), "{e}");
            } else {
                // Read last, the unknown field comes first: why readers probe the version.
                assert!(e.starts_with("unknown field `colour`"), "{e}");
            }
        }
        assert_eq!(check_version(1), Ok(()));
        assert_eq!(check_version(2), Ok(()));
        assert_eq!(
            check_version(u32::MAX),
            Err(NewerVersion { found: u32::MAX })
        );
    }

    #[test]
    fn the_probe_ignores_all_but_the_version() {
        for (text, version) in [
            ("{}", 0),
            ("{\"a\": [1, {\"b\": null}], \"version\": 7}", 7),
        ] {
            let probe: ArmFileVersion = serde_json::from_str(text).unwrap();
            assert_eq!(probe.version, version);
        }
        // Not an object, or a version that is not a whole number: the probe fails, and the
        // reader then reads the file as an `ArmFile` for its reason.
        for text in ["12", "{\"version\": \"2\"}", "{\"version\": 1.5}", "{"] {
            assert!(
                serde_json::from_str::<ArmFileVersion>(text).is_err(),
                "{text}"
            );
        }
        let e = serde_json::from_str::<ArmFile>("{\"version\": \"2\"}").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("invalid type: string \"2\", expected u32"),
            "{e}"
        );
        let e = serde_json::from_str::<ArmFileVersion>("12").unwrap_err();
        assert!(e.to_string().contains("expected struct ArmFile"), "{e}");
    }
}
