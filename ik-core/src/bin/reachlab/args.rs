//! The command line: what `reachlab` accepts, and the help text that explains it.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

const ABOUT: &str = "Inverse and forward kinematics, servo pulses, URDF and accuracy statistics \
for the reachlab tabletop arm. Centimetres and degrees throughout.";

const EXAMPLES: &str = "\
Examples:
  reachlab solve 10 0 30                 joints and servo pulses for a target (cm)
  reachlab solve 5 -10 30 --pitch -45    the same with a fixed tool pitch (degrees)
  reachlab solve --csv targets.csv       many targets at once (CSV in, CSV out)
  reachlab fk 0 90 0 0 --json            where the tool tip is for four joint angles
  reachlab stats table1.csv              positioning error table and summary (paper's Table II/IV)
  reachlab plot reach table1.csv --svg fig3.svg   the paper's Figure 3 as SVG (also xy, axes)
  reachlab arm > my-arm.json             the paper's arm as a file to edit; then
  reachlab --arm my-arm.json solve 10 0 30
  reachlab urdf > reachlab.urdf          the arm for RViz, MoveIt or Gazebo
  reachlab program assets/programs/pick-and-place.json --csv > run.csv
                                         a program's joint samples at 50 Hz
  reachlab calibrate measured.csv --json > cal.json
                                         joint offsets fitted to measurements, a corrected arm
  reachlab lesson check my-lesson.json   validate a lesson file and list its steps

Exit codes: 0 success; 1 some CSV rows were malformed (the rest were processed);
2 the command failed (unreachable target, bad file, bad arguments).";

/// The `reachlab` command line.
#[derive(Debug, Parser)]
#[command(name = "reachlab", version, about = ABOUT, after_help = EXAMPLES)]
pub struct Cli {
    /// Arm description to use instead of the paper's arm: a JSON file as `reachlab arm` prints it.
    #[arg(long, global = true, value_name = "FILE")]
    pub arm: Option<PathBuf>,

    /// Print machine-readable JSON on stdout instead of text (errors too, as {"error", "code"}).
    #[arg(long, global = true)]
    pub json: bool,

    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Joint angles and servo pulses that put the tool tip at X Y Z (cm).
    #[command(after_help = SOLVE_HELP)]
    Solve(SolveArgs),
    /// Tool-tip position, tool pitch and frame origins for four joint angles (degrees).
    #[command(after_help = FK_HELP)]
    Fk(FkArgs),
    /// Positioning error of measured against target positions: per-row table and summary.
    #[command(after_help = STATS_HELP)]
    Stats(StatsArgs),
    /// Draw a figure of an experiment (Table I format) as SVG: xy (Fig. 2), reach (Fig. 3), axes.
    #[command(after_help = PLOT_HELP)]
    Plot(PlotArgs),
    /// Write the arm as a URDF robot description (metres, radians) to stdout.
    #[command(after_help = URDF_HELP)]
    Urdf,
    /// Print the arm description as JSON: a file to edit and pass back with --arm.
    #[command(after_help = ARM_HELP)]
    Arm,
    /// Plan a program (waypoints in JSON): a summary, or with --csv its joint samples at 50 Hz.
    #[command(after_help = PROGRAM_HELP)]
    Program(ProgramArgs),
    /// Fit joint offsets (and where the data allow, gravity sag and link lengths) to measured
    /// positions (Table I format): before/after error and the corrected arm.
    #[command(after_help = CALIBRATE_HELP)]
    Calibrate(CalibrateArgs),
    /// Lesson files (the page's guided lessons): `check` validates one and lists its steps.
    #[command(subcommand)]
    Lesson(LessonCommand),
}

const LESSON_CHECK_HELP: &str = "\
The file format is in docs/LESSONS.md; assets/lessons/ has examples. A bad file exits 2 with
the reason, and its line and column (in --json, as \"line\" and \"column\").

Examples:
  reachlab lesson check assets/lessons/joint-limits.json
  reachlab lesson check my-lesson.json --json";

/// `reachlab lesson …`.
#[derive(Debug, Subcommand)]
pub enum LessonCommand {
    /// Validate a lesson file and list its steps with their tasks and checks.
    #[command(after_help = LESSON_CHECK_HELP)]
    Check(LessonCheckArgs),
}

/// `reachlab lesson check`.
#[derive(Debug, Args)]
pub struct LessonCheckArgs {
    /// Lesson file (JSON, `-` reads stdin).
    #[arg(value_name = "FILE.json")]
    pub file: PathBuf,
}

const CALIBRATE_HELP: &str = "\
Input: the CSV that `stats` reads (the paper's Table I; optionally columns j1_deg..j4_deg,
the joints commanded). A row without joints is taken as commanded by the IK solution of its
target on the arm (--arm, else the paper's), with auto pitch nearest straight down, as `solve`
gives it. Rows not measured yet are left out; malformed rows are reported as for `stats` and
make the exit code 1.

The model: actual joint = commanded + offset, plus gravity sag (compliance x gravity torque of
the link and servo masses: the arm's own sag and masses when it has them, else
ik_core::error_model's defaults), on an arm whose base height and link lengths may be off. Levenberg-Marquardt fits what the rows can identify, in the order
offsets, sag, lengths; every parameter they cannot (its effect lost in the noise, or tangled
with the others: condition number over 100) is held at zero and named in a warning.

Output (cm and degrees): the offsets (base first, in `solve`'s convention: actual = commanded +
offset), the RMS error before and after, leave-one-out cross-validated RMS (each row predicted
by a fit of the others: what to expect on new targets), the error model's sag scale and
backlash and the share of the error they explain, and the corrected arm: offsets in the
servos' zero pulses, corrected lengths, the fitted sag (its `sag` object, which the pulses
compensate), limits narrowed where a shifted servo no longer reaches them. A sag the rows
cannot identify is held at the arm's own (none for a rigid arm).

JSON keys: offsets_deg, rms_before_cm, rms_after_cm, rms_arm_cm, cross_validated_rms_cm,
sag_deg_per_nm, length_corrections_cm, fitted, unidentifiable, uncertain, condition_number,
warnings, rows, error_model, arm (pass it back with --arm), skipped.

Examples:
  reachlab calibrate tests/data/table1-target-vs-actual.csv
  reachlab calibrate measured.csv --json | jq .arm > calibrated-arm.json
  reachlab --arm calibrated-arm.json solve 10 0 30";

/// `reachlab calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// CSV file in the paper's Table I format (`-` reads stdin).
    #[arg(value_name = "FILE.csv")]
    pub file: PathBuf,

    /// Fit no gravity-sag compliances.
    #[arg(long)]
    pub no_sag: bool,

    /// Fit no base-height or link-length corrections.
    #[arg(long)]
    pub no_lengths: bool,
}

const SOLVE_HELP: &str = "\
The base frame has its origin on the table at the centre of the base: x forward, y left, z up.
Tool pitch is the hand's elevation above the horizontal: -90 points straight down, 0 straight
out, 90 straight up. With --pitch auto (the default) the pitch nearest --prefer (default -90,
straight down) that reaches the target within every joint limit is used.

Joints are printed base first: base yaw, shoulder, elbow, wrist pitch (degrees); servo pulses
for all six servos (base, shoulder, elbow, wrist pitch, wrist roll, gripper), in microseconds.
An unreachable target exits with code 2 and says why.

CSV mode (--csv FILE, or --csv - for stdin): the first line is a header naming the columns
x,y,z and optionally pitch, in any order (x_cm, y_cm, z_cm, pitch_deg are accepted too). An
empty pitch takes --pitch; `auto` means auto pitch. One output row per input row, on stdout,
each answered as it is read:
  x,y,z,pitch_deg,j1_deg,j2_deg,j3_deg,j4_deg,s1_us,...,s6_us,branch,error
Unreachable targets are data: their numbers are empty and `error` says why. Malformed rows are
reported as `line N: ...` on stderr and in `error`, and make the exit code 1: a row with more or
fewer fields than the header, a field that is not a number (NaN and inf included), a coordinate
beyond +-10000 cm, a pitch beyond +-360 deg, a row over 1 MB. Fields may be quoted (\"12.5\",
with \"\" for a quote inside; a quoted field may hold a comma or a line break, and the row is
numbered by its first line); a quote left open makes only its own line malformed. A UTF-8
byte-order mark, CRLF line ends and blank lines are fine.

Negative numbers are fine as arguments (solve 5 -10 30); write -0.5 rather than -.5.

Examples:
  reachlab solve 10 0 30
  reachlab solve 10 0 30 --json
  reachlab solve 20 0 5 --pitch -90
  reachlab solve 10 5 30 --prefer 0
  reachlab solve --csv targets.csv > joints.csv
  printf 'x,y,z\\n10,0,30\\n' | reachlab solve --csv -";

const FK_HELP: &str = "\
Angles in degrees, base first. Base yaw 0 faces +x; shoulder is the upper arm's elevation
(90 = upright); elbow and wrist pitch are relative to the previous link (0 = straight,
positive bends upward). Poses outside the joint limits are computed anyway, with a note.

Examples:
  reachlab fk 0 90 0 0          the arm upright (tip at 0, 0, 47.5 for the paper's arm)
  reachlab fk 30 45 -30 -60 --json";

const STATS_HELP: &str = "\
Input: the paper's Table I format, a CSV with the header
  no,target_x_cm,target_y_cm,target_z_cm,actual_x_cm,actual_y_cm,actual_z_cm
Output: per row the Euclidean error (the paper's eq. 10 and Table II), the target's horizontal
reach sqrt(x^2 + y^2) and its reach class, then the mean, sample standard deviation (n - 1),
maximum and success rate overall and by class (a Table IV-style summary).

Success means an error at or under --tolerance (default 1.0 cm; the paper does not define it).
Reach classes (the paper names them but gives no thresholds): vertical up to --vertical-max
(default 0.5 cm), moderate up to --moderate-max (default 8 cm), extended beyond.
The columns may come in any order. Malformed rows are reported as `line N: ...` on stderr,
skipped, and make the exit code 1: a row with more or fewer fields than the header, a field that
is not a number (NaN and inf included), a coordinate beyond +-10000 cm, a row over 1 MB. The
summaries cover the other rows. Quoted fields, a UTF-8 byte-order mark, CRLF line ends and
blank lines are fine.

Examples:
  reachlab stats tests/data/table1-target-vs-actual.csv
  reachlab stats measured.csv --tolerance 2 --json";

const PLOT_HELP: &str = "\
Figures:
  xy     the paper's Figure 2: targets and measured tips in the XY plane, an arrow per row
  reach  the paper's Figure 3: error against the target's horizontal reach sqrt(x^2 + y^2),
         points coloured by reach class, with the least-squares line and its R^2
  axes   actual - target along x, y and z per row, and each axis's RMS: where the error is

Input: the CSV that `stats` reads (the paper's Table I; optionally a first line
`# reachlab experiment, version 1`, and columns j1_deg..j4_deg). Rows whose actual position
is empty are targets not measured yet: xy shows their target only, reach and axes leave them
out. Malformed rows are reported as `line N: ...` on stderr (the column, with --json, as
`column`), left out of the figure, and make the exit code 1. The same input gives the same
SVG, byte for byte, here and in the page.

--predicted (reach only): behind each point, the error model's prediction for that row — the
5th to 95th percentile of its Euclidean error by Monte Carlo (10^4 samples, seeded by the row's
number) at the joints it was commanded (its j1_deg..j4_deg, or its target solved on the arm) —
and in the legend how many rows lie inside. The servo sources the model holds (dead band,
resolution, backlash, PWM step, gravity sag) give millimetres; rows far outside point at
what it does not hold (zero offsets, lengths): see `reachlab calibrate`.

Examples:
  reachlab plot xy tests/data/table1-target-vs-actual.csv --svg fig2.svg
  reachlab plot reach measured.csv --svg - > fig3.svg
  reachlab plot reach measured.csv --predicted --svg fig3-predicted.svg";

const URDF_HELP: &str = "\
Joints base, shoulder, elbow, wrist_pitch, wrist_roll, gripper (revolute, limits from the arm)
and the fixed joint `tool` to the link `tool_tip`. The four active joints take exactly the
angles `reachlab solve` prints (converted to radians): at all-zero angles the arm points along
+x from the shoulder.

Examples:
  reachlab urdf > reachlab.urdf
  reachlab --arm my-arm.json urdf > my-arm.urdf";

const ARM_HELP: &str = "\
Lengths in cm, angles in degrees. Each joint has min_deg, max_deg, home_deg (for wrist roll
and gripper: the angle held during IK) and its servo calibration:
pulse_us = pulse_at_zero_us + (reversed ? -1 : 1) * us_per_deg * angle_deg.
The file is checked as the page and the firmware check it (lengths 0.1-500 cm, limits within
+-327 deg and the servo's pulse range, ...); a refusal names the number and what would do.
Files over 1 MB are refused unread; a UTF-8 byte-order mark (Notepad) is fine.

Examples:
  reachlab arm > my-arm.json
  reachlab --arm my-arm.json arm      check a file: prints it back, or says what is wrong";

const PROGRAM_HELP: &str = "\
The file: {\"format\": \"reachlab program\", \"version\": 1, \"name\": ..., \"limits\": {...},
\"waypoints\": [...]}; each waypoint has a name, either \"tip\" {x_cm, y_cm, z_cm, pitch_deg
(a number, -90 points down, or \"auto\")} or \"joints_deg\" (six angles: base, shoulder, elbow,
wrist pitch, wrist roll, gripper), \"move\" (\"joint\" or \"line\": a straight line of the
tip), \"dwell_s\" and, with \"tip\", \"gripper_deg\" and \"wrist_roll_deg\" (kept from the
waypoint before when left out). \"limits\" (optional): speed_dps, accel_dps2 for every joint,
line_speed_cm_s, line_accel_cm_s2 for the tip along a line. Examples: assets/programs/.

The run starts from the arm's home pose with a slow joint move (at most 30 deg/s) to the first
waypoint; every later move stops at its waypoint. The whole path is checked before anything
is printed: reach, joint limits, IK branch changes and jumps along lines, and the table (no
part of the arm below z = 0). A program that cannot run exits with code 2 naming the waypoint,
where on the way to it, and why; a malformed file gives the line and column.

--csv writes one row per 20 ms tick, the start and the end included:
  t_s,j1_deg,j2_deg,j3_deg,j4_deg,j5_deg,j6_deg,tip_x_cm,tip_y_cm,tip_z_cm

Examples:
  reachlab program assets/programs/pick-and-place.json
  reachlab program assets/programs/pick-and-place.json --csv > run.csv
  reachlab program my-program.json --speed 0.5 --csv
  reachlab --arm my-arm.json program my-program.json --json";

/// `reachlab program`.
#[derive(Debug, Args)]
pub struct ProgramArgs {
    /// Program file (JSON, `-` reads stdin).
    #[arg(value_name = "FILE.json")]
    pub file: PathBuf,

    /// Write the timed joint samples at 50 Hz as CSV on stdout instead of a summary.
    #[arg(long, conflicts_with = "console")]
    pub csv: bool,

    /// Write the console lines that store the program on the arm (M800, M801 per waypoint, M802
    /// with its CRC), to paste into a serial monitor, instead of a summary.
    #[arg(long)]
    pub console: bool,

    /// Run at this fraction of the program's speed (above 0, at most 1).
    #[arg(long, value_name = "SCALE", default_value_t = 1.0, value_parser = finite_number)]
    pub speed: f32,
}

/// `reachlab solve`.
#[derive(Debug, Args)]
pub struct SolveArgs {
    /// Target x (cm), forward from the base.
    #[arg(
        value_name = "X",
        allow_negative_numbers = true,
        value_parser = coordinate,
        required_unless_present = "csv",
        conflicts_with = "csv"
    )]
    pub x: Option<f32>,

    /// Target y (cm), to the left of the base.
    #[arg(
        value_name = "Y",
        allow_negative_numbers = true,
        value_parser = coordinate,
        required_unless_present = "csv",
        conflicts_with = "csv"
    )]
    pub y: Option<f32>,

    /// Target z (cm), up from the table.
    #[arg(
        value_name = "Z",
        allow_negative_numbers = true,
        value_parser = coordinate,
        required_unless_present = "csv",
        conflicts_with = "csv"
    )]
    pub z: Option<f32>,

    /// Tool pitch in degrees (-90 = straight down), or `auto` to choose the reaching pitch nearest --prefer.
    #[arg(
        long,
        value_name = "DEG|auto",
        default_value = "auto",
        allow_negative_numbers = true,
        value_parser = pitch_arg
    )]
    pub pitch: PitchArg,

    /// With auto pitch: the pitch to get as close to as the arm allows (degrees) [default: -90].
    #[arg(
        long,
        value_name = "DEG",
        allow_negative_numbers = true,
        value_parser = angle
    )]
    pub prefer: Option<f32>,

    /// Solve every row of a CSV file (`-` reads stdin) instead of one target.
    #[arg(long, value_name = "FILE|-")]
    pub csv: Option<PathBuf>,
}

/// `reachlab fk`.
#[derive(Debug, Args)]
pub struct FkArgs {
    /// Base yaw (degrees); 0 faces +x, positive turns toward +y.
    #[arg(value_name = "J1", allow_negative_numbers = true, value_parser = angle)]
    pub j1: f32,
    /// Shoulder (degrees): the upper arm's elevation, 90 upright.
    #[arg(value_name = "J2", allow_negative_numbers = true, value_parser = angle)]
    pub j2: f32,
    /// Elbow (degrees): relative to the upper arm, 0 straight, positive up.
    #[arg(value_name = "J3", allow_negative_numbers = true, value_parser = angle)]
    pub j3: f32,
    /// Wrist pitch (degrees): relative to the forearm, 0 straight, positive up.
    #[arg(value_name = "J4", allow_negative_numbers = true, value_parser = angle)]
    pub j4: f32,
}

/// `reachlab stats`.
#[derive(Debug, Args)]
pub struct StatsArgs {
    /// CSV file in the paper's Table I format (`-` reads stdin).
    #[arg(value_name = "FILE.csv")]
    pub file: PathBuf,

    /// Largest error (cm) that counts as a success.
    #[arg(long, value_name = "CM", default_value_t = 1.0, value_parser = non_negative)]
    pub tolerance: f32,

    /// Largest horizontal reach (cm) of a "vertical" target.
    #[arg(long, value_name = "CM", default_value_t = 0.5, value_parser = non_negative)]
    pub vertical_max: f32,

    /// Largest horizontal reach (cm) of a "moderate" target; beyond it, "extended".
    #[arg(long, value_name = "CM", default_value_t = 8.0, value_parser = non_negative)]
    pub moderate_max: f32,
}

/// The figures `plot` draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum PlotKind {
    /// Figure 2: target and actual in the XY plane.
    Xy,
    /// Figure 3: error against horizontal reach, with the trend.
    Reach,
    /// The deviation along x, y and z per row.
    Axes,
}

/// `reachlab plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// Which figure.
    #[arg(value_name = "KIND", value_enum)]
    pub kind: PlotKind,

    /// CSV file in the paper's Table I format (`-` reads stdin).
    #[arg(value_name = "FILE.csv")]
    pub file: PathBuf,

    /// Where to write the SVG (`-` writes it to stdout).
    #[arg(long, value_name = "OUT.svg|-")]
    pub svg: PathBuf,

    /// Largest horizontal reach (cm) of a "vertical" target (the reach figure's colours).
    #[arg(long, value_name = "CM", default_value_t = 0.5, value_parser = non_negative)]
    pub vertical_max: f32,

    /// Largest horizontal reach (cm) of a "moderate" target; beyond it, "extended".
    #[arg(long, value_name = "CM", default_value_t = 8.0, value_parser = non_negative)]
    pub moderate_max: f32,

    /// reach only: draw the error model's predicted 5-95 % band and median per row (on the
    /// paper's arm, or the one --arm gives).
    #[arg(long)]
    pub predicted: bool,
}

/// The `--pitch` value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PitchArg {
    /// Choose the pitch.
    Auto,
    /// This pitch (degrees).
    Fixed(f32),
}

/// A finite number (rejects `nan`, `inf` and values too large for f32).
pub fn finite_number(s: &str) -> Result<f32, String> {
    let v: f32 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number; write it like 12.5 or -3"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!(
            "`{s}` is not a finite number; give an ordinary number"
        ))
    }
}

/// A coordinate (cm): finite and within the CSV readers' ±10 000 cm.
pub fn coordinate(s: &str) -> Result<f32, String> {
    let v = finite_number(s)?;
    let max = crate::csv::MAX_COORDINATE_CM;
    if v.abs() <= max {
        Ok(v)
    } else {
        Err(format!(
            "`{s}` is beyond ±{max:.0} cm, not a plausible coordinate; give centimetres"
        ))
    }
}

/// An angle (°): finite and within a full turn either way.
pub fn angle(s: &str) -> Result<f32, String> {
    let v = finite_number(s)?;
    let max = crate::csv::MAX_PITCH_DEG;
    if v.abs() <= max {
        Ok(v)
    } else {
        Err(format!(
            "`{s}` is beyond ±{max:.0}°; give an angle in degrees within a full turn"
        ))
    }
}

fn non_negative(s: &str) -> Result<f32, String> {
    let v = finite_number(s)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(format!(
            "`{s}` is negative; give a distance of 0 cm or more"
        ))
    }
}

/// `auto` or a finite number of degrees.
pub fn pitch_arg(s: &str) -> Result<PitchArg, String> {
    if s.trim().eq_ignore_ascii_case("auto") {
        Ok(PitchArg::Auto)
    } else {
        angle(s)
            .map(PitchArg::Fixed)
            .map_err(|e| format!("{e}, or `auto`"))
    }
}
