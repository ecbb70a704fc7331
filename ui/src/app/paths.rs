//! Where files are: whether a file is the shipped demo's, and where to suggest writing.

use crate::demo::demo_dir;
use caustics::project::PROJECT_EXTENSION;
use std::path::{Path, PathBuf};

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
    directories::UserDirs::new()
        .map(|u| u.home_dir().to_path_buf())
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
