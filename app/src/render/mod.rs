//! The 3D view: a [`Scene`] (plain data the UI fills) drawn by a `Renderer` that owns wgpu.
//!
//! The plain-Rust half runs and is tested on the host:
//! - [`scene`]: what one frame shows, as data (the arm's frames from ik-core's forward
//!   kinematics, the target, ghosts, trail, envelope dots and camera), the table and its axis
//!   numbers;
//! - [`camera`]: the orbit camera, its view × projection onto wgpu's clip space (glam) and click
//!   picking;
//! - [`meshes`]: a scene turned into triangles and lines;
//! - [`shader`]: the vertex layout and the uniforms `shader.wgsl` reads;
//! - [`image`]: a readback unpacked into an [`Image`];
//! - [`reference`](mod@reference): the fixed scene the browser tests compare with stored
//!   images, and the `renderReference` hook they call (feature `test-hooks` only).
//!
//! The wgpu half (`gpu`: instance, surface, device, pipelines, vertex buffers, surface-loss
//! recovery, offscreen rendering and readback) exists only in the wasm build, so host builds
//! never compile wgpu. Nothing here knows about Leptos.

pub mod camera;
pub mod image;
pub mod meshes;
pub mod reference;
pub mod scene;
pub mod shader;

#[cfg(target_arch = "wasm32")]
mod gpu;

pub use camera::{Camera, View};
#[cfg(all(target_arch = "wasm32", feature = "test-hooks"))]
pub use gpu::Readback;
#[cfg(target_arch = "wasm32")]
pub use gpu::{Backend, RenderError, Renderer};
pub use image::{ChannelOrder, Image};
pub use meshes::Mesh;
pub use scene::{EnvelopeDot, HandleMove, Scene, axis_labels};
