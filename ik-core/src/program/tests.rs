//! The planner's promises, checked on its 50 Hz samples: limits kept, joints arriving together,
//! lines straight, bad programs refused before they start.
//!
//! Tolerances (discretisation and f32 rounding; the limits themselves are met exactly by the
//! profiles): a joint's speed between two ticks may exceed its limit by 0.1 % plus 1e-4 rad/s,
//! its acceleration (second difference over dt²) by 0.1 % plus 5e-3 rad/s² (0.3 °/s²: four f32
//! roundings of an angle, divided by dt² = 4e-4 s²); a line's samples lie within
//! [`LINE_TOLERANCE_CM`] of the line.

use std::format;
use std::vec::Vec;

use proptest::prelude::*;

use super::*;
use crate::arm::Arm;
use crate::joints::Pose;
use crate::kinematics::inverse::Solver;
use crate::kinematics::target::{PitchPolicy, Target};
use crate::math::deg;
use crate::motion::TICK_HZ;

/// How far a line's 50 Hz samples may lie from the line (cm): FK of f32 IK.
const LINE_TOLERANCE_CM: f32 = 1e-3;
const SPEED_REL: f32 = 1e-3;
const SPEED_ABS: f32 = 1e-4;
const ACCEL_REL: f32 = 1e-3;
const ACCEL_ABS: f32 = 5e-3;
const DT: f32 = 1.0 / TICK_HZ;

fn joints(d: [f32; 6]) -> Waypoint {
    Waypoint {
        goal: Goal::Pose(Pose::from_degrees(d)),
        kind: MoveKind::Joint,
        dwell_s: 0.0,
    }
}

fn tip(x: f32, y: f32, z: f32, pitch: PitchPolicy, kind: MoveKind) -> Waypoint {
    Waypoint {
        goal: Goal::Tip {
            target: Target::new(x, y, z).with_pitch(pitch),
            wrist_roll: None,
            gripper: None,
        },
        kind,
        dwell_s: 0.0,
    }
}

fn down() -> PitchPolicy {
    PitchPolicy::fixed_degrees(-90.0)
}

/// Every 50 Hz sample of a run, the rest before and after included (the arm starts and ends
/// still), with the limits of the segment each step belongs to.
fn check_limits(tr: &Trajectory, limits: &PlanLimits) -> Result<(), TestCaseError> {
    let scale = tr.speed_scale();
    let samples: Vec<Sample> = tr.samples().collect();
    let q: Vec<[f32; 6]> = samples.iter().map(|s| s.pose.to_array()).collect();
    let n = q.len();
    let at = |k: isize| q[k.clamp(0, n as isize - 1) as usize];
    let safe = limits.safe_start();
    // A step from tick k-1 to k belongs to the segment running half a tick before k.
    let phase = |k: isize| tr.sample((k as f32 - 0.5) * DT).phase;
    for k in 0..=n as isize {
        let (a, b, c) = (at(k - 1), at(k), at(k + 1));
        let step_limits = if phase(k + 1) == Phase::SafeStart {
            &safe
        } else {
            &limits.joints
        };
        for i in 0..6 {
            // At speed scale s every speed is s times the program's, every acceleration s².
            let v = (c[i] - b[i]).abs() / DT;
            let vmax = step_limits.max_speed[i] * scale;
            prop_assert!(
                v <= vmax * (1.0 + SPEED_REL) + SPEED_ABS,
                "joint {i} at tick {k}: {v} rad/s > {vmax}"
            );
            let acc = (c[i] - 2.0 * b[i] + a[i]).abs() / (DT * DT);
            // Across a segment boundary the two sides' limits apply, the larger bounding it.
            let both_safe = phase(k) == Phase::SafeStart && phase(k + 1) == Phase::SafeStart;
            let amax = scale
                * scale
                * if both_safe {
                    safe.max_accel[i]
                } else {
                    limits.joints.max_accel[i]
                };
            prop_assert!(
                acc <= amax * (1.0 + ACCEL_REL) + ACCEL_ABS,
                "joint {i} at tick {k}: {acc} rad/s² > {amax}"
            );
        }
    }
    Ok(())
}

/// Every joint move's joints at the same fraction of their way at every tick, and all of them
/// at the target on its last tick.
fn check_together(tr: &Trajectory) -> Result<(), TestCaseError> {
    for seg in tr.segments().iter().filter(|s| s.path == Path::Joint) {
        let (a, b) = (seg.from.to_array(), seg.to.to_array());
        let ticks = (seg.duration_s() * TICK_HZ).round() as u32;
        for k in 0..=ticks {
            let p = seg.pose_at(tr.solver(), k as f32 * DT).to_array();
            let fractions: Vec<f32> = (0..6)
                .filter(|&i| (b[i] - a[i]).abs() > 1e-3)
                .map(|i| (p[i] - a[i]) / (b[i] - a[i]))
                .collect();
            let (lo, hi) = fractions
                .iter()
                .fold((f32::INFINITY, f32::NEG_INFINITY), |(l, h), f| {
                    (l.min(*f), h.max(*f))
                });
            prop_assert!(
                fractions.is_empty() || hi - lo < 1e-4,
                "tick {k}: {fractions:?}"
            );
        }
        prop_assert_eq!(seg.pose_at(tr.solver(), seg.duration_s()), seg.to);
    }
    Ok(())
}

/// Every line's 50 Hz samples within [`LINE_TOLERANCE_CM`] of it, in order along it.
fn check_lines(tr: &Trajectory, limits: &PlanLimits) -> Result<(), TestCaseError> {
    let arm = tr.solver().arm();
    for seg in tr.segments() {
        let Path::Line(line) = seg.path else { continue };
        let d: [f32; 3] = core::array::from_fn(|i| line.to[i] - line.from[i]);
        let len = line.length();
        let ticks = (seg.duration_s() * TICK_HZ).round() as u32;
        let mut last_along = -1e-3f32;
        let mut last_tip = line.from;
        for k in 0..=ticks {
            let pose = seg.pose_at(tr.solver(), k as f32 * DT);
            let p = arm.tip(&pose.joints);
            let rel: [f32; 3] = core::array::from_fn(|i| p[i] - line.from[i]);
            let along = if len > 0.0 {
                (rel[0] * d[0] + rel[1] * d[1] + rel[2] * d[2]) / len
            } else {
                0.0
            };
            // The distance to the nearest point of the line, taken directly: |rel|² − along²
            // loses the answer to f32 cancellation (19 cm out, about 0.01 cm of noise).
            let u = if len > 0.0 { along / len } else { 0.0 };
            let off = (0..3)
                .map(|i| (rel[i] - u * d[i]).powi(2))
                .sum::<f32>()
                .sqrt();
            prop_assert!(off <= LINE_TOLERANCE_CM, "tick {k}: {off} cm off the line");
            prop_assert!(
                along >= last_along - LINE_TOLERANCE_CM,
                "went back along the line"
            );
            let moved = (0..3)
                .map(|i| (p[i] - last_tip[i]).powi(2))
                .sum::<f32>()
                .sqrt();
            prop_assert!(
                moved / DT <= limits.line_speed * (1.0 + SPEED_REL) + 2.0 * LINE_TOLERANCE_CM / DT,
                "tip at {} cm/s",
                moved / DT
            );
            last_along = along;
            last_tip = p;
        }
    }
    Ok(())
}

fn in_limits_pose(arm: &Arm) -> impl Strategy<Value = Pose> + use<> {
    let l = arm.limits;
    let range = move |i: usize| l[i].min..=l[i].max;
    (range(0), range(1), range(2), range(3), range(4), range(5))
        .prop_map(|(a, b, c, d, e, f)| Pose::from_array([a, b, c, d, e, f]))
        .prop_filter("every frame well above the table", |p| {
            let arm = Arm::paper();
            arm.forward(&p.joints).frames()[1..]
                .iter()
                .all(|f| f.origin.z > 0.5)
        })
}

fn plan_limits() -> impl Strategy<Value = PlanLimits> {
    (10.0f32..200.0, 20.0f32..800.0, 1.0f32..20.0, 2.0f32..100.0)
        .prop_map(|(v, a, lv, la)| PlanLimits::uniform_degrees(v, a, lv, la))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn joint_moves_keep_their_limits_and_arrive_together(
        current in in_limits_pose(&Arm::paper()),
        poses in proptest::collection::vec(in_limits_pose(&Arm::paper()), 1..4),
        limits in plan_limits(),
        dwell in 0.0f32..0.3,
    ) {
        let arm = Arm::paper();
        let waypoints: Vec<Waypoint> = poses
            .iter()
            .map(|p| Waypoint { goal: Goal::Pose(*p), kind: MoveKind::Joint, dwell_s: dwell })
            .collect();
        match Trajectory::plan(&arm, &limits, current, &waypoints) {
            // Two poses above the table can have a joint-space path through it: refused, and
            // the point named is where.
            Err(e) => {
                prop_assert!(matches!(e.problem, Problem::Table { .. }), "{e}");
                let on_a_joint_move = matches!(e.location, Location::Path { kind: MoveKind::Joint, .. });
                prop_assert!(on_a_joint_move, "{}", e);
            }
            Ok(tr) => {
                check_limits(&tr, &limits)?;
                check_together(&tr)?;
                let last = tr.sample(tr.duration_s() + 1.0);
                prop_assert_eq!(last.pose, arm.check_limits(&poses[poses.len() - 1]).unwrap());
                prop_assert_eq!(tr.sample(0.0).pose, current);
            }
        }
    }

    #[test]
    fn lines_stay_on_the_line_and_keep_their_limits(
        a in (14.0f32..22.0, -10.0f32..10.0, 1.0f32..12.0),
        b in (14.0f32..22.0, -10.0f32..10.0, 1.0f32..12.0),
        limits in plan_limits(),
        fixed_down in any::<bool>(),
    ) {
        let arm = Arm::paper();
        let pitch = if fixed_down { down() } else { PitchPolicy::auto() };
        let waypoints = [
            tip(a.0, a.1, a.2, pitch, MoveKind::Joint),
            tip(b.0, b.1, b.2, pitch, MoveKind::Line),
        ];
        match Trajectory::plan(&arm, &limits, arm.home, &waypoints) {
            Err(e) => {
                // Out of reach somewhere, or off the branch: a reason the arm really has.
                prop_assert!(
                    matches!(e.problem, Problem::Ik(_) | Problem::BranchChange { .. } | Problem::Jump { .. }),
                    "{e}"
                );
            }
            Ok(tr) => {
                check_limits(&tr, &limits)?;
                check_lines(&tr, &limits)?;
            }
        }
    }

    #[test]
    fn a_slower_speed_scale_keeps_the_limits_and_the_path(scale in 0.1f32..=1.0) {
        let arm = Arm::paper();
        let limits = PlanLimits::default();
        let waypoints = [
            tip(18.0, -8.0, 6.0, down(), MoveKind::Joint),
            tip(18.0, 8.0, 2.0, down(), MoveKind::Line),
        ];
        let full = Trajectory::plan(&arm, &limits, arm.home, &waypoints).unwrap();
        let slow = full.clone().with_speed_scale(scale).unwrap();
        prop_assert!((slow.duration_s() - full.duration_s() / scale).abs() < 1e-3);
        check_limits(&slow, &limits)?;
        let end = slow.sample(slow.duration_s());
        prop_assert_eq!(end.pose, full.sample(full.duration_s()).pose);
    }
}

#[test]
fn the_safe_start_is_slow_however_fast_the_program() {
    let arm = Arm::paper();
    let fast = PlanLimits::uniform_degrees(400.0, 4000.0, 20.0, 100.0);
    let tr = Trajectory::plan(
        &arm,
        &fast,
        arm.home,
        &[joints([60.0, 45.0, 0.0, 0.0, 0.0, 90.0])],
    )
    .unwrap();
    let first = tr.segments()[0];
    assert_eq!(first.phase, Phase::SafeStart);
    // 60° of base at no more than 30 °/s and 60 °/s²: at least 2.5 s.
    assert!(first.duration_s() >= 2.5 - 1e-4, "{}", first.duration_s());
    let peak = tr
        .samples()
        .collect::<Vec<_>>()
        .windows(2)
        .map(|w| (w[1].pose.joints.base - w[0].pose.joints.base).abs() / DT)
        .fold(0.0f32, f32::max);
    assert!(
        peak <= deg(SAFE_START_SPEED_DPS) * (1.0 + SPEED_REL),
        "{peak}"
    );
}

#[test]
fn a_line_through_an_unreachable_point_is_refused_naming_the_waypoint() {
    let arm = Arm::paper();
    // Both ends reach straight down; the middle, (16, 0, 2), is too near the shoulder for it.
    let waypoints = [
        tip(16.0, -6.0, 2.0, down(), MoveKind::Joint),
        tip(16.0, 6.0, 2.0, down(), MoveKind::Line),
    ];
    let e = Trajectory::plan(&arm, &PlanLimits::default(), arm.home, &waypoints).unwrap_err();
    assert_eq!(e.waypoint, 1);
    assert!(matches!(e.problem, Problem::Ik(_)), "{e}");
    let Location::Path {
        kind: MoveKind::Line,
        fraction,
        point,
    } = e.location
    else {
        panic!("{e}")
    };
    assert!((0.1..0.5).contains(&fraction), "{fraction}");
    assert!(
        point[1] < 0.0 && (point[0] - 16.0).abs() < 1e-3,
        "{point:?}"
    );
    let text = format!("{e}");
    assert!(
        text.starts_with("waypoint 2, on the straight line to it,"),
        "{text}"
    );
}

#[test]
fn a_line_past_the_base_axis_is_refused_for_the_jump() {
    let arm = Arm::paper();
    // 3 mm from the base axis the base would have to turn about 19° per millimetre.
    let waypoints = [
        tip(0.3, -10.0, 25.0, PitchPolicy::auto(), MoveKind::Joint),
        tip(0.3, 10.0, 25.0, PitchPolicy::auto(), MoveKind::Line),
    ];
    let e = Trajectory::plan(&arm, &PlanLimits::default(), arm.home, &waypoints).unwrap_err();
    assert_eq!(e.waypoint, 1);
    assert!(
        matches!(e.problem, Problem::Jump { joint: crate::Joint::Base, step } if step.abs() > MAX_LINE_JOINT_STEP),
        "{e}"
    );
    let Location::Path {
        fraction, point, ..
    } = e.location
    else {
        panic!("{e}")
    };
    assert!(
        (0.4..0.55).contains(&fraction) && point[1].abs() < 1.0,
        "{e}"
    );
    // Further out, 5 cm, the same line is fine.
    let waypoints = [
        tip(5.0, -10.0, 25.0, PitchPolicy::auto(), MoveKind::Joint),
        tip(5.0, 10.0, 25.0, PitchPolicy::auto(), MoveKind::Line),
    ];
    Trajectory::plan(&arm, &PlanLimits::default(), arm.home, &waypoints).unwrap();
}

#[test]
fn a_line_that_would_change_branch_is_refused_where_it_would() {
    let arm = Arm::paper();
    // Past x = 0 the base would need more than its 90°: only reaching over the shoulder (the
    // other branch) gets there, and a straight line cannot change over on the way.
    let waypoints = [
        tip(5.0, 10.0, 30.0, PitchPolicy::auto(), MoveKind::Joint),
        tip(-5.0, 10.0, 30.0, PitchPolicy::auto(), MoveKind::Line),
    ];
    let e = Trajectory::plan(&arm, &PlanLimits::default(), arm.home, &waypoints).unwrap_err();
    assert_eq!(e.waypoint, 1);
    let Problem::BranchChange { from, to } = e.problem else {
        panic!("{e}")
    };
    assert_eq!(
        (from.name(), to.name()),
        ("front-elbow-up", "over-elbow-up")
    );
    let Location::Path {
        fraction, point, ..
    } = e.location
    else {
        panic!("{e}")
    };
    assert!(
        (0.45..0.55).contains(&fraction) && point[0].abs() < 0.2,
        "{e}"
    );
    // A joint move gets there.
    let waypoints = [
        waypoints[0],
        Waypoint {
            kind: MoveKind::Joint,
            ..waypoints[1]
        },
    ];
    Trajectory::plan(&arm, &PlanLimits::default(), arm.home, &waypoints).unwrap();
}

#[test]
fn a_move_through_the_table_is_refused_before_it_starts() {
    let arm = Arm::paper();
    // Both poses have every frame above the table (the lowest 1.8 and 1.1 cm); halfway between
    // them in joint space the tool tip is 3 cm under it.
    let waypoints = [
        joints([0.0, 0.0, -50.0, 50.0, 0.0, 90.0]),
        joints([0.0, 30.0, -50.0, -90.0, 0.0, 90.0]),
    ];
    let e = Trajectory::plan(&arm, &PlanLimits::default(), arm.home, &waypoints).unwrap_err();
    assert_eq!(e.waypoint, 1, "{e}");
    // Refused where the tip first goes under, with the deepest it would go (3.1 cm, a little
    // past halfway).
    assert!(
        matches!(e.problem, Problem::Table { frame: "tool tip", z_cm } if (-3.2..-3.0).contains(&z_cm)),
        "{e}"
    );
    assert!(
        matches!(e.location, Location::Path { kind: MoveKind::Joint, point, fraction } if point[2] < 0.0 && fraction < 0.5),
        "{e}"
    );
    // A target under the table is refused at the waypoint itself.
    let below = [tip(18.0, 0.0, -1.0, PitchPolicy::auto(), MoveKind::Joint)];
    let e = Trajectory::plan(&arm, &PlanLimits::default(), arm.home, &below).unwrap_err();
    assert_eq!(e.location, Location::Waypoint);
    assert!(
        matches!(e.problem, Problem::Table { frame: "tool tip", z_cm } if (z_cm + 1.0).abs() < 1e-3),
        "{e}"
    );
}

#[test]
fn the_plan_fits_a_buffer_without_allocating() {
    let arm = Arm::paper();
    let solver = Solver::new(&arm);
    let waypoints = [
        tip(18.0, -8.0, 6.0, down(), MoveKind::Joint),
        tip(18.0, -8.0, 2.0, down(), MoveKind::Line),
    ];
    let mut small = [Segment::default(); 4];
    let e = plan_into(
        &solver,
        &PlanLimits::default(),
        arm.home,
        &waypoints,
        &mut small,
    )
    .unwrap_err();
    assert_eq!(e.problem, Problem::Capacity { needed: 5 });
    let mut buffer = [Segment::default(); 5];
    let n = plan_into(
        &solver,
        &PlanLimits::default(),
        arm.home,
        &waypoints,
        &mut buffer,
    )
    .unwrap();
    assert_eq!(n, 2, "a safe start and a line, no dwells");
    assert!(matches!(buffer[1].path, Path::Line(_)));
    assert_eq!(buffer[1].start_s, buffer[0].end_s());
    let (index, pose) = pose_at(&solver, &buffer[..n], buffer[1].end_s() + 5.0).unwrap();
    assert_eq!((index, pose), (1, buffer[1].to));
    assert!(pose_at(&solver, &[], 0.0).is_none());
    // 112 bytes on a 64-bit host: a 64-waypoint program's 129 segments take about 14 KB.
    assert!(core::mem::size_of::<Segment>() <= 112);
}

#[cfg(feature = "program")]
mod files {
    use std::string::String;

    use super::*;
    use crate::program::file::{Program, ProgramError, ProgramFile};

    const EXAMPLES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/programs");

    fn examples() -> Vec<(String, String)> {
        let mut files: Vec<_> = std::fs::read_dir(EXAMPLES)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "json"))
            .map(|p| {
                let text = std::fs::read_to_string(&p).unwrap();
                (p.file_name().unwrap().to_string_lossy().into_owned(), text)
            })
            .collect();
        files.sort();
        files
    }

    #[test]
    fn the_example_programs_load_and_plan_on_the_default_arm() {
        let arm = Arm::default();
        let files = examples();
        assert!(files.len() >= 3, "{files:?}");
        assert!(files.iter().any(|(n, _)| n == "pick-and-place.json"));
        for (name, text) in files {
            let program = Program::from_json(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
            let tr = program
                .plan(&arm, arm.home)
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            check_limits(&tr, &program.limits).unwrap();
            check_together(&tr).unwrap();
            check_lines(&tr, &program.limits).unwrap();
            // Written back and read again: the same program.
            let file = ProgramFile::from_json(&text).unwrap();
            assert_eq!(
                ProgramFile::from_json(&file.to_json()).unwrap(),
                file,
                "{name}"
            );
        }
    }

    #[test]
    fn the_example_in_the_file_docs_plans() {
        let source = include_str!("file.rs");
        let start = source.find("//! ```json\n").unwrap() + "//! ```json\n".len();
        let end = start + source[start..].find("//! ```").unwrap();
        let text: String = source[start..end]
            .lines()
            .map(|l| l.strip_prefix("//!").unwrap().trim_start_matches(' '))
            .collect::<Vec<_>>()
            .join("\n");
        let program = Program::from_json(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(program.waypoints.len(), 3);
        program.plan(&Arm::default(), Arm::default().home).unwrap();
    }

    #[test]
    fn the_pick_and_place_template_picks_at_a_and_places_at_b() {
        let arm = Arm::default();
        let text = std::fs::read_to_string(format!("{EXAMPLES}/pick-and-place.json")).unwrap();
        let program = Program::from_json(&text).unwrap();
        let tr = program.plan(&arm, arm.home).unwrap();
        let grip = program.names.iter().position(|n| n == "grip").unwrap();
        let release = program.names.iter().position(|n| n == "release").unwrap();
        let dwell_at = |w: usize| {
            tr.segments()
                .iter()
                .find(|s| s.waypoint == w && s.phase == Phase::Dwell)
                .copied()
                .unwrap()
        };
        let (g, r) = (dwell_at(grip), dwell_at(release));
        let opening = tr
            .segments()
            .iter()
            .find(|s| s.waypoint == release && s.phase == Phase::Move)
            .unwrap();
        // The template's gripper timing: half a second to close and to open, whole ticks.
        assert!((g.duration_s() - 0.5).abs() < 1e-6 && (r.duration_s() - 0.5).abs() < 1e-6);
        // The gripper closes at A, at the table, and opens at B.
        assert!(g.to.gripper < deg(90.0) && r.to.gripper > deg(90.0));
        let (ta, tb) = (arm.tip(&g.to.joints), arm.tip(&r.to.joints));
        assert!(
            ta[1] < 0.0 && tb[1] > 0.0 && ta[2] < 3.0 && tb[2] < 3.0,
            "{ta:?} {tb:?}"
        );
        // The gripper holds its value on every sample from the grip to the release.
        for s in tr
            .samples()
            .filter(|s| s.t_s >= g.end_s() && s.t_s <= opening.start_s)
        {
            assert_eq!(s.pose.gripper, g.to.gripper, "at {} s", s.t_s);
        }
        assert_eq!(tr.ticks() + 1, tr.samples().count());
    }

    #[test]
    fn malformed_json_gives_the_line_and_column() {
        let text = "{\n  \"format\": \"reachlab program\",\n  \"version\": 1,\n  \"waypoints\": [\n    { \"name\": \"a\", \"tip\": { \"x_cm\": 10, } }\n  ]\n}";
        let e = ProgramFile::from_json(text).unwrap_err();
        let ProgramError::Syntax { line, column, .. } = &e else {
            panic!("{e:?}")
        };
        // The closing brace after the trailing comma.
        assert_eq!((*line, *column), (5, 41), "{e}");
        assert!(
            format!("{e}").starts_with("program file line 5, column 41: trailing comma"),
            "{e}"
        );
        // A typo in a field name is a mistake too, at its place.
        let typo = "{\"format\": \"reachlab program\", \"version\": 1,\n\"waypoints\": [{\"name\": \"a\", \"dwell\": 1}]}";
        let e = ProgramFile::from_json(typo).unwrap_err();
        assert!(matches!(e, ProgramError::Syntax { line: 2, .. }), "{e}");
        assert!(format!("{e}").contains("unknown field `dwell`"), "{e}");
    }

    #[test]
    fn other_files_and_newer_versions_are_refused_with_what_to_do() {
        let e = ProgramFile::from_json("{\"version\": 1, \"waypoints\": []}").unwrap_err();
        assert_eq!(e, ProgramError::NotAProgram { found: None });
        let arm_file = "{\"format\": \"something else\", \"version\": 1}";
        assert!(matches!(
            ProgramFile::from_json(arm_file),
            Err(ProgramError::NotAProgram { found: Some(_) })
        ));
        let newer =
            "{\"format\": \"reachlab program\", \"version\": 2, \"waypoints\": [], \"new\": 1}";
        let e = ProgramFile::from_json(newer).unwrap_err();
        assert_eq!(e, ProgramError::NewerVersion { found: 2 });
        assert!(format!("{e}").contains("update reachlab"));
    }

    #[test]
    fn each_waypoint_mistake_names_the_waypoint() {
        let with = |w: &str| {
            format!(
                "{{\"format\": \"reachlab program\", \"version\": 1, \"waypoints\": [{{\"name\": \"ok\", \"joints_deg\": [0, 90, 0, 0, 0, 90]}}, {w}]}}"
            )
        };
        let cases = [
            (r#"{"name": "w"}"#, "says neither"),
            (
                r#"{"name": "w", "tip": {"x_cm": 1, "y_cm": 0, "z_cm": 1}, "joints_deg": [0,0,0,0,0,0]}"#,
                "both",
            ),
            (
                r#"{"name": "w", "joints_deg": [0,90,0,0,0,90], "gripper_deg": 10}"#,
                "drop",
            ),
            (
                r#"{"name": "w", "tip": {"x_cm": 1e6, "y_cm": 0, "z_cm": 1}}"#,
                "x_cm",
            ),
            (
                r#"{"name": "w", "joints_deg": [0,90,0,0,0,90], "dwell_s": -1}"#,
                "negative",
            ),
        ];
        for (w, words) in cases {
            let e = Program::from_json(&with(w)).unwrap_err();
            let text = format!("{e}");
            assert!(
                matches!(&e, ProgramError::Waypoint { index: 1, .. }),
                "{text}"
            );
            assert!(text.starts_with("waypoint 2 \"w\""), "{text}");
            assert!(text.contains(words), "{text}");
        }
        let e = Program::from_json(&with(
            r#"{"name": "far", "tip": {"x_cm": 80, "y_cm": 0, "z_cm": 5}, "move": "line"}"#,
        ))
        .unwrap()
        .plan(&Arm::default(), Arm::default().home)
        .unwrap_err();
        assert_eq!(e.code(), "out_of_reach");
        assert!(
            format!("{e}").starts_with("waypoint 2 \"far\", at the waypoint: target is"),
            "{e}"
        );
    }
}
