//! The 3D view: a [`Scene`] (plain data the UI fills) drawn by a `Renderer` that owns wgpu.
//!
//! [`scene`] is plain Rust (camera maths, picking, the arm's geometry from ik-core's forward
//! kinematics) and is tested on the host. The wgpu half (`gpu`: instance, surface, device,
//! pipelines, surface-loss recovery, offscreen rendering and readback) exists only in the wasm
//! build, so host builds never compile wgpu. [`image`] unpacks a readback into an [`Image`];
//! [`reference`] is the fixed scene the browser tests compare with stored images, and the
//! `renderReference` hook they call. Nothing here knows about Leptos.

pub mod image;
pub mod reference;
pub mod scene;

#[cfg(target_arch = "wasm32")]
mod gpu;

#[cfg(target_arch = "wasm32")]
pub use gpu::{Backend, Readback, RenderError, Renderer};
pub use image::{ChannelOrder, Image};
pub use scene::{Camera, EnvelopeDot, Mesh, Scene, View, axis_labels};
