//! Rays through the body: refracted in, across and out (Snell, Fresnel, total internal
//! reflection), landing on the floor, splatted with the energy each carried.
//!
//! Each ray stands for a tube of the parallel light of cross-section δ²; where no object
//! stood, that tube would light `δ² sin(tilt) / sin(E)` image pixels of floor with the
//! withheld luminance. So splatting each ray's share of that light where it lands gives the
//! focused light in the image's own units, and the straight rays alone would give back the
//! shadow's deficit exactly: what the glass adds never exceeds what the object took.
//!
//! Under a near light the rays leave the lamp's point through the same grid across the
//! body's middle; a ray's tube then has the cross-section `δ² cos θ` there (θ from the
//! central direction) and widens as `(t_floor / dist)²` down to the floor, which it meets at
//! its own elevation, so each carries the withheld light of that larger patch.

use super::light::LightFit;
use super::proxy::Body;
use crate::error::try_vec;
use crate::projection::Quad;
use crate::raster::Plane;
use crate::Result;
use rayon::prelude::*;

/// The gathering grid's longer side, at most (cells).
pub const MAX_GRID_SIDE: usize = 1024;
/// Rays per image, at most.
pub const MAX_RAYS: usize = 1_500_000;
/// Rays per gathering cell of the straight shadow.
pub const RAYS_PER_CELL: f64 = 1.5;
/// The rays are traced in this many chunks, each gathering into a grid of its own.
pub const CHUNKS: usize = 16;
/// Internal reflections followed before a ray is dropped.
const MAX_BOUNCES: usize = 4;
/// Sphere-tracing steps per segment.
const MAX_STEPS: usize = 400;

pub struct Traced {
    pub grid: Plane,
    pub origin: [f64; 2],
    pub cell: f64,
    /// Sum of the splatted light, luminance × full-resolution pixels.
    pub total: f64,
    /// The straight shadow's area (image pixels).
    pub footprint_area: f64,
    pub rays: usize,
}

#[inline]
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline]
fn add(a: [f64; 3], b: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] + b[0] * s, a[1] + b[1] * s, a[2] + b[2] * s]
}
fn normalize(a: [f64; 3]) -> [f64; 3] {
    let n = dot(a, a).sqrt();
    [a[0] / n, a[1] / n, a[2] / n]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Refraction of unit `d` at a surface whose unit normal `n` faces it (d·n < 0), from index
/// n₁ into n₂ with `eta = n₁/n₂`: the new direction and the Fresnel transmittance
/// (unpolarised), or `None` for total internal reflection.
pub fn refract(d: [f64; 3], n: [f64; 3], eta: f64) -> Option<([f64; 3], f64)> {
    let cos_i = -dot(d, n).clamp(-1.0, 1.0);
    let k = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
    if k < 0.0 {
        return None;
    }
    let cos_t = k.sqrt();
    let t = add([d[0] * eta, d[1] * eta, d[2] * eta], n, eta * cos_i - cos_t);
    let rs = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let rp = (eta * cos_t - cos_i) / (eta * cos_t + cos_i);
    Some((normalize(t), 1.0 - 0.5 * (rs * rs + rp * rp)))
}

fn reflect(d: [f64; 3], n: [f64; 3]) -> [f64; 3] {
    add(d, n, -2.0 * dot(d, n))
}

/// Marches from `p` along `d` until the distance estimate changes sign the way `outside`
/// asks (entering the body when `outside`, leaving it otherwise); the crossing point, found
/// by bisection to `eps`.
fn march(
    body: &Body,
    mut p: [f64; 3],
    d: [f64; 3],
    outside: bool,
    eps: f64,
    limit: f64,
) -> Option<[f64; 3]> {
    let crossed = |f: f64| if outside { f <= 0.0 } else { f > 0.0 };
    let mut travelled = 0.0;
    let mut last = 0.0;
    for _ in 0..MAX_STEPS {
        let f = body.sdf(p);
        if crossed(f) {
            // The surface lies between the last point (not crossed) and this one.
            let (mut lo, mut hi) = (-last, 0.0f64);
            for _ in 0..12 {
                let mid = 0.5 * (lo + hi);
                if crossed(body.sdf(add(p, d, mid))) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            return Some(add(p, d, hi));
        }
        let step = (0.7 * f.abs()).max(eps);
        p = add(p, d, step);
        last = step;
        travelled += step;
        if travelled > limit {
            return None;
        }
    }
    None
}

/// What became of one ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Path {
    /// It never met the body.
    Miss,
    /// It met the body but left upwards or stayed trapped.
    Lost,
    /// It reached the floor at (x, depth) with this share of its energy.
    Landed([f64; 2], f64),
}

/// Where the ray from `start` along `v` first meets the body, if it does.
pub fn entry(body: &Body, start: [f64; 3], v: [f64; 3], eps: f64) -> Option<[f64; 3]> {
    let (t0, t1) = body.clip(start, v)?;
    let from = add(start, v, t0.max(0.0));
    march(body, from, v, true, eps, (t1 - t0.max(0.0)).max(0.0) + eps)
}

/// One ray's path from `start` along `v`.
pub fn path(body: &Body, start: [f64; 3], v: [f64; 3], ior: f64, eps: f64, limit: f64) -> Path {
    // Only the part of the ray inside the body's box is marched.
    let Some(p) = entry(body, start, v, eps) else {
        return Path::Miss;
    };
    through(body, p, v, ior, eps, limit).map_or(Path::Lost, |(q, w)| Path::Landed(q, w))
}

fn through(
    body: &Body,
    p: [f64; 3],
    v: [f64; 3],
    ior: f64,
    eps: f64,
    limit: f64,
) -> Option<([f64; 2], f64)> {
    let (q, out, w) = exit(body, p, v, ior, eps, limit)?;
    if out[2] >= -1e-9 {
        return None;
    }
    let s = -q[2].max(0.0) / out[2];
    let land = add(q, out, s);
    Some(([land[0], land[1]], w))
}

/// A ray of direction `v` that meets the body at its surface point `p`: refracted in, across
/// (up to [`MAX_BOUNCES`] total internal reflections) and out. The exit point, the direction
/// out and the Fresnel transmittance of the two crossings; `None` when the ray stays
/// trapped.
pub fn exit(
    body: &Body,
    p: [f64; 3],
    v: [f64; 3],
    ior: f64,
    eps: f64,
    limit: f64,
) -> Option<([f64; 3], [f64; 3], f64)> {
    let (d, t_in) = enter(body, p, v, ior)?;
    leave(body, p, d, t_in, ior, eps, limit)
}

/// The ray of direction `v` refracted into the body at its surface point `p`: its direction
/// inside and the front surface's Fresnel transmittance (entering from air never reflects
/// totally).
pub fn enter(body: &Body, p: [f64; 3], v: [f64; 3], ior: f64) -> Option<([f64; 3], f64)> {
    let n = body.normal(p);
    let facing = if dot(v, n) < 0.0 {
        n
    } else {
        [-n[0], -n[1], -n[2]]
    };
    refract(v, facing, 1.0 / ior)
}

/// A ray inside the body, from its entry point `p` along `d` with the share `w` of its
/// energy left, carried across and out as [`exit`] says.
pub fn leave(
    body: &Body,
    p: [f64; 3],
    mut d: [f64; 3],
    w: f64,
    ior: f64,
    eps: f64,
    limit: f64,
) -> Option<([f64; 3], [f64; 3], f64)> {
    let mut p = add(p, d, 2.0 * eps);
    for _ in 0..=MAX_BOUNCES {
        let q = march(body, p, d, false, eps, limit)?;
        let n = body.normal(q);
        // At the exit the outward normal faces away from d; the refraction wants it facing d.
        let facing = if dot(d, n) > 0.0 {
            [-n[0], -n[1], -n[2]]
        } else {
            n
        };
        match refract(d, facing, ior) {
            Some((out, t_out)) => return Some((q, out, w * t_out)),
            None => {
                d = reflect(d, facing);
                p = add(q, d, 2.0 * eps);
            }
        }
    }
    None
}

/// Traces the body under `light` and gathers the light on a grid of `cell` pixels over the
/// quad's bounding box (grown by a tenth), `withheld` being the shadow's luminance deficit.
pub fn trace(
    body: &Body,
    light: &LightFit,
    quad: &Quad,
    ior: f64,
    withheld: f64,
    cell: f64,
    _tilt: f64,
) -> Result<Traced> {
    let (origin, cell, gw, gh) = grid_geometry(quad, cell);
    let (x0, y0) = (origin[0], origin[1]);
    let v = light.ray_direction();
    let sin_e = light.elevation.sin().max(1e-3);
    // A point light: the rays leave it through the same grid on the plane across the
    // body's middle, each carrying the light its tube would have put on the floor.
    let lamp = light.position(body);
    // Ray spacing: about 1.5 rays per cell of the straight shadow (the focused light gets
    // many more; the blur of at least a cell smooths the rest).
    let mut delta = cell * (sin_e / (RAYS_PER_CELL * body.sin_t.max(1e-3))).sqrt();
    let e1 = normalize(cross(v, [0.0, 0.0, 1.0]));
    let e2 = cross(e1, v);
    // A near light's rays spread: the body's far side shows larger on the plane.
    let spread = lamp.map_or(1.0, |_| {
        let d = light.distance * body.height;
        let reach = 0.5 * body.height + body.max_radius;
        (d / (d - reach).max(0.25 * d)).min(4.0)
    });
    let half_a = (body.max_radius + 1.0) * spread;
    let half_b = (0.5 * body.height * e2[2].abs() + body.max_radius + 1.0) * spread;
    let count = |d: f64| {
        (
            (2.0 * half_a / d).ceil() as usize,
            (2.0 * half_b / d).ceil() as usize,
        )
    };
    let (mut na, mut nb) = count(delta);
    if na.saturating_mul(nb) > MAX_RAYS {
        delta *= ((na * nb) as f64 / MAX_RAYS as f64).sqrt();
        (na, nb) = count(delta);
    }
    let centre_axis = body.at(0.5 * body.height).1;
    let centre = [centre_axis, 0.0, 0.5 * body.height];
    let back = body.height + 2.0 * body.max_radius + 10.0;
    let limit = 4.0 * back;
    let eps = 0.01 * cell.max(1.0);
    // Each ray's share of the floor's light, luminance × image pixels.
    let energy = withheld * delta * delta * body.sin_t / sin_e;
    let area_per_ray = delta * delta * body.sin_t / sin_e;
    let chunks = CHUNKS.min(nb).max(1);
    let rows_per = nb.div_ceil(chunks);
    let parts: Vec<Result<(Vec<f32>, f64, f64)>> = (0..chunks)
        .into_par_iter()
        .map(|c| {
            let mut g = try_vec("lens (gathering grid)", gw * gh, 0.0f32)?;
            // The light splatted, and the straight shadow's area (image pixels).
            let (mut total, mut hit) = (0.0f64, 0.0f64);
            for jb in c * rows_per..((c + 1) * rows_per).min(nb) {
                let b = -half_b + (jb as f64 + 0.5) * delta;
                for ia in 0..na {
                    let a = -half_a + (ia as f64 + 0.5) * delta;
                    let on_plane = add(add(centre, e1, a), e2, b);
                    let (s, dir, share, area) = match lamp {
                        None => (add(on_plane, v, -back), v, energy, area_per_ray),
                        Some(l) => {
                            let to = [on_plane[0] - l[0], on_plane[1] - l[1], on_plane[2] - l[2]];
                            let dist = dot(to, to).sqrt();
                            let dir = [to[0] / dist, to[1] / dist, to[2] / dist];
                            if dir[2] >= -1e-6 {
                                continue;
                            }
                            // The tube through the plane's δ² (cross-section δ² cos θ)
                            // widens to the floor as (t_floor / dist)²; the floor sees it
                            // at the ray's own elevation.
                            let t_floor = -l[2] / dir[2];
                            let widen = (t_floor / dist).powi(2);
                            let area = delta * delta * dot(dir, v) * widen * body.sin_t / (-dir[2]);
                            let start = add(l, dir, (dist - back).max(0.0));
                            (start, dir, withheld * area, area)
                        }
                    };
                    // Rays that never come near the body: the straight path misses it.
                    let (land, w) = match path(body, s, dir, ior, eps, limit) {
                        Path::Miss => continue,
                        Path::Lost => {
                            hit += area;
                            continue;
                        }
                        Path::Landed(land, w) => (land, w),
                    };
                    hit += area;
                    let q = body.floor_to_image(land[0], land[1]);
                    let e = (share * w) as f32 / (cell * cell) as f32;
                    let fx = (q[0] - x0) / cell - 0.5;
                    let fy = (q[1] - y0) / cell - 0.5;
                    if !(fx >= 0.0 && fy >= 0.0) {
                        continue;
                    }
                    let (ix, iy) = (fx.floor() as usize, fy.floor() as usize);
                    if ix + 1 >= gw || iy + 1 >= gh {
                        continue;
                    }
                    let (tx, ty) = ((fx - ix as f64) as f32, (fy - iy as f64) as f32);
                    let k = iy * gw + ix;
                    g[k] += e * (1.0 - tx) * (1.0 - ty);
                    g[k + 1] += e * tx * (1.0 - ty);
                    g[k + gw] += e * (1.0 - tx) * ty;
                    g[k + gw + 1] += e * tx * ty;
                    total += share * w;
                }
            }
            Ok((g, total, hit))
        })
        .collect();
    let mut grid = Plane {
        width: gw,
        height: gh,
        data: try_vec("lens (gathering grid)", gw * gh, 0.0f32)?,
    };
    let (mut total, mut hits) = (0.0, 0.0);
    for part in parts {
        let (g, t, h) = part?;
        for (o, v) in grid.data.iter_mut().zip(g) {
            *o += v;
        }
        total += t;
        hits += h;
    }
    Ok(Traced {
        grid,
        origin,
        cell,
        total,
        footprint_area: hits,
        rays: na * nb,
    })
}

/// The gathering grid over `quad`'s bounding box grown by a tenth: its origin, its cell
/// (`cell`, or coarser so that no side exceeds [`MAX_GRID_SIDE`]) and its size in cells.
pub fn grid_geometry(quad: &Quad, cell: f64) -> ([f64; 2], f64, usize, usize) {
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for p in quad {
        x0 = x0.min(p[0]);
        y0 = y0.min(p[1]);
        x1 = x1.max(p[0]);
        y1 = y1.max(p[1]);
    }
    let grow = 0.1 * (x1 - x0).max(y1 - y0);
    let (x0, y0, x1, y1) = (x0 - grow, y0 - grow, x1 + grow, y1 + grow);
    let cell = cell
        .max((x1 - x0).max(y1 - y0) / MAX_GRID_SIDE as f64)
        .max(0.25);
    let gw = ((x1 - x0) / cell).ceil() as usize + 1;
    let gh = ((y1 - y0) / cell).ceil() as usize + 1;
    ([x0, y0], cell, gw, gh)
}

/// The gathering grid's cells for `quad` at `cell` (at most ([`MAX_GRID_SIDE`] + 1)²).
pub fn grid_cells(quad: &Quad, cell: f64) -> usize {
    let (_, _, w, h) = grid_geometry(quad, cell);
    w * h
}

/// A Gaussian blur of σ cells, as three box blurs per axis (zero outside the grid).
pub fn gaussian_blur(p: &Plane, sigma: f64) -> Plane {
    if sigma < 0.5 {
        return p.clone();
    }
    // Three boxes of width w have variance 3(w² − 1)/12.
    let r = (((4.0 * sigma * sigma + 1.0).sqrt() - 1.0) / 2.0)
        .round()
        .max(1.0) as usize;
    let mut a = p.clone();
    let mut tmp = vec![0.0f32; a.width.max(a.height)];
    for _ in 0..3 {
        box_rows(&mut a, r, &mut tmp);
        box_cols(&mut a, r, &mut tmp);
    }
    a
}

fn box_line(line: &mut [f32], stride: usize, n: usize, r: usize, tmp: &mut [f32]) {
    let inv = 1.0 / (2 * r + 1) as f32;
    let mut acc = 0.0f32;
    for k in 0..r.min(n) {
        acc += line[k * stride];
    }
    for i in 0..n {
        if i + r < n {
            acc += line[(i + r) * stride];
        }
        tmp[i] = acc * inv;
        if i >= r {
            acc -= line[(i - r) * stride];
        }
    }
    for i in 0..n {
        line[i * stride] = tmp[i];
    }
}

fn box_rows(p: &mut Plane, r: usize, tmp: &mut [f32]) {
    let w = p.width;
    for row in p.data.chunks_mut(w) {
        box_line(row, 1, w, r, tmp);
    }
}

fn box_cols(p: &mut Plane, r: usize, tmp: &mut [f32]) {
    let (w, h) = (p.width, p.height);
    for x in 0..w {
        box_line(&mut p.data[x..], w, h, r, tmp);
    }
}

/// Keeps the focused cores and `glow` of the broad light around them: the core is what
/// exceeds four times the median of the lit cells (the even light a clear body lets through
/// without focusing), the rest is glow.
pub fn suppress_glow(p: &mut Plane, glow: f64) {
    if glow >= 1.0 {
        return;
    }
    let mut lit: Vec<f32> = p.data.iter().copied().filter(|v| *v > 0.0).collect();
    if lit.is_empty() {
        return;
    }
    let k = lit.len() / 2;
    lit.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
    let floor = 4.0 * lit[k];
    let g = glow as f32;
    for v in &mut p.data {
        let core = (*v - floor).max(0.0);
        *v = core + g * (*v - core);
    }
}

/// Raises the light to `gamma` and rescales it so its sum is what it was: the brightest
/// cells gain on the dim ones (γ > 1) while the total light, and so the energy balance with
/// the shadow, is unchanged. Where the light is brightest stays where it was (a monotone
/// map), and the result does not depend on the light's scale (exposure).
pub fn sharpen_cores(p: &mut Plane, gamma: f32) {
    if gamma == 1.0 {
        return;
    }
    let before: f64 = p.data.iter().map(|v| v.max(0.0) as f64).sum();
    let peak = p.data.iter().cloned().fold(0f32, f32::max);
    if before <= 0.0 || peak <= 0.0 || !peak.is_finite() {
        return;
    }
    // Relative to the peak, so a light of any scale neither underflows nor overflows.
    let mut after = 0f64;
    for v in &mut p.data {
        *v = (v.max(0.0) / peak).powf(gamma);
        after += *v as f64;
    }
    let k = (before / after) as f32;
    for v in &mut p.data {
        *v *= k;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The straight shadow's area as `light::footprint` rasterises it, the object's own
    /// cells included (the rays that meet the body land there too).
    fn straight_area(
        body: &Body,
        sh: &super::super::shadow::ShadowEstimate,
        light: &LightFit,
    ) -> f64 {
        let mut shadow = vec![false; sh.shadow.len()];
        super::super::light::footprint(body, sh, light, &mut shadow);
        shadow.iter().filter(|v| **v).count() as f64 * sh.grid.cell.powi(2)
    }

    #[test]
    fn a_near_lights_rays_carry_the_light_of_its_widening_shadow() {
        // At index 1 every ray goes straight through: the rays' tubes must then tile the
        // straight shadow, which `light::footprint` rasterises slice by slice, and carry
        // the withheld light over exactly that area.
        let (body, sh) = super::super::light::tests::ball();
        let quad = [[0.0, 0.0], [480.0, 0.0], [480.0, 320.0], [0.0, 320.0]];
        let mut areas = Vec::new();
        for distance in [f64::INFINITY, 2.5] {
            let light = super::super::light::tests::light_at(distance);
            let raster = straight_area(&body, &sh, &light);
            let t = trace(&body, &light, &quad, 1.0, 0.4, 2.0, 0.0).unwrap();
            let ratio = t.footprint_area / raster;
            assert!((ratio - 1.0).abs() < 0.06, "{distance}: {ratio}");
            assert!(
                (t.total / (0.4 * t.footprint_area) - 1.0).abs() < 0.02,
                "{distance}"
            );
            areas.push(t.footprint_area);
        }
        // The near light's shadow is the larger.
        let (far, near) = (areas[0], areas[1]);
        assert!(near > 1.15 * far);
    }

    #[test]
    fn a_blocks_rays_tile_its_shadow_and_lose_what_its_faces_reflect() {
        let (body, sh) = super::super::light::tests::block();
        let quad = [[0.0, 0.0], [480.0, 0.0], [480.0, 320.0], [0.0, 320.0]];
        for distance in [f64::INFINITY, 3.0] {
            let light = super::super::light::tests::light_at(distance);
            let raster = straight_area(&body, &sh, &light);
            // Index 1: the rays that meet the box are its straight shadow.
            let t = trace(&body, &light, &quad, 1.0, 0.4, 2.0, 0.0).unwrap();
            let ratio = t.footprint_area / raster;
            assert!((ratio - 1.0).abs() < 0.04, "{distance}: {ratio}");
            // Glass: each crossing reflects 4 % or more (Fresnel), and the light that
            // enters a side slants down onto the base, where it reflects totally (a block
            // resting on a table has air under it, as the references' blocks do) and
            // leaves through the top or stays trapped. Measured: 0.57 lands under the far
            // light, 0.68 under the near one.
            let t = trace(&body, &light, &quad, 1.5, 0.4, 2.0, 0.0).unwrap();
            let passed = t.total / (0.4 * t.footprint_area);
            assert!((0.45..0.8).contains(&passed), "{distance}: {passed}");
        }
    }

    #[test]
    fn sharpening_keeps_the_energy_and_the_peak_and_ignores_the_scale() {
        let spot = |scale: f32| {
            let mut p = Plane::new(41, 41);
            for y in 0..41 {
                for x in 0..41 {
                    let r2 = ((x as f32 - 25.0).powi(2) + (y as f32 - 18.0).powi(2)) / 40.0;
                    p.set(x, y, scale * (-r2).exp());
                }
            }
            p
        };
        let share = |p: &Plane| {
            let mut v = p.data.clone();
            v.sort_by(|a, b| b.total_cmp(a));
            let top: f32 = v[..v.len() / 20].iter().sum();
            top / v.iter().sum::<f32>()
        };
        let before = spot(1.0);
        let mut p = before.clone();
        sharpen_cores(&mut p, 1.25);
        let (s0, s1): (f32, f32) = (before.data.iter().sum(), p.data.iter().sum());
        assert!((s1 - s0).abs() < 1e-4 * s0, "{s0} → {s1}");
        assert!(
            share(&p) > share(&before) + 0.02,
            "{} → {}",
            share(&before),
            share(&p)
        );
        let argmax = |p: &Plane| {
            (0..p.data.len())
                .max_by(|&a, &b| p.data[a].total_cmp(&p.data[b]))
                .unwrap()
        };
        assert_eq!(argmax(&p), argmax(&before));
        // At a thousandth and a thousand times the light, the same shape at its own scale.
        for scale in [1e-3f32, 1e3] {
            let mut q = spot(scale);
            sharpen_cores(&mut q, 1.25);
            for (a, b) in q.data.iter().zip(&p.data) {
                assert!((a / scale - b).abs() < 1e-5 * p.data[argmax(&p)], "{a} {b}");
            }
        }
        // γ = 1 and an unlit grid are left as they are.
        let mut q = before.clone();
        sharpen_cores(&mut q, 1.0);
        assert_eq!(q.data, before.data);
        let mut dark = Plane::new(4, 4);
        sharpen_cores(&mut dark, 1.25);
        assert!(dark.data.iter().all(|v| *v == 0.0));
    }

    #[test]
    fn refraction_obeys_snell_and_fresnel_at_normal_incidence() {
        let d = normalize([1.0, 0.0, -1.0]);
        let (t, tr) = refract(d, [0.0, 0.0, 1.0], 1.0 / 1.5).unwrap();
        let sin_i = (45f64).to_radians().sin();
        let sin_t = (t[0] * t[0] + t[1] * t[1]).sqrt();
        assert!((sin_i - 1.5 * sin_t).abs() < 1e-12);
        assert!(tr > 0.9 && tr < 1.0);
        let (_, t0) = refract([0.0, 0.0, -1.0], [0.0, 0.0, 1.0], 1.0 / 1.5).unwrap();
        assert!((t0 - 0.96).abs() < 1e-9, "{t0}");
        // Past the critical angle from glass, total internal reflection.
        assert!(refract(normalize([1.0, 0.0, -0.3]), [0.0, 0.0, 1.0], 1.5).is_none());
    }

    #[test]
    fn the_blur_keeps_the_energy_of_an_interior_spot() {
        let mut p = Plane::new(101, 101);
        p.set(50, 50, 1.0);
        let b = gaussian_blur(&p, 6.0);
        assert!((b.sum() - 1.0).abs() < 1e-4, "{}", b.sum());
        assert!(b.get(50, 50) < 0.01);
    }
}
