//! The one place the views' intents change the state.

use super::dialog::DialogFor;
use super::EditorApp;
use crate::dialogs::DialogKind;
use crate::document::Edit;
use crate::intent::{Intent, UnsavedChoice};
use crate::settings;
use crate::state::{Action, Level, Modal};
use egui::ViewportCommand;

impl EditorApp {
    /// Carries out one intent. A document edit is recorded for undo and marks the document
    /// unsaved (see [`crate::document::Document::apply`]); the worker's request, the GPU
    /// upload and the title follow from the state at the end of the frame.
    pub fn apply(&mut self, intent: impl Into<Intent>) {
        match intent.into() {
            Intent::Edit(e) => {
                let mask_edit = matches!(
                    e,
                    Edit::StrokeEnd | Edit::ClearMask | Edit::InvertMask | Edit::GrowMask(_)
                );
                if let Some(d) = self.doc.as_mut() {
                    // A draft quad follows the mask it was found from.
                    if d.apply(e) && mask_edit && d.quad_is_draft() {
                        self.find_shadow(true);
                    }
                }
            }
            Intent::FindShadow => self.find_shadow(false),
            Intent::SavePreset(name) => {
                if let Some(d) = &self.doc {
                    let preset = settings::UserPreset::new(&name, &d.params);
                    self.settings.add_preset(preset);
                    match self.settings.save(&self.state_dir) {
                        Ok(()) => self.notify(Level::Info, format!("look saved as {name}")),
                        Err(e) => self.notify(Level::Error, format!("the look was not saved: {e}")),
                    }
                }
            }
            Intent::Seal => {
                if let Some(d) = self.doc.as_mut() {
                    d.seal();
                }
            }
            Intent::Undo => {
                if let Some(d) = self.doc.as_mut() {
                    d.undo();
                }
            }
            Intent::Redo => {
                if let Some(d) = self.doc.as_mut() {
                    d.redo();
                }
            }
            Intent::Request(action) => self.request(action),
            Intent::Save => {
                if let Err(e) = self.save() {
                    self.notify(Level::Error, e);
                }
            }
            Intent::SaveAs => self.save_as(),
            Intent::Export => self.export_dialog(),
            Intent::CancelExport => self.worker.cancel_export(),
            Intent::AskPath(purpose) => {
                self.modal = Some(Modal::PathEntry {
                    purpose,
                    text: String::new(),
                })
            }
            Intent::SubmitPath(purpose, path) => {
                if matches!(self.modal, Some(Modal::PathEntry { .. })) {
                    self.modal = None;
                }
                self.submit_path(purpose, path);
            }
            Intent::Unsaved(choice) => self.answer_unsaved(choice),
            Intent::LocateWithDialog => {
                let Some(Modal::Locate { project, .. }) = &self.modal else {
                    return;
                };
                let missing = project.image.clone();
                self.show_dialog(DialogKind::Locate(missing), DialogFor::Locate);
            }
            Intent::LocateAt(image) => {
                if let Err(e) = self.locate_missing(&image) {
                    self.notify(Level::Error, e);
                }
            }
            Intent::Recover(recover) => match self.modal.take() {
                Some(Modal::Recovery(found)) if recover => self.recover(&found),
                Some(Modal::Recovery(found)) => {
                    settings::clear_recovery(&self.state_dir, found.info.pid)
                }
                other => self.modal = other,
            },
            Intent::Dismiss => self.modal = None,
            Intent::SetView(v) => self.ui_state.view = v,
            Intent::SetDisplay(d) => self.ui_state.display = d,
            Intent::SetExportOptions(o) => self.ui_state.export = o,
            Intent::SetTool(t) => self.ui_state.tool = t,
            Intent::SetBrush(b) => self.ui_state.brush = b,
            Intent::SetOverlay { show, opacity } => {
                self.ui_state.show_overlay = show;
                self.ui_state.overlay_opacity = opacity;
            }
            Intent::Fit => self.canvas.fit(),
            Intent::OneToOne => self.canvas.one_to_one(),
            Intent::CancelPlacing => self.canvas.cancel_placing(),
        }
    }

    /// Carries out `intents` in order.
    pub fn apply_all(&mut self, intents: impl IntoIterator<Item = Intent>) {
        for i in intents {
            self.apply(i);
        }
    }

    /// Asks before replacing unsaved work, then runs `action`.
    pub(super) fn request(&mut self, action: Action) {
        if self.doc.as_ref().is_some_and(|d| d.is_dirty()) {
            self.modal = Some(Modal::Unsaved { then: action });
        } else {
            self.run_action(action);
        }
    }

    pub(super) fn run_action(&mut self, action: Action) {
        match action {
            Action::Open(p) => self.open_in_background(&p),
            Action::OpenDialog => self.show_dialog(DialogKind::Open, DialogFor::Open),
            Action::OpenDemo => {
                if let Err(e) = self.open_demo() {
                    self.notify(Level::Error, e);
                }
            }
            Action::Close => self.close_document(),
            Action::Quit => {
                self.discard_recovery();
                self.allow_close = true;
                self.ctx.send_viewport_cmd(ViewportCommand::Close);
            }
        }
    }

    fn answer_unsaved(&mut self, choice: UnsavedChoice) {
        let then = match self.modal.take() {
            Some(Modal::Unsaved { then }) => then,
            other => {
                self.modal = other;
                return;
            }
        };
        match choice {
            UnsavedChoice::Save => match self.save_then(Some(then.clone())) {
                Ok(true) => self.run_action(then),
                // Asked where: the dialog's answer saves and carries on (or, cancelled,
                // asks again; see `dialog`).
                Ok(false) => {}
                Err(e) => self.notify(Level::Error, e),
            },
            UnsavedChoice::Discard => {
                if let Some(d) = self.doc.as_mut() {
                    d.mark_saved();
                }
                self.run_action(then);
            }
            UnsavedChoice::Cancel => {}
        }
    }
}
