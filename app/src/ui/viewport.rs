//! The 3D view: a canvas with its toolbar, over a [`Stage`] (what the view shows and how it
//! moves: `app/src/stage/`) and the [`Screen`] that draws it there.
//!
//! The stage and the screen live outside the reactive graph, each in one `Rc<RefCell<…>>`:
//! effects push the page's arm, target, pose, a program's planned path, device ghost and envelope
//! into the stage, the
//! canvas's events go to it as they come, and `requestAnimationFrame` has the screen move it on
//! and redraw only when something changed. The component's cleanup stops the loop.

use std::cell::RefCell;
use std::rc::Rc;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use ik_core::proto::config::wire_to_pose;
use leptos::html::Canvas;
use leptos::prelude::*;

use super::connection::DeviceLink;
use super::context::{
    AimTarget, Drive, PageArm, PageCamera, PageDrive, PageReadout, PageRequest, PlannedPath,
    ProgramPose, SliderAngles,
};
use crate::i18n::{t, t_with};
use crate::link::now_ms;
use crate::maps::{self, Envelope};
#[cfg(target_arch = "wasm32")]
use crate::render::RenderError as NoView;
use crate::render::{EnvelopeDot, View, axis_labels};
use crate::stage::handle::Part;
use crate::stage::{Screen, Stage};
use crate::state::Request;

/// Why there is no 3D view (only the wasm build has a renderer to fail).
#[cfg(not(target_arch = "wasm32"))]
type NoView = std::convert::Infallible;

/// The graphics backend the bar names.
#[derive(Clone, Debug, PartialEq)]
enum Graphics {
    /// The renderer is starting.
    Starting,
    /// No renderer (the note says why).
    None,
    /// The backend's own name ("WebGPU", "WebGL2").
    // Only the wasm build has a renderer to name.
    #[cfg_attr(not(target_arch = "wasm32"), allow(dead_code))]
    Named(&'static str),
}

impl Graphics {
    fn text(&self) -> String {
        match self {
            Self::Starting => t("viewport.backend_starting"),
            Self::None => t("viewport.backend_none"),
            Self::Named(name) => (*name).to_owned(),
        }
    }
}

/// What the PNG button's note says.
#[derive(Clone, Debug, PartialEq)]
enum PngNote {
    /// The picture was downloaded.
    Downloaded,
    /// There is no 3D view to take a picture of.
    NoView,
    /// The download failed: why, in words.
    Failed(String),
}

/// Where the renderer reports its backend, and why there is no 3D view when there is none.
#[derive(Clone, Copy)]
struct Report {
    backend: WriteSignal<Graphics>,
    // Only the wasm build has a renderer to fail.
    #[cfg_attr(not(target_arch = "wasm32"), allow(dead_code))]
    problem: WriteSignal<Option<NoView>>,
}

/// The 3D view with its toolbar.
#[component]
pub fn Viewport() -> impl IntoView {
    let PageArm(arm) = expect_context();
    let PageRequest(request) = expect_context();
    let PageReadout(readout) = expect_context();
    let PageDrive(drive) = expect_context();
    let SliderAngles(sliders) = expect_context();
    let aim: AimTarget = expect_context();
    let canvas_ref = NodeRef::<Canvas>::new();
    let labels_ref = NodeRef::<leptos::html::Div>::new();
    let (backend, set_backend) = signal(Graphics::Starting);
    let (problem, set_problem) = signal(None::<NoView>);
    let report = Report {
        backend: set_backend,
        problem: set_problem,
    };
    let stage = Rc::new(RefCell::new(Stage::new(arm.get_untracked())));
    // A share link reads the camera and sets it (ui/share.rs).
    if let Some(camera) = use_context::<PageCamera>() {
        camera.attach(&stage);
    }

    // The device's reported pose (the hardware link's context), drawn as a ghost arm.
    if let Some(DeviceLink(link)) = use_context() {
        let stage = Rc::clone(&stage);
        Effect::new(move |_| {
            let device = link
                .with(|v| v.device_joints())
                .map(|j| wire_to_pose(j).joints);
            stage.borrow_mut().show_device(device);
        });
    }

    // The envelope's point cloud: recomputed when the arm or the pitch policy changes, dropped
    // when hidden.
    let (show_envelope, set_show_envelope) = signal(true);
    let (envelope_info, set_envelope_info) = signal((0usize, 0.0f64));
    {
        let stage = Rc::clone(&stage);
        let pitch = Memo::new(move |_| request.with(Request::pitch_policy));
        Effect::new(move |_| {
            let pitch = pitch.get();
            let arm = arm.get();
            let dots: Rc<[EnvelopeDot]> = if show_envelope.get() {
                let start = now_ms();
                let solver = ik_core::Solver::new(&arm);
                let envelope = Envelope::compute(&solver, pitch, maps::scale_max(&arm));
                set_envelope_info.set((envelope.dots.len(), now_ms() - start));
                Rc::from(envelope.dots)
            } else {
                set_envelope_info.set((0, 0.0));
                Rc::from([])
            };
            stage.borrow_mut().show_envelope(dots);
        });
    }

    // The arm (edited in the arm panel), the target marker and the motion goal follow the form,
    // or the joint sliders in joint mode; while the Programs panel holds a pose, that.
    {
        let stage = Rc::clone(&stage);
        let held = use_context::<ProgramPose>().map(|ProgramPose(h)| h);
        Effect::new(move |_| {
            let drive = drive.get();
            let held = held.and_then(|h| h.get());
            let mut s = stage.borrow_mut();
            s.set_arm(arm.get());
            match (held, drive) {
                (Some(h), _) => s.follow_program(h.pose, h.playback),
                (None, Drive::Target) => s.follow_target(&request.get(), &readout.get()),
                (None, Drive::Joints) => s.follow_sliders(sliders.get()),
            }
        });
    }

    // A planned program's tool-tip path (the Programs panel's, sampled once per plan), drawn
    // beside the tip's trail; a new plan, or none, starts the trail afresh.
    let planned = use_context::<PlannedPath>().map(|PlannedPath(p)| p);
    if let Some(planned) = planned {
        let stage = Rc::clone(&stage);
        Effect::new(move |_| stage.borrow_mut().show_path(planned.get()));
    }
    let has_path = move || planned.is_some_and(|p| p.with(Option::is_some));

    // The screen, once made: the PNG button asks it for a picture.
    let screen_cell = StoredValue::new_local(None::<Rc<RefCell<Screen>>>);
    // The loop: started once the canvas exists, stopped on cleanup.
    let alive = Arc::new(AtomicBool::new(true));
    {
        let stage = Rc::clone(&stage);
        let alive = Arc::clone(&alive);
        Effect::new(move |started: Option<bool>| {
            if started == Some(true) {
                return true;
            }
            let Some(canvas) = canvas_ref.get() else {
                return false;
            };
            let labels = labels_ref.get().map(Into::into);
            let screen = Rc::new(RefCell::new(Screen::new(canvas, labels, now_ms())));
            screen_cell.set_value(Some(Rc::clone(&screen)));
            start_renderer(&screen, report);
            schedule(Rc::clone(&stage), screen, report, Arc::clone(&alive));
            true
        });
    }
    on_cleanup(move || alive.store(false, Ordering::Relaxed));

    // A PNG of the view as drawn, for a worksheet.
    let (png_note, set_png_note) = signal(None::<PngNote>);
    let on_png = move |_| {
        let Some(screen) = screen_cell.get_value() else {
            return;
        };
        screen.borrow_mut().capture(move |url| {
            set_png_note.set(Some(match url {
                Some(url) => match crate::ui::files::download_url("reachlab-view.png", &url) {
                    Ok(()) => PngNote::Downloaded,
                    Err(why) => PngNote::Failed(why),
                },
                None => PngNote::NoView,
            }));
        });
    };
    let preset = {
        let stage = Rc::clone(&stage);
        move |view: View, label: fn() -> String, id: &'static str| {
            let stage = Rc::clone(&stage);
            view! {
                <button
                    type="button"
                    id=id
                    class="view-button"
                    on:click=move |_| stage.borrow_mut().look_from(view)
                >
                    {move || label()}
                </button>
            }
        }
    };

    let at = |ev: &leptos::ev::PointerEvent| [f64::from(ev.offset_x()), f64::from(ev.offset_y())];
    let size = move || {
        canvas_ref.get_untracked().map_or([0.0; 2], |c| {
            [f64::from(c.client_width()), f64::from(c.client_height())]
        })
    };
    let on_down = {
        let stage = Rc::clone(&stage);
        move |ev: leptos::ev::PointerEvent| {
            let mut s = stage.borrow_mut();
            let (id, here) = (ev.pointer_id(), at(&ev));
            // Only the main button or a finger grabs the handle; the right button still pans.
            let height = ev.shift_key() || ev.alt_key();
            if ev.button() != 0 || !s.grab(id, here, size(), height) {
                s.press(id, here);
            }
            // The capture keeps the drag going outside the canvas, the handle's as the camera's.
            if let Some(c) = canvas_ref.get_untracked() {
                let _ = c.set_pointer_capture(ev.pointer_id());
                grab_shape(&c, s.is_holding().then_some("held"));
            }
        }
    };
    let on_move = {
        let stage = Rc::clone(&stage);
        move |ev: leptos::ev::PointerEvent| {
            let pick = {
                let mut s = stage.borrow_mut();
                if ev.buttons() == 0
                    && let Some(c) = canvas_ref.get_untracked()
                {
                    // Hovering: the pointer's shape says what a press here would grab.
                    let part = s.handle_under(at(&ev), size());
                    grab_shape(
                        &c,
                        part.map(|p| match p {
                            Part::Ball => "ball",
                            Part::Line => "line",
                        }),
                    );
                }
                let pan = ev.shift_key() || ev.buttons() & 2 != 0;
                s.drag(ev.pointer_id(), at(&ev), pan)
            };
            // Written with the stage let go, as a click's pick is: the boxes' change comes back
            // to it through effects, and the target solves as for a slider's input.
            if let Some(pick) = pick {
                aim.aim(pick);
            }
        }
    };
    let on_up = {
        let stage = Rc::clone(&stage);
        move |ev: leptos::ev::PointerEvent| {
            let pick = {
                let mut s = stage.borrow_mut();
                let click = s.release(ev.pointer_id());
                if let Some(c) = canvas_ref.get_untracked() {
                    grab_shape(&c, None);
                }
                if !click || drive.get_untracked() != Drive::Target {
                    return;
                }
                let height = ev.alt_key() || ev.ctrl_key();
                s.pick(at(&ev), size(), &request.get_untracked(), height)
            };
            // Written with the stage let go: the boxes' change comes back to it through effects.
            if let Some(pick) = pick {
                aim.aim(pick);
            }
        }
    };
    let on_cancel = {
        let stage = Rc::clone(&stage);
        move |ev: leptos::ev::PointerEvent| {
            stage.borrow_mut().cancel(ev.pointer_id());
            if let Some(c) = canvas_ref.get_untracked() {
                grab_shape(&c, None);
            }
        }
    };
    let on_wheel = {
        let stage = Rc::clone(&stage);
        move |ev: leptos::ev::WheelEvent| {
            ev.prevent_default();
            stage.borrow_mut().wheel(ev.delta_y());
        }
    };
    let on_key = {
        let stage = Rc::clone(&stage);
        move |ev: leptos::ev::KeyboardEvent| {
            if stage.borrow_mut().key(&ev.key()) {
                ev.prevent_default();
            }
        }
    };

    view! {
        <div class="viewport">
            <canvas
                node_ref=canvas_ref
                id="scene"
                tabindex="0"
                role="img"
                aria-label=move || t("viewport.canvas")
                on:pointerdown=on_down
                on:pointermove=on_move
                on:pointerup=on_up
                on:pointercancel=on_cancel
                on:wheel=on_wheel
                on:keydown=on_key
                on:contextmenu=|ev| ev.prevent_default()
            ></canvas>
            <div class="axis-labels" node_ref=labels_ref aria-hidden="true">
                {axis_labels()
                    .into_iter()
                    .map(|(_, text)| view! { <span class="axis-label" hidden>{text}</span> })
                    .collect_view()}
            </div>
            <p class="scene-problem" id="scene-problem" role="alert" hidden=move || problem.with(Option::is_none)>
                {move || {
                    problem
                        .with(|p| {
                            p.as_ref().map(|error| t_with("viewport.no_view", &[("error", error)]))
                        })
                        .unwrap_or_default()
                }}
            </p>
            <div class="viewport-bar">
                <span class="backend-chip">
                    {move || t("viewport.graphics")}
                    <strong id="backend">{move || backend.with(Graphics::text)}</strong>
                </span>
                <span class="scene-key">
                    {move || t("viewport.key_grid")}
                    <span class="key-x">{move || t("viewport.key_x")}</span>
                    ", "
                    <span class="key-y">{move || t("viewport.key_y")}</span>
                    {move || t("viewport.key_rest")}
                    <span class="key-path" id="path-key" hidden=move || !has_path()>
                        {move || t("viewport.key_path")}
                    </span>
                </span>
                <label
                    class="envelope-toggle"
                    id="envelope-toggle"
                    data-dots=move || envelope_info.get().0.to_string()
                    data-ms=move || format!("{:.1}", envelope_info.get().1)
                    title=move || t("viewport.envelope_title")
                >
                    <input
                        type="checkbox"
                        id="show-envelope"
                        prop:checked=move || show_envelope.get()
                        on:change=move |ev| set_show_envelope.set(event_target_checked(&ev))
                    />
                    {move || t("viewport.envelope")}
                </label>
                <span class="view-buttons" role="group" aria-label=move || t("viewport.camera")>
                    {preset(View::Home, || t("viewport.reset"), "view-reset")}
                    {preset(View::Front, || t("viewport.front"), "view-front")}
                    {preset(View::Side, || t("viewport.side"), "view-side")}
                    {preset(View::Top, || t("viewport.top"), "view-top")}
                    <button type="button" id="view-png" class="view-button" on:click=on_png>
                        {move || t("viewport.save_png")}
                    </button>
                </span>
                <span id="view-png-note" class="backend-chip" role="status">
                    {move || {
                        png_note
                            .with(|n| {
                                n.as_ref()
                                    .map(|n| match n {
                                        PngNote::Downloaded => t("viewport.png_downloaded"),
                                        PngNote::NoView => t("viewport.png_no_view"),
                                        PngNote::Failed(why) => why.clone(),
                                    })
                            })
                    }}
                </span>
            </div>
        </div>
    }
}

/// Marks the canvas with what the pointer would grab or holds (`data-grab`: `ball`, `line`,
/// `held`), for the pointer's shape in the style sheet; `None` clears it.
fn grab_shape(canvas: &web_sys::HtmlCanvasElement, part: Option<&str>) {
    // Hovering writes this on every move: leave the attribute alone when it says so already.
    if canvas.get_attribute("data-grab").as_deref() == part {
        return;
    }
    let _ = match part {
        Some(part) => canvas.set_attribute("data-grab", part),
        None => canvas.remove_attribute("data-grab"),
    };
}

/// Starts a renderer on the screen's canvas: it draws once the graphics device is up, and the
/// bar says which backend that is, or why there is no 3D view.
#[cfg(target_arch = "wasm32")]
fn start_renderer(screen: &Rc<RefCell<Screen>>, report: Report) {
    use crate::render::Renderer;
    let screen = Rc::clone(screen);
    let canvas = screen.borrow().canvas().clone();
    leptos::task::spawn_local(async move {
        match Renderer::new(canvas).await {
            Ok(renderer) => {
                report
                    .backend
                    .set(Graphics::Named(renderer.backend().name()));
                screen.borrow_mut().set_renderer(renderer);
            }
            Err(error) => {
                report.backend.set(Graphics::None);
                report.problem.set(Some(error));
            }
        }
    });
}

#[cfg(not(target_arch = "wasm32"))]
fn start_renderer(_: &Rc<RefCell<Screen>>, report: Report) {
    report.backend.set(Graphics::None);
}

/// Has the screen draw the stage on every animation frame until `alive` is cleared, starting a
/// new renderer when the graphics device is lost.
fn schedule(
    stage: Rc<RefCell<Stage>>,
    screen: Rc<RefCell<Screen>>,
    report: Report,
    alive: Arc<AtomicBool>,
) {
    let _ = request_animation_frame_with_handle(move || {
        if !alive.load(Ordering::Relaxed) {
            return;
        }
        let lost = screen.borrow_mut().frame(&mut stage.borrow_mut(), now_ms());
        if lost {
            start_renderer(&screen, report);
        }
        schedule(stage, screen, report, alive);
    });
}
