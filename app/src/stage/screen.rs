//! A [`Stage`] drawn on the page's canvas: the wgpu renderer, the axis numbers laid over the
//! canvas, and the figures the tests and `cargo xtask bench` read from the canvas's attributes
//! (`data-moving`, `data-first-frame-ms`, `data-frames`, `data-frame-script-ms`, and
//! `data-handle-at`: where the target's handle was drawn, "x y" in CSS px, for a test to grab;
//! and what the last frame drew of a program and the hand: `data-path`, the planned path's
//! points, `data-trail`, the trail's, `data-jaw`, the jaws' opening from 0 closed to 1 open, and
//! `data-roll`, the hand's roll in degrees — each rewritten only when it changes).
//!
//! The renderer exists only in the wasm build; on the host a screen only moves the stage on, so
//! that the component compiles there too.

use web_sys::{Element, HtmlCanvasElement};

#[cfg(target_arch = "wasm32")]
use crate::render::{Camera, Renderer, Scene, axis_labels};

use super::Stage;

/// Where a stage is drawn: the canvas, its renderer and the figures read from it.
pub struct Screen {
    canvas: HtmlCanvasElement,
    /// The overlay holding the axis numbers, one span per [`crate::render::axis_labels`] entry,
    /// in order.
    #[cfg_attr(not(target_arch = "wasm32"), allow(dead_code))]
    labels: Option<Element>,
    #[cfg(target_arch = "wasm32")]
    renderer: Option<Renderer>,
    /// Whether the canvas needs drawing whatever the stage says (a new renderer).
    #[cfg(target_arch = "wasm32")]
    stale: bool,
    /// When the last frame began (ms on the page's clock).
    last_ms: f64,
    #[cfg(target_arch = "wasm32")]
    first_frame_ms: Option<f64>,
    /// Frames drawn, and the time their callbacks spent (ms).
    #[cfg(target_arch = "wasm32")]
    frames: u64,
    #[cfg(target_arch = "wasm32")]
    frame_script_ms: f64,
    /// The handle's place last written to `data-handle-at` (CSS px): rewritten only when it
    /// moves, so a frame of the arm moving formats nothing for it.
    #[cfg(target_arch = "wasm32")]
    handle_at: Option<[f64; 2]>,
    /// What `data-path`, `data-trail`, `data-jaw` and `data-roll` last said (the jaw in
    /// hundredths, the roll in tenths of a degree), so a frame that changes none formats nothing.
    #[cfg(target_arch = "wasm32")]
    marks: Option<[i64; 4]>,
    /// A picture of the next frame asked for: handed its PNG `data:` URL (`None`: no renderer).
    capture: Option<Box<dyn FnOnce(Option<String>)>>,
}

impl Screen {
    /// A screen on `canvas` with the axis numbers in `labels`, its clock starting at `now_ms`;
    /// nothing is drawn until it has a renderer (`set_renderer`, wasm only).
    #[must_use]
    pub fn new(canvas: HtmlCanvasElement, labels: Option<Element>, now_ms: f64) -> Self {
        Self {
            canvas,
            labels,
            #[cfg(target_arch = "wasm32")]
            renderer: None,
            #[cfg(target_arch = "wasm32")]
            stale: true,
            last_ms: now_ms,
            #[cfg(target_arch = "wasm32")]
            first_frame_ms: None,
            #[cfg(target_arch = "wasm32")]
            frames: 0,
            #[cfg(target_arch = "wasm32")]
            frame_script_ms: 0.0,
            #[cfg(target_arch = "wasm32")]
            handle_at: None,
            #[cfg(target_arch = "wasm32")]
            marks: None,
            capture: None,
        }
    }

    /// Asks for a PNG of the view: the next frame is drawn whatever changed, and `done` gets its
    /// `data:` URL, read in the same task as the drawing (before the browser may clear a WebGL
    /// canvas), or `None` when there is no 3D view.
    pub fn capture(&mut self, done: impl FnOnce(Option<String>) + 'static) {
        self.capture = Some(Box::new(done));
        #[cfg(target_arch = "wasm32")]
        {
            self.stale = true;
        }
    }

    /// The canvas it draws on.
    #[must_use]
    pub fn canvas(&self) -> &HtmlCanvasElement {
        &self.canvas
    }

    /// Draws with `renderer` from now on (the first one, or one after the device was lost).
    #[cfg(target_arch = "wasm32")]
    pub fn set_renderer(&mut self, renderer: Renderer) {
        self.renderer = Some(renderer);
        self.stale = true;
    }

    /// One animation frame at `now_ms`: moves the stage on, then redraws if anything changed.
    /// Returns whether the graphics device was lost (the caller then starts a new renderer).
    pub fn frame(&mut self, stage: &mut Stage, now_ms: f64) -> bool {
        let seconds = ((now_ms - self.last_ms) / 1000.0) as f32;
        self.last_ms = now_ms;
        let was_moving = stage.is_moving();
        stage.advance(seconds);
        let moving = stage.is_moving();
        if moving != was_moving || stage.has_changed() {
            let _ = self
                .canvas
                .set_attribute("data-moving", if moving { "true" } else { "false" });
        }
        self.draw(stage, now_ms)
    }

    #[cfg(target_arch = "wasm32")]
    fn draw(&mut self, stage: &mut Stage, now_ms: f64) -> bool {
        if self.renderer.as_ref().is_some_and(Renderer::is_lost) {
            // The device is gone: drop it; the caller starts a new renderer on the same canvas.
            self.renderer = None;
            return true;
        }
        let Some(renderer) = self.renderer.as_mut() else {
            if let Some(done) = self.capture.take() {
                done(None);
            }
            return false;
        };
        let canvas = &self.canvas;
        let scale = leptos::prelude::window().device_pixel_ratio().min(2.0);
        let (w, h) = (
            f64::from(canvas.client_width()),
            f64::from(canvas.client_height()),
        );
        let before = (canvas.width(), canvas.height());
        renderer.resize(w, h, scale);
        let resized = before != (canvas.width(), canvas.height());
        if !(stage.has_changed() || self.stale || resized) {
            return false;
        }
        let scene = stage.scene();
        renderer.render(&scene);
        mark(canvas, &mut self.marks, &scene);
        if let Some(done) = self.capture.take() {
            done(canvas.to_data_url_with_type("image/png").ok());
        }
        if let Some(labels) = &self.labels {
            place_labels(labels, stage.camera(), w, h);
        }
        let handle_at = stage.handle_at([w, h]);
        if handle_at != self.handle_at {
            self.handle_at = handle_at;
            let _ = match handle_at {
                Some([x, y]) => canvas.set_attribute("data-handle-at", &format!("{x:.1} {y:.1}")),
                None => canvas.remove_attribute("data-handle-at"),
            };
        }
        stage.drawn();
        self.stale = false;
        if self.first_frame_ms.is_none() {
            self.first_frame_ms = Some(now_ms);
            let _ = canvas.set_attribute("data-first-frame-ms", &format!("{now_ms:.0}"));
        }
        // Frames drawn, and the script time their callbacks took in all (ms, from the callback's
        // start to here): what `cargo xtask bench` reads as script time per frame.
        self.frames += 1;
        self.frame_script_ms += crate::link::now_ms() - now_ms;
        let _ = canvas.set_attribute("data-frames", &self.frames.to_string());
        let _ = canvas.set_attribute(
            "data-frame-script-ms",
            &format!("{:.3}", self.frame_script_ms),
        );
        false
    }

    #[cfg(not(target_arch = "wasm32"))]
    #[allow(clippy::unused_self)]
    fn draw(&mut self, stage: &mut Stage, _: f64) -> bool {
        if let Some(done) = self.capture.take() {
            done(None);
        }
        stage.drawn();
        false
    }
}

/// Writes what `scene` drew of a program and the hand onto `canvas` where it differs from
/// `marks` (what was written last), and keeps it there.
#[cfg(target_arch = "wasm32")]
fn mark(canvas: &HtmlCanvasElement, marks: &mut Option<[i64; 4]>, scene: &Scene) {
    let now = [
        scene.path.as_ref().map_or(0, |p| p.len() as i64),
        scene.trail.len() as i64,
        (scene.gripper_open * 100.0).round() as i64,
        (scene.wrist_roll.to_degrees() * 10.0).round() as i64,
    ];
    let before = marks.replace(now);
    let names = ["data-path", "data-trail", "data-jaw", "data-roll"];
    for (k, name) in names.into_iter().enumerate() {
        if before.is_some_and(|b| b[k] == now[k]) {
            continue;
        }
        let text = match k {
            2 => format!("{:.2}", now[k] as f64 / 100.0),
            3 => format!("{:.1}", now[k] as f64 / 10.0),
            _ => now[k].to_string(),
        };
        let _ = canvas.set_attribute(name, &text);
    }
}

/// Moves each axis number over the point it names (CSS px), hiding those off the view.
#[cfg(target_arch = "wasm32")]
fn place_labels(labels: &Element, camera: &Camera, width: f64, height: f64) {
    if width < 1.0 || height < 1.0 {
        return;
    }
    let aspect = (width / height) as f32;
    let mut span = labels.first_element_child();
    for (point, _) in axis_labels() {
        let Some(el) = span else {
            return;
        };
        match camera.to_viewport(point, aspect) {
            Some([x, y]) if x.abs() <= 1.0 && y.abs() <= 1.0 => {
                let px = (f64::from(x) + 1.0) * 0.5 * width;
                let py = (1.0 - f64::from(y)) * 0.5 * height;
                let _ = el.set_attribute(
                    "style",
                    &format!("transform: translate({px:.1}px, {py:.1}px) translate(-50%, -50%)"),
                );
                let _ = el.remove_attribute("hidden");
            }
            _ => {
                let _ = el.set_attribute("hidden", "");
            }
        }
        span = el.next_element_sibling();
    }
}
