//! The accuracy lab panel: plan targets, run them one by one on the connected arm, type where
//! the tip went, and read the paper's tables and figures for this arm — the rules in
//! [`crate::lab`], the numbers and figures from ik-core's `lab` (what `reachlab stats` and
//! `reachlab plot` print and draw).
//!
//! Only the panel's heading and summary are in the page's first load: the body (the plan, the
//! rows, the summaries, the figures, and with them the CSV reader and plotters) is `#[lazy]`,
//! split off by `cargo xtask dist` into its own wasm chunk (`pkg/split_accuracy_lab_*.wasm`),
//! fetched the first time the lab is opened and kept from then on.
//!
//! The notebook is written to the browser's storage after every change ([`STORAGE_KEY`]), so a
//! reload or a crash loses nothing typed; stored text that no longer reads is kept aside
//! ([`DAMAGED_KEY`]) rather than overwritten.

mod calibrate;
mod figures;
mod plan;
mod rows;
mod summary;

use leptos::prelude::*;
use send_wrapper::SendWrapper;

use super::files::storage;
use crate::lab::{Notebook, Settings};

/// Where the browser keeps the lab's rows: the experiment file's text.
pub const STORAGE_KEY: &str = "reachlab.lab";
/// Where it keeps the summaries' thresholds: tolerance, vertical and moderate bounds (cm).
pub const SETTINGS_KEY: &str = "reachlab.lab.settings";
/// Where stored rows that would not read are kept, so that nothing is lost.
pub const DAMAGED_KEY: &str = "reachlab.lab.damaged";

/// The panel: a card with the lab behind a disclosure, its body loaded on the first opening.
#[component]
pub fn LabPanel() -> impl IntoView {
    let open = RwSignal::new(false);
    let opened = Memo::new(move |was: Option<&bool>| open.get() || was.copied().unwrap_or(false));
    let body = move || {
        opened.get().then(|| {
            // The lazy chunk's loader is not `Send`; the page has one thread.
            Suspend::new(SendWrapper::new(lab_body()))
        })
    };
    view! {
        <section class="card lab" id="lab" aria-labelledby="lab-title">
            <h2 id="lab-title">"Accuracy lab"</h2>
            <details
                id="lab-details"
                on:toggle=move |ev| {
                    use wasm_bindgen::JsCast;
                    if let Some(d) = ev
                        .target()
                        .and_then(|t| t.dyn_into::<web_sys::HtmlDetailsElement>().ok())
                    {
                        open.set(d.open());
                    }
                }
            >
                <summary>
                    "Measure this arm's accuracy: the paper's experiment, its tables and figures"
                </summary>
                <Suspense fallback=|| view! { <p class="link-note">"Loading the lab…"</p> }>
                    {body}
                </Suspense>
            </details>
        </section>
    }
}

/// A number box of the lab, its label and its text; `then` runs after each keystroke.
pub(super) fn number_box(
    id: &'static str,
    label: &'static str,
    text: RwSignal<String>,
    then: impl Fn() + 'static,
) -> impl IntoView {
    view! {
        <label class="lab-box">
            <span>{label}</span>
            <input
                id=id
                type="text"
                inputmode="decimal"
                autocomplete="off"
                prop:value=move || text.get()
                on:input=move |ev| {
                    text.set(event_target_value(&ev));
                    then();
                }
            />
        </label>
    }
}

/// A message for the person: whether it reports a fault, and its words.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Notice {
    /// A fault (shown as an alert) or a plain report.
    pub fault: bool,
    /// The words.
    pub text: String,
}

/// What the lab's parts share.
#[derive(Clone, Copy)]
pub(super) struct Lab {
    /// The experiment and its thresholds.
    pub notebook: RwSignal<Notebook>,
    /// The last thing to tell the person.
    pub notice: RwSignal<Option<Notice>>,
}

impl Lab {
    /// Says `text` (a fault or a report).
    pub fn say(self, fault: bool, text: impl Into<String>) {
        self.notice.set(Some(Notice {
            fault,
            text: text.into(),
        }));
    }
}

/// The notebook the browser kept, and what to say about it.
fn restored() -> (Notebook, Option<Notice>) {
    let Some(s) = storage() else {
        return (
            Notebook::default(),
            Some(Notice {
                fault: true,
                text: "This browser keeps no storage for the page: the rows last until it is closed. Export keeps them in a file.".into(),
            }),
        );
    };
    let settings = s
        .get_item(SETTINGS_KEY)
        .ok()
        .flatten()
        .and_then(|t| {
            let parts: Vec<&str> = t.split(' ').collect();
            match parts.as_slice() {
                [a, b, c] => Settings::parse(a, b, c).ok(),
                _ => None,
            }
        })
        .unwrap_or_default();
    let (mut notebook, notice) = match s.get_item(STORAGE_KEY).ok().flatten() {
        None => (Notebook::default(), None),
        Some(text) => match Notebook::restore(&text) {
            Ok((n, rejected)) if rejected.is_empty() => (n, None),
            Ok((n, rejected)) => {
                // Kept aside whole: the rows that read are in the notebook, the text as it was
                // is not lost.
                let _ = s.set_item(DAMAGED_KEY, &text);
                let reasons: Vec<String> = rejected.iter().map(ToString::to_string).collect();
                let notice = Notice {
                    fault: true,
                    text: format!(
                        "{} stored row(s) would not read and were left out ({}); the text as stored is kept under {DAMAGED_KEY} in this browser.",
                        rejected.len(),
                        reasons.join("; ")
                    ),
                };
                (n, Some(notice))
            }
            Err(e) => {
                let _ = s.set_item(DAMAGED_KEY, &text);
                let notice = Notice {
                    fault: true,
                    text: format!(
                        "The rows this browser kept would not read ({e}); the lab starts empty, and the text as stored is kept under {DAMAGED_KEY}."
                    ),
                };
                (Notebook::default(), Some(notice))
            }
        },
    };
    notebook.settings = settings;
    (notebook, notice)
}

/// Keeps `notebook` in the browser's storage; the words for a person when it could not.
fn keep(notebook: &Notebook) -> Result<(), String> {
    let refused = "This browser did not keep the rows (its storage is off or full): they last until the page is closed. Export keeps them in a file.";
    let s = storage().ok_or_else(|| refused.to_owned())?;
    let t = notebook.settings;
    s.set_item(STORAGE_KEY, &notebook.export())
        .and_then(|()| {
            s.set_item(
                SETTINGS_KEY,
                &format!(
                    "{} {} {}",
                    t.tolerance_cm, t.classes.vertical_max_cm, t.classes.moderate_max_cm
                ),
            )
        })
        .map_err(|_| refused.to_owned())
}

/// The lab's body, behind the page's split point: its first call fetches the chunk.
#[leptos::lazy(accuracy_lab)]
fn lab_body() -> AnyView {
    let (notebook, notice) = restored();
    let lab = Lab {
        notebook: RwSignal::new(notebook),
        notice: RwSignal::new(notice),
    };
    // Every change is kept at once (the first run is the notebook just read: nothing to keep).
    Effect::new(move |first: Option<()>| {
        lab.notebook.track();
        if first.is_some()
            && let Err(why) = lab.notebook.with_untracked(keep)
        {
            lab.say(true, why);
        }
    });
    let undo_label = move || {
        lab.notebook.with(|n| {
            n.undoable()
                .map_or_else(|| "Undo".to_owned(), |what| format!("Undo {what}"))
        })
    };
    let on_undo = move |_| {
        let mut undone = None;
        lab.notebook.update(|n| undone = n.undo());
        if let Some(what) = undone {
            lab.say(false, format!("Undid {what}."));
        }
    };
    view! {
        <div class="lab-body" id="lab-body">
            <plan::PlanBar lab=lab />
            <div class="lab-undo">
                <button
                    type="button"
                    id="lab-undo"
                    class="link-button"
                    disabled=move || lab.notebook.with(|n| n.undoable().is_none())
                    on:click=on_undo
                >
                    {undo_label}
                </button>
                <p
                    id="lab-notice"
                    class="lab-notice"
                    class:fault=move || lab.notice.with(|n| n.as_ref().is_some_and(|n| n.fault))
                    role="status"
                    aria-live="polite"
                >
                    {move || lab.notice.with(|n| n.as_ref().map(|n| n.text.clone()))}
                </p>
            </div>
            <rows::RowTable lab=lab />
            <summary::SummaryTable lab=lab />
            <figures::Figures lab=lab />
            <calibrate::Calibrate lab=lab />
        </div>
    }
    .into_any()
}
