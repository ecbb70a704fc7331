//! The demo scene shipped in `assets/demo`, for the editor's File ▸ Open demo and for
//! `caustics bench`: where it is, and its quad.

use caustics::projection::{validate_quad, Quad};
use caustics::{Error, Result};
use std::path::{Path, PathBuf};

/// `assets/demo` next to the executable (installed), above it (cargo's target folder), or
/// in the source tree; `None` when none of them holds the scene.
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

/// Reads a `quad.json` (`{"quad": [[x, y], ×4]}`, corners as in a project's
/// `projection.quad`). Errors name the file and what is wrong with it: unreadable, not that
/// shape (unknown fields included), or corners no perspective view of a rectangle gives.
pub fn load_quad_json(path: &Path) -> Result<Quad> {
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct QuadFile {
        quad: Quad,
    }
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let file: QuadFile = serde_json::from_str(&text).map_err(|e| Error::Project {
        path: path.into(),
        reason: e.to_string(),
    })?;
    validate_quad(&file.quad).map_err(|e| Error::Project {
        path: path.into(),
        reason: e.to_string(),
    })?;
    Ok(file.quad)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_demo_is_found_and_its_quad_reads() {
        let dir = demo_dir().expect("assets/demo in the source tree");
        assert!(dir.is_absolute() && dir.join("scene.png").exists());
        let q = load_quad_json(&dir.join("quad.json")).unwrap();
        assert_eq!(q[0], [805.5, 497.3]);
    }

    #[test]
    fn a_bad_quad_file_is_refused_naming_the_file_and_the_problem() {
        let d = tempfile::tempdir().unwrap();
        let msg = |text: Option<&str>| {
            let p = d.path().join("quad.json");
            match text {
                Some(t) => std::fs::write(&p, t).unwrap(),
                None => {
                    let _ = std::fs::remove_file(&p);
                }
            }
            let m = load_quad_json(&p).unwrap_err().to_string();
            assert!(m.contains("quad.json"), "{m:?} does not name the file");
            m
        };
        msg(None);
        assert!(msg(Some("{\"quad\": [[0, 0], [1, 0]]}")).contains("line 1"));
        assert!(msg(Some("{\"corners\": []}")).contains("corners"));
        let extra = "{\"quad\": [[0, 0], [10, 0], [10, 10], [0, 10]], \"x\": 1}";
        assert!(msg(Some(extra)).contains("unknown field"));
        let bow_tie = "{\"quad\": [[0, 0], [100, 0], [0, 100], [100, 100]]}";
        assert!(msg(Some(bow_tie)).contains("crosses itself"));
    }
}
