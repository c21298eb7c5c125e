//! `--arm FILE` and `reachlab arm`: the arm description as JSON.

use std::io::Read;
use std::path::Path;

use ik_core::Arm;
use ik_core::arm::{ARM_FILE_VERSION, ArmFile, ArmFileVersion};

use crate::csv::{abridged, decode_text};
use crate::output::{EXIT_OK, Failure, Out};

/// Largest arm file read (bytes). A complete arm file is about 2 KB; anything near this is not one.
pub const MAX_ARM_FILE_BYTES: u64 = 1_000_000;
/// Longest parser message quoted (characters): a bad key or string is echoed by the parser, and a
/// file may hold a very long one.
const MAX_PARSER_MESSAGE: usize = 300;

/// The arm in `path` (validated), or the paper's arm when there is none.
pub fn load(path: Option<&Path>) -> Result<Arm, Failure> {
    let Some(path) = path else {
        return Ok(Arm::paper());
    };
    let shown = path.display().to_string();
    let bad = |message: String| Failure::new("bad_arm_file", message).with("file", &shown);
    let cannot_read = |e: std::io::Error| {
        bad(format!(
            "cannot read arm file {shown}: {e}; give the path of a JSON file as `reachlab arm` prints it"
        ))
    };
    let file = std::fs::File::open(path).map_err(cannot_read)?;
    // At most one byte more than the limit is read, whatever the file is (a pipe has no size).
    let mut bytes = Vec::new();
    file.take(MAX_ARM_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(cannot_read)?;
    parse(bytes, &shown)
}

/// An arm from the bytes of an arm file (named `shown` in messages): size, UTF-8 (a leading
/// byte-order mark dropped), the format's version (one newer than this build reads is refused
/// before its fields are), JSON with the line and column of a syntax error, then
/// `Arm::validate`'s reason.
pub fn parse(bytes: Vec<u8>, shown: &str) -> Result<Arm, Failure> {
    let bad = |message: String| Failure::new("bad_arm_file", message).with("file", shown);
    if bytes.len() as u64 > MAX_ARM_FILE_BYTES {
        return Err(bad(format!(
            "arm file {shown} is larger than {} MB; an arm file is about 2 KB of JSON as `reachlab arm` prints it",
            MAX_ARM_FILE_BYTES / 1_000_000
        )));
    }
    let text = decode_text(bytes, &format!("arm file {shown}"))
        .map_err(|f| bad(format!("{}, as `reachlab arm` prints it", f.message)))?;
    // The version first, wherever it is in the file (ik_core::arm::ArmFileVersion): a newer
    // file's fields are not this build's to judge. A text that does not read even as that is
    // read as the arm file below, for the parser's reason.
    if let Ok(probe) = serde_json::from_str::<ArmFileVersion>(&text) {
        probe.check().map_err(|e| {
            bad(format!("arm file {shown} cannot be read: {e}"))
                .with("file_version", e.found)
                .with("newest_version", ARM_FILE_VERSION)
        })?;
    }
    let file = serde_json::from_str::<ArmFile>(&text).map_err(|e| {
        let mut f = bad(format!(
            "arm file {shown} is not a usable arm description: {}; run `reachlab arm` for a complete example to edit",
            abridged(&e.to_string(), MAX_PARSER_MESSAGE)
        ));
        if e.line() > 0 {
            f = f.with("line", e.line()).with("column", e.column());
        }
        f
    })?;
    Arm::try_from(file).map_err(|e| {
        bad(format!(
            "arm file {shown} describes an arm that cannot work: {e}"
        ))
    })
}

/// `reachlab arm`: the arm as indented JSON (already machine-readable, with or without `--json`),
/// in the current format version (`ik_core::arm::ARM_FILE_VERSION`).
pub fn run(arm: &Arm) -> Result<u8, Failure> {
    let mut out = Out::new();
    out.json_pretty(arm)?;
    out.finish()?;
    Ok(EXIT_OK)
}
