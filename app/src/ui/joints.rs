//! Joint mode: four sliders (°, within each joint's limits) that drive forward kinematics
//! directly, and the tip they put the tool at.

use ik_core::Arm;
use ik_core::math::to_deg;
use leptos::prelude::*;

use crate::state::{fixed, joints_from_sliders, parse_number};

/// Slider id and label per active joint, base first.
const SLIDERS: [(&str, &str); 4] = [
    ("joint-slider-base", "Base (°)"),
    ("joint-slider-shoulder", "Shoulder (°)"),
    ("joint-slider-elbow", "Elbow (°)"),
    ("joint-slider-wrist-pitch", "Wrist pitch (°)"),
];

/// The four sliders and the forward-kinematics tip.
#[component]
pub fn JointSliders(
    /// The arm: limits for the sliders, lengths for the tip.
    #[prop(into)]
    arm: ReadSignal<Arm>,
    /// The sliders' values (°).
    #[prop(into)]
    degrees: Signal<[f32; 4]>,
    /// Where a slider writes.
    set_degrees: WriteSignal<[f32; 4]>,
) -> impl IntoView {
    let rows = SLIDERS
        .iter()
        .enumerate()
        .map(|(i, &(id, label))| {
            let range = move || {
                arm.with(|a| {
                    let limit = a.limits[i];
                    (to_deg(limit.min), to_deg(limit.max))
                })
            };
            let write = move |ev| {
                let v = parse_number(&event_target_value(&ev));
                let (lo, hi) = range();
                if v.is_finite() && lo <= hi {
                    set_degrees.update(|d| d[i] = v.clamp(lo, hi));
                }
            };
            // The angle the arm is at: the slider's, inside the arm's current limits (narrowing a
            // limit in the arm panel moves the joint with it).
            let shown = move || {
                let d = degrees.get()[i];
                let (lo, hi) = range();
                if lo <= hi { d.clamp(lo, hi) } else { d }
            };
            view! {
                <div class="field has-slider">
                    <label for=id>{label}</label>
                    <input
                        id=format!("{id}-box")
                        type="number"
                        step="1"
                        min=move || format!("{:.0}", range().0)
                        max=move || format!("{:.0}", range().1)
                        aria-label=format!("{label} box")
                        prop:value=move || fixed(shown(), 1)
                        on:input=write
                    />
                    <input
                        id=id
                        class="slider"
                        type="range"
                        step="0.5"
                        min=move || format!("{:.1}", range().0)
                        max=move || format!("{:.1}", range().1)
                        prop:value=move || shown().to_string()
                        on:input=write
                    />
                </div>
            }
        })
        .collect::<Vec<_>>();
    let tip = move || {
        let [x, y, z] = arm.with(|a| a.tip(&joints_from_sliders(a, degrees.get())));
        format!("{}, {}, {}", fixed(x, 2), fixed(y, 2), fixed(z, 2))
    };
    view! {
        <fieldset class="joint-sliders">
            <legend>"Joint angles"</legend>
            {rows}
            <p class="fk-tip">
                "Tip (forward kinematics): " <strong id="fk-tip">{tip}</strong> " cm"
            </p>
        </fieldset>
    }
}
