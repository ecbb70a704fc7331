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
    pub fn object(&self) -> Option<Object> {
        let (w, h) = (self.width, self.height);
        let inside: Vec<bool> = self.cover.iter().map(|&c| c > 0.5).collect();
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
            return None;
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
        let mut near = vec![false; w * h];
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
        let lit = if lsum > 0.0 {
            [lx / lsum, ly / lsum]
        } else {
            [cx / a, cy / a]
        };
        Some(Object {
            inside,
            near,
            bbox: [x0, y0, x1, y1],
            area,
            base: [bx / bn as f64, (y1 + 1) as f64],
            base_span: [bx0 as f64, (bx1 + 1) as f64],
            centroid: [cx / a, cy / a],
            lit_centroid: lit,
        })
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

/// Per cell: luminance over the local lit floor's, and the distance of its
/// log-chromaticity from that floor's. Cells near the object have ratio 1 (never shadow).
pub struct FloorCues {
    pub ratio: Vec<f32>,
    pub chroma_dist: Vec<f32>,
}

/// A block's lit floor: its 80th luminance percentile and the mean log-chromaticity of its
/// brighter half.
#[derive(Clone, Copy)]
struct BlockFloor {
    lum: f32,
    chroma: [f32; 2],
}

fn log_chroma(rgb: [f32; 3], e: f32) -> [f32; 2] {
    let g = rgb[1] + e;
    [((rgb[0] + e) / g).ln(), ((rgb[2] + e) / g).ln()]
}

impl FloorCues {
    /// `None` when too little floor is left around the object to estimate it.
    pub fn estimate(grid: &Grid, object: &Object) -> Result<Option<FloorCues>> {
        let (w, h) = (grid.width, grid.height);
        let floor_cells = object.near.iter().filter(|&&n| !n).count();
        if floor_cells < 64 || floor_cells * 20 < w * h {
            return Ok(None);
        }
        // Blocks of about 1/16 of the longest side: small enough to follow light fall-off,
        // large enough to hold lit floor between dark texture.
        let b = (w.max(h) / 16).max(4);
        let (bw, bh) = (w.div_ceil(b), h.div_ceil(b));
        let mut blocks: Vec<Option<BlockFloor>> = try_buffer(bw * bh, None)?;
        let mut lums: Vec<f32> = Vec::with_capacity(b * b);
        let mut cells: Vec<usize> = Vec::with_capacity(b * b);
        for by in 0..bh {
            for bx in 0..bw {
                lums.clear();
                cells.clear();
                for y in by * b..((by + 1) * b).min(h) {
                    for x in bx * b..((bx + 1) * b).min(w) {
                        let i = y * w + x;
                        if !object.near[i] {
                            lums.push(grid.lum(i));
                            cells.push(i);
                        }
                    }
                }
                if lums.len() < (b * b / 8).max(4) {
                    continue;
                }
                let mut sorted = lums.clone();
                sorted.sort_unstable_by(f32::total_cmp);
                let p80 = sorted[(sorted.len() * 4 / 5).min(sorted.len() - 1)];
                let p50 = sorted[sorted.len() / 2];
                let e = 0.02 * p80 + 1e-6;
                let (mut c, mut n) = ([0.0f32; 2], 0.0f32);
                for (&i, &l) in cells.iter().zip(&lums) {
                    if l >= p50 {
                        let lc = log_chroma(grid.rgb[i], e);
                        c[0] += lc[0];
                        c[1] += lc[1];
                        n += 1.0;
                    }
                }
                blocks[by * bw + bx] = Some(BlockFloor {
                    lum: p80,
                    chroma: [c[0] / n, c[1] / n],
                });
            }
        }
        // The lit floor at a block: the brightest block within about an object's size, so a
        // shadow as wide as the object still has lit floor in reach.
        let r = (object.size() / b as f64).ceil() as usize;
        let r = r.clamp(1, bw.max(bh));
        let mut local: Vec<Option<BlockFloor>> = try_buffer(bw * bh, None)?;
        for by in 0..bh {
            for bx in 0..bw {
                let mut best: Option<BlockFloor> = None;
                for ny in by.saturating_sub(r)..(by + r + 1).min(bh) {
                    for nx in bx.saturating_sub(r)..(bx + r + 1).min(bw) {
                        if let Some(f) = blocks[ny * bw + nx] {
                            if best.is_none_or(|bf| f.lum > bf.lum) {
                                best = Some(f);
                            }
                        }
                    }
                }
                local[by * bw + bx] = best;
            }
        }
        // Blocks with no floor in reach take the brightest block anywhere.
        let global = blocks
            .iter()
            .flatten()
            .copied()
            .max_by(|a, b| a.lum.total_cmp(&b.lum));
        let Some(global) = global else {
            return Ok(None);
        };
        let local: Vec<BlockFloor> = local.into_iter().map(|f| f.unwrap_or(global)).collect();

        let mut ratio = try_buffer(w * h, 1.0f32)?;
        let mut chroma_dist = try_buffer(w * h, f32::INFINITY)?;
        for y in 0..h {
            // Bilinear between block centres, clamped at the border blocks.
            let fy = ((y as f32 + 0.5) / b as f32 - 0.5).clamp(0.0, (bh - 1) as f32);
            let y0 = fy.floor() as usize;
            let y1 = (y0 + 1).min(bh - 1);
            let ty = fy - y0 as f32;
            for x in 0..w {
                let i = y * w + x;
                if object.near[i] {
                    continue;
                }
                let fx = ((x as f32 + 0.5) / b as f32 - 0.5).clamp(0.0, (bw - 1) as f32);
                let x0 = fx.floor() as usize;
                let x1 = (x0 + 1).min(bw - 1);
                let tx = fx - x0 as f32;
                let corners = [
                    (local[y0 * bw + x0], (1.0 - tx) * (1.0 - ty)),
                    (local[y0 * bw + x1], tx * (1.0 - ty)),
                    (local[y1 * bw + x0], (1.0 - tx) * ty),
                    (local[y1 * bw + x1], tx * ty),
                ];
                let (mut fl, mut fc) = (0.0f32, [0.0f32; 2]);
                for (f, wgt) in corners {
                    fl += wgt * f.lum;
                    fc[0] += wgt * f.chroma[0];
                    fc[1] += wgt * f.chroma[1];
                }
                if fl <= 1e-9 {
                    continue;
                }
                ratio[i] = grid.lum(i) / fl;
                let c = log_chroma(grid.rgb[i], 0.02 * fl + 1e-6);
                chroma_dist[i] = (c[0] - fc[0]).hypot(c[1] - fc[1]);
            }
        }
        Ok(Some(FloorCues { ratio, chroma_dist }))
    }
}
