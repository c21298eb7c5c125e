//! `reachlab solve --csv FILE|-`: a table of targets to a table of joints and servo pulses,
//! streamed: each row is answered as it is read (CSV in and out through the `csv` crate), so
//! stdin and large files are never held whole.

use std::fmt::{self, Write as _};
use std::io;
use std::path::Path;

use ik_core::{Arm, PitchPolicy, Solver, Target};
use serde::Serialize;

use crate::csv::{Fields, Table, coordinate, pitch_degrees, shown};
use crate::output::{EXIT_OK, EXIT_PARTIAL, Failure, Out, warn, write_fixed};
use crate::solve::{SolveError, Solved, solve_one};

/// The output header.
pub const OUTPUT_HEADER: &str = "x,y,z,pitch_deg,j1_deg,j2_deg,j3_deg,j4_deg,\
s1_us,s2_us,s3_us,s4_us,s5_us,s6_us,branch,error";

/// Where each input column is.
#[derive(Clone, Debug, PartialEq)]
pub struct Columns {
    /// The header's names, as a ragged row's message lists them.
    names: String,
    count: usize,
    x: usize,
    y: usize,
    z: usize,
    pitch: Option<usize>,
}

const HEADER_HINT: &str = "the first line must be a header naming the columns x,y,z and optionally pitch (e.g. `x,y,z,pitch`)";

fn columns(no: usize, names: &[String]) -> Result<Columns, String> {
    let mut slots: [Option<usize>; 4] = [None; 4];
    for (i, name) in names.iter().enumerate() {
        let slot = match name.as_str() {
            "x" | "x_cm" => 0,
            "y" | "y_cm" => 1,
            "z" | "z_cm" => 2,
            "pitch" | "pitch_deg" => 3,
            other => {
                return Err(format!(
                    "line {no} (header): unknown column {}; {HEADER_HINT}",
                    shown(other)
                ));
            }
        };
        if slots[slot].replace(i).is_some() {
            return Err(format!(
                "line {no} (header): column {} appears twice; {HEADER_HINT}",
                shown(name)
            ));
        }
    }
    match slots {
        [Some(x), Some(y), Some(z), pitch] => Ok(Columns {
            names: names.join(","),
            count: names.len(),
            x,
            y,
            z,
            pitch,
        }),
        _ => Err(format!(
            "line {no} (header): {} lacks x, y or z; {HEADER_HINT}",
            shown(&names.join(","))
        )),
    }
}

/// One input row's outcome.
#[derive(Clone, Debug)]
pub enum Row {
    Solved([f32; 3], Solved),
    Unreachable([f32; 3], SolveError),
    Malformed(String),
}

fn parse_row(fields: &Fields<'_>, cols: &Columns, default: PitchPolicy) -> Result<Target, String> {
    if fields.len() != cols.count {
        return Err(format!(
            "expected {} fields like the header ({}), found {}",
            cols.count,
            cols.names,
            fields.len()
        ));
    }
    let x = coordinate("x", fields.get(cols.x)?)?;
    let y = coordinate("y", fields.get(cols.y)?)?;
    let z = coordinate("z", fields.get(cols.z)?)?;
    let pitch = match cols.pitch.map(|i| fields.get(i)).transpose()? {
        None | Some("") => default,
        Some(p) if p.eq_ignore_ascii_case("auto") => match default {
            PitchPolicy::Auto { .. } => default,
            PitchPolicy::Fixed(_) => PitchPolicy::auto(),
        },
        Some(p) => PitchPolicy::fixed_degrees(pitch_degrees("pitch", p)?),
    };
    Ok(Target::new(x, y, z).with_pitch(pitch))
}

#[derive(Serialize)]
pub struct JsonRow {
    line: usize,
    target_cm: Option<[f32; 3]>,
    pitch_deg: Option<f32>,
    joints_deg: Option<[f32; 4]>,
    servo_us: Option<[f32; 6]>,
    branch: Option<&'static str>,
    tip_cm: Option<[f32; 3]>,
    error: Option<String>,
    code: Option<&'static str>,
}

/// A table of targets being answered row by row.
pub struct Batch<'a> {
    table: Table<'a>,
    cols: Columns,
    default: PitchPolicy,
}

impl<'a> Batch<'a> {
    /// Reads the header of `table`; `default` is the pitch for rows that give none.
    pub fn new(mut table: Table<'a>, default: PitchPolicy) -> Result<Self, Failure> {
        let Some(header) = table.header()? else {
            return Err(Failure::new(
                "bad_header",
                format!("the CSV input is empty; {HEADER_HINT}"),
            ));
        };
        let cols =
            columns(header.line, &header.names).map_err(|e| Failure::new("bad_header", e))?;
        Ok(Self {
            table,
            cols,
            default,
        })
    }

    /// The next data row and what becomes of it: solved, unreachable (with the reason), or
    /// malformed (with its line number and the reason). `None` at the end; a failure only when
    /// the input cannot be read further.
    pub fn next(&mut self, solver: &Solver) -> Result<Option<(usize, Row)>, Failure> {
        let (cols, default) = (&self.cols, self.default);
        let Some((no, parsed)) = self.table.next_row(|f| parse_row(f, cols, default))? else {
            return Ok(None);
        };
        let row = match parsed {
            Ok(t) => match solve_one(solver, t) {
                Ok(s) => Row::Solved([t.x, t.y, t.z], s),
                Err(e) => Row::Unreachable([t.x, t.y, t.z], e),
            },
            Err(e) => Row::Malformed(format!("line {no}: {e}")),
        };
        Ok(Some((no, row)))
    }
}

/// `reachlab solve --csv`.
pub fn run(arm: &Arm, path: &Path, default: PitchPolicy, json: bool) -> Result<u8, Failure> {
    let mut batch = Batch::new(Table::open(path)?, default)?;
    let solver = Solver::new(arm);
    let malformed = if json {
        run_json(&mut batch, &solver)?
    } else {
        run_csv(&mut batch, &solver)?
    };
    if malformed > 0 {
        warn(format_args!(
            "reachlab: {malformed} malformed row(s), reported in the error column; the other rows were solved"
        ));
        Ok(EXIT_PARTIAL)
    } else {
        Ok(EXIT_OK)
    }
}

/// Answers every row as CSV on stdout; the count of malformed rows.
fn run_csv(batch: &mut Batch<'_>, solver: &Solver) -> Result<usize, Failure> {
    let mut out = csv::Writer::from_writer(io::stdout().lock());
    let mut cell = String::new();
    out.write_record(OUTPUT_HEADER.split(','))
        .map_err(write_failure)?;
    let mut malformed = 0usize;
    let result = loop {
        match batch.next(solver) {
            Ok(Some((_, row))) => {
                if let Row::Malformed(msg) = &row {
                    malformed += 1;
                    warn(msg);
                }
                write_row(&mut out, &row, &mut cell).map_err(write_failure)?;
            }
            Ok(None) => break Ok(malformed),
            // The rows answered so far still go out.
            Err(f) => break Err(f),
        }
    };
    out.flush()?;
    result
}

/// Answers every row as one JSON object on stdout, `{"rows": […], "malformed_rows": N}`, written
/// a row at a time; the count of malformed rows.
fn run_json(batch: &mut Batch<'_>, solver: &Solver) -> Result<usize, Failure> {
    let mut out = Out::new();
    out.raw("{\"rows\":[")?;
    let mut malformed = 0usize;
    let mut first = true;
    let result = loop {
        match batch.next(solver) {
            Ok(Some((no, row))) => {
                if let Row::Malformed(msg) = &row {
                    malformed += 1;
                    warn(msg);
                }
                if !first {
                    out.raw(",")?;
                }
                first = false;
                out.json_fragment(&json_row(no, row))?;
            }
            Ok(None) => break Ok(malformed),
            Err(f) => break Err(f),
        }
    };
    // Closed even when reading failed, so the rows answered are a complete document (the error
    // follows on its own line).
    out.raw(&format!("],\"malformed_rows\":{malformed}}}\n"))?;
    out.finish()?;
    result
}

/// A CSV write that failed: a closed pipe stays an I/O failure (handled quietly).
fn write_failure(e: csv::Error) -> Failure {
    match e.into_kind() {
        csv::ErrorKind::Io(e) => e.into(),
        other => Failure::new("output_failed", format!("could not write CSV: {other:?}")),
    }
}

/// Writes one output row: 16 fields, quoted by the writer where needed (a comma, a quote or a
/// line break in a reason). `cell` is scratch space, so that no row allocates.
pub fn write_row<W: io::Write>(
    out: &mut csv::Writer<W>,
    row: &Row,
    cell: &mut String,
) -> csv::Result<()> {
    match row {
        Row::Solved(t, s) => {
            for v in t {
                field(out, cell, v)?;
            }
            fixed_field(out, cell, s.solution.pitch.to_degrees())?;
            for j in s.solution.joints.to_degrees() {
                fixed_field(out, cell, j)?;
            }
            for p in s.servo_us {
                field(out, cell, format_args!("{p:.2}"))?;
            }
            field(out, cell, s.solution.branch)?;
            out.write_field("")?;
        }
        Row::Unreachable(t, e) => {
            for v in t {
                field(out, cell, v)?;
            }
            for _ in 0..12 {
                out.write_field("")?;
            }
            field(out, cell, e)?;
        }
        Row::Malformed(msg) => {
            for _ in 0..15 {
                out.write_field("")?;
            }
            out.write_field(msg)?;
        }
    }
    out.write_record(None::<&[u8]>)
}

fn field<W: io::Write>(
    out: &mut csv::Writer<W>,
    cell: &mut String,
    value: impl fmt::Display,
) -> csv::Result<()> {
    cell.clear();
    // Writing to a String cannot fail.
    let _ = write!(cell, "{value}");
    out.write_field(cell.as_bytes())
}

/// An angle to 4 decimals, never `-0.0000`.
fn fixed_field<W: io::Write>(
    out: &mut csv::Writer<W>,
    cell: &mut String,
    v: f32,
) -> csv::Result<()> {
    cell.clear();
    write_fixed(cell, v, 4);
    out.write_field(cell.as_bytes())
}

/// One output CSV row as text, line end included (as `run` writes it).
#[cfg(test)]
pub fn csv_row(row: &Row) -> String {
    let mut out = csv::Writer::from_writer(Vec::new());
    write_row(&mut out, row, &mut String::new()).expect("writing to memory");
    String::from_utf8(out.into_inner().expect("flushing to memory")).expect("UTF-8 fields")
}

/// One row of the JSON output.
pub fn json_row(line: usize, row: Row) -> JsonRow {
    let empty = JsonRow {
        line,
        target_cm: None,
        pitch_deg: None,
        joints_deg: None,
        servo_us: None,
        branch: None,
        tip_cm: None,
        error: None,
        code: None,
    };
    match row {
        Row::Solved(t, s) => JsonRow {
            target_cm: Some(t),
            pitch_deg: Some(s.solution.pitch.to_degrees()),
            joints_deg: Some(s.solution.joints.to_degrees()),
            servo_us: Some(s.servo_us),
            branch: Some(s.solution.branch.name()),
            tip_cm: Some(s.tip),
            ..empty
        },
        Row::Unreachable(t, e) => JsonRow {
            target_cm: Some(t),
            error: Some(e.to_string()),
            code: Some(e.code()),
            ..empty
        },
        Row::Malformed(msg) => JsonRow {
            error: Some(msg),
            code: Some("malformed_row"),
            ..empty
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(text: &str) -> Result<Columns, String> {
        let mut t = Table::from_bytes(text.as_bytes(), "t.csv");
        let h = t.header().unwrap().unwrap();
        columns(h.line, &h.names)
    }

    /// The first data row of `text`, parsed.
    fn first_target(text: &str, default: PitchPolicy) -> Result<Target, String> {
        let mut t = Table::from_bytes(text.as_bytes(), "t.csv");
        let h = t.header().unwrap().unwrap();
        let cols = columns(h.line, &h.names).unwrap();
        t.next_row(|f| parse_row(f, &cols, default))
            .unwrap()
            .unwrap()
            .1
    }

    #[test]
    fn header_by_name_in_any_order() {
        let c = header("Z, x ,y,pitch_deg").unwrap();
        assert_eq!((c.count, c.x, c.y, c.z, c.pitch), (4, 1, 2, 0, Some(3)));
        assert!(header("x,y").is_err());
        assert!(header("x,y,z,x").is_err());
        assert!(header("x,y,z,ptich").is_err());
        // Quoted names are names.
        let c = header("\"z\",\"y\",\"x\"").unwrap();
        assert_eq!((c.x, c.y, c.z, c.pitch), (2, 1, 0, None));
    }

    #[test]
    fn row_fields_and_pitch() {
        let h = "x,y,z,pitch\n";
        let t = first_target(&format!("{h}1,2,3,"), PitchPolicy::auto()).unwrap();
        assert_eq!(t.pitch, PitchPolicy::auto());
        let t = first_target(&format!("{h}1,2,3,-45"), PitchPolicy::auto()).unwrap();
        assert_eq!(t.pitch, PitchPolicy::fixed_degrees(-45.0));
        let t = first_target(&format!("{h}1,2,3,AUTO"), PitchPolicy::fixed_degrees(0.0)).unwrap();
        assert_eq!(t.pitch, PitchPolicy::auto());
        let e = first_target(&format!("{h}1,2,3"), PitchPolicy::auto()).unwrap_err();
        assert_eq!(
            e,
            "expected 4 fields like the header (x,y,z,pitch), found 3"
        );
        assert!(first_target(&format!("{h}1,2,x,0"), PitchPolicy::auto()).is_err());
        // Quoted numbers are numbers.
        let t = first_target(&format!("{h}\"1\",\" 2 \",3,\"-45\""), PitchPolicy::auto()).unwrap();
        assert_eq!(
            (t.x, t.y, t.pitch),
            (1.0, 2.0, PitchPolicy::fixed_degrees(-45.0))
        );
    }

    #[test]
    fn the_writer_quotes_only_when_needed() {
        let end = |msg: &str| {
            let row = csv_row(&Row::Malformed(msg.to_owned()));
            row.strip_prefix(&",".repeat(15)).unwrap().to_owned()
        };
        assert_eq!(end("plain"), "plain\n");
        assert_eq!(end("a, b"), "\"a, b\"\n");
        assert_eq!(end("say \"hi\""), "\"say \"\"hi\"\"\"\n");
        assert_eq!(end("two\nlines"), "\"two\nlines\"\n");
        assert_eq!(end("cr\r"), "\"cr\r\"\n");
    }
}
