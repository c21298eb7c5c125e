//! `--arm FILE` and `reachlab arm`: the arm description as JSON.

use std::path::Path;

use ik_core::Arm;

use crate::output::{EXIT_OK, Failure, Out};

/// The arm in `path` (validated), or the paper's arm when there is none.
pub fn load(path: Option<&Path>) -> Result<Arm, Failure> {
    let Some(path) = path else {
        return Ok(Arm::paper());
    };
    let shown = path.display();
    let text = std::fs::read_to_string(path).map_err(|e| {
        Failure::new(
            "bad_arm_file",
            format!("cannot read arm file {shown}: {e}; give the path of a JSON file as `reachlab arm` prints it"),
        )
        .with("file", shown.to_string())
    })?;
    serde_json::from_str::<Arm>(&text).map_err(|e| {
        Failure::new(
            "bad_arm_file",
            format!(
                "arm file {shown} is not a usable arm description: {e}; run `reachlab arm` for a complete example to edit"
            ),
        )
        .with("file", shown.to_string())
    })
}

/// `reachlab arm`: the arm as indented JSON (already machine-readable, with or without `--json`).
pub fn run(arm: &Arm) -> Result<u8, Failure> {
    let mut out = Out::new();
    out.json_pretty(arm)?;
    out.finish()?;
    Ok(EXIT_OK)
}
