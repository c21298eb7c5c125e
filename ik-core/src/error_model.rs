//! The error model: where an open-loop hobby-servo arm's tip goes when it is told to go somewhere,
//! the paper's Table III (its error sources, named only in words) made into numbers.
//!
//! Each active joint `j` lands at `θ_j + δ_j` instead of the commanded `θ_j`, with
//!
//! ```text
//! δ_j = s_j(θ)                          gravity sag: c_j · τ_j(θ), c_j compliance (rad per N·m),
//!                                       τ_j the gravity torque about joint j (N·m, + lifts the arm)
//!     + b_j/2 · sign(τ_j)               backlash, taken up by gravity where |τ_j| > TORQUE_HOLD_NM;
//!                                       elsewhere (and always at the base) ±b_j/2 at random
//!     + U(±d_j/2)                       deadband d_j = deadband_us / (µs per degree of the joint)
//!     + U(±r_j/2)                       angular resolution r_j (potentiometer and servo ADC)
//!     + U(±q_j/2)                       PWM quantisation q_j = 1.22 µs / (µs per degree)
//! ```
//!
//! The first two are systematic (a bias for a given pose), the rest random and independent. The
//! gravity torque about a pitch joint at `o_j` sums every mass `m_i` beyond it at `p_i`:
//! `τ_j = −g Σ m_i · (p_i − o_j)·h`, `h` the horizontal outward direction of the arm's plane, so a
//! mass held out in front makes τ negative and the joint droops (δ < 0). The masses
//! ([`Masses`]) sit at the links' midpoints, the elbow and wrist-pitch servos at their axes and a
//! payload at the tip; they live in this model's parameters, with defaults for the paper's kind
//! of arm (MG996R-class 55 g servos, printed links). An arm that compensates its sag
//! ([`crate::arm::Sag`]) is left with this model's sag less its own ([`ErrorModel::sag`]).
//!
//! The tip error `e = FK(θ + δ) − FK(θ)` is propagated two ways:
//! - linearised ([`ErrorModel::linearised`]): the bias through FK, `E[e] ≈ FK(θ + E δ) − FK(θ)`,
//!   and the random part through the position Jacobian there ([`Arm::position_jacobian`]),
//!   `Cov[e] ≈ J·diag(Var δ)·Jᵀ`; cheap enough for a map ([`ErrorModel::map_linearised`]), no
//!   allocation, no_std;
//! - Monte Carlo (`ErrorModel::monte_carlo`, feature `error-model`): `δ` drawn from a seeded
//!   PCG generator, the full FK per sample, percentiles of `|e|`. The tests check the two agree
//!   at five poses across the workspace, for the default model and one with 2.5 times its sag and
//!   four times its backlash: the Euclidean RMS within 1 % (measured: 0.36 % at worst), each
//!   axis's mean within 0.02 cm (0.012) and its RMS within 0.02 cm + 2 % (0.016 cm). What is left
//!   is FK's curvature over the random part (second order in its fraction of a degree) and the
//!   sampling error of 2·10⁴ draws.
//!
//! Units at the interface: cm, degrees, µs, kg, N·m; radians inside.

use crate::Solver;
use crate::arm::Arm;
use crate::joints::Joints;
use crate::kinematics::target::{PitchPolicy, Target};
use crate::math::{deg, sqrt};
use crate::workspace::{MapSizeMismatch, PlaneGrid};

#[cfg(feature = "error-model")]
mod monte_carlo;
#[cfg(all(test, feature = "error-model"))]
mod tests;

#[cfg(feature = "error-model")]
pub use monte_carlo::{AxisSpread, MIN_SAMPLES, MonteCarlo};

pub use crate::arm::sag::{GRAVITY, Masses};

/// The ESP32-C3's LEDC step at 50 Hz with 14-bit duty: 20 000 µs / 2¹⁴ ≈ 1.22 µs.
pub const LEDC_STEP_US: f32 = 20_000.0 / 16_384.0;

/// Gravity torque (N·m) below which a joint's backlash is not taken up: the gear floats within
/// its play and lands on either side at random. About 1 % of an MG996R's stall torque.
pub const TORQUE_HOLD_NM: f32 = 0.01;

/// One servo's error sources, in the units of its data sheet.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ServoErrors {
    /// Dead band (µs): the pulse change the servo ignores. MG996R data sheets give 5 µs.
    pub deadband_us: f32,
    /// Angular resolution (°): the smallest step the potentiometer and controller resolve.
    pub resolution_deg: f32,
    /// Backlash (°): total play of the gear train at the output.
    pub backlash_deg: f32,
}

impl ServoErrors {
    /// A metal-gear MG996R-class servo: 5 µs dead band, 0.2° resolution, 0.5° backlash.
    pub const HOBBY: Self = Self {
        deadband_us: 5.0,
        resolution_deg: 0.2,
        backlash_deg: 0.5,
    };
}

/// The error model's parameters. [`ErrorModel::HOBBY`] is the documented default; every number
/// is a guess for a typical hobby arm until fitted (the `calibrate` feature's `fit_model`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ErrorModel {
    /// The four active joints' servos, base first.
    pub servos: [ServoErrors; 4],
    /// PWM step of the controller (µs); [`LEDC_STEP_US`] on the C3.
    pub pwm_step_us: f32,
    /// Compliance of the shoulder, elbow and wrist-pitch servos under load (° per N·m): how far
    /// each gives under a gravity torque.
    pub sag_deg_per_nm: [f32; 3],
    /// What gravity pulls on.
    pub masses: Masses,
}

impl Default for ErrorModel {
    fn default() -> Self {
        Self::HOBBY
    }
}

/// The per-joint decomposition of `δ` at a pose (rad): its systematic part and the variance of
/// its random part.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointDeviation {
    /// `E[δ_j]`: sag plus backlash taken up by gravity (rad).
    pub bias: Joints,
    /// `Var[δ_j]` of the random sources (rad²), base first.
    pub variance: [f32; 4],
    /// Whether each joint's backlash is random (gravity does not hold it), base first.
    pub backlash_random: [bool; 4],
}

/// The tip error at a pose, the bias through FK and the random part linearised (cm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TipPrediction {
    /// `E[e] ≈ FK(θ + E[δ]) − FK(θ)` (cm).
    pub mean_cm: [f32; 3],
    /// `Cov[e] ≈ J·diag(Var δ)·Jᵀ`, `J` at the biased pose (cm²).
    pub covariance_cm2: [[f32; 3]; 3],
}

impl TipPrediction {
    /// Root mean square of the Euclidean tip error, √(|E e|² + tr Cov e) (cm).
    #[must_use]
    pub fn rms_cm(&self) -> f32 {
        sqrt((0..3).map(|k| self.axis_rms_sq(k)).sum())
    }

    /// Root mean square of the error along axis `k` (0 = x), `√(E[e_k]² + Cov_kk)` (cm).
    #[must_use]
    pub fn axis_rms_cm(&self, k: usize) -> f32 {
        sqrt(self.axis_rms_sq(k))
    }

    fn axis_rms_sq(&self, k: usize) -> f32 {
        self.mean_cm[k] * self.mean_cm[k] + self.covariance_cm2[k][k]
    }
}

impl ErrorModel {
    /// The documented defaults: [`ServoErrors::HOBBY`] on every joint, the C3's LEDC step, 4° per
    /// N·m of compliance (an MG996R gives about 2° at half its 1 N·m stall torque), and
    /// [`Masses::HOBBY`].
    pub const HOBBY: Self = Self {
        servos: [ServoErrors::HOBBY; 4],
        pwm_step_us: LEDC_STEP_US,
        sag_deg_per_nm: [4.0; 3],
        masses: Masses::HOBBY,
    };

    /// The gravity torque about the shoulder, elbow and wrist-pitch axes at a pose (N·m), positive
    /// in the direction that lifts the arm, from this model's masses.
    #[must_use]
    pub fn gravity_torques_nm(&self, arm: &Arm, joints: &Joints) -> [f32; 3] {
        crate::arm::sag::gravity_torques_nm(arm, &self.masses, joints)
    }

    /// The gravity sag left at a pose (rad), base first (the base turns about a vertical axis:
    /// no sag): this model's sag less what the arm compensates ([`crate::arm::Sag`]). The arm's
    /// servos are told `q = θ − s_arm(q)`, so they land at `q + s(q) ≈ θ + s(θ) − s_arm(θ)` to
    /// first order: an arm compensating exactly the model's sag is left with none.
    #[must_use]
    pub fn sag(&self, arm: &Arm, joints: &Joints) -> Joints {
        let t = self.gravity_torques_nm(arm, joints);
        let compensated = arm.sag.deflection(arm, joints);
        let s = |j: usize| deg(self.sag_deg_per_nm[j]) * t[j];
        Joints {
            base: 0.0,
            shoulder: s(0) - compensated.shoulder,
            elbow: s(1) - compensated.elbow,
            wrist_pitch: s(2) - compensated.wrist_pitch,
        }
    }

    /// The systematic part and the random variance of each joint's deviation at a pose.
    #[must_use]
    pub fn deviation(&self, arm: &Arm, joints: &Joints) -> JointDeviation {
        let sag = as_array(self.sag(arm, joints));
        let t = self.gravity_torques_nm(arm, joints);
        let mut bias = [0.0; 4];
        let mut variance = [0.0; 4];
        let mut backlash_random = [true; 4];
        let channels = &arm.calibration.channels;
        for j in 0..4 {
            let s = &self.servos[j];
            let per_us = 1.0 / channels[j].us_per_deg;
            let half_backlash = 0.5 * deg(s.backlash_deg);
            bias[j] = sag[j];
            let torque = if j == 0 { 0.0 } else { t[j - 1] };
            if torque.abs() > TORQUE_HOLD_NM {
                bias[j] += half_backlash * torque.signum();
                backlash_random[j] = false;
            } else {
                // ±b/2 with equal odds.
                variance[j] += half_backlash * half_backlash;
            }
            // A uniform variable of width w has variance w²/12.
            for width in [
                deg(s.deadband_us * per_us),
                deg(s.resolution_deg),
                deg(self.pwm_step_us * per_us),
            ] {
                variance[j] += width * width / 12.0;
            }
        }
        JointDeviation {
            bias: from_array(bias),
            variance,
            backlash_random,
        }
    }

    /// The tip error at a pose: the systematic part exactly, `E[e] ≈ FK(θ + E δ) − FK(θ)` (one
    /// extra FK), and the random part to first order through the position Jacobian at the biased
    /// pose, `Cov[e] ≈ J·diag(Var δ)·Jᵀ`. Linearising the bias too (`J·E δ`) would be off by FK's
    /// curvature, `r·|E δ|²/2`: 0.03–0.07 cm for the default model's 2–4° of sag at 30 cm.
    #[must_use]
    pub fn linearised(&self, arm: &Arm, joints: &Joints) -> TipPrediction {
        let d = self.deviation(arm, joints);
        let q = as_array(*joints);
        let bias = as_array(d.bias);
        let biased = from_array(core::array::from_fn(|j| q[j] + bias[j]));
        let jac = arm.position_jacobian(&biased);
        let (to, from) = (arm.tip(&biased), arm.tip(joints));
        let mean_cm = core::array::from_fn(|k| to[k] - from[k]);
        let covariance_cm2 = core::array::from_fn(|a| {
            core::array::from_fn(|b| (0..4).map(|j| jac[j][a] * jac[j][b] * d.variance[j]).sum())
        });
        TipPrediction {
            mean_cm,
            covariance_cm2,
        }
    }

    /// The predicted RMS tip error (cm, linearised) over a planar grid, each point solved with
    /// `pitch` near the arm's home pose; NaN where the arm cannot reach. Returns how many points
    /// were reached. The page's "predicted error" map.
    ///
    /// # Errors
    /// [`MapSizeMismatch`] when `out` is not one entry per grid point; nothing is written.
    pub fn map_linearised(
        &self,
        solver: &Solver,
        grid: &PlaneGrid,
        pitch: PitchPolicy,
        out: &mut [f32],
    ) -> Result<usize, MapSizeMismatch> {
        if out.len() != grid.len() {
            return Err(MapSizeMismatch {
                points: grid.len(),
                buffer: out.len(),
            });
        }
        let arm = solver.arm();
        let mut reached = 0;
        for j in 0..grid.size[1] {
            for i in 0..grid.size[0] {
                let p = grid.point(i, j);
                let target = Target::new(p[0], p[1], p[2]).with_pitch(pitch);
                out[j * grid.size[0] + i] = match solver.solve_near(target, &arm.home.joints) {
                    Ok(s) => {
                        reached += 1;
                        self.linearised(arm, &s.joints).rms_cm()
                    }
                    Err(_) => f32::NAN,
                };
            }
        }
        Ok(reached)
    }
}

/// The four joints as an array, base first.
pub(crate) fn as_array(j: Joints) -> [f32; 4] {
    [j.base, j.shoulder, j.elbow, j.wrist_pitch]
}

/// Four joints from an array, base first.
pub(crate) fn from_array(a: [f32; 4]) -> Joints {
    Joints {
        base: a[0],
        shoulder: a[1],
        elbow: a[2],
        wrist_pitch: a[3],
    }
}
