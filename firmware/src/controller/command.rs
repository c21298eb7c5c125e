//! One command, whichever front end it came through.
//!
//! A binary [`HostMessage`] and a typed [`text::Command`] are each lowered here into the one
//! internal [`Command`], in the arm's units (radians, centimetres) with its motion [`Plan`]
//! built, so that [`Machine::execute`](super::machine::Machine::execute) handles every command
//! once. Lowering checks only what the wire or the line can get wrong on its own (a duration
//! over [`MAX_DURATION_MS`]); everything that depends on the arm's state is the machine's.

use ik_core::PitchPolicy;
use ik_core::math::deg;
use ik_core::motion::Plan;
use ik_core::program::stored::{ProgramName, StoredLimits, StoredWaypoint};
use ik_core::proto::config::{MAX_DURATION_MS, cdeg_to_rad, tenth_mm_to_cm, wire_to_pose};
use ik_core::proto::text::{self, JointSettings};
use ik_core::proto::{ConfigItem, HostMessage, Pitch, Reason};

use super::reply::Refusal;
use super::report::Report;

/// What a command asks of the arm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Command {
    /// Move the joints (rad, base first); `None` keeps that joint's target.
    MoveJoints {
        /// The angles.
        joints: [Option<f32>; 6],
        /// Chase (streamed) or together, with its duration and speed cap.
        plan: Plan,
    },
    /// Move the tool tip (cm) by on-device IK; wrist roll and gripper keep their targets.
    MoveTo {
        /// x (cm); `None` keeps the current target's.
        x: Option<f32>,
        /// y (cm); `None` keeps the current target's.
        y: Option<f32>,
        /// z (cm); `None` keeps the current target's.
        z: Option<f32>,
        /// Fixed or automatic tool pitch.
        pitch: PitchPolicy,
        /// Always together.
        plan: Plan,
    },
    /// Go home; from detached, soft-start first.
    Home,
    /// Hold where the arm is; moves are refused until home or attach.
    Stop,
    /// Power the outputs (soft start), or leave the stopped or holding state.
    Attach,
    /// Turn every output off.
    Detach,
    /// Change the configuration in force (not stored).
    Configure(ConfigChange),
    /// Write the configuration in force to the flash.
    StoreConfig,
    /// Put the stored configuration back in force.
    LoadConfig,
    /// Nothing: a frame that only keeps the watchdog fed (every valid frame does).
    Heartbeat,
    /// Change nothing; answer with a report.
    Report(Report),
    /// Begin a program upload (drops one under way).
    BeginProgram {
        /// How many waypoints follow.
        count: u8,
        /// The program's name.
        name: ProgramName,
        /// Its limits.
        limits: StoredLimits,
    },
    /// The upload's next waypoint.
    ProgramWaypoint {
        /// Its place, from 0.
        index: u8,
        /// The waypoint.
        waypoint: StoredWaypoint,
    },
    /// Check the upload and store it in the flash; the CRC, if given, must match.
    StoreProgram {
        /// The program's CRC.
        crc: Option<u32>,
    },
    /// Run the stored program from here.
    RunProgram,
}

/// A configuration change.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum ConfigChange {
    /// One whole item (binary `SetConfig`).
    Item(ConfigItem),
    /// Some of one joint's settings (`M250`); the rest stay as they are.
    Joint {
        /// Channel index, 0 (base) to 5 (gripper).
        joint: u8,
        /// The settings given.
        settings: JointSettings,
    },
    /// Some of the watchdog's settings (`M251`).
    Watchdog {
        /// Timeout (ms), 0 for off.
        timeout_ms: Option<u16>,
        /// `true` to detach, `false` to hold.
        detach: Option<bool>,
    },
    /// The factory configuration.
    FactoryReset,
}

impl Command {
    /// Whether an accepted command sets the target whose `seq` the status frames report.
    pub(super) const fn sets_target(&self) -> bool {
        matches!(
            self,
            Self::MoveJoints { .. }
                | Self::MoveTo { .. }
                | Self::Home
                | Self::Stop
                | Self::RunProgram
        )
    }

    /// Whether it must wait while a program runs ([`Reason::ProgramRunning`]): everything that
    /// moves the arm, changes its configuration or touches the program. Stop, detach, attach,
    /// heartbeats and reports go through.
    pub(super) const fn waits_for_program(&self) -> bool {
        !matches!(
            self,
            Self::Stop | Self::Detach | Self::Attach | Self::Heartbeat | Self::Report(_)
        )
    }
}

/// Lowers a binary frame.
///
/// # Errors
/// [`Reason::DurationTooLong`] for a move longer than [`MAX_DURATION_MS`].
pub(super) fn from_frame(message: HostMessage) -> Result<Command, Refusal> {
    Ok(match message {
        HostMessage::Hello { .. } => Command::Report(Report::About),
        HostMessage::SetJoints {
            joints,
            duration_ms,
            ..
        } => Command::MoveJoints {
            joints: wire_to_pose(joints).to_array().map(Some),
            plan: duration_plan(duration_ms)?,
        },
        HostMessage::MoveTo {
            x,
            y,
            z,
            pitch,
            duration_ms,
            ..
        } => Command::MoveTo {
            x: Some(tenth_mm_to_cm(x)),
            y: Some(tenth_mm_to_cm(y)),
            z: Some(tenth_mm_to_cm(z)),
            pitch: match pitch {
                Pitch::Auto => PitchPolicy::auto(),
                Pitch::Fixed(cdeg) => PitchPolicy::Fixed(cdeg_to_rad(cdeg)),
            },
            plan: duration_plan(Some(duration_ms.unwrap_or(0)))?,
        },
        HostMessage::Home { .. } => Command::Home,
        HostMessage::Stop { .. } => Command::Stop,
        HostMessage::SetConfig { item, .. } => Command::Configure(ConfigChange::Item(item)),
        HostMessage::Heartbeat { .. } => Command::Heartbeat,
        HostMessage::GetConfig { .. } => Command::Report(Report::Config),
        HostMessage::Attach { .. } => Command::Attach,
        HostMessage::Detach { .. } => Command::Detach,
        HostMessage::FactoryReset { .. } => Command::Configure(ConfigChange::FactoryReset),
        HostMessage::StoreConfig { .. } => Command::StoreConfig,
        HostMessage::LoadConfig { .. } => Command::LoadConfig,
        HostMessage::BeginProgram {
            count,
            name,
            limits,
            ..
        } => Command::BeginProgram {
            count,
            name,
            limits,
        },
        HostMessage::ProgramWaypoint {
            index, waypoint, ..
        } => Command::ProgramWaypoint { index, waypoint },
        HostMessage::StoreProgram { crc, .. } => Command::StoreProgram { crc: Some(crc) },
        HostMessage::RunProgram { .. } => Command::RunProgram,
        HostMessage::GetProgram { .. } => Command::Report(Report::Program),
    })
}

/// Lowers a parsed text command (degrees become radians; the parser has bounded `T` and `F`).
///
/// # Errors
/// [`Reason::DurationTooLong`] for a move longer than [`MAX_DURATION_MS`].
pub(super) fn from_text(command: text::Command) -> Result<Command, Refusal> {
    Ok(match command {
        text::Command::MoveTo {
            x,
            y,
            z,
            pitch,
            speed,
        } => Command::MoveTo {
            x,
            y,
            z,
            pitch: pitch.map_or(PitchPolicy::auto(), PitchPolicy::fixed_degrees),
            plan: speed_plan(Plan::together(), speed),
        },
        text::Command::MoveJoints {
            joints,
            duration_ms,
            speed,
        } => Command::MoveJoints {
            joints: joints.map(|angle| angle.map(deg)),
            plan: speed_plan(duration_plan(Some(duration_ms.unwrap_or(0)))?, speed),
        },
        text::Command::Home => Command::Home,
        text::Command::Stop => Command::Stop,
        text::Command::EmergencyStop | text::Command::Detach => Command::Detach,
        text::Command::Attach => Command::Attach,
        text::Command::Report => Command::Report(Report::Position),
        text::Command::Info => Command::Report(Report::About),
        text::Command::ReportConfig => Command::Report(Report::Config),
        text::Command::Help => Command::Report(Report::Help),
        text::Command::FactoryReset => Command::Configure(ConfigChange::FactoryReset),
        text::Command::StoreConfig => Command::StoreConfig,
        text::Command::LoadConfig => Command::LoadConfig,
        text::Command::SetJoint { joint, settings } => {
            Command::Configure(ConfigChange::Joint { joint, settings })
        }
        text::Command::SetWatchdog { timeout_ms, detach } => {
            Command::Configure(ConfigChange::Watchdog { timeout_ms, detach })
        }
        text::Command::BeginProgram {
            count,
            name,
            limits,
        } => Command::BeginProgram {
            count,
            name,
            limits,
        },
        text::Command::ProgramWaypoint { index, waypoint } => {
            Command::ProgramWaypoint { index, waypoint }
        }
        text::Command::StoreProgram { crc } => Command::StoreProgram { crc },
        text::Command::ReportProgram => Command::Report(Report::Program),
        text::Command::RunProgram => Command::RunProgram,
    })
}

/// The plan for a move: `None` streams (chase), `Some(ms)` moves all joints together taking at
/// least that long; longer than [`MAX_DURATION_MS`] is refused.
fn duration_plan(duration_ms: Option<u16>) -> Result<Plan, Refusal> {
    match duration_ms {
        None => Ok(Plan::chase()),
        Some(ms) if ms > MAX_DURATION_MS => Err(Refusal::Reason(Reason::DurationTooLong)),
        Some(ms) => Ok(Plan::together().with_min_duration(f32::from(ms) / 1000.0)),
    }
}

/// `plan` with every joint capped at `speed_dps` (°/s), if given.
fn speed_plan(plan: Plan, speed_dps: Option<f32>) -> Plan {
    match speed_dps {
        Some(speed) => plan.with_speed_cap(deg(speed)),
        None => plan,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_front_ends_lower_to_the_same_command() {
        let frame = HostMessage::SetJoints {
            seq: 1,
            joints: [1000, 9000, 0, 0, 0, 9000],
            duration_ms: Some(1500),
        };
        let line = text::parse("G1 B10 S90 E0 W0 R0 G90 T1500")
            .unwrap()
            .unwrap();
        let lowered = (from_frame(frame), from_text(line));
        let (
            Ok(Command::MoveJoints {
                joints: binary,
                plan: binary_plan,
            }),
            Ok(Command::MoveJoints {
                joints: typed,
                plan: typed_plan,
            }),
        ) = lowered
        else {
            panic!("{lowered:?}");
        };
        assert_eq!(binary_plan, typed_plan);
        for (binary, typed) in binary.iter().zip(typed) {
            assert!((binary.unwrap() - typed.unwrap()).abs() < 1e-6);
        }

        assert_eq!(
            from_frame(HostMessage::GetConfig { seq: 2 }),
            from_text(text::Command::ReportConfig)
        );
        assert_eq!(
            from_frame(HostMessage::Hello { version: 1 }),
            from_text(text::Command::Info)
        );
        assert_eq!(
            from_frame(HostMessage::FactoryReset { seq: 3 }),
            from_text(text::Command::FactoryReset)
        );
        assert_eq!(from_text(text::Command::EmergencyStop), Ok(Command::Detach));
    }

    #[test]
    fn a_text_move_keeps_what_it_does_not_name() {
        let Ok(Command::MoveTo { x, y, z, plan, .. }) =
            from_text(text::parse("G0 X20 F60").unwrap().unwrap())
        else {
            panic!()
        };
        assert_eq!((x, y, z), (Some(20.0), None, None));
        assert_eq!(plan, Plan::together().with_speed_cap(deg(60.0)));
    }

    #[test]
    fn durations_are_bounded_before_anything_moves() {
        let too_long = HostMessage::SetJoints {
            seq: 1,
            joints: [0; 6],
            duration_ms: Some(MAX_DURATION_MS + 1),
        };
        assert_eq!(
            from_frame(too_long),
            Err(Refusal::Reason(Reason::DurationTooLong))
        );
        let streamed = HostMessage::SetJoints {
            seq: 1,
            joints: [0; 6],
            duration_ms: None,
        };
        let Ok(Command::MoveJoints { plan, .. }) = from_frame(streamed) else {
            panic!("a streamed set-joints lowers to a joint move");
        };
        assert_eq!(plan, Plan::chase());
    }

    #[test]
    fn only_moves_and_stop_set_the_target() {
        assert!(Command::Home.sets_target() && Command::Stop.sets_target());
        assert!(!Command::Heartbeat.sets_target());
        assert!(!Command::Report(Report::Config).sets_target());
        assert!(!Command::Configure(ConfigChange::FactoryReset).sets_target());
    }
}
