//! The visible shadow inside the quad and the light the object withholds from it.
//!
//! Where [`crate::shadow::find_shadow`] found the object's cast shadow (grown from the base
//! with the floor's chromaticity), that region is the shadow, over the whole raster, less
//! any part of it that does not reach the artist's quad ([`keep_reaching`]). Else
//! the artist's quad lies over the shadow at the object's base, so the shadow is what is
//! markedly darker inside the quad than the floor around it: cells under
//! [`SHADOW_RATIO`] of the lit floor's median luminance, the lit floor being a ring just
//! outside the quad. Floor textures rarely vary by more than 2:1 while a cast shadow keeps
//! only the ambient light (typically under a third), so the ratio separates the two. The
//! withheld light per pixel is the lit floor's luminance less the shadow's: the light a
//! clear object would let through, whatever the exposure.

use crate::projection::Quad;
use crate::raster::{luminance, Image, Plane};
use crate::Result;

/// A cell is in shadow below this fraction of the lit floor's luminance.
pub const SHADOW_RATIO: f64 = 0.45;
/// The coarse raster's longer side, cells.
pub const GRID_SIDE: usize = 112;
/// The ring of lit floor: the quad grown about its centroid by this factor, less the quad.
const RING_GROWTH: f64 = 1.35;
/// The share of the cast shadow found that, once its parts out of the quad's reach are
/// dropped ([`keep_reaching`]), says the shadow finder took in something else, so its
/// direction is not the shadow's and the light's fit searches all round. The references'
/// dropped parts are crumbs of at most 16 cells (1.3 % of the torus's region). The dim far
/// floor beside a bottle's shoulder that the shadow finder once kept with the bottle's
/// shadow (it keeps such a region no longer, [`crate::shadow::region`]) was 1102 of 3313
/// cells (33 %), and the light fitted to both came out 135° round.
const ASTRAY_SHARE: f64 = 0.1;

/// A coarse raster over the quad and the object.
#[derive(Clone, Debug)]
pub struct Grid {
    pub origin: [f64; 2],
    pub cell: f64,
    pub width: usize,
    pub height: usize,
}

impl Grid {
    /// The image point at the centre of cell (i, j).
    pub fn centre(&self, i: usize, j: usize) -> [f64; 2] {
        [
            self.origin[0] + (i as f64 + 0.5) * self.cell,
            self.origin[1] + (j as f64 + 0.5) * self.cell,
        ]
    }
}

/// What [`estimate`] found.
#[derive(Clone, Debug)]
pub struct ShadowEstimate {
    pub grid: Grid,
    /// Per cell: 1 in the visible shadow, 0 elsewhere.
    pub shadow: Vec<bool>,
    /// Per cell: covered by the object.
    pub object: Vec<bool>,
    /// Per cell: where the shadow was looked for (the quad; everywhere when the cast
    /// shadow was found), the region the light's fit compares over.
    pub in_quad: Vec<bool>,
    /// The cast shadow's direction in the image (degrees, the convention of θ), when found.
    pub direction_deg: Option<f64>,
    /// The lit floor's median luminance.
    pub lit: f64,
    /// Luminance withheld per shadowed pixel (lit − shadow median), > 0.
    pub withheld: f64,
    pub warning: Option<String>,
}

/// Whether p lies inside the convex quad q (either winding).
pub fn inside_quad(q: &Quad, p: [f64; 2]) -> bool {
    let mut sign = 0.0f64;
    for i in 0..4 {
        let a = q[i];
        let b = q[(i + 1) % 4];
        let c = (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
        if c != 0.0 {
            if sign != 0.0 && c.signum() != sign {
                return false;
            }
            sign = c.signum();
        }
    }
    true
}

/// Clears the parts of `cells` (4-connected on a `width`-wide raster) that have no cell in
/// `in_quad`, and returns how many cells it cleared. The artist's quad lies over the shadow
/// at the object's base, so a region the shadow finder grew that never reaches it is not
/// that shadow: a dark wall or far floor beside the object's top, seeded where it touches
/// the object. The shadow split by the object into two sides keeps both where both reach
/// the quad, as each does when the quad is drawn over the visible shadow.
pub fn keep_reaching(cells: &mut [bool], in_quad: &[bool], width: usize) -> usize {
    let n = cells.len();
    let height = n / width.max(1);
    let mut seen = vec![false; n];
    let mut part = Vec::new();
    let mut cleared = 0;
    for start in 0..n {
        if !cells[start] || seen[start] {
            continue;
        }
        // One part: flood it, noting whether any of it lies in the quad.
        part.clear();
        seen[start] = true;
        part.push(start);
        let mut reaches = false;
        let mut k = 0;
        while k < part.len() {
            let c = part[k];
            k += 1;
            reaches |= in_quad[c];
            for j in crate::raster::neighbours4(c, width, height) {
                if cells[j] && !seen[j] {
                    seen[j] = true;
                    part.push(j);
                }
            }
        }
        if !reaches {
            for &c in &part {
                cells[c] = false;
            }
            cleared += part.len();
        }
    }
    cleared
}

fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    let k = v.len() / 2;
    v.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
    Some(v[k])
}

/// The shadow on a raster over the quad, its ring and the object (`object_box`, the mask's
/// bounding box): `found` (the cast shadow) where given, else the dark part of the quad.
pub fn estimate(
    image: &Image,
    mask: &Plane,
    quad: &Quad,
    found: Option<&crate::shadow::ShadowEstimate>,
    object_box: Option<crate::raster::Rect>,
) -> Result<ShadowEstimate> {
    let c = quad
        .iter()
        .fold([0.0, 0.0], |s, p| [s[0] + p[0] / 4.0, s[1] + p[1] / 4.0]);
    let ring: Quad = quad.map(|p| {
        [
            c[0] + (p[0] - c[0]) * RING_GROWTH,
            c[1] + (p[1] - c[1]) * RING_GROWTH,
        ]
    });
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    let bbox = object_box;
    let mut extend = |p: [f64; 2]| {
        x0 = x0.min(p[0]);
        y0 = y0.min(p[1]);
        x1 = x1.max(p[0]);
        y1 = y1.max(p[1]);
    };
    ring.iter().for_each(|p| extend(*p));
    if let Some(b) = bbox {
        extend([b.x as f64, b.y as f64]);
        extend([
            (b.x + b.width as i64) as f64,
            (b.y + b.height as i64) as f64,
        ]);
    }
    let cell = ((x1 - x0).max(y1 - y0) / GRID_SIDE as f64).max(1.0);
    let width = (((x1 - x0) / cell).ceil() as usize).clamp(1, GRID_SIDE + 1);
    let height = (((y1 - y0) / cell).ceil() as usize).clamp(1, GRID_SIDE + 1);
    let grid = Grid {
        origin: [x0, y0],
        cell,
        width,
        height,
    };
    let n = width * height;
    let mut lum = vec![f64::NAN; n];
    let mut object = vec![false; n];
    let mut in_quad = vec![false; n];
    let mut in_ring = vec![false; n];
    for j in 0..height {
        for i in 0..width {
            let p = grid.centre(i, j);
            let (xi, yi) = (p[0].floor() as i64, p[1].floor() as i64);
            if xi < 0 || yi < 0 || xi >= image.width as i64 || yi >= image.height as i64 {
                continue;
            }
            let (xi, yi) = (xi as usize, yi as usize);
            let k = j * width + i;
            object[k] = mask.get(xi, yi) > 0.5;
            let px = image.get(xi, yi);
            let l = luminance([px[0], px[1], px[2]]) as f64;
            lum[k] = if l.is_finite() { l.max(0.0) } else { f64::NAN };
            in_quad[k] = inside_quad(quad, p);
            in_ring[k] = !in_quad[k] && inside_quad(&ring, p);
        }
    }
    let mut lit: Vec<f64> = (0..n)
        .filter(|&k| in_ring[k] && !object[k] && lum[k].is_finite())
        .map(|k| lum[k])
        .collect();
    let lit = median(&mut lit).unwrap_or(0.0);
    // Whether the cast shadow found reached out of the quad into something else.
    let mut astray = false;
    let shadow: Vec<bool> = match found {
        Some(f) => {
            let mut cells = vec![false; n];
            for j in 0..height {
                for i in 0..width {
                    let p = grid.centre(i, j);
                    let k = j * width + i;
                    if p[0] >= 0.0 && p[1] >= 0.0 {
                        cells[k] = !object[k] && f.mask.contains(p[0] as usize, p[1] as usize);
                    }
                }
            }
            let area = cells.iter().filter(|v| **v).count();
            let cleared = keep_reaching(&mut cells, &in_quad, width);
            astray = cleared as f64 > ASTRAY_SHARE * area as f64;
            // The cast shadow was looked for everywhere, so the fit compares everywhere.
            in_quad.iter_mut().for_each(|v| *v = true);
            cells
        }
        None => (0..n)
            .map(|k| in_quad[k] && !object[k] && lum[k] < SHADOW_RATIO * lit)
            .collect(),
    };
    let quad_cells = (0..n).filter(|&k| in_quad[k] && !object[k]).count();
    let mut dark: Vec<f64> = (0..n).filter(|&k| shadow[k]).map(|k| lum[k]).collect();
    let count = dark.len();
    let mut warning = None;
    let mut shadow = shadow;
    let withheld = if lit > 0.0 && count * 50 >= quad_cells.max(1) {
        (lit - median(&mut dark).unwrap_or(0.0)).max(0.05 * lit)
    } else {
        warning = Some(
            "no shadow darker than the floor around it was found inside the quad: the \
             light is placed from the quad alone, and half the floor's light is taken as \
             the object's share"
                .to_string(),
        );
        for k in 0..n {
            shadow[k] = in_quad[k] && !object[k];
        }
        let fallback = if lit > 0.0 {
            lit
        } else {
            // A black floor: the image's own scale.
            let mut all: Vec<f64> = lum.iter().copied().filter(|v| v.is_finite()).collect();
            median(&mut all).unwrap_or(0.0).max(1e-3)
        };
        0.5 * fallback
    };
    Ok(ShadowEstimate {
        grid,
        shadow,
        object,
        in_quad,
        direction_deg: found.map(|f| f.direction_deg).filter(|_| !astray),
        lit,
        withheld,
        warning,
    })
}

#[cfg(test)]
mod tests {
    use super::keep_reaching;

    /// A 12 × 8 raster from rows of '#' (cells) and '.', and the quad as rows of 'q'.
    fn raster(rows: &[&str]) -> Vec<bool> {
        rows.iter()
            .flat_map(|r| r.chars().map(|c| c == '#' || c == 'q'))
            .collect()
    }

    #[test]
    fn the_parts_of_the_shadow_found_that_never_reach_the_quad_are_dropped() {
        let mut cells = raster(&[
            "##..........",
            "##..........",
            "............",
            "......###...",
            "......####..",
            ".##...#####.",
            ".##......##.",
            "............",
        ]);
        let quad = raster(&[
            "............",
            "............",
            "............",
            "............",
            ".........qqq",
            ".........qqq",
            ".........qqq",
            "............",
        ]);
        let before = cells.clone();
        // The top-left block (4 cells) and the lower-left one (4) never reach the quad;
        // the part at the right, which does, is kept whole, its cells outside the quad too.
        assert_eq!(keep_reaching(&mut cells, &quad, 12), 8);
        for (k, (&b, &a)) in before.iter().zip(&cells).enumerate() {
            let (x, y) = (k % 12, k / 12);
            assert_eq!(a, b && x >= 6, "({x}, {y})");
        }
        // Touching diagonally is not reaching: 4-connected parts only.
        let mut corner = raster(&[
            "............",
            "............",
            "............",
            "........#...",
            "............",
            "............",
            "............",
            "............",
        ]);
        assert_eq!(keep_reaching(&mut corner, &quad, 12), 1);
        assert!(!corner.iter().any(|v| *v));
    }
}
