//! Atomic writes (`caustics::io::atomic`): a failure at any step, a panic in the writer
//! included, leaves the previous file as it was and no temporary file behind; a success
//! replaces the content and keeps the permissions.

mod io_support;

use caustics::io::atomic::{write_atomic, write_atomic_with_hook};
use caustics::io::{save_image, ExportOptions};
use caustics::Error;
use io_support::*;
use std::io::Write;
use std::path::Path;

fn entries(d: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn atomic_write_failure_keeps_the_previous_file() {
    let d = dir();
    let p = d.path().join("out.bin");
    write_atomic(&p, |w| {
        w.write_all(b"first version")
            .map_err(|e| Error::io("out.bin", e))
    })
    .unwrap();
    assert_eq!(std::fs::read(&p).unwrap(), b"first version");

    // Fails mid-write, after a partial (and larger than the buffer) write.
    let e = write_atomic(&p, |w| {
        w.write_all(&vec![7u8; 3 << 20]).unwrap();
        Err(Error::Stage {
            stage: "test",
            reason: "injected failure".into(),
        })
    })
    .unwrap_err();
    assert!(matches!(e, Error::Stage { stage: "test", .. }));
    assert_eq!(std::fs::read(&p).unwrap(), b"first version");
    assert_eq!(entries(d.path()), vec!["out.bin".to_string()]);

    // Fails at the last moment, after fsync, before the rename.
    let mut seen_temp = None;
    let e = write_atomic_with_hook(
        &p,
        |w| w.write_all(b"second").map_err(|e| Error::io("out.bin", e)),
        |temp| {
            let name = temp.file_name().unwrap().to_string_lossy().into_owned();
            assert!(name.starts_with(".out.bin.tmp-"), "{name}");
            assert_eq!(std::fs::read(temp).unwrap(), b"second");
            seen_temp = Some(temp.to_path_buf());
            Err(Error::Stage {
                stage: "test",
                reason: "rename refused".into(),
            })
        },
    )
    .unwrap_err();
    assert!(matches!(e, Error::Stage { .. }));
    assert!(!seen_temp.unwrap().exists());
    assert_eq!(std::fs::read(&p).unwrap(), b"first version");
    assert_eq!(entries(d.path()), vec!["out.bin".to_string()]);

    // A panic inside the writer leaves no temporary file either.
    let r = std::panic::catch_unwind(|| {
        let _ = write_atomic(&p, |w| {
            w.write_all(b"x").unwrap();
            panic!("writer bug");
        });
    });
    assert!(r.is_err());
    assert_eq!(std::fs::read(&p).unwrap(), b"first version");
    assert_eq!(entries(d.path()), vec!["out.bin".to_string()]);

    // And a success replaces the content.
    write_atomic(&p, |w| {
        w.write_all(b"third").map_err(|e| Error::io("out.bin", e))
    })
    .unwrap();
    assert_eq!(std::fs::read(&p).unwrap(), b"third");
    assert_eq!(entries(d.path()), vec!["out.bin".to_string()]);
}

#[test]
fn failed_export_leaves_previous_image_intact() {
    let d = dir();
    let p = d.path().join("photo.png");
    save_image(&p, &coded_image(8, 8, false), &ExportOptions::default()).unwrap();
    let before = std::fs::read(&p).unwrap();
    // An export that fails inside the encoder (TIFF refuses 5×0 only later: use a raster
    // that passes the checks but a writer that cannot rename over a directory).
    let sub = d.path().join("dir.png");
    std::fs::create_dir(&sub).unwrap();
    assert!(matches!(
        save_image(&sub, &coded_image(8, 8, false), &ExportOptions::default()),
        Err(Error::Io { .. })
    ));
    assert!(sub.is_dir());
    assert_eq!(std::fs::read(&p).unwrap(), before);
    assert_eq!(
        entries(d.path()),
        vec!["dir.png".to_string(), "photo.png".to_string()]
    );
}

#[test]
fn atomic_write_keeps_permissions_of_replaced_file() {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let d = dir();
        let p = d.path().join("perm.txt");
        std::fs::write(&p, b"a").unwrap();
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o640)).unwrap();
        write_atomic(&p, |w| w.write_all(b"b").map_err(|e| Error::io("perm", e))).unwrap();
        assert_eq!(
            std::fs::metadata(&p).unwrap().permissions().mode() & 0o777,
            0o640
        );
    }
}
