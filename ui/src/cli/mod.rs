//! The `caustics` binary: `caustics` opens the editor on the demo scene, `caustics FILE`
//! opens an image or a project, `caustics <subcommand> …` is the engine driven headless:
//!
//! - [`symmetry`]: the phase symmetry of a depth map;
//! - [`depth`]: the depth recovered from an image and its mask;
//! - [`render`]: the whole edit, from flags or a project;
//! - [`suggest`]: the draft quad from the object's cast shadow;
//! - [`crate::bench`]: the benchmark;
//! - [`install`]: the desktop entry, icon and MIME type for Linux desktops;
//! - [`args`]: the flags the subcommands share, and the terminal's progress bar.

pub mod args;
pub mod depth;
pub mod install;
pub mod render;
pub mod suggest;
pub mod symmetry;

use crate::app::{AppOptions, EditorApp};
use clap::{Parser, Subcommand};
use eframe::egui_wgpu;
use std::ffi::OsString;
use std::path::PathBuf;

/// The subcommands, so the binary knows what to hand to the command line.
pub const SUBCOMMANDS: &[&str] = &[
    "symmetry",
    "depth",
    "render",
    "suggest-quad",
    "bench",
    "install-desktop",
    "help",
];

#[derive(Parser, Debug)]
#[command(
    name = "caustics",
    version,
    about = "Procedural caustics in single images (Gutierrez et al. 2008)",
    long_about = "Adds plausible caustics to a photograph: depth from the object's luminance, \
                  phase symmetry of that depth, projected onto a quadrilateral and added to the \
                  image's luminance. Without a subcommand, `caustics [FILE]` opens the editor."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

// Parsed once per process: the size difference between variants costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Phase symmetry S of a depth map (paper eq. 1), written as a float EXR.
    Symmetry(symmetry::SymmetryCmd),
    /// Depth recovered from an image's luminance over a mask (paper 3.1).
    Depth(depth::DepthCmd),
    /// The whole edit: depth, maps, projection, composite.
    Render(render::RenderCmd),
    /// The quad proposed from the object's cast shadow, and the light's direction.
    #[command(name = "suggest-quad")]
    SuggestQuad(suggest::SuggestCmd),
    /// Benchmarks each stage and the speed/accuracy trade of the preview.
    Bench(crate::bench::BenchCmd),
    /// Installs the editor for this user on a Linux desktop: a desktop entry, the icon and
    /// the `.caustics` MIME type, under $XDG_DATA_HOME (or ~/.local/share).
    #[command(name = "install-desktop")]
    InstallDesktop(install::InstallCmd),
}

/// Runs a parsed command.
pub fn run(cli: &Cli) -> caustics::Result<()> {
    match &cli.command {
        Command::Symmetry(c) => symmetry::run(c),
        Command::Depth(c) => depth::run(c),
        Command::Render(c) => render::run(c),
        Command::SuggestQuad(c) => suggest::run(c),
        Command::Bench(c) => crate::bench::run(c),
        Command::InstallDesktop(c) => install::run(c),
    }
}

/// Parses `args` (program name first) and runs the command line; returns the exit status:
/// 0, 1 for an error (printed as `error: …`), 2 for a usage error.
pub fn main_with_args<I, T>(args: I) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { 2 } else { 0 };
        }
    };
    match run(&cli) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e}");
            1
        }
    }
}

/// What the arguments ask for.
#[derive(Debug, PartialEq)]
pub enum Invocation {
    /// The editor, optionally on a file.
    Editor(Option<PathBuf>),
    /// The command line with these arguments (program name first).
    Cli(Vec<OsString>),
}

/// Decides between the editor and the command line: a known subcommand or a flag goes to
/// the command line (`--help`, `--version`); a single other argument is a file for the
/// editor.
pub fn parse(args: Vec<OsString>) -> Invocation {
    let first = args.get(1).map(|a| a.to_string_lossy().into_owned());
    match first {
        None => Invocation::Editor(None),
        Some(a) if SUBCOMMANDS.contains(&a.as_str()) || a.starts_with('-') || args.len() > 2 => {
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
            .with_app_id(install::APP_ID)
            .with_inner_size([1400.0, 900.0])
            .with_min_inner_size([640.0, 400.0])
            .with_drag_and_drop(true),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    // The icon is built in; a decoding failure (impossible for the shipped PNG, tested)
    // would leave the desktop's default icon.
    if let Ok(icon) = eframe::icon_data::from_png_bytes(install::ICON_PNG) {
        opts.viewport = opts.viewport.with_icon(std::sync::Arc::new(icon));
    }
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
        Invocation::Cli(args) => main_with_args(args),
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

    #[test]
    fn every_subcommand_is_dispatched_to_the_command_line() {
        use clap::CommandFactory;
        let cmd = Cli::command();
        let mut known: Vec<&str> = cmd.get_subcommands().map(|c| c.get_name()).collect();
        known.push("help");
        known.sort();
        let mut listed = SUBCOMMANDS.to_vec();
        listed.sort();
        assert_eq!(known, listed);
    }
}
