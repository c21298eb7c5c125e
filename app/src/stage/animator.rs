//! The arm on screen moving: ik-core's motion code, ticked at the servo frame rate.

use ik_core::motion::{DEFAULT_SPEED_DPS, Limits, Motion, Plan, TICK_HZ};
use ik_core::{Joints, Pose};

/// The arm on screen: ik-core's [`Motion`] at the firmware's default speed, ticked at the servo
/// frame rate however often the browser draws.
#[derive(Clone, Debug)]
pub struct Animator {
    motion: Motion,
    /// Time not yet spent on whole ticks (s).
    pending: f32,
}

impl Animator {
    /// An arm standing still at `pose`.
    #[must_use]
    pub fn new(pose: Pose) -> Self {
        let limits = Limits::uniform_degrees(f32::from(DEFAULT_SPEED_DPS));
        let motion = Motion::new(pose, limits, TICK_HZ).unwrap_or_else(|_| {
            Motion::new(Pose::default(), limits, TICK_HZ).expect("constant limits are valid")
        });
        Self {
            motion,
            pending: 0.0,
        }
    }

    /// Heads for `pose`, all six joints (the wrist roll and the gripper too) arriving together,
    /// as the firmware moves to a pose.
    pub fn aim(&mut self, pose: &Pose) {
        // Refused only for non-finite joints, which ik-core never returns; the arm then stays.
        let _ = self.motion.set_target(*pose, Plan::together());
    }

    /// Puts the arm at `pose` at once (joint mode and playback drive the pose directly).
    pub fn jump(&mut self, pose: &Pose) {
        let _ = self.motion.reset(*pose);
        self.pending = 0.0;
    }

    /// Advances by `seconds` of wall time; returns whether the arm moved.
    pub fn advance(&mut self, seconds: f32) -> bool {
        if self.motion.is_settled() {
            self.pending = 0.0;
            return false;
        }
        // A background tab returns with a long gap; never spend more than half a second at once.
        self.pending += seconds.clamp(0.0, 0.5);
        let dt = self.motion.dt();
        let mut moved = false;
        while self.pending >= dt {
            self.pending -= dt;
            self.motion.tick();
            moved = true;
        }
        moved
    }

    /// Whether the arm has arrived.
    #[must_use]
    pub fn is_settled(&self) -> bool {
        self.motion.is_settled()
    }

    /// Where the arm is now.
    #[must_use]
    pub fn pose(&self) -> Pose {
        self.motion.position()
    }

    /// Where the arm's active joints are now.
    #[must_use]
    pub fn joints(&self) -> Joints {
        self.motion.position().joints
    }

    /// Where the arm's active joints are heading.
    #[must_use]
    pub fn goal(&self) -> Joints {
        self.motion.target().joints
    }
}

#[cfg(test)]
mod tests {
    use ik_core::Arm;

    use super::*;

    #[test]
    fn animator_arrives_at_the_speed_limit() {
        let arm = Arm::paper();
        let mut a = Animator::new(arm.home);
        let goal = Joints::from_degrees([45.0, 60.0, -30.0, -60.0]);
        a.aim(&arm.home.with_joints(goal));
        assert!(!a.is_settled());
        // The largest move sets the time: at 90 °/s it takes its degrees / 90 seconds.
        let longest = goal
            .to_degrees()
            .iter()
            .zip(arm.home.joints.to_degrees())
            .map(|(g, h)| (g - h).abs())
            .fold(0.0f32, f32::max);
        let seconds = longest / f32::from(DEFAULT_SPEED_DPS);
        let mut t = 0.0;
        let mut moved = false;
        while t < seconds - 0.05 {
            moved |= a.advance(1.0 / 60.0);
            t += 1.0 / 60.0;
        }
        assert!(moved);
        assert!(!a.is_settled(), "not before {seconds} s");
        for _ in 0..20 {
            a.advance(1.0 / 60.0);
        }
        assert!(a.is_settled());
        assert_eq!(a.joints(), goal);
        assert!(!a.advance(1.0));
        a.jump(&arm.home);
        assert_eq!(a.joints(), arm.home.joints);
    }
}
