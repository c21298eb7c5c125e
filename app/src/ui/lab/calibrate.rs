//! "Calibrate": the measured rows fitted by ik-core's calibration (what `reachlab calibrate`
//! runs, [`crate::lab::calibration`]) — the offsets with their standard errors, what is held and
//! why, the error before and after, leave-one-out, and every warning — and where the result goes:
//! "Use in the page" (the page's arm, and so the virtual arm), "Write to the arm" (a USB arm's
//! zero pulses and lengths, through the same store-and-read-back as the set-up wizard), and the
//! corrected arm as a file.

use ik_core::calibrate::{Options, Parameter};
use ik_core::proto::{Chip, DeviceConfig};
use leptos::prelude::*;

use super::Lab;
use crate::arm_edit;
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
    let value = format!("{:.digits$}", c.fit.value(p));
    let error = if error.is_finite() {
        format!("± {error:.digits$}")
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
    let cm = |v: f64| format!("{v:.2} cm");
    let rows = f
        .fitted
        .iter()
        .map(|&(p, e)| parameter_row(c, p, e))
        .collect::<Vec<_>>();
    let held = f
        .held
        .iter()
        .map(|(p, h)| view! { <li>{format!("{p}: held at 0 — {h}")}</li> })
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
        .map_or_else(|| "— (needs 3 rows)".to_owned(), cm);
    view! {
        <dl class="lab-calibration-figures" id="lab-calibration-figures">
            <dt>"Rows fitted"</dt><dd id="lab-cal-rows">{c.rows}</dd>
            <dt>"RMS error before"</dt><dd id="lab-cal-before">{cm(f.rms_before_cm)}</dd>
            <dt>"RMS error after (in-sample)"</dt><dd id="lab-cal-after">{cm(f.rms_after_cm)}</dd>
            <dt>"Leave-one-out RMS (each row predicted by the others)"</dt><dd id="lab-cal-cv">{cv}</dd>
            <dt>"Offsets and lengths alone"</dt><dd id="lab-cal-arm">{cm(f.rms_arm_cm)}</dd>
            <dt>"Condition number (scaled; ≤ 100 to admit a parameter)"</dt><dd>{format!("{:.1}", f.condition_number)}</dd>
        </dl>
        <table class="lab-summary-table" id="lab-cal-parameters">
            <caption>"Fitted (actual joint = commanded + offset)"</caption>
            <thead><tr><th scope="col">"Parameter"</th><th scope="col">"Value"</th><th scope="col">"Std. error"</th><th scope="col">"Unit"</th></tr></thead>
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
        note.set(Some((
            false,
            "The page's arm now carries the calibration (the arm panel shows its zero pulses and lengths; the virtual arm follows it). Measure again to see what it changed.".to_owned(),
        )));
    };
    let on_download = move |_| {
        let Some(Ok(c)) = result.get_untracked() else {
            return;
        };
        let text = arm_edit::to_file(&c.corrected.arm);
        note.set(Some(match download(FILE_NAME, "application/json", &text) {
            Ok(()) => (
                false,
                format!("Saved {FILE_NAME}: the arm panel's Import and the CLI's --arm read it."),
            ),
            Err(e) => (true, e),
        }));
    };
    let on_write = move |_| {
        let Some(Ok(c)) = result.get_untracked() else {
            return;
        };
        if settings.config.get_untracked().is_some() {
            note.set(Some((true, "The set-up wizard is changing the arm's settings: close it (or finish there) before writing a calibration.".to_owned())));
            return;
        }
        let Some(device) = view.with_untracked(|v| v.config) else {
            note.set(Some((
                true,
                "The arm has not reported its settings yet; wait a moment and try again."
                    .to_owned(),
            )));
            return;
        };
        let next = arm.with_untracked(|a| calibration::device_config(&device, a, &c));
        match next {
            Ok(next) => {
                writing.set(Some(next));
                settings.config.set(Some(next));
                settings.store.notify();
                note.set(Some((false, "Writing to the arm…".to_owned())));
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
            Stored::Written(c) if c == sent => (false, "Written to the arm and read back: its zero pulses and lengths carry the calibration, and its own G0 solves with them. Use it in the page too, so both agree.".to_owned()),
            Stored::Written(_) => (true, "Written, but the arm reads back other settings than those sent: fit and write again.".to_owned()),
            Stored::Refused(reason) => (true, format!("The arm could not store the settings ({reason}); they are in force until it is switched off. Try again.")),
            Stored::Unanswered => (true, "The arm did not answer; whether the settings were written is unknown. Write again.".to_owned()),
        }));
    });
    // A session that ends mid-write leaves nothing held.
    Effect::new(move |_| {
        if view.with(|v| v.phase != LinkPhase::Connected) && writing.get_untracked().is_some() {
            writing.set(None);
            settings.config.set(None);
            note.set(Some((
                true,
                "The arm went away before it answered: nothing is known to be written.".to_owned(),
            )));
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
    let check = move |id: &'static str, signal: RwSignal<bool>, label: &'static str| {
        view! {
            <label class="lab-check">
                <input type="checkbox" id=id prop:checked=move || signal.get() on:change=move |ev| signal.set(event_target_checked(&ev)) />
                {label}
            </label>
        }
    };
    view! {
        <section class="lab-calibrate" id="lab-calibrate" aria-labelledby="lab-calibrate-title">
            <h3 id="lab-calibrate-title">"Calibrate"</h3>
            <p class="link-note">
                "Fits the joints' zero offsets to the measured rows — and gravity sag and the link lengths where the rows can tell them apart — by least squares on the page's arm (what "
                <code>"reachlab calibrate"</code>
                " computes). A calibration is only as good as its rows: spread them over x, y, z and reach, 20 or more."
            </p>
            <div class="lab-actions">
                {check("lab-cal-sag", sag, " sag")}
                {check("lab-cal-lengths", lengths, " lengths")}
                <button type="button" id="lab-cal-fit" class="link-button" on:click=on_fit>
                    "Fit a calibration"
                </button>
            </div>
            {shown}
            <div class="lab-actions" hidden=move || !fitted()>
                <button type="button" id="lab-cal-use" class="link-button" on:click=on_use>
                    "Use in the page"
                </button>
                <button type="button" id="lab-cal-write" class="link-button" disabled=move || !usb() || writing.with(Option::is_some) on:click=on_write>
                    "Write to the arm"
                </button>
                <button type="button" id="lab-cal-download" class="link-button" on:click=on_download>
                    "Save as arm file"
                </button>
            </div>
            <p class="link-note" hidden=move || !fitted() || usb()>
                "Write to the arm needs a USB arm connected (the virtual arm follows the page's arm: Use in the page)."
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
