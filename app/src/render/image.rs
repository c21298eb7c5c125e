//! An image read back from the GPU, and the unpacking of a buffer copy into it.
//!
//! A texture-to-buffer copy starts every row on a 256-byte boundary and keeps the texture's
//! channel order; [`Image::from_padded`] drops the padding and puts the channels in RGBA order.
//! Plain Rust, tested on the host; the wgpu half is `gpu::Readback`.

use core::fmt;

/// The channel order of a 4-byte-per-pixel texture.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChannelOrder {
    /// Red, green, blue, alpha (`rgba8unorm`, `rgba8unorm-srgb`: WebGL2's canvas).
    Rgba,
    /// Blue, green, red, alpha (`bgra8unorm`: WebGPU's usual canvas format).
    Bgra,
}

/// `width × height` pixels as tightly packed RGBA8 rows, top row first.
#[derive(Clone, PartialEq, Eq)]
pub struct Image {
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// `width × height × 4` bytes: R, G, B, A per pixel, row after row from the top.
    pub rgba: Vec<u8>,
}

impl fmt::Debug for Image {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // The pixels would drown everything else.
        write!(
            f,
            "Image({}×{}, {} bytes)",
            self.width,
            self.height,
            self.rgba.len()
        )
    }
}

/// Why a buffer could not be unpacked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PaddingError {
    /// A row of the buffer is narrower than a row of the image.
    NarrowRow {
        /// Bytes per row in the buffer.
        bytes_per_row: u32,
        /// Image width (px, 4 bytes each).
        width: u32,
    },
    /// The buffer ends before the last row does.
    Short {
        /// Bytes the rows need.
        needed: u64,
        /// Bytes there are.
        got: u64,
    },
}

impl fmt::Display for PaddingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::NarrowRow {
                bytes_per_row,
                width,
            } => write!(
                f,
                "rows of {bytes_per_row} bytes cannot hold {width} pixels of 4 bytes"
            ),
            Self::Short { needed, got } => write!(
                f,
                "the buffer holds {got} bytes where the image needs {needed}"
            ),
        }
    }
}

impl core::error::Error for PaddingError {}

impl Image {
    /// Unpacks `height` rows of `bytes_per_row` bytes each (at least `width × 4`; the rest of a
    /// row is padding) in `order` into an RGBA image.
    ///
    /// # Errors
    /// A [`PaddingError`] when a row is narrower than `width` pixels or `bytes` is too short for
    /// the rows.
    pub fn from_padded(
        bytes: &[u8],
        width: u32,
        height: u32,
        bytes_per_row: u32,
        order: ChannelOrder,
    ) -> Result<Self, PaddingError> {
        let tight = u64::from(width) * 4;
        let got = bytes.len() as u64;
        // The last row need not carry its padding.
        let needed = if height == 0 {
            0
        } else {
            u64::from(bytes_per_row) * u64::from(height - 1) + tight
        };
        if u64::from(bytes_per_row) < tight {
            return Err(PaddingError::NarrowRow {
                bytes_per_row,
                width,
            });
        }
        if got < needed {
            return Err(PaddingError::Short { needed, got });
        }
        let (tight, stride) = (tight as usize, bytes_per_row as usize);
        let mut rgba = Vec::with_capacity(tight * height as usize);
        for row in 0..height as usize {
            let line = &bytes[row * stride..row * stride + tight];
            match order {
                ChannelOrder::Rgba => rgba.extend_from_slice(line),
                ChannelOrder::Bgra => {
                    for px in line.chunks_exact(4) {
                        rgba.extend_from_slice(&[px[2], px[1], px[0], px[3]]);
                    }
                }
            }
        }
        Ok(Self {
            width,
            height,
            rgba,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 3×2 image, padded to 16 bytes a row, pixel (x, y) = [10x + y, 100 + y, 200, 255] in the
    /// texture's order.
    fn padded(order: ChannelOrder) -> Vec<u8> {
        let mut bytes = vec![0xee; 16 * 2];
        for y in 0..2u8 {
            for x in 0..3u8 {
                let rgba = [10 * x + y, 100 + y, 200, 255];
                let px = match order {
                    ChannelOrder::Rgba => rgba,
                    ChannelOrder::Bgra => [rgba[2], rgba[1], rgba[0], rgba[3]],
                };
                let at = usize::from(y) * 16 + usize::from(x) * 4;
                bytes[at..at + 4].copy_from_slice(&px);
            }
        }
        bytes
    }

    #[test]
    fn padding_goes_and_channels_come_out_rgba() {
        for order in [ChannelOrder::Rgba, ChannelOrder::Bgra] {
            let image = Image::from_padded(&padded(order), 3, 2, 16, order).unwrap();
            assert_eq!((image.width, image.height), (3, 2));
            assert_eq!(image.rgba.len(), 3 * 2 * 4, "{order:?}");
            for y in 0..2u8 {
                for x in 0..3u8 {
                    let at = (usize::from(y) * 3 + usize::from(x)) * 4;
                    assert_eq!(
                        image.rgba[at..at + 4],
                        [10 * x + y, 100 + y, 200, 255],
                        "{order:?} pixel {x}, {y}"
                    );
                }
            }
        }
    }

    #[test]
    fn last_row_may_lack_its_padding() {
        let bytes = padded(ChannelOrder::Rgba);
        let image = Image::from_padded(&bytes[..16 + 12], 3, 2, 16, ChannelOrder::Rgba).unwrap();
        assert_eq!(image.rgba[12..16], [1, 101, 200, 255]);
    }

    #[test]
    fn short_buffers_and_narrow_rows_are_errors() {
        let bytes = padded(ChannelOrder::Rgba);
        let short = Image::from_padded(&bytes[..20], 3, 2, 16, ChannelOrder::Rgba).unwrap_err();
        assert_eq!(
            short,
            PaddingError::Short {
                needed: 28,
                got: 20
            }
        );
        assert!(short.to_string().contains("holds 20 bytes"), "{short}");
        let narrow = Image::from_padded(&bytes, 3, 2, 8, ChannelOrder::Rgba).unwrap_err();
        assert!(matches!(narrow, PaddingError::NarrowRow { .. }), "{narrow}");
        assert!(Image::from_padded(&bytes, u32::MAX, 2, 16, ChannelOrder::Bgra).is_err());
    }

    #[test]
    fn empty_image_is_fine() {
        let image = Image::from_padded(&[], 0, 0, 256, ChannelOrder::Bgra).unwrap();
        assert!(image.rgba.is_empty());
    }
}
