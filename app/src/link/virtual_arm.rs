//! The virtual arm: the firmware's [`Controller`] compiled into the page, speaking the same bytes
//! as the chip. Each connect powers up a fresh one (soft start included), ticked at 50 Hz by its
//! own timer, which closing clears. It powers up on the firmware's factory configuration (the
//! paper's arm); the link then sends it the arm panel's arm as set-config frames, and each change
//! after (`ui/connection.rs`), so its limits are the page's.

use std::cell::RefCell;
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
    /// Powers up a virtual arm whose output goes to `sink`.
    #[must_use]
    pub fn open(sink: EventSink) -> Box<dyn Transport> {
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
