//! The binary session: opened by a valid frame, over when [`BINARY_SESSION_MS`] pass without
//! one. While it lasts the device streams status frames and ignores text lines (see "Sessions"
//! in the [controller docs](super)).

/// A binary session ends this long after its last valid frame (ms).
pub const BINARY_SESSION_MS: u32 = 2000;

/// When frames arrived, and when the next status frame is due.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Session {
    /// The tick at which the last valid frame arrived (ms); `None` before the first.
    last_frame_ms: Option<u32>,
    /// A valid frame arrived since the last tick.
    frame_since_tick: bool,
    /// Ticks between status frames (at least 1).
    status_every: u8,
    ticks_to_status: u8,
    /// The `seq` of the frame that set the target in force, for the status frames.
    target_seq: u16,
}

impl Session {
    /// No session yet; status every `status_every` ticks once one opens.
    pub(super) const fn new(status_every: u8) -> Self {
        Self {
            last_frame_ms: None,
            frame_since_tick: false,
            status_every: if status_every == 0 { 1 } else { status_every },
            ticks_to_status: 1,
            target_seq: 0,
        }
    }

    /// A valid frame arrived, between ticks; the last tick was at `now_ms`.
    pub(super) fn frame_arrived(&mut self, now_ms: u32) {
        self.frame_since_tick = true;
        if self.last_frame_ms.is_none() {
            self.last_frame_ms = Some(now_ms);
        }
    }

    /// The tick at `now_ms`: a frame since the last one counts as arriving now.
    pub(super) fn tick(&mut self, now_ms: u32) {
        if self.frame_since_tick {
            self.frame_since_tick = false;
            self.last_frame_ms = Some(now_ms);
        }
    }

    /// Whether a binary session is open at `now_ms`.
    pub(super) fn is_open(&self, now_ms: u32) -> bool {
        self.frame_since_tick
            || self
                .since_last_frame(now_ms)
                .is_some_and(|elapsed| elapsed < BINARY_SESSION_MS)
    }

    /// Milliseconds since the last valid frame, as of the last tick; `None` before the first.
    pub(super) fn since_last_frame(&self, now_ms: u32) -> Option<u32> {
        self.last_frame_ms.map(|last| now_ms.wrapping_sub(last))
    }

    /// Called once per tick: whether a status frame goes out now.
    pub(super) fn status_due(&mut self, now_ms: u32) -> bool {
        if !self.is_open(now_ms) {
            self.ticks_to_status = 1;
            return false;
        }
        self.ticks_to_status = self.ticks_to_status.saturating_sub(1);
        if self.ticks_to_status == 0 {
            self.ticks_to_status = self.status_every;
            true
        } else {
            false
        }
    }

    /// The `seq` the status frames report.
    pub(super) const fn target_seq(&self) -> u16 {
        self.target_seq
    }

    /// An accepted frame with this `seq` set the target.
    pub(super) fn set_target_seq(&mut self, seq: u16) {
        self.target_seq = seq;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn opens_on_a_frame_and_ends_after_the_silence() {
        let mut session = Session::new(1);
        assert!(!session.is_open(0) && session.since_last_frame(0).is_none());
        assert!(!session.status_due(0));
        session.frame_arrived(100);
        assert!(session.is_open(100), "open before the next tick");
        session.tick(120);
        assert_eq!(session.since_last_frame(120), Some(0));
        assert!(session.status_due(120));
        let end = 120 + BINARY_SESSION_MS;
        assert!(session.is_open(end - 1));
        assert!(!session.is_open(end));
        assert!(!session.status_due(end));
    }

    #[test]
    fn status_every_n_ticks_restarts_with_each_session() {
        let mut session = Session::new(5);
        session.frame_arrived(0);
        session.tick(0);
        let due: std::vec::Vec<bool> = (0..10).map(|t| session.status_due(t * 20)).collect();
        assert_eq!(
            due,
            [
                true, false, false, false, false, true, false, false, false, false
            ]
        );
        // After the session, the next one streams from its first tick.
        assert!(!session.status_due(10_000));
        session.frame_arrived(10_000);
        assert!(session.status_due(10_000));
        assert_eq!(Session::new(0).status_every, 1);
    }

    #[test]
    fn across_the_clock_wrap() {
        let mut session = Session::new(1);
        session.frame_arrived(u32::MAX - 10);
        session.tick(u32::MAX - 10);
        assert!(session.is_open(100));
        assert_eq!(session.since_last_frame(100), Some(111));
    }
}
