//! The straight edges that pass behind the object: a wall's foot, a table's edge, a shelf.
//!
//! A patch inpainting alone lets the region with the longer border flood the hole (a vase
//! standing against a wall has wall on three sides of its upper half, so the wall grows
//! down into it and the floor's edge comes out too low). Where a straight edge meets the
//! hole on one side and leaves it on the other, it surely runs on behind the object; the
//! inpainting then fills each side of that line from its own side of the photo, and the
//! patches along the line from patches along it elsewhere, so the edge continues straight.
//!
//! The edges are found by a Hough transform of the luminance gradient in a ring of known
//! pixels around the hole, and kept only when the line has edge support before and after
//! the hole and the two sides differ in brightness along it (the seams of a checker or of
//! floorboards have similar colours on both sides and are left to the patches).

use super::background::Role;
use crate::error::{try_vec, try_with_capacity};
use crate::Result;

const STAGE: &str = "background";

/// A line `nx·x + ny·y = rho` over pixel centres (pixel (i, j) at (i + 0.5, j + 0.5)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line {
    pub nx: f32,
    pub ny: f32,
    pub rho: f32,
}

impl Line {
    /// The signed distance of pixel (x, y)'s centre.
    #[inline]
    pub fn signed(&self, x: usize, y: usize) -> f32 {
        self.nx * (x as f32 + 0.5) + self.ny * (y as f32 + 0.5) - self.rho
    }

    /// The same line on a grid `k` times coarser.
    pub fn coarser(&self, k: f32) -> Line {
        Line {
            rho: self.rho / k,
            ..*self
        }
    }
}

/// The Hough peaks looked at, strongest first.
const CANDIDATES: usize = 16;
/// Lines kept at most.
const MAX_LINES: usize = 2;
/// Angle bins over 180°.
const ANGLES: usize = 180;
/// The least relative brightness difference between the line's two sides.
const MIN_CONTRAST: f32 = 0.12;

/// The hole's larger side, in pixels, up to which the edges are searched at the photo's own
/// resolution. A larger hole is searched on a block-averaged copy whose hole is at most
/// this (an edge is a long, straight feature: a few hundred pixels of it place it well) and
/// each line found is refitted at full resolution in a band around it. Without this the
/// search of a 12 MP photo's 1 MP object took longer than its whole inpainting.
pub const SEARCH_EXTENT: usize = 512;

/// The straight edges of `rgb` (`w × h`, roles in `role`) that run through the hole, the
/// strongest first. Memory: a distance and a gradient per pixel of the searched copy
/// (20 bytes), the copy itself when the hole is larger than [`SEARCH_EXTENT`] (16 bytes a
/// block) and the Hough accumulator (180 angles × twice the diagonal, 4 bytes each), all
/// fallible.
pub fn through_hole(w: usize, h: usize, rgb: &[[f32; 3]], role: &[Role]) -> Result<Vec<Line>> {
    if w < 8 || h < 8 {
        return Ok(Vec::new());
    }
    let Some([x0, y0, x1, y1]) = super::background::hole_box(w, h, role) else {
        return Ok(Vec::new());
    };
    let extent = (x1 - x0).max(y1 - y0) + 1;
    let k = extent.div_ceil(SEARCH_EXTENT).max(1);
    if k == 1 {
        return search(w, h, rgb, role, [x0, y0, x1, y1]);
    }
    let (cw, ch, crgb, crole) = super::background::reduced(w, h, rgb, role, k)?;
    // The copy's hole is the photo's, block by block.
    let coarse = search(cw, ch, &crgb, &crole, [x0 / k, y0 / k, x1 / k, y1 / k])?;
    let ring = ring_width(extent);
    let grown = [
        x0.saturating_sub(ring as usize),
        y0.saturating_sub(ring as usize),
        (x1 + ring as usize).min(w - 1),
        (y1 + ring as usize).min(h - 1),
    ];
    let mut out = Vec::with_capacity(coarse.len());
    for l in coarse {
        // Block (i, j)'s centre is at ((i + 0.5) k, (j + 0.5) k) in the photo's pixels.
        let line = Line {
            rho: l.rho * k as f32,
            ..l
        };
        out.push(refit(line, w, rgb, role, grown, k)?);
    }
    Ok(out)
}

/// A line found on the copy reduced by `k`, refitted to the photo's own edge pixels in a
/// band of `2k + 1` pixels each side of it inside `grown` (the hole's box and the ring
/// round it): the copy places it within about `k / 2` pixels, the photo's gradients
/// within a fraction of one.
fn refit(
    line: Line,
    w: usize,
    rgb: &[[f32; 3]],
    role: &[Role],
    grown: [usize; 4],
    k: usize,
) -> Result<Line> {
    let band = (2 * k + 1) as f32;
    let h = role.len() / w;
    // The band's pixels in the box: at most its width times the box's diagonal.
    let (bw, bh) = (grown[2] - grown[0] + 1, grown[3] - grown[1] + 1);
    let diag = ((bw * bw + bh * bh) as f64).sqrt().ceil() as usize + 1;
    let mut grads = try_with_capacity(STAGE, ((2.0 * band) as usize + 2).saturating_mul(diag))?;
    for y in grown[1].max(1)..=grown[3].min(h - 2) {
        for x in grown[0].max(1)..=grown[2].min(w - 2) {
            if line.signed(x, y).abs() > band {
                continue;
            }
            if let Some((gx, gy)) = sobel(w, rgb, role, x, y) {
                grads.push((x, y, gx, gy));
            }
        }
    }
    if grads.len() < 16 {
        return Ok(line);
    }
    let mut mags = try_with_capacity(STAGE, grads.len())?;
    mags.extend(grads.iter().map(|g| g.2.hypot(g.3)));
    let q = mags.len() * 9 / 10;
    mags.select_nth_unstable_by(q, |a, b| a.total_cmp(b));
    // The band is mostly the edge's own pixels: half its strong gradients' level.
    let strong = mags[q].max(1e-6);
    let line = refine(line, &grads, strong, band);
    Ok((0..2).fold(line, |l, _| refine(l, &grads, strong, 3.0)))
}

/// The Sobel gradient at (x, y) of the channel that changes most (a wall and a wooden floor
/// may differ in colour far more than in brightness), where all 8 neighbours are known.
// The channel loop indexes each of the 8 neighbours' colour by the channel.
#[allow(clippy::needless_range_loop)]
fn sobel(w: usize, rgb: &[[f32; 3]], role: &[Role], x: usize, y: usize) -> Option<(f32, f32)> {
    if (y - 1..=y + 1).any(|yy| (x - 1..=x + 1).any(|xx| role[yy * w + xx] != Role::Known)) {
        return None;
    }
    let (mut gx, mut gy) = (0f32, 0f32);
    for c in 0..3 {
        let l = |dx: i64, dy: i64| rgb[(y as i64 + dy) as usize * w + (x as i64 + dx) as usize][c];
        let cx = (l(1, -1) + 2.0 * l(1, 0) + l(1, 1)) - (l(-1, -1) + 2.0 * l(-1, 0) + l(-1, 1));
        let cy = (l(-1, 1) + 2.0 * l(0, 1) + l(1, 1)) - (l(-1, -1) + 2.0 * l(0, -1) + l(1, -1));
        if cx.hypot(cy) > gx.hypot(gy) {
            (gx, gy) = (cx, cy);
        }
    }
    Some((gx, gy))
}

/// The width of the ring of known pixels round a hole of larger side `extent` in which edges
/// are looked for.
fn ring_width(extent: usize) -> f32 {
    (extent as f32 * 0.15).max(6.0)
}

/// [`through_hole`] on the grid it is given, whose hole has the box `[x0, y0, x1, y1]`.
fn search(
    w: usize,
    h: usize,
    rgb: &[[f32; 3]],
    role: &[Role],
    [x0, y0, x1, y1]: [usize; 4],
) -> Result<Vec<Line>> {
    let extent = (x1 - x0).max(y1 - y0) + 1;
    let ring = ring_width(extent);
    let near = distance_to_hole(w, h, role, ring, [x0, y0, x1, y1])?;
    let known = |x: usize, y: usize| role[y * w + x] == Role::Known;
    // Gradients of the ring's known pixels (Sobel, where all 8 neighbours are known).
    let ring_count = near.iter().filter(|d| **d <= ring).count();
    let mut grads: Vec<(usize, usize, f32, f32)> = try_with_capacity(STAGE, ring_count)?;
    // The known pixels of the ring, where the sides' colours are compared.
    let mut ring_px: Vec<u32> = try_with_capacity(STAGE, ring_count)?;
    ring_px.extend(
        (0..w * h)
            .filter(|&i| role[i] == Role::Known && near[i] <= ring)
            .map(|i| i as u32),
    );
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let i = y * w + x;
            if !known(x, y) || near[i] > ring {
                continue;
            }
            if let Some((gx, gy)) = sobel(w, rgb, role, x, y) {
                grads.push((x, y, gx, gy));
            }
        }
    }
    if grads.len() < 16 {
        return Ok(Vec::new());
    }
    let mut mags = try_with_capacity(STAGE, grads.len())?;
    mags.extend(grads.iter().map(|g| g.2.hypot(g.3)));
    let k = mags.len() * 4 / 5;
    mags.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
    let strong = mags[k].max(1e-6);
    let diag = ((w * w + h * h) as f32).sqrt();
    let nrho = 2 * diag.ceil() as usize + 1;
    let mut acc = try_vec(STAGE, ANGLES * nrho, 0f32)?;
    let unit = |a: usize| {
        let t = a as f32 * std::f32::consts::PI / ANGLES as f32;
        (t.cos(), t.sin())
    };
    for &(x, y, gx, gy) in &grads {
        let m = gx.hypot(gy);
        if m < strong {
            continue;
        }
        let t = gy.atan2(gx).rem_euclid(std::f32::consts::PI);
        let a0 = (t / std::f32::consts::PI * ANGLES as f32).round() as i64;
        for da in -1..=1 {
            let a = (a0 + da).rem_euclid(ANGLES as i64) as usize;
            let (c, s) = unit(a);
            let rho = c * (x as f32 + 0.5) + s * (y as f32 + 0.5);
            let r = (rho + diag).round() as usize;
            if r < nrho {
                acc[a * nrho + r] += 1.0;
            }
        }
    }
    // A soft edge spreads its votes over a few distances: summed over 5 bins.
    let mut orig = try_vec(STAGE, nrho, 0f32)?;
    for a in 0..ANGLES {
        let row = &mut acc[a * nrho..(a + 1) * nrho];
        orig.copy_from_slice(row);
        for (r, v) in row.iter_mut().enumerate() {
            *v = orig[r.saturating_sub(2)..=(r + 2).min(nrho - 1)]
                .iter()
                .sum();
        }
    }
    // Candidate peaks, strongest first.
    let mut peaks: Vec<(f32, usize, usize)> = Vec::new();
    for a in 0..ANGLES {
        for r in 1..nrho - 1 {
            let v = acc[a * nrho + r];
            if v >= 6.0 && v >= acc[a * nrho + r - 1] && v > acc[a * nrho + r + 1] {
                peaks.push((v, a, r));
            }
        }
    }
    peaks.sort_by(|p, q| q.0.total_cmp(&p.0));
    let mut out: Vec<Line> = Vec::new();
    for &(_, a, r) in peaks.iter().take(CANDIDATES) {
        let (c, s) = unit(a);
        let line = Line {
            nx: c,
            ny: s,
            rho: r as f32 - diag,
        };
        let dup = out.iter().any(|l| {
            (l.nx * line.nx + l.ny * line.ny).abs() > 0.98 && (l.rho - line.rho).abs() < ring
        });
        // A loose look first (the peak places the line within a few pixels), then the
        // line refitted and looked at closely.
        if dup || crosses(&line, w, h, role, &grads, strong, ring, &near, 3.0).is_none() {
            continue;
        }
        let line = (0..3).fold(line, |l, _| refine(l, &grads, strong, 3.0));
        let Some(middle) = crosses(&line, w, h, role, &grads, strong, ring, &near, 1.5) else {
            continue;
        };
        if !contrasted(&line, middle, &ring_px, w, rgb, ring) {
            continue;
        }
        out.push(line);
        if out.len() == MAX_LINES {
            break;
        }
    }
    Ok(out)
}

/// The line fitted (total least squares, weighted by the gradient) to the edge pixels
/// within `band` pixels of a Hough peak whose gradient lies along its normal: the peak's
/// 1° and its summed distance bins place it only roughly.
fn refine(line: Line, grads: &[(usize, usize, f32, f32)], strong: f32, band: f32) -> Line {
    let (mut sw, mut sx, mut sy) = (0f64, 0f64, 0f64);
    let mut pts = Vec::new();
    for &(x, y, gx, gy) in grads {
        let m = gx.hypot(gy);
        if m < 0.5 * strong || line.signed(x, y).abs() > band {
            continue;
        }
        if (gx * line.nx + gy * line.ny).abs() < 0.95 * m {
            continue;
        }
        let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
        pts.push((px, py, m as f64));
        sw += m as f64;
        sx += m as f64 * px;
        sy += m as f64 * py;
    }
    if pts.len() < 8 {
        return line;
    }
    let (mx, my) = (sx / sw, sy / sw);
    let (mut cxx, mut cxy, mut cyy) = (0f64, 0f64, 0f64);
    for &(px, py, m) in &pts {
        cxx += m * (px - mx) * (px - mx);
        cxy += m * (px - mx) * (py - my);
        cyy += m * (py - my) * (py - my);
    }
    // The normal: the covariance's eigenvector of the smaller eigenvalue.
    let tr = cxx + cyy;
    let det = cxx * cyy - cxy * cxy;
    let lmin = 0.5 * tr - (0.25 * tr * tr - det).max(0.0).sqrt();
    let (mut nx, mut ny) = if cxy.abs() > 1e-12 {
        (cxy, lmin - cxx)
    } else if cxx < cyy {
        (1.0, 0.0)
    } else {
        (0.0, 1.0)
    };
    let len = (nx * nx + ny * ny).sqrt();
    (nx, ny) = (nx / len, ny / len);
    if nx * (line.nx as f64) + ny * (line.ny as f64) < 0.0 {
        (nx, ny) = (-nx, -ny);
    }
    Line {
        nx: nx as f32,
        ny: ny as f32,
        rho: (nx * mx + ny * my) as f32,
    }
}

/// Whether the line meets the hole and has edge support (edge pixels within `tol` of it)
/// in the ring before and after it:
/// the hole's middle along the line (the distance along `(−ny, nx)` from the origin) if so.
#[allow(clippy::too_many_arguments)]
fn crosses(
    line: &Line,
    w: usize,
    h: usize,
    role: &[Role],
    grads: &[(usize, usize, f32, f32)],
    strong: f32,
    ring: f32,
    near: &[f32],
    tol: f32,
) -> Option<f32> {
    // Walk along the line: direction (−ny, nx), from the point nearest the origin.
    let (dx, dy) = (-line.ny, line.nx);
    let (px, py) = (line.nx * line.rho, line.ny * line.rho);
    let span = (w + h) as f32;
    let mut hole_t: Option<(f32, f32)> = None;
    let mut t = -span;
    while t <= span {
        let (x, y) = (px + dx * t, py + dy * t);
        if x >= 0.0 && y >= 0.0 && (x as usize) < w && (y as usize) < h {
            let i = y as usize * w + x as usize;
            if role[i] == Role::Hole {
                hole_t = Some(hole_t.map_or((t, t), |(a, b)| (a.min(t), b.max(t))));
            }
        }
        t += 0.5;
    }
    let (ta, tb) = hole_t?;
    // Edge pixels near the line whose gradient is along its normal, before and after.
    let (mut before, mut after) = (0usize, 0usize);
    for &(x, y, gx, gy) in grads {
        let m = gx.hypot(gy);
        if m < 0.5 * strong {
            continue;
        }
        let d = line.signed(x, y);
        if d.abs() > tol || near[y * w + x] > ring {
            continue;
        }
        if (gx * line.nx + gy * line.ny).abs() < 0.94 * m {
            continue;
        }
        let t = dx * (x as f32 + 0.5 - px) + dy * (y as f32 + 0.5 - py);
        if t < ta {
            before += 1;
        } else if t > tb {
            after += 1;
        }
    }
    let need = (0.6 * ring).max(4.0) as usize;
    (before >= need && after >= need).then_some(0.5 * (ta + tb))
}

/// Whether the two sides of the line differ in colour near the hole, before it and after it
/// alike: the same wall above and the same floor below on both sides of the object. (A
/// shadow's outline, which bends round the object's foot, has other colours beside it
/// where it leaves than where it meets the object.)
fn contrasted(
    line: &Line,
    middle: f32,
    ring_px: &[u32],
    w: usize,
    rgb: &[[f32; 3]],
    ring: f32,
) -> bool {
    let (dx, dy) = (-line.ny, line.nx);
    let along = |x: usize, y: usize| dx * (x as f32 + 0.5) + dy * (y as f32 + 0.5);
    // Colour sums: [before, after] × [positive side, negative side].
    let mut sum = [[[0f64; 3]; 2]; 2];
    let mut cnt = [[0usize; 2]; 2];
    for &i in ring_px {
        let i = i as usize;
        let (x, y) = (i % w, i / w);
        let d = line.signed(x, y);
        let side = if (4.0..=4.0 + ring * 0.5).contains(&d) {
            0
        } else if (-(4.0 + ring * 0.5)..=-4.0).contains(&d) {
            1
        } else {
            continue;
        };
        let part = (along(x, y) > middle) as usize;
        for c in 0..3 {
            sum[part][side][c] += rgb[i][c] as f64;
        }
        cnt[part][side] += 1;
    }
    if cnt.iter().flatten().any(|&k| k < 8) {
        return false;
    }
    let mean = |p: usize, s: usize| sum[p][s].map(|v| v / cnt[p][s] as f64);
    let dist = |a: [f64; 3], b: [f64; 3]| (0..3).map(|c| (a[c] - b[c]).powi(2)).sum::<f64>().sqrt();
    let level = |a: [f64; 3], b: [f64; 3]| (0..3).map(|c| a[c] + b[c]).sum::<f64>() / 6.0;
    let (b0, b1, a0, a1) = (mean(0, 0), mean(0, 1), mean(1, 0), mean(1, 1));
    let (cb, ca) = (dist(b0, b1), dist(a0, a1));
    let min = MIN_CONTRAST as f64;
    cb > min * level(b0, b1).max(1e-6)
        && ca > min * level(a0, a1).max(1e-6)
        && dist(b0, a0) < 0.5 * cb.min(ca)
        && dist(b1, a1) < 0.5 * cb.min(ca)
}

/// Each pixel's distance to the nearest hole pixel (chamfer, 1 and √2), capped past `cap`:
/// computed only over the hole's box (`[x0, y0, x1, y1]`) grown by `cap`, everything
/// farther being past it.
fn distance_to_hole(
    w: usize,
    h: usize,
    role: &[Role],
    cap: f32,
    hole_box: [usize; 4],
) -> Result<Vec<f32>> {
    let big = cap + 10.0;
    let m = cap.ceil() as usize + 2;
    let (bx0, by0) = (hole_box[0].saturating_sub(m), hole_box[1].saturating_sub(m));
    let (bx1, by1) = ((hole_box[2] + m).min(w - 1), (hole_box[3] + m).min(h - 1));
    let mut d = try_vec(STAGE, role.len(), big)?;
    for (v, r) in d.iter_mut().zip(role) {
        if *r == Role::Hole {
            *v = 0.0;
        }
    }
    let s2 = std::f32::consts::SQRT_2;
    for y in by0..=by1 {
        for x in bx0..=bx1 {
            let i = y * w + x;
            let mut v = d[i];
            if x > 0 {
                v = v.min(d[i - 1] + 1.0);
            }
            if y > 0 {
                v = v.min(d[i - w] + 1.0);
                if x > 0 {
                    v = v.min(d[i - w - 1] + s2);
                }
                if x + 1 < w {
                    v = v.min(d[i - w + 1] + s2);
                }
            }
            d[i] = v;
        }
    }
    for y in (by0..=by1).rev() {
        for x in (bx0..=bx1).rev() {
            let i = y * w + x;
            let mut v = d[i];
            if x + 1 < w {
                v = v.min(d[i + 1] + 1.0);
            }
            if y + 1 < h {
                v = v.min(d[i + w] + 1.0);
                if x + 1 < w {
                    v = v.min(d[i + w + 1] + s2);
                }
                if x > 0 {
                    v = v.min(d[i + w - 1] + s2);
                }
            }
            d[i] = v;
        }
    }
    Ok(d)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A wall over a floor, the edge at row `edge`, tilted by `slope`, a tall hole over it.
    fn scene(slope: f32) -> (usize, usize, Vec<[f32; 3]>, Vec<Role>) {
        scaled(slope, 1)
    }

    /// [`scene`] `s` times larger.
    fn scaled(slope: f32, s: usize) -> (usize, usize, Vec<[f32; 3]>, Vec<Role>) {
        let (w, h) = (120 * s, 100 * s);
        let mut rgb = vec![[0f32; 3]; w * h];
        let mut role = vec![Role::Known; w * h];
        for y in 0..h {
            for x in 0..w {
                let e = (40.0 + slope * (x as f32 / s as f32 - 60.0)) * s as f32;
                rgb[y * w + x] = if (y as f32) < e {
                    [0.8, 0.8, 0.8]
                } else {
                    [0.6, 0.4, 0.2]
                };
                if (45 * s..75 * s).contains(&x) && (10 * s..90 * s).contains(&y) {
                    role[y * w + x] = Role::Hole;
                }
            }
        }
        (w, h, rgb, role)
    }

    #[test]
    fn a_hole_larger_than_the_search_extent_is_searched_reduced_and_refitted_exactly() {
        // A hole 1280 px tall: searched on a copy reduced by 3, placed to a pixel at full
        // resolution all the same.
        let s = 16;
        for slope in [0.0f32, 0.2] {
            let (w, h, rgb, role) = scaled(slope, s);
            let lines = through_hole(w, h, &rgb, &role).unwrap();
            assert!(!lines.is_empty(), "slope {slope}");
            let l = lines[0];
            for x in [20 * s, 100 * s] {
                let y = ((40.0 + slope * (x as f32 / s as f32 - 60.0)) * s as f32).ceil();
                let d = l.nx * (x as f32 + 0.5) + l.ny * y - l.rho;
                assert!(d.abs() < 1.5, "slope {slope}: {l:?} at x {x}: {d}");
            }
        }
    }
    #[test]
    fn the_refit_moves_a_line_placed_a_few_pixels_off_onto_the_edge() {
        // As the reduced copy might place it: 4 px low and 0.5° off.
        let (w, h, rgb, role) = scaled(0.0, 4);
        let t = 0.5f32.to_radians();
        let off = Line {
            nx: -t.sin(),
            ny: t.cos(),
            rho: 160.0 + 4.0,
        };
        let grown = [0, 0, w - 1, h - 1];
        let l = refit(off, w, &rgb, &role, grown, 4).unwrap();
        // The edge lies between rows 159 and 160, at y = 160.
        let at = |l: &Line, x: f32| l.nx * x + l.ny * 160.0 - l.rho;
        for x in [40.0, 440.0] {
            assert!(at(&l, x).abs() < 0.3, "{l:?} at x {x}: {}", at(&l, x));
        }
        assert!(at(&off, 440.0).abs() > 3.0);
    }

    #[test]
    fn a_wall_edge_through_the_hole_is_found_and_a_plain_photo_has_none() {
        for slope in [0.0f32, 0.2] {
            let (w, h, rgb, role) = scene(slope);
            let lines = through_hole(w, h, &rgb, &role).unwrap();
            assert!(!lines.is_empty(), "slope {slope}");
            let l = lines[0];
            // On the edge either side of the hole (the rows' staircase leaves it ±0.5 px).
            for x in [20usize, 100] {
                let y = (40.0 + slope * (x as f32 - 60.0)).ceil();
                let d = l.nx * (x as f32 + 0.5) + l.ny * y - l.rho;
                assert!(d.abs() < 1.5, "slope {slope}: {l:?} at x {x}: {d}");
            }
        }
        let (w, h, _, role) = scene(0.0);
        let flat = vec![[0.5f32; 3]; w * h];
        assert!(through_hole(w, h, &flat, &role).unwrap().is_empty());
    }

    #[test]
    fn an_edge_that_stops_at_the_hole_is_not_continued() {
        // The edge only on the left of the hole.
        let (w, h, mut rgb, role) = scene(0.0);
        for y in 0..h {
            for x in 60..w {
                rgb[y * w + x] = [0.8, 0.8, 0.8];
            }
        }
        assert!(through_hole(w, h, &rgb, &role).unwrap().is_empty());
    }
}
