//! Hostile-input campaign over the CLI's readers: `solve --csv`, `stats` and `--arm FILE`, fed
//! valid inputs with one row (or one spot of the file) damaged, and pure noise. A refused input
//! never panics and never costs a good row: with one row of a valid CSV damaged, every other row's
//! result is identical to the undamaged file's, byte for byte, and the damaged row is answered
//! with a reason (or, if still valid, solved); a stray quote among the damage, which the `csv`
//! crate would let run on over every later line, still costs only its own line. No output ever holds a NaN, an infinity or a JSON
//! null where a number belongs, and an accepted arm file always describes an arm that validates.
//!
//! Deterministic (fixed seeds), so CI sees the same cases every run. The counts are printed:
//!
//! ```text
//! cargo test -p ik-core --features cli --bin reachlab campaign -- --nocapture
//! REACHLAB_CAMPAIGN_CASES=100000 cargo test -p ik-core --release --features cli --bin reachlab campaign -- --nocapture
//! ```

use std::cell::Cell;
use std::collections::BTreeMap;

use campaign::Campaign;
use ik_core::metrics::ReachClasses;
use ik_core::{Arm, PitchPolicy, Solver};
use proptest::prelude::*;
use proptest::test_runner::TestRunner;
use serde_json::Value;

use crate::csv::Table;
use crate::solve_csv::{self, Row};
use crate::stats::{self, Report};

/// This campaign's size (`REACHLAB_CAMPAIGN_CASES`, default 1 000).
const CAMPAIGN: Campaign = Campaign {
    variable: "REACHLAB_CAMPAIGN_CASES",
    default_cases: 1_000,
};

fn runner(seed: u8) -> TestRunner {
    CAMPAIGN.runner(seed)
}

fn bump(c: &Cell<u64>) {
    c.set(c.get() + 1);
}

/// Longest message any refusal may print (characters): a sentence, never the input echoed whole.
const MAX_MESSAGE: usize = 600;

// ---------------------------------------------------------------------------------------------
// Damage to one line (never a line break: the other rows keep their line numbers).

/// Field contents a careless user, a spreadsheet or a noisy line produces.
const JUNK: &[&str] = &[
    "NaN",
    "nan",
    "-NaN",
    "inf",
    "-inf",
    "Infinity",
    "1e30",
    "-1e30",
    "1e40",
    "-1e400",
    "2e19",
    "10000",
    "-10000",
    "10000.01",
    "1e-45",
    "-0",
    "",
    " ",
    "\"",
    "\"\"",
    "\"1,2\"",
    "\"10\"",
    "abc",
    "0x10",
    "1_0",
    "1,5",
    "١٢",
    "\u{feff}5",
    "5\u{0}",
    "\t7\t",
    "--5",
    "1e",
    ".",
    "-",
    "+3",
    "auto",
    "AUTO",
    "\r",
];

#[derive(Clone, Debug)]
enum Damage {
    /// Replace field `k` (modulo the field count) with junk.
    Field(usize, &'static str),
    /// Replace field `k` with a long run of digits.
    LongField(usize, usize),
    /// Insert characters at a position (modulo the length).
    Insert(usize, String),
    /// Delete `count` characters from a position.
    Delete(usize, usize),
    /// Keep only this many characters.
    Truncate(usize),
    /// Replace the whole line.
    Replace(String),
}

/// Characters for inserted or replaced text: digits and separators most of all.
fn noise_text(max: usize) -> impl Strategy<Value = String> {
    proptest::collection::vec(
        prop_oneof![
            6 => proptest::char::range('0', '9'),
            2 => Just(','),
            1 => Just('.'),
            1 => Just('-'),
            1 => Just('e'),
            1 => Just('"'),
            1 => Just(' '),
            1 => Just('\r'),
            1 => Just('\u{feff}'),
            2 => any::<char>().prop_filter("no line break", |c| *c != '\n'),
        ],
        0..max,
    )
    .prop_map(|v| v.into_iter().collect())
}

fn damage() -> impl Strategy<Value = Damage> {
    prop_oneof![
        6 => (any::<usize>(), proptest::sample::select(JUNK)).prop_map(|(k, j)| Damage::Field(k, j)),
        1 => (any::<usize>(), 20usize..5_000).prop_map(|(k, n)| Damage::LongField(k, n)),
        2 => (any::<usize>(), noise_text(6)).prop_map(|(at, t)| Damage::Insert(at, t)),
        2 => (any::<usize>(), 1usize..6).prop_map(|(at, n)| Damage::Delete(at, n)),
        1 => any::<usize>().prop_map(Damage::Truncate),
        1 => noise_text(30).prop_map(Damage::Replace),
    ]
}

fn apply(line: &str, d: &Damage) -> String {
    let chars: Vec<char> = line.chars().collect();
    let n = chars.len().max(1);
    let out = match d {
        Damage::Field(k, junk) => replace_field(line, *k, junk),
        Damage::LongField(k, len) => replace_field(line, *k, &"7".repeat(*len)),
        Damage::Insert(at, text) => {
            let at = at % (chars.len() + 1);
            let mut s: String = chars[..at].iter().collect();
            s.push_str(text);
            s.extend(&chars[at..]);
            s
        }
        Damage::Delete(at, count) => {
            let at = at % n;
            let end = (at + count).min(chars.len());
            chars[..at.min(chars.len())]
                .iter()
                .chain(&chars[end..])
                .collect()
        }
        Damage::Truncate(k) => chars[..k % n].iter().collect(),
        Damage::Replace(text) => text.clone(),
    };
    out.replace('\n', " ")
}

fn replace_field(line: &str, k: usize, with: &str) -> String {
    let mut fields: Vec<&str> = line.split(',').collect();
    let k = k % fields.len();
    fields[k] = with;
    fields.join(",")
}

/// A whole-file variation that must change nothing: CRLF line ends, a byte-order mark, blank
/// lines at the end.
#[derive(Clone, Copy, Debug)]
struct Dress {
    crlf: bool,
    bom: bool,
    trailing_blank: bool,
}

fn dress() -> impl Strategy<Value = Dress> {
    (any::<bool>(), any::<bool>(), any::<bool>()).prop_map(|(crlf, bom, trailing_blank)| Dress {
        crlf,
        bom,
        trailing_blank,
    })
}

fn assemble(lines: &[String], d: Dress) -> String {
    let end = if d.crlf { "\r\n" } else { "\n" };
    let mut s = String::new();
    if d.bom {
        s.push('\u{feff}');
    }
    for l in lines {
        s.push_str(l);
        s.push_str(end);
    }
    if d.trailing_blank {
        s.push_str(end);
        s.push_str("  ");
        s.push_str(end);
    }
    s
}

/// A number as a CSV cell, in one of the ways people write them.
fn cell(range: std::ops::Range<f32>) -> impl Strategy<Value = String> {
    (range, 0usize..4).prop_map(|(v, style)| match style {
        0 => format!("{v}"),
        1 => format!("{v:.2}"),
        2 => format!(" {v:.1} "),
        _ => format!("{}", v.round()),
    })
}

/// An output row is one line of 16 fields; its numeric fields are empty or finite numbers; a
/// message is a sentence.
fn check_csv_row(row: &str) -> Result<(), TestCaseError> {
    prop_assert!(
        row.ends_with('\n') && row.matches('\n').count() == 1,
        "one line per row: {:?}",
        row
    );
    let fields = split_output(row);
    prop_assert_eq!(fields.len(), 16, "{}", row);
    for f in &fields[..14] {
        if !f.is_empty() {
            let v: f64 = f
                .parse()
                .map_err(|_| TestCaseError::fail(format!("not a number {f:?} in {row}")))?;
            prop_assert!(v.is_finite(), "{}", row);
        }
    }
    prop_assert!(
        fields[15].chars().count() <= MAX_MESSAGE,
        "{} chars",
        fields[15].len()
    );
    Ok(())
}

/// The fields of one output line, read back with the `csv` crate.
fn split_output(line: &str) -> Vec<String> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(line.as_bytes());
    let mut record = csv::StringRecord::new();
    match reader.read_record(&mut record) {
        Ok(true) => record.iter().map(str::to_owned).collect(),
        _ => Vec::new(),
    }
}

/// No JSON null (which is how serde_json writes a NaN or an infinity) anywhere in `v`, except, with
/// `top_level_absent`, as a whole top-level field: a row's solved fields when it was refused, its
/// error when it was solved.
fn no_bad_numbers(v: &Value, path: &str, top_level_absent: bool) -> Result<(), TestCaseError> {
    match v {
        Value::Null => prop_assert!(false, "null at {}", path),
        Value::Number(n) => prop_assert!(n.as_f64().is_some_and(f64::is_finite), "{}", path),
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                no_bad_numbers(x, &format!("{path}[{i}]"), false)?;
            }
        }
        Value::Object(o) => {
            for (k, x) in o {
                if !(top_level_absent && x.is_null()) {
                    no_bad_numbers(x, &format!("{path}.{k}"), false)?;
                }
            }
        }
        _ => {}
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// solve --csv

/// The outcome of every data line, as the CSV output prints it, by line number (each line
/// answered at most once, in order).
fn solve_all(solver: &Solver, text: &[u8]) -> Result<BTreeMap<usize, (String, Row)>, String> {
    let table = Table::from_bytes(text, "campaign.csv");
    let mut batch = solve_csv::Batch::new(table, PitchPolicy::auto()).map_err(|f| f.message)?;
    let mut out = BTreeMap::new();
    while let Some((no, row)) = batch.next(solver).map_err(|f| f.message)? {
        assert!(
            out.last_key_value().is_none_or(|(last, _)| *last < no),
            "line {no} answered out of order"
        );
        out.insert(no, (solve_csv::csv_row(&row), row));
    }
    Ok(out)
}

fn target_line() -> impl Strategy<Value = String> {
    let pitch = prop_oneof![
        2 => Just(String::new()),
        1 => Just("auto".to_owned()),
        2 => cell(-180.0..180.0),
    ];
    (cell(-30.0..30.0), cell(-30.0..30.0), cell(0.0..45.0), pitch)
        .prop_map(|(x, y, z, p)| format!("{x},{y},{z},{p}"))
}

#[derive(Default)]
struct SolveCounts {
    cases: Cell<u64>,
    rows: Cell<u64>,
    solved: Cell<u64>,
    unreachable: Cell<u64>,
    damaged_refused: Cell<u64>,
    /// Refused as a stray quote: the row ran over several lines and was no valid row.
    damaged_stray_quote: Cell<u64>,
    damaged_still_valid: Cell<u64>,
    damaged_blank: Cell<u64>,
    others_identical: Cell<u64>,
}

/// A refusal of a row that a stray quote ran on over later lines.
fn is_stray_quote(message: &str) -> bool {
    message.contains("the quote was taken as a stray one")
}

#[test]
fn solve_csv_damaged_row_costs_no_other_row() {
    let arm = Arm::paper();
    let solver = Solver::new(&arm);
    let c = SolveCounts::default();
    let strategy = (
        proptest::collection::vec(target_line(), 2..12),
        any::<usize>(),
        damage(),
        dress(),
    );
    runner(11)
        .run(&strategy, |(rows, which, d, dr)| {
            bump(&c.cases);
            let mut lines = vec!["x,y,z,pitch".to_owned()];
            lines.extend(rows.iter().cloned());
            let clean = solve_all(&solver, assemble(&lines, dress_plain()).as_bytes())
                .expect("the clean file has a good header");
            let k = 1 + which % rows.len();
            let damaged_line = apply(&lines[k], &d);
            lines[k] = damaged_line.clone();
            let got = solve_all(&solver, assemble(&lines, dr).as_bytes())
                .expect("the header was not damaged");
            let no = k + 1;
            for (line, (text, row)) in &got {
                check_csv_row(text)?;
                let json = serde_json::to_value(solve_csv::json_row(*line, row.clone()))
                    .expect("a row serialises");
                no_bad_numbers(&json, "row", true)?;
                bump(&c.rows);
                match row {
                    Row::Solved(..) => bump(&c.solved),
                    Row::Unreachable(..) => bump(&c.unreachable),
                    Row::Malformed(m) => {
                        prop_assert!(m.starts_with(&format!("line {line}: ")), "{}", m);
                        prop_assert_eq!(*line, no, "only the damaged line is malformed");
                    }
                }
                if *line != no {
                    prop_assert_eq!(
                        text,
                        &clean[line].0,
                        "line {} changed by damage to line {}",
                        line,
                        no
                    );
                }
            }
            // Every line but the damaged one is there; the damaged one too unless now blank.
            let want: Vec<usize> = clean
                .keys()
                .copied()
                .filter(|&l| l != no || !damaged_line.trim().is_empty())
                .collect();
            prop_assert_eq!(got.keys().copied().collect::<Vec<_>>(), want);
            bump(&c.others_identical);
            match got.get(&no) {
                None => bump(&c.damaged_blank),
                Some((_, Row::Malformed(m))) => {
                    bump(&c.damaged_refused);
                    if is_stray_quote(m) {
                        bump(&c.damaged_stray_quote);
                    }
                }
                Some(_) => bump(&c.damaged_still_valid),
            }
            Ok(())
        })
        .unwrap();
    println!(
        "campaign solve --csv: {} files, {} rows answered ({} solved, {} unreachable with a \
         reason), damaged row: {} refused with its line ({} of them a stray quote that ran on), {} \
         still valid (solved or unreachable), {} blank; every other row identical in {} files",
        c.cases.get(),
        c.rows.get(),
        c.solved.get(),
        c.unreachable.get(),
        c.damaged_refused.get(),
        c.damaged_stray_quote.get(),
        c.damaged_still_valid.get(),
        c.damaged_blank.get(),
        c.others_identical.get(),
    );
    assert_eq!(c.others_identical.get(), c.cases.get());
    assert!(c.damaged_refused.get() > c.cases.get() / 3);
    assert!(c.solved.get() > 0 && c.unreachable.get() > 0);
    assert!(c.damaged_stray_quote.get() > 0, "stray quotes were tried");
}

fn dress_plain() -> Dress {
    Dress {
        crlf: false,
        bom: false,
        trailing_blank: false,
    }
}

// ---------------------------------------------------------------------------------------------
// stats

const STATS_HEADER: &str =
    "no,target_x_cm,target_y_cm,target_z_cm,actual_x_cm,actual_y_cm,actual_z_cm";

fn measured_line() -> impl Strategy<Value = String> {
    (0u32..100, proptest::collection::vec(cell(-50.0..50.0), 6))
        .prop_map(|(no, v)| format!("{no},{}", v.join(",")))
}

fn report(text: &[u8]) -> Result<Report, String> {
    let table = Table::from_bytes(text, "campaign.csv");
    stats::compute(table, ReachClasses::default(), 1.0).map_err(|f| f.message)
}

/// The report's outputs hold no NaN, infinity or null, and its summaries are those of its rows.
fn check_report(r: &Report) -> Result<(), TestCaseError> {
    let text = stats::text_report(r);
    for bad in ["NaN", "inf", "null"] {
        prop_assert!(!text.contains(bad), "{} in\n{}", bad, text);
    }
    let json = serde_json::to_value(stats::to_json(r)).expect("the report serialises");
    no_bad_numbers(&json, "stats", false)?;
    for key in ["mean_cm", "std_cm", "max_cm", "success_rate"] {
        prop_assert!(
            json["overall"][key].is_number(),
            "{}: {}",
            key,
            json["overall"]
        );
    }
    // The summary against a plain two-pass computation over the rows.
    let e: Vec<f64> = r.rows.iter().map(|m| m.error).collect();
    let n = e.len();
    prop_assert_eq!(r.overall.n, n);
    if n > 0 {
        let mean = e.iter().sum::<f64>() / n as f64;
        let max = e.iter().copied().fold(0.0, f64::max);
        prop_assert!((r.overall.mean_cm - mean).abs() <= 1e-9 * (1.0 + mean));
        prop_assert_eq!(r.overall.max_cm, max);
        if n > 1 {
            let var = e.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
            prop_assert!((r.overall.std_cm - var.sqrt()).abs() <= 1e-9 * (1.0 + var.sqrt()));
        }
    }
    let per_class: usize = r.by_class.iter().map(|s| s.n).sum();
    prop_assert_eq!(per_class, n);
    for s in &r.skipped {
        prop_assert!(
            s.error.starts_with(&format!("line {}: ", s.line)),
            "{}",
            s.error
        );
        prop_assert!(s.error.chars().count() <= MAX_MESSAGE);
    }
    Ok(())
}

#[derive(Default)]
struct StatsCounts {
    cases: Cell<u64>,
    rows: Cell<u64>,
    damaged_refused: Cell<u64>,
    damaged_stray_quote: Cell<u64>,
    damaged_still_valid: Cell<u64>,
    damaged_blank: Cell<u64>,
    others_identical: Cell<u64>,
}

#[test]
fn stats_damaged_row_costs_no_other_row_and_no_summary() {
    let c = StatsCounts::default();
    let strategy = (
        proptest::collection::vec(measured_line(), 2..12),
        any::<usize>(),
        damage(),
        dress(),
    );
    runner(12)
        .run(&strategy, |(rows, which, d, dr)| {
            bump(&c.cases);
            let mut lines = vec![STATS_HEADER.to_owned()];
            lines.extend(rows.iter().cloned());
            let clean = report(assemble(&lines, dress_plain()).as_bytes()).expect("good header");
            prop_assert!(clean.skipped.is_empty());
            check_report(&clean)?;
            let k = 1 + which % rows.len();
            let damaged_line = apply(&lines[k], &d);
            lines[k] = damaged_line.clone();
            let got = report(assemble(&lines, dr).as_bytes()).expect("header untouched");
            check_report(&got)?;
            let no = k + 1;
            let before: Vec<_> = clean.rows.iter().filter(|m| m.line != no).collect();
            let after: Vec<_> = got.rows.iter().filter(|m| m.line != no).collect();
            prop_assert_eq!(before, after, "a row other than line {} changed", no);
            bump(&c.others_identical);
            c.rows.set(c.rows.get() + got.rows.len() as u64);
            let kept = got.rows.iter().any(|m| m.line == no);
            let skipped: Vec<_> = got.skipped.iter().map(|s| s.line).collect();
            if damaged_line.trim().is_empty() {
                prop_assert!(!kept && skipped.is_empty());
                bump(&c.damaged_blank);
            } else if kept {
                prop_assert!(skipped.is_empty());
                bump(&c.damaged_still_valid);
            } else {
                prop_assert_eq!(skipped, vec![no]);
                bump(&c.damaged_refused);
                if is_stray_quote(&got.skipped[0].error) {
                    bump(&c.damaged_stray_quote);
                }
            }
            Ok(())
        })
        .unwrap();
    println!(
        "campaign stats: {} files, {} rows summarised, damaged row: {} refused with its line ({} \
         of them a stray quote that ran on), {} still valid, {} blank; every other row identical \
         and every summary finite in {} files",
        c.cases.get(),
        c.rows.get(),
        c.damaged_refused.get(),
        c.damaged_stray_quote.get(),
        c.damaged_still_valid.get(),
        c.damaged_blank.get(),
        c.others_identical.get(),
    );
    assert_eq!(c.others_identical.get(), c.cases.get());
    assert!(c.damaged_refused.get() > c.cases.get() / 3);
    assert!(c.damaged_stray_quote.get() > 0, "stray quotes were tried");
}

// ---------------------------------------------------------------------------------------------
// Noise through both CSV readers

#[test]
fn csv_noise_never_panics_or_prints_a_bad_number() {
    let arm = Arm::paper();
    let solver = Solver::new(&arm);
    let files = Cell::new(0u64);
    let refused_headers = Cell::new(0u64);
    let not_utf8 = Cell::new(0u64);
    let rows = Cell::new(0u64);
    // Text biased toward CSV: digits, separators, line ends, quotes; a tenth of the files raw
    // bytes (mostly not UTF-8). A valid header first three times in four, so the rows get read.
    let ch = prop_oneof![
        8 => proptest::char::range('0', '9'),
        3 => Just(','),
        2 => Just('\n'),
        1 => Just('\r'),
        1 => Just('.'),
        1 => Just('-'),
        1 => Just('e'),
        1 => Just('"'),
        1 => Just(' '),
        1 => Just('\u{feff}'),
        2 => any::<char>(),
    ];
    let body = prop_oneof![
        9 => proptest::collection::vec(ch, 0..400)
            .prop_map(|v| v.into_iter().collect::<String>().into_bytes()),
        1 => proptest::collection::vec(any::<u8>(), 0..400),
    ];
    let header = prop_oneof![
        Just(String::new()),
        Just("x,y,z,pitch\n".to_owned()),
        Just("x,y,z,pitch\n".to_owned()),
        Just(format!("{STATS_HEADER}\n")),
        Just("\u{feff}x,y,z\r\n".to_owned()),
    ];
    let strategy = (header, body);
    runner(13)
        .run(&strategy, |(head, body)| {
            bump(&files);
            let mut bytes = head.into_bytes();
            bytes.extend(body);
            // Not UTF-8 is no reason to refuse a file: only the rows with such bytes are refused.
            if std::str::from_utf8(&bytes).is_err() {
                bump(&not_utf8);
            }
            let text = bytes.as_slice();
            match solve_all(&solver, text) {
                Ok(out) => {
                    for (text, _) in out.values() {
                        check_csv_row(text)?;
                        bump(&rows);
                    }
                }
                Err(m) => {
                    prop_assert!(m.starts_with("line ") || m.contains("empty"), "{}", m);
                    prop_assert!(m.chars().count() <= MAX_MESSAGE);
                    bump(&refused_headers);
                }
            }
            match report(text) {
                Ok(r) => {
                    check_report(&r)?;
                    rows.set(rows.get() + r.rows.len() as u64 + r.skipped.len() as u64);
                }
                Err(m) => {
                    prop_assert!(m.chars().count() <= MAX_MESSAGE);
                    bump(&refused_headers);
                }
            }
            Ok(())
        })
        .unwrap();
    println!(
        "campaign CSV noise: {} files ({} not UTF-8), {} header refusals over both readers, {} \
         rows answered, none with a bad number",
        files.get(),
        not_utf8.get(),
        refused_headers.get(),
        rows.get(),
    );
    assert!(rows.get() > 0);
}

// ---------------------------------------------------------------------------------------------
// Arm files

/// Values to drop into an arm file in place of a number.
const ARM_JUNK: &[&str] = &[
    "3e38", "-3e38", "1e39", "1e-25", "1e-45", "0", "-0", "-1", "0.09", "0.1", "500", "500.01",
    "327", "327.1", "-327.5", "360", "1e400", "NaN", "null", "true", "\"12\"", "[]", "{}", "65.6",
    "20001", "-40000", "12e", "1.", ".5", "+5", "0x10", "",
];

#[derive(Clone, Debug)]
enum ArmDamage {
    /// Replace the `k`-th number of the file with junk.
    Number(usize, &'static str),
    /// Flip a bit of a byte.
    Flip(usize, u8),
    /// Delete bytes.
    Delete(usize, usize),
    /// Insert bytes.
    Insert(usize, Vec<u8>),
    /// Cut the file short.
    Truncate(usize),
    /// Add a key, known (a duplicate) or not.
    Key(&'static str),
    /// Only a byte-order mark, CRLF line ends and trailing spaces: must load unchanged.
    Dress { bom: bool, crlf: bool },
}

fn arm_damage() -> impl Strategy<Value = ArmDamage> {
    prop_oneof![
        6 => (any::<usize>(), proptest::sample::select(ARM_JUNK)).prop_map(|(k, j)| ArmDamage::Number(k, j)),
        2 => (any::<usize>(), 0u8..8).prop_map(|(at, bit)| ArmDamage::Flip(at, bit)),
        1 => (any::<usize>(), 1usize..20).prop_map(|(at, n)| ArmDamage::Delete(at, n)),
        1 => (any::<usize>(), proptest::collection::vec(any::<u8>(), 1..8)).prop_map(|(at, b)| ArmDamage::Insert(at, b)),
        1 => any::<usize>().prop_map(ArmDamage::Truncate),
        1 => proptest::sample::select(&["l1_cm", "base", "name", "l1_cm_", ""][..]).prop_map(ArmDamage::Key),
        2 => (any::<bool>(), any::<bool>()).prop_map(|(bom, crlf)| ArmDamage::Dress { bom, crlf }),
    ]
}

/// Byte spans of the numbers (the values after a `:`) in a pretty-printed JSON text.
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let after_colon = i >= 2 && &b[i - 2..i] == b": ";
        if after_colon && (b[i] == b'-' || b[i].is_ascii_digit()) {
            let start = i;
            while i < b.len() && (b[i].is_ascii_digit() || b"-+.eE".contains(&b[i])) {
                i += 1;
            }
            spans.push((start, i));
        } else {
            i += 1;
        }
    }
    spans
}

fn apply_arm(good: &str, d: &ArmDamage) -> Vec<u8> {
    let mut bytes = good.as_bytes().to_vec();
    let n = bytes.len();
    match d {
        ArmDamage::Number(k, junk) => {
            let spans = number_spans(good);
            let (a, b) = spans[k % spans.len()];
            bytes.splice(a..b, junk.bytes());
        }
        ArmDamage::Flip(at, bit) => bytes[at % n] ^= 1 << bit,
        ArmDamage::Delete(at, count) => {
            let at = at % n;
            bytes.drain(at..(at + count).min(n));
        }
        ArmDamage::Insert(at, ins) => {
            let at = at % (n + 1);
            bytes.splice(at..at, ins.iter().copied());
        }
        ArmDamage::Truncate(k) => bytes.truncate(k % n),
        ArmDamage::Key(key) => {
            let s = good.replacen('{', &format!("{{\n  \"{key}\": 12.0,"), 1);
            bytes = s.into_bytes();
        }
        ArmDamage::Dress { bom, crlf } => {
            let mut s = String::new();
            if *bom {
                s.push('\u{feff}');
            }
            s.push_str(&if *crlf {
                good.replace('\n', "\r\n")
            } else {
                good.to_owned()
            });
            s.push_str("  \n");
            bytes = s.into_bytes();
        }
    }
    bytes
}

/// An accepted arm is a working one: it validates, round-trips through its file, and solves.
fn check_accepted(arm: &Arm) -> Result<(), TestCaseError> {
    prop_assert_eq!(arm.validate(), Ok(()));
    for l in [arm.l1, arm.l2, arm.l3] {
        prop_assert!((0.1..=500.0).contains(&l), "{:?}", arm);
    }
    prop_assert!((0.0..=500.0).contains(&arm.base_height), "{:?}", arm);
    let json = serde_json::to_string(arm).expect("an arm serialises");
    let back = crate::arm::parse(json.into_bytes(), "round-trip").expect("its own file loads");
    // Lengths and servo numbers are stored as given; angles go through degrees and back, which
    // may move them by an ulp.
    prop_assert_eq!(
        (
            back.base_height,
            back.l1,
            back.l2,
            back.l3,
            back.calibration
        ),
        (arm.base_height, arm.l1, arm.l2, arm.l3, arm.calibration)
    );
    let angles = |a: &Arm| {
        let mut v: Vec<f32> = a.limits.iter().flat_map(|l| [l.min, l.max]).collect();
        v.extend(a.home.joints.to_array());
        v.extend([a.home.wrist_roll, a.home.gripper]);
        v
    };
    for (b, a) in angles(&back).iter().zip(angles(arm)) {
        prop_assert!((b - a).abs() <= 1e-6 * (1.0 + a.abs()), "{} vs {}", b, a);
    }
    let solver = Solver::new(arm);
    let reach = arm.max_reach();
    for (x, z) in [(0.5, 0.5), (0.3, 0.9), (-0.2, 0.1), (2.0, 0.0)] {
        let t = ik_core::Target::new(x * reach, 0.1 * reach, arm.base_height + z * reach);
        if let Ok(s) = solver.solve_near(t, &arm.home.joints) {
            prop_assert!(s.joints.is_finite());
            for v in arm.tip(&s.joints) {
                prop_assert!(v.is_finite());
            }
        }
    }
    Ok(())
}

#[test]
fn arm_file_damage_is_refused_with_a_reason_or_loads_a_working_arm() {
    let paper = Arm::paper();
    let good = serde_json::to_string_pretty(&paper).unwrap();
    let cases = Cell::new(0u64);
    let accepted_unchanged = Cell::new(0u64);
    let accepted_changed = Cell::new(0u64);
    let refused_syntax = Cell::new(0u64);
    let refused_arm = Cell::new(0u64);
    let refused_utf8 = Cell::new(0u64);
    let refused_version = Cell::new(0u64);
    runner(14)
        .run(&arm_damage(), |d| {
            bump(&cases);
            let bytes = apply_arm(&good, &d);
            match crate::arm::parse(bytes, "campaign-arm.json") {
                Ok(arm) => {
                    check_accepted(&arm)?;
                    if arm == paper {
                        bump(&accepted_unchanged);
                    } else {
                        bump(&accepted_changed);
                    }
                }
                Err(f) => {
                    prop_assert!(
                        !matches!(d, ArmDamage::Dress { .. }),
                        "a BOM or CRLF refused: {}",
                        f.message
                    );
                    prop_assert_eq!(f.code, "bad_arm_file");
                    prop_assert_eq!(f.exit, crate::output::EXIT_FAILED);
                    prop_assert!(f.message.contains("campaign-arm.json"), "{}", f.message);
                    prop_assert!(!f.message.contains('\n'), "one line: {}", f.message);
                    prop_assert!(f.message.chars().count() <= MAX_MESSAGE, "{}", f.message);
                    if f.extra.contains_key("line") {
                        prop_assert!(f.message.contains(" at line "), "{}", f.message);
                        bump(&refused_syntax);
                    } else if f.message.contains("cannot work") {
                        bump(&refused_arm);
                    } else if f.extra.contains_key("file_version") {
                        // The version's number damaged into a newer one.
                        prop_assert!(f.message.contains("update reachlab"), "{}", f.message);
                        bump(&refused_version);
                    } else if f.message.contains("is not UTF-8 text") {
                        bump(&refused_utf8);
                    } else {
                        prop_assert!(false, "refused for no known reason: {}", f.message);
                    }
                }
            }
            Ok(())
        })
        .unwrap();
    // Pure noise, and noise with a JSON object's outline.
    let noise_files = Cell::new(0u64);
    let noise_accepted = Cell::new(0u64);
    let noise = prop_oneof![
        proptest::collection::vec(any::<u8>(), 0..300),
        "[{}\\[\\]:,\"0-9a-z_. \n-]{0,300}".prop_map(String::into_bytes),
    ];
    runner(15)
        .run(&noise, |bytes| {
            bump(&noise_files);
            match crate::arm::parse(bytes, "noise-arm.json") {
                Ok(arm) => {
                    bump(&noise_accepted);
                    check_accepted(&arm)?;
                }
                Err(f) => {
                    prop_assert!(f.message.contains("noise-arm.json"));
                    prop_assert!(f.message.chars().count() <= MAX_MESSAGE);
                }
            }
            Ok(())
        })
        .unwrap();
    println!(
        "campaign arm files: {} damaged files: {} loaded unchanged (BOM, CRLF, a harmless flip), \
         {} loaded as another working arm, {} refused with line and column, {} refused by \
         Arm::validate with its reason, {} refused as not UTF-8 text, {} refused as a newer \
         format version; {} noise files, {} accepted",
        cases.get(),
        accepted_unchanged.get(),
        accepted_changed.get(),
        refused_syntax.get(),
        refused_arm.get(),
        refused_utf8.get(),
        refused_version.get(),
        noise_files.get(),
        noise_accepted.get(),
    );
    assert!(refused_syntax.get() > 0 && refused_arm.get() > 0 && accepted_unchanged.get() > 0);
}
