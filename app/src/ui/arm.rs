//! The arm panel: base height, link lengths and joint limits, each a number box with a slider;
//! reset to the paper's arm; export and import of the CLI's arm file; the edited arm kept in the
//! browser's `localStorage`.
//!
//! What a value means and whether it is usable is [`crate::arm_edit`]'s business; this file only
//! wires the boxes to it and to the browser. Every valid change goes straight into the page's arm
//! signal, so the 3D view, the readouts and the workspace maps follow while a slider is dragged.

use ik_core::{Arm, Joint};
use leptos::prelude::*;
use wasm_bindgen::JsCast;
use web_sys::HtmlInputElement;

use crate::arm_edit::{
    self, ArmForm, EditError, FILE_NAME, Field, JOINTS, LENGTHS, Row, STORAGE_KEY, short,
};
use crate::i18n::{parse_number, t, t_with};

use super::context::SharedVisit;
use super::files::storage;

/// The arm the page opens with: the copy saved in this browser, or the paper's arm; and, when a
/// saved copy could not be used, the notice that says why.
#[must_use]
pub fn saved_arm() -> (Arm, Option<String>) {
    let saved = storage().and_then(|s| s.get_item(STORAGE_KEY).ok().flatten());
    let (arm, error) = arm_edit::restore(saved.as_deref());
    (arm, error.map(|e| arm_edit::restore_notice(&e)))
}

/// Keeps `arm` in this browser as the CLI's arm file.
fn save(arm: &Arm) -> Result<(), String> {
    let refused = || t("arm.save_refused");
    let s = storage().ok_or_else(refused)?;
    s.set_item(STORAGE_KEY, &arm_edit::to_file(arm))
        .map_err(|_| refused())
}

/// Hands the arm file `text` to the browser as a download named `name`.
pub(super) fn download(name: &str, text: &str) -> Result<(), String> {
    super::files::download(name, "application/json", text)
}

/// The id of the element that shows a row's reason (`None`: the form's as a whole).
fn error_id(row: Option<Row>) -> String {
    format!("{}-error", row.map_or("arm-form", row_key))
}

fn row_key(row: Row) -> &'static str {
    match row {
        Row::BaseHeight => Field::BaseHeight.id(),
        Row::L1 => Field::L1.id(),
        Row::L2 => Field::L2.id(),
        Row::L3 => Field::L3.id(),
        Row::Joint(Joint::Base) => "arm-base-limits",
        Row::Joint(Joint::Shoulder) => "arm-shoulder-limits",
        Row::Joint(Joint::Elbow) => "arm-elbow-limits",
        Row::Joint(Joint::WristPitch) => "arm-wrist-pitch-limits",
        Row::Joint(Joint::WristRoll) => "arm-wrist-roll-limits",
        Row::Joint(Joint::Gripper) => "arm-gripper-limits",
    }
}

/// What an `input` event on `field`'s box or slider does: the text goes into the form, and a
/// slider's also into the box (`rewrite`), written in the page's number style (`12,5` in
/// Indonesian; the slider's own value is always `12.5`). The box never rewrites itself: writing
/// back what is being typed ("-", "3,") would move the caret or eat the keystroke.
fn on_input(
    field: Field,
    enter: impl Fn(Field, String) + Copy + 'static,
    rewrite: Option<Trigger>,
) -> impl Fn(leptos::ev::Event) + Copy + 'static {
    move |ev| {
        let text = event_target_value(&ev);
        match rewrite {
            Some(box_text) => {
                enter(field, arm_edit::shown(parse_number(&text)));
                box_text.notify();
            }
            None => enter(field, text),
        }
    }
}

/// One editable number: its box and slider, both writing on every `input` event. The slider's
/// ends follow the arm the form started from (a limit's depend on its servo's calibration); the
/// box shows the form's text again whenever `rewrite` fires.
fn number_field(
    field: Field,
    form: RwSignal<ArmForm>,
    arm: ReadSignal<Arm>,
    problem: impl Fn() -> Option<EditError> + Copy + Send + Sync + 'static,
    rewrite: Trigger,
    enter: impl Fn(Field, String) + Copy + Send + Sync + 'static,
) -> impl IntoView {
    let id = field.id();
    let range = move || form.with(|f| field.slider(f.start()));
    view! {
        <div class="field has-slider">
            <label for=id>{move || field.label()}</label>
            <input
                id=id
                type="text"
                inputmode="decimal"
                step=field.step().to_string()
                prop:value=move || {
                    rewrite.track();
                    form.with_untracked(|f| f.text(field))
                }
                aria-invalid=move || {
                    if problem().is_some_and(|e| e.row == Some(field.row())) {
                        "true"
                    } else {
                        "false"
                    }
                }
                aria-describedby=error_id(Some(field.row()))
                on:input=on_input(field, enter, None)
            />
            <input
                id=format!("{id}-range")
                class="slider"
                type="range"
                step=field.step().to_string()
                min=move || short(range().0)
                max=move || short(range().1)
                aria-label=move || t_with("arm.slider", &[("label", &field.label())])
                prop:value=move || arm.with(|a| short(field.value(a)))
                on:input=on_input(field, enter, Some(rewrite))
            />
        </div>
    }
}

/// The reason shown under a row (`None`: under the whole form), empty while it is fine.
fn row_error(
    row: Option<Row>,
    problem: impl Fn() -> Option<EditError> + Copy + Send + Sync + 'static,
) -> impl IntoView {
    view! {
        <p class="arm-error" id=error_id(row) role="alert">
            {move || {
                problem()
                    .filter(|e| e.row == row)
                    .map(|e| e.to_string())
                    .unwrap_or_default()
            }}
        </p>
    }
}

/// The panel. It owns the edit; `arm` is the page's arm, written on every valid change.
#[component]
pub fn ArmPanel(
    /// The page's arm.
    arm: RwSignal<Arm>,
    /// Why the copy saved in this browser was not used, if it was not.
    notice: Option<String>,
) -> impl IntoView {
    let form = RwSignal::new(ArmForm::new(arm.get_untracked()));
    // Why the form is not a usable arm. Checked by each reader rather than memoised: checking is
    // cheap, and a memo of this type would cost the page more code than it saves time.
    let problem = move || form.with(|f| f.arm().err());
    // The message line: what was done, or what went wrong (`warn`). The notice about a corrupt
    // saved copy stays until the next change is saved.
    let (message, set_message) = signal(notice.clone());
    let (warn, set_warn) = signal(notice.is_some());
    let say = move |warning: bool, text: Option<String>| {
        set_warn.set(warning);
        set_message.set(text);
    };
    // One per box: fired when something other than typing in it changes its text.
    let rewrite: [Trigger; 12] = core::array::from_fn(|_| Trigger::new());
    let shown = arm.read_only();

    // The last valid edit is the page's arm; an invalid one leaves it as it was.
    let enter = move |field: Field, text: String| {
        form.update(|f| f.enter(field, &text));
        if let Ok(next) = form.with_untracked(ArmForm::arm)
            && next != arm.get_untracked()
        {
            arm.set(next);
        }
    };
    // Start again from `next`: reset and import.
    let replace = move |next: Arm, said: Option<String>| {
        form.set(ArmForm::new(next));
        for box_text in rewrite {
            box_text.notify();
        }
        arm.set(next);
        say(false, said);
    };

    // An arm set from elsewhere (the lab's "Use in the page") becomes the form's too.
    Effect::new(move |_| {
        let current = arm.get();
        if form.with_untracked(|f| f.arm().ok()) != Some(current) {
            form.set(ArmForm::new(current));
            for box_text in rewrite {
                box_text.notify();
            }
        }
    });

    // Every change after the first (the arm the page opened with) is saved, except while a share
    // link's situation is visited: then the student's own stays as saved, and Keep this (the
    // visit's end) saves the arm shown.
    let visiting = use_context::<SharedVisit>().map(|v| v.visiting);
    Effect::new(move |opened: Option<()>| {
        let current = arm.get();
        let visiting = visiting.is_some_and(|v| v.get());
        if opened.is_some() && !visiting {
            match save(&current) {
                Ok(()) => {
                    if notice.is_some() && message.with_untracked(|m| *m == notice) {
                        say(false, None);
                    }
                }
                Err(why) => say(true, Some(why)),
            }
        }
    });

    let on_reset = move |_| replace(Arm::paper(), None);
    let on_export = move |_| {
        let text = arm.with_untracked(arm_edit::to_file);
        match download(FILE_NAME, &text) {
            Ok(()) => say(false, Some(t_with("arm.exported", &[("name", &FILE_NAME)]))),
            Err(why) => say(true, Some(why)),
        }
    };
    let on_import = move |ev: leptos::ev::Event| {
        let Some(input) = ev
            .target()
            .and_then(|t| t.dyn_into::<HtmlInputElement>().ok())
        else {
            return;
        };
        let Some(file) = input.files().and_then(|list| list.get(0)) else {
            return;
        };
        // Cleared, so that choosing the same file again (after fixing it) reads it again.
        input.set_value("");
        let name = arm_edit::quoted_name(&file.name());
        wasm_bindgen_futures::spawn_local(async move {
            let read = match arm_edit::check_size(file.size()) {
                // Too large to read at all: refused before a byte of it is in memory.
                Err(e) => Err(e.to_string()),
                Ok(()) => match wasm_bindgen_futures::JsFuture::from(file.text())
                    .await
                    .ok()
                    .and_then(|t| t.as_string())
                {
                    Some(text) => arm_edit::from_file(&text).map_err(|e| e.to_string()),
                    None => Err(t("files.unreadable")),
                },
            };
            match read {
                Ok(next) => replace(next, Some(t_with("arm.imported", &[("name", &name)]))),
                Err(why) => say(
                    true,
                    Some(t_with(
                        "arm.import_failed",
                        &[("name", &name), ("why", &why)],
                    )),
                ),
            }
        });
    };

    let fields = {
        let field =
            move |f: Field| number_field(f, form, shown, problem, rewrite[f.index()], enter);
        let lengths = LENGTHS
            .iter()
            .map(|&f| {
                view! {
                    <div class="arm-row">
                        {field(f)}
                        {row_error(Some(f.row()), problem)}
                    </div>
                }
            })
            .collect::<Vec<_>>();
        let limits = JOINTS
            .iter()
            .map(|&joint| {
                let title = move || match joint {
                    Joint::Base => t("arm.limits_base"),
                    Joint::Shoulder => t("arm.limits_shoulder"),
                    Joint::Elbow => t("arm.limits_elbow"),
                    _ => t("arm.limits_wrist_pitch"),
                };
                view! {
                    <div class="arm-row arm-joint" role="group" aria-label=title>
                        {field(Field::Min(joint))}
                        {field(Field::Max(joint))}
                        {row_error(Some(Row::Joint(joint)), problem)}
                    </div>
                }
            })
            .collect::<Vec<_>>();
        view! {
            <fieldset class="arm-lengths">
                <legend>{move || t("arm.lengths")}</legend>
                {lengths}
            </fieldset>
            <fieldset class="arm-limits">
                <legend>{move || t("arm.joint_limits")}</legend>
                {limits}
            </fieldset>
        }
    };

    view! {
        <section class="card arm-panel" id="arm-panel" aria-labelledby="arm-title">
            <h2 id="arm-title">{move || t("arm.title")}</h2>
            <p class="explain">
                {move || t("arm.explain_start")}
                <code>{FILE_NAME}</code>
                {move || t("arm.explain_middle")}
                <code>"reachlab --arm arm.json"</code>
                {move || t("arm.explain_end")}
            </p>
            <div class="arm-fields">{fields}</div>
            <p class="explain" id="arm-sag" hidden=move || arm.with(|a| a.sag.is_none())>
                {move || arm.with(arm_edit::sag_summary)}
            </p>
            {row_error(None, problem)}
            <div class="arm-actions">
                <button type="button" id="arm-reset" on:click=on_reset>
                    {move || t("arm.reset")}
                </button>
                <button type="button" id="arm-export" on:click=on_export>
                    {move || t("arm.export")}
                </button>
                <label class="arm-import" for="arm-import">
                    {move || t("arm.import")}
                </label>
                <input id="arm-import" type="file" accept=".json,application/json" on:change=on_import />
            </div>
            <p
                id="arm-message"
                class="arm-message"
                role="status"
                data-tone=move || match (message.with(Option::is_some), warn.get()) {
                    (false, _) => "none",
                    (true, true) => "problem",
                    (true, false) => "done",
                }
            >
                {move || message.get().unwrap_or_default()}
            </p>
        </section>
    }
}
