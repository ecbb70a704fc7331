//! The Glass panel, driven by mouse through egui_kittest: the object painted, a quad
//! placed, "make it glass" clicked; the preview holds the glass and its rebuilt background,
//! the "Background" view asks for the reconstruction even with the glass off, the switch
//! is one undo step, and the export is the engine's render with glass.

mod common;

use caustics_editor::state::ViewMode;
use common::*;
use egui::{Key, Modifiers};
use egui_kittest::kittest::Queryable;
use std::time::Duration;

const LONG: Duration = Duration::from_secs(120);

#[test]
fn the_glass_panel_makes_the_object_glass_in_the_preview_and_the_export() {
    let setup = Setup::new();
    let mut h = painted_with_quad(&setup, LONG);
    assert!(
        h.state().preview.glass.is_empty(),
        "no glass before it is asked for"
    );
    let undo_before = h.state().doc.as_ref().unwrap().undo_len();
    let ior_nodes = h.query_all_by_label("index of refraction").count();
    assert_eq!(
        h.query_all_by_label("frosting").count(),
        0,
        "the glass's controls wait for it"
    );

    // One click: the object is glass, as one undoable edit.
    press_button(&mut h, "make it glass");
    {
        let doc = h.state().doc.as_ref().unwrap();
        assert!(doc.params.glass.enabled);
        assert!(doc.is_dirty());
        assert_eq!(doc.undo_len(), undo_before + 1);
    }
    // Its controls appear under the switch (the index is the caustic's too: its slider is
    // in both sections).
    assert_eq!(
        h.query_all_by_label("index of refraction").count(),
        2 * ior_nodes
    );
    assert!(h.query_all_by_label("frosting").count() > 0);
    assert!(h.query_all_by_label("highlights kept").count() > 0);
    settle(&mut h, LONG);
    {
        let app = h.state();
        assert!(app.preview.error.is_none(), "{:?}", app.preview.error);
        assert_eq!(app.preview.glass.len(), 1, "the selected layer's glass");
        let g = &app.preview.glass[0].1;
        let b = app.preview.background.as_ref().expect("its background");
        assert_eq!((b.frame, b.factor), (g.frame, g.factor));
        // The glass is not the opaque object: the sphere's bright centre became what lies
        // behind it (the floor, about 0.3), seen through glass.
        let (gw, gh) = (g.glass.width, g.glass.height);
        let centre = g.glass.rgb[gh / 2 * gw + gw / 2];
        assert!(centre[1] < 0.7, "{centre:?}");
    }

    // Undo: the opaque object again, and no glass in the preview.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.step();
    assert!(!h.state().doc.as_ref().unwrap().params.glass.enabled);
    settle(&mut h, LONG);
    assert!(h.state().preview.glass.is_empty());

    // The "Background" view, chosen in the View menu, rebuilds the hole with the
    // glass off.
    assert!(h.state().preview.background.is_none());
    // The menu bar's "View" (the side panel has a "View" heading too).
    let button = egui::accesskit::Role::Button;
    h.get_by_role_and_label(button, "View").hover();
    h.step();
    h.get_by_role_and_label(button, "View").click();
    h.step();
    h.step();
    press_button(&mut h, "Background");
    assert_eq!(h.state().ui_state.view, ViewMode::Background);
    settle(&mut h, LONG);
    {
        let b = h
            .state()
            .preview
            .background
            .as_ref()
            .expect("the background view's");
        let (bw, bh) = (b.background.width, b.background.height);
        let centre = b.background.filled[bh / 2 * bw + bw / 2];
        assert!(
            (centre[1] - 0.3).abs() < 0.15,
            "the floor behind: {centre:?}"
        );
    }

    // Redo, then export: the engine's render of the glass layer, bit for bit.
    h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
    h.step();
    assert!(h.state().doc.as_ref().unwrap().params.glass.enabled);
    let out = setup.dir.path().join("glass.exr");
    setup.answer(Some(out.clone()));
    h.key_press_modifiers(Modifiers::COMMAND, Key::E);
    h.step();
    wait_dialog(&mut h);
    wait_export(&mut h, LONG);
    let (exported, _) = caustics::io::load_image(&out).unwrap();
    let doc = h.state().doc.as_ref().unwrap();
    let r = engine_render(doc);
    assert!(r.glass_base.is_some(), "the export has glass");
    assert!(
        bits(&exported) == bits(&r.image),
        "the export is not the engine's render"
    );
    // Inside the object the export is not the photo any more.
    let (cx, cy) = (C.0 as usize, C.1 as usize);
    assert!((exported.get(cx, cy)[1] - doc.image.get(cx, cy)[1]).abs() > 0.1);
}

#[test]
fn the_body_pose_is_chosen_in_shape_and_light_as_one_undo_step() {
    let setup = Setup::new();
    let mut h = open_scene(&setup);
    paint_sphere(&mut h, 60.0);
    press_button(&mut h, "make it glass");
    assert!(h.state().doc.as_ref().unwrap().params.glass.enabled);
    assert_eq!(h.query_all_by_label("lying").count(), 0, "the choice waits");
    press_button(&mut h, "Shape and light");
    // Once the preview's glass is made, "auto" says what it chose: the round object of the
    // scene stands.
    settle(&mut h, LONG);
    assert_eq!(h.state().preview.glass.len(), 1);
    assert!(!h.state().preview.glass[0].1.lying);
    assert_eq!(h.query_all_by_label("standing").count(), 1);
    let undo_before = h.state().doc.as_ref().unwrap().undo_len();
    // The combo box shows the pose in force; a click opens its choices.
    assert_eq!(
        h.state().doc.as_ref().unwrap().params.glass.body,
        caustics::glass::BodyPose::Auto
    );
    let combo = || egui_kittest::kittest::by().value("auto");
    h.get(combo()).hover();
    h.step();
    h.get(combo()).click();
    h.step();
    h.step();
    press_button(&mut h, "lying");
    let doc = h.state().doc.as_ref().unwrap();
    assert_eq!(doc.params.glass.body, caustics::glass::BodyPose::Lying);
    assert_eq!(doc.undo_len(), undo_before + 1);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.step();
    assert_eq!(
        h.state().doc.as_ref().unwrap().params.glass.body,
        caustics::glass::BodyPose::Auto
    );
}
