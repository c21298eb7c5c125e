//! The target's handle in the 3D view — the ball at the target and its plumb line to the table —
//! as geometry: whether a press on the canvas lands on it (in screen space, so it is as easy to
//! grab near as far), and where a drag then puts the target: across the horizontal plane at the
//! target's height, or up and down its plumb line (the point of the line nearest the pointer's
//! ray). Plain maths on the [`Camera`], tested on the host.

use glam::{Vec2, Vec3};

use super::Pick;
use crate::render::{Camera, HandleMove};

/// A press this close to the target's centre on screen (CSS px) grabs the ball: a little more
/// than the drawn ball at the opening view, and about a fingertip.
pub const BALL_GRAB_PX: f32 = 16.0;
/// A press this close to the plumb line on screen (CSS px) grabs the line.
pub const LINE_GRAB_PX: f32 = 8.0;
/// A ray this close to vertical (the horizontal part of its unit direction) meets the plumb line
/// nowhere useful: the height would jump with every pixel.
const STEEPEST: f32 = 1e-3;

/// The part of the handle under a point of the canvas.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    /// The ball at the target: drags it across (up and down with Shift).
    Ball,
    /// The plumb line from the table to the target: drags it up and down.
    Line,
}

impl Part {
    /// How a press on this part moves the target; `height` (Shift held) makes the ball move it up
    /// and down too.
    #[must_use]
    pub fn moves(self, height: bool) -> HandleMove {
        match (self, height) {
            (Self::Ball, false) => HandleMove::Across,
            _ => HandleMove::Height,
        }
    }
}

/// `at` (CSS px on a canvas of `size`) in the viewport's −1..1 across and up, with the aspect
/// ratio; `None` for a canvas with no size.
#[must_use]
pub fn to_ndc(at: [f64; 2], size: [f64; 2]) -> Option<([f32; 2], f32)> {
    let [w, h] = size;
    if w < 1.0 || h < 1.0 {
        return None;
    }
    let ndc = [
        (2.0 * at[0] / w - 1.0) as f32,
        (1.0 - 2.0 * at[1] / h) as f32,
    ];
    Some((ndc, (w / h) as f32))
}

/// Where `point` (cm) is on a canvas of `size` (CSS px); `None` behind the eye or with no size.
#[must_use]
pub fn to_pixel(camera: &Camera, point: [f32; 3], size: [f64; 2]) -> Option<[f64; 2]> {
    let [w, h] = size;
    if w < 1.0 || h < 1.0 {
        return None;
    }
    let [x, y] = camera.to_viewport(point, (w / h) as f32)?;
    Some([
        (f64::from(x) + 1.0) * 0.5 * w,
        (1.0 - f64::from(y)) * 0.5 * h,
    ])
}

/// The part of the handle of `target` (cm) under `at` (CSS px on a canvas of `size`), the ball
/// before the line where both are near; `None` when neither is.
#[must_use]
pub fn part_under(camera: &Camera, size: [f64; 2], at: [f64; 2], target: [f32; 3]) -> Option<Part> {
    // Pixels in f32: a canvas is a few thousand of them across, far inside its precision.
    let px = |p: [f64; 2]| Vec2::new(p[0] as f32, p[1] as f32);
    let at = px(at);
    let centre = px(to_pixel(camera, target, size)?);
    if at.distance(centre) <= BALL_GRAB_PX {
        return Some(Part::Ball);
    }
    let foot = px(to_pixel(camera, [target[0], target[1], 0.0], size)?);
    (distance_to_segment(at, foot, centre) <= LINE_GRAB_PX).then_some(Part::Line)
}

/// How far `p` is from the segment `a`–`b`.
fn distance_to_segment(p: Vec2, a: Vec2, b: Vec2) -> f32 {
    let ab = b - a;
    let along = ab.length_squared();
    // A segment seen end on (from straight above) is its one point.
    let t = if along > 0.0 {
        ((p - a).dot(ab) / along).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance(a + t * ab)
}

/// The height (cm) of the point on the vertical line through `foot` (x, y) nearest the ray from
/// `eye` along `dir`. Seen from above the two meet where the ray's horizontal part comes closest
/// to the foot, so that is how far along the ray to go. `None` when the ray is (nearly) vertical,
/// or when that point is behind the eye.
#[must_use]
pub fn height_on_vertical(eye: Vec3, dir: Vec3, foot: [f32; 2]) -> Option<f32> {
    let flat = dir.with_z(0.0);
    let flat_sq = flat.length_squared();
    if flat_sq <= (STEEPEST * STEEPEST) * dir.length_squared() {
        return None;
    }
    let to_foot = Vec3::new(foot[0], foot[1], 0.0) - eye.with_z(0.0);
    let along = to_foot.dot(flat) / flat_sq;
    (along > 0.0).then_some(eye.z + along * dir.z)
}

/// A handle held by a pointer: the target it started from, and where the ray through the press
/// met the plane or line the drag moves on. The drag moves the target by the pointer's travel
/// from there, so the point grabbed stays under the pointer instead of the target jumping to it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grip {
    moves: HandleMove,
    start: [f32; 3],
    anchor: Vec3,
    /// The canvas's size at the press (CSS px).
    size: [f64; 2],
}

impl Grip {
    /// Grabs the handle of `target` with a press at `at` on a canvas of `size` (CSS px), if the
    /// press is on it; `height` (Shift held) makes the ball move the target up and down.
    #[must_use]
    pub fn grab(
        camera: &Camera,
        size: [f64; 2],
        at: [f64; 2],
        target: [f32; 3],
        height: bool,
    ) -> Option<Self> {
        let moves = part_under(camera, size, at, target)?.moves(height);
        let anchor = meet(camera, size, at, target, moves)?;
        Some(Self {
            moves,
            start: target,
            anchor,
            size,
        })
    }

    /// How it moves the target.
    #[must_use]
    pub fn moves(&self) -> HandleMove {
        self.moves
    }

    /// Where the pointer at `at` puts the target; `None` while the ray misses the plane or the
    /// line (above the horizon, say): the target then stays where it was last put.
    #[must_use]
    pub fn drag(&self, camera: &Camera, at: [f64; 2]) -> Option<Pick> {
        let hit = meet(camera, self.size, at, self.start, self.moves)?;
        let moved = Vec3::from(self.start) + (hit - self.anchor);
        Some(match self.moves {
            HandleMove::Across => Pick::Across([moved.x, moved.y]),
            HandleMove::Height => Pick::Height(moved.z),
        })
    }
}

/// Where the ray through `at` meets what `moves` slides on: the horizontal plane through
/// `target`, or its vertical line.
fn meet(
    camera: &Camera,
    size: [f64; 2],
    at: [f64; 2],
    target: [f32; 3],
    moves: HandleMove,
) -> Option<Vec3> {
    let (ndc, aspect) = to_ndc(at, size)?;
    match moves {
        HandleMove::Across => camera.pick_on_plane(ndc, aspect, target[2]).map(Vec3::from),
        HandleMove::Height => {
            let (eye, dir) = camera.ray(ndc, aspect);
            let z = height_on_vertical(eye, dir, [target[0], target[1]])?;
            Some(Vec3::new(target[0], target[1], z))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::View;

    const SIZE: [f64; 2] = [800.0, 500.0];
    const TARGET: [f32; 3] = [20.0, 5.0, 10.0];

    fn pixel(camera: &Camera, point: [f32; 3]) -> [f64; 2] {
        to_pixel(camera, point, SIZE).expect("in view")
    }

    #[test]
    fn a_press_on_the_ball_or_the_line_grabs_them_and_elsewhere_nothing() {
        let cam = Camera::preset(View::Home);
        let [cx, cy] = pixel(&cam, TARGET);
        assert_eq!(part_under(&cam, SIZE, [cx, cy], TARGET), Some(Part::Ball));
        assert_eq!(
            part_under(&cam, SIZE, [cx + 15.0, cy], TARGET),
            Some(Part::Ball)
        );
        assert_eq!(part_under(&cam, SIZE, [cx + 17.0, cy], TARGET), None);
        // Halfway down the plumb line, and a little beside it.
        let [mx, my] = pixel(&cam, [TARGET[0], TARGET[1], TARGET[2] * 0.5]);
        assert_eq!(part_under(&cam, SIZE, [mx, my], TARGET), Some(Part::Line));
        assert_eq!(
            part_under(&cam, SIZE, [mx + 6.0, my], TARGET),
            Some(Part::Line)
        );
        assert_eq!(part_under(&cam, SIZE, [mx + 12.0, my], TARGET), None);
        // Past the foot the line ends.
        let [fx, fy] = pixel(&cam, [TARGET[0], TARGET[1], 0.0]);
        let below = [fx + (fx - cx) * 0.5, fy + (fy - cy) * 0.5];
        assert_eq!(part_under(&cam, SIZE, below, TARGET), None);
        // A canvas with no size holds nothing.
        assert_eq!(part_under(&cam, [0.0, 0.0], [0.0, 0.0], TARGET), None);
    }

    #[test]
    fn seen_from_above_the_line_is_the_ball() {
        let cam = Camera::preset(View::Top);
        let [cx, cy] = pixel(&cam, TARGET);
        assert_eq!(part_under(&cam, SIZE, [cx, cy], TARGET), Some(Part::Ball));
        assert_eq!(distance_to_segment(Vec2::X, Vec2::ZERO, Vec2::ZERO), 1.0);
    }

    #[test]
    fn the_ball_moves_across_and_with_shift_or_on_the_line_up_and_down() {
        assert_eq!(Part::Ball.moves(false), HandleMove::Across);
        assert_eq!(Part::Ball.moves(true), HandleMove::Height);
        assert_eq!(Part::Line.moves(false), HandleMove::Height);
    }

    #[test]
    fn a_ray_meets_the_vertical_line_where_it_passes_it() {
        // From (0, 0, 30) looking along +x and down: it passes x = 20 at z = 20.
        let eye = Vec3::new(0.0, 0.0, 30.0);
        let dir = Vec3::new(1.0, 0.0, -0.5);
        assert_eq!(height_on_vertical(eye, dir, [20.0, 0.0]), Some(20.0));
        // A line off to the side: the nearest approach is still at x = 20.
        assert_eq!(height_on_vertical(eye, dir, [20.0, 7.0]), Some(20.0));
        // Behind the eye, and straight down, there is no answer.
        assert_eq!(height_on_vertical(eye, dir, [-20.0, 0.0]), None);
        assert_eq!(height_on_vertical(eye, -Vec3::Z, [20.0, 0.0]), None);
    }

    #[test]
    fn a_drag_across_keeps_the_grabbed_point_under_the_pointer_and_the_height() {
        let cam = Camera::preset(View::Home);
        // Grabbed off centre: the target must not jump to the pointer.
        let [cx, cy] = pixel(&cam, TARGET);
        let grip = Grip::grab(&cam, SIZE, [cx + 5.0, cy - 3.0], TARGET, false).unwrap();
        assert_eq!(grip.moves(), HandleMove::Across);
        let Some(Pick::Across(still)) = grip.drag(&cam, [cx + 5.0, cy - 3.0]) else {
            panic!("the plane is in view");
        };
        assert!((still[0] - TARGET[0]).abs() < 1e-3 && (still[1] - TARGET[1]).abs() < 1e-3);
        // Grabbed at its centre and moved to where 4 cm along +x and 6 cm along −y is, at the
        // target's height.
        let grip = Grip::grab(&cam, SIZE, [cx, cy], TARGET, false).unwrap();
        let there = [TARGET[0] + 4.0, TARGET[1] - 6.0, TARGET[2]];
        let Some(Pick::Across([x, y])) = grip.drag(&cam, pixel(&cam, there)) else {
            panic!("the plane is in view");
        };
        assert!(
            (x - there[0]).abs() < 0.05 && (y - there[1]).abs() < 0.05,
            "{x} {y}"
        );
    }

    #[test]
    fn a_drag_on_the_line_changes_only_the_height() {
        let cam = Camera::preset(View::Home);
        let [mx, my] = pixel(&cam, [TARGET[0], TARGET[1], 4.0]);
        let grip = Grip::grab(&cam, SIZE, [mx, my], TARGET, false).unwrap();
        assert_eq!(grip.moves(), HandleMove::Height);
        // The grabbed point (4 cm up) goes to 12 cm: the target goes up by 8.
        let [ux, uy] = pixel(&cam, [TARGET[0], TARGET[1], 12.0]);
        let Some(Pick::Height(z)) = grip.drag(&cam, [ux, uy]) else {
            panic!("the line is in view");
        };
        assert!((z - (TARGET[2] + 8.0)).abs() < 0.05, "{z}");
        // Beside the line the height is where the ray passes it; only Z comes back.
        let Some(Pick::Height(z)) = grip.drag(&cam, [ux + 40.0, uy]) else {
            panic!("the line is in view");
        };
        assert!(z.is_finite());
    }

    #[test]
    fn shift_on_the_ball_moves_it_up_and_down() {
        let cam = Camera::preset(View::Front);
        let [cx, cy] = pixel(&cam, TARGET);
        let grip = Grip::grab(&cam, SIZE, [cx, cy], TARGET, true).unwrap();
        assert_eq!(grip.moves(), HandleMove::Height);
        let [ux, uy] = pixel(&cam, [TARGET[0], TARGET[1], TARGET[2] - 3.0]);
        let Some(Pick::Height(z)) = grip.drag(&cam, [ux, uy]) else {
            panic!("the line is in view");
        };
        assert!((z - (TARGET[2] - 3.0)).abs() < 0.05, "{z}");
    }

    #[test]
    fn a_press_away_from_the_handle_grabs_nothing() {
        let cam = Camera::preset(View::Home);
        assert!(Grip::grab(&cam, SIZE, [5.0, 5.0], TARGET, false).is_none());
        assert_eq!(to_ndc([1.0, 1.0], [0.5, 10.0]), None);
        assert_eq!(to_ndc([400.0, 250.0], SIZE), Some(([0.0, 0.0], 1.6)));
    }
}
