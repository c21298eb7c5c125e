//! A program as the arm keeps it in flash and as it crosses the wire: compact, integer, versioned
//! and CRC-checked (`no_std`, no allocation; feature `proto`).
//!
//! The JSON file ([`super::file`]) is for people and the page; the arm has no JSON parser and a
//! few KB of flash for a program, so it keeps this instead: every waypoint in the wire's units
//! (centidegrees, 0.1 mm, milliseconds, see [`crate::proto::config`]), postcard-encoded, at most
//! [`PROGRAM_CAPACITY`] waypoints. The wire's upload messages carry the same types
//! ([`StoredWaypoint`] one per frame), so what the host sends is byte for byte what is stored.
//!
//! # The record
//!
//! ```text
//!  ┌────────┬─────────┬──────────┬──────────────────────────────────────┬─────────────┐
//!  │ "RLPG" │ version │ length   │ body                                 │ CRC-32 (LE) │
//!  │ 4 B    │ 1 B     │ 2 B (LE) │ length B                             │ 4 B         │
//!  └────────┴─────────┴──────────┴──────────────────────────────────────┴─────────────┘
//!  body = postcard(name) ‖ postcard(limits) ‖ count (1 B, 1–64) ‖ count × postcard(waypoint)
//!  CRC-32/ISO-HDLC over everything before it.
//! ```
//!
//! The program's own CRC, [`StoredProgram::crc`], is the CRC-32 of the body alone: the host
//! computes it from what it uploads and sends it with the store command, the device compares it
//! with what it received, and `M803` / [`ProgramInfo`] report it, so anyone can tell which
//! program an arm holds. A waypoint is 5–28 bytes; the largest record is under
//! [`MAX_PROGRAM_RECORD`] (2 KiB, half a flash sector; a test checks the worst case).
//!
//! Decoding refuses, with a [`StoredError`] naming why, erased flash (magic), a record of another
//! layout (version), a cut or overlong one (length), a torn or decayed one (CRC), one that does
//! not decode or has bytes left over (malformed), and values outside what a program may hold
//! (count, limits, dwell): never a half-loaded program. Whether the arm can reach the waypoints
//! is the planner's question ([`super::plan_into`]), asked by the device before it stores one.

use core::fmt;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::kinematics::target::{PitchPolicy, Target};
use crate::math::to_deg;
use crate::proto::WireJoints;
use crate::proto::config::{
    cdeg_to_rad, cm_to_tenth_mm, pose_to_wire, rad_to_cdeg, tenth_mm_to_cm, wire_to_pose,
};
use crate::proto::crc32;

use super::waypoint::{Goal, MoveKind, PlanLimits, Waypoint};

/// Most waypoints a stored program holds.
pub const PROGRAM_CAPACITY: usize = 64;

/// Longest program name (bytes of printable ASCII).
pub const NAME_CAPACITY: usize = 24;

/// Longest dwell at a waypoint (ms): an hour, as the program file allows.
pub const MAX_DWELL_MS: u32 = 3_600_000;

/// The record's first four bytes.
pub const PROGRAM_MAGIC: [u8; 4] = *b"RLPG";

/// The record layout's version; bump it when the body changes shape.
pub const PROGRAM_RECORD_VERSION: u8 = 1;

/// Largest record (bytes): header, the largest body, CRC.
pub const MAX_PROGRAM_RECORD: usize = 2048;

const HEADER: usize = 4 + 1 + 2;

/// Why a program cannot be stored, encoded or loaded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum StoredError {
    /// Nothing stored (or not even a header's worth).
    Empty,
    /// The first bytes are not [`PROGRAM_MAGIC`] (erased or foreign data).
    BadMagic,
    /// A record of another layout version.
    Version {
        /// The version found.
        found: u8,
    },
    /// The length field runs past the data or the limit, or the buffer is too small.
    Length,
    /// The record's CRC does not match (a torn or decayed write).
    Crc,
    /// The body does not decode as a program, or has bytes after it.
    Malformed,
    /// No waypoints.
    NoWaypoints,
    /// More waypoints than [`PROGRAM_CAPACITY`].
    TooManyWaypoints {
        /// How many were asked for.
        count: usize,
    },
    /// The name is longer than [`NAME_CAPACITY`] or not printable ASCII.
    Name,
    /// A speed or acceleration limit is zero, not finite, or not the same for every joint.
    Limits,
    /// A waypoint's angle or position does not fit the wire's units (±327.67°, ±327.67 cm).
    OutOfRange {
        /// The waypoint (from 0).
        index: usize,
    },
    /// A waypoint's dwell is negative, not finite, or longer than [`MAX_DWELL_MS`].
    Dwell {
        /// The waypoint (from 0).
        index: usize,
    },
}

impl fmt::Display for StoredError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::Empty => f.write_str("no stored program"),
            Self::BadMagic => f.write_str("no stored program (erased or foreign data)"),
            Self::Version { found } => write!(
                f,
                "stored program is layout version {found}, this firmware reads {PROGRAM_RECORD_VERSION}; upload it again"
            ),
            Self::Length => f.write_str("stored program has a bad length; upload it again"),
            Self::Crc => f.write_str("stored program is corrupt (CRC mismatch); upload it again"),
            Self::Malformed => f.write_str("stored program does not decode; upload it again"),
            Self::NoWaypoints => f.write_str("the program has no waypoints; give at least one"),
            Self::TooManyWaypoints { count } => write!(
                f,
                "the program has {count} waypoints, a stored program holds at most {PROGRAM_CAPACITY}; split it"
            ),
            Self::Name => write!(
                f,
                "the program name must be at most {NAME_CAPACITY} printable ASCII characters"
            ),
            Self::Limits => f.write_str(
                "a speed or acceleration limit is not a positive number the same for every joint; fix the program's limits",
            ),
            Self::OutOfRange { index } => write!(
                f,
                "waypoint {} has an angle beyond 327.67 deg or a position beyond 327 cm; bring it inside",
                index + 1
            ),
            Self::Dwell { index } => write!(
                f,
                "waypoint {} has a dwell that is negative or longer than {} s",
                index + 1,
                MAX_DWELL_MS / 1000
            ),
        }
    }
}

impl core::error::Error for StoredError {}

/// A program's name: up to [`NAME_CAPACITY`] bytes of printable ASCII, on the wire as a postcard
/// string (a length byte, then the bytes).
#[derive(Clone, Copy, PartialEq, Eq, Default, Hash)]
pub struct ProgramName {
    bytes: [u8; NAME_CAPACITY],
    len: u8,
}

impl ProgramName {
    /// No name.
    pub const EMPTY: Self = Self {
        bytes: [0; NAME_CAPACITY],
        len: 0,
    };

    /// `name`, if it is at most [`NAME_CAPACITY`] bytes of printable ASCII (space included).
    ///
    /// # Errors
    /// [`StoredError::Name`] otherwise.
    pub fn new(name: &str) -> Result<Self, StoredError> {
        let b = name.as_bytes();
        if b.len() > NAME_CAPACITY || !b.iter().all(|c| (0x20..0x7F).contains(c)) {
            return Err(StoredError::Name);
        }
        let mut bytes = [0; NAME_CAPACITY];
        bytes[..b.len()].copy_from_slice(b);
        Ok(Self {
            bytes,
            len: b.len() as u8,
        })
    }

    /// The longest prefix of `name` that makes a name: characters that are not printable ASCII
    /// become `?`, and it is cut at [`NAME_CAPACITY`] bytes.
    #[must_use]
    pub fn lossy(name: &str) -> Self {
        let mut out = Self::EMPTY;
        for c in name.chars().take(NAME_CAPACITY) {
            out.bytes[usize::from(out.len)] = if (' '..='~').contains(&c) {
                c as u8
            } else {
                b'?'
            };
            out.len += 1;
        }
        out
    }

    /// The name.
    #[must_use]
    pub fn as_str(&self) -> &str {
        let len = usize::from(self.len).min(NAME_CAPACITY);
        core::str::from_utf8(&self.bytes[..len]).unwrap_or("")
    }
}

impl fmt::Debug for ProgramName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self.as_str(), f)
    }
}

impl Serialize for ProgramName {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

impl<'de> Deserialize<'de> for ProgramName {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit;
        impl serde::de::Visitor<'_> for Visit {
            type Value = ProgramName;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, "at most {NAME_CAPACITY} bytes of printable ASCII")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<ProgramName, E> {
                ProgramName::new(v)
                    .map_err(|_| E::invalid_value(serde::de::Unexpected::Str(v), &self))
            }
        }
        d.deserialize_str(Visit)
    }
}

/// The limits a stored program's moves keep to, the same for every joint: speed in 0.01 °/s,
/// acceleration in 0.01 °/s², and the tool tip's along a line in 0.1 mm/s and 0.1 mm/s².
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct StoredLimits {
    /// Every joint's top speed (0.01 °/s).
    pub speed_cdeg_s: u32,
    /// Every joint's top acceleration (0.01 °/s²).
    pub accel_cdeg_s2: u32,
    /// The tip's top speed along a line (0.1 mm/s).
    pub line_speed_tenth_mm_s: u32,
    /// The tip's top acceleration along a line (0.1 mm/s²).
    pub line_accel_tenth_mm_s2: u32,
}

impl Default for StoredLimits {
    /// [`PlanLimits::default`]: 90 °/s, 180 °/s², 5 cm/s, 20 cm/s².
    fn default() -> Self {
        Self {
            speed_cdeg_s: 9_000,
            accel_cdeg_s2: 18_000,
            line_speed_tenth_mm_s: 500,
            line_accel_tenth_mm_s2: 2_000,
        }
    }
}

impl StoredLimits {
    /// Whether every limit is above zero.
    #[must_use]
    pub const fn is_valid(&self) -> bool {
        self.speed_cdeg_s > 0
            && self.accel_cdeg_s2 > 0
            && self.line_speed_tenth_mm_s > 0
            && self.line_accel_tenth_mm_s2 > 0
    }

    /// In the planner's units.
    #[must_use]
    pub fn to_plan_limits(&self) -> PlanLimits {
        PlanLimits::uniform_degrees(
            self.speed_cdeg_s as f32 / 100.0,
            self.accel_cdeg_s2 as f32 / 100.0,
            self.line_speed_tenth_mm_s as f32 / 100.0,
            self.line_accel_tenth_mm_s2 as f32 / 100.0,
        )
    }

    /// From the planner's limits: each joint's the same (the file's are), rounded to the wire's
    /// units.
    ///
    /// # Errors
    /// [`StoredError::Limits`] for joints that differ, or a limit that is not finite or rounds
    /// to zero.
    pub fn from_plan_limits(limits: &PlanLimits) -> Result<Self, StoredError> {
        let same = |v: &[f32; 6]| v.iter().all(|x| *x == v[0]);
        if !same(&limits.joints.max_speed) || !same(&limits.joints.max_accel) {
            return Err(StoredError::Limits);
        }
        let unit = |v: f32, scale: f32| {
            let scaled = v * scale;
            if scaled.is_finite() && scaled >= 0.5 && scaled < u32::MAX as f32 {
                Ok((scaled + 0.5) as u32)
            } else {
                Err(StoredError::Limits)
            }
        };
        Ok(Self {
            speed_cdeg_s: unit(to_deg(limits.joints.max_speed[0]), 100.0)?,
            accel_cdeg_s2: unit(to_deg(limits.joints.max_accel[0]), 100.0)?,
            line_speed_tenth_mm_s: unit(limits.line_speed, 100.0)?,
            line_accel_tenth_mm_s2: unit(limits.line_accel, 100.0)?,
        })
    }
}

/// Where a stored waypoint puts the arm, in wire units.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum StoredGoal {
    /// A tool-tip target (0.1 mm) by IK, as [`Goal::Tip`].
    Tip {
        /// x (0.1 mm).
        x: i16,
        /// y (0.1 mm).
        y: i16,
        /// z (0.1 mm).
        z: i16,
        /// Tool pitch (centidegrees); `None` for auto (nearest straight down).
        pitch: Option<i16>,
        /// Wrist roll (centidegrees); `None` keeps the previous waypoint's.
        wrist_roll: Option<i16>,
        /// Gripper (centidegrees); `None` keeps the previous waypoint's.
        gripper: Option<i16>,
    },
    /// All six joints (centidegrees), base first.
    Joints(WireJoints),
}

/// One waypoint in wire units: where, how it is reached, how long the arm stays.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct StoredWaypoint {
    /// Where.
    pub goal: StoredGoal,
    /// Reached by a straight line of the tip (`true`) or a joint move.
    pub line: bool,
    /// Dwell there (ms), at most [`MAX_DWELL_MS`].
    pub dwell_ms: u32,
}

impl Default for StoredWaypoint {
    fn default() -> Self {
        Self {
            goal: StoredGoal::Joints([0; 6]),
            line: false,
            dwell_ms: 0,
        }
    }
}

impl StoredWaypoint {
    /// `waypoint` rounded to wire units (the `index` is for the error).
    ///
    /// # Errors
    /// [`StoredError::OutOfRange`] or [`StoredError::Dwell`].
    pub fn from_waypoint(waypoint: &Waypoint, index: usize) -> Result<Self, StoredError> {
        let out_of_range = StoredError::OutOfRange { index };
        let angle = |rad: f32| {
            let cdeg = to_deg(rad) * 100.0;
            if cdeg.is_finite() && cdeg.abs() <= 32_767.0 {
                Ok(rad_to_cdeg(rad))
            } else {
                Err(out_of_range)
            }
        };
        let length = |cm: f32| {
            if cm.is_finite() && (cm * 100.0).abs() <= 32_767.0 {
                Ok(cm_to_tenth_mm(cm))
            } else {
                Err(out_of_range)
            }
        };
        let goal = match waypoint.goal {
            Goal::Tip {
                target,
                wrist_roll,
                gripper,
            } => StoredGoal::Tip {
                x: length(target.x)?,
                y: length(target.y)?,
                z: length(target.z)?,
                pitch: match target.pitch {
                    PitchPolicy::Fixed(p) => Some(angle(p)?),
                    PitchPolicy::Auto { .. } => None,
                },
                wrist_roll: wrist_roll.map(angle).transpose()?,
                gripper: gripper.map(angle).transpose()?,
            },
            Goal::Pose(pose) => {
                for a in pose.to_array() {
                    angle(a)?;
                }
                StoredGoal::Joints(pose_to_wire(pose))
            }
        };
        let ms = waypoint.dwell_s * 1000.0;
        if !(ms.is_finite() && ms >= 0.0 && ms <= MAX_DWELL_MS as f32) {
            return Err(StoredError::Dwell { index });
        }
        Ok(Self {
            goal,
            line: waypoint.kind == MoveKind::Line,
            dwell_ms: (ms + 0.5) as u32,
        })
    }

    /// In the planner's units (cm, rad, s).
    #[must_use]
    pub fn to_waypoint(&self) -> Waypoint {
        let goal = match self.goal {
            StoredGoal::Tip {
                x,
                y,
                z,
                pitch,
                wrist_roll,
                gripper,
            } => Goal::Tip {
                target: Target::new(tenth_mm_to_cm(x), tenth_mm_to_cm(y), tenth_mm_to_cm(z))
                    .with_pitch(
                        pitch.map_or(PitchPolicy::auto(), |p| PitchPolicy::Fixed(cdeg_to_rad(p))),
                    ),
                wrist_roll: wrist_roll.map(cdeg_to_rad),
                gripper: gripper.map(cdeg_to_rad),
            },
            StoredGoal::Joints(j) => Goal::Pose(wire_to_pose(j)),
        };
        Waypoint {
            goal,
            kind: if self.line {
                MoveKind::Line
            } else {
                MoveKind::Joint
            },
            dwell_s: self.dwell_ms as f32 / 1000.0,
        }
    }

    /// Whether its values are ones a program may hold (the dwell; the wire's integers bound the
    /// rest).
    #[must_use]
    pub const fn is_valid(&self) -> bool {
        self.dwell_ms <= MAX_DWELL_MS
    }
}

/// A program in wire units, up to [`PROGRAM_CAPACITY`] waypoints, held without allocation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StoredProgram {
    /// Its name.
    pub name: ProgramName,
    /// The limits its moves keep to.
    pub limits: StoredLimits,
    waypoints: [StoredWaypoint; PROGRAM_CAPACITY],
    len: u8,
}

impl StoredProgram {
    /// No waypoints yet.
    #[must_use]
    pub fn new(name: ProgramName, limits: StoredLimits) -> Self {
        Self {
            name,
            limits,
            waypoints: [StoredWaypoint::default(); PROGRAM_CAPACITY],
            len: 0,
        }
    }

    /// A planner's program (as [`super::file::Program`] holds it) in wire units.
    ///
    /// # Errors
    /// [`StoredError`]: no or too many waypoints, a name, limits or waypoint that does not fit.
    pub fn from_waypoints(
        name: &str,
        limits: &PlanLimits,
        waypoints: &[Waypoint],
    ) -> Result<Self, StoredError> {
        if waypoints.is_empty() {
            return Err(StoredError::NoWaypoints);
        }
        if waypoints.len() > PROGRAM_CAPACITY {
            return Err(StoredError::TooManyWaypoints {
                count: waypoints.len(),
            });
        }
        let mut program = Self::new(
            ProgramName::new(name)?,
            StoredLimits::from_plan_limits(limits)?,
        );
        for (index, w) in waypoints.iter().enumerate() {
            program.push(StoredWaypoint::from_waypoint(w, index)?)?;
        }
        Ok(program)
    }

    /// Appends a waypoint.
    ///
    /// # Errors
    /// [`StoredError::TooManyWaypoints`] when full, [`StoredError::Dwell`] for a dwell too long.
    pub fn push(&mut self, waypoint: StoredWaypoint) -> Result<(), StoredError> {
        let index = self.len();
        if !waypoint.is_valid() {
            return Err(StoredError::Dwell { index });
        }
        let slot = self
            .waypoints
            .get_mut(index)
            .ok_or(StoredError::TooManyWaypoints { count: index + 1 })?;
        *slot = waypoint;
        self.len += 1;
        Ok(())
    }

    /// How many waypoints.
    #[must_use]
    pub const fn len(&self) -> usize {
        self.len as usize
    }

    /// Whether it has none.
    #[must_use]
    pub const fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The waypoints.
    #[must_use]
    pub fn waypoints(&self) -> &[StoredWaypoint] {
        &self.waypoints[..self.len().min(PROGRAM_CAPACITY)]
    }

    /// The waypoints in the planner's units, written into `out`; returns the filled part.
    pub fn to_waypoints<'a>(&self, out: &'a mut [Waypoint; PROGRAM_CAPACITY]) -> &'a [Waypoint] {
        for (slot, w) in out.iter_mut().zip(self.waypoints()) {
            *slot = w.to_waypoint();
        }
        &out[..self.len().min(PROGRAM_CAPACITY)]
    }

    /// Writes the body (see the module docs) into `out`; returns its length.
    ///
    /// # Errors
    /// [`StoredError::Length`] when `out` is too small.
    pub fn encode_body(&self, out: &mut [u8]) -> Result<usize, StoredError> {
        let mut at = postcard::to_slice(&self.name, &mut *out)
            .map_err(|_| StoredError::Length)?
            .len();
        let rest = out.get_mut(at..).ok_or(StoredError::Length)?;
        at += postcard::to_slice(&self.limits, rest)
            .map_err(|_| StoredError::Length)?
            .len();
        *out.get_mut(at).ok_or(StoredError::Length)? = self.len;
        at += 1;
        for w in self.waypoints() {
            let rest = out.get_mut(at..).ok_or(StoredError::Length)?;
            at += postcard::to_slice(w, rest)
                .map_err(|_| StoredError::Length)?
                .len();
        }
        Ok(at)
    }

    /// The program's CRC: CRC-32/ISO-HDLC of its body. What the store command carries and the
    /// device reports.
    #[must_use]
    pub fn crc(&self) -> u32 {
        let mut buf = [0u8; MAX_PROGRAM_RECORD];
        // Every program of at most PROGRAM_CAPACITY waypoints fits (tested).
        let n = self.encode_body(&mut buf).unwrap_or(0);
        crc32(&buf[..n])
    }

    /// Reads a body (all of `bytes`).
    ///
    /// # Errors
    /// [`StoredError::Malformed`], or what [`StoredProgram::validate`] finds.
    pub fn decode_body(bytes: &[u8]) -> Result<Self, StoredError> {
        let bad = |_| StoredError::Malformed;
        let (name, rest) = postcard::take_from_bytes::<ProgramName>(bytes).map_err(bad)?;
        let (limits, rest) = postcard::take_from_bytes::<StoredLimits>(rest).map_err(bad)?;
        let (&count, mut rest) = rest.split_first().ok_or(StoredError::Malformed)?;
        let count = usize::from(count);
        if count > PROGRAM_CAPACITY {
            return Err(StoredError::TooManyWaypoints { count });
        }
        let mut program = Self::new(name, limits);
        for _ in 0..count {
            let (w, tail) = postcard::take_from_bytes::<StoredWaypoint>(rest).map_err(bad)?;
            program.push(w)?;
            rest = tail;
        }
        if !rest.is_empty() {
            return Err(StoredError::Malformed);
        }
        program.validate()?;
        Ok(program)
    }

    /// Whether it is a program the arm may hold: 1 to [`PROGRAM_CAPACITY`] waypoints, limits
    /// above zero, dwells at most [`MAX_DWELL_MS`].
    ///
    /// # Errors
    /// The first [`StoredError`] found.
    pub fn validate(&self) -> Result<(), StoredError> {
        if self.is_empty() {
            return Err(StoredError::NoWaypoints);
        }
        if !self.limits.is_valid() {
            return Err(StoredError::Limits);
        }
        match self.waypoints().iter().position(|w| !w.is_valid()) {
            Some(index) => Err(StoredError::Dwell { index }),
            None => Ok(()),
        }
    }

    /// Writes the whole record (header, body, CRC) into `out`; returns its length.
    ///
    /// # Errors
    /// [`StoredError::Length`] when `out` is too small.
    pub fn encode_record(&self, out: &mut [u8]) -> Result<usize, StoredError> {
        if out.len() < HEADER + 4 {
            return Err(StoredError::Length);
        }
        let body_space = out.len() - HEADER - 4;
        let len = self.encode_body(&mut out[HEADER..HEADER + body_space])?;
        out[..4].copy_from_slice(&PROGRAM_MAGIC);
        out[4] = PROGRAM_RECORD_VERSION;
        out[5..7].copy_from_slice(&(len as u16).to_le_bytes());
        let end = HEADER + len;
        let crc = crc32(&out[..end]);
        out[end..end + 4].copy_from_slice(&crc.to_le_bytes());
        Ok(end + 4)
    }

    /// Reads and checks a record (bytes after it, as a fixed-size flash read gives, are ignored).
    ///
    /// # Errors
    /// The [`StoredError`] that disqualifies it.
    pub fn decode_record(bytes: &[u8]) -> Result<Self, StoredError> {
        if bytes.len() < HEADER {
            return Err(StoredError::Empty);
        }
        if bytes[..4] != PROGRAM_MAGIC {
            return Err(StoredError::BadMagic);
        }
        if bytes[4] != PROGRAM_RECORD_VERSION {
            return Err(StoredError::Version { found: bytes[4] });
        }
        let len = usize::from(u16::from_le_bytes([bytes[5], bytes[6]]));
        let end = HEADER + len;
        if end + 4 > bytes.len() || end + 4 > MAX_PROGRAM_RECORD {
            return Err(StoredError::Length);
        }
        let stored =
            u32::from_le_bytes([bytes[end], bytes[end + 1], bytes[end + 2], bytes[end + 3]]);
        if crc32(&bytes[..end]) != stored {
            return Err(StoredError::Crc);
        }
        Self::decode_body(&bytes[HEADER..end])
    }

    /// What a device reports about it.
    #[must_use]
    pub fn info(&self) -> ProgramInfo {
        ProgramInfo {
            name: self.name,
            waypoints: self.len,
            crc: self.crc(),
            running: false,
            waypoint: 0,
        }
    }
}

/// What a device says about its stored program ([`crate::proto::DeviceMessage::Program`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct ProgramInfo {
    /// Its name.
    pub name: ProgramName,
    /// How many waypoints; 0 when none is stored.
    pub waypoints: u8,
    /// Its CRC ([`StoredProgram::crc`]); 0 when none is stored.
    pub crc: u32,
    /// Whether it is running now.
    pub running: bool,
    /// While running, the waypoint (from 0) the arm moves to or stays at.
    pub waypoint: u8,
}
