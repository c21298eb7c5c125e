//! Where the configuration lives across power cycles: a [`Storage`] holding one versioned,
//! CRC-checked record.
//!
//! ```text
//!  ┌──────────┬─────────┬────────────┬───────────────────────────┬──────────────┐
//!  │ "RLCF"   │ version │ length     │ postcard(DeviceConfig)    │ CRC-32 (LE)  │
//!  │ 4 B      │ 1 B     │ 2 B (LE)   │ length B                  │ 4 B          │
//!  └──────────┴─────────┴────────────┴───────────────────────────┴──────────────┘
//!  CRC-32/ISO-HDLC over everything before it.
//! ```
//!
//! Erased flash (all `0xFF`) fails the magic, a half-written record the CRC, a record from
//! other firmware the version, and a record whose values do not validate the config checks: in
//! each case the controller starts on factory defaults and says so ([`Flags::CONFIG_DEFAULTS`]).
//!
//! The stored program is a second record beside it, the same shape with its own magic
//! (`"RLPG"`, the layout in [`ik_core::program::stored`]), read and written through
//! [`Storage::load_program`] and [`Storage::store_program`]: a medium keeps the two apart (on the
//! chip a flash sector each), so writing one can never tear the other.
//!
//! [`MemoryStorage`] is the implementation for tests, the simulator and the page. On the chip,
//! `main.rs` keeps the configuration at the start of the flash's `nvs` data partition and the
//! program in its second 4 KiB sector ([`PROGRAM_OFFSET`]).
//!
//! [`Flags::CONFIG_DEFAULTS`]: ik_core::proto::Flags::CONFIG_DEFAULTS

use core::fmt;

use ik_core::program::stored::{MAX_PROGRAM_RECORD, StoredError, StoredProgram};
use ik_core::proto::{ConfigError, DeviceConfig, crc32};

/// The record's first four bytes.
pub const RECORD_MAGIC: [u8; 4] = *b"RLCF";

/// The record layout's version; bump it when [`DeviceConfig`] changes shape. 2: the sag
/// ([`ik_core::proto::SagConfig`]) after the watchdog. A version-1 record (from firmware before
/// sag) still loads, as a rigid arm: an update keeps the arm's settings.
pub const RECORD_VERSION: u8 = 2;

/// The configuration as layout version 1 stored it: the fields before the sag, in order (postcard
/// writes a struct as its fields one after another, as it writes a tuple).
type DeviceConfigV1 = (
    [ik_core::proto::JointConfig; 6],
    ik_core::proto::Geometry,
    ik_core::proto::WatchdogConfig,
);

/// A version-1 configuration as today's: a rigid arm.
fn from_v1((joints, geometry, watchdog): DeviceConfigV1) -> DeviceConfig {
    DeviceConfig {
        joints,
        geometry,
        watchdog,
        sag: ik_core::proto::SagConfig::from_sag(&ik_core::arm::Sag::NONE),
    }
}

/// Largest record (bytes): header, the largest possible config, CRC.
pub const MAX_RECORD: usize = 256;

const HEADER: usize = 4 + 1 + 2;

/// Where the program record starts, from the start of the configuration's region (bytes): one
/// flash sector on, so that erasing one record's sector never touches the other's.
pub const PROGRAM_OFFSET: u32 = 0x1000;

/// A failure of the medium itself.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum StorageError {
    /// Reading or writing failed.
    Io,
    /// The record does not fit the medium.
    TooLarge,
}

impl fmt::Display for StorageError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io => f.write_str("storage read or write failed"),
            Self::TooLarge => f.write_str("record does not fit the storage"),
        }
    }
}

impl core::error::Error for StorageError {}

/// Somewhere to keep one record.
pub trait Storage {
    /// Reads the stored bytes into `buf` (up to its length), returning how many were read; what
    /// follows the record is ignored, so a medium may return a fixed-size block.
    ///
    /// # Errors
    /// [`StorageError`] when the medium cannot be read.
    fn load(&mut self, buf: &mut [u8]) -> Result<usize, StorageError>;

    /// Replaces the stored record with `record`.
    ///
    /// # Errors
    /// [`StorageError`] when the medium cannot be written.
    fn store(&mut self, record: &[u8]) -> Result<(), StorageError>;

    /// Reads the stored program record into `buf`, as [`Storage::load`] does the
    /// configuration's.
    ///
    /// # Errors
    /// [`StorageError`] when the medium cannot be read.
    fn load_program(&mut self, buf: &mut [u8]) -> Result<usize, StorageError>;

    /// Replaces the stored program record with `record`; the configuration record is untouched.
    ///
    /// # Errors
    /// [`StorageError`] when the medium cannot be written.
    fn store_program(&mut self, record: &[u8]) -> Result<(), StorageError>;
}

/// Why a stored record was not used.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum RecordError {
    /// Nothing stored (or not even a header's worth).
    Empty,
    /// The first bytes are not [`RECORD_MAGIC`] (erased or foreign data).
    BadMagic,
    /// A record of another layout version.
    Version {
        /// The version found.
        found: u8,
    },
    /// The length field runs past the data or the limit.
    Length,
    /// The CRC does not match (a torn or decayed write).
    Crc,
    /// The body does not decode as a configuration.
    Malformed,
    /// The configuration decodes but breaks a rule.
    Invalid(ConfigError),
    /// Reading the medium failed.
    Storage(StorageError),
}

impl fmt::Display for RecordError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::Empty => f.write_str("no stored configuration"),
            Self::BadMagic => f.write_str("no stored configuration (erased or foreign data)"),
            Self::Version { found } => write!(
                f,
                "stored configuration is layout version {found}, this firmware reads {RECORD_VERSION}"
            ),
            Self::Length => f.write_str("stored configuration has a bad length"),
            Self::Crc => f.write_str("stored configuration is corrupt (CRC mismatch)"),
            Self::Malformed => f.write_str("stored configuration does not decode"),
            Self::Invalid(e) => write!(f, "stored configuration is not usable: {e}"),
            Self::Storage(e) => write!(f, "{e}"),
        }
    }
}

impl core::error::Error for RecordError {}

/// Writes the record for `config` into `out`, returning its length.
///
/// # Errors
/// [`RecordError::Length`] when `out` is too small.
pub fn encode_record(config: &DeviceConfig, out: &mut [u8]) -> Result<usize, RecordError> {
    if out.len() < HEADER + 4 {
        return Err(RecordError::Length);
    }
    let body_space = out.len() - HEADER - 4;
    let len = postcard::to_slice(config, &mut out[HEADER..HEADER + body_space])
        .map_err(|_| RecordError::Length)?
        .len();
    out[..4].copy_from_slice(&RECORD_MAGIC);
    out[4] = RECORD_VERSION;
    out[5..7].copy_from_slice(&(len as u16).to_le_bytes());
    let end = HEADER + len;
    let crc = crc32(&out[..end]);
    out[end..end + 4].copy_from_slice(&crc.to_le_bytes());
    Ok(end + 4)
}

/// Reads and checks a record (trailing bytes after it are ignored).
///
/// # Errors
/// The [`RecordError`] that disqualifies it.
pub fn decode_record(bytes: &[u8]) -> Result<DeviceConfig, RecordError> {
    if bytes.len() < HEADER {
        return Err(RecordError::Empty);
    }
    if bytes[..4] != RECORD_MAGIC {
        return Err(RecordError::BadMagic);
    }
    let version = bytes[4];
    if !(1..=RECORD_VERSION).contains(&version) {
        return Err(RecordError::Version { found: version });
    }
    let len = usize::from(u16::from_le_bytes([bytes[5], bytes[6]]));
    let end = HEADER + len;
    if end + 4 > bytes.len() || end + 4 > MAX_RECORD {
        return Err(RecordError::Length);
    }
    let stored = u32::from_le_bytes([bytes[end], bytes[end + 1], bytes[end + 2], bytes[end + 3]]);
    if crc32(&bytes[..end]) != stored {
        return Err(RecordError::Crc);
    }
    let body = &bytes[HEADER..end];
    let (config, rest) = if version == 1 {
        postcard::take_from_bytes::<DeviceConfigV1>(body).map(|(c, rest)| (from_v1(c), rest))
    } else {
        postcard::take_from_bytes::<DeviceConfig>(body)
    }
    .map_err(|_| RecordError::Malformed)?;
    if !rest.is_empty() {
        return Err(RecordError::Malformed);
    }
    config.validate().map_err(RecordError::Invalid)?;
    Ok(config)
}

/// Loads and checks the record from `storage`.
///
/// # Errors
/// The [`RecordError`] that disqualifies it.
pub fn load_config(storage: &mut impl Storage) -> Result<DeviceConfig, RecordError> {
    let mut buf = [0u8; MAX_RECORD];
    let len = storage.load(&mut buf).map_err(RecordError::Storage)?;
    decode_record(&buf[..len.min(MAX_RECORD)])
}

/// Encodes and stores `config`.
///
/// # Errors
/// [`StorageError`] from the medium.
pub fn store_config(storage: &mut impl Storage, config: &DeviceConfig) -> Result<(), StorageError> {
    let mut buf = [0u8; MAX_RECORD];
    let len = encode_record(config, &mut buf).map_err(|_| StorageError::TooLarge)?;
    storage.store(&buf[..len])
}

/// Loads and checks the program record from `storage`.
///
/// # Errors
/// The [`StoredError`] that disqualifies it ([`StoredError::Empty`] when the medium fails).
pub fn load_program(storage: &mut impl Storage) -> Result<StoredProgram, StoredError> {
    let mut buf = [0u8; MAX_PROGRAM_RECORD];
    let len = storage
        .load_program(&mut buf)
        .map_err(|_| StoredError::Empty)?;
    StoredProgram::decode_record(&buf[..len.min(MAX_PROGRAM_RECORD)])
}

/// Encodes and stores `program`.
///
/// # Errors
/// [`StorageError`] from the medium.
pub fn store_program(
    storage: &mut impl Storage,
    program: &StoredProgram,
) -> Result<(), StorageError> {
    let mut buf = [0u8; MAX_PROGRAM_RECORD];
    let len = program
        .encode_record(&mut buf)
        .map_err(|_| StorageError::TooLarge)?;
    storage.store_program(&buf[..len])
}

/// The records kept in RAM: for tests, the simulator and the page's virtual arm.
#[derive(Clone, Debug)]
pub struct MemoryStorage {
    data: [u8; MAX_RECORD],
    len: usize,
    program: [u8; MAX_PROGRAM_RECORD],
    program_len: usize,
    /// When set, every [`Storage::store`] fails (to test the error path).
    pub fail_writes: bool,
    writes: u32,
}

impl Default for MemoryStorage {
    fn default() -> Self {
        Self::new()
    }
}

impl MemoryStorage {
    /// Empty.
    #[must_use]
    pub const fn new() -> Self {
        Self {
            data: [0; MAX_RECORD],
            len: 0,
            program: [0; MAX_PROGRAM_RECORD],
            program_len: 0,
            fail_writes: false,
            writes: 0,
        }
    }

    /// Holding `bytes` (cut to [`MAX_RECORD`]), as if written earlier.
    #[must_use]
    pub fn with_bytes(bytes: &[u8]) -> Self {
        let mut storage = Self::new();
        let len = bytes.len().min(MAX_RECORD);
        storage.data[..len].copy_from_slice(&bytes[..len]);
        storage.len = len;
        storage
    }

    /// The stored bytes.
    #[must_use]
    pub fn bytes(&self) -> &[u8] {
        &self.data[..self.len]
    }

    /// The stored program record's bytes.
    #[must_use]
    pub fn program_bytes(&self) -> &[u8] {
        &self.program[..self.program_len]
    }

    /// The same configuration record, and `bytes` as the program record (cut to
    /// [`MAX_PROGRAM_RECORD`]), as if written earlier.
    #[must_use]
    pub fn with_program_bytes(mut self, bytes: &[u8]) -> Self {
        let len = bytes.len().min(MAX_PROGRAM_RECORD);
        self.program[..len].copy_from_slice(&bytes[..len]);
        self.program_len = len;
        self
    }

    /// How many successful writes (of either record) there have been.
    #[must_use]
    pub const fn writes(&self) -> u32 {
        self.writes
    }
}

impl Storage for MemoryStorage {
    fn load(&mut self, buf: &mut [u8]) -> Result<usize, StorageError> {
        let len = self.len.min(buf.len());
        buf[..len].copy_from_slice(&self.data[..len]);
        Ok(len)
    }

    fn store(&mut self, record: &[u8]) -> Result<(), StorageError> {
        if self.fail_writes {
            return Err(StorageError::Io);
        }
        if record.len() > MAX_RECORD {
            return Err(StorageError::TooLarge);
        }
        self.data[..record.len()].copy_from_slice(record);
        self.len = record.len();
        self.writes += 1;
        Ok(())
    }

    fn load_program(&mut self, buf: &mut [u8]) -> Result<usize, StorageError> {
        let len = self.program_len.min(buf.len());
        buf[..len].copy_from_slice(&self.program[..len]);
        Ok(len)
    }

    fn store_program(&mut self, record: &[u8]) -> Result<(), StorageError> {
        if self.fail_writes {
            return Err(StorageError::Io);
        }
        if record.len() > MAX_PROGRAM_RECORD {
            return Err(StorageError::TooLarge);
        }
        self.program[..record.len()].copy_from_slice(record);
        self.program_len = record.len();
        self.writes += 1;
        Ok(())
    }
}

impl<S: Storage + ?Sized> Storage for &mut S {
    fn load(&mut self, buf: &mut [u8]) -> Result<usize, StorageError> {
        (**self).load(buf)
    }

    fn store(&mut self, record: &[u8]) -> Result<(), StorageError> {
        (**self).store(record)
    }

    fn load_program(&mut self, buf: &mut [u8]) -> Result<usize, StorageError> {
        (**self).load_program(buf)
    }

    fn store_program(&mut self, record: &[u8]) -> Result<(), StorageError> {
        (**self).store_program(record)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ik_core::proto::{ConfigItem, JointConfig};
    use proptest::prelude::*;

    fn worst() -> DeviceConfig {
        let mut c = DeviceConfig::paper();
        for j in &mut c.joints {
            *j = JointConfig {
                min_cdeg: i16::MIN,
                max_cdeg: i16::MIN,
                home_cdeg: i16::MIN,
                park_cdeg: i16::MIN,
                pulse_at_zero_us: i16::MIN,
                us_per_deg_milli: u16::MAX,
                reversed: true,
                min_us: u16::MAX,
                max_us: u16::MAX,
                max_speed_dps: u16::MAX,
            };
        }
        c.geometry.l1 = u16::MAX;
        c.sag = ik_core::proto::SagConfig {
            compliance_cdeg_per_nm: [i16::MIN; 3],
            masses_g: [u16::MAX; 6],
        };
        c
    }

    /// A record as layout version 1 wrote it (the firmware before sag): the same header, the
    /// configuration's fields before the sag.
    fn v1_record(c: &DeviceConfig) -> std::vec::Vec<u8> {
        let mut body = [0u8; MAX_RECORD];
        let body = postcard::to_slice(&(c.joints, c.geometry, c.watchdog), &mut body).unwrap();
        let mut out = std::vec::Vec::from(*b"RLCF\x01");
        out.extend_from_slice(&(body.len() as u16).to_le_bytes());
        out.extend_from_slice(body);
        let crc = crc32(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        out
    }

    #[test]
    fn a_version_1_record_loads_as_a_rigid_arm() {
        let mut c = DeviceConfig::paper();
        c.joints[0].pulse_at_zero_us = 1483;
        c.joints[0].min_cdeg = -8800;
        c.geometry.l1 = 1250;
        let mut s = MemoryStorage::with_bytes(&v1_record(&c));
        let loaded = load_config(&mut s).unwrap();
        assert_eq!(loaded.joints, c.joints);
        assert_eq!(loaded.geometry, c.geometry);
        assert!(loaded.to_arm().sag.is_none());
        // Stored again, it is version 2 and reads back the same.
        store_config(&mut s, &loaded).unwrap();
        assert_eq!(s.bytes()[4], RECORD_VERSION);
        assert_eq!(load_config(&mut s), Ok(loaded));
    }

    #[test]
    fn a_stored_sag_survives_a_power_cycle() {
        let mut c = DeviceConfig::paper();
        c = c
            .with_item(&ConfigItem::Sag(ik_core::proto::SagConfig {
                compliance_cdeg_per_nm: [350, 500, -120],
                masses_g: [40, 30, 60, 55, 55, 150],
            }))
            .unwrap();
        let mut s = MemoryStorage::new();
        store_config(&mut s, &c).unwrap();
        let back = load_config(&mut s).unwrap();
        assert_eq!(back, c);
        assert_eq!(back.to_arm().sag.compliance_deg_per_nm, [3.5, 5.0, -1.2]);
    }

    #[test]
    fn round_trip() {
        let c = DeviceConfig::paper();
        let mut s = MemoryStorage::new();
        store_config(&mut s, &c).unwrap();
        assert_eq!(&s.bytes()[..5], b"RLCF\x02");
        assert_eq!(load_config(&mut s), Ok(c));
        assert_eq!(s.writes(), 1);
    }

    #[test]
    fn the_largest_config_fits() {
        let mut buf = [0u8; MAX_RECORD];
        let n = encode_record(&worst(), &mut buf).unwrap();
        assert!(n <= MAX_RECORD, "{n}");
        // It encodes, but the rules reject it.
        assert!(matches!(
            decode_record(&buf[..n]),
            Err(RecordError::Invalid(_))
        ));
    }

    #[test]
    fn every_kind_of_bad_record() {
        let mut buf = [0u8; MAX_RECORD];
        let n = encode_record(&DeviceConfig::paper(), &mut buf).unwrap();
        let good = &buf[..n];
        assert_eq!(decode_record(&[]), Err(RecordError::Empty));
        assert_eq!(decode_record(&[0xFF; 64]), Err(RecordError::BadMagic));
        let mut v = good.to_vec();
        v[4] = 9;
        assert_eq!(decode_record(&v), Err(RecordError::Version { found: 9 }));
        v[4] = 0;
        assert_eq!(decode_record(&v), Err(RecordError::Version { found: 0 }));
        assert_eq!(decode_record(&good[..n - 1]), Err(RecordError::Length));
        let mut v = good.to_vec();
        v[10] ^= 0x40;
        assert_eq!(decode_record(&v), Err(RecordError::Crc));
        // A valid CRC over a config that breaks a rule.
        let bad = DeviceConfig::paper()
            .with_item(&ConfigItem::Geometry(DeviceConfig::paper().geometry))
            .unwrap();
        let mut bad = bad;
        bad.joints[0].min_cdeg = 10_000;
        let n = encode_record(&bad, &mut buf).unwrap();
        assert!(matches!(
            decode_record(&buf[..n]),
            Err(RecordError::Invalid(_))
        ));
        // Trailing bytes after a record (a fixed-size flash read) are fine.
        let n = encode_record(&DeviceConfig::paper(), &mut buf).unwrap();
        let mut v = buf[..n].to_vec();
        v.extend_from_slice(&[0xFF; 40]);
        assert!(decode_record(&v).is_ok());
    }

    #[test]
    fn failing_medium() {
        let mut s = MemoryStorage::new();
        s.fail_writes = true;
        assert_eq!(
            store_config(&mut s, &DeviceConfig::paper()),
            Err(StorageError::Io)
        );
        assert_eq!(load_config(&mut s), Err(RecordError::Empty));
        assert!(!RecordError::Crc.to_string().is_empty());
    }

    use std::string::ToString;

    #[test]
    fn the_program_record_lives_beside_the_configuration() {
        use ik_core::program::stored::{ProgramName, StoredLimits, StoredWaypoint};
        let mut program =
            StoredProgram::new(ProgramName::new("p").unwrap(), StoredLimits::default());
        program.push(StoredWaypoint::default()).unwrap();
        let mut s = MemoryStorage::new();
        assert_eq!(load_program(&mut s), Err(StoredError::Empty));
        store_config(&mut s, &DeviceConfig::paper()).unwrap();
        store_program(&mut s, &program).unwrap();
        assert_eq!(&s.program_bytes()[..5], b"RLPG\x01");
        assert_eq!(load_program(&mut s), Ok(program));
        assert_eq!(load_config(&mut s), Ok(DeviceConfig::paper()));
        assert_eq!(s.writes(), 2);
        // A torn program record costs only the program.
        let mut torn = s.program_bytes().to_vec();
        torn.truncate(torn.len() - 3);
        let mut s = s.with_program_bytes(&torn);
        assert_eq!(load_program(&mut s), Err(StoredError::Length));
        assert_eq!(load_config(&mut s), Ok(DeviceConfig::paper()));
        s.fail_writes = true;
        assert_eq!(store_program(&mut s, &program), Err(StorageError::Io));
    }

    proptest! {
        #[test]
        fn damaged_records_never_load_wrong(
            flips in proptest::collection::vec((0usize..200, 0u8..8), 1..4),
            cut in 0usize..300,
        ) {
            let mut buf = [0u8; MAX_RECORD];
            let n = encode_record(&DeviceConfig::paper(), &mut buf).unwrap();
            let mut v = buf[..n].to_vec();
            for (at, bit) in flips {
                let i = at % n;
                v[i] ^= 1 << bit;
            }
            v.truncate(cut.min(v.len()));
            // Either refused, or (if the damage missed the record) the same config.
            if let Ok(c) = decode_record(&v) {
                prop_assert_eq!(c, DeviceConfig::paper());
            }
        }
    }
}
