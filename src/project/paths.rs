//! How paths are written in a project file and read back (see the module docs of
//! [`super`]): relative to the project's folder within [`MAX_PARENT_STEPS`] `..` steps,
//! lexically normalised, with `/` separators.

use super::MAX_PARENT_STEPS;
use std::path::{Component, Path, PathBuf};

pub(super) fn absolute(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}

/// The absolute, normalised folder of the project file.
pub(super) fn project_folder(project: &Path) -> PathBuf {
    let abs = normalize(&absolute(project));
    abs.parent().map(Path::to_path_buf).unwrap_or(abs)
}

/// Resolves `.` and `..` lexically (`/a/b/../c` → `/a/c`); `..` above the root is dropped.
pub fn normalize(p: &Path) -> PathBuf {
    let mut out: Vec<Component> = Vec::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => match out.last() {
                Some(Component::Normal(_)) => {
                    out.pop();
                }
                Some(Component::RootDir) | Some(Component::Prefix(_)) => {}
                _ => out.push(c),
            },
            other => out.push(other),
        }
    }
    if out.is_empty() {
        return PathBuf::from(".");
    }
    out.iter().collect()
}

/// How `target` (absolute) is written in a project whose folder is `folder` (absolute).
pub(super) fn stored_path(folder: &Path, target: &Path) -> PathBuf {
    let target = normalize(&absolute(target));
    let folder = normalize(folder);
    let t: Vec<Component> = target.components().collect();
    let f: Vec<Component> = folder.components().collect();
    let common = t.iter().zip(&f).take_while(|(a, b)| a == b).count();
    // The common part must go beyond the root (and a Windows drive prefix).
    let rooted = t
        .iter()
        .take(common)
        .filter(|c| matches!(c, Component::Normal(_)))
        .count();
    let ups = f.len() - common;
    if rooted == 0 || ups > MAX_PARENT_STEPS || common == t.len() {
        return target;
    }
    let mut rel = PathBuf::new();
    for _ in 0..ups {
        rel.push("..");
    }
    for c in &t[common..] {
        rel.push(c.as_os_str());
    }
    rel
}

pub(super) fn to_slashes(s: &str) -> String {
    if std::path::MAIN_SEPARATOR == '/' {
        s.to_string()
    } else {
        s.replace(std::path::MAIN_SEPARATOR, "/")
    }
}
