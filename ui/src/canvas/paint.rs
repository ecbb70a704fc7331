//! Drawing the canvas: the image through the GPU composite (or an egui texture without a
//! GPU), the depth and map views, and the overlays (quad with its corner order, the shadow
//! a draft quad came from, corners being placed, brush outline). Everything here reads state; nothing changes it.

use super::view::ViewTransform;
use crate::document::Document;
use crate::gpu::{
    CanvasCallback, GpuCompositor, GpuLayer, Placement, ShaderMode, UniformInputs, Uniforms,
    GPU_LAYERS,
};
use crate::palette;
use crate::state::{Preview, Tool, UiState, ViewMode};
use caustics::pipeline::MapsOutput;
use caustics::raster::Rect as PxRect;
use eframe::egui_wgpu::RenderState;
use egui::{
    pos2, vec2, Align2, CursorIcon, FontId, Key, PointerButton, Pos2, Rect, Shape, Stroke, Vec2,
};
use std::collections::HashMap;
use std::sync::Arc;

pub const CORNER_NAMES: [&str; 4] = ["1 TL", "2 TR", "3 BR", "4 BL"];
/// How near a quad corner (screen points) a press grabs it; the same distance lights it up.
pub const GRAB_RADIUS: f32 = 10.0;

/// The textures the canvas draws through egui, kept while what they show is unchanged.
#[derive(Default)]
pub struct Textures {
    /// The original image (no GPU composite), under the document's image key.
    original: Option<(u64, egui::TextureHandle)>,
    views: Option<ViewTextures>,
}

/// The depth and map views of one result, with the frame each covers.
struct ViewTextures {
    /// The result they were made from, held so that it cannot be mistaken for a later one.
    of: Arc<MapsOutput>,
    views: HashMap<ViewMode, (egui::TextureHandle, PxRect)>,
}

/// The canvas with no document.
pub fn empty(ui: &egui::Ui, rect: Rect) {
    ui.painter().rect_filled(rect, 0.0, palette::EMPTY_CANVAS);
    caption(
        ui.painter(),
        rect,
        "Open an image or a project (File > Open, or drop a file here)",
        16.0,
    );
}

/// A line of text in the middle of the canvas.
fn caption(painter: &egui::Painter, rect: Rect, text: &str, size: f32) {
    painter.text(
        rect.center(),
        Align2::CENTER_CENTER,
        text,
        FontId::proportional(size),
        palette::CANVAS_TEXT,
    );
}

/// Whether `\` is held to show the original (not while a text field takes the keys).
pub fn showing_original(ctx: &egui::Context) -> bool {
    ctx.input(|i| i.key_down(Key::Backslash)) && !ctx.egui_wants_keyboard_input()
}

/// The image as `look.view` shows it (the original while `\` is held).
#[allow(clippy::too_many_arguments)]
pub fn image(
    ui: &egui::Ui,
    rect: Rect,
    view: &ViewTransform,
    doc: &Document,
    look: &UiState,
    preview: &Preview,
    gpu: Option<&RenderState>,
    textures: &mut Textures,
) {
    let ppp = ui.ctx().pixels_per_point();
    let compare = showing_original(ui.ctx());
    let mode = if compare {
        ViewMode::Original
    } else {
        look.view
    };
    let shader_mode = match mode {
        ViewMode::Composite => ShaderMode::Composite,
        // The GPU's photo has the rebuilt background pasted in (see `app::sync`).
        ViewMode::Original | ViewMode::Background | ViewMode::Depth | ViewMode::Map(_) => {
            ShaderMode::Original
        }
        ViewMode::Mask => ShaderMode::Mask,
        ViewMode::Projected => ShaderMode::Projected,
    };
    let bg = ui.visuals().extreme_bg_color;
    if let Some(rs) = gpu {
        let renderer = rs.renderer.read();
        let Some(comp) = renderer.callback_resources.get::<GpuCompositor>() else {
            return;
        };
        let layers: Vec<_> = doc
            .preview_order(GPU_LAYERS)
            .into_iter()
            .map(|i| (i, doc.layer(i)))
            .collect();
        let inputs = UniformInputs {
            layers: layers
                .iter()
                .enumerate()
                .map(|(slot, (i, l))| GpuLayer {
                    params: if *i == doc.selected_layer() {
                        &doc.params
                    } else {
                        &l.params
                    },
                    visible: l.visible,
                    maps_present: comp.maps_present(slot),
                    map_sizes: comp.map_sizes(slot),
                })
                .collect(),
            mode: shader_mode,
            display: look.display,
            overlay: (look.show_overlay
                && !compare
                && matches!(mode, ViewMode::Composite | ViewMode::Original))
            .then_some((palette::MASK_OVERLAY, look.overlay_opacity)),
            background: [
                bg.r() as f32 / 255.0,
                bg.g() as f32 / 255.0,
                bg.b() as f32 / 255.0,
            ],
            target_is_srgb: rs.target_format.is_srgb(),
        };
        let o = rect.min + view.offset;
        let pl = Placement {
            origin_px: [o.x * ppp, o.y * ppp],
            scale: view.zoom * ppp,
        };
        // Zoomed out, each screen pixel averages up to 4×4 image samples.
        let ss = if pl.scale < 1.0 {
            ((1.0 / pl.scale).ceil() as u32).min(4)
        } else {
            1
        };
        let uniforms = Uniforms::new(&inputs, doc.size(), comp.texture_size(), pl, ss);
        drop(renderer);
        ui.painter()
            .add(eframe::egui_wgpu::Callback::new_paint_callback(
                rect,
                CanvasCallback {
                    uniforms,
                    format: rs.target_format,
                },
            ));
    } else {
        // No GPU (headless logic tests): the original image through an egui texture.
        ui.painter().rect_filled(rect, 0.0, bg);
        let size = doc.size();
        let tex = original_texture(ui.ctx(), doc, &mut textures.original);
        let r = Rect::from_min_max(
            view.to_screen(rect, [0.0, 0.0]),
            view.to_screen(rect, [size.0 as f32, size.1 as f32]),
        );
        ui.painter().with_clip_rect(rect).image(
            tex,
            r,
            Rect::from_min_max(pos2(0.0, 0.0), pos2(1.0, 1.0)),
            egui::Color32::WHITE,
        );
    }
    // Depth and symmetry maps: drawn over their frame on a darkened image.
    if let ViewMode::Depth | ViewMode::Map(_) = mode {
        let painter = ui.painter().with_clip_rect(rect);
        painter.rect_filled(rect, 0.0, palette::VIEW_SHADE);
        if let Some((tex, frame)) = view_texture(ui.ctx(), preview, mode, &mut textures.views) {
            let r = Rect::from_min_max(
                view.to_screen(rect, [frame.x as f32, frame.y as f32]),
                view.to_screen(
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
                egui::Color32::WHITE,
            );
            painter.rect_stroke(
                r,
                0.0,
                Stroke::new(1.0, palette::FRAME_OUTLINE),
                egui::StrokeKind::Outside,
            );
        } else {
            caption(&painter, rect, "not computed yet", 15.0);
        }
    }
}

/// The quad, the corners placed so far, the brush outline, and the cursor.
#[allow(clippy::too_many_arguments)]
pub fn overlays(
    ui: &egui::Ui,
    rect: Rect,
    response: &egui::Response,
    view: &ViewTransform,
    doc: &Document,
    look: &UiState,
    placing: &[[f32; 2]],
    dragging_corner: Option<usize>,
) {
    let painter = ui.painter().with_clip_rect(rect);
    let to_s = |p: [f64; 2]| view.to_screen(rect, [p[0] as f32, p[1] as f32]);
    let show_quad = look.tool == Tool::Quad || look.show_overlay;
    // The shadow a draft quad was found from, under the quad, while the quad tool is on.
    // One mesh, not anti-aliased rectangles: their feathered edges would leave seams
    // between the rows.
    if let (Some(m), Tool::Quad) = (doc.draft_shadow(), look.tool) {
        let mut mesh = egui::Mesh::default();
        for r in m.runs() {
            let a = view.to_screen(rect, [r[0] as f32, r[1] as f32]);
            let b = view.to_screen(rect, [r[2] as f32, r[3] as f32]);
            mesh.add_colored_rect(Rect::from_two_pos(a, b), palette::SHADOW_OVERLAY);
        }
        painter.add(Shape::mesh(mesh));
    }
    // The other layers' quads, dimmed: where their light falls, not editable here.
    if show_quad {
        for i in (0..doc.layer_count()).filter(|&i| i != doc.selected_layer()) {
            let l = doc.layer(i);
            let Some(q) = l.params.projection.quad else {
                continue;
            };
            let pts: Vec<Pos2> = q.iter().map(|c| to_s(*c)).collect();
            let alpha = if l.visible { 0.45 } else { 0.2 };
            painter.add(Shape::closed_line(
                pts,
                Stroke::new(1.0, palette::QUAD.gamma_multiply(alpha)),
            ));
        }
    }
    if let (Some(q), true) = (doc.params.projection.quad, show_quad) {
        let pts: Vec<Pos2> = q.iter().map(|c| to_s(*c)).collect();
        painter.add(Shape::closed_line(
            pts.clone(),
            Stroke::new(1.5, palette::QUAD),
        ));
        // The map's top edge (corners 1 to 2) drawn thicker: the frame's orientation.
        painter.line_segment([pts[0], pts[1]], Stroke::new(3.0, palette::QUAD));
        for (i, p) in pts.iter().enumerate() {
            let hot = dragging_corner == Some(i)
                || (look.tool == Tool::Quad
                    && response
                        .hover_pos()
                        .is_some_and(|h| h.distance(*p) <= GRAB_RADIUS));
            painter.circle(
                *p,
                if hot { 7.0 } else { 5.0 },
                palette::HANDLE_FILL,
                Stroke::new(2.0, palette::QUAD),
            );
            let c = pts.iter().fold(Vec2::ZERO, |a, p| a + p.to_vec2()) / 4.0;
            let out = (*p - c.to_pos2()).normalized();
            label(
                &painter,
                *p + out * 12.0,
                out,
                CORNER_NAMES[i],
                palette::QUAD,
            );
        }
    }
    // Corners placed so far, and the rubber band to the cursor.
    if !placing.is_empty() {
        let mut pts: Vec<Pos2> = placing.iter().map(|p| view.to_screen(rect, *p)).collect();
        if let Some(h) = response.hover_pos() {
            pts.push(h);
        }
        painter.add(Shape::line(pts.clone(), Stroke::new(1.5, palette::PLACING)));
        for (i, p) in placing.iter().enumerate() {
            let s = view.to_screen(rect, *p);
            painter.circle(
                s,
                5.0,
                palette::PLACING,
                Stroke::new(1.5, palette::PLACING_OUTLINE),
            );
            label(
                &painter,
                s + vec2(8.0, -8.0),
                vec2(1.0, -1.0),
                CORNER_NAMES[i],
                palette::PLACING,
            );
        }
        painter.text(
            rect.left_top() + vec2(10.0, 10.0),
            Align2::LEFT_TOP,
            format!(
                "Click corner {} ({}) — Esc cancels",
                placing.len() + 1,
                ["top-left", "top-right", "bottom-right", "bottom-left"][placing.len()]
            ),
            FontId::proportional(14.0),
            palette::PLACING,
        );
    }
    // The brush outline (outer radius, and where the hardness ramp starts).
    let space = ui.input(|i| i.key_down(Key::Space));
    if let (Tool::Brush | Tool::Eraser, Some(h), false) = (look.tool, response.hover_pos(), space) {
        let brush = look.brush;
        let r = brush.radius * view.zoom;
        painter.circle_stroke(h, r, Stroke::new(2.5, palette::BRUSH_SHADOW));
        painter.circle_stroke(h, r, Stroke::new(1.0, palette::BRUSH));
        if brush.hardness < 1.0 && r * brush.hardness > 2.0 {
            painter.circle_stroke(
                h,
                r * brush.hardness,
                Stroke::new(1.0, palette::BRUSH_INNER),
            );
        }
        if look.tool == Tool::Eraser {
            painter.line_segment(
                [h - vec2(4.0, 0.0), h + vec2(4.0, 0.0)],
                Stroke::new(1.0, palette::BRUSH),
            );
        }
        ui.ctx().set_cursor_icon(CursorIcon::None);
    } else if response.hovered() {
        let icon = match look.tool {
            _ if response.dragged_by(PointerButton::Middle) => CursorIcon::Grabbing,
            _ if space => CursorIcon::Grab,
            Tool::Pan => CursorIcon::Grab,
            Tool::Quad => CursorIcon::Crosshair,
            _ => CursorIcon::Default,
        };
        ui.ctx().set_cursor_icon(icon);
    }
}

/// A small label on a dark plate, placed on the side of `at` that `dir` points to.
fn label(painter: &egui::Painter, at: Pos2, dir: Vec2, text: &str, colour: egui::Color32) {
    let galley = painter.layout_no_wrap(text.to_string(), FontId::proportional(13.0), colour);
    let size = galley.size() + vec2(6.0, 2.0);
    let min = at
        + vec2(
            if dir.x < 0.0 { -size.x } else { 0.0 },
            if dir.y < 0.0 { -size.y } else { 0.0 },
        );
    let r = Rect::from_min_size(min, size);
    painter.rect_filled(r, 3.0, palette::LABEL_PLATE);
    painter.galley(r.min + vec2(3.0, 1.0), galley, colour);
}

/// The original image as an egui texture, for when there is no GPU composite.
fn original_texture(
    ctx: &egui::Context,
    doc: &Document,
    cached: &mut Option<(u64, egui::TextureHandle)>,
) -> egui::TextureId {
    if let Some((key, tex)) = cached.as_ref() {
        if *key == doc.image_key {
            return tex.id();
        }
    }
    let img = &doc.image;
    let rgba: Vec<u8> = img
        .pixels
        .iter()
        .flat_map(|p| {
            let e = |v: f32| (caustics::io::linear_to_srgb(v.clamp(0.0, 1.0)) * 255.0 + 0.5) as u8;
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
    let id = tex.id();
    *cached = Some((doc.image_key, tex));
    id
}

/// The depth map or a symmetry map of the shown result as a grey texture, with the frame
/// (full-resolution pixels) it covers.
fn view_texture(
    ctx: &egui::Context,
    preview: &Preview,
    mode: ViewMode,
    cached: &mut Option<ViewTextures>,
) -> Option<(egui::TextureId, PxRect)> {
    let m = preview.maps.as_ref()?;
    if !cached.as_ref().is_some_and(|c| Arc::ptr_eq(&c.of, m)) {
        *cached = Some(ViewTextures {
            of: m.clone(),
            views: HashMap::new(),
        });
    }
    let views = &mut cached.as_mut().expect("set above").views;
    if let Some((t, r)) = views.get(&mode) {
        return Some((t.id(), *r));
    }
    let plane = match mode {
        ViewMode::Depth => &*m.depth,
        ViewMode::Map(i) => &m.maps[i].as_ref()?.map,
        _ => return None,
    };
    // Depth is in [0, 1]; a map is stretched so its maximum is white, unless it passes 1.
    let scale = if mode == ViewMode::Depth {
        1.0
    } else {
        1.0 / plane.max().clamp(1e-6, 1.0)
    };
    let grey: Vec<u8> = plane
        .data
        .iter()
        .map(|v| ((v * scale).clamp(0.0, 1.0) * 255.0 + 0.5) as u8)
        .collect();
    let ci = egui::ColorImage::from_gray([plane.width, plane.height], &grey);
    let tex = ctx.load_texture(format!("{mode:?}"), ci, egui::TextureOptions::NEAREST);
    let id = tex.id();
    let frame = m.geometry.frame;
    views.insert(mode, (tex, frame));
    Some((id, frame))
}
