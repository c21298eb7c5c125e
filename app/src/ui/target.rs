//! The target form: x, y, z and the pitch policy.

use leptos::prelude::*;

use super::context::{AimTarget, Drive, PageDrive, PageReadout, PlaceTarget};
use crate::defaults;
use crate::i18n::{number, parse_number, t, t_with};
use crate::state::{Form, NumberBox, PitchMode, Typed, pitch_note};

/// `text`, a number written with a point (a slider's value, a default), in the page's number
/// style with as many decimals, for a box: the form reads either style back
/// (`crate::state::read_box`). A text that is no number is left as it is.
fn box_text(text: &str) -> String {
    let v = parse_number(text);
    if v.is_finite() {
        let decimals = text.split_once('.').map_or(0, |(_, f)| f.len());
        untrack(|| number(v, decimals))
    } else {
        text.to_owned()
    }
}

/// The target form's controls as typed: each box's raw text and the pitch policy. The form is
/// their one reader and writer, except that a click on the table writes X, Y or Z
/// ([`TargetBoxes::aim`]).
#[derive(Clone, Copy)]
pub struct TargetBoxes {
    /// Target x text (cm).
    pub x: RwSignal<String>,
    /// Target y text (cm).
    pub y: RwSignal<String>,
    /// Target z text (cm).
    pub z: RwSignal<String>,
    /// Pitch policy.
    pub mode: RwSignal<PitchMode>,
    /// Pitch box text (°).
    pub pitch: RwSignal<String>,
}

impl TargetBoxes {
    /// The boxes as the page opens: [`crate::defaults`], auto pitch.
    #[must_use]
    pub fn new() -> Self {
        Self {
            x: RwSignal::new(box_text(&defaults::X_CM.to_string())),
            y: RwSignal::new(box_text(&defaults::Y_CM.to_string())),
            z: RwSignal::new(box_text(&defaults::Z_CM.to_string())),
            mode: RwSignal::new(PitchMode::Auto),
            pitch: RwSignal::new(box_text(&defaults::PITCH_DEG.to_string())),
        }
    }

    /// The form checked, kept up to date. A refused box keeps its last good value: the memo
    /// sees its previous form.
    #[must_use]
    pub fn checked(self) -> Memo<Form> {
        Memo::new(move |previous: Option<&Form>| {
            let mode = self.mode.get();
            self.x.with(|x| {
                self.y.with(|y| {
                    self.z.with(|z| {
                        self.pitch.with(|pitch| {
                            Form::next(
                                previous,
                                &Typed {
                                    x,
                                    y,
                                    z,
                                    mode,
                                    pitch,
                                },
                            )
                        })
                    })
                })
            })
        })
    }

    /// The write halves a lesson's setup needs.
    #[must_use]
    pub fn place(self) -> PlaceTarget {
        PlaceTarget {
            xyz: [
                self.x.write_only(),
                self.y.write_only(),
                self.z.write_only(),
            ],
            mode: self.mode.write_only(),
            pitch: self.pitch.write_only(),
        }
    }

    /// The write halves a click on the table needs.
    #[must_use]
    pub fn aim(self) -> AimTarget {
        AimTarget {
            x: self.x.write_only(),
            y: self.y.write_only(),
            z: self.z.write_only(),
        }
    }
}

impl Default for TargetBoxes {
    fn default() -> Self {
        Self::new()
    }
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
    #[prop(into)]
    label: Signal<String>,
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
                aria-label=move || t_with("target.slider", &[("label", &label.get())])
                prop:value=move || used.get()
                disabled=move || disabled.get()
                // The slider's value has a point; the box shows the page's style.
                on:input=move |ev| write.set(box_text(&event_target_value(&ev)))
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
            <label for=id>{move || label.get()}</label>
            <input
                node_ref=node
                id=id
                type="text"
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
    /// The boxes: what they show, and where they write.
    boxes: TargetBoxes,
    /// The form, checked: the request in use and what each box refused.
    #[prop(into)]
    form: Signal<Form>,
) -> impl IntoView {
    // The readout marks the target red when it is unreachable; the form is off while the joint
    // sliders drive the arm.
    let PageReadout(readout) = expect_context();
    let PageDrive(drive) = expect_context();
    let off = Signal::derive(move || drive.get() == Drive::Joints);
    let mode = boxes.mode;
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
                <legend>{move || t("target.xyz_legend")}</legend>
                <NumberField
                    id="target-x"
                    label=Signal::derive(|| t("target.x"))
                    value=boxes.x
                    used=used(0)
                    write=boxes.x.write_only()
                    range=(-45.0, 45.0)
                    invalid=invalid(0)
                    disabled=off
                />
                <NumberField
                    id="target-y"
                    label=Signal::derive(|| t("target.y"))
                    value=boxes.y
                    used=used(1)
                    write=boxes.y.write_only()
                    range=(-45.0, 45.0)
                    invalid=invalid(1)
                    disabled=off
                />
                <NumberField
                    id="target-z"
                    label=Signal::derive(|| t("target.z"))
                    value=boxes.z
                    used=used(2)
                    write=boxes.z.write_only()
                    range=(-5.0, 50.0)
                    invalid=invalid(2)
                    disabled=off
                />
                {box_error("target-x", message(NumberBox::X))}
                {box_error("target-y", message(NumberBox::Y))}
                {box_error("target-z", message(NumberBox::Z))}
            </fieldset>
            <fieldset class="pitch">
                <legend>{move || t("target.pitch_legend")}</legend>
                <div class="field">
                    <label for="pitch-mode">{move || t("target.pitch_policy")}</label>
                    <select
                        id="pitch-mode"
                        disabled=move || off.get()
                        // A lesson's step may set the policy too.
                        prop:value=move || boxes.mode.get().key()
                        on:change=move |ev| {
                            boxes.mode.set(PitchMode::from_key(&event_target_value(&ev)))
                        }
                    >
                        <option value=PitchMode::Auto.key() selected=true>
                            {move || t("target.auto")}
                        </option>
                        <option value=PitchMode::Fixed.key()>{move || t("target.fixed")}</option>
                    </select>
                </div>
                <NumberField
                    id="pitch-deg"
                    label=Signal::derive(|| t("target.pitch"))
                    value=boxes.pitch
                    used=used(3)
                    range=(-90.0, 90.0)
                    write=boxes.pitch.write_only()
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
                    {move || t("target.pitch_hint")}
                </p>
            </fieldset>
        </form>
    }
}
