//! The Rust half of `shader.wgsl`: what the shader reads, byte for byte.
//!
//! [`Vertex`] is one entry of a vertex buffer (the `VertexIn` struct), [`Globals`] the per-frame
//! uniforms (the `Globals` struct), and [`DOT_MARKER`] how a vertex says it is the corner of an
//! envelope dot that `vs_main` spreads to face the camera. Both structs are `#[repr(C)]` and
//! [`Pod`], uploaded with `bytemuck` as they are. Plain Rust, tested on the host with the meshes.

use bytemuck::{Pod, Zeroable};

use super::camera::Camera;

/// One vertex: position (cm), normal (zero for unlit lines) and linear RGBA colour.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct Vertex {
    /// Position in the base frame (cm).
    pub position: [f32; 3],
    /// Unit normal, or zero for a line that is not lit.
    pub normal: [f32; 3],
    /// Linear RGBA.
    pub color: [f32; 4],
}

/// The per-frame uniforms, laid out as the WGSL `Globals` struct (std140-compatible: only
/// `mat4x4` and `vec4` members).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct Globals {
    /// Projection × view, column-major.
    pub view_proj: [[f32; 4]; 4],
    /// Camera position (cm), w unused.
    pub eye: [f32; 4],
    /// Direction towards the key light; w = 1 when the shader must encode sRGB itself.
    pub light: [f32; 4],
    /// The camera's right vector; w = the half side of an envelope dot (cm).
    pub right: [f32; 4],
    /// The camera's up vector, w unused.
    pub up: [f32; 4],
}

impl Globals {
    /// The uniforms for `camera` on a viewport of `aspect`, with the light's `w` flag.
    #[must_use]
    pub fn new(camera: &Camera, aspect: f32, light: [f32; 4]) -> Self {
        let basis = camera.basis();
        Self {
            view_proj: camera.view_proj(aspect).to_cols_array_2d(),
            eye: camera.eye().extend(1.0).to_array(),
            light,
            right: basis.right.extend(DOT_HALF).to_array(),
            up: basis.up.extend(0.0).to_array(),
        }
    }
}

/// A vertex whose normal has this z is a corner of a camera-facing dot: x and y say which corner
/// (±1 along the camera's right and up), and the vertex shader moves it there. Camera-independent
/// geometry, so the envelope's cloud is uploaded once, not every frame.
pub const DOT_MARKER: f32 = 2.0;

/// Half the side of an envelope dot (cm).
pub(super) const DOT_HALF: f32 = 0.32;
