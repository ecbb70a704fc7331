//! `caustics install-desktop`: the editor as a desktop application for the current user on
//! Linux (freedesktop.org / XDG): a desktop entry, an icon and the `.caustics` MIME type,
//! written under the user's data folder (`$XDG_DATA_HOME`, else `~/.local/share`, through
//! the `directories` crate), each file atomically. The desktop and MIME caches are
//! refreshed with `update-desktop-database` and `update-mime-database` where those are
//! installed; without them the files still work once the desktop rescans.

use caustics::{io, Error, Result};
use clap::Args;
use std::path::{Path, PathBuf};

/// The application's icon, 256×256 (drawn by `assets/icon/make_icon.py`).
pub const ICON_PNG: &[u8] = include_bytes!("../../../assets/icon/caustics.png");

/// The MIME type of a project file.
pub const PROJECT_MIME: &str = "application/x-caustics-project";

/// The desktop entry's and icon's name, and the window's application id (so a Wayland or
/// X11 desktop matches the window to the entry and its icon).
pub const APP_ID: &str = "caustics";

#[derive(Args, Debug)]
pub struct InstallCmd {
    /// The data folder to install into instead of `$XDG_DATA_HOME` (or `~/.local/share`).
    #[arg(long = "data-dir", value_name = "DIR")]
    pub data_dir: Option<PathBuf>,
    /// The program the entry starts (default: this binary).
    #[arg(long, value_name = "PATH")]
    pub exec: Option<PathBuf>,
}

/// What `install-desktop` writes, relative to the data folder.
pub const DESKTOP_FILE: &str = "applications/caustics.desktop";
pub const ICON_FILE: &str = "icons/hicolor/256x256/apps/caustics.png";
pub const MIME_FILE: &str = "mime/packages/caustics.xml";

/// The desktop entry starting `exec` on a file (Desktop Entry Specification 1.4, the newest
/// version Debian's `desktop-file-validate` knows).
pub fn desktop_entry(exec: &Path) -> String {
    format!(
        "[Desktop Entry]\n\
         Type=Application\n\
         Version=1.4\n\
         Name=Caustics\n\
         GenericName=Caustics editor\n\
         Comment=Add the caustic a glass object throws to a photograph\n\
         Exec={} %f\n\
         Icon={APP_ID}\n\
         Terminal=false\n\
         Categories=Graphics;2DGraphics;RasterGraphics;\n\
         MimeType={PROJECT_MIME};image/png;image/jpeg;image/tiff;image/x-exr;\n\
         StartupWMClass={APP_ID}\n",
        quote_exec(exec)
    )
}

/// `path` as one argument of an `Exec` key, by the specification's rules: `%` doubled;
/// quoted when it holds a reserved character, with `"`, `` ` ``, `$` and `\` escaped by a
/// backslash inside the quotes; then every backslash escaped once more, as in any string
/// value of a desktop file.
fn quote_exec(path: &Path) -> String {
    let s = path.to_string_lossy().replace('%', "%%");
    let reserved = |c: char| " \t\n\"'\\><~|&;$*?#()`".contains(c);
    if !s.chars().any(reserved) {
        return s;
    }
    let mut quoted = String::from("\"");
    for c in s.chars() {
        if matches!(c, '"' | '`' | '$' | '\\') {
            quoted.push('\\');
        }
        quoted.push(c);
    }
    quoted.push('"');
    quoted.replace('\\', "\\\\")
}

/// The shared-mime-info package declaring `.caustics` files (JSON inside).
pub fn mime_package() -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<mime-info xmlns="http://www.freedesktop.org/standards/shared-mime-info">
  <mime-type type="{PROJECT_MIME}">
    <comment>Caustics project</comment>
    <sub-class-of type="application/json"/>
    <icon name="{APP_ID}"/>
    <glob pattern="*.caustics"/>
  </mime-type>
</mime-info>
"#
    )
}

/// The data folder: `--data-dir`, else the platform's (`$XDG_DATA_HOME` or
/// `~/.local/share` on Linux).
fn data_dir(c: &InstallCmd) -> Result<PathBuf> {
    if let Some(d) = &c.data_dir {
        return Ok(d.clone());
    }
    directories::BaseDirs::new()
        .map(|b| b.data_dir().to_path_buf())
        .ok_or_else(|| Error::param("data-dir", "none", "no home folder: give --data-dir DIR"))
}

/// `name` as found on `PATH`, if it is there.
fn on_path(name: &str) -> Option<PathBuf> {
    std::env::split_paths(&std::env::var_os("PATH")?)
        .map(|d| d.join(name))
        .find(|p| p.is_file())
}

fn write(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    io::write_atomic(path, |w| {
        use std::io::Write;
        w.write_all(bytes).map_err(|e| Error::io(path, e))
    })
}

/// Runs `caustics install-desktop`.
pub fn run(c: &InstallCmd) -> Result<()> {
    if cfg!(any(target_os = "macos", target_os = "windows")) && c.data_dir.is_none() {
        return Err(Error::param(
            "install-desktop",
            std::env::consts::OS,
            "desktop entries are for Linux (XDG) desktops; give --data-dir DIR to write them anyway",
        ));
    }
    let data = data_dir(c)?;
    let exec = match &c.exec {
        Some(p) => std::path::absolute(p).map_err(|e| Error::io(p, e))?,
        None => std::env::current_exe().map_err(|e| Error::io(Path::new("caustics"), e))?,
    };
    let (mime, entry) = (mime_package(), desktop_entry(&exec));
    let files: [(&str, &[u8]); 3] = [
        (ICON_FILE, ICON_PNG),
        (MIME_FILE, mime.as_bytes()),
        (DESKTOP_FILE, entry.as_bytes()),
    ];
    for (rel, bytes) in files {
        let path = data.join(rel);
        write(&path, bytes)?;
        println!("wrote {}", path.display());
    }
    for (tool, dir) in [
        ("update-mime-database", data.join("mime")),
        ("update-desktop-database", data.join("applications")),
    ] {
        match on_path(tool) {
            Some(t) => match std::process::Command::new(&t).arg(&dir).status() {
                Ok(s) if s.success() => println!("ran {tool} {}", dir.display()),
                Ok(s) => eprintln!("warning: {tool} {} exited with {s}", dir.display()),
                Err(e) => eprintln!("warning: cannot run {}: {e}", t.display()),
            },
            None => println!("skipped {tool} (not installed)"),
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exec_paths_are_quoted_as_the_specification_asks() {
        assert_eq!(
            quote_exec(Path::new("/usr/bin/caustics")),
            "/usr/bin/caustics"
        );
        assert_eq!(
            quote_exec(Path::new("/home/a b/caustics")),
            "\"/home/a b/caustics\""
        );
        assert_eq!(quote_exec(Path::new("/x/100%")), "/x/100%%");
        assert_eq!(quote_exec(Path::new("/x/$y z")), r#""/x/\\$y z""#);
        assert_eq!(quote_exec(Path::new("/x/a\\b c")), r#""/x/a\\\\b c""#);
    }

    #[test]
    fn the_icon_is_a_256_px_png() {
        let icon = eframe::icon_data::from_png_bytes(ICON_PNG).unwrap();
        assert_eq!((icon.width, icon.height), (256, 256));
    }
}
