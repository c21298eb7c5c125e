//! `reachlab lesson check FILE.json`: read a lesson file with the page's own reader and list its
//! steps, so a teacher can check a lesson before handing it out. A bad file exits 2 with the
//! reason and its line and column.

use std::path::Path;

use ik_core::lesson::{Lesson, LessonError};
use serde::Serialize;

use crate::args::{LessonCheckArgs, LessonCommand};
use crate::csv::{FileKind, read_bounded};
use crate::output::{EXIT_OK, Failure, Out};

/// Largest lesson file read (bytes): a lesson is a few KB of JSON.
pub const MAX_LESSON_FILE_BYTES: u64 = 1_000_000;

#[derive(Serialize)]
struct StepJson<'a> {
    task: &'a str,
    check: String,
    question: Option<&'a str>,
    choices: Vec<&'a str>,
}

#[derive(Serialize)]
struct LessonJson<'a> {
    id: &'a str,
    title: &'a str,
    languages: Vec<&'a str>,
    steps: Vec<StepJson<'a>>,
}

/// The text of `path` (`-` for stdin), at most [`MAX_LESSON_FILE_BYTES`].
fn read(path: &Path) -> Result<String, Failure> {
    read_bounded(
        path,
        &FileKind {
            noun: "lesson",
            examples: "assets/lessons/",
            too_large: "bad_lesson_file",
            max_bytes: MAX_LESSON_FILE_BYTES,
        },
    )
}

/// A lesson error as a failure: exit 2, the sentence, and the line and column where it has one.
fn failure(e: &LessonError, shown: &str) -> Failure {
    let mut f = Failure::new(e.code(), format!("{shown}: {e}")).with("file", shown);
    if let Some((line, column)) = e.position() {
        f = f.with("line", line).with("column", column);
    }
    f
}

/// `reachlab lesson …`.
pub fn run(command: &LessonCommand, json: bool) -> Result<u8, Failure> {
    match command {
        LessonCommand::Check(a) => check(a, json),
    }
}

/// Every language any of the lesson's texts has besides English.
fn languages(lesson: &Lesson) -> Vec<&str> {
    let mut all: Vec<&str> = lesson.title.languages().collect();
    for s in &lesson.steps {
        for t in [&s.explanation, &s.task, &s.hint] {
            all.extend(t.languages());
        }
    }
    all.sort_unstable();
    all.dedup();
    all
}

fn check(args: &LessonCheckArgs, json: bool) -> Result<u8, Failure> {
    let shown = args.file.display().to_string();
    let text = read(&args.file)?;
    let lesson = Lesson::from_json(&text).map_err(|e| failure(&e, &shown))?;
    let mut out = Out::new();
    if json {
        let steps = lesson
            .steps
            .iter()
            .map(|s| StepJson {
                task: s.task.en(),
                check: s.check.describe(),
                question: s.question.as_ref().map(|q| q.prompt.en()),
                choices: s
                    .question
                    .iter()
                    .flat_map(|q| &q.choices)
                    .map(|c| c.id.as_str())
                    .collect(),
            })
            .collect();
        out.json(&LessonJson {
            id: &lesson.id,
            title: lesson.title.en(),
            languages: languages(&lesson),
            steps,
        })?;
    } else {
        let n = lesson.steps.len();
        out.line(format_args!(
            "{shown}: lesson \"{}\", \"{}\", {n} step{}: loads",
            lesson.id,
            lesson.title,
            if n == 1 { "" } else { "s" }
        ))?;
        let langs = languages(&lesson);
        if !langs.is_empty() {
            out.line(format_args!(
                "languages besides English: {}",
                langs.join(", ")
            ))?;
        }
        for (i, s) in lesson.steps.iter().enumerate() {
            out.line(format_args!("{}. {}", i + 1, s.task))?;
            if let Some(q) = &s.question {
                let ids: Vec<&str> = q.choices.iter().map(|c| c.id.as_str()).collect();
                out.line(format_args!(
                    "   question: {} [{}]",
                    q.prompt,
                    ids.join(", ")
                ))?;
            }
            out.line(format_args!("   check: {}", s.check.describe()))?;
        }
    }
    out.finish()?;
    Ok(EXIT_OK)
}
