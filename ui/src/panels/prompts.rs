//! The prompts over the window: the export's progress, unsaved changes, a moved image, a
//! crash-recovery copy, and a path typed by hand. The answers are intents; a prompt's text
//! field is its own state, edited in place.

use crate::intent::{Intent, UnsavedChoice};
use crate::state::{ExportState, Modal, PathPurpose};
use crate::worker::{JobKind, Status};
use std::path::PathBuf;

/// The export's progress (while `exporting`) and the prompt `modal`, if any.
pub fn show(
    ctx: &egui::Context,
    modal: Option<&mut Modal>,
    exporting: Option<&ExportState>,
    worker: &Status,
) -> Vec<Intent> {
    let mut intents = Vec::new();
    if let Some(ex) = exporting {
        egui::Modal::new(egui::Id::unique("export")).show(ctx, |ui| {
            ui.heading("Exporting");
            ui.label(ex.path.display().to_string());
            let f = if worker.running == Some(JobKind::Export) {
                worker.fraction
            } else {
                0.0
            };
            let stage = if worker.stage.is_empty() {
                "waiting"
            } else {
                &worker.stage
            };
            ui.label(format!(
                "{stage} — {:.1} s",
                ex.started.elapsed().as_secs_f32()
            ));
            ui.add(egui::ProgressBar::new(f).show_percentage());
            if ui.button("Cancel").clicked() {
                intents.push(Intent::CancelExport);
            }
        });
    }
    match modal {
        None => {}
        Some(Modal::Unsaved { .. }) => unsaved(ctx, &mut intents),
        Some(Modal::Locate {
            project_path,
            project,
            typed,
        }) => locate(ctx, project_path, &project.image, typed, &mut intents),
        Some(Modal::Recovery(found)) => {
            egui::Modal::new(egui::Id::unique("recovery")).show(ctx, |ui| {
                ui.heading("Recover unsaved work?");
                let ago = std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map_or(0, |d| d.as_secs())
                    .saturating_sub(found.info.saved_at);
                ui.label(format!(
                    "The editor did not close cleanly. A recovery copy of the work on {} was \
                     saved {} min ago.",
                    found.info.image_path.display(),
                    ago / 60
                ));
                ui.horizontal(|ui| {
                    if ui.button("Recover").clicked() {
                        intents.push(Intent::Recover(true));
                    }
                    if ui.button("Discard").clicked() {
                        intents.push(Intent::Recover(false));
                    }
                });
            });
        }
        Some(Modal::PathEntry { purpose, text }) => path_entry(ctx, *purpose, text, &mut intents),
    }
    intents
}

fn unsaved(ctx: &egui::Context, intents: &mut Vec<Intent>) {
    egui::Modal::new(egui::Id::unique("unsaved")).show(ctx, |ui| {
        ui.heading("Unsaved changes");
        ui.label("Save the changes to this project first?");
        ui.horizontal(|ui| {
            for (label, choice) in [
                ("Save", UnsavedChoice::Save),
                ("Discard", UnsavedChoice::Discard),
                ("Cancel", UnsavedChoice::Cancel),
            ] {
                if ui.button(label).clicked() {
                    intents.push(Intent::Unsaved(choice));
                }
            }
        });
    });
}

fn locate(
    ctx: &egui::Context,
    project_path: &std::path::Path,
    missing: &std::path::Path,
    typed: &mut String,
    intents: &mut Vec<Intent>,
) {
    egui::Modal::new(egui::Id::unique("locate")).show(ctx, |ui| {
        ui.heading("Image not found");
        ui.label(format!(
            "The project {} refers to an image that no longer exists:\n{}",
            project_path.display(),
            missing.display()
        ));
        ui.add(egui::TextEdit::singleline(typed).desired_width(460.0));
        ui.horizontal(|ui| {
            if ui.button("Locate…").clicked() {
                intents.push(Intent::LocateWithDialog);
            }
            if ui.button("Use this path").clicked() {
                intents.push(Intent::LocateAt(PathBuf::from(typed.trim())));
            }
            if ui.button("Cancel").clicked() {
                intents.push(Intent::Dismiss);
            }
        });
    });
}

fn path_entry(
    ctx: &egui::Context,
    purpose: PathPurpose,
    text: &mut String,
    intents: &mut Vec<Intent>,
) {
    let (title, hint) = match purpose {
        PathPurpose::Open => (
            "Open a file by path",
            "/path/to/image.png or project.caustics",
        ),
        PathPurpose::SaveProject => ("Save the project as", "/path/to/project.caustics"),
        PathPurpose::Export => (
            "Export the composite to",
            "/path/to/out.png (.jpg, .tif, .exr)",
        ),
    };
    let (mut go, mut cancel) = (false, false);
    egui::Modal::new(egui::Id::unique("path entry")).show(ctx, |ui| {
        ui.heading(title);
        let r = ui.add(
            egui::TextEdit::singleline(text)
                .desired_width(460.0)
                .hint_text(hint),
        );
        if !r.has_focus() && !r.lost_focus() {
            r.request_focus();
        }
        go = r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
        ui.horizontal(|ui| {
            go |= ui.button("OK").clicked();
            cancel = ui.button("Cancel").clicked();
        });
    });
    // OK with an empty field keeps the prompt.
    if go && !text.trim().is_empty() {
        intents.push(Intent::SubmitPath(purpose, PathBuf::from(text.trim())));
    } else if cancel {
        intents.push(Intent::Dismiss);
    }
}
