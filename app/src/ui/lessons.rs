//! The Lessons panel: guided steps over the page itself. Each step explains, sets a task, and
//! sets the page up where the task starts (a target, a pitch, joint ranges, a map); "Check"
//! asks the lesson (ik-core's [`ik_core::lesson`]) about what the page shows now, and after a
//! wrong try shows the hint and what the check saw. Progress per lesson is kept in the
//! browser ([`PROGRESS_KEY`]); a teacher's lesson comes from a file (Import), a URL typed in, or
//! the page's address (`?lesson=URL`), and a malformed one is refused with its line and column
//! while the lesson shown stays.
//!
//! Only the heading and the summary are in the page's first load: the body (the lessons' reader
//! and checks, and the shipped lessons' text) is `#[lazy]`, its own wasm chunk
//! (`pkg/split_lessons_*.wasm`), fetched the first time the panel is opened.

use ik_core::lesson::{CheckResult, Lesson, PitchSetting};
use leptos::prelude::*;
use send_wrapper::SendWrapper;
use wasm_bindgen::JsCast;

use super::context::{
    LessonShown, PageArm, PageLesson, PageMap, PageReadout, PageRequest, PlaceTarget, ReplaceArm,
    SharedVisit,
};
use super::files::{chosen, fetch_text, storage, text_of};
use crate::i18n::{self, t, t_with};
use crate::lessons::{self, Progress};
use crate::share;

/// Where a student's progress is kept.
pub const PROGRESS_KEY: &str = "reachlab.lessons";
/// Where the last teacher's lesson (its file's text) is kept, so it survives a reload.
pub const TEACHER_KEY: &str = "reachlab.lessons.teacher";
/// Where kept progress that no longer reads is put aside, never overwritten.
pub const DAMAGED_KEY: &str = "reachlab.lessons.damaged";

/// The largest lesson file taken (bytes).
const MAX_LESSON_BYTES: f64 = 256.0 * 1024.0;

/// The panel: a card with the lessons behind a disclosure.
#[component]
pub fn LessonsPanel() -> impl IntoView {
    // A link to a lesson (`?lesson=URL`, or a share link's lesson) opens the panel at once, and
    // so does a share link pasted later.
    let visit = use_context::<SharedVisit>();
    let asked = move || visit.is_some_and(|v| v.lesson.with(Option::is_some));
    let linked = lesson_parameter().is_some() || asked();
    let open = use_context::<PageLesson>().map_or_else(|| RwSignal::new(false), |l| l.open);
    open.set(linked);
    Effect::new(move |_| {
        if asked() {
            open.set(true);
        }
    });
    let opened = Memo::new(move |was: Option<&bool>| open.get() || was.copied().unwrap_or(false));
    let body = move || {
        opened
            .get()
            .then(|| Suspend::new(SendWrapper::new(lessons_body())))
    };
    view! {
        <section class="card lessons" id="lessons" aria-labelledby="lessons-title">
            <h2 id="lessons-title">{move || t("lessons.title")}</h2>
            <details
                id="lessons-details"
                prop:open=move || open.get()
                on:toggle=move |ev| {
                    if let Some(d) = ev
                        .target()
                        .and_then(|t| t.dyn_into::<web_sys::HtmlDetailsElement>().ok())
                    {
                        open.set(d.open());
                    }
                }
            >
                <summary>{move || t("lessons.summary")}</summary>
                <Suspense fallback=|| view! { <p class="link-note">{move || t("lessons.loading")}</p> }>
                    {body}
                </Suspense>
            </details>
        </section>
    }
}

/// The progress the browser kept, and what to say about it (in the language the page has now:
/// read untracked, so a change of language does not run the panel's body again).
fn restored() -> (Progress, Option<String>) {
    let Some(text) = storage().and_then(|s| s.get_item(PROGRESS_KEY).ok().flatten()) else {
        return (Progress::default(), None);
    };
    match untrack(|| Progress::restore(&text)) {
        Ok(p) => (p, None),
        Err(why) => {
            if let Some(s) = storage() {
                let _ = s.set_item(DAMAGED_KEY, &text);
            }
            let said = untrack(|| {
                t_with(
                    "lessons.progress_afresh",
                    &[("why", &why), ("key", &DAMAGED_KEY)],
                )
            });
            (Progress::default(), Some(said))
        }
    }
}

fn keep(progress: &Progress) -> Result<(), String> {
    storage()
        .and_then(|s| s.set_item(PROGRESS_KEY, &progress.to_text()).ok())
        .ok_or_else(|| untrack(|| t("lessons.progress_not_kept")))
}

/// The `lesson` parameter of the page's address, if any.
fn lesson_parameter() -> Option<String> {
    let search = window().location().search().ok()?;
    web_sys::UrlSearchParams::new_with_str(&search)
        .ok()?
        .get("lesson")
}

/// The panel's body, behind the page's split point.
#[leptos::lazy(lessons)]
fn lessons_body() -> AnyView {
    let PageArm(arm) = expect_context();
    let ReplaceArm(replace_arm) = expect_context();
    let PageRequest(request) = expect_context();
    let PageReadout(readout) = expect_context();
    let PageMap(map) = expect_context();
    let place: PlaceTarget = expect_context();

    let mut all = lessons::shipped();
    let shipped_count = all.len();
    let mut said = None;
    if let Some(text) = storage().and_then(|s| s.get_item(TEACHER_KEY).ok().flatten()) {
        let from = untrack(|| t("lessons.kept_teachers_lesson"));
        match untrack(|| lessons::read_teachers(&text, &from)) {
            Ok(l) => all.push(l),
            Err(e) => said = Some((true, e)),
        }
    }
    let (progress, restore_note) = restored();
    if let Some(n) = restore_note {
        said = Some((true, n));
    }
    let lessons = RwSignal::new(all);
    let current = RwSignal::new(
        progress
            .current
            .as_ref()
            .and_then(|id| lessons.with_untracked(|l| l.iter().position(|x| &x.id == id)))
            .unwrap_or(0),
    );
    let progress = RwSignal::new(progress);
    let notice = RwSignal::new(said);
    let outcome = RwSignal::new(None::<CheckResult>);
    let tries = RwSignal::new(0u32);
    let answer = RwSignal::new(None::<String>);

    let lesson = move || lessons.with(|l| l.get(current.get()).cloned());
    let id = move || lesson().map(|l| l.id).unwrap_or_default();
    let step = move || {
        let id = id();
        progress.with(|p| p.of(&id).step)
    };
    let steps = move || lesson().map_or(0, |l| l.steps.len());

    // Every change of progress is kept (not the first run: what was just read), except while a
    // share link's situation is visited: its lesson step is the link's, not the student's, until
    // Keep this (which ends the visit, and this saves then).
    let visit = use_context::<SharedVisit>();
    Effect::new(move |first: Option<()>| {
        progress.track();
        let visiting = visit.is_some_and(|v| v.visiting.get());
        if first.is_some()
            && !visiting
            && let Err(why) = progress.with_untracked(keep)
        {
            notice.set(Some((true, why)));
        }
    });

    // The arm as it was before a lesson's step changed its joint ranges, and which lesson did:
    // moving to another lesson puts it back, so one lesson's narrowed elbow does not follow the
    // student into the next.
    let arm_before = StoredValue::new(None::<(String, ik_core::Arm)>);
    let restore_arm = move |next_id: &str| {
        if let Some((by, before)) = arm_before.get_value()
            && by != next_id
        {
            arm_before.set_value(None);
            replace_arm.set(before);
            notice.set(Some((false, untrack(|| t("lessons.ranges_back")))));
        }
    };

    // Puts the page where step `i` of the lesson shown starts.
    let set_up = move |i: usize| {
        let Some(l) = lessons.with_untracked(|l| l.get(current.get_untracked()).cloned()) else {
            return;
        };
        let Some(s) = l.steps.get(i) else {
            return;
        };
        if let Some(m) = s.setup.map {
            map.set(m);
        }
        // A lesson that works on the joint ranges (its setup sets some) gets the arm back as it
        // found it when the student moves on.
        if arm_before.with_value(Option::is_none)
            && l.steps.iter().any(|s| !s.setup.limits_deg.is_empty())
        {
            arm_before.set_value(Some((l.id.clone(), arm.get_untracked())));
        }
        if !s.setup.limits_deg.is_empty() {
            let now = arm.get_untracked();
            let next = s.setup.arm(&now);
            if next.validate().is_ok() && next != now {
                replace_arm.set(next);
            }
        }
        let pitch = s.setup.pitch.map(|p| match p {
            PitchSetting::Auto => None,
            PitchSetting::Fixed(deg) => Some(deg),
        });
        place.place(s.setup.target_cm, pitch);
    };
    let go_to = move |i: usize| {
        let (id, n) = (id(), steps());
        progress.update(|p| p.go_to(&id, i, n));
        outcome.set(None);
        tries.set(0);
        answer.set(None);
        set_up(i.min(n.saturating_sub(1)));
    };
    // A share link's lesson: shown at its step as the link has the page (its step's setup is not
    // run again — the link carries the arm, target and map as the teacher left them).
    if let Some(visit) = visit {
        Effect::new(move |_| {
            let Some(at) = visit.lesson.get() else {
                return;
            };
            visit.lesson.set(None);
            let list: Vec<(String, usize)> = lessons.with_untracked(|l| {
                l.iter()
                    .take(shipped_count)
                    .map(|x| (x.id.clone(), x.steps.len()))
                    .collect()
            });
            let found = share::find_lesson(list.iter().map(|(id, n)| (id.as_str(), *n)), &at);
            match found {
                Ok(found) => {
                    current.set(found.index);
                    if let Some((id, n)) = list.get(found.index) {
                        progress.update(|p| p.go_to(id, found.step, *n));
                    }
                    outcome.set(None);
                    tries.set(0);
                    answer.set(None);
                    if let Some(problem) = found.problem {
                        visit.problems.update(|p| p.push(problem.to_string()));
                    }
                }
                Err(problem) => visit.problems.update(|p| p.push(problem.to_string())),
            }
        });
    }
    // The lesson shown, for a share link.
    if let Some(PageLesson { shown, .. }) = use_context::<PageLesson>() {
        Effect::new(move |_| {
            let at = lesson().map(|l| LessonShown {
                id: l.id,
                step: step(),
                shipped: current.get() < shipped_count,
            });
            shown.set(at);
        });
    }
    let on_check = move |_| {
        let Some(l) = lesson() else {
            return;
        };
        let i = step();
        let near = readout.with_untracked(|r| r.pose.map(|p| p.joints()));
        let a = arm.get_untracked();
        let target = request.with_untracked(|r| r.target());
        let mut s = lessons::situation(
            &a,
            target,
            &near.unwrap_or(a.home.joints),
            map.get_untracked(),
        );
        if let Some(chosen) = answer.get_untracked() {
            s = s.with_answer(&chosen);
        }
        let result = l.check(i, &s);
        if result.passed {
            progress.update(|p| p.pass(&l.id, i));
        } else {
            tries.update(|t| *t += 1);
        }
        outcome.set(Some(result));
    };
    let on_select = move |ev: leptos::ev::Event| {
        if let Ok(i) = event_target_value(&ev).parse::<usize>() {
            current.set(i);
            let id = id();
            restore_arm(&id);
            let at = progress.with_untracked(|p| p.of(&id).step);
            go_to(at);
        }
    };
    let adopt = move |lesson: Lesson, text: String, from: String| {
        if let Some(s) = storage() {
            let _ = s.set_item(TEACHER_KEY, &text);
        }
        let title = untrack(|| lesson.title.get(i18n::language().code()).to_owned());
        lessons.update(|l| {
            l.truncate(shipped_count);
            l.push(lesson);
        });
        current.set(shipped_count);
        let said = untrack(|| t_with("lessons.opened", &[("title", &title), ("from", &from)]));
        notice.set(Some((false, said)));
        let id = id();
        restore_arm(&id);
        let at = progress.with_untracked(|p| p.of(&id).step);
        go_to(at);
    };
    let take =
        move |text: String, from: String| match untrack(|| lessons::read_teachers(&text, &from)) {
            Ok(l) => adopt(l, text, from),
            Err(e) => notice.set(Some((true, e))),
        };
    let on_import = move |ev: leptos::ev::Event| {
        let Some(file) = chosen(&ev) else {
            return;
        };
        let name = file.name();
        wasm_bindgen_futures::spawn_local(async move {
            match text_of(&file, MAX_LESSON_BYTES).await {
                Ok(text) => take(text, name),
                Err(why) => notice.set(Some((
                    true,
                    untrack(|| {
                        t_with("lessons.file_unreadable", &[("name", &name), ("why", &why)])
                    }),
                ))),
            }
        });
    };
    let url = RwSignal::new(String::new());
    let open_url = move |u: String| {
        if u.trim().is_empty() {
            return;
        }
        notice.set(Some((
            false,
            untrack(|| t_with("lessons.fetching", &[("url", &u)])),
        )));
        wasm_bindgen_futures::spawn_local(async move {
            match fetch_text(u.trim()).await {
                Ok(text) => take(text, u),
                Err(why) => notice.set(Some((
                    true,
                    untrack(|| t_with("lessons.url_unreadable", &[("why", &why)])),
                ))),
            }
        });
    };
    if let Some(u) = lesson_parameter() {
        url.set(u.clone());
        open_url(u);
    }
    let on_reset = move |_| {
        let id = id();
        progress.update(|p| p.reset(&id));
        go_to(0);
    };

    // The lessons by title, in the page's language (tracked: a change of language redraws them).
    let options = move || {
        let code = i18n::language().code();
        let mark = t("lessons.teachers_mark");
        lessons.with(|l| {
            l.iter()
                .enumerate()
                .map(|(i, x)| {
                    let done = progress.with(|p| p.passed(&x.id, x.steps.len()));
                    let mark = if i >= shipped_count {
                        mark.as_str()
                    } else {
                        ""
                    };
                    view! {
                        <option value=i.to_string() selected=move || current.get() == i>
                            {format!("{}{mark} — {done}/{}", x.title.get(code), x.steps.len())}
                        </option>
                    }
                })
                .collect::<Vec<_>>()
        })
    };
    let step_buttons = move || {
        let n = steps();
        let id = id();
        (0..n)
            .map(|i| {
                let done = progress.with(|p| p.of(&id).done.contains(&i));
                view! {
                    <li>
                        <button
                            type="button"
                            id=format!("lesson-step-{}", i + 1)
                            class="view-button"
                            aria-pressed=move || if step() == i { "true" } else { "false" }
                            data-done=done.to_string()
                            on:click=move |_| go_to(i)
                        >
                            {format!("{}{}", i + 1, if done { " ✓" } else { "" })}
                        </button>
                    </li>
                }
            })
            .collect::<Vec<_>>()
    };
    // The step shown, in the page's language (tracked: a change of language redraws it).
    let shown = move || {
        let code = i18n::language().code();
        let l = lesson()?;
        let i = step();
        let s = l.steps.get(i)?.clone();
        let question = s.question.clone().map(|q| {
            let choices = q
                .choices
                .iter()
                .map(|c| {
                    let cid = c.id.clone();
                    let picked = cid.clone();
                    view! {
                        <label class="lesson-choice">
                            <input
                                type="radio"
                                name="lesson-answer"
                                id=format!("lesson-choice-{cid}")
                                prop:checked=move || answer.with(|a| a.as_deref() == Some(picked.as_str()))
                                on:change=move |_| answer.set(Some(cid.clone()))
                            />
                            {c.text.get(code).to_owned()}
                        </label>
                    }
                })
                .collect::<Vec<_>>();
            view! {
                <fieldset class="lesson-question" id="lesson-question">
                    <legend>{q.prompt.get(code).to_owned()}</legend>
                    {choices}
                </fieldset>
            }
        });
        Some(view! {
            <p class="lesson-summary" hidden=i != 0 || l.summary.is_none()>
                {l.summary.as_ref().map(|text| text.get(code).to_owned())}
            </p>
            <p id="lesson-explanation" class="lesson-explanation">{s.explanation.get(code).to_owned()}</p>
            <p id="lesson-task" class="lesson-task"><strong>{t("lessons.task")}</strong>{s.task.get(code).to_owned()}</p>
            {question}
            <p id="lesson-hint" class="lesson-hint" hidden=move || tries.get() == 0 || outcome.with(|o| o.as_ref().is_some_and(|o| o.passed))>
                <strong>{t("lessons.hint")}</strong>{s.hint.get(code).to_owned()}
            </p>
        })
    };
    let result_text = move || {
        outcome.with(|o| {
            o.as_ref().map(|o| {
                if o.passed {
                    t("lessons.passed")
                } else {
                    match &o.miss {
                        Some(m) => t_with("lessons.not_yet_saw", &[("miss", m)]),
                        None => t("lessons.not_yet"),
                    }
                }
            })
        })
    };
    let last = move || step() + 1 >= steps();

    view! {
        <div class="lessons-body" id="lessons-body">
            <div class="lesson-pick">
                <label>
                    <span>{move || t("lessons.lesson")}</span>
                    <select id="lesson-select" on:change=on_select>{options}</select>
                </label>
                <button type="button" id="lesson-reset" class="link-button" on:click=on_reset>
                    {move || t("lessons.reset")}
                </button>
            </div>
            <ol class="lesson-steps" id="lesson-steps" aria-label=move || t("lessons.steps")>{step_buttons}</ol>
            <div class="lesson-step" id="lesson-step" aria-live="polite">{shown}</div>
            <div class="lab-actions">
                <button type="button" id="lesson-check" class="link-button" on:click=on_check>
                    {move || t("lessons.check")}
                </button>
                <button type="button" id="lesson-setup" class="link-button" on:click=move |_| set_up(step())>
                    {move || t("lessons.setup_again")}
                </button>
                <button type="button" id="lesson-prev" class="link-button" disabled=move || step() == 0 on:click=move |_| go_to(step().saturating_sub(1))>
                    {move || t("lessons.back")}
                </button>
                <button type="button" id="lesson-next" class="link-button" disabled=last on:click=move |_| go_to(step() + 1)>
                    {move || t("lessons.next")}
                </button>
            </div>
            <p
                id="lesson-result"
                class="lab-notice"
                class:fault=move || outcome.with(|o| o.as_ref().is_some_and(|o| !o.passed))
                data-passed=move || outcome.with(|o| o.as_ref().map(|o| o.passed.to_string()))
                role="status"
            >
                {result_text}
            </p>
            <details class="lesson-teacher">
                <summary>{move || t("lessons.teachers")}</summary>
                <p class="link-note">
                    {move || t("lessons.teachers_note_format")}
                    <code>"reachlab lesson check FILE"</code>
                    {move || t("lessons.teachers_note_open")}
                    <code>"?lesson=URL"</code>
                    {move || t("lessons.teachers_note_end")}
                </p>
                <label class="lab-file">
                    {move || t("lessons.import")}
                    <input id="lesson-import" type="file" accept=".json,application/json" on:change=on_import />
                </label>
                <label class="lab-box">
                    <span>{move || t("lessons.url")}</span>
                    <input id="lesson-url" type="url" prop:value=move || url.get() on:input=move |ev| url.set(event_target_value(&ev)) />
                </label>
                <button type="button" id="lesson-open-url" class="link-button" on:click=move |_| open_url(url.get_untracked())>
                    {move || t("lessons.open")}
                </button>
            </details>
            <p
                id="lesson-notice"
                class="lab-notice"
                class:fault=move || notice.with(|n| n.as_ref().is_some_and(|n| n.0))
                role="status"
                aria-live="polite"
            >
                {move || notice.with(|n| n.as_ref().map(|n| n.1.clone()))}
            </p>
        </div>
    }
    .into_any()
}
