//! Inverse kinematics: exactness against forward kinematics, every branch, the paper's targets,
//! and a reason for every failure.

mod common;

use common::{assert_close_deg, assert_close3, table1, within_limits};
use ik_core::{
    Arm, Branch, Calibration, IkError, Joint, JointLimit, Joints, PitchPolicy, Pose, Reach,
    ServoChannel, Solver, Target,
};
use proptest::prelude::*;

/// Random joints within the paper arm's limits.
fn joints_in_limits() -> impl Strategy<Value = Joints> {
    let arm = Arm::paper();
    let l = arm.limits;
    (
        l[0].min..=l[0].max,
        l[1].min..=l[1].max,
        l[2].min..=l[2].max,
        l[3].min..=l[3].max,
    )
        .prop_map(|(a, b, c, d)| Joints::new(a, b, c, d))
}

/// A reachable target, with the pitch of a pose that reaches it, and the pose.
fn reachable() -> impl Strategy<Value = ([f32; 3], f32, Joints)> {
    joints_in_limits()
        .prop_filter("tip on the base axis leaves yaw undefined", |j| {
            let t = Arm::paper().tip(j);
            t[0].hypot(t[1]) > 1e-2
        })
        .prop_map(|j| {
            let arm = Arm::paper();
            (arm.tip(&j), arm.tool_pitch(&j), j)
        })
}

/// How much of the limit check's 1e-3 rad slack a swept pose may use and still oblige auto to
/// solve. Auto's second pass covers 0.99 of the slack (kinematics/pitch.rs); a pose in the last
/// hundredth sits where a nearly tangent limit makes the pitch ill-conditioned.
const SWEEP_SLACK_RAD: f32 = 0.9e-3;
/// A swept pose this far (rad) past a limit still counts as on it (rounding).
const SWEEP_ROUNDING_RAD: f32 = 1e-5;

/// Whether every active joint lies within its limits widened by `margin` (rad).
fn within_margin(arm: &Arm, j: &Joints, margin: f32) -> bool {
    j.to_array()
        .iter()
        .zip(&arm.limits)
        .all(|(a, l)| *a >= l.min - margin && *a <= l.max + margin)
}

/// Auto pitch is complete and optimal. A sweep of fixed pitches (every 0.5°) finds those whose
/// poses lie within the limits, and those that need up to [`SWEEP_SLACK_RAD`] of the slack:
/// whenever either exists, auto solves; its pitch is at least as near the preference as the
/// nearest swept pitch within the limits, or (when only the slack admits the target, auto's
/// second pass) as the nearest within the slack. Auto prefers a pose on the limits to one that
/// leans on the slack: near a nearly tangent limit the slack is worth far more pitch (0.6° for a
/// flat shoulder at full reach) than the 1e-3 rad it is meant to absorb.
fn auto_pitch_is_the_nearest(
    arm: &Arm,
    [x, y, z]: [f32; 3],
    pref: f32,
) -> Result<(), TestCaseError> {
    let policy = PitchPolicy::auto_preferring_degrees(pref);
    let auto = arm.solve(Target::new(x, y, z).with_pitch(policy));
    let (mut on_limits, mut in_slack): (Option<f32>, Option<f32>) = (None, None);
    let nearest = |best: &mut Option<f32>, gap: f32| *best = Some(best.map_or(gap, |b| b.min(gap)));
    for i in 0..720 {
        let p = -180.0 + 0.5 * i as f32;
        let Ok(fixed) = arm.solve(Target::new(x, y, z).with_pitch(PitchPolicy::fixed_degrees(p)))
        else {
            continue;
        };
        let gap = ((p - pref + 540.0).rem_euclid(360.0) - 180.0).abs();
        if within_margin(arm, &fixed.joints, SWEEP_ROUNDING_RAD) {
            nearest(&mut on_limits, gap);
        }
        if within_margin(arm, &fixed.joints, SWEEP_SLACK_RAD) {
            nearest(&mut in_slack, gap);
        }
    }
    if let Some(sweep_gap) = on_limits.or(in_slack) {
        let s = auto.unwrap_or_else(|e| {
            panic!("{arm:?} ({x}, {y}, {z}) pref {pref}: sweep reaches, auto says {e}")
        });
        let gap = ((s.pitch.to_degrees() - pref + 540.0).rem_euclid(360.0) - 180.0).abs();
        // Auto stops at the exact limit boundary, or up to a 1e-3 rad nudge inside it
        // (inverse.rs, NUDGES), while a sweep sample within the limits may still be up to
        // SWEEP_ROUNDING_RAD beyond one; near a straight elbow that is worth more pitch. 0.25°
        // covers both and is half the sweep's step.
        prop_assert!(
            gap <= sweep_gap + 0.25,
            "auto gap {gap}° > sweep gap {sweep_gap}° (on the limits: {on_limits:?}, within the slack: {in_slack:?})"
        );
        assert_close3(arm.tip(&s.joints), [x, y, z], 1e-4);
    }
    Ok(())
}

// The properties, for any arm: the paper's and random valid ones run the same checks.

/// FK∘IK with the pose's own pitch: solves, in limits, within 1e-4 cm.
fn fixed_pitch_round_trips(arm: &Arm, tip: [f32; 3], pitch: f32) -> Result<(), TestCaseError> {
    let t = Target::new(tip[0], tip[1], tip[2]).with_pitch(PitchPolicy::Fixed(pitch));
    let s = arm
        .solve(t)
        .unwrap_or_else(|e| panic!("{arm:?} {tip:?} pitch {pitch}: {e}"));
    prop_assert!(within_limits(arm, &s.joints));
    assert_close3(arm.tip(&s.joints), tip, 1e-4);
    prop_assert!((arm.tool_pitch(&s.joints) - pitch).abs() < 1e-4);
    Ok(())
}

/// FK∘IK with auto pitch: every reachable target solves, in limits, within 1e-4 cm, and a
/// solution within the limits always maps onto the servos.
fn auto_pitch_round_trips(arm: &Arm, tip: [f32; 3]) -> Result<(), TestCaseError> {
    let s = arm
        .solve(Target::new(tip[0], tip[1], tip[2]))
        .unwrap_or_else(|e| panic!("{arm:?} {tip:?}: {e}"));
    prop_assert!(within_limits(arm, &s.joints));
    assert_close3(arm.tip(&s.joints), tip, 1e-4);
    prop_assert!((arm.tool_pitch(&s.joints) - s.pitch).abs() < 1e-4);
    prop_assert!(
        arm.pulses_us(&s.joints).is_ok(),
        "{:?}",
        arm.pulses_us(&s.joints)
    );
    Ok(())
}

/// Every branch that `solutions` lists reaches the target, flagged or not.
fn every_branch_reaches_the_target(
    arm: &Arm,
    tip: [f32; 3],
    pitch: f32,
) -> Result<(), TestCaseError> {
    let t = Target::new(tip[0], tip[1], tip[2]).with_pitch(PitchPolicy::Fixed(pitch));
    let all = arm.solutions(t).unwrap();
    let mut in_limits = 0;
    for (c, b) in all.iter().zip(Branch::ALL) {
        prop_assert_eq!(c.solution.branch, b);
        assert_close3(arm.tip(&c.solution.joints), tip, 1e-4);
        prop_assert_eq!(c.in_limits(), within_limits(arm, &c.solution.joints));
        in_limits += c.in_limits() as usize;
    }
    prop_assert!(in_limits >= 1);
    Ok(())
}

/// Solving again from the pose just reached keeps its branch and pose. (Within 0.01 rad: near a
/// straight elbow the law of cosines is ill-conditioned in f32, though the tip stays exact.)
fn solving_from_the_pose_keeps_it(
    arm: &Arm,
    tip: [f32; 3],
    pitch: f32,
    j: Joints,
) -> Result<(), TestCaseError> {
    let t = Target::new(tip[0], tip[1], tip[2]).with_pitch(PitchPolicy::Fixed(pitch));
    let s = arm.solve_near(t, &j).unwrap();
    prop_assert!(
        s.joints.distance_squared(j) < 1e-4,
        "{:?} vs {:?}",
        s.joints,
        j
    );
    assert_close3(arm.tip(&s.joints), tip, 1e-4);
    Ok(())
}

/// Any input at all: an answer with finite joints, or a reason; never a panic.
fn answers_or_says_why(arm: &Arm, [x, y, z]: [f32; 3], p: f32) -> Result<(), TestCaseError> {
    for pitch in [
        PitchPolicy::Fixed(p),
        PitchPolicy::Auto { preferred: p },
        PitchPolicy::auto(),
    ] {
        match arm.solve(Target { x, y, z, pitch }) {
            Ok(s) => prop_assert!(s.joints.is_finite()),
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
        let _ = arm.solutions(Target { x, y, z, pitch });
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 10_000, ..ProptestConfig::default() })]

    /// FK∘IK with the pose's own pitch: solves, in limits, within 1e-4 cm.
    #[test]
    fn fixed_pitch_round_trip((tip, pitch, _) in reachable()) {
        fixed_pitch_round_trips(&Arm::paper(), tip, pitch)?;
    }

    /// FK∘IK with auto pitch: every reachable target solves, in limits, within 1e-4 cm.
    #[test]
    fn auto_pitch_round_trip((tip, _, _) in reachable()) {
        auto_pitch_round_trips(&Arm::paper(), tip)?;
    }

    /// Every branch that `solutions` lists reaches the target, flagged or not.
    #[test]
    fn every_branch_reaches((tip, pitch, _) in reachable()) {
        every_branch_reaches_the_target(&Arm::paper(), tip, pitch)?;
    }

    /// Solving again from the pose just reached keeps its branch and pose. (Within 0.01 rad: near a
    /// straight elbow the law of cosines is ill-conditioned in f32, though the tip stays exact.)
    #[test]
    fn nearest_previous_keeps_branch((tip, pitch, j) in reachable()) {
        solving_from_the_pose_keeps_it(&Arm::paper(), tip, pitch, j)?;
    }

    /// Any input at all: an answer or a reason, never a panic, and only finite joints.
    #[test]
    fn never_panics(x in any::<f32>(), y in any::<f32>(), z in any::<f32>(), p in any::<f32>()) {
        answers_or_says_why(&Arm::paper(), [x, y, z], p)?;
    }
}

proptest! {
    // Each case sweeps 720 fixed pitches, so fewer cases.
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    /// Auto pitch is complete and optimal: whenever a sweep of fixed pitches (every 0.5°) finds one
    /// that reaches within the limits, auto solves, and its pitch is at least as near the preference.
    #[test]
    fn auto_pitch_is_the_nearest_in_limits(
        x in -40.0f32..40.0, y in -40.0f32..40.0, z in -5.0f32..50.0, pref in -180.0f32..180.0,
    ) {
        auto_pitch_is_the_nearest(&Arm::paper(), [x, y, z], pref)?;
    }
}

/// One joint of a random arm: a sub-range (°) of `natural` at least `min_width` wide, and a servo
/// that covers it: 500–2500 µs over a travel of 180° to 270°, mounted either way round, the range
/// placed anywhere inside the servo's travel.
fn joint_on_servo(
    natural: (f32, f32),
    min_width: f32,
) -> impl Strategy<Value = (JointLimit, ServoChannel)> {
    let (lo, hi) = natural;
    let widest = (hi - lo).min(180.0);
    (
        min_width..=widest,
        0.0f32..=1.0,
        180.0f32..=270.0,
        0.0f32..=1.0,
        any::<bool>(),
    )
        .prop_map(move |(width, at, travel, offset, reversed)| {
            let min = lo + at * (hi - lo - width);
            let max = min + width;
            let us_per_deg = 2000.0 / travel;
            // Where the range's lower pulse sits in 500–2500 µs (a hair inside, for rounding).
            let spare = 2000.0 - us_per_deg * width;
            let start = 500.0 + 0.01 + offset * (spare - 0.02).max(0.0);
            let pulse_at_zero_us = if reversed {
                start + us_per_deg * max
            } else {
                start - us_per_deg * min
            };
            (
                JointLimit::from_degrees(min, max),
                ServoChannel {
                    pulse_at_zero_us,
                    us_per_deg,
                    reversed,
                    min_us: 500.0,
                    max_us: 2500.0,
                },
            )
        })
}

/// A random arm that `Arm::validate` accepts: links 3–30 cm, base height 0–20 cm, each joint's
/// limits a random sub-range on a servo calibrated to cover it, home and held angles within the
/// limits.
fn random_arm() -> impl Strategy<Value = Arm> {
    let lengths = (0.0f32..=20.0, 3.0f32..=30.0, 3.0f32..=30.0, 3.0f32..=30.0);
    let joints = (
        joint_on_servo((-180.0, 180.0), 60.0),
        joint_on_servo((-20.0, 200.0), 60.0),
        joint_on_servo((-160.0, 160.0), 60.0),
        joint_on_servo((-160.0, 160.0), 60.0),
        joint_on_servo((-180.0, 180.0), 0.0),
        joint_on_servo((0.0, 180.0), 0.0),
    );
    (lengths, joints, proptest::array::uniform6(0.0f32..=1.0)).prop_map(
        |((d0, l1, l2, l3), (j0, j1, j2, j3, j4, j5), home)| {
            let js = [j0, j1, j2, j3, j4, j5];
            let limits = js.map(|(l, _)| l);
            let at = |i: usize| limits[i].min + home[i] * (limits[i].max - limits[i].min);
            let arm = Arm {
                base_height: d0,
                l1,
                l2,
                l3,
                limits,
                calibration: Calibration {
                    channels: js.map(|(_, s)| s),
                },
                home: Pose::new(Joints::new(at(0), at(1), at(2), at(3)), at(4), at(5)),
                sag: ik_core::arm::Sag::NONE,
            };
            arm.validate()
                .unwrap_or_else(|e| panic!("the strategy made an invalid arm ({e}): {arm:?}"));
            arm
        },
    )
}

/// A random valid arm, a pose within its limits whose tip is off the base axis, its tip and pitch.
fn reachable_on_random_arm() -> impl Strategy<Value = (Arm, [f32; 3], f32, Joints)> {
    random_arm()
        .prop_flat_map(|arm| {
            let l = arm.limits;
            (
                Just(arm),
                (
                    l[0].min..=l[0].max,
                    l[1].min..=l[1].max,
                    l[2].min..=l[2].max,
                    l[3].min..=l[3].max,
                ),
            )
        })
        .prop_map(|(arm, (a, b, c, d))| {
            let j = Joints::new(a, b, c, d);
            (arm, arm.tip(&j), arm.tool_pitch(&j), j)
        })
        .prop_filter(
            "tip on the base axis leaves yaw undefined",
            |(_, t, _, _)| t[0].hypot(t[1]) > 1e-2,
        )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 5_000, ..ProptestConfig::default() })]

    /// FK∘IK with the pose's own pitch, on random arms.
    #[test]
    fn random_arms_fixed_pitch_round_trip((arm, tip, pitch, _) in reachable_on_random_arm()) {
        fixed_pitch_round_trips(&arm, tip, pitch)?;
    }

    /// FK∘IK with auto pitch, on random arms: every reachable target solves, within the limits and
    /// the servos' pulse ranges.
    #[test]
    fn random_arms_auto_pitch_round_trip((arm, tip, _, _) in reachable_on_random_arm()) {
        auto_pitch_round_trips(&arm, tip)?;
    }

    /// Every listed branch reaches the target, on random arms.
    #[test]
    fn random_arms_every_branch_reaches((arm, tip, pitch, _) in reachable_on_random_arm()) {
        every_branch_reaches_the_target(&arm, tip, pitch)?;
    }

    /// Solving from the pose just reached keeps it, on random arms.
    #[test]
    fn random_arms_nearest_previous_keeps_branch((arm, tip, pitch, j) in reachable_on_random_arm()) {
        solving_from_the_pose_keeps_it(&arm, tip, pitch, j)?;
    }

    /// Any input on any valid arm: an answer with finite joints, or a reason.
    #[test]
    fn random_arms_never_panic(
        arm in random_arm(),
        x in any::<f32>(), y in any::<f32>(), z in any::<f32>(), p in any::<f32>(),
    ) {
        answers_or_says_why(&arm, [x, y, z], p)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    /// Auto pitch is complete and optimal on random arms too (as
    /// `auto_pitch_is_the_nearest_in_limits`, targets spread over each arm's reach).
    #[test]
    fn random_arms_auto_pitch_is_the_nearest_in_limits(
        arm in random_arm(),
        u in -1.0f32..1.0, v in -1.0f32..1.0, w in -1.0f32..1.0, pref in -180.0f32..180.0,
    ) {
        let reach = arm.max_reach();
        let (x, y, z) = (u * reach, v * reach, arm.base_height + w * reach);
        auto_pitch_is_the_nearest(&arm, [x, y, z], pref)?;
    }
}

#[test]
fn upright_pose() {
    let arm = Arm::paper();
    for pitch in [PitchPolicy::auto(), PitchPolicy::fixed_degrees(90.0)] {
        let s = arm
            .solve(Target::new(0.0, 0.0, 47.5).with_pitch(pitch))
            .unwrap();
        let d = s.joints.to_degrees();
        assert_close_deg(s.joints.base, 0.0, 1e-3);
        assert!(
            (d[1] - 90.0).abs() < 1e-3 && d[2].abs() < 1e-3 && d[3].abs() < 1e-3,
            "{d:?}"
        );
        assert_close_deg(s.pitch, 90.0, 1e-3);
        assert_close3(arm.tip(&s.joints), [0.0, 0.0, 47.5], 1e-4);
        // It is the home pose: every servo at mid-travel.
        for us in arm.pulses_us(&s.joints).unwrap() {
            assert!((us - 1500.0).abs() < 0.05, "{us}");
        }
    }
}

#[test]
fn table1_targets_solve() {
    let arm = Arm::paper();
    let rows = table1();
    assert_eq!(rows.len(), 10);
    for (target, _) in rows {
        let s = arm
            .solve(Target::new(target[0], target[1], target[2]))
            .unwrap_or_else(|e| panic!("{target:?}: {e}"));
        assert!(within_limits(&arm, &s.joints));
        assert_close3(arm.tip(&s.joints), target, 1e-4);
    }
}

#[test]
fn default_pitch_points_down_when_it_can() {
    let arm = Arm::paper();
    let s = arm.solve(Target::new(20.0, 0.0, 5.0)).unwrap();
    assert_close_deg(s.pitch, -90.0, 1e-3);
    // Directly above the base the tool cannot point down; auto takes the nearest reaching pitch.
    let s = arm.solve(Target::new(0.0, 0.0, 30.0)).unwrap();
    assert!(s.pitch > (-90f32).to_radians() + 0.1);
    assert_close3(arm.tip(&s.joints), [0.0, 0.0, 30.0], 1e-4);
}

#[test]
fn behind_the_base_reaches_over() {
    let arm = Arm::paper();
    let s = arm.solve(Target::new(-10.0, 3.0, 30.0)).unwrap();
    assert_eq!(s.branch.reach, Reach::Over);
    assert_close3(arm.tip(&s.joints), [-10.0, 3.0, 30.0], 1e-4);
    // Without the over branch it would need a base yaw beyond 90°.
    let all = arm.solutions(Target::new(-10.0, 3.0, 30.0)).unwrap();
    let front = all.branch(Branch::ALL[0]);
    assert!(matches!(
        front.limit_error,
        Some(IkError::JointLimit {
            joint: Joint::Base,
            ..
        })
    ));
}

#[test]
fn out_of_reach_says_how_far() {
    let arm = Arm::paper();
    match arm.solve(Target::new(40.0, 0.0, 11.0)) {
        Err(IkError::OutOfReach {
            distance_cm,
            max_reach_cm,
        }) => {
            assert!((distance_cm - 40.0).abs() < 1e-4);
            assert!((max_reach_cm - 36.5).abs() < 1e-4);
        }
        other => panic!("{other:?}"),
    }
    let msg = arm
        .solve(Target::new(40.0, 0.0, 11.0))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("40.00 cm") && msg.contains("36.50 cm"),
        "{msg}"
    );
}

#[test]
fn too_close_to_the_shoulder() {
    let arm = Arm::paper();
    // 2 cm from the shoulder: the elbow (±90°) cannot fold that tight.
    match arm.solve(Target::new(2.0, 0.0, 11.0)) {
        Err(IkError::TooClose {
            distance_cm,
            min_reach_cm,
        }) => {
            assert!((distance_cm - 2.0).abs() < 1e-4);
            // √(12² + 12²) − 12.5
            assert!(
                (min_reach_cm - (288f32.sqrt() - 12.5)).abs() < 1e-3,
                "{min_reach_cm}"
            );
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn non_finite_and_huge_inputs() {
    let arm = Arm::paper();
    for v in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        assert_eq!(
            arm.solve(Target::new(v, 0.0, 20.0)),
            Err(IkError::NotFinite)
        );
        assert_eq!(
            arm.solve(Target::new(10.0, v, 20.0)),
            Err(IkError::NotFinite)
        );
        assert_eq!(
            arm.solve(Target::new(10.0, 0.0, v)),
            Err(IkError::NotFinite)
        );
        let t = Target::new(10.0, 0.0, 20.0).with_pitch(PitchPolicy::Fixed(v));
        assert_eq!(arm.solve(t), Err(IkError::NotFinite));
    }
    for t in [
        Target::new(1e30, 0.0, 0.0),
        Target::new(0.0, -1e30, 0.0),
        Target::new(1e30, 1e30, 1e30),
    ] {
        assert!(
            matches!(arm.solve(t), Err(IkError::OutOfReach { .. })),
            "{t:?}"
        );
    }
}

#[test]
fn fixed_pitch_that_cannot_reach() {
    let arm = Arm::paper();
    // 30 cm out at shoulder height: pointing straight down leaves the wrist 32.5 cm away (> 24).
    let t = Target::new(30.0, 0.0, 11.0).with_pitch(PitchPolicy::fixed_degrees(-90.0));
    match arm.solve(t) {
        Err(IkError::PitchInfeasible { nearest, .. }) => {
            // Straight down is out; the nearest reaching pitch still points downward, and reaches.
            assert!(
                nearest < 0.0 && nearest > (-90f32).to_radians(),
                "{nearest}"
            );
            let s = arm
                .solutions(t.with_pitch(PitchPolicy::Fixed(nearest)))
                .unwrap();
            assert_close3(
                arm.tip(&s.candidates[0].solution.joints),
                [30.0, 0.0, 11.0],
                1e-3,
            );
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn fixed_pitch_inside_the_folded_band() {
    let arm = Arm::paper();
    // Pointing the hand straight at a nearby target would fold the wrist onto the shoulder.
    let t = Target::new(5.0, -10.0, 30.0).with_pitch(PitchPolicy::fixed_degrees(60.0));
    match arm.solve(t) {
        Err(IkError::PitchInfeasible { nearest, .. }) => {
            let s = arm
                .solutions(t.with_pitch(PitchPolicy::Fixed(nearest)))
                .unwrap();
            assert_close3(
                arm.tip(&s.candidates[0].solution.joints),
                [5.0, -10.0, 30.0],
                1e-3,
            );
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn joint_limit_names_the_joint() {
    let mut arm = Arm::paper();
    // A base that turns only ±30°: a target at 90° is out of its range facing it or reaching over.
    arm.limits[0] = ik_core::JointLimit::from_degrees(-30.0, 30.0);
    match arm.solve(Target::new(0.0, 20.0, 20.0)) {
        Err(IkError::JointLimit { joint, .. }) => assert_eq!(joint, Joint::Base),
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_base_no_branch_can_reach_is_the_reason_whatever_the_other_joints_need() {
    // The base held at 30°: the target straight ahead needs 0° (or 180° reaching over), which
    // no pitch changes. The wrist would also break its limit on the least-bad pose, and by more
    // radians, but it is not what blocks the target.
    let mut arm = Arm::paper();
    arm.limits[0] = JointLimit::from_degrees(30.0, 30.0);
    arm.calibration.channels[0] = ServoChannel::standard(1500.0);
    arm.home.joints = Joints::from_degrees([30.0, 90.0, 0.0, 0.0]);
    arm.validate().unwrap();
    for pitch in [PitchPolicy::auto(), PitchPolicy::fixed_degrees(-45.0)] {
        match arm.solve(Target::new(20.0, 0.0, 15.0).with_pitch(pitch)) {
            Err(IkError::JointLimit { joint, angle, .. }) => {
                assert_eq!(joint, Joint::Base, "{pitch:?}");
                assert_close_deg(angle, 0.0, 1e-3);
            }
            other => panic!("{pitch:?}: {other:?}"),
        }
    }
    // A target the held base faces still solves.
    let facing = Target::new(
        20.0 * 30f32.to_radians().cos(),
        20.0 * 30f32.to_radians().sin(),
        15.0,
    );
    assert!(arm.solve(facing).is_ok());
}

/// A short hand (3.5 cm) at full reach with a nearly straight elbow: the pose's own pitch sits on
/// the fixed-pitch window's edge, and the window's formula rounds by more than 1e-6 there (it
/// scales with dist/L3 ≈ 12). Found by `random_arms_fixed_pitch_round_trip`.
#[test]
fn a_short_hand_at_full_reach_solves_at_its_own_pitch() {
    let mut arm = Arm::paper();
    (arm.base_height, arm.l1, arm.l2, arm.l3) = (1.196_906_9, 16.8217, 21.322_512, 3.536_839_5);
    arm.limits[..4].copy_from_slice(&[
        JointLimit {
            min: -0.197_033_17,
            max: 1.557_116_2,
        },
        JointLimit {
            min: -0.168_655_04,
            max: 1.926_612_3,
        },
        JointLimit {
            min: -0.149_832_9,
            max: 1.552_182_7,
        },
        JointLimit {
            min: -0.954_645_4,
            max: 0.635_766,
        },
    ]);
    arm.home.joints = Joints::new(0.0, 0.0, 0.0, 0.0);
    for j in [
        Joints::new(0.0, 0.0, 0.000_476_988_15, 0.439_831_82),
        Joints::new(1.17, -0.05, 0.000_3, -0.6),
        Joints::new(0.3, 0.2, 0.0, 0.1),
    ] {
        let tip = arm.tip(&j);
        let pitch = arm.tool_pitch(&j);
        let t = Target::new(tip[0], tip[1], tip[2]).with_pitch(PitchPolicy::Fixed(pitch));
        let s = arm
            .solve(t)
            .unwrap_or_else(|e| panic!("{j:?}: tip {tip:?} pitch {pitch}: {e}"));
        assert_close3(arm.tip(&s.joints), tip, 1e-4);
    }
}

/// `solve_columns` over equal-length targets into fresh columns.
struct Batch {
    /// Base, shoulder, elbow, wrist pitch, one entry per target.
    columns: [Vec<f32>; 4],
    status: Vec<ik_core::BatchStatus>,
    solved: usize,
}

impl Batch {
    fn solve(solver: &Solver, policy: PitchPolicy, xs: &[f32], ys: &[f32], zs: &[f32]) -> Self {
        let n = xs.len();
        let mut columns: [Vec<f32>; 4] = std::array::from_fn(|_| vec![0.0; n]);
        let mut status = vec![ik_core::BatchStatus::NotFinite; n];
        let [b, s, e, w] = &mut columns;
        let out = ik_core::JointColumns {
            base: b,
            shoulder: s,
            elbow: e,
            wrist_pitch: w,
            status: &mut status,
        };
        let solved = solver.solve_columns(policy, xs, ys, zs, out).unwrap();
        Self {
            columns,
            status,
            solved,
        }
    }

    fn joints(&self, i: usize) -> Joints {
        let [b, s, e, w] = &self.columns;
        Joints::new(b[i], s[i], e[i], w[i])
    }
}

/// A target near full reach and low, where the shoulder's best is −0.04° against its 0° limit:
/// every fixed pitch from −26.8° to −25.4° passes the limit check (within its 1e-3 rad slack), so
/// auto must solve it too, and the batch must agree. Found by `auto_pitch_is_the_nearest`.
#[test]
fn a_target_in_limits_only_within_the_slack_is_found_by_auto() {
    let arm = Arm::paper();
    let (x, y, z) = (33.9837, -1.059_799_7, 0.211_864_68);
    for p in [-26.5, -26.0, -25.5] {
        let fixed = arm.solve(Target::new(x, y, z).with_pitch(PitchPolicy::fixed_degrees(p)));
        assert!(fixed.is_ok(), "fixed {p}°: {fixed:?}");
    }
    for pref in [-40.9, 0.0, -90.0] {
        let policy = PitchPolicy::auto_preferring_degrees(pref);
        let auto = arm
            .solve(Target::new(x, y, z).with_pitch(policy))
            .unwrap_or_else(|e| panic!("auto preferring {pref}°: {e}"));
        assert!(within_limits(&arm, &auto.joints), "{auto:?}");
        assert_close3(arm.tip(&auto.joints), [x, y, z], 1e-4);
        let pitch = auto.pitch.to_degrees();
        assert!((-27.0..=-25.2).contains(&pitch), "auto pitch {pitch}°");
        let batch = Batch::solve(&Solver::new(&arm), policy, &[x], &[y], &[z]);
        assert_eq!(batch.solved, 1);
        assert_eq!(batch.joints(0), auto.joints);
    }
}

#[test]
fn batch_matches_scalar() {
    let arm = Arm::paper();
    let solver = Solver::new(&arm);
    // Not a whole number of lane blocks: the last block is partial.
    let n = 4093;
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    let mut zs = Vec::new();
    let mut seed = 12345u32;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 17;
        seed ^= seed << 5;
        seed as f32 / u32::MAX as f32
    };
    for _ in 0..n {
        xs.push(next() * 80.0 - 40.0);
        ys.push(next() * 80.0 - 40.0);
        zs.push(next() * 60.0 - 5.0);
    }
    // The odd ones: NaN, infinities, huge, on the base axis, a hair off it.
    let odd = [
        (f32::NAN, 0.0, 20.0),
        (f32::INFINITY, 0.0, 20.0),
        (0.0, f32::NEG_INFINITY, 20.0),
        (1e30, 0.0, 0.0),
        (0.0, 0.0, 30.0),
        (0.0, 0.0, 47.5),
        (1e-6, 0.0, 30.0),
        (0.0, 0.0, 11.0),
    ];
    for (i, (x, y, z)) in odd.into_iter().enumerate() {
        (xs[7 + 13 * i], ys[7 + 13 * i], zs[7 + 13 * i]) = (x, y, z);
    }
    // And in the partial block: on the base axis (the scalar solver's), NaN.
    (xs[n - 3], ys[n - 3], zs[n - 3]) = (0.0, 0.0, 30.0);
    (xs[n - 2], ys[n - 2], zs[n - 2]) = (f32::NAN, 0.0, 20.0);
    for policy in [
        PitchPolicy::auto(),
        PitchPolicy::auto_preferring_degrees(30.0),
        PitchPolicy::fixed_degrees(-45.0),
        PitchPolicy::fixed_degrees(0.0),
    ] {
        let batch = Batch::solve(&solver, policy, &xs, &ys, &zs);
        let solved = batch.solved;
        assert!(solved > n / 20 && solved < n, "{policy:?}: {solved}");
        let Batch {
            columns,
            status: st,
            ..
        } = batch;
        let [b, s, e, w] = columns;
        for i in 0..n {
            match arm.solve(Target::new(xs[i], ys[i], zs[i]).with_pitch(policy)) {
                Ok(sol) => {
                    assert_eq!(st[i], ik_core::BatchStatus::Solved, "{policy:?} target {i}");
                    let got = Joints::new(b[i], s[i], e[i], w[i]);
                    // The kernel runs the scalar solver's arithmetic in the same order: bit for bit.
                    assert_eq!(got, sol.joints, "{policy:?} target {i}");
                }
                Err(err) => {
                    assert_eq!(
                        st[i],
                        ik_core::BatchStatus::from_error(&err),
                        "{policy:?} target {i}"
                    );
                    assert!(b[i].is_nan());
                }
            }
        }
    }
}

/// Whole blocks of targets on the edge of the reach, at relative distances from −3e-4 to +1e-3
/// of it (the batch passes by the kernel for blocks certainly beyond, with a margin of 1e-4), and
/// blocks beyond it with one odd lane (NaN, infinite, huge, on the base axis, a hair off it), all
/// as the scalar solver decides them, bit for bit; and the next, reachable block still solved.
#[test]
fn whole_blocks_at_the_edge_of_the_reach_are_the_scalar_solvers() {
    let arm = Arm::paper();
    let solver = Solver::new(&arm);
    let reach = arm.max_reach();
    let mut seed = 0x1234_5678u32;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 17;
        seed ^= seed << 5;
        seed as f32 / u32::MAX as f32
    };
    let (mut xs, mut ys, mut zs) = (vec![], vec![], vec![]);
    let mut push = |[x, y, z]: [f32; 3]| {
        xs.push(x);
        ys.push(y);
        zs.push(z);
    };
    // Up and out, where the arm held straight is within its limits: at the reach itself the
    // lanes solve, so a block wrongly called out of reach loses them.
    let mut about_shoulder = |d: f32| {
        let yaw = (next() * 2.0 - 1.0) * 1.4;
        let up = (10.0 + 60.0 * next()).to_radians();
        [
            d * up.cos() * yaw.cos(),
            d * up.cos() * yaw.sin(),
            arm.base_height + d * up.sin(),
        ]
    };
    let edges = [
        -3e-4, -1e-4, -3e-5, -1e-5, -1e-6, 0.0, 1e-6, 1e-5, 3e-5, 6e-5, 9e-5, 1e-4, 1.2e-4, 2e-4,
        1e-3,
    ];
    let mut blocks = vec![];
    for &e in &edges {
        for _ in 0..4 {
            blocks.push(
                (0..8)
                    .map(|_| about_shoulder(reach * (1.0 + e)))
                    .collect::<Vec<_>>(),
            );
        }
    }
    let odd = [
        [f32::NAN, 0.0, 20.0],
        [f32::INFINITY, 0.0, 20.0],
        [0.0, f32::NEG_INFINITY, 20.0],
        [1e20, 0.0, 0.0],
        [0.0, 0.0, arm.base_height + 2.0 * reach],
        [5e-5, 0.0, arm.base_height - 1.5 * reach],
    ];
    for o in odd {
        for at in [0, 3, 7] {
            let mut b: Vec<_> = (0..8).map(|_| about_shoulder(reach * 1.5)).collect();
            b[at] = o;
            blocks.push(b);
        }
    }
    // A reachable block after each beyond one: solved as ever.
    for b in blocks {
        for t in b {
            push(t);
        }
        for _ in 0..8 {
            push(about_shoulder(reach * 0.7));
        }
    }
    // A partial block at the end, beyond the reach.
    for _ in 0..5 {
        push(about_shoulder(reach * 1.5));
    }
    let n = xs.len();
    for policy in [PitchPolicy::auto(), PitchPolicy::fixed_degrees(0.0)] {
        let batch = Batch::solve(&solver, policy, &xs, &ys, &zs);
        let (mut solved, mut beyond) = (0, 0);
        for i in 0..n {
            let want = arm.solve(Target::new(xs[i], ys[i], zs[i]).with_pitch(policy));
            match want {
                Ok(sol) => {
                    assert_eq!(
                        batch.status[i],
                        ik_core::BatchStatus::Solved,
                        "{policy:?} {i}"
                    );
                    assert_eq!(batch.joints(i), sol.joints, "{policy:?} {i}");
                    solved += 1;
                }
                Err(e) => {
                    let status = ik_core::BatchStatus::from_error(&e);
                    assert_eq!(batch.status[i], status, "{policy:?} {i}: {e}");
                    assert!(batch.joints(i).to_array().iter().all(|j| j.is_nan()));
                    beyond += usize::from(status == ik_core::BatchStatus::OutOfReach);
                }
            }
        }
        assert_eq!(batch.solved, solved, "{policy:?}");
        // Both sides of the edge are there: lanes at the reach solve, the rest are beyond it.
        // (Half the targets are the reachable blocks, fewer of them in reach of a level hand.)
        assert!(
            solved > n / 5 && beyond > n / 4,
            "{policy:?}: {solved} solved, {beyond} beyond"
        );
    }
}

#[test]
fn batch_rejects_mismatched_columns() {
    let solver = Solver::new(&Arm::paper());
    let (mut b, mut s, mut e, mut w) = (vec![0.0; 3], vec![0.0; 3], vec![0.0; 3], vec![0.0; 2]);
    let mut st = vec![ik_core::BatchStatus::Solved; 3];
    let out = ik_core::JointColumns {
        base: &mut b,
        shoulder: &mut s,
        elbow: &mut e,
        wrist_pitch: &mut w,
        status: &mut st,
    };
    let err = solver.solve_columns(PitchPolicy::auto(), &[1.0; 3], &[1.0; 3], &[1.0; 3], out);
    assert_eq!(
        err,
        Err(ik_core::LengthMismatch {
            expected: 3,
            found: 2
        })
    );
    assert_eq!(b, vec![0.0; 3]);
}

/// Checks `solve_columns` against `solve` target by target: the same status, and bit for bit the
/// same joints when solved.
fn assert_batch_is_scalar(
    arm: &Arm,
    policy: PitchPolicy,
    xs: &[f32],
    ys: &[f32],
    zs: &[f32],
) -> Result<(), TestCaseError> {
    let batch = Batch::solve(&Solver::new(arm), policy, xs, ys, zs);
    for i in 0..xs.len() {
        let t = Target::new(xs[i], ys[i], zs[i]).with_pitch(policy);
        match arm.solve(t) {
            Ok(sol) => {
                prop_assert_eq!(batch.status[i], ik_core::BatchStatus::Solved, "{:?}", t);
                prop_assert_eq!(batch.joints(i), sol.joints, "{:?}", t);
            }
            Err(e) => {
                prop_assert_eq!(
                    batch.status[i],
                    ik_core::BatchStatus::from_error(&e),
                    "{:?}",
                    t
                );
                prop_assert!(batch.columns[0][i].is_nan());
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    /// The batch's lane kernel and its lane search (auto pitch, no branch within the limits at
    /// the reaching pitch) against the scalar solver on random valid arms: 96 targets each, the
    /// tips of random in-limit poses and random points around the arm, with a random preferred
    /// pitch and a random fixed pitch.
    #[test]
    fn random_arms_batch_matches_scalar(
        arm in random_arm(),
        unit in proptest::collection::vec((0.0f32..=1.0, 0.0f32..=1.0, 0.0f32..=1.0, 0.0f32..=1.0), 96),
        preferred in -180.0f32..180.0,
        fixed in -180.0f32..180.0,
    ) {
        let l = arm.limits;
        let reach = arm.max_reach();
        let (mut xs, mut ys, mut zs) = (vec![], vec![], vec![]);
        for (i, &(a, b, c, d)) in unit.iter().enumerate() {
            let p = if i % 3 == 2 {
                [(2.0 * a - 1.0) * reach, (2.0 * b - 1.0) * reach, arm.base_height + (2.0 * c - 1.0) * reach]
            } else {
                let at = |q: usize, u: f32| l[q].min + u * (l[q].max - l[q].min);
                arm.tip(&Joints::new(at(0, a), at(1, b), at(2, c), at(3, d)))
            };
            xs.push(p[0]);
            ys.push(p[1]);
            zs.push(p[2]);
        }
        for policy in [
            PitchPolicy::auto(),
            PitchPolicy::auto_preferring_degrees(preferred),
            PitchPolicy::fixed_degrees(fixed),
        ] {
            assert_batch_is_scalar(&arm, policy, &xs, &ys, &zs)?;
        }
    }
}

/// A pitch policy that is not finite makes every target `NotFinite`, in the batch as in `solve`.
#[test]
fn batch_with_a_pitch_not_finite_reports_it() {
    let arm = Arm::paper();
    let (xs, ys, zs) = ([20.0, 0.0, 15.0], [5.0, 20.0, -3.0], [10.0, 20.0, 30.0]);
    for p in [f32::NAN, f32::INFINITY] {
        for policy in [PitchPolicy::Fixed(p), PitchPolicy::Auto { preferred: p }] {
            assert_batch_is_scalar(&arm, policy, &xs, &ys, &zs).unwrap();
            let batch = Batch::solve(&Solver::new(&arm), policy, &xs, &ys, &zs);
            assert_eq!(batch.solved, 0, "{policy:?}");
        }
    }
}
