//! The page in the reader's language: English, Bahasa Indonesia and Spanish.
//!
//! Every sentence, label and heading the page shows comes from a message catalog,
//! `assets/locales/<code>.json` — one flat JSON object per language, keyed by `area.thing`
//! (`target.title`), with `{name}` placeholders. A component asks for a message with [`t`] or
//! [`t_with`] inside a closure (`{move || t("target.title")}`), which reads the page's language
//! signal, so a change of language redraws every label without reloading the page.
//!
//! The page fetches the catalog of the language it opens in, before it draws (the service worker
//! keeps all three for offline use), and another when the reader picks it; English is what a
//! message falls back to once loaded, and the language the page opens in when another cannot be
//! loaded. The catalogs are not compiled into the wasm: English alone is 49 KB (15 KB gzipped),
//! a good part of it the lazily loaded panels' text, and the first load's budget has no room
//! for it. On the host, where the tests run, English is compiled in. A key no catalog has
//! shows as the key itself, which `catalogs_are_complete` and
//! `every_key_the_page_asks_for_is_in_english` (the host tests in `i18n/tests.rs`) turn into a
//! failing build long before a reader sees it.
//!
//! Numbers follow the locale (`number`: `12,5` in Indonesian and Spanish, `12.5` in English;
//! the separator is the browser's `Intl.NumberFormat`'s for the locale) and are read back in
//! either form (`parse_number`). The firmware's console stays English ASCII: the page does not
//! translate what the arm prints.
//!
//! Why no i18n crate: `fluent-bundle` 0.16, built alone into a wasm module with the page's
//! release settings, adds 48 KB gzipped (79 066 B against 31 030 B for the same module with a
//! plain map; /tmp probe, 2026-12-20), twice the room the page's 1.0 MB first-load budget had
//! left, and `leptos_i18n` compiles every language's text into the first load. The catalogs
//! here are read with serde_json (already in the page), and what is locale-sensitive — the
//! decimal separator, the language match — comes from the browser's own ICU through `Intl`
//! and `navigator.languages`.

mod catalog;
mod language;
mod numbers;
#[cfg(test)]
mod tests;

use std::cell::RefCell;
use std::fmt::Display;
use std::rc::Rc;

use leptos::prelude::*;

pub use catalog::{Catalog, CatalogError};
pub use language::Language;
pub use numbers::{NumberStyle, parse_number};

/// Where the catalogs are, relative to the page (`<code>.json`).
pub const CATALOG_PATH: &str = "assets/locales";

/// What the page shows in: the language, its catalog and its number style.
#[derive(Clone, Debug)]
pub struct Active {
    /// The language chosen (or negotiated from the browser's).
    pub language: Language,
    /// Its catalog (English's own when the language is English).
    pub catalog: Rc<Catalog>,
    /// How numbers are written in it.
    pub numbers: NumberStyle,
}

thread_local! {
    /// English, once loaded (on the host: compiled in).
    static ENGLISH: RefCell<Option<Rc<Catalog>>> = RefCell::new(compiled_english());
    static PAGE: RefCell<Option<RwSignal<Active, LocalStorage>>> = const { RefCell::new(None) };
}

/// English compiled in, for the host's tests (the page fetches it).
#[cfg(not(target_arch = "wasm32"))]
fn compiled_english() -> Option<Rc<Catalog>> {
    let json = include_str!("../../assets/locales/en.json");
    Some(Rc::new(
        Catalog::parse(Language::English, json)
            .unwrap_or_else(|e| panic!("the English catalog does not read: {e}")),
    ))
}

#[cfg(target_arch = "wasm32")]
fn compiled_english() -> Option<Rc<Catalog>> {
    None
}

/// The English catalog, if loaded.
#[must_use]
pub fn english() -> Option<Rc<Catalog>> {
    ENGLISH.with(|en| en.borrow().clone())
}

/// Keeps `catalog` as the English every message falls back to.
pub fn set_english(catalog: Rc<Catalog>) {
    ENGLISH.with(|en| *en.borrow_mut() = Some(catalog));
}

impl Active {
    /// English (as loaded so far: on the page, nothing before its catalog is in), with English
    /// numbers.
    #[must_use]
    pub fn english() -> Self {
        Self {
            language: Language::English,
            catalog: english().unwrap_or_else(|| Rc::new(Catalog::empty(Language::English))),
            numbers: NumberStyle::POINT,
        }
    }

    /// The message for `key`: this catalog's, else English's, else the key itself.
    #[must_use]
    pub fn message(&self, key: &str) -> String {
        if let Some(text) = self.catalog.get(key) {
            return text.to_owned();
        }
        ENGLISH.with(|en| {
            en.borrow()
                .as_ref()
                .and_then(|en| en.get(key))
                .map_or_else(|| key.to_owned(), str::to_owned)
        })
    }
}

/// Makes `active` the page's language: every [`t`] read in a reactive closure redraws.
/// The first call creates the signal.
pub fn set_active(active: Active) {
    PAGE.with(|page| {
        let mut page = page.borrow_mut();
        match *page {
            Some(signal) => signal.set(active),
            None => *page = Some(RwSignal::new_local(active)),
        }
    });
}

/// The page's language signal, if [`set_active`] has made one (on the host, in tests that do not
/// set a language, there is none and everything is English).
fn page() -> Option<RwSignal<Active, LocalStorage>> {
    PAGE.with(|page| *page.borrow())
}

/// Runs `f` on what the page shows in (tracked: a change of language reruns the closure).
pub fn with_active<R>(f: impl FnOnce(&Active) -> R) -> R {
    match page() {
        Some(signal) => signal.with(f),
        None => f(&Active::english()),
    }
}

/// The page's language (tracked).
#[must_use]
pub fn language() -> Language {
    with_active(|a| a.language)
}

/// The page's message for `key` (tracked).
#[must_use]
pub fn t(key: &str) -> String {
    with_active(|a| a.message(key))
}

/// The page's message for `key` with each `{name}` replaced by its value (tracked). A placeholder
/// the message has but `args` lacks stays as written, which the catalog test catches.
#[must_use]
pub fn t_with(key: &str, args: &[(&str, &dyn Display)]) -> String {
    fill(&t(key), args)
}

/// `template` with each `{name}` of `args` replaced by its value.
#[must_use]
pub fn fill(template: &str, args: &[(&str, &dyn Display)]) -> String {
    let mut text = template.to_owned();
    for (name, value) in args {
        let placeholder = format!("{{{name}}}");
        if text.contains(&placeholder) {
            text = text.replace(&placeholder, &value.to_string());
        }
    }
    text
}

/// `value` with `decimals` places in the page's number style (tracked): `12,5` in Indonesian,
/// and no "-0.0".
#[must_use]
pub fn number(value: f32, decimals: usize) -> String {
    with_active(|a| a.numbers.format(value, decimals))
}

/// A joint's name in the page's language (tracked), lower case as ik-core's `Joint::name`
/// ("wrist pitch"), for inside a sentence.
#[must_use]
pub fn joint_name(joint: ik_core::Joint) -> String {
    use ik_core::Joint;
    t(match joint {
        Joint::Base => "joint.base",
        Joint::Shoulder => "joint.shoulder",
        Joint::Elbow => "joint.elbow",
        Joint::WristPitch => "joint.wrist_pitch",
        Joint::WristRoll => "joint.wrist_roll",
        Joint::Gripper => "joint.gripper",
    })
}
