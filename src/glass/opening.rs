//! Openings: a hole through the object (a torus's, a ring's), seen in the opaque photo.
//!
//! A silhouette does not tell a tall body from a low one ([`crate::lens::proxy::Body`]).
//! Turned glass mostly stands (a bottle, a tumbler, a vase): one slice per row of the mask
//! is right for it. A ring lies flat: taken one slice per row it becomes a puck as tall as
//! its image, a thick lens that inverts the whole floor behind it. The photo tells them
//! apart by its shading. A hole shows as a dark basin enclosed by brighter surface: its
//! inner wall faces away from the light and lies in the shade of the rim around it. The
//! shaded side of a convex body instead reaches the outline. So the openings are the basins
//! of the smoothed luminance that the outline cannot drain: the luminance "filled" from the
//! outline inwards (a priority flood, as a terrain's depressions are filled: Barnes,
//! Lehman & Mulla 2014), less the luminance. An object with an opening of more than
//! [`MIN_SHARE`] of its mask is taken for a ring lying on the floor ([`is_ring`]).

use super::Background;
use crate::error::try_vec;
use crate::raster::{luminance, neighbours4, Plane};
use crate::Result;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

const STAGE: &str = "glass";

/// The luminance is smoothed by a Gaussian of this fraction of the object's size first, so
/// the grain of the photo (and a rendering's noise) leaves no basins.
pub const SMOOTHING: f64 = 0.03;

/// A basin this deep, as a fraction of the object's bright luminance (its 95th percentile),
/// is an opening in full; shallower ones in proportion. On the tune half of the reference
/// scenes the torus's basin is 0.24 deep and every other shape's at most 0.0015: a weight of
/// ½ at 0.025 sits halfway between them on a log scale.
pub const DEPTH: f64 = 0.05;

/// An opening must cover this share of the mask (at weight ≥ ½) to make the object a ring:
/// smaller basins are a dent's shading, not a hole. On the reference scenes the two tori's
/// openings cover 8 % and 10 % of their masks, every other shape's none. A hole lit from
/// the front, its inner wall as bright as the rim, shows no basin: that ring stands.
pub const MIN_SHARE: f64 = 0.02;

/// The larger side of the copy the openings are looked for on: they are a coarse cue, and a
/// 12 MP photo's object would cost a flood over a million pixels.
pub const RING_SIDE: usize = 256;

/// Whether the object of `bg` (its photo and coverage) is a ring ([`is_ring`]).
pub fn is_ring_background(bg: &Background) -> Result<bool> {
    is_ring(&bg.photo, &bg.coverage, bg.width, bg.height)
}

/// Whether the object covering `coverage` in `photo` (`w × h`) has an opening
/// ([`openings`]) large enough to be a hole: it lies on the floor, a ring. Looked for on a
/// copy reduced to [`RING_SIDE`].
pub fn is_ring(photo: &[[f32; 3]], coverage: &[f32], w: usize, h: usize) -> Result<bool> {
    let k = w.max(h).div_ceil(RING_SIDE).max(1);
    if k > 1 {
        let (cw, ch) = (w.div_ceil(k), h.div_ceil(k));
        let mut p = try_vec(STAGE, cw * ch, [0f32; 3])?;
        let mut c = try_vec(STAGE, cw * ch, 0f32)?;
        for cy in 0..ch {
            for cx in 0..cw {
                let (mut s, mut m, mut n) = ([0f32; 3], 0f32, 0f32);
                for y in cy * k..((cy + 1) * k).min(h) {
                    for x in cx * k..((cx + 1) * k).min(w) {
                        for (a, b) in s.iter_mut().zip(photo[y * w + x]) {
                            *a += b;
                        }
                        m += coverage[y * w + x];
                        n += 1.0;
                    }
                }
                p[cy * cw + cx] = s.map(|v| v / n);
                c[cy * cw + cx] = m / n;
            }
        }
        return is_ring(&p, &c, cw, ch);
    }
    let covered = coverage.iter().filter(|c| **c >= 0.5).count();
    if covered == 0 {
        return Ok(false);
    }
    let open = openings(photo, coverage, w, h)?;
    let opened = open.iter().filter(|o| **o >= 0.5).count();
    Ok(opened as f64 >= MIN_SHARE * covered as f64)
}

/// The weight in [0, 1] of an opening at each pixel of a `w × h` photo whose object covers
/// `coverage` (at ≥ ½; 0 outside it).
pub fn openings(photo: &[[f32; 3]], coverage: &[f32], w: usize, h: usize) -> Result<Vec<f32>> {
    let inside = |i: usize| coverage[i] >= 0.5;
    let (mut x0, mut x1, mut y0, mut y1) = (w, 0, h, 0);
    for y in 0..h {
        for x in 0..w {
            if inside(y * w + x) {
                (x0, x1, y0, y1) = (x0.min(x), x1.max(x + 1), y0.min(y), y1.max(y + 1));
            }
        }
    }
    let size = x1.saturating_sub(x0).max(y1.saturating_sub(y0)) as f64;
    // Smoothed inside the mask only (a normalised blur), so the floor's brightness does not
    // raise or lower the rim.
    let mut lum = try_vec(STAGE, w * h, [0f32; 2])?;
    for ((l, p), c) in lum.iter_mut().zip(photo).zip(coverage) {
        let m = (*c >= 0.5) as u8 as f32;
        *l = [luminance(*p) * m, m];
    }
    let blurred = super::tint::blur(&lum, w, h, SMOOTHING * size)?;
    let mut data = try_vec(STAGE, w * h, 0f32)?;
    for (d, b) in data.iter_mut().zip(&blurred) {
        *d = if b[1] > 1e-6 {
            (b[0] / b[1]).max(0.0)
        } else {
            0.0
        };
    }
    let lum = Plane {
        width: w,
        height: h,
        data,
    };
    let mut level = try_vec(STAGE, w * h, f32::INFINITY)?;
    let mut heap: BinaryHeap<Reverse<(u32, u32)>> = BinaryHeap::new();
    let mut bright = Vec::new();
    for i in (0..w * h).filter(|&i| inside(i)) {
        let l = lum.data[i];
        bright.push(l);
        // On the outline: a neighbour outside the mask, or off the grid.
        let edge = neighbours4(i, w, h).count() < 4 || neighbours4(i, w, h).any(|n| !inside(n));
        if edge {
            level[i] = l;
            heap.push(Reverse((l.to_bits(), i as u32)));
        }
    }
    // Non-negative floats order as their bits do. A pixel enters the heap once, when its
    // level is set, so every entry popped is current.
    while let Some(Reverse((bits, i))) = heap.pop() {
        let (i, cur) = (i as usize, f32::from_bits(bits));
        for n in neighbours4(i, w, h) {
            if inside(n) && level[n].is_infinite() {
                level[n] = lum.data[n].max(cur);
                heap.push(Reverse((level[n].to_bits(), n as u32)));
            }
        }
    }
    let reference = if bright.is_empty() {
        0.0
    } else {
        let k = ((bright.len() - 1) as f64 * 0.95) as usize;
        *bright.select_nth_unstable_by(k, f32::total_cmp).1
    };
    let scale = (DEPTH as f32 * reference).max(1e-12);
    let mut open = try_vec(STAGE, w * h, 0f32)?;
    for i in 0..w * h {
        if inside(i) && level[i].is_finite() {
            open[i] = ((level[i] - lum.data[i]) / scale).clamp(0.0, 1.0);
        }
    }
    Ok(open)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A `n × n` photo of an object covering the disc of radius 0.4 n, its luminance
    /// `shade(dx, dy)` at the offset from the centre in units of the radius, on a floor of
    /// 0.3; and its coverage.
    pub(crate) fn object(n: usize, shade: impl Fn(f64, f64) -> f32) -> (Vec<[f32; 3]>, Vec<f32>) {
        let (mut photo, mut cov) = (Vec::new(), Vec::new());
        for y in 0..n {
            for x in 0..n {
                let r = 0.4 * n as f64;
                let (dx, dy) = (
                    (x as f64 + 0.5 - n as f64 / 2.0) / r,
                    (y as f64 + 0.5 - n as f64 / 2.0) / r,
                );
                let inside = dx * dx + dy * dy < 1.0;
                let l = if inside { shade(dx, dy) } else { 0.3 };
                photo.push([l; 3]);
                cov.push(inside as u8 as f32);
            }
        }
        (photo, cov)
    }

    #[test]
    fn a_dark_basin_enclosed_by_bright_surface_is_an_opening() {
        // A ring: bright, with a dark hole of a third of its radius in the middle.
        let (photo, cov) = object(
            120,
            |dx, dy| if dx * dx + dy * dy < 0.11 { 0.3 } else { 0.9 },
        );
        let open = openings(&photo, &cov, 120, 120).unwrap();
        let at = |x: usize, y: usize| open[y * 120 + x];
        assert!(at(60, 60) > 0.99, "{}", at(60, 60));
        assert_eq!(at(60, 20), 0.0);
        assert_eq!(at(5, 5), 0.0);
    }

    #[test]
    fn a_shaded_side_that_reaches_the_outline_is_not_an_opening() {
        // A ball lit from the left: dark on the right, down to the outline.
        let (photo, cov) = object(120, |dx, _| (0.9 - 0.8 * (dx + 1.0) / 2.0) as f32);
        let open = openings(&photo, &cov, 120, 120).unwrap();
        assert!(
            open.iter().all(|o| *o < 0.05),
            "{:?}",
            open.iter().cloned().fold(0.0, f32::max)
        );
        // A constant object has none either.
        let (photo, cov) = object(120, |_, _| 0.7);
        assert!(openings(&photo, &cov, 120, 120)
            .unwrap()
            .iter()
            .all(|o| *o < 1e-3));
    }

    #[test]
    fn a_large_ring_is_told_from_a_ball_on_its_reduced_copy() {
        let ring = |dx: f64, dy: f64| if dx * dx + dy * dy < 0.11 { 0.3 } else { 0.9 };
        let ball = |dx: f64, _: f64| (0.9 - 0.8 * (dx + 1.0) / 2.0) as f32;
        for n in [120, 700] {
            let (photo, cov) = object(n, ring);
            assert!(is_ring(&photo, &cov, n, n).unwrap(), "{n}");
            let (photo, cov) = object(n, ball);
            assert!(!is_ring(&photo, &cov, n, n).unwrap(), "{n}");
        }
        // A shallow basin is a dent's shading, and so is a small one.
        let (photo, cov) = object(
            120,
            |dx, dy| if dx * dx + dy * dy < 0.11 { 0.885 } else { 0.9 },
        );
        assert!(!is_ring(&photo, &cov, 120, 120).unwrap());
        let (photo, cov) = object(
            120,
            |dx, dy| if dx * dx + dy * dy < 0.001 { 0.3 } else { 0.9 },
        );
        assert!(!is_ring(&photo, &cov, 120, 120).unwrap());
    }

    #[test]
    fn an_empty_mask_has_no_openings() {
        let open = openings(&[[0.5; 3]; 64], &[0.0; 64], 8, 8).unwrap();
        assert!(open.iter().all(|o| *o == 0.0));
    }
}
