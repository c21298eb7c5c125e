//! The pointers on the canvas (mouse, pen or fingers) and what their moves mean: one pointer
//! orbits or pans, two pinch, and a press that hardly moved is a click.

/// A press that moves less than this in all (CSS px) is a click, not a drag.
pub const CLICK_SLOP_PX: f64 = 4.0;

/// What a pointer's move asks of the camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Gesture {
    /// Turn the view: the move (CSS px, right and down).
    Orbit([f64; 2]),
    /// Slide the view: the move (CSS px, right and down).
    Pan([f64; 2]),
    /// Two fingers: their spacing before the move over their spacing after (above 1: apart).
    Pinch(f64),
}

/// The pointers held down on the canvas, each at its last position (CSS px).
#[derive(Clone, Debug, Default)]
pub struct Pointers {
    down: Vec<(i32, [f64; 2])>,
    /// How far the pointers have moved, in all, since the first went down (px).
    travel: f64,
}

impl Pointers {
    /// Pointer `id` went down at `at`.
    pub fn press(&mut self, id: i32, at: [f64; 2]) {
        if self.down.is_empty() {
            self.travel = 0.0;
        }
        self.down.push((id, at));
    }

    /// Whether no pointer is down.
    #[must_use]
    pub fn is_idle(&self) -> bool {
        self.down.is_empty()
    }

    /// Pointer `id` moved to `at`; `pan` when the shift key or the right button is held. `None`
    /// for a pointer that is not down on the canvas (a mouse passing over).
    pub fn drag(&mut self, id: i32, at: [f64; 2], pan: bool) -> Option<Gesture> {
        let i = self.down.iter().position(|p| p.0 == id)?;
        let [px, py] = self.down[i].1;
        let [x, y] = at;
        let (dx, dy) = (x - px, y - py);
        self.travel += dx.hypot(dy);
        let gesture = if self.down.len() == 2 {
            // Pinch: the change in finger spacing zooms.
            let [ox, oy] = self.down[1 - i].1;
            let before = (px - ox).hypot(py - oy);
            let after = (x - ox).hypot(y - oy);
            Gesture::Pinch(if before > 1.0 && after > 1.0 {
                before / after
            } else {
                1.0
            })
        } else if pan {
            Gesture::Pan([dx, dy])
        } else {
            Gesture::Orbit([dx, dy])
        };
        self.down[i].1 = at;
        Some(gesture)
    }

    /// Pointer `id` came up; returns whether that was a click: the only pointer down, and it
    /// hardly moved.
    pub fn release(&mut self, id: i32) -> bool {
        let was_single = self.down.len() == 1;
        let was_down = self.forget(id);
        was_down && was_single && self.travel < CLICK_SLOP_PX
    }

    /// Pointer `id` was cancelled (the browser took it over, say, to scroll).
    pub fn cancel(&mut self, id: i32) {
        self.forget(id);
    }

    /// Drops pointer `id`; returns whether it was down.
    fn forget(&mut self, id: i32) -> bool {
        let before = self.down.len();
        self.down.retain(|p| p.0 != id);
        self.down.len() != before
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_press_that_hardly_moves_is_a_click() {
        let mut p = Pointers::default();
        p.press(1, [10.0, 10.0]);
        assert_eq!(
            p.drag(1, [11.0, 11.0], false),
            Some(Gesture::Orbit([1.0, 1.0]))
        );
        assert!(p.release(1));
        // The same again, but dragged: not a click, and the next press starts afresh.
        p.press(1, [10.0, 10.0]);
        assert_eq!(
            p.drag(1, [30.0, 10.0], true),
            Some(Gesture::Pan([20.0, 0.0]))
        );
        assert!(!p.release(1));
        p.press(2, [0.0, 0.0]);
        assert!(p.release(2));
    }

    #[test]
    fn travel_adds_up_back_and_forth() {
        let mut p = Pointers::default();
        p.press(1, [0.0, 0.0]);
        p.drag(1, [3.0, 0.0], false);
        p.drag(1, [0.0, 0.0], false);
        assert!(
            !p.release(1),
            "6 px of travel, though it ended where it started"
        );
    }

    #[test]
    fn two_fingers_pinch_and_never_click() {
        let mut p = Pointers::default();
        p.press(1, [0.0, 0.0]);
        p.press(2, [100.0, 0.0]);
        // Apart: spacing 100 → 200.
        assert_eq!(p.drag(2, [200.0, 0.0], false), Some(Gesture::Pinch(0.5)));
        // Fingers on top of each other give no ratio.
        assert_eq!(p.drag(2, [0.5, 0.0], false), Some(Gesture::Pinch(1.0)));
        assert!(!p.release(2));
        assert!(!p.release(1), "the pinch's travel counts");
    }

    #[test]
    fn a_pointer_not_down_does_nothing() {
        let mut p = Pointers::default();
        assert_eq!(p.drag(7, [1.0, 1.0], false), None);
        assert!(!p.release(7));
        p.press(1, [0.0, 0.0]);
        p.cancel(1);
        assert_eq!(p.drag(1, [5.0, 5.0], false), None);
        assert!(!p.release(1));
    }
}
