//! The trapezoidal velocity profile every move follows: a path parameter `s` from 0 to 1 that
//! accelerates at a constant rate, cruises, and brakes at the same rate to rest.
//!
//! Why trapezoidal rather than minimum-jerk: the limits a program states are a top speed and a
//! top acceleration, and the trapezoid is the fastest profile that honours both (it runs at one
//! limit or the other the whole way), while a minimum-jerk quintic peaks at 1.875× its mean speed
//! and 5.77·D/T² acceleration, so under the same limits it is slower: a 90° move at 90 °/s and
//! 180 °/s² takes 1.5 s as a trapezoid, 1.875 s as a quintic. It is also the shape
//! [`crate::motion`]'s together moves take with an acceleration limit, so a program played from a
//! plan and a pose streamed to the firmware move alike. The corners are steps in acceleration;
//! at 50 Hz a hobby servo's own response smooths them.
//!
//! Closed form, `f32`, no state: [`Trapezoid::progress`] at any time is a handful of operations,
//! for the firmware's tick as for the page's frame.

use crate::math::sqrt;
use crate::motion::TICK_HZ;

/// A rest-to-rest trapezoidal profile of a path parameter from 0 to 1.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Trapezoid {
    /// Total time (s).
    duration: f32,
    /// Time spent accelerating, and again braking (s); 0 with no acceleration limit.
    ramp: f32,
    /// Top rate of the path parameter (1/s).
    peak: f32,
}

impl Trapezoid {
    /// The fastest profile whose rate stays at or under `rate` (1/s, positive and finite) and
    /// whose acceleration stays at or under `accel` (1/s², positive; `f32::INFINITY` for none).
    /// With `accel` too low to reach `rate` in half the way, the profile is a triangle.
    #[must_use]
    pub fn fastest(rate: f32, accel: f32) -> Self {
        if !accel.is_finite() {
            return Self {
                duration: 1.0 / rate,
                ramp: 0.0,
                peak: rate,
            };
        }
        let ramp = rate / accel;
        // The two ramps together cover rate · ramp of the way.
        if rate * ramp >= 1.0 {
            let peak = sqrt(accel);
            Self {
                duration: 2.0 / peak,
                ramp: 1.0 / peak,
                peak,
            }
        } else {
            Self {
                duration: 1.0 / rate + ramp,
                ramp,
                peak: rate,
            }
        }
    }

    /// A profile for staying put `seconds` long, rounded up to whole ticks (at least one).
    #[must_use]
    pub fn hold(seconds: f32) -> Self {
        let duration = whole_ticks(seconds);
        Self {
            duration,
            ramp: 0.0,
            peak: 1.0 / duration,
        }
    }

    /// This profile slowed to last `duration` seconds (no shorter than it is): time scaled by
    /// `k = duration / self.duration`, so its rate falls by `k` and its acceleration by `k²`.
    #[must_use]
    pub fn stretched_to(self, duration: f32) -> Self {
        if duration <= self.duration || self.duration <= 0.0 {
            return self;
        }
        let k = duration / self.duration;
        Self {
            duration,
            ramp: self.ramp * k,
            peak: self.peak / k,
        }
    }

    /// This profile stretched to a whole number of ticks at [`TICK_HZ`] (at least one), so every
    /// move starts and ends on a tick.
    #[must_use]
    pub fn on_ticks(self) -> Self {
        self.stretched_to(whole_ticks(self.duration))
    }

    /// Total time (s).
    #[must_use]
    pub const fn duration(&self) -> f32 {
        self.duration
    }

    /// Top rate of the path parameter (1/s).
    #[must_use]
    pub const fn peak_rate(&self) -> f32 {
        self.peak
    }

    /// Acceleration of the path parameter on the ramps (1/s²); infinite with no ramp.
    #[must_use]
    pub fn accel(&self) -> f32 {
        if self.ramp > 0.0 {
            self.peak / self.ramp
        } else {
            f32::INFINITY
        }
    }

    /// The path parameter (0–1) at `t` seconds from the start; 0 before, 1 after.
    #[must_use]
    pub fn progress(&self, t: f32) -> f32 {
        if t <= 0.0 || self.duration <= 0.0 {
            return if self.duration <= 0.0 { 1.0 } else { 0.0 };
        }
        if t >= self.duration {
            return 1.0;
        }
        let s = if t < self.ramp {
            0.5 * self.accel() * t * t
        } else if t > self.duration - self.ramp {
            let left = self.duration - t;
            1.0 - 0.5 * self.accel() * left * left
        } else {
            self.peak * (t - 0.5 * self.ramp)
        };
        s.clamp(0.0, 1.0)
    }
}

/// `seconds` rounded up to a whole number of ticks (at least one), in seconds.
#[must_use]
pub fn whole_ticks(seconds: f32) -> f32 {
    let exact = seconds * TICK_HZ;
    // No `ceil` in `core` for f32: truncate, then step up if anything was cut off.
    let mut n = exact as u32;
    if (n as f32) < exact {
        n += 1;
    }
    n.max(1) as f32 / TICK_HZ
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ninety_degree_move_takes_one_and_a_half_seconds() {
        // 90° at 90 °/s and 180 °/s²: the rate and acceleration of s are those over 90°.
        let p = Trapezoid::fastest(1.0, 2.0);
        assert!((p.duration() - 1.5).abs() < 1e-6);
        assert!(
            (p.progress(0.5) - 0.25).abs() < 1e-6,
            "ramp covers a quarter"
        );
        assert!((p.progress(0.75) - 0.5).abs() < 1e-6, "symmetric");
        assert_eq!(p.progress(-1.0), 0.0);
        assert_eq!(p.progress(2.0), 1.0);
    }

    #[test]
    fn triangle_when_the_top_speed_is_never_reached() {
        let p = Trapezoid::fastest(10.0, 4.0);
        assert!((p.duration() - 1.0).abs() < 1e-6);
        assert!(p.peak_rate() <= 10.0);
        assert!((p.progress(0.5) - 0.5).abs() < 1e-6);
    }

    #[test]
    fn stretching_scales_rate_and_accel() {
        let p = Trapezoid::fastest(1.0, 2.0);
        let q = p.stretched_to(3.0);
        assert!((q.peak_rate() - 0.5).abs() < 1e-6);
        assert!((q.accel() - 0.5).abs() < 1e-6);
        assert!((q.progress(1.5) - 0.5).abs() < 1e-6);
        assert_eq!(p.stretched_to(1.0), p, "never shortened");
        assert!((Trapezoid::fastest(1.0, 2.0).on_ticks().duration() - 1.5).abs() < 1e-6);
        assert!((whole_ticks(0.0201) - 0.04).abs() < 1e-6);
        assert!((whole_ticks(0.0) - 0.02).abs() < 1e-6);
        assert!((Trapezoid::hold(1e-30).duration() - 0.02).abs() < 1e-6);
        assert!((Trapezoid::hold(0.5).duration() - 0.5).abs() < 1e-6);
    }
}
