//! Installing the firmware from the page: `firmware/`'s parts written to an ESP32-C3 over Web
//! Serial by esptool-js.
//!
//! ```text
//!   Install click → port chooser → firmware/manifest.json (serde) → each part (fetch)
//!     → app/js/install.js: import("vendor/esptool-js/bundle.js") → reset into the ROM's
//!       download mode → "is it an ESP32-C3?" → write + MD5-verify each part → hard reset
//!     → Installed, or an InstallError saying what to do
//! ```
//!
//! esptool-js (npm, pinned in app/js/package.json) is vendored into `dist/vendor/esptool-js/` by
//! `cargo xtask dist` (xtask/src/vendor.rs) and imported by the glue only when a person clicks
//! Install: the page's first load never fetches it. The glue is ours and small; it reports
//! progress and log lines back here, and asks here for each part's MD5 (RustCrypto's `md-5`),
//! which esptool-js compares with the MD5 the chip computes of what it wrote.
//!
//! Two loaders: esptool-js's flasher stub (the default, as esptool does it) or, with
//! [`Options::rom_loader`], the chip's ROM alone (slower). The ROM option exists because the
//! ESP32-C3 emulator stops answering part-way through the app with the stub, reproducibly (and
//! Python esptool's stub does the same there), while its ROM writes and verifies every part; the
//! emulator specs (tests/e2e/install-chip.test.mjs) use it. It is what `esptool --no-stub` does,
//! and works on a board too; the stub stays the default there, as it is esptool's.
//!
//! The page calls [`install_lazily`], not [`install`]: Leptos's `#[lazy]` makes it a split point,
//! and `cargo xtask dist` splits the linked wasm there (xtask/src/dist.rs), so this module — the
//! manifest fetch and parse, the MD5, the glue calls, the error mapping and its words — is a
//! separate wasm chunk (`pkg/split_install_firmware_*.wasm`) that the page fetches, relative to
//! its own JS, the first time someone clicks Install. It returns an [`Outcome`] already in words,
//! so that nothing of [`InstallError`] is needed up front.

pub mod error;
pub mod manifest;
pub mod progress;

use std::cell::RefCell;
use std::rc::Rc;

use js_sys::{Array, ArrayBuffer, Object, Promise, Reflect, Uint8Array};
use md5::{Digest, Md5};
use wasm_bindgen::closure::Closure;
use wasm_bindgen::prelude::wasm_bindgen;
use wasm_bindgen::{JsCast, JsValue};
use wasm_bindgen_futures::JsFuture;

use crate::i18n::{t, t_with};

pub use error::{Failure, InstallError};
pub use manifest::Manifest;
pub use progress::Progress;

/// Where the manifest is, relative to the page.
pub const MANIFEST: &str = "firmware/manifest.json";
/// The baud rate of the whole session: the ROM's own. The C3's USB-Serial-JTAG ignores it; over
/// a USB-UART bridge the app (about 140 KB compressed) takes some 15 s at it.
pub const BAUD: u32 = 115_200;

#[wasm_bindgen(module = "/js/install.js")]
extern "C" {
    /// app/js/install.js: resolves with `{ chip }`, rejects with an `Error` carrying `stage`,
    /// `part` and `chip` (see there).
    #[wasm_bindgen(js_name = installFirmware)]
    fn install_firmware(port: &JsValue, parts: &Array, options: &Object, hooks: &Object)
    -> Promise;
}

/// How to install.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Options {
    /// Write with the chip's ROM loader instead of esptool-js's flasher stub (see the module
    /// docs).
    pub rom_loader: bool,
}

/// What an install wrote.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Installed {
    /// The firmware's version (the manifest's).
    pub version: String,
    /// Its build id.
    pub build: String,
    /// The chip the ROM named.
    pub chip: String,
    /// How many parts were written and verified.
    pub parts: usize,
}

impl std::fmt::Display for Installed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let args: &[(&str, &dyn std::fmt::Display)] = &[
            ("version", &self.version),
            ("build", &self.build),
            ("chip", &self.chip),
            ("parts", &self.parts),
        ];
        f.write_str(&t_with("install.installed", args))
    }
}

/// What the page hears while an install runs.
pub struct Listener {
    /// A line of the flasher's log.
    pub log: Box<dyn Fn(String)>,
    /// Progress changed.
    pub progress: Box<dyn Fn(&Progress)>,
}

/// How an install ended, in the words the Install section shows.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Outcome {
    /// Whether the firmware was written and verified.
    pub ok: bool,
    /// What was installed ([`Installed`]'s words), or what went wrong and what to do
    /// ([`InstallError`]'s).
    pub text: String,
    /// [`InstallError::kind`]; empty when `ok`.
    pub kind: &'static str,
}

impl From<Result<Installed, InstallError>> for Outcome {
    fn from(result: Result<Installed, InstallError>) -> Self {
        match result {
            Ok(installed) => Self {
                ok: true,
                text: installed.to_string(),
                kind: "",
            },
            Err(error) => Self {
                ok: false,
                text: error.to_string(),
                kind: error.kind(),
            },
        }
    }
}

/// [`install`] behind the page's split point: loads this module's wasm chunk on the first call
/// (see the module docs), then installs on the port `chooser` resolves to. `chooser` is
/// [`crate::link::serial`]'s `request_port`, asked for inside the click; its refusal (`Err`)
/// comes back as the matching [`InstallError`]'s words.
#[leptos::lazy(install_firmware)]
pub async fn install_lazily(
    chooser: Result<Promise, String>,
    options: Options,
    listener: Listener,
) -> Outcome {
    let result = match chooser {
        Ok(chooser) => install(chooser, options, listener).await,
        Err(message) if crate::link::serial::available() => Err(InstallError::PortDenied(message)),
        Err(_) => Err(InstallError::NoWebSerial),
    };
    Outcome::from(result)
}

/// One part, fetched.
struct Part {
    name: String,
    offset: u32,
    data: Uint8Array,
}

fn get(target: &JsValue, key: &str) -> JsValue {
    Reflect::get(target, &JsValue::from_str(key)).unwrap_or(JsValue::UNDEFINED)
}

fn text_of(value: &JsValue) -> String {
    value.as_string().unwrap_or_default()
}

/// A rejection's `name` and `message` (a DOMException, an Error, or a bare string).
fn describe(error: &JsValue) -> (String, String) {
    let (name, message) = (
        text_of(&get(error, "name")),
        text_of(&get(error, "message")),
    );
    if name.is_empty() && message.is_empty() {
        (String::new(), error.as_string().unwrap_or_default())
    } else {
        (name, message)
    }
}

fn fetch_error(path: &str, detail: String) -> InstallError {
    InstallError::Fetch {
        path: path.trim_start_matches("firmware/").to_owned(),
        detail,
    }
}

/// GETs `path` (relative to the document: dist/ may be served from any sub-path) and reads its
/// body with `read` (`text` or `array_buffer`).
async fn fetch(
    path: &str,
    read: fn(&web_sys::Response) -> Result<Promise, JsValue>,
) -> Result<JsValue, InstallError> {
    let window = web_sys::window().ok_or_else(|| fetch_error(path, t("install.no_window")))?;
    let response = JsFuture::from(window.fetch_with_str(path))
        .await
        .map_err(|e| fetch_error(path, describe(&e).1))?;
    let response: web_sys::Response = response.unchecked_into();
    if !response.ok() {
        return Err(fetch_error(path, format!("HTTP {}", response.status())));
    }
    let pending = read(&response).map_err(|e| fetch_error(path, describe(&e).1))?;
    JsFuture::from(pending)
        .await
        .map_err(|e| fetch_error(path, describe(&e).1))
}

/// The manifest and its ESP32-C3 parts, fetched and checked.
async fn fetch_image() -> Result<(Manifest, Vec<Part>), InstallError> {
    let text = fetch(MANIFEST, web_sys::Response::text).await?;
    let manifest = Manifest::parse(&text_of(&text))?;
    let mut parts = Vec::new();
    for p in manifest.c3_parts()? {
        let bytes = fetch(
            &format!("firmware/{}", p.path),
            web_sys::Response::array_buffer,
        )
        .await?;
        let data = Uint8Array::new(&bytes.unchecked_into::<ArrayBuffer>());
        parts.push(Part {
            name: p.path.clone(),
            offset: p.offset,
            data,
        });
    }
    let spans: Vec<(&str, u32, usize)> = parts
        .iter()
        .map(|p| (p.name.as_str(), p.offset, p.data.length() as usize))
        .collect();
    manifest::check_parts(&spans)?;
    Ok((manifest, parts))
}

/// The glue's rejection as a [`Failure`].
fn failure(error: &JsValue) -> Failure {
    let (name, message) = describe(error);
    let part = get(error, "part").as_f64().map(|p| p as usize);
    let chip = get(error, "chip").as_string();
    Failure {
        stage: text_of(&get(error, "stage")),
        part,
        chip,
        name,
        message,
    }
}

fn set(target: &Object, key: &str, value: &JsValue) {
    let _ = Reflect::set(target, &JsValue::from_str(key), value);
}

/// Installs the firmware on the port `chooser` resolves to. Call [`crate::link::serial`]'s
/// `request_port` inside the click, then this.
///
/// # Errors
/// An [`InstallError`] for every way it can fail, each saying what to do.
pub async fn install(
    chooser: Promise,
    options: Options,
    listener: Listener,
) -> Result<Installed, InstallError> {
    let Listener {
        log,
        progress: on_progress,
    } = listener;
    let port = JsFuture::from(chooser).await.map_err(|e| {
        let (name, message) = describe(&e);
        InstallError::from_chooser(&name, &message)
    })?;
    let text = t_with("install.log_downloading", &[("manifest", &MANIFEST)]);
    log(text);
    let (manifest, parts) = fetch_image().await?;
    let total: u32 = parts.iter().map(|p| p.data.length()).sum();
    let args: &[(&str, &dyn std::fmt::Display)] = &[
        ("build", &manifest.build),
        ("parts", &parts.len()),
        ("bytes", &total),
    ];
    log(t_with("install.log_resetting", args));

    let names: Vec<String> = parts.iter().map(|p| p.name.clone()).collect();
    let progress = Rc::new(RefCell::new(Progress::new(
        parts
            .iter()
            .map(|p| (p.name.clone(), p.data.length() as usize))
            .collect(),
    )));
    on_progress(&progress.borrow());
    let js_parts: Array = parts
        .iter()
        .map(|p| {
            let o = Object::new();
            set(&o, "name", &JsValue::from_str(&p.name));
            set(&o, "address", &JsValue::from(p.offset));
            set(&o, "data", &p.data);
            JsValue::from(o)
        })
        .collect();
    let js_options = Object::new();
    set(&js_options, "baudRate", &JsValue::from(BAUD));
    set(
        &js_options,
        "romLoader",
        &JsValue::from_bool(options.rom_loader),
    );

    // The hooks live until the glue's promise settles (they are dropped at the end of this fn).
    let md5 = Closure::<dyn Fn(Uint8Array) -> String>::new(|data: Uint8Array| {
        format!("{:x}", Md5::digest(data.to_vec()))
    });
    let log_hook = Closure::<dyn Fn(String)>::new(move |line: String| log(line));
    let progress_hook = {
        let progress = progress.clone();
        Closure::<dyn Fn(f64, f64, f64)>::new(move |index: f64, sent: f64, of: f64| {
            progress.borrow_mut().report(index as usize, sent, of);
            on_progress(&progress.borrow());
        })
    };
    let hooks = Object::new();
    set(&hooks, "md5", md5.as_ref());
    set(&hooks, "log", log_hook.as_ref());
    set(&hooks, "progress", progress_hook.as_ref());

    let done = JsFuture::from(install_firmware(&port, &js_parts, &js_options, &hooks)).await;
    drop((md5, log_hook, progress_hook));
    let result = done.map_err(|e| InstallError::from_failure(&failure(&e), &names))?;
    let chip = get(&result, "chip")
        .as_string()
        .unwrap_or_else(|| manifest::CHIP_FAMILY.to_owned());
    Ok(Installed {
        version: manifest.version,
        build: manifest.build,
        chip,
        parts: names.len(),
    })
}
