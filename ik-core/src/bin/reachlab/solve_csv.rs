//! `reachlab solve --csv FILE|-`: a table of targets to a table of joints and servo pulses.

use std::path::Path;

use ik_core::{Arm, PitchPolicy, Solver, Target};
use serde::Serialize;

use crate::csv::{
    coordinate, header_names, numbered_lines, pitch_degrees, quote, read_input, shown, split_record,
};
use crate::output::{EXIT_OK, EXIT_PARTIAL, Failure, Out, fixed, warn};
use crate::solve::{SolveError, Solved, solve_one};

/// The output header.
pub const OUTPUT_HEADER: &str = "x,y,z,pitch_deg,j1_deg,j2_deg,j3_deg,j4_deg,\
s1_us,s2_us,s3_us,s4_us,s5_us,s6_us,branch,error";

/// Where each input column is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Columns {
    count: usize,
    x: usize,
    y: usize,
    z: usize,
    pitch: Option<usize>,
}

const HEADER_HINT: &str = "the first line must be a header naming the columns x,y,z and optionally pitch (e.g. `x,y,z,pitch`)";

fn columns(no: usize, line: &str) -> Result<Columns, String> {
    let names = header_names(line).map_err(|e| format!("line {no} (header): {e}"))?;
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
            count: names.len(),
            x,
            y,
            z,
            pitch,
        }),
        _ => Err(format!(
            "line {no} (header): {} lacks x, y or z; {HEADER_HINT}",
            shown(line.trim())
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

fn parse_row(line: &str, cols: &Columns, default: PitchPolicy) -> Result<Target, String> {
    let fields = split_record(line)?;
    if fields.len() != cols.count {
        let expected = if cols.pitch.is_some() {
            "x,y,z,pitch"
        } else {
            "x,y,z"
        };
        return Err(format!(
            "expected {} fields like the header ({expected}), found {}",
            cols.count,
            fields.len()
        ));
    }
    let x = coordinate("x", &fields[cols.x])?;
    let y = coordinate("y", &fields[cols.y])?;
    let z = coordinate("z", &fields[cols.z])?;
    let pitch = match cols.pitch.map(|i| fields[i].as_str()) {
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

#[derive(Serialize)]
struct JsonBatch {
    rows: Vec<JsonRow>,
    malformed_rows: usize,
}

/// The header of a CSV input: where the columns are, and the data lines after it.
pub fn header(text: &str) -> Result<(Columns, impl Iterator<Item = (usize, &str)>), Failure> {
    let mut lines = numbered_lines(text);
    let Some((first_no, first)) = lines.next() else {
        return Err(Failure::new(
            "bad_header",
            format!("the CSV input is empty; {HEADER_HINT}"),
        ));
    };
    let cols = columns(first_no, first).map_err(|e| Failure::new("bad_header", e))?;
    Ok((cols, lines))
}

/// What becomes of data line `no`: solved, unreachable (with the reason), or malformed (with the
/// line number and the reason).
pub fn outcome(
    solver: &Solver,
    no: usize,
    line: &str,
    cols: &Columns,
    default: PitchPolicy,
) -> Row {
    match parse_row(line, cols, default) {
        Ok(t) => match solve_one(solver, t) {
            Ok(s) => Row::Solved([t.x, t.y, t.z], s),
            Err(e) => Row::Unreachable([t.x, t.y, t.z], e),
        },
        Err(e) => Row::Malformed(format!("line {no}: {e}")),
    }
}

/// `reachlab solve --csv`.
pub fn run(arm: &Arm, path: &Path, default: PitchPolicy, json: bool) -> Result<u8, Failure> {
    let text = read_input(path)?;
    let (cols, lines) = header(&text)?;

    let solver = Solver::new(arm);
    let mut out = Out::new();
    let mut malformed = 0usize;
    let mut json_rows = Vec::new();
    if !json {
        out.line(OUTPUT_HEADER)?;
    }
    for (no, line) in lines {
        let row = outcome(&solver, no, line, &cols, default);
        if let Row::Malformed(msg) = &row {
            malformed += 1;
            warn(msg);
        }
        if json {
            json_rows.push(json_row(no, row));
        } else {
            out.line(csv_row(&row))?;
        }
    }
    if json {
        out.json(&JsonBatch {
            rows: json_rows,
            malformed_rows: malformed,
        })?;
    }
    out.finish()?;
    if malformed > 0 {
        warn(format_args!(
            "reachlab: {malformed} malformed row(s), reported in the error column; the other rows were solved"
        ));
        Ok(EXIT_PARTIAL)
    } else {
        Ok(EXIT_OK)
    }
}

/// One output CSV row.
pub fn csv_row(row: &Row) -> String {
    match row {
        Row::Solved(t, s) => {
            let j = s.solution.joints.to_degrees();
            let p = s.servo_us;
            format!(
                "{},{},{},{},{},{},{},{},{:.2},{:.2},{:.2},{:.2},{:.2},{:.2},{},",
                t[0],
                t[1],
                t[2],
                fixed(s.solution.pitch.to_degrees(), 4),
                fixed(j[0], 4),
                fixed(j[1], 4),
                fixed(j[2], 4),
                fixed(j[3], 4),
                p[0],
                p[1],
                p[2],
                p[3],
                p[4],
                p[5],
                s.solution.branch
            )
        }
        Row::Unreachable(t, e) => format!(
            "{},{},{},,,,,,,,,,,,,{}",
            t[0],
            t[1],
            t[2],
            quote(&e.to_string())
        ),
        Row::Malformed(msg) => format!(",,,,,,,,,,,,,,,{}", quote(msg)),
    }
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

    #[test]
    fn header_by_name_in_any_order() {
        let c = columns(1, "Z, x ,y,pitch_deg").unwrap();
        assert_eq!((c.count, c.x, c.y, c.z, c.pitch), (4, 1, 2, 0, Some(3)));
        assert!(columns(1, "x,y").is_err());
        assert!(columns(1, "x,y,z,x").is_err());
        assert!(columns(1, "x,y,z,ptich").is_err());
    }

    #[test]
    fn row_fields_and_pitch() {
        let c = columns(1, "x,y,z,pitch").unwrap();
        let t = parse_row("1,2,3,", &c, PitchPolicy::auto()).unwrap();
        assert_eq!(t.pitch, PitchPolicy::auto());
        let t = parse_row("1,2,3,-45", &c, PitchPolicy::auto()).unwrap();
        assert_eq!(t.pitch, PitchPolicy::fixed_degrees(-45.0));
        let t = parse_row("1,2,3,AUTO", &c, PitchPolicy::fixed_degrees(0.0)).unwrap();
        assert_eq!(t.pitch, PitchPolicy::auto());
        assert!(parse_row("1,2,3", &c, PitchPolicy::auto()).is_err());
        assert!(parse_row("1,2,x,0", &c, PitchPolicy::auto()).is_err());
    }
}
