//! The arm as the JSON file that `reachlab --arm FILE` reads and `reachlab arm` prints: the
//! panel's export, import and the copy kept in the browser.
//!
//! Read and written with serde_json into ik-core's [`ArmFile`], as the CLI does, so the page and
//! the CLI take the same files: every field, the format's version (ik-core's
//! [`ARM_FILE_VERSION`]; a file without one is version 0, a newer one is refused with
//! [`NewerVersion`]'s sentence before its fields are judged), then [`Arm::validate`]. On top of
//! serde_json the page
//!
//! - refuses a file over [`MAX_FILE_BYTES`] before reading it ([`check_size`]);
//! - skips a UTF-8 byte order mark before the JSON, which Windows' Notepad writes;
//! - cuts what a message quotes of the file (an unknown key, a string where a number belongs)
//!   to its first line and [`QUOTE_CHARS`] characters: serde_json quotes it whole, and a file
//!   may hold a megabyte in one string.

use core::fmt;

use ik_core::Arm;
use ik_core::arm::{ARM_FILE_VERSION, ArmError, ArmFile, ArmFileVersion, NewerVersion};

use crate::i18n::t_with;

/// The largest arm file the page reads (bytes): 1 MB. An exported arm is under 2 KB; a larger
/// file is refused before it is read, so a stray video or log never reaches the parser.
pub const MAX_FILE_BYTES: usize = 1_000_000;

/// The most characters of a string from the file that a message quotes.
pub const QUOTE_CHARS: usize = 80;

/// The most characters of a parser's message shown, whatever it says: serde's own words for an
/// arm file are far shorter (the longest, an unknown field with the list of the expected ones and
/// [`QUOTE_CHARS`] of the key, is about 250).
const MESSAGE_CHARS: usize = 400;

/// The byte order mark, U+FEFF, that some editors put at the start of a UTF-8 file.
const BOM: char = '\u{feff}';

/// Whether `c` ends what a message quotes: a control character (a line break, a tab), a line or
/// paragraph separator, or a bidirectional control, which would reorder the rest of the message.
fn ends_quote(c: char) -> bool {
    c.is_control()
        || matches!(
            c,
            '\u{2028}' | '\u{2029}' | '\u{200e}' | '\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}'
        )
}

/// `text` cut to what a message may show of it: up to its first control character (a line
/// break, a tab, a bidirectional control) and at most `max` characters, with an ellipsis where
/// anything was left out.
#[must_use]
pub fn excerpt(text: &str, max: usize) -> String {
    let line = text.split(ends_quote).next().unwrap_or_default();
    let mut out: String = line.chars().take(max).collect();
    if out.len() < text.len() {
        out.push('…');
    }
    out
}

/// [`excerpt`] of a string as serde writes it in a message, escaped as Rust's `{:?}` escapes
/// (`\"`, `\\`, `\n`, `\u{202e}`): each escape is one character of the string, and one that
/// stands for a control or unprintable character ends the excerpt.
fn excerpt_escaped(escaped: &str, max: usize) -> String {
    let mut out = String::new();
    let mut rest = escaped;
    for _ in 0..max {
        let mut chars = rest.chars();
        let len = match chars.next() {
            None => break,
            Some('\\') => match chars.next() {
                Some('"' | '\\') => 2,
                // An escaped control or unprintable character.
                _ => break,
            },
            Some(c) if ends_quote(c) => break,
            Some(c) => c.len_utf8(),
        };
        out.push_str(&rest[..len]);
        rest = &rest[len..];
    }
    if !rest.is_empty() {
        out.push('…');
    }
    out
}

/// serde's message with what it quotes of the file cut to one short line: the key of an unknown
/// field (which serde writes as it is), a string where another type belongs (which it writes
/// escaped); anything else at most [`MESSAGE_CHARS`] characters of one line.
fn tidy(message: &str) -> String {
    const UNKNOWN: &str = "unknown field `";
    if let Some(rest) = message.strip_prefix(UNKNOWN)
        && let Some(end) = rest
            .rfind("`, expected ")
            .or_else(|| rest.rfind("`, there are no fields"))
    {
        return format!(
            "{UNKNOWN}{}{}",
            excerpt(&rest[..end], QUOTE_CHARS),
            &rest[end..]
        );
    }
    for kind in ["invalid type: string \"", "invalid value: string \""] {
        if let Some(rest) = message.strip_prefix(kind)
            && let Some(end) = rest.rfind("\", expected ")
        {
            return format!(
                "{kind}{}{}",
                excerpt_escaped(&rest[..end], QUOTE_CHARS),
                &rest[end..]
            );
        }
    }
    excerpt(message, MESSAGE_CHARS)
}

/// Text that is not an arm file, and where it stops being one.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SyntaxError {
    /// What is wrong, in serde's words, a quoted string cut to one short line.
    pub message: String,
    /// Line of the offending character, from 1 (after a byte order mark).
    pub line: usize,
    /// Column of the offending character, from 1, in bytes as serde_json counts.
    pub column: usize,
}

impl From<&serde_json::Error> for SyntaxError {
    fn from(e: &serde_json::Error) -> Self {
        let full = e.to_string();
        // serde_json's Display is the message and then its place.
        let place = format!(" at line {} column {}", e.line(), e.column());
        Self {
            message: tidy(full.strip_suffix(&place).unwrap_or(&full)),
            line: e.line(),
            column: e.column(),
        }
    }
}

impl fmt::Display for SyntaxError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} at line {} column {}",
            self.message, self.line, self.column
        )
    }
}

impl core::error::Error for SyntaxError {}

/// A file the page cannot use as an arm.
#[derive(Clone, Debug, PartialEq)]
pub enum FileError {
    /// Over [`MAX_FILE_BYTES`]: its size in bytes. Not read.
    TooLarge(f64),
    /// An arm file of a format newer than this page reads.
    Newer(NewerVersion),
    /// Not JSON, or not the CLI's arm file: serde's kind of reason, with the line and column.
    Syntax(SyntaxError),
    /// An arm file whose arm ik-core refuses.
    Arm(ArmError),
}

impl fmt::Display for FileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooLarge(bytes) => f.write_str(&t_with(
                "arm.file_too_large",
                &[("bytes", bytes), ("max", &MAX_FILE_BYTES)],
            )),
            Self::Newer(e) => e.fmt(f),
            Self::Syntax(e) => f.write_str(&t_with("arm.file_not_arm_file", &[("error", e)])),
            Self::Arm(e) => f.write_str(&t_with("arm.file_not_usable", &[("error", e)])),
        }
    }
}

impl core::error::Error for FileError {}

/// The arm as `reachlab arm` prints it: indented JSON, the current format version first, cm and
/// degrees, ending in a newline.
#[must_use]
pub fn to_file(arm: &Arm) -> String {
    // The oldest version that carries the arm: 1 for a rigid one, 2 with sag (ik-core's
    // `ArmFile::from`).
    let file = ArmFile::from(arm);
    debug_assert!(file.version <= ARM_FILE_VERSION);
    // An `ArmFile` is numbers and booleans, which serde_json always writes (a non-finite number,
    // which no validated arm has, as `null`).
    let mut text = serde_json::to_string_pretty(&file).unwrap_or_default();
    text.push('\n');
    text
}

/// Refuses a file of `bytes` bytes over [`MAX_FILE_BYTES`], before it is read.
///
/// # Errors
/// [`FileError::TooLarge`].
pub fn check_size(bytes: f64) -> Result<(), FileError> {
    // NaN compares false: a size that is not a number is refused too.
    if bytes <= MAX_FILE_BYTES as f64 {
        Ok(())
    } else {
        Err(FileError::TooLarge(bytes))
    }
}

/// A file's name as a message quotes it: its first line, at most [`QUOTE_CHARS`] characters.
#[must_use]
pub fn quoted_name(name: &str) -> String {
    excerpt(name, QUOTE_CHARS)
}

/// Reads an arm file as `reachlab --arm FILE` does: the version first, then the JSON into
/// ik-core's [`ArmFile`], then ik-core's validation. A text over [`MAX_FILE_BYTES`] is refused
/// unread; a UTF-8 byte order mark before the JSON is skipped.
///
/// # Errors
/// [`FileError`] with the reason.
pub fn from_file(text: &str) -> Result<Arm, FileError> {
    check_size(text.len() as f64)?;
    let text = text.strip_prefix(BOM).unwrap_or(text);
    // Wherever the version is in the file: a newer file's fields are not this page's to judge.
    // A text that does not read even as that is read as the arm file, for serde_json's reason.
    if let Ok(probe) = serde_json::from_str::<ArmFileVersion>(text) {
        probe.check().map_err(FileError::Newer)?;
    }
    let file = serde_json::from_str::<ArmFile>(text).map_err(|e| FileError::Syntax((&e).into()))?;
    Arm::try_from(file).map_err(FileError::Arm)
}

/// The arm the page opens with, from what the browser saved (`None`: nothing saved), and why a
/// saved copy was not used.
#[must_use]
pub fn restore(saved: Option<&str>) -> (Arm, Option<FileError>) {
    match saved.map(from_file) {
        None => (Arm::paper(), None),
        Some(Ok(arm)) => (arm, None),
        Some(Err(e)) => (Arm::paper(), Some(e)),
    }
}

/// What the panel says when the saved arm could not be used.
#[must_use]
pub fn restore_notice(error: &FileError) -> String {
    t_with("arm.restore_notice", &[("error", error)])
}

#[cfg(test)]
mod tests {
    use ik_core::math::{deg, to_deg};
    use ik_core::{ArmError, Joint, JointLimit, ServoError};

    use super::*;
    use crate::arm_edit::{ArmForm, Field};

    /// An arm file of the first format (version 0, no `version` field), as `reachlab arm`
    /// printed it: the paper's arm with d0 = 9.5 cm, L1 = 14.5 cm and the elbow's upper limit at
    /// 60°. ik-core's and the CLI's tests read the same file.
    const V0: &str = include_str!("../../../tests/data/arm-v0.json");

    /// Arms whose files exercise the writer: whole numbers, fractions, a reversed servo.
    fn arms() -> Vec<Arm> {
        let paper = Arm::paper();
        let mut edited = paper;
        edited.l1 = 14.3;
        edited.base_height = 0.0;
        edited.limits[2] = JointLimit::from_degrees(-45.5, 60.25);
        let mut reversed = paper;
        reversed.calibration.channels[1].reversed = true;
        reversed.calibration.channels[1].us_per_deg = 10.333;
        // Turning the other way, 0° is at the top of the pulse range.
        reversed.calibration.channels[1].pulse_at_zero_us = 2500.0;
        reversed.home.joints.shoulder = deg(100.0);
        let arms = vec![paper, edited, reversed];
        for arm in &arms {
            assert_eq!(arm.validate(), Ok(()), "{arm:?}");
        }
        arms
    }

    /// `arm` as its file holds it (its angles went through degrees, which may move them by an
    /// ulp).
    fn filed(arm: &Arm) -> Arm {
        Arm::try_from(ArmFile::from(arm)).unwrap()
    }

    /// What serde_json makes of `text` (the CLI reads the same way), to compare.
    fn cli_reads(text: &str) -> Result<Arm, String> {
        serde_json::from_str::<Arm>(text.strip_prefix(BOM).unwrap_or(text))
            .map_err(|e| e.to_string())
    }

    #[test]
    fn the_file_round_trips_and_is_what_the_cli_reads() {
        let mut form = ArmForm::new(Arm::paper());
        form.enter(Field::L1, "14");
        form.enter(Field::Max(Joint::Elbow), "45");
        let arm = form.arm().unwrap();
        let text = to_file(&arm);
        assert!(text.ends_with("}\n"));
        // The CLI's own parser (ik-core's serde impl) reads the same arm back.
        let cli: Arm = serde_json::from_str(&text).unwrap();
        assert_eq!(cli, arm);
        assert_eq!(from_file(&text), Ok(arm));
        let file: ik_core::arm::ArmFile = serde_json::from_str(&text).unwrap();
        assert_eq!(file.l1_cm, 14.0);
        assert_eq!(file.elbow.max_deg, to_deg(deg(45.0)));
    }

    #[test]
    fn a_bad_file_says_why() {
        let e = from_file("{").unwrap_err();
        assert!(matches!(e, FileError::Syntax(_)));
        assert!(e.to_string().contains("EOF"), "{e}");
        let mut value: serde_json::Value = serde_json::from_str(&to_file(&Arm::paper())).unwrap();
        value["l2_cm"] = serde_json::json!(-4.0);
        let e = from_file(&value.to_string()).unwrap_err();
        let want = ArmError::InvalidLength {
            name: "l2",
            value: -4.0,
        };
        assert!(e.to_string().contains(&want.to_string()), "{e}");
        value["l2_cm"] = serde_json::json!(12.0);
        value["colour"] = serde_json::json!("red");
        assert!(
            from_file(&value.to_string())
                .unwrap_err()
                .to_string()
                .contains("unknown field `colour`")
        );
        // Well-formed, but the base would need a pulse its servo cannot make.
        let mut value: serde_json::Value = serde_json::from_str(&to_file(&Arm::paper())).unwrap();
        value["base"]["max_deg"] = serde_json::json!(135.0);
        assert!(matches!(
            from_file(&value.to_string()),
            Err(FileError::Arm(ArmError::LimitBeyondServo(
                ServoError::PulseOutOfRange {
                    joint: Joint::Base,
                    ..
                }
            )))
        ));
    }

    #[test]
    fn a_file_over_1_mb_is_refused_unread_and_a_notepad_file_is_read() {
        let text = to_file(&Arm::paper());
        assert_eq!(check_size(text.len() as f64), Ok(()));
        assert_eq!(check_size(MAX_FILE_BYTES as f64), Ok(()));
        assert_eq!(
            check_size(1_000_001.0),
            Err(FileError::TooLarge(1_000_001.0))
        );
        assert!(check_size(f64::NAN).is_err());
        // A good file padded past the limit: refused for its size alone.
        let padded = format!("{text}{}", " ".repeat(MAX_FILE_BYTES + 1 - text.len()));
        assert_eq!(
            from_file(&padded),
            Err(FileError::TooLarge(padded.len() as f64))
        );
        assert_eq!(from_file(&padded[..MAX_FILE_BYTES]), Ok(Arm::paper()));
        let e = FileError::TooLarge(10_485_760.0).to_string();
        assert_eq!(
            e,
            "it is 10485760 bytes, larger than the 1 MB (1000000 bytes) an arm file may be; an exported arm is under 2 KB"
        );
        assert_eq!(from_file(&format!("\u{feff}{text}")), Ok(Arm::paper()));
    }

    #[test]
    fn a_refused_file_is_quoted_one_short_line_at_most() {
        let long = "y".repeat(500_000);
        let text = to_file(&Arm::paper()).replacen("12.5", &format!("\"{long}\""), 1);
        let e = from_file(&text).unwrap_err().to_string();
        assert!(e.len() < 400, "{}", &e[..400]);
        assert!(e.contains(&format!("\"{}…\"", "y".repeat(80))), "{e}");
        assert_eq!(quoted_name("arm.json"), "arm.json");
        assert_eq!(
            quoted_name(&"n".repeat(200)),
            format!("{}…", "n".repeat(80))
        );
        assert_eq!(quoted_name("a\nb.json"), "a…");
        // The notice about a saved copy quotes no more.
        let notice = restore_notice(&restore(Some(&text)).1.unwrap());
        assert!(notice.len() < 600, "{notice}");
    }

    #[test]
    fn restore_falls_back_to_the_paper_arm_and_says_why() {
        assert_eq!(restore(None), (Arm::paper(), None));
        let mut arm = Arm::paper();
        arm.l3 = 9.0;
        assert_eq!(restore(Some(&to_file(&arm))), (arm, None));
        let (got, error) = restore(Some("not json"));
        assert_eq!(got, Arm::paper());
        let notice = restore_notice(&error.unwrap());
        assert!(notice.contains("could not be used"), "{notice}");
        assert!(notice.contains("paper's arm"), "{notice}");
    }

    #[test]
    fn writes_what_reachlab_arm_prints_the_version_first() {
        for arm in arms() {
            let text = to_file(&arm);
            // `reachlab arm` is serde_json's pretty printer on ik-core's serde impl, and a newline.
            assert_eq!(text, serde_json::to_string_pretty(&arm).unwrap() + "\n");
            assert!(text.starts_with("{\n  \"version\": 1,\n"), "{text}");
            assert_eq!(from_file(&text), Ok(filed(&arm)));
        }
    }

    #[test]
    fn an_older_file_loads_and_a_newer_one_is_refused_for_its_version() {
        // Version 0, before there were versions.
        let mut want = Arm::paper();
        want.base_height = 9.5;
        want.l1 = 14.5;
        want.limits[Joint::Elbow.index()].max = deg(60.0);
        assert!(!V0.contains("version"));
        assert_eq!(from_file(V0), Ok(want));
        assert_eq!(cli_reads(V0), Ok(want));
        // Written again: the current version, the same fields.
        assert_eq!(to_file(&want), V0.replacen('{', "{\n  \"version\": 1,", 1));
        // A made-up version 3 with a field this page does not know, the version before it or
        // after it: refused for the version, in ik-core's words.
        let with_field = to_file(&want).replacen("\"version\": 1", "\"grip_force_n\": 3.0", 1);
        let newer = NewerVersion { found: 3 };
        for text in [
            with_field.replacen('{', "{\n  \"version\": 3,", 1),
            with_field.replacen("\n}", ",\n  \"version\": 3\n}", 1),
        ] {
            let e = from_file(&text).unwrap_err();
            assert_eq!(e, FileError::Newer(newer), "{text}");
            assert_eq!(
                e.to_string(),
                "this arm file is version 3; this reachlab reads up to version 2: update reachlab to read it"
            );
            assert!(restore_notice(&restore(Some(&text)).1.unwrap()).contains(&e.to_string()));
        }
        // A newer version that is also broken further on: the version, where serde_json read it.
        let broken = with_field
            .replacen('{', "{\n  \"version\": 3,", 1)
            .replacen("\n}", "", 1);
        let FileError::Syntax(e) = from_file(&broken).unwrap_err() else {
            panic!("not a syntax error");
        };
        assert_eq!(e.message, newer.to_string());
        assert_eq!((e.line, e.column), (2, 14));
        // And the next good file reads (nothing is kept between reads).
        assert_eq!(from_file(V0), Ok(want));
    }

    #[test]
    fn refuses_what_arm_validate_refuses_with_its_reason() {
        let paper = Arm::paper();
        let mut bad = Vec::new();
        for (i, value) in [(0, -1.0), (1, 3e38), (2, 1e-25), (3, 501.0)] {
            let mut arm = paper;
            *[&mut arm.base_height, &mut arm.l1, &mut arm.l2, &mut arm.l3][i] = value;
            bad.push(arm);
        }
        let mut reversed = paper;
        reversed.limits[2] = JointLimit::from_degrees(40.0, 10.0);
        let mut wide = paper;
        wide.limits[4] = JointLimit::from_degrees(-200.0, 200.0);
        wide.calibration.channels[4].us_per_deg = 1.0;
        let mut servo = paper;
        servo.calibration.channels[2].max_us = 20_001.0;
        let mut beyond = paper;
        beyond.limits[0] = JointLimit::from_degrees(-100.0, 90.0);
        let mut home = paper;
        home.home.joints.shoulder = deg(-10.0);
        bad.extend([reversed, wide, servo, beyond, home]);
        for arm in bad {
            let reason = arm.validate().unwrap_err();
            let text = to_file(&arm);
            // ik-core on the file itself (its numbers went through degrees).
            let file: ArmFile = serde_json::from_str(&text).unwrap();
            let want = Arm::try_from(file).unwrap_err();
            assert_eq!(
                core::mem::discriminant(&want),
                core::mem::discriminant(&reason)
            );
            assert_eq!(from_file(&text), Err(FileError::Arm(want)), "{reason}");
            assert!(cli_reads(&text).unwrap_err().contains(&want.to_string()));
        }
    }

    /// Texts of one arm in other layouts and spellings, all read as that arm.
    fn layouts() -> Vec<String> {
        let pretty = to_file(&arms()[1]);
        let compact = serde_json::to_string(&arms()[1]).unwrap();
        let swap = |from: &str, to: &str| {
            let text = pretty.replacen(from, to, 1);
            assert_ne!(text, pretty, "{from}");
            text
        };
        vec![
            compact.clone(),
            format!(" \r\n\t{pretty}\n\n"),
            pretty.replace('\n', "\r\n"),
            // Keys in another order, the version and `reversed` left out, an escape in a key,
            // numbers spelt otherwise.
            compact
                .replacen(r#""l1_cm":14.3,"#, "", 1)
                .replacen('{', r#"{"l1_cm":14.3,"#, 1),
            swap("\"version\": 1,", ""),
            pretty.replace("\"reversed\": false,", ""),
            swap("\"l2_cm\"", r#""l2\u005fcm""#),
            swap("\"l3_cm\": 12.5", "\"l3_cm\": 1.25e1"),
            swap("\"l3_cm\": 12.5", "\"l3_cm\": 125E-1"),
            swap("\"base_height_cm\": 0.0", "\"base_height_cm\": -0"),
            swap("\"base_height_cm\": 0.0", "\"base_height_cm\": 0"),
        ]
    }

    #[test]
    fn reads_any_layout_and_refuses_what_serde_json_refuses() {
        for text in layouts() {
            assert_eq!(from_file(&text), Ok(filed(&arms()[1])), "{text}");
        }
        let pretty = to_file(&arms()[1]);
        let swap = |from: &str, to: &str| {
            let text = pretty.replacen(from, to, 1);
            assert_ne!(text, pretty, "{from}");
            text
        };
        for text in [
            String::new(),
            "   ".to_owned(),
            "{".to_owned(),
            "12".to_owned(),
            "null".to_owned(),
            "{}".to_owned(),
            format!("{pretty} x"),
            format!("{pretty}}}"),
            swap("\"l1_cm\": 14.3,", ""),
            swap("\"l1_cm\": 14.3,", "\"l1_cm\": 14.3, \"l1_cm\": 14.3,"),
            swap("\"l1_cm\": 14.3,", "\"l1_cm\": 14.3, \"colour\": 1,"),
            swap("\"min_deg\"", "\"minimum\""),
            swap("\"l1_cm\": 14.3", "\"l1_cm\": \"14.3\""),
            swap("\"l1_cm\": 14.3", "\"l1_cm\": null"),
            swap("\"l1_cm\": 14.3", "\"l1_cm\": true"),
            swap("\"l1_cm\": 14.3", "\"l1_cm\": 014.3"),
            swap("\"l1_cm\": 14.3", "\"l1_cm\": 14."),
            swap("\"l1_cm\": 14.3", "\"l1_cm\": .3"),
            swap("\"l1_cm\": 14.3", "\"l1_cm\": +14"),
            swap("\"l1_cm\": 14.3", "\"l1_cm\": 1e400"),
            swap("\"l1_cm\": 14.3", "\"l1_cm\": [14.3]"),
            swap("\"reversed\": false", "\"reversed\": 0"),
            swap("\"version\": 1", "\"version\": -1"),
            swap("\"version\": 1", "\"version\": 1.0"),
            swap(
                "\"servo\": {",
                "\"servo\": {\"extra\": [1, {\"a\": null}], ",
            ),
            swap("\"l1_cm\": 14.3,", "\"l1_cm\": 14.3,,"),
            pretty.replacen("\n}", ",\n}", 1),
            swap("\"l2", "\"l2\u{1}"),
            swap("\"l2_cm\"", r#""l2\x""#),
            swap("\"l2_cm\"", r#""l2\ud800""#),
            swap("\"l2_cm\"", "l2_cm"),
            swap("\"l2_cm\":", "\"l2_cm\""),
        ] {
            let ours = from_file(&text);
            let Err(FileError::Syntax(e)) = &ours else {
                panic!("{ours:?} for\n{text}");
            };
            // serde_json's reason and place, as the CLI reports them.
            let cli = cli_reads(&text).unwrap_err();
            assert_eq!(cli, e.to_string(), "{text}");
            assert!(
                e.line >= 1 && e.column >= 1 || text.trim().is_empty(),
                "{e}"
            );
        }
    }

    #[test]
    fn says_where_and_why_in_serdes_words() {
        let pretty = to_file(&Arm::paper());
        let unknown = pretty.replacen("\"l2_cm\"", "\"l9_cm\"", 1);
        let FileError::Syntax(e) = from_file(&unknown).unwrap_err() else {
            panic!("not a syntax error");
        };
        assert!(
            e.message
                .starts_with("unknown field `l9_cm`, expected one of `version`, `base_height_cm`"),
            "{e}"
        );
        // `l9_cm` is on the fifth line (after `{` and the version), after two spaces; serde_json
        // points past the key.
        assert_eq!(e.line, 5);
        let missing = pretty.replacen("\"us_per_deg\": 11.111111,", "", 1);
        let FileError::Syntax(e) = from_file(&missing).unwrap_err() else {
            panic!("not a syntax error");
        };
        assert_eq!(e.message, "missing field `us_per_deg`");
        let e = from_file("{\"l1_cm\": \"12\"}").unwrap_err();
        assert_eq!(
            e,
            FileError::Syntax(SyntaxError {
                message: "invalid type: string \"12\", expected f32".to_owned(),
                line: 1,
                column: 14,
            })
        );
        assert!(
            e.to_string().starts_with(
                "not an arm file: invalid type: string \"12\", expected f32 at line 1 column 14; "
            ),
            "{e}"
        );
        let FileError::Syntax(e) = from_file("").unwrap_err() else {
            panic!("not a syntax error");
        };
        assert_eq!(e.message, "EOF while parsing a value");
    }

    #[test]
    fn a_byte_order_mark_is_skipped() {
        let pretty = to_file(&arms()[1]);
        for text in [pretty.clone(), pretty.replace('\n', "\r\n")] {
            assert_eq!(from_file(&format!("{BOM}{text}")), Ok(filed(&arms()[1])));
        }
        // Only one, and only first.
        assert!(from_file(&format!("{BOM}{BOM}{pretty}")).is_err());
        assert!(from_file(&format!(" {BOM}{pretty}")).is_err());
        // Where a problem is, counted from after the mark.
        let Err(FileError::Syntax(e)) = from_file(&format!("{BOM}{{\"l1_cm\": \"12\"}}")) else {
            panic!("not a syntax error");
        };
        assert_eq!((e.line, e.column), (1, 14));
    }

    #[test]
    fn messages_quote_one_short_line_of_the_file() {
        let pretty = to_file(&Arm::paper());
        // A 900 KB string where a number belongs (under the size limit, so it is parsed).
        let long = "x".repeat(900_000);
        let text = pretty.replacen("\"l1_cm\": 12.0", &format!("\"l1_cm\": \"{long}\""), 1);
        let Err(FileError::Syntax(e)) = from_file(&text) else {
            panic!("not a syntax error");
        };
        let shown = format!("\"{}…\"", "x".repeat(QUOTE_CHARS));
        assert_eq!(
            e.message,
            format!("invalid type: string {shown}, expected f32")
        );
        // serde_json's message, but for the length.
        assert!(cli_reads(&text).unwrap_err().len() > long.len());
        // An unknown key of two lines: the first, and an ellipsis.
        let text = pretty.replacen("\"l1_cm\"", &format!("\"first\\nsecond{long}\""), 1);
        let Err(FileError::Syntax(e)) = from_file(&text) else {
            panic!("not a syntax error");
        };
        assert!(
            e.message
                .starts_with("unknown field `first…`, expected one of `version`"),
            "{}",
            &e.message[..200]
        );
        assert!(e.message.len() < 300);
        // A string value cut at its first line break (serde writes it escaped).
        let text = pretty.replacen(
            "\"l1_cm\": 12.0",
            "\"l1_cm\": \"a \\\"b\\\" \\\\ c\\nsecond\"",
            1,
        );
        let Err(FileError::Syntax(e)) = from_file(&text) else {
            panic!("not a syntax error");
        };
        assert_eq!(
            e.message,
            r#"invalid type: string "a \"b\" \\ c…", expected f32"#
        );
        // A short one-line value is quoted whole, as serde_json does.
        let Err(FileError::Syntax(e)) = from_file("{\"l1_cm\": \"twelve\"}") else {
            panic!("not a syntax error");
        };
        assert_eq!(e.message, "invalid type: string \"twelve\", expected f32");
        assert_eq!(excerpt("abc", 3), "abc");
        assert_eq!(excerpt("abcd", 3), "abc…");
        assert_eq!(excerpt("ab\tc", 3), "ab…");
        assert_eq!(excerpt("ab\u{2028}c", 3), "ab…");
        assert_eq!(excerpt("a\u{202e}lave", 9), "a…");
        assert_eq!(excerpt("éé", 1), "é…");
        assert_eq!(excerpt("", 3), "");
        assert_eq!(excerpt_escaped(r#"ab\"c"#, 3), r#"ab\""#.to_owned() + "…");
        assert_eq!(excerpt_escaped(r"a\\b", 3), r"a\\b");
        assert_eq!(excerpt_escaped(r"ab\nc", 9), "ab…");
        assert_eq!(excerpt_escaped(r"a\u{202e}lave", 9), "a…");
        assert_eq!(excerpt_escaped("a\u{2028}b", 9), "a…");
        assert_eq!(excerpt_escaped("éé", 1), "é…");
        assert_eq!(excerpt_escaped("", 3), "");
        // Whatever else a message says, one line and a few hundred characters at most.
        assert_eq!(tidy(&format!("a\n{long}")), "a…");
        assert_eq!(tidy(&long).chars().count(), MESSAGE_CHARS + 1);
    }

    #[test]
    fn deep_nesting_is_refused_without_reading_it() {
        let deep = format!("{{\"l1_cm\": {}", "[".repeat(100_000));
        let Err(FileError::Syntax(e)) = from_file(&deep) else {
            panic!("not a syntax error");
        };
        assert_eq!(e.message, "invalid type: sequence, expected f32");
        // In a value only the version probe reads (and ignores): serde_json's depth limit.
        let deep = format!("{{\"x\": {}", "[".repeat(100_000));
        assert!(matches!(from_file(&deep), Err(FileError::Syntax(_))));
    }
}
