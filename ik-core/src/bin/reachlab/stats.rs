//! `reachlab stats FILE.csv`: the paper's Table II (error per target) and a Table IV-style summary.
//! The input is read a row at a time (the `csv` crate, through [`Table`]); only the rows' numbers
//! are kept, for the table.

use std::fmt::Write as _;

use ik_core::metrics::{
    Accumulator, ReachClass, ReachClasses, Summary, euclidean_error_f64, horizontal_reach,
};
use serde::Serialize;

use crate::args::StatsArgs;
use crate::csv::{Fields, Table, coordinate, shown};
use crate::output::{EXIT_OK, EXIT_PARTIAL, Failure, Out, warn, xyz};

/// The columns, in the paper's order.
const COLUMNS: [&str; 7] = [
    "no",
    "target_x_cm",
    "target_y_cm",
    "target_z_cm",
    "actual_x_cm",
    "actual_y_cm",
    "actual_z_cm",
];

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

/// Column index of each of [`COLUMNS`], from the header's names (any order).
fn columns(no: usize, names: &[String]) -> Result<[usize; 7], String> {
    let hint = format!("the header must be {}", COLUMNS.join(","));
    let mut idx = [usize::MAX; 7];
    for (i, name) in names.iter().enumerate() {
        let Some(k) = COLUMNS.iter().position(|c| c == name) else {
            return Err(format!(
                "line {no} (header): unknown column {}; {hint}",
                shown(name)
            ));
        };
        if idx[k] != usize::MAX {
            return Err(format!(
                "line {no} (header): column {} appears twice; {hint}",
                shown(name)
            ));
        }
        idx[k] = i;
    }
    if let Some(k) = idx.iter().position(|&i| i == usize::MAX) {
        return Err(format!(
            "line {no} (header): column {} is missing; {hint}",
            COLUMNS[k]
        ));
    }
    Ok(idx)
}

/// One data row (its `line` left for the caller), or why not (without the line number).
fn parse_row(
    fields: &Fields<'_>,
    idx: &[usize; 7],
    classes: &ReachClasses,
) -> Result<Measured, String> {
    if fields.len() != COLUMNS.len() {
        return Err(format!(
            "expected {} fields like the header, found {}",
            COLUMNS.len(),
            fields.len()
        ));
    }
    let no_text = fields.get(idx[0])?;
    let no = no_text
        .parse::<u64>()
        .map_err(|_| format!("no = {} is not a row number (0, 1, 2, …)", shown(no_text)))?;
    let mut v = [0.0f32; 6];
    for (k, slot) in v.iter_mut().enumerate() {
        *slot = coordinate(COLUMNS[k + 1], fields.get(idx[k + 1])?)?;
    }
    let target = [v[0], v[1], v[2]];
    let actual = [v[3], v[4], v[5]];
    let reach = horizontal_reach(target);
    Ok(Measured {
        line: 0,
        no,
        target,
        actual,
        reach,
        class: classes.classify(reach),
        error: euclidean_error_f64(target, actual),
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
    /// Over every good row.
    pub overall: Summary,
    /// Per reach class, in [`ReachClass::ALL`] order.
    pub by_class: [Summary; 3],
    /// The classes used.
    pub classes: ReachClasses,
    /// The success tolerance (cm).
    pub tolerance: f32,
}

/// The thresholds of `args`, or why they cannot work.
pub fn classes(args: &StatsArgs) -> Result<ReachClasses, Failure> {
    if args.moderate_max < args.vertical_max {
        return Err(Failure::new(
            "bad_arguments",
            format!(
                "--moderate-max {} cm is below --vertical-max {} cm; the moderate class must start where the vertical one ends",
                args.moderate_max, args.vertical_max
            ),
        ));
    }
    Ok(ReachClasses {
        vertical_max_cm: args.vertical_max,
        moderate_max_cm: args.moderate_max,
    })
}

/// Reads the whole table: every good row summarised, every malformed one reported with its line
/// number; only a missing or bad header (or input that cannot be read) fails.
pub fn compute(
    mut table: Table<'_>,
    classes: ReachClasses,
    tolerance: f32,
) -> Result<Report, Failure> {
    let Some(header) = table.header()? else {
        return Err(Failure::new(
            "bad_header",
            format!(
                "{} is empty; the first line must be the header {}",
                table.name(),
                COLUMNS.join(",")
            ),
        ));
    };
    let idx = columns(header.line, &header.names).map_err(|e| Failure::new("bad_header", e))?;

    let mut rows = Vec::new();
    let mut skipped = Vec::new();
    let mut overall = Accumulator::new(tolerance);
    let mut by_class = [Accumulator::new(tolerance); 3];
    while let Some((no, parsed)) = table.next_row(|f| parse_row(f, &idx, &classes))? {
        match parsed {
            Ok(m) => {
                overall.push(m.error);
                by_class[class_index(m.class)].push(m.error);
                rows.push(Measured { line: no, ..m });
            }
            Err(e) => skipped.push(SkippedJson {
                line: no,
                error: format!("line {no}: {e}"),
            }),
        }
    }
    Ok(Report {
        rows,
        skipped,
        overall: overall.summary(),
        by_class: by_class.map(|a| a.summary()),
        classes,
        tolerance,
    })
}

/// `reachlab stats`.
pub fn run(args: &StatsArgs, json: bool) -> Result<u8, Failure> {
    let classes = classes(args)?;
    let report = compute(Table::open(&args.file)?, classes, args.tolerance)?;
    for s in &report.skipped {
        warn(&s.error);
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

fn class_index(c: ReachClass) -> usize {
    match c {
        ReachClass::Vertical => 0,
        ReachClass::Moderate => 1,
        ReachClass::Extended => 2,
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
