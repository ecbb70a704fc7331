//! Atomic file writes: the new content goes to a temporary file beside the destination,
//! which is made durable and then renamed over it, so a reader (or a crash) sees the old
//! file or the new one, never a part of either.
//!
//! The order is what makes it durable: the temporary file's data is flushed and fsynced
//! *before* the rename (otherwise a crash just after the rename could leave the name on an
//! empty or partial file), and the folder is fsynced *after* it, which is what records the
//! rename itself (on Unix; elsewhere a folder cannot be opened for syncing, and the rename
//! is as durable as the platform makes it).

use std::fs::{self, File};
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::{Error, Result};

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Removes the temporary file unless disarmed (also on panic inside the writer).
struct TempGuard {
    path: Option<PathBuf>,
}

impl Drop for TempGuard {
    fn drop(&mut self) {
        if let Some(p) = self.path.take() {
            let _ = fs::remove_file(p);
        }
    }
}

/// Writes `path` atomically: `write` fills a temporary file `.{name}.tmp-{pid}-{n}` in the same
/// folder, which is flushed, fsynced and renamed over `path`. On any failure (including a panic
/// in `write`) the temporary file is removed and a previous file at `path` is left untouched.
/// The new file takes the permissions of the file it replaces. A symbolic link at `path` is
/// replaced by a regular file.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<()>,
) -> Result<()> {
    write_atomic_with_hook(path, write, |_| Ok(()))
}

/// [`write_atomic`] with `before_rename` called on the complete, fsynced temporary file just
/// before the rename: a test seam to inject failures at the last step.
#[doc(hidden)]
pub fn write_atomic_with_hook(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<()>,
    before_rename: impl FnOnce(&Path) -> Result<()>,
) -> Result<()> {
    let name = path.file_name().ok_or_else(|| {
        Error::io(
            path,
            std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file name"),
        )
    })?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let counter = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    let mut temp_name = std::ffi::OsString::from(".");
    temp_name.push(name);
    temp_name.push(format!(".tmp-{}-{}", std::process::id(), counter));
    let temp = dir.join(temp_name);

    let file = fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&temp)
        .map_err(|e| Error::io(path, e))?;
    let mut guard = TempGuard {
        path: Some(temp.clone()),
    };
    if let Ok(meta) = fs::metadata(path) {
        if meta.is_file() {
            let _ = fs::set_permissions(&temp, meta.permissions());
        }
    }
    let mut writer = BufWriter::with_capacity(1 << 20, file);
    write(&mut writer)?;
    let file = writer
        .into_inner()
        .map_err(|e| Error::io(path, e.into_error()))?;
    file.sync_all().map_err(|e| Error::io(path, e))?;
    drop(file);
    before_rename(&temp)?;
    fs::rename(&temp, path).map_err(|e| Error::io(path, e))?;
    guard.path = None;
    // Make the rename itself durable (best effort: not every platform can open a folder).
    #[cfg(unix)]
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}
