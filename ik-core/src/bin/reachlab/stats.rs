//! `reachlab stats FILE.csv`: the paper's Table II (error per target) and a Table IV-style summary.

use ik_core::metrics::{
    Accumulator, ReachClass, ReachClasses, Summary, euclidean_error, horizontal_reach,
};
use serde::Serialize;

use crate::args::StatsArgs;
use crate::csv::{header_names, number, numbered_lines, read_input, split_record};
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
struct Measured {
    no: u64,
    target: [f32; 3],
    actual: [f32; 3],
    reach: f32,
    class: ReachClass,
    error: f32,
}

/// Column index of each of [`COLUMNS`], from the header.
fn columns(no: usize, line: &str) -> Result<[usize; 7], String> {
    let hint = format!("the header must be {}", COLUMNS.join(","));
    let names = header_names(line).map_err(|e| format!("line {no} (header): {e}; {hint}"))?;
    let mut idx = [usize::MAX; 7];
    for (i, name) in names.iter().enumerate() {
        let Some(k) = COLUMNS.iter().position(|c| c == name) else {
            return Err(format!(
                "line {no} (header): unknown column {name:?}; {hint}"
            ));
        };
        if idx[k] != usize::MAX {
            return Err(format!(
                "line {no} (header): column {name:?} appears twice; {hint}"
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

fn parse_row(line: &str, idx: &[usize; 7], classes: &ReachClasses) -> Result<Measured, String> {
    let fields = split_record(line)?;
    if fields.len() != COLUMNS.len() {
        return Err(format!(
            "expected {} fields like the header, found {}",
            COLUMNS.len(),
            fields.len()
        ));
    }
    let no_text = &fields[idx[0]];
    let no = no_text
        .parse::<u64>()
        .map_err(|_| format!("no = {no_text:?} is not a row number (0, 1, 2, …)"))?;
    let mut v = [0.0f32; 6];
    for (k, slot) in v.iter_mut().enumerate() {
        *slot = number(COLUMNS[k + 1], &fields[idx[k + 1]])?;
    }
    let target = [v[0], v[1], v[2]];
    let actual = [v[3], v[4], v[5]];
    let reach = horizontal_reach(target);
    Ok(Measured {
        no,
        target,
        actual,
        reach,
        class: classes.classify(reach),
        error: euclidean_error(target, actual),
    })
}

#[derive(Serialize)]
struct RowJson {
    no: u64,
    target_cm: [f32; 3],
    actual_cm: [f32; 3],
    horizontal_reach_cm: f32,
    class: &'static str,
    error_cm: f32,
}

#[derive(Serialize)]
struct SummaryJson {
    n: usize,
    mean_cm: f32,
    std_cm: f32,
    max_cm: f32,
    successes: usize,
    success_rate: f32,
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

#[derive(Serialize)]
struct SkippedJson {
    line: usize,
    error: String,
}

#[derive(Serialize)]
struct StatsJson {
    rows: Vec<RowJson>,
    overall: SummaryJson,
    by_class: ByClassJson,
    tolerance_cm: f32,
    std: &'static str,
    reach_classes: ClassesJson,
    skipped: Vec<SkippedJson>,
}

/// `reachlab stats`.
pub fn run(args: &StatsArgs, json: bool) -> Result<u8, Failure> {
    if args.moderate_max < args.vertical_max {
        return Err(Failure::new(
            "bad_arguments",
            format!(
                "--moderate-max {} cm is below --vertical-max {} cm; the moderate class must start where the vertical one ends",
                args.moderate_max, args.vertical_max
            ),
        ));
    }
    let classes = ReachClasses {
        vertical_max_cm: args.vertical_max,
        moderate_max_cm: args.moderate_max,
    };
    let text = read_input(&args.file)?;
    let mut lines = numbered_lines(&text);
    let Some((first_no, first)) = lines.next() else {
        return Err(Failure::new(
            "bad_header",
            format!(
                "{} is empty; the first line must be the header {}",
                args.file.display(),
                COLUMNS.join(",")
            ),
        ));
    };
    let idx = columns(first_no, first).map_err(|e| Failure::new("bad_header", e))?;

    let mut rows = Vec::new();
    let mut skipped = Vec::new();
    for (no, line) in lines {
        match parse_row(line, &idx, &classes) {
            Ok(m) => rows.push(m),
            Err(e) => {
                warn(format_args!("line {no}: {e}"));
                skipped.push(SkippedJson {
                    line: no,
                    error: format!("line {no}: {e}"),
                });
            }
        }
    }

    let mut overall = Accumulator::new(args.tolerance);
    let mut by_class = [Accumulator::new(args.tolerance); 3];
    for r in &rows {
        overall.push(r.error);
        by_class[class_index(r.class)].push(r.error);
    }
    let overall = overall.summary();
    let by_class = by_class.map(|a| a.summary());

    let skipped_rows = skipped.len();
    let mut out = Out::new();
    if json {
        let [vertical, moderate, extended] = by_class.map(SummaryJson::from);
        out.json(&StatsJson {
            rows: rows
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
            overall: overall.into(),
            by_class: ByClassJson {
                vertical,
                moderate,
                extended,
            },
            tolerance_cm: args.tolerance,
            std: "sample",
            reach_classes: ClassesJson {
                vertical_max_cm: classes.vertical_max_cm,
                moderate_max_cm: classes.moderate_max_cm,
            },
            skipped,
        })?;
    } else {
        write_text(
            &mut out,
            &rows,
            &overall,
            &by_class,
            &classes,
            args.tolerance,
        )?;
    }
    out.finish()?;
    if skipped_rows > 0 {
        warn(format_args!(
            "reachlab: {skipped_rows} malformed row(s) skipped; the statistics cover the other {} row(s)",
            rows.len()
        ));
        Ok(EXIT_PARTIAL)
    } else {
        Ok(EXIT_OK)
    }
}

fn class_index(c: ReachClass) -> usize {
    match c {
        ReachClass::Vertical => 0,
        ReachClass::Moderate => 1,
        ReachClass::Extended => 2,
    }
}

fn write_text(
    out: &mut Out,
    rows: &[Measured],
    overall: &Summary,
    by_class: &[Summary; 3],
    classes: &ReachClasses,
    tolerance: f32,
) -> Result<(), Failure> {
    out.line("Positioning error per target: e = |actual - target| (eq. 10, as in Table II)")?;
    out.line(format_args!(
        "{:>4}  {:<24} {:<24} {:>9}  {:<9} {:>8}",
        "no", "target (cm)", "actual (cm)", "reach cm", "class", "error cm"
    ))?;
    for r in rows {
        out.line(format_args!(
            "{:>4}  {:<24} {:<24} {:>9.2}  {:<9} {:>8.2}",
            r.no,
            format!("({})", xyz(r.target, 2)),
            format!("({})", xyz(r.actual, 2)),
            r.reach,
            r.class.name(),
            r.error
        ))?;
    }
    if rows.is_empty() {
        out.line("  (no data rows)")?;
    }
    out.line("")?;
    out.line(format_args!(
        "Summary (sample std, n - 1; success = error <= {tolerance:.2} cm)"
    ))?;
    out.line(format_args!(
        "{:<10} {:>4} {:>9} {:>9} {:>9} {:>9}",
        "class", "n", "mean cm", "std cm", "max cm", "success"
    ))?;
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
    out.line(line("overall", overall))?;
    for (c, s) in ReachClass::ALL.iter().zip(by_class.iter()) {
        out.line(line(c.name(), s))?;
    }
    out.line("")?;
    out.line(format_args!(
        "Reach class by the target's horizontal reach sqrt(x^2 + y^2): vertical <= {:.2} cm < moderate <= {:.2} cm < extended.",
        classes.vertical_max_cm, classes.moderate_max_cm
    ))?;
    Ok(())
}
