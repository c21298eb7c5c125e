//! `reachlab fk J1 J2 J3 J4`: joint angles to the tool tip and every frame origin.

use ik_core::{Arm, IkError, Joints};
use serde::Serialize;

use crate::args::FkArgs;
use crate::output::{EXIT_OK, Failure, Out, fixed, xyz};

/// Frame names, in `Chain::frames` order.
const FRAME_NAMES: [&str; 5] = ["base", "shoulder", "elbow", "wrist", "tool"];

#[derive(Serialize)]
struct FrameJson {
    name: &'static str,
    origin: [f32; 3],
}

#[derive(Serialize)]
struct FkJson {
    joints_deg: [f32; 4],
    tip_cm: [f32; 3],
    pitch_deg: f32,
    frames_cm: Vec<FrameJson>,
    within_limits: bool,
    limit_warning: Option<String>,
    servo_us: Option<[f32; 6]>,
}

/// A note on the first joint outside its range, if any.
fn limit_note(arm: &Arm, joints: &Joints) -> Option<String> {
    match arm.check_limits(&arm.held(*joints)) {
        Err(IkError::JointLimit {
            joint,
            angle,
            min,
            max,
        }) => Some(format!(
            "{joint} at {:.1}° is outside its range {:.1}° to {:.1}°; the pose was computed anyway, but the arm cannot take it",
            angle.to_degrees(),
            min.to_degrees(),
            max.to_degrees()
        )),
        Err(other) => Some(other.to_string()),
        Ok(_) => None,
    }
}

/// `reachlab fk`.
pub fn run(arm: &Arm, args: &FkArgs, json: bool) -> Result<u8, Failure> {
    let deg = [args.j1, args.j2, args.j3, args.j4];
    if deg.iter().any(|a| !a.is_finite()) {
        return Err(Failure::new(
            "not_finite",
            "joint angles must be finite numbers of degrees",
        ));
    }
    let joints = Joints::from_degrees(deg);
    let chain = arm.forward(&joints);
    let tip = chain.tip();
    let pitch = arm.tool_pitch(&joints).to_degrees();
    let frames = chain.frames();
    let note = limit_note(arm, &joints);
    let servo_us = arm.pulses_us(&joints).ok();

    let mut out = Out::new();
    if json {
        out.json(&FkJson {
            joints_deg: deg,
            tip_cm: tip,
            pitch_deg: pitch,
            frames_cm: FRAME_NAMES
                .iter()
                .zip(frames.iter())
                .map(|(name, f)| FrameJson {
                    name,
                    origin: f.origin.to_array(),
                })
                .collect(),
            within_limits: note.is_none(),
            limit_warning: note,
            servo_us,
        })?;
    } else {
        out.line(format_args!(
            "joints      base {}°, shoulder {}°, elbow {}°, wrist pitch {}°",
            deg[0], deg[1], deg[2], deg[3]
        ))?;
        out.line(format_args!("tip         {} cm", xyz(tip, 4)))?;
        out.line(format_args!("tool pitch  {}°", fixed(pitch, 4)))?;
        match servo_us {
            Some(p) => out.line(format_args!(
                "servos      {:.1} {:.1} {:.1} {:.1} {:.1} {:.1} µs (base … gripper)",
                p[0], p[1], p[2], p[3], p[4], p[5]
            ))?,
            None => out.line("servos      (a pulse would be outside a servo's range)")?,
        }
        out.line("")?;
        out.line("frame origins (cm)")?;
        for (name, f) in FRAME_NAMES.iter().zip(frames.iter()) {
            let o = f.origin;
            out.line(format_args!(
                "  {name:<9} {:>9} {:>9} {:>9}",
                fixed(o[0], 4),
                fixed(o[1], 4),
                fixed(o[2], 4)
            ))?;
        }
        if let Some(n) = &note {
            out.line("")?;
            out.line(format_args!("note: {n}"))?;
        }
    }
    out.finish()?;
    Ok(EXIT_OK)
}
