//! `reachlab plot KIND FILE.csv --svg OUT`: one of the lab's figures ([`ik_core::lab::figure`])
//! of an experiment, as SVG, to a file or stdout. The table is read as `stats` reads it
//! ([`stats::load`]): the same rows kept, the same ones refused with the same reasons.

use std::path::Path;

use ik_core::lab::FigureKind;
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

/// `reachlab plot`.
pub fn run(args: &PlotArgs, json: bool) -> Result<u8, Failure> {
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
    let loaded = stats::load(Table::open(&args.file)?)?;
    for s in &loaded.skipped {
        warn(&s.error);
    }
    let svg = kind.draw(&loaded.experiment, &classes).map_err(|e| {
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
