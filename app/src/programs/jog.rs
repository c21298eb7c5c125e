//! Jogging the arm from the keyboard or a gamepad: a small move of the tool tip (x, y, z, pitch,
//! solved by ik-core near the pose the arm is in; x, y and z keep the pitch, or where a joint
//! limit forbids it take the in-limit pitch nearest it) or of one joint (the gripper among
//! them), from the pose the arm holds. A move that would leave the workspace — out of reach, past a joint
//! limit, below the table, or a swing of the arm to another solution — goes as far as the edge
//! and stops there with the reason; it never jumps.

use ik_core::program::{TABLE_SLACK_CM, TABLE_Z_CM};
use ik_core::{Arm, Joint, PitchPolicy, Pose, Target};

use crate::i18n::{number, t, t_with};

/// The steps offered: (cm for the tip, ° for a joint or the pitch).
pub const STEPS: [(f32, f32); 4] = [(0.1, 1.0), (0.5, 2.0), (1.0, 5.0), (2.0, 10.0)];

/// The tip's top speed while a key or stick is held (cm/s).
pub const HELD_MAX_CM_S: f32 = 3.0;
/// A joint's top speed while held (°/s): the safe start's.
pub const HELD_MAX_DPS: f32 = ik_core::program::SAFE_START_SPEED_DPS;
/// A held key moves this many steps a second (up to the top speeds).
pub const HELD_STEPS_PER_S: f32 = 4.0;
/// How long a key must be held before it moves on by itself (s).
pub const HOLD_DELAY_S: f32 = 0.3;
/// The largest turn of an active joint one Cartesian jog may ask for (°): more means ik-core's
/// answer swung the arm to another solution, which the arm must not jump to.
pub const MAX_SWING_DEG: f32 = 15.0;
/// A gamepad stick's dead zone (of full deflection).
pub const DEAD_ZONE: f32 = 0.2;

/// What a jog moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    /// The tip forward (cm).
    X,
    /// The tip to the left (cm).
    Y,
    /// The tip up (cm).
    Z,
    /// The tool pitch (°), the tip staying.
    Pitch,
    /// One joint (°).
    Joint(Joint),
}

impl Axis {
    /// Whether the amount is in cm (the tip) rather than degrees.
    #[must_use]
    pub const fn is_length(self) -> bool {
        matches!(self, Self::X | Self::Y | Self::Z)
    }

    /// Its name, for messages (in the page's language; x, y and z are symbols).
    #[must_use]
    pub fn name(self) -> String {
        match self {
            Self::X => "x".to_owned(),
            Self::Y => "y".to_owned(),
            Self::Z => "z".to_owned(),
            Self::Pitch => t("programs.axis_pitch"),
            Self::Joint(j) => joint_name(j),
        }
    }
}

/// A joint's name in the page's language ("base", "wrist pitch", …).
pub use crate::i18n::joint_name;

/// What a jog did: the pose now, and why it stopped short, if it did.
#[derive(Clone, Debug, PartialEq)]
pub struct Jogged {
    /// The pose after the jog (the pose before when it could not move at all).
    pub pose: Pose,
    /// Whether the arm moved.
    pub moved: bool,
    /// Why it stopped short of the whole move (at the edge of where it may go).
    pub stopped: Option<String>,
}

/// Moves `from` by `amount` (cm, or ° for the pitch and the joints) along `axis` on `arm`,
/// stopping at the workspace's edge with the reason.
#[must_use]
pub fn jog(arm: &Arm, from: &Pose, axis: Axis, amount: f32) -> Jogged {
    if !amount.is_finite() || amount == 0.0 {
        return Jogged {
            pose: *from,
            moved: false,
            stopped: None,
        };
    }
    match try_jog(arm, from, axis, amount) {
        Ok(pose) => Jogged {
            pose,
            moved: true,
            stopped: None,
        },
        Err(reason) => {
            // The largest share of the move that is allowed: bisected, the edge within 1/1024.
            let (mut good, mut bad) = (0.0f32, 1.0f32);
            let mut best = None;
            for _ in 0..10 {
                let mid = 0.5 * (good + bad);
                match try_jog(arm, from, axis, amount * mid) {
                    Ok(p) => {
                        good = mid;
                        best = Some(p);
                    }
                    Err(_) => bad = mid,
                }
            }
            let unit = if axis.is_length() { "cm" } else { "°" };
            Jogged {
                pose: best.unwrap_or(*from),
                moved: best.is_some(),
                stopped: Some(t_with(
                    "programs.jog_stopped",
                    &[
                        ("axis", &axis.name()),
                        ("amount", &signed(amount)),
                        ("unit", &unit),
                        ("reason", &reason),
                    ],
                )),
            }
        }
    }
}

/// `amount` with its sign and one decimal place, in the page's number style (`+2.0`, `-0,5`).
fn signed(amount: f32) -> String {
    super::page_decimal(format!("{amount:+.1}"))
}

/// The whole move, or why not.
fn try_jog(arm: &Arm, from: &Pose, axis: Axis, amount: f32) -> Result<Pose, String> {
    let pose = match axis {
        Axis::Joint(joint) => {
            let angle = from.get(joint) + amount.to_radians();
            arm.check_limits(&from.with(joint, angle))
                .map_err(|e| e.to_string())?
        }
        _ => {
            let tip = arm.tip(&from.joints);
            let pitch = arm.tool_pitch(&from.joints);
            let mut goal = [tip[0], tip[1], tip[2], pitch];
            match axis {
                Axis::X => goal[0] += amount,
                Axis::Y => goal[1] += amount,
                Axis::Z => goal[2] += amount,
                _ => goal[3] += amount.to_radians(),
            }
            let at = |policy| Target::new(goal[0], goal[1], goal[2]).with_pitch(policy);
            // The tip keeps its pitch where it can; where that pitch needs a joint past its
            // limit (auto pitch often leaves the wrist on one), it takes the in-limit pitch
            // nearest it. A pitch jog keeps to the pitch asked for.
            let fixed = arm.solve_near(at(PitchPolicy::Fixed(goal[3])), &from.joints);
            let solution = match (fixed, axis) {
                (Ok(s), _) => s,
                (Err(e), Axis::Pitch) => return Err(e.to_string()),
                (Err(_), _) => arm
                    .solve_near(at(PitchPolicy::Auto { preferred: goal[3] }), &from.joints)
                    .map_err(|e| e.to_string())?,
            };
            let swing = solution
                .joints
                .to_array()
                .iter()
                .zip(from.joints.to_array())
                .map(|(a, b)| (a - b).abs().to_degrees())
                .fold(0.0f32, f32::max);
            if swing > MAX_SWING_DEG {
                return Err(t_with("programs.jog_swing", &[("deg", &number(swing, 0))]));
            }
            arm.check_limits(&from.with_joints(solution.joints))
                .map_err(|e| e.to_string())?
        }
    };
    let low = arm
        .forward(&pose.joints)
        .frames()
        .iter()
        .map(|f| f.origin.z)
        .fold(f32::INFINITY, f32::min);
    if low < TABLE_Z_CM - TABLE_SLACK_CM && low < lowest(arm, from) {
        return Err(t_with(
            "programs.jog_below_table",
            &[("cm", &number(TABLE_Z_CM - low, 1))],
        ));
    }
    Ok(pose)
}

/// The lowest point of the arm at `pose` (cm).
fn lowest(arm: &Arm, pose: &Pose) -> f32 {
    arm.forward(&pose.joints)
        .frames()
        .iter()
        .map(|f| f.origin.z)
        .fold(f32::INFINITY, f32::min)
}

/// Which space the keys jog.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Space {
    /// The tip: x, y, z, pitch; and the gripper.
    Cartesian,
    /// One joint at a time.
    Joints,
}

/// What a key jogs and which way: in Cartesian space ↑/↓ x (forward, back), ←/→ y (left,
/// right), PageUp/PageDown z, `[`/`]` pitch; in joint space ←/→ (or ↓/↑) turn `joint`; in both
/// `,`/`.` close and open the gripper.
#[must_use]
pub fn key_axis(key: &str, space: Space, joint: Joint) -> Option<(Axis, f32)> {
    let gripper = Axis::Joint(Joint::Gripper);
    match (space, key) {
        (_, ",") => Some((gripper, -1.0)),
        (_, ".") => Some((gripper, 1.0)),
        (Space::Cartesian, "ArrowUp") => Some((Axis::X, 1.0)),
        (Space::Cartesian, "ArrowDown") => Some((Axis::X, -1.0)),
        (Space::Cartesian, "ArrowLeft") => Some((Axis::Y, 1.0)),
        (Space::Cartesian, "ArrowRight") => Some((Axis::Y, -1.0)),
        (Space::Cartesian, "PageUp") => Some((Axis::Z, 1.0)),
        (Space::Cartesian, "PageDown") => Some((Axis::Z, -1.0)),
        (Space::Cartesian, "[") => Some((Axis::Pitch, -1.0)),
        (Space::Cartesian, "]") => Some((Axis::Pitch, 1.0)),
        (Space::Joints, "ArrowRight" | "ArrowUp" | "PageUp") => Some((Axis::Joint(joint), 1.0)),
        (Space::Joints, "ArrowLeft" | "ArrowDown" | "PageDown") => Some((Axis::Joint(joint), -1.0)),
        _ => None,
    }
}

/// In joint space, the joint a digit key picks (1 the base … 6 the gripper).
#[must_use]
pub fn key_joint(key: &str) -> Option<Joint> {
    let n: usize = key.parse().ok()?;
    Joint::ALL.get(n.checked_sub(1)?).copied()
}

/// How far a held jog goes in `seconds` (cm or °): [`HELD_STEPS_PER_S`] steps a second, no
/// faster than [`HELD_MAX_CM_S`] or [`HELD_MAX_DPS`], times `share` (a stick's deflection).
#[must_use]
pub fn held_amount(axis: Axis, step: (f32, f32), share: f32, seconds: f32) -> f32 {
    let (amount, cap) = if axis.is_length() {
        (step.0, HELD_MAX_CM_S)
    } else {
        (step.1, HELD_MAX_DPS)
    };
    let speed = (amount * HELD_STEPS_PER_S).min(cap);
    speed * share.clamp(-1.0, 1.0) * seconds.clamp(0.0, 0.1)
}

/// What a standard-mapping gamepad asks for. In Cartesian space the left stick moves the tip
/// across (up: forward, left: left), the right stick's vertical moves it up and down and its
/// horizontal turns the pitch. In joint space the left stick turns the base (horizontal) and the
/// shoulder (vertical, up raises), the right stick the wrist pitch (horizontal) and the elbow
/// (vertical), the d-pad's left and right (14, 15) the wrist roll. In both the shoulder buttons
/// (4, 5) close and open the gripper. Each with its share of full speed; sticks inside
/// [`DEAD_ZONE`] ask for nothing.
#[must_use]
pub fn gamepad_axes(axes: &[f64], pressed: &[bool], space: Space) -> Vec<(Axis, f32)> {
    let stick = |i: usize| {
        let v = axes.get(i).copied().unwrap_or(0.0) as f32;
        if v.is_finite() && v.abs() > DEAD_ZONE {
            v
        } else {
            0.0
        }
    };
    let button = |i: usize| pressed.get(i).copied().unwrap_or(false);
    let sticks = match space {
        Space::Cartesian => [
            (Axis::X, -stick(1)),
            (Axis::Y, -stick(0)),
            (Axis::Z, -stick(3)),
            (Axis::Pitch, stick(2)),
        ],
        Space::Joints => [
            // Right on the stick turns the base clockwise seen from above: negative yaw.
            (Axis::Joint(Joint::Base), -stick(0)),
            (Axis::Joint(Joint::Shoulder), -stick(1)),
            (Axis::Joint(Joint::Elbow), -stick(3)),
            (Axis::Joint(Joint::WristPitch), stick(2)),
        ],
    };
    let mut out: Vec<(Axis, f32)> = sticks.into_iter().filter(|(_, s)| *s != 0.0).collect();
    if space == Space::Joints {
        match (button(14), button(15)) {
            (true, false) => out.push((Axis::Joint(Joint::WristRoll), -1.0)),
            (false, true) => out.push((Axis::Joint(Joint::WristRoll), 1.0)),
            _ => {}
        }
    }
    match (button(4), button(5)) {
        (true, false) => out.push((Axis::Joint(Joint::Gripper), -1.0)),
        (false, true) => out.push((Axis::Joint(Joint::Gripper), 1.0)),
        _ => {}
    }
    out
}
