//! Menus, the side panel (tools, maps, quad, advanced parameters with their paper-terms
//! tooltips, display, export), the status bar, notices and modal prompts.

use crate::app::{Action, EditorApp, Level, Modal, PathPurpose, ViewMode};
use crate::canvas::Tool;
use crate::document::Edit;
use crate::worker::JobKind;
use caustics::edit::EditParams;
use caustics::io::Highlights;
use caustics::symmetry::{Spread, ThetaSearch};
use egui::{Color32, RichText, Slider};

const HINT: Color32 = Color32::from_rgb(200, 220, 255);
const ERROR: Color32 = Color32::from_rgb(255, 120, 100);

mod tips {
    pub const D: &str =
        "Number of directions d of the phase-symmetry map S (paper 3.2, eq. 1): the \
        log-Gabor bank uses d orientations θ_i = θ* + i·π/d. d = 1 gives one focused band; large d \
        gives the star-like rings of a lens. The paper's one user parameter, 1 to 20.";
    pub const ALPHA: &str =
        "Strength α_i of this map in eq. 3, Lc = L + Σ α_i S'_i: linear luminance \
        added per unit of the projected map S'.";
    pub const MAP2: &str = "Eq. 3 adds up to two maps; the paper pairs a focused map with a \
        detailed one, e.g. d = (1, 20) or (4, 20).";
    pub const THETA: &str =
        "θ*: the direction of highest d = 1 symmetry over the object (paper 3.2), \
        where the d orientations start. Automatic searches it; uncheck to set it by hand.";
    pub const FEATHER: &str =
        "Width of the fade inside the quad's edge, as a fraction of the map's \
        frame (paper 3.3 warps S onto the quad): a hard cut looks painted.";
    pub const ON_OBJECT: &str =
        "Let light fall on the object's own pixels too. Normally the object \
        hides the surface behind it, so S' is multiplied by (1 − mask).";
    pub const TINT: &str =
        "Colour of the light through the glass (linear RGB). It is renormalised to \
        unit luminance: it changes the hue of the caustic, never the amount of light.";
    pub const BLACK: &str =
        "Luminance below which the added light turns white instead of taking the \
        pixel's own chromaticity (the colour of a near-black pixel is noise).";
    pub const COMPRESSION: &str =
        "Sigmoid compression exponent n applied to the object's luminance \
        before filtering (paper 3.1 after Khan et al. 2006): tames highlights so they do not read \
        as bumps. 0 switches it off.";
    pub const SPATIAL: &str = "Spatial σ of the bilateral filter (Tomasi & Manduchi 1998) that removes \
        texture from the luminance before it becomes depth D(x, y), as a fraction of the object's size.";
    pub const RANGE: &str =
        "Range σ of the bilateral filter, as a fraction of the object's luminance \
        spread: smaller keeps luminance edges, larger smooths across them.";
    pub const GAMMA: &str =
        "Reshaping exponent on the filtered, normalised luminance (paper 3.1): \
        above 1 flattens the recovered depth, below 1 bulges it.";
    pub const LIFT: &str = "Depth of the object's darkest point, in [0, 1): \"dark is deep\" \
        (paper 3.1), but not infinitely deep.";
    pub const EDGE: &str =
        "Width of the fall of depth to 0 at the silhouette, as a fraction of the \
        object's size: rounds the object's profile.";
    pub const INVERT: &str =
        "Bright is deep: for dark objects on bright backgrounds, where \"dark is \
        deep\" fails.";
    pub const MASK_FEATHER: &str =
        "Blur radius of the mask (full-resolution pixels) before depth is \
        computed: softens a hard painted silhouette.";
    pub const NSCALE: &str = "Number of log-Gabor scales n (appendix A, Kovesi): more scales add \
        coarser wavelengths, up to min wavelength × mult^(n−1).";
    pub const MINWL: &str = "Smallest filter wavelength, as a fraction of the object's size: the \
        finest detail of the caustic pattern. Follows the object, so preview and export agree.";
    pub const MULT: &str = "Ratio between the wavelengths of successive scales.";
    pub const SIGMA_ONF: &str =
        "Bandwidth of each log-Gabor filter, σ/f0 on log frequency: smaller \
        values are broader in frequency.";
    pub const DTHETA: &str =
        "Angular overlap θ/σθ: orientation spacing over the angular Gaussian's σ \
        (the paper uses 1.2). Larger makes each orientation's filter narrower.";
    pub const SPREAD: &str =
        "Shape of the angular spread: the paper's Gaussian, or Kovesi's newer \
        raised cosine (as in phasepack).";
    pub const K: &str =
        "Noise threshold factor k: T = μR + k·σR is subtracted per orientation (eq. 1, \
        paper: 2 or 3). Too high and the map comes out empty.";
    pub const FIXED_T: &str =
        "Use a fixed noise threshold T instead of Kovesi's automatic estimate.";
    pub const EPS: &str =
        "ε in the denominator of eq. 1, Σ A + ε: keeps S from exploding where there \
        is no energy (paper: 0.01 for depth in [0, 1]).";
    pub const POLARITY: &str = "Which symmetric features count: both polarities, bright only \
        (e − |o|), or dark only (−e − |o|).";
    pub const MARGIN: &str =
        "The map's frame is the object's bounding box grown by this fraction of \
        its size: the symmetry response extends beyond the silhouette. The frame's corners are \
        what the quad's corners receive.";
    pub const PAD: &str =
        "Zero padding of the FFT frame, in units of the largest wavelength, against \
        the wrap-around of the periodic FFT.";
    pub const SEARCH: &str =
        "How θ* is searched: every whole degree (the paper's search), or coarse \
        to fine (about 30 evaluations).";
    pub const EXPOSURE: &str =
        "Display exposure in stops. Only the view changes; the data stay linear \
        and the export is not affected.";
    pub const ROLLOFF: &str =
        "Display tone curve: roll highlights off smoothly instead of clipping \
        them (for HDR images). Display only.";
    pub const BRUSH_SIZE: &str = "Brush radius in image pixels ([ and ] change it).";
    pub const HARDNESS: &str =
        "1: hard edge; lower values fade the brush's edge over more of its radius.";
}

impl EditorApp {
    pub(crate) fn menu_bar(&mut self, ui: &mut egui::Ui) {
        egui::Panel::top("menu").show(ui, |ui| {
            egui::MenuBar::new().ui(ui, |ui| {
                ui.menu_button("File", |ui| {
                    if ui.button("Open…  (Ctrl+O)").clicked() {
                        ui.close();
                        self.request(Action::OpenDialog);
                    }
                    if ui.button("Open path…").on_hover_text("Type a path (no file dialog needed)").clicked() {
                        ui.close();
                        self.modal = Some(Modal::PathEntry {
                            purpose: PathPurpose::Open,
                            text: String::new(),
                        });
                    }
                    ui.menu_button("Open recent", |ui| {
                        if self.settings.recent.is_empty() {
                            ui.label("(none)");
                        }
                        for p in self.settings.recent.clone() {
                            if ui.button(p.display().to_string()).clicked() {
                                ui.close();
                                self.request(Action::Open(p));
                            }
                        }
                    });
                    if ui.button("Open the demo scene").clicked() {
                        ui.close();
                        if let Some(d) = crate::app::demo_dir() {
                            let p = d.join("demo.caustics");
                            let p = if p.exists() { p } else { d.join("scene.png") };
                            self.request(Action::Open(p));
                        }
                    }
                    ui.separator();
                    let has_doc = self.doc.is_some();
                    if ui.add_enabled(has_doc, egui::Button::new("Save  (Ctrl+S)")).clicked() {
                        ui.close();
                        if let Err(e) = self.save() {
                            self.notify(Level::Error, e);
                        }
                    }
                    if ui.add_enabled(has_doc, egui::Button::new("Save as…  (Ctrl+Shift+S)")).clicked() {
                        ui.close();
                        if let Err(e) = self.save_as() {
                            self.notify(Level::Error, e);
                        }
                    }
                    if ui.add_enabled(has_doc, egui::Button::new("Export…  (Ctrl+E)")).clicked() {
                        ui.close();
                        self.export_dialog();
                    }
                    if ui.add_enabled(has_doc, egui::Button::new("Close  (Ctrl+W)")).clicked() {
                        ui.close();
                        self.request(Action::Close);
                    }
                    ui.separator();
                    if ui.button("Quit").clicked() {
                        ui.close();
                        self.request(Action::Quit);
                    }
                });
                ui.menu_button("Edit", |ui| {
                    let (u, r) = self.doc.as_ref().map_or((false, false), |d| (d.can_undo(), d.can_redo()));
                    if ui.add_enabled(u, egui::Button::new("Undo  (Ctrl+Z)")).clicked() {
                        self.undo();
                    }
                    if ui.add_enabled(r, egui::Button::new("Redo  (Ctrl+Shift+Z, Ctrl+Y)")).clicked() {
                        self.redo();
                    }
                    ui.separator();
                    if ui.button("Clear mask").clicked() {
                        self.apply(Edit::ClearMask);
                    }
                    if ui.button("Invert mask").clicked() {
                        self.apply(Edit::InvertMask);
                    }
                    if ui.button("Remove quad").clicked() {
                        self.apply(Edit::SetQuad { quad: None, merge: None });
                    }
                });
                ui.menu_button("View", |ui| {
                    for v in ViewMode::ALL {
                        ui.radio_value(&mut self.ui_state.view, v, v.label());
                    }
                    ui.separator();
                    ui.checkbox(&mut self.canvas.show_overlay, "Mask overlay and quad  (O)");
                    if ui.button("Fit to window  (F)").clicked() {
                        self.canvas.fit_pending = true;
                    }
                    if ui.button("1:1  (1)").clicked() {
                        self.canvas.one_to_one_pending = true;
                    }
                });
                ui.menu_button("Help", |ui| {
                    ui.label("B brush · E eraser · Q quad · H or Space pan · [ ] brush size");
                    ui.label("Wheel zooms around the cursor · middle drag pans · F fit · 1 one-to-one");
                    ui.label("Hold \\ to compare with the original · O toggles the overlay");
                    ui.label("Quad: click corners 1 TL, 2 TR, 3 BR, 4 BL; drag a corner to move it; Esc cancels");
                });
            });
        });
    }

    /// Applies an edit to the document, if there is one.
    pub fn apply(&mut self, e: Edit) -> bool {
        self.doc.as_mut().is_some_and(|d| d.apply(e))
    }

    pub(crate) fn side_panel(&mut self, ui: &mut egui::Ui) {
        egui::Panel::right("side")
            .default_size(300.0)
            .resizable(true)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    self.tools_section(ui);
                    ui.separator();
                    if self.doc.is_some() {
                        self.params_section(ui);
                        ui.separator();
                    }
                    self.display_section(ui);
                    ui.separator();
                    self.export_section(ui);
                });
            });
    }

    fn tools_section(&mut self, ui: &mut egui::Ui) {
        ui.heading("Tools");
        ui.horizontal_wrapped(|ui| {
            for t in [Tool::Brush, Tool::Eraser, Tool::Quad, Tool::Pan] {
                ui.selectable_value(&mut self.canvas.tool, t, t.label());
            }
        });
        ui.add(
            Slider::new(&mut self.canvas.brush.radius, 0.5..=500.0)
                .logarithmic(true)
                .text("brush size"),
        )
        .on_hover_text(tips::BRUSH_SIZE);
        ui.add(Slider::new(&mut self.canvas.brush.hardness, 0.0..=1.0).text("hardness"))
            .on_hover_text(tips::HARDNESS);
        ui.horizontal(|ui| {
            ui.checkbox(&mut self.canvas.show_overlay, "show mask");
            ui.add(
                Slider::new(&mut self.canvas.overlay_opacity, 0.05..=1.0)
                    .show_value(false)
                    .text("opacity"),
            );
        });
        ui.horizontal(|ui| {
            if ui.button("Clear mask").clicked() {
                self.apply(Edit::ClearMask);
            }
            if ui.button("Invert mask").clicked() {
                self.apply(Edit::InvertMask);
            }
        });
        if self.canvas.tool == Tool::Quad {
            ui.label(match self.canvas.placing.len() {
                0 => "Click four corners (1 TL, 2 TR, 3 BR, 4 BL), or drag a corner.".to_string(),
                n => format!("{n} of 4 corners placed — Esc cancels"),
            });
        }
    }

    fn params_section(&mut self, ui: &mut egui::Ui) {
        let doc = self.doc.as_ref().expect("document");
        let mut p: EditParams = doc.params.clone();
        let key: std::cell::Cell<Option<&'static str>> = std::cell::Cell::new(None);
        let note = |changed: bool, k: &'static str| {
            if changed {
                key.set(Some(k));
            }
        };
        ui.heading("Caustic");
        ui.label(RichText::new("Map 1").strong());
        note(
            ui.add(Slider::new(&mut p.maps[0].d, 1..=20).text("d (directions)"))
                .on_hover_text(tips::D)
                .changed(),
            "map1.d",
        );
        note(
            ui.add(
                Slider::new(&mut p.maps[0].alpha, 0.0..=4.0)
                    .text("α (strength)")
                    .clamping(egui::SliderClamping::Edits),
            )
            .on_hover_text(tips::ALPHA)
            .changed(),
            "map1.alpha",
        );
        note(
            ui.checkbox(&mut p.maps[1].enabled, "Map 2")
                .on_hover_text(tips::MAP2)
                .changed(),
            "map2.enabled",
        );
        ui.add_enabled_ui(p.maps[1].enabled, |ui| {
            note(
                ui.add(Slider::new(&mut p.maps[1].d, 1..=20).text("d (directions)"))
                    .on_hover_text(tips::D)
                    .changed(),
                "map2.d",
            );
            note(
                ui.add(
                    Slider::new(&mut p.maps[1].alpha, 0.0..=4.0)
                        .text("α (strength)")
                        .clamping(egui::SliderClamping::Edits),
                )
                .on_hover_text(tips::ALPHA)
                .changed(),
                "map2.alpha",
            );
        });
        ui.horizontal(|ui| {
            let mut auto = p.theta.is_none();
            if ui
                .checkbox(&mut auto, "θ* automatic")
                .on_hover_text(tips::THETA)
                .changed()
            {
                p.theta = if auto {
                    None
                } else {
                    Some(self.preview.maps.as_ref().map_or(0.0, |m| m.theta))
                };
                key.set(Some("theta.auto"));
            }
            if let Some(t) = &mut p.theta {
                note(
                    ui.add(Slider::new(t, 0.0..=180.0).suffix("°"))
                        .on_hover_text(tips::THETA)
                        .changed(),
                    "theta",
                );
            } else if let Some(m) = &self.preview.maps {
                ui.label(format!("{:.0}°", m.theta));
            }
        });
        ui.label(RichText::new("Quad and light").strong());
        note(
            ui.add(Slider::new(&mut p.projection.feather, 0.0..=0.5).text("edge feather"))
                .on_hover_text(tips::FEATHER)
                .changed(),
            "feather",
        );
        note(
            ui.checkbox(&mut p.projection.on_object, "light on the object too")
                .on_hover_text(tips::ON_OBJECT)
                .changed(),
            "on_object",
        );
        ui.horizontal(|ui| {
            note(
                egui::color_picker::color_edit_button_rgb(ui, &mut p.composite.tint)
                    .on_hover_text(tips::TINT)
                    .changed(),
                "tint",
            );
            ui.label("light colour").on_hover_text(tips::TINT);
            if ui.small_button("clear glass").clicked() {
                p.composite.tint = [1.0, 1.0, 1.0];
                key.set(Some("tint"));
            }
        });
        if p.projection.quad.is_some() && ui.button("Remove quad").clicked() {
            p.projection.quad = None;
            key.set(Some("quad.remove"));
        }
        egui::CollapsingHeader::new("Advanced")
            .default_open(false)
            .show(ui, |ui| {
                ui.label(RichText::new("Depth (paper 3.1)").strong());
                let d = &mut p.depth;
                note(
                    ui.add(Slider::new(&mut d.compression, 0.0..=4.0).text("compression n"))
                        .on_hover_text(tips::COMPRESSION)
                        .changed(),
                    "depth.compression",
                );
                note(
                    ui.add(
                        Slider::new(&mut d.spatial_sigma, 0.0..=0.3).text("bilateral spatial σ"),
                    )
                    .on_hover_text(tips::SPATIAL)
                    .changed(),
                    "depth.spatial",
                );
                note(
                    ui.add(
                        Slider::new(&mut d.range_sigma, 0.01..=5.0)
                            .logarithmic(true)
                            .text("bilateral range σ"),
                    )
                    .on_hover_text(tips::RANGE)
                    .changed(),
                    "depth.range",
                );
                note(
                    ui.add(
                        Slider::new(&mut d.gamma, 0.1..=5.0)
                            .logarithmic(true)
                            .text("reshape γ"),
                    )
                    .on_hover_text(tips::GAMMA)
                    .changed(),
                    "depth.gamma",
                );
                note(
                    ui.add(Slider::new(&mut d.lift, 0.0..=0.95).text("lift"))
                        .on_hover_text(tips::LIFT)
                        .changed(),
                    "depth.lift",
                );
                note(
                    ui.add(Slider::new(&mut d.edge_falloff, 0.0..=0.5).text("edge falloff"))
                        .on_hover_text(tips::EDGE)
                        .changed(),
                    "depth.edge",
                );
                note(
                    ui.add(Slider::new(&mut d.feather, 0.0..=50.0).text("mask feather px"))
                        .on_hover_text(tips::MASK_FEATHER)
                        .changed(),
                    "depth.feather",
                );
                note(
                    ui.checkbox(&mut d.invert, "bright is deep")
                        .on_hover_text(tips::INVERT)
                        .changed(),
                    "depth.invert",
                );
                ui.label(RichText::new("Phase symmetry (paper 3.2, appendix A)").strong());
                let f = &mut p.filter;
                note(
                    ui.add(Slider::new(&mut f.nscale, 1..=8).text("scales n"))
                        .on_hover_text(tips::NSCALE)
                        .changed(),
                    "filter.nscale",
                );
                note(
                    ui.add(
                        Slider::new(&mut f.min_wavelength, 0.005..=0.3)
                            .logarithmic(true)
                            .text("min wavelength"),
                    )
                    .on_hover_text(tips::MINWL)
                    .changed(),
                    "filter.minwl",
                );
                note(
                    ui.add(Slider::new(&mut f.mult, 1.2..=4.0).text("scale ratio"))
                        .on_hover_text(tips::MULT)
                        .changed(),
                    "filter.mult",
                );
                note(
                    ui.add(Slider::new(&mut f.sigma_onf, 0.3..=0.9).text("σ/f0"))
                        .on_hover_text(tips::SIGMA_ONF)
                        .changed(),
                    "filter.sigma_onf",
                );
                note(
                    ui.add(Slider::new(&mut f.dtheta_on_sigma, 0.5..=3.0).text("θ/σθ"))
                        .on_hover_text(tips::DTHETA)
                        .changed(),
                    "filter.dtheta",
                );
                ui.horizontal(|ui| {
                    note(
                        ui.radio_value(&mut f.spread, Spread::Gaussian, "Gaussian")
                            .on_hover_text(tips::SPREAD)
                            .changed(),
                        "filter.spread",
                    );
                    note(
                        ui.radio_value(&mut f.spread, Spread::Cosine, "raised cosine")
                            .on_hover_text(tips::SPREAD)
                            .changed(),
                        "filter.spread",
                    );
                });
                ui.add_enabled_ui(f.noise_threshold.is_none(), |ui| {
                    note(
                        ui.add(Slider::new(&mut f.k, 0.0..=10.0).text("noise k"))
                            .on_hover_text(tips::K)
                            .changed(),
                        "filter.k",
                    );
                });
                ui.horizontal(|ui| {
                    let mut fixed = f.noise_threshold.is_some();
                    if ui
                        .checkbox(&mut fixed, "fixed T")
                        .on_hover_text(tips::FIXED_T)
                        .changed()
                    {
                        f.noise_threshold = fixed.then_some(0.0);
                        key.set(Some("filter.fixed_t"));
                    }
                    if let Some(t) = &mut f.noise_threshold {
                        note(
                            ui.add(Slider::new(t, 0.0..=1.0).logarithmic(true))
                                .on_hover_text(tips::FIXED_T)
                                .changed(),
                            "filter.t",
                        );
                    }
                });
                note(
                    ui.add(
                        Slider::new(&mut f.epsilon, 1e-4..=0.5)
                            .logarithmic(true)
                            .text("ε"),
                    )
                    .on_hover_text(tips::EPS)
                    .changed(),
                    "filter.eps",
                );
                ui.horizontal(|ui| {
                    ui.label("polarity").on_hover_text(tips::POLARITY);
                    for (v, l) in [(0, "both"), (1, "bright"), (-1, "dark")] {
                        note(
                            ui.radio_value(&mut f.polarity, v, l)
                                .on_hover_text(tips::POLARITY)
                                .changed(),
                            "filter.polarity",
                        );
                    }
                });
                ui.horizontal(|ui| {
                    ui.label("θ* search").on_hover_text(tips::SEARCH);
                    note(
                        ui.radio_value(
                            &mut p.theta_search,
                            ThetaSearch::CoarseToFine,
                            "coarse to fine",
                        )
                        .on_hover_text(tips::SEARCH)
                        .changed(),
                        "theta_search",
                    );
                    note(
                        ui.radio_value(
                            &mut p.theta_search,
                            ThetaSearch::Exhaustive,
                            "every degree",
                        )
                        .on_hover_text(tips::SEARCH)
                        .changed(),
                        "theta_search",
                    );
                });
                ui.label(RichText::new("Frame").strong());
                note(
                    ui.add(Slider::new(&mut p.frame.margin, 0.0..=1.0).text("margin"))
                        .on_hover_text(tips::MARGIN)
                        .changed(),
                    "frame.margin",
                );
                note(
                    ui.add(Slider::new(&mut p.frame.pad, 0.0..=6.0).text("FFT padding"))
                        .on_hover_text(tips::PAD)
                        .changed(),
                    "frame.pad",
                );
                note(
                    ui.add(
                        Slider::new(&mut p.composite.black_level, 1e-4..=0.1)
                            .logarithmic(true)
                            .text("black level"),
                    )
                    .on_hover_text(tips::BLACK)
                    .changed(),
                    "black_level",
                );
                if ui.button("Reset all parameters").clicked() {
                    let quad = p.projection.quad;
                    p = EditParams::default();
                    p.projection.quad = quad;
                    key.set(None);
                }
            });
        if p != self.doc.as_ref().expect("document").params {
            self.apply(Edit::SetParams {
                params: Box::new(p),
                merge: key.get(),
            });
        }
        if let (Some(e), false) = (&self.preview.error, self.preview.error_is_hint) {
            ui.colored_label(Color32::from_rgb(255, 120, 100), e);
        }
        if let Some(m) = &self.preview.maps {
            for w in &m.warnings {
                ui.colored_label(Color32::from_rgb(240, 200, 90), w);
            }
        }
    }

    fn display_section(&mut self, ui: &mut egui::Ui) {
        ui.heading("View");
        egui::ComboBox::from_label("shown")
            .selected_text(self.ui_state.view.label())
            .show_ui(ui, |ui| {
                for v in ViewMode::ALL {
                    ui.selectable_value(&mut self.ui_state.view, v, v.label());
                }
            });
        ui.label(RichText::new("Hold \\ to compare with the original").weak());
        ui.add(Slider::new(&mut self.ui_state.display.exposure, -8.0..=8.0).text("exposure (EV)"))
            .on_hover_text(tips::EXPOSURE);
        ui.checkbox(&mut self.ui_state.display.rolloff, "roll off highlights")
            .on_hover_text(tips::ROLLOFF);
    }

    fn export_section(&mut self, ui: &mut egui::Ui) {
        ui.heading("Export");
        let o = &mut self.ui_state.export;
        ui.horizontal(|ui| {
            ui.label("PNG/TIFF bits");
            ui.radio_value(&mut o.bits, None, "auto");
            ui.radio_value(&mut o.bits, Some(8), "8");
            ui.radio_value(&mut o.bits, Some(16), "16");
        });
        ui.horizontal(|ui| {
            ui.label("highlights");
            ui.radio_value(&mut o.highlights, Highlights::Clip, "clip");
            ui.radio_value(&mut o.highlights, Highlights::Rolloff, "roll off");
        });
        ui.checkbox(&mut o.exr_half, "EXR as half floats");
        ui.add(Slider::new(&mut o.jpeg_quality, 1..=100).text("JPEG quality"));
        let busy = self.exporting.is_some();
        if ui
            .add_enabled(
                self.doc.is_some() && !busy,
                egui::Button::new("Export…  (Ctrl+E)"),
            )
            .clicked()
        {
            self.export_dialog();
        }
    }

    pub(crate) fn status_bar(&mut self, ui: &mut egui::Ui) {
        egui::Panel::bottom("status").show(ui, |ui| {
            ui.horizontal(|ui| {
                if let (Some(doc), Some(h)) = (&self.doc, self.canvas.hover) {
                    let (w, hgt) = doc.size();
                    let (x, y) = (h[0].floor(), h[1].floor());
                    if x >= 0.0 && y >= 0.0 && (x as usize) < w && (y as usize) < hgt {
                        let (x, y) = (x as usize, y as usize);
                        let p = doc.image.get(x, y);
                        ui.monospace(format!(
                            "x {x:>5} y {y:>5}  RGB {:.4} {:.4} {:.4}  A {:.2}  mask {:.2}",
                            p[0],
                            p[1],
                            p[2],
                            p[3],
                            doc.mask.get(x, y)
                        ));
                        ui.separator();
                    }
                }
                ui.monospace(format!(
                    "{:.0}%",
                    self.canvas.view.zoom * ui.ctx().pixels_per_point() * 100.0
                ));
                ui.separator();
                if let Some(op) = &self.opening {
                    ui.add(egui::Spinner::new());
                    ui.label(format!("opening {}…", op.path.display()));
                    ui.separator();
                }
                let st = self.worker.status();
                if let Some(kind) = st.running {
                    ui.add(egui::Spinner::new());
                    let what = match kind {
                        JobKind::Preview => format!("preview 1/{}", st.factor.max(1)),
                        JobKind::Refine => "full resolution".to_string(),
                        JobKind::Export => "export".to_string(),
                    };
                    ui.label(format!("computing {} ({what})", st.stage));
                    ui.add(
                        egui::ProgressBar::new(st.fraction)
                            .desired_width(120.0)
                            .show_percentage(),
                    );
                } else if let Some(m) = &self.preview.maps {
                    let res = if m.geometry.factor == 1 {
                        "full resolution".to_string()
                    } else {
                        format!("preview 1/{}", m.geometry.factor)
                    };
                    ui.label(format!("maps: {res}"));
                }
                if let Some((stage, d)) = st.last_stage.as_ref().filter(|_| self.doc.is_some()) {
                    ui.separator();
                    ui.label(format!(
                        "last stage: {stage} {:.0} ms",
                        d.as_secs_f64() * 1000.0
                    ));
                }
                if let Some(e) = &self.preview.elapsed {
                    ui.label(format!("(job {:.0} ms)", e.as_secs_f64() * 1000.0));
                }
                if self.doc.as_ref().is_some_and(|d| d.is_dirty()) {
                    ui.separator();
                    ui.label("unsaved");
                }
            });
        });
    }

    /// The worker's error and recent notices, over the canvas's top.
    pub(crate) fn notices_ui(&mut self, ui: &mut egui::Ui) {
        let rect = self.canvas.rect;
        let mut y = rect.top() + 8.0;
        let mut lines: Vec<(Color32, String)> = Vec::new();
        if let Some(e) = &self.preview.error {
            let c = if self.preview.error_is_hint {
                HINT
            } else {
                ERROR
            };
            lines.push((c, e.clone()));
        }
        if let Some(m) = &self.preview.maps {
            for w in m.warnings.iter().filter(|w| w.contains("empty")) {
                lines.push((Color32::from_rgb(240, 200, 90), w.clone()));
            }
        }
        if let Some(d) = &self.doc {
            if d.params.projection.quad.is_none() {
                lines.push((
                    Color32::from_rgb(200, 220, 255),
                    "No quad yet: press Q and click its four corners on the receiving surface."
                        .into(),
                ));
            } else if let Some(Err(e)) = d
                .params
                .projection
                .quad
                .map(|q| caustics::projection::validate_quad(&q))
            {
                lines.push((Color32::from_rgb(255, 120, 100), e.to_string()));
            }
        }
        self.notices.retain(|n| {
            n.at.elapsed().as_secs_f32() < if n.level == Level::Error { 12.0 } else { 6.0 }
        });
        for n in &self.notices {
            let c = match n.level {
                Level::Info => Color32::from_rgb(200, 220, 255),
                Level::Warning => Color32::from_rgb(240, 200, 90),
                Level::Error => Color32::from_rgb(255, 120, 100),
            };
            lines.push((c, n.text.clone()));
        }
        if !self.notices.is_empty() {
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(500));
        }
        for (i, (c, text)) in lines.into_iter().enumerate() {
            let area = egui::Area::new(egui::Id::unique(("notice", i)))
                .order(egui::Order::Foreground)
                .fixed_pos(egui::pos2(rect.left() + 8.0, y))
                .interactable(false);
            let r = area.show(ui.ctx(), |ui| {
                egui::Frame::popup(ui.style()).show(ui, |ui| {
                    ui.set_max_width(rect.width() - 40.0);
                    ui.colored_label(c, text);
                });
            });
            y += r.response.rect.height() + 4.0;
        }
        if ui.ctx().input(|i| !i.raw.hovered_files.is_empty()) {
            ui.painter()
                .rect_filled(rect, 0.0, Color32::from_black_alpha(120));
            ui.painter().text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "Drop to open",
                egui::FontId::proportional(24.0),
                Color32::WHITE,
            );
        }
    }

    pub(crate) fn modals(&mut self, ctx: &egui::Context) {
        if let Some(ex) = &self.exporting {
            let mut cancel = false;
            egui::Modal::new(egui::Id::unique("export")).show(ctx, |ui| {
                ui.heading("Exporting");
                ui.label(ex.path.display().to_string());
                let st = self.worker.status();
                let f = if st.running == Some(JobKind::Export) {
                    st.fraction
                } else {
                    0.0
                };
                ui.label(format!(
                    "{} — {:.1} s",
                    if st.stage.is_empty() {
                        "waiting"
                    } else {
                        &st.stage
                    },
                    ex.started.elapsed().as_secs_f32()
                ));
                ui.add(egui::ProgressBar::new(f).show_percentage());
                cancel = ui.button("Cancel").clicked();
            });
            if cancel {
                self.worker.cancel_export();
            }
        }
        let Some(modal) = self.modal.take() else {
            return;
        };
        let mut keep = true;
        match modal {
            Modal::Unsaved { then } => {
                let mut choice = None;
                egui::Modal::new(egui::Id::unique("unsaved")).show(ctx, |ui| {
                    ui.heading("Unsaved changes");
                    ui.label("Save the changes to this project first?");
                    ui.horizontal(|ui| {
                        if ui.button("Save").clicked() {
                            choice = Some(0);
                        }
                        if ui.button("Discard").clicked() {
                            choice = Some(1);
                        }
                        if ui.button("Cancel").clicked() {
                            choice = Some(2);
                        }
                    });
                });
                match choice {
                    Some(0) => match self.save() {
                        Ok(true) => self.run_action(then),
                        Ok(false) if self.modal.is_none() => {
                            self.modal = Some(Modal::Unsaved { then })
                        }
                        Ok(false) => {}
                        Err(e) => self.notify(Level::Error, e),
                    },
                    Some(1) => {
                        if let Some(d) = self.doc.as_mut() {
                            d.mark_saved();
                        }
                        self.run_action(then);
                    }
                    Some(_) => {}
                    None => self.modal = Some(Modal::Unsaved { then }),
                }
            }
            Modal::Locate {
                project_path,
                project,
                mut typed,
            } => {
                let mut choice = None;
                egui::Modal::new(egui::Id::unique("locate")).show(ctx, |ui| {
                    ui.heading("Image not found");
                    ui.label(format!(
                        "The project {} refers to an image that no longer exists:\n{}",
                        project_path.display(),
                        project.image.display()
                    ));
                    ui.add(egui::TextEdit::singleline(&mut typed).desired_width(460.0));
                    ui.horizontal(|ui| {
                        if ui.button("Locate…").clicked() {
                            choice = Some(0);
                        }
                        if ui.button("Use this path").clicked() {
                            choice = Some(1);
                        }
                        if ui.button("Cancel").clicked() {
                            choice = Some(2);
                        }
                    });
                });
                let missing = project.image.clone();
                let path = std::path::PathBuf::from(typed.trim());
                self.modal = Some(Modal::Locate {
                    project_path,
                    project,
                    typed,
                });
                let picked = match choice {
                    Some(0) => {
                        let p = self.dialogs.locate(&missing);
                        if let Some(why) = self.dialogs.take_unavailable() {
                            self.notify(Level::Warning, why);
                        }
                        p
                    }
                    Some(1) => Some(path),
                    Some(_) => {
                        self.modal = None;
                        None
                    }
                    None => None,
                };
                if let Some(p) = picked {
                    if let Err(e) = self.locate_missing(&p) {
                        self.notify(Level::Error, e);
                    }
                }
            }
            Modal::Recovery(found) => {
                let mut choice = None;
                egui::Modal::new(egui::Id::unique("recovery")).show(ctx, |ui| {
                    ui.heading("Recover unsaved work?");
                    let ago = std::time::SystemTime::now()
                        .duration_since(std::time::UNIX_EPOCH)
                        .map_or(0, |d| d.as_secs())
                        .saturating_sub(found.info.saved_at);
                    ui.label(format!(
                        "The editor did not close cleanly. A recovery copy of the work on {} was saved {} min ago.",
                        found.info.image_path.display(),
                        ago / 60
                    ));
                    ui.horizontal(|ui| {
                        if ui.button("Recover").clicked() {
                            choice = Some(true);
                        }
                        if ui.button("Discard").clicked() {
                            choice = Some(false);
                        }
                    });
                });
                match choice {
                    Some(true) => self.recover(&found),
                    Some(false) => crate::settings::clear_recovery(&self.state_dir, found.info.pid),
                    None => self.modal = Some(Modal::Recovery(found)),
                }
            }
            Modal::PathEntry { purpose, mut text } => {
                let mut go = false;
                let (title, hint) = match purpose {
                    PathPurpose::Open => (
                        "Open a file by path",
                        "/path/to/image.png or project.caustics",
                    ),
                    PathPurpose::SaveProject => {
                        ("Save the project as", "/path/to/project.caustics")
                    }
                    PathPurpose::Export => (
                        "Export the composite to",
                        "/path/to/out.png (.jpg, .tif, .exr)",
                    ),
                };
                egui::Modal::new(egui::Id::unique("path entry")).show(ctx, |ui| {
                    ui.heading(title);
                    let r = ui.add(
                        egui::TextEdit::singleline(&mut text)
                            .desired_width(460.0)
                            .hint_text(hint),
                    );
                    if !r.has_focus() && !r.lost_focus() {
                        r.request_focus();
                    }
                    go = r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
                    ui.horizontal(|ui| {
                        go |= ui.button("OK").clicked();
                        if ui.button("Cancel").clicked() {
                            keep = false;
                        }
                    });
                });
                if go && !text.trim().is_empty() {
                    self.submit_path(purpose, std::path::PathBuf::from(text.trim()));
                } else if keep {
                    self.modal = Some(Modal::PathEntry { purpose, text });
                }
            }
        }
    }
}
