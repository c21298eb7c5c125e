//! Where the lab's rows come from: the paper's ten targets, a grid, one typed target, the paper's
//! own data, or a CSV file; and where they go: a CSV file.

use ik_core::lab::Column;
use leptos::prelude::*;

use super::{Lab, number_box};
use crate::i18n::{parse_number, t, t_with};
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
        lab.say(false, t("lab.planned_paper"));
    };
    let on_example = move |_| {
        lab.notebook.update(|n| n.replace(paper_table()));
        lab.say(false, t("lab.loaded_paper"));
    };
    let on_grid = move |_| {
        let text: Vec<String> = grid.iter().map(|s| s.get_untracked()).collect();
        let count = |s: &str| s.trim().parse::<usize>().unwrap_or(0);
        let g = Grid {
            x: [parse_number(&text[0]), parse_number(&text[1])],
            y: [parse_number(&text[2]), parse_number(&text[3])],
            z: parse_number(&text[4]),
            count: [count(&text[5]), count(&text[6])],
        };
        let reached = arm.with_untracked(|a| g.reachable(a, &request.get_untracked()));
        match reached {
            Ok((points, dropped)) => {
                lab.notebook.update(|n| n.plan(&points));
                let words = if dropped == 0 {
                    t_with("lab.planned_grid", &[("n", &points.len())])
                } else {
                    t_with(
                        "lab.planned_grid_dropped",
                        &[("n", &points.len()), ("dropped", &dropped)],
                    )
                };
                lab.say(false, words);
            }
            Err(e) => lab.say(true, t_with("lab.no_grid", &[("why", &e)])),
        }
    };
    let on_add = move |_| {
        let text: Vec<String> = typed.iter().map(|s| s.get_untracked()).collect();
        match point(
            [&text[0], &text[1], &text[2]],
            [Column::TargetX, Column::TargetY, Column::TargetZ],
        ) {
            Ok(p) => {
                lab.notebook.update(|n| n.plan(&[p]));
                lab.say(false, t("lab.added_target"));
            }
            Err(e) => lab.say(true, t_with("lab.not_added", &[("why", &e)])),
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
                        t_with("lab.import_failed", &[("name", &name), ("why", &why)]),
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
                    t_with("lab.imported", &[("n", &imported.loaded), ("name", &name)]),
                ),
                Some(Ok(imported)) => {
                    let reasons: Vec<String> = imported
                        .rejected
                        .iter()
                        .map(|r| match r.column() {
                            Some(c) => t_with(
                                "lab.import_line_column",
                                &[("line", &r.line), ("column", &c), ("why", &r.problem)],
                            ),
                            None => r.to_string(),
                        })
                        .collect();
                    lab.say(
                        true,
                        t_with(
                            "lab.imported_left_out",
                            &[
                                ("n", &imported.loaded),
                                ("name", &name),
                                ("left", &reasons.len()),
                                ("reasons", &reasons.join("; ")),
                            ],
                        ),
                    );
                }
                Some(Err(e)) => lab.say(
                    true,
                    t_with("lab.import_failed", &[("name", &name), ("why", &e)]),
                ),
                None => {}
            }
        });
    };
    let on_export = move |_| {
        let text = lab.notebook.with_untracked(|n| n.export());
        match download(EXPORT_NAME, "text/csv", &text) {
            Ok(()) => lab.say(false, t_with("lab.exported", &[("name", &EXPORT_NAME)])),
            Err(why) => lab.say(true, why),
        }
    };
    let on_clear = move |_| {
        lab.notebook.update(|n| n.clear());
        lab.say(false, t("lab.cleared"));
    };

    view! {
        <div class="lab-plan">
            <div class="lab-actions" role="group" aria-label=move || t("lab.plan_targets")>
                <button type="button" id="lab-plan-paper" class="link-button" on:click=on_paper>
                    {move || t("lab.plan_paper")}
                </button>
                <button type="button" id="lab-example" class="link-button" on:click=on_example>
                    {move || t("lab.load_paper")}
                </button>
                <button type="button" id="lab-export" class="link-button" on:click=on_export>
                    {move || t("lab.export_csv")}
                </button>
                <label class="link-button lab-file">
                    {move || t("lab.import_csv")}
                    <input id="lab-import" type="file" accept=".csv,text/csv" on:change=on_import />
                </label>
                <label class="lab-check">
                    <input
                        id="lab-import-replace"
                        type="checkbox"
                        prop:checked=move || replace.get()
                        on:change=move |ev| replace.set(event_target_checked(&ev))
                    />
                    {move || t("lab.import_replaces")}
                </label>
                <button type="button" id="lab-clear" class="link-button" on:click=on_clear>
                    {move || t("lab.clear")}
                </button>
            </div>
            <fieldset class="lab-grid">
                <legend>{move || t("lab.grid_legend")}</legend>
                {number_box("lab-grid-x0", || t("lab.grid_x_from"), grid[0], || ())}
                {number_box("lab-grid-x1", || t("lab.grid_x_to"), grid[1], || ())}
                {number_box("lab-grid-y0", || t("lab.grid_y_from"), grid[2], || ())}
                {number_box("lab-grid-y1", || t("lab.grid_y_to"), grid[3], || ())}
                {number_box("lab-grid-z", || "z".to_owned(), grid[4], || ())}
                {number_box("lab-grid-nx", || t("lab.grid_points_x"), grid[5], || ())}
                {number_box("lab-grid-ny", || t("lab.grid_points_y"), grid[6], || ())}
                <button type="button" id="lab-plan-grid" class="link-button" on:click=on_grid>
                    {move || t("lab.plan_grid")}
                </button>
            </fieldset>
            <fieldset class="lab-typed">
                <legend>{move || t("lab.one_target")}</legend>
                {number_box("lab-add-x", || "x".to_owned(), typed[0], || ())}
                {number_box("lab-add-y", || "y".to_owned(), typed[1], || ())}
                {number_box("lab-add-z", || "z".to_owned(), typed[2], || ())}
                <button type="button" id="lab-add" class="link-button" on:click=on_add>
                    {move || t("lab.add_target")}
                </button>
            </fieldset>
        </div>
    }
}
