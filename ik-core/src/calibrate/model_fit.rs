//! The error model's own parameters fitted to measured rows: a scale `k` on its sag compliances
//! (the masses and the compliances' ratios kept) and the pitch joints' backlash `b` (°), with
//! the model's systematic error as the prediction,
//!
//! ```text
//! tip = FK(θ + k·c ⊙ τ(θ) + sign(τ)·b/2)      (backlash only where |τ| > TORQUE_HOLD_NM)
//! ```
//!
//! The random sources (dead band, resolution, PWM step) have mean zero and cannot be fitted to
//! one measurement per target; [`ModelFit::random_rms_cm`] is what they predict, for comparison
//! with what the fit leaves. Two parameters from ten rows is little: the standard errors say how
//! little, and a large unexplained share says the arm has errors the model does not know (zero
//! offsets, link lengths — the calibration's job).

use std::vec::Vec;

use super::least_squares::{self, Model, Row};
use super::model::{self, Nominal};
use super::{CalibrateError, Observation, rows_of};
use crate::arm::Arm;
use crate::error_model::{ErrorModel, TORQUE_HOLD_NM};

/// The fit of the error model to a data set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelFit {
    /// Rows used.
    pub rows: usize,
    /// The factor on the model's sag compliances that fits best (1 = the model as given).
    pub sag_scale: f64,
    /// Its standard error.
    pub sag_scale_error: f64,
    /// The pitch joints' backlash that fits best (°).
    pub backlash_deg: f64,
    /// Its standard error (°).
    pub backlash_error_deg: f64,
    /// RMS of the measured error |measured − FK(commanded)| (cm).
    pub measured_rms_cm: f64,
    /// RMS of what the fitted model leaves, |measured − prediction| (cm).
    pub unexplained_rms_cm: f64,
    /// The share of the measured error's sum of squares the fitted model explains,
    /// 1 − Σ|measured − prediction|² / Σ|measured − FK(commanded)|²: an R² about the perfect arm.
    pub explained_fraction: f64,
    /// The RMS tip error the model's random sources predict, averaged over the rows (cm).
    pub random_rms_cm: f64,
}

struct SourcesModel {
    nominal: Nominal,
    compliance: [f64; 3],
}

impl Model for SourcesModel {
    fn predict(&self, p: &[f64], q: &[f64; 4]) -> [f64; 3] {
        let t = model::torques(&self.nominal.lengths, &self.nominal.masses, q);
        let half_backlash = 0.5 * p[1];
        let mut a = *q;
        for j in 0..3 {
            a[j + 1] += p[0] * self.compliance[j] * t[j];
            if t[j].abs() > f64::from(TORQUE_HOLD_NM) {
                a[j + 1] += half_backlash * t[j].signum();
            }
        }
        model::tip(&self.nominal.lengths, &a)
    }

    fn step(&self, _k: usize) -> f64 {
        1e-6
    }

    /// The sag scale's typical size is 1 (the model as given); backlash's half a degree.
    fn scale(&self, k: usize) -> f64 {
        if k == 0 { 1.0 } else { 0.5f64.to_radians() }
    }
}

/// Fits the model's sag scale and backlash to the rows, on `arm`.
///
/// # Errors
/// [`CalibrateError`]: fewer than 2 rows, or no convergence.
pub fn fit_model(
    arm: &Arm,
    observations: &[Observation],
    error_model: &ErrorModel,
) -> Result<ModelFit, CalibrateError> {
    if observations.len() < 2 {
        return Err(CalibrateError::TooFewRows {
            rows: observations.len(),
        });
    }
    let sources = SourcesModel {
        nominal: Nominal::new(arm, error_model.masses),
        compliance: error_model
            .sag_deg_per_nm
            .map(|c| f64::from(c).to_radians()),
    };
    let rows: Vec<Row> = rows_of(observations);
    let start = [
        1.0,
        f64::from(error_model.servos[1].backlash_deg).to_radians(),
    ];
    let p = least_squares::fit(&sources, &rows, &[0, 1], &start)
        .map_err(|reason| CalibrateError::NotConverged { reason })?;
    let errors = least_squares::standard_errors(&sources, &rows, &p, &[0, 1]);
    let measured: Vec<f64> = rows
        .iter()
        .flat_map(|r| {
            let t = model::tip(&sources.nominal.lengths, &r.q);
            [t[0] - r.actual[0], t[1] - r.actual[1], t[2] - r.actual[2]]
        })
        .collect();
    let left = least_squares::residuals(&sources, &rows, &p);
    let sum_sq = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>();
    let random_rms_cm = {
        let total: f64 = observations
            .iter()
            .map(|o| {
                let c = error_model.linearised(arm, &o.commanded).covariance_cm2;
                f64::from(c[0][0] + c[1][1] + c[2][2])
            })
            .sum();
        (total / observations.len() as f64).sqrt()
    };
    Ok(ModelFit {
        rows: rows.len(),
        sag_scale: p[0],
        sag_scale_error: errors[0],
        backlash_deg: p[1].to_degrees(),
        backlash_error_deg: errors[1].to_degrees(),
        measured_rms_cm: least_squares::rms(&measured),
        unexplained_rms_cm: least_squares::rms(&left),
        explained_fraction: 1.0 - sum_sq(&left) / sum_sq(&measured),
        random_rms_cm,
    })
}
