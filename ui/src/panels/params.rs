//! The side panel's "Caustic" section: the maps, θ*, the quad and the light, and the
//! advanced parameters of the paper's stages. It edits a copy of the parameters and returns
//! one document edit for whatever changed.

use super::sliders::{sliders, tips, Group, LIGHT_NEAR_DEFAULT, PARAMS};
use crate::document::Edit;
use crate::intent::Intent;
use crate::palette;
use crate::state::Preview;
use caustics::edit::EditParams;
use caustics::lens::light::LightFit;
use caustics::lens::{BodyShape, LightSetting, Mode, CAMERA_TILT_DEG};
use caustics::symmetry::{Spread, ThetaSearch};
use egui::RichText;

const MODE_FOCUSED: &str = "The light the object withholds from its shadow, sent through a \
    glass body recovered from the silhouette and gathered into cores and crescents near the \
    base. The light's direction is found from the shadow under the quad; the maps texture it.";
const MODE_PAPER: &str = "The paper's eq. 1: the phase-symmetry maps warped onto the quad and \
    added with strength α, as published (Gutierrez et al. 2008).";
const BODY_AUTO: &str = "The shape of the glass the light goes through (and, with Make it \
    glass, what is seen through it), told from the silhouette: a \
    block where the mask is a box's outline (flat faces shift the light aside as broad \
    polygons), else a body of revolution (round glass focuses it into cores and crescents; \
    a sphere where the mask is a disc).";
const BODY_TURNED: &str = "A body of revolution whatever the outline: a glass, a bottle, a \
    bowl, a vase; a sphere where the mask is a disc.";
const BODY_BLOCK: &str = "A block: the box that best matches the outline, however loosely the \
    mask was painted (a cube, a slab, a glass brick).";
const MAP2: &str = "Eq. 3 adds up to two maps; the paper pairs a focused map with a detailed \
    one, e.g. d = (1, 20) or (4, 20).";
const ON_OBJECT: &str = "Let light fall on the object's own pixels too. Normally the object \
    hides the surface behind it, so S' is multiplied by (1 − mask).";
const TINT: &str = "Colour of the light through the glass (linear RGB). It is renormalised to \
    unit luminance: it changes the hue of the caustic, never the amount of light.";
const INVERT: &str = "Bright is deep: for dark objects on bright backgrounds, where \"dark is \
    deep\" fails.";
const SPREAD: &str = "Shape of the angular spread: the paper's Gaussian, or Kovesi's newer \
    raised cosine (as in phasepack).";
const POLARITY: &str = "Which symmetric features count: both polarities, bright only \
    (e − |o|), or dark only (−e − |o|).";
const SEARCH: &str = "How θ* is searched: every whole degree (the paper's search), or coarse \
    to fine (about 30 evaluations).";

/// A labelled row of radio buttons over `value`, one per option (value, label, tooltip);
/// `key` when one was picked.
fn radio_row<T: PartialEq + Copy>(
    ui: &mut egui::Ui,
    label: &str,
    value: &mut T,
    options: &[(T, &str, &str)],
    key: &'static str,
) -> Option<&'static str> {
    let mut changed = false;
    ui.horizontal(|ui| {
        ui.label(label);
        for &(v, l, tip) in options {
            changed |= ui.radio_value(value, v, l).on_hover_text(tip).changed();
        }
    });
    changed.then_some(key)
}

/// The focused look's light: found from the shadow, or set by hand (starting from the light
/// `found` for the shown result, if any). The key of what changed.
fn light_controls(
    ui: &mut egui::Ui,
    p: &mut EditParams,
    found: Option<&LightFit>,
) -> Option<&'static str> {
    let mut changed = None;
    let mut auto = p.lens.light.is_none();
    if ui
        .checkbox(&mut auto, "light from the shadow")
        .on_hover_text(tips::LIGHT_AUTO)
        .changed()
    {
        p.lens.light = if auto {
            None
        } else {
            Some(
                found
                    .map(|l| LightSetting::from_fit(l, CAMERA_TILT_DEG.to_radians()))
                    .unwrap_or_default(),
            )
        };
        changed = Some("lens.light");
    }
    if p.lens.light.is_some() {
        changed = sliders(ui, &PARAMS, Group::LensLight, p).or(changed);
        let mut far = p.lens.light.is_some_and(|l| l.distance.is_none());
        if ui
            .checkbox(&mut far, "far (parallel light)")
            .on_hover_text(tips::LIGHT_FAR)
            .changed()
        {
            if let Some(l) = p.lens.light.as_mut() {
                l.distance = (!far).then_some(LIGHT_NEAR_DEFAULT);
            }
            changed = Some("lens.light.far");
        }
        if !far {
            changed = sliders(ui, &PARAMS, Group::LensLightDistance, p).or(changed);
        }
    }
    changed
}

/// The section over the document's parameters `params`, with the shown result's θ*, error
/// and warnings.
pub fn show(ui: &mut egui::Ui, params: &EditParams, preview: &Preview) -> Option<Intent> {
    let mut p = params.clone();
    // The control that changed names the undo step (a drag of it merges into one).
    let mut key: Option<&'static str> = None;
    let mut note = |changed: Option<&'static str>| {
        if changed.is_some() {
            key = changed;
        }
    };
    let shown_theta = preview.maps.as_ref().map(|m| m.theta);
    ui.heading("Caustic");
    note(radio_row(
        ui,
        "look",
        &mut p.mode,
        &[
            (Mode::Focused, "focused", MODE_FOCUSED),
            (Mode::Paper, "paper (eq. 1)", MODE_PAPER),
        ],
        "mode",
    ));
    if p.mode == Mode::Focused {
        note(sliders(ui, &PARAMS, Group::Lens, &mut p));
        note(radio_row(
            ui,
            "shape",
            &mut p.lens.shape,
            &[
                (BodyShape::Auto, "auto", BODY_AUTO),
                (BodyShape::Turned, "turned", BODY_TURNED),
                (BodyShape::Block, "block", BODY_BLOCK),
            ],
            "lens.shape",
        ));
        let shown = preview.maps.as_ref().and_then(|m| m.light.as_ref());
        note(light_controls(ui, &mut p, shown.map(|l| &l.light)));
        if let Some(l) = shown {
            let how = if p.lens.light.is_some() {
                "set by hand: its shadow overlaps the one found by"
            } else {
                "its shadow fits the one found by"
            };
            ui.label(
                RichText::new(format!(
                    "shadow towards {:.0}°, elevation {:.0}°, {}; {how} {:.0} %; \
                     the glass: {}",
                    l.light
                        .image_direction_deg(CAMERA_TILT_DEG.to_radians().sin()),
                    l.light.elevation.to_degrees(),
                    l.light.distance_label(),
                    100.0 * l.light.iou,
                    l.body_label()
                ))
                .small(),
            );
        }
    }
    ui.label(RichText::new("Map 1").strong());
    note(sliders(ui, &PARAMS, Group::Map1, &mut p));
    note(
        ui.checkbox(&mut p.maps[1].enabled, "Map 2")
            .on_hover_text(MAP2)
            .changed()
            .then_some("map2.enabled"),
    );
    ui.add_enabled_ui(p.maps[1].enabled, |ui| {
        note(sliders(ui, &PARAMS, Group::Map2, &mut p));
    });
    ui.horizontal(|ui| {
        let mut auto = p.theta.is_none();
        if ui
            .checkbox(&mut auto, "θ* automatic")
            .on_hover_text(tips::THETA)
            .changed()
        {
            // Set by hand from where the search found it.
            p.theta = if auto {
                None
            } else {
                Some(shown_theta.unwrap_or(0.0))
            };
            note(Some("theta.auto"));
        }
        if p.theta.is_some() {
            note(sliders(ui, &PARAMS, Group::Theta, &mut p));
        } else if let Some(t) = shown_theta {
            ui.label(format!("{t:.0}°"));
        }
    });
    ui.label(RichText::new("Quad and light").strong());
    note(sliders(ui, &PARAMS, Group::Light, &mut p));
    note(
        ui.checkbox(&mut p.projection.on_object, "light on the object too")
            .on_hover_text(ON_OBJECT)
            .changed()
            .then_some("on_object"),
    );
    ui.horizontal(|ui| {
        note(
            egui::color_picker::color_edit_button_rgb(ui, &mut p.composite.tint)
                .on_hover_text(TINT)
                .changed()
                .then_some("tint"),
        );
        ui.label("light colour").on_hover_text(TINT);
        if ui.small_button("clear glass").clicked() {
            p.composite.tint = [1.0, 1.0, 1.0];
            note(Some("tint"));
        }
    });
    if p.projection.quad.is_some() && ui.button("Remove quad").clicked() {
        p.projection.quad = None;
        note(Some("quad.remove"));
    }
    let mut reset = false;
    egui::CollapsingHeader::new("Advanced")
        .default_open(false)
        .show(ui, |ui| {
            ui.label(RichText::new("Depth (paper 3.1)").strong());
            note(sliders(ui, &PARAMS, Group::Depth, &mut p));
            note(
                ui.checkbox(&mut p.depth.invert, "bright is deep")
                    .on_hover_text(INVERT)
                    .changed()
                    .then_some("depth.invert"),
            );
            ui.label(RichText::new("Phase symmetry (paper 3.2, appendix A)").strong());
            note(sliders(ui, &PARAMS, Group::Filter, &mut p));
            ui.horizontal(|ui| {
                for (v, l) in [
                    (Spread::Gaussian, "Gaussian"),
                    (Spread::Cosine, "raised cosine"),
                ] {
                    note(
                        ui.radio_value(&mut p.filter.spread, v, l)
                            .on_hover_text(SPREAD)
                            .changed()
                            .then_some("filter.spread"),
                    );
                }
            });
            ui.add_enabled_ui(p.filter.noise_threshold.is_none(), |ui| {
                note(sliders(ui, &PARAMS, Group::NoiseK, &mut p));
            });
            ui.horizontal(|ui| {
                let mut fixed = p.filter.noise_threshold.is_some();
                if ui
                    .checkbox(&mut fixed, "fixed T")
                    .on_hover_text(tips::FIXED_T)
                    .changed()
                {
                    p.filter.noise_threshold = fixed.then_some(0.0);
                    note(Some("filter.fixed_t"));
                }
                if p.filter.noise_threshold.is_some() {
                    note(sliders(ui, &PARAMS, Group::NoiseT, &mut p));
                }
            });
            note(sliders(ui, &PARAMS, Group::Epsilon, &mut p));
            ui.horizontal(|ui| {
                ui.label("polarity").on_hover_text(POLARITY);
                for (v, l) in [(0, "both"), (1, "bright"), (-1, "dark")] {
                    note(
                        ui.radio_value(&mut p.filter.polarity, v, l)
                            .on_hover_text(POLARITY)
                            .changed()
                            .then_some("filter.polarity"),
                    );
                }
            });
            ui.horizontal(|ui| {
                ui.label("θ* search").on_hover_text(SEARCH);
                for (v, l) in [
                    (ThetaSearch::CoarseToFine, "coarse to fine"),
                    (ThetaSearch::Exhaustive, "every degree"),
                ] {
                    note(
                        ui.radio_value(&mut p.theta_search, v, l)
                            .on_hover_text(SEARCH)
                            .changed()
                            .then_some("theta_search"),
                    );
                }
            });
            ui.label(RichText::new("Frame").strong());
            note(sliders(ui, &PARAMS, Group::Frame, &mut p));
            reset = ui.button("Reset all parameters").clicked();
        });
    if reset {
        // Everything but the quad, as one undo step of its own.
        let quad = p.projection.quad;
        p = EditParams::default();
        p.projection.quad = quad;
        key = None;
    }
    if let (Some(e), false) = (&preview.error, preview.error_is_hint) {
        ui.colored_label(palette::ERROR, e);
    }
    if let Some(m) = &preview.maps {
        for w in &m.warnings {
            ui.colored_label(palette::WARNING, w);
        }
    }
    (p != *params).then(|| {
        Intent::Edit(Edit::SetParams {
            params: Box::new(p),
            merge: key,
        })
    })
}
