//! Stored programs on the controller: uploaded by frames or typed lines, checked, stored, run at
//! the tick to the same samples `reachlab program --csv` prints, stopped for good, and kept over
//! a power cycle; every bad upload refused for its reason with the stored program intact.

use std::format;
use std::string::{String, ToString};
use std::vec::Vec;

use ik_core::program::file::Program;
use ik_core::program::stored::{
    ProgramInfo, ProgramName, StoredGoal, StoredLimits, StoredProgram, StoredWaypoint,
};
use ik_core::{Arm, math::deg};

use super::*;

/// The CLI-vs-firmware tolerance: every commanded joint within 0.01° of the CLI's sample.
const TOLERANCE_DEG: f32 = 0.01;

fn example(name: &str) -> Program {
    let path = format!(
        "{}/../assets/programs/{name}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    Program::from_json(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn stored(program: &Program) -> StoredProgram {
    StoredProgram::from_waypoints(&program.name, &program.limits, &program.waypoints).unwrap()
}

impl Rig {
    /// Uploads `program` by frames and stores it; the reasons of any nacks.
    fn upload(&mut self, program: &StoredProgram, crc: u32) -> Vec<Reason> {
        self.hear();
        let seq = self.next_seq();
        self.send(HostMessage::BeginProgram {
            seq,
            count: program.len() as u8,
            name: program.name,
            limits: program.limits,
        });
        for (index, &waypoint) in program.waypoints().iter().enumerate() {
            let seq = self.next_seq();
            self.send(HostMessage::ProgramWaypoint {
                seq,
                index: index as u8,
                waypoint,
            });
        }
        let seq = self.next_seq();
        self.send(HostMessage::StoreProgram { seq, crc });
        let nacks = self.hear().nacks();
        self.quiet_session();
        nacks
    }

    fn get_program(&mut self) -> ProgramInfo {
        self.hear();
        let seq = self.next_seq();
        self.send(HostMessage::GetProgram { seq });
        let heard = self.hear();
        assert_eq!(heard.acks(), [seq]);
        heard
            .messages
            .iter()
            .find_map(|m| match m {
                DeviceMessage::Program(info) => Some(*info),
                _ => None,
            })
            .expect("a Program frame before the ack")
    }

    /// [`Rig::get_program`], then the console is heard again.
    fn get_program_quietly(&mut self) -> ProgramInfo {
        let info = self.get_program();
        self.quiet_session();
        info
    }

    fn run_program(&mut self) -> Vec<Reason> {
        self.hear();
        let seq = self.next_seq();
        self.send(HostMessage::RunProgram { seq });
        self.hear().nacks()
    }
}

/// The typed lines that upload `program` (`M800`, `M801`s, `M802` with its CRC).
fn upload_lines(program: &StoredProgram) -> Vec<String> {
    let l = program.limits;
    let centi = |v: i16| format!("{}", f32::from(v) / 100.0);
    let mut lines = std::vec![format!(
        "M800 N{} F{} A{} V{} C{} \"{}\"",
        program.len(),
        l.speed_cdeg_s as f32 / 100.0,
        l.accel_cdeg_s2 as f32 / 100.0,
        l.line_speed_tenth_mm_s as f32 / 100.0,
        l.line_accel_tenth_mm_s2 as f32 / 100.0,
        program.name.as_str()
    )];
    for (i, w) in program.waypoints().iter().enumerate() {
        let mut line = format!("M801 I{i}");
        match w.goal {
            StoredGoal::Tip {
                x,
                y,
                z,
                pitch,
                wrist_roll,
                gripper,
            } => {
                line += &format!(" X{} Y{} Z{}", centi(x), centi(y), centi(z));
                for (letter, v) in [('P', pitch), ('R', wrist_roll), ('G', gripper)] {
                    if let Some(v) = v {
                        line += &format!(" {letter}{}", centi(v));
                    }
                }
            }
            StoredGoal::Joints(j) => {
                for (letter, v) in "BSEWRG".chars().zip(j) {
                    line += &format!(" {letter}{}", centi(v));
                }
            }
        }
        line += &format!(" L{} T{}", u8::from(w.line), w.dwell_ms);
        lines.push(line);
    }
    lines.push(format!("M802 C{:08x}", program.crc()));
    lines
}

#[test]
fn a_stored_program_runs_to_the_same_samples_as_the_cli() {
    let arm = Arm::paper();
    for name in ["square", "wave", "pick-and-place"] {
        let program = example(name);
        let mut r = Rig::ready();
        let s = stored(&program);
        assert_eq!(r.upload(&s, s.crc()), [], "{name}");
        // What `reachlab program FILE --csv` computes: the file's program on the paper arm, from
        // its home pose.
        let cli = program.plan(&arm, arm.home).unwrap();
        let samples: Vec<_> = cli.samples().collect();
        assert_eq!(r.run_program(), [], "{name}");
        assert!(r.c.status().flags.contains(Flags::PROGRAM));
        let mut worst = 0.0f32;
        for (k, sample) in samples.iter().enumerate().skip(1) {
            assert!(r.c.program().running, "{name}: ended before tick {k}");
            r.tick();
            let (got, want) = (r.c.pose().to_array(), sample.pose.to_array());
            for j in 0..6 {
                worst = worst.max((got[j] - want[j]).abs());
            }
        }
        assert_eq!(
            r.c.state(),
            State::Idle,
            "{name}: over with the last sample"
        );
        assert!(!r.c.program().running);
        assert!(!r.c.status().flags.contains(Flags::PROGRAM));
        let worst_deg = to_deg(worst);
        std::println!(
            "{name}: {} samples at 50 Hz, firmware vs CLI at most {worst_deg:.5} deg",
            samples.len()
        );
        assert!(worst_deg < TOLERANCE_DEG, "{name}: {worst_deg} deg");
        // And the pulses followed: the servos got the last sample's pose.
        let last = samples.last().unwrap().pose;
        r.tick();
        assert!((r.c.pose().joints.shoulder - last.joints.shoulder).abs() < deg(TOLERANCE_DEG));
    }
}

#[test]
fn a_typed_upload_stores_the_same_bytes_as_a_binary_one() {
    let s = stored(&example("square"));
    let mut binary = Rig::ready();
    assert_eq!(binary.upload(&s, s.crc()), []);
    let mut typed = Rig::ready();
    let lines = upload_lines(&s);
    for line in &lines[..lines.len() - 1] {
        assert_eq!(typed.line(line), ["ok"], "{line}");
    }
    let reply = typed.line(lines.last().unwrap());
    assert_eq!(
        reply,
        [
            format!(
                "program:\"square on the table\" waypoints:7 crc:{:08x} stored",
                s.crc()
            ),
            "ok".to_string()
        ]
    );
    assert_eq!(
        typed.c.storage().program_bytes(),
        binary.c.storage().program_bytes()
    );
    assert_eq!(typed.line("M803")[0], reply[0]);
    assert_eq!(typed.get_program_quietly(), s.info());
    // Without a CRC the device takes what arrived, and says its CRC.
    let mut unchecked = Rig::ready();
    for line in &lines[..lines.len() - 1] {
        unchecked.line(line);
    }
    assert_eq!(unchecked.line("M802")[0], reply[0]);

    // The README's example, as typed there.
    let mut readme = Rig::ready();
    for line in [
        "M800 N2 F60 \"wave hello\"",
        "M801 I0 B30 S75 E-40 W50 R0 G140 T200",
        "M801 I1 X17 Y-4 Z6 P-90 L0 T500",
    ] {
        assert_eq!(readme.line(line), ["ok"], "{line}");
    }
    let stored = readme.line("M802");
    assert!(
        stored[0].starts_with("program:\"wave hello\" waypoints:2 crc:") && stored[1] == "ok",
        "{stored:?}"
    );
}

#[test]
fn stop_halts_the_arm_at_once_and_nothing_resumes() {
    let s = stored(&example("wave"));
    let mut r = Rig::ready();
    assert_eq!(r.upload(&s, s.crc()), []);
    assert_eq!(r.line("M804"), ["ok"]);
    r.run_ms(1_500);
    let moving = r.c.pose();
    assert_eq!(r.c.state(), State::Moving);
    // A move and a configuration change are refused while it runs; then a streamed target.
    assert!(r.line("G0 X20 Y0 Z15")[0].starts_with("error: a program is running"));
    assert!(r.line("M250 J0 L-80")[0].starts_with("error: a program is running"));
    assert!(r.line("G28")[0].starts_with("error: a program is running"));
    let seq = r.set_joints(HOME_CDEG, None);
    r.tick();
    let heard = r.hear();
    assert!(!heard.acks().contains(&seq));
    assert_eq!(heard.nacks(), [Reason::ProgramRunning]);
    assert_ne!(r.c.pose(), moving, "the run went on");
    // Stop: the pose freezes at once.
    let seq = r.next_seq();
    r.send(HostMessage::Stop { seq });
    let stopped = r.c.pose();
    assert_eq!(r.c.state(), State::Stopped);
    assert!(!r.c.program().running);
    r.run_ms(3_000);
    assert_eq!(r.c.pose(), stopped);
    // Leaving the stopped state resumes nothing: the arm stays until told to move.
    r.quiet_session();
    assert_eq!(r.line("M17"), ["ok"]);
    r.run_ms(3_000);
    assert_eq!((r.c.pose(), r.c.state()), (stopped, State::Idle));
    // The typed stop too, and the run can be started again from where the arm is.
    assert_eq!(r.line("M804"), ["ok"]);
    r.run_ms(500);
    assert_eq!(r.line("M0"), ["ok"]);
    let held = r.c.pose();
    r.run_ms(1_000);
    assert_eq!((r.c.pose(), r.c.state()), (held, State::Stopped));
    // Detach ends a run too.
    r.line("M17");
    assert_eq!(r.line("M804"), ["ok"]);
    r.run_ms(200);
    assert_eq!(r.line("M18"), ["ok"]);
    assert!(!r.c.program().running && r.c.state() == State::Detached);
}

#[test]
fn a_program_runs_only_from_rest_with_servos_on() {
    let s = stored(&example("wave"));
    let mut r = Rig::new();
    r.tick();
    assert_eq!(
        r.line("M804")[0],
        format!("error: {:#}", Reason::Busy),
        "soft start"
    );
    r.run_until_idle();
    assert_eq!(r.line("M804")[0], format!("error: {:#}", Reason::NoProgram));
    assert_eq!(r.upload(&s, s.crc()), []);
    r.line("G1 B20");
    r.tick();
    assert_eq!(r.line("M804")[0], format!("error: {:#}", Reason::Moving));
    r.run_until_idle();
    r.line("M0");
    assert_eq!(r.run_program(), [Reason::Stopped]);
    r.quiet_session();
    r.line("M18");
    assert_eq!(r.run_program(), [Reason::Detached]);
    r.quiet_session();
    r.line("G28");
    r.run_until_idle();
    r.run_ms(3_000);
    assert_eq!(r.run_program(), []);
    // A run over changes nothing more: the status seq is the run's, the state idle.
    r.run_ms(20_000);
    assert_eq!(r.c.state(), State::Idle);
}

#[test]
fn bad_uploads_are_refused_for_their_reason_and_the_stored_program_stays() {
    let good = stored(&example("wave"));
    let mut r = Rig::ready();
    assert_eq!(r.upload(&good, good.crc()), []);
    let before = (
        r.get_program_quietly(),
        r.c.storage().program_bytes().to_vec(),
    );
    let check = |r: &mut Rig, what: &str| {
        assert_eq!(
            (
                r.get_program_quietly(),
                r.c.storage().program_bytes().to_vec()
            ),
            before,
            "{what}"
        );
        let report = r.line("M114");
        assert_eq!(report.len(), 3, "{what}: next command served");
    };

    assert_eq!(r.upload(&good, good.crc() ^ 1), [Reason::ProgramCrc]);
    check(&mut r, "wrong CRC");

    let mut unreachable = good;
    unreachable = {
        let mut p = StoredProgram::new(unreachable.name, unreachable.limits);
        p.push(good.waypoints()[0]).unwrap();
        p.push(StoredWaypoint {
            goal: StoredGoal::Tip {
                x: 10_000,
                y: 0,
                z: 500,
                pitch: None,
                wrist_roll: None,
                gripper: None,
            },
            line: false,
            dwell_ms: 0,
        })
        .unwrap();
        p
    };
    assert_eq!(
        r.upload(&unreachable, unreachable.crc()),
        [Reason::ProgramInfeasible { waypoint: 1 }]
    );
    check(&mut r, "unreachable");
    // The console says where and why.
    for line in &upload_lines(&unreachable)[..3] {
        r.line(line);
    }
    let why = r.line("M802");
    assert!(
        why[0].starts_with("error: the program cannot run: waypoint 2, at the waypoint:")
            && why[0].contains("reach"),
        "{why:?}"
    );
    check(&mut r, "unreachable, typed");

    let seq = r.next_seq();
    r.send(HostMessage::BeginProgram {
        seq,
        count: 65,
        name: ProgramName::EMPTY,
        limits: StoredLimits::default(),
    });
    assert_eq!(r.hear().nacks(), [Reason::ProgramTooLong]);
    r.quiet_session();
    assert!(r.line("M800 N65")[0].starts_with("error: N must be 1 to 64"));
    let seq = r.next_seq();
    r.send(HostMessage::BeginProgram {
        seq,
        count: 2,
        name: ProgramName::EMPTY,
        limits: StoredLimits {
            speed_cdeg_s: 0,
            ..StoredLimits::default()
        },
    });
    assert_eq!(r.hear().nacks(), [Reason::InvalidProgram]);
    check(&mut r, "too many, zero limit");

    // Waypoints out of order, too few, too long a dwell, none begun.
    assert_eq!(r.line("M800 N2"), ["ok"]);
    assert_eq!(
        r.line("M801 I1 B0 S90 E0 W0 R0 G90"),
        [format!(
            "error: {:#}",
            Reason::UploadOutOfOrder { expected: 0 }
        )]
    );
    assert_eq!(r.line("M801 I0 B0 S90 E0 W0 R0 G90"), ["ok"]);
    assert_eq!(
        r.line("M802"),
        [format!(
            "error: {:#}",
            Reason::UploadIncomplete { received: 1 }
        )]
    );
    let seq = r.next_seq();
    r.send(HostMessage::ProgramWaypoint {
        seq,
        index: 1,
        waypoint: StoredWaypoint {
            dwell_ms: u32::MAX,
            ..StoredWaypoint::default()
        },
    });
    assert_eq!(r.hear().nacks(), [Reason::InvalidProgram]);
    r.quiet_session();
    assert_eq!(r.line("M801 I1 B0 S90 E0 W0 R0 G90"), ["ok"]);
    assert_eq!(
        r.line("M801 I2 B0 S90 E0 W0 R0 G90"),
        [format!(
            "error: {:#}",
            Reason::UploadOutOfOrder { expected: 2 }
        )]
    );
    check(&mut r, "out of order");

    // A failing flash: refused, flagged, the stored copy unchanged; then a good store works.
    let two = r.line("M803");
    assert!(two[1].starts_with("; upload: 2 of 2"), "{two:?}");
    let mut failing = MemoryStorage::new();
    failing.fail_writes = true;
    let mut f = Rig::with_storage(failing);
    f.run_until_idle();
    assert_eq!(f.upload(&good, good.crc()), [Reason::ProgramNotStored]);
    assert!(f.c.status().flags.contains(Flags::STORAGE_ERROR));
    assert_eq!(f.get_program().waypoints, 0);

    let seq = r.next_seq();
    r.send(HostMessage::StoreProgram { seq, crc: 0 });
    assert_eq!(r.hear().nacks(), [Reason::ProgramCrc]);
    r.quiet_session();
    assert_eq!(r.line("M802")[1], "ok");
    assert_eq!(r.get_program().waypoints, 2, "the good upload replaced it");
    let seq = r.next_seq();
    r.send(HostMessage::StoreProgram { seq, crc: 0 });
    assert_eq!(r.hear().nacks(), [Reason::UploadNotBegun]);
    r.quiet_session();
    assert_eq!(
        r.line("M801 I0 B0 S90 E0 W0 R0 G90"),
        [format!("error: {:#}", Reason::UploadNotBegun)]
    );
}

#[test]
fn a_stored_program_survives_a_power_cycle_and_never_starts_by_itself() {
    let s = stored(&example("square"));
    let mut r = Rig::ready();
    assert_eq!(r.upload(&s, s.crc()), []);
    let storage = r.c.storage().clone();

    let mut again = Rig::with_storage(storage.clone());
    again.run_until_idle();
    again.run_ms(5_000);
    assert_eq!(again.c.state(), State::Idle);
    assert_eq!(again.c.pose(), again.c.config().home(), "nothing ran");
    assert_eq!(again.get_program_quietly(), s.info());
    assert!(
        again.c.status().flags.contains(Flags::CONFIG_DEFAULTS),
        "config untouched"
    );
    assert_eq!(again.run_program(), []);

    // A decayed program record: none loaded, and M803 says why.
    let mut bytes = storage.program_bytes().to_vec();
    bytes[20] ^= 0x10;
    let mut decayed = Rig::with_storage(MemoryStorage::new().with_program_bytes(&bytes));
    decayed.run_until_idle();
    assert_eq!(decayed.get_program_quietly().waypoints, 0);
    assert_eq!(
        decayed.line("M803")[0],
        "program: none (stored program is corrupt (CRC mismatch); upload it again)"
    );
    assert_eq!(
        decayed.line("M804"),
        [format!("error: {:#}", Reason::NoProgram)]
    );
    assert_eq!(
        Rig::ready().line("M803"),
        ["program: none (no stored program)", "ok"]
    );
}

#[test]
fn the_button_runs_and_stops_the_stored_program() {
    let s = stored(&example("wave"));
    let mut r = Rig::ready();
    r.c.button_pressed();
    let heard = r.hear();
    assert_eq!(
        heard.lines,
        [format!("error: button: {:#}", Reason::NoProgram)]
    );
    assert_eq!(r.upload(&s, s.crc()), []);
    r.c.button_pressed();
    assert_eq!(
        r.hear().lines,
        ["button: program running; M0 or the button stops it"]
    );
    r.run_ms(1_000);
    assert!(r.c.program().running);
    r.c.button_pressed();
    let held = r.c.pose();
    assert_eq!(r.c.state(), State::Stopped);
    r.run_ms(1_000);
    assert_eq!(r.c.pose(), held);
    // A second press while stopped is refused (stopped: M17 first), and says so.
    r.c.button_pressed();
    assert!(
        r.hear()
            .lines
            .iter()
            .any(|l| l.starts_with("error: button: stopped"))
    );
    assert_eq!(r.c.pose(), held);
}

impl Rig {
    /// Lets the binary session lapse, so the console is heard again.
    fn quiet_session(&mut self) {
        self.run_ms(BINARY_SESSION_MS + 2 * TICK_MS);
        self.hear();
    }
}
