//! egui_kittest tests of the editor and its worker thread: jobs sent by sliders, stale
//! results discarded, previews refined, rapid changes coalesced, panics and refusals
//! survived.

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
use caustics_editor::worker::{Engine, JobKind};
use common::*;
use egui_kittest::kittest::Queryable;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

const LONG: Duration = Duration::from_secs(120);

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
