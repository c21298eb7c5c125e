use super::*;
use firmware::ik_core::proto::{Chip, State};
use firmware::{Controller, MemoryStorage, Options};

/// The page's link against the firmware's own controller, ticked together at 50 Hz.
struct Bench {
    link: LinkCore,
    arm: Controller<MemoryStorage>,
    now: u32,
}

impl Bench {
    fn new() -> Self {
        Self {
            link: LinkCore::new(0.0),
            arm: Controller::new(MemoryStorage::new(), Options::new(Chip::Virtual)),
            now: 0,
        }
    }

    /// One tick: host sends, device ticks, device answers. `corrupt` damages what is sent.
    /// Returns the bytes the device got.
    fn step(&mut self, corrupt: bool) -> Vec<u8> {
        let now = f64::from(self.now);
        let mut out = self.link.poll(now).unwrap();
        if corrupt {
            for b in out.iter_mut().filter(|b| **b != 0) {
                *b ^= 0x40;
            }
        }
        self.arm.receive(&out);
        self.arm.tick(self.now);
        let back = self.arm.output().to_vec();
        self.arm.consume_output(back.len());
        self.link.receive(&back, now).unwrap();
        self.now += 20;
        out
    }

    fn run(&mut self, ms: u32) {
        for _ in 0..ms / 20 {
            self.step(false);
        }
    }
}

fn target() -> WireJoints {
    let arm = ik_core::Arm::paper();
    let s = arm.solve(ik_core::Target::new(20.0, 5.0, 10.0)).unwrap();
    proto::config::pose_to_wire(arm.held(s.joints))
}

#[test]
fn hello_then_stream_reaches_the_target() {
    let mut b = Bench::new();
    b.run(100);
    assert!(b.link.is_ready());
    assert_eq!(b.link.hello().unwrap().chip, Chip::Virtual);
    b.link.set_wanted(Some(target()));
    b.run(6000);
    let s = b.link.status().unwrap();
    assert_eq!(s.state, State::Idle);
    assert_eq!(s.joints, target());
    let h = b.link.health();
    assert!(h.acks > 0);
    assert_eq!(h.dropped, 0);
    assert!(h.set_joints_bytes.is_some());
    // Soft start refuses moves (busy) until done; the link kept retrying.
    assert!(h.nacks > 0);
    assert_eq!(h.last_nack, Some(Reason::Busy));
}

#[test]
fn heartbeats_keep_the_watchdog_fed() {
    let mut b = Bench::new();
    b.link.set_wanted(Some(target()));
    b.run(3000);
    let sent = b.link.health().frames_sent;
    b.run(2000);
    assert!(b.link.health().frames_sent > sent + 10);
    assert_ne!(b.link.status().unwrap().state, State::Holding);
}

#[test]
fn corrupt_frames_move_nothing_and_count_as_dropped() {
    let mut b = Bench::new();
    b.run(2500);
    let before = b.arm.status();
    b.link.set_wanted(Some(target()));
    for _ in 0..50 {
        b.step(true);
    }
    assert_eq!(b.arm.status().joints, before.joints);
    assert!(b.arm.status().rx_errors > 0);
    assert!(b.link.health().dropped > 0);
}

/// Bytes per set-joints frame, and what streaming them at 50 Hz takes of a 115200 baud line
/// (8N1: ten bits a byte).
#[test]
fn set_joints_frames_fit_the_line() {
    let size = |seq: Seq, joints: WireJoints| {
        let mut buf = [0u8; proto::MAX_FRAME];
        let m = HostMessage::SetJoints {
            seq,
            joints,
            duration_ms: None,
        };
        proto::encode(&m, &mut buf).unwrap()
    };
    let typical = size(1, target());
    let worst = size(Seq::MAX, [i16::MIN; 6]);
    let line = 115_200.0 / 10.0;
    let share = |n: usize| n as f64 * 50.0 / line;
    std::println!(
        "set-joints: typical {typical} B ({:.1} % of 115200 baud at 50 Hz), worst {worst} B ({:.1} %)",
        100.0 * share(typical),
        100.0 * share(worst)
    );
    assert!(share(worst) < 0.25);
}

#[test]
fn changes_faster_than_50_hz_wait_for_the_next_tick() {
    let mut b = Bench::new();
    b.run(2500);
    let t = target();
    b.link.set_wanted(Some(t));
    let now = f64::from(b.now);
    assert!(!b.link.poll(now).unwrap().is_empty(), "sent at once");
    let mut other = t;
    other[0] += 100;
    b.link.set_wanted(Some(other));
    assert!(
        b.link.poll(now + 5.0).unwrap().is_empty(),
        "5 ms later: waits"
    );
    assert!(
        !b.link.poll(now + 20.0).unwrap().is_empty(),
        "next tick: sent"
    );
}

/// The paper's arm with the base narrowed to ±`deg`°: a configuration the device accepts.
fn narrow_base(deg: f32) -> DeviceConfig {
    let mut arm = ik_core::Arm::paper();
    arm.limits[0] = ik_core::JointLimit::from_degrees(-deg, deg);
    DeviceConfig::from_arm(
        &arm,
        proto::config::DEFAULT_MAX_SPEED_DPS,
        DeviceConfig::paper().watchdog,
    )
}

#[test]
fn the_device_takes_the_wanted_configuration_and_later_changes_of_it() {
    let mut b = Bench::new();
    let narrow = narrow_base(10.0);
    b.link.set_config(Some(narrow));
    b.run(2500);
    assert_eq!(b.arm.config(), &narrow);
    // What the device reports for the get-config that followed.
    assert_eq!(b.link.device_config(), Some(narrow));
    let acks = b.link.health().acks;
    // Unchanged: nothing more is sent but heartbeats.
    b.run(200);
    assert_eq!(b.arm.config(), &narrow);
    // One item changed: only it goes out.
    let wider = narrow_base(45.0);
    b.link.set_config(Some(wider));
    let out = b.link.poll(f64::from(b.now)).unwrap();
    let frames = out.iter().filter(|&&byte| byte == 0).count() / 2;
    assert_eq!(frames, 2, "one set-config frame, then a get-config");
    b.arm.receive(&out);
    b.run(100);
    assert_eq!(b.arm.config(), &wider);
    assert_eq!(b.link.device_config(), Some(wider));
    assert!(b.link.health().acks > acks);
    assert_eq!(b.link.take_config_refusal(), None);
}

#[test]
fn joints_refused_under_old_limits_go_again_under_new_ones() {
    let mut b = Bench::new();
    b.link.set_config(Some(narrow_base(10.0)));
    b.run(2500);
    // target() turns the base about 14°: outside ±10°.
    let t = target();
    b.link.set_wanted(Some(t));
    b.run(200);
    assert_eq!(
        b.link.health().last_nack,
        Some(Reason::JointLimit { joint: 0 })
    );
    assert_ne!(b.link.status().unwrap().joints, t);
    b.link.set_config(Some(narrow_base(45.0)));
    b.run(3000);
    assert_eq!(b.link.status().unwrap().joints, t);
}

#[test]
fn without_a_wanted_configuration_none_is_sent() {
    let mut b = Bench::new();
    b.run(2500);
    assert_eq!(b.arm.config(), &DeviceConfig::paper());
    // It is asked for, once, all the same.
    assert_eq!(b.link.device_config(), Some(DeviceConfig::paper()));
    assert_eq!(
        b.arm.storage().writes(),
        0,
        "the device's flash was not written"
    );
}

#[test]
fn each_target_change_is_answered_by_its_own_servo_frame() {
    let mut b = Bench::new();
    b.run(2500);
    let mut t = target();
    b.link.set_wanted(Some(t));
    b.run(3000);
    let applied = b.link.health().applied;
    assert!(applied > 0);
    for k in 1..=5 {
        t[0] += 50;
        b.link.set_wanted(Some(t));
        b.run(200);
        assert_eq!(b.link.health().applied, applied + k);
    }
    // Nothing changes: heartbeats only, no more applied frames.
    b.run(1000);
    assert_eq!(b.link.health().applied, applied + 5);
}

#[test]
fn a_device_config_report_takes_every_item_and_a_refusal_drops_it() {
    let mut link = LinkCore::new(0.0);
    let narrow = narrow_base(10.0);
    let hello = virtual_hello();
    link.receive(&encoded(&DeviceMessage::Hello(hello)), 0.0)
        .unwrap();
    let out = link.poll(1.0).unwrap();
    assert!(!out.is_empty(), "the get-config went out");
    let seq = link.in_flight.back().unwrap().seq;
    assert!(link.in_flight.back().unwrap().reads_config);
    for item in narrow.items() {
        link.receive(&encoded(&DeviceMessage::Config(item)), 2.0)
            .unwrap();
        assert_eq!(link.device_config(), None, "not before the ack");
    }
    link.receive(&encoded(&DeviceMessage::Ack { seq }), 3.0)
        .unwrap();
    assert_eq!(link.device_config(), Some(narrow));
}

/// The hello of a virtual arm with the paper's geometry, as a device sends it first.
fn virtual_hello() -> DeviceInfo {
    DeviceInfo {
        protocol: proto::VERSION,
        firmware: [0, 1, 0],
        chip: Chip::Virtual,
        geometry: DeviceConfig::paper().geometry,
        tick_hz: 50,
        build: proto::Build::UNKNOWN,
    }
}

fn encoded(m: &DeviceMessage) -> Vec<u8> {
    let mut buf = [0u8; proto::MAX_FRAME];
    let n = proto::encode(m, &mut buf).unwrap();
    buf[..n].to_vec()
}

#[test]
fn a_reply_line_longer_than_a_command_arrives_whole() {
    let mut link = LinkCore::new(0.0);
    // Longer than a command line (MAX_LINE), as a device's explaining replies may be.
    let long = format!("error: {}", "x".repeat(143));
    assert_eq!(long.len(), 150);
    assert!(long.len() > proto::MAX_LINE);
    link.receive(format!("{long}\r\n").as_bytes(), 0.0).unwrap();
    assert_eq!(link.last_line(), Some(long.as_str()));
    // The longest reply the protocol allows, too; one byte more is dropped, not cut.
    let longest = "y".repeat(proto::MAX_REPLY_LINE);
    link.receive(format!("{longest}\n").as_bytes(), 1.0)
        .unwrap();
    assert_eq!(link.last_line(), Some(longest.as_str()));
    link.receive(format!("{longest}z\n").as_bytes(), 2.0)
        .unwrap();
    assert_eq!(link.last_line(), Some(longest.as_str()));
    // A frame after them still arrives, and a line after that.
    let hello = virtual_hello();
    link.receive(&encoded(&DeviceMessage::Hello(hello)), 3.0)
        .unwrap();
    assert!(link.is_ready());
    link.receive(b"ok\n", 4.0).unwrap();
    assert_eq!(link.last_line(), Some("ok"));
}

#[test]
fn silent_device_times_out() {
    let mut link = LinkCore::new(0.0);
    assert!(!link.poll(0.0).unwrap().is_empty());
    assert_eq!(link.poll(HELLO_TIMEOUT_MS + 1.0), Err(LinkFault::NoHello));
}

/// Whether the device's last status says its configuration is not stored.
fn unstored(b: &Bench) -> bool {
    b.link
        .status()
        .unwrap()
        .flags
        .contains(proto::Flags::UNSTORED)
}

/// The paper configuration with the base servo's scale changed, as a set-up would.
fn trimmed_base() -> DeviceConfig {
    let mut c = DeviceConfig::paper();
    c.joints[0].us_per_deg_milli = 10_800;
    c
}

#[test]
fn a_change_applies_and_only_a_store_keeps_it_across_a_power_cycle() {
    let mut b = Bench::new();
    b.run(200);
    assert_eq!(b.link.device_config(), Some(DeviceConfig::paper()));
    let trimmed = trimmed_base();
    b.link.set_config(Some(trimmed));
    b.run(200);
    // Applied and read back, not stored.
    assert_eq!(b.link.device_config(), Some(trimmed));
    assert_eq!(b.arm.storage().writes(), 0);
    assert!(unstored(&b));
    let cycled = Controller::new(b.arm.storage().clone(), Options::new(Chip::Virtual));
    assert_eq!(
        *cycled.config(),
        DeviceConfig::paper(),
        "a power cycle loses it"
    );
    // Stored, then read back: the outcome says what the device holds.
    b.link.store_config();
    assert_eq!(b.link.take_stored(), None, "not before the device answers");
    b.run(200);
    assert_eq!(b.link.take_stored(), Some(Stored::Written(trimmed)));
    assert_eq!(b.link.take_stored(), None, "once");
    assert_eq!(b.arm.storage().writes(), 1);
    assert!(!unstored(&b));
    let cycled = Controller::new(b.arm.storage().clone(), Options::new(Chip::Virtual));
    assert_eq!(*cycled.config(), trimmed, "a power cycle keeps it");
    // Undo to what the arm had: applied again, and the device flags it as not stored.
    b.link.set_config(Some(DeviceConfig::paper()));
    b.run(200);
    assert_eq!(b.link.device_config(), Some(DeviceConfig::paper()));
    assert!(unstored(&b));
}

#[test]
fn a_store_the_device_cannot_make_is_reported_and_the_stream_goes_on() {
    let mut storage = MemoryStorage::new();
    storage.fail_writes = true;
    let mut b = Bench {
        link: LinkCore::new(0.0),
        arm: Controller::new(storage, Options::new(Chip::Virtual)),
        now: 0,
    };
    b.run(200);
    b.link.set_config(Some(trimmed_base()));
    b.link.store_config();
    b.run(200);
    assert_eq!(
        b.link.take_stored(),
        Some(Stored::Refused(Reason::StorageFailed))
    );
    // Still in force (applied), flagged, and the next target is served.
    assert_eq!(b.link.device_config(), Some(trimmed_base()));
    let flags = b.link.status().unwrap().flags;
    assert!(flags.contains(proto::Flags::STORAGE_ERROR));
    assert!(flags.contains(proto::Flags::UNSTORED));
    b.link.set_wanted(Some(target()));
    b.run(6000);
    assert_eq!(b.link.status().unwrap().joints, target());
}

/// The host messages `link` sends over `ticks` polls (nobody answers them).
fn sent_over(b: &mut Bench, ticks: u32) -> Vec<HostMessage> {
    let mut bytes = Vec::new();
    for _ in 0..ticks {
        bytes.extend(b.link.poll(f64::from(b.now)).unwrap());
        b.now += 20;
    }
    let mut decoder = Decoder::<HostMessage, { proto::MAX_LINE }>::new();
    let mut sent = Vec::new();
    decoder.feed(&bytes, |r| {
        if let Received::Message(m) = r {
            sent.push(m);
        }
    });
    sent
}

#[test]
fn items_the_device_already_holds_are_not_sent_again() {
    let mut b = Bench::new();
    b.run(200);
    // Keeping the device at what it reported: no set-config goes out.
    b.link.set_config(b.link.device_config());
    let sent = sent_over(&mut b, 3);
    assert!(
        !sent
            .iter()
            .any(|m| matches!(m, HostMessage::SetConfig { .. })),
        "{sent:?}"
    );
    // One changed item: that item alone.
    b.link.set_config(Some(trimmed_base()));
    let sent = sent_over(&mut b, 1);
    let items: Vec<_> = sent
        .iter()
        .filter_map(|m| match m {
            HostMessage::SetConfig { item, .. } => Some(*item),
            _ => None,
        })
        .collect();
    assert_eq!(items, [trimmed_base().items()[0]]);
}

#[test]
fn stop_halts_the_arm_at_once_and_nothing_moves_until_resumed() {
    let mut b = Bench::new();
    b.link.set_wanted(Some(target()));
    b.run(6000);
    assert_eq!(b.link.status().unwrap().joints, target());
    // On its way to another target, the person stops it.
    let other = {
        let arm = ik_core::Arm::paper();
        let s = arm.solve(ik_core::Target::new(10.0, -15.0, 25.0)).unwrap();
        proto::config::pose_to_wire(arm.held(s.joints))
    };
    b.link.set_wanted(Some(other));
    b.run(200);
    b.link.stop();
    assert!(b.link.is_halted());
    // The stop is the first frame of the next poll, however recent the last one.
    let out = b.link.poll(f64::from(b.now)).unwrap();
    let body = out.split(|&x| x == 0).find(|f| !f.is_empty()).unwrap();
    let first: HostMessage = proto::frame::decode(body).unwrap();
    assert!(matches!(first, HostMessage::Stop { .. }), "{first:?}");
    b.arm.receive(&out);
    b.run(200);
    let held = b.link.status().unwrap();
    assert_eq!(held.state, State::Stopped);
    assert_ne!(held.joints, other, "stopped short of the target");
    // Stopped: a new target is not streamed; the watchdog is still fed; nothing moves.
    b.link.set_wanted(Some(target()));
    let nacks = b.link.health().nacks;
    b.run(3000);
    let still = b.link.status().unwrap();
    assert_eq!(still.state, State::Stopped);
    assert_eq!(still.joints, held.joints);
    assert_eq!(b.link.health().nacks, nacks, "no move was even tried");
    // The person resumes: the arm goes on to what is wanted now.
    b.link.resume();
    assert!(!b.link.is_halted());
    b.run(6000);
    let s = b.link.status().unwrap();
    assert_eq!(s.state, State::Idle);
    assert_eq!(s.joints, target());
    assert_eq!(b.link.health().dropped, 0);
}

/// Three waypoints across the table, the last back at home.
fn small_program(name: &str, far_x: f32) -> StoredProgram {
    use ik_core::Target;
    use ik_core::program::{Goal, MoveKind, PlanLimits, Waypoint};
    let tip = |x: f32, y: f32, z: f32| Waypoint {
        goal: Goal::Tip {
            target: Target::new(x, y, z),
            wrist_roll: None,
            gripper: None,
        },
        kind: MoveKind::Joint,
        dwell_s: 0.2,
    };
    let home = Waypoint {
        goal: Goal::Pose(ik_core::Arm::paper().home),
        kind: MoveKind::Joint,
        dwell_s: 0.0,
    };
    StoredProgram::from_waypoints(
        name,
        &PlanLimits::default(),
        &[tip(20.0, 5.0, 10.0), tip(far_x, -5.0, 10.0), home],
    )
    .unwrap()
}

/// Runs until a program event arrives (at most `ms`).
fn program_event(b: &mut Bench, ms: u32) -> Option<ProgramEvent> {
    for _ in 0..ms / 20 {
        b.step(false);
        if let Some(e) = b.link.take_program_event() {
            return Some(e);
        }
    }
    None
}

#[test]
fn a_program_is_uploaded_frame_by_frame_stored_and_reported() {
    let mut b = Bench::new();
    b.run(3000);
    let program = small_program("corner", 15.0);
    b.link.upload_program(program);
    assert!(b.link.is_uploading());
    // One program frame in flight at a time: the first poll sends the begin frame alone.
    let first = sent_over(&mut b, 1);
    assert!(
        matches!(
            first.as_slice(),
            [HostMessage::BeginProgram { count: 3, .. }]
        ),
        "{first:?}"
    );
    b.link = LinkCore::new(f64::from(b.now));
    b.run(500);
    b.link.upload_program(program);
    let Some(ProgramEvent::Stored(info)) = program_event(&mut b, 3000) else {
        panic!("not stored");
    };
    assert_eq!((info.waypoints, info.crc), (3, program.crc()));
    assert_eq!(info.name.as_str(), "corner");
    assert!(!b.link.is_uploading());
    // In the device's flash, and what a query reports.
    let stored = StoredProgram::decode_record(b.arm.storage().program_bytes()).unwrap();
    assert_eq!(stored, program);
    b.link.query_program();
    assert_eq!(
        program_event(&mut b, 500),
        Some(ProgramEvent::Reported(info))
    );
    assert_eq!(b.link.health().dropped, 0);
}

#[test]
fn a_refused_upload_keeps_the_stored_program_and_the_next_one_goes_through() {
    let mut b = Bench::new();
    b.run(3000);
    let good = small_program("good", 15.0);
    b.link.upload_program(good);
    assert!(matches!(
        program_event(&mut b, 3000),
        Some(ProgramEvent::Stored(_))
    ));
    // A waypoint out of reach: the device plans the upload before it stores it and refuses.
    let far = small_program("far", 60.0);
    b.link.upload_program(far);
    let Some(ProgramEvent::Refused { reason, .. }) = program_event(&mut b, 3000) else {
        panic!("not refused");
    };
    assert!(
        matches!(reason, Reason::ProgramInfeasible { .. }),
        "{reason:?}"
    );
    let stored = StoredProgram::decode_record(b.arm.storage().program_bytes()).unwrap();
    assert_eq!(stored, good, "the flash keeps what it had");
    // Nothing moved meanwhile, and the next upload is served.
    assert_eq!(b.link.status().unwrap().state, State::Idle);
    let other = small_program("other", 18.0);
    b.link.upload_program(other);
    assert!(
        matches!(program_event(&mut b, 3000), Some(ProgramEvent::Stored(i)) if i.crc == other.crc())
    );
}

#[test]
fn a_running_program_is_not_streamed_over_and_its_end_leaves_the_arm_halted() {
    let mut b = Bench::new();
    b.link.set_wanted(Some(target()));
    b.run(6000);
    assert_eq!(b.link.status().unwrap().joints, target());
    b.link.upload_program(small_program("corner", 15.0));
    assert!(matches!(
        program_event(&mut b, 3000),
        Some(ProgramEvent::Stored(_))
    ));
    b.link.run_program();
    assert_eq!(program_event(&mut b, 500), Some(ProgramEvent::Started));
    b.run(200);
    assert!(b.link.status().unwrap().flags.contains(Flags::PROGRAM));
    // The page's pose changes while the program runs: nothing of it is sent.
    let arm = ik_core::Arm::paper();
    let other = arm.solve(ik_core::Target::new(18.0, 0.0, 15.0)).unwrap();
    b.link
        .set_wanted(Some(proto::config::pose_to_wire(arm.held(other.joints))));
    let sent = sent_over(&mut b, 10);
    assert!(
        !sent
            .iter()
            .any(|m| matches!(m, HostMessage::SetJoints { .. })),
        "{sent:?}"
    );
    // Run to its end (a few seconds at the safe start's 30 °/s): the arm stays at the program's
    // last pose (home), halted, until the person resumes.
    for _ in 0..1500 {
        b.step(false);
        if !b.link.status().unwrap().flags.contains(Flags::PROGRAM) {
            break;
        }
    }
    assert!(
        !b.link.status().unwrap().flags.contains(Flags::PROGRAM),
        "{:?} {:?}",
        b.link.status(),
        b.link.health()
    );
    assert!(b.link.is_halted());
    b.run(1000);
    let home = proto::config::pose_to_wire(arm.home);
    assert_eq!(b.link.status().unwrap().joints, home);
    // Resumed, the arm goes on to the page's pose of now.
    b.link.resume();
    b.run(6000);
    assert_eq!(
        b.link.status().unwrap().joints,
        proto::config::pose_to_wire(arm.held(other.joints))
    );
}

#[test]
fn a_program_frame_lost_on_the_line_ends_the_upload_unanswered_and_the_next_is_served() {
    let mut b = Bench::new();
    b.run(3000);
    b.link.upload_program(small_program("lost", 15.0));
    // Every frame damaged for a while: the begin frame goes unanswered.
    for _ in 0..40 {
        b.step(true);
    }
    assert_eq!(b.link.take_program_event(), Some(ProgramEvent::Unanswered));
    assert!(!b.link.is_uploading());
    assert!(
        b.arm.storage().program_bytes().iter().all(|&x| x == 0)
            || b.arm.storage().program_bytes().is_empty()
    );
    let p = small_program("again", 15.0);
    b.link.upload_program(p);
    assert!(
        matches!(program_event(&mut b, 3000), Some(ProgramEvent::Stored(i)) if i.crc == p.crc())
    );
}

/// One [`Bench::step`], returning what the link sent, decoded, and the device's state as the
/// link knew it when it sent.
fn step_seen(b: &mut Bench) -> (Vec<HostMessage>, Option<State>) {
    let state = b.link.status().map(|s| s.state);
    let out = b.step(false);
    let mut decoder = Decoder::<HostMessage, { proto::MAX_LINE }>::new();
    let mut sent = Vec::new();
    decoder.feed(&out, |r| {
        if let Received::Message(m) = r {
            sent.push(m);
        }
    });
    (sent, state)
}

/// A link whose device stores [`small_program`] and is still in its soft start, the page
/// wanting [`target`].
fn stored_while_starting() -> Bench {
    let mut b = Bench::new();
    b.link.set_wanted(Some(target()));
    b.link.upload_program(small_program("corner", 15.0));
    assert!(matches!(
        program_event(&mut b, 3000),
        Some(ProgramEvent::Stored(_))
    ));
    assert_eq!(b.link.status().unwrap().state, State::Starting);
    b
}

#[test]
fn a_run_asked_before_the_arm_is_at_rest_waits_for_it_then_runs() {
    let mut b = stored_while_starting();
    b.link.run_program();
    assert!(b.link.is_run_waiting());
    // Until the device is at rest: no run (it would refuse: busy), no new pose (it would move
    // the arm away from rest), and heartbeats, so the watchdog never holds.
    let mut started = None;
    for tick in 0..1000 {
        let (sent, state) = step_seen(&mut b);
        for m in &sent {
            assert!(
                !matches!(m, HostMessage::SetJoints { .. }),
                "tick {tick}: {m:?}"
            );
            if matches!(m, HostMessage::RunProgram { .. }) {
                assert_eq!(state, Some(State::Idle), "tick {tick}: sent in {state:?}");
            }
        }
        assert_ne!(b.link.status().unwrap().state, State::Holding);
        if let Some(e) = b.link.take_program_event() {
            started = Some(e);
            break;
        }
    }
    assert_eq!(started, Some(ProgramEvent::Started));
    assert!(!b.link.is_run_waiting());
    b.run(200);
    assert!(b.link.status().unwrap().flags.contains(Flags::PROGRAM));
    assert_eq!(
        b.link.health().last_nack,
        Some(Reason::Busy),
        "only the soft start's"
    );
    assert_eq!(b.link.health().dropped, 0);
}

#[test]
fn a_run_asked_while_the_arm_moves_to_the_page_pose_goes_out_once_it_is_there() {
    let mut b = Bench::new();
    b.link.upload_program(small_program("corner", 15.0));
    assert!(matches!(
        program_event(&mut b, 3000),
        Some(ProgramEvent::Stored(_))
    ));
    b.run(6000);
    assert_eq!(b.link.status().unwrap().state, State::Idle);
    // The page's pose changes: the arm is on its way when the person presses Run.
    b.link.set_wanted(Some(target()));
    while b.link.status().unwrap().state != State::Moving {
        b.step(false);
    }
    b.link.run_program();
    assert!(b.link.is_run_waiting());
    assert_eq!(program_event(&mut b, 10_000), Some(ProgramEvent::Started));
    // It ran from where the page had sent it: the move was finished first.
    let nack = b.link.health().last_nack;
    assert_ne!(nack, Some(Reason::Moving), "{nack:?}");
    b.run(200);
    assert!(b.link.status().unwrap().flags.contains(Flags::PROGRAM));
}

#[test]
fn stop_cancels_a_waiting_run_and_the_next_run_is_served() {
    let mut b = stored_while_starting();
    b.link.run_program();
    b.run(100);
    assert!(b.link.is_run_waiting());
    b.link.stop();
    assert!(!b.link.is_run_waiting());
    // Well past the soft start: the run never went out, nothing runs.
    for tick in 0..500 {
        let (sent, _) = step_seen(&mut b);
        assert!(
            !sent
                .iter()
                .any(|m| matches!(m, HostMessage::RunProgram { .. })),
            "tick {tick}: {sent:?}"
        );
        assert!(!b.link.status().unwrap().flags.contains(Flags::PROGRAM));
    }
    assert_eq!(b.link.take_program_event(), None);
    // Resumed, the arm goes to the page's pose; a new Run then runs the program.
    b.link.resume();
    b.run(6000);
    assert_eq!(b.link.status().unwrap().joints, target());
    b.link.run_program();
    assert_eq!(program_event(&mut b, 1000), Some(ProgramEvent::Started));
}
