//! The file dialogs, off the UI thread: a dialog is started with what its answer is for
//! ([`DialogFor`]) and runs on a helper thread ([`crate::dialogs::DialogRunner`]); each frame
//! polls for the answer and carries it out. The window keeps drawing, and the document stays
//! editable, while a dialog is open.

use super::paths::with_project_extension;
use super::EditorApp;
use crate::dialogs::{DialogAnswer, DialogKind};
use crate::intent::Intent;
use crate::state::{Action, Level, Modal, PathPurpose};
use std::path::PathBuf;

/// What an open dialog's answer is for.
#[derive(Debug)]
pub enum DialogFor {
    /// File ▸ Open: the answer is opened (asking first if the document changed meanwhile).
    Open,
    /// Save As: the answer is saved to, then `then` runs (the unsaved-changes prompt's
    /// Save); cancelled with `then`, the prompt comes back.
    SaveProject {
        suggested: PathBuf,
        then: Option<Action>,
    },
    /// Export: the answer is exported to.
    Export { suggested: PathBuf },
    /// The missing image of the project waiting in the Locate prompt.
    Locate,
}

impl EditorApp {
    /// Shows `kind` on the dialogs' helper thread; its answer is carried out by the frame
    /// that receives it. One dialog at a time: another one asked for meanwhile is refused
    /// with a notice.
    pub(super) fn show_dialog(&mut self, kind: DialogKind, purpose: DialogFor) {
        let ctx = self.ctx.clone();
        if !self
            .dialogs
            .start(kind, purpose, move || ctx.request_repaint())
        {
            self.notify(
                Level::Info,
                "a file dialog is already open: answer it first",
            );
        }
    }

    /// Whether a file dialog is open (its answer not yet carried out).
    pub fn dialog_pending(&self) -> bool {
        self.dialogs.is_pending()
    }

    /// Carries out the open dialog's answer if it has come (called once per frame).
    pub(super) fn poll_dialog(&mut self) {
        let Some(DialogAnswer {
            tag,
            path,
            unavailable,
        }) = self.dialogs.poll()
        else {
            return;
        };
        match (tag, path) {
            (DialogFor::Open, Some(p)) => self.request(Action::Open(p)),
            (DialogFor::Open, None) => {
                self.dialog_fallback(unavailable, PathPurpose::Open, String::new())
            }
            (DialogFor::SaveProject { then, .. }, Some(p)) => {
                match self.save_project_to(&with_project_extension(p)) {
                    Ok(()) => {
                        if let Some(a) = then {
                            self.run_action(a);
                        }
                    }
                    Err(e) => self.notify(Level::Error, e),
                }
            }
            (DialogFor::SaveProject { suggested, then }, None) => {
                if unavailable.is_some() {
                    let text = suggested.display().to_string();
                    self.dialog_fallback(unavailable, PathPurpose::SaveProject, text);
                } else if let Some(then) = then {
                    // Cancelled: nothing was saved, so ask again before replacing the work.
                    if self.modal.is_none() {
                        self.modal = Some(Modal::Unsaved { then });
                    }
                }
            }
            (DialogFor::Export { .. }, Some(p)) => {
                if let Err(e) = self.start_export(&p) {
                    self.notify(Level::Error, e);
                }
            }
            (DialogFor::Export { suggested }, None) => {
                let text = suggested.display().to_string();
                self.dialog_fallback(unavailable, PathPurpose::Export, text);
            }
            (DialogFor::Locate, picked) => {
                if let Some(why) = unavailable {
                    self.notify(Level::Warning, why);
                }
                if let Some(p) = picked {
                    self.apply(Intent::LocateAt(p));
                }
            }
        }
    }

    /// When the native dialog could not be shown at all (`unavailable` says why), asks for
    /// the path in the window.
    pub(super) fn dialog_fallback(
        &mut self,
        unavailable: Option<String>,
        purpose: PathPurpose,
        text: String,
    ) {
        if let Some(why) = unavailable {
            self.notify(Level::Warning, why);
            self.modal = Some(Modal::PathEntry { purpose, text });
        }
    }
}
