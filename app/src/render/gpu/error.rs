//! Why the renderer could not start, or could not hand back an offscreen image: one
//! [`RenderError`] with a sentence for each cause, which the page shows where the 3D view would
//! be.

use std::fmt;

/// Why the renderer could not start, or could not produce an offscreen image.
#[derive(Debug)]
#[non_exhaustive]
pub enum RenderError {
    /// The canvas could not become a surface (no WebGPU or WebGL2 context).
    Surface(String),
    /// No adapter: the browser has neither WebGPU nor WebGL2 (or both are switched off).
    NoAdapter(String),
    /// The adapter refused to give a device.
    Device(String),
    /// The surface offers no format or mode this adapter can use.
    Unsupported,
    /// An offscreen image size of zero, or larger than the device's texture limit.
    Size {
        /// Width asked for (px).
        width: u32,
        /// Height asked for (px).
        height: u32,
        /// The device's largest texture side (px).
        max: u32,
    },
    /// The renderer draws in a format that has no RGBA8 reading (only 8-bit RGBA and BGRA do).
    Format(wgpu::TextureFormat),
    /// Mapping the readback buffer failed or never finished (device lost, or the GPU stalled).
    Readback(String),
}

impl fmt::Display for RenderError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Surface(e) => write!(f, "the canvas cannot be drawn on: {e}"),
            Self::NoAdapter(e) => write!(f, "this browser offers neither WebGPU nor WebGL2 ({e})"),
            Self::Device(e) => write!(f, "the graphics device could not start: {e}"),
            Self::Unsupported => f.write_str("the canvas offers no usable pixel format"),
            Self::Size { width, height, max } => write!(
                f,
                "an image of {width}×{height} px cannot be rendered: each side must be 1 to {max} px"
            ),
            Self::Format(format) => write!(
                f,
                "the renderer draws in {format:?}, which cannot be read back as 8-bit RGBA"
            ),
            Self::Readback(e) => write!(f, "the rendered image could not be read back: {e}"),
        }
    }
}

impl std::error::Error for RenderError {}
