//! `reachlab`: the command-line front end of ik-core. This file only parses the arguments and
//! hands each subcommand to its module; `--help` explains everything.

mod args;
mod arm;
mod calibrate;
#[cfg(test)]
mod campaign;
mod csv;
mod fk;
mod lesson;
mod output;
mod plot;
mod program;
mod solve;
mod solve_csv;
mod stats;
mod urdf;

use std::process::ExitCode;

use clap::Parser;

use crate::args::{Cli, Command};
use crate::output::Failure;

fn dispatch(cli: &Cli) -> Result<u8, Failure> {
    // `stats` and `plot` compare measurements with targets (the predicted band needs the arm),
    // and `lesson` reads a file: no arm.
    match &cli.command {
        Command::Stats(a) => return stats::run(a, cli.json),
        Command::Plot(a) if !a.predicted => return plot::run(a, None, cli.json),
        Command::Lesson(a) => return lesson::run(a, cli.json),
        _ => {}
    }
    let arm = arm::load(cli.arm.as_deref())?;
    match &cli.command {
        Command::Solve(a) => match &a.csv {
            Some(path) => solve_csv::run(&arm, path, solve::policy(a.pitch, a.prefer)?, cli.json),
            None => solve::run(&arm, a, cli.json),
        },
        Command::Fk(a) => fk::run(&arm, a, cli.json),
        Command::Stats(a) => stats::run(a, cli.json),
        Command::Plot(a) => plot::run(a, Some(&arm), cli.json),
        Command::Urdf => urdf::run(&arm),
        Command::Arm => arm::run(&arm),
        Command::Program(a) => program::run(&arm, a, cli.json),
        Command::Calibrate(a) => calibrate::run(&arm, a, cli.json),
        Command::Lesson(a) => lesson::run(a, cli.json),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(&cli) {
        Ok(code) => ExitCode::from(code),
        Err(f) if f.is_broken_pipe() => ExitCode::SUCCESS,
        Err(f) => {
            output::report(&f, cli.json);
            ExitCode::from(f.exit)
        }
    }
}
