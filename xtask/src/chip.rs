//! The chip step: `dist/firmware/`'s parts booted in an ESP32-C3 emulator, and the serial suite
//! run against the real image over its UART0.
//!
//! The emulator is Espressif's QEMU machine `esp32c3` (a `qemu-system-riscv32` built from
//! lcgamboa/qemu or espressif/qemu; how to build one: README.md, "The chip in an emulator"). It
//! is found through `REACHLAB_ESP_QEMU`, else `qemu-system-riscv32` on `PATH` that offers the
//! `esp32c3` machine. Without one the step says loudly that it did not run and how to get one;
//! it never passes in silence.

use std::env;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};
use serde_json::Value;

use crate::cmd;
use crate::firmware::{self, CHIP_FAMILY, Part};
use crate::workspace::Workspace;

/// The variable that names the emulator.
pub const QEMU_VAR: &str = "REACHLAB_ESP_QEMU";
/// The ROM image the `esp32c3` machine loads (from QEMU's data folder, `-L`).
const ROM: &str = "esp32c3-rom.bin";

/// An emulator that runs the `esp32c3` machine.
#[derive(Clone, Debug)]
pub struct Emulator {
    /// `qemu-system-riscv32`.
    pub binary: PathBuf,
    /// Its ROM folder when QEMU would not find it by itself (a build tree's `pc-bios/`).
    pub bios: Option<PathBuf>,
}

/// Why the chip step did not run, with how to get an emulator.
#[must_use]
pub fn not_installed_message(why: &str) -> String {
    format!(
        "\n\
         ************************************************************************\n\
         THE CHIP STEP DID NOT RUN: {why}.\n\
         The ESP32-C3 image in dist/firmware/ was built but not booted.\n\
         To run it: build Espressif's QEMU with the esp32c3 machine (README.md,\n\
         \"The chip in an emulator\": lcgamboa/qemu, about 15 minutes) and set\n\
         {QEMU_VAR}=/path/to/qemu-system-riscv32, or put it on PATH.\n\
         ************************************************************************"
    )
}

/// Why the browser specs that flash the emulated chip (`specs`) did not run, with how to get an
/// emulator; the e2e step prints it and reports itself as not run.
#[must_use]
pub fn specs_not_run_message(specs: &str) -> String {
    format!(
        "\n\
         ************************************************************************\n\
         THE EMULATOR SPECS DID NOT RUN: {specs}\n\
         (Install firmware against the ESP32-C3's ROM) need an ESP32-C3 emulator:\n\
         {QEMU_VAR} is unset and no qemu-system-riscv32 with the esp32c3 machine\n\
         is on PATH. The other browser specs ran. To run them: build Espressif's\n\
         QEMU (README.md, \"The chip in an emulator\") and set {QEMU_VAR}.\n\
         ************************************************************************"
    )
}

/// The variable that names the emulator's ROM folder, for specs that start it themselves.
pub const QEMU_BIOS_VAR: &str = "REACHLAB_ESP_QEMU_BIOS";

/// Finds the emulator: `REACHLAB_ESP_QEMU` (an error when it names something unusable), else
/// `qemu-system-riscv32` on `PATH` with the `esp32c3` machine; `Ok(None)` when there is none.
///
/// # Errors
/// When `REACHLAB_ESP_QEMU` is set but is not an emulator with the `esp32c3` machine.
pub fn find() -> Result<Option<Emulator>> {
    if let Some(named) = env::var_os(QEMU_VAR).filter(|v| !v.is_empty()) {
        let binary = PathBuf::from(named);
        if !binary.is_file() {
            bail!("{QEMU_VAR}={} does not exist", binary.display());
        }
        if !has_esp32c3(&binary)? {
            bail!(
                "{QEMU_VAR}={} has no `esp32c3` machine (`-machine help`): it must be Espressif's QEMU",
                binary.display()
            );
        }
        return Ok(Some(Emulator {
            bios: bios_dir(&binary),
            binary,
        }));
    }
    let on_path = env::var_os("PATH")
        .map(|paths| {
            env::split_paths(&paths)
                .map(|dir| dir.join("qemu-system-riscv32"))
                .filter(|p| p.is_file())
                .collect::<Vec<_>>()
        })
        .unwrap_or_default();
    for binary in on_path {
        if has_esp32c3(&binary).unwrap_or(false) {
            return Ok(Some(Emulator {
                bios: bios_dir(&binary),
                binary,
            }));
        }
    }
    Ok(None)
}

fn has_esp32c3(binary: &Path) -> Result<bool> {
    let out = Command::new(binary)
        .args(["-machine", "help"])
        .output()
        .with_context(|| format!("running {} -machine help", binary.display()))?;
    Ok(String::from_utf8_lossy(&out.stdout)
        .lines()
        .any(|l| l.split_whitespace().next() == Some("esp32c3")))
}

/// A build tree keeps the ROM in `pc-bios/` beside or above `build/`; an installed QEMU finds
/// its own.
fn bios_dir(binary: &Path) -> Option<PathBuf> {
    let dir = binary.parent()?;
    [dir.join("pc-bios"), dir.join("..").join("pc-bios")]
        .into_iter()
        .find(|d| d.join(ROM).is_file())
}

/// Reads `dist/firmware/manifest.json` and its parts back, as a flasher would.
///
/// # Errors
/// When the manifest or a part is missing or malformed.
pub fn read_dist(ws: &Workspace) -> Result<Vec<Part>> {
    let dir = firmware::dir(ws);
    let path = dir.join("manifest.json");
    let text = fs::read_to_string(&path).with_context(|| {
        format!(
            "reading {}: build the image's parts first (`cargo xtask test dist-firmware` or `cargo xtask dist`)",
            path.display()
        )
    })?;
    let manifest: Value = serde_json::from_str(&text)
        .with_context(|| format!("{} is not valid JSON", path.display()))?;
    let build = manifest["builds"]
        .as_array()
        .and_then(|b| b.iter().find(|b| b["chipFamily"] == CHIP_FAMILY))
        .with_context(|| format!("{} has no {CHIP_FAMILY} build", path.display()))?;
    let parts = build["parts"]
        .as_array()
        .with_context(|| format!("{}: the build has no parts", path.display()))?;
    parts
        .iter()
        .map(|p| {
            let name = p["path"].as_str().context("a part without a path")?;
            let offset = p["offset"]
                .as_u64()
                .and_then(|o| u32::try_from(o).ok())
                .with_context(|| format!("part {name} has no valid offset"))?;
            let data = fs::read(dir.join(name))
                .with_context(|| format!("reading {}", dir.join(name).display()))?;
            Ok(Part {
                name: name.to_owned(),
                offset,
                data,
            })
        })
        .collect()
}

/// The step: `Ok(true)` when it ran and passed, `Ok(false)` when no emulator is installed (after
/// printing [`not_installed_message`]).
///
/// # Errors
/// When the parts are missing, the emulator is misnamed, or a chip test fails.
pub fn run(ws: &Workspace) -> Result<bool> {
    let Some(emulator) = find()? else {
        println!(
            "{}",
            not_installed_message("no ESP32-C3 emulator (REACHLAB_ESP_QEMU unset, none on PATH)")
        );
        return Ok(false);
    };
    println!(
        "emulator: {}{}",
        emulator.binary.display(),
        emulator
            .bios
            .as_ref()
            .map(|b| format!(" (ROM from {})", b.display()))
            .unwrap_or_default()
    );
    let parts = read_dist(ws)?;
    let out = ws.target_dir.join("chip");
    fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let flash = out.join("flash.bin");
    fs::write(&flash, firmware::merged(&parts))
        .with_context(|| format!("writing {}", flash.display()))?;
    println!(
        "flash: {} ({} parts of dist/firmware/ at their offsets)",
        flash.display(),
        parts.len()
    );
    let mut python = Command::new("python3");
    python
        .current_dir(&ws.root)
        .args(["-m", "unittest", "discover", "-s", "tests/serial", "-v"])
        .env("REACHLAB_DEVICE", "chip")
        .env(QEMU_VAR, &emulator.binary)
        .env("REACHLAB_CHIP_FLASH", &flash)
        .env(
            "REACHLAB_CHIP_PARTS",
            firmware::dir(ws).join("manifest.json"),
        );
    if let Some(bios) = &emulator.bios {
        python.env(QEMU_BIOS_VAR, bios);
    }
    cmd::run(&mut python)?;
    Ok(true)
}
