//! Programs: waypoints taught once, planned into a checked, timed trajectory, replayed at 50 Hz.
//!
//! The page, the CLI (`reachlab program`) and (next) the firmware run the same code: a program is
//! planned from the pose the arm is in, and nothing moves unless the whole plan is sound.
//!
//! # The rules
//!
//! - **Waypoints.** Each one is a tool-tip target (cm, a fixed pitch or auto) solved by IK near
//!   the previous waypoint's pose (the first near the pose the arm starts from), or six joint
//!   angles; with a wrist roll and gripper (given, or kept from the previous waypoint, the first
//!   from [`crate::Arm::home`]); how it is reached ([`MoveKind`]); and a dwell. The arm stops at
//!   every waypoint: each move runs rest to rest.
//! - **Safe start.** The plan begins with a joint move from the current pose to the first
//!   waypoint, capped at [`SAFE_START_SPEED_DPS`] and [`SAFE_START_ACCEL_DPS2`] however fast the
//!   program's limits are; the first waypoint's own move kind is not used.
//! - **Joint moves** follow one trapezoidal profile ([`Trapezoid`], which says why trapezoidal)
//!   for all six joints, scaled per joint, so all arrive together; its rate and acceleration are
//!   the largest that keep every joint within its speed and acceleration limits.
//! - **Straight lines** move the tip along a line, the wrist roll and gripper turning evenly and
//!   the tool pitch too: exactly so when the line's waypoint has a fixed pitch; with auto pitch
//!   each point takes the in-limit pitch nearest the even turn, so a line may leave a waypoint
//!   that sits on a joint limit. Every point is solved on one IK branch, the start's
//!   ([`Line::joints_at`], the same call the sampler makes, so what runs is what was checked),
//!   every [`LINE_CHECK_STEP_CM`] along it. The line is refused where a point is out of reach or
//!   outside a joint limit, where only another branch reaches it ([`Problem::BranchChange`], as
//!   [`crate::Solver::solve_near`] from the last point finds), where a joint jumps more than
//!   [`MAX_LINE_JOINT_STEP`] between points ([`Problem::Jump`]), where the arm would touch the
//!   table, or when the end waypoint's own pose is on another branch. It is then timed by the
//!   joints' largest derivatives along it, and slowed until every 50 Hz sample keeps every
//!   joint's speed and acceleration limits and the tip's line speed.
//! - **The table.** No frame of the arm ([`crate::Chain::frames`]) may go below z = 0
//!   ([`TABLE_Z_CM`], within [`TABLE_SLACK_CM`]), at any waypoint or check point of any move. The
//!   links are straight between frames, so a link is above the table wherever both its ends are.
//!   Joint moves are checked every [`JOINT_CHECK_STEP`] of the joint that turns furthest.
//! - **Time.** Every segment starts and ends on a tick of [`crate::motion::TICK_HZ`] (its profile
//!   is stretched to whole ticks, which only slows it), so 50 Hz samples fall on segment ends.
//! - **Refusals** come before anything moves, as a [`PlanError`]: the waypoint, where (at it, or
//!   a fraction of the way to it with the tool tip there), and the reason with what to do.
//! - **Speed scale.** A run may go slower than planned (scale in (0, 1]): speeds scale by it,
//!   accelerations by its square. Never faster: the limits are the limits.
//!
//! Everything above is `no_std` and allocation-free: [`plan_into`] writes into a buffer the
//! caller gives ([`segments_needed`] says how big), and [`pose_at`] evaluates a slice of segments
//! at any time. A segment is 112 bytes (64-bit host): a 64-waypoint program's 129 segments take
//! about 14 KB. With `std`, [`Trajectory`] holds a plan and samples it at every tick; with the
//! `program` feature, `program::file` reads and writes the JSON program file (see there for the
//! format); with `proto`, [`stored`] is the compact binary form the firmware keeps in flash and
//! the wire uploads (at most [`stored::PROGRAM_CAPACITY`] = 64 waypoints).
//!
//! # Measured
//!
//! The pick-and-place template (`assets/programs/pick-and-place.json`, the paper's arm, from
//! home): 9 waypoints, 13 segments (4 of them lines), 16.72 s, 837 samples at 50 Hz; planned in
//! 0.15–0.2 ms by a release build of `reachlab program` (on a shared 2-core x86-64 host), the
//! whole CSV in 4 ms. Every line check solves IK about 10 times per centimetre and once per
//! 50 Hz sample (a 4 cm line at 4 cm/s: 41 check points, 65 samples).

mod error;
#[cfg(feature = "program")]
pub mod file;
mod plan;
mod profile;
mod segment;
#[cfg(feature = "proto")]
pub mod stored;
#[cfg(all(test, feature = "proto", feature = "std"))]
mod stored_tests;
#[cfg(feature = "std")]
mod trajectory;
mod waypoint;

#[cfg(all(test, feature = "std"))]
mod tests;

pub use error::{Location, PlanError, Problem};
pub use plan::{
    JOINT_CHECK_STEP, LINE_CHECK_STEP_CM, MAX_CHECK_POINTS, MAX_LINE_JOINT_STEP, TABLE_SLACK_CM,
    TABLE_Z_CM, plan_into, segments_needed,
};
pub use profile::{Trapezoid, whole_ticks};
pub use segment::{Line, Path, Phase, Segment, lerp_pose, pose_at, segment_at};
#[cfg(feature = "std")]
pub use trajectory::{Sample, SpeedScaleError, Trajectory};
pub use waypoint::{
    DEFAULT_ACCEL_DPS2, DEFAULT_LINE_ACCEL_CM_S2, DEFAULT_LINE_SPEED_CM_S, Goal, MoveKind,
    PlanLimits, SAFE_START_ACCEL_DPS2, SAFE_START_SPEED_DPS, Waypoint,
};
