//! The accuracy lab's state, as plain data (no DOM, tested on the host): the experiment a person
//! plans, runs and measures in the page, on ik-core's [`ik_core::lab`] — the code `reachlab stats`
//! and `reachlab plot` run, so the page and the CLI give the same numbers and the same figures.
//!
//! - [`plan`]: the targets an experiment starts from — the paper's ten, a grid over a region
//!   (only what the arm reaches), one typed target;
//! - [`notebook`]: the experiment being worked on — rows planned, run, measured, edited, deleted,
//!   every change undoable; the reach classes and the tolerance the summaries use; CSV import
//!   (bad rows with line and column, good rows kept) and export in the versioned file format.
//!
//! - [`calibration`]: the measured rows fitted by ik-core's calibration, and the corrected
//!   configuration a device is written (only a fit made on its own arm).
//!
//! The page keeps the notebook in the browser's storage after every change
//! (`ui/lab`), so nothing typed is lost on a reload.

pub mod calibration;
pub mod notebook;
pub mod plan;

pub use notebook::{
    EditError, Imported, Notebook, Settings, SettingsError, box_value, change_words, point,
};
pub use plan::{Grid, GridError, PAPER_TABLE_I};
