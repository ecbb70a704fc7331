//! The focused look: the light a glass object withholds from its shadow, sent through a glass
//! body recovered from its silhouette and gathered where real glass would focus it.
//!
//! The paper's eq. 1 gives a texture but no place: its brightest feature is a ring along the
//! silhouette (the depth falls to 0 there), spread over the whole quad. Real glass on a table
//! gathers the light that would have lit its shadow into cores, crescents and filaments
//! near its base. This module models exactly what that needs and no more:
//!
//! 1. [`proxy`]: a glass body of revolution from the mask (one radius per image row about a
//!    vertical axis), standing on the floor at the mask's lowest point; a sphere where the
//!    silhouette is a disc; or, where the silhouette is a box's hexagon, a block
//!    ([`cuboid`]), whose flat faces shift the light aside as broad polygons instead of
//!    focusing it;
//! 2. [`shadow`]: the visible shadow (the cast shadow [`crate::shadow`] finds, less any
//!    part of it that never reaches the quad; else the dark part of the quad) and the
//!    light it withholds (lit floor against shadowed floor, so the strength reads as
//!    transmittance at any exposure);
//! 3. [`light`]: the light's azimuth, elevation and distance (parallel, or a lamp a few
//!    object heights away), chosen so the body's straight shadow covers that shadow
//!    (intersection over union on a coarse raster), or set by the artist
//!    ([`LightSetting`]) where the shadow misleads the fit;
//! 4. [`trace`]: rays from the light (parallel, or from a lamp's point when the shadow
//!    says the light is near) refracted in and out of the body (Snell, Fresnel, total
//!    internal reflection), landing on the floor, splatted into an image-space grid with the
//!    energy each carried, blurred by the focus control.
//!
//! The phase-symmetry maps of eq. 1 stay the texture of that light: each map becomes
//! `light × ((1 − τ) + τ S / mean S)` in the map's own frame, so the projection, the GPU
//! preview and the composite downstream work unchanged. The camera is modelled as
//! orthographic with a fixed downward tilt ([`CAMERA_TILT_DEG`]); the light as distant unless
//! its shadow widens like a near lamp's ([`light`]).

pub mod cuboid;
pub mod light;
pub mod proxy;
pub mod shadow;
pub mod trace;

use crate::projection::{Homography, Quad};
use crate::raster::{Image, Plane};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// The camera's assumed downward tilt: tabletop photographs are taken from a little above
/// the table (15–35°); the body's heights and the floor's foreshortening follow from it.
/// Chosen on the tune half of the reference scenes (20°, 25°, 30° tried: 30° gave the
/// smallest light-direction error there, 11° on average).
pub const CAMERA_TILT_DEG: f64 = 30.0;

/// The samples of its own profile a body of revolution's profile is smoothed over before
/// the light goes through it ([`proxy::Body::smoothed`], at [`PROFILE_UPSAMPLE`] times its
/// samples). The silhouette's rows give whole-pixel radii, a staircase of one step per row
/// (about one sample of the profile), and each step refracts its own thin band of light:
/// the caustic came out as parallel streaks where the traced one is one smooth crescent
/// (the README's "The profile smoothed" has the figures). Chosen on the tune half of the
/// reference scenes, against the raw profile (0), whose torus and cube missed the paper
/// mode's offset (0.056 against 0.053): at 1 every target is met on the tune half's
/// averages and on 5 of its 8 scenes (4 before): solids 0.71, 0.49, 0.083, 0.111
/// (concentration, r, offset, silhouette; raw 0.73, 0.54, 0.061, 0.125), torus and cube
/// 0.72, 0.38, 0.047 (raw 0.72, 0.48, 0.056). 0.5 left the torus and cube's offset at
/// 0.086; 2 gave 0.74, 0.46, 0.069 and 0.72, 0.44, 0.052, as good on the targets; 1 is the
/// smallest that merges the rows' steps.
pub const PROFILE_SMOOTHING: f64 = 1.0;

/// The factor a body of revolution's profile is resampled by before it is smoothed, for the
/// focused light and for the glass's view through the same body.
pub const PROFILE_UPSAMPLE: usize = 4;

/// The exponent the shaped light of a body of revolution is raised to, its energy kept
/// ([`trace::sharpen_cores`]): 1, the light as traced. Through the raw, stepped profile the
/// cores came out broader than a real glass's, and 1.25 brought the tune solids' mean
/// concentration (0.61 at 1) to the traced caustics' own (0.70); through the smoothed
/// profile ([`PROFILE_SMOOTHING`]) the cores are compact already: 0.71 at 1, and 1.1 and
/// 1.25 raised it to 0.74 and 0.77 while r fell from 0.49 to 0.48 and 0.46.
pub const CORE_CONTRAST: f32 = 1.0;

/// [`CORE_CONTRAST`] for a block ([`cuboid`]): its faces shift the light of the top face
/// aside as a broad polygon, with no core for the glow's cut to find, so the light is
/// raised further to bring out where those polygons overlap. 2 was chosen on the tune
/// half's cube as the smallest exponent tried (1.25, 1.5, 2, 3) whose concentration passes
/// the paper mode's (0.41): 0.39, 0.40, 0.43, 0.51; r falls with it (0.64, 0.63, 0.58,
/// 0.42), and the peak offset (0.043) does not change.
pub const BLOCK_CONTRAST: f32 = 2.0;

/// Which look the edit computes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// The paper's eq. 1 maps warped onto the quad, as published.
    Paper,
    /// The light focused through a glass body recovered from the silhouette ([`crate::lens`]).
    #[default]
    Focused,
}

impl Mode {
    pub fn name(self) -> &'static str {
        match self {
            Mode::Paper => "paper",
            Mode::Focused => "focused",
        }
    }

    pub fn parse(s: &str) -> Option<Mode> {
        match s {
            "paper" => Some(Mode::Paper),
            "focused" => Some(Mode::Focused),
            _ => None,
        }
    }
}

/// The focused mode's controls.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LensParams {
    /// 0 soft … 1 sharp: the blur of the gathered light, from 12 % of the object's size
    /// down to the tracing's own resolution. The default 0.8 was chosen on the tune half of
    /// the reference scenes (0.6, 0.8, 0.9, 0.95 tried: 0.6 too soft; 0.95 concentrates the
    /// solids of revolution a little more but halves the torus and cube's concentration).
    pub focus: f64,
    /// The share of the withheld light that comes back focused (transmittance): 1 returns
    /// all of it. Multiplies the maps' α's, which in this mode only mix the two textures.
    pub strength: f64,
    /// The glass's index of refraction (1 bends nothing: no caustic gathers, and the glass
    /// stage shows the background unbent).
    pub ior: f64,
    /// τ: how much the symmetry map modulates the light (0 plain light, 1 fully textured).
    /// 0.5 on the tune half: 0.25 correlates a little better but concentrates less.
    pub texture: f64,
    /// How much of the broad, dim transmitted light is kept beside the focused cores
    /// (0 cores only, 1 all of it): see [`trace::suppress_glow`].
    pub glow: f64,
    /// The light set by hand; `None` fits it to the shadow in the quad ([`light::fit`]).
    /// For the photo whose shadow misleads the fit, or has none to fit.
    pub light: Option<LightSetting>,
    /// The shape of the glass body the light goes through: told from the silhouette, or
    /// chosen.
    pub shape: BodyShape,
}

/// The shape of the glass body the focused light goes through.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BodyShape {
    /// A block where the silhouette is a box's ([`cuboid::BoxFit::is_block`]), else a body of
    /// revolution (a sphere where the silhouette is a disc, [`proxy::Body::sphere`]).
    #[default]
    Auto,
    /// A body of revolution whatever the silhouette (a glass, a bottle, a vase; a sphere where
    /// the silhouette is a disc).
    Turned,
    /// The box that best matches the silhouette, however loosely (a block whose mask was
    /// painted roughly, or whose outline is broken).
    Block,
}

impl BodyShape {
    pub fn name(self) -> &'static str {
        match self {
            BodyShape::Auto => "auto",
            BodyShape::Turned => "turned",
            BodyShape::Block => "block",
        }
    }

    pub fn parse(s: &str) -> Option<BodyShape> {
        match s {
            "auto" => Some(BodyShape::Auto),
            "turned" => Some(BodyShape::Turned),
            "block" => Some(BodyShape::Block),
            _ => None,
        }
    }
}

/// A light set by hand, in the terms the artist sees it in the photo.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LightSetting {
    /// Where the shadow runs from the object's base in the image, degrees anticlockwise
    /// from image right (90: straight up the image, away from the camera).
    pub direction: f64,
    /// The light's elevation above the floor, seen from the object's middle, degrees.
    pub elevation: f64,
    /// The light's distance from the object's middle in object heights; `None` for a far
    /// (parallel) light such as the sun.
    pub distance: Option<f64>,
}

impl Default for LightSetting {
    fn default() -> Self {
        LightSetting {
            direction: 45.0,
            elevation: 45.0,
            distance: None,
        }
    }
}

/// The elevations a light set by hand may take, degrees: below 5° its shadow runs off any
/// photo, above 85° it stands under the object.
pub const SET_ELEVATION: (f64, f64) = (5.0, 85.0);
/// The distances a light set by hand may take, object heights: nearer than 1.2 it would
/// stand inside the object's own bounding region.
pub const SET_DISTANCE: (f64, f64) = (1.2, 1000.0);

impl LightSetting {
    /// The fitted-light form of this setting, for a camera tilted down by `tilt`: the
    /// image direction taken back onto the floor (the inverse of
    /// [`light::LightFit::image_direction_deg`]); `iou` left at 0.
    pub fn to_fit(&self, tilt: f64) -> light::LightFit {
        light::LightFit {
            azimuth: light::floor_azimuth(self.direction, tilt.sin())
                .rem_euclid(std::f64::consts::TAU),
            elevation: self.elevation.to_radians(),
            iou: 0.0,
            distance: self.distance.unwrap_or(f64::INFINITY),
        }
    }

    /// The setting that gives `fit` (to start the hand-set light where the fit found it).
    pub fn from_fit(fit: &light::LightFit, tilt: f64) -> LightSetting {
        LightSetting {
            direction: fit.image_direction_deg(tilt.sin()),
            elevation: fit
                .elevation
                .to_degrees()
                .clamp(SET_ELEVATION.0, SET_ELEVATION.1),
            distance: fit
                .distance
                .is_finite()
                .then(|| fit.distance.clamp(SET_DISTANCE.0, SET_DISTANCE.1)),
        }
    }
}

impl Default for LensParams {
    fn default() -> Self {
        LensParams {
            focus: 0.8,
            strength: 1.0,
            ior: 1.5,
            texture: 0.5,
            glow: 0.0,
            light: None,
            shape: BodyShape::Auto,
        }
    }
}

impl LensParams {
    pub fn validate(&self) -> Result<()> {
        let check = |name: &'static str, v: f64, lo: f64, hi: f64, what: &str| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(Error::param(name, v, what))
            }
        };
        check("lens.focus", self.focus, 0.0, 1.0, "must be in [0, 1]")?;
        check(
            "lens.strength",
            self.strength,
            0.0,
            100.0,
            "must be in [0, 100]",
        )?;
        check("lens.ior", self.ior, 1.0, 3.0, "must be in [1, 3]")?;
        check("lens.texture", self.texture, 0.0, 1.0, "must be in [0, 1]")?;
        check("lens.glow", self.glow, 0.0, 1.0, "must be in [0, 1]")?;
        if let Some(l) = &self.light {
            check(
                "lens.light.direction",
                l.direction,
                -360.0,
                720.0,
                "must be in [-360, 720] degrees",
            )?;
            let (lo, hi) = SET_ELEVATION;
            check(
                "lens.light.elevation",
                l.elevation,
                lo,
                hi,
                &format!("must be in [{lo}, {hi}] degrees"),
            )?;
            if let Some(d) = l.distance {
                let (lo, hi) = SET_DISTANCE;
                check(
                    "lens.light.distance",
                    d,
                    lo,
                    hi,
                    &format!("must be in [{lo}, {hi}] object heights"),
                )?;
            }
        }
        Ok(())
    }
}

/// The gathered light of one edit, in image space.
#[derive(Clone, Debug)]
pub struct FocusedLight {
    /// Added luminance on a grid over the quad's bounding box, before the focus blur
    /// (`cell` full-resolution pixels per grid pixel, origin at `origin`).
    pub sharp: Plane,
    pub origin: [f64; 2],
    pub cell: f64,
    /// The light the object withholds from its shadow, per shadowed pixel.
    pub withheld: f64,
    /// Sum of the gathered light, luminance × full-resolution pixels.
    pub total: f64,
    /// The straight (unrefracted) shadow's area, full-resolution pixels.
    pub footprint_area: f64,
    /// The light used.
    pub light: light::LightFit,
    /// The block the light went through, where the silhouette is a box's ([`cuboid`]): its
    /// flat faces shift the light without focusing it, so all of it is the caustic, and
    /// none is glow to suppress.
    pub block: Option<cuboid::Cuboid>,
    /// The radius of the sphere the light went through, where the silhouette is a disc.
    pub sphere: Option<f64>,
    pub warnings: Vec<String>,
}

impl FocusedLight {
    /// The light after the focus blur and the glow control, on the same grid.
    pub fn shaped(&self, params: &LensParams, object_size: f64) -> Plane {
        let sigma_px = blur_sigma(params.focus, object_size, self.cell);
        let mut p = trace::gaussian_blur(&self.sharp, sigma_px / self.cell);
        let gamma = match self.block {
            Some(_) => BLOCK_CONTRAST,
            None => {
                trace::suppress_glow(&mut p, params.glow);
                CORE_CONTRAST
            }
        };
        trace::sharpen_cores(&mut p, gamma);
        p
    }

    /// The glass body the light went through, as the editor and the command line name it.
    pub fn body_label(&self) -> String {
        match &self.block {
            Some(c) => format!(
                "a block {:.0} × {:.0} × {:.0} px",
                2.0 * c.half[0],
                2.0 * c.half[1],
                c.height
            ),
            None => match self.sphere {
                Some(r) => format!("a sphere of radius {r:.0} px"),
                None => "a body of revolution".to_string(),
            },
        }
    }

    /// Luminance added at image point (x, y) (full-resolution pixels) by `shaped`.
    pub fn sample(&self, shaped: &Plane, x: f64, y: f64) -> f32 {
        shaped.sample_bilinear(
            ((x - self.origin[0]) / self.cell) as f32,
            ((y - self.origin[1]) / self.cell) as f32,
        )
    }
}

/// The blur of the gathered light, full-resolution pixels: focus 1 keeps the tracing's own
/// resolution (one grid cell), focus 0 spreads it over 12 % of the object.
pub fn blur_sigma(focus: f64, object_size: f64, cell: f64) -> f64 {
    let soft = 0.12 * object_size;
    cell + (1.0 - focus.clamp(0.0, 1.0)).powi(2) * soft
}

/// What the light's path depends on besides the quad: the glass body and the cast shadow.
#[derive(Clone, Debug)]
pub struct LensScene {
    pub body: proxy::Body,
    /// The cast shadow where it can be found (its region and direction guide the light's
    /// fit); a photo without one still gets its light placed from the quad.
    pub found: Option<crate::shadow::ShadowEstimate>,
    /// The mask's bounding box (pixels over 0.5), scanned once per mask.
    pub object_box: Option<crate::raster::Rect>,
}

/// The body (of the `shape` asked for) and the cast shadow of `mask`'s object in `image`.
pub fn scene(image: &Image, mask: &Plane, shape: BodyShape) -> Result<LensScene> {
    let body = proxy::Body::for_light(mask, CAMERA_TILT_DEG.to_radians(), shape)
        .ok_or(Error::EmptyMask)?
        .smoothed(PROFILE_UPSAMPLE, PROFILE_SMOOTHING);
    // The shadow finder counts only pixels over 0.5 as the object; a mask of fainter
    // coverage, which it refuses, simply has no cast shadow to guide the fit. Memory is
    // the one refusal passed on.
    let found = match crate::shadow::find_shadow(image, mask, &Default::default()) {
        Ok(r) => r.ok(),
        Err(e @ Error::OutOfMemory { .. }) => return Err(e),
        Err(_) => None,
    };
    let object_box = crate::raster::bounding_box(mask, 0.5);
    Ok(LensScene {
        body,
        found,
        object_box,
    })
}

/// Traces the light of an edit: the proxy from `mask`, the shadow and the light fitted inside
/// `quad`, the rays gathered on a grid of `cell` full-resolution pixels.
pub fn gather(
    image: &Image,
    mask: &Plane,
    quad: &Quad,
    params: &LensParams,
    cell: f64,
    ctl: &crate::control::Control,
) -> Result<FocusedLight> {
    let s = scene(image, mask, params.shape)?;
    gather_in(&s, image, mask, quad, params, cell, ctl)
}

/// [`gather`] with the scene's body and cast shadow already found.
pub fn gather_in(
    scene: &LensScene,
    image: &Image,
    mask: &Plane,
    quad: &Quad,
    params: &LensParams,
    cell: f64,
    ctl: &crate::control::Control,
) -> Result<FocusedLight> {
    params.validate()?;
    let tilt = CAMERA_TILT_DEG.to_radians();
    let body = &scene.body;
    let found = scene.found.as_ref();
    let mut warnings = Vec::new();
    let sh = shadow::estimate(image, mask, quad, found, scene.object_box)?;
    if let Some(w) = &sh.warning {
        warnings.push(w.clone());
    }
    ctl.check()?;
    let fit = match &params.light {
        Some(set) => {
            let mut l = set.to_fit(tilt);
            l.iou = light::overlap(body, &sh, &l);
            l
        }
        None => light::fit(body, &sh, quad, tilt),
    };
    if params.light.is_none() && fit.iou < 0.2 {
        warnings.push(format!(
            "the light's direction is uncertain: the best straight shadow overlaps the \
             shadow in the quad by {:.0} % only",
            100.0 * fit.iou
        ));
    }
    ctl.check()?;
    let traced = trace::trace(body, &fit, quad, params.ior, sh.withheld, cell, tilt)?;
    Ok(FocusedLight {
        sharp: traced.grid,
        origin: traced.origin,
        cell: traced.cell,
        withheld: sh.withheld,
        total: traced.total,
        footprint_area: traced.footprint_area,
        light: fit,
        block: body.cuboid,
        sphere: body.sphere,
        warnings,
    })
}

/// The focused version of one symmetry map, in the map's own frame (so that the projection
/// onto `quad` puts `light × texture` at each image pixel): `light(H(u, v)) × ((1 − τ) +
/// τ S(u, v) / mean S)`, with the mean over the map's non-zero pixels.
pub fn focused_map(
    map: &Plane,
    light: &FocusedLight,
    shaped: &Plane,
    quad: &Quad,
    texture: f64,
) -> Result<Plane> {
    let h = Homography::unit_square_to(quad)?;
    let (mut sum, mut n) = (0.0f64, 0usize);
    for &v in &map.data {
        if v > 0.0 {
            sum += v as f64;
            n += 1;
        }
    }
    let mean = if n > 0 { sum / n as f64 } else { 0.0 };
    let tau = if mean > 0.0 { texture } else { 0.0 };
    let (mw, mh) = (map.width as f64, map.height as f64);
    let mut out = Plane::new(map.width, map.height);
    for j in 0..map.height {
        for i in 0..map.width {
            let (u, v) = ((i as f64 + 0.5) / mw, (j as f64 + 0.5) / mh);
            let Some((x, y)) = h.apply(u, v) else {
                continue;
            };
            let l = light.sample(shaped, x, y);
            if l <= 0.0 {
                continue;
            }
            let s = if mean > 0.0 {
                map.get(i, j) as f64 / mean
            } else {
                1.0
            };
            out.set(i, j, l * ((1.0 - tau) + tau * s).max(0.0) as f32);
        }
    }
    Ok(out)
}
