//! The `caustics` binary: `caustics` opens the editor on the demo scene, `caustics FILE`
//! opens an image or a project, `caustics <subcommand> …` is the engine's command line.

use crate::app::{AppOptions, EditorApp};
use eframe::egui_wgpu;
use std::ffi::OsString;
use std::path::PathBuf;

/// What the arguments ask for.
#[derive(Debug, PartialEq)]
pub enum Invocation {
    /// The editor, optionally on a file.
    Editor(Option<PathBuf>),
    /// The engine's command line with these arguments (program name first).
    Cli(Vec<OsString>),
}

/// Decides between the editor and the engine's CLI: a known subcommand or a flag goes to
/// the CLI (`--help`, `--version`); a single other argument is a file for the editor.
pub fn parse(args: Vec<OsString>) -> Invocation {
    let first = args.get(1).map(|a| a.to_string_lossy().into_owned());
    match first {
        None => Invocation::Editor(None),
        Some(a)
            if caustics::cli::SUBCOMMANDS.contains(&a.as_str())
                || a.starts_with('-')
                || args.len() > 2 =>
        {
            Invocation::Cli(args)
        }
        Some(_) => Invocation::Editor(Some(PathBuf::from(&args[1]))),
    }
}

/// Native options: the wgpu backend, and the device's full texture limit (large photos).
pub fn native_options() -> eframe::NativeOptions {
    let mut opts = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("caustics")
            .with_inner_size([1400.0, 900.0])
            .with_min_inner_size([640.0, 400.0])
            .with_drag_and_drop(true),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    if let egui_wgpu::WgpuSetup::CreateNew(setup) = &mut opts.wgpu_options.wgpu_setup {
        let base = setup.device_descriptor.clone();
        setup.device_descriptor = std::sync::Arc::new(move |adapter| {
            let mut d = base(adapter);
            d.required_limits.max_texture_dimension_2d = adapter
                .limits()
                .max_texture_dimension_2d
                .max(d.required_limits.max_texture_dimension_2d);
            d
        });
    }
    opts
}

/// Opens the editor window; returns the exit status.
pub fn run_editor(file: Option<PathBuf>) -> i32 {
    let result = eframe::run_native(
        "caustics",
        native_options(),
        Box::new(move |cc| {
            Ok(Box::new(EditorApp::new(
                cc,
                AppOptions {
                    open: file,
                    ..AppOptions::default()
                },
            )))
        }),
    );
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("caustics: cannot open the editor window: {e}");
            1
        }
    }
}

/// The binary's entry point.
pub fn main() -> i32 {
    match parse(std::env::args_os().collect()) {
        Invocation::Editor(file) => run_editor(file),
        Invocation::Cli(args) => caustics::cli::main_with_args(args),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(a: &[&str]) -> Vec<OsString> {
        a.iter().map(OsString::from).collect()
    }

    #[test]
    fn dispatch() {
        assert_eq!(parse(args(&["caustics"])), Invocation::Editor(None));
        assert_eq!(
            parse(args(&["caustics", "a.png"])),
            Invocation::Editor(Some("a.png".into()))
        );
        assert!(matches!(
            parse(args(&["caustics", "render", "x"])),
            Invocation::Cli(_)
        ));
        assert!(matches!(
            parse(args(&["caustics", "--help"])),
            Invocation::Cli(_)
        ));
    }
}
