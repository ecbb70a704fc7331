//! The editor: an `eframe::App` over plain state — the [`Document`], the session's
//! [`UiState`], the worker's newest [`Preview`], notices and prompts.
//!
//! Per frame: take the worker's results (dropping stale ones), an answered file dialog
//! and a finished background open; then each view in turn — the keyboard, the menu bar, the status bar, the side
//! panel, the canvas, the prompts — reads the state and returns intents, which
//! [`EditorApp::apply`] carries out before the next view draws; then the document's state
//! goes to the worker if anything the maps depend on changed, what changed is uploaded to
//! the GPU, and the title and the autosave follow.
//!
//! - `apply`: the one place intents change the state;
//! - `open`, `decode`: opening files (decoded off the UI thread), the demo, closing;
//! - `dialog`: the file dialogs, on a helper thread, their answers polled each frame;
//! - `save`: saving and exporting; `paths`: the demo's folder, where to suggest writing;
//! - `sync`: the worker's requests and results, the GPU uploads;
//! - `recovery`: the autosave and crash recovery; `shortcuts`: keys to intents.

mod apply;
mod decode;
mod dialog;
mod open;
mod paths;
mod recovery;
mod save;
mod shadow;
mod shortcuts;
mod sync;

use crate::canvas::Canvas;
use crate::dialogs::{DialogRunner, FileDialogs, NativeDialogs};
use crate::document::Document;
use crate::gpu::GpuCompositor;
use crate::intent::Intent;
use crate::panels;
use crate::settings::{self, Settings};
use crate::state::{Action, ExportState, Level, Modal, Notice, Preview, UiState};
use crate::worker::Worker;
use decode::Opening;
use eframe::egui_wgpu::RenderState;
use egui::ViewportCommand;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// How the app is started (tests inject dialogs, engines and folders).
pub struct AppOptions {
    /// Open this file; `None` opens the demo scene when `open_demo`.
    pub open: Option<PathBuf>,
    pub open_demo: bool,
    pub dialogs: Box<dyn FileDialogs>,
    /// The worker's engine; `None` is the real pipeline.
    pub engine: Option<Box<dyn crate::worker::Engine>>,
    /// Settings and recovery folder.
    pub state_dir: PathBuf,
    /// How long unsaved work waits before its recovery copy is written.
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

/// The autosave's timer and the copy being written.
struct Autosave {
    interval: Duration,
    last_at: Instant,
    last_revision: u64,
    in_flight: Option<std::thread::JoinHandle<caustics::Result<PathBuf>>>,
}

/// The shortest time between two previews sent while a stroke is painted.
pub const STROKE_PREVIEW_INTERVAL: Duration = Duration::from_millis(40);

pub struct EditorApp {
    pub doc: Option<Document>,
    pub canvas: Canvas,
    pub ui_state: UiState,
    pub worker: Worker,
    pub preview: Preview,
    /// The generation of the last request sent.
    pub sent_generation: u64,
    /// Results dropped because a newer request had been sent.
    pub stale_discarded: usize,
    pub notices: Vec<Notice>,
    pub modal: Option<Modal>,
    pub settings: Settings,
    pub exporting: Option<ExportState>,
    /// The maps key of the last request sent.
    sent_maps_key: Option<u64>,
    /// When the mask was last sent during the current stroke.
    stroke_sent_at: Option<Instant>,
    gpu: Option<RenderState>,
    /// The shown result's maps are on the GPU.
    gpu_maps_uploaded: bool,
    /// The file dialogs, run off the UI thread.
    dialogs: DialogRunner<dialog::DialogFor>,
    state_dir: PathBuf,
    autosave: Autosave,
    /// A file being decoded off the UI thread (see [`EditorApp::open_in_background`]).
    opening: Option<Opening>,
    /// Unsaved work was confirmed away: the window may close.
    allow_close: bool,
    title: String,
    ctx: egui::Context,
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
        let gpu = cc.wgpu_render_state.clone().inspect(|rs| {
            let mut comp = GpuCompositor::new(&rs.device, &rs.queue);
            comp.prepare_format(&rs.device, rs.target_format);
            rs.renderer.write().callback_resources.insert(comp);
        });
        let mut app = EditorApp {
            doc: None,
            canvas: Canvas::default(),
            ui_state: UiState::default(),
            worker,
            preview: Preview::default(),
            sent_generation: 0,
            stale_discarded: 0,
            notices: Vec::new(),
            modal: None,
            settings: Settings::load(&opts.state_dir),
            exporting: None,
            sent_maps_key: None,
            stroke_sent_at: None,
            gpu,
            gpu_maps_uploaded: false,
            dialogs: DialogRunner::new(opts.dialogs),
            state_dir: opts.state_dir,
            autosave: Autosave {
                interval: opts.autosave_interval,
                last_at: Instant::now(),
                last_revision: 0,
                in_flight: None,
            },
            opening: None,
            allow_close: false,
            title: String::new(),
            ctx,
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

    /// The window title as last set (the unsaved mark is "● ").
    pub fn title(&self) -> &str {
        &self.title
    }

    /// Whether a file is being decoded.
    pub fn is_opening(&self) -> bool {
        self.opening.is_some()
    }

    /// Drops the notices that have been shown long enough.
    fn expire_notices(&mut self) {
        self.notices
            .retain(|n| n.at.elapsed() < n.level.shown_for());
        if !self.notices.is_empty() {
            self.ctx.request_repaint_after(Duration::from_millis(500));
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

    /// One frame's work after the views: requests, uploads, title, autosave.
    fn end_frame(&mut self) {
        if self.ctx.input(|i| i.pointer.any_released()) {
            self.apply(Intent::Seal);
        }
        self.sync_worker();
        self.sync_gpu();
        self.update_title();
        self.autosave_tick();
        if self.worker.is_busy() || self.exporting.is_some() {
            self.ctx.request_repaint_after(Duration::from_millis(100));
        }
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
        self.poll_dialog();
        if self.poll_opening() {
            ctx.request_repaint_after(Duration::from_millis(30));
        }
        self.expire_notices();
        let worker = self.worker.status();

        let dropped = ctx.input(|i| i.raw.dropped_files.first().map(|f| f.path().to_path_buf()));
        if let Some(p) = dropped {
            self.apply(Intent::Request(Action::Open(p)));
        }
        let blocked = self.modal.is_some() || self.exporting.is_some();
        let layers = self
            .doc
            .as_ref()
            .map(|d| (d.selected_layer(), d.layer_count()));
        let keys = shortcuts::shortcuts(&ctx, &self.ui_state, blocked, layers);
        self.apply_all(keys);
        let menu = panels::menu::show(ui, self.doc.as_ref(), &self.ui_state, &self.settings.recent);
        self.apply_all(menu);
        panels::status::bar(
            ui,
            self.doc.as_ref(),
            self.canvas.hover,
            self.canvas.view.zoom,
            self.opening.as_ref().map(|o| o.path.as_path()),
            &worker,
            &self.preview,
        );
        let presets: Vec<_> = self.settings.valid_presets().collect();
        let side = panels::side::show(
            ui,
            self.doc.as_ref(),
            &self.ui_state,
            &self.preview,
            self.canvas.placing.len(),
            self.exporting.is_some(),
            &presets,
        );
        self.apply_all(side);
        egui::CentralPanel::no_frame().show(ui, |ui| {
            let (frame, edits) = self.canvas.input(ui, self.doc.as_ref(), &self.ui_state);
            self.apply_all(edits);
            self.canvas.paint(
                ui,
                &frame,
                self.doc.as_ref(),
                &self.ui_state,
                &self.preview,
                self.gpu.as_ref(),
            );
            panels::status::notices(
                ui,
                self.canvas.rect,
                self.doc.as_ref(),
                &self.preview,
                &self.notices,
            );
        });
        let answers =
            panels::prompts::show(&ctx, self.modal.as_mut(), self.exporting.as_ref(), &worker);
        self.apply_all(answers);
        self.end_frame();
    }

    fn on_exit(&mut self) {
        // A clean exit leaves no recovery copy behind (unsaved work was confirmed away).
        if !self.doc.as_ref().is_some_and(|d| d.is_dirty()) || self.allow_close {
            self.discard_recovery();
        }
    }
}
