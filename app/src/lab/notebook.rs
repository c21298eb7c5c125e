//! The experiment being worked on: its rows, every change undoable, and the thresholds its
//! summaries use.

use core::fmt;

use ik_core::lab::field::{Described, FieldProblem, bounded, shown};
use ik_core::lab::{
    Column, EXPERIMENT_VERSION, Experiment, FileError, Measurement, RowError, read,
};
use ik_core::metrics::ReachClasses;
use ik_core::{MAX_COORDINATE_CM, lab};

use crate::i18n::{parse_number, t, t_with};

/// How many changes [`Notebook::undo`] can take back.
pub const UNDO_DEPTH: usize = 100;

/// The thresholds the summaries use: the tolerance of a success and the reach classes (cm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// An error at or under it is a success (cm).
    pub tolerance_cm: f32,
    /// The reach classes' bounds.
    pub classes: ReachClasses,
}

impl Default for Settings {
    /// The CLI's defaults: 1 cm, and [`ReachClasses::default`].
    fn default() -> Self {
        Self {
            tolerance_cm: 1.0,
            classes: ReachClasses::default(),
        }
    }
}

/// Why thresholds were refused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SettingsError {
    /// A threshold that is not a finite number from 0 to [`MAX_COORDINATE_CM`].
    NotADistance(&'static str),
    /// The vertical bound is not below the moderate one.
    Order,
}

impl fmt::Display for SettingsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotADistance(what) => {
                let what = match *what {
                    "tolerance" => t("lab.setting_tolerance"),
                    "vertical reach bound" => t("lab.setting_vertical"),
                    "moderate reach bound" => t("lab.setting_moderate"),
                    other => other.to_owned(),
                };
                f.write_str(&t_with("lab.settings_not_a_distance", &[("what", &what)]))
            }
            Self::Order => f.write_str(&t("lab.settings_order")),
        }
    }
}

/// A number box's text as a value within ±`max`: written with a point or a comma (the reader's
/// locale), or the problem with it, as a file's field would have (the box is read as the
/// column is, only the decimal comma is taken too).
///
/// # Errors
/// The [`FieldProblem`] of the text.
pub fn box_value(text: &str, max: f32) -> Result<f32, FieldProblem> {
    let text = text.trim();
    let v = parse_number(text);
    if v.is_finite() {
        return if v.abs() > max {
            Err(FieldProblem::Implausible)
        } else {
            Ok(v)
        };
    }
    // Not a finite number: the file's reader says which problem (written with a point).
    bounded(&text.replace(',', ".").replace('\u{2212}', "-"), max)
}

/// The words for a change [`Notebook::undoable`] names, in the page's language ("planning
/// targets").
#[must_use]
pub fn change_words(what: &str) -> String {
    match what {
        "planning targets" => t("lab.change_planning_targets"),
        "replacing the rows" => t("lab.change_replacing_rows"),
        "a measured position" => t("lab.change_measured_position"),
        "deleting a row" => t("lab.change_deleting_row"),
        "clearing the rows" => t("lab.change_clearing_rows"),
        "importing a file" => t("lab.change_importing_file"),
        other => other.to_owned(),
    }
}

impl Settings {
    /// The thresholds from the three boxes' text (cm).
    ///
    /// # Errors
    /// [`SettingsError`] naming the box at fault.
    pub fn parse(tolerance: &str, vertical: &str, moderate: &str) -> Result<Self, SettingsError> {
        let distance = |text: &str, what: &'static str| {
            box_value(text, MAX_COORDINATE_CM)
                .ok()
                .filter(|v| *v >= 0.0)
                .ok_or(SettingsError::NotADistance(what))
        };
        let tolerance_cm = distance(tolerance, "tolerance")?;
        let vertical_max_cm = distance(vertical, "vertical reach bound")?;
        let moderate_max_cm = distance(moderate, "moderate reach bound")?;
        if vertical_max_cm >= moderate_max_cm {
            return Err(SettingsError::Order);
        }
        Ok(Self {
            tolerance_cm,
            classes: ReachClasses {
                vertical_max_cm,
                moderate_max_cm,
            },
        })
    }
}

/// Why an edit was refused; the notebook is as it was.
#[derive(Clone, Debug, PartialEq)]
pub enum EditError {
    /// No row at that place (it was deleted meanwhile).
    NoRow(usize),
    /// A typed coordinate that is not a usable number: the column, the text, the problem.
    Field {
        /// The column typed into.
        column: Column,
        /// The text as typed.
        text: String,
        /// What is wrong with it.
        problem: FieldProblem,
    },
}

impl fmt::Display for EditError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NoRow(i) => f.write_str(&t_with("lab.edit_no_row", &[("n", &(i + 1))])),
            Self::Field {
                column,
                text,
                problem,
            } => {
                // The column keeps its file name (actual_x_cm): it is the file's field.
                let column = column.name();
                let args: [(&str, &dyn fmt::Display); 2] =
                    [("column", &column), ("field", &shown(text))];
                let words = match problem {
                    FieldProblem::Empty => t_with("lab.field_empty", &args),
                    FieldProblem::NotANumber => t_with("lab.field_not_a_number", &args),
                    FieldProblem::NotFinite => t_with("lab.field_not_finite", &args),
                    FieldProblem::TooLarge => t_with("lab.field_too_large", &args),
                    FieldProblem::Implausible => t_with("lab.field_implausible", &args),
                    // Not a box's problems (a row number, a group): ik-core's words.
                    other => {
                        return Described {
                            problem: *other,
                            column,
                            field: text,
                            unit: "cm",
                            beyond: "",
                        }
                        .fmt(f);
                    }
                };
                f.write_str(&words)
            }
        }
    }
}

/// A point (cm) from three boxes' text, each read as a column of the file is (a finite number
/// within ±[`MAX_COORDINATE_CM`]).
///
/// # Errors
/// [`EditError::Field`] for the first box that is not a usable number.
pub fn point(text: [&str; 3], columns: [Column; 3]) -> Result<[f32; 3], EditError> {
    let mut v = [0.0; 3];
    for ((slot, column), t) in v.iter_mut().zip(columns).zip(text) {
        *slot = box_value(t, MAX_COORDINATE_CM).map_err(|problem| EditError::Field {
            column,
            text: t.to_owned(),
            problem,
        })?;
    }
    Ok(v)
}

/// What an import did: rows taken, rows refused (each with its line and column).
#[derive(Clone, Debug, PartialEq)]
pub struct Imported {
    /// Rows added to the notebook.
    pub loaded: usize,
    /// Rows refused, in file order.
    pub rejected: Vec<RowError>,
}

/// The experiment being worked on.
#[derive(Clone, Debug, PartialEq)]
pub struct Notebook {
    experiment: Experiment,
    /// Earlier states, newest last, each with the words for the change that followed it.
    undo: Vec<(Experiment, &'static str)>,
    /// The summaries' thresholds.
    pub settings: Settings,
}

impl Default for Notebook {
    fn default() -> Self {
        Self::new(Experiment::default())
    }
}

impl Notebook {
    /// A notebook on `experiment` (written back in the current file version), nothing to undo.
    #[must_use]
    pub fn new(mut experiment: Experiment) -> Self {
        experiment.version = EXPERIMENT_VERSION;
        Self {
            experiment,
            undo: Vec::new(),
            settings: Settings::default(),
        }
    }

    /// The experiment as it stands.
    #[must_use]
    pub const fn experiment(&self) -> &Experiment {
        &self.experiment
    }

    /// Its rows.
    #[must_use]
    pub fn rows(&self) -> &[Measurement] {
        &self.experiment.rows
    }

    /// What [`Notebook::undo`] would take back, in words.
    #[must_use]
    pub fn undoable(&self) -> Option<&'static str> {
        self.undo.last().map(|(_, what)| *what)
    }

    /// Takes the last change back; what it was, or `None` when there is nothing to undo.
    pub fn undo(&mut self) -> Option<&'static str> {
        let (before, what) = self.undo.pop()?;
        self.experiment = before;
        Some(what)
    }

    /// Applies `change` as one undoable step named `what`.
    fn change(&mut self, what: &'static str, change: impl FnOnce(&mut Experiment)) {
        let before = self.experiment.clone();
        change(&mut self.experiment);
        if self.experiment != before {
            if self.undo.len() == UNDO_DEPTH {
                self.undo.remove(0);
            }
            self.undo.push((before, what));
        }
    }

    /// The next row number: one past the largest.
    fn next_no(&self) -> u64 {
        self.experiment
            .rows
            .iter()
            .map(|m| m.no)
            .max()
            .map_or(1, |n| n.saturating_add(1))
    }

    /// Adds a planned row per target (cm), numbered on from the last row.
    pub fn plan(&mut self, targets: &[[f32; 3]]) {
        let first = self.next_no();
        self.change("planning targets", |e| {
            e.rows.extend(
                targets
                    .iter()
                    .zip(first..)
                    .map(|(&target_cm, no)| Measurement {
                        no,
                        target_cm,
                        actual_cm: None,
                        joints_deg: None,
                    }),
            );
        });
    }

    /// Replaces every row with `experiment`'s (the built-in example, a fresh start); undoable.
    pub fn replace(&mut self, experiment: Experiment) {
        self.change("replacing the rows", |e| {
            e.rows = experiment.rows;
        });
    }

    /// Sets row `index`'s measured position from the three boxes' text (cm); all three empty
    /// clears it (not measured).
    ///
    /// # Errors
    /// [`EditError`]: no such row, or a box that is not a usable number (the first such box);
    /// nothing changes then.
    pub fn set_actual(&mut self, index: usize, text: [&str; 3]) -> Result<(), EditError> {
        if index >= self.experiment.rows.len() {
            return Err(EditError::NoRow(index));
        }
        let actual = if text.iter().all(|t| t.trim().is_empty()) {
            None
        } else {
            Some(point(
                text,
                [Column::ActualX, Column::ActualY, Column::ActualZ],
            )?)
        };
        self.change("a measured position", |e| {
            e.rows[index].actual_cm = actual;
        });
        Ok(())
    }

    /// Records the joints commanded for row `index` (°, base first), when the arm was sent there.
    /// Part of running a row, not an edit of its own: it is no undo step.
    pub fn record_joints(&mut self, index: usize, joints_deg: [f32; 4]) {
        if let Some(m) = self.experiment.rows.get_mut(index)
            && joints_deg.iter().all(|v| v.is_finite())
        {
            m.joints_deg = Some(joints_deg);
        }
    }

    /// Deletes row `index`.
    ///
    /// # Errors
    /// [`EditError::NoRow`]; nothing changes then.
    pub fn delete(&mut self, index: usize) -> Result<(), EditError> {
        if index >= self.experiment.rows.len() {
            return Err(EditError::NoRow(index));
        }
        self.change("deleting a row", |e| {
            e.rows.remove(index);
        });
        Ok(())
    }

    /// Deletes every row.
    pub fn clear(&mut self) {
        self.change("clearing the rows", |e| e.rows.clear());
    }

    /// Reads a CSV file's rows into the notebook: `replace` drops the rows there first (one undo
    /// step either way). Bad rows are reported and left out; the good ones load.
    ///
    /// # Errors
    /// [`FileError`] when the file as a whole is unreadable (no header, a bad header, a newer
    /// version); nothing changes then.
    pub fn import(&mut self, text: &str, replace: bool) -> Result<Imported, FileError> {
        let import = read(text)?;
        let loaded = import.experiment.rows.len();
        self.change("importing a file", |e| {
            if replace {
                e.rows.clear();
            }
            e.rows.extend(import.experiment.rows);
        });
        Ok(Imported {
            loaded,
            rejected: import.rejected,
        })
    }

    /// The experiment as CSV text in the current file version: what export downloads and the
    /// browser's storage keeps; [`Notebook::import`] reads it back to the same rows.
    #[must_use]
    pub fn export(&self) -> String {
        lab::write(&self.experiment)
    }

    /// A notebook from what the browser's storage kept ([`Notebook::export`]'s text), and the
    /// rows that would not read (a storage damaged or written by hand).
    ///
    /// # Errors
    /// [`FileError`] when the text is no experiment at all.
    pub fn restore(text: &str) -> Result<(Self, Vec<RowError>), FileError> {
        let import = read(text)?;
        Ok((Self::new(import.experiment), import.rejected))
    }
}

#[cfg(test)]
mod tests;

#[cfg(test)]
mod boxes {
    use super::*;

    #[test]
    fn a_box_takes_a_decimal_comma_and_says_what_is_wrong_in_english() {
        assert_eq!(box_value(" 12,5 ", MAX_COORDINATE_CM), Ok(12.5));
        assert_eq!(box_value("-3.25", MAX_COORDINATE_CM), Ok(-3.25));
        assert_eq!(box_value("\u{2212}7", MAX_COORDINATE_CM), Ok(-7.0));
        assert_eq!(
            box_value("20000", MAX_COORDINATE_CM),
            Err(FieldProblem::Implausible)
        );
        assert_eq!(
            box_value("1e40", MAX_COORDINATE_CM),
            Err(FieldProblem::TooLarge)
        );
        assert_eq!(
            box_value("NaN", MAX_COORDINATE_CM),
            Err(FieldProblem::NotFinite)
        );
        assert_eq!(
            box_value("1,2.3", MAX_COORDINATE_CM),
            Err(FieldProblem::NotANumber)
        );
        assert_eq!(box_value(" ", MAX_COORDINATE_CM), Err(FieldProblem::Empty));
        let s = Settings::parse("0,5", "1,5", "8").unwrap();
        assert_eq!(s.tolerance_cm, 0.5);
        assert_eq!(s.classes.vertical_max_cm, 1.5);
        let e = point(
            ["1", "abc", "3"],
            [Column::ActualX, Column::ActualY, Column::ActualZ],
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "actual_y_cm = \"abc\" is not a number; give a number of cm, written like 12.5 or -3"
        );
        assert_eq!(
            Settings::parse("x", "1", "8").unwrap_err().to_string(),
            "the tolerance is not a distance; give a number of centimetres from 0, e.g. 1 or 0.5"
        );
        assert_eq!(change_words("deleting a row"), "deleting a row");
    }
}
