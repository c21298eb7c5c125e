//! "Set up the arm": the wizard for a USB arm, inside the Connection panel.
//!
//! A first power-up checklist, then per joint: nudge it, and set its zero pulse, direction,
//! pulse per degree, limits and home while watching the arm. It starts from the configuration
//! the device reports (get-config); each accepted change is applied to the running arm at once
//! (the link keeps the device at the wizard's working copy: [`crate::link::LinkCore::set_config`])
//! and reaches its flash only on "Write to the arm", which is then read back. "Undo" puts back
//! what the arm had when the set-up began. "Save as arm file" writes the working copy as the
//! same arm file the arm panel and the CLI read. The plain rules are in [`crate::setup`].
//!
//! Only the wizard's summary and its "Connect a USB arm" note are in the page's first load: the
//! body (checklist, joint fields, write, undo, save, and the rules they run) is `#[lazy]`, split
//! off by `cargo xtask dist` into its own wasm chunk (`pkg/split_setup_wizard_*.wasm`), which the
//! page fetches the first time the wizard is opened, and keeps from then on.

use ik_core::Joint;
use ik_core::proto::{Chip, DeviceConfig, Flags, WireJoints};
use leptos::prelude::*;
use send_wrapper::SendWrapper;

use crate::arm_edit;
use crate::i18n::{number, t, t_with};
use crate::link::{LinkPhase, LinkView, Stored};
use crate::setup::{self, Field, NUDGE_STEPS_DEG};
use crate::ui::DASH;
use crate::ui::arm::download;

/// The checklist, with its pictures (in `assets/`); the words are [`check_text`]'s.
const CHECKLIST: [(&str, &str); 3] = [
    ("setup-check-supply", "assets/setup-supply.svg"),
    ("setup-check-ground", "assets/setup-ground.svg"),
    ("setup-check-park", "assets/setup-park.svg"),
];

/// The words of the checklist's item `i`, in the page's language.
fn check_text(i: usize) -> String {
    match i {
        0 => t("setup.check_supply"),
        1 => t("setup.check_ground"),
        _ => t("setup.check_park"),
    }
}

/// The file name "Save as arm file" downloads.
const FILE_NAME: &str = "arm-from-device.json";

/// Whether `view` is a session with a USB arm (the wizard is for those only).
fn usb_arm(view: RwSignal<LinkView>) -> bool {
    view.with(|v| {
        v.phase == LinkPhase::Connected && v.hello.is_some_and(|h| h.chip != Chip::Virtual)
    })
}

/// The wizard. `config` and `pose` are what the link keeps the device at and streams while a
/// set-up runs (`None` otherwise); `store` asks the link to write the configuration in force.
/// The body is loaded on the first opening (see the module docs).
#[component]
pub fn SetupPanel(
    view: RwSignal<LinkView>,
    config: RwSignal<Option<DeviceConfig>>,
    pose: RwSignal<Option<WireJoints>>,
    store: Callback<()>,
) -> impl IntoView {
    let usb = move || usb_arm(view);
    let open = RwSignal::new(false);
    // Once opened, the body stays: closing and opening again keeps the checklist as it was.
    let opened = Memo::new(move |was: Option<&bool>| open.get() || was.copied().unwrap_or(false));
    let body = move || {
        opened.get().then(|| {
            let parts = Parts {
                view,
                config,
                pose,
                store,
                open,
            };
            // The lazy chunk's loader is not `Send`; the page has one thread.
            Suspend::new(SendWrapper::new(wizard(parts)))
        })
    };

    view! {
        <details
            id="setup"
            class="setup"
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
            <summary>{move || t("setup.title")}</summary>
            <p id="setup-needs-usb" class="link-note" hidden=usb>
                {move || t("setup.needs_usb")}
            </p>
            <Suspense fallback=|| ()>{body}</Suspense>
        </details>
    }
}

/// What the wizard's body works on: [`SetupPanel`]'s props and whether it is open.
struct Parts {
    view: RwSignal<LinkView>,
    config: RwSignal<Option<DeviceConfig>>,
    pose: RwSignal<Option<WireJoints>>,
    store: Callback<()>,
    open: RwSignal<bool>,
}

/// The wizard's body, behind the page's split point: its first call fetches the chunk.
#[leptos::lazy(setup_wizard)]
fn wizard(parts: Parts) -> AnyView {
    let Parts {
        view,
        config,
        pose,
        store,
        open,
    } = parts;
    let usb = move || usb_arm(view);
    let checked = RwSignal::new([false; 3]);
    let ready = move || checked.get().iter().all(|c| *c);
    // What the arm had when the set-up began.
    let original = RwSignal::new(None::<DeviceConfig>);
    let (joint, set_joint) = signal(Joint::Base);
    let (error, set_error) = signal(None::<String>);
    let (note, set_note) = signal(None::<String>);
    let writing = RwSignal::new(false);

    // Begins once the device has reported its configuration; ends with the session.
    Effect::new(move |_| {
        let active = open.get() && usb();
        let reported = view.with(|v| v.config);
        if active {
            if original.get_untracked().is_none()
                && let Some(c) = reported
            {
                original.set(Some(c));
                config.set(Some(c));
                // Hold the arm where it is; nudges move it from there.
                pose.set(view.with_untracked(|v| v.status.map(|s| s.joints)));
                set_error.set(None);
                set_note.set(None);
            }
        } else if original.get_untracked().is_some() {
            original.set(None);
            config.set(None);
            pose.set(None);
            writing.set(false);
        }
    });
    // The outcome of "Write to the arm", read back.
    Effect::new(move |_| {
        let stored = view.with(|v| v.stored);
        if !writing.get_untracked() {
            return;
        }
        let Some(stored) = stored else {
            return;
        };
        writing.set(false);
        set_note.set(Some(match stored {
            Stored::Written(c) if Some(c) == config.get_untracked() => t("setup.written"),
            Stored::Written(_) => t("setup.written_other"),
            Stored::Refused(reason) => t_with("setup.store_refused", &[("reason", &reason)]),
            Stored::Unanswered => t("setup.store_unanswered"),
        }));
    });

    let working = move || config.get();
    let joint_config = move || working().map(|c| c.joints[joint.get().index()]);
    let apply = move |field: Field, text: String| {
        let Some(c) = config.get_untracked() else {
            return;
        };
        match setup::edit(&c, joint.get_untracked(), field, &text) {
            Ok(next) => {
                config.set(Some(next));
                set_error.set(None);
                set_note.set(None);
            }
            Err(e) => set_error.set(Some(t_with("setup.not_applied", &[("error", &e)]))),
        }
    };
    let nudge = move |step: f32| {
        let (Some(c), Some(p)) = (config.get_untracked(), pose.get_untracked()) else {
            return;
        };
        pose.set(Some(setup::nudge(p, &c, joint.get_untracked(), step)));
    };
    let write = move |_| {
        set_note.set(Some(t("setup.writing")));
        writing.set(true);
        store.run(());
    };
    let undo = move |_| {
        if let Some(c) = original.get_untracked() {
            config.set(Some(c));
            set_error.set(None);
            set_note.set(Some(t("setup.undone")));
        }
    };
    let export = move |_| {
        if let Some(c) = config.get_untracked() {
            let text = arm_edit::to_file(&c.to_arm());
            set_note.set(Some(match download(FILE_NAME, &text) {
                Ok(()) => t_with("setup.saved", &[("file", &FILE_NAME)]),
                Err(e) => e,
            }));
        }
    };
    let changes = move || match (original.get(), working()) {
        (Some(a), Some(b)) => setup::changes(&a, &b),
        _ => Vec::new(),
    };
    let unstored =
        move || view.with(|v| v.status.is_some_and(|s| s.flags.contains(Flags::UNSTORED)));
    let device_angle = move || {
        view.with(|v| v.status).map_or_else(
            || DASH.to_owned(),
            |s| {
                let i = joint.get().index();
                let angle = number(f32::from(s.joints[i]) / 100.0, 2);
                let pulse = s.pulses_us[i];
                t_with("setup.angle", &[("angle", &angle), ("pulse", &pulse)])
            },
        )
    };
    let field_row = move |field: Field| {
        let value = move || joint_config().map(|j| field.text(&j)).unwrap_or_default();
        let control = if field == Field::Reversed {
            view! {
                <input
                    id=field.id()
                    type="checkbox"
                    prop:checked=move || joint_config().is_some_and(|j| j.reversed)
                    on:change=move |ev| {
                        let text = if event_target_checked(&ev) { "reversed" } else { "normal" };
                        apply(field, text.to_owned());
                    }
                />
            }
            .into_any()
        } else {
            view! {
                <input
                    id=field.id()
                    type="text"
                    inputmode="decimal"
                    size="8"
                    prop:value=value
                    on:change=move |ev| apply(field, event_target_value(&ev))
                />
            }
            .into_any()
        };
        view! {
            <label class="setup-field">
                <span>{move || field.label()}</span>
                {control}
                <span class="unit-inline">
                    {move || {
                        if field == Field::Reversed {
                            t("setup.reversed_hint")
                        } else {
                            field.unit().to_owned()
                        }
                    }}
                </span>
            </label>
        }
    };

    view! {
            <div hidden=move || !usb()>
                <fieldset class="setup-checklist">
                    <legend>{move || t("setup.checklist")}</legend>
                    {CHECKLIST
                        .iter()
                        .enumerate()
                        .map(|(i, (id, picture))| {
                            view! {
                                <label class="setup-check">
                                    <input
                                        id=*id
                                        type="checkbox"
                                        prop:checked=move || checked.get()[i]
                                        on:change=move |ev| {
                                            let on = event_target_checked(&ev);
                                            checked.update(|c| c[i] = on);
                                        }
                                    />
                                    <img src=*picture alt="" width="96" height="64" />
                                    <span>{move || check_text(i)}</span>
                                </label>
                            }
                        })
                        .collect_view()}
                </fieldset>
                <div id="setup-joints" hidden=move || !ready()>
                    <div class="row">
                        <label for="setup-joint">{move || t("setup.joint")}</label>
                        <select
                            id="setup-joint"
                            on:change=move |ev| {
                                if let Ok(i) = event_target_value(&ev).parse::<usize>()
                                    && let Some(j) = Joint::ALL.get(i)
                                {
                                    set_joint.set(*j);
                                    set_error.set(None);
                                }
                            }
                        >
                            {Joint::ALL
                                .iter()
                                .map(|j| {
                                    let j = *j;
                                    view! {
                                        <option value=j.index().to_string()>
                                            {move || setup::joint_name(j)}
                                        </option>
                                    }
                                })
                                .collect_view()}
                        </select>
                        <span>{move || t("setup.now")}</span>
                        <span id="setup-angle">{device_angle}</span>
                    </div>
                    <div class="row" role="group" aria-label=move || t("setup.nudge_group")>
                        <span>{move || t("setup.nudge")}</span>
                        {NUDGE_STEPS_DEG
                            .iter()
                            .map(|&step| {
                                let id = format!("setup-nudge-{}{}", if step < 0.0 { "m" } else { "p" }, step.abs());
                                view! {
                                    <button id=id type="button" on:click=move |_| nudge(step)>
                                        {format!("{step:+}°")}
                                    </button>
                                }
                            })
                            .collect_view()}
                    </div>
                    <p class="link-note">
                        {move || t("setup.live_note")}
                    </p>
                    <div class="setup-fields">{Field::ALL.into_iter().map(field_row).collect_view()}</div>
                    <p id="setup-error" class="link-message" role="alert">
                        {move || error.get().unwrap_or_default()}
                    </p>
                    <h4>{move || t("setup.changes")}</h4>
                    <ul id="setup-changes">
                        {move || {
                            let lines = changes();
                            if lines.is_empty() {
                                view! { <li class="none">{t("setup.no_changes")}</li> }.into_any()
                            } else {
                                lines
                                    .into_iter()
                                    .map(|l| view! { <li>{l}</li> })
                                    .collect_view()
                                    .into_any()
                            }
                        }}
                    </ul>
                    <p id="setup-unstored" class="link-note" hidden=move || !unstored()>
                        {move || t("setup.unstored")}
                    </p>
                    <div class="row">
                        <button id="setup-write" type="button" on:click=write>
                            {move || t("setup.write")}
                        </button>
                        <button id="setup-undo" type="button" on:click=undo>
                            {move || t("setup.undo")}
                        </button>
                        <button id="setup-export" type="button" on:click=export>
                            {move || t("setup.export")}
                        </button>
                    </div>
                    <p id="setup-note" class="link-message" role="status">
                        {move || note.get().unwrap_or_default()}
                    </p>
                </div>
            </div>
    }
    .into_any()
}
