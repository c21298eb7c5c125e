//! The `reachlab` binary, run as a user would: arguments in, text/JSON/CSV out, exit codes.

use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Output, Stdio};

use ik_core::{Arm, PitchPolicy, Target};
use serde_json::Value;

const TABLE1: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../tests/data/table1-target-vs-actual.csv"
);

fn reachlab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_reachlab"))
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("reachlab runs")
}

/// reachlab started with `args`, its stdin, stdout and stderr piped.
fn spawn_reachlab(args: &[&str]) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_reachlab"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("reachlab runs")
}

fn reachlab_stdin(args: &[&str], input: &str) -> Output {
    let mut child = spawn_reachlab(args);
    // Written from another thread: reachlab answers rows while it reads, so a large input would
    // fill the output pipe before all of it were written.
    let mut stdin = child.stdin.take().unwrap();
    let input = input.to_owned();
    let writer = std::thread::spawn(move || stdin.write_all(input.as_bytes()));
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap().unwrap();
    out
}

fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).expect("stdout is UTF-8")
}

fn stderr(o: &Output) -> String {
    String::from_utf8(o.stderr.clone()).expect("stderr is UTF-8")
}

fn code(o: &Output) -> i32 {
    o.status.code().expect("exited normally, not by a signal")
}

fn json(o: &Output) -> Value {
    serde_json::from_str(&stdout(o))
        .unwrap_or_else(|e| panic!("stdout is not JSON ({e}): {}", stdout(o)))
}

fn nums(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap_or_else(|| panic!("not a number: {x}")))
        .collect()
}

/// A file in this test binary's scratch folder.
fn scratch(name: &str, contents: &str) -> PathBuf {
    let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::write(&path, contents).unwrap();
    path
}

#[test]
fn solve_json_matches_the_library() {
    let o = reachlab(&["solve", "10", "0", "30", "--json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let v = json(&o);
    let arm = Arm::paper();
    let s = arm.solve(Target::new(10.0, 0.0, 30.0)).unwrap();

    let joints = nums(&v["joints_deg"]);
    assert_eq!(joints.len(), 4);
    for (got, want) in joints.iter().zip(s.joints.to_degrees()) {
        assert!((got - f64::from(want)).abs() < 1e-4, "{joints:?}");
    }
    let servo = nums(&v["servo_us"]);
    assert_eq!(servo.len(), 6);
    assert!(
        servo.iter().all(|us| (500.0..=2500.0).contains(us)),
        "{servo:?}"
    );
    assert!((servo[0] - 1500.0).abs() < 0.01, "base faces +x: {servo:?}");
    assert!((v["pitch_deg"].as_f64().unwrap() - f64::from(s.pitch.to_degrees())).abs() < 1e-4);
    assert_eq!(v["branch"], s.branch.name());
    let tip = nums(&v["tip_cm"]);
    for (got, want) in tip.iter().zip([10.0, 0.0, 30.0]) {
        assert!((got - want).abs() < 1e-3, "{tip:?}");
    }
}

#[test]
fn solve_text_shows_joints_servos_branch_and_pitch() {
    let o = reachlab(&["solve", "20", "0", "5", "--pitch", "-90"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out = stdout(&o);
    let arm = Arm::paper();
    let s = arm
        .solve(Target::new(20.0, 0.0, 5.0).with_pitch(PitchPolicy::fixed_degrees(-90.0)))
        .unwrap();
    let d = s.joints.to_degrees();
    for (name, angle) in ["shoulder", "elbow", "wrist pitch"].iter().zip(&d[1..]) {
        let line = out
            .lines()
            .find(|l| l.starts_with(name))
            .unwrap_or_else(|| panic!("no {name} line in\n{out}"));
        assert!(line.contains(&format!("{angle:.4}")), "{line} vs {angle}");
    }
    assert!(out.contains(s.branch.name()), "{out}");
    assert!(out.contains("-90.0000°"), "{out}");
    assert!(out.contains("gripper"), "{out}");
    let pulses = arm.pulses_us(&s.joints).unwrap();
    assert!(out.contains(&format!("{:.1}", pulses[1])), "{out}");
}

#[test]
fn negative_coordinates_are_numbers_not_flags() {
    let o = reachlab(&["solve", "5", "-10", "30", "--json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let v = json(&o);
    assert_eq!(nums(&v["target_cm"]), [5.0, -10.0, 30.0]);
    let tip = nums(&v["tip_cm"]);
    assert!((tip[1] + 10.0).abs() < 1e-3, "{tip:?}");
    let want = Arm::paper().solve(Target::new(5.0, -10.0, 30.0)).unwrap();
    assert!((nums(&v["joints_deg"])[0] - f64::from(want.joints.to_degrees()[0])).abs() < 1e-4);

    // A negative pitch and preference, in both spellings.
    assert_eq!(
        code(&reachlab(&["solve", "-5", "-10", "20", "--prefer", "-45"])),
        0
    );
    assert_eq!(
        code(&reachlab(&["solve", "20", "0", "5", "--pitch=-90"])),
        0
    );
}

#[test]
fn unreachable_exits_2_with_the_reason() {
    let o = reachlab(&["solve", "60", "0", "11"]);
    assert_eq!(code(&o), 2);
    let err = stderr(&o);
    let reason = Arm::paper()
        .solve(Target::new(60.0, 0.0, 11.0))
        .unwrap_err()
        .to_string();
    assert!(err.contains(&reason), "stderr {err:?} lacks {reason:?}");
    assert!(stdout(&o).is_empty());

    let o = reachlab(&["solve", "60", "0", "11", "--json"]);
    assert_eq!(code(&o), 2);
    let v = json(&o);
    assert_eq!(v["code"], "out_of_reach");
    assert!(
        v["error"]
            .as_str()
            .unwrap()
            .contains("beyond the arm's reach")
    );
    assert!(stderr(&o).contains(&reason));
}

#[test]
fn bad_arguments_exit_2() {
    for args in [
        &["solve", "1", "2"][..],
        &["solve", "nan", "0", "30"],
        &["solve", "10", "0", "30", "--pitch", "steep"],
        &["solve", "10", "0", "30", "--pitch", "-90", "--prefer", "0"],
        &["fk", "0", "inf", "0", "0"],
        &["fk", "0", "90", "0"],
        &["stats", TABLE1, "--tolerance", "-1"],
        // Absurd numbers are refused as arguments, not computed with.
        &["solve", "1e30", "0", "30"],
        &["solve", "10", "-10000.5", "30"],
        &["solve", "10", "0", "30", "--pitch", "1e30"],
        &["solve", "10", "0", "30", "--prefer", "-400"],
        &["fk", "0", "400", "0", "0"],
    ] {
        let o = reachlab(args);
        assert_eq!(code(&o), 2, "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).is_empty(), "{args:?} says nothing");
    }
}

#[test]
fn csv_batch_reports_a_malformed_row_and_keeps_going() {
    let input = "x,y,z,pitch\r\n\
                 10,0,30,\r\n\
                 60,0,11,auto\r\n\
                 \r\n\
                 5,oops,30,\r\n\
                 20,0,5,-90\r\n\
                 1,2\r\n\
                 5,-10,30,\r\n";
    let path = scratch("batch.csv", input);
    let o = reachlab(&["solve", "--csv", path.to_str().unwrap()]);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("line 5:"), "{err}");
    assert!(err.contains("line 7:"), "{err}");

    let out = stdout(&o);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(
        lines[0],
        "x,y,z,pitch_deg,j1_deg,j2_deg,j3_deg,j4_deg,s1_us,s2_us,s3_us,s4_us,s5_us,s6_us,branch,error"
    );
    assert_eq!(lines.len(), 1 + 6, "one output row per data row:\n{out}");
    let arm = Arm::paper();
    let fields = |l: &str| -> Vec<String> { split_csv(l) };

    // Row 1: solved, joints to 4 decimals, as the library solves it.
    let r = fields(lines[1]);
    assert_eq!(r.len(), 16, "{r:?}");
    let s = arm.solve(Target::new(10.0, 0.0, 30.0)).unwrap();
    for (k, want) in s.joints.to_degrees().iter().enumerate() {
        let got: f64 = r[4 + k].parse().unwrap();
        assert!((got - f64::from(*want)).abs() < 1e-4, "{r:?}");
        assert!(r[4 + k].split('.').nth(1).unwrap().len() >= 4, "{r:?}");
    }
    assert_eq!(r[14], s.branch.name());
    assert_eq!(r[15], "");
    // Row 2: unreachable is data: numbers empty, reason in `error` (quoted, it has commas).
    let r = fields(lines[2]);
    assert_eq!(&r[..3], ["60", "0", "11"]);
    assert!(r[3..15].iter().all(String::is_empty), "{r:?}");
    assert!(r[15].contains("beyond the arm's reach"), "{r:?}");
    assert!(
        lines[2].ends_with('"'),
        "a reason with commas is quoted: {}",
        lines[2]
    );
    // Row 3 (line 5): malformed.
    let r = fields(lines[3]);
    assert!(r[..15].iter().all(String::is_empty), "{r:?}");
    assert!(r[15].starts_with("line 5: "), "{r:?}");
    // Row 4: fixed pitch.
    let r = fields(lines[4]);
    assert_eq!(r[3], "-90.0000");
    assert_eq!(r[15], "");
    // Row 5 (line 7): wrong column count.
    let r = fields(lines[5]);
    assert!(r[15].starts_with("line 7: "), "{r:?}");
    // Row 6: after the bad rows, still solved.
    let r = fields(lines[6]);
    assert_eq!(&r[..3], ["5", "-10", "30"]);
    assert_eq!(r[15], "");
}

#[test]
fn csv_from_stdin_all_good_exits_0() {
    let o = reachlab_stdin(
        &["solve", "--csv", "-"],
        "x,y,z\n10,0,30\n0,0,47.5\n80,0,0\n",
    );
    assert_eq!(code(&o), 0, "unreachable rows are data: {}", stderr(&o));
    let out = stdout(&o);
    assert_eq!(out.lines().count(), 4, "{out}");
    let upright = split_csv(out.lines().nth(2).unwrap());
    assert_eq!(upright[5], "90.0000", "{upright:?}");
    assert!(split_csv(out.lines().nth(3).unwrap())[15].contains("reach"));

    // JSON for the same.
    let o = reachlab_stdin(
        &["solve", "--csv", "-", "--json"],
        "x,y,z\n10,0,30\n80,0,0\n",
    );
    assert_eq!(code(&o), 0);
    let v = json(&o);
    assert_eq!(v["rows"].as_array().unwrap().len(), 2);
    assert_eq!(v["rows"][1]["code"], "out_of_reach");
}

#[test]
fn csv_bad_header_or_file_exits_2() {
    let o = reachlab_stdin(&["solve", "--csv", "-"], "a,b,c\n1,2,3\n");
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("header"), "{}", stderr(&o));
    let o = reachlab_stdin(&["solve", "--csv", "-"], "");
    assert_eq!(code(&o), 2);
    let o = reachlab(&["solve", "--csv", "/nonexistent/targets.csv"]);
    assert_eq!(code(&o), 2);
    assert!(
        stderr(&o).contains("/nonexistent/targets.csv"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn fk_json_tip_matches_the_library() {
    let o = reachlab(&["fk", "30", "45", "-30", "-60", "--json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let v = json(&o);
    let joints = ik_core::Joints::from_degrees([30.0, 45.0, -30.0, -60.0]);
    let arm = Arm::paper();
    let want = arm.tip(&joints);
    let tip = nums(&v["tip_cm"]);
    assert_eq!(tip.len(), 3);
    for (g, w) in tip.iter().zip(want) {
        assert!((g - f64::from(w)).abs() < 1e-5, "{tip:?} vs {want:?}");
    }
    assert!((v["pitch_deg"].as_f64().unwrap() + 45.0).abs() < 1e-4);
    let frames = v["frames_cm"].as_array().unwrap();
    assert_eq!(frames.len(), 5);
    assert_eq!(nums(&frames[1]["origin"]), [0.0, 0.0, 11.0]);
    assert_eq!(nums(&frames[4]["origin"]), tip);

    // The upright pose in text.
    let o = reachlab(&["fk", "0", "90", "0", "0"]);
    assert_eq!(code(&o), 0);
    assert!(
        stdout(&o).contains("0.0000, 0.0000, 47.5000"),
        "{}",
        stdout(&o)
    );
}

/// The paper's Table II, to 0.01 cm, and its overall mean and maximum.
const TABLE2: [f64; 10] = [0.00, 3.00, 8.06, 4.24, 4.58, 9.22, 6.16, 8.94, 9.49, 8.60];

#[test]
fn stats_reproduces_table_ii() {
    let o = reachlab(&["stats", TABLE1, "--json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let v = json(&o);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 10);
    for (i, (row, want)) in rows.iter().zip(TABLE2).enumerate() {
        assert_eq!(row["no"], i + 1);
        let e = row["error_cm"].as_f64().unwrap();
        assert!((e - want).abs() < 0.005, "row {}: {e} vs {want}", i + 1);
        assert!(row["target_cm"].as_array().unwrap().len() == 3);
        assert!(row["actual_cm"].as_array().unwrap().len() == 3);
        assert!(row["horizontal_reach_cm"].is_number());
        assert!(row["class"].is_string());
    }
    let overall = &v["overall"];
    assert_eq!(overall["n"], 10);
    assert!(
        (overall["mean_cm"].as_f64().unwrap() - 6.23).abs() < 0.005,
        "{overall}"
    );
    assert!(
        (overall["max_cm"].as_f64().unwrap() - 9.49).abs() < 0.005,
        "{overall}"
    );
    // Sample standard deviation (n - 1) of the exact errors.
    let exact: Vec<f64> = [0.0f64, 9.0, 65.0, 18.0, 21.0, 85.0, 38.0, 80.0, 90.0, 74.0]
        .iter()
        .map(|sq| sq.sqrt())
        .collect();
    let mean = exact.iter().sum::<f64>() / 10.0;
    let var = exact.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / 9.0;
    assert!(
        (overall["std_cm"].as_f64().unwrap() - var.sqrt()).abs() < 1e-4,
        "{overall}"
    );
    // Tolerance 1 cm: only row 1 (error 0) succeeds.
    assert!((overall["success_rate"].as_f64().unwrap() - 0.1).abs() < 1e-6);
    assert_eq!(v["tolerance_cm"], 1.0);
    assert_eq!(v["std"], "sample");
    let by = &v["by_class"];
    let n = |c: &str| by[c]["n"].as_u64().unwrap();
    assert_eq!((n("vertical"), n("moderate"), n("extended")), (2, 3, 5));
    assert!((by["vertical"]["mean_cm"].as_f64().unwrap() - 1.5).abs() < 1e-4);

    // The text table shows the same numbers.
    let o = reachlab(&["stats", TABLE1]);
    assert_eq!(code(&o), 0);
    let out = stdout(&o);
    assert!(out.contains("sample std"), "{out}");
    for (i, want) in TABLE2.iter().enumerate() {
        let line = out
            .lines()
            .find(|l| l.split_whitespace().next() == Some(&(i + 1).to_string()))
            .unwrap_or_else(|| panic!("no row {} in\n{out}", i + 1));
        assert!(
            line.trim_end().ends_with(&format!("{want:.2}")),
            "row {}: {line}",
            i + 1
        );
    }
    let overall_line = out.lines().find(|l| l.starts_with("overall")).unwrap();
    assert!(
        overall_line.contains("6.23") && overall_line.contains("9.49"),
        "{overall_line}"
    );
}

#[test]
fn stats_tolerance_and_classes_are_parameters() {
    let o = reachlab(&[
        "stats",
        TABLE1,
        "--json",
        "--tolerance",
        "5",
        "--moderate-max",
        "10",
    ]);
    assert_eq!(code(&o), 0);
    let v = json(&o);
    // Errors at or under 5 cm: 0.00, 3.00, 4.24, 4.58.
    assert!((v["overall"]["success_rate"].as_f64().unwrap() - 0.4).abs() < 1e-6);
    // Targets 10 cm out are now moderate.
    assert_eq!(v["by_class"]["moderate"]["n"], 6);
    assert_eq!(v["by_class"]["extended"]["n"], 2);
}

#[test]
fn stats_skips_malformed_rows_with_line_numbers() {
    let text = std::fs::read_to_string(TABLE1).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines.insert(3, "x,0,0,30,0,0,27");
    lines.insert(6, "9,1,2,3");
    let path = scratch("table1-broken.csv", &(lines.join("\r\n") + "\r\n"));
    let o = reachlab(&["stats", path.to_str().unwrap(), "--json"]);
    assert_eq!(code(&o), 1);
    let err = stderr(&o);
    assert!(err.contains("line 4:") && err.contains("line 7:"), "{err}");
    let v = json(&o);
    assert_eq!(v["overall"]["n"], 10, "the good rows still count");
    assert!((v["overall"]["mean_cm"].as_f64().unwrap() - 6.23).abs() < 0.005);

    let o = reachlab_stdin(&["stats", "-"], "no,x,y\n1,2,3\n");
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("header"), "{}", stderr(&o));
}

#[test]
fn arm_file_changes_the_answer() {
    let o = reachlab(&["arm"]);
    assert_eq!(code(&o), 0);
    let mut file: Value = json(&o);
    let round: Arm = serde_json::from_value(file.clone()).expect("`arm` prints a loadable arm");
    assert_eq!(round.l1, 12.0);

    file["l1_cm"] = 15.0.into();
    file["base_height_cm"] = 8.0.into();
    let path = scratch("longer-arm.json", &file.to_string());
    let p = path.to_str().unwrap();

    let paper = json(&reachlab(&["solve", "10", "0", "30", "--json"]));
    let o = reachlab(&["--arm", p, "solve", "10", "0", "30", "--json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let longer = json(&o);
    assert_ne!(paper["joints_deg"], longer["joints_deg"]);
    let arm: Arm = serde_json::from_value(file).unwrap();
    let want = arm.solve(Target::new(10.0, 0.0, 30.0)).unwrap();
    for (g, w) in nums(&longer["joints_deg"])
        .iter()
        .zip(want.joints.to_degrees())
    {
        assert!((g - f64::from(w)).abs() < 1e-4);
    }
    // FK uses it too: upright is now 8 + 15 + 12 + 12.5 = 47.5 high.
    let v = json(&reachlab(&[
        "fk", "0", "90", "0", "0", "--json", "--arm", p,
    ]));
    assert!((nums(&v["tip_cm"])[2] - 47.5).abs() < 1e-4);
    let v = json(&reachlab(&["fk", "0", "0", "0", "0", "--json", "--arm", p]));
    assert!((nums(&v["tip_cm"])[0] - 39.5).abs() < 1e-4);
}

#[test]
fn broken_arm_file_is_a_clear_error() {
    let o = reachlab(&["arm"]);
    let good = stdout(&o);
    let cases = [
        (
            "negative-l2.json",
            good.replace("\"l2_cm\": 12.0", "\"l2_cm\": -3.0"),
            "l2",
        ),
        (
            "not-json.json",
            "{ this is not json".to_owned(),
            "not-json.json",
        ),
        ("missing.json", "{}".to_owned(), "missing field"),
    ];
    for (name, contents, needle) in cases {
        assert_ne!(contents, good);
        let path = scratch(name, &contents);
        let o = reachlab(&["--arm", path.to_str().unwrap(), "solve", "10", "0", "30"]);
        assert_eq!(code(&o), 2, "{name}");
        let err = stderr(&o);
        assert!(
            err.contains(name),
            "{name}: the message names the file: {err}"
        );
        assert!(err.contains(needle), "{name}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        let o = reachlab(&[
            "--arm",
            path.to_str().unwrap(),
            "--json",
            "fk",
            "0",
            "0",
            "0",
            "0",
        ]);
        assert_eq!(code(&o), 2);
        assert_eq!(json(&o)["code"], "bad_arm_file");
    }
    let o = reachlab(&["--arm", "/nonexistent/arm.json", "urdf"]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("/nonexistent/arm.json"));
}

#[test]
fn urdf_output_parses() {
    let o = reachlab(&["urdf"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let robot = urdf_rs::read_from_string(&stdout(&o)).expect("the URDF parses");
    let names: Vec<&str> = robot.joints.iter().map(|j| j.name.as_str()).collect();
    for n in [
        "base",
        "shoulder",
        "elbow",
        "wrist_pitch",
        "wrist_roll",
        "gripper",
        "tool",
    ] {
        assert!(names.contains(&n), "{n} missing from {names:?}");
    }
    let shoulder = robot.joints.iter().find(|j| j.name == "shoulder").unwrap();
    assert!((shoulder.origin.xyz.0[2] - 0.11).abs() < 1e-9);
    let mut written = String::new();
    ik_core::urdf::write_urdf(&Arm::paper(), &mut written).unwrap();
    assert_eq!(stdout(&o), written, "the command prints the library's URDF");
}

#[test]
fn help_has_examples() {
    let o = reachlab(&["--help"]);
    assert_eq!(code(&o), 0);
    assert!(stdout(&o).contains("reachlab solve 10 0 30"));
    let o = reachlab(&["solve", "--help"]);
    assert!(stdout(&o).contains("--csv"), "{}", stdout(&o));
}

/// The arm file `reachlab arm` prints.
fn paper_arm_file() -> String {
    let o = reachlab(&["arm"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    stdout(&o)
}

/// What the library says about an arm file: `Ok` or the `ArmError` text.
fn library_verdict(json: &str) -> Result<Arm, String> {
    let file: ik_core::arm::ArmFile = serde_json::from_str(json).expect("well-formed arm JSON");
    Arm::try_from(file).map_err(|e| e.to_string())
}

#[test]
fn arm_file_saved_by_notepad_loads() {
    // Notepad: a UTF-8 byte-order mark and CRLF line ends.
    let good = paper_arm_file();
    let notepad = format!("\u{feff}{}", good.replace('\n', "\r\n"));
    let path = scratch("notepad-arm.json", &notepad);
    let p = path.to_str().unwrap();
    let o = reachlab(&["--arm", p, "arm"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_eq!(stdout(&o), good, "the same arm comes back");
    let with = reachlab(&["--arm", p, "solve", "10", "0", "30", "--json"]);
    assert_eq!(code(&with), 0, "{}", stderr(&with));
    assert_eq!(
        stdout(&with),
        stdout(&reachlab(&["solve", "10", "0", "30", "--json"]))
    );
    // A byte-order mark anywhere but the start is still an error, with its position.
    let path = scratch(
        "inner-bom-arm.json",
        &good.replacen("\"l1_cm\"", "\u{feff}\"l1_cm\"", 1),
    );
    let o = reachlab(&["--arm", path.to_str().unwrap(), "--json", "arm"]);
    assert_eq!(code(&o), 2);
    let v = json(&o);
    assert_eq!(v["code"], "bad_arm_file");
    assert!(v["line"].as_u64().unwrap() > 1, "{v}");
}

#[test]
fn arm_file_over_1_mb_is_refused_before_parsing() {
    let good = paper_arm_file();
    // Valid JSON, padded with spaces past 1 MB: refused for its size alone.
    let big = format!("{good}{}", " ".repeat(1_000_001 - good.len()));
    assert_eq!(big.len(), 1_000_001);
    let path = scratch("big-arm.json", &big);
    let o = reachlab(&[
        "--arm",
        path.to_str().unwrap(),
        "--json",
        "fk",
        "0",
        "90",
        "0",
        "0",
    ]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    let v = json(&o);
    assert_eq!(v["code"], "bad_arm_file");
    let msg = v["error"].as_str().unwrap();
    assert!(
        msg.contains("larger than 1 MB") && msg.contains("big-arm.json"),
        "{msg}"
    );
    assert!(v.get("tip_cm").is_none(), "nothing computed: {v}");
    // One byte less is read, parsed and used.
    let path = scratch("padded-arm.json", &big[..1_000_000]);
    let o = reachlab(&["--arm", path.to_str().unwrap(), "fk", "0", "90", "0", "0"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    // A 10 MB string inside the file is not echoed back.
    let path = scratch(
        "huge-string-arm.json",
        &format!("{{\"{}\": 1}}", "x".repeat(10_000_000)),
    );
    let o = reachlab(&["--arm", path.to_str().unwrap(), "arm"]);
    assert_eq!(code(&o), 2);
    assert!(
        stderr(&o).len() < 400,
        "{} bytes of stderr",
        stderr(&o).len()
    );
}

#[test]
fn malformed_arm_json_keeps_line_and_column() {
    let good = paper_arm_file();
    // Line 3 of the pretty-printed file loses its comma.
    let lines: Vec<&str> = good.lines().collect();
    assert!(lines[2].ends_with(','), "{}", lines[2]);
    let mut broken: Vec<String> = lines.iter().map(|l| (*l).to_owned()).collect();
    broken[2].pop();
    let path = scratch("no-comma-arm.json", &(broken.join("\n") + "\n"));
    let o = reachlab(&["--arm", path.to_str().unwrap(), "--json", "arm"]);
    assert_eq!(code(&o), 2);
    let v = json(&o);
    assert_eq!(v["code"], "bad_arm_file");
    assert_eq!(v["line"], 4, "the parser stops at the next key: {v}");
    assert_eq!(v["column"], 3, "{v}");
    let msg = v["error"].as_str().unwrap();
    assert!(msg.contains("at line 4 column 3"), "{msg}");
    assert!(stderr(&o).contains("at line 4 column 3"), "{}", stderr(&o));
    // A long unknown key is quoted only in part, and the position survives.
    let key = "k".repeat(100_000);
    let path = scratch("long-key-arm.json", &format!("{{\n  \"{key}\": 1\n}}\n"));
    let o = reachlab(&["--arm", path.to_str().unwrap(), "--json", "arm"]);
    assert_eq!(code(&o), 2);
    let v = json(&o);
    let msg = v["error"].as_str().unwrap();
    assert!(msg.len() < 600, "{} bytes", msg.len());
    assert!(
        msg.contains("unknown field") && msg.contains("at line 2 column"),
        "{msg}"
    );
    // Not UTF-8: says so, with the offset.
    let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("latin1-arm.json");
    std::fs::write(&path, b"{\"l1_cm\": 12.0, \"name\": \"bras \xe9\"}").unwrap();
    let o = reachlab(&["--arm", path.to_str().unwrap(), "arm"]);
    assert_eq!(code(&o), 2);
    assert!(
        stderr(&o).contains("not UTF-8") && stderr(&o).contains("offset 30"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn absurd_arm_lengths_are_refused_with_the_length_reason() {
    let good = paper_arm_file();
    assert!(good.contains("\"l1_cm\": 12.0") && good.contains("\"l2_cm\": 12.0"));
    let cases = [
        (
            "huge-links-arm.json",
            good.replace("\"l1_cm\": 12.0", "\"l1_cm\": 3e38"),
            "l1",
        ),
        (
            "tiny-links-arm.json",
            good.replace("\"l2_cm\": 12.0", "\"l2_cm\": 1e-25"),
            "l2",
        ),
        (
            "high-base-arm.json",
            good.replace("\"base_height_cm\": 11.0", "\"base_height_cm\": 501.0"),
            "base_height",
        ),
    ];
    for (name, contents, length) in cases {
        assert_ne!(contents, good, "{name}");
        // The library refuses it, naming the length (needs `Arm::validate`'s 0.1–500 cm bounds).
        let reason = library_verdict(&contents).expect_err(name);
        assert!(
            reason.contains(length) && reason.contains("cm"),
            "{name}: {reason}"
        );
        let path = scratch(name, &contents);
        let p = path.to_str().unwrap();
        for args in [
            &["fk", "0", "90", "0", "0"][..],
            &["solve", "10", "0", "30"],
            &["urdf"],
        ] {
            let o = reachlab(&[&["--arm", p][..], args].concat());
            assert_eq!(code(&o), 2, "{name} {args:?}: {}", stdout(&o));
            assert!(
                stdout(&o).is_empty(),
                "{name} {args:?}: nothing computed: {}",
                stdout(&o)
            );
            let err = stderr(&o);
            assert!(
                err.contains(name) && err.contains(&reason),
                "{name} {args:?}: {err}"
            );
        }
        let o = reachlab(&["--arm", p, "--json", "fk", "0", "90", "0", "0"]);
        let v = json(&o);
        assert_eq!(v["code"], "bad_arm_file");
        assert!(v["error"].as_str().unwrap().contains(&reason), "{v}");
        assert!(
            v.get("line").is_none(),
            "a validation error has no parser position: {v}"
        );
    }
}

/// An arm file of the first format (version 0: no `version` field), as `reachlab arm` printed it
/// before there were versions: the paper's arm with d0 = 9.5 cm, L1 = 14.5 cm, elbow max 60°.
const ARM_V0: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/arm-v0.json");

#[test]
fn arm_files_carry_their_version_and_older_ones_still_load() {
    let current = paper_arm_file();
    assert!(
        current.starts_with("{\n  \"version\": 1,\n"),
        "`arm` writes the version first: {current}"
    );
    // Version 0 loads, and is written back as version 1 with the same fields.
    let v0 = std::fs::read_to_string(ARM_V0).unwrap();
    assert!(!v0.contains("version"));
    let o = reachlab(&["--arm", ARM_V0, "arm"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_eq!(
        stdout(&o),
        v0.replacen('{', "{\n  \"version\": 1,", 1),
        "the same arm, in the current version"
    );
    // It is the arm that file describes: upright is 9.5 + 14.5 + 12 + 12.5 = 48.5 high.
    let v = json(&reachlab(&[
        "--arm", ARM_V0, "--json", "fk", "0", "90", "0", "0",
    ]));
    assert!((nums(&v["tip_cm"])[2] - 48.5).abs() < 1e-4, "{v}");
    // Version 1 round-trips: what `arm` prints, read back, prints the same.
    let path = scratch("v1-arm.json", &stdout(&o));
    let again = reachlab(&["--arm", path.to_str().unwrap(), "arm"]);
    assert_eq!(code(&again), 0, "{}", stderr(&again));
    assert_eq!(stdout(&again), stdout(&o));
}

#[test]
fn a_newer_arm_file_version_is_refused_with_what_to_do() {
    let current = paper_arm_file();
    // A made-up version 3 with a field this build does not know: the version is what is
    // refused, whether it comes before that field or (edited by hand) after it.
    let with_field = current.replacen("\"version\": 1", "\"grip_force_n\": 3.0", 1);
    let first = with_field.replacen('{', "{\n  \"version\": 3,", 1);
    let last = with_field.replacen("\n}", ",\n  \"version\": 3\n}", 1);
    for (name, text) in [("v3-first-arm.json", first), ("v3-last-arm.json", last)] {
        let path = scratch(name, &text);
        let p = path.to_str().unwrap();
        let o = reachlab(&["--arm", p, "solve", "10", "0", "30"]);
        assert_eq!(code(&o), 2, "{name}: {}", stdout(&o));
        assert!(stdout(&o).is_empty(), "{name}: nothing computed");
        let err = stderr(&o);
        assert!(
            err.contains(name)
                && err.contains(
                    "this arm file is version 3; this reachlab reads up to version 2: update reachlab to read it"
                ),
            "{name}: {err}"
        );
        assert!(
            !err.contains("grip_force_n"),
            "{name}: not the field: {err}"
        );
        let v = json(&reachlab(&[
            "--arm", p, "--json", "fk", "0", "90", "0", "0",
        ]));
        assert_eq!(v["code"], "bad_arm_file", "{v}");
        assert_eq!(
            (v["file_version"].as_u64(), v["newest_version"].as_u64()),
            (Some(3), Some(2))
        );
    }
    // A version that is not a whole number is the parser's reason, with its place.
    let path = scratch(
        "string-version-arm.json",
        &current.replacen("\"version\": 1", "\"version\": \"1\"", 1),
    );
    let v = json(&reachlab(&[
        "--arm",
        path.to_str().unwrap(),
        "--json",
        "arm",
    ]));
    assert_eq!(v["code"], "bad_arm_file");
    assert_eq!(
        (v["line"].as_u64(), v["column"].as_u64()),
        (Some(2), Some(16)),
        "{v}"
    );
    assert!(v["error"].as_str().unwrap().contains("expected u32"), "{v}");
}

#[test]
fn arm_file_with_equal_min_and_max_limits_loads() {
    let mut file: Value = serde_json::from_str(&paper_arm_file()).unwrap();
    // Wrist roll fixed at 0°, and the base fixed at 0°.
    for joint in ["wrist_roll", "base"] {
        file[joint]["min_deg"] = 0.0.into();
        file[joint]["max_deg"] = 0.0.into();
        file[joint]["home_deg"] = 0.0.into();
    }
    let path = scratch("fixed-joints-arm.json", &file.to_string());
    let p = path.to_str().unwrap();
    let o = reachlab(&["--arm", p, "solve", "10", "0", "30", "--json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_eq!(nums(&json(&o)["joints_deg"])[0], 0.0);
    // Off the base's only direction: the base limit is the reason.
    let o = reachlab(&["--arm", p, "solve", "0", "10", "30", "--json"]);
    assert_eq!(code(&o), 2);
    let v = json(&o);
    assert_eq!(v["code"], "joint_limit", "{v}");
    assert!(v["error"].as_str().unwrap().contains("base"), "{v}");
}

#[test]
fn stats_refuses_implausible_coordinates_and_summarises_the_rest() {
    let text = std::fs::read_to_string(TABLE1).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines.insert(4, "11,2e19,0,30,0,0,27");
    lines.insert(6, "12,0,0,30,0,-10000.01,27");
    lines.insert(8, "13,0,0,30,0,0,1e40");
    let path = scratch("table1-absurd.csv", &(lines.join("\n") + "\n"));
    for json_out in [true, false] {
        let mut args = vec!["stats", path.to_str().unwrap()];
        if json_out {
            args.push("--json");
        }
        let o = reachlab(&args);
        assert_eq!(
            code(&o),
            1,
            "malformed rows make the exit code 1: {}",
            stderr(&o)
        );
        let err = stderr(&o);
        for needle in [
            "line 5: target_x_cm = \"2e19\" is beyond ±10000 cm",
            "line 7: actual_y_cm = \"-10000.01\" is beyond ±10000 cm",
            "line 9: actual_z_cm = \"1e40\" is too large",
            "3 malformed row(s) skipped",
        ] {
            assert!(err.contains(needle), "{needle:?} missing from\n{err}");
        }
        let out = stdout(&o);
        for bad in ["null", "NaN", "nan", "inf"] {
            assert!(!out.contains(bad), "{bad} in\n{out}");
        }
        if json_out {
            let v = json(&o);
            assert_eq!(v["overall"]["n"], 10, "the ten good rows still count");
            assert!((v["overall"]["mean_cm"].as_f64().unwrap() - 6.23).abs() < 0.005);
            assert!((v["overall"]["max_cm"].as_f64().unwrap() - 9.49).abs() < 0.005);
            let skipped = v["skipped"].as_array().unwrap();
            let at: Vec<u64> = skipped
                .iter()
                .map(|s| s["line"].as_u64().unwrap())
                .collect();
            assert_eq!(at, [5, 7, 9]);
        } else {
            let overall = out.lines().find(|l| l.starts_with("overall")).unwrap();
            assert_eq!(
                overall,
                "overall      10      6.23      3.19      9.49     10.0%"
            );
        }
    }
}

#[test]
fn stats_reads_a_byte_order_mark_and_crlf() {
    let plain = reachlab(&["stats", TABLE1, "--json"]);
    assert_eq!(code(&plain), 0);
    let text = std::fs::read_to_string(TABLE1).unwrap();
    let excel = format!("\u{feff}{}", text.replace('\n', "\r\n"));
    let path = scratch("table1-excel.csv", &excel);
    let o = reachlab(&["stats", path.to_str().unwrap(), "--json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_eq!(stdout(&o), stdout(&plain));
    let o = reachlab_stdin(&["stats", "-"], &excel);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_eq!(stdout(&o), stdout(&reachlab(&["stats", TABLE1])));
}

#[test]
fn stats_refuses_moderate_max_below_vertical_max() {
    let o = reachlab(&[
        "stats",
        TABLE1,
        "--vertical-max",
        "5",
        "--moderate-max",
        "4",
    ]);
    assert_eq!(code(&o), 2);
    assert!(stdout(&o).is_empty(), "{}", stdout(&o));
    let err = stderr(&o);
    assert!(
        err.contains("--moderate-max 4 cm is below --vertical-max 5 cm"),
        "{err}"
    );
    let o = reachlab(&["stats", TABLE1, "--json", "--moderate-max", "0.2"]);
    assert_eq!(code(&o), 2);
    assert_eq!(json(&o)["code"], "bad_arguments");
    // Equal thresholds leave the moderate class empty, and are accepted.
    let o = reachlab(&[
        "stats",
        TABLE1,
        "--json",
        "--vertical-max",
        "5",
        "--moderate-max",
        "5",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let v = json(&o);
    assert_eq!(v["by_class"]["moderate"]["n"], 0);
    assert_eq!(v["by_class"]["vertical"]["n"], 3);
}

#[test]
fn stats_prints_the_per_class_table_iv_figures() {
    let o = reachlab(&["stats", TABLE1]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out = stdout(&o);
    let summary: Vec<&str> = out
        .lines()
        .skip_while(|l| !l.starts_with("Summary"))
        .take(6)
        .collect();
    assert_eq!(
        summary,
        [
            "Summary (sample std, n - 1; success = error <= 1.00 cm)",
            "class         n   mean cm    std cm    max cm   success",
            "overall      10      6.23      3.19      9.49     10.0%",
            "vertical      2      1.50      2.12      3.00     50.0%",
            "moderate      3      5.00      1.03      6.16      0.0%",
            "extended      5      8.86      0.55      9.49      0.0%",
        ],
        "{out}"
    );
    // The same in JSON, against the exact errors (√ of the squared distances of Table I).
    let v = json(&reachlab(&["stats", TABLE1, "--json"]));
    let classes: [(&str, &[f64]); 3] = [
        ("vertical", &[0.0, 9.0]),
        ("moderate", &[18.0, 21.0, 38.0]),
        ("extended", &[65.0, 85.0, 80.0, 90.0, 74.0]),
    ];
    for (class, squares) in classes {
        let e: Vec<f64> = squares.iter().map(|s| s.sqrt()).collect();
        let n = e.len() as f64;
        let mean = e.iter().sum::<f64>() / n;
        let std = (e.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        let max = e.iter().copied().fold(0.0, f64::max);
        let s = &v["by_class"][class];
        assert_eq!(s["n"], e.len(), "{class}");
        for (key, want) in [("mean_cm", mean), ("std_cm", std), ("max_cm", max)] {
            let got = s[key].as_f64().unwrap();
            assert!((got - want).abs() < 1e-5, "{class} {key}: {got} vs {want}");
        }
    }
    assert_eq!(v["by_class"]["vertical"]["success_rate"], 0.5);
}

#[test]
fn csv_batch_survives_bom_crlf_nan_and_absurd_numbers() {
    let input = "\u{feff}x,y,z,pitch\r\n\
                 10,0,30,\r\n\
                 NaN,0,30,\r\n\
                 1e30,0,30,\r\n\
                 10,-inf,30,\r\n\
                 10,0,1e40,\r\n\
                 10,0,30,1e30\r\n\
                 10,0,30,nan\r\n\
                 5,-10,30,\r\n";
    let path = scratch("hostile-batch.csv", input);
    let o = reachlab(&["solve", "--csv", path.to_str().unwrap()]);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    let out = stdout(&o);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 1 + 8, "one output row per input row:\n{out}");
    // The good rows come out exactly as from a clean file.
    let clean = reachlab_stdin(&["solve", "--csv", "-"], "x,y,z\n10,0,30\n5,-10,30\n");
    assert_eq!(code(&clean), 0);
    let clean: Vec<String> = stdout(&clean).lines().map(str::to_owned).collect();
    assert_eq!(lines[0], clean[0]);
    assert_eq!(lines[1], clean[1]);
    assert_eq!(
        lines[8], clean[2],
        "the row after the bad ones is still solved"
    );
    let reasons = [
        (3, "x = \"NaN\" is not a finite number"),
        (4, "x = \"1e30\" is beyond ±10000 cm"),
        (5, "y = \"-inf\" is not a finite number"),
        (6, "z = \"1e40\" is too large"),
        (7, "pitch = \"1e30\" is beyond ±360°"),
        (8, "pitch = \"nan\" is not a finite number"),
    ];
    let err = stderr(&o);
    for (k, (line, reason)) in reasons.iter().enumerate() {
        let r = split_csv(lines[2 + k]);
        assert_eq!(r.len(), 16, "{r:?}");
        assert!(r[..15].iter().all(String::is_empty), "{r:?}");
        let want = format!("line {line}: {reason}");
        assert!(r[15].starts_with(&want), "{want:?} vs {:?}", r[15]);
        assert!(err.contains(&want), "{want:?} not on stderr:\n{err}");
    }
    assert!(err.contains("6 malformed row(s)"), "{err}");
    // JSON: the same rows, each with its code.
    let o = reachlab(&["solve", "--csv", path.to_str().unwrap(), "--json"]);
    assert_eq!(code(&o), 1);
    let v = json(&o);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 8);
    assert_eq!(v["malformed_rows"], 6);
    let lines_seen: Vec<u64> = rows.iter().map(|r| r["line"].as_u64().unwrap()).collect();
    assert_eq!(lines_seen, [2, 3, 4, 5, 6, 7, 8, 9]);
    for r in &rows[1..7] {
        assert_eq!(r["code"], "malformed_row", "{r}");
        assert!(r["joints_deg"].is_null());
    }
    for r in [&rows[0], &rows[7]] {
        assert!(r["error"].is_null(), "{r}");
        assert_eq!(nums(&r["joints_deg"]).len(), 4);
    }
}

/// The fields of one output line, read back with the `csv` crate.
fn split_csv(line: &str) -> Vec<String> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(line.as_bytes());
    let mut record = csv::StringRecord::new();
    assert!(
        reader.read_record(&mut record).expect("CSV output parses"),
        "no record in {line:?}"
    );
    record.iter().map(str::to_owned).collect()
}

/// The `solve --csv` JSON rows of `input` (from stdin): each row's line and `error` (or `None`).
fn solve_json_lines(input: &str) -> (i32, Vec<(u64, Option<String>)>, Value) {
    let o = reachlab_stdin(&["solve", "--csv", "-", "--json"], input);
    let v = json(&o);
    let rows = v["rows"]
        .as_array()
        .unwrap_or_else(|| panic!("no rows: {v}"))
        .iter()
        .map(|r| {
            (
                r["line"].as_u64().unwrap(),
                r["error"].as_str().map(str::to_owned),
            )
        })
        .collect();
    (code(&o), rows, v)
}

#[test]
fn csv_quoted_fields_and_quoted_commas() {
    // Quoted numbers are numbers (spaces inside the quotes trimmed); a quoted comma stays in its
    // field: the row keeps four fields and `x` is refused as "1,5", not split into two.
    let input = "x,y,z,pitch\n\
                 \"10\",\"0\",\" 30 \",\"\"\n\
                 \"1,5\",0,30,\n\
                 \"20\",0,5,\"-90\"\n";
    let o = reachlab_stdin(&["solve", "--csv", "-"], input);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    let out = stdout(&o);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 4, "{out}");
    let clean = reachlab_stdin(
        &["solve", "--csv", "-"],
        "x,y,z,pitch\n10,0,30,\n20,0,5,-90\n",
    );
    let clean: Vec<String> = stdout(&clean).lines().map(str::to_owned).collect();
    assert_eq!(lines[1], clean[1], "quoted numbers solve as plain ones");
    assert_eq!(lines[3], clean[2]);
    let r = split_csv(lines[2]);
    assert_eq!(r.len(), 16, "{r:?}");
    assert!(
        r[15].starts_with("line 3: x = \"1,5\" is not a number"),
        "{r:?}"
    );
    assert!(stderr(&o).contains("line 3: x = \"1,5\""), "{}", stderr(&o));

    // The same for stats: quoted cells, and a quoted comma refused in its column.
    let text = std::fs::read_to_string(TABLE1).unwrap();
    let mut rows: Vec<String> = text.lines().map(str::to_owned).collect();
    rows[1] = rows[1]
        .split(',')
        .map(|f| format!("\"{f}\""))
        .collect::<Vec<_>>()
        .join(",");
    rows.insert(2, "11,\"0,5\",0,30,0,0,27".to_owned());
    let path = scratch("table1-quoted.csv", &(rows.join("\n") + "\n"));
    let o = reachlab(&["stats", path.to_str().unwrap(), "--json"]);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    let v = json(&o);
    assert_eq!(
        v["rows"],
        json(&reachlab(&["stats", TABLE1, "--json"]))["rows"]
    );
    assert_eq!(v["skipped"][0]["line"], 3);
    let e = v["skipped"][0]["error"].as_str().unwrap();
    assert!(e.starts_with("line 3: target_x_cm = \"0,5\""), "{e}");
}

#[test]
fn csv_quoted_line_breaks_keep_the_rows_first_line() {
    let input = "x,y,z,pitch\n\
                 10,0,\"30\n\
                 \",\n\
                 5,-10,30,\n\
                 \"20\r\n\
                 \",0,5,-90\n\
                 0,0,47.5,\n";
    let (exit, rows, v) = solve_json_lines(input);
    assert_eq!(exit, 0, "{v}");
    // A row is numbered by the line it starts on; the rows after it keep their own lines.
    let lines: Vec<u64> = rows.iter().map(|r| r.0).collect();
    assert_eq!(lines, [2, 4, 5, 7], "{v}");
    assert!(rows.iter().all(|r| r.1.is_none()), "{v}");
    assert_eq!(nums(&v["rows"][0]["target_cm"]), [10.0, 0.0, 30.0]);
    assert_eq!(nums(&v["rows"][2]["target_cm"]), [20.0, 0.0, 5.0]);
    // And in the CSV output, one line per row, the same answers as without the line breaks.
    let o = reachlab_stdin(&["solve", "--csv", "-"], input);
    assert_eq!(code(&o), 0);
    let clean = reachlab_stdin(
        &["solve", "--csv", "-"],
        "x,y,z,pitch\n10,0,30,\n5,-10,30,\n20,0,5,-90\n0,0,47.5,\n",
    );
    assert_eq!(stdout(&o), stdout(&clean));
}

#[test]
fn csv_a_stray_quote_costs_only_its_own_line() {
    // The quote opened on line 3 is never closed: read strictly it would swallow every later
    // row. As the row it makes is no valid row, line 3 alone is refused, and lines 4 to 6 are
    // read as rows of their own.
    let input = "x,y,z,pitch\n\
                 10,0,30,\n\
                 10,0,\"30,\n\
                 5,-10,30,\n\
                 \n\
                 20,0,5,-90\n";
    let (exit, rows, v) = solve_json_lines(input);
    assert_eq!(exit, 1, "{v}");
    let lines: Vec<u64> = rows.iter().map(|r| r.0).collect();
    assert_eq!(lines, [2, 3, 4, 6], "{v}");
    let e = rows[1].1.as_deref().unwrap();
    assert!(e.starts_with("line 3: "), "{e}");
    assert!(e.contains("lines 3–6") && e.contains("stray"), "{e}");
    assert!(e.chars().count() < 600, "{e}");
    assert!(rows[2].1.is_none() && rows[3].1.is_none(), "{v}");
    assert_eq!(v["malformed_rows"], 1);
    // Stats: the same.
    let text = std::fs::read_to_string(TABLE1).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines.insert(3, "11,0,0,\"30,0,0,27");
    let path = scratch("table1-stray-quote.csv", &(lines.join("\n") + "\n"));
    let o = reachlab(&["stats", path.to_str().unwrap(), "--json"]);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    let v = json(&o);
    assert_eq!(v["overall"]["n"], 10, "every other row still counts: {v}");
    assert!((v["overall"]["mean_cm"].as_f64().unwrap() - 6.23).abs() < 0.005);
    let skipped = v["skipped"].as_array().unwrap();
    assert_eq!(skipped.len(), 1, "{v}");
    assert_eq!(skipped[0]["line"], 4);
}

#[test]
fn csv_ragged_rows_are_reported_not_fatal() {
    let input = "x,y,z,pitch\n\
                 10,0,30\n\
                 10,0,30,,\n\
                 10,0,30,-90,7,8\n\
                 5\n\
                 5,-10,30,\n";
    let o = reachlab_stdin(&["solve", "--csv", "-"], input);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    let out = stdout(&o);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 1 + 5, "{out}");
    for (k, (line, found)) in [(2, 3), (3, 5), (4, 6), (5, 1)].iter().enumerate() {
        let r = split_csv(lines[1 + k]);
        assert_eq!(r.len(), 16, "{r:?}");
        let want =
            format!("line {line}: expected 4 fields like the header (x,y,z,pitch), found {found}");
        assert_eq!(r[15], want);
        assert!(stderr(&o).contains(&want), "{}", stderr(&o));
    }
    assert_eq!(split_csv(lines[5])[15], "", "the row after them is solved");
    assert!(stderr(&o).contains("4 malformed row(s)"), "{}", stderr(&o));
    assert!(!stderr(&o).contains("panicked"));

    // Stats: a short and a long row skipped, the summary over the others.
    let text = std::fs::read_to_string(TABLE1).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines.insert(2, "11,0,0,30");
    lines.insert(5, "12,0,0,30,0,0,27,99");
    let path = scratch("table1-ragged.csv", &(lines.join("\n") + "\n"));
    let o = reachlab(&["stats", path.to_str().unwrap(), "--json"]);
    assert_eq!(code(&o), 1);
    let v = json(&o);
    assert_eq!(v["overall"]["n"], 10);
    let skipped: Vec<(u64, &str)> = v["skipped"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| (s["line"].as_u64().unwrap(), s["error"].as_str().unwrap()))
        .collect();
    assert_eq!(
        skipped,
        [
            (3, "line 3: expected 7 fields like the header, found 4"),
            (6, "line 6: expected 7 fields like the header, found 8"),
        ]
    );
}

#[test]
fn csv_columns_are_read_by_name_in_any_order() {
    let plain = reachlab_stdin(
        &["solve", "--csv", "-"],
        "x,y,z,pitch\n10,0,30,\n20,0,5,-90\n5,-10,30,\n",
    );
    assert_eq!(code(&plain), 0);
    for header_and_rows in [
        "pitch,z,y,x\n,30,0,10\n-90,5,0,20\n,30,-10,5\n",
        " Z_cm , PITCH_deg ,x_cm,Y_CM\n30,,10,0\n5,-90,20,0\n30,,5,-10\n",
        "\"y\",\"x\",\"pitch\",\"z\"\n0,10,,30\n0,20,-90,5\n-10,5,,30\n",
    ] {
        let o = reachlab_stdin(&["solve", "--csv", "-"], header_and_rows);
        assert_eq!(code(&o), 0, "{header_and_rows:?}: {}", stderr(&o));
        assert_eq!(stdout(&o), stdout(&plain), "{header_and_rows:?}");
    }
    // Stats: Table I with its columns reversed gives the same tables.
    let text = std::fs::read_to_string(TABLE1).unwrap();
    let reversed: String = text
        .lines()
        .map(|l| {
            let mut f: Vec<&str> = l.split(',').collect();
            f.reverse();
            f.join(",") + "\n"
        })
        .collect();
    let path = scratch("table1-reversed.csv", &reversed);
    let o = reachlab(&["stats", path.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_eq!(stdout(&o), stdout(&reachlab(&["stats", TABLE1])));
}

#[test]
fn csv_a_field_that_is_not_utf8_costs_only_its_row() {
    let mut input = b"x,y,z,pitch\n10,0,30,\n".to_vec();
    input.extend(b"5,\xe9,30,\n");
    input.extend(b"5,-10,30,\n");
    let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("latin1-targets.csv");
    std::fs::write(&path, &input).unwrap();
    let o = reachlab(&["solve", "--csv", path.to_str().unwrap()]);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    let out = stdout(&o);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 4, "{out}");
    let r = split_csv(lines[2]);
    assert!(
        r[15].starts_with("line 3: column \"y\" = ") && r[15].contains("not UTF-8"),
        "{r:?}"
    );
    assert_eq!(split_csv(lines[3])[15], "");
}

#[test]
fn csv_a_row_over_1_mb_is_refused_and_the_rest_read() {
    let mut input = String::from("x,y,z,pitch\n10,0,30,\n");
    // A row of 2 MB, then a quoted field left open over 2 MB of rows.
    input.push_str(&"7".repeat(2_000_000));
    input.push_str(",0,30,\n5,-10,30,\n\"");
    for _ in 0..200_000 {
        input.push_str("20,0,5,-90\n");
    }
    let (exit, rows, v) = solve_json_lines(&input);
    assert_eq!(exit, 1);
    assert_eq!(rows.len(), 3 + 200_000, "one row per line");
    assert_eq!(rows[0], (2, None));
    assert_eq!(rows[1].0, 3);
    let e = rows[1].1.as_deref().unwrap();
    assert!(e.contains("longer than 1 MB"), "{e}");
    assert!(e.len() < 600);
    assert_eq!(rows[2], (4, None));
    assert_eq!(rows[3].0, 5);
    assert!(rows[3].1.as_deref().unwrap().contains("longer than 1 MB"));
    assert_eq!(rows[4], (6, None), "the line after the open quote is read");
    assert_eq!(rows.last().unwrap(), &(4 + 200_000, None));
    assert_eq!(v["malformed_rows"], 2);
}

#[test]
fn csv_rows_are_answered_while_stdin_is_still_open() {
    // Streaming: answers come out before the input ends (nothing waits for the whole file).
    let mut child = spawn_reachlab(&["solve", "--csv", "-"]);
    let mut stdin = child.stdin.take().unwrap();
    let mut rows = String::from("x,y,z\n");
    for _ in 0..2_000 {
        rows.push_str("10,0,30\n");
    }
    stdin.write_all(rows.as_bytes()).unwrap();
    stdin.flush().unwrap();
    let mut out = child.stdout.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut first = [0u8; 64];
        let n = std::io::Read::read(&mut out, &mut first).unwrap_or(0);
        let _ = tx.send(first[..n].to_vec());
        // Drain the rest so the child never blocks on a full pipe.
        let _ = std::io::copy(&mut out, &mut std::io::sink());
    });
    let first = rx
        .recv_timeout(std::time::Duration::from_secs(20))
        .expect("output before stdin was closed");
    assert!(first.starts_with(b"x,y,z,pitch_deg"), "{first:?}");
    drop(stdin);
    assert!(child.wait().unwrap().success());
}

/// How many `tag` elements of an SVG are painted `color` (a `line`'s stroke, else its fill).
fn svg_count(svg: &str, tag: &str, color: plotters::style::RGBColor) -> usize {
    let doc = roxmltree::Document::parse(svg).unwrap_or_else(|e| panic!("not XML ({e}): {svg}"));
    let want = ik_core::lab::figure::palette::hex(color);
    let paint = if tag == "line" { "stroke" } else { "fill" };
    doc.descendants()
        .filter(|n| n.has_tag_name(tag) && n.attribute(paint) == Some(want.as_str()))
        .count()
}

#[test]
fn plot_draws_the_figures_of_table_i() {
    use ik_core::lab::figure::palette;
    let table = ik_core::lab::read(&std::fs::read_to_string(TABLE1).unwrap()).unwrap();
    for kind in ik_core::lab::FigureKind::ALL {
        let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("table1-{kind}.svg"));
        let o = reachlab(&["plot", kind.name(), TABLE1, "--svg", out.to_str().unwrap()]);
        assert_eq!(code(&o), 0, "{kind}: {}", stderr(&o));
        assert!(
            stdout(&o).contains("10 row(s) written to"),
            "{}",
            stdout(&o)
        );
        let svg = std::fs::read_to_string(&out).unwrap();
        let doc = roxmltree::Document::parse(&svg).expect("the SVG parses as XML");
        assert!(doc.root_element().has_tag_name("svg"));
        // The library's figure, byte for byte; `--svg -` gives the same on stdout.
        let want = kind
            .draw(
                &table.experiment,
                &ik_core::metrics::ReachClasses::default(),
            )
            .unwrap();
        assert_eq!(svg, want, "{kind}");
        let o = reachlab(&["plot", kind.name(), TABLE1, "--svg", "-"]);
        assert_eq!(code(&o), 0);
        assert_eq!(stdout(&o), want, "{kind} on stdout");
        let circles = doc
            .descendants()
            .filter(|n| n.has_tag_name("circle"))
            .count();
        match kind {
            ik_core::lab::FigureKind::Xy => {
                assert_eq!(svg_count(&svg, "circle", palette::TARGET), 10);
                assert_eq!(svg_count(&svg, "circle", palette::ACTUAL), 10);
                assert_eq!(circles, 20);
                assert_eq!(
                    svg_count(&svg, "line", palette::ACTUAL),
                    10,
                    "an arrow per row"
                );
                assert!(svg.contains("x (cm)") && svg.contains("y (cm)"));
            }
            ik_core::lab::FigureKind::Reach => {
                assert_eq!(circles, 10);
                // Python's statistics.correlation(reach, error)**2 on Table I: 0.9097.
                assert!(svg.contains("R² = 0.910 (n = 10)"), "{svg}");
                assert!(svg.contains("e = 0.714 r + 1.124 cm"));
                assert!(svg.contains("error (cm)"));
            }
            ik_core::lab::FigureKind::Axes => {
                assert_eq!(circles, 0);
                for c in palette::AXES {
                    assert_eq!(svg_count(&svg, "rect", c), 10 + 1, "ten bars and a swatch");
                }
                assert!(svg.contains("z: RMS 6.31 cm"));
            }
        }
    }
}

#[test]
fn plot_reach_predicted_draws_the_error_models_band_on_the_arm_given() {
    use ik_core::error_model::ErrorModel;
    use ik_core::lab::{FigureKind, predict};
    let table = ik_core::lab::read(&std::fs::read_to_string(TABLE1).unwrap()).unwrap();
    let classes = ik_core::metrics::ReachClasses::default();
    let o = reachlab(&["plot", "reach", TABLE1, "--predicted", "--svg", "-"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let (bands, _) = predict(
        &ik_core::Arm::paper(),
        &ErrorModel::HOBBY,
        &table.experiment,
    );
    let want = FigureKind::Reach
        .figure_predicted(&table.experiment, &classes, &bands)
        .unwrap()
        .svg;
    assert_eq!(stdout(&o), want);
    assert!(want.contains("error model: 5-95 %"));
    // On another arm, another band: the flag reads --arm.
    let mut arm = ik_core::Arm::paper();
    arm.l2 += 3.0;
    let file = scratch(
        "longer-forearm.json",
        &serde_json::to_string(&ik_core::arm::ArmFile::from(&arm)).unwrap(),
    );
    let o = reachlab(&[
        "--arm",
        file.to_str().unwrap(),
        "plot",
        "reach",
        TABLE1,
        "--predicted",
        "--svg",
        "-",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_ne!(stdout(&o), want);
    // Only the reach figure draws it; asking for another is refused, and nothing is written.
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("xy-predicted.svg");
    let _ = std::fs::remove_file(&out);
    let o = reachlab(&[
        "plot",
        "xy",
        TABLE1,
        "--predicted",
        "--svg",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("reach figure only"), "{}", stderr(&o));
    assert!(!out.exists());
}

#[test]
fn plot_reports_a_bad_row_with_its_line_and_column_and_draws_the_rest() {
    use ik_core::lab::figure::palette;
    let text = std::fs::read_to_string(TABLE1).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines.insert(3, "11,0,0,thirty,0,0,27");
    lines.insert(6, "12,5,5,30,NaN,7,25");
    let path = scratch("table1-bad-for-plot.csv", &(lines.join("\n") + "\n"));
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("table1-bad-xy.svg");
    let o = reachlab(&[
        "plot",
        "xy",
        path.to_str().unwrap(),
        "--svg",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(
        code(&o),
        1,
        "malformed rows make the exit code 1: {}",
        stderr(&o)
    );
    let err = stderr(&o);
    for needle in [
        "line 4: target_z_cm = \"thirty\" is not a number",
        "line 7: actual_x_cm = \"NaN\" is not a finite number",
        "2 malformed row(s) left out",
    ] {
        assert!(err.contains(needle), "{needle:?} missing from\n{err}");
    }
    let v = json(&o);
    let at: Vec<(u64, u64)> = v["skipped"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| (s["line"].as_u64().unwrap(), s["column"].as_u64().unwrap()))
        .collect();
    assert_eq!(at, [(4, 4), (7, 5)]);
    assert_eq!(
        (v["figure"].as_str(), v["rows"].as_u64()),
        (Some("xy"), Some(10))
    );
    let svg = std::fs::read_to_string(&out).unwrap();
    assert_eq!(
        svg_count(&svg, "circle", palette::TARGET),
        10,
        "the good rows are drawn"
    );
    assert_eq!(v["bytes"].as_u64(), Some(svg.len() as u64));
    // `stats` refuses the same rows, and says where too.
    let v = json(&reachlab(&["stats", path.to_str().unwrap(), "--json"]));
    assert_eq!(v["skipped"][0]["column"], 4);
    assert_eq!(v["overall"]["n"], 10);
}

#[test]
fn plot_refuses_what_it_cannot_draw_with_exit_2() {
    let planned = scratch(
        "planned.csv",
        "# reachlab experiment, version 1\nno,target_x_cm,target_y_cm,target_z_cm\n1,10,0,30\n",
    );
    let p = planned.to_str().unwrap();
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("planned.svg");
    let o = reachlab(&["plot", "reach", p, "--svg", out.to_str().unwrap(), "--json"]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    let v = json(&o);
    assert_eq!(v["code"], "nothing_to_plot");
    assert!(
        v["error"]
            .as_str()
            .unwrap()
            .contains("no row has an actual position"),
        "{v}"
    );
    // The targets alone are a figure in the XY plane.
    let o = reachlab(&["plot", "xy", p, "--svg", out.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    // A newer file, an unknown figure, two outputs on stdout, a folder that is not there.
    let newer = scratch(
        "v9.csv",
        "# reachlab experiment, version 9\nno,target_x_cm,target_y_cm,target_z_cm\n",
    );
    let o = reachlab(&["plot", "xy", newer.to_str().unwrap(), "--svg", "-"]);
    assert_eq!(code(&o), 2);
    assert!(
        stderr(&o).contains("this experiment file is version 9; this reachlab reads up to version 1: update reachlab to read it"),
        "{}",
        stderr(&o)
    );
    assert!(stdout(&o).is_empty());
    for args in [
        &["plot", "pie", TABLE1, "--svg", "-"][..],
        &["plot", "xy", TABLE1],
        &["plot", "xy", TABLE1, "--svg", "-", "--json"],
        &["plot", "xy", TABLE1, "--svg", "/nonexistent/dir/fig.svg"],
    ] {
        let o = reachlab(args);
        assert_eq!(code(&o), 2, "{args:?}: {}", stderr(&o));
        assert!(
            !stderr(&o).is_empty() && !stderr(&o).contains("panicked"),
            "{args:?}"
        );
    }
    let o = reachlab(&["plot", "xy", TABLE1, "--svg", "/nonexistent/dir/fig.svg"]);
    assert!(
        stderr(&o).contains("cannot write /nonexistent/dir/fig.svg"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn stats_reads_a_versioned_file_and_leaves_out_targets_not_measured() {
    let text = std::fs::read_to_string(TABLE1).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines.insert(0, "# reachlab experiment, version 1");
    lines.push("11,10,10,30,,,");
    let path = scratch("table1-v1-planned.csv", &(lines.join("\n") + "\n"));
    let o = reachlab(&["stats", path.to_str().unwrap()]);
    assert_eq!(
        code(&o),
        0,
        "a planned target is no malformed row: {}",
        stderr(&o)
    );
    assert_eq!(stdout(&o), stdout(&reachlab(&["stats", TABLE1])));
    assert!(
        stderr(&o).contains("1 target(s) not measured yet"),
        "{}",
        stderr(&o)
    );
}

const PICK_AND_PLACE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../assets/programs/pick-and-place.json"
);

/// A program file with the given waypoints (JSON text).
fn program_file(name: &str, waypoints: &str) -> PathBuf {
    scratch(
        name,
        &format!(
            "{{\"format\": \"reachlab program\", \"version\": 1, \"name\": \"t\",\n\"waypoints\": [{waypoints}]}}"
        ),
    )
}

#[test]
fn program_csv_has_a_row_every_20_ms_from_home_to_the_end() {
    let summary = reachlab(&["program", PICK_AND_PLACE, "--json"]);
    assert_eq!(code(&summary), 0, "{}", stderr(&summary));
    let summary = json(&summary);
    let duration = summary["duration_s"].as_f64().unwrap();
    let o = reachlab(&["program", PICK_AND_PLACE, "--csv"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out = stdout(&o);
    let mut lines = out.lines();
    assert_eq!(
        lines.next(),
        Some("t_s,j1_deg,j2_deg,j3_deg,j4_deg,j5_deg,j6_deg,tip_x_cm,tip_y_cm,tip_z_cm")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|f| f.parse().unwrap()).collect())
        .collect();
    // One row per tick, the start and the end included.
    assert_eq!(rows.len() as u64, summary["samples"].as_u64().unwrap());
    assert_eq!(rows.len(), (duration * 50.0).round() as usize + 1);
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), 10);
        assert!(
            (row[0] - k as f64 * 0.02).abs() < 1e-6,
            "row {k}: t = {}",
            row[0]
        );
    }
    // From the paper arm's home (upright, gripper half open) and back there.
    let home = [0.0, 90.0, 0.0, 0.0, 0.0, 90.0, 0.0, 0.0, 47.5];
    for row in [&rows[0], &rows[rows.len() - 1]] {
        for (got, want) in row[1..].iter().zip(home) {
            assert!((got - want).abs() < 1e-3, "{row:?}");
        }
    }
    // Down to the table at A (y < 0) and B (y > 0), never under it.
    assert!(rows.iter().all(|r| r[9] > -1e-3));
    assert!(rows.iter().any(|r| r[8] < -7.9 && r[9] < 2.001));
    assert!(rows.iter().any(|r| r[8] > 7.9 && r[9] < 2.001));
    // At half speed, twice as long.
    let o = reachlab(&["program", PICK_AND_PLACE, "--csv", "--speed", "0.5"]);
    let half = stdout(&o).lines().count() - 1;
    assert_eq!(half, (2.0 * duration * 50.0).round() as usize + 1);
    let o = reachlab(&["program", PICK_AND_PLACE, "--csv", "--speed", "2"]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("at most 1"), "{}", stderr(&o));
}

#[test]
fn program_console_prints_the_lines_that_store_it_on_the_arm() {
    let o = reachlab(&["program", PICK_AND_PLACE, "--console"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out = stdout(&o);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 1 + 9 + 1, "{out}");
    assert!(lines[0].starts_with("M800 N9 F"), "{}", lines[0]);
    assert!(lines[1..10].iter().all(|l| l.starts_with("M801 I")));
    // Every line parses as the arm's console reads it, and the CRC is the program's.
    for line in &lines {
        assert!(line.len() <= ik_core::proto::MAX_LINE, "{line}");
        assert!(
            ik_core::proto::text::parse(line).unwrap().is_some(),
            "{line}"
        );
    }
    let program = ik_core::program::file::Program::from_json(
        &std::fs::read_to_string(PICK_AND_PLACE).unwrap(),
    )
    .unwrap();
    let stored = ik_core::program::stored::StoredProgram::from_waypoints(
        &program.name,
        &program.limits,
        &program.waypoints,
    )
    .unwrap();
    assert_eq!(lines[10], format!("M802 C{:08x}", stored.crc()));
}

#[test]
fn an_infeasible_program_exits_2_naming_the_waypoint_and_why() {
    let path = program_file(
        "program-too-far.json",
        r#"{"name": "start", "tip": {"x_cm": 18, "y_cm": 0, "z_cm": 4}},
{"name": "too far", "tip": {"x_cm": 60, "y_cm": 0, "z_cm": 4}, "move": "line"}"#,
    );
    let p = path.to_str().unwrap();
    let o = reachlab(&["program", p, "--csv"]);
    assert_eq!(code(&o), 2);
    assert!(
        stdout(&o).is_empty(),
        "nothing is written for a refused run"
    );
    let err = stderr(&o);
    assert!(
        err.contains("waypoint 2 \"too far\", at the waypoint: target is"),
        "{err}"
    );
    assert!(err.contains("beyond the arm's reach"), "{err}");
    let o = reachlab(&["program", p, "--json"]);
    assert_eq!(code(&o), 2);
    let v = json(&o);
    assert_eq!(v["code"], "out_of_reach");
    assert_eq!(v["waypoint"], "too far");
    assert_eq!(v["waypoint_index"], 1);
    // Through the table, on the way: the joint move, and where along it.
    let path = program_file(
        "program-table.json",
        r#"{"name": "low", "joints_deg": [0, 0, -50, 50, 0, 90]},
{"name": "lower", "joints_deg": [0, 30, -50, -90, 0, 90]}"#,
    );
    let o = reachlab(&["program", path.to_str().unwrap(), "--csv"]);
    assert_eq!(code(&o), 2);
    let err = stderr(&o);
    assert!(
        err.contains("waypoint 2 \"lower\", on the joint move to it,"),
        "{err}"
    );
    assert!(err.contains("below the table"), "{err}");
}

#[test]
fn a_malformed_program_gives_the_line_and_column() {
    let path = scratch(
        "program-malformed.json",
        "{\"format\": \"reachlab program\", \"version\": 1,\n\"waypoints\": [\n  {\"name\": \"a\" \"tip\": {}}\n]}",
    );
    let o = reachlab(&["program", path.to_str().unwrap(), "--json"]);
    assert_eq!(code(&o), 2);
    let v = json(&o);
    assert_eq!(v["code"], "bad_program_json");
    assert_eq!(
        (v["line"].as_u64(), v["column"].as_u64()),
        (Some(3), Some(16))
    );
    assert!(
        stderr(&o).contains("line 3, column 16: expected"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn program_plans_on_the_arm_given_with_arm() {
    let mut file: Value = serde_json::from_str(&paper_arm_file()).unwrap();
    // A base that turns only ±20°: the template's A and B (base ∓24°) are out of its range.
    file["base"]["min_deg"] = (-20.0).into();
    file["base"]["max_deg"] = 20.0.into();
    let path = scratch("narrow-base-arm.json", &file.to_string());
    let o = reachlab(&["--arm", path.to_str().unwrap(), "program", PICK_AND_PLACE]);
    assert_eq!(code(&o), 2);
    let err = stderr(&o);
    assert!(
        err.contains("waypoint 1 \"above A\", at the waypoint: base would need"),
        "{err}"
    );
}

/// Two JSON values equal but for numbers within 1e-4 of each other.
fn assert_close(a: &Value, b: &Value) {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!((x - y).abs() <= 1e-4 * x.abs().max(1.0), "{x} vs {y}");
        }
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(x.len(), y.len(), "{a} vs {b}");
            for (k, v) in x {
                assert_close(v, &y[k]);
            }
        }
        _ => assert_eq!(a, b),
    }
}

/// A measured table with recorded joints: 24 poses across the ranges, each target the nominal
/// arm's tip and each "actual" tip the arm's with `offsets` (°) added to the joints.
fn offset_table(offsets: [f32; 4]) -> String {
    let arm = Arm::paper();
    let mut t = String::from(
        "no,target_x_cm,target_y_cm,target_z_cm,actual_x_cm,actual_y_cm,actual_z_cm,j1_deg,j2_deg,j3_deg,j4_deg\n",
    );
    for i in 0..24 {
        let f = i as f32;
        let d = [
            -70.0 + 6.0 * f,
            30.0 + (f * 37.0) % 120.0,
            -70.0 + (f * 23.0) % 120.0,
            -80.0 + (f * 41.0) % 150.0,
        ];
        let target = arm.tip(&ik_core::Joints::from_degrees(d));
        let actual = arm.tip(&ik_core::Joints::from_degrees(std::array::from_fn(|j| {
            d[j] + offsets[j]
        })));
        t += &format!(
            "{},{},{},{},{},{},{},{},{},{},{}\n",
            i + 1,
            target[0],
            target[1],
            target[2],
            actual[0],
            actual[1],
            actual[2],
            d[0],
            d[1],
            d[2],
            d[3]
        );
    }
    t
}

#[test]
fn calibrate_json_recovers_offsets_and_its_arm_reads_back() {
    let offsets = [1.5, -2.0, 2.5, -1.0];
    let path = scratch("offsets.csv", &offset_table(offsets));
    let o = reachlab(&["calibrate", path.to_str().unwrap(), "--json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let v = json(&o);
    let got = nums(&v["offsets_deg"]);
    assert_eq!(got.len(), 4);
    for (g, w) in got.iter().zip(offsets) {
        assert!((g - f64::from(w)).abs() < 0.01, "{got:?} vs {offsets:?}");
    }
    assert!(v["rms_before_cm"].as_f64().unwrap() > 0.5);
    assert!(v["rms_after_cm"].as_f64().unwrap() < 0.01);
    assert!(v["cross_validated_rms_cm"].as_f64().unwrap() < 0.01);
    for key in [
        "fitted",
        "unidentifiable",
        "warnings",
        "rows",
        "error_model",
    ] {
        assert!(!v[key].is_null(), "{key} missing");
    }
    // The corrected arm is an arm file: `--arm` reads it and prints it back, the same to f32
    // rounding (the file's degrees go through radians).
    let arm_path = scratch("calibrated-arm.json", &v["arm"].to_string());
    let back = reachlab(&["--arm", arm_path.to_str().unwrap(), "arm"]);
    assert_eq!(code(&back), 0, "{}", stderr(&back));
    assert_close(&json(&back), &v["arm"]);
    // Its servo zeros carry the offsets: p0' = p0 - 11.11 us/deg * offset.
    let p0 = v["arm"]["shoulder"]["servo"]["pulse_at_zero_us"]
        .as_f64()
        .unwrap();
    assert!((p0 - (500.0 + 2000.0 / 180.0 * 2.0)).abs() < 0.2, "{p0}");
}

#[test]
fn calibrate_on_table_one_reports_and_warns() {
    let o = reachlab(&["calibrate", TABLE1]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("before 6.93 cm"), "{out}");
    assert!(out.contains("Leave-one-out RMS"), "{out}");
    assert!(out.contains("Error model fitted"), "{out}");
    let err = stderr(&o);
    assert!(err.contains("cannot identify the"), "{err}");
    assert!(err.contains("only 10 rows"), "{err}");
}

#[test]
fn calibrate_on_the_base_axis_warns_about_the_base_offset() {
    let mut t = String::from(
        "no,target_x_cm,target_y_cm,target_z_cm,actual_x_cm,actual_y_cm,actual_z_cm\n",
    );
    for i in 0..8 {
        let z = 20.0 + 3.0 * i as f32;
        t += &format!("{},0,0,{z},0.3,-0.2,{}\n", i + 1, z - 1.0);
    }
    let path = scratch("on-axis.csv", &t);
    let o = reachlab(&["calibrate", path.to_str().unwrap(), "--json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let v = json(&o);
    let warnings: Vec<&str> = v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    assert!(
        warnings
            .iter()
            .any(|w| w.starts_with("cannot identify the base offset: it moves no measured tip")),
        "{warnings:?}"
    );
}

#[test]
fn calibrate_exit_codes_follow_stats() {
    let mut t = offset_table([1.0, 0.0, 0.0, 0.0]);
    t += "25,1,2,three,4,5,6,0,90,0,0\n";
    let path = scratch("offsets-broken.csv", &t);
    let o = reachlab(&["calibrate", path.to_str().unwrap()]);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    assert!(stderr(&o).contains("line 26"), "{}", stderr(&o));
    let missing = reachlab(&["calibrate", "no-such-file.csv", "--json"]);
    assert_eq!(code(&missing), 2);
    let one = scratch(
        "one-row.csv",
        "no,target_x_cm,target_y_cm,target_z_cm,actual_x_cm,actual_y_cm,actual_z_cm\n1,10,0,30,11,0,29\n",
    );
    let o = reachlab(&["calibrate", one.to_str().unwrap(), "--json"]);
    assert_eq!(code(&o), 2);
    assert_eq!(json(&o)["code"], "cannot_calibrate");
}

#[test]
fn lesson_check_lists_the_steps_and_refuses_a_bad_file_at_its_line() {
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/lessons/joint-limits.json"
    );
    let o = reachlab(&["lesson", "check", file]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("lesson \"joint-limits\""), "{text}");
    assert!(text.contains("3 steps: loads"), "{text}");
    assert!(
        text.contains("   check: failure \"joint_limit\" and answer the same as failure.joint"),
        "{text}"
    );
    let o = reachlab(&["lesson", "check", file, "--json"]);
    assert_eq!(code(&o), 0);
    let v = json(&o);
    assert_eq!(v["id"], "joint-limits");
    assert_eq!(v["steps"].as_array().unwrap().len(), 3);
    assert_eq!(v["steps"][2]["choices"][3], "wrist_pitch");

    let bad = scratch(
        "bad-lesson.json",
        "{\n  \"format\": \"reachlab lesson\", \"version\": 1, \"id\": \"x\", \"title\": \"X\",\n  \"steps\": [{ \"explanation\": \"E\", \"task\": \"T\", \"hint\": \"H\",\n    \"check\": { \"quantity\": \"elbow\", \"is\": true } }]\n}\n",
    );
    let path = bad.to_str().unwrap();
    let o = reachlab(&["lesson", "check", path]);
    assert_eq!(code(&o), 2);
    let err = stderr(&o);
    assert!(
        err.contains("line 4, column 34: unknown quantity \"elbow\""),
        "{err}"
    );
    let o = reachlab(&["lesson", "check", path, "--json"]);
    assert_eq!(code(&o), 2);
    let v: Value = serde_json::from_str(stdout(&o).trim())
        .unwrap_or_else(|_| serde_json::from_str(stderr(&o).trim()).unwrap());
    assert_eq!(v["code"], "bad_lesson_file");
    assert_eq!(
        (v["line"].as_u64(), v["column"].as_u64()),
        (Some(4), Some(34))
    );
}

#[test]
fn lesson_and_program_files_over_1_mb_are_refused_before_parsing_and_the_next_file_reads() {
    let big = scratch("huge.json", &" ".repeat(1_000_001));
    let path = big.to_str().unwrap();
    for (args, code_name) in [
        (vec!["lesson", "check", path], "bad_lesson_file"),
        (vec!["program", path, "--csv"], "bad_program_file"),
    ] {
        let o = reachlab(&args);
        assert_eq!(code(&o), 2, "{args:?}");
        assert!(stderr(&o).contains("larger than 1 MB"), "{}", stderr(&o));
        let mut json = args.clone();
        json.push("--json");
        let o = reachlab(&json);
        let v: Value = serde_json::from_str(stdout(&o).trim())
            .unwrap_or_else(|_| serde_json::from_str(stderr(&o).trim()).unwrap());
        assert_eq!(v["code"], code_name);
    }
    // The next good files are read as ever.
    let o = reachlab(&["lesson", "check", "../assets/lessons/joint-limits.json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let o = reachlab(&["program", "../assets/programs/square.json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
}
