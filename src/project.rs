//! The `.caustics` project file: which photo, mask and depth source an edit uses, and every
//! parameter of the edit ([`EditParams`]), as versioned JSON.
//!
//! # Format (version 3)
//!
//! ```json
//! {
//!   "format": "caustics-project",
//!   "version": 3,
//!   "image": "photo.jpg",
//!   "depth_source": null,
//!   "mask": "photo.mask.png",
//!   "params": { ... }
//! }
//! ```
//!
//! - `format` must be `"caustics-project"`; `version` an integer from 1 to
//!   [`PROJECT_VERSION`]. Both are checked before anything else: a file from a newer program
//!   is refused with [`Error::ProjectVersion`] instead of a confusing field error.
//! - `image`, `mask`: paths of the photo and of its mask; `depth_source`: `null` (depth from the
//!   photo's own luminance) or the path of another image to take the depth from.
//! - `params`: [`EditParams`] as serde writes it. Unknown fields are refused everywhere (a typo
//!   must not be silently ignored); fields missing inside `params` take their defaults where
//!   `EditParams` declares `#[serde(default)]`; the values are then checked by
//!   [`EditParams::validate`].
//! - Version 2 added `params.mode` and `params.lens` (the focused look, [`crate::lens`]).
//!   A version 1 file has neither and renders as it always did: its missing `mode` is read
//!   as `"paper"`, not as the new default.
//! - Version 3 added `params.glass` (make the object glass, [`crate::glass`]); a file
//!   without it keeps the photo as it is (`enabled: false`).
//!
//! ## Paths
//!
//! In memory, [`Project`] holds absolute paths. In the file, a path is written **relative to the
//! project file's folder** when it is inside that folder (`photo.jpg`, `masks/photo.png`) or
//! reachable from it by at most [`MAX_PARENT_STEPS`] `..` steps below a common ancestor that is
//! not the filesystem root (`../raw/photo.jpg`), so a folder of photos and projects can be
//! moved or shared as a whole; otherwise it is written absolute. Separators are always `/`.
//! Relative paths are resolved against the project's folder when loading, and `.`/`..` are
//! resolved lexically (without following symbolic links), so save → load → save gives a
//! byte-identical file. Loading does not require the files to exist: see
//! [`Project::missing_files`].
//!
//! The file is pretty-printed JSON (two-space indent, fields in the order above, trailing
//! newline), written atomically ([`crate::io::write_atomic`]).

use std::path::{Component, Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::edit::EditParams;
use crate::error::{Error, Result};

/// The project format version this program writes and the newest it reads.
pub const PROJECT_VERSION: u32 = 3;

/// The value of the file's `format` field.
pub const PROJECT_FORMAT: &str = "caustics-project";

/// The usual extension of project files, without the dot.
pub const PROJECT_EXTENSION: &str = "caustics";

/// The most `..` steps a path may take and still be stored relative (see the module docs).
pub const MAX_PARENT_STEPS: usize = 2;

/// An edit: its input files (absolute paths) and parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Project {
    /// The photo the caustic is added to.
    pub image: PathBuf,
    /// Another image whose luminance gives the depth (e.g. a rendered depth map), if any.
    pub depth_source: Option<PathBuf>,
    /// The object's mask (white = object).
    pub mask: PathBuf,
    pub params: EditParams,
}

/// The file's shape; field order here is the order in the file.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ProjectFile {
    format: String,
    version: u32,
    image: String,
    depth_source: Option<String>,
    mask: String,
    params: EditParams,
}

fn project_error(path: &Path, reason: impl Into<String>) -> Error {
    Error::Project {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

impl Project {
    /// A project for `image` with the default mask path ([`default_mask_path`]), no depth
    /// source and default parameters.
    pub fn new(image: impl Into<PathBuf>) -> Project {
        let image = normalize(&absolute(&image.into()));
        Project {
            mask: default_mask_path(&image),
            image,
            depth_source: None,
            params: EditParams::default(),
        }
    }

    /// Writes the project to `path` (see the module docs), atomically. The parameters are
    /// validated first, so a file that could not be loaded again is never written.
    pub fn save(&self, path: &Path) -> Result<()> {
        let text = self.to_json(path)?;
        crate::io::write_atomic(path, |w| {
            use std::io::Write;
            w.write_all(text.as_bytes()).map_err(|e| Error::io(path, e))
        })
    }

    /// The file's text as [`Project::save`] writes it at `path` (paths relative to its folder).
    pub fn to_json(&self, path: &Path) -> Result<String> {
        self.params.validate()?;
        let folder = project_folder(path);
        let store = |what: &str, p: &Path| -> Result<String> {
            let s = stored_path(&folder, p);
            match s.to_str() {
                Some(s) if !s.is_empty() => Ok(to_slashes(s)),
                Some(_) => Err(project_error(path, format!("{what}: empty path"))),
                None => Err(project_error(
                    path,
                    format!(
                        "{what}: the path {} is not valid UTF-8 and cannot be stored",
                        p.display()
                    ),
                )),
            }
        };
        let file = ProjectFile {
            format: PROJECT_FORMAT.to_string(),
            version: PROJECT_VERSION,
            image: store("image", &self.image)?,
            depth_source: self
                .depth_source
                .as_deref()
                .map(|p| store("depth_source", p))
                .transpose()?,
            mask: store("mask", &self.mask)?,
            params: self.params.clone(),
        };
        let mut text = serde_json::to_string_pretty(&file)
            .map_err(|e| project_error(path, format!("cannot serialise: {e}")))?;
        text.push('\n');
        Ok(text)
    }

    /// Reads a project file (see the module docs for what is checked, in which order).
    /// Relative paths are resolved against the file's folder; the files need not exist.
    pub fn load(path: &Path) -> Result<Project> {
        if path.is_dir() {
            return Err(Error::io(
                path,
                std::io::Error::new(
                    std::io::ErrorKind::IsADirectory,
                    "is a directory, not a project file",
                ),
            ));
        }
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        let text = String::from_utf8(bytes).map_err(|_| {
            project_error(path, "not a caustics project: the file is not UTF-8 text")
        })?;
        Self::from_json(&text, path)
    }

    /// Parses the text of a project file that lives at `path` (used to resolve relative paths
    /// and to name the file in errors).
    pub fn from_json(text: &str, path: &Path) -> Result<Project> {
        // 1. JSON at all?
        let value: serde_json::Value = serde_json::from_str(text).map_err(|e| {
            project_error(
                path,
                format!(
                    "not a caustics project: invalid JSON at line {}, column {}: {}",
                    e.line(),
                    e.column(),
                    strip_position(&e)
                ),
            )
        })?;
        // 2. Format and version, before the fields of any particular version.
        let obj = value.as_object().ok_or_else(|| {
            project_error(
                path,
                "not a caustics project: the top level is not a JSON object",
            )
        })?;
        match obj.get("format") {
            Some(serde_json::Value::String(f)) if f == PROJECT_FORMAT => {}
            Some(other) => {
                let reason = format!(
                    "not a caustics project: \"format\" is {other}, expected \"{PROJECT_FORMAT}\""
                );
                return Err(project_error(path, reason));
            }
            None => {
                return Err(project_error(
                    path,
                    format!("not a caustics project: no \"format\": \"{PROJECT_FORMAT}\" field"),
                ))
            }
        }
        match obj.get("version") {
            None => {
                return Err(project_error(
                    path,
                    "no \"version\" field: the project's format version is unknown",
                ))
            }
            Some(v) => match v.as_u64() {
                Some(0) => {
                    return Err(project_error(
                        path,
                        "\"version\" is 0, which no caustics program writes",
                    ))
                }
                Some(n) if n > PROJECT_VERSION as u64 => {
                    return Err(Error::ProjectVersion {
                        path: path.to_path_buf(),
                        found: u32::try_from(n).unwrap_or(u32::MAX),
                        supported: PROJECT_VERSION,
                    })
                }
                Some(_) => {}
                None => {
                    return Err(project_error(
                        path,
                        format!("\"version\" is {v}, expected a positive integer"),
                    ))
                }
            },
        }
        // 3. Typed decoding, from the text so errors carry a line and column. Version 1
        //    predates the focused mode: its edits are the paper's.
        let version_1 = obj.get("version").and_then(|v| v.as_u64()) == Some(1);
        let upgraded;
        let text = if version_1 {
            let mut v = value.clone();
            if let Some(params) = v.get_mut("params").and_then(|p| p.as_object_mut()) {
                params
                    .entry("mode")
                    .or_insert(serde_json::Value::String("paper".into()));
            }
            upgraded = serde_json::to_string_pretty(&v).expect("a JSON value serialises");
            upgraded.as_str()
        } else {
            text
        };
        let mut de = serde_json::Deserializer::from_str(text);
        let file: ProjectFile = serde_path_to_error::deserialize(&mut de).map_err(|e| {
            let field = e.path().to_string();
            let inner = e.into_inner();
            if field == "." {
                project_error(path, inner.to_string())
            } else {
                project_error(path, format!("{field}: {inner}"))
            }
        })?;
        // 4. Ranges.
        file.params
            .validate()
            .map_err(|e| project_error(path, format!("params: {e}")))?;
        // 5. Paths.
        let folder = project_folder(path);
        let resolve = |what: &str, s: &str| -> Result<PathBuf> {
            if s.is_empty() {
                return Err(project_error(path, format!("{what}: empty path")));
            }
            Ok(normalize(&folder.join(Path::new(s))))
        };
        Ok(Project {
            image: resolve("image", &file.image)?,
            depth_source: file
                .depth_source
                .as_deref()
                .map(|s| resolve("depth_source", s))
                .transpose()?,
            mask: resolve("mask", &file.mask)?,
            params: file.params,
        })
    }

    /// The input files that do not exist (image, depth source, mask, in that order), so the
    /// editor can offer to locate them.
    pub fn missing_files(&self) -> Vec<PathBuf> {
        std::iter::once(&self.image)
            .chain(self.depth_source.as_ref())
            .chain(std::iter::once(&self.mask))
            .filter(|p| !p.is_file())
            .cloned()
            .collect()
    }
}

/// The one naming rule for masks: next to the image, or next to the project file the mask is
/// saved with, `photo.jpg` → `photo.mask.png`, `edit.caustics` → `edit.mask.png`.
pub fn default_mask_path(image: &Path) -> PathBuf {
    let stem = image
        .file_stem()
        .map(|s| s.to_os_string())
        .unwrap_or_default();
    let mut name = stem;
    name.push(".mask.png");
    image.with_file_name(name)
}

/// serde_json's message without its " at line L column C" tail (we print our own).
fn strip_position(e: &serde_json::Error) -> String {
    let s = e.to_string();
    match s.rfind(" at line ") {
        Some(i) => s[..i].to_string(),
        None => s,
    }
}

fn absolute(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}

/// The absolute, normalised folder of the project file.
fn project_folder(project: &Path) -> PathBuf {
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
fn stored_path(folder: &Path, target: &Path) -> PathBuf {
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

fn to_slashes(s: &str) -> String {
    if std::path::MAIN_SEPARATOR == '/' {
        s.to_string()
    } else {
        s.replace(std::path::MAIN_SEPARATOR, "/")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::{json, Value};

    fn sample(dir: &Path) -> Project {
        let mut p = Project::new(dir.join("photo.jpg"));
        p.params.maps[0].alpha = 0.75;
        p.params.maps[1].enabled = true;
        p.params.maps[1].d = 12;
        p.params.theta = Some(33.5);
        p.params.projection.quad =
            Some([[10.5, 20.0], [200.0, 22.25], [210.0, 180.0], [5.0, 170.125]]);
        p.params.composite.tint = [1.0, 0.9, 0.7];
        p
    }

    fn write(path: &Path, text: &str) {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
    }

    /// A valid project file at `dir/p.caustics`, changed by `edit`.
    fn variant(dir: &Path, edit: impl FnOnce(&mut Value)) -> PathBuf {
        let path = dir.join("p.caustics");
        let mut v: Value = serde_json::from_str(&sample(dir).to_json(&path).unwrap()).unwrap();
        edit(&mut v);
        write(&path, &serde_json::to_string_pretty(&v).unwrap());
        path
    }

    fn project_reason(r: Result<Project>) -> String {
        match r {
            Err(Error::Project { reason, .. }) => reason,
            other => panic!("expected Error::Project, got {other:?}"),
        }
    }

    #[test]
    fn save_load_save_is_byte_identical() {
        let d = tempfile::tempdir().unwrap();
        let path = d.path().join("edit.caustics");
        let mut p = sample(d.path());
        p.depth_source = Some(d.path().join("renders/depth.exr"));
        p.save(&path).unwrap();
        let first = std::fs::read_to_string(&path).unwrap();
        let back = Project::load(&path).unwrap();
        assert_eq!(back, p);
        back.save(&path).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), first);
        // Saved elsewhere in the same folder: the same bytes again.
        let other = d.path().join("copy.caustics");
        Project::load(&path).unwrap().save(&other).unwrap();
        assert_eq!(std::fs::read_to_string(&other).unwrap(), first);

        // The documented shape: field order, relative '/' paths, trailing newline.
        assert!(first.ends_with("}\n") && !first.ends_with("\n\n"));
        assert!(
            first.starts_with("{\n  \"format\": \"caustics-project\",\n  \"version\": 3,\n"),
            "{first}"
        );
        let pos = |k: &str| {
            first
                .find(&format!("\n  \"{k}\""))
                .unwrap_or_else(|| panic!("{k} missing"))
        };
        assert!(pos("format") < pos("version"));
        assert!(pos("version") < pos("image"));
        assert!(pos("image") < pos("depth_source"));
        assert!(pos("depth_source") < pos("mask"));
        assert!(pos("mask") < pos("params"));
        let v: Value = serde_json::from_str(&first).unwrap();
        assert_eq!(v["image"], json!("photo.jpg"));
        assert_eq!(v["mask"], json!("photo.mask.png"));
        assert_eq!(v["depth_source"], json!("renders/depth.exr"));
        assert_eq!(v["params"]["maps"][1]["d"], json!(12));
        // No stray temporary file.
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 2);
    }

    #[test]
    fn depth_source_null_is_written_and_read() {
        let d = tempfile::tempdir().unwrap();
        let path = d.path().join("x.caustics");
        sample(d.path()).save(&path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains("\"depth_source\": null"), "{text}");
        assert_eq!(Project::load(&path).unwrap().depth_source, None);
    }

    #[test]
    fn not_json_is_a_project_error_with_position() {
        let d = tempfile::tempdir().unwrap();
        let path = d.path().join("bad.caustics");
        write(&path, "{\n  \"format\": \"caustics-project\",\n  oops\n}\n");
        let r = project_reason(Project::load(&path));
        assert!(r.contains("invalid JSON") && r.contains("line 3"), "{r}");
        write(&path, "\u{89}PNG binary");
        let r = project_reason(Project::load(&path));
        assert!(r.contains("not a caustics project"), "{r}");
        std::fs::write(&path, [0xFFu8, 0xFE, 0x00]).unwrap();
        let r = project_reason(Project::load(&path));
        assert!(r.contains("UTF-8"), "{r}");
        write(&path, "[1, 2]");
        assert!(project_reason(Project::load(&path)).contains("not a JSON object"));
        // The error names the file.
        let e = Project::load(&path).unwrap_err().to_string();
        assert!(e.contains("bad.caustics"), "{e}");
    }

    #[test]
    fn missing_paths_and_directories_are_io_errors() {
        let d = tempfile::tempdir().unwrap();
        assert!(matches!(
            Project::load(&d.path().join("none.caustics")),
            Err(Error::Io { .. })
        ));
        assert!(matches!(Project::load(d.path()), Err(Error::Io { .. })));
    }

    #[test]
    fn a_version_1_file_renders_in_the_paper_mode_and_version_2_keeps_its_mode() {
        use crate::lens::Mode;
        let d = tempfile::tempdir().unwrap();
        let p = variant(d.path(), |v| {
            v["version"] = json!(1);
            let params = v["params"].as_object_mut().unwrap();
            params.remove("mode");
            params.remove("lens");
        });
        assert_eq!(Project::load(&p).unwrap().params.mode, Mode::Paper);
        // Version 1 with a mode written by hand keeps it.
        let p = variant(d.path(), |v| {
            v["version"] = json!(1);
            v["params"]["mode"] = json!("focused");
        });
        assert_eq!(Project::load(&p).unwrap().params.mode, Mode::Focused);
        // Version 2 without a mode takes the new default.
        let p = variant(d.path(), |v| {
            v["params"].as_object_mut().unwrap().remove("mode");
        });
        assert_eq!(Project::load(&p).unwrap().params.mode, Mode::Focused);
    }

    #[test]
    fn format_and_version_are_checked_first() {
        let d = tempfile::tempdir().unwrap();
        // A future version is refused as such, even though its fields are unknown to us.
        let p = variant(d.path(), |v| {
            v["version"] = json!(99);
            v["new_thing"] = json!({"x": 1});
            v["params"] = json!("whatever");
        });
        match Project::load(&p) {
            Err(Error::ProjectVersion {
                found: 99,
                supported: PROJECT_VERSION,
                path,
            }) => assert_eq!(path, p),
            other => panic!("{other:?}"),
        }
        let p = variant(d.path(), |v| {
            v.as_object_mut().unwrap().remove("version");
        });
        assert!(project_reason(Project::load(&p)).contains("no \"version\""));
        let p = variant(d.path(), |v| v["version"] = json!(0));
        assert!(project_reason(Project::load(&p)).contains("0"));
        let p = variant(d.path(), |v| v["version"] = json!("1"));
        assert!(project_reason(Project::load(&p)).contains("positive integer"));
        let p = variant(d.path(), |v| v["format"] = json!("something-else"));
        assert!(project_reason(Project::load(&p)).contains("something-else"));
        let p = variant(d.path(), |v| {
            v.as_object_mut().unwrap().remove("format");
        });
        assert!(project_reason(Project::load(&p)).contains("no \"format\""));
    }

    #[test]
    fn wrong_types_name_the_field_and_position() {
        let d = tempfile::tempdir().unwrap();
        let p = variant(d.path(), |v| v["params"]["maps"][0]["d"] = json!("4"));
        let r = project_reason(Project::load(&p));
        assert!(
            r.starts_with("params.maps[0].d: invalid type: string \"4\""),
            "{r}"
        );
        assert!(r.contains("line ") && r.contains("column "), "{r}");
        let p = variant(d.path(), |v| v["image"] = json!(7));
        let r = project_reason(Project::load(&p));
        assert!(r.starts_with("image: invalid type"), "{r}");
    }

    #[test]
    fn missing_fields_are_refused() {
        let d = tempfile::tempdir().unwrap();
        let p = variant(d.path(), |v| {
            v.as_object_mut().unwrap().remove("mask");
        });
        let r = project_reason(Project::load(&p));
        assert!(r.contains("missing field `mask`"), "{r}");
        let p = variant(d.path(), |v| {
            v["params"]["maps"][1]
                .as_object_mut()
                .unwrap()
                .remove("alpha");
        });
        let r = project_reason(Project::load(&p));
        assert!(
            r.contains("params.maps[1]") && r.contains("missing field `alpha`"),
            "{r}"
        );
    }

    #[test]
    fn unknown_fields_are_refused() {
        let d = tempfile::tempdir().unwrap();
        let p = variant(d.path(), |v| v["colour"] = json!("red"));
        let r = project_reason(Project::load(&p));
        assert!(r.contains("unknown field `colour`"), "{r}");
        let p = variant(d.path(), |v| {
            v["params"]["maps"][0]["strength"] = json!(1.0)
        });
        let r = project_reason(Project::load(&p));
        assert!(
            r.contains("params.maps[0]") && r.contains("unknown field `strength`"),
            "{r}"
        );
        let p = variant(d.path(), |v| v["params"]["projektion"] = json!({}));
        let r = project_reason(Project::load(&p));
        assert!(r.contains("unknown field `projektion`"), "{r}");
    }

    #[test]
    fn out_of_range_parameters_are_refused_naming_the_file() {
        let d = tempfile::tempdir().unwrap();
        for bad in [0, 21] {
            let p = variant(d.path(), |v| v["params"]["maps"][0]["d"] = json!(bad));
            match Project::load(&p) {
                Err(e @ Error::Project { .. }) => {
                    let s = e.to_string();
                    assert!(
                        s.contains("p.caustics")
                            && s.contains("maps[0].d")
                            && s.contains(&bad.to_string()),
                        "{s}"
                    );
                }
                other => panic!("{other:?}"),
            }
        }
        // Saving refuses parameters that could not be loaded back.
        let mut proj = sample(d.path());
        proj.params.maps[1].d = 0;
        let out = d.path().join("never.caustics");
        assert!(matches!(proj.save(&out), Err(Error::Parameter { .. })));
        assert!(!out.exists());
    }

    #[test]
    fn relative_paths_resolve_against_the_project_folder() {
        let d = tempfile::tempdir().unwrap();
        let root = normalize(&absolute(d.path()));
        let path = root.join("projects/scene.caustics");
        let p = variant(&root, |v| {
            v["image"] = json!("../photos/./beach.jpg");
            v["mask"] = json!("masks/beach.png");
            v["depth_source"] = json!("../../depth.exr");
        });
        let text = std::fs::read_to_string(&p).unwrap();
        write(&path, &text);
        let proj = Project::load(&path).unwrap();
        assert_eq!(proj.image, root.join("photos/beach.jpg"));
        assert_eq!(proj.mask, root.join("projects/masks/beach.png"));
        assert_eq!(
            proj.depth_source,
            Some(root.parent().unwrap().join("depth.exr"))
        );
        // Re-saved: up to two `..` stay relative, normalised.
        let again: Value = serde_json::from_str(&proj.to_json(&path).unwrap()).unwrap();
        assert_eq!(again["image"], json!("../photos/beach.jpg"));
        assert_eq!(again["mask"], json!("masks/beach.png"));
        assert_eq!(again["depth_source"], json!("../../depth.exr"));
        // A relative project path works too (resolved from the current directory).
        let rel = Path::new("some/where/x.caustics");
        let j: Value = serde_json::from_str(
            &sample(&absolute(Path::new("some/where")))
                .to_json(rel)
                .unwrap(),
        )
        .unwrap();
        assert_eq!(j["image"], json!("photo.jpg"));
    }

    #[test]
    fn absolute_paths_are_kept() {
        let d = tempfile::tempdir().unwrap();
        let path = d.path().join("a/b/c/deep.caustics");
        let mut proj = sample(d.path());
        proj.image = PathBuf::from("/nonexistent-caustics-root/photo.jpg");
        // Three levels up from the project: stored absolute.
        proj.mask = normalize(&absolute(&d.path().join("mask.png")));
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        proj.save(&path).unwrap();
        let v: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        assert_eq!(v["image"], json!("/nonexistent-caustics-root/photo.jpg"));
        assert_eq!(v["mask"], json!(proj.mask.to_str().unwrap()));
        let back = Project::load(&path).unwrap();
        assert_eq!(back.image, proj.image);
        assert_eq!(back.mask, proj.mask);
    }

    #[test]
    fn missing_files_are_listed() {
        let d = tempfile::tempdir().unwrap();
        let mut proj = sample(d.path());
        proj.depth_source = Some(d.path().join("depth.exr"));
        assert_eq!(
            proj.missing_files(),
            vec![
                d.path().join("photo.jpg"),
                d.path().join("depth.exr"),
                d.path().join("photo.mask.png")
            ]
            .into_iter()
            .map(|p| normalize(&absolute(&p)))
            .collect::<Vec<_>>()
        );
        std::fs::write(d.path().join("photo.jpg"), b"x").unwrap();
        std::fs::write(d.path().join("depth.exr"), b"x").unwrap();
        assert_eq!(
            proj.missing_files(),
            vec![normalize(&absolute(&d.path().join("photo.mask.png")))]
        );
        std::fs::write(d.path().join("photo.mask.png"), b"x").unwrap();
        assert!(proj.missing_files().is_empty());
        // A folder where a file should be is "missing" too.
        std::fs::remove_file(d.path().join("photo.jpg")).unwrap();
        std::fs::create_dir(d.path().join("photo.jpg")).unwrap();
        assert_eq!(proj.missing_files().len(), 1);
        // Loading does not need the files.
        let path = d.path().join("q.caustics");
        proj.image = d.path().join("gone.jpg");
        proj.save(&path).unwrap();
        assert_eq!(
            Project::load(&path).unwrap().missing_files()[0],
            normalize(&absolute(&d.path().join("gone.jpg")))
        );
    }

    #[test]
    fn path_helpers() {
        assert_eq!(
            normalize(Path::new("/a/b/../c/./d")),
            PathBuf::from("/a/c/d")
        );
        assert_eq!(normalize(Path::new("/../a")), PathBuf::from("/a"));
        assert_eq!(
            normalize(Path::new("../a/../../b")),
            PathBuf::from("../../b")
        );
        assert_eq!(normalize(Path::new("./")), PathBuf::from("."));
        assert_eq!(
            default_mask_path(Path::new("/x/photo.jpg")),
            PathBuf::from("/x/photo.mask.png")
        );
        assert_eq!(
            default_mask_path(Path::new("/x/a.b.tif")),
            PathBuf::from("/x/a.b.mask.png")
        );
        assert_eq!(
            default_mask_path(&Path::new("/x/edit").with_extension(PROJECT_EXTENSION)),
            PathBuf::from("/x/edit.mask.png")
        );
        let f = Path::new("/home/u/shoot/edits");
        assert_eq!(
            stored_path(f, Path::new("/home/u/shoot/edits/p.jpg")),
            PathBuf::from("p.jpg")
        );
        assert_eq!(
            stored_path(f, Path::new("/home/u/shoot/p.jpg")),
            PathBuf::from("../p.jpg")
        );
        assert_eq!(
            stored_path(f, Path::new("/home/u/other/p.jpg")),
            PathBuf::from("../../other/p.jpg")
        );
        assert_eq!(
            stored_path(f, Path::new("/home/v/p.jpg")),
            PathBuf::from("/home/v/p.jpg")
        );
        assert_eq!(
            stored_path(f, Path::new("/srv/p.jpg")),
            PathBuf::from("/srv/p.jpg")
        );
    }

    #[test]
    fn default_params_round_trip() {
        let d = tempfile::tempdir().unwrap();
        let path = d.path().join("default.caustics");
        let proj = Project::new(d.path().join("img.png"));
        assert_eq!(proj.params, EditParams::default());
        proj.save(&path).unwrap();
        assert_eq!(Project::load(&path).unwrap(), proj);
    }
}
