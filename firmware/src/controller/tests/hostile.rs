//! Hostile input: line noise, stray zero bytes, absurd numbers, damaged frames. Each test checks
//! what happens next: nothing moved, nothing stored, and the next good command is served.
//!
//! The console campaign at the end feeds random and mutated-valid lines (deterministic seed); its
//! counts are printed:
//!
//! ```text
//! cargo test -p firmware --release --lib hostile -- --nocapture
//! CONSOLE_CAMPAIGN_CASES=100000 cargo test -p firmware --release --lib console_campaign -- --nocapture
//! ```

use core::cell::{Cell, RefCell};
use std::string::{String, ToString};
use std::vec::Vec;

use campaign::Campaign;
use proptest::prelude::*;

use super::*;

/// What must not change when a command is refused.
#[derive(Debug, PartialEq)]
struct Snapshot {
    target: Pose,
    pose: Pose,
    attached: [bool; 6],
    state: State,
    config: DeviceConfig,
    writes: u32,
    program: ik_core::program::stored::ProgramInfo,
}

impl Rig {
    fn snapshot(&self) -> Snapshot {
        Snapshot {
            target: self.c.target(),
            pose: self.c.pose(),
            attached: self.c.attached(),
            state: self.c.state(),
            config: *self.c.config(),
            writes: self.c.storage().writes(),
            program: self.c.program(),
        }
    }

    /// Ticks through the decoder's silence deadline, as a quiet line would.
    fn quiet(&mut self) {
        self.run_ms(FRAME_SILENCE_MS + 2 * TICK_MS);
    }

    /// `M114`, which must be answered with its two report lines and `ok`.
    fn assert_served(&mut self) -> Vec<String> {
        let report = self.line("M114");
        assert_eq!(report.len(), 3, "M114 not served: {report:?}");
        assert!(
            report[0].starts_with("X:") && report[2] == "ok",
            "{report:?}"
        );
        report
    }

    fn rx_errors(&self) -> u16 {
        self.c.status().rx_errors
    }
}

#[test]
fn one_zero_byte_does_not_deafen_the_console() {
    let mut r = Rig::ready();
    let before = r.snapshot();
    // Ctrl-@ in a terminal, then a command typed a key at a time, one tick apart.
    r.c.receive(b"\0");
    for b in b"M114\r\n" {
        r.c.receive(&[*b]);
        r.tick();
    }
    let heard = r.hear().lines;
    assert_eq!(heard.len(), 3, "{heard:?}");
    assert_eq!(heard[2], "ok");
    assert_eq!(r.snapshot(), before);
    // Ctrl-@ then silence: the decoder goes back to text with nothing to drop.
    r.c.receive(b"\0");
    r.quiet();
    assert!(r.hear().lines.is_empty());
    r.assert_served();
}

#[test]
fn line_noise_with_zeros_is_dropped_counted_and_the_console_answers_again() {
    let mut r = Rig::ready();
    let before = r.snapshot();
    let errors_before = r.rx_errors();
    // 1 KB of noise from a fixed generator, zeros and line ends among it.
    let mut x: u32 = 0x1234_5678;
    let noise: Vec<u8> = (0..1024)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            match x % 9 {
                0 => 0,
                1 => b'\n',
                _ => (x >> 8) as u8,
            }
        })
        .collect();
    // End it in the middle of a "frame", as noise ends in the middle of anything.
    let mut noise = noise;
    noise.extend_from_slice(&[0, 0x41, 0x93, 0x07]);
    for chunk in noise.chunks(37) {
        r.c.receive(chunk);
        r.tick();
    }
    r.quiet();
    let heard = r.hear();
    assert!(heard.acks().is_empty() && heard.nacks().is_empty());
    // The unfinished frame at the end was dropped after the silence, and said so.
    assert_eq!(
        heard.lines.last().map(String::as_str),
        Some(
            "error: bytes after a 0x00 byte were dropped as an unfinished binary frame; type the command again"
        )
    );
    assert!(r.rx_errors() > errors_before, "the noise was counted");
    assert!(r.c.status().flags.contains(Flags::RX_ERROR));
    let report = r.assert_served();
    assert!(
        report[1].contains(&std::format!("rx_errors:{}", r.rx_errors())),
        "M114 shows the count: {report:?}"
    );
    assert_eq!(r.snapshot(), before, "the noise moved nothing");
}

#[test]
fn a_cut_frame_costs_only_itself() {
    let mut r = Rig::ready();
    r.send(HostMessage::Heartbeat { seq: 1 });
    r.hear();
    let cut = frame(&HostMessage::SetJoints {
        seq: 10,
        joints: [1000, 9000, 0, 0, 0, 9000],
        duration_ms: None,
    });
    // Only the closing zero lost: the next frame's opening zero closes it, intact.
    r.c.receive(&cut[..cut.len() - 1]);
    let seq = r.set_joints(HOME_CDEG, None);
    r.tick();
    assert_eq!(r.hear().acks(), [10, seq]);
    for keep in [cut.len() - 2, cut.len() - 3, 5, 2] {
        let target = r.c.target();
        r.c.receive(&cut[..keep]);
        let seq = r.set_joints([-1000, 9000, 0, 0, 0, 9000], None);
        r.tick();
        let heard = r.hear();
        assert_eq!(heard.acks(), [seq], "kept {keep} bytes of the cut frame");
        assert_ne!(r.c.target(), target);
        assert!((to_deg(r.c.target().to_array()[0]) + 10.0).abs() < 1e-3);
        r.run_ms_fed(100);
        // Back to the starting target for the next round.
        r.set_joints(HOME_CDEG, None);
        r.run_ms_fed(500);
        r.hear();
    }
}

#[test]
fn absurd_speeds_and_durations_are_refused_and_nothing_moves() {
    let mut r = Rig::ready();
    let before = r.snapshot();
    for (line, reply) in [
        ("G1 B10 F0.000001", "error: F must be 1 to 600 deg/s"),
        ("G1 B10 F0", "error: F must be 1 to 600 deg/s"),
        ("G1 B10 F601", "error: F must be 1 to 600 deg/s"),
        ("G0 X20 Y0 Z15 F0.5", "error: F must be 1 to 600 deg/s"),
        ("G1 B10 T60001", "error: T must be 0 to 60000 ms"),
        ("M250 J0 V0", "error: V must be 1 to 600 deg/s"),
        ("M251 T60001", "error: T must be 0 to 60000 ms"),
        (
            "M251 T20",
            "error: watchdog timeout must be 0 (off) or 40 to 60000 ms",
        ),
    ] {
        assert_eq!(r.line(line), [reply], "{line}");
        r.tick();
        assert_eq!(r.snapshot(), before, "{line} changed something");
    }
    // The bounds themselves are accepted.
    assert_eq!(r.line("G1 B10 F1 T60000"), ["ok"]);
    r.tick();
    assert!((to_deg(r.c.target().to_array()[0]) - 10.0).abs() < 1e-3);
    assert_eq!(r.line("M0"), ["ok"]);

    // Binary: a duration over a minute gets a nack, and the next frame is served.
    let mut r = Rig::ready();
    r.send(HostMessage::Heartbeat { seq: 1 });
    r.hear();
    let before = r.snapshot();
    r.set_joints([1000, 9000, 0, 0, 0, 9000], Some(60_001));
    r.send(HostMessage::MoveTo {
        seq: 50,
        x: 2000,
        y: 0,
        z: 1500,
        pitch: Pitch::Auto,
        duration_ms: Some(65_535),
    });
    r.tick();
    let heard = r.hear();
    assert_eq!(
        heard.nacks(),
        [Reason::DurationTooLong, Reason::DurationTooLong]
    );
    assert_eq!(r.snapshot(), before);
    let seq = r.set_joints([1000, 9000, 0, 0, 0, 9000], Some(60_000));
    r.tick();
    assert_eq!(r.hear().acks(), [seq]);
}

#[test]
fn a_refused_configuration_names_its_real_cause() {
    let mut r = Rig::ready();
    let before = r.snapshot();
    for (line, reply) in [
        (
            "M250 J4 K1 L-200 U200",
            "error: wrist roll limits -200.0 deg to 200.0 deg span 400.0 deg, more than a full turn; narrow them to at most 360 deg",
        ),
        (
            "M250 J0 L-90 U-95",
            "error: base lower limit lies above its upper limit",
        ),
        (
            "M250 J2 A0 B30000",
            "error: elbow servo needs us/deg above 0 and min pulse below max pulse, at most 20000 us",
        ),
    ] {
        assert_eq!(r.line(line), [reply], "{line}");
        assert_eq!(r.snapshot(), before, "{line} changed something");
    }
    r.assert_served();
}

/// Valid console lines the campaign mutates.
const VALID: &[&str] = &[
    "G0 X20 Y0 Z15",
    "G0 X15 Y5 Z10 P-90 F60",
    "G0 Z20",
    "G1 B10 S80 E-10 W0 T500",
    "J B-20 F30",
    "G1 R10 G45",
    "G28",
    "M114",
    "M115",
    "M503",
    "M250 J0 L-80 U80",
    "M250 J5 V120",
    "M251 T600 D0",
    "help",
    // A one-waypoint upload, stored, reported and run: mutated, they hit every program refusal.
    "M800 N1 F60 \"wave\"",
    "M801 I0 B10 S80 E-10 W0 R0 G90 T100",
    "M801 I0 X20 Y0 Z15 P-90 L1",
    "M802",
    "M803",
    "M804",
];

/// Numbers a careless user or a noisy line produces.
const ABSURD: &[&str] = &[
    "0", "-0", "0.000001", "99999999", "-99999", "360.5", "65536", "60001", ".", "-", "1.2.3",
    "+-1",
];

#[derive(Clone, Debug)]
enum Input {
    /// Any printable line.
    Printable(String),
    /// Any bytes at all (zeros and line ends among them).
    Bytes(Vec<u8>),
    /// A valid line, mutated.
    Mutated {
        line: usize,
        edits: Vec<(usize, u8, u8)>,
    },
}

fn input() -> impl Strategy<Value = Input> {
    prop_oneof![
        2 => "[ -~]{0,110}".prop_map(Input::Printable),
        1 => proptest::collection::vec(
            prop_oneof![4 => any::<u8>(), 1 => Just(0u8), 1 => Just(b'\n')],
            0..160,
        )
        .prop_map(Input::Bytes),
        4 => (
            0..VALID.len(),
            proptest::collection::vec((any::<usize>(), 0u8..6, any::<u8>()), 1..4)
        )
            .prop_map(|(line, edits)| Input::Mutated { line, edits }),
    ]
}

/// A valid line with edits: delete, insert or replace a character, swap in an absurd number,
/// cut the line short, or repeat a word.
fn mutate(line: &str, edits: &[(usize, u8, u8)]) -> String {
    let mut s: Vec<u8> = line.as_bytes().to_vec();
    for &(at, kind, value) in edits {
        let n = s.len().max(1);
        let at = at % n;
        let printable = 0x20 + value % 95;
        match kind {
            0 if !s.is_empty() => {
                s.remove(at);
            }
            1 => s.insert(at.min(s.len()), printable),
            2 if !s.is_empty() => s[at] = printable,
            3 => {
                // Replace the number after the letter nearest `at` with an absurd one.
                if let Some(start) = (0..s.len())
                    .cycle()
                    .skip(at)
                    .take(s.len())
                    .find(|&i| s[i].is_ascii_alphabetic())
                {
                    let from = start + 1;
                    let to = (from..s.len())
                        .find(|&i| !(s[i].is_ascii_digit() || b".-+".contains(&s[i])))
                        .unwrap_or(s.len());
                    let absurd = ABSURD[usize::from(value) % ABSURD.len()].as_bytes();
                    s.splice(from..to, absurd.iter().copied());
                }
            }
            4 => s.truncate(at),
            _ => {
                let word: Vec<u8> = s.iter().copied().take_while(|b| *b != b' ').collect();
                s.extend_from_slice(b" ");
                s.extend_from_slice(&word);
            }
        }
    }
    String::from_utf8_lossy(&s).into_owned()
}

#[derive(Default)]
struct Counts {
    cases: Cell<u64>,
    refused: Cell<u64>,
    accepted: Cell<u64>,
    silent: Cell<u64>,
    with_zero: Cell<u64>,
}

fn bump(c: &Cell<u64>) {
    c.set(c.get() + 1);
}

/// This campaign's size (`CONSOLE_CAMPAIGN_CASES`, default 3 000).
const CAMPAIGN: Campaign = Campaign {
    variable: "CONSOLE_CAMPAIGN_CASES",
    default_cases: 3_000,
};

fn cases() -> u32 {
    CAMPAIGN.cases()
}

/// One input through the console: a refusal changes nothing; a line without a zero is always
/// answered, unless blank; the next good command is served whatever came before.
fn run_case(r: &mut Rig, input: &Input, counts: &Counts) -> Result<(), TestCaseError> {
    let bytes: Vec<u8> = match input {
        Input::Printable(s) => s.as_bytes().to_vec(),
        Input::Bytes(b) => b.clone(),
        Input::Mutated { line, edits } => mutate(VALID[*line], edits).into_bytes(),
    };
    let mut stream = bytes.clone();
    stream.extend_from_slice(b"\r\n");
    r.hear();
    let before = r.snapshot();
    r.c.receive(&stream);
    r.tick();
    r.quiet();
    let heard = r.hear();
    prop_assert!(
        heard.acks().is_empty() && heard.nacks().is_empty(),
        "noise made a frame"
    );
    let terminal: Vec<&String> = heard
        .lines
        .iter()
        .filter(|l| *l == "ok" || l.starts_with("error: "))
        .collect();
    let any_ok = terminal.iter().any(|l| *l == "ok");
    if terminal.is_empty() {
        bump(&counts.silent);
    } else if any_ok {
        bump(&counts.accepted);
    } else {
        bump(&counts.refused);
        // Refused, everything: nothing moved, nothing changed, nothing stored.
        prop_assert_eq!(
            r.snapshot(),
            before,
            "refused {:?} changed something",
            stream
        );
    }
    if stream.contains(&0) {
        bump(&counts.with_zero);
    } else {
        // Without a zero byte every line gets an answer, unless it is blank or a comment.
        let blank = stream.split(|b| *b == b'\n' || *b == b'\r').all(|l| {
            let text = String::from_utf8_lossy(l);
            let code = text.split(';').next().unwrap_or("");
            code.trim().is_empty()
        });
        prop_assert!(
            !terminal.is_empty() || blank,
            "no answer to {:?}: {:?}",
            String::from_utf8_lossy(&stream),
            heard.lines
        );
    }
    // The next good command is served.
    let report = r.line("M114");
    prop_assert_eq!(report.len(), 3, "M114 after {:?}: {:?}", stream, report);
    prop_assert_eq!(report[2].as_str(), "ok");
    // Undo what an accepted command did, so every case starts from the same arm.
    if *r.c.config() != DeviceConfig::paper() {
        prop_assert_eq!(r.line("M502"), ["ok".to_string()]);
    }
    if r.c.state() != State::Idle || r.c.target() != r.c.config().home() {
        r.line("M0");
        r.line("M17");
        r.line("G28");
        r.run_until_idle();
        r.run_ms(3_000);
    }
    Ok(())
}

#[test]
fn console_campaign() {
    let counts = Counts::default();
    let rig = RefCell::new(Rig::ready());
    CAMPAIGN
        .runner(7)
        .run(&input(), |input| {
            bump(&counts.cases);
            run_case(&mut rig.borrow_mut(), &input, &counts)
        })
        .unwrap();
    std::println!(
        "console campaign: {} inputs, {} refused (nothing changed), {} accepted, {} silent \
         (blank, comment, or after a zero byte), {} held a zero byte; M114 served after every one",
        counts.cases.get(),
        counts.refused.get(),
        counts.accepted.get(),
        counts.silent.get(),
        counts.with_zero.get(),
    );
    assert!(counts.refused.get() > u64::from(cases()) / 4);
    assert!(counts.accepted.get() > u64::from(cases()) / 50);
}

/// Every frame of an upload of `waypoints` (begin, waypoints, store with their CRC).
fn upload_frames(
    name: &str,
    waypoints: &[ik_core::program::stored::StoredWaypoint],
) -> Vec<Vec<u8>> {
    use ik_core::program::stored::{ProgramName, StoredLimits, StoredProgram};
    let mut program = StoredProgram::new(ProgramName::lossy(name), StoredLimits::default());
    for w in waypoints {
        let _ = program.push(*w);
    }
    let mut frames = std::vec![frame(&HostMessage::BeginProgram {
        seq: 1,
        count: waypoints.len() as u8,
        name: program.name,
        limits: program.limits,
    })];
    for (i, w) in waypoints.iter().enumerate() {
        frames.push(frame(&HostMessage::ProgramWaypoint {
            seq: 2 + i as u16,
            index: i as u8,
            waypoint: *w,
        }));
    }
    frames.push(frame(&HostMessage::StoreProgram {
        seq: 100,
        crc: program.crc(),
    }));
    frames
}

#[test]
fn a_damaged_upload_never_stores_and_the_next_command_is_served() {
    use ik_core::program::stored::{StoredGoal, StoredWaypoint};
    let waypoints = [
        StoredWaypoint {
            goal: StoredGoal::Joints([1000, 8000, -1000, 0, 0, 9000]),
            line: false,
            dwell_ms: 100,
        },
        StoredWaypoint {
            goal: StoredGoal::Tip {
                x: 1700,
                y: -400,
                z: 600,
                pitch: Some(-9000),
                wrist_roll: None,
                gripper: None,
            },
            line: false,
            dwell_ms: 0,
        },
    ];
    let frames = upload_frames("two", &waypoints);
    for damaged in 1..frames.len() - 1 {
        for at in [2, frames[damaged].len() / 2, frames[damaged].len() - 2] {
            let mut r = Rig::ready();
            let before = r.snapshot();
            for (i, f) in frames.iter().enumerate() {
                let f = if i == damaged {
                    corrupt(f, &[(at, 5)])
                } else {
                    f.clone()
                };
                r.c.receive(&f);
            }
            r.tick();
            let heard = r.hear();
            assert_eq!(
                heard.nacks().len(),
                1 + frames.len() - 2 - damaged,
                "{damaged} {at}"
            );
            assert!(!heard.acks().contains(&100), "a damaged upload was stored");
            assert_eq!(r.snapshot(), before);
            assert!(r.rx_errors() >= 1);
            r.run_ms(BINARY_SESSION_MS + 100);
            r.assert_served();
        }
    }
    // Undamaged, the same frames store it.
    let mut r = Rig::ready();
    for f in &frames {
        r.c.receive(f);
    }
    let heard = r.hear();
    assert!(heard.acks().contains(&100), "{:?}", heard.nacks());
    assert_eq!(r.c.program().waypoints, 2);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Uploads of any values by frames: never a panic; stored only when the arm can run it, and
    /// then exactly what was sent; the arm never moves on an upload.
    #[test]
    fn any_upload_is_stored_whole_or_refused(
        waypoints in proptest::collection::vec(
            (any::<[i16; 6]>(), any::<bool>(), 0u32..5_000, any::<bool>()),
            1..6,
        ),
    ) {
        use ik_core::program::stored::{StoredGoal, StoredWaypoint};
        let waypoints: Vec<StoredWaypoint> = waypoints
            .iter()
            .map(|&(v, tip, dwell_ms, line)| StoredWaypoint {
                goal: if tip {
                    StoredGoal::Tip {
                        x: v[0] / 64,
                        y: v[1] / 64,
                        z: v[2] / 64,
                        pitch: Some(v[3] / 2),
                        wrist_roll: None,
                        gripper: Some(v[5] / 4),
                    }
                } else {
                    StoredGoal::Joints(v.map(|a| a / 2))
                },
                line,
                dwell_ms,
            })
            .collect();
        let mut r = Rig::ready();
        let pose = r.c.pose();
        for f in upload_frames("any", &waypoints) {
            r.c.receive(&f);
        }
        r.tick();
        let stored = r.hear().acks().contains(&100);
        let info = r.c.program();
        prop_assert_eq!(stored, info.waypoints as usize == waypoints.len());
        prop_assert_eq!(r.c.pose(), pose);
        prop_assert_eq!(r.c.state(), State::Idle);
    }
}
