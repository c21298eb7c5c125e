//! Helpers shared by the integration tests.
#![allow(dead_code)]

use ik_core::{Arm, Joints};

/// Asserts two points agree within `eps` cm, per coordinate.
#[track_caller]
pub fn assert_close3(got: [f32; 3], want: [f32; 3], eps: f32) {
    let d = ik_core::metrics::euclidean_error(got, want);
    assert!(
        d <= eps,
        "got {got:?}, want {want:?}: {d} cm apart (allowed {eps})"
    );
}

/// Asserts two angles agree within `eps_deg` degrees.
#[track_caller]
pub fn assert_close_deg(got_rad: f32, want_deg: f32, eps_deg: f32) {
    let got = got_rad.to_degrees();
    assert!(
        (got - want_deg).abs() <= eps_deg,
        "got {got}°, want {want_deg}°"
    );
}

/// The paper's Table I, parsed from the shared CSV: (target, actual) in cm.
pub fn table1() -> Vec<([f32; 3], [f32; 3])> {
    let text = include_str!("../../tests/data/table1-target-vs-actual.csv");
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f32> = l
                .split(',')
                .skip(1)
                .map(|c| c.trim().parse().unwrap())
                .collect();
            ([v[0], v[1], v[2]], [v[3], v[4], v[5]])
        })
        .collect()
}

/// Whether every active joint is within the arm's limits.
pub fn within_limits(arm: &Arm, j: &Joints) -> bool {
    arm.check_limits(&arm.held(*j)).is_ok()
}
