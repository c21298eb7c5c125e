//! Offscreen rendering and reading the pixels back: what the render reference test
//! (`reference.rs`, `tests/e2e/render.test.mjs`) compares with its stored images.
//!
//! [`Renderer::render_offscreen`] records the canvas's very pass (same pipelines, same
//! [`Renderer::encode`]) into a texture of the canvas's format with `COPY_SRC`, and copies it into
//! a mappable buffer. [`Readback::read`] waits for the mapping without blocking the browser and
//! unpacks the rows ([`Image::from_padded`]). On WebGPU the browser finishes the mapping by
//! itself; wgpu's GL backend finishes it only in `Device::poll`, so there the wait polls once per
//! turn of the event loop.

use std::cell::RefCell;
use std::future::Future;
use std::pin::Pin;
use std::rc::Rc;
use std::task::{Context, Poll, Waker};

use wasm_bindgen::JsCast;
use wasm_bindgen::closure::Closure;

use super::attachments::Attachments;
use super::{Backend, RenderError, Renderer};
use crate::render::Scene;
use crate::render::image::{ChannelOrder, Image};

impl Renderer {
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
        let attachments =
            Attachments::new(&self.device, width, height, self.view_format, self.samples);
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

        self.upload(scene, width as f32 / height as f32);
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("offscreen"),
            });
        self.encode(&mut encoder, &view, &attachments);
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
