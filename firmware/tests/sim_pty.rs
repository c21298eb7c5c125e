//! `firmware-sim` driven over its pty from Rust, with the same `ik_core::proto` the page uses:
//! text, binary, a corrupted stream, and the target → pulse latency.
//!
//! `cargo test -p firmware --features sim --test sim_pty -- --nocapture` prints the figures.

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Read, Write};
use std::os::fd::AsRawFd;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use firmware::ik_core::proto::{
    self, Decoder, DeviceMessage, HostMessage, Received, State, Status,
};

struct Sim {
    child: Child,
    port: File,
    decoder: Decoder<DeviceMessage, { proto::MAX_REPLY_LINE }>,
    /// Every message heard, with when.
    heard: Vec<(Instant, DeviceMessage)>,
    lines: Vec<String>,
}

impl Sim {
    fn start() -> Self {
        let mut child = Command::new(env!("CARGO_BIN_EXE_firmware-sim"))
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("firmware-sim starts");
        let mut first = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut first)
            .unwrap();
        let path = first.strip_prefix("PTY ").expect("PTY <path>").trim();
        let port = OpenOptions::new()
            .read(true)
            .write(true)
            .open(path)
            .unwrap();
        let fd = port.as_raw_fd();
        // SAFETY: termios and fcntl on a descriptor we own.
        unsafe {
            let mut tio: libc::termios = std::mem::zeroed();
            assert_eq!(libc::tcgetattr(fd, &mut tio), 0);
            libc::cfmakeraw(&mut tio);
            assert_eq!(libc::tcsetattr(fd, libc::TCSANOW, &tio), 0);
            let flags = libc::fcntl(fd, libc::F_GETFL);
            libc::fcntl(fd, libc::F_SETFL, flags | libc::O_NONBLOCK);
        }
        Self {
            child,
            port,
            decoder: Decoder::new(),
            heard: Vec::new(),
            lines: Vec::new(),
        }
    }

    fn send(&mut self, m: &HostMessage) {
        let mut buf = [0u8; proto::MAX_FRAME];
        let n = proto::encode(m, &mut buf).unwrap();
        self.port.write_all(&buf[..n]).unwrap();
    }

    /// Waits up to `ms` for bytes and takes them in.
    fn pump(&mut self, ms: i32) {
        let mut fds = libc::pollfd {
            fd: self.port.as_raw_fd(),
            events: libc::POLLIN,
            revents: 0,
        };
        // SAFETY: one valid pollfd.
        if unsafe { libc::poll(&mut fds, 1, ms) } <= 0 {
            return;
        }
        let mut buf = [0u8; 4096];
        let Ok(n) = self.port.read(&mut buf) else {
            return;
        };
        let now = Instant::now();
        let (heard, lines) = (&mut self.heard, &mut self.lines);
        self.decoder.feed(&buf[..n], |r| match r {
            Received::Message(m) => heard.push((now, m)),
            Received::Line(l) => lines.push(l.to_string()),
            Received::Error(e) => panic!("device sent a bad frame: {e}"),
        });
    }

    fn command(&mut self, line: &str) -> Vec<String> {
        // Whatever came before (the power-up banner) is not the reply.
        self.pump(10);
        self.lines.clear();
        self.port
            .write_all(format!("{line}\r\n").as_bytes())
            .unwrap();
        let end = Instant::now() + Duration::from_secs(2);
        while Instant::now() < end {
            self.pump(5);
            if let Some(last) = self.lines.last()
                && (last == "ok" || last.starts_with("error:"))
            {
                return self.lines.clone();
            }
        }
        panic!("no reply to {line}: {:?}", self.lines);
    }

    /// Asks `M114` until the state is idle; returns that report.
    fn wait_text_idle(&mut self) -> Vec<String> {
        let end = Instant::now() + Duration::from_secs(20);
        while Instant::now() < end {
            let report = self.command("M114");
            if report[0].ends_with("state:idle") {
                return report;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        panic!("never idle");
    }

    fn wait_for(&mut self, what: &str, pred: impl Fn(&DeviceMessage) -> bool) -> DeviceMessage {
        let end = Instant::now() + Duration::from_secs(5);
        let mut beat = Instant::now();
        while Instant::now() < end {
            if Instant::now() >= beat {
                self.send(&HostMessage::Heartbeat { seq: 0 });
                beat += Duration::from_millis(100);
            }
            self.pump(5);
            if let Some((_, m)) = self.heard.iter().find(|(_, m)| pred(m)) {
                return *m;
            }
        }
        panic!("never heard {what}");
    }

    fn statuses(&self) -> Vec<(Instant, Status)> {
        self.heard
            .iter()
            .filter_map(|(t, m)| match m {
                DeviceMessage::Status(s) => Some((*t, *s)),
                _ => None,
            })
            .collect()
    }

    fn stop(mut self) {
        drop(self.child.stdin.take());
        let status = self.child.wait().unwrap();
        assert!(status.success(), "{status}");
    }
}

#[test]
fn text_then_binary_then_latency() {
    let mut sim = Sim::start();

    // A person first, once the soft start is over (however long a loaded machine takes).
    let report = sim.wait_text_idle();
    assert!(report[0].starts_with("X:0.00 Y:0.00 Z:47.50"), "{report:?}");
    assert_eq!(sim.command("G0 X10 Y0 Z30"), ["ok"]);
    assert!(sim.command("nonsense")[0].starts_with("error:"));
    assert_eq!(sim.command("G28"), ["ok"]);
    let report = sim.wait_text_idle();
    assert!(report[0].starts_with("X:0.00 Y:0.00 Z:47.50"), "{report:?}");

    // Then the page.
    sim.send(&HostMessage::Hello {
        version: proto::VERSION,
    });
    let hello = sim.wait_for("hello", |m| matches!(m, DeviceMessage::Hello(_)));
    assert!(matches!(hello, DeviceMessage::Hello(i) if i.protocol == proto::VERSION));
    sim.wait_for(
        "idle",
        |m| matches!(m, DeviceMessage::Status(s) if s.state == State::Idle),
    );

    // A corrupted frame moves nothing.
    sim.heard.clear();
    let mut buf = [0u8; proto::MAX_FRAME];
    let n = proto::encode(
        &HostMessage::SetJoints {
            seq: 999,
            joints: [4500; 6],
            duration_ms: None,
        },
        &mut buf,
    )
    .unwrap();
    for i in 1..n - 1 {
        let mut bad = buf[..n].to_vec();
        bad[i] ^= 0x10;
        sim.port.write_all(&bad).unwrap();
    }
    let t = Instant::now();
    while t.elapsed() < Duration::from_millis(300) {
        sim.pump(5);
    }
    let statuses = sim.statuses();
    assert!(!statuses.is_empty());
    assert!(
        statuses
            .iter()
            .all(|(_, s)| s.joints == [0, 9000, 0, 0, 0, 9000])
    );
    assert!(
        !sim.heard
            .iter()
            .any(|(_, m)| matches!(m, DeviceMessage::Ack { seq: 999 }))
    );
    println!(
        "corrupted set-joints frames sent: {}, accepted: 0, device rx_errors: {}",
        n - 2,
        statuses.last().unwrap().1.rx_errors
    );

    // Latency: stream at 49.3 Hz so the arrival phase sweeps the whole tick.
    sim.heard.clear();
    let mut sent: Vec<(u16, Instant, i16)> = Vec::new();
    let mut bytes = 0usize;
    let mut angle: i16 = 0;
    let start = Instant::now();
    let mut next = start;
    let mut seq: u16 = 1000;
    while sent.len() < 250 {
        if Instant::now() >= next {
            seq += 1;
            angle += if (seq / 40).is_multiple_of(2) {
                50
            } else {
                -50
            };
            let m = HostMessage::SetJoints {
                seq,
                joints: [angle, 9000, 0, 0, 0, 9000],
                duration_ms: None,
            };
            let n = proto::encode(&m, &mut buf).unwrap();
            bytes += n;
            sim.port.write_all(&buf[..n]).unwrap();
            sent.push((seq, Instant::now(), angle));
            next += Duration::from_micros(20_300);
        }
        sim.pump(1);
    }
    let t = Instant::now();
    while t.elapsed() < Duration::from_millis(100) {
        sim.pump(5);
    }
    let statuses = sim.statuses();
    let status_bytes: usize = statuses
        .iter()
        .map(|(_, s)| proto::encode(&DeviceMessage::Status(*s), &mut buf).unwrap())
        .sum::<usize>()
        / statuses.len().max(1);
    let mut lat: Vec<f64> = Vec::new();
    // For each frame, the first status carrying it (or a newer one) at that frame's target. On
    // a loaded machine several frames can land in one tick and together ask for more than one
    // tick's slew; the arm then reaches the newest target a tick later (timing is reported, not
    // asserted).
    let target_of = |seq: u16| sent.iter().find(|(q, _, _)| *q == seq).map(|f| f.2);
    for (s, t0, _) in &sent {
        if let Some((t, st)) = statuses
            .iter()
            .find(|(_, st)| st.seq >= *s && target_of(st.seq) == Some(st.joints[0]))
        {
            let target = st.joints[0];
            let expect = 1500.0 + f32::from(target) / 100.0 * 2000.0 / 180.0;
            assert!((f32::from(st.pulses_us[0]) - expect).abs() <= 1.0);
            lat.push(t.duration_since(*t0).as_secs_f64() * 1000.0);
        }
    }
    assert!(lat.len() >= 240, "{}", lat.len());
    lat.sort_by(f64::total_cmp);
    let pct = |p: f64| lat[((lat.len() - 1) as f64 * p) as usize];
    let mean_frame = bytes as f64 / sent.len() as f64;
    println!(
        "set-joints: {} frames, {:.1} B each on average, {:.1}% of 115200 baud (11520 B/s) at 50 Hz",
        sent.len(),
        mean_frame,
        mean_frame * 50.0 / 11520.0 * 100.0
    );
    println!(
        "status: {status_bytes} B each, {:.1}% of 11520 B/s at 50 Hz; acks 9-10 B each",
        status_bytes as f64 * 50.0 / 11520.0 * 100.0
    );
    println!(
        "target -> pulse latency over {} frames: min {:.1} ms, p50 {:.1} ms, p95 {:.1} ms, max {:.1} ms",
        lat.len(),
        lat[0],
        pct(0.5),
        pct(0.95),
        lat[lat.len() - 1]
    );
    // Reported, not asserted: timing on a shared machine says nothing about the firmware. The
    // figure to compare with is one 20 ms servo period.
    sim.stop();
}
