//! The target form: x, y, z and the pitch policy.

use leptos::prelude::*;

use crate::state::{Form, NumberBox, PitchMode, Readout, pitch_note};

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

/// One labelled number box, with a range slider under it when `range` is given; both write their
/// text into `write` on every input event, so either moves the other (the box is never rewritten
/// by its own typing). The box shows `value`, the text; the slider `used`, the value in use, which
/// a refused text leaves where it was. The box is described by the element `{id}-error`.
#[component]
fn NumberField(
    /// The input's id (and the label's `for`); the slider's id is this plus `-range`.
    id: &'static str,
    /// Visible label text.
    label: &'static str,
    /// The current text.
    #[prop(into)]
    value: Signal<String>,
    /// The value in use, as the slider shows it.
    #[prop(into)]
    used: Signal<String>,
    /// Where the text goes.
    write: WriteSignal<String>,
    /// The slider's ends, if it has one.
    #[prop(optional)]
    range: Option<(f32, f32)>,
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
    let slider = range.map(|(min, max)| {
        view! {
            <input
                id=format!("{id}-range")
                class="slider"
                type="range"
                min=min.to_string()
                max=max.to_string()
                step=step.to_string()
                aria-label=format!("{label} slider")
                prop:value=move || used.get()
                disabled=move || disabled.get()
                on:input=move |ev| write.set(event_target_value(&ev))
            />
        }
    });
    // The box follows `value` when something else changes it (its slider, a click on the table),
    // never after its own typing: a number box reads "" while "-" is typed and "3" while "3." is,
    // and writing that back would eat the keystroke.
    let node = NodeRef::<leptos::html::Input>::new();
    let typed = StoredValue::new(false);
    Effect::new(move |_| {
        let text = value.get();
        if typed.get_value() {
            typed.set_value(false);
        } else if let Some(input) = node.get() {
            input.set_value(&text);
        }
    });
    view! {
        <div class="field" class:has-slider=range.is_some()>
            <label for=id>{label}</label>
            <input
                node_ref=node
                id=id
                type="number"
                inputmode="decimal"
                step=step.to_string()
                value=value.get_untracked()
                aria-invalid=move || if invalid.get() { "true" } else { "false" }
                aria-describedby=format!("{id}-error")
                disabled=move || disabled.get()
                on:input=move |ev| {
                    typed.set_value(true);
                    write.set(event_target_value(&ev));
                }
            />
            {slider}
        </div>
    }
}

/// The read halves of the form's text signals.
#[derive(Clone, Copy)]
pub struct TargetValues {
    /// Target x text (cm).
    pub x: Signal<String>,
    /// Target y text (cm).
    pub y: Signal<String>,
    /// Target z text (cm).
    pub z: Signal<String>,
    /// Pitch box text (°).
    pub pitch: Signal<String>,
}

/// The sentence under a box while its text is refused (`{id}-error`), empty otherwise; across
/// the whole row of its grid.
fn box_error(
    id: &'static str,
    message: impl Fn() -> Option<String> + Send + Sync + 'static,
) -> impl IntoView {
    view! {
        <p
            class="field-error arm-error"
            id=format!("{id}-error")
            role="alert"
            style="grid-column: 1 / -1; overflow-wrap: anywhere"
        >
            {move || message().unwrap_or_default()}
        </p>
    }
}

/// The target form. Marks x, y, z invalid (red) while the target cannot be reached, and each box
/// whose text is refused (not a number, or beyond ±10 000 cm or ±360°), with the reason under it;
/// a refused box keeps its last good value in use.
#[component]
pub fn TargetForm(
    /// Write halves of the form's signals.
    setters: TargetSetters,
    /// What the boxes show.
    values: TargetValues,
    /// The form, checked: the request in use and what each box refused.
    #[prop(into)]
    form: Signal<Form>,
    /// Whether the joint sliders drive the arm instead (the form is then off).
    #[prop(into)]
    off: Signal<bool>,
    /// The pitch policy, to enable the pitch box only for a fixed angle.
    #[prop(into)]
    mode: Signal<PitchMode>,
    /// The readout, to mark the target red when it is unreachable.
    #[prop(into)]
    readout: Signal<Readout>,
) -> impl IntoView {
    let unreachable = Signal::derive(move || readout.with(|r| !r.is_reachable()));
    let auto = Signal::derive(move || mode.get() == PitchMode::Auto);
    let refused = move |i: usize| form.with(|f| f.refused[i].is_some());
    let invalid = move |i: usize| Signal::derive(move || refused(i) || unreachable.get());
    let used = move |i: usize| {
        Signal::derive(move || {
            form.with(|f| {
                let r = &f.request;
                [r.x, r.y, r.z, r.pitch_deg][i].to_string()
            })
        })
    };
    let message = move |which: NumberBox| move || form.with(|f| f.message(which));
    // The pitch box speaks only while a fixed pitch is asked for (it is off under auto).
    let pitch_message = move || {
        if auto.get() {
            None
        } else {
            form.with(|f| f.message(NumberBox::Pitch))
        }
    };
    let pitch_used = move || {
        if auto.get() {
            None
        } else {
            form.with(|f| pitch_note(f.request.pitch_deg))
        }
    };
    view! {
        <form class="target" class:unreachable=unreachable on:submit=|ev| ev.prevent_default()>
            <fieldset class="xyz">
                <legend>"Tool tip (base frame)"</legend>
                <NumberField
                    id="target-x"
                    label="Target X (cm)"
                    value=values.x
                    used=used(0)
                    write=setters.x
                    range=(-45.0, 45.0)
                    invalid=invalid(0)
                    disabled=off
                />
                <NumberField
                    id="target-y"
                    label="Target Y (cm)"
                    value=values.y
                    used=used(1)
                    write=setters.y
                    range=(-45.0, 45.0)
                    invalid=invalid(1)
                    disabled=off
                />
                <NumberField
                    id="target-z"
                    label="Target Z (cm)"
                    value=values.z
                    used=used(2)
                    write=setters.z
                    range=(-5.0, 50.0)
                    invalid=invalid(2)
                    disabled=off
                />
                {box_error("target-x", message(NumberBox::X))}
                {box_error("target-y", message(NumberBox::Y))}
                {box_error("target-z", message(NumberBox::Z))}
            </fieldset>
            <fieldset class="pitch">
                <legend>"Tool pitch"</legend>
                <div class="field">
                    <label for="pitch-mode">"Pitch policy"</label>
                    <select
                        id="pitch-mode"
                        disabled=move || off.get()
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
                    value=values.pitch
                    used=used(3)
                    range=(-90.0, 90.0)
                    write=setters.pitch
                    invalid=Signal::derive(move || {
                        !auto.get() && (refused(3) || readout.with(|r| !r.is_reachable()))
                    })
                    disabled=Signal::derive(move || auto.get() || off.get())
                    step=5.0
                />
                {box_error("pitch-deg", pitch_message)}
                <p class="hint" id="pitch-deg-note" hidden=move || pitch_used().is_none()>
                    {move || pitch_used().unwrap_or_default()}
                </p>
                <p class="hint">
                    "Auto takes the reaching pitch nearest straight down. −90° points the tool straight down, 0° straight out."
                </p>
            </fieldset>
        </form>
    }
}
