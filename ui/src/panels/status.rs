//! What the window reports without being asked: the status bar, and the notices over the
//! canvas's top. Both only read.

use crate::document::Document;
use crate::palette;
use crate::state::{Level, Notice, Preview};
use crate::worker::{JobKind, Status};
use egui::Color32;
use std::path::Path;

/// The status bar: the pixel under the cursor (`hover`, image coordinates), the zoom
/// (screen points per image pixel), a file being opened, and what the worker is doing.
pub fn bar(
    ui: &mut egui::Ui,
    doc: Option<&Document>,
    hover: Option<[f32; 2]>,
    zoom: f32,
    opening: Option<&Path>,
    worker: &Status,
    preview: &Preview,
) {
    egui::Panel::bottom("status").show(ui, |ui| {
        ui.horizontal(|ui| {
            if let (Some(doc), Some(h)) = (doc, hover) {
                let (w, hgt) = doc.size();
                let (x, y) = (h[0].floor(), h[1].floor());
                if x >= 0.0 && y >= 0.0 && (x as usize) < w && (y as usize) < hgt {
                    let (x, y) = (x as usize, y as usize);
                    let p = doc.image.get(x, y);
                    ui.monospace(format!(
                        "x {x:>5} y {y:>5}  RGB {:.4} {:.4} {:.4}  A {:.2}  mask {:.2}",
                        p[0],
                        p[1],
                        p[2],
                        p[3],
                        doc.mask.get(x, y)
                    ));
                    ui.separator();
                }
            }
            ui.monospace(format!(
                "{:.0}%",
                zoom * ui.ctx().pixels_per_point() * 100.0
            ));
            ui.separator();
            if let Some(path) = opening {
                ui.add(egui::Spinner::new());
                ui.label(format!("opening {}…", path.display()));
                ui.separator();
            }
            if let Some(kind) = worker.running {
                ui.add(egui::Spinner::new());
                let what = match kind {
                    JobKind::Preview => format!("preview 1/{}", worker.factor.max(1)),
                    JobKind::Refine => "full resolution".to_string(),
                    JobKind::Export => "export".to_string(),
                };
                ui.label(format!("computing {} ({what})", worker.stage));
                ui.add(
                    egui::ProgressBar::new(worker.fraction)
                        .desired_width(120.0)
                        .show_percentage(),
                );
            } else if let Some(m) = &preview.maps {
                let res = if m.geometry.factor == 1 {
                    "full resolution".to_string()
                } else {
                    format!("preview 1/{}", m.geometry.factor)
                };
                ui.label(format!("maps: {res}"));
            }
            if let Some((stage, d)) = worker.last_stage.as_ref().filter(|_| doc.is_some()) {
                ui.separator();
                ui.label(format!(
                    "last stage: {stage} {:.0} ms",
                    d.as_secs_f64() * 1000.0
                ));
            }
            if let Some(e) = &preview.elapsed {
                ui.label(format!("(job {:.0} ms)", e.as_secs_f64() * 1000.0));
            }
            if doc.is_some_and(|d| d.is_dirty()) {
                ui.separator();
                ui.label("unsaved");
            }
        });
    });
}

/// The colour of a notice.
pub fn colour(level: Level) -> Color32 {
    match level {
        Level::Info => palette::INFO,
        Level::Warning => palette::WARNING,
        Level::Error => palette::ERROR,
    }
}

/// Over the top of the canvas (`rect`): the worker's error or hint, empty maps, what the
/// quad still needs, and the recent notices; and the veil while a file is dragged over.
pub fn notices(
    ui: &egui::Ui,
    rect: egui::Rect,
    doc: Option<&Document>,
    preview: &Preview,
    notices: &[Notice],
) {
    let mut y = rect.top() + 8.0;
    let mut lines: Vec<(Color32, String)> = Vec::new();
    if let Some(e) = &preview.error {
        let c = if preview.error_is_hint {
            palette::INFO
        } else {
            palette::ERROR
        };
        lines.push((c, e.clone()));
    }
    if let Some(m) = &preview.maps {
        // Empty maps, an idle θ* search and a wavelength under the floor change what the
        // artist sees; the reduced preview factor does not.
        for w in m
            .warnings
            .iter()
            .filter(|w| w.contains("empty") || w.contains("smallest wavelength"))
        {
            lines.push((palette::WARNING, w.clone()));
        }
    }
    if let Some(d) = doc {
        match d.params.projection.quad {
            None => lines.push((
                palette::INFO,
                "No quad yet: press Q and click its four corners on the receiving surface.".into(),
            )),
            Some(q) => {
                if let Err(e) = caustics::projection::validate_quad(&q) {
                    lines.push((palette::ERROR, e.to_string()));
                }
            }
        }
    }
    lines.extend(notices.iter().map(|n| (colour(n.level), n.text.clone())));
    for (i, (c, text)) in lines.into_iter().enumerate() {
        let area = egui::Area::new(egui::Id::unique(("notice", i)))
            .order(egui::Order::Foreground)
            .fixed_pos(egui::pos2(rect.left() + 8.0, y))
            .interactable(false);
        let r = area.show(ui.ctx(), |ui| {
            egui::Frame::popup(ui.style()).show(ui, |ui| {
                ui.set_max_width(rect.width() - 40.0);
                ui.colored_label(c, text);
            });
        });
        y += r.response.rect.height() + 4.0;
    }
    if ui.ctx().input(|i| !i.raw.hovered_files.is_empty()) {
        ui.painter().rect_filled(rect, 0.0, palette::DROP_VEIL);
        ui.painter().text(
            rect.center(),
            egui::Align2::CENTER_CENTER,
            "Drop to open",
            egui::FontId::proportional(24.0),
            palette::DROP_TEXT,
        );
    }
}
