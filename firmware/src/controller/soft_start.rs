//! Soft start: the servos attached one at a time, hand first.
//!
//! A hobby servo has no position sensor: whatever its first pulse says, it goes there at full
//! speed. So the outputs come on one by one, [`ATTACH_STAGGER_MS`] apart, in [`ATTACH_ORDER`],
//! each at the pose the arm is assumed to rest in; at power-up (and on home from detached) the
//! arm then moves home at [`SOFT_START_SPEED_DPS`]. This file keeps the schedule; the machine
//! keeps the state it runs in ([`State::Starting`](ik_core::proto::State::Starting)).

use ik_core::Joint;
use ik_core::math::deg;
use ik_core::motion::Plan;

/// Time between attaching one servo and the next during soft start (ms).
pub const ATTACH_STAGGER_MS: u32 = 250;

/// Speed of the soft-start move from park to home (°/s).
pub const SOFT_START_SPEED_DPS: f32 = 30.0;

/// Soft start attaches the servos in this order: the hand first.
pub const ATTACH_ORDER: [Joint; 6] = [
    Joint::Gripper,
    Joint::WristRoll,
    Joint::WristPitch,
    Joint::Elbow,
    Joint::Shoulder,
    Joint::Base,
];

/// Which outputs are on, and when the next one is due.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct SoftStart {
    /// How many of [`ATTACH_ORDER`] are attached.
    attached: usize,
    /// When the next one is due (ms); `None` when no soft start is running.
    due_ms: Option<u32>,
    /// Whether the arm moves home once all are attached.
    then_home: bool,
}

impl SoftStart {
    /// Power-up: nothing attached, the stagger waiting for [`begin`](Self::begin), then home.
    pub(super) const fn new() -> Self {
        Self {
            attached: 0,
            due_ms: None,
            then_home: true,
        }
    }

    /// The first tick: the power-up stagger starts now.
    pub(super) fn begin(&mut self, now_ms: u32) {
        self.due_ms = Some(now_ms);
    }

    /// Starts over from nothing attached at `now_ms` (attach, or home, after a detach).
    pub(super) fn restart(&mut self, now_ms: u32, then_home: bool) {
        self.attached = 0;
        self.due_ms = Some(now_ms);
        self.then_home = then_home;
    }

    /// A stop: the soft start no longer ends by moving home.
    pub(super) fn skip_home(&mut self) {
        self.then_home = false;
    }

    /// Every output off, no stagger running.
    pub(super) fn power_off(&mut self) {
        self.attached = 0;
        self.due_ms = None;
    }

    /// Whether servos are still waiting to be attached.
    pub(super) const fn is_running(&self) -> bool {
        self.due_ms.is_some()
    }

    /// Whether each output is on, base first.
    pub(super) fn attached(&self) -> [bool; 6] {
        let mut on = [false; 6];
        for joint in &ATTACH_ORDER[..self.attached] {
            on[joint.index()] = true;
        }
        on
    }

    /// Attaches the next servo if it is due. Returns `true` when that was the last one and the
    /// soft start ends by moving home.
    pub(super) fn step(&mut self, now_ms: u32) -> bool {
        let Some(due) = self.due_ms else {
            return false;
        };
        // `due` may be in the past after a stall; a wrapping difference below half the range
        // means it has come.
        if now_ms.wrapping_sub(due) > u32::MAX / 2 {
            return false;
        }
        if self.attached < ATTACH_ORDER.len() {
            self.attached += 1;
        }
        if self.attached >= ATTACH_ORDER.len() {
            self.due_ms = None;
            self.then_home
        } else {
            self.due_ms = Some(due.wrapping_add(ATTACH_STAGGER_MS));
            false
        }
    }

    /// The move home after the last servo is attached.
    pub(super) fn plan() -> Plan {
        Plan::together().with_speed_cap(deg(SOFT_START_SPEED_DPS))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn count(soft_start: &SoftStart) -> usize {
        soft_start.attached().iter().filter(|on| **on).count()
    }

    #[test]
    fn attaches_in_order_one_stagger_apart_then_goes_home() {
        let mut soft_start = SoftStart::new();
        assert!(!soft_start.is_running() && count(&soft_start) == 0);
        let t0 = u32::MAX - 300; // across the clock's wrap
        soft_start.begin(t0);
        for (k, joint) in ATTACH_ORDER.iter().enumerate() {
            let due = t0.wrapping_add(k as u32 * ATTACH_STAGGER_MS);
            assert!(
                !soft_start.step(due.wrapping_sub(1)) || k == 0,
                "not before it is due"
            );
            assert_eq!(count(&soft_start), k);
            let last = soft_start.step(due);
            assert!(soft_start.attached()[joint.index()]);
            assert_eq!(last, k == ATTACH_ORDER.len() - 1);
        }
        assert!(!soft_start.is_running());
        assert!(!soft_start.step(t0.wrapping_add(10_000)), "finishes once");
    }

    #[test]
    fn a_late_tick_attaches_one_at_a_time() {
        let mut soft_start = SoftStart::new();
        soft_start.begin(0);
        // A stalled loop: each call attaches one, never a burst of them.
        soft_start.step(5_000);
        soft_start.step(5_000);
        assert_eq!(count(&soft_start), 2);
    }

    #[test]
    fn power_off_and_restart_without_home() {
        let mut soft_start = SoftStart::new();
        soft_start.begin(0);
        soft_start.step(0);
        soft_start.power_off();
        assert!(!soft_start.is_running() && count(&soft_start) == 0);
        assert!(!soft_start.step(1_000));
        soft_start.restart(2_000, false);
        let mut now = 2_000;
        while soft_start.is_running() {
            assert!(!soft_start.step(now), "no home at the end");
            now += ATTACH_STAGGER_MS;
        }
        assert_eq!(count(&soft_start), 6);
        soft_start.restart(now, true);
        soft_start.skip_home();
        for _ in 0..6 {
            assert!(!soft_start.step(now));
            now += ATTACH_STAGGER_MS;
        }
    }
}
