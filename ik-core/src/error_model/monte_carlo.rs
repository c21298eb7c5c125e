//! Monte Carlo of the tip error at one pose: `δ` drawn per sample from the model's sources (the
//! bias, each uniform source, the random backlash as ±b/2), the tip by full forward kinematics,
//! then the distribution of `e = FK(θ + δ) − FK(θ)`.
//!
//! The generator is PCG64 (`rand_pcg::Mcg128Xsl64`), seeded by the caller: the same seed gives the
//! same samples, here and in the page. Uniform numbers take the top 24 bits of a draw, which is
//! every f32 in [0, 1) a step of 2⁻²⁴ apart.

use std::vec::Vec;

use rand_core::Rng;
use rand_pcg::Mcg128Xsl64;

use super::{ErrorModel, as_array, from_array};
use crate::arm::Arm;
use crate::joints::Joints;
use crate::math::{deg, sqrt};

/// Fewest samples [`ErrorModel::monte_carlo`] takes: below 10⁴ the 99th percentile rests on under
/// a hundred samples.
pub const MIN_SAMPLES: usize = 10_000;

/// The error along one axis over the samples (cm).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct AxisSpread {
    /// Mean (cm).
    pub mean_cm: f32,
    /// Root mean square (cm).
    pub rms_cm: f32,
    /// Standard deviation about the mean (cm).
    pub std_cm: f32,
}

/// The tip-error distribution at one pose.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct MonteCarlo {
    /// Samples drawn.
    pub samples: usize,
    /// Mean Euclidean error |e| (cm).
    pub mean_cm: f32,
    /// Root mean square of |e| (cm).
    pub rms_cm: f32,
    /// 5th percentile of |e| (cm).
    pub p05_cm: f32,
    /// Median of |e| (cm).
    pub p50_cm: f32,
    /// 95th percentile of |e| (cm).
    pub p95_cm: f32,
    /// 99th percentile of |e| (cm).
    pub p99_cm: f32,
    /// Largest |e| drawn (cm).
    pub max_cm: f32,
    /// x, y and z.
    pub axes: [AxisSpread; 3],
}

/// A uniform number in [−0.5, 0.5).
fn centred(rng: &mut Mcg128Xsl64) -> f32 {
    (rng.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0) - 0.5
}

impl ErrorModel {
    /// The tip-error distribution at `joints` from `samples` draws (at least [`MIN_SAMPLES`];
    /// fewer are raised to it), seeded by `seed`.
    #[must_use]
    pub fn monte_carlo(&self, arm: &Arm, joints: &Joints, samples: usize, seed: u64) -> MonteCarlo {
        let samples = samples.max(MIN_SAMPLES);
        let dev = self.deviation(arm, joints);
        let bias = as_array(dev.bias);
        let q = as_array(*joints);
        let nominal = glam::Vec3::from_array(arm.tip(joints));
        let channels = &arm.calibration.channels;
        // Full widths of each joint's uniform sources (rad), and its random half backlash.
        let widths: [[f32; 3]; 4] = core::array::from_fn(|j| {
            let s = &self.servos[j];
            let per_us = 1.0 / channels[j].us_per_deg;
            [
                deg(s.deadband_us * per_us),
                deg(s.resolution_deg),
                deg(self.pwm_step_us * per_us),
            ]
        });
        let half_backlash: [f32; 4] = core::array::from_fn(|j| {
            if dev.backlash_random[j] {
                0.5 * deg(self.servos[j].backlash_deg)
            } else {
                0.0
            }
        });
        // Spread the seed over the 128-bit state (an odd state is what an MCG needs).
        let state = (u128::from(seed) << 64 | u128::from(seed ^ 0x9E37_79B9_7F4A_7C15)) | 1;
        let mut rng = Mcg128Xsl64::new(state);
        let mut norms = Vec::with_capacity(samples);
        let mut sum = [0.0f64; 3];
        let mut sum_sq = [0.0f64; 3];
        for _ in 0..samples {
            let drawn: [f32; 4] = core::array::from_fn(|j| {
                let mut d = q[j] + bias[j];
                for w in widths[j] {
                    d += w * centred(&mut rng);
                }
                if half_backlash[j] > 0.0 {
                    let side = if rng.next_u32() & 1 == 0 { -1.0 } else { 1.0 };
                    d += side * half_backlash[j];
                }
                d
            });
            let e = glam::Vec3::from_array(arm.tip(&from_array(drawn))) - nominal;
            for k in 0..3 {
                sum[k] += f64::from(e[k]);
                sum_sq[k] += f64::from(e[k]) * f64::from(e[k]);
            }
            norms.push(e.length());
        }
        norms.sort_unstable_by(f32::total_cmp);
        let n = samples as f64;
        let total: f64 = norms.iter().map(|&v| f64::from(v)).sum();
        let total_sq: f64 = sum_sq.iter().sum();
        // The nearest-rank percentile: the smallest value at or above a fraction p of the samples.
        let pct = |p: f64| norms[((p * n).ceil() as usize).clamp(1, samples) - 1];
        let axes = core::array::from_fn(|k| {
            let mean = sum[k] / n;
            let ms = sum_sq[k] / n;
            AxisSpread {
                mean_cm: mean as f32,
                rms_cm: ms.sqrt() as f32,
                std_cm: sqrt((ms - mean * mean).max(0.0) as f32),
            }
        });
        MonteCarlo {
            samples,
            mean_cm: (total / n) as f32,
            rms_cm: (total_sq / n).sqrt() as f32,
            p05_cm: pct(0.05),
            p50_cm: pct(0.50),
            p95_cm: pct(0.95),
            p99_cm: pct(0.99),
            max_cm: norms[samples - 1],
            axes,
        }
    }
}
