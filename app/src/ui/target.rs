//! The target form: x, y, z and the pitch policy.

use leptos::prelude::*;

use crate::defaults;
use crate::state::{PitchMode, Readout};

/// The write halves of the form's signals; each box writes its raw text.
#[derive(Clone, Copy)]
pub struct TargetSetters {
    /// Target x text (cm).
    pub x: WriteSignal<String>,
    /// Target y text (cm).
    pub y: WriteSignal<String>,
    /// Target z text (cm).
    pub z: WriteSignal<String>,
    /// Pitch policy.
    pub mode: WriteSignal<PitchMode>,
    /// Pitch box text (°).
    pub pitch: WriteSignal<String>,
}

/// One labelled number box that writes its text into `write` on every input event.
#[component]
fn NumberField(
    /// The input's id (and the label's `for`).
    id: &'static str,
    /// Visible label text.
    label: &'static str,
    /// Opening value.
    initial: f32,
    /// Where the text goes.
    write: WriteSignal<String>,
    /// Whether to mark the box invalid.
    #[prop(into)]
    invalid: Signal<bool>,
    /// Whether the box is disabled.
    #[prop(into, optional)]
    disabled: Signal<bool>,
    /// Step for the spinner arrows.
    #[prop(default = 0.5)]
    step: f32,
) -> impl IntoView {
    view! {
        <div class="field">
            <label for=id>{label}</label>
            <input
                id=id
                type="number"
                inputmode="decimal"
                step=step.to_string()
                value=initial.to_string()
                aria-invalid=move || if invalid.get() { "true" } else { "false" }
                disabled=move || disabled.get()
                on:input=move |ev| write.set(event_target_value(&ev))
            />
        </div>
    }
}

/// The target form. Marks x, y, z invalid (red) while the target cannot be reached.
#[component]
pub fn TargetForm(
    /// Write halves of the form's signals.
    setters: TargetSetters,
    /// The pitch policy, to enable the pitch box only for a fixed angle.
    #[prop(into)]
    mode: Signal<PitchMode>,
    /// The readout, to mark the target red when it is unreachable.
    #[prop(into)]
    readout: Signal<Readout>,
) -> impl IntoView {
    let unreachable = Signal::derive(move || readout.with(|r| !r.is_reachable()));
    let auto = Signal::derive(move || mode.get() == PitchMode::Auto);
    view! {
        <form class="target" class:unreachable=unreachable on:submit=|ev| ev.prevent_default()>
            <fieldset class="xyz">
                <legend>"Tool tip (base frame)"</legend>
                <NumberField
                    id="target-x"
                    label="Target X (cm)"
                    initial=defaults::X_CM
                    write=setters.x
                    invalid=unreachable
                />
                <NumberField
                    id="target-y"
                    label="Target Y (cm)"
                    initial=defaults::Y_CM
                    write=setters.y
                    invalid=unreachable
                />
                <NumberField
                    id="target-z"
                    label="Target Z (cm)"
                    initial=defaults::Z_CM
                    write=setters.z
                    invalid=unreachable
                />
            </fieldset>
            <fieldset class="pitch">
                <legend>"Tool pitch"</legend>
                <div class="field">
                    <label for="pitch-mode">"Pitch policy"</label>
                    <select
                        id="pitch-mode"
                        on:change=move |ev| {
                            setters.mode.set(PitchMode::from_key(&event_target_value(&ev)))
                        }
                    >
                        <option value=PitchMode::Auto.key() selected=true>
                            "Auto"
                        </option>
                        <option value=PitchMode::Fixed.key()>"Fixed angle"</option>
                    </select>
                </div>
                <NumberField
                    id="pitch-deg"
                    label="Tool pitch (°)"
                    initial=defaults::PITCH_DEG
                    write=setters.pitch
                    invalid=Signal::derive(move || {
                        !auto.get() && readout.with(|r| !r.is_reachable())
                    })
                    disabled=auto
                    step=5.0
                />
                <p class="hint">
                    "Auto takes the reaching pitch nearest straight down. −90° points the tool straight down, 0° straight out."
                </p>
            </fieldset>
        </form>
    }
}
