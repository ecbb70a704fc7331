//! Persistent settings (recent files) and the crash-recovery copy of the open project.
//!
//! Both live under one state folder: `$CAUSTICS_STATE_DIR` when set (tests and portable
//! installs), else where the platform keeps an application's state, through the
//! `directories` crate: `$XDG_STATE_HOME/caustics` or `~/.local/state/caustics` on Linux;
//! where a platform has no state folder, its local data folder
//! (`~/Library/Application Support/caustics` on macOS, `%LOCALAPPDATA%\caustics\data` on
//! Windows); the temporary folder when no home folder is known. Recovery copies are
//! //! named by process id, so two editors never overwrite each other's, and a copy whose
//! process is gone is what a crash left behind.

use caustics::edit::EditParams;
use caustics::project::{default_mask_path, Project, PROJECT_EXTENSION};
use caustics::raster::Plane;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::SystemTime;

pub const MAX_RECENT: usize = 10;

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

/// Writes this process's recovery copy (mask PNG, project, info). Run off the UI thread.
pub fn write_recovery(
    state: &Path,
    image_path: &Path,
    depth_source: Option<&Path>,
    mask: &Arc<Plane>,
    params: &EditParams,
    project_path: Option<&Path>,
) -> caustics::Result<PathBuf> {
    let dir = recovery_dir(state);
    std::fs::create_dir_all(&dir).map_err(|e| caustics::Error::io(&dir, e))?;
    let stem = stem_for(std::process::id());
    let proj_path = dir.join(format!("{stem}.{PROJECT_EXTENSION}"));
    let mask_path = default_mask_path(&proj_path);
    caustics::io::save_mask_png(&mask_path, mask)?;
    let project = Project {
        image: image_path.to_path_buf(),
        depth_source: depth_source.map(Path::to_path_buf),
        mask: mask_path,
        params: params.clone(),
    };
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
    for file in [
        default_mask_path(&project),
        project.with_extension("json"),
        project,
    ] {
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
    fn a_recovery_copy_is_written_whole_and_cleared_whole() {
        let d = tempfile::tempdir().unwrap();
        let mask = Arc::new(Plane::filled(4, 3, 1.0));
        let proj = write_recovery(
            d.path(),
            Path::new("/x/photo.png"),
            None,
            &mask,
            &EditParams::default(),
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
                format!("{stem}.mask.png")
            ]
        );
        assert_eq!(
            Project::load(&proj).unwrap().mask,
            dir.join(format!("{stem}.mask.png"))
        );
        clear_recovery(d.path(), std::process::id());
        assert!(listing(&dir).is_empty());
    }
}
