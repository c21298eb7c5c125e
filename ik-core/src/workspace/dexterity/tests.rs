//! The exact pitch sets against a brute-force sweep of fixed pitches, on the paper's arm and on
//! random valid arms, and the cases a sweep cannot see (one pitch, none, the shoulder).

use std::vec;

use proptest::prelude::*;
use proptest::strategy::ValueTree;

use super::*;
use crate::arm::{Arm, JointLimit};
use crate::joints::{Joints, Pose};
use crate::kinematics::target::{PitchPolicy, Target};
use crate::math::deg;
use crate::servo::{Calibration, ServoChannel};

/// The sweep's step: 0.1°, 3600 pitches a turn.
const SWEEP_STEP_DEG: f32 = 0.1;
const SWEEP_SAMPLES: usize = 3600;

/// How far (rad) a sampled pitch may lie from an end of the exact set and still disagree with
/// the solver there: one sweep step. A sweep places an end no closer than its step, so this is
/// the most it can check; the test asks more than that of each end — every sample, on either side
/// of it, agrees beyond one step.
const END_TOLERANCE_RAD: f32 = SWEEP_STEP_DEG * (PI / 180.0);

/// Whether the solver reaches `point` at the fixed pitch `pitch` (rad) within the limits.
fn solver_reaches(solver: &Solver, point: [f32; 3], pitch: f32) -> bool {
    let target = Target {
        x: point[0],
        y: point[1],
        z: point[2],
        pitch: PitchPolicy::Fixed(pitch),
    };
    solver.solve_near(target, &solver.arm().home.joints).is_ok()
}

/// What a sweep found against the exact set.
#[derive(Debug, Default)]
struct Agreement {
    /// Samples where the solver and the set disagree.
    disagreements: usize,
    /// The farthest such sample from an end of the set (rad); infinite when the set has no end.
    worst: f32,
}

/// Sweeps the turn every 0.1° with the solver's fixed pitch and compares with `set`.
fn sweep(solver: &Solver, point: [f32; 3], set: &PitchSet) -> Agreement {
    let mut a = Agreement::default();
    for k in 0..SWEEP_SAMPLES {
        let pitch = deg(-180.0 + SWEEP_STEP_DEG * k as f32);
        if solver_reaches(solver, point, pitch) == set.contains(pitch) {
            continue;
        }
        a.disagreements += 1;
        let to_end = set
            .intervals()
            .iter()
            .flat_map(|i| [i.min, i.max])
            .map(|e| wrap_angle(pitch - e).abs())
            .fold(f32::INFINITY, f32::min);
        a.worst = a.worst.max(to_end);
    }
    a
}

/// Every property of one point's set: the sweep agrees beyond [`END_TOLERANCE_RAD`] of its ends;
/// the solver reaches at every interval's middle; the intervals are ordered, disjoint, within
/// [−π, π] and at most [`PitchSet::CAPACITY`]; a reach error means the sweep finds nothing.
fn check_point(arm: &Arm, point: [f32; 3]) -> Result<(), TestCaseError> {
    let solver = Solver::new(arm);
    let set = match solver.pitch_set(point) {
        Ok(set) => set,
        Err(e) => {
            let any = (0..SWEEP_SAMPLES)
                .any(|k| solver_reaches(&solver, point, deg(-180.0 + SWEEP_STEP_DEG * k as f32)));
            prop_assert!(!any, "{point:?}: {e}, yet the sweep reaches");
            return Ok(());
        }
    };
    let intervals = set.intervals();
    prop_assert!(intervals.len() <= PitchSet::CAPACITY);
    for (i, iv) in intervals.iter().enumerate() {
        prop_assert!(-PI <= iv.min && iv.min <= iv.max && iv.max <= PI, "{iv:?}");
        if let Some(next) = intervals.get(i + 1) {
            prop_assert!(iv.max < next.min, "{intervals:?} overlap");
        }
        if iv.width() > 0.0 {
            let mid = 0.5 * (iv.min + iv.max);
            prop_assert!(
                solver_reaches(&solver, point, mid),
                "{arm:?} {point:?}: {iv:?}'s middle {mid} does not reach"
            );
        }
    }
    prop_assert!((0.0..=2.0 * PI + 1e-5).contains(&set.width()));
    let a = sweep(&solver, point, &set);
    prop_assert!(
        a.worst <= END_TOLERANCE_RAD,
        "{arm:?} {point:?}: {} samples disagree, one {}° from the nearest end of {intervals:?}",
        a.disagreements,
        a.worst.to_degrees()
    );
    Ok(())
}

/// One joint's range (°): `width` wide, placed at `at` (0 to 1) within `natural`; and a servo
/// that spans it with 1900 µs centred on 1500 µs.
fn joint(natural: (f32, f32), width: f32, at: f32) -> (JointLimit, ServoChannel) {
    let min = natural.0 + at * (natural.1 - natural.0 - width);
    let max = min + width;
    let us_per_deg = 1900.0 / width;
    let servo = ServoChannel {
        pulse_at_zero_us: 1500.0 - us_per_deg * 0.5 * (min + max),
        us_per_deg,
        reversed: false,
        min_us: 500.0,
        max_us: 2500.0,
    };
    (JointLimit::from_degrees(min, max), servo)
}

/// A random arm that [`Arm::validate`] accepts: base height 0–20 cm, links 3–30 cm; the base's
/// range 30° to a full turn, the shoulder's, elbow's and wrist's 40°–180° anywhere in their
/// natural ranges (narrow ranges cut the pitch sets into several intervals); home within them.
fn random_arm() -> impl Strategy<Value = Arm> {
    let lengths = (0.0f32..=20.0, 3.0f32..=30.0, 3.0f32..=30.0, 3.0f32..=30.0);
    let widths = (
        30.0f32..=360.0,
        40.0f32..=180.0,
        40.0f32..=180.0,
        40.0f32..=180.0,
    );
    let places = proptest::array::uniform4(0.0f32..=1.0);
    let home = proptest::array::uniform4(0.0f32..=1.0);
    (lengths, widths, places, home).prop_map(|((d0, l1, l2, l3), (w0, w1, w2, w3), at, home)| {
        let js = [
            joint((-180.0, 180.0), w0, at[0]),
            joint((-30.0, 210.0), w1, at[1]),
            joint((-170.0, 170.0), w2, at[2]),
            joint((-170.0, 170.0), w3, at[3]),
            joint((-90.0, 90.0), 180.0, 0.0),
            joint((0.0, 90.0), 90.0, 0.0),
        ];
        let limits = js.map(|(l, _)| l);
        let inside = |i: usize| limits[i].min + home[i] * (limits[i].max - limits[i].min);
        let arm = Arm {
            base_height: d0,
            l1,
            l2,
            l3,
            limits,
            calibration: Calibration {
                channels: js.map(|(_, s)| s),
            },
            home: Pose::new(
                Joints::new(inside(0), inside(1), inside(2), inside(3)),
                0.0,
                deg(45.0),
            ),
            sag: crate::arm::Sag::NONE,
        };
        arm.validate()
            .unwrap_or_else(|e| panic!("the strategy made an invalid arm ({e}): {arm:?}"));
        arm
    })
}

/// A point for `arm`: the tip of a random pose within its limits (reachable, often at many
/// pitches), or anywhere in the cube of its reach (often at none).
fn point_for(arm: Arm) -> impl Strategy<Value = [f32; 3]> {
    let l = arm.limits;
    let pose = (
        l[0].min..=l[0].max,
        l[1].min..=l[1].max,
        l[2].min..=l[2].max,
        l[3].min..=l[3].max,
    )
        .prop_map(move |(a, b, c, d)| arm.tip(&Joints::new(a, b, c, d)));
    let reach = arm.max_reach();
    let anywhere = proptest::array::uniform3(-1.0f32..=1.0)
        .prop_map(move |[u, v, w]| [u * reach, v * reach, arm.base_height + w * reach]);
    prop_oneof![pose, anywhere]
}

proptest! {
    // Each case sweeps 3600 fixed pitches.
    #![proptest_config(ProptestConfig { cases: 600, ..ProptestConfig::default() })]

    /// Random valid arms, random points: the exact set and the 0.1° sweep agree (see
    /// `check_point`).
    #[test]
    fn random_arms_agree_with_a_sweep(
        (arm, point) in random_arm().prop_flat_map(|arm| (Just(arm), point_for(arm))),
    ) {
        check_point(&arm, point)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    /// Random valid arms, points on or next to the base axis (where the yaw is the home's) and
    /// within a millimetre of the shoulder (where ψ is barely defined): the same agreement.
    #[test]
    fn random_arms_agree_on_the_axis_and_at_the_shoulder(
        (arm, [u, v, w], on_axis) in random_arm().prop_flat_map(|arm| {
            (Just(arm), proptest::array::uniform3(-1.0f32..=1.0), any::<bool>())
        }),
    ) {
        let point = if on_axis {
            [u * 1e-3, v * 1e-3, arm.base_height + w * arm.max_reach()]
        } else {
            [u * 0.1, v * 0.1, arm.base_height + w * 0.1]
        };
        check_point(&arm, point)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    /// The paper's arm, points over its reach: the same agreement.
    /// Judging a pitch clearly outside the limits by the clear test instead of in full changes no
    /// set, to the bit: random valid arms, random points.
    #[test]
    fn the_clear_test_changes_no_set(
        (arm, point) in random_arm().prop_flat_map(|arm| (Just(arm), point_for(arm))),
    ) {
        let solver = Solver::new(&arm);
        let geometry = LimitGeometry::widened(&arm, LIMIT_SLACK);
        let fast = solver.pitch_set_with::<true>(&geometry, point);
        let full = solver.pitch_set_with::<false>(&geometry, point);
        fn bits(r: &Result<PitchSet, IkError>) -> Result<vec::Vec<(u32, u32)>, IkError> {
            r.map(|s| {
                s.intervals()
                    .iter()
                    .map(|i| (i.min.to_bits(), i.max.to_bits()))
                    .collect()
            })
        }
        prop_assert_eq!(bits(&fast), bits(&full), "{:?} at {:?}", arm, point);
    }

    #[test]
    fn paper_arm_agrees_with_a_sweep(point in point_for(Arm::paper())) {
        check_point(&Arm::paper(), point)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 5_000, ..ProptestConfig::default() })]

    /// A pose within the limits reaches its own tip at its own pitch, so that pitch is in the
    /// tip's set, or within 1e-4 rad of an end for a pose on a limit boundary: f32 rounding of the
    /// pose's pitch and of the boundary, which a nearly straight elbow amplifies to about 1e-4 rad
    /// (`kinematics/inverse.rs`, the nudges). Seen: 5e-7 rad.
    #[test]
    fn a_pose_s_own_pitch_is_in_its_tip_s_set(
        (arm, j) in random_arm().prop_flat_map(|arm| {
            let l = arm.limits;
            let joints = (
                l[0].min..=l[0].max,
                l[1].min..=l[1].max,
                l[2].min..=l[2].max,
                l[3].min..=l[3].max,
            )
                .prop_map(|(a, b, c, d)| Joints::new(a, b, c, d));
            (Just(arm), joints)
        }),
    ) {
        let tip = arm.tip(&j);
        prop_assume!(tip[0].hypot(tip[1]) > 1e-2, "on the base axis the yaw is the home's");
        let pitch = arm.tool_pitch(&j);
        let set = Solver::new(&arm).pitch_set(tip).unwrap();
        let near = |end: f32| wrap_angle(pitch - end).abs() < 1e-4;
        let near_end = set.intervals().iter().any(|i| near(i.min) || near(i.max));
        prop_assert!(
            set.contains(pitch) || near_end,
            "{arm:?} {j:?}: pitch {pitch} not in {set:?}"
        );
    }
}

/// Straight out at shoulder height at full reach (shoulder, elbow and wrist at 0°, all within the
/// paper arm's limits): the only pitch is 0. The width is 0 to f32 rounding of the shell's
/// radius (cos δ_hi one ulp under 1 gives δ_hi = √(2·6e-8) ≈ 3.5e-4 rad), and the point is
/// reachable — not the empty set.
#[test]
fn a_point_on_the_outer_shell_is_reached_at_one_pitch() {
    let arm = Arm::paper();
    let solver = Solver::new(&arm);
    for point in [
        [arm.max_reach(), 0.0, arm.base_height],
        arm.tip(&Joints::from_degrees([30.0, 50.0, 0.0, 0.0])),
    ] {
        let set = solver.pitch_set(point).unwrap();
        assert!(!set.is_empty(), "{point:?}");
        assert_eq!(set.intervals().len(), 1, "{set:?}");
        assert!(set.width() <= 1e-3, "{set:?}");
        let only = set.intervals()[0].min;
        assert!(solver_reaches(&solver, point, only));
        for off in [-0.5f32, 0.5] {
            assert!(!solver_reaches(&solver, point, only + deg(off)));
        }
    }
    // Exactly on the shell's number the window is the single pitch ψ = 0: width exactly 0.
    let set = solver
        .pitch_set([arm.max_reach(), 0.0, arm.base_height])
        .unwrap();
    assert_eq!(set.width(), 0.0, "{set:?}");
    assert!(set.intervals()[0].min.abs() < 1e-6);
}

/// Beyond reach: the reason. Within reach but with the base unable to face it either way: the
/// empty set, and no fixed pitch reaches.
#[test]
fn an_unreachable_point_has_no_pitch() {
    let arm = Arm::paper();
    let solver = Solver::new(&arm);
    assert!(matches!(
        solver.pitch_set([40.0, 0.0, 11.0]),
        Err(IkError::OutOfReach { .. })
    ));
    assert!(matches!(
        solver.pitch_set([f32::NAN, 0.0, 0.0]),
        Err(IkError::NotFinite)
    ));
    let mut narrow = arm;
    narrow.limits[0] = JointLimit::from_degrees(-30.0, 30.0);
    let solver = Solver::new(&narrow);
    let point = [0.0, 20.0, 11.0];
    let set = solver.pitch_set(point).unwrap();
    assert!(set.is_empty() && set.width() == 0.0);
    assert_eq!(sweep(&solver, point, &set).disagreements, 0);
}

/// Behind the paper arm's base (±90°) only reaching over works: the set is that branch's, and
/// agrees with the sweep.
#[test]
fn reaching_over_counts() {
    let arm = Arm::paper();
    let solver = Solver::new(&arm);
    let point = [-15.0, 0.0, 20.0];
    let set = solver.pitch_set(point).unwrap();
    assert!(set.width() > deg(10.0), "{set:?}");
    let a = sweep(&solver, point, &set);
    assert!(a.worst <= END_TOLERANCE_RAD, "{a:?}");
}

/// At the shoulder itself every pitch puts the wrist L3 away, and the shoulder's range alone
/// bounds the pitch: the cuts there come from θ2 = φ + θ2(0).
#[test]
fn at_the_shoulder_the_shoulder_range_bounds_the_pitch() {
    // A hand within the elbow's reach of the shoulder, and a wrist range wide enough for the
    // fixed θ4 = ±146.5° there (the paper's ±90° rules every pitch out: then the set is empty).
    let mut arm = Arm::paper();
    arm.l3 = 20.0;
    let solver = Solver::new(&arm);
    let point = [0.0, 0.0, arm.base_height];
    assert!(solver.pitch_set(point).unwrap().is_empty());
    assert_eq!(sweep(&solver, point, &PitchSet::EMPTY).disagreements, 0);
    arm.limits[3] = JointLimit::from_degrees(-160.0, 160.0);
    let solver = Solver::new(&arm);
    let point = [0.0, 0.0, arm.base_height];
    let set = solver.pitch_set(point).unwrap();
    assert!(!set.is_empty());
    let a = sweep(&solver, point, &set);
    assert!(a.worst <= END_TOLERANCE_RAD, "{a:?} {set:?}");
}

/// Over 3000 seeded random arms and points (the same every run): the sweep's agreement, and the
/// most intervals in one set — every interval starts at −π or at a cut, so at most 29 (the
/// capacity); some sets have several. Prints the figures (`--nocapture`).
#[test]
fn seeded_cases_agree_and_stay_within_capacity() {
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let strategy = random_arm().prop_flat_map(|arm| (Just(arm), point_for(arm)));
    let (mut cases, mut reached, mut several, mut most) = (0, 0, 0, 0);
    let (mut disagreements, mut worst) = (0, 0.0f32);
    for _ in 0..3000 {
        let (arm, point) = strategy.new_tree(&mut runner).unwrap().current();
        let solver = Solver::new(&arm);
        let set = solver.pitch_set(point).unwrap_or(PitchSet::EMPTY);
        let a = sweep(&solver, point, &set);
        cases += 1;
        reached += usize::from(!set.is_empty());
        several += usize::from(set.intervals().len() > 1);
        most = most.max(set.intervals().len());
        disagreements += a.disagreements;
        worst = worst.max(a.worst);
    }
    std::println!(
        "{cases} cases, {reached} reached, {several} with several intervals, at most {most} \
         (capacity {}); {disagreements} of {} samples disagree, at most {:.2e} rad ({:.4}°) \
         from an end",
        PitchSet::CAPACITY,
        cases * SWEEP_SAMPLES,
        worst,
        worst.to_degrees()
    );
    assert!(worst <= END_TOLERANCE_RAD);
    assert!(several > 0 && most <= PitchSet::CAPACITY);
}

/// The map holds per point what `pitch_set` gives, and a legend's summary of it.
#[test]
fn the_map_is_the_pitch_sets() {
    let arm = Arm::paper();
    let solver = Solver::new(&arm);
    let grid = PlaneGrid::vertical(0.3, arm.max_reach() + 2.0, -5.0, 50.0, [24, 16]);
    let mut status = vec![BatchStatus::Solved; grid.len()];
    let mut width = vec![0.0; grid.len()];
    let summary = solver
        .map_dexterity(
            &grid,
            DexterityMap {
                status: &mut status,
                width: &mut width,
            },
        )
        .unwrap();
    let (mut reachable, mut widest) = (0, 0.0f32);
    for j in 0..grid.size[1] {
        for i in 0..grid.size[0] {
            let k = j * grid.size[0] + i;
            match solver.pitch_set(grid.point(i, j)) {
                Ok(set) if !set.is_empty() => {
                    assert_eq!(status[k], BatchStatus::Solved);
                    assert_eq!(width[k], set.width());
                    reachable += 1;
                    widest = widest.max(set.width());
                }
                Ok(_) => assert!(status[k] == BatchStatus::JointLimit && width[k].is_nan()),
                Err(e) => assert!(status[k] == BatchStatus::from_error(&e) && width[k].is_nan()),
            }
        }
    }
    assert!(reachable > 0 && reachable < grid.len());
    assert_eq!(summary.reachable, reachable);
    assert_eq!(summary.widest, widest);
    let mut short = vec![0.0; 3];
    assert_eq!(
        solver.map_dexterity(
            &grid,
            DexterityMap {
                status: &mut status,
                width: &mut short,
            },
        ),
        Err(MapSizeMismatch {
            points: grid.len(),
            buffer: 3
        })
    );
}
