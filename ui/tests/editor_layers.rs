//! Caustic layers in the editor, driven by mouse and keyboard through egui_kittest: two
//! layers built by strokes and four clicks each, saved, reopened and exported.

mod common;

use caustics::project::Project;
use caustics_editor::app::EditorApp;
use caustics_editor::state::Tool;
use common::*;
use egui::{Key, Modifiers};
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use std::sync::Arc;
use std::time::Duration;

const LONG: Duration = Duration::from_secs(120);

/// The quad tool, then four clicks at `corners`.
fn place_quad(h: &mut Harness<'_, EditorApp>, corners: [[f32; 2]; 4]) {
    h.key_press(Key::Q);
    h.step();
    for c in corners {
        let p = screen(h, c);
        click(h, p);
    }
}

#[test]
fn two_layers_built_by_mouse_are_saved_reopened_and_exported() {
    let setup = Setup::new();
    let mut h = open_scene(&setup);
    h.state_mut().ui_state.brush.radius = 40.0;
    h.state_mut().ui_state.brush.hardness = 1.0;
    // Layer 1: the sphere.
    h.key_press(Key::B);
    h.step();
    assert_eq!(h.state().ui_state.tool, Tool::Brush);
    stroke(&mut h, [120.0, 150.0], [220.0, 190.0]);
    let q1 = [
        [250.0, 200.0],
        [470.0, 210.0],
        [460.0, 350.0],
        [230.0, 340.0],
    ];
    place_quad(&mut h, q1);
    // Layer 2, added from the layers list: another object, another quad.
    press_button(&mut h, "Add");
    {
        let doc = h.state().doc.as_ref().unwrap();
        assert_eq!((doc.layer_count(), doc.selected_layer()), (2, 1));
        assert_eq!(
            doc.mask.sum(),
            0.0,
            "the new layer starts with an empty mask"
        );
        assert!(doc.params.projection.quad.is_none());
    }
    h.key_press(Key::B);
    h.step();
    stroke(&mut h, [380.0, 80.0], [420.0, 110.0]);
    let q2 = [[300.0, 40.0], [470.0, 60.0], [465.0, 170.0], [290.0, 150.0]];
    place_quad(&mut h, q2);
    settle(&mut h, LONG);
    {
        let app = h.state();
        let doc = app.doc.as_ref().unwrap();
        let (l0, l1) = (doc.layer(0), doc.layer(1));
        assert!(l0.mask.get(170, 170) > 0.99 && l0.mask.get(400, 95) == 0.0);
        assert!(l1.mask.get(400, 95) > 0.99 && l1.mask.get(170, 170) == 0.0);
        assert_eq!(l0.params.projection.quad.unwrap()[0], [250.0, 200.0]);
        assert_eq!(l1.params.projection.quad.unwrap()[0], [300.0, 40.0]);
        // The preview holds both layers' maps for the GPU.
        assert_eq!(app.preview.layers.len(), 2, "{:?}", app.preview.error);
    }
    // Undo the second quad: layer 2 stays selected and loses its quad; redo brings it back.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.step();
    assert!(h
        .state()
        .doc
        .as_ref()
        .unwrap()
        .params
        .projection
        .quad
        .is_none());
    h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
    h.step();
    assert!(h
        .state()
        .doc
        .as_ref()
        .unwrap()
        .params
        .projection
        .quad
        .is_some());
    // Alt+] / Alt+[ select the layer above / below like image editors do (the list shows
    // layer 1 on top).
    h.key_press_modifiers(Modifiers::ALT, Key::CloseBracket);
    h.step();
    assert_eq!(h.state().doc.as_ref().unwrap().selected_layer(), 0);
    h.key_press_modifiers(Modifiers::ALT, Key::OpenBracket);
    h.step();
    assert_eq!(h.state().doc.as_ref().unwrap().selected_layer(), 1);
    // Save (Ctrl+S asks where), close, reopen.
    let proj = setup.dir.path().join("two.caustics");
    setup.answer(Some(proj.clone()));
    h.key_press_modifiers(Modifiers::COMMAND, Key::S);
    h.step();
    wait_dialog(&mut h);
    let saved = Project::load(&proj).unwrap();
    assert_eq!(saved.layers.len(), 2);
    assert_eq!(
        saved.layers[1].mask,
        setup.dir.path().join("two.layer2.mask.png")
    );
    assert!(saved.layers[1].mask.exists() && saved.layers[0].mask.exists());
    h.state_mut().open_path(&proj).unwrap();
    wait_open(&mut h);
    {
        let doc = h.state().doc.as_ref().unwrap();
        assert_eq!(doc.layer_count(), 2);
        assert_eq!(doc.layer_name(1), "Layer 2");
        assert!(doc.layer(1).mask.get(400, 95) > 0.99);
        assert_eq!(
            doc.layer(1).params.projection.quad.unwrap()[0],
            [300.0, 40.0]
        );
        assert!(!doc.is_dirty());
    }
    // Export (Ctrl+E asks where): every layer's light, as the engine renders the project.
    let out = setup.dir.path().join("two.exr");
    setup.answer(Some(out.clone()));
    h.key_press_modifiers(Modifiers::COMMAND, Key::E);
    h.step();
    wait_dialog(&mut h);
    wait_export(&mut h, LONG);
    let (exported, _) = caustics::io::load_image(&out).unwrap();
    let doc = h.state().doc.as_ref().unwrap();
    let r = engine_render(doc);
    assert!(
        bits(&exported) == bits(&r.image),
        "the export is not the engine's render"
    );
    // Both layers added light where only their own quad lies.
    let src: &Arc<caustics::Image> = &doc.image;
    let lit = |x: usize, y: usize| exported.get(x, y)[1] - src.get(x, y)[1];
    let light = r.caustic.as_ref().unwrap();
    assert!(light.pixels.iter().any(|p| p[1] > 0.0));
    let (mut in1, mut in2) = (0, 0);
    for y in 0..H {
        for x in 0..W {
            if lit(x, y) > 1e-4 {
                if y > 180 {
                    in1 += 1;
                } else if y < 170 && x > 290 {
                    in2 += 1;
                }
            }
        }
    }
    assert!(
        in1 > 100 && in2 > 100,
        "lit pixels: layer 1 {in1}, layer 2 {in2}"
    );
}

#[test]
fn hiding_a_layer_leaves_its_light_out_and_a_preset_is_one_click() {
    let setup = Setup::new();
    let mut h = open_scene(&setup);
    h.state_mut().doc.as_mut().unwrap().set_mask(sphere_mask());
    h.state_mut().doc.as_mut().unwrap().params.projection.quad = Some(QUAD);
    // One click on a Table 1 look sets the maps (one undo step).
    h.get_by_label("Looks").click();
    h.step();
    let steps = h.state().doc.as_ref().unwrap().undo_len();
    h.get_by_label("Petals and ripples").click();
    h.step();
    {
        let doc = h.state().doc.as_ref().unwrap();
        assert_eq!(doc.undo_len(), steps + 1);
        let ds: Vec<u32> = doc.params.enabled_maps().map(|(_, m)| m.d).collect();
        assert_eq!(ds, [4, 20]);
    }
    // Saved as the artist's own look, it is there in the next session.
    h.state_mut()
        .apply(caustics_editor::intent::Intent::SavePreset("Mine".into()));
    h.step();
    drop(h);
    let mut h = open_scene(&setup);
    h.get_by_label("Looks").click();
    h.step();
    h.get_by_label("Mine").click();
    h.step();
    let ds: Vec<u32> = h
        .state()
        .doc
        .as_ref()
        .unwrap()
        .params
        .enabled_maps()
        .map(|(_, m)| m.d)
        .collect();
    assert_eq!(ds, [4, 20]);
    // The eye: a hidden layer is one undo step and drops out of the preview's layers.
    h.state_mut().doc.as_mut().unwrap().set_mask(sphere_mask());
    h.state_mut().doc.as_mut().unwrap().params.projection.quad = Some(QUAD);
    h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::N);
    h.step();
    assert_eq!(h.state().doc.as_ref().unwrap().layer_count(), 2);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Delete);
    h.step();
    assert_eq!(h.state().doc.as_ref().unwrap().layer_count(), 1);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.step();
    assert_eq!(h.state().doc.as_ref().unwrap().layer_count(), 2);
    settle(&mut h, LONG);
    h.state_mut()
        .apply(caustics_editor::document::Edit::SetLayerVisible {
            index: 0,
            visible: false,
        });
    h.step();
    settle(&mut h, LONG);
    assert!(h.state().preview.layers.is_empty());
}

#[test]
fn more_visible_layers_than_the_live_preview_holds_are_said_so() {
    let setup = Setup::new();
    let mut h = open_scene(&setup);
    let note = "The live preview shows";
    for _ in 0..3 {
        press_button(&mut h, "Add");
    }
    assert_eq!(h.state().doc.as_ref().unwrap().layer_count(), 4);
    assert!(h.query_by_label_contains(note).is_none(), "four fit");
    press_button(&mut h, "Add");
    assert_eq!(h.state().doc.as_ref().unwrap().layer_count(), 5);
    h.get_by_label_contains("shows 4 of the 5 visible layers");
}
