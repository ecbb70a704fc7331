//! Saving the project and exporting the composite.

use super::dialog::DialogFor;
use super::paths::{default_dir, with_project_extension};
use super::EditorApp;
use crate::dialogs::DialogKind;
use crate::document::Document;
use crate::state::{Action, ExportState, Level, PathPurpose};
use crate::worker::ExportJob;
use caustics::io::FileFormat;
use caustics::project::PROJECT_EXTENSION;
use std::path::{Path, PathBuf};
use std::time::Instant;

impl EditorApp {
    /// Ctrl+S: saves where the project was, or asks. Returns whether it saved (not yet when
    /// it asked: the dialog's answer saves).
    pub fn save(&mut self) -> Result<bool, String> {
        self.save_then(None)
    }

    /// [`EditorApp::save`], then `then` once saved through the dialog (the caller runs it
    /// itself when this returns `Ok(true)`).
    pub(super) fn save_then(&mut self, then: Option<Action>) -> Result<bool, String> {
        match self.doc.as_ref().and_then(|d| d.project_path.clone()) {
            Some(p) => self.save_project_to(&p).map(|_| true),
            None => {
                self.save_as_then(then);
                Ok(false)
            }
        }
    }

    /// Asks where to save (the path prompt if no dialog can be shown); the answer saves.
    pub fn save_as(&mut self) {
        self.save_as_then(None)
    }

    /// [`EditorApp::save_as`], running `then` once saved.
    fn save_as_then(&mut self, then: Option<Action>) {
        let Some(doc) = &self.doc else {
            return;
        };
        let suggested = doc.project_path.clone().unwrap_or_else(|| {
            let img = doc
                .image_path
                .clone()
                .unwrap_or_else(|| PathBuf::from("untitled.png"));
            let mut p = default_dir(&img).join(img.file_name().unwrap_or_default());
            p.set_extension(PROJECT_EXTENSION);
            p
        });
        self.show_dialog(
            DialogKind::SaveProject(suggested.clone()),
            DialogFor::SaveProject { suggested, then },
        );
    }

    /// Carries out a path typed in the path prompt.
    pub(super) fn submit_path(&mut self, purpose: PathPurpose, path: PathBuf) {
        let r = match purpose {
            PathPurpose::Open => {
                self.request(Action::Open(path));
                Ok(())
            }
            PathPurpose::SaveProject => self.save_project_to(&with_project_extension(path)),
            PathPurpose::Export => self.start_export(&path),
        };
        if let Err(e) = r {
            self.notify(Level::Error, e);
        }
    }

    /// Writes the project at `path` and its layers' masks next to it as `<name>.mask.png`,
    /// `<name>.layer2.mask.png`…
    pub fn save_project_to(&mut self, path: &Path) -> Result<(), String> {
        let doc = self.doc.as_mut().ok_or("no document")?;
        let image = doc.image_path.clone().ok_or("the image has no file")?;
        let path = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
        let (project, masks) = Document::project_of(
            &doc.layers(),
            std::path::absolute(&image).unwrap_or(image),
            doc.depth_source_path.clone(),
            &path,
        );
        // Checked before any mask is written: a project that cannot be saved leaves no file.
        project.validate().map_err(|e| e.to_string())?;
        for (p, m) in &masks {
            caustics::io::save_mask_png(p, m).map_err(|e| e.to_string())?;
        }
        project.save(&path).map_err(|e| e.to_string())?;
        // The document goes on with the masks as the files hold them (8-bit coverage), so
        // what it previews and exports is what the saved project renders.
        for (i, (_, m)) in masks.iter().enumerate() {
            let saved = caustics::io::mask_as_saved(m);
            if saved.data != m.data {
                doc.adopt_saved_mask(i, saved);
            }
        }
        doc.project_path = Some(path.clone());
        doc.mark_saved();
        self.discard_recovery();
        self.settings.add_recent(&path);
        let _ = self.settings.save(&self.state_dir);
        self.notify(Level::Info, format!("saved {}", path.display()));
        Ok(())
    }

    /// Ctrl+E: asks where (the path prompt if no dialog can be shown), then exports.
    pub(super) fn export_dialog(&mut self) {
        let Some(doc) = &self.doc else { return };
        let base = doc
            .project_path
            .clone()
            .or(doc.image_path.clone())
            .unwrap_or_else(|| PathBuf::from("caustics.png"));
        let stem = base
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let suggested = default_dir(&base).join(format!("{stem}-caustics.png"));
        self.show_dialog(
            DialogKind::Export(suggested.clone()),
            DialogFor::Export { suggested },
        );
    }

    /// Exports the full-resolution composite (the engine's exact path) to `path`.
    pub fn start_export(&mut self, path: &Path) -> Result<(), String> {
        let format = FileFormat::from_path(path).map_err(|e| e.to_string())?;
        let mut inputs = self.job_inputs().ok_or("no document")?;
        if inputs.selected().visible && inputs.selected().params.projection.quad.is_none() {
            return Err("place the quad first (Q, then click its four corners)".into());
        }
        // A visible layer with nothing to compute yet (no quad, an empty mask) is left out,
        // and the artist told, rather than failing the whole export.
        let mut left_out = Vec::new();
        for l in &mut inputs.layers {
            if l.visible
                && (l.params.projection.quad.is_none()
                    || caustics::raster::bounding_box(&l.inputs.mask, 0.0).is_none())
            {
                l.visible = false;
                left_out.push(l.name.clone());
            }
        }
        if !inputs.layers.iter().any(|l| l.visible) {
            return Err("no layer has a mask and a quad to export".into());
        }
        if !left_out.is_empty() {
            self.notify(
                Level::Warning,
                format!(
                    "not exported (no mask or no quad yet): {}",
                    left_out.join(", ")
                ),
            );
        }
        let mut options = self.ui_state.export;
        if format == FileFormat::Jpeg {
            options.bits = Some(8);
        }
        let meta = self
            .doc
            .as_ref()
            .map(|d| d.image_meta.clone())
            .unwrap_or_default();
        self.worker.export(ExportJob {
            inputs,
            path: path.to_path_buf(),
            options,
            meta,
        });
        self.exporting = Some(ExportState {
            path: path.to_path_buf(),
            started: Instant::now(),
        });
        Ok(())
    }
}
