//! The planner: waypoints in, checked and timed segments out, into a buffer the caller gives
//! (`no_std`, no allocation), or into a [`super::Trajectory`] with `std`.

use crate::arm::Arm;
use crate::joints::{Joint, Joints, Pose};
use crate::kinematics::inverse::Solver;
use crate::kinematics::target::{Branch, PitchPolicy, Target};
use crate::math::{PI, sqrt};
use crate::motion::{Limits, TICK_HZ};

use super::error::{Location, PlanError, Problem};
use super::profile::Trapezoid;
use super::segment::{Line, Path, Phase, Segment, lerp_pose};
use super::waypoint::{Goal, MoveKind, PlanLimits, Waypoint};

/// The table's height (cm): no frame of the arm may go below it.
pub const TABLE_Z_CM: f32 = 0.0;

/// Slack on the table check (cm): the base frame sits on the table, and rounding must not refuse
/// a wrist laid exactly on it.
pub const TABLE_SLACK_CM: f32 = 1e-3;

/// Spacing of the points a straight line is checked at (cm). Every point of it is solved by IK
/// and checked (reach, limits, branch, jump, table); between two of them the tip moves at most
/// this far.
pub const LINE_CHECK_STEP_CM: f32 = 0.1;

/// The largest change of any joint between two neighbouring check points of a line (rad, 3°).
/// More is a jump, not a motion: at 0.1 cm spacing it allows a line to pass the base axis no
/// nearer than about 2 cm.
pub const MAX_LINE_JOINT_STEP: f32 = 3.0 * PI / 180.0;

/// Spacing of the poses a joint move is checked at for the table (rad, 0.25°, on the joint that
/// turns furthest): a point 50 cm out moves at most about 0.2 cm between two of them.
pub const JOINT_CHECK_STEP: f32 = 0.25 * PI / 180.0;

/// Most check points per move: a line or joint move is never checked more finely than this.
pub const MAX_CHECK_POINTS: usize = 20_000;

/// How far (rad) a pose may differ from IK's own solution at its tip and still be on that branch
/// (f32 IK near a straight elbow is ill-conditioned to about 6e-4 rad, see
/// [`crate::arm::LIMIT_SLACK`]).
const SAME_POSE: f32 = 2e-3;

/// How many times a line's timing is slowed to meet the limits on the 50 Hz samples before the
/// planner gives up on it.
const RETIMES: usize = 8;

/// Frame names for messages, in [`crate::Chain::frames`] order.
const FRAME_NAMES: [&str; 5] = ["base", "shoulder", "elbow", "wrist", "tool tip"];

/// Segments a program of `waypoints` waypoints needs at most: the safe start, then a move and a
/// dwell per waypoint.
#[must_use]
pub const fn segments_needed(waypoints: usize) -> usize {
    1 + 2 * waypoints
}

/// Plans a program from `current` (the arm's pose now) into `out`, and returns how many segments
/// it wrote. Every waypoint is solved, every move checked along its whole path and timed before
/// anything is written for a run: the first problem found is returned instead.
///
/// # Errors
/// [`PlanError`]: the waypoint, where, and why.
pub fn plan_into(
    solver: &Solver,
    limits: &PlanLimits,
    current: Pose,
    waypoints: &[Waypoint],
    out: &mut [Segment],
) -> Result<usize, PlanError> {
    let setup = |problem| PlanError {
        waypoint: 0,
        location: Location::Setup,
        problem,
    };
    if waypoints.is_empty() {
        return Err(setup(Problem::NoWaypoints));
    }
    if !limits.is_valid() {
        return Err(setup(Problem::InvalidLimits));
    }
    if !current.is_finite() {
        return Err(setup(Problem::StartNotFinite));
    }
    let needed = segments_needed(waypoints.len());
    if out.len() < needed {
        return Err(setup(Problem::Capacity { needed }));
    }
    let planner = Planner { solver, limits };
    let mut writer = Writer {
        out,
        count: 0,
        ticks: 0,
    };
    let mut here = current;
    let mut held = solver.arm().home;
    for (index, waypoint) in waypoints.iter().enumerate() {
        let fail = |location, problem| PlanError {
            waypoint: index,
            location,
            problem,
        };
        let pose = planner
            .resolve(waypoint, &here, &held)
            .map_err(|p| fail(Location::Waypoint, p))?;
        if let Some(p) = planner.below_table(&pose.joints) {
            return Err(fail(Location::Waypoint, p));
        }
        let (kind, phase, joint_limits) = if index == 0 {
            (MoveKind::Joint, Phase::SafeStart, limits.safe_start())
        } else {
            (waypoint.kind, Phase::Move, limits.joints)
        };
        let moved = match kind {
            MoveKind::Joint => planner.joint_move(&here, &pose, &joint_limits),
            MoveKind::Line => {
                let pitch_free = matches!(
                    waypoint.goal,
                    Goal::Tip { target, .. } if matches!(target.pitch, PitchPolicy::Auto { .. })
                );
                planner.line_move(&here, &pose, pitch_free)
            }
        }
        .map_err(|(fraction, point, problem)| {
            fail(
                Location::Path {
                    kind,
                    fraction,
                    point,
                },
                problem,
            )
        })?;
        if let Some((path, profile)) = moved {
            writer.push(here, pose, path, profile, index, phase);
        }
        if waypoint.dwell_s > 0.0 {
            let profile = Trapezoid::hold(waypoint.dwell_s);
            writer.push(pose, pose, Path::Hold, profile, index, Phase::Dwell);
        }
        here = pose;
        held = pose;
    }
    Ok(writer.count)
}

/// Appends segments one after another, each starting on a whole tick.
struct Writer<'a> {
    out: &'a mut [Segment],
    count: usize,
    ticks: u32,
}

impl Writer<'_> {
    fn push(
        &mut self,
        from: Pose,
        to: Pose,
        path: Path,
        profile: Trapezoid,
        waypoint: usize,
        phase: Phase,
    ) {
        // The capacity was checked against `segments_needed` before planning began.
        if let Some(slot) = self.out.get_mut(self.count) {
            *slot = Segment {
                start_s: self.ticks as f32 / TICK_HZ,
                profile,
                from,
                to,
                path,
                waypoint,
                phase,
            };
            self.count += 1;
            // Profiles are whole ticks long: rounding only removes the f32 error.
            self.ticks += (profile.duration() * TICK_HZ + 0.5) as u32;
        }
    }
}

/// A move's problem: how far along it (0–1) it was found, and the tool tip there (cm).
type MoveError = (f32, [f32; 3], Problem);

/// A planned move: its path and profile, or nothing for a move that goes nowhere.
type Moved = Option<(Path, Trapezoid)>;

struct Planner<'a> {
    solver: &'a Solver,
    limits: &'a PlanLimits,
}

impl Planner<'_> {
    fn arm(&self) -> &Arm {
        self.solver.arm()
    }

    /// The six angles a waypoint asks for, solved near `here`, wrist roll and gripper kept from
    /// `held` unless given, inside the limits.
    fn resolve(&self, waypoint: &Waypoint, here: &Pose, held: &Pose) -> Result<Pose, Problem> {
        let pose = match waypoint.goal {
            Goal::Tip {
                target,
                wrist_roll,
                gripper,
            } => {
                let solution = self
                    .solver
                    .solve_near(target, &here.joints)
                    .map_err(Problem::Ik)?;
                Pose::new(
                    solution.joints,
                    wrist_roll.unwrap_or(held.wrist_roll),
                    gripper.unwrap_or(held.gripper),
                )
            }
            Goal::Pose(pose) => pose,
        };
        if !pose.is_finite() {
            return Err(Problem::Ik(crate::IkError::NotFinite));
        }
        self.arm().check_limits(&pose).map_err(Problem::Ik)
    }

    /// The first frame of `joints` below the table, if any.
    fn below_table(&self, joints: &Joints) -> Option<Problem> {
        let frames = self.arm().forward(joints).frames();
        frames
            .iter()
            .zip(FRAME_NAMES)
            .find(|(f, _)| f.origin.z < TABLE_Z_CM - TABLE_SLACK_CM)
            .map(|(f, frame)| Problem::Table {
                frame,
                z_cm: f.origin.z - TABLE_Z_CM,
            })
    }

    /// A joint-space move: the fastest trapezoid under every joint's limits, all joints arriving
    /// together, checked for the table along the way. Both ends are inside the (box-shaped) joint
    /// limits, so every pose between them is too. Links are straight between their frames, so a
    /// link is above the table where both its ends are.
    fn joint_move(&self, from: &Pose, to: &Pose, limits: &Limits) -> Result<Moved, MoveError> {
        let (a, b) = (from.to_array(), to.to_array());
        let mut rate = f32::INFINITY;
        let mut accel = f32::INFINITY;
        let mut widest = 0.0f32;
        for i in 0..6 {
            let d = (b[i] - a[i]).abs();
            if d == 0.0 {
                continue;
            }
            rate = rate.min(limits.max_speed[i] / d);
            accel = accel.min(limits.max_accel[i] / d);
            if i < 4 {
                widest = widest.max(d);
            }
        }
        if !rate.is_finite() {
            return Ok(None);
        }
        let n = check_points(widest / JOINT_CHECK_STEP);
        for k in 0..=n {
            let s = k as f32 / n as f32;
            let joints = lerp_pose(*from, *to, s).joints;
            if let Some(Problem::Table { frame, z_cm }) = self.below_table(&joints) {
                // Refused where it first goes under; the depth is the deepest the move would go.
                let index = FRAME_NAMES.iter().position(|f| *f == frame).unwrap_or(4);
                let deepest = (k..=n)
                    .map(|m| {
                        let later = lerp_pose(*from, *to, m as f32 / n as f32).joints;
                        self.arm().forward(&later).frames()[index].origin.z - TABLE_Z_CM
                    })
                    .fold(z_cm, f32::min);
                let problem = Problem::Table {
                    frame,
                    z_cm: deepest,
                };
                return Err((s, self.arm().tip(&joints), problem));
            }
        }
        Ok(Some((
            Path::Joint,
            Trapezoid::fastest(rate, accel).on_ticks(),
        )))
    }

    /// The tip (cm), tool pitch (rad) and IK branch of `pose`: the branch of IK's solution at
    /// that tip and pitch, or the joint by which `pose` differs from every solution there.
    fn on_branch(&self, pose: &Pose) -> Result<([f32; 3], f32, Branch), Problem> {
        let arm = self.arm();
        let j = pose.joints;
        let tip = arm.tip(&j);
        let pitch = arm.tool_pitch(&j);
        let target = Target::new(tip[0], tip[1], tip[2]).with_pitch(PitchPolicy::Fixed(pitch));
        let solution = self.solver.solve_near(target, &j).map_err(Problem::Ik)?;
        match jump(&j, &solution.joints, SAME_POSE) {
            Some(jump) => Err(jump),
            None => Ok((tip, pitch, solution.branch)),
        }
    }

    /// A straight line of the tip from `from` to `to`: every check point solved near the last,
    /// on one branch, with no jump and above the table; then timed by a trapezoid whose rates come
    /// from the path's joint derivatives, slowed until the 50 Hz samples keep every limit.
    fn line_move(&self, from: &Pose, to: &Pose, pitch_free: bool) -> Result<Moved, MoveError> {
        let (start, pitch_from, branch) = self
            .on_branch(from)
            .map_err(|p| (0.0, self.arm().tip(&from.joints), p))?;
        // The end's branch is compared after the walk along the line, so that a line that
        // leaves its branch on the way is refused where it does.
        let (end, pitch_to, end_branch) = self
            .on_branch(to)
            .map_err(|p| (1.0, self.arm().tip(&to.joints), p))?;
        let line = Line {
            from: start,
            to: end,
            pitch_from,
            pitch_to,
            pitch_free,
            branch,
        };
        let length = line.length();
        let turn = crate::math::wrap_angle(line.pitch_to - line.pitch_from).abs();
        let (a, b) = (from.to_array(), to.to_array());
        if length == 0.0 && turn == 0.0 && a[4] == b[4] && a[5] == b[5] {
            return Ok(None);
        }
        let n = check_points((length / LINE_CHECK_STEP_CM).max(turn / JOINT_CHECK_STEP));
        let ds = 1.0 / n as f32;
        // Largest |dq/ds| and |d²q/ds²| seen, per joint; wrist roll and gripper turn evenly.
        let mut d1 = [0.0f32; 6];
        let mut d2 = [0.0f32; 6];
        d1[4] = (b[4] - a[4]).abs();
        d1[5] = (b[5] - a[5]).abs();
        let mut previous = from.joints;
        let mut slope: Option<[f32; 4]> = None;
        for k in 1..=n {
            let s = k as f32 * ds;
            let p = line.point(s).0;
            let joints = line
                .joints_at(self.solver, s, &previous)
                .map_err(|e| (s, p, self.why_not(&line, s, &previous, e)))?;
            if let Some(j) = jump(&previous, &joints, MAX_LINE_JOINT_STEP) {
                return Err((s, p, j));
            }
            if let Some(t) = self.below_table(&joints) {
                return Err((s, p, t));
            }
            let (q0, q1) = (previous.to_array(), joints.to_array());
            let now: [f32; 4] = core::array::from_fn(|i| (q1[i] - q0[i]) / ds);
            for i in 0..4 {
                d1[i] = d1[i].max(now[i].abs());
                if let Some(before) = slope {
                    d2[i] = d2[i].max(((now[i] - before[i]) / ds).abs());
                }
            }
            slope = Some(now);
            previous = joints;
        }
        if end_branch != branch {
            // The branch reaches the end, but the waypoint's own pose there is on another.
            let to = end_branch;
            return Err((1.0, line.to, Problem::BranchChange { from: branch, to }));
        }
        // |q̈| ≤ |q''|·ṡ² + |q'|·|s̈|: half the acceleration budget to each term.
        let l = &self.limits.joints;
        let mut rate = if length > 0.0 {
            self.limits.line_speed / length
        } else {
            f32::INFINITY
        };
        let mut accel = if length > 0.0 {
            self.limits.line_accel / length
        } else {
            f32::INFINITY
        };
        for i in 0..6 {
            if d1[i] > 0.0 {
                rate = rate.min(l.max_speed[i] / d1[i]);
                accel = accel.min(0.5 * l.max_accel[i] / d1[i]);
            }
            if d2[i] > 0.0 {
                rate = rate.min(sqrt(0.5 * l.max_accel[i] / d2[i]));
            }
        }
        let mut profile = Trapezoid::fastest(rate, accel).on_ticks();
        let segment = |profile| Segment {
            profile,
            from: *from,
            to: *to,
            path: Path::Line(line),
            ..Segment::default()
        };
        for _ in 0..RETIMES {
            let excess = self.excess(&segment(profile), length);
            if excess <= 1.0 {
                return Ok(Some((Path::Line(line), profile)));
            }
            profile = profile
                .stretched_to(profile.duration() * excess * 1.001)
                .on_ticks();
        }
        // Still too fast after slowing: a step in the joints that no timing removes.
        let (joint, step, s) = worst_step(&segment(profile), self.solver);
        Err((s, line.point(s).0, Problem::Jump { joint, step }))
    }

    /// Why the line's branch cannot take its point at `s`: what [`Solver::solve_near`] (near the
    /// last point) finds there: nothing (its reason), or a pose on another branch (the line would
    /// have to change over), or else the branch's own limit problem `own`.
    fn why_not(&self, line: &Line, s: f32, previous: &Joints, own: crate::IkError) -> Problem {
        match self.solver.solve_near(line.target(s), previous) {
            Err(e) => Problem::Ik(e),
            Ok(other) if other.branch != line.branch => Problem::BranchChange {
                from: line.branch,
                to: other.branch,
            },
            Ok(_) => Problem::Ik(own),
        }
    }

    /// By how much the 50 Hz samples of `segment` exceed its limits: the factor to slow it by
    /// (the largest of the speed ratios and the square roots of the acceleration ratios), at
    /// most 1 when it keeps them. The arm is at rest before and after.
    fn excess(&self, segment: &Segment, length: f32) -> f32 {
        let dt = 1.0 / TICK_HZ;
        let ticks = (segment.duration_s() * TICK_HZ + 0.5) as u32;
        let l = &self.limits.joints;
        let at = |k: i64| {
            let t = (k.clamp(0, i64::from(ticks)) as f32) * dt;
            segment.pose_at(self.solver, t).to_array()
        };
        let mut worst = 0.0f32;
        let (mut q_prev, mut q) = (at(-1), at(0));
        for k in 1..=i64::from(ticks) + 1 {
            let q_next = at(k);
            for i in 0..6 {
                let v = (q_next[i] - q[i]).abs() / dt;
                let acc = (q_next[i] - 2.0 * q[i] + q_prev[i]).abs() / (dt * dt);
                worst = worst.max(v / l.max_speed[i]);
                worst = worst.max(sqrt(acc / l.max_accel[i]));
            }
            (q_prev, q) = (q, q_next);
        }
        if length > 0.0 {
            // The tip's speed along the line is the path rate times its length.
            worst = worst.max(segment.profile.peak_rate() * length / self.limits.line_speed);
        }
        worst
    }
}

/// The joint with the largest step between two 50 Hz samples of `segment`, that step, and how
/// far along the segment's path (0–1) it is.
fn worst_step(segment: &Segment, solver: &Solver) -> (Joint, f32, f32) {
    let dt = 1.0 / TICK_HZ;
    let ticks = (segment.duration_s() * TICK_HZ + 0.5) as u32;
    let mut worst = (Joint::Base, 0.0f32, 0.0f32);
    let mut q = segment.from.to_array();
    for k in 1..=ticks {
        let t = k as f32 * dt;
        let next = segment.pose_at(solver, t).to_array();
        for joint in Joint::ALL {
            let step = next[joint.index()] - q[joint.index()];
            if step.abs() > worst.1.abs() {
                worst = (joint, step, segment.profile.progress(t));
            }
        }
        q = next;
    }
    worst
}

/// The first active joint that changes by more than `limit` (rad) from `a` to `b`, as a jump.
fn jump(a: &Joints, b: &Joints, limit: f32) -> Option<Problem> {
    let (a, b) = (a.to_array(), b.to_array());
    Joint::ALL[..4].iter().find_map(|&joint| {
        let step = b[joint.index()] - a[joint.index()];
        (step.abs() > limit).then_some(Problem::Jump { joint, step })
    })
}

/// How many intervals a path `intervals` check steps long is checked in: at least 8, at most
/// [`MAX_CHECK_POINTS`].
fn check_points(intervals: f32) -> usize {
    let n = if intervals.is_finite() {
        intervals.min(MAX_CHECK_POINTS as f32) as usize + 1
    } else {
        MAX_CHECK_POINTS
    };
    n.clamp(8, MAX_CHECK_POINTS)
}
