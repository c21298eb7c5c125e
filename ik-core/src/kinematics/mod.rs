//! Forward and inverse kinematics.

pub mod batch;
pub mod forward;
pub mod inverse;
mod pitch;
pub mod target;
