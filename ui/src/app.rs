//! The editor: an `eframe::App` that is a thin immediate-mode view over [`Document`], the
//! [`Worker`]'s newest result and the GPU composite.
//!
//! Per frame: take the worker's results (dropping stale ones), draw menus, panels and the
//! canvas (edits go through `Document::apply`), then send the worker the document's state if
//! anything the maps depend on changed, and upload what changed to the GPU.

use crate::canvas::{CanvasState, Tool};
use crate::dialogs::{FileDialogs, NativeDialogs, PROJECT_EXTENSION};
use crate::document::{unique_key, Document};
use crate::gpu::{Display, GpuCompositor};
use crate::settings::{self, FoundRecovery, Settings};
use crate::worker::{Engine, ExportJob, JobError, JobInputs, JobKind, Request, Response, Worker};
use caustics::io::{ExportOptions, FileFormat};
use caustics::pipeline::MapsOutput;
use caustics::project::Project;
use caustics::raster::Rect as PxRect;
use eframe::egui_wgpu;
use egui::{Key, KeyboardShortcut, Modifiers, ViewportCommand};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// What the canvas shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ViewMode {
    Composite,
    Original,
    Mask,
    Depth,
    /// Symmetry map 0 or 1, unprojected, over its frame.
    Map(usize),
    /// ΔL = Σ α_i S'_i.
    Projected,
}

impl ViewMode {
    pub const ALL: [ViewMode; 7] = [
        ViewMode::Composite,
        ViewMode::Original,
        ViewMode::Mask,
        ViewMode::Depth,
        ViewMode::Map(0),
        ViewMode::Map(1),
        ViewMode::Projected,
    ];

    pub fn label(self) -> &'static str {
        match self {
            ViewMode::Composite => "Composite",
            ViewMode::Original => "Original",
            ViewMode::Mask => "Mask",
            ViewMode::Depth => "Depth",
            ViewMode::Map(0) => "Symmetry map 1",
            ViewMode::Map(_) => "Symmetry map 2",
            ViewMode::Projected => "Projected caustic",
        }
    }
}

/// Display and export settings of the session.
pub struct UiState {
    pub view: ViewMode,
    pub display: Display,
    pub export: ExportOptions,
}

pub struct GpuState {
    pub render_state: egui_wgpu::RenderState,
}

/// The newest accepted result of the worker.
#[derive(Default)]
pub struct Preview {
    /// Generation of the result shown (0: none yet).
    pub generation: u64,
    pub kind: Option<JobKind>,
    pub maps: Option<Arc<MapsOutput>>,
    /// The worker's error for the newest generation (the document stays editable).
    pub error: Option<String>,
    /// The error is only a hint (nothing to compute yet: the mask is empty).
    pub error_is_hint: bool,
    /// Job time of the shown result.
    pub elapsed: Option<Duration>,
    pub(crate) textures: HashMap<ViewMode, (u64, egui::TextureHandle, PxRect)>,
    pub(crate) maps_uploaded: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    Info,
    Warning,
    Error,
}

pub struct Notice {
    pub level: Level,
    pub text: String,
    pub at: Instant,
}

/// Something that replaces the document, so it waits for the unsaved-changes prompt.
#[derive(Clone, Debug)]
pub enum Action {
    Open(PathBuf),
    OpenDialog,
    /// Close the document, leaving the window empty.
    Close,
    Quit,
}

pub enum Modal {
    /// "Save changes?" before `then`.
    Unsaved {
        then: Action,
    },
    /// A project's image no longer exists.
    Locate {
        project_path: PathBuf,
        project: Box<Project>,
        /// The path field (when no file dialog can be shown).
        typed: String,
    },
    Recovery(FoundRecovery),
    /// A path typed by hand (File > Open path…, or no native dialog could be shown).
    PathEntry {
        purpose: PathPurpose,
        text: String,
    },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PathPurpose {
    Open,
    SaveProject,
    Export,
}

pub struct ExportState {
    pub path: PathBuf,
    pub started: Instant,
}

/// How the app is started (tests inject dialogs, engines and folders).
pub struct AppOptions {
    /// Open this file; `None` opens the demo scene when `open_demo`.
    pub open: Option<PathBuf>,
    pub open_demo: bool,
    pub dialogs: Box<dyn FileDialogs>,
    /// The worker's engine; `None` is the real pipeline.
    pub engine: Option<Box<dyn Engine>>,
    /// Settings and recovery folder.
    pub state_dir: PathBuf,
    pub autosave_interval: Duration,
    /// Offer a crash-recovery copy found at start.
    pub check_recovery: bool,
}

impl Default for AppOptions {
    fn default() -> Self {
        AppOptions {
            open: None,
            open_demo: true,
            dialogs: Box::new(NativeDialogs::default()),
            engine: None,
            state_dir: settings::default_state_dir(),
            autosave_interval: Duration::from_secs(30),
            check_recovery: true,
        }
    }
}

struct Autosave {
    interval: Duration,
    last_at: Instant,
    last_revision: u64,
    in_flight: Option<std::thread::JoinHandle<caustics::Result<PathBuf>>>,
    /// Successful autosaves (tests).
    count: usize,
}

pub struct EditorApp {
    pub doc: Option<Document>,
    pub canvas: CanvasState,
    pub ui_state: UiState,
    pub worker: Worker,
    pub gpu: Option<GpuState>,
    pub preview: Preview,
    /// The generation and maps key of the last request sent.
    pub sent_generation: u64,
    sent_maps_key: Option<u64>,
    /// Results dropped because a newer request had been sent.
    pub stale_discarded: usize,
    pub notices: Vec<Notice>,
    pub modal: Option<Modal>,
    pub settings: Settings,
    pub dialogs: Box<dyn FileDialogs>,
    pub exporting: Option<ExportState>,
    pub state_dir: PathBuf,
    autosave: Autosave,
    allow_close: bool,
    title: String,
    pub(crate) fallback_tex: Option<(u64, egui::TextureHandle)>,
    pub(crate) ctx: egui::Context,
    /// A file being decoded off the UI thread (see [`EditorApp::open_in_background`]).
    pub opening: Option<Opening>,
    /// When the mask was last sent during the current stroke.
    stroke_sent_at: Option<Instant>,
}

/// The shortest time between two previews sent while a stroke is painted.
pub const STROKE_PREVIEW_INTERVAL: Duration = Duration::from_millis(40);

/// A decode running on a background thread, and what to do with its result.
pub struct Opening {
    /// Shown in the status bar.
    pub path: PathBuf,
    pub purpose: OpenPurpose,
    rx: std::sync::mpsc::Receiver<Result<Decoded, String>>,
}

/// Why a file is decoded, so that [`EditorApp::poll_opening`] finishes the right way.
pub enum OpenPurpose {
    /// Menu, drag and drop, recent files, the command line, the demo scene.
    Open,
    /// A crash-recovery copy: installed, then pointed back at the project it came from.
    Recover(FoundRecovery),
    /// The locate prompt's project with its image at a new path; the prompt as it was, to
    /// show again if the new path does not load.
    Locate(Modal),
}

impl EditorApp {
    pub fn new(cc: &eframe::CreationContext<'_>, opts: AppOptions) -> Self {
        let ctx = cc.egui_ctx.clone();
        let repaint_ctx = ctx.clone();
        let repaint = move || repaint_ctx.request_repaint();
        let worker = match opts.engine {
            Some(e) => Worker::with_engine(e, repaint),
            None => Worker::spawn(repaint),
        };
        let gpu = cc.wgpu_render_state.clone().map(|rs| {
            let mut comp = GpuCompositor::new(&rs.device, &rs.queue);
            comp.prepare_format(&rs.device, rs.target_format);
            rs.renderer.write().callback_resources.insert(comp);
            GpuState { render_state: rs }
        });
        let mut app = EditorApp {
            doc: None,
            canvas: CanvasState::default(),
            ui_state: UiState {
                view: ViewMode::Composite,
                display: Display::default(),
                export: ExportOptions::default(),
            },
            worker,
            gpu,
            preview: Preview::default(),
            sent_generation: 0,
            sent_maps_key: None,
            stale_discarded: 0,
            notices: Vec::new(),
            modal: None,
            settings: Settings::load(&opts.state_dir),
            dialogs: opts.dialogs,
            exporting: None,
            state_dir: opts.state_dir,
            autosave: Autosave {
                interval: opts.autosave_interval,
                last_at: Instant::now(),
                last_revision: 0,
                in_flight: None,
                count: 0,
            },
            allow_close: false,
            title: String::new(),
            fallback_tex: None,
            ctx,
            opening: None,
            stroke_sent_at: None,
        };
        if let Some(p) = opts.open {
            app.open_in_background(&p);
        } else if opts.open_demo {
            if let Err(e) = app.open_demo() {
                app.notify(
                    Level::Warning,
                    format!("the demo scene could not be opened: {e}"),
                );
            }
        }
        if opts.check_recovery {
            if let Some(found) = settings::find_recovery(&app.state_dir) {
                app.modal = Some(Modal::Recovery(found));
            }
        }
        app
    }

    pub fn notify(&mut self, level: Level, text: impl Into<String>) {
        let text = text.into();
        if level == Level::Error {
            eprintln!("caustics: {text}");
        }
        self.notices.push(Notice {
            level,
            text,
            at: Instant::now(),
        });
        if self.notices.len() > 8 {
            self.notices.remove(0);
        }
    }

    // ------------------------------------------------------------------------------------
    // Opening
    // ------------------------------------------------------------------------------------

    /// Asks before replacing unsaved work, then runs `action`.
    pub fn request(&mut self, action: Action) {
        if self.doc.as_ref().is_some_and(|d| d.is_dirty()) {
            self.modal = Some(Modal::Unsaved { then: action });
        } else {
            self.run_action(action);
        }
    }

    pub(crate) fn run_action(&mut self, action: Action) {
        match action {
            Action::Open(p) => self.open_in_background(&p),
            Action::OpenDialog => {
                if let Some(p) = self.dialogs.open() {
                    self.open_in_background(&p);
                } else {
                    self.dialog_fallback(PathPurpose::Open, String::new());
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

    /// Runs `job` on a new thread; its result is finished by [`EditorApp::poll_opening`]
    /// according to `purpose`. A panic in a decoder becomes an error message.
    fn decode_in_background(
        &mut self,
        path: &Path,
        purpose: OpenPurpose,
        job: impl FnOnce() -> Result<Decoded, String> + Send + 'static,
    ) {
        let (tx, rx) = std::sync::mpsc::channel();
        let ctx = self.ctx.clone();
        let shown = path.display().to_string();
        let spawned = std::thread::Builder::new()
            .name("caustics-open".into())
            .spawn(move || {
                let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(job))
                    .unwrap_or_else(|_| Err(format!("{shown}: the decoder failed")));
                let _ = tx.send(r);
                ctx.request_repaint();
            });
        match spawned {
            Ok(_) => {
                self.opening = Some(Opening {
                    path: path.to_path_buf(),
                    purpose,
                    rx,
                })
            }
            Err(e) => self.notify(Level::Error, format!("cannot start loading: {e}")),
        }
    }

    /// Finishes a background decode that is done; returns whether one is still pending.
    pub fn poll_opening(&mut self) -> bool {
        let Some(op) = &self.opening else {
            return false;
        };
        let r = match op.rx.try_recv() {
            Ok(r) => r,
            Err(std::sync::mpsc::TryRecvError::Empty) => return true,
            Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                Err(format!("{}: loading stopped", op.path.display()))
            }
        };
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

    /// Whether a file is being decoded.
    pub fn is_opening(&self) -> bool {
        self.opening.is_some()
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
            Decoded::Image { path, image, info } => {
                if info.non_finite > 0 {
                    self.notify(
                        Level::Warning,
                        format!(
                            "{} pixels held NaN or infinite values and were replaced",
                            info.non_finite
                        ),
                    );
                }
                let mut doc = Document::new(image, Some(path.clone()));
                doc.image_info = Some(info);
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

    fn install_project(&mut self, path: &Path, project: &Project, files: ProjectFiles) -> Document {
        let ProjectFiles {
            image,
            info,
            mask,
            depth,
        } = files;
        let size = image.size();
        let mut doc = Document::new(image, Some(project.image.clone()));
        doc.image_info = Some(info);
        match mask {
            Ok(m) => doc.set_mask(m),
            Err(caustics::Error::SizeMismatch {
                got_w,
                got_h,
                want_w,
                want_h,
                ..
            }) => self.notify(
                Level::Error,
                format!(
                    "The mask {} is {got_w}×{got_h} pixels but the image is {want_w}×{want_h}: \
                     it was not loaded. Paint a new mask, or open a mask made for this image.",
                    project.mask.display()
                ),
            ),
            Err(e) => self.notify(
                Level::Error,
                format!("the mask was not loaded ({e}); the mask is empty"),
            ),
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
        match project.params.validate() {
            Ok(()) => doc.params = project.params.clone(),
            Err(e) => self.notify(
                Level::Error,
                format!("the project's parameters were refused ({e}); defaults used"),
            ),
        }
        doc.project_path = Some(path.to_path_buf());
        doc.mark_saved();
        doc
    }

    /// Replaces the document and resets everything derived from the old one.
    /// Closes the document without asking (see [`EditorApp::request`]): its recovery copy
    /// goes, a result still computing for it is discarded when it arrives.
    pub fn close_document(&mut self) {
        self.discard_recovery();
        self.doc = None;
        self.preview = Preview::default();
        self.sent_generation += 1;
        self.preview.generation = self.sent_generation;
        self.sent_maps_key = None;
        self.canvas.placing.clear();
        self.canvas.dragging_corner = None;
        self.fallback_tex = None;
    }

    pub fn set_document(&mut self, doc: Document) {
        self.discard_recovery();
        self.doc = Some(doc);
        self.preview = Preview::default();
        self.canvas.fit_pending = true;
        self.canvas.placing.clear();
        self.canvas.dragging_corner = None;
        self.fallback_tex = None;
        self.sent_maps_key = None;
        // A document that comes with a mask shows its caustic; a fresh image shows the
        // mask overlay for painting.
        let has_mask = self
            .doc
            .as_ref()
            .is_some_and(|d| d.mask.data.iter().any(|&v| v > 0.0));
        self.canvas.show_overlay = !has_mask;
        if has_mask && matches!(self.canvas.tool, Tool::Brush | Tool::Eraser) {
            self.canvas.tool = Tool::Quad;
        }
        let hdr = self
            .doc
            .as_ref()
            .and_then(|d| d.image_info)
            .is_some_and(|i| i.hdr);
        self.ui_state.display = Display {
            exposure: 0.0,
            rolloff: hdr,
        };
        self.autosave.last_revision = self.doc.as_ref().map_or(0, |d| d.revision());
    }

    /// The demo scene shipped in `assets/demo`.
    pub fn open_demo(&mut self) -> Result<(), String> {
        let dir =
            demo_dir().ok_or("assets/demo not found next to the executable or the sources")?;
        let project = dir.join("demo.caustics");
        if project.exists() {
            self.open_in_background(&project);
        } else {
            let (image, info) =
                caustics::io::load_image(&dir.join("scene.png")).map_err(|e| e.to_string())?;
            let size = image.size();
            let mut doc = Document::new(image, Some(dir.join("scene.png")));
            doc.image_info = Some(info);
            doc.set_mask(
                caustics::io::load_mask(&dir.join("mask.png"), Some(size))
                    .map_err(|e| e.to_string())?,
            );
            let q: serde_json::Value = serde_json::from_str(
                &std::fs::read_to_string(dir.join("quad.json"))
                    .map_err(|e| format!("quad.json: {e}"))?,
            )
            .map_err(|e| format!("quad.json: {e}"))?;
            let quad: caustics::projection::Quad =
                serde_json::from_value(q["quad"].clone()).map_err(|e| format!("quad.json: {e}"))?;
            doc.params.projection.quad = Some(quad);
            doc.mark_saved();
            self.set_document(doc);
        }
        // The demo is a template: saving asks where, never over the shipped files.
        if let Some(d) = self.doc.as_mut() {
            d.project_path = None;
        }
        Ok(())
    }

    // ------------------------------------------------------------------------------------
    // Saving and exporting
    // ------------------------------------------------------------------------------------

    /// Ctrl+S: saves where the project was, or asks.
    pub fn save(&mut self) -> Result<bool, String> {
        match self.doc.as_ref().and_then(|d| d.project_path.clone()) {
            Some(p) => self.save_project_to(&p).map(|_| true),
            None => self.save_as(),
        }
    }

    pub fn save_as(&mut self) -> Result<bool, String> {
        let Some(doc) = &self.doc else {
            return Ok(false);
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
        match self.dialogs.save_project(&suggested) {
            Some(p) => self
                .save_project_to(&with_project_extension(p))
                .map(|_| true),
            None => {
                self.dialog_fallback(PathPurpose::SaveProject, suggested.display().to_string());
                Ok(false)
            }
        }
    }

    /// When the native dialog could not be shown at all, asks for the path in the window.
    pub(crate) fn dialog_fallback(&mut self, purpose: PathPurpose, text: String) {
        if let Some(why) = self.dialogs.take_unavailable() {
            self.notify(Level::Warning, why);
            self.modal = Some(Modal::PathEntry { purpose, text });
        }
    }

    /// Carries out a path typed in the path field.
    pub fn submit_path(&mut self, purpose: PathPurpose, path: PathBuf) {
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

    /// Writes the project at `path` and its mask next to it as `<name>.mask.png`.
    pub fn save_project_to(&mut self, path: &Path) -> Result<(), String> {
        let doc = self.doc.as_mut().ok_or("no document")?;
        let image = doc.image_path.clone().ok_or("the image has no file")?;
        let path = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or("project".into());
        let mask_path = path.with_file_name(format!("{stem}.mask.png"));
        caustics::io::save_mask_png(&mask_path, &doc.mask).map_err(|e| e.to_string())?;
        let project = Project {
            image: std::path::absolute(&image).unwrap_or(image),
            depth_source: doc.depth_source_path.clone(),
            mask: mask_path,
            params: doc.params.clone(),
        };
        project.save(&path).map_err(|e| e.to_string())?;
        doc.project_path = Some(path.clone());
        doc.mark_saved();
        self.discard_recovery();
        self.settings.add_recent(&path);
        let _ = self.settings.save(&self.state_dir);
        self.notify(Level::Info, format!("saved {}", path.display()));
        Ok(())
    }

    fn job_inputs(&self) -> Option<JobInputs> {
        let d = self.doc.as_ref()?;
        Some(JobInputs {
            inputs: caustics::pipeline::Inputs {
                image: d.image.clone(),
                image_key: d.image_key,
                depth_source: d.depth_source.clone(),
                depth_source_key: d.depth_source_key,
                mask: d.mask.clone(),
                mask_key: d.mask_gen,
            },
            params: d.params.clone(),
        })
    }

    /// Ctrl+E: asks where, then exports.
    pub fn export_dialog(&mut self) {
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
        if let Some(p) = self.dialogs.export(&suggested) {
            if let Err(e) = self.start_export(&p) {
                self.notify(Level::Error, e);
            }
        } else {
            self.dialog_fallback(PathPurpose::Export, suggested.display().to_string());
        }
    }

    /// Exports the full-resolution composite (the engine's exact path) to `path`.
    pub fn start_export(&mut self, path: &Path) -> Result<(), String> {
        let format = FileFormat::from_path(path).map_err(|e| e.to_string())?;
        let inputs = self.job_inputs().ok_or("no document")?;
        if inputs.params.projection.quad.is_none() {
            return Err("place the quad first (Q, then click its four corners)".into());
        }
        let mut options = self.ui_state.export;
        if format == FileFormat::Jpeg {
            options.bits = Some(8);
        }
        self.worker.export(ExportJob {
            inputs,
            path: path.to_path_buf(),
            options,
        });
        self.exporting = Some(ExportState {
            path: path.to_path_buf(),
            started: Instant::now(),
        });
        Ok(())
    }

    // ------------------------------------------------------------------------------------
    // Worker
    // ------------------------------------------------------------------------------------

    /// Takes the worker's results; a result for an older generation than the last sent is
    /// dropped and counted.
    pub fn process_worker_results(&mut self) {
        for r in self.worker.poll() {
            self.accept(r);
        }
    }

    pub(crate) fn accept(&mut self, r: Response) {
        match r {
            Response::Maps {
                generation,
                kind,
                result,
                elapsed,
            } => {
                if generation != self.sent_generation {
                    self.stale_discarded += 1;
                    return;
                }
                match result {
                    Ok(m) => {
                        self.preview.generation = generation;
                        self.preview.kind = Some(kind);
                        self.preview.maps = Some(m);
                        self.preview.error = None;
                        self.preview.elapsed = Some(elapsed);
                        self.preview.maps_uploaded = false;
                        self.preview.textures.clear();
                    }
                    Err(JobError::Cancelled) => {}
                    Err(e) => {
                        self.preview.generation = generation;
                        self.preview.kind = Some(kind);
                        self.preview.maps = None;
                        self.preview.error_is_hint = matches!(e, JobError::Hint(_));
                        self.preview.error = Some(e.to_string());
                        self.preview.maps_uploaded = false;
                        self.preview.textures.clear();
                    }
                }
            }
            Response::Export {
                path,
                result,
                elapsed,
            } => {
                self.exporting = None;
                match result {
                    Ok(()) => self.notify(
                        Level::Info,
                        format!(
                            "exported {} in {:.1} s",
                            path.display(),
                            elapsed.as_secs_f64()
                        ),
                    ),
                    Err(JobError::Cancelled) => self.notify(Level::Info, "export cancelled"),
                    Err(e) => self.notify(Level::Error, format!("export failed: {e}")),
                }
            }
        }
    }

    /// Sends the document's state when something the maps depend on changed.
    ///
    /// While a stroke is painted the caustic follows it: the mask is sent again once the
    /// preview of the last one is shown, and at most every [`STROKE_PREVIEW_INTERVAL`], so
    /// the worker always finishes a preview instead of being cancelled at every dab.
    pub fn sync_worker(&mut self) {
        let Some(doc) = &self.doc else { return };
        let key = doc.maps_key();
        if self.sent_maps_key == Some(key) {
            return;
        }
        if doc.stroke_active() {
            let shown = self.preview.generation == self.sent_generation;
            let since = self.stroke_sent_at.map(|t| t.elapsed());
            if !shown {
                // The worker's result asks for the next frame.
                return;
            }
            if let Some(wait) = since.and_then(|s| STROKE_PREVIEW_INTERVAL.checked_sub(s)) {
                self.ctx.request_repaint_after(wait);
                return;
            }
            self.stroke_sent_at = Some(Instant::now());
        } else {
            self.stroke_sent_at = None;
        }
        self.sent_maps_key = Some(key);
        self.sent_generation += 1;
        let inputs = self.job_inputs().expect("document");
        self.worker.submit(Request {
            generation: self.sent_generation,
            inputs,
            preview_factor: None,
        });
    }

    /// Whether the newest request's result is shown and nothing is computing.
    pub fn is_settled(&self) -> bool {
        self.preview.generation == self.sent_generation && !self.worker.is_busy()
    }

    /// Uploads what changed to the GPU: a new image, the mask's changed rectangle, new maps.
    pub fn sync_gpu(&mut self) {
        let (Some(g), Some(doc)) = (self.gpu.as_mut(), self.doc.as_mut()) else {
            return;
        };
        let rs = &g.render_state;
        let mut renderer = rs.renderer.write();
        let Some(comp) = renderer.callback_resources.get_mut::<GpuCompositor>() else {
            return;
        };
        if comp.image_key != doc.image_key {
            let k = comp.set_image(&rs.device, &rs.queue, &doc.image, doc.image_key);
            if k > 1 {
                self.notices.push(Notice {
                    level: Level::Info,
                    text: format!(
                        "the image ({}×{}) is larger than this GPU's textures ({} px a side): \
                         the live preview shows it at 1/{k} resolution; export is full \
                         resolution",
                        doc.image.width, doc.image.height, comp.max_side
                    ),
                    at: Instant::now(),
                });
            }
            comp.mask_gen = 0;
            self.preview.maps_uploaded = false;
        }
        if comp.mask_gen != doc.mask_gen {
            let damage = doc.take_mask_damage();
            let rect = if comp.mask_gen == 0 { None } else { damage };
            comp.update_mask(&rs.queue, &doc.mask, rect, doc.mask_gen);
        }
        if !self.preview.maps_uploaded {
            for i in 0..2 {
                let m = self.preview.maps.as_ref().and_then(|m| m.maps[i].clone());
                comp.set_map(&rs.device, &rs.queue, i, m.as_ref().map(|m| &m.map));
            }
            self.preview.maps_uploaded = true;
        }
    }

    // ------------------------------------------------------------------------------------
    // Recovery
    // ------------------------------------------------------------------------------------

    fn autosave_tick(&mut self) {
        if let Some(h) = &self.autosave.in_flight {
            if h.is_finished() {
                let h = self.autosave.in_flight.take().unwrap();
                match h.join() {
                    Ok(Ok(_)) => self.autosave.count += 1,
                    Ok(Err(e)) => self.notify(Level::Warning, format!("autosave failed: {e}")),
                    Err(_) => self.notify(Level::Warning, "autosave failed"),
                }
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
        let (mask, params, depth) = (
            doc.mask.clone(),
            doc.params.clone(),
            doc.depth_source_path.clone(),
        );
        let project = doc.project_path.clone();
        let state = self.state_dir.clone();
        self.autosave.last_revision = doc.revision();
        self.autosave.last_at = Instant::now();
        self.autosave.in_flight = Some(std::thread::spawn(move || {
            settings::write_recovery(
                &state,
                &image,
                depth.as_deref(),
                &mask,
                &params,
                project.as_deref(),
            )
        }));
    }

    /// Writes the recovery copy now and waits for it (tests; and the autosave's own code).
    pub fn autosave_now(&mut self) -> usize {
        self.autosave.last_at = Instant::now() - self.autosave.interval;
        self.autosave_tick();
        if let Some(h) = self.autosave.in_flight.take() {
            match h.join() {
                Ok(Ok(_)) => self.autosave.count += 1,
                Ok(Err(e)) => self.notify(Level::Warning, format!("autosave failed: {e}")),
                Err(_) => {}
            }
        }
        self.autosave.count
    }

    fn discard_recovery(&mut self) {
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
    fn finish_recovery(&mut self, found: &FoundRecovery) {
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

    // ------------------------------------------------------------------------------------
    // Frame
    // ------------------------------------------------------------------------------------

    pub fn undo(&mut self) {
        if let Some(d) = self.doc.as_mut() {
            d.undo();
        }
    }

    pub fn redo(&mut self) {
        if let Some(d) = self.doc.as_mut() {
            d.redo();
        }
    }

    fn shortcuts(&mut self, ctx: &egui::Context) {
        let cmd = Modifiers::COMMAND;
        let sc = |m: Modifiers, k: Key| KeyboardShortcut::new(m, k);
        let (redo, redo_y, undo, save_as, save, export, open, close) = ctx.input_mut(|i| {
            (
                i.consume_shortcut(&sc(cmd | Modifiers::SHIFT, Key::Z)),
                i.consume_shortcut(&sc(cmd, Key::Y)),
                i.consume_shortcut(&sc(cmd, Key::Z)),
                i.consume_shortcut(&sc(cmd | Modifiers::SHIFT, Key::S)),
                i.consume_shortcut(&sc(cmd, Key::S)),
                i.consume_shortcut(&sc(cmd, Key::E)),
                i.consume_shortcut(&sc(cmd, Key::O)),
                i.consume_shortcut(&sc(cmd, Key::W)),
            )
        });
        let typing = ctx.egui_wants_keyboard_input();
        if self.modal.is_some() || self.exporting.is_some() {
            return;
        }
        if !typing {
            if redo || redo_y {
                self.redo();
            } else if undo {
                self.undo();
            }
        }
        if save_as {
            if let Err(e) = self.save_as() {
                self.notify(Level::Error, e);
            }
        } else if save {
            if let Err(e) = self.save() {
                self.notify(Level::Error, e);
            }
        }
        if export {
            self.export_dialog();
        }
        if open {
            self.request(Action::OpenDialog);
        }
        if close && self.doc.is_some() {
            self.request(Action::Close);
        }
        if typing || self.modal.is_some() {
            return;
        }
        let pressed = |k| ctx.input(|i| i.key_pressed(k) && i.modifiers.is_none());
        for (k, t) in [
            (Key::B, Tool::Brush),
            (Key::E, Tool::Eraser),
            (Key::Q, Tool::Quad),
            (Key::H, Tool::Pan),
        ] {
            if pressed(k) {
                self.canvas.tool = t;
            }
        }
        if pressed(Key::OpenBracket) {
            self.canvas.brush.radius = (self.canvas.brush.radius / 1.2).max(0.5);
        }
        if pressed(Key::CloseBracket) {
            self.canvas.brush.radius = (self.canvas.brush.radius * 1.2).min(2000.0);
        }
        if pressed(Key::Escape) {
            self.canvas.placing.clear();
        }
        if pressed(Key::F) {
            self.canvas.fit_pending = true;
        }
        if pressed(Key::Num1) {
            self.canvas.one_to_one_pending = true;
        }
        if pressed(Key::O) {
            self.canvas.show_overlay = !self.canvas.show_overlay;
        }
    }

    fn handle_drops(&mut self, ctx: &egui::Context) {
        let dropped = ctx.input(|i| i.raw.dropped_files.first().map(|f| f.path().to_path_buf()));
        if let Some(p) = dropped {
            self.request(Action::Open(p));
        }
    }

    fn update_title(&mut self) {
        let name = match &self.doc {
            Some(d) => d
                .project_path
                .as_ref()
                .or(d.image_path.as_ref())
                .and_then(|p| p.file_name())
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| "untitled".into()),
            None => String::new(),
        };
        let dirty = self.doc.as_ref().is_some_and(|d| d.is_dirty());
        let title = if name.is_empty() {
            "caustics".to_string()
        } else {
            format!("{}{name} — caustics", if dirty { "● " } else { "" })
        };
        if title != self.title {
            self.ctx
                .send_viewport_cmd(ViewportCommand::Title(title.clone()));
            self.title = title;
        }
    }

    /// The window title as last set (the unsaved mark is "● ").
    pub fn title(&self) -> &str {
        &self.title
    }

    /// One frame's work after the UI: requests, uploads, title, autosave.
    pub fn end_frame(&mut self) {
        if self.ctx.input(|i| i.pointer.any_released()) {
            if let Some(d) = self.doc.as_mut() {
                d.seal();
            }
        }
        self.sync_worker();
        self.sync_gpu();
        self.update_title();
        self.autosave_tick();
        if self.worker.is_busy() || self.exporting.is_some() {
            self.ctx.request_repaint_after(Duration::from_millis(100));
        }
    }

    pub fn unique_key() -> u64 {
        unique_key()
    }
}

impl eframe::App for EditorApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        if ctx.input(|i| i.viewport().close_requested()) && !self.allow_close {
            if self.doc.as_ref().is_some_and(|d| d.is_dirty()) {
                ctx.send_viewport_cmd(ViewportCommand::CancelClose);
                self.modal = Some(Modal::Unsaved { then: Action::Quit });
            } else {
                self.discard_recovery();
            }
        }
        self.process_worker_results();
        if self.poll_opening() {
            ctx.request_repaint_after(std::time::Duration::from_millis(30));
        }
        self.handle_drops(&ctx);
        self.shortcuts(&ctx);
        self.menu_bar(ui);
        self.status_bar(ui);
        self.side_panel(ui);
        egui::CentralPanel::no_frame().show(ui, |ui| {
            self.canvas_ui(ui);
            self.notices_ui(ui);
        });
        self.modals(&ctx);
        self.end_frame();
    }

    fn on_exit(&mut self) {
        // A clean exit leaves no recovery copy behind (unsaved work was confirmed away).
        if !self.doc.as_ref().is_some_and(|d| d.is_dirty()) || self.allow_close {
            self.discard_recovery();
        }
    }
}

/// The decoded files of a project.
pub struct ProjectFiles {
    image: caustics::Image,
    info: caustics::io::ImageInfo,
    mask: caustics::Result<caustics::Plane>,
    depth: Option<caustics::Result<(caustics::Image, caustics::io::ImageInfo)>>,
}

/// What opening a path found, decoded and ready for the UI thread to install.
// One value per open, moved once: the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
pub enum Decoded {
    Image {
        path: PathBuf,
        image: caustics::Image,
        info: caustics::io::ImageInfo,
    },
    Project {
        path: PathBuf,
        project: Project,
        files: Box<ProjectFiles>,
    },
    /// A project whose image has moved: the UI offers to locate it.
    MissingImage {
        path: PathBuf,
        project: Box<Project>,
    },
}

/// The slow half of opening, safe off the UI thread: reads the project and decodes its image,
/// mask and depth source, or the image.
pub fn decode_for_open(path: &Path) -> Result<Decoded, String> {
    let is_project = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case(PROJECT_EXTENSION))
        || FileFormat::from_path(path).is_err();
    if is_project {
        let project = Project::load(path).map_err(|e| e.to_string())?;
        if !project.image.exists() {
            return Ok(Decoded::MissingImage {
                path: path.to_path_buf(),
                project: Box::new(project),
            });
        }
        let files = Box::new(decode_project_files(&project)?);
        Ok(Decoded::Project {
            path: path.to_path_buf(),
            project,
            files,
        })
    } else {
        let (image, info) = caustics::io::load_image(path).map_err(|e| e.to_string())?;
        Ok(Decoded::Image {
            path: path.to_path_buf(),
            image,
            info,
        })
    }
}

fn decode_project_files(project: &Project) -> Result<ProjectFiles, String> {
    let (image, info) = caustics::io::load_image(&project.image).map_err(|e| e.to_string())?;
    let mask = caustics::io::load_mask(&project.mask, Some(image.size()));
    let depth = project
        .depth_source
        .as_deref()
        .map(caustics::io::load_image);
    Ok(ProjectFiles {
        image,
        info,
        mask,
        depth,
    })
}

/// Where to suggest writing next to `file`: its folder, unless that is the shipped demo's
/// (then the current folder, or the home folder).
fn default_dir(file: &Path) -> PathBuf {
    let dir = file.parent().map(Path::to_path_buf).unwrap_or_default();
    let canon = |p: &Path| std::fs::canonicalize(p).ok();
    let is_demo = demo_dir()
        .and_then(|d| canon(&d))
        .is_some_and(|d| canon(&dir) == Some(d));
    if !is_demo && dir.is_dir() {
        return dir;
    }
    std::env::var_os("HOME")
        .map(PathBuf::from)
        .filter(|h| h.is_dir())
        .or_else(|| std::env::current_dir().ok())
        .unwrap_or_default()
}

fn with_project_extension(mut p: PathBuf) -> PathBuf {
    if p.extension().is_none() {
        p.set_extension(PROJECT_EXTENSION);
    }
    p
}

/// `assets/demo` next to the executable (installed), above it (cargo's target folder), or
/// in the source tree.
pub fn demo_dir() -> Option<PathBuf> {
    let mut candidates = Vec::new();
    if let Ok(exe) = std::env::current_exe() {
        let mut d = exe.parent().map(Path::to_path_buf);
        for _ in 0..4 {
            let Some(dir) = d else { break };
            candidates.push(dir.join("assets/demo"));
            d = dir.parent().map(Path::to_path_buf);
        }
    }
    candidates.push(Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/demo"));
    candidates
        .into_iter()
        .find(|d| d.join("scene.png").exists() || d.join("demo.caustics").exists())
        .map(|d| std::path::absolute(&d).unwrap_or(d))
}
