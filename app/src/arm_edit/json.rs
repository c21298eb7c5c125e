//! The arm file's JSON, read and written by hand.
//!
//! `reachlab --arm FILE` reads the file with serde_json into ik-core's [`ArmFile`]. Linking
//! serde_json into the page would add about 18 KB gzipped to the wasm for this one flat format,
//! so this module reads and writes it itself:
//!
//! - [`write`] prints an [`ArmFile`] the way `reachlab arm` does (serde_json's pretty printer: two
//!   spaces, the struct's field order, `12.0` for a whole number);
//! - [`read`] takes any JSON text whose top level is an object that serde_json would read as an
//!   [`ArmFile`] (any layout, escapes in keys, `reversed` optional), and refuses what it refuses
//!   (unknown, duplicate or missing fields, a wrong type, trailing text) with the reason, line and
//!   column. The host tests check both against serde_json itself.
//!
//! Two differences: serde also reads a struct from a JSON array of its fields in order (no one
//! writes an arm file that way, and this module does not read one); and this module skips a
//! UTF-8 byte order mark before the JSON, which Windows' Notepad writes and serde_json refuses.
//! A string from the file that a message quotes (an unknown key, a string where a number belongs)
//! is cut to its first line and [`QUOTE_CHARS`] characters ([`excerpt`]): a file may hold
//! megabytes in one string.

use core::fmt;
use std::fmt::Write as _;

use ik_core::arm::{ArmFile, JointFile, ServoFile};

/// The most characters of a string from the file that a message quotes.
pub const QUOTE_CHARS: usize = 80;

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

/// Text that is not an arm file, and where it stops being one.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SyntaxError {
    /// What is wrong, in serde's words where it has some.
    pub message: String,
    /// Line of the offending character, from 1.
    pub line: usize,
    /// Column of the offending character, from 1.
    pub column: usize,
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

/// `value` as serde_json writes an `f32`: the shortest digits that read back as the same number,
/// with `.0` on a whole number.
fn number(out: &mut String, value: f32) {
    if !value.is_finite() {
        // serde_json's choice for a number JSON cannot hold.
        out.push_str("null");
        return;
    }
    let start = out.len();
    let _ = write!(out, "{value}");
    if !out[start..].contains(['.', 'e']) {
        out.push_str(".0");
    }
}

/// Writes `"key": ` at `depth` (the start of a member line).
fn key(out: &mut String, depth: usize, name: &str, first: bool) {
    if !first {
        out.push(',');
    }
    out.push('\n');
    for _ in 0..depth {
        out.push_str("  ");
    }
    out.push('"');
    out.push_str(name);
    out.push_str("\": ");
}

fn close(out: &mut String, depth: usize) {
    out.push('\n');
    for _ in 0..depth {
        out.push_str("  ");
    }
    out.push('}');
}

fn write_joint(out: &mut String, depth: usize, j: &JointFile) {
    out.push('{');
    key(out, depth + 1, "min_deg", true);
    number(out, j.min_deg);
    key(out, depth + 1, "max_deg", false);
    number(out, j.max_deg);
    key(out, depth + 1, "home_deg", false);
    number(out, j.home_deg);
    key(out, depth + 1, "servo", false);
    let s = &j.servo;
    out.push('{');
    key(out, depth + 2, "pulse_at_zero_us", true);
    number(out, s.pulse_at_zero_us);
    key(out, depth + 2, "us_per_deg", false);
    number(out, s.us_per_deg);
    key(out, depth + 2, "reversed", false);
    out.push_str(if s.reversed { "true" } else { "false" });
    key(out, depth + 2, "min_us", false);
    number(out, s.min_us);
    key(out, depth + 2, "max_us", false);
    number(out, s.max_us);
    close(out, depth + 1);
    close(out, depth);
}

/// The file as `reachlab arm` prints it, without the final newline.
#[must_use]
pub fn write(file: &ArmFile) -> String {
    let mut out = String::with_capacity(1600);
    out.push('{');
    for (i, (name, value)) in [
        ("base_height_cm", file.base_height_cm),
        ("l1_cm", file.l1_cm),
        ("l2_cm", file.l2_cm),
        ("l3_cm", file.l3_cm),
    ]
    .into_iter()
    .enumerate()
    {
        key(&mut out, 1, name, i == 0);
        number(&mut out, value);
    }
    for (name, joint) in joints_of(file) {
        key(&mut out, 1, name, false);
        write_joint(&mut out, 1, joint);
    }
    close(&mut out, 0);
    out
}

/// The file's six joints with their keys, in the struct's order.
fn joints_of(file: &ArmFile) -> [(&'static str, &JointFile); 6] {
    [
        ("base", &file.base),
        ("shoulder", &file.shoulder),
        ("elbow", &file.elbow),
        ("wrist_pitch", &file.wrist_pitch),
        ("wrist_roll", &file.wrist_roll),
        ("gripper", &file.gripper),
    ]
}

const ARM_FIELDS: [&str; 10] = [
    "base_height_cm",
    "l1_cm",
    "l2_cm",
    "l3_cm",
    "base",
    "shoulder",
    "elbow",
    "wrist_pitch",
    "wrist_roll",
    "gripper",
];
const JOINT_FIELDS: [&str; 4] = ["min_deg", "max_deg", "home_deg", "servo"];
const SERVO_FIELDS: [&str; 5] = [
    "pulse_at_zero_us",
    "us_per_deg",
    "reversed",
    "min_us",
    "max_us",
];

struct Parser<'a> {
    text: &'a str,
    at: usize,
}

/// What a member's value is read as, for [`Parser::object`].
type Each<'f, 'a> = dyn FnMut(&mut Parser<'a>, usize) -> Result<(), SyntaxError> + 'f;

impl<'a> Parser<'a> {
    /// An error at byte `at`: line and column counted as serde_json counts them (the column in
    /// bytes).
    fn error_at(&self, at: usize, message: impl Into<String>) -> SyntaxError {
        let before = &self.text.as_bytes()[..at.min(self.text.len())];
        let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
        let column = before.len()
            - before
                .iter()
                .rposition(|&b| b == b'\n')
                .map_or(0, |nl| nl + 1)
            + 1;
        SyntaxError {
            message: message.into(),
            line,
            column,
        }
    }

    fn error(&self, message: impl Into<String>) -> SyntaxError {
        self.error_at(self.at, message)
    }

    fn eof(&self, inside: &str) -> SyntaxError {
        self.error(format!("EOF while parsing {inside}"))
    }

    fn peek(&self) -> Option<u8> {
        self.text.as_bytes().get(self.at).copied()
    }

    fn skip_space(&mut self) {
        while matches!(self.peek(), Some(b' ' | b'\t' | b'\n' | b'\r')) {
            self.at += 1;
        }
    }

    /// Skips `word` if the text goes on with it.
    fn word(&mut self, word: &str) -> bool {
        let found = self.text[self.at..].starts_with(word);
        if found {
            self.at += word.len();
        }
        found
    }

    fn digits(&mut self) -> usize {
        let start = self.at;
        while matches!(self.peek(), Some(b'0'..=b'9')) {
            self.at += 1;
        }
        self.at - start
    }

    /// A number by JSON's grammar: `-?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][+-]?[0-9]+)?`.
    fn number(&mut self) -> Result<f64, SyntaxError> {
        let start = self.at;
        self.word("-");
        let leading_zero = self.peek() == Some(b'0');
        let whole = self.digits();
        let mut ok = whole > 0 && !(leading_zero && whole > 1);
        if ok && self.word(".") {
            ok = self.digits() > 0;
        }
        if ok && matches!(self.peek(), Some(b'e' | b'E')) {
            self.at += 1;
            let _ = self.word("+") || self.word("-");
            ok = self.digits() > 0;
        }
        if !ok {
            return Err(self.error("invalid number"));
        }
        match self.text[start..self.at].parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(self.error_at(start, "number out of range")),
        }
    }

    fn hex4(&mut self) -> Result<u32, SyntaxError> {
        let v = self
            .text
            .get(self.at..self.at + 4)
            .filter(|d| d.bytes().all(|b| b.is_ascii_hexdigit()))
            .and_then(|d| u32::from_str_radix(d, 16).ok())
            .ok_or_else(|| self.error("invalid escape"))?;
        self.at += 4;
        Ok(v)
    }

    /// A string, at its opening quote.
    fn string(&mut self) -> Result<String, SyntaxError> {
        self.at += 1;
        let mut out = String::new();
        loop {
            let Some(c) = self.text[self.at..].chars().next() else {
                return Err(self.eof("a string"));
            };
            self.at += c.len_utf8();
            let c = match c {
                '"' => return Ok(out),
                '\\' => {
                    let e = self.peek();
                    self.at += 1;
                    match e {
                        Some(b'"') => '"',
                        Some(b'\\') => '\\',
                        Some(b'/') => '/',
                        Some(b'b') => '\u{8}',
                        Some(b'f') => '\u{c}',
                        Some(b'n') => '\n',
                        Some(b'r') => '\r',
                        Some(b't') => '\t',
                        // No arm file's key or value needs a character beyond the basic plane:
                        // a surrogate (half of one) is refused, as no field could match it.
                        Some(b'u') => char::from_u32(self.hex4()?)
                            .ok_or_else(|| self.error("escaped surrogate: no arm file has one"))?,
                        None => return Err(self.eof("a string")),
                        Some(_) => return Err(self.error_at(self.at - 1, "invalid escape")),
                    }
                }
                c if u32::from(c) < 0x20 => {
                    return Err(self.error_at(
                        self.at - 1,
                        "control character (\\u0000-\\u001F) found while parsing a string",
                    ));
                }
                c => c,
            };
            out.push(c);
        }
    }

    /// serde's "invalid type" for the value that starts here (read far enough to name it).
    fn invalid(&mut self, expected: &str) -> SyntaxError {
        let at = self.at;
        let kind = match self.peek() {
            None => return self.eof("a value"),
            Some(b'"') => match self.string() {
                Ok(s) => format!("string {:?}", excerpt(&s, QUOTE_CHARS)),
                Err(e) => return e,
            },
            Some(b'{') => "map".to_owned(),
            Some(b'[') => "sequence".to_owned(),
            Some(b'-' | b'0'..=b'9') => match self.number() {
                Ok(_) => "number".to_owned(),
                Err(e) => return e,
            },
            _ if self.word("true") => "boolean `true`".to_owned(),
            _ if self.word("false") => "boolean `false`".to_owned(),
            _ if self.word("null") => "null".to_owned(),
            _ => return self.error("expected value"),
        };
        self.error_at(at, format!("invalid type: {kind}, expected {expected}"))
    }

    /// An `f32`, read as serde_json reads one: as its `f64`, rounded.
    fn f32(&mut self) -> Result<f32, SyntaxError> {
        self.skip_space();
        if matches!(self.peek(), Some(b'-' | b'0'..=b'9')) {
            Ok(self.number()? as f32)
        } else {
            Err(self.invalid("f32"))
        }
    }

    fn bool(&mut self) -> Result<bool, SyntaxError> {
        self.skip_space();
        if self.word("true") {
            Ok(true)
        } else if self.word("false") {
            Ok(false)
        } else {
            Err(self.invalid("a boolean"))
        }
    }

    /// An object of the struct `what` with `fields`: each member's value is read by `each`
    /// (given the field's index), in the order written, as serde does; an unknown or repeated
    /// key stops it. Returns which fields were present and where the closing brace is.
    fn object<const N: usize>(
        &mut self,
        fields: [&str; N],
        what: &str,
        each: &mut Each<'_, 'a>,
    ) -> Result<([bool; N], usize), SyntaxError> {
        self.skip_space();
        if self.peek() != Some(b'{') {
            return Err(self.invalid(&format!("struct {what}")));
        }
        self.at += 1;
        let mut seen = [false; N];
        self.skip_space();
        if self.word("}") {
            return Ok((seen, self.at - 1));
        }
        loop {
            self.skip_space();
            match self.peek() {
                Some(b'"') => {}
                None => return Err(self.eof("an object")),
                Some(_) => return Err(self.error("key must be a string")),
            }
            let at = self.at;
            let key = self.string()?;
            let Some(i) = fields.iter().position(|f| *f == key) else {
                let expected: Vec<String> = fields.iter().map(|f| format!("`{f}`")).collect();
                return Err(self.error_at(
                    at,
                    format!(
                        "unknown field `{}`, expected one of {}",
                        excerpt(&key, QUOTE_CHARS),
                        expected.join(", ")
                    ),
                ));
            };
            if seen[i] {
                return Err(self.error_at(at, format!("duplicate field `{key}`")));
            }
            seen[i] = true;
            self.skip_space();
            if !self.word(":") {
                return Err(match self.peek() {
                    None => self.eof("an object"),
                    Some(_) => self.error("expected `:`"),
                });
            }
            each(self, i)?;
            self.skip_space();
            if self.word("}") {
                return Ok((seen, self.at - 1));
            }
            if !self.word(",") {
                return Err(match self.peek() {
                    None => self.eof("an object"),
                    Some(_) => self.error("expected `,` or `}`"),
                });
            }
        }
    }

    /// serde's "missing field" for the first of `fields` not `seen`, at `end`.
    fn check_missing(&self, seen: &[bool], fields: &[&str], end: usize) -> Result<(), SyntaxError> {
        match seen.iter().position(|s| !s) {
            Some(i) => Err(self.error_at(end, format!("missing field `{}`", fields[i]))),
            None => Ok(()),
        }
    }

    fn servo(&mut self) -> Result<ServoFile, SyntaxError> {
        let mut n = [0.0; 5];
        let mut reversed = false;
        let (mut seen, end) = self.object(SERVO_FIELDS, "ServoFile", &mut |p, i| {
            if i == 2 {
                reversed = p.bool()?;
            } else {
                n[i] = p.f32()?;
            }
            Ok(())
        })?;
        // `#[serde(default)]`: a servo turns the positive way unless the file says otherwise.
        seen[2] = true;
        self.check_missing(&seen, &SERVO_FIELDS, end)?;
        Ok(ServoFile {
            pulse_at_zero_us: n[0],
            us_per_deg: n[1],
            reversed,
            min_us: n[3],
            max_us: n[4],
        })
    }

    fn joint(&mut self) -> Result<JointFile, SyntaxError> {
        let mut n = [0.0; 3];
        let mut servo = ServoFile {
            pulse_at_zero_us: 0.0,
            us_per_deg: 0.0,
            reversed: false,
            min_us: 0.0,
            max_us: 0.0,
        };
        let (seen, end) = self.object(JOINT_FIELDS, "JointFile", &mut |p, i| {
            if i == 3 {
                servo = p.servo()?;
            } else {
                n[i] = p.f32()?;
            }
            Ok(())
        })?;
        self.check_missing(&seen, &JOINT_FIELDS, end)?;
        Ok(JointFile {
            min_deg: n[0],
            max_deg: n[1],
            home_deg: n[2],
            servo,
        })
    }
}

/// Reads an arm file, after a byte order mark if it starts with one. The arm in it is not
/// checked here: `Arm::try_from` does that.
///
/// # Errors
/// [`SyntaxError`] when the text is not JSON, or not an arm file. Its line and column count
/// from after the byte order mark.
pub fn read(text: &str) -> Result<ArmFile, SyntaxError> {
    let text = text.strip_prefix(BOM).unwrap_or(text);
    let mut p = Parser { text, at: 0 };
    let mut n = [0.0; 4];
    let mut joints = [None; 6];
    let (seen, end) = p.object(ARM_FIELDS, "ArmFile", &mut |p, i| {
        if i < 4 {
            n[i] = p.f32()?;
        } else {
            joints[i - 4] = Some(p.joint()?);
        }
        Ok(())
    })?;
    p.check_missing(&seen, &ARM_FIELDS, end)?;
    p.skip_space();
    if p.at < text.len() {
        return Err(p.error("trailing characters"));
    }
    let [
        Some(base),
        Some(shoulder),
        Some(elbow),
        Some(wrist_pitch),
        Some(wrist_roll),
        Some(gripper),
    ] = joints
    else {
        return Err(p.error_at(end, "missing field"));
    };
    Ok(ArmFile {
        base_height_cm: n[0],
        l1_cm: n[1],
        l2_cm: n[2],
        l3_cm: n[3],
        base,
        shoulder,
        elbow,
        wrist_pitch,
        wrist_roll,
        gripper,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use ik_core::Arm;
    use ik_core::math::deg;

    /// Arms whose files exercise the writer: whole numbers, fractions, a reversed servo.
    fn arms() -> Vec<Arm> {
        let paper = Arm::paper();
        let mut edited = paper;
        edited.l1 = 14.3;
        edited.base_height = 0.0;
        edited.limits[2] = ik_core::JointLimit::from_degrees(-45.5, 60.25);
        let mut reversed = paper;
        reversed.calibration.channels[1].reversed = true;
        reversed.calibration.channels[1].us_per_deg = 10.333;
        reversed.home.shoulder = deg(100.0);
        vec![paper, edited, reversed]
    }

    #[test]
    fn writes_what_reachlab_arm_prints() {
        for arm in arms() {
            let file = ArmFile::from(&arm);
            assert_eq!(write(&file), serde_json::to_string_pretty(&file).unwrap());
            assert_eq!(read(&write(&file)), Ok(file));
        }
    }

    /// Texts for [`reads_what_serde_json_reads`]: variations of real files and broken ones.
    fn texts() -> Vec<String> {
        let file = ArmFile::from(&arms()[1]);
        let pretty = write(&file);
        let compact = serde_json::to_string(&file).unwrap();
        let swap = |from: &str, to: &str| pretty.replacen(from, to, 1);
        vec![
            pretty.clone(),
            compact.clone(),
            format!(" \r\n\t{pretty}\n\n"),
            pretty.replace('\n', "\r\n"),
            // Keys in another order, `reversed` left out, escapes in a key, numbers spelt otherwise.
            compact
                .replacen(r#""l1_cm":14.3,"#, "", 1)
                .replacen('{', r#"{"l1_cm":14.3,"#, 1),
            pretty.replace("\"reversed\": false,", ""),
            swap("\"l2_cm\"", r#""l2\u005fcm""#),
            swap("\"l3_cm\": 12.5", "\"l3_cm\": 1.25e1"),
            swap("\"l3_cm\": 12.5", "\"l3_cm\": 125E-1"),
            swap("\"base_height_cm\": 0.0", "\"base_height_cm\": -0"),
            swap("\"base_height_cm\": 0.0", "\"base_height_cm\": 0"),
            // Broken.
            String::new(),
            "   ".to_owned(),
            "{".to_owned(),
            "[]".to_owned(),
            "12".to_owned(),
            "null".to_owned(),
            "{}".to_owned(),
            format!("{pretty} x"),
            format!("{pretty}}}"),
            pretty.replacen("\"l1_cm\": 14.3,", "", 1),
            pretty.replacen("\"l1_cm\": 14.3,", "\"l1_cm\": 14.3, \"l1_cm\": 14.3,", 1),
            pretty.replacen("\"l1_cm\": 14.3,", "\"l1_cm\": 14.3, \"colour\": 1,", 1),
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
            swap(
                "\"servo\": {",
                "\"servo\": {\"extra\": [1, {\"a\": null}], ",
            ),
            swap("\"base\": {", "\"base\": 5, \"x\": {"),
            swap("\"l1_cm\": 14.3,", "\"l1_cm\": 14.3,,"),
            pretty.replacen("\n}", ",\n}", 1),
            swap("\"l2", "\"l2\u{1}"),
            swap("\"l2_cm\"", r#""l2\x""#),
            swap("\"l2_cm\"", r#""l2\ud800""#),
            swap("\"l2_cm\"", r#""l2\ud83d\ude00""#),
            swap("\"l2_cm\"", "l2_cm"),
            swap("\"l2_cm\":", "\"l2_cm\""),
            pretty.replacen(['[', '{'], "[", 1),
        ]
    }

    #[test]
    fn reads_what_serde_json_reads() {
        for text in texts() {
            let ours = read(&text);
            let theirs = serde_json::from_str::<ArmFile>(&text);
            match (&ours, &theirs) {
                (Ok(a), Ok(b)) => assert_eq!(a, b, "{text}"),
                (Err(_), Err(_)) => {}
                _ => panic!("ours {ours:?}, serde_json {theirs:?} for\n{text}"),
            }
        }
    }

    #[test]
    fn says_where_and_why_in_serdes_words() {
        let pretty = write(&ArmFile::from(&Arm::paper()));
        let unknown = pretty.replacen("\"l2_cm\"", "\"l9_cm\"", 1);
        let e = read(&unknown).unwrap_err();
        assert!(
            e.message
                .starts_with("unknown field `l9_cm`, expected one of `base_height_cm`"),
            "{e}"
        );
        // `l9_cm` is on the fourth line, after two spaces.
        assert_eq!((e.line, e.column), (4, 3));
        let serde = serde_json::from_str::<ArmFile>(&unknown).unwrap_err();
        assert_eq!(serde.line(), e.line);
        let missing = pretty.replacen("\"us_per_deg\": 11.111111,", "", 1);
        assert!(missing.len() < pretty.len());
        let e = read(&missing).unwrap_err();
        assert_eq!(e.message, "missing field `us_per_deg`");
        // At the closing brace of the base's servo, as serde_json says.
        let serde = serde_json::from_str::<ArmFile>(&missing).unwrap_err();
        assert_eq!((e.line, e.column), (serde.line(), serde.column()));
        let e = read("{\"l1_cm\": \"12\"}").unwrap_err();
        assert_eq!(e.message, "invalid type: string \"12\", expected f32");
        assert_eq!((e.line, e.column), (1, 11));
        assert_eq!(read("").unwrap_err().message, "EOF while parsing a value");
        assert_eq!(
            e.to_string(),
            "invalid type: string \"12\", expected f32 at line 1 column 11"
        );
    }

    #[test]
    fn a_byte_order_mark_is_skipped() {
        let file = ArmFile::from(&arms()[1]);
        let pretty = write(&file);
        for text in [pretty.clone(), pretty.replace('\n', "\r\n")] {
            assert_eq!(read(&format!("\u{feff}{text}")), Ok(file));
            // serde_json refuses it; without the mark it reads the same file.
            assert!(serde_json::from_str::<ArmFile>(&format!("\u{feff}{text}")).is_err());
            assert_eq!(serde_json::from_str::<ArmFile>(&text).unwrap(), file);
        }
        // Only one, and only first.
        assert!(read(&format!("\u{feff}\u{feff}{pretty}")).is_err());
        assert!(read(&format!(" \u{feff}{pretty}")).is_err());
        // Where a problem is, counted from after the mark.
        let e = read("\u{feff}{\"l1_cm\": \"12\"}").unwrap_err();
        assert_eq!((e.line, e.column), (1, 11));
    }

    #[test]
    fn messages_quote_one_short_line_of_the_file() {
        let pretty = write(&ArmFile::from(&Arm::paper()));
        // A 10 MB string where a number belongs.
        let long = "x".repeat(10_000_000);
        let text = pretty.replacen("\"l1_cm\": 12.0", &format!("\"l1_cm\": \"{long}\""), 1);
        let e = read(&text).unwrap_err();
        let shown = format!("\"{}…\"", "x".repeat(QUOTE_CHARS));
        assert_eq!(
            e.message,
            format!("invalid type: string {shown}, expected f32")
        );
        // serde_json's message, but for the length.
        let serde = serde_json::from_str::<ArmFile>(&text)
            .unwrap_err()
            .to_string();
        assert!(serde.len() > long.len());
        // An unknown key of two lines: the first, and an ellipsis.
        let text = pretty.replacen("\"l1_cm\"", &format!("\"first\\nsecond{long}\""), 1);
        let e = read(&text).unwrap_err();
        assert!(
            e.message
                .starts_with("unknown field `first…`, expected one of `base_height_cm`"),
            "{}",
            &e.message[..200]
        );
        assert!(e.message.len() < 300);
        // A short one-line value is quoted whole, as serde_json does.
        let e = read("{\"l1_cm\": \"twelve\"}").unwrap_err();
        assert_eq!(e.message, "invalid type: string \"twelve\", expected f32");
        assert_eq!(excerpt("abc", 3), "abc");
        assert_eq!(excerpt("abcd", 3), "abc…");
        assert_eq!(excerpt("ab\tc", 3), "ab…");
        assert_eq!(excerpt("ab\u{2028}c", 3), "ab…");
        assert_eq!(excerpt("a\u{202e}lave", 9), "a…");
        assert_eq!(excerpt("éé", 1), "é…");
        assert_eq!(excerpt("", 3), "");
    }

    #[test]
    fn deep_nesting_is_refused_without_reading_it() {
        let deep = format!("{{\"l1_cm\": {}", "[".repeat(100_000));
        assert_eq!(
            read(&deep).unwrap_err().message,
            "invalid type: sequence, expected f32"
        );
    }
}
