use std::eprintln;
use std::string::ToString;
use std::vec::Vec;

use rand_core::Rng;
use rand_pcg::Mcg128Xsl64;

use super::*;
use crate::Joints;
use crate::error_model::ErrorModel;
use crate::lab::data::{Experiment, Measurement};
use crate::math::deg;

const TABLE_I: &str = include_str!("../../../tests/data/table1-target-vs-actual.csv");

/// A uniform number in [lo, hi).
fn uniform(rng: &mut Mcg128Xsl64, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

/// The true parameters of the synthetic arm: offsets 1.5, −2, 2.5, −1°; sag 3, 5, 4° per N·m;
/// lengths +0.3, −0.4, +0.25, +0.2 cm.
fn truth() -> [f64; PARAMETERS] {
    let mut p = [0.0; PARAMETERS];
    for (k, d) in [1.5, -2.0, 2.5, -1.0].iter().enumerate() {
        p[OFFSET + k] = f64::to_radians(*d);
    }
    for (k, d) in [3.0, 5.0, 4.0].iter().enumerate() {
        p[SAG + k] = f64::to_radians(*d);
    }
    p[LENGTH..].copy_from_slice(&[0.3, -0.4, 0.25, 0.2]);
    p
}

/// The synthetic arm's masses: the defaults with a 200 g payload, so that the wrist's sag (about
/// 1° under it) stands out of the noise; without one it is a tenth of a degree and the fit
/// rightly holds it.
fn loaded() -> Masses {
    Masses {
        payload_kg: 0.2,
        ..Masses::HOBBY
    }
}

/// `n` poses drawn across the joint ranges, their tips through the true model (masses
/// [`loaded`]) plus uniform noise of ±`noise` cm per axis.
fn synthetic(n: usize, noise: f64, seed: u64) -> Vec<Observation> {
    let arm = Arm::paper();
    let nominal = Nominal::new(&arm, loaded());
    let p = truth();
    let mut rng = Mcg128Xsl64::new(u128::from(seed) << 1 | 1);
    (0..n)
        .map(|i| {
            let d = [
                uniform(&mut rng, -80.0, 80.0),
                uniform(&mut rng, 20.0, 160.0),
                uniform(&mut rng, -80.0, 60.0),
                uniform(&mut rng, -80.0, 80.0),
            ];
            let q = d.map(f64::to_radians);
            let tip = model::predict(&nominal, &p, &q);
            let actual = tip.map(|t| (t + uniform(&mut rng, -noise, noise)) as f32);
            Observation {
                no: i as u64 + 1,
                commanded: Joints::from_degrees(d.map(|v| v as f32)),
                source: Commanded::Recorded,
                actual_cm: actual,
            }
        })
        .collect()
}

#[test]
fn synthetic_offsets_sag_and_lengths_are_recovered_within_the_noise() {
    // ±0.1 cm uniform per axis: σ = 0.058 cm, 0.1 cm Euclidean RMS.
    let rows = synthetic(40, 0.1, 3);
    let options = Options {
        masses: loaded(),
        ..Options::default()
    };
    let fit = calibrate(&Arm::paper(), &rows, &options).unwrap();
    eprintln!("{fit:#?}");
    assert!(fit.held.is_empty(), "held: {:?}", fit.held);
    assert!(fit.rms_before_cm > 0.5, "{}", fit.rms_before_cm);
    assert!(fit.rms_after_cm < 0.11, "{}", fit.rms_after_cm);
    let t = truth();
    for &(parameter, error) in &fit.fitted {
        let k = parameter.index();
        let got = match parameter {
            Parameter::Offset(_) => fit.offsets_deg[k - OFFSET],
            Parameter::Sag(_) => fit.sag_deg_per_nm[k - SAG],
            Parameter::Length(_) => fit.length_corrections_cm[k - LENGTH],
        };
        let want = parameter.shown(t[k]);
        // Within four standard errors and within a bound, the standard errors themselves under
        // half of it: offsets to 0.4°, sag to 2° per N·m, lengths to 0.1 cm.
        let bound = match parameter {
            Parameter::Offset(_) => 0.4,
            Parameter::Sag(_) => 2.0,
            Parameter::Length(_) => 0.1,
        };
        assert!(error < bound / 2.0, "{parameter}: standard error {error}");
        assert!(
            (got - want).abs() <= 4.0 * error && (got - want).abs() <= bound,
            "{parameter}: fitted {got}, true {want}, standard error {error}"
        );
    }
    let cv = fit.cross_validated_rms_cm.unwrap();
    assert!(cv < 0.15, "leave-one-out RMS {cv}");
}

#[test]
fn the_corrected_arm_carries_the_offsets_in_its_zero_pulses() {
    let rows = synthetic(40, 0.01, 5);
    let arm = Arm::paper();
    let options = Options {
        masses: loaded(),
        ..Options::default()
    };
    let fit = calibrate(&arm, &rows, &options).unwrap();
    let corrected = fit.corrected_arm(&arm).unwrap();
    for j in 0..4 {
        let joint = Joint::ALL[j];
        let o = fit.offsets_deg[j] as f32;
        let new = corrected.arm.calibration.channels[j].pulse_us(joint, deg(10.0));
        let old = arm.calibration.channels[j].pulse_us(joint, deg(10.0 - o));
        assert!((new.unwrap() - old.unwrap()).abs() < 1e-3, "{joint}");
    }
    assert!((corrected.arm.l1 - arm.l1 - fit.length_corrections_cm[1] as f32).abs() < 1e-6);
    // The paper's servos use their whole travel for the joint ranges: any offset narrows them.
    assert!(corrected.narrowed.iter().all(|&n| n));
    corrected.arm.validate().unwrap();
}

#[test]
fn table_one_runs_and_reports() {
    let import = crate::lab::read(TABLE_I).unwrap();
    let arm = Arm::paper();
    let (rows, skipped) = observations(&arm, &import.experiment);
    assert!(skipped.is_empty(), "{skipped:?}");
    assert_eq!(rows.len(), 10);
    assert!(rows.iter().all(|r| r.source == Commanded::Solved));
    let fit = calibrate(&arm, &rows, &Options::default()).unwrap();
    eprintln!("Table I: {fit:#?}");
    // Table II's errors, their RMS: √(Σe²/10) = 6.93 cm.
    assert!(
        (fit.rms_before_cm - 6.93).abs() < 0.01,
        "{}",
        fit.rms_before_cm
    );
    assert!(fit.rms_after_cm < fit.rms_before_cm);
    assert!(fit.cross_validated_rms_cm.is_some());
    let model = fit_model(&arm, &rows, &ErrorModel::HOBBY).unwrap();
    eprintln!("Table I, error model: {model:#?}");
    assert!(model.explained_fraction <= 1.0);
    assert!((model.measured_rms_cm - 6.93).abs() < 0.01);
}

#[test]
fn targets_on_the_base_axis_cannot_identify_the_base_offset() {
    let arm = Arm::paper();
    let experiment = Experiment {
        version: crate::lab::EXPERIMENT_VERSION,
        rows: (0..8)
            .map(|i| {
                let z = 20.0 + 3.0 * i as f32;
                Measurement {
                    no: i + 1,
                    target_cm: [0.0, 0.0, z],
                    actual_cm: Some([0.3, -0.2, z - 1.0]),
                    joints_deg: None,
                }
            })
            .collect(),
    };
    let (rows, _) = observations(&arm, &experiment);
    let fit = calibrate(&arm, &rows, &Options::default()).unwrap();
    eprintln!("held on a line: {:?}", fit.held);
    assert!(
        fit.held
            .contains(&(Parameter::Offset(Joint::Base), Held::NoEffect))
    );
    assert!(
        !fit.fitted
            .iter()
            .any(|(p, _)| *p == Parameter::Offset(Joint::Base))
    );
}

#[test]
fn the_error_model_fit_recovers_its_own_sag_and_backlash() {
    let arm = Arm::paper();
    let mut truth = ErrorModel::HOBBY;
    truth.sag_deg_per_nm = truth.sag_deg_per_nm.map(|c| 2.0 * c);
    truth.servos[1].backlash_deg = 1.0;
    truth.servos[2].backlash_deg = 1.0;
    truth.servos[3].backlash_deg = 1.0;
    let rows: Vec<Observation> = synthetic(30, 0.0, 9)
        .into_iter()
        .map(|mut o| {
            let d = truth.linearised(&arm, &o.commanded);
            let tip = arm.tip(&o.commanded);
            o.actual_cm = core::array::from_fn(|k| tip[k] + d.mean_cm[k]);
            o
        })
        .collect();
    let fit = fit_model(&arm, &rows, &ErrorModel::HOBBY).unwrap();
    eprintln!("{fit:#?}");
    assert!((fit.sag_scale - 2.0).abs() < 0.01, "{}", fit.sag_scale);
    assert!(
        (fit.backlash_deg - 1.0).abs() < 0.02,
        "{}",
        fit.backlash_deg
    );
    assert!(fit.explained_fraction > 0.999);
}

#[test]
fn too_few_rows_is_an_error_that_says_what_to_do() {
    let rows = synthetic(1, 0.0, 1);
    let e = calibrate(&Arm::paper(), &rows, &Options::default()).unwrap_err();
    assert_eq!(e, CalibrateError::TooFewRows { rows: 1 });
    assert!(e.to_string().contains("at least 2"));
}

/// Where the synthetic arm's tip really goes for servo pulses: each pulse read back as the
/// angle the *original* servo mapping gives it (what the physical servo does), then through the
/// true model ([`truth`], masses [`loaded`]).
fn true_tip(pulses_us: [f32; 6]) -> [f64; 3] {
    let arm = Arm::paper();
    let q = arm.calibration.pose(pulses_us).unwrap().joints;
    let q = crate::error_model::as_array(q).map(f64::from);
    model::predict(&Nominal::new(&arm, loaded()), &truth(), &q)
}

/// Reachable targets across the workspace, as the solver reaches them on `arm` (auto pitch).
fn reachable_targets(arm: &Arm, n: usize, seed: u64) -> Vec<(crate::Target, Joints)> {
    let mut rng = Mcg128Xsl64::new(u128::from(seed) << 1 | 1);
    let mut out = Vec::new();
    while out.len() < n {
        let t = crate::Target::new(
            uniform(&mut rng, 5.0, 30.0) as f32,
            uniform(&mut rng, -20.0, 20.0) as f32,
            uniform(&mut rng, 2.0, 30.0) as f32,
        );
        if let Ok(s) = arm.solve(t) {
            out.push((t, s.joints));
        }
    }
    out
}

fn distance(a: [f64; 3], b: [f32; 3]) -> f64 {
    (0..3)
        .map(|k| (a[k] - f64::from(b[k])).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn the_corrected_arm_with_its_sag_puts_the_tip_on_the_target() {
    let rows = synthetic(40, 0.01, 5);
    let arm = Arm::paper();
    let options = Options {
        masses: loaded(),
        ..Options::default()
    };
    let fit = calibrate(&arm, &rows, &options).unwrap();
    let corrected = fit.corrected_arm(&arm).unwrap().arm;
    // The fitted sag is in the arm, with the masses it was fitted with.
    assert!(!corrected.sag.is_none());
    assert_eq!(corrected.sag.masses, loaded());
    for j in 0..3 {
        assert!(
            (f64::from(corrected.sag.compliance_deg_per_nm[j]) - fit.sag_deg_per_nm[j]).abs()
                < 1e-4
        );
    }
    let mut rigid = corrected;
    rigid.sag = Sag::NONE;
    let (mut worst, mut worst_rigid, mut worst_nominal) = (0.0f64, 0.0f64, 0.0f64);
    for (t, _) in reachable_targets(&corrected, 60, 11) {
        let target = [t.x, t.y, t.z];
        let Ok(s) = corrected.solve(t) else { continue };
        // Near a limit the compensated command may fall past the servo's range: not counted.
        let Ok(pulses) = corrected.pulses_us(&s.joints) else {
            continue;
        };
        worst = worst.max(distance(true_tip(pulses), target));
        let s = rigid.solve(t).unwrap();
        worst_rigid = worst_rigid.max(distance(
            true_tip(rigid.pulses_us(&s.joints).unwrap()),
            target,
        ));
        if let Ok(s) = arm.solve(t)
            && let Ok(p) = arm.pulses_us(&s.joints)
        {
            worst_nominal = worst_nominal.max(distance(true_tip(p), target));
        }
    }
    eprintln!(
        "worst tip error: nominal {worst_nominal:.3} cm, offsets and lengths {worst_rigid:.3} cm, with sag {worst:.4} cm"
    );
    // The noise was ±0.01 cm per axis: with its sag the corrected arm is within a few times
    // that everywhere; without, the sag is left (a few millimetres at full reach).
    assert!(worst < 0.03, "{worst}");
    assert!(worst_rigid > 5.0 * worst, "{worst_rigid} vs {worst}");
    assert!(worst_nominal > worst_rigid, "{worst_nominal}");
}

#[test]
fn calibrating_a_calibrated_arm_again_finds_nothing_left() {
    let arm = Arm::paper();
    let options = Options {
        masses: loaded(),
        ..Options::default()
    };
    let corrected = calibrate(&arm, &synthetic(40, 0.01, 5), &options)
        .unwrap()
        .corrected_arm(&arm)
        .unwrap()
        .arm;
    // New rows measured on the corrected arm: its IK's joints are what it records; its pulses
    // (compensated) are what the servos got.
    let mut rng = Mcg128Xsl64::new(77);
    let rows: Vec<Observation> = reachable_targets(&corrected, 40, 21)
        .into_iter()
        .filter_map(|(_, joints)| corrected.pulses_us(&joints).ok().map(|p| (joints, p)))
        .enumerate()
        .map(|(i, (joints, pulses))| Observation {
            no: i as u64 + 1,
            commanded: joints,
            source: Commanded::Recorded,
            actual_cm: true_tip(pulses).map(|t| (t + uniform(&mut rng, -0.01, 0.01)) as f32),
        })
        .collect();
    let again = calibrate(&corrected, &rows, &options).unwrap();
    eprintln!("{again:#?}");
    assert!(again.rms_before_cm < 0.03, "{}", again.rms_before_cm);
    for o in again.offsets_deg {
        assert!(o.abs() < 0.1, "offsets {:?}", again.offsets_deg);
    }
    // The compliance is the arm's own plus a correction near zero: not doubled.
    for j in 0..3 {
        let own = f64::from(corrected.sag.compliance_deg_per_nm[j]);
        assert!(
            (again.sag_deg_per_nm[j] - own).abs() < 1.0,
            "{:?} vs {:?}",
            again.sag_deg_per_nm,
            corrected.sag.compliance_deg_per_nm
        );
    }
}
