//! The reduced copy the analysis runs on, the object's cells, and the shadow's first cue:
//! each cell's luminance as a ratio to the lit floor around it and its log-chromaticity's
//! distance from that floor's.

use super::try_buffer;
use crate::raster::{luminance, Image, Plane};
use crate::Result;
use rayon::prelude::*;

/// The image and mask reduced by a whole factor (box filter) to at most `max_side` cells.
pub struct Grid {
    pub width: usize,
    pub height: usize,
    /// Image pixels per cell along each axis.
    pub factor: usize,
    /// Mean linear RGB of each cell.
    pub rgb: Vec<[f32; 3]>,
    /// Mean mask value of each cell (the share of the object in it).
    pub cover: Vec<f32>,
}

impl Grid {
    pub fn reduce(image: &Image, mask: &Plane, max_side: usize) -> Result<Grid> {
        let factor = image.width.max(image.height).div_ceil(max_side).max(1);
        let (w, h) = (
            image.width.div_ceil(factor).max(1),
            image.height.div_ceil(factor).max(1),
        );
        let mut rgb = try_buffer(w * h, [0.0f32; 3])?;
        let mut cover = try_buffer(w * h, 0.0f32)?;
        rgb.par_chunks_mut(w)
            .zip(cover.par_chunks_mut(w))
            .enumerate()
            .for_each(|(j, (rgb_row, cover_row))| {
                let y0 = j * factor;
                let y1 = (y0 + factor).min(image.height);
                let mut acc = vec![[0.0f64; 4]; w];
                for y in y0..y1 {
                    let px = &image.pixels[y * image.width..(y + 1) * image.width];
                    let mk = &mask.data[y * mask.width..(y + 1) * mask.width];
                    for (i, a) in acc.iter_mut().enumerate() {
                        let x0 = i * factor;
                        let x1 = (x0 + factor).min(image.width);
                        let (mut r, mut g, mut b, mut m) = (0.0f32, 0.0f32, 0.0f32, 0.0f32);
                        for (p, &mv) in px[x0..x1].iter().zip(&mk[x0..x1]) {
                            // Negative EXR values are not light; clamp them so ratios stay
                            // meaningful.
                            r += p[0].max(0.0);
                            g += p[1].max(0.0);
                            b += p[2].max(0.0);
                            m += mv.clamp(0.0, 1.0);
                        }
                        a[0] += r as f64;
                        a[1] += g as f64;
                        a[2] += b as f64;
                        a[3] += m as f64;
                    }
                }
                for (i, a) in acc.iter().enumerate() {
                    let x0 = i * factor;
                    let n = (((x0 + factor).min(image.width) - x0) * (y1 - y0)) as f64;
                    rgb_row[i] = [(a[0] / n) as f32, (a[1] / n) as f32, (a[2] / n) as f32];
                    cover_row[i] = (a[3] / n) as f32;
                }
            });
        Ok(Grid {
            width: w,
            height: h,
            factor,
            rgb,
            cover,
        })
    }

    #[inline]
    pub fn lum(&self, i: usize) -> f32 {
        luminance(self.rgb[i])
    }

    /// The object's cells, `None` when the mask selects none.
    pub fn object(&self) -> Result<Option<Object>> {
        let (w, h) = (self.width, self.height);
        let mut inside = try_buffer(w * h, false)?;
        for (i, &c) in inside.iter_mut().zip(&self.cover) {
            *i = c > 0.5;
        }
        let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
        let (mut area, mut cx, mut cy, mut lsum, mut lx, mut ly) =
            (0usize, 0.0, 0.0, 0.0, 0.0, 0.0);
        for y in 0..h {
            for x in 0..w {
                if inside[y * w + x] {
                    x0 = x0.min(x);
                    x1 = x1.max(x);
                    y0 = y0.min(y);
                    y1 = y1.max(y);
                    area += 1;
                    cx += x as f64 + 0.5;
                    cy += y as f64 + 0.5;
                    let l = self.lum(y * w + x) as f64;
                    lsum += l;
                    lx += l * (x as f64 + 0.5);
                    ly += l * (y as f64 + 0.5);
                }
            }
        }
        if area == 0 {
            return Ok(None);
        }
        // The base: the middle of the object's lowest rows, at the bottom of the mask.
        let band = ((y1 - y0 + 1) / 10).max(1);
        let (mut bx, mut bn, mut bx0, mut bx1) = (0.0, 0usize, usize::MAX, 0);
        for y in y1 + 1 - band..=y1 {
            for x in x0..=x1 {
                if inside[y * w + x] {
                    bx += x as f64 + 0.5;
                    bn += 1;
                    bx0 = bx0.min(x);
                    bx1 = bx1.max(x);
                }
            }
        }
        // Near the object: any share of it in the cell, and one cell around (the outline's
        // anti-aliased pixels mix the object's colour with the floor's).
        let mut near = try_buffer(w * h, false)?;
        for y in 0..h {
            for x in 0..w {
                if self.cover[y * w + x] > 0.0 {
                    for ny in y.saturating_sub(1)..(y + 2).min(h) {
                        for nx in x.saturating_sub(1)..(x + 2).min(w) {
                            near[ny * w + nx] = true;
                        }
                    }
                }
            }
        }
        let a = area as f64;
        // A non-finite pixel (an unsanitised EXR) says nothing about the lit side.
        let lit = if lsum > 0.0 && lx.is_finite() && ly.is_finite() {
            [lx / lsum, ly / lsum]
        } else {
            [cx / a, cy / a]
        };
        Ok(Some(Object {
            inside,
            near,
            bbox: [x0, y0, x1, y1],
            area,
            base: [bx / bn as f64, (y1 + 1) as f64],
            base_span: [bx0 as f64, (bx1 + 1) as f64],
            centroid: [cx / a, cy / a],
            lit_centroid: lit,
        }))
    }
}

/// The object in the grid's cells (coordinates in cells, a cell (i, j) spans [i, i + 1) ×
/// [j, j + 1)).
pub struct Object {
    /// Cells more than half covered by the mask.
    pub inside: Vec<bool>,
    /// Cells touching the mask at all, grown by one: neither floor nor shadow.
    pub near: Vec<bool>,
    /// Inclusive bounding box of `inside`: x0, y0, x1, y1.
    pub bbox: [usize; 4],
    pub area: usize,
    /// The middle of the lowest rows, on the mask's bottom edge.
    pub base: [f64; 2],
    /// x extent of the lowest rows.
    pub base_span: [f64; 2],
    pub centroid: [f64; 2],
    /// The luminance-weighted centroid: displaced towards the lit side.
    pub lit_centroid: [f64; 2],
}

impl Object {
    /// The larger side of the bounding box, cells.
    pub fn size(&self) -> f64 {
        let [x0, y0, x1, y1] = self.bbox;
        ((x1 - x0 + 1).max(y1 - y0 + 1)) as f64
    }

    pub fn height(&self) -> f64 {
        (self.bbox[3] - self.bbox[1] + 1) as f64
    }
}

/// Per cell: luminance over the lit floor's there, and the distance of its
/// log-chromaticity from the lit floor's. Cells near the object have ratio 1 (never shadow).
pub struct FloorCues {
    pub ratio: Vec<f32>,
    pub chroma_dist: Vec<f32>,
}

fn log_chroma(rgb: [f32; 3], e: f32) -> [f32; 2] {
    let g = rgb[1] + e;
    [((rgb[0] + e) / g).ln(), ((rgb[2] + e) / g).ln()]
}

/// Monomials of degree ≤ 3 in (x, y): the lit floor's log-luminance is smooth (a light's
/// fall-off and angle, vignetting), a cubic follows a point light's hot spot.
const TERMS: usize = 10;

fn monomials(x: f64, y: f64) -> [f64; TERMS] {
    [
        1.0,
        x,
        y,
        x * x,
        x * y,
        y * y,
        x * x * x,
        x * x * y,
        x * y * y,
        y * y * y,
    ]
}

/// Solves the symmetric system `a c = b` (Gaussian elimination, partial pivoting); `None`
/// when singular.
fn solve(mut a: [[f64; TERMS]; TERMS], mut b: [f64; TERMS]) -> Option<[f64; TERMS]> {
    for k in 0..TERMS {
        let p = (k..TERMS).max_by(|&i, &j| a[i][k].abs().total_cmp(&a[j][k].abs()))?;
        if a[p][k].abs() < 1e-12 {
            return None;
        }
        a.swap(k, p);
        b.swap(k, p);
        let pivot = a[k];
        for i in k + 1..TERMS {
            let f = a[i][k] / pivot[k];
            for (aij, pj) in a[i][k..].iter_mut().zip(&pivot[k..]) {
                *aij -= f * pj;
            }
            b[i] -= f * b[k];
        }
    }
    let mut c = [0.0; TERMS];
    for k in (0..TERMS).rev() {
        let s: f64 = (k + 1..TERMS).map(|j| a[k][j] * c[j]).sum();
        c[k] = (b[k] - s) / a[k][k];
    }
    Some(c)
}

/// Residuals below this (natural log: 70 % of the fit) are left out of the next fit: the
/// fit is of the lit floor, and shadows and dark texture are its outliers.
const OUTLIER_LOG: f64 = -0.36;

impl FloorCues {
    /// `None` when too little floor is left around the object to estimate it.
    ///
    /// The lit floor is a cubic in log-luminance fitted by weighted least squares to the
    /// floor's cells, weighted by closeness to the object (Gaussian, σ = 2.5 object sizes:
    /// what matters is the floor around it), refitted four times without the cells far
    /// below it. Its chromaticity is the weighted mean over the same cells.
    pub fn estimate(grid: &Grid, object: &Object) -> Result<Option<FloorCues>> {
        let (w, h) = (grid.width, grid.height);
        let floor_cells = object.near.iter().filter(|&&n| !n).count();
        if floor_cells < 64 || floor_cells * 20 < w * h {
            return Ok(None);
        }
        let [cx, cy] = object.centroid;
        let scale = 2.0 * object.size();
        let sigma = 2.5 * object.size();
        let coords = |i: usize| {
            (
                ((i % w) as f64 + 0.5 - cx) / scale,
                ((i / w) as f64 + 0.5 - cy) / scale,
            )
        };
        // Every other cell in each direction is plenty for ten coefficients.
        let step = if w * h > 40_000 { 2 } else { 1 };
        let mut samples: Vec<(usize, f64, f64)> = Vec::new();
        samples
            .try_reserve_exact((w / step + 1) * (h / step + 1))
            .map_err(|_| crate::Error::Stage {
                stage: "shadow",
                reason: "cannot allocate the floor's samples".into(),
            })?;
        for y in (0..h).step_by(step) {
            for x in (0..w).step_by(step) {
                let i = y * w + x;
                let l = grid.lum(i) as f64;
                if object.near[i] || !(l > 0.0 && l.is_finite()) {
                    continue;
                }
                let d2 = ((x as f64 + 0.5 - cx).powi(2) + (y as f64 + 0.5 - cy).powi(2))
                    / (sigma * sigma);
                samples.push((i, l.ln(), (-0.5 * d2).exp()));
            }
        }
        if samples.len() < 4 * TERMS {
            return Ok(None);
        }
        let mut coef: Option<[f64; TERMS]> = None;
        for _ in 0..5 {
            let (mut a, mut b) = ([[0.0f64; TERMS]; TERMS], [0.0f64; TERMS]);
            let mut used = 0usize;
            for &(i, ll, wt) in &samples {
                let (x, y) = coords(i);
                let m = monomials(x, y);
                if let Some(c) = &coef {
                    let fit: f64 = m.iter().zip(c).map(|(m, c)| m * c).sum();
                    if ll - fit < OUTLIER_LOG {
                        continue;
                    }
                }
                used += 1;
                for r in 0..TERMS {
                    b[r] += wt * m[r] * ll;
                    for (s, mv) in m.iter().enumerate() {
                        a[r][s] += wt * m[r] * mv;
                    }
                }
            }
            if used < 4 * TERMS {
                break;
            }
            // A touch of ridge keeps a fit over a narrow strip of floor from blowing up.
            for (r, row) in a.iter_mut().enumerate() {
                row[r] += 1e-6 * (1.0 + row[r]);
            }
            match solve(a, b) {
                Some(c) => coef = Some(c),
                None => break,
            }
        }
        let Some(coef) = coef else {
            return Ok(None);
        };
        let fit_at = |i: usize| {
            let (x, y) = coords(i);
            let m = monomials(x, y);
            m.iter().zip(&coef).map(|(m, c)| m * c).sum::<f64>()
        };
        // The lit floor's chromaticity over the inliers.
        let (mut fc, mut fw) = ([0.0f64; 2], 0.0f64);
        for &(i, ll, wt) in &samples {
            let fit = fit_at(i);
            if ll - fit >= OUTLIER_LOG {
                let c = log_chroma(grid.rgb[i], (0.02 * fit.exp()) as f32 + 1e-6);
                fc[0] += wt * c[0] as f64;
                fc[1] += wt * c[1] as f64;
                fw += wt;
            }
        }
        if fw <= 0.0 {
            return Ok(None);
        }
        let fc = [(fc[0] / fw) as f32, (fc[1] / fw) as f32];
        let mut ratio = try_buffer(w * h, 1.0f32)?;
        let mut chroma_dist = try_buffer(w * h, f32::INFINITY)?;
        for i in 0..w * h {
            if object.near[i] {
                continue;
            }
            let fl = fit_at(i).exp() as f32;
            ratio[i] = grid.lum(i) / fl;
            let c = log_chroma(grid.rgb[i], 0.02 * fl + 1e-6);
            chroma_dist[i] = (c[0] - fc[0]).hypot(c[1] - fc[1]);
        }
        Ok(Some(FloorCues { ratio, chroma_dist }))
    }
}
