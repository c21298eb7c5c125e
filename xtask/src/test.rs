//! `cargo xtask test`: every check CI runs, in order, stopping at the first failure.

use std::fmt::Write as _;
use std::fs;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};

use crate::dist::{self, Page, RISCV_TARGET};
use crate::serve::Server;
use crate::workspace::Workspace;
use crate::{cmd, fixture};

/// Where Debian's chromium package puts the browser; the specs launch exactly this one.
const CHROMIUM: &str = "/usr/bin/chromium";
/// Where the browser tests mount `dist/`: a sub-path, as GitHub Pages serves a project.
const E2E_MOUNT: &str = "/reachlab/";
/// The browser specs that start the ESP32-C3 emulator (Install firmware against its ROM): run
/// with the emulator found as the chip step finds it, or left out, loudly, without one.
const EMULATOR_SPECS: &[&str] = &["install-chip.test.mjs"];

/// One step of the run.
struct Step {
    name: &'static str,
    about: &'static str,
    run: fn(&Workspace) -> Result<()>,
}

/// How a step ended when it did not fail.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Outcome {
    Passed,
    /// A step that needs a tool this machine lacks said so (loudly) and ran nothing.
    NotRun,
}

thread_local! {
    /// Set by a step that did not run (see [`Outcome::NotRun`]); read after each step.
    static NOT_RUN: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Marks the current step as not run (it has printed why).
fn not_run() {
    NOT_RUN.with(|n| n.set(true));
}

/// The features of every host build here: the `test` step's, and the CLI and simulator that the
/// `serial` and `e2e` steps run. One feature set is one build of ik-core and the firmware's
/// library (and of their dependencies' features) for all of them; a step of its own per feature
/// set (`cargo test -p ik-core --features cli`, `-p firmware --features sim`) rebuilt them, 438 s
/// and 139 s of a fresh machine's 2 990 s run (2026-12-22).
const HOST_FEATURES: &str = "ik-core/cli,firmware/sim";

const STEPS: &[Step] = &[
    Step {
        name: "targets",
        about: "rustup target add wasm32-unknown-unknown riscv32imc-unknown-none-elf",
        run: dist::add_targets,
    },
    Step {
        name: "fmt",
        about: "cargo fmt --all --check",
        run: |ws| cargo(ws, &["fmt", "--all", "--check"]),
    },
    Step {
        name: "clippy",
        about: "cargo clippy --workspace --all-targets --features ik-core/cli,firmware/sim -- -D warnings",
        // The host tests' features, so the CLI's and the simulator's code is linted too.
        run: |ws| {
            cargo(
                ws,
                &[
                    "clippy",
                    "--workspace",
                    "--all-targets",
                    "--features",
                    HOST_FEATURES,
                    "--",
                    "-D",
                    "warnings",
                ],
            )
        },
    },
    Step {
        name: "clippy-wasm",
        about: "clippy on the page for wasm32, shipped and with the test hooks (the wgpu half)",
        run: |ws| {
            for features in [&[][..], &["--features", "test-hooks"][..]] {
                let mut args = vec!["clippy", "--package", "app", "--target", dist::WASM_TARGET];
                args.extend_from_slice(features);
                args.extend_from_slice(&["--", "-D", "warnings"]);
                cargo(ws, &args)?;
            }
            Ok(())
        },
    },
    Step {
        name: "clippy-cli",
        about: "clippy on ik-core with every feature (the reachlab CLI and its tests)",
        run: |ws| {
            cargo(
                ws,
                &[
                    "clippy",
                    "--package",
                    "ik-core",
                    "--all-targets",
                    "--all-features",
                    "--",
                    "-D",
                    "warnings",
                ],
            )
        },
    },
    Step {
        name: "test",
        about: "cargo test --workspace --features ik-core/cli,firmware/sim (host: the CLI's tests, Table II among them, and the pty simulator's)",
        run: |ws| cargo(ws, &["test", "--workspace", "--features", HOST_FEATURES]),
    },
    Step {
        name: "no-std",
        about: "ik-core without std (libm) for the ESP32-C3 target",
        run: |ws| {
            cargo(
                ws,
                &[
                    "build",
                    "--package",
                    "ik-core",
                    "--no-default-features",
                    "--features",
                    "libm",
                    "--target",
                    RISCV_TARGET,
                ],
            )
        },
    },
    Step {
        name: "firmware",
        about: "the ESP32-C3 image (USB-Serial-JTAG and UART0; -p firmware alone, so no features unify)",
        // The same build `dist-firmware` lays out, with its build id read back.
        run: |ws| crate::firmware::build_elf(ws).map(|elf| println!("build id: {}", elf.build)),
    },
    Step {
        name: "serial",
        about: "pyserial against firmware-sim (tests/serial, python3 -m unittest)",
        run: serial,
    },
    Step {
        name: "dist",
        about: "the page: wasm with LTO, bindings, esptool-js vendored from app/js (npm ci), dist/ (no test hooks exported)",
        run: |ws| dist::build(ws, Page::Shipped).map(|_| ()),
    },
    Step {
        name: "dist-firmware",
        about: "the ESP32-C3 image's parts and manifest.json in dist/firmware/ (espflash's library)",
        run: crate::firmware::write,
    },
    Step {
        name: "chip",
        about: "dist/firmware/ booted in the ESP32-C3 emulator: the serial suite on its UART0",
        run: |ws| {
            if !crate::chip::run(ws)? {
                not_run();
            }
            Ok(())
        },
    },
    Step {
        name: "dist-hooks",
        about: "the test-only page with the JS test hooks, target/xtask/dist-hooks/",
        run: |ws| dist::build(ws, Page::WithHooks).map(|_| ()),
    },
    Step {
        name: "chromium",
        about: "Debian's chromium at /usr/bin/chromium, installed with apt-get when missing",
        run: ensure_chromium,
    },
    Step {
        name: "npm",
        about: "npm ci in tests/e2e (playwright-core, pngjs, pixelmatch, axe-core; no browser download)",
        run: npm_ci,
    },
    Step {
        name: "e2e",
        about: "the browser specs (node --test) against dist/ served on a free port",
        run: e2e,
    },
];

/// `cargo xtask test [--list] [STEP…]`.
///
/// # Errors
/// The first failing step, by name.
pub fn test_command(ws: &Workspace, args: &[String]) -> Result<()> {
    if args.iter().any(|a| a == "--list") {
        for step in STEPS {
            println!("{:<14} {}", step.name, step.about);
        }
        return Ok(());
    }
    for arg in args {
        if !STEPS.iter().any(|s| s.name == arg) {
            bail!("no step `{arg}` (`cargo xtask test --list` lists them)");
        }
    }
    let chosen: Vec<&Step> = STEPS
        .iter()
        .filter(|s| args.is_empty() || args.iter().any(|a| a == s.name))
        .collect();

    let started = Instant::now();
    let mut times: Vec<(&str, Duration, Result<Outcome, ()>)> = Vec::new();
    for (i, step) in chosen.iter().enumerate() {
        println!(
            "\n==> [{}/{}] {}: {}",
            i + 1,
            chosen.len(),
            step.name,
            step.about
        );
        let t = Instant::now();
        NOT_RUN.with(|n| n.set(false));
        let result = (step.run)(ws);
        let outcome = match &result {
            Ok(()) if NOT_RUN.with(std::cell::Cell::get) => Ok(Outcome::NotRun),
            Ok(()) => Ok(Outcome::Passed),
            Err(_) => Err(()),
        };
        times.push((step.name, t.elapsed(), outcome));
        if let Err(error) = result {
            print!("{}", summary(&times));
            println!(
                "xtask test: FAILED at step `{}` after {} ({} of {} steps passed); rerun it alone with `cargo xtask test {}`",
                step.name,
                seconds(started.elapsed()),
                i,
                chosen.len(),
                step.name
            );
            return Err(error.context(format!("step `{}` failed", step.name)));
        }
    }
    print!("{}", summary(&times));
    let skipped: Vec<&str> = times
        .iter()
        .filter(|(_, _, o)| *o == Ok(Outcome::NotRun))
        .map(|(name, _, _)| *name)
        .collect();
    if skipped.is_empty() {
        println!(
            "xtask test: all {} steps passed in {}",
            chosen.len(),
            seconds(started.elapsed())
        );
    } else {
        println!(
            "xtask test: {} steps passed in {}; {} DID NOT RUN (a tool is missing; the step said which and how to get it): {}",
            chosen.len() - skipped.len(),
            seconds(started.elapsed()),
            skipped.len(),
            skipped.join(", ")
        );
    }
    Ok(())
}

fn summary(times: &[(&str, Duration, Result<Outcome, ()>)]) -> String {
    let mut out = String::from("\nstep            time      result\n");
    for (name, time, ok) in times {
        let _ = writeln!(
            out,
            "{name:<14} {:>8}   {}",
            seconds(*time),
            match ok {
                Ok(Outcome::Passed) => "ok",
                Ok(Outcome::NotRun) => "DID NOT RUN",
                Err(()) => "FAILED",
            }
        );
    }
    out
}

fn seconds(d: Duration) -> String {
    format!("{:.1} s", d.as_secs_f64())
}

fn cargo(ws: &Workspace, args: &[&str]) -> Result<()> {
    cmd::run(cmd::cargo().current_dir(&ws.root).args(args))
}

/// Installs Debian's chromium when `/usr/bin/chromium` is missing. Needs root (CI and these
/// machines run as root); the browser specs fail, never skip, without it.
pub(crate) fn ensure_chromium(_: &Workspace) -> Result<()> {
    if Path::new(CHROMIUM).exists() {
        println!("{CHROMIUM} is there");
        return Ok(());
    }
    println!("{CHROMIUM} is missing; installing Debian's chromium");
    let apt = |args: &[&str]| {
        cmd::run(
            Command::new("apt-get")
                .args(args)
                .env("DEBIAN_FRONTEND", "noninteractive"),
        )
    };
    apt(&["update", "-q"])?;
    apt(&["install", "-y", "-q", "chromium"])?;
    if !Path::new(CHROMIUM).exists() {
        bail!("apt-get installed chromium but {CHROMIUM} is still missing");
    }
    Ok(())
}

/// Builds the `reachlab` CLI (the lab spec checks the page's numbers against `reachlab stats` on
/// the file the page exported) and returns its path.
fn build_cli(ws: &Workspace) -> Result<std::path::PathBuf> {
    cargo(
        ws,
        &[
            "build",
            "--workspace",
            "--features",
            HOST_FEATURES,
            "--bin",
            "reachlab",
        ],
    )?;
    Ok(ws.target_dir.join("debug").join("reachlab"))
}

/// Builds `firmware-sim` (the `serial` and `e2e` steps run it) and returns its path.
fn build_sim(ws: &Workspace) -> Result<std::path::PathBuf> {
    cargo(
        ws,
        &[
            "build",
            "--workspace",
            "--features",
            HOST_FEATURES,
            "--bin",
            "firmware-sim",
        ],
    )?;
    Ok(ws.target_dir.join("debug").join("firmware-sim"))
}

/// Builds `firmware-sim`, installs pyserial from `tests/serial/requirements.txt` and runs the
/// Python tests, which talk to the simulator through its pseudo-terminal like any serial client.
fn serial(ws: &Workspace) -> Result<()> {
    let sim = build_sim(ws)?;
    let dir = ws.root.join("tests").join("serial");
    cmd::run(
        Command::new("python3")
            .args([
                "-m",
                "pip",
                "install",
                "--quiet",
                "--disable-pip-version-check",
                "-r",
            ])
            .arg(dir.join("requirements.txt")),
    )?;
    cmd::run(
        Command::new("python3")
            .current_dir(&ws.root)
            .args(["-m", "unittest", "discover", "-s", "tests/serial", "-v"])
            .env("FIRMWARE_SIM", &sim),
    )
}

pub(crate) fn npm_ci(ws: &Workspace) -> Result<()> {
    cmd::run(
        Command::new("npm")
            .current_dir(ws.e2e_dir())
            .args(["ci", "--no-audit", "--no-fund"])
            .env("PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD", "1"),
    )
}

/// Writes the fixture, builds `firmware-sim` (the Web Serial specs bridge a stand-in port to it,
/// path in `FIRMWARE_SIM`) and the CLI (`REACHLAB_CLI`), serves `dist/` (`REACHLAB_URL`) and the test-only page with the hooks
/// (`REACHLAB_HOOKS_URL`, only the specs that call a hook use it) under [`E2E_MOUNT`] on free
/// ports in this process, and runs every `tests/e2e/*.test.mjs` with node's test runner; the
/// [`EMULATOR_SPECS`] get the emulator in `REACHLAB_ESP_QEMU` (and `REACHLAB_ESP_QEMU_BIOS`), or,
/// without one, are left out and the step says so and counts as not run.
fn e2e(ws: &Workspace) -> Result<()> {
    let sim = build_sim(ws)?;
    let cli = build_cli(ws)?;
    let dir = ws.e2e_dir();
    let fixture_path = ws.target_dir.join("e2e").join("expected.json");
    fixture::write(&fixture_path)?;
    let screenshots = ws.target_dir.join("screenshots");
    fs::create_dir_all(&screenshots)
        .with_context(|| format!("creating {}", screenshots.display()))?;

    let mut specs: Vec<String> = fs::read_dir(&dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|name| name.ends_with(".test.mjs"))
        .collect();
    specs.sort();
    if specs.is_empty() {
        bail!("no *.test.mjs specs in {}", dir.display());
    }

    let emulator = crate::chip::find()?;
    if emulator.is_none() {
        specs.retain(|s| !EMULATOR_SPECS.contains(&s.as_str()));
        println!(
            "{}",
            crate::chip::specs_not_run_message(&EMULATOR_SPECS.join(", "))
        );
        not_run();
    }

    let server = Server::bind("127.0.0.1:0", &Page::Shipped.dir(ws), E2E_MOUNT)?;
    let url = server.url()?;
    server.spawn();
    println!("serving dist/ at {url}");
    let hooks_dir = Page::WithHooks.dir(ws);
    if !hooks_dir.join("index.html").exists() {
        bail!(
            "{} is missing: build the test-only page first (`cargo xtask test dist-hooks` or `cargo xtask dist --hooks`)",
            hooks_dir.display()
        );
    }
    let hooks_server = Server::bind("127.0.0.1:0", &hooks_dir, E2E_MOUNT)?;
    let hooks_url = hooks_server.url()?;
    hooks_server.spawn();
    println!("serving the test-only page at {hooks_url}");
    let mut node = Command::new("node");
    node.current_dir(&dir)
        .arg("--test")
        .args(&specs)
        .env("REACHLAB_URL", &url)
        .env("REACHLAB_HOOKS_URL", &hooks_url)
        .env("REACHLAB_FIXTURE", &fixture_path)
        .env("REACHLAB_SCREENSHOTS", &screenshots)
        .env("FIRMWARE_SIM", &sim)
        .env("REACHLAB_CLI", &cli);
    if let Some(emulator) = &emulator {
        println!(
            "emulator for {}: {}",
            EMULATOR_SPECS.join(", "),
            emulator.binary.display()
        );
        node.env(crate::chip::QEMU_VAR, &emulator.binary);
        if let Some(bios) = &emulator.bios {
            node.env(crate::chip::QEMU_BIOS_VAR, bios);
        }
    }
    cmd::run(&mut node)?;
    if emulator.is_none() {
        // Again after the specs' output, where it is read.
        println!(
            "{}",
            crate::chip::specs_not_run_message(&EMULATOR_SPECS.join(", "))
        );
    }
    Ok(())
}
