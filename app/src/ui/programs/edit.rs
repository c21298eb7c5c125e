//! The program's source and its waypoints: open an example, a saved program or a file; name,
//! save and download; record, edit, reorder and delete waypoints.

use ik_core::program::MoveKind;
use leptos::prelude::*;

use super::super::context::PageRequest;
use super::super::files::{self, chosen, text_of};
use super::{Programs, SHELF_KEY, keep};
use crate::programs::{Draft, EXAMPLES, MAX_FILE_BYTES, at_pose, at_target, file_name, goal_text};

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
                programs.say(false, format!("Opened the example \"{}\".", d.name()));
                programs.replace(d);
            }
            Err(why) => programs.say(true, format!("The example would not read: {why}")),
        }
    };
    let open_saved = move |_| {
        let name = saved.get_untracked();
        match programs.shelf.with_untracked(|s| s.get(&name).cloned()) {
            Some(d) => {
                programs.say(false, format!("Opened \"{name}\" from this browser."));
                programs.replace(d);
            }
            None => programs.say(true, "Choose a saved program first."),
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
                    programs.say(false, format!("Forgot \"{name}\" in this browser."));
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
                    programs.say(false, format!("Opened {name}: \"{}\".", d.name()));
                    programs.replace(d);
                }
                // Nothing already here is touched.
                Err(why) => programs.say(
                    true,
                    format!("{name} was not opened: {why}. The program shown is unchanged."),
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
                programs.say(
                    false,
                    format!("Saved \"{}\" in this browser.", draft.name()),
                );
            }
            Err(why) => programs.say(true, why),
        }
    };
    let download = move |_| {
        let draft = programs.draft.get_untracked();
        let name = file_name(draft.name());
        match files::download(&name, "application/json", &draft.to_json()) {
            Ok(()) => programs.say(false, format!("Downloading {name}.")),
            Err(why) => programs.say(true, why),
        }
    };
    view! {
        <div class="program-source">
            <label class="program-field">
                <span>"Program"</span>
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
                    programs.say(false, "A new, empty program: record waypoints into it.");
                }
            >
                "New"
            </button>
            <button type="button" id="program-save" on:click=save>"Save"</button>
            <button type="button" id="program-download" on:click=download>"Download"</button>
            <label class="program-field">
                <span>"Example"</span>
                <select id="program-example" on:change=move |ev| example.set(event_target_value(&ev))>
                    {EXAMPLES
                        .iter()
                        .map(|(n, _)| view! { <option value=*n>{*n}</option> })
                        .collect_view()}
                </select>
            </label>
            <button type="button" id="program-open-example" on:click=open_example>
                "Open example"
            </button>
            <label class="program-field">
                <span>"Saved here"</span>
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
            <button type="button" id="program-open-saved" on:click=open_saved>"Open"</button>
            <button type="button" id="program-forget-saved" on:click=forget_saved>"Forget"</button>
            <label class="program-field">
                <span>"Open a file"</span>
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
            programs.say(
                true,
                "The target boxes hold no target to record; type X, Y and Z.",
            );
            return;
        }
        let w = at_target(&r, &programs.current());
        if programs.edit(|d| d.record(w).map(|_| ())) {
            programs.say(false, "Recorded the target as a waypoint.");
        }
    };
    let record_pose = move |_| {
        let w = at_pose(&programs.current());
        if programs.edit(|d| d.record(w).map(|_| ())) {
            programs.say(
                false,
                "Recorded the arm's pose (all six joints) as a waypoint.",
            );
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
        view! {
            <tr id=format!("program-wp-{i}") class:bad=bad class:current=current>
                <td>{i + 1}</td>
                <td>
                    <input
                        id=format!("program-wp-name-{i}")
                        type="text"
                        autocomplete="off"
                        aria-label=format!("Waypoint {} name", i + 1)
                        prop:value=w.name.clone()
                        on:change=move |ev| {
                            let text = event_target_value(&ev);
                            programs.edit(|d| d.rename_waypoint(i, &text));
                        }
                    />
                </td>
                <td class="program-goal">{goal_text(&w)}</td>
                <td>
                    <select
                        id=format!("program-wp-move-{i}")
                        aria-label=format!("Waypoint {} move", i + 1)
                        on:change=move |ev| {
                            let k = if event_target_value(&ev) == "line" {
                                MoveKind::Line
                            } else {
                                MoveKind::Joint
                            };
                            programs.edit(|d| d.set_move(i, k));
                        }
                    >
                        <option value="joint" selected=kind == MoveKind::Joint>"joint"</option>
                        <option value="line" selected=kind == MoveKind::Line>"line"</option>
                    </select>
                </td>
                <td>
                    <input
                        id=format!("program-wp-dwell-{i}")
                        class="program-dwell"
                        type="text"
                        inputmode="decimal"
                        autocomplete="off"
                        aria-label=format!("Waypoint {} dwell (s)", i + 1)
                        prop:value=w.dwell_s.to_string()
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
                        aria-label=format!("Move waypoint {} up", i + 1)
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
                        aria-label=format!("Move waypoint {} down", i + 1)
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
                        aria-label=format!("Delete waypoint {}", i + 1)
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
                "Record the target"
            </button>
            <button type="button" id="program-record-pose" on:click=record_pose>
                "Record the pose"
            </button>
        </div>
        <table class="program-waypoints" id="program-waypoints">
            <caption>
                "Waypoints "
                <span class="unit-inline">"(cm, °; dwell in s)"</span>
            </caption>
            <thead>
                <tr>
                    <th scope="col">"#"</th>
                    <th scope="col">"Name"</th>
                    <th scope="col">"Where"</th>
                    <th scope="col">"Move"</th>
                    <th scope="col">"Dwell"</th>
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
            "No waypoints yet: move the arm (the target boxes, a click on the table, or the jog) and record."
        </p>
    }
}
