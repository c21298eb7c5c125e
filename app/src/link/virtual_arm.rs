//! The virtual arm: the firmware's [`Controller`] compiled into the page, speaking the same bytes
//! as the chip. Each connect powers up a fresh one (soft start included), ticked at 50 Hz by its
//! own timer, which closing clears. It powers up on the firmware's factory configuration (the
//! paper's arm); the link then sends it the arm panel's arm as set-config frames, and each change
//! after (`ui/connection.rs`), so its limits are the page's.
//!
//! The controller — the firmware's whole logic, its console, reports and program planner — is
//! not in the page's first load: it is reached only through [`powered_up`], `#[lazy]`, split by
//! `cargo xtask dist` into its own chunk (`pkg/split_virtual_arm_*.wasm`), fetched on the first
//! Connect to the virtual arm (or ahead of it, [`preload`]). [`open_deferred`] is the transport the
//! link gets: it hands bytes on once the controller is there, and keeps what the link sent
//! before then.

use std::cell::{Cell, RefCell};
use std::rc::Rc;

use firmware::ik_core::proto::Chip;
use firmware::{Controller, MemoryStorage, Options};

use super::{EventSink, Interval, TICK_MS, Transport, TransportEvent, now_ms};

/// The firmware's controller, shared by the transport and its tick timer.
type SharedController = Rc<RefCell<Controller<MemoryStorage>>>;

/// The in-page arm as a [`Transport`].
pub struct VirtualArm {
    controller: SharedController,
    sink: EventSink,
    timer: RefCell<Option<Interval>>,
}

/// Hands the device's queued output to the link.
fn flush(controller: &SharedController, sink: &EventSink) {
    let out = {
        let mut c = controller.borrow_mut();
        let out = c.output().to_vec();
        c.consume_output(out.len());
        out
    };
    if !out.is_empty() {
        sink(TransportEvent::Data(out));
    }
}

impl VirtualArm {
    /// Powers up a virtual arm whose output goes to `sink` (only behind the split point: see
    /// [`open_deferred`]).
    #[must_use]
    fn open(sink: EventSink) -> Box<dyn Transport> {
        let controller: SharedController = Rc::new(RefCell::new(Controller::new(
            MemoryStorage::new(),
            Options::new(Chip::Virtual),
        )));
        let (c, s) = (controller.clone(), sink.clone());
        let timer = Interval::new(TICK_MS, move || {
            // A free-running millisecond clock, as on the chip (it may wrap).
            c.borrow_mut().tick(now_ms() as u64 as u32);
            flush(&c, &s);
        });
        Box::new(Self {
            controller,
            sink,
            timer: RefCell::new(timer),
        })
    }
}

/// Bytes the link may send before the controller's chunk has arrived: a few hellos.
const EARLY_BYTES: usize = 4096;

/// The virtual arm behind its split point: a fresh controller whose output goes to `sink`, or,
/// with `None`, nothing (the chunk fetched and kept, for [`preload`]).
#[leptos::lazy(virtual_arm)]
fn powered_up(sink: Option<EventSink>) -> Option<Box<dyn Transport>> {
    sink.map(VirtualArm::open)
}

/// Fetches the virtual arm's chunk now, so that a Connect finds it.
pub async fn preload() {
    let _ = powered_up(None).await;
}

/// The virtual arm as the link's transport, before and after its chunk arrives.
struct Deferred {
    arm: Rc<RefCell<Option<Box<dyn Transport>>>>,
    /// What was sent before the arm was there, handed on when it is.
    early: Rc<RefCell<Vec<u8>>>,
    closed: Rc<Cell<bool>>,
}

/// A virtual arm powering up as soon as its chunk is in (at once when it already is).
#[must_use]
pub fn open_deferred(sink: EventSink) -> Box<dyn Transport> {
    let arm = Rc::new(RefCell::new(None::<Box<dyn Transport>>));
    let early = Rc::new(RefCell::new(Vec::new()));
    let closed = Rc::new(Cell::new(false));
    let (a, e, c) = (arm.clone(), early.clone(), closed.clone());
    wasm_bindgen_futures::spawn_local(async move {
        let Some(t) = powered_up(Some(sink)).await else {
            return;
        };
        if c.get() {
            t.close();
            return;
        }
        let queued = core::mem::take(&mut *e.borrow_mut());
        if !queued.is_empty() {
            t.send(&queued);
        }
        *a.borrow_mut() = Some(t);
    });
    Box::new(Deferred { arm, early, closed })
}

impl Transport for Deferred {
    fn send(&self, bytes: &[u8]) {
        if self.closed.get() {
            return;
        }
        if let Some(t) = self.arm.borrow().as_ref() {
            t.send(bytes);
            return;
        }
        // The link repeats its hello until answered: past the cap, older bytes add nothing.
        let mut early = self.early.borrow_mut();
        if early.len() + bytes.len() <= EARLY_BYTES {
            early.extend_from_slice(bytes);
        }
    }

    fn close(&self) {
        self.closed.set(true);
        if let Some(t) = self.arm.borrow_mut().take() {
            t.close();
        }
    }
}

impl Transport for VirtualArm {
    fn send(&self, bytes: &[u8]) {
        if self.timer.borrow().is_none() {
            return;
        }
        self.controller.borrow_mut().receive(bytes);
        // The chip writes replies the moment they are queued; here they go out once the current
        // task is done, so the link never hears back while it is still sending.
        let (controller, sink) = (self.controller.clone(), self.sink.clone());
        wasm_bindgen_futures::spawn_local(async move { flush(&controller, &sink) });
    }

    fn close(&self) {
        self.timer.borrow_mut().take();
    }
}
