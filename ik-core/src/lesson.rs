//! Guided lessons: short steps of explanation, a task, a check and a hint, written as data.
//!
//! The page shows them, the CLI validates them (`reachlab lesson check`), and the tests prove
//! every shipped one can be completed — all from this one reader and one checker, so a lesson
//! behaves the same wherever it runs. A lesson is a JSON file a teacher writes without Rust
//! (`docs/LESSONS.md`); its checks are predicates over named quantities of the page's state
//! ([`Situation`]) combined with `all`, `any` and `not`, never a script, so a file from the web
//! can only ask questions, not run anything.
//!
//! - [`file`]: the file format, read into a [`Lesson`]; a mistake is a [`LessonError`] with its
//!   line and column.
//! - [`check`]: the predicate tree ([`Check`]) and its outcome ([`CheckResult`], and on a fail the
//!   [`Miss`]: which part and why).
//! - [`quantity`]: every quantity a check may name, its unit and meaning ([`QUANTITIES`]).
//! - [`situation`]: the page's state, and the quantities ik-core computes from it on demand
//!   (reachability at another pitch, in-limit branches, pitch range, sensitivity, pulses).
//! - [`text`]: text in English and optionally other languages.
//!
//! ```
//! use ik_core::lesson::{Lesson, Situation};
//! use ik_core::{Arm, PitchPolicy, Target};
//!
//! let lesson = Lesson::from_json(r#"{
//!   "format": "reachlab lesson", "version": 1, "id": "down", "title": "Straight down",
//!   "steps": [{
//!     "explanation": "The tool can point straight down at the table.",
//!     "task": "Put the target where the arm reaches it pointing straight down.",
//!     "hint": "Try a spot on the table about 20 cm in front of the base.",
//!     "check": { "quantity": "reachable_at_pitch", "pitch_deg": -90, "is": true }
//!   }]
//! }"#).unwrap();
//! let arm = Arm::paper();
//! let target = Target::new(20.0, 0.0, 3.0).with_pitch(PitchPolicy::auto());
//! let situation = Situation::new(arm, target, arm.solve(target));
//! assert!(lesson.check(0, &situation).passed);
//! let far = Target::new(40.0, 0.0, 3.0);
//! let result = lesson.check(0, &Situation::new(arm, far, arm.solve(far)));
//! assert!(!result.passed);
//! println!("{}", result.miss.unwrap()); // reachable_at_pitch (pitch -90°) is false; wanted …
//! ```

pub mod check;
pub mod file;
pub mod quantity;
pub mod situation;
pub mod text;

#[cfg(test)]
mod reader_tests;
#[cfg(test)]
mod tests;

pub use check::{Check, CheckResult, Comparison, Miss, Test};
pub use file::{
    Choice, LESSON_FILE_VERSION, LESSON_FORMAT, Lesson, LessonError, LessonIndex, LimitSetting,
    PitchSetting, Question, Setup, Step,
};
pub use quantity::{Kind, QUANTITIES, Quantity, QuantityInfo, Unit};
pub use situation::{MapMode, Situation, Value};
pub use text::Text;
