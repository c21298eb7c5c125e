//! Where the lab's rows come from: the paper's ten targets, a grid, one typed target, the paper's
//! own data, or a CSV file; and where they go: a CSV file.

use ik_core::lab::Column;
use leptos::prelude::*;

use super::{Lab, number_box};
use crate::lab::plan::{Grid, paper_table, paper_targets};
use crate::lab::point;
use crate::ui::context::{PageArm, PageRequest};
use crate::ui::files::{chosen, download, text_of};

/// The file name Export downloads.
pub const EXPORT_NAME: &str = "reachlab-experiment.csv";
/// The largest experiment file read (bytes): thousands of rows, far more than a person measures.
const MAX_FILE_BYTES: f64 = 1024.0 * 1024.0;

/// The plan's bar.
#[component]
pub(super) fn PlanBar(lab: Lab) -> impl IntoView {
    let PageArm(arm) = expect_context();
    let PageRequest(request) = expect_context();
    let text = |s: &str| RwSignal::new(s.to_owned());
    // A grid in front of the arm at table height, and one typed target: editable starting points.
    let grid = [
        text("5"),
        text("15"),
        text("-10"),
        text("10"),
        text("20"),
        text("3"),
        text("3"),
    ];
    let typed = [text("10"), text("0"), text("25")];

    let on_paper = move |_| {
        lab.notebook.update(|n| n.plan(&paper_targets()));
        lab.say(
            false,
            "Planned the paper's ten targets. Run each on the arm, measure the tip and type it in.",
        );
    };
    let on_example = move |_| {
        lab.notebook.update(|n| n.replace(paper_table()));
        lab.say(
            false,
            "Loaded the paper's Table I: its ten targets and the positions it measured.",
        );
    };
    let on_grid = move |_| {
        let t: Vec<String> = grid.iter().map(|s| s.get_untracked()).collect();
        let num = |s: &str| s.trim().parse::<f32>().unwrap_or(f32::NAN);
        let count = |s: &str| s.trim().parse::<usize>().unwrap_or(0);
        let g = Grid {
            x: [num(&t[0]), num(&t[1])],
            y: [num(&t[2]), num(&t[3])],
            z: num(&t[4]),
            count: [count(&t[5]), count(&t[6])],
        };
        let reached = arm.with_untracked(|a| g.reachable(a, &request.get_untracked()));
        match reached {
            Ok((points, dropped)) => {
                lab.notebook.update(|n| n.plan(&points));
                let left = if dropped == 0 {
                    String::new()
                } else {
                    format!(" ({dropped} of the grid's points are out of reach and left out)")
                };
                lab.say(
                    false,
                    format!("Planned {} grid targets{left}.", points.len()),
                );
            }
            Err(e) => lab.say(true, format!("No grid planned: {e}.")),
        }
    };
    let on_add = move |_| {
        let t: Vec<String> = typed.iter().map(|s| s.get_untracked()).collect();
        match point(
            [&t[0], &t[1], &t[2]],
            [Column::TargetX, Column::TargetY, Column::TargetZ],
        ) {
            Ok(p) => {
                lab.notebook.update(|n| n.plan(&[p]));
                lab.say(false, "Added the target.");
            }
            Err(e) => lab.say(true, format!("Not added: {e}.")),
        }
    };
    let replace = RwSignal::new(true);
    let on_import = move |ev: leptos::ev::Event| {
        let Some(file) = chosen(&ev) else {
            return;
        };
        let name = file.name();
        wasm_bindgen_futures::spawn_local(async move {
            let text = match text_of(&file, MAX_FILE_BYTES).await {
                Ok(t) => t,
                Err(why) => {
                    lab.say(
                        true,
                        format!("Could not import {name}: {why}. The rows are unchanged."),
                    );
                    return;
                }
            };
            let mut result = None;
            lab.notebook
                .update(|n| result = Some(n.import(&text, replace.get_untracked())));
            match result {
                Some(Ok(imported)) if imported.rejected.is_empty() => lab.say(
                    false,
                    format!("Imported {} row(s) from {name}.", imported.loaded),
                ),
                Some(Ok(imported)) => {
                    let reasons: Vec<String> = imported
                        .rejected
                        .iter()
                        .map(|r| match r.column() {
                            Some(c) => format!("line {}, column {c}: {}", r.line, r.problem),
                            None => r.to_string(),
                        })
                        .collect();
                    lab.say(
                        true,
                        format!(
                            "Imported {} row(s) from {name}; {} row(s) were left out: {}.",
                            imported.loaded,
                            reasons.len(),
                            reasons.join("; ")
                        ),
                    );
                }
                Some(Err(e)) => lab.say(
                    true,
                    format!("Could not import {name}: {e}. The rows are unchanged."),
                ),
                None => {}
            }
        });
    };
    let on_export = move |_| {
        let text = lab.notebook.with_untracked(|n| n.export());
        match download(EXPORT_NAME, "text/csv", &text) {
            Ok(()) => lab.say(false, format!("Exported {EXPORT_NAME}.")),
            Err(why) => lab.say(true, why),
        }
    };
    let on_clear = move |_| {
        lab.notebook.update(|n| n.clear());
        lab.say(false, "Cleared the rows (Undo brings them back).");
    };

    view! {
        <div class="lab-plan">
            <div class="lab-actions" role="group" aria-label="Plan targets">
                <button type="button" id="lab-plan-paper" class="link-button" on:click=on_paper>
                    "Plan the paper's ten targets"
                </button>
                <button type="button" id="lab-example" class="link-button" on:click=on_example>
                    "Load the paper's data (Table I)"
                </button>
                <button type="button" id="lab-export" class="link-button" on:click=on_export>
                    "Export CSV"
                </button>
                <label class="link-button lab-file">
                    "Import CSV"
                    <input id="lab-import" type="file" accept=".csv,text/csv" on:change=on_import />
                </label>
                <label class="lab-check">
                    <input
                        id="lab-import-replace"
                        type="checkbox"
                        prop:checked=move || replace.get()
                        on:change=move |ev| replace.set(event_target_checked(&ev))
                    />
                    "an import replaces the rows"
                </label>
                <button type="button" id="lab-clear" class="link-button" on:click=on_clear>
                    "Clear"
                </button>
            </div>
            <fieldset class="lab-grid">
                <legend>"A grid at one height (cm), with the page's pitch choice"</legend>
                {number_box("lab-grid-x0", "x from", grid[0], || ())}
                {number_box("lab-grid-x1", "x to", grid[1], || ())}
                {number_box("lab-grid-y0", "y from", grid[2], || ())}
                {number_box("lab-grid-y1", "y to", grid[3], || ())}
                {number_box("lab-grid-z", "z", grid[4], || ())}
                {number_box("lab-grid-nx", "points along x", grid[5], || ())}
                {number_box("lab-grid-ny", "points along y", grid[6], || ())}
                <button type="button" id="lab-plan-grid" class="link-button" on:click=on_grid>
                    "Plan the grid"
                </button>
            </fieldset>
            <fieldset class="lab-typed">
                <legend>"One target (cm)"</legend>
                {number_box("lab-add-x", "x", typed[0], || ())}
                {number_box("lab-add-y", "y", typed[1], || ())}
                {number_box("lab-add-z", "z", typed[2], || ())}
                <button type="button" id="lab-add" class="link-button" on:click=on_add>
                    "Add target"
                </button>
            </fieldset>
        </div>
    }
}
