//! One piece of a planned trajectory and its evaluation at a time: pure, `no_std`, no allocation,
//! so the page's frame, the CLI's samples and (later) the firmware's tick compute the same pose.

use crate::error::IkError;
use crate::joints::{Joints, Pose};
use crate::kinematics::inverse::Solver;
use crate::kinematics::target::{Branch, PitchPolicy, Target};
use crate::math::wrap_angle;

use super::profile::Trapezoid;

/// What a segment is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Phase {
    /// The slow joint move from where the arm was to the first waypoint.
    SafeStart,
    /// The move from the previous waypoint to this one.
    #[default]
    Move,
    /// Staying at a waypoint.
    Dwell,
}

/// A straight line of the tool tip, with the IK branch it stays on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line {
    /// Where the tip starts (cm).
    pub from: [f32; 3],
    /// Where it ends (cm).
    pub to: [f32; 3],
    /// The tool pitch at the start (rad); it turns evenly, the short way, to `pitch_to`.
    pub pitch_from: f32,
    /// The tool pitch at the end (rad).
    pub pitch_to: f32,
    /// Whether the pitch may leave the even turn where a joint limit needs it to (the line's
    /// waypoint asked for auto pitch): each point then takes the in-limit pitch nearest it, as
    /// [`PitchPolicy::Auto`] does. Otherwise the pitch turns evenly, exactly.
    pub pitch_free: bool,
    /// The IK branch every point is solved on (the planner checked that it holds the whole way).
    pub branch: Branch,
}

impl Line {
    /// The tip position (cm) and the evenly turning tool pitch (rad) a fraction `s` (0–1) of the
    /// way along.
    #[must_use]
    pub fn point(&self, s: f32) -> ([f32; 3], f32) {
        let p = core::array::from_fn(|i| lerp(self.from[i], self.to[i], s));
        let turn = wrap_angle(self.pitch_to - self.pitch_from);
        (p, self.pitch_from + s * turn)
    }

    /// The IK target a fraction `s` of the way along: the point, and its pitch fixed or preferred
    /// ([`Line::pitch_free`]).
    #[must_use]
    pub fn target(&self, s: f32) -> Target {
        let (p, pitch) = self.point(s);
        let policy = if self.pitch_free {
            PitchPolicy::Auto { preferred: pitch }
        } else {
            PitchPolicy::Fixed(pitch)
        };
        Target::new(p[0], p[1], p[2]).with_pitch(policy)
    }

    /// Length (cm).
    #[must_use]
    pub fn length(&self) -> f32 {
        let d: [f32; 3] = core::array::from_fn(|i| self.to[i] - self.from[i]);
        crate::math::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    }

    /// The active joints a fraction `s` of the way along, on [`Line::branch`] (the base yaw near
    /// `near`'s where the tip is on the base axis), or why that branch cannot take the point. The
    /// sampler and the planner's check both call this: what was checked is what runs.
    ///
    /// # Errors
    /// The [`IkError`]: out of reach, or the branch's pose outside a joint limit.
    pub fn joints_at(&self, solver: &Solver, s: f32, near: &Joints) -> Result<Joints, IkError> {
        let candidate = *solver
            .solutions_near(self.target(s), near)?
            .branch(self.branch);
        match candidate.limit_error {
            None => Ok(candidate.solution.joints),
            Some(e) => Err(e),
        }
    }
}

/// How a segment's pose changes with its progress.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Path {
    /// Every joint from `from` to `to` in proportion (a straight line in joint space).
    Joint,
    /// The tool tip along a straight line; wrist roll and gripper in proportion.
    Line(Line),
    /// Staying at `from`.
    #[default]
    Hold,
}

/// One move or dwell of a trajectory, rest to rest.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Segment {
    /// When it starts, from the start of the trajectory (s); always a whole number of ticks.
    pub start_s: f32,
    /// How its progress runs in time (a whole number of ticks long).
    pub profile: Trapezoid,
    /// The pose it starts from (rad).
    pub from: Pose,
    /// The pose it ends at (rad).
    pub to: Pose,
    /// The way between them.
    pub path: Path,
    /// The waypoint (index in the program) it moves to or stays at.
    pub waypoint: usize,
    /// What it is for.
    pub phase: Phase,
}

impl Segment {
    /// How long it lasts (s).
    #[must_use]
    pub const fn duration_s(&self) -> f32 {
        self.profile.duration()
    }

    /// When it ends (s from the start of the trajectory).
    #[must_use]
    pub fn end_s(&self) -> f32 {
        self.start_s + self.profile.duration()
    }

    /// The pose `t` seconds into the segment (clamped to it): exactly `from` at its start and
    /// `to` at its end.
    #[must_use]
    pub fn pose_at(&self, solver: &Solver, t: f32) -> Pose {
        let s = self.profile.progress(t);
        self.pose_at_progress(solver, s)
    }

    /// The pose a fraction `s` (0–1) of the way along.
    #[must_use]
    pub fn pose_at_progress(&self, solver: &Solver, s: f32) -> Pose {
        if s <= 0.0 {
            return self.from;
        }
        if s >= 1.0 {
            return self.to;
        }
        let joint_space = lerp_pose(self.from, self.to, s);
        match self.path {
            Path::Hold => self.from,
            Path::Joint => joint_space,
            // Solved near the joint-space blend, so even an unchecked line takes the pose nearest
            // the straight joint move; off the branch (never on a planned line) it falls back to it.
            Path::Line(line) => match line.joints_at(solver, s, &joint_space.joints) {
                Ok(joints) => joint_space.with_joints(joints),
                Err(_) => joint_space,
            },
        }
    }
}

fn lerp(a: f32, b: f32, s: f32) -> f32 {
    a + s * (b - a)
}

/// `a` to `b` in proportion `s`, joint by joint.
#[must_use]
pub fn lerp_pose(a: Pose, b: Pose, s: f32) -> Pose {
    let (a, b) = (a.to_array(), b.to_array());
    Pose::from_array(core::array::from_fn(|i| lerp(a[i], b[i], s)))
}

/// Which of `segments` (in time order, as the planner writes them) runs at `t` seconds: the last
/// one starting at or before `t`; the first before it starts. A binary search: no allocation,
/// `O(log n)`.
#[must_use]
pub fn segment_at(segments: &[Segment], t: f32) -> usize {
    segments
        .partition_point(|s| s.start_s <= t)
        .saturating_sub(1)
}

/// The pose of a planned trajectory (`segments`, in time order) at `t` seconds from its start,
/// and the index of the segment running then: the first segment's start pose before it, the last
/// one's end pose after it; `None` for no segments.
#[must_use]
pub fn pose_at(solver: &Solver, segments: &[Segment], t: f32) -> Option<(usize, Pose)> {
    let index = segment_at(segments, t);
    let segment = segments.get(index)?;
    Some((index, segment.pose_at(solver, t - segment.start_s)))
}
