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
//!   "layers": [
//!     { "name": "Glass", "visible": true, "mask": "photo.mask.png", "params": { ... } },
//!     { "name": "Bottle", "visible": true, "mask": "photo.layer2.mask.png", "params": { ... } }
//!   ]
//! }
//! ```
//!
//! - `format` must be `"caustics-project"`; `version` an integer from 1 to
//!   [`PROJECT_VERSION`]. Both are checked before anything else: a file from a newer program
//!   is refused with [`Error::ProjectVersion`] instead of a confusing field error.
//! - `image`: the photo; `depth_source`: `null` (depth from the photo's own luminance) or the
//!   path of another image to take the depth from (one for the photo, shared by its layers).
//! - `layers`: 1 to [`MAX_LAYERS`] caustic layers, composited in order, each added to the
//!   photo (`Lc = L + Σ layers Σ maps α S′`). A layer has a `name` (at most
//!   [`MAX_LAYER_NAME`] characters), an on/off switch `visible`, the path of its object's
//!   `mask`, and `params`, its [`EditParams`] as serde writes them. Unknown fields are refused
//!   everywhere (a typo must not be silently ignored); fields missing inside `params` take
//!   their defaults where `EditParams` declares `#[serde(default)]`; the values are then
//!   checked by [`EditParams::validate`].
//! - Version 2 added `params.mode` and `params.lens` (the focused look, [`crate::lens`]).
//!   A version 1 file has neither and renders as it always did: its missing `mode` is read
//!   as `"paper"`, not as the new default.
//! - Version 3 added `layers` and, in each layer's `params`, `glass` (make the object glass,
//!   [`crate::glass`]); a file without `glass` keeps the photo as it is (`enabled: false`).
//!   `glass.body` (how the glass body stands: `"auto"`, `"standing"`, `"lying"`) came
//!   later within version 3; a file without it reads `"auto"`. So did `lens.light` (the
//!   light set by hand, [`crate::lens::LightSetting`]); without it, or `null`, the light is
//!   fitted to the shadow. And `lens.shape` (the focused light's body: `"auto"`,
//!   `"turned"`, `"block"`, [`crate::lens::BodyShape`]); a file without it reads `"auto"`.
//! - Versions 1 and 2 had one edit: top-level `mask` and `params` in place of `layers`. They
//!   load as one visible layer named [`FIRST_LAYER_NAME`] (errors name their fields as those
//!   files have them, `params.maps[0].d`) and save as version 3 (`upgrade`).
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

mod paths;
mod upgrade;

pub use paths::normalize;
use paths::{absolute, project_folder, stored_path, to_slashes};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::edit::EditParams;
use crate::error::{Error, Result};

/// The project format version this program writes and the newest it reads.
pub const PROJECT_VERSION: u32 = 3;

/// The most layers a project holds (each costs a mask and a pipeline's caches).
pub const MAX_LAYERS: usize = 64;

/// The longest layer name, in characters.
pub const MAX_LAYER_NAME: usize = 200;

/// The name a version 1 or 2 file's one edit is given, and a new project's first layer's.
pub const FIRST_LAYER_NAME: &str = "Layer 1";

/// The value of the file's `format` field.
pub const PROJECT_FORMAT: &str = "caustics-project";

/// The usual extension of project files, without the dot.
pub const PROJECT_EXTENSION: &str = "caustics";

/// The most `..` steps a path may take and still be stored relative (see the module docs).
pub const MAX_PARENT_STEPS: usize = 2;

/// An edit: the photo, its depth source (absolute paths) and its caustic layers.
#[derive(Clone, Debug, PartialEq)]
pub struct Project {
    /// The photo the caustics are added to.
    pub image: PathBuf,
    /// Another image whose luminance gives the depth (e.g. a rendered depth map), if any.
    pub depth_source: Option<PathBuf>,
    /// At least one, at most [`MAX_LAYERS`], in compositing order.
    pub layers: Vec<ProjectLayer>,
}

/// One caustic layer: an object's mask and everything its caustic is made from.
#[derive(Clone, Debug, PartialEq)]
pub struct ProjectLayer {
    pub name: String,
    /// A hidden layer adds no light (and is not computed).
    pub visible: bool,
    /// The object's mask (white = object).
    pub mask: PathBuf,
    pub params: EditParams,
}

impl ProjectLayer {
    /// A visible layer with default parameters.
    pub fn new(name: impl Into<String>, mask: PathBuf) -> ProjectLayer {
        ProjectLayer {
            name: name.into(),
            visible: true,
            mask,
            params: EditParams::default(),
        }
    }

    /// Checks the name's length and the parameters; errors name the layer.
    pub fn validate(&self) -> Result<()> {
        if self.name.chars().count() > MAX_LAYER_NAME {
            return Err(Error::param(
                "layers[].name",
                format!("{} characters", self.name.chars().count()),
                format!("a layer's name has at most {MAX_LAYER_NAME} characters"),
            ));
        }
        self.params.validate()
    }
}

/// The file's shape (version 3); field order here is the order in the file.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ProjectFile {
    format: String,
    version: u32,
    image: String,
    depth_source: Option<String>,
    layers: Vec<LayerFile>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct LayerFile {
    name: String,
    visible: bool,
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
            layers: vec![ProjectLayer::new(
                FIRST_LAYER_NAME,
                default_mask_path(&image),
            )],
            image,
            depth_source: None,
        }
    }

    /// A one-layer project (what versions 1 and 2 held).
    pub fn single(
        image: PathBuf,
        depth_source: Option<PathBuf>,
        mask: PathBuf,
        params: EditParams,
    ) -> Project {
        Project {
            image,
            depth_source,
            layers: vec![ProjectLayer {
                name: FIRST_LAYER_NAME.into(),
                visible: true,
                mask,
                params,
            }],
        }
    }

    /// Checks the number of layers and each layer (its name and parameters).
    pub fn validate(&self) -> Result<()> {
        if self.layers.is_empty() || self.layers.len() > MAX_LAYERS {
            return Err(Error::param(
                "layers",
                self.layers.len(),
                format!("a project has 1 to {MAX_LAYERS} layers"),
            ));
        }
        self.layers.iter().try_for_each(ProjectLayer::validate)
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
        self.validate()?;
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
            layers: self
                .layers
                .iter()
                .map(|l| {
                    Ok(LayerFile {
                        name: l.name.clone(),
                        visible: l.visible,
                        mask: store("mask", &l.mask)?,
                        params: l.params.clone(),
                    })
                })
                .collect::<Result<_>>()?,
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
        // 3. Typed decoding, from the text so errors carry a line and column; versions 1
        //    and 2 through their own shape, so errors name the fields those files have.
        let version = obj.get("version").and_then(|v| v.as_u64()).unwrap_or(0);
        let file = if version < 3 {
            upgrade::from_version_1_or_2(&value, version, text, path)?
        } else {
            decode_typed::<ProjectFile>(text, path)?
        };
        // 4. Counts and ranges.
        if file.layers.is_empty() || file.layers.len() > MAX_LAYERS {
            return Err(project_error(
                path,
                format!(
                    "layers: {} layers, a project has 1 to {MAX_LAYERS}",
                    file.layers.len()
                ),
            ));
        }
        let field = |i: usize| {
            if version < 3 {
                String::new()
            } else {
                format!("layers[{i}].")
            }
        };
        for (i, l) in file.layers.iter().enumerate() {
            if l.name.chars().count() > MAX_LAYER_NAME {
                return Err(project_error(
                    path,
                    format!("{}name: longer than {MAX_LAYER_NAME} characters", field(i)),
                ));
            }
            l.params
                .validate()
                .map_err(|e| project_error(path, format!("{}params: {e}", field(i))))?;
        }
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
            layers: file
                .layers
                .into_iter()
                .enumerate()
                .map(|(i, l)| {
                    Ok(ProjectLayer {
                        mask: resolve(&format!("{}mask", field(i)), &l.mask)?,
                        name: l.name,
                        visible: l.visible,
                        params: l.params,
                    })
                })
                .collect::<Result<_>>()?,
        })
    }

    /// The input files that do not exist (image, depth source, masks, in that order), so the
    /// editor can offer to locate them.
    pub fn missing_files(&self) -> Vec<PathBuf> {
        std::iter::once(&self.image)
            .chain(self.depth_source.as_ref())
            .chain(self.layers.iter().map(|l| &l.mask))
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

/// Where the `n`th layer's mask (counting from 0) is saved next to `base` (the image or the
/// project file): the first layer's is [`default_mask_path`]'s, `photo.mask.png`; the
/// others' `photo.layer2.mask.png`, `photo.layer3.mask.png`…
pub fn layer_mask_path(base: &Path, n: usize) -> PathBuf {
    if n == 0 {
        return default_mask_path(base);
    }
    let mut name = base
        .file_stem()
        .map(|s| s.to_os_string())
        .unwrap_or_default();
    name.push(format!(".layer{}.mask.png", n + 1));
    base.with_file_name(name)
}

/// Decodes `text` as `T`, naming the field, line and column of a problem.
fn decode_typed<T: serde::de::DeserializeOwned>(text: &str, path: &Path) -> Result<T> {
    let mut de = serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let field = e.path().to_string();
        let inner = e.into_inner();
        if field == "." {
            project_error(path, inner.to_string())
        } else {
            project_error(path, format!("{field}: {inner}"))
        }
    })
}

/// serde_json's message without its " at line L column C" tail (we print our own).
fn strip_position(e: &serde_json::Error) -> String {
    let s = e.to_string();
    match s.rfind(" at line ") {
        Some(i) => s[..i].to_string(),
        None => s,
    }
}

#[cfg(test)]
mod tests;
