//! Opening a file (decoded in the background, installed on the UI thread), locating a
//! moved image, the demo scene, and replacing or closing the document.

use super::decode::{
    decode_for_open, decode_project_files, Decoded, OpenPurpose, Opening, ProjectFiles,
};
use super::paths::in_demo_dir;
use super::EditorApp;
use crate::demo::{demo_dir, load_quad_json};
use crate::document::Document;
use crate::gpu::Display;
use crate::state::{Level, Modal, Preview, Tool};
use caustics::project::Project;
use std::path::Path;

impl EditorApp {
    /// Opens an image or a `.caustics` project, decoding on this thread (tests and scripts;
    /// the window uses [`EditorApp::open_in_background`]).
    /// Replaces the document without asking.
    pub fn open_path(&mut self, path: &Path) -> Result<(), String> {
        let decoded = decode_for_open(path)?;
        self.finish_open(decoded)
    }

    /// Opens `path` with its files decoded on a background thread, so a large photo never
    /// freezes the window (the menu, drag and drop, recent files, the command line and the
    /// demo come here). The result is picked up by [`EditorApp::poll_opening`]; a newer
    /// open replaces a pending one.
    pub fn open_in_background(&mut self, path: &Path) {
        let p = path.to_path_buf();
        self.decode_in_background(path, OpenPurpose::Open, move || decode_for_open(&p));
    }

    pub(super) fn decode_in_background(
        &mut self,
        path: &Path,
        purpose: OpenPurpose,
        job: impl FnOnce() -> Result<Decoded, String> + Send + 'static,
    ) {
        match Opening::start(path, purpose, &self.ctx, job) {
            Ok(op) => self.opening = Some(op),
            Err(e) => self.notify(Level::Error, format!("cannot start loading: {e}")),
        }
    }

    /// Finishes a background decode that is done; returns whether one is still pending.
    pub fn poll_opening(&mut self) -> bool {
        let Some(r) = self.opening.as_ref().map(Opening::result) else {
            return false;
        };
        let Some(r) = r else { return true };
        let purpose = self.opening.take().expect("checked above").purpose;
        match purpose {
            OpenPurpose::Open => {
                if let Err(e) = r.and_then(|d| self.finish_open(d)) {
                    self.notify(Level::Error, e);
                }
            }
            OpenPurpose::Recover(found) => match r.and_then(|d| self.finish_open(d)) {
                Ok(()) => self.finish_recovery(&found),
                Err(e) => self.notify(Level::Error, format!("recovery failed: {e}")),
            },
            OpenPurpose::Locate(prompt) => match r.and_then(|d| self.finish_open(d)) {
                Ok(()) => {
                    if let Some(d) = self.doc.as_mut() {
                        // The project now refers to the new image: unsaved until saved.
                        d.mark_unsaved();
                    }
                    let image = self.doc.as_ref().and_then(|d| d.image_path.clone());
                    self.notify(
                        Level::Info,
                        format!(
                            "image located: {}; save to keep the new path",
                            image.unwrap_or_default().display()
                        ),
                    );
                }
                Err(e) => {
                    // The prompt comes back, so the user can pick another file.
                    self.notify(Level::Error, e);
                    self.modal = Some(prompt);
                }
            },
        }
        false
    }

    /// Installs what [`decode_for_open`] read: the UI-thread half of opening.
    fn finish_open(&mut self, decoded: Decoded) -> Result<(), String> {
        let path = match decoded {
            Decoded::MissingImage { path, project } => {
                self.modal = Some(Modal::Locate {
                    project_path: path,
                    typed: project.image.display().to_string(),
                    project,
                });
                return Ok(());
            }
            Decoded::Project {
                path,
                project,
                files,
            } => {
                let doc = self.install_project(&path, &project, *files);
                self.set_document(doc);
                path
            }
            Decoded::Image {
                path,
                image,
                info,
                meta,
            } => {
                if info.non_finite > 0 {
                    self.notify(
                        Level::Warning,
                        format!(
                            "{} pixels held NaN or infinite values and were replaced",
                            info.non_finite
                        ),
                    );
                }
                self.warn_profile_ignored(&info);
                let mut doc = Document::new(image, Some(path.clone()));
                doc.image_info = Some(info);
                doc.image_meta = std::sync::Arc::new(meta);
                self.set_document(doc);
                self.notify(
                    Level::Info,
                    "Paint the object with the brush (B), then place the quad (Q).",
                );
                path
            }
        };
        self.settings.add_recent(&path);
        let _ = self.settings.save(&self.state_dir);
        Ok(())
    }

    /// Opens the pending project of the locate prompt with its image at `image`, decoded in
    /// the background; if that image does not load, the prompt comes back.
    pub fn locate_missing(&mut self, image: &Path) -> Result<(), String> {
        let Some(Modal::Locate {
            project_path,
            project: waiting,
            typed,
        }) = self.modal.take()
        else {
            return Err("no project is waiting for its image".into());
        };
        let mut project = (*waiting).clone();
        project.image = image.to_path_buf();
        let path = project_path.clone();
        let prompt = Modal::Locate {
            project_path,
            project: waiting,
            typed,
        };
        self.decode_in_background(image, OpenPurpose::Locate(prompt), move || {
            let files = Box::new(decode_project_files(&project)?);
            Ok(Decoded::Project {
                path,
                project,
                files,
            })
        });
        Ok(())
    }

    /// The document of the project at `path`, from its decoded files; what did not load
    /// is reported and left out. A project in the demo's folder is a template: it gets no
    /// project path, so saving asks where and never writes over the shipped files.
    fn install_project(&mut self, path: &Path, project: &Project, files: ProjectFiles) -> Document {
        let ProjectFiles {
            image,
            info,
            meta,
            masks,
            depth,
        } = files;
        let size = image.size();
        self.warn_profile_ignored(&info);
        let mut doc = Document::new(image, Some(project.image.clone()));
        doc.image_info = Some(info);
        doc.image_meta = std::sync::Arc::new(meta);
        let mut layers = Vec::new();
        for (l, mask) in project.layers.iter().zip(masks) {
            let mask = match mask {
                Ok(m) => Some(m),
                Err(caustics::Error::SizeMismatch {
                    got_w,
                    got_h,
                    want_w,
                    want_h,
                    ..
                }) => {
                    self.notify(
                        Level::Error,
                        format!(
                            "The mask {} is {got_w}×{got_h} pixels but the image is \
                             {want_w}×{want_h}: it was not loaded. Paint a new mask, or open a \
                             mask made for this image.",
                            l.mask.display()
                        ),
                    );
                    None
                }
                Err(e) => {
                    self.notify(
                        Level::Error,
                        format!("the mask was not loaded ({e}); the mask is empty"),
                    );
                    None
                }
            };
            let params = match l.params.validate() {
                Ok(()) => l.params.clone(),
                Err(e) => {
                    self.notify(
                        Level::Error,
                        format!("the project's parameters were refused ({e}); defaults used"),
                    );
                    Default::default()
                }
            };
            layers.push((l.name.clone(), l.visible, mask, params));
        }
        if !layers.is_empty() {
            doc.set_layers(layers);
        }
        if let (Some(ds), Some(result)) = (&project.depth_source, depth) {
            match result {
                Ok((img, _)) if img.size() == size => {
                    doc.set_depth_source(Some(ds.clone()), Some(img))
                }
                Ok((img, _)) => self.notify(
                    Level::Error,
                    format!(
                        "the depth source {} is {}×{} but the image is {}×{}; it is ignored",
                        ds.display(),
                        img.width,
                        img.height,
                        size.0,
                        size.1
                    ),
                ),
                Err(e) => self.notify(
                    Level::Error,
                    format!("the depth source was not loaded: {e}"),
                ),
            }
        }
        doc.project_path = (!in_demo_dir(path)).then(|| path.to_path_buf());
        doc.mark_saved();
        doc
    }

    /// Tells the user when the photo's embedded ICC profile could not be used.
    fn warn_profile_ignored(&mut self, info: &caustics::io::ImageInfo) {
        if info.colour == caustics::io::ColourSource::ProfileIgnored {
            self.notify(
                Level::Warning,
                "the photo's embedded ICC profile cannot be used: its colours are read as sRGB",
            );
        }
    }

    /// Closes the document without asking (see [`Action::Close`](crate::state::Action)):
    /// its recovery copy goes, and a result still computing for it is discarded when it
    /// arrives.
    pub fn close_document(&mut self) {
        self.discard_recovery();
        self.doc = None;
        self.forget_document();
        // Results of requests sent for the closed document are stale from now on.
        self.sent_generation += 1;
        self.preview.generation = self.sent_generation;
    }

    /// Replaces the document without asking, and resets everything derived from the old one.
    pub fn set_document(&mut self, doc: Document) {
        self.discard_recovery();
        // A document that comes with a mask shows its caustic; a fresh image shows the
        // mask overlay for painting.
        let has_mask = doc.mask.data.iter().any(|&v| v > 0.0);
        self.ui_state.show_overlay = !has_mask;
        if has_mask && matches!(self.ui_state.tool, Tool::Brush | Tool::Eraser) {
            self.ui_state.tool = Tool::Quad;
        }
        self.ui_state.display = Display {
            exposure: 0.0,
            rolloff: doc.image_info.is_some_and(|i| i.hdr),
        };
        self.autosave.last_revision = doc.revision();
        self.doc = Some(doc);
        self.forget_document();
    }

    /// What was derived from the document shown: the result, what was sent, the canvas's
    /// state over it.
    fn forget_document(&mut self) {
        self.preview = Preview::default();
        self.sent_maps_key = None;
        self.gpu_maps_uploaded = false;
        self.canvas.reset();
    }

    /// Opens the demo scene shipped in `assets/demo`: its project, decoded in the
    /// background (a template, as every project in that folder: saving asks where), or else
    /// its image, mask and `quad.json`.
    pub fn open_demo(&mut self) -> Result<(), String> {
        let dir =
            demo_dir().ok_or("assets/demo not found next to the executable or the sources")?;
        let project = dir.join("demo.caustics");
        if project.exists() {
            self.open_in_background(&project);
            return Ok(());
        }
        let (image, info) =
            caustics::io::load_image(&dir.join("scene.png")).map_err(|e| e.to_string())?;
        let size = image.size();
        let mut doc = Document::new(image, Some(dir.join("scene.png")));
        doc.image_info = Some(info);
        doc.set_mask(
            caustics::io::load_mask(&dir.join("mask.png"), Some(size))
                .map_err(|e| e.to_string())?,
        );
        let quad = load_quad_json(&dir.join("quad.json")).map_err(|e| e.to_string())?;
        doc.params.projection.quad = Some(quad);
        doc.mark_saved();
        self.set_document(doc);
        Ok(())
    }
}
