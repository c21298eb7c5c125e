//! The lab's figures — the paper's Figures 2 and 3 and the error per axis — drawn by ik-core's
//! `lab::figure` (the SVG `reachlab plot` writes, byte for byte), with what lies under the pointer
//! in words, and SVG and PNG downloads. Figure 3 carries the error model's band per row
//! (`lab::predicted`, as `reachlab plot reach --predicted` draws it) unless it is switched off;
//! it is computed on the page's arm, only while Figure 3 shows it.

use ik_core::error_model::ErrorModel;
use ik_core::lab::figure::{Figure, SIZE};
use ik_core::lab::{FigureKind, predict};
use leptos::prelude::*;
use wasm_bindgen::JsCast;
use wasm_bindgen::closure::Closure;

use super::Lab;
use crate::i18n::{t, t_with};
use crate::ui::context::PageArm;
use crate::ui::files::{download, download_url};

/// A figure's tab label, in the page's language.
fn label(kind: FigureKind) -> String {
    match kind {
        FigureKind::Xy => t("lab.figure_xy"),
        FigureKind::Reach => t("lab.figure_reach"),
        FigureKind::Axes => t("lab.figure_axes"),
    }
}

/// Why a figure is not drawn, in the page's language (ik-core's words in English; the figure
/// named as its tab is).
fn figure_problem(e: &ik_core::lab::figure::FigureError) -> String {
    use ik_core::lab::figure::FigureError;
    match e {
        FigureError::Nothing {
            kind,
            measured: true,
        } => t_with("lab.figure_unmeasured", &[("kind", kind)]),
        FigureError::Nothing { kind, .. } => t_with("lab.figure_no_rows", &[("kind", kind)]),
        // plotters' own words, and whatever a newer ik-core adds.
        other => other.to_string(),
    }
}

/// The PNG's pixels per SVG pixel: sharp on a worksheet.
const PNG_SCALE: u32 = 2;

/// Draws `svg` into a canvas `PNG_SCALE` times its size and downloads it as `name`; `done` gets
/// the outcome in words.
fn download_png(svg: &str, name: String, done: impl Fn(bool, String) + 'static) {
    let Ok(image) = web_sys::HtmlImageElement::new() else {
        done(true, t("lab.png_no_image"));
        return;
    };
    let done = std::rc::Rc::new(done);
    let failed = done.clone();
    let drawn = image.clone();
    let on_load = Closure::once_into_js(move || {
        let result = (|| -> Option<String> {
            let canvas: web_sys::HtmlCanvasElement =
                document().create_element("canvas").ok()?.dyn_into().ok()?;
            canvas.set_width(SIZE.0 * PNG_SCALE);
            canvas.set_height(SIZE.1 * PNG_SCALE);
            let ctx: web_sys::CanvasRenderingContext2d =
                canvas.get_context("2d").ok()??.dyn_into().ok()?;
            let (w, h) = (f64::from(canvas.width()), f64::from(canvas.height()));
            ctx.draw_image_with_html_image_element_and_dw_and_dh(&drawn, 0.0, 0.0, w, h)
                .ok()?;
            canvas.to_data_url_with_type("image/png").ok()
        })();
        match result.map(|url| download_url(&name, &url)) {
            Some(Ok(())) => done(false, t_with("lab.downloaded", &[("name", &name)])),
            Some(Err(why)) => done(true, why),
            None => done(true, t("lab.png_not_drawn")),
        }
    });
    let on_error = Closure::once_into_js(move || {
        failed(true, t("lab.png_not_read"));
    });
    image.set_onload(Some(on_load.unchecked_ref()));
    image.set_onerror(Some(on_error.unchecked_ref()));
    let encoded = String::from(js_sys::encode_uri_component(svg));
    image.set_src(&format!("data:image/svg+xml;charset=utf-8,{encoded}"));
}

/// The figures panel.
#[component]
pub(super) fn Figures(lab: Lab) -> impl IntoView {
    let PageArm(arm) = expect_context();
    let kind = RwSignal::new(FigureKind::Xy);
    let banded = RwSignal::new(true);
    // The error model's Monte Carlo per measured row: only while Figure 3 shows it.
    let bands = Memo::new(move |_| {
        (kind.get() == FigureKind::Reach && banded.get()).then(|| {
            let arm = arm.get();
            lab.notebook
                .with(|n| predict(&arm, &ErrorModel::HOBBY, n.experiment()).0)
        })
    });
    let figure = Memo::new(move |_| {
        let k = kind.get();
        lab.notebook.with(|n| {
            bands
                .with(|b| match b {
                    Some(b) => k.figure_predicted(n.experiment(), &n.settings.classes, b),
                    None => k.figure(n.experiment(), &n.settings.classes),
                })
                .map_err(|e| figure_problem(&e))
        })
    });
    let pointer = RwSignal::new(None::<String>);
    let on_move = move |ev: leptos::ev::PointerEvent| {
        let Some(el) = ev
            .current_target()
            .and_then(|t| t.dyn_into::<web_sys::Element>().ok())
        else {
            return;
        };
        // The SVG's own box: the container may be wider than the figure it holds.
        let Some(svg) = el.query_selector("svg").ok().flatten() else {
            return;
        };
        let rect = svg.get_bounding_client_rect();
        if rect.width() <= 0.0 {
            return;
        }
        // The SVG scales to the box's width, keeping its aspect ratio.
        let scale = f64::from(SIZE.0) / rect.width();
        let px = (f64::from(ev.client_x()) - rect.left()) * scale;
        let py = (f64::from(ev.client_y()) - rect.top()) * scale;
        pointer.set(
            figure.with_untracked(|f| f.as_ref().ok().and_then(|f: &Figure| f.describe_at(px, py))),
        );
    };
    let tab = move |k: FigureKind| {
        view! {
            <button
                type="button"
                class="view-button"
                id=format!("lab-figure-{}", k.name())
                aria-pressed=move || if kind.get() == k { "true" } else { "false" }
                on:click=move |_| {
                    pointer.set(None);
                    kind.set(k);
                }
            >
                {move || label(k)}
            </button>
        }
    };
    let file_name = move |ext: &str| format!("reachlab-{}.{ext}", kind.get_untracked().name());
    let on_svg = move |_| {
        let Some(svg) = figure.with_untracked(|f| f.as_ref().ok().map(|f| f.svg.clone())) else {
            return;
        };
        let name = file_name("svg");
        match download(&name, "image/svg+xml", &svg) {
            Ok(()) => lab.say(false, t_with("lab.downloaded", &[("name", &name)])),
            Err(why) => lab.say(true, why),
        }
    };
    let on_png = move |_| {
        let Some(svg) = figure.with_untracked(|f| f.as_ref().ok().map(|f| f.svg.clone())) else {
            return;
        };
        download_png(&svg, file_name("png"), move |fault, text| {
            lab.say(fault, text)
        });
    };
    let drawable = move || figure.with(Result::is_ok);
    view! {
        <div class="lab-figures">
            <div class="lab-tabs" role="group" aria-label=move || t("lab.figure")>
                {FigureKind::ALL.map(tab).to_vec()}
            </div>
            <label class="lab-band" hidden=move || kind.get() != FigureKind::Reach>
                <input
                    type="checkbox"
                    id="lab-predicted"
                    prop:checked=move || banded.get()
                    on:change=move |ev| banded.set(event_target_checked(&ev))
                />
                " "
                {move || t("lab.band_before")}
                <sup>"4"</sup>
                " "
                {move || t("lab.band_after")}
            </label>
            <div
                id="lab-figure"
                class="lab-figure"
                role="img"
                aria-label=move || label(kind.get())
                data-kind=move || kind.get().name()
                hidden=move || !drawable()
                on:pointermove=on_move
                on:pointerleave=move |_| pointer.set(None)
                inner_html=move || figure.with(|f| f.as_ref().map(|f| f.svg.clone()).unwrap_or_default())
            ></div>
            <p id="lab-pointer" class="lab-pointer" aria-live="polite">
                {move || pointer.get().unwrap_or_else(|| t("lab.point_at_figure"))}
            </p>
            <p id="lab-figure-empty" class="link-note" hidden=drawable>
                {move || figure.with(|f| f.as_ref().err().cloned())}
            </p>
            <div class="lab-actions">
                <button type="button" id="lab-figure-svg" class="link-button" disabled=move || !drawable() on:click=on_svg>
                    {move || t("lab.download_svg")}
                </button>
                <button type="button" id="lab-figure-png" class="link-button" disabled=move || !drawable() on:click=on_png>
                    {move || t("lab.download_png")}
                </button>
            </div>
        </div>
    }
}
