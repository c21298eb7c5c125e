//! The browser tests' expected values, computed by ik-core on the host.
//!
//! Nothing in `tests/e2e/` hard-codes an angle: each case here is a form input (as the text to
//! type) and what ik-core says about it, written to a JSON file whose path the specs get in
//! `REACHLAB_FIXTURE`. The page runs the same ik-core compiled to wasm, so numbers agree to
//! rounding (the specs allow half a unit in the last digit shown).
//!
//! The arm panel's cases (`arm_panel`) are solved on an edited arm, and carry the arm files and
//! ik-core's reasons the page must show.

use std::fs;
use std::path::Path;

use anyhow::{Context, Result, bail};
use ik_core::math::{deg, to_deg};
use ik_core::opening;
use ik_core::{Arm, Joint, PitchPolicy, Target};
use serde_json::{Value, json};

/// One form input.
struct Case {
    name: &'static str,
    x: f32,
    y: f32,
    z: f32,
    /// `None` for auto pitch, else the fixed pitch (°).
    fixed_pitch_deg: Option<f32>,
    /// Whether ik-core must reach it; a case that changes sides would test something else.
    reachable: bool,
}

fn cases() -> [Case; 8] {
    let (x, y, z) = (opening::X_CM, opening::Y_CM, opening::Z_CM);
    [
        Case {
            name: "default",
            x,
            y,
            z,
            fixed_pitch_deg: None,
            reachable: true,
        },
        Case {
            name: "x-moved",
            x: x + 2.0,
            y,
            z,
            fixed_pitch_deg: None,
            reachable: true,
        },
        // Where the X slider is moved to (its step is 0.5 cm).
        Case {
            name: "x-slider",
            x: x + 5.0,
            y,
            z,
            fixed_pitch_deg: None,
            reachable: true,
        },
        // The paper's Table I, target 1: the arm upright.
        Case {
            name: "table1-1",
            x: 0.0,
            y: 0.0,
            z: 47.5,
            fixed_pitch_deg: None,
            reachable: true,
        },
        Case {
            name: "fixed-pitch",
            x: 20.0,
            y: 10.0,
            z: 10.0,
            fixed_pitch_deg: Some(-70.0),
            reachable: true,
        },
        // The hardware link's target (tests/e2e/link.test.mjs): away from the default on every
        // joint, so the device has to move each servo to get there.
        Case {
            name: "link-target",
            x: 18.0,
            y: -6.0,
            z: 12.0,
            fixed_pitch_deg: None,
            reachable: true,
        },
        Case {
            name: "out-of-reach",
            x: 60.0,
            y,
            z,
            fixed_pitch_deg: None,
            reachable: false,
        },
        Case {
            name: "pitch-infeasible",
            x,
            y,
            z,
            fixed_pitch_deg: Some(90.0),
            reachable: false,
        },
    ]
}

/// One case solved on `arm`: the form input and what ik-core says.
///
/// # Errors
/// When the case's reachability is not what it was chosen for.
fn solved(arm: &Arm, case: &Case) -> Result<Value> {
    let pitch = case
        .fixed_pitch_deg
        .map_or(PitchPolicy::auto(), PitchPolicy::fixed_degrees);
    let result = arm.solve(Target::new(case.x, case.y, case.z).with_pitch(pitch));
    if result.is_ok() != case.reachable {
        bail!(
            "fixture case `{}` was chosen to be {} but ik-core says {:?}; pick another target",
            case.name,
            if case.reachable {
                "reachable"
            } else {
                "unreachable"
            },
            result
        );
    }
    let input = json!({
        "x": case.x.to_string(),
        "y": case.y.to_string(),
        "z": case.z.to_string(),
        "mode": if case.fixed_pitch_deg.is_some() { "fixed" } else { "auto" },
        "pitch": case.fixed_pitch_deg.unwrap_or(opening::PITCH_DEG).to_string(),
    });
    let expected = match result {
        Ok(solution) => {
            let pulses = arm
                .pulses_us(&solution.joints)
                .with_context(|| format!("servo pulses for fixture case `{}`", case.name))?;
            let [base, shoulder, elbow, wrist_pitch] = solution.joints.to_degrees();
            json!({
                "joints_deg": {
                    "base": base,
                    "shoulder": shoulder,
                    "elbow": elbow,
                    "wrist_pitch": wrist_pitch,
                },
                "pulses_us": pulses,
                "branch": solution.branch.name(),
                "pitch_deg": to_deg(solution.pitch),
                "tip_cm": arm.tip(&solution.joints),
            })
        }
        Err(error) => json!({
            "error": { "code": error.code(), "message": error.to_string() },
        }),
    };
    Ok(json!({ "name": case.name, "input": input, "expected": expected }))
}

/// The fixture as JSON.
///
/// # Errors
/// When a case's reachability is not what it was chosen for.
pub fn fixture() -> Result<Value> {
    let arm = Arm::paper();
    let out = cases()
        .iter()
        .map(|case| solved(&arm, case))
        .collect::<Result<Vec<_>>>()?;
    Ok(json!({
        "arm": "paper",
        "cases": out,
        "joint_mode": joint_mode(&arm),
        "arm_panel": arm_panel()?,
    }))
}

/// The arm file as `reachlab arm` prints it (and `reachlab --arm FILE` reads it).
fn arm_file(arm: &Arm) -> Result<String> {
    Ok(serde_json::to_string_pretty(arm)? + "\n")
}

/// The arm panel (tests/e2e/arm.test.mjs): the paper's arm as a file (what the boxes show after a
/// reset), one edited arm with the opening target solved on it, values the panel must refuse with
/// ik-core's reason, and a file with an arm ik-core refuses.
fn arm_panel() -> Result<Value> {
    let paper = Arm::paper();
    // The upper arm dragged from 12 to 14 cm (the slider's step is half a centimetre).
    let mut longer = paper;
    longer.l1 = 14.0;
    let (x, y, z) = (opening::X_CM, opening::Y_CM, opening::Z_CM);
    let opening_case = Case {
        name: "longer-upper-arm",
        x,
        y,
        z,
        fixed_pitch_deg: None,
        reachable: true,
    };
    let reason = |arm: &Arm| -> Result<String> {
        match arm.validate() {
            Err(e) => Ok(e.to_string()),
            Ok(()) => bail!("fixture: an arm chosen to be refused is valid: {arm:?}"),
        }
    };
    let mut negative = paper;
    negative.l2 = -3.0;
    let mut empty = paper;
    empty.l2 = f32::NAN;
    // The base's servo reaches ±90°: 120° needs a pulse it cannot make.
    let beyond_servo = paper.calibration.channels[Joint::Base.index()]
        .pulse_us(Joint::Base, deg(120.0))
        .err()
        .context("fixture: 120° was chosen to be beyond the base servo")?;
    let mut refused = paper;
    refused.l1 = -1.0;
    let refused_file = serde_json::to_string_pretty(&ik_core::arm::ArmFile::from(&refused))?;
    Ok(json!({
        "paper_file": arm_file(&paper)?,
        // The newest arm file format this build reads: a rigid arm is written in an older one.
        "newest_version": ik_core::arm::ARM_FILE_VERSION,
        "edited": {
            "l1_cm": longer.l1.to_string(),
            "file": arm_file(&longer)?,
            "case": solved(&longer, &opening_case)?,
        },
        "refused": [
            { "box": "arm-l2", "text": "-3", "error": "arm-l2-error", "message": reason(&negative)? },
            { "box": "arm-l2", "text": "", "error": "arm-l2-error", "message": reason(&empty)? },
            {
                "box": "arm-base-max",
                "text": "120",
                "error": "arm-base-limits-error",
                "message": beyond_servo.to_string(),
            },
        ],
        "refused_file": { "text": refused_file, "message": reason(&refused)? },
    }))
}

/// Joint mode: slider angles (°) a third of the way through each joint's range, rounded to the
/// sliders' half-degree step, and the tip forward kinematics puts the tool at.
fn joint_mode(arm: &Arm) -> Value {
    let degrees: [f32; 4] = core::array::from_fn(|i| {
        let limit = arm.limits[i];
        let (lo, hi) = (to_deg(limit.min), to_deg(limit.max));
        (2.0 * (lo + (hi - lo) / 3.0)).round() / 2.0
    });
    let joints = ik_core::Joints::from_degrees(degrees);
    json!({
        "degrees": degrees.map(|d| d.to_string()),
        "tip_cm": arm.tip(&joints),
    })
}

/// Writes the fixture to `path`.
///
/// # Errors
/// As [`fixture`], or when the file cannot be written.
pub fn write(path: &Path) -> Result<()> {
    if let Some(dir) = path.parent() {
        fs::create_dir_all(dir)?;
    }
    let text = serde_json::to_string_pretty(&fixture()?)?;
    fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixture_has_both_kinds_of_case() {
        let f = fixture().unwrap();
        let cases = f["cases"].as_array().unwrap();
        assert_eq!(cases[0]["name"], "default");
        assert!(
            cases
                .iter()
                .any(|c| c["expected"]["error"]["code"] == "out_of_reach")
        );
        assert!(cases.iter().any(|c| c["expected"]["branch"].is_string()));
    }

    #[test]
    fn the_arm_panels_files_are_what_the_cli_reads() {
        let f = fixture().unwrap();
        let panel = &f["arm_panel"];
        let edited: Arm = serde_json::from_str(panel["edited"]["file"].as_str().unwrap()).unwrap();
        assert_eq!(edited.l1.to_string(), panel["edited"]["l1_cm"]);
        let paper: Arm = serde_json::from_str(panel["paper_file"].as_str().unwrap()).unwrap();
        assert_eq!(paper, Arm::paper());
        let refused = serde_json::from_str::<Arm>(panel["refused_file"]["text"].as_str().unwrap());
        let message = panel["refused_file"]["message"].as_str().unwrap();
        assert!(refused.unwrap_err().to_string().contains(message));
        assert!(panel["edited"]["case"]["expected"]["branch"].is_string());
    }
}
