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
    arm: Arm,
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
            let limit = arm.limits[i];
            let (lo, hi) = (to_deg(limit.min), to_deg(limit.max));
            let write = move |ev| {
                let v = parse_number(&event_target_value(&ev));
                if v.is_finite() {
                    set_degrees.update(|d| d[i] = v.clamp(lo, hi));
                }
            };
            view! {
                <div class="field has-slider">
                    <label for=id>{label}</label>
                    <input
                        id=format!("{id}-box")
                        type="number"
                        step="1"
                        min=format!("{lo:.0}")
                        max=format!("{hi:.0}")
                        aria-label=format!("{label} box")
                        prop:value=move || fixed(degrees.get()[i], 1)
                        on:input=write
                    />
                    <input
                        id=id
                        class="slider"
                        type="range"
                        step="0.5"
                        min=format!("{lo:.1}")
                        max=format!("{hi:.1}")
                        prop:value=move || degrees.get()[i].to_string()
                        on:input=write
                    />
                </div>
            }
        })
        .collect::<Vec<_>>();
    let tip = move || {
        let joints = joints_from_sliders(&arm, degrees.get());
        let [x, y, z] = arm.tip(&joints);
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
