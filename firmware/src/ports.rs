//! One controller, several serial ports: which port holds the session.
//!
//! The ESP32-C3 image listens on its built-in USB-Serial-JTAG and on UART0 (GPIO20 RX, GPIO21 TX,
//! the USB-UART bridge of boards like the DevKitM-1) at once, so one download suits every board.
//! The first port to send a *valid* unit — a frame that passes its CRC and decodes, or a text line
//! that parses as a command — holds the session: its bytes go to the [`Controller`], the replies
//! go back to it. Noise never takes the session (a floating UART0 RX pin picks up plenty): until
//! a port has sent something valid, its bytes only feed a probe decoder of its own.
//!
//! Another port can take over once the holder has sent nothing valid for [`HANDOVER_MS`] (a user
//! who moves the cable from one port to the other; a held port that only picks up noise), again
//! only with a valid unit; the unit that takes the session is handed to the controller whole, so
//! the first command is answered. (A noise line that reads exactly `?` is a valid command: it
//! would take a free session and get the help text, and lose it after [`HANDOVER_MS`].) Before any
//! port holds the session (the boot hello), replies go to every port that takes them.
//!
//! [`Controller`]: crate::Controller

use ik_core::proto::{
    self, Decoder, FRAME_SILENCE_MS, HostMessage, MAX_ENCODED, MAX_LINE, Received,
};

/// How long (ms) the holding port must be silent before another port may take the session.
pub const HANDOVER_MS: u32 = 3_000;

/// The longest unit a probe keeps to hand over: a whole frame with its delimiters, or a line
/// with its ending.
const UNIT: usize = if MAX_ENCODED > MAX_LINE {
    MAX_ENCODED
} else {
    MAX_LINE
} + 2;

/// A port that does not hold the session: its own decoder, and the raw bytes of the unit it is
/// in the middle of.
struct Probe {
    decoder: Decoder<HostMessage>,
    unit: [u8; UNIT],
    len: usize,
    overflow: bool,
    /// When the port last sent a byte (ms), for the decoder's silence deadline.
    rx_ms: u32,
}

impl Probe {
    const fn new() -> Self {
        Self {
            decoder: Decoder::new(),
            unit: [0; UNIT],
            len: 0,
            overflow: false,
            rx_ms: 0,
        }
    }

    /// Bytes arrive at `now_ms`: after [`FRAME_SILENCE_MS`] of silence an unfinished frame is
    /// dropped, as the controller's decoder does, so a zero picked up as noise does not keep the
    /// probe from reading a typed line.
    fn arrive(&mut self, now_ms: u32) {
        if now_ms.wrapping_sub(self.rx_ms) >= FRAME_SILENCE_MS && self.decoder.is_binary() {
            let _ = self.decoder.expire();
            self.clear_unit();
        }
        self.rx_ms = now_ms;
    }

    fn reset(&mut self) {
        self.decoder.reset();
        self.clear_unit();
    }

    fn clear_unit(&mut self) {
        self.len = 0;
        self.overflow = false;
    }

    /// Takes one byte; returns whether it completed a valid unit (held in `unit[..len]`).
    fn push(&mut self, byte: u8) -> bool {
        if self.len < UNIT {
            self.unit[self.len] = byte;
            self.len += 1;
        } else {
            // Longer than any valid unit: whatever it completes, the decoder refuses it.
            self.overflow = true;
        }
        let Some(received) = self.decoder.push(byte) else {
            return false;
        };
        let valid = match received {
            Received::Message(_) => true,
            Received::Line(line) => matches!(proto::text::parse(line), Ok(Some(_))),
            Received::Error(_) => false,
        };
        let valid = valid && !self.overflow;
        if !valid {
            self.clear_unit();
            if byte == 0 {
                // The zero that ended this unit also begins the next (a frame's leading
                // delimiter): the controller's decoder must see it too.
                self.unit[0] = 0;
                self.len = 1;
            }
        }
        valid
    }
}

/// What [`Ports::receive`] hands on, in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Feed<'a> {
    /// The session moves to a port (the first time, or after the holder's silence): whatever the
    /// controller's decoder holds from before is not this port's ([`Controller::port_changed`]).
    ///
    /// [`Controller::port_changed`]: crate::Controller::port_changed
    Handover {
        /// The port that now holds the session.
        port: usize,
    },
    /// Bytes for the controller.
    Bytes(&'a [u8]),
}

/// Which of `N` ports holds the session, and the probes of the others.
pub struct Ports<const N: usize> {
    probes: [Probe; N],
    holder: Option<usize>,
    /// When the holder last sent a valid unit (ms, the controller's clock).
    holder_valid_ms: u32,
}

impl<const N: usize> Default for Ports<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> Ports<N> {
    /// No port holds the session yet.
    #[must_use]
    pub const fn new() -> Self {
        Self {
            probes: [const { Probe::new() }; N],
            holder: None,
            holder_valid_ms: 0,
        }
    }

    /// The port that holds the session, if any.
    #[must_use]
    pub const fn holder(&self) -> Option<usize> {
        self.holder
    }

    /// Whether replies should go to `port` now: the holder's, or every port's before there is one.
    #[must_use]
    pub fn replies_to(&self, port: usize) -> bool {
        self.holder.is_none_or(|h| h == port)
    }

    /// Bytes that arrived on `port` at `now_ms`; `feed` is called with what the controller must
    /// hear, in order. A port number of `N` or more is ignored.
    pub fn receive(
        &mut self,
        port: usize,
        bytes: &[u8],
        now_ms: u32,
        mut feed: impl FnMut(Feed<'_>),
    ) {
        if port >= N || bytes.is_empty() {
            return;
        }
        self.probes[port].arrive(now_ms);
        if self.holder == Some(port) {
            // Probed as well, so that noise alone does not keep the session here.
            let probe = &mut self.probes[port];
            for &byte in bytes {
                if probe.push(byte) {
                    probe.clear_unit();
                    self.holder_valid_ms = now_ms;
                }
            }
            feed(Feed::Bytes(bytes));
            return;
        }
        let free = self
            .holder
            .is_none_or(|_| now_ms.wrapping_sub(self.holder_valid_ms) >= HANDOVER_MS);
        for (i, &byte) in bytes.iter().enumerate() {
            let probe = &mut self.probes[port];
            if !probe.push(byte) {
                continue;
            }
            if !free {
                // Valid, but the session is held and its port is not silent: dropped.
                probe.clear_unit();
                continue;
            }
            feed(Feed::Handover { port });
            let len = probe.len;
            feed(Feed::Bytes(&probe.unit[..len]));
            probe.reset();
            if let Some(old) = self.holder {
                self.probes[old].reset();
            }
            self.holder = Some(port);
            self.holder_valid_ms = now_ms;
            let rest = &bytes[i + 1..];
            if !rest.is_empty() {
                feed(Feed::Bytes(rest));
            }
            return;
        }
    }
}

#[cfg(test)]
mod tests;
