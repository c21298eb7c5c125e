//! "On the arm": store the program being edited in the connected arm's flash (the virtual arm's
//! or a USB arm's), run what it stores, and see what it stores. The words are in
//! [`crate::programs::device`]; the link does the frames ([`crate::link::LinkCore`]).

use ik_core::proto::Flags;
use ik_core::proto::config::wire_to_pose;
use leptos::prelude::*;

use super::super::connection::{DeviceLink, DeviceProgram, ProgramRequest};
use super::super::context::Held;
use super::Programs;
use crate::i18n::t;
use crate::link::LinkPhase;
use crate::programs::device::{Asked, outcome_text, stored_program, stored_text};

/// The part of the Programs panel that talks to the arm's stored program.
#[component]
pub(super) fn OnTheArm(programs: Programs) -> impl IntoView {
    let (Some(DeviceLink(link)), Some(DeviceProgram(request))) =
        (use_context::<DeviceLink>(), use_context::<DeviceProgram>())
    else {
        return ().into_any();
    };
    let asked = RwSignal::new(None::<Asked>);
    let connected = move || link.with(|v| v.phase == LinkPhase::Connected);
    let running = move || link.with(|v| v.status.is_some_and(|s| s.flags.contains(Flags::PROGRAM)));
    let ask = move |what: Asked, r: ProgramRequest| {
        asked.set(Some(what));
        request.set(Some(r));
    };
    // Once connected, ask what the arm stores.
    Effect::new(move |was: Option<bool>| {
        let now = connected();
        if now && was != Some(true) {
            ask(Asked::Query, ProgramRequest::Query);
        }
        now
    });
    // While the arm runs its program, the 3D view shows where the arm says it is; it stays
    // there when the program ends, as the arm does.
    Effect::new(move || {
        if running()
            && let Some(s) = link.with(|v| v.status)
        {
            let at = Some(Held {
                pose: wire_to_pose(s.joints),
                playback: true,
            });
            // Only a new pose: a held pose's change reaches the link, whose next report would
            // run this again — with the same pose, it stops here.
            if programs.held.get_untracked() != at {
                programs.held.set(at);
            }
        }
    });
    let on_store = move |_| match programs.draft.with_untracked(stored_program) {
        Ok(p) => ask(Asked::Upload, ProgramRequest::Upload(Box::new(p))),
        Err(why) => programs.say(true, why),
    };
    let on_run = move |_| {
        programs.forget_plan();
        ask(Asked::Run, ProgramRequest::Run);
    };
    let has_program = move || link.with(|v| v.program.is_some_and(|p| p.waypoints > 0));
    let outcome = move || {
        let event = link.with(|v| v.program_event)?;
        Some(outcome_text(asked.get()?, event))
    };
    view! {
        <section class="program-onboard" id="program-onboard" aria-labelledby="program-onboard-title">
            <h3 id="program-onboard-title">{move || t("programs.onboard_title")}</h3>
            <p id="program-onboard-stored">
                {move || {
                    if connected() {
                        stored_text(link.with(|v| v.program))
                    } else {
                        t("programs.onboard_connect")
                    }
                }}
            </p>
            <div class="program-actions">
                <button
                    type="button"
                    id="program-store"
                    on:click=on_store
                    disabled=move || !connected() || link.with(|v| v.uploading) || running()
                >
                    {move || t("programs.onboard_store")}
                </button>
                <button
                    type="button"
                    id="program-run"
                    on:click=on_run
                    disabled=move || {
                        !connected() || !has_program() || running() || link.with(|v| v.run_waiting)
                    }
                >
                    {move || t("programs.onboard_run")}
                </button>
            </div>
            <p
                id="program-onboard-result"
                class="program-notice"
                class:fault=move || outcome().is_some_and(|(fault, _)| fault)
                role="status"
                aria-live="polite"
            >
                {move || {
                    if link.with(|v| v.uploading) {
                        Some(t("programs.onboard_storing"))
                    } else if link.with(|v| v.run_waiting) {
                        Some(t("programs.onboard_run_waiting"))
                    } else {
                        outcome().map(|(_, text)| text)
                    }
                }}
            </p>
        </section>
    }
    .into_any()
}
