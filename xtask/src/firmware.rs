//! `dist/firmware/`: the ESP32-C3 image as the parts a flasher writes, with a manifest.
//!
//! The firmware's ELF (`cargo build -p firmware --release --target riscv32imc-unknown-none-elf`,
//! the one image for every C3 board) goes through espflash's library, which lays it out as the
//! ESP-IDF second-stage bootloader (the one espflash carries), the partition table and the app
//! image, each at its flash offset:
//!
//! | file | offset |
//! |---|---|
//! | `bootloader.bin` | 0x0 |
//! | `partition-table.bin` | 0x8000 |
//! | `reachlab.bin` | 0x10000 (the factory app partition) |
//!
//! `manifest.json` lists them in esp-web-tools' format (`name`, `version`, `builds[]` with
//! `chipFamily` and `parts[]` of `path` and `offset`), which esptool-js and esp-web-tools read;
//! `esptool write-flash 0x0 bootloader.bin 0x8000 partition-table.bin 0x10000 reachlab.bin` and
//! `espflash write-bin` take the same parts. No part covers the `nvs` partition, where the
//! firmware keeps its configuration record: an update keeps the arm's settings. [`write`]
//! checks that, and that the app fits its partition.

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use espflash::flasher::{FlashData, FlashMode, FlashSettings, FlashSize};
use espflash::image_format::idf::IdfBootloaderFormat;
use espflash::target::{Chip, XtalFrequency};
use serde_json::json;

use crate::cmd;
use crate::dist::RISCV_TARGET;
use crate::workspace::Workspace;

/// The chip family, as esp-web-tools names it.
pub const CHIP_FAMILY: &str = "ESP32-C3";
/// The flash every C3 module this project targets has (4 MB), in DIO mode (what the bundled
/// bootloader is built for; QIO boards read DIO too).
const FLASH_SIZE: FlashSize = FlashSize::_4Mb;
/// Its size in bytes.
pub const FLASH_BYTES: usize = 4 * 1024 * 1024;
/// The part files, in flash order.
const PART_NAMES: [&str; 3] = ["bootloader.bin", "partition-table.bin", "reachlab.bin"];

/// One part of the image.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Part {
    /// File name in `dist/firmware/`.
    pub name: String,
    /// Flash offset (bytes).
    pub offset: u32,
    /// Its bytes.
    pub data: Vec<u8>,
}

/// `dist/firmware/` under the root.
#[must_use]
pub fn dir(ws: &Workspace) -> PathBuf {
    ws.dist_dir().join("firmware")
}

/// The release ELF of the chip image.
#[must_use]
pub fn elf_path(ws: &Workspace) -> PathBuf {
    ws.target_dir
        .join(RISCV_TARGET)
        .join("release")
        .join("firmware")
}

/// The chip image that [`build_elf`] built.
#[derive(Clone, Debug)]
pub struct Elf {
    /// The ELF file.
    pub path: PathBuf,
    /// Its build id, as `firmware/build.rs` embedded it (`3b68752a`, `…-dirty`, `unknown`).
    pub build: String,
}

/// Builds the chip image (`-p firmware` alone, so no host features unify into it) and reads
/// the build id its build script wrote (cargo's JSON messages say where).
///
/// # Errors
/// When cargo fails or the build script left no build id.
pub fn build_elf(ws: &Workspace) -> Result<Elf> {
    let messages = cmd::stdout(cmd::cargo().current_dir(&ws.root).args([
        "build",
        "--package",
        "firmware",
        "--release",
        "--target",
        RISCV_TARGET,
        "--message-format=json-render-diagnostics",
    ]))?;
    let out_dir = messages
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|m| m["reason"] == "build-script-executed")
        .filter(|m| {
            m["package_id"]
                .as_str()
                .is_some_and(|id| id.contains("/firmware#") || id.starts_with("firmware "))
        })
        .find_map(|m| m["out_dir"].as_str().map(PathBuf::from))
        .context("cargo reported no build script run for the firmware")?;
    let id_file = out_dir.join("build-id.txt");
    let build = fs::read_to_string(&id_file).with_context(|| {
        format!(
            "reading {} (written by firmware/build.rs)",
            id_file.display()
        )
    })?;
    Ok(Elf {
        path: elf_path(ws),
        build,
    })
}

/// Lays `elf` out as the bootloader, partition table and app (espflash's library).
///
/// # Errors
/// When espflash refuses the ELF (not an ESP-IDF-bootloader app, too large for its partition).
pub fn parts(elf: &[u8]) -> Result<(Vec<Part>, (u32, u32))> {
    let flash = FlashData::new(
        FlashSettings::new(Some(FlashMode::Dio), Some(FLASH_SIZE), None),
        0,
        None,
        Chip::Esp32c3,
        XtalFrequency::_40Mhz,
    );
    let image = IdfBootloaderFormat::new(elf, &flash, None, None, None, None)
        .context("espflash could not lay out the firmware image")?;
    let table = image.partition_table();
    let nvs = table
        .find("nvs")
        .map(|p| (p.offset(), p.size()))
        .context("espflash's partition table has no `nvs` partition for the configuration")?;
    let app_partition = table
        .find("factory")
        .map(|p| (p.offset(), p.size()))
        .context("espflash's partition table has no `factory` app partition")?;
    let segments: Vec<_> = image.flash_segments().collect();
    if segments.len() != PART_NAMES.len() {
        bail!(
            "espflash gave {} flash segments, expected {} (bootloader, partition table, app)",
            segments.len(),
            PART_NAMES.len()
        );
    }
    let parts: Vec<Part> = segments
        .into_iter()
        .zip(PART_NAMES)
        .map(|(s, name)| Part {
            name: name.to_owned(),
            offset: s.addr,
            data: s.data.into_owned(),
        })
        .collect();
    check_layout(&parts, nvs, app_partition)?;
    Ok((parts, nvs))
}

/// Fails when a part overlaps another or the `nvs` partition, leaves the flash, or the app is
/// not at the start of its partition or does not fit it.
fn check_layout(parts: &[Part], nvs: (u32, u32), app: (u32, u32)) -> Result<()> {
    let span = |offset: u32, len: usize| (u64::from(offset), u64::from(offset) + len as u64);
    let (nvs_start, nvs_end) = span(nvs.0, nvs.1 as usize);
    let mut spans: Vec<(u64, u64, &str)> = Vec::new();
    for part in parts {
        let (start, end) = span(part.offset, part.data.len());
        if part.data.is_empty() || end > FLASH_BYTES as u64 {
            bail!(
                "{} ({} bytes at {:#x}) does not fit a {} MB flash",
                part.name,
                part.data.len(),
                part.offset,
                FLASH_BYTES >> 20
            );
        }
        if start < nvs_end && nvs_start < end {
            bail!(
                "{} ({:#x}..{end:#x}) overlaps the nvs partition ({nvs_start:#x}..{nvs_end:#x}): \
                 an update would wipe the arm's stored configuration",
                part.name,
                part.offset
            );
        }
        if let Some((s, e, other)) = spans.iter().find(|(s, e, _)| start < *e && *s < end) {
            bail!(
                "{} ({:#x}..{end:#x}) overlaps {other} ({s:#x}..{e:#x})",
                part.name,
                part.offset
            );
        }
        spans.push((start, end, &part.name));
    }
    let app_part = parts.last().context("no parts")?;
    if app_part.offset != app.0 || app_part.data.len() > app.1 as usize {
        bail!(
            "the app ({} bytes at {:#x}) must start and fit in the factory partition ({} bytes at {:#x})",
            app_part.data.len(),
            app_part.offset,
            app.1,
            app.0
        );
    }
    Ok(())
}

/// The manifest esp-web-tools and esptool-js read; `build` (the image's build id, which its
/// hello and `M115` report) is reachlab's own addition, so a flasher can tell what it holds.
#[must_use]
pub fn manifest(parts: &[Part], build: &str) -> serde_json::Value {
    json!({
        "name": "reachlab",
        "version": env!("CARGO_PKG_VERSION"),
        "build": build,
        // Keep the stored configuration: never offer to erase the whole flash on install.
        "new_install_prompt_erase": false,
        "builds": [{
            "chipFamily": CHIP_FAMILY,
            "parts": parts
                .iter()
                .map(|p| json!({ "path": &p.name, "offset": p.offset }))
                .collect::<Vec<_>>(),
        }],
    })
}

/// The parts merged into one flash file of [`FLASH_BYTES`] (erased bytes are 0xFF), as a
/// freshly flashed board holds them: what the emulator boots.
#[must_use]
pub fn merged(parts: &[Part]) -> Vec<u8> {
    let mut flash = vec![0xFF; FLASH_BYTES];
    for p in parts {
        let start = p.offset as usize;
        flash[start..start + p.data.len()].copy_from_slice(&p.data);
    }
    flash
}

/// Builds the image and writes `dist/firmware/` (the parts and `manifest.json`).
///
/// # Errors
/// When the build, espflash or a write fails, or the layout breaks [`check_layout`].
pub fn write(ws: &Workspace) -> Result<()> {
    let built = build_elf(ws)?;
    let elf = fs::read(&built.path).with_context(|| format!("reading {}", built.path.display()))?;
    let (parts, nvs) = parts(&elf)?;
    let dir = dir(ws);
    if dir.exists() {
        fs::remove_dir_all(&dir).with_context(|| format!("removing {}", dir.display()))?;
    }
    fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    for p in &parts {
        write_file(&dir.join(&p.name), &p.data)?;
        println!(
            "  {:>10}  {:#08x}  {}",
            crate::dist::group_digits(p.data.len() as u64),
            p.offset,
            dir.join(&p.name)
                .strip_prefix(&ws.root)
                .unwrap_or(&dir)
                .display()
        );
    }
    let text = serde_json::to_string_pretty(&manifest(&parts, &built.build))? + "\n";
    write_file(&dir.join("manifest.json"), text.as_bytes())?;
    println!(
        "firmware: build {}, {} parts for {CHIP_FAMILY} in {} (nvs {:#x}+{:#x} kept)",
        built.build,
        parts.len(),
        dir.strip_prefix(&ws.root).unwrap_or(&dir).display(),
        nvs.0,
        nvs.1
    );
    // The page's offline worker lists the firmware's parts too (installing works offline).
    if let Some(page) = dir.parent()
        && page.join(crate::offline::SERVICE_WORKER).exists()
    {
        crate::offline::write_service_worker(page)?;
    }
    Ok(())
}

fn write_file(path: &Path, data: &[u8]) -> Result<()> {
    fs::write(path, data).with_context(|| format!("writing {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn part(name: &str, offset: u32, len: usize) -> Part {
        Part {
            name: name.to_owned(),
            offset,
            data: vec![1; len],
        }
    }

    const NVS: (u32, u32) = (0x9000, 0x6000);
    const APP: (u32, u32) = (0x10000, 0x3f0000);

    #[test]
    fn the_layout_keeps_clear_of_nvs_and_of_each_other() {
        let good = [
            part("bootloader.bin", 0, 0x5000),
            part("partition-table.bin", 0x8000, 0xc00),
            part("reachlab.bin", 0x10000, 0x40000),
        ];
        check_layout(&good, NVS, APP).unwrap();
        let mut over_nvs = good.clone();
        over_nvs[1] = part("partition-table.bin", 0x8000, 0x1001);
        let err = check_layout(&over_nvs, NVS, APP).unwrap_err().to_string();
        assert!(err.contains("nvs"), "{err}");
        let mut overlapping = good.clone();
        overlapping[1] = part("partition-table.bin", 0x4000, 0x100);
        assert!(
            check_layout(&overlapping, NVS, APP)
                .unwrap_err()
                .to_string()
                .contains("overlaps bootloader.bin")
        );
        let mut too_big = good.clone();
        too_big[2] = part("reachlab.bin", 0x10000, 0x3f0001);
        assert!(check_layout(&too_big, NVS, APP).is_err());
        let mut elsewhere = good;
        elsewhere[2] = part("reachlab.bin", 0x20000, 0x100);
        assert!(check_layout(&elsewhere, NVS, APP).is_err());
    }

    #[test]
    fn the_manifest_is_esp_web_tools_shaped_and_the_merge_puts_parts_at_their_offsets() {
        let parts = [
            part("bootloader.bin", 0, 3),
            part("reachlab.bin", 0x10000, 2),
        ];
        let m = manifest(&parts, "3b68752a");
        assert_eq!(m["build"], "3b68752a");
        assert_eq!(m["builds"][0]["chipFamily"], "ESP32-C3");
        assert_eq!(m["builds"][0]["parts"][1]["offset"], 0x10000);
        assert_eq!(m["builds"][0]["parts"][1]["path"], "reachlab.bin");
        assert_eq!(m["name"], "reachlab");
        let flash = merged(&parts);
        assert_eq!(flash.len(), FLASH_BYTES);
        assert_eq!(&flash[..4], &[1, 1, 1, 0xFF]);
        assert_eq!(&flash[0x10000..0x10003], &[1, 1, 0xFF]);
    }
}
