//! Running child processes: print the command line, run it, turn a failure into an error.

use std::env;
use std::ffi::OsStr;
use std::process::Command;

use anyhow::{Context, Result, bail};

/// A `cargo` command: the cargo that runs xtask (`$CARGO`), so the pinned toolchain is used.
#[must_use]
pub fn cargo() -> Command {
    Command::new(env::var_os("CARGO").unwrap_or_else(|| "cargo".into()))
}

/// The command line as a person would type it.
#[must_use]
pub fn display(cmd: &Command) -> String {
    let program = cmd.get_program();
    // `$CARGO` is an absolute path into rustup's toolchains; show what to type instead.
    let program = if program == env::var_os("CARGO").unwrap_or_default().as_os_str() {
        OsStr::new("cargo")
    } else {
        program
    };
    let mut line = program.to_string_lossy().into_owned();
    for arg in cmd.get_args() {
        let arg = arg.to_string_lossy();
        line.push(' ');
        if arg.is_empty() || arg.contains(char::is_whitespace) {
            line.push_str(&format!("'{arg}'"));
        } else {
            line.push_str(&arg);
        }
    }
    line
}

/// Runs `cmd` with inherited stdio; an error when it cannot start or exits unsuccessfully.
///
/// # Errors
/// When the program is missing or exits with a failure status.
pub fn run(cmd: &mut Command) -> Result<()> {
    let line = display(cmd);
    println!("$ {line}");
    let status = cmd
        .status()
        .with_context(|| format!("could not start `{line}` (is it installed and on PATH?)"))?;
    if !status.success() {
        bail!("`{line}` failed ({status})");
    }
    Ok(())
}

/// Runs `cmd` with its stdout captured (stderr inherited) and returns it; an error as [`run`].
///
/// # Errors
/// When the program is missing or exits with a failure status.
pub fn stdout(cmd: &mut Command) -> Result<String> {
    let line = display(cmd);
    println!("$ {line}");
    let out = cmd
        .stderr(std::process::Stdio::inherit())
        .output()
        .with_context(|| format!("could not start `{line}` (is it installed and on PATH?)"))?;
    if !out.status.success() {
        bail!("`{line}` failed ({})", out.status);
    }
    String::from_utf8(out.stdout).with_context(|| format!("`{line}` printed non-UTF-8"))
}
