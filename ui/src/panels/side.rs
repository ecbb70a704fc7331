//! The side panel: tools, the layers, the selected layer's glass, the caustic's parameters, the view and the export settings.

use super::sliders::{sliders, Group, SESSION};
use super::{glass, layers, params};
use crate::document::{Document, Edit};
use crate::intent::Intent;
use crate::settings::UserPreset;
use crate::state::{Preview, Tool, UiState, ViewMode};
use caustics::io::{ExportColour, Highlights};
use egui::RichText;

const ROLLOFF: &str = "Display tone curve: roll highlights off smoothly instead of clipping \
    them (for HDR images). Display only.";

/// The side panel over the document (if any) and the session's settings. `placing` is the
/// number of quad corners placed so far; `exporting` disables a second export.
pub fn show(
    ui: &mut egui::Ui,
    doc: Option<&Document>,
    look: &UiState,
    preview: &Preview,
    placing: usize,
    exporting: bool,
    presets: &[&UserPreset],
) -> Vec<Intent> {
    let mut intents = Vec::new();
    let mut u = *look;
    egui::Panel::right("side")
        .default_size(300.0)
        .resizable(true)
        .show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                let draft = doc.is_some_and(|d| d.quad_is_draft());
                tools(ui, &mut u, placing, draft, &mut intents);
                ui.separator();
                if let Some(doc) = doc {
                    intents.extend(layers::show(ui, doc, presets));
                    ui.separator();
                    let id = doc.layer_id(doc.selected_layer());
                    let lying = preview
                        .glass
                        .iter()
                        .find(|(l, _)| *l == id)
                        .map(|(_, g)| g.lying);
                    intents.extend(glass::show(ui, &doc.params, lying));
                    ui.separator();
                    intents.extend(params::show(ui, &doc.params, preview));
                    ui.separator();
                }
                display(ui, &mut u);
                ui.separator();
                export(ui, &mut u, doc.is_some() && !exporting, &mut intents);
            });
        });
    intents.extend(session_changes(look, &u));
    intents
}

/// The intents that take the session's settings from `before` to `after`.
pub fn session_changes(before: &UiState, after: &UiState) -> Vec<Intent> {
    let mut intents = Vec::new();
    if after.tool != before.tool {
        intents.push(Intent::SetTool(after.tool));
    }
    if after.brush != before.brush {
        intents.push(Intent::SetBrush(after.brush));
    }
    if (after.show_overlay, after.overlay_opacity) != (before.show_overlay, before.overlay_opacity)
    {
        intents.push(Intent::SetOverlay {
            show: after.show_overlay,
            opacity: after.overlay_opacity,
        });
    }
    if after.view != before.view {
        intents.push(Intent::SetView(after.view));
    }
    if after.display != before.display {
        intents.push(Intent::SetDisplay(after.display));
    }
    if after.export != before.export {
        intents.push(Intent::SetExportOptions(after.export));
    }
    intents
}

/// What growing the mask is for.
pub const GROW_TIP: &str = "Add one pixel all round the mask. A mask that misses the \
     object's edge by a pixel or two leaves that edge in the photo, where the glass shows it \
     as a bright or dark outline: grow the mask until the outline is gone.";

fn tools(
    ui: &mut egui::Ui,
    u: &mut UiState,
    placing: usize,
    draft: bool,
    intents: &mut Vec<Intent>,
) {
    ui.heading("Tools");
    ui.horizontal_wrapped(|ui| {
        for t in Tool::ALL {
            ui.selectable_value(&mut u.tool, t, t.label());
        }
    });
    sliders(ui, &SESSION, Group::Brush, u);
    ui.horizontal(|ui| {
        ui.checkbox(&mut u.show_overlay, "show mask");
        sliders(ui, &SESSION, Group::Overlay, u);
    });
    ui.horizontal(|ui| {
        if ui.button("Clear mask").clicked() {
            intents.push(Edit::ClearMask.into());
        }
        if ui.button("Invert mask").clicked() {
            intents.push(Edit::InvertMask.into());
        }
    });
    ui.horizontal(|ui| {
        if ui.button("Grow 1 px").on_hover_text(GROW_TIP).clicked() {
            intents.push(Edit::GrowMask(1).into());
        }
        if ui
            .button("Shrink 1 px")
            .on_hover_text("Take one pixel off the mask's edge all round.")
            .clicked()
        {
            intents.push(Edit::GrowMask(-1).into());
        }
    });
    if u.tool == Tool::Quad {
        ui.label(match placing {
            0 => "Click four corners (1 TL, 2 TR, 3 BR, 4 BL), or drag a corner.".to_string(),
            n => format!("{n} of 4 corners placed — Esc cancels"),
        });
        ui.horizontal(|ui| {
            if ui
                .button("Find shadow")
                .on_hover_text(
                    "Propose the quad from the object's cast shadow: edge 1–2 at the \
                     shadow's far end, 4–3 at the object's base. A draft: it follows the \
                     mask until a corner is moved.",
                )
                .clicked()
            {
                intents.push(Intent::FindShadow);
            }
            if draft {
                ui.label(RichText::new("draft from the shadow").weak());
            }
        });
    }
}

fn display(ui: &mut egui::Ui, u: &mut UiState) {
    ui.heading("View");
    egui::ComboBox::from_label("shown")
        .selected_text(u.view.label())
        .show_ui(ui, |ui| {
            for v in ViewMode::ALL {
                ui.selectable_value(&mut u.view, v, v.label());
            }
        });
    ui.label(RichText::new("Hold \\ to compare with the original").weak());
    sliders(ui, &SESSION, Group::Display, u);
    ui.checkbox(&mut u.display.rolloff, "roll off highlights")
        .on_hover_text(ROLLOFF);
}

fn export(ui: &mut egui::Ui, u: &mut UiState, can_export: bool, intents: &mut Vec<Intent>) {
    ui.heading("Export");
    let o = &mut u.export;
    ui.horizontal(|ui| {
        ui.label("PNG/TIFF bits");
        ui.radio_value(&mut o.bits, None, "auto");
        ui.radio_value(&mut o.bits, Some(8), "8");
        ui.radio_value(&mut o.bits, Some(16), "16");
    });
    ui.horizontal(|ui| {
        ui.label("highlights");
        ui.radio_value(&mut o.highlights, Highlights::Clip, "clip");
        ui.radio_value(&mut o.highlights, Highlights::Rolloff, "roll off");
    });
    ui.horizontal(|ui| {
        ui.label("colour");
        ui.radio_value(&mut o.colour, ExportColour::Source, "photo's profile")
            .on_hover_text(
                "PNG/JPEG/TIFF in the photo's embedded ICC profile, written into the file \
                 (sRGB when the photo has none)",
            );
        ui.radio_value(&mut o.colour, ExportColour::Srgb, "sRGB")
            .on_hover_text("converted to sRGB, no profile (colours outside sRGB are clipped)");
    });
    ui.checkbox(&mut o.exr_half, "EXR as half floats");
    sliders(ui, &SESSION, Group::Export, u);
    if ui
        .add_enabled(can_export, egui::Button::new("Export…  (Ctrl+E)"))
        .clicked()
    {
        intents.push(Intent::Export);
    }
}
