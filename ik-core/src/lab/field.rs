//! One CSV field as a number, and how a message quotes a field. The rules every reader of a
//! person's table applies (the lab's, and the CLI's `solve --csv`): a number is finite, written
//! the way Rust's `f32` parser reads it, and a message quotes at most a little of a bad field.

use core::fmt;
use std::format;
use std::string::String;

/// How much of a bad field a message quotes (characters); the rest is elided.
const SHOWN_CHARS: usize = 40;

/// A field as a message quotes it: Rust-escaped (control characters visible), at most 40
/// characters of it.
#[must_use]
pub fn shown(field: &str) -> String {
    let n = field.chars().count();
    if n <= SHOWN_CHARS {
        format!("{field:?}")
    } else {
        let head: String = field.chars().take(SHOWN_CHARS).collect();
        format!("{head:?}… ({n} characters)")
    }
}

/// Why a field is not a usable value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum FieldProblem {
    /// Nothing in it.
    Empty,
    /// Not a number at all (`abc`, `1,5`).
    NotANumber,
    /// `NaN`, `inf`, `-Infinity`.
    NotFinite,
    /// Digits beyond `f32` (`1e40`): a number, but not a usable one.
    TooLarge,
    /// A finite number beyond the plausible range of its column (see [`crate::lab::Column::max`]).
    Implausible,
    /// `no` that is not a whole number from 0.
    NotARowNumber,
    /// Empty while another field of its group (the actual position, the joints) is not: a group
    /// is given whole or not at all.
    Incomplete,
}

/// Parses a field as a finite `f32`.
///
/// # Errors
/// [`FieldProblem::Empty`], [`NotANumber`](FieldProblem::NotANumber),
/// [`NotFinite`](FieldProblem::NotFinite) or [`TooLarge`](FieldProblem::TooLarge).
pub fn number(field: &str) -> Result<f32, FieldProblem> {
    if field.is_empty() {
        return Err(FieldProblem::Empty);
    }
    match field.parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        // Digits beyond f32 (1e40, 1e400), not a spelled-out infinity or NaN.
        Ok(v) if !v.is_nan() && !field.to_ascii_lowercase().contains("inf") => {
            Err(FieldProblem::TooLarge)
        }
        Ok(_) => Err(FieldProblem::NotFinite),
        Err(_) => Err(FieldProblem::NotANumber),
    }
}

/// Parses a field as a finite `f32` within ±`max`.
///
/// # Errors
/// As [`number`], and [`FieldProblem::Implausible`] beyond ±`max`.
pub fn bounded(field: &str, max: f32) -> Result<f32, FieldProblem> {
    let v = number(field)?;
    if v.abs() > max {
        Err(FieldProblem::Implausible)
    } else {
        Ok(v)
    }
}

/// A problem described for a person: which column, the field as quoted, what to give instead.
/// `unit` completes the hint (`cm`, `degrees`); `beyond` is the sentence for
/// [`FieldProblem::Implausible`], after the quoted field.
pub struct Described<'a> {
    /// The problem.
    pub problem: FieldProblem,
    /// The column's name.
    pub column: &'a str,
    /// The field as read.
    pub field: &'a str,
    /// The unit, for the hint.
    pub unit: &'a str,
    /// What an implausible value is beyond, and what to give, e.g. `is beyond ±10000 cm, …`.
    pub beyond: &'a str,
}

impl fmt::Display for Described<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let Self {
            problem,
            column,
            field,
            unit,
            beyond,
        } = *self;
        let shown = shown(field);
        match problem {
            FieldProblem::Empty => write!(f, "{column} is empty; give a number of {unit}"),
            FieldProblem::NotANumber => write!(
                f,
                "{column} = {shown} is not a number; give a number of {unit}, written like 12.5 or -3"
            ),
            FieldProblem::NotFinite => write!(
                f,
                "{column} = {shown} is not a finite number; give an ordinary number of {unit}"
            ),
            FieldProblem::TooLarge => write!(
                f,
                "{column} = {shown} is too large to be a usable number; give an ordinary number of {unit}"
            ),
            FieldProblem::Implausible => write!(f, "{column} = {shown} {beyond}"),
            FieldProblem::NotARowNumber => {
                write!(f, "{column} = {shown} is not a row number (0, 1, 2, …)")
            }
            FieldProblem::Incomplete => write!(
                f,
                "{column} is empty while others of its group are not; give all of them, or none"
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::string::ToString;

    #[test]
    fn numbers_must_be_finite() {
        assert_eq!(number("1.5"), Ok(1.5));
        assert_eq!(number("-0"), Ok(-0.0));
        assert_eq!(number(""), Err(FieldProblem::Empty));
        assert_eq!(number("abc"), Err(FieldProblem::NotANumber));
        assert_eq!(number("1,5"), Err(FieldProblem::NotANumber));
        for t in ["inf", "NaN", "-Infinity", "nan"] {
            assert_eq!(number(t), Err(FieldProblem::NotFinite), "{t}");
        }
        assert_eq!(number("1e40"), Err(FieldProblem::TooLarge));
        assert_eq!(number("-1e400"), Err(FieldProblem::TooLarge));
        assert_eq!(bounded("-500", 500.0), Ok(-500.0));
        assert_eq!(bounded("500.01", 500.0), Err(FieldProblem::Implausible));
    }

    #[test]
    fn a_message_quotes_at_most_a_little() {
        assert_eq!(shown("a\u{0}b"), "\"a\\0b\"");
        let long = "9".repeat(100_000);
        let m = Described {
            problem: FieldProblem::NotANumber,
            column: "x",
            field: &long,
            unit: "cm",
            beyond: "",
        }
        .to_string();
        assert!(m.len() < 200 && m.contains("100000 characters"), "{m}");
    }
}
