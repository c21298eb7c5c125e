use ik_core::math::to_deg;
use ik_core::{Arm, IkError, Joint};

use super::form::QUOTED_CHARS;
use super::*;
use crate::defaults;

fn request(x: f32, y: f32, z: f32) -> Request {
    Request {
        x,
        y,
        z,
        mode: PitchMode::Auto,
        pitch_deg: defaults::PITCH_DEG,
    }
}

#[test]
fn opening_target_is_reachable() {
    let arm = Arm::paper();
    let r = Readout::next(
        None,
        &arm,
        &request(defaults::X_CM, defaults::Y_CM, defaults::Z_CM),
    );
    assert!(r.is_reachable());
    let pose = r.pose.unwrap();
    for (got, want) in pose
        .tip_cm
        .iter()
        .zip([defaults::X_CM, defaults::Y_CM, defaults::Z_CM])
    {
        assert!((got - want).abs() < 1e-3, "tip {:?}", pose.tip_cm);
    }
}

#[test]
fn unreachable_keeps_the_last_pose_and_says_why() {
    let arm = Arm::paper();
    let good = Readout::next(None, &arm, &request(20.0, 0.0, 5.0));
    let bad = Readout::next(Some(&good), &arm, &request(60.0, 0.0, 5.0));
    assert_eq!(bad.pose, good.pose);
    let problem = bad.problem.unwrap();
    assert_eq!(problem.code(), "out_of_reach");
    let want = arm.solve(request(60.0, 0.0, 5.0).target()).unwrap_err();
    assert_eq!(problem.to_string(), want.to_string());
    // And back: a reachable target clears the problem.
    let again = Readout::next(Some(&bad), &arm, &request(20.0, 0.0, 5.0));
    assert_eq!(again, good);
}

#[test]
fn unreachable_first_has_no_pose() {
    let r = Readout::next(None, &Arm::paper(), &request(60.0, 0.0, 5.0));
    assert!(r.pose.is_none());
    assert!(!r.is_reachable());
}

#[test]
fn empty_box_is_ik_cores_not_finite() {
    assert!(parse_number("").is_nan());
    assert!(parse_number("abc").is_nan());
    assert_eq!(parse_number(" 12.5 "), 12.5);
    let r = Readout::next(None, &Arm::paper(), &request(parse_number(""), 0.0, 5.0));
    assert_eq!(r.problem.unwrap().code(), "not_finite");
}

fn typed<'a>(x: &'a str, y: &'a str, z: &'a str, pitch: &'a str) -> Typed<'a> {
    Typed {
        x,
        y,
        z,
        mode: PitchMode::Fixed,
        pitch,
    }
}

#[test]
fn boxes_take_plausible_numbers_only() {
    let c = MAX_COORDINATE_CM;
    assert_eq!(read_box(" 12.5 ", -c, c), Ok(12.5));
    assert_eq!(read_box("-10000", -c, c), Ok(-c));
    assert_eq!(read_box("1e4", -c, c), Ok(c));
    // A comma is a decimal separator too (Indonesian, Spanish), and the typographic minus a minus.
    assert_eq!(read_box(" 12,5 ", -c, c), Ok(12.5));
    assert_eq!(read_box("\u{2212}3,25", -c, c), Ok(-3.25));
    assert_eq!(read_box("1,2.5", -c, c).unwrap_err().code(), "not_a_number");
    assert_eq!(read_box("", -c, c), Err(Refusal::Empty));
    assert_eq!(read_box("  ", -c, c), Err(Refusal::Empty));
    for text in ["abc", "NaN", "1e", "-"] {
        assert_eq!(
            read_box(text, -c, c).unwrap_err().code(),
            "not_a_number",
            "{text}"
        );
    }
    // Too large for f32 reads as infinity: beyond the bound like any other.
    for text in ["1e30", "1e20", "-1e39", "1e39", "inf", "10000.5"] {
        let e = read_box(text, -c, c).unwrap_err();
        assert_eq!(e.code(), "outside", "{text}");
    }
    // A long text is quoted cut.
    let long = "9".repeat(400);
    let Err(Refusal::Outside { text, .. }) = read_box(&long, -c, c) else {
        panic!("refused");
    };
    assert_eq!(text.chars().count(), QUOTED_CHARS + 1);
    assert!(text.ends_with('…'));
}

#[test]
fn a_refused_coordinate_keeps_the_last_good_target() {
    let arm = Arm::paper();
    let opening = Form::next(None, &typed("20", "0", "5", "-90"));
    assert_eq!(opening, {
        let mut f = Form::opening();
        f.request.mode = PitchMode::Fixed;
        f
    });
    let good = Readout::next(None, &arm, &opening.request);
    assert!(good.is_reachable());
    for (x, y, z) in [
        ("1e30", "0", "5"),
        ("20", "1e20", "5"),
        ("20", "0", "-1e39"),
        ("", "0", "5"),
        ("20", "abc", "5"),
    ] {
        let bad = Form::next(Some(&opening), &typed(x, y, z, "-90"));
        // Nothing moves: the request in use, and so its readout, is the last good one.
        assert_eq!(bad.request, opening.request, "{x} {y} {z}");
        assert_eq!(Readout::next(Some(&good), &arm, &bad.request), good);
        let which = [NumberBox::X, NumberBox::Y, NumberBox::Z]
            .into_iter()
            .find(|&b| bad.message(b).is_some())
            .expect("one box refused");
        let message = bad.message(which).unwrap();
        assert!(
            !message.contains("inf") && !message.contains("NaN"),
            "{message}"
        );
        // The next good value is served.
        let next = Form::next(Some(&bad), &typed("22", "0", "5", "-90"));
        assert_eq!(next.refused, [None, None, None, None]);
        assert_eq!(next.request.x, 22.0);
        assert!(Readout::next(Some(&good), &arm, &next.request).is_reachable());
    }
    let bad = Form::next(Some(&opening), &typed("1e30", "0", "5", "-90"));
    assert_eq!(
        bad.message(NumberBox::X).unwrap(),
        "Target X = 1e30 cm is beyond ±10000 cm, not a plausible coordinate (this arm reaches tens of centimetres). The target stays at X = 20 cm."
    );
    assert_eq!(bad.message(NumberBox::Y), None);
    let empty = Form::next(Some(&opening), &typed("20", "", "5", "-90"));
    assert_eq!(
        empty.message(NumberBox::Y).unwrap(),
        "Target Y is empty or not a number yet; type a number of centimetres. The target stays at Y = 0 cm."
    );
    // The bound itself is a target like any other: out of reach, with a finite distance.
    let edge = Form::next(Some(&opening), &typed("10000", "-10000", "10000", "-90"));
    assert_eq!(edge.refused, [None, None, None, None]);
    let r = Readout::next(Some(&good), &arm, &edge.request);
    assert_eq!(r.problem.unwrap().code(), "out_of_reach");
    let shoulder = [10_000.0f32, -10_000.0, 10_000.0 - arm.base_height];
    let far = shoulder.iter().map(|v| v * v).sum::<f32>().sqrt();
    let said = r.problem.unwrap().to_string();
    assert!(
        said.starts_with(&format!("target is {far:.2} cm")),
        "{said}"
    );
    let d = distance_to_target(&r.pose.unwrap(), &edge.request).unwrap();
    assert!(d.is_finite() && d > 17_000.0, "{d}");
}

#[test]
fn a_refused_pitch_keeps_the_last_good_one() {
    let opening = Form::next(None, &typed("20", "0", "5", "-70"));
    for pitch in ["1e30", "720", "-360.5", "", "-1e39"] {
        let bad = Form::next(Some(&opening), &typed("20", "0", "5", pitch));
        assert_eq!(bad.request, opening.request, "{pitch}");
        assert!(bad.message(NumberBox::Pitch).is_some(), "{pitch}");
    }
    let bad = Form::next(Some(&opening), &typed("20", "0", "5", "1e30"));
    assert_eq!(
        bad.message(NumberBox::Pitch).unwrap(),
        "Tool pitch = 1e30° is beyond ±360°; give degrees (-90° points the tool straight down). The pitch stays at -70°."
    );
    // A full turn either way is taken.
    for pitch in ["360", "-360", "200"] {
        let ok = Form::next(Some(&bad), &typed("20", "0", "5", pitch));
        assert_eq!(ok.refused[3], None, "{pitch}");
        assert_eq!(ok.request.pitch_deg, parse_number(pitch));
    }
}

#[test]
fn a_pitch_past_half_a_turn_says_which_angle_is_used() {
    assert_eq!(pitch_note(-90.0), None);
    assert_eq!(pitch_note(180.0), None);
    assert_eq!(pitch_note(-180.0), None);
    assert_eq!(
        pitch_note(200.0).unwrap(),
        "200° is the same angle as -160.0°, a whole turn apart: the arm uses -160.0°."
    );
    assert!(pitch_note(720.0 / 2.0).unwrap().contains("uses 0.0°"));
    assert!(pitch_note(-270.0).unwrap().contains("uses 90.0°"));
    // ik-core solves 200° as −160°, the angle the note names.
    let arm = Arm::paper();
    let mut req = request(20.0, 10.0, 10.0);
    req.mode = PitchMode::Fixed;
    req.pitch_deg = 290.0;
    let wrapped = solve(&arm, &req).unwrap();
    assert!((to_deg(wrapped.pitch) - pitch_used_deg(290.0)).abs() < 1e-3);
    req.pitch_deg = -70.0;
    assert!((solve(&arm, &req).unwrap().pitch - wrapped.pitch).abs() < 1e-5);
    // And an unreachable wrapped pitch is reported as the angle the note names.
    req.pitch_deg = -270.0;
    let Err(Problem::Ik(IkError::PitchInfeasible { pitch, .. })) =
        solve(&arm, &request_at(&req, 20.0, 0.0, 5.0))
    else {
        panic!("90° cannot reach the table in front");
    };
    assert!((to_deg(pitch) - pitch_used_deg(-270.0)).abs() < 1e-3);
}

fn request_at(base: &Request, x: f32, y: f32, z: f32) -> Request {
    Request { x, y, z, ..*base }
}

#[test]
fn a_joint_box_refuses_beyond_the_limits_and_never_clamps() {
    let arm = Arm::paper();
    assert_eq!(joint_entry(&arm, Joint::Shoulder, "45"), Ok(45.0));
    // The limits themselves are taken, though kept in radians.
    let lo = to_deg(arm.limit(Joint::Base).min);
    let hi = to_deg(arm.limit(Joint::Base).max);
    assert_eq!(joint_entry(&arm, Joint::Base, "-90"), Ok(lo.max(-90.0)));
    assert_eq!(joint_entry(&arm, Joint::Base, "90"), Ok(hi.min(90.0)));
    for text in ["1e39", "-1e30", "720", "90.5", "-91"] {
        let e = joint_entry(&arm, Joint::Base, text).unwrap_err();
        assert_eq!(e.code(), "outside", "{text}");
    }
    assert_eq!(joint_entry(&arm, Joint::Elbow, ""), Err(Refusal::Empty));
    let e = joint_entry(&arm, Joint::Shoulder, "720").unwrap_err();
    assert_eq!(
        e.message(NumberBox::Joint(Joint::Shoulder), 90.0),
        "Shoulder = 720° is beyond its limits, 0.0° to 180.0°. The shoulder stays at 90°."
    );
    let e = joint_entry(&arm, Joint::WristPitch, "").unwrap_err();
    assert_eq!(
        e.message(NumberBox::Joint(Joint::WristPitch), -12.5),
        "Wrist pitch is empty or not a number yet; type a number of degrees. The wrist pitch stays at -12.5°."
    );
    // A narrower arm's limits are the ones named.
    let mut narrow = arm;
    narrow.limits[0] = ik_core::JointLimit::from_degrees(-30.0, 45.0);
    let e = joint_entry(&narrow, Joint::Base, "60").unwrap_err();
    assert!(
        e.message(NumberBox::Joint(Joint::Base), 0.0)
            .contains("-30.0° to 45.0°")
    );
}

#[test]
fn fixed_pitch_uses_the_box() {
    let mut req = request(20.0, 0.0, 5.0);
    req.mode = PitchMode::Fixed;
    req.pitch_deg = -90.0;
    let pose = solve(&Arm::paper(), &req).unwrap();
    assert!((to_deg(pose.pitch) + 90.0).abs() < 1e-3);
    // Straight up cannot reach a point on the table in front of the base.
    req.pitch_deg = 90.0;
    let problem = solve(&Arm::paper(), &req).unwrap_err();
    assert_eq!(problem.code(), "pitch_infeasible");
}

#[test]
fn pitch_mode_keys_round_trip() {
    for mode in [PitchMode::Auto, PitchMode::Fixed] {
        assert_eq!(PitchMode::from_key(mode.key()), mode);
    }
    assert_eq!(PitchMode::from_key("bogus"), PitchMode::Auto);
}

#[test]
fn nearby_targets_keep_the_branch() {
    // The e2e tests type a target one box at a time; solving near the last pose gives the
    // same answer as solving each target from home for those paths (the fixture's values).
    let arm = Arm::paper();
    let open = request(defaults::X_CM, defaults::Y_CM, defaults::Z_CM);
    let mut r = Readout::next(None, &arm, &open);
    for (x, y, z) in [
        (22.0, 0.0, 5.0),
        (25.0, 0.0, 5.0),
        (25.0, 10.0, 5.0),
        (25.0, 10.0, 12.0),
    ] {
        r = Readout::next(Some(&r), &arm, &request(x, y, z));
        let home = solve(&arm, &request(x, y, z)).unwrap();
        assert_eq!(r.pose.unwrap().branch, home.branch);
    }
}

#[test]
fn a_new_arm_solves_afresh() {
    let paper = Arm::paper();
    let mut longer = paper;
    longer.l1 = 15.0;
    let open = request(defaults::X_CM, defaults::Y_CM, defaults::Z_CM);
    let first = Solved::next(None, &paper, &open);
    assert_eq!(first.readout, Readout::next(None, &paper, &open));
    // The same arm continues from its last pose.
    let moved = request(22.0, 0.0, 5.0);
    let same = Solved::next(Some(&first), &paper, &moved);
    assert_eq!(
        same.readout,
        Readout::next(Some(&first.readout), &paper, &moved)
    );
    // Another arm: ik-core's answer from home, as the CLI gives it.
    let other = Solved::next(Some(&same), &longer, &moved);
    assert_eq!(other.arm, longer);
    let want = longer.solve(moved.target()).unwrap();
    assert_eq!(other.readout.pose.unwrap().joints(), want.joints);
    // Out of its reach: no pose from the other arm is kept.
    let far = request(60.0, 0.0, 5.0);
    let lost = Solved::next(Some(&other), &paper, &far);
    assert!(lost.readout.pose.is_none());
    assert_eq!(lost.readout.problem.unwrap().code(), "out_of_reach");
}

#[test]
fn distance_to_the_target() {
    let arm = Arm::paper();
    let open = request(defaults::X_CM, defaults::Y_CM, defaults::Z_CM);
    let reached = Readout::next(None, &arm, &open);
    let pose = reached.pose.unwrap();
    assert!(distance_to_target(&pose, &open).unwrap() < 1e-3);
    // Unreachable: the kept pose is as far from the new target as the target moved.
    let far = request(defaults::X_CM + 40.0, defaults::Y_CM, defaults::Z_CM);
    let d = distance_to_target(&pose, &far).unwrap();
    assert!((d - 40.0).abs() < 1e-3, "{d}");
    assert_eq!(
        distance_to_target(&pose, &request(f32::NAN, 0.0, 0.0)),
        None
    );
}

#[test]
fn sliders_clamp_into_the_limits() {
    let arm = Arm::paper();
    let j = joints_from_sliders(&arm, [500.0, -500.0, f32::NAN, 10.0]);
    assert_eq!(j.base, arm.limits[0].max);
    assert_eq!(j.shoulder, arm.limits[1].min);
    assert!(arm.limits[2].contains(j.elbow));
}

#[test]
fn fixed_has_no_negative_zero() {
    assert_eq!(fixed(-0.001, 2), "0.00");
    assert_eq!(fixed(-0.01, 2), "-0.01");
    assert_eq!(fixed(1500.0, 1), "1500.0");
    assert_eq!(fixed(-12.345_6, 2), "-12.35");
}

#[test]
fn a_box_written_in_the_pages_number_style_reads_back_the_same() {
    use crate::i18n::NumberStyle;
    // What the page writes into a box (a click on the table, a lesson's target): one decimal, in
    // either style; the form takes it as the same number.
    for style in [NumberStyle::POINT, NumberStyle::COMMA] {
        for v in [12.3_f32, -7.5, 0.0, 31.4, -0.04, 45.0] {
            let text = style.format(v, 1);
            let form = Form::next(
                None,
                &Typed {
                    x: &text,
                    y: &text,
                    z: &text,
                    mode: PitchMode::Fixed,
                    pitch: &text,
                },
            );
            assert_eq!(form.refused, [None, None, None, None], "{text}");
            let point: f32 = fixed(v, 1).parse().unwrap();
            let r = form.request;
            assert_eq!([r.x, r.y, r.z, r.pitch_deg], [point; 4], "{text}");
        }
    }
}

#[test]
fn messages_write_numbers_in_the_pages_style() {
    use crate::i18n::{Active, NumberStyle, set_active};
    set_active(Active {
        numbers: NumberStyle::COMMA,
        ..Active::english()
    });
    let arm = Arm::paper();
    let e = joint_entry(&arm, Joint::Shoulder, "720").unwrap_err();
    assert_eq!(
        e.message(NumberBox::Joint(Joint::Shoulder), 92.5),
        "Shoulder = 720° is beyond its limits, 0,0° to 180,0°. The shoulder stays at 92,5°."
    );
    assert_eq!(
        Refusal::Empty.message(NumberBox::X, 20.25),
        "Target X is empty or not a number yet; type a number of centimetres. The target stays at X = 20,25 cm."
    );
    assert!(
        Refusal::Empty
            .message(NumberBox::Pitch, -90.0)
            .ends_with("The pitch stays at -90°.")
    );
    assert_eq!(
        pitch_note(200.0).unwrap(),
        "200° is the same angle as -160,0°, a whole turn apart: the arm uses -160,0°."
    );
}

#[test]
fn a_problem_in_english_is_ik_cores_own_words() {
    use ik_core::ServoError;
    use ik_core::math::deg;
    let cases = [
        Problem::Ik(IkError::NotFinite),
        Problem::Ik(IkError::OutOfReach {
            distance_cm: 40.123,
            max_reach_cm: 36.5,
        }),
        Problem::Ik(IkError::TooClose {
            distance_cm: 1.5,
            min_reach_cm: 4.25,
        }),
        Problem::Ik(IkError::PitchInfeasible {
            pitch: deg(90.0),
            nearest: deg(-12.34),
        }),
        Problem::Ik(IkError::JointLimit {
            joint: Joint::WristPitch,
            angle: deg(101.0),
            min: deg(-90.0),
            max: deg(90.0),
        }),
        Problem::Servo(ServoError::NotFinite {
            joint: Joint::Elbow,
        }),
        Problem::Servo(ServoError::PulseOutOfRange {
            joint: Joint::Base,
            pulse_us: 2612.3,
            min_us: 500.0,
            max_us: 2500.0,
        }),
    ];
    for problem in cases {
        let ik_core_words = match problem {
            Problem::Ik(e) => e.to_string(),
            Problem::Servo(e) => e.to_string(),
        };
        assert_eq!(problem.to_string(), ik_core_words);
    }
}
