//! Where files are: the shipped demo, and where to suggest writing.

use crate::dialogs::PROJECT_EXTENSION;
use std::path::{Path, PathBuf};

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

/// Whether `file` lies in the shipped demo's folder: such a project is a template, which
/// saving never writes over.
pub fn in_demo_dir(file: &Path) -> bool {
    let canon = |p: &Path| std::fs::canonicalize(p).ok();
    let dir = file.parent().and_then(canon);
    dir.is_some() && demo_dir().and_then(|d| canon(&d)) == dir
}

/// Where to suggest writing next to `file`: its folder if it exists and is not the shipped
/// demo's; otherwise the home folder, or else the current folder.
pub fn default_dir(file: &Path) -> PathBuf {
    let dir = file.parent().map(Path::to_path_buf).unwrap_or_default();
    if dir.is_dir() && !in_demo_dir(file) {
        return dir;
    }
    std::env::var_os("HOME")
        .map(PathBuf::from)
        .filter(|h| h.is_dir())
        .or_else(|| std::env::current_dir().ok())
        .unwrap_or_default()
}

/// `p`, with the project extension if it has none.
pub fn with_project_extension(mut p: PathBuf) -> PathBuf {
    if p.extension().is_none() {
        p.set_extension(PROJECT_EXTENSION);
    }
    p
}
