//! Web Serial: a USB serial port as a [`Transport`].
//!
//! web-sys's Serial bindings need `--cfg=web_sys_unstable_apis`, so this goes through
//! `js_sys::Reflect` instead: `navigator.serial.requestPort()` (on a user gesture),
//! `port.open({ baudRate })`, `port.setSignals` (DTR and RTS released, [`release_reset_lines`]),
//! a reader on `port.readable` read in a loop, a writer on
//! `port.writable`, and the port's `disconnect` event. Every failure becomes a sentence for the
//! Connection panel.

use std::cell::Cell;
use std::rc::Rc;

use js_sys::{Function, Object, Promise, Reflect, Uint8Array};
use wasm_bindgen::closure::Closure;
use wasm_bindgen::{JsCast, JsValue};
use wasm_bindgen_futures::JsFuture;

use super::{EventSink, Transport, TransportEvent};
use crate::i18n::{t, t_with};

/// What the panel says when the browser has no Web Serial (tracked: in the page's language).
#[must_use]
pub fn no_web_serial() -> String {
    t("link.no_web_serial")
}

fn get(target: &JsValue, key: &str) -> Result<JsValue, JsValue> {
    Reflect::get(target, &JsValue::from_str(key))
}

fn call(target: &JsValue, method: &str, args: &[JsValue]) -> Result<JsValue, JsValue> {
    let f: Function = get(target, method)?.dyn_into()?;
    let args: js_sys::Array = args.iter().collect();
    f.apply(target, &args)
}

async fn wait(value: JsValue) -> Result<JsValue, JsValue> {
    JsFuture::from(Promise::resolve(&value)).await
}

/// A rejection's DOMException name and message.
fn describe(error: &JsValue) -> (String, String) {
    let text = |k| {
        get(error, k)
            .ok()
            .and_then(|v| v.as_string())
            .unwrap_or_default()
    };
    let (name, message) = (text("name"), text("message"));
    if name.is_empty() && message.is_empty() {
        (String::new(), error.as_string().unwrap_or_default())
    } else {
        (name, message)
    }
}

fn navigator_serial() -> Option<JsValue> {
    let navigator = get(&web_sys::window()?.into(), "navigator").ok()?;
    let serial = get(&navigator, "serial").ok()?;
    (!serial.is_undefined() && !serial.is_null()).then_some(serial)
}

/// Whether this browser has Web Serial (Chrome and Edge do; Firefox and Safari do not).
#[must_use]
pub fn available() -> bool {
    navigator_serial().is_some()
}

/// Asks the person to choose a port. Call it straight from a click handler: the browser only
/// shows the chooser on a user gesture.
///
/// # Errors
/// [`no_web_serial`]'s words without Web Serial.
pub fn request_port() -> Result<Promise, String> {
    let serial = navigator_serial().ok_or_else(no_web_serial)?;
    call(&serial, "requestPort", &[])
        .map(Promise::unchecked_from_js)
        .map_err(|e| chooser_error(&e))
}

fn chooser_error(e: &JsValue) -> String {
    match describe(e) {
        (n, _) if n == "NotFoundError" => t("link.no_port_chosen"),
        (n, m) if n == "SecurityError" || n == "NotAllowedError" => {
            t_with("link.port_denied", &[("message", &m)])
        }
        (_, m) => t_with("link.port_not_chosen", &[("message", &m)]),
    }
}

/// Waits for the chooser, then opens the port at `baud`.
///
/// # Errors
/// A sentence: no port chosen, permission denied, or the port would not open (busy).
pub async fn open(chooser: Promise, baud: u32) -> Result<JsValue, String> {
    let port = JsFuture::from(chooser)
        .await
        .map_err(|e| chooser_error(&e))?;
    let options = Object::new();
    Reflect::set(&options, &"baudRate".into(), &f64::from(baud).into())
        .map_err(|e| describe(&e).1)?;
    let opened = call(&port, "open", &[options.into()]);
    match opened {
        Ok(p) => wait(p).await,
        Err(e) => Err(e),
    }
    .map_err(|e| match describe(&e) {
        (n, _) if n == "InvalidStateError" => t("link.port_already_open"),
        (_, m) => t_with("link.port_busy", &[("message", &m)]),
    })?;
    release_reset_lines(&port).await;
    Ok(port)
}

/// DTR and RTS both released, once the port is open. A classic ESP32 board's USB-UART bridge
/// wires them to EN and IO0 (RTS resets, DTR with RTS selects the ROM's download mode), and the
/// C3's USB-Serial-JTAG reads them the same way: released, the chip runs its firmware and no
/// connect resets it into its bootloader. A port without control lines may refuse; the link
/// works without them, so that is not an error.
async fn release_reset_lines(port: &JsValue) {
    let signals = Object::new();
    for key in ["dataTerminalReady", "requestToSend"] {
        let _ = Reflect::set(&signals, &key.into(), &JsValue::FALSE);
    }
    if let Ok(pending) = call(port, "setSignals", &[signals.into()]) {
        let _ = wait(pending).await;
    }
}

/// An open port as a [`Transport`].
pub struct WebSerial {
    port: JsValue,
    writer: JsValue,
    reader: JsValue,
    closing: Rc<Cell<bool>>,
    on_disconnect: Closure<dyn FnMut(JsValue)>,
    sink: EventSink,
}

impl WebSerial {
    /// Takes an open port's streams and starts reading into `sink`.
    ///
    /// # Errors
    /// When the port has no readable or writable stream (it closed meanwhile).
    pub fn start(port: JsValue, sink: EventSink) -> Result<Box<dyn Transport>, String> {
        let streams = || -> Result<(JsValue, JsValue), JsValue> {
            let writer = call(&get(&port, "writable")?, "getWriter", &[])?;
            let reader = call(&get(&port, "readable")?, "getReader", &[])?;
            Ok((writer, reader))
        };
        let (writer, reader) =
            streams().map_err(|e| t_with("link.no_streams", &[("message", &describe(&e).1)]))?;
        let closing = Rc::new(Cell::new(false));
        let (s, c) = (sink.clone(), closing.clone());
        let on_disconnect = Closure::<dyn FnMut(JsValue)>::new(move |_event: JsValue| {
            if !c.get() {
                s(TransportEvent::Lost(t("link.disconnected")));
            }
        });
        let _ = call(
            &port,
            "addEventListener",
            &["disconnect".into(), on_disconnect.as_ref().clone()],
        );
        let (r, s, c) = (reader.clone(), sink.clone(), closing.clone());
        wasm_bindgen_futures::spawn_local(async move { read_loop(r, s, c).await });
        Ok(Box::new(Self {
            port,
            writer,
            reader,
            closing,
            on_disconnect,
            sink,
        }))
    }
}

async fn read_loop(reader: JsValue, sink: EventSink, closing: Rc<Cell<bool>>) {
    loop {
        let chunk = match call(&reader, "read", &[]) {
            Ok(p) => wait(p).await,
            Err(e) => Err(e),
        };
        if closing.get() {
            return;
        }
        match chunk {
            Ok(result) => {
                if get(&result, "done").is_ok_and(|d| d.is_truthy()) {
                    sink(TransportEvent::Lost(t("link.port_closed")));
                    return;
                }
                if let Ok(value) = get(&result, "value")
                    && let Some(bytes) = value.dyn_ref::<Uint8Array>()
                {
                    sink(TransportEvent::Data(bytes.to_vec()));
                }
            }
            Err(e) => {
                let message = describe(&e).1;
                let text = t_with("link.read_failed", &[("message", &message)]);
                sink(TransportEvent::Lost(text));
                return;
            }
        }
    }
}

impl Transport for WebSerial {
    fn send(&self, bytes: &[u8]) {
        if self.closing.get() {
            return;
        }
        let data = Uint8Array::from(bytes);
        let written = call(&self.writer, "write", &[data.into()]);
        let (sink, closing) = (self.sink.clone(), self.closing.clone());
        wasm_bindgen_futures::spawn_local(async move {
            let r = match written {
                Ok(p) => wait(p).await,
                Err(e) => Err(e),
            };
            if let Err(e) = r
                && !closing.get()
            {
                let message = describe(&e).1;
                let text = t_with("link.write_failed", &[("message", &message)]);
                sink(TransportEvent::Lost(text));
            }
        });
    }

    fn close(&self) {
        if self.closing.replace(true) {
            return;
        }
        let _ = call(
            &self.port,
            "removeEventListener",
            &["disconnect".into(), self.on_disconnect.as_ref().clone()],
        );
        let (port, reader, writer) = (self.port.clone(), self.reader.clone(), self.writer.clone());
        // Cancel the read, release both locks, close the port; each step may fail on a port that
        // is already gone, and none may hang the page, so failures are ignored.
        wasm_bindgen_futures::spawn_local(async move {
            if let Ok(p) = call(&reader, "cancel", &[]) {
                let _ = wait(p).await;
            }
            let _ = call(&reader, "releaseLock", &[]);
            let _ = call(&writer, "releaseLock", &[]);
            if let Ok(p) = call(&port, "close", &[]) {
                let _ = wait(p).await;
            }
        });
    }
}
