//! The controller's outgoing bytes: a bounded queue that only ever holds whole frames and lines,
//! and a small formatter for text replies.

use core::fmt;

/// Bytes waiting to be sent, at most `N`. Messages are added whole or not at all, so a full
/// queue drops a reply rather than sending half a frame.
#[derive(Clone, Debug)]
pub struct OutQueue<const N: usize> {
    buf: [u8; N],
    start: usize,
    end: usize,
}

impl<const N: usize> Default for OutQueue<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> OutQueue<N> {
    /// Empty.
    #[must_use]
    pub const fn new() -> Self {
        Self {
            buf: [0; N],
            start: 0,
            end: 0,
        }
    }

    /// Bytes waiting.
    #[must_use]
    pub const fn len(&self) -> usize {
        self.end - self.start
    }

    /// Whether nothing is waiting.
    #[must_use]
    pub const fn is_empty(&self) -> bool {
        self.end == self.start
    }

    /// Room for this many more bytes.
    #[must_use]
    pub const fn free(&self) -> usize {
        N - self.len()
    }

    /// Appends `bytes` whole; `false` (and nothing added) when they do not fit.
    pub fn push(&mut self, bytes: &[u8]) -> bool {
        if bytes.len() > self.free() {
            return false;
        }
        if self.end + bytes.len() > N {
            // Slide the waiting bytes to the front.
            self.buf.copy_within(self.start..self.end, 0);
            self.end -= self.start;
            self.start = 0;
        }
        self.buf[self.end..self.end + bytes.len()].copy_from_slice(bytes);
        self.end += bytes.len();
        true
    }

    /// The waiting bytes, oldest first.
    #[must_use]
    pub fn peek(&self) -> &[u8] {
        &self.buf[self.start..self.end]
    }

    /// Drops the first `count` waiting bytes (all of them if fewer wait).
    pub fn consume(&mut self, count: usize) {
        self.start += count.min(self.len());
        if self.start == self.end {
            self.start = 0;
            self.end = 0;
        }
    }

    /// Moves up to `out.len()` waiting bytes into `out`; returns how many.
    pub fn read(&mut self, out: &mut [u8]) -> usize {
        let count = out.len().min(self.len());
        out[..count].copy_from_slice(&self.buf[self.start..self.start + count]);
        self.consume(count);
        count
    }
}

/// A text line being formatted, at most `N` bytes; anything longer is cut off (never a panic).
pub struct Line<const N: usize> {
    buf: [u8; N],
    len: usize,
}

impl<const N: usize> Default for Line<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> Line<N> {
    /// Empty.
    #[must_use]
    pub const fn new() -> Self {
        Self {
            buf: [0; N],
            len: 0,
        }
    }

    /// The bytes so far.
    #[must_use]
    pub fn as_bytes(&self) -> &[u8] {
        &self.buf[..self.len]
    }
}

impl<const N: usize> fmt::Write for Line<N> {
    fn write_str(&mut self, text: &str) -> fmt::Result {
        let taken = text.len().min(N - self.len);
        self.buf[self.len..self.len + taken].copy_from_slice(&text.as_bytes()[..taken]);
        self.len += taken;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::fmt::Write;

    #[test]
    fn queue_keeps_whole_messages() {
        let mut q = OutQueue::<8>::new();
        assert!(q.push(b"abcde"));
        assert!(!q.push(b"fghi"), "does not fit: nothing added");
        assert_eq!(q.peek(), b"abcde");
        q.consume(3);
        assert!(q.push(b"fghij"), "slides to make room");
        assert_eq!(q.peek(), b"defghij");
        let mut out = [0u8; 4];
        assert_eq!(q.read(&mut out), 4);
        assert_eq!(&out, b"defg");
        q.consume(100);
        assert!(q.is_empty());
        assert_eq!(q.free(), 8);
    }

    #[test]
    fn line_cuts_off() {
        let mut l = Line::<5>::new();
        write!(l, "hello world").unwrap();
        assert_eq!(l.as_bytes(), b"hello");
    }
}
