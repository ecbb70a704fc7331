//! egui_kittest tests that drive the real app state on the canvas: strokes with pointer
//! events, the quad by clicks and drags, zoom and pan, tool shortcuts, the draft quad.
//! The worker's tests are in `editor_worker.rs`, the files' in `editor_files.rs`.

mod common;
#[path = "../../tests/common/scenes.rs"]
mod scenes;

use caustics_editor::document::Edit;
use caustics_editor::intent::Intent;
use caustics_editor::state::Tool;
use common::*;
use egui::{Key, Modifiers};
use egui_kittest::kittest::Queryable;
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
fn grow_and_shrink_move_the_masks_edge_a_pixel_a_click_each_one_undo_step() {
    // The sphere's mask, its bounding box known; "Grow 1 px" clicked three times takes in
    // three more pixels all round (the edge a painted mask misses), "Shrink 1 px" gives one
    // back, and each click is an undo step that gives the mask back exactly.
    let setup = Setup::new();
    let mut h = open_scene(&setup);
    h.state_mut().doc.as_mut().unwrap().set_mask(sphere_mask());
    h.step();
    let m0 = (*h.state().doc.as_ref().unwrap().mask).clone();
    let b0 = caustics::raster::bounding_box(&m0, 0.0).unwrap();
    let undo0 = h.state().doc.as_ref().unwrap().undo_len();
    for _ in 0..3 {
        press_button(&mut h, "Grow 1 px");
    }
    let grown = (*h.state().doc.as_ref().unwrap().mask).clone();
    assert_eq!(
        caustics::raster::bounding_box(&grown, 0.0),
        Some(b0.expand(3))
    );
    assert!(grown.sum() > m0.sum());
    let doc = h.state().doc.as_ref().unwrap();
    assert_eq!(doc.undo_len(), undo0 + 3);
    assert!(doc.is_dirty());
    press_button(&mut h, "Shrink 1 px");
    let shrunk = (*h.state().doc.as_ref().unwrap().mask).clone();
    assert_eq!(
        caustics::raster::bounding_box(&shrunk, 0.0),
        Some(b0.expand(2))
    );
    for _ in 0..4 {
        h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
        h.step();
    }
    assert_eq!(h.state().doc.as_ref().unwrap().mask.data, m0.data);
    // The Edit menu does the same.
    let button = egui::accesskit::Role::Button;
    h.get_by_role_and_label(button, "Edit").hover();
    h.step();
    h.get_by_role_and_label(button, "Edit").click();
    h.step();
    h.step();
    press_button(&mut h, "Grow mask 1 px");
    assert_eq!(
        caustics::raster::bounding_box(&h.state().doc.as_ref().unwrap().mask, 0.0),
        Some(b0.expand(1))
    );
}
