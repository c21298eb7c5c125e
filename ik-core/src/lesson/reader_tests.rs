//! The reader's refusals (each with its line, column and reason) and the checker's logic.

use std::format;
use std::string::{String, ToString};
use std::vec;

use super::*;
use crate::{Arm, Target};

/// A one-step lesson whose step's `check` is `check` (written on line 9), and `extra` step
/// fields before it.
fn lesson_with(extra: &str, check: &str) -> String {
    format!(
        r#"{{
  "format": "reachlab lesson",
  "version": 1,
  "id": "t",
  "title": "T",
  "steps": [{{
    "explanation": "E", "task": "T", "hint": "H",{extra}
    "check":
      {check}
  }}]
}}"#
    )
}

/// The error's line, column and message.
fn refusal(text: &str) -> (usize, usize, String) {
    match Lesson::from_json(text) {
        Err(LessonError::Syntax {
            line,
            column,
            message,
        }) => (line, column, message),
        other => panic!("expected a syntax error, got {other:?}"),
    }
}

#[test]
fn bad_json_is_refused_at_its_line_and_column() {
    let text = lesson_with("", r#"{ "quantity": "reachable" "is": true }"#);
    let (line, column, message) = refusal(&text);
    assert_eq!((line, column), (9, 33), "{message}");
    assert!(message.contains("expected `,` or `}`"), "{message}");
    let e = Lesson::from_json(&text).unwrap_err();
    assert!(
        e.to_string().starts_with("lesson file line 9, column 33: "),
        "{e}"
    );
    assert_eq!(e.position(), Some((9, 33)));
}

#[test]
fn an_unknown_quantity_is_refused_where_its_name_is_written() {
    // Column 33 is the end of "target.w_cm", not of its comparison (49): a teacher is sent to
    // the name, even when the comparison spans lines.
    let text = lesson_with("", r#"{ "quantity": "target.w_cm", "at_most": 3 }"#);
    let (line, column, message) = refusal(&text);
    assert_eq!((line, column), (9, 33));
    assert!(
        message.contains("unknown quantity \"target.w_cm\""),
        "{message}"
    );
    // It offers the names that share the first part.
    assert!(
        message.contains("target.x_cm, target.y_cm, target.z_cm"),
        "{message}"
    );
    let text = lesson_with("", r#"{ "quantity": "wobble", "is": true }"#);
    assert!(refusal(&text).2.contains("docs/LESSONS.md"));
}

#[test]
fn a_test_that_does_not_fit_its_quantity_is_refused() {
    for (check, says) in [
        (
            r#"{ "quantity": "reachable", "at_least": 3 }"#,
            "use \"is\": true",
        ),
        (
            r#"{ "quantity": "target.x_cm", "is": true }"#,
            "with numbers",
        ),
        (
            r#"{ "quantity": "branch", "is": "sideways" }"#,
            "\"sideways\" is not a value",
        ),
        (
            r#"{ "quantity": "map", "one_of": [] }"#,
            "\"one_of\" is empty",
        ),
        (
            r#"{ "quantity": "target.x_cm", "between": [5, 1] }"#,
            "reversed",
        ),
        (
            r#"{ "quantity": "target.x_cm", "at_least": 1, "at_most": 5 }"#,
            "two tests",
        ),
        (r#"{ "quantity": "target.x_cm" }"#, "has no test"),
        (r#"{ "is": true }"#, "no \"quantity\""),
        (
            r#"{ "quantity": "reachable", "is": true, "tolerance": 1 }"#,
            "not a number",
        ),
        (
            r#"{ "quantity": "reachable_at_pitch", "is": true }"#,
            "needs \"pitch_deg\"",
        ),
        (
            r#"{ "quantity": "reachable", "pitch_deg": 0, "is": true }"#,
            "takes no \"pitch_deg\"",
        ),
        (
            r#"{ "quantity": "target.x_cm", "same_as": "reachable" }"#,
            "one kind and unit",
        ),
        (
            r#"{ "quantity": "reachable", "is": true, "colour": 1 }"#,
            "unknown key \"colour\"",
        ),
        (r#"{ "all": [] }"#, "\"all\" is empty"),
        (
            r#"{ "all": [{ "quantity": "reachable", "is": true }], "not": {} }"#,
            "stand alone",
        ),
    ] {
        let (line, _, message) = refusal(&lesson_with("", check));
        assert_eq!(line, 9, "{check}: {message}");
        assert!(message.contains(says), "{check}: {message}");
    }
    // An operand of the wrong JSON type is refused where it stands.
    let (line, column, message) = refusal(&lesson_with(
        "",
        r#"{ "quantity": "target.x_cm", "at_least": "far" }"#,
    ));
    assert_eq!((line, column), (9, 52), "{message}");
    assert!(
        message.contains("invalid type: string \"far\""),
        "{message}"
    );
}

#[test]
fn bad_tolerances_are_refused() {
    let negative = r#"{ "quantity": "target.x_cm", "equals": 3, "tolerance": -1 }"#;
    let (line, column, message) = refusal(&lesson_with("", negative));
    assert_eq!((line, column), (9, 65));
    assert!(
        message.contains("\"tolerance\" -1 is not usable"),
        "{message}"
    );
    // JSON has no NaN or infinity: writing one is a syntax error at its place.
    let nan = r#"{ "quantity": "target.x_cm", "equals": 3, "tolerance": NaN }"#;
    let (line, column, message) = refusal(&lesson_with("", nan));
    assert_eq!((line, column), (9, 62), "{message}");
    assert!(message.contains("expected value"), "{message}");
    let huge = r#"{ "quantity": "target.x_cm", "equals": 3, "tolerance": 1e400 }"#;
    assert!(refusal(&lesson_with("", huge)).2.contains("out of range"));
    let wide = r#"{ "quantity": "target.x_cm", "equals": 3, "tolerance": 1e9 }"#;
    assert!(refusal(&lesson_with("", wide)).2.contains("up to 10000"));
}

#[test]
fn text_needs_english() {
    let text = r#"{
  "format": "reachlab lesson", "version": 1, "id": "t",
  "title": { "id": "Ruang kerja" },
  "steps": []
}"#;
    let (line, column, message) = refusal(text);
    assert_eq!((line, column), (3, 34));
    assert!(message.contains("has no English"), "{message}");
    let empty = text.replace(r#"{ "id": "Ruang kerja" }"#, r#""  ""#);
    assert!(refusal(&empty).2.contains("empty"));
    let bad_code = text.replace(r#""id": "Ruang kerja""#, r#""en": "W", "English": "W""#);
    assert!(refusal(&bad_code).2.contains("not a language code"));
    // English and Indonesian: each language, English for any other.
    let both = lesson_with("", r#"{ "quantity": "reachable", "is": true }"#).replace(
        r#""title": "T""#,
        r#""title": { "en": "The workspace", "id": "Ruang kerja" }"#,
    );
    let lesson = Lesson::from_json(&both).unwrap();
    assert_eq!(lesson.title.get("id"), "Ruang kerja");
    assert_eq!(lesson.title.get("en"), "The workspace");
    assert_eq!(lesson.title.get("de"), "The workspace");
    assert_eq!(
        lesson.title.languages().collect::<std::vec::Vec<_>>(),
        ["id"]
    );
}

#[test]
fn the_format_and_version_are_read_first() {
    let good = lesson_with("", r#"{ "quantity": "reachable", "is": true }"#);
    // A newer version is refused for its version, at its place, even with fields this build
    // does not know.
    let newer = good
        .replace(r#""version": 1"#, r#""version": 2"#)
        .replace(r#""id": "t","#, r#""id": "t", "sound": "bell","#);
    let e = Lesson::from_json(&newer).unwrap_err();
    assert_eq!(
        e,
        LessonError::NewerVersion {
            found: 2,
            line: 3,
            column: 14
        }
    );
    assert!(e.to_string().contains("update reachlab"), "{e}");
    let zero = good.replace(r#""version": 1"#, r#""version": 0"#);
    assert!(refusal(&zero).2.contains("write \"version\": 1"));
    let program = good.replace("reachlab lesson", "reachlab program");
    assert_eq!(
        Lesson::from_json(&program),
        Err(LessonError::NotALesson {
            found: Some("reachlab program".to_string()),
            expected: LESSON_FORMAT
        })
    );
    let missing = good.replace(r#""format": "reachlab lesson","#, "");
    assert!(matches!(
        Lesson::from_json(&missing),
        Err(LessonError::NotALesson { found: None, .. })
    ));
    // A byte-order mark is fine; an unknown field is not.
    assert!(Lesson::from_json(&format!("\u{feff}{good}")).is_ok());
    let unknown = good.replace(r#""hint": "H","#, r#""hint": "H", "hints": "H","#);
    assert!(refusal(&unknown).2.contains("unknown field `hints`"));
}

#[test]
fn answers_must_be_among_the_question_choices() {
    let question = r#"
    "question": { "prompt": "Which?", "choices": [
      { "id": "a", "text": "A" }, { "id": "b", "text": "B" } ] },"#;
    let ok = lesson_with(question, r#"{ "quantity": "answer", "is": "b" }"#);
    let lesson = Lesson::from_json(&ok).unwrap();
    let s = Situation::solve(Arm::paper(), Target::new(20.0, 0.0, 5.0));
    assert!(lesson.check(0, &s.clone().with_answer("b")).passed);
    let r = lesson.check(0, &s.clone().with_answer("a"));
    assert_eq!(
        r.miss.unwrap().reason,
        "answer is \"a\"; wanted answer \"b\""
    );
    assert!(!lesson.check(0, &s).passed, "nothing picked is no answer");
    let stray = lesson_with(question, r#"{ "quantity": "answer", "is": "c" }"#);
    let (line, _, message) = refusal(&stray);
    assert_eq!(line, 12, "the end of the step");
    assert!(message.contains("not a choice"), "{message}");
    let none = lesson_with("", r#"{ "quantity": "answer", "is": "a" }"#);
    assert!(refusal(&none).2.contains("has no \"question\""));
    let twice = question.replace(r#""id": "b""#, r#""id": "a""#);
    let twice = lesson_with(&twice, r#"{ "quantity": "answer", "is": "a" }"#);
    assert!(refusal(&twice).2.contains("given twice"));
}

#[test]
fn setups_are_checked_and_applied() {
    let setup = r#"
    "setup": { "target_cm": [20, 0, 15], "pitch": -90, "limits_deg": { "elbow": [-30, 30] },
               "map": "dexterity" },"#;
    let lesson = Lesson::from_json(&lesson_with(
        setup,
        r#"{ "quantity": "reachable", "is": true }"#,
    ))
    .unwrap();
    let s = &lesson.steps[0].setup;
    assert_eq!(s.map, Some(MapMode::Dexterity));
    let arm = s.arm(&Arm::paper());
    assert_eq!(
        arm.limit(crate::Joint::Elbow),
        crate::JointLimit::from_degrees(-30.0, 30.0)
    );
    let t = s.target(Target::new(0.0, 0.0, 0.0));
    assert_eq!((t.x, t.y, t.z), (20.0, 0.0, 15.0));
    assert_eq!(t.pitch, crate::PitchPolicy::fixed_degrees(-90.0));
    for (bad, says) in [
        (r#""limits_deg": { "knee": [0, 1] }"#, "not a joint"),
        (r#""limits_deg": { "elbow": [30, -30] }"#, "min first"),
        (r#""map": "heat""#, "not one of the page's maps"),
        (r#""pitch": "down""#, "not a pitch"),
        (r#""target_cm": [1e30, 0, 0]"#, "not a target"),
    ] {
        let text = lesson_with(
            &format!("\n    \"setup\": {{ {bad} }},"),
            r#"{ "quantity": "reachable", "is": true }"#,
        );
        let (line, _, message) = refusal(&text);
        assert_eq!(line, 8, "{bad}: {message}");
        assert!(message.contains(says), "{bad}: {message}");
    }
}

fn check(json: &str) -> Check {
    serde_json::from_str(json).unwrap()
}

#[test]
fn all_any_and_not_say_which_part_failed() {
    let near = Situation::solve(Arm::paper(), Target::new(20.0, 0.0, 5.0));
    let far = Situation::solve(Arm::paper(), Target::new(40.0, 0.0, 5.0));
    let c = check(
        r#"{ "all": [ { "quantity": "target.z_cm", "at_most": 10 },
                     { "any": [ { "quantity": "reachable", "is": true },
                                { "quantity": "failure", "is": "too_close" } ] } ] }"#,
    );
    assert!(c.evaluate(&near).passed);
    let miss = c.evaluate(&far).miss.unwrap();
    assert_eq!(miss.path, vec![1]);
    assert_eq!(
        miss.reason,
        "none of these holds: reachable is false; wanted reachable true; or failure is \"out_of_reach\"; wanted failure \"too_close\""
    );
    let not = check(r#"{ "not": { "quantity": "reachable", "is": true } }"#);
    assert!(not.evaluate(&far).passed);
    assert_eq!(
        not.evaluate(&near).miss.unwrap().reason,
        "wanted the opposite of: reachable true"
    );
    // A number with a tolerance; a value the situation lacks fails and says why.
    let x = check(r#"{ "quantity": "target.x_cm", "equals": 20.4, "tolerance": 0.5 }"#);
    assert!(x.evaluate(&near).passed);
    let x = check(r#"{ "quantity": "target.x_cm", "equals": 20.6, "tolerance": 0.5 }"#);
    assert_eq!(
        x.evaluate(&near).miss.unwrap().reason,
        "target.x_cm is 20.0 cm; wanted target.x_cm equal to 20.6 cm (± 0.5 cm)"
    );
    let elbow = check(r#"{ "quantity": "joints.elbow_deg", "at_least": -90 }"#);
    assert!(elbow.evaluate(&near).passed);
    assert!(
        elbow
            .evaluate(&far)
            .miss
            .unwrap()
            .reason
            .contains("has no value")
    );
    // A step the lesson lacks fails, saying so.
    let lesson = Lesson::from_json(&lesson_with(
        "",
        r#"{ "quantity": "reachable", "is": true }"#,
    ))
    .unwrap();
    assert!(lesson.check(0, &near).passed);
    assert_eq!(
        lesson.check(3, &near).miss.unwrap().reason,
        "lesson \"t\" has steps 1 to 1, not 4"
    );
}

#[test]
fn derived_quantities_are_ik_cores() {
    let arm = Arm::paper();
    let t = Target::new(30.0, 0.0, 5.0);
    let s = Situation::solve(arm, t);
    let solution = arm.solve(t).unwrap();
    let n = |name: &str, pitch: Option<f32>| match s.value(&Quantity::parse(name, pitch).unwrap()) {
        Value::Number(v) => v,
        other => panic!("{name}: {other:?}"),
    };
    let expected_branches = arm.solutions(t).unwrap().in_limits().count();
    assert_eq!(n("in_limit_branches", None), expected_branches as f64);
    let width = crate::Solver::new(&arm)
        .pitch_set([30.0, 0.0, 5.0])
        .unwrap()
        .width();
    assert!((n("pitch_range_deg", None) - f64::from(width.to_degrees())).abs() < 1e-3);
    let sens = arm.sensitivity(&solution.joints).combined;
    assert_eq!(n("sensitivity_cm_per_deg", None), f64::from(sens));
    let pulses = arm.pulses_us(&solution.joints).unwrap();
    assert_eq!(n("pulse_us.shoulder", None), f64::from(pulses[1]));
    assert!((n("distance.shoulder_cm", None) - 30.594).abs() < 1e-3);
    assert_eq!(n("reach.max_cm", None), 36.5);
    assert_eq!(n("limits.elbow.span_deg", None).round(), 180.0);
    assert_eq!(
        s.value(&Quantity::parse("reachable_at_pitch", Some(0.0)).unwrap()),
        Value::Flag(true)
    );
    assert_eq!(
        s.value(&Quantity::parse("reachable_at_pitch", Some(-90.0)).unwrap()),
        Value::Flag(false)
    );
}

#[test]
fn every_quantity_in_the_table_parses_and_is_documented() {
    let docs = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/LESSONS.md"))
        .unwrap();
    for row in QUANTITIES {
        assert!(
            docs.contains(&format!("`{}`", row.name)),
            "docs/LESSONS.md lacks {}",
            row.name
        );
        let name = row.name.replace("<joint>", "wrist_pitch");
        let pitch = (name == "reachable_at_pitch").then_some(-90.0);
        let q = Quantity::parse(&name, pitch).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(q.kind(), row.kind, "{name}");
        if pitch.is_none() {
            assert_eq!(q.name(), name);
        }
    }
    assert!(
        Quantity::parse("joints.gripper_deg", None).is_err(),
        "only the four solved joints"
    );
}

#[test]
fn the_docs_example_lesson_loads_and_checks() {
    let docs = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/LESSONS.md"))
        .unwrap();
    let start = docs.find("```json\n").unwrap() + 8;
    let end = start + docs[start..].find("```").unwrap();
    let lesson = Lesson::from_json(&docs[start..end]).unwrap();
    assert_eq!(lesson.steps.len(), 2);
    assert_eq!(lesson.title.get("id"), "Lurus ke bawah");
    let s = Situation::solve(Arm::paper(), Target::new(20.0, 0.0, 5.0));
    assert!(lesson.check(0, &s).passed);
    assert!(lesson.check(1, &s.clone().with_answer("above")).passed);
    assert!(!lesson.check(1, &s.with_answer("behind")).passed);
}

#[test]
fn tolerances_widen_every_numeric_test_by_exactly_their_amount() {
    // The target's x is 20 cm; each test is tried just inside and just outside its tolerance.
    let s = Situation::solve(Arm::paper(), Target::new(20.0, 0.0, 5.0));
    let holds = |test: &str| {
        check(&format!(r#"{{ "quantity": "target.x_cm", {test} }}"#))
            .evaluate(&s)
            .passed
    };
    for (inside, outside) in [
        (
            r#""at_least": 20.9, "tolerance": 1"#,
            r#""at_least": 21.1, "tolerance": 1"#,
        ),
        (
            r#""at_most": 19.1, "tolerance": 1"#,
            r#""at_most": 18.9, "tolerance": 1"#,
        ),
        (
            r#""equals": 20.9, "tolerance": 1"#,
            r#""equals": 21.1, "tolerance": 1"#,
        ),
        (
            r#""between": [20.5, 30], "tolerance": 1"#,
            r#""between": [21.5, 30], "tolerance": 1"#,
        ),
        (
            r#""between": [10, 19.5], "tolerance": 1"#,
            r#""between": [10, 18.5], "tolerance": 1"#,
        ),
        (r#""at_least": 20"#, r#""at_least": 20.01"#),
        (r#""at_most": 20"#, r#""at_most": 19.99"#),
    ] {
        assert!(holds(inside), "{inside}");
        assert!(!holds(outside), "{outside}");
    }
}
