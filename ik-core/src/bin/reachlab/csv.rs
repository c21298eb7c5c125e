//! Reading the CLI's CSV tables with the `csv` crate, streamed: a header, then one row at a time,
//! each with the line it starts on, from a file or stdin. What this module adds to the crate:
//!
//! - a UTF-8 byte-order mark at the start is dropped (Notepad and Excel write one);
//! - rows end at a line feed (LF or CRLF; the trailing CR is trimmed with the spaces);
//! - blank lines are skipped, and every row gets the line it starts on (the crate's
//!   [`csv::Position`] names the line where it began looking, which is a blank line when blank
//!   lines come before the row);
//! - a quoted field may hold commas, quotes (`""`) and line breaks; but when a row that runs
//!   over several lines is not a valid row, its quote is taken as a stray one: the row's first
//!   line is reported and reading resumes on the next line, so a stray quote costs only its own
//!   line instead of every row after it;
//! - a row is at most [`MAX_ROW_BYTES`]; a longer one is reported and skipped, so memory stays
//!   bounded whatever the input (the whole input is never held: stdin and large files stream).
//!
//! Also the number checks every CSV reader shares, and how messages quote a field.

use std::io::{self, Read};
use std::path::Path;

use ik_core::lab::field::{self, Described, FieldProblem};

use crate::output::Failure;

/// Largest coordinate the CSV readers accept (cm): 100 m, far beyond any tabletop arm. A larger
/// one is a unit mix-up or a damaged row, refused with its line number rather than computed with.
pub const MAX_COORDINATE_CM: f32 = 10_000.0;
/// Largest pitch the CSV reader accepts (°), a full turn either way.
pub const MAX_PITCH_DEG: f32 = 360.0;
/// Longest row read (bytes), quoted line breaks included. A row of numbers is tens of bytes; a
/// longer one is refused with its line, and nothing more of it is held.
pub const MAX_ROW_BYTES: usize = 1_000_000;
/// The CSV reader's buffer (bytes): how far it may read past the row it is on.
const READ_AHEAD: usize = 8 * 1024;
/// Bytes already read, kept until this many can be dropped at once.
const COMPACT_AT: usize = 64 * 1024;

/// Bytes as UTF-8 text without a leading byte-order mark (Notepad and Excel write one).
pub fn decode_text(bytes: Vec<u8>, name: &str) -> Result<String, Failure> {
    let mut text = String::from_utf8(bytes).map_err(|e| {
        Failure::new(
            "unreadable_input",
            format!(
                "{name} is not UTF-8 text (invalid byte at offset {}); save it as plain UTF-8",
                e.utf8_error().valid_up_to()
            ),
        )
    })?;
    if text.starts_with('\u{feff}') {
        text.replace_range(..'\u{feff}'.len_utf8(), "");
    }
    Ok(text)
}

/// A JSON input file the CLI reads whole: what it is called, where its examples are, the error
/// code when it is too large, and its size limit.
pub struct FileKind {
    /// "lesson", "program".
    pub noun: &'static str,
    /// Where the repository keeps examples of it.
    pub examples: &'static str,
    /// The failure code for a file over `max_bytes`.
    pub too_large: &'static str,
    /// The largest file taken (bytes).
    pub max_bytes: u64,
}

/// The text of `path` (`-` for stdin), read no further than one byte past `kind.max_bytes`, so
/// an endless input is refused without being held in memory.
pub fn read_bounded(path: &std::path::Path, kind: &FileKind) -> Result<String, Failure> {
    use std::io::Read;
    let shown = path.display().to_string();
    let noun = kind.noun;
    let cannot = |e: std::io::Error| {
        Failure::new(
            "unreadable_input",
            format!(
                "cannot read {noun} file {shown}: {e}; give the path of a {noun} JSON file (examples in {})",
                kind.examples
            ),
        )
        .with("file", &shown)
    };
    let mut bytes = Vec::new();
    let limit = kind.max_bytes + 1;
    if path == std::path::Path::new("-") {
        std::io::stdin()
            .lock()
            .take(limit)
            .read_to_end(&mut bytes)
            .map_err(cannot)?;
    } else {
        let file = std::fs::File::open(path).map_err(cannot)?;
        file.take(limit).read_to_end(&mut bytes).map_err(cannot)?;
    }
    if bytes.len() as u64 > kind.max_bytes {
        return Err(Failure::new(
            kind.too_large,
            format!("{noun} file {shown} is larger than 1 MB; a {noun} is a few KB of JSON"),
        )
        .with("file", &shown));
    }
    decode_text(bytes, &format!("{noun} file {shown}"))
}

/// A field as a message quotes it: Rust-escaped (control characters visible), at most 40
/// characters of it (the lab's rule, shared with the page).
pub fn shown(field: &str) -> String {
    ik_core::lab::shown(field)
}

/// At most `max` characters of a message, the middle elided (the end of a parser's message says
/// where, so it is kept).
pub fn abridged(message: &str, max: usize) -> String {
    let n = message.chars().count();
    if n <= max {
        return message.to_owned();
    }
    let tail = max / 4;
    let head: String = message.chars().take(max - tail).collect();
    let end: String = message.chars().skip(n - tail).collect();
    format!("{head} … {end}")
}

/// Parses a coordinate (cm): a finite number within ±[`MAX_COORDINATE_CM`].
pub fn coordinate(column: &str, field: &str) -> Result<f32, String> {
    field::bounded(field, MAX_COORDINATE_CM).map_err(|problem| {
        let beyond = format!(
            "is beyond ±{MAX_COORDINATE_CM:.0} cm, not a plausible coordinate; give centimetres \
             (a tabletop arm reaches tens of cm)"
        );
        describe(problem, column, field, "cm", &beyond)
    })
}

/// Parses a pitch (°): a finite number within ±[`MAX_PITCH_DEG`].
pub fn pitch_degrees(column: &str, field: &str) -> Result<f32, String> {
    field::bounded(field, MAX_PITCH_DEG).map_err(|problem| {
        let beyond =
            format!("is beyond ±{MAX_PITCH_DEG:.0}°; give degrees (-90 points down), or `auto`");
        describe(problem, column, field, "degrees, or `auto`", &beyond)
    })
}

fn describe(problem: FieldProblem, column: &str, field: &str, unit: &str, beyond: &str) -> String {
    Described {
        problem,
        column,
        field,
        unit,
        beyond,
    }
    .to_string()
}

// ---------------------------------------------------------------------------------------------
// The table reader

/// The header row: its line and its column names, trimmed and lowercased.
#[derive(Clone, Debug, PartialEq)]
pub struct Header {
    /// 1-based line number.
    pub line: usize,
    /// Column names, trimmed and lowercased, in file order.
    pub names: Vec<String>,
}

/// A data row: the 1-based line it starts on, and what the command's parser made of it (or why
/// it was refused before).
pub type Numbered<T> = (usize, Result<T, String>);

/// The fields of one data row, as the `csv` crate split them (quotes removed, `""` undone,
/// surrounding spaces trimmed).
pub struct Fields<'r> {
    record: &'r csv::ByteRecord,
    names: &'r [String],
}

impl<'r> Fields<'r> {
    /// How many fields the row has (the header's count for a well-formed row).
    pub fn len(&self) -> usize {
        self.record.len()
    }

    /// Field `i` as text; a field that is not UTF-8 is refused naming its column.
    pub fn get(&self, i: usize) -> Result<&'r str, String> {
        let bytes = self.record.get(i).unwrap_or_default();
        std::str::from_utf8(bytes).map_err(|_| {
            let column = self.names.get(i).map_or_else(
                || format!("field {}", i + 1),
                |name| format!("column {}", shown(name)),
            );
            format!(
                "{column} = {} is not UTF-8 text; save the file as plain UTF-8",
                shown(&String::from_utf8_lossy(bytes))
            )
        })
    }
}

/// A CSV table read a row at a time (see the module documentation).
pub struct Table<'a> {
    reader: csv::Reader<Tape<'a>>,
    record: csv::ByteRecord,
    /// Offset in the input (after any byte-order mark) of the reader's byte 0.
    byte_base: u64,
    /// Lines before the reader's line 1 (the reader is started anew after a stray quote).
    line_base: u64,
    /// The header's names, once read.
    names: Vec<String>,
    /// The input as messages name it.
    name: String,
}

/// What one record turned out to be, before it is parsed.
struct Span {
    /// 1-based line it starts on.
    line: u64,
    /// Input offset of its first byte.
    start: u64,
    /// Line breaks inside it (in quoted fields), not counting the one that ends it.
    inner_breaks: u64,
    /// Nothing but whitespace (a blank line).
    blank: bool,
}

impl<'a> Table<'a> {
    /// The table in a file, or on stdin for `-`.
    pub fn open(path: &Path) -> Result<Table<'static>, Failure> {
        if path.as_os_str() == "-" {
            return Table::new(Box::new(io::stdin().lock()), "stdin");
        }
        let name = path.display().to_string();
        let file = std::fs::File::open(path).map_err(|e| {
            Failure::new(
                "unreadable_input",
                format!("cannot read {name}: {e}; check the path (or use - for stdin)"),
            )
            .with("file", &name)
        })?;
        Table::new(Box::new(file), &name)
    }

    /// The table in `input`, named `name` in messages. Reads only the first bytes (to drop a
    /// byte-order mark).
    pub fn new(input: Box<dyn Read + 'a>, name: &str) -> Result<Self, Failure> {
        let tape = Tape::new(input).map_err(|e| {
            Failure::new("unreadable_input", format!("cannot read {name}: {e}")).with("file", name)
        })?;
        Ok(Self {
            reader: csv_reader(tape),
            record: csv::ByteRecord::new(),
            byte_base: 0,
            line_base: 0,
            names: Vec::new(),
            name: name.to_owned(),
        })
    }

    /// The table in a byte slice (tests and the campaign).
    #[cfg(test)]
    pub fn from_bytes(bytes: &'a [u8], name: &str) -> Self {
        // Reading a slice cannot fail.
        Self::new(Box::new(bytes), name).expect("a slice is readable")
    }

    /// The input as messages name it.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Reads the header: the first non-blank row. `None` when the input has no row at all; a
    /// header that is not UTF-8 or too long is a `bad_header` failure naming its line.
    pub fn header(&mut self) -> Result<Option<Header>, Failure> {
        let Some((line, names)) = self.next_row(|fields| {
            (0..fields.len())
                .map(|i| fields.get(i).map(|n| n.trim().to_ascii_lowercase()))
                .collect::<Result<Vec<_>, _>>()
        })?
        else {
            return Ok(None);
        };
        let names =
            names.map_err(|e| Failure::new("bad_header", format!("line {line} (header): {e}")))?;
        self.names.clone_from(&names);
        Ok(Some(Header { line, names }))
    }

    /// The next non-blank row: its line and what `parse` made of its fields (or why it was
    /// refused before `parse`: too long, or a stray quote). `None` at the end of the input; a
    /// failure only when the input cannot be read any further.
    pub fn next_row<T>(
        &mut self,
        parse: impl FnOnce(&Fields<'_>) -> Result<T, String>,
    ) -> Result<Option<Numbered<T>>, Failure> {
        loop {
            let got = match self.reader.read_byte_record(&mut self.record) {
                Ok(got) => got,
                Err(e) => return Err(self.read_failure(e)),
            };
            let cap_hit = self.reader.get_ref().cap_hit;
            if !got && !cap_hit {
                return Ok(None);
            }
            let next = self.byte_base + self.reader.position().byte();
            let span = self.span(next);
            if cap_hit {
                self.resume_after_line(span.start, span.line)?;
                let message = format!(
                    "the row is longer than {} MB (a quoted field never closed?); rows are read up \
                     to {} MB, and the lines after this one were read as rows of their own",
                    MAX_ROW_BYTES / 1_000_000,
                    MAX_ROW_BYTES / 1_000_000
                );
                return Ok(Some((span.line as usize, Err(message))));
            }
            if span.blank {
                self.reader.get_mut().forget_before(next);
                continue;
            }
            let parsed = parse(&Fields {
                record: &self.record,
                names: &self.names,
            });
            return match parsed {
                Err(e) if span.inner_breaks > 0 => {
                    let last = span.line + span.inner_breaks;
                    self.resume_after_line(span.start, span.line)?;
                    Ok(Some((
                        span.line as usize,
                        Err(format!(
                            "{e} (this row was read as lines {}–{last}: a quoted field took in \
                             its line breaks; as that is no valid row, the quote was taken as a \
                             stray one and the next line read as a row of its own; close a quoted \
                             field with \", and write a quote inside one as \"\")",
                            span.line
                        )),
                    )))
                }
                parsed => {
                    self.reader.get_mut().forget_before(next);
                    Ok(Some((span.line as usize, parsed)))
                }
            };
        }
    }

    /// Where the record just read lies, from the bytes between the end of the previous one and
    /// `next` (the start of the next).
    fn span(&self, next: u64) -> Span {
        let tape = self.reader.get_ref();
        let between = tape.kept(tape.keep_from, next);
        // Blank lines the reader skipped before the record: its position names the first of
        // them, not the record's own line.
        let skipped = between.iter().take_while(|&&b| b == b'\n').count();
        let own = &between[skipped..];
        let breaks = own.iter().filter(|&&b| b == b'\n').count() as u64;
        // The reader counts every line feed it consumed; the record's own are after its start.
        let next_line = self.line_base + self.reader.position().line();
        Span {
            line: next_line - breaks,
            start: tape.keep_from + skipped as u64,
            inner_breaks: breaks - u64::from(own.ends_with(b"\n")),
            blank: std::str::from_utf8(own).is_ok_and(|t| t.trim().is_empty()),
        }
    }

    /// Starts a fresh reader at the line after `line`, whose record began at input offset
    /// `start`: the record is dropped, everything after its first line is read again.
    fn resume_after_line(&mut self, start: u64, line: u64) -> Result<(), Failure> {
        let placeholder = csv_reader(Tape::empty());
        let mut tape = std::mem::replace(&mut self.reader, placeholder).into_inner();
        let at = match tape.newline_after(start) {
            Some(at) => at + 1,
            None => tape.skip_line().map_err(|e| self.io_failure(&e))?,
        };
        tape.rewind(at);
        self.byte_base = at;
        self.line_base = line;
        self.reader = csv_reader(tape);
        Ok(())
    }

    fn read_failure(&self, e: csv::Error) -> Failure {
        match e.into_kind() {
            csv::ErrorKind::Io(e) => self.io_failure(&e),
            // With flexible rows and byte records the crate reports nothing else; should it,
            // its own words are all there is.
            other => Failure::new(
                "unreadable_input",
                format!("cannot read {} as CSV: {other:?}", self.name),
            )
            .with("file", &self.name),
        }
    }

    fn io_failure(&self, e: &io::Error) -> Failure {
        Failure::new(
            "unreadable_input",
            format!(
                "reading {} failed: {e} (a read error has no line in the file; the rows before \
                 it were answered)",
                self.name
            ),
        )
        .with("file", &self.name)
    }
}

/// The reader every table uses: no header handling (ours skips blank lines and knows its line),
/// rows of any length (a ragged row is reported by the command, naming the count), fields
/// trimmed, rows ending at a line feed.
fn csv_reader(tape: Tape<'_>) -> csv::Reader<Tape<'_>> {
    csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        // LF ends a row; the CR of a CRLF is trimmed with the spaces. The crate's default (CR, LF
        // or CRLF) would end a row at a stray CR inside a line and misnumber the lines of a CRLF
        // file.
        .terminator(csv::Terminator::Any(b'\n'))
        .buffer_capacity(READ_AHEAD)
        .from_reader(tape)
}

/// The input as the CSV reader reads it, keeping the bytes of the row being read (and the
/// reader's read-ahead) so that reading can start again at any line of it. It never keeps more
/// than [`MAX_ROW_BYTES`] plus the read-ahead: past that it tells the reader the input ended,
/// and sets `cap_hit`.
struct Tape<'a> {
    inner: Box<dyn Read + 'a>,
    /// Bytes to give out again before reading `inner` (after a restart).
    replay: Vec<u8>,
    replay_at: usize,
    /// Bytes given out, from input offset `log_start`.
    log: Vec<u8>,
    log_start: u64,
    /// Input offset before which the bytes are no longer needed: the end of the last record.
    keep_from: u64,
    /// The row being read outgrew the limit.
    cap_hit: bool,
}

impl<'a> Tape<'a> {
    /// A tape over `inner`, without its leading byte-order mark.
    fn new(mut inner: Box<dyn Read + 'a>) -> io::Result<Self> {
        let mut head = Vec::with_capacity(3);
        (&mut inner).take(3).read_to_end(&mut head)?;
        if head == b"\xef\xbb\xbf" {
            head.clear();
        }
        Ok(Self {
            inner,
            replay: head,
            replay_at: 0,
            log: Vec::new(),
            log_start: 0,
            keep_from: 0,
            cap_hit: false,
        })
    }

    fn empty() -> Self {
        Self {
            inner: Box::new(io::empty()),
            replay: Vec::new(),
            replay_at: 0,
            log: Vec::new(),
            log_start: 0,
            keep_from: 0,
            cap_hit: false,
        }
    }

    /// Input offset of the next byte to give out.
    fn served(&self) -> u64 {
        self.log_start + self.log.len() as u64
    }

    /// The kept bytes from input offset `from` to `to`.
    fn kept(&self, from: u64, to: u64) -> &[u8] {
        let i = |at: u64| (at - self.log_start) as usize;
        &self.log[i(from)..i(to)]
    }

    /// The bytes before input offset `at` are no longer needed.
    fn forget_before(&mut self, at: u64) {
        self.keep_from = at;
        let drop = (at - self.log_start) as usize;
        if drop == self.log.len() || drop >= COMPACT_AT {
            self.log.drain(..drop);
            self.log_start = at;
        }
    }

    /// Input offset of the first line feed at or after `from`, among the kept bytes.
    fn newline_after(&self, from: u64) -> Option<u64> {
        let i = (from - self.log_start) as usize;
        self.log[i..]
            .iter()
            .position(|&b| b == b'\n')
            .map(|k| from + k as u64)
    }

    /// Drops the bytes up to and including the next line feed; the input offset after it (or of
    /// the end). What was read after it is kept.
    fn skip_line(&mut self) -> io::Result<u64> {
        self.log_start = self.served();
        self.log.clear();
        let mut buf = vec![0; READ_AHEAD];
        loop {
            let n = self.read_raw(&mut buf)?;
            if n == 0 {
                return Ok(self.log_start);
            }
            if let Some(k) = buf[..n].iter().position(|&b| b == b'\n') {
                self.log_start += k as u64 + 1;
                self.log.extend_from_slice(&buf[k + 1..n]);
                return Ok(self.log_start);
            }
            self.log_start += n as u64;
        }
    }

    /// Gives out input from offset `at` on again (`at` among the kept bytes).
    fn rewind(&mut self, at: u64) {
        let i = (at - self.log_start) as usize;
        let mut replay = self.log.split_off(i);
        replay.extend_from_slice(&self.replay[self.replay_at..]);
        self.replay = replay;
        self.replay_at = 0;
        self.log.clear();
        self.log_start = at;
        self.keep_from = at;
        self.cap_hit = false;
    }

    /// Reads from the replay, then the input.
    fn read_raw(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        if self.replay_at < self.replay.len() {
            let n = buf.len().min(self.replay.len() - self.replay_at);
            buf[..n].copy_from_slice(&self.replay[self.replay_at..self.replay_at + n]);
            self.replay_at += n;
            if self.replay_at == self.replay.len() {
                self.replay = Vec::new();
                self.replay_at = 0;
            }
            return Ok(n);
        }
        self.inner.read(buf)
    }
}

impl Read for Tape<'_> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        const LIMIT: usize = MAX_ROW_BYTES + READ_AHEAD;
        let mut kept = (self.served() - self.keep_from) as usize;
        if kept >= LIMIT {
            // Blank lines before the next record are not part of it.
            let blank = self
                .kept(self.keep_from, self.served())
                .iter()
                .take_while(|&&b| b == b'\n')
                .count();
            self.forget_before(self.keep_from + blank as u64);
            kept -= blank;
            if kept >= LIMIT {
                self.cap_hit = true;
                return Ok(0);
            }
        }
        let room = buf.len().min(LIMIT - kept);
        let n = self.read_raw(&mut buf[..room])?;
        self.log.extend_from_slice(&buf[..n]);
        Ok(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every row of `text` (after its header) as (line, fields or the reason).
    fn rows(text: &[u8]) -> (Option<Header>, Vec<Numbered<Vec<String>>>) {
        let mut t = Table::from_bytes(text, "t.csv");
        let header = t.header().unwrap();
        let mut out = Vec::new();
        while let Some(row) = t
            .next_row(|f| {
                (0..f.len())
                    .map(|i| f.get(i).map(str::to_owned))
                    .collect::<Result<Vec<_>, _>>()
                    .and_then(|v| {
                        if v.len() == 2 {
                            Ok(v)
                        } else {
                            Err(format!("{} fields", v.len()))
                        }
                    })
            })
            .unwrap()
        {
            out.push(row);
        }
        (header, out)
    }

    fn ok(line: usize, fields: &[&str]) -> Numbered<Vec<String>> {
        (line, Ok(fields.iter().map(|f| (*f).to_owned()).collect()))
    }

    #[test]
    fn rows_keep_their_lines_across_blank_lines_bom_and_crlf() {
        let (h, r) = rows(b"\xef\xbb\xbf\n A , B \r\n1,2\r\n\r\n\n  \n3,\"4\"\r\n5,6");
        assert_eq!(
            h,
            Some(Header {
                line: 2,
                names: vec!["a".into(), "b".into()]
            })
        );
        assert_eq!(
            r,
            [ok(3, &["1", "2"]), ok(7, &["3", "4"]), ok(8, &["5", "6"])]
        );
    }

    #[test]
    fn quoted_fields_hold_commas_quotes_and_line_breaks() {
        let (_, r) = rows(b"a,b\n\"1,5\",\"say \"\"hi\"\"\"\n\"two\nlines\",x\n9,9\n");
        assert_eq!(
            r,
            [
                ok(2, &["1,5", "say \"hi\""]),
                ok(3, &["two\nlines", "x"]),
                ok(5, &["9", "9"])
            ]
        );
    }

    #[test]
    fn a_stray_quote_costs_only_its_own_line() {
        let (_, r) = rows(b"a,b\n1,2\n\"3,4\n5,6\n\n7,8\n");
        assert_eq!(r.len(), 4, "{r:?}");
        assert_eq!(r[0], ok(2, &["1", "2"]));
        assert_eq!(r[1].0, 3);
        let e = r[1].1.as_ref().unwrap_err();
        assert!(e.contains("lines 3–6") && e.contains("stray"), "{e}");
        assert_eq!(r[2], ok(4, &["5", "6"]));
        assert_eq!(r[3], ok(6, &["7", "8"]));
    }

    #[test]
    fn a_row_too_long_is_refused_and_the_next_read() {
        let mut text = b"a,b\n1,2\n".to_vec();
        text.extend(std::iter::repeat_n(b'7', MAX_ROW_BYTES + READ_AHEAD + 10));
        text.extend(b",1\n3,4\n");
        let (_, r) = rows(&text);
        assert_eq!(r.len(), 3, "{:?}", &r[1..]);
        assert_eq!(r[1].0, 3);
        assert!(r[1].1.as_ref().unwrap_err().contains("longer than 1 MB"));
        assert_eq!(r[2], ok(4, &["3", "4"]));
        // An unclosed quote taking in more than the limit: refused at its line, the rest read.
        let mut text = b"a,b\n\"1,2\n".to_vec();
        let n = MAX_ROW_BYTES / 2;
        for _ in 0..n {
            text.extend(b"5,6\n");
        }
        let (_, r) = rows(&text);
        assert_eq!(r[0].0, 2);
        assert!(r[0].1.as_ref().unwrap_err().contains("longer than 1 MB"));
        assert_eq!(r.len(), 1 + n);
        assert_eq!(r.last().unwrap(), &ok(2 + n, &["5", "6"]));
        // Many blank lines are not a long row.
        let mut text = b"a,b\n".to_vec();
        text.extend(std::iter::repeat_n(b'\n', 3 * MAX_ROW_BYTES));
        text.extend(b"1,2\n");
        let (_, r) = rows(&text);
        assert_eq!(r, [ok(2 + 3 * MAX_ROW_BYTES, &["1", "2"])]);
    }

    #[test]
    fn a_field_that_is_not_utf8_is_named() {
        let (_, r) = rows(b"x,y\n1,bras \xe9\n3,4\n");
        let e = r[0].1.as_ref().unwrap_err();
        assert!(
            e.starts_with("column \"y\" = ") && e.contains("not UTF-8"),
            "{e}"
        );
        assert_eq!(r[1], ok(3, &["3", "4"]));
    }

    #[test]
    fn an_empty_input_has_no_header() {
        assert_eq!(rows(b"").0, None);
        assert_eq!(rows(b"\xef\xbb\xbf\r\n \n").0, None);
        let mut t = Table::from_bytes(b"x,\xff\n", "t.csv");
        let e = t.header().unwrap_err();
        assert_eq!(e.code, "bad_header");
        assert!(
            e.message.starts_with("line 1 (header): field 2 = "),
            "{}",
            e.message
        );
    }

    #[test]
    fn a_read_error_says_it_has_no_line() {
        /// Gives `data`, then fails.
        struct Failing(&'static [u8]);
        impl Read for Failing {
            fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
                if self.0.is_empty() {
                    return Err(io::Error::other("disk on fire"));
                }
                let n = buf.len().min(self.0.len());
                buf[..n].copy_from_slice(&self.0[..n]);
                self.0 = &self.0[n..];
                Ok(n)
            }
        }
        let mut t = Table::new(Box::new(Failing(b"a,b\n1,2\n3,")), "f.csv").unwrap();
        assert_eq!(t.header().unwrap().unwrap().line, 1);
        let row = t.next_row(|_| Ok::<_, String>(())).unwrap();
        assert_eq!(row, Some((2, Ok(()))), "the rows before the error are read");
        let e = t.next_row(|_| Ok::<_, String>(())).map(|_| ()).unwrap_err();
        assert_eq!(e.code, "unreadable_input");
        assert!(
            e.message.contains("disk on fire") && e.message.contains("has no line"),
            "{}",
            e.message
        );
    }

    #[test]
    fn numbers_must_be_finite() {
        assert_eq!(coordinate("x", "1.5"), Ok(1.5));
        assert!(coordinate("x", "").unwrap_err().contains("empty"));
        assert!(coordinate("x", "abc").unwrap_err().contains("not a number"));
        assert!(coordinate("x", "inf").unwrap_err().contains("not a finite"));
        assert!(coordinate("x", "NaN").unwrap_err().contains("not a finite"));
        assert!(coordinate("x", "1e40").unwrap_err().contains("too large"));
        assert!(coordinate("x", "-1e400").unwrap_err().contains("too large"));
        assert!(
            coordinate("x", "-Infinity")
                .unwrap_err()
                .contains("not a finite")
        );
    }

    #[test]
    fn coordinates_and_pitches_must_be_plausible() {
        assert_eq!(coordinate("x", "-10000"), Ok(-10_000.0));
        assert_eq!(coordinate("x", "1e4"), Ok(10_000.0));
        let e = coordinate("x", "10000.5").unwrap_err();
        assert!(e.contains("±10000 cm"), "{e}");
        let e = coordinate("y", "2e19").unwrap_err();
        assert!(e.starts_with("y = \"2e19\""), "{e}");
        assert_eq!(pitch_degrees("pitch", "-360"), Ok(-360.0));
        let e = pitch_degrees("pitch", "1e30").unwrap_err();
        assert!(e.contains("±360°") && e.contains("auto"), "{e}");
    }

    #[test]
    fn messages_quote_at_most_a_little_of_a_field() {
        let long = "9".repeat(100_000) + "x";
        let e = coordinate("x", &long).unwrap_err();
        assert!(e.len() < 200, "{} bytes: {e}", e.len());
        assert!(e.contains("100001 characters"), "{e}");
        assert_eq!(shown("a\u{0}b"), "\"a\\0b\"");
        let m = abridged(&"m".repeat(1000), 100);
        assert_eq!(m.chars().count(), 100 + 3);
    }

    #[test]
    fn a_byte_order_mark_is_dropped_and_bad_utf8_named() {
        let t = decode_text(b"\xef\xbb\xbfx,y,z\r\n".to_vec(), "f.csv").unwrap();
        assert_eq!(t, "x,y,z\r\n");
        // Only a leading one.
        let t = decode_text("x\u{feff}".as_bytes().to_vec(), "f.csv").unwrap();
        assert_eq!(t, "x\u{feff}");
        let e = decode_text(b"x,y\n\xff".to_vec(), "f.csv").unwrap_err();
        assert!(
            e.message.contains("f.csv") && e.message.contains("offset 4"),
            "{}",
            e.message
        );
    }
}
