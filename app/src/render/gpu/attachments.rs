//! The size-dependent attachments a pass draws with besides its colour target: the depth buffer
//! and, where the adapter can, a 4× multisampled colour texture that the pass resolves into the
//! target. The canvas keeps one set, resized with it; each offscreen image makes its own.

/// The depth buffer's format (WebGL2 has it, and the scene needs no stencil).
pub(super) const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth24Plus;

/// Samples per pixel: 4 when the adapter can multisample both the colour `format` and
/// [`DEPTH_FORMAT`], else 1.
pub(super) fn sample_count(adapter: &wgpu::Adapter, format: wgpu::TextureFormat) -> u32 {
    let supports = |format| {
        adapter
            .get_texture_format_features(format)
            .flags
            .sample_count_supported(4)
    };
    if supports(format) && supports(DEPTH_FORMAT) {
        4
    } else {
        1
    }
}

/// The depth texture and the multisampled colour texture for one target size.
pub(super) struct Attachments {
    /// Cleared to 1 every pass, never stored.
    pub depth: wgpu::TextureView,
    /// Drawn into and resolved into the target; `None` at one sample per pixel.
    pub msaa: Option<wgpu::TextureView>,
}

impl Attachments {
    /// The attachments for a `width` × `height` target of colour `format` at `samples` per pixel.
    pub fn new(
        device: &wgpu::Device,
        width: u32,
        height: u32,
        format: wgpu::TextureFormat,
        samples: u32,
    ) -> Self {
        let texture = |format, label| {
            device
                .create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size: wgpu::Extent3d {
                        width,
                        height,
                        depth_or_array_layers: 1,
                    },
                    mip_level_count: 1,
                    sample_count: samples,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                    view_formats: &[],
                })
                .create_view(&wgpu::TextureViewDescriptor::default())
        };
        Self {
            depth: texture(DEPTH_FORMAT, "depth"),
            msaa: (samples > 1).then(|| texture(format, "msaa")),
        }
    }
}
