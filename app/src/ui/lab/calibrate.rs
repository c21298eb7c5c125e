//! "Calibrate": the measured rows fitted by ik-core's calibration (what `reachlab calibrate`
//! runs, [`crate::lab::calibration`]) — the offsets with their standard errors, what is held and
//! why, the error before and after, leave-one-out, and every warning — and where the result goes:
//! "Use in the page" (the page's arm, and so the virtual arm), "Write to the arm" (a USB arm's
//! zero pulses and lengths, through the same store-and-read-back as the set-up wizard), and the
//! corrected arm as a file.

use ik_core::calibrate::{Options, Parameter};
use ik_core::proto::{Chip, DeviceConfig};
use leptos::prelude::*;

use super::{Lab, decimal};
use crate::arm_edit;
use crate::i18n::{t, t_with};
use crate::lab::calibration::{self, Calibration};
use crate::link::{LinkPhase, Stored};
use crate::ui::connection::{DeviceLink, DeviceSettings};
use crate::ui::context::{PageArm, ReplaceArm};
use crate::ui::files::download;

/// The corrected arm's file name.
const FILE_NAME: &str = "arm-calibrated.json";

/// A fitted parameter's row: name, value and standard error in its unit.
fn parameter_row(c: &Calibration, p: Parameter, error: f64) -> impl IntoView + use<> {
    let digits = if p.unit() == "cm" { 3 } else { 2 };
    let value = decimal(format!("{:.digits$}", c.fit.value(p)));
    let error = if error.is_finite() {
        decimal(format!("± {error:.digits$}"))
    } else {
        "—".to_owned()
    };
    view! {
        <tr>
            <th scope="row">{p.to_string()}</th>
            <td class="num">{value}</td>
            <td class="num">{error}</td>
            <td>{p.unit()}</td>
        </tr>
    }
}

/// What a fit says: the figures, the parameters, what is held, the warnings.
fn report(c: &Calibration) -> impl IntoView + use<> {
    let f = &c.fit;
    let cm = |v: f64| decimal(format!("{v:.2} cm"));
    let rows = f
        .fitted
        .iter()
        .map(|&(p, e)| parameter_row(c, p, e))
        .collect::<Vec<_>>();
    let held = f
        .held
        .iter()
        .map(|(p, h)| view! { <li>{t_with("lab.cal_held", &[("parameter", p), ("why", h)])}</li> })
        .collect::<Vec<_>>();
    let warnings = c
        .warnings
        .iter()
        .chain(&c.left_out)
        .map(|w| view! { <li>{w.clone()}</li> })
        .collect::<Vec<_>>();
    let (no_held, no_warnings) = (held.is_empty(), warnings.is_empty());
    let cv = f
        .cross_validated_rms_cm
        .map_or_else(|| t("lab.cal_cv_needs_rows"), cm);
    view! {
        <dl class="lab-calibration-figures" id="lab-calibration-figures">
            <dt>{move || t("lab.cal_rows")}</dt><dd id="lab-cal-rows">{c.rows}</dd>
            <dt>{move || t("lab.cal_before")}</dt><dd id="lab-cal-before">{cm(f.rms_before_cm)}</dd>
            <dt>{move || t("lab.cal_after")}</dt><dd id="lab-cal-after">{cm(f.rms_after_cm)}</dd>
            <dt>{move || t("lab.cal_cv")}</dt><dd id="lab-cal-cv">{cv}</dd>
            <dt>{move || t("lab.cal_arm")}</dt><dd id="lab-cal-arm">{cm(f.rms_arm_cm)}</dd>
            <dt>{move || t("lab.cal_condition")}</dt><dd>{decimal(format!("{:.1}", f.condition_number))}</dd>
        </dl>
        <table class="lab-summary-table" id="lab-cal-parameters">
            <caption>{move || t("lab.cal_fitted")}</caption>
            <thead><tr><th scope="col">{move || t("lab.cal_parameter")}</th><th scope="col">{move || t("lab.cal_value")}</th><th scope="col">{move || t("lab.cal_std_error")}</th><th scope="col">{move || t("lab.cal_unit")}</th></tr></thead>
            <tbody>{rows}</tbody>
        </table>
        <ul class="lab-cal-held" id="lab-cal-held" hidden=no_held>{held}</ul>
        <ul class="lab-cal-warnings" id="lab-cal-warnings" hidden=no_warnings>{warnings}</ul>
    }
}

/// The calibration section.
#[component]
pub(super) fn Calibrate(lab: Lab) -> impl IntoView {
    let PageArm(arm) = expect_context();
    let ReplaceArm(replace_arm) = expect_context();
    let DeviceLink(view) = expect_context();
    let settings: DeviceSettings = expect_context();
    let sag = RwSignal::new(true);
    let lengths = RwSignal::new(true);
    let result = RwSignal::new(None::<Result<Calibration, String>>);
    let note = RwSignal::new(None::<(bool, String)>);
    // What "Write to the arm" sent, until the device's read-back answers.
    let writing = RwSignal::new(None::<DeviceConfig>);

    // A new fit is due when the rows or the arm change: the old one is then withdrawn.
    Effect::new(move |first: Option<()>| {
        lab.notebook.track();
        arm.track();
        if first.is_some() {
            result.set(None);
        }
    });
    let on_fit = move |_| {
        let options = Options {
            sag: sag.get_untracked(),
            lengths: lengths.get_untracked(),
            ..Options::default()
        };
        let fitted = arm.with_untracked(|a| {
            lab.notebook
                .with_untracked(|n| calibration::fit(a, n.experiment(), &options))
        });
        note.set(None);
        result.set(Some(fitted));
    };
    let fitted = move || result.with(|r| matches!(r, Some(Ok(_))));
    let usb = move || {
        view.with(|v| {
            v.phase == LinkPhase::Connected && v.hello.is_some_and(|h| h.chip != Chip::Virtual)
        })
    };
    let on_use = move |_| {
        let Some(Ok(c)) = result.get_untracked() else {
            return;
        };
        replace_arm.set(c.corrected.arm);
        note.set(Some((false, t("lab.cal_used"))));
    };
    let on_download = move |_| {
        let Some(Ok(c)) = result.get_untracked() else {
            return;
        };
        let text = arm_edit::to_file(&c.corrected.arm);
        note.set(Some(match download(FILE_NAME, "application/json", &text) {
            Ok(()) => (false, t_with("lab.cal_saved", &[("name", &FILE_NAME)])),
            Err(e) => (true, e),
        }));
    };
    let on_write = move |_| {
        let Some(Ok(c)) = result.get_untracked() else {
            return;
        };
        if settings.config.get_untracked().is_some() {
            note.set(Some((true, t("lab.cal_wizard_open"))));
            return;
        }
        let Some(device) = view.with_untracked(|v| v.config) else {
            note.set(Some((true, t("lab.cal_no_settings_yet"))));
            return;
        };
        let next = arm.with_untracked(|a| calibration::device_config(&device, a, &c));
        match next {
            Ok(next) => {
                writing.set(Some(next));
                settings.config.set(Some(next));
                settings.store.notify();
                note.set(Some((false, t("lab.cal_writing"))));
            }
            Err(refusal) => note.set(Some((true, refusal.to_string()))),
        }
    };
    // The outcome, read back; then the arm keeps what it stored, on its own.
    Effect::new(move |_| {
        let stored = view.with(|v| v.stored);
        let Some(sent) = writing.get_untracked() else {
            return;
        };
        let Some(stored) = stored else {
            return;
        };
        writing.set(None);
        settings.config.set(None);
        note.set(Some(match stored {
            Stored::Written(c) if c == sent => (false, t("lab.cal_written")),
            Stored::Written(_) => (true, t("lab.cal_written_other")),
            Stored::Refused(reason) => (true, t_with("lab.cal_refused", &[("why", &reason)])),
            Stored::Unanswered => (true, t("lab.cal_unanswered")),
        }));
    });
    // A session that ends mid-write leaves nothing held.
    Effect::new(move |_| {
        if view.with(|v| v.phase != LinkPhase::Connected) && writing.get_untracked().is_some() {
            writing.set(None);
            settings.config.set(None);
            note.set(Some((true, t("lab.cal_went_away"))));
        }
    });

    let shown = move || {
        result.with(|r| match r {
            None => None,
            Some(Ok(c)) => Some(report(c).into_any()),
            Some(Err(e)) => Some(
                view! { <p class="lab-notice fault" id="lab-cal-error">{e.clone()}</p> }.into_any(),
            ),
        })
    };
    let check = move |id: &'static str, signal: RwSignal<bool>, label: fn() -> String| {
        view! {
            <label class="lab-check">
                <input type="checkbox" id=id prop:checked=move || signal.get() on:change=move |ev| signal.set(event_target_checked(&ev)) />
                " "
                {move || label()}
            </label>
        }
    };
    view! {
        <section class="lab-calibrate" id="lab-calibrate" aria-labelledby="lab-calibrate-title">
            <h3 id="lab-calibrate-title">{move || t("lab.cal_title")}</h3>
            <p class="link-note">
                {move || t("lab.cal_intro_before")}
                " "
                <code>"reachlab calibrate"</code>
                " "
                {move || t("lab.cal_intro_after")}
            </p>
            <div class="lab-actions">
                {check("lab-cal-sag", sag, || t("lab.cal_sag"))}
                {check("lab-cal-lengths", lengths, || t("lab.cal_lengths"))}
                <button type="button" id="lab-cal-fit" class="link-button" on:click=on_fit>
                    {move || t("lab.cal_fit")}
                </button>
            </div>
            {shown}
            <div class="lab-actions" hidden=move || !fitted()>
                <button type="button" id="lab-cal-use" class="link-button" on:click=on_use>
                    {move || t("lab.cal_use")}
                </button>
                <button type="button" id="lab-cal-write" class="link-button" disabled=move || !usb() || writing.with(Option::is_some) on:click=on_write>
                    {move || t("lab.cal_write")}
                </button>
                <button type="button" id="lab-cal-download" class="link-button" on:click=on_download>
                    {move || t("lab.cal_save")}
                </button>
            </div>
            <p class="link-note" hidden=move || !fitted() || usb()>
                {move || t("lab.cal_needs_usb")}
            </p>
            <p
                id="lab-cal-note"
                class="lab-notice"
                class:fault=move || note.with(|n| n.as_ref().is_some_and(|n| n.0))
                role="status"
                aria-live="polite"
            >
                {move || note.with(|n| n.as_ref().map(|n| n.1.clone()))}
            </p>
        </section>
    }
}
