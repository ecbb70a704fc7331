//! Depth recovery (paper 3.1, after Khan et al. 2006): "dark is deep".
//!
//! 1. Luminance of the object's pixels (Rec. 709 on linear RGB), everything else ignored.
//! 2. Optional sigmoidal compression `Lⁿ / (Lⁿ + σⁿ)`, σ the object's log-average luminance,
//!    so the result does not depend on exposure (HDR inputs spanning 1e-8..1e8 work alike).
//! 3. A bilateral filter (Tomasi & Manduchi) that removes texture but keeps the shading's
//!    large steps; pixels outside the mask carry no weight. Spatial σ is a fraction of the
//!    object's size, range σ a fraction of its luminance spread, so the result does not
//!    depend on resolution or exposure either. Large kernels run on a bilateral grid
//!    (Chen, Paris & Durand 2007), small ones directly.
//! 4. Reshaping: normalise to [0, 1] between robust percentiles, apply `gamma`, lift the
//!    darkest point to `lift` (the object stands in front of the background), and fall to 0
//!    at the silhouette over `edge_falloff` of the object's size, times the mask's coverage.

use crate::error::{try_vec, try_with_capacity};
use crate::raster::Plane;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DepthParams {
    /// Sigmoid exponent n of the compression; 0 switches compression off.
    pub compression: f64,
    /// Bilateral spatial σ as a fraction of the object's size (larger bounding-box side).
    pub spatial_sigma: f64,
    /// Bilateral range σ as a fraction of the object's luminance spread (2nd–98th percentile).
    pub range_sigma: f64,
    /// Exponent applied to the normalised filtered luminance (>1 flattens, <1 bulges).
    pub gamma: f64,
    /// Depth of the object's darkest point, in [0, 1).
    pub lift: f64,
    /// Width of the fall to 0 at the silhouette, as a fraction of the object's size.
    pub edge_falloff: f64,
    /// Bright is deep instead of near (for dark objects on bright backgrounds).
    pub invert: bool,
    /// Feather of the mask in pixels of the full-resolution image (box-blur radius, 3 passes).
    pub feather: f64,
}

impl Default for DepthParams {
    fn default() -> Self {
        DepthParams {
            compression: 0.73,
            spatial_sigma: 0.03,
            range_sigma: 0.25,
            gamma: 1.0,
            lift: 0.2,
            edge_falloff: 0.08,
            invert: false,
            feather: 0.0,
        }
    }
}

impl DepthParams {
    pub fn validate(&self) -> Result<()> {
        let check = |name, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && v >= lo && v <= hi {
                Ok(())
            } else {
                Err(Error::param(name, v, format!("must be in [{lo}, {hi}]")))
            }
        };
        check("depth.compression", self.compression, 0.0, 4.0)?;
        check("depth.spatial_sigma", self.spatial_sigma, 0.0, 1.0)?;
        check("depth.range_sigma", self.range_sigma, 1e-3, 100.0)?;
        check("depth.gamma", self.gamma, 0.05, 20.0)?;
        check("depth.lift", self.lift, 0.0, 0.99)?;
        check("depth.edge_falloff", self.edge_falloff, 0.0, 1.0)?;
        check("depth.feather", self.feather, 0.0, 1000.0)?;
        Ok(())
    }
}

/// Recovers depth in [0, 1] over the frame. `lum` and `mask` are the frame's luminance and
/// coverage (same size); `object_size` is the larger side of the object's bounding box in
/// the frame's pixels; `scale` is frame pixels per full-resolution pixel (for `feather`).
pub fn recover_depth(
    lum: &Plane,
    mask: &Plane,
    object_size: f64,
    scale: f64,
    p: &DepthParams,
) -> Result<Plane> {
    p.validate()?;
    if (lum.width, lum.height) != (mask.width, mask.height) {
        return Err(Error::SizeMismatch {
            what: "depth source".into(),
            got_w: lum.width,
            got_h: lum.height,
            want_w: mask.width,
            want_h: mask.height,
        });
    }
    let mask = if p.feather * scale >= 0.5 {
        feather_mask(mask, (p.feather * scale).round() as usize)?
    } else {
        mask.try_clone("depth")?
    };
    let mut inside: Vec<usize> = try_with_capacity("depth", mask.data.len())?;
    inside.extend((0..mask.data.len()).filter(|&i| mask.data[i] > 0.0));
    if inside.is_empty() {
        return Err(Error::EmptyMask);
    }
    // 1-2. Luminance, sanitised and compressed. Work in f64 for the statistics so
    // 1e-8..1e8 inputs keep their ratios.
    let clean = |v: f32| {
        if v.is_finite() {
            v.max(0.0) as f64
        } else {
            0.0
        }
    };
    let log_avg = {
        let floor = 1e-12;
        let s: f64 = inside
            .iter()
            .map(|&i| (clean(lum.data[i]) + floor).ln())
            .sum();
        (s / inside.len() as f64).exp()
    };
    let compress = |l: f64| -> f64 {
        if p.compression > 0.0 {
            let a = (l / log_avg.max(1e-30)).powf(p.compression);
            if a.is_finite() {
                a / (a + 1.0)
            } else {
                1.0
            }
        } else {
            l / log_avg.max(1e-30)
        }
    };
    let mut comp = Plane::try_new("depth", lum.width, lum.height)?;
    for &i in &inside {
        // Uncompressed, L/σ of an f32 can pass f32's range (1e38 over a log-average of
        // 1e-12): kept finite so every statistic below is.
        comp.data[i] = compress(clean(lum.data[i])).min(f32::MAX as f64) as f32;
    }
    let (lo, hi) = percentiles(&comp, &inside, 0.02, 0.98)?;
    let spread = (hi - lo).max(0.0);
    // 3. Bilateral filter.
    let sigma_s = (p.spatial_sigma * object_size).max(0.0);
    let sigma_r = (p.range_sigma * spread).max(1e-12);
    let filtered = if sigma_s < 0.5 || spread <= 0.0 {
        comp.try_clone("depth")?
    } else if sigma_s <= 2.5 {
        bilateral_direct(&comp, &mask, sigma_s, sigma_r)?
    } else {
        bilateral_grid(&comp, &mask, sigma_s, sigma_r)?
    };
    // 4. Reshape.
    let (flo, fhi) = percentiles(&filtered, &inside, 0.01, 0.99)?;
    let range = fhi - flo;
    let dist = distance_inside(&mask)?;
    let falloff_px = p.edge_falloff * object_size;
    let mut depth = Plane::try_new("depth", lum.width, lum.height)?;
    for &i in &inside {
        let mut t = if range > 1e-12 * fhi.abs().max(1e-30) && range > 0.0 {
            ((filtered.data[i] as f64 - flo) / range).clamp(0.0, 1.0)
        } else {
            1.0
        };
        if p.invert {
            t = 1.0 - t;
        }
        let shaped = p.lift + (1.0 - p.lift) * t.powf(p.gamma);
        let edge = if falloff_px > 0.0 {
            smoothstep((dist.data[i] as f64 / falloff_px).min(1.0))
        } else {
            1.0
        };
        depth.data[i] = (shaped * edge * mask.data[i].clamp(0.0, 1.0) as f64) as f32;
    }
    Ok(depth)
}

fn smoothstep(t: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Percentiles `a`, `b` (fractions) of `plane` over the indices `idx` (not empty).
fn percentiles(plane: &Plane, idx: &[usize], a: f64, b: f64) -> Result<(f64, f64)> {
    let mut v: Vec<f32> = try_with_capacity("depth", idx.len())?;
    v.extend(idx.iter().map(|&i| plane.data[i]));
    Ok(percentiles_of(&mut v, (a, b)))
}

/// Percentiles `(a, b)` (fractions) of `v` (not empty), which is reordered.
fn percentiles_of(v: &mut [f32], (a, b): (f64, f64)) -> (f64, f64) {
    let n = v.len();
    let ia = ((n - 1) as f64 * a).round() as usize;
    let ib = ((n - 1) as f64 * b).round() as usize;
    let lo = *v.select_nth_unstable_by(ia, f32::total_cmp).1 as f64;
    let hi = *v.select_nth_unstable_by(ib, f32::total_cmp).1 as f64;
    (lo, hi)
}

/// Direct masked bilateral filter: the definition, used for small kernels and as the
/// tests' reference for the grid.
pub fn bilateral_direct(l: &Plane, mask: &Plane, sigma_s: f64, sigma_r: f64) -> Result<Plane> {
    use rayon::prelude::*;
    let r = (3.0 * sigma_s).ceil() as i64;
    let (w, h) = (l.width, l.height);
    let mut out = Plane::try_new("depth", w, h)?;
    out.data.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        for (x, o) in row.iter_mut().enumerate() {
            if mask.get(x, y) <= 0.0 {
                continue;
            }
            let c = l.get(x, y) as f64;
            let (mut num, mut den) = (0.0, 0.0);
            for dy in -r..=r {
                for dx in -r..=r {
                    let (xx, yy) = (x as i64 + dx, y as i64 + dy);
                    let m = mask.get_or_zero(xx, yy) as f64;
                    if m <= 0.0 {
                        continue;
                    }
                    let v = l.get(xx as usize, yy as usize) as f64;
                    let ws = (-((dx * dx + dy * dy) as f64) / (2.0 * sigma_s * sigma_s)).exp();
                    let wr = (-((v - c) * (v - c)) / (2.0 * sigma_r * sigma_r)).exp();
                    num += ws * wr * m * v;
                    den += ws * wr * m;
                }
            }
            *o = if den > 0.0 {
                (num / den) as f32
            } else {
                c as f32
            };
        }
    });
    Ok(out)
}

/// The most cells [`bilateral_grid`] holds for a `w` × `h` frame: 2 per pixel, plus room for
/// thin frames (`2¹⁶ + 64(w + h)`). With two f64 buffers that is 32 bytes per frame pixel
/// plus about 1 MiB. Without a bound the range axis, (max − min)/σr cells, is unbounded: a
/// uniform object with one highlight asks for terabytes.
pub fn max_grid_cells(w: usize, h: usize) -> usize {
    w.saturating_mul(h)
        .saturating_mul(2)
        .saturating_add(1 << 16)
        .saturating_add(w.saturating_add(h).saturating_mul(64))
}

/// The percentiles of the object's values that the grid's range axis always spans (each
/// widened by [`GRID_AXIS_MARGIN`] range σ's); values beyond are clamped onto the axis.
/// They lie outside the reshape's 1–99 % (see [`recover_depth`]): a value clamped here is
/// one the reshape clamps to 0 or 1 anyway, and a value more than 3σr from all of the
/// central 99 % has a range weight below e^(−4.5) = 1.1 % with each of them, so clamping it
/// leaves their filtered values almost unchanged. The data's extremes cannot size the axis:
/// one hot pixel 10⁴ above a uniform object is 10⁹ range σ's away.
const GRID_AXIS_PERCENTILES: (f64, f64) = (0.005, 0.995);

/// Range σ's beyond [`GRID_AXIS_PERCENTILES`] that the grid's range axis still holds.
const GRID_AXIS_MARGIN: f64 = 3.0;

/// Bilateral grid: splat (m·L, m) into cells of σs × σs × σr, blur each axis with the
/// binomial [1 4 6 4 1]/16 (a Gaussian of σ = 1 cell), slice trilinearly.
///
/// Bounded: the range axis spans the object's central values (see
/// [`GRID_AXIS_PERCENTILES`]; values beyond are clamped to its ends, for the splat and the
/// slice alike), and the grid holds at most [`max_grid_cells`]. Where σr-sized range cells
/// would exceed that, the range cells grow to fit, which widens the effective range σ to one
/// cell: weaker edge-stopping, never a larger grid. The bound holds for σs > 2.5 px, where
/// [`recover_depth`] uses the grid (smaller kernels run directly).
pub fn bilateral_grid(l: &Plane, mask: &Plane, sigma_s: f64, sigma_r: f64) -> Result<Plane> {
    const STAGE: &str = "depth (bilateral grid)";
    let (w, h) = (l.width, l.height);
    let mut values: Vec<f32> = try_with_capacity(STAGE, l.data.len())?;
    values.extend(
        (0..l.data.len())
            .filter(|&i| mask.data[i] > 0.0)
            .map(|i| l.data[i]),
    );
    let mut out = Plane::try_new(STAGE, w, h)?;
    if values.is_empty() {
        return Ok(out);
    }
    let (lmin, lmax) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v as f64), b.max(v as f64))
        });
    let (plo, phi) = percentiles_of(&mut values, GRID_AXIS_PERCENTILES);
    drop(values);
    let lo = lmin.max(plo - GRID_AXIS_MARGIN * sigma_r);
    let hi = lmax.min(phi + GRID_AXIS_MARGIN * sigma_r).max(lo);
    let span = hi - lo;
    let pad = 2usize;
    let gw = (w as f64 / sigma_s).ceil() as usize + 1 + 2 * pad;
    let gh = (h as f64 / sigma_s).ceil() as usize + 1 + 2 * pad;
    // Range cells between the axis's ends: σr each where the bound allows, else as many as
    // it allows (at least 3: the bound leaves 8 per spatial cell, see `max_grid_cells`).
    let most = (max_grid_cells(w, h) / (gw * gh)).max(8) - 1 - 2 * pad;
    let wanted = (span / sigma_r).ceil();
    let (cells, cell) = if wanted <= most as f64 {
        (wanted as usize, sigma_r)
    } else {
        (most, span / most as f64)
    };
    let gr = cells + 1 + 2 * pad;
    let total = gw * gh * gr;
    let mut num = try_vec(STAGE, total, 0.0f64)?;
    let mut den = try_vec(STAGE, total, 0.0f64)?;
    let axis = |v: f64| v.clamp(lo, hi);
    // The eight cells around pixel (x, y) of (clamped) value v, with their trilinear
    // weights: the splat and the slice use the same ones.
    let corners = |x: usize, y: usize, v: f64| {
        let (gx, gy, gz) = (
            (x as f64 + 0.5) / sigma_s + pad as f64,
            (y as f64 + 0.5) / sigma_s + pad as f64,
            ((v - lo) / cell).clamp(0.0, cells as f64) + pad as f64,
        );
        let (x0, y0, z0) = (gx.floor(), gy.floor(), gz.floor());
        let (tx, ty, tz) = (gx - x0, gy - y0, gz - z0);
        let (x0, y0, z0) = (x0 as usize, y0 as usize, z0 as usize);
        let mut out = [(0usize, 0.0f64); 8];
        let mut k = 0;
        for (dz, wz) in [(0, 1.0 - tz), (1, tz)] {
            for (dy, wy) in [(0, 1.0 - ty), (1, ty)] {
                for (dx, wx) in [(0, 1.0 - tx), (1, tx)] {
                    out[k] = (((z0 + dz) * gh + y0 + dy) * gw + x0 + dx, wx * wy * wz);
                    k += 1;
                }
            }
        }
        out
    };
    for y in 0..h {
        for x in 0..w {
            let m = mask.get(x, y) as f64;
            if m <= 0.0 {
                continue;
            }
            let v = axis(l.get(x, y) as f64);
            for (i, wgt) in corners(x, y, v) {
                let wgt = wgt * m;
                num[i] += wgt * v;
                den[i] += wgt;
            }
        }
    }
    for buf in [&mut num, &mut den] {
        blur_axis(buf, gw, gh, gr, 1);
        blur_axis(buf, gw, gh, gr, gw);
        blur_axis(buf, gw, gh, gr, gw * gh);
    }
    for y in 0..h {
        for x in 0..w {
            if mask.get(x, y) <= 0.0 {
                continue;
            }
            let v = axis(l.get(x, y) as f64);
            let (mut n, mut d) = (0.0, 0.0);
            for (i, wgt) in corners(x, y, v) {
                n += wgt * num[i];
                d += wgt * den[i];
            }
            out.set(x, y, if d > 1e-300 { (n / d) as f32 } else { v as f32 });
        }
    }
    Ok(out)
}

/// Blurs a 3-D grid along the axis with element stride `stride` by [1 4 6 4 1]/16.
fn blur_axis(buf: &mut [f64], gw: usize, gh: usize, gr: usize, stride: usize) {
    let len = if stride == 1 {
        gw
    } else if stride == gw {
        gh
    } else {
        gr
    };
    let total = gw * gh * gr;
    let mut line = vec![0.0f64; len];
    for start in 0..total {
        // `start` is the first element of a line along this axis.
        let along = (start / stride) % len;
        if along != 0 {
            continue;
        }
        for (k, l) in line.iter_mut().enumerate() {
            *l = buf[start + k * stride];
        }
        for k in 0..len {
            let g = |o: i64| -> f64 {
                let j = k as i64 + o;
                if j < 0 || j >= len as i64 {
                    0.0
                } else {
                    line[j as usize]
                }
            };
            buf[start + k * stride] = (g(-2) + 4.0 * g(-1) + 6.0 * g(0) + 4.0 * g(1) + g(2)) / 16.0;
        }
    }
}

/// Euclidean distance from each inside pixel (mask ≥ 0.5) to the nearest outside pixel
/// (or the frame's border: the frame holds the object with a margin), exact
/// (Felzenszwalb & Huttenlocher's lower envelope of parabolas, one pass per axis).
pub fn distance_inside(mask: &Plane) -> Result<Plane> {
    let (w, h) = (mask.width, mask.height);
    let inf = 1e20f64;
    let mut f: Vec<f64> = try_with_capacity("depth", mask.data.len())?;
    f.extend(mask.data.iter().map(|&m| if m >= 0.5 { inf } else { 0.0 }));
    let mut col = vec![0.0; h.max(w)];
    let mut out = vec![0.0; h.max(w)];
    for x in 0..w {
        for y in 0..h {
            col[y] = f[y * w + x];
        }
        edt_1d(&col[..h], &mut out[..h]);
        for y in 0..h {
            f[y * w + x] = out[y];
        }
    }
    for y in 0..h {
        col[..w].copy_from_slice(&f[y * w..(y + 1) * w]);
        edt_1d(&col[..w], &mut out[..w]);
        f[y * w..(y + 1) * w].copy_from_slice(&out[..w]);
    }
    let mut out = Plane::try_new("depth", w, h)?;
    for (o, &v) in out.data.iter_mut().zip(&f) {
        *o = v.sqrt().min(1e9) as f32;
    }
    Ok(out)
}

/// 1-D squared distance transform with an implicit 0 just beyond both ends. Samples at
/// "infinity" are left out of the lower envelope (their parabola never wins once a finite
/// one exists), which keeps the arithmetic exact.
fn edt_1d(f: &[f64], d: &mut [f64]) {
    let n = f.len();
    let pts: Vec<(f64, f64)> = std::iter::once((-1.0, 0.0))
        .chain(
            f.iter()
                .enumerate()
                .filter(|(_, &v)| v < 1e19)
                .map(|(i, &v)| (i as f64, v)),
        )
        .chain(std::iter::once((n as f64, 0.0)))
        .collect();
    let mut v: Vec<usize> = vec![0];
    let mut z: Vec<f64> = vec![f64::NEG_INFINITY, f64::INFINITY];
    for q in 1..pts.len() {
        loop {
            let p = v[v.len() - 1];
            let (xq, gq) = pts[q];
            let (xp, gp) = pts[p];
            let s = ((gq + xq * xq) - (gp + xp * xp)) / (2.0 * (xq - xp));
            if s <= z[v.len() - 1] {
                v.pop();
                z.truncate(v.len());
                z.push(f64::INFINITY);
            } else {
                let l = v.len();
                z[l] = s;
                z.push(f64::INFINITY);
                v.push(q);
                break;
            }
        }
    }
    let mut k = 0;
    for (q, out) in d.iter_mut().enumerate().take(n) {
        let x = q as f64;
        while z[k + 1] < x {
            k += 1;
        }
        let (xp, gp) = pts[v[k]];
        *out = (x - xp) * (x - xp) + gp;
    }
}

/// Three box blurs of radius `r` (≈ a Gaussian of σ = r), the mask's feather.
pub fn feather_mask(mask: &Plane, r: usize) -> Result<Plane> {
    let mut p = mask.try_clone("depth")?;
    for _ in 0..3 {
        p = box_blur_h(&p, r)?;
        p = transpose(&box_blur_h(&transpose(&p)?, r)?)?;
    }
    Ok(p)
}

fn box_blur_h(p: &Plane, r: usize) -> Result<Plane> {
    let mut out = Plane::try_new("depth", p.width, p.height)?;
    let norm = 1.0 / (2 * r + 1) as f64;
    for y in 0..p.height {
        let row = &p.data[y * p.width..(y + 1) * p.width];
        let mut acc = 0.0f64;
        let at = |i: i64| -> f64 {
            if i < 0 || i >= p.width as i64 {
                0.0
            } else {
                row[i as usize] as f64
            }
        };
        for i in -(r as i64)..=(r as i64) {
            acc += at(i);
        }
        for x in 0..p.width {
            out.data[y * p.width + x] = (acc * norm) as f32;
            acc += at(x as i64 + r as i64 + 1) - at(x as i64 - r as i64);
        }
    }
    Ok(out)
}

fn transpose(p: &Plane) -> Result<Plane> {
    Plane::try_from_fn("depth", p.height, p.width, |x, y| p.get(y, x))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn disc(w: usize, h: usize, r: f64) -> Plane {
        Plane::from_fn(w, h, |x, y| {
            let dx = x as f64 + 0.5 - w as f64 / 2.0;
            let dy = y as f64 + 0.5 - h as f64 / 2.0;
            ((dx * dx + dy * dy).sqrt() < r) as u8 as f32
        })
    }

    #[test]
    fn distance_transform_matches_brute_force() {
        let m = disc(23, 17, 7.0);
        let d = distance_inside(&m).unwrap();
        for y in 0..17 {
            for x in 0..23 {
                if m.get(x, y) < 0.5 {
                    assert_eq!(d.get(x, y), 0.0);
                    continue;
                }
                let mut best = f64::INFINITY;
                for yy in -1..=17i64 {
                    for xx in -1..=23i64 {
                        if m.get_or_zero(xx, yy) < 0.5 {
                            let dd = ((xx - x as i64).pow(2) + (yy - y as i64).pow(2)) as f64;
                            best = best.min(dd);
                        }
                    }
                }
                assert!((d.get(x, y) as f64 - best.sqrt()).abs() < 1e-4, "({x},{y})");
            }
        }
    }

    #[test]
    fn bilateral_grid_is_close_to_direct() {
        let m = disc(64, 64, 28.0);
        let l = Plane::from_fn(64, 64, |x, y| {
            let base = if x < 32 { 0.2 } else { 0.8 };
            base + 0.05 * (((x * 7 + y * 13) % 5) as f32 / 5.0)
        });
        let a = bilateral_direct(&l, &m, 4.0, 0.1).unwrap();
        let b = bilateral_grid(&l, &m, 4.0, 0.1).unwrap();
        let mut worst = 0.0f32;
        for i in 0..l.data.len() {
            if m.data[i] > 0.0 {
                worst = worst.max((a.data[i] - b.data[i]).abs());
            }
        }
        // The step (0.6) survives in both; the grid's approximation is within 5% of it.
        assert!(worst < 0.03, "worst difference {worst}");
        assert!(b.get(16, 32) < 0.35 && b.get(48, 32) > 0.7);
    }

    #[test]
    fn depth_is_bounded_zero_outside_and_exposure_invariant() {
        let m = disc(48, 40, 15.0);
        let lum = Plane::from_fn(48, 40, |x, _| 0.1 + x as f32 / 48.0);
        let p = DepthParams::default();
        let d1 = recover_depth(&lum, &m, 30.0, 1.0, &p).unwrap();
        let scaled = Plane {
            data: lum.data.iter().map(|v| v * 1e6).collect(),
            ..lum.clone()
        };
        let d2 = recover_depth(&scaled, &m, 30.0, 1.0, &p).unwrap();
        for i in 0..m.data.len() {
            assert!((0.0..=1.0).contains(&d1.data[i]));
            if m.data[i] == 0.0 {
                assert_eq!(d1.data[i], 0.0);
            }
            assert!((d1.data[i] - d2.data[i]).abs() < 1e-4);
        }
        assert!(d1.max() > 0.9);
    }

    #[test]
    fn empty_mask_is_refused() {
        let m = Plane::new(8, 8);
        let l = Plane::filled(8, 8, 0.5);
        assert!(matches!(
            recover_depth(&l, &m, 8.0, 1.0, &DepthParams::default()),
            Err(Error::EmptyMask)
        ));
    }
}
