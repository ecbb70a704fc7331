//! A glass body from the silhouette: a solid of revolution about a vertical axis, one radius
//! per image row, standing on the floor.
//!
//! Glass objects are mostly turned (glasses, bottles, bowls, vases, spheres); a body of
//! revolution is the simplest one whose refraction gives their cores and crescents. Its
//! radius at each height is half the mask's width on the matching row; its axis follows the
//! row's centre. Heights are image rows divided by cos(tilt) (an orthographic camera tilted
//! down by `tilt`); the foot of the axis lies `r_bottom · sin(tilt)` above the mask's lowest
//! row, because the lowest silhouette point is the front of the base's ellipse. A block's
//! silhouette gets a box instead ([`Body::for_light`], [`super::cuboid`]), and a disc's a
//! sphere ([`Body::sphere`]).

use super::cuboid::{self, Cuboid};
use super::BodyShape;
use crate::raster::Plane;

/// The number of radius samples along the height.
const PROFILE_SAMPLES: usize = 128;

/// The overlap of a mask with the disc of its area and centroid above which it is a
/// sphere's ([`Body::sphere`]). A drawn or rendered sphere's silhouette overlaps it by
/// 0.99–1 (0.998 for the references' spheres, seen in perspective); the next roundest
/// references, the cubes, by 0.89, eggs by 0.77.
const SPHERE_OVERLAP: f64 = 0.95;

/// The feet and the heights [`Body::fitted`] tries, each.
const FIT_STEPS: usize = 24;

/// The share of the best coverage of the mask a fitted body must reach.
const FIT_COVER: f64 = 0.98;

/// The body, in full-resolution image pixels: x right, depth away from the camera, z up.
#[derive(Clone, Debug)]
pub struct Body {
    /// Radius at height `i · height / (n − 1)`, `n` samples (at least 2).
    pub radius: Vec<f64>,
    /// The axis's x at the same heights.
    pub axis_x: Vec<f64>,
    pub height: f64,
    pub max_radius: f64,
    /// The axis-aligned box that holds the body, (min, max) corners.
    pub bounds: [[f64; 3]; 2],
    /// Image point of the axis's foot on the floor.
    pub foot: [f64; 2],
    /// cos and sin of the camera's tilt.
    pub cos_t: f64,
    pub sin_t: f64,
    /// A block's flat faces, where the silhouette is a box's ([`super::cuboid`]): the body's
    /// surface is then the box's, and its profile that of the box's circumscribed cylinder
    /// (which sizes the tracing's ray sheet).
    pub cuboid: Option<Cuboid>,
    /// The radius of a sphere, where the silhouette is a disc ([`Body::sphere`]).
    pub sphere: Option<f64>,
}

impl Body {
    /// The body of `mask` (pixels > 0, as the pipeline's frame counts them), or `None` for
    /// an empty mask.
    pub fn from_mask(mask: &Plane, tilt: f64) -> Option<Body> {
        let rows = silhouette_rows(mask);
        let (&(top, ..), &(bottom, ..)) = (rows.first()?, rows.last()?);
        let (cos_t, sin_t) = (tilt.cos(), tilt.sin());
        let rows_span = (bottom - top + 1) as f64;
        // The base's radius: the widest of the lowest 3 % of rows (a round bottom gives ~0).
        let low = ((rows.len() as f64 * 0.03).ceil() as usize).max(1);
        let (mut r_bottom, mut x_bottom) = (0.0f64, 0.0);
        for &(_, a, b) in rows.iter().rev().take(low) {
            if (b - a) / 2.0 >= r_bottom {
                r_bottom = (b - a) / 2.0;
                x_bottom = (a + b) / 2.0;
            }
        }
        let foot_y = bottom as f64 + 1.0 - r_bottom * sin_t;
        let height = (foot_y - top as f64).max(1.0) / cos_t;
        let mut radius = vec![0.0; PROFILE_SAMPLES];
        let mut axis_x = vec![x_bottom; PROFILE_SAMPLES];
        for i in 0..PROFILE_SAMPLES {
            let z = height * i as f64 / (PROFILE_SAMPLES - 1) as f64;
            let y = foot_y - z * cos_t;
            // The row whose silhouette this height gives; rows without mask leave a gap.
            let k = ((y - top as f64) / rows_span * rows.len() as f64)
                .clamp(0.0, (rows.len() - 1) as f64) as usize;
            let near = rows
                .iter()
                .skip(k.saturating_sub(2))
                .take(5)
                .min_by(|p, q| {
                    (p.0 as f64 - y)
                        .abs()
                        .partial_cmp(&(q.0 as f64 - y).abs())
                        .unwrap()
                })
                .copied();
            if let Some((_, a, b)) = near {
                radius[i] = (b - a) / 2.0;
                axis_x[i] = (a + b) / 2.0;
            }
        }
        Body::revolution(radius, axis_x, height, [x_bottom, foot_y], tilt, None)
    }

    /// The body of revolution of a profile (`radius` and `axis_x` at evenly spaced
    /// heights up to `height`) standing on `foot`, seen by the camera tilted by `tilt`;
    /// `None` for a profile of no width.
    fn revolution(
        radius: Vec<f64>,
        axis_x: Vec<f64>,
        height: f64,
        foot: [f64; 2],
        tilt: f64,
        sphere: Option<f64>,
    ) -> Option<Body> {
        let (max_radius, bounds) = extent(&radius, &axis_x, height)?;
        Some(Body {
            radius,
            axis_x,
            height,
            max_radius,
            bounds,
            foot,
            cos_t: tilt.cos(),
            sin_t: tilt.sin(),
            cuboid: None,
            sphere,
        })
    }

    /// The sphere whose silhouette `mask` is, where it is a disc: it overlaps the disc of
    /// its own area and centroid by [`SPHERE_OVERLAP`] or more. A sphere shows as a disc
    /// from any tilt, but [`Body::from_mask`], taking each row for the slice centred on
    /// it, makes of it a spheroid about 1/cos(tilt) as tall as wide, whose caustic is a
    /// curved splash of cusps where a sphere's is one compact spot: a silhouette's rows
    /// are the slices' outlines, and where the profile slopes, an outline lies off its
    /// slice's centre. The sphere's foot lies under the disc's centre by its radius times
    /// cos(tilt), hidden behind its lower edge.
    pub fn sphere(mask: &Plane, tilt: f64) -> Option<Body> {
        let w = mask.width;
        let (mut area, mut sx, mut sy) = (0.0f64, 0.0f64, 0.0f64);
        for (k, &v) in mask.data.iter().enumerate() {
            if v > 0.0 {
                area += 1.0;
                sx += (k % w) as f64 + 0.5;
                sy += (k / w) as f64 + 0.5;
            }
        }
        if area < 16.0 {
            return None;
        }
        let (cx, cy, rad) = (sx / area, sy / area, (area / std::f64::consts::PI).sqrt());
        let inside = |x: usize, y: usize| {
            let (dx, dy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
            dx * dx + dy * dy < rad * rad
        };
        // Over the disc's box: its cells in the mask and its cells outside it (a NaN cell,
        // counted in neither the area nor here, is in neither). The union is the mask's
        // area and the disc's cells outside it.
        let (mut both, mut disc_only) = (0.0f64, 0.0f64);
        let (x0, x1) = (
            (cx - rad).floor().max(0.0) as usize,
            ((cx + rad).ceil() as usize).min(w),
        );
        let (y0, y1) = (
            (cy - rad).floor().max(0.0) as usize,
            ((cy + rad).ceil() as usize).min(mask.height),
        );
        for y in y0..y1 {
            for x in x0..x1 {
                if inside(x, y) {
                    let v = mask.data[y * w + x];
                    if v > 0.0 {
                        both += 1.0;
                    } else if v <= 0.0 {
                        disc_only += 1.0;
                    }
                }
            }
        }
        if both / (area + disc_only) < SPHERE_OVERLAP {
            return None;
        }
        let height = 2.0 * rad;
        let radius: Vec<f64> = (0..PROFILE_SAMPLES)
            .map(|i| {
                let z = height * i as f64 / (PROFILE_SAMPLES - 1) as f64;
                (rad * rad - (z - rad) * (z - rad)).max(0.0).sqrt()
            })
            .collect();
        let axis_x = vec![cx; PROFILE_SAMPLES];
        let foot = [cx, cy + rad * tilt.cos()];
        Body::revolution(radius, axis_x, height, foot, tilt, Some(rad))
    }

    /// The body of `mask` for the focused light, of the `shape` asked for: under
    /// [`BodyShape::Auto`] the box whose silhouette it is, where one matches
    /// ([`cuboid::fit`], [`cuboid::BoxFit::is_block`]); else (and under
    /// [`BodyShape::Turned`]) the sphere where it is a disc ([`Body::sphere`]), else the body
    /// of revolution of [`Body::from_mask`].
    pub fn for_light(mask: &Plane, tilt: f64, shape: BodyShape) -> Option<Body> {
        let block = match shape {
            BodyShape::Turned => None,
            BodyShape::Auto => cuboid::fit(mask, tilt).filter(|f| f.is_block()),
            BodyShape::Block => cuboid::fit(mask, tilt),
        };
        let Some(cuboid::BoxFit {
            cuboid: cub,
            foot_y,
            ..
        }) = block
        else {
            return Body::sphere(mask, tilt).or_else(|| Body::from_mask(mask, tilt));
        };
        let r = cub.circumradius();
        Some(Body {
            radius: vec![r; PROFILE_SAMPLES],
            axis_x: vec![cub.centre[0]; PROFILE_SAMPLES],
            height: cub.height,
            max_radius: r,
            bounds: cub.bounds(),
            foot: [cub.centre[0], foot_y],
            cos_t: tilt.cos(),
            sin_t: tilt.sin(),
            cuboid: Some(cub),
            sphere: None,
        })
    }

    /// The body of `mask` whose silhouette, seen by the tilted camera, is the mask's: every
    /// horizontal slice shows as an ellipse (its height its width times sin(tilt)), and the
    /// silhouette is their union. [`Body::from_mask`] takes each row for one slice, which
    /// makes a wide, low body (a torus, a puck) as tall as its image: the top slice's
    /// ellipse reaches above its centre by r·sin(tilt). Here each slice is the largest
    /// ellipse centred on its row that fits in the mask (the body's visual hull), and of the
    /// bodies whose slices' union covers the mask (to [`FIT_COVER`] of the best), the lowest
    /// is kept: a silhouette does not tell a tall body from a low one, and the lowest is the
    /// one whose every slice shows at the outline. A disc's mask gives a round body, an
    /// ellipse as flat as sin(tilt) a coin.
    pub fn fitted(mask: &Plane, tilt: f64) -> Option<Body> {
        let mut body = Body::from_mask(mask, tilt)?;
        let h = mask.height;
        let rows = silhouette_rows(mask);
        let (&(top, ..), &(bottom, ..)) = (rows.first()?, rows.last()?);
        let (mut half, mut centre) = (vec![0.0f64; h], vec![f64::NAN; h]);
        for &(y, a, b) in &rows {
            half[y] = (b - a) / 2.0;
            centre[y] = (a + b) / 2.0;
        }
        let (ct, st) = (body.cos_t, body.sin_t.max(1e-3));
        let obs = |y: i64| {
            if y < 0 || y >= h as i64 {
                0.0
            } else {
                half[y as usize]
            }
        };
        // The ellipse of radius r centred at row yc fits where each row's width holds it.
        let fits = |yc: f64, r: f64| {
            let b = r * st;
            let (lo, hi) = ((yc - b).floor() as i64, (yc + b).ceil() as i64);
            (lo..=hi).all(|y| {
                let u = (y as f64 + 0.5 - yc) / b;
                u.abs() >= 1.0 || r * (1.0 - u * u).sqrt() <= obs(y) + 0.5
            })
        };
        // The hull's radius for a slice centred at each row.
        let widest = half.iter().cloned().fold(0.0, f64::max);
        let hull: Vec<f64> = (0..h)
            .map(|y| {
                let yc = y as f64 + 0.5;
                if half[y] <= 0.0 {
                    return 0.0;
                }
                let (mut lo, mut hi) = (0.0, widest + 1.0);
                for _ in 0..24 {
                    let mid = 0.5 * (lo + hi);
                    if fits(yc, mid) {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                lo
            })
            .collect();
        let hull_at = |yc: f64| {
            let y = yc - 0.5;
            if y < 0.0 || y > (h - 1) as f64 {
                return 0.0;
            }
            let i = (y.floor() as usize).min(h.saturating_sub(2));
            let f = (y - i as f64).clamp(0.0, 1.0);
            hull[i] * (1.0 - f) + hull[(i + 1).min(h - 1)] * f
        };
        let n = body.radius.len();
        // The image row of slice i's centre, for a body of `height` whose foot is at `foot`.
        let slice_row =
            |foot: f64, height: f64, i: usize| foot - height * i as f64 / (n - 1) as f64 * ct;
        let total: f64 = half.iter().sum();
        let covered = |foot: f64, height: f64, pred: &mut [f64]| -> f64 {
            pred.iter_mut().for_each(|p| *p = 0.0);
            for i in 0..n {
                let yc = slice_row(foot, height, i);
                let r = hull_at(yc);
                if r <= 0.0 {
                    continue;
                }
                let b = r * st;
                let (lo, hi) = (
                    (yc - b).floor().max(0.0) as usize,
                    ((yc + b).ceil().max(0.0) as usize).min(h),
                );
                for (y, p) in pred.iter_mut().enumerate().take(hi).skip(lo) {
                    let u = (y as f64 + 0.5 - yc) / b;
                    if u.abs() < 1.0 {
                        *p = p.max(r * (1.0 - u * u).sqrt());
                    }
                }
            }
            pred.iter().zip(&half).map(|(p, o)| p.min(*o)).sum::<f64>() / total.max(1e-9)
        };
        let span = (bottom + 1 - top) as f64;
        // Feet from below the lowest row up a half of the span; heights up to the span over
        // cos(tilt) (the row-per-slice body's height, near enough).
        let mut found: Vec<(f64, f64, f64)> = Vec::new();
        let mut pred = vec![0.0f64; h];
        for j in 0..FIT_STEPS {
            let foot = (bottom + 1) as f64 - 0.5 * span * j as f64 / (FIT_STEPS - 1) as f64;
            for k in 1..=FIT_STEPS {
                let height = span / ct * k as f64 / FIT_STEPS as f64;
                found.push((covered(foot, height, &mut pred), foot, height));
            }
        }
        let best = found.iter().map(|f| f.0).fold(0.0, f64::max);
        let &(_, foot, height) = found
            .iter()
            .filter(|f| f.0 >= FIT_COVER * best)
            .min_by(|a, b| a.2.total_cmp(&b.2).then(b.0.total_cmp(&a.0)))?;
        let radius: Vec<f64> = (0..n)
            .map(|i| hull_at(slice_row(foot, height, i)))
            .collect();
        let axis_x: Vec<f64> = (0..n)
            .map(|i| {
                let y = (slice_row(foot, height, i) - 0.5).round();
                let c = if y < 0.0 || y >= h as f64 {
                    f64::NAN
                } else {
                    centre[y as usize]
                };
                if c.is_nan() {
                    body.foot[0]
                } else {
                    c
                }
            })
            .collect();
        (body.max_radius, body.bounds) = extent(&radius, &axis_x, height)?;
        body.foot = [axis_x[0], foot];
        body.radius = radius;
        body.axis_x = axis_x;
        body.height = height;
        Some(body)
    }

    /// Where the ray `p + t d` is inside [`Body::bounds`]: `(t_enter, t_exit)`, or `None`
    /// when it misses the box.
    pub fn clip(&self, p: [f64; 3], d: [f64; 3]) -> Option<(f64, f64)> {
        let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
        for k in 0..3 {
            let (lo, hi) = (self.bounds[0][k], self.bounds[1][k]);
            if d[k].abs() < 1e-12 {
                if p[k] < lo || p[k] > hi {
                    return None;
                }
                continue;
            }
            let (a, b) = ((lo - p[k]) / d[k], (hi - p[k]) / d[k]);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
        (t0 <= t1).then_some((t0, t1))
    }

    /// Radius and axis x at height z (linear between samples; 0 outside the body).
    #[inline]
    pub fn at(&self, z: f64) -> (f64, f64) {
        if !(0.0..=self.height).contains(&z) {
            return (0.0, self.foot[0]);
        }
        let n = self.radius.len();
        let t = z / self.height * (n - 1) as f64;
        let i = (t.floor() as usize).min(n - 2);
        let f = t - i as f64;
        (
            self.radius[i] * (1.0 - f) + self.radius[i + 1] * f,
            self.axis_x[i] * (1.0 - f) + self.axis_x[i + 1] * f,
        )
    }

    /// A signed distance estimate: negative inside. Lateral distance to the surface, with
    /// the caps at z = 0 and z = height.
    #[inline]
    pub fn sdf(&self, p: [f64; 3]) -> f64 {
        if let Some(c) = &self.cuboid {
            return c.sdf(p);
        }
        let z = p[2].clamp(0.0, self.height);
        let (r, ax) = self.at(z);
        let dx = p[0] - ax;
        let rho = (dx * dx + p[1] * p[1]).sqrt();
        let side = rho - r;
        let cap = (-p[2]).max(p[2] - self.height);
        side.max(cap)
    }

    /// Outward unit normal at p, from the distance estimate's gradient.
    pub fn normal(&self, p: [f64; 3]) -> [f64; 3] {
        let e = (self.max_radius * 1e-3).max(0.05);
        let mut g = [0.0; 3];
        for (k, gk) in g.iter_mut().enumerate() {
            let mut a = p;
            let mut b = p;
            a[k] += e;
            b[k] -= e;
            *gk = self.sdf(a) - self.sdf(b);
        }
        let n = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
        if n > 0.0 {
            [g[0] / n, g[1] / n, g[2] / n]
        } else {
            [0.0, 0.0, 1.0]
        }
    }

    /// This body of revolution with its profile taken at `k` times its samples and
    /// smoothed along the height by a Gaussian of `sigma` of its own samples: the
    /// silhouette's rows give whole-pixel widths, a staircase whose steps a refraction
    /// shows (as bands in a view through the body, as parallel streaks in its caustic), and
    /// a profile linear between samples has a constant normal between them (facets). A
    /// block is returned as it is (its faces are flat, its profile unused).
    pub fn smoothed(mut self, k: usize, sigma: f64) -> Body {
        if self.cuboid.is_none() {
            let s = sigma * k as f64;
            self.radius = smooth_profile(&upsample(&self.radius, k), s);
            self.axis_x = smooth_profile(&upsample(&self.axis_x, k), s);
        }
        self
    }

    /// Image point of a floor point (x, depth).
    #[inline]
    pub fn floor_to_image(&self, x: f64, depth: f64) -> [f64; 2] {
        [x, self.foot[1] - depth * self.sin_t]
    }

    /// Floor point (x, depth) seen at image point p.
    #[inline]
    pub fn image_to_floor(&self, p: [f64; 2]) -> [f64; 2] {
        [p[0], (self.foot[1] - p[1]) / self.sin_t]
    }
}

/// A profile at `k` times its samples, linear between them (its ends kept).
fn upsample(p: &[f64], k: usize) -> Vec<f64> {
    if p.len() < 2 || k <= 1 {
        return p.to_vec();
    }
    let n = (p.len() - 1) * k + 1;
    (0..n)
        .map(|i| {
            let (j, f) = (i / k, (i % k) as f64 / k as f64);
            if j + 1 >= p.len() {
                p[p.len() - 1]
            } else if p[j] == 0.0 || p[j + 1] == 0.0 {
                // A height the silhouette leaves empty stays empty to its neighbours' middle.
                if f < 0.5 {
                    p[j]
                } else {
                    p[j + 1]
                }
            } else {
                p[j] * (1.0 - f) + p[j + 1] * f
            }
        })
        .collect()
}

/// A Gaussian of σ samples along a profile, its ends clamped; the profile's zeros (heights
/// the silhouette leaves empty) stay 0.
fn smooth_profile(p: &[f64], sigma: f64) -> Vec<f64> {
    let r = (3.0 * sigma).ceil() as i64;
    let n = p.len() as i64;
    (0..n)
        .map(|i| {
            if p[i as usize] == 0.0 {
                return 0.0;
            }
            let (mut s, mut w) = (0.0, 0.0);
            for k in -r..=r {
                let j = (i + k).clamp(0, n - 1) as usize;
                let g = (-(k * k) as f64 / (2.0 * sigma * sigma)).exp();
                s += g * p[j];
                w += g;
            }
            s / w
        })
        .collect()
}

/// Each row of `mask` that holds any of it (pixels > 0): the row, and the left and right
/// edges of its first and last such pixels.
fn silhouette_rows(mask: &Plane) -> Vec<(usize, f64, f64)> {
    let w = mask.width;
    let mut rows = Vec::new();
    for y in 0..mask.height {
        let row = &mask.data[y * w..(y + 1) * w];
        let first = row.iter().position(|&v| v > 0.0);
        let last = row.iter().rposition(|&v| v > 0.0);
        if let (Some(a), Some(b)) = (first, last) {
            rows.push((y, a as f64, b as f64 + 1.0));
        }
    }
    rows
}

/// The largest radius of a profile and the box that holds its body (a pixel's margin all
/// round); `None` for a profile of no width.
fn extent(radius: &[f64], axis_x: &[f64], height: f64) -> Option<(f64, [[f64; 3]; 2])> {
    let max_radius = radius.iter().cloned().fold(0.0, f64::max);
    if max_radius <= 0.0 {
        return None;
    }
    let x_lo = (0..radius.len())
        .map(|i| axis_x[i] - radius[i])
        .fold(f64::INFINITY, f64::min);
    let x_hi = (0..radius.len())
        .map(|i| axis_x[i] + radius[i])
        .fold(f64::NEG_INFINITY, f64::max);
    let m = 1.0;
    Some((
        max_radius,
        [
            [x_lo - m, -max_radius - m, -m],
            [x_hi + m, max_radius + m, height + m],
        ],
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn disc(w: usize, h: usize, cx: f64, cy: f64, r: f64) -> Plane {
        Plane::from_fn(w, h, |x, y| {
            let (dx, dy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
            ((dx * dx + dy * dy).sqrt() < r) as u8 as f32
        })
    }

    #[test]
    fn a_disc_gives_a_round_body_standing_at_its_lowest_point() {
        let b = Body::from_mask(&disc(200, 200, 100.0, 100.0, 50.0), 0.0).unwrap();
        assert!((b.max_radius - 50.0).abs() < 1.5, "{}", b.max_radius);
        assert!((b.height - 100.0).abs() < 1.5);
        assert!((b.foot[1] - 150.0).abs() < 1.0);
        let (r, ax) = b.at(50.0);
        assert!((r - 50.0).abs() < 1.5 && (ax - 100.0).abs() < 0.5);
        assert!(b.sdf([100.0, 0.0, 50.0]) < -49.0);
        assert!(b.sdf([160.0, 0.0, 50.0]) > 9.0);
        let n = b.normal([150.0, 0.0, 50.0]);
        assert!(n[0] > 0.99, "{n:?}");
    }

    #[test]
    fn a_flat_ellipse_fits_a_coin_and_a_disc_a_round_body() {
        // A coin of radius 60 and thickness 6 seen from 30° above: an ellipse 60 × 30 over a
        // band 6 · cos 30° tall.
        let t = 30f64.to_radians();
        let coin = Plane::from_fn(200, 120, |x, y| {
            let (dx, dy) = (x as f64 + 0.5 - 100.0, y as f64 + 0.5 - 60.0);
            let band = 6.0 * t.cos();
            let e = |c: f64| (dx / 60.0).powi(2) + ((dy - c) / (60.0 * t.sin())).powi(2) < 1.0;
            (e(0.0) || e(band) || (dx.abs() < 60.0 && dy > 0.0 && dy < band)) as u8 as f32
        });
        let rows = Body::from_mask(&coin, t).unwrap();
        let fit = Body::fitted(&coin, t).unwrap();
        assert!(
            fit.height < 20.0 && rows.height > 60.0,
            "{} {}",
            fit.height,
            rows.height
        );
        assert!((fit.max_radius - 60.0).abs() < 2.0, "{}", fit.max_radius);
        // A disc: a body about as tall as wide, whose slices fill it.
        let fit = Body::fitted(&disc(200, 200, 100.0, 100.0, 50.0), t).unwrap();
        assert!((60.0..=120.0).contains(&fit.height), "{}", fit.height);
        assert!((fit.max_radius - 50.0).abs() < 2.0, "{}", fit.max_radius);
        assert!(fit.radius[fit.radius.len() / 2] > 45.0);
    }

    #[test]
    fn a_disc_is_a_sphere_whose_foot_hides_behind_its_lower_edge_and_an_ellipse_is_not() {
        let t = 30f64.to_radians();
        let mask = disc(200, 200, 100.0, 90.0, 50.0);
        let b = Body::for_light(&mask, t, BodyShape::Auto).unwrap();
        assert_eq!(
            b.sphere.map(|r| (r - 50.0).abs() < 0.5),
            Some(true),
            "{:?}",
            b.sphere
        );
        assert!((b.height - 100.0).abs() < 1.0, "height {}", b.height);
        assert!((b.foot[0] - 100.0).abs() < 0.2, "{:?}", b.foot);
        assert!(
            (b.foot[1] - (90.0 + 50.0 * t.cos())).abs() < 0.5,
            "{:?}",
            b.foot
        );
        // Its surface is a sphere's: the centre 50 px above the floor, every side 50 px off.
        assert!(b.sdf([100.0, 0.0, 50.0]) < -49.0);
        for p in [[150.0, 0.0, 50.0], [100.0, 50.0, 50.0], [100.0, 0.0, 100.0]] {
            assert!(b.sdf(p).abs() < 1.0, "{p:?}: {}", b.sdf(p));
        }
        let diag = 50.0 / 2f64.sqrt();
        let n = b.normal([100.0 + diag, 0.0, 50.0 + diag]);
        assert!((n[0] - 0.5f64.sqrt()).abs() < 0.03 && (n[2] - 0.5f64.sqrt()).abs() < 0.03);
        // The row-per-slice body of the same disc is the taller spheroid.
        assert!(Body::from_mask(&mask, t).unwrap().height > 104.0);
        // Turned takes the sphere too (it is a body of revolution); a disc with a bite out
        // of it, and an egg's ellipse, are not spheres.
        assert!(Body::for_light(&mask, t, BodyShape::Turned)
            .unwrap()
            .sphere
            .is_some());
        let bitten = Plane::from_fn(200, 200, |x, y| {
            let v = mask.get(x, y);
            if x > 130 && y < 80 {
                0.0
            } else {
                v
            }
        });
        assert!(Body::sphere(&bitten, t).is_none());
        let egg = Plane::from_fn(200, 200, |x, y| {
            let (dx, dy) = (x as f64 + 0.5 - 100.0, y as f64 + 0.5 - 100.0);
            ((dx / 45.0).powi(2) + (dy / 58.0).powi(2) < 1.0) as u8 as f32
        });
        assert!(Body::sphere(&egg, t).is_none());
        let b = Body::for_light(&egg, t, BodyShape::Auto).unwrap();
        assert!(b.sphere.is_none() && b.cuboid.is_none());
    }

    #[test]
    fn the_empty_mask_has_no_body() {
        assert!(Body::from_mask(&Plane::new(10, 10), 0.3).is_none());
    }

    #[test]
    fn smoothing_merges_the_silhouettes_steps_and_keeps_its_gaps() {
        let mut b = Body::from_mask(&disc(200, 200, 100.0, 100.0, 50.0), 0.0).unwrap();
        // A staircase of 4-sample steps, and one height the silhouette leaves empty.
        let n = b.radius.len();
        b.radius = (0..n).map(|i| 20.0 + 4.0 * (i / 4) as f64).collect();
        b.radius[n / 2] = 0.0;
        let raw_step = 4.0;
        let s = b.clone().smoothed(4, 1.0);
        assert_eq!(s.radius.len(), (n - 1) * 4 + 1);
        assert_eq!(s.axis_x.len(), s.radius.len());
        assert_eq!(s.height, b.height);
        // The gap stays empty, and it is the only part that does.
        assert_eq!(s.radius[(n / 2) * 4], 0.0);
        let steps: Vec<f64> = s.radius[..n]
            .windows(2)
            .filter(|w| w[0] > 0.0 && w[1] > 0.0)
            .map(|w| (w[1] - w[0]).abs())
            .collect();
        let largest = steps.iter().cloned().fold(0.0, f64::max);
        assert!(largest < raw_step / 8.0, "largest step {largest}");
        // The identity at k = 1 and a vanishing σ.
        let same = b.clone().smoothed(1, 1e-6);
        assert_eq!(same.radius, b.radius);
    }
}
