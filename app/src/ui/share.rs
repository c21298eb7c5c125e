//! The share bar: Copy link puts what the page shows into a link (`crate::share`'s format) — on
//! the clipboard, and in a read-only box for a browser that does not let the page copy —;
//! opening such a link shows its situation for that visit, with a notice and Keep this.
//!
//! A visit writes nothing of the student's own: while [`SharedVisit::visiting`] holds, the arm
//! panel, the Lessons panel and this bar (the target, the pitch policy and the map, kept under
//! [`SITUATION_KEY`]) leave the browser's storage alone; Keep this clears it, each saves what the
//! page shows, and the hash goes from the address so that a reload shows what is now the
//! student's own. Back to mine reloads the page without the hash.
//!
//! The link is read when the page opens and again on every `hashchange` (a link pasted into the
//! address bar of the open page), before anything is decoded refused when it is longer than
//! [`MAX_HASH_BYTES`] (its length read from the browser's string, so a megabyte of hash is
//! never copied into the page's memory).
//!
//! Only the bar, the check that the hash is a share link's and the student's own kept record are
//! in the page's first load. Reading a link and its notice (`visit_body`) and making one
//! (`link_for`) are `#[lazy]`, wasm chunks of their own (`pkg/split_share_visit_*.wasm`,
//! `pkg/split_share_link_*.wasm`) fetched for the first link opened or made: in the first load
//! they cost 23 KB gzipped, more than its budget had left. So a link's situation comes a moment
//! after the page opens (the chunk's fetch), over the student's own.

use ik_core::workspace::MapMode;
use leptos::prelude::*;
use send_wrapper::SendWrapper;
use wasm_bindgen::{JsCast, JsValue};

use super::context::{
    PageArm, PageCamera, PageLesson, PageMap, PageRequest, PlaceTarget, ReplaceArm, SharedVisit,
};
use super::files::storage;
use crate::i18n::{t, t_with};
use crate::share::{self, LinkError, MAX_HASH_BYTES, Orbit, Shared};
use crate::state::PitchMode;

/// Where the page keeps the student's own target, pitch policy and map (`share::kept_text`: the
/// link's fields of those names; the arm and the lessons' progress have records of their own).
pub const SITUATION_KEY: &str = "reachlab.situation";

/// A share link's hash as read: its text, or only its length when that is over
/// [`MAX_HASH_BYTES`].
type Hash = Result<String, usize>;

/// The hash of the page's address when it is a share link's (`#s=…`), read only when it is at
/// most [`MAX_HASH_BYTES`] long.
fn read_hash() -> Option<Hash> {
    let location = window().location();
    let hash = js_sys::Reflect::get(&location, &JsValue::from_str("hash")).ok()?;
    let hash: js_sys::JsString = hash.dyn_into().ok()?;
    let units = hash.length() as usize;
    // Whether it is a share link at all: its first characters alone.
    let head = String::from(hash.slice(0, 3));
    share::payload(&head)?;
    if units > MAX_HASH_BYTES {
        return Some(Err(units));
    }
    Some(Ok(String::from(hash)))
}

/// The address without its hash (nor its query: a `?lesson=` link is a teacher's lesson, which
/// a share link does not carry).
fn page_address() -> String {
    let location = window().location();
    let origin = location.origin().unwrap_or_default();
    let path = location.pathname().unwrap_or_default();
    format!("{origin}{path}")
}

/// Takes the hash out of the address without reloading (or firing `hashchange`).
fn drop_hash() {
    let location = window().location();
    let rest = format!(
        "{}{}",
        location.pathname().unwrap_or_default(),
        location.search().unwrap_or_default()
    );
    if let Ok(history) = window().history() {
        let _ = history.replace_state_with_url(&JsValue::NULL, "", Some(&rest));
    }
}

/// Puts `shared`'s target (each box's text exactly the number, so that it reads back the same),
/// pitch policy and map on the page.
fn show_target(place: PlaceTarget, map: RwSignal<MapMode>, shared: &Shared) {
    for (write, value) in place.xyz.iter().zip(shared.target_cm) {
        write.set(value.to_string());
    }
    match shared.pitch_deg {
        Some(deg) => {
            place.pitch.set(deg.to_string());
            place.mode.set(PitchMode::Fixed);
        }
        None => place.mode.set(PitchMode::Auto),
    }
    map.set(shared.map);
}

/// Keeps `shared`'s target, pitch and map as the student's own.
fn keep(shared: &Shared) -> Result<(), String> {
    storage()
        .and_then(|s| s.set_item(SITUATION_KEY, &share::kept_text(shared)).ok())
        .ok_or_else(|| t("share.storage_refused"))
}

/// The bar: Copy link, the link, and the notice of a visit or of a kept record that would not
/// read. Built before the panels, so that they open on the student's own kept target.
#[component]
pub fn ShareBar() -> impl IntoView {
    let PageArm(arm) = expect_context();
    let PageRequest(request) = expect_context();
    let PageMap(map) = expect_context();
    let place: PlaceTarget = expect_context();
    let camera: PageCamera = expect_context();
    let lesson: PageLesson = expect_context();
    let visit: SharedVisit = expect_context();

    // What the notice is about ("none", "visiting", "refused", "kept", "damaged", "unsaved"),
    // for the page's tests and its looks; the visit's chunk writes it too.
    let state = RwSignal::new("none");
    // The page's own problem: a kept record that does not read, or storage that refuses.
    let own_problem = RwSignal::new(None::<String>);
    if let Some(text) = storage().and_then(|s| s.get_item(SITUATION_KEY).ok().flatten()) {
        match share::read_kept(&text) {
            Ok(own) => show_target(place, map, &own),
            Err(why) => {
                own_problem.set(Some(t_with("share.own_damaged", &[("why", &why)])));
                state.set("damaged");
            }
        }
    }
    // The student's own target, pitch and map, kept on every change — not the first run (what
    // the page opened with), and not during a visit; Keep this (the visit's end) saves the
    // visit's.
    Effect::new(move |first: Option<()>| {
        let r = request.get();
        let m = map.get();
        let visiting = visit.visiting.get();
        if first.is_some() && !visiting {
            let own = Shared {
                target_cm: [r.x, r.y, r.z],
                pitch_deg: (r.mode == PitchMode::Fixed).then_some(r.pitch_deg),
                map: m,
                ..Shared::default()
            };
            if let Err(why) = keep(&own) {
                own_problem.set(Some(why));
                state.set("unsaved");
            }
        }
    });

    // The link in the address: as the page opens, and each time it changes (a link pasted into
    // the open page's address bar). Another hash (an anchor) changes nothing.
    let hash = RwSignal::new(read_hash());
    let listener = window_event_listener(leptos::ev::hashchange, move |_| {
        if let Some(h) = read_hash() {
            hash.set(Some(h));
        }
    });
    on_cleanup(move || listener.remove());
    let visit_view = move || {
        hash.get()
            .map(|h| Suspend::new(SendWrapper::new(visit_body(h, state))))
    };

    let link = RwSignal::new(None::<String>);
    let said = RwSignal::new(None::<String>);
    let on_copy = move |_| {
        let r = request.get_untracked();
        let shown = lesson
            .open
            .get_untracked()
            .then(|| lesson.shown.get_untracked())
            .flatten();
        // Whether the lesson open is a teacher's own, which the link leaves out.
        let (lesson_at, teachers) = match shown {
            Some(l) if l.shipped => (
                Some(share::LessonAt {
                    id: l.id,
                    step: l.step + 1,
                }),
                false,
            ),
            Some(_) => (None, true),
            None => (None, false),
        };
        let shared = Shared {
            arm: arm.get_untracked(),
            target_cm: [r.x, r.y, r.z],
            pitch_deg: (r.mode == PitchMode::Fixed).then_some(r.pitch_deg),
            map: map.get_untracked(),
            view: camera
                .camera()
                .map_or_else(Orbit::opening, |c| Orbit::of(&c)),
            lesson: lesson_at,
        };
        said.set(Some(t("share.making")));
        wasm_bindgen_futures::spawn_local(async move {
            let url = format!("{}{}", page_address(), link_for(shared).await);
            link.set(Some(url.clone()));
            let first = if copy(&url).await {
                t("share.copied")
            } else {
                t("share.copy_refused")
            };
            said.set(Some(if teachers {
                format!("{first} {}", t("share.teachers_lesson_left_out"))
            } else {
                first
            }));
        });
    };

    view! {
        <div class="share-bar" id="share-bar">
            <button type="button" id="share-copy" class="view-button" on:click=on_copy>
                {move || t("share.copy")}
            </button>
            <span id="share-said" class="share-said" role="status">
                {move || said.get()}
            </span>
            <label class="share-link" hidden=move || link.with(Option::is_none)>
                <span class="visually-hidden">{move || t("share.link_label")}</span>
                <input
                    id="share-link"
                    type="text"
                    readonly=true
                    prop:value=move || link.get().unwrap_or_default()
                    on:focus=move |ev| {
                        if let Some(input) = ev
                            .target()
                            .and_then(|t| t.dyn_into::<web_sys::HtmlInputElement>().ok())
                        {
                            input.select();
                        }
                    }
                />
            </label>
        </div>
        <div
            class="share-notice"
            id="share-notice"
            role="status"
            aria-live="polite"
            data-state=move || state.get()
            hidden=move || state.get() == "none"
        >
            <p class="lab-notice fault" hidden=move || own_problem.with(Option::is_none)>
                {move || own_problem.get()}
            </p>
            <Suspense fallback=|| ()>{visit_view}</Suspense>
        </div>
    }
}

/// The link for `shared`, behind a split point.
#[leptos::lazy(share_link)]
fn link_for(shared: Shared) -> String {
    share::encode(&shared)
}

/// Opens the link `hash` (read as [`read_hash`] does): its situation shown for the visit, or why
/// not; the notice, with Keep this and Back to mine. Behind a split point.
#[leptos::lazy(share_visit)]
fn visit_body(hash: Hash, state: RwSignal<&'static str>) -> AnyView {
    let opened = match hash {
        Ok(h) => share::decode(&h),
        Err(units) => Some(Err(LinkError::TooLong { bytes: units })),
    };
    let opened = match opened {
        None => return ().into_any(),
        Some(Err(e)) => {
            state.set("refused");
            let text = move || t_with("share.refused", &[("error", &e)]);
            return view! { <p class="lab-notice fault">{text}</p> }.into_any();
        }
        Some(Ok(opened)) => opened,
    };
    let ReplaceArm(replace_arm) = expect_context();
    let PageMap(map) = expect_context();
    let place: PlaceTarget = expect_context();
    let camera: PageCamera = expect_context();
    let visit: SharedVisit = expect_context();
    // The visit first: nothing the next lines change is saved.
    visit.visiting.set(true);
    visit
        .problems
        .set(opened.problems.iter().map(ToString::to_string).collect());
    let shared = opened.shared;
    replace_arm.set(shared.arm);
    show_target(place, map, &shared);
    camera.show(shared.view.camera());
    visit.lesson.set(shared.lesson);
    state.set("visiting");

    let kept = RwSignal::new(false);
    let on_keep = move |_| {
        visit.visiting.set(false);
        visit.problems.set(Vec::new());
        drop_hash();
        kept.set(true);
        state.set("kept");
    };
    let on_mine = move |_| {
        drop_hash();
        let _ = window().location().reload();
    };
    let text = move || {
        if kept.get() {
            t("share.kept")
        } else {
            t("share.opened")
        }
    };
    let problems = move || {
        visit.problems.with(|p| {
            p.iter()
                .map(|text| view! { <li>{text.clone()}</li> })
                .collect::<Vec<_>>()
        })
    };
    view! {
        <p class="lab-notice">{text}</p>
        <ul id="share-problems" class="share-problems" hidden=move || visit.problems.with(Vec::is_empty)>
            {problems}
        </ul>
        <p class="share-actions" hidden=move || kept.get()>
            <button type="button" id="share-keep" class="view-button" on:click=on_keep>
                {move || t("share.keep")}
            </button>
            <button type="button" id="share-mine" class="view-button" on:click=on_mine>
                {move || t("share.mine")}
            </button>
        </p>
    }
    .into_any()
}

/// Puts `text` on the clipboard; whether the browser did (it may have no clipboard for the page,
/// outside a secure context, or refuse).
async fn copy(text: &str) -> bool {
    let navigator = window().navigator();
    let has = js_sys::Reflect::get(&navigator, &JsValue::from_str("clipboard"))
        .is_ok_and(|c| !c.is_undefined() && !c.is_null());
    if !has {
        return false;
    }
    let promise = navigator.clipboard().write_text(text);
    wasm_bindgen_futures::JsFuture::from(promise).await.is_ok()
}
