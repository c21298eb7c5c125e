use ik_core::Arm;

use super::trail::TRAIL_STEP_CM;
use super::*;
use crate::render::HandleMove;
use crate::state::{PitchMode, Readout};

fn request(x: f32, y: f32, z: f32) -> Request {
    Request {
        x,
        y,
        z,
        mode: PitchMode::Auto,
        pitch_deg: -90.0,
    }
}

/// The stage after the page's target solved, as the component's effect hands it over.
fn following(stage: &mut Stage, request: &Request, before: Option<&Readout>) -> Readout {
    let readout = Readout::next(before, &Arm::paper(), request);
    stage.follow_target(request, &readout);
    readout
}

/// Advances until the arm arrives (at most a minute of frames at 60 Hz).
fn settle(stage: &mut Stage) {
    for _ in 0..3600 {
        stage.advance(1.0 / 60.0);
        if !stage.is_moving() {
            return;
        }
    }
    panic!("the arm never arrived");
}

#[test]
fn the_first_pose_is_jumped_to_and_later_ones_animated() {
    let mut stage = Stage::new(Arm::paper());
    let first = following(&mut stage, &request(20.0, 0.0, 5.0), None);
    assert!(
        !stage.is_moving(),
        "the page opens with the arm on its target"
    );
    let scene = stage.scene();
    assert_eq!(scene.target, Some([20.0, 0.0, 5.0]));
    assert!(scene.reachable);
    assert!(scene.ghost.is_none());
    let arm = Arm::paper();
    assert_eq!(scene.chain, arm.forward(&first.pose.unwrap().joints()));

    let second = following(&mut stage, &request(25.0, 10.0, 12.0), Some(&first));
    assert!(stage.is_moving());
    let goal = arm.forward(&second.pose.unwrap().joints());
    assert_eq!(
        stage.scene().ghost,
        Some(goal),
        "the faint skeleton shows where it heads"
    );
    settle(&mut stage);
    let scene = stage.scene();
    assert_eq!(scene.chain, goal);
    assert!(scene.ghost.is_none());
    assert!(!scene.trail.is_empty(), "the tip left a trail");
}

#[test]
fn an_unreachable_target_leaves_the_arm_where_it_is() {
    let mut stage = Stage::new(Arm::paper());
    let first = following(&mut stage, &request(20.0, 0.0, 5.0), None);
    let before = stage.scene().chain;
    following(&mut stage, &request(60.0, 0.0, 5.0), Some(&first));
    assert!(!stage.is_moving());
    let scene = stage.scene();
    assert_eq!(scene.chain, before);
    assert_eq!(scene.target, Some([60.0, 0.0, 5.0]));
    assert!(!scene.reachable, "the marker turns red");
    // A box without a number shows no marker.
    stage.follow_target(&request(f32::NAN, 0.0, 5.0), &first);
    assert_eq!(stage.scene().target, None);
}

#[test]
fn the_trail_is_capped_and_goes_with_the_arm() {
    let mut stage = Stage::new(Arm::paper());
    let mut readout = following(&mut stage, &request(20.0, -15.0, 5.0), None);
    for i in 0..12 {
        let y = if i % 2 == 0 { 15.0 } else { -15.0 };
        readout = following(&mut stage, &request(20.0, y, 5.0), Some(&readout));
        settle(&mut stage);
    }
    let trail = stage.scene().trail;
    assert_eq!(trail.len(), TRAIL_POINTS);
    for pair in trail.windows(2) {
        let step: f32 = (0..3).map(|k| (pair[0][k] - pair[1][k]).powi(2)).sum();
        assert!(step > TRAIL_STEP_CM * TRAIL_STEP_CM, "{pair:?}");
    }
    // The same arm keeps it; another arm is drawn at once without it.
    stage.set_arm(Arm::paper());
    assert_eq!(stage.scene().trail.len(), TRAIL_POINTS);
    let mut longer = Arm::paper();
    longer.l1 = 15.0;
    stage.set_arm(longer);
    assert!(stage.scene().trail.is_empty());
}

#[test]
fn joint_mode_puts_the_arm_on_the_sliders() {
    let mut stage = Stage::new(Arm::paper());
    following(&mut stage, &request(20.0, 0.0, 5.0), None);
    stage.follow_sliders([10.0, 80.0, -20.0, 500.0]);
    let arm = Arm::paper();
    let scene = stage.scene();
    assert!(!stage.is_moving());
    assert_eq!(scene.target, None);
    assert!(scene.trail.is_empty());
    let joints = joints_from_sliders(&arm, [10.0, 80.0, -20.0, 500.0]);
    assert_eq!(scene.chain, arm.forward(&joints));
}

#[test]
fn the_device_ghost_changes_the_picture_only_when_it_moves() {
    let mut stage = Stage::new(Arm::paper());
    stage.drawn();
    let pose = Arm::paper().home.joints;
    stage.show_device(Some(pose));
    assert!(stage.has_changed());
    assert_eq!(stage.scene().device, Some(Arm::paper().forward(&pose)));
    stage.drawn();
    stage.show_device(Some(pose));
    assert!(!stage.has_changed());
    stage.show_device(None);
    assert!(stage.has_changed());
    assert_eq!(stage.scene().device, None);
}

#[test]
fn drags_turn_and_slide_the_camera_and_keys_move_it() {
    let mut stage = Stage::new(Arm::paper());
    let home = *stage.camera();
    stage.press(1, [100.0, 100.0]);
    stage.drag(1, [150.0, 100.0], false);
    let turned = *stage.camera();
    assert!((turned.yaw - (home.yaw - 50.0 * ORBIT_PER_PX)).abs() < 1e-6);
    assert_eq!(turned.focus, home.focus);
    stage.drag(1, [150.0, 140.0], true);
    assert_ne!(stage.camera().focus, home.focus, "a pan slides the focus");
    assert!(!stage.release(1), "a drag is not a click");

    stage.wheel(100.0);
    assert!(
        stage.camera().distance > home.distance,
        "the wheel towards the user zooms out"
    );
    assert!(stage.key("+"));
    assert!(stage.key("ArrowUp"));
    assert!(!stage.key("q"), "other keys are left to the page");
    assert!(stage.key("Home"));
    assert_eq!(*stage.camera(), home);
    stage.look_from(View::Top);
    assert_eq!(*stage.camera(), Camera::preset(View::Top));
}

#[test]
fn a_click_picks_the_point_under_it() {
    let stage = Stage::new(Arm::paper());
    let size = [800.0, 500.0];
    let aspect = (size[0] / size[1]) as f32;
    let here = request(20.0, 5.0, 5.0);
    // Where a point on the target's plane is on screen (CSS px), and back.
    let pixel = |point: [f32; 3]| {
        let [x, y] = stage.camera().to_viewport(point, aspect).unwrap();
        [
            (f64::from(x) + 1.0) * 0.5 * size[0],
            (1.0 - f64::from(y)) * 0.5 * size[1],
        ]
    };
    let Some(Pick::Across([x, y])) = stage.pick(pixel([25.0, -10.0, 5.0]), size, &here, false)
    else {
        panic!("the table is in view");
    };
    assert!(
        (x - 25.0).abs() < 0.05 && (y + 10.0).abs() < 0.05,
        "{x} {y}"
    );
    // Alt-click: the height on the vertical plane through the base and the target.
    let yaw = here.y.atan2(here.x);
    let above = [30.0 * yaw.cos(), 30.0 * yaw.sin(), 18.0];
    let Some(Pick::Height(z)) = stage.pick(pixel(above), size, &here, true) else {
        panic!("the plane is in view");
    };
    assert!((z - 18.0).abs() < 0.05, "{z}");
    // A canvas with no size picks nothing.
    assert_eq!(stage.pick([0.0, 0.0], [0.0, 0.0], &here, false), None);
}

#[test]
fn dragging_the_handle_moves_the_target_and_not_the_camera() {
    let mut stage = Stage::new(Arm::paper());
    following(&mut stage, &request(20.0, 5.0, 10.0), None);
    let size = [800.0, 500.0];
    let home = *stage.camera();
    let at =
        |stage: &Stage, point: [f32; 3]| handle::to_pixel(stage.camera(), point, size).unwrap();
    let ball = at(&stage, [20.0, 5.0, 10.0]);
    assert_eq!(
        stage.handle_at(size),
        Some(ball),
        "what the canvas tells a test"
    );
    assert_eq!(stage.handle_under(ball, size), Some(Part::Ball));
    assert!(stage.grab(1, ball, size, false));
    assert!(stage.is_holding());
    assert_eq!(stage.scene().held, Some(HandleMove::Across));
    let Some(Pick::Across([x, y])) = stage.drag(1, at(&stage, [26.0, 1.0, 10.0]), false) else {
        panic!("the handle is held");
    };
    assert!((x - 26.0).abs() < 0.05 && (y - 1.0).abs() < 0.05, "{x} {y}");
    // A second finger neither grabs nor turns the view while the first holds the handle.
    assert!(!stage.grab(2, ball, size, false));
    stage.press(2, [10.0, 10.0]);
    assert_eq!(stage.drag(2, [200.0, 10.0], false), None);
    assert_eq!(
        *stage.camera(),
        home,
        "the camera stays while the handle is dragged"
    );
    assert!(!stage.release(2));
    assert!(!stage.release(1), "letting go of the handle is not a click");
    assert!(!stage.is_holding());
    assert_eq!(stage.scene().held, None);

    // Shift on the ball: up and down only.
    assert!(stage.grab(3, ball, size, true));
    let Some(Pick::Height(z)) = stage.drag(3, at(&stage, [20.0, 5.0, 16.0]), false) else {
        panic!("the handle is held");
    };
    assert!((z - 16.0).abs() < 0.05, "{z}");
    stage.cancel(3);
    assert!(!stage.is_holding());

    // Away from the handle a drag still turns the view.
    assert!(!stage.grab(4, [20.0, 20.0], size, false));
    stage.press(4, [20.0, 20.0]);
    assert_eq!(stage.drag(4, [80.0, 20.0], false), None);
    assert_ne!(stage.camera().yaw, home.yaw);
    assert!(!stage.release(4));

    // Joint mode shows no handle, and lets go of a held one.
    stage.look_from(View::Home);
    assert!(stage.grab(5, ball, size, false));
    stage.follow_sliders([0.0, 90.0, 0.0, 0.0]);
    assert!(!stage.is_holding());
    assert_eq!(stage.handle_under(ball, size), None);
}

#[test]
fn a_held_program_pose_is_drawn_exactly_while_playing_and_animated_for_a_jog() {
    let mut stage = Stage::new(Arm::paper());
    following(&mut stage, &request(20.0, 0.0, 10.0), None);
    settle(&mut stage);
    let sample = Arm::paper()
        .solve(ik_core::Target::new(18.0, -8.0, 6.0))
        .unwrap()
        .joints;
    // A playback sample: the arm is on it at once, with no target marker.
    stage.follow_program(Arm::paper().held(sample), true);
    assert_eq!(stage.scene().target, None);
    assert!(!stage.is_moving());
    assert_eq!(stage.animator.joints(), sample);
    // A jog: the arm heads there at the animation's speed.
    let jogged = Arm::paper()
        .solve(ik_core::Target::new(24.0, -8.0, 6.0))
        .unwrap()
        .joints;
    stage.follow_program(Arm::paper().held(jogged), false);
    assert!(stage.is_moving());
    settle(&mut stage);
    let at = stage.animator.joints().to_array();
    for (a, b) in at.iter().zip(jogged.to_array()) {
        assert!((a - b).abs() < 1e-4);
    }
}

#[test]
fn the_hand_is_drawn_rolled_and_opened_as_the_pose_says() {
    let arm = Arm::paper();
    let mut stage = Stage::new(arm);
    // Home: the gripper at 90°, half way between its 0° and 180° limits.
    let scene = stage.scene();
    assert_eq!(scene.wrist_roll, arm.home.wrist_roll);
    assert!((scene.gripper_open - 0.5).abs() < 1e-6);
    // A playback sample rolls the hand and opens the jaws at once.
    let mut pose = arm.home;
    pose.wrist_roll = 40f32.to_radians();
    pose.gripper = 180f32.to_radians();
    stage.follow_program(pose, true);
    let scene = stage.scene();
    assert!((scene.wrist_roll - pose.wrist_roll).abs() < 1e-6);
    assert!((scene.gripper_open - 1.0).abs() < 1e-6);
    // A jog closing the gripper gets there at the animation's speed.
    pose.gripper = 0.0;
    stage.follow_program(pose, false);
    assert!(stage.is_moving());
    settle(&mut stage);
    assert!(stage.scene().gripper_open.abs() < 1e-6);
    // Back to the target: the arm's held roll and gripper again.
    let readout = Readout::next(None, &arm, &request(20.0, 0.0, 5.0));
    stage.follow_target(&request(20.0, 0.0, 5.0), &readout);
    settle(&mut stage);
    let scene = stage.scene();
    assert!((scene.wrist_roll - arm.home.wrist_roll).abs() < 1e-5);
    assert!((scene.gripper_open - 0.5).abs() < 1e-5);
}

#[test]
fn the_gripper_maps_onto_its_limits() {
    let mut arm = Arm::paper();
    for (deg, open) in [
        (0.0, 0.0),
        (45.0, 0.25),
        (180.0, 1.0),
        (-20.0, 0.0),
        (200.0, 1.0),
    ] {
        let got = gripper_opening(&arm, f32::to_radians(deg));
        assert!((got - open).abs() < 1e-6, "{deg}°: {got}");
    }
    assert_eq!(gripper_opening(&arm, f32::NAN), 0.5);
    // Another gripper's range: its own ends are closed and open.
    arm.limits[Joint::Gripper.index()] = ik_core::JointLimit::from_degrees(30.0, 90.0);
    assert!((gripper_opening(&arm, f32::to_radians(60.0)) - 0.5).abs() < 1e-5);
    arm.limits[Joint::Gripper.index()] = ik_core::JointLimit::from_degrees(30.0, 30.0);
    assert_eq!(gripper_opening(&arm, f32::to_radians(30.0)), 0.5);
}

#[test]
fn a_planned_path_is_shown_and_a_new_plan_starts_the_trail_afresh() {
    let arm = Arm::paper();
    let mut stage = Stage::new(arm);
    let path: Arc<[[f32; 3]]> = Arc::from([[17.0, -4.0, 6.0], [17.0, -4.0, 2.0]]);
    stage.show_path(Some(Arc::clone(&path)));
    assert_eq!(stage.scene().path.as_deref(), Some(&path[..]));
    // Playback lays a trail longer than the target's while the path is shown.
    let start = arm.home.joints.to_degrees();
    for k in 0..(TRAIL_POINTS + 100) {
        let mut degrees = start;
        degrees[0] = -60.0 + k as f32 * 0.5;
        degrees[1] = 0.0;
        let pose = arm.home.with_joints(ik_core::Joints::from_degrees(degrees));
        stage.follow_program(pose, true);
    }
    assert_eq!(stage.trail_len(), TRAIL_POINTS + 100);
    // The same plan again changes nothing; a new one, or none, clears the trail.
    stage.drawn();
    stage.show_path(Some(Arc::clone(&path)));
    assert!(!stage.has_changed());
    assert_eq!(stage.trail_len(), TRAIL_POINTS + 100);
    stage.show_path(Some(Arc::from(&path[..1])));
    assert_eq!(stage.trail_len(), 0);
    assert!(stage.has_changed());
    stage.follow_program(arm.home, true);
    assert_eq!(stage.trail_len(), 1);
    stage.show_path(None);
    assert_eq!(stage.trail_len(), 0);
    assert_eq!(stage.scene().path, None);
    const { assert!(TRAIL_POINTS + 100 <= PROGRAM_TRAIL_POINTS) };
}
