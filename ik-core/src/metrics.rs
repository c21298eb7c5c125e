//! Accuracy statistics: the paper's positioning error, horizontal reach, summaries and reach classes.

use core::fmt;

use crate::math::{hypot, sqrt};

/// Euclidean positioning error between a target and the measured tip (cm), the paper's eq. (10):
/// e = √((x_a − x_t)² + (y_a − y_t)² + (z_a − z_t)²).
#[must_use]
pub fn euclidean_error(target: [f32; 3], actual: [f32; 3]) -> f32 {
    let dx = actual[0] - target[0];
    let dy = actual[1] - target[1];
    let dz = actual[2] - target[2];
    sqrt(dx * dx + dy * dy + dz * dz)
}

/// The same error computed in `f64`: finite for any finite coordinates, however large (in `f32`
/// the squares overflow beyond about 1.8e19 cm). Summaries are built from this one.
#[must_use]
pub fn euclidean_error_f64(target: [f32; 3], actual: [f32; 3]) -> f64 {
    let d = |k: usize| f64::from(actual[k]) - f64::from(target[k]);
    let (dx, dy, dz) = (d(0), d(1), d(2));
    sqrt_f64(dx * dx + dy * dy + dz * dz)
}

#[cfg(feature = "std")]
fn sqrt_f64(x: f64) -> f64 {
    x.sqrt()
}

#[cfg(all(not(feature = "std"), feature = "libm"))]
fn sqrt_f64(x: f64) -> f64 {
    libm::sqrt(x)
}

/// Horizontal reach of a point (cm): its distance from the base axis, √(x² + y²) (the paper's
/// section II-E-3 and Fig. 3).
#[must_use]
pub fn horizontal_reach(p: [f32; 3]) -> f32 {
    hypot(p[0], p[1])
}

/// A workspace region by horizontal reach, as the paper's Table IV groups its tests.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ReachClass {
    /// On (or next to) the base axis: the arm near upright.
    Vertical,
    /// Within the central workspace.
    Moderate,
    /// Toward the edge of the workspace.
    Extended,
}

impl ReachClass {
    /// All classes, nearest the base first.
    pub const ALL: [ReachClass; 3] = [
        ReachClass::Vertical,
        ReachClass::Moderate,
        ReachClass::Extended,
    ];

    /// Stable name: `vertical`, `moderate`, `extended`.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Vertical => "vertical",
            Self::Moderate => "moderate",
            Self::Extended => "extended",
        }
    }
}

impl fmt::Display for ReachClass {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Thresholds on horizontal reach (cm) separating the classes. The paper names the classes but gives
/// no thresholds; these defaults split its Table I targets as it describes them: the two targets on
/// the base axis are vertical, those 5–7.1 cm out moderate, those 10–11.2 cm out extended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReachClasses {
    /// Horizontal reach up to which a target is vertical (cm). Default 0.5.
    pub vertical_max_cm: f32,
    /// Horizontal reach up to which a target is moderate (cm); beyond it, extended. Default 8.
    pub moderate_max_cm: f32,
}

impl Default for ReachClasses {
    fn default() -> Self {
        Self {
            vertical_max_cm: 0.5,
            moderate_max_cm: 8.0,
        }
    }
}

impl ReachClasses {
    /// The class of a target at horizontal reach `reach_cm`.
    #[must_use]
    pub fn classify(&self, reach_cm: f32) -> ReachClass {
        if reach_cm <= self.vertical_max_cm {
            ReachClass::Vertical
        } else if reach_cm <= self.moderate_max_cm {
            ReachClass::Moderate
        } else {
            ReachClass::Extended
        }
    }
}

/// Count, mean, sample standard deviation, maximum and success rate of a set of errors, in `f64`.
/// Every field is finite: errors that are not (from NaN or infinite coordinates) are counted in
/// `non_finite` and left out of the rest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Summary {
    /// Number of (finite) errors.
    pub n: usize,
    /// Mean error (cm); 0 when `n = 0`.
    pub mean_cm: f64,
    /// *Sample* standard deviation (cm), with n − 1 in the denominator; 0 when `n < 2`.
    pub std_cm: f64,
    /// Largest error (cm); 0 when `n = 0`.
    pub max_cm: f64,
    /// Errors at or under the tolerance.
    pub successes: usize,
    /// `successes / n` (0 to 1); 0 when `n = 0`.
    pub success_rate: f64,
    /// The tolerance used (cm).
    pub tolerance_cm: f32,
    /// Errors pushed that were NaN or infinite, not counted in `n`.
    pub non_finite: usize,
}

/// Accumulates errors one at a time (Welford's update, in f64), with no allocation.
#[derive(Clone, Copy, Debug)]
pub struct Accumulator {
    n: usize,
    mean: f64,
    m2: f64,
    max: f64,
    successes: usize,
    tolerance_cm: f32,
    non_finite: usize,
}

impl Accumulator {
    /// An empty accumulator counting an error as a success when it is `≤ tolerance_cm`.
    #[must_use]
    pub const fn new(tolerance_cm: f32) -> Self {
        Self {
            n: 0,
            mean: 0.0,
            m2: 0.0,
            max: 0.0,
            successes: 0,
            tolerance_cm,
            non_finite: 0,
        }
    }

    /// Adds one error (cm), `f32` or `f64`. A NaN or infinite one is only counted as such.
    pub fn push(&mut self, error_cm: impl Into<f64>) {
        let x: f64 = error_cm.into();
        if !x.is_finite() {
            self.non_finite += 1;
            return;
        }
        self.n += 1;
        // Errors of f32 coordinates stay below 1.2e39, so no square here (< 1.5e78) overflows.
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
        self.max = self.max.max(x);
        self.successes += (x <= f64::from(self.tolerance_cm)) as usize;
    }

    /// The summary so far.
    #[must_use]
    pub fn summary(&self) -> Summary {
        let var = if self.n > 1 {
            (self.m2 / (self.n - 1) as f64).max(0.0)
        } else {
            0.0
        };
        Summary {
            n: self.n,
            mean_cm: self.mean,
            std_cm: sqrt_f64(var),
            max_cm: self.max,
            successes: self.successes,
            success_rate: if self.n > 0 {
                self.successes as f64 / self.n as f64
            } else {
                0.0
            },
            tolerance_cm: self.tolerance_cm,
            non_finite: self.non_finite,
        }
    }
}

/// The summary of a slice of errors (cm).
#[must_use]
pub fn summarize(errors_cm: &[f32], tolerance_cm: f32) -> Summary {
    let mut acc = Accumulator::new(tolerance_cm);
    for &e in errors_cm {
        acc.push(e);
    }
    acc.summary()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_is_eq_10() {
        assert!(
            (euclidean_error([10.0, 0.0, 30.0], [11.0, 0.0, 22.0]) - 65f32.sqrt()).abs() < 1e-6
        );
        assert_eq!(euclidean_error([1.0, 2.0, 3.0], [1.0, 2.0, 3.0]), 0.0);
    }

    #[test]
    fn summary_sample_std() {
        let s = summarize(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0], 4.0);
        assert_eq!(s.n, 8);
        assert!((s.mean_cm - 5.0).abs() < 1e-12);
        // Population std is 2; the sample std is 2·√(8/7).
        assert!((s.std_cm - 2.0 * (8.0f64 / 7.0).sqrt()).abs() < 1e-12);
        assert_eq!(s.max_cm, 9.0);
        assert_eq!(s.successes, 4);
        assert!((s.success_rate - 0.5).abs() < 1e-12);
    }

    #[test]
    fn empty_and_single() {
        let s = summarize(&[], 1.0);
        assert_eq!(
            (s.n, s.mean_cm, s.std_cm, s.max_cm, s.success_rate),
            (0, 0.0, 0.0, 0.0, 0.0)
        );
        let s = summarize(&[3.0], 1.0);
        assert_eq!(
            (s.n, s.mean_cm, s.std_cm, s.success_rate),
            (1, 3.0, 0.0, 0.0)
        );
    }

    #[test]
    fn huge_errors_stay_finite_in_f64() {
        // 2e19 cm: the f32 square overflows, the f64 one does not.
        assert!(euclidean_error([2e19, 0.0, 0.0], [0.0; 3]).is_infinite());
        let e = euclidean_error_f64([2e19, 0.0, 0.0], [0.0; 3]);
        assert!((e - 2e19).abs() < 2e12, "{e}");
        // The largest possible: opposite corners of the f32 range.
        let e = euclidean_error_f64([f32::MAX; 3], [-f32::MAX; 3]);
        assert!(e.is_finite() && e > 1e39, "{e}");
        let mut acc = Accumulator::new(1.0);
        for x in [e, 0.0, e, 3.0] {
            acc.push(x);
        }
        let s = acc.summary();
        assert_eq!(s.n, 4);
        for v in [s.mean_cm, s.std_cm, s.max_cm, s.success_rate] {
            assert!(v.is_finite(), "{s:?}");
        }
        assert_eq!(s.max_cm, e);
        assert!((s.mean_cm - e / 2.0).abs() < e * 1e-12, "{s:?}");
    }

    #[test]
    fn non_finite_errors_are_counted_apart() {
        let mut acc = Accumulator::new(1.0);
        for x in [f32::NAN, 2.0, f32::INFINITY, 4.0] {
            acc.push(x);
        }
        let s = acc.summary();
        assert_eq!((s.n, s.non_finite, s.mean_cm, s.max_cm), (2, 2, 3.0, 4.0));
        assert!((s.std_cm - 2f64.sqrt()).abs() < 1e-12, "{s:?}");
    }

    #[test]
    fn classes() {
        let c = ReachClasses::default();
        assert_eq!(c.classify(0.0), ReachClass::Vertical);
        assert_eq!(c.classify(5.0), ReachClass::Moderate);
        assert_eq!(c.classify(8.0), ReachClass::Moderate);
        assert_eq!(c.classify(10.0), ReachClass::Extended);
    }
}
