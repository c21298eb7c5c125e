//! Why the renderer could not start, or could not hand back an offscreen image: one
//! [`RenderError`] with a sentence for each cause, which the page shows where the 3D view would
//! be.

use std::fmt;

use crate::i18n::{t, t_with};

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
        // In the page's language (app/src/i18n.rs); English where none is set.
        let text = match self {
            Self::Surface(e) => t_with("render.surface", &[("error", e)]),
            Self::NoAdapter(e) => t_with("render.no_adapter", &[("error", e)]),
            Self::Device(e) => t_with("render.device", &[("error", e)]),
            Self::Unsupported => t("render.unsupported"),
            Self::Size { width, height, max } => {
                let args: [(&str, &dyn fmt::Display); 3] =
                    [("width", width), ("height", height), ("max", max)];
                t_with("render.size", &args)
            }
            Self::Format(format) => t_with("render.format", &[("format", &format!("{format:?}"))]),
            Self::Readback(e) => t_with("render.readback", &[("error", e)]),
        };
        f.write_str(&text)
    }
}

impl std::error::Error for RenderError {}
