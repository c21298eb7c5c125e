use std::string::ToString;
use std::vec;

use super::*;
use crate::lab::field::FieldProblem;

/// The paper's Table I as shipped.
pub(crate) const TABLE1: &str = include_str!("../../../../tests/data/table1-target-vs-actual.csv");

const PAPER: &str = "no,target_x_cm,target_y_cm,target_z_cm,actual_x_cm,actual_y_cm,actual_z_cm";

fn rejected(import: &Import) -> Vec<(usize, Option<usize>)> {
    import
        .rejected
        .iter()
        .map(|e| (e.line, e.column()))
        .collect()
}

#[test]
fn table_i_reads_and_writes_back_byte_for_byte() {
    let import = read(TABLE1).unwrap();
    assert!(import.rejected.is_empty(), "{:?}", import.rejected);
    let e = &import.experiment;
    assert_eq!(e.version, 0, "the paper's format has no version line");
    assert_eq!(e.rows.len(), 10);
    assert_eq!(import.lines, (2..=11).collect::<Vec<_>>());
    assert_eq!(e.rows[0].target_cm, [0.0, 0.0, 47.5]);
    assert_eq!(e.rows[4].actual_cm, Some([6.0, -7.0, 26.0]));
    assert_eq!(e.rows[9].no, 10);
    assert_eq!(write(e), TABLE1);
}

#[test]
fn export_import_export_is_byte_identical() {
    // Awkward numbers (shortest-text f32s, tiny, negative zero), planned rows, joints on some.
    let experiment = Experiment {
        version: EXPERIMENT_VERSION,
        rows: vec![
            Measurement {
                no: 1,
                target_cm: [0.1, -0.0, 1e-7],
                actual_cm: Some([9999.999, -10_000.0, 1.0 / 3.0]),
                joints_deg: Some([0.0, 115.985_02, -41.5225, -90.0]),
            },
            Measurement {
                no: 18_446_744_073_709_551_615,
                target_cm: [5.0, 5.0, 30.0],
                actual_cm: None,
                joints_deg: None,
            },
        ],
    };
    let first = write(&experiment);
    assert!(
        first.starts_with("# reachlab experiment, version 1\n"),
        "{first}"
    );
    assert!(
        first.lines().skip(2).all(|l| !l.contains(['e', 'E'])),
        "no exponents: {first}"
    );
    let import = read(&first).unwrap();
    assert!(import.rejected.is_empty(), "{:?}", import.rejected);
    assert_eq!(import.experiment, experiment, "the same numbers come back");
    assert_eq!(write(&import.experiment), first);
    // Without joints, only the paper's columns; planned rows keep their empty actual fields.
    let mut planned = experiment.clone();
    planned.rows.iter_mut().for_each(|m| m.joints_deg = None);
    let text = write(&planned);
    assert_eq!(text.lines().nth(1), Some(PAPER));
    assert_eq!(text.lines().nth(3), Some("18446744073709551615,5,5,30,,,"));
    assert_eq!(write(&read(&text).unwrap().experiment), text);
}

#[test]
fn columns_in_any_order_with_crlf_bom_blank_lines_and_quotes() {
    let text = "\u{feff}\r\n ACTUAL_Z_CM , actual_y_cm,actual_x_cm,target_z_cm,target_y_cm,target_x_cm,no\r\n\
                22,0,11,30,0,10,3\r\n\r\n   \r\n\"27\",\"0\",\"8\",30,0,5,4\r\n";
    let import = read(text).unwrap();
    assert!(import.rejected.is_empty(), "{:?}", import.rejected);
    assert_eq!(import.lines, [3, 6]);
    let rows = &import.experiment.rows;
    assert_eq!(rows[0].target_cm, [10.0, 0.0, 30.0]);
    assert_eq!(rows[0].actual_cm, Some([11.0, 0.0, 22.0]));
    assert_eq!(rows[1].no, 4);
    assert_eq!(rows[1].actual_cm, Some([8.0, 0.0, 27.0]));
    assert_eq!(
        write(&import.experiment),
        format!("{PAPER}\n3,10,0,30,11,0,22\n4,5,0,30,8,0,27\n"),
        "written back in the paper's order, LF, no byte-order mark"
    );
}

#[test]
fn optional_columns_actual_and_joints() {
    // Planned targets only.
    let import = read("no,target_x_cm,target_y_cm,target_z_cm\n1,10,0,30\n2,5,5,30\n").unwrap();
    assert!(import.rejected.is_empty());
    assert!(import.experiment.rows.iter().all(|m| m.actual_cm.is_none()));
    // Joints, recorded for one row of two.
    let text = format!(
        "{PAPER},j4_deg,j3_deg,j2_deg,j1_deg\n1,10,0,30,11,0,22,-90,-41.5,116,0\n2,5,0,30,,,,,,,\n"
    );
    let import = read(&text).unwrap();
    assert!(import.rejected.is_empty(), "{:?}", import.rejected);
    let rows = &import.experiment.rows;
    assert_eq!(rows[0].joints_deg, Some([0.0, 116.0, -41.5, -90.0]));
    assert_eq!((rows[1].actual_cm, rows[1].joints_deg), (None, None));
}

#[test]
fn each_bad_row_is_reported_with_its_line_and_column_and_the_rest_load() {
    let lines = [
        PAPER,
        "1,0,0,47.5,0,0,47.5",
        "2,0,0,30,0,0",           // line 3: a column missing
        "3,10,0,thirty,11,0,22",  // line 4: text in a number
        "4,5,0,30,NaN,0,27",      // line 5: NaN
        "5,5,-5,30,6,-inf,26",    // line 6: infinity
        "6,5,-10,30,5,-12,20000", // line 7: implausible
        "7,5,5,30,8,7,25",
        "8,10,0,30,14,,22",     // line 9: part of the actual position
        "9,10,5,30,13,5,21,99", // line 10: a field too many
        "x,10,0,25,15,0,18",    // line 11: not a row number
        "10,10,0,25,15,0,18",
    ];
    let import = read(&(lines.join("\n") + "\n")).unwrap();
    assert_eq!(
        rejected(&import),
        [
            (3, None),
            (4, Some(4)),
            (5, Some(5)),
            (6, Some(6)),
            (7, Some(7)),
            (9, Some(6)),
            (10, None),
            (11, Some(1)),
        ]
    );
    let messages: Vec<String> = import.rejected.iter().map(ToString::to_string).collect();
    for (got, want) in messages.iter().zip([
        "line 3: expected 7 fields like the header, found 6",
        "line 4: target_z_cm = \"thirty\" is not a number; give a number of cm",
        "line 5: actual_x_cm = \"NaN\" is not a finite number",
        "line 6: actual_y_cm = \"-inf\" is not a finite number",
        "line 7: actual_z_cm = \"20000\" is beyond ±10000 cm",
        "line 9: actual_y_cm is empty while others of its group are not",
        "line 10: expected 7 fields like the header, found 8",
        "line 11: no = \"x\" is not a row number",
    ]) {
        assert!(got.starts_with(want), "{got:?} vs {want:?}");
    }
    match &import.rejected[1].problem {
        RowProblem::Field {
            column, problem, ..
        } => assert_eq!(
            (*column, *problem),
            (Column::TargetZ, FieldProblem::NotANumber)
        ),
        other => panic!("{other:?}"),
    }
    assert_eq!(import.lines, [2, 8, 12], "the good rows still load");
    let nos: Vec<u64> = import.experiment.rows.iter().map(|m| m.no).collect();
    assert_eq!(nos, [1, 7, 10]);
}

#[test]
fn a_stray_quote_costs_only_its_own_line() {
    let text = format!(
        "{PAPER}\n1,0,0,47.5,0,0,47.5\n2,0,0,\"30,0,0,27\n3,10,0,30,11,0,22\n\n4,5,0,30,8,0,27\n"
    );
    let import = read(&text).unwrap();
    assert_eq!(rejected(&import), [(3, None)]);
    let e = import.rejected[0].to_string();
    assert!(e.contains("lines 3–6") && e.contains("stray"), "{e}");
    assert_eq!(import.lines, [2, 4, 6]);
}

#[test]
fn versions() {
    let v1 = format!("# reachlab experiment, version 1\n{PAPER}\n1,0,0,47.5,0,0,47.5\n");
    let import = read(&v1).unwrap();
    assert_eq!(import.experiment.version, 1);
    assert_eq!(import.lines, [3]);
    assert_eq!(write(&import.experiment), v1);
    // Spacing and blank lines around it are fine.
    let loose =
        format!("\n  #  reachlab experiment ,  version 1  \n\n{PAPER}\n1,0,0,47.5,0,0,47.5\n");
    assert!(
        read(&loose).is_err(),
        "the words are exact: `# reachlab experiment`"
    );
    let spaced =
        format!("\n# reachlab experiment ,  version   1\n\n{PAPER}\n1,0,0,47.5,0,0,47.5\n");
    assert_eq!(read(&spaced).unwrap().lines, [5]);
    // A newer version is refused with what to do.
    let v2 = format!("# reachlab experiment, version 2\n{PAPER},grip_n\n1,0,0,47.5,0,0,47.5,3\n");
    let e = read(&v2).unwrap_err();
    assert_eq!(e, FileError::NewerVersion { found: 2 });
    assert_eq!(
        e.to_string(),
        "this experiment file is version 2; this reachlab reads up to version 1: update reachlab to read it"
    );
    // Another # line, a version line with no table, an empty file.
    assert_eq!(
        read(&format!("# my notes\n{PAPER}\n")),
        Err(FileError::BadVersionLine { line: 1 })
    );
    assert_eq!(
        read("# reachlab experiment, version 1\n"),
        Err(FileError::NoHeader)
    );
    assert_eq!(read(" \r\n\n"), Err(FileError::NoHeader));
    // A bad header names its line.
    let e = read("# reachlab experiment, version 0\n\nno,x,y\n").unwrap_err();
    assert_eq!(
        e,
        FileError::Header {
            line: 3,
            error: HeaderError::Unknown("x".into())
        }
    );
    assert!(
        e.to_string()
            .starts_with("line 3 (header): unknown column \"x\""),
        "{e}"
    );
}
