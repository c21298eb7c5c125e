//! What the renderer draws, as plain data, and the geometry built from it.
//!
//! No GPU types here: the UI fills a [`Scene`], [`Mesh::build`] turns it into triangles and lines
//! in the base frame (cm, z up), and the camera maths ([`Camera`]) is shared with click picking.
//! All of it runs and is tested on the host.

use std::rc::Rc;

use bytemuck::{Pod, Zeroable};
use ik_core::kinematics::forward::{Chain, Frame};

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
        let e = camera.eye();
        let (_, r, u) = camera.basis();
        Self {
            view_proj: camera.view_proj(aspect),
            eye: [e[0], e[1], e[2], 1.0],
            light,
            right: [r[0], r[1], r[2], DOT_HALF],
            up: [u[0], u[1], u[2], 0.0],
        }
    }
}

/// A vertex whose normal has this z is a corner of a camera-facing dot: x and y say which corner
/// (±1 along the camera's right and up), and the vertex shader moves it there. Camera-independent
/// geometry, so the envelope's cloud is uploaded once, not every frame.
pub const DOT_MARKER: f32 = 2.0;

/// An orbit camera around a focus point, z up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Azimuth of the eye around the focus (rad), 0 on +x.
    pub yaw: f32,
    /// Elevation of the eye above the focus (rad).
    pub pitch: f32,
    /// Eye–focus distance (cm).
    pub distance: f32,
    /// The point the camera looks at (cm).
    pub focus: [f32; 3],
}

/// Vertical field of view (rad).
const FOV_Y: f32 = 0.75;
const NEAR: f32 = 2.0;
const FAR: f32 = 600.0;
/// Elevation limits, short of the poles so that `look_at` never degenerates.
const PITCH_MIN: f32 = -0.2;
const PITCH_MAX: f32 = 1.55;
const DISTANCE_MIN: f32 = 25.0;
const DISTANCE_MAX: f32 = 300.0;

/// The named views the page's buttons offer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// Three-quarter view from the front left: the opening view.
    Home,
    /// From the front (+x), looking back at the arm.
    Front,
    /// From the side (−y): the arm's profile, x to the right.
    Side,
    /// From above.
    Top,
}

impl Camera {
    /// The camera for a named view.
    #[must_use]
    pub fn preset(view: View) -> Self {
        let (yaw, pitch, distance) = match view {
            View::Home => (-0.9, 0.45, 82.0),
            View::Front => (0.0, 0.12, 90.0),
            View::Side => (-core::f32::consts::FRAC_PI_2, 0.12, 90.0),
            View::Top => (-core::f32::consts::FRAC_PI_2, PITCH_MAX, 105.0),
        };
        Self {
            yaw,
            pitch,
            distance,
            focus: [12.0, 0.0, 12.0],
        }
    }

    /// Turns the camera by `d_yaw`, `d_pitch` (rad), keeping the elevation in range.
    pub fn orbit(&mut self, d_yaw: f32, d_pitch: f32) {
        self.yaw = (self.yaw + d_yaw) % core::f32::consts::TAU;
        self.pitch = (self.pitch + d_pitch).clamp(PITCH_MIN, PITCH_MAX);
    }

    /// Moves the eye closer (`factor` < 1) or further, within range.
    pub fn zoom(&mut self, factor: f32) {
        self.distance = (self.distance * factor).clamp(DISTANCE_MIN, DISTANCE_MAX);
    }

    /// Slides the focus in the view plane by a fraction of the distance (right, up).
    pub fn pan(&mut self, right: f32, up: f32) {
        let (_, s, u) = self.basis();
        let d = self.distance;
        for k in 0..3 {
            self.focus[k] += d * (right * s[k] + up * u[k]);
        }
        self.focus[2] = self.focus[2].clamp(-20.0, 80.0);
    }

    /// The eye position (cm).
    #[must_use]
    pub fn eye(&self) -> [f32; 3] {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        let f = self.focus;
        let d = self.distance;
        [f[0] + d * cp * cy, f[1] + d * cp * sy, f[2] + d * sp]
    }

    /// Forward, right and up unit vectors.
    fn basis(&self) -> ([f32; 3], [f32; 3], [f32; 3]) {
        let eye = self.eye();
        let forward = normalize(sub(self.focus, eye));
        let right = normalize(cross(forward, [0.0, 0.0, 1.0]));
        let up = cross(right, forward);
        (forward, right, up)
    }

    /// Projection × view for a viewport of `aspect` = width / height, depth 0..1 (wgpu's clip
    /// space), column-major.
    #[must_use]
    pub fn view_proj(&self, aspect: f32) -> [[f32; 4]; 4] {
        let eye = self.eye();
        let (f, s, u) = self.basis();
        let view = [
            [s[0], u[0], -f[0], 0.0],
            [s[1], u[1], -f[1], 0.0],
            [s[2], u[2], -f[2], 0.0],
            [-dot(s, eye), -dot(u, eye), dot(f, eye), 1.0],
        ];
        // Right-handed perspective onto depth 0..1.
        let t = 1.0 / (FOV_Y * 0.5).tan();
        let proj = [
            [t / aspect, 0.0, 0.0, 0.0],
            [0.0, t, 0.0, 0.0],
            [0.0, 0.0, FAR / (NEAR - FAR), -1.0],
            [0.0, 0.0, NEAR * FAR / (NEAR - FAR), 0.0],
        ];
        mul(&proj, &view)
    }

    /// Where `point` (cm) appears in a viewport of `aspect`: −1..1 across and up (the inverse of
    /// picking); `None` when it lies behind the eye or outside the depth range.
    #[must_use]
    pub fn to_viewport(&self, point: [f32; 3], aspect: f32) -> Option<[f32; 2]> {
        let m = self.view_proj(aspect);
        let v: [f32; 4] = core::array::from_fn(|row| {
            m[0][row] * point[0] + m[1][row] * point[1] + m[2][row] * point[2] + m[3][row]
        });
        if v[3] <= 1e-6 {
            return None;
        }
        let depth = v[2] / v[3];
        (0.0..=1.0)
            .contains(&depth)
            .then(|| [v[0] / v[3], v[1] / v[3]])
    }

    /// Where the ray through a viewport point meets the horizontal plane `z = height` (cm).
    /// `ndc` is the point in −1..1 across and up; `None` when the ray misses the plane (points
    /// away from it or runs parallel).
    #[must_use]
    pub fn pick_on_plane(&self, ndc: [f32; 2], aspect: f32, height: f32) -> Option<[f32; 3]> {
        self.pick(ndc, aspect, [0.0, 0.0, height], [0.0, 0.0, 1.0])
    }

    /// Where the ray through a viewport point meets the vertical plane through the base axis at
    /// azimuth `yaw` (rad): the plane the arm moves in when it reaches that way.
    #[must_use]
    pub fn pick_on_vertical(&self, ndc: [f32; 2], aspect: f32, yaw: f32) -> Option<[f32; 3]> {
        let (s, c) = yaw.sin_cos();
        self.pick(ndc, aspect, [0.0; 3], [-s, c, 0.0])
    }

    /// Where the ray through `ndc` meets the plane through `point` with normal `normal`.
    fn pick(
        &self,
        ndc: [f32; 2],
        aspect: f32,
        point: [f32; 3],
        normal: [f32; 3],
    ) -> Option<[f32; 3]> {
        let eye = self.eye();
        let (f, s, u) = self.basis();
        let t = (FOV_Y * 0.5).tan();
        let dir: [f32; 3] =
            core::array::from_fn(|k| f[k] + s[k] * ndc[0] * t * aspect + u[k] * ndc[1] * t);
        let facing = dot(dir, normal);
        if facing.abs() < 1e-6 {
            return None;
        }
        let along = dot(sub(point, eye), normal) / facing;
        (along > 0.0).then(|| core::array::from_fn(|k| eye[k] + along * dir[k]))
    }
}

/// Everything one frame shows. The UI fills it; the renderer only reads it.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The displayed pose's frames, from ik-core's forward kinematics.
    pub chain: Chain,
    /// Wrist roll of the displayed pose (rad).
    pub wrist_roll: f32,
    /// Gripper opening, 0 closed to 1 open.
    pub gripper_open: f32,
    /// The target (cm), if there is one to show.
    pub target: Option<[f32; 3]>,
    /// Whether the target is reachable (green) or not (red).
    pub reachable: bool,
    /// Where the arm is heading, drawn as a faint skeleton while it moves.
    pub ghost: Option<Chain>,
    /// The pose a connected device reports, drawn as a violet skeleton.
    pub device: Option<Chain>,
    /// Recent tip positions, oldest first (cm).
    pub trail: Vec<[f32; 3]>,
    /// The reachable envelope's rim as dots; empty when it is hidden. Shared, not copied, from
    /// frame to frame.
    pub envelope: Rc<[EnvelopeDot]>,
    /// The camera.
    pub camera: Camera,
}

/// One dot of the envelope's point cloud.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvelopeDot {
    /// Where (cm).
    pub position: [f32; 3],
    /// Linear RGBA.
    pub color: [f32; 4],
}

/// Half the side of an envelope dot (cm).
const DOT_HALF: f32 = 0.32;

/// The numbers along the table's axes: where each sits (cm, on the table) and its text. Every
/// 10 cm along x and y within the table, and the axis names past the ends.
#[must_use]
pub fn axis_labels() -> Vec<([f32; 3], String)> {
    let mut labels = Vec::new();
    let z = 0.05;
    for x in (-(X_BACK as i32) + 10..=(X_FRONT as i32) - 10).step_by(10) {
        if x != 0 {
            labels.push(([x as f32, -1.5, z], x.to_string()));
        }
    }
    for y in (-(Y_HALF as i32) + 10..=(Y_HALF as i32) - 10).step_by(10) {
        if y != 0 {
            labels.push(([-1.5, y as f32, z], y.to_string()));
        }
    }
    labels.push(([X_FRONT + 3.0, 0.0, z], "x (cm)".to_owned()));
    labels.push(([0.0, Y_HALF + 3.0, z], "y (cm)".to_owned()));
    labels
}

/// Triangles and lines, ready to upload.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Triangle list, lit.
    pub triangles: Vec<Vertex>,
    /// Line list, unlit.
    pub lines: Vec<Vertex>,
}

/// An sRGB colour (`0xRRGGBB`) with alpha, as linear RGBA for the shader (which writes to an sRGB
/// target).
#[must_use]
pub fn srgb(hex: u32, alpha: f32) -> [f32; 4] {
    let channel = |shift: u32| {
        let c = ((hex >> shift) & 0xff) as f32 / 255.0;
        // The sRGB transfer function (IEC 61966-2-1).
        if c <= 0.040_45 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    [channel(16), channel(8), channel(0), alpha]
}

/// The table's extent (cm): x from −X_BACK to X_FRONT, y ±Y_HALF.
const X_BACK: f32 = 30.0;
const X_FRONT: f32 = 50.0;
const Y_HALF: f32 = 40.0;

/// Link cross-section half sizes (cm).
const LINK_HALF: [f32; 2] = [1.5, 1.2];
const JOINT_RADIUS: f32 = 2.0;
const JOINT_HALF_LENGTH: f32 = 2.1;
/// Length of the gripper at the end of the hand (cm).
const GRIPPER_LENGTH: f32 = 4.0;

impl Mesh {
    /// The geometry for a scene: [`Mesh::scenery`] and [`Mesh::moving`] together.
    #[must_use]
    pub fn build(scene: &Scene) -> Self {
        let mut mesh = Self::scenery(&scene.envelope);
        let moving = Self::moving(scene);
        mesh.triangles.extend_from_slice(&moving.triangles);
        mesh.lines.extend_from_slice(&moving.lines);
        mesh
    }

    /// What changes only with the arm or the pitch policy: the table, its grid and the envelope's
    /// dots. The renderer uploads it when `envelope` is a different list.
    #[must_use]
    pub fn scenery(envelope: &[EnvelopeDot]) -> Self {
        let mut mesh = Self::default();
        mesh.table();
        mesh.dots(envelope);
        mesh
    }

    /// What changes from frame to frame: the arm, the ghosts, the trail and the target.
    #[must_use]
    pub fn moving(scene: &Scene) -> Self {
        let mut mesh = Self::default();
        mesh.arm(&scene.chain, scene.wrist_roll, scene.gripper_open);
        if let Some(ghost) = &scene.ghost {
            mesh.skeleton(ghost, srgb(0x0d9488, 0.6));
        }
        if let Some(device) = &scene.device {
            mesh.skeleton(device, srgb(0x7c3aed, 0.9));
        }
        let trail = srgb(0xf59e0b, 0.9);
        for pair in scene.trail.windows(2) {
            mesh.line(pair[0], pair[1], trail);
        }
        if let Some(t) = scene.target {
            let color = if scene.reachable {
                srgb(0x16a34a, 1.0)
            } else {
                srgb(0xdc2626, 1.0)
            };
            mesh.sphere(t, 1.1, color);
            // A plumb line to the table and a cross where it lands, so the height reads.
            let foot = [t[0], t[1], 0.03];
            mesh.line(foot, t, color);
            mesh.line([t[0] - 2.0, t[1], 0.03], [t[0] + 2.0, t[1], 0.03], color);
            mesh.line([t[0], t[1] - 2.0, 0.03], [t[0], t[1] + 2.0, 0.03], color);
        }
        mesh
    }

    fn table(&mut self) {
        let top = srgb(0xeef2f6, 1.0);
        let up = [0.0, 0.0, 1.0];
        let corners = [
            [-X_BACK, -Y_HALF, 0.0],
            [X_FRONT, -Y_HALF, 0.0],
            [X_FRONT, Y_HALF, 0.0],
            [-X_BACK, Y_HALF, 0.0],
        ];
        for i in [0, 1, 2, 0, 2, 3] {
            self.triangles.push(Vertex {
                position: corners[i],
                normal: up,
                color: top,
            });
        }
        // A centimetre grid, every tenth line darker; the x and y axes in colour.
        let minor = srgb(0xd5dde6, 1.0);
        let major = srgb(0x9aa8b8, 1.0);
        let z = 0.02;
        for x in -(X_BACK as i32)..=(X_FRONT as i32) {
            let c = if x % 10 == 0 { major } else { minor };
            let x = x as f32;
            self.line([x, -Y_HALF, z], [x, Y_HALF, z], c);
        }
        for y in -(Y_HALF as i32)..=(Y_HALF as i32) {
            let c = if y % 10 == 0 { major } else { minor };
            let y = y as f32;
            self.line([-X_BACK, y, z], [X_FRONT, y, z], c);
        }
        let z = 0.04;
        self.line([0.0, 0.0, z], [X_FRONT, 0.0, z], srgb(0xdc2626, 1.0));
        self.line([0.0, 0.0, z], [0.0, Y_HALF, z], srgb(0x16a34a, 1.0));
    }

    fn arm(&mut self, chain: &Chain, roll: f32, open: f32) {
        let body = srgb(0x334155, 1.0);
        let link = srgb(0xf8fafc, 1.0);
        let joint = srgb(0x0d9488, 1.0);
        let base = chain.base;
        // A round foot on the table and a turret that turns with the base yaw.
        self.cylinder([0.0, 0.0, 1.0], [0.0, 0.0, 1.0], 6.5, 1.0, body);
        let shoulder_z = chain.shoulder.origin[2];
        self.cuboid(
            [0.0, 0.0, (2.0 + shoulder_z) * 0.5],
            [base.x_axis, base.y_axis, base.z_axis],
            [2.6, 2.6, (shoulder_z - 2.0) * 0.5],
            body,
        );
        let hand_length = length(sub(chain.tool.origin, chain.wrist.origin));
        let links = [
            (
                chain.shoulder,
                length(sub(chain.elbow.origin, chain.shoulder.origin)),
            ),
            (
                chain.elbow,
                length(sub(chain.wrist.origin, chain.elbow.origin)),
            ),
            (chain.wrist, (hand_length - GRIPPER_LENGTH).max(0.5)),
        ];
        for (frame, len) in links {
            let centre = along(frame.origin, frame.x_axis, len * 0.5);
            self.cuboid(
                centre,
                [frame.x_axis, frame.y_axis, frame.z_axis],
                [len * 0.5, LINK_HALF[0], LINK_HALF[1]],
                link,
            );
        }
        for frame in [chain.shoulder, chain.elbow, chain.wrist] {
            self.cylinder(
                frame.origin,
                frame.y_axis,
                JOINT_RADIUS,
                JOINT_HALF_LENGTH,
                joint,
            );
        }
        self.gripper(&chain.wrist.rolled(roll), hand_length, open, body);
    }

    /// A palm across the hand and two fingers reaching the tool tip, opened along the rolled
    /// frame's y axis.
    fn gripper(&mut self, hand: &Frame, hand_length: f32, open: f32, color: [f32; 4]) {
        let axes = [hand.x_axis, hand.y_axis, hand.z_axis];
        let palm_at = hand_length - GRIPPER_LENGTH;
        let gap = 0.5 + 1.5 * open.clamp(0.0, 1.0);
        self.cuboid(
            along(hand.origin, hand.x_axis, palm_at),
            axes,
            [0.4, gap + 0.5, 1.0],
            color,
        );
        for side in [-1.0, 1.0] {
            let root = along(hand.origin, hand.x_axis, palm_at + GRIPPER_LENGTH * 0.5);
            let centre = along(root, hand.y_axis, side * gap);
            self.cuboid(centre, axes, [GRIPPER_LENGTH * 0.5, 0.3, 0.8], color);
        }
    }

    /// Unlit squares facing the camera, one per dot: six vertices at the dot's centre, each
    /// marked with its corner ([`DOT_MARKER`]); the vertex shader spreads them.
    fn dots(&mut self, dots: &[EnvelopeDot]) {
        self.triangles.reserve(dots.len() * 6);
        // Counter-clockwise as seen from the camera: (−,−), (+,−), (+,+) and (−,−), (+,+), (−,+).
        const CORNERS: [[f32; 2]; 6] = [
            [-1.0, -1.0],
            [1.0, -1.0],
            [1.0, 1.0],
            [-1.0, -1.0],
            [1.0, 1.0],
            [-1.0, 1.0],
        ];
        for dot in dots {
            for [sr, su] in CORNERS {
                self.triangles.push(Vertex {
                    position: dot.position,
                    normal: [sr, su, DOT_MARKER],
                    color: dot.color,
                });
            }
        }
    }

    fn skeleton(&mut self, chain: &Chain, color: [f32; 4]) {
        let points = [
            chain.base.origin,
            chain.shoulder.origin,
            chain.elbow.origin,
            chain.wrist.origin,
            chain.tool.origin,
        ];
        for pair in points.windows(2) {
            self.line(pair[0], pair[1], color);
        }
    }

    fn line(&mut self, a: [f32; 3], b: [f32; 3], color: [f32; 4]) {
        for position in [a, b] {
            self.lines.push(Vertex {
                position,
                normal: [0.0; 3],
                color,
            });
        }
    }

    fn quad(&mut self, corners: [[f32; 3]; 4], normal: [f32; 3], color: [f32; 4]) {
        for i in [0, 1, 2, 0, 2, 3] {
            self.triangles.push(Vertex {
                position: corners[i],
                normal,
                color,
            });
        }
    }

    /// A box centred at `centre` with edges along `axes` (unit, right-handed) and half sizes
    /// `half`.
    fn cuboid(&mut self, centre: [f32; 3], axes: [[f32; 3]; 3], half: [f32; 3], color: [f32; 4]) {
        let corner = |sx: f32, sy: f32, sz: f32| -> [f32; 3] {
            core::array::from_fn(|k| {
                centre[k]
                    + sx * half[0] * axes[0][k]
                    + sy * half[1] * axes[1][k]
                    + sz * half[2] * axes[2][k]
            })
        };
        for (a, sign) in [
            (0, 1.0),
            (0, -1.0),
            (1, 1.0),
            (1, -1.0),
            (2, 1.0),
            (2, -1.0),
        ] {
            let b = (a + 1) % 3;
            let c = (a + 2) % 3;
            let mut s = [0.0f32; 3];
            let point = |u: f32, v: f32, s: &mut [f32; 3]| {
                s[a] = sign;
                s[b] = u;
                s[c] = v;
                corner(s[0], s[1], s[2])
            };
            // Counter-clockwise seen from outside: b × c = a, so (u, v) turns that way for +a.
            let mut corners = [
                point(-1.0, -1.0, &mut s),
                point(1.0, -1.0, &mut s),
                point(1.0, 1.0, &mut s),
                point(-1.0, 1.0, &mut s),
            ];
            if sign < 0.0 {
                corners.reverse();
            }
            let normal = axes[a].map(|v| v * sign);
            self.quad(corners, normal, color);
        }
    }

    /// A capped cylinder centred at `centre` along the unit `axis`.
    fn cylinder(
        &mut self,
        centre: [f32; 3],
        axis: [f32; 3],
        radius: f32,
        half_length: f32,
        color: [f32; 4],
    ) {
        const SEGMENTS: usize = 20;
        let helper = if axis[2].abs() < 0.9 {
            [0.0, 0.0, 1.0]
        } else {
            [1.0, 0.0, 0.0]
        };
        let e1 = normalize(cross(axis, helper));
        let e2 = cross(axis, e1);
        let top = along(centre, axis, half_length);
        let bottom = along(centre, axis, -half_length);
        let rim = |i: usize| {
            let a = i as f32 * core::f32::consts::TAU / SEGMENTS as f32;
            let (s, c) = a.sin_cos();
            let n: [f32; 3] = core::array::from_fn(|k| c * e1[k] + s * e2[k]);
            n
        };
        let vertex = |position, normal| Vertex {
            position,
            normal,
            color,
        };
        let down = axis.map(|v| -v);
        for i in 0..SEGMENTS {
            let n0 = rim(i);
            let n1 = rim(i + 1);
            let p = |base: [f32; 3], n: [f32; 3]| along(base, n, radius);
            let (b0, b1, t0, t1) = (p(bottom, n0), p(bottom, n1), p(top, n0), p(top, n1));
            self.triangles.extend([
                vertex(b0, n0),
                vertex(b1, n1),
                vertex(t1, n1),
                vertex(b0, n0),
                vertex(t1, n1),
                vertex(t0, n0),
                vertex(top, axis),
                vertex(t0, axis),
                vertex(t1, axis),
                vertex(bottom, down),
                vertex(b1, down),
                vertex(b0, down),
            ]);
        }
    }

    fn sphere(&mut self, centre: [f32; 3], radius: f32, color: [f32; 4]) {
        const RINGS: usize = 10;
        const SEGMENTS: usize = 16;
        let point = |ring: usize, seg: usize| -> [f32; 3] {
            let theta = ring as f32 * core::f32::consts::PI / RINGS as f32;
            let phi = seg as f32 * core::f32::consts::TAU / SEGMENTS as f32;
            let (st, ct) = theta.sin_cos();
            let (sp, cp) = phi.sin_cos();
            [st * cp, st * sp, ct]
        };
        let vertex = |n: [f32; 3]| Vertex {
            position: along(centre, n, radius),
            normal: n,
            color,
        };
        for r in 0..RINGS {
            for s in 0..SEGMENTS {
                let (a, b, c, d) = (
                    point(r, s),
                    point(r + 1, s),
                    point(r + 1, s + 1),
                    point(r, s + 1),
                );
                self.triangles.extend([
                    vertex(a),
                    vertex(b),
                    vertex(c),
                    vertex(a),
                    vertex(c),
                    vertex(d),
                ]);
            }
        }
    }
}

fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn length(a: [f32; 3]) -> f32 {
    dot(a, a).sqrt()
}

fn normalize(a: [f32; 3]) -> [f32; 3] {
    let l = length(a);
    if l > 0.0 { a.map(|v| v / l) } else { a }
}

fn along(p: [f32; 3], dir: [f32; 3], distance: f32) -> [f32; 3] {
    core::array::from_fn(|k| p[k] + distance * dir[k])
}

/// `a × b` for column-major 4×4 matrices.
fn mul(a: &[[f32; 4]; 4], b: &[[f32; 4]; 4]) -> [[f32; 4]; 4] {
    core::array::from_fn(|col| {
        core::array::from_fn(|row| (0..4).map(|k| a[k][row] * b[col][k]).sum())
    })
}

/// `m × [p, 1]`, divided by w.
#[cfg(test)]
fn project(m: &[[f32; 4]; 4], p: [f32; 3]) -> [f32; 3] {
    let v: [f32; 4] = core::array::from_fn(|row| {
        m[0][row] * p[0] + m[1][row] * p[1] + m[2][row] * p[2] + m[3][row]
    });
    [v[0] / v[3], v[1] / v[3], v[2] / v[3]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use ik_core::{Arm, Joints};

    #[test]
    fn focus_projects_to_the_centre_inside_the_depth_range() {
        for view in [View::Home, View::Front, View::Side, View::Top] {
            let cam = Camera::preset(view);
            let p = project(&cam.view_proj(1.5), cam.focus);
            assert!(p[0].abs() < 1e-4 && p[1].abs() < 1e-4, "{view:?}: {p:?}");
            assert!(p[2] > 0.0 && p[2] < 1.0, "{view:?}: depth {}", p[2]);
        }
    }

    #[test]
    fn labels_project_where_picking_finds_them() {
        let labels = axis_labels();
        assert!(labels.iter().any(|(_, t)| t == "x (cm)"));
        assert!(labels.iter().any(|(p, t)| t == "40" && p[0] == 40.0));
        assert!(labels.iter().any(|(p, t)| t == "-30" && p[1] == -30.0));
        let aspect = 1.6;
        for view in [View::Home, View::Front, View::Top] {
            let cam = Camera::preset(view);
            for (point, text) in &labels {
                let Some(ndc) = cam.to_viewport(*point, aspect) else {
                    continue;
                };
                let back = cam.pick_on_plane(ndc, aspect, point[2]).unwrap();
                for k in 0..3 {
                    assert!(
                        (back[k] - point[k]).abs() < 0.05,
                        "{view:?} {text}: {back:?}"
                    );
                }
            }
        }
        // Behind the eye: no place on screen.
        let cam = Camera::preset(View::Front);
        let behind = cam.eye().map(|v| v * 2.0);
        assert!(cam.to_viewport(behind, aspect).is_none());
        assert_eq!(
            cam.to_viewport(cam.focus, aspect)
                .map(|p| p.map(|v| v.abs() < 1e-4)),
            Some([true, true])
        );
    }

    #[test]
    fn picking_inverts_projection() {
        let cam = Camera::preset(View::Home);
        let aspect = 1.6;
        let m = cam.view_proj(aspect);
        for point in [[20.0, 0.0, 5.0], [10.0, -15.0, 5.0], [30.0, 12.0, 5.0]] {
            let p = project(&m, point);
            let hit = cam.pick_on_plane([p[0], p[1]], aspect, 5.0).unwrap();
            for k in 0..3 {
                assert!((hit[k] - point[k]).abs() < 1e-2, "{hit:?} vs {point:?}");
            }
        }
        // Looking down, the bottom of the view never meets a plane high above the eye.
        assert!(cam.pick_on_plane([0.0, -1.0], aspect, 500.0).is_none());
    }

    #[test]
    fn picking_on_the_vertical_plane_inverts_projection() {
        let cam = Camera::preset(View::Home);
        let aspect = 1.6;
        let m = cam.view_proj(aspect);
        let yaw = 0.4_f32;
        let (s, c) = yaw.sin_cos();
        for (r, z) in [(20.0, 5.0), (30.0, 25.0), (10.0, 40.0)] {
            let point = [r * c, r * s, z];
            let p = project(&m, point);
            let hit = cam.pick_on_vertical([p[0], p[1]], aspect, yaw).unwrap();
            for k in 0..3 {
                assert!((hit[k] - point[k]).abs() < 1e-2, "{hit:?} vs {point:?}");
            }
        }
    }

    #[test]
    fn orbit_and_zoom_stay_in_range() {
        let mut cam = Camera::preset(View::Home);
        cam.orbit(0.0, 10.0);
        assert_eq!(cam.pitch, PITCH_MAX);
        cam.zoom(0.0);
        assert_eq!(cam.distance, DISTANCE_MIN);
        cam.pan(0.0, 10.0);
        assert!(cam.focus[2] <= 80.0);
    }

    #[test]
    fn mesh_follows_forward_kinematics() {
        let arm = Arm::paper();
        let joints = Joints::from_degrees([30.0, 60.0, -40.0, -60.0]);
        let chain = arm.forward(&joints);
        let scene = Scene {
            chain,
            wrist_roll: 0.0,
            gripper_open: 1.0,
            target: Some(chain.tip()),
            reachable: true,
            ghost: None,
            device: None,
            trail: vec![],
            envelope: Rc::from([]),
            camera: Camera::preset(View::Home),
        };
        let mesh = Mesh::build(&scene);
        assert_eq!(mesh.triangles.len() % 3, 0);
        assert_eq!(mesh.lines.len() % 2, 0);
        // Something reaches the tool tip (the fingers end there).
        let tip = chain.tip();
        let nearest = mesh
            .triangles
            .iter()
            .map(|v| length(sub(v.position, tip)))
            .fold(f32::INFINITY, f32::min);
        assert!(nearest < 1.5, "nearest vertex {nearest} cm from the tip");
        for v in &mesh.triangles {
            assert!((length(v.normal) - 1.0).abs() < 1e-3);
        }
    }

    #[test]
    fn cuboid_normals_point_outwards_and_winding_agrees() {
        let mut mesh = Mesh::default();
        let axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        mesh.cuboid([0.0; 3], axes, [1.0, 2.0, 3.0], [1.0; 4]);
        for tri in mesh.triangles.chunks(3) {
            let n = cross(
                sub(tri[1].position, tri[0].position),
                sub(tri[2].position, tri[0].position),
            );
            assert!(dot(n, tri[0].normal) > 0.0, "winding disagrees with normal");
            assert!(
                dot(tri[0].position, tri[0].normal) > 0.0,
                "normal points inwards"
            );
        }
    }

    /// Where the vertex shader puts a vertex (shader.wgsl's `vs_main`, written again here).
    fn placed(v: &Vertex, g: &Globals) -> [f32; 3] {
        if v.normal[2] > 1.5 {
            core::array::from_fn(|k| {
                v.position[k] + (v.normal[0] * g.right[k] + v.normal[1] * g.up[k]) * g.right[3]
            })
        } else {
            v.position
        }
    }

    #[test]
    fn envelope_dots_face_the_camera() {
        let dots = [
            EnvelopeDot {
                position: [20.0, 5.0, 10.0],
                color: [0.1, 0.2, 0.3, 1.0],
            },
            EnvelopeDot {
                position: [-10.0, -20.0, 30.0],
                color: [0.4, 0.5, 0.6, 1.0],
            },
        ];
        let mut mesh = Mesh::default();
        mesh.dots(&dots);
        assert_eq!(mesh.triangles.len(), 12);
        for view in [View::Home, View::Top, View::Side] {
            let camera = Camera::preset(view);
            let g = Globals::new(&camera, 1.5, [0.0; 4]);
            let eye = camera.eye();
            for (tri, d) in mesh.triangles.chunks(3).zip([0, 0, 1, 1]) {
                let p: Vec<[f32; 3]> = tri.iter().map(|v| placed(v, &g)).collect();
                let n = cross(sub(p[1], p[0]), sub(p[2], p[0]));
                // Front faces (counter-clockwise) towards the eye, so back-face culling keeps
                // them, and square to the view direction.
                assert!(dot(n, sub(eye, dots[d].position)) > 0.0, "{view:?}");
                assert!(dot(normalize(n), camera.basis().0) < -0.999, "{view:?}");
                for (v, q) in tri.iter().zip(&p) {
                    assert_eq!(v.normal[2], DOT_MARKER, "dots are marked (and so unlit)");
                    assert_eq!(v.color, dots[d].color);
                    let off = length(sub(*q, dots[d].position));
                    assert!((off - DOT_HALF * 2f32.sqrt()).abs() < 1e-4, "{off}");
                }
            }
        }
        // The scenery holds the dots; the moving part never does.
        let scenery = Mesh::scenery(&dots);
        assert_eq!(
            scenery
                .triangles
                .iter()
                .filter(|v| v.normal[2] == DOT_MARKER)
                .count(),
            12
        );
    }

    #[test]
    fn srgb_ends() {
        assert_eq!(srgb(0x000000, 1.0), [0.0, 0.0, 0.0, 1.0]);
        let white = srgb(0xffffff, 0.5);
        assert!((white[0] - 1.0).abs() < 1e-6 && white[3] == 0.5);
    }
}
