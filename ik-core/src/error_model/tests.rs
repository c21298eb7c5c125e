use super::*;
use crate::joints::Joints;
use std::eprintln;

fn poses() -> [Joints; 5] {
    [
        Joints::from_degrees([0.0, 90.0, 0.0, 0.0]),
        Joints::from_degrees([0.0, 60.0, -60.0, -60.0]),
        Joints::from_degrees([30.0, 30.0, 0.0, -30.0]),
        Joints::from_degrees([-45.0, 10.0, 20.0, -80.0]),
        Joints::from_degrees([80.0, 120.0, -45.0, 10.0]),
    ]
}

#[test]
fn upright_arm_has_no_gravity_torque_and_a_horizontal_one_droops() {
    let arm = Arm::paper();
    let model = ErrorModel::HOBBY;
    let up = model.gravity_torques_nm(&arm, &Joints::from_degrees([0.0, 90.0, 0.0, 0.0]));
    assert!(up.iter().all(|t| t.abs() < 1e-6), "{up:?}");
    let out = Joints::from_degrees([0.0, 0.0, 0.0, 0.0]);
    let t = model.gravity_torques_nm(&arm, &out);
    // Shoulder: Σ m·r over every mass, by hand (kg·cm): 0.04·6 + 0.055·12 + 0.03·18 + 0.055·24
    // + 0.06·30.25.
    let shoulder = -GRAVITY * (0.24 + 0.66 + 0.54 + 1.32 + 1.815) * 0.01;
    assert!((t[0] - shoulder).abs() < 1e-4, "{} vs {shoulder}", t[0]);
    assert!(t[0] < t[1] && t[1] < t[2] && t[2] < 0.0, "{t:?}");
    let sag = model.sag(&arm, &out);
    assert!(sag.shoulder < 0.0 && sag.base == 0.0);
}

#[test]
fn an_arm_compensating_the_models_sag_is_left_with_none() {
    let model = ErrorModel::HOBBY;
    let mut arm = Arm::paper();
    arm.sag = crate::arm::Sag {
        compliance_deg_per_nm: model.sag_deg_per_nm,
        masses: model.masses,
    };
    for pose in poses() {
        let left = model.sag(&arm, &pose);
        assert_eq!(left, Joints::default(), "{pose:?}");
        // The mean tip error the model predicts is then the backlash's alone: smaller than on
        // the rigid arm wherever gravity pulls.
        let rigid = model.linearised(&Arm::paper(), &pose).mean_cm;
        let compensated = model.linearised(&arm, &pose).mean_cm;
        let norm = |v: [f32; 3]| v.iter().map(|x| x * x).sum::<f32>().sqrt();
        assert!(norm(compensated) <= norm(rigid) + 1e-6, "{pose:?}");
    }
    // Half the compliance compensated leaves half the sag.
    arm.sag.compliance_deg_per_nm = model.sag_deg_per_nm.map(|c| c / 2.0);
    let out = Joints::from_degrees([0.0, 0.0, 0.0, 0.0]);
    let (full, half) = (model.sag(&Arm::paper(), &out), model.sag(&arm, &out));
    assert!((half.shoulder - full.shoulder / 2.0).abs() < 1e-6);
}

#[test]
fn backlash_is_held_by_gravity_except_at_the_base_and_upright() {
    let arm = Arm::paper();
    let d = ErrorModel::HOBBY.deviation(&arm, &Joints::from_degrees([0.0, 30.0, 0.0, 0.0]));
    assert_eq!(d.backlash_random, [true, false, false, false]);
    let up = ErrorModel::HOBBY.deviation(&arm, &Joints::from_degrees([0.0, 90.0, 0.0, 0.0]));
    assert_eq!(up.backlash_random, [true; 4]);
    assert!(up.variance.iter().all(|&v| v > 0.0));
}

#[test]
fn linearised_propagation_agrees_with_monte_carlo() {
    let arm = Arm::paper();
    // The defaults, and a sloppier arm with large sag and backlash, where curvature matters more.
    let mut sloppy = ErrorModel::HOBBY;
    sloppy.sag_deg_per_nm = [10.0; 3];
    sloppy.servos = [ServoErrors {
        deadband_us: 10.0,
        resolution_deg: 0.5,
        backlash_deg: 2.0,
    }; 4];
    // Worst relative RMS difference, worst absolute per-axis mean and RMS differences (cm).
    let mut worst = [0.0f32; 3];
    for (m, model) in [ErrorModel::HOBBY, sloppy].iter().enumerate() {
        for (p, q) in poses().iter().enumerate() {
            let lin = model.linearised(&arm, q);
            let mc = model.monte_carlo(&arm, q, 20_000, 7 + p as u64);
            let (l, s) = (lin.rms_cm(), mc.rms_cm);
            worst[0] = worst[0].max((l - s).abs() / s);
            assert!(
                (l - s).abs() <= 0.01 * s,
                "model {m} pose {p}: linearised RMS {l} cm, Monte Carlo {s} cm"
            );
            for k in 0..3 {
                let (lm, sm) = (lin.mean_cm[k], mc.axes[k].mean_cm);
                let (la, sa) = (lin.axis_rms_cm(k), mc.axes[k].rms_cm);
                worst[1] = worst[1].max((lm - sm).abs());
                worst[2] = worst[2].max((la - sa).abs());
                assert!(
                    (lm - sm).abs() <= 0.02,
                    "model {m} pose {p} axis {k}: mean {lm} vs {sm}"
                );
                // FK's curvature over the random part, r·Var δ/2 toward each joint, shifts the
                // mean by up to about 0.01 cm (the sloppy model's ±1° backlash at 30 cm).
                assert!(
                    (la - sa).abs() <= 0.02 + 0.02 * sa,
                    "model {m} pose {p} axis {k}: RMS {la} vs {sa}"
                );
            }
        }
    }
    eprintln!(
        "linearised vs Monte Carlo: RMS within {:.2} %, axis means within {:.4} cm, axis RMS within {:.4} cm",
        100.0 * worst[0],
        worst[1],
        worst[2]
    );
}

#[test]
fn monte_carlo_is_seeded_and_ordered() {
    let arm = Arm::paper();
    let q = poses()[2];
    let a = ErrorModel::HOBBY.monte_carlo(&arm, &q, 10, 1);
    assert_eq!(a.samples, MIN_SAMPLES);
    assert_eq!(a, ErrorModel::HOBBY.monte_carlo(&arm, &q, 10, 1));
    assert_ne!(a, ErrorModel::HOBBY.monte_carlo(&arm, &q, 10, 2));
    assert!(
        a.p05_cm <= a.p50_cm
            && a.p50_cm <= a.p95_cm
            && a.p95_cm <= a.p99_cm
            && a.p99_cm <= a.max_cm
    );
    assert!(a.mean_cm <= a.rms_cm);
}

#[test]
fn map_gives_nan_where_unreachable_and_checks_its_buffer() {
    let solver = Solver::new(&Arm::paper());
    let grid = PlaneGrid::vertical(0.0, 60.0, 0.0, 50.0, [7, 5]);
    let mut out = [0.0f32; 35];
    let reached = ErrorModel::HOBBY
        .map_linearised(&solver, &grid, PitchPolicy::auto(), &mut out)
        .unwrap();
    assert!(reached > 0 && reached < 35);
    assert_eq!(out.iter().filter(|v| v.is_nan()).count(), 35 - reached);
    assert!(
        out.iter()
            .filter(|v| !v.is_nan())
            .all(|&v| v > 0.0 && v < 5.0)
    );
    let mut short = [0.0f32; 3];
    assert!(
        ErrorModel::HOBBY
            .map_linearised(&solver, &grid, PitchPolicy::auto(), &mut short)
            .is_err()
    );
}
