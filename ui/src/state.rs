//! The editor's plain state besides the document: what the panels and the canvas read.
//!
//! Nothing here does anything: the views read these values and return
//! [`Intent`](crate::intent::Intent)s, and the app changes them in one place
//! ([`EditorApp::apply`](crate::app::EditorApp::apply)).

use crate::document::Brush;
use crate::gpu::Display;
use crate::settings::FoundRecovery;
use crate::worker::JobKind;
use crate::worker::Rebuilt;
use caustics::io::ExportOptions;
use caustics::pipeline::{GlassOutput, MapsOutput};
use caustics::project::Project;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The canvas's tools.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tool {
    Brush,
    Eraser,
    Quad,
    Pan,
}

impl Tool {
    pub const ALL: [Tool; 4] = [Tool::Brush, Tool::Eraser, Tool::Quad, Tool::Pan];

    pub fn label(self) -> &'static str {
        match self {
            Tool::Brush => "Brush (B)",
            Tool::Eraser => "Eraser (E)",
            Tool::Quad => "Quad (Q)",
            Tool::Pan => "Pan (H)",
        }
    }
}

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
    /// The photo with only the selected layer's rebuilt background under its mask (what
    /// the glass is seen through): to judge the hole filling.
    Background,
}

impl ViewMode {
    pub const ALL: [ViewMode; 8] = [
        ViewMode::Composite,
        ViewMode::Original,
        ViewMode::Mask,
        ViewMode::Depth,
        ViewMode::Map(0),
        ViewMode::Map(1),
        ViewMode::Projected,
        ViewMode::Background,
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
            ViewMode::Background => "Background",
        }
    }
}

/// The session's choices that are not part of the document: the view, the display and
/// export settings, the tool and the brush.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UiState {
    pub view: ViewMode,
    pub display: Display,
    pub export: ExportOptions,
    pub tool: Tool,
    /// Radius and hardness of the brush and the eraser (which of the two comes from `tool`).
    pub brush: Brush,
    /// The mask overlay, and the quad outside the quad tool.
    pub show_overlay: bool,
    pub overlay_opacity: f32,
}

impl Default for UiState {
    fn default() -> Self {
        UiState {
            view: ViewMode::Composite,
            display: Display::default(),
            export: ExportOptions::default(),
            tool: Tool::Brush,
            brush: Brush::default(),
            show_overlay: true,
            overlay_opacity: 0.35,
        }
    }
}

/// The newest accepted result of the worker.
#[derive(Default)]
pub struct Preview {
    /// Generation of the result shown (0: none yet).
    pub generation: u64,
    pub kind: Option<JobKind>,
    /// The selected layer's maps (what the panels show).
    pub maps: Option<Arc<MapsOutput>>,
    /// The id of the layer `maps` are of.
    pub maps_layer: u64,
    /// Every visible layer's maps, by layer id (what the GPU composites).
    pub layers: Vec<(u64, Arc<MapsOutput>)>,
    /// Every visible layer's glass, by layer id, in the layers' order (what the GPU pastes
    /// into the photo).
    pub glass: Vec<(u64, Arc<GlassOutput>)>,
    /// The selected layer's rebuilt background (the "Background" view), when computed.
    pub background: Option<Arc<Rebuilt>>,
    /// The worker's error for the newest generation (the document stays editable).
    pub error: Option<String>,
    /// The error is only a hint (nothing to compute yet: the mask is empty).
    pub error_is_hint: bool,
    /// Job time of the shown result.
    pub elapsed: Option<Duration>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    Info,
    Warning,
    Error,
}

impl Level {
    /// How long a notice of this level stays on the canvas.
    pub fn shown_for(self) -> Duration {
        match self {
            Level::Error => Duration::from_secs(12),
            Level::Info | Level::Warning => Duration::from_secs(6),
        }
    }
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
    /// The demo scene shipped in `assets/demo`.
    OpenDemo,
    /// Close the document, leaving the window empty.
    Close,
    Quit,
}

/// A prompt over the window. Its text field is the prompt's own state (edited in place
/// while it is shown); everything else changes through intents.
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

/// An export the worker is running.
pub struct ExportState {
    pub path: PathBuf,
    pub started: Instant,
}
