//! Persistent settings (recent files, the artist's presets) and the crash-recovery copy of
//! the open project.
//!
//! Both live under one state folder: `$CAUSTICS_STATE_DIR` when set (tests and portable
//! installs), else where the platform keeps an application's state, through the
//! `directories` crate: `$XDG_STATE_HOME/caustics` or `~/.local/state/caustics` on Linux;
//! where a platform has no state folder, its local data folder
//! (`~/Library/Application Support/caustics` on macOS, `%LOCALAPPDATA%\caustics\data` on
//! Windows); the temporary folder when no home folder is known. Recovery copies are
//! //! named by process id, so two editors never overwrite each other's, and a copy whose
//! process is gone is what a crash left behind.

use crate::document::{Document, LayerSlot};
use caustics::edit::EditParams;
use caustics::project::{layer_mask_path, MAX_LAYERS, PROJECT_EXTENSION};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::SystemTime;

pub const MAX_RECENT: usize = 10;

/// The most presets of the artist's own that are kept (the oldest go first).
pub const MAX_PRESETS: usize = 100;

/// A look the artist saved: a layer's parameters but its quad (the quad belongs to the
/// photo, the look to the object).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UserPreset {
    pub name: String,
    pub params: EditParams,
}

impl UserPreset {
    /// `params` under `name` (trimmed, cut to the longest layer name), without the quad.
    pub fn new(name: &str, params: &EditParams) -> UserPreset {
        let mut params = params.clone();
        params.projection.quad = None;
        UserPreset {
            name: name
                .trim()
                .chars()
                .take(caustics::project::MAX_LAYER_NAME)
                .collect(),
            params,
        }
    }

    /// The preset applied to a layer's `current` parameters: its look, the layer's quad.
    pub fn applied_to(&self, current: &EditParams) -> EditParams {
        let mut p = self.params.clone();
        p.projection.quad = current.projection.quad;
        p
    }
}

/// The state folder (see the module docs).
pub fn default_state_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("CAUSTICS_STATE_DIR") {
        return PathBuf::from(d);
    }
    platform_state_dir().unwrap_or_else(|| std::env::temp_dir().join("caustics-state"))
}

/// The platform's state folder for this application (see the module docs), if the home
/// folder is known.
pub fn platform_state_dir() -> Option<PathBuf> {
    let dirs = directories::ProjectDirs::from("", "", "caustics")?;
    Some(
        dirs.state_dir()
            .unwrap_or_else(|| dirs.data_local_dir())
            .to_path_buf(),
    )
}

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    /// Most recent first.
    pub recent: Vec<PathBuf>,
    /// The artist's presets, oldest first (a settings file without any loads as none).
    pub presets: Vec<UserPreset>,
}

impl Settings {
    fn path(dir: &Path) -> PathBuf {
        dir.join("settings.json")
    }

    /// Loads the settings; a missing or unreadable file gives the defaults.
    pub fn load(dir: &Path) -> Settings {
        std::fs::read_to_string(Self::path(dir))
            .ok()
            .and_then(|s| serde_json::from_str(&s).ok())
            .unwrap_or_default()
    }

    /// Writes the settings atomically (a crash leaves the previous file).
    pub fn save(&self, dir: &Path) -> caustics::Result<()> {
        std::fs::create_dir_all(dir).map_err(|e| caustics::Error::io(dir, e))?;
        write_json(&Self::path(dir), self)
    }

    /// Adds a preset, replacing one of the same name; presets with invalid parameters (a
    /// hand-edited file) are dropped on load by [`Settings::valid_presets`].
    pub fn add_preset(&mut self, preset: UserPreset) {
        self.presets.retain(|p| p.name != preset.name);
        self.presets.push(preset);
        if self.presets.len() > MAX_PRESETS {
            self.presets.remove(0);
        }
    }

    /// The presets whose parameters pass validation.
    pub fn valid_presets(&self) -> impl Iterator<Item = &UserPreset> {
        self.presets
            .iter()
            .filter(|p| !p.name.is_empty() && p.params.validate().is_ok())
    }

    pub fn add_recent(&mut self, p: &Path) {
        let p = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
        self.recent.retain(|q| q != &p);
        self.recent.insert(0, p);
        self.recent.truncate(MAX_RECENT);
    }
}

/// What a recovery copy remembers besides the project itself.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RecoveryInfo {
    /// The project file the work belonged to, if it had been saved.
    pub project_path: Option<PathBuf>,
    pub image_path: PathBuf,
    /// Seconds since the Unix epoch.
    pub saved_at: u64,
    pub pid: u32,
}

/// A recovery copy found on disk.
#[derive(Clone, Debug)]
pub struct FoundRecovery {
    pub project: PathBuf,
    pub info: RecoveryInfo,
}

pub fn recovery_dir(state: &Path) -> PathBuf {
    state.join("recovery")
}

fn stem_for(pid: u32) -> String {
    format!("recovery-{pid}")
}

/// Writes this process's recovery copy (the layers' masks, project, info). Run off the UI
/// thread.
pub fn write_recovery(
    state: &Path,
    image_path: &Path,
    depth_source: Option<&Path>,
    layers: &[LayerSlot],
    project_path: Option<&Path>,
) -> caustics::Result<PathBuf> {
    let dir = recovery_dir(state);
    std::fs::create_dir_all(&dir).map_err(|e| caustics::Error::io(&dir, e))?;
    let stem = stem_for(std::process::id());
    let proj_path = dir.join(format!("{stem}.{PROJECT_EXTENSION}"));
    let (project, masks) = Document::project_of(
        layers,
        image_path.to_path_buf(),
        depth_source.map(Path::to_path_buf),
        &proj_path,
    );
    project.validate()?;
    for (p, m) in &masks {
        caustics::io::save_mask_png(p, m)?;
    }
    project.save(&proj_path)?;
    let info = RecoveryInfo {
        project_path: project_path.map(Path::to_path_buf),
        image_path: image_path.to_path_buf(),
        saved_at: SystemTime::now()
            .duration_since(SystemTime::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs()),
        pid: std::process::id(),
    };
    write_json(&dir.join(format!("{stem}.json")), &info)?;
    Ok(proj_path)
}

/// Writes `value` as pretty-printed JSON at `path`, atomically.
fn write_json(path: &Path, value: &impl Serialize) -> caustics::Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(|e| {
        caustics::Error::io(
            path,
            std::io::Error::new(std::io::ErrorKind::InvalidData, e),
        )
    })?;
    caustics::io::write_atomic(path, |w| {
        use std::io::Write;
        w.write_all(text.as_bytes())
            .map_err(|e| caustics::Error::io(path, e))
    })
}

fn process_alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    if cfg!(target_os = "linux") {
        Path::new(&format!("/proc/{pid}")).exists()
    } else {
        false
    }
}

/// The newest recovery copy left by a process that is no longer running.
pub fn find_recovery(state: &Path) -> Option<FoundRecovery> {
    let dir = recovery_dir(state);
    let mut found: Vec<FoundRecovery> = std::fs::read_dir(&dir)
        .ok()?
        .filter_map(|e| e.ok())
        .filter(|e| e.path().extension().is_some_and(|x| x == "json"))
        .filter_map(|e| {
            let info: RecoveryInfo =
                serde_json::from_str(&std::fs::read_to_string(e.path()).ok()?).ok()?;
            let project = e.path().with_extension(PROJECT_EXTENSION);
            (project.exists() && !process_alive(info.pid))
                .then_some(FoundRecovery { project, info })
        })
        .collect();
    found.sort_by_key(|f| std::cmp::Reverse(f.info.saved_at));
    found.into_iter().next()
}

/// Removes the recovery copy of process `pid`.
pub fn clear_recovery(state: &Path, pid: u32) {
    let dir = recovery_dir(state);
    let stem = stem_for(pid);
    let project = dir.join(format!("{stem}.{PROJECT_EXTENSION}"));
    for n in 0..MAX_LAYERS {
        let _ = std::fs::remove_file(layer_mask_path(&project, n));
    }
    for file in [project.with_extension("json"), project] {
        let _ = std::fs::remove_file(file);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn listing(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn the_state_folder_is_the_platforms() {
        // The process's environment is shared by the tests running beside this one: read
        // it, never set it.
        let dir = platform_state_dir().expect("a home folder");
        assert!(dir.is_absolute(), "{dir:?}");
        if cfg!(target_os = "linux") {
            let want = match std::env::var_os("XDG_STATE_HOME").map(PathBuf::from) {
                Some(x) if x.is_absolute() => x.join("caustics"),
                _ => PathBuf::from(std::env::var_os("HOME").unwrap()).join(".local/state/caustics"),
            };
            assert_eq!(dir, want);
        }
        if std::env::var_os("CAUSTICS_STATE_DIR").is_none() {
            assert_eq!(default_state_dir(), dir);
        }
    }

    #[test]
    fn settings_round_trip_and_leave_no_temporary_file() {
        let d = tempfile::tempdir().unwrap();
        let mut s = Settings::default();
        s.add_recent(Path::new("/x/a.png"));
        s.add_recent(Path::new("/x/b.caustics"));
        s.save(d.path()).unwrap();
        s.add_recent(Path::new("/x/a.png"));
        s.save(d.path()).unwrap();
        assert_eq!(listing(d.path()), ["settings.json"]);
        assert_eq!(
            Settings::load(d.path()).recent,
            [PathBuf::from("/x/a.png"), PathBuf::from("/x/b.caustics")]
        );
    }

    #[test]
    fn presets_are_saved_and_reloaded_without_their_quad() {
        let d = tempfile::tempdir().unwrap();
        let mut p = EditParams::default();
        p.maps[0].d = 12;
        p.projection.quad = Some([[0.0, 0.0], [9.0, 0.0], [9.0, 9.0], [0.0, 9.0]]);
        let mut s = Settings::default();
        s.add_preset(UserPreset::new("  Tumbler  ", &p));
        p.maps[0].d = 3;
        s.add_preset(UserPreset::new("Tumbler", &p));
        s.save(d.path()).unwrap();
        let back = Settings::load(d.path());
        assert_eq!(back.presets.len(), 1);
        assert_eq!(back.presets[0].name, "Tumbler");
        assert_eq!(back.presets[0].params.maps[0].d, 3);
        assert_eq!(back.presets[0].params.projection.quad, None);
        // Applied, the layer keeps its own quad.
        let mut here = EditParams::default();
        here.projection.quad = Some([[1.0, 1.0], [5.0, 1.0], [5.0, 5.0], [1.0, 5.0]]);
        let applied = back.presets[0].applied_to(&here);
        assert_eq!(applied.projection.quad, here.projection.quad);
        assert_eq!(applied.maps[0].d, 3);
        // A settings file from before presets loads with none.
        std::fs::write(d.path().join("settings.json"), r#"{"recent": []}"#).unwrap();
        assert!(Settings::load(d.path()).presets.is_empty());
        // A hand-broken preset is not offered.
        let mut bad = back.clone();
        bad.presets[0].params.maps[0].d = 99;
        assert_eq!(bad.valid_presets().count(), 0);
    }

    #[test]
    fn a_recovery_copy_is_written_whole_and_cleared_whole() {
        let d = tempfile::tempdir().unwrap();
        let mut doc = Document::new(caustics::Image::new(4, 3), None);
        doc.set_mask(caustics::raster::Plane::filled(4, 3, 1.0));
        doc.apply(crate::document::Edit::AddLayer);
        let proj = write_recovery(
            d.path(),
            Path::new("/x/photo.png"),
            None,
            &doc.layers(),
            None,
        )
        .unwrap();
        let stem = stem_for(std::process::id());
        let dir = recovery_dir(d.path());
        assert_eq!(
            listing(&dir),
            [
                format!("{stem}.caustics"),
                format!("{stem}.json"),
                format!("{stem}.layer2.mask.png"),
                format!("{stem}.mask.png")
            ]
        );
        let back = caustics::project::Project::load(&proj).unwrap();
        assert_eq!(back.layers[0].mask, dir.join(format!("{stem}.mask.png")));
        assert_eq!(back.layers.len(), 2);
        clear_recovery(d.path(), std::process::id());
        assert!(listing(&dir).is_empty());
    }
}
