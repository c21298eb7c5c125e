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
use crate::i18n::{t, t_with, with_active};
use crate::lab::{Notebook, Settings, change_words};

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
            <h2 id="lab-title">{move || t("lab.title")}</h2>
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
                <summary>{move || t("lab.summary")}</summary>
                <Suspense fallback=|| view! { <p class="link-note">{move || t("lab.loading")}</p> }>
                    {body}
                </Suspense>
            </details>
        </section>
    }
}

/// A value for a number box of the lab, as the person would type it: the shortest text that reads
/// back as `value`, with the locale's decimal separator (`12,5` in Indonesian).
pub(super) fn box_text(value: f32) -> String {
    decimal(format!("{value}"))
}

/// A number written with a point (`format!`'s) in the page's number style (tracked): for the
/// `f64` figures the lab shows with Rust's own rounding (the calibration's, the success rate).
pub(super) fn decimal(plain: String) -> String {
    with_active(|a| {
        if a.numbers.decimal == '.' {
            plain
        } else {
            plain.replace('.', a.numbers.decimal.encode_utf8(&mut [0; 4]))
        }
    })
}

/// A number box of the lab, its label (in the page's language) and its text; `then` runs after
/// each keystroke.
pub(super) fn number_box(
    id: &'static str,
    label: fn() -> String,
    text: RwSignal<String>,
    then: impl Fn() + 'static,
) -> impl IntoView {
    view! {
        <label class="lab-box">
            <span>{move || label()}</span>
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
                text: t("lab.no_storage"),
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
                    text: t_with(
                        "lab.stored_rows_left_out",
                        &[
                            ("n", &rejected.len()),
                            ("reasons", &reasons.join("; ")),
                            ("key", &DAMAGED_KEY),
                        ],
                    ),
                };
                (n, Some(notice))
            }
            Err(e) => {
                let _ = s.set_item(DAMAGED_KEY, &text);
                let notice = Notice {
                    fault: true,
                    text: t_with(
                        "lab.stored_rows_unreadable",
                        &[("why", &e), ("key", &DAMAGED_KEY)],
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
    let refused = || t("lab.not_kept");
    let s = storage().ok_or_else(refused)?;
    let th = notebook.settings;
    s.set_item(STORAGE_KEY, &notebook.export())
        .and_then(|()| {
            s.set_item(
                SETTINGS_KEY,
                &format!(
                    "{} {} {}",
                    th.tolerance_cm, th.classes.vertical_max_cm, th.classes.moderate_max_cm
                ),
            )
        })
        .map_err(|_| refused())
}

/// The lab's body, behind the page's split point: its first call fetches the chunk.
#[leptos::lazy(accuracy_lab)]
fn lab_body() -> AnyView {
    // Untracked: the words of a notice follow the language they were said in, and a change of
    // language must not rebuild the body (and so read the stored rows again).
    let (notebook, notice) = untrack(restored);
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
            n.undoable().map_or_else(
                || t("lab.undo"),
                |what| t_with("lab.undo_what", &[("what", &change_words(what))]),
            )
        })
    };
    let on_undo = move |_| {
        let mut undone = None;
        lab.notebook.update(|n| undone = n.undo());
        if let Some(what) = undone {
            lab.say(false, t_with("lab.undid", &[("what", &change_words(what))]));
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
