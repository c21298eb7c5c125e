//! The wire protocol between the page (or any host) and the arm's firmware: one schema, used by
//! both ends. `no_std`, no allocation.
//!
//! # Binary frames
//!
//! ```text
//!   ┌────┬──────────────────────────────────────────────────────────────┬────┐
//!   │ 00 │ COBS-encoded body (no zero bytes)                            │ 00 │
//!   └────┴──────────────────────────────────────────────────────────────┴────┘
//!          body, before COBS:
//!          ┌─────────┬────────────────────────────────┬──────────────────────┐
//!          │ version │ postcard message               │ CRC-32, little-endian│
//!          │  1 B    │ 1 … MAX_MESSAGE B              │ 4 B                  │
//!          └─────────┴────────────────────────────────┴──────────────────────┘
//!          CRC-32/ISO-HDLC (zlib's) over version + message.
//! ```
//!
//! Messages are [`HostMessage`] (host → device) and [`DeviceMessage`] (device → host), encoded by
//! [postcard](https://postcard.jamesmunns.com/wire-format): enum variants as a varint index,
//! integers as varints (signed ones zigzagged), `Option` as a 0/1 byte, arrays without a length.
//! All quantities are integers in fixed units ([`message`] has the table), so no NaN can cross
//! the link. A `SetJoints` frame is 25–33 bytes on the wire (see the crate tests).
//!
//! [`VERSION`] opens every body. A receiver drops frames of another version with
//! [`DecodeError::Version`]; the firmware answers one with its own hello, so a host can tell it
//! is talking to older or newer firmware.
//!
//! # Text commands on the same port
//!
//! [`Decoder`] separates the two: text is printable ASCII ending in `\n` or `\r`; a zero byte
//! starts binary frames, each zero ending one and beginning the next, until a typed line or
//! [`FRAME_SILENCE_MS`] of silence returns to text (details in [`frame`]). The commands are in
//! [`text`].
//!
//! ```
//! use ik_core::proto::{self, Decoder, HostMessage, Received};
//!
//! let mut wire = [0u8; proto::MAX_FRAME];
//! let n = proto::encode(&HostMessage::Heartbeat { seq: 7 }, &mut wire).unwrap();
//!
//! let mut decoder = Decoder::<HostMessage>::new();
//! let mut got = None;
//! // Bytes may arrive in any chunks; text and frames may interleave.
//! decoder.feed(b"M114\n", |r| assert_eq!(r, Received::Line("M114")));
//! decoder.feed(&wire[..n], |r| got = Some(r.clone_message()));
//! assert_eq!(got, Some(Some(HostMessage::Heartbeat { seq: 7 })));
//! ```

pub mod config;
pub mod frame;
pub mod message;
pub mod text;

#[cfg(test)]
mod campaign;
#[cfg(test)]
mod tests;

pub use config::{ConfigError, DeviceConfig};
pub use frame::{
    DecodeError, Decoder, EncodeError, FRAME_SILENCE_MS, MAX_BODY, MAX_ENCODED, MAX_FRAME,
    MAX_LINE, MAX_MESSAGE, MAX_REPLY_LINE, Received, crc32, decode, decode_body, encode,
};
pub use message::{
    Build, Chip, ConfigItem, DeviceInfo, DeviceMessage, Flags, Geometry, HostMessage, JointConfig,
    Pitch, Reason, SagConfig, Seq, State, Status, WatchdogAction, WatchdogConfig, WireJoints,
};
pub use text::{Command, TextError};

/// The protocol version, the first byte of every frame body. Bump it on any change to the
/// messages' layout or meaning. 2: the hello carries the firmware's [`Build`]. 3: set-config and
/// factory reset apply without storing; [`HostMessage::StoreConfig`] stores,
/// [`HostMessage::LoadConfig`] reverts to what is stored, [`Flags::UNSTORED`] says which holds.
/// Still 3 with the stored program's messages (`BeginProgram` … `GetProgram`,
/// [`DeviceMessage::Program`], the program [`Reason`]s and [`Flags::PROGRAM`]): they are
/// appended at the ends of their enums, so every earlier message keeps its bytes (pinned in the
/// tests) and a page of protocol 3 keeps working; firmware older than them drops a program frame
/// as malformed (an rx error, no nack), which a host tells by `GetProgram` going unanswered.
/// Still 3 with [`ConfigItem::Sag`], appended the same way: older firmware drops a
/// `SetConfig` of it as malformed and never reports one, so its arm reads as rigid.
pub const VERSION: u8 = 3;

impl<M: Clone> Received<'_, M> {
    /// The message, if this is one.
    #[must_use]
    pub fn clone_message(&self) -> Option<M> {
        match self {
            Received::Message(m) => Some(m.clone()),
            _ => None,
        }
    }
}
