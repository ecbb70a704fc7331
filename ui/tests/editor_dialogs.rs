//! The UI thread never waits on a file dialog: a scripted dialog that takes as long as the
//! test wants (a user browsing folders) is open while the window keeps drawing, takes
//! strokes and parameter changes, and the worker keeps answering; its answer is carried out
//! when it comes.

mod common;

use caustics_editor::app::AppOptions;
use caustics_editor::dialogs::FileDialogs;
use caustics_editor::state::Tool;
use common::*;
use egui::{Key, Modifiers};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Dialogs that block until the test sends the answer: each call reports that it is open,
/// then waits on the channel.
struct SlowDialogs {
    opened: Sender<&'static str>,
    answers: Arc<Mutex<Receiver<Option<PathBuf>>>>,
}

impl SlowDialogs {
    fn wait(&mut self, what: &'static str) -> Option<PathBuf> {
        self.opened.send(what).unwrap();
        self.answers
            .lock()
            .unwrap()
            .recv_timeout(Duration::from_secs(120))
            .ok()
            .flatten()
    }
}

impl FileDialogs for SlowDialogs {
    fn open(&mut self) -> Option<PathBuf> {
        self.wait("open")
    }
    fn save_project(&mut self, _: &Path) -> Option<PathBuf> {
        self.wait("save")
    }
    fn export(&mut self, _: &Path) -> Option<PathBuf> {
        self.wait("export")
    }
    fn locate(&mut self, _: &Path) -> Option<PathBuf> {
        self.wait("locate")
    }
}

#[test]
fn the_window_keeps_drawing_and_editing_while_a_dialog_is_open() {
    let setup = Setup::new();
    let (opened_tx, opened) = channel();
    let (answer, answers) = channel();
    let opts = AppOptions {
        dialogs: Box::new(SlowDialogs {
            opened: opened_tx,
            answers: Arc::new(Mutex::new(answers)),
        }),
        ..setup.options()
    };
    let (img, _) = write_scene(setup.dir.path());
    let mut h = harness(opts);
    h.state_mut().open_path(&img).unwrap();
    wait_open(&mut h);
    h.state_mut().ui_state.brush.radius = 40.0;
    h.state_mut().ui_state.brush.hardness = 1.0;

    // Ctrl+S on an unsaved document asks where: the dialog opens on its helper thread.
    h.key_press_modifiers(Modifiers::COMMAND, Key::S);
    h.step();
    assert_eq!(
        opened.recv_timeout(Duration::from_secs(10)).unwrap(),
        "save"
    );
    assert!(h.state().dialog_pending());

    // Meanwhile: frames keep coming, a stroke is painted and a quad placed, and the worker's
    // preview of them arrives, all with the dialog open.
    let t0 = Instant::now();
    let mut frames = 0;
    while t0.elapsed() < Duration::from_millis(300) {
        h.step();
        frames += 1;
    }
    assert!(
        frames > 10,
        "only {frames} frames in 300 ms with a dialog open"
    );
    h.key_press(Key::B);
    h.step();
    assert_eq!(h.state().ui_state.tool, Tool::Brush);
    stroke(&mut h, [120.0, 150.0], [220.0, 190.0]);
    h.key_press(Key::Q);
    h.step();
    for c in QUAD {
        let p = screen(&h, [c[0] as f32, c[1] as f32]);
        click(&mut h, p);
    }
    settle(&mut h, Duration::from_secs(120));
    {
        let app = h.state();
        assert!(app.dialog_pending(), "the dialog is still open");
        let doc = app.doc.as_ref().unwrap();
        assert!(doc.mask.get(170, 170) > 0.99, "the stroke was painted");
        assert!(doc.params.projection.quad.is_some(), "the quad was placed");
        assert!(app.preview.maps.is_some(), "the worker answered");
        assert!(app.preview.error.is_none(), "{:?}", app.preview.error);
    }

    // A second dialog is not stacked on the first: Ctrl+E now asks nothing.
    h.key_press_modifiers(Modifiers::COMMAND, Key::E);
    h.step();
    h.step();
    assert!(opened.try_recv().is_err(), "a second dialog was opened");

    // The answer comes: the project is saved with everything done meanwhile.
    let proj = setup.dir.path().join("slow.caustics");
    answer.send(Some(proj.clone())).unwrap();
    wait_dialog(&mut h);
    let saved = caustics::project::Project::load(&proj).unwrap();
    assert!(saved.layers[0].params.projection.quad.is_some());
    assert!(!h.state().doc.as_ref().unwrap().is_dirty());
}
