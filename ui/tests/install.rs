//! `caustics install-desktop` into a temporary `XDG_DATA_HOME`: the desktop entry, the icon
//! and the MIME type land where freedesktop.org desktops look, and the MIME database, where
//! `update-mime-database` is installed, maps `*.caustics` to the project type.

use std::path::Path;
use std::process::Command;

fn install(data: &Path, home: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_caustics"))
        .arg("install-desktop")
        .env("XDG_DATA_HOME", data)
        .env("HOME", home)
        .output()
        .unwrap()
}

#[test]
fn install_desktop_writes_the_entry_icon_and_mime_type_under_xdg_data_home() {
    let home = tempfile::tempdir().unwrap();
    let data = tempfile::tempdir().unwrap();
    // Twice: installing again replaces the files.
    for _ in 0..2 {
        let out = install(data.path(), home.path());
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{stdout}{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(stdout.contains("wrote "), "{stdout}");
    }
    let d = data.path();
    let entry = std::fs::read_to_string(d.join("applications/caustics.desktop")).unwrap();
    assert!(entry.starts_with("[Desktop Entry]\n"), "{entry}");
    let exec = format!("Exec={} %f\n", env!("CARGO_BIN_EXE_caustics"));
    assert!(entry.contains(&exec), "{entry}");
    assert!(entry.contains("Icon=caustics\n") && entry.contains("Type=Application\n"));
    assert!(
        entry.contains("MimeType=application/x-caustics-project;"),
        "{entry}"
    );
    let (icon, _) =
        caustics::io::load_image(&d.join("icons/hicolor/256x256/apps/caustics.png")).unwrap();
    assert_eq!((icon.width, icon.height, icon.has_alpha), (256, 256, true));
    let xml = std::fs::read_to_string(d.join("mime/packages/caustics.xml")).unwrap();
    assert!(xml.contains(r#"<glob pattern="*.caustics"/>"#), "{xml}");
    // Nothing went to the (temporary) home folder's own data folder.
    assert!(!home.path().join(".local").exists());
    // The validators where they are installed (Debian: desktop-file-utils, shared-mime-info).
    if Path::new("/usr/bin/desktop-file-validate").exists() {
        let v = Command::new("/usr/bin/desktop-file-validate")
            .arg(d.join("applications/caustics.desktop"))
            .output()
            .unwrap();
        assert!(
            v.status.success() && v.stdout.is_empty(),
            "{}",
            String::from_utf8_lossy(&v.stdout)
        );
    }
    if Path::new("/usr/bin/update-mime-database").exists() {
        let globs = std::fs::read_to_string(d.join("mime/globs2")).unwrap();
        assert!(
            globs.contains("application/x-caustics-project:*.caustics"),
            "{globs}"
        );
    }
}
