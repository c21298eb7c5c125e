//! The accuracy lab: the paper's experiment as data, its statistics and its figures — the one
//! implementation that `reachlab stats` / `reachlab plot` and the page (compiled to wasm32) share.
//!
//! - [`data`]: the data set — rows of `no`, a target, the tip as measured (or not yet) and the
//!   joints commanded — and the rules one row must meet, field by field;
//! - [`file`](mod@file): the data set as CSV text in the paper's Table I format (read by header, in any
//!   column order; a bad row reported with its line and column while the good ones load), versioned,
//!   written back so that export → import → export gives the same bytes;
//! - [`stats`]: the error per row (Table II), summaries by reach class (Table IV-style) and the
//!   least-squares trend of error against horizontal reach (Figure 3), on [`crate::metrics`];
//! - [`commanded`]: each measured row with the joints it was commanded (recorded, or solved);
//! - [`predicted`]: the error model's distribution of each row's error (Monte Carlo), the band
//!   Figure 3 draws against the measured points;
//! - [`figure`]: Figures 2 and 3 and the error per axis, as SVG text (plotters' SVG backend).
//!
//! Text in, text out: nothing here touches a file, a clock or a thread, so the same code runs in
//! the CLI and in the browser, and the same input gives the same bytes on both. Centimetres and
//! degrees throughout, as a person reads the paper's tables.

pub mod commanded;
pub mod data;
pub mod field;
pub mod figure;
pub mod file;
pub mod predicted;
pub mod stats;

pub use commanded::{Commanded, Observation, Skipped, observations};
pub use data::{Column, Columns, Experiment, HeaderError, Measurement, RowProblem};
pub use field::{FieldProblem, shown};
pub use figure::{FigureError, FigureKind};
pub use file::{EXPERIMENT_VERSION, FileError, Import, RowError, read, write};
pub use predicted::{RowPrediction, predict};
pub use stats::{Assessed, Summaries, Tally, Trend, assess, summarize, trend};
