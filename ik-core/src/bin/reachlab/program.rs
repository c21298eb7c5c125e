//! `reachlab program FILE.json`: plan a program on the arm from its home pose; a summary, or with
//! `--csv` the timed joint samples at 50 Hz, or with `--console` the lines that store it on the
//! arm (`M800`–`M802`, see `ik_core::proto::text`).

use std::path::Path;
use std::time::Instant;

use ik_core::Arm;
use ik_core::motion::TICK_HZ;
use ik_core::program::file::{Program, ProgramError};
use ik_core::program::stored::{ProgramName, StoredGoal, StoredProgram};
use ik_core::program::{Phase, Trajectory};
use serde::Serialize;

use crate::args::ProgramArgs;
use crate::csv::{FileKind, read_bounded};
use crate::output::{EXIT_OK, Failure, Out, fixed, write_fixed};

/// Largest program file read (bytes): a program of a thousand waypoints is about 200 KB.
pub const MAX_PROGRAM_FILE_BYTES: u64 = 1_000_000;

/// The CSV's header: time, the six joints in `Joint::ALL` order, the tool tip.
pub const CSV_HEADER: &str =
    "t_s,j1_deg,j2_deg,j3_deg,j4_deg,j5_deg,j6_deg,tip_x_cm,tip_y_cm,tip_z_cm";

#[derive(Serialize)]
struct WaypointJson<'a> {
    name: &'a str,
    arrives_s: f32,
    leaves_s: f32,
    joints_deg: [f32; 6],
    tip_cm: [f32; 3],
}

#[derive(Serialize)]
struct ProgramJson<'a> {
    name: &'a str,
    waypoints: Vec<WaypointJson<'a>>,
    segments: usize,
    duration_s: f32,
    samples: usize,
    speed_scale: f32,
    plan_ms: f64,
}

/// The text of `path` (`-` for stdin), at most [`MAX_PROGRAM_FILE_BYTES`].
fn read(path: &Path) -> Result<String, Failure> {
    read_bounded(
        path,
        &FileKind {
            noun: "program",
            examples: "assets/programs/",
            too_large: "bad_program_file",
            max_bytes: MAX_PROGRAM_FILE_BYTES,
        },
    )
}

/// A program error as a failure: exit 2, the sentence, and for JSON the line and column or the
/// waypoint.
fn failure(e: &ProgramError, shown: &str) -> Failure {
    let mut f = Failure::new(e.code(), format!("{shown}: {e}")).with("file", shown);
    match e {
        ProgramError::Syntax { line, column, .. } => {
            f = f.with("line", line).with("column", column);
        }
        ProgramError::Waypoint { index, name, .. } => {
            f = f.with("waypoint", name).with("waypoint_index", index);
        }
        ProgramError::Infeasible { name, error } => {
            f = f
                .with("waypoint", name)
                .with("waypoint_index", error.waypoint);
        }
        _ => {}
    }
    f
}

/// `reachlab program`.
pub fn run(arm: &Arm, args: &ProgramArgs, json: bool) -> Result<u8, Failure> {
    let shown = args.file.display().to_string();
    let text = read(&args.file)?;
    let program = Program::from_json(&text).map_err(|e| failure(&e, &shown))?;
    let started = Instant::now();
    let trajectory = program
        .plan(arm, arm.home)
        .map_err(|e| failure(&e, &shown))?;
    let plan_ms = started.elapsed().as_secs_f64() * 1e3;
    let trajectory = trajectory
        .with_speed_scale(args.speed)
        .map_err(|e| Failure::new("bad_arguments", format!("--speed: {e}")))?;
    let mut out = Out::new();
    if args.console {
        write_console(&program, &mut out)?;
    } else if args.csv {
        write_csv(&trajectory, &mut out)?;
    } else if json {
        out.json(&summary(&program, &trajectory, plan_ms))?;
    } else {
        write_text(&program, &trajectory, plan_ms, &mut out)?;
    }
    out.finish()?;
    Ok(EXIT_OK)
}

/// The console lines that upload and store `program` on the arm (`M800`, an `M801` per
/// waypoint, `M802` with the CRC the arm must find), in the stored program's units: what the
/// arm stores is what was planned here, to its 0.01° and 0.1 mm.
fn write_console(program: &Program, out: &mut Out) -> Result<(), Failure> {
    // A name is only a label: the console's quotes and comment sign cannot be in it.
    let name: String = program
        .name
        .chars()
        .map(|c| match c {
            '"' => '\'',
            ';' => ',',
            c => c,
        })
        .collect();
    let name = ProgramName::lossy(&name);
    let stored = StoredProgram::from_waypoints(name.as_str(), &program.limits, &program.waypoints)
        .map_err(|e| Failure::new("bad_program_file", format!("cannot store on the arm: {e}")))?;
    let centi = |v: i16| f32::from(v) / 100.0;
    let unit = |v: u32| v as f32 / 100.0;
    let l = stored.limits;
    out.line(format!(
        "M800 N{} F{} A{} V{} C{} \"{}\"",
        stored.len(),
        unit(l.speed_cdeg_s),
        unit(l.accel_cdeg_s2),
        unit(l.line_speed_tenth_mm_s),
        unit(l.line_accel_tenth_mm_s2),
        stored.name.as_str()
    ))?;
    for (i, w) in stored.waypoints().iter().enumerate() {
        let mut line = format!("M801 I{i}");
        match w.goal {
            StoredGoal::Tip {
                x,
                y,
                z,
                pitch,
                wrist_roll,
                gripper,
            } => {
                line += &format!(" X{} Y{} Z{}", centi(x), centi(y), centi(z));
                for (letter, v) in [('P', pitch), ('R', wrist_roll), ('G', gripper)] {
                    if let Some(v) = v {
                        line += &format!(" {letter}{}", centi(v));
                    }
                }
            }
            StoredGoal::Joints(j) => {
                for (letter, v) in "BSEWRG".chars().zip(j) {
                    line += &format!(" {letter}{}", centi(v));
                }
            }
        }
        line += &format!(" L{} T{}", u8::from(w.line), w.dwell_ms);
        out.line(&line)?;
    }
    out.line(format!("M802 C{:08x}", stored.crc()))
}

/// Every tick's sample as a CSV row.
fn write_csv(trajectory: &Trajectory, out: &mut Out) -> Result<(), Failure> {
    out.line(CSV_HEADER)?;
    let mut row = String::with_capacity(96);
    for s in trajectory.samples() {
        row.clear();
        write_fixed(&mut row, s.t_s, 2);
        for a in s.pose.to_degrees() {
            row.push(',');
            write_fixed(&mut row, a, 3);
        }
        for c in s.tip {
            row.push(',');
            write_fixed(&mut row, c, 3);
        }
        out.line(&row)?;
    }
    Ok(())
}

/// When the run arrives at and leaves each waypoint (s, at the speed scale). A waypoint no move
/// reaches (it is where the one before was) is arrived at when that one is left.
fn visits(program: &Program, trajectory: &Trajectory) -> Vec<(f32, f32)> {
    let scale = trajectory.speed_scale();
    let mut clock = 0.0f32;
    let mut times = Vec::with_capacity(program.waypoints.len());
    for i in 0..program.waypoints.len() {
        let mut arrives = clock;
        let mut leaves = None;
        for seg in trajectory.segments().iter().filter(|s| s.waypoint == i) {
            match seg.phase {
                Phase::Dwell => leaves = Some(seg.end_s()),
                Phase::Move | Phase::SafeStart => arrives = seg.end_s(),
            }
        }
        let leaves = leaves.unwrap_or(arrives);
        clock = leaves;
        times.push((arrives / scale, leaves / scale));
    }
    times
}

fn summary<'a>(program: &'a Program, trajectory: &Trajectory, plan_ms: f64) -> ProgramJson<'a> {
    let times = visits(program, trajectory);
    let waypoints = program
        .names
        .iter()
        .zip(&times)
        .map(|(name, &(arrives_s, leaves_s))| {
            let s = trajectory.sample(leaves_s);
            WaypointJson {
                name,
                arrives_s,
                leaves_s,
                joints_deg: s.pose.to_degrees(),
                tip_cm: s.tip,
            }
        })
        .collect();
    ProgramJson {
        name: &program.name,
        waypoints,
        segments: trajectory.segments().len(),
        duration_s: trajectory.duration_s(),
        samples: trajectory.ticks() + 1,
        speed_scale: trajectory.speed_scale(),
        plan_ms,
    }
}

fn write_text(
    program: &Program,
    trajectory: &Trajectory,
    plan_ms: f64,
    out: &mut Out,
) -> Result<(), Failure> {
    let s = summary(program, trajectory, plan_ms);
    let name = if s.name.is_empty() {
        "(unnamed)"
    } else {
        s.name
    };
    out.line(format_args!("program     {name}"))?;
    out.line(format_args!(
        "plan        {} waypoints, {} segments, {} s at speed x{} ({} samples at {TICK_HZ} Hz), planned in {plan_ms:.1} ms",
        s.waypoints.len(),
        s.segments,
        fixed(s.duration_s, 2),
        s.speed_scale,
        s.samples
    ))?;
    out.line("")?;
    out.line(format_args!(
        "{:<3} {:<22} {:>9} {:>9}   {}",
        "#", "waypoint", "arrive s", "leave s", "tip (cm)"
    ))?;
    for (i, w) in s.waypoints.iter().enumerate() {
        out.line(format_args!(
            "{:<3} {:<22} {:>9} {:>9}   {}",
            i + 1,
            w.name,
            fixed(w.arrives_s, 2),
            fixed(w.leaves_s, 2),
            crate::output::xyz(w.tip_cm, 1)
        ))?;
    }
    out.line("")?;
    out.line("The run starts from the arm's home pose with a slow move to the first waypoint; --csv writes every sample.")?;
    Ok(())
}
