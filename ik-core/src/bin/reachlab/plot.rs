//! `reachlab plot KIND FILE.csv --svg OUT`: one of the lab's figures ([`ik_core::lab::figure`])
//! of an experiment, as SVG, to a file or stdout. The table is read as `stats` reads it
//! ([`stats::load`]): the same rows kept, the same ones refused with the same reasons. With
//! `--predicted`, Figure 3 carries the error model's band per row ([`ik_core::lab::predicted`]).

use std::path::Path;

use ik_core::Arm;
use ik_core::error_model::ErrorModel;
use ik_core::lab::{FigureKind, predict};
use serde::Serialize;

use crate::args::{PlotArgs, PlotKind};
use crate::csv::Table;
use crate::output::{EXIT_OK, EXIT_PARTIAL, Failure, Out, warn};
use crate::stats::{self, SkippedJson};

/// What `plot --json` prints once the file is written.
#[derive(Serialize)]
struct PlotJson<'a> {
    figure: &'static str,
    svg: String,
    bytes: usize,
    rows: usize,
    skipped: &'a [SkippedJson],
}

/// `reachlab plot`; `arm` is the arm the predicted band is computed on (given with
/// `--predicted`).
pub fn run(args: &PlotArgs, arm: Option<&Arm>, json: bool) -> Result<u8, Failure> {
    let to_stdout = args.svg.as_os_str() == "-";
    if to_stdout && json {
        return Err(Failure::new(
            "bad_arguments",
            "--svg - and --json would both write to stdout; give --svg a file name",
        ));
    }
    let classes = stats::classes(args.vertical_max, args.moderate_max)?;
    let kind = match args.kind {
        PlotKind::Xy => FigureKind::Xy,
        PlotKind::Reach => FigureKind::Reach,
        PlotKind::Axes => FigureKind::Axes,
    };
    if args.predicted && kind != FigureKind::Reach {
        return Err(Failure::new(
            "bad_arguments",
            format!("--predicted draws on the reach figure only, not on {kind}"),
        ));
    }
    let loaded = stats::load(Table::open(&args.file)?)?;
    for s in &loaded.skipped {
        warn(&s.error);
    }
    let drawn = match arm.filter(|_| args.predicted) {
        Some(arm) => {
            let (bands, left_out) = predict(arm, &ErrorModel::HOBBY, &loaded.experiment);
            for s in left_out
                .iter()
                .filter(|s| !matches!(s, ik_core::lab::Skipped::NotMeasured { .. }))
            {
                warn(format_args!("reachlab: no prediction for {s}"));
            }
            kind.figure_predicted(&loaded.experiment, &classes, &bands)
        }
        None => kind.figure(&loaded.experiment, &classes),
    };
    let svg = drawn.map(|f| f.svg).map_err(|e| {
        let input = args.file.display();
        Failure::new("nothing_to_plot", format!("{input}: {e}"))
    })?;
    if to_stdout {
        let mut out = Out::new();
        out.raw(&svg)?;
        out.finish()?;
    } else {
        write(&args.svg, &svg)?;
        let mut out = Out::new();
        let name = args.svg.display().to_string();
        if json {
            out.json(&PlotJson {
                figure: kind.name(),
                svg: name,
                bytes: svg.len(),
                rows: loaded.experiment.rows.len(),
                skipped: &loaded.skipped,
            })?;
        } else {
            out.line(format_args!(
                "{kind} figure of {} row(s) written to {name} ({} bytes)",
                loaded.experiment.rows.len(),
                svg.len()
            ))?;
        }
        out.finish()?;
    }
    let skipped_rows = loaded.skipped.len();
    if skipped_rows > 0 {
        warn(format_args!(
            "reachlab: {skipped_rows} malformed row(s) left out; the figure shows the other {} row(s)",
            loaded.experiment.rows.len()
        ));
        Ok(EXIT_PARTIAL)
    } else {
        Ok(EXIT_OK)
    }
}

fn write(path: &Path, svg: &str) -> Result<(), Failure> {
    std::fs::write(path, svg).map_err(|e| {
        let name = path.display().to_string();
        Failure::new(
            "output_failed",
            format!("cannot write {name}: {e}; check the folder exists and is writable (or use --svg - for stdout)"),
        )
        .with("file", &name)
    })
}
