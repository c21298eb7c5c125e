//! The experiment as a CSV file: the paper's Table I format, read and written with the `csv`
//! crate, from and to text (the page has no filesystem; the CLI reads the file itself).
//!
//! # Versions
//!
//! Like the arm file, the experiment file says which version of the format it is in, so that a
//! file kept today still loads when the format grows and a file from a newer reachlab is refused
//! with a sentence rather than misread:
//!
//! | version | the format |
//! |---|---|
//! | 0 | the paper's Table I: a header (`no,target_x_cm,…,actual_z_cm`, optionally `j1_deg…j4_deg`), then the rows |
//! | 1 | a first line `# reachlab experiment, version 1`, then the same as version 0 |
//!
//! [`read()`] reads every version up to [`EXPERIMENT_VERSION`] and refuses a newer one with
//! [`FileError::NewerVersion`]. [`write()`] writes an experiment in the version it has
//! ([`Experiment::version`]): a file read in version 0 — the paper's own format, and the shipped
//! `tests/data/table1-target-vs-actual.csv` — is written back as version 0, byte for byte; a new
//! experiment is written in the current version.
//!
//! # Reading
//!
//! Columns by name, in any order ([`Columns`]). A UTF-8 byte-order mark, CRLF line ends, blank
//! lines and quoted fields are fine. A bad row is reported as a [`RowError`] with its line (the
//! line it starts on) and, where one field is to blame, its column; every other row still loads.
//! A quote never closed takes in the lines after it; when the row it makes is no valid row, the
//! quote is taken as a stray one, the row's first line reported and the next line read as a row
//! of its own (the CLI's reader does the same), so a stray quote costs one row, not the rest of
//! the file. Only a missing or bad header, or a newer version, fails the whole file.
//!
//! # Writing
//!
//! The paper's seven columns in its order, then `j1_deg…j4_deg` when some row has joints; LF line
//! ends; numbers as Rust writes an `f32` (`{}`): the shortest text that reads back as the same
//! number, never with an exponent. So export → import → export gives the same bytes for any
//! experiment. An imported file is written back the same only when it was already in that form:
//! `30.0` comes back as `30`, columns in the paper's order, CRLF as LF, without a byte-order mark,
//! blank lines, quotes or the rows that were refused.

use core::fmt;
use std::format;
use std::string::{String, ToString};
use std::vec::Vec;

use super::data::{Column, Columns, Experiment, HeaderError, Measurement, RowProblem};

/// The experiment file format's version this build writes for a new experiment, and the newest
/// it reads (see the module's table).
pub const EXPERIMENT_VERSION: u32 = 1;

/// The version line's words before the version.
const VERSION_LINE: &str = "# reachlab experiment";

/// A file read: the experiment from its good rows, the line each came from, and the rows refused.
#[derive(Clone, Debug, PartialEq)]
pub struct Import {
    /// The good rows, in file order, and the file's version.
    pub experiment: Experiment,
    /// The 1-based line each row of `experiment` starts on.
    pub lines: Vec<usize>,
    /// The rows refused, in file order.
    pub rejected: Vec<RowError>,
}

/// A row refused: its line and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RowError {
    /// The 1-based line the row starts on.
    pub line: usize,
    /// What is wrong with it.
    pub problem: RowProblem,
}

impl RowError {
    /// The 1-based column the problem is in, when one field is to blame.
    #[must_use]
    pub fn column(&self) -> Option<usize> {
        self.problem.column()
    }
}

impl fmt::Display for RowError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}: {}", self.line, self.problem)
    }
}

impl core::error::Error for RowError {}

/// Why a whole file cannot be read.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum FileError {
    /// No header: the text is empty or blank.
    NoHeader,
    /// A first line starting with `#` that is not the version line.
    BadVersionLine {
        /// Its line.
        line: usize,
    },
    /// A version newer than [`EXPERIMENT_VERSION`].
    NewerVersion {
        /// The version the file says it is.
        found: u32,
    },
    /// The header is not the table's.
    Header {
        /// Its line.
        line: usize,
        /// What is wrong.
        error: HeaderError,
    },
}

impl fmt::Display for FileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NoHeader => write!(
                f,
                "the file is empty; its first line must be the header {}",
                paper_header()
            ),
            Self::BadVersionLine { line } => write!(
                f,
                "line {line}: a first line starting with # must be `{VERSION_LINE}, version N`; \
                 remove it, or write it so"
            ),
            Self::NewerVersion { found } => write!(
                f,
                "this experiment file is version {found}; this reachlab reads up to version \
                 {EXPERIMENT_VERSION}: update reachlab to read it"
            ),
            Self::Header { line, error } => write!(f, "line {line} (header): {error}"),
        }
    }
}

impl core::error::Error for FileError {}

fn paper_header() -> String {
    Column::PAPER.map(Column::name).join(",")
}

/// The version a first line gives: `None` when it is no version line (does not start with `#`),
/// else the version or why not. The line as read, or (the CLI's reader splits a line into fields)
/// its fields joined with `, `.
///
/// # Errors
/// [`FileError::BadVersionLine`] (at `line`) for a `#` line of another form, and
/// [`FileError::NewerVersion`] for a version above [`EXPERIMENT_VERSION`].
pub fn version_line(text: &str, line: usize) -> Option<Result<u32, FileError>> {
    let text = text.trim();
    if !text.starts_with('#') {
        return None;
    }
    let version = text
        .strip_prefix(VERSION_LINE)
        .and_then(|rest| rest.trim_start().strip_prefix(','))
        .and_then(|rest| rest.trim_start().strip_prefix("version"))
        .and_then(|n| n.trim().parse::<u32>().ok());
    Some(match version {
        None => Err(FileError::BadVersionLine { line }),
        Some(found) if found > EXPERIMENT_VERSION => Err(FileError::NewerVersion { found }),
        Some(v) => Ok(v),
    })
}

/// Reads an experiment from CSV text (see the module's documentation).
///
/// # Errors
/// [`FileError`] when there is no header, the header is not the table's, or the file is of a
/// newer or unknown version; a bad row is no error of the file but one of [`Import::rejected`].
pub fn read(text: &str) -> Result<Import, FileError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = LineCount::new(text);
    let mut records = Records::new(text, 0);

    let Some((mut at, first)) = records.next_record(&mut lines) else {
        return Err(FileError::NoHeader);
    };
    let joined = first.iter().collect::<Vec<_>>().join(", ");
    let mut version = 0;
    let mut header = first;
    if let Some(v) = version_line(&joined, at) {
        version = v?;
        let Some((line, h)) = records.next_record(&mut lines) else {
            return Err(FileError::NoHeader);
        };
        (at, header) = (line, h);
    }
    let names: Vec<&str> = header.iter().collect();
    let columns =
        Columns::from_header(&names).map_err(|error| FileError::Header { line: at, error })?;

    let mut import = Import {
        experiment: Experiment {
            version,
            rows: Vec::new(),
        },
        lines: Vec::new(),
        rejected: Vec::new(),
    };
    while let Some((line, record)) = records.next_record(&mut lines) {
        let fields: Vec<&str> = record.iter().collect();
        match columns.parse(&fields) {
            Ok(m) => {
                import.experiment.rows.push(m);
                import.lines.push(line);
            }
            Err(problem) => {
                let problem = match records.ran_on(line) {
                    Some(last) => RowProblem::StrayQuote {
                        lines: (line, last),
                        problem: std::boxed::Box::new(problem),
                    },
                    None => problem,
                };
                import.rejected.push(RowError { line, problem });
            }
        }
    }
    Ok(import)
}

/// Counts the lines up to a byte offset, moving forward only.
struct LineCount<'t> {
    text: &'t [u8],
    at: usize,
    line: usize,
}

impl<'t> LineCount<'t> {
    fn new(text: &'t str) -> Self {
        Self {
            text: text.as_bytes(),
            at: 0,
            line: 1,
        }
    }

    /// The 1-based line of byte `offset` (not before the last one asked).
    fn line_of(&mut self, offset: usize) -> usize {
        let offset = offset.max(self.at);
        self.line += self.text[self.at..offset]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        self.at = offset;
        self.line
    }
}

/// The records of the text, each with the line it starts on, restarting after a stray quote.
struct Records<'t> {
    text: &'t str,
    /// Byte offset of the reader's byte 0.
    base: usize,
    reader: csv::Reader<&'t [u8]>,
    record: csv::StringRecord,
    /// The last record's first non-blank byte and end.
    span: (usize, usize),
}

impl<'t> Records<'t> {
    fn new(text: &'t str, base: usize) -> Self {
        Self {
            text,
            base,
            reader: reader(&text.as_bytes()[base..]),
            record: csv::StringRecord::new(),
            span: (base, base),
        }
    }

    /// The next non-blank record and its line; `None` at the end.
    fn next_record(&mut self, lines: &mut LineCount<'_>) -> Option<(usize, csv::StringRecord)> {
        loop {
            // From text, the crate's only errors would be I/O or UTF-8, neither possible here;
            // should one come, the text ends there.
            if !self.reader.read_record(&mut self.record).ok()? {
                return None;
            }
            let bytes = self.text.as_bytes();
            let from = self.base + self.record.position().map_or(0, |p| p.byte() as usize);
            let start = from
                + bytes[from..]
                    .iter()
                    .take_while(|b| b.is_ascii_whitespace())
                    .count();
            let end = self.base + self.reader.position().byte() as usize;
            self.span = (start.min(end), end);
            if self.record.iter().all(str::is_empty) {
                continue;
            }
            return Some((lines.line_of(start), self.record.clone()));
        }
    }

    /// When the last record (starting on `line`) ran over several lines: its last line, and the
    /// reading restarts at the line after its first.
    fn ran_on(&mut self, line: usize) -> Option<usize> {
        let (start, end) = self.span;
        let own = &self.text.as_bytes()[start..end];
        let own = own.strip_suffix(b"\n").unwrap_or(own);
        let breaks = own.iter().filter(|&&b| b == b'\n').count();
        if breaks == 0 {
            return None;
        }
        let next = start + own.iter().position(|&b| b == b'\n').unwrap_or(own.len()) + 1;
        *self = Records::new(self.text, next.min(self.text.len()));
        Some(line + breaks)
    }
}

/// The CSV reader: no header handling (ours skips blank lines and the version line), rows of any
/// length (a ragged row is reported naming the count), fields trimmed, rows ending at a line feed
/// (the CR of a CRLF is trimmed with the spaces).
fn reader(bytes: &[u8]) -> csv::Reader<&[u8]> {
    csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .terminator(csv::Terminator::Any(b'\n'))
        .from_reader(bytes)
}

/// Writes an experiment as CSV text (see the module's documentation).
#[must_use]
pub fn write(experiment: &Experiment) -> String {
    let mut out = String::new();
    if experiment.version > 0 {
        out.push_str(&format!("{VERSION_LINE}, version {}\n", experiment.version));
    }
    let joints = experiment.rows.iter().any(|m| m.joints_deg.is_some());
    let columns: &[Column] = if joints { &Column::ALL } else { &Column::PAPER };
    let mut csv = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    let mut fields: Vec<String> = columns.iter().map(|c| c.name().to_string()).collect();
    // Writing to memory cannot fail; the csv crate's only errors are its writer's.
    let written = csv.write_record(&fields).is_ok()
        && experiment.rows.iter().all(|m| {
            fields.clear();
            row_fields(m, joints, &mut fields);
            csv.write_record(&fields).is_ok()
        });
    debug_assert!(written, "writing CSV to memory failed");
    let bytes = csv.into_inner().unwrap_or_default();
    out.push_str(&String::from_utf8_lossy(&bytes));
    out
}

fn row_fields(m: &Measurement, joints: bool, out: &mut Vec<String>) {
    out.push(m.no.to_string());
    out.extend(m.target_cm.iter().map(|v| number(*v)));
    match m.actual_cm {
        Some(a) => out.extend(a.iter().map(|v| number(*v))),
        None => out.extend([String::new(), String::new(), String::new()]),
    }
    if joints {
        match m.joints_deg {
            Some(j) => out.extend(j.iter().map(|v| number(*v))),
            None => out.extend(core::iter::repeat_n(String::new(), 4)),
        }
    }
}

/// A number as the writer writes it: the shortest text that reads back as the same `f32`.
fn number(v: f32) -> String {
    format!("{v}")
}

#[cfg(test)]
pub(crate) mod tests;
