//! The guided lessons' state, plain (no DOM, tested on the host): the lessons the page ships
//! (`assets/lessons/`, in the index's order), a teacher's lesson read from a file or a URL, and
//! each student's progress — the step reached and the steps done per lesson — kept in the
//! browser's storage as a small versioned JSON record.
//!
//! The lessons themselves — their format, their checks, what a check may ask — are ik-core's
//! [`ik_core::lesson`]: the page builds a [`Situation`] from what it shows and asks the lesson.

use std::collections::BTreeMap;

use ik_core::lesson::{Lesson, LessonError, LessonIndex, MapMode, Situation};
use ik_core::{Arm, IkError, Joints, Solution, Solver, Target};
use serde::{Deserialize, Serialize};

use crate::i18n::t_with;

/// The shipped lessons' files, by id (the index gives the order).
const SHIPPED: [(&str, &str); 7] = [
    (
        "workspace-shell",
        include_str!("../../assets/lessons/workspace-shell.json"),
    ),
    (
        "joint-limits",
        include_str!("../../assets/lessons/joint-limits.json"),
    ),
    (
        "pitch-and-reach",
        include_str!("../../assets/lessons/pitch-and-reach.json"),
    ),
    (
        "elbow-branches",
        include_str!("../../assets/lessons/elbow-branches.json"),
    ),
    (
        "sensitivity",
        include_str!("../../assets/lessons/sensitivity.json"),
    ),
    (
        "servo-pulses",
        include_str!("../../assets/lessons/servo-pulses.json"),
    ),
    (
        "dexterity",
        include_str!("../../assets/lessons/dexterity.json"),
    ),
];

/// The shipped index.
const INDEX: &str = include_str!("../../assets/lessons/index.json");

/// The shipped lessons, in the index's order. A shipped file that does not read is a build
/// mistake the tests catch; it is left out rather than breaking the page.
#[must_use]
pub fn shipped() -> Vec<Lesson> {
    let Ok(index) = LessonIndex::from_json(INDEX) else {
        return Vec::new();
    };
    index
        .lessons
        .iter()
        .filter_map(|id| SHIPPED.iter().find(|(name, _)| name == id))
        .filter_map(|(_, text)| Lesson::from_json(text).ok())
        .collect()
}

/// A teacher's lesson file read, or why not (the reason with its line and column), in the page's
/// language around the reader's own (English) words.
///
/// # Errors
/// The reader's [`LessonError`], in words for the page.
pub fn read_teachers(text: &str, from: &str) -> Result<Lesson, String> {
    Lesson::from_json(text)
        .map_err(|e: LessonError| t_with("lessons.not_a_lesson", &[("from", &from), ("why", &e)]))
}

/// What the page is showing, as a lesson's check sees it: `solved` is the page's own solve of
/// the target, near the pose the arm is in (`near`), so a branch the check asks about is the one
/// on screen.
#[must_use]
pub fn situation(arm: &Arm, target: Target, near: &Joints, map: MapMode) -> Situation {
    let solved: Result<Solution, IkError> = Solver::new(arm).solve_near(target, near);
    Situation::new(*arm, target, solved).with_map(map)
}

/// The storage record's version.
pub const PROGRESS_VERSION: u32 = 1;

/// One lesson's progress.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct LessonProgress {
    /// The step shown (0-based).
    pub step: usize,
    /// The steps passed.
    pub done: Vec<usize>,
}

/// A student's progress over every lesson, as kept in the browser.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Progress {
    /// [`PROGRESS_VERSION`].
    pub version: u32,
    /// The lesson open last, by id.
    pub current: Option<String>,
    /// Per lesson id.
    pub lessons: BTreeMap<String, LessonProgress>,
}

impl Default for Progress {
    fn default() -> Self {
        Self {
            version: PROGRESS_VERSION,
            current: None,
            lessons: BTreeMap::new(),
        }
    }
}

impl Progress {
    /// The record as kept; a record that does not read (or of another version) is `Err`, with the
    /// reason, and the page starts afresh without overwriting it.
    ///
    /// # Errors
    /// The reason in words.
    pub fn restore(text: &str) -> Result<Self, String> {
        let p: Self = serde_json::from_str(text)
            .map_err(|e| t_with("lessons.progress_unreadable", &[("why", &e)]))?;
        if p.version != PROGRESS_VERSION {
            return Err(t_with(
                "lessons.progress_version",
                &[("version", &p.version), ("reads", &PROGRESS_VERSION)],
            ));
        }
        Ok(p)
    }

    /// The text kept.
    #[must_use]
    pub fn to_text(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }

    /// `lesson`'s progress (a fresh one when none is kept).
    #[must_use]
    pub fn of(&self, lesson: &str) -> LessonProgress {
        self.lessons.get(lesson).cloned().unwrap_or_default()
    }

    /// Shows `step` of `lesson` (of `steps` steps) from now on.
    pub fn go_to(&mut self, lesson: &str, step: usize, steps: usize) {
        self.current = Some(lesson.to_owned());
        let p = self.lessons.entry(lesson.to_owned()).or_default();
        p.step = step.min(steps.saturating_sub(1));
    }

    /// Records `step` of `lesson` as passed.
    pub fn pass(&mut self, lesson: &str, step: usize) {
        let p = self.lessons.entry(lesson.to_owned()).or_default();
        if !p.done.contains(&step) {
            p.done.push(step);
            p.done.sort_unstable();
        }
    }

    /// How many of `steps` steps of `lesson` are passed.
    #[must_use]
    pub fn passed(&self, lesson: &str, steps: usize) -> usize {
        self.lessons
            .get(lesson)
            .map_or(0, |p| p.done.iter().filter(|&&s| s < steps).count())
    }

    /// Forgets `lesson`'s progress.
    pub fn reset(&mut self, lesson: &str) {
        self.lessons.remove(lesson);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ik_core::PitchPolicy;

    #[test]
    fn every_shipped_lesson_is_in_the_page_in_the_index_order() {
        let lessons = shipped();
        let index = LessonIndex::from_json(INDEX).unwrap();
        assert_eq!(
            lessons.iter().map(|l| l.id.as_str()).collect::<Vec<_>>(),
            index.lessons.iter().map(String::as_str).collect::<Vec<_>>()
        );
        assert!(lessons.len() >= 6);
        // The embedded list names every file the index does.
        for id in &index.lessons {
            assert!(SHIPPED.iter().any(|(n, _)| n == id), "{id} is not embedded");
        }
    }

    /// Every text of a lesson, each named by where it is (`step 2 hint`).
    fn texts(lesson: &Lesson) -> Vec<(String, &ik_core::lesson::Text)> {
        let mut all = vec![("title".to_owned(), &lesson.title)];
        all.extend(lesson.summary.iter().map(|t| ("summary".to_owned(), t)));
        for (i, s) in lesson.steps.iter().enumerate() {
            let n = i + 1;
            all.push((format!("step {n} explanation"), &s.explanation));
            all.push((format!("step {n} task"), &s.task));
            all.push((format!("step {n} hint"), &s.hint));
            if let Some(q) = &s.question {
                all.push((format!("step {n} question prompt"), &q.prompt));
                for c in &q.choices {
                    all.push((format!("step {n} choice {:?}", c.id), &c.text));
                }
            }
        }
        all
    }

    /// The page's languages besides English that `text` lacks.
    fn lacking(text: &ik_core::lesson::Text) -> Vec<&'static str> {
        crate::i18n::Language::ALL
            .iter()
            .map(|l| l.code())
            .filter(|&code| code != "en" && !text.languages().any(|have| have == code))
            .collect()
    }

    #[test]
    fn every_shipped_lesson_has_every_text_in_every_language_of_the_page() {
        let mut faults = Vec::new();
        for (name, json) in SHIPPED {
            let lesson = Lesson::from_json(json)
                .unwrap_or_else(|e| panic!("{name}.json does not read: {e}"));
            let texts = texts(&lesson);
            assert!(texts.len() > 4, "{name}: only {} texts found", texts.len());
            for (place, text) in texts {
                let missing = lacking(text);
                if !missing.is_empty() {
                    faults.push(format!("{name}.json, {place}: no {}", missing.join(", ")));
                }
                for code in ["id", "es"] {
                    // Numbers and unit symbols ("1500 µs") read the same in every language.
                    let words = text
                        .en()
                        .split_whitespace()
                        .any(|w| w.chars().filter(|c| c.is_alphabetic()).count() > 2);
                    if words && !missing.contains(&code) && text.get(code) == text.en() {
                        faults.push(format!(
                            "{name}.json, {place}: the {code} text is the English one"
                        ));
                    }
                }
            }
        }
        assert!(
            faults.is_empty(),
            "shipped lessons lacking a language:\n{}",
            faults.join("\n")
        );
        // The check itself finds a text in one language only.
        let plain = Lesson::from_json(
            r#"{"format": "reachlab lesson", "version": 1, "id": "x",
                "title": {"en": "T", "id": "J", "es": "T2"},
                "steps": [{"explanation": "e", "task": {"en": "t", "es": "t"}, "hint": "h",
                           "check": {"quantity": "reachable", "is": true}}]}"#,
        )
        .unwrap();
        let found: Vec<_> = texts(&plain)
            .into_iter()
            .map(|(place, t)| (place, lacking(t)))
            .filter(|(_, l)| !l.is_empty())
            .collect();
        assert_eq!(
            found,
            vec![
                ("step 1 explanation".to_owned(), vec!["id", "es"]),
                ("step 1 task".to_owned(), vec!["id"]),
                ("step 1 hint".to_owned(), vec!["id", "es"]),
            ]
        );
    }

    #[test]
    fn a_bad_teachers_file_says_where_and_keeps_nothing() {
        let e = read_teachers("{\n  \"format\": \"reachlab lesson\",\n  \"version\": 1,\n  \"id\": \"x\",\n  \"title\": \"T\",\n  \"steps\": [ { \"explanation\": \"e\", \"task\": \"t\", \"hint\": \"h\", \"check\": { \"quantity\": \"no_such\", \"is\": true } } ]\n}", "my.json").unwrap_err();
        assert!(e.contains("my.json") && e.contains("line 6"), "{e}");
        assert!(e.contains("no_such"), "{e}");
        let e = read_teachers("not json", "x.json").unwrap_err();
        assert!(e.contains("line 1"), "{e}");
    }

    #[test]
    fn the_situation_is_what_the_page_solves() {
        let arm = Arm::paper();
        let target = Target::new(20.0, 0.0, 15.0).with_pitch(PitchPolicy::auto());
        let s = situation(&arm, target, &arm.home.joints, MapMode::Dexterity);
        assert_eq!(s.map, MapMode::Dexterity);
        let page = arm.solve_near(target, &arm.home.joints).unwrap();
        assert_eq!(s.solved.as_ref().unwrap().joints, page.joints);
        let far = Target::new(60.0, 0.0, 15.0);
        assert!(
            situation(&arm, far, &arm.home.joints, MapMode::Sensitivity)
                .solved
                .is_err()
        );
    }

    #[test]
    fn progress_is_kept_and_a_damaged_record_is_refused_not_trusted() {
        let mut p = Progress::default();
        p.go_to("joint-limits", 2, 3);
        p.pass("joint-limits", 0);
        p.pass("joint-limits", 0);
        p.pass("joint-limits", 1);
        p.go_to("joint-limits", 9, 3);
        assert_eq!(p.of("joint-limits").step, 2, "clamped to the last step");
        assert_eq!(p.passed("joint-limits", 3), 2);
        let back = Progress::restore(&p.to_text()).unwrap();
        assert_eq!(back, p);
        assert!(
            Progress::restore("{\"version\": 7, \"current\": null, \"lessons\": {}}")
                .unwrap_err()
                .contains("version 7")
        );
        assert!(Progress::restore("{ broken").is_err());
        p.reset("joint-limits");
        assert_eq!(p.passed("joint-limits", 3), 0);
    }
}
