//! Why an install failed, in words for the person at the board: what went wrong, whether anything
//! was written, and what to do next.
//!
//! The flasher glue (app/js/install.js) rejects with the [`Stage`] it had reached and esptool-js's
//! own error; [`InstallError::from_failure`] turns that into an [`InstallError`]. Nothing here
//! touches the DOM, so the mapping is tested on the host.

use std::fmt;

use super::manifest::{CHIP_FAMILY, NVS};
use crate::i18n::{t, t_with};

/// What the page says when the browser has no Web Serial, so cannot install (tracked: in the
/// page's language).
#[must_use]
pub fn no_web_serial() -> String {
    t("install.no_web_serial")
}

/// esptool-js 0.7.0's error when no reset sequence got the ROM to answer its sync
/// (`openAndSync` in lib/esploader.js).
pub const ESPTOOL_NO_SYNC: &str = "Failed to connect with the device";
/// esptool-js 0.7.0's error when a part's MD5 differs from the chip's (`writeFlash`).
pub const ESPTOOL_MD5_MISMATCH: &str = "MD5 of file does not match data in flash";

/// How far the flasher got (the glue's `stage`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// Importing esptool-js.
    Load,
    /// Opening the port.
    Open,
    /// Resetting the board into its ROM's download mode and syncing with it.
    Connect,
    /// The ROM answered; the chip is not an ESP32-C3.
    Chip,
    /// Erasing and writing a part.
    Write,
    /// Comparing a written part's MD5 with the chip's.
    Verify,
    /// Resetting the board into the new firmware.
    Reset,
}

impl Stage {
    /// The glue's name for it.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "load" => Self::Load,
            "open" => Self::Open,
            "connect" => Self::Connect,
            "chip" => Self::Chip,
            "write" => Self::Write,
            "verify" => Self::Verify,
            "reset" => Self::Reset,
            _ => return None,
        })
    }
}

/// A failure as the glue reports it.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Failure {
    /// The glue's stage name (`connect`, `write`, …).
    pub stage: String,
    /// The part being written or verified (index into the manifest's parts).
    pub part: Option<usize>,
    /// The chip's name, once the ROM has said it.
    pub chip: Option<String>,
    /// The error's name (`NetworkError`, `ESPError`, …).
    pub name: String,
    /// The error's message.
    pub message: String,
}

/// Why an install did not finish.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum InstallError {
    /// The browser has no Web Serial.
    NoWebSerial,
    /// The chooser was closed without a port.
    NoPortChosen,
    /// The browser refused serial ports.
    PortDenied(String),
    /// The port would not open.
    PortBusy(String),
    /// `firmware/manifest.json` is missing, malformed, or describes parts the page refuses.
    Manifest(String),
    /// A file could not be downloaded.
    Fetch {
        /// Its path under `firmware/`.
        path: String,
        /// What went wrong (`HTTP 404`, a network error).
        detail: String,
    },
    /// esptool-js did not load.
    FlasherUnavailable(String),
    /// The ROM never answered: the board did not enter its download mode.
    NoDownloadMode(String),
    /// A classic ESP32 answered.
    ClassicEsp32,
    /// Another chip answered.
    OtherChip(String),
    /// A write stopped part-way (the cable pulled, the board reset).
    Interrupted {
        /// The part being written.
        part: String,
        /// esptool-js's error.
        detail: String,
    },
    /// A part was written but its MD5 on the chip differs from the image's.
    VerifyFailed {
        /// The part.
        part: String,
    },
    /// Everything was written and verified but the board could not be reset into it.
    ResetFailed(String),
    /// A stage the page does not know: the glue and the page disagree.
    Flasher(String),
}

impl InstallError {
    /// The error for what the glue reported; `parts` are the parts' file names, in order.
    #[must_use]
    pub fn from_failure(f: &Failure, parts: &[String]) -> Self {
        let part = || {
            f.part
                .and_then(|i| parts.get(i))
                .cloned()
                .unwrap_or_else(|| t("install.first_part"))
        };
        let detail = || {
            if f.name.is_empty() || f.message.contains(&f.name) {
                f.message.clone()
            } else {
                format!("{}: {}", f.name, f.message)
            }
        };
        match Stage::from_name(&f.stage) {
            Some(Stage::Load) => Self::FlasherUnavailable(detail()),
            Some(Stage::Open) => Self::PortBusy(detail()),
            Some(Stage::Connect) => Self::NoDownloadMode(detail()),
            Some(Stage::Chip) => match f.chip.as_deref() {
                Some("ESP32") => Self::ClassicEsp32,
                Some(chip) => Self::OtherChip(chip.to_owned()),
                None => Self::OtherChip(t("install.unknown_chip")),
            },
            Some(Stage::Verify) if f.message.contains(ESPTOOL_MD5_MISMATCH) => {
                Self::VerifyFailed { part: part() }
            }
            Some(Stage::Write | Stage::Verify) => Self::Interrupted {
                part: part(),
                detail: detail(),
            },
            Some(Stage::Reset) => Self::ResetFailed(detail()),
            None => Self::Flasher(format!("stage `{}`: {}", f.stage, detail())),
        }
    }

    /// The error for a rejected port chooser (a DOMException's name and message).
    #[must_use]
    pub fn from_chooser(name: &str, message: &str) -> Self {
        match name {
            "NotFoundError" => Self::NoPortChosen,
            _ => Self::PortDenied(format!("{name}: {message}")),
        }
    }

    /// Whether the board's flash may now hold a partial image: it needs flashing again.
    #[must_use]
    pub fn needs_flashing_again(&self) -> bool {
        matches!(self, Self::Interrupted { .. } | Self::VerifyFailed { .. })
    }

    /// A short stable name, for the page's `data-error` (tests and styles read it).
    #[must_use]
    pub fn kind(&self) -> &'static str {
        match self {
            Self::NoWebSerial => "no-web-serial",
            Self::NoPortChosen => "no-port",
            Self::PortDenied(_) => "port-denied",
            Self::PortBusy(_) => "port-busy",
            Self::Manifest(_) => "manifest",
            Self::Fetch { .. } => "fetch",
            Self::FlasherUnavailable(_) => "flasher-unavailable",
            Self::NoDownloadMode(_) => "no-download-mode",
            Self::ClassicEsp32 => "classic-esp32",
            Self::OtherChip(_) => "other-chip",
            Self::Interrupted { .. } => "interrupted",
            Self::VerifyFailed { .. } => "verify-failed",
            Self::ResetFailed(_) => "reset-failed",
            Self::Flasher(_) => "flasher",
        }
    }
}

/// The sentence every failure that may have left a partial image ends with.
fn config_kept(f: &mut fmt::Formatter<'_>) -> fmt::Result {
    let nvs = format!("{:#x}", NVS.start);
    write!(f, " {}", t_with("install.flash_again", &[("nvs", &nvs)]))
}

impl fmt::Display for InstallError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let family = CHIP_FAMILY;
        let text = match self {
            Self::NoWebSerial => no_web_serial(),
            Self::NoPortChosen => t("install.no_port_chosen"),
            Self::PortDenied(m) => t_with("install.port_denied", &[("message", m)]),
            Self::PortBusy(m) => t_with("install.port_busy", &[("message", m)]),
            Self::Manifest(m) => t_with("install.manifest_unusable", &[("message", m)]),
            Self::Fetch { path, detail } => {
                let args: &[(&str, &dyn fmt::Display)] = &[("path", path), ("message", detail)];
                t_with("install.fetch_failed", args)
            }
            Self::FlasherUnavailable(m) => t_with("install.flasher_unavailable", &[("message", m)]),
            Self::NoDownloadMode(m) => t_with("install.no_download_mode", &[("message", m)]),
            Self::ClassicEsp32 => t_with("install.classic_esp32", &[("family", &family)]),
            Self::OtherChip(chip) => {
                t_with("install.other_chip", &[("chip", chip), ("family", &family)])
            }
            Self::Interrupted { part, detail } => {
                let args: &[(&str, &dyn fmt::Display)] = &[("part", part), ("message", detail)];
                t_with("install.interrupted", args)
            }
            Self::VerifyFailed { part } => t_with("install.verify_failed", &[("part", part)]),
            Self::ResetFailed(m) => t_with("install.reset_failed", &[("message", m)]),
            Self::Flasher(m) => t_with("install.flasher_failed", &[("message", m)]),
        };
        f.write_str(&text)?;
        if self.needs_flashing_again() {
            config_kept(f)?;
        }
        Ok(())
    }
}

impl std::error::Error for InstallError {}

#[cfg(test)]
mod tests {
    use super::*;

    fn parts() -> Vec<String> {
        ["bootloader.bin", "partition-table.bin", "reachlab.bin"]
            .map(str::to_owned)
            .to_vec()
    }

    fn failure(stage: &str, message: &str) -> Failure {
        Failure {
            stage: stage.to_owned(),
            name: "ESPError".to_owned(),
            message: message.to_owned(),
            ..Failure::default()
        }
    }

    #[test]
    fn a_board_that_never_syncs_is_not_in_download_mode_hold_boot_press_reset() {
        // esptool-js's words, as openAndSync throws them.
        let e = InstallError::from_failure(
            &failure("connect", "Failed to connect with the device"),
            &parts(),
        );
        assert_eq!(e.kind(), "no-download-mode");
        let text = e.to_string();
        assert!(
            text.contains("Hold its BOOT button, press and release RESET"),
            "{text}"
        );
        assert!(text.contains("nothing was written"), "{text}");
        assert!(
            text.contains(ESPTOOL_NO_SYNC),
            "esptool-js's words kept: {text}"
        );
        assert!(!e.needs_flashing_again());
    }

    #[test]
    fn the_wrong_chip_says_which_and_what_to_do() {
        let mut f = failure("chip", "the board is an ESP32");
        f.chip = Some("ESP32".to_owned());
        let e = InstallError::from_failure(&f, &parts());
        assert_eq!(e, InstallError::ClassicEsp32);
        let text = e.to_string();
        assert!(
            text.contains("classic ESP32") && text.contains("for the ESP32-C3"),
            "{text}"
        );
        assert!(
            text.contains("build the firmware yourself: see the README"),
            "{text}"
        );

        f.chip = Some("ESP32-S3".to_owned());
        let e = InstallError::from_failure(&f, &parts());
        assert_eq!(e, InstallError::OtherChip("ESP32-S3".to_owned()));
        assert!(
            e.to_string().starts_with("This board is an ESP32-S3"),
            "{e}"
        );
    }

    #[test]
    fn a_write_cut_short_names_the_part_and_says_flash_again_config_kept() {
        let mut f = failure("write", "The device has been lost.");
        f.name = "NetworkError".to_owned();
        f.part = Some(2);
        let e = InstallError::from_failure(&f, &parts());
        assert!(
            matches!(&e, InstallError::Interrupted { part, detail }
                if part == "reachlab.bin" && detail == "NetworkError: The device has been lost."),
            "{e:?}"
        );
        assert!(e.needs_flashing_again());
        let text = e.to_string();
        assert!(text.contains("The board needs flashing again"), "{text}");
        assert!(
            text.contains("stored configuration was not touched") && text.contains("0x9000"),
            "{text}"
        );
        // A failure while verifying that is not a mismatch (the cable went during the MD5) is the
        // same: the part may be incomplete.
        let e = InstallError::from_failure(
            &Failure {
                part: Some(0),
                ..failure("verify", "No serial data received.")
            },
            &parts(),
        );
        assert_eq!(e.kind(), "interrupted");
        assert!(e.to_string().contains("in bootloader.bin"), "{e}");
    }

    #[test]
    fn an_md5_mismatch_is_a_failed_verify_of_that_part() {
        let f = Failure {
            part: Some(1),
            ..failure("verify", "MD5 of file does not match data in flash!")
        };
        let e = InstallError::from_failure(&f, &parts());
        assert_eq!(
            e,
            InstallError::VerifyFailed {
                part: "partition-table.bin".to_owned()
            }
        );
        assert!(e.needs_flashing_again());
        let text = e.to_string();
        assert!(
            text.contains("partition-table.bin was written but does not verify"),
            "{text}"
        );
        assert!(text.contains("needs flashing again"), "{text}");
    }

    #[test]
    fn the_other_stages_map_to_their_own_errors() {
        let kind = |stage: &str| InstallError::from_failure(&failure(stage, "x"), &parts()).kind();
        assert_eq!(kind("load"), "flasher-unavailable");
        assert_eq!(kind("open"), "port-busy");
        assert_eq!(kind("reset"), "reset-failed");
        assert_eq!(kind("teleport"), "flasher");
        assert!(
            InstallError::from_failure(&failure("reset", "x"), &parts())
                .to_string()
                .contains("press its RESET button")
        );
        assert_eq!(
            InstallError::from_chooser("NotFoundError", "No port selected by the user."),
            InstallError::NoPortChosen
        );
        assert_eq!(
            InstallError::from_chooser("SecurityError", "blocked").kind(),
            "port-denied"
        );
    }
}
