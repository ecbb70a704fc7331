//! Helpers of the command line's tests (`cli_subcommands`, `cli_render`, `cli_errors`,
//! `cli_layers`, `cli_merge`): the
//! `caustics` binary run as a process and in this one, a small scene written to a folder, what
//! a command prints and leaves in its folder, and the check that a failing command fails
//! cleanly. The synthetic scenes are the engine's tests' own ([`scenes`]).
#![allow(dead_code)]

#[path = "../../../tests/common/scenes.rs"]
pub mod scenes;
pub use scenes::*;

use caustics::io::{self, ExportOptions};
use caustics_editor::cli::main_with_args;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

pub struct Outcome {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

impl From<std::process::Output> for Outcome {
    fn from(out: std::process::Output) -> Outcome {
        Outcome {
            code: out.status.code().unwrap_or(-1),
            stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
            stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        }
    }
}

/// Runs the binary, `caustics ARGS`.
pub fn run(args: &[&str]) -> Outcome {
    Command::new(env!("CARGO_BIN_EXE_caustics"))
        .args(args)
        .output()
        .unwrap()
        .into()
}

/// Runs `caustics ARGS` in this process; returns the exit status.
pub fn run_here(args: &[&str]) -> i32 {
    main_with_args(std::iter::once("caustics").chain(args.iter().copied()))
}

pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

pub fn listing(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect()
}

pub const QUAD: &str = "70,60 150,64 156,112 66,108";

/// Asserts that `caustics render --project PROJECT -o OUT` succeeds and writes `expected`
/// bit for bit (`what`: what a difference would mean).
pub fn assert_project_renders(proj: &Path, out: &Path, expected: &caustics::Image, what: &str) {
    let o = run(&["render", "--project", s(proj), "-o", s(out)]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let (got, _) = io::load_image(out).unwrap();
    assert!(same_bits(expected, &got), "{what}");
}

/// A 160×120 ball on a floor as an 8-bit sRGB PNG, and its mask.
pub fn write_scene(dir: &Path) -> (PathBuf, PathBuf) {
    let (img, mask) = ball_scene(160, 120, 55.0, 45.0, 24.0);
    let ip = dir.join("photo.png");
    let mp = dir.join("photo.mask.png");
    io::save_image(&ip, &img, &ExportOptions::default()).unwrap();
    io::save_mask_png(&mp, &mask).unwrap();
    (ip, mp)
}

pub fn theta_line(stdout: &str) -> f64 {
    let line = stdout
        .lines()
        .find_map(|l| l.strip_prefix("theta: "))
        .unwrap_or_else(|| panic!("no 'theta: ' line in {stdout:?}"));
    line.trim().parse().unwrap()
}

/// Runs a failing command and checks: non-zero status, the message names `needle`, no
/// output (image or project) and no temporary file left in the folder.
pub fn assert_fails_cleanly(dir: &Path, args: &[&str], needles: &[&str]) {
    let before = listing(dir);
    let o = run(args);
    assert_ne!(o.code, 0, "{args:?} succeeded: {}", o.stdout);
    for n in needles {
        assert!(
            o.stderr.contains(n),
            "{args:?}: message {:?} does not name {n:?}",
            o.stderr
        );
    }
    assert_eq!(listing(dir), before, "{args:?} left files behind");
    // The in-process call fails the same way.
    assert_eq!(
        run_here(args),
        o.code,
        "{args:?}: in-process status differs"
    );
    assert_eq!(
        listing(dir),
        before,
        "{args:?} (in-process) left files behind"
    );
}
