//! The menu bar.

use super::side::session_changes;
use crate::document::{Document, Edit};
use crate::intent::Intent;
use crate::state::{Action, PathPurpose, UiState, ViewMode};
use std::path::PathBuf;

/// The menu bar over the document (if any), the session's settings and the recent files.
pub fn show(
    ui: &mut egui::Ui,
    doc: Option<&Document>,
    look: &UiState,
    recent: &[PathBuf],
) -> Vec<Intent> {
    let mut intents = Vec::new();
    let mut u = *look;
    egui::Panel::top("menu").show(ui, |ui| {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| file(ui, doc.is_some(), recent, &mut intents));
            ui.menu_button("Edit", |ui| edit(ui, doc, &mut intents));
            ui.menu_button("View", |ui| {
                for v in ViewMode::ALL {
                    ui.radio_value(&mut u.view, v, v.label());
                }
                ui.separator();
                ui.checkbox(&mut u.show_overlay, "Mask overlay and quad  (O)");
                if ui.button("Fit to window  (F)").clicked() {
                    intents.push(Intent::Fit);
                }
                if ui.button("1:1  (1)").clicked() {
                    intents.push(Intent::OneToOne);
                }
            });
            ui.menu_button("Help", |ui| {
                ui.label("B brush · E eraser · Q quad · H or Space pan · [ ] brush size");
                ui.label("Wheel zooms around the cursor · middle drag pans · F fit · 1 one-to-one");
                ui.label("Hold \\ to compare with the original · O toggles the overlay");
                ui.label(
                    "Quad: click corners 1 TL, 2 TR, 3 BR, 4 BL; drag a corner to move it; \
                     Esc cancels",
                );
            });
        });
    });
    intents.extend(session_changes(look, &u));
    intents
}

fn file(ui: &mut egui::Ui, has_doc: bool, recent: &[PathBuf], intents: &mut Vec<Intent>) {
    item(
        ui,
        true,
        "Open…  (Ctrl+O)",
        Intent::Request(Action::OpenDialog),
        intents,
    );
    if ui
        .button("Open path…")
        .on_hover_text("Type a path (no file dialog needed)")
        .clicked()
    {
        ui.close();
        intents.push(Intent::AskPath(PathPurpose::Open));
    }
    ui.menu_button("Open recent", |ui| {
        if recent.is_empty() {
            ui.label("(none)");
        }
        for p in recent {
            let open = Intent::Request(Action::Open(p.clone()));
            item(ui, true, &p.display().to_string(), open, intents);
        }
    });
    let demo = Intent::Request(Action::OpenDemo);
    item(ui, true, "Open the demo scene", demo, intents);
    ui.separator();
    item(ui, has_doc, "Save  (Ctrl+S)", Intent::Save, intents);
    item(
        ui,
        has_doc,
        "Save as…  (Ctrl+Shift+S)",
        Intent::SaveAs,
        intents,
    );
    item(ui, has_doc, "Export…  (Ctrl+E)", Intent::Export, intents);
    let close = Intent::Request(Action::Close);
    item(ui, has_doc, "Close  (Ctrl+W)", close, intents);
    ui.separator();
    item(ui, true, "Quit", Intent::Request(Action::Quit), intents);
}

/// A menu item: clicked, it closes the menu and asks for `then`.
fn item(ui: &mut egui::Ui, enabled: bool, text: &str, then: Intent, intents: &mut Vec<Intent>) {
    if ui.add_enabled(enabled, egui::Button::new(text)).clicked() {
        ui.close();
        intents.push(then);
    }
}

fn edit(ui: &mut egui::Ui, doc: Option<&Document>, intents: &mut Vec<Intent>) {
    let (u, r) = doc.map_or((false, false), |d| (d.can_undo(), d.can_redo()));
    if ui
        .add_enabled(u, egui::Button::new("Undo  (Ctrl+Z)"))
        .clicked()
    {
        intents.push(Intent::Undo);
    }
    if ui
        .add_enabled(r, egui::Button::new("Redo  (Ctrl+Shift+Z, Ctrl+Y)"))
        .clicked()
    {
        intents.push(Intent::Redo);
    }
    ui.separator();
    if ui.button("Clear mask").clicked() {
        intents.push(Edit::ClearMask.into());
    }
    if ui.button("Invert mask").clicked() {
        intents.push(Edit::InvertMask.into());
    }
    if ui
        .button("Grow mask 1 px")
        .on_hover_text(super::side::GROW_TIP)
        .clicked()
    {
        intents.push(Edit::GrowMask(1).into());
    }
    if ui.button("Shrink mask 1 px").clicked() {
        intents.push(Edit::GrowMask(-1).into());
    }
    if ui.button("Remove quad").clicked() {
        intents.push(
            Edit::SetQuad {
                quad: None,
                merge: None,
            }
            .into(),
        );
    }
}
