//! Playing a program: ik-core plans it (every waypoint and move checked before anything moves,
//! the safe start's slow move from wherever the arm is), and [`Player`] samples the one
//! [`Trajectory`] at the page's clock. Pause, step to the next waypoint, loop and a speed scale
//! (at most 1: ik-core's [`Trajectory::with_speed_scale`]); a halt pauses it and only the
//! person's Play goes on. Each plan's tool-tip path ([`tip_path`]) is sampled once, when it is
//! planned, for the 3D view to draw.

use std::sync::Arc;

use ik_core::motion::TICK_HZ;
use ik_core::program::file::{Program, ProgramError};
use ik_core::program::{Phase, Sample, Trajectory};
use ik_core::{Arm, Pose};

/// The longest wall-clock gap one tick moves the program on (s): a tab brought back from the
/// background continues slowly rather than leaping.
pub const MAX_TICK_S: f32 = 0.1;

/// The most points a plan's drawn path has: one per 50 Hz tick (40 s of motion) before it is
/// thinned. At 40 bytes a vertex and two vertices a line, 160 KB on the GPU at most.
pub const PATH_POINTS: usize = 2_000;

/// The tool tip's path along `trajectory` (cm), start to end: its tip at every tick (20 ms), or
/// at every n-th tick with n as small as keeps it to `cap` points; the end is always in it. A
/// point that is not finite is left out. `cap` 0 gives none, 1 only the end.
#[must_use]
pub fn tip_path(trajectory: &Trajectory, cap: usize) -> Vec<[f32; 3]> {
    let Some(room) = cap.checked_sub(1) else {
        return Vec::new();
    };
    let ticks = trajectory.ticks();
    // Ticks 0, n, 2n, … before the last: ceil(ticks / n) ≤ room of them, then the end.
    let stride = ticks.div_ceil(room.max(1)).max(1);
    let before_end = if room == 0 { 0..0 } else { 0..ticks };
    let every = before_end.step_by(stride);
    let mut path = Vec::with_capacity(every.len() + 1);
    let times = every
        .map(|k| k as f32 / TICK_HZ)
        .chain([trajectory.duration_s()]);
    for t_s in times {
        let tip = trajectory.sample(t_s).tip;
        if tip.iter().all(|v| v.is_finite()) {
            path.push(tip);
        }
    }
    path
}

/// Why a program will not run: ik-core's words, and the waypoint they are about (0-based), when
/// one is.
#[derive(Clone, Debug, PartialEq)]
pub struct Refusal {
    /// The first bad waypoint, if the problem is one.
    pub waypoint: Option<usize>,
    /// What is wrong and what to do.
    pub text: String,
}

impl Refusal {
    fn of(e: &ProgramError) -> Self {
        let waypoint = match e {
            ProgramError::Infeasible { error, .. } => Some(error.waypoint),
            ProgramError::Waypoint { index, .. } => Some(*index),
            _ => None,
        };
        Self {
            waypoint,
            text: e.to_string(),
        }
    }
}

impl core::fmt::Display for Refusal {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(&self.text)
    }
}

/// Where a run is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlayState {
    /// Moving.
    Playing,
    /// Held where it is until Play or Step.
    Paused,
    /// At the last waypoint, done (not looping).
    Finished,
}

/// A planned program being played.
#[derive(Clone, Debug)]
pub struct Player {
    arm: Arm,
    program: Program,
    trajectory: Trajectory,
    /// The plan's tool-tip path ([`tip_path`]), sampled once per plan and shared with the view.
    path: Arc<[[f32; 3]]>,
    /// Time into the run (s, at the speed scale).
    t_s: f32,
    state: PlayState,
    looping: bool,
    /// A step's end: where the run pauses again (s, at the speed scale).
    step_until: Option<f32>,
    /// How many times a loop has started again.
    laps: u32,
}

impl Player {
    /// `program` planned on `arm` from `from` (the pose the arm is in), paused at its start.
    ///
    /// # Errors
    /// ik-core's words for the first waypoint that cannot be reached and why, or a speed scale
    /// outside (0, 1].
    pub fn plan(arm: &Arm, program: Program, from: Pose, scale: f32) -> Result<Self, Refusal> {
        let trajectory = program
            .plan(arm, from)
            .map_err(|e| Refusal::of(&e))?
            .with_speed_scale(scale)
            .map_err(|e| Refusal {
                waypoint: None,
                text: e.to_string(),
            })?;
        let path = Arc::from(tip_path(&trajectory, PATH_POINTS));
        Ok(Self {
            arm: *arm,
            program,
            trajectory,
            path,
            t_s: 0.0,
            state: PlayState::Paused,
            looping: false,
            step_until: None,
            laps: 0,
        })
    }

    /// The trajectory played.
    #[must_use]
    pub fn trajectory(&self) -> &Trajectory {
        &self.trajectory
    }

    /// The plan's tool-tip path (cm): the same list until the next plan (a loop's new lap, or a
    /// finished run played again), so a pointer comparison tells a new plan.
    #[must_use]
    pub fn path(&self) -> &Arc<[[f32; 3]]> {
        &self.path
    }

    /// Where the run is.
    #[must_use]
    pub fn state(&self) -> PlayState {
        self.state
    }

    /// The sample now: the pose, the tip, the waypoint and the phase.
    #[must_use]
    pub fn sample(&self) -> Sample {
        self.trajectory.sample(self.t_s)
    }

    /// The waypoint being reached or stayed at: on a segment's end, the one just arrived at.
    #[must_use]
    pub fn waypoint(&self) -> usize {
        self.trajectory.sample((self.t_s - 1e-4).max(0.0)).waypoint
    }

    /// The pose now.
    #[must_use]
    pub fn pose(&self) -> Pose {
        self.sample().pose
    }

    /// Time into the run and its length (s, at the speed scale).
    #[must_use]
    pub fn progress(&self) -> (f32, f32) {
        (self.t_s, self.trajectory.duration_s())
    }

    /// How many times the loop has started over.
    #[must_use]
    pub fn laps(&self) -> u32 {
        self.laps
    }

    /// Whether the run starts over at its end.
    #[must_use]
    pub fn looping(&self) -> bool {
        self.looping
    }

    /// Sets whether the run starts over at its end.
    pub fn set_looping(&mut self, looping: bool) {
        self.looping = looping;
    }

    /// Plays on (from a pause, or again from a finished run's start: a new plan from the last
    /// waypoint, so the safe start brings the arm back slowly).
    ///
    /// # Errors
    /// ik-core's words when the new plan is refused; the player is then as it was.
    pub fn play(&mut self) -> Result<(), Refusal> {
        if self.state == PlayState::Finished {
            self.start_over()?;
        }
        self.step_until = None;
        self.state = PlayState::Playing;
        Ok(())
    }

    /// Holds where it is.
    pub fn pause(&mut self) {
        if self.state == PlayState::Playing {
            self.state = PlayState::Paused;
        }
        self.step_until = None;
    }

    /// Plays on to the next arrival at a waypoint, then pauses.
    ///
    /// # Errors
    /// As [`Player::play`].
    pub fn step(&mut self) -> Result<(), Refusal> {
        if self.state == PlayState::Finished {
            self.start_over()?;
        }
        let scale = self.trajectory.speed_scale();
        let now = self.t_s * scale;
        let end = self
            .trajectory
            .segments()
            .iter()
            .find(|s| s.phase != Phase::Dwell && s.end_s() > now + 1e-4)
            .map_or(self.trajectory.program_duration_s(), |s| s.end_s());
        self.step_until = Some(end / scale);
        self.state = PlayState::Playing;
        Ok(())
    }

    /// Runs at `scale` times the program's speed from now on, where it is.
    ///
    /// # Errors
    /// ik-core's words for a scale outside (0, 1]; nothing changes.
    pub fn set_scale(&mut self, scale: f32) -> Result<(), String> {
        let old = self.trajectory.speed_scale();
        let trajectory = self
            .trajectory
            .clone()
            .with_speed_scale(scale)
            .map_err(|e| e.to_string())?;
        // The same moment of the program, at the new pace.
        self.t_s = self.t_s * old / scale;
        self.step_until = self.step_until.map(|u| u * old / scale);
        self.trajectory = trajectory;
        Ok(())
    }

    /// Moves the run on by `seconds` of wall time (at most [`MAX_TICK_S`]).
    ///
    /// # Errors
    /// ik-core's words when a loop's new plan is refused; the run is then finished where it is.
    pub fn tick(&mut self, seconds: f32) -> Result<(), Refusal> {
        if self.state != PlayState::Playing {
            return Ok(());
        }
        let dt = if seconds.is_finite() {
            seconds.clamp(0.0, MAX_TICK_S)
        } else {
            0.0
        };
        self.t_s += dt;
        if let Some(until) = self.step_until
            && self.t_s >= until
        {
            self.t_s = until;
            self.step_until = None;
            self.state = PlayState::Paused;
        }
        let duration = self.trajectory.duration_s();
        if self.t_s >= duration {
            self.t_s = duration;
            self.state = PlayState::Finished;
            self.step_until = None;
            if self.looping {
                self.start_over()?;
                self.laps += 1;
                self.state = PlayState::Playing;
            }
        }
        Ok(())
    }

    /// A new plan from where the arm is now, at the same scale, at its start.
    fn start_over(&mut self) -> Result<(), Refusal> {
        let scale = self.trajectory.speed_scale();
        let next = Self::plan(&self.arm, self.program.clone(), self.pose(), scale)?;
        self.trajectory = next.trajectory;
        self.path = next.path;
        self.t_s = 0.0;
        self.step_until = None;
        Ok(())
    }
}
