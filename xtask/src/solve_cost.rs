//! `cargo xtask bench firmware`: instructions per on-device solve on the ESP32-C3, counted by the
//! emulator, for this tree's ik-core and for ik-core at a base commit.
//!
//! The measuring program is `firmware/src/bin/solve-cost.rs` (feature `solve-cost`, never in the
//! shipped image): it solves a fixed set of targets with the firmware's own ik-core (soft float,
//! `Solver::solve_near`, as the firmware's `G0`) per pitch policy and prints the chip's SYSTIMER
//! microseconds per batch over UART0. Booted in Espressif's QEMU machine `esp32c3` (found as the
//! chip step finds it, [`chip::find`]) with `-icount shift=N`, every guest instruction moves the
//! virtual clock by exactly 2^N ns, and the SYSTIMER model counts that clock: at the default
//! N = 1, 1 µs read is 500 instructions. (N = 0, 1 ns an instruction, hangs this QEMU's
//! `esp32c3` machine before the ROM prints anything; 1, 3 and 5 run.) The program's first
//! measurement checks it (a loop of exactly 2 000 000 instructions must read 2 000 × 2^N µs);
//! each batch also runs twice over, which must read twice the time. A failed check is an error,
//! never a figure.
//!
//! The base build is the same program and the same firmware (this tree's files, copied) with
//! `ik-core/` taken from the base commit (`git archive`), built in a target directory of its
//! own, so the difference between the two columns is ik-core's alone. Without an emulator the command says loudly that it did not run,
//! and how to get one, and fails.

use std::fmt::Write as _;
use std::fs;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};

use crate::chip::{self, Emulator};
use crate::dist::RISCV_TARGET;
use crate::workspace::Workspace;
use crate::{cmd, firmware};

/// The measuring program's binary and the feature that gates it.
const BIN: &str = "solve-cost";
/// The commit the figures are compared with unless `--base` names another: issue 17's firmware
/// goal is "no regression" from it.
pub const DEFAULT_BASE: &str = "a561706";
/// How long one boot may take to print its last line (the three policies, once and twice,
/// take about a minute on this project's 2-core machine).
const RUN_TIMEOUT: Duration = Duration::from_secs(900);
/// `-icount shift=` unless `--icount-shift` says otherwise: 2 ns an instruction (0 hangs the
/// machine, see the module's notes).
const DEFAULT_SHIFT: u32 = 1;
/// A figure more than this fraction above the base's counts as a regression.
const REGRESSION_TOLERANCE: f64 = 0.001;

/// Why the firmware bench did not run, with how to get an emulator.
#[must_use]
pub fn not_run_message(why: &str) -> String {
    format!(
        "\n\
         ************************************************************************\n\
         THE FIRMWARE BENCH DID NOT RUN: {why}.\n\
         No instructions per on-device solve were measured.\n\
         To run it: build Espressif's QEMU with the esp32c3 machine (README.md,\n\
         \"The chip in an emulator\": lcgamboa/qemu, about 15 minutes) and set\n\
         {}=/path/to/qemu-system-riscv32, or put it on PATH.\n\
         ************************************************************************",
        chip::QEMU_VAR
    )
}

/// What the program printed for one pitch policy.
#[derive(Clone, Debug, PartialEq)]
pub struct PolicyCost {
    /// `auto`, `fixed0`, `fixed-90`.
    pub name: String,
    /// Targets in the batch.
    pub n: u64,
    /// How many of them solved.
    pub solved: u64,
    /// SYSTIMER µs for the batch.
    pub us: u64,
    /// SYSTIMER µs for the batch run twice over.
    pub us_twice: u64,
}

/// Everything one boot printed.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// Instructions of the calibration loop.
    pub calibrate_instructions: u64,
    /// SYSTIMER µs it read.
    pub calibrate_us: u64,
    /// One per policy, in the program's order.
    pub policies: Vec<PolicyCost>,
}

fn field<'a>(line: &'a str, key: &str) -> Result<&'a str> {
    line.split_whitespace()
        .find_map(|kv| kv.strip_prefix(key).and_then(|v| v.strip_prefix('=')))
        .with_context(|| format!("`{line}` has no `{key}=`"))
}

fn number(line: &str, key: &str) -> Result<u64> {
    let v = field(line, key)?;
    v.parse()
        .with_context(|| format!("`{key}={v}` in `{line}` is not a whole number"))
}

/// Reads the program's `solve-cost …` lines (other lines — the ROM's, the bootloader's — are
/// ignored); an error when the calibration, a policy or the closing `end` is missing.
///
/// # Errors
/// When a line is malformed or a part of the report is missing.
pub fn parse(output: &str) -> Result<Report> {
    let mut calibrate = None;
    let mut policies = Vec::new();
    let mut ended = false;
    for line in output.lines().map(str::trim) {
        let Some(rest) = line.strip_prefix("solve-cost ") else {
            continue;
        };
        match rest.split_whitespace().next() {
            Some("calibrate") => {
                calibrate = Some((number(line, "instructions")?, number(line, "us")?));
            }
            Some(kv) if kv.starts_with("policy=") => policies.push(PolicyCost {
                name: field(line, "policy")?.to_owned(),
                n: number(line, "n")?,
                solved: number(line, "solved")?,
                us: number(line, "us")?,
                us_twice: number(line, "us-twice")?,
            }),
            Some("end") => ended = true,
            _ => {}
        }
    }
    let (calibrate_instructions, calibrate_us) =
        calibrate.context("the program printed no `solve-cost calibrate` line")?;
    if policies.is_empty() {
        bail!("the program printed no `solve-cost policy=…` line");
    }
    if !ended {
        bail!("the program did not print `solve-cost end`");
    }
    Ok(Report {
        calibrate_instructions,
        calibrate_us,
        policies,
    })
}

/// Nanoseconds of virtual clock per guest instruction at `shift`.
fn ns_per_instruction(shift: u32) -> f64 {
    f64::from(1u32 << shift)
}

/// Fails unless the clock counted the calibration loop as its instructions (to within the two
/// timer reads and the 1 µs reading) and every batch run twice read twice the time.
///
/// # Errors
/// When either check fails: then the figures are not instruction counts.
pub fn check(report: &Report, shift: u32) -> Result<()> {
    let expected_ns = report.calibrate_instructions as f64 * ns_per_instruction(shift);
    let read_ns = report.calibrate_us as f64 * 1000.0;
    // 1 µs of reading, the two timer reads and the call around the loop: well under 2 µs.
    if (read_ns - expected_ns).abs() > 2000.0 * ns_per_instruction(shift) + expected_ns * 1e-4 {
        bail!(
            "the emulator's clock does not count instructions: a loop of exactly {} instructions \
             read {} µs, not {:.0} (is it Espressif's QEMU, run with -icount shift={shift}?)",
            report.calibrate_instructions,
            report.calibrate_us,
            expected_ns / 1000.0
        );
    }
    for p in &report.policies {
        let twice = 2 * p.us;
        if p.us == 0 || p.us_twice.abs_diff(twice) > 2 + twice / 1000 {
            bail!(
                "policy {}: the batch read {} µs once and {} µs run twice over (expected {twice}): \
                 the count is not repeatable",
                p.name,
                p.us,
                p.us_twice
            );
        }
    }
    Ok(())
}

/// Instructions per solve: the batch's virtual nanoseconds over its targets.
#[must_use]
pub fn per_solve(p: &PolicyCost, shift: u32) -> f64 {
    p.us as f64 * 1000.0 / ns_per_instruction(shift) / p.n as f64
}

/// Builds the measuring program in the workspace at `root` (`-p firmware` alone, as the image)
/// into `target_dir`, and copies its ELF to `keep` (the next build overwrites cargo's copy).
fn build(root: &Path, target_dir: &Path, keep: &Path) -> Result<()> {
    cmd::run(cmd::cargo().current_dir(root).args([
        "build",
        "--package",
        "firmware",
        "--release",
        "--target",
        RISCV_TARGET,
        "--features",
        BIN,
        "--bin",
        BIN,
        "--target-dir",
        &target_dir.to_string_lossy(),
    ]))?;
    let elf = target_dir.join(RISCV_TARGET).join("release").join(BIN);
    fs::copy(&elf, keep)
        .with_context(|| format!("copying {} to {}", elf.display(), keep.display()))?;
    Ok(())
}

/// A copy of this tree's files (tracked and untracked, as git lists them, without ignored ones)
/// at `dir`, with `ik-core/` from `commit` instead.
fn tree_with_base_ik_core(ws: &Workspace, commit: &str, dir: &Path) -> Result<()> {
    if dir.exists() {
        fs::remove_dir_all(dir).with_context(|| format!("removing {}", dir.display()))?;
    }
    fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let listed = cmd::stdout(Command::new("git").current_dir(&ws.root).args([
        "ls-files",
        "--cached",
        "--others",
        "--exclude-standard",
        "-z",
    ]))?;
    // A copy inside the repository (under its `target/`) already gets the repository's cargo
    // configuration, which cargo reads from every folder above the build: a second copy of it
    // would add its linker arguments twice (`-Tlinkall.x` twice: "region 'ICACHE' already
    // defined").
    let nested = dir.starts_with(&ws.root);
    for rel in listed.split('\0').filter(|p| !p.is_empty()) {
        if rel.starts_with("ik-core/") || (nested && rel.starts_with(".cargo/")) {
            continue;
        }
        let from = ws.root.join(rel);
        if !from.is_file() {
            // Deleted in the working tree but still in the index.
            continue;
        }
        let to = dir.join(rel);
        if let Some(parent) = to.parent() {
            fs::create_dir_all(parent).with_context(|| format!("creating {}", parent.display()))?;
        }
        fs::copy(&from, &to).with_context(|| format!("copying {}", from.display()))?;
    }
    let archive = dir.join("ik-core.tar");
    cmd::run(Command::new("git").current_dir(&ws.root).args([
        "archive",
        "--format=tar",
        "-o",
        &archive.to_string_lossy(),
        commit,
        "ik-core",
    ]))?;
    // `-m`: the files get the time of extraction, not the commit's, so cargo sees them change.
    cmd::run(
        Command::new("tar")
            .current_dir(dir)
            .arg("-xmf")
            .arg(&archive),
    )?;
    fs::remove_file(&archive).with_context(|| format!("removing {}", archive.display()))?;
    Ok(())
}

/// Boots `elf` in the emulator with `-icount shift=<shift>` and returns what UART0 printed up to
/// the program's last line. UART0 goes to a file (`-serial stdio` printed nothing from this
/// QEMU when its stdin is not a terminal), read as it grows.
fn boot(emulator: &Emulator, elf: &Path, flash: &Path, shift: u32) -> Result<String> {
    let bytes = fs::read(elf).with_context(|| format!("reading {}", elf.display()))?;
    let (parts, _) = firmware::parts(&bytes)?;
    fs::write(flash, firmware::merged(&parts))
        .with_context(|| format!("writing {}", flash.display()))?;
    let uart = flash.with_extension("uart0.txt");
    if uart.exists() {
        fs::remove_file(&uart).with_context(|| format!("removing {}", uart.display()))?;
    }
    let mut qemu = Command::new(&emulator.binary);
    if let Some(bios) = &emulator.bios {
        qemu.arg("-L").arg(bios);
    }
    qemu.args([
        "-machine", "esp32c3", "-display", "none", "-monitor", "none",
    ])
    .args(["-icount", &format!("shift={shift}")])
    .arg("-drive")
    .arg(format!("file={},if=mtd,format=raw", flash.display()))
    .arg("-serial")
    .arg(format!("file:{}", uart.display()))
    .stdin(Stdio::null())
    .stdout(Stdio::null());
    println!("$ {}", cmd::display(&qemu));
    let mut child = qemu
        .spawn()
        .with_context(|| format!("starting {}", emulator.binary.display()))?;
    let started = Instant::now();
    let mut shown = 0;
    let outcome = loop {
        std::thread::sleep(Duration::from_millis(200));
        let output = fs::read_to_string(&uart).unwrap_or_default();
        // Echo the program's lines as they come (complete lines only).
        let complete = output.rfind('\n').map_or(0, |i| i + 1);
        for line in output[shown.min(complete)..complete].lines() {
            if line.starts_with("solve-cost ") {
                println!("  {line}");
            }
        }
        shown = complete;
        if output.lines().any(|l| l.trim() == "solve-cost end") {
            break Ok(output);
        }
        if let Ok(Some(status)) = child.try_wait() {
            break Err((
                format!("the emulator exited ({status}) before `solve-cost end`"),
                output,
            ));
        }
        if started.elapsed() > RUN_TIMEOUT {
            break Err((
                format!("no `solve-cost end` within {} s", RUN_TIMEOUT.as_secs()),
                output,
            ));
        }
    };
    let _ = child.kill();
    let _ = child.wait();
    match outcome {
        Ok(output) => {
            println!(
                "  ({:.1} s in the emulator)",
                started.elapsed().as_secs_f64()
            );
            Ok(output)
        }
        Err((why, output)) => {
            let lines: Vec<&str> = output.lines().collect();
            bail!(
                "{why} ({}); its UART0 ({}) ended:\n{}",
                emulator.binary.display(),
                uart.display(),
                lines[lines.len().saturating_sub(20)..].join("\n")
            );
        }
    }
}

/// The command's arguments.
#[derive(Clone, Debug, PartialEq, Eq)]
struct Args {
    base: String,
    shift: u32,
}

fn parse_args(args: &[String]) -> Result<Args> {
    let mut parsed = Args {
        base: DEFAULT_BASE.to_owned(),
        shift: DEFAULT_SHIFT,
    };
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--base" => it
                .next()
                .context("`--base` needs a commit")?
                .clone_into(&mut parsed.base),
            "--icount-shift" => {
                let v = it.next().context("`--icount-shift` needs a number")?;
                parsed.shift = v
                    .parse()
                    .ok()
                    .filter(|s| *s <= 10)
                    .with_context(|| format!("`--icount-shift {v}` is not 0 to 10"))?;
            }
            other => bail!(
                "unexpected argument `{other}` (bench firmware takes `--base COMMIT` and `--icount-shift N`)"
            ),
        }
    }
    Ok(parsed)
}

/// How the policies are named in the table.
fn policy_label(name: &str) -> String {
    match name {
        "auto" => "auto pitch".to_owned(),
        "fixed0" => "fixed pitch 0°".to_owned(),
        "fixed-90" => "fixed pitch -90°".to_owned(),
        other => other.to_owned(),
    }
}

/// The printed table: this tree's figures against the base's.
fn render(head: &Report, base: &Report, base_name: &str, shift: u32) -> Result<String> {
    let mut s = String::new();
    let first = head.policies.first().context("no policies")?;
    writeln!(
        s,
        "\nESP32-C3 (RV32IMC, soft float) instructions per on-device solve: ik-core's \
         Solver::solve_near as the firmware's G0 runs it, {} targets (ik_count's set), counted by \
         QEMU -icount shift={shift} ({} ns an instruction)",
        first.n,
        1u32 << shift
    )?;
    writeln!(
        s,
        "  clock check: a loop of exactly {} instructions read {} µs (this tree), {} µs (base)",
        head.calibrate_instructions, head.calibrate_us, base.calibrate_us
    )?;
    let base_col = format!("ik-core at {base_name}");
    writeln!(
        s,
        "  {:<18} {:>12} {:>22} {:>9}  solved",
        "", "this tree", base_col, "change"
    )?;
    for p in &head.policies {
        let b = base
            .policies
            .iter()
            .find(|b| b.name == p.name)
            .with_context(|| format!("the base build printed no policy {}", p.name))?;
        let (now, then) = (per_solve(p, shift), per_solve(b, shift));
        let change = (now / then - 1.0) * 100.0;
        let verdict = if now <= then * (1.0 + REGRESSION_TOLERANCE) {
            "no regression"
        } else {
            "REGRESSION"
        };
        writeln!(
            s,
            "  {:<18} {now:>12.1} {then:>22.1} {change:>+8.2}%  {}/{} (base {}/{})  {verdict}",
            policy_label(&p.name),
            p.solved,
            p.n,
            b.solved,
            b.n
        )?;
    }
    Ok(s)
}

/// `cargo xtask bench firmware [--base COMMIT] [--icount-shift N]`.
///
/// # Errors
/// When there is no emulator (after saying so loudly), a build or a boot fails, or the clock
/// checks fail.
pub fn command(ws: &Workspace, args: &[String]) -> Result<()> {
    let args = parse_args(args)?;
    let Some(emulator) = chip::find()? else {
        let why = "no ESP32-C3 emulator (REACHLAB_ESP_QEMU unset, none on PATH)";
        println!("{}", not_run_message(why));
        bail!("the firmware bench did not run: {why}");
    };
    println!("emulator: {}", emulator.binary.display());
    let commit = cmd::stdout(Command::new("git").current_dir(&ws.root).args([
        "rev-parse",
        "--verify",
        &format!("{}^{{commit}}", args.base),
    ]))?
    .trim()
    .to_owned();
    let out = ws.target_dir.join("xtask").join("solve-cost");
    fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;

    let head_elf = out.join("solve-cost-tree.elf");
    build(&ws.root, &ws.target_dir, &head_elf)?;
    let base_tree = out.join("base-tree");
    tree_with_base_ik_core(ws, &commit, &base_tree)?;
    let base_elf = out.join("solve-cost-base.elf");
    // A target directory of its own: cargo names a path package's artifacts by its path relative
    // to the workspace, so the copy would otherwise take this tree's ik-core for its own.
    build(&base_tree, &out.join("base-target"), &base_elf)?;

    println!("this tree's ik-core:");
    let head = parse(&boot(
        &emulator,
        &head_elf,
        &out.join("flash-tree.bin"),
        args.shift,
    )?)?;
    check(&head, args.shift)?;
    println!(
        "ik-core at {} ({}):",
        args.base,
        &commit[..12.min(commit.len())]
    );
    let base = parse(&boot(
        &emulator,
        &base_elf,
        &out.join("flash-base.bin"),
        args.shift,
    )?)?;
    check(&base, args.shift)?;
    print!("{}", render(&head, &base, &args.base, args.shift)?);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const OUTPUT: &str = "\
ESP-ROM:esp32c3-api1-20210207
I (12) boot: ESP-IDF v5.1-beta1 2nd stage bootloader
solve-cost begin targets=100 seed=0x2545f491
solve-cost calibrate instructions=2000000 us=2000
solve-cost policy=auto n=100 solved=100 us=1234 us-twice=2468
solve-cost policy=fixed0 n=100 solved=31 us=500 us-twice=1001
solve-cost end
";

    #[test]
    fn the_report_parses_and_passes_its_checks() {
        let r = parse(OUTPUT).unwrap();
        assert_eq!(r.calibrate_instructions, 2_000_000);
        assert_eq!(r.calibrate_us, 2000);
        assert_eq!(r.policies.len(), 2);
        assert_eq!(r.policies[1].name, "fixed0");
        assert_eq!(r.policies[1].solved, 31);
        check(&r, 0).unwrap();
        assert!((per_solve(&r.policies[0], 0) - 12_340.0).abs() < 1e-9);
        // At shift 1 each instruction is 2 ns: the same reading is half the instructions, and
        // the calibration loop should then have read 4000 µs.
        assert!((per_solve(&r.policies[0], 1) - 6_170.0).abs() < 1e-9);
        assert!(check(&r, 1).is_err());
    }

    #[test]
    fn a_clock_that_does_not_count_instructions_or_repeat_is_refused() {
        let wall = OUTPUT.replace("us=2000", "us=12");
        let err = check(&parse(&wall).unwrap(), 0).unwrap_err().to_string();
        assert!(err.contains("does not count instructions"), "{err}");
        let drifting = OUTPUT.replace("us-twice=2468", "us-twice=2600");
        let err = check(&parse(&drifting).unwrap(), 0)
            .unwrap_err()
            .to_string();
        assert!(err.contains("not repeatable"), "{err}");
    }

    #[test]
    fn a_cut_short_or_malformed_report_is_an_error() {
        assert!(parse(&OUTPUT.replace("solve-cost end\n", "")).is_err());
        assert!(parse(&OUTPUT.replace("solve-cost calibrate", "calibrate")).is_err());
        assert!(parse(&OUTPUT.replace("solved=31", "solved=x")).is_err());
        assert!(parse("solve-cost calibrate instructions=1 us=1\nsolve-cost end\n").is_err());
    }

    #[test]
    fn the_table_compares_with_the_base_and_flags_a_regression() {
        let head = parse(OUTPUT).unwrap();
        let slower = parse(&OUTPUT.replace("us=500 us-twice=1001", "us=400 us-twice=800")).unwrap();
        let text = render(&head, &slower, "a561706", 0).unwrap();
        assert!(text.contains("ik-core at a561706"), "{text}");
        let auto = text.lines().find(|l| l.contains("auto pitch")).unwrap();
        assert!(
            auto.contains("12340.0") && auto.contains("+0.00%"),
            "{auto}"
        );
        assert!(auto.ends_with("no regression"), "{auto}");
        let fixed = text.lines().find(|l| l.contains("fixed pitch 0°")).unwrap();
        assert!(
            fixed.contains("+25.00%") && fixed.ends_with("REGRESSION"),
            "{fixed}"
        );
    }

    #[test]
    fn arguments() {
        let s = |v: &[&str]| v.iter().map(|a| (*a).to_owned()).collect::<Vec<_>>();
        assert_eq!(
            parse_args(&[]).unwrap(),
            Args {
                base: DEFAULT_BASE.to_owned(),
                shift: DEFAULT_SHIFT
            }
        );
        let a = parse_args(&s(&["--base", "HEAD~1", "--icount-shift", "3"])).unwrap();
        assert_eq!((a.base.as_str(), a.shift), ("HEAD~1", 3));
        assert!(parse_args(&s(&["--base"])).is_err());
        assert!(parse_args(&s(&["--icount-shift", "64"])).is_err());
        assert!(parse_args(&s(&["--quick"])).is_err());
    }
}
