//! What stays of the opaque object: its highlights and reflections (separated from its
//! diffuse shading), and the Fresnel reflectance that makes the rim reflect more at grazing
//! angles.
//!
//! A highlight is a small region much brighter than the surface around it. Diffuse shading
//! may vary quickly too: a cube's faces meet in a step, a cylinder's lit side ends at a
//! sharp terminator. So the shading under a highlight is the luminance's morphological
//! opening inside the mask by segments [`HIGHLIGHT_SIDE`] of the object long (an erosion,
//! then a dilation, along rows, columns and both diagonals, the greatest of the four:
//! [`opening`]), which keeps steps, broad lit regions and long lit strips and takes away
//! only what is shorter than the segment every way; the highlight is what rises more than
//! [`HIGHLIGHT_RATIO`] above it (a white top-hat). A smoothed shading instead takes the
//! bright side of every step for a highlight.

use super::Background;
use crate::error::try_vec;
use crate::raster::luminance;
use crate::Result;
use rayon::prelude::*;
use std::collections::VecDeque;

const STAGE: &str = "glass";

/// A pixel brighter than this times the shading under it holds a highlight: the rest of a
/// matte object's grain and texture stays under it (path-traced noise on the reference
/// scenes' diffuse objects reaches about 1.3 at most).
pub const HIGHLIGHT_RATIO: f32 = 1.5;

/// The length of the opening's segments, as a fraction of the object's size: highlights up
/// to this wide are found (a glossy vase's or ball's, a few per cent of it), broader bright
/// regions are shading.
pub const HIGHLIGHT_SIDE: f64 = 0.08;

/// Unpolarised Fresnel reflectance of a dielectric of index `ior` for a ray arriving with
/// `cos_i` to the normal: 0 for an index of 1, ((n − 1)/(n + 1))² head on, 1 at grazing.
pub fn fresnel(cos_i: f64, ior: f64) -> f64 {
    let ci = cos_i.clamp(0.0, 1.0);
    if ior == 1.0 {
        return 0.0;
    }
    let si2 = 1.0 - ci * ci;
    let st2 = si2 / (ior * ior);
    if st2 >= 1.0 {
        return 1.0;
    }
    let ct = (1.0 - st2).sqrt();
    let rs = (ci - ior * ct) / (ci + ior * ct);
    let rp = (ior * ci - ct) / (ior * ci + ct);
    0.5 * (rs * rs + rp * rp)
}

/// The highlight's luminance at each pixel of the frame (`fw × fh` inside `bg`'s region):
/// the photo's luminance above [`HIGHLIGHT_RATIO`] times its opening ([`opening`]) inside
/// the mask, weighted by coverage.
pub fn highlights(bg: &Background, fw: usize, fh: usize, object_size: f64) -> Result<Vec<f32>> {
    let (w, h, m) = (bg.width, bg.height, bg.margin);
    let r = ((0.5 * HIGHLIGHT_SIDE * object_size).round() as usize).max(1);
    // Only the frame and the opening's reach round it (clipped to the region): a frame
    // pixel sees no farther than two segments' half-lengths.
    let reach = 2 * r + 1;
    let (x0, y0) = (m.saturating_sub(reach), m.saturating_sub(reach));
    let (x1, y1) = ((m + fw + reach).min(w), (m + fh + reach).min(h));
    let (cw, ch) = (x1 - x0, y1 - y0);
    let mut lum = try_vec(STAGE, cw * ch, f32::NAN)?;
    for (y, row) in lum.chunks_mut(cw).enumerate() {
        let i0 = (y + y0) * w + x0;
        for ((out, &c), &px) in row
            .iter_mut()
            .zip(&bg.coverage[i0..i0 + cw])
            .zip(&bg.photo[i0..i0 + cw])
        {
            if c > 0.0 {
                *out = luminance(px).max(0.0);
            }
        }
    }
    let shading = opening(&lum, cw, ch, r)?;
    let mut out = try_vec(STAGE, fw * fh, 0f32)?;
    for y in 0..fh {
        for x in 0..fw {
            let i = (y + m) * w + x + m;
            let c = bg.coverage[i];
            let li = (y + m - y0) * cw + x + m - x0;
            let s = shading[li];
            if c <= 0.0 || !s.is_finite() {
                continue;
            }
            out[y * fw + x] = c * (lum[li] - HIGHLIGHT_RATIO * s).max(0.0);
        }
    }
    Ok(out)
}

/// The four directions the openings run along (x, y steps): rows, columns, both diagonals.
pub const DIRECTIONS: [(i64, i64); 4] = [(1, 0), (0, 1), (1, 1), (1, -1)];

/// The shading under a highlight: at each pixel of `v` (`w × h`) the greatest of its
/// openings by a segment of half-length `r` along each of [`DIRECTIONS`] (the least value
/// on the segment, then the greatest of those). A compact bright spot shorter than the
/// segment every way is taken away by all four; a bright strip longer than it one way (a
/// lit rim, a ring's inner wall) survives the opening along it, and a step between faces
/// survives all. NaN marks pixels off the object, which no pass takes into account; a pixel
/// whose every segment holds only NaNs is NaN. The result never exceeds `v`.
pub fn opening(v: &[f32], w: usize, h: usize, r: usize) -> Result<Vec<f32>> {
    let mut best = try_vec(STAGE, w * h, f32::NAN)?;
    for dir in DIRECTIONS {
        let eroded = along(v, w, h, r, false, dir)?;
        let opened = along(&eroded, w, h, r, true, dir)?;
        for (b, o) in best.iter_mut().zip(&opened) {
            if b.is_nan() || *o > *b {
                *b = *o;
            }
        }
    }
    Ok(best)
}

/// The running least (or, with `max`, greatest) value of `v` over the segment of
/// half-length `r` along `dir` about each pixel, NaNs ignored: each line of the grid in
/// that direction is one monotonic-queue pass, so the cost does not grow with `r`. Lines
/// run in parallel, each into its own buffer, then are copied back.
fn along(v: &[f32], w: usize, h: usize, r: usize, max: bool, dir: (i64, i64)) -> Result<Vec<f32>> {
    let (dx, dy) = dir;
    let inside = move |x: i64, y: i64| x >= 0 && y >= 0 && x < w as i64 && y < h as i64;
    // Each line's first pixel: those with no predecessor along `dir` on the grid.
    let mut starts = Vec::new();
    for y in 0..h as i64 {
        for x in 0..w as i64 {
            if !inside(x - dx, y - dy) {
                starts.push((x, y));
            }
        }
    }
    let line = move |(x0, y0): (i64, i64)| {
        (0..)
            .map(move |k| (x0 + k * dx, y0 + k * dy))
            .take_while(move |&(x, y)| inside(x, y))
            .map(move |(x, y)| y as usize * w + x as usize)
    };
    let lines: Vec<Result<Vec<f32>>> = starts
        .par_iter()
        .map(|&s| {
            let n = line(s).count();
            let mut vals = try_vec(STAGE, n, 0f32)?;
            for (o, i) in vals.iter_mut().zip(line(s)) {
                *o = v[i];
            }
            let mut out = try_vec(STAGE, n, f32::NAN)?;
            running(|k| vals[k], n, r, max, |k, e| out[k] = e);
            Ok(out)
        })
        .collect();
    let mut res = try_vec(STAGE, w * h, f32::NAN)?;
    for (&s, l) in starts.iter().zip(lines) {
        for (i, e) in line(s).zip(l?) {
            res[i] = e;
        }
    }
    Ok(res)
}

/// The running extremum over a window of `2r + 1` of the `n` values `at(i)`, NaNs skipped,
/// each result given to `put(i, value)` (NaN where the window holds none).
fn running(
    at: impl Fn(usize) -> f32,
    n: usize,
    r: usize,
    max: bool,
    mut put: impl FnMut(usize, f32),
) {
    // Indices whose values are monotonic (rising for the least, falling for the greatest):
    // the front is the window's extremum.
    let better = |a: f32, b: f32| if max { a >= b } else { a <= b };
    let mut q: VecDeque<usize> = VecDeque::new();
    let mut next = 0usize;
    for i in 0..n {
        let hi = (i + r).min(n - 1);
        while next <= hi {
            let x = at(next);
            if !x.is_nan() {
                while q.back().is_some_and(|&b| better(x, at(b))) {
                    q.pop_back();
                }
                q.push_back(next);
            }
            next += 1;
        }
        while q.front().is_some_and(|&f| f + r < i) {
            q.pop_front();
        }
        put(i, q.front().map_or(f32::NAN, |&f| at(f)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `n × n` object covering the disc of radius 0.4 n, luminance `shade(dx, dy)` at the
    /// offset from the centre in units of the radius, on a floor of 0.3; `n` the object's
    /// size in the margin-free region.
    fn object(n: usize, shade: impl Fn(f64, f64) -> f32) -> Background {
        let (photo, coverage) = super::super::opening::tests::object(n, shade);
        Background {
            width: n,
            height: n,
            margin: 0,
            filled: photo.clone(),
            fringe: vec![],
            photo,
            coverage,
            role: vec![],
            surround: [0.3; 3],
        }
    }

    #[test]
    fn a_small_bright_spot_is_a_highlight_and_a_step_between_faces_is_not() {
        let n = 100;
        // A matte ball lit from the left (80 px across), a glossy spot 5 % of it across
        // (radius 0.05 of the ball's) up right.
        let ball = object(n, |dx, dy| {
            let spot = (dx - 0.4).powi(2) + (dy + 0.4).powi(2) < 0.05 * 0.05;
            if spot {
                2.0
            } else {
                (0.2 + 0.5 * (1.0 - dx) / 2.0) as f32
            }
        });
        let hl = highlights(&ball, n, n, 0.8 * n as f64).unwrap();
        let (sx, sy) = (50 + 16, 50 - 16);
        assert!(hl[sy * n + sx] > 1.0, "{}", hl[sy * n + sx]);
        let found = hl.iter().filter(|v| **v > 0.0).count();
        assert!((1..=20).contains(&found), "{found} pixels");
        // Two faces, 0.2 and 0.9, meeting in a step down the middle: shading, no highlight.
        let faces = object(n, |dx, _| if dx < 0.0 { 0.2 } else { 0.9 });
        let hl = highlights(&faces, n, n, 0.8 * n as f64).unwrap();
        assert!(
            hl.iter().all(|v| *v == 0.0),
            "{:?}",
            hl.iter().cloned().fold(0.0, f32::max)
        );
        // A lit strip as narrow as the spot but half the ball long (a ring's inner wall, a
        // rim): shading too.
        let strip = object(n, |dx, dy| {
            if dy.abs() < 0.05 && dx.abs() < 0.5 {
                2.0
            } else {
                0.4
            }
        });
        let hl = highlights(&strip, n, n, 0.8 * n as f64).unwrap();
        assert!(
            hl.iter().all(|v| *v == 0.0),
            "{:?}",
            hl.iter().cloned().fold(0.0, f32::max)
        );
    }

    #[test]
    fn the_opening_is_the_direct_segment_min_then_max_and_ignores_what_is_off_the_object() {
        let (w, h, r) = (23, 17, 3);
        let v: Vec<f32> = (0..w * h)
            .map(|i| {
                if i % 11 == 0 {
                    f32::NAN
                } else {
                    ((i * 7919) % 101) as f32 / 101.0
                }
            })
            .collect();
        let direct = |src: &[f32], max: bool, (dx, dy): (i64, i64)| -> Vec<f32> {
            (0..w * h)
                .map(|i| {
                    let (x, y) = ((i % w) as i64, (i / w) as i64);
                    let mut e = f32::NAN;
                    for k in -(r as i64)..=r as i64 {
                        let (xx, yy) = (x + k * dx, y + k * dy);
                        if xx < 0 || yy < 0 || xx >= w as i64 || yy >= h as i64 {
                            continue;
                        }
                        let s = src[yy as usize * w + xx as usize];
                        if !s.is_nan() && (e.is_nan() || (max && s > e) || (!max && s < e)) {
                            e = s;
                        }
                    }
                    e
                })
                .collect()
        };
        let mut want = vec![f32::NAN; w * h];
        for dir in DIRECTIONS {
            let o = direct(&direct(&v, false, dir), true, dir);
            for (a, b) in want.iter_mut().zip(o) {
                if a.is_nan() || b > *a {
                    *a = b;
                }
            }
        }
        let got = opening(&v, w, h, r).unwrap();
        for i in 0..w * h {
            assert!(
                got[i] == want[i] || (got[i].is_nan() && want[i].is_nan()),
                "{i}: {} against {}",
                got[i],
                want[i]
            );
            if !v[i].is_nan() {
                assert!(got[i] <= v[i]);
            }
        }
    }

    #[test]
    fn fresnel_rises_to_grazing_and_vanishes_at_index_one() {
        assert!((fresnel(1.0, 1.5) - 0.04).abs() < 1e-9);
        assert!(fresnel(0.5, 1.5) > fresnel(0.9, 1.5));
        assert!(fresnel(0.05, 1.5) > 0.5);
        assert_eq!(fresnel(0.3, 1.0), 0.0);
    }
}
