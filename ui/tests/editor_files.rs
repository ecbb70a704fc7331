//! egui_kittest tests of the editor's files: projects saved and reopened, moved images
//! located, recovery copies, export, unsaved work on close, dropped and named files, the
//! demo as a template.

mod common;
#[path = "../../tests/common/scenes.rs"]
mod scenes;

use caustics::control::Control;
use caustics::edit::EditParams;
use caustics::pipeline::Inputs;
use caustics_editor::app::AppOptions;
use caustics_editor::document::Edit;
use caustics_editor::state::Modal;
use common::*;
use egui::{Key, Modifiers};
use egui_kittest::kittest::Queryable;
use std::sync::Arc;
use std::time::Duration;

const LONG: Duration = Duration::from_secs(120);

#[test]
fn save_and_reopen_a_project_through_the_menu_code() {
    let setup = Setup::new();
    let mut h = open_scene(&setup);
    h.state_mut().doc.as_mut().unwrap().set_mask(sphere_mask());
    let mut p = h.state().doc.as_ref().unwrap().params.clone();
    p.maps[0].d = 9;
    p.maps[1].enabled = true;
    p.projection.quad = Some(QUAD);
    h.state_mut().apply(Edit::SetParams {
        params: Box::new(p.clone()),
        merge: None,
    });
    h.state_mut().apply(Edit::StrokeBegin {
        brush: caustics_editor::document::Brush {
            radius: 8.0,
            hardness: 1.0,
            erase: false,
        },
        at: [400.0, 60.0],
    });
    h.state_mut().apply(Edit::StrokeEnd);
    let mask = h.state().doc.as_ref().unwrap().mask.clone();
    // Ctrl+S with no project path asks where (Save As).
    let path = setup.dir.path().join("edit.caustics");
    setup.answer(Some(path.clone()));
    h.key_press_modifiers(Modifiers::COMMAND, Key::S);
    h.step();
    wait_dialog(&mut h);
    assert!(path.exists(), "project written");
    assert!(
        setup.dir.path().join("edit.mask.png").exists(),
        "mask written next to it"
    );
    assert!(!h.state().doc.as_ref().unwrap().is_dirty());
    // Reopen through File ▸ Open (the dialog answers the path).
    h.state_mut().apply(Edit::ClearMask);
    setup.answer(Some(path.clone()));
    h.key_press_modifiers(Modifiers::COMMAND, Key::O);
    h.step();
    assert!(
        matches!(h.state().modal, Some(Modal::Unsaved { .. })),
        "asks before opening over unsaved work"
    );
    h.step();
    h.get_by_label("Discard").click();
    h.step();
    h.step();
    wait_dialog(&mut h);
    // The menu's open decodes on a background thread; wait for it to land.
    wait_open(&mut h);
    let doc = h.state().doc.as_ref().unwrap();
    assert_eq!(doc.params, p);
    let worst = doc
        .mask
        .data
        .iter()
        .zip(&mask.data)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(
        worst <= 0.5 / 255.0 + 1e-6,
        "the mask survives the round trip (8-bit PNG): {worst}"
    );
    assert_eq!(doc.project_path.as_deref(), Some(path.as_path()));
    assert!(!doc.is_dirty());
    assert!(h
        .state()
        .settings
        .recent
        .iter()
        .any(|r| r.ends_with("edit.caustics")));
}

#[test]
fn a_project_whose_image_moved_offers_to_locate_it() {
    let setup = Setup::new();
    let mut h = open_scene(&setup);
    h.state_mut().doc.as_mut().unwrap().set_mask(sphere_mask());
    let path = setup.dir.path().join("p.caustics");
    h.state_mut().save_project_to(&path).unwrap();
    let moved = setup.dir.path().join("moved.png");
    std::fs::rename(setup.dir.path().join("scene.png"), &moved).unwrap();
    h.state_mut().open_path(&path).unwrap();
    h.step();
    assert!(matches!(h.state().modal, Some(Modal::Locate { .. })));
    h.step();
    setup.answer(Some(moved.clone()));
    h.get_by_label("Locate…").click();
    h.step();
    wait_dialog(&mut h);
    wait_open(&mut h);
    let doc = h.state().doc.as_ref().unwrap();
    assert_eq!(doc.image_path.as_deref(), Some(moved.as_path()));
    assert!(doc.mask.sum() > 1000.0);
    assert!(doc.is_dirty(), "the new image path is not saved yet");
}

#[test]
fn a_mask_of_the_wrong_size_gives_a_clear_message() {
    let setup = Setup::new();
    let (img, _) = write_scene(setup.dir.path());
    let small = setup.dir.path().join("small.png");
    caustics::io::save_mask_png(&small, &caustics::raster::Plane::filled(10, 10, 1.0)).unwrap();
    let project = caustics::project::Project::single(img, None, small, EditParams::default());
    let path = setup.dir.path().join("bad.caustics");
    project.save(&path).unwrap();
    let mut h = harness(setup.options());
    h.state_mut().open_path(&path).unwrap();
    h.step();
    let msg = h
        .state()
        .notices
        .iter()
        .map(|n| n.text.clone())
        .collect::<Vec<_>>()
        .join("\n");
    assert!(
        msg.contains("is 10×10 pixels but the image is 480×360"),
        "{msg}"
    );
    assert!(
        h.state().doc.is_some(),
        "the document opens, editable, with an empty mask"
    );
}

#[test]
fn a_recovery_copy_is_offered_after_a_crash() {
    let setup = Setup::new();
    let (img, _) = write_scene(setup.dir.path());
    // The autosave as it runs in the window, with no wait.
    let mut h = harness(AppOptions {
        autosave_interval: Duration::ZERO,
        ..setup.options()
    });
    h.state_mut().open_path(&img).unwrap();
    h.step();
    h.state_mut().doc.as_mut().unwrap().set_mask(sphere_mask());
    let mut p = h.state().doc.as_ref().unwrap().params.clone();
    p.maps[0].d = 13;
    h.state_mut().apply(Edit::SetParams {
        params: Box::new(p),
        merge: None,
    });
    // The copy is written off the UI thread; its info file is written last.
    let rec = setup.dir.path().join("state/recovery");
    let me = std::process::id();
    let written = || {
        std::fs::read_to_string(rec.join(format!("recovery-{me}.json")))
            .is_ok_and(|s| serde_json::from_str::<serde_json::Value>(&s).is_ok())
    };
    let t0 = std::time::Instant::now();
    while !written() {
        h.step();
        assert!(t0.elapsed() < LONG, "no recovery copy was written");
        std::thread::sleep(Duration::from_millis(10));
    }
    // Simulate the crash: the copy now belongs to a process that is gone.
    let dead = 4_000_000_000u32;
    for ext in ["caustics", "mask.png"] {
        std::fs::rename(
            rec.join(format!("recovery-{me}.{ext}")),
            rec.join(format!("recovery-{dead}.{ext}")),
        )
        .unwrap();
    }
    let info = std::fs::read_to_string(rec.join(format!("recovery-{me}.json"))).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&info).unwrap();
    v["pid"] = dead.into();
    std::fs::write(rec.join(format!("recovery-{dead}.json")), v.to_string()).unwrap();
    std::fs::remove_file(rec.join(format!("recovery-{me}.json"))).unwrap();
    // The project references the recovery mask by its old name: point it at the new one.
    let proj = rec.join(format!("recovery-{dead}.caustics"));
    let mut pr = caustics::project::Project::load(&proj).unwrap();
    pr.layers[0].mask = rec.join(format!("recovery-{dead}.mask.png"));
    pr.save(&proj).unwrap();
    drop(h);
    let mut h = harness(AppOptions {
        check_recovery: true,
        ..setup.options()
    });
    h.step();
    assert!(matches!(h.state().modal, Some(Modal::Recovery(_))));
    h.step();
    h.get_by_label("Recover").click();
    h.step();
    wait_open(&mut h);
    let doc = h.state().doc.as_ref().expect("recovered");
    assert_eq!(doc.params.maps[0].d, 13);
    assert!(doc.mask.sum() > 1000.0);
    assert!(doc.is_dirty());
    assert!(
        !rec.join(format!("recovery-{dead}.json")).exists(),
        "the copy is consumed"
    );
}

#[test]
fn export_writes_the_full_resolution_composite() {
    let setup = Setup::new();
    let mut h = open_scene(&setup);
    h.state_mut().doc.as_mut().unwrap().set_mask(sphere_mask());
    h.state_mut().doc.as_mut().unwrap().params.projection.quad = Some(QUAD);
    let out = setup.dir.path().join("out.png");
    setup.answer(Some(out.clone()));
    h.key_press_modifiers(Modifiers::COMMAND, Key::E);
    h.step();
    wait_dialog(&mut h);
    assert!(h.state().exporting.is_some(), "export in progress");
    let t0 = std::time::Instant::now();
    while h.state().exporting.is_some() {
        h.step();
        assert!(t0.elapsed() < LONG);
        std::thread::sleep(Duration::from_millis(20));
    }
    let (img, _) = caustics::io::load_image(&out).unwrap();
    assert_eq!(img.size(), (W, H));
    // The same as the engine's render of the same edit.
    let doc = h.state().doc.as_ref().unwrap();
    let inputs = Inputs::new(doc.image.clone(), None, doc.mask.clone()).unwrap();
    let r = caustics::pipeline::Pipeline::new()
        .render(&inputs, &doc.params, &Control::default())
        .unwrap();
    let tmp = setup.dir.path().join("ref.png");
    caustics::io::save_image(&tmp, &r.image, &Default::default()).unwrap();
    assert_eq!(std::fs::read(&tmp).unwrap(), std::fs::read(&out).unwrap());
}

#[test]
fn closing_with_unsaved_work_asks_first() {
    let setup = Setup::new();
    let mut h = open_scene(&setup);
    h.state_mut().apply(Edit::InvertMask);
    let close = |h: &mut egui_kittest::Harness<'_, caustics_editor::EditorApp>| {
        h.input_mut()
            .viewports
            .entry(egui::ViewportId::ROOT)
            .or_default()
            .events
            .push(egui::ViewportEvent::Close);
        h.step();
    };
    close(&mut h);
    assert!(
        matches!(h.state().modal, Some(Modal::Unsaved { .. })),
        "a prompt before closing"
    );
    h.step();
    h.get_by_label("Cancel").click();
    h.step();
    assert!(h.state().modal.is_none());
    assert!(
        h.state().doc.as_ref().unwrap().is_dirty(),
        "the work is still there"
    );
}

#[derive(Debug)]
struct Dropped(std::path::PathBuf);

impl egui::DroppedFile for Dropped {
    fn path(&self) -> &std::path::Path {
        &self.0
    }
    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

#[test]
fn dropping_a_file_on_the_window_opens_it() {
    let setup = Setup::new();
    let (img, _) = write_scene(setup.dir.path());
    let mut h = harness(setup.options());
    assert!(h.state().doc.is_none());
    h.input_mut()
        .dropped_files
        .push(Arc::new(Dropped(img.clone())));
    // The file is decoded on a background thread: the window keeps drawing meanwhile.
    h.step();
    wait_open(&mut h);
    assert_eq!(
        h.state().doc.as_ref().unwrap().image_path.as_deref(),
        Some(img.as_path())
    );
    assert_eq!(
        h.state().settings.recent.first(),
        Some(&img),
        "and it is a recent file"
    );
}

#[test]
fn a_file_named_at_start_is_decoded_while_the_window_keeps_drawing() {
    // A project behind a FIFO: reading it blocks until the test writes it, so the frames
    // below can only run if start-up does not read it on the UI thread.
    let setup = Setup::new();
    let (img, mask) = write_scene(setup.dir.path());
    let fifo = setup.dir.path().join("slow.caustics");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    if !made.is_ok_and(|s| s.success()) {
        eprintln!("SKIPPED: mkfifo is not available");
        return;
    }
    let text = caustics::project::Project::single(img, None, mask, EditParams::default())
        .to_json(&fifo)
        .unwrap();
    // The writer waits for the go, or 10 s: an editor that read the file on the UI thread
    // would be released by the timeout and then fail the asserts instead of hanging.
    let (go, wait) = std::sync::mpsc::channel::<()>();
    let f = fifo.clone();
    let writer = std::thread::spawn(move || {
        let _ = wait.recv_timeout(Duration::from_secs(10));
        std::fs::write(&f, text).unwrap();
    });
    let mut h = harness(AppOptions {
        open: Some(fifo),
        ..setup.options()
    });
    for _ in 0..5 {
        h.step();
    }
    assert!(h.state().is_opening(), "still waiting for the file");
    assert!(h.state().doc.is_none());
    go.send(()).unwrap();
    wait_open(&mut h);
    writer.join().unwrap();
    let doc = h.state().doc.as_ref().expect("the project opened");
    assert!(doc.mask.sum() > 1000.0);
}

#[test]
fn a_located_image_that_does_not_load_brings_the_prompt_back() {
    let setup = Setup::new();
    let mut h = open_scene(&setup);
    h.state_mut().doc.as_mut().unwrap().set_mask(sphere_mask());
    let path = setup.dir.path().join("p.caustics");
    h.state_mut().save_project_to(&path).unwrap();
    std::fs::remove_file(setup.dir.path().join("scene.png")).unwrap();
    h.state_mut().open_path(&path).unwrap();
    h.step();
    assert!(matches!(h.state().modal, Some(Modal::Locate { .. })));
    let junk = setup.dir.path().join("junk.png");
    std::fs::write(&junk, b"not a png at all").unwrap();
    h.state_mut().locate_missing(&junk).unwrap();
    wait_open(&mut h);
    assert!(
        matches!(h.state().modal, Some(Modal::Locate { .. })),
        "the prompt is shown again"
    );
    let msg: Vec<String> = h.state().notices.iter().map(|n| n.text.clone()).collect();
    assert!(
        msg.iter().any(|m| m.contains("junk.png")),
        "the error names the file: {msg:?}"
    );
}

#[test]
fn close_asks_for_unsaved_work_then_leaves_an_empty_window() {
    let setup = Setup::new();
    let mut h = open_scene(&setup);
    h.state_mut().apply(Edit::InvertMask);
    h.key_press_modifiers(Modifiers::COMMAND, Key::W);
    h.step();
    assert!(
        matches!(h.state().modal, Some(Modal::Unsaved { .. })),
        "a prompt before closing unsaved work"
    );
    h.step();
    h.get_by_label("Discard").click();
    h.step();
    h.step();
    assert!(h.state().doc.is_none(), "closed");
    assert!(h.state().modal.is_none());
    // A result still computing for the closed document is not shown.
    let t0 = std::time::Instant::now();
    while !h.state().is_settled() {
        h.step();
        assert!(t0.elapsed() < LONG);
        std::thread::sleep(Duration::from_millis(10));
    }
    h.step();
    assert!(h.state().preview.maps.is_none());
    assert!(h.state().doc.is_none());
    // A clean document closes without a prompt.
    let (img, _) = write_scene(setup.dir.path());
    h.state_mut().open_path(&img).unwrap();
    h.step();
    h.key_press_modifiers(Modifiers::COMMAND, Key::W);
    h.step();
    assert!(h.state().modal.is_none());
    assert!(h.state().doc.is_none());
}

/// The files of a folder as they were, put back when dropped: a test that fails by writing
/// over the shipped demo cannot leave the source tree changed.
struct KeepFiles {
    dir: std::path::PathBuf,
    files: Vec<(std::path::PathBuf, Vec<u8>)>,
}

impl KeepFiles {
    fn new(dir: &std::path::Path) -> KeepFiles {
        KeepFiles {
            dir: dir.to_path_buf(),
            files: Self::read(dir),
        }
    }

    fn read(dir: &std::path::Path) -> Vec<(std::path::PathBuf, Vec<u8>)> {
        let mut files: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.is_file())
            .map(|p| {
                let bytes = std::fs::read(&p).unwrap();
                (p, bytes)
            })
            .collect();
        files.sort();
        files
    }

    /// Files written, added or removed since.
    fn changed(&self) -> Vec<std::path::PathBuf> {
        let now = Self::read(&self.dir);
        let mut changed: Vec<_> = now
            .iter()
            .filter(|f| !self.files.contains(f))
            .map(|f| f.0.clone())
            .collect();
        changed.extend(
            self.files
                .iter()
                .filter(|f| !f.0.exists())
                .map(|f| f.0.clone()),
        );
        changed
    }
}

impl Drop for KeepFiles {
    fn drop(&mut self) {
        for p in self.changed() {
            match self.files.iter().find(|f| f.0 == p) {
                Some((_, bytes)) => std::fs::write(&p, bytes).unwrap(),
                None => std::fs::remove_file(&p).unwrap(),
            }
        }
    }
}

#[test]
fn the_demo_is_a_template_saving_asks_where_and_never_writes_over_it() {
    let demo = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/demo");
    let shipped = KeepFiles::new(&demo);
    let setup = Setup::new();
    // At start.
    let mut h = harness(AppOptions {
        open_demo: true,
        ..setup.options()
    });
    wait_open(&mut h);
    let doc = h.state().doc.as_ref().expect("the demo opened");
    assert_eq!(doc.project_path, None, "the demo has no project path");
    assert!(!doc.is_dirty());
    // Ctrl+S asks where (the dialog answers `to`), and the shipped files stay as they were.
    let save_asks = |h: &mut egui_kittest::Harness<'_, caustics_editor::EditorApp>,
                     to: &std::path::Path| {
        setup.answer(Some(to.to_path_buf()));
        h.key_press_modifiers(Modifiers::COMMAND, Key::S);
        h.step();
        wait_dialog(h);
        assert!(to.exists(), "Ctrl+S asked where to save");
        assert_eq!(shipped.changed(), Vec::<std::path::PathBuf>::new());
        assert_eq!(
            h.state().doc.as_ref().unwrap().project_path.as_deref(),
            Some(to)
        );
    };
    let mine = setup.dir.path().join("mine.caustics");
    save_asks(&mut h, &mine);
    // Asking for the demo leaves the open document as it is until the demo replaces it.
    h.state_mut().open_demo().unwrap();
    assert_eq!(
        h.state().doc.as_ref().unwrap().project_path.as_deref(),
        Some(mine.as_path()),
        "the open document keeps its project path"
    );
    wait_open(&mut h);
    assert_eq!(h.state().doc.as_ref().unwrap().project_path, None);
    // From the menu.
    h.state_mut().save_project_to(&mine).unwrap();
    h.get_by_label("File").click();
    h.step();
    h.step();
    h.get_by_label("Open the demo scene").click();
    h.step();
    wait_open(&mut h);
    assert_eq!(
        h.state().doc.as_ref().unwrap().project_path,
        None,
        "the demo opened from the menu has no project path"
    );
    save_asks(&mut h, &setup.dir.path().join("other.caustics"));
}
