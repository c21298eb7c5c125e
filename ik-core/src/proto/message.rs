//! The binary messages: what the page (host) sends and what the arm (device) answers.
//!
//! Every number on the wire is an integer in a fixed unit, so nothing that arrives can be NaN or
//! infinite, and the varint encoding keeps typical values short:
//!
//! | quantity | type | unit | why |
//! |---|---|---|---|
//! | joint angle | `i16` | centidegree (0.01°) | 10× finer than one LEDC step (1.22 µs ≈ 0.11° on a 11.1 µs/° servo); ±327.67° covers every joint; 1–3 bytes as a varint against f32's fixed 4 |
//! | position | `i16` | 0.1 mm (cm × 100) | ±3.27 m, the arm reaches 0.5 m |
//! | length | `u16` | 0.1 mm | 0–6.5 m |
//! | pulse width | `u16` | µs | a servo takes 500–2500 µs; one LEDC step is 1.22 µs |
//! | duration | `u16` | ms | up to 60 s ([`super::config::MAX_DURATION_MS`]; longer is refused) |
//!
//! Enum variants are numbered in declaration order (postcard writes the index as a varint), so new
//! variants go at the end and existing ones never move: the pinned-byte tests in `proto::tests`
//! fail on any change to the layout.

use serde::{Deserialize, Serialize};

use crate::program::stored::{ProgramInfo, ProgramName, StoredLimits, StoredWaypoint};

/// A command's sequence number, chosen by the host; wraps at 65535. Acks and nacks echo it.
pub type Seq = u16;

/// Six joint angles in centidegrees (0.01°), base first, in [`crate::Joint::ALL`] order.
pub type WireJoints = [i16; 6];

/// Host → device.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum HostMessage {
    /// Opens a session: the device answers with [`DeviceMessage::Hello`] and starts streaming
    /// [`DeviceMessage::Status`].
    Hello {
        /// The protocol version the host speaks ([`super::VERSION`]).
        version: u8,
    },
    /// Moves all six joints to these angles.
    SetJoints {
        /// Sequence number to acknowledge.
        seq: Seq,
        /// Target angles (centidegrees), base first; each must lie within its joint limit.
        joints: WireJoints,
        /// `None`: stream mode, each joint chases its target at its own speed limit (for targets
        /// sent every tick). `Some(ms)`: a synchronised move, all joints arriving together, taking
        /// at least this long.
        duration_ms: Option<u16>,
    },
    /// Moves the tool tip to a position, solved on the device with [`crate::Solver`]; wrist roll
    /// and gripper keep their targets. Always a synchronised move.
    MoveTo {
        /// Sequence number to acknowledge.
        seq: Seq,
        /// x (0.1 mm): forward from the base.
        x: i16,
        /// y (0.1 mm): to the left of the base.
        y: i16,
        /// z (0.1 mm): up from the table.
        z: i16,
        /// Tool pitch: fixed, or chosen by the solver.
        pitch: Pitch,
        /// The move takes at least this long (ms); `None` for as fast as the speed limits allow.
        duration_ms: Option<u16>,
    },
    /// Moves to the home pose (synchronised); from detached, soft-starts first.
    Home {
        /// Sequence number to acknowledge.
        seq: Seq,
    },
    /// Stops where the arm is and holds; later moves are refused until `Home` or `Attach`.
    Stop {
        /// Sequence number to acknowledge.
        seq: Seq,
    },
    /// Changes one part of the configuration, applied at once. It reaches the device's flash only
    /// with [`HostMessage::StoreConfig`]; until then a power cycle loses it (the status carries
    /// [`Flags::UNSTORED`]).
    SetConfig {
        /// Sequence number to acknowledge.
        seq: Seq,
        /// The part to change.
        item: ConfigItem,
    },
    /// Keeps the watchdog fed while the host has nothing to move.
    Heartbeat {
        /// Sequence number to acknowledge.
        seq: Seq,
    },
    /// Asks for the whole configuration: one [`DeviceMessage::Config`] per item, then an ack.
    GetConfig {
        /// Sequence number to acknowledge.
        seq: Seq,
    },
    /// Powers the servo outputs (soft start at the last commanded pose) or leaves the stopped
    /// state.
    Attach {
        /// Sequence number to acknowledge.
        seq: Seq,
    },
    /// Turns every servo output off (no pulses: the servos go limp).
    Detach {
        /// Sequence number to acknowledge.
        seq: Seq,
    },
    /// Applies the factory configuration; like [`HostMessage::SetConfig`], not stored until
    /// [`HostMessage::StoreConfig`].
    FactoryReset {
        /// Sequence number to acknowledge.
        seq: Seq,
    },
    /// Writes the configuration in force to the device's flash, so it survives a power cycle.
    /// Acked once the record is written and read back; nacked with [`Reason::StorageFailed`]
    /// (the flash keeps what it had).
    StoreConfig {
        /// Sequence number to acknowledge.
        seq: Seq,
    },
    /// Puts the stored configuration back in force, dropping changes not stored (the factory
    /// configuration when nothing usable is stored).
    LoadConfig {
        /// Sequence number to acknowledge.
        seq: Seq,
    },
    /// Begins uploading a program of `count` waypoints (1 to
    /// [`PROGRAM_CAPACITY`](crate::program::stored::PROGRAM_CAPACITY)); an upload already under
    /// way is dropped. The stored program is untouched until [`HostMessage::StoreProgram`].
    BeginProgram {
        /// Sequence number to acknowledge.
        seq: Seq,
        /// How many waypoints follow.
        count: u8,
        /// The program's name.
        name: ProgramName,
        /// The limits its moves keep to.
        limits: StoredLimits,
    },
    /// One waypoint of the upload, in order from 0 (a frame each: every frame carries one).
    ProgramWaypoint {
        /// Sequence number to acknowledge.
        seq: Seq,
        /// Its place, from 0; anything but the next one is refused
        /// ([`Reason::UploadOutOfOrder`] says which is expected).
        index: u8,
        /// The waypoint.
        waypoint: StoredWaypoint,
    },
    /// Checks the upload (every waypoint there, `crc` equal to
    /// [`StoredProgram::crc`](crate::program::stored::StoredProgram::crc) of what arrived, and
    /// planned on the device's arm from home), then writes it to the flash, replacing the stored
    /// program; acked once written and read back (with a [`DeviceMessage::Program`] before the
    /// ack). Any refusal leaves the stored program as it was.
    StoreProgram {
        /// Sequence number to acknowledge.
        seq: Seq,
        /// The program's CRC.
        crc: u32,
    },
    /// Runs the stored program from the pose the arm is in (idle): a slow safe start to its first
    /// waypoint, then its moves. [`HostMessage::Stop`] ends it at once.
    RunProgram {
        /// Sequence number to acknowledge.
        seq: Seq,
    },
    /// Asks what program is stored: a [`DeviceMessage::Program`], then an ack.
    GetProgram {
        /// Sequence number to acknowledge.
        seq: Seq,
    },
}

impl HostMessage {
    /// The sequence number, for every message that has one.
    #[must_use]
    pub const fn seq(&self) -> Option<Seq> {
        match *self {
            Self::Hello { .. } => None,
            Self::SetJoints { seq, .. }
            | Self::MoveTo { seq, .. }
            | Self::Home { seq }
            | Self::Stop { seq }
            | Self::SetConfig { seq, .. }
            | Self::Heartbeat { seq }
            | Self::GetConfig { seq }
            | Self::Attach { seq }
            | Self::Detach { seq }
            | Self::FactoryReset { seq }
            | Self::StoreConfig { seq }
            | Self::LoadConfig { seq }
            | Self::BeginProgram { seq, .. }
            | Self::ProgramWaypoint { seq, .. }
            | Self::StoreProgram { seq, .. }
            | Self::RunProgram { seq }
            | Self::GetProgram { seq } => Some(seq),
        }
    }
}

/// The tool pitch of a [`HostMessage::MoveTo`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Pitch {
    /// The reaching pitch nearest straight down ([`crate::PitchPolicy::auto`]).
    Auto,
    /// Exactly this pitch (centidegrees): −9000 points straight down.
    Fixed(i16),
}

/// Device → host.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum DeviceMessage {
    /// Who the device is; sent in answer to [`HostMessage::Hello`] and to a frame of another
    /// protocol version.
    Hello(DeviceInfo),
    /// A command was accepted (and, for moves, became the new target).
    Ack {
        /// The command's sequence number.
        seq: Seq,
    },
    /// A command was refused; nothing changed.
    Nack {
        /// The command's sequence number.
        seq: Seq,
        /// Why.
        reason: Reason,
    },
    /// The arm's state, streamed every tick (or every few, see the firmware) once a host has
    /// spoken binary.
    Status(Status),
    /// One configuration item, in answer to [`HostMessage::GetConfig`].
    Config(ConfigItem),
    /// The stored program, in answer to [`HostMessage::GetProgram`] and
    /// [`HostMessage::StoreProgram`].
    Program(ProgramInfo),
}

/// What a device says about itself.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct DeviceInfo {
    /// The protocol version it speaks ([`super::VERSION`]).
    pub protocol: u8,
    /// Firmware version, major, minor, patch.
    pub firmware: [u8; 3],
    /// The hardware (or stand-in) it runs on.
    pub chip: Chip,
    /// The arm's lengths, as configured.
    pub geometry: Geometry,
    /// Control and status rate (Hz), 50.
    pub tick_hz: u8,
    /// Which build of the firmware this is: two builds of one version tell apart by it.
    pub build: Build,
}

/// A firmware build: the first 32 bits of the git commit it was built from, and whether the
/// working tree had changes then. `Build::UNKNOWN` (commit 0, clean) when it was built without
/// git. Shown as `3b68752a`, `3b68752a-dirty` or `unknown`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Build {
    /// The commit's first eight hex digits, as a number (0: unknown).
    pub commit: u32,
    /// The tree had uncommitted changes.
    pub dirty: bool,
}

impl Build {
    /// Built without git.
    pub const UNKNOWN: Self = Self {
        commit: 0,
        dirty: false,
    };

    /// Reads `3b68752a`, `3b68752a-dirty` (eight hex digits, any case) or `unknown`; `None` for
    /// anything else. A `const fn`, so a build script's text can become a constant.
    #[must_use]
    pub const fn parse(text: &str) -> Option<Self> {
        let b = text.as_bytes();
        if b.len() == 7 && matches!(b, b"unknown") {
            return Some(Self::UNKNOWN);
        }
        let dirty = match b.len() {
            8 => false,
            14 if matches!(
                b,
                [_, _, _, _, _, _, _, _, b'-', b'd', b'i', b'r', b't', b'y']
            ) =>
            {
                true
            }
            _ => return None,
        };
        let mut commit = 0u32;
        let mut i = 0;
        while i < 8 {
            let digit = match b[i] {
                c @ b'0'..=b'9' => c - b'0',
                c @ b'a'..=b'f' => c - b'a' + 10,
                c @ b'A'..=b'F' => c - b'A' + 10,
                _ => return None,
            };
            commit = commit << 4 | digit as u32;
            i += 1;
        }
        Some(Self { commit, dirty })
    }
}

impl core::fmt::Display for Build {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        if *self == Self::UNKNOWN {
            return f.write_str("unknown");
        }
        write!(f, "{:08x}", self.commit)?;
        if self.dirty {
            f.write_str("-dirty")?;
        }
        Ok(())
    }
}

/// What the firmware runs on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Chip {
    /// ESP32-C3 (RISC-V), USB-Serial-JTAG or UART0.
    Esp32c3,
    /// Classic ESP32 (Xtensa), UART0 through the board's USB bridge.
    Esp32,
    /// `firmware-sim` on a host pseudo-terminal.
    Simulator,
    /// The firmware library compiled into the page.
    Virtual,
}

impl Chip {
    /// Lower-case name: `esp32c3`, `esp32`, `simulator`, `virtual`.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Esp32c3 => "esp32c3",
            Self::Esp32 => "esp32",
            Self::Simulator => "simulator",
            Self::Virtual => "virtual",
        }
    }
}

/// The arm's state and outputs, as of the last tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Status {
    /// Sequence number of the last accepted command that set the target the joints are
    /// heading for (set-joints, move-to, home, stop): a host matches pulses to targets by it.
    pub seq: Seq,
    /// What the controller is doing.
    pub state: State,
    /// Error and event bits, see [`Flags`].
    pub flags: Flags,
    /// Commanded joint angles this tick, after slew limiting (centidegrees), base first.
    pub joints: WireJoints,
    /// Pulse width on each servo output (µs); 0 where the output is off.
    pub pulses_us: [u16; 6],
    /// Frames and lines dropped as corrupt since power-up (wraps).
    pub rx_errors: u16,
}

/// The controller's state.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum State {
    /// Soft start: attaching the servos one at a time, then moving slowly to home. Moves are
    /// refused ([`Reason::Busy`]).
    Starting,
    /// At the target, holding.
    Idle,
    /// On the way to the target.
    Moving,
    /// Stopped by a command; holding; moves refused until `Home` or `Attach`.
    Stopped,
    /// The watchdog found the host silent and holds the pose; the next valid command resumes.
    Holding,
    /// Outputs off; moves refused until `Attach` or `Home`.
    Detached,
}

impl State {
    /// Lower-case name: `starting`, `idle`, …
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Starting => "starting",
            Self::Idle => "idle",
            Self::Moving => "moving",
            Self::Stopped => "stopped",
            Self::Holding => "holding",
            Self::Detached => "detached",
        }
    }
}

/// Error and event bits of a [`Status`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Flags(pub u8);

impl Flags {
    /// No stored configuration was usable at power-up; factory defaults are in use.
    pub const CONFIG_DEFAULTS: u8 = 1 << 0;
    /// Storing the configuration failed.
    pub const STORAGE_ERROR: u8 = 1 << 1;
    /// The watchdog tripped; cleared by the next valid command.
    pub const WATCHDOG: u8 = 1 << 2;
    /// A corrupt frame or line was dropped since the previous status.
    pub const RX_ERROR: u8 = 1 << 3;
    /// A command was refused since the previous status.
    pub const REJECTED: u8 = 1 << 4;
    /// The output queue overflowed and replies were dropped since the previous status.
    pub const TX_OVERFLOW: u8 = 1 << 5;
    /// The configuration in force differs from the stored one (set-config since the last store or
    /// load): a power cycle would lose it.
    pub const UNSTORED: u8 = 1 << 6;
    /// A stored program is running ([`HostMessage::RunProgram`], `M804` or the BOOT button); the
    /// state reads [`State::Moving`] meanwhile.
    pub const PROGRAM: u8 = 1 << 7;

    /// Whether every bit of `mask` is set.
    #[must_use]
    pub const fn contains(self, mask: u8) -> bool {
        self.0 & mask == mask
    }
}

/// Why a command was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum Reason {
    /// A joint target lies outside that joint's limits.
    JointLimit {
        /// Channel index, 0 (base) to 5 (gripper).
        joint: u8,
    },
    /// The position is beyond the arm's reach.
    OutOfReach,
    /// The position is too close to the shoulder for the folded arm.
    TooClose,
    /// The position is reachable, but not at the requested fixed pitch.
    PitchInfeasible,
    /// Every solution for the position needs this joint beyond its limits.
    Unsolvable {
        /// Channel index, 0 (base) to 5 (gripper).
        joint: u8,
    },
    /// Soft start is still running.
    Busy,
    /// Stopped; send `Home` or `Attach` first.
    Stopped,
    /// Outputs are off; send `Attach` or `Home` first.
    Detached,
    /// The configuration item is not usable (see the text command `M250` for the checks).
    InvalidConfig,
    /// The configuration could not be stored; nothing changed.
    StorageFailed,
    /// The move's duration is longer than [`super::config::MAX_DURATION_MS`].
    DurationTooLong,
    /// A stored program is running: moves, configuration and uploads wait until it ends or is
    /// stopped.
    ProgramRunning,
    /// No program is stored.
    NoProgram,
    /// More waypoints than a stored program holds.
    ProgramTooLong,
    /// The program's values are not usable: no waypoints, a zero limit, a dwell too long.
    InvalidProgram,
    /// A waypoint or store without an upload begun.
    UploadNotBegun,
    /// A waypoint out of order.
    UploadOutOfOrder {
        /// The index the device expects next (the count when all have arrived).
        expected: u8,
    },
    /// A store before every waypoint arrived.
    UploadIncomplete {
        /// How many have arrived.
        received: u8,
    },
    /// The CRC sent with the store is not that of the waypoints received.
    ProgramCrc,
    /// The device's planner cannot run the program on its arm.
    ProgramInfeasible {
        /// The first waypoint (from 0) it cannot reach or move to.
        waypoint: u8,
    },
    /// The program could not be written to the flash; the stored one is unchanged.
    ProgramNotStored,
    /// The arm is moving; a program starts from rest.
    Moving,
}

impl Reason {
    /// A short, stable name (`"joint_limit"`, …).
    #[must_use]
    pub const fn code(self) -> &'static str {
        match self {
            Self::JointLimit { .. } => "joint_limit",
            Self::OutOfReach => "out_of_reach",
            Self::TooClose => "too_close",
            Self::PitchInfeasible => "pitch_infeasible",
            Self::Unsolvable { .. } => "unsolvable",
            Self::Busy => "busy",
            Self::Stopped => "stopped",
            Self::Detached => "detached",
            Self::InvalidConfig => "invalid_config",
            Self::StorageFailed => "storage_failed",
            Self::DurationTooLong => "duration_too_long",
            Self::ProgramRunning => "program_running",
            Self::NoProgram => "no_program",
            Self::ProgramTooLong => "program_too_long",
            Self::InvalidProgram => "invalid_program",
            Self::UploadNotBegun => "upload_not_begun",
            Self::UploadOutOfOrder { .. } => "upload_out_of_order",
            Self::UploadIncomplete { .. } => "upload_incomplete",
            Self::ProgramCrc => "program_crc",
            Self::ProgramInfeasible { .. } => "program_infeasible",
            Self::ProgramNotStored => "program_not_stored",
            Self::Moving => "moving",
        }
    }
}

impl core::fmt::Display for Reason {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let joint_name = |j: u8| {
            crate::Joint::ALL
                .get(usize::from(j))
                .map_or("unknown joint", |joint| joint.name())
        };
        match *self {
            Self::JointLimit { joint } => {
                write!(f, "{} target is outside its limits", joint_name(joint))
            }
            Self::OutOfReach => f.write_str("target is beyond the arm's reach"),
            Self::TooClose => f.write_str("target is too close to the shoulder"),
            Self::PitchInfeasible => f.write_str("target cannot be reached at that pitch"),
            Self::Unsolvable { joint } => write!(
                f,
                "every solution needs the {} beyond its limits",
                joint_name(joint)
            ),
            Self::Busy => f.write_str("soft start is running; wait for idle"),
            Self::Stopped => f.write_str("stopped; send home (G28) or attach (M17) first"),
            Self::Detached => f.write_str("servos are detached; send attach (M17) or home (G28)"),
            Self::InvalidConfig => f.write_str("configuration is not usable"),
            Self::StorageFailed => f.write_str("configuration could not be stored"),
            Self::DurationTooLong => write!(
                f,
                "move duration is longer than {} ms",
                super::config::MAX_DURATION_MS
            ),
            Self::ProgramRunning => {
                f.write_str("a program is running; stop it (M0) or wait for it to end")
            }
            Self::NoProgram => f.write_str("no program is stored; upload one (M800, M801, M802)"),
            Self::ProgramTooLong => write!(
                f,
                "a stored program holds at most {} waypoints; split the program",
                crate::program::stored::PROGRAM_CAPACITY
            ),
            Self::InvalidProgram => f.write_str(
                "the program is not usable (no waypoints, a zero limit or a dwell over an hour)",
            ),
            Self::UploadNotBegun => f.write_str("no program upload is under way; begin with M800"),
            Self::UploadOutOfOrder { expected } => {
                write!(f, "waypoint out of order; send waypoint {expected} next")
            }
            Self::UploadIncomplete { received } => write!(
                f,
                "only {received} waypoints have arrived; send the rest before storing"
            ),
            Self::ProgramCrc => f.write_str(
                "the program's CRC does not match the waypoints received; upload it again",
            ),
            Self::ProgramInfeasible { waypoint } => write!(
                f,
                "the arm cannot run waypoint {waypoint} of the program (count from 0); check it with reachlab program"
            ),
            Self::ProgramNotStored => {
                f.write_str("the program could not be stored; the stored one is unchanged")
            }
            Self::Moving => f.write_str("the arm is moving; wait for idle or stop it (M0)"),
        }
    }
}

/// One part of the configuration.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ConfigItem {
    /// One joint's limits, poses, servo calibration and speed.
    Joint {
        /// Channel index, 0 (base) to 5 (gripper).
        joint: u8,
        /// Its settings.
        config: JointConfig,
    },
    /// The arm's lengths.
    Geometry(Geometry),
    /// What happens when a streaming host goes silent.
    Watchdog(WatchdogConfig),
    /// The arm's gravity sag, compensated where joints become pulses. Appended after
    /// `Watchdog`: the earlier items' tags never moved. A device from before it answers
    /// `SetConfig` of it with a decode error and never reports it (its arm is then rigid).
    Sag(SagConfig),
}

/// One joint's settings, in wire units.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct JointConfig {
    /// Lowest allowed angle (centidegrees).
    pub min_cdeg: i16,
    /// Highest allowed angle (centidegrees).
    pub max_cdeg: i16,
    /// Home angle (centidegrees).
    pub home_cdeg: i16,
    /// Where the joint is assumed to be at power-up (centidegrees): soft start attaches at this
    /// angle, then moves slowly to home. Leave the arm in this pose when switching off.
    pub park_cdeg: i16,
    /// Pulse width at which the joint reads 0° (µs); may lie outside the servo's range.
    pub pulse_at_zero_us: i16,
    /// Pulse change per degree (thousandths of a µs per degree): 11111 for a 180°, 2000 µs servo.
    pub us_per_deg_milli: u16,
    /// The servo turns the joint negative for a wider pulse.
    pub reversed: bool,
    /// Narrowest pulse the servo takes (µs).
    pub min_us: u16,
    /// Widest pulse the servo takes (µs).
    pub max_us: u16,
    /// Speed limit (°/s).
    pub max_speed_dps: u16,
}

/// The arm's lengths (0.1 mm).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Geometry {
    /// Shoulder axis above the table, d0.
    pub base_height: u16,
    /// Upper arm, L1.
    pub l1: u16,
    /// Forearm, L2.
    pub l2: u16,
    /// Hand, wrist axis to tool tip, L3.
    pub l3: u16,
}

/// The arm's gravity sag in wire units (`ik_core::arm::Sag`): all compliances 0 is a rigid arm.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct SagConfig {
    /// Compliance of the shoulder, elbow and wrist pitch (0.01° per N·m).
    pub compliance_cdeg_per_nm: [i16; 3],
    /// The masses (g): upper arm, forearm, hand, elbow servo, wrist servo, payload.
    pub masses_g: [u16; 6],
}

/// What the device does when a streaming host goes silent.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct WatchdogConfig {
    /// Silence that trips it (ms); 0 turns the watchdog off.
    pub timeout_ms: u16,
    /// Hold the pose or turn the outputs off.
    pub action: WatchdogAction,
}

/// The watchdog's action.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum WatchdogAction {
    /// Stop and hold the current pose (the default: a held arm does not fall).
    Hold,
    /// Turn every output off (the servos go limp).
    Detach,
}
