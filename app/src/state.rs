//! The page's state as plain data: what the form asks for, and what ik-core makes of it.
//!
//! Nothing here knows about Leptos or the DOM, so it is tested on the host like any library code;
//! the components only wire signals to these functions.
//!
//! - [`form`]: the target form's boxes read into a [`Request`], a refused box keeping its last
//!   good value ([`Form`]), and the joint-mode boxes ([`joint_entry`]);
//! - [`readout`]: the request solved on the arm, as the readouts show it ([`Readout`], [`Solved`]).
//!
//! The arm on screen moving towards the solved pose is the 3D view's ([`crate::stage`]).

pub mod form;
pub mod readout;

use ik_core::math::deg;
use ik_core::{Arm, Joint, Joints};

use crate::i18n::t;

pub use form::{
    Form, MAX_COORDINATE_CM, MAX_PITCH_DEG, NumberBox, PitchMode, Refusal, Request, Typed,
    joint_entry, parse_number, pitch_note, pitch_used_deg, read_box,
};
pub use readout::{Problem, Reached, Readout, Solved, distance_to_target, solve, solve_near};

/// Joint-mode sliders (°) as joints, each clamped into its limit.
#[must_use]
pub fn joints_from_sliders(arm: &Arm, degrees: [f32; 4]) -> Joints {
    let a: [f32; 4] = core::array::from_fn(|i| {
        let limit = arm.limits[i];
        let d = if degrees[i].is_finite() {
            degrees[i]
        } else {
            0.0
        };
        deg(d).clamp(limit.min, limit.max)
    });
    Joints::new(a[0], a[1], a[2], a[3])
}

/// A joint's name as a label or a sentence starts with it: "Base", "Wrist pitch".
#[must_use]
pub fn joint_title(joint: Joint) -> String {
    match joint {
        Joint::Base => t("state.joint_title_base"),
        Joint::Shoulder => t("state.joint_title_shoulder"),
        Joint::Elbow => t("state.joint_title_elbow"),
        Joint::WristPitch => t("state.joint_title_wrist_pitch"),
        Joint::WristRoll => t("state.joint_title_wrist_roll"),
        Joint::Gripper => t("state.joint_title_gripper"),
    }
}

/// A joint's name inside a sentence: "the {shoulder} stays at 90°".
#[must_use]
pub fn joint_word(joint: Joint) -> String {
    match joint {
        Joint::Base => t("state.joint_base"),
        Joint::Shoulder => t("state.joint_shoulder"),
        Joint::Elbow => t("state.joint_elbow"),
        Joint::WristPitch => t("state.joint_wrist_pitch"),
        Joint::WristRoll => t("state.joint_wrist_roll"),
        Joint::Gripper => t("state.joint_gripper"),
    }
}

/// A value with `decimals` places, without the "-0.00" that rounding a tiny negative gives.
#[must_use]
pub fn fixed(value: f32, decimals: usize) -> String {
    let text = format!("{value:.decimals$}");
    match text.strip_prefix('-') {
        Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_owned(),
        _ => text,
    }
}

#[cfg(test)]
mod tests;
