//! Calibration (feature `calibrate`): the arm's systematic errors fitted to an accuracy-lab data
//! set by least squares, so that what is commanded is what the arm does.
//!
//! The model (in `model`, f64): commanded joints `θ` (rad) land at
//!
//! ```text
//! θ' = θ + o                       o: the four joint zero offsets, base first
//!                                  (actual joint = commanded + offset, `solve`'s convention)
//! θ'_j += c_j · τ_j(θ + o)         gravity sag of the shoulder, elbow and wrist pitch: c_j
//!                                  compliance (rad per N·m: the arm's own plus the fitted
//!                                  correction), τ_j the gravity torque of the masses (the
//!                                  arm's when it has sag, else the options')
//! tip = FK(d0 + Δd0, L1 + ΔL1, L2 + ΔL2, L3 + ΔL3; θ')
//! ```
//!
//! and Levenberg–Marquardt (the `levenberg-marquardt` crate, on nalgebra) minimises
//! `Σ |tip − measured|²` over the parameters the rows identify, all starting at zero (the nominal
//! arm). Which ones those are is decided first, in the priority offsets, sag, lengths
//! ([`least_squares`]'s test: the column-scaled Jacobian's condition number at most
//! [`CONDITION_LIMIT`]); each one held is named in [`Fit::held`] with the reason.
//!
//! Commanded joints: a row's `joints_deg` when it has them; else the IK solution of its target on
//! the arm given, with the solver's default auto pitch (nearest straight down) — what `reachlab
//! solve` would have sent. `θ` above is what the servos were told: on an arm with sag, those
//! joints less its compensation ([`Arm::servo_joints`]), as the firmware told them.
//!
//! Where the result goes ([`Fit::corrected_arm`]), each into one place so nothing is corrected
//! twice: the offsets into the servos' zero pulses, the length corrections into the arm's
//! lengths, and the compliances ([`Fit::sag_deg_per_nm`], the arm's own plus the correction)
//! into the arm's [`crate::arm::Sag`], which the pulses compensate. [`Fit::rms_arm_cm`] says
//! what the offsets and lengths alone achieve, the sag left at the arm's own.
//! Cross-validation: each row left out in turn, the rest refitted with the same parameters, the
//! left-out row predicted ([`Fit::cross_validated_rms_cm`]).
//!
//! [`fit_model`] fits the error model's own two numbers to the same rows — a scale on its sag
//! compliances and the pitch joints' backlash — and reports how much of the measured error they
//! explain.

use core::fmt;
use std::string::String;
use std::vec::Vec;

use crate::arm::{Arm, ArmError, Joint, Sag};
use crate::error_model::Masses;

pub mod least_squares;
mod model;
mod model_fit;
mod report;
#[cfg(test)]
mod tests;

pub use crate::lab::commanded::{Commanded, Observation, Skipped, observations};
pub use least_squares::{CONDITION_LIMIT, Held};
pub use model_fit::{ModelFit, fit_model};

use least_squares::Row;
use model::{LENGTH, Nominal, OFFSET, PARAMETERS, SAG};

/// A parameter of the calibration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Parameter {
    /// The zero offset of an active joint (°).
    Offset(Joint),
    /// The gravity-sag compliance of a pitch joint (° per N·m).
    Sag(Joint),
    /// A correction to a length (cm): 0 base height, 1–3 the links L1–L3.
    Length(usize),
}

const LENGTH_NAMES: [&str; 4] = ["base height", "L1 length", "L2 length", "L3 length"];

impl Parameter {
    /// Every parameter, in the priority the identifiability test admits them.
    pub const ALL: [Parameter; PARAMETERS] = [
        Parameter::Offset(Joint::Base),
        Parameter::Offset(Joint::Shoulder),
        Parameter::Offset(Joint::Elbow),
        Parameter::Offset(Joint::WristPitch),
        Parameter::Sag(Joint::Shoulder),
        Parameter::Sag(Joint::Elbow),
        Parameter::Sag(Joint::WristPitch),
        Parameter::Length(0),
        Parameter::Length(1),
        Parameter::Length(2),
        Parameter::Length(3),
    ];

    fn index(self) -> usize {
        match self {
            Self::Offset(j) => OFFSET + j.index(),
            Self::Sag(j) => SAG + j.index() - 1,
            Self::Length(k) => LENGTH + k,
        }
    }

    /// Its value in interface units (°, ° per N·m, cm) from the internal one (rad, cm).
    fn shown(self, value: f64) -> f64 {
        match self {
            Self::Offset(_) | Self::Sag(_) => value.to_degrees(),
            Self::Length(_) => value,
        }
    }

    /// The unit it is shown in.
    #[must_use]
    pub fn unit(self) -> &'static str {
        match self {
            Self::Offset(_) => "deg",
            Self::Sag(_) => "deg/N·m",
            Self::Length(_) => "cm",
        }
    }
}

impl fmt::Display for Parameter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::Offset(j) => write!(f, "{j} offset"),
            Self::Sag(j) => write!(f, "{j} sag"),
            Self::Length(k) => f.write_str(LENGTH_NAMES[k]),
        }
    }
}

/// What to fit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Try the sag compliances (where identifiable).
    pub sag: bool,
    /// Try the length corrections (where identifiable).
    pub lengths: bool,
    /// The masses the sag torques come from.
    pub masses: Masses,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            sag: true,
            lengths: true,
            masses: Masses::HOBBY,
        }
    }
}

/// Why a calibration cannot be made.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum CalibrateError {
    /// Too few measured rows to fit anything.
    TooFewRows {
        /// Rows with a measured tip and commanded joints.
        rows: usize,
    },
    /// The rows identify none of the joint offsets.
    NothingIdentifiable,
    /// The solver stopped without a result.
    NotConverged {
        /// What the solver reported.
        reason: String,
    },
}

impl fmt::Display for CalibrateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooFewRows { rows } => write!(
                f,
                "{rows} measured row(s) with commanded joints; a calibration needs at least 2 (3 for cross-validation), better 10 or more spread over the workspace"
            ),
            Self::NothingIdentifiable => write!(
                f,
                "the rows identify none of the joint offsets; measure targets spread in x, y and z, not all on one point or line"
            ),
            Self::NotConverged { reason } => write!(
                f,
                "the least-squares fit did not converge ({reason}); check the data for a mistyped row, or fit fewer parameters (--no-lengths, --no-sag)"
            ),
        }
    }
}

impl core::error::Error for CalibrateError {}

/// One row before and after.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RowFit {
    /// The row's `no`.
    pub no: u64,
    /// |measured − FK(commanded)| on the nominal arm (cm).
    pub before_cm: f64,
    /// |measured − model| with the fitted parameters (cm).
    pub after_cm: f64,
}

/// A fitted calibration. Angles in degrees, lengths in cm.
#[derive(Clone, Debug, PartialEq)]
pub struct Fit {
    /// Joint zero offsets, base first (°): actual joint = commanded + offset.
    pub offsets_deg: [f64; 4],
    /// Sag compliance of the shoulder, elbow and wrist pitch (° per N·m): the arm's own plus
    /// the fitted correction (the arm's own where sag was not fitted).
    pub sag_deg_per_nm: [f64; 3],
    /// The masses the sag torques came from, which the corrected arm's sag keeps.
    pub masses: Masses,
    /// Corrections to the base height, L1, L2 and L3 (cm).
    pub length_corrections_cm: [f64; 4],
    /// The parameters fitted, each with its standard error in its own unit (NaN with no degrees
    /// of freedom left).
    pub fitted: Vec<(Parameter, f64)>,
    /// The parameters held at zero, and why.
    pub held: Vec<(Parameter, Held)>,
    /// Fitted parameters (offsets only: the others are held instead) whose standard error exceeds
    /// their typical size (1°), with that ratio: the data pin them only loosely.
    pub uncertain: Vec<(Parameter, f64)>,
    /// Condition number of the column-scaled Jacobian of the fitted set.
    pub condition_number: f64,
    /// Every row, before and after.
    pub rows: Vec<RowFit>,
    /// RMS over rows of the Euclidean error on the nominal arm (cm).
    pub rms_before_cm: f64,
    /// The same with every fitted parameter (cm).
    pub rms_after_cm: f64,
    /// The same with the offsets and lengths only, the sag left at the arm's own (cm).
    pub rms_arm_cm: f64,
    /// Leave-one-out: each row predicted by a fit of the others (cm); `None` under 3 rows.
    pub cross_validated_rms_cm: Option<f64>,
}

/// The arm with a calibration applied.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Corrected {
    /// The corrected arm.
    pub arm: Arm,
    /// Joints whose limits were narrowed to what their shifted servo can still reach.
    pub narrowed: [bool; 4],
}

struct CalibrationModel {
    nominal: Nominal,
}

impl least_squares::Model for CalibrationModel {
    fn predict(&self, p: &[f64], q: &[f64; 4]) -> [f64; 3] {
        model::predict(&self.nominal, p, q)
    }

    fn step(&self, k: usize) -> f64 {
        if k >= LENGTH { 1e-5 } else { 1e-6 }
    }

    /// 1° of offset, 2° per N·m of compliance (half the error model's default), 0.5 cm of
    /// length.
    fn scale(&self, k: usize) -> f64 {
        match k {
            _ if k >= LENGTH => 0.5,
            _ if k >= SAG => 2f64.to_radians(),
            _ => 1f64.to_radians(),
        }
    }
}

pub(crate) fn rows_of(observations: &[Observation]) -> Vec<Row> {
    observations
        .iter()
        .map(|o| Row {
            q: crate::error_model::as_array(o.commanded).map(f64::from),
            actual: o.actual_cm.map(f64::from),
        })
        .collect()
}

fn per_row(residuals: &[f64]) -> Vec<f64> {
    residuals
        .chunks(3)
        .map(|r| (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt())
        .collect()
}

/// Fits a calibration to measured rows on `arm`.
///
/// # Errors
/// [`CalibrateError`]: too few rows, no offset identifiable, or no convergence.
pub fn calibrate(
    arm: &Arm,
    observations: &[Observation],
    options: &Options,
) -> Result<Fit, CalibrateError> {
    if observations.len() < 2 {
        return Err(CalibrateError::TooFewRows {
            rows: observations.len(),
        });
    }
    let model = CalibrationModel {
        nominal: Nominal::new(arm, options.masses),
    };
    let mut rows = rows_of(observations);
    if !arm.sag.is_none() {
        // What the servos were told: the joints less the arm's compensation.
        for (row, o) in rows.iter_mut().zip(observations) {
            let told = arm.servo_joints(&o.commanded);
            row.q = crate::error_model::as_array(told).map(f64::from);
        }
    }
    let zero = [0.0; PARAMETERS];
    let priority: Vec<usize> = Parameter::ALL
        .iter()
        .filter(|p| match p {
            Parameter::Offset(_) => true,
            Parameter::Sag(_) => options.sag,
            Parameter::Length(_) => options.lengths,
        })
        .map(|p| p.index())
        .collect();
    let (free, held, _) = least_squares::select(&model, &rows, &zero, &priority);
    let (mut free, mut held) = (free, held);
    // Fit; while a sag or length parameter's standard error exceeds its typical size, hold the
    // worst and fit again. The offsets stay, whatever their errors: they are what a calibration
    // is for, and `Fit::uncertain` names those the data pin only loosely.
    let (p, errors) = loop {
        let p = least_squares::fit(&model, &rows, &free, &zero)
            .map_err(|reason| CalibrateError::NotConverged { reason })?;
        let errors = least_squares::standard_errors(&model, &rows, &p, &free);
        let worst = free
            .iter()
            .zip(&errors)
            .enumerate()
            .filter(|(_, (k, _))| **k >= SAG)
            .map(|(i, (&k, &e))| (i, e / least_squares::Model::scale(&model, k)))
            .filter(|(_, r)| r.is_nan() || *r > least_squares::UNCERTAIN)
            .max_by(|a, b| a.1.total_cmp(&b.1));
        match worst {
            Some((i, ratio)) => held.push((free.remove(i), Held::Uncertain(ratio))),
            None => break (p, errors),
        }
    };
    if !free.iter().any(|&k| k < SAG) {
        return Err(CalibrateError::NothingIdentifiable);
    }
    let before = least_squares::residuals(&model, &rows, &zero);
    let after = least_squares::residuals(&model, &rows, &p);
    let mut arm_only = p.clone();
    arm_only[SAG..SAG + 3].fill(0.0);
    let arm_residuals = least_squares::residuals(&model, &rows, &arm_only);
    let uncertain = free
        .iter()
        .zip(&errors)
        .map(|(&k, &e)| {
            (
                Parameter::ALL[k],
                e / least_squares::Model::scale(&model, k),
            )
        })
        .filter(|(_, r)| r.is_nan() || *r > least_squares::UNCERTAIN)
        .collect();
    let condition_number = least_squares::scaled_condition(&model, &rows, &zero, &free);
    let parameter = |k: usize| Parameter::ALL[k];
    let cross_validated_rms_cm = (rows.len() >= 3).then(|| {
        let mut left_out = Vec::with_capacity(3 * rows.len());
        for i in 0..rows.len() {
            let mut rest = rows.clone();
            let row = rest.remove(i);
            // A fold that does not converge predicts with the nominal arm.
            let q = least_squares::fit(&model, &rest, &free, &zero).unwrap_or(zero.to_vec());
            left_out.extend(least_squares::residuals(&model, &[row], &q));
        }
        least_squares::rms(&left_out)
    });
    Ok(Fit {
        offsets_deg: core::array::from_fn(|j| p[OFFSET + j].to_degrees()),
        sag_deg_per_nm: core::array::from_fn(|j| {
            (model.nominal.compliance[j] + p[SAG + j]).to_degrees()
        }),
        masses: model.nominal.masses,
        length_corrections_cm: core::array::from_fn(|k| p[LENGTH + k]),
        fitted: free
            .iter()
            .zip(&errors)
            .map(|(&k, &e)| (parameter(k), parameter(k).shown(e)))
            .collect(),
        held: held.iter().map(|&(k, h)| (parameter(k), h)).collect(),
        uncertain,
        condition_number,
        rows: observations
            .iter()
            .zip(per_row(&before).iter().zip(per_row(&after)))
            .map(|(o, (&b, a))| RowFit {
                no: o.no,
                before_cm: b,
                after_cm: a,
            })
            .collect(),
        rms_before_cm: least_squares::rms(&before),
        rms_after_cm: least_squares::rms(&after),
        rms_arm_cm: least_squares::rms(&arm_residuals),
        cross_validated_rms_cm,
    })
}

impl Fit {
    /// `arm` with the offsets in its servos' zero pulses, the corrected lengths and the fitted
    /// sag (a rigid arm stays rigid when no sag was fitted). A servo whose
    /// zero moved may no longer reach a joint limit; that limit is narrowed to what it reaches
    /// (and the home pose kept inside), and [`Corrected::narrowed`] says which.
    ///
    /// # Errors
    /// [`ArmError`] when the corrected arm does not validate (a length correction beyond the
    /// allowed lengths).
    pub fn corrected_arm(&self, arm: &Arm) -> Result<Corrected, ArmError> {
        let mut out = *arm;
        let c = &self.length_corrections_cm;
        out.base_height += c[0] as f32;
        out.l1 += c[1] as f32;
        out.l2 += c[2] as f32;
        out.l3 += c[3] as f32;
        let mut narrowed = [false; 4];
        let mut home = crate::error_model::as_array(out.home.joints);
        for j in 0..4 {
            let ch = &mut out.calibration.channels[j];
            // The joint reads θ + o at the pulse for θ, so the pulse for θ is the old one for
            // θ − o: p₀' = p₀ − sign · µs/° · o.
            let sign = if ch.reversed { -1.0 } else { 1.0 };
            ch.pulse_at_zero_us -= sign * ch.us_per_deg * self.offsets_deg[j] as f32;
            let (lo, hi) = ch.angle_range();
            let limit = &mut out.limits[j];
            if limit.min < lo || limit.max > hi {
                limit.min = limit.min.max(lo);
                limit.max = limit.max.min(hi);
                narrowed[j] = true;
            }
            home[j] = home[j].clamp(limit.min, limit.max);
        }
        out.home.joints = crate::error_model::from_array(home);
        out.sag = Sag {
            compliance_deg_per_nm: self.sag_deg_per_nm.map(|c| c as f32),
            masses: if self.sag_deg_per_nm.iter().all(|&c| c == 0.0) {
                arm.sag.masses
            } else {
                self.masses
            },
        };
        out.validate()?;
        Ok(Corrected { arm: out, narrowed })
    }
}
