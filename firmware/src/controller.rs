//! The firmware's logic: bytes in, servo pulses and replies out. No hardware types; the chip's
//! `main.rs`, `firmware-sim` and the page's virtual arm all drive this same type.
//!
//! ```text
//!   receive(bytes) ─→ Decoder ─┬─ frame ─→ command ─→ limits / IK ─→ Motion target ─┐
//!                              └─ line ──→ text::parse ─┘                             │
//!   tick(now_ms), 50 Hz ─→ Motion::tick ─→ pulses_us() ─→ LEDC      status frame ─→ output()
//! ```
//!
//! # Rules
//!
//! - **Limits.** Every joint target, however it arrives (set-joints, IK, text), must lie within
//!   that joint's configured limits, or the command is refused with a nack and nothing moves.
//!   Configurations whose limits map outside the servo's pulse range are refused too, so an
//!   accepted target always has a valid pulse.
//! - **Motion.** Targets become [`Motion`] targets, slew-limited at each joint's configured speed
//!   (default 90 °/s) and ticked at 50 Hz. Streamed set-joints (no duration) chase; everything else
//!   moves all joints together.
//! - **Soft start.** A hobby servo has no position sensor: whatever pulse it gets first, it goes
//!   there at full speed. So at power-up the controller assumes the arm rests in its configured
//!   *park* pose (home, by default — leave the arm there when switching off), attaches the
//!   servos one at a time, every [`ATTACH_STAGGER_MS`], hand first (gripper, roll, wrist, elbow,
//!   shoulder, base: the light joints lock before the heavy ones lift them), each at its park
//!   angle, then moves to home at [`SOFT_START_SPEED_DPS`]. Moves are refused
//!   ([`Reason::Busy`]) until that is done. The same stagger runs on attach after a detach, from
//!   the last commanded pose.
//! - **Sessions.** A valid binary frame opens a binary session, which lasts until
//!   [`BINARY_SESSION_MS`] pass without one. In it the device streams [`Status`] every
//!   `status_every` ticks, and ignores text lines: nobody can type on a port the page holds
//!   open, so a "line" then can only be a damaged frame, and a damaged frame must never act.
//! - **Watchdog.** A streamed set-joints (one without a duration) arms it; any valid frame feeds
//!   it. When no valid frame arrives for the configured timeout (500 ms) the arm holds where it
//!   is ([`State::Holding`], resumed by the next command) or, if configured, detaches. A
//!   discrete move (with a duration, move-to, home), stop or detach disarms it: a host that sent
//!   one move and nothing since is not streaming. Hosts that stream but pause keep it fed with
//!   `Heartbeat`.
//! - **Line noise.** A zero byte puts the decoder into binary mode. A line typed after it is read
//!   as text again (see [`ik_core::proto::frame`]); bytes that are neither a frame nor a line are
//!   dropped after [`FRAME_SILENCE_MS`] without a byte, counted as an rx error, so a stray zero
//!   never leaves the console deaf.
//! - **Bounds.** Speeds 1–600 °/s, durations and the watchdog timeout up to 60 s; anything
//!   outside is refused before it can move a servo.
//! - **Errors.** Corrupt frames are counted ([`Status::rx_errors`]) and flagged, never acted on.
//!   A stored configuration that does not load leaves the factory defaults in use, flagged
//!   [`Flags::CONFIG_DEFAULTS`]; a failed store is refused and flagged
//!   [`Flags::STORAGE_ERROR`].

use core::fmt::Write;

use ik_core::Solver;
use ik_core::math::{deg, to_deg};
use ik_core::motion::{Limits, Motion, Plan};
use ik_core::proto::config::{MAX_DURATION_MS, cdeg_to_rad, rad_to_cdeg, tenth_mm_to_cm};
use ik_core::proto::{
    self, Chip, Command, ConfigItem, DecodeError, Decoder, DeviceConfig, DeviceInfo, DeviceMessage,
    FRAME_SILENCE_MS, Flags, HostMessage, Pitch, Reason, Received, State, Status, WatchdogAction,
    WatchdogConfig, text,
};
use ik_core::{Arm, IkError, Joint, Joints, PitchPolicy, Target};

use crate::output::{Line, OutQueue};
use crate::storage::{self, Storage};

/// Control rate (Hz): one tick per servo frame.
pub const TICK_HZ: u32 = 50;

/// Milliseconds per tick.
pub const TICK_MS: u32 = 1000 / TICK_HZ;

/// Time between attaching one servo and the next during soft start (ms).
pub const ATTACH_STAGGER_MS: u32 = 250;

/// Speed of the soft-start move from park to home (°/s).
pub const SOFT_START_SPEED_DPS: f32 = 30.0;

/// A binary session ends this long after its last valid frame (ms).
pub const BINARY_SESSION_MS: u32 = 2000;

/// Capacity of the outgoing byte queue.
pub const OUTPUT_CAPACITY: usize = 2048;

/// Soft start attaches the servos in this order: the hand first.
pub const ATTACH_ORDER: [Joint; 6] = [
    Joint::Gripper,
    Joint::WristRoll,
    Joint::WristPitch,
    Joint::Elbow,
    Joint::Shoulder,
    Joint::Base,
];

/// This firmware's version, from the crate version.
pub const FIRMWARE_VERSION: [u8; 3] = parse_version(env!("CARGO_PKG_VERSION"));

const fn parse_version(s: &str) -> [u8; 3] {
    let b = s.as_bytes();
    let mut out = [0u8; 3];
    let mut part = 0;
    let mut i = 0;
    while i < b.len() && part < 3 {
        let c = b[i];
        if c == b'.' {
            part += 1;
        } else if c.is_ascii_digit() {
            out[part] = out[part].wrapping_mul(10).wrapping_add(c - b'0');
        } else {
            break;
        }
        i += 1;
    }
    out
}

/// Text replies end with CR LF, which every terminal shows as a new line.
const EOL: &[u8] = b"\r\n";

/// Longest text reply line.
const LINE: usize = proto::MAX_REPLY_LINE;

/// How a controller presents itself and reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Options {
    /// What it runs on, for the hello.
    pub chip: Chip,
    /// Ticks between status frames in a binary session (1 = every tick, 50 Hz).
    pub status_every: u8,
    /// Print a one-line banner at power-up.
    pub banner: bool,
}

impl Options {
    /// Status every tick, with a banner.
    #[must_use]
    pub const fn new(chip: Chip) -> Self {
        Self {
            chip,
            status_every: 1,
            banner: true,
        }
    }
}

/// Why a configuration change failed.
enum ConfigFailure {
    Invalid(proto::ConfigError),
    Storage,
}

/// The state behind the decoder, split off so a decoded line can be handled while the decoder
/// still holds it.
struct Core<S> {
    storage: S,
    options: Options,
    config: DeviceConfig,
    arm: Arm,
    solver: Solver,
    motion: Motion,
    state: State,
    /// Flags that stay until their cause is cleared.
    sticky: u8,
    /// Flags reported once, in the next status.
    events: u8,
    attached: [bool; 6],
    /// Soft start: how many of [`ATTACH_ORDER`] are attached, and when the next one is due.
    attach_next: usize,
    attach_due_ms: Option<u32>,
    home_after_attach: bool,
    out: OutQueue<OUTPUT_CAPACITY>,
    now_ms: u32,
    /// The tick time at which the last byte arrived (ms), for the decoder's silence deadline.
    rx_at_ms: u32,
    ticked: bool,
    /// Last valid frame (ms); `None` outside a binary session.
    last_frame_ms: Option<u32>,
    frame_since_tick: bool,
    watchdog_armed: bool,
    last_seq: u16,
    rx_errors: u16,
    ticks_to_status: u8,
    pulses: [f32; 6],
}

/// The arm's controller. See the [module docs](self) for its rules.
pub struct Controller<S: Storage> {
    decoder: Decoder<HostMessage>,
    core: Core<S>,
}

fn motion_limits(config: &DeviceConfig) -> Limits {
    Limits::from_speeds(config.max_speeds())
}

fn joints4(a: &[f32; 6]) -> Joints {
    Joints::new(a[0], a[1], a[2], a[3])
}

impl<S: Storage> Controller<S> {
    /// Powers up: loads the configuration from `storage` (factory defaults if it holds none
    /// usable) and begins the soft start on the first [`tick`](Self::tick).
    pub fn new(mut storage: S, options: Options) -> Self {
        let (config, defaults) = match storage::load_config(&mut storage) {
            Ok(c) => (c, false),
            Err(_) => (DeviceConfig::paper(), true),
        };
        let arm = config.to_arm();
        let park = config.park();
        // A loaded configuration was validated, so its speeds and park pose make a valid motion;
        // the factory one is checked by a test.
        let motion = match Motion::new(park, motion_limits(&config), TICK_HZ as f32) {
            Ok(m) => m,
            Err(_) => factory_motion(),
        };
        let mut core = Core {
            storage,
            options: Options {
                status_every: options.status_every.max(1),
                ..options
            },
            config,
            solver: Solver::new(&arm),
            arm,
            motion,
            state: State::Starting,
            sticky: if defaults { Flags::CONFIG_DEFAULTS } else { 0 },
            events: 0,
            attached: [false; 6],
            attach_next: 0,
            attach_due_ms: None,
            home_after_attach: true,
            out: OutQueue::new(),
            now_ms: 0,
            rx_at_ms: 0,
            ticked: false,
            last_frame_ms: None,
            frame_since_tick: false,
            watchdog_armed: false,
            last_seq: 0,
            rx_errors: 0,
            ticks_to_status: 1,
            pulses: [0.0; 6],
        };
        if core.options.banner {
            let mut l = Line::<LINE>::new();
            let v = FIRMWARE_VERSION;
            let _ = write!(
                l,
                "reachlab firmware {}.{}.{} protocol {} on {}: soft start{}; type help",
                v[0],
                v[1],
                v[2],
                proto::VERSION,
                core.options.chip.name(),
                if defaults { ", factory config" } else { "" }
            );
            core.push_line(l.as_bytes());
        }
        Self {
            decoder: Decoder::new(),
            core,
        }
    }

    /// Takes bytes from the serial port, in any chunking. Replies are queued at once; motion
    /// starts on the next tick.
    pub fn receive(&mut self, bytes: &[u8]) {
        if !bytes.is_empty() {
            self.core.rx_at_ms = self.core.now_ms;
        }
        for &b in bytes {
            if let Some(r) = self.decoder.push(b) {
                match r {
                    Received::Message(m) => self.core.on_message(m),
                    Received::Line(line) => self.core.on_line(line),
                    Received::Error(e) => self.core.on_decode_error(e),
                }
            }
        }
    }

    /// Advances one tick (call at [`TICK_HZ`]); `now_ms` is a free-running millisecond clock
    /// (it may wrap).
    pub fn tick(&mut self, now_ms: u32) {
        self.core.tick(now_ms);
        // Binary mode with nothing arriving: whatever is half-received is not a frame on its way.
        if self.decoder.is_binary()
            && self.core.elapsed_since(self.core.rx_at_ms) >= FRAME_SILENCE_MS
            && let Some(e) = self.decoder.expire()
        {
            self.core.on_decode_error(e);
        }
    }

    /// Pulse width for each servo (µs), base first; `0.0` where the output is off.
    #[must_use]
    pub fn pulses_us(&self) -> [f32; 6] {
        self.core.pulses
    }

    /// The bytes waiting to be sent, oldest first; take them with
    /// [`consume_output`](Self::consume_output) once written.
    #[must_use]
    pub fn output(&self) -> &[u8] {
        self.core.out.peek()
    }

    /// Drops the first `n` waiting output bytes (sent).
    pub fn consume_output(&mut self, n: usize) {
        self.core.out.consume(n);
    }

    /// Moves waiting output into `buf`; returns how many bytes.
    pub fn read_output(&mut self, buf: &mut [u8]) -> usize {
        self.core.out.read(buf)
    }

    /// What the next status frame would say.
    #[must_use]
    pub fn status(&self) -> Status {
        self.core.status()
    }

    /// The controller's state.
    #[must_use]
    pub fn state(&self) -> State {
        self.core.state
    }

    /// Commanded joint angles this tick (rad), base first.
    #[must_use]
    pub fn joints(&self) -> [f32; 6] {
        self.core.motion.position()
    }

    /// Where the joints are heading (rad), base first.
    #[must_use]
    pub fn target(&self) -> [f32; 6] {
        self.core.motion.target()
    }

    /// Whether each output is on.
    #[must_use]
    pub fn attached(&self) -> [bool; 6] {
        self.core.attached
    }

    /// The configuration in force.
    #[must_use]
    pub fn config(&self) -> &DeviceConfig {
        &self.core.config
    }

    /// The arm the configuration describes.
    #[must_use]
    pub fn arm(&self) -> &Arm {
        &self.core.arm
    }

    /// The storage (to inspect what was written).
    #[must_use]
    pub fn storage(&self) -> &S {
        &self.core.storage
    }

    /// What the device says about itself in its hello.
    #[must_use]
    pub fn info(&self) -> DeviceInfo {
        self.core.info()
    }
}

/// The factory configuration's motion at its park pose.
fn factory_motion() -> Motion {
    let paper = DeviceConfig::paper();
    Motion::new(paper.park(), motion_limits(&paper), TICK_HZ as f32)
        .expect("the factory configuration is valid (checked by `factory_config_is_valid`)")
}

impl<S: Storage> Core<S> {
    // ---- time, motion and outputs -------------------------------------------------------

    fn tick(&mut self, now_ms: u32) {
        if !self.ticked {
            self.ticked = true;
            self.attach_due_ms = Some(now_ms);
        }
        self.now_ms = now_ms;
        if self.frame_since_tick {
            self.frame_since_tick = false;
            self.last_frame_ms = Some(now_ms);
        }
        self.check_watchdog();
        self.step_attach();
        self.motion.tick();
        self.settle();
        self.update_pulses();
        self.maybe_send_status();
    }

    fn elapsed_since(&self, t: u32) -> u32 {
        self.now_ms.wrapping_sub(t)
    }

    fn in_binary_session(&self) -> bool {
        self.frame_since_tick
            || self
                .last_frame_ms
                .is_some_and(|t| self.elapsed_since(t) < BINARY_SESSION_MS)
    }

    fn check_watchdog(&mut self) {
        let timeout = u32::from(self.config.watchdog.timeout_ms);
        let Some(last) = self.last_frame_ms else {
            return;
        };
        if !self.watchdog_armed || timeout == 0 || self.elapsed_since(last) < timeout {
            return;
        }
        self.watchdog_armed = false;
        match self.config.watchdog.action {
            WatchdogAction::Hold => {
                if matches!(self.state, State::Idle | State::Moving) {
                    self.motion.hold();
                    self.state = State::Holding;
                    self.sticky |= Flags::WATCHDOG;
                }
            }
            WatchdogAction::Detach => {
                if self.state != State::Detached {
                    self.detach();
                    self.sticky |= Flags::WATCHDOG;
                }
            }
        }
    }

    fn step_attach(&mut self) {
        let Some(due) = self.attach_due_ms else {
            return;
        };
        // `due` may be in the past after a stall; wrapping difference below half the range
        // means it has come.
        if self.now_ms.wrapping_sub(due) > u32::MAX / 2 {
            return;
        }
        if let Some(joint) = ATTACH_ORDER.get(self.attach_next) {
            self.attached[joint.index()] = true;
            self.attach_next += 1;
        }
        if self.attach_next >= ATTACH_ORDER.len() {
            self.attach_due_ms = None;
            if self.state == State::Starting && self.home_after_attach {
                let plan = Plan::together().with_speed_cap(deg(SOFT_START_SPEED_DPS));
                let _ = self.motion.set_target(self.config.home(), plan);
            }
        } else {
            self.attach_due_ms = Some(due.wrapping_add(ATTACH_STAGGER_MS));
        }
    }

    fn settle(&mut self) {
        let done = self.motion.is_settled();
        match self.state {
            State::Moving if done => self.state = State::Idle,
            State::Starting if done && self.attach_due_ms.is_none() => self.state = State::Idle,
            _ => {}
        }
    }

    fn update_pulses(&mut self) {
        let angles = self.motion.position();
        for joint in Joint::ALL {
            let i = joint.index();
            self.pulses[i] = if self.attached[i] {
                let ch = &self.arm.calibration.channels[i];
                // Limits were checked to map inside the pulse range; clamp anyway so rounding
                // at a limit can never reach the servo as an out-of-range pulse.
                match ch.pulse_us(joint, angles[i]) {
                    Ok(us) => us,
                    Err(_) => {
                        let sign = if ch.reversed { -1.0 } else { 1.0 };
                        let raw = ch.pulse_at_zero_us + sign * ch.us_per_deg * to_deg(angles[i]);
                        if raw.is_finite() {
                            raw.clamp(ch.min_us, ch.max_us)
                        } else {
                            self.pulses[i]
                        }
                    }
                }
            } else {
                0.0
            };
        }
    }

    fn maybe_send_status(&mut self) {
        if !self.in_binary_session() {
            self.ticks_to_status = 1;
            return;
        }
        self.ticks_to_status = self.ticks_to_status.saturating_sub(1);
        if self.ticks_to_status == 0 {
            self.ticks_to_status = self.options.status_every;
            let status = self.status();
            if self.push_frame(&DeviceMessage::Status(status)) {
                self.events = 0;
            }
        }
    }

    fn status(&self) -> Status {
        let joints = self.motion.position().map(rad_to_cdeg);
        let pulses_us = self.pulses.map(|p| (p + 0.5) as u16);
        Status {
            seq: self.last_seq,
            state: self.state,
            flags: Flags(self.sticky | self.events),
            joints,
            pulses_us,
            rx_errors: self.rx_errors,
        }
    }

    fn info(&self) -> DeviceInfo {
        DeviceInfo {
            protocol: proto::VERSION,
            firmware: FIRMWARE_VERSION,
            chip: self.options.chip,
            geometry: self.config.geometry,
            tick_hz: TICK_HZ as u8,
        }
    }

    // ---- output -----------------------------------------------------------------------------

    fn push_frame(&mut self, m: &DeviceMessage) -> bool {
        let mut buf = [0u8; proto::MAX_FRAME];
        let ok = match proto::encode(m, &mut buf) {
            Ok(n) => self.out.push(&buf[..n]),
            Err(_) => false,
        };
        if !ok {
            self.events |= Flags::TX_OVERFLOW;
        }
        ok
    }

    fn push_line(&mut self, line: &[u8]) {
        if line.len() + EOL.len() > self.out.free() {
            self.events |= Flags::TX_OVERFLOW;
            return;
        }
        self.out.push(line);
        self.out.push(EOL);
    }

    fn reply_ok(&mut self) {
        self.push_line(b"ok");
    }

    fn reply_error(&mut self, args: core::fmt::Arguments<'_>) {
        let mut l = Line::<LINE>::new();
        let _ = l.write_str("error: ");
        let _ = l.write_fmt(args);
        self.push_line(l.as_bytes());
    }

    // ---- input ------------------------------------------------------------------------------

    fn on_decode_error(&mut self, e: DecodeError) {
        self.rx_errors = self.rx_errors.wrapping_add(1);
        self.events |= Flags::RX_ERROR;
        if e.is_text() || e == DecodeError::FrameTimeout {
            // A person may be typing: tell them, unless the page holds the port.
            if !self.in_binary_session() {
                self.reply_error(format_args!("{e}"));
            }
        } else if let DecodeError::Version { .. } = e {
            // An intact frame of another version: say who we are, so the host can tell.
            let hello = DeviceMessage::Hello(self.info());
            self.push_frame(&hello);
        }
    }

    fn on_line(&mut self, line: &str) {
        if self.in_binary_session() {
            // See "Sessions" in the module docs.
            self.rx_errors = self.rx_errors.wrapping_add(1);
            self.events |= Flags::RX_ERROR;
            return;
        }
        match text::parse(line) {
            Ok(None) => {}
            Ok(Some(command)) => self.on_text(command),
            Err(e) => {
                self.events |= Flags::REJECTED;
                self.reply_error(format_args!("{e}"));
            }
        }
    }

    fn on_message(&mut self, m: HostMessage) {
        self.frame_since_tick = true;
        if self.last_frame_ms.is_none() {
            self.last_frame_ms = Some(self.now_ms);
        }
        self.sticky &= !Flags::WATCHDOG;
        match m {
            HostMessage::SetJoints {
                duration_ms: None, ..
            } => self.watchdog_armed = true,
            HostMessage::SetJoints { .. }
            | HostMessage::MoveTo { .. }
            | HostMessage::Home { .. }
            | HostMessage::Stop { .. }
            | HostMessage::Detach { .. } => self.watchdog_armed = false,
            _ => {}
        }
        if self.state == State::Holding {
            self.state = if self.motion.is_settled() {
                State::Idle
            } else {
                State::Moving
            };
        }
        let result = match m {
            HostMessage::Hello { .. } => {
                let hello = DeviceMessage::Hello(self.info());
                self.push_frame(&hello);
                return;
            }
            HostMessage::SetJoints {
                joints,
                duration_ms,
                ..
            } => match duration_plan(duration_ms) {
                Ok(plan) => self.move_joints(joints.map(cdeg_to_rad), plan),
                Err(r) => Err(r),
            },
            HostMessage::MoveTo {
                x,
                y,
                z,
                pitch,
                duration_ms,
                ..
            } => {
                let policy = match pitch {
                    Pitch::Auto => PitchPolicy::auto(),
                    Pitch::Fixed(c) => PitchPolicy::Fixed(cdeg_to_rad(c)),
                };
                let target = Target::new(tenth_mm_to_cm(x), tenth_mm_to_cm(y), tenth_mm_to_cm(z))
                    .with_pitch(policy);
                match duration_plan(Some(duration_ms.unwrap_or(0))) {
                    Ok(plan) => self.move_to(target, plan).map_err(|e| ik_reason(&e)),
                    Err(r) => Err(r),
                }
            }
            HostMessage::Home { .. } => self.home(),
            HostMessage::Stop { .. } => {
                self.stop();
                Ok(())
            }
            HostMessage::SetConfig { item, .. } => match self.config.with_item(&item) {
                Ok(next) => self.set_config(next).map_err(|f| f.reason()),
                Err(_) => Err(Reason::InvalidConfig),
            },
            HostMessage::Heartbeat { .. } => Ok(()),
            HostMessage::GetConfig { .. } => {
                for item in self.config.items() {
                    self.push_frame(&DeviceMessage::Config(item));
                }
                Ok(())
            }
            HostMessage::Attach { .. } => {
                self.attach();
                Ok(())
            }
            HostMessage::Detach { .. } => {
                self.detach();
                Ok(())
            }
            HostMessage::FactoryReset { .. } => self
                .set_config(DeviceConfig::paper())
                .map_err(|f| f.reason()),
        };
        let seq = m.seq().unwrap_or(0);
        let sets_target = matches!(
            m,
            HostMessage::SetJoints { .. }
                | HostMessage::MoveTo { .. }
                | HostMessage::Home { .. }
                | HostMessage::Stop { .. }
        );
        match result {
            Ok(()) => {
                if sets_target {
                    self.last_seq = seq;
                }
                self.push_frame(&DeviceMessage::Ack { seq });
            }
            Err(reason) => {
                self.events |= Flags::REJECTED;
                self.push_frame(&DeviceMessage::Nack { seq, reason });
            }
        }
    }

    // ---- commands, shared by binary and text ---------------------------------------------

    /// Whether moves are accepted now.
    fn can_move(&self) -> Result<(), Reason> {
        match self.state {
            State::Starting => Err(Reason::Busy),
            State::Stopped => Err(Reason::Stopped),
            State::Detached => Err(Reason::Detached),
            State::Idle | State::Moving | State::Holding => Ok(()),
        }
    }

    fn start_moving(&mut self, target: [f32; 6], plan: Plan) -> Result<(), Reason> {
        // Finite, in-limit targets and validated plans: `set_target` cannot refuse these, but if
        // it did, nothing moves and the host hears about it.
        self.motion
            .set_target(target, plan)
            .map_err(|_| Reason::InvalidConfig)?;
        if !self.motion.is_settled() {
            self.state = State::Moving;
        } else if self.state == State::Holding {
            self.state = State::Idle;
        }
        Ok(())
    }

    /// Checks every joint against its limit; returns the target clamped exactly into range.
    fn check_limits(&self, target: [f32; 6]) -> Result<[f32; 6], Reason> {
        let mut out = target;
        for joint in Joint::ALL {
            let i = joint.index();
            let limit = self.arm.limits[i];
            if !limit.contains(target[i]) {
                return Err(Reason::JointLimit { joint: i as u8 });
            }
            out[i] = target[i].clamp(limit.min, limit.max);
        }
        Ok(out)
    }

    fn move_joints(&mut self, target: [f32; 6], plan: Plan) -> Result<(), Reason> {
        self.can_move()?;
        let target = self.check_limits(target)?;
        self.start_moving(target, plan)
    }

    /// Solves on the device and moves; the error keeps the IK detail for text replies.
    fn move_to(&mut self, target: Target, plan: Plan) -> Result<(), MoveToError> {
        self.can_move().map_err(MoveToError::Reason)?;
        let current = self.motion.target();
        let solution = self
            .solver
            .solve_near(target, &joints4(&current))
            .map_err(MoveToError::Ik)?;
        let j = solution.joints.to_array();
        let next = [j[0], j[1], j[2], j[3], current[4], current[5]];
        let next = self.check_limits(next).map_err(MoveToError::Reason)?;
        self.start_moving(next, plan).map_err(MoveToError::Reason)
    }

    fn home(&mut self) -> Result<(), Reason> {
        match self.state {
            State::Detached => {
                self.begin_attach(true);
                Ok(())
            }
            State::Starting => Ok(()),
            _ => {
                self.state = State::Idle;
                self.start_moving(self.config.home(), Plan::together())
            }
        }
    }

    fn stop(&mut self) {
        self.motion.hold();
        self.home_after_attach = false;
        if self.state != State::Detached {
            self.state = State::Stopped;
        }
    }

    fn attach(&mut self) {
        match self.state {
            State::Detached => self.begin_attach(false),
            State::Stopped | State::Holding => {
                self.state = if self.attach_due_ms.is_some() {
                    State::Starting
                } else {
                    State::Idle
                };
            }
            _ => {}
        }
    }

    /// Soft start from the last commanded pose (or the park pose at power-up).
    fn begin_attach(&mut self, then_home: bool) {
        self.motion.hold();
        self.attached = [false; 6];
        self.attach_next = 0;
        self.attach_due_ms = Some(self.now_ms);
        self.home_after_attach = then_home;
        self.state = State::Starting;
    }

    fn detach(&mut self) {
        self.motion.hold();
        self.attached = [false; 6];
        self.attach_due_ms = None;
        self.state = State::Detached;
        self.pulses = [0.0; 6];
    }

    fn set_config(&mut self, next: DeviceConfig) -> Result<(), ConfigFailure> {
        next.validate().map_err(ConfigFailure::Invalid)?;
        if storage::store_config(&mut self.storage, &next).is_err() {
            self.sticky |= Flags::STORAGE_ERROR;
            return Err(ConfigFailure::Storage);
        }
        self.sticky &= !(Flags::STORAGE_ERROR | Flags::CONFIG_DEFAULTS);
        self.config = next;
        self.arm = next.to_arm();
        self.solver = Solver::new(&self.arm);
        let _ = self.motion.set_limits(motion_limits(&next));
        // Bring a target outside the new limits back inside them.
        let target = self.motion.target();
        let mut clamped = target;
        for (i, a) in clamped.iter_mut().enumerate() {
            let l = self.arm.limits[i];
            *a = a.clamp(l.min, l.max);
        }
        if clamped != target {
            match self.state {
                State::Detached => {
                    let _ = self.motion.reset(clamped);
                }
                _ => {
                    let _ = self.motion.set_target(clamped, Plan::together());
                    if matches!(self.state, State::Idle | State::Holding) {
                        self.state = State::Moving;
                    }
                }
            }
        }
        Ok(())
    }

    // ---- text -------------------------------------------------------------------------------

    fn on_text(&mut self, command: Command) {
        // A person is typing: the binary session, and with it the watchdog, is over.
        self.watchdog_armed = false;
        match command {
            Command::MoveTo {
                x,
                y,
                z,
                pitch,
                speed,
            } => {
                let here = self.arm.tip(&joints4(&self.motion.target()));
                let policy = pitch.map_or(PitchPolicy::auto(), PitchPolicy::fixed_degrees);
                let target = Target::new(
                    x.unwrap_or(here[0]),
                    y.unwrap_or(here[1]),
                    z.unwrap_or(here[2]),
                )
                .with_pitch(policy);
                let plan = speed_plan(Plan::together(), speed);
                match self.move_to(target, plan) {
                    Ok(()) => self.reply_ok(),
                    Err(MoveToError::Reason(r)) => self.text_reason(r),
                    Err(MoveToError::Ik(e)) => {
                        self.events |= Flags::REJECTED;
                        self.reply_error(format_args!("{e:#}"));
                    }
                }
            }
            Command::MoveJoints {
                joints,
                duration_ms,
                speed,
            } => {
                let current = self.motion.target();
                let mut target = current;
                for (i, j) in joints.iter().enumerate() {
                    if let Some(d) = j {
                        target[i] = deg(*d);
                    }
                }
                // The text parser bounds T and F; `duration_plan` checks T again for any caller.
                let result = duration_plan(Some(duration_ms.unwrap_or(0)))
                    .and_then(|plan| self.move_joints(target, speed_plan(plan, speed)));
                self.text_result(result);
            }
            Command::Home => {
                let result = self.home();
                self.text_result(result);
            }
            Command::Stop => {
                self.stop();
                self.reply_ok();
            }
            Command::EmergencyStop => {
                self.detach();
                self.reply_ok();
            }
            Command::Attach => {
                self.attach();
                self.reply_ok();
            }
            Command::Detach => {
                self.detach();
                self.reply_ok();
            }
            Command::Report => {
                self.report_position();
                self.reply_ok();
            }
            Command::Info => {
                let mut l = Line::<LINE>::new();
                let v = FIRMWARE_VERSION;
                let _ = write!(
                    l,
                    "FIRMWARE_NAME:reachlab FIRMWARE_VERSION:{}.{}.{} PROTOCOL_VERSION:{} CHIP:{} TICK_HZ:{}",
                    v[0],
                    v[1],
                    v[2],
                    proto::VERSION,
                    self.options.chip.name(),
                    TICK_HZ
                );
                self.push_line(l.as_bytes());
                self.reply_ok();
            }
            Command::ReportConfig => {
                self.report_config();
                self.reply_ok();
            }
            Command::FactoryReset => {
                let result = self
                    .set_config(DeviceConfig::paper())
                    .map_err(|f| f.reason());
                self.text_config_result(result.map_err(|r| (r, None)));
            }
            Command::SetJoint { joint, settings } => {
                let Some(current) = self.config.joints.get(usize::from(joint)).copied() else {
                    self.reply_error(format_args!("joint {joint} does not exist"));
                    return;
                };
                let item = ConfigItem::Joint {
                    joint,
                    config: settings.apply(current),
                };
                self.text_set_item(item);
            }
            Command::SetWatchdog { timeout_ms, detach } => {
                let w = self.config.watchdog;
                let item = ConfigItem::Watchdog(WatchdogConfig {
                    timeout_ms: timeout_ms.unwrap_or(w.timeout_ms),
                    action: match detach {
                        Some(true) => WatchdogAction::Detach,
                        Some(false) => WatchdogAction::Hold,
                        None => w.action,
                    },
                });
                self.text_set_item(item);
            }
            Command::Help => {
                for line in text::HELP {
                    self.push_line(line.as_bytes());
                }
                self.reply_ok();
            }
        }
    }

    fn text_set_item(&mut self, item: ConfigItem) {
        let result = match self.config.with_item(&item) {
            Ok(next) => self.set_config(next).map_err(|f| match f {
                ConfigFailure::Invalid(e) => (Reason::InvalidConfig, Some(e)),
                ConfigFailure::Storage => (Reason::StorageFailed, None),
            }),
            Err(e) => Err((Reason::InvalidConfig, Some(e))),
        };
        self.text_config_result(result);
    }

    fn text_config_result(&mut self, result: Result<(), (Reason, Option<proto::ConfigError>)>) {
        match result {
            Ok(()) => self.reply_ok(),
            Err((_, Some(e))) => {
                self.events |= Flags::REJECTED;
                self.reply_error(format_args!("{e:#}"));
            }
            Err((r, None)) => self.text_reason(r),
        }
    }

    fn text_result(&mut self, result: Result<(), Reason>) {
        match result {
            Ok(()) => self.reply_ok(),
            Err(r) => self.text_reason(r),
        }
    }

    fn text_reason(&mut self, r: Reason) {
        self.events |= Flags::REJECTED;
        if let Reason::JointLimit { joint } = r
            && let Some(c) = self.config.joints.get(usize::from(joint))
        {
            let (lo, hi) = (c.min_cdeg, c.max_cdeg);
            self.reply_error(format_args!(
                "{r} ({} to {} deg)",
                Centi(lo.into()),
                Centi(hi.into())
            ));
        } else {
            self.reply_error(format_args!("{r}"));
        }
    }

    fn report_position(&mut self) {
        let q = self.motion.position();
        let tip = self.arm.tip(&joints4(&q));
        let pitch = to_deg(self.arm.tool_pitch(&joints4(&q)));
        let d = q.map(to_deg);
        let mut l = Line::<LINE>::new();
        let _ = write!(
            l,
            "X:{} Y:{} Z:{} P:{} B:{} S:{} E:{} W:{} R:{} G:{} state:{}",
            Num(tip[0]),
            Num(tip[1]),
            Num(tip[2]),
            Num(pitch),
            Num(d[0]),
            Num(d[1]),
            Num(d[2]),
            Num(d[3]),
            Num(d[4]),
            Num(d[5]),
            self.state.name()
        );
        self.push_line(l.as_bytes());
        let p = self.pulses.map(|p| (p + 0.5) as u16);
        let mut l = Line::<LINE>::new();
        let _ = write!(
            l,
            "pulses_us:{} {} {} {} {} {} flags:{:#04x} rx_errors:{}",
            p[0],
            p[1],
            p[2],
            p[3],
            p[4],
            p[5],
            self.sticky | self.events,
            self.rx_errors
        );
        self.push_line(l.as_bytes());
    }

    fn report_config(&mut self) {
        let joints = self.config.joints;
        for (i, c) in joints.iter().enumerate() {
            let mut l = Line::<LINE>::new();
            let _ = write!(
                l,
                "M250 J{i} L{} U{} H{} P{} Z{} K{} D{} A{} B{} V{} ; {}",
                Centi(c.min_cdeg.into()),
                Centi(c.max_cdeg.into()),
                Centi(c.home_cdeg.into()),
                Centi(c.park_cdeg.into()),
                c.pulse_at_zero_us,
                Milli(c.us_per_deg_milli),
                u8::from(c.reversed),
                c.min_us,
                c.max_us,
                c.max_speed_dps,
                Joint::ALL[i].name()
            );
            self.push_line(l.as_bytes());
        }
        let w = self.config.watchdog;
        let mut l = Line::<LINE>::new();
        let _ = write!(
            l,
            "M251 T{} D{} ; watchdog",
            w.timeout_ms,
            u8::from(w.action == WatchdogAction::Detach)
        );
        self.push_line(l.as_bytes());
        let g = self.config.geometry;
        let mut l = Line::<LINE>::new();
        let _ = write!(
            l,
            "; geometry d0:{} L1:{} L2:{} L3:{} cm",
            Centi(g.base_height.into()),
            Centi(g.l1.into()),
            Centi(g.l2.into()),
            Centi(g.l3.into())
        );
        self.push_line(l.as_bytes());
    }
}

impl ConfigFailure {
    fn reason(&self) -> Reason {
        match self {
            Self::Invalid(_) => Reason::InvalidConfig,
            Self::Storage => Reason::StorageFailed,
        }
    }
}

enum MoveToError {
    Reason(Reason),
    Ik(IkError),
}

fn ik_reason(e: &MoveToError) -> Reason {
    match e {
        MoveToError::Reason(r) => *r,
        MoveToError::Ik(e) => match *e {
            IkError::OutOfReach { .. } => Reason::OutOfReach,
            IkError::TooClose { .. } => Reason::TooClose,
            IkError::PitchInfeasible { .. } => Reason::PitchInfeasible,
            IkError::JointLimit { joint, .. } => Reason::Unsolvable {
                joint: joint.index() as u8,
            },
            // Integer wire coordinates are always finite; anything else is unsolvable.
            _ => Reason::OutOfReach,
        },
    }
}

/// The plan for a move: `None` streams (chase), `Some(ms)` moves all joints together taking at
/// least that long; longer than [`MAX_DURATION_MS`] is refused.
fn duration_plan(duration_ms: Option<u16>) -> Result<Plan, Reason> {
    match duration_ms {
        None => Ok(Plan::chase()),
        Some(ms) if ms > MAX_DURATION_MS => Err(Reason::DurationTooLong),
        Some(ms) => Ok(Plan::together().with_min_duration(f32::from(ms) / 1000.0)),
    }
}

fn speed_plan(plan: Plan, speed_dps: Option<f32>) -> Plan {
    match speed_dps {
        Some(s) => plan.with_speed_cap(deg(s)),
        None => plan,
    }
}

/// Centi-units shown as a decimal ("-90.00").
struct Centi(i32);

impl core::fmt::Display for Centi {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let v = self.0;
        let sign = if v < 0 { "-" } else { "" };
        write!(f, "{sign}{}.{:02}", v.abs() / 100, v.abs() % 100)
    }
}

/// A value to two decimals, with no "-0.00" for a value that rounds to zero.
struct Num(f32);

impl core::fmt::Display for Num {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let v = if self.0.abs() < 0.005 { 0.0 } else { self.0 };
        write!(f, "{v:.2}")
    }
}

/// Milli-units shown as a decimal ("11.111").
struct Milli(u16);

impl core::fmt::Display for Milli {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{}.{:03}", self.0 / 1000, self.0 % 1000)
    }
}

#[cfg(test)]
mod tests;
