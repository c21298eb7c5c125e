//! `firmware/manifest.json`, as `cargo xtask dist` writes it (xtask/src/firmware.rs): esp-web-tools'
//! format, `builds[]` of a `chipFamily` and its `parts[]` (`path`, `offset`), plus reachlab's own
//! `build`, the build id the image reports in its hello and `M115`.
//!
//! Read with serde; then [`Manifest::c3_parts`] picks the ESP32-C3 build, and [`check_parts`]
//! refuses parts that would overlap each other or the `nvs` partition, where the firmware keeps
//! the arm's configuration: the page tells a person their stored configuration is kept, and this
//! is what makes that true whatever the file says.

use std::ops::Range;

use serde::Deserialize;

use super::error::InstallError;
use crate::i18n::t_with;

/// The chip family the page's image is for, as esp-web-tools names it.
pub const CHIP_FAMILY: &str = "ESP32-C3";

/// The `nvs` partition of the partition table the image carries (espflash's default table:
/// 0x9000, 24 KiB; `cargo xtask dist` checks the parts keep clear of it).
pub const NVS: Range<u32> = 0x9000..0xF000;

/// The file, as far as the page reads it.
#[derive(Clone, Debug, Deserialize, PartialEq, Eq)]
pub struct Manifest {
    /// The image's name (`reachlab`).
    pub name: String,
    /// The firmware's version.
    pub version: String,
    /// The build id the image reports (`3b68752a`, `…-dirty`, `unknown`).
    pub build: String,
    /// One entry per chip family.
    pub builds: Vec<Build>,
}

/// The image for one chip family.
#[derive(Clone, Debug, Deserialize, PartialEq, Eq)]
pub struct Build {
    /// `ESP32-C3`, …
    #[serde(rename = "chipFamily")]
    pub chip_family: String,
    /// Its parts, in flash order.
    pub parts: Vec<PartRef>,
}

/// One part: a file next to the manifest and where it goes in flash.
#[derive(Clone, Debug, Deserialize, PartialEq, Eq)]
pub struct PartRef {
    /// File name, relative to the manifest (`bootloader.bin`).
    pub path: String,
    /// Flash offset (bytes).
    pub offset: u32,
}

impl Manifest {
    /// Parses the file's text.
    ///
    /// # Errors
    /// [`InstallError::Manifest`] when it is not JSON of the shape above.
    pub fn parse(text: &str) -> Result<Self, InstallError> {
        serde_json::from_str(text).map_err(|e| InstallError::Manifest(e.to_string()))
    }

    /// The ESP32-C3 build's parts.
    ///
    /// # Errors
    /// [`InstallError::Manifest`] when there is no ESP32-C3 build, or it has no parts.
    pub fn c3_parts(&self) -> Result<&[PartRef], InstallError> {
        let build = self
            .builds
            .iter()
            .find(|b| b.chip_family == CHIP_FAMILY)
            .ok_or_else(|| {
                let listed = self
                    .builds
                    .iter()
                    .map(|b| b.chip_family.as_str())
                    .collect::<Vec<_>>()
                    .join(", ");
                let family = CHIP_FAMILY;
                let args: &[(&str, &dyn std::fmt::Display)] =
                    &[("family", &family), ("listed", &listed)];
                InstallError::Manifest(t_with("install.manifest_no_build", args))
            })?;
        if build.parts.is_empty() {
            let text = t_with("install.manifest_no_parts", &[("family", &CHIP_FAMILY)]);
            return Err(InstallError::Manifest(text));
        }
        Ok(&build.parts)
    }
}

/// Checks fetched parts, given as (file name, offset, length): none empty, none overlapping
/// another or [`NVS`].
///
/// # Errors
/// [`InstallError::Manifest`] naming the part and what it would overwrite.
pub fn check_parts(parts: &[(&str, u32, usize)]) -> Result<(), InstallError> {
    let span = |offset: u32, len: usize| u64::from(offset)..u64::from(offset) + len as u64;
    let overlaps = |a: &Range<u64>, b: &Range<u64>| a.start < b.end && b.start < a.end;
    let nvs = u64::from(NVS.start)..u64::from(NVS.end);
    for (i, &(name, offset, len)) in parts.iter().enumerate() {
        let here = span(offset, len);
        if len == 0 {
            let text = t_with("install.part_empty", &[("part", &name)]);
            return Err(InstallError::Manifest(text));
        }
        if overlaps(&here, &nvs) {
            let range = format!("{offset:#x}..{:#x}", here.end);
            let nvs = format!("{:#x}..{:#x}", NVS.start, NVS.end);
            let args: &[(&str, &dyn std::fmt::Display)] =
                &[("part", &name), ("span", &range), ("nvs", &nvs)];
            let text = t_with("install.part_over_nvs", args);
            return Err(InstallError::Manifest(text));
        }
        if let Some(&(other, o, l)) = parts[..i]
            .iter()
            .find(|&&(_, o, l)| overlaps(&here, &span(o, l)))
        {
            let mine = format!("{offset:#x}..{:#x}", here.end);
            let theirs = format!("{o:#x}..{:#x}", span(o, l).end);
            let args: &[(&str, &dyn std::fmt::Display)] = &[
                ("part", &name),
                ("span", &mine),
                ("other", &other),
                ("other_span", &theirs),
            ];
            let text = t_with("install.parts_overlap", args);
            return Err(InstallError::Manifest(text));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What `cargo xtask dist` wrote for this repository (xtask/src/firmware.rs's `manifest`).
    const WRITTEN: &str = r#"{
      "build": "89a65449",
      "builds": [{
        "chipFamily": "ESP32-C3",
        "parts": [
          { "offset": 0, "path": "bootloader.bin" },
          { "offset": 32768, "path": "partition-table.bin" },
          { "offset": 65536, "path": "reachlab.bin" }
        ]
      }],
      "name": "reachlab",
      "new_install_prompt_erase": false,
      "version": "0.1.0"
    }"#;

    #[test]
    fn the_manifest_xtask_writes_is_read_with_its_build_and_parts() {
        let m = Manifest::parse(WRITTEN).unwrap();
        assert_eq!(m.build, "89a65449");
        assert_eq!(m.name, "reachlab");
        let parts = m.c3_parts().unwrap();
        let got: Vec<(&str, u32)> = parts.iter().map(|p| (p.path.as_str(), p.offset)).collect();
        assert_eq!(
            got,
            [
                ("bootloader.bin", 0),
                ("partition-table.bin", 0x8000),
                ("reachlab.bin", 0x10000)
            ]
        );
    }

    #[test]
    fn a_manifest_without_a_c3_build_or_parts_or_build_id_is_refused_saying_why() {
        let classic = WRITTEN.replace("ESP32-C3", "ESP32");
        let err = Manifest::parse(&classic).unwrap().c3_parts().unwrap_err();
        assert!(
            err.to_string()
                .contains("no ESP32-C3 build (it lists ESP32)"),
            "{err}"
        );

        let empty = r#"{"name":"r","version":"1","build":"b","builds":[{"chipFamily":"ESP32-C3","parts":[]}]}"#;
        let err = Manifest::parse(empty).unwrap().c3_parts().unwrap_err();
        assert!(err.to_string().contains("no parts"), "{err}");

        let no_build = WRITTEN.replace("\"build\": \"89a65449\",", "");
        let err = Manifest::parse(&no_build).unwrap_err();
        assert!(err.to_string().contains("missing field `build`"), "{err}");

        let err = Manifest::parse("<html>404</html>").unwrap_err();
        assert!(
            matches!(err, InstallError::Manifest(_)) && err.to_string().contains("manifest.json"),
            "{err}"
        );
    }

    #[test]
    fn parts_must_keep_clear_of_nvs_and_of_each_other() {
        let good = [
            ("bootloader.bin", 0, 0x5050),
            ("partition-table.bin", 0x8000, 0xc00),
            ("reachlab.bin", 0x10000, 247_488),
        ];
        check_parts(&good).unwrap();
        // The partition table one byte too long reaches 0x9000.
        let mut into_nvs = good;
        into_nvs[1].2 = 0x1001;
        let err = check_parts(&into_nvs).unwrap_err().to_string();
        assert!(
            err.contains("partition-table.bin") && err.contains("nvs"),
            "{err}"
        );
        // An app placed at the end of nvs.
        let mut app_low = good;
        app_low[2].1 = 0xE000;
        assert!(
            check_parts(&app_low)
                .unwrap_err()
                .to_string()
                .contains("nvs")
        );
        // Two parts on top of each other.
        let mut overlapping = good;
        overlapping[1].1 = 0x5000;
        let err = check_parts(&overlapping).unwrap_err().to_string();
        assert!(err.contains("overlaps part bootloader.bin"), "{err}");
        let mut empty = good;
        empty[0].2 = 0;
        assert!(
            check_parts(&empty)
                .unwrap_err()
                .to_string()
                .contains("empty")
        );
    }
}
