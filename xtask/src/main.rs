//! reachlab's build and test entry points, run as `cargo xtask <command>`.
//!
//! - `dist [--hooks]` builds the page into `dist/` (wasm with LTO, JS bindings, `index.html`,
//!   `assets/`) and the chip image's parts into `dist/firmware/`; `--hooks` builds the test-only
//!   page with the JavaScript test hooks instead.
//! - `serve [--port N]` builds it and serves `dist/` on 127.0.0.1.
//! - `test [STEP…]` runs every check CI runs, in order, and stops at the first failure.
//! - `bench [--quick]` measures the page in headless Chromium (wasm size with and without
//!   wasm-opt, first frame, script per frame, the 10⁶-sample workspace map) and prints the goals.
//! - `bench firmware [--base COMMIT]` counts the instructions of one on-device solve on the
//!   ESP32-C3 in its emulator, for this tree's ik-core and the base commit's (`solve_cost`).
//!
//! Everything runs through ordinary `cargo`, `rustup`, `npm` and `node` invocations, printed as they
//! run, so any step can be repeated by hand.

mod bench;
mod chip;
mod cmd;
mod dist;
mod firmware;
mod fixture;
mod offline;
mod serve;
mod solve_cost;
mod test;
mod vendor;
mod workspace;

use std::env;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};

use crate::workspace::Workspace;

const USAGE: &str = "\
usage: cargo xtask <command>

commands:
  dist [--hooks]     build the page into dist/ (wasm32, LTO, JS bindings, assets, the
                     flasher esptool-js vendored from app/js by npm ci) and
                     the ESP32-C3 image's parts with manifest.json into dist/firmware/;
                     --hooks: the test-only page with the JS test hooks, into
                     target/xtask/dist-hooks/ (never shipped)
  serve [--port N]   build the page and serve dist/ at http://127.0.0.1:N/ (default 8080)
  test [STEP...]     run the checks CI runs, in order, stopping at the first failure;
                     name steps to run only those (`cargo xtask test --list` lists them)
  bench [--quick]    measure the page in headless Chromium: wasm size with and without
                     wasm-opt, first frame, script per frame, the 10^6-sample workspace map
  bench firmware [--base COMMIT] [--icount-shift N]
                     instructions per on-device solve on the ESP32-C3, counted by its
                     emulator (QEMU -icount), this tree's ik-core against COMMIT's
                     (default a561706); fails loudly without an emulator
  help               this text
";

fn main() -> ExitCode {
    let args: Vec<String> = env::args().skip(1).collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("xtask: error: {error:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &[String]) -> Result<()> {
    let ws = Workspace::locate()?;
    let Some((command, rest)) = args.split_first() else {
        print!("{USAGE}");
        bail!("no command given");
    };
    match command.as_str() {
        "dist" => dist::dist(&ws, parse_dist(rest)?).map(|_| ()),
        "serve" => serve::serve_command(&ws, parse_port(rest)?),
        "test" => test::test_command(&ws, rest),
        "bench" => match rest.split_first() {
            Some((sub, args)) if sub == "firmware" => solve_cost::command(&ws, args),
            _ => bench::bench_command(&ws, rest),
        },
        "help" | "--help" | "-h" => {
            print!("{USAGE}");
            Ok(())
        }
        other => {
            print!("{USAGE}");
            bail!("unknown command `{other}`")
        }
    }
}

/// `dist` alone builds the shipped page; `dist --hooks` the test-only one.
fn parse_dist(rest: &[String]) -> Result<dist::Page> {
    match rest {
        [] => Ok(dist::Page::Shipped),
        [flag] if flag == "--hooks" => Ok(dist::Page::WithHooks),
        [arg, ..] => bail!("unexpected argument `{arg}` (dist takes only `--hooks`)"),
    }
}

/// `--port N` or `--port=N`; 8080 when absent.
fn parse_port(rest: &[String]) -> Result<u16> {
    let mut port = 8080;
    let mut it = rest.iter();
    while let Some(arg) = it.next() {
        let value = if arg == "--port" {
            it.next().context("`--port` needs a number")?.as_str()
        } else if let Some(v) = arg.strip_prefix("--port=") {
            v
        } else {
            bail!("unexpected argument `{arg}` (serve takes only `--port N`)");
        };
        port = value
            .parse()
            .with_context(|| format!("`--port {value}` is not a port number"))?;
    }
    Ok(port)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn strings(args: &[&str]) -> Vec<String> {
        args.iter().map(|s| (*s).to_owned()).collect()
    }

    #[test]
    fn port_parsing() {
        assert_eq!(parse_port(&[]).unwrap(), 8080);
        assert_eq!(parse_port(&strings(&["--port", "9000"])).unwrap(), 9000);
        assert_eq!(parse_port(&strings(&["--port=0"])).unwrap(), 0);
        assert!(parse_port(&strings(&["--port"])).is_err());
        assert!(parse_port(&strings(&["--port", "http"])).is_err());
        assert!(parse_port(&strings(&["--verbose"])).is_err());
    }

    #[test]
    fn dist_parsing() {
        assert_eq!(parse_dist(&[]).unwrap(), dist::Page::Shipped);
        assert_eq!(
            parse_dist(&strings(&["--hooks"])).unwrap(),
            dist::Page::WithHooks
        );
        assert!(parse_dist(&strings(&["--hook"])).is_err());
        assert!(parse_dist(&strings(&["--hooks", "x"])).is_err());
    }
}
