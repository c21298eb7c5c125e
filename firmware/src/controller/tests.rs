//! The controller on the host: every rule in the module docs, driven through bytes.

use std::string::String;
use std::vec::Vec;

use proptest::prelude::*;

use super::machine::factory_motion;
use super::*;
use crate::storage::{self, MemoryStorage};
use ik_core::math::to_deg;
use ik_core::proto::{
    ConfigItem, DeviceMessage, JointConfig, Pitch, Reason, WatchdogAction, WatchdogConfig,
};
use ik_core::{Joint, Target};

/// A controller, a clock and a reader of what it says.
struct Rig {
    c: Controller<MemoryStorage>,
    now: u32,
    decoder: Decoder<DeviceMessage, { proto::MAX_REPLY_LINE }>,
    seq: u16,
    /// What was heard since the last `hear`, drained every tick as a serial port would.
    heard: Heard,
}

#[derive(Debug, Default)]
struct Heard {
    messages: Vec<DeviceMessage>,
    lines: Vec<String>,
    errors: usize,
}

impl Heard {
    fn acks(&self) -> Vec<u16> {
        self.messages
            .iter()
            .filter_map(|m| match m {
                DeviceMessage::Ack { seq } => Some(*seq),
                _ => None,
            })
            .collect()
    }

    fn nacks(&self) -> Vec<Reason> {
        self.messages
            .iter()
            .filter_map(|m| match m {
                DeviceMessage::Nack { reason, .. } => Some(*reason),
                _ => None,
            })
            .collect()
    }

    fn statuses(&self) -> Vec<Status> {
        self.messages
            .iter()
            .filter_map(|m| match m {
                DeviceMessage::Status(s) => Some(*s),
                _ => None,
            })
            .collect()
    }
}

fn frame(m: &HostMessage) -> Vec<u8> {
    let mut buf = [0u8; proto::MAX_FRAME];
    let n = proto::encode(m, &mut buf).unwrap();
    buf[..n].to_vec()
}

impl Rig {
    fn with_storage(storage: MemoryStorage) -> Self {
        let mut options = Options::new(Chip::Simulator);
        options.banner = false;
        Self {
            c: Controller::new(storage, options),
            now: 1_000,
            decoder: Decoder::new(),
            seq: 0,
            heard: Heard::default(),
        }
    }

    fn new() -> Self {
        Self::with_storage(MemoryStorage::new())
    }

    /// Powered up and through the soft start.
    fn ready() -> Self {
        let mut r = Self::new();
        r.run_until_idle();
        r.hear();
        r
    }

    fn tick(&mut self) {
        self.c.tick(self.now);
        self.now = self.now.wrapping_add(TICK_MS);
        self.drain();
    }

    /// Reads what the controller sent into `heard`.
    fn drain(&mut self) {
        let mut buf = [0u8; 64];
        loop {
            let n = self.c.read_output(&mut buf);
            if n == 0 {
                break;
            }
            let heard = &mut self.heard;
            self.decoder.feed(&buf[..n], |r| match r {
                Received::Message(m) => heard.messages.push(m),
                Received::Line(l) => heard.lines.push(String::from(l)),
                Received::Error(_) => heard.errors += 1,
            });
        }
    }

    fn run_ms(&mut self, ms: u32) {
        for _ in 0..ms / TICK_MS {
            self.tick();
        }
    }

    fn run_until_idle(&mut self) {
        for _ in 0..2_000 {
            self.tick();
            if self.c.state() == State::Idle {
                return;
            }
        }
        panic!("never idle: {:?}", self.c.state());
    }

    fn send(&mut self, m: HostMessage) {
        self.c.receive(&frame(&m));
    }

    fn next_seq(&mut self) -> u16 {
        self.seq = self.seq.wrapping_add(1);
        self.seq
    }

    fn set_joints(&mut self, cdeg: [i16; 6], duration_ms: Option<u16>) -> u16 {
        let seq = self.next_seq();
        self.send(HostMessage::SetJoints {
            seq,
            joints: cdeg,
            duration_ms,
        });
        seq
    }

    fn line(&mut self, line: &str) -> Vec<String> {
        self.hear();
        self.c.receive(line.as_bytes());
        self.c.receive(b"\n");
        self.hear().lines
    }

    fn hear(&mut self) -> Heard {
        self.drain();
        let heard = core::mem::take(&mut self.heard);
        assert_eq!(heard.errors, 0, "the controller sent a bad frame or line");
        heard
    }

    /// Runs for `ms`, feeding the watchdog every 100 ms as a streaming host would.
    fn run_ms_fed(&mut self, ms: u32) {
        for i in 0..ms / TICK_MS {
            if i % 5 == 0 {
                let seq = self.next_seq();
                self.send(HostMessage::Heartbeat { seq });
            }
            self.tick();
        }
    }

    fn pulses(&self) -> [f32; 6] {
        self.c.pulses_us()
    }
}

const HOME_CDEG: [i16; 6] = [0, 9000, 0, 0, 0, 9000];

#[test]
fn factory_config_is_valid() {
    assert_eq!(DeviceConfig::paper().validate(), Ok(()));
    let _ = factory_motion();
    assert_eq!(FIRMWARE_VERSION, [0, 1, 0]);
    assert_eq!(parse_version("12.3.45-rc1"), [12, 3, 45]);
}

#[test]
fn soft_start_attaches_hand_first_then_idles_at_home() {
    let mut r = Rig::new();
    assert_eq!(r.c.state(), State::Starting);
    assert_eq!(
        r.pulses(),
        [0.0; 6],
        "nothing attached before the first tick"
    );
    let mut order = Vec::new();
    let mut seen = [false; 6];
    for _ in 0..(6 * ATTACH_STAGGER_MS / TICK_MS) {
        r.tick();
        for (i, on) in r.c.attached().iter().enumerate() {
            if *on && !seen[i] {
                seen[i] = true;
                order.push((Joint::ALL[i], r.now));
            }
        }
    }
    let joints: Vec<Joint> = order.iter().map(|(j, _)| *j).collect();
    assert_eq!(joints, ATTACH_ORDER);
    // Each on the first tick at or after its due time, 250 ms apart.
    let t0 = order[0].1;
    for (k, (_, t)) in order.iter().enumerate() {
        let due = t0 + k as u32 * ATTACH_STAGGER_MS;
        assert!(*t >= due && *t < due + TICK_MS, "{k}: {t} vs {due}");
    }
    r.run_until_idle();
    for p in r.pulses() {
        // 500 µs + 90° × 11.111 µs/° = 1499.99 µs
        assert!((p - 1500.0).abs() < 0.05, "{p}");
    }
}

#[test]
fn a_detach_before_the_first_tick_keeps_the_outputs_off() {
    for detach in [&b"M18\n"[..], b"M112\n"] {
        let mut r = Rig::new();
        r.c.receive(detach);
        r.run_ms(3_000);
        assert_eq!(r.c.state(), State::Detached);
        assert_eq!(r.c.attached(), [false; 6], "{detach:?}");
        assert_eq!(r.pulses(), [0.0; 6]);
        // Attach then soft-starts as after any detach.
        r.c.receive(b"M17\n");
        r.run_until_idle();
        assert_eq!(r.c.attached(), [true; 6]);
    }
}

#[test]
fn soft_start_moves_slowly_from_park_to_home() {
    let mut config = DeviceConfig::paper();
    config.joints[1].park_cdeg = 3000; // shoulder parked at 30°, home is 90°
    let mut storage = MemoryStorage::new();
    storage::store_config(&mut storage, &config).unwrap();
    let mut r = Rig::with_storage(storage);
    let mut last = None;
    let mut ticks = 0;
    while r.c.state() != State::Idle {
        r.tick();
        ticks += 1;
        let s = to_deg(r.c.pose().to_array()[1]);
        if let Some(prev) = last {
            let step: f32 = s - prev;
            assert!(step.abs() <= SOFT_START_SPEED_DPS / 50.0 + 1e-3, "{step}");
        }
        last = Some(s);
        assert!(ticks < 1000);
    }
    // 60° at 30 °/s after 1.25 s of attaching.
    assert!(ticks >= (2000 + 1250) / 20, "{ticks}");
    assert!((to_deg(r.c.pose().to_array()[1]) - 90.0).abs() < 1e-3);
}

#[test]
fn moves_wait_for_the_soft_start() {
    let mut r = Rig::new();
    r.tick();
    r.set_joints(HOME_CDEG, None);
    assert_eq!(r.hear().nacks(), [Reason::Busy]);
}

#[test]
fn set_joints_is_acked_and_slew_limited() {
    let mut r = Rig::ready();
    let seq = r.set_joints([4500, 9000, 0, 0, 0, 9000], None);
    let heard = r.hear();
    assert_eq!(heard.acks(), [seq]);
    assert_eq!(r.c.state(), State::Moving);
    assert!(
        (r.pulses()[0] - 1500.0).abs() < 0.05,
        "pulses change on the tick"
    );
    r.tick();
    assert_eq!(r.c.state(), State::Moving);
    // 90 °/s → 1.8° per tick → 20 µs on an 11.111 µs/° servo.
    assert!((r.pulses()[0] - 1520.0).abs() < 0.01, "{}", r.pulses()[0]);
    r.run_ms_fed(500);
    assert_eq!(r.c.state(), State::Idle);
    assert!((r.pulses()[0] - 2000.0).abs() < 0.05);
    let s = r.c.status();
    assert_eq!(s.seq, seq, "heartbeats do not change the target's seq");
    assert_eq!(s.joints[0], 4500);
    assert_eq!(s.pulses_us[0], 2000);
}

#[test]
fn a_joint_on_its_limit_within_the_slack_is_taken_and_its_pulse_stays_in_range() {
    let mut r = Rig::ready();
    r.set_joints([9005, 9000, 0, 0, 0, 9000], None);
    assert!(r.hear().nacks().is_empty());
    r.run_ms_fed(2000);
    let pulse = r.pulses()[0];
    assert!(pulse <= 2500.0 && pulse > 2499.0, "{pulse}");
}

#[test]
fn out_of_limit_targets_are_refused_and_nothing_moves() {
    let mut r = Rig::ready();
    let before = (r.c.target(), r.pulses());
    // Limits hold to within ik-core's LIMIT_SLACK (1e-3 rad, 0.057°): 0.06° past is refused.
    r.set_joints([9006, 9000, 0, 0, 0, 9000], None);
    r.set_joints([0, -6, 0, 0, 0, 9000], None);
    r.set_joints([0, 9000, 0, 0, 0, 18006], Some(100));
    r.set_joints([i16::MAX; 6], None);
    assert_eq!(
        r.hear().nacks(),
        [
            Reason::JointLimit { joint: 0 },
            Reason::JointLimit { joint: 1 },
            Reason::JointLimit { joint: 5 },
            Reason::JointLimit { joint: 0 },
        ]
    );
    r.tick();
    assert!(r.hear().statuses()[0].flags.contains(Flags::REJECTED));
    r.run_ms(200);
    assert_eq!((r.c.target(), r.pulses()), before);
    assert!(
        !r.hear().statuses()[0].flags.contains(Flags::REJECTED),
        "reported once"
    );
    // Exactly on the limit is fine.
    r.set_joints([9000, 0, -9000, 9000, -9000, 18000], None);
    assert_eq!(r.hear().nacks(), []);
}

#[test]
fn move_to_solves_on_the_device() {
    let mut r = Rig::ready();
    let seq = r.next_seq();
    r.send(HostMessage::MoveTo {
        seq,
        x: 1000,
        y: 0,
        z: 3000,
        pitch: Pitch::Auto,
        duration_ms: None,
    });
    assert_eq!(r.hear().acks(), [seq]);
    let expect =
        r.c.arm()
            .solve_near(Target::new(10.0, 0.0, 30.0), &r.c.arm().home.joints)
            .unwrap();
    let t = r.c.target().joints.to_array();
    for (a, b) in t.iter().zip(expect.joints.to_array()) {
        assert!((a - b).abs() < 1e-5);
    }
    r.run_ms(3000);
    let tip = r.c.arm().tip(&r.c.pose().joints);
    assert!(
        (tip[0] - 10.0).abs() < 1e-3 && (tip[2] - 30.0).abs() < 1e-3,
        "{tip:?}"
    );

    for (m, reason) in [
        (
            HostMessage::MoveTo {
                seq: 50,
                x: 6000,
                y: 0,
                z: 1100,
                pitch: Pitch::Auto,
                duration_ms: None,
            },
            Reason::OutOfReach,
        ),
        (
            HostMessage::MoveTo {
                seq: 51,
                x: 3500,
                y: 0,
                z: 1100,
                pitch: Pitch::Fixed(9000),
                duration_ms: None,
            },
            Reason::PitchInfeasible,
        ),
    ] {
        let before = r.c.target();
        r.send(m);
        let heard = r.hear();
        assert_eq!(heard.nacks(), [reason], "{heard:?}");
        assert_eq!(r.c.target(), before);
    }
}

#[test]
fn synchronised_moves_arrive_together_and_take_their_time() {
    let mut r = Rig::ready();
    r.set_joints([4500, 4500, 4500, -900, 0, 9000], Some(2000));
    r.hear();
    let mut ticks = 0;
    r.tick();
    while r.c.state() == State::Moving {
        r.tick();
        ticks += 1;
    }
    assert!((99..=101).contains(&ticks), "{ticks}");
}

#[test]
fn stop_latches_until_home_or_attach() {
    let mut r = Rig::ready();
    r.set_joints([4500, 9000, 0, 0, 0, 9000], None);
    r.run_ms(100);
    r.send(HostMessage::Stop { seq: 9 });
    assert_eq!(r.hear().acks().last(), Some(&9));
    let held = r.c.pose().to_array();
    r.run_ms(200);
    assert_eq!(r.c.pose().to_array(), held);
    assert_eq!(r.c.state(), State::Stopped);
    r.set_joints(HOME_CDEG, None);
    assert_eq!(r.hear().nacks(), [Reason::Stopped]);
    r.send(HostMessage::Attach { seq: 10 });
    r.hear();
    assert_eq!(r.c.state(), State::Idle);
    r.send(HostMessage::Stop { seq: 11 });
    r.send(HostMessage::Home { seq: 12 });
    assert_eq!(r.hear().acks(), [11, 12]);
    r.run_until_idle();
    assert!((r.pulses()[0] - 1500.0).abs() < 0.05);
}

#[test]
fn detach_turns_outputs_off_and_attach_soft_starts() {
    let mut r = Rig::ready();
    r.set_joints([3000, 9000, 0, 0, 0, 9000], None);
    r.run_ms(1000);
    let pose = r.c.pose().to_array();
    r.send(HostMessage::Detach { seq: 3 });
    r.tick();
    assert_eq!(r.pulses(), [0.0; 6]);
    assert_eq!(r.c.status().pulses_us, [0; 6]);
    r.set_joints(HOME_CDEG, None);
    assert_eq!(r.hear().nacks(), [Reason::Detached]);
    r.send(HostMessage::Attach { seq: 4 });
    r.tick();
    assert_eq!(r.c.state(), State::Starting);
    assert_eq!(r.c.attached().iter().filter(|a| **a).count(), 1);
    r.run_until_idle();
    assert_eq!(
        r.c.pose().to_array(),
        pose,
        "attach resumes the last pose, no move"
    );
    assert!(r.pulses().iter().all(|p| *p > 0.0));
    // Home from detached: soft start, then home.
    r.send(HostMessage::Detach { seq: 5 });
    r.send(HostMessage::Home { seq: 6 });
    r.run_until_idle();
    assert!((r.pulses()[0] - 1500.0).abs() < 0.05);
}

#[test]
fn watchdog_holds_when_a_streaming_host_goes_silent() {
    let mut r = Rig::ready();
    // Stream a slow sweep, then go quiet mid-move.
    for i in 0..10 {
        r.set_joints([i * 100, 9000, 0, 0, 0, 9000], None);
        r.tick();
    }
    r.set_joints([9000, 9000, 0, 0, 0, 9000], None);
    r.tick();
    r.run_ms(480);
    assert_eq!(r.c.state(), State::Moving, "not yet");
    r.run_ms(60);
    assert_eq!(r.c.state(), State::Holding);
    assert!(r.c.status().flags.contains(Flags::WATCHDOG));
    let held = r.c.pose().to_array();
    r.run_ms(1000);
    assert_eq!(r.c.pose().to_array(), held);
    assert!(r.pulses().iter().all(|p| *p > 0.0), "still powered");
    // The host comes back: streaming resumes.
    r.set_joints([9000, 9000, 0, 0, 0, 9000], None);
    assert!(!r.c.status().flags.contains(Flags::WATCHDOG));
    r.tick();
    assert_eq!(r.c.state(), State::Moving);
}

#[test]
fn a_discrete_move_is_not_streaming() {
    let mut r = Rig::ready();
    r.set_joints(HOME_CDEG, None);
    r.set_joints([4500, 4500, 4500, -900, 0, 9000], Some(2000));
    r.run_ms(2500);
    assert_eq!(r.c.state(), State::Idle, "completes: no watchdog");
    assert!(!r.c.status().flags.contains(Flags::WATCHDOG));
}

#[test]
fn watchdog_can_detach_instead() {
    let mut r = Rig::ready();
    r.send(HostMessage::SetConfig {
        seq: 1,
        item: ConfigItem::Watchdog(WatchdogConfig {
            timeout_ms: 300,
            action: WatchdogAction::Detach,
        }),
    });
    assert_eq!(r.hear().acks(), [1]);
    r.set_joints(HOME_CDEG, None);
    r.run_ms(280);
    assert_eq!(r.c.state(), State::Idle);
    r.run_ms(60);
    assert_eq!(r.c.state(), State::Detached);
    assert_eq!(r.pulses(), [0.0; 6]);
}

#[test]
fn heartbeats_keep_the_watchdog_fed_and_text_users_have_none() {
    let mut r = Rig::ready();
    r.set_joints(HOME_CDEG, None);
    for _ in 0..20 {
        let seq = r.next_seq();
        r.send(HostMessage::Heartbeat { seq });
        r.run_ms(200);
    }
    assert_eq!(r.c.state(), State::Idle);
    assert!(!r.c.status().flags.contains(Flags::WATCHDOG));

    let mut r = Rig::ready();
    assert_eq!(r.line("G1 B20"), ["ok"]);
    r.run_ms(5000);
    assert_eq!(r.c.state(), State::Idle);
    assert!((to_deg(r.c.pose().to_array()[0]) - 20.0).abs() < 1e-3);
}

#[test]
fn status_streams_only_in_a_binary_session() {
    let mut r = Rig::ready();
    r.run_ms(1000);
    assert!(
        r.hear().statuses().is_empty(),
        "no binary noise for a terminal"
    );
    r.send(HostMessage::Hello {
        version: proto::VERSION,
    });
    let heard = r.hear();
    assert!(
        matches!(heard.messages[..], [DeviceMessage::Hello(info)] if info.chip == Chip::Simulator && info.protocol == proto::VERSION && info.tick_hz == 50)
    );
    r.run_ms(1000);
    assert_eq!(r.hear().statuses().len(), 50, "every tick");
    r.run_ms(1500);
    let tail = r.hear().statuses().len();
    assert!(
        (45..=50).contains(&tail),
        "ends {BINARY_SESSION_MS} ms after the last frame: {tail}"
    );
    r.run_ms(1000);
    assert!(r.hear().statuses().is_empty());
}

#[test]
fn status_every_n_ticks() {
    let mut options = Options::new(Chip::Virtual);
    options.status_every = 5;
    options.banner = false;
    let mut c = Controller::new(MemoryStorage::new(), options);
    let f = frame(&HostMessage::Heartbeat { seq: 1 });
    c.receive(&f);
    let mut decoder = Decoder::<DeviceMessage, { proto::MAX_REPLY_LINE }>::new();
    for t in 0..50 {
        c.tick(t * 20);
    }
    let mut n = 0;
    let out = c.output().to_vec();
    c.consume_output(out.len());
    decoder.feed(&out, |r| {
        if let Received::Message(DeviceMessage::Status(_)) = r {
            n += 1;
        }
    });
    assert_eq!(n, 10);
}

#[test]
fn text_commands() {
    let mut r = Rig::ready();
    let report = r.line("M114");
    assert_eq!(report.len(), 3, "{report:?}");
    assert!(
        report[0].starts_with("X:0.00 Y:0.00 Z:47.50 P:90.00 B:0.00 S:90.00"),
        "{report:?}"
    );
    assert!(report[0].ends_with("state:idle"));
    assert!(report[1].starts_with("pulses_us:1500 1500 1500 1500 1500 1500"));
    assert_eq!(report[2], "ok");
    assert_eq!(r.line("G0 X10 Y0 Z30"), ["ok"]);
    r.run_ms(3000);
    let report = r.line("m114");
    assert!(
        report[0].starts_with("X:10.00 Y:0.00 Z:30.00"),
        "{report:?}"
    );
    // Omitted coordinates keep the current ones.
    assert_eq!(r.line("G0 X20 Z2 P-90"), ["ok"]);
    r.run_ms(3000);
    let report = r.line("M114");
    assert!(
        report[0].starts_with("X:20.00 Y:0.00 Z:2.00 P:-90.00"),
        "{report:?}"
    );
    assert_eq!(r.line("  g1 b-10 t500 ; comment"), ["ok"]);
    r.run_ms(1000);
    assert!((to_deg(r.c.pose().to_array()[0]) + 10.0).abs() < 1e-3);

    let e = r.line("G0 X60 Y0 Z11");
    assert_eq!(e.len(), 1);
    assert_eq!(
        e,
        [
            "error: target is 60.00 cm from the shoulder, beyond the arm's reach of 36.50 cm; move it closer"
        ]
    );
    // IK refusals name degrees in ASCII.
    let e = r.line("G0 X5 Y-10 Z30 P-45");
    assert_eq!(
        e,
        [
            "error: tool pitch -45.0 deg cannot reach this target; the nearest pitch that can is -23.6 deg (or use auto pitch)"
        ]
    );
    let e = r.line("G1 B120");
    assert_eq!(
        e,
        ["error: base target is outside its limits (-90.00 to 90.00 deg)"]
    );
    assert_eq!(r.line("G7"), ["error: unknown command 'G7'; type help"]);
    assert_eq!(
        r.line("hello there"),
        ["error: unknown command 'hello'; type help"]
    );
    assert_eq!(r.line("G0 X1 X2"), ["error: X given twice"]);
    assert_eq!(r.line(""), Vec::<String>::new());
    assert_eq!(r.line("?").len(), text::HELP.len() + 1);
    assert!(r.line("M115")[0].starts_with("FIRMWARE_NAME:reachlab FIRMWARE_VERSION:0.1.0"));
    let big = "G0 X1 ".repeat(40);
    assert_eq!(r.line(&big), ["error: line longer than 96 characters"]);
    r.hear();
    r.c.receive(b"\xFF\xFE\n");
    assert_eq!(
        r.hear().lines,
        ["error: line contains bytes that are not printable ASCII"]
    );
}

#[test]
fn text_stop_detach_attach() {
    let mut r = Rig::ready();
    assert_eq!(r.line("M0"), ["ok"]);
    assert_eq!(
        r.line("G1 B10"),
        ["error: stopped; send home (G28) or attach (M17) first"]
    );
    assert_eq!(r.line("M17"), ["ok"]);
    assert_eq!(r.line("G1 B10"), ["ok"]);
    assert_eq!(r.line("M112"), ["ok"]);
    r.tick();
    assert_eq!(r.pulses(), [0.0; 6]);
    assert_eq!(r.line("M18"), ["ok"]);
    assert_eq!(r.line("G28"), ["ok"]);
    r.run_until_idle();
    assert!((r.pulses()[0] - 1500.0).abs() < 0.05);
}

#[test]
fn text_config_applies_at_once_and_is_stored_only_by_m500() {
    let mut r = Rig::ready();
    let before = r.line("M503");
    // Six joints, the watchdog, the geometry, the sag, where it came from, ok.
    assert_eq!(before.len(), 6 + 1 + 1 + 1 + 1 + 1);
    assert_eq!(
        before[1],
        "M250 J1 L0.00 U180.00 H90.00 P90.00 Z500 K11.111 D0 A500 B2500 V90 ; shoulder"
    );
    assert_eq!(before[6], "M251 T500 D0 ; watchdog");
    assert_eq!(before[8], "; sag none (a rigid arm)");
    assert_eq!(before[9], "; factory configuration, nothing stored");
    assert_eq!(r.line("M250 J0 L-45 U45 V60"), ["ok"]);
    assert_eq!(r.line("M251 T800 D1"), ["ok"]);
    // In force at once: the new limit refuses what the old one allowed.
    assert_eq!(
        r.line("G1 B50"),
        ["error: base target is outside its limits (-45.00 to 45.00 deg)"]
    );
    // ...but not stored: nothing written, and the status and M503 say so.
    assert_eq!(r.c.storage().writes(), 0);
    assert!(r.c.status().flags.contains(Flags::UNSTORED));
    let unstored = r.line("M503");
    assert_eq!(
        unstored[9],
        "; not stored: M500 stores it, M501 goes back to the stored one"
    );
    // A power cycle now loses the change.
    let mut lost = Rig::with_storage(r.c.storage().clone());
    lost.run_until_idle();
    assert_eq!(*lost.c.config(), DeviceConfig::paper());
    assert_eq!(lost.line("G1 B50"), ["ok"]);
    // M500 stores it: one write, the flag clears.
    assert_eq!(r.line("M500"), ["ok"]);
    assert_eq!(r.c.storage().writes(), 1);
    assert!(!r.c.status().flags.contains(Flags::UNSTORED));
    assert_eq!(r.line("M503")[9], "; stored");
    // Reboot on the same storage: the change survives.
    let storage = r.c.storage().clone();
    let mut r2 = Rig::with_storage(storage);
    r2.run_until_idle();
    assert_eq!(r2.c.config().joints[0].max_cdeg, 4500);
    assert_eq!(r2.c.config().joints[0].max_speed_dps, 60);
    assert_eq!(r2.c.config().watchdog.timeout_ms, 800);
    assert!(!r2.c.status().flags.contains(Flags::CONFIG_DEFAULTS));
    assert!(!r2.c.status().flags.contains(Flags::UNSTORED));
    assert_eq!(
        r2.line("G1 B50"),
        ["error: base target is outside its limits (-45.00 to 45.00 deg)"]
    );
    // M501 undoes what was not stored, and the next command is served under the stored limits.
    assert_eq!(r2.line("M250 J0 L-90 U90"), ["ok"]);
    assert_eq!(r2.line("M501"), ["ok"]);
    assert_eq!(r2.c.config().joints[0].max_cdeg, 4500);
    assert!(!r2.c.status().flags.contains(Flags::UNSTORED));
    assert_eq!(
        r2.line("G1 B50"),
        ["error: base target is outside its limits (-45.00 to 45.00 deg)"]
    );
    assert_eq!(r2.line("G1 B40"), ["ok"]);
    assert_eq!(r2.c.storage().writes(), 1, "M501 reads, it does not write");
    // Pasting M503's output back in restores the same configuration.
    for line in &before[..7] {
        assert_eq!(r2.line(line), ["ok"], "{line}");
    }
    assert_eq!(*r2.c.config(), DeviceConfig::paper());
    assert!(r2.c.status().flags.contains(Flags::UNSTORED));
    assert_eq!(r2.line("M500"), ["ok"]);
    // Refused changes say why and change nothing.
    let writes = r2.c.storage().writes();
    let e = r2.line("M250 J2 L10 U5");
    assert_eq!(e, ["error: elbow lower limit lies above its upper limit"]);
    let e = r2.line("M250 J0 Z1500 K20");
    assert_eq!(
        e,
        [
            "error: base servo: pulse -300.0 us is outside its range 500 to 2500 us; check the joint limits against the servo calibration"
        ]
    );
    // The real cause, not another: a range wider than a full turn (which a 1 us/deg servo
    // would fit), lengths and bounds.
    let e = r2.line("M250 J4 K1 L-200 U200");
    assert_eq!(
        e,
        [
            "error: wrist roll limits -200.0 deg to 200.0 deg span 400.0 deg, more than a full turn; narrow them to at most 360 deg"
        ]
    );
    assert_eq!(r2.line("M250 J1 V601"), ["error: V must be 1 to 600 deg/s"]);
    assert_eq!(r2.line("M251 T60001"), ["error: T must be 0 to 60000 ms"]);
    assert_eq!(
        r2.c.storage().writes(),
        writes,
        "nothing refused was stored"
    );
    assert_eq!(*r2.c.config(), DeviceConfig::paper());
    assert!(
        !r2.c.status().flags.contains(Flags::UNSTORED),
        "nothing refused was applied"
    );
    assert_eq!(r2.line("M502"), ["ok"]);
}

#[test]
fn limits_tightened_under_the_arm_bring_it_inside() {
    let mut r = Rig::ready();
    r.set_joints([8000, 9000, 0, 0, 0, 9000], None);
    r.run_ms(2000);
    let mut j: JointConfig = r.c.config().joints[0];
    j.max_cdeg = 4000;
    r.send(HostMessage::SetConfig {
        seq: 2,
        item: ConfigItem::Joint {
            joint: 0,
            config: j,
        },
    });
    assert_eq!(r.hear().acks().last(), Some(&2));
    r.run_ms(2000);
    assert!((to_deg(r.c.pose().to_array()[0]) - 40.0).abs() < 1e-3);
}

#[test]
fn binary_config_get_set_reset_and_storage_failures() {
    let mut r = Rig::ready();
    r.send(HostMessage::GetConfig { seq: 1 });
    let heard = r.hear();
    let items: Vec<ConfigItem> = heard
        .messages
        .iter()
        .filter_map(|m| match m {
            DeviceMessage::Config(i) => Some(*i),
            _ => None,
        })
        .collect();
    assert_eq!(items, DeviceConfig::paper().items());
    assert_eq!(heard.acks(), [1]);

    let mut bad = DeviceConfig::paper().joints[3];
    bad.min_us = 3000;
    r.send(HostMessage::SetConfig {
        seq: 2,
        item: ConfigItem::Joint {
            joint: 3,
            config: bad,
        },
    });
    r.send(HostMessage::SetConfig {
        seq: 3,
        item: ConfigItem::Joint {
            joint: 9,
            config: bad,
        },
    });
    assert_eq!(
        r.hear().nacks(),
        [Reason::InvalidConfig, Reason::InvalidConfig]
    );

    let mut storage = MemoryStorage::new();
    storage.fail_writes = true;
    let mut r = Rig::with_storage(storage);
    r.run_until_idle();
    r.send(HostMessage::SetConfig {
        seq: 4,
        item: ConfigItem::Watchdog(WatchdogConfig {
            timeout_ms: 1000,
            action: WatchdogAction::Hold,
        }),
    });
    // Applied without touching the flash.
    assert_eq!(r.hear().acks(), [4]);
    assert_eq!(r.c.config().watchdog.timeout_ms, 1000);
    assert!(r.c.status().flags.contains(Flags::UNSTORED));
    assert!(!r.c.status().flags.contains(Flags::STORAGE_ERROR));
    // Storing it fails: nacked, flagged, and still in force (and still unstored).
    r.send(HostMessage::StoreConfig { seq: 5 });
    assert_eq!(r.hear().nacks(), [Reason::StorageFailed]);
    assert_eq!(r.c.config().watchdog.timeout_ms, 1000);
    let flags = r.c.status().flags;
    assert!(flags.contains(Flags::STORAGE_ERROR));
    assert!(flags.contains(Flags::CONFIG_DEFAULTS));
    assert!(flags.contains(Flags::UNSTORED));
    // Load puts the stored one (here none: the factory one) back; the next command is served.
    r.send(HostMessage::LoadConfig { seq: 6 });
    r.send(HostMessage::GetConfig { seq: 7 });
    let heard = r.hear();
    assert_eq!(heard.acks(), [6, 7]);
    assert!(
        heard
            .messages
            .contains(&DeviceMessage::Config(ConfigItem::Watchdog(
                DeviceConfig::paper().watchdog
            )))
    );
    assert_eq!(*r.c.config(), DeviceConfig::paper());
    assert!(!r.c.status().flags.contains(Flags::UNSTORED));
}

#[test]
fn binary_store_survives_a_power_cycle_and_a_set_config_alone_does_not() {
    let mut r = Rig::ready();
    let mut base = DeviceConfig::paper().joints[0];
    base.us_per_deg_milli = 11_000;
    r.send(HostMessage::SetConfig {
        seq: 1,
        item: ConfigItem::Joint {
            joint: 0,
            config: base,
        },
    });
    assert_eq!(r.hear().acks(), [1]);
    assert_eq!(r.c.storage().writes(), 0);
    let mut cycled = Rig::with_storage(r.c.storage().clone());
    cycled.run_until_idle();
    assert_eq!(cycled.c.config().joints[0].us_per_deg_milli, 11_111);
    r.send(HostMessage::StoreConfig { seq: 2 });
    assert_eq!(r.hear().acks(), [2]);
    assert_eq!(r.c.storage().writes(), 1);
    let mut cycled = Rig::with_storage(r.c.storage().clone());
    cycled.run_until_idle();
    assert_eq!(cycled.c.config().joints[0], base);
    assert!(!cycled.c.status().flags.contains(Flags::UNSTORED));
}

#[test]
fn corrupt_storage_means_factory_defaults_flagged() {
    let mut r = Rig::with_storage(MemoryStorage::with_bytes(&[0xFF; 64]));
    assert!(r.c.status().flags.contains(Flags::CONFIG_DEFAULTS));
    assert_eq!(*r.c.config(), DeviceConfig::paper());
    r.run_until_idle();
    r.send(HostMessage::FactoryReset { seq: 1 });
    assert_eq!(r.hear().acks(), [1]);
    // Applied, not stored: the flash still holds nothing usable.
    assert!(r.c.status().flags.contains(Flags::CONFIG_DEFAULTS));
    assert_eq!(r.c.storage().writes(), 0);
    r.send(HostMessage::StoreConfig { seq: 2 });
    assert_eq!(r.hear().acks(), [2]);
    assert!(!r.c.status().flags.contains(Flags::CONFIG_DEFAULTS));
    assert_eq!(r.c.storage().writes(), 1);
}

#[test]
fn a_frame_of_another_version_gets_a_hello() {
    let mut r = Rig::ready();
    let other = proto::VERSION + 1;
    let mut body = std::vec![other, 6, 7];
    body.extend_from_slice(&proto::crc32(&[other, 6, 7]).to_le_bytes());
    // No zero in this body, so COBS is one block.
    assert!(body.iter().all(|&b| b != 0));
    let mut f = std::vec![0u8, body.len() as u8 + 1];
    f.extend_from_slice(&body);
    f.push(0);
    r.c.receive(&f);
    let heard = r.hear();
    assert!(
        matches!(heard.messages[..], [DeviceMessage::Hello(_)]),
        "{heard:?}"
    );
    assert_eq!(r.c.status().rx_errors, 1);
}

#[test]
fn text_is_ignored_in_a_binary_session() {
    let mut r = Rig::ready();
    r.send(HostMessage::Heartbeat { seq: 1 });
    r.hear();
    r.c.receive(b"M18\n");
    r.tick();
    assert_ne!(r.c.state(), State::Detached);
    assert!(r.hear().lines.is_empty());
    assert_eq!(r.c.status().rx_errors, 1);
    // Once the session is over, a person can type again.
    r.run_ms(BINARY_SESSION_MS + 100);
    assert_eq!(r.line("M18"), ["ok"]);
    r.tick();
    assert_eq!(r.c.state(), State::Detached);
}

#[test]
fn a_full_output_queue_drops_whole_messages() {
    let mut r = Rig::ready();
    for seq in 0..400 {
        r.send(HostMessage::GetConfig { seq });
    }
    assert!(r.c.output().len() <= OUTPUT_CAPACITY);
    let heard = r.hear(); // asserts every frame decodes
    assert!(heard.messages.len() > 10);
    r.tick();
    assert!(
        r.c.status().flags.contains(Flags::TX_OVERFLOW)
            || r.hear().statuses()[0].flags.contains(Flags::TX_OVERFLOW)
    );
}

/// Bit flips in a set-joints frame: never acked, never moves anything.
fn corrupt(frame: &[u8], flips: &[(usize, u8)]) -> Vec<u8> {
    let mut f = frame.to_vec();
    for &(at, bit) in flips {
        let i = at % f.len();
        f[i] ^= 1 << bit;
    }
    f
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn a_corrupted_frame_never_moves_the_arm(
        flips in proptest::collection::vec((any::<usize>(), 0u8..8), 1..6),
        chunk in 1usize..20,
    ) {
        let mut r = Rig::ready();
        r.send(HostMessage::Heartbeat { seq: 1 });
        r.hear();
        let good = frame(&HostMessage::SetJoints {
            seq: 77,
            joints: [4500, 4500, 4500, 4500, 4500, 4500],
            duration_ms: None,
        });
        let bad = corrupt(&good, &flips);
        prop_assume!(bad != good);
        let target = r.c.target();
        for c in bad.chunks(chunk) {
            r.c.receive(c);
        }
        r.tick();
        let heard = r.hear();
        prop_assert!(!heard.acks().contains(&77));
        prop_assert_eq!(r.c.target(), target);
        prop_assert_eq!(r.c.status().seq, 0);
        // ...and the link still works afterwards, from the very next frame: a damaged frame
        // costs only itself.
        r.send(HostMessage::Heartbeat { seq: 2 });
        r.send(HostMessage::Heartbeat { seq: 3 });
        prop_assert_eq!(r.hear().acks(), std::vec![2, 3]);
    }

    #[test]
    fn any_bytes_any_time_keep_the_outputs_safe(
        chunks in proptest::collection::vec(
            (proptest::collection::vec(any::<u8>(), 0..64), 0u32..5), 0..40),
        text in proptest::collection::vec("[ -~]{0,30}", 0..10),
    ) {
        let mut r = Rig::ready();
        for line in &text {
            r.c.receive(line.as_bytes());
            r.c.receive(b"\n");
        }
        for (bytes, ticks) in chunks {
            r.c.receive(&bytes);
            for _ in 0..ticks {
                r.tick();
                let arm = *r.c.arm();
                for (i, p) in r.pulses().iter().enumerate() {
                    let ch = arm.calibration.channels[i];
                    prop_assert!(*p == 0.0 || (*p >= ch.min_us && *p <= ch.max_us));
                }
                for (i, a) in r.c.pose().to_array().iter().enumerate() {
                    prop_assert!(arm.limits[i].contains(*a));
                }
            }
            let _ = r.hear();
        }
    }
}

mod hostile;
mod program;

#[test]
fn the_build_is_in_the_hello_and_in_m115() {
    let mut options = Options::new(Chip::Simulator);
    options.banner = false;
    options.build = proto::Build::parse("3b68752a-dirty").unwrap();
    let mut c = Controller::new(MemoryStorage::default(), options);
    c.tick(0);
    c.receive(b"M115\n");
    let text = String::from_utf8_lossy(c.output()).into_owned();
    assert!(
        text.starts_with("FIRMWARE_NAME:reachlab FIRMWARE_VERSION:0.1.0 BUILD:3b68752a-dirty "),
        "{text:?}"
    );
    assert_eq!(c.info().build, options.build);
    // Without one it says so.
    let plain = Controller::new(MemoryStorage::default(), Options::new(Chip::Simulator));
    assert_eq!(plain.info().build, proto::Build::UNKNOWN);
}

/// A sag set over the wire: every move's pulses are the landed joints less the sag — the same
/// pulses `Arm::pulses_us` gives the page for those joints — while the joints reported stay the
/// landed ones; a sag the compensation cannot handle is refused and changes nothing.
#[test]
fn a_configured_sag_is_compensated_in_the_pulses_of_every_move() {
    use ik_core::proto::SagConfig;
    let mut r = Rig::ready();
    let rigid_arm = *r.c.arm();
    let sag = SagConfig {
        compliance_cdeg_per_nm: [400, 500, 300],
        masses_g: [40, 30, 60, 55, 55, 200],
    };
    r.send(HostMessage::SetConfig {
        seq: 1,
        item: ConfigItem::Sag(sag),
    });
    assert_eq!(r.hear().acks(), [1]);
    assert_eq!(r.c.config().sag, sag);
    let arm = *r.c.arm();
    assert_eq!(arm.sag.compliance_deg_per_nm, [4.0, 5.0, 3.0]);

    // A target held far out: gravity pulls hardest.
    let seq = r.next_seq();
    r.send(HostMessage::MoveTo {
        seq,
        x: 2800,
        y: 0,
        z: 800,
        pitch: Pitch::Auto,
        duration_ms: None,
    });
    assert_eq!(r.hear().acks(), [seq]);
    r.run_ms(4000);
    let landed = r.c.pose();
    let tip = arm.tip(&landed.joints);
    assert!(
        (tip[0] - 28.0).abs() < 1e-3 && (tip[2] - 8.0).abs() < 1e-3,
        "{tip:?}"
    );
    let page = arm.pulses_us(&landed.joints).unwrap();
    let rigid = rigid_arm.pulses_us(&landed.joints).unwrap();
    for (j, (device, page)) in r.pulses().iter().zip(page).enumerate() {
        assert!((device - page).abs() < 1e-3, "joint {j}");
    }
    // The shoulder is told to hold higher than where it lands (a wider pulse on the paper's
    // servo), by several microseconds.
    assert!(
        r.pulses()[1] - rigid[1] > 5.0,
        "{:?} vs {rigid:?}",
        r.pulses()
    );
    assert_eq!(r.pulses()[0], rigid[0], "the base never sags");
    // Told those pulses, the servos land, bent by gravity, at the joints reported.
    let told = arm.calibration.pose(r.pulses()).unwrap().joints;
    let bent = told.to_array();
    let give = arm.sag.deflection(&arm, &told).to_array();
    for j in 0..4 {
        assert!((bent[j] + give[j] - landed.joints.to_array()[j]).abs() < 1e-4);
    }

    // Streamed joints are compensated the same way.
    let seq = r.set_joints([1000, 3000, 2000, -4000, 0, 9000], None);
    assert_eq!(r.hear().acks(), [seq]);
    r.run_ms(4000);
    let page = arm.pulses_us(&r.c.pose().joints).unwrap();
    assert!((r.pulses()[2] - page[2]).abs() < 1e-3);

    // Far too compliant: refused, the sag in force kept, nothing moved, the next move served.
    let before = (*r.c.config(), r.pulses());
    r.send(HostMessage::SetConfig {
        seq: 90,
        item: ConfigItem::Sag(SagConfig {
            compliance_cdeg_per_nm: [30_000, 500, 300],
            ..sag
        }),
    });
    assert_eq!(r.hear().nacks(), [Reason::InvalidConfig]);
    r.run_ms(200);
    assert_eq!((*r.c.config(), r.pulses()), before);
    let seq = r.set_joints(HOME_CDEG, None);
    assert_eq!(r.hear().acks(), [seq]);

    // Stored and powered up again, it is in force; M503 (a text session) says it.
    r.send(HostMessage::StoreConfig { seq: 91 });
    assert_eq!(r.hear().acks(), [91]);
    let storage = MemoryStorage::with_bytes(r.c.storage().bytes());
    let mut r = Rig::with_storage(storage);
    r.run_until_idle();
    assert_eq!(r.c.arm().sag, arm.sag);
    let lines = r.line("M503");
    assert!(
        lines
            .iter()
            .any(|l| l.starts_with("; sag shoulder:4.00 elbow:5.00 wrist:3.00")),
        "{lines:?}"
    );
    // A factory reset makes the arm rigid again.
    r.line("M502");
    assert!(r.c.arm().sag.is_none());
    assert!(
        r.line("M503")
            .iter()
            .any(|l| l == "; sag none (a rigid arm)")
    );
}
