//! The 3D view: a canvas the [`crate::render`] module draws on, the camera controls, and the
//! animation loop that moves the arm there with ik-core's motion code.
//!
//! The loop and the renderer live outside the reactive graph, in one `Rc<RefCell<Live>>`: effects
//! push the latest target and pose into it, `requestAnimationFrame` ticks the motion and redraws
//! only when something changed, and the component's cleanup stops the loop.

use std::cell::RefCell;
use std::collections::VecDeque;
use std::rc::Rc;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use ik_core::Arm;
use leptos::html::Canvas;
use leptos::prelude::*;

use crate::maps::{self, Envelope};
use crate::render::{Camera, EnvelopeDot, View, axis_labels};
use crate::state::{Animator, Readout, Request, fixed, joints_from_sliders};

/// Whether the target form or the joint sliders drive the arm.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Drive {
    /// Target X, Y, Z solved by ik-core.
    Target,
    /// The four joint sliders, straight into forward kinematics.
    Joints,
}

/// Tip positions kept for the trail.
const TRAIL: usize = 160;
/// A press that moves less than this (CSS px) is a click, not a drag.
const CLICK_SLOP: f64 = 4.0;

/// State the animation loop owns.
struct Live {
    #[cfg(target_arch = "wasm32")]
    renderer: Option<crate::render::Renderer>,
    /// The arm being drawn (the arm panel's, kept current by an effect).
    arm: Arm,
    camera: Camera,
    animator: Animator,
    target: Option<[f32; 3]>,
    reachable: bool,
    /// The pose the connected device reports, if any (its ghost arm).
    device: Option<ik_core::Joints>,
    trail: VecDeque<[f32; 3]>,
    /// The envelope's rim dots; empty while hidden.
    envelope: Rc<[EnvelopeDot]>,
    dirty: bool,
    /// Whether the arm has been put on a first pose (it jumps there; later poses animate).
    placed: bool,
    last_ms: f64,
    /// Active pointers: id → last position (CSS px).
    pointers: Vec<(i32, f64, f64)>,
    /// Total movement since the first pointer went down (px).
    travel: f64,
    #[cfg(target_arch = "wasm32")]
    first_frame_ms: Option<f64>,
    /// Frames drawn, and the time their callbacks spent (ms).
    #[cfg(target_arch = "wasm32")]
    frames: u64,
    #[cfg(target_arch = "wasm32")]
    frame_script_ms: f64,
    /// The overlay holding the axis numbers, one span per [`axis_labels`] entry, in order.
    #[cfg(target_arch = "wasm32")]
    labels: Option<web_sys::Element>,
    /// Where the renderer reports its backend and why it could not start.
    report: (WriteSignal<String>, WriteSignal<Option<String>>),
}

/// The write halves the view needs for a click on the table.
#[derive(Clone, Copy)]
pub struct PickSetters {
    /// Target x text (cm).
    pub x: WriteSignal<String>,
    /// Target y text (cm).
    pub y: WriteSignal<String>,
    /// Target z text (cm), for an alt- or ctrl-click.
    pub z: WriteSignal<String>,
}

/// The 3D view with its toolbar.
#[component]
pub fn Viewport(
    /// The arm being drawn.
    #[prop(into)]
    arm: ReadSignal<Arm>,
    /// The parsed form.
    #[prop(into)]
    request: Signal<Request>,
    /// The solved readout.
    #[prop(into)]
    readout: Signal<Readout>,
    /// Target or joint mode.
    #[prop(into)]
    drive: Signal<Drive>,
    /// The joint sliders (°).
    #[prop(into)]
    joint_deg: Signal<[f32; 4]>,
    /// Where a click on the table writes.
    pick: PickSetters,
) -> impl IntoView {
    let canvas_ref = NodeRef::<Canvas>::new();
    let labels_ref = NodeRef::<leptos::html::Div>::new();
    let (backend, set_backend) = signal(String::from("starting…"));
    let (problem, set_problem) = signal(None::<String>);
    let opening = arm.get_untracked();
    let live = Rc::new(RefCell::new(Live {
        #[cfg(target_arch = "wasm32")]
        renderer: None,
        arm: opening,
        camera: Camera::preset(View::Home),
        animator: Animator::new(opening.home_pose()),
        target: None,
        reachable: true,
        device: None,
        trail: VecDeque::new(),
        envelope: Rc::from([]),
        dirty: true,
        placed: false,
        last_ms: now_ms(),
        pointers: Vec::new(),
        travel: 0.0,
        #[cfg(target_arch = "wasm32")]
        first_frame_ms: None,
        #[cfg(target_arch = "wasm32")]
        labels: None,
        #[cfg(target_arch = "wasm32")]
        frames: 0,
        #[cfg(target_arch = "wasm32")]
        frame_script_ms: 0.0,
        report: (set_backend, set_problem),
    }));

    // The device's reported pose (the hardware link's context), drawn as a ghost arm.
    if let Some(crate::ui::connection::DeviceLink(link)) = use_context() {
        let live = Rc::clone(&live);
        Effect::new(move |_| {
            let device = link.with(|v| v.device_joints()).map(|j| {
                let rad = j.map(ik_core::proto::config::cdeg_to_rad);
                ik_core::Joints::new(rad[0], rad[1], rad[2], rad[3])
            });
            let mut l = live.borrow_mut();
            if l.device != device {
                l.device = device;
                l.dirty = true;
            }
        });
    }

    // The envelope's point cloud: recomputed when the arm or the pitch policy changes, dropped
    // when hidden.
    let (show_envelope, set_show_envelope) = signal(true);
    let (envelope_info, set_envelope_info) = signal((0usize, 0.0f64));
    {
        let live = Rc::clone(&live);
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
            let mut l = live.borrow_mut();
            l.envelope = dots;
            l.dirty = true;
        });
    }

    // The arm (edited in the arm panel), the target marker and the motion goal follow the form.
    {
        let live = Rc::clone(&live);
        Effect::new(move |_| {
            let drive = drive.get();
            let r = request.get();
            let readout = readout.get();
            let next = arm.get();
            let mut l = live.borrow_mut();
            if l.arm != next {
                // Drawn at once; the old arm's trail goes with it.
                l.arm = next;
                l.trail.clear();
            }
            match drive {
                Drive::Target => {
                    l.target = [r.x, r.y, r.z]
                        .iter()
                        .all(|v| v.is_finite())
                        .then_some([r.x, r.y, r.z]);
                    l.reachable = readout.is_reachable();
                    // Unreachable: the arm stays where it is (the readout's pose is the old one).
                    if let (Some(pose), true) = (readout.pose, readout.is_reachable()) {
                        if l.placed {
                            l.animator.aim(&pose.joints());
                        } else {
                            // The page opens with the arm already on its first target.
                            l.animator.jump(&pose.joints());
                            l.placed = true;
                        }
                    }
                }
                Drive::Joints => {
                    l.target = None;
                    let joints = joints_from_sliders(&next, joint_deg.get());
                    l.animator.jump(&joints);
                    l.placed = true;
                    l.trail.clear();
                }
            }
            l.dirty = true;
        });
    }

    // The loop: started once the canvas exists, stopped on cleanup.
    let alive = Arc::new(AtomicBool::new(true));
    {
        let live = Rc::clone(&live);
        let alive = Arc::clone(&alive);
        Effect::new(move |started: Option<bool>| {
            if started == Some(true) {
                return true;
            }
            let Some(canvas) = canvas_ref.get() else {
                return false;
            };
            #[cfg(target_arch = "wasm32")]
            {
                live.borrow_mut().labels = labels_ref.get().map(Into::into);
            }
            start_renderer(&live, &canvas);
            schedule(Rc::clone(&live), canvas, Arc::clone(&alive));
            true
        });
    }
    on_cleanup(move || alive.store(false, Ordering::Relaxed));

    let camera_to = {
        let live = Rc::clone(&live);
        move |view: View| {
            let mut l = live.borrow_mut();
            l.camera = Camera::preset(view);
            l.dirty = true;
        }
    };
    let preset = move |view: View, label: &'static str, id: &'static str| {
        let camera_to = camera_to.clone();
        view! {
            <button type="button" id=id class="view-button" on:click=move |_| camera_to(view)>
                {label}
            </button>
        }
    };

    let on_down = {
        let live = Rc::clone(&live);
        move |ev: leptos::ev::PointerEvent| {
            let mut l = live.borrow_mut();
            if l.pointers.is_empty() {
                l.travel = 0.0;
            }
            l.pointers.push((
                ev.pointer_id(),
                f64::from(ev.offset_x()),
                f64::from(ev.offset_y()),
            ));
            if let Some(c) = canvas_ref.get_untracked() {
                let _ = c.set_pointer_capture(ev.pointer_id());
            }
        }
    };
    let on_move = {
        let live = Rc::clone(&live);
        move |ev: leptos::ev::PointerEvent| {
            let mut l = live.borrow_mut();
            let (x, y) = (f64::from(ev.offset_x()), f64::from(ev.offset_y()));
            let Some(i) = l.pointers.iter().position(|p| p.0 == ev.pointer_id()) else {
                return;
            };
            let (_, px, py) = l.pointers[i];
            let (dx, dy) = (x - px, y - py);
            l.travel += dx.hypot(dy);
            if l.pointers.len() == 2 {
                // Pinch: the change in finger spacing zooms.
                let o = l.pointers[1 - i];
                let before = (px - o.1).hypot(py - o.2);
                let after = (x - o.1).hypot(y - o.2);
                if before > 1.0 && after > 1.0 {
                    l.camera.zoom((before / after) as f32);
                }
            } else if ev.shift_key() || ev.buttons() & 2 != 0 {
                l.camera.pan(-dx as f32 * 0.0015, dy as f32 * 0.0015);
            } else {
                l.camera.orbit(-dx as f32 * 0.008, dy as f32 * 0.008);
            }
            l.pointers[i] = (ev.pointer_id(), x, y);
            l.dirty = true;
        }
    };
    let on_up = {
        let live = Rc::clone(&live);
        move |ev: leptos::ev::PointerEvent| {
            let mut l = live.borrow_mut();
            let was_single = l.pointers.len() == 1;
            l.pointers.retain(|p| p.0 != ev.pointer_id());
            if !(was_single && l.travel < CLICK_SLOP && drive.get_untracked() == Drive::Target) {
                return;
            }
            let Some(c) = canvas_ref.get_untracked() else {
                return;
            };
            let (w, h) = (f64::from(c.client_width()), f64::from(c.client_height()));
            if w < 1.0 || h < 1.0 {
                return;
            }
            let ndc = [
                (2.0 * f64::from(ev.offset_x()) / w - 1.0) as f32,
                (1.0 - 2.0 * f64::from(ev.offset_y()) / h) as f32,
            ];
            let aspect = (w / h) as f32;
            let r = request.get_untracked();
            if ev.alt_key() || ev.ctrl_key() {
                // Height: on the vertical plane through the base and the target, X and Y kept.
                let yaw = if r.x.is_finite() && r.y.is_finite() {
                    r.y.atan2(r.x)
                } else {
                    0.0
                };
                if let Some(hit) = l.camera.pick_on_vertical(ndc, aspect, yaw) {
                    drop(l);
                    pick.z.set(fixed(hit[2], 1));
                }
                return;
            }
            let z = if r.z.is_finite() { r.z } else { 0.0 };
            if let Some(hit) = l.camera.pick_on_plane(ndc, aspect, z) {
                drop(l);
                // A millimetre is as fine as a click can aim.
                pick.x.set(fixed(hit[0], 1));
                pick.y.set(fixed(hit[1], 1));
            }
        }
    };
    let on_cancel = {
        let live = Rc::clone(&live);
        move |ev: leptos::ev::PointerEvent| {
            live.borrow_mut()
                .pointers
                .retain(|p| p.0 != ev.pointer_id());
        }
    };
    let on_wheel = {
        let live = Rc::clone(&live);
        move |ev: leptos::ev::WheelEvent| {
            ev.prevent_default();
            let mut l = live.borrow_mut();
            l.camera.zoom((ev.delta_y() * 0.0015).exp() as f32);
            l.dirty = true;
        }
    };
    let on_key = {
        let live = Rc::clone(&live);
        move |ev: leptos::ev::KeyboardEvent| {
            let mut l = live.borrow_mut();
            let step = 0.08;
            match ev.key().as_str() {
                "ArrowLeft" => l.camera.orbit(step, 0.0),
                "ArrowRight" => l.camera.orbit(-step, 0.0),
                "ArrowUp" => l.camera.orbit(0.0, step),
                "ArrowDown" => l.camera.orbit(0.0, -step),
                "+" | "=" => l.camera.zoom(0.9),
                "-" | "_" => l.camera.zoom(1.0 / 0.9),
                "0" | "Home" => l.camera = Camera::preset(View::Home),
                _ => return,
            }
            ev.prevent_default();
            l.dirty = true;
        }
    };

    view! {
        <div class="viewport">
            <canvas
                node_ref=canvas_ref
                id="scene"
                tabindex="0"
                role="img"
                aria-label="The arm in 3D. Drag or use the arrow keys to turn the view, scroll or press + and − to zoom, shift-drag to pan; click the table to move the target there, alt-click to set its height."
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
                {move || problem.get().unwrap_or_default()}
            </p>
            <div class="viewport-bar">
                <span class="backend-chip">
                    "Graphics: " <strong id="backend">{backend}</strong>
                </span>
                <span class="scene-key">
                    "Grid: 1 cm squares, 10 cm lines. "
                    <span class="key-x">"Red: +X, forward"</span>
                    ", "
                    <span class="key-y">"green: +Y, left"</span>
                    ". Green ball: target reached; red: out of reach. Dots: the rim of everything the tip can reach with this pitch policy, coloured like the maps (cm per degree of servo error)."
                </span>
                <label
                    class="envelope-toggle"
                    id="envelope-toggle"
                    data-dots=move || envelope_info.get().0.to_string()
                    data-ms=move || format!("{:.1}", envelope_info.get().1)
                    title="Dots on the rim of everything the tip can reach with the current pitch policy, drawn at 10 base angles across the base's range; coloured like the heatmap (cm of tip error per degree of servo error)."
                >
                    <input
                        type="checkbox"
                        id="show-envelope"
                        prop:checked=move || show_envelope.get()
                        on:change=move |ev| set_show_envelope.set(event_target_checked(&ev))
                    />
                    " Reachable envelope"
                </label>
                <span class="view-buttons" role="group" aria-label="Camera">
                    {preset(View::Home, "Reset view", "view-reset")}
                    {preset(View::Front, "Front", "view-front")}
                    {preset(View::Side, "Side", "view-side")}
                    {preset(View::Top, "Top", "view-top")}
                </span>
            </div>
        </div>
    }
}

fn now_ms() -> f64 {
    window().performance().map_or(0.0, |p| p.now())
}

#[cfg(target_arch = "wasm32")]
fn start_renderer(live: &Rc<RefCell<Live>>, canvas: &web_sys::HtmlCanvasElement) {
    use crate::render::Renderer;
    let (set_backend, set_problem) = live.borrow().report;
    let live = Rc::clone(live);
    let canvas = canvas.clone();
    leptos::task::spawn_local(async move {
        match Renderer::new(canvas).await {
            Ok(renderer) => {
                set_backend.set(renderer.backend().name().to_owned());
                let mut l = live.borrow_mut();
                l.renderer = Some(renderer);
                l.dirty = true;
            }
            Err(error) => {
                set_backend.set("none".to_owned());
                set_problem.set(Some(format!(
                    "No 3D view: {error}. The numbers and the workspace maps still work."
                )));
            }
        }
    });
}

#[cfg(not(target_arch = "wasm32"))]
fn start_renderer(live: &Rc<RefCell<Live>>, _: &web_sys::HtmlCanvasElement) {
    live.borrow().report.0.set("none".to_owned());
}

/// Runs [`frame`] on every animation frame until `alive` is cleared.
fn schedule(live: Rc<RefCell<Live>>, canvas: web_sys::HtmlCanvasElement, alive: Arc<AtomicBool>) {
    let _ = request_animation_frame_with_handle(move || {
        if !alive.load(Ordering::Relaxed) {
            return;
        }
        let lost = frame(&mut live.borrow_mut(), &canvas);
        if lost {
            start_renderer(&live, &canvas);
        }
        schedule(live, canvas, alive);
    });
}

/// One animation frame: tick the motion, then redraw if anything changed. Returns whether the
/// graphics device was lost (the caller then starts a new renderer).
fn frame(l: &mut Live, canvas: &web_sys::HtmlCanvasElement) -> bool {
    let now = now_ms();
    let seconds = ((now - l.last_ms) / 1000.0) as f32;
    l.last_ms = now;
    let was_moving = !l.animator.is_settled();
    if l.animator.advance(seconds) {
        let tip = l.arm.tip(&l.animator.joints());
        let far = l
            .trail
            .back()
            .is_none_or(|p| (0..3).map(|k| (p[k] - tip[k]).powi(2)).sum::<f32>() > 0.04);
        if far {
            if l.trail.len() == TRAIL {
                l.trail.pop_front();
            }
            l.trail.push_back(tip);
        }
        l.dirty = true;
    }
    let moving = !l.animator.is_settled();
    if moving != was_moving || l.dirty {
        let _ = canvas.set_attribute("data-moving", if moving { "true" } else { "false" });
    }
    draw(l, canvas, now)
}

#[cfg(target_arch = "wasm32")]
fn draw(l: &mut Live, canvas: &web_sys::HtmlCanvasElement, now: f64) -> bool {
    if l.renderer
        .as_ref()
        .is_some_and(crate::render::Renderer::is_lost)
    {
        // The device is gone: drop it; the caller starts a new renderer on the same canvas.
        l.renderer = None;
        l.dirty = true;
        return true;
    }
    let Some(renderer) = l.renderer.as_mut() else {
        return false;
    };
    let scale = window().device_pixel_ratio().min(2.0);
    let (w, h) = (
        f64::from(canvas.client_width()),
        f64::from(canvas.client_height()),
    );
    let before = (canvas.width(), canvas.height());
    renderer.resize(w, h, scale);
    if before != (canvas.width(), canvas.height()) {
        l.dirty = true;
    }
    if !l.dirty {
        return false;
    }
    let joints = l.animator.joints();
    let arm = l.arm;
    let scene = crate::render::Scene {
        chain: arm.forward(&joints),
        wrist_roll: arm.wrist_roll,
        gripper_open: 1.0,
        target: l.target,
        reachable: l.reachable,
        ghost: (!l.animator.is_settled()).then(|| arm.forward(&l.animator.goal())),
        device: l.device.map(|j| arm.forward(&j)),
        trail: l.trail.iter().copied().collect(),
        envelope: l.envelope.clone(),
        camera: l.camera,
    };
    renderer.render(&scene);
    if let Some(labels) = &l.labels {
        place_labels(labels, &l.camera, w, h);
    }
    l.dirty = false;
    if l.first_frame_ms.is_none() {
        l.first_frame_ms = Some(now);
        let _ = canvas.set_attribute("data-first-frame-ms", &format!("{now:.0}"));
    }
    // Frames drawn, and the script time their callbacks took in all (ms, from the callback's
    // start to here): what `cargo xtask bench` reads as script time per frame.
    l.frames += 1;
    l.frame_script_ms += now_ms() - now;
    let _ = canvas.set_attribute("data-frames", &l.frames.to_string());
    let _ = canvas.set_attribute("data-frame-script-ms", &format!("{:.3}", l.frame_script_ms));
    false
}

/// Moves each axis number over the point it names (CSS px), hiding those off the view.
#[cfg(target_arch = "wasm32")]
fn place_labels(labels: &web_sys::Element, camera: &Camera, width: f64, height: f64) {
    if width < 1.0 || height < 1.0 {
        return;
    }
    let aspect = (width / height) as f32;
    let mut span = labels.first_element_child();
    for (point, _) in axis_labels() {
        let Some(el) = span else {
            return;
        };
        match camera.to_viewport(point, aspect) {
            Some([x, y]) if x.abs() <= 1.0 && y.abs() <= 1.0 => {
                let px = (f64::from(x) + 1.0) * 0.5 * width;
                let py = (1.0 - f64::from(y)) * 0.5 * height;
                let _ = el.set_attribute(
                    "style",
                    &format!("transform: translate({px:.1}px, {py:.1}px) translate(-50%, -50%)"),
                );
                let _ = el.remove_attribute("hidden");
            }
            _ => {
                let _ = el.set_attribute("hidden", "");
            }
        }
        span = el.next_element_sibling();
    }
}

#[cfg(not(target_arch = "wasm32"))]
fn draw(l: &mut Live, _: &web_sys::HtmlCanvasElement, _: f64) -> bool {
    l.dirty = false;
    false
}
