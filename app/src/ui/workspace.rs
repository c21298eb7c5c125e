//! The workspace panel: two cross-sections of the reachable envelope, coloured by how far the tip
//! moves per degree of servo error or — the other map mode — by how wide a range of tool pitches
//! reaches each point (dexterity), recomputed whenever the target, the pitch policy, the mode or
//! the arm changes.

use std::fmt::Display;

use ik_core::{PitchPolicy, Solver};
use leptos::html::Canvas;
use leptos::prelude::*;
use wasm_bindgen::{Clamped, JsCast};
use web_sys::{CanvasRenderingContext2d, HtmlCanvasElement};

use super::context::{PageArm, PageMap, PageRequest};
use crate::i18n::{number, t, t_with};
use crate::maps::{self, DEXTERITY_TOP_DEG, MapMode, PREDICTED_TOP_CM, Section};
use crate::state::PitchMode;

/// What the PNG button's note says.
#[derive(Clone, Debug, PartialEq)]
enum PngNote {
    /// The maps were downloaded.
    Downloaded,
    /// The browser could not draw them into a PNG.
    NotDrawn,
    /// The download failed: why, in words.
    Failed(String),
}

/// Drawing-buffer sizes (px) of the two canvases; CSS scales them to the card.
const VERTICAL_PX: [u32; 2] = [640, 380];
const HORIZONTAL_PX: [u32; 2] = [380, 380];

/// What a section's overlay marks.
struct Marks {
    /// The target in the section's (u, v) coordinates (cm).
    target: Option<[f32; 2]>,
    /// The base axis in (u, v), and whether to draw the table line (vertical section only).
    base: [f32; 2],
    table: bool,
}

/// The panel.
#[component]
pub fn WorkspacePanel() -> impl IntoView {
    let PageArm(arm) = expect_context();
    // The request in use: the target and the pitch policy.
    let PageRequest(request) = expect_context();
    let vertical_ref = NodeRef::<Canvas>::new();
    let horizontal_ref = NodeRef::<Canvas>::new();
    let (ms, set_ms) = signal(None::<f64>);
    let (counts, set_counts) = signal((0usize, 0usize));
    let (single, set_single) = signal(0usize);
    let PageMap(mode) = expect_context();
    let top = move || match mode.get() {
        MapMode::Sensitivity => format!("{} cm/°", number(arm.with(maps::scale_max), 2)),
        MapMode::Dexterity => {
            let n = number(DEXTERITY_TOP_DEG, 0);
            t_with("workspace.top_dexterity", &[("n", &n)])
        }
        MapMode::Predicted => {
            let n = number(PREDICTED_TOP_CM, 1);
            t_with("workspace.top_predicted", &[("n", &n)])
        }
    };

    // Recompute only when what a map depends on changes: the arm, the plane (yaw, height) and the
    // pitch.
    let key = Memo::new(move |_| {
        let arm = arm.get();
        request.with(|r| {
            let pitch = match r.mode {
                PitchMode::Auto => PitchPolicy::auto(),
                PitchMode::Fixed => PitchPolicy::fixed_degrees(r.pitch_deg),
            };
            let target = [r.x, r.y, r.z];
            let ok = target.iter().all(|v| v.is_finite());
            (arm, ok.then_some(target), pitch, mode.get())
        })
    });
    Effect::new(move |_| {
        let (arm, target, pitch, mode) = key.get();
        let top = match mode {
            MapMode::Sensitivity => maps::scale_max(&arm),
            MapMode::Dexterity => DEXTERITY_TOP_DEG,
            MapMode::Predicted => PREDICTED_TOP_CM,
        };
        let (Some(vc), Some(hc)) = (vertical_ref.get(), horizontal_ref.get()) else {
            return;
        };
        let target = target.unwrap_or([20.0, 0.0, 5.0]);
        let start = now_ms();
        let solver = Solver::new(&arm);
        let (vg, hg) = (
            maps::vertical_grid(&arm, target),
            maps::horizontal_grid(&arm, target),
        );
        let (vertical, horizontal) = match mode {
            MapMode::Sensitivity => (
                Section::compute(&solver, vg, pitch),
                Section::compute(&solver, hg, pitch),
            ),
            MapMode::Dexterity => (
                Section::dexterity(&solver, vg),
                Section::dexterity(&solver, hg),
            ),
            MapMode::Predicted => (
                Section::predicted(&solver, vg, pitch),
                Section::predicted(&solver, hg, pitch),
            ),
        };
        let took = now_ms() - start;
        let outward = target[0].hypot(target[1]);
        let reach = arm.max_reach() + 2.0;
        paint(
            &vc,
            VERTICAL_PX,
            &vertical,
            top,
            &Marks {
                target: Some([outward + reach, target[2] - maps::Z_RANGE[0]]),
                base: [reach, -maps::Z_RANGE[0]],
                table: true,
            },
        );
        paint(
            &hc,
            HORIZONTAL_PX,
            &horizontal,
            top,
            &Marks {
                target: Some([target[0] + reach, target[1] + reach]),
                base: [reach, reach],
                table: false,
            },
        );
        set_ms.set(Some(took));
        set_counts.set((vertical.reachable, horizontal.reachable));
        set_single.set(vertical.single_pitch + horizontal.single_pitch);
    });

    // Both sections side by side on one PNG, with what the colours say and the scale, for a
    // worksheet.
    let (png_note, set_png_note) = signal(None::<PngNote>);
    let on_png = move |_| {
        let (Some(v), Some(h)) = (vertical_ref.get_untracked(), horizontal_ref.get_untracked())
        else {
            return;
        };
        let m = mode.get_untracked();
        let what = match m {
            MapMode::Sensitivity => t("workspace.caption_sensitivity"),
            MapMode::Dexterity => t("workspace.caption_dexterity"),
            MapMode::Predicted => t("workspace.caption_predicted"),
        };
        let (top, z) = (top(), request.with_untracked(|r| number(r.z, 1)));
        let args: [(&str, &dyn Display); 3] = [("what", &what), ("top", &top), ("z", &z)];
        let caption = t_with("workspace.png_caption", &args);
        set_png_note.set(Some(match maps_png(&v, &h, &caption) {
            Some(url) => match super::files::download_url("reachlab-maps.png", &url) {
                Ok(()) => PngNote::Downloaded,
                Err(why) => PngNote::Failed(why),
            },
            None => PngNote::NotDrawn,
        }));
    };

    view! {
        <section
            class="card workspace"
            id="workspace"
            aria-labelledby="workspace-title"
            data-ms=move || ms.get().map(|m| format!("{m:.1}")).unwrap_or_default()
            data-reachable=move || {
                let (v, h) = counts.get();
                format!("{v} {h}")
            }
            data-mode=move || mode.get().key()
        >
            <h2 id="workspace-title">{move || t("workspace.title")}</h2>
            <label class="map-mode">
                <span>{move || t("workspace.colour_by")}</span>
                <select
                    id="map-mode"
                    prop:value=move || mode.get().key()
                    on:change=move |ev| {
                        if let Some(m) = MapMode::from_key(&event_target_value(&ev)) {
                            mode.set(m);
                        }
                    }
                >
                    <option value="sensitivity">{move || t("workspace.option_sensitivity")}</option>
                    <option value="dexterity">{move || t("workspace.option_dexterity")}</option>
                    <option value="predicted">{move || t("workspace.option_predicted")}</option>
                </select>
            </label>
            <p class="explain">
                {move || t("workspace.explain_before")}
                <strong>{move || t("workspace.explain_word")}</strong>
                {move || t("workspace.explain_after")}
            </p>
            <div class="maps">
                <figure>
                    <canvas
                        node_ref=vertical_ref
                        id="map-vertical"
                        width=VERTICAL_PX[0]
                        height=VERTICAL_PX[1]
                        role="img"
                        aria-label=move || t("workspace.side_label")
                    ></canvas>
                    <figcaption>{move || t("workspace.side_caption")}</figcaption>
                </figure>
                <figure>
                    <canvas
                        node_ref=horizontal_ref
                        id="map-horizontal"
                        width=HORIZONTAL_PX[0]
                        height=HORIZONTAL_PX[1]
                        role="img"
                        aria-label=move || t("workspace.top_label")
                    ></canvas>
                    <figcaption>
                        {move || {
                            let z = request.with(|r| r.z);
                            t_with("workspace.top_caption", &[("z", &number(z, 1))])
                        }}
                    </figcaption>
                </figure>
            </div>
            <div class="legend" id="map-legend">
                <span class="legend-title">
                    {move || match mode.get() {
                        MapMode::Sensitivity => t("workspace.legend_sensitivity"),
                        MapMode::Dexterity => t("workspace.legend_dexterity"),
                        MapMode::Predicted => t("workspace.legend_predicted"),
                    }}
                </span>
                <span class="legend-bar" style=format!("background: {}", maps::css_gradient())></span>
                <span class="legend-ends">
                    <span>
                        {move || match mode.get() {
                            MapMode::Sensitivity => "0 cm/°".to_owned(),
                            MapMode::Dexterity => t("workspace.legend_dexterity_zero"),
                            MapMode::Predicted => "0 cm".to_owned(),
                        }}
                    </span>
                    <span id="map-scale-top">{top}</span>
                </span>
            </div>
            <p class="explain" hidden=move || mode.get() != MapMode::Sensitivity>
                {move || t("workspace.sensitivity_note")}
            </p>
            <p class="explain" id="map-predicted-note" hidden=move || mode.get() != MapMode::Predicted>
                {move || t("workspace.predicted_note")}
            </p>
            <p class="explain" id="map-dexterity-note" hidden=move || mode.get() != MapMode::Dexterity>
                {move || t("workspace.dexterity_note")}
                {move || t_with("workspace.single_pitch", &[("n", &single.get())])}
            </p>
            <div class="map-actions">
                <button type="button" id="map-png" class="view-button" on:click=on_png>
                    {move || t("workspace.save_png")}
                </button>
                <span id="map-png-note" role="status">
                    {move || {
                        png_note
                            .with(|n| {
                                n.as_ref()
                                    .map(|n| match n {
                                        PngNote::Downloaded => t("workspace.png_downloaded"),
                                        PngNote::NotDrawn => t("workspace.png_not_drawn"),
                                        PngNote::Failed(why) => why.clone(),
                                    })
                            })
                    }}
                </span>
            </div>
            <p class="timing">
                {move || {
                    ms.get()
                        .map(|m| {
                            let (v, h) = counts.get();
                            let points = maps::VERTICAL_SIZE[0] * maps::VERTICAL_SIZE[1]
                                + maps::HORIZONTAL_SIZE[0] * maps::HORIZONTAL_SIZE[1];
                            let ms = number(m as f32, 1);
                            let args: [(&str, &dyn Display); 4] =
                                [("points", &points), ("ms", &ms), ("v", &v), ("h", &h)];
                            t_with("workspace.timing", &args)
                        })
                        .unwrap_or_default()
                }}
            </p>
        </section>
    }
}

/// The two sections side by side under a caption line, as a PNG `data:` URL.
fn maps_png(
    vertical: &HtmlCanvasElement,
    horizontal: &HtmlCanvasElement,
    caption: &str,
) -> Option<String> {
    const GAP: u32 = 16;
    const CAPTION: u32 = 28;
    let canvas: HtmlCanvasElement = document().create_element("canvas").ok()?.dyn_into().ok()?;
    let (w, h) = (
        vertical.width() + GAP + horizontal.width(),
        vertical.height().max(horizontal.height()) + CAPTION,
    );
    canvas.set_width(w);
    canvas.set_height(h);
    let ctx = context(&canvas)?;
    ctx.set_fill_style_str("#ffffff");
    ctx.fill_rect(0.0, 0.0, f64::from(w), f64::from(h));
    ctx.set_fill_style_str("#1e293b");
    ctx.set_font("14px sans-serif");
    ctx.fill_text(caption, 4.0, 18.0).ok()?;
    let top = f64::from(CAPTION);
    ctx.draw_image_with_html_canvas_element(vertical, 0.0, top)
        .ok()?;
    ctx.draw_image_with_html_canvas_element(horizontal, f64::from(vertical.width() + GAP), top)
        .ok()?;
    canvas.to_data_url_with_type("image/png").ok()
}

fn now_ms() -> f64 {
    window().performance().map_or(0.0, |p| p.now())
}

/// Paints a section into `canvas` (`px` its drawing-buffer size) with its overlay.
fn paint(canvas: &HtmlCanvasElement, px: [u32; 2], section: &Section, top: f32, marks: &Marks) {
    let Some(ctx) = context(canvas) else {
        return;
    };
    let [nu, nv] = section.grid.size;
    let mut rgba = vec![0u8; nu * nv * 4];
    for j in 0..nv {
        for i in 0..nu {
            let v = section.at(i, j);
            if !v.is_finite() {
                continue;
            }
            // Image rows run down; the grid's v runs up.
            let at = ((nv - 1 - j) * nu + i) * 4;
            let [r, g, b] = maps::colour(v, top);
            rgba[at..at + 4].copy_from_slice(&[r, g, b, 255]);
        }
    }
    let (w, h) = (f64::from(px[0]), f64::from(px[1]));
    ctx.set_fill_style_str("#ffffff");
    ctx.fill_rect(0.0, 0.0, w, h);
    if let Some(cells) = cell_canvas(&rgba, nu as u32, nv as u32) {
        ctx.set_image_smoothing_enabled(false);
        let _ = ctx.draw_image_with_html_canvas_element_and_dw_and_dh(&cells, 0.0, 0.0, w, h);
    }
    // Section coordinates (cm from the grid's origin) to canvas pixels.
    let span_u = section.grid.step[0] * (nu - 1) as f32;
    let span_v = section.grid.step[1] * (nv - 1) as f32;
    let to_px = |p: [f32; 2]| {
        (
            f64::from(p[0] / span_u) * w,
            h - f64::from(p[1] / span_v) * h,
        )
    };
    let (bx, by) = to_px(marks.base);
    ctx.set_stroke_style_str("rgba(30, 41, 59, 0.55)");
    ctx.set_line_width(1.5);
    ctx.begin_path();
    if marks.table {
        ctx.move_to(0.0, by);
        ctx.line_to(w, by);
        ctx.move_to(bx, 0.0);
        ctx.line_to(bx, h);
    } else {
        ctx.move_to(bx - 8.0, by);
        ctx.line_to(bx + 8.0, by);
        ctx.move_to(bx, by - 8.0);
        ctx.line_to(bx, by + 8.0);
    }
    ctx.stroke();
    ctx.set_fill_style_str("rgba(30, 41, 59, 0.8)");
    ctx.set_font("600 15px system-ui, sans-serif");
    let base = t("workspace.canvas_base");
    if marks.table {
        let _ = ctx.fill_text(&t("workspace.canvas_table"), 8.0, by - 6.0);
        let _ = ctx.fill_text(&base, bx + 6.0, 18.0);
    } else {
        let _ = ctx.fill_text(&base, bx + 6.0, by - 6.0);
    }
    if let Some(at) = marks.target {
        let (tx, ty) = to_px(at);
        ctx.begin_path();
        let _ = ctx.arc(tx, ty, 7.0, 0.0, std::f64::consts::TAU);
        ctx.set_line_width(3.0);
        ctx.set_stroke_style_str("#ffffff");
        ctx.stroke();
        ctx.set_line_width(1.5);
        ctx.set_stroke_style_str("#dc2626");
        ctx.stroke();
        // Keep the label inside the canvas: to the left of the marker near the right edge.
        let lx = if tx > w - 70.0 { tx - 62.0 } else { tx + 10.0 };
        let ly = if ty < 24.0 { ty + 22.0 } else { ty - 8.0 };
        let _ = ctx.fill_text(&t("workspace.canvas_target"), lx, ly);
    }
}

fn context(canvas: &HtmlCanvasElement) -> Option<CanvasRenderingContext2d> {
    canvas.get_context("2d").ok()??.dyn_into().ok()
}

/// A canvas of `w` × `h` pixels holding `rgba`, one pixel per cell, to scale up in one draw.
fn cell_canvas(rgba: &[u8], w: u32, h: u32) -> Option<HtmlCanvasElement> {
    let canvas: HtmlCanvasElement = document().create_element("canvas").ok()?.dyn_into().ok()?;
    canvas.set_width(w);
    canvas.set_height(h);
    let image = web_sys::ImageData::new_with_u8_clamped_array_and_sh(Clamped(rgba), w, h).ok()?;
    context(&canvas)?.put_image_data(&image, 0.0, 0.0).ok()?;
    Some(canvas)
}
