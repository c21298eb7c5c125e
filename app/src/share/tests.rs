use ik_core::arm::ArmFile;
use ik_core::math::deg;
use ik_core::{ArmError, JointLimit};

use super::*;

/// A situation with every part away from its default.
fn teachers() -> Shared {
    let mut arm = Arm::paper();
    arm.l1 = 14.5;
    arm.base_height = 9.5;
    arm.limits[2] = JointLimit::from_degrees(-45.5, 60.25);
    // A shoulder servo 12.5 µs off, its range narrowed to what the servo's travel still covers.
    arm.limits[1] = JointLimit::from_degrees(0.0, 170.0);
    arm.calibration.channels[1].pulse_at_zero_us += 12.5;
    arm.calibration.channels[3].reversed = !arm.calibration.channels[3].reversed;
    arm.home.gripper = deg(20.0);
    assert_eq!(arm.validate(), Ok(()));
    Shared {
        arm,
        target_cm: [25.5, -4.0, 11.25],
        pitch_deg: Some(-30.0),
        map: MapMode::Dexterity,
        view: Orbit {
            yaw_deg: 37.5,
            pitch_deg: 20.0,
            distance_cm: 120.0,
            focus_cm: [10.0, 2.0, 8.0],
        },
        lesson: Some(LessonAt {
            id: "joint-limits".to_owned(),
            step: 2,
        }),
    }
}

/// The hash of `json` as a link carries it.
fn hash_of(json: &str) -> String {
    format!("#s={}", URL_SAFE_NO_PAD.encode(json))
}

fn opened(hash: &str) -> Opened {
    decode(hash)
        .expect("a share link")
        .unwrap_or_else(|e| panic!("{hash}: {e}"))
}

fn refused(hash: &str) -> LinkError {
    decode(hash).expect("a share link").unwrap_err()
}

/// The paper's arm's file with `edit` done to its JSON.
fn arm_json(edit: impl FnOnce(&mut ArmFile)) -> String {
    let mut file = ArmFile::from(&Arm::paper());
    edit(&mut file);
    serde_json::to_string(&file).unwrap()
}

#[test]
fn every_part_goes_round_the_link() {
    let shared = teachers();
    let hash = encode(&shared);
    assert!(hash.starts_with("#s="), "{hash}");
    // Letters, digits, - and _ only: nothing a chat program escapes or cuts at.
    assert!(
        hash[3..]
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_'),
        "{hash}"
    );
    assert!(
        hash.len() < 2048,
        "a page-made link is under 2 KB: {}",
        hash.len()
    );
    let back = opened(&hash);
    assert_eq!(back.problems, []);
    let got = back.shared;
    // The arm through its file, in degrees, as every arm file goes: a limit comes back within
    // the last bits of its f32 (ik-core keeps radians; 170° reads back as 169.99997°).
    assert_close(&ArmFile::from(&got.arm), &ArmFile::from(&shared.arm));
    assert_eq!(got.arm.l1, 14.5);
    assert_eq!(got.arm.base_height, 9.5);
    assert_eq!(got.arm.calibration, shared.arm.calibration);
    assert_eq!(got.target_cm, shared.target_cm);
    assert_eq!(got.pitch_deg, Some(-30.0));
    assert_eq!(got.map, MapMode::Dexterity);
    assert_eq!(got.view, shared.view);
    assert_eq!(got.lesson, shared.lesson);
    // A link made from what it opened carries the same situation, each number within the last
    // bits of its f32, every other part the same.
    let again = opened(&encode(&got)).shared;
    assert_close(&ArmFile::from(&again.arm), &ArmFile::from(&got.arm));
    assert_eq!(
        Shared {
            arm: got.arm,
            ..again
        },
        got
    );
}

/// Two serialisable values the same but for numbers within a millionth of their size.
fn assert_close<T: Serialize>(a: &T, b: &T) {
    fn walk(a: &serde_json::Value, b: &serde_json::Value, at: &str) {
        use serde_json::Value;
        match (a, b) {
            (Value::Number(x), Value::Number(y)) => {
                let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
                assert!((x - y).abs() <= 1e-6 * x.abs().max(1.0), "{at}: {x} vs {y}");
            }
            (Value::Object(x), Value::Object(y)) => {
                assert_eq!(x.len(), y.len(), "{at}");
                for (k, v) in x {
                    walk(v, &y[k], &format!("{at}.{k}"));
                }
            }
            _ => assert_eq!(a, b, "{at}"),
        }
    }
    walk(
        &serde_json::to_value(a).unwrap(),
        &serde_json::to_value(b).unwrap(),
        "",
    );
}

#[test]
fn auto_pitch_no_lesson_and_every_map_go_round_too() {
    for map in MapMode::ALL {
        let shared = Shared {
            map,
            ..Shared::default()
        };
        let back = opened(&encode(&shared));
        assert_eq!(back.problems, []);
        assert_eq!(back.shared.map, map);
        assert_eq!(back.shared.pitch_deg, None);
        assert_eq!(back.shared.lesson, None);
        assert_eq!(back.shared.arm, Arm::paper());
    }
}

#[test]
fn a_link_the_page_makes_opens_the_camera_it_was_made_from() {
    let mut camera = Camera::preset(View::Home);
    camera.orbit(0.4, -0.1);
    camera.zoom(1.3);
    let orbit = Orbit::of(&camera);
    let shared = Shared {
        view: orbit,
        ..Shared::default()
    };
    let back = opened(&encode(&shared)).shared.view.camera();
    assert!((back.yaw - camera.yaw).abs() < 1e-5, "{back:?} {camera:?}");
    assert!((back.pitch - camera.pitch).abs() < 1e-5);
    assert!((back.distance - camera.distance).abs() < 1e-4);
    assert_eq!(back.focus, camera.focus);
    // Beyond the camera's own ranges, the camera's own limits.
    let steep = Orbit {
        pitch_deg: 89.9,
        distance_cm: 999.0,
        ..orbit
    }
    .camera();
    assert!(
        steep.pitch < deg(89.9) && steep.distance < 999.0,
        "{steep:?}"
    );
}

#[test]
fn the_kept_record_holds_the_target_pitch_and_map_only() {
    let text = kept_text(&teachers());
    assert!(!text.contains("arm") && !text.contains("view") && !text.contains("lesson"));
    let back = read_kept(&text).unwrap();
    assert_eq!(back.target_cm, teachers().target_cm);
    assert_eq!(back.pitch_deg, Some(-30.0));
    assert_eq!(back.map, MapMode::Dexterity);
    assert_eq!(back.arm, Arm::paper());
    // The link's reader reads it too: the same fields, the same meaning.
    let as_link = read_json(&text).unwrap();
    assert_eq!(as_link.problems, []);
    assert_eq!(as_link.shared, back);
    // A damaged record is refused, with why.
    let e = read_kept("{\"v\":1,\"target_cm\":[1e30,0,0],\"map\":\"sensitivity\"}").unwrap_err();
    assert!(e.contains("target"), "{e}");
    assert!(
        read_kept("{\"v\":3,\"target_cm\":[1,0,0],\"map\":\"sensitivity\"}")
            .unwrap_err()
            .contains("version 3")
    );
    assert!(read_kept("{ broken").is_err());
    assert!(
        read_kept("{\"v\":1,\"target_cm\":[1,0,0],\"map\":\"heat\"}")
            .unwrap_err()
            .contains("heat")
    );
}

#[test]
fn other_hashes_are_not_share_links() {
    assert_eq!(decode(""), None);
    assert_eq!(decode("#"), None);
    assert_eq!(decode("#lessons"), None);
    assert_eq!(decode("#S=abc"), None);
}

#[test]
fn a_link_that_does_not_read_is_refused_whole() {
    // Garbage.
    assert_eq!(refused("#s=%%%not*base64!"), LinkError::NotBase64);
    assert_eq!(refused("#s=a"), LinkError::NotBase64, "a lone sextet");
    // Base64 of bytes that are not text.
    let bytes = URL_SAFE_NO_PAD.encode([0xff, 0xfe, 0x00, 0x80]);
    assert_eq!(refused(&format!("#s={bytes}")), LinkError::NotText);
    // Base64 of text that is not JSON, or not this JSON.
    assert!(matches!(
        refused(&hash_of("{\"v\": 1, ")),
        LinkError::NotJson(_)
    ));
    assert!(matches!(
        refused(&hash_of("[1, 2, 3]")),
        LinkError::NotJson(_)
    ));
    let e = refused(&hash_of("{\"v\": 1, \"colour\": \"red\"}"));
    assert!(
        matches!(&e, LinkError::NotJson(why) if why.contains("colour")),
        "{e}"
    );
    // NaN is not JSON: as a bare word, or a number too large even for f64.
    assert!(matches!(
        refused(&hash_of("{\"v\": 1, \"target_cm\": [NaN, 0, 0]}")),
        LinkError::NotJson(_)
    ));
    assert!(matches!(
        refused(&hash_of("{\"v\": 1, \"target_cm\": [1e999, 0, 0]}")),
        LinkError::NotJson(_)
    ));
    // A string where a number belongs.
    assert!(matches!(
        refused(&hash_of("{\"v\": 1, \"target_cm\": [\"NaN\", 0, 0]}")),
        LinkError::NotJson(_)
    ));
    // Versions.
    assert_eq!(
        refused(&hash_of("{\"target_cm\": [1, 2, 3]}")),
        LinkError::NoVersion
    );
    assert_eq!(refused(&hash_of("{\"v\": -1}")), LinkError::Version(-1.0));
    assert_eq!(refused(&hash_of("{\"v\": 2}")), LinkError::Version(2.0));
    assert_eq!(refused(&hash_of("{\"v\": 1.5}")), LinkError::Version(1.5));
    let e = refused(&hash_of("{\"v\": -1}")).to_string();
    assert!(
        e.contains("version -1") && e.contains("reads version 1"),
        "{e}"
    );
}

#[test]
fn a_huge_hash_is_refused_before_it_is_decoded() {
    let huge = format!("#s={}", "A".repeat(1 << 20));
    assert_eq!(refused(&huge), LinkError::TooLong { bytes: huge.len() });
    // Even one that is not a share link: nothing of it is read.
    assert!(matches!(
        decode(&"x".repeat(MAX_HASH_BYTES + 1)),
        Some(Err(LinkError::TooLong { .. }))
    ));
    // Right at the limit it is read (and refused for what it is).
    let at_limit = format!("#s={}", "A".repeat(MAX_HASH_BYTES - 3));
    assert!(!matches!(refused(&at_limit), LinkError::TooLong { .. }));
}

#[test]
fn a_bad_arm_is_the_papers_and_the_rest_is_used() {
    let json = format!(
        "{{\"v\":1,\"arm\":{},\"target_cm\":[30,0,5],\"map\":\"predicted\"}}",
        arm_json(|f| f.l1_cm = 1e9)
    );
    let o = opened(&hash_of(&json));
    assert_eq!(o.shared.arm, Arm::paper());
    assert_eq!(o.shared.target_cm, [30.0, 0.0, 5.0]);
    assert_eq!(o.shared.map, MapMode::Predicted);
    let [PartError::Arm(e)] = o.problems.as_slice() else {
        panic!("{:?}", o.problems);
    };
    assert!(matches!(e, ArmError::InvalidLength { .. }), "{e:?}");
    assert!(o.problems[0].to_string().contains("paper's arm"));
    // Limits the wrong way round: the same.
    let json = format!(
        "{{\"v\":1,\"arm\":{}}}",
        arm_json(|f| (f.elbow.min_deg, f.elbow.max_deg) = (90.0, -90.0))
    );
    let o = opened(&hash_of(&json));
    assert!(
        matches!(o.problems.as_slice(), [PartError::Arm(_)]),
        "{:?}",
        o.problems
    );
    assert_eq!(o.shared.arm, Arm::paper());
}

#[test]
fn each_bad_part_is_its_default_and_named() {
    let json = "{\"v\":1,\"target_cm\":[1e30,0,0],\"pitch_deg\":400,\"map\":\"heat\",\"view\":{\"yaw_deg\":1e20,\"pitch_deg\":0,\"distance_cm\":80,\"focus_cm\":[0,0,0]},\"lesson\":{\"id\":\"../../etc\",\"step\":1}}";
    let o = opened(&hash_of(json));
    assert_eq!(o.shared, Shared::default());
    assert_eq!(
        o.problems,
        [
            PartError::Target([1e30, 0.0, 0.0]),
            PartError::Pitch(400.0),
            PartError::Map("heat".to_owned()),
            PartError::View,
            PartError::LessonId("../../etc".to_owned()),
        ]
    );
    // A number too large for f32 is infinite, and refused as out of range.
    let o = opened(&hash_of("{\"v\":1,\"target_cm\":[1e39,0,0]}"));
    assert!(matches!(o.problems.as_slice(), [PartError::Target(_)]));
    // A view at no distance, or looking from the other side of the world.
    for view in [
        "{\"yaw_deg\":0,\"pitch_deg\":0,\"distance_cm\":0,\"focus_cm\":[0,0,0]}",
        "{\"yaw_deg\":0,\"pitch_deg\":0,\"distance_cm\":80,\"focus_cm\":[0,1e6,0]}",
    ] {
        let o = opened(&hash_of(&format!("{{\"v\":1,\"view\":{view}}}")));
        assert_eq!(o.problems, [PartError::View], "{view}");
        assert_eq!(o.shared.view, Orbit::opening());
    }
    // Step 0 and a silly step number are not steps.
    let o = opened(&hash_of(
        "{\"v\":1,\"lesson\":{\"id\":\"joint-limits\",\"step\":0}}",
    ));
    assert!(matches!(
        o.problems.as_slice(),
        [PartError::LessonStep { steps: None, .. }]
    ));
    assert_eq!(o.shared.lesson, None);
    // An absurdly long map name is quoted short.
    let long = "m".repeat(5000);
    let o = opened(&hash_of(&format!("{{\"v\":1,\"map\":\"{long}\"}}")));
    assert!(o.problems[0].to_string().len() < 200, "{}", o.problems[0]);
}

#[test]
fn a_links_lesson_is_found_among_the_shipped_ones() {
    let lessons = crate::lessons::shipped();
    let list = || lessons.iter().map(|l| (l.id.as_str(), l.steps.len()));
    let found = find_lesson(
        list(),
        &LessonAt {
            id: "joint-limits".to_owned(),
            step: 2,
        },
    )
    .unwrap();
    assert_eq!(lessons[found.index].id, "joint-limits");
    assert_eq!((found.step, found.problem), (1, None));
    // No such lesson.
    let e = find_lesson(
        list(),
        &LessonAt {
            id: "no-such-lesson".to_owned(),
            step: 1,
        },
    )
    .unwrap_err();
    assert_eq!(e, PartError::NoSuchLesson("no-such-lesson".to_owned()));
    assert!(e.to_string().contains("ships"), "{e}");
    // No such step: the lesson at its first step, and why.
    let found = find_lesson(
        list(),
        &LessonAt {
            id: "joint-limits".to_owned(),
            step: 99,
        },
    )
    .unwrap();
    assert_eq!(found.step, 0);
    let problem = found.problem.unwrap().to_string();
    assert!(
        problem.contains("has 3 steps") && problem.contains("step 99"),
        "{problem}"
    );
}
