//! The light's direction: the one whose straight shadow of the body covers the shadow found
//! in the quad best.
//!
//! A horizontal slice of a body of revolution at height z, radius r, throws a disc of radius
//! r onto the floor, displaced by z·cot(E) along the shadow's direction ψ; the body's shadow
//! is the union of its slices' discs, and the camera sees each disc as an ellipse. So the
//! straight shadow of any (ψ, E) is cheap to rasterise, and a coarse search over azimuth and
//! elevation then a fine one around the best finds the light the shadow implies. With no
//! shadow to match (a quad over lit floor) the quad itself is the target, which still
//! points the light away from the quad's side of the object.

use super::proxy::Body;
use super::shadow::ShadowEstimate;
use crate::projection::Quad;

/// The slices rasterised per candidate light.
const SLICES: usize = 32;
/// How far from the cast shadow's direction the azimuth is searched, degrees.
const PRIOR_SPAN_DEG: f64 = 30.0;
/// The searched elevations, degrees.
const ELEVATION_RANGE: (f64, f64) = (12.0, 78.0);

/// A fitted light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightFit {
    /// The shadow's direction on the floor, radians: 0 = +x (image right), π/2 = away from
    /// the camera.
    pub azimuth: f64,
    /// The light's elevation above the floor, radians.
    pub elevation: f64,
    /// Intersection over union of the straight shadow and the shadow found, inside the
    /// quad and outside the object (beyond the quad the shadow was not looked for).
    pub iou: f64,
}

impl LightFit {
    /// The direction the rays travel (x, depth, z).
    pub fn ray_direction(&self) -> [f64; 3] {
        let (ce, se) = (self.elevation.cos(), self.elevation.sin());
        [ce * self.azimuth.cos(), ce * self.azimuth.sin(), -se]
    }

    /// Where the shadow runs from the base in the image, degrees anticlockwise from +x as
    /// displayed (the convention of θ).
    pub fn image_direction_deg(&self, sin_tilt: f64) -> f64 {
        (self.azimuth.sin() * sin_tilt)
            .atan2(self.azimuth.cos())
            .to_degrees()
            .rem_euclid(360.0)
    }
}

/// Rasterises the straight shadow of `body` under (ψ, E) into `out` (cells of `sh.grid`).
fn footprint(body: &Body, sh: &ShadowEstimate, azimuth: f64, elevation: f64, out: &mut [bool]) {
    out.iter_mut().for_each(|v| *v = false);
    let g = &sh.grid;
    let cot = 1.0 / elevation.tan();
    let (ca, sa) = (azimuth.cos(), azimuth.sin());
    for s in 0..SLICES {
        let z = body.height * (s as f64 + 0.5) / SLICES as f64;
        let (r, ax) = body.at(z);
        if r <= 0.0 {
            continue;
        }
        let c = body.floor_to_image(ax + z * cot * ca, z * cot * sa);
        let (rx, ry) = (r, r * body.sin_t);
        let i0 = (((c[0] - rx - g.origin[0]) / g.cell).floor().max(0.0)) as usize;
        let i1 = (((c[0] + rx - g.origin[0]) / g.cell).ceil().max(0.0) as usize).min(g.width);
        let j0 = (((c[1] - ry - g.origin[1]) / g.cell).floor().max(0.0)) as usize;
        let j1 = (((c[1] + ry - g.origin[1]) / g.cell).ceil().max(0.0) as usize).min(g.height);
        for j in j0..j1 {
            for i in i0..i1 {
                let p = g.centre(i, j);
                let (dx, dy) = ((p[0] - c[0]) / rx, (p[1] - c[1]) / ry.max(1e-9));
                if dx * dx + dy * dy <= 1.0 {
                    out[j * g.width + i] = true;
                }
            }
        }
    }
}

fn iou(a: &[bool], b: &[bool], object: &[bool], region: &[bool]) -> f64 {
    let (mut inter, mut union) = (0usize, 0usize);
    for k in 0..a.len() {
        if object[k] || !region[k] {
            continue;
        }
        inter += (a[k] && b[k]) as usize;
        union += (a[k] || b[k]) as usize;
    }
    if union == 0 {
        0.0
    } else {
        inter as f64 / union as f64
    }
}

/// The light whose straight shadow of `body` best matches the shadow in `sh`.
pub fn fit(body: &Body, sh: &ShadowEstimate, _quad: &Quad, _tilt: f64) -> LightFit {
    let mut buf = vec![false; sh.shadow.len()];
    let mut score = |az: f64, el: f64| {
        footprint(body, sh, az, el, &mut buf);
        iou(&buf, &sh.shadow, &sh.object, &sh.in_quad)
    };
    let mut best = LightFit {
        azimuth: std::f64::consts::FRAC_PI_2,
        elevation: 45f64.to_radians(),
        iou: -1.0,
    };
    let mut consider = |az: f64, el: f64, best: &mut LightFit| {
        let s = score(az, el);
        if s > best.iou {
            *best = LightFit {
                azimuth: az.rem_euclid(std::f64::consts::TAU),
                elevation: el,
                iou: s,
            };
        }
    };
    let (lo, hi) = ELEVATION_RANGE;
    // With the cast shadow's direction in the image, the floor azimuth is searched within
    // ±PRIOR_SPAN of the one the camera's tilt maps it to; else all round.
    let azimuths: Vec<f64> = match sh.direction_deg {
        Some(d) => {
            let d = d.to_radians();
            let centre = (d.sin() / body.sin_t.max(1e-3)).atan2(d.cos());
            (-6..=6)
                .map(|k| centre + (k as f64 * PRIOR_SPAN_DEG / 6.0).to_radians())
                .collect()
        }
        // 15° steps; the refinement below brings it to 1.5°.
        None => (0..24).map(|a| (a as f64 * 15.0).to_radians()).collect(),
    };
    for az in azimuths {
        let mut e = lo;
        while e <= hi + 1e-9 {
            consider(az, e.to_radians(), &mut best);
            e += 6.0;
        }
    }
    for step in [4.0f64, 1.5] {
        let (a0, e0) = (best.azimuth, best.elevation);
        for da in -2..=2 {
            for de in -2..=2 {
                let el =
                    (e0 + (de as f64 * step).to_radians()).clamp(lo.to_radians(), hi.to_radians());
                consider(a0 + (da as f64 * step).to_radians(), el, &mut best);
            }
        }
    }
    best.iou = best.iou.max(0.0);
    best
}
