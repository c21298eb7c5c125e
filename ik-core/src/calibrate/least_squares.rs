//! The least-squares machinery both fits share: residuals `predicted − measured` (cm, three per
//! row), a central-difference Jacobian, Levenberg–Marquardt (the `levenberg-marquardt` crate, on
//! nalgebra) over the free parameters, and the identifiability test.
//!
//! Identifiability: the Jacobian's columns are scaled to unit length (so a parameter in radians
//! and one in centimetres compare), then parameters are admitted in priority order, each only if
//! the scaled Jacobian of those admitted so far stays at a condition number (largest over smallest
//! singular value) of at most [`CONDITION_LIMIT`], and only while the rows give more residuals than
//! parameters. A parameter whose typical size ([`Model::scale`]) moves the measured tips by under
//! [`NO_EFFECT_CM`] RMS is held at once. A held parameter keeps its starting value.
//!
//! Conditioning is about the poses only, not the noise: a well-conditioned parameter can still
//! be lost in the noise of the measurements (a wrist's sag of a tenth of a degree under 1 cm of
//! error). So after the fit, [`standard_errors`] (from the residuals' own scatter) judge each
//! parameter against its typical size; the callers hold the worst one above [`UNCERTAIN`] and
//! fit again.

use std::vec::Vec;

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{DMatrix, DVector, Dyn, Owned};

/// Largest condition number of the column-scaled Jacobian a fit accepts. At 100 the weakest
/// combination of parameters is pinned a hundred times more loosely than the strongest: with
/// 0.1 cm of noise in a measured tip, a combination that moves the tips by 1 cm per unit is
/// still known to about 0.1 units, and one a hundred times weaker would swing by 10 units (a
/// length by centimetres, an offset by degrees) — that is where robot-calibration practice
/// stops trusting a parameter.
pub const CONDITION_LIMIT: f64 = 100.0;

/// RMS tip motion over the rows (cm) that a parameter of its typical size must cause to count as
/// moving any measured tip at all: 10 µm, a hundredth of what a ruler reads.
pub const NO_EFFECT_CM: f64 = 1e-3;

/// Largest standard error, as a multiple of the parameter's typical size, of a parameter the data
/// identify: beyond it the data cannot say whether the parameter is zero or twice its usual size.
pub const UNCERTAIN: f64 = 1.0;

/// One row as the fits see it: the commanded joints (rad) and the measured tip (cm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    /// Commanded joints, base first (rad).
    pub q: [f64; 4],
    /// Measured tip (cm).
    pub actual: [f64; 3],
}

/// A forward model with parameters.
pub trait Model {
    /// Where the tip goes for commanded joints `q` with the full parameter vector `p` (cm).
    fn predict(&self, p: &[f64], q: &[f64; 4]) -> [f64; 3];
    /// The finite-difference step for parameter `k`, in its own units.
    fn step(&self, k: usize) -> f64;
    /// A typical size of parameter `k` on a hobby arm, in its own units.
    fn scale(&self, k: usize) -> f64;
}

/// Why a parameter was held at its starting value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Held {
    /// It moves no measured tip.
    NoEffect,
    /// Admitting it would take the scaled Jacobian's condition number to this.
    Conditioning(f64),
    /// The rows give no more residuals than the parameters already admitted.
    TooFewRows,
    /// Fitted, its standard error came out at this multiple of its typical size (over
    /// [`UNCERTAIN`]): lost in the measurements' noise.
    Uncertain(f64),
}

/// Residuals `predicted − measured` for every row (cm, x y z per row).
pub fn residuals<M: Model>(model: &M, rows: &[Row], p: &[f64]) -> Vec<f64> {
    rows.iter()
        .flat_map(|r| {
            let t = model.predict(p, &r.q);
            [t[0] - r.actual[0], t[1] - r.actual[1], t[2] - r.actual[2]]
        })
        .collect()
}

/// The Jacobian of the residuals in the parameters `columns`, by central differences.
pub fn jacobian<M: Model>(model: &M, rows: &[Row], p: &[f64], columns: &[usize]) -> DMatrix<f64> {
    let mut j = DMatrix::zeros(3 * rows.len(), columns.len());
    let mut work = p.to_vec();
    for (c, &k) in columns.iter().enumerate() {
        let h = model.step(k);
        work[k] = p[k] + h;
        let plus = residuals(model, rows, &work);
        work[k] = p[k] - h;
        let minus = residuals(model, rows, &work);
        work[k] = p[k];
        for (i, (a, b)) in plus.iter().zip(&minus).enumerate() {
            j[(i, c)] = (a - b) / (2.0 * h);
        }
    }
    j
}

/// Condition number of a matrix (largest over smallest singular value; infinite when singular).
pub fn condition(m: &DMatrix<f64>) -> f64 {
    if m.ncols() == 0 {
        return 1.0;
    }
    let s = m.clone().svd(false, false).singular_values;
    let (hi, lo) = (s.max(), s.min());
    if lo <= 0.0 { f64::INFINITY } else { hi / lo }
}

/// Condition number of the column-scaled Jacobian in the parameters `columns` at `p`.
pub fn scaled_condition<M: Model>(model: &M, rows: &[Row], p: &[f64], columns: &[usize]) -> f64 {
    condition(&scaled(jacobian(model, rows, p, columns)))
}

/// The same matrix with each column scaled to unit length (zero columns left as they are).
fn scaled(mut m: DMatrix<f64>) -> DMatrix<f64> {
    for mut col in m.column_iter_mut() {
        let n = col.norm();
        if n > 0.0 {
            col /= n;
        }
    }
    m
}

/// Which of `priority` the rows identify at `p`, in that order, and why each other one is held.
/// Also the condition number of the admitted set.
pub fn select<M: Model>(
    model: &M,
    rows: &[Row],
    p: &[f64],
    priority: &[usize],
) -> (Vec<usize>, Vec<(usize, Held)>, f64) {
    let full = jacobian(model, rows, p, priority);
    let mut admitted: Vec<usize> = Vec::new();
    let mut held = Vec::new();
    let mut cond = 1.0;
    for (c, &k) in priority.iter().enumerate() {
        let effect = full.column(c).norm() * model.scale(k) / (rows.len() as f64).sqrt();
        if effect < NO_EFFECT_CM {
            held.push((k, Held::NoEffect));
            continue;
        }
        if admitted.len() + 1 >= 3 * rows.len() {
            held.push((k, Held::TooFewRows));
            continue;
        }
        let mut trial: Vec<usize> = admitted.iter().map(|a| column_of(priority, *a)).collect();
        trial.push(c);
        let sub = scaled(full.select_columns(trial.iter()));
        let kappa = condition(&sub);
        if kappa > CONDITION_LIMIT {
            held.push((k, Held::Conditioning(kappa)));
        } else {
            admitted.push(k);
            cond = kappa;
        }
    }
    (admitted, held, cond)
}

fn column_of(priority: &[usize], k: usize) -> usize {
    priority.iter().position(|&x| x == k).unwrap_or(0)
}

/// The LM problem over the free parameters of `full`.
struct Problem<'a, M: Model> {
    model: &'a M,
    rows: &'a [Row],
    free: &'a [usize],
    full: Vec<f64>,
}

impl<M: Model> LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_, M> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        for (i, &k) in self.free.iter().enumerate() {
            self.full[k] = x[i];
        }
    }

    fn params(&self) -> DVector<f64> {
        DVector::from_iterator(self.free.len(), self.free.iter().map(|&k| self.full[k]))
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        let r = residuals(self.model, self.rows, &self.full);
        r.iter()
            .all(|v| v.is_finite())
            .then(|| DVector::from_vec(r))
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let j = jacobian(self.model, self.rows, &self.full, self.free);
        j.iter().all(|v| v.is_finite()).then_some(j)
    }
}

/// Fits the `free` parameters of `start` to the rows. Returns the full parameter vector, or the
/// solver's reason for stopping without a result.
pub fn fit<M: Model>(
    model: &M,
    rows: &[Row],
    free: &[usize],
    start: &[f64],
) -> Result<Vec<f64>, std::string::String> {
    if free.is_empty() {
        return Ok(start.to_vec());
    }
    let problem = Problem {
        model,
        rows,
        free,
        full: start.to_vec(),
    };
    let (done, report) = LevenbergMarquardt::new()
        .with_patience(200)
        .minimize(problem);
    if report.termination.was_successful() {
        Ok(done.full)
    } else {
        Err(std::format!("{:?}", report.termination))
    }
}

/// Standard errors of the free parameters at `p`: √(s²·diag((JᵀJ)⁻¹)), s² the residual sum of
/// squares over its degrees of freedom (3·rows − free). NaN where there are none.
pub fn standard_errors<M: Model>(model: &M, rows: &[Row], p: &[f64], free: &[usize]) -> Vec<f64> {
    let dof = (3 * rows.len()).saturating_sub(free.len());
    let j = jacobian(model, rows, p, free);
    let r = residuals(model, rows, p);
    let ssr: f64 = r.iter().map(|v| v * v).sum();
    let inverse = (j.transpose() * &j).try_inverse();
    match (dof, inverse) {
        (0, _) | (_, None) => std::vec![f64::NAN; free.len()],
        (dof, Some(inv)) => {
            let s2 = ssr / dof as f64;
            (0..free.len()).map(|i| (s2 * inv[(i, i)]).sqrt()).collect()
        }
    }
}

/// Root mean square of the Euclidean residual per row (cm).
pub fn rms(residuals: &[f64]) -> f64 {
    let rows = residuals.len() / 3;
    if rows == 0 {
        return f64::NAN;
    }
    (residuals.iter().map(|v| v * v).sum::<f64>() / rows as f64).sqrt()
}
