//! A soak test: a scripted editor session on a 12 MP photo, driven by mouse and keyboard
//! through egui_kittest, in a loop: brush strokes, a quad corner dragged, a slider swept,
//! undo and redo, a save and an export. Resident memory is sampled all along.
//!
//! It checks that no request goes unanswered (each cycle ends with the newest request's
//! result shown and no error), that memory after the warm-up does not grow past
//! [`GROWTH_BOUND_MIB`], and that the last export is bit for bit what `caustics render
//! --project` makes of the saved project.
//!
//! In the test run it lasts [`DEFAULT_SECONDS`]; the long soak is
//! `SOAK_SECONDS=600 cargo test --release -p caustics-editor --test soak -- --nocapture`.

mod common;

use caustics::raster::Image;
use caustics_editor::app::EditorApp;
use caustics_editor::state::Tool;
use common::*;
use egui::{Key, Modifiers};
use egui_kittest::Harness;
use std::path::Path;
use std::time::{Duration, Instant};

/// The soak's length inside the test run, seconds (`SOAK_SECONDS` overrides it).
const DEFAULT_SECONDS: u64 = 60;
/// Resident memory apart from the undo history (which has a budget of its own,
/// `HISTORY_BUDGET`, and fills as the session goes) may rise by at most this much past its
/// level at the end of the warm-up (half the run, at most a minute): room for the
/// allocator's per-thread arenas and egui's caches; one 12 MP float image (183 MiB) leaked
/// per cycle would pass it within two cycles.
const GROWTH_BOUND_MIB: f64 = 192.0;

const W12: usize = 4000;
const H12: usize = 3000;
const CENTRE: (f32, f32) = (1500.0, 1300.0);
const RADIUS: f32 = 600.0;
const QUAD12: [[f32; 2]; 4] = [
    [2150.0, 1500.0],
    [3500.0, 1600.0],
    [3400.0, 2700.0],
    [1900.0, 2550.0],
];
const LONG: Duration = Duration::from_secs(300);

/// Resident memory of this process, MiB (Linux; 0 elsewhere).
fn resident_mib() -> f64 {
    let Ok(s) = std::fs::read_to_string("/proc/self/statm") else {
        return 0.0;
    };
    let pages: f64 = s
        .split_whitespace()
        .nth(1)
        .and_then(|v| v.parse().ok())
        .unwrap_or(0.0);
    pages * 4096.0 / (1024.0 * 1024.0)
}

/// A shaded sphere on a floor, 12 MP, as an 8-bit PNG.
fn write_photo(dir: &Path) -> std::path::PathBuf {
    let img = Image::from_fn(W12, H12, |x, y| {
        let dx = (x as f32 + 0.5 - CENTRE.0) / RADIUS;
        let dy = (y as f32 + 0.5 - CENTRE.1) / RADIUS;
        let r2 = dx * dx + dy * dy;
        if r2 < 1.0 {
            let v = 0.1 + 0.8 * (1.0 - r2).sqrt();
            [v * 0.9, v, v * 0.95, 1.0]
        } else {
            let t = 0.25 + 0.1 * (y as f32 / H12 as f32) + 0.03 * ((x / 97 + y / 61) % 2) as f32;
            [t, t * 0.85, t * 0.7, 1.0]
        }
    });
    let p = dir.join("photo12.png");
    caustics::io::save_image(&p, &img, &Default::default()).unwrap();
    p
}

fn image_drag(h: &mut Harness<'_, EditorApp>, a: [f32; 2], b: [f32; 2]) {
    let (a, b) = (screen(h, a), screen(h, b));
    drag(h, a, b);
}

/// Every request answered: the newest result shown, no error.
fn answered(h: &mut Harness<'_, EditorApp>, what: &str) {
    settle(h, LONG);
    let app = h.state();
    assert!(
        app.preview.error.is_none(),
        "{what}: {:?}",
        app.preview.error
    );
    assert!(app.preview.maps.is_some(), "{what}: no maps shown");
}

#[test]
fn a_long_editing_session_on_12_mp_keeps_memory_flat_and_exports_what_the_cli_renders() {
    let seconds = std::env::var("SOAK_SECONDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(DEFAULT_SECONDS);
    let setup = Setup::new();
    let photo = write_photo(setup.dir.path());
    let mut h = harness(setup.options());
    h.state_mut().open_path(&photo).unwrap();
    wait_open(&mut h);
    h.state_mut().ui_state.brush.radius = 260.0;
    h.state_mut().ui_state.brush.hardness = 1.0;
    // The object and the quad, once.
    h.key_press(Key::B);
    h.step();
    for dy in [-350.0, 0.0, 350.0] {
        let y = CENTRE.1 + dy;
        image_drag(&mut h, [CENTRE.0 - 450.0, y], [CENTRE.0 + 450.0, y]);
    }
    h.key_press(Key::Q);
    h.step();
    for c in QUAD12 {
        let p = screen(&h, c);
        click(&mut h, p);
    }
    answered(&mut h, "first preview");
    let proj = setup.dir.path().join("soak.caustics");
    setup.answer(Some(proj.clone()));
    h.key_press_modifiers(Modifiers::COMMAND, Key::S);
    h.step();
    wait_dialog(&mut h);
    assert!(proj.exists());

    let t0 = Instant::now();
    let total = Duration::from_secs(seconds);
    let warmup = (total / 2).min(Duration::from_secs(60));
    let mut base: Option<f64> = None;
    let mut samples: Vec<(f64, f64)> = Vec::new();
    let mut cycle = 0usize;
    let out = setup.dir.path().join("soak.exr");
    while t0.elapsed() < total || cycle < 2 {
        cycle += 1;
        // A stroke of the brush at the object's rim, and one of the eraser back.
        h.key_press(Key::B);
        h.step();
        let y = CENTRE.1 - 200.0 + (cycle % 5) as f32 * 80.0;
        image_drag(&mut h, [CENTRE.0 + 450.0, y], [CENTRE.0 + 650.0, y + 40.0]);
        h.key_press(Key::E);
        h.step();
        image_drag(&mut h, [CENTRE.0 + 620.0, y], [CENTRE.0 + 700.0, y + 40.0]);
        // A corner of the quad dragged out and most of the way back.
        h.key_press(Key::Q);
        h.step();
        assert_eq!(h.state().ui_state.tool, Tool::Quad);
        let c = QUAD12[2];
        let off = if cycle.is_multiple_of(2) {
            120.0
        } else {
            -120.0
        };
        image_drag(&mut h, c, [c[0] + off, c[1] + off * 0.5]);
        image_drag(&mut h, [c[0] + off, c[1] + off * 0.5], [c[0] + 10.0, c[1]]);
        // A slider swept.
        sweep(&mut h, "strength", 0.2, 0.8);
        sweep(&mut h, "focus", 0.9, 0.5 + 0.05 * (cycle % 4) as f32);
        answered(&mut h, "after the edits");
        // Undo the sweep and redo it.
        h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
        h.step();
        h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
        h.step();
        answered(&mut h, "after undo and redo");
        // Save in place, then export (the dialog asks where).
        h.key_press_modifiers(Modifiers::COMMAND, Key::S);
        h.step();
        h.step();
        assert!(!h.state().doc.as_ref().unwrap().is_dirty(), "saved");
        setup.answer(Some(out.clone()));
        h.key_press_modifiers(Modifiers::COMMAND, Key::E);
        h.step();
        wait_dialog(&mut h);
        wait_export(&mut h, LONG);
        let t = t0.elapsed().as_secs_f64();
        let history = h.state().doc.as_ref().unwrap().history_bytes() as f64 / (1 << 20) as f64;
        let rss = resident_mib() - history;
        samples.push((t, rss));
        if base.is_none() && t0.elapsed() >= warmup {
            base = Some(rss);
        }
        eprintln!(
            "cycle {cycle}: {t:.0} s, resident {rss:.0} MiB besides the history's {history:.0} MiB"
        );
    }
    let base = base.unwrap_or(samples[0].1);
    let peak_after = samples
        .iter()
        .filter(|(t, _)| *t >= warmup.as_secs_f64())
        .map(|s| s.1)
        .fold(base, f64::max);
    eprintln!(
        "{cycle} cycles in {:.0} s; resident (besides the history) after the warm-up \
         {base:.0} MiB, peak after it {peak_after:.0} MiB (growth {:.0} MiB, bound \
         {GROWTH_BOUND_MIB})",
        t0.elapsed().as_secs_f64(),
        peak_after - base
    );
    assert!(
        peak_after - base <= GROWTH_BOUND_MIB,
        "resident memory grew by {:.0} MiB after the warm-up: {samples:?}",
        peak_after - base
    );
    // The last export is what the command line makes of the saved project.
    let cli = setup.dir.path().join("cli.exr");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_caustics"))
        .args(["render", "--project"])
        .arg(&proj)
        .arg("-o")
        .arg(&cli)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (a, _) = caustics::io::load_image(&out).unwrap();
    let (b, _) = caustics::io::load_image(&cli).unwrap();
    let (mut n, mut worst) = (0usize, 0.0f32);
    for (x, y) in a.pixels.iter().flatten().zip(b.pixels.iter().flatten()) {
        if x.to_bits() != y.to_bits() {
            n += 1;
            worst = worst.max((x - y).abs());
        }
    }
    assert!(
        n == 0,
        "the editor's last export is not the CLI's render of the saved project: {n} samples \
         differ, by up to {worst}"
    );
}
