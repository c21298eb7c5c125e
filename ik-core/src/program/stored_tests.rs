//! The stored program's encoding: round trips, the pinned layout, the worst case's size, and
//! every kind of bad record refused for its reason.

use std::vec::Vec;

use proptest::prelude::*;

use super::stored::*;
use super::{Goal, MoveKind, PlanLimits, Waypoint};
use crate::Pose;
use crate::kinematics::target::{PitchPolicy, Target};
use crate::math::deg;
use crate::proto::crc32;

fn sample() -> StoredProgram {
    let mut p = StoredProgram::new(
        ProgramName::new("touch down").unwrap(),
        StoredLimits::default(),
    );
    p.push(StoredWaypoint {
        goal: StoredGoal::Joints([0, 9000, -3000, -6000, 0, 9000]),
        line: false,
        dwell_ms: 0,
    })
    .unwrap();
    p.push(StoredWaypoint {
        goal: StoredGoal::Tip {
            x: 2000,
            y: 0,
            z: 600,
            pitch: Some(-9000),
            wrist_roll: None,
            gripper: Some(15_000),
        },
        line: false,
        dwell_ms: 500,
    })
    .unwrap();
    p.push(StoredWaypoint {
        goal: StoredGoal::Tip {
            x: 2000,
            y: 0,
            z: 300,
            pitch: None,
            wrist_roll: None,
            gripper: None,
        },
        line: true,
        dwell_ms: 0,
    })
    .unwrap();
    p
}

fn record(p: &StoredProgram) -> Vec<u8> {
    let mut buf = [0u8; MAX_PROGRAM_RECORD];
    let n = p.encode_record(&mut buf).unwrap();
    buf[..n].to_vec()
}

/// A record around `body` with a correct header and CRC.
fn wrap(body: &[u8]) -> Vec<u8> {
    let mut v = Vec::from(PROGRAM_MAGIC);
    v.push(PROGRAM_RECORD_VERSION);
    v.extend_from_slice(&(body.len() as u16).to_le_bytes());
    v.extend_from_slice(body);
    let crc = crc32(&v);
    v.extend_from_slice(&crc.to_le_bytes());
    v
}

#[test]
fn a_program_round_trips_through_its_record() {
    let p = sample();
    let r = record(&p);
    assert_eq!(&r[..5], b"RLPG\x01");
    assert_eq!(StoredProgram::decode_record(&r), Ok(p));
    // A fixed-size flash read brings erased bytes after it.
    let mut padded = r.clone();
    padded.extend_from_slice(&[0xFF; 100]);
    assert_eq!(StoredProgram::decode_record(&padded), Ok(p));
    // The program's CRC is its body's.
    assert_eq!(p.crc(), crc32(&r[7..r.len() - 4]));
    assert_eq!(p.info().waypoints, 3);
    assert_eq!(p.info().crc, p.crc());
}

#[test]
fn the_layout_is_pinned() {
    let mut p = StoredProgram::new(ProgramName::new("a").unwrap(), StoredLimits::default());
    p.push(StoredWaypoint {
        goal: StoredGoal::Joints([0, 9000, 0, 0, 0, 9000]),
        line: true,
        dwell_ms: 200,
    })
    .unwrap();
    let mut body = [0u8; 64];
    let n = p.encode_body(&mut body).unwrap();
    #[rustfmt::skip]
    let expect: &[u8] = &[
        0x01, b'a',                                  // name
        0xA8, 0x46, 0xD0, 0x8C, 0x01, 0xF4, 0x03, 0xD0, 0x0F, // limits: 9000 18000 500 2000
        0x01,                                        // one waypoint
        0x01, 0x00, 0xD0, 0x8C, 0x01, 0x00, 0x00, 0x00, 0xD0, 0x8C, 0x01, // Joints([0, 9000, …])
        0x01,                                        // line
        0xC8, 0x01,                                  // 200 ms
    ];
    assert_eq!(&body[..n], expect);
}

fn worst() -> StoredProgram {
    let mut p = StoredProgram::new(
        ProgramName::new(&"~".repeat(NAME_CAPACITY)).unwrap(),
        StoredLimits {
            speed_cdeg_s: u32::MAX,
            accel_cdeg_s2: u32::MAX,
            line_speed_tenth_mm_s: u32::MAX,
            line_accel_tenth_mm_s2: u32::MAX,
        },
    );
    for _ in 0..PROGRAM_CAPACITY {
        p.push(StoredWaypoint {
            goal: StoredGoal::Tip {
                x: i16::MIN,
                y: i16::MIN,
                z: i16::MIN,
                pitch: Some(i16::MIN),
                wrist_roll: Some(i16::MIN),
                gripper: Some(i16::MIN),
            },
            line: true,
            dwell_ms: MAX_DWELL_MS,
        })
        .unwrap();
    }
    p
}

#[test]
fn the_largest_program_fits_the_record_and_is_full() {
    let p = worst();
    let r = record(&p);
    assert!(r.len() <= MAX_PROGRAM_RECORD, "{}", r.len());
    assert_eq!(StoredProgram::decode_record(&r), Ok(p));
    let mut full = p;
    assert_eq!(
        full.push(StoredWaypoint::default()),
        Err(StoredError::TooManyWaypoints {
            count: PROGRAM_CAPACITY + 1
        })
    );
}

#[test]
fn every_kind_of_bad_record_is_refused_for_its_reason() {
    let good = record(&sample());
    let n = good.len();
    let decode = StoredProgram::decode_record;
    assert_eq!(decode(&[]), Err(StoredError::Empty));
    assert_eq!(decode(&[0xFF; 64]), Err(StoredError::BadMagic));
    let mut v = good.clone();
    v[4] = 9;
    assert_eq!(decode(&v), Err(StoredError::Version { found: 9 }));
    for cut in [8, n / 2, n - 1] {
        assert_eq!(
            decode(&good[..cut]),
            Err(StoredError::Length),
            "cut at {cut}"
        );
    }
    let mut v = good.clone();
    v[12] ^= 0x04;
    assert_eq!(decode(&v), Err(StoredError::Crc));
    // Valid CRCs over bodies that are wrong.
    let body = &good[7..n - 4];
    assert_eq!(
        decode(&wrap(&body[..body.len() - 1])),
        Err(StoredError::Malformed)
    );
    let mut longer = body.to_vec();
    longer.push(0);
    assert_eq!(decode(&wrap(&longer)), Err(StoredError::Malformed));
    let mut v = body.to_vec();
    let count_at = 1 + 10 + 9; // name "touch down", default limits
    assert_eq!(v[count_at], 3);
    v[count_at] = 65;
    assert_eq!(
        decode(&wrap(&v)),
        Err(StoredError::TooManyWaypoints { count: 65 })
    );
    v[count_at] = 0;
    v.truncate(count_at + 1);
    assert_eq!(decode(&wrap(&v)), Err(StoredError::NoWaypoints));
    let mut zero = sample();
    zero.limits.speed_cdeg_s = 0;
    assert_eq!(decode(&record(&zero)), Err(StoredError::Limits));
    let mut bad_name = record(&sample());
    bad_name[8] = 0x07; // a control character in the name
    let fixed = wrap(&bad_name[7..bad_name.len() - 4]);
    assert_eq!(decode(&fixed), Err(StoredError::Malformed));
    // A dwell past the limit, pushed around `push`'s check by editing the bytes.
    let mut one = StoredProgram::new(ProgramName::EMPTY, StoredLimits::default());
    one.push(StoredWaypoint {
        dwell_ms: MAX_DWELL_MS,
        ..StoredWaypoint::default()
    })
    .unwrap();
    let mut body = [0u8; 64];
    let len = one.encode_body(&mut body).unwrap();
    let mut b = body[..len - 4].to_vec(); // MAX_DWELL_MS is a 4-byte varint
    b.extend_from_slice(&[0xFF, 0xFF, 0xFF, 0x0F]);
    assert_eq!(decode(&wrap(&b)), Err(StoredError::Dwell { index: 0 }));
    // Every error says what is wrong.
    for e in [
        StoredError::Crc,
        StoredError::Name,
        StoredError::Dwell { index: 2 },
    ] {
        assert!(!std::format!("{e}").is_empty());
    }
}

#[test]
fn planner_waypoints_convert_to_wire_units_and_back() {
    let waypoints = [
        Waypoint {
            goal: Goal::Tip {
                target: Target::new(17.0, -4.0, 6.0).with_pitch(PitchPolicy::Fixed(deg(-90.0))),
                wrist_roll: None,
                gripper: Some(deg(60.0)),
            },
            kind: MoveKind::Joint,
            dwell_s: 0.5,
        },
        Waypoint {
            goal: Goal::Pose(Pose::from_array([0.0, deg(90.0), 0.0, 0.0, 0.0, deg(90.0)])),
            kind: MoveKind::Line,
            dwell_s: 0.0,
        },
    ];
    let limits = PlanLimits::uniform_degrees(60.0, 120.0, 4.0, 20.0);
    let p = StoredProgram::from_waypoints("square", &limits, &waypoints).unwrap();
    assert_eq!(p.len(), 2);
    assert_eq!(p.limits.speed_cdeg_s, 6000);
    assert_eq!(p.limits.to_plan_limits(), limits);
    assert_eq!(
        p.waypoints()[0].goal,
        StoredGoal::Tip {
            x: 1700,
            y: -400,
            z: 600,
            pitch: Some(-9000),
            wrist_roll: None,
            gripper: Some(6000)
        }
    );
    let mut out = [waypoints[0]; PROGRAM_CAPACITY];
    let back = p.to_waypoints(&mut out);
    assert_eq!(back[1], waypoints[1]);
    assert_eq!(back[0].dwell_s, 0.5);

    let too_many = [waypoints[1]; PROGRAM_CAPACITY + 1];
    assert_eq!(
        StoredProgram::from_waypoints("x", &limits, &too_many),
        Err(StoredError::TooManyWaypoints { count: 65 })
    );
    assert_eq!(
        StoredProgram::from_waypoints("x", &limits, &[]),
        Err(StoredError::NoWaypoints)
    );
    assert_eq!(
        StoredProgram::from_waypoints(&"n".repeat(NAME_CAPACITY + 1), &limits, &waypoints),
        Err(StoredError::Name)
    );
    let mut far = waypoints[1];
    far.goal = Goal::Pose(Pose::from_array([deg(350.0), 0.0, 0.0, 0.0, 0.0, 0.0]));
    assert_eq!(
        StoredProgram::from_waypoints("x", &limits, &[waypoints[0], far]),
        Err(StoredError::OutOfRange { index: 1 })
    );
    let mut long = waypoints[1];
    long.dwell_s = 3601.0;
    assert_eq!(
        StoredProgram::from_waypoints("x", &limits, &[long]),
        Err(StoredError::Dwell { index: 0 })
    );
    let mut uneven = limits;
    uneven.joints.max_speed[3] = 1.0;
    assert_eq!(
        StoredProgram::from_waypoints("x", &uneven, &waypoints),
        Err(StoredError::Limits)
    );
    assert_eq!(
        ProgramName::lossy("café au lait, très long nom").as_str(),
        "caf? au lait, tr?s long "
    );
}

#[cfg(feature = "program")]
#[test]
fn the_example_programs_store_and_plan_alike() {
    use super::file::Program;
    let arm = crate::Arm::paper();
    for name in ["square", "wave", "pick-and-place"] {
        let path = std::format!(
            "{}/../assets/programs/{name}.json",
            env!("CARGO_MANIFEST_DIR")
        );
        let program = Program::from_json(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let stored =
            StoredProgram::from_waypoints(&program.name, &program.limits, &program.waypoints)
                .unwrap();
        let r = record(&stored);
        assert_eq!(StoredProgram::decode_record(&r), Ok(stored), "{name}");
        let mut buf = [program.waypoints[0]; PROGRAM_CAPACITY];
        let back = stored.to_waypoints(&mut buf);
        let a = program.plan(&arm, arm.home).unwrap();
        let b =
            super::Trajectory::plan(&arm, &stored.limits.to_plan_limits(), arm.home, back).unwrap();
        assert_eq!(a.ticks(), b.ticks(), "{name}");
        let worst = a
            .samples()
            .zip(b.samples())
            .flat_map(|(x, y)| {
                let (x, y) = (x.pose.to_array(), y.pose.to_array());
                (0..6).map(move |i| (x[i] - y[i]).abs())
            })
            .fold(0.0f32, f32::max);
        assert!(worst < deg(0.01), "{name}: {worst} rad");
        std::println!(
            "{name}: {} waypoints, record {} bytes",
            stored.len(),
            r.len()
        );
    }
}

proptest! {
    #[test]
    fn damaged_records_never_load_wrong(
        flips in proptest::collection::vec((0usize..400, 0u8..8), 1..4),
        cut in 0usize..500,
    ) {
        let good = record(&sample());
        let mut v = good.clone();
        for (at, bit) in flips {
            let i = at % v.len();
            v[i] ^= 1 << bit;
        }
        v.truncate(cut.min(v.len()));
        if let Ok(p) = StoredProgram::decode_record(&v) {
            prop_assert_eq!(p, sample());
        }
    }

    #[test]
    fn any_bytes_decode_without_panicking(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
        let _ = StoredProgram::decode_record(&bytes);
        let _ = StoredProgram::decode_body(&bytes);
        let _ = StoredProgram::decode_record(&wrap(&bytes));
    }
}
