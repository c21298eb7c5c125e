//! The hardware link: the page talks the firmware's wire protocol to an arm.
//!
//! ```text
//!   target pose ─→ Link (50 Hz timer) ─→ LinkCore::poll ─→ Transport::send ─→ device
//!   LinkView signal ←─ LinkCore::receive ←─ TransportEvent::Data ←──────────── device
//! ```
//!
//! A [`Transport`] moves bytes: [`virtual_arm`] runs the firmware's `Controller` in the page,
//! [`serial`] uses Web Serial. [`Link`] drives the protocol ([`protocol::LinkCore`]) over one and
//! publishes what the device reports as a [`LinkView`] signal, which the rest of the page (the
//! 3D view's ghost arm, later) reads.

pub mod install;
pub mod protocol;
pub mod serial;
pub mod virtual_arm;

use std::cell::{Cell, RefCell};
use std::rc::{Rc, Weak};

use ik_core::program::stored::{ProgramInfo, StoredProgram};
use ik_core::proto::{DeviceConfig, DeviceInfo, Status, WireJoints};
use leptos::prelude::*;
use wasm_bindgen::JsCast;
use wasm_bindgen::closure::Closure;

use crate::i18n::t_with;

pub use protocol::{Health, LinkCore, LinkFault, ProgramEvent, Stored};

/// Control and streaming period (ms): one servo frame at ik-core's [`ik_core::motion::TICK_HZ`].
pub const TICK_MS: i32 = (1000.0 / ik_core::motion::TICK_HZ) as i32;

/// What a transport reports.
#[derive(Debug)]
pub enum TransportEvent {
    /// Bytes from the device.
    Data(Vec<u8>),
    /// The transport ended on its own (unplugged, read error): why.
    Lost(String),
}

/// Where a transport delivers its events.
pub type EventSink = Rc<dyn Fn(TransportEvent)>;

/// A byte pipe to a device.
pub trait Transport {
    /// Queues bytes for the device; failures arrive later as [`TransportEvent::Lost`].
    fn send(&self, bytes: &[u8]);
    /// Closes the pipe and releases what it holds (port, timers); no events after this.
    fn close(&self);
}

/// Milliseconds on the page's monotonic clock.
#[must_use]
pub fn now_ms() -> f64 {
    web_sys::window()
        .and_then(|w| w.performance())
        .map_or(0.0, |p| p.now())
}

/// A repeating browser timer, cleared when dropped.
pub struct Interval {
    id: i32,
    _callback: Closure<dyn FnMut()>,
}

impl Interval {
    /// Calls `f` every `ms` milliseconds until dropped.
    #[must_use]
    pub fn new(ms: i32, f: impl FnMut() + 'static) -> Option<Self> {
        let callback = Closure::<dyn FnMut()>::new(f);
        let id = web_sys::window()?
            .set_interval_with_callback_and_timeout_and_arguments_0(
                callback.as_ref().unchecked_ref(),
                ms,
            )
            .ok()?;
        Some(Self {
            id,
            _callback: callback,
        })
    }
}

impl Drop for Interval {
    fn drop(&mut self) {
        if let Some(w) = web_sys::window() {
            w.clear_interval_with_handle(self.id);
        }
    }
}

/// Where a connection stands.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum LinkPhase {
    /// Not connected.
    #[default]
    Off,
    /// Opening the port or waiting for the device's hello.
    Connecting,
    /// Streaming.
    Connected,
}

/// What the page knows about the device, as a signal.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LinkView {
    /// Where the connection stands.
    pub phase: LinkPhase,
    /// The device's hello.
    pub hello: Option<DeviceInfo>,
    /// The device's last status: its pose (joints, pulses) and state.
    pub status: Option<Status>,
    /// Link health.
    pub health: Health,
    /// What went wrong last, in words for a person.
    pub message: Option<String>,
    /// The device's last text line.
    pub line: Option<String>,
    /// The configuration the device last reported (get-config): its arm, as it holds it.
    pub config: Option<DeviceConfig>,
    /// Why the last session ended on its own, when the device could not be talked to (no hello,
    /// another protocol version): the page offers to install the firmware then.
    pub fault: Option<LinkFault>,
    /// How the last "write to the arm" ended; `None` while one is under way or before the first.
    pub stored: Option<Stored>,
    /// Whether the person stopped the arm ([`Link::stop`]) and has not resumed.
    pub halted: bool,
    /// What the device last said of its stored program.
    pub program: Option<ProgramInfo>,
    /// How the last program request ended; `None` while one is under way or before the first.
    pub program_event: Option<ProgramEvent>,
    /// Whether a program upload is under way.
    pub uploading: bool,
    /// Whether a run of the stored program waits for the arm to come to rest.
    pub run_waiting: bool,
}

impl LinkView {
    /// The pose the device reports, as six joint angles (centidegrees), when connected.
    #[must_use]
    pub fn device_joints(&self) -> Option<WireJoints> {
        self.status
            .filter(|_| self.phase == LinkPhase::Connected)
            .map(|s| s.joints)
    }
}

struct Inner {
    protocol: RefCell<LinkCore>,
    transport: RefCell<Option<Box<dyn Transport>>>,
    timer: RefCell<Option<Interval>>,
    /// Owns the effect that sends a changed target at once (not at the next tick).
    owner: Owner,
    view: RwSignal<LinkView>,
    wanted: Signal<Option<WireJoints>>,
    config: Signal<Option<DeviceConfig>>,
    closed: Cell<bool>,
}

/// A live session over one transport. Dropping it does not close it; call [`Link::close`].
#[derive(Clone)]
pub struct Link {
    inner: Rc<Inner>,
}

impl Link {
    /// Starts a session: `open` is handed the event sink and returns the transport. The link
    /// streams `wanted` (read every tick), keeps the device's configuration at `config` when that
    /// holds one ([`LinkCore::set_config`]), and publishes into `view`.
    pub fn start(
        view: RwSignal<LinkView>,
        wanted: Signal<Option<WireJoints>>,
        config: Signal<Option<DeviceConfig>>,
        open: impl FnOnce(EventSink) -> Box<dyn Transport>,
    ) -> Self {
        let inner = Rc::new(Inner {
            protocol: RefCell::new(LinkCore::new(now_ms())),
            transport: RefCell::new(None),
            timer: RefCell::new(None),
            owner: Owner::new(),
            view,
            wanted,
            config,
            closed: Cell::new(false),
        });
        let weak = Rc::downgrade(&inner);
        let sink: EventSink = Rc::new(move |event| {
            if let Some(inner) = weak.upgrade() {
                Link { inner }.on_event(event);
            }
        });
        *inner.transport.borrow_mut() = Some(open(sink));
        view.update(|v| {
            v.phase = LinkPhase::Connecting;
            v.message = None;
            v.hello = None;
            v.status = None;
            v.health = Health::default();
            v.config = None;
            v.fault = None;
            v.stored = None;
            v.halted = false;
        });
        let weak: Weak<Inner> = Rc::downgrade(&inner);
        let timer = Interval::new(TICK_MS, move || {
            if let Some(inner) = weak.upgrade() {
                Link { inner }.tick();
            }
        });
        *inner.timer.borrow_mut() = timer;
        // A new target (or configuration) goes out at once rather than waiting up to a tick
        // (LinkCore keeps frames at least MIN_GAP_MS apart, so a fast slider does not exceed the
        // 50 Hz stream).
        let weak: Weak<Inner> = Rc::downgrade(&inner);
        inner.owner.with(|| {
            Effect::new(move |_| {
                wanted.track();
                config.track();
                if let Some(inner) = weak.upgrade() {
                    Link { inner }.tick();
                }
            });
        });
        let link = Self { inner };
        link.tick();
        link
    }

    fn tick(&self) {
        if self.inner.closed.get() {
            return;
        }
        let wanted = self.inner.wanted.get_untracked();
        let config = self.inner.config.get_untracked();
        let sent = {
            let mut protocol = self.inner.protocol.borrow_mut();
            protocol.set_config(config);
            protocol.set_wanted(wanted);
            protocol.poll(now_ms())
        };
        match sent {
            Ok(bytes) if !bytes.is_empty() => {
                if let Some(t) = self.inner.transport.borrow().as_ref() {
                    t.send(&bytes);
                }
            }
            Ok(_) => {}
            Err(fault) => {
                self.fail(fault);
                return;
            }
        }
        self.publish();
    }

    fn on_event(&self, event: TransportEvent) {
        if self.inner.closed.get() {
            return;
        }
        match event {
            TransportEvent::Data(bytes) => {
                let r = self.inner.protocol.borrow_mut().receive(&bytes, now_ms());
                if let Err(fault) = r {
                    self.fail(fault);
                }
            }
            TransportEvent::Lost(why) => self.shut(Some(why)),
        }
    }

    fn publish(&self) {
        let refusal = self.inner.protocol.borrow_mut().take_config_refusal();
        let stored = self.inner.protocol.borrow_mut().take_stored();
        let program_event = self.inner.protocol.borrow_mut().take_program_event();
        let protocol = self.inner.protocol.borrow();
        let phase = if protocol.is_ready() {
            LinkPhase::Connected
        } else {
            LinkPhase::Connecting
        };
        let (hello, status, health) = (protocol.hello(), protocol.status(), protocol.health());
        let config = protocol.device_config();
        let line = protocol.last_line().map(str::to_owned);
        let halted = protocol.is_halted();
        let (program, uploading) = (protocol.program(), protocol.is_uploading());
        let run_waiting = protocol.is_run_waiting();
        drop(protocol);
        self.inner.view.update(|v| {
            v.phase = phase;
            v.hello = hello;
            v.status = status;
            v.health = health;
            v.line = line;
            v.config = config;
            v.halted = halted;
            v.program = program;
            v.uploading = uploading;
            v.run_waiting = run_waiting;
            if stored.is_some() {
                v.stored = stored;
            }
            if program_event.is_some() {
                v.program_event = program_event;
            }
            if let Some(reason) = refusal {
                v.message = Some(t_with("link.config_refused", &[("reason", &reason)]));
            }
        });
    }

    /// Asks the device to write its configuration in force to its flash, then reads it back;
    /// the outcome arrives in the view's `stored`.
    pub fn store_config(&self) {
        if self.inner.closed.get() {
            return;
        }
        self.inner.protocol.borrow_mut().store_config();
        self.inner.view.update(|v| v.stored = None);
        self.tick();
    }

    /// Sends `program` to the device's flash (replacing what it stores); the outcome arrives in
    /// the view's `program_event`.
    pub fn upload_program(&self, program: StoredProgram) {
        if self.inner.closed.get() {
            return;
        }
        self.inner.protocol.borrow_mut().upload_program(program);
        self.inner.view.update(|v| v.program_event = None);
        self.tick();
    }

    /// Starts the device's stored program; the outcome arrives in the view's `program_event`.
    pub fn run_program(&self) {
        if self.inner.closed.get() {
            return;
        }
        self.inner.protocol.borrow_mut().run_program();
        self.inner.view.update(|v| v.program_event = None);
        self.tick();
    }

    /// Asks what program the device stores (the view's `program`).
    pub fn query_program(&self) {
        if self.inner.closed.get() {
            return;
        }
        self.inner.protocol.borrow_mut().query_program();
        self.tick();
    }

    /// Stops the arm at once, through the firmware's stop: the frame goes out now, ahead of
    /// anything else, and nothing is streamed until [`Link::resume`].
    pub fn stop(&self) {
        if self.inner.closed.get() {
            return;
        }
        self.inner.protocol.borrow_mut().stop();
        self.tick();
    }

    /// Leaves a stop at the person's word: the arm goes on to the page's target.
    pub fn resume(&self) {
        if self.inner.closed.get() {
            return;
        }
        self.inner.protocol.borrow_mut().resume();
        self.tick();
    }

    /// Closes the session at the page's request.
    pub fn close(&self) {
        self.shut(None);
    }

    /// Ends the session because the device could not be talked to.
    fn fail(&self, fault: LinkFault) {
        self.shut(Some(fault.to_string()));
        self.inner.view.update(|v| v.fault = Some(fault));
    }

    /// Ends the session; `why` is shown when it ended on its own. The last status stays in view
    /// so a person can see where the arm was.
    fn shut(&self, why: Option<String>) {
        if self.inner.closed.replace(true) {
            return;
        }
        self.inner.timer.borrow_mut().take();
        self.inner.owner.cleanup();
        let transport = self.inner.transport.borrow_mut().take();
        if let Some(t) = transport {
            t.close();
        }
        self.inner.view.update(|v| {
            v.phase = LinkPhase::Off;
            v.message = why;
        });
    }

    /// Whether the session has ended.
    #[must_use]
    pub fn is_closed(&self) -> bool {
        self.inner.closed.get()
    }
}
