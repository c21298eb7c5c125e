//! The Install firmware section, under the Connection panel: put the page's ESP32-C3 image on a
//! board over Web Serial ([`crate::link::install`]).
//!
//! It reads the link through the [`DeviceLink`] context: while a session holds the port, Install
//! waits ("Disconnect first"); when a session ended because the device gave no hello or speaks
//! another protocol version ([`LinkView::fault`](crate::link::LinkView)), it offers the install.
//! One progress bar for the whole image (the part being written named beside it), the flasher's
//! last log line, and the outcome: what was installed, or what went wrong and what to do.

use leptos::prelude::*;

use super::connection::{DeviceLink, Installing};
use crate::i18n::{number, t, t_with};
use crate::link::LinkPhase;
use crate::link::install::{self, Listener, Options, Outcome, Progress};
use crate::link::serial;

/// Where an install stands.
#[derive(Clone, Debug, PartialEq)]
enum Phase {
    Idle,
    Running,
    Done(String),
    /// What went wrong and what to do, and [`InstallError::kind`](install::InstallError::kind).
    Failed(String, &'static str),
}

/// The section. Needs the [`DeviceLink`] context.
#[component]
pub fn InstallPanel() -> impl IntoView {
    let DeviceLink(link) = expect_context();
    let Installing(installing) = expect_context();
    let phase = RwSignal::new(Phase::Idle);
    let progress = RwSignal::new(Progress::default());
    let log = RwSignal::new(String::new());
    let (rom_loader, set_rom_loader) = signal(false);
    let no_serial = !serial::available();

    let linked = move || link.with(|v| v.phase != LinkPhase::Off);
    let running = move || phase.with(|p| *p == Phase::Running);
    // Connect waits while the port is the flasher's.
    Effect::new(move |_| installing.set(running()));
    let offer = move || {
        link.with(|v| v.fault.is_some() && v.phase == LinkPhase::Off)
            && phase.with(|p| !matches!(p, Phase::Running | Phase::Done(_)))
    };

    let start = move |_| {
        if running() || linked() {
            return;
        }
        // The chooser must be asked for inside the click itself; a refusal is put in words by
        // the install's own (lazily loaded) code.
        let chooser = serial::request_port();
        phase.set(Phase::Running);
        progress.set(Progress::default());
        log.set(t("install.choose_port"));
        let options = Options {
            rom_loader: rom_loader.get_untracked(),
        };
        let listener = Listener {
            log: Box::new(move |line| log.set(line)),
            progress: Box::new(move |p| progress.set(p.clone())),
        };
        wasm_bindgen_futures::spawn_local(async move {
            // The first call fetches the install's wasm chunk (crate::link::install's docs).
            let Outcome { ok, text, kind } =
                install::install_lazily(chooser, options, listener).await;
            phase.set(if ok {
                Phase::Done(text)
            } else {
                Phase::Failed(text, kind)
            });
        });
    };

    let result = move || match phase.get() {
        Phase::Done(text) => text,
        Phase::Failed(text, _) => text,
        Phase::Idle | Phase::Running => String::new(),
    };
    let outcome = move || match phase.get() {
        Phase::Idle => "idle",
        Phase::Running => "running",
        Phase::Done(_) => "ok",
        Phase::Failed(..) => "error",
    };
    let error_kind = move || match phase.get() {
        Phase::Failed(_, kind) => kind,
        _ => "",
    };
    // "reachlab.bin (3 of 3): 37 %", for the part being written.
    let part_label = move || {
        progress.with(|p| {
            p.current().map_or_else(String::new, |i| {
                let args: &[(&str, &dyn std::fmt::Display)] = &[
                    ("part", &p.names()[i]),
                    ("n", &(i + 1)),
                    ("count", &p.len()),
                    ("percent", &number((p.part(i) * 100.0) as f32, 0)),
                ];
                t_with("install.part_progress", args)
            })
        })
    };
    let part_name = move || {
        progress.with(|p| {
            p.current()
                .map(|i| p.names()[i].clone())
                .unwrap_or_default()
        })
    };

    view! {
        <div class="install">
            <h3>{move || t("install.title")}</h3>
            <p class="install-about">{move || t("install.about")}</p>
            <p id="install-offer" class="install-offer" hidden=move || !offer()>
                {move || t("install.offer")}
            </p>
            <p id="install-no-serial" class="link-note" hidden=!no_serial>
                {move || install::error::no_web_serial()}
            </p>
            <div class="row">
                <button
                    id="install-button"
                    type="button"
                    disabled=move || linked() || running()
                    on:click=start
                >
                    {move || t("install.button")}
                </button>
                <label class="install-rom">
                    <input
                        id="install-rom"
                        type="checkbox"
                        disabled=running
                        on:change=move |ev| set_rom_loader.set(event_target_checked(&ev))
                    />
                    " "
                    {move || t("install.rom_loader")}
                </label>
            </div>
            <p id="install-busy" class="install-busy" hidden=move || !linked()>
                {move || t("install.busy")}
            </p>
            // One bar for the whole image; the part being written is named beside it.
            <div class="install-progress" hidden=move || progress.with(|p| p.current().is_none())>
                <progress
                    id="install-progress"
                    max="1"
                    aria-label=move || t("install.progress")
                    data-part=part_name
                    value=move || progress.with(Progress::overall).to_string()
                ></progress>
                <span id="install-part">{part_label}</span>
            </div>
            <p id="install-log" class="install-log">{move || log.get()}</p>
            <p
                id="install-result"
                class="install-result"
                role="status"
                data-outcome=outcome
                data-error=error_kind
            >
                {result}
            </p>
        </div>
    }
}
