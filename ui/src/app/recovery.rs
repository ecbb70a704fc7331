//! The autosave of unsaved work to a recovery copy, and recovering it after a crash.

use super::decode::{decode_for_open, OpenPurpose};
use super::EditorApp;
use crate::settings::{self, FoundRecovery};
use crate::state::{Level, Modal};
use std::time::Instant;

impl EditorApp {
    /// Writes the recovery copy off the UI thread once the document has stayed unsaved for
    /// the autosave interval (and is not in the middle of a stroke).
    pub(super) fn autosave_tick(&mut self) {
        if self
            .autosave
            .in_flight
            .as_ref()
            .is_some_and(|h| h.is_finished())
        {
            let h = self.autosave.in_flight.take().expect("checked above");
            match h.join() {
                Ok(Ok(_)) => {}
                Ok(Err(e)) => self.notify(Level::Warning, format!("autosave failed: {e}")),
                Err(_) => self.notify(Level::Warning, "autosave failed"),
            }
        }
        let Some(doc) = &self.doc else { return };
        if !doc.is_dirty() || doc.stroke_active() || self.autosave.in_flight.is_some() {
            return;
        }
        if doc.revision() == self.autosave.last_revision {
            return;
        }
        let wait = self
            .autosave
            .interval
            .saturating_sub(self.autosave.last_at.elapsed());
        if !wait.is_zero() {
            self.ctx.request_repaint_after(wait);
            return;
        }
        let Some(image) = doc.image_path.clone() else {
            return;
        };
        let (layers, depth) = (doc.layers(), doc.depth_source_path.clone());
        let project = doc.project_path.clone();
        let state = self.state_dir.clone();
        self.autosave.last_revision = doc.revision();
        self.autosave.last_at = Instant::now();
        self.autosave.in_flight = Some(std::thread::spawn(move || {
            settings::write_recovery(
                &state,
                &image,
                depth.as_deref(),
                &layers,
                project.as_deref(),
            )
        }));
    }

    /// Deletes this session's recovery copy (the work was saved, closed or confirmed away).
    pub(super) fn discard_recovery(&mut self) {
        if let Some(h) = self.autosave.in_flight.take() {
            let _ = h.join();
        }
        settings::clear_recovery(&self.state_dir, std::process::id());
        self.autosave.last_revision = self.doc.as_ref().map_or(0, |d| d.revision());
    }

    /// Opens a recovery copy found at start (same code as opening a project, decoded in the
    /// background).
    pub fn recover(&mut self, found: &FoundRecovery) {
        let p = found.project.clone();
        self.decode_in_background(
            &found.project,
            OpenPurpose::Recover(found.clone()),
            move || decode_for_open(&p),
        );
    }

    /// The UI-thread half of [`EditorApp::recover`], once the copy is installed.
    pub(super) fn finish_recovery(&mut self, found: &FoundRecovery) {
        if matches!(self.modal, Some(Modal::Locate { .. })) {
            return;
        }
        if let Some(d) = self.doc.as_mut() {
            d.project_path = found.info.project_path.clone();
            d.mark_unsaved();
        }
        self.settings.recent.retain(|p| p != &found.project);
        let _ = self.settings.save(&self.state_dir);
        settings::clear_recovery(&self.state_dir, found.info.pid);
        self.notify(
            Level::Info,
            "recovered the unsaved work of the last session",
        );
    }
}
