//! Forward and inverse kinematics.

pub mod batch;
pub mod forward;
pub mod inverse;
pub(crate) mod pitch;
pub mod target;
