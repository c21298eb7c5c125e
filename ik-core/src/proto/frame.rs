//! Framing: version byte, postcard body and CRC-32, COBS-encoded between `0x00` delimiters; and
//! the receiver that splits a byte stream into binary frames and text lines.
//!
//! ```text
//!  on the wire:  00 │ COBS( body ) │ 00
//!  body:         version (1 B) │ postcard message (1–MAX_MESSAGE B) │ CRC-32 (4 B, little-endian)
//! ```
//!
//! The CRC is CRC-32/ISO-HDLC (the zlib / Ethernet CRC: polynomial 0x04C11DB7, reflected, init and
//! final XOR 0xFFFFFFFF; check value 0xCBF43926 for `"123456789"`) over the version byte and the
//! message. COBS (consistent overhead byte stuffing) removes every zero from the body at a cost of
//! one byte per 254, so a zero only ever means "frame boundary" and a receiver that joins
//! mid-stream resynchronises at the next one.
//!
//! # Binary and text on one port
//!
//! A [`Decoder`] starts in text mode. There, printable ASCII (and tab) accumulates into a line that
//! `\n` or `\r` ends (so `\r\n`, `\n` and a bare `\r` from a terminal all work; empty lines are
//! skipped). A `0x00` switches to binary mode and drops any partial line.
//!
//! In binary mode **every `0x00` ends one frame and begins the next**: bytes accumulate until a
//! zero, which hands them over as a frame (an empty one, `00 00`, is skipped) and starts the next
//! one. So a frame that lost its closing zero costs only itself: the next frame's opening zero
//! closes the damaged one, and its closing zero closes it in turn. That is why every frame is sent
//! with a zero before *and* after it: the first zero tells a receiver in text mode that binary
//! follows.
//!
//! Binary mode ends in two ways, so that a stray zero (Ctrl-@ in a terminal, noise at power-up, a
//! baud mismatch) never leaves a person typing unanswered:
//!
//! - **A typed line.** A `\n` or `\r` after nothing but printable text since the last zero (and
//!   at least one printable byte) is a text line, handed over as one; the decoder is back in text
//!   mode. A real frame can never look like this: COBS puts the body's first byte, the protocol
//!   [`VERSION`] (below `0x20`, checked at compile time), second on the wire, so the bytes before
//!   any line end in a real frame are never all printable.
//! - **Silence.** The decoder has no clock; its owner calls [`Decoder::expire`] when no byte has
//!   arrived for [`FRAME_SILENCE_MS`] (far longer than a frame takes on the slowest line, 9 ms at
//!   115200 baud, and than a host's gaps between the chunks of one frame). An
//!   unfinished frame is dropped ([`DecodeError::FrameTimeout`]) and text mode resumes.
//!
//! A person typing into a serial monitor never sends a zero byte on purpose, and COBS frames never
//! contain one.

use core::fmt;
use core::marker::PhantomData;

use serde::Serialize;
use serde::de::DeserializeOwned;

use super::VERSION;

// A frame's second byte on the wire is the version (see "Binary and text on one port"); a
// printable version would let a frame pass for a typed line.
const _: () = assert!(
    VERSION < 0x20,
    "the protocol version must not be printable ASCII"
);

/// Largest postcard-encoded message (bytes). Every message of this schema fits with room to
/// spare; a test checks the largest.
pub const MAX_MESSAGE: usize = 96;

/// Largest frame body: version, message, CRC.
pub const MAX_BODY: usize = 1 + MAX_MESSAGE + 4;

/// Largest COBS-encoded body (one overhead byte per 254 and one more).
pub const MAX_ENCODED: usize = MAX_BODY + MAX_BODY / 254 + 1;

/// Largest frame on the wire, both delimiters included: what [`encode`] may need.
pub const MAX_FRAME: usize = MAX_ENCODED + 2;

/// Longest text line a device takes (bytes, without the line ending): a [`Decoder`]'s default
/// line capacity.
pub const MAX_LINE: usize = 96;

/// Longest text line a device sends (bytes, without the line ending): its replies explain, so
/// they may be longer than the commands. A host reads them with a
/// `Decoder<DeviceMessage, MAX_REPLY_LINE>`.
pub const MAX_REPLY_LINE: usize = 200;

/// How long a line must stay silent before its owner calls [`Decoder::expire`] (ms): far longer
/// than a whole frame takes at 115200 baud (9 ms) and than the gaps a host leaves between the
/// chunks of one frame, short enough that a person typing after a stray zero is answered again
/// within a second.
pub const FRAME_SILENCE_MS: u32 = 250;

const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

/// CRC-32/ISO-HDLC of `bytes` (the zlib and Ethernet CRC; Python's `zlib.crc32`).
#[must_use]
pub fn crc32(bytes: &[u8]) -> u32 {
    CRC.checksum(bytes)
}

/// Why a message could not be encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum EncodeError {
    /// The caller's buffer is shorter than the frame.
    BufferTooSmall,
    /// The message serialises to more than [`MAX_MESSAGE`] bytes (or serde refused it).
    MessageTooLarge,
}

impl fmt::Display for EncodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::BufferTooSmall => f.write_str("output buffer is too small for the frame"),
            Self::MessageTooLarge => {
                write!(f, "message does not fit in {MAX_MESSAGE} bytes")
            }
        }
    }
}

impl core::error::Error for EncodeError {}

/// Why received bytes were dropped. Nothing is ever acted on when one of these is reported.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum DecodeError {
    /// A frame ran past [`MAX_ENCODED`] bytes before its closing zero.
    FrameTooLong,
    /// The COBS encoding is broken (a block runs past the end of the frame).
    Cobs,
    /// The frame is too short to hold a version, a message and a CRC.
    TooShort,
    /// The CRC does not match: the frame was corrupted.
    Crc,
    /// The frame is intact but of another protocol version.
    Version {
        /// The version byte found.
        found: u8,
    },
    /// The body is not a valid message (unknown variant, bad value, truncated).
    Malformed,
    /// The message ended before the body did.
    TrailingBytes,
    /// A text line ran past the decoder's line capacity ([`MAX_LINE`] bytes on a device).
    LineTooLong,
    /// A text line held a byte that is not printable ASCII.
    LineNotText,
    /// A frame was still unfinished when the line fell silent ([`Decoder::expire`]); its bytes
    /// were dropped.
    FrameTimeout,
}

impl DecodeError {
    /// Whether the error came from a text line rather than a binary frame.
    #[must_use]
    pub const fn is_text(self) -> bool {
        matches!(self, Self::LineTooLong | Self::LineNotText)
    }
}

impl fmt::Display for DecodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::FrameTooLong => write!(f, "frame longer than {MAX_ENCODED} bytes"),
            Self::Cobs => f.write_str("frame has broken COBS encoding"),
            Self::TooShort => f.write_str("frame too short"),
            Self::Crc => f.write_str("frame CRC mismatch"),
            Self::Version { found } => {
                write!(
                    f,
                    "frame is protocol version {found}, this end speaks {VERSION}"
                )
            }
            Self::Malformed => f.write_str("frame body is not a valid message"),
            Self::TrailingBytes => f.write_str("frame body has bytes after the message"),
            Self::LineTooLong => write!(f, "line longer than {MAX_LINE} characters"),
            Self::LineNotText => f.write_str("line contains bytes that are not printable ASCII"),
            Self::FrameTimeout => f.write_str(
                "bytes after a 0x00 byte were dropped as an unfinished binary frame; type the command again",
            ),
        }
    }
}

impl core::error::Error for DecodeError {}

/// COBS-encodes `data` into `out` (the `cobs` crate), returning the encoded length.
fn cobs_encode(data: &[u8], out: &mut [u8]) -> Result<usize, EncodeError> {
    cobs::try_encode(data, out).map_err(|_| EncodeError::BufferTooSmall)
}

/// COBS-decodes `buf[..len]` in place (the `cobs` crate; the output is never longer than the
/// input), returning the decoded length. `buf[..len]` holds no zero: the decoder split on them.
fn cobs_decode_in_place(buf: &mut [u8], len: usize) -> Result<usize, DecodeError> {
    cobs::decode_in_place(&mut buf[..len]).map_err(|_| DecodeError::Cobs)
}

/// Encodes `message` as one frame (both zeros included) into `out`, returning its length.
///
/// # Errors
/// [`EncodeError`] when `out` is too short (at most [`MAX_FRAME`] is ever needed) or the message
/// is too large.
pub fn encode<M: Serialize>(message: &M, out: &mut [u8]) -> Result<usize, EncodeError> {
    let mut body = [0u8; MAX_BODY];
    body[0] = VERSION;
    let len = postcard::to_slice(message, &mut body[1..1 + MAX_MESSAGE])
        .map_err(|_| EncodeError::MessageTooLarge)?
        .len();
    let crc = crc32(&body[..1 + len]);
    body[1 + len..1 + len + 4].copy_from_slice(&crc.to_le_bytes());
    let body = &body[..1 + len + 4];
    if out.len() < 2 {
        return Err(EncodeError::BufferTooSmall);
    }
    out[0] = 0;
    let n = cobs_encode(body, &mut out[1..])?;
    let end = 1 + n;
    if end >= out.len() {
        return Err(EncodeError::BufferTooSmall);
    }
    out[end] = 0;
    Ok(end + 1)
}

/// Checks and decodes one frame body (COBS already removed): version, CRC, message.
///
/// # Errors
/// [`DecodeError::TooShort`], [`DecodeError::Crc`], [`DecodeError::Version`],
/// [`DecodeError::Malformed`] or [`DecodeError::TrailingBytes`].
pub fn decode_body<M: DeserializeOwned>(body: &[u8]) -> Result<M, DecodeError> {
    // Version, at least one message byte (every variant index takes one), CRC.
    if body.len() < 1 + 1 + 4 {
        return Err(DecodeError::TooShort);
    }
    let (checked, crc) = body.split_at(body.len() - 4);
    let expected = u32::from_le_bytes([crc[0], crc[1], crc[2], crc[3]]);
    if crc32(checked) != expected {
        return Err(DecodeError::Crc);
    }
    if checked[0] != VERSION {
        return Err(DecodeError::Version { found: checked[0] });
    }
    let (message, rest) =
        postcard::take_from_bytes::<M>(&checked[1..]).map_err(|_| DecodeError::Malformed)?;
    if !rest.is_empty() {
        return Err(DecodeError::TrailingBytes);
    }
    Ok(message)
}

/// Decodes one complete frame as it came off the wire, delimiters optional.
///
/// # Errors
/// Any binary [`DecodeError`]; [`DecodeError::TooShort`] when `frame` holds no frame at all.
pub fn decode<M: DeserializeOwned>(frame: &[u8]) -> Result<M, DecodeError> {
    let mut decoder = Decoder::<M>::new();
    let mut result = Err(DecodeError::TooShort);
    // A leading zero switches to binary; without one, start there anyway.
    decoder.mode = Mode::Frame;
    for &b in frame.iter().chain(core::iter::once(&0)) {
        match decoder.push(b) {
            Some(Received::Message(m)) => return Ok(m),
            Some(Received::Error(e)) => result = Err(e),
            Some(Received::Line(_)) | None => {}
        }
    }
    result
}

/// What a [`Decoder`] found in the stream.
#[derive(Debug, PartialEq)]
pub enum Received<'a, M> {
    /// A frame that passed every check.
    Message(M),
    /// A text line (printable ASCII, no line ending, not empty).
    Line(&'a str),
    /// Bytes that were dropped, and why.
    Error(DecodeError),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    Text,
    Frame,
}

/// Incremental receiver for a byte stream mixing frames and text lines; takes bytes in any
/// chunking and never allocates.
///
/// `M` is the message type expected: [`super::HostMessage`] on the device,
/// [`super::DeviceMessage`] on the host. `LINE` is the longest text line taken ([`MAX_LINE`] for
/// commands; a host reading a device's replies uses [`MAX_REPLY_LINE`]).
#[derive(Clone, Debug)]
pub struct Decoder<M, const LINE: usize = MAX_LINE> {
    frame: [u8; MAX_ENCODED],
    frame_len: usize,
    frame_overflow: bool,
    /// Every byte of the frame so far is printable text (or a line end before the first
    /// printable one): a line end now would make it a typed line. Its printable bytes are kept
    /// in `line` meanwhile.
    frame_text: bool,
    /// The frame holds at least one printable byte.
    frame_printable: bool,
    line: [u8; LINE],
    line_len: usize,
    line_overflow: bool,
    line_not_text: bool,
    mode: Mode,
    _message: PhantomData<fn() -> M>,
}

impl<M, const LINE: usize> Default for Decoder<M, LINE> {
    fn default() -> Self {
        Self::new()
    }
}

impl<M, const LINE: usize> Decoder<M, LINE> {
    /// An empty decoder in text mode.
    #[must_use]
    pub const fn new() -> Self {
        Self {
            frame: [0; MAX_ENCODED],
            frame_len: 0,
            frame_overflow: false,
            frame_text: true,
            frame_printable: false,
            line: [0; LINE],
            line_len: 0,
            line_overflow: false,
            line_not_text: false,
            mode: Mode::Text,
            _message: PhantomData,
        }
    }

    /// Forgets any partial frame or line and returns to text mode.
    pub fn reset(&mut self) {
        self.reset_frame();
        self.reset_line();
        self.mode = Mode::Text;
    }

    fn reset_frame(&mut self) {
        self.frame_len = 0;
        self.frame_overflow = false;
        self.frame_text = true;
        self.frame_printable = false;
    }

    fn reset_line(&mut self) {
        self.line_len = 0;
        self.line_overflow = false;
        self.line_not_text = false;
    }

    /// Whether a partial frame or line is waiting for more bytes.
    #[must_use]
    pub fn is_mid_message(&self) -> bool {
        self.frame_len > 0 || self.frame_overflow || self.line_len > 0 || self.line_overflow
    }

    /// Whether the decoder is in binary mode (after a zero byte), where only
    /// [`expire`](Self::expire) or a typed line brings it back to text.
    #[must_use]
    pub fn is_binary(&self) -> bool {
        self.mode == Mode::Frame
    }

    /// Tells the decoder the line has been silent long enough that no frame can still be on its
    /// way (the owner keeps the clock): an unfinished frame is dropped and reported as
    /// [`DecodeError::FrameTimeout`], and text mode resumes. A partial text line is kept (a person
    /// may type slowly). Returns `None` when nothing was dropped.
    pub fn expire(&mut self) -> Option<DecodeError> {
        if self.mode != Mode::Frame {
            return None;
        }
        let dropped = self.frame_len > 0 || self.frame_overflow;
        self.reset_frame();
        self.reset_line();
        self.mode = Mode::Text;
        dropped.then_some(DecodeError::FrameTimeout)
    }
}

/// Printable ASCII or tab: what a text line may hold.
const fn is_text_byte(b: u8) -> bool {
    b == b'\t' || (b >= 0x20 && b < 0x7F)
}

impl<M: DeserializeOwned, const LINE: usize> Decoder<M, LINE> {
    /// Takes one byte; returns what it completed, if anything.
    pub fn push(&mut self, byte: u8) -> Option<Received<'_, M>> {
        match self.mode {
            Mode::Text => self.push_text(byte),
            Mode::Frame => self.push_frame(byte),
        }
    }

    /// Takes a chunk of bytes, calling `on` for everything completed, in order.
    pub fn feed(&mut self, bytes: &[u8], mut on: impl FnMut(Received<'_, M>)) {
        for &b in bytes {
            if let Some(r) = self.push(b) {
                on(r);
            }
        }
    }

    fn push_text(&mut self, byte: u8) -> Option<Received<'_, M>> {
        match byte {
            0 => {
                // A frame starts; a partial line before it was noise.
                self.reset_line();
                self.reset_frame();
                self.mode = Mode::Frame;
                None
            }
            b'\n' | b'\r' => {
                let (len, overflow, not_text) =
                    (self.line_len, self.line_overflow, self.line_not_text);
                self.reset_line();
                if overflow {
                    Some(Received::Error(DecodeError::LineTooLong))
                } else if not_text {
                    Some(Received::Error(DecodeError::LineNotText))
                } else if len == 0 {
                    None
                } else {
                    // Every byte was checked printable ASCII on the way in.
                    core::str::from_utf8(&self.line[..len])
                        .ok()
                        .map(Received::Line)
                }
            }
            b => {
                if !is_text_byte(b) {
                    self.line_not_text = true;
                }
                if self.line_len < LINE {
                    self.line[self.line_len] = b;
                    self.line_len += 1;
                } else {
                    self.line_overflow = true;
                }
                None
            }
        }
    }

    fn push_frame(&mut self, byte: u8) -> Option<Received<'_, M>> {
        match byte {
            0 => self.end_frame(),
            b'\n' | b'\r' if self.frame_text && self.frame_printable => self.frame_as_line(),
            b => {
                if self.frame_text {
                    if is_text_byte(b) {
                        // Kept as a line too, in case a line end makes it one.
                        self.frame_printable = true;
                        self.push_line_byte(b);
                    } else if !matches!(b, b'\n' | b'\r') {
                        // A line end before any printable byte is an empty line typed after
                        // the zero; anything else is binary.
                        self.frame_text = false;
                        self.reset_line();
                    }
                }
                if self.frame_len < MAX_ENCODED {
                    self.frame[self.frame_len] = b;
                    self.frame_len += 1;
                } else {
                    self.frame_overflow = true;
                }
                None
            }
        }
    }

    fn push_line_byte(&mut self, b: u8) {
        if self.line_len < LINE {
            self.line[self.line_len] = b;
            self.line_len += 1;
        } else {
            self.line_overflow = true;
        }
    }

    /// A zero: the frame so far is complete, and the next one begins (binary mode stays).
    fn end_frame(&mut self) -> Option<Received<'_, M>> {
        let (len, overflow) = (self.frame_len, self.frame_overflow);
        self.reset_frame();
        self.reset_line();
        if len == 0 && !overflow {
            // `00 00`: the closing zero of one frame and the opening zero of the next.
            return None;
        }
        if overflow {
            return Some(Received::Error(DecodeError::FrameTooLong));
        }
        let result = cobs_decode_in_place(&mut self.frame, len)
            .and_then(|n| decode_body::<M>(&self.frame[..n]));
        Some(match result {
            Ok(m) => Received::Message(m),
            Err(e) => Received::Error(e),
        })
    }

    /// A line end after only text since the last zero: a person typing after a stray zero, or
    /// a device's reply after one of its frames.
    fn frame_as_line(&mut self) -> Option<Received<'_, M>> {
        let (len, overflow) = (self.line_len, self.line_overflow);
        self.reset_frame();
        self.reset_line();
        self.mode = Mode::Text;
        if overflow {
            return Some(Received::Error(DecodeError::LineTooLong));
        }
        // Every byte was checked printable ASCII on the way in.
        core::str::from_utf8(&self.line[..len])
            .ok()
            .map(Received::Line)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn roundtrip_cobs(data: &[u8]) {
        let mut enc = [0u8; 1024];
        let n = cobs_encode(data, &mut enc).unwrap();
        assert!(enc[..n].iter().all(|&b| b != 0), "zero in COBS output");
        assert!(n <= data.len() + data.len() / 254 + 1);
        let d = cobs_decode_in_place(&mut enc, n).unwrap();
        assert_eq!(&enc[..d], data);
    }

    #[test]
    fn cobs_known_vectors() {
        // From the COBS paper / Wikipedia's examples.
        let mut out = [0u8; 16];
        let n = cobs_encode(&[0x00], &mut out).unwrap();
        assert_eq!(&out[..n], &[0x01, 0x01]);
        let n = cobs_encode(&[0x00, 0x00], &mut out).unwrap();
        assert_eq!(&out[..n], &[0x01, 0x01, 0x01]);
        let n = cobs_encode(&[0x11, 0x22, 0x00, 0x33], &mut out).unwrap();
        assert_eq!(&out[..n], &[0x03, 0x11, 0x22, 0x02, 0x33]);
        let n = cobs_encode(&[0x11, 0x00, 0x00, 0x00], &mut out).unwrap();
        assert_eq!(&out[..n], &[0x02, 0x11, 0x01, 0x01, 0x01]);
    }

    #[test]
    fn cobs_roundtrips_long_runs() {
        let mut data = [0u8; 600];
        for (i, b) in data.iter_mut().enumerate() {
            *b = (i % 255) as u8 + 1;
        }
        // Not 0: the crate encodes an empty input as nothing (standard COBS writes one 0x01), and
        // a frame body is never empty (version, message, CRC: at least 6 bytes).
        for len in [1, 253, 254, 255, 256, 508, 509, 600] {
            roundtrip_cobs(&data[..len]);
        }
        data[300] = 0;
        roundtrip_cobs(&data);
        roundtrip_cobs(&[0; 300]);
    }

    #[test]
    fn cobs_rejects_overrun() {
        let mut buf = [0x05, 0x11, 0x22];
        assert_eq!(cobs_decode_in_place(&mut buf, 3), Err(DecodeError::Cobs));
    }

    #[test]
    fn crc_check_value() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    }
}

/// COBS for the crate's tests, which build frames by hand.
#[cfg(test)]
pub(crate) mod tests_support {
    /// COBS-encodes `data` into `out`; returns the length.
    pub(crate) fn cobs(data: &[u8], out: &mut [u8]) -> usize {
        super::cobs_encode(data, out).unwrap()
    }
}
