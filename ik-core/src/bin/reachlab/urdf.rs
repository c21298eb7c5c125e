//! `reachlab urdf`: the arm as a URDF document on stdout.

use ik_core::Arm;

use crate::output::{EXIT_OK, Failure, Out};

/// `reachlab urdf`. The output is XML with or without `--json` (URDF is already machine-readable).
pub fn run(arm: &Arm) -> Result<u8, Failure> {
    let mut text = String::new();
    ik_core::urdf::write_urdf(arm, &mut text).map_err(|_| {
        let why = arm
            .validate()
            .err()
            .map_or_else(|| "formatting failed".to_owned(), |e| e.to_string());
        Failure::new(
            "bad_arm",
            format!("cannot write a URDF for this arm: {why}"),
        )
    })?;
    let mut out = Out::new();
    out.raw(&text)?;
    out.finish()?;
    Ok(EXIT_OK)
}
