//! The one result of a command, and its two renderings.
//!
//! [`Machine::execute`](super::machine::Machine::execute) answers every command with an
//! [`Outcome`]: [`Done`] or a [`Refusal`]. A frame's outcome becomes `Ack { seq }` or
//! `Nack { seq, reason }` (after the frames of a report: `Hello`, `Config`); a line's becomes its
//! report lines then `ok`, or `error: <why>` in ASCII (the `{:#}` rendering: "deg", "us"). Every
//! byte goes out through the [`Outbox`], which drops a whole reply rather than half of one.

use core::fmt::{self, Display, Write};

use ik_core::IkError;
use ik_core::program::PlanError;
use ik_core::program::stored::StoredError;
use ik_core::proto::{self, ConfigError, DeviceMessage, Flags, Reason, Seq, Status};

use super::Controller;
use super::report::{Centi, Report};
use crate::output::{Line, OutQueue};
use crate::storage::Storage;

/// Capacity of the outgoing byte queue.
pub const OUTPUT_CAPACITY: usize = 2048;

/// Text replies end with CR LF, which every terminal shows as a new line.
const EOL: &[u8] = b"\r\n";

/// Longest text reply line.
const LINE: usize = proto::MAX_REPLY_LINE;

/// What an accepted command leaves to say.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Done {
    /// Nothing but the acceptance.
    Accepted,
    /// A report, then the acceptance.
    Report(Report),
}

/// Why a command was refused; nothing moved, nothing changed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Refusal {
    /// A refusal the wire's [`Reason`] says in full (busy, stopped, too long, storage, …).
    Reason(Reason),
    /// A joint target outside that joint's limits; the console shows the limits.
    JointLimit {
        /// Channel index, 0 (base) to 5 (gripper).
        joint: u8,
        /// The configured lower limit (centidegrees).
        min_cdeg: i16,
        /// The configured upper limit (centidegrees).
        max_cdeg: i16,
    },
    /// On-device IK found no solution; the wire names the kind, the console says it in full.
    Ik(IkError),
    /// A configuration that would not be usable; the wire says `invalid_config`, the console why.
    Config(ConfigError),
    /// The device's planner cannot run the program; the wire names the waypoint, the console
    /// says where and why.
    Plan(PlanError),
    /// A program's values are not usable; the wire says `invalid_program`, the console why.
    Program(StoredError),
}

/// The one result type of [`Machine::execute`](super::machine::Machine::execute).
pub(super) type Outcome = Result<Done, Refusal>;

impl Refusal {
    /// What a `Nack` says.
    pub(super) const fn reason(&self) -> Reason {
        match *self {
            Self::Reason(reason) => reason,
            Self::JointLimit { joint, .. } => Reason::JointLimit { joint },
            Self::Config(_) => Reason::InvalidConfig,
            Self::Plan(error) => match error.location {
                ik_core::program::Location::Setup => Reason::InvalidProgram,
                _ => Reason::ProgramInfeasible {
                    waypoint: if error.waypoint > 255 {
                        255
                    } else {
                        error.waypoint as u8
                    },
                },
            },
            Self::Program(StoredError::TooManyWaypoints { .. }) => Reason::ProgramTooLong,
            Self::Program(_) => Reason::InvalidProgram,
            Self::Ik(error) => match error {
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
}

/// What a person reads after `error: `; with `{:#}`, ASCII only.
impl Display for Refusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::Reason(reason) => write!(f, "{reason}"),
            Self::JointLimit {
                min_cdeg, max_cdeg, ..
            } => write!(
                f,
                "{} ({} to {} deg)",
                self.reason(),
                Centi(min_cdeg.into()),
                Centi(max_cdeg.into())
            ),
            // The formatter passes `{:#}` (ASCII) on to ik-core's errors.
            Self::Ik(error) => fmt::Display::fmt(&error, f),
            Self::Config(error) => fmt::Display::fmt(&error, f),
            Self::Plan(error) => {
                f.write_str("the program cannot run: ")?;
                fmt::Display::fmt(&error, f)
            }
            Self::Program(error) => fmt::Display::fmt(&error, f),
        }
    }
}

/// The outgoing bytes, and the flags the next status frame reports once.
pub(super) struct Outbox {
    queue: OutQueue<OUTPUT_CAPACITY>,
    /// [`Flags::REJECTED`], [`Flags::RX_ERROR`], [`Flags::TX_OVERFLOW`] since the last status.
    events: u8,
}

impl Outbox {
    pub(super) const fn new() -> Self {
        Self {
            queue: OutQueue::new(),
            events: 0,
        }
    }

    /// Raises an event flag for the next status frame.
    pub(super) fn flag(&mut self, event: u8) {
        self.events |= event;
    }

    pub(super) const fn events(&self) -> u8 {
        self.events
    }

    /// Queues one frame whole; `false` (and [`Flags::TX_OVERFLOW`]) when it does not fit.
    pub(super) fn frame(&mut self, message: &DeviceMessage) -> bool {
        let mut buf = [0u8; proto::MAX_FRAME];
        let queued = match proto::encode(message, &mut buf) {
            Ok(len) => self.queue.push(&buf[..len]),
            Err(_) => false,
        };
        if !queued {
            self.events |= Flags::TX_OVERFLOW;
        }
        queued
    }

    /// Queues a status frame; once it is queued, the events it reports are cleared.
    pub(super) fn status(&mut self, status: Status) {
        if self.frame(&DeviceMessage::Status(status)) {
            self.events = 0;
        }
    }

    /// Queues one text line and its line end, whole or not at all.
    pub(super) fn line(&mut self, line: &[u8]) {
        if line.len() + EOL.len() > self.queue.free() {
            self.events |= Flags::TX_OVERFLOW;
            return;
        }
        self.queue.push(line);
        self.queue.push(EOL);
    }

    /// Formats and queues one text line, cut off at [`proto::MAX_REPLY_LINE`].
    pub(super) fn line_fmt(&mut self, args: fmt::Arguments<'_>) {
        let mut line = Line::<LINE>::new();
        let _ = line.write_fmt(args);
        self.line(line.as_bytes());
    }

    /// `error: <why>`, in ASCII.
    pub(super) fn error(&mut self, why: impl Display) {
        self.line_fmt(format_args!("error: {why:#}"));
    }

    pub(super) fn peek(&self) -> &[u8] {
        self.queue.peek()
    }

    pub(super) fn consume(&mut self, count: usize) {
        self.queue.consume(count);
    }

    pub(super) fn read(&mut self, buf: &mut [u8]) -> usize {
        self.queue.read(buf)
    }
}

impl<S: Storage> Controller<S> {
    /// A frame's outcome: the report's frames, then `Ack` or `Nack` with its `seq` (a `Hello`
    /// has none, and its report is the whole answer).
    pub(super) fn reply_to_frame(&mut self, seq: Option<Seq>, outcome: Outcome) {
        if let Ok(Done::Report(report)) = outcome {
            self.report_frames(report);
        }
        let Some(seq) = seq else {
            return;
        };
        let answer = match outcome {
            Ok(_) => DeviceMessage::Ack { seq },
            Err(refusal) => {
                self.out.flag(Flags::REJECTED);
                DeviceMessage::Nack {
                    seq,
                    reason: refusal.reason(),
                }
            }
        };
        self.out.frame(&answer);
    }

    /// A line's outcome: the report's lines then `ok`, or `error: …`.
    pub(super) fn reply_to_line(&mut self, outcome: Outcome) {
        match outcome {
            Ok(done) => {
                if let Done::Report(report) = done {
                    self.report_lines(report);
                }
                self.out.line(b"ok");
            }
            Err(refusal) => {
                self.out.flag(Flags::REJECTED);
                self.out.error(refusal);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::string::{String, ToString};

    #[test]
    fn refusals_say_the_wire_reason_and_the_console_detail() {
        let limit = Refusal::JointLimit {
            joint: 0,
            min_cdeg: -9000,
            max_cdeg: 4550,
        };
        assert_eq!(limit.reason(), Reason::JointLimit { joint: 0 });
        assert_eq!(
            std::format!("{limit:#}"),
            "base target is outside its limits (-90.00 to 45.50 deg)"
        );
        let busy = Refusal::Reason(Reason::Busy);
        assert_eq!(busy.reason(), Reason::Busy);
        assert_eq!(std::format!("{busy:#}"), Reason::Busy.to_string());
        let config = Refusal::Config(ConfigError::Watchdog);
        assert_eq!(config.reason(), Reason::InvalidConfig);
        assert_eq!(
            std::format!("{config:#}"),
            std::format!("{:#}", ConfigError::Watchdog)
        );
    }

    #[test]
    fn ik_refusals_are_ascii_on_the_console() {
        let arm = ik_core::Arm::paper();
        let far = arm
            .solve_near(ik_core::Target::new(60.0, 0.0, 11.0), &arm.home.joints)
            .unwrap_err();
        let refusal = Refusal::Ik(far);
        assert_eq!(refusal.reason(), Reason::OutOfReach);
        let text: String = std::format!("{refusal:#}");
        assert!(text.is_ascii() && text == std::format!("{far:#}"), "{text}");
    }

    #[test]
    fn the_outbox_keeps_whole_lines_and_counts_what_it_drops() {
        let mut out = Outbox::new();
        out.error(Refusal::Reason(Reason::Stopped));
        assert!(out.peek().starts_with(b"error: stopped"));
        assert!(out.peek().ends_with(EOL));
        let long = [b'x'; OUTPUT_CAPACITY];
        out.line(&long);
        assert_eq!(out.events(), Flags::TX_OVERFLOW);
        assert!(!out.peek().contains(&b'x'), "nothing of it queued");
        out.flag(Flags::REJECTED);
        out.status(Status {
            seq: 0,
            state: ik_core::proto::State::Idle,
            flags: Flags(0),
            joints: [0; 6],
            pulses_us: [0; 6],
            rx_errors: 0,
        });
        assert_eq!(out.events(), 0, "reported once");
    }
}
