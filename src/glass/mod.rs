//! Make it glass: the photographed opaque object turned transparent, after Khan et al.
//! 2006 ("Image-based material editing"), the step before the caustic in the paper's first
//! figure.
//!
//! 1. [`background`]: what the object hides, rebuilt from the photo around it (a
//!    multi-scale patch inpainting), keyed by the photo and the mask only;
//! 2. [`refract`] and [`view`]: that background seen through the object, half from each
//!    pixel's lookup displaced along the refracted view ray through the thickness the
//!    recovered depth gives (index 1 bends nothing; thin parts bend less than thick ones),
//!    half from the view ray traced through the focused light's glass body of revolution,
//!    or a block's box ([`TRACED_SHARE`]), standing, or lying when the photo shows a hole
//!    through the object ([`opening`]);
//! 3. [`specular`]: the opaque object's highlights kept (what rises above its
//!    diffuse shading) and a Fresnel rim that reflects more at grazing angles;
//! 4. [`tint`]: Beer–Lambert absorption with the thickness, and the frosting blur of what
//!    is seen through.
//!
//! Everything works on the pipe's frame (the object's box plus a margin) at the pipe's
//! factor; [`paste`] puts the result into the photo inside the mask, weighted by its
//! coverage, so pixels outside the mask are the photo's, bit for bit.

pub mod background;
pub mod lines;
pub mod opening;
pub mod refract;
pub mod specular;
pub mod tint;
pub mod view;

use crate::control::Control;
use crate::error::try_vec;
use crate::lens::proxy::Body;
use crate::raster::{luminance, Image, Plane, Rect};
use crate::{Error, Result};
use background::Role;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

const STAGE: &str = "glass";

/// The glass's controls. The index of refraction is the lens's (`LensParams::ior`): one
/// object, one index, for the caustic and for what is seen through it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GlassParams {
    /// Turn the object into glass (off: the photo is used as it is).
    pub enabled: bool,
    /// The glass's colour, linear RGB, as the transmittance at its thickest part (scaled so
    /// its largest component is 1); `None` takes the caustic's light colour
    /// (`composite.tint`), so glass and caustic agree unless told otherwise.
    pub tint: Option<[f32; 3]>,
    /// 0 clear … 1 frosted: the blur of what is seen through, up to σ = 5 % of the object.
    pub frost: f64,
    /// The share of the opaque object's highlights kept (0 none, 1 all).
    pub highlights: f64,
    /// How far the view ray is bent through the relief (the half of the view that the
    /// recovered depth gives; the traced half follows Snell alone): the lookup's
    /// displacement is this times the body's thickness times the refracted ray's slope.
    pub refraction: f64,
    /// The body's thickness at its deepest point, as a fraction of its width (the widest
    /// disc its silhouette holds: a sphere's diameter, a bottle's body).
    pub thickness: f64,
    /// The Fresnel rim's reflected light, as a multiple of the surroundings' mean colour.
    pub reflection: f64,
    /// The depth is smoothed by a Gaussian of this fraction of the body's width before
    /// the surface's normals are taken from it: the depth of a photographed object keeps its
    /// grain, and a grainy normal field shows as grain through the glass.
    pub smoothing: f64,
    /// The share of the body's shape taken from its silhouette (a round profile over the
    /// distance to the outline) rather than from the recovered depth: "dark is deep" gives
    /// the relief of the shading, which leans towards the light; the silhouette gives the
    /// body's bulk. 0 is the recovered depth alone.
    pub silhouette: f64,
    /// How the body the view is traced through stands: found from the photo, or told.
    pub body: BodyPose,
}

/// How the glass body stands on the floor ([`view::Pose`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BodyPose {
    /// Lying when the photo shows a hole through the object ([`opening::is_ring`]), else
    /// standing.
    #[default]
    Auto,
    /// Upright, one slice of the body per row of the mask (a bottle, a vase, a sphere).
    Standing,
    /// Lying flat, the lowest body the silhouette allows (a ring, a torus, a dish).
    Lying,
}

impl BodyPose {
    pub const ALL: [BodyPose; 3] = [BodyPose::Auto, BodyPose::Standing, BodyPose::Lying];

    /// The name the command line and the project file use.
    pub fn name(self) -> &'static str {
        match self {
            BodyPose::Auto => "auto",
            BodyPose::Standing => "standing",
            BodyPose::Lying => "lying",
        }
    }

    /// The pose of that name.
    pub fn parse(s: &str) -> Option<BodyPose> {
        BodyPose::ALL.into_iter().find(|p| p.name() == s)
    }
}

/// The defaults of refraction, reflection, smoothing and silhouette were chosen on the tune
/// half of the reference scenes only (`caustics bench --glass`; README): smoothing 0.03 →
/// 0.08 and silhouette 0 → 0.75 raised the mean SSIM from 0.45 to 0.52; refraction 0.5–3 and
/// thickness 0.25–1 were tried around 2 and 0.5, reflection 0–0.5 made little difference.
impl Default for GlassParams {
    fn default() -> Self {
        GlassParams {
            enabled: false,
            tint: None,
            frost: 0.0,
            highlights: 1.0,
            refraction: 2.0,
            thickness: 0.5,
            reflection: 0.1,
            smoothing: 0.08,
            silhouette: 0.75,
            body: BodyPose::Auto,
        }
    }
}

impl GlassParams {
    pub fn validate(&self) -> Result<()> {
        let check = |name: &'static str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(Error::param(name, v, format!("must be in [{lo}, {hi}]")))
            }
        };
        check("glass.frost", self.frost, 0.0, 1.0)?;
        check("glass.highlights", self.highlights, 0.0, 1.0)?;
        check("glass.refraction", self.refraction, 0.0, 10.0)?;
        check("glass.thickness", self.thickness, 0.0, 4.0)?;
        check("glass.reflection", self.reflection, 0.0, 4.0)?;
        check("glass.smoothing", self.smoothing, 0.0, 0.5)?;
        check("glass.silhouette", self.silhouette, 0.0, 1.0)?;
        if let Some(t) = self.tint {
            if t.iter().any(|c| !c.is_finite() || *c < 0.0) || t.iter().all(|c| *c <= 0.0) {
                return Err(Error::param(
                    "glass.tint",
                    format!("{t:?}"),
                    "components must be finite, ≥ 0 and not all 0",
                ));
            }
        }
        Ok(())
    }
}

/// The share of what the glass shows that comes from the view traced through the body of
/// revolution ([`view`]); the rest is the relief's view (the recovered depth's normals, one
/// refraction, [`refract`]). The traced view gets a thick lens right (a bottle's floor
/// inverted and squeezed, a sphere's upside down, the dark bands of total internal
/// reflection) where the body is turned; the relief's view is smooth and follows the
/// photo's own shading, and hedges where the body is not a solid of revolution (a cube) or
/// is one only roughly (a torus, whose hole the body lacks). On the tune half of the
/// reference scenes (`caustics bench --glass`), before a ring lay down, the relief's view
/// alone gave mean SSIM 0.523 and MAE 0.107, the traced one alone 0.440 and 0.088 (sharp,
/// and where its details are misplaced SSIM punishes them); shares 0.3, 0.5 and 0.7 gave
/// SSIM 0.535, 0.535, 0.528 and MAE 0.094, 0.087, 0.083: 0.5 is taken.
pub const TRACED_SHARE: f32 = 0.5;

/// The photo around the object and what it hides, on the pipe's grid: the region is the
/// frame grown by `margin` pipe pixels on every side.
#[derive(Clone, Debug)]
pub struct Background {
    pub width: usize,
    pub height: usize,
    /// Pipe pixels between the region's origin and the frame's.
    pub margin: usize,
    /// The photo, block-averaged to the pipe's factor.
    pub photo: Vec<[f32; 3]>,
    /// The photo with the hole rebuilt.
    pub filled: Vec<[f32; 3]>,
    /// The fringe's pixels ([`FRINGE`]) rebuilt: (index, colour). `filled`
    /// keeps the photo's there; [`Background::seen`] puts these in.
    pub fringe: Vec<(u32, [f32; 3])>,
    /// The mask's coverage, block-averaged.
    pub coverage: Vec<f32>,
    pub role: Vec<Role>,
    /// The mean colour of the photo around the object (what the rim reflects).
    pub surround: [f32; 3],
}

impl Background {
    /// What the glass shows through itself: `filled` with the fringe rebuilt too.
    pub fn seen(&self) -> Result<Vec<[f32; 3]>> {
        let mut v = try_vec(STAGE, self.filled.len(), [0f32; 3])?;
        v.copy_from_slice(&self.filled);
        for &(i, c) in &self.fringe {
            v[i as usize] = c;
        }
        Ok(v)
    }
}

/// The context around the frame that sources are taken from: half the object's size, in
/// full-resolution pixels, a multiple of 8 so every preview factor divides it.
pub fn context_pixels(object_size_full: f64) -> usize {
    ((0.5 * object_size_full / 8.0).ceil() as usize).max(1) * 8
}

/// The background stage: the region around `frame` (full-resolution pixels, grown by
/// `context` on every side, both multiples of `factor`) block-averaged by `factor`, and the
/// pixels under the mask rebuilt ([`background::inpaint`]). A block is a hole where any
/// of its pixels is covered, outside the photo where none of them is in it.
pub fn reconstruct(
    image: &Image,
    mask: &Plane,
    frame: Rect,
    context: usize,
    factor: usize,
    ctl: &Control,
) -> Result<Background> {
    let f = factor.max(1);
    let region = Rect::new(
        frame.x - context as i64,
        frame.y - context as i64,
        frame.width + 2 * context,
        frame.height + 2 * context,
    );
    let (w, h) = (region.width.div_ceil(f), region.height.div_ceil(f));
    crate::error::try_with_capacity::<u8>(
        "background",
        (w * h).saturating_mul(background::BYTES_PER_PIXEL),
    )?;
    let mut photo = try_vec("background", w * h, [0f32; 3])?;
    let mut coverage = try_vec("background", w * h, 0f32)?;
    let mut role = try_vec("background", w * h, Role::Outside)?;
    let (iw, ih) = (image.width as i64, image.height as i64);
    let (mut ssum, mut sn) = ([0f64; 3], 0usize);
    for y in 0..h {
        for x in 0..w {
            let (mut s, mut m, mut n, mut hole) = ([0f32; 3], 0f32, 0usize, false);
            for by in 0..f {
                let iy = region.y + (y * f + by) as i64;
                if iy < 0 || iy >= ih {
                    continue;
                }
                for bx in 0..f {
                    let ix = region.x + (x * f + bx) as i64;
                    if ix < 0 || ix >= iw {
                        continue;
                    }
                    let p = image.get(ix as usize, iy as usize);
                    let c = mask.get(ix as usize, iy as usize);
                    for k in 0..3 {
                        s[k] += p[k];
                    }
                    m += c;
                    n += 1;
                    hole |= c > 0.0;
                }
            }
            let i = y * w + x;
            if n > 0 {
                photo[i] = s.map(|v| v / n as f32);
                coverage[i] = m / n as f32;
                role[i] = if hole { Role::Hole } else { Role::Known };
                if !hole {
                    for k in 0..3 {
                        ssum[k] += photo[i][k] as f64;
                    }
                    sn += 1;
                }
            }
        }
    }
    let filled = background::inpaint(w, h, &photo, &role, ctl)?;
    let fringe = rebuild_fringe(&photo, &role, w, h, FRINGE.div_ceil(f).max(1))?;
    Ok(Background {
        width: w,
        height: h,
        margin: context / f,
        photo,
        filled,
        fringe,
        coverage,
        role,
        surround: ssum.map(|v| (v / sn.max(1) as f64) as f32),
    })
}

/// The known pixels this close to the object (full-resolution pixels; at least one pipe
/// pixel) are its fringe: a mask drawn by hand, or one that leaves out the object's
/// anti-aliased edge, misses its outline by a pixel or two, and the object's colour there
/// would be seen through the glass as a bright or dark line (the refraction magnifies and
/// bends it). The glass sees the fringe rebuilt ([`rebuild_fringe`]); the photo, the
/// Background view and the paste keep it as it is, and the hole's reconstruction never
/// takes its sources there ([`background`]'s guard). The reference scenes' masks (where the
/// particle tracer sees no floor) leave out 3 px of the object: on the tune ones the first
/// two rings outside the mask are as bright as the object's edge, the third half way to the
/// floor. Rebuilding the fringe raised the tune half's mean SSIM from 0.544 to 0.554 (every
/// scene rose); 2 and 5 px gave 0.554 too.
pub const FRINGE: usize = 3;

/// The fringe of `role`'s hole (the known pixels within `r` of it, Chebyshev) rebuilt: each
/// pixel the mean of the known pixels beyond the fringe within `2r` of it, so the floor just
/// outside the object runs on to the outline with its colour and without the object's (the
/// photo's own colour where none is that near). (index, colour) per fringe pixel. The work
/// follows the outline, not the region: a window round each of the hole's edge pixels, then
/// one round each fringe pixel.
fn rebuild_fringe(
    photo: &[[f32; 3]],
    role: &[Role],
    w: usize,
    h: usize,
    r: usize,
) -> Result<Vec<(u32, [f32; 3])>> {
    let window = |i: usize, k: usize| {
        let (x, y) = (i % w, i / w);
        let (x0, x1) = (x.saturating_sub(k), (x + k + 1).min(w));
        (y.saturating_sub(k)..(y + k + 1).min(h))
            .flat_map(move |yy| (x0..x1).map(move |xx| yy * w + xx))
    };
    let mut in_fringe = try_vec("background", w * h, false)?;
    for i in 0..w * h {
        if role[i] != Role::Hole {
            continue;
        }
        // Only the hole's edge reaches known pixels within r.
        if crate::raster::neighbours4(i, w, h).all(|n| role[n] == Role::Hole) {
            continue;
        }
        for j in window(i, r) {
            if role[j] == Role::Known {
                in_fringe[j] = true;
            }
        }
    }
    let n = in_fringe.iter().filter(|f| **f).count();
    let mut out = crate::error::try_with_capacity("background", n)?;
    for j in (0..w * h).filter(|&j| in_fringe[j]) {
        let (mut sum, mut n) = ([0f64; 3], 0usize);
        for k in window(j, 2 * r) {
            if role[k] == Role::Known && !in_fringe[k] {
                for (s, v) in sum.iter_mut().zip(photo[k]) {
                    *s += v as f64;
                }
                n += 1;
            }
        }
        let c = if n > 0 {
            sum.map(|v| (v / n as f64) as f32)
        } else {
            photo[j]
        };
        out.push((j as u32, c));
    }
    Ok(out)
}

/// The glass over the frame (pipe pixels, row-major): what the pipe pastes inside the mask.
#[derive(Clone, Debug)]
pub struct GlassFrame {
    pub width: usize,
    pub height: usize,
    pub rgb: Vec<[f32; 3]>,
}

/// The body the view is traced through, as `pose` says; [`BodyPose::Auto`] lays it down
/// where the photo shows a hole through it ([`opening::is_ring`]). Standing, it has the
/// `shape` the focused look's light goes through (`lens.shape`). It depends on the photo,
/// the mask, the pose and the shape only, so the pipe caches it apart from the index.
pub fn glass_body(
    bg: &Background,
    pose: BodyPose,
    shape: crate::lens::BodyShape,
) -> Result<GlassBody> {
    let lying = match pose {
        BodyPose::Auto => opening::is_ring_background(bg)?,
        BodyPose::Standing => false,
        BodyPose::Lying => true,
    };
    let pose = view::Pose {
        tilt: crate::lens::CAMERA_TILT_DEG.to_radians(),
        lying,
        shape,
    };
    Ok(GlassBody {
        body: pose.traced_body(&coverage(bg)?),
        lying,
    })
}

/// What [`glass_body`] gives: the body (`None` for an empty mask) and whether it lies.
#[derive(Clone, Debug)]
pub struct GlassBody {
    pub body: Option<Body>,
    pub lying: bool,
}

/// `bg`'s coverage as a plane.
fn coverage(bg: &Background) -> Result<Plane> {
    let mut data = try_vec(STAGE, bg.coverage.len(), 0f32)?;
    data.copy_from_slice(&bg.coverage);
    Ok(Plane {
        width: bg.width,
        height: bg.height,
        data,
    })
}

/// The view traced through `body` for every pixel of `bg`'s frame (`fw × fh`), for the
/// index `ior` ([`view::trace_through`]): what [`make_glass_with`] blends in. It depends
/// on the photo, the mask, the pose and the index only, so the pipe caches it apart from
/// tint, frosting and the rest.
pub fn trace_views(
    bg: &Background,
    body: &GlassBody,
    fw: usize,
    fh: usize,
    ior: f64,
) -> Result<TracedViews> {
    let views = match &body.body {
        Some(b) => Some(view::trace_through(
            b,
            &coverage(bg)?,
            bg.margin,
            fw,
            fh,
            ior,
        )?),
        None => None,
    };
    Ok(TracedViews {
        views,
        lying: body.lying,
    })
}

/// What [`trace_views`] gives: the view of each pixel of the frame (`None` for an empty
/// mask) and whether the body lay.
#[derive(Clone, Debug)]
pub struct TracedViews {
    pub views: Option<Vec<view::View>>,
    pub lying: bool,
}

/// The glass stage: the object of `bg` made glass, over the frame (`depth`'s grid).
/// `object_size` in the pipe's pixels; `tint` the transmittance at the thickest part.
pub fn make_glass(
    bg: &Background,
    depth: &Plane,
    object_size: f64,
    ior: f64,
    tint: [f32; 3],
    p: &GlassParams,
    shape: crate::lens::BodyShape,
) -> Result<GlassFrame> {
    let body = glass_body(bg, p.body, shape)?;
    let traced = trace_views(bg, &body, depth.width, depth.height, ior)?;
    make_glass_with(
        bg,
        depth,
        object_size,
        ior,
        tint,
        p,
        traced.views.as_deref(),
    )
}

/// [`make_glass`] with the view through the body already traced ([`trace_views`]).
pub fn make_glass_with(
    bg: &Background,
    depth: &Plane,
    object_size: f64,
    ior: f64,
    tint: [f32; 3],
    p: &GlassParams,
    views: Option<&[view::View]>,
) -> Result<GlassFrame> {
    let (fw, fh) = (depth.width, depth.height);
    if fw + 2 * bg.margin != bg.width || fh + 2 * bg.margin != bg.height {
        return Err(Error::Stage {
            stage: STAGE,
            reason: format!(
                "the depth's frame {fw}×{fh} does not match the background's region {}×{} less \
                 its margin {}",
                bg.width, bg.height, bg.margin
            ),
        });
    }
    let sigma = p.frost * 0.05 * object_size;
    let clear = bg.seen()?;
    let seen = if sigma < 0.5 {
        clear
    } else {
        tint::frost(&clear, bg.width, bg.height, sigma)?
    };
    let seen: &[[f32; 3]] = &seen;
    let (body, width) = body_depth(bg, depth, p.silhouette)?;
    let smooth = tint::blur_plane(&body, p.smoothing * width)?;
    let normals = refract::normals(&smooth, p.thickness * width)?;
    let through = refract::refracted(seen, bg, &smooth, &normals, width, ior, p)?;
    let highlights = specular::highlights(bg, fw, fh, object_size)?;
    let tmax = tint.iter().cloned().fold(0f32, f32::max).max(1e-6);
    let tint = tint.map(|c| c / tmax);
    let mut rgb = try_vec(STAGE, fw * fh, [0f32; 3])?;
    rgb.par_chunks_mut(fw).enumerate().for_each(|(y, row)| {
        for (x, out) in row.iter_mut().enumerate() {
            let i = y * fw + x;
            let d = smooth.data[i];
            let n = normals[i];
            let fres = specular::fresnel(n[2] as f64, ior) as f32;
            let absorb = tint::beer_lambert(tint, d);
            // The relief's view: the depth's normals, one refraction.
            let t = through[i];
            let mut v = [0f32; 3];
            for c in 0..3 {
                let transmitted = if fres == 0.0 {
                    t[c] * absorb[c]
                } else {
                    t[c] * absorb[c] * (1.0 - fres) * (1.0 - fres)
                };
                let reflected = fres * p.reflection as f32 * bg.surround[c];
                v[c] = transmitted + reflected;
            }
            // The body's view: traced through the solid of revolution, blended in.
            if let Some(vs) = views {
                let vw = vs[i];
                let b =
                    refract::bilinear(seen, bg.width, bg.height, vw.at[0] - 0.5, vw.at[1] - 0.5);
                let k = TRACED_SHARE;
                for c in 0..3 {
                    let traced = b[c] * absorb[c] * vw.transmitted
                        + vw.reflected * p.reflection as f32 * bg.surround[c];
                    v[c] = (1.0 - k) * v[c] + k * traced;
                }
            }
            let hl = p.highlights as f32 * highlights[i];
            if hl > 0.0 {
                for c in v.iter_mut() {
                    *c += hl;
                }
            }
            *out = v;
        }
    });
    Ok(GlassFrame {
        width: fw,
        height: fh,
        rgb,
    })
}

/// The body over the frame: its depth `(1 − s) D + s · dome`, the dome a round profile
/// `√(2Rd − d²) / R` over the distance `d` to the outline inside the mask (coverage ≥ 0.5),
/// and its width `2R` (pipe pixels), `R` the largest such distance: the radius of the widest
/// disc the silhouette holds, the body's own scale (a bottle's is its width, not its height).
pub fn body_depth(bg: &Background, depth: &Plane, s: f64) -> Result<(Plane, f64)> {
    let (fw, fh, m) = (depth.width, depth.height, bg.margin);
    let mask = Plane::try_from_fn(STAGE, fw, fh, |x, y| {
        bg.coverage[(y + m) * bg.width + x + m]
    })?;
    let dist = crate::depth::distance_inside(&mask)?;
    let r = (dist.max() as f64).max(0.5);
    if s == 0.0 {
        return Ok((depth.try_clone(STAGE)?, 2.0 * r));
    }
    let s = s as f32;
    let body = Plane::try_from_fn(STAGE, fw, fh, |x, y| {
        let d = dist.get(x, y) as f64;
        let dome = ((2.0 * r * d - d * d).max(0.0).sqrt() / r) as f32;
        (1.0 - s) * depth.get(x, y) + s * dome
    })?;
    Ok((body, 2.0 * r))
}

/// `image` with `rgb` (a `width × height` grid at full resolution whose origin is image pixel
/// `origin`) put in where `weight` (image pixel → [0, 1]) is above 0:
/// `weight · rgb + (1 − weight) · photo`. Every other pixel is the photo's, bit for bit; alpha
/// is kept.
pub fn paste(
    image: &Image,
    origin: (i64, i64),
    width: usize,
    rgb: &[[f32; 3]],
    weight: impl Fn(usize, usize) -> f32,
) -> Result<Image> {
    let mut out = image.try_clone(STAGE)?;
    let height = rgb.len() / width.max(1);
    for y in 0..height {
        let iy = origin.1 + y as i64;
        if iy < 0 || iy >= image.height as i64 {
            continue;
        }
        for x in 0..width {
            let ix = origin.0 + x as i64;
            if ix < 0 || ix >= image.width as i64 {
                continue;
            }
            let (ix, iy) = (ix as usize, iy as usize);
            let m = weight(ix, iy).clamp(0.0, 1.0);
            if m <= 0.0 {
                continue;
            }
            let px = &mut out.pixels[iy * image.width + ix];
            let g = rgb[y * width + x];
            for c in 0..3 {
                px[c] = if m >= 1.0 {
                    g[c]
                } else {
                    m * g[c] + (1.0 - m) * px[c]
                };
            }
        }
    }
    Ok(out)
}

/// The photo with the glass put in inside the mask (full resolution: `frame` is the glass's
/// rectangle in the image).
pub fn paste_glass(image: &Image, mask: &Plane, frame: Rect, glass: &GlassFrame) -> Result<Image> {
    paste(
        image,
        (frame.x, frame.y),
        glass.width,
        &glass.rgb,
        |x, y| mask.get(x, y),
    )
}

/// The photo with the hole replaced by the reconstruction (full resolution): the
/// "Background" view, and the bench's "background alone".
pub fn paste_background(image: &Image, frame: Rect, bg: &Background) -> Result<Image> {
    let origin = (frame.x - bg.margin as i64, frame.y - bg.margin as i64);
    paste(image, origin, bg.width, &bg.filled, |x, y| {
        let (rx, ry) = (x as i64 - origin.0, y as i64 - origin.1);
        (bg.role[ry as usize * bg.width + rx as usize] == Role::Hole) as u8 as f32
    })
}

/// Mean luminance of a colour list (for tests and the bench).
pub fn mean_luminance(rgb: &[[f32; 3]]) -> f64 {
    rgb.iter().map(|v| luminance(*v) as f64).sum::<f64>() / rgb.len().max(1) as f64
}

#[cfg(test)]
mod tests;
