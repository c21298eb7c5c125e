//! The summaries by reach class (the paper's Table IV, as `reachlab stats` prints it) with their
//! thresholds, editable, and why the paper's own Table IV does not follow from its Table I.

use ik_core::lab::summarize;
use ik_core::metrics::{ReachClass, Summary};
use leptos::prelude::*;

use super::rows::class_label;
use super::{Lab, box_text, decimal, number_box};
use crate::i18n::{number, t, t_with};
use crate::lab::Settings;

/// One summary as a table row: n, mean, sample std, max (cm, two places) and success rate (%, one
/// place) — the CLI's `stats` columns and rounding.
fn summary_row(name: &'static str, label: String, s: Summary) -> impl IntoView {
    let cm = |v: f64| number(v as f32, 2);
    view! {
        <tr data-class=name>
            <th scope="row">{label}</th>
            <td class="num">{s.n}</td>
            <td class="num">{cm(s.mean_cm)}</td>
            <td class="num">{cm(s.std_cm)}</td>
            <td class="num">{cm(s.max_cm)}</td>
            <td class="num">{decimal(format!("{:.1}%", s.success_rate * 100.0))}</td>
        </tr>
    }
}

/// The thresholds and the summary table.
#[component]
pub(super) fn SummaryTable(lab: Lab) -> impl IntoView {
    let initial = lab.notebook.with_untracked(|n| n.settings);
    let text = |v: f32| RwSignal::new(box_text(v));
    let tolerance = text(initial.tolerance_cm);
    let vertical = text(initial.classes.vertical_max_cm);
    let moderate = text(initial.classes.moderate_max_cm);
    let problem = RwSignal::new(None::<String>);
    let apply = move || match Settings::parse(
        &tolerance.get_untracked(),
        &vertical.get_untracked(),
        &moderate.get_untracked(),
    ) {
        Ok(s) => {
            problem.set(None);
            if lab.notebook.with_untracked(|n| n.settings != s) {
                lab.notebook.update(|n| n.settings = s);
            }
        }
        Err(e) => problem.set(Some(t_with("lab.thresholds_kept", &[("why", &e)]))),
    };
    // Summarised once per change of the rows or the thresholds; the table and the note read it.
    let summarized = Memo::new(move |_| {
        lab.notebook.with(|n| {
            let s = n.settings;
            let (rows, summaries) = summarize(n.experiment(), &s.classes, s.tolerance_cm);
            (summaries, n.rows().len() - rows.len())
        })
    });
    let table = move || {
        let (summaries, _) = summarized.get();
        let mut body =
            vec![summary_row("overall", t("lab.class_overall"), summaries.overall).into_any()];
        body.extend(
            ReachClass::ALL
                .iter()
                .map(|c| summary_row(c.name(), class_label(*c), *summaries.class(*c)).into_any()),
        );
        body
    };
    let unmeasured = move || {
        let (_, unmeasured) = summarized.get();
        (unmeasured > 0).then(|| t_with("lab.unmeasured_left_out", &[("n", &unmeasured)]))
    };
    view! {
        <div class="lab-summary">
            <fieldset class="lab-thresholds">
                <legend>{move || t("lab.thresholds")}</legend>
                {number_box("lab-tolerance", || t("lab.threshold_success"), tolerance, apply)}
                {number_box("lab-vertical-max", || t("lab.threshold_vertical"), vertical, apply)}
                {number_box("lab-moderate-max", || t("lab.threshold_moderate"), moderate, apply)}
                <p id="lab-thresholds-error" class="field-error" role="alert" hidden=move || problem.with(Option::is_none)>
                    {move || problem.get()}
                </p>
            </fieldset>
            <table class="readout lab-summary-table" id="lab-summary">
                <caption>{move || t("lab.summary_caption")}</caption>
                <thead>
                    <tr>
                        <th scope="col">{move || t("lab.col_summary_class")}</th>
                        <th scope="col">{move || t("lab.col_n")}</th>
                        <th scope="col">{move || t("lab.col_mean")}</th>
                        <th scope="col">{move || t("lab.col_std")}</th>
                        <th scope="col">{move || t("lab.col_max")}</th>
                        <th scope="col">{move || t("lab.col_success")}</th>
                    </tr>
                </thead>
                <tbody>{table}</tbody>
            </table>
            <p class="link-note" id="lab-unmeasured">{unmeasured}</p>
            <p class="lab-explain">
                {move || t("lab.explain_before")}
                " "
                <code>"reachlab stats"</code>
                " "
                {move || t("lab.explain_after")}
            </p>
            <details class="lab-explain" id="lab-table-iv">
                <summary>{move || t("lab.table_iv_title")}</summary>
                <p>
                    {move || t("lab.table_iv_text")}
                </p>
            </details>
        </div>
    }
}
