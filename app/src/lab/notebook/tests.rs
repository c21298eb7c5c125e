use super::*;
use crate::lab::plan::{Grid, GridError, MAX_GRID_POINTS, paper_table, paper_targets};
use crate::state::{PitchMode, Request};
use ik_core::Arm;

fn measured(notebook: &Notebook) -> usize {
    notebook
        .rows()
        .iter()
        .filter(|m| m.actual_cm.is_some())
        .count()
}

#[test]
fn the_paper_table_is_built_in() {
    let e = paper_table();
    assert_eq!(e.rows.len(), 10);
    assert_eq!(e.rows[2].target_cm, [10.0, 0.0, 30.0]);
    assert_eq!(e.rows[2].actual_cm, Some([11.0, 0.0, 22.0]));
    assert_eq!(paper_targets()[9], [10.0, 0.0, 25.0]);
}

#[test]
fn planned_rows_are_numbered_on_and_unmeasured() {
    let mut n = Notebook::default();
    n.plan(&paper_targets());
    assert_eq!(n.rows().len(), 10);
    assert_eq!(measured(&n), 0);
    n.delete(9).unwrap();
    n.plan(&[[1.0, 2.0, 3.0]]);
    assert_eq!(n.rows().last().unwrap().no, 10, "one past the largest left");
    assert_eq!(n.undoable(), Some("planning targets"));
}

#[test]
fn a_bad_actual_changes_nothing_and_the_next_good_one_lands() {
    let mut n = Notebook::default();
    n.plan(&paper_targets());
    let before = n.clone();
    for (text, problem) in [
        (["1", "NaN", "3"], FieldProblem::NotFinite),
        (["abc", "2", "3"], FieldProblem::NotANumber),
        (["1", "2", "1e40"], FieldProblem::TooLarge),
        (["1", "20000", "3"], FieldProblem::Implausible),
        (["1", "", "3"], FieldProblem::Empty),
    ] {
        let err = n.set_actual(2, text).unwrap_err();
        assert!(
            matches!(err, EditError::Field { problem: p, .. } if p == problem),
            "{text:?}: {err:?}"
        );
        assert!(err.to_string().contains("actual_"), "{err}");
        assert_eq!(n, before, "{text:?} changed the notebook");
    }
    assert_eq!(n.set_actual(10, ["1", "2", "3"]), Err(EditError::NoRow(10)));
    n.set_actual(2, [" 11", "0", "22 "]).unwrap();
    assert_eq!(n.rows()[2].actual_cm, Some([11.0, 0.0, 22.0]));
    // All three empty: not measured again.
    n.set_actual(2, ["", " ", ""]).unwrap();
    assert_eq!(n.rows()[2].actual_cm, None);
}

#[test]
fn undo_takes_back_each_change_in_turn() {
    let mut n = Notebook::default();
    n.plan(&paper_targets());
    n.set_actual(0, ["0", "0", "47.5"]).unwrap();
    n.delete(1).unwrap();
    assert_eq!(n.rows().len(), 9);
    assert_eq!(n.undo(), Some("deleting a row"));
    assert_eq!(n.rows().len(), 10);
    assert_eq!(n.undo(), Some("a measured position"));
    assert_eq!(n.rows()[0].actual_cm, None);
    assert_eq!(n.undo(), Some("planning targets"));
    assert!(n.rows().is_empty());
    assert_eq!(n.undo(), None);
    // A change that changes nothing is no step; the depth is bounded.
    n.clear();
    assert_eq!(n.undoable(), None);
    for i in 0..UNDO_DEPTH + 5 {
        n.plan(&[[i as f32, 0.0, 20.0]]);
    }
    let mut steps = 0;
    while n.undo().is_some() {
        steps += 1;
    }
    assert_eq!(steps, UNDO_DEPTH);
    assert_eq!(n.rows().len(), 5, "the oldest five are beyond undo");
}

#[test]
fn joints_recorded_by_a_run_are_kept_and_exported() {
    let mut n = Notebook::default();
    n.plan(&[[10.0, 0.0, 30.0]]);
    n.record_joints(0, [0.0, 10.0, -20.0, f32::NAN]);
    assert_eq!(
        n.rows()[0].joints_deg,
        None,
        "a non-finite angle is not recorded"
    );
    n.record_joints(0, [0.0, 10.0, -20.0, -30.0]);
    n.record_joints(5, [1.0; 4]);
    assert_eq!(n.rows()[0].joints_deg, Some([0.0, 10.0, -20.0, -30.0]));
    assert!(n.export().contains("j1_deg"), "{}", n.export());
}

#[test]
fn export_import_export_gives_the_same_bytes() {
    let mut n = Notebook::new(paper_table());
    n.set_actual(3, ["8.25", "0.125", "27"]).unwrap();
    n.plan(&[[12.5, -3.75, 20.0]]);
    n.record_joints(10, [-16.7, 33.1, -71.05, -52.05]);
    let first = n.export();
    assert!(
        first.starts_with("# reachlab experiment, version 1\n"),
        "{first}"
    );
    let mut back = Notebook::default();
    let imported = back.import(&first, true).unwrap();
    assert_eq!(imported.loaded, 11);
    assert!(imported.rejected.is_empty());
    assert_eq!(back.rows(), n.rows());
    assert_eq!(back.export(), first);
    let (restored, rejected) = Notebook::restore(&first).unwrap();
    assert!(rejected.is_empty());
    assert_eq!(restored.export(), first);
}

#[test]
fn a_bad_row_is_reported_with_its_line_and_the_good_rows_load() {
    let mut n = Notebook::default();
    n.plan(&[[1.0, 2.0, 20.0]]);
    let text = "no,target_x_cm,target_y_cm,target_z_cm,actual_x_cm,actual_y_cm,actual_z_cm\n\
                1,0,0,47.5,0,0,47.5\n\
                2,0,abc,30,0,0,27\n\
                3,10,0,30,11,0,NaN\n\
                4,5,0,30,8,0,27\n";
    let imported = n.import(text, false).unwrap();
    assert_eq!(imported.loaded, 2);
    let at: Vec<(usize, Option<usize>)> = imported
        .rejected
        .iter()
        .map(|r| (r.line, r.column()))
        .collect();
    assert_eq!(at, [(3, Some(3)), (4, Some(7))]);
    assert_eq!(n.rows().len(), 3, "appended to the row there");
    // A file that is no experiment changes nothing; the next good one still loads.
    let before = n.clone();
    assert!(n.import("", true).is_err());
    assert!(n.import("x,y\n1,2\n", true).is_err());
    assert_eq!(n, before);
    n.import(PAPER_TABLE_I_TEXT, true).unwrap();
    assert_eq!(n.rows().len(), 10);
    assert_eq!(n.undo(), Some("importing a file"));
    assert_eq!(n.rows().len(), 3);
}

const PAPER_TABLE_I_TEXT: &str = crate::lab::PAPER_TABLE_I;

#[test]
fn thresholds_are_checked() {
    let s = Settings::parse("1", "0.5", "8").unwrap();
    assert_eq!(s, Settings::default());
    assert_eq!(
        Settings::parse("-1", "0.5", "8"),
        Err(SettingsError::NotADistance("tolerance"))
    );
    assert_eq!(
        Settings::parse("1", "NaN", "8"),
        Err(SettingsError::NotADistance("vertical reach bound"))
    );
    assert_eq!(Settings::parse("1", "8", "8"), Err(SettingsError::Order));
    assert!(Settings::parse("1", "0.5", "1e40").is_err());
}

#[test]
fn a_grid_plans_what_the_arm_reaches() {
    let g = Grid {
        x: [5.0, 15.0],
        y: [-10.0, 10.0],
        z: 20.0,
        count: [3, 5],
    };
    let points = g.points().unwrap();
    assert_eq!(points.len(), 15);
    assert_eq!(points[0], [5.0, -10.0, 20.0]);
    assert_eq!(points[1], [10.0, -10.0, 20.0]);
    assert_eq!(points[14], [15.0, 10.0, 20.0]);
    let one = Grid { count: [1, 1], ..g };
    assert_eq!(one.points().unwrap(), [[10.0, 0.0, 20.0]]);
    assert_eq!(
        Grid { count: [0, 3], ..g }.points(),
        Err(GridError::Count(0))
    );
    assert_eq!(
        Grid {
            count: [MAX_GRID_POINTS, 2],
            ..g
        }
        .points(),
        Err(GridError::Count(2 * MAX_GRID_POINTS))
    );
    assert_eq!(Grid { z: f32::NAN, ..g }.points(), Err(GridError::Bound));

    let arm = Arm::default();
    let request = Request {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        mode: PitchMode::Auto,
        pitch_deg: -90.0,
    };
    // Out to 60 cm: beyond the 36.5 cm the arm reaches, so the far points are dropped.
    let wide = Grid {
        x: [5.0, 60.0],
        y: [0.0, 0.0],
        z: 20.0,
        count: [12, 1],
    };
    let (kept, dropped) = wide.reachable(&arm, &request).unwrap();
    assert_eq!(kept.len() + dropped, 12);
    assert!(dropped > 0 && !kept.is_empty(), "{kept:?}");
    assert!(kept.iter().all(|p| p[0] < 37.0));
    let far = Grid {
        x: [80.0, 90.0],
        ..wide
    };
    assert_eq!(
        far.reachable(&arm, &request),
        Err(GridError::NothingReachable { tried: 12 })
    );
}
