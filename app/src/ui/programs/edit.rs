//! The program's source and its waypoints: open an example, a saved program or a file; name,
//! save and download; record, edit, reorder and delete waypoints.

use ik_core::program::MoveKind;
use leptos::prelude::*;

use super::super::context::PageRequest;
use super::super::files::{self, chosen, text_of};
use super::{Programs, SHELF_KEY, keep};
use crate::i18n::{t, t_with};
use crate::programs::{
    Draft, EXAMPLES, MAX_FILE_BYTES, at_pose, at_target, file_name, goal_text, plain_number,
};

/// Where programs come from and go: the name, New, the examples, the saved ones, a file; Save
/// and Download.
#[component]
pub(super) fn SourceBar(programs: Programs) -> impl IntoView {
    let example = RwSignal::new(EXAMPLES[0].0.to_owned());
    let saved = RwSignal::new(String::new());
    let name_text = RwSignal::new(programs.draft.get_untracked().name().to_owned());
    // The box follows the draft when another program comes in.
    Effect::new(move |_| {
        let name = programs.draft.with(|d| d.name().to_owned());
        if name_text.get_untracked().trim() != name {
            name_text.set(name);
        }
    });
    let open_example = move |_| {
        let name = example.get_untracked();
        let Some((_, text)) = EXAMPLES.iter().find(|(n, _)| *n == name) else {
            return;
        };
        match Draft::read(text) {
            Ok(d) => {
                programs.say(
                    false,
                    t_with("programs.opened_example", &[("name", &d.name())]),
                );
                programs.replace(d);
            }
            Err(why) => programs.say(
                true,
                t_with("programs.example_does_not_read", &[("why", &why)]),
            ),
        }
    };
    let open_saved = move |_| {
        let name = saved.get_untracked();
        match programs.shelf.with_untracked(|s| s.get(&name).cloned()) {
            Some(d) => {
                programs.say(false, t_with("programs.opened_saved", &[("name", &name)]));
                programs.replace(d);
            }
            None => programs.say(true, t("programs.choose_saved")),
        }
    };
    let forget_saved = move |_| {
        let name = saved.get_untracked();
        let mut shelf = programs.shelf.get_untracked();
        if shelf.remove(&name) {
            match keep(SHELF_KEY, &shelf.to_text()) {
                Ok(()) => {
                    programs.shelf.set(shelf);
                    saved.set(String::new());
                    programs.say(false, t_with("programs.forgot_saved", &[("name", &name)]));
                }
                Err(why) => programs.say(true, why),
            }
        }
    };
    let on_file = move |ev: leptos::ev::Event| {
        let Some(file) = chosen(&ev) else {
            return;
        };
        let name = file.name();
        leptos::task::spawn_local(async move {
            let read = text_of(&file, MAX_FILE_BYTES)
                .await
                .and_then(|text| Draft::read(&text));
            match read {
                Ok(d) => {
                    programs.say(
                        false,
                        t_with(
                            "programs.opened_file",
                            &[("file", &name), ("name", &d.name())],
                        ),
                    );
                    programs.replace(d);
                }
                // Nothing already here is touched.
                Err(why) => programs.say(
                    true,
                    t_with(
                        "programs.file_not_opened",
                        &[("file", &name), ("why", &why)],
                    ),
                ),
            }
        });
    };
    let save = move |_| {
        let draft = programs.draft.get_untracked();
        let mut shelf = programs.shelf.get_untracked();
        shelf.put(&draft);
        match keep(SHELF_KEY, &shelf.to_text()) {
            Ok(()) => {
                programs.shelf.set(shelf);
                saved.set(draft.name().to_owned());
                programs.say(false, t_with("programs.saved", &[("name", &draft.name())]));
            }
            Err(why) => programs.say(true, why),
        }
    };
    let download = move |_| {
        let draft = programs.draft.get_untracked();
        let name = file_name(draft.name());
        match files::download(&name, "application/json", &draft.to_json()) {
            Ok(()) => programs.say(false, t_with("programs.downloading", &[("file", &name)])),
            Err(why) => programs.say(true, why),
        }
    };
    view! {
        <div class="program-source">
            <label class="program-field">
                <span>{move || t("programs.name_label")}</span>
                <input
                    id="program-name"
                    type="text"
                    autocomplete="off"
                    prop:value=move || name_text.get()
                    on:input=move |ev| name_text.set(event_target_value(&ev))
                    on:change=move |ev| {
                        let text = event_target_value(&ev);
                        programs.edit(|d| d.rename(&text));
                    }
                />
            </label>
            <button
                type="button"
                id="program-new"
                on:click=move |_| {
                    programs.replace(Draft::default());
                    programs.say(false, t("programs.new_empty"));
                }
            >
                {move || t("programs.new")}
            </button>
            <button type="button" id="program-save" on:click=save>
                {move || t("programs.save")}
            </button>
            <button type="button" id="program-download" on:click=download>
                {move || t("programs.download")}
            </button>
            <label class="program-field">
                <span>{move || t("programs.example_label")}</span>
                <select id="program-example" on:change=move |ev| example.set(event_target_value(&ev))>
                    {EXAMPLES
                        .iter()
                        .map(|(n, _)| view! { <option value=*n>{*n}</option> })
                        .collect_view()}
                </select>
            </label>
            <button type="button" id="program-open-example" on:click=open_example>
                {move || t("programs.open_example")}
            </button>
            <label class="program-field">
                <span>{move || t("programs.saved_here")}</span>
                <select
                    id="program-saved"
                    prop:value=move || saved.get()
                    on:change=move |ev| saved.set(event_target_value(&ev))
                >
                    <option value="">"—"</option>
                    {move || {
                        programs
                            .shelf
                            .with(|s| s.names())
                            .into_iter()
                            .map(|n| view! { <option value=n.clone()>{n.clone()}</option> })
                            .collect_view()
                    }}
                </select>
            </label>
            <button type="button" id="program-open-saved" on:click=open_saved>
                {move || t("programs.open_saved")}
            </button>
            <button type="button" id="program-forget-saved" on:click=forget_saved>
                {move || t("programs.forget_saved")}
            </button>
            <label class="program-field">
                <span>{move || t("programs.open_file")}</span>
                <input id="program-file" type="file" accept=".json,application/json" on:change=on_file />
            </label>
        </div>
    }
}

/// The waypoints: record from the page, and one row each to edit.
#[component]
pub(super) fn Waypoints(programs: Programs) -> impl IntoView {
    let PageRequest(request) = expect_context();
    let record_target = move |_| {
        let r = request.get_untracked();
        if ![r.x, r.y, r.z].iter().all(|v| v.is_finite()) {
            programs.say(true, t("programs.no_target_to_record"));
            return;
        }
        let w = at_target(&r, &programs.current());
        if programs.edit(|d| d.record(w).map(|_| ())) {
            programs.say(false, t("programs.recorded_target"));
        }
    };
    let record_pose = move |_| {
        let w = at_pose(&programs.current());
        if programs.edit(|d| d.record(w).map(|_| ())) {
            programs.say(false, t("programs.recorded_pose"));
        }
    };
    let row = move |i: usize| {
        let w = programs.draft.with_untracked(|d| d.waypoints()[i].clone());
        let n = programs.draft.with_untracked(|d| d.waypoints().len());
        let bad = move || {
            programs
                .refusal
                .with(|r| r.as_ref().is_some_and(|r| r.waypoint == Some(i)))
        };
        let current = move || programs.play.with(|p| p.state.is_some() && p.waypoint == i);
        let kind = w.kind;
        let dwell = w.dwell_s;
        let n_shown = i + 1;
        let goal = w.clone();
        view! {
            <tr id=format!("program-wp-{i}") class:bad=bad class:current=current>
                <td>{i + 1}</td>
                <td>
                    <input
                        id=format!("program-wp-name-{i}")
                        type="text"
                        autocomplete="off"
                        aria-label=move || t_with("programs.wp_name_label", &[("n", &n_shown)])
                        prop:value=w.name.clone()
                        on:change=move |ev| {
                            let text = event_target_value(&ev);
                            programs.edit(|d| d.rename_waypoint(i, &text));
                        }
                    />
                </td>
                <td class="program-goal">{move || goal_text(&goal)}</td>
                <td>
                    <select
                        id=format!("program-wp-move-{i}")
                        aria-label=move || t_with("programs.wp_move_label", &[("n", &n_shown)])
                        on:change=move |ev| {
                            let k = if event_target_value(&ev) == "line" {
                                MoveKind::Line
                            } else {
                                MoveKind::Joint
                            };
                            programs.edit(|d| d.set_move(i, k));
                        }
                    >
                        <option value="joint" selected=kind == MoveKind::Joint>
                            {move || t("programs.move_joint")}
                        </option>
                        <option value="line" selected=kind == MoveKind::Line>
                            {move || t("programs.move_line")}
                        </option>
                    </select>
                </td>
                <td>
                    <input
                        id=format!("program-wp-dwell-{i}")
                        class="program-dwell"
                        type="text"
                        inputmode="decimal"
                        autocomplete="off"
                        aria-label=move || t_with("programs.wp_dwell_label", &[("n", &n_shown)])
                        prop:value=move || plain_number(dwell)
                        on:change=move |ev| {
                            let text = event_target_value(&ev);
                            if !programs.edit(|d| d.set_dwell(i, &text)) {
                                // The box goes back to the dwell kept.
                                programs.draft.update(|_| {});
                            }
                        }
                    />
                </td>
                <td class="program-row-actions">
                    <button
                        type="button"
                        id=format!("program-wp-up-{i}")
                        aria-label=move || t_with("programs.wp_up_label", &[("n", &n_shown)])
                        disabled=i == 0
                        on:click=move |_| {
                            programs.edit(|d| d.shift(i, true));
                        }
                    >
                        "↑"
                    </button>
                    <button
                        type="button"
                        id=format!("program-wp-down-{i}")
                        aria-label=move || t_with("programs.wp_down_label", &[("n", &n_shown)])
                        disabled=i + 1 == n
                        on:click=move |_| {
                            programs.edit(|d| d.shift(i, false));
                        }
                    >
                        "↓"
                    </button>
                    <button
                        type="button"
                        id=format!("program-wp-delete-{i}")
                        aria-label=move || t_with("programs.wp_delete_label", &[("n", &n_shown)])
                        on:click=move |_| {
                            programs.edit(|d| d.delete(i).map(|_| ()));
                        }
                    >
                        "✕"
                    </button>
                </td>
            </tr>
        }
    };
    view! {
        <div class="program-record">
            <button type="button" id="program-record-target" on:click=record_target>
                {move || t("programs.record_target")}
            </button>
            <button type="button" id="program-record-pose" on:click=record_pose>
                {move || t("programs.record_pose")}
            </button>
        </div>
        <table class="program-waypoints" id="program-waypoints">
            <caption>
                {move || t("programs.waypoints_caption")}
                " "
                <span class="unit-inline">{move || t("programs.waypoints_units")}</span>
            </caption>
            <thead>
                <tr>
                    <th scope="col">"#"</th>
                    <th scope="col">{move || t("programs.col_name")}</th>
                    <th scope="col">{move || t("programs.col_where")}</th>
                    <th scope="col">{move || t("programs.col_move")}</th>
                    <th scope="col">{move || t("programs.col_dwell")}</th>
                    <th scope="col">""</th>
                </tr>
            </thead>
            <tbody>
                {move || {
                    let n = programs.draft.with(|d| d.waypoints().len());
                    (0..n).map(row).collect_view()
                }}
            </tbody>
        </table>
        <p class="program-empty" hidden=move || programs.draft.with(|d| !d.waypoints().is_empty())>
            {move || t("programs.no_waypoints_yet")}
        </p>
    }
}
