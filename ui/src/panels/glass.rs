//! The side panel's "Glass" section: the selected layer's object made glass (Khan et al.
//! 2006, the step before the caustic in the paper's first figure). It edits a copy of the
//! parameters and returns one document edit for whatever changed, like the Caustic section,
//! so every change is undoable and marks the document unsaved.

use super::sliders::{sliders, Group, GLASS};
use crate::document::Edit;
use crate::intent::Intent;
use caustics::edit::EditParams;
use caustics::glass::BodyPose;
use egui::RichText;

const ENABLED: &str = "Turn the photographed (opaque) object into glass: what it hides is \
    rebuilt from the photo around it (see the \"Background\" view), then seen through the \
    object, bent by its index, tinted by its thickness, with its own highlights kept. The \
    caustic's light is added over the glass.";
const OWN_TINT: &str = "Give the glass a colour of its own (its transmittance at the thickest \
    part, linear RGB). Unchecked, the glass takes the caustic's light colour, so the two agree.";
const TINT: &str = "The glass's colour: thick parts absorb the other colours (Beer–Lambert), \
    thin parts stay nearly clear.";
const BODY: &str = "How the glass body stands on the floor, which decides what is seen \
    through it. Auto: lying where the photo shows a hole through the object (a ring, a torus), \
    standing otherwise. Standing: upright, as tall as it looks (a bottle, a vase, a ball). \
    Lying: as low as its outline allows (a ring, a dish seen from above).";
const SHAPE: &str = "How the body is recovered from the photo and how it bends and reflects \
    (chosen on reference renders; rarely needs changing).";

/// The section over the selected layer's parameters `params`; `lying` is how the preview's
/// glass body lay, once there is one (what "auto" chose).
pub fn show(ui: &mut egui::Ui, params: &EditParams, lying: Option<bool>) -> Option<Intent> {
    let mut p = params.clone();
    // The control that changed names the undo step (a drag of it merges into one).
    let mut key: Option<&'static str> = None;
    let mut note = |changed: Option<&'static str>| {
        if changed.is_some() {
            key = changed;
        }
    };
    ui.heading("Glass");
    note(
        ui.checkbox(&mut p.glass.enabled, "make it glass")
            .on_hover_text(ENABLED)
            .changed()
            .then_some("glass.enabled"),
    );
    // Off, the section is one line: the caustic's controls stay in view.
    if p.glass.enabled {
        note(sliders(ui, &GLASS, Group::Glass, &mut p));
        ui.horizontal(|ui| {
            let mut own = p.glass.tint.is_some();
            if ui
                .checkbox(&mut own, "own colour")
                .on_hover_text(OWN_TINT)
                .changed()
            {
                // From the light's colour, so checking the box changes nothing yet.
                p.glass.tint = own.then_some(p.composite.tint);
                note(Some("glass.tint"));
            }
            match &mut p.glass.tint {
                Some(t) => {
                    let mut rgb = *t;
                    if egui::color_picker::color_edit_button_rgb(ui, &mut rgb)
                        .on_hover_text(TINT)
                        .changed()
                        && rgb.iter().any(|c| *c > 0.0)
                    {
                        // Black absorbs everything: the engine refuses it, the picker may not.
                        *t = rgb;
                        note(Some("glass.tint"));
                    }
                }
                None => {
                    ui.label(RichText::new("same as the light").weak())
                        .on_hover_text(OWN_TINT);
                }
            }
        });
        egui::CollapsingHeader::new("Shape and light")
            .default_open(false)
            .show(ui, |ui| {
                ui.label(RichText::new(SHAPE).small().weak());
                ui.horizontal(|ui| {
                    ui.label("body").on_hover_text(BODY);
                    egui::ComboBox::from_id_salt("glass.body")
                        .selected_text(p.glass.body.name())
                        .show_ui(ui, |ui| {
                            for pose in BodyPose::ALL {
                                if ui
                                    .selectable_value(&mut p.glass.body, pose, pose.name())
                                    .on_hover_text(BODY)
                                    .changed()
                                {
                                    note(Some("glass.body"));
                                }
                            }
                        })
                        .response
                        .on_hover_text(BODY);
                    if let (BodyPose::Auto, Some(l)) = (p.glass.body, lying) {
                        let found = if l { "lying (a hole seen)" } else { "standing" };
                        ui.label(RichText::new(found).small().weak())
                            .on_hover_text(BODY);
                    }
                });
                note(sliders(ui, &GLASS, Group::GlassShape, &mut p));
            });
    }
    (p != *params).then(|| {
        Intent::Edit(Edit::SetParams {
            params: Box::new(p),
            merge: key,
        })
    })
}
