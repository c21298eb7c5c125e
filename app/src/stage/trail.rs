//! The tip's trail: where the drawn arm's tip has been, oldest first, in a ring of fixed size.
//!
//! A point joins once the tip is [`TRAIL_STEP_CM`] from the last one, so a tip standing still
//! (a dwell, a paused program) adds nothing, and a full ring drops its oldest point for each new
//! one. The ring is short while the target drives the arm (a few seconds of motion behind the
//! tip) and long while a planned program's path is drawn, so that a whole run stays beside it.

use std::collections::VecDeque;

/// Tip positions kept while the target form or the sliders drive the arm.
pub const TRAIL_POINTS: usize = 160;
/// Tip positions kept while a program's planned path is drawn: at the step below, 400 cm of
/// motion, longer than any example's run (the square's is about 40 cm).
pub const PROGRAM_TRAIL_POINTS: usize = 2_000;
/// A tip position joins the trail once it is this far from the last one (cm).
pub const TRAIL_STEP_CM: f32 = 0.2;

/// A capped ring of tip positions (cm), oldest first.
#[derive(Clone, Debug)]
pub struct Trail {
    points: VecDeque<[f32; 3]>,
    cap: usize,
}

impl Trail {
    /// An empty trail keeping at most `cap` points.
    #[must_use]
    pub fn new(cap: usize) -> Self {
        Self {
            points: VecDeque::new(),
            cap,
        }
    }

    /// Adds `tip` once it is far enough from the last point; returns whether it did. A tip
    /// that is not a finite point is never laid (it would draw a line to nowhere).
    pub fn lay(&mut self, tip: [f32; 3]) -> bool {
        if self.cap == 0 || !tip.iter().all(|v| v.is_finite()) {
            return false;
        }
        let far = self.points.back().is_none_or(|p| {
            (0..3).map(|k| (p[k] - tip[k]).powi(2)).sum::<f32>() > TRAIL_STEP_CM * TRAIL_STEP_CM
        });
        if far {
            if self.points.len() >= self.cap {
                self.points.pop_front();
            }
            self.points.push_back(tip);
        }
        far
    }

    /// Forgets every point.
    pub fn clear(&mut self) {
        self.points.clear();
    }

    /// Keeps at most `cap` points from now on, dropping the oldest ones over it.
    pub fn set_cap(&mut self, cap: usize) {
        self.cap = cap;
        let over = self.points.len().saturating_sub(cap);
        self.points.drain(..over);
    }

    /// How many points it holds.
    #[must_use]
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether it holds none.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The points, oldest first.
    pub fn iter(&self) -> impl Iterator<Item = [f32; 3]> + '_ {
        self.points.iter().copied()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_ring_drops_its_oldest_point() {
        let mut trail = Trail::new(3);
        for x in 0..5 {
            assert!(trail.lay([x as f32, 0.0, 0.0]));
        }
        let xs: Vec<f32> = trail.iter().map(|p| p[0]).collect();
        assert_eq!(xs, [2.0, 3.0, 4.0]);
    }

    #[test]
    fn a_tip_standing_still_or_nowhere_adds_nothing() {
        let mut trail = Trail::new(10);
        assert!(trail.lay([1.0, 2.0, 3.0]));
        assert!(!trail.lay([1.0, 2.0, 3.0 + TRAIL_STEP_CM * 0.5]));
        assert!(!trail.lay([f32::NAN, 2.0, 3.0]));
        assert!(!trail.lay([1.0, f32::INFINITY, 3.0]));
        assert_eq!(trail.len(), 1);
        assert!(trail.lay([1.0, 2.0, 3.0 + TRAIL_STEP_CM * 1.5]));
        assert_eq!(trail.len(), 2);
        trail.clear();
        assert!(trail.is_empty());
        // No room, no trail.
        let mut none = Trail::new(0);
        assert!(!none.lay([0.0; 3]));
        assert!(none.is_empty());
    }

    #[test]
    fn a_smaller_cap_keeps_the_newest_points() {
        let mut trail = Trail::new(PROGRAM_TRAIL_POINTS);
        for x in 0..(TRAIL_POINTS + 40) {
            trail.lay([x as f32, 0.0, 0.0]);
        }
        assert_eq!(trail.len(), TRAIL_POINTS + 40);
        trail.set_cap(TRAIL_POINTS);
        assert_eq!(trail.len(), TRAIL_POINTS);
        assert_eq!(trail.iter().next(), Some([40.0, 0.0, 0.0]));
        assert_eq!(
            trail.iter().last(),
            Some([(TRAIL_POINTS + 39) as f32, 0.0, 0.0])
        );
    }
}
