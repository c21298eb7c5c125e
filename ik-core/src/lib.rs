#![doc = include_str!("../README.md")]
#![no_std]
#![warn(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

#[cfg(not(any(feature = "std", feature = "libm")))]
compile_error!(
    "ik-core needs a maths backend: enable the `std` feature (default) or `libm` (no_std targets)"
);

pub mod arm;
#[cfg(feature = "calibrate")]
pub mod calibrate;
mod error;
pub mod error_model;
pub mod joints;
pub mod kinematics;
#[cfg(feature = "lab")]
pub mod lab;
#[cfg(feature = "lesson")]
pub mod lesson;
pub mod math;
pub mod metrics;
pub mod motion;
pub mod opening;
pub mod program;
#[cfg(feature = "proto")]
pub mod proto;
pub mod servo;
pub mod urdf;
pub mod workspace;

pub use arm::{Arm, ArmError, JointLimit};
pub use error::IkError;
pub use joints::{Joint, Joints, Pose};
pub use kinematics::batch::{BatchStatus, JointColumns, LengthMismatch};
pub use kinematics::forward::{Chain, Frame};
pub use kinematics::inverse::Solver;
pub use kinematics::target::{
    Branch, Candidate, Elbow, MAX_COORDINATE_CM, MAX_PITCH_DEG, PitchPolicy, Reach, Solution,
    Solutions, Target,
};
pub use servo::{Calibration, ServoChannel, ServoError};
pub use workspace::{
    DexterityMap, DexteritySummary, EnvelopeGrid, MapSizeMismatch, PitchInterval, PitchSet,
    PlaneGrid, PlaneMap, Sensitivity,
};
