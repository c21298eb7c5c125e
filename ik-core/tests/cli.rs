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

fn reachlab_stdin(args: &[&str], input: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_reachlab"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("reachlab runs");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    child.wait_with_output().unwrap()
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

/// RFC 4180 fields of one line (enough for the output checked here).
fn split_csv(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut field = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                chars.next();
                field.push('"');
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut field)),
            (c, _) => field.push(c),
        }
    }
    out.push(field);
    out
}
