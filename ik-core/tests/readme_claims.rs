//! Claims the README makes about the library that no other test holds it to: the base axis keeps
//! the previous yaw, a pitch-infeasible error names the nearest reaching pitch, the servo mapping
//! clamps only within its slack, and equal joint limits are a fixed joint, not an error.

mod common;

use common::assert_close3;
use ik_core::servo::ServoError;
use ik_core::{Arm, IkError, Joint, JointLimit, Joints, PitchPolicy, ServoChannel, Solver, Target};
use proptest::prelude::*;

/// Signed difference of two angles (°), wrapped into [-180, 180).
fn gap_deg(a: f32, b: f32) -> f32 {
    (a - b + 540.0).rem_euclid(360.0) - 180.0
}

#[test]
fn base_axis_keeps_the_previous_yaw() {
    let arm = Arm::paper();
    let solver = Solver::new(&arm);
    // On the axis, and within 1e-4 cm of it (where the yaw is numerically undefined).
    let targets = [
        (0.0, 0.0, 30.0),
        (0.0, 0.0, 47.5),
        (0.0, 0.0, 40.0),
        (3e-5, -4e-5, 40.0),
    ];
    for yaw_deg in [-85.0, -30.0, 0.0, 12.5, 45.0, 89.0] {
        let previous = Joints::from_degrees([yaw_deg, 90.0, 0.0, 0.0]);
        for (x, y, z) in targets {
            for pitch in [
                PitchPolicy::auto(),
                PitchPolicy::auto_preferring_degrees(60.0),
            ] {
                let t = Target::new(x, y, z).with_pitch(pitch);
                let s = arm
                    .solve_near(t, &previous)
                    .unwrap_or_else(|e| panic!("({x}, {y}, {z}) from {yaw_deg}°: {e}"));
                assert_eq!(
                    s.joints.base,
                    previous.base,
                    "({x}, {y}, {z}) from yaw {yaw_deg}°: base turned to {}°",
                    s.joints.base.to_degrees()
                );
                assert_close3(arm.tip(&s.joints), [x, y, z], 1e-4);
                let all = solver.solutions_near(t, &previous).unwrap();
                let front = all.candidates[0].solution.joints.base;
                assert_eq!(front, previous.base, "solutions_near's front branch");
            }
        }
    }
    // Off the axis the yaw follows the target (facing it, or reaching over), whatever it was.
    for (prev, want) in [(45.0, 90.0), (-45.0, -90.0)] {
        let s = arm
            .solve_near(
                Target::new(0.0, 10.0, 30.0),
                &Joints::from_degrees([prev, 90.0, 0.0, 0.0]),
            )
            .unwrap();
        assert!((s.joints.base.to_degrees() - want).abs() < 1e-4, "{s:?}");
    }
}

/// A fixed pitch that cannot reach names the reaching pitch nearest it: no pitch of a sweep every
/// 0.1° that reaches is nearer, the named one reaches, and the message says it (to 0.1°). Random
/// targets within the paper arm's reach and random pitches, fixed seed; at least 100 of them
/// pitch-infeasible.
#[test]
fn pitch_infeasible_names_the_nearest_reaching_pitch() {
    let arm = Arm::paper();
    let infeasible = std::cell::Cell::new(0u32);
    let config = ProptestConfig {
        cases: 400,
        failure_persistence: None,
        ..ProptestConfig::default()
    };
    let strategy = (
        -36.0f32..36.0,
        -36.0f32..36.0,
        -25.0f32..47.0,
        -180.0f32..180.0,
    );
    proptest::test_runner::TestRunner::new_with_rng(
        config,
        proptest::test_runner::TestRng::deterministic_rng(
            proptest::test_runner::RngAlgorithm::ChaCha,
        ),
    )
    .run(&strategy, |(x, y, z, pitch)| {
        let t = Target::new(x, y, z).with_pitch(PitchPolicy::fixed_degrees(pitch));
        let Err(e @ IkError::PitchInfeasible { nearest, .. }) = arm.solutions(t) else {
            return Ok(());
        };
        infeasible.set(infeasible.get() + 1);
        let nearest_deg = nearest.to_degrees();
        let named_gap = gap_deg(nearest_deg, pitch).abs();
        // The geometry alone decides (`solutions` lists out-of-limit branches too).
        let mut sweep_gap = f32::INFINITY;
        for i in 0..3600 {
            let p = -180.0 + 0.1 * i as f32;
            if arm
                .solutions(t.with_pitch(PitchPolicy::fixed_degrees(p)))
                .is_ok()
            {
                sweep_gap = sweep_gap.min(gap_deg(p, pitch).abs());
            }
        }
        prop_assert!(
            sweep_gap.is_finite(),
            "the target is within reach, so some pitch reaches"
        );
        prop_assert!(
            named_gap <= sweep_gap + 1e-3,
            "named {nearest_deg}° ({named_gap}° away) but a pitch {sweep_gap}° away reaches"
        );
        let s = arm.solutions(t.with_pitch(PitchPolicy::Fixed(nearest)));
        prop_assert!(
            s.is_ok(),
            "the named pitch {nearest_deg}° does not reach: {s:?}"
        );
        assert_close3(
            arm.tip(&s.unwrap().candidates[0].solution.joints),
            [x, y, z],
            1e-3,
        );
        let msg = e.to_string();
        prop_assert!(
            msg.contains(&format!("nearest pitch that can is {nearest_deg:.1}°")),
            "{msg}"
        );
        Ok(())
    })
    .unwrap();
    println!(
        "{} pitch-infeasible targets checked against the sweep",
        infeasible.get()
    );
    assert!(infeasible.get() >= 100, "{}", infeasible.get());
}

/// How far (µs) past its pulse range a channel still clamps instead of refusing: `servo.rs`'s
/// `PULSE_SLACK_US`, sized to cover the IK's 1e-3 rad limit slack (0.64 µs on a standard servo).
/// The README says 0.01 µs.
const CLAMP_SLACK_US: f32 = 0.7;

/// The angle (rad) at which `ch` is `pulse_us`, computed in f64.
fn angle_at(ch: &ServoChannel, pulse_us: f64) -> f32 {
    let sign = if ch.reversed { -1.0 } else { 1.0 };
    let per_rad = f64::from(ch.us_per_deg) * 180.0 / std::f64::consts::PI * sign;
    ((pulse_us - f64::from(ch.pulse_at_zero_us)) / per_rad) as f32
}

#[test]
fn servo_clamps_to_its_pulse_range_only_within_the_slack() {
    let mut reversed = ServoChannel::standard(1500.0);
    reversed.reversed = true;
    for ch in [
        ServoChannel::standard(1500.0),
        reversed,
        ServoChannel::standard(500.0),
    ] {
        for (end, outward) in [(ch.min_us, -1.0f64), (ch.max_us, 1.0)] {
            let beyond = |us: f32| angle_at(&ch, f64::from(end) + outward * f64::from(us));
            // A hair past the end: the end pulse exactly.
            for us in [0.009, 0.02, CLAMP_SLACK_US - 0.01] {
                assert_eq!(
                    ch.pulse_us(Joint::Elbow, beyond(us)),
                    Ok(end),
                    "{us} µs past {end} µs on {ch:?}"
                );
            }
            // Beyond the slack: refused, saying where the angle maps.
            for us in [CLAMP_SLACK_US + 0.02, 1.0, 100.0] {
                match ch.pulse_us(Joint::Elbow, beyond(us)) {
                    Err(ServoError::PulseOutOfRange {
                        joint: Joint::Elbow,
                        pulse_us,
                        min_us,
                        max_us,
                    }) => {
                        assert!(
                            (f64::from(pulse_us) - (f64::from(end) + outward * f64::from(us)))
                                .abs()
                                < 1e-3
                        );
                        assert_eq!((min_us, max_us), (ch.min_us, ch.max_us));
                    }
                    other => panic!("{us} µs past {end} µs on {ch:?}: {other:?}"),
                }
            }
            // Inside the range nothing is clamped.
            let inside = f64::from(end) - outward * 0.5;
            let got = ch.pulse_us(Joint::Elbow, angle_at(&ch, inside)).unwrap();
            assert!((f64::from(got) - inside).abs() < 1e-3, "{got} vs {inside}");
        }
    }
}

#[test]
fn equal_min_and_max_limits_are_a_fixed_joint() {
    let mut arm = Arm::paper();
    // Wrist roll fixed level, and the base fixed 30° to the left.
    arm.limits[Joint::WristRoll.index()] = JointLimit::from_degrees(0.0, 0.0);
    let base = JointLimit::from_degrees(30.0, 30.0);
    arm.limits[Joint::Base.index()] = base;
    arm.home.joints.base = base.min;
    assert_eq!(arm.validate(), Ok(()));
    // Along the base's one direction: solved with the base on it.
    let (s30, c30) = (30f32.to_radians().sin(), 30f32.to_radians().cos());
    let target = [20.0 * c30, 20.0 * s30, 15.0];
    let s = arm
        .solve(Target::new(target[0], target[1], target[2]))
        .unwrap();
    assert!((s.joints.base - base.min).abs() < 1e-6, "{s:?}");
    assert_close3(arm.tip(&s.joints), target, 1e-4);
    let pulses = arm.pulses_us(&s.joints).unwrap();
    assert!(
        (pulses[0] - (1500.0 + 30.0 * 2000.0 / 180.0)).abs() < 0.01,
        "{pulses:?}"
    );
    // Off that direction: the base limit is the reason.
    match arm.solve(Target::new(0.0, 20.0, 20.0)) {
        Err(IkError::JointLimit {
            joint, min, max, ..
        }) => {
            assert_eq!((joint, min, max), (Joint::Base, base.min, base.max));
        }
        other => panic!("{other:?}"),
    }
    // min above max by a hair is still refused.
    arm.limits[Joint::WristRoll.index()] = JointLimit::new(0.0, -1e-6);
    assert!(arm.validate().is_err());
}
