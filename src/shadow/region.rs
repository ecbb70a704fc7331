//! The shadow's second and third cues: it touches the object's base, and it is one
//! connected region grown from there (hysteresis: strict seeds, looser growth).

use super::cues::{FloorCues, Grid, Object};
use super::{try_buffer, NoShadow, ShadowParams};
use crate::Result;
use std::collections::VecDeque;

/// The grown region, in the grid's cells.
pub struct Region {
    pub cells: Vec<bool>,
    pub area: usize,
    /// Mean ratio to the floor over the region (its contrast is 1 − this).
    pub mean_ratio: f64,
}

/// Grows the shadow from seeds next to the object's base; the reason when there is none.
pub fn grow(
    grid: &Grid,
    object: &Object,
    floor: &FloorCues,
    params: &ShadowParams,
) -> Result<std::result::Result<Region, NoShadow>> {
    let (w, h) = (grid.width, grid.height);
    let tol = params.chroma_tolerance as f32;
    let is_floor_like = |i: usize| !object.near[i] && floor.chroma_dist[i] <= tol;
    let can_grow = |i: usize| is_floor_like(i) && floor.ratio[i] < params.grow_ratio as f32;

    // Contact: within `contact` of the object's size of its cells (a square dilation,
    // separable), beside the lower 60 % of the object: a shadow on the floor meets the
    // object where it stands or, running behind it, emerges beside it; what touches the
    // object's top in the image is mostly what lies behind it (a wall, the far floor), so
    // the upper part is searched only when the lower finds nothing (a shadow running
    // straight away from the camera emerges above the object).
    let reach = (params.contact * object.size()).ceil().max(2.0) as usize;
    let contact = dilate(&object.inside, w, h, reach + 1)?;
    let [_, oy0, _, oy1] = object.bbox;
    let top = oy0 + 2 * (oy1 - oy0 + 1) / 5;
    let mut darkest = f32::INFINITY;
    let mut label: Vec<u32> = try_buffer(w * h, 0)?;
    // Per component: cells, darkness-weighted area, sum of the cells' columns.
    let mut sizes: Vec<(usize, f64, f64)> = Vec::new();
    let mut queue = VecDeque::new();
    for (y0, y1) in [(top, h), (0, top)] {
        if !sizes.is_empty() {
            break;
        }
        for y in y0..y1 {
            for x in 0..w {
                let i = y * w + x;
                if !contact[i] || object.near[i] || label[i] != 0 {
                    continue;
                }
                if is_floor_like(i) {
                    darkest = darkest.min(floor.ratio[i]);
                }
                if !(is_floor_like(i) && floor.ratio[i] < params.seed_ratio as f32) {
                    continue;
                }
                // A new component: 4-connected flood through growable cells.
                let id = sizes.len() as u32 + 1;
                label[i] = id;
                queue.push_back(i);
                let (mut n, mut dark, mut sx) = (0usize, 0.0f64, 0.0f64);
                while let Some(c) = queue.pop_front() {
                    n += 1;
                    dark += (1.0 - floor.ratio[c].clamp(0.0, 1.0)) as f64;
                    sx += (c % w) as f64 + 0.5;
                    for j in crate::raster::neighbours4(c, w, h) {
                        if label[j] == 0 && can_grow(j) {
                            label[j] = id;
                            queue.push_back(j);
                        }
                    }
                }
                sizes.push((n, dark, sx));
            }
        }
    }
    if sizes.is_empty() {
        return Ok(Err(NoShadow::NoDarkRegion {
            darkest_ratio: if darkest.is_finite() {
                darkest as f64
            } else {
                1.0
            },
        }));
    }
    // The main component by darkness-weighted area; others of comparable weight on the
    // object's other side (a shadow the object splits in two where it runs behind it
    // flanks it) are kept with it. One on the main's own side is something else that
    // touches the object: on a bottle lit from behind, the dim far floor beside its
    // shoulder, half the shadow's size, which turned the direction found from 204° to 152°.
    let main = (0..sizes.len())
        .max_by(|&a, &b| sizes[a].1.total_cmp(&sizes[b].1))
        .unwrap_or(0);
    let best = sizes[main].1;
    let side = |k: usize| (sizes[k].2 / sizes[k].0 as f64 - object.centroid[0]).signum();
    let keep: Vec<bool> = (0..sizes.len())
        .map(|k| k == main || (sizes[k].1 >= 0.25 * best && side(k) != side(main)))
        .collect();
    let mut cells = try_buffer(w * h, false)?;
    let (mut area, mut rsum) = (0usize, 0.0f64);
    for (i, &l) in label.iter().enumerate() {
        if l != 0 && keep[l as usize - 1] {
            cells[i] = true;
            area += 1;
            rsum += floor.ratio[i] as f64;
        }
    }
    let frac = area as f64 / object.area as f64;
    if frac < params.min_area {
        return Ok(Err(NoShadow::TooSmall {
            area_fraction: frac,
        }));
    }
    Ok(Ok(Region {
        cells,
        area,
        mean_ratio: rsum / area as f64,
    }))
}

/// Square dilation of `m` by `r` cells (separable max filter).
fn dilate(m: &[bool], w: usize, h: usize, r: usize) -> Result<Vec<bool>> {
    let mut rows = try_buffer(w * h, false)?;
    for y in 0..h {
        let src = &m[y * w..(y + 1) * w];
        // Distance to the last set cell on the left, and the same from the right.
        let mut last: Option<usize> = None;
        for x in 0..w {
            if src[x] {
                last = Some(x);
            }
            rows[y * w + x] = last.is_some_and(|l| x - l <= r);
        }
        let mut next: Option<usize> = None;
        for x in (0..w).rev() {
            if src[x] {
                next = Some(x);
            }
            rows[y * w + x] |= next.is_some_and(|n| n - x <= r);
        }
    }
    let mut out = try_buffer(w * h, false)?;
    for x in 0..w {
        let mut last: Option<usize> = None;
        for y in 0..h {
            if rows[y * w + x] {
                last = Some(y);
            }
            out[y * w + x] = last.is_some_and(|l| y - l <= r);
        }
        let mut next: Option<usize> = None;
        for y in (0..h).rev() {
            if rows[y * w + x] {
                next = Some(y);
            }
            out[y * w + x] |= next.is_some_and(|n| n - y <= r);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::dilate;

    #[test]
    fn dilation_is_a_square_of_the_given_radius() {
        let (w, h) = (9, 7);
        let mut m = vec![false; w * h];
        m[3 * w + 4] = true;
        let d = dilate(&m, w, h, 2).unwrap();
        for y in 0..h {
            for x in 0..w {
                let want = x.abs_diff(4) <= 2 && y.abs_diff(3) <= 2;
                assert_eq!(d[y * w + x], want, "({x}, {y})");
            }
        }
    }
}
