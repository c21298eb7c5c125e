//! Slew-rate (and optionally acceleration) limited motion in joint space, ticked at a fixed rate.
//!
//! The firmware moves its servos with this and the page animates with it, so a pose streamed to
//! the arm and the one drawn on screen follow the same path, tick for tick. Pure, deterministic
//! `f32` arithmetic, no allocation.
//!
//! Poses are [`Pose`]s (six joints in [`crate::Joint::ALL`] order), angles in radians, speeds in
//! rad/s; per-joint limits are arrays in that order. Each
//! [`Motion::tick`] advances by `1 / tick_hz` seconds ([`TICK_HZ`], the servo frame rate, unless
//! told otherwise). Two ways to move, chosen per target by a [`Plan`]:
//!
//! - **chase** ([`Plan::chase`]): every joint heads for its own target at up to its own speed
//!   limit. For targets streamed every tick: the lag is at most one step.
//! - **together** ([`Plan::together`]): the joints travel a straight line in joint space from
//!   where they are to the target and all arrive on the same tick. The progress along the line is
//!   limited so that no joint exceeds its speed (or acceleration) limit; the slowest joint sets
//!   the pace. A minimum duration slows the whole move further.
//!
//! Guarantees, for any target and any valid [`Limits`] (tested in `tests`):
//!
//! - no joint moves more than `max_speed · dt` in a tick (to within 10⁻⁶ of it on the last step,
//!   so that rounding never costs an extra tick);
//! - a joint never passes its target: for a fixed target each joint moves monotonically towards
//!   it, and the last step lands on it exactly;
//! - every move finishes in a bounded number of ticks;
//! - non-finite input is refused with [`MotionError`]; nothing non-finite ever comes out.
//!
//! With an acceleration limit, speed ramps up at `max_accel` and down along
//! `v = √(2 · max_accel · distance)`, so a joint brakes into its target. A target that jumps
//! behind a moving joint stops that joint at once rather than overshoot (hobby servos have no
//! inertia worth modelling at that point); the only place the acceleration limit yields.

use core::fmt;

use crate::joints::{Joint, Pose};
use crate::math::{PI, sqrt};

/// The servo frame rate (Hz): one tick per 20 ms pulse. The firmware ticks at it, the page
/// animates at it, and the wire's status streams at it.
pub const TICK_HZ: f32 = 50.0;

/// The speed limit every joint gets unless configured otherwise (°/s).
///
/// A typical hobby servo turns 60° in 0.1–0.2 s unloaded (300–600 °/s). 90 °/s — a full 180°
/// sweep in 2 s — is slow enough that a loaded arm follows without overshoot and a student can
/// react, fast enough to feel responsive when streaming from the page. The firmware's factory
/// configuration and the page's animation both use it.
pub const DEFAULT_SPEED_DPS: u16 = 90;

/// Relative slack on the last step: a joint within `step · (1 + SNAP)` of its target lands on it,
/// so that rounding in a sum of equal steps never costs an extra, microscopic tick.
const SNAP: f64 = 1e-6;

/// Per-joint limits, in [`Joint::ALL`] order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Top speed (rad/s), positive and finite.
    pub max_speed: [f32; 6],
    /// Top acceleration (rad/s²), positive; `f32::INFINITY` for none (pure slew-rate limiting).
    pub max_accel: [f32; 6],
}

impl Limits {
    /// Speed limits only (rad/s), no acceleration limit.
    #[must_use]
    pub const fn from_speeds(max_speed: [f32; 6]) -> Self {
        Self {
            max_speed,
            max_accel: [f32::INFINITY; 6],
        }
    }

    /// The same speed for every joint (°/s), no acceleration limit.
    #[must_use]
    pub fn uniform_degrees(speed_dps: f32) -> Self {
        Self::from_speeds([speed_dps * (PI / 180.0); 6])
    }

    /// These limits with an acceleration limit (rad/s²) on every joint.
    #[must_use]
    pub const fn with_accel(self, max_accel: [f32; 6]) -> Self {
        Self { max_accel, ..self }
    }

    /// Checks every number.
    ///
    /// # Errors
    /// [`MotionError::InvalidSpeed`] or [`MotionError::InvalidAccel`] for the first joint whose
    /// limit is not positive (or, for speed, not finite).
    pub fn validate(&self) -> Result<(), MotionError> {
        for joint in Joint::ALL {
            let v = self.max_speed[joint.index()];
            if !(v.is_finite() && v > 0.0) {
                return Err(MotionError::InvalidSpeed { joint });
            }
            let a = self.max_accel[joint.index()];
            if a.is_nan() || a <= 0.0 {
                return Err(MotionError::InvalidAccel { joint });
            }
        }
        Ok(())
    }
}

/// How to reach a target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plan {
    /// All joints arrive together along a straight joint-space line (else each chases its own).
    pub together: bool,
    /// For a together move: take at least this long (s); 0 for as fast as the limits allow.
    pub min_duration_s: f32,
    /// A further cap on every joint's speed for this move (rad/s); `f32::INFINITY` for none.
    pub speed_cap: f32,
}

impl Plan {
    /// Each joint chases its target at its own limit.
    #[must_use]
    pub const fn chase() -> Self {
        Self {
            together: false,
            min_duration_s: 0.0,
            speed_cap: f32::INFINITY,
        }
    }

    /// A synchronised move, as fast as the limits allow.
    #[must_use]
    pub const fn together() -> Self {
        Self {
            together: true,
            ..Self::chase()
        }
    }

    /// This plan taking at least `seconds` (for together moves).
    #[must_use]
    pub const fn with_min_duration(self, seconds: f32) -> Self {
        Self {
            min_duration_s: seconds,
            ..self
        }
    }

    /// This plan with every joint capped at `rad_per_s`.
    #[must_use]
    pub const fn with_speed_cap(self, rad_per_s: f32) -> Self {
        Self {
            speed_cap: rad_per_s,
            ..self
        }
    }

    fn validate(&self) -> Result<(), MotionError> {
        let duration_ok = self.min_duration_s.is_finite() && self.min_duration_s >= 0.0;
        let cap_ok = !self.speed_cap.is_nan() && self.speed_cap > 0.0;
        if duration_ok && cap_ok {
            Ok(())
        } else {
            Err(MotionError::InvalidPlan)
        }
    }
}

impl Default for Plan {
    fn default() -> Self {
        Self::chase()
    }
}

/// Refused input; the motion is left as it was.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum MotionError {
    /// A position or target angle is NaN or infinite.
    NotFinite {
        /// The joint.
        joint: Joint,
    },
    /// A speed limit is not a positive finite number.
    InvalidSpeed {
        /// The joint.
        joint: Joint,
    },
    /// An acceleration limit is not positive (NaN, zero or negative).
    InvalidAccel {
        /// The joint.
        joint: Joint,
    },
    /// The tick rate is not a positive finite number.
    InvalidRate,
    /// A plan's duration is negative or not finite, or its speed cap not positive.
    InvalidPlan,
}

impl fmt::Display for MotionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::NotFinite { joint } => write!(f, "{joint} angle is not a finite number"),
            Self::InvalidSpeed { joint } => {
                write!(f, "{joint} speed limit must be a positive finite number")
            }
            Self::InvalidAccel { joint } => {
                write!(f, "{joint} acceleration limit must be positive")
            }
            Self::InvalidRate => f.write_str("tick rate must be a positive finite number"),
            Self::InvalidPlan => {
                f.write_str("move duration must be zero or more seconds and the speed cap positive")
            }
        }
    }
}

impl core::error::Error for MotionError {}

fn check_finite(pose: Pose) -> Result<(), MotionError> {
    let angles = pose.to_array();
    match Joint::ALL.iter().find(|j| !angles[j.index()].is_finite()) {
        Some(&joint) => Err(MotionError::NotFinite { joint }),
        None => Ok(()),
    }
}

fn widen(pose: Pose) -> [f64; 6] {
    pose.to_array().map(f64::from)
}

fn narrow(a: [f64; 6]) -> [f32; 6] {
    a.map(|x| x as f32)
}

/// One step of a scalar towards `goal`: returns the new position and signed velocity.
///
/// Speed is at most `vmax`; with a finite `amax` it also rises by at most `amax · dt` per step
/// and stays below `√(2 · amax · distance)` so the approach brakes. The step never passes `goal`
/// and lands on it exactly once within reach.
#[inline]
fn approach(p: f64, v: f64, goal: f64, vmax: f64, amax: f64, dt: f64) -> (f64, f64) {
    let d = goal - p;
    if !d.is_finite() {
        return (p, 0.0);
    }
    if d == 0.0 {
        return (goal, 0.0);
    }
    let dist = d.abs();
    let dir = if d > 0.0 { 1.0 } else { -1.0 };
    let mut speed = vmax;
    if amax.is_finite() {
        // Moving away (a target that jumped behind): start again from rest.
        let toward = (v * dir).max(0.0);
        // The braking bound needs little precision: an f32 square root does.
        let brake = f64::from(sqrt((2.0 * amax * dist) as f32));
        speed = speed.min(toward + amax * dt).min(brake);
    }
    let step = speed * dt;
    // A NaN step (it cannot happen with validated limits) snaps rather than spreads.
    if step * (1.0 + SNAP) >= dist || step.is_nan() {
        (goal, 0.0)
    } else {
        (p + dir * step, dir * speed)
    }
}

/// Joint-space motion towards a target, one tick at a time.
///
/// The state is kept in `f64` so that long sums of small steps stay exact to far below a servo
/// step; inputs and outputs are `f32`. (`f64` is as deterministic as `f32`: IEEE-754 on the
/// ESP32's soft float, wasm and x86 alike.)
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion {
    dt: f64,
    limits: Limits,
    position: [f64; 6],
    velocity: [f64; 6],
    target: [f64; 6],
    plan: Plan,
    /// Together moves: where the line starts, how far along it (0–1) and how fast.
    start: [f64; 6],
    progress: f64,
    rate: f64,
    rate_cap: f64,
    rate_accel: f64,
}

impl Motion {
    /// At rest at `position` (rad), ticking at `tick_hz`.
    ///
    /// # Errors
    /// [`MotionError`] for a non-finite position, invalid limits or tick rate.
    pub fn new(position: Pose, limits: Limits, tick_hz: f32) -> Result<Self, MotionError> {
        check_finite(position)?;
        limits.validate()?;
        if !(tick_hz.is_finite() && tick_hz > 0.0) {
            return Err(MotionError::InvalidRate);
        }
        let position = widen(position);
        Ok(Self {
            dt: 1.0 / f64::from(tick_hz),
            limits,
            position,
            velocity: [0.0; 6],
            target: position,
            plan: Plan::chase(),
            start: position,
            progress: 1.0,
            rate: 0.0,
            rate_cap: 0.0,
            rate_accel: f64::INFINITY,
        })
    }

    /// The seconds one tick advances.
    #[must_use]
    pub fn dt(&self) -> f32 {
        self.dt as f32
    }

    /// The limits in force.
    #[must_use]
    pub fn limits(&self) -> &Limits {
        &self.limits
    }

    /// Where the joints are now (rad).
    #[must_use]
    pub fn position(&self) -> Pose {
        Pose::from_array(narrow(self.position))
    }

    /// Joint velocities over the last tick (rad/s).
    #[must_use]
    pub fn velocity(&self) -> [f32; 6] {
        narrow(self.velocity)
    }

    /// Where the joints are going (rad).
    #[must_use]
    pub fn target(&self) -> Pose {
        Pose::from_array(narrow(self.target))
    }

    /// The plan of the current move.
    #[must_use]
    pub fn plan(&self) -> Plan {
        self.plan
    }

    /// Whether every joint is at its target (and so at rest).
    #[must_use]
    pub fn is_settled(&self) -> bool {
        self.position == self.target
    }

    /// Heads for a new target from wherever the joints are now, keeping their velocity.
    ///
    /// # Errors
    /// [`MotionError::NotFinite`] or [`MotionError::InvalidPlan`]; the motion is unchanged.
    pub fn set_target(&mut self, target: Pose, plan: Plan) -> Result<(), MotionError> {
        check_finite(target)?;
        plan.validate()?;
        self.target = widen(target);
        self.plan = plan;
        if plan.together {
            self.plan_line();
        }
        Ok(())
    }

    /// Stops dead where the joints are and holds there.
    pub fn hold(&mut self) {
        self.target = self.position;
        self.velocity = [0.0; 6];
        self.plan = Plan::chase();
    }

    /// Puts the joints at `position` at once, at rest, with no motion (for an assumed pose, not
    /// for moving servos).
    ///
    /// # Errors
    /// [`MotionError::NotFinite`]; the motion is unchanged.
    pub fn reset(&mut self, position: Pose) -> Result<(), MotionError> {
        check_finite(position)?;
        self.position = widen(position);
        self.hold();
        Ok(())
    }

    /// Changes the limits from the next tick on; a together move re-plans from where it is.
    ///
    /// # Errors
    /// [`MotionError`] for invalid limits; the motion is unchanged.
    pub fn set_limits(&mut self, limits: Limits) -> Result<(), MotionError> {
        limits.validate()?;
        self.limits = limits;
        if self.plan.together {
            self.plan_line();
        }
        Ok(())
    }

    /// The speed limit of joint `i` under the current plan (rad/s).
    fn vmax(&self, i: usize) -> f64 {
        f64::from(self.limits.max_speed[i].min(self.plan.speed_cap))
    }

    /// Lays the straight line from here to the target and the progress limits that keep every
    /// joint within its own.
    fn plan_line(&mut self) {
        self.start = self.position;
        self.progress = 0.0;
        let mut rate_cap = f64::INFINITY;
        let mut rate_accel = f64::INFINITY;
        let mut rate = f64::INFINITY;
        for i in 0..6 {
            let d = self.target[i] - self.start[i];
            let dist = d.abs();
            if dist == 0.0 {
                continue;
            }
            rate_cap = rate_cap.min(self.vmax(i) / dist);
            rate_accel = rate_accel.min(f64::from(self.limits.max_accel[i]) / dist);
            // Keep the speed a joint already has along the new line, if it is heading that way.
            let along = (self.velocity[i] * d.signum()).max(0.0);
            rate = rate.min(along / dist);
        }
        if self.plan.min_duration_s > 0.0 {
            rate_cap = rate_cap.min(1.0 / f64::from(self.plan.min_duration_s));
        }
        self.rate_cap = rate_cap;
        self.rate_accel = rate_accel;
        self.rate = if rate.is_finite() {
            rate.min(rate_cap)
        } else {
            0.0
        };
    }

    /// Advances one tick and returns the new pose (rad).
    pub fn tick(&mut self) -> Pose {
        if self.plan.together {
            self.tick_line();
        } else {
            for i in 0..6 {
                let (p, v) = approach(
                    self.position[i],
                    self.velocity[i],
                    self.target[i],
                    self.vmax(i),
                    f64::from(self.limits.max_accel[i]),
                    self.dt,
                );
                self.position[i] = p;
                self.velocity[i] = v;
            }
        }
        self.position()
    }

    fn tick_line(&mut self) {
        let (s, r) = approach(
            self.progress,
            self.rate,
            1.0,
            self.rate_cap,
            self.rate_accel,
            self.dt,
        );
        self.progress = s;
        self.rate = r;
        if s >= 1.0 {
            self.position = self.target;
            self.velocity = [0.0; 6];
            return;
        }
        for i in 0..6 {
            let (a, b) = (self.start[i], self.target[i]);
            // Clamped between start and target so rounding never steps past the target.
            let p = (a + s * (b - a)).clamp(a.min(b), a.max(b));
            self.velocity[i] = (p - self.position[i]) / self.dt;
            self.position[i] = p;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const DEG: f32 = PI / 180.0;

    fn within(x: f32, lo: f32, hi: f32) -> bool {
        let slack = 1e-5 * (1.0 + lo.abs().max(hi.abs()));
        x >= lo - slack && x <= hi + slack
    }

    /// Runs to the target, checking the guarantees every tick; returns the ticks taken.
    fn run_checked(m: &mut Motion, max_ticks: usize) -> usize {
        let start = m.position().to_array();
        let target = m.target().to_array();
        let limits = *m.limits();
        let cap = m.plan().speed_cap;
        for n in 1..=max_ticks {
            let before = m.position().to_array();
            let after = m.tick().to_array();
            for i in 0..6 {
                assert!(after[i].is_finite());
                let step = (after[i] - before[i]).abs();
                let vmax = limits.max_speed[i].min(cap);
                assert!(
                    step <= vmax * m.dt() * (1.0 + 1e-4) + 1e-6,
                    "joint {i} stepped {step} > {}",
                    vmax * m.dt()
                );
                let (lo, hi) = (start[i].min(target[i]), start[i].max(target[i]));
                assert!(
                    within(after[i], lo, hi),
                    "joint {i} left [{lo}, {hi}]: {}",
                    after[i]
                );
                // Monotone towards the target.
                let toward = (target[i] - before[i]) * (after[i] - before[i]);
                assert!(toward >= -1e-9, "joint {i} moved away");
            }
            if m.is_settled() {
                assert_eq!(m.position().to_array(), target);
                return n;
            }
        }
        panic!("not settled after {max_ticks} ticks");
    }

    #[test]
    fn chase_moves_at_the_limit_and_lands_exactly() {
        let mut m = Motion::new(
            Pose::from_array([0.0; 6]),
            Limits::uniform_degrees(90.0),
            TICK_HZ,
        )
        .unwrap();
        let target = [10.0 * DEG, -20.0 * DEG, 0.0, 90.0 * DEG, 0.5 * DEG, 0.0];
        m.set_target(Pose::from_array(target), Plan::chase())
            .unwrap();
        // 90°/s at 50 Hz is 1.8° per tick: 90° takes 50 ticks.
        let p = m.tick().to_array();
        assert!((p[0] - 1.8 * DEG).abs() < 1e-6);
        assert_eq!(p[4], 0.5 * DEG, "a short move lands in one tick");
        let n = run_checked(&mut m, 100);
        assert_eq!(n, 49);
    }

    #[test]
    fn together_arrives_on_one_tick() {
        let mut m = Motion::new(
            Pose::from_array([0.0; 6]),
            Limits::uniform_degrees(90.0),
            TICK_HZ,
        )
        .unwrap();
        let target = [90.0 * DEG, -45.0 * DEG, 9.0 * DEG, 0.0, 0.0, 30.0 * DEG];
        m.set_target(Pose::from_array(target), Plan::together())
            .unwrap();
        let mut ticks = 0;
        while !m.is_settled() {
            let p = m.tick().to_array();
            ticks += 1;
            std::eprintln!(
                "{ticks} progress {} rate {} cap {}",
                m.progress,
                m.rate,
                m.rate_cap
            );
            // Every joint at the same fraction of its way.
            let s = p[0] / target[0];
            for i in [1, 2, 5] {
                assert!((p[i] / target[i] - s).abs() < 1e-5, "joint {i} out of step");
            }
        }
        std::eprintln!("progress {} rate {} cap {}", m.progress, m.rate, m.rate_cap);
        assert_eq!(ticks, 50);
        assert_eq!(m.position().to_array(), target);
    }

    #[test]
    fn min_duration_and_speed_cap_slow_it_down() {
        let mut m = Motion::new(
            Pose::from_array([0.0; 6]),
            Limits::uniform_degrees(90.0),
            TICK_HZ,
        )
        .unwrap();
        let target = [9.0 * DEG, 0.0, 0.0, 0.0, 0.0, 0.0];
        m.set_target(
            Pose::from_array(target),
            Plan::together().with_min_duration(2.0),
        )
        .unwrap();
        assert_eq!(run_checked(&mut m, 200), 100);
        m.set_target(
            Pose::from_array([0.0; 6]),
            Plan::chase().with_speed_cap(9.0 * DEG),
        )
        .unwrap();
        assert_eq!(run_checked(&mut m, 200), 50);
    }

    #[test]
    fn acceleration_ramps_and_brakes() {
        let limits = Limits::uniform_degrees(90.0).with_accel([180.0 * DEG; 6]);
        let mut m = Motion::new(Pose::from_array([0.0; 6]), limits, TICK_HZ).unwrap();
        m.set_target(
            Pose::from_array([90.0 * DEG, 0.0, 0.0, 0.0, 0.0, 0.0]),
            Plan::chase(),
        )
        .unwrap();
        let mut last_v = 0.0f32;
        let mut peak = 0.0f32;
        for _ in 0..400 {
            m.tick();
            let v = m.velocity()[0];
            if !m.is_settled() {
                assert!(
                    v - last_v <= 180.0 * DEG * m.dt() * (1.0 + 1e-4),
                    "ramp too steep"
                );
            }
            peak = peak.max(v);
            last_v = v;
            if m.is_settled() {
                break;
            }
        }
        assert!(m.is_settled());
        assert!((peak - 90.0 * DEG).abs() < 1e-4, "reaches top speed");
        assert!(last_v == 0.0);
    }

    #[test]
    fn hold_reset_and_bad_input() {
        let mut m = Motion::new(
            Pose::from_array([0.0; 6]),
            Limits::uniform_degrees(90.0),
            TICK_HZ,
        )
        .unwrap();
        m.set_target(Pose::from_array([1.0; 6]), Plan::chase())
            .unwrap();
        m.tick();
        m.hold();
        let here = m.position().to_array();
        m.tick();
        assert_eq!(m.position().to_array(), here);
        assert!(m.is_settled());

        let before = m;
        let mut nan = [0.0; 6];
        nan[3] = f32::NAN;
        assert_eq!(
            m.set_target(Pose::from_array(nan), Plan::chase()),
            Err(MotionError::NotFinite {
                joint: Joint::WristPitch
            })
        );
        assert_eq!(
            m.set_target(
                Pose::from_array([0.0; 6]),
                Plan::together().with_min_duration(f32::NAN)
            ),
            Err(MotionError::InvalidPlan)
        );
        assert_eq!(
            m.set_target(
                Pose::from_array([0.0; 6]),
                Plan::chase().with_speed_cap(0.0)
            ),
            Err(MotionError::InvalidPlan)
        );
        assert!(m.reset(Pose::from_array([f32::INFINITY; 6])).is_err());
        assert_eq!(m, before, "refused input changes nothing");

        let mut bad = Limits::uniform_degrees(90.0);
        bad.max_speed[2] = f32::INFINITY;
        assert_eq!(
            m.set_limits(bad),
            Err(MotionError::InvalidSpeed {
                joint: Joint::Elbow
            })
        );
        assert!(
            Motion::new(
                Pose::from_array([0.0; 6]),
                Limits::uniform_degrees(0.0),
                TICK_HZ
            )
            .is_err()
        );
        assert!(
            Motion::new(
                Pose::from_array([0.0; 6]),
                Limits::uniform_degrees(90.0),
                0.0
            )
            .is_err()
        );
        let no_accel = Limits::uniform_degrees(90.0).with_accel([f32::NAN; 6]);
        assert!(no_accel.validate().is_err());

        m.reset(Pose::from_array([0.5; 6])).unwrap();
        assert_eq!(m.position().to_array(), [0.5; 6]);
        assert!(m.is_settled());
    }

    #[test]
    fn deterministic() {
        let run = || {
            let limits = Limits::uniform_degrees(75.0).with_accel([3.0; 6]);
            let mut m = Motion::new(Pose::from_array([0.1; 6]), limits, TICK_HZ).unwrap();
            m.set_target(
                Pose::from_array([1.0, -1.0, 0.3, 0.0, 2.0, -0.2]),
                Plan::together(),
            )
            .unwrap();
            let mut trace = [[0.0f32; 6]; 64];
            for t in &mut trace {
                *t = m.tick().to_array();
            }
            trace
        };
        assert_eq!(run(), run());
    }

    fn angles() -> impl Strategy<Value = [f32; 6]> {
        proptest::array::uniform6(-3.2f32..3.2)
    }

    fn limits() -> impl Strategy<Value = Limits> {
        (
            proptest::array::uniform6(0.05f32..20.0),
            proptest::option::of(proptest::array::uniform6(0.1f32..200.0)),
        )
            .prop_map(|(v, a)| {
                let l = Limits::from_speeds(v);
                match a {
                    Some(a) => l.with_accel(a),
                    None => l,
                }
            })
    }

    /// An upper bound on ticks: the slowest joint at its top speed, plus ramp time.
    fn bound(start: [f32; 6], target: [f32; 6], l: &Limits, plan: &Plan) -> usize {
        let mut t = 0.0f32;
        for i in 0..6 {
            let v = l.max_speed[i].min(plan.speed_cap);
            let d = (target[i] - start[i]).abs();
            let a = l.max_accel[i];
            let ramp = if a.is_finite() {
                2.0 * v / a + 2.0 * sqrt(d / a)
            } else {
                0.0
            };
            t = t.max(d / v + ramp);
        }
        let t = t.max(plan.min_duration_s);
        // Six joints can set the pace in turn in a together move; allow generous slack.
        (t * TICK_HZ * 1.5) as usize + 20
    }

    proptest! {
        #[test]
        fn any_move_respects_the_guarantees(
            start in angles(),
            target in angles(),
            limits in limits(),
            together in any::<bool>(),
            duration in 0.0f32..3.0,
            cap in proptest::option::of(0.1f32..10.0),
        ) {
            let mut m = Motion::new(Pose::from_array(start), limits, TICK_HZ).unwrap();
            let mut plan = if together { Plan::together() } else { Plan::chase() };
            plan = plan.with_min_duration(duration);
            if let Some(c) = cap {
                plan = plan.with_speed_cap(c);
            }
            m.set_target(Pose::from_array(target), plan).unwrap();
            let n = bound(start, target, &limits, &plan);
            run_checked(&mut m, n);
        }

        #[test]
        fn retargeting_mid_move_never_breaks_the_speed_limit(
            start in angles(),
            targets in proptest::collection::vec((angles(), any::<bool>()), 1..6),
            limits in limits(),
            hops in proptest::collection::vec(1usize..30, 6),
        ) {
            let mut m = Motion::new(Pose::from_array(start), limits, TICK_HZ).unwrap();
            for ((target, together), ticks) in targets.iter().zip(hops) {
                let plan = if *together { Plan::together() } else { Plan::chase() };
                m.set_target(Pose::from_array(*target), plan).unwrap();
                for _ in 0..ticks {
                    let before = m.position().to_array();
                    let after = m.tick().to_array();
                    for i in 0..6 {
                        let step = (after[i] - before[i]).abs();
                        prop_assert!(step <= limits.max_speed[i] * m.dt() * (1.0 + 1e-4) + 1e-6);
                        let lo = before[i].min(target[i]);
                        let hi = before[i].max(target[i]);
                        prop_assert!(within(after[i], lo, hi), "passed the target");
                    }
                }
            }
        }
    }
}
