//! The target the page opens with.
//!
//! Plain constants only: xtask compiles this file into its e2e fixture generator (`#[path]`), so the
//! browser tests check the page's real opening state against ik-core without repeating it.

/// Opening target x (cm): forward from the base.
pub const X_CM: f32 = 20.0;
/// Opening target y (cm): to the left of the base.
pub const Y_CM: f32 = 0.0;
/// Opening target z (cm): up from the table.
pub const Z_CM: f32 = 5.0;
/// Opening value of the tool pitch box (°), used once the policy is switched to a fixed angle.
/// −90° is the tool pointing straight down, the same as auto pitch's preference.
pub const PITCH_DEG: f32 = -90.0;
