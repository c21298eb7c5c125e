//! The board's push button (BOOT on the C3 DevKit): a debounced press, once per press.
//!
//! A mechanical contact bounces for a few milliseconds when it closes and opens, so a level must
//! hold for [`DEBOUNCE_MS`] before it counts. The button starts as if held: it must be seen
//! released first, so a button held (or a line floating low) at power-up never starts anything
//! by itself. Pure logic, no clock of its own: `main.rs` feeds it the pin's level and the time.

/// How long a level must hold before it counts (ms).
pub const DEBOUNCE_MS: u32 = 30;

/// A debounced button.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Button {
    /// The debounced state.
    pressed: bool,
    /// The latest level seen, and since when.
    level: bool,
    since_ms: u32,
}

impl Default for Button {
    fn default() -> Self {
        Self::new()
    }
}

impl Button {
    /// As if held, so that the first press counts only after a release.
    #[must_use]
    pub const fn new() -> Self {
        Self {
            pressed: true,
            level: true,
            since_ms: 0,
        }
    }

    /// Takes the level (`true` = pressed) at `now_ms` (a free-running clock; it may wrap);
    /// returns `true` once for each press, [`DEBOUNCE_MS`] after it settles.
    pub fn update(&mut self, down: bool, now_ms: u32) -> bool {
        if down != self.level {
            self.level = down;
            self.since_ms = now_ms;
            return false;
        }
        if down != self.pressed && now_ms.wrapping_sub(self.since_ms) >= DEBOUNCE_MS {
            self.pressed = down;
            return down;
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Presses counted while the level follows `levels`, one per millisecond from `start`.
    fn presses(button: &mut Button, start: u32, levels: &[bool]) -> usize {
        let mut n = 0;
        for (t, &down) in levels.iter().enumerate() {
            n += usize::from(button.update(down, start.wrapping_add(t as u32)));
        }
        n
    }

    #[test]
    fn one_press_however_it_bounces() {
        let mut b = Button::new();
        assert_eq!(presses(&mut b, 0, &[false; 50]), 0, "a release is no press");
        let mut bouncy = std::vec![true, false, true, true, false, true];
        bouncy.extend([true; 60]);
        bouncy.extend([false, true, false, false, true, false]);
        bouncy.extend([false; 60]);
        assert_eq!(presses(&mut b, 100, &bouncy), 1);
        assert_eq!(presses(&mut b, 300, &[true; 60]), 1, "a second press");
    }

    #[test]
    fn held_at_power_up_or_too_short_is_nothing() {
        let mut b = Button::new();
        assert_eq!(presses(&mut b, 0, &[true; 500]), 0, "held since power-up");
        let mut b = Button::new();
        presses(&mut b, 0, &[false; 40]);
        let mut glitch = std::vec![true; (DEBOUNCE_MS - 1) as usize];
        glitch.extend([false; 40]);
        assert_eq!(presses(&mut b, 40, &glitch), 0, "shorter than the debounce");
    }

    #[test]
    fn the_clock_may_wrap() {
        let mut b = Button::new();
        presses(&mut b, u32::MAX - 100, &[false; 50]);
        assert_eq!(presses(&mut b, u32::MAX - 20, &[true; 60]), 1);
    }
}
