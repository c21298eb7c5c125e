//! The jog pad: buttons, and while "Jog with keys" is on, the keyboard (with the focus on the 3D
//! view, this panel or nowhere in particular; never while typing in a box) and a gamepad. A key
//! pressed moves one step; held, it moves on at a safe speed; a move that would leave the
//! workspace stops at its edge with the reason ([`crate::programs::jog`]).

use std::cell::RefCell;
use std::rc::Rc;
use std::time::Duration;

use ik_core::Joint;
use ik_core::motion::TICK_HZ;
use leptos::prelude::*;
use send_wrapper::SendWrapper;
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::Closure;

use super::super::context::Held;
use super::Programs;
use crate::i18n::{t, t_with};
use crate::link::now_ms;
use crate::programs::jog::{
    self, Axis, HOLD_DELAY_S, STEPS, Space, gamepad_axes, held_amount, joint_name, key_axis,
    key_joint,
};
use crate::programs::{number_list, plain_number};

/// A key held down: what it jogs, which way, and since when (ms).
#[derive(Clone, Copy, Debug)]
struct HeldKey {
    key: &'static str,
    axis: Axis,
    sign: f32,
    since_ms: f64,
}

/// The keys the jog listens for, as `'static` names.
const KEYS: [&str; 10] = [
    "ArrowUp",
    "ArrowDown",
    "ArrowLeft",
    "ArrowRight",
    "PageUp",
    "PageDown",
    "[",
    "]",
    ",",
    ".",
];

/// The pad.
#[component]
pub(super) fn JogPad(programs: Programs) -> impl IntoView {
    let armed = RwSignal::new(false);
    let space = RwSignal::new(Space::Cartesian);
    let joint = RwSignal::new(Joint::Base);
    let step = RwSignal::new(2usize);
    let reason = RwSignal::new(None::<String>);
    let pad = RwSignal::new(None::<String>);
    let keys: Rc<RefCell<Vec<HeldKey>>> = Rc::new(RefCell::new(Vec::new()));

    // One jog from the pose the arm holds. A plan is dropped first (the jog takes the arm; the
    // next Play plans afresh from where the jog left it, through the slow safe start).
    // `fresh`: a press or a click (which clears an old reason); held moves only add one.
    let go = move |axis: Axis, amount: f32, fresh: bool| {
        if programs.player.with_value(Option::is_some) {
            programs.forget_plan();
        }
        let arm = programs.arm.get_untracked();
        let from = programs.current();
        let j = jog::jog(&arm, &from, axis, amount);
        if j.moved {
            programs.held.set(Some(Held {
                pose: j.pose,
                playback: false,
            }));
        }
        if (fresh || j.stopped.is_some()) && reason.get_untracked() != j.stopped {
            reason.set(j.stopped);
        }
    };
    let step_of = move |axis: Axis| {
        let (cm, deg) = STEPS[step.get_untracked()];
        if axis.is_length() { cm } else { deg }
    };

    // Keys, caught before the 3D view's own (which turn the camera) while the jog is on.
    {
        let keys_up = Rc::clone(&keys);
        let keys = Rc::clone(&keys);
        let down =
            Closure::<dyn FnMut(web_sys::KeyboardEvent)>::new(move |ev: web_sys::KeyboardEvent| {
                if !armed.get_untracked() || ev.ctrl_key() || ev.meta_key() || ev.alt_key() {
                    return;
                }
                if !jog_focus(&ev) {
                    return;
                }
                let key = ev.key();
                if space.get_untracked() == Space::Joints
                    && let Some(j) = key_joint(&key)
                {
                    joint.set(j);
                    ev.prevent_default();
                    ev.stop_propagation();
                    return;
                }
                let Some(name) = KEYS.iter().copied().find(|k| *k == key) else {
                    return;
                };
                let Some((axis, sign)) =
                    key_axis(name, space.get_untracked(), joint.get_untracked())
                else {
                    return;
                };
                ev.prevent_default();
                ev.stop_propagation();
                if ev.repeat() {
                    return;
                }
                go(axis, sign * step_of(axis), true);
                let mut held = keys.borrow_mut();
                held.retain(|k| k.key != name);
                held.push(HeldKey {
                    key: name,
                    axis,
                    sign,
                    since_ms: now_ms(),
                });
            });
        let up =
            Closure::<dyn FnMut(web_sys::KeyboardEvent)>::new(move |ev: web_sys::KeyboardEvent| {
                let key = ev.key();
                keys_up.borrow_mut().retain(|k| k.key != key);
            });
        let w = window();
        let _ = w.add_event_listener_with_callback_and_bool(
            "keydown",
            down.as_ref().unchecked_ref(),
            true,
        );
        let _ = w.add_event_listener_with_callback("keyup", up.as_ref().unchecked_ref());
        let closures = SendWrapper::new((down, up));
        on_cleanup(move || {
            let (down, up) = &*closures;
            let w = window();
            let _ = w.remove_event_listener_with_callback_and_bool(
                "keydown",
                down.as_ref().unchecked_ref(),
                true,
            );
            let _ = w.remove_event_listener_with_callback("keyup", up.as_ref().unchecked_ref());
        });
    }

    // The clock: held keys and the gamepad move on at a safe speed.
    {
        let keys = Rc::clone(&keys);
        let last = Rc::new(RefCell::new(now_ms()));
        let tick = SendWrapper::new(move || {
            let now = now_ms();
            let dt = ((now - last.replace(now)) / 1000.0) as f32;
            if !armed.get_untracked() {
                keys.borrow_mut().clear();
                return;
            }
            let held: Vec<HeldKey> = keys.borrow().clone();
            for k in held {
                if (now - k.since_ms) / 1000.0 >= f64::from(HOLD_DELAY_S) {
                    let step = STEPS[step.get_untracked()];
                    go(k.axis, held_amount(k.axis, step, k.sign, dt), false);
                }
            }
            let (found, asks) = gamepad(space.get_untracked());
            if pad.get_untracked() != found {
                pad.set(found);
            }
            for (axis, share) in asks {
                let step = STEPS[step.get_untracked()];
                go(axis, held_amount(axis, step, share, dt), false);
            }
        });
        let interval =
            set_interval_with_handle(move || (*tick)(), Duration::from_secs_f32(1.0 / TICK_HZ))
                .ok();
        on_cleanup(move || {
            if let Some(i) = interval {
                i.clear();
            }
        });
    }
    // Stop (Escape, the stop bar) lets go of every held key.
    {
        let keys = SendWrapper::new(Rc::clone(&keys));
        let escape = window_event_listener(leptos::ev::keydown, move |ev| {
            if ev.key() == "Escape" {
                keys.borrow_mut().clear();
            }
        });
        on_cleanup(move || escape.remove());
    }

    // `label`: the button's words (a closure, so a change of language redraws them).
    let button = move |axis: Axis, sign: f32, label: fn() -> String, id: &'static str| {
        view! {
            <button type="button" id=id class="jog-button" on:click=move |_| go(axis, sign * step_of(axis), true)>
                {move || label()}
            </button>
        }
    };
    let tip = move || {
        let arm = programs.arm.get();
        let pose = programs.held.get().map(|h| h.pose).unwrap_or_else(|| {
            programs
                .readout
                .with(|r| r.pose.map_or(arm.home, |p| p.pose))
        });
        (arm.tip(&pose.joints), pose.to_degrees())
    };
    view! {
        <div class="jog" id="jog">
            <div class="jog-bar">
                <button
                    type="button"
                    id="jog-keys"
                    aria-pressed=move || if armed.get() { "true" } else { "false" }
                    on:click=move |_| armed.update(|a| *a = !*a)
                >
                    {move || {
                        if armed.get() { t("programs.jog_keys_on") } else { t("programs.jog_keys_off") }
                    }}
                </button>
                <label class="program-field">
                    <span>{move || t("programs.jog_space")}</span>
                    <select
                        id="jog-space"
                        on:change=move |ev| {
                            space.set(
                                if event_target_value(&ev) == "joints" {
                                    Space::Joints
                                } else {
                                    Space::Cartesian
                                },
                            )
                        }
                    >
                        <option value="cartesian">{move || t("programs.jog_space_cartesian")}</option>
                        <option value="joints">{move || t("programs.jog_space_joints")}</option>
                    </select>
                </label>
                <label class="program-field" hidden=move || space.get() != Space::Joints>
                    <span>{move || t("programs.jog_joint")}</span>
                    <select
                        id="jog-joint"
                        prop:value=move || joint.get().index().to_string()
                        on:change=move |ev| {
                            if let Some(j) = event_target_value(&ev)
                                .parse::<usize>()
                                .ok()
                                .and_then(|i| Joint::ALL.get(i).copied())
                            {
                                joint.set(j);
                            }
                        }
                    >
                        {Joint::ALL
                            .iter()
                            .map(|j| {
                                let j = *j;
                                view! {
                                    <option value=j.index().to_string()>
                                        {move || format!("{} {}", j.index() + 1, joint_name(j))}
                                    </option>
                                }
                            })
                            .collect_view()}
                    </select>
                </label>
                <label class="program-field">
                    <span>{move || t("programs.jog_step")}</span>
                    <select
                        id="jog-step"
                        on:change=move |ev| {
                            if let Ok(i) = event_target_value(&ev).parse::<usize>() {
                                step.set(i.min(STEPS.len() - 1));
                            }
                        }
                    >
                        {STEPS
                            .iter()
                            .enumerate()
                            .map(|(i, (cm, deg))| {
                                let (cm, deg) = (*cm, *deg);
                                view! {
                                    <option value=i.to_string() selected=i == 2>
                                        {move || format!("{} cm · {}°", plain_number(cm), plain_number(deg))}
                                    </option>
                                }
                            })
                            .collect_view()}
                    </select>
                </label>
            </div>
            <div class="jog-buttons" role="group" aria-label=move || t("programs.jog_label")>
                {button(Axis::X, 1.0, || "x +".to_owned(), "jog-x-plus")}
                {button(Axis::X, -1.0, || "x −".to_owned(), "jog-x-minus")}
                {button(Axis::Y, 1.0, || "y +".to_owned(), "jog-y-plus")}
                {button(Axis::Y, -1.0, || "y −".to_owned(), "jog-y-minus")}
                {button(Axis::Z, 1.0, || "z +".to_owned(), "jog-z-plus")}
                {button(Axis::Z, -1.0, || "z −".to_owned(), "jog-z-minus")}
                {button(Axis::Pitch, 1.0, || t("programs.jog_pitch_plus"), "jog-pitch-plus")}
                {button(Axis::Pitch, -1.0, || t("programs.jog_pitch_minus"), "jog-pitch-minus")}
                {button(Axis::Joint(Joint::Gripper), 1.0, || t("programs.jog_open"), "jog-grip-open")}
                {button(Axis::Joint(Joint::Gripper), -1.0, || t("programs.jog_close"), "jog-grip-close")}
            </div>
            <p
                class="jog-pose"
                id="jog-pose"
                data-x=move || format!("{:.3}", tip().0[0])
                data-y=move || format!("{:.3}", tip().0[1])
                data-z=move || format!("{:.3}", tip().0[2])
                data-gripper=move || format!("{:.2}", tip().1[5])
            >
                {move || {
                    let (at, d) = tip();
                    t_with(
                        "programs.jog_pose",
                        &[("xyz", &number_list(at, 1)), ("joints", &number_list(d, 1))],
                    )
                }}
            </p>
            <p id="jog-reason" class="jog-reason" role="status" hidden=move || reason.with(Option::is_none)>
                {move || reason.get().unwrap_or_default()}
            </p>
            <p class="link-note" id="jog-help">
                {move || t("programs.jog_help")}
                " "
                {move || {
                    let sticks = if space.get() == Space::Joints {
                        t("programs.jog_sticks_joints")
                    } else {
                        t("programs.jog_sticks_cartesian")
                    };
                    pad.get()
                        .map(|p| t_with("programs.jog_gamepad", &[("pad", &p), ("sticks", &sticks)]))
                }}
            </p>
        </div>
    }
}

/// Whether a key event is for the jog: focus on the 3D view, in this panel or on the page
/// itself, and not in a box that takes typing.
fn jog_focus(ev: &web_sys::KeyboardEvent) -> bool {
    let Some(el) = ev
        .target()
        .and_then(|t| t.dyn_into::<web_sys::Element>().ok())
    else {
        return true;
    };
    let tag = el.tag_name().to_ascii_lowercase();
    let typing = match tag.as_str() {
        "textarea" | "select" => true,
        "input" => !matches!(
            el.get_attribute("type").unwrap_or_default().as_str(),
            "button" | "checkbox" | "radio" | "submit"
        ),
        _ => el.has_attribute("contenteditable"),
    };
    if typing {
        return false;
    }
    tag == "body" || el.id() == "scene" || el.closest("#programs").ok().flatten().is_some()
}

/// The first connected gamepad's name and what its sticks and buttons ask for (the Gamepad API,
/// through `js_sys`).
fn gamepad(space: Space) -> (Option<String>, Vec<(Axis, f32)>) {
    use js_sys::{Array, Reflect};
    let get = |o: &wasm_bindgen::JsValue, k: &str| Reflect::get(o, &k.into()).ok();
    let nav = window().navigator();
    let Some(f) = get(&nav, "getGamepads").and_then(|f| f.dyn_into::<js_sys::Function>().ok())
    else {
        return (None, Vec::new());
    };
    let Ok(list) = f.call0(&nav) else {
        return (None, Vec::new());
    };
    let list = Array::from(&list);
    for pad in list.iter() {
        if pad.is_null() || pad.is_undefined() {
            continue;
        }
        if get(&pad, "connected").and_then(|c| c.as_bool()) == Some(false) {
            continue;
        }
        let name = get(&pad, "id")
            .and_then(|i| i.as_string())
            .unwrap_or_default();
        let axes: Vec<f64> = get(&pad, "axes")
            .map(|a| {
                Array::from(&a)
                    .iter()
                    .map(|v| v.as_f64().unwrap_or(0.0))
                    .collect()
            })
            .unwrap_or_default();
        let pressed: Vec<bool> = get(&pad, "buttons")
            .map(|b| {
                Array::from(&b)
                    .iter()
                    .map(|b| {
                        get(&b, "pressed")
                            .and_then(|p| p.as_bool())
                            .unwrap_or(false)
                    })
                    .collect()
            })
            .unwrap_or_default();
        return (Some(name), gamepad_axes(&axes, &pressed, space));
    }
    (None, Vec::new())
}
