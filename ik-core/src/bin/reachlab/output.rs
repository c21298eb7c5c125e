//! Writing results: stdout (text or JSON), warnings on stderr, and how a command fails.

use std::fmt::Display;
use std::io::{self, BufWriter, StdoutLock, Write};

use serde::Serialize;
use serde_json::{Map, Value};

/// Exit code: every row parsed, every command succeeded.
pub const EXIT_OK: u8 = 0;
/// Exit code: some input rows were malformed; the others were processed.
pub const EXIT_PARTIAL: u8 = 1;
/// Exit code: the command failed (unreachable target, unreadable file, bad header, bad arm).
pub const EXIT_FAILED: u8 = 2;

/// Why a command stopped: a sentence for people, a stable code for programs, an exit code.
#[derive(Debug)]
pub struct Failure {
    /// Process exit code.
    pub exit: u8,
    /// Stable machine-readable reason (`out_of_reach`, `bad_arm_file`, …).
    pub code: &'static str,
    /// What went wrong and what to do, as a sentence.
    pub message: String,
    /// More fields for the JSON error object.
    pub extra: Map<String, Value>,
}

impl Failure {
    /// A failure with exit code 2.
    pub fn new(code: &'static str, message: impl Into<String>) -> Self {
        Self {
            exit: EXIT_FAILED,
            code,
            message: message.into(),
            extra: Map::new(),
        }
    }

    /// Adds a field to the JSON error object.
    pub fn with(mut self, key: &str, value: impl Serialize) -> Self {
        // Serialising our own plain data cannot fail; if it ever did, the field is left out.
        if let Ok(v) = serde_json::to_value(value) {
            self.extra.insert(key.to_owned(), v);
        }
        self
    }

    /// Stdout went away (e.g. `reachlab … | head`): not an error worth reporting.
    pub fn is_broken_pipe(&self) -> bool {
        self.code == "broken_pipe"
    }
}

impl From<io::Error> for Failure {
    fn from(e: io::Error) -> Self {
        if e.kind() == io::ErrorKind::BrokenPipe {
            Failure::new("broken_pipe", "output closed")
        } else {
            Failure::new("output_failed", format!("could not write the output: {e}"))
        }
    }
}

/// Buffered stdout that reports write errors instead of panicking.
pub struct Out {
    inner: BufWriter<StdoutLock<'static>>,
}

impl Out {
    /// Locks stdout.
    pub fn new() -> Self {
        Self {
            inner: BufWriter::new(io::stdout().lock()),
        }
    }

    /// Writes one line.
    pub fn line(&mut self, text: impl Display) -> Result<(), Failure> {
        writeln!(self.inner, "{text}")?;
        Ok(())
    }

    /// Writes a value as one line of JSON.
    pub fn json(&mut self, value: &impl Serialize) -> Result<(), Failure> {
        serde_json::to_writer(&mut self.inner, value).map_err(json_failure)?;
        writeln!(self.inner)?;
        Ok(())
    }

    /// Writes a value as JSON, with nothing after it (part of a larger document).
    pub fn json_fragment(&mut self, value: &impl Serialize) -> Result<(), Failure> {
        serde_json::to_writer(&mut self.inner, value).map_err(json_failure)
    }

    /// Writes a value as indented JSON.
    pub fn json_pretty(&mut self, value: &impl Serialize) -> Result<(), Failure> {
        serde_json::to_writer_pretty(&mut self.inner, value).map_err(json_failure)?;
        writeln!(self.inner)?;
        Ok(())
    }

    /// Writes text as is.
    pub fn raw(&mut self, text: &str) -> Result<(), Failure> {
        self.inner.write_all(text.as_bytes())?;
        Ok(())
    }

    /// Flushes; call before returning.
    pub fn finish(mut self) -> Result<(), Failure> {
        self.inner.flush()?;
        Ok(())
    }
}

/// A warning or error line on stderr. A closed stderr is ignored: there is nobody to tell.
pub fn warn(text: impl Display) {
    let _ = writeln!(io::stderr().lock(), "{text}");
}

/// Reports a failure: the sentence on stderr and, with `--json`, the error object on stdout.
pub fn report(failure: &Failure, json: bool) {
    if failure.is_broken_pipe() {
        return;
    }
    warn(format_args!("reachlab: error: {}", failure.message));
    if json {
        let mut obj = Map::new();
        obj.insert("error".into(), Value::String(failure.message.clone()));
        obj.insert("code".into(), Value::String(failure.code.into()));
        for (k, v) in &failure.extra {
            obj.insert(k.clone(), v.clone());
        }
        let mut out = Out::new();
        // Nothing more can be done if stdout fails here too.
        let _ = out.json(&Value::Object(obj)).and_then(|()| out.finish());
    }
}

/// A number with `decimals` places, never as `-0.000` (a rounded-away sign only confuses).
pub fn fixed(v: f32, decimals: usize) -> String {
    let mut s = String::new();
    write_fixed(&mut s, v, decimals);
    s
}

/// [`fixed`], appended to `out`.
pub fn write_fixed(out: &mut String, v: f32, decimals: usize) {
    use std::fmt::Write as _;
    let start = out.len();
    // Writing to a String cannot fail.
    let _ = write!(out, "{v:.decimals$}");
    if let Some(rest) = out[start..].strip_prefix('-')
        && rest.bytes().all(|b| b == b'0' || b == b'.')
    {
        out.remove(start);
    }
}

/// Three numbers with `decimals` places, separated by `, `.
pub fn xyz(v: [f32; 3], decimals: usize) -> String {
    format!(
        "{}, {}, {}",
        fixed(v[0], decimals),
        fixed(v[1], decimals),
        fixed(v[2], decimals)
    )
}

/// A JSON write that failed: a closed pipe stays an I/O failure (handled quietly), anything else
/// says so.
fn json_failure(e: serde_json::Error) -> Failure {
    if e.is_io() {
        Failure::from(io::Error::from(e))
    } else {
        Failure::new("output_failed", format!("could not write JSON: {e}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_negative_zero() {
        assert_eq!(fixed(-0.0, 4), "0.0000");
        assert_eq!(fixed(-0.00001, 4), "0.0000");
        assert_eq!(fixed(-0.5, 1), "-0.5");
        assert_eq!(xyz([1.0, -2.0, -0.0], 1), "1.0, -2.0, 0.0");
        let mut s = "x=".to_owned();
        write_fixed(&mut s, -0.00001, 2);
        assert_eq!(s, "x=0.00");
    }
}
