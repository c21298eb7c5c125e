//! The text protocol: G-code-like commands a person types into a serial monitor.
//!
//! One command per line, at most [`super::MAX_LINE`] characters, ended by `\n`, `\r` or both.
//! Letters are case-insensitive, spaces between words (and between a letter and its number) are
//! optional, `;` starts a comment. Angles are degrees, positions centimetres. The device answers
//! `ok` (after any report lines) or `error: <reason>`.
//!
//! | command | meaning |
//! |---|---|
//! | `G0 X10 Y0 Z30 [P-45] [F60]` | move the tip to (x, y, z) cm by on-device IK; `P` fixes the tool pitch (°), omitted = auto (nearest straight down); an omitted X, Y or Z keeps the current one; `F` caps joint speed (°/s) |
//! | `G1 B0 S90 E0 W0 R0 G90 [T1500] [F60]` or `J …` | joint move (°): `B`ase, `S`houlder, `E`lbow, `W`rist pitch, wrist `R`oll, `G`ripper; omitted joints keep their target; `T` minimum duration (ms); all joints arrive together |
//! | `G28` | home |
//! | `M0` | stop and hold; moves are refused until `G28` or `M17` |
//! | `M112` | emergency stop: outputs off (servos limp) |
//! | `M17` / `M18` | attach (soft start at the last pose) / detach |
//! | `M114` | report position, joints, pulses and state |
//! | `M115` | firmware and protocol version |
//! | `M250 J<0-5> [L<min°>] [U<max°>] [H<home°>] [P<park°>] [Z<µs at 0°>] [K<µs/°>] [D<0/1 reversed>] [A<min µs>] [B<max µs>] [V<°/s>]` | set one joint's limits, poses, calibration, speed (applied at once, not stored) |
//! | `M251 [T<ms, 0 = off>] [D<0 hold / 1 detach>]` | set the watchdog (applied, not stored) |
//! | `M500` | store the configuration in force, so it survives a power cycle |
//! | `M501` | put the stored configuration back in force (drops changes not stored) |
//! | `M502` | apply the factory configuration (not stored until `M500`) |
//! | `M503` | report the configuration (and whether it is stored) |
//! | `M800 N<count> [F<°/s>] [A<°/s²>] [V<cm/s>] [C<cm/s²>] ["name"]` | begin uploading a program of 1–64 waypoints, its limits and name |
//! | `M801 I<i> X Y Z [P] [R] [G] [L<0/1 line>] [T<dwell ms>]` or `M801 I<i> B S E W R G [L] [T]` | waypoint `i` (from 0, in order): a tip target or six joints |
//! | `M802 [C<crc hex>]` | check the upload (count, CRC, the plan on this arm) and store it in flash |
//! | `M803` | report the stored program: name, waypoints, CRC, running |
//! | `M804` | run the stored program (`M0` stops it) |
//! | `help` or `?` | list the commands |
//!
//! As in Marlin, changes apply at once and reach the flash only with `M500`. The program
//! commands are in [`program`] (this module's child).

use core::fmt;

use super::config::{MAX_DURATION_MS, MAX_SPEED_LIMIT_DPS, MIN_SPEED_DPS};
use crate::program::stored::{ProgramName, StoredLimits, StoredWaypoint};

mod program;

/// What a speed (`F`, `V`) may be, as the errors and `help` say it.
pub const SPEED_RANGE: &str = "1 to 600 deg/s";

/// What a duration (`T`) may be, as the errors and `help` say it.
pub const DURATION_RANGE: &str = "0 to 60000 ms";

// The words above and the numbers they describe stay in step.
const _: () =
    assert!(MIN_SPEED_DPS == 1 && MAX_SPEED_LIMIT_DPS == 600 && MAX_DURATION_MS == 60_000);

/// The lines the device prints for `help`.
pub const HELP: &[&str] = &[
    "G0 X<cm> Y<cm> Z<cm> [P<pitch deg>] [F<deg/s>]  move tip (IK; no P = auto pitch)",
    "G1|J B<deg> S<deg> E<deg> W<deg> R<deg> G<deg> [T<ms>] [F<deg/s>]  joint move",
    "G28  home            M0  stop and hold      M112  emergency stop (detach)",
    "M17  attach          M18 detach             M114  report position",
    "M115 firmware info   M503 report config     M502  factory config (apply)",
    "M500 store config    M501 load stored config  (M250/M251/M502 are not stored until M500)",
    "M250 J<0-5> [L<min> U<max> H<home> P<park> deg] [Z<us at 0> K<us/deg> D<0|1>]",
    "     [A<min us> B<max us>] [V<deg/s>]  set joint config",
    "M251 [T<ms, 0=off>] [D<0 hold|1 detach>]  set watchdog",
    "bounds: F and V 1-600 deg/s, T up to 60000 ms (M251 T 0 or 40-60000)",
    "M800 N<1-64> [F<deg/s> A<deg/s2> V<cm/s> C<cm/s2>] [\"name\"]  begin program upload",
    "M801 I<i> X Y Z [P R G] [L<0|1 line>] [T<dwell ms>]  or  M801 I<i> B S E W R G [L] [T]",
    "M802 [C<crc hex>] check and store program   M803 report program   M804 run (M0 stops)",
    "a 0x00 byte starts a binary frame; typed text is read again at the next line end",
];

/// One parsed text command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Command {
    /// `G0`: move the tip, by IK.
    MoveTo {
        /// x (cm); `None` keeps the current one.
        x: Option<f32>,
        /// y (cm); `None` keeps the current one.
        y: Option<f32>,
        /// z (cm); `None` keeps the current one.
        z: Option<f32>,
        /// Fixed tool pitch (°); `None` for auto.
        pitch: Option<f32>,
        /// Joint speed cap for this move (°/s).
        speed: Option<f32>,
    },
    /// `G1` / `J`: joint move.
    MoveJoints {
        /// Target angles (°), base first; `None` keeps that joint's target.
        joints: [Option<f32>; 6],
        /// Minimum duration (ms).
        duration_ms: Option<u16>,
        /// Joint speed cap for this move (°/s).
        speed: Option<f32>,
    },
    /// `G28`.
    Home,
    /// `M0`.
    Stop,
    /// `M112`.
    EmergencyStop,
    /// `M17`.
    Attach,
    /// `M18`.
    Detach,
    /// `M114`.
    Report,
    /// `M115`.
    Info,
    /// `M503`.
    ReportConfig,
    /// `M502`.
    FactoryReset,
    /// `M500`.
    StoreConfig,
    /// `M501`.
    LoadConfig,
    /// `M250`: change some of one joint's settings.
    SetJoint {
        /// Channel index, 0 (base) to 5 (gripper).
        joint: u8,
        /// The settings given, already in wire units.
        settings: JointSettings,
    },
    /// `M251`: change the watchdog.
    SetWatchdog {
        /// Timeout (ms), 0 for off.
        timeout_ms: Option<u16>,
        /// `true` to detach, `false` to hold.
        detach: Option<bool>,
    },
    /// `help` / `?`.
    Help,
    /// `M800`: begin a program upload.
    BeginProgram {
        /// How many waypoints follow (1–64).
        count: u8,
        /// The program's name.
        name: ProgramName,
        /// Its limits, in wire units.
        limits: StoredLimits,
    },
    /// `M801`: one waypoint of the upload.
    ProgramWaypoint {
        /// Its place, from 0.
        index: u8,
        /// The waypoint, in wire units.
        waypoint: StoredWaypoint,
    },
    /// `M802`: check and store the upload; the CRC, if given, must match.
    StoreProgram {
        /// The program's CRC.
        crc: Option<u32>,
    },
    /// `M803`.
    ReportProgram,
    /// `M804`.
    RunProgram,
}

/// The fields an `M250` line sets, in the units of [`super::JointConfig`]; `None` leaves one as
/// it is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct JointSettings {
    /// `L`: lower limit (centidegrees).
    pub min_cdeg: Option<i16>,
    /// `U`: upper limit (centidegrees).
    pub max_cdeg: Option<i16>,
    /// `H`: home (centidegrees).
    pub home_cdeg: Option<i16>,
    /// `P`: park (centidegrees).
    pub park_cdeg: Option<i16>,
    /// `Z`: pulse at 0° (µs).
    pub pulse_at_zero_us: Option<i16>,
    /// `K`: µs per degree, in thousandths.
    pub us_per_deg_milli: Option<u16>,
    /// `D`: reversed.
    pub reversed: Option<bool>,
    /// `A`: narrowest pulse (µs).
    pub min_us: Option<u16>,
    /// `B`: widest pulse (µs).
    pub max_us: Option<u16>,
    /// `V`: speed limit (°/s).
    pub max_speed_dps: Option<u16>,
}

impl JointSettings {
    /// `config` with these settings applied.
    #[must_use]
    pub fn apply(&self, config: super::JointConfig) -> super::JointConfig {
        super::JointConfig {
            min_cdeg: self.min_cdeg.unwrap_or(config.min_cdeg),
            max_cdeg: self.max_cdeg.unwrap_or(config.max_cdeg),
            home_cdeg: self.home_cdeg.unwrap_or(config.home_cdeg),
            park_cdeg: self.park_cdeg.unwrap_or(config.park_cdeg),
            pulse_at_zero_us: self.pulse_at_zero_us.unwrap_or(config.pulse_at_zero_us),
            us_per_deg_milli: self.us_per_deg_milli.unwrap_or(config.us_per_deg_milli),
            reversed: self.reversed.unwrap_or(config.reversed),
            min_us: self.min_us.unwrap_or(config.min_us),
            max_us: self.max_us.unwrap_or(config.max_us),
            max_speed_dps: self.max_speed_dps.unwrap_or(config.max_speed_dps),
        }
    }
}

/// A short piece of the input, kept for error messages without allocating.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct Word {
    bytes: [u8; 8],
    len: u8,
}

impl Word {
    fn new(s: &str) -> Self {
        let mut bytes = [0u8; 8];
        let mut n = s.len().min(8);
        while !s.is_char_boundary(n) {
            n -= 1;
        }
        bytes[..n].copy_from_slice(&s.as_bytes()[..n]);
        Self {
            bytes,
            len: n as u8,
        }
    }

    /// The text (at most eight bytes of it).
    #[must_use]
    pub fn as_str(&self) -> &str {
        core::str::from_utf8(&self.bytes[..usize::from(self.len)]).unwrap_or("")
    }
}

impl fmt::Debug for Word {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self.as_str(), f)
    }
}

/// Why a text line is not a command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum TextError {
    /// The command word is not one of the table's.
    UnknownCommand(Word),
    /// Something other than a letter where a parameter should start.
    ExpectedLetter(Word),
    /// A parameter letter with no number.
    MissingNumber(char),
    /// A parameter's number does not parse or is not finite.
    BadNumber(char),
    /// The same parameter twice.
    Duplicate(char),
    /// A parameter this command does not take.
    Unexpected(char),
    /// A parameter this command needs.
    Missing(char),
    /// A parameter's number is outside what it can be.
    OutOfRange {
        /// The parameter.
        letter: char,
        /// What it may be, in words ("1 to 600 deg/s").
        range: &'static str,
    },
    /// A move that names no coordinate or joint.
    NothingToMove,
    /// A program name that is not at most 24 printable characters in double quotes, last.
    BadName,
}

impl fmt::Display for TextError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::UnknownCommand(w) => {
                write!(f, "unknown command '{}'; type help", w.as_str())
            }
            Self::ExpectedLetter(w) => {
                write!(f, "expected a parameter letter at '{}'", w.as_str())
            }
            Self::MissingNumber(c) => write!(f, "{c} needs a number"),
            Self::BadNumber(c) => write!(f, "{c} has a number that does not parse"),
            Self::Duplicate(c) => write!(f, "{c} given twice"),
            Self::Unexpected(c) => write!(f, "this command takes no {c}"),
            Self::Missing(c) => write!(f, "this command needs {c}"),
            Self::OutOfRange { letter, range } => write!(f, "{letter} must be {range}"),
            Self::NothingToMove => f.write_str("give at least one coordinate or joint"),
            Self::BadName => f.write_str(
                "the name must be at most 24 printable characters in double quotes, last on the line",
            ),
        }
    }
}

impl core::error::Error for TextError {}

/// The parameter words of a line, by letter.
struct Words {
    values: [Option<f32>; 26],
}

impl Words {
    fn parse(mut rest: &str) -> Result<Self, TextError> {
        let mut values = [None; 26];
        loop {
            rest = rest.trim_start();
            let Some(first) = rest.chars().next() else {
                break;
            };
            if !first.is_ascii_alphabetic() {
                return Err(TextError::ExpectedLetter(Word::new(rest)));
            }
            let letter = first.to_ascii_uppercase();
            rest = rest[1..].trim_start();
            let end = rest
                .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == '+'))
                .unwrap_or(rest.len());
            let (number, tail) = rest.split_at(end);
            rest = tail;
            if number.is_empty() {
                return Err(TextError::MissingNumber(letter));
            }
            let value = number
                .parse::<f32>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or(TextError::BadNumber(letter))?;
            let slot = &mut values[usize::from(letter as u8 - b'A')];
            if slot.is_some() {
                return Err(TextError::Duplicate(letter));
            }
            *slot = Some(value);
        }
        Ok(Self { values })
    }

    fn get(&self, letter: char) -> Option<f32> {
        self.values[usize::from(letter as u8 - b'A')]
    }

    /// Fails on any letter given that is not in `allowed`.
    fn only(&self, allowed: &str) -> Result<(), TextError> {
        for (i, v) in self.values.iter().enumerate() {
            let letter = char::from(b'A' + i as u8);
            if v.is_some() && !allowed.contains(letter) {
                return Err(TextError::Unexpected(letter));
            }
        }
        Ok(())
    }

    /// A speed (°/s) within [`SPEED_RANGE`].
    fn speed(&self, letter: char) -> Result<Option<f32>, TextError> {
        match self.get(letter) {
            Some(v)
                if !(f32::from(MIN_SPEED_DPS)..=f32::from(MAX_SPEED_LIMIT_DPS)).contains(&v) =>
            {
                Err(TextError::OutOfRange {
                    letter,
                    range: SPEED_RANGE,
                })
            }
            v => Ok(v),
        }
    }

    /// A duration (ms) within [`DURATION_RANGE`].
    fn duration_ms(&self, letter: char) -> Result<Option<u16>, TextError> {
        Ok(self
            .integer(letter, 0.0, f32::from(MAX_DURATION_MS), DURATION_RANGE)?
            .map(|v| v as u16))
    }

    fn integer(
        &self,
        letter: char,
        min: f32,
        max: f32,
        range: &'static str,
    ) -> Result<Option<i32>, TextError> {
        match self.get(letter) {
            None => Ok(None),
            Some(v) if v >= min && v <= max && v == (v as i32) as f32 => Ok(Some(v as i32)),
            Some(_) => Err(TextError::OutOfRange { letter, range }),
        }
    }

    fn flag(&self, letter: char) -> Result<Option<bool>, TextError> {
        Ok(self.integer(letter, 0.0, 1.0, "0 or 1")?.map(|v| v == 1))
    }

    /// Scaled and rounded into `i16`, or out of range.
    fn scaled_i16(
        &self,
        letter: char,
        scale: f32,
        range: &'static str,
    ) -> Result<Option<i16>, TextError> {
        match self.get(letter) {
            None => Ok(None),
            Some(v) => {
                let s = v * scale;
                if s.abs() > 32_767.0 {
                    return Err(TextError::OutOfRange { letter, range });
                }
                let r = if s >= 0.0 { s + 0.5 } else { s - 0.5 };
                Ok(Some(r as i16))
            }
        }
    }

    /// Scaled and rounded into `u16`, or out of range.
    fn scaled_u16(
        &self,
        letter: char,
        scale: f32,
        range: &'static str,
    ) -> Result<Option<u16>, TextError> {
        match self.get(letter) {
            None => Ok(None),
            Some(v) => {
                let s = v * scale;
                if !(0.0..=65_535.0).contains(&s) {
                    return Err(TextError::OutOfRange { letter, range });
                }
                Ok(Some((s + 0.5) as u16))
            }
        }
    }
}

/// Parses one line (without its line ending). `Ok(None)` for a blank or comment-only line.
///
/// # Errors
/// [`TextError`] saying what is wrong; never panics, whatever the input.
pub fn parse(line: &str) -> Result<Option<Command>, TextError> {
    let line = match line.find(';') {
        Some(i) => &line[..i],
        None => line,
    }
    .trim();
    if line.is_empty() {
        return Ok(None);
    }
    if line.eq_ignore_ascii_case("help") || line == "?" {
        return Ok(Some(Command::Help));
    }
    let first = line.as_bytes()[0].to_ascii_uppercase();
    if !first.is_ascii_alphabetic() {
        return Err(TextError::UnknownCommand(Word::new(line)));
    }
    let after_letter = &line[1..];
    let digits = after_letter
        .find(|c: char| !c.is_ascii_digit())
        .unwrap_or(after_letter.len());
    let (number, rest) = after_letter.split_at(digits);
    // Name the whole first word in the error, as the person typed it.
    let token_end = line
        .find(|c: char| c.is_ascii_whitespace())
        .unwrap_or(line.len());
    let unknown = || TextError::UnknownCommand(Word::new(&line[..token_end]));
    // The command word must end here: at a space, a parameter letter or the end.
    if rest.starts_with(|c: char| !(c.is_ascii_whitespace() || c.is_ascii_alphabetic())) {
        return Err(unknown());
    }
    let code: Option<u16> = if number.is_empty() {
        None
    } else {
        // A number too large for any command (`J70000`) is no command, not a missing number.
        Some(number.parse().map_err(|_| unknown())?)
    };
    let known = matches!(
        (first, code),
        (b'G', Some(0 | 1 | 28))
            | (b'J', None)
            | (
                b'M',
                Some(0 | 17 | 18 | 112 | 114 | 115 | 250 | 251 | 500 | 501 | 502 | 503 | 800..=804)
            )
    );
    if !known {
        return Err(unknown());
    }
    if let (b'M', Some(code @ 800..=804)) = (first, code) {
        return program::parse(code, rest).map(Some);
    }
    let words = Words::parse(rest)?;
    let command = match (first, code) {
        (b'G', Some(0)) => {
            words.only("XYZPF")?;
            let (x, y, z) = (words.get('X'), words.get('Y'), words.get('Z'));
            if x.is_none() && y.is_none() && z.is_none() {
                return Err(TextError::NothingToMove);
            }
            Command::MoveTo {
                x,
                y,
                z,
                pitch: words.get('P'),
                speed: words.speed('F')?,
            }
        }
        (b'G', Some(1)) | (b'J', None) => {
            words.only("BSEWRGTF")?;
            let joints = ['B', 'S', 'E', 'W', 'R', 'G'].map(|c| words.get(c));
            if joints.iter().all(Option::is_none) {
                return Err(TextError::NothingToMove);
            }
            Command::MoveJoints {
                joints,
                duration_ms: words.duration_ms('T')?,
                speed: words.speed('F')?,
            }
        }
        (b'G', Some(28)) => no_params(&words, Command::Home)?,
        (b'M', Some(0)) => no_params(&words, Command::Stop)?,
        (b'M', Some(112)) => no_params(&words, Command::EmergencyStop)?,
        (b'M', Some(17)) => no_params(&words, Command::Attach)?,
        (b'M', Some(18)) => no_params(&words, Command::Detach)?,
        (b'M', Some(114)) => no_params(&words, Command::Report)?,
        (b'M', Some(115)) => no_params(&words, Command::Info)?,
        (b'M', Some(500)) => no_params(&words, Command::StoreConfig)?,
        (b'M', Some(501)) => no_params(&words, Command::LoadConfig)?,
        (b'M', Some(502)) => no_params(&words, Command::FactoryReset)?,
        (b'M', Some(503)) => no_params(&words, Command::ReportConfig)?,
        (b'M', Some(250)) => {
            words.only("JLUHPZKDABV")?;
            let joint = words
                .integer('J', 0.0, 5.0, "0 (base) to 5 (gripper)")?
                .ok_or(TextError::Missing('J'))? as u8;
            let angle = "-327.67 to 327.67 deg";
            let pulse = "0 to 65535 us";
            let settings = JointSettings {
                min_cdeg: words.scaled_i16('L', 100.0, angle)?,
                max_cdeg: words.scaled_i16('U', 100.0, angle)?,
                home_cdeg: words.scaled_i16('H', 100.0, angle)?,
                park_cdeg: words.scaled_i16('P', 100.0, angle)?,
                pulse_at_zero_us: words.scaled_i16('Z', 1.0, "-32767 to 32767 us")?,
                us_per_deg_milli: words.scaled_u16('K', 1000.0, "0 to 65.535 us/deg")?,
                reversed: words.flag('D')?,
                min_us: words.scaled_u16('A', 1.0, pulse)?,
                max_us: words.scaled_u16('B', 1.0, pulse)?,
                max_speed_dps: words.speed('V')?.map(|v| (v + 0.5) as u16),
            };
            Command::SetJoint { joint, settings }
        }
        (b'M', Some(251)) => {
            words.only("TD")?;
            Command::SetWatchdog {
                timeout_ms: words.duration_ms('T')?,
                detach: words.flag('D')?,
            }
        }
        _ => return Err(unknown()),
    };
    Ok(Some(command))
}

fn no_params(words: &Words, command: Command) -> Result<Command, TextError> {
    words.only("")?;
    Ok(command)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::string::ToString;

    fn ok(line: &str) -> Command {
        parse(line).unwrap().unwrap()
    }

    #[test]
    fn move_to_forms() {
        let expect = Command::MoveTo {
            x: Some(10.0),
            y: Some(0.0),
            z: Some(30.0),
            pitch: None,
            speed: None,
        };
        for line in [
            "G0 X10 Y0 Z30",
            "g0 x10 y0 z30",
            "  G0   X 10  Y0 Z30.0 ",
            "G0X10Y0Z30",
            "G00 X10 Y0 Z30 ; comment",
            "G0\tX+10 Y-0 Z30",
        ] {
            assert_eq!(ok(line), expect, "{line}");
        }
        assert_eq!(
            ok("G0 Z12.5 P-45 F30"),
            Command::MoveTo {
                x: None,
                y: None,
                z: Some(12.5),
                pitch: Some(-45.0),
                speed: Some(30.0)
            }
        );
    }

    #[test]
    fn joint_moves() {
        let c = ok("G1 B10 S90 E-5 W0 R0 G45 T1500 F60");
        assert_eq!(
            c,
            Command::MoveJoints {
                joints: [
                    Some(10.0),
                    Some(90.0),
                    Some(-5.0),
                    Some(0.0),
                    Some(0.0),
                    Some(45.0)
                ],
                duration_ms: Some(1500),
                speed: Some(60.0)
            }
        );
        assert_eq!(
            ok("j s45"),
            Command::MoveJoints {
                joints: [None, Some(45.0), None, None, None, None],
                duration_ms: None,
                speed: None
            }
        );
        assert_eq!(ok("JB1"), ok("J B1"));
    }

    #[test]
    fn simple_commands() {
        assert_eq!(ok("G28"), Command::Home);
        assert_eq!(ok("m0"), Command::Stop);
        assert_eq!(ok("M112"), Command::EmergencyStop);
        assert_eq!(ok("M17"), Command::Attach);
        assert_eq!(ok("M18"), Command::Detach);
        assert_eq!(ok("M114"), Command::Report);
        assert_eq!(ok("M115"), Command::Info);
        assert_eq!(ok("M502"), Command::FactoryReset);
        assert_eq!(ok("M500"), Command::StoreConfig);
        assert_eq!(ok("m501 ; undo"), Command::LoadConfig);
        assert_eq!(parse("M500 J1"), Err(TextError::Unexpected('J')));
        assert_eq!(ok("M503"), Command::ReportConfig);
        assert_eq!(ok("HELP"), Command::Help);
        assert_eq!(ok("?"), Command::Help);
        assert_eq!(parse("   "), Ok(None));
        assert_eq!(parse("; just a comment"), Ok(None));
    }

    #[test]
    fn config_commands() {
        assert_eq!(
            ok("M250 J1 L-10 U170.5 Z510 K11.2 D1 V45"),
            Command::SetJoint {
                joint: 1,
                settings: JointSettings {
                    min_cdeg: Some(-1000),
                    max_cdeg: Some(17050),
                    pulse_at_zero_us: Some(510),
                    us_per_deg_milli: Some(11200),
                    reversed: Some(true),
                    max_speed_dps: Some(45),
                    ..JointSettings::default()
                }
            }
        );
        assert_eq!(
            ok("M251 T250 D1"),
            Command::SetWatchdog {
                timeout_ms: Some(250),
                detach: Some(true)
            }
        );
    }

    #[test]
    fn errors_are_specific() {
        let err = |line: &str| parse(line).unwrap_err();
        assert!(matches!(err("G7 X1"), TextError::UnknownCommand(w) if w.as_str() == "G7"));
        assert!(matches!(err("hello"), TextError::UnknownCommand(_)));
        assert!(matches!(err("M"), TextError::UnknownCommand(_)));
        assert!(matches!(err("1234"), TextError::UnknownCommand(_)));
        assert!(matches!(err("G0-5"), TextError::UnknownCommand(_)));
        assert!(matches!(err("J70000 B1"), TextError::UnknownCommand(w) if w.as_str() == "J70000"));
        assert!(matches!(err("J5 B1"), TextError::UnknownCommand(_)));
        assert!(matches!(
            err("G99999999999 X1"),
            TextError::UnknownCommand(_)
        ));
        assert_eq!(err("G0 X"), TextError::MissingNumber('X'));
        assert_eq!(err("G0 X1.2.3"), TextError::BadNumber('X'));
        assert_eq!(err("G0 X1 X2"), TextError::Duplicate('X'));
        assert_eq!(err("G0 X1 B2"), TextError::Unexpected('B'));
        assert_eq!(err("G0 P-45"), TextError::NothingToMove);
        assert_eq!(err("G1 T100"), TextError::NothingToMove);
        let out_of_range = |line: &str, letter: char| {
            assert!(
                matches!(err(line), TextError::OutOfRange { letter: l, .. } if l == letter),
                "{line}: {:?}",
                parse(line)
            );
        };
        out_of_range("G0 X1 F0", 'F');
        out_of_range("G1 B10 F0.000001", 'F');
        out_of_range("G1 B10 F0.99", 'F');
        out_of_range("G1 B10 F600.5", 'F');
        out_of_range("G1 B10 T60001", 'T');
        out_of_range("M251 T60001", 'T');
        assert!(matches!(
            ok("G1 B10 F1"),
            Command::MoveJoints {
                speed: Some(1.0),
                ..
            }
        ));
        assert!(matches!(
            ok("G1 B10 F600"),
            Command::MoveJoints {
                speed: Some(600.0),
                ..
            }
        ));
        assert!(matches!(
            ok("G1 B10 T60000"),
            Command::MoveJoints {
                duration_ms: Some(60_000),
                ..
            }
        ));
        assert_eq!(
            err("G1 B10 F0.000001").to_string(),
            "F must be 1 to 600 deg/s"
        );
        assert_eq!(err("G1 B1 T70000").to_string(), "T must be 0 to 60000 ms");
        assert_eq!(err("G28 X1"), TextError::Unexpected('X'));
        assert_eq!(err("M250 L1"), TextError::Missing('J'));
        out_of_range("M250 J6", 'J');
        out_of_range("M250 J1.5", 'J');
        out_of_range("M250 J1 L400", 'L');
        out_of_range("M250 J1 V700", 'V');
        out_of_range("M251 D2", 'D');
        assert!(matches!(err("G0 X1 *"), TextError::ExpectedLetter(_)));
        // Forty nines overflow f32 to infinity, which is refused.
        let huge = "G0 X9999999999999999999999999999999999999999";
        assert_eq!(err(huge), TextError::BadNumber('X'));
    }

    proptest::proptest! {
        #[test]
        fn never_panics_on_any_printable_line(line in "[ -~]{0,96}") {
            let _ = parse(&line);
        }

        #[test]
        fn never_panics_on_any_string(line in proptest::prelude::any::<std::string::String>()) {
            let _ = parse(&line);
        }

        #[test]
        fn never_panics_on_g_code_like_lines(
            line in "[GMJgmj ]{0,2}[0-9]{0,4}( ?[A-Za-z] ?[-+.0-9]{0,6}){0,8}"
        ) {
            let _ = parse(&line);
        }
    }
}
