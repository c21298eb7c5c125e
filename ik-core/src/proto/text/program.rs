//! The console's program commands, `M800`–`M804`: upload a program a waypoint a line, store it,
//! report it, run it. Typed in the same units as the moves (cm, °, ms) and turned here into the
//! wire's ([`StoredWaypoint`], [`StoredLimits`]), so a typed upload and a binary one store the
//! same bytes and report the same CRC.
//!
//! ```text
//! M800 N7 F60 A120 V3 C20 "square"   begin: 7 waypoints, limits (°/s, °/s², cm/s, cm/s²), name
//! M801 I0 X17 Y-4 Z6 P-90 G60        waypoint 0: a tip target (cm), pitch, roll, gripper (°)
//! M801 I1 X17 Y-4 Z2 P-90 L1 T500    waypoint 1: by a straight line, then 500 ms of dwell
//! M801 I2 B0 S90 E0 W0 R0 G90        waypoint 2: six joint angles (°)
//! M802 C1a2b3c4d                     check (count, the CRC if given, the plan) and store
//! M803                               report the stored program
//! M804                               run it (M0 stops it)
//! ```

use super::{Command, TextError, Words};
use crate::program::stored::{
    MAX_DWELL_MS, NAME_CAPACITY, PROGRAM_CAPACITY, ProgramName, StoredGoal, StoredLimits,
    StoredWaypoint,
};

const ANGLE: &str = "-327.67 to 327.67 deg";
const POSITION: &str = "-327.67 to 327.67 cm";

/// Parses `M800`–`M804` (`code`), `rest` being everything after the command word.
pub(super) fn parse(code: u16, rest: &str) -> Result<Command, TextError> {
    match code {
        800 => begin(rest),
        801 => waypoint(&Words::parse(rest)?),
        802 => Ok(Command::StoreProgram { crc: crc(rest)? }),
        803 => {
            Words::parse(rest)?.only("")?;
            Ok(Command::ReportProgram)
        }
        _ => {
            Words::parse(rest)?.only("")?;
            Ok(Command::RunProgram)
        }
    }
}

/// `M800 N<count> [F] [A] [V] [C] ["name"]`: the name, if any, comes last, in double quotes.
fn begin(rest: &str) -> Result<Command, TextError> {
    let (params, name) = match rest.split_once('"') {
        None => (rest, ProgramName::EMPTY),
        Some((params, quoted)) => {
            let text = quoted.strip_suffix('"').unwrap_or(quoted);
            if text.contains('"') {
                return Err(TextError::BadName);
            }
            (
                params,
                ProgramName::new(text).map_err(|_| TextError::BadName)?,
            )
        }
    };
    let words = Words::parse(params)?;
    words.only("NFAVC")?;
    let count = words
        .integer('N', 1.0, PROGRAM_CAPACITY as f32, "1 to 64 waypoints")?
        .ok_or(TextError::Missing('N'))? as u8;
    let defaults = StoredLimits::default();
    let limit = |letter, max: f32, range, default| -> Result<u32, TextError> {
        match words.get(letter) {
            None => Ok(default),
            Some(v) if v > 0.0 && v <= max && v * 100.0 >= 0.5 => Ok((v * 100.0 + 0.5) as u32),
            Some(_) => Err(TextError::OutOfRange { letter, range }),
        }
    };
    let limits = StoredLimits {
        speed_cdeg_s: limit('F', 600.0, super::SPEED_RANGE, defaults.speed_cdeg_s)?,
        accel_cdeg_s2: limit(
            'A',
            100_000.0,
            "0.01 to 100000 deg/s2",
            defaults.accel_cdeg_s2,
        )?,
        line_speed_tenth_mm_s: limit(
            'V',
            1_000.0,
            "0.01 to 1000 cm/s",
            defaults.line_speed_tenth_mm_s,
        )?,
        line_accel_tenth_mm_s2: limit(
            'C',
            100_000.0,
            "0.01 to 100000 cm/s2",
            defaults.line_accel_tenth_mm_s2,
        )?,
    };
    Ok(Command::BeginProgram {
        count,
        name,
        limits,
    })
}

/// `M801 I<index> X Y Z [P] [R] [G] [L] [T]` or `M801 I<index> B S E W R G [L] [T]`.
fn waypoint(words: &Words) -> Result<Command, TextError> {
    words.only("IXYZPBSEWRGLT")?;
    let index = words
        .integer('I', 0.0, (PROGRAM_CAPACITY - 1) as f32, "0 to 63")?
        .ok_or(TextError::Missing('I'))? as u8;
    let angle = |letter| words.scaled_i16(letter, 100.0, ANGLE);
    let tip = ['X', 'Y', 'Z'].iter().any(|c| words.get(*c).is_some());
    let goal = if tip {
        if let Some(c) = ['B', 'S', 'E', 'W']
            .into_iter()
            .find(|c| words.get(*c).is_some())
        {
            return Err(TextError::Unexpected(c));
        }
        let position = |letter| {
            words
                .scaled_i16(letter, 100.0, POSITION)?
                .ok_or(TextError::Missing(letter))
        };
        StoredGoal::Tip {
            x: position('X')?,
            y: position('Y')?,
            z: position('Z')?,
            pitch: angle('P')?,
            wrist_roll: angle('R')?,
            gripper: angle('G')?,
        }
    } else {
        if words.get('P').is_some() {
            return Err(TextError::Unexpected('P'));
        }
        let mut joints = [0i16; 6];
        for (slot, letter) in joints.iter_mut().zip(['B', 'S', 'E', 'W', 'R', 'G']) {
            *slot = angle(letter)?.ok_or(TextError::Missing(letter))?;
        }
        StoredGoal::Joints(joints)
    };
    let dwell_ms = words
        .integer('T', 0.0, MAX_DWELL_MS as f32, "0 to 3600000 ms")?
        .unwrap_or(0) as u32;
    Ok(Command::ProgramWaypoint {
        index,
        waypoint: StoredWaypoint {
            goal,
            line: words.flag('L')?.unwrap_or(false),
            dwell_ms,
        },
    })
}

/// `[C<1–8 hex digits>]`: the program's CRC, in hex as `M803` prints it (a decimal `C` would
/// not survive the console's `f32` numbers).
fn crc(rest: &str) -> Result<Option<u32>, TextError> {
    let rest = rest.trim();
    let Some(first) = rest.chars().next() else {
        return Ok(None);
    };
    if !first.eq_ignore_ascii_case(&'C') {
        return Err(if first.is_ascii_alphabetic() {
            TextError::Unexpected(first.to_ascii_uppercase())
        } else {
            TextError::ExpectedLetter(super::Word::new(rest))
        });
    }
    let digits = rest[1..].trim_start();
    let digits = digits.strip_prefix("0x").unwrap_or(digits);
    if digits.is_empty() {
        return Err(TextError::MissingNumber('C'));
    }
    if digits.len() > 8 || !digits.bytes().all(|b| b.is_ascii_hexdigit()) {
        return Err(TextError::BadNumber('C'));
    }
    u32::from_str_radix(digits, 16)
        .map(Some)
        .map_err(|_| TextError::BadNumber('C'))
}

// The console's words for the name stay in step with the capacity.
const _: () = assert!(NAME_CAPACITY == 24 && PROGRAM_CAPACITY == 64);

#[cfg(test)]
mod tests {
    use super::super::parse;
    use super::*;

    fn ok(line: &str) -> Command {
        parse(line).unwrap().unwrap()
    }

    #[test]
    fn begin_takes_a_count_limits_and_a_quoted_name() {
        assert_eq!(
            ok("M800 N7 F60 A120 V3 C20 \"square on the table\""),
            Command::BeginProgram {
                count: 7,
                name: ProgramName::new("square on the table").unwrap(),
                limits: StoredLimits {
                    speed_cdeg_s: 6000,
                    accel_cdeg_s2: 12_000,
                    line_speed_tenth_mm_s: 300,
                    line_accel_tenth_mm_s2: 2000,
                },
            }
        );
        assert_eq!(
            ok("m800 n1"),
            Command::BeginProgram {
                count: 1,
                name: ProgramName::EMPTY,
                limits: StoredLimits::default(),
            }
        );
        assert_eq!(parse("M800"), Err(TextError::Missing('N')));
        assert!(matches!(
            parse("M800 N65"),
            Err(TextError::OutOfRange { letter: 'N', .. })
        ));
        assert!(matches!(
            parse("M800 N0"),
            Err(TextError::OutOfRange { letter: 'N', .. })
        ));
        assert!(matches!(
            parse("M800 N2 F0"),
            Err(TextError::OutOfRange { letter: 'F', .. })
        ));
        assert!(matches!(
            parse("M800 N2 C-1"),
            Err(TextError::OutOfRange { letter: 'C', .. })
        ));
        assert_eq!(parse("M800 N2 \"a\"b\""), Err(TextError::BadName));
        assert_eq!(
            parse("M800 N2 \"a name longer than twenty-four\""),
            Err(TextError::BadName)
        );
        assert_eq!(parse("M800 N2 X1"), Err(TextError::Unexpected('X')));
    }

    #[test]
    fn waypoints_are_tips_or_six_joints() {
        assert_eq!(
            ok("M801 I1 X17 Y-4 Z2.5 P-90 G60 L1 T500"),
            Command::ProgramWaypoint {
                index: 1,
                waypoint: StoredWaypoint {
                    goal: StoredGoal::Tip {
                        x: 1700,
                        y: -400,
                        z: 250,
                        pitch: Some(-9000),
                        wrist_roll: None,
                        gripper: Some(6000),
                    },
                    line: true,
                    dwell_ms: 500,
                },
            }
        );
        assert_eq!(
            ok("M801 I0 B0 S90 E-30 W-60 R0 G90"),
            Command::ProgramWaypoint {
                index: 0,
                waypoint: StoredWaypoint {
                    goal: StoredGoal::Joints([0, 9000, -3000, -6000, 0, 9000]),
                    line: false,
                    dwell_ms: 0,
                },
            }
        );
        assert_eq!(parse("M801 X1 Y2 Z3"), Err(TextError::Missing('I')));
        assert_eq!(parse("M801 I0 X1 Y2"), Err(TextError::Missing('Z')));
        assert_eq!(
            parse("M801 I0 X1 Y2 Z3 B4"),
            Err(TextError::Unexpected('B'))
        );
        assert_eq!(
            parse("M801 I0 B0 S90 E0 W0 R0"),
            Err(TextError::Missing('G'))
        );
        assert_eq!(
            parse("M801 I0 B0 S90 E0 W0 R0 G0 P1"),
            Err(TextError::Unexpected('P'))
        );
        assert!(matches!(
            parse("M801 I64 B0"),
            Err(TextError::OutOfRange { letter: 'I', .. })
        ));
        assert!(matches!(
            parse("M801 I0 X400 Y0 Z0"),
            Err(TextError::OutOfRange { letter: 'X', .. })
        ));
        assert!(matches!(
            parse("M801 I0 X1 Y0 Z0 T3600001"),
            Err(TextError::OutOfRange { letter: 'T', .. })
        ));
        assert!(matches!(
            parse("M801 I0 X1 Y0 Z0 L2"),
            Err(TextError::OutOfRange { letter: 'L', .. })
        ));
    }

    #[test]
    fn store_report_and_run() {
        assert_eq!(ok("M802"), Command::StoreProgram { crc: None });
        assert_eq!(
            ok("M802 C1a2B3c4D"),
            Command::StoreProgram {
                crc: Some(0x1a2b_3c4d)
            }
        );
        assert_eq!(
            ok("m802 c 0xFFFFFFFF ; all ones"),
            Command::StoreProgram {
                crc: Some(u32::MAX)
            }
        );
        assert_eq!(parse("M802 C"), Err(TextError::MissingNumber('C')));
        assert_eq!(parse("M802 C123456789"), Err(TextError::BadNumber('C')));
        assert_eq!(parse("M802 C12 34"), Err(TextError::BadNumber('C')));
        assert_eq!(parse("M802 X12"), Err(TextError::Unexpected('X')));
        assert!(matches!(parse("M802 *"), Err(TextError::ExpectedLetter(_))));
        assert_eq!(ok("M803"), Command::ReportProgram);
        assert_eq!(ok("M804"), Command::RunProgram);
        assert_eq!(parse("M804 I1"), Err(TextError::Unexpected('I')));
        assert!(matches!(parse("M805"), Err(TextError::UnknownCommand(_))));
    }
}
