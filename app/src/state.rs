//! The page's state as plain data: what the form asks for, and what ik-core makes of it.
//!
//! Nothing here knows about Leptos or the DOM, so it is tested on the host like any library code;
//! the components only wire signals to these functions.

use core::fmt;

use ik_core::math::{deg, to_deg};
use ik_core::motion::{DEFAULT_SPEED_DPS, Limits, Motion, Plan, TICK_HZ};
use ik_core::{Arm, Branch, IkError, Joint, Joints, PitchPolicy, Pose, ServoError, Target};

use crate::defaults;

/// How the tool pitch is chosen, as the form's select offers it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PitchMode {
    /// ik-core's auto pitch: the reaching pitch nearest straight down.
    Auto,
    /// Exactly the angle in the pitch box.
    Fixed,
}

impl PitchMode {
    /// The select option's value (`"auto"`, `"fixed"`).
    #[must_use]
    pub const fn key(self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::Fixed => "fixed",
        }
    }

    /// Parses a select option's value; anything unknown is auto.
    #[must_use]
    pub fn from_key(key: &str) -> Self {
        if key == Self::Fixed.key() {
            Self::Fixed
        } else {
            Self::Auto
        }
    }
}

/// The target the form asks for: each box's last good value ([`Form`] keeps a box's refused text
/// out of it), so every coordinate is a finite number within ±[`MAX_COORDINATE_CM`] and the pitch
/// within ±[`MAX_PITCH_DEG`]. What ik-core cannot reach it says why itself.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Request {
    /// Target x (cm).
    pub x: f32,
    /// Target y (cm).
    pub y: f32,
    /// Target z (cm).
    pub z: f32,
    /// Pitch policy chosen in the select.
    pub mode: PitchMode,
    /// The pitch box (°); used only when `mode` is [`PitchMode::Fixed`].
    pub pitch_deg: f32,
}

/// A number box's text as a number: NaN when empty or not a number.
#[must_use]
pub fn parse_number(text: &str) -> f32 {
    text.trim().parse().unwrap_or(f32::NAN)
}

/// The largest coordinate (cm) and fixed tool pitch (°) the page's boxes take, either way: ik-core's,
/// which the CLI uses too. Within ±[`MAX_PITCH_DEG`], ik-core takes the pitch as the same angle
/// within ±180° ([`pitch_used_deg`]).
pub use ik_core::{MAX_COORDINATE_CM, MAX_PITCH_DEG};

/// How much of a refused box's text a message quotes (characters); the rest is elided.
const QUOTED_CHARS: usize = 24;

/// How far past a joint's limit (°) its box still takes a value, as the limit itself: the limits
/// are kept in radians, so 90° typed may be a hair beyond a 90° limit read back in degrees.
const LIMIT_SLACK_DEG: f32 = 1e-3;

/// A box of the page that takes a number: what its messages call it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NumberBox {
    /// Target X (cm).
    X,
    /// Target Y (cm).
    Y,
    /// Target Z (cm).
    Z,
    /// The fixed tool pitch (°).
    Pitch,
    /// A joint-mode box (°).
    Joint(Joint),
}

impl NumberBox {
    /// The target form's boxes, in [`Form::refused`]'s order.
    pub const TARGET: [Self; 4] = [Self::X, Self::Y, Self::Z, Self::Pitch];

    fn is_coordinate(self) -> bool {
        matches!(self, Self::X | Self::Y | Self::Z)
    }

    fn axis(self) -> &'static str {
        match self {
            Self::X => "X",
            Self::Y => "Y",
            Self::Z => "Z",
            _ => "",
        }
    }

    fn unit(self) -> &'static str {
        if self.is_coordinate() { " cm" } else { "°" }
    }

    /// The name a sentence starts with: "Target X", "Tool pitch", "Wrist pitch".
    fn title(self) -> String {
        match self {
            Self::Pitch => "Tool pitch".to_owned(),
            Self::Joint(j) => {
                let name = j.name();
                format!("{}{}", name[..1].to_uppercase(), &name[1..])
            }
            _ => format!("Target {}", self.axis()),
        }
    }

    /// What stays when the box is refused, `kept` being its last good value.
    fn stays(self, kept: f32) -> String {
        let kept = crate::arm_edit::short(kept);
        match self {
            Self::Pitch => format!("The pitch stays at {kept}°."),
            Self::Joint(j) => format!("The {} stays at {kept}°.", j.name()),
            _ => format!("The target stays at {} = {kept} cm.", self.axis()),
        }
    }
}

/// Why a number box's text is not used. Quoted text is cut to a few characters.
#[derive(Clone, Debug, PartialEq)]
pub enum Refusal {
    /// Empty. A number box also reads empty while its text is not a number yet ("-", "1e").
    Empty,
    /// Not a number ("NaN", "abc").
    NotANumber(String),
    /// A number outside `min..=max` (±∞ included): the text, and the range (the box's units).
    Outside {
        /// What was typed.
        text: String,
        /// The smallest value taken.
        min: f32,
        /// The largest value taken.
        max: f32,
    },
}

impl Refusal {
    /// A stable machine-readable name, for tests and styling.
    #[must_use]
    pub const fn code(&self) -> &'static str {
        match self {
            Self::Empty => "empty",
            Self::NotANumber(_) => "not_a_number",
            Self::Outside { .. } => "outside",
        }
    }

    /// The sentence shown next to `which`, whose last good value `kept` stays in use.
    #[must_use]
    pub fn message(&self, which: NumberBox, kept: f32) -> String {
        let title = which.title();
        let unit = which.unit();
        let words = if which.is_coordinate() {
            "centimetres"
        } else {
            "degrees"
        };
        let why = match self {
            Self::Empty => {
                format!("{title} is empty or not a number yet; type a number of {words}.")
            }
            Self::NotANumber(text) => {
                format!("{title} = \"{text}\" is not a number; type a number of {words}.")
            }
            Self::Outside { text, min, max } => match which {
                NumberBox::Joint(_) => {
                    format!("{title} = {text}{unit} is beyond its limits, {min:.1}° to {max:.1}°.")
                }
                NumberBox::Pitch => format!(
                    "{title} = {text}{unit} is beyond ±{max:.0}°; give degrees (-90° points the tool straight down)."
                ),
                _ => format!(
                    "{title} = {text}{unit} is beyond ±{max:.0} cm, not a plausible coordinate (this arm reaches tens of centimetres)."
                ),
            },
        };
        format!("{why} {}", which.stays(kept))
    }
}

/// At most [`QUOTED_CHARS`] characters of `text`, an ellipsis for the rest.
fn quoted(text: &str) -> String {
    if text.chars().count() <= QUOTED_CHARS {
        text.to_owned()
    } else {
        let head: String = text.chars().take(QUOTED_CHARS).collect();
        format!("{head}…")
    }
}

/// A box's text as a number within `min..=max`.
///
/// # Errors
/// The [`Refusal`]: empty, not a number (NaN included), or outside the range (±∞ included: a
/// number too large for `f32`, such as `1e39`, reads as infinity).
pub fn read_box(text: &str, min: f32, max: f32) -> Result<f32, Refusal> {
    let text = text.trim();
    if text.is_empty() {
        return Err(Refusal::Empty);
    }
    match text.parse::<f32>() {
        Ok(v) if v.is_nan() => Err(Refusal::NotANumber(quoted(text))),
        Ok(v) if v < min || v > max => Err(Refusal::Outside {
            text: quoted(text),
            min,
            max,
        }),
        Ok(v) => Ok(v),
        Err(_) => Err(Refusal::NotANumber(quoted(text))),
    }
}

/// The angle (°) ik-core solves with for a fixed pitch typed as `typed_deg`: the same angle
/// within ±180° (as [`ik_core::Solver`] normalises it, through its sine and cosine).
#[must_use]
pub fn pitch_used_deg(typed_deg: f32) -> f32 {
    let raw = deg(typed_deg);
    let used = if raw.abs() <= core::f32::consts::PI {
        raw
    } else {
        raw.sin().atan2(raw.cos())
    };
    to_deg(used)
}

/// The note under the pitch box when the angle solved with is not the one typed (200° is
/// −160°), so that no message names an angle the user never typed without saying why.
#[must_use]
pub fn pitch_note(typed_deg: f32) -> Option<String> {
    let used = pitch_used_deg(typed_deg);
    ((used - typed_deg).abs() >= 0.05).then(|| {
        format!(
            "{}° is the same angle as {}°, a whole turn apart: the arm uses {}°.",
            crate::arm_edit::short(typed_deg),
            fixed(used, 1),
            fixed(used, 1)
        )
    })
}

/// The target form's texts, as typed.
#[derive(Clone, Copy, Debug)]
pub struct Typed<'a> {
    /// The X box.
    pub x: &'a str,
    /// The Y box.
    pub y: &'a str,
    /// The Z box.
    pub z: &'a str,
    /// The pitch policy select.
    pub mode: PitchMode,
    /// The pitch box.
    pub pitch: &'a str,
}

/// The target form, checked: the request in use and why each refused box was refused.
///
/// A box whose text is not a plausible number keeps its last good value in the request, so a
/// slip of the keyboard moves nothing: the arm stays, the readouts stay, and the next good value
/// is taken as usual.
#[derive(Clone, Debug, PartialEq)]
pub struct Form {
    /// The request in use: each box's last good value.
    pub request: Request,
    /// Why each box's text (X, Y, Z, pitch: [`NumberBox::TARGET`]) is not in use.
    pub refused: [Option<Refusal>; 4],
}

impl Form {
    /// The form as the page opens: [`crate::defaults`].
    #[must_use]
    pub fn opening() -> Self {
        Self {
            request: Request {
                x: defaults::X_CM,
                y: defaults::Y_CM,
                z: defaults::Z_CM,
                mode: PitchMode::Auto,
                pitch_deg: defaults::PITCH_DEG,
            },
            refused: [None, None, None, None],
        }
    }

    /// The form after `typed`, keeping `previous`'s value (the opening one before there is one)
    /// for each box whose text is refused.
    #[must_use]
    pub fn next(previous: Option<&Self>, typed: &Typed<'_>) -> Self {
        let last = previous.map_or_else(|| Self::opening().request, |f| f.request);
        let c = MAX_COORDINATE_CM;
        let p = MAX_PITCH_DEG;
        let read = [
            read_box(typed.x, -c, c),
            read_box(typed.y, -c, c),
            read_box(typed.z, -c, c),
            read_box(typed.pitch, -p, p),
        ];
        let kept = [last.x, last.y, last.z, last.pitch_deg];
        let mut value = kept;
        let refused = core::array::from_fn(|i| match &read[i] {
            Ok(v) => {
                value[i] = *v;
                None
            }
            Err(r) => Some(r.clone()),
        });
        Self {
            request: Request {
                x: value[0],
                y: value[1],
                z: value[2],
                mode: typed.mode,
                pitch_deg: value[3],
            },
            refused,
        }
    }

    /// The sentence next to `which` (one of [`NumberBox::TARGET`]) while its text is refused.
    #[must_use]
    pub fn message(&self, which: NumberBox) -> Option<String> {
        let i = NumberBox::TARGET.iter().position(|&b| b == which)?;
        let r = &self.request;
        let kept = [r.x, r.y, r.z, r.pitch_deg][i];
        self.refused[i].as_ref().map(|e| e.message(which, kept))
    }
}

/// A joint-mode box's text for joint `joint` of `arm`: the angle (°) if it is a number within
/// the joint's limits. Out of them it is refused, never clamped: the arm stays where it is.
///
/// # Errors
/// The [`Refusal`], with the limits in degrees.
pub fn joint_entry(arm: &Arm, joint: Joint, text: &str) -> Result<f32, Refusal> {
    let limit = arm.limit(joint);
    let (lo, hi) = (to_deg(limit.min), to_deg(limit.max));
    match read_box(text, lo - LIMIT_SLACK_DEG, hi + LIMIT_SLACK_DEG) {
        Ok(v) => Ok(v.clamp(lo, hi)),
        Err(Refusal::Outside { text, .. }) => Err(Refusal::Outside {
            text,
            min: lo,
            max: hi,
        }),
        Err(e) => Err(e),
    }
}

impl Request {
    /// The ik-core target this request means.
    #[must_use]
    pub fn target(&self) -> Target {
        Target::new(self.x, self.y, self.z).with_pitch(self.pitch_policy())
    }

    /// The pitch policy the form asks for.
    #[must_use]
    pub fn pitch_policy(&self) -> PitchPolicy {
        match self.mode {
            PitchMode::Auto => PitchPolicy::auto(),
            PitchMode::Fixed => PitchPolicy::fixed_degrees(self.pitch_deg),
        }
    }
}

/// A target reached: the pose and what follows from it. Radians inside; the readouts show
/// degrees, the link sends centidegrees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reached {
    /// All six joints (rad): the solution with the arm's held wrist roll and gripper.
    pub pose: Pose,
    /// The six servo pulse widths (µs), base first.
    pub pulses_us: [f32; 6],
    /// The solution branch.
    pub branch: Branch,
    /// The tool pitch reached (rad).
    pub pitch: f32,
    /// Where forward kinematics puts the tool tip for these joints (cm): the round trip.
    pub tip_cm: [f32; 3],
}

impl Reached {
    /// The four active joints (rad), for solving the next target near this one and for drawing.
    #[must_use]
    pub const fn joints(&self) -> Joints {
        self.pose.joints
    }
}

/// Why the current request has no pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Problem {
    /// ik-core found no pose.
    Ik(IkError),
    /// A pose was found but a servo cannot take it (a calibration that disagrees with the limits).
    Servo(ServoError),
}

impl Problem {
    /// A stable machine-readable name, for tests and styling.
    #[must_use]
    pub const fn code(&self) -> &'static str {
        match self {
            Self::Ik(e) => e.code(),
            Self::Servo(_) => "servo",
        }
    }
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Ik(e) => e.fmt(f),
            Self::Servo(e) => e.fmt(f),
        }
    }
}

/// What the readouts show: the last pose that worked, and what is wrong with the current request.
///
/// An unreachable target keeps the previous pose on display (marked stale) rather than blanking
/// it, so the numbers do not flicker while a value is being typed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Readout {
    /// The last reachable request's pose; `None` until one has been reached.
    pub pose: Option<Reached>,
    /// Why the current request has no pose; `None` when `pose` is its pose.
    pub problem: Option<Problem>,
}

impl Readout {
    /// The readout after solving `request`, starting from `previous` (the readout before it).
    ///
    /// Solves near the last pose ([`Arm::solve_near`], from home before there is one), so that
    /// moving the target never flips the arm to another branch it does not need: the arm on
    /// screen moves the way the real one would be streamed.
    #[must_use]
    pub fn next(previous: Option<&Readout>, arm: &Arm, request: &Request) -> Self {
        let last = previous.and_then(|r| r.pose);
        let near = last.map_or(arm.home, |p| p.joints());
        match solve_near(arm, request, &near) {
            Ok(pose) => Self {
                pose: Some(pose),
                problem: None,
            },
            Err(problem) => Self {
                pose: last,
                problem: Some(problem),
            },
        }
    }

    /// Whether the current request is reachable.
    #[must_use]
    pub fn is_reachable(&self) -> bool {
        self.problem.is_none()
    }
}

/// A readout with the arm it was solved on.
///
/// When the arm changes (the arm panel), the last pose belongs to another arm: its angles, tip and
/// pulses say nothing about the new one. So the new arm solves the target afresh, from its home
/// pose, exactly as ik-core's [`Arm::solve`] does, and shows no stale pose when it cannot reach.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solved {
    /// The arm.
    pub arm: Arm,
    /// What the readouts show for it.
    pub readout: Readout,
}

impl Solved {
    /// The readout for `request` on `arm`, continuing from `previous` when that was the same arm.
    #[must_use]
    pub fn next(previous: Option<&Solved>, arm: &Arm, request: &Request) -> Self {
        let previous = previous.filter(|p| p.arm == *arm).map(|p| &p.readout);
        Self {
            arm: *arm,
            readout: Readout::next(previous, arm, request),
        }
    }
}

/// How far the tool tip of `pose` lies from the target of `request` (cm); `None` while a target
/// box does not hold a number. About zero when the pose reaches the target; for a stale pose,
/// how far the arm falls short.
#[must_use]
pub fn distance_to_target(pose: &Reached, request: &Request) -> Option<f32> {
    let target = [request.x, request.y, request.z];
    if !target.iter().all(|v| v.is_finite()) {
        return None;
    }
    let squares: f32 = (0..3).map(|k| (pose.tip_cm[k] - target[k]).powi(2)).sum();
    Some(squares.sqrt())
}

/// Solves one request on `arm` and turns the result into display units.
///
/// # Errors
/// The [`Problem`] when ik-core finds no pose or a servo cannot take it.
pub fn solve(arm: &Arm, request: &Request) -> Result<Reached, Problem> {
    solve_near(arm, request, &arm.home)
}

/// Solves one request on `arm` for the pose nearest `near`, in display units.
///
/// # Errors
/// The [`Problem`] when ik-core finds no pose or a servo cannot take it.
pub fn solve_near(arm: &Arm, request: &Request, near: &Joints) -> Result<Reached, Problem> {
    let solution = arm
        .solve_near(request.target(), near)
        .map_err(Problem::Ik)?;
    let pulses_us = arm.pulses_us(&solution.joints).map_err(Problem::Servo)?;
    Ok(Reached {
        pose: arm.held(solution.joints),
        pulses_us,
        branch: solution.branch,
        pitch: solution.pitch,
        tip_cm: arm.tip(&solution.joints),
    })
}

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

    /// Heads for `joints` (the wrist roll and gripper stay), all joints arriving together (as
    /// the firmware moves to a pose).
    pub fn aim(&mut self, joints: &Joints) {
        let goal = self.motion.target().with_joints(*joints);
        // Refused only for non-finite joints, which ik-core never returns; the arm then stays.
        let _ = self.motion.set_target(goal, Plan::together());
    }

    /// Puts the arm at `joints` at once (joint mode drives the pose directly).
    pub fn jump(&mut self, joints: &Joints) {
        let _ = self
            .motion
            .reset(self.motion.position().with_joints(*joints));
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

/// Joint-mode sliders (°) as joints, each clamped into its limit.
#[must_use]
pub fn joints_from_sliders(arm: &Arm, degrees: [f32; 4]) -> Joints {
    let a: [f32; 4] = core::array::from_fn(|i| {
        let limit = arm.limits[i];
        let d = if degrees[i].is_finite() {
            degrees[i]
        } else {
            0.0
        };
        deg(d).clamp(limit.min, limit.max)
    });
    Joints::new(a[0], a[1], a[2], a[3])
}

/// A value with `decimals` places, without the "-0.00" that rounding a tiny negative gives.
#[must_use]
pub fn fixed(value: f32, decimals: usize) -> String {
    let text = format!("{value:.decimals$}");
    match text.strip_prefix('-') {
        Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_owned(),
        _ => text,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::defaults;

    fn request(x: f32, y: f32, z: f32) -> Request {
        Request {
            x,
            y,
            z,
            mode: PitchMode::Auto,
            pitch_deg: defaults::PITCH_DEG,
        }
    }

    #[test]
    fn opening_target_is_reachable() {
        let arm = Arm::paper();
        let r = Readout::next(
            None,
            &arm,
            &request(defaults::X_CM, defaults::Y_CM, defaults::Z_CM),
        );
        assert!(r.is_reachable());
        let pose = r.pose.unwrap();
        for (got, want) in pose
            .tip_cm
            .iter()
            .zip([defaults::X_CM, defaults::Y_CM, defaults::Z_CM])
        {
            assert!((got - want).abs() < 1e-3, "tip {:?}", pose.tip_cm);
        }
    }

    #[test]
    fn unreachable_keeps_the_last_pose_and_says_why() {
        let arm = Arm::paper();
        let good = Readout::next(None, &arm, &request(20.0, 0.0, 5.0));
        let bad = Readout::next(Some(&good), &arm, &request(60.0, 0.0, 5.0));
        assert_eq!(bad.pose, good.pose);
        let problem = bad.problem.unwrap();
        assert_eq!(problem.code(), "out_of_reach");
        let want = arm.solve(request(60.0, 0.0, 5.0).target()).unwrap_err();
        assert_eq!(problem.to_string(), want.to_string());
        // And back: a reachable target clears the problem.
        let again = Readout::next(Some(&bad), &arm, &request(20.0, 0.0, 5.0));
        assert_eq!(again, good);
    }

    #[test]
    fn unreachable_first_has_no_pose() {
        let r = Readout::next(None, &Arm::paper(), &request(60.0, 0.0, 5.0));
        assert!(r.pose.is_none());
        assert!(!r.is_reachable());
    }

    #[test]
    fn empty_box_is_ik_cores_not_finite() {
        assert!(parse_number("").is_nan());
        assert!(parse_number("abc").is_nan());
        assert_eq!(parse_number(" 12.5 "), 12.5);
        let r = Readout::next(None, &Arm::paper(), &request(parse_number(""), 0.0, 5.0));
        assert_eq!(r.problem.unwrap().code(), "not_finite");
    }

    fn typed<'a>(x: &'a str, y: &'a str, z: &'a str, pitch: &'a str) -> Typed<'a> {
        Typed {
            x,
            y,
            z,
            mode: PitchMode::Fixed,
            pitch,
        }
    }

    #[test]
    fn boxes_take_plausible_numbers_only() {
        let c = MAX_COORDINATE_CM;
        assert_eq!(read_box(" 12.5 ", -c, c), Ok(12.5));
        assert_eq!(read_box("-10000", -c, c), Ok(-c));
        assert_eq!(read_box("1e4", -c, c), Ok(c));
        assert_eq!(read_box("", -c, c), Err(Refusal::Empty));
        assert_eq!(read_box("  ", -c, c), Err(Refusal::Empty));
        for text in ["abc", "NaN", "1e", "-"] {
            assert_eq!(
                read_box(text, -c, c).unwrap_err().code(),
                "not_a_number",
                "{text}"
            );
        }
        // Too large for f32 reads as infinity: beyond the bound like any other.
        for text in ["1e30", "1e20", "-1e39", "1e39", "inf", "10000.5"] {
            let e = read_box(text, -c, c).unwrap_err();
            assert_eq!(e.code(), "outside", "{text}");
        }
        // A long text is quoted cut.
        let long = "9".repeat(400);
        let Err(Refusal::Outside { text, .. }) = read_box(&long, -c, c) else {
            panic!("refused");
        };
        assert_eq!(text.chars().count(), QUOTED_CHARS + 1);
        assert!(text.ends_with('…'));
    }

    #[test]
    fn a_refused_coordinate_keeps_the_last_good_target() {
        let arm = Arm::paper();
        let opening = Form::next(None, &typed("20", "0", "5", "-90"));
        assert_eq!(opening, {
            let mut f = Form::opening();
            f.request.mode = PitchMode::Fixed;
            f
        });
        let good = Readout::next(None, &arm, &opening.request);
        assert!(good.is_reachable());
        for (x, y, z) in [
            ("1e30", "0", "5"),
            ("20", "1e20", "5"),
            ("20", "0", "-1e39"),
            ("", "0", "5"),
            ("20", "abc", "5"),
        ] {
            let bad = Form::next(Some(&opening), &typed(x, y, z, "-90"));
            // Nothing moves: the request in use, and so its readout, is the last good one.
            assert_eq!(bad.request, opening.request, "{x} {y} {z}");
            assert_eq!(Readout::next(Some(&good), &arm, &bad.request), good);
            let which = [NumberBox::X, NumberBox::Y, NumberBox::Z]
                .into_iter()
                .find(|&b| bad.message(b).is_some())
                .expect("one box refused");
            let message = bad.message(which).unwrap();
            assert!(
                !message.contains("inf") && !message.contains("NaN"),
                "{message}"
            );
            // The next good value is served.
            let next = Form::next(Some(&bad), &typed("22", "0", "5", "-90"));
            assert_eq!(next.refused, [None, None, None, None]);
            assert_eq!(next.request.x, 22.0);
            assert!(Readout::next(Some(&good), &arm, &next.request).is_reachable());
        }
        let bad = Form::next(Some(&opening), &typed("1e30", "0", "5", "-90"));
        assert_eq!(
            bad.message(NumberBox::X).unwrap(),
            "Target X = 1e30 cm is beyond ±10000 cm, not a plausible coordinate (this arm reaches tens of centimetres). The target stays at X = 20 cm."
        );
        assert_eq!(bad.message(NumberBox::Y), None);
        let empty = Form::next(Some(&opening), &typed("20", "", "5", "-90"));
        assert_eq!(
            empty.message(NumberBox::Y).unwrap(),
            "Target Y is empty or not a number yet; type a number of centimetres. The target stays at Y = 0 cm."
        );
        // The bound itself is a target like any other: out of reach, with a finite distance.
        let edge = Form::next(Some(&opening), &typed("10000", "-10000", "10000", "-90"));
        assert_eq!(edge.refused, [None, None, None, None]);
        let r = Readout::next(Some(&good), &arm, &edge.request);
        assert_eq!(r.problem.unwrap().code(), "out_of_reach");
        let shoulder = [10_000.0f32, -10_000.0, 10_000.0 - arm.base_height];
        let far = shoulder.iter().map(|v| v * v).sum::<f32>().sqrt();
        let said = r.problem.unwrap().to_string();
        assert!(
            said.starts_with(&format!("target is {far:.2} cm")),
            "{said}"
        );
        let d = distance_to_target(&r.pose.unwrap(), &edge.request).unwrap();
        assert!(d.is_finite() && d > 17_000.0, "{d}");
    }

    #[test]
    fn a_refused_pitch_keeps_the_last_good_one() {
        let opening = Form::next(None, &typed("20", "0", "5", "-70"));
        for pitch in ["1e30", "720", "-360.5", "", "-1e39"] {
            let bad = Form::next(Some(&opening), &typed("20", "0", "5", pitch));
            assert_eq!(bad.request, opening.request, "{pitch}");
            assert!(bad.message(NumberBox::Pitch).is_some(), "{pitch}");
        }
        let bad = Form::next(Some(&opening), &typed("20", "0", "5", "1e30"));
        assert_eq!(
            bad.message(NumberBox::Pitch).unwrap(),
            "Tool pitch = 1e30° is beyond ±360°; give degrees (-90° points the tool straight down). The pitch stays at -70°."
        );
        // A full turn either way is taken.
        for pitch in ["360", "-360", "200"] {
            let ok = Form::next(Some(&bad), &typed("20", "0", "5", pitch));
            assert_eq!(ok.refused[3], None, "{pitch}");
            assert_eq!(ok.request.pitch_deg, parse_number(pitch));
        }
    }

    #[test]
    fn a_pitch_past_half_a_turn_says_which_angle_is_used() {
        assert_eq!(pitch_note(-90.0), None);
        assert_eq!(pitch_note(180.0), None);
        assert_eq!(pitch_note(-180.0), None);
        assert_eq!(
            pitch_note(200.0).unwrap(),
            "200° is the same angle as -160.0°, a whole turn apart: the arm uses -160.0°."
        );
        assert!(pitch_note(720.0 / 2.0).unwrap().contains("uses 0.0°"));
        assert!(pitch_note(-270.0).unwrap().contains("uses 90.0°"));
        // ik-core solves 200° as −160°, the angle the note names.
        let arm = Arm::paper();
        let mut req = request(20.0, 10.0, 10.0);
        req.mode = PitchMode::Fixed;
        req.pitch_deg = 290.0;
        let wrapped = solve(&arm, &req).unwrap();
        assert!((to_deg(wrapped.pitch) - pitch_used_deg(290.0)).abs() < 1e-3);
        req.pitch_deg = -70.0;
        assert!((solve(&arm, &req).unwrap().pitch - wrapped.pitch).abs() < 1e-5);
        // And an unreachable wrapped pitch is reported as the angle the note names.
        req.pitch_deg = -270.0;
        let Err(Problem::Ik(IkError::PitchInfeasible { pitch, .. })) =
            solve(&arm, &request_at(&req, 20.0, 0.0, 5.0))
        else {
            panic!("90° cannot reach the table in front");
        };
        assert!((to_deg(pitch) - pitch_used_deg(-270.0)).abs() < 1e-3);
    }

    fn request_at(base: &Request, x: f32, y: f32, z: f32) -> Request {
        Request { x, y, z, ..*base }
    }

    #[test]
    fn a_joint_box_refuses_beyond_the_limits_and_never_clamps() {
        let arm = Arm::paper();
        assert_eq!(joint_entry(&arm, Joint::Shoulder, "45"), Ok(45.0));
        // The limits themselves are taken, though kept in radians.
        let lo = to_deg(arm.limit(Joint::Base).min);
        let hi = to_deg(arm.limit(Joint::Base).max);
        assert_eq!(joint_entry(&arm, Joint::Base, "-90"), Ok(lo.max(-90.0)));
        assert_eq!(joint_entry(&arm, Joint::Base, "90"), Ok(hi.min(90.0)));
        for text in ["1e39", "-1e30", "720", "90.5", "-91"] {
            let e = joint_entry(&arm, Joint::Base, text).unwrap_err();
            assert_eq!(e.code(), "outside", "{text}");
        }
        assert_eq!(joint_entry(&arm, Joint::Elbow, ""), Err(Refusal::Empty));
        let e = joint_entry(&arm, Joint::Shoulder, "720").unwrap_err();
        assert_eq!(
            e.message(NumberBox::Joint(Joint::Shoulder), 90.0),
            "Shoulder = 720° is beyond its limits, 0.0° to 180.0°. The shoulder stays at 90°."
        );
        let e = joint_entry(&arm, Joint::WristPitch, "").unwrap_err();
        assert_eq!(
            e.message(NumberBox::Joint(Joint::WristPitch), -12.5),
            "Wrist pitch is empty or not a number yet; type a number of degrees. The wrist pitch stays at -12.5°."
        );
        // A narrower arm's limits are the ones named.
        let mut narrow = arm;
        narrow.limits[0] = ik_core::JointLimit::from_degrees(-30.0, 45.0);
        let e = joint_entry(&narrow, Joint::Base, "60").unwrap_err();
        assert!(
            e.message(NumberBox::Joint(Joint::Base), 0.0)
                .contains("-30.0° to 45.0°")
        );
    }

    #[test]
    fn fixed_pitch_uses_the_box() {
        let mut req = request(20.0, 0.0, 5.0);
        req.mode = PitchMode::Fixed;
        req.pitch_deg = -90.0;
        let pose = solve(&Arm::paper(), &req).unwrap();
        assert!((to_deg(pose.pitch) + 90.0).abs() < 1e-3);
        // Straight up cannot reach a point on the table in front of the base.
        req.pitch_deg = 90.0;
        let problem = solve(&Arm::paper(), &req).unwrap_err();
        assert_eq!(problem.code(), "pitch_infeasible");
    }

    #[test]
    fn pitch_mode_keys_round_trip() {
        for mode in [PitchMode::Auto, PitchMode::Fixed] {
            assert_eq!(PitchMode::from_key(mode.key()), mode);
        }
        assert_eq!(PitchMode::from_key("bogus"), PitchMode::Auto);
    }

    #[test]
    fn animator_arrives_at_the_speed_limit() {
        let arm = Arm::paper();
        let mut a = Animator::new(arm.home_pose());
        let goal = Joints::from_degrees([45.0, 60.0, -30.0, -60.0]);
        a.aim(&goal);
        assert!(!a.is_settled());
        // The largest move sets the time: at 90 °/s it takes its degrees / 90 seconds.
        let longest = goal
            .to_degrees()
            .iter()
            .zip(arm.home.to_degrees())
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
        assert_eq!(a.joints(), arm.home);
    }

    #[test]
    fn nearby_targets_keep_the_branch() {
        // The e2e tests type a target one box at a time; solving near the last pose gives the
        // same answer as solving each target from home for those paths (the fixture's values).
        let arm = Arm::paper();
        let open = request(defaults::X_CM, defaults::Y_CM, defaults::Z_CM);
        let mut r = Readout::next(None, &arm, &open);
        for (x, y, z) in [
            (22.0, 0.0, 5.0),
            (25.0, 0.0, 5.0),
            (25.0, 10.0, 5.0),
            (25.0, 10.0, 12.0),
        ] {
            r = Readout::next(Some(&r), &arm, &request(x, y, z));
            let home = solve(&arm, &request(x, y, z)).unwrap();
            assert_eq!(r.pose.unwrap().branch, home.branch);
        }
    }

    #[test]
    fn a_new_arm_solves_afresh() {
        let paper = Arm::paper();
        let mut longer = paper;
        longer.l1 = 15.0;
        let open = request(defaults::X_CM, defaults::Y_CM, defaults::Z_CM);
        let first = Solved::next(None, &paper, &open);
        assert_eq!(first.readout, Readout::next(None, &paper, &open));
        // The same arm continues from its last pose.
        let moved = request(22.0, 0.0, 5.0);
        let same = Solved::next(Some(&first), &paper, &moved);
        assert_eq!(
            same.readout,
            Readout::next(Some(&first.readout), &paper, &moved)
        );
        // Another arm: ik-core's answer from home, as the CLI gives it.
        let other = Solved::next(Some(&same), &longer, &moved);
        assert_eq!(other.arm, longer);
        let want = longer.solve(moved.target()).unwrap();
        assert_eq!(other.readout.pose.unwrap().joints(), want.joints);
        // Out of its reach: no pose from the other arm is kept.
        let far = request(60.0, 0.0, 5.0);
        let lost = Solved::next(Some(&other), &paper, &far);
        assert!(lost.readout.pose.is_none());
        assert_eq!(lost.readout.problem.unwrap().code(), "out_of_reach");
    }

    #[test]
    fn distance_to_the_target() {
        let arm = Arm::paper();
        let open = request(defaults::X_CM, defaults::Y_CM, defaults::Z_CM);
        let reached = Readout::next(None, &arm, &open);
        let pose = reached.pose.unwrap();
        assert!(distance_to_target(&pose, &open).unwrap() < 1e-3);
        // Unreachable: the kept pose is as far from the new target as the target moved.
        let far = request(defaults::X_CM + 40.0, defaults::Y_CM, defaults::Z_CM);
        let d = distance_to_target(&pose, &far).unwrap();
        assert!((d - 40.0).abs() < 1e-3, "{d}");
        assert_eq!(
            distance_to_target(&pose, &request(f32::NAN, 0.0, 0.0)),
            None
        );
    }

    #[test]
    fn sliders_clamp_into_the_limits() {
        let arm = Arm::paper();
        let j = joints_from_sliders(&arm, [500.0, -500.0, f32::NAN, 10.0]);
        assert_eq!(j.base, arm.limits[0].max);
        assert_eq!(j.shoulder, arm.limits[1].min);
        assert!(arm.limits[2].contains(j.elbow));
    }

    #[test]
    fn fixed_has_no_negative_zero() {
        assert_eq!(fixed(-0.001, 2), "0.00");
        assert_eq!(fixed(-0.01, 2), "-0.01");
        assert_eq!(fixed(1500.0, 1), "1500.0");
        assert_eq!(fixed(-12.345_6, 2), "-12.35");
    }
}
