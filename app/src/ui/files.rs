//! Files and the browser's storage, for the panels that keep or hand out a file: downloads (a text
//! or a picture), reading a chosen file, and `localStorage`.

use leptos::prelude::*;
use wasm_bindgen::JsCast;
use web_sys::{HtmlAnchorElement, HtmlInputElement};

use crate::i18n::{number, t, t_with};

/// The browser's `localStorage`, when the page may use it.
pub fn storage() -> Option<web_sys::Storage> {
    window().local_storage().ok().flatten()
}

/// Hands `text` to the browser as a file download named `name`, of media type `mime`.
///
/// # Errors
/// The words for a person when the browser did not start it.
pub fn download(name: &str, mime: &str, text: &str) -> Result<(), String> {
    let encoded = String::from(js_sys::encode_uri_component(text));
    download_url(name, &format!("data:{mime};charset=utf-8,{encoded}"))
}

/// Hands the resource at `url` (a `data:` URL) to the browser as a download named `name`.
///
/// # Errors
/// The words for a person when the browser did not start it.
pub fn download_url(name: &str, url: &str) -> Result<(), String> {
    let failed = || t_with("files.download_failed", &[("name", &name)]);
    let anchor: HtmlAnchorElement = document()
        .create_element("a")
        .map_err(|_| failed())?
        .dyn_into()
        .map_err(|_| failed())?;
    anchor.set_href(url);
    anchor.set_download(name);
    anchor.click();
    Ok(())
}

/// The file a file input's `change` event chose, with the input cleared (so that choosing the
/// same file again, after fixing it, reads it again).
#[must_use]
pub fn chosen(ev: &leptos::ev::Event) -> Option<web_sys::File> {
    let input = ev.target()?.dyn_into::<HtmlInputElement>().ok()?;
    let file = input.files().and_then(|list| list.get(0))?;
    input.set_value("");
    Some(file)
}

/// A chosen file's text, or the words for why not (too large to read: refused before a byte of
/// it is in memory; unreadable).
pub async fn text_of(file: &web_sys::File, max_bytes: f64) -> Result<String, String> {
    if file.size() > max_bytes {
        let kb = |bytes: f64| number((bytes / 1024.0) as f32, 0);
        return Err(t_with(
            "files.too_large",
            &[("size", &kb(file.size())), ("max", &kb(max_bytes))],
        ));
    }
    wasm_bindgen_futures::JsFuture::from(file.text())
        .await
        .ok()
        .and_then(|t| t.as_string())
        .ok_or_else(|| t("files.unreadable"))
}

/// The text at `url` (relative to the page), fetched.
///
/// # Errors
/// The words for a person when it could not be fetched.
pub async fn fetch_text(url: &str) -> Result<String, String> {
    fetch_body(url).await.map_err(|e| match e {
        FetchError::Unreachable => t_with("files.fetch_failed", &[("url", &url)]),
        FetchError::NoResponse => t_with("files.no_response", &[("url", &url)]),
        FetchError::Http(status) => {
            t_with("files.http_status", &[("url", &url), ("status", &status)])
        }
        FetchError::NoText => t_with("files.no_text", &[("url", &url)]),
    })
}

/// Why a fetch gave no text.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FetchError {
    /// No answer: offline (and not cached), or the server refused the page.
    Unreachable,
    /// The browser's answer was not a response.
    NoResponse,
    /// The server answered with this HTTP error status.
    Http(u16),
    /// The response had no text.
    NoText,
}

/// The text at `url` (relative to the page), fetched; [`fetch_text`] says a failure in words.
///
/// # Errors
/// What went wrong, as [`FetchError`].
pub async fn fetch_body(url: &str) -> Result<String, FetchError> {
    let response = wasm_bindgen_futures::JsFuture::from(window().fetch_with_str(url))
        .await
        .map_err(|_| FetchError::Unreachable)?;
    let response: web_sys::Response = response.dyn_into().map_err(|_| FetchError::NoResponse)?;
    if !response.ok() {
        return Err(FetchError::Http(response.status()));
    }
    let text = response.text().map_err(|_| FetchError::NoText)?;
    wasm_bindgen_futures::JsFuture::from(text)
        .await
        .ok()
        .and_then(|t| t.as_string())
        .ok_or(FetchError::NoText)
}
