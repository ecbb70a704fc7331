//! What the views ask for. The menus, the side panel, the prompts, the keyboard and the
//! canvas read plain state and return these; [`EditorApp::apply`](crate::app::EditorApp::apply)
//! is the one place that carries them out, so undo, the unsaved mark, the worker's requests
//! and the GPU uploads follow from one function whatever the view.

use crate::document::{Brush, Edit};
use crate::gpu::Display;
use crate::state::{Action, PathPurpose, Tool, ViewMode};
use caustics::io::ExportOptions;
use std::path::PathBuf;

#[derive(Clone, Debug)]
pub enum Intent {
    /// A change of the document, recorded for undo.
    Edit(Edit),
    /// Ends the merging of parameter changes into one undo step (a drag was released).
    Seal,
    Undo,
    Redo,
    /// Replace or close the document, asking first about unsaved work.
    Request(Action),
    /// Ctrl+S: where the project was, or asks.
    Save,
    SaveAs,
    /// Ctrl+E: asks where, then exports.
    Export,
    CancelExport,
    /// Asks for a path in the window (File ▸ Open path…).
    AskPath(PathPurpose),
    /// The path typed in the path prompt.
    SubmitPath(PathPurpose, PathBuf),
    /// The unsaved-changes prompt's answer.
    Unsaved(UnsavedChoice),
    /// The locate prompt: pick the moved image with the file dialog.
    LocateWithDialog,
    /// The locate prompt: the image is at this path.
    LocateAt(PathBuf),
    /// The recovery prompt: open the copy (`true`) or delete it.
    Recover(bool),
    /// Closes the prompt shown without doing anything.
    Dismiss,
    SetView(ViewMode),
    SetDisplay(Display),
    SetExportOptions(ExportOptions),
    SetTool(Tool),
    SetBrush(Brush),
    /// The mask overlay's visibility and opacity.
    SetOverlay {
        show: bool,
        opacity: f32,
    },
    /// Fit the image in the canvas.
    Fit,
    /// One image pixel per screen pixel.
    OneToOne,
    /// Drops the quad corners placed so far.
    CancelPlacing,
    /// Proposes the quad from the object's cast shadow, as a draft (undoable).
    FindShadow,
    /// Keeps the selected layer's look as a preset of the artist's, under this name.
    SavePreset(String),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnsavedChoice {
    Save,
    Discard,
    Cancel,
}

impl From<Edit> for Intent {
    fn from(e: Edit) -> Intent {
        Intent::Edit(e)
    }
}
