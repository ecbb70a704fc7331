//! The canvas: the view transform (zoom around the cursor, pan, fit, 1:1), the brush and
//! eraser, the quad tool, and the drawing of the image through the GPU composite with the
//! overlays on top.
//!
//! The canvas owns its interaction state (the view, the cursor, a corner drag, the corners
//! placed so far) and changes it itself. The document and the session's settings it only
//! reads: [`Canvas::input`] returns the changes it asks for as intents. A frame is `input`,
//! then the app applies the intents, then [`Canvas::paint`], so what is painted is the state
//! after this frame's input.

mod paint;
mod view;

pub use paint::showing_original;
use paint::GRAB_RADIUS;
pub use view::ViewTransform;

use crate::document::{Brush, Document, Edit};
use crate::intent::Intent;
use crate::state::{Preview, Tool, UiState};
use caustics::projection::Quad;
use eframe::egui_wgpu::RenderState;
use egui::{vec2, Key, PointerButton, Pos2, Rect, Sense};

/// The canvas's interaction state.
pub struct Canvas {
    pub view: ViewTransform,
    /// Fit the image on the next frame (after open, or the Fit command).
    fit_pending: bool,
    one_to_one_pending: bool,
    /// Corners clicked so far while placing a quad.
    pub placing: Vec<[f32; 2]>,
    /// The corner being dragged.
    pub dragging_corner: Option<usize>,
    /// Image coordinates under the cursor.
    pub hover: Option<[f32; 2]>,
    /// The canvas's screen rectangle last frame.
    pub rect: Rect,
    textures: paint::Textures,
}

impl Default for Canvas {
    fn default() -> Self {
        Canvas {
            view: ViewTransform::default(),
            fit_pending: true,
            one_to_one_pending: false,
            placing: Vec::new(),
            dragging_corner: None,
            hover: None,
            rect: Rect::from_min_size(Pos2::ZERO, vec2(800.0, 600.0)),
            textures: paint::Textures::default(),
        }
    }
}

/// What [`Canvas::paint`] needs of this frame's [`Canvas::input`].
pub struct CanvasFrame {
    rect: Rect,
    response: egui::Response,
}

impl Canvas {
    /// Takes the remaining space of `ui` and this frame's pointer and keys: moves the view
    /// itself, and returns the edits of the document that the brush and the quad tool make.
    pub fn input(
        &mut self,
        ui: &mut egui::Ui,
        doc: Option<&Document>,
        look: &UiState,
    ) -> (CanvasFrame, Vec<Intent>) {
        let rect = ui.available_rect_before_wrap();
        let response = ui.allocate_rect(rect, Sense::click_and_drag());
        self.rect = rect;
        let mut intents = Vec::new();
        let Some(doc) = doc else {
            return (CanvasFrame { rect, response }, intents);
        };
        if self.fit_pending {
            self.view.fit(rect, doc.size());
            self.fit_pending = false;
        }
        if self.one_to_one_pending {
            self.view.one_to_one(rect, ui.ctx().pixels_per_point());
            self.one_to_one_pending = false;
        }
        let keys_free = !ui.ctx().egui_wants_keyboard_input();
        let (space, events, scroll, zoom, primary_down, press_origin, latest) = ui.input(|i| {
            (
                i.key_down(Key::Space),
                i.events.clone(),
                i.smooth_scroll_delta,
                i.zoom_delta(),
                i.pointer.primary_down(),
                i.pointer.press_origin(),
                i.pointer.latest_pos(),
            )
        });
        // Zoom with the wheel (and pinch / ctrl-wheel) around the cursor.
        if let Some(h) = response.hover_pos() {
            let f = zoom * (scroll.y / 300.0).exp();
            if (f - 1.0).abs() > 1e-4 {
                self.view.zoom_at(rect, h, f);
            }
        }
        // Pan: middle drag anywhere, primary drag with space held or the pan tool.
        let pan_tool = look.tool == Tool::Pan || (space && keys_free);
        if response.dragged_by(PointerButton::Middle)
            || (pan_tool && response.dragged_by(PointerButton::Primary))
        {
            self.view.offset += response.drag_delta();
        }
        self.hover = response.hover_pos().map(|p| self.view.to_image(rect, p));
        let view = self.view;

        let mut began = false;
        match look.tool {
            Tool::Brush | Tool::Eraser if !pan_tool => {
                let down_here = response.is_pointer_button_down_on() && primary_down;
                if down_here && !doc.stroke_active() {
                    let start = press_origin.or(latest).unwrap_or(rect.center());
                    let brush = Brush {
                        erase: look.tool == Tool::Eraser,
                        ..look.brush
                    };
                    intents.push(
                        Edit::StrokeBegin {
                            brush,
                            at: view.to_image(rect, start),
                        }
                        .into(),
                    );
                    began = true;
                }
                if began || doc.stroke_active() {
                    // Every pointer event of the frame, so fast strokes stay smooth.
                    for e in &events {
                        if let egui::Event::PointerMoved(p) = e {
                            intents.push(Edit::StrokeTo(view.to_image(rect, *p)).into());
                        }
                    }
                }
            }
            Tool::Quad if !pan_tool => self.quad_input(&response, rect, doc, &mut intents),
            _ => {}
        }
        // The button is up: the stroke ends (also one begun before the tool changed).
        if (began || doc.stroke_active()) && !primary_down {
            intents.push(Edit::StrokeEnd.into());
        }
        (CanvasFrame { rect, response }, intents)
    }

    fn quad_input(
        &mut self,
        response: &egui::Response,
        rect: Rect,
        doc: &Document,
        intents: &mut Vec<Intent>,
    ) {
        let view = self.view;
        let quad = doc.params.projection.quad;
        let near_corner = |p: Pos2| -> Option<usize> {
            let q = quad?;
            (0..4)
                .map(|i| {
                    (
                        i,
                        view.to_screen(rect, [q[i][0] as f32, q[i][1] as f32])
                            .distance(p),
                    )
                })
                .filter(|(_, d)| *d <= GRAB_RADIUS)
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(i, _)| i)
        };
        if self.placing.is_empty() {
            if response.drag_started_by(PointerButton::Primary) {
                let origin = response
                    .interact_pointer_pos()
                    .map(|p| p - response.drag_delta());
                self.dragging_corner = origin.and_then(near_corner);
            }
            if let (Some(i), Some(mut q), Some(p)) =
                (self.dragging_corner, quad, response.interact_pointer_pos())
            {
                if response.dragged_by(PointerButton::Primary) {
                    let ip = view.to_image(rect, p);
                    q[i] = [ip[0] as f64, ip[1] as f64];
                    intents.push(
                        Edit::SetQuad {
                            quad: Some(q),
                            merge: Some("quad corner"),
                        }
                        .into(),
                    );
                }
            }
            // The drag is one undo step.
            if response.drag_stopped() && self.dragging_corner.take().is_some() {
                intents.push(Intent::Seal);
            }
        }
        if response.clicked_by(PointerButton::Primary) {
            if let Some(p) = response.interact_pointer_pos() {
                if self.placing.is_empty() && near_corner(p).is_some() {
                    return;
                }
                self.placing.push(view.to_image(rect, p));
                if self.placing.len() == 4 {
                    let pts = std::mem::take(&mut self.placing);
                    let q: Quad = std::array::from_fn(|i| [pts[i][0] as f64, pts[i][1] as f64]);
                    intents.push(
                        Edit::SetQuad {
                            quad: Some(q),
                            merge: None,
                        }
                        .into(),
                    );
                }
            }
        }
    }

    /// Draws the document (or the empty canvas) as the session shows it.
    pub fn paint(
        &mut self,
        ui: &egui::Ui,
        frame: &CanvasFrame,
        doc: Option<&Document>,
        look: &UiState,
        preview: &Preview,
        gpu: Option<&RenderState>,
    ) {
        let Some(doc) = doc else {
            paint::empty(ui, frame.rect);
            return;
        };
        paint::image(
            ui,
            frame.rect,
            &self.view,
            doc,
            look,
            preview,
            gpu,
            &mut self.textures,
        );
        paint::overlays(
            ui,
            frame.rect,
            &frame.response,
            &self.view,
            doc,
            look,
            &self.placing,
            self.dragging_corner,
        );
    }

    /// Fits the image in the canvas on the next frame.
    pub fn fit(&mut self) {
        self.fit_pending = true;
    }

    /// One image pixel per screen pixel from the next frame.
    pub fn one_to_one(&mut self) {
        self.one_to_one_pending = true;
    }

    pub fn cancel_placing(&mut self) {
        self.placing.clear();
    }

    /// Forgets the document shown (a new one comes, or none): its textures, a quad being
    /// placed or dragged; the next document is fitted.
    pub fn reset(&mut self) {
        self.placing.clear();
        self.dragging_corner = None;
        self.fit_pending = true;
        self.textures = paint::Textures::default();
    }
}
