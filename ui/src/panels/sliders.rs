//! Every slider of the side panel, from two tables of descriptors (the edit's parameters,
//! and the session's brush, overlay, display and export settings), drawn by one function.
//! The tooltips say what each value does in the paper's terms.

use crate::state::UiState;
use caustics::edit::EditParams;
use caustics::lens::{SET_DISTANCE, SET_ELEVATION};
use egui::Slider;
use std::ops::RangeInclusive;

/// Where a slider sits in the side panel; [`sliders`] draws a group in table order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Group {
    /// The focused look's controls, shown in that mode.
    Lens,
    /// The light set by hand (the focused look, "light from the shadow" unchecked).
    LensLight,
    /// The hand-set light's distance, while it is not far.
    LensLightDistance,
    Map1,
    Map2,
    /// Beside the "θ* automatic" box, while θ* is set by hand.
    Theta,
    Light,
    Depth,
    Filter,
    /// Greyed out while a fixed threshold is set.
    NoiseK,
    /// Beside the "fixed T" box, while it is checked.
    NoiseT,
    Epsilon,
    Frame,
    /// The Glass panel's main controls (index, frosting, highlights).
    Glass,
    /// The Glass panel's "Shape and light" controls.
    GlassShape,
    Brush,
    Overlay,
    Display,
    Export,
}

/// One slider: what it edits in a `T`, and how it is drawn.
pub struct SliderSpec<T> {
    pub group: Group,
    /// Shown beside the slider (what the tests and screen readers find it by); "" for none.
    pub label: &'static str,
    /// Names the control in the undo history: a drag of one slider is one undo step.
    pub key: &'static str,
    pub tip: &'static str,
    pub range: RangeInclusive<f64>,
    pub logarithmic: bool,
    pub integer: bool,
    pub suffix: &'static str,
    /// A typed value may leave the range: the range is the useful part, not a limit.
    pub typed_beyond_range: bool,
    pub show_value: bool,
    pub get: fn(&T) -> f64,
    pub set: fn(&mut T, f64),
}

impl<T> SliderSpec<T> {
    const fn new(
        group: Group,
        label: &'static str,
        key: &'static str,
        tip: &'static str,
        range: RangeInclusive<f64>,
        get: fn(&T) -> f64,
        set: fn(&mut T, f64),
    ) -> Self {
        SliderSpec {
            group,
            label,
            key,
            tip,
            range,
            logarithmic: false,
            integer: false,
            suffix: "",
            typed_beyond_range: false,
            show_value: true,
            get,
            set,
        }
    }

    const fn logarithmic(mut self) -> Self {
        self.logarithmic = true;
        self
    }

    const fn integer(mut self) -> Self {
        self.integer = true;
        self
    }

    const fn suffix(mut self, suffix: &'static str) -> Self {
        self.suffix = suffix;
        self
    }

    const fn typed_beyond_range(mut self) -> Self {
        self.typed_beyond_range = true;
        self
    }

    const fn hide_value(mut self) -> Self {
        self.show_value = false;
        self
    }
}

/// The distance a hand-set light starts at when "far" is unchecked, object heights.
pub const LIGHT_NEAR_DEFAULT: f64 = 4.0;

/// Draws the sliders of `group` over `target`; returns the key of the one changed, if any.
pub fn sliders<T>(
    ui: &mut egui::Ui,
    table: &[SliderSpec<T>],
    group: Group,
    target: &mut T,
) -> Option<&'static str> {
    let mut changed = None;
    for s in table.iter().filter(|s| s.group == group) {
        let mut slider = Slider::from_get_set(s.range.clone(), |v| {
            if let Some(v) = v {
                (s.set)(target, v);
            }
            (s.get)(target)
        })
        .logarithmic(s.logarithmic)
        .suffix(s.suffix)
        .show_value(s.show_value);
        if s.integer {
            slider = slider.integer();
        }
        if !s.label.is_empty() {
            slider = slider.text(s.label);
        }
        if s.typed_beyond_range {
            slider = slider.clamping(egui::SliderClamping::Edits);
        }
        let r = ui.add(slider);
        let r = if s.tip.is_empty() {
            r
        } else {
            r.on_hover_text(s.tip)
        };
        if r.changed() {
            changed = Some(s.key);
        }
    }
    changed
}

pub(super) mod tips {
    pub const D: &str = "Number of directions d of the phase-symmetry map S (paper 3.2, eq. 1): \
        the log-Gabor bank uses d orientations θ_i = θ* + i·π/d. d = 1 gives one focused band; \
        large d gives the star-like rings of a lens. The paper's one user parameter, 1 to 20.";
    pub const ALPHA: &str = "Strength α_i of this map in eq. 3, Lc = L + Σ α_i S'_i: linear \
        luminance added per unit of the projected map S'.";
    pub const FEATHER: &str = "Width of the fade inside the quad's edge, as a fraction of the \
        map's frame (paper 3.3 warps S onto the quad): a hard cut looks painted.";
    pub const BLACK: &str = "Luminance below which the added light turns white instead of \
        taking the pixel's own chromaticity (the colour of a near-black pixel is noise).";
    pub const COMPRESSION: &str = "Sigmoid compression exponent n applied to the object's \
        luminance before filtering (paper 3.1 after Khan et al. 2006): tames highlights so they \
        do not read as bumps. 0 switches it off.";
    pub const SPATIAL: &str = "Spatial σ of the bilateral filter (Tomasi & Manduchi 1998) that \
        removes texture from the luminance before it becomes depth D(x, y), as a fraction of the \
        object's size.";
    pub const RANGE: &str = "Range σ of the bilateral filter, as a fraction of the object's \
        luminance spread: smaller keeps luminance edges, larger smooths across them.";
    pub const GAMMA: &str = "Reshaping exponent on the filtered, normalised luminance (paper \
        3.1): above 1 flattens the recovered depth, below 1 bulges it.";
    pub const LIFT: &str = "Depth of the object's darkest point, in [0, 1): \"dark is deep\" \
        (paper 3.1), but not infinitely deep.";
    pub const EDGE: &str = "Width of the fall of depth to 0 at the silhouette, as a fraction of \
        the object's size: rounds the object's profile.";
    pub const MASK_FEATHER: &str = "Blur radius of the mask (full-resolution pixels) before \
        depth is computed: softens a hard painted silhouette.";
    pub const NSCALE: &str = "Number of log-Gabor scales n (appendix A, Kovesi): more scales add \
        coarser wavelengths, up to min wavelength × mult^(n−1).";
    pub const MINWL: &str = "Smallest filter wavelength, as a fraction of the object's size: the \
        finest detail of the caustic pattern. Follows the object, so preview and export agree.";
    pub const MULT: &str = "Ratio between the wavelengths of successive scales.";
    pub const SIGMA_ONF: &str = "Bandwidth of each log-Gabor filter, σ/f0 on log frequency: \
        smaller values are broader in frequency.";
    pub const DTHETA: &str = "Angular overlap θ/σθ: orientation spacing over the angular \
        Gaussian's σ (the paper uses 1.2). Larger makes each orientation's filter narrower.";
    pub const K: &str = "Noise threshold factor k: T = μR + k·σR is subtracted per orientation \
        (eq. 1, paper: 2 or 3). Too high and the map comes out empty.";
    pub const EPS: &str = "ε in the denominator of eq. 1, Σ A + ε: keeps S from exploding where \
        there is no energy (paper: 0.01 for depth in [0, 1]).";
    pub const MARGIN: &str = "The map's frame is the object's bounding box grown by this \
        fraction of its size: the symmetry response extends beyond the silhouette. The frame's \
        corners are what the quad's corners receive.";
    pub const PAD: &str = "Zero padding of the FFT frame, in units of the largest wavelength, \
        against the wrap-around of the periodic FFT.";
    pub const EXPOSURE: &str = "Display exposure in stops. Only the view changes; the data stay \
        linear and the export is not affected.";
    pub const BRUSH_SIZE: &str = "Brush radius in image pixels ([ and ] change it).";
    pub const HARDNESS: &str =
        "1: hard edge; lower values fade the brush's edge over more of its radius.";
    pub const THETA: &str = "θ*: the direction of highest d = 1 symmetry over the object \
        (paper 3.2), where the d orientations start. Automatic searches it; uncheck to set it \
        by hand.";
    pub const LIGHT_AUTO: &str = "Find the light from the shadow under the quad (its \
        direction, elevation and distance). Uncheck to set it by hand, starting from the one \
        found: for a shadow cut off by the photo's edge, hidden behind the object, or \
        misread.";
    pub const LIGHT_DIRECTION: &str = "Where the object's shadow runs from its base in the \
        photo, degrees anticlockwise from the right (90: away from the camera, 270: \
        towards it). The caustic falls inside that shadow.";
    pub const LIGHT_ELEVATION: &str = "How high the light stands above the table, seen from \
        the object's middle: low lights throw long shadows and carry the caustic farther \
        out.";
    pub const LIGHT_FAR: &str = "A far light (the sun, a distant window): parallel rays. \
        Uncheck for a lamp a few object heights away, whose shadow widens and whose caustic \
        focuses farther out.";
    pub const LIGHT_DISTANCE: &str = "The lamp's distance from the object's middle, in \
        object heights.";
    pub const FOCUS: &str = "How sharply the glass gathers the light: 0 soft (the light spread \
        over an eighth of the object), 1 as sharp as a clear, smooth glass makes it.";
    pub const STRENGTH: &str = "The share of the light the object keeps from its shadow that \
        comes back focused: the glass's transmittance. 1 returns all of it; the result looks \
        the same at any exposure of the photo.";
    pub const IOR: &str = "Index of refraction of the glass (1.5 for common glass, 1.33 water, \
        2.4 diamond): higher bends the light more and focuses it nearer the object.";
    pub const TEXTURE: &str = "How much the phase-symmetry maps (d, α) texture the focused \
        light: 0 plain light, 1 fully patterned by the maps.";
    pub const GLOW: &str = "How much of the broad, dim light beside the bright cores is kept: \
        0 only the focused cores and crescents, 1 all the light that passes the glass.";
    pub const GLASS_IOR: &str = "Index of refraction of the glass (1 bends nothing, 1.33 water, \
        1.5 common glass, 2.4 diamond): how much what is behind the object is displaced as it \
        is seen through it. The same index focuses the caustic (one object, one index).";
    pub const FROST: &str = "0 clear … 1 frosted: blurs what is seen through the glass, up to \
        5 % of the object's size (ground or sandblasted glass).";
    pub const HIGHLIGHTS: &str = "The share of the photographed object's own highlights kept on \
        the glass (what rises above its smooth shading): 1 keeps the photo's reflections of the \
        lights, 0 a glass that reflects nothing but its rim.";
    pub const REFRACTION: &str = "How far the view ray is bent through the body: the lookup's \
        displacement is this times the body's thickness times the refracted ray's slope.";
    pub const THICKNESS: &str = "The body's thickness at its deepest point, as a fraction of its \
        width: thicker glass bends and absorbs more.";
    pub const REFLECTION: &str = "The Fresnel rim: the light the glass reflects at grazing \
        angles, as a multiple of the surroundings' mean colour.";
    pub const SMOOTHING: &str = "The recovered depth is smoothed by this fraction of the body's \
        width before its normals are taken: the photo's grain would show through the glass.";
    pub const SILHOUETTE: &str = "The share of the body's shape taken from its outline (a round \
        profile) rather than from the shading's \"dark is deep\" relief: 0 the recovered depth \
        alone, 1 the outline alone.";
    pub const FIXED_T: &str =
        "Use a fixed noise threshold T instead of Kovesi's automatic estimate.";
}

type P = EditParams;

/// The edit's parameters, in the panel's order.
#[rustfmt::skip]
pub static PARAMS: [SliderSpec<P>; 32] = [
    SliderSpec::new(Group::Lens, "focus", "lens.focus", tips::FOCUS, 0.0..=1.0,
        |p: &P| p.lens.focus, |p: &mut P, v| p.lens.focus = v),
    SliderSpec::new(Group::Lens, "strength", "lens.strength", tips::STRENGTH, 0.0..=2.0,
        |p: &P| p.lens.strength, |p: &mut P, v| p.lens.strength = v).typed_beyond_range(),
    SliderSpec::new(Group::Lens, "index of refraction", "lens.ior", tips::IOR, 1.1..=2.5,
        |p: &P| p.lens.ior, |p: &mut P, v| p.lens.ior = v),
    SliderSpec::new(Group::Lens, "texture", "lens.texture", tips::TEXTURE, 0.0..=1.0,
        |p: &P| p.lens.texture, |p: &mut P, v| p.lens.texture = v),
    SliderSpec::new(Group::Lens, "glow", "lens.glow", tips::GLOW, 0.0..=1.0,
        |p: &P| p.lens.glow, |p: &mut P, v| p.lens.glow = v),
    SliderSpec::new(Group::LensLight, "shadow direction", "lens.light.direction",
        tips::LIGHT_DIRECTION, 0.0..=360.0,
        |p: &P| p.lens.light.unwrap_or_default().direction,
        |p: &mut P, v| p.lens.light.get_or_insert_with(Default::default).direction = v)
        .suffix("°"),
    SliderSpec::new(Group::LensLight, "elevation", "lens.light.elevation",
        tips::LIGHT_ELEVATION, SET_ELEVATION.0..=SET_ELEVATION.1,
        |p: &P| p.lens.light.unwrap_or_default().elevation,
        |p: &mut P, v| p.lens.light.get_or_insert_with(Default::default).elevation = v)
        .suffix("°"),
    SliderSpec::new(Group::LensLightDistance, "distance", "lens.light.distance",
        tips::LIGHT_DISTANCE, SET_DISTANCE.0..=20.0,
        |p: &P| p.lens.light.unwrap_or_default().distance.unwrap_or(LIGHT_NEAR_DEFAULT),
        |p: &mut P, v| p.lens.light.get_or_insert_with(Default::default).distance = Some(v))
        .logarithmic()
        .suffix(" heights")
        .typed_beyond_range(),
    SliderSpec::new(Group::Map1, "d (directions)", "map1.d", tips::D, 1.0..=20.0,
        |p: &P| p.maps[0].d as f64, |p: &mut P, v| p.maps[0].d = v.round() as u32).integer(),
    SliderSpec::new(Group::Map1, "α (strength)", "map1.alpha", tips::ALPHA, 0.0..=4.0,
        |p: &P| p.maps[0].alpha, |p: &mut P, v| p.maps[0].alpha = v).typed_beyond_range(),
    SliderSpec::new(Group::Map2, "d (directions)", "map2.d", tips::D, 1.0..=20.0,
        |p: &P| p.maps[1].d as f64, |p: &mut P, v| p.maps[1].d = v.round() as u32).integer(),
    SliderSpec::new(Group::Map2, "α (strength)", "map2.alpha", tips::ALPHA, 0.0..=4.0,
        |p: &P| p.maps[1].alpha, |p: &mut P, v| p.maps[1].alpha = v).typed_beyond_range(),
    SliderSpec::new(Group::Theta, "", "theta", tips::THETA, 0.0..=180.0,
        |p: &P| p.theta.unwrap_or(0.0), |p: &mut P, v| p.theta = Some(v)).suffix("°"),
    SliderSpec::new(Group::Light, "edge feather", "feather", tips::FEATHER, 0.0..=0.5,
        |p: &P| p.projection.feather, |p: &mut P, v| p.projection.feather = v),
    SliderSpec::new(Group::Depth, "compression n", "depth.compression", tips::COMPRESSION,
        0.0..=4.0, |p: &P| p.depth.compression, |p: &mut P, v| p.depth.compression = v),
    SliderSpec::new(Group::Depth, "bilateral spatial σ", "depth.spatial", tips::SPATIAL,
        0.0..=0.3, |p: &P| p.depth.spatial_sigma, |p: &mut P, v| p.depth.spatial_sigma = v),
    SliderSpec::new(Group::Depth, "bilateral range σ", "depth.range", tips::RANGE, 0.01..=5.0,
        |p: &P| p.depth.range_sigma, |p: &mut P, v| p.depth.range_sigma = v).logarithmic(),
    SliderSpec::new(Group::Depth, "reshape γ", "depth.gamma", tips::GAMMA, 0.1..=5.0,
        |p: &P| p.depth.gamma, |p: &mut P, v| p.depth.gamma = v).logarithmic(),
    SliderSpec::new(Group::Depth, "lift", "depth.lift", tips::LIFT, 0.0..=0.95,
        |p: &P| p.depth.lift, |p: &mut P, v| p.depth.lift = v),
    SliderSpec::new(Group::Depth, "edge falloff", "depth.edge", tips::EDGE, 0.0..=0.5,
        |p: &P| p.depth.edge_falloff, |p: &mut P, v| p.depth.edge_falloff = v),
    SliderSpec::new(Group::Depth, "mask feather px", "depth.feather", tips::MASK_FEATHER,
        0.0..=50.0, |p: &P| p.depth.feather, |p: &mut P, v| p.depth.feather = v),
    SliderSpec::new(Group::Filter, "scales n", "filter.nscale", tips::NSCALE, 1.0..=8.0,
        |p: &P| p.filter.nscale as f64, |p: &mut P, v| p.filter.nscale = v.round() as u32)
        .integer(),
    SliderSpec::new(Group::Filter, "min wavelength", "filter.minwl", tips::MINWL, 0.005..=0.3,
        |p: &P| p.filter.min_wavelength, |p: &mut P, v| p.filter.min_wavelength = v)
        .logarithmic(),
    SliderSpec::new(Group::Filter, "scale ratio", "filter.mult", tips::MULT, 1.2..=4.0,
        |p: &P| p.filter.mult, |p: &mut P, v| p.filter.mult = v),
    SliderSpec::new(Group::Filter, "σ/f0", "filter.sigma_onf", tips::SIGMA_ONF, 0.3..=0.9,
        |p: &P| p.filter.sigma_onf, |p: &mut P, v| p.filter.sigma_onf = v),
    SliderSpec::new(Group::Filter, "θ/σθ", "filter.dtheta", tips::DTHETA, 0.5..=3.0,
        |p: &P| p.filter.dtheta_on_sigma, |p: &mut P, v| p.filter.dtheta_on_sigma = v),
    SliderSpec::new(Group::NoiseK, "noise k", "filter.k", tips::K, 0.0..=10.0,
        |p: &P| p.filter.k, |p: &mut P, v| p.filter.k = v),
    SliderSpec::new(Group::NoiseT, "", "filter.t", tips::FIXED_T, 0.0..=1.0,
        |p: &P| p.filter.noise_threshold.unwrap_or(0.0),
        |p: &mut P, v| p.filter.noise_threshold = Some(v)).logarithmic(),
    SliderSpec::new(Group::Epsilon, "ε", "filter.eps", tips::EPS, 1e-4..=0.5,
        |p: &P| p.filter.epsilon, |p: &mut P, v| p.filter.epsilon = v).logarithmic(),
    SliderSpec::new(Group::Frame, "margin", "frame.margin", tips::MARGIN, 0.0..=1.0,
        |p: &P| p.frame.margin, |p: &mut P, v| p.frame.margin = v),
    SliderSpec::new(Group::Frame, "FFT padding", "frame.pad", tips::PAD, 0.0..=6.0,
        |p: &P| p.frame.pad, |p: &mut P, v| p.frame.pad = v),
    SliderSpec::new(Group::Frame, "black level", "black_level", tips::BLACK, 1e-4..=0.1,
        |p: &P| p.composite.black_level as f64,
        |p: &mut P, v| p.composite.black_level = v as f32).logarithmic(),
];

/// The Glass panel's sliders (the selected layer's `glass` and the index it shares with the
/// caustic, `lens.ior`: the same value as the Caustic section's slider, under the same
/// undo key).
#[rustfmt::skip]
pub static GLASS: [SliderSpec<P>; 8] = [
    SliderSpec::new(Group::Glass, "index of refraction", "lens.ior", tips::GLASS_IOR, 1.0..=2.5,
        |p: &P| p.lens.ior, |p: &mut P, v| p.lens.ior = v),
    SliderSpec::new(Group::Glass, "frosting", "glass.frost", tips::FROST, 0.0..=1.0,
        |p: &P| p.glass.frost, |p: &mut P, v| p.glass.frost = v),
    SliderSpec::new(Group::Glass, "highlights kept", "glass.highlights", tips::HIGHLIGHTS,
        0.0..=1.0, |p: &P| p.glass.highlights, |p: &mut P, v| p.glass.highlights = v),
    SliderSpec::new(Group::GlassShape, "refraction", "glass.refraction", tips::REFRACTION,
        0.0..=10.0, |p: &P| p.glass.refraction, |p: &mut P, v| p.glass.refraction = v),
    SliderSpec::new(Group::GlassShape, "thickness", "glass.thickness", tips::THICKNESS,
        0.0..=4.0, |p: &P| p.glass.thickness, |p: &mut P, v| p.glass.thickness = v),
    SliderSpec::new(Group::GlassShape, "rim reflection", "glass.reflection", tips::REFLECTION,
        0.0..=4.0, |p: &P| p.glass.reflection, |p: &mut P, v| p.glass.reflection = v),
    SliderSpec::new(Group::GlassShape, "smoothing", "glass.smoothing", tips::SMOOTHING,
        0.0..=0.5, |p: &P| p.glass.smoothing, |p: &mut P, v| p.glass.smoothing = v),
    SliderSpec::new(Group::GlassShape, "from the outline", "glass.silhouette", tips::SILHOUETTE,
        0.0..=1.0, |p: &P| p.glass.silhouette, |p: &mut P, v| p.glass.silhouette = v),
];

type U = UiState;

/// The session's settings that have sliders.
#[rustfmt::skip]
pub static SESSION: [SliderSpec<U>; 5] = [
    SliderSpec::new(Group::Brush, "brush size", "brush.radius", tips::BRUSH_SIZE, 0.5..=500.0,
        |u: &U| u.brush.radius as f64, |u: &mut U, v| u.brush.radius = v as f32).logarithmic(),
    SliderSpec::new(Group::Brush, "hardness", "brush.hardness", tips::HARDNESS, 0.0..=1.0,
        |u: &U| u.brush.hardness as f64, |u: &mut U, v| u.brush.hardness = v as f32),
    SliderSpec::new(Group::Overlay, "opacity", "overlay.opacity", "", 0.05..=1.0,
        |u: &U| u.overlay_opacity as f64, |u: &mut U, v| u.overlay_opacity = v as f32)
        .hide_value(),
    SliderSpec::new(Group::Display, "exposure (EV)", "display.exposure", tips::EXPOSURE,
        -8.0..=8.0, |u: &U| u.display.exposure as f64,
        |u: &mut U, v| u.display.exposure = v as f32),
    SliderSpec::new(Group::Export, "JPEG quality", "export.jpeg_quality", "", 1.0..=100.0,
        |u: &U| u.export.jpeg_quality as f64,
        |u: &mut U, v| u.export.jpeg_quality = v.round() as u8).integer(),
];

#[cfg(test)]
mod tests {
    use super::*;

    /// Each slider reads and writes one value of its own: set to either end of its range, it
    /// reads that end back and no other slider of the table sees a change.
    fn each_slider_owns_one_value<T: Clone + PartialEq>(table: &[SliderSpec<T>], start: T) {
        for (i, a) in table.iter().enumerate() {
            assert!(
                table[..i].iter().all(|b| b.key != a.key),
                "{}: the key is taken",
                a.key
            );
            let now = (a.get)(&start);
            assert!(
                a.range.contains(&now),
                "{}: the default {now} is outside {:?}",
                a.key,
                a.range
            );
            for end in [*a.range.start(), *a.range.end()] {
                let mut t = start.clone();
                (a.set)(&mut t, end);
                let got = (a.get)(&t);
                assert!(
                    (got - end).abs() <= 1e-6 * end.abs().max(1.0),
                    "{}: set {end}, read {got}",
                    a.key
                );
                if got != now {
                    assert!(t != start, "{}: the change is not in the value", a.key);
                }
                for b in table.iter().filter(|b| b.key != a.key) {
                    assert_eq!(
                        (b.get)(&t),
                        (b.get)(&start),
                        "setting {} changed {}",
                        a.key,
                        b.key
                    );
                }
            }
        }
    }

    #[test]
    fn every_parameter_slider_edits_its_own_parameter() {
        each_slider_owns_one_value(&PARAMS, EditParams::default());
    }

    #[test]
    fn every_glass_slider_edits_its_own_parameter() {
        each_slider_owns_one_value(&GLASS, EditParams::default());
        // The ranges are the engine's: every end of every slider validates.
        for s in &GLASS {
            for end in [*s.range.start(), *s.range.end()] {
                let mut p = EditParams::default();
                p.glass.enabled = true;
                (s.set)(&mut p, end);
                p.validate()
                    .unwrap_or_else(|e| panic!("{} = {end}: {e}", s.key));
            }
        }
    }

    #[test]
    fn every_session_slider_edits_its_own_setting() {
        each_slider_owns_one_value(&SESSION, UiState::default());
    }
}
