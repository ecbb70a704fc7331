//! The visible shadow inside the quad and the light the object withholds from it.
//!
//! Where [`crate::shadow::find_shadow`] found the object's cast shadow (grown from the base
//! with the floor's chromaticity), that region is the shadow, over the whole raster. Else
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
        direction_deg: found.map(|f| f.direction_deg),
        lit,
        withheld,
        warning,
    })
}
