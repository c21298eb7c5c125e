//! Joint mode: four sliders (°, within each joint's limits) that drive forward kinematics
//! directly, and the tip they put the tool at. Each has a number box; a box's text that is not a
//! number within the joint's limits is refused with the reason under it, and the joint stays.

use ik_core::Joint;
use ik_core::math::to_deg;
use leptos::prelude::*;

use super::context::PageArm;
use crate::i18n::{number, parse_number, t, t_with};
use crate::state::{NumberBox, joint_entry, joints_from_sliders};

/// Slider id per active joint, base first.
const SLIDERS: [&str; 4] = [
    "joint-slider-base",
    "joint-slider-shoulder",
    "joint-slider-elbow",
    "joint-slider-wrist-pitch",
];

/// The label of active joint `i`'s slider (base first).
fn label(i: usize) -> String {
    match i {
        0 => t("joints.base"),
        1 => t("joints.shoulder"),
        2 => t("joints.elbow"),
        _ => t("joints.wrist_pitch"),
    }
}

/// The four sliders and the forward-kinematics tip.
#[component]
pub fn JointSliders(
    /// The sliders' angles (°, base first): what they show, and where they write.
    angles: RwSignal<[f32; 4]>,
) -> impl IntoView {
    // The arm: limits for the sliders, lengths for the tip.
    let PageArm(arm) = expect_context();
    let rows = SLIDERS
        .iter()
        .enumerate()
        .map(|(i, &id)| {
            let joint = Joint::ALL[i];
            let range = move || {
                arm.with(|a| {
                    let limit = a.limits[i];
                    (to_deg(limit.min), to_deg(limit.max))
                })
            };
            // The angle the arm is at: the slider's, inside the arm's current limits (narrowing a
            // limit in the arm panel moves the joint with it). A memo, so that one joint's change
            // leaves the other boxes alone.
            let shown = Memo::new(move |_| {
                let d = angles.get()[i];
                let (lo, hi) = range();
                if lo <= hi { d.clamp(lo, hi) } else { d }
            });
            let box_ref = NodeRef::<leptos::html::Input>::new();
            // Why the box's text is not in use, while it is not.
            let (refused, set_refused) = signal(None::<String>);
            // The box follows the angle when something else changes it (its slider, the arm,
            // switching to joint mode), never after its own typing, which would eat a "-" or a
            // "3." being typed. Whatever it then shows is in use, so no reason stays under it.
            let typed = StoredValue::new(false);
            Effect::new(move |_| {
                // In the page's number style, which the box reads back (a change of language
                // rewrites it).
                let text = number(shown.get(), 1);
                if typed.get_value() {
                    typed.set_value(false);
                } else {
                    if let Some(input) = box_ref.get() {
                        input.set_value(&text);
                    }
                    set_refused.set(None);
                }
            });
            let on_box = move |ev| {
                let text = event_target_value(&ev);
                match arm.with(|a| joint_entry(a, joint, &text)) {
                    Ok(v) => {
                        set_refused.set(None);
                        if v != shown.get_untracked() {
                            typed.set_value(true);
                            angles.update(|d| d[i] = v);
                        }
                    }
                    Err(why) => {
                        set_refused.set(Some(
                            why.message(NumberBox::Joint(joint), shown.get_untracked()),
                        ));
                    }
                }
            };
            // A slider cannot leave its own ends; they are the limits rounded to 0.1°, so its
            // value is only brought inside them.
            let on_slider = move |ev| {
                let v = parse_number(&event_target_value(&ev));
                let (lo, hi) = range();
                if v.is_finite() && lo <= hi {
                    let v = v.clamp(lo, hi);
                    angles.update(|d| d[i] = v);
                    // Also when the angle did not change: the box may hold a refused text.
                    if let Some(input) = box_ref.get_untracked() {
                        input.set_value(&number(v, 1));
                    }
                    set_refused.set(None);
                }
            };
            let error_id = format!("{id}-box-error");
            view! {
                <div class="field has-slider">
                    <label for=id>{move || label(i)}</label>
                    <input
                        node_ref=box_ref
                        id=format!("{id}-box")
                        type="text"
                        inputmode="decimal"
                        step="1"
                        min=move || format!("{:.0}", range().0)
                        max=move || format!("{:.0}", range().1)
                        aria-label=move || t_with("joints.box", &[("label", &label(i))])
                        aria-invalid=move || {
                            if refused.with(Option::is_some) { "true" } else { "false" }
                        }
                        aria-describedby=error_id.clone()
                        value=number(shown.get_untracked(), 1)
                        on:input=on_box
                    />
                    <input
                        id=id
                        class="slider"
                        type="range"
                        step="0.5"
                        min=move || format!("{:.1}", range().0)
                        max=move || format!("{:.1}", range().1)
                        prop:value=move || shown.get().to_string()
                        on:input=on_slider
                    />
                    <p
                        class="field-error arm-error"
                        id=error_id
                        role="alert"
                        style="overflow-wrap: anywhere"
                    >
                        {move || refused.get().unwrap_or_default()}
                    </p>
                </div>
            }
        })
        .collect::<Vec<_>>();
    let tip = move || {
        let [x, y, z] = arm.with(|a| a.tip(&joints_from_sliders(a, angles.get())));
        let (x, y, z) = (number(x, 2), number(y, 2), number(z, 2));
        t_with("joints.tip_xyz", &[("x", &x), ("y", &y), ("z", &z)])
    };
    view! {
        <fieldset class="joint-sliders">
            <legend>{move || t("joints.legend")}</legend>
            {rows}
            <p class="fk-tip">
                {move || t("joints.tip")} <strong id="fk-tip">{tip}</strong> " cm"
            </p>
        </fieldset>
    }
}
