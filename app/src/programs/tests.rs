use ik_core::program::MoveKind;
use ik_core::program::file::PitchFile;
use ik_core::{Arm, Joint, Pose};

use super::jog::{self, Axis, Space};
use super::player::{PlayState, Player};
use super::*;
use crate::state::{PitchMode, Request};

fn arm() -> Arm {
    Arm::paper()
}

fn example(name: &str) -> Draft {
    let text = EXAMPLES.iter().find(|(n, _)| *n == name).unwrap().1;
    Draft::read(text).unwrap()
}

/// The arm at (20, 0, 10) cm: room to jog every way.
fn ready(a: &Arm) -> Pose {
    let t = ik_core::Target::new(20.0, 0.0, 10.0)
        .with_pitch(ik_core::PitchPolicy::Fixed((-70f32).to_radians()));
    a.held(a.solve_near(t, &a.home.joints).unwrap().joints)
}

fn request(x: f32, y: f32, z: f32) -> Request {
    Request {
        x,
        y,
        z,
        mode: PitchMode::Fixed,
        pitch_deg: -90.0,
    }
}

#[test]
fn every_example_reads_and_plans_from_home() {
    for (name, _) in EXAMPLES {
        let d = example(name);
        let p = Player::plan(&arm(), d.program().unwrap(), arm().home, 1.0)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(p.trajectory().duration_s() > 1.0, "{name}");
        // Paused at the start: the pose is where the arm is.
        assert_eq!(p.state(), PlayState::Paused);
        assert_eq!(p.pose(), arm().home);
    }
}

#[test]
fn a_malformed_file_is_refused_with_its_line_and_column_and_the_draft_is_kept() {
    let mut kept = example("square");
    let before = kept.clone();
    let bad = "{\n  \"format\": \"reachlab program\",\n  \"version\": 1,\n  \"waypoints\": [ { \"tip\": { \"x_cm\": 1 } ]\n}";
    let why = Draft::read(bad).unwrap_err();
    assert!(why.contains("line 4, column"), "{why}");
    // The caller keeps its draft when the read fails; the next good one reads.
    if let Ok(d) = Draft::read(bad) {
        kept = d;
    }
    assert_eq!(kept, before);
    assert!(Draft::read(EXAMPLES[0].1).is_ok());
    // A value problem names the waypoint.
    let negative = EXAMPLES[1].1.replace("\"dwell_s\": 0.5", "\"dwell_s\": -1");
    let why = Draft::read(&negative).unwrap_err();
    assert!(why.contains("pen up") && why.contains("dwell"), "{why}");
}

#[test]
fn an_empty_program_is_a_draft_but_not_a_plan() {
    let d = Draft::default();
    let back = Draft::read(&d.to_json()).unwrap();
    assert_eq!(back, d);
    let why = d.program().unwrap_err();
    assert!(why.contains("no waypoints"), "{why}");
}

#[test]
fn recording_names_each_waypoint_and_keeps_all_six_joints() {
    let mut d = Draft::default();
    let held = arm().home.with(Joint::Gripper, 60f32.to_radians());
    d.record(at_target(&request(18.0, -8.0, 6.0), &held))
        .unwrap();
    d.record(at_pose(&held)).unwrap();
    let w = d.waypoints();
    assert_eq!(w[0].name, "waypoint 1");
    assert_eq!(w[1].name, "waypoint 2");
    let tip = w[0].tip.unwrap();
    assert_eq!([tip.x_cm, tip.y_cm, tip.z_cm], [18.0, -8.0, 6.0]);
    assert_eq!(tip.pitch_deg, PitchFile::Degrees(-90.0));
    assert_eq!(w[0].gripper_deg, Some(60.0));
    let j = w[1].joints_deg.unwrap();
    assert_eq!(j[5], 60.0);
    assert!((j[1] - held.joints.shoulder.to_degrees()).abs() < 0.01);
    // Written, read back, the same; and ik-core plans it.
    let back = Draft::read(&d.to_json()).unwrap();
    assert_eq!(back, d);
    Player::plan(&arm(), back.program().unwrap(), arm().home, 1.0).unwrap();
    // Deleting the first and recording again does not repeat a name.
    d.delete(0).unwrap();
    d.record(at_pose(&held)).unwrap();
    assert_eq!(d.waypoints()[1].name, "waypoint 3");
}

#[test]
fn edits_are_checked_and_a_refused_one_changes_nothing() {
    let mut d = example("pick-and-place");
    let before = d.clone();
    assert!(d.set_dwell(0, "soon").unwrap_err().contains("not a number"));
    assert!(d.set_dwell(0, "-2").unwrap_err().contains("0 or more"));
    assert!(d.set_dwell(0, "4000").is_err());
    assert!(d.rename_waypoint(0, "  ").is_err());
    assert!(d.shift(0, true).unwrap_err().contains("already first"));
    assert!(d.shift(8, false).unwrap_err().contains("already last"));
    assert!(d.delete(99).is_err());
    assert!(d.rename("").is_err());
    assert_eq!(d, before);
    // And the next good edit lands.
    d.set_dwell(0, "1.5").unwrap();
    d.rename_waypoint(0, "start").unwrap();
    d.shift(0, false).unwrap();
    d.set_move(0, MoveKind::Joint).unwrap();
    assert_eq!(d.waypoints()[1].name, "start");
    assert_eq!(d.waypoints()[1].dwell_s, 1.5);
    assert_eq!(d.waypoints()[0].name, "down to A");
}

#[test]
fn the_plan_refuses_a_bad_waypoint_before_anything_moves() {
    let mut d = example("square");
    let mut low = d.waypoints()[2].clone();
    low.tip.as_mut().unwrap().z_cm = -3.0;
    low.kind = MoveKind::Joint;
    d.record(low).unwrap();
    let why = Player::plan(&arm(), d.program().unwrap(), arm().home, 1.0).unwrap_err();
    assert_eq!(why.waypoint, Some(7));
    let why = why.text;
    assert!(
        why.contains("below the table") || why.contains("table"),
        "{why}"
    );
    // Out of reach, by name.
    let mut far = example("square");
    let mut w = far.waypoints()[0].clone();
    w.tip.as_mut().unwrap().x_cm = 60.0;
    far.record(w).unwrap();
    let why = Player::plan(&arm(), far.program().unwrap(), arm().home, 1.0).unwrap_err();
    assert_eq!(why.waypoint, Some(7));
    assert!(why.text.contains("reach"), "{}", why.text);
}

#[test]
fn playing_follows_ik_cores_trajectory_and_pauses_and_steps() {
    let d = example("pick-and-place");
    let mut p = Player::plan(&arm(), d.program().unwrap(), arm().home, 1.0).unwrap();
    // Paused: ticks change nothing.
    p.tick(0.05).unwrap();
    assert_eq!(p.progress().0, 0.0);
    p.play().unwrap();
    for _ in 0..20 {
        p.tick(0.02).unwrap();
    }
    let t = p.progress().0;
    assert!((t - 0.4).abs() < 1e-4);
    assert_eq!(p.pose(), p.trajectory().sample(t).pose);
    p.pause();
    let held = p.pose();
    p.tick(0.5).unwrap();
    assert_eq!(p.pose(), held);
    // A step ends at the first waypoint's arrival (the safe start's end).
    p.step().unwrap();
    let safe_end = p.trajectory().segments()[0].end_s();
    for _ in 0..2000 {
        p.tick(0.02).unwrap();
    }
    assert_eq!(p.state(), PlayState::Paused);
    assert!((p.progress().0 - safe_end).abs() < 1e-3);
    assert_eq!(p.waypoint(), 0, "paused on arriving at the first waypoint");
    // A long gap moves on no more than MAX_TICK_S.
    p.play().unwrap();
    let before = p.progress().0;
    p.tick(30.0).unwrap();
    assert!((p.progress().0 - before - player::MAX_TICK_S).abs() < 1e-4);
}

#[test]
fn the_speed_scale_keeps_the_moment_and_refuses_faster_than_planned() {
    let d = example("wave");
    let mut p = Player::plan(&arm(), d.program().unwrap(), arm().home, 1.0).unwrap();
    p.play().unwrap();
    for _ in 0..50 {
        p.tick(0.02).unwrap();
    }
    let pose = p.pose();
    let full = p.progress().1;
    p.set_scale(0.5).unwrap();
    assert!((p.pose().to_array()[0] - pose.to_array()[0]).abs() < 1e-5);
    assert!((p.progress().1 - 2.0 * full).abs() < 1e-3);
    let why = p.set_scale(1.5).unwrap_err();
    assert!(why.contains("at most 1"), "{why}");
    assert!((p.progress().1 - 2.0 * full).abs() < 1e-3);
    assert!(Player::plan(&arm(), d.program().unwrap(), arm().home, 0.0).is_err());
}

#[test]
fn a_run_finishes_at_the_last_waypoint_or_loops_through_the_safe_start() {
    let d = example("pick-and-place");
    let mut p = Player::plan(&arm(), d.program().unwrap(), arm().home, 1.0).unwrap();
    p.play().unwrap();
    while p.state() == PlayState::Playing {
        p.tick(0.1).unwrap();
    }
    assert_eq!(p.state(), PlayState::Finished);
    let end = p.pose();
    let last = p.trajectory().sample(p.progress().1).pose;
    assert_eq!(end, last);
    // Looping: the run starts over from the last waypoint, first the safe start.
    p.set_looping(true);
    p.play().unwrap();
    assert_eq!(p.pose(), end);
    let one = p.progress().1;
    for _ in 0..(one / 0.1) as usize + 5 {
        p.tick(0.1).unwrap();
    }
    assert_eq!(p.laps(), 1);
    assert_eq!(p.state(), PlayState::Playing);
    assert_eq!(
        p.trajectory().segments()[0].phase,
        ik_core::program::Phase::SafeStart,
        "each lap starts with the slow move"
    );
    assert_eq!(
        p.trajectory().sample(0.0).pose,
        end,
        "from where the last lap ended"
    );
}

#[test]
fn the_planned_path_is_the_trajectorys_tip_sampled_once_per_plan_and_capped() {
    use ik_core::motion::TICK_HZ;
    let d = example("square");
    let mut p = Player::plan(&arm(), d.program().unwrap(), arm().home, 1.0).unwrap();
    let trajectory = p.trajectory().clone();
    let ticks = trajectory.ticks();
    let end = trajectory.sample(trajectory.duration_s()).tip;
    // Uncapped, a point per 20 ms tick (the square is shorter than the cap), the end last.
    let path = p.path().clone();
    assert!(ticks < player::PATH_POINTS, "{ticks} ticks");
    assert_eq!(path.len(), ticks + 1);
    for (k, tip) in path.iter().take(ticks).enumerate() {
        assert_eq!(*tip, trajectory.sample(k as f32 / TICK_HZ).tip, "tick {k}");
    }
    assert_eq!(path.last(), Some(&end));
    // Capped, evenly thinned to at most the cap, and still from the start to the end.
    for cap in [2, 3, 50, ticks / 2, ticks, ticks + 1] {
        let thin = player::tip_path(&trajectory, cap);
        assert!(
            thin.len() <= cap && thin.len() >= cap.min(ticks + 1) / 2,
            "{cap}: {}",
            thin.len()
        );
        assert_eq!(thin.first(), Some(&trajectory.sample(0.0).tip), "{cap}");
        assert_eq!(thin.last(), Some(&end), "{cap}");
    }
    assert_eq!(player::tip_path(&trajectory, 1), vec![end]);
    assert!(player::tip_path(&trajectory, 0).is_empty());
    // The same list while the plan stands (a new speed is the same path), a new one for a loop's
    // new plan.
    p.set_scale(0.5).unwrap();
    assert!(std::sync::Arc::ptr_eq(p.path(), &path));
    p.set_looping(true);
    p.play().unwrap();
    let one = p.progress().1;
    for _ in 0..(one / 0.1) as usize + 5 {
        p.tick(0.1).unwrap();
    }
    assert_eq!(p.laps(), 1);
    assert!(!std::sync::Arc::ptr_eq(p.path(), &path));
}

#[test]
fn a_cartesian_jog_moves_the_tip_and_keeps_the_pitch() {
    let a = arm();
    let from = ready(&a);
    let tip = a.tip(&from.joints);
    let pitch = a.tool_pitch(&from.joints);
    let j = jog::jog(&a, &from, Axis::X, 1.0);
    assert!(
        j.moved && j.stopped.is_none(),
        "{:?} from {:?} tip {:?}",
        j.stopped,
        from,
        a.tip(&from.joints)
    );
    let now = a.tip(&j.pose.joints);
    assert!((now[0] - tip[0] - 1.0).abs() < 1e-3, "{now:?} {tip:?}");
    assert!((now[1] - tip[1]).abs() < 1e-3 && (now[2] - tip[2]).abs() < 1e-3);
    assert!((a.tool_pitch(&j.pose.joints) - pitch).abs() < 1e-3);
    assert_eq!(j.pose.gripper, from.gripper);
}

#[test]
fn a_cartesian_jog_from_a_wrist_on_its_limit_takes_the_nearest_pitch() {
    let a = arm();
    let t = ik_core::Target::new(20.0, 0.0, 10.0).with_pitch(ik_core::PitchPolicy::auto());
    let from = a.held(a.solve_near(t, &a.home.joints).unwrap().joints);
    let j = jog::jog(&a, &from, Axis::X, 1.0);
    assert!(j.moved && j.stopped.is_none(), "{:?}", j.stopped);
    assert!((a.tip(&j.pose.joints)[0] - 21.0).abs() < 1e-3);
    // The pitch itself stays exact when asked for: beyond the wrist's limit it stops.
    let p = jog::jog(&a, &from, Axis::Pitch, -5.0);
    assert!(p.stopped.unwrap().contains("wrist pitch"));
}

#[test]
fn a_jog_past_the_edge_stops_at_the_edge_with_the_reason() {
    let a = arm();
    let mut pose = ready(&a);
    let mut stuck = None;
    // Held forward: it goes on to the rim, never jumping, and stays there saying why.
    for _ in 0..400 {
        let j = jog::jog(&a, &pose, Axis::X, 2.0);
        let swing = j
            .pose
            .to_array()
            .iter()
            .zip(pose.to_array())
            .map(|(n, o)| (n - o).abs().to_degrees())
            .fold(0.0f32, f32::max);
        assert!(swing <= jog::MAX_SWING_DEG + 1e-3, "a jump of {swing}°");
        let moved = a.tip(&j.pose.joints)[0] - a.tip(&pose.joints)[0];
        assert!(moved > -1e-3, "forward never goes back: {moved}");
        pose = j.pose;
        if let Some(why) = j.stopped
            && moved < 0.01
        {
            stuck = Some(why);
            break;
        }
    }
    let why = stuck.expect("the rim is reached and held");
    assert!(why.contains("stopped at the edge: x +2.0 cm"), "{why}");
    let at_edge = pose;
    // Back from the edge it moves (near the stretched arm, a short way at a time).
    let back = jog::jog(&a, &at_edge, Axis::X, -0.5);
    assert!(back.moved, "{:?}", back.stopped);
    assert!(a.tip(&back.pose.joints)[0] < a.tip(&at_edge.joints)[0]);
    // A joint past its limit lands on the limit.
    let max = a.limit(Joint::Gripper).max;
    let j = jog::jog(&a, &a.home, Axis::Joint(Joint::Gripper), 400.0);
    assert!(j.stopped.unwrap().contains("gripper"));
    assert!((j.pose.gripper - max).abs() < 0.01);
    // Down into the table: refused at the table.
    let mut pose = ready(&a);
    let mut why = None;
    for _ in 0..100 {
        let j = jog::jog(&a, &pose, Axis::Z, -2.0);
        pose = j.pose;
        if j.stopped.is_some() {
            why = j.stopped;
            break;
        }
    }
    assert!(why.is_some());
    assert!(a.tip(&pose.joints)[2] > -0.01);
}

#[test]
fn keys_and_gamepad_map_to_axes() {
    assert_eq!(
        jog::key_axis("ArrowUp", Space::Cartesian, Joint::Base),
        Some((Axis::X, 1.0))
    );
    assert_eq!(
        jog::key_axis("PageDown", Space::Cartesian, Joint::Base),
        Some((Axis::Z, -1.0))
    );
    assert_eq!(
        jog::key_axis("ArrowLeft", Space::Joints, Joint::Elbow),
        Some((Axis::Joint(Joint::Elbow), -1.0))
    );
    assert_eq!(jog::key_axis("a", Space::Cartesian, Joint::Base), None);
    assert_eq!(jog::key_joint("3"), Some(Joint::Elbow));
    assert_eq!(jog::key_joint("7"), None);
    assert_eq!(jog::key_joint("0"), None);
    // Sticks inside the dead zone do nothing; up is forward.
    let c = Space::Cartesian;
    assert!(jog::gamepad_axes(&[0.1, -0.1, 0.0, 0.0], &[], c).is_empty());
    assert_eq!(
        jog::gamepad_axes(&[0.0, -1.0, 0.0, 0.0], &[], c),
        vec![(Axis::X, 1.0)]
    );
    let pressed = [false, false, false, false, false, true];
    assert_eq!(
        jog::gamepad_axes(&[], &pressed, c),
        vec![(Axis::Joint(Joint::Gripper), 1.0)]
    );
    // In joint space the sticks turn joints; the d-pad the wrist roll (ignored in Cartesian).
    let j = Space::Joints;
    assert_eq!(
        jog::gamepad_axes(&[0.5, -1.0, 0.0, 0.0], &[], j),
        vec![
            (Axis::Joint(Joint::Base), -0.5),
            (Axis::Joint(Joint::Shoulder), 1.0)
        ]
    );
    assert_eq!(
        jog::gamepad_axes(&[0.0, 0.0, -0.9, 0.6], &[], j),
        vec![
            (Axis::Joint(Joint::Elbow), -0.6),
            (Axis::Joint(Joint::WristPitch), -0.9)
        ]
    );
    let mut dpad = [false; 16];
    dpad[15] = true;
    assert_eq!(
        jog::gamepad_axes(&[], &dpad, j),
        vec![(Axis::Joint(Joint::WristRoll), 1.0)]
    );
    assert!(jog::gamepad_axes(&[], &dpad, c).is_empty());
    assert!(jog::gamepad_axes(&[f64::NAN, f64::INFINITY], &[], j).is_empty());
    // Held speeds are capped.
    let a = jog::held_amount(Axis::X, jog::STEPS[3], 1.0, 0.1);
    assert!((a - jog::HELD_MAX_CM_S * 0.1).abs() < 1e-6);
    let slow = jog::held_amount(Axis::X, jog::STEPS[0], 1.0, 0.1);
    assert!((slow - 0.1 * jog::HELD_STEPS_PER_S * 0.1).abs() < 1e-6);
}

#[test]
fn the_shelf_keeps_programs_by_name_and_refuses_damaged_text() {
    let mut shelf = Shelf::default();
    let mut d = example("square");
    shelf.put(&d);
    shelf.put(&example("wave"));
    d.set_dwell(0, "2").unwrap();
    shelf.put(&d);
    let back = Shelf::restore(&shelf.to_text()).unwrap();
    assert_eq!(back, shelf);
    assert_eq!(back.names().len(), 2);
    assert_eq!(back.get(d.name()).unwrap().waypoints()[0].dwell_s, 2.0);
    assert!(Shelf::restore("[{\"format\": 3}]").is_err());
    assert!(Shelf::restore("not json").is_err());
    let mut s = back;
    assert!(s.remove("square on the table"));
    assert!(!s.remove("square on the table"));
}

#[test]
fn download_names_are_plain() {
    assert_eq!(file_name("pick and place"), "pick-and-place.json");
    assert_eq!(file_name("  !! "), "program.json");
    assert_eq!(file_name("Arm #2: test"), "arm-2-test.json");
}

#[test]
fn the_goal_reads_for_a_person() {
    let d = example("pick-and-place");
    assert_eq!(
        goal_text(&d.waypoints()[0]),
        "tip (18.0, -8.0, 6.0) cm, pitch -90.0°, gripper 140.0°"
    );
    let p = at_pose(&Pose::from_degrees([0.0, 90.0, -30.0, -60.0, 0.0, 90.0]));
    assert_eq!(goal_text(&p), "joints 0.0, 90.0, -30.0, -60.0, 0.0, 90.0°");
}
