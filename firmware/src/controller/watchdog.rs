//! The watchdog: a host that streams set-joints and goes silent must not leave the arm chasing
//! its last target. What it does when it fires (hold or detach, as configured) is the machine's;
//! this file decides when.

use ik_core::proto::{Flags, HostMessage};

/// Armed or not, and whether it fired since the last valid frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) struct Watchdog {
    /// A streamed set-joints is the last move: silence now means the host is gone.
    armed: bool,
    /// It fired and acted; reported as [`Flags::WATCHDOG`] until the next valid frame.
    tripped: bool,
}

impl Watchdog {
    /// Disarmed.
    pub(super) const fn new() -> Self {
        Self {
            armed: false,
            tripped: false,
        }
    }

    /// Any valid frame feeds it and clears the trip; a streamed set-joints (no duration) arms
    /// it, and a discrete move, home, stop, detach or a program run disarms it: a host that sent one move and
    /// nothing since is not streaming.
    pub(super) fn frame_arrived(&mut self, message: &HostMessage) {
        self.tripped = false;
        match message {
            HostMessage::SetJoints {
                duration_ms: None, ..
            } => self.armed = true,
            HostMessage::SetJoints { .. }
            | HostMessage::MoveTo { .. }
            | HostMessage::Home { .. }
            | HostMessage::Stop { .. }
            | HostMessage::Detach { .. }
            | HostMessage::RunProgram { .. } => self.armed = false,
            HostMessage::Hello { .. }
            | HostMessage::SetConfig { .. }
            | HostMessage::Heartbeat { .. }
            | HostMessage::GetConfig { .. }
            | HostMessage::Attach { .. }
            | HostMessage::FactoryReset { .. }
            | HostMessage::StoreConfig { .. }
            | HostMessage::LoadConfig { .. }
            | HostMessage::BeginProgram { .. }
            | HostMessage::ProgramWaypoint { .. }
            | HostMessage::StoreProgram { .. }
            | HostMessage::GetProgram { .. } => {}
        }
    }

    /// A person is typing: nobody is streaming.
    pub(super) fn disarm(&mut self) {
        self.armed = false;
    }

    /// Whether it fires now, `since_last_frame_ms` after the last valid frame (`None`: none
    /// yet) with a timeout of `timeout_ms` (0: off). It fires once, and disarms.
    pub(super) fn expired(&mut self, since_last_frame_ms: Option<u32>, timeout_ms: u16) -> bool {
        let Some(elapsed) = since_last_frame_ms else {
            return false;
        };
        if !self.armed || timeout_ms == 0 || elapsed < u32::from(timeout_ms) {
            return false;
        }
        self.armed = false;
        true
    }

    /// It fired and the arm held or detached.
    pub(super) fn trip(&mut self) {
        self.tripped = true;
    }

    /// [`Flags::WATCHDOG`] while tripped.
    pub(super) const fn flags(&self) -> u8 {
        if self.tripped { Flags::WATCHDOG } else { 0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const STREAMED: HostMessage = HostMessage::SetJoints {
        seq: 1,
        joints: [0; 6],
        duration_ms: None,
    };

    #[test]
    fn a_streamed_move_arms_it_and_it_fires_once() {
        let mut watchdog = Watchdog::new();
        assert!(!watchdog.expired(Some(10_000), 500), "disarmed at power-up");
        watchdog.frame_arrived(&STREAMED);
        assert!(!watchdog.expired(None, 500));
        assert!(!watchdog.expired(Some(499), 500));
        assert!(watchdog.expired(Some(500), 500));
        assert!(!watchdog.expired(Some(600), 500), "once");
        watchdog.trip();
        assert_eq!(watchdog.flags(), Flags::WATCHDOG);
        watchdog.frame_arrived(&HostMessage::Heartbeat { seq: 2 });
        assert_eq!(watchdog.flags(), 0, "the next frame clears it");
        assert!(
            !watchdog.expired(Some(10_000), 500),
            "a heartbeat does not arm it"
        );
    }

    #[test]
    fn discrete_moves_text_and_a_zero_timeout_keep_it_quiet() {
        let mut watchdog = Watchdog::new();
        for discrete in [
            HostMessage::SetJoints {
                seq: 1,
                joints: [0; 6],
                duration_ms: Some(100),
            },
            HostMessage::Home { seq: 2 },
            HostMessage::Stop { seq: 3 },
            HostMessage::Detach { seq: 4 },
        ] {
            watchdog.frame_arrived(&STREAMED);
            watchdog.frame_arrived(&discrete);
            assert!(!watchdog.expired(Some(10_000), 500), "{discrete:?}");
        }
        watchdog.frame_arrived(&STREAMED);
        watchdog.frame_arrived(&HostMessage::Attach { seq: 5 });
        assert!(!watchdog.expired(Some(10_000), 0), "0 is off");
        watchdog.disarm();
        assert!(!watchdog.expired(Some(10_000), 500));
    }
}
