//! What the error model expects of each measured row: the distribution of its Euclidean error by
//! Monte Carlo ([`ErrorModel::monte_carlo`]) at the joints the row was commanded
//! ([`commanded`](super::commanded)). Figure 3 draws it as a band behind the measured points, so a
//! reader sees at once which rows the servos' dead band, resolution, backlash, PWM step and sag
//! account for, and which they do not (a zero offset, a bent link, a misread ruler).
//!
//! The model predicts the error of the tip about the FK of the commanded joints; a row's measured
//! error is about its target. The two are the same thing where the joints were solved from the
//! target (FK∘IK is exact to 1e-4 cm) and where they were recorded from such a solve.

use std::vec::Vec;

use super::commanded::{Skipped, observations};
use super::data::Experiment;
use crate::arm::Arm;
use crate::error_model::ErrorModel;
use crate::error_model::MIN_SAMPLES;

/// Samples per row: the Monte Carlo's floor, enough for its 5th and 95th percentiles to within a
/// few per cent.
pub const SAMPLES: usize = MIN_SAMPLES;

/// The error model's prediction for one measured row (cm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RowPrediction {
    /// The row's number.
    pub no: u64,
    /// 5th percentile of the predicted Euclidean error.
    pub p05_cm: f64,
    /// Its median.
    pub p50_cm: f64,
    /// Its 95th percentile.
    pub p95_cm: f64,
    /// Its mean.
    pub mean_cm: f64,
}

impl RowPrediction {
    /// Whether `error_cm` lies inside the 5–95 % band.
    #[must_use]
    pub fn covers(&self, error_cm: f64) -> bool {
        (self.p05_cm..=self.p95_cm).contains(&error_cm)
    }
}

/// Every measured row's prediction on `arm` under `model`, in the experiment's order, and the
/// rows left out (not measured, or no joints and a target the arm cannot reach). Seeded by the
/// row's number: the same rows give the same band in the CLI and the page.
#[must_use]
pub fn predict(
    arm: &Arm,
    model: &ErrorModel,
    experiment: &Experiment,
) -> (Vec<RowPrediction>, Vec<Skipped>) {
    let (kept, skipped) = observations(arm, experiment);
    let rows = kept
        .iter()
        .map(|o| {
            let m = model.monte_carlo(arm, &o.commanded, SAMPLES, o.no);
            RowPrediction {
                no: o.no,
                p05_cm: f64::from(m.p05_cm),
                p50_cm: f64::from(m.p50_cm),
                p95_cm: f64::from(m.p95_cm),
                mean_cm: f64::from(m.mean_cm),
            }
        })
        .collect();
    (rows, skipped)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lab::file::{read, tests::TABLE1};
    use crate::{Joints, Solver, Target};

    fn table1() -> Experiment {
        read(TABLE1).expect("Table I reads").experiment
    }

    #[test]
    fn every_measured_row_gets_an_ordered_band_from_its_own_joints() {
        let arm = Arm::paper();
        let experiment = table1();
        let (rows, skipped) = predict(&arm, &ErrorModel::HOBBY, &experiment);
        assert!(skipped.is_empty(), "{skipped:?}");
        assert_eq!(rows.len(), experiment.rows.len());
        for (r, m) in rows.iter().zip(&experiment.rows) {
            assert_eq!(r.no, m.no);
            assert!(
                0.0 < r.p05_cm && r.p05_cm <= r.p50_cm && r.p50_cm <= r.p95_cm,
                "{r:?}"
            );
            // The model's spread is millimetres, not the centimetres Table I measures.
            assert!(r.p95_cm < 2.0, "{r:?}");
        }
        // Deterministic: the same bytes in the CLI and the page need the same numbers.
        assert_eq!(rows, predict(&arm, &ErrorModel::HOBBY, &experiment).0);
    }

    #[test]
    fn a_row_is_predicted_at_its_commanded_joints_not_elsewhere() {
        let arm = Arm::paper();
        let solver = Solver::new(&arm);
        let mut experiment = table1();
        // Row 1 as recorded joints: the same prediction as the solved ones (same seed, same pose).
        let solved = solver
            .solve_near(
                Target::new(
                    experiment.rows[0].target_cm[0],
                    experiment.rows[0].target_cm[1],
                    experiment.rows[0].target_cm[2],
                ),
                &arm.home.joints,
            )
            .expect("row 1 reachable")
            .joints;
        let before = predict(&arm, &ErrorModel::HOBBY, &experiment).0[0];
        experiment.rows[0].joints_deg = Some(solved.to_degrees());
        let recorded = predict(&arm, &ErrorModel::HOBBY, &experiment).0[0];
        assert!(
            (before.p50_cm - recorded.p50_cm).abs() < 1e-3,
            "{before:?} {recorded:?}"
        );
        // Far stretched out, the same sources move the tip further than near the base.
        let near = Joints::from_degrees([0.0, 80.0, -150.0, -20.0]);
        let far = Joints::from_degrees([0.0, 10.0, -10.0, -10.0]);
        experiment.rows[0].joints_deg = Some(near.to_degrees());
        experiment.rows[1].joints_deg = Some(far.to_degrees());
        let both = predict(&arm, &ErrorModel::HOBBY, &experiment).0;
        assert!(both[1].p50_cm > both[0].p50_cm, "{both:?}");
    }

    #[test]
    fn unmeasured_rows_are_left_out_and_named() {
        let arm = Arm::paper();
        let mut experiment = table1();
        experiment.rows[3].actual_cm = None;
        let (rows, skipped) = predict(&arm, &ErrorModel::HOBBY, &experiment);
        assert_eq!(rows.len(), experiment.rows.len() - 1);
        assert!(rows.iter().all(|r| r.no != experiment.rows[3].no));
        assert_eq!(
            skipped,
            [Skipped::NotMeasured {
                no: experiment.rows[3].no
            }]
        );
    }
}
