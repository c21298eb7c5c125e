//! `reachlab solve X Y Z`: one target to joints and servo pulses.

use std::fmt;

use ik_core::servo::ServoError;
use ik_core::{Arm, IkError, Joint, PitchPolicy, Solution, Solver, Target};
use serde::Serialize;

use crate::args::{PitchArg, SolveArgs};
use crate::output::{EXIT_OK, Failure, Out, fixed, xyz};

/// Why a target has no commandable pose.
#[derive(Clone, Copy, Debug)]
pub enum SolveError {
    /// No pose reaches it within the joint limits.
    Ik(IkError),
    /// A pose reaches it, but a servo cannot be driven there.
    Servo(ServoError),
}

impl SolveError {
    /// Stable machine-readable reason.
    pub fn code(&self) -> &'static str {
        match self {
            Self::Ik(e) => e.code(),
            Self::Servo(_) => "servo_range",
        }
    }
}

impl fmt::Display for SolveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Ik(e) => e.fmt(f),
            Self::Servo(e) => e.fmt(f),
        }
    }
}

/// A solved target, ready to print.
#[derive(Clone, Copy, Debug)]
pub struct Solved {
    /// The pose.
    pub solution: Solution,
    /// All six servo pulses (µs), base first.
    pub servo_us: [f32; 6],
    /// Tool tip of the pose by forward kinematics (cm).
    pub tip: [f32; 3],
}

/// The pitch policy the command line asks for.
pub fn policy(pitch: PitchArg, prefer: Option<f32>) -> Result<PitchPolicy, Failure> {
    match (pitch, prefer) {
        (PitchArg::Fixed(_), Some(_)) => Err(Failure::new(
            "bad_arguments",
            "--prefer only applies to auto pitch; drop --prefer, or use --pitch auto",
        )),
        (PitchArg::Fixed(p), None) => Ok(PitchPolicy::fixed_degrees(p)),
        (PitchArg::Auto, Some(p)) => Ok(PitchPolicy::auto_preferring_degrees(p)),
        (PitchArg::Auto, None) => Ok(PitchPolicy::auto()),
    }
}

/// Solves one target from the home pose, exactly as `Arm::solve` does, and maps it to servos.
pub fn solve_one(solver: &Solver, target: Target) -> Result<Solved, SolveError> {
    let arm = solver.arm();
    let solution = solver
        .solve_near(target, &arm.home.joints)
        .map_err(SolveError::Ik)?;
    // A pose solved exactly at a limit may lie a hair past it (the solver's slack); the limit
    // check moves it onto the limit, so the servo gets its end pulse rather than an error.
    let pose = arm
        .check_limits(&arm.held(solution.joints))
        .map_err(SolveError::Ik)?;
    let servo_us = arm.calibration.pulses_us(pose).map_err(SolveError::Servo)?;
    Ok(Solved {
        solution,
        servo_us,
        tip: arm.tip(&solution.joints),
    })
}

#[derive(Serialize)]
struct SolveJson {
    target_cm: [f32; 3],
    pitch_mode: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    preferred_pitch_deg: Option<f32>,
    joints_deg: [f32; 4],
    servo_us: [f32; 6],
    wrist_roll_deg: f32,
    gripper_deg: f32,
    pitch_deg: f32,
    branch: &'static str,
    tip_cm: [f32; 3],
    tip_error_cm: f32,
}

/// `reachlab solve X Y Z`.
pub fn run(arm: &Arm, args: &SolveArgs, json: bool) -> Result<u8, Failure> {
    let (Some(x), Some(y), Some(z)) = (args.x, args.y, args.z) else {
        // clap enforces X Y Z without --csv; this is only reached if that ever changes.
        return Err(Failure::new(
            "bad_arguments",
            "give the target as X Y Z in cm (e.g. `reachlab solve 10 0 30`), or use --csv FILE",
        ));
    };
    let pitch = policy(args.pitch, args.prefer)?;
    let target = Target::new(x, y, z).with_pitch(pitch);
    let solver = Solver::new(arm);
    let solved = solve_one(&solver, target).map_err(|e| {
        let mut f = Failure::new(e.code(), format!("cannot solve ({x}, {y}, {z}) cm: {e}"))
            .with("target_cm", [x, y, z]);
        if let SolveError::Ik(IkError::PitchInfeasible { nearest, .. }) = e {
            f = f.with("nearest_pitch_deg", nearest.to_degrees());
        }
        f
    })?;
    let s = solved.solution;
    let joints_deg = s.joints.to_degrees();
    let tip_error = ik_core::metrics::euclidean_error(solved.tip, [x, y, z]);
    let (mode, preferred) = match pitch {
        PitchPolicy::Fixed(_) => ("fixed", None),
        PitchPolicy::Auto { preferred } => ("auto", Some(preferred.to_degrees())),
    };

    let mut out = Out::new();
    if json {
        out.json(&SolveJson {
            target_cm: [x, y, z],
            pitch_mode: mode,
            preferred_pitch_deg: preferred,
            joints_deg,
            servo_us: solved.servo_us,
            wrist_roll_deg: arm.home.wrist_roll.to_degrees(),
            gripper_deg: arm.home.gripper.to_degrees(),
            pitch_deg: s.pitch.to_degrees(),
            branch: s.branch.name(),
            tip_cm: solved.tip,
            tip_error_cm: tip_error,
        })?;
    } else {
        out.line(format_args!("target      {} cm", xyz([x, y, z], 4)))?;
        let how = match preferred {
            Some(p) => format!("auto, the reaching pitch nearest {p:.1}°"),
            None => "fixed".to_owned(),
        };
        out.line(format_args!(
            "tool pitch  {}° ({how})",
            fixed(s.pitch.to_degrees(), 4)
        ))?;
        out.line(format_args!("branch      {}", s.branch))?;
        out.line("")?;
        out.line(format_args!(
            "{:<13} {:>11} {:>12}",
            "joint", "angle (°)", "servo (µs)"
        ))?;
        let held = [
            arm.home.wrist_roll.to_degrees(),
            arm.home.gripper.to_degrees(),
        ];
        for joint in Joint::ALL {
            let i = joint.index();
            let (angle, note) = if i < 4 {
                (joints_deg[i], "")
            } else {
                (held[i - 4], "  (held)")
            };
            out.line(format_args!(
                "{:<13} {:>11} {:>12.1}{note}",
                joint.name(),
                fixed(angle, 4),
                solved.servo_us[i]
            ))?;
        }
        out.line("")?;
        out.line(format_args!(
            "tip by FK   {} cm ({tip_error:.5} cm from the target)",
            xyz(solved.tip, 4)
        ))?;
    }
    out.finish()?;
    Ok(EXIT_OK)
}
