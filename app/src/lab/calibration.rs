//! Calibration in the lab, plain: the notebook's measured rows fitted on the page's arm by
//! ik-core's [`ik_core::calibrate`] (what `reachlab calibrate` runs), and what writing the result
//! to a device means.
//!
//! Where each part goes, once: the joint zero offsets into the servos' zero pulses, the length
//! corrections into the arm's lengths and the fitted gravity sag into the arm's sag, which the
//! pulses compensate ([`Fit::corrected_arm`]) — the page's arm on "Use in the page", the device's
//! configuration (its sag item too) on "Write to the arm", so the firmware's own `G0` IK and the
//! page agree.
//!
//! A device is only written a fit made on its own arm: the offsets are corrections to the pulses
//! it had when the rows were measured, so a device whose lengths, zero pulses or sag differ from
//! the page's arm is refused with what to do ([`WriteRefusal`]).

use core::fmt;

use ik_core::Arm;
use ik_core::calibrate::{self, Corrected, Fit, Options, Skipped};
use ik_core::lab::Experiment;
use ik_core::proto::DeviceConfig;

use crate::i18n::{t, t_with};

/// A calibration of the notebook's rows.
#[derive(Clone, Debug, PartialEq)]
pub struct Calibration {
    /// The fit.
    pub fit: Fit,
    /// The page's arm with it applied.
    pub corrected: Corrected,
    /// Everything to tell before trusting it ([`Fit::warnings`]).
    pub warnings: Vec<String>,
    /// Rows fitted.
    pub rows: usize,
    /// Measured rows left out, and why.
    pub left_out: Vec<String>,
}

/// Fits a calibration to `experiment`'s measured rows on `arm`.
///
/// # Errors
/// The reason in words: too few rows, nothing identifiable, no convergence, or a corrected arm
/// that does not validate.
pub fn fit(arm: &Arm, experiment: &Experiment, options: &Options) -> Result<Calibration, String> {
    let (observations, skipped) = calibrate::observations(arm, experiment);
    let fit = calibrate::calibrate(arm, &observations, options)
        .map_err(|e| t_with("lab.cal_no_calibration", &[("why", &e)]))?;
    let corrected = fit
        .corrected_arm(arm)
        .map_err(|e| t_with("lab.cal_does_not_validate", &[("why", &e)]))?;
    let warnings = fit.warnings(&corrected, observations.len());
    let left_out = skipped
        .iter()
        .filter(|s| !matches!(s, Skipped::NotMeasured { .. }))
        .map(|s| match s {
            Skipped::Unreachable { no, error } => {
                t_with("lab.cal_row_unreachable", &[("no", no), ("why", error)])
            }
            other => other.to_string(),
        })
        .collect();
    Ok(Calibration {
        fit,
        corrected,
        warnings,
        rows: observations.len(),
        left_out,
    })
}

/// Why a calibration is not written to a device.
#[derive(Clone, Debug, PartialEq)]
pub enum WriteRefusal {
    /// The device's arm is not the page's arm the rows were fitted on.
    OtherArm,
    /// The corrected configuration breaks a rule of the device's.
    Invalid(String),
}

impl fmt::Display for WriteRefusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::OtherArm => f.write_str(&t("lab.cal_other_arm")),
            Self::Invalid(why) => f.write_str(&t_with("lab.cal_invalid", &[("why", why)])),
        }
    }
}

/// `device`'s configuration with `calibration` applied: zero pulses shifted by the offsets,
/// lengths corrected, limits narrowed where a shifted servo reaches no further; its speeds, park
/// pose, watchdog and the wrist roll's and gripper's settings kept.
///
/// # Errors
/// [`WriteRefusal`]: the device's arm is not `page_arm` (within its wire's rounding), or the
/// result breaks a rule.
pub fn device_config(
    device: &DeviceConfig,
    page_arm: &Arm,
    calibration: &Calibration,
) -> Result<DeviceConfig, WriteRefusal> {
    // The page's arm as the wire rounds it: what the device holds if it is the same arm.
    let as_sent = DeviceConfig::from_arm(page_arm, 1, device.watchdog);
    let same = as_sent.geometry == device.geometry
        && as_sent.joints.iter().zip(&device.joints).all(|(a, d)| {
            a.pulse_at_zero_us == d.pulse_at_zero_us
                && a.us_per_deg_milli == d.us_per_deg_milli
                && a.reversed == d.reversed
        })
        // The rows' commands were compensated with the page's sag: a device compensating another
        // (or, from before sag, none) told its servos something else. Two rigid arms agree
        // whatever masses they list.
        && (as_sent.sag == device.sag
            || (as_sent.sag.compliance_cdeg_per_nm == [0; 3]
                && device.sag.compliance_cdeg_per_nm == [0; 3]));
    if !same {
        return Err(WriteRefusal::OtherArm);
    }
    let corrected = calibration
        .fit
        .corrected_arm(&device.to_arm())
        .map_err(|e| WriteRefusal::Invalid(e.to_string()))?;
    let mut next = DeviceConfig::from_arm(&corrected.arm, 1, device.watchdog);
    for (i, (n, d)) in next.joints.iter_mut().zip(&device.joints).enumerate() {
        if i >= 4 {
            // Wrist roll and gripper: the calibration does not touch them.
            *n = *d;
            continue;
        }
        n.max_speed_dps = d.max_speed_dps;
        n.park_cdeg = d.park_cdeg.clamp(n.min_cdeg, n.max_cdeg);
    }
    next.validate()
        .map_err(|e| WriteRefusal::Invalid(e.to_string()))?;
    Ok(next)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ik_core::lab::{Measurement, read};
    use ik_core::{Joints, Solver, Target};

    /// Rows measured on an arm whose joints land `offsets_deg` away from what was commanded.
    fn measured(arm: &Arm, offsets_deg: [f32; 4]) -> Experiment {
        let solver = Solver::new(arm);
        let mut rows = Vec::new();
        let mut no = 0;
        for x in [8.0, 14.0, 20.0, 26.0] {
            for y in [-10.0, 0.0, 10.0] {
                for z in [4.0, 12.0, 22.0] {
                    let Ok(s) = solver.solve_near(Target::new(x, y, z), &arm.home.joints) else {
                        continue;
                    };
                    let d = s.joints.to_degrees();
                    let actual = arm.tip(&Joints::from_degrees(core::array::from_fn(|j| {
                        d[j] + offsets_deg[j]
                    })));
                    no += 1;
                    rows.push(Measurement {
                        no,
                        target_cm: [x, y, z],
                        actual_cm: Some(actual),
                        joints_deg: Some(d),
                    });
                }
            }
        }
        Experiment {
            rows,
            ..Experiment::default()
        }
    }

    fn calibrated(arm: &Arm, offsets_deg: [f32; 4]) -> Calibration {
        let options = Options {
            sag: false,
            lengths: false,
            ..Options::default()
        };
        fit(arm, &measured(arm, offsets_deg), &options).expect("fits")
    }

    #[test]
    fn offsets_are_recovered_and_written_into_the_devices_zero_pulses_only() {
        let arm = Arm::paper();
        let offsets = [1.5, -2.0, 3.0, -1.0];
        let c = calibrated(&arm, offsets);
        for (fitted, &want) in c.fit.offsets_deg.iter().zip(&offsets) {
            assert!(
                (fitted - f64::from(want)).abs() < 0.01,
                "{:?}",
                c.fit.offsets_deg
            );
        }
        assert!(
            c.fit.rms_after_cm < 0.01 && c.fit.rms_before_cm > 0.5,
            "{:?}",
            c.fit
        );
        let mut device = DeviceConfig::paper();
        device.joints[1].max_speed_dps = 45;
        device.joints[5].max_speed_dps = 30;
        let next = device_config(&device, &arm, &c).expect("the same arm");
        for (j, offset) in offsets.iter().enumerate() {
            let (d, n) = (device.joints[j], next.joints[j]);
            let sign = if d.reversed { -1.0 } else { 1.0 };
            let want = f32::from(d.pulse_at_zero_us)
                - sign * f32::from(d.us_per_deg_milli) / 1000.0 * offset;
            assert!(
                (f32::from(n.pulse_at_zero_us) - want).abs() <= 0.6,
                "joint {j}: {} vs {want}",
                n.pulse_at_zero_us
            );
            assert_eq!(n.max_speed_dps, d.max_speed_dps);
        }
        assert_eq!(next.joints[5], device.joints[5]);
        assert_eq!(next.geometry, device.geometry);
        assert_eq!(next.watchdog, device.watchdog);
        // The corrected device, commanded the same joints, now puts each joint where it was
        // commanded: the old servo reads the new pulse as (commanded − offset), and the joint
        // lands at that + offset.
        // (A command the shifted servo cannot reach is outside the narrowed limits: skipped.)
        let (old, new) = (arm.calibration.channels, next.to_arm().calibration.channels);
        let mut checked = 0;
        for m in &measured(&arm, offsets).rows {
            let commanded = m.joints_deg.unwrap();
            for (j, joint) in ik_core::Joint::ALL.iter().take(4).enumerate() {
                let Ok(pulse) = new[j].pulse_us(*joint, commanded[j].to_radians()) else {
                    continue;
                };
                checked += 1;
                let read = old[j].angle(*joint, pulse).unwrap().to_degrees();
                let landed = read + offsets[j];
                // The wire's whole microseconds: under 0.06° at 11 µs/°.
                assert!(
                    (landed - commanded[j]).abs() < 0.06,
                    "{landed} {commanded:?}"
                );
            }
        }
        assert!(checked > 80, "{checked}");
    }

    #[test]
    fn a_device_with_other_settings_is_refused_and_nothing_is_made() {
        let arm = Arm::paper();
        let c = calibrated(&arm, [1.0, 1.0, -1.0, 0.5]);
        let mut device = DeviceConfig::paper();
        device.joints[2].pulse_at_zero_us += 40;
        assert_eq!(
            device_config(&device, &arm, &c),
            Err(WriteRefusal::OtherArm)
        );
        let mut device = DeviceConfig::paper();
        device.geometry.l2 += 50;
        assert_eq!(
            device_config(&device, &arm, &c),
            Err(WriteRefusal::OtherArm)
        );
        // A device compensating a sag the page's arm does not (or the other way round).
        let mut device = DeviceConfig::paper();
        device.sag.compliance_cdeg_per_nm = [400, 0, 0];
        assert_eq!(
            device_config(&device, &arm, &c),
            Err(WriteRefusal::OtherArm)
        );
        // And the same arm still goes through after the refusals.
        assert!(device_config(&DeviceConfig::paper(), &arm, &c).is_ok());
    }

    #[test]
    fn a_fitted_sag_is_written_into_the_devices_sag_item() {
        // Rows from an arm that sags by 4° per N·m on each pitch joint under a 300 g payload.
        let arm = Arm::paper();
        let mut sagging = arm;
        sagging.sag.compliance_deg_per_nm = [4.0; 3];
        sagging.sag.masses.payload_kg = 0.3;
        let mut experiment = measured(&arm, [0.0; 4]);
        for m in &mut experiment.rows {
            let q = Joints::from_degrees(m.joints_deg.unwrap());
            let give = sagging.sag.deflection(&sagging, &q).to_array();
            let bent = q.to_array();
            let landed = Joints::new(
                bent[0],
                bent[1] + give[1],
                bent[2] + give[2],
                bent[3] + give[3],
            );
            m.actual_cm = Some(arm.tip(&landed));
        }
        let options = Options {
            lengths: false,
            masses: sagging.sag.masses,
            ..Options::default()
        };
        let c = fit(&arm, &experiment, &options).expect("fits");
        for s in c.fit.sag_deg_per_nm {
            assert!((s - 4.0).abs() < 0.05, "{:?}", c.fit.sag_deg_per_nm);
        }
        assert!(c.fit.rms_after_cm < 0.01, "{}", c.fit.rms_after_cm);
        let next = device_config(&DeviceConfig::paper(), &arm, &c).expect("the same arm");
        assert_eq!(next.sag.compliance_cdeg_per_nm, [400; 3]);
        assert_eq!(next.sag.masses_g[5], 300);
        // The device's arm is the page's corrected arm, sag and all.
        assert_eq!(
            next.to_arm().sag,
            ik_core::proto::SagConfig::from_sag(&c.corrected.arm.sag).to_sag()
        );
    }

    #[test]
    fn the_papers_rows_fit_and_say_how_little_ten_rows_tell() {
        let table = read(include_str!(
            "../../../tests/data/table1-target-vs-actual.csv"
        ))
        .expect("Table I reads");
        let c = fit(&Arm::paper(), &table.experiment, &Options::default()).expect("fits");
        assert_eq!(c.rows, 10);
        assert!(c.fit.rms_after_cm < c.fit.rms_before_cm);
        assert!(
            c.warnings.iter().any(|w| w.contains("only 10 rows")),
            "{:?}",
            c.warnings
        );
        // Too few rows: a reason, not a panic.
        let mut two = table.experiment.clone();
        two.rows.truncate(1);
        let e = fit(&Arm::paper(), &two, &Options::default()).unwrap_err();
        assert!(e.contains("at least 2"), "{e}");
    }
}
