//! What the object hides: a multi-scale patch inpainting (Wexler, Shechtman & Irani 2007,
//! with the nearest-neighbour field of Barnes et al. 2009's PatchMatch).
//!
//! Every pixel of the hole (the mask) is rebuilt from 7 × 7 patches of the photo around it:
//! on a pyramid, coarsest first, each patch overlapping the hole is matched to the most
//! similar patch lying wholly in the known photo (PatchMatch: propagation from the
//! neighbours, random search at halving radii), and each hole pixel becomes the weighted
//! vote of the pixels those matches put on it. Matching whole patches, rather than
//! diffusing colours inwards, is what carries a texture (a checker, wood grain) and an edge
//! (a table's, a wall's) across the hole without a smear; the coarse levels, where one
//! patch spans much of the hole, keep the structures aligned. The matching field is carried
//! to each finer level, so finer levels only refine it. Above [`SEARCH_SIDE`] pixels a side
//! the field is no longer searched, only carried up and re-voted: a 1 MP object costs one
//! patch distance and one vote per pixel at full resolution.
//!
//! A straight edge that runs on behind the object (a wall's foot, a table's edge: found by
//! [`super::lines`]) splits the hole: each side is rebuilt only from its own side of the
//! edge, and the patches along it only from patches along it at the same offset, so the
//! region with the longer border cannot flood the other and the edge stays where it was.
//!
//! Pixels outside the hole are returned bit for bit. Pixels outside the photo (a frame that
//! overhangs the border) are neither filled nor used as sources.

use super::lines::Line;
use crate::control::Control;
use crate::error::try_vec;
use crate::{Error, Result};
use rayon::prelude::*;

const STAGE: &str = "background";

/// Patch radius (7 × 7 patches).
pub const PATCH_RADIUS: usize = 3;

/// Sources keep this many pixels between their patch and the hole, so the fringe of an
/// object the mask did not quite cover is never copied into the background.
const GUARD: usize = 2;

/// The field is searched (PatchMatch) on levels whose larger side is at most this; finer
/// levels carry it up and vote.
pub const SEARCH_SIDE: usize = 400;

/// Bytes per working pixel of the region, every level of the pyramid together (the bound
/// the memory table states): colours, estimate, votes, field, distances and flags.
pub const BYTES_PER_PIXEL: usize = 72;

/// A pixel's role in the reconstruction.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Role {
    /// Photo, kept and usable as a source.
    Known,
    /// Under the object: to be rebuilt.
    Hole,
    /// Outside the photo: neither.
    Outside,
}

/// One pyramid level.
struct Level {
    w: usize,
    h: usize,
    /// The photo (hole pixels: the current estimate).
    rgb: Vec<[f32; 3]>,
    role: Vec<Role>,
    /// Source patch centres: the whole patch known and away from the hole.
    valid: Vec<bool>,
    valid_list: Vec<u32>,
    /// The straight edges running behind the object, on this level's grid
    /// ([`super::lines`]): each side of one is rebuilt from its own side.
    lines: Vec<Line>,
}

impl Level {
    fn new(
        w: usize,
        h: usize,
        rgb: Vec<[f32; 3]>,
        role: Vec<Role>,
        lines: Vec<Line>,
    ) -> Result<Level> {
        let mut lv = Level {
            w,
            h,
            rgb,
            role,
            valid: Vec::new(),
            valid_list: Vec::new(),
            lines,
        };
        lv.find_sources()?;
        Ok(lv)
    }

    /// Marks the patch centres whose patch lies inside the level, over known pixels at
    /// least [`GUARD`] pixels from the hole (a summed-area table of the bad pixels).
    fn find_sources(&mut self) -> Result<()> {
        let (w, h) = (self.w, self.h);
        let r = PATCH_RADIUS as i64;
        let g = GUARD as i64;
        // bad = outside, or within GUARD of a hole pixel: a box of GUARD around holes.
        let mut hole_sat = try_vec(STAGE, (w + 1) * (h + 1), 0u32)?;
        let mut out_sat = try_vec(STAGE, (w + 1) * (h + 1), 0u32)?;
        for y in 0..h {
            let (mut rh, mut ro) = (0u32, 0u32);
            for x in 0..w {
                match self.role[y * w + x] {
                    Role::Hole => rh += 1,
                    Role::Outside => ro += 1,
                    Role::Known => {}
                }
                hole_sat[(y + 1) * (w + 1) + x + 1] = hole_sat[y * (w + 1) + x + 1] + rh;
                out_sat[(y + 1) * (w + 1) + x + 1] = out_sat[y * (w + 1) + x + 1] + ro;
            }
        }
        let count = |sat: &[u32], x0: i64, y0: i64, x1: i64, y1: i64| -> u32 {
            // Inclusive box, clipped to the level.
            let x0 = x0.clamp(0, w as i64) as usize;
            let y0 = y0.clamp(0, h as i64) as usize;
            let x1 = (x1 + 1).clamp(0, w as i64) as usize;
            let y1 = (y1 + 1).clamp(0, h as i64) as usize;
            if x1 <= x0 || y1 <= y0 {
                return 0;
            }
            sat[y1 * (w + 1) + x1] + sat[y0 * (w + 1) + x0]
                - sat[y0 * (w + 1) + x1]
                - sat[y1 * (w + 1) + x0]
        };
        self.valid = try_vec(STAGE, w * h, false)?;
        self.valid_list.clear();
        if w < 2 * PATCH_RADIUS + 1 || h < 2 * PATCH_RADIUS + 1 {
            return Ok(());
        }
        self.valid
            .par_chunks_mut(w)
            .enumerate()
            .filter(|(y, _)| (r..h as i64 - r).contains(&(*y as i64)))
            .for_each(|(y, row)| {
                let y = y as i64;
                for x in r..w as i64 - r {
                    row[x as usize] = count(&out_sat, x - r, y - r, x + r, y + r) == 0
                        && count(&hole_sat, x - r - g, y - r - g, x + r + g, y + r + g) == 0;
                }
            });
        let n = self.valid.iter().filter(|v| **v).count();
        self.valid_list = crate::error::try_with_capacity(STAGE, n)?;
        self.valid_list.extend(
            self.valid
                .iter()
                .enumerate()
                .filter(|(_, v)| **v)
                .map(|(i, _)| i as u32),
        );
        Ok(())
    }

    /// The next coarser level: 2 × 2 blocks, a hole where any pixel of the block is one (so
    /// no coarse source mixes in the object), outside where every pixel is ([`reduced`]).
    fn coarser(&self) -> Result<Level> {
        let (w2, h2, rgb, role) = reduced(self.w, self.h, &self.rgb, &self.role, 2)?;
        let lines = self.lines.iter().map(|l| l.coarser(2.0)).collect();
        Level::new(w2, h2, rgb, role, lines)
    }

    /// Whether the patch at `s` may stand in for the one at `t`: for every edge, a target
    /// along it takes a source along it at the same offset (so the edge goes on straight),
    /// any other target a source wholly on its own side.
    #[inline]
    fn allowed(&self, t: usize, s: usize) -> bool {
        if self.lines.is_empty() {
            return true;
        }
        let r = PATCH_RADIUS as f32;
        let band = 2.0 * r + 1.0;
        let (tx, ty, sx, sy) = (t % self.w, t / self.w, s % self.w, s / self.w);
        self.lines.iter().all(|l| {
            let (dt, ds) = (l.signed(tx, ty), l.signed(sx, sy));
            if dt.abs() <= band {
                (ds - dt).abs() <= 1.0
            } else {
                // As far from the edge as the target, up to a patch beyond the band: no
                // source patch brings the edge's own soft fringe in.
                ds.signum() == dt.signum() && ds.abs() >= dt.abs().min(band + r) - 1.0
            }
        })
    }

    /// A random source allowed for `t` (a few tries; the last one drawn otherwise).
    fn random_source(&self, t: usize, rng: &mut Rng) -> u32 {
        let mut s = self.valid_list[rng.below(self.valid_list.len())];
        for _ in 0..32 {
            if self.allowed(t, s as usize) {
                break;
            }
            s = self.valid_list[rng.below(self.valid_list.len())];
        }
        s
    }

    /// Whether pixels `i` and `j` lie on the same side of every edge.
    fn same_side(&self, i: usize, j: usize) -> bool {
        let (ix, iy, jx, jy) = (i % self.w, i / self.w, j % self.w, j / self.w);
        self.lines
            .iter()
            .all(|l| l.signed(ix, iy).signum() == l.signed(jx, jy).signum())
    }

    fn side(&self) -> usize {
        self.w.max(self.h)
    }
}

/// The nearest-neighbour field of one level: for every target (a patch centre whose patch
/// touches the hole), its source patch centre and their distance.
struct Field {
    targets: Vec<u32>,
    /// Per pixel: index into `targets`, or `u32::MAX`.
    slot: Vec<u32>,
    source: Vec<u32>,
    dist: Vec<f32>,
}

/// A small deterministic generator (xorshift64*), so a reconstruction is reproducible.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Sum of squared differences between the patch around target `t` (its in-level, not
/// outside pixels) and the source patch around `s`; stops once past `cutoff`.
fn distance(lv: &Level, t: usize, s: usize, cutoff: f32) -> f32 {
    let r = PATCH_RADIUS as i64;
    let (w, h) = (lv.w as i64, lv.h as i64);
    let (tx, ty) = ((t % lv.w) as i64, (t / lv.w) as i64);
    let (sx, sy) = ((s % lv.w) as i64, (s / lv.w) as i64);
    let mut d = 0f32;
    for dy in -r..=r {
        let y = ty + dy;
        if y < 0 || y >= h {
            continue;
        }
        for dx in -r..=r {
            let x = tx + dx;
            if x < 0 || x >= w {
                continue;
            }
            let i = (y * w + x) as usize;
            if lv.role[i] == Role::Outside {
                continue;
            }
            let j = ((sy + dy) * w + sx + dx) as usize;
            let (a, b) = (lv.rgb[i], lv.rgb[j]);
            d += (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2);
        }
        if d > cutoff {
            return d;
        }
    }
    d
}

impl Field {
    /// The targets of a level: every pixel within the patch radius of a hole pixel.
    fn targets_of(lv: &Level) -> Result<(Vec<u32>, Vec<u32>)> {
        let (w, h) = (lv.w, lv.h);
        let r = PATCH_RADIUS;
        // Dilate the hole by r: rows, then columns.
        let mut rows = try_vec(STAGE, w * h, false)?;
        for y in 0..h {
            let mut last: Option<usize> = None;
            // Distance to the nearest hole in the row, both ways.
            for x in 0..w {
                if lv.role[y * w + x] == Role::Hole {
                    last = Some(x);
                }
                if last.is_some_and(|l| x - l <= r) {
                    rows[y * w + x] = true;
                }
            }
            last = None;
            for x in (0..w).rev() {
                if lv.role[y * w + x] == Role::Hole {
                    last = Some(x);
                }
                if last.is_some_and(|l| l - x <= r) {
                    rows[y * w + x] = true;
                }
            }
        }
        let mut slot = try_vec(STAGE, w * h, u32::MAX)?;
        let mut targets = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let y0 = y.saturating_sub(r);
                let y1 = (y + r).min(h - 1);
                if (y0..=y1).any(|yy| rows[yy * w + x]) {
                    slot[y * w + x] = targets.len() as u32;
                    targets.push((y * w + x) as u32);
                }
            }
        }
        Ok((targets, slot))
    }

    /// A field with random sources.
    fn random(lv: &Level, rng: &mut Rng) -> Result<Field> {
        let (targets, slot) = Field::targets_of(lv)?;
        let n = targets.len();
        let mut source = try_vec(STAGE, n, 0u32)?;
        for (s, &t) in source.iter_mut().zip(&targets) {
            *s = lv.random_source(t as usize, rng);
        }
        let mut f = Field {
            targets,
            slot,
            source,
            dist: try_vec(STAGE, n, 0f32)?,
        };
        f.measure(lv);
        Ok(f)
    }

    /// The coarse field carried up to the finer level `lv`: each target takes its coarse
    /// parent's source, doubled and shifted by its place in the 2 × 2 block (a random
    /// source where that lands on no valid one).
    fn upsampled(coarse: &Field, cw: usize, lv: &Level, rng: &mut Rng) -> Result<Field> {
        let (targets, slot) = Field::targets_of(lv)?;
        let n = targets.len();
        let mut source = try_vec(STAGE, n, 0u32)?;
        for (k, &t) in targets.iter().enumerate() {
            let (x, y) = (t as usize % lv.w, t as usize / lv.w);
            let parent = (y / 2) * cw + x / 2;
            let mut s = None;
            if let Some(&ps) = coarse.slot.get(parent).filter(|&&p| p != u32::MAX) {
                let ps = coarse.source[ps as usize] as usize;
                let (px, py) = (ps % cw, ps / cw);
                let (sx, sy) = (2 * px + x % 2, 2 * py + y % 2);
                let c = sy * lv.w + sx;
                if sx < lv.w && sy < lv.h && lv.valid[c] && lv.allowed(t as usize, c) {
                    s = Some(c as u32);
                }
            }
            source[k] = s.unwrap_or_else(|| lv.random_source(t as usize, rng));
        }
        Ok(Field {
            targets,
            slot,
            source,
            dist: try_vec(STAGE, n, 0f32)?,
        })
    }

    fn measure(&mut self, lv: &Level) {
        let (t, s) = (&self.targets, &self.source);
        self.dist
            .par_iter_mut()
            .enumerate()
            .for_each(|(k, d)| *d = distance(lv, t[k] as usize, s[k] as usize, f32::INFINITY));
    }

    /// One PatchMatch pass: scan order forward on even passes, backward on odd ones;
    /// each target tries its scan neighbours' sources shifted by one, then random sources
    /// around its own at halving radii.
    fn patchmatch(&mut self, lv: &Level, pass: usize, rng: &mut Rng) {
        let n = self.targets.len();
        let back = pass % 2 == 1;
        let w = lv.w as i64;
        let step: i64 = if back { 1 } else { -1 };
        for o in 0..n {
            let k = if back { n - 1 - o } else { o };
            let t = self.targets[k] as i64;
            let (tx, ty) = (t % w, t / w);
            let mut best = (self.source[k], self.dist[k]);
            // Propagation from the already-visited neighbours (x + step, y + step).
            for (nx, ny) in [(tx + step, ty), (tx, ty + step)] {
                if nx < 0 || ny < 0 || nx >= w || ny >= lv.h as i64 {
                    continue;
                }
                let nslot = self.slot[(ny * w + nx) as usize];
                if nslot == u32::MAX {
                    continue;
                }
                let ns = self.source[nslot as usize] as i64;
                let (sx, sy) = (ns % w - (nx - tx), ns / w - (ny - ty));
                if sx < 0 || sy < 0 || sx >= w || sy >= lv.h as i64 {
                    continue;
                }
                let s = (sy * w + sx) as usize;
                if lv.valid[s] && s as u32 != best.0 && lv.allowed(t as usize, s) {
                    let d = distance(lv, t as usize, s, best.1);
                    if d < best.1 {
                        best = (s as u32, d);
                    }
                }
            }
            // Random search around the best source.
            let mut radius = lv.side() as i64;
            while radius >= 1 {
                let (bx, by) = (best.0 as i64 % w, best.0 as i64 / w);
                let sx = (bx + rng.below(2 * radius as usize + 1) as i64 - radius).clamp(0, w - 1);
                let sy = (by + rng.below(2 * radius as usize + 1) as i64 - radius)
                    .clamp(0, lv.h as i64 - 1);
                let s = (sy * w + sx) as usize;
                if lv.valid[s] && s as u32 != best.0 && lv.allowed(t as usize, s) {
                    let d = distance(lv, t as usize, s, best.1);
                    if d < best.1 {
                        best = (s as u32, d);
                    }
                }
                radius /= 2;
            }
            self.source[k] = best.0;
            self.dist[k] = best.1;
        }
    }

    /// Every hole pixel becomes the vote of the sources' pixels the targets covering it put
    /// on it, weighted by `exp(−d / 2σ²)` (σ² the field's median distance), or evenly.
    fn vote(&self, lv: &mut Level, weighted: bool) -> Result<()> {
        let (w, h) = (lv.w, lv.h);
        let r = PATCH_RADIUS as i64;
        let sigma2 = if weighted {
            let mut d: Vec<f32> = self.dist.clone();
            if d.is_empty() {
                1.0
            } else {
                let m = d.len() / 2;
                d.select_nth_unstable_by(m, |a, b| a.total_cmp(b));
                d[m].max(1e-12)
            }
        } else {
            1.0
        };
        // One weight per target, not one per pixel it covers (49 exponentials a pixel).
        let mut weight = try_vec(STAGE, self.dist.len(), 1f64)?;
        if weighted {
            weight
                .par_iter_mut()
                .zip(&self.dist)
                .for_each(|(wt, d)| *wt = (-(d / sigma2) as f64 * 0.5).exp());
        }
        let mut out = try_vec(STAGE, w * h, [0f32; 3])?;
        let lvr = &*lv;
        out.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
            for (x, px) in row.iter_mut().enumerate() {
                let i = y * w + x;
                if lvr.role[i] != Role::Hole {
                    continue;
                }
                let (mut acc, mut ws) = ([0f64; 3], 0f64);
                for dy in -r..=r {
                    let ty = y as i64 + dy;
                    if ty < 0 || ty >= h as i64 {
                        continue;
                    }
                    for dx in -r..=r {
                        let tx = x as i64 + dx;
                        if tx < 0 || tx >= w as i64 {
                            continue;
                        }
                        let sl = self.slot[(ty * w as i64 + tx) as usize];
                        if sl == u32::MAX {
                            continue;
                        }
                        let s = self.source[sl as usize] as i64;
                        let (sx, sy) = (s % w as i64 - dx, s / w as i64 - dy);
                        let v = lvr.rgb[(sy * w as i64 + sx) as usize];
                        let wt = weight[sl as usize];
                        for c in 0..3 {
                            acc[c] += wt * v[c] as f64;
                        }
                        ws += wt;
                    }
                }
                if ws > 0.0 {
                    *px = acc.map(|a| (a / ws) as f32);
                } else {
                    *px = lvr.rgb[i];
                }
            }
        });
        for (i, v) in out.into_iter().enumerate() {
            if lv.role[i] == Role::Hole {
                lv.rgb[i] = v;
            }
        }
        Ok(())
    }
}

/// Fills the coarsest level's hole from its rim inwards (each ring the mean of its known
/// 8-neighbours on its own side of every edge, then of any), the start the patch search
/// refines.
fn onion_fill(lv: &mut Level) -> Result<()> {
    let mut filled: Vec<bool> = lv.role.iter().map(|r| *r == Role::Known).collect();
    for sided in [true, false] {
        onion_rings(lv, &mut filled, sided);
    }
    Ok(())
}

fn onion_rings(lv: &mut Level, filled: &mut [bool], sided: bool) {
    let (w, h) = (lv.w, lv.h);
    loop {
        let mut next = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                if lv.role[i] != Role::Hole || filled[i] {
                    continue;
                }
                let (mut s, mut n) = ([0f32; 3], 0);
                for dy in -1i64..=1 {
                    for dx in -1i64..=1 {
                        let (xx, yy) = (x as i64 + dx, y as i64 + dy);
                        if xx < 0 || yy < 0 || xx >= w as i64 || yy >= h as i64 {
                            continue;
                        }
                        let j = yy as usize * w + xx as usize;
                        if filled[j] && (!sided || lv.same_side(i, j)) {
                            for (s, v) in s.iter_mut().zip(lv.rgb[j]) {
                                *s += v;
                            }
                            n += 1;
                        }
                    }
                }
                if n > 0 {
                    next.push((i, s.map(|v| v / n as f32)));
                }
            }
        }
        if next.is_empty() {
            break;
        }
        for (i, v) in next {
            lv.rgb[i] = v;
            filled[i] = true;
        }
    }
}

/// `rgb` and `role` (`w × h`) in blocks of `k × k`: a block is a hole where any of its
/// pixels is one, outside where all are, otherwise known with the mean of its known pixels.
/// The pyramid's rule, and the edges' search's reduced copy ([`super::lines`]).
#[allow(clippy::type_complexity)]
pub fn reduced(
    w: usize,
    h: usize,
    rgb: &[[f32; 3]],
    role: &[Role],
    k: usize,
) -> Result<(usize, usize, Vec<[f32; 3]>, Vec<Role>)> {
    let (cw, ch) = (w.div_ceil(k), h.div_ceil(k));
    let mut crgb = try_vec(STAGE, cw * ch, [0f32; 3])?;
    let mut crole = try_vec(STAGE, cw * ch, Role::Outside)?;
    for cy in 0..ch {
        for cx in 0..cw {
            let (mut sum, mut n, mut hole) = ([0f32; 3], 0usize, false);
            for y in cy * k..((cy + 1) * k).min(h) {
                for x in cx * k..((cx + 1) * k).min(w) {
                    let i = y * w + x;
                    match role[i] {
                        Role::Outside => {}
                        Role::Hole => hole = true,
                        Role::Known => {
                            for (s, v) in sum.iter_mut().zip(rgb[i]) {
                                *s += v;
                            }
                            n += 1;
                        }
                    }
                }
            }
            let j = cy * cw + cx;
            if hole {
                crole[j] = Role::Hole;
            } else if n > 0 {
                crole[j] = Role::Known;
                crgb[j] = sum.map(|v| v / n as f32);
            }
        }
    }
    Ok((cw, ch, crgb, crole))
}

/// Rebuilds the `Hole` pixels of `rgb` (`w × h`, roles in `role`) from the `Known` ones.
/// Known and outside pixels come back unchanged, bit for bit.
///
/// Errors: no patch of the photo lies wholly away from the hole (the mask covers the whole
/// image, or leaves only a strip narrower than a patch): there is nothing to rebuild from.
pub fn inpaint(
    w: usize,
    h: usize,
    rgb: &[[f32; 3]],
    role: &[Role],
    ctl: &Control,
) -> Result<Vec<[f32; 3]>> {
    assert_eq!(rgb.len(), w * h);
    assert_eq!(role.len(), w * h);
    let mut out = try_vec(STAGE, w * h, [0f32; 3])?;
    out.copy_from_slice(rgb);
    if !role.contains(&Role::Hole) {
        return Ok(out);
    }
    let mut r0 = try_vec(STAGE, w * h, Role::Known)?;
    r0.copy_from_slice(role);
    let lines = super::lines::through_hole(w, h, rgb, role)?;
    let finest = Level::new(w, h, out, r0, lines)?;
    if finest.valid_list.is_empty() {
        return Err(Error::Stage {
            stage: STAGE,
            reason: format!(
                "the mask leaves no {0}×{0} patch of the photo clear of the object, so there is \
                 nothing to rebuild what it hides from: leave some of the photo around the object \
                 unmasked",
                2 * (PATCH_RADIUS + GUARD) + 1
            ),
        });
    }
    // The pyramid: halve while the coarser level keeps sources and the hole is larger than
    // a few patches.
    let mut levels = vec![finest];
    loop {
        let lv = levels.last().unwrap();
        let hole_side = hole_extent(lv);
        if hole_side <= 2 * (2 * PATCH_RADIUS + 1) || lv.w.min(lv.h) < 8 * PATCH_RADIUS {
            break;
        }
        let c = lv.coarser()?;
        if c.valid_list.len() < 64 {
            break;
        }
        levels.push(c);
        ctl.check()?;
    }
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let n = levels.len();
    let mut field: Option<(Field, usize)> = None;
    for li in (0..n).rev() {
        let lv = &mut levels[li];
        ctl.progress(STAGE, (n - 1 - li) as f32 / n as f32);
        let searched = lv.side() <= SEARCH_SIDE;
        let mut f = match field.take() {
            None => {
                onion_fill(lv)?;
                Field::random(lv, &mut rng)?
            }
            Some((coarse, cw)) => {
                let mut f = Field::upsampled(&coarse, cw, lv, &mut rng)?;
                f.vote(lv, false)?;
                f.measure(lv);
                f
            }
        };
        let em = if li == n - 1 { 6 } else { 3 };
        if searched {
            for it in 0..em {
                for pass in 0..2 {
                    f.patchmatch(lv, pass, &mut rng);
                    ctl.check()?;
                }
                f.vote(lv, true)?;
                if it + 1 < em {
                    f.measure(lv);
                }
            }
        } else {
            f.vote(lv, true)?;
        }
        ctl.check()?;
        field = Some((f, lv.w));
    }
    let finest = levels.swap_remove(0);
    Ok(finest.rgb)
}

/// The larger side of the hole's bounding box.
fn hole_extent(lv: &Level) -> usize {
    hole_box(lv.w, lv.h, &lv.role).map_or(0, |[x0, y0, x1, y1]| (x1 - x0 + 1).max(y1 - y0 + 1))
}

/// The hole's bounding box `[x0, y0, x1, y1]` (inclusive) in a `w × h` grid of roles, or
/// `None` when there is no hole.
pub fn hole_box(w: usize, h: usize, role: &[Role]) -> Option<[usize; 4]> {
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    for y in 0..h {
        for x in 0..w {
            if role[y * w + x] == Role::Hole {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
    }
    (x0 != usize::MAX).then_some([x0, y0, x1, y1])
}

#[cfg(test)]
mod tests;
