//! Shared helpers: a small synthetic scene on disk and a harness over the real app.
#![allow(dead_code)]

use caustics::control::Control;
use caustics::pipeline::{Inputs, LayerEdit, LayeredPipeline, LayeredRender};
use caustics::raster::{Image, Plane};
use caustics_editor::app::{AppOptions, EditorApp};
use caustics_editor::dialogs::FileDialogs;
use egui_kittest::Harness;
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

pub const W: usize = 480;
pub const H: usize = 360;
/// The sphere: centre and radius (object size 2r = 260 px: a preview factor of 4 resolves it).
pub const C: (f32, f32) = (170.0, 170.0);
pub const R: f32 = 130.0;

pub fn sphere_image() -> Image {
    Image::from_fn(W, H, |x, y| {
        let dx = (x as f32 + 0.5 - C.0) / R;
        let dy = (y as f32 + 0.5 - C.1) / R;
        let r2 = dx * dx + dy * dy;
        if r2 < 1.0 {
            let z = (1.0 - r2).sqrt();
            let v = 0.1 + 0.8 * z;
            [v * 0.9, v, v * 0.95, 1.0]
        } else {
            let t = 0.25 + 0.1 * (y as f32 / H as f32);
            [t, t * 0.85, t * 0.7, 1.0]
        }
    })
}

pub fn sphere_mask() -> Plane {
    Plane::from_fn(W, H, |x, y| {
        let dx = x as f32 + 0.5 - C.0;
        let dy = y as f32 + 0.5 - C.1;
        ((dx * dx + dy * dy).sqrt() < R) as u8 as f32
    })
}

pub const QUAD: [[f64; 2]; 4] = [
    [250.0, 200.0],
    [470.0, 210.0],
    [460.0, 350.0],
    [230.0, 340.0],
];

/// scene.png and mask.png in `dir`.
pub fn write_scene(dir: &Path) -> (PathBuf, PathBuf) {
    let img = dir.join("scene.png");
    let mask = dir.join("mask.png");
    caustics::io::save_image(&img, &sphere_image(), &Default::default()).unwrap();
    caustics::io::save_mask_png(&mask, &sphere_mask()).unwrap();
    (img, mask)
}

/// File dialogs that answer from a script the test fills: each dialog pops the next answer
/// (`None`: cancelled), as the user would have picked it.
#[derive(Clone, Default)]
pub struct ScriptedDialogs {
    answers: Arc<Mutex<VecDeque<Option<PathBuf>>>>,
}

impl ScriptedDialogs {
    fn next(&mut self) -> Option<PathBuf> {
        self.answers.lock().unwrap().pop_front().flatten()
    }
}

impl FileDialogs for ScriptedDialogs {
    fn open(&mut self) -> Option<PathBuf> {
        self.next()
    }
    fn save_project(&mut self, _: &Path) -> Option<PathBuf> {
        self.next()
    }
    fn export(&mut self, _: &Path) -> Option<PathBuf> {
        self.next()
    }
    fn locate(&mut self, _: &Path) -> Option<PathBuf> {
        self.next()
    }
}

pub struct Setup {
    pub dir: tempfile::TempDir,
    pub dialogs: ScriptedDialogs,
}

impl Setup {
    pub fn new() -> Setup {
        Setup {
            dir: tempfile::tempdir().unwrap(),
            dialogs: ScriptedDialogs::default(),
        }
    }

    pub fn options(&self) -> AppOptions {
        AppOptions {
            open: None,
            open_demo: false,
            dialogs: Box::new(self.dialogs.clone()),
            engine: None,
            state_dir: self.dir.path().join("state"),
            autosave_interval: Duration::from_secs(3600),
            check_recovery: false,
        }
    }

    pub fn answer(&self, p: Option<PathBuf>) {
        self.dialogs.answers.lock().unwrap().push_back(p);
    }
}

pub fn harness(opts: AppOptions) -> Harness<'static, EditorApp> {
    Harness::builder()
        .with_size(egui::vec2(1200.0, 800.0))
        .build_eframe(move |cc| EditorApp::new(cc, opts))
}

pub fn wgpu_harness(opts: AppOptions, size: egui::Vec2) -> Harness<'static, EditorApp> {
    Harness::builder()
        .with_size(size)
        .wgpu()
        .build_eframe(move |cc| EditorApp::new(cc, opts))
}

/// Steps until the newest request's result is shown and the worker is idle.
pub fn settle(h: &mut Harness<'_, EditorApp>, timeout: Duration) {
    let t0 = Instant::now();
    loop {
        h.step();
        if h.state().is_settled() && h.state().preview.kind.is_some() {
            h.step();
            return;
        }
        assert!(
            t0.elapsed() < timeout,
            "the worker did not settle in {timeout:?}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Steps until the open file dialog (run on its helper thread) has answered and the answer
/// was carried out.
pub fn wait_dialog(h: &mut Harness<'_, EditorApp>) {
    let t0 = Instant::now();
    while h.state().dialog_pending() {
        h.step();
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "the file dialog did not answer"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    h.step();
}

/// Steps until no file is being decoded in the background (opening, locating, recovering).
pub fn wait_open(h: &mut Harness<'_, EditorApp>) {
    let t0 = Instant::now();
    while h.state().is_opening() {
        h.step();
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the file did not finish loading"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    h.step();
}

/// Screen position of image point `p`.
pub fn screen(h: &Harness<'_, EditorApp>, p: [f32; 2]) -> egui::Pos2 {
    let app = h.state();
    app.canvas.view.to_screen(app.canvas.rect, p)
}

pub fn press(h: &Harness<'_, EditorApp>, pos: egui::Pos2, pressed: bool) {
    h.event(egui::Event::PointerButton {
        pos,
        button: egui::PointerButton::Primary,
        pressed,
        modifiers: egui::Modifiers::default(),
    });
}

pub fn move_to(h: &Harness<'_, EditorApp>, pos: egui::Pos2) {
    h.event(egui::Event::PointerMoved(pos));
}

/// A click (press and release at one place) over two frames.
pub fn click(h: &mut Harness<'_, EditorApp>, pos: egui::Pos2) {
    move_to(h, pos);
    h.step();
    press(h, pos, true);
    h.step();
    press(h, pos, false);
    h.step();
}

/// `harness.step()` on a fresh app, with the scene opened through the menu's code.
pub fn open_scene(setup: &Setup) -> Harness<'static, EditorApp> {
    let (img, _) = write_scene(setup.dir.path());
    let mut h = harness(setup.options());
    h.state_mut().open_path(&img).unwrap();
    h.step();
    h.step();
    h
}

/// The brush chosen (key B) with a hard tip of `radius`, and the object painted by three
/// horizontal strokes over the scene's sphere.
pub fn paint_sphere(h: &mut Harness<'_, EditorApp>, radius: f32) {
    h.state_mut().ui_state.brush.radius = radius;
    h.state_mut().ui_state.brush.hardness = 1.0;
    h.key_press(egui::Key::B);
    h.step();
    assert_eq!(h.state().ui_state.tool, caustics_editor::state::Tool::Brush);
    for y in [100.0, 170.0, 240.0] {
        stroke(h, [80.0, y], [260.0, y]);
    }
}

/// The scene opened, its sphere painted with a 60 px brush and [`QUAD`] clicked corner by
/// corner with the quad tool (key Q), then the worker's answers waited for (`timeout`).
pub fn painted_with_quad(setup: &Setup, timeout: Duration) -> Harness<'static, EditorApp> {
    let mut h = open_scene(setup);
    paint_sphere(&mut h, 60.0);
    h.key_press(egui::Key::Q);
    h.step();
    for c in QUAD {
        let p = screen(&h, [c[0] as f32, c[1] as f32]);
        click(&mut h, p);
    }
    settle(&mut h, timeout);
    h
}

/// A stroke of the brush from `a` to `b` (image pixels), by mouse.
pub fn stroke(h: &mut Harness<'_, EditorApp>, a: [f32; 2], b: [f32; 2]) {
    let (a, b) = (screen(h, a), screen(h, b));
    move_to(h, a);
    h.step();
    press(h, a, true);
    h.step();
    move_to(h, b);
    h.step();
    press(h, b, false);
    h.step();
}

/// A press at `a`, a drag to `b` in four moves, a release there.
pub fn drag(h: &mut Harness<'_, EditorApp>, a: egui::Pos2, b: egui::Pos2) {
    move_to(h, a);
    h.step();
    press(h, a, true);
    h.step();
    for k in 1..=4 {
        move_to(h, a + (b - a) * (k as f32 / 4.0));
        h.step();
    }
    press(h, b, false);
    h.step();
}

/// Sweeps the side panel's slider labelled `label` by mouse, from `from` to `to` of its
/// width.
pub fn sweep(h: &mut Harness<'_, EditorApp>, label: &str, from: f32, to: f32) {
    use egui_kittest::kittest::Queryable;
    let r = h
        .get_by_role_and_label(egui::accesskit::Role::Slider, label)
        .rect();
    let at = |f: f32| egui::pos2(r.left() + 4.0 + f * (r.width() - 8.0), r.center().y);
    drag(h, at(from), at(to));
}

/// A click on the widget labelled `label`, the pointer brought over it a frame before.
pub fn press_button(h: &mut Harness<'_, EditorApp>, label: &str) {
    use egui_kittest::kittest::Queryable;
    h.get_by_label(label).hover();
    h.step();
    h.get_by_label(label).click();
    h.step();
    h.step();
}

/// Steps until the running export has finished.
pub fn wait_export(h: &mut Harness<'_, EditorApp>, timeout: Duration) {
    let t0 = Instant::now();
    while h.state().exporting.is_some() {
        h.step();
        assert!(t0.elapsed() < timeout, "the export did not finish");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The engine's render of every layer of `doc`, as the editor's export must write it.
pub fn engine_render(doc: &caustics_editor::document::Document) -> LayeredRender {
    let layers = doc.layers();
    let inputs: Vec<Inputs> = layers
        .iter()
        .map(|l| Inputs::new(doc.image.clone(), None, l.mask.clone()).unwrap())
        .collect();
    let edits: Vec<LayerEdit> = layers
        .iter()
        .zip(&inputs)
        .map(|(l, inputs)| LayerEdit {
            id: l.id,
            visible: l.visible,
            inputs,
            params: &l.params,
        })
        .collect();
    LayeredPipeline::new()
        .render(&edits, None, true, &Control::default())
        .unwrap()
}

/// An image's samples as bits, to compare exactly.
pub fn bits(img: &Image) -> Vec<u32> {
    img.pixels.iter().flatten().map(|v| v.to_bits()).collect()
}
