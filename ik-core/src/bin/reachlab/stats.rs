//! `reachlab stats FILE.csv`: the paper's Table II (error per target) and a Table IV-style summary.
//! The input is read a row at a time (the `csv` crate, through [`Table`]); each row is checked,
//! assessed and summarised by the accuracy lab ([`ik_core::lab`]), which the page uses too, so both
//! give the same numbers and the same reasons. Only the rows' numbers are kept, for the table.

use std::fmt::Write as _;

use ik_core::lab::data::{Column, Columns, Experiment, Measurement};
use ik_core::lab::file::version_line;
use ik_core::lab::{RowProblem, Tally, assess};
use ik_core::metrics::{ReachClass, ReachClasses, Summary};
use serde::Serialize;

use crate::args::StatsArgs;
use crate::csv::{Fields, Table};
use crate::output::{EXIT_OK, EXIT_PARTIAL, Failure, Out, warn, xyz};

/// One measured row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measured {
    /// 1-based line number in the input.
    pub line: usize,
    /// The row's `no` field.
    pub no: u64,
    /// Target (cm).
    pub target: [f32; 3],
    /// Measured tip (cm).
    pub actual: [f32; 3],
    /// Horizontal reach of the target (cm).
    pub reach: f32,
    /// Its reach class.
    pub class: ReachClass,
    /// Positioning error (cm), in f64 so that it is finite for any accepted row.
    pub error: f64,
}

/// A table read through the lab's rules: the good rows as an experiment, the line of each, the
/// rows refused; and whether the header has the actual position.
pub struct Loaded {
    /// The good rows.
    pub experiment: Experiment,
    /// The line each of them starts on.
    pub lines: Vec<usize>,
    /// The malformed rows.
    pub skipped: Vec<SkippedJson>,
    /// The header has `actual_x_cm` … `actual_z_cm`.
    pub has_actual: bool,
}

/// Reads a table as an experiment (`stats` and `plot`): an optional version line, the header,
/// then every row checked by [`Columns::parse`]; a malformed row is reported with its line (and,
/// in JSON, its column) and the rest still read. Only a missing or bad header or version (or input
/// that cannot be read) fails.
pub fn load(mut table: Table<'_>) -> Result<Loaded, Failure> {
    let paper = Column::PAPER.map(Column::name).join(",");
    let empty = |table: &Table<'_>| {
        Failure::new(
            "bad_header",
            format!(
                "{} is empty; the first line must be the header {paper}",
                table.name()
            ),
        )
    };
    let Some(mut header) = table.header()? else {
        return Err(empty(&table));
    };
    let mut version = 0;
    if let Some(v) = version_line(&header.names.join(", "), header.line) {
        version = v.map_err(|e| {
            let code = match e {
                ik_core::lab::FileError::NewerVersion { .. } => "newer_version",
                _ => "bad_header",
            };
            Failure::new(code, format!("{}: {e}", table.name())).with("file", table.name())
        })?;
        header = table.header()?.ok_or_else(|| empty(&table))?;
    }
    let columns = Columns::from_header(&header.names)
        .map_err(|e| Failure::new("bad_header", format!("line {} (header): {e}", header.line)))?;

    let mut loaded = Loaded {
        experiment: Experiment {
            version,
            rows: Vec::new(),
        },
        lines: Vec::new(),
        skipped: Vec::new(),
        has_actual: columns.has_actual(),
    };
    let mut column = None;
    while let Some((no, parsed)) = table.next_row(|f| parse_row(f, &columns, &mut column))? {
        match parsed {
            Ok(m) => {
                loaded.experiment.rows.push(m);
                loaded.lines.push(no);
            }
            Err(e) => loaded.skipped.push(SkippedJson {
                line: no,
                column: column.take(),
                error: format!("line {no}: {e}"),
            }),
        }
    }
    Ok(loaded)
}

/// One data row, or why not (without the line number), with the 1-based column to blame in
/// `column` when one is. An `Err` also tells the reader that a row run over several lines by a
/// quote is no valid row (it then reads the lines after its first as rows of their own).
fn parse_row(
    fields: &Fields<'_>,
    columns: &Columns,
    column: &mut Option<usize>,
) -> Result<Measurement, String> {
    *column = None;
    if fields.len() != columns.len() {
        let count = RowProblem::FieldCount {
            expected: columns.len(),
            found: fields.len(),
        };
        return Err(count.to_string());
    }
    let mut text = Vec::with_capacity(fields.len());
    for i in 0..fields.len() {
        text.push(fields.get(i).inspect_err(|_| *column = Some(i + 1))?);
    }
    columns.parse(&text).map_err(|p| {
        *column = p.column();
        p.to_string()
    })
}

#[derive(Serialize)]
struct RowJson {
    no: u64,
    target_cm: [f32; 3],
    actual_cm: [f32; 3],
    horizontal_reach_cm: f32,
    class: &'static str,
    error_cm: f64,
}

#[derive(Serialize)]
struct SummaryJson {
    n: usize,
    mean_cm: f64,
    std_cm: f64,
    max_cm: f64,
    successes: usize,
    success_rate: f64,
}

impl From<Summary> for SummaryJson {
    fn from(s: Summary) -> Self {
        Self {
            n: s.n,
            mean_cm: s.mean_cm,
            std_cm: s.std_cm,
            max_cm: s.max_cm,
            successes: s.successes,
            success_rate: s.success_rate,
        }
    }
}

#[derive(Serialize)]
struct ByClassJson {
    vertical: SummaryJson,
    moderate: SummaryJson,
    extended: SummaryJson,
}

#[derive(Serialize)]
struct ClassesJson {
    vertical_max_cm: f32,
    moderate_max_cm: f32,
}

/// A row left out, with its line number and why.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SkippedJson {
    /// 1-based line number.
    pub line: usize,
    /// The 1-based column (field) to blame, when one is.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub column: Option<usize>,
    /// `line N: …`.
    pub error: String,
}

/// The JSON output.
#[derive(Serialize)]
pub struct StatsJson {
    rows: Vec<RowJson>,
    overall: SummaryJson,
    by_class: ByClassJson,
    tolerance_cm: f32,
    std: &'static str,
    reach_classes: ClassesJson,
    skipped: Vec<SkippedJson>,
}

/// What `stats` computes from its input: the rows, the rows skipped and the summaries.
pub struct Report {
    /// The good rows, in input order.
    pub rows: Vec<Measured>,
    /// The malformed rows.
    pub skipped: Vec<SkippedJson>,
    /// Targets not measured yet, left out.
    pub unmeasured: usize,
    /// Over every good row.
    pub overall: Summary,
    /// Per reach class, in [`ReachClass::ALL`] order.
    pub by_class: [Summary; 3],
    /// The classes used.
    pub classes: ReachClasses,
    /// The success tolerance (cm).
    pub tolerance: f32,
}

/// The reach classes of `--vertical-max` and `--moderate-max`, or why they cannot work.
pub fn classes(vertical_max: f32, moderate_max: f32) -> Result<ReachClasses, Failure> {
    if moderate_max < vertical_max {
        return Err(Failure::new(
            "bad_arguments",
            format!(
                "--moderate-max {} cm is below --vertical-max {} cm; the moderate class must start where the vertical one ends",
                moderate_max, vertical_max
            ),
        ));
    }
    Ok(ReachClasses {
        vertical_max_cm: vertical_max,
        moderate_max_cm: moderate_max,
    })
}

/// Reads the whole table: every good row summarised, every malformed one reported with its line
/// number; only a missing or bad header (or input that cannot be read) fails. A target not
/// measured yet (its actual fields empty) is left out, and counted in [`Report::unmeasured`].
pub fn compute(table: Table<'_>, classes: ReachClasses, tolerance: f32) -> Result<Report, Failure> {
    let name = table.name().to_owned();
    let loaded = load(table)?;
    if !loaded.has_actual {
        return Err(Failure::new(
            "bad_header",
            format!(
                "{name} has no actual_x_cm, actual_y_cm and actual_z_cm columns: stats \
                 compares measured positions with the targets; the header must be {}",
                Column::PAPER.map(Column::name).join(",")
            ),
        ));
    }
    let mut rows = Vec::new();
    let mut tally = Tally::new(tolerance);
    let mut unmeasured = 0;
    for (m, &line) in loaded.experiment.rows.iter().zip(&loaded.lines) {
        let Some(a) = assess(m, &classes) else {
            unmeasured += 1;
            continue;
        };
        tally.push(&a);
        rows.push(Measured {
            line,
            no: a.no,
            target: a.target_cm,
            actual: a.actual_cm,
            reach: a.reach_cm,
            class: a.class,
            error: a.error_cm,
        });
    }
    let summaries = tally.summaries();
    Ok(Report {
        rows,
        skipped: loaded.skipped,
        unmeasured,
        overall: summaries.overall,
        by_class: summaries.by_class,
        classes,
        tolerance,
    })
}

/// `reachlab stats`.
pub fn run(args: &StatsArgs, json: bool) -> Result<u8, Failure> {
    let classes = classes(args.vertical_max, args.moderate_max)?;
    let report = compute(Table::open(&args.file)?, classes, args.tolerance)?;
    for s in &report.skipped {
        warn(&s.error);
    }
    if report.unmeasured > 0 {
        warn(format_args!(
            "reachlab: {} target(s) not measured yet (actual position empty) left out",
            report.unmeasured
        ));
    }
    let mut out = Out::new();
    if json {
        out.json(&to_json(&report))?;
    } else {
        out.raw(&text_report(&report))?;
    }
    out.finish()?;
    let skipped_rows = report.skipped.len();
    if skipped_rows > 0 {
        warn(format_args!(
            "reachlab: {skipped_rows} malformed row(s) skipped; the statistics cover the other {} row(s)",
            report.rows.len()
        ));
        Ok(EXIT_PARTIAL)
    } else {
        Ok(EXIT_OK)
    }
}

/// The JSON output of a report.
pub fn to_json(report: &Report) -> StatsJson {
    let [vertical, moderate, extended] = report.by_class.map(SummaryJson::from);
    StatsJson {
        rows: report
            .rows
            .iter()
            .map(|r| RowJson {
                no: r.no,
                target_cm: r.target,
                actual_cm: r.actual,
                horizontal_reach_cm: r.reach,
                class: r.class.name(),
                error_cm: r.error,
            })
            .collect(),
        overall: report.overall.into(),
        by_class: ByClassJson {
            vertical,
            moderate,
            extended,
        },
        tolerance_cm: report.tolerance,
        std: "sample",
        reach_classes: ClassesJson {
            vertical_max_cm: report.classes.vertical_max_cm,
            moderate_max_cm: report.classes.moderate_max_cm,
        },
        skipped: report.skipped.clone(),
    }
}

/// The text output of a report: the per-row table, then the summaries.
pub fn text_report(report: &Report) -> String {
    let mut t = String::new();
    // Writing to a String cannot fail.
    let _ = write_text(&mut t, report);
    t
}

fn write_text(out: &mut String, report: &Report) -> std::fmt::Result {
    let Report {
        rows,
        overall,
        by_class,
        classes,
        tolerance,
        ..
    } = report;
    writeln!(
        out,
        "Positioning error per target: e = |actual - target| (eq. 10, as in Table II)"
    )?;
    writeln!(
        out,
        "{:>4}  {:<24} {:<24} {:>9}  {:<9} {:>8}",
        "no", "target (cm)", "actual (cm)", "reach cm", "class", "error cm"
    )?;
    for r in rows {
        writeln!(
            out,
            "{:>4}  {:<24} {:<24} {:>9.2}  {:<9} {:>8.2}",
            r.no,
            format!("({})", xyz(r.target, 2)),
            format!("({})", xyz(r.actual, 2)),
            r.reach,
            r.class.name(),
            r.error
        )?;
    }
    if rows.is_empty() {
        writeln!(out, "  (no data rows)")?;
    }
    writeln!(out)?;
    writeln!(
        out,
        "Summary (sample std, n - 1; success = error <= {tolerance:.2} cm)"
    )?;
    writeln!(
        out,
        "{:<10} {:>4} {:>9} {:>9} {:>9} {:>9}",
        "class", "n", "mean cm", "std cm", "max cm", "success"
    )?;
    let line = |name: &str, s: &Summary| {
        format!(
            "{:<10} {:>4} {:>9.2} {:>9.2} {:>9.2} {:>8.1}%",
            name,
            s.n,
            s.mean_cm,
            s.std_cm,
            s.max_cm,
            100.0 * s.success_rate
        )
    };
    writeln!(out, "{}", line("overall", overall))?;
    for (c, s) in ReachClass::ALL.iter().zip(by_class.iter()) {
        writeln!(out, "{}", line(c.name(), s))?;
    }
    writeln!(out)?;
    writeln!(
        out,
        "Reach class by the target's horizontal reach sqrt(x^2 + y^2): vertical <= {:.2} cm < moderate <= {:.2} cm < extended.",
        classes.vertical_max_cm, classes.moderate_max_cm
    )
}
