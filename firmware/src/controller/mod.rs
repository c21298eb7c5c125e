//! The firmware's logic: bytes in, servo pulses and replies out. No hardware types; the chip's
//! `main.rs`, `firmware-sim` and the page's virtual arm all drive this same type.
//!
//! ```text
//!   receive(bytes) ─→ Decoder ─┬─ frame ─→ command::from_frame ───────────────┐
//!                              └─ line ──→ text::parse ─→ command::from_text ─┴─→ Machine::execute
//!                                                                                      │
//!   output() ←─ Ack / Nack, after any Hello or Config frames ←─┬── Outcome ─────────────┘
//!   output() ←─ report lines, then "ok" or "error: …" ←────────┘   (reply.rs, report.rs)
//!
//!   tick(now_ms), 50 Hz ─→ Watchdog, SoftStart, Motion::tick ─→ pulses_us() ─→ LEDC
//!                       ─→ Session ─→ status frame ─→ output()
//! ```
//!
//! Both front ends are thin: a frame or a typed line is lowered into one internal `Command`
//! (radians, centimetres, a motion plan), `Machine::execute` handles it once, and the one
//! result, `Result<Done, Refusal>`, is rendered back the way the command came: `Ack`/`Nack` for
//! a frame, report lines and `ok` or `error: …` for a line.
//!
//! | file | what it holds |
//! |---|---|
//! | `mod.rs` | [`Controller`], its public API, the two front ends and the tick |
//! | `command.rs` | the internal `Command`, lowered from a frame or a text command |
//! | `machine.rs` | `Machine`: state, limits, IK, motion, outputs, configuration; `execute` |
//! | `reply.rs` | `Done`, `Refusal`, the outgoing queue, and the binary and text renderings |
//! | `report.rs` | what `M114`, `M115`, `M503`, `M803`, `help`, `Hello`, `GetConfig` and `GetProgram` say |
//! | `program.rs` | `Programs`: the upload under way, the stored program, a run ticking through its plan |
//! | `soft_start.rs` | `SoftStart`: attaching the servos one at a time |
//! | `session.rs` | `Session`: the binary session and its status stream |
//! | `watchdog.rs` | `Watchdog`: holding the arm when a streaming host goes silent |
//!
//! # Rules
//!
//! - **Limits.** Every joint target, however it arrives (set-joints, IK, text), must lie within
//!   that joint's configured limits, or the command is refused with a nack and nothing moves.
//!   Configurations whose limits map outside the servo's pulse range are refused too, so an
//!   accepted target always has a valid pulse.
//! - **Motion.** Targets become [`Motion`](ik_core::motion::Motion) targets, slew-limited at each
//!   joint's configured speed (default 90 °/s) and ticked at 50 Hz. Streamed set-joints (no
//!   duration) chase; everything else moves all joints together.
//! - **Soft start.** A hobby servo has no position sensor: whatever pulse it gets first, it goes
//!   there at full speed. So at power-up the controller assumes the arm rests in its configured
//!   *park* pose (home, by default — leave the arm there when switching off), attaches the
//!   servos one at a time, every [`ATTACH_STAGGER_MS`], hand first (gripper, roll, wrist, elbow,
//!   shoulder, base: the light joints lock before the heavy ones lift them), each at its park
//!   angle, then moves to home at [`SOFT_START_SPEED_DPS`]. Moves are refused
//!   ([`Reason::Busy`](ik_core::proto::Reason::Busy)) until that is done. The same stagger runs
//!   on attach after a detach, from the last commanded pose.
//! - **Sessions.** A valid binary frame opens a binary session, which lasts until
//!   [`BINARY_SESSION_MS`] pass without one. In it the device streams [`Status`] every
//!   `status_every` ticks, and ignores text lines: nobody can type on a port the page holds
//!   open, so a "line" then can only be a damaged frame, and a damaged frame must never act.
//! - **Watchdog.** A streamed set-joints (one without a duration) arms it; any valid frame feeds
//!   it. When no valid frame arrives for the configured timeout (500 ms) the arm holds where it
//!   is ([`State::Holding`], resumed by the next command) or, if configured, detaches. A
//!   discrete move (with a duration, move-to, home), stop or detach disarms it: a host that sent
//!   one move and nothing since is not streaming. Hosts that stream but pause keep it fed with
//!   `Heartbeat`. A typed command disarms it too.
//! - **Line noise.** A zero byte puts the decoder into binary mode. A line typed after it is read
//!   as text again (see [`ik_core::proto::frame`]); bytes that are neither a frame nor a line are
//!   dropped after [`FRAME_SILENCE_MS`] without a byte, counted as an rx error, so a stray zero
//!   never leaves the console deaf.
//! - **Bounds.** Speeds 1–600 °/s, durations and the watchdog timeout up to 60 s; anything
//!   outside is refused before it can move a servo.
//! - **Programs.** One program of up to
//!   [`PROGRAM_CAPACITY`](ik_core::program::stored::PROGRAM_CAPACITY) (64) waypoints is kept in
//!   the flash beside the configuration, in the compact record of
//!   [`ik_core::program::stored`]. It is uploaded a waypoint a frame (`BeginProgram`,
//!   `ProgramWaypoint`, `StoreProgram`) or a line (`M800`, `M801`, `M802`) into a buffer of its
//!   own; a store checks that every waypoint arrived, the CRC if one is given, and that the
//!   planner ([`ik_core::program::plan_into`]) can run it on this arm from home, then writes and
//!   reads back the record. Any refusal names its reason and leaves the stored program as it was.
//!   It runs (`RunProgram`, `M804`, the board's button) only from rest with the servos on,
//!   planned again from where the arm is: a slow safe start, then its moves, the commanded pose
//!   at every tick the sample `reachlab program --csv` prints for that tick (the program's
//!   speeds capped at each joint's configured speed). While it runs the state is
//!   [`State::Moving`] with [`Flags::PROGRAM`], and every command that would move the arm,
//!   change the configuration or touch the program is refused
//!   ([`Reason::ProgramRunning`](ik_core::proto::Reason::ProgramRunning)), streamed set-joints
//!   included: a host that wants the arm back stops the program first. Stop (`M0`, `Stop`, the
//!   button) halts the arm at once where it is, [`State::Stopped`]; detach (`M18`, `M112`) and the
//!   watchdog end a run too; nothing resumes it: attach leaves the arm idle where it stopped, and
//!   only a new run starts the program again, from the beginning. A stored program never starts
//!   at power-up (there is no autostart setting).
//! - **Errors.** Corrupt frames are counted ([`Status::rx_errors`]) and flagged, never acted on.
//!   A stored configuration that does not load leaves the factory defaults in use, flagged
//!   [`Flags::CONFIG_DEFAULTS`]; a failed store is refused and flagged
//!   [`Flags::STORAGE_ERROR`]. Text refusals are ASCII (`{:#}`: "deg", "us").

use ik_core::program::stored::ProgramInfo;
use ik_core::proto::config::pose_to_wire;
use ik_core::proto::{
    self, Build, Chip, DecodeError, Decoder, DeviceConfig, DeviceInfo, FRAME_SILENCE_MS, Flags,
    HostMessage, Received, State, Status, text,
};
use ik_core::{Arm, Pose};

use crate::storage::Storage;

mod command;
mod machine;
mod program;
mod reply;
mod report;
mod session;
mod soft_start;
mod watchdog;

use machine::Machine;
use reply::Outbox;
use report::Report;
use session::Session;
use watchdog::Watchdog;

pub use reply::OUTPUT_CAPACITY;
pub use session::BINARY_SESSION_MS;
pub use soft_start::{ATTACH_ORDER, ATTACH_STAGGER_MS, SOFT_START_SPEED_DPS};

/// Control rate (Hz): one tick per servo frame. The motion planner's rate,
/// [`ik_core::motion::TICK_HZ`], as an integer.
pub const TICK_HZ: u32 = ik_core::motion::TICK_HZ as u32;

/// Milliseconds per tick.
pub const TICK_MS: u32 = 1000 / TICK_HZ;

// A whole number of ticks per second and of milliseconds per tick, and one byte in the hello.
const _: () = assert!(
    TICK_HZ as f32 == ik_core::motion::TICK_HZ && 1000 % TICK_HZ == 0 && TICK_HZ <= u8::MAX as u32
);

/// This firmware's version, from the crate version.
pub const FIRMWARE_VERSION: [u8; 3] = parse_version(env!("CARGO_PKG_VERSION"));

const fn parse_version(version: &str) -> [u8; 3] {
    let bytes = version.as_bytes();
    let mut out = [0u8; 3];
    let mut part = 0;
    let mut at = 0;
    while at < bytes.len() && part < 3 {
        let byte = bytes[at];
        if byte == b'.' {
            part += 1;
        } else if byte.is_ascii_digit() {
            out[part] = out[part].wrapping_mul(10).wrapping_add(byte - b'0');
        } else {
            break;
        }
        at += 1;
    }
    out
}

/// How a controller presents itself and reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Options {
    /// What it runs on, for the hello.
    pub chip: Chip,
    /// Ticks between status frames in a binary session (1 = every tick, 50 Hz).
    pub status_every: u8,
    /// Print a one-line banner at power-up.
    pub banner: bool,
    /// Which build this is, for the hello and `M115` (the chip image's comes from its build
    /// script: `firmware/build.rs`).
    pub build: Build,
}

impl Options {
    /// Status every tick, with a banner.
    #[must_use]
    pub const fn new(chip: Chip) -> Self {
        Self {
            chip,
            status_every: 1,
            banner: true,
            build: Build::UNKNOWN,
        }
    }
}

/// The arm's controller. See the [module docs](self) for its rules.
pub struct Controller<S: Storage> {
    decoder: Decoder<HostMessage>,
    machine: Machine<S>,
    session: Session,
    watchdog: Watchdog,
    out: Outbox,
    options: Options,
    /// Decoder errors and lines dropped in a binary session ([`Status::rx_errors`]).
    rx_errors: u16,
    /// The latest tick's time (ms); bytes that arrive between ticks arrive at it.
    now_ms: u32,
    /// The tick time at which the last byte arrived (ms), for the decoder's silence deadline.
    rx_at_ms: u32,
    ticked: bool,
}

impl<S: Storage> Controller<S> {
    /// Powers up: loads the configuration from `storage` (factory defaults if it holds none
    /// usable) and begins the soft start on the first [`tick`](Self::tick).
    pub fn new(storage: S, options: Options) -> Self {
        let options = Options {
            status_every: options.status_every.max(1),
            ..options
        };
        let machine = Machine::power_up(storage);
        let mut out = Outbox::new();
        if options.banner {
            report::banner(&mut out, options.chip, machine.factory_defaults());
        }
        Self {
            decoder: Decoder::new(),
            machine,
            session: Session::new(options.status_every),
            watchdog: Watchdog::new(),
            out,
            options,
            rx_errors: 0,
            now_ms: 0,
            rx_at_ms: 0,
            ticked: false,
        }
    }

    /// Takes bytes from the serial port, in any chunking. Replies are queued at once; motion
    /// starts on the next tick.
    pub fn receive(&mut self, bytes: &[u8]) {
        if !bytes.is_empty() {
            self.rx_at_ms = self.now_ms;
        }
        for &byte in bytes {
            if let Some(received) = self.decoder.push(byte) {
                match received {
                    Received::Message(message) => self.on_frame(message),
                    // Parsed here, so that the decoder's buffer, which holds the line, is free
                    // again; acted on only outside a binary session.
                    Received::Line(line) => {
                        let parsed = text::parse(line);
                        self.on_line(parsed);
                    }
                    Received::Error(error) => self.on_decode_error(error),
                }
            }
        }
    }

    /// The session moved to another serial port ([`crate::ports`]): a partial frame or line
    /// from the old port is dropped, so the new port's first unit is read on its own.
    pub fn port_changed(&mut self) {
        self.decoder.reset();
    }

    /// Advances one tick (call at [`TICK_HZ`]); `now_ms` is a free-running millisecond clock
    /// (it may wrap).
    pub fn tick(&mut self, now_ms: u32) {
        if !self.ticked {
            self.ticked = true;
            self.machine.begin_soft_start(now_ms);
        }
        self.now_ms = now_ms;
        self.session.tick(now_ms);
        let timeout_ms = self.machine.config().watchdog.timeout_ms;
        if self
            .watchdog
            .expired(self.session.since_last_frame(now_ms), timeout_ms)
            && self.machine.watchdog_fired()
        {
            self.watchdog.trip();
        }
        self.machine.tick(now_ms);
        if self.session.status_due(now_ms) {
            let status = self.status();
            self.out.status(status);
        }
        // Binary mode with nothing arriving: whatever is half-received is not a frame on its way.
        if self.decoder.is_binary()
            && now_ms.wrapping_sub(self.rx_at_ms) >= FRAME_SILENCE_MS
            && let Some(error) = self.decoder.expire()
        {
            self.on_decode_error(error);
        }
    }

    /// Pulse width for each servo (µs), base first; `0.0` where the output is off.
    #[must_use]
    pub fn pulses_us(&self) -> [f32; 6] {
        self.machine.pulses_us()
    }

    /// The bytes waiting to be sent, oldest first; take them with
    /// [`consume_output`](Self::consume_output) once written.
    #[must_use]
    pub fn output(&self) -> &[u8] {
        self.out.peek()
    }

    /// Drops the first `count` waiting output bytes (sent).
    pub fn consume_output(&mut self, count: usize) {
        self.out.consume(count);
    }

    /// Moves waiting output into `buf`; returns how many bytes.
    pub fn read_output(&mut self, buf: &mut [u8]) -> usize {
        self.out.read(buf)
    }

    /// What the next status frame would say.
    #[must_use]
    pub fn status(&self) -> Status {
        Status {
            seq: self.session.target_seq(),
            state: self.machine.state(),
            flags: self.flags(),
            joints: pose_to_wire(self.machine.pose()),
            pulses_us: self.machine.rounded_pulses_us(),
            rx_errors: self.rx_errors,
        }
    }

    /// The controller's state.
    #[must_use]
    pub fn state(&self) -> State {
        self.machine.state()
    }

    /// The commanded pose this tick.
    #[must_use]
    pub fn pose(&self) -> Pose {
        self.machine.pose()
    }

    /// The pose the joints are heading for.
    #[must_use]
    pub fn target(&self) -> Pose {
        self.machine.target()
    }

    /// Whether each output is on.
    #[must_use]
    pub fn attached(&self) -> [bool; 6] {
        self.machine.attached()
    }

    /// The configuration in force.
    #[must_use]
    pub fn config(&self) -> &DeviceConfig {
        self.machine.config()
    }

    /// The arm the configuration describes.
    #[must_use]
    pub fn arm(&self) -> &Arm {
        self.machine.arm()
    }

    /// The storage (to inspect what was written).
    #[must_use]
    pub fn storage(&self) -> &S {
        self.machine.storage()
    }

    /// What the device says about itself in its hello.
    #[must_use]
    pub fn info(&self) -> DeviceInfo {
        DeviceInfo {
            protocol: proto::VERSION,
            firmware: FIRMWARE_VERSION,
            chip: self.options.chip,
            geometry: self.machine.config().geometry,
            tick_hz: TICK_HZ as u8,
            build: self.options.build,
        }
    }

    /// The stored program, and whether it runs ([`DeviceMessage::Program`] says the same).
    ///
    /// [`DeviceMessage::Program`]: ik_core::proto::DeviceMessage::Program
    #[must_use]
    pub fn program(&self) -> ProgramInfo {
        self.machine.programs().info()
    }

    /// The board's button (BOOT on the C3 DevKit) was pressed, debounced: it stops a running
    /// program (as `M0` would: the arm holds, stopped), or else runs the stored one (as `M804`).
    /// Outside a binary session the console hears what it did.
    pub fn button_pressed(&mut self) {
        let command = if self.machine.program_running() {
            command::Command::Stop
        } else {
            command::Command::RunProgram
        };
        // Nobody who pressed a button is streaming.
        self.watchdog.disarm();
        let outcome = self.machine.execute(command, self.now_ms);
        let typing = !self.session.is_open(self.now_ms);
        match outcome {
            Ok(_) if typing => self.out.line(if command == command::Command::Stop {
                b"button: program stopped; M17 or G28 to go on"
            } else {
                b"button: program running; M0 or the button stops it"
            }),
            Ok(_) => {}
            Err(refusal) => {
                self.out.flag(Flags::REJECTED);
                if typing {
                    self.out
                        .line_fmt(format_args!("error: button: {refusal:#}"));
                }
            }
        }
    }

    // ---- the two front ends -------------------------------------------------------------

    /// A binary frame: feeds the session and the watchdog, then lowers, executes and acks.
    fn on_frame(&mut self, message: HostMessage) {
        self.session.frame_arrived(self.now_ms);
        self.watchdog.frame_arrived(&message);
        self.machine.resume_from_hold();
        let seq = message.seq();
        let outcome = command::from_frame(message).and_then(|command| {
            let sets_target = command.sets_target();
            let done = self.machine.execute(command, self.now_ms)?;
            if sets_target && let Some(seq) = seq {
                self.session.set_target_seq(seq);
            }
            Ok(done)
        });
        self.reply_to_frame(seq, outcome);
    }

    /// A parsed text line: ignored in a binary session (see "Sessions"), else lowered,
    /// executed and answered.
    fn on_line(&mut self, parsed: Result<Option<text::Command>, text::TextError>) {
        if self.session.is_open(self.now_ms) {
            self.count_rx_error();
            return;
        }
        match parsed {
            Ok(None) => {}
            Ok(Some(typed)) => {
                // A person is typing: the binary session, and with it the watchdog, is over.
                self.watchdog.disarm();
                let outcome = command::from_text(typed)
                    .and_then(|command| self.machine.execute(command, self.now_ms));
                self.reply_to_line(outcome);
            }
            Err(error) => {
                self.out.flag(Flags::REJECTED);
                self.out.error(error);
            }
        }
    }

    /// Bytes the decoder dropped: counted; a person typing is told, a host hears who we are.
    fn on_decode_error(&mut self, error: DecodeError) {
        self.count_rx_error();
        if error.is_text() || error == DecodeError::FrameTimeout {
            // A person may be typing: tell them, unless the page holds the port.
            if !self.session.is_open(self.now_ms) {
                self.out.error(error);
            }
        } else if let DecodeError::Version { .. } = error {
            // An intact frame of another version: say who we are, so the host can tell.
            self.report_frames(Report::About);
        }
    }

    fn count_rx_error(&mut self) {
        self.rx_errors = self.rx_errors.wrapping_add(1);
        self.out.flag(Flags::RX_ERROR);
    }

    /// Every flag in force: the configuration's, the watchdog's, and this status period's events.
    fn flags(&self) -> Flags {
        Flags(self.machine.flags() | self.watchdog.flags() | self.out.events())
    }
}

#[cfg(test)]
mod tests;
