//! The canvas as a wgpu surface: its configuration, how linear colours reach it in sRGB, and
//! what happens when the browser takes it away.
//!
//! Colours are linear throughout. WebGL2's canvas is sRGB and encodes by itself; WebGPU's is
//! `bgra8unorm`, and an sRGB view of it did not encode on every implementation tried
//! (SwiftShader), so there the shader encodes itself ([`shader_encodes`]) and the clear colour,
//! which bypasses the shader, is encoded here ([`clear_colour`]).

use super::{RenderError, Renderer};

/// The clear colour: the page's background (linear).
const CLEAR: wgpu::Color = wgpu::Color {
    r: 0.871,
    g: 0.906,
    b: 0.937,
    a: 1.0,
};

/// The adapter's preferred configuration for a `width` × `height` canvas, opaque.
///
/// # Errors
/// [`RenderError::Unsupported`] when the surface offers this adapter no format.
pub(super) fn configuration(
    surface: &wgpu::Surface<'_>,
    adapter: &wgpu::Adapter,
    width: u32,
    height: u32,
) -> Result<wgpu::SurfaceConfiguration, RenderError> {
    let mut config = surface
        .get_default_config(adapter, width, height)
        .ok_or(RenderError::Unsupported)?;
    config.alpha_mode = wgpu::CompositeAlphaMode::Opaque;
    Ok(config)
}

/// Whether the shader must encode sRGB itself: the target `format` does not.
pub(super) fn shader_encodes(format: wgpu::TextureFormat) -> bool {
    !format.is_srgb()
}

/// [`CLEAR`] as the pass must write it into `format`: encoded here where the shader encodes
/// (else WebGPU's background would come out darker than WebGL2's).
pub(super) fn clear_colour(format: wgpu::TextureFormat) -> wgpu::Color {
    if shader_encodes(format) {
        wgpu::Color {
            r: encode_srgb(CLEAR.r),
            g: encode_srgb(CLEAR.g),
            b: encode_srgb(CLEAR.b),
            a: CLEAR.a,
        }
    } else {
        CLEAR
    }
}

/// Linear to sRGB (IEC 61966-2-1), as the shader's `encode`.
fn encode_srgb(c: f64) -> f64 {
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

impl Renderer {
    /// The canvas's next frame. A lost surface is made anew and an outdated one reconfigured;
    /// either way, and while the canvas cannot show a frame, `None`: the frame is skipped and the
    /// next call draws again.
    pub(super) fn next_frame(&mut self) -> Option<wgpu::SurfaceTexture> {
        match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(frame)
            | wgpu::CurrentSurfaceTexture::Suboptimal(frame) => Some(frame),
            wgpu::CurrentSurfaceTexture::Outdated => {
                self.surface.configure(&self.device, &self.config);
                None
            }
            wgpu::CurrentSurfaceTexture::Lost => {
                self.recreate_surface();
                None
            }
            wgpu::CurrentSurfaceTexture::Timeout
            | wgpu::CurrentSurfaceTexture::Occluded
            | wgpu::CurrentSurfaceTexture::Validation => None,
        }
    }

    /// A new surface on the same canvas, configured as the old one was; kept as it is when the
    /// canvas refuses.
    fn recreate_surface(&mut self) {
        if let Ok(surface) = self
            .instance
            .create_surface(wgpu::SurfaceTarget::Canvas(self.canvas.clone()))
        {
            self.surface = surface;
            self.surface.configure(&self.device, &self.config);
        }
    }
}
