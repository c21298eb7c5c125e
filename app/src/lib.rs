//! reachlab's page: type a target, see the joint angles and servo pulses ik-core solves for it.
//!
//! Client-side rendered with Leptos and compiled to wasm; every number on the page comes from
//! ik-core, the same library the firmware runs. [`state`] holds the page's state as plain data and
//! is tested on the host, [`arm_edit`] the arm panel's fields, checks and file format, [`stage`]
//! what the 3D view shows and how it moves (drawn by [`render`]); [`ui`] holds the components.
//! Build and serve with `cargo xtask serve`.

#![warn(missing_docs)]

pub mod arm_edit;
pub mod bench;
pub mod defaults;
pub mod i18n;
pub mod lab;
pub mod lessons;
pub mod link;
pub mod maps;
pub mod programs;
pub mod render;
pub mod setup;
pub mod share;
pub mod stage;
pub mod state;
pub mod ui;

use wasm_bindgen::prelude::wasm_bindgen;

/// The wasm module's entry point, run by the generated JS when the page loads: mounts [`ui::App`].
#[wasm_bindgen(start)]
pub fn start() {
    // Panics reach the browser console as readable messages instead of a bare "unreachable".
    console_error_panic_hook::set_once();
    // The page's language first (a fetch when it is not English; from the service worker's
    // cache offline), so the first screen is drawn in it.
    i18n::set_active(i18n::Active::english());
    wasm_bindgen_futures::spawn_local(async {
        ui::language::open().await;
        leptos::mount::mount_to_body(ui::App);
    });
}
