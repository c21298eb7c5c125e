//! The Connection panel: pick a device (the in-page virtual arm, or a USB serial port), connect,
//! and read what the arm reports back.
//!
//! The device-reported pose is published for the rest of the page as a [`DeviceLink`] context
//! (a read-only [`LinkView`] signal): the 3D view draws its ghost arm from it.
//!
//! The virtual arm follows the arm panel: it is sent the page's arm as its configuration
//! (lengths, limits, calibration, home) when it answers, and every change after. A USB device
//! keeps the configuration in its flash; the page changes it only through the set-up wizard
//! ([`setup`]), and writes it to the flash only when asked to.

mod setup;

use ik_core::proto::config::{DEFAULT_MAX_SPEED_DPS, pose_to_wire};
use ik_core::proto::{Chip, DeviceConfig, State, WireJoints};
use leptos::prelude::*;

use super::DASH;
use super::context::{PageArm, PageReadout, ProgramPose};
use crate::arm_edit::short;
use crate::i18n::{number, t, t_with, with_active};
use crate::link::serial::{self, WebSerial, no_web_serial};
use crate::link::virtual_arm;
use crate::link::{Link, LinkPhase, LinkView};

/// The baud rates offered; the firmware's UART0 runs at the first.
pub const BAUD_RATES: [u32; 6] = [115_200, 230_400, 460_800, 921_600, 57_600, 9_600];

/// What the device reports, for any component: `use_context::<DeviceLink>()`.
#[derive(Clone, Copy)]
pub struct DeviceLink(pub ReadSignal<LinkView>);

/// Whether a firmware install holds a serial port (the install section writes it): Connect
/// waits meanwhile, as Install waits for a session.
#[derive(Clone, Copy)]
pub struct Installing(pub RwSignal<bool>);

/// The way to change a USB arm's settings, for the panels that do (the set-up wizard, the lab's
/// calibration): while `config` holds one, the link keeps the device at it; `store` asks the
/// link to write the settings in force to the flash and read them back (the outcome arrives in
/// [`LinkView::stored`]). One at a time: whoever sets `config` clears it when done.
#[derive(Clone, Copy)]
pub struct DeviceSettings {
    /// The configuration to keep a USB arm at; `None`: what it has.
    pub config: RwSignal<Option<DeviceConfig>>,
    /// Notified to store the settings in force.
    pub store: Trigger,
}

/// What the Programs panel asks of the connected arm (virtual or USB); the connection forwards
/// it to the link and clears it.
#[derive(Clone, Debug, PartialEq)]
pub enum ProgramRequest {
    /// Store this program in the arm's flash.
    Upload(Box<ik_core::program::stored::StoredProgram>),
    /// Run the stored program.
    Run,
    /// Say what is stored.
    Query,
}

/// The Programs panel's way to the arm's stored program: set a request; the outcome arrives in
/// [`LinkView::program_event`] and [`LinkView::program`].
#[derive(Clone, Copy)]
pub struct DeviceProgram(pub RwSignal<Option<ProgramRequest>>);

/// Makes the link's signal and provides it as [`DeviceLink`], and [`Installing`],
/// [`DeviceSettings`] and the Programs panel's [`ProgramPose`] (what the link streams instead of
/// the target's pose while it holds one); call once, in the page's root.
#[must_use]
pub fn provide_device_link() -> RwSignal<LinkView> {
    let view = RwSignal::new(LinkView::default());
    provide_context(DeviceLink(view.read_only()));
    provide_context(Installing(RwSignal::new(false)));
    provide_context(DeviceSettings {
        config: RwSignal::new(None),
        store: Trigger::new(),
    });
    provide_context(ProgramPose(RwSignal::new(None)));
    provide_context(DeviceProgram(RwSignal::new(None)));
    view
}

/// Which device the select names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Device {
    Virtual,
    Serial,
}

fn chip_name(chip: Chip) -> String {
    match chip {
        Chip::Esp32c3 => "ESP32-C3".to_owned(),
        Chip::Esp32 => "ESP32".to_owned(),
        Chip::Simulator => t("connection.chip_simulator"),
        Chip::Virtual => t("connection.chip_virtual"),
    }
}

/// The controller's state in the page's language (the firmware's own word is `State::name`).
fn state_name(state: State) -> String {
    match state {
        State::Starting => t("connection.state_starting"),
        State::Idle => t("connection.state_idle"),
        State::Moving => t("connection.state_moving"),
        State::Stopped => t("connection.state_stopped"),
        State::Holding => t("connection.state_holding"),
        State::Detached => t("connection.state_detached"),
    }
}

/// A length as [`short`] writes it (no trailing zeros), with the locale's decimal separator.
fn short_local(value: f32) -> String {
    let text = short(value);
    let decimal = with_active(|a| a.numbers.decimal);
    if decimal == '.' {
        text
    } else {
        text.replace('.', decimal.encode_utf8(&mut [0; 4]))
    }
}

/// The panel. The page's solved pose is streamed to the device while connected.
#[component]
pub fn ConnectionPanel(
    /// The link's signal (from [`provide_device_link`]).
    view: RwSignal<LinkView>,
) -> impl IntoView {
    // The page's solved pose, streamed (or the Programs panel's, while it holds one); and the
    // arm, the virtual arm's configuration.
    let PageReadout(readout) = expect_context();
    let PageArm(arm) = expect_context();
    let Installing(installing) = expect_context();
    let held = use_context::<ProgramPose>().map(|ProgramPose(h)| h);
    let wanted = Signal::derive(move || match held.and_then(|h| h.get()) {
        Some(h) => Some(pose_to_wire(h.pose)),
        None => readout.with(|r| r.pose.map(|p| pose_to_wire(p.pose))),
    });
    // The firmware's defaults for what the arm does not describe (speeds, watchdog).
    let virtual_config = Signal::derive(move || {
        let watchdog = DeviceConfig::paper().watchdog;
        Some(arm.with(|a| DeviceConfig::from_arm(a, DEFAULT_MAX_SPEED_DPS, watchdog)))
    });
    // While the set-up wizard (or the lab's calibration) writes: the configuration to keep a
    // USB arm at; and while the wizard runs, its pose.
    let settings: DeviceSettings = expect_context();
    let setup_config = settings.config;
    let setup_pose = RwSignal::new(None::<WireJoints>);
    let usb_wanted = Signal::derive(move || setup_pose.get().or_else(|| wanted.get()));
    let usb_config = Signal::from(setup_config);
    let (device, set_device) = signal(Device::Virtual);
    let (baud, set_baud) = signal(BAUD_RATES[0]);
    let link = StoredValue::new_local(None::<Link>);
    let preload_virtual = move || {
        if device.get_untracked() == Device::Virtual {
            wasm_bindgen_futures::spawn_local(virtual_arm::preload());
        }
    };
    // A virtual arm's chunk is on its way: a second click waits for it.
    let starting = StoredValue::new(false);
    let no_serial = !serial::available();

    let connect = move |_| {
        if installing.get_untracked() {
            return;
        }
        if let Some(l) = link.get_value()
            && !l.is_closed()
        {
            return;
        }
        match device.get_untracked() {
            Device::Virtual => {
                // The virtual arm's code is its own chunk: fetched first (at once when it is
                // in), so that the link's hello timeout never counts the download.
                if starting.get_value() {
                    return;
                }
                starting.set_value(true);
                view.update(|v| v.phase = LinkPhase::Connecting);
                wasm_bindgen_futures::spawn_local(async move {
                    virtual_arm::preload().await;
                    starting.set_value(false);
                    link.set_value(Some(Link::start(
                        view,
                        wanted,
                        virtual_config,
                        virtual_arm::open_deferred,
                    )));
                });
            }
            Device::Serial => {
                // The chooser must be asked for inside the click itself.
                let chooser = match serial::request_port() {
                    Ok(c) => c,
                    Err(message) => {
                        view.update(|v| v.message = Some(message));
                        return;
                    }
                };
                view.update(|v| {
                    v.phase = LinkPhase::Connecting;
                    v.message = None;
                });
                let baud = baud.get_untracked();
                wasm_bindgen_futures::spawn_local(async move {
                    let port = match serial::open(chooser, baud).await {
                        Ok(p) => p,
                        Err(message) => {
                            view.update(|v| {
                                v.phase = LinkPhase::Off;
                                v.message = Some(message);
                            });
                            return;
                        }
                    };
                    let mut failed = None;
                    let l = Link::start(view, usb_wanted, usb_config, |sink| {
                        WebSerial::start(port, sink).unwrap_or_else(|e| {
                            failed = Some(e);
                            Box::new(Closed)
                        })
                    });
                    if let Some(message) = failed {
                        l.close();
                        view.update(|v| v.message = Some(message));
                    }
                    link.set_value(Some(l));
                });
            }
        }
    };
    let disconnect = move |_| {
        if let Some(l) = link.get_value() {
            l.close();
        }
    };
    let store = Callback::new(move |()| settings.store.notify());
    // Whoever asks (the wizard, the lab), the link stores; not on the first run.
    Effect::new(move |first: Option<()>| {
        settings.store.track();
        if first.is_some()
            && let Some(l) = link.get_value()
        {
            l.store_config();
        }
    });
    // The Programs panel's requests, to whichever arm is connected.
    let DeviceProgram(program_request) = expect_context();
    Effect::new(move || {
        let Some(request) = program_request.get() else {
            return;
        };
        program_request.set(None);
        let Some(l) = link.get_value().filter(|l| !l.is_closed()) else {
            return;
        };
        match request {
            ProgramRequest::Upload(p) => l.upload_program(*p),
            ProgramRequest::Run => l.run_program(),
            ProgramRequest::Query => l.query_program(),
        }
    });
    on_cleanup(move || {
        if let Some(l) = link.get_value() {
            l.close();
        }
    });
    let connected = move || view.with(|v| v.phase == LinkPhase::Connected);
    let halted = move || view.with(|v| v.halted);
    let stop = move || {
        if let Some(l) = link.get_value() {
            l.stop();
        }
    };
    let resume = move |_| {
        if let Some(l) = link.get_value() {
            l.resume();
        }
    };
    // Escape stops a connected arm from anywhere on the page.
    let escape = window_event_listener(leptos::ev::keydown, move |ev| {
        if ev.key() == "Escape" && connected() {
            stop();
        }
    });
    on_cleanup(move || escape.remove());

    let phase = move || view.with(|v| v.phase.clone());
    let busy = move || phase() != LinkPhase::Off;
    let health = move || view.with(|v| v.health);
    let status = move || view.with(|v| v.status);
    let ms = |v: Option<f64>| v.map_or_else(|| DASH.to_owned(), |v| number(v as f32, 1));

    view! {
        <div class="connection">
            <div class="row">
                <label for="link-device">{move || t("connection.device")}</label>
                <select
                    id="link-device"
                    disabled=busy
                    on:change=move |ev| {
                        set_device
                            .set(
                                if event_target_value(&ev) == "serial" {
                                    Device::Serial
                                } else {
                                    Device::Virtual
                                },
                            )
                    }
                >
                    <option value="virtual" selected>{move || t("connection.virtual_arm")}</option>
                    <option value="serial">{move || t("connection.usb_serial")}</option>
                </select>
                <label for="link-baud">{move || t("connection.baud")}</label>
                <select
                    id="link-baud"
                    disabled=move || busy() || device.get() == Device::Virtual
                    on:change=move |ev| {
                        if let Ok(b) = event_target_value(&ev).parse() {
                            set_baud.set(b);
                        }
                    }
                >
                    {BAUD_RATES
                        .iter()
                        .map(|b| view! { <option value=b.to_string()>{b.to_string()}</option> })
                        .collect_view()}
                </select>
            </div>
            <div class="row">
                <button
                    id="link-connect"
                    type="button"
                    disabled=move || busy() || installing.get()
                    on:click=connect
                    // The pointer on the button, or the focus: the virtual arm's chunk is fetched
                    // ahead of the click.
                    on:pointerenter=move |_| preload_virtual()
                    on:focus=move |_| preload_virtual()
                >
                    {move || t("connection.connect")}
                </button>
                <button
                    id="link-disconnect"
                    type="button"
                    disabled=move || !busy()
                    on:click=disconnect
                >
                    {move || t("connection.disconnect")}
                </button>
                <span id="link-phase" data-phase=move || match phase() {
                    LinkPhase::Off => "off",
                    LinkPhase::Connecting => "connecting",
                    LinkPhase::Connected => "connected",
                }>
                    {move || match phase() {
                        LinkPhase::Off => t("connection.phase_off"),
                        LinkPhase::Connecting => t("connection.phase_connecting"),
                        LinkPhase::Connected => t("connection.phase_connected"),
                    }}
                </span>
            </div>
            // Always in view while an arm is connected (fixed to the window's corner).
            <div class="stop-bar" id="stop-bar" hidden=move || !connected()>
                <button
                    id="link-stop"
                    type="button"
                    class="stop-button"
                    aria-keyshortcuts="Escape"
                    on:click=move |_| stop()
                >
                    {move || t("connection.stop")}
                </button>
                <button id="link-resume" type="button" hidden=move || !halted() on:click=resume>
                    {move || t("connection.resume")}
                </button>
                <span id="link-stopped" role="status" hidden=move || !halted()>
                    {move || t("connection.stopped")}
                </span>
            </div>
            <p
                id="link-no-serial"
                class="link-note"
                hidden=move || !(no_serial && device.get() == Device::Serial)
            >
                {move || no_web_serial()}
            </p>
            <p id="link-message" class="link-message" role="status">
                {move || view.with(|v| v.message.clone()).unwrap_or_default()}
            </p>
            <dl class="link-facts">
                <dt>{move || t("connection.device")}</dt>
                <dd id="link-hello">
                    {move || {
                        view.with(|v| v.hello)
                            .map_or_else(
                                || DASH.to_owned(),
                                |h| {
                                    let version = format!(
                                        "{}.{}.{}",
                                        h.firmware[0],
                                        h.firmware[1],
                                        h.firmware[2],
                                    );
                                    let args: &[(&str, &dyn std::fmt::Display)] = &[
                                        ("version", &version),
                                        ("build", &h.build),
                                        ("chip", &chip_name(h.chip)),
                                        ("protocol", &h.protocol),
                                        ("hz", &h.tick_hz),
                                    ];
                                    t_with("connection.hello", args)
                                },
                            )
                    }}
                </dd>
                <dt>{move || t("connection.device_arm")}</dt>
                <dd id="device-arm">
                    {move || {
                        view.with(|v| v.config)
                            .map_or_else(
                                || DASH.to_owned(),
                                |c| {
                                    let a = c.to_arm();
                                    format!(
                                        "d0 {} · L1 {} · L2 {} · L3 {}",
                                        short_local(a.base_height),
                                        short_local(a.l1),
                                        short_local(a.l2),
                                        short_local(a.l3),
                                    )
                                },
                            )
                    }}
                </dd>
                <dt>{move || t("connection.state")}</dt>
                <dd id="device-state">
                    {move || status().map_or_else(|| DASH.to_owned(), |s| state_name(s.state))}
                </dd>
                <dt>{move || t("connection.round_trip")}</dt>
                <dd id="link-latency">{move || ms(health().latency_ms)}</dd>
                <dt>{move || t("connection.apply")}</dt>
                <dd id="link-apply" data-applied=move || health().applied>
                    {move || ms(health().apply_ms)}
                </dd>
                <dt>{move || t("connection.acks")}</dt>
                <dd>
                    <span id="link-acks">{move || health().acks}</span>
                    " / "
                    <span id="link-nacks">{move || health().nacks}</span>
                    " / "
                    <span id="link-dropped">{move || health().dropped}</span>
                </dd>
                <dt>{move || t("connection.frame_bytes")}</dt>
                <dd id="link-frame-bytes">
                    {move || {
                        health().set_joints_bytes.map_or_else(|| DASH.to_owned(), |n| n.to_string())
                    }}
                </dd>
                <dt>{move || t("connection.rx_errors")}</dt>
                <dd id="device-rx-errors">
                    {move || status().map_or_else(|| DASH.to_owned(), |s| s.rx_errors.to_string())}
                </dd>
            </dl>
            <table class="device-servos">
                <caption>{move || t("connection.servo_pulses")} <span class="unit-inline">"(µs)"</span></caption>
                <thead>
                    <tr>
                        {(1..=6).map(|n| view! { <th scope="col">{n}</th> }).collect_view()}
                    </tr>
                </thead>
                <tbody>
                    <tr>
                        {(0..6)
                            .map(|i| {
                                view! {
                                    <td id=format!("device-servo-{}", i + 1)>
                                        {move || {
                                            status()
                                                .map_or_else(
                                                    || DASH.to_owned(),
                                                    |s| s.pulses_us[i].to_string(),
                                                )
                                        }}
                                    </td>
                                }
                            })
                            .collect_view()}
                    </tr>
                </tbody>
            </table>
            <setup::SetupPanel view=view config=setup_config pose=setup_pose store=store />
        </div>
    }
}

/// Stands in for a transport that failed to start.
struct Closed;

impl crate::link::Transport for Closed {
    fn send(&self, _: &[u8]) {}
    fn close(&self) {}
}
