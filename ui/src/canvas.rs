//! The canvas: the view transform (zoom around the cursor, pan, fit, 1:1), the brush and
//! eraser, the quad tool, and the drawing of the image through the GPU composite with the
//! overlays (mask tint, quad with its corner order, brush outline) on top.

use crate::app::{EditorApp, ViewMode};
use crate::document::{Brush, Edit};
use crate::gpu::{CanvasCallback, GpuCompositor, Placement, ShaderMode, UniformInputs, Uniforms};
use caustics::projection::Quad;
use egui::{
    pos2, vec2, Align2, Color32, CursorIcon, FontId, Key, PointerButton, Pos2, Rect, Sense, Shape,
    Stroke, Vec2,
};

/// The canvas's tools.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tool {
    Brush,
    Eraser,
    Quad,
    Pan,
}

impl Tool {
    pub fn label(self) -> &'static str {
        match self {
            Tool::Brush => "Brush (B)",
            Tool::Eraser => "Eraser (E)",
            Tool::Quad => "Quad (Q)",
            Tool::Pan => "Pan (H)",
        }
    }
}

/// Screen placement of the image: screen = canvas.min + offset + image · zoom.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewTransform {
    /// Screen points per image pixel.
    pub zoom: f32,
    /// Position of image pixel (0, 0)'s corner relative to the canvas's top-left, points.
    pub offset: Vec2,
}

impl Default for ViewTransform {
    fn default() -> Self {
        ViewTransform {
            zoom: 1.0,
            offset: Vec2::ZERO,
        }
    }
}

impl ViewTransform {
    pub fn to_screen(&self, canvas: Rect, p: [f32; 2]) -> Pos2 {
        canvas.min + self.offset + vec2(p[0], p[1]) * self.zoom
    }

    pub fn to_image(&self, canvas: Rect, s: Pos2) -> [f32; 2] {
        let v = (s - canvas.min - self.offset) / self.zoom;
        [v.x, v.y]
    }

    /// The whole image in the canvas, centred.
    pub fn fit(&mut self, canvas: Rect, size: (usize, usize)) {
        let (w, h) = (size.0.max(1) as f32, size.1.max(1) as f32);
        self.zoom = (canvas.width() / w).min(canvas.height() / h) * 0.97;
        self.offset = (canvas.size() - vec2(w, h) * self.zoom) / 2.0;
    }

    /// Zooms by `factor` keeping the image point under `anchor` in place.
    pub fn zoom_at(&mut self, canvas: Rect, anchor: Pos2, factor: f32) {
        let p = self.to_image(canvas, anchor);
        self.zoom = (self.zoom * factor).clamp(0.01, 64.0);
        self.offset = anchor - canvas.min - vec2(p[0], p[1]) * self.zoom;
    }

    /// One image pixel per physical pixel, keeping the canvas centre in place.
    pub fn one_to_one(&mut self, canvas: Rect, pixels_per_point: f32) {
        let c = canvas.center();
        let f = (1.0 / pixels_per_point) / self.zoom;
        self.zoom_at(canvas, c, f);
    }
}

/// The canvas's interaction state.
pub struct CanvasState {
    pub view: ViewTransform,
    /// Fit the image on the next frame (after open, or the Fit command).
    pub fit_pending: bool,
    pub one_to_one_pending: bool,
    pub tool: Tool,
    pub brush: Brush,
    /// Corners clicked so far while placing a quad.
    pub placing: Vec<[f32; 2]>,
    /// The corner being dragged.
    pub dragging_corner: Option<usize>,
    pub show_overlay: bool,
    pub overlay_opacity: f32,
    /// Image coordinates under the cursor.
    pub hover: Option<[f32; 2]>,
    /// The canvas's screen rectangle last frame.
    pub rect: Rect,
}

impl Default for CanvasState {
    fn default() -> Self {
        CanvasState {
            view: ViewTransform::default(),
            fit_pending: true,
            one_to_one_pending: false,
            tool: Tool::Brush,
            brush: Brush::default(),
            placing: Vec::new(),
            dragging_corner: None,
            show_overlay: true,
            overlay_opacity: 0.35,
            hover: None,
            rect: Rect::from_min_size(Pos2::ZERO, vec2(800.0, 600.0)),
        }
    }
}

pub const CORNER_NAMES: [&str; 4] = ["1 TL", "2 TR", "3 BR", "4 BL"];
const QUAD_COLOUR: Color32 = Color32::from_rgb(255, 210, 60);
const OVERLAY_RGB: [f32; 3] = [1.0, 0.25, 0.35];
const GRAB_RADIUS: f32 = 10.0;

/// A small label on a dark plate, placed on the side of `at` that `dir` points to.
fn label(painter: &egui::Painter, at: Pos2, dir: Vec2, text: &str, colour: Color32) {
    let galley = painter.layout_no_wrap(text.to_string(), FontId::proportional(13.0), colour);
    let size = galley.size() + vec2(6.0, 2.0);
    let min = at
        + vec2(
            if dir.x < 0.0 { -size.x } else { 0.0 },
            if dir.y < 0.0 { -size.y } else { 0.0 },
        );
    let r = Rect::from_min_size(min, size);
    painter.rect_filled(r, 3.0, Color32::from_black_alpha(170));
    painter.galley(r.min + vec2(3.0, 1.0), galley, colour);
}

impl EditorApp {
    /// The canvas in the remaining space of `ui`.
    pub(crate) fn canvas_ui(&mut self, ui: &mut egui::Ui) {
        let rect = ui.available_rect_before_wrap();
        let response = ui.allocate_rect(rect, Sense::click_and_drag());
        self.canvas.rect = rect;
        let Some(size) = self.doc.as_ref().map(|d| d.size()) else {
            ui.painter().rect_filled(rect, 0.0, Color32::from_gray(30));
            ui.painter().text(
                rect.center(),
                Align2::CENTER_CENTER,
                "Open an image or a project (File > Open, or drop a file here)",
                FontId::proportional(16.0),
                Color32::GRAY,
            );
            return;
        };
        if self.canvas.fit_pending {
            self.canvas.view.fit(rect, size);
            self.canvas.fit_pending = false;
        }
        if self.canvas.one_to_one_pending {
            self.canvas
                .view
                .one_to_one(rect, ui.ctx().pixels_per_point());
            self.canvas.one_to_one_pending = false;
        }
        self.canvas_input(ui, &response, rect);
        self.paint_image(ui, rect);
        self.paint_overlays(ui, rect, &response);
    }

    fn canvas_input(&mut self, ui: &mut egui::Ui, response: &egui::Response, rect: Rect) {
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
        let view = &mut self.canvas.view;
        // Zoom with the wheel (and pinch / ctrl-wheel) around the cursor.
        if let Some(h) = response.hover_pos() {
            let f = zoom * (scroll.y / 300.0).exp();
            if (f - 1.0).abs() > 1e-4 {
                view.zoom_at(rect, h, f);
            }
        }
        // Pan: middle drag anywhere, primary drag with space held or the pan tool.
        let pan_tool = self.canvas.tool == Tool::Pan || (space && keys_free);
        if response.dragged_by(PointerButton::Middle)
            || (pan_tool && response.dragged_by(PointerButton::Primary))
        {
            view.offset += response.drag_delta();
        }
        self.canvas.hover = response.hover_pos().map(|p| view.to_image(rect, p));
        let view = *view;
        let Some(doc) = self.doc.as_mut() else { return };

        match self.canvas.tool {
            Tool::Brush | Tool::Eraser if !pan_tool => {
                let down_here = response.is_pointer_button_down_on() && primary_down;
                if down_here && !doc.stroke_active() {
                    let start = press_origin.or(latest).unwrap_or(rect.center());
                    let brush = Brush {
                        erase: self.canvas.tool == Tool::Eraser,
                        ..self.canvas.brush
                    };
                    doc.apply(Edit::StrokeBegin {
                        brush,
                        at: view.to_image(rect, start),
                    });
                }
                if doc.stroke_active() {
                    // Every pointer event of the frame, so fast strokes stay smooth.
                    for e in &events {
                        if let egui::Event::PointerMoved(p) = e {
                            doc.apply(Edit::StrokeTo(view.to_image(rect, *p)));
                        }
                    }
                    if !primary_down {
                        doc.apply(Edit::StrokeEnd);
                    }
                }
            }
            Tool::Quad if !pan_tool => self.quad_input(response, rect, view),
            _ => {}
        }
        if let Some(doc) = self.doc.as_mut() {
            if doc.stroke_active() && !primary_down {
                doc.apply(Edit::StrokeEnd);
            }
        }
    }

    fn quad_input(&mut self, response: &egui::Response, rect: Rect, view: ViewTransform) {
        let Some(doc) = self.doc.as_mut() else { return };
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
        if self.canvas.placing.is_empty() {
            if response.drag_started_by(PointerButton::Primary) {
                let origin = response
                    .interact_pointer_pos()
                    .map(|p| p - response.drag_delta());
                self.canvas.dragging_corner = origin.and_then(near_corner);
            }
            if let (Some(i), Some(q), Some(p)) = (
                self.canvas.dragging_corner,
                quad,
                response.interact_pointer_pos(),
            ) {
                if response.dragged_by(PointerButton::Primary) {
                    let mut q: Quad = q;
                    let ip = view.to_image(rect, p);
                    q[i] = [ip[0] as f64, ip[1] as f64];
                    doc.apply(Edit::SetQuad {
                        quad: Some(q),
                        merge: Some("quad corner"),
                    });
                }
            }
            if response.drag_stopped() && self.canvas.dragging_corner.take().is_some() {
                doc.seal();
            }
        }
        if response.clicked_by(PointerButton::Primary) {
            if let Some(p) = response.interact_pointer_pos() {
                if self.canvas.placing.is_empty() && near_corner(p).is_some() {
                    return;
                }
                self.canvas.placing.push(view.to_image(rect, p));
                if self.canvas.placing.len() == 4 {
                    let pts = std::mem::take(&mut self.canvas.placing);
                    let q: Quad = std::array::from_fn(|i| [pts[i][0] as f64, pts[i][1] as f64]);
                    doc.apply(Edit::SetQuad {
                        quad: Some(q),
                        merge: None,
                    });
                }
            }
        }
    }

    /// The screen-to-framebuffer placement of the image for the shader.
    fn placement(&self, rect: Rect, ppp: f32) -> Placement {
        let o = rect.min + self.canvas.view.offset;
        Placement {
            origin_px: [o.x * ppp, o.y * ppp],
            scale: self.canvas.view.zoom * ppp,
        }
    }

    fn paint_image(&mut self, ui: &mut egui::Ui, rect: Rect) {
        let ppp = ui.ctx().pixels_per_point();
        let compare =
            ui.input(|i| i.key_down(Key::Backslash)) && !ui.ctx().egui_wants_keyboard_input();
        let view = if compare {
            ViewMode::Original
        } else {
            self.ui_state.view
        };
        let shader_mode = match view {
            ViewMode::Composite => ShaderMode::Composite,
            ViewMode::Original | ViewMode::Depth | ViewMode::Map(_) => ShaderMode::Original,
            ViewMode::Mask => ShaderMode::Mask,
            ViewMode::Projected => ShaderMode::Projected,
        };
        let doc = self.doc.as_ref().expect("document");
        let bg = ui.visuals().extreme_bg_color;
        let gpu_ok = self.gpu.is_some();
        if let (true, Some(g)) = (gpu_ok, &self.gpu) {
            let renderer = g.render_state.renderer.read();
            let Some(comp) = renderer.callback_resources.get::<GpuCompositor>() else {
                return;
            };
            let inputs = UniformInputs {
                params: &doc.params,
                maps_present: comp.maps_present(),
                mode: shader_mode,
                display: self.ui_state.display,
                overlay: (self.canvas.show_overlay
                    && !compare
                    && matches!(view, ViewMode::Composite | ViewMode::Original))
                .then_some((OVERLAY_RGB, self.canvas.overlay_opacity)),
                background: [
                    bg.r() as f32 / 255.0,
                    bg.g() as f32 / 255.0,
                    bg.b() as f32 / 255.0,
                ],
                target_is_srgb: g.render_state.target_format.is_srgb(),
            };
            let pl = self.placement(rect, ppp);
            let ss = if pl.scale < 1.0 {
                ((1.0 / pl.scale).ceil() as u32).min(4)
            } else {
                1
            };
            let uniforms = Uniforms::new(
                &inputs,
                doc.size(),
                comp.texture_size(),
                comp.map_sizes(),
                pl,
                ss,
            );
            drop(renderer);
            ui.painter()
                .add(eframe::egui_wgpu::Callback::new_paint_callback(
                    rect,
                    CanvasCallback {
                        uniforms,
                        format: g.render_state.target_format,
                    },
                ));
        } else {
            // No GPU (headless logic tests): the original image through an egui texture.
            ui.painter().rect_filled(rect, 0.0, bg);
            let size = doc.size();
            let tex = self.fallback_texture(ui.ctx());
            let r = Rect::from_min_max(
                self.canvas.view.to_screen(rect, [0.0, 0.0]),
                self.canvas
                    .view
                    .to_screen(rect, [size.0 as f32, size.1 as f32]),
            );
            ui.painter().with_clip_rect(rect).image(
                tex,
                r,
                Rect::from_min_max(pos2(0.0, 0.0), pos2(1.0, 1.0)),
                Color32::WHITE,
            );
        }
        // Depth and symmetry maps: drawn over their frame on a darkened image.
        if let ViewMode::Depth | ViewMode::Map(_) = view {
            let painter = ui.painter().with_clip_rect(rect);
            painter.rect_filled(rect, 0.0, Color32::from_black_alpha(190));
            if let Some((tex, frame)) = self.view_texture(ui.ctx(), view) {
                let r = Rect::from_min_max(
                    self.canvas
                        .view
                        .to_screen(rect, [frame.x as f32, frame.y as f32]),
                    self.canvas.view.to_screen(
                        rect,
                        [
                            (frame.x + frame.width as i64) as f32,
                            (frame.y + frame.height as i64) as f32,
                        ],
                    ),
                );
                painter.image(
                    tex,
                    r,
                    Rect::from_min_max(pos2(0.0, 0.0), pos2(1.0, 1.0)),
                    Color32::WHITE,
                );
                painter.rect_stroke(
                    r,
                    0.0,
                    Stroke::new(1.0, Color32::from_gray(120)),
                    egui::StrokeKind::Outside,
                );
            } else {
                painter.text(
                    rect.center(),
                    Align2::CENTER_CENTER,
                    "not computed yet",
                    FontId::proportional(15.0),
                    Color32::GRAY,
                );
            }
        }
    }

    fn paint_overlays(&mut self, ui: &mut egui::Ui, rect: Rect, response: &egui::Response) {
        let painter = ui.painter().with_clip_rect(rect);
        let view = self.canvas.view;
        let Some(doc) = self.doc.as_ref() else { return };
        let to_s = |p: [f64; 2]| view.to_screen(rect, [p[0] as f32, p[1] as f32]);
        let show_quad = self.canvas.tool == Tool::Quad || self.canvas.show_overlay;
        if let (Some(q), true) = (doc.params.projection.quad, show_quad) {
            let pts: Vec<Pos2> = q.iter().map(|c| to_s(*c)).collect();
            let stroke = Stroke::new(1.5, QUAD_COLOUR);
            painter.add(Shape::closed_line(pts.clone(), stroke));
            // The map's top edge (corners 1 to 2) drawn thicker: the frame's orientation.
            painter.line_segment([pts[0], pts[1]], Stroke::new(3.0, QUAD_COLOUR));
            for (i, p) in pts.iter().enumerate() {
                let hot = self.canvas.dragging_corner == Some(i)
                    || (self.canvas.tool == Tool::Quad
                        && response
                            .hover_pos()
                            .is_some_and(|h| h.distance(*p) <= GRAB_RADIUS));
                painter.circle(
                    *p,
                    if hot { 7.0 } else { 5.0 },
                    Color32::from_black_alpha(160),
                    Stroke::new(2.0, QUAD_COLOUR),
                );
                let c = pts.iter().fold(Vec2::ZERO, |a, p| a + p.to_vec2()) / 4.0;
                let out = (*p - c.to_pos2()).normalized();
                label(&painter, *p + out * 12.0, out, CORNER_NAMES[i], QUAD_COLOUR);
            }
        }
        // Corners placed so far, and the rubber band to the cursor.
        if !self.canvas.placing.is_empty() {
            let mut pts: Vec<Pos2> = self
                .canvas
                .placing
                .iter()
                .map(|p| view.to_screen(rect, *p))
                .collect();
            if let Some(h) = response.hover_pos() {
                pts.push(h);
            }
            painter.add(Shape::line(pts.clone(), Stroke::new(1.5, Color32::WHITE)));
            for (i, p) in self.canvas.placing.iter().enumerate() {
                let s = view.to_screen(rect, *p);
                painter.circle(s, 5.0, Color32::WHITE, Stroke::new(1.5, Color32::BLACK));
                label(
                    &painter,
                    s + vec2(8.0, -8.0),
                    vec2(1.0, -1.0),
                    CORNER_NAMES[i],
                    Color32::WHITE,
                );
            }
            painter.text(
                rect.left_top() + vec2(10.0, 10.0),
                Align2::LEFT_TOP,
                format!(
                    "Click corner {} ({}) — Esc cancels",
                    self.canvas.placing.len() + 1,
                    ["top-left", "top-right", "bottom-right", "bottom-left"]
                        [self.canvas.placing.len()]
                ),
                FontId::proportional(14.0),
                Color32::WHITE,
            );
        }
        // The brush outline (outer radius, and where the hardness ramp starts).
        let space = ui.input(|i| i.key_down(Key::Space));
        if let (Tool::Brush | Tool::Eraser, Some(h), false) =
            (self.canvas.tool, response.hover_pos(), space)
        {
            let r = self.canvas.brush.radius * view.zoom;
            painter.circle_stroke(h, r, Stroke::new(2.5, Color32::from_black_alpha(150)));
            painter.circle_stroke(h, r, Stroke::new(1.0, Color32::WHITE));
            if self.canvas.brush.hardness < 1.0 && r * self.canvas.brush.hardness > 2.0 {
                painter.circle_stroke(
                    h,
                    r * self.canvas.brush.hardness,
                    Stroke::new(1.0, Color32::from_white_alpha(90)),
                );
            }
            if self.canvas.tool == Tool::Eraser {
                painter.line_segment(
                    [h - vec2(4.0, 0.0), h + vec2(4.0, 0.0)],
                    Stroke::new(1.0, Color32::WHITE),
                );
            }
            ui.ctx().set_cursor_icon(CursorIcon::None);
        } else if response.hovered() {
            let icon = match self.canvas.tool {
                _ if response.dragged_by(PointerButton::Middle) => CursorIcon::Grabbing,
                _ if space => CursorIcon::Grab,
                Tool::Pan => CursorIcon::Grab,
                Tool::Quad => CursorIcon::Crosshair,
                _ => CursorIcon::Default,
            };
            ui.ctx().set_cursor_icon(icon);
        }
    }
}

impl EditorApp {
    /// The original image as an egui texture, for when there is no GPU composite.
    pub(crate) fn fallback_texture(&mut self, ctx: &egui::Context) -> egui::TextureId {
        let doc = self.doc.as_ref().expect("document");
        if self
            .fallback_tex
            .as_ref()
            .is_none_or(|(k, _)| *k != doc.image_key)
        {
            let img = &doc.image;
            let rgba: Vec<u8> = img
                .pixels
                .iter()
                .flat_map(|p| {
                    let e = |v: f32| {
                        (caustics::io::linear_to_srgb(v.clamp(0.0, 1.0)) * 255.0 + 0.5) as u8
                    };
                    [
                        e(p[0]),
                        e(p[1]),
                        e(p[2]),
                        (p[3].clamp(0.0, 1.0) * 255.0 + 0.5) as u8,
                    ]
                })
                .collect();
            let ci = egui::ColorImage::from_rgba_unmultiplied([img.width, img.height], &rgba);
            let tex = ctx.load_texture("original", ci, egui::TextureOptions::LINEAR);
            self.fallback_tex = Some((doc.image_key, tex));
        }
        self.fallback_tex.as_ref().expect("texture").1.id()
    }

    /// The depth map or a symmetry map of the shown result as a grey texture, with the
    /// frame (full-resolution pixels) it covers.
    pub(crate) fn view_texture(
        &mut self,
        ctx: &egui::Context,
        view: ViewMode,
    ) -> Option<(egui::TextureId, caustics::raster::Rect)> {
        let m = self.preview.maps.clone()?;
        let gen = self.preview.generation;
        if let Some((g, t, r)) = self.preview.textures.get(&view) {
            if *g == gen {
                return Some((t.id(), *r));
            }
        }
        let plane = match view {
            ViewMode::Depth => m.depth.clone(),
            ViewMode::Map(i) => std::sync::Arc::new(m.maps[i].as_ref()?.map.clone()),
            _ => return None,
        };
        let max = plane.max().max(1e-6);
        let scale = if view == ViewMode::Depth {
            1.0
        } else {
            1.0 / max.min(1.0)
        };
        let grey: Vec<u8> = plane
            .data
            .iter()
            .map(|v| ((v * scale).clamp(0.0, 1.0) * 255.0 + 0.5) as u8)
            .collect();
        let ci = egui::ColorImage::from_gray([plane.width, plane.height], &grey);
        let tex = ctx.load_texture(format!("{view:?}"), ci, egui::TextureOptions::NEAREST);
        let id = tex.id();
        let frame = m.geometry.frame;
        self.preview.textures.insert(view, (gen, tex, frame));
        Some((id, frame))
    }
}
