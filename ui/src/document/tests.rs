use super::*;

fn doc() -> Document {
    Document::new(Image::new(200, 150), None)
}

#[test]
fn stroke_is_undone_by_a_patch_over_its_bbox() {
    let mut d = doc();
    d.apply(Edit::StrokeBegin {
        brush: Brush {
            radius: 5.0,
            hardness: 1.0,
            erase: false,
        },
        at: [20.0, 20.0],
    });
    d.apply(Edit::StrokeTo([100.0, 20.0]));
    d.apply(Edit::StrokeEnd);
    assert!(d.mask.get(60, 19) > 0.99, "interpolated between events");
    assert!(d.mask.get(60, 40) == 0.0);
    assert!(d.is_dirty());
    // The patch covers the stroke only: far less than the mask.
    assert!(d.history_bytes() < 200 * 150 * 4);
    d.undo();
    assert_eq!(d.mask.sum(), 0.0);
    assert!(!d.is_dirty());
    d.redo();
    assert!(d.mask.get(60, 19) > 0.99);
}

#[test]
fn slider_drags_merge_and_undo_restores() {
    let mut d = doc();
    for a in [0.6, 0.7, 0.8] {
        let mut p = d.params.clone();
        p.maps[0].alpha = a;
        d.apply(Edit::SetParams {
            params: Box::new(p),
            merge: Some("alpha1"),
        });
    }
    assert_eq!(d.undo_len(), 1);
    d.seal();
    let mut p = d.params.clone();
    p.maps[0].alpha = 0.9;
    d.apply(Edit::SetParams {
        params: Box::new(p),
        merge: Some("alpha1"),
    });
    assert_eq!(d.undo_len(), 2);
    d.undo();
    assert_eq!(d.params.maps[0].alpha, 0.8);
    d.undo();
    assert_eq!(d.params.maps[0].alpha, 0.5);
}

#[test]
fn maps_key_ignores_alpha_and_quad() {
    let mut d = doc();
    d.params.mode = caustics::lens::Mode::Paper;
    let k = d.maps_key();
    d.params.maps[0].alpha = 2.0;
    d.params.projection.quad = Some([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
    assert_eq!(d.maps_key(), k);
    d.params.maps[0].d = 7;
    assert_ne!(d.maps_key(), k);
}

#[test]
fn the_light_colour_is_an_input_of_a_glass_that_takes_it() {
    let mut d = doc();
    let k = d.maps_key();
    // Glass off: the light's colour is drawn by the GPU alone.
    d.params.composite.tint = [1.0, 0.8, 0.6];
    assert_eq!(d.maps_key(), k);
    d.params.glass.enabled = true;
    let k = d.maps_key();
    // Glass on, tint "same as the light": the glass's colour follows the light's.
    d.params.composite.tint = [0.6, 0.8, 1.0];
    assert_ne!(d.maps_key(), k);
    // A colour of its own: the light's colour is the GPU's again.
    d.params.glass.tint = Some([1.0, 0.5, 0.5]);
    let k = d.maps_key();
    d.params.composite.tint = [1.0, 1.0, 1.0];
    assert_eq!(d.maps_key(), k);
    // Every glass control is an input.
    for change in [
        |p: &mut caustics::edit::EditParams| p.glass.frost = 0.5,
        |p: &mut caustics::edit::EditParams| p.glass.highlights = 0.2,
        |p: &mut caustics::edit::EditParams| p.lens.ior = 1.33,
    ] {
        let k = d.maps_key();
        change(&mut d.params);
        assert_ne!(d.maps_key(), k);
    }
}

#[test]
fn in_the_focused_mode_the_quad_is_an_input_of_the_maps_and_strength_is_not() {
    let mut d = doc();
    d.params.mode = caustics::lens::Mode::Focused;
    let k = d.maps_key();
    d.params.lens.strength = 0.3;
    d.params.maps[0].alpha = 2.0;
    assert_eq!(d.maps_key(), k);
    d.params.projection.quad = Some([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
    assert_ne!(d.maps_key(), k);
    let k = d.maps_key();
    d.params.lens.focus = 0.2;
    assert_ne!(d.maps_key(), k);
}

fn painted(d: &mut Document, at: [f32; 2]) {
    d.apply(Edit::StrokeBegin {
        brush: Brush {
            radius: 6.0,
            hardness: 1.0,
            erase: false,
        },
        at,
    });
    d.apply(Edit::StrokeEnd);
}

#[test]
fn layers_keep_their_own_mask_and_params_and_every_list_change_undoes() {
    let mut d = doc();
    painted(&mut d, [30.0, 30.0]);
    d.params.maps[0].d = 7;
    assert!(d.apply(Edit::AddLayer));
    assert_eq!((d.layer_count(), d.selected_layer()), (2, 1));
    assert_eq!(d.layer_name(1), "Layer 2");
    // The new layer is empty and has the defaults; the first keeps its own.
    assert_eq!(d.mask.sum(), 0.0);
    assert_eq!(d.params, EditParams::default());
    painted(&mut d, [150.0, 100.0]);
    let l0 = d.layer(0);
    assert!(l0.mask.get(30, 30) > 0.99 && l0.mask.get(150, 100) == 0.0);
    assert_eq!(l0.params.maps[0].d, 7);
    // Undoing the second layer's stroke keeps the selection on it; undoing the first
    // layer's stroke (after the list change) selects the first layer.
    d.undo();
    assert_eq!(d.mask.sum(), 0.0);
    assert_eq!(d.selected_layer(), 1);
    d.undo();
    assert_eq!(d.layer_count(), 1, "the added layer is undone");
    d.undo();
    assert_eq!(d.mask.sum(), 0.0, "the first layer's stroke is undone");
    d.redo();
    d.redo();
    assert_eq!((d.layer_count(), d.selected_layer()), (2, 1));
    assert!(d.layer(0).mask.get(30, 30) > 0.99);
    // Rename, hide, duplicate, move, delete: each one undo step.
    let steps = d.undo_len();
    assert!(d.apply(Edit::RenameLayer {
        index: 1,
        name: "  Bottle ".into()
    }));
    assert_eq!(d.layer_name(1), "Bottle");
    assert!(!d.apply(Edit::RenameLayer {
        index: 1,
        name: "   ".into()
    }));
    assert!(d.apply(Edit::SetLayerVisible {
        index: 0,
        visible: false
    }));
    assert!(d.apply(Edit::DuplicateLayer));
    assert_eq!(d.layer_name(2), "Bottle copy");
    assert!(d.apply(Edit::MoveLayer(0)));
    assert_eq!(d.layer_name(0), "Bottle copy");
    assert_eq!(d.selected_layer(), 0);
    assert!(d.apply(Edit::DeleteLayer));
    assert_eq!(d.undo_len(), steps + 5);
    for _ in 0..5 {
        d.undo();
    }
    assert_eq!(d.layer_count(), 2);
    assert_eq!(d.layer_name(1), "Layer 2");
    assert!(d.layer_visible(0));
    // Selecting is not an undo step, and the last layer is never deleted.
    let steps = d.undo_len();
    assert!(d.apply(Edit::SelectLayer(0)));
    assert_eq!(d.undo_len(), steps);
    assert!(d.apply(Edit::DeleteLayer));
    assert!(!d.apply(Edit::DeleteLayer));
}

#[test]
fn the_maps_key_follows_every_visible_layer_but_not_the_hidden_ones_params() {
    let mut d = doc();
    d.apply(Edit::AddLayer);
    let k = d.maps_key();
    d.apply(Edit::SelectLayer(0));
    assert_ne!(d.maps_key(), k, "the layer computed first changed");
    let k = d.maps_key();
    d.params.maps[0].d = 9;
    assert_ne!(d.maps_key(), k);
    let k = d.maps_key();
    d.params.maps[0].alpha = 2.0;
    assert_eq!(d.maps_key(), k, "α is the GPU's");
    // A slider of a layer that is not selected, reached through selection.
    d.apply(Edit::SetLayerVisible {
        index: 1,
        visible: false,
    });
    let k = d.maps_key();
    d.apply(Edit::SelectLayer(1));
    d.apply(Edit::SelectLayer(0));
    assert_eq!(d.maps_key(), k);
    // The preview order puts the selected layer first and skips hidden ones.
    assert_eq!(d.preview_order(4), vec![0]);
    d.apply(Edit::SetLayerVisible {
        index: 1,
        visible: true,
    });
    d.apply(Edit::SelectLayer(1));
    assert_eq!(d.preview_order(4), vec![1, 0]);
}

#[test]
fn the_history_keeps_within_its_budget_and_knows_it_lost_the_oldest_steps() {
    let mut d = doc();
    let stroke = |d: &mut Document, y: f32| {
        d.apply(Edit::StrokeBegin {
            brush: Brush {
                radius: 6.0,
                hardness: 1.0,
                erase: false,
            },
            at: [10.0, y],
        });
        d.apply(Edit::StrokeTo([150.0, y]));
        d.apply(Edit::StrokeEnd);
    };
    stroke(&mut d, 20.0);
    let one = d.history_bytes();
    // Room for about three strokes.
    d.set_history_budget(3 * one + one / 2);
    for k in 1..10 {
        stroke(&mut d, 20.0 + 10.0 * k as f32);
        assert!(d.history_bytes() <= 3 * one + one / 2, "step {k}");
    }
    assert_eq!(d.undo_len(), 3);
    // Undoing all that is left reaches the state after the seventh stroke: still painted,
    // still unsaved (not the opened, empty document).
    while d.undo() {}
    assert!(d.mask.get(60, 20) > 0.99 && d.mask.get(60, 80) > 0.99);
    assert!(d.mask.get(60, 110) == 0.0);
    assert!(d.is_dirty());
    // A budget below one step keeps the newest step.
    d.redo();
    d.set_history_budget(1);
    assert_eq!(d.undo_len(), 1);
}
