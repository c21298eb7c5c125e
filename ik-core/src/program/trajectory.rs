//! A planned program held whole (`std`): its segments, a speed scale, and samples at any time or
//! at every tick.

use std::vec;
use std::vec::Vec;

use core::fmt;

use crate::arm::Arm;
use crate::joints::Pose;
use crate::kinematics::inverse::Solver;
use crate::motion::TICK_HZ;

use super::error::PlanError;
use super::plan::{plan_into, segments_needed};
use super::segment::{Phase, Segment, pose_at};
use super::waypoint::{PlanLimits, Waypoint};

/// The arm's pose at one moment of a trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time from the start of the run (s), at the run's speed scale.
    pub t_s: f32,
    /// All six joints (rad).
    pub pose: Pose,
    /// The tool tip (cm), by forward kinematics.
    pub tip: [f32; 3],
    /// The segment running (index in [`Trajectory::segments`]).
    pub segment: usize,
    /// The waypoint it moves to or stays at.
    pub waypoint: usize,
    /// What the segment is for.
    pub phase: Phase,
}

/// A speed scale outside (0, 1].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedScaleError {
    /// The scale asked for.
    pub scale: f32,
}

impl fmt::Display for SpeedScaleError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "speed scale {} is not usable; give a number above 0 and at most 1 (1 runs at the program's limits, 0.5 at half speed; raise the limits in the program to go faster)",
            self.scale
        )
    }
}

impl std::error::Error for SpeedScaleError {}

/// A program planned from a starting pose: checked, timed, ready to sample.
#[derive(Clone, Debug)]
pub struct Trajectory {
    solver: Solver,
    segments: Vec<Segment>,
    speed_scale: f32,
}

impl Trajectory {
    /// Plans `waypoints` on `arm` from `current`, the pose the arm is in now (see
    /// [`plan_into`]).
    ///
    /// # Errors
    /// [`PlanError`] for the first waypoint that cannot be reached, and why.
    pub fn plan(
        arm: &Arm,
        limits: &PlanLimits,
        current: Pose,
        waypoints: &[Waypoint],
    ) -> Result<Self, PlanError> {
        let solver = Solver::new(arm);
        let mut segments = vec![Segment::default(); segments_needed(waypoints.len())];
        let n = plan_into(&solver, limits, current, waypoints, &mut segments)?;
        segments.truncate(n);
        Ok(Self {
            solver,
            segments,
            speed_scale: 1.0,
        })
    }

    /// The segments, in time order (times at speed scale 1).
    #[must_use]
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// The solver the line segments are evaluated with.
    #[must_use]
    pub fn solver(&self) -> &Solver {
        &self.solver
    }

    /// How long the program takes at full speed (s).
    #[must_use]
    pub fn program_duration_s(&self) -> f32 {
        self.segments.last().map_or(0.0, Segment::end_s)
    }

    /// How long a run takes at the speed scale (s).
    #[must_use]
    pub fn duration_s(&self) -> f32 {
        self.program_duration_s() / self.speed_scale
    }

    /// The speed scale (0–1]: 1 at the program's limits.
    #[must_use]
    pub fn speed_scale(&self) -> f32 {
        self.speed_scale
    }

    /// The same trajectory run at `scale` times its speed: every speed falls by `scale` and every
    /// acceleration by `scale²`.
    ///
    /// # Errors
    /// [`SpeedScaleError`] unless `0 < scale ≤ 1`.
    pub fn with_speed_scale(mut self, scale: f32) -> Result<Self, SpeedScaleError> {
        if !(scale > 0.0 && scale <= 1.0) {
            return Err(SpeedScaleError { scale });
        }
        self.speed_scale = scale;
        Ok(self)
    }

    /// The pose `t_s` seconds into a run (at the speed scale); the start pose before, the last
    /// waypoint's after.
    #[must_use]
    pub fn sample(&self, t_s: f32) -> Sample {
        let program_t = t_s * self.speed_scale;
        let (segment, pose) =
            pose_at(&self.solver, &self.segments, program_t).unwrap_or((0, Pose::default()));
        let (waypoint, phase) = self
            .segments
            .get(segment)
            .map_or((0, Phase::Move), |s| (s.waypoint, s.phase));
        Sample {
            t_s,
            pose,
            tip: self.solver.arm().tip(&pose.joints),
            segment,
            waypoint,
            phase,
        }
    }

    /// How many ticks at [`TICK_HZ`] a run lasts (rounded up); [`Trajectory::samples`] gives one
    /// more, the start included.
    #[must_use]
    pub fn ticks(&self) -> usize {
        let exact = self.duration_s() * TICK_HZ;
        // A run at speed scale 1 is a whole number of ticks; the small slack keeps f32 error in
        // the sum from adding one.
        let whole = exact as usize;
        if (whole as f32) < exact - 1e-3 {
            whole + 1
        } else {
            whole
        }
    }

    /// A sample at every tick of a run, from 0 to its end: `ticks() + 1` of them.
    pub fn samples(&self) -> impl Iterator<Item = Sample> + '_ {
        (0..=self.ticks()).map(|k| self.sample(k as f32 / TICK_HZ))
    }
}
