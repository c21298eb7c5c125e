//! The summaries by reach class (the paper's Table IV, as `reachlab stats` prints it) with their
//! thresholds, editable, and why the paper's own Table IV does not follow from its Table I.

use ik_core::lab::summarize;
use ik_core::metrics::{ReachClass, Summary};
use leptos::prelude::*;

use super::{Lab, number_box};
use crate::lab::Settings;
use crate::state::fixed;

/// One summary as a table row: n, mean, sample std, max (cm, two places) and success rate (%, one
/// place) — the CLI's `stats` columns and rounding.
fn summary_row(name: &'static str, s: Summary) -> impl IntoView {
    let cm = |v: f64| fixed(v as f32, 2);
    view! {
        <tr data-class=name>
            <th scope="row">{name}</th>
            <td class="num">{s.n}</td>
            <td class="num">{cm(s.mean_cm)}</td>
            <td class="num">{cm(s.std_cm)}</td>
            <td class="num">{cm(s.max_cm)}</td>
            <td class="num">{format!("{:.1}%", s.success_rate * 100.0)}</td>
        </tr>
    }
}

/// The thresholds and the summary table.
#[component]
pub(super) fn SummaryTable(lab: Lab) -> impl IntoView {
    let initial = lab.notebook.with_untracked(|n| n.settings);
    let text = |v: f32| RwSignal::new(format!("{v}"));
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
        Err(e) => problem.set(Some(format!(
            "{e}. The summaries keep the last good thresholds."
        ))),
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
        let mut body = vec![summary_row("overall", summaries.overall).into_any()];
        body.extend(
            ReachClass::ALL
                .iter()
                .map(|c| summary_row(c.name(), *summaries.class(*c)).into_any()),
        );
        body
    };
    let unmeasured = move || {
        let (_, unmeasured) = summarized.get();
        (unmeasured > 0)
            .then(|| format!("{unmeasured} row(s) without a measured position are left out."))
    };
    view! {
        <div class="lab-summary">
            <fieldset class="lab-thresholds">
                <legend>"Thresholds (cm)"</legend>
                {number_box("lab-tolerance", "success: error at most", tolerance, apply)}
                {number_box("lab-vertical-max", "vertical: reach at most", vertical, apply)}
                {number_box("lab-moderate-max", "moderate: reach at most", moderate, apply)}
                <p id="lab-thresholds-error" class="field-error" role="alert" hidden=move || problem.with(Option::is_none)>
                    {move || problem.get()}
                </p>
            </fieldset>
            <table class="readout lab-summary-table" id="lab-summary">
                <caption>"Error by reach class (sample std, n − 1)"</caption>
                <thead>
                    <tr>
                        <th scope="col">"class"</th>
                        <th scope="col">"n"</th>
                        <th scope="col">"mean (cm)"</th>
                        <th scope="col">"std (cm)"</th>
                        <th scope="col">"max (cm)"</th>
                        <th scope="col">"success"</th>
                    </tr>
                </thead>
                <tbody>{table}</tbody>
            </table>
            <p class="link-note" id="lab-unmeasured">{unmeasured}</p>
            <p class="lab-explain">
                "Reach is the target's horizontal distance from the base axis, √(x² + y²). A target is vertical up to the first bound, moderate up to the second, extended beyond; a test succeeds when its error is at most the tolerance. The paper gives neither, so they are yours to set; the defaults (0.5 cm, 8 cm, 1 cm) split the paper's targets as it describes them. These are the numbers "
                <code>"reachlab stats"</code>
                " prints for the exported file."
            </p>
            <details class="lab-explain" id="lab-table-iv">
                <summary>"Why this differs from the paper's Table IV"</summary>
                <p>
                    "The paper's Table IV reports an overall mean error of 3.04 cm, a maximum of 5.39 cm and 100 % success. Those numbers cannot come from its own Table I: the errors of Table I's ten rows (its Table II) average 6.23 cm with a maximum of 9.49 cm, and no row has an error of 5.39 or 3.61 cm. The paper also never says where its reach classes begin and end, nor what counts as a success. Load the paper's data above to see its Table II and the summary that follows from it."
                </p>
            </details>
        </div>
    }
}
