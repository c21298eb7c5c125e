//! What the page is showing, and every quantity a check may ask of it.
//!
//! The page fills a [`Situation`] from its own state (the arm with its limits, the target, the
//! pitch policy, the result of its solve, the map shown, the answer picked); everything else a
//! check may test — reachability at another pitch, how many branches reach, the pitch range, the
//! sensitivity, a servo pulse, distances — is computed here from those, on demand, with the same
//! ik-core calls the page's maps and readouts use. So a check can never disagree with what the
//! page draws.

use std::borrow::ToOwned;
use std::string::String;

use crate::arm::Arm;
use crate::error::IkError;
use crate::kinematics::inverse::Solver;
use crate::kinematics::target::{PitchPolicy, Solution, Target};
use crate::math::{deg, to_deg};

use super::quantity::Quantity;
pub use crate::workspace::MapMode;

/// The page's state, as a check sees it. Centimetres and radians, as in the rest of ik-core.
#[derive(Clone, Debug, PartialEq)]
pub struct Situation {
    /// The arm, its joint limits as the student has set them.
    pub arm: Arm,
    /// The target (cm) and the page's pitch policy (rad).
    pub target: Target,
    /// What the page's solve gave for that target: the pose (joints, pitch, branch) or why not.
    pub solved: Result<Solution, IkError>,
    /// The map shown.
    pub map: MapMode,
    /// The id of the choice picked for the step's question, if any.
    pub answer: Option<String>,
}

/// A quantity's value in a situation.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// A number, in the quantity's unit (cm, °, µs, cm/°, a count).
    Number(f64),
    /// Yes or no.
    Flag(bool),
    /// One of the quantity's names.
    Name(String),
    /// No value here, and why (a joint angle when the target is not reached).
    Missing(&'static str),
}

impl Situation {
    /// The situation after the page solved `target` on `arm` (any way it likes: `solved` is its
    /// result), showing the sensitivity map, no answer picked.
    #[must_use]
    pub fn new(arm: Arm, target: Target, solved: Result<Solution, IkError>) -> Self {
        Self {
            arm,
            target,
            solved,
            map: MapMode::default(),
            answer: None,
        }
    }

    /// The situation with `target` solved by [`Arm::solve`] (nearest the home pose).
    #[must_use]
    pub fn solve(arm: Arm, target: Target) -> Self {
        let solved = arm.solve(target);
        Self::new(arm, target, solved)
    }

    /// The same, showing another map.
    #[must_use]
    pub fn with_map(self, map: MapMode) -> Self {
        Self { map, ..self }
    }

    /// The same, with a choice picked (its id).
    #[must_use]
    pub fn with_answer(self, answer: &str) -> Self {
        Self {
            answer: Some(answer.to_owned()),
            ..self
        }
    }

    fn point(&self) -> [f32; 3] {
        [self.target.x, self.target.y, self.target.z]
    }

    /// The target with the page's coordinates and another pitch policy.
    fn at(&self, pitch: PitchPolicy) -> Target {
        self.target.with_pitch(pitch)
    }

    /// The value of `quantity` here.
    #[must_use]
    pub fn value(&self, quantity: &Quantity) -> Value {
        use Value::{Flag, Name, Number};
        let n = |v: f32| Number(f64::from(v));
        let name = |s: &str| Name(s.to_owned());
        let [x, y, z] = self.point();
        let arm = &self.arm;
        let solution = self.solved.as_ref().ok();
        const UNREACHED: &str = "the target is not reached, so there is no pose";
        match *quantity {
            Quantity::Target(i) => n(self.point()[i.min(2)]),
            Quantity::PitchMode => name(match self.target.pitch {
                PitchPolicy::Auto { .. } => "auto",
                PitchPolicy::Fixed(_) => "fixed",
            }),
            Quantity::PitchDeg => n(to_deg(self.target.pitch.angle())),
            Quantity::Reachable => Flag(solution.is_some()),
            Quantity::Failure => name(self.solved.as_ref().err().map_or("none", IkError::code)),
            Quantity::FailureJoint => name(match self.solved {
                Err(IkError::JointLimit { joint, .. }) => joint.key(),
                _ => "none",
            }),
            Quantity::Branch => name(solution.map_or("none", |s| s.branch.name())),
            Quantity::JointDeg(j) => match solution {
                Some(s) => n(to_deg(s.joints.to_array()[j.index().min(3)])),
                None => Value::Missing(UNREACHED),
            },
            Quantity::ToolPitchDeg => match solution {
                Some(s) => n(to_deg(s.pitch)),
                None => Value::Missing(UNREACHED),
            },
            Quantity::LimitMin(j) => n(to_deg(arm.limit(j).min)),
            Quantity::LimitMax(j) => n(to_deg(arm.limit(j).max)),
            Quantity::LimitSpan(j) => n(to_deg(arm.limit(j).max - arm.limit(j).min)),
            Quantity::Map => name(self.map.key()),
            Quantity::Answer => name(self.answer.as_deref().unwrap_or("none")),
            Quantity::ArmLength(i) => n([arm.l1, arm.l2, arm.l3, arm.base_height][i.min(3)]),
            Quantity::DistanceBase => n((x * x + y * y + z * z).sqrt()),
            Quantity::DistanceAxis => n((x * x + y * y).sqrt()),
            Quantity::DistanceShoulder => {
                let h = z - arm.base_height;
                n((x * x + y * y + h * h).sqrt())
            }
            Quantity::MaxReach => n(Solver::new(arm).max_reach()),
            Quantity::MinReach => n(Solver::new(arm).min_reach()),
            Quantity::ReachableAtPitch(p) => {
                Flag(arm.solve(self.at(PitchPolicy::Fixed(deg(p)))).is_ok())
            }
            Quantity::InLimitBranches(pitch) => {
                let policy = pitch.map_or(self.target.pitch, |p| PitchPolicy::Fixed(deg(p)));
                let count = arm
                    .solutions(self.at(policy))
                    .map_or(0, |s| s.in_limits().count());
                Number(count as f64)
            }
            Quantity::PitchRange => {
                let width = Solver::new(arm)
                    .pitch_set(self.point())
                    .map_or(0.0, |s| s.width());
                n(to_deg(width))
            }
            Quantity::Sensitivity => match solution {
                Some(s) => n(arm.sensitivity(&s.joints).combined),
                None => Value::Missing(UNREACHED),
            },
            Quantity::Pulse(j) => match solution {
                Some(s) => match arm.pulses_us(&s.joints) {
                    Ok(p) => n(p[j.index()]),
                    Err(_) => Value::Missing("the pose maps outside a servo's pulse range"),
                },
                None => Value::Missing(UNREACHED),
            },
        }
    }
}
