//! Versions 1 and 2 of the project file: one edit (top-level `mask` and `params`), read as
//! a one-layer version 3 project.

use super::{decode_typed, project_error, LayerFile, ProjectFile, FIRST_LAYER_NAME};
use crate::edit::EditParams;
use crate::Result;
use serde::Deserialize;
use std::path::Path;

/// The shape of versions 1 and 2.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct OneEditFile {
    format: String,
    version: u32,
    image: String,
    depth_source: Option<String>,
    mask: String,
    params: EditParams,
}

/// Reads a version 1 or 2 file (`value` is `text` parsed) as one visible layer. Version 1
/// predates the focused mode: its edits are the paper's, so a missing `params.mode` is read
/// as `"paper"`.
pub(super) fn from_version_1_or_2(
    value: &serde_json::Value,
    version: u64,
    text: &str,
    path: &Path,
) -> Result<ProjectFile> {
    let upgraded;
    let text = if version == 1 {
        let mut v = value.clone();
        if let Some(params) = v.get_mut("params").and_then(|p| p.as_object_mut()) {
            params
                .entry("mode")
                .or_insert(serde_json::Value::String("paper".into()));
        }
        upgraded = serde_json::to_string_pretty(&v)
            .map_err(|e| project_error(path, format!("cannot re-read version 1: {e}")))?;
        upgraded.as_str()
    } else {
        text
    };
    let f: OneEditFile = decode_typed(text, path)?;
    Ok(ProjectFile {
        format: f.format,
        version: f.version,
        image: f.image,
        depth_source: f.depth_source,
        layers: vec![LayerFile {
            name: FIRST_LAYER_NAME.into(),
            visible: true,
            mask: f.mask,
            params: f.params,
        }],
    })
}
