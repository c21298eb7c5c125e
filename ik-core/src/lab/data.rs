//! The experiment data set: one [`Measurement`] per test — the target, where the tip was measured
//! (or `None`: planned, not measured yet) and, optionally, the four joint angles commanded — and
//! the rules a row of a table must meet to be one ([`Columns::parse`]).
//!
//! The columns are the paper's Table I (`no`, `target_x_cm` … `actual_z_cm`) and, optionally,
//! `j1_deg` … `j4_deg`. A header names them in any order; the three actual columns come together
//! or not at all, and so do the four joints. In a row, a group left wholly empty is "not given"
//! (a target not measured yet; joints not recorded); a group left partly empty is an error.

use core::fmt;
use std::format;
use std::string::String;
use std::vec::Vec;

use serde::{Deserialize, Serialize};

use super::field::{self, Described, FieldProblem, shown};
use crate::kinematics::target::{MAX_COORDINATE_CM, MAX_PITCH_DEG};

/// One test: a target, the tip as measured, the joints commanded. Centimetres and degrees.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Measurement {
    /// The row's number (the paper's `NO`).
    pub no: u64,
    /// Target position x, y, z (cm).
    pub target_cm: [f32; 3],
    /// Measured tip position x, y, z (cm); `None` for a target not measured yet.
    pub actual_cm: Option<[f32; 3]>,
    /// The joints commanded, base first (°), when recorded.
    pub joints_deg: Option<[f32; 4]>,
}

/// A whole experiment: its rows in order, and the file format version it was read in (or is to
/// be written in).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Experiment {
    /// The file format version ([`crate::lab::file`]'s table); a new experiment has the current
    /// one.
    pub version: u32,
    /// The tests, in order.
    pub rows: Vec<Measurement>,
}

impl Default for Experiment {
    fn default() -> Self {
        Self {
            version: super::file::EXPERIMENT_VERSION,
            rows: Vec::new(),
        }
    }
}

/// A column of the table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Column {
    /// `no`
    No,
    /// `target_x_cm`
    TargetX,
    /// `target_y_cm`
    TargetY,
    /// `target_z_cm`
    TargetZ,
    /// `actual_x_cm`
    ActualX,
    /// `actual_y_cm`
    ActualY,
    /// `actual_z_cm`
    ActualZ,
    /// `j1_deg` (base yaw)
    J1,
    /// `j2_deg` (shoulder)
    J2,
    /// `j3_deg` (elbow)
    J3,
    /// `j4_deg` (wrist pitch)
    J4,
}

impl Column {
    /// Every column, in the order the writer writes them.
    pub const ALL: [Column; 11] = [
        Column::No,
        Column::TargetX,
        Column::TargetY,
        Column::TargetZ,
        Column::ActualX,
        Column::ActualY,
        Column::ActualZ,
        Column::J1,
        Column::J2,
        Column::J3,
        Column::J4,
    ];
    /// The paper's Table I columns: those a header must have (`no` and the target) and the actual
    /// position, in the paper's order.
    pub const PAPER: [Column; 7] = [
        Column::No,
        Column::TargetX,
        Column::TargetY,
        Column::TargetZ,
        Column::ActualX,
        Column::ActualY,
        Column::ActualZ,
    ];

    /// The name in a header.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::No => "no",
            Self::TargetX => "target_x_cm",
            Self::TargetY => "target_y_cm",
            Self::TargetZ => "target_z_cm",
            Self::ActualX => "actual_x_cm",
            Self::ActualY => "actual_y_cm",
            Self::ActualZ => "actual_z_cm",
            Self::J1 => "j1_deg",
            Self::J2 => "j2_deg",
            Self::J3 => "j3_deg",
            Self::J4 => "j4_deg",
        }
    }

    /// The largest magnitude a value of this column may have: ±10 000 cm for a coordinate, as
    /// every reader of a person's coordinates in reachlab ([`MAX_COORDINATE_CM`]) — far beyond a
    /// tabletop arm, so a larger one is a unit slip or a damaged row —, a full turn (±360°) for a
    /// joint. `None` for `no`.
    #[must_use]
    pub const fn max(self) -> Option<f32> {
        match self {
            Self::No => None,
            Self::J1 | Self::J2 | Self::J3 | Self::J4 => Some(MAX_PITCH_DEG),
            _ => Some(MAX_COORDINATE_CM),
        }
    }

    const fn index(self) -> usize {
        self as usize
    }
}

impl fmt::Display for Column {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The groups of columns that come together: in a header all or none, in a row all or none empty.
const ACTUAL: [Column; 3] = [Column::ActualX, Column::ActualY, Column::ActualZ];
const JOINTS: [Column; 4] = [Column::J1, Column::J2, Column::J3, Column::J4];

/// What is wrong with a header.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum HeaderError {
    /// A name that is no column (the name, as read).
    Unknown(String),
    /// A column named twice.
    Twice(Column),
    /// A column that must be there is not (`no` or a target coordinate, or one of a group whose
    /// other columns are there).
    Missing(Column),
}

impl fmt::Display for HeaderError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Unknown(name) => write!(f, "unknown column {}; ", shown(name))?,
            Self::Twice(c) => write!(f, "column {} appears twice; ", shown(c.name()))?,
            Self::Missing(c) => write!(f, "column {c} is missing; ")?,
        }
        f.write_str("the header must be ")?;
        write_names(f, &Column::PAPER)?;
        f.write_str(" (the actual columns may be left out, and ")?;
        write_names(f, &JOINTS)?;
        f.write_str(" added)")
    }
}

impl core::error::Error for HeaderError {}

fn write_names(f: &mut fmt::Formatter<'_>, columns: &[Column]) -> fmt::Result {
    for (i, c) in columns.iter().enumerate() {
        if i > 0 {
            f.write_str(",")?;
        }
        f.write_str(c.name())?;
    }
    Ok(())
}

/// What is wrong with a row (its line is the reader's: see [`crate::lab::RowError`]).
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum RowProblem {
    /// More or fewer fields than the header.
    FieldCount {
        /// The header's count.
        expected: usize,
        /// The row's.
        found: usize,
    },
    /// One field.
    Field {
        /// Its column.
        column: Column,
        /// Its place in the row, 1-based (the header's order).
        position: usize,
        /// What is wrong.
        problem: FieldProblem,
        /// The field as read.
        text: String,
    },
    /// A problem reported by the reader for a field before it is parsed (e.g. not UTF-8), in its
    /// own words.
    Unreadable(String),
    /// A row that ran over several lines because of a quote never closed, and is no valid row:
    /// the quote is taken as a stray one, and the lines after the first read as rows of their own.
    StrayQuote {
        /// The row's first and last lines.
        lines: (usize, usize),
        /// What was wrong with the row so read.
        problem: std::boxed::Box<RowProblem>,
    },
}

impl RowProblem {
    /// The 1-based column (field position) the problem is in, when it is in one.
    #[must_use]
    pub fn column(&self) -> Option<usize> {
        match self {
            Self::Field { position, .. } => Some(*position),
            Self::StrayQuote { problem, .. } => problem.column(),
            _ => None,
        }
    }
}

impl fmt::Display for RowProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::FieldCount { expected, found } => {
                write!(
                    f,
                    "expected {expected} fields like the header, found {found}"
                )
            }
            Self::Field {
                column,
                problem,
                text,
                ..
            } => {
                let beyond = match column.max() {
                    Some(max)
                        if matches!(column, Column::J1 | Column::J2 | Column::J3 | Column::J4) =>
                    {
                        format!(
                            "is beyond ±{max:.0}°; give a joint angle in degrees within a full turn"
                        )
                    }
                    Some(max) => format!(
                        "is beyond ±{max:.0} cm, not a plausible coordinate; give centimetres \
                         (a tabletop arm reaches tens of cm)"
                    ),
                    None => String::new(),
                };
                let unit = if column.max() == Some(MAX_PITCH_DEG) {
                    "degrees"
                } else {
                    "cm"
                };
                Described {
                    problem: *problem,
                    column: column.name(),
                    field: text,
                    unit,
                    beyond: &beyond,
                }
                .fmt(f)
            }
            Self::Unreadable(why) => f.write_str(why),
            Self::StrayQuote { lines, problem } => write!(
                f,
                "{problem} (this row was read as lines {}–{}: a quoted field took in its line \
                 breaks; as that is no valid row, the quote was taken as a stray one and the next \
                 line read as a row of its own; close a quoted field with \", and write a quote \
                 inside one as \"\")",
                lines.0, lines.1
            ),
        }
    }
}

impl core::error::Error for RowProblem {}

/// Where each column is in a table, from its header.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Columns {
    /// Field position (0-based) of each of [`Column::ALL`], when present.
    at: [Option<usize>; 11],
    /// The header's field count.
    len: usize,
}

impl Columns {
    /// The columns of a header: names trimmed and compared without case, in any order.
    ///
    /// # Errors
    /// [`HeaderError`]: an unknown or repeated name, `no` or a target coordinate missing, or a
    /// group (actual, joints) only partly there.
    pub fn from_header<S: AsRef<str>>(names: &[S]) -> Result<Self, HeaderError> {
        let mut at = [None; 11];
        for (i, name) in names.iter().enumerate() {
            let name = name.as_ref().trim();
            let Some(c) = Column::ALL
                .iter()
                .find(|c| c.name().eq_ignore_ascii_case(name))
            else {
                return Err(HeaderError::Unknown(name.to_ascii_lowercase()));
            };
            if at[c.index()].is_some() {
                return Err(HeaderError::Twice(*c));
            }
            at[c.index()] = Some(i);
        }
        let columns = Self {
            at,
            len: names.len(),
        };
        for c in &Column::PAPER[..4] {
            if !columns.has(*c) {
                return Err(HeaderError::Missing(*c));
            }
        }
        for group in [&ACTUAL[..], &JOINTS[..]] {
            if group.iter().any(|c| columns.has(*c))
                && let Some(c) = group.iter().find(|c| !columns.has(**c))
            {
                return Err(HeaderError::Missing(*c));
            }
        }
        Ok(columns)
    }

    /// Whether the header has this column.
    #[must_use]
    pub fn has(&self, column: Column) -> bool {
        self.at[column.index()].is_some()
    }

    /// Whether the header has the actual position (else every row is a planned target).
    #[must_use]
    pub fn has_actual(&self) -> bool {
        self.has(Column::ActualX)
    }

    /// The header's field count: a row must have as many.
    #[must_use]
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the header has no field (never, for one [`from_header`](Self::from_header) took).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// One row's fields (as the CSV reader split and trimmed them) as a [`Measurement`].
    ///
    /// # Errors
    /// [`RowProblem::FieldCount`] or the first bad field's [`RowProblem::Field`], in the
    /// order of [`Column::ALL`].
    pub fn parse<S: AsRef<str>>(&self, fields: &[S]) -> Result<Measurement, RowProblem> {
        if fields.len() != self.len {
            return Err(RowProblem::FieldCount {
                expected: self.len,
                found: fields.len(),
            });
        }
        let text = |c: Column| self.at[c.index()].map(|i| fields[i].as_ref());
        let bad = |c: Column, problem| {
            let i = self.at[c.index()].unwrap_or_default();
            RowProblem::Field {
                column: c,
                position: i + 1,
                problem,
                text: fields[i].as_ref().into(),
            }
        };
        let no_text = text(Column::No).unwrap_or_default();
        let no = no_text
            .parse::<u64>()
            .map_err(|_| bad(Column::No, FieldProblem::NotARowNumber))?;
        let value = |c: Column| {
            let t = text(c).unwrap_or_default();
            field::bounded(t, c.max().unwrap_or(f32::MAX)).map_err(|p| bad(c, p))
        };
        // A group wholly empty is "not given"; partly empty, the first empty field is reported.
        let group = |cols: &[Column]| -> Result<Option<Vec<f32>>, RowProblem> {
            if !self.has(cols[0]) || cols.iter().all(|c| text(*c) == Some("")) {
                return Ok(None);
            }
            if let Some(c) = cols.iter().find(|c| text(**c) == Some("")) {
                return Err(bad(*c, FieldProblem::Incomplete));
            }
            cols.iter()
                .map(|c| value(*c))
                .collect::<Result<_, _>>()
                .map(Some)
        };
        let target_cm = [
            value(Column::TargetX)?,
            value(Column::TargetY)?,
            value(Column::TargetZ)?,
        ];
        let actual_cm = group(&ACTUAL)?.map(|v| [v[0], v[1], v[2]]);
        let joints_deg = group(&JOINTS)?.map(|v| [v[0], v[1], v[2], v[3]]);
        Ok(Measurement {
            no,
            target_cm,
            actual_cm,
            joints_deg,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::string::ToString;

    const PAPER: &str =
        "no,target_x_cm,target_y_cm,target_z_cm,actual_x_cm,actual_y_cm,actual_z_cm";

    fn columns(header: &str) -> Result<Columns, HeaderError> {
        Columns::from_header(&header.split(',').collect::<Vec<_>>())
    }

    fn row(c: &Columns, line: &str) -> Result<Measurement, RowProblem> {
        c.parse(&line.split(',').collect::<Vec<_>>())
    }

    #[test]
    fn columns_in_any_order_and_any_case() {
        let c = columns(PAPER).unwrap();
        let m = row(&c, "3,10,0,30,11,0,22").unwrap();
        assert_eq!(m.target_cm, [10.0, 0.0, 30.0]);
        assert_eq!(m.actual_cm, Some([11.0, 0.0, 22.0]));
        assert_eq!(m.joints_deg, None);
        let c =
            columns(" ACTUAL_Z_cm ,actual_y_cm,actual_x_cm,target_z_cm,target_y_cm,target_x_cm,No")
                .unwrap();
        assert_eq!(row(&c, "22,0,11,30,0,10,3").unwrap(), m);
    }

    #[test]
    fn optional_groups() {
        // No actual columns: every row planned.
        let c = columns("target_z_cm,no,target_x_cm,target_y_cm").unwrap();
        assert!(!c.has_actual());
        let m = row(&c, "30,7,5,-5").unwrap();
        assert_eq!(
            (m.no, m.target_cm, m.actual_cm),
            (7, [5.0, -5.0, 30.0], None)
        );
        // Joints, given or left wholly empty.
        let c = columns(&format!("{PAPER},j1_deg,j2_deg,j3_deg,j4_deg")).unwrap();
        let m = row(&c, "1,10,0,30,,,,0,115.985,-41.5225,-90").unwrap();
        assert_eq!(m.actual_cm, None, "not measured yet");
        assert_eq!(m.joints_deg, Some([0.0, 115.985, -41.5225, -90.0]));
        assert_eq!(row(&c, "1,10,0,30,11,0,22,,,,").unwrap().joints_deg, None);
        // Partly empty: the first empty one, with its place.
        let e = row(&c, "1,10,0,30,11,,22,,,,").unwrap_err();
        assert_eq!(e.column(), Some(6));
        assert!(
            e.to_string()
                .starts_with("actual_y_cm is empty while others"),
            "{e}"
        );
        // A group only partly in the header.
        assert_eq!(
            columns(&format!("{PAPER},j1_deg,j2_deg")),
            Err(HeaderError::Missing(Column::J3))
        );
        assert_eq!(
            columns("no,target_x_cm,target_y_cm,target_z_cm,actual_x_cm"),
            Err(HeaderError::Missing(Column::ActualY))
        );
    }

    #[test]
    fn bad_headers_say_what_the_header_must_be() {
        assert_eq!(columns("no,x,y"), Err(HeaderError::Unknown("x".into())));
        assert_eq!(
            columns(&format!("{PAPER},no")),
            Err(HeaderError::Twice(Column::No))
        );
        let e = columns("no,target_x_cm,target_y_cm").unwrap_err();
        assert_eq!(e, HeaderError::Missing(Column::TargetZ));
        assert!(
            e.to_string()
                .contains(&format!("the header must be {PAPER}")),
            "{e}"
        );
    }

    #[test]
    fn each_bad_field_is_named_with_its_place() {
        let c = columns(PAPER).unwrap();
        let cases = [
            (
                "3,10,0,30,11,0",
                None,
                "expected 7 fields like the header, found 6",
            ),
            (
                "x,10,0,30,11,0,22",
                Some(1),
                "no = \"x\" is not a row number",
            ),
            (
                "-1,10,0,30,11,0,22",
                Some(1),
                "no = \"-1\" is not a row number",
            ),
            (
                "3,,0,30,11,0,22",
                Some(2),
                "target_x_cm is empty; give a number of cm",
            ),
            (
                "3,10,ten,30,11,0,22",
                Some(3),
                "target_y_cm = \"ten\" is not a number",
            ),
            (
                "3,10,0,NaN,11,0,22",
                Some(4),
                "target_z_cm = \"NaN\" is not a finite number",
            ),
            (
                "3,10,0,30,inf,0,22",
                Some(5),
                "actual_x_cm = \"inf\" is not a finite number",
            ),
            (
                "3,10,0,30,11,1e40,22",
                Some(6),
                "actual_y_cm = \"1e40\" is too large",
            ),
            (
                "3,10,0,30,11,0,-10000.5",
                Some(7),
                "actual_z_cm = \"-10000.5\" is beyond ±10000 cm",
            ),
        ];
        for (line, column, message) in cases {
            let e = row(&c, line).unwrap_err();
            assert_eq!(e.column(), column, "{line}: {e}");
            assert!(e.to_string().starts_with(message), "{line}: {e}");
        }
        let c = columns(&format!("{PAPER},j1_deg,j2_deg,j3_deg,j4_deg")).unwrap();
        let e = row(&c, "1,10,0,30,11,0,22,0,400,0,0").unwrap_err();
        assert_eq!(e.column(), Some(9));
        assert!(
            e.to_string()
                .starts_with("j2_deg = \"400\" is beyond ±360°"),
            "{e}"
        );
    }
}
