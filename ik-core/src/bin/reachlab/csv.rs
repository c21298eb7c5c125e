//! Just enough RFC 4180 CSV for numeric tables: reading records line by line (quoted fields,
//! CRLF, blank lines) and quoting fields on output.

use std::borrow::Cow;
use std::io::Read;
use std::path::Path;

use crate::output::Failure;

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
    let mut text = String::from_utf8(bytes).map_err(|e| {
        Failure::new(
            "unreadable_input",
            format!(
                "{name} is not UTF-8 text (invalid byte at offset {}); save it as plain UTF-8 CSV",
                e.utf8_error().valid_up_to()
            ),
        )
    })?;
    if text.starts_with('\u{feff}') {
        text.replace_range(..'\u{feff}'.len_utf8(), "");
    }
    Ok(text)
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

/// Parses a field as a finite number, or says why not (naming the column).
pub fn number(column: &str, field: &str) -> Result<f32, String> {
    if field.is_empty() {
        return Err(format!("{column} is empty; give a number"));
    }
    match field.parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!(
            "{column} = {field:?} is not a finite number; give an ordinary number"
        )),
        Err(_) => Err(format!("{column} = {field:?} is not a number")),
    }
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
        assert_eq!(number("x", "1.5"), Ok(1.5));
        assert!(number("x", "").is_err());
        assert!(number("x", "abc").is_err());
        assert!(number("x", "inf").is_err());
        assert!(number("x", "NaN").is_err());
        assert!(number("x", "1e40").is_err());
    }

    #[test]
    fn lines_are_numbered_and_blank_ones_skipped() {
        let v: Vec<_> = numbered_lines("a\r\n\r\n  \nb\n").collect();
        assert_eq!(v, [(1, "a"), (4, "b")]);
    }
}
