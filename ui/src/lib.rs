//! The caustics editor: egui/eframe on the wgpu backend, over the `caustics` engine.
//!
//! - [`app`]: the `eframe::App`, a thin view over plain state;
//! - [`document`]: the document and its one edit function, with undo;
//! - [`worker`]: the background thread that owns every FFT and filter;
//! - [`canvas`]: view transform, brush, quad tool; [`gpu`]: the WGSL composite;
//! - [`panels`]: menus, sliders, status bar, prompts; [`settings`]: recent files, recovery;
//! - [`cli`]: the `caustics` binary's entry point: the editor, or the command line (one
//!   module per subcommand); [`bench`]: `caustics bench`;
//! - [`demo`]: the demo scene in `assets/demo`, for the editor and the bench.

pub mod app;
pub mod bench;
pub mod canvas;
pub mod cli;
pub mod demo;
pub mod dialogs;
pub mod document;
pub mod gpu;
pub mod panels;
pub mod settings;
pub mod worker;

pub use app::{AppOptions, EditorApp};
