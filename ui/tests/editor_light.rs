//! The focused look's light set by hand, driven by mouse through egui_kittest: "light from
//! the shadow" unchecked starts the hand-set light at the one the shadow gave, a drag of
//! its elevation moves the light the worker traces, "far" switches the lamp's distance on
//! and off, and undo goes back to the fitted light; the glass body chosen ("block") is the one
//! traced, and undo gives back the one the silhouette says.

mod common;

use caustics::lens::{FocusedLight, LightSetting, CAMERA_TILT_DEG};
use caustics_editor::app::EditorApp;
use common::*;
use egui::{Key, Modifiers};
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use std::sync::Arc;
use std::time::Duration;

const LONG: Duration = Duration::from_secs(120);

/// The light the shown preview traced.
fn shown_light(h: &Harness<'_, EditorApp>) -> Arc<FocusedLight> {
    h.state()
        .preview
        .maps
        .as_ref()
        .unwrap()
        .light
        .clone()
        .unwrap()
}

/// The document's light set by hand, if any.
fn set_light(h: &Harness<'_, EditorApp>) -> Option<LightSetting> {
    h.state().doc.as_ref().unwrap().params.lens.light
}

#[test]
fn the_light_set_by_hand_starts_where_the_shadow_put_it_and_drives_the_preview() {
    let setup = Setup::new();
    let mut h = painted_with_quad(&setup, LONG);
    let fitted = {
        let app = h.state();
        assert!(app.preview.error.is_none(), "{:?}", app.preview.error);
        assert!(app.doc.as_ref().unwrap().params.lens.light.is_none());
        app.preview
            .maps
            .as_ref()
            .unwrap()
            .light
            .as_ref()
            .unwrap()
            .light
    };
    assert_eq!(
        h.query_all_by_role_and_label(egui::accesskit::Role::Slider, "elevation")
            .count(),
        0,
        "no hand controls while the light is found from the shadow"
    );
    let undo_before = h.state().doc.as_ref().unwrap().undo_len();

    // Unchecked: set by hand, from the light found, as one undo step.
    press_button(&mut h, "light from the shadow");
    let set = {
        let doc = h.state().doc.as_ref().unwrap();
        assert_eq!(doc.undo_len(), undo_before + 1);
        doc.params.lens.light.expect("a light set by hand")
    };
    let tilt = CAMERA_TILT_DEG.to_radians();
    let back = set.to_fit(tilt);
    assert!(
        (back.azimuth - fitted.azimuth).abs() < 1e-9,
        "{set:?} {fitted:?}"
    );
    assert!((back.elevation - fitted.elevation).abs() < 1e-9);
    assert_eq!(set.distance.is_none(), !fitted.distance.is_finite());
    settle(&mut h, LONG);
    {
        // The same light traced: the same added light as before.
        let app = h.state();
        let shown = app.preview.maps.as_ref().unwrap().light.as_ref().unwrap();
        assert!((shown.light.elevation - fitted.elevation).abs() < 1e-9);
    }
    let before_drag = shown_light(&h);

    // A drag of the elevation to near its top: a higher light, traced anew.
    sweep(&mut h, "elevation", 0.2, 0.9);
    settle(&mut h, LONG);
    {
        let app = h.state();
        assert!(app.preview.error.is_none(), "{:?}", app.preview.error);
        let e = app
            .doc
            .as_ref()
            .unwrap()
            .params
            .lens
            .light
            .unwrap()
            .elevation;
        assert!(e > 60.0, "{e}");
        let shown = app.preview.maps.as_ref().unwrap().light.as_ref().unwrap();
        assert!((shown.light.elevation.to_degrees() - e).abs() < 1e-9);
        assert_ne!(shown.sharp.data, before_drag.sharp.data, "the light moved");
        assert_eq!(app.doc.as_ref().unwrap().undo_len(), undo_before + 2);
    }
    assert!(h
        .query_all_by_label_contains("set by hand: its shadow overlaps")
        .next()
        .is_some());

    // "far" toggles a lamp at a few object heights, with its distance slider.
    let was_far = set_light(&h).unwrap().distance.is_none();
    press_button(&mut h, "far (parallel light)");
    let now = set_light(&h).unwrap();
    assert_eq!(now.distance.is_none(), !was_far, "{now:?}");
    let distance_sliders = h
        .query_all_by_role_and_label(egui::accesskit::Role::Slider, "distance")
        .count();
    assert_eq!(distance_sliders > 0, now.distance.is_some());
    settle(&mut h, LONG);
    assert!(h.state().preview.error.is_none());

    // Undo three times: the light found from the shadow again.
    for _ in 0..3 {
        h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
        h.step();
    }
    assert!(set_light(&h).is_none());
    settle(&mut h, LONG);
    let shown = shown_light(&h);
    assert_eq!(shown.light, fitted);
}

#[test]
fn the_glass_body_chosen_is_the_one_traced_and_undo_gives_back_the_silhouettes() {
    let setup = Setup::new();
    let mut h = painted_with_quad(&setup, LONG);
    assert!(
        shown_light(&h).block.is_none(),
        "a ball's outline is no box"
    );
    let undo_before = h.state().doc.as_ref().unwrap().undo_len();
    // Clicked as a person would: the radio button, then the preview it starts.
    press_button(&mut h, "block");
    settle(&mut h, LONG);
    {
        let app = h.state();
        let doc = app.doc.as_ref().unwrap();
        assert_eq!(doc.params.lens.shape, caustics::lens::BodyShape::Block);
        assert_eq!(doc.undo_len(), undo_before + 1);
        assert!(app.preview.error.is_none(), "{:?}", app.preview.error);
    }
    let block = shown_light(&h);
    assert!(block.block.is_some(), "the block chosen is the body traced");
    assert!(
        h.query_by_label_contains("the glass: a block").is_some(),
        "the panel names the body"
    );
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    settle(&mut h, LONG);
    assert_eq!(
        h.state().doc.as_ref().unwrap().params.lens.shape,
        caustics::lens::BodyShape::Auto
    );
    assert!(shown_light(&h).block.is_none());
    assert!(h
        .query_by_label_contains("the glass: a body of revolution")
        .is_some());
}
