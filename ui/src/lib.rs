//! The caustics editor: egui/eframe on the wgpu backend, over the `caustics` engine.
//!
//! The views are functions of plain state that return intents, carried out in one place:
//!
//! - [`state`]: the session's plain state (view, tool, brush, display, export, the shown
//!   result, notices, prompts); [`document`]: the document and its one edit function, with
//!   undo;
//! - [`intent`]: what the views ask for;
//! - [`panels`]: menus, side panel (its sliders from one table), status bar, prompts;
//!   [`canvas`]: view transform, brush, quad tool, and the drawing through [`gpu`], the WGSL
//!   composite; [`palette`]: every colour;
//! - [`app`]: the `eframe::App`, which draws the views and applies their intents;
//! - [`worker`]: the background thread that owns every FFT and filter; [`settings`]: recent
//!   files, recovery; [`dialogs`]: the native file dialogs behind a trait;
//! - [`cli`]: the `caustics` binary's entry point: the editor, or the command line (one
//!   module per subcommand); [`bench`]: `caustics bench`;
//! - [`demo`]: the demo scene in `assets/demo`, for the editor and the bench.
//!
//! Imports go one way: `app` → `panels`, `canvas` → `intent` → `state` → `document`, `gpu`,
//! `worker`, `settings`, `dialogs`, `palette`, `demo` → the engine.

pub mod app;
pub mod bench;
pub mod canvas;
pub mod cli;
pub mod demo;
pub mod dialogs;
pub mod document;
pub mod gpu;
pub mod intent;
pub mod palette;
pub mod panels;
pub mod settings;
pub mod state;
pub mod worker;

pub use app::{AppOptions, EditorApp};
