//! The lesson reader and checker, and the shipped lessons: each loads, each step can be passed
//! and failed, and the facts the texts state hold on the paper's arm.

use std::format;
use std::fs;
use std::path::PathBuf;
use std::string::{String, ToString};
use std::vec;
use std::vec::Vec;

use super::*;
use crate::{Arm, Joint, JointLimit, PitchPolicy, Solver, Target};

fn lessons_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/lessons")
}

fn shipped(id: &str) -> Lesson {
    let path = lessons_dir().join(format!("{id}.json"));
    let text = fs::read_to_string(&path).unwrap();
    Lesson::from_json(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The paper's arm solving (x, y, z) with auto pitch, from home.
fn at(x: f32, y: f32, z: f32) -> Situation {
    Situation::solve(Arm::paper(), Target::new(x, y, z))
}

/// The same with a fixed pitch (°).
fn at_pitch(x: f32, y: f32, z: f32, pitch_deg: f32) -> Situation {
    let t = Target::new(x, y, z).with_pitch(PitchPolicy::fixed_degrees(pitch_deg));
    Situation::solve(Arm::paper(), t)
}

/// The paper's arm with the elbow's range (°), solving (x, y, z).
fn elbow(lo: f32, hi: f32, x: f32, y: f32, z: f32) -> Situation {
    let mut arm = Arm::paper();
    arm.limits[Joint::Elbow.index()] = JointLimit::from_degrees(lo, hi);
    Situation::solve(arm, Target::new(x, y, z))
}

/// Points of a grid over the arm's plane in front (y = 0), 1 cm apart.
fn grid() -> impl Iterator<Item = (f32, f32)> {
    (-36..=36).flat_map(|x| (0..=48).map(move |z| (x as f32, z as f32)))
}

/// A target found by a grid search with ik-core itself (not the lesson checker).
fn find(what: &str, test: impl Fn(Target) -> bool) -> (f32, f32, f32) {
    grid()
        .map(|(x, z)| (x, 0.0, z))
        .find(|&(x, y, z)| test(Target::new(x, y, z)))
        .unwrap_or_else(|| panic!("no target on the grid where {what}"))
}

fn reaches_at(t: Target, pitch_deg: f32) -> bool {
    Arm::paper()
        .solve(t.with_pitch(PitchPolicy::fixed_degrees(pitch_deg)))
        .is_ok()
}

fn in_limit_branches(t: Target) -> usize {
    Arm::paper()
        .solutions(t)
        .map_or(0, |s| s.in_limits().count())
}

/// For every step of every shipped lesson: a situation that passes and one that fails.
fn cases() -> Vec<(&'static str, usize, Situation, Situation)> {
    let down_not_out = find("straight down reaches but straight out does not", |t| {
        reaches_at(t, -90.0) && !reaches_at(t, 0.0)
    });
    let out_not_down = find("straight out reaches but straight down does not", |t| {
        reaches_at(t, 0.0) && !reaches_at(t, -90.0)
    });
    let two = find("two branches are in limits", |t| in_limit_branches(t) >= 2);
    let one = find("exactly one branch is in limits", |t| {
        in_limit_branches(t) == 1 && Arm::paper().solve(t).is_ok()
    });
    let s = |p: (f32, f32, f32)| at(p.0, p.1, p.2);
    let narrowed = elbow(-30.0, 30.0, 20.0, 0.0, 15.0);
    vec![
        (
            "workspace-shell",
            0,
            at(40.0, 0.0, 11.0),
            at(20.0, 0.0, 15.0),
        ),
        (
            "workspace-shell",
            1,
            at(2.0, 0.0, 12.0),
            at(40.0, 0.0, 11.0),
        ),
        (
            "workspace-shell",
            2,
            at(33.0, 0.0, 11.0),
            at(20.0, 0.0, 5.0),
        ),
        (
            "workspace-shell",
            3,
            at(0.0, 0.0, 40.0).with_answer("fold"),
            at(0.0, 0.0, 40.0).with_answer("motors"),
        ),
        ("joint-limits", 0, at(-10.0, 0.0, 30.0), at(-36.0, 0.0, 2.0)),
        ("joint-limits", 1, narrowed.clone(), at(20.0, 0.0, 15.0)),
        (
            "joint-limits",
            2,
            narrowed.clone().with_answer("wrist_pitch"),
            narrowed.with_answer("elbow"),
        ),
        (
            "pitch-and-reach",
            0,
            at_pitch(20.0, 0.0, 5.0, -90.0),
            at_pitch(30.0, 0.0, 5.0, -90.0),
        ),
        ("pitch-and-reach", 1, s(down_not_out), at(30.0, 0.0, 5.0)),
        ("pitch-and-reach", 2, s(out_not_down), at(20.0, 0.0, 5.0)),
        (
            "pitch-and-reach",
            3,
            at(20.0, 0.0, 5.0).with_answer("out"),
            at(20.0, 0.0, 5.0).with_answer("down"),
        ),
        ("elbow-branches", 0, s(two), at(20.0, 0.0, 5.0)),
        ("elbow-branches", 1, s(one), at(30.0, 0.0, 5.0)),
        (
            "elbow-branches",
            2,
            at(-15.0, 0.0, 20.0),
            at(20.0, 0.0, 5.0),
        ),
        (
            "sensitivity",
            0,
            at(20.0, 0.0, 5.0),
            at(20.0, 0.0, 5.0).with_map(MapMode::Dexterity),
        ),
        ("sensitivity", 1, at(15.0, 0.0, 5.0), at(33.0, 0.0, 11.0)),
        ("sensitivity", 2, at(33.0, 0.0, 11.0), at(15.0, 0.0, 5.0)),
        (
            "sensitivity",
            3,
            at(20.0, 0.0, 5.0).with_answer("lever"),
            at(20.0, 0.0, 5.0),
        ),
        (
            "servo-pulses",
            0,
            at(20.0, 0.0, 5.0).with_answer("us1500"),
            at(20.0, 0.0, 5.0).with_answer("us1000"),
        ),
        ("servo-pulses", 1, at(10.0, 15.0, 5.0), at(20.0, 0.0, 5.0)),
        ("servo-pulses", 2, at(0.0, 0.0, 47.0), at(20.0, 0.0, 5.0)),
        (
            "dexterity",
            0,
            at(20.0, 0.0, 5.0).with_map(MapMode::Dexterity),
            at(20.0, 0.0, 5.0),
        ),
        ("dexterity", 1, at(30.0, 0.0, 5.0), at(20.0, 0.0, 5.0)),
        ("dexterity", 2, at(15.0, 0.0, 5.0), at(30.0, 0.0, 5.0)),
        (
            "dexterity",
            3,
            at(20.0, 0.0, 5.0).with_answer("edge"),
            at(20.0, 0.0, 5.0).with_answer("gravity"),
        ),
    ]
}

#[test]
fn the_index_lists_every_shipped_lesson_once_and_each_loads() {
    let dir = lessons_dir();
    let index = LessonIndex::from_json(&fs::read_to_string(dir.join("index.json")).unwrap())
        .expect("index.json");
    let mut on_disk: Vec<String> = fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".json") && n != "index.json")
        .collect();
    on_disk.sort();
    let mut listed: Vec<String> = index.files().collect();
    listed.sort();
    assert_eq!(listed, on_disk, "index.json and the folder differ");
    assert!(index.lessons.len() >= 6);
    for id in &index.lessons {
        let lesson = shipped(id);
        assert_eq!(&lesson.id, id, "a lesson's id is its file name");
        assert!(
            (2..=5).contains(&lesson.steps.len()),
            "{id}: {} steps",
            lesson.steps.len()
        );
    }
}

#[test]
fn every_shipped_step_passes_its_example_and_fails_its_counterexample() {
    let index =
        LessonIndex::from_json(&fs::read_to_string(lessons_dir().join("index.json")).unwrap())
            .unwrap();
    let cases = cases();
    for id in &index.lessons {
        let lesson = shipped(id);
        for step in 0..lesson.steps.len() {
            let n = cases.iter().filter(|c| c.0 == id && c.1 == step).count();
            assert_eq!(n, 1, "{id} step {} needs one pass/fail case", step + 1);
        }
    }
    for (id, step, pass, fail) in cases {
        let lesson = shipped(id);
        let r = lesson.check(step, &pass);
        assert!(r.passed, "{id} step {}: {:?}", step + 1, r.miss);
        let r = lesson.check(step, &fail);
        assert!(
            !r.passed,
            "{id} step {} passes its counterexample",
            step + 1
        );
        assert!(!r.miss.unwrap().reason.is_empty());
    }
}

#[test]
fn the_facts_the_lessons_state_hold_on_the_paper_arm() {
    let arm = Arm::paper();
    let solver = Solver::new(&arm);
    // "links 12, 12 and 12.5 cm", "the shoulder sits 11 cm above the table", "36.5 cm".
    assert_eq!(
        [arm.l1, arm.l2, arm.l3, arm.base_height],
        [12.0, 12.0, 12.5, 11.0]
    );
    assert_eq!(solver.max_reach(), 36.5);
    // "a couple of centimetres from the shoulder" is inside the inner edge.
    assert!(
        (4.0..5.0).contains(&solver.min_reach()),
        "{}",
        solver.min_reach()
    );
    // "the base turns from −90° to 90°", "the elbow bends at most 90° either way".
    for j in [Joint::Base, Joint::Elbow, Joint::WristPitch] {
        assert_eq!(arm.limit(j), JointLimit::from_degrees(-90.0, 90.0));
    }
    // Pulses: 500–2500 µs over 180° (11.1 µs per degree); 1500 µs at 0° on the base, elbow and
    // wrist; 500 µs with the upper arm flat, 1500 µs upright.
    let c = &arm.calibration.channels;
    assert!((c[0].us_per_deg - 11.11).abs() < 0.01);
    for j in [Joint::Base, Joint::Elbow, Joint::WristPitch] {
        assert!((c[j.index()].pulse_us(j, 0.0).unwrap() - 1500.0).abs() < 1e-3);
    }
    let shoulder = &c[Joint::Shoulder.index()];
    assert!((shoulder.pulse_us(Joint::Shoulder, 0.0).unwrap() - 500.0).abs() < 1e-3);
    let upright = shoulder
        .pulse_us(Joint::Shoulder, crate::math::deg(90.0))
        .unwrap();
    assert!((upright - 1500.0).abs() < 0.1);
    // "1800 µs is about 27° to the left": positive base yaw turns toward +y.
    let left = at(0.0, 20.0, 5.0).solved.unwrap();
    assert!(left.joints.base > 0.0);
    assert!((300.0 / c[0].us_per_deg - 27.0).abs() < 0.5);
    // Narrowing the elbow makes (20, 0, 15) fail on the wrist pitch's limit (joint-limits, step 3).
    let narrowed = elbow(-30.0, 30.0, 20.0, 0.0, 15.0);
    assert_eq!(
        narrowed.value(&Quantity::FailureJoint),
        Value::Name("wrist_pitch".to_string())
    );
    // At shoulder height the farthest point is reached only straight out (pitch-and-reach, 4).
    assert!(reaches_at(Target::new(36.4, 0.0, 11.0), 0.0));
    assert!(!reaches_at(Target::new(36.4, 0.0, 11.0), -90.0));
    // Far out moves the tip more per degree than close in (sensitivity).
    let near = at(15.0, 0.0, 5.0).value(&Quantity::Sensitivity);
    let far = at(33.0, 0.0, 11.0).value(&Quantity::Sensitivity);
    match (near, far) {
        (Value::Number(n), Value::Number(f)) => assert!(f > 1.4 * n, "{n} {f}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn the_hints_targets_pass_their_steps() {
    // Every hint that names a target: that target, from the step's setup, passes on whichever
    // in-limit branch the page's solve (near the pose before) lands on.
    let hints: [(&str, usize, Situation); 12] = [
        ("workspace-shell", 0, at(40.0, 0.0, 15.0)),
        ("workspace-shell", 1, at(2.0, 0.0, 12.0)),
        ("workspace-shell", 2, at(33.0, 0.0, 11.0)),
        ("joint-limits", 0, at(-10.0, 0.0, 30.0)),
        ("joint-limits", 1, elbow(-30.0, 30.0, 20.0, 0.0, 15.0)),
        ("pitch-and-reach", 0, at_pitch(20.0, 0.0, 5.0, -90.0)),
        ("pitch-and-reach", 1, at(20.0, 0.0, 5.0)),
        ("pitch-and-reach", 2, at(30.0, 0.0, 5.0)),
        ("elbow-branches", 0, at(30.0, 0.0, 5.0)),
        ("elbow-branches", 2, at(-15.0, 0.0, 20.0)),
        ("servo-pulses", 1, at(10.0, 15.0, 5.0)),
        ("servo-pulses", 2, at(0.0, 0.0, 46.0)),
    ];
    for (id, step, s) in hints {
        let lesson = shipped(id);
        let r = lesson.check(step, &s);
        assert!(r.passed, "{id} step {}: {:?}", step + 1, r.miss);
        let Ok(solutions) = s.arm.solutions(s.target) else {
            continue;
        };
        for c in solutions.in_limits() {
            let other = Situation::new(s.arm, s.target, Ok(c.solution));
            let r = lesson.check(step, &other);
            assert!(
                r.passed,
                "{id} step {} on {}: {:?}",
                step + 1,
                c.solution.branch,
                r.miss
            );
        }
    }
}
