//! The language picker, and the language the page opens in: the reader's last choice, kept in
//! this browser, else the first of the browser's languages the page speaks (app/src/i18n.rs).

use std::cell::RefCell;
use std::rc::Rc;

use leptos::prelude::*;

use super::files::{FetchError, fetch_body, storage};
use crate::i18n::{self, Active, Catalog, CatalogError, Language, NumberStyle, t};

/// The `localStorage` key of the reader's chosen language (its code).
pub const LANGUAGE_KEY: &str = "reachlab.language";

thread_local! {
    /// Why the page opened in English although another language was wanted, for the picker.
    static OPENING_NOTICE: RefCell<Option<CatalogError>> = const { RefCell::new(None) };
}

/// The browser's preferred locales, best first (`navigator.languages`, else `language`).
fn preferred() -> Vec<String> {
    let navigator = window().navigator();
    let mut tags: Vec<String> = navigator
        .languages()
        .iter()
        .filter_map(|tag| tag.as_string())
        .collect();
    if tags.is_empty() {
        tags.extend(navigator.language());
    }
    tags
}

fn stored() -> Option<Language> {
    storage()
        .and_then(|s| s.get_item(LANGUAGE_KEY).ok().flatten())
        .and_then(|code| Language::from_tag(&code))
}

/// `language` made ready: its catalog fetched (English's is in the page) and its number style
/// from the browser's locale data.
async fn load(language: Language) -> Result<Active, CatalogError> {
    let tags = preferred();
    let numbers = NumberStyle::of_locale(language.locale(&tags));
    let catalog = match i18n::english().filter(|_| language == Language::English) {
        Some(english) => english,
        None => {
            let url = format!("{}/{}.json", i18n::CATALOG_PATH, language.code());
            let text = fetch_body(&url).await.map_err(|e| match e {
                FetchError::Http(status) => CatalogError::Http { language, status },
                _ => CatalogError::Unreachable { language },
            })?;
            let catalog = Rc::new(Catalog::parse(language, &text)?);
            if language == Language::English {
                i18n::set_english(Rc::clone(&catalog));
            }
            catalog
        }
    };
    Ok(Active {
        language,
        catalog,
        numbers,
    })
}

/// Chooses and loads the language the page opens in, and makes it the page's: English when the
/// wanted one cannot be loaded (with a notice), and if not even English can, messages by their
/// keys (with the notice).
pub async fn open() {
    let wanted = stored().unwrap_or_else(|| Language::negotiate(&preferred()));
    let active = match load(wanted).await {
        Ok(active) => active,
        Err(e) => {
            OPENING_NOTICE.with(|n| *n.borrow_mut() = Some(e.clone()));
            let english = if wanted == Language::English {
                Err(e)
            } else {
                load(Language::English).await
            };
            english.unwrap_or_else(|_| Active {
                numbers: NumberStyle::of_locale(Language::English.locale(&preferred())),
                ..Active::english()
            })
        }
    };
    mark_document(active.language);
    i18n::set_active(active);
}

/// The document's `lang` (screen readers' voice, hyphenation) and title in `language`.
fn mark_document(language: Language) {
    if let Some(root) = document().document_element() {
        let _ = root.set_attribute("lang", language.code());
    }
}

/// The language picker: every language by its own name; a choice is kept in this browser.
#[component]
pub fn LanguagePicker() -> impl IntoView {
    let notice = RwSignal::new_local(OPENING_NOTICE.with(|n| n.borrow_mut().take()));
    let choose = move |code: String| {
        let Some(language) = Language::from_tag(&code) else {
            return;
        };
        leptos::task::spawn_local(async move {
            match load(language).await {
                Ok(active) => {
                    if let Some(s) = storage() {
                        let _ = s.set_item(LANGUAGE_KEY, language.code());
                    }
                    mark_document(language);
                    i18n::set_active(active);
                    notice.set(None);
                }
                Err(e) => notice.set(Some(e)),
            }
        });
    };
    Effect::new(move |_| {
        document().set_title(&t("page.title"));
    });
    view! {
        <div class="language">
            <label for="language">{move || t("language.label")}</label>
            <select
                id="language"
                prop:value=move || i18n::language().code()
                on:change=move |ev| choose(event_target_value(&ev))
            >
                {Language::ALL
                    .into_iter()
                    .map(|l| {
                        view! {
                            <option value=l.code() lang=l.code()>
                                {l.native_name()}
                            </option>
                        }
                    })
                    .collect_view()}
            </select>
            <p class="notice" id="language-notice" role="status" hidden=move || notice.with(Option::is_none)>
                // Said in the page's language, now: a later change of language says it again.
                {move || notice.with(|n| n.as_ref().map(ToString::to_string).unwrap_or_default())}
            </p>
        </div>
    }
}
