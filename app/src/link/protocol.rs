//! The host side of the wire protocol as plain data: no DOM, no timers, so it is tested on the
//! host against the firmware's own [`firmware::Controller`].
//!
//! [`LinkCore`] is fed the bytes that arrive ([`LinkCore::receive`]) and asked, once per 50 Hz
//! tick, what to send ([`LinkCore::poll`]). It opens with a hello, then sends a set-joints frame
//! whenever the wanted joints change (a stream: no duration, each joint chases its target), and a
//! heartbeat when nothing changed for [`HEARTBEAT_MS`], so the device's 500 ms watchdog stays fed.
//! It matches acks and nacks to sequence numbers, measures their round trip, counts frames that
//! got no answer within [`DROP_AFTER_MS`] as dropped, and keeps the device's hello and last
//! status. Given a configuration to keep the device at ([`LinkCore::set_config`]; the page does
//! so for its virtual arm, which follows the arm panel), it sends each item that differs from
//! what it sent last as a set-config frame, ahead of any set-joints frame of the same tick. It
//! asks for the device's configuration (get-config) once the device answers, and again after
//! every set-config it sends, and keeps what the device reports ([`LinkCore::device_config`]).
//!
//! A set-config only applies; [`LinkCore::store_config`] asks the device to write what is in
//! force to its flash (a store frame after any pending set-config), then reads the configuration
//! back, and reports the outcome once as a [`Stored`] ([`LinkCore::take_stored`]).
//!
//! Programs: [`LinkCore::upload_program`] sends a stored program to the device's flash — a
//! begin frame, one frame per waypoint and the store with its CRC, each sent when the one before
//! is acked (stop-and-wait: a burst of 66 frames could overrun a UART's receive buffer, and the
//! first refusal ends the upload with nothing more sent); [`LinkCore::run_program`] starts the
//! stored one; [`LinkCore::query_program`] asks what is stored. Each outcome arrives once as a
//! [`ProgramEvent`]. While the device reports its program running ([`Flags::PROGRAM`]) no joints
//! are streamed (it would refuse them); when it ends, the link is halted as after a Stop, so the
//! arm stays where the program left it until the person resumes.

use std::collections::VecDeque;
use std::fmt;

use ik_core::program::stored::{ProgramInfo, StoredProgram};
use ik_core::proto::{
    self, ConfigItem, Decoder, DeviceConfig, DeviceInfo, DeviceMessage, Flags, HostMessage, Reason,
    Received, Seq, State, Status, WireJoints,
};

use crate::i18n::t_with;

/// Silence after which a heartbeat is sent (ms); well inside the device's 500 ms watchdog.
pub const HEARTBEAT_MS: f64 = 100.0;
/// A frame with no ack or nack after this long (ms) counts as dropped.
pub const DROP_AFTER_MS: f64 = 500.0;
/// Hello is repeated this often (ms) until the device answers.
pub const HELLO_EVERY_MS: f64 = 250.0;
/// Without a hello answer after this long (ms), the link gives up.
pub const HELLO_TIMEOUT_MS: f64 = 3000.0;
/// A refused-but-retryable target (soft start still running) is sent again after this long (ms).
pub const RETRY_MS: f64 = 100.0;
/// Set-joints frames are at least this far apart (ms): a target that changes faster than the
/// stream ([`ik_core::motion::TICK_HZ`]) waits for the next tick. 2 ms under a tick, for timer
/// jitter.
pub const MIN_GAP_MS: f64 = 1000.0 / ik_core::motion::TICK_HZ as f64 - 2.0;

/// Why a link stopped on its own.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LinkFault {
    /// Nothing answered the hello.
    NoHello,
    /// The device speaks another protocol version.
    Protocol {
        /// The device's version.
        device: u8,
    },
}

impl fmt::Display for LinkFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let text = match self {
            Self::NoHello => {
                let seconds = HELLO_TIMEOUT_MS / 1000.0;
                t_with("link.no_hello", &[("seconds", &seconds)])
            }
            Self::Protocol { device } => {
                let page = proto::VERSION;
                let args: &[(&str, &dyn fmt::Display)] = &[("device", device), ("page", &page)];
                t_with("link.protocol_mismatch", args)
            }
        };
        f.write_str(&text)
    }
}

/// Link health, as the panel shows it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Health {
    /// Frames acknowledged.
    pub acks: u32,
    /// Frames refused.
    pub nacks: u32,
    /// Frames that got no answer within [`DROP_AFTER_MS`].
    pub dropped: u32,
    /// Round trip of the last acknowledged frame (ms).
    pub latency_ms: Option<f64>,
    /// From sending the last set-joints frame to the first device status carrying its sequence
    /// number, i.e. the first servo frame driven by it (ms).
    pub apply_ms: Option<f64>,
    /// Set-joints frames whose first servo frame came back (each one gave an `apply_ms`).
    pub applied: u32,
    /// Frames and bytes sent.
    pub frames_sent: u32,
    /// Bytes sent, all frames.
    pub bytes_sent: u64,
    /// Size of the last set-joints frame on the wire (bytes, both zero delimiters included).
    pub set_joints_bytes: Option<usize>,
    /// The last refusal's reason.
    pub last_nack: Option<Reason>,
}

/// Where the handshake stands.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Handshake {
    Hello { since_ms: f64, sent_ms: f64 },
    Ready,
}

/// How a store request ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stored {
    /// Written and read back: this is what the device holds now, and after a power cycle.
    Written(DeviceConfig),
    /// The device refused it (the flash keeps what it had).
    Refused(Reason),
    /// No answer within [`DROP_AFTER_MS`]: whether it was written is unknown; read it again.
    Unanswered,
}

/// How a program request ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProgramEvent {
    /// Written to the device's flash and checked there: what it now holds.
    Stored(ProgramInfo),
    /// The device reported what it holds ([`LinkCore::query_program`]).
    Reported(ProgramInfo),
    /// The stored program started.
    Started,
    /// The device refused (the flash keeps what it had): its reason, and for an upload the
    /// waypoint (from 0) it refused, when it was one.
    Refused {
        /// The device's reason.
        reason: Reason,
        /// The waypoint refused.
        waypoint: Option<u8>,
    },
    /// No answer within [`DROP_AFTER_MS`]: unknown whether it was done.
    Unanswered,
}

/// A program request's frames, and which of them is awaited.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ProgramStep {
    Begin,
    Waypoint(u8),
    Store,
    Run,
    Query,
}

/// An upload under way: the program, and the next step to send once the last is acked.
#[derive(Clone, Debug)]
struct Upload {
    program: StoredProgram,
    next: Option<ProgramStep>,
}

#[derive(Clone, Copy, Debug)]
struct InFlight {
    seq: Seq,
    sent_ms: f64,
    joints: Option<WireJoints>,
    /// A set-config frame.
    config: bool,
    /// A get-config frame: its ack ends the device's report.
    reads_config: bool,
    /// A store frame.
    stores: bool,
    /// A program frame.
    program: Option<ProgramStep>,
}

impl InFlight {
    fn new(seq: Seq, sent_ms: f64) -> Self {
        Self {
            seq,
            sent_ms,
            joints: None,
            config: false,
            reads_config: false,
            stores: false,
            program: None,
        }
    }
}

/// The host's half of a session. See the [module docs](self).
pub struct LinkCore {
    /// The device's replies may be longer than the commands it takes.
    decoder: Decoder<DeviceMessage, { proto::MAX_REPLY_LINE }>,
    handshake: Handshake,
    next_seq: Seq,
    wanted: Option<WireJoints>,
    /// The joints of the last set-joints frame sent, and when.
    sent: Option<(WireJoints, f64)>,
    /// The joints the device last accepted.
    accepted: Option<WireJoints>,
    /// Joints the device refused for good (a limit); not sent again until they change.
    refused: Option<WireJoints>,
    in_flight: VecDeque<InFlight>,
    last_send_ms: f64,
    /// The last set-joints frame whose first status is awaited: (seq, sent).
    applying: Option<(Seq, f64)>,
    hello: Option<DeviceInfo>,
    status: Option<Status>,
    health: Health,
    /// The last text line the device printed (its banner, say).
    last_line: Option<String>,
    /// The configuration to keep the device at; `None` leaves the device's own alone.
    config_wanted: Option<DeviceConfig>,
    /// The configuration last sent; `None` before the first, when every item goes out.
    config_sent: Option<DeviceConfig>,
    /// Why the device refused a set-config frame, until [`LinkCore::take_config_refusal`].
    config_refused: Option<Reason>,
    /// A get-config is due: after the hello, and after set-config frames.
    ask_config: bool,
    /// The items of a get-config answer so far, applied to the last report.
    config_report: Option<DeviceConfig>,
    /// The configuration the device last reported in full.
    device_config: Option<DeviceConfig>,
    /// A store is due at the next poll.
    store_due: bool,
    /// A store was acked; the read-back that follows it ends the request.
    store_acked: bool,
    /// How the last store request ended, until [`LinkCore::take_stored`].
    stored: Option<Stored>,
    /// Whether the person stopped the arm, and what is due to the device about it.
    halt: Halt,
    /// A program upload under way.
    upload: Option<Upload>,
    /// A run or query of the stored program, due at the next poll.
    program_due: Option<ProgramStep>,
    /// What the device last said of its stored program.
    program: Option<ProgramInfo>,
    /// How the last program request ended, until [`LinkCore::take_program_event`].
    program_event: Option<ProgramEvent>,
    /// Whether the last status said a stored program runs.
    program_running: bool,
}

/// The person's Stop, and the way back from it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Halt {
    /// Streaming as usual.
    Running,
    /// A stop goes out at the next poll, ahead of everything else.
    StopDue,
    /// Stopped: nothing but heartbeats goes out (the firmware would refuse moves anyway).
    Stopped,
    /// An attach goes out at the next poll, then the wanted joints again.
    ResumeDue,
}

impl LinkCore {
    /// A session that starts at `now_ms`; the hello goes out with the first [`poll`](Self::poll).
    #[must_use]
    pub fn new(now_ms: f64) -> Self {
        Self {
            decoder: Decoder::new(),
            handshake: Handshake::Hello {
                since_ms: now_ms,
                sent_ms: f64::NEG_INFINITY,
            },
            next_seq: 1,
            wanted: None,
            sent: None,
            accepted: None,
            refused: None,
            in_flight: VecDeque::new(),
            last_send_ms: now_ms,
            applying: None,
            hello: None,
            status: None,
            health: Health::default(),
            last_line: None,
            config_wanted: None,
            config_sent: None,
            config_refused: None,
            ask_config: true,
            config_report: None,
            device_config: None,
            store_due: false,
            store_acked: false,
            stored: None,
            halt: Halt::Running,
            upload: None,
            program_due: None,
            program: None,
            program_event: None,
            program_running: false,
        }
    }

    /// Sends `program` to the device's flash, replacing what it stores (an upload under way is
    /// dropped); the outcome arrives as [`LinkCore::take_program_event`].
    pub fn upload_program(&mut self, program: StoredProgram) {
        self.upload = Some(Upload {
            program,
            next: Some(ProgramStep::Begin),
        });
        self.program_event = None;
    }

    /// Starts the stored program. The device runs one only from rest: while it is starting up
    /// or on its way to the last pose streamed, the run waits ([`LinkCore::is_run_waiting`]) and
    /// goes out once the device reports it idle; meanwhile no new pose is streamed (heartbeats
    /// go on), so the person's Run is not refused for a move of the page's own making. Any other
    /// state (stopped, outputs off, no program) is the device's to refuse, at once.
    pub fn run_program(&mut self) {
        self.program_due = Some(ProgramStep::Run);
        self.program_event = None;
    }

    /// Whether a run waits for the device to come to rest ([`LinkCore::run_program`]).
    #[must_use]
    pub fn is_run_waiting(&self) -> bool {
        self.program_due == Some(ProgramStep::Run) && !self.at_rest()
    }

    /// Whether the device's last status leaves it free to start a program from where it is: not
    /// starting up, not on its way to a target (no status yet counts as at rest: the device
    /// answers for itself).
    fn at_rest(&self) -> bool {
        !self
            .status
            .is_some_and(|s| matches!(s.state, State::Starting | State::Moving))
    }

    /// Whether a run is due or unanswered: the stream holds still until the device says.
    fn run_pending(&self) -> bool {
        self.program_due == Some(ProgramStep::Run)
            || self
                .in_flight
                .iter()
                .any(|f| f.program == Some(ProgramStep::Run))
    }

    /// Asks what program the device stores (not in place of a run still due: the run goes first).
    pub fn query_program(&mut self) {
        if self.program_due == Some(ProgramStep::Run) {
            return;
        }
        self.program_due = Some(ProgramStep::Query);
    }

    /// How the last program request ended, once.
    pub fn take_program_event(&mut self) -> Option<ProgramEvent> {
        self.program_event.take()
    }

    /// What the device last said of its stored program.
    #[must_use]
    pub fn program(&self) -> Option<ProgramInfo> {
        self.program
    }

    /// Whether an upload is under way.
    #[must_use]
    pub fn is_uploading(&self) -> bool {
        self.upload.is_some()
    }

    /// Stops the arm where it is, at the next poll and ahead of anything else (the firmware's
    /// stop: it holds and refuses moves); no joints are streamed until [`LinkCore::resume`].
    pub fn stop(&mut self) {
        self.halt = Halt::StopDue;
        // A run still waiting for the arm to come to rest never goes out.
        if self.program_due == Some(ProgramStep::Run) {
            self.program_due = None;
        }
    }

    /// Leaves the stop at the person's word: an attach, then the wanted joints again.
    pub fn resume(&mut self) {
        if self.halt != Halt::Running {
            self.halt = Halt::ResumeDue;
        }
    }

    /// Whether the person has stopped the arm (and not resumed).
    #[must_use]
    pub fn is_halted(&self) -> bool {
        matches!(self.halt, Halt::StopDue | Halt::Stopped)
    }

    /// The configuration the device should hold from now on; `None` to leave it alone (a real
    /// arm keeps what is in its flash).
    ///
    /// Items the device is known to hold already (its last report) are not sent again.
    pub fn set_config(&mut self, config: Option<DeviceConfig>) {
        if config.is_none() {
            // Whoever keeps the device next starts from what it reports, not from what was sent.
            self.config_sent = None;
        } else if self.config_sent.is_none() {
            self.config_sent = self.device_config;
        }
        self.config_wanted = config;
    }

    /// Asks the device to store the configuration in force (after any set-config still to go
    /// out), then reads it back; the outcome arrives as [`LinkCore::take_stored`].
    pub fn store_config(&mut self) {
        self.store_due = true;
        self.store_acked = false;
        self.stored = None;
    }

    /// How the last store request ended, once.
    pub fn take_stored(&mut self) -> Option<Stored> {
        self.stored.take()
    }

    /// Why the device last refused a configuration item, once.
    pub fn take_config_refusal(&mut self) -> Option<Reason> {
        self.config_refused.take()
    }

    /// The joints the device should chase; `None` to send nothing but heartbeats.
    pub fn set_wanted(&mut self, joints: Option<WireJoints>) {
        self.wanted = joints;
    }

    /// Whether the device has answered the hello.
    #[must_use]
    pub fn is_ready(&self) -> bool {
        self.handshake == Handshake::Ready
    }

    /// The device's hello.
    #[must_use]
    pub fn hello(&self) -> Option<DeviceInfo> {
        self.hello
    }

    /// The device's last status.
    #[must_use]
    pub fn status(&self) -> Option<Status> {
        self.status
    }

    /// The configuration the device last reported for a get-config.
    #[must_use]
    pub fn device_config(&self) -> Option<DeviceConfig> {
        self.device_config
    }

    /// Link health.
    #[must_use]
    pub fn health(&self) -> Health {
        self.health
    }

    /// The last text line the device printed.
    #[must_use]
    pub fn last_line(&self) -> Option<&str> {
        self.last_line.as_deref()
    }

    /// Takes bytes from the device, in any chunking.
    ///
    /// # Errors
    /// [`LinkFault::Protocol`] when the device's hello names another protocol version.
    pub fn receive(&mut self, bytes: &[u8], now_ms: f64) -> Result<(), LinkFault> {
        let mut messages = Vec::new();
        let mut lines = Vec::new();
        self.decoder.feed(bytes, |r| match r {
            Received::Message(m) => messages.push(m),
            Received::Line(l) => lines.push(l.to_owned()),
            Received::Error(_) => {}
        });
        if let Some(l) = lines.pop() {
            self.last_line = Some(l);
        }
        for m in messages {
            self.on_message(m, now_ms)?;
        }
        Ok(())
    }

    fn on_message(&mut self, m: DeviceMessage, now_ms: f64) -> Result<(), LinkFault> {
        match m {
            DeviceMessage::Hello(info) => {
                if info.protocol != proto::VERSION {
                    return Err(LinkFault::Protocol {
                        device: info.protocol,
                    });
                }
                self.hello = Some(info);
                self.handshake = Handshake::Ready;
            }
            DeviceMessage::Ack { seq } => {
                if let Some(f) = self.take_in_flight(seq) {
                    self.health.acks += 1;
                    self.health.latency_ms = Some(now_ms - f.sent_ms);
                    if let Some(j) = f.joints {
                        self.accepted = Some(j);
                    }
                    if f.config {
                        // New limits: joints refused under the old ones may be fine now.
                        self.refused = None;
                    }
                    if f.stores {
                        self.store_acked = true;
                        self.ask_config = true;
                    }
                    if let Some(step) = f.program {
                        self.program_acked(step);
                    }
                    if f.reads_config
                        && let Some(report) = self.config_report.take()
                    {
                        self.device_config = Some(report);
                        if self.store_acked {
                            self.store_acked = false;
                            self.stored = Some(Stored::Written(report));
                        }
                    }
                }
            }
            DeviceMessage::Nack { seq, reason } => {
                if let Some(f) = self.take_in_flight(seq) {
                    self.health.nacks += 1;
                    self.health.latency_ms = Some(now_ms - f.sent_ms);
                    self.health.last_nack = Some(reason);
                    if f.reads_config {
                        self.config_report = None;
                        if self.store_acked {
                            self.store_acked = false;
                            self.stored = Some(Stored::Unanswered);
                        }
                    }
                    if let Some(step) = f.program {
                        self.upload = None;
                        self.program_event = Some(ProgramEvent::Refused {
                            reason,
                            waypoint: match step {
                                ProgramStep::Waypoint(i) => Some(i),
                                _ => None,
                            },
                        });
                    } else if f.stores {
                        self.stored = Some(Stored::Refused(reason));
                    } else if f.config {
                        self.config_refused = Some(reason);
                    } else if !matches!(reason, Reason::Busy) {
                        self.refused = f.joints;
                    }
                    if self.applying.is_some_and(|(s, _)| s == seq) {
                        self.applying = None;
                    }
                }
            }
            DeviceMessage::Status(status) => {
                if let Some((seq, sent)) = self.applying
                    && status.seq == seq
                {
                    self.health.apply_ms = Some(now_ms - sent);
                    self.health.applied += 1;
                    self.applying = None;
                }
                let running = status.flags.contains(Flags::PROGRAM);
                if self.program_running && !running && self.halt == Halt::Running {
                    // The program ended (done, stopped by its button, the watchdog): the arm
                    // stays where it left it until the person resumes.
                    self.halt = Halt::Stopped;
                }
                if running {
                    // Whatever was streamed before, the program moved the arm since.
                    self.sent = None;
                    self.accepted = None;
                }
                self.program_running = running;
                self.status = Some(status);
            }
            DeviceMessage::Config(item) => {
                let report = self
                    .config_report
                    .get_or_insert(self.device_config.unwrap_or_default());
                apply_item(report, &item);
            }
            // The stored program's report: before the ack of a store or a query.
            DeviceMessage::Program(info) => self.program = Some(info),
        }
        Ok(())
    }

    fn take_in_flight(&mut self, seq: Seq) -> Option<InFlight> {
        let i = self.in_flight.iter().position(|f| f.seq == seq)?;
        self.in_flight.remove(i)
    }

    fn frame(&mut self, message: &HostMessage, now_ms: f64, out: &mut Vec<u8>) -> usize {
        let mut buf = [0u8; proto::MAX_FRAME];
        // Every host message fits MAX_FRAME by construction (see the protocol's tests).
        let n = proto::encode(message, &mut buf).unwrap_or(0);
        out.extend_from_slice(&buf[..n]);
        self.health.frames_sent += 1;
        self.health.bytes_sent += n as u64;
        self.last_send_ms = now_ms;
        n
    }

    fn seq(&mut self) -> Seq {
        let s = self.next_seq;
        self.next_seq = self.next_seq.wrapping_add(1);
        s
    }

    /// What to send at this tick (possibly nothing).
    ///
    /// # Errors
    /// [`LinkFault::NoHello`] when the device never answered.
    pub fn poll(&mut self, now_ms: f64) -> Result<Vec<u8>, LinkFault> {
        let mut out = Vec::new();
        if let Handshake::Hello { since_ms, sent_ms } = self.handshake {
            if now_ms - since_ms > HELLO_TIMEOUT_MS {
                return Err(LinkFault::NoHello);
            }
            if now_ms - sent_ms >= HELLO_EVERY_MS {
                let hello = HostMessage::Hello {
                    version: proto::VERSION,
                };
                self.frame(&hello, now_ms, &mut out);
                self.handshake = Handshake::Hello {
                    since_ms,
                    sent_ms: now_ms,
                };
            }
            return Ok(out);
        }
        match self.halt {
            Halt::StopDue => {
                let seq = self.seq();
                self.frame(&HostMessage::Stop { seq }, now_ms, &mut out);
                self.in_flight.push_back(InFlight::new(seq, now_ms));
                self.halt = Halt::Stopped;
            }
            Halt::ResumeDue => {
                let seq = self.seq();
                self.frame(&HostMessage::Attach { seq }, now_ms, &mut out);
                self.in_flight.push_back(InFlight::new(seq, now_ms));
                self.halt = Halt::Running;
                // The arm stopped short of what was sent: send it again.
                self.sent = None;
                self.refused = None;
            }
            Halt::Running | Halt::Stopped => {}
        }
        // Unanswered frames.
        while let Some(f) = self.in_flight.front() {
            if now_ms - f.sent_ms < DROP_AFTER_MS {
                break;
            }
            let Some(f) = self.in_flight.pop_front() else {
                break;
            };
            if f.stores || (f.reads_config && self.store_acked) {
                self.store_acked = false;
                self.stored = Some(Stored::Unanswered);
            }
            if f.program.is_some() {
                self.upload = None;
                self.program_event = Some(ProgramEvent::Unanswered);
            }
            self.health.dropped += 1;
        }
        self.send_config(now_ms, &mut out);
        if self.store_due {
            self.store_due = false;
            let seq = self.seq();
            self.frame(&HostMessage::StoreConfig { seq }, now_ms, &mut out);
            self.in_flight.push_back(InFlight {
                stores: true,
                ..InFlight::new(seq, now_ms)
            });
        }
        if self.ask_config {
            self.ask_config = false;
            let seq = self.seq();
            self.frame(&HostMessage::GetConfig { seq }, now_ms, &mut out);
            self.in_flight.push_back(InFlight {
                reads_config: true,
                ..InFlight::new(seq, now_ms)
            });
        }
        self.send_program(now_ms, &mut out);
        if let Some(joints) = self
            .wanted
            .filter(|_| self.halt == Halt::Running && !self.program_running && !self.run_pending())
        {
            let changed = self.sent.is_none_or(|(s, _)| s != joints);
            let retry = self.accepted != Some(joints)
                && self.refused != Some(joints)
                && self.sent.is_some_and(|(_, at)| now_ms - at >= RETRY_MS);
            let too_soon = self.sent.is_some_and(|(_, at)| now_ms - at < MIN_GAP_MS);
            if (changed || retry) && !too_soon {
                let seq = self.seq();
                let message = HostMessage::SetJoints {
                    seq,
                    joints,
                    duration_ms: None,
                };
                let n = self.frame(&message, now_ms, &mut out);
                self.health.set_joints_bytes = Some(n);
                self.sent = Some((joints, now_ms));
                self.in_flight.push_back(InFlight {
                    joints: Some(joints),
                    ..InFlight::new(seq, now_ms)
                });
                self.applying = Some((seq, now_ms));
                return Ok(out);
            }
        }
        if now_ms - self.last_send_ms >= HEARTBEAT_MS
            && (self.halt == Halt::Stopped
                || self.program_running
                || self.run_pending()
                || self.wanted == self.sent.map(|(j, _)| j))
        {
            let seq = self.seq();
            self.frame(&HostMessage::Heartbeat { seq }, now_ms, &mut out);
            self.in_flight.push_back(InFlight::new(seq, now_ms));
        }
        Ok(out)
    }

    /// The next program frame: a run or query, or the upload's next step once the one before it
    /// is acked.
    fn send_program(&mut self, now_ms: f64, out: &mut Vec<u8>) {
        let awaited = self.in_flight.iter().any(|f| f.program.is_some());
        if awaited || (self.program_due == Some(ProgramStep::Run) && !self.at_rest()) {
            return;
        }
        let (step, message) = if let Some(step) = self.program_due.take() {
            let seq = self.next_seq;
            let m = match step {
                ProgramStep::Run => HostMessage::RunProgram { seq },
                _ => HostMessage::GetProgram { seq },
            };
            (step, m)
        } else if let Some(upload) = &mut self.upload
            && let Some(step) = upload.next
        {
            let seq = self.next_seq;
            let p = &upload.program;
            let m = match step {
                ProgramStep::Begin => HostMessage::BeginProgram {
                    seq,
                    count: p.len() as u8,
                    name: p.name,
                    limits: p.limits,
                },
                ProgramStep::Waypoint(i) => HostMessage::ProgramWaypoint {
                    seq,
                    index: i,
                    waypoint: p.waypoints()[usize::from(i)],
                },
                _ => HostMessage::StoreProgram { seq, crc: p.crc() },
            };
            upload.next = None;
            (step, m)
        } else {
            return;
        };
        let seq = self.seq();
        self.frame(&message, now_ms, out);
        self.in_flight.push_back(InFlight {
            program: Some(step),
            ..InFlight::new(seq, now_ms)
        });
    }

    /// A program frame was acked: the upload's next step, or the outcome.
    fn program_acked(&mut self, step: ProgramStep) {
        let next = |upload: &Upload, after: Option<u8>| {
            let i = after.map_or(0, |i| usize::from(i) + 1);
            if i < upload.program.len() {
                ProgramStep::Waypoint(i as u8)
            } else {
                ProgramStep::Store
            }
        };
        match step {
            ProgramStep::Begin | ProgramStep::Waypoint(_) => {
                if let Some(upload) = &mut self.upload {
                    let after = match step {
                        ProgramStep::Waypoint(i) => Some(i),
                        _ => None,
                    };
                    upload.next = Some(next(upload, after));
                }
            }
            ProgramStep::Store => {
                self.upload = None;
                self.program_event = self.program.map(ProgramEvent::Stored);
            }
            ProgramStep::Run => {
                // The device says it runs: nothing is streamed over it, even before its next
                // status says so.
                self.program_running = true;
                self.program_event = Some(ProgramEvent::Started);
            }
            ProgramStep::Query => self.program_event = self.program.map(ProgramEvent::Reported),
        }
    }

    /// Set-config frames for every item of the wanted configuration not sent yet.
    fn send_config(&mut self, now_ms: f64, out: &mut Vec<u8>) {
        let Some(wanted) = self.config_wanted else {
            return;
        };
        let sent = self.config_sent.map(|c| c.items());
        for (i, item) in wanted.items().into_iter().enumerate() {
            if sent.is_some_and(|s| s[i] == item) {
                continue;
            }
            let seq = self.seq();
            self.frame(&HostMessage::SetConfig { seq, item }, now_ms, out);
            self.ask_config = true;
            self.in_flight.push_back(InFlight {
                config: true,
                ..InFlight::new(seq, now_ms)
            });
        }
        self.config_sent = Some(wanted);
    }
}

/// `item` written into `config`, unchecked: a report is what the device holds, checked or not.
fn apply_item(config: &mut DeviceConfig, item: &ConfigItem) {
    match *item {
        ConfigItem::Joint { joint, config: c } => {
            if let Some(slot) = config.joints.get_mut(usize::from(joint)) {
                *slot = c;
            }
        }
        ConfigItem::Geometry(g) => config.geometry = g,
        ConfigItem::Watchdog(w) => config.watchdog = w,
        ConfigItem::Sag(s) => config.sag = s,
    }
}

#[cfg(test)]
mod tests;
