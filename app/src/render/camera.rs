//! The orbit camera: where the eye is, the matrix the shader projects with, and click picking
//! (the ray through a viewport point, met with a plane), all in the base frame (cm, z up).
//!
//! The matrices come from glam's camera module: a right-handed view
//! ([`glam::camera::rh::view::look_at_mat4`], the former `Mat4::look_at_rh`) and a perspective
//! onto wgpu's clip space, which is WebGPU's and DirectX's: depth 0..1 and y up
//! ([`glam::camera::rh::proj::directx::perspective`], the former `Mat4::perspective_rh`). The
//! OpenGL projection (depth −1..1, the former `perspective_rh_gl`) would be wrong here even on
//! the WebGL2 backend: wgpu's GL backend has naga rewrite every vertex shader from wgpu's clip
//! space to GL's (`naga::back::glsl::WriterFlags::ADJUST_COORDINATE_SPACE`).
//!
//! Plain Rust, tested on the host; the UI calls the picking with arrays, like the rest of the
//! scene's data.

use glam::camera::rh::{proj::directx::perspective, view::look_at_mat4};
use glam::{Mat4, Vec3};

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
/// Near and far clipping distances (cm).
const NEAR: f32 = 2.0;
const FAR: f32 = 600.0;
/// Elevation limits, short of the poles so that the view's right vector (forward × z) never
/// degenerates.
const PITCH_MIN: f32 = -0.2;
const PITCH_MAX: f32 = 1.55;
const DISTANCE_MIN: f32 = 25.0;
const DISTANCE_MAX: f32 = 300.0;
/// How far panning may move the focus down and up (cm).
const FOCUS_Z: [f32; 2] = [-20.0, 80.0];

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

/// The camera's unit vectors in the base frame: the way it looks, and the viewport's right and
/// up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Basis {
    pub forward: Vec3,
    pub right: Vec3,
    pub up: Vec3,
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
        let basis = self.basis();
        let mut focus =
            Vec3::from(self.focus) + self.distance * (right * basis.right + up * basis.up);
        focus.z = focus.z.clamp(FOCUS_Z[0], FOCUS_Z[1]);
        self.focus = focus.to_array();
    }

    /// The eye position (cm): `distance` from the focus at azimuth `yaw` and elevation `pitch`.
    #[must_use]
    pub fn eye(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        Vec3::from(self.focus) + self.distance * Vec3::new(cp * cy, cp * sy, sp)
    }

    /// Forward, right and up unit vectors, as [`look_at_mat4`] builds its rotation from them.
    pub(super) fn basis(&self) -> Basis {
        let forward = (Vec3::from(self.focus) - self.eye()).normalize();
        let right = forward.cross(Vec3::Z).normalize();
        let up = right.cross(forward);
        Basis { forward, right, up }
    }

    /// Projection × view for a viewport of `aspect` = width / height, onto wgpu's clip space
    /// (depth 0..1, y up).
    #[must_use]
    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        let view = look_at_mat4(self.eye(), Vec3::from(self.focus), Vec3::Z);
        perspective(FOV_Y, aspect, NEAR, FAR) * view
    }

    /// Where `point` (cm) appears in a viewport of `aspect`: −1..1 across and up (the inverse of
    /// picking); `None` when it lies behind the eye or outside the depth range.
    #[must_use]
    pub fn to_viewport(&self, point: [f32; 3], aspect: f32) -> Option<[f32; 2]> {
        let clip = self.view_proj(aspect) * Vec3::from(point).extend(1.0);
        if clip.w <= 1e-6 {
            return None;
        }
        let depth = clip.z / clip.w;
        (0.0..=1.0)
            .contains(&depth)
            .then(|| [clip.x / clip.w, clip.y / clip.w])
    }

    /// Where the ray through a viewport point meets the horizontal plane `z = height` (cm).
    /// `ndc` is the point in −1..1 across and up; `None` when the ray misses the plane (points
    /// away from it or runs parallel).
    #[must_use]
    pub fn pick_on_plane(&self, ndc: [f32; 2], aspect: f32, height: f32) -> Option<[f32; 3]> {
        self.pick(ndc, aspect, Vec3::new(0.0, 0.0, height), Vec3::Z)
    }

    /// Where the ray through a viewport point meets the vertical plane through the base axis at
    /// azimuth `yaw` (rad): the plane the arm moves in when it reaches that way.
    #[must_use]
    pub fn pick_on_vertical(&self, ndc: [f32; 2], aspect: f32, yaw: f32) -> Option<[f32; 3]> {
        let (s, c) = yaw.sin_cos();
        self.pick(ndc, aspect, Vec3::ZERO, Vec3::new(-s, c, 0.0))
    }

    /// The ray through a viewport point (`ndc`, −1..1 across and up): it starts at the eye, and
    /// its direction is scaled so that its forward part is 1.
    #[must_use]
    pub fn ray(&self, ndc: [f32; 2], aspect: f32) -> (Vec3, Vec3) {
        let basis = self.basis();
        // The viewport's half height is tan(fov / 2) at unit distance.
        let half_height = (FOV_Y * 0.5).tan();
        let dir = basis.forward
            + basis.right * (ndc[0] * half_height * aspect)
            + basis.up * (ndc[1] * half_height);
        (self.eye(), dir)
    }

    /// Where the ray through `ndc` meets the plane through `point` with normal `normal`.
    fn pick(&self, ndc: [f32; 2], aspect: f32, point: Vec3, normal: Vec3) -> Option<[f32; 3]> {
        let (eye, dir) = self.ray(ndc, aspect);
        let facing = dir.dot(normal);
        if facing.abs() < 1e-6 {
            return None;
        }
        let along = (point - eye).dot(normal) / facing;
        (along > 0.0).then(|| (eye + along * dir).to_array())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const VIEWS: [View; 4] = [View::Home, View::Front, View::Side, View::Top];

    #[test]
    fn focus_projects_to_the_centre_inside_the_depth_range() {
        for view in VIEWS {
            let cam = Camera::preset(view);
            let p = cam.view_proj(1.5).project_point3(Vec3::from(cam.focus));
            assert!(p.x.abs() < 1e-4 && p.y.abs() < 1e-4, "{view:?}: {p:?}");
            assert!(p.z > 0.0 && p.z < 1.0, "{view:?}: depth {}", p.z);
        }
    }

    /// The matrix the shader gets, written out by hand as the renderer had it before glam: a
    /// right-handed look-at and a perspective onto depth 0..1, column-major. glam's must agree,
    /// or the reference images would move.
    #[test]
    fn view_proj_is_the_hand_written_depth_zero_to_one_perspective() {
        for view in VIEWS {
            let cam = Camera::preset(view);
            let aspect = 4.0 / 3.0;
            let eye = cam.eye();
            let Basis { forward, right, up } = cam.basis();
            let view_matrix = Mat4::from_cols_array_2d(&[
                [right.x, up.x, -forward.x, 0.0],
                [right.y, up.y, -forward.y, 0.0],
                [right.z, up.z, -forward.z, 0.0],
                [-right.dot(eye), -up.dot(eye), forward.dot(eye), 1.0],
            ]);
            let t = 1.0 / (FOV_Y * 0.5).tan();
            let projection = Mat4::from_cols_array_2d(&[
                [t / aspect, 0.0, 0.0, 0.0],
                [0.0, t, 0.0, 0.0],
                [0.0, 0.0, FAR / (NEAR - FAR), -1.0],
                [0.0, 0.0, NEAR * FAR / (NEAR - FAR), 0.0],
            ]);
            let expected = projection * view_matrix;
            let got = cam.view_proj(aspect);
            // A few units in the last place: glam rounds in another order.
            let close = got
                .to_cols_array()
                .iter()
                .zip(expected.to_cols_array())
                .all(|(a, b)| (a - b).abs() <= 1e-6 * b.abs().max(1.0));
            assert!(close, "{view:?}: {got} vs {expected}");
        }
        // The near plane lands on depth 0 and the far plane on depth 1.
        let cam = Camera::preset(View::Front);
        let forward = cam.basis().forward;
        let m = cam.view_proj(1.0);
        let near = m.project_point3(cam.eye() + NEAR * forward);
        let far = m.project_point3(cam.eye() + FAR * forward);
        assert!(
            near.z.abs() < 1e-5 && (far.z - 1.0).abs() < 1e-5,
            "{near} {far}"
        );
    }

    #[test]
    fn basis_is_orthonormal_and_right_handed() {
        for view in VIEWS {
            let Basis { forward, right, up } = Camera::preset(view).basis();
            for v in [forward, right, up] {
                assert!(v.is_normalized(), "{view:?}: {v}");
            }
            assert!(right.cross(up).abs_diff_eq(-forward, 1e-5), "{view:?}");
            assert!(right.z.abs() < 1e-6, "{view:?}: the horizon stays level");
        }
    }

    #[test]
    fn picking_inverts_projection() {
        let cam = Camera::preset(View::Home);
        let aspect = 1.6;
        let m = cam.view_proj(aspect);
        for point in [[20.0, 0.0, 5.0], [10.0, -15.0, 5.0], [30.0, 12.0, 5.0]] {
            let p = m.project_point3(Vec3::from(point));
            let hit = cam.pick_on_plane([p.x, p.y], aspect, 5.0).unwrap();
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
            let p = m.project_point3(Vec3::from(point));
            let hit = cam.pick_on_vertical([p.x, p.y], aspect, yaw).unwrap();
            for k in 0..3 {
                assert!((hit[k] - point[k]).abs() < 1e-2, "{hit:?} vs {point:?}");
            }
        }
    }

    #[test]
    fn to_viewport_says_none_behind_the_eye() {
        let aspect = 1.6;
        let cam = Camera::preset(View::Front);
        let behind = (cam.eye() * 2.0).to_array();
        assert!(cam.to_viewport(behind, aspect).is_none());
        assert_eq!(
            cam.to_viewport(cam.focus, aspect)
                .map(|p| p.map(|v| v.abs() < 1e-4)),
            Some([true, true])
        );
    }

    #[test]
    fn orbit_and_zoom_stay_in_range() {
        let mut cam = Camera::preset(View::Home);
        cam.orbit(0.0, 10.0);
        assert_eq!(cam.pitch, PITCH_MAX);
        cam.zoom(0.0);
        assert_eq!(cam.distance, DISTANCE_MIN);
        cam.pan(0.0, 10.0);
        assert!(cam.focus[2] <= FOCUS_Z[1]);
    }

    #[test]
    fn pan_slides_the_focus_in_the_view_plane() {
        let mut cam = Camera::preset(View::Home);
        let before = cam;
        cam.pan(0.1, 0.05);
        let moved = Vec3::from(cam.focus) - Vec3::from(before.focus);
        let basis = before.basis();
        let expected = before.distance * (0.1 * basis.right + 0.05 * basis.up);
        assert!(moved.abs_diff_eq(expected, 1e-4), "{moved} vs {expected}");
        assert!(moved.dot(basis.forward).abs() < 1e-4);
    }
}
