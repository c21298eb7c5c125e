//! The wgpu side: a [`Renderer`] that owns instance, surface, device and pipelines, and draws a
//! [`Scene`] into the canvas or into an offscreen texture that is read back as RGBA8
//! (`Renderer::render_offscreen`, in the test-only build: feature `test-hooks`). Only the wasm
//! build compiles it.
//!
//! Both paths upload the same way ([`Renderer::upload`]) and record the same pass with the same
//! pipelines ([`Renderer::encode`]); only the colour target differs (the surface's frame, or a
//! texture of the surface's format with `COPY_SRC`). The parts, one file each:
//!
//! | file | what |
//! |---|---|
//! | `surface.rs` | the canvas's configuration, sRGB output and the clear colour, surface loss |
//! | `attachments.rs` | the depth and multisampled colour textures of one target size |
//! | `pipelines.rs` | the shader, its triangle and line pipelines, the uniforms' bind group |
//! | `vertex_buffers.rs` | the moving mesh, the scenery and a program's path, uploaded and grown on demand |
//! | `readback.rs` | offscreen rendering and reading the pixels back (feature `test-hooks`) |
//! | `error.rs` | [`RenderError`] |

mod attachments;
mod error;
mod pipelines;
#[cfg(feature = "test-hooks")]
mod readback;
mod surface;
mod vertex_buffers;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use web_sys::HtmlCanvasElement;

use super::Scene;
use super::meshes::Mesh;
use super::shader::Globals;
use attachments::Attachments;
pub use error::RenderError;
use pipelines::Pipelines;
#[cfg(feature = "test-hooks")]
pub use readback::Readback;
use vertex_buffers::{MeshBuffer, PathBuffer, SceneryBuffer};

/// Which browser graphics API the renderer got.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Backend {
    /// WebGPU (`navigator.gpu`).
    WebGpu,
    /// WebGL2, through wgpu's GL backend.
    WebGl2,
}

impl Backend {
    /// The name the page shows.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::WebGpu => "WebGPU",
            Self::WebGl2 => "WebGL2",
        }
    }
}

/// The key light's direction (towards the light): high, front left.
const LIGHT: [f32; 3] = [0.45, -0.55, 0.8];

/// Owns everything wgpu: the UI hands it a [`Scene`] per frame and never sees a GPU type.
pub struct Renderer {
    instance: wgpu::Instance,
    canvas: HtmlCanvasElement,
    surface: wgpu::Surface<'static>,
    device: wgpu::Device,
    queue: wgpu::Queue,
    config: wgpu::SurfaceConfiguration,
    view_format: wgpu::TextureFormat,
    samples: u32,
    max_size: u32,
    pipelines: Pipelines,
    /// The canvas's depth and MSAA textures, resized with it.
    attachments: Attachments,
    /// What changes every frame: the arm, ghosts, trail and target ([`Mesh::moving`]).
    moving: MeshBuffer,
    /// The table, grid and envelope dots ([`Mesh::scenery`]), written only when the envelope
    /// list changes.
    scenery: SceneryBuffer,
    /// A planned program's path ([`Mesh::path`]), written only when the plan changes.
    path: PathBuffer,
    backend: Backend,
    lost: Arc<AtomicBool>,
    /// The key light's direction; w = 1 when the shader must encode sRGB itself.
    light: [f32; 4],
    /// The clear colour as the pass writes it ([`surface::clear_colour`]).
    clear: wgpu::Color,
}

impl Renderer {
    /// Starts wgpu on `canvas`: WebGPU when the browser has a working adapter, else WebGL2.
    ///
    /// # Errors
    /// A [`RenderError`] when neither API works here; the page then shows why and carries on
    /// without the 3D view.
    pub async fn new(canvas: HtmlCanvasElement) -> Result<Self, RenderError> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = wgpu::Backends::BROWSER_WEBGPU | wgpu::Backends::GL;
        // Asks navigator.gpu for an adapter first, so that a browser that has the object but no
        // adapter (WebGPU switched off, no driver) falls back to WebGL2 before the canvas is
        // claimed by a "webgpu" context.
        let instance = wgpu::util::new_instance_with_webgpu_detection(desc).await;
        let surface = instance
            .create_surface(wgpu::SurfaceTarget::Canvas(canvas.clone()))
            .map_err(|e| RenderError::Surface(e.to_string()))?;
        let adapter = instance
            .request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::default(),
                force_fallback_adapter: false,
                compatible_surface: Some(&surface),
                apply_limit_buckets: false,
            })
            .await
            .map_err(|e| RenderError::NoAdapter(e.to_string()))?;
        let backend = if adapter.get_info().backend == wgpu::Backend::BrowserWebGpu {
            Backend::WebGpu
        } else {
            Backend::WebGl2
        };
        // WebGL2's downlevel limits are all this needs, so the same request works on both.
        let limits = wgpu::Limits::downlevel_webgl2_defaults().using_resolution(adapter.limits());
        let max_size = limits.max_texture_dimension_2d;
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("reachlab"),
                required_features: wgpu::Features::empty(),
                required_limits: limits,
                ..Default::default()
            })
            .await
            .map_err(|e| RenderError::Device(e.to_string()))?;
        let lost = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&lost);
        device.set_device_lost_callback(move |_, _| flag.store(true, Ordering::Relaxed));

        let (width, height) = (canvas.width().max(1), canvas.height().max(1));
        let config = surface::configuration(&surface, &adapter, width, height)?;
        let view_format = config.format;
        let encodes = if surface::shader_encodes(view_format) {
            1.0
        } else {
            0.0
        };
        let light = [LIGHT[0], LIGHT[1], LIGHT[2], encodes];
        let clear = surface::clear_colour(view_format);
        surface.configure(&device, &config);
        let samples = attachments::sample_count(&adapter, view_format);

        let pipelines = Pipelines::new(&device, view_format, samples);
        let moving = MeshBuffer::new(&device);
        let scenery = SceneryBuffer::new(&device);
        let path = PathBuffer::new(&device);
        let attachments = Attachments::new(&device, width, height, view_format, samples);
        Ok(Self {
            instance,
            canvas,
            surface,
            device,
            queue,
            config,
            view_format,
            samples,
            max_size,
            pipelines,
            attachments,
            moving,
            scenery,
            path,
            backend,
            lost,
            light,
            clear,
        })
    }

    /// Which API this renderer runs on.
    #[must_use]
    pub fn backend(&self) -> Backend {
        self.backend
    }

    /// Whether the device was lost (driver reset, tab in the background too long): the UI then
    /// drops this renderer and makes a new one.
    #[must_use]
    pub fn is_lost(&self) -> bool {
        self.lost.load(Ordering::Relaxed)
    }

    /// Matches the drawing buffer to the canvas's CSS size × `scale` (the device pixel ratio),
    /// within the device's texture limit. Cheap when nothing changed.
    pub fn resize(&mut self, css_width: f64, css_height: f64, scale: f64) {
        let fit = |v: f64| ((v * scale).round() as u32).clamp(1, self.max_size);
        let (width, height) = (fit(css_width), fit(css_height));
        if width == self.config.width && height == self.config.height {
            return;
        }
        self.canvas.set_width(width);
        self.canvas.set_height(height);
        self.config.width = width;
        self.config.height = height;
        self.surface.configure(&self.device, &self.config);
        self.attachments =
            Attachments::new(&self.device, width, height, self.view_format, self.samples);
    }

    /// The drawing buffer's width / height.
    #[must_use]
    pub fn aspect(&self) -> f32 {
        self.config.width as f32 / self.config.height as f32
    }

    /// Draws one frame. A lost or outdated surface is recreated or reconfigured and the frame is
    /// skipped; the next call draws again.
    pub fn render(&mut self, scene: &Scene) {
        let Some(frame) = self.next_frame() else {
            return;
        };
        self.upload(scene, self.aspect());
        let view = frame.texture.create_view(&wgpu::TextureViewDescriptor {
            format: Some(self.view_format),
            ..Default::default()
        });
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        self.encode(&mut encoder, &view, &self.attachments);
        self.queue.submit([encoder.finish()]);
        self.queue.present(frame);
    }

    /// Writes the uniforms for a target of `aspect` (width / height) and the scene's moving
    /// mesh, the scenery when its envelope list is not the one already on the GPU, and the path
    /// when its plan is not; for the next submission.
    fn upload(&mut self, scene: &Scene, aspect: f32) {
        let globals = Globals::new(&scene.camera, aspect, self.light);
        self.pipelines.write_globals(&self.queue, &globals);
        self.scenery
            .update(&self.device, &self.queue, &scene.envelope);
        self.path
            .update(&self.device, &self.queue, scene.path.as_ref());
        self.moving
            .write(&self.device, &self.queue, &Mesh::moving(scene));
    }

    /// Records the scene pass into `color` (through the MSAA texture of `attachments` when there
    /// is one) from what [`Self::upload`] wrote: the one pass the canvas and offscreen images
    /// share.
    fn encode(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        color: &wgpu::TextureView,
        attachments: &Attachments,
    ) {
        let (color_view, resolve) = match &attachments.msaa {
            Some(msaa) => (msaa, Some(color)),
            None => (color, None),
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("scene"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: color_view,
                depth_slice: None,
                resolve_target: resolve,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(self.clear),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &attachments.depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &self.pipelines.bind_group, &[]);
        // The scenery first, so that the translucent ghost and trail blend over the table, and
        // the path before the moving part, so that the trail covers it where the tip has been.
        for mesh in [&self.scenery.mesh, &self.path.mesh, &self.moving] {
            let drawn = mesh.drawn;
            pass.set_vertex_buffer(0, mesh.buffer.slice(..));
            if drawn.triangles > 0 {
                pass.set_pipeline(&self.pipelines.triangles);
                pass.draw(0..drawn.triangles, 0..1);
            }
            if drawn.lines > 0 {
                pass.set_pipeline(&self.pipelines.lines);
                pass.draw(drawn.triangles..drawn.triangles + drawn.lines, 0..1);
            }
        }
    }
}
