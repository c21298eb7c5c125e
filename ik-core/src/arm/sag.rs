//! Gravity sag and its compensation: the part of the arm model that says where a servo must be
//! told to go so that, bent by gravity, its joint lands where the solver asked.
//!
//! A pitch joint under a gravity torque `τ_j` gives by `c_j · τ_j` (its compliance `c_j`, rad per
//! N·m): told `q`, it lands at `q + s(q)` with `s_j(q) = c_j · τ_j(q)` (base: 0, it turns about a
//! vertical axis). The solver's joints `θ` are where the joints should *land*; the servos are told
//! the `q` that solves `q + s(q) = θ`, found by the fixed-point step `q ← θ − s(q)` from `q = θ`
//! ([`Arm::servo_pose`]). The step contracts when the sag changes slowly with the pose: its rate
//! is at most `3 · c_j · g · Σm · R` (every mass at the full reach R), which [`Arm::validate`]
//! keeps under a half by refusing a worst-case sag over [`MAX_SAG_DEG`]; a real hobby arm's is
//! a tenth of that or less, and the step settles in three to five rounds (4° per N·m on every
//! pitch joint, 14 targets across the workspace: 3–4 rounds bare, 4–5 with a 200 g payload).
//!
//! Where it applies: once, where joint angles become servo pulses — [`Arm::pulses_us`] in the
//! page, and the firmware's pulse update for every move it makes (its own `G0` IK, streamed
//! joints and programs alike). The joints the page shows, sends and plans with are the landed
//! ones; nothing upstream of the pulses knows about sag, so it is never corrected twice.
//!
//! The gravity torques are the error model's ([`crate::error_model`]), from the same [`Masses`]:
//! links lumped at their midpoints, the elbow and wrist servos at their axes, a payload at the
//! tip.

use core::fmt;

use super::Arm;
use crate::joints::{Joint, Joints, Pose};
use crate::math::deg;

/// Standard gravity (m/s²).
pub const GRAVITY: f32 = 9.806_65;

/// Largest compliance magnitude an arm may have (° per N·m): what the wire carries (0.01 steps
/// in an `i16`, ±327) and far past any servo (an MG996R gives about 4).
pub const MAX_COMPLIANCE_DEG_PER_NM: f32 = 300.0;

/// Heaviest single mass an arm may have (kg): what the wire carries in grams (a `u16`).
pub const MAX_MASS_KG: f32 = 65.0;

/// Largest worst-case sag a joint may have (°): compliance × the torque of every mass held out
/// at full reach. Past it the compensation's fixed point may not converge — and such an arm
/// wants stiffer servos or lighter links, not a correction.
pub const MAX_SAG_DEG: f32 = 9.0;

/// Fixed-point rounds at most; the bound on the sag keeps their rate under ½, so 24 rounds take
/// even the worst allowed arm's first error of 9° below 10⁻⁶ rad.
const ROUNDS: usize = 24;

/// A round that changes no joint by more than this (rad, 0.00006°: a thousandth of a hobby
/// servo's resolution) ends the search. Not finer: an f32 angle near 2 rad is only resolved to
/// about 2.4·10⁻⁷ rad, and a threshold under that made rounds run to the cap chasing rounding.
const SETTLED_RAD: f32 = 1e-6;

/// The masses gravity pulls on (kg). Links are lumped at their midpoints.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Masses {
    /// Upper arm, forearm and hand (with the wrist-roll and gripper servos and the jaws), each at
    /// its link's midpoint (kg).
    pub link_kg: [f32; 3],
    /// The elbow servo, at the elbow axis (kg).
    pub elbow_servo_kg: f32,
    /// The wrist-pitch servo, at the wrist axis (kg).
    pub wrist_servo_kg: f32,
    /// What the gripper holds, at the tool tip (kg).
    pub payload_kg: f32,
}

impl Masses {
    /// The paper's kind of arm: printed or sheet-metal links of 40, 30 and (hand with two small
    /// servos and jaws) 60 g, 55 g MG996R servos at the elbow and wrist, no payload.
    pub const HOBBY: Self = Self {
        link_kg: [0.040, 0.030, 0.060],
        elbow_servo_kg: 0.055,
        wrist_servo_kg: 0.055,
        payload_kg: 0.0,
    };

    /// Every mass, in the order the wire and the file list them: the three links, the elbow
    /// servo, the wrist servo, the payload.
    #[must_use]
    pub const fn to_array(&self) -> [f32; 6] {
        let l = self.link_kg;
        [
            l[0],
            l[1],
            l[2],
            self.elbow_servo_kg,
            self.wrist_servo_kg,
            self.payload_kg,
        ]
    }

    /// The masses from [`Masses::to_array`]'s order.
    #[must_use]
    pub const fn from_array(m: [f32; 6]) -> Self {
        Self {
            link_kg: [m[0], m[1], m[2]],
            elbow_servo_kg: m[3],
            wrist_servo_kg: m[4],
            payload_kg: m[5],
        }
    }

    /// The mass beyond each pitch joint (shoulder, elbow, wrist; kg).
    fn beyond(&self) -> [f32; 3] {
        let [l0, l1, l2, elbow, wrist, payload] = self.to_array();
        let hand = wrist + l2 + payload;
        let forearm = elbow + l1 + hand;
        [l0 + forearm, forearm, hand]
    }
}

/// The arm's gravity sag: how far each pitch joint gives under the torque of [`Masses`]. All
/// compliances zero ([`Sag::NONE`], the default) is a rigid arm: no compensation, the pulses
/// exactly the servo mapping's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sag {
    /// Compliance of the shoulder, elbow and wrist-pitch servos (° per N·m): how far each gives
    /// under a gravity torque. Fitted by `reachlab calibrate`; negative where a spring
    /// over-balances the joint.
    pub compliance_deg_per_nm: [f32; 3],
    /// What gravity pulls on.
    pub masses: Masses,
}

impl Default for Sag {
    fn default() -> Self {
        Self::NONE
    }
}

/// What is wrong with an arm's sag.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum SagProblem {
    /// A compliance is not finite or beyond ±[`MAX_COMPLIANCE_DEG_PER_NM`].
    Compliance {
        /// The joint.
        joint: Joint,
        /// The value given (° per N·m).
        value: f32,
    },
    /// A mass is not finite, negative, or over [`MAX_MASS_KG`].
    Mass {
        /// The mass's name in the arm file ("payload_kg", …).
        name: &'static str,
        /// The value given (kg).
        value: f32,
    },
    /// The worst-case sag of a joint is over [`MAX_SAG_DEG`].
    TooLarge {
        /// The joint.
        joint: Joint,
        /// Its worst-case sag (°).
        worst_deg: f32,
    },
}

impl fmt::Display for SagProblem {
    /// `{:#}` in plain ASCII for a serial console.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let d = super::degree_sign(f);
        match *self {
            Self::Compliance { joint, value } => write!(
                f,
                "{joint} sag compliance {value}{d} per N*m is not usable; give a number within +-{MAX_COMPLIANCE_DEG_PER_NM}"
            ),
            Self::Mass { name, value } => write!(
                f,
                "sag mass {name} = {value} kg is not usable; give 0 to {MAX_MASS_KG} kg"
            ),
            Self::TooLarge { joint, worst_deg } => write!(
                f,
                "{joint} would sag up to {worst_deg:.1}{d} with every mass at full reach, over the {MAX_SAG_DEG}{d} the compensation handles; check the compliance and masses, or stiffen the joint"
            ),
        }
    }
}

const MASS_NAMES: [&str; 6] = [
    "upper_arm_kg",
    "forearm_kg",
    "hand_kg",
    "elbow_servo_kg",
    "wrist_servo_kg",
    "payload_kg",
];

const PITCH_JOINTS: [Joint; 3] = [Joint::Shoulder, Joint::Elbow, Joint::WristPitch];

impl Sag {
    /// A rigid arm: no sag, no compensation.
    pub const NONE: Self = Self {
        compliance_deg_per_nm: [0.0; 3],
        masses: Masses::HOBBY,
    };

    /// Whether this is a rigid arm (every compliance zero): then [`Arm::servo_pose`] is the
    /// identity and costs nothing.
    #[must_use]
    pub fn is_none(&self) -> bool {
        self.compliance_deg_per_nm.iter().all(|&c| c == 0.0)
    }

    /// Checks the numbers, and that the worst-case sag on an arm of these lengths stays under
    /// [`MAX_SAG_DEG`] (so that the compensation converges).
    ///
    /// # Errors
    /// The first [`SagProblem`].
    pub fn validate(&self, arm: &Arm) -> Result<(), SagProblem> {
        for (&joint, &value) in PITCH_JOINTS.iter().zip(&self.compliance_deg_per_nm) {
            if !(value.is_finite() && value.abs() <= MAX_COMPLIANCE_DEG_PER_NM) {
                return Err(SagProblem::Compliance { joint, value });
            }
        }
        for (&name, value) in MASS_NAMES.iter().zip(self.masses.to_array()) {
            if !(0.0..=MAX_MASS_KG).contains(&value) {
                return Err(SagProblem::Mass { name, value });
            }
        }
        // Every mass beyond a joint held straight out at the reach from that joint: the largest
        // torque any pose can put on it (cm → m).
        let reach = [arm.l1 + arm.l2 + arm.l3, arm.l2 + arm.l3, arm.l3];
        let beyond = self.masses.beyond();
        for j in 0..3 {
            let torque = GRAVITY * beyond[j] * reach[j] * 0.01;
            let worst_deg = (self.compliance_deg_per_nm[j] * torque).abs();
            if worst_deg > MAX_SAG_DEG {
                return Err(SagProblem::TooLarge {
                    joint: PITCH_JOINTS[j],
                    worst_deg,
                });
            }
        }
        Ok(())
    }

    /// How far each joint gives at a pose (rad), base first (always 0).
    #[must_use]
    pub fn deflection(&self, arm: &Arm, joints: &Joints) -> Joints {
        if self.is_none() {
            return Joints::default();
        }
        let t = gravity_torques_nm(arm, &self.masses, joints);
        let s = |j: usize| deg(self.compliance_deg_per_nm[j]) * t[j];
        Joints {
            base: 0.0,
            shoulder: s(0),
            elbow: s(1),
            wrist_pitch: s(2),
        }
    }
}

/// The gravity torque of `masses` about the shoulder, elbow and wrist-pitch axes at a pose (N·m),
/// positive in the direction that lifts the arm: `τ_j = −g Σ m_i · (p_i − o_j)·h` over the masses
/// beyond joint `j`, `h` the arm plane's outward direction.
#[must_use]
pub fn gravity_torques_nm(arm: &Arm, masses: &Masses, joints: &Joints) -> [f32; 3] {
    let ch = arm.forward(joints);
    let h = ch.base.x_axis;
    let m = masses;
    let mid = |a: glam::Vec3, b: glam::Vec3| 0.5 * (a + b);
    // Every mass, with the first joint it hangs beyond (0 shoulder, 1 elbow, 2 wrist).
    let points = [
        (0, m.link_kg[0], mid(ch.shoulder.origin, ch.elbow.origin)),
        (1, m.elbow_servo_kg, ch.elbow.origin),
        (1, m.link_kg[1], mid(ch.elbow.origin, ch.wrist.origin)),
        (2, m.wrist_servo_kg, ch.wrist.origin),
        (2, m.link_kg[2], mid(ch.wrist.origin, ch.tool.origin)),
        (2, m.payload_kg, ch.tool.origin),
    ];
    let axes = [ch.shoulder.origin, ch.elbow.origin, ch.wrist.origin];
    core::array::from_fn(|j| {
        let moment: f32 = points
            .iter()
            .filter(|(first, _, _)| *first >= j)
            .map(|(_, kg, p)| kg * (*p - axes[j]).dot(h))
            .sum();
        // cm → m.
        -GRAVITY * moment * 0.01
    })
}

impl Arm {
    /// The joints the servos are told so that, bent by gravity, the arm lands at `joints`: the
    /// `q` with `q + sag(q) = joints` ([the module](self)). `joints` itself for a rigid arm.
    #[must_use]
    pub fn servo_joints(&self, joints: &Joints) -> Joints {
        if self.sag.is_none() {
            return *joints;
        }
        let target = joints.to_array();
        let mut q = *joints;
        for _ in 0..ROUNDS {
            let s = self.sag.deflection(self, &q).to_array();
            let next = Joints::new(
                target[0] - s[0],
                target[1] - s[1],
                target[2] - s[2],
                target[3] - s[3],
            );
            let moved = next
                .to_array()
                .iter()
                .zip(q.to_array())
                .fold(0.0f32, |m, (a, b)| m.max((a - b).abs()));
            q = next;
            if moved <= SETTLED_RAD {
                break;
            }
        }
        q
    }

    /// [`Arm::servo_joints`] for a whole pose: wrist roll and the gripper carry no modelled sag.
    #[must_use]
    pub fn servo_pose(&self, pose: Pose) -> Pose {
        if self.sag.is_none() {
            return pose;
        }
        pose.with_joints(self.servo_joints(&pose.joints))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::format;
    use std::string::ToString;

    /// The paper's arm with an MG996R-like 4° per N·m on every pitch joint and a 100 g payload.
    fn sagging() -> Arm {
        let mut arm = Arm::paper();
        arm.sag = Sag {
            compliance_deg_per_nm: [4.0, 5.0, 3.0],
            masses: Masses {
                payload_kg: 0.1,
                ..Masses::HOBBY
            },
        };
        arm
    }

    #[test]
    fn the_servos_are_told_what_lands_on_the_asked_joints() {
        let arm = sagging();
        assert_eq!(arm.validate(), Ok(()));
        for d in [
            [0.0, 90.0, 0.0, 0.0],
            [30.0, 30.0, -20.0, -40.0],
            [-70.0, 150.0, 60.0, 30.0],
            [10.0, 10.0, 80.0, -80.0],
        ] {
            let asked = Joints::from_degrees(d);
            let told = arm.servo_joints(&asked);
            let landed = told.to_array();
            let s = arm.sag.deflection(&arm, &told).to_array();
            for j in 0..4 {
                assert!(
                    (landed[j] + s[j] - asked.to_array()[j]).abs() < 1e-6,
                    "{d:?}: joint {j}"
                );
            }
            // The base never sags; held out, the servos are told to hold higher.
            assert_eq!(told.base, asked.base);
        }
        let out = Joints::from_degrees([0.0, 20.0, 0.0, 0.0]);
        let told = arm.servo_joints(&out);
        assert!(told.shoulder > out.shoulder + deg(0.5), "{told:?}");
    }

    #[test]
    fn a_rigid_arm_is_told_exactly_its_joints() {
        let arm = Arm::paper();
        assert!(arm.sag.is_none());
        let j = Joints::from_degrees([12.0, 34.0, -56.0, 7.0]);
        assert_eq!(arm.servo_joints(&j), j);
        let pose = arm.held(j);
        assert_eq!(arm.servo_pose(pose), pose);
    }

    #[test]
    fn an_unusable_sag_is_refused_with_its_reason() {
        let mut arm = sagging();
        arm.sag.compliance_deg_per_nm[1] = f32::NAN;
        let e = arm.sag.validate(&arm).unwrap_err();
        assert!(matches!(
            e,
            SagProblem::Compliance {
                joint: Joint::Elbow,
                ..
            }
        ));
        let mut arm = sagging();
        arm.sag.masses.payload_kg = -0.1;
        assert_eq!(
            arm.sag.validate(&arm),
            Err(SagProblem::Mass {
                name: "payload_kg",
                value: -0.1
            })
        );
        // 60° per N·m with the hobby masses: the shoulder could give 50°.
        let mut arm = sagging();
        arm.sag.compliance_deg_per_nm[0] = 60.0;
        let e = arm.sag.validate(&arm).unwrap_err();
        let SagProblem::TooLarge { joint, worst_deg } = e else {
            panic!("{e:?}");
        };
        assert_eq!(joint, Joint::Shoulder);
        assert!(worst_deg > MAX_SAG_DEG, "{worst_deg}");
        assert!(format!("{e:#}").is_ascii());
        assert!(e.to_string().contains("stiffen the joint"), "{e}");
    }

    #[test]
    fn the_worst_allowed_sag_still_converges() {
        // Just under the bound on the shoulder, elbow and wrist together.
        let mut arm = Arm::paper();
        arm.sag.masses.payload_kg = 0.5;
        let reach = [arm.l1 + arm.l2 + arm.l3, arm.l2 + arm.l3, arm.l3];
        let beyond = arm.sag.masses.beyond();
        arm.sag.compliance_deg_per_nm =
            core::array::from_fn(|j| 0.99 * MAX_SAG_DEG / (GRAVITY * beyond[j] * reach[j] * 0.01));
        assert_eq!(arm.sag.validate(&arm), Ok(()));
        let asked = Joints::from_degrees([0.0, 5.0, -5.0, 5.0]);
        let told = arm.servo_joints(&asked);
        let s = arm.sag.deflection(&arm, &told).to_array();
        let (told, asked) = (told.to_array(), asked.to_array());
        for ((q, s), a) in told.iter().zip(s).zip(asked) {
            assert!((q + s - a).abs() < 1e-5);
        }
    }
}
