//! The Programs panel: open an example, a file or a program saved in this browser; record
//! waypoints from the page's target or from the pose the arm holds; edit them (rename, reorder,
//! dwell, move kind, delete); save and download; play with pause, step, loop and a speed scale;
//! jog the arm from the keyboard or a gamepad; store it in the connected arm and run it there.
//! The rules are plain, in [`crate::programs`].
//!
//! Only the heading and summary are in the page's first load: the body is `#[lazy]`, split off
//! by `cargo xtask dist` into its own chunk (`pkg/split_programs_*.wasm`, with ik-core's program
//! file reader), fetched on the first opening and kept from then on.
//!
//! Playback and jogs drive the arm through one context, [`ProgramPose`]: while it holds a pose,
//! the 3D view draws it and the link streams it (the virtual arm's Controller, or the USB arm),
//! so what is seen is what runs. Every sample is ik-core's `Trajectory::sample`, the code the
//! CLI's `reachlab program` prints. Each plan's tool-tip path goes to the 3D view through
//! [`PlannedPath`], written once per plan and cleared with it. Stop (the stop bar, Escape) halts playback and the jog;
//! nothing resumes until Play is pressed again.
//!
//! The program being edited is kept in the browser's storage after every change
//! ([`DRAFT_KEY`]); Save keeps it by name ([`SHELF_KEY`]). Stored text that no longer reads is
//! kept aside ([`DAMAGED_KEY`]), never overwritten.

mod device;
mod edit;
mod jog;
mod play;

use std::sync::Arc;

use ik_core::{Arm, Pose};
use leptos::prelude::*;
use send_wrapper::SendWrapper;

use super::context::{Held, PageArm, PageReadout, PlannedPath, ProgramPose};
use super::files::storage;
use crate::i18n::{t, t_with};
use crate::programs::player::{PlayState, Player, Refusal};
use crate::programs::{Draft, Shelf};
use crate::state::Readout;

/// Where the browser keeps the program being edited (its file text).
pub const DRAFT_KEY: &str = "reachlab.programs.draft";
/// Where it keeps the saved programs (a JSON array of program files).
pub const SHELF_KEY: &str = "reachlab.programs";
/// Where stored text that would not read is kept, so that nothing is lost.
pub const DAMAGED_KEY: &str = "reachlab.programs.damaged";

/// The panel: a card with the programs behind a disclosure, its body loaded on the first opening.
#[component]
pub fn ProgramsPanel() -> impl IntoView {
    let open = RwSignal::new(false);
    let opened = Memo::new(move |was: Option<&bool>| open.get() || was.copied().unwrap_or(false));
    let body = move || {
        opened
            .get()
            .then(|| Suspend::new(SendWrapper::new(programs_body())))
    };
    view! {
        <section class="card programs" id="programs" aria-labelledby="programs-title">
            <h2 id="programs-title">{move || t("programs.title")}</h2>
            <details
                id="programs-details"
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
                <summary>{move || t("programs.summary")}</summary>
                <Suspense fallback=|| {
                    view! { <p class="link-note">{move || t("programs.loading")}</p> }
                }>
                    {body}
                </Suspense>
            </details>
        </section>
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

/// Where playback is, for the controls.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct PlayView {
    /// `None`: nothing planned.
    pub state: Option<PlayState>,
    /// Time into the run and its length (s).
    pub t_s: f32,
    pub duration_s: f32,
    /// The waypoint being reached or stayed at (0-based).
    pub waypoint: usize,
    /// How many times the loop started over.
    pub laps: u32,
}

/// What the panel's parts share.
#[derive(Clone, Copy)]
pub(super) struct Programs {
    pub draft: RwSignal<Draft>,
    pub shelf: RwSignal<Shelf>,
    pub notice: RwSignal<Option<Notice>>,
    /// Why the program will not run, and the waypoint it is about.
    pub refusal: RwSignal<Option<Refusal>>,
    pub player: StoredValue<Option<Player>, LocalStorage>,
    pub play: RwSignal<PlayView>,
    /// The page-wide pose override (context.rs).
    pub held: RwSignal<Option<Held>>,
    /// The plan's tool-tip path for the 3D view (context.rs).
    pub path: RwSignal<Option<Arc<[[f32; 3]]>>>,
    pub arm: ReadSignal<Arm>,
    pub readout: Signal<Readout>,
    /// The playback speed scale (0–1].
    pub scale: RwSignal<f32>,
    pub looping: RwSignal<bool>,
}

impl Programs {
    /// Says `text` (a fault or a report).
    pub fn say(self, fault: bool, text: impl Into<String>) {
        self.notice.set(Some(Notice {
            fault,
            text: text.into(),
        }));
    }

    /// The pose the arm is at on the page: the one held here, or the target's, or home.
    pub fn current(self) -> Pose {
        self.held.get_untracked().map_or_else(
            || {
                self.readout.with_untracked(|r| {
                    r.pose
                        .map_or_else(|| self.arm.get_untracked().home, |p| p.pose)
                })
            },
            |h| h.pose,
        )
    }

    /// Changes the draft; a refused change says why and changes nothing. A change drops the
    /// plan (the arm stays where it is held).
    pub fn edit(self, f: impl FnOnce(&mut Draft) -> Result<(), String>) -> bool {
        let mut draft = self.draft.get_untracked();
        match f(&mut draft) {
            Ok(()) => {
                self.draft.set(draft);
                self.forget_plan();
                true
            }
            Err(why) => {
                self.say(true, why);
                false
            }
        }
    }

    /// Puts `draft` in place of the one edited.
    pub fn replace(self, draft: Draft) {
        self.draft.set(draft);
        self.forget_plan();
    }

    /// Drops the plan (a changed program is planned afresh on Play).
    pub fn forget_plan(self) {
        self.player.set_value(None);
        if self.path.with_untracked(Option::is_some) {
            self.path.set(None);
        }
        self.refusal.set(None);
        self.play.set(PlayView::default());
    }

    /// Shows where the player is, and holds the arm at its pose; a new plan's path goes to the
    /// 3D view (the same plan's is left alone, so the view's trail goes on).
    pub fn show(self) {
        let view = self.player.with_value(|p| {
            p.as_ref().map(|p| {
                let drawn = self.path.with_untracked(|shown| {
                    shown
                        .as_ref()
                        .is_some_and(|shown| Arc::ptr_eq(shown, p.path()))
                });
                if !drawn {
                    self.path.set(Some(Arc::clone(p.path())));
                }
                let sample = p.sample();
                let (t_s, duration_s) = p.progress();
                (
                    PlayView {
                        state: Some(p.state()),
                        t_s,
                        duration_s,
                        waypoint: p.waypoint(),
                        laps: p.laps(),
                    },
                    sample.pose,
                )
            })
        });
        if let Some((view, pose)) = view {
            self.play.set(view);
            self.held.set(Some(Held {
                pose,
                playback: true,
            }));
        }
    }

    /// Stops playback where it is (the stop bar, Escape, a halted link): paused, and only Play
    /// goes on.
    pub fn halt(self) {
        let was = self.player.with_value(|p| p.as_ref().map(Player::state));
        if was == Some(PlayState::Playing) {
            self.player.update_value(|p| {
                if let Some(p) = p {
                    p.pause();
                }
            });
            self.show();
            self.say(true, t("programs.halted"));
        }
    }
}

/// The draft and the shelf the browser kept, and what to say about them.
fn restored() -> (Draft, Shelf, Option<Notice>) {
    let Some(s) = storage() else {
        return (
            Draft::default(),
            Shelf::default(),
            Some(Notice {
                fault: true,
                text: t("programs.no_storage"),
            }),
        );
    };
    let mut notice = None;
    let mut aside = |text: &str, why: String| {
        let _ = s.set_item(DAMAGED_KEY, text);
        notice = Some(Notice {
            fault: true,
            text: t_with(
                "programs.kept_aside",
                &[("why", &why), ("key", &DAMAGED_KEY)],
            ),
        });
    };
    let draft = match s.get_item(DRAFT_KEY).ok().flatten() {
        None => Draft::default(),
        Some(text) => Draft::read(&text).unwrap_or_else(|why| {
            aside(
                &text,
                t_with("programs.draft_does_not_read", &[("why", &why)]),
            );
            Draft::default()
        }),
    };
    let shelf = match s.get_item(SHELF_KEY).ok().flatten() {
        None => Shelf::default(),
        Some(text) => Shelf::restore(&text).unwrap_or_else(|why| {
            aside(
                &text,
                t_with("programs.shelf_does_not_read", &[("why", &why)]),
            );
            Shelf::default()
        }),
    };
    (draft, shelf, notice)
}

/// Keeps `text` under `key`; the words for a person when the browser would not.
pub(super) fn keep(key: &str, text: &str) -> Result<(), String> {
    let refused = || t("programs.not_kept");
    storage()
        .ok_or_else(refused)?
        .set_item(key, text)
        .map_err(|_| refused())
}

/// The panel's body, behind the page's split point: its first call fetches the chunk.
#[leptos::lazy(programs)]
fn programs_body() -> AnyView {
    let PageArm(arm) = expect_context();
    let PageReadout(readout) = expect_context();
    let held = use_context::<ProgramPose>().map_or_else(|| RwSignal::new(None), |ProgramPose(h)| h);
    let path = use_context::<PlannedPath>().map_or_else(|| RwSignal::new(None), |PlannedPath(p)| p);
    let (draft, shelf, notice) = restored();
    let programs = Programs {
        draft: RwSignal::new(draft),
        shelf: RwSignal::new(shelf),
        notice: RwSignal::new(notice),
        refusal: RwSignal::new(None),
        player: StoredValue::new_local(None),
        play: RwSignal::new(PlayView::default()),
        held,
        path,
        arm,
        readout,
        scale: RwSignal::new(1.0),
        looping: RwSignal::new(false),
    };
    // The draft is kept at every change (the first run is the draft just read).
    Effect::new(move |first: Option<()>| {
        let text = programs.draft.with(Draft::to_json);
        if first.is_some()
            && let Err(why) = keep(DRAFT_KEY, &text)
        {
            programs.say(true, why);
        }
    });
    // A changed arm makes the plan (and a held pose) another arm's: both are dropped.
    Effect::new(move |first: Option<()>| {
        arm.track();
        if first.is_some() {
            programs.forget_plan();
            programs.held.set(None);
        }
    });
    view! {
        <div class="programs-body" id="programs-body">
            <edit::SourceBar programs=programs />
            <p
                id="program-notice"
                class="program-notice"
                class:fault=move || programs.notice.with(|n| n.as_ref().is_some_and(|n| n.fault))
                role="status"
                aria-live="polite"
            >
                {move || programs.notice.with(|n| n.as_ref().map(|n| n.text.clone()))}
            </p>
            <jog::JogPad programs=programs />
            <edit::Waypoints programs=programs />
            <play::PlayBar programs=programs />
            <device::OnTheArm programs=programs />
        </div>
    }
    .into_any()
}
