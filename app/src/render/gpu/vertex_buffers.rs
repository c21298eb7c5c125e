//! The vertex buffers a frame draws from, each holding one [`Mesh`] (its triangles, then its
//! lines) and growing when a mesh outgrows it.
//!
//! Three are kept: the moving part ([`Mesh::moving`]: the arm, ghosts, trail and target), written
//! every frame; the scenery ([`Mesh::scenery`]: the table, its grid and the envelope's dots),
//! written only when the scene brings a different envelope list; and a planned program's path
//! ([`Mesh::path`]), written only when the scene brings a different plan. Both lists are shared
//! (`Rc`, `Arc`), so "different" is a pointer comparison, not a walk over thousands of points.

use std::rc::Rc;
use std::sync::Arc;

use crate::render::EnvelopeDot;
use crate::render::meshes::Mesh;
use crate::render::shader::Vertex;

/// The first size of each buffer (bytes); doubled as often as a mesh needs.
const INITIAL_SIZE: u64 = 64 * 1024;

/// How many vertices of each kind a buffer holds: triangles first, then lines.
#[derive(Clone, Copy, Default)]
pub(super) struct Drawn {
    /// Triangle-list vertices, from the start of the buffer.
    pub triangles: u32,
    /// Line-list vertices, right after the triangles.
    pub lines: u32,
}

/// A vertex buffer and what it holds.
pub(super) struct MeshBuffer {
    /// Vertices, triangles first.
    pub buffer: wgpu::Buffer,
    /// What [`Self::write`] last put there.
    pub drawn: Drawn,
}

impl MeshBuffer {
    /// An empty buffer.
    pub fn new(device: &wgpu::Device) -> Self {
        Self {
            buffer: vertex_buffer(device, INITIAL_SIZE),
            drawn: Drawn::default(),
        }
    }

    /// Writes `mesh` (triangles, then lines) for the next submission, growing the buffer first
    /// when it is too small.
    pub fn write(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, mesh: &Mesh) {
        let needed = ((mesh.triangles.len() + mesh.lines.len()) * size_of::<Vertex>()) as u64;
        if needed > self.buffer.size() {
            self.buffer = vertex_buffer(device, needed.next_power_of_two());
        }
        let triangle_bytes = (mesh.triangles.len() * size_of::<Vertex>()) as u64;
        if !mesh.triangles.is_empty() {
            queue.write_buffer(&self.buffer, 0, bytemuck::cast_slice(&mesh.triangles));
        }
        if !mesh.lines.is_empty() {
            queue.write_buffer(
                &self.buffer,
                triangle_bytes,
                bytemuck::cast_slice(&mesh.lines),
            );
        }
        self.drawn = Drawn {
            triangles: mesh.triangles.len() as u32,
            lines: mesh.lines.len() as u32,
        };
    }
}

/// The scenery's buffer and the envelope list it was built from.
pub(super) struct SceneryBuffer {
    /// The table, grid and dots.
    pub mesh: MeshBuffer,
    /// `None` until first written.
    envelope: Option<Rc<[EnvelopeDot]>>,
}

impl SceneryBuffer {
    /// An empty buffer that the first [`Self::update`] fills.
    pub fn new(device: &wgpu::Device) -> Self {
        Self {
            mesh: MeshBuffer::new(device),
            envelope: None,
        }
    }

    /// Rebuilds and writes the scenery when `envelope` is not the list already on the GPU.
    pub fn update(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        envelope: &Rc<[EnvelopeDot]>,
    ) {
        let same = self
            .envelope
            .as_ref()
            .is_some_and(|e| Rc::ptr_eq(e, envelope));
        if !same {
            self.mesh.write(device, queue, &Mesh::scenery(envelope));
            self.envelope = Some(Rc::clone(envelope));
        }
    }
}

/// A planned program's path and the list it was built from.
pub(super) struct PathBuffer {
    /// The path's lines; none drawn while nothing is planned.
    pub mesh: MeshBuffer,
    /// The path on the GPU, `None` while none is.
    path: Option<Arc<[[f32; 3]]>>,
}

impl PathBuffer {
    /// An empty buffer.
    pub fn new(device: &wgpu::Device) -> Self {
        Self {
            mesh: MeshBuffer::new(device),
            path: None,
        }
    }

    /// Writes `path`'s lines when it is not the list already on the GPU; `None` draws none.
    pub fn update(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        path: Option<&Arc<[[f32; 3]]>>,
    ) {
        let same = match (&self.path, path) {
            (Some(on_gpu), Some(path)) => Arc::ptr_eq(on_gpu, path),
            (None, None) => true,
            _ => false,
        };
        if same {
            return;
        }
        match path {
            Some(points) => self.mesh.write(device, queue, &Mesh::path(points)),
            None => self.mesh.drawn = Drawn::default(),
        }
        self.path = path.cloned();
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
