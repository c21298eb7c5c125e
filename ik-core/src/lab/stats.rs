//! The statistics of an experiment: per measured row the Euclidean error (the paper's eq. 10 and
//! Table II), the target's horizontal reach and reach class; summaries overall and by class
//! (Table IV-style: n, mean, sample std, max, success rate at a tolerance); and the least-squares
//! trend of error against horizontal reach (Figure 3). Built on [`crate::metrics`], which holds
//! the formulas; `reachlab stats`, `reachlab plot` and the page all take their numbers from here.

use std::vec::Vec;

use super::data::{Experiment, Measurement};
use crate::metrics::{
    Accumulator, ReachClass, ReachClasses, Summary, euclidean_error_f64, horizontal_reach,
};

/// One measured row, assessed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Assessed {
    /// The row's number.
    pub no: u64,
    /// Target (cm).
    pub target_cm: [f32; 3],
    /// Measured tip (cm).
    pub actual_cm: [f32; 3],
    /// Horizontal reach of the target, √(x² + y²) (cm).
    pub reach_cm: f32,
    /// Its reach class.
    pub class: ReachClass,
    /// Euclidean error (cm), in f64 so that it is finite for any row the reader takes.
    pub error_cm: f64,
}

impl Assessed {
    /// Actual − target along x, y and z (cm): where the error is.
    #[must_use]
    pub fn deviation_cm(&self) -> [f64; 3] {
        core::array::from_fn(|k| f64::from(self.actual_cm[k]) - f64::from(self.target_cm[k]))
    }
}

/// A row's error, reach and class; `None` for a target not measured yet.
#[must_use]
pub fn assess(m: &Measurement, classes: &ReachClasses) -> Option<Assessed> {
    let actual_cm = m.actual_cm?;
    let reach_cm = horizontal_reach(m.target_cm);
    Some(Assessed {
        no: m.no,
        target_cm: m.target_cm,
        actual_cm,
        reach_cm,
        class: classes.classify(reach_cm),
        error_cm: euclidean_error_f64(m.target_cm, actual_cm),
    })
}

/// The summaries overall and per reach class.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Summaries {
    /// Over every measured row.
    pub overall: Summary,
    /// Per class, in [`ReachClass::ALL`] order.
    pub by_class: [Summary; 3],
}

impl Summaries {
    /// The summary of one class.
    #[must_use]
    pub fn class(&self, class: ReachClass) -> &Summary {
        &self.by_class[class_index(class)]
    }
}

/// Summaries built a row at a time (no allocation): the CLI feeds it as it reads.
#[derive(Clone, Copy, Debug)]
pub struct Tally {
    overall: Accumulator,
    by_class: [Accumulator; 3],
}

impl Tally {
    /// Nothing yet; an error at or under `tolerance_cm` counts as a success.
    #[must_use]
    pub const fn new(tolerance_cm: f32) -> Self {
        let a = Accumulator::new(tolerance_cm);
        Self {
            overall: a,
            by_class: [a; 3],
        }
    }

    /// Counts one row.
    pub fn push(&mut self, row: &Assessed) {
        self.overall.push(row.error_cm);
        self.by_class[class_index(row.class)].push(row.error_cm);
    }

    /// The summaries so far.
    #[must_use]
    pub fn summaries(&self) -> Summaries {
        Summaries {
            overall: self.overall.summary(),
            by_class: self.by_class.map(|a| a.summary()),
        }
    }
}

/// The place of a class in [`ReachClass::ALL`].
#[must_use]
pub const fn class_index(class: ReachClass) -> usize {
    match class {
        ReachClass::Vertical => 0,
        ReachClass::Moderate => 1,
        ReachClass::Extended => 2,
    }
}

/// Every measured row of an experiment assessed, in order, and their summaries.
#[must_use]
pub fn summarize(
    experiment: &Experiment,
    classes: &ReachClasses,
    tolerance_cm: f32,
) -> (Vec<Assessed>, Summaries) {
    let rows: Vec<Assessed> = experiment
        .rows
        .iter()
        .filter_map(|m| assess(m, classes))
        .collect();
    let mut tally = Tally::new(tolerance_cm);
    rows.iter().for_each(|r| tally.push(r));
    (rows, tally.summaries())
}

/// The root mean square of the deviation along x, y and z (cm) over the rows: how much of the
/// error lies along each axis (the paper says most of it is in z). 0 for no rows.
#[must_use]
pub fn axis_rms(rows: &[Assessed]) -> [f64; 3] {
    let mut sum = [0.0f64; 3];
    for r in rows {
        let d = r.deviation_cm();
        for k in 0..3 {
            sum[k] += d[k] * d[k];
        }
    }
    let n = rows.len().max(1) as f64;
    sum.map(|s| (s / n).sqrt())
}

/// The least-squares line e = slope · r + intercept through points (r, e), and its R².
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trend {
    /// Error per centimetre of reach (cm/cm).
    pub slope: f64,
    /// Error at reach 0 (cm).
    pub intercept: f64,
    /// The coefficient of determination, 0 to 1: the share of the errors' variance the line
    /// explains (for a line with an intercept, the squared correlation). 1 when every error is
    /// the same (the line goes through every point).
    pub r_squared: f64,
    /// Points fitted.
    pub n: usize,
}

impl Trend {
    /// The line's error at reach `r` (cm).
    #[must_use]
    pub fn at(&self, r: f64) -> f64 {
        self.slope * r + self.intercept
    }
}

/// The least-squares trend of error (cm) against reach (cm) of the rows; `None` unless at least
/// two rows have different reaches (no line is determined otherwise).
///
/// The two-parameter closed form (deviations from the means, two passes in f64) rather than a
/// regression crate: the kept one, `linregress` 0.5.4, brings nalgebra and statrs (18 crates) and
/// took a wasm32 release module (opt-level z, fat LTO) calling it for this one fit from 0.8 KB
/// with this form to 93.7 KB — four times what this line is worth in the page. The form is the
/// textbook one: slope = Sxy / Sxx, intercept = ȳ − slope · x̄, R² = Sxy² / (Sxx · Syy).
#[must_use]
pub fn trend(rows: &[Assessed]) -> Option<Trend> {
    let points = || rows.iter().map(|r| (f64::from(r.reach_cm), r.error_cm));
    let n = rows.len();
    if n < 2 {
        return None;
    }
    let (sx, sy) = points().fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
    let (mx, my) = (sx / n as f64, sy / n as f64);
    let (mut sxx, mut sxy, mut syy) = (0.0f64, 0.0f64, 0.0f64);
    for (x, y) in points() {
        let (dx, dy) = (x - mx, y - my);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    if sxx <= 0.0 || !(sxx.is_finite() && sxy.is_finite() && syy.is_finite()) {
        return None;
    }
    let slope = sxy / sxx;
    let r_squared = if syy > 0.0 {
        (sxy * sxy / (sxx * syy)).clamp(0.0, 1.0)
    } else {
        1.0
    };
    Some(Trend {
        slope,
        intercept: my - slope * mx,
        r_squared,
        n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lab::file::{read, tests::TABLE1};

    fn table1() -> Vec<Assessed> {
        let e = read(TABLE1).unwrap().experiment;
        summarize(&e, &ReachClasses::default(), 1.0).0
    }

    /// What `reachlab stats --json` printed for Table I before it was built on this module (the
    /// commit before the lab), pinned: the refactor changed no number.
    #[test]
    fn table_i_as_reachlab_stats_printed_it() {
        let e = read(TABLE1).unwrap().experiment;
        let (rows, s) = summarize(&e, &ReachClasses::default(), 1.0);
        let errors: Vec<f64> = rows.iter().map(|r| r.error_cm).collect();
        assert_eq!(
            errors,
            [
                0.0,
                3.0,
                8.06225774829855,
                4.242640687119285,
                4.58257569495584,
                9.219544457292887,
                6.164414002968976,
                8.94427190999916,
                9.486832980505138,
                8.602325267042627
            ]
        );
        let classes: Vec<&str> = rows.iter().map(|r| r.class.name()).collect();
        assert_eq!(
            classes,
            [
                "vertical", "vertical", "extended", "moderate", "moderate", "extended", "moderate",
                "extended", "extended", "extended"
            ]
        );
        assert_eq!(rows[4].reach_cm, 7.071068);
        let pinned = |s: &Summary| (s.n, s.mean_cm, s.std_cm, s.max_cm, s.successes);
        assert_eq!(
            pinned(&s.overall),
            (
                10,
                6.230486274818246,
                3.1939249242031442,
                9.486832980505138,
                1
            )
        );
        assert_eq!(s.overall.success_rate, 0.1);
        assert_eq!(
            pinned(s.class(ReachClass::Vertical)),
            (2, 1.5, 2.1213203435596424, 3.0, 1)
        );
        assert_eq!(
            pinned(s.class(ReachClass::Moderate)),
            (
                3,
                4.996543461681367,
                1.0255877111655392,
                6.164414002968976,
                0
            )
        );
        assert_eq!(
            pinned(s.class(ReachClass::Extended)),
            (
                5,
                8.863046472627673,
                0.5549856124736247,
                9.486832980505138,
                0
            )
        );
    }

    #[test]
    fn thresholds_and_tolerance_are_parameters() {
        let e = read(TABLE1).unwrap().experiment;
        let classes = ReachClasses {
            vertical_max_cm: 0.5,
            moderate_max_cm: 10.0,
        };
        let (_, s) = summarize(&e, &classes, 5.0);
        assert_eq!(s.overall.successes, 4, "0.00, 3.00, 4.24, 4.58");
        assert_eq!(s.class(ReachClass::Moderate).n, 6);
        assert_eq!(s.class(ReachClass::Extended).n, 2);
    }

    #[test]
    fn planned_rows_are_not_assessed() {
        let mut e = read(TABLE1).unwrap().experiment;
        e.rows[3].actual_cm = None;
        let (rows, s) = summarize(&e, &ReachClasses::default(), 1.0);
        assert_eq!((rows.len(), s.overall.n), (9, 9));
        assert!(rows.iter().all(|r| r.no != 4));
    }

    /// Against Python 3's `statistics.linear_regression(reach, error)` and
    /// `statistics.correlation(reach, error) ** 2` on Table I (reach and error from `math.hypot`
    /// and `math.dist` in f64), run once and pinned here:
    /// slope 0.7142088123295369, intercept 1.1236921884038207, R² 0.9097023663603574.
    /// (Our reaches are f32 — 7.071068, 11.18034 —, hence the tolerance.)
    #[test]
    fn the_trend_is_the_least_squares_line() {
        let t = trend(&table1()).unwrap();
        assert_eq!(t.n, 10);
        assert!((t.slope - 0.714_208_812_329_536_9).abs() < 1e-6, "{t:?}");
        assert!(
            (t.intercept - 1.123_692_188_403_820_7).abs() < 1e-6,
            "{t:?}"
        );
        assert!(
            (t.r_squared - 0.909_702_366_360_357_4).abs() < 1e-6,
            "{t:?}"
        );
        assert!((t.at(10.0) - (t.slope * 10.0 + t.intercept)).abs() < 1e-12);
    }

    #[test]
    fn a_trend_needs_two_reaches() {
        let rows = table1();
        assert_eq!(trend(&rows[..1]), None);
        // Rows 1 and 2: both on the base axis, reach 0.
        assert_eq!(trend(&rows[..2]), None);
        // Equal errors: a flat line through every point.
        let mut flat = rows.clone();
        flat.iter_mut().for_each(|r| r.error_cm = 2.0);
        let t = trend(&flat).unwrap();
        assert_eq!((t.slope, t.intercept, t.r_squared), (0.0, 2.0, 1.0));
        // Exactly on a line: e = 0.5 r + 1.
        let mut line = rows;
        line.iter_mut()
            .for_each(|r| r.error_cm = 0.5 * f64::from(r.reach_cm) + 1.0);
        let t = trend(&line).unwrap();
        assert!((t.slope - 0.5).abs() < 1e-12 && (t.intercept - 1.0).abs() < 1e-12);
        assert!((t.r_squared - 1.0).abs() < 1e-12);
    }

    #[test]
    fn most_of_table_i_error_is_in_z() {
        let rows = table1();
        assert_eq!(rows[2].deviation_cm(), [1.0, 0.0, -8.0]);
        let [x, y, z] = axis_rms(&rows);
        // By hand: Σdx² = 0+0+1+9+1+0+9+16+9+25 = 70, Σdy² = 4+4+4 = 12,
        // Σdz² = 0+9+64+9+16+81+25+64+81+49 = 398; over 10 rows.
        assert!((x - 7f64.sqrt()).abs() < 1e-12, "{x}");
        assert!((y - 1.2f64.sqrt()).abs() < 1e-12, "{y}");
        assert!((z - 39.8f64.sqrt()).abs() < 1e-12, "{z}");
        assert_eq!(axis_rms(&[]), [0.0; 3]);
    }
}
