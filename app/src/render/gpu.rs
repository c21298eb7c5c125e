//! The wgpu side: device, surface, pipelines, and drawing a [`Scene`] into the canvas or into an
//! offscreen texture that is read back as RGBA8 ([`Renderer::render_offscreen`]).
//!
//! Both paths record the same pass with the same pipelines ([`Renderer::encode`]); only the colour
//! target differs (the surface's frame, or a texture of the surface's format with `COPY_SRC`).

use std::cell::RefCell;
use std::fmt;
use std::future::Future;
use std::pin::Pin;
use std::rc::Rc;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::task::{Context, Poll, Waker};

use bytemuck::Zeroable;
use wasm_bindgen::JsCast;
use wasm_bindgen::closure::Closure;
use web_sys::HtmlCanvasElement;
use wgpu::util::DeviceExt;

use super::image::{ChannelOrder, Image};
use super::scene::{EnvelopeDot, Globals, Mesh, Scene, Vertex};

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

const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth24Plus;
/// The key light's direction (towards the light): high, front left.
const LIGHT: [f32; 4] = [0.45, -0.55, 0.8, 0.0];
/// The clear colour: the page's background (linear).
const CLEAR: wgpu::Color = wgpu::Color {
    r: 0.871,
    g: 0.906,
    b: 0.937,
    a: 1.0,
};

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
    triangles: wgpu::RenderPipeline,
    lines: wgpu::RenderPipeline,
    globals: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    targets: Targets,
    /// What changes every frame: the arm, ghosts, trail and target ([`Mesh::moving`]).
    vertices: wgpu::Buffer,
    /// The table, grid and envelope dots ([`Mesh::scenery`]), written only when the envelope
    /// list changes.
    scenery: Buffer,
    backend: Backend,
    lost: Arc<AtomicBool>,
    /// The key light's direction; w = 1 when the shader must encode sRGB itself.
    light: [f32; 4],
    /// [`CLEAR`], encoded here when the target does not encode by itself.
    clear: wgpu::Color,
}

/// How many vertices of each kind a buffer holds: triangles first, then lines.
#[derive(Clone, Copy, Default)]
struct Drawn {
    triangles: u32,
    lines: u32,
}

/// A vertex buffer kept from frame to frame, and the envelope list it was built from.
struct Buffer {
    buffer: wgpu::Buffer,
    drawn: Drawn,
    /// `None` until first written.
    envelope: Option<Rc<[EnvelopeDot]>>,
}

/// The size-dependent attachments.
struct Targets {
    depth: wgpu::TextureView,
    msaa: Option<wgpu::TextureView>,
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
        let mut config = surface
            .get_default_config(&adapter, width, height)
            .ok_or(RenderError::Unsupported)?;
        config.alpha_mode = wgpu::CompositeAlphaMode::Opaque;
        // Colours are linear. WebGL2's canvas is sRGB; WebGPU's is bgra8unorm, and an sRGB view
        // of it did not encode on every implementation tried (SwiftShader), so the shader
        // encodes itself when the target does not.
        let view_format = config.format;
        let light = [
            LIGHT[0],
            LIGHT[1],
            LIGHT[2],
            if view_format.is_srgb() { 0.0 } else { 1.0 },
        ];
        // A clear bypasses the shader, so where the shader encodes, the clear colour is encoded
        // here (else WebGPU's background would come out darker than WebGL2's).
        let clear = if view_format.is_srgb() {
            CLEAR
        } else {
            wgpu::Color {
                r: encode_srgb(CLEAR.r),
                g: encode_srgb(CLEAR.g),
                b: encode_srgb(CLEAR.b),
                a: CLEAR.a,
            }
        };
        surface.configure(&device, &config);
        let supports = |format| {
            adapter
                .get_texture_format_features(format)
                .flags
                .sample_count_supported(4)
        };
        let samples = if supports(view_format) && supports(DEPTH_FORMAT) {
            4
        } else {
            1
        };

        let shader = device.create_shader_module(wgpu::include_wgsl!("shader.wgsl"));
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("globals"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: wgpu::BufferSize::new(size_of::<Globals>() as u64),
                },
                count: None,
            }],
        });
        let globals = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("globals"),
            contents: bytemuck::bytes_of(&Globals::zeroed()),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("globals"),
            layout: &layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: globals.as_entire_binding(),
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("scene"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = |topology, cull_mode, label| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some("vs_main"),
                    compilation_options: wgpu::PipelineCompilationOptions::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: size_of::<Vertex>() as u64,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &wgpu::vertex_attr_array![
                            0 => Float32x3, 1 => Float32x3, 2 => Float32x4
                        ],
                    })],
                },
                primitive: wgpu::PrimitiveState {
                    topology,
                    cull_mode,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::LessEqual),
                    stencil: wgpu::StencilState::default(),
                    bias: wgpu::DepthBiasState::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: samples,
                    ..Default::default()
                },
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some("fs_main"),
                    compilation_options: wgpu::PipelineCompilationOptions::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: view_format,
                        blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let triangles = pipeline(
            wgpu::PrimitiveTopology::TriangleList,
            Some(wgpu::Face::Back),
            "triangles",
        );
        let lines = pipeline(wgpu::PrimitiveTopology::LineList, None, "lines");
        let vertices = vertex_buffer(&device, 64 * 1024);
        let scenery = Buffer {
            buffer: vertex_buffer(&device, 64 * 1024),
            drawn: Drawn::default(),
            envelope: None,
        };
        let targets = Targets::new(&device, width, height, view_format, samples);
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
            triangles,
            lines,
            globals,
            bind_group,
            targets,
            vertices,
            scenery,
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
        self.targets = Targets::new(&self.device, width, height, self.view_format, self.samples);
    }

    /// The drawing buffer's width / height.
    #[must_use]
    pub fn aspect(&self) -> f32 {
        self.config.width as f32 / self.config.height as f32
    }

    /// Draws one frame. A lost or outdated surface is recreated or reconfigured and the frame is
    /// skipped; the next call draws again.
    pub fn render(&mut self, scene: &Scene) {
        let frame = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(frame)
            | wgpu::CurrentSurfaceTexture::Suboptimal(frame) => frame,
            wgpu::CurrentSurfaceTexture::Outdated => {
                self.surface.configure(&self.device, &self.config);
                return;
            }
            wgpu::CurrentSurfaceTexture::Lost => {
                self.recreate_surface();
                return;
            }
            wgpu::CurrentSurfaceTexture::Timeout
            | wgpu::CurrentSurfaceTexture::Occluded
            | wgpu::CurrentSurfaceTexture::Validation => return,
        };
        let drawn = self.upload(scene, self.aspect());
        let view = frame.texture.create_view(&wgpu::TextureViewDescriptor {
            format: Some(self.view_format),
            ..Default::default()
        });
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        self.encode(&mut encoder, &view, &self.targets, drawn);
        self.queue.submit([encoder.finish()]);
        self.queue.present(frame);
    }

    /// Draws `scene` into a `width` × `height` texture instead of the canvas, with the same
    /// pipelines and pass as [`Self::render`] (the camera takes the image's aspect), and starts
    /// copying it into a buffer. [`Readback::read`] waits for the copy and returns the pixels.
    /// The canvas is left as it was.
    ///
    /// # Errors
    /// [`RenderError::Size`] when a side is 0 or beyond the device's texture limit;
    /// [`RenderError::Format`] when the renderer's format is not 8-bit RGBA or BGRA.
    pub fn render_offscreen(
        &mut self,
        scene: &Scene,
        width: u32,
        height: u32,
    ) -> Result<Readback, RenderError> {
        if !(1..=self.max_size).contains(&width) || !(1..=self.max_size).contains(&height) {
            return Err(RenderError::Size {
                width,
                height,
                max: self.max_size,
            });
        }
        let order = match self.view_format {
            wgpu::TextureFormat::Rgba8Unorm | wgpu::TextureFormat::Rgba8UnormSrgb => {
                ChannelOrder::Rgba
            }
            wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb => {
                ChannelOrder::Bgra
            }
            other => return Err(RenderError::Format(other)),
        };
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let texture = self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("offscreen"),
            size,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: self.view_format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let targets = Targets::new(&self.device, width, height, self.view_format, self.samples);
        // A buffer copy starts every row on a 256-byte boundary; Image::from_padded drops the
        // padding again. width ≤ max_size, so this cannot overflow.
        let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let bytes_per_row = (width * 4).div_ceil(align) * align;
        let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: u64::from(bytes_per_row) * u64::from(height),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });

        let drawn = self.upload(scene, width as f32 / height as f32);
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("offscreen"),
            });
        self.encode(&mut encoder, &view, &targets, drawn);
        encoder.copy_texture_to_buffer(
            texture.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(bytes_per_row),
                    rows_per_image: Some(height),
                },
            },
            size,
        );
        self.queue.submit([encoder.finish()]);
        Ok(Readback {
            device: self.device.clone(),
            buffer,
            width,
            height,
            bytes_per_row,
            order,
            needs_polling: self.backend == Backend::WebGl2,
        })
    }

    /// Writes the uniforms for a target of `aspect` (width / height) and the scene's moving
    /// mesh, and the scenery when its envelope list is not the one already on the GPU; for the
    /// next submission. Returns what the moving buffer holds.
    fn upload(&mut self, scene: &Scene, aspect: f32) -> Drawn {
        let globals = Globals::new(&scene.camera, aspect, self.light);
        self.queue
            .write_buffer(&self.globals, 0, bytemuck::bytes_of(&globals));
        let same = self
            .scenery
            .envelope
            .as_ref()
            .is_some_and(|e| Rc::ptr_eq(e, &scene.envelope));
        if !same {
            let mesh = Mesh::scenery(&scene.envelope);
            self.scenery.drawn =
                write_mesh(&self.device, &self.queue, &mut self.scenery.buffer, &mesh);
            self.scenery.envelope = Some(Rc::clone(&scene.envelope));
        }
        let mesh = Mesh::moving(scene);
        write_mesh(&self.device, &self.queue, &mut self.vertices, &mesh)
    }

    /// Records the scene pass into `color` (through `targets`' MSAA texture when there is one)
    /// from what [`Self::upload`] wrote: the one pass the canvas and offscreen images share.
    fn encode(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        color: &wgpu::TextureView,
        targets: &Targets,
        drawn: Drawn,
    ) {
        let (color_view, resolve) = match &targets.msaa {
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
                view: &targets.depth,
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
        pass.set_bind_group(0, &self.bind_group, &[]);
        for (buffer, drawn) in [
            (&self.scenery.buffer, self.scenery.drawn),
            (&self.vertices, drawn),
        ] {
            pass.set_vertex_buffer(0, buffer.slice(..));
            if drawn.triangles > 0 {
                pass.set_pipeline(&self.triangles);
                pass.draw(0..drawn.triangles, 0..1);
            }
            if drawn.lines > 0 {
                pass.set_pipeline(&self.lines);
                pass.draw(drawn.triangles..drawn.triangles + drawn.lines, 0..1);
            }
        }
    }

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

impl Targets {
    fn new(
        device: &wgpu::Device,
        width: u32,
        height: u32,
        color: wgpu::TextureFormat,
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
            msaa: (samples > 1).then(|| texture(color, "msaa")),
        }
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

/// Writes `mesh` (triangles, then lines) into `buffer`, growing it first when it is too small.
fn write_mesh(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    buffer: &mut wgpu::Buffer,
    mesh: &Mesh,
) -> Drawn {
    let needed = ((mesh.triangles.len() + mesh.lines.len()) * size_of::<Vertex>()) as u64;
    if needed > buffer.size() {
        *buffer = vertex_buffer(device, needed.next_power_of_two());
    }
    let tri_bytes = (mesh.triangles.len() * size_of::<Vertex>()) as u64;
    if !mesh.triangles.is_empty() {
        queue.write_buffer(buffer, 0, bytemuck::cast_slice(&mesh.triangles));
    }
    if !mesh.lines.is_empty() {
        queue.write_buffer(buffer, tri_bytes, bytemuck::cast_slice(&mesh.lines));
    }
    Drawn {
        triangles: mesh.triangles.len() as u32,
        lines: mesh.lines.len() as u32,
    }
}

fn vertex_buffer(device: &wgpu::Device, size: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("vertices"),
        size,
        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// How many turns of the browser's event loop a GL readback may take before it is given up on
/// (each turn is a `setTimeout(0)`, at least 4 ms once nested, so a minute or more).
const MAX_TURNS: u32 = 15_000;

/// An offscreen frame on its way back from the GPU ([`Renderer::render_offscreen`]). It holds no
/// borrow of the renderer, which can go on drawing while this waits.
pub struct Readback {
    device: wgpu::Device,
    buffer: wgpu::Buffer,
    width: u32,
    height: u32,
    /// Bytes per row in the buffer, a multiple of 256.
    bytes_per_row: u32,
    order: ChannelOrder,
    /// Whether the mapping finishes only in `Device::poll` (wgpu's GL backend); on WebGPU the
    /// browser finishes it by itself.
    needs_polling: bool,
}

impl Readback {
    /// Waits for the copy without blocking (the mapping completes through the browser's event
    /// loop) and returns the pixels as tightly packed RGBA8 rows, top row first.
    ///
    /// # Errors
    /// [`RenderError::Readback`] when mapping fails (the device was lost) or never finishes.
    pub async fn read(self) -> Result<Image, RenderError> {
        let shared = Rc::new(RefCell::new(Mapping::default()));
        let callback = Rc::clone(&shared);
        self.buffer
            .slice(..)
            .map_async(wgpu::MapMode::Read, move |result| {
                let waker = {
                    let mut m = callback.borrow_mut();
                    m.result = Some(result);
                    m.waker.take()
                };
                if let Some(waker) = waker {
                    waker.wake();
                }
            });
        Mapped {
            shared,
            device: self.needs_polling.then(|| self.device.clone()),
            turns: 0,
        }
        .await?;
        let image = {
            let view = self
                .buffer
                .get_mapped_range(..)
                .map_err(|e| RenderError::Readback(e.to_string()))?;
            Image::from_padded(
                &view,
                self.width,
                self.height,
                self.bytes_per_row,
                self.order,
            )
            .map_err(|e| RenderError::Readback(e.to_string()))?
        };
        self.buffer.unmap();
        Ok(image)
    }
}

/// What the mapping callback hands the waiting future.
#[derive(Default)]
struct Mapping {
    result: Option<Result<(), wgpu::BufferAsyncError>>,
    waker: Option<Waker>,
}

/// Resolves when the mapping callback has run. On WebGPU the callback wakes it; on GL it polls
/// the device once per turn of the event loop, since the fence can only signal between turns.
struct Mapped {
    shared: Rc<RefCell<Mapping>>,
    /// The device to poll, on GL only.
    device: Option<wgpu::Device>,
    turns: u32,
}

impl Future for Mapped {
    type Output = Result<(), RenderError>;

    fn poll(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Self::Output> {
        if let Some(device) = &self.device {
            // Runs the callback here once the submission has finished. An error only repeats
            // what the callback reports.
            let _ = device.poll(wgpu::PollType::Poll);
        }
        {
            let mut m = self.shared.borrow_mut();
            if let Some(result) = m.result.take() {
                return Poll::Ready(result.map_err(|e| RenderError::Readback(e.to_string())));
            }
            m.waker = Some(cx.waker().clone());
        }
        if self.device.is_some() {
            if self.turns == MAX_TURNS {
                return Poll::Ready(Err(RenderError::Readback(format!(
                    "the GPU had not finished after {MAX_TURNS} turns of the event loop"
                ))));
            }
            self.turns += 1;
            if !wake_next_turn(cx.waker().clone()) {
                return Poll::Ready(Err(RenderError::Readback(
                    "there is no window whose event loop could finish the copy".to_owned(),
                )));
            }
        }
        Poll::Pending
    }
}

/// Wakes `waker` from a `setTimeout(0)`, after the browser has had a turn. `false` without a
/// window.
fn wake_next_turn(waker: Waker) -> bool {
    let Some(window) = web_sys::window() else {
        return false;
    };
    let wake = Closure::once_into_js(move || waker.wake());
    window
        .set_timeout_with_callback_and_timeout_and_arguments_0(wake.unchecked_ref(), 0)
        .is_ok()
}
