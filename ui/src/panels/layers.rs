//! The layers list (eye toggle, name, select; add, duplicate, reorder, delete) and the
//! selected layer's looks: the paper's Table 1 presets and the artist's own.

use crate::document::{Document, Edit};
use crate::gpu::GPU_LAYERS;
use crate::intent::Intent;
use crate::settings::UserPreset;
use caustics::edit::TABLE_1;
use caustics::project::MAX_LAYERS;

/// The layers section over `doc`; `presets` are the artist's own.
pub fn show(ui: &mut egui::Ui, doc: &Document, presets: &[&UserPreset]) -> Vec<Intent> {
    let mut intents = Vec::new();
    let sel = doc.selected_layer();
    let n = doc.layer_count();
    ui.heading("Layers");
    for i in 0..n {
        ui.horizontal(|ui| {
            let mut visible = doc.layer_visible(i);
            if ui
                .checkbox(&mut visible, "")
                .on_hover_text("Show this layer's caustic (the eye)")
                .changed()
            {
                intents.push(Edit::SetLayerVisible { index: i, visible }.into());
            }
            let name = doc.layer_name(i);
            let label = if doc.layer_visible(i) {
                egui::RichText::new(name)
            } else {
                egui::RichText::new(name).weak()
            };
            if ui
                .selectable_label(i == sel, label)
                .on_hover_text("Select: painting, sliders and the quad edit this layer")
                .clicked()
            {
                intents.push(Edit::SelectLayer(i).into());
            }
        });
    }
    // The GPU composites a few layers in one pass: say which are live when more are on.
    let live = doc
        .preview_order(GPU_LAYERS)
        .into_iter()
        .filter(|&i| doc.layer_visible(i))
        .count();
    let visible = (0..n).filter(|&i| doc.layer_visible(i)).count();
    if visible > live {
        ui.label(
            egui::RichText::new(format!(
                "The live preview shows {live} of the {visible} visible layers (the selected \
                 one first); the export has every one."
            ))
            .small()
            .weak(),
        );
    }
    ui.horizontal_wrapped(|ui| {
        if ui
            .add_enabled(n < MAX_LAYERS, egui::Button::new("Add"))
            .on_hover_text("A new empty layer for another object (Ctrl+Shift+N)")
            .clicked()
        {
            intents.push(Edit::AddLayer.into());
        }
        if ui
            .add_enabled(n < MAX_LAYERS, egui::Button::new("Duplicate"))
            .on_hover_text("A copy of this layer: its mask and look (Ctrl+J)")
            .clicked()
        {
            intents.push(Edit::DuplicateLayer.into());
        }
        if ui
            .add_enabled(sel > 0, egui::Button::new("Up"))
            .on_hover_text("Move this layer up the list (Ctrl+[)")
            .clicked()
        {
            intents.push(Edit::MoveLayer(sel - 1).into());
        }
        if ui
            .add_enabled(sel + 1 < n, egui::Button::new("Down"))
            .on_hover_text("Move this layer down the list (Ctrl+])")
            .clicked()
        {
            intents.push(Edit::MoveLayer(sel + 1).into());
        }
        if ui
            .add_enabled(n > 1, egui::Button::new("Delete"))
            .on_hover_text("Delete this layer (Ctrl+Delete; undo brings it back)")
            .clicked()
        {
            intents.push(Edit::DeleteLayer.into());
        }
    });
    // Rename: the text lives in egui's memory while typing, and becomes one undoable
    // change when the field loses focus or Enter is pressed.
    let id = egui::Id::unique(("layer name", doc.layer_id(sel)));
    let mut text: String = ui
        .data_mut(|d| d.get_temp(id))
        .unwrap_or_else(|| doc.layer_name(sel).to_string());
    ui.horizontal(|ui| {
        ui.label("Name");
        let r = ui.add(egui::TextEdit::singleline(&mut text).id(id.with("edit")));
        if r.lost_focus() {
            if text.trim() != doc.layer_name(sel) {
                intents.push(
                    Edit::RenameLayer {
                        index: sel,
                        name: text.clone(),
                    }
                    .into(),
                );
            }
            ui.data_mut(|d| d.remove::<String>(id));
        } else if r.has_focus() {
            ui.data_mut(|d| d.insert_temp(id, text.clone()));
        }
    });
    looks(ui, doc, presets, &mut intents);
    intents
}

/// One click sets the selected layer's maps to a preset (undoable like any slider).
fn looks(ui: &mut egui::Ui, doc: &Document, presets: &[&UserPreset], intents: &mut Vec<Intent>) {
    ui.collapsing("Looks", |ui| {
        ui.label("The paper's Table 1 (maps and their d):");
        ui.horizontal_wrapped(|ui| {
            for p in &TABLE_1 {
                let ds: Vec<String> = p.d.iter().map(|d| d.to_string()).collect();
                if ui
                    .button(p.name)
                    .on_hover_text(format!(
                        "d = ({}), as the paper made the {}",
                        ds.join(", "),
                        p.objects
                    ))
                    .clicked()
                {
                    intents.push(
                        Edit::SetParams {
                            params: Box::new(doc.params.with_preset(p)),
                            merge: None,
                        }
                        .into(),
                    );
                }
            }
        });
        if !presets.is_empty() {
            ui.label("Yours:");
            ui.horizontal_wrapped(|ui| {
                for p in presets {
                    if ui
                        .button(&p.name)
                        .on_hover_text("Your saved look (the layer keeps its quad)")
                        .clicked()
                    {
                        intents.push(
                            Edit::SetParams {
                                params: Box::new(p.applied_to(&doc.params)),
                                merge: None,
                            }
                            .into(),
                        );
                    }
                }
            });
        }
        let id = egui::Id::unique("new preset name");
        let mut name: String = ui.data_mut(|d| d.get_temp(id)).unwrap_or_default();
        ui.horizontal(|ui| {
            ui.add(
                egui::TextEdit::singleline(&mut name)
                    .hint_text("name")
                    .desired_width(120.0),
            );
            if ui
                .add_enabled(!name.trim().is_empty(), egui::Button::new("Save look"))
                .on_hover_text("Keep this layer's look (all but its quad) for later sessions")
                .clicked()
            {
                intents.push(Intent::SavePreset(name.trim().to_string()));
                name.clear();
            }
        });
        ui.data_mut(|d| d.insert_temp(id, name));
    });
}
