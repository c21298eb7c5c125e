//! The target the page opens with: ik-core's [`ik_core::opening`], where xtask's browser-test
//! fixture reads the same values to check the page's opening state.

pub use ik_core::opening::{PITCH_DEG, X_CM, Y_CM, Z_CM};
