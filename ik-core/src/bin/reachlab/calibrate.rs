//! `reachlab calibrate FILE.csv`: joint offsets (and, where the rows identify them, gravity sag
//! and length corrections) fitted to measured positions by [`ik_core::calibrate`], with the error
//! model's own fit beside it, and the corrected arm as the arm file `--arm` reads. The table is
//! read as `stats` reads it ([`stats::load`]): the same rows kept, the same ones refused.

use std::fmt::Write as _;

use ik_core::Arm;
use ik_core::calibrate::{self, CONDITION_LIMIT, Commanded, Fit, ModelFit, Options, Skipped};
use ik_core::error_model::ErrorModel;
use ik_core::lab::data::Column;
use serde::Serialize;

use crate::args::CalibrateArgs;
use crate::csv::Table;
use crate::output::{EXIT_OK, EXIT_PARTIAL, Failure, Out, warn};
use crate::stats::{self, SkippedJson};

#[derive(Serialize)]
struct LengthsJson {
    base_height: f64,
    l1: f64,
    l2: f64,
    l3: f64,
}

#[derive(Serialize)]
struct FittedJson {
    parameter: String,
    value: f64,
    standard_error: Option<f64>,
    unit: &'static str,
}

#[derive(Serialize)]
struct HeldJson {
    parameter: String,
    reason: String,
}

#[derive(Serialize)]
struct RowJson {
    no: u64,
    commanded_deg: [f32; 4],
    commanded: &'static str,
    before_cm: f64,
    after_cm: f64,
}

#[derive(Serialize)]
struct ModelJson {
    sag_scale: f64,
    sag_scale_error: f64,
    backlash_deg: f64,
    backlash_error_deg: f64,
    measured_rms_cm: f64,
    unexplained_rms_cm: f64,
    explained_fraction: f64,
    random_rms_cm: f64,
}

#[derive(Serialize)]
struct CalibrateJson {
    offsets_deg: [f64; 4],
    rms_before_cm: f64,
    rms_after_cm: f64,
    rms_arm_cm: f64,
    cross_validated_rms_cm: Option<f64>,
    sag_deg_per_nm: [f64; 3],
    length_corrections_cm: LengthsJson,
    fitted: Vec<FittedJson>,
    unidentifiable: Vec<HeldJson>,
    uncertain: Vec<String>,
    condition_number: f64,
    condition_limit: f64,
    warnings: Vec<String>,
    rows: Vec<RowJson>,
    error_model: Option<ModelJson>,
    /// Serialised as `reachlab arm` prints it (f32 numbers at their shortest).
    arm: Arm,
    skipped: Vec<SkippedJson>,
}

/// `reachlab calibrate`.
pub fn run(arm: &Arm, args: &CalibrateArgs, json: bool) -> Result<u8, Failure> {
    let loaded = stats::load(Table::open(&args.file)?)?;
    let name = args.file.display().to_string();
    if !loaded.has_actual {
        return Err(Failure::new(
            "bad_header",
            format!(
                "{name} has no actual_x_cm, actual_y_cm and actual_z_cm columns: calibrate fits \
                 measured positions; the header must be {}",
                Column::PAPER.map(Column::name).join(",")
            ),
        ));
    }
    for s in &loaded.skipped {
        warn(&s.error);
    }
    let (observations, left_out) = calibrate::observations(arm, &loaded.experiment);
    let unmeasured = left_out
        .iter()
        .filter(|s| matches!(s, Skipped::NotMeasured { .. }))
        .count();
    if unmeasured > 0 {
        warn(format_args!(
            "reachlab: {unmeasured} target(s) not measured yet (actual position empty) left out"
        ));
    }
    for s in left_out
        .iter()
        .filter(|s| !matches!(s, Skipped::NotMeasured { .. }))
    {
        warn(format_args!("reachlab: {s}"));
    }
    let options = Options {
        sag: !args.no_sag,
        lengths: !args.no_lengths,
        ..Options::default()
    };
    let cannot = |e: &dyn std::fmt::Display| {
        Failure::new("cannot_calibrate", format!("{name}: {e}")).with("rows", observations.len())
    };
    let fit = calibrate::calibrate(arm, &observations, &options).map_err(|e| cannot(&e))?;
    let model = calibrate::fit_model(arm, &observations, &ErrorModel::HOBBY).ok();
    let corrected = fit.corrected_arm(arm).map_err(|e| {
        cannot(&format_args!(
            "the corrected arm does not validate ({e}); fit fewer parameters (--no-lengths)"
        ))
    })?;
    let warnings = fit.warnings(&corrected, observations.len());
    let mut out = Out::new();
    if json {
        out.json(&to_json(
            &fit,
            model.as_ref(),
            &observations,
            warnings,
            corrected.arm,
            &loaded.skipped,
        ))?;
    } else {
        for w in &warnings {
            warn(format_args!("reachlab: warning: {w}"));
        }
        out.raw(&text_report(&fit, model.as_ref(), &observations))?;
        out.line("Corrected arm (save it and pass it back with --arm):")?;
        out.json_pretty(&corrected.arm)?;
    }
    out.finish()?;
    if loaded.skipped.is_empty() {
        Ok(EXIT_OK)
    } else {
        warn(format_args!(
            "reachlab: {} malformed row(s) skipped; the fit covers the other {} row(s)",
            loaded.skipped.len(),
            observations.len()
        ));
        Ok(EXIT_PARTIAL)
    }
}

fn to_json(
    fit: &Fit,
    model: Option<&ModelFit>,
    observations: &[calibrate::Observation],
    warnings: Vec<String>,
    arm: Arm,
    skipped: &[SkippedJson],
) -> CalibrateJson {
    let c = fit.length_corrections_cm;
    CalibrateJson {
        offsets_deg: fit.offsets_deg,
        rms_before_cm: fit.rms_before_cm,
        rms_after_cm: fit.rms_after_cm,
        rms_arm_cm: fit.rms_arm_cm,
        cross_validated_rms_cm: fit.cross_validated_rms_cm,
        sag_deg_per_nm: fit.sag_deg_per_nm,
        length_corrections_cm: LengthsJson {
            base_height: c[0],
            l1: c[1],
            l2: c[2],
            l3: c[3],
        },
        fitted: fit
            .fitted
            .iter()
            .map(|&(p, e)| FittedJson {
                parameter: p.to_string(),
                value: fit.value(p),
                standard_error: e.is_finite().then_some(e),
                unit: p.unit(),
            })
            .collect(),
        unidentifiable: fit
            .held
            .iter()
            .map(|&(p, h)| HeldJson {
                parameter: p.to_string(),
                reason: h.to_string(),
            })
            .collect(),
        uncertain: fit.uncertain.iter().map(|(p, _)| p.to_string()).collect(),
        condition_number: fit.condition_number,
        condition_limit: CONDITION_LIMIT,
        warnings,
        rows: observations
            .iter()
            .zip(&fit.rows)
            .map(|(o, r)| RowJson {
                no: o.no,
                commanded_deg: o.commanded.to_degrees(),
                commanded: match o.source {
                    Commanded::Recorded => "recorded",
                    Commanded::Solved => "solved",
                },
                before_cm: r.before_cm,
                after_cm: r.after_cm,
            })
            .collect(),
        error_model: model.map(|m| ModelJson {
            sag_scale: m.sag_scale,
            sag_scale_error: m.sag_scale_error,
            backlash_deg: m.backlash_deg,
            backlash_error_deg: m.backlash_error_deg,
            measured_rms_cm: m.measured_rms_cm,
            unexplained_rms_cm: m.unexplained_rms_cm,
            explained_fraction: m.explained_fraction,
            random_rms_cm: m.random_rms_cm,
        }),
        arm,
        skipped: skipped.to_vec(),
    }
}

/// The text report: offsets, errors before and after, each row, the error model's share.
fn text_report(
    fit: &Fit,
    model: Option<&ModelFit>,
    observations: &[calibrate::Observation],
) -> String {
    let mut t = String::new();
    // Writing to a String cannot fail.
    let _ = write_text(&mut t, fit, model, observations);
    t
}

fn write_text(
    out: &mut String,
    fit: &Fit,
    model: Option<&ModelFit>,
    observations: &[calibrate::Observation],
) -> std::fmt::Result {
    let o = fit.offsets_deg;
    writeln!(
        out,
        "Joint offsets (deg, actual = commanded + offset): base {:.2}, shoulder {:.2}, elbow {:.2}, wrist pitch {:.2}",
        o[0], o[1], o[2], o[3]
    )?;
    writeln!(
        out,
        "RMS error: before {:.2} cm, after {:.2} cm (offsets and lengths alone {:.2} cm)",
        fit.rms_before_cm, fit.rms_after_cm, fit.rms_arm_cm
    )?;
    match fit.cross_validated_rms_cm {
        Some(cv) => writeln!(
            out,
            "Leave-one-out RMS {cv:.2} cm: each row predicted by a fit of the others"
        )?,
        None => writeln!(out, "Leave-one-out: too few rows")?,
    }
    writeln!(out)?;
    writeln!(
        out,
        "{:<22} {:>10} {:>10}  unit",
        "fitted", "value", "std err"
    )?;
    for &(p, e) in &fit.fitted {
        writeln!(
            out,
            "{:<22} {:>10.3} {:>10.3}  {}",
            p.to_string(),
            fit.value(p),
            e,
            p.unit()
        )?;
    }
    for &(p, h) in &fit.held {
        writeln!(out, "{:<22} {:>10}  {}", p.to_string(), "held 0", h)?;
    }
    writeln!(
        out,
        "condition number {:.1} (limit {CONDITION_LIMIT:.0})",
        fit.condition_number
    )?;
    writeln!(out)?;
    writeln!(
        out,
        "{:>4}  {:<34} {:<8} {:>10} {:>10}",
        "no", "commanded (deg)", "from", "before cm", "after cm"
    )?;
    for (ob, r) in observations.iter().zip(&fit.rows) {
        let d = ob.commanded.to_degrees();
        writeln!(
            out,
            "{:>4}  {:<34} {:<8} {:>10.2} {:>10.2}",
            ob.no,
            format!("{:.1}, {:.1}, {:.1}, {:.1}", d[0], d[1], d[2], d[3]),
            match ob.source {
                Commanded::Recorded => "recorded",
                Commanded::Solved => "IK",
            },
            r.before_cm,
            r.after_cm
        )?;
    }
    if let Some(m) = model {
        writeln!(out)?;
        writeln!(
            out,
            "Error model fitted: sag x{:.2} (+-{:.2}) of the defaults, backlash {:.2} (+-{:.2}) deg;",
            m.sag_scale, m.sag_scale_error, m.backlash_deg, m.backlash_error_deg
        )?;
        writeln!(
            out,
            "it explains {:.0}% of the measured error's sum of squares ({:.2} cm RMS measured, {:.2} cm left);",
            100.0 * m.explained_fraction,
            m.measured_rms_cm,
            m.unexplained_rms_cm
        )?;
        writeln!(
            out,
            "its random sources alone predict {:.2} cm RMS. From {} rows, two numbers are all it can fit.",
            m.random_rms_cm, m.rows
        )?;
    }
    writeln!(out)
}
