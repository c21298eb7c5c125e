//! The target the page opens with.
//!
//! Here rather than in the page so that everything checking the page can read the same values: the
//! page's form starts from them, and xtask's browser-test fixture solves them with this library to
//! know what the page must show. Plain constants in the page's own units (cm, and the pitch box's
//! degrees), as the form shows them.

/// Opening target x (cm): forward from the base.
pub const X_CM: f32 = 20.0;
/// Opening target y (cm): to the left of the base.
pub const Y_CM: f32 = 0.0;
/// Opening target z (cm): up from the table.
pub const Z_CM: f32 = 5.0;
/// Opening value of the tool pitch box (°), used once the policy is switched to a fixed angle.
/// −90° is the tool pointing straight down, the same as auto pitch's preference.
pub const PITCH_DEG: f32 = -90.0;
