//! The geometry: a [`Scene`] turned into lit triangles and unlit lines ([`Mesh`]), in the base
//! frame (cm, z up), ready to upload as [`Vertex`]es.
//!
//! The arm is drawn from the frames of ik-core's forward kinematics (the same maths the firmware
//! runs): a box along each link, a cylinder on each pitch axis, a gripper on the rolled wrist.
//! Around it the table and its grid, the envelope's dots, the skeletons of the ghost and device
//! poses, the tip's trail, a planned program's path ([`Mesh::path`]) and the target. The building blocks (box, cylinder, sphere, line) work
//! on glam vectors; a [`Frame`]'s axes become a [`Mat3`] whose columns are the box's edges.
//! Plain Rust, tested on the host.

use glam::{Mat3, Vec3};
use ik_core::kinematics::forward::{Chain, Frame};

use super::scene::{
    EnvelopeDot, HandleMove, Scene, TABLE_X_BACK, TABLE_X_FRONT, TABLE_Y_HALF, srgb,
};
use super::shader::{DOT_MARKER, Vertex};

/// Triangles and lines, ready to upload.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Triangle list, lit.
    pub triangles: Vec<Vertex>,
    /// Line list, unlit.
    pub lines: Vec<Vertex>,
}

/// Link cross-section half sizes (cm).
const LINK_HALF: [f32; 2] = [1.5, 1.2];
const JOINT_RADIUS: f32 = 2.0;
const JOINT_HALF_LENGTH: f32 = 2.1;
/// Length of the gripper at the end of the hand (cm).
const GRIPPER_LENGTH: f32 = 4.0;
/// Each jaw's half thickness across the opening (cm).
const JAW_HALF_THICKNESS: f32 = 0.3;
/// The colours of a program's planned path and of the tip's trail, as the view's key names them.
const PATH_COLOUR: u32 = 0x2563eb;
const TRAIL_COLOUR: u32 = 0xf59e0b;

/// How far each jaw's middle sits from the hand's axis (cm) at `open` (0 closed … 1 open): the
/// inner faces meet at 0.4 cm apart when closed and stand 3.4 cm apart wide open.
#[must_use]
pub fn jaw_offset(open: f32) -> f32 {
    let open = if open.is_finite() {
        open.clamp(0.0, 1.0)
    } else {
        0.5
    };
    0.5 + 1.5 * open
}

/// A frame's axes as the columns of a rotation: x along the link, y the pitch axis, z the third.
fn axes(frame: &Frame) -> Mat3 {
    Mat3::from_cols(frame.x_axis, frame.y_axis, frame.z_axis)
}

impl Mesh {
    /// The geometry for a scene: [`Mesh::scenery`], [`Mesh::path`] and [`Mesh::moving`]
    /// together.
    #[must_use]
    pub fn build(scene: &Scene) -> Self {
        let mut mesh = Self::scenery(&scene.envelope);
        let path = Self::path(scene.path.as_deref().unwrap_or_default());
        let moving = Self::moving(scene);
        for part in [path, moving] {
            mesh.triangles.extend_from_slice(&part.triangles);
            mesh.lines.extend_from_slice(&part.lines);
        }
        mesh
    }

    /// A planned program's tool-tip path: unlit lines from each point to the next. The renderer
    /// keeps it in a buffer of its own, written only when the plan changes; the tip's trail,
    /// drawn after it, covers it where the tip has been.
    #[must_use]
    pub fn path(points: &[[f32; 3]]) -> Self {
        let mut mesh = Self::default();
        mesh.lines.reserve(2 * points.len().saturating_sub(1));
        let colour = srgb(PATH_COLOUR, 1.0);
        for pair in points.windows(2) {
            mesh.line(Vec3::from(pair[0]), Vec3::from(pair[1]), colour);
        }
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
        let trail = srgb(TRAIL_COLOUR, 0.9);
        for pair in scene.trail.windows(2) {
            mesh.line(Vec3::from(pair[0]), Vec3::from(pair[1]), trail);
        }
        if let Some(target) = scene.target {
            let color = if scene.reachable {
                srgb(0x16a34a, 1.0)
            } else {
                srgb(0xdc2626, 1.0)
            };
            let target = Vec3::from(target);
            mesh.sphere(target, 1.1, color);
            // A plumb line to the table and a cross where it lands, so the height reads.
            let foot = target.with_z(0.03);
            mesh.line(foot, target, color);
            mesh.line(foot - 2.0 * Vec3::X, foot + 2.0 * Vec3::X, color);
            mesh.line(foot - 2.0 * Vec3::Y, foot + 2.0 * Vec3::Y, color);
            if let Some(moves) = scene.held {
                mesh.held_handle(target, moves, color);
            }
        }
        mesh
    }

    /// The held handle marked: a ring round the target on the plane it slides across, or the
    /// plumb line drawn on above it, the way it slides up and down.
    fn held_handle(&mut self, target: Vec3, moves: HandleMove, color: [f32; 4]) {
        const SEGMENTS: usize = 24;
        const RING_RADIUS: f32 = 2.5;
        const LINE_ABOVE: f32 = 6.0;
        match moves {
            HandleMove::Across => {
                let rim = |i: usize| {
                    let (s, c) = (i as f32 * core::f32::consts::TAU / SEGMENTS as f32).sin_cos();
                    target + RING_RADIUS * Vec3::new(c, s, 0.0)
                };
                for i in 0..SEGMENTS {
                    self.line(rim(i), rim(i + 1), color);
                }
            }
            HandleMove::Height => {
                self.line(target, target + LINE_ABOVE * Vec3::Z, color);
            }
        }
    }

    fn table(&mut self) {
        let top = srgb(0xeef2f6, 1.0);
        self.quad(
            [
                Vec3::new(-TABLE_X_BACK, -TABLE_Y_HALF, 0.0),
                Vec3::new(TABLE_X_FRONT, -TABLE_Y_HALF, 0.0),
                Vec3::new(TABLE_X_FRONT, TABLE_Y_HALF, 0.0),
                Vec3::new(-TABLE_X_BACK, TABLE_Y_HALF, 0.0),
            ],
            Vec3::Z,
            top,
        );
        // A centimetre grid, every tenth line darker; the x and y axes in colour.
        let minor = srgb(0xd5dde6, 1.0);
        let major = srgb(0x9aa8b8, 1.0);
        let z = 0.02;
        for x in -(TABLE_X_BACK as i32)..=(TABLE_X_FRONT as i32) {
            let c = if x % 10 == 0 { major } else { minor };
            let x = x as f32;
            self.line(
                Vec3::new(x, -TABLE_Y_HALF, z),
                Vec3::new(x, TABLE_Y_HALF, z),
                c,
            );
        }
        for y in -(TABLE_Y_HALF as i32)..=(TABLE_Y_HALF as i32) {
            let c = if y % 10 == 0 { major } else { minor };
            let y = y as f32;
            self.line(
                Vec3::new(-TABLE_X_BACK, y, z),
                Vec3::new(TABLE_X_FRONT, y, z),
                c,
            );
        }
        let axes_origin = Vec3::new(0.0, 0.0, 0.04);
        let x_end = axes_origin + TABLE_X_FRONT * Vec3::X;
        let y_end = axes_origin + TABLE_Y_HALF * Vec3::Y;
        self.line(axes_origin, x_end, srgb(0xdc2626, 1.0));
        self.line(axes_origin, y_end, srgb(0x16a34a, 1.0));
    }

    fn arm(&mut self, chain: &Chain, roll: f32, open: f32) {
        let body = srgb(0x334155, 1.0);
        let link = srgb(0xf8fafc, 1.0);
        let joint = srgb(0x0d9488, 1.0);
        // A round foot on the table and a turret that turns with the base yaw.
        self.cylinder(Vec3::Z, Vec3::Z, 6.5, 1.0, body);
        let shoulder_z = chain.shoulder.origin.z;
        self.cuboid(
            Vec3::new(0.0, 0.0, (2.0 + shoulder_z) * 0.5),
            axes(&chain.base),
            Vec3::new(2.6, 2.6, (shoulder_z - 2.0) * 0.5),
            body,
        );
        let hand_length = chain.tool.origin.distance(chain.wrist.origin);
        let links = [
            (
                chain.shoulder,
                chain.elbow.origin.distance(chain.shoulder.origin),
            ),
            (chain.elbow, chain.wrist.origin.distance(chain.elbow.origin)),
            (chain.wrist, (hand_length - GRIPPER_LENGTH).max(0.5)),
        ];
        for (frame, length) in links {
            let axes = axes(&frame);
            self.cuboid(
                frame.origin + axes.x_axis * (length * 0.5),
                axes,
                Vec3::new(length * 0.5, LINK_HALF[0], LINK_HALF[1]),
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

    /// A palm across the hand and two jaws reaching the tool tip, opened along the rolled
    /// frame's y axis: the wrist roll turns the plane the jaws close in (level at roll 0, as the
    /// paper's servo table has it), and `open` spreads them ([`jaw_offset`]).
    fn gripper(&mut self, hand: &Frame, hand_length: f32, open: f32, color: [f32; 4]) {
        let axes = axes(hand);
        let along_hand = |distance: f32| hand.origin + axes.x_axis * distance;
        let palm_at = hand_length - GRIPPER_LENGTH;
        let gap = jaw_offset(open);
        self.cuboid(
            along_hand(palm_at),
            axes,
            Vec3::new(0.4, gap + 0.5, 1.0),
            color,
        );
        for side in [-1.0, 1.0] {
            let root = along_hand(palm_at + GRIPPER_LENGTH * 0.5);
            let centre = root + axes.y_axis * (side * gap);
            let half = Vec3::new(GRIPPER_LENGTH * 0.5, JAW_HALF_THICKNESS, 0.8);
            self.cuboid(centre, axes, half, color);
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
        let points = chain.frames().map(|frame| frame.origin);
        for pair in points.windows(2) {
            self.line(pair[0], pair[1], color);
        }
    }

    fn line(&mut self, a: Vec3, b: Vec3, color: [f32; 4]) {
        for position in [a, b] {
            self.lines.push(Vertex {
                position: position.to_array(),
                normal: [0.0; 3],
                color,
            });
        }
    }

    /// Two triangles, counter-clockwise seen from the side `normal` points to when `corners` are.
    fn quad(&mut self, corners: [Vec3; 4], normal: Vec3, color: [f32; 4]) {
        for i in [0, 1, 2, 0, 2, 3] {
            self.triangles.push(Vertex {
                position: corners[i].to_array(),
                normal: normal.to_array(),
                color,
            });
        }
    }

    /// A box centred at `centre` with edges along the columns of `axes` (unit, right-handed) and
    /// half sizes `half` along them.
    fn cuboid(&mut self, centre: Vec3, axes: Mat3, half: Vec3, color: [f32; 4]) {
        // A corner from its signs (±1) along the three axes.
        let corner = |signs: Vec3| centre + axes * (signs * half);
        for (a, sign) in [
            (0, 1.0),
            (0, -1.0),
            (1, 1.0),
            (1, -1.0),
            (2, 1.0),
            (2, -1.0),
        ] {
            // The face at `sign` along axis `a`, spanned by the other two axes b and c.
            let b = (a + 1) % 3;
            let c = (a + 2) % 3;
            let point = |u: f32, v: f32| {
                let mut signs = Vec3::ZERO;
                signs[a] = sign;
                signs[b] = u;
                signs[c] = v;
                corner(signs)
            };
            // Counter-clockwise seen from outside: b × c = a, so (u, v) turns that way for +a.
            let mut corners = [
                point(-1.0, -1.0),
                point(1.0, -1.0),
                point(1.0, 1.0),
                point(-1.0, 1.0),
            ];
            if sign < 0.0 {
                corners.reverse();
            }
            self.quad(corners, axes.col(a) * sign, color);
        }
    }

    /// A capped cylinder centred at `centre` along the unit `axis`.
    fn cylinder(
        &mut self,
        centre: Vec3,
        axis: Vec3,
        radius: f32,
        half_length: f32,
        color: [f32; 4],
    ) {
        const SEGMENTS: usize = 20;
        // Two unit vectors square to the axis and to each other; the rim starts along `e1`.
        let helper = if axis.z.abs() < 0.9 { Vec3::Z } else { Vec3::X };
        let e1 = axis.cross(helper).normalize();
        let e2 = axis.cross(e1);
        let top = centre + axis * half_length;
        let bottom = centre - axis * half_length;
        let rim = |i: usize| {
            let a = i as f32 * core::f32::consts::TAU / SEGMENTS as f32;
            let (s, c) = a.sin_cos();
            c * e1 + s * e2
        };
        let vertex = |position: Vec3, normal: Vec3| Vertex {
            position: position.to_array(),
            normal: normal.to_array(),
            color,
        };
        let down = -axis;
        for i in 0..SEGMENTS {
            let n0 = rim(i);
            let n1 = rim(i + 1);
            let (b0, b1) = (bottom + n0 * radius, bottom + n1 * radius);
            let (t0, t1) = (top + n0 * radius, top + n1 * radius);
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

    fn sphere(&mut self, centre: Vec3, radius: f32, color: [f32; 4]) {
        const RINGS: usize = 10;
        const SEGMENTS: usize = 16;
        // The unit normal at a ring (from the top pole) and a segment (around z).
        let normal = |ring: usize, seg: usize| {
            let theta = ring as f32 * core::f32::consts::PI / RINGS as f32;
            let phi = seg as f32 * core::f32::consts::TAU / SEGMENTS as f32;
            let (st, ct) = theta.sin_cos();
            let (sp, cp) = phi.sin_cos();
            Vec3::new(st * cp, st * sp, ct)
        };
        let vertex = |n: Vec3| Vertex {
            position: (centre + n * radius).to_array(),
            normal: n.to_array(),
            color,
        };
        for r in 0..RINGS {
            for s in 0..SEGMENTS {
                let (a, b, c, d) = (
                    normal(r, s),
                    normal(r + 1, s),
                    normal(r + 1, s + 1),
                    normal(r, s + 1),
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

#[cfg(test)]
mod tests {
    use std::rc::Rc;

    use ik_core::{Arm, Joints};

    use super::*;
    use crate::render::shader::{DOT_HALF, Globals};
    use crate::render::{Camera, View};

    fn position(v: &Vertex) -> Vec3 {
        Vec3::from(v.position)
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
            held: None,
            ghost: None,
            device: None,
            trail: vec![],
            path: None,
            envelope: Rc::from([]),
            camera: Camera::preset(View::Home),
        };
        let mesh = Mesh::build(&scene);
        assert_eq!(mesh.triangles.len() % 3, 0);
        assert_eq!(mesh.lines.len() % 2, 0);
        // Something reaches the tool tip (the fingers end there).
        let tip = Vec3::from(chain.tip());
        let nearest = mesh
            .triangles
            .iter()
            .map(|v| position(v).distance(tip))
            .fold(f32::INFINITY, f32::min);
        assert!(nearest < 1.5, "nearest vertex {nearest} cm from the tip");
        for v in &mesh.triangles {
            assert!((Vec3::from(v.normal).length() - 1.0).abs() < 1e-3);
        }
    }

    #[test]
    fn a_held_handle_is_marked_the_way_it_moves() {
        let arm = Arm::paper();
        let chain = arm.forward(&arm.home.joints);
        let target = Vec3::new(20.0, 0.0, 10.0);
        let mut scene = Scene {
            chain,
            wrist_roll: 0.0,
            gripper_open: 1.0,
            target: Some(target.to_array()),
            reachable: true,
            held: None,
            ghost: None,
            device: None,
            trail: vec![],
            path: None,
            envelope: Rc::from([]),
            camera: Camera::preset(View::Home),
        };
        let free = Mesh::moving(&scene).lines.len();
        scene.held = Some(HandleMove::Across);
        let across = Mesh::moving(&scene).lines;
        // A ring at the target's height, 2.5 cm round it.
        let ring = &across[free..];
        assert_eq!(ring.len(), 48);
        for v in ring {
            let p = position(v);
            assert!((p.z - target.z).abs() < 1e-5);
            assert!((p.distance(target) - 2.5).abs() < 1e-4);
        }
        scene.held = Some(HandleMove::Height);
        let height = Mesh::moving(&scene).lines;
        assert_eq!(height.len(), free + 2);
        let top = position(&height[free + 1]);
        assert!(top.abs_diff_eq(target + 6.0 * Vec3::Z, 1e-5), "{top}");
    }

    /// The middle of the box whose 36 vertices start at `first`.
    fn box_centre(mesh: &Mesh, first: usize) -> Vec3 {
        mesh.triangles[first..first + 36]
            .iter()
            .map(position)
            .sum::<Vec3>()
            / 36.0
    }

    #[test]
    fn the_jaws_open_with_the_gripper_across_the_rolled_hand() {
        let arm = Arm::paper();
        let chain = arm.forward(&Joints::from_degrees([30.0, 60.0, -40.0, -60.0]));
        let hand_length = chain.tool.origin.distance(chain.wrist.origin);
        let mut last_apart = 0.0;
        for open in [0.0, 0.5, 1.0] {
            for roll_deg in [0.0f32, 90.0, -35.0] {
                let hand = chain.wrist.rolled(roll_deg.to_radians());
                let mut mesh = Mesh::default();
                mesh.gripper(&hand, hand_length, open, [1.0; 4]);
                // A palm, then two jaws: three boxes.
                assert_eq!(mesh.triangles.len(), 3 * 36);
                let [left, right] = [36, 72].map(|first| box_centre(&mesh, first));
                let apart = right - left;
                // The jaws stand apart along the rolled hand's y axis, twice the offset...
                let expected = hand.y_axis * (2.0 * jaw_offset(open));
                assert!(
                    apart.abs_diff_eq(expected, 1e-4),
                    "open {open}, roll {roll_deg}°: {apart} vs {expected}"
                );
                // ...so the roll turns the plane they close in: level at 0°, upright at 90°.
                if roll_deg == 90.0 {
                    assert!(apart.normalize().dot(chain.wrist.z_axis).abs() > 0.999);
                }
                // Both reach towards the tool tip, halfway along the gripper.
                let middle = (left + right) * 0.5;
                let tip = Vec3::from(chain.tip());
                assert!((middle.distance(tip) - GRIPPER_LENGTH * 0.5).abs() < 1e-3);
            }
            let apart = 2.0 * jaw_offset(open) - 2.0 * JAW_HALF_THICKNESS;
            assert!(apart > last_apart, "opening widens the gap: {apart}");
            last_apart = apart;
        }
        // Closed, the inner faces nearly meet; a bad opening draws them half open.
        assert!((2.0 * (jaw_offset(0.0) - JAW_HALF_THICKNESS) - 0.4).abs() < 1e-6);
        assert_eq!(jaw_offset(f32::NAN), jaw_offset(0.5));
        assert_eq!(jaw_offset(7.0), jaw_offset(1.0));
    }

    #[test]
    fn a_path_is_drawn_point_to_point_apart_from_the_moving_part() {
        let points = [
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 1.0],
            [1.0, 2.0, 1.0],
            [1.0, 2.0, 3.0],
        ];
        let mesh = Mesh::path(&points);
        assert!(mesh.triangles.is_empty());
        assert_eq!(mesh.lines.len(), 6);
        for (k, pair) in mesh.lines.chunks(2).enumerate() {
            assert_eq!(pair[0].position, points[k]);
            assert_eq!(pair[1].position, points[k + 1]);
            assert_eq!(pair[0].color, srgb(PATH_COLOUR, 1.0));
        }
        assert!(Mesh::path(&points[..1]).lines.is_empty());
        assert!(Mesh::path(&[]).lines.is_empty());
        // The scene's path is in the whole picture but never in the part written every frame.
        let arm = Arm::paper();
        let chain = arm.forward(&arm.home.joints);
        let mut scene = Scene {
            chain,
            wrist_roll: 0.0,
            gripper_open: 0.5,
            target: None,
            reachable: true,
            held: None,
            ghost: None,
            device: None,
            trail: vec![],
            path: None,
            envelope: Rc::from([]),
            camera: Camera::preset(View::Home),
        };
        let without = (Mesh::build(&scene).lines.len(), Mesh::moving(&scene));
        scene.path = Some(std::sync::Arc::from(points));
        assert_eq!(Mesh::build(&scene).lines.len(), without.0 + 6);
        assert_eq!(Mesh::moving(&scene), without.1);
    }

    #[test]
    fn cuboid_normals_point_outwards_and_winding_agrees() {
        let mut mesh = Mesh::default();
        mesh.cuboid(
            Vec3::ZERO,
            Mat3::IDENTITY,
            Vec3::new(1.0, 2.0, 3.0),
            [1.0; 4],
        );
        assert_eq!(mesh.triangles.len(), 36);
        for tri in mesh.triangles.chunks(3) {
            let [p0, p1, p2] = [0, 1, 2].map(|k| position(&tri[k]));
            let n = (p1 - p0).cross(p2 - p0);
            let normal = Vec3::from(tri[0].normal);
            assert!(n.dot(normal) > 0.0, "winding disagrees with normal");
            assert!(p0.dot(normal) > 0.0, "normal points inwards");
        }
    }

    #[test]
    fn cylinder_rim_is_round_and_capped() {
        let mut mesh = Mesh::default();
        let axis = Vec3::new(0.0, 1.0, 0.0);
        mesh.cylinder(Vec3::new(1.0, 2.0, 3.0), axis, 2.0, 0.5, [1.0; 4]);
        for v in &mesh.triangles {
            let offset = position(v) - Vec3::new(1.0, 2.0, 3.0);
            let along = offset.dot(axis);
            let radial = (offset - along * axis).length();
            assert!((along.abs() - 0.5).abs() < 1e-5, "{offset}");
            assert!(radial < 2.0 + 1e-5, "{offset}");
        }
        // Triangles seen from outside wind counter-clockwise about their normals.
        for tri in mesh.triangles.chunks(3) {
            let [p0, p1, p2] = [0, 1, 2].map(|k| position(&tri[k]));
            assert!((p1 - p0).cross(p2 - p0).dot(Vec3::from(tri[0].normal)) > 0.0);
        }
    }

    /// Where the vertex shader puts a vertex (shader.wgsl's `vs_main`, written again here).
    fn placed(v: &Vertex, g: &Globals) -> Vec3 {
        let p = position(v);
        if v.normal[2] > 1.5 {
            let right = Vec3::from_slice(&g.right);
            let up = Vec3::from_slice(&g.up);
            p + (v.normal[0] * right + v.normal[1] * up) * g.right[3]
        } else {
            p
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
                let centre = Vec3::from(dots[d].position);
                let [p0, p1, p2] = [0, 1, 2].map(|k| placed(&tri[k], &g));
                let n = (p1 - p0).cross(p2 - p0);
                // Front faces (counter-clockwise) towards the eye, so back-face culling keeps
                // them, and square to the view direction.
                assert!(n.dot(eye - centre) > 0.0, "{view:?}");
                assert!(
                    n.normalize().dot(camera.basis().forward) < -0.999,
                    "{view:?}"
                );
                for (v, q) in tri.iter().zip([p0, p1, p2]) {
                    assert_eq!(v.normal[2], DOT_MARKER, "dots are marked (and so unlit)");
                    assert_eq!(v.color, dots[d].color);
                    let off = q.distance(centre);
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
}
