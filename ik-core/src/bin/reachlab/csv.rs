//! Just enough RFC 4180 CSV for numeric tables: reading records line by line (quoted fields,
//! CRLF, blank lines) and quoting fields on output.

use std::borrow::Cow;
use std::io::Read;
use std::path::Path;

use crate::output::Failure;

/// Largest coordinate the CSV readers accept (cm): 100 m, far beyond any tabletop arm. A larger
/// one is a unit mix-up or a damaged row, refused with its line number rather than computed with.
pub const MAX_COORDINATE_CM: f32 = 10_000.0;
/// Largest pitch the CSV reader accepts (°), a full turn either way.
pub const MAX_PITCH_DEG: f32 = 360.0;
/// How much of a bad field a message quotes (characters); the rest is elided.
const SHOWN_CHARS: usize = 40;

/// The whole input: a file, or stdin for `-`.
pub fn read_input(path: &Path) -> Result<String, Failure> {
    let (bytes, name) = if path.as_os_str() == "-" {
        let mut buf = Vec::new();
        std::io::stdin()
            .lock()
            .read_to_end(&mut buf)
            .map_err(|e| Failure::new("unreadable_input", format!("cannot read stdin: {e}")))?;
        (buf, "stdin".to_owned())
    } else {
        let name = path.display().to_string();
        let buf = std::fs::read(path).map_err(|e| {
            Failure::new(
                "unreadable_input",
                format!("cannot read {name}: {e}; check the path (or use - for stdin)"),
            )
            .with("file", &name)
        })?;
        (buf, name)
    };
    decode_text(bytes, &name)
}

/// Bytes as UTF-8 text without a leading byte-order mark (Notepad and Excel write one).
pub fn decode_text(bytes: Vec<u8>, name: &str) -> Result<String, Failure> {
    let mut text = String::from_utf8(bytes).map_err(|e| {
        Failure::new(
            "unreadable_input",
            format!(
                "{name} is not UTF-8 text (invalid byte at offset {}); save it as plain UTF-8",
                e.utf8_error().valid_up_to()
            ),
        )
    })?;
    if text.starts_with('\u{feff}') {
        text.replace_range(..'\u{feff}'.len_utf8(), "");
    }
    Ok(text)
}

/// A field as a message quotes it: Rust-escaped (control characters visible), at most
/// [`SHOWN_CHARS`] characters of it.
pub fn shown(field: &str) -> String {
    if field.chars().count() <= SHOWN_CHARS {
        format!("{field:?}")
    } else {
        let head: String = field.chars().take(SHOWN_CHARS).collect();
        format!("{head:?}… ({} characters)", field.chars().count())
    }
}

/// At most `max` characters of a message, the middle elided (the end of a parser's message says
/// where, so it is kept).
pub fn abridged(message: &str, max: usize) -> String {
    let n = message.chars().count();
    if n <= max {
        return message.to_owned();
    }
    let tail = max / 4;
    let head: String = message.chars().take(max - tail).collect();
    let end: String = message.chars().skip(n - tail).collect();
    format!("{head} … {end}")
}

/// The non-blank lines of a text with their 1-based line numbers, line endings (LF or CRLF)
/// removed.
pub fn numbered_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.split('\n')
        .enumerate()
        .map(|(i, l)| (i + 1, l.strip_suffix('\r').unwrap_or(l)))
        .filter(|(_, l)| !l.trim().is_empty())
}

/// Splits one line into fields. Fields may be quoted (`"a, b"`, with `""` for a quote inside);
/// unquoted fields are trimmed of surrounding spaces.
pub fn split_record(line: &str) -> Result<Vec<String>, String> {
    let mut fields = Vec::new();
    let mut chars = line.chars().peekable();
    loop {
        // Leading spaces before a field (or before its opening quote).
        while chars.peek().is_some_and(|c| *c == ' ' || *c == '\t') {
            chars.next();
        }
        let mut field = String::new();
        if chars.peek() == Some(&'"') {
            chars.next();
            loop {
                match chars.next() {
                    Some('"') if chars.peek() == Some(&'"') => {
                        chars.next();
                        field.push('"');
                    }
                    Some('"') => break,
                    Some(c) => field.push(c),
                    None => {
                        return Err(
                            "a quoted field is not closed; end it with \" (quotes inside a field are written \"\")"
                                .to_owned(),
                        );
                    }
                }
            }
            while chars.peek().is_some_and(|c| *c == ' ' || *c == '\t') {
                chars.next();
            }
            match chars.next() {
                None => {
                    fields.push(field);
                    return Ok(fields);
                }
                Some(',') => fields.push(field),
                Some(c) => {
                    return Err(format!(
                        "unexpected `{c}` after a quoted field; put a comma between fields"
                    ));
                }
            }
        } else {
            loop {
                match chars.next() {
                    None => {
                        fields.push(field.trim_end().to_owned());
                        return Ok(fields);
                    }
                    Some(',') => break,
                    Some(c) => field.push(c),
                }
            }
            fields.push(field.trim_end().to_owned());
        }
    }
}

/// A field as it must appear in CSV output: quoted when it holds a comma, a quote or a line break.
pub fn quote(field: &str) -> Cow<'_, str> {
    if field.contains([',', '"', '\n', '\r']) {
        Cow::Owned(format!("\"{}\"", field.replace('"', "\"\"")))
    } else {
        Cow::Borrowed(field)
    }
}

/// Parses a field as a finite number, or says why not (naming the column); `what` completes the
/// hint ("cm", "degrees, or `auto`").
pub fn number(column: &str, field: &str, what: &str) -> Result<f32, String> {
    if field.is_empty() {
        return Err(format!("{column} is empty; give a number of {what}"));
    }
    match field.parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        // Digits beyond f32 (1e40, 1e400), not a spelled-out infinity or NaN.
        Ok(v) if !v.is_nan() && !field.to_ascii_lowercase().contains("inf") => Err(format!(
            "{column} = {} is too large to be a usable number; give an ordinary number of {what}",
            shown(field)
        )),
        Ok(_) => Err(format!(
            "{column} = {} is not a finite number; give an ordinary number of {what}",
            shown(field)
        )),
        Err(_) => Err(format!(
            "{column} = {} is not a number; give a number of {what}, written like 12.5 or -3",
            shown(field)
        )),
    }
}

/// Parses a coordinate (cm): a finite number within ±[`MAX_COORDINATE_CM`].
pub fn coordinate(column: &str, field: &str) -> Result<f32, String> {
    let v = number(column, field, "cm")?;
    if v.abs() > MAX_COORDINATE_CM {
        return Err(format!(
            "{column} = {} is beyond ±{MAX_COORDINATE_CM:.0} cm, not a plausible coordinate; \
             give centimetres (a tabletop arm reaches tens of cm)",
            shown(field)
        ));
    }
    Ok(v)
}

/// Parses a pitch (°): a finite number within ±[`MAX_PITCH_DEG`].
pub fn pitch_degrees(column: &str, field: &str) -> Result<f32, String> {
    let v = number(column, field, "degrees, or `auto`")?;
    if v.abs() > MAX_PITCH_DEG {
        return Err(format!(
            "{column} = {} is beyond ±{MAX_PITCH_DEG:.0}°; give degrees (-90 points down), or `auto`",
            shown(field)
        ));
    }
    Ok(v)
}

/// Header column names, trimmed and lowercased.
pub fn header_names(line: &str) -> Result<Vec<String>, String> {
    Ok(split_record(line)?
        .into_iter()
        .map(|f| f.trim().to_ascii_lowercase())
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_plain_quoted_and_empty_fields() {
        assert_eq!(split_record("1, 2 ,3").unwrap(), ["1", "2", "3"]);
        assert_eq!(
            split_record("\"a, b\",\"x\"\"y\",").unwrap(),
            ["a, b", "x\"y", ""]
        );
        assert_eq!(split_record("").unwrap(), [""]);
        assert!(split_record("\"open").is_err());
        assert!(split_record("\"a\"b").is_err());
    }

    #[test]
    fn quotes_only_when_needed() {
        assert_eq!(quote("plain"), "plain");
        assert_eq!(quote("a, b"), "\"a, b\"");
        assert_eq!(quote("say \"hi\""), "\"say \"\"hi\"\"\"");
    }

    #[test]
    fn numbers_must_be_finite() {
        assert_eq!(number("x", "1.5", "cm"), Ok(1.5));
        assert!(number("x", "", "cm").unwrap_err().contains("empty"));
        assert!(
            number("x", "abc", "cm")
                .unwrap_err()
                .contains("not a number")
        );
        assert!(
            number("x", "inf", "cm")
                .unwrap_err()
                .contains("not a finite")
        );
        assert!(
            number("x", "NaN", "cm")
                .unwrap_err()
                .contains("not a finite")
        );
        assert!(number("x", "1e40", "cm").unwrap_err().contains("too large"));
        assert!(
            number("x", "-1e400", "cm")
                .unwrap_err()
                .contains("too large")
        );
        assert!(
            number("x", "-Infinity", "cm")
                .unwrap_err()
                .contains("not a finite")
        );
    }

    #[test]
    fn coordinates_and_pitches_must_be_plausible() {
        assert_eq!(coordinate("x", "-10000"), Ok(-10_000.0));
        assert_eq!(coordinate("x", "1e4"), Ok(10_000.0));
        let e = coordinate("x", "10000.5").unwrap_err();
        assert!(e.contains("±10000 cm"), "{e}");
        let e = coordinate("y", "2e19").unwrap_err();
        assert!(e.starts_with("y = \"2e19\""), "{e}");
        assert_eq!(pitch_degrees("pitch", "-360"), Ok(-360.0));
        let e = pitch_degrees("pitch", "1e30").unwrap_err();
        assert!(e.contains("±360°") && e.contains("auto"), "{e}");
    }

    #[test]
    fn messages_quote_at_most_a_little_of_a_field() {
        let long = "9".repeat(100_000) + "x";
        let e = coordinate("x", &long).unwrap_err();
        assert!(e.len() < 200, "{} bytes: {e}", e.len());
        assert!(e.contains("100001 characters"), "{e}");
        assert_eq!(shown("a\u{0}b"), "\"a\\0b\"");
        let m = abridged(&"m".repeat(1000), 100);
        assert_eq!(m.chars().count(), 100 + 3);
    }

    #[test]
    fn a_byte_order_mark_is_dropped_and_bad_utf8_named() {
        let t = decode_text(b"\xef\xbb\xbfx,y,z\r\n".to_vec(), "f.csv").unwrap();
        assert_eq!(t, "x,y,z\r\n");
        // Only a leading one.
        let t = decode_text("x\u{feff}".as_bytes().to_vec(), "f.csv").unwrap();
        assert_eq!(t, "x\u{feff}");
        let e = decode_text(b"x,y\n\xff".to_vec(), "f.csv").unwrap_err();
        assert!(
            e.message.contains("f.csv") && e.message.contains("offset 4"),
            "{}",
            e.message
        );
    }

    #[test]
    fn lines_are_numbered_and_blank_ones_skipped() {
        let v: Vec<_> = numbered_lines("a\r\n\r\n  \nb\n").collect();
        assert_eq!(v, [(1, "a"), (4, "b")]);
    }
}
