//! egui_kittest tests that drive the real app state: the canvas with pointer events, the
//! sliders through accessibility actions, keyboard shortcuts, and the worker thread.

mod common;
#[path = "../../tests/common/scenes.rs"]
mod scenes;

use caustics::control::Control;
use caustics::edit::EditParams;
use caustics::lens::Mode;
use caustics::pipeline::{Inputs, LayerEdit, MapsOutput};
use caustics::raster::Image;
use caustics_editor::app::AppOptions;
use caustics_editor::document::Edit;
use caustics_editor::intent::Intent;
use caustics_editor::state::{Modal, Tool};
use caustics_editor::worker::{Engine, JobKind};
use common::*;
use egui::{Key, Modifiers};
use egui_kittest::kittest::Queryable;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

const LONG: Duration = Duration::from_secs(120);

#[test]
fn painting_a_stroke_changes_the_mask_and_undo_restores_it() {
    let setup = Setup::new();
    let mut h = open_scene(&setup);
    h.state_mut().ui_state.tool = Tool::Brush;
    h.state_mut().ui_state.brush.radius = 6.0;
    h.state_mut().ui_state.brush.hardness = 1.0;
    assert_eq!(h.state().doc.as_ref().unwrap().mask.sum(), 0.0);
    let (a, b) = (screen(&h, [40.0, 40.0]), screen(&h, [300.0, 60.0]));
    move_to(&h, a);
    h.step();
    press(&h, a, true);
    h.step();
    // One far pointer event: the stroke is interpolated between events, at any zoom.
    move_to(&h, b);
    h.step();
    press(&h, b, false);
    h.step();
    let doc = h.state().doc.as_ref().unwrap();
    assert!(!doc.stroke_active());
    let mid = |x: usize| {
        doc.mask
            .get(x, (40.0 + (x as f32 - 40.0) / 260.0 * 20.0) as usize)
    };
    for x in [60, 120, 170, 250, 290] {
        assert!(mid(x) > 0.9, "no gap in the stroke at x = {x}");
    }
    assert_eq!(doc.mask.get(100, 200), 0.0);
    assert!(doc.is_dirty());
    // The document's name in the title, with the unsaved mark.
    assert_eq!(h.state().title(), "● scene.png — caustics");
    // Ctrl+Z, Ctrl+Shift+Z, Ctrl+Y.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.step();
    assert_eq!(h.state().doc.as_ref().unwrap().mask.sum(), 0.0);
    assert!(!h.state().doc.as_ref().unwrap().is_dirty());
    h.step();
    assert_eq!(h.state().title(), "scene.png — caustics");
    h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
    h.step();
    assert!(h.state().doc.as_ref().unwrap().mask.sum() > 100.0);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.step();
    h.key_press_modifiers(Modifiers::COMMAND, Key::Y);
    h.step();
    assert!(h.state().doc.as_ref().unwrap().mask.sum() > 100.0);
}

#[test]
fn eraser_and_brush_size_keys() {
    let setup = Setup::new();
    let mut h = open_scene(&setup);
    h.state_mut().doc.as_mut().unwrap().set_mask(sphere_mask());
    let r0 = h.state().ui_state.brush.radius;
    h.key_press(Key::CloseBracket);
    h.step();
    assert!(h.state().ui_state.brush.radius > r0);
    h.key_press(Key::OpenBracket);
    h.key_press(Key::OpenBracket);
    h.step();
    assert!(h.state().ui_state.brush.radius < r0);
    h.key_press(Key::E);
    h.step();
    assert_eq!(h.state().ui_state.tool, Tool::Eraser);
    let p = screen(&h, C.into());
    click(&mut h, p);
    let doc = h.state().doc.as_ref().unwrap();
    assert!(
        doc.mask.get(C.0 as usize, C.1 as usize) < 0.01,
        "erased under the click"
    );
    assert!(doc.mask.get(C.0 as usize + 60, C.1 as usize) > 0.99);
}

#[test]
fn four_clicks_place_the_quad_then_a_corner_drags_and_esc_cancels() {
    let setup = Setup::new();
    let mut h = open_scene(&setup);
    h.key_press(Key::Q);
    h.step();
    assert_eq!(h.state().ui_state.tool, Tool::Quad);
    let corners = [
        [250.0f32, 200.0],
        [470.0, 210.0],
        [460.0, 350.0],
        [230.0, 340.0],
    ];
    for (i, c) in corners.iter().enumerate() {
        let p = screen(&h, *c);
        click(&mut h, p);
        if i < 3 {
            assert_eq!(
                h.state().canvas.placing.len(),
                i + 1,
                "corner {} shown as placed",
                i + 1
            );
            assert!(h
                .state()
                .doc
                .as_ref()
                .unwrap()
                .params
                .projection
                .quad
                .is_none());
        }
    }
    let q = h
        .state()
        .doc
        .as_ref()
        .unwrap()
        .params
        .projection
        .quad
        .expect("quad placed");
    let tol = 1.0 / h.state().canvas.view.zoom as f64 + 0.01;
    for i in 0..4 {
        assert!(
            (q[i][0] - corners[i][0] as f64).abs() < tol
                && (q[i][1] - corners[i][1] as f64).abs() < tol,
            "corner {i}: {:?}",
            q[i]
        );
    }
    // Drag corner 3 (bottom-right).
    let from = screen(&h, corners[2]);
    let to = screen(&h, [420.0, 330.0]);
    move_to(&h, from);
    h.step();
    press(&h, from, true);
    h.step();
    for k in 1..=5 {
        move_to(&h, from + (to - from) * (k as f32 / 5.0));
        h.step();
    }
    press(&h, to, false);
    h.step();
    let q2 = h
        .state()
        .doc
        .as_ref()
        .unwrap()
        .params
        .projection
        .quad
        .unwrap();
    assert!(
        (q2[2][0] - 420.0).abs() < 2.0 && (q2[2][1] - 330.0).abs() < 2.0,
        "{:?}",
        q2[2]
    );
    assert_eq!(q2[0], q[0]);
    // The drag is one undo step.
    h.state_mut().apply(Intent::Undo);
    assert_eq!(
        h.state()
            .doc
            .as_ref()
            .unwrap()
            .params
            .projection
            .quad
            .unwrap(),
        q
    );
    // Two clicks of a new placement, then Esc: the quad stays as it was.
    let p = screen(&h, [20.0, 20.0]);
    click(&mut h, p);
    let p = screen(&h, [60.0, 20.0]);
    click(&mut h, p);
    assert_eq!(h.state().canvas.placing.len(), 2);
    h.key_press(Key::Escape);
    h.step();
    assert!(h.state().canvas.placing.is_empty());
    assert_eq!(
        h.state()
            .doc
            .as_ref()
            .unwrap()
            .params
            .projection
            .quad
            .unwrap(),
        q
    );
}

/// An engine whose jobs wait until the test lets them go, and that ignores cancellation,
/// so an old job's result really arrives after a newer request was sent.
struct GatedEngine {
    gate: Arc<Mutex<usize>>,
    calls: Arc<AtomicUsize>,
    inner: caustics::pipeline::LayeredPipeline,
}

impl Engine for GatedEngine {
    fn maps(
        &mut self,
        layer: u64,
        i: &Inputs,
        p: &EditParams,
        f: usize,
        _ctl: &Control,
    ) -> caustics::Result<MapsOutput> {
        let n = self.calls.fetch_add(1, Ordering::SeqCst);
        loop {
            if *self.gate.lock().unwrap() > n {
                break;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        self.inner.maps(layer, i, p, f, &Control::default())
    }
    fn render(&mut self, layers: &[LayerEdit], first: u64, c: &Control) -> caustics::Result<Image> {
        Engine::render(&mut self.inner, layers, first, c)
    }
    fn reset(&mut self) {}
}

#[test]
fn moving_a_slider_sends_a_job_and_a_stale_result_is_discarded() {
    let setup = Setup::new();
    let (img, _) = write_scene(setup.dir.path());
    let gate = Arc::new(Mutex::new(0usize));
    let calls = Arc::new(AtomicUsize::new(0));
    let opts = AppOptions {
        engine: Some(Box::new(GatedEngine {
            gate: gate.clone(),
            calls: calls.clone(),
            inner: caustics::pipeline::LayeredPipeline::new(),
        })),
        ..setup.options()
    };
    let mut h = harness(opts);
    h.state_mut().open_path(&img).unwrap();
    h.state_mut().doc.as_mut().unwrap().set_mask(sphere_mask());
    h.step();
    let g1 = h.state().sent_generation;
    assert!(g1 >= 1);
    // Wait until job 1 is running (blocked on the gate).
    while calls.load(Ordering::SeqCst) == 0 {
        std::thread::sleep(Duration::from_millis(5));
    }
    // Move map 1's d slider by one step, through the widget.
    let d0 = h.state().doc.as_ref().unwrap().params.maps[0].d;
    h.get_all_by_label("d (directions)")
        .next()
        .expect("d slider")
        .increment_accesskit();
    h.step();
    assert_eq!(h.state().doc.as_ref().unwrap().params.maps[0].d, d0 + 1);
    let g2 = h.state().sent_generation;
    assert_eq!(g2, g1 + 1, "a new job was sent for the new d");
    // α is drawn by the GPU: no job.
    h.get_all_by_label("α (strength)")
        .next()
        .expect("α slider")
        .increment_accesskit();
    h.step();
    assert_eq!(h.state().sent_generation, g2, "an α change sends no job");
    // Release job 1: its result (generation 1) arrives after generation 2 was sent.
    *gate.lock().unwrap() = 1;
    let t0 = std::time::Instant::now();
    while h.state().stale_discarded == 0 {
        h.step();
        assert!(t0.elapsed() < LONG);
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(
        h.state().preview.generation,
        0,
        "the stale result was not shown"
    );
    assert!(h.state().preview.maps.is_none());
    // Release everything: generation 2 is shown, with d + 1 orientations.
    *gate.lock().unwrap() = usize::MAX;
    settle(&mut h, LONG);
    let m = h.state().preview.maps.clone().expect("maps");
    assert_eq!(h.state().preview.generation, g2);
    assert_eq!(
        m.maps[0].as_ref().unwrap().orientations.len() as u32,
        d0 + 1
    );
}

#[test]
fn real_worker_previews_then_refines_and_recomputes_only_what_changed() {
    let setup = Setup::new();
    let mut h = open_scene(&setup);
    h.state_mut().doc.as_mut().unwrap().set_mask(sphere_mask());
    h.state_mut().doc.as_mut().unwrap().params.projection.quad = Some(QUAD);
    // The first result is the reduced-resolution preview...
    let t0 = std::time::Instant::now();
    loop {
        h.step();
        if h.state().preview.kind.is_some()
            && h.state().preview.generation == h.state().sent_generation
        {
            break;
        }
        assert!(t0.elapsed() < LONG);
        std::thread::sleep(Duration::from_millis(5));
    }
    assert_eq!(h.state().preview.kind, Some(JobKind::Preview));
    assert_eq!(h.state().preview.maps.as_ref().unwrap().geometry.factor, 4);
    // ...refined to full resolution once the artist pauses.
    loop {
        h.step();
        if h.state().preview.kind == Some(JobKind::Refine) {
            break;
        }
        assert!(t0.elapsed() < LONG);
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(h.state().preview.maps.as_ref().unwrap().geometry.factor, 1);
    // d of map 1: only that map is recomputed (the depth and map 2 are reused; at full
    // resolution the map's padding follows its d, so its spectra may be new).
    let mut p = h.state().doc.as_ref().unwrap().params.clone();
    p.maps[0].d = 7;
    h.state_mut().apply(Edit::SetParams {
        params: Box::new(p),
        merge: None,
    });
    settle(&mut h, LONG);
    let s = &h.state().preview.maps.as_ref().unwrap().stats;
    assert!(s.ran("map1") && !s.ran("depth") && !s.ran("map2"), "{s:?}");
    // A stroke: depth and maps are recomputed.
    h.state_mut().apply(Edit::StrokeBegin {
        brush: caustics_editor::document::Brush {
            radius: 10.0,
            hardness: 1.0,
            erase: false,
        },
        at: [300.0, 150.0],
    });
    h.state_mut().apply(Edit::StrokeEnd);
    settle(&mut h, LONG);
    let s = &h.state().preview.maps.as_ref().unwrap().stats;
    assert!(s.ran("depth") && s.ran("map1"), "{s:?}");
    // In the focused mode (the default) α and strength only weight the composite: no job.
    // The quad places the light, so moving a corner sends one.
    let set = |h: &mut egui_kittest::Harness<'static, caustics_editor::EditorApp>,
               change: &dyn Fn(&mut EditParams)| {
        let mut p = h.state().doc.as_ref().unwrap().params.clone();
        change(&mut p);
        h.state_mut().apply(Edit::SetParams {
            params: Box::new(p),
            merge: None,
        });
        h.step();
    };
    assert_eq!(h.state().doc.as_ref().unwrap().params.mode, Mode::Focused);
    let g = h.state().sent_generation;
    set(&mut h, &|p| {
        p.maps[0].alpha = 2.0;
        p.lens.strength = 0.7;
    });
    assert_eq!(h.state().sent_generation, g);
    set(&mut h, &|p| {
        p.projection.quad.as_mut().unwrap()[1] = [470.0, 212.0]
    });
    assert_eq!(h.state().sent_generation, g + 1);
    settle(&mut h, LONG);
    let s = &h.state().preview.maps.as_ref().unwrap().stats;
    assert!(
        s.ran("lens") && !s.ran("depth") && s.fft_count == 0,
        "{s:?}"
    );
    // In the paper mode, α and a quad corner send no job at all.
    set(&mut h, &|p| p.mode = Mode::Paper);
    settle(&mut h, LONG);
    let g = h.state().sent_generation;
    set(&mut h, &|p| {
        p.maps[0].alpha = 1.0;
        p.projection.quad.as_mut().unwrap()[1] = [475.0, 215.0];
    });
    assert_eq!(h.state().sent_generation, g);
}

#[test]
fn a_thousand_rapid_changes_coalesce_and_the_final_state_is_shown() {
    let setup = Setup::new();
    let mut h = open_scene(&setup);
    h.state_mut().doc.as_mut().unwrap().set_mask(sphere_mask());
    h.step();
    let mut max_pending = 0;
    for i in 0..1000u32 {
        let mut p = h.state().doc.as_ref().unwrap().params.clone();
        p.maps[0].d = 1 + (i * 7) % 20;
        p.depth.lift = 0.1 + 0.0005 * (i % 300) as f64;
        h.state_mut().apply(Edit::SetParams {
            params: Box::new(p),
            merge: Some("burst"),
        });
        h.state_mut().sync_worker();
        h.state_mut().process_worker_results();
        max_pending = max_pending.max(h.state().worker.pending());
    }
    assert!(max_pending <= 1, "single-slot mailbox");
    let (submitted, started) = h.state().worker.counters();
    assert!(submitted >= 1000, "{submitted}");
    assert!(
        started < submitted / 2,
        "requests coalesced: {started} jobs for {submitted} requests"
    );
    settle(&mut h, LONG);
    let app = h.state();
    let m = app.preview.maps.as_ref().expect("result");
    assert_eq!(
        app.preview.generation, app.sent_generation,
        "the final state's result is shown"
    );
    let want = app.doc.as_ref().unwrap().params.maps[0].d;
    assert_eq!(m.maps[0].as_ref().unwrap().orientations.len() as u32, want);
}

struct PanickyEngine {
    calls: usize,
    inner: caustics::pipeline::LayeredPipeline,
}

impl Engine for PanickyEngine {
    fn maps(
        &mut self,
        layer: u64,
        i: &Inputs,
        p: &EditParams,
        f: usize,
        c: &Control,
    ) -> caustics::Result<MapsOutput> {
        self.calls += 1;
        if self.calls == 1 {
            panic!("injected failure");
        }
        self.inner.maps(layer, i, p, f, c)
    }
    fn render(&mut self, layers: &[LayerEdit], first: u64, c: &Control) -> caustics::Result<Image> {
        Engine::render(&mut self.inner, layers, first, c)
    }
    fn reset(&mut self) {
        self.inner = caustics::pipeline::LayeredPipeline::new();
    }
}

#[test]
fn the_worker_survives_a_panic_and_errors_are_shown() {
    let setup = Setup::new();
    let (img, _) = write_scene(setup.dir.path());
    let opts = AppOptions {
        engine: Some(Box::new(PanickyEngine {
            calls: 0,
            inner: caustics::pipeline::LayeredPipeline::new(),
        })),
        ..setup.options()
    };
    let mut h = harness(opts);
    h.state_mut().open_path(&img).unwrap();
    h.state_mut().doc.as_mut().unwrap().set_mask(sphere_mask());
    settle(&mut h, LONG);
    let err = h
        .state()
        .preview
        .error
        .clone()
        .expect("the panic is reported");
    assert!(err.contains("injected failure"), "{err}");
    // The document stays editable and the next job works.
    let mut p = h.state().doc.as_ref().unwrap().params.clone();
    p.maps[0].d = 2;
    h.state_mut().apply(Edit::SetParams {
        params: Box::new(p),
        merge: None,
    });
    settle(&mut h, LONG);
    assert!(h.state().preview.error.is_none());
    assert!(h.state().preview.maps.is_some());
    // An empty mask: a readable message, not a crash.
    h.state_mut().apply(Edit::ClearMask);
    settle(&mut h, LONG);
    let err = h
        .state()
        .preview
        .error
        .clone()
        .expect("empty mask reported");
    assert!(err.contains("mask is empty"), "{err}");
    h.state_mut().apply(Intent::Undo);
    settle(&mut h, LONG);
    assert!(h.state().preview.error.is_none());
    // A map the noise threshold emptied: a warning that says why.
    let mut p = h.state().doc.as_ref().unwrap().params.clone();
    p.filter.noise_threshold = Some(1e6);
    h.state_mut().apply(Edit::SetParams {
        params: Box::new(p),
        merge: None,
    });
    settle(&mut h, LONG);
    let m = h.state().preview.maps.clone().unwrap();
    assert!(
        m.warnings.iter().any(|w| w.contains("empty")),
        "{:?}",
        m.warnings
    );
}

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

#[test]
fn a_degenerate_quad_is_explained_in_the_window() {
    let setup = Setup::new();
    let mut h = open_scene(&setup);
    // A bow tie: corners 3 and 4 swapped.
    let bow = [QUAD[0], QUAD[1], QUAD[3], QUAD[2]];
    h.state_mut().apply(Edit::SetQuad {
        quad: Some(bow),
        merge: None,
    });
    h.step();
    h.step();
    // Shown in the side panel, and in the status bar once the worker has answered: one
    // place or two, depending on timing.
    assert!(
        h.query_all_by_label_contains("crosses itself")
            .next()
            .is_some(),
        "the reason is shown"
    );
    h.state_mut().apply(Intent::Undo);
    // In the focused mode the quad is an input of the maps, so the worker's answer to the
    // bow tie may still be on screen until it answers the undone quad: wait for it.
    settle(&mut h, LONG);
    h.step();
    assert!(h
        .query_all_by_label_contains("crosses itself")
        .next()
        .is_none());
}

#[test]
fn wheel_zooms_around_the_cursor_middle_drag_pans_and_fit_restores() {
    let setup = Setup::new();
    let mut h = open_scene(&setup);
    let anchor = screen(&h, [300.0, 100.0]);
    let z0 = h.state().canvas.view.zoom;
    move_to(&h, anchor);
    h.step();
    h.event(egui::Event::MouseWheel {
        unit: egui::MouseWheelUnit::Point,
        delta: egui::vec2(0.0, 120.0),
        phase: egui::TouchPhase::Move,
        source: egui::MouseWheelSource::Unknown,
        modifiers: Modifiers::default(),
    });
    for _ in 0..30 {
        h.step();
    }
    let app = h.state();
    assert!(app.canvas.view.zoom > z0 * 1.1, "zoomed in");
    let p = app.canvas.view.to_image(app.canvas.rect, anchor);
    assert!(
        (p[0] - 300.0).abs() < 0.5 && (p[1] - 100.0).abs() < 0.5,
        "the point under the cursor stays: {p:?}"
    );
    // Middle drag pans by the drag.
    let off = h.state().canvas.view.offset;
    let to = anchor + egui::vec2(-80.0, 40.0);
    h.event(egui::Event::PointerButton {
        pos: anchor,
        button: egui::PointerButton::Middle,
        pressed: true,
        modifiers: Modifiers::default(),
    });
    h.step();
    for k in 1..=4 {
        move_to(&h, anchor + (to - anchor) * (k as f32 / 4.0));
        h.step();
    }
    h.event(egui::Event::PointerButton {
        pos: to,
        button: egui::PointerButton::Middle,
        pressed: false,
        modifiers: Modifiers::default(),
    });
    h.step();
    let moved = h.state().canvas.view.offset - off;
    assert!(
        (moved - egui::vec2(-80.0, 40.0)).length() < 12.0,
        "{moved:?}"
    );
    assert_eq!(
        h.state().doc.as_ref().unwrap().mask.sum(),
        0.0,
        "panning paints nothing"
    );
    // F fits the whole image again; 1 is one image pixel per screen pixel.
    h.key_press(Key::F);
    h.step();
    h.step();
    assert!((h.state().canvas.view.zoom - z0).abs() < 1e-4);
    h.key_press(Key::Num1);
    h.step();
    h.step();
    assert!((h.state().canvas.view.zoom - 1.0).abs() < 1e-4);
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
fn the_caustic_follows_a_stroke_while_it_is_painted() {
    let setup = Setup::new();
    let mut h = open_scene(&setup);
    settle(&mut h, LONG);
    let before = h.state().sent_generation;
    h.state_mut().ui_state.tool = Tool::Brush;
    h.state_mut().ui_state.brush.radius = 60.0;
    h.state_mut().ui_state.brush.hardness = 1.0;
    let at =
        |h: &egui_kittest::Harness<'_, caustics_editor::EditorApp>, x: f32| screen(h, [x, C.1]);
    move_to(&h, at(&h, C.0 - 60.0));
    h.step();
    press(&h, at(&h, C.0 - 60.0), true);
    h.step();
    // Keep the button down: move a little, then wait for the worker, a few times.
    let mut shown_during_stroke = 0;
    for i in 0..4 {
        move_to(&h, at(&h, C.0 - 40.0 + 30.0 * i as f32));
        let t0 = std::time::Instant::now();
        loop {
            h.step();
            let app = h.state();
            assert!(app.doc.as_ref().unwrap().stroke_active());
            if app.sent_generation > before
                && app.preview.generation == app.sent_generation
                && app.preview.maps.is_some()
            {
                shown_during_stroke += 1;
                break;
            }
            assert!(
                t0.elapsed() < Duration::from_secs(30),
                "no preview while painting"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    }
    let sent_while_painting = h.state().sent_generation - before;
    press(&h, at(&h, C.0 + 60.0), false);
    settle(&mut h, LONG);
    assert!(shown_during_stroke >= 4);
    assert!(
        sent_while_painting >= 2,
        "the mask was sent {sent_while_painting} times during the stroke"
    );
    assert!(!h.state().doc.as_ref().unwrap().stroke_active());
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

#[test]
fn find_shadow_proposes_a_draft_quad_that_follows_the_mask_until_a_corner_moves() {
    use caustics_editor::document::Brush;
    let setup = Setup::new();
    // A ball whose shadow runs towards 20° (display convention) from its base.
    let sc = scenes::shadow_scene(480, 360, 200.0, 140.0, 50.0, 20.0, 160.0, 60.0, 0.3, 0.2);
    let path = setup.dir.path().join("shadowed.png");
    caustics::io::save_image(&path, &sc.image, &Default::default()).unwrap();
    let mut h = harness(setup.options());
    h.state_mut().open_path(&path).unwrap();
    h.step();
    h.step();
    h.state_mut()
        .doc
        .as_mut()
        .unwrap()
        .set_mask(sc.mask.clone());
    h.key_press(Key::Q);
    h.step();
    h.get_by_label("Find shadow").click();
    h.step();
    h.step();
    let quad = |h: &egui_kittest::Harness<'_, caustics_editor::app::EditorApp>| {
        h.state().doc.as_ref().unwrap().params.projection.quad
    };
    let draft = |h: &egui_kittest::Harness<'_, caustics_editor::app::EditorApp>| {
        h.state().doc.as_ref().unwrap().quad_is_draft()
    };
    let q = quad(&h).expect("a quad proposed");
    caustics::projection::validate_quad(&q).unwrap();
    assert!(draft(&h));
    // Edge 4-3 at the base, 1-2 towards 20°.
    let axis = [
        (q[0][0] + q[1][0] - q[2][0] - q[3][0]) / 2.0,
        (q[0][1] + q[1][1] - q[2][1] - q[3][1]) / 2.0,
    ];
    let angle = (-axis[1]).atan2(axis[0]).to_degrees();
    assert!((angle - 20.0).abs() < 15.0, "axis at {angle}°");
    assert!(h.query_by_label_contains("draft from the shadow").is_some());
    // The shadow it came from is kept for the overlay, and lies mostly in the true one.
    {
        let doc = h.state().doc.as_ref().unwrap();
        let m = doc.draft_shadow().expect("the draft's shadow");
        let (mut n, mut hit) = (0usize, 0usize);
        for y in 0..360 {
            for x in 0..480 {
                if m.contains(x, y) {
                    n += 1;
                    hit += sc.shadow[y * 480 + x] as usize;
                }
            }
        }
        assert!(n > 0 && hit as f64 >= 0.8 * n as f64, "{hit} of {n}");
    }
    // Undoable, and redo brings the draft back.
    h.state_mut().apply(Intent::Undo);
    h.step();
    assert_eq!(quad(&h), None);
    assert!(!draft(&h));
    h.state_mut().apply(Intent::Redo);
    h.step();
    assert_eq!(quad(&h), Some(q));
    assert!(draft(&h));
    // A stroke widening the object's foot: the draft follows the new mask.
    let stroke = |h: &mut egui_kittest::Harness<'_, caustics_editor::app::EditorApp>,
                  at: [f32; 2]| {
        let brush = Brush {
            radius: 25.0,
            hardness: 1.0,
            erase: false,
        };
        h.state_mut().apply(Edit::StrokeBegin { brush, at });
        h.state_mut().apply(Edit::StrokeTo([at[0] + 10.0, at[1]]));
        h.state_mut().apply(Edit::StrokeEnd);
        h.step();
    };
    stroke(&mut h, [150.0, 180.0]);
    let followed = quad(&h).expect("still a quad");
    assert_ne!(followed, q, "the draft follows the mask");
    assert!(draft(&h));
    caustics::projection::validate_quad(&followed).unwrap();
    // A corner moved by hand: no longer a draft, and the next stroke leaves it alone.
    let mut moved = followed;
    moved[0][0] += 12.0;
    h.state_mut().apply(Edit::SetQuad {
        quad: Some(moved),
        merge: None,
    });
    h.step();
    assert!(!draft(&h));
    assert!(h.state().doc.as_ref().unwrap().draft_shadow().is_none());
    stroke(&mut h, [260.0, 185.0]);
    assert_eq!(quad(&h), Some(moved));
}

#[test]
fn the_editor_survives_a_uniform_object_with_one_highlight_and_an_engine_refusal() {
    // Issue 10: this scene (a 1200² float EXR of a uniform disc with one pixel at 5000 and one
    // at 0) made the bilateral grid allocate terabytes: an abort no `catch_unwind` catches,
    // and the window died. Through the real worker it now computes, preview and refine;
    // then a padding the engine refuses is reported in the window, and in both cases the
    // document is what the edits made it and the window goes on drawing.
    let setup = Setup::new();
    let (img, mask) = scenes::highlight_disc(1200);
    let ip = setup.dir.path().join("disc.exr");
    caustics::io::save_image(&ip, &img, &Default::default()).unwrap();
    let mut h = harness(setup.options());
    h.state_mut().open_path(&ip).unwrap();
    wait_open(&mut h);
    h.state_mut().doc.as_mut().unwrap().set_mask(mask.clone());
    let quad = [
        [100.0, 1000.0],
        [1100.0, 1000.0],
        [1150.0, 1190.0],
        [50.0, 1190.0],
    ];
    h.state_mut().apply(Edit::SetQuad {
        quad: Some(quad),
        merge: None,
    });
    let t0 = std::time::Instant::now();
    loop {
        h.step();
        let s = h.state();
        if s.preview.kind == Some(JobKind::Refine) && s.preview.generation == s.sent_generation {
            break;
        }
        assert!(t0.elapsed() < LONG, "no full-resolution result in {LONG:?}");
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(
        h.state().preview.error.is_none(),
        "{:?}",
        h.state().preview.error.as_deref()
    );
    let unchanged = |h: &egui_kittest::Harness<'_, caustics_editor::app::EditorApp>,
                     params: &EditParams| {
        let doc = h.state().doc.as_ref().expect("the document is kept");
        assert_eq!(&doc.params, params);
        assert!(*doc.mask == mask, "the mask changed");
        assert_eq!(doc.size(), (1200, 1200));
    };
    let mut params = EditParams::default();
    params.projection.quad = Some(quad);
    unchanged(&h, &params);
    let maps = h.state().preview.maps.clone().unwrap();
    assert!(maps.depth.data.iter().all(|v| v.is_finite()));
    // A refusal: the largest wavelength (the whole object × 2.1³) padded 10 times over asks
    // for an FFT frame past the engine's bound. The window says so and keeps the document.
    params.filter.min_wavelength = 1.0;
    params.frame.pad = 10.0;
    h.state_mut().apply(Edit::SetParams {
        params: Box::new(params.clone()),
        merge: None,
    });
    let t0 = std::time::Instant::now();
    let err = loop {
        h.step();
        if let Some(e) = h.state().preview.error.clone() {
            if h.state().is_settled() {
                break e;
            }
        }
        assert!(t0.elapsed() < LONG, "no error reported in {LONG:?}");
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(err.contains("pad") && err.contains("FFT samples"), "{err}");
    for _ in 0..3 {
        h.step();
    }
    assert!(
        h.query_all_by_label_contains("FFT samples")
            .next()
            .is_some(),
        "the error is shown in the window"
    );
    assert!(
        h.query_all_by_label("File").next().is_some(),
        "the window draws"
    );
    unchanged(&h, &params);
    // Undo brings the computable edit back, and it computes again.
    h.state_mut().apply(Intent::Undo);
    settle(&mut h, LONG);
    assert!(h.state().preview.error.is_none());
    params.filter.min_wavelength = EditParams::default().filter.min_wavelength;
    params.frame.pad = EditParams::default().frame.pad;
    unchanged(&h, &params);
}
