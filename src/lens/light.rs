//! The light's direction: the one whose straight shadow of the body covers the shadow found
//! in the quad best.
//!
//! A horizontal slice of a body of revolution at height z, radius r, throws a disc of radius
//! r onto the floor, displaced by z·cot(E) along the shadow's direction ψ; the body's shadow
//! is the union of its slices' discs, and the camera sees each disc as an ellipse. So the
//! straight shadow of any (ψ, E) is cheap to rasterise, and a coarse search over azimuth and
//! elevation then a fine one around the best finds the light the shadow implies. With no
//! shadow to match (a quad over lit floor) the quad itself is the target, which still
//! points the light away from the quad's side of the object.
//!
//! A lamp in a room is not the sun: a point light a few object heights away throws a shadow
//! that widens away from the object (each slice's disc is magnified by `h / (h − z)`, `h`
//! the light's height) and focuses its caustic farther out than parallel light does (a
//! lens's image of a near source lies beyond its focal point). So after the parallel fit
//! the light's distance is searched too, over a few distances in object heights, and kept
//! only when its shadow matches clearly better than the parallel one's.
//!
//! A shadow often tells the elevation only within a range: cut off by the quad or the
//! image's edge, or running towards the camera, its straight shadows for a run of
//! elevations match it almost equally well, and the single best of them is whichever the
//! coarse raster happens to favour, at either end of the run as often as not. So the
//! elevation kept is the middle of the run of elevations whose shadows match within
//! [`ELEVATION_TOLERANCE`] of the best ([`plateau_centre`]): the estimate the shadow
//! supports from both sides.

use super::proxy::Body;
use super::shadow::ShadowEstimate;
use crate::projection::Quad;

/// The slices rasterised per candidate light.
const SLICES: usize = 32;
/// How far from the cast shadow's direction the azimuth is searched, degrees.
const PRIOR_SPAN_DEG: f64 = 30.0;
/// The searched elevations, degrees.
const ELEVATION_RANGE: (f64, f64) = (12.0, 78.0);
/// The light's searched distances from the body's middle, in body heights.
const DISTANCES: [f64; 6] = [10.0, 6.0, 4.0, 3.0, 2.3, 1.8];
/// How much better (intersection over union) a near light's shadow must match than the
/// parallel light's for the light to be taken as near: the parallel light is the simpler
/// answer, and a shadow cut off by the quad hardly tells the two apart.
const NEAR_MARGIN: f64 = 0.02;
/// How much worse (intersection over union) than the best an elevation's straight shadow may
/// match and still count as explaining the shadow ([`plateau_centre`]). Chosen on the tune
/// half of the reference scenes, against the single best elevation (0): at 0.02 the torus
/// and cube's peak offset fell from 0.086 to 0.046 (the paper mode's: 0.053), their
/// concentration rose from 0.84 to 0.94 and their silhouette share fell from 0.121 to
/// 0.055; the solids' r rose from 0.52 to 0.54 and their offset fell from 0.071 to 0.061
/// (silhouette share 0.119 to 0.125). 0.005 and 0.03 left the torus and cube's offset at
/// 0.086 and 0.085; 0.01 raised the solids' offset to 0.076. The same middle taken over
/// the azimuth too brought the torus and cube's offset back to 0.075, so the azimuth stays
/// the best one.
const ELEVATION_TOLERANCE: f64 = 0.02;
/// The step of the elevation scan [`plateau_centre`] makes, degrees.
const PLATEAU_STEP_DEG: f64 = 1.0;
/// The elevations [`plateau_centre`] scores on each side of its run at a time (a round of
/// twice as many shadows in parallel).
const PLATEAU_BATCH: usize = 4;

/// A fitted light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightFit {
    /// The shadow's direction on the floor, radians: 0 = +x (image right), π/2 = away from
    /// the camera.
    pub azimuth: f64,
    /// The light's elevation above the floor, radians.
    pub elevation: f64,
    /// Intersection over union of the straight shadow and the shadow found, inside the
    /// quad and outside the object (beyond the quad the shadow was not looked for).
    pub iou: f64,
    /// The light's distance from the body's middle (half its height, on its axis), in body
    /// heights; infinite for parallel light. Azimuth and elevation are the direction of
    /// the light seen from that middle.
    pub distance: f64,
}

impl LightFit {
    /// The point light's position (x, depth, z; the body's pixels), or `None` for parallel
    /// light.
    pub fn position(&self, body: &Body) -> Option<[f64; 3]> {
        if !self.distance.is_finite() {
            return None;
        }
        let d = self.distance * body.height;
        let v = self.ray_direction();
        let mid = 0.5 * body.height;
        let m = [body.at(mid).1, 0.0, mid];
        Some([m[0] - v[0] * d, m[1] - v[1] * d, m[2] - v[2] * d])
    }

    /// The light's distance as the editor and the command line say it.
    pub fn distance_label(&self) -> String {
        if self.distance.is_finite() {
            format!("{:.1} object heights away", self.distance)
        } else {
            "far (parallel)".to_string()
        }
    }

    /// The direction the rays travel (x, depth, z).
    pub fn ray_direction(&self) -> [f64; 3] {
        let (ce, se) = (self.elevation.cos(), self.elevation.sin());
        [ce * self.azimuth.cos(), ce * self.azimuth.sin(), -se]
    }

    /// Where the shadow runs from the base in the image, degrees anticlockwise from +x as
    /// displayed (the convention of θ).
    pub fn image_direction_deg(&self, sin_tilt: f64) -> f64 {
        (self.azimuth.sin() * sin_tilt)
            .atan2(self.azimuth.cos())
            .to_degrees()
            .rem_euclid(360.0)
    }
}

/// The floor azimuth (radians, not wrapped) of a shadow that runs `direction_deg` in the
/// image: the inverse of [`LightFit::image_direction_deg`] for a camera whose tilt has sine
/// `sin_tilt`.
pub fn floor_azimuth(direction_deg: f64, sin_tilt: f64) -> f64 {
    let d = direction_deg.to_radians();
    (d.sin() / sin_tilt.max(1e-3)).atan2(d.cos())
}

/// Rasterises the straight shadow of `body` under `light` (its direction and distance) into
/// `out` (cells of `sh.grid`): the cells whose centres lie in one of the slices' ellipses.
/// Each ellipse is filled row by row, its span in a row found from its half-width and its
/// ends settled by the same test a cell-by-cell scan makes (`tests::footprint_direct`), so
/// the cells are exactly that scan's; the fit rasterises some 600 shadows, and this is
/// most of its time.
pub(crate) fn footprint(body: &Body, sh: &ShadowEstimate, light: &LightFit, out: &mut [bool]) {
    out.iter_mut().for_each(|v| *v = false);
    let g = &sh.grid;
    if let Some(cub) = &body.cuboid {
        return box_footprint(body, cub, g, light, out);
    }
    for (c, rx, ry) in slice_discs(body, light) {
        let (i0, i1, j0, j1) = disc_box(g, c, rx, ry);
        if i0 >= i1 {
            continue;
        }
        let (i0, i1) = (i0 as isize, i1 as isize);
        for j in j0..j1 {
            let dy = (g.centre(0, j)[1] - c[1]) / ry.max(1e-9);
            let dy2 = dy * dy;
            if dy2 > 1.0 {
                continue;
            }
            let inside = |i: isize| {
                let dx = (g.centre(i as usize, j)[0] - c[0]) / rx;
                dx * dx + dy2 <= 1.0
            };
            // The span from the half-width, then its ends moved to where the test says.
            let hw = rx * (1.0 - dy2).max(0.0).sqrt();
            let cell_of = |x: f64| (x - g.origin[0]) / g.cell - 0.5;
            let clamp = |v: f64| v.clamp(i0 as f64, (i1 - 1) as f64) as isize;
            let (mut lo, mut hi) = (
                clamp(cell_of(c[0] - hw).ceil()),
                clamp(cell_of(c[0] + hw).floor()),
            );
            if lo > hi {
                // A span under one cell wide: the cell nearest the centre, if any.
                lo = clamp(cell_of(c[0]).round());
                hi = lo;
            }
            while lo > i0 && inside(lo - 1) {
                lo -= 1;
            }
            while hi + 1 < i1 && inside(hi + 1) {
                hi += 1;
            }
            while lo <= hi && !inside(lo) {
                lo += 1;
            }
            while hi >= lo && !inside(hi) {
                hi -= 1;
            }
            if lo <= hi {
                let row = j * g.width;
                out[row + lo as usize..=row + hi as usize].fill(true);
            }
        }
    }
}

/// [`footprint`] for a block: the convex hull of its corners' shadows, as the camera sees
/// it, the cells whose centres it holds. Under a point light lower than the box's top the
/// box is cut at nine tenths of the light's height (its top would throw a shadow without
/// end, as a slice at the light's height does).
fn box_footprint(
    body: &Body,
    cub: &super::cuboid::Cuboid,
    g: &super::shadow::Grid,
    light: &LightFit,
    out: &mut [bool],
) {
    let caster = Caster::new(body, light);
    let top = caster
        .lamp
        .map_or(cub.height, |l| cub.height.min(0.9 * l[2]));
    let pts: Vec<[f64; 2]> = cub
        .corners()
        .iter()
        .filter_map(|&p| {
            let (f, _) = caster.cast([p[0], p[1], p[2].min(top)])?;
            Some(body.floor_to_image(f[0], f[1]))
        })
        .collect();
    let mut poly = Vec::with_capacity(8);
    super::cuboid::convex_hull(&pts, &mut poly);
    for j in 0..g.height {
        let Some((lo, hi)) = super::cuboid::row_span(&poly, g.centre(0, j)[1]) else {
            continue;
        };
        // Cells whose centres lie in [lo, hi].
        let first = ((lo - g.origin[0]) / g.cell - 0.5).ceil().max(0.0) as usize;
        let last = ((hi - g.origin[0]) / g.cell - 0.5).floor();
        if last < 0.0 {
            continue;
        }
        let last = (last as usize).min(g.width - 1);
        if first <= last {
            out[j * g.width + first..=j * g.width + last].fill(true);
        }
    }
}

/// The straight shadow of each of the body's [`SLICES`] under `light`, as the camera sees
/// it: an ellipse's centre (image pixels) and half-axes. A slice's disc is moved along the
/// light and, under a point light, magnified by h / (h − z) about the light's foot; slices
/// at or above a point light's height cast none.
fn slice_discs<'a>(
    body: &'a Body,
    light: &LightFit,
) -> impl Iterator<Item = ([f64; 2], f64, f64)> + 'a {
    let caster = Caster::new(body, light);
    (0..SLICES).filter_map(move |s| {
        let z = body.height * (s as f64 + 0.5) / SLICES as f64;
        let (r, ax) = body.at(z);
        if r <= 0.0 {
            return None;
        }
        let (f, k) = caster.cast([ax, 0.0, z])?;
        let r = r * k;
        Some((body.floor_to_image(f[0], f[1]), r, r * body.sin_t))
    })
}

/// How `light` throws a point's straight shadow onto the floor: along its rays when it is
/// parallel, from its position when it is a lamp ([`LightFit::position`]).
struct Caster {
    /// cot(E), and cos ψ and sin ψ: the shadow runs cot(E) along ψ per unit of height.
    cot: f64,
    ca: f64,
    sa: f64,
    lamp: Option<[f64; 3]>,
}

impl Caster {
    fn new(body: &Body, light: &LightFit) -> Caster {
        Caster {
            cot: 1.0 / light.elevation.tan(),
            ca: light.azimuth.cos(),
            sa: light.azimuth.sin(),
            lamp: light.position(body),
        }
    }

    /// Where the point `p` (x, depth, z) throws its shadow on the floor (x, depth), and how
    /// much a lamp magnifies what lies at its height (h / (h − z); 1 under parallel light);
    /// `None` for a point at or above a lamp's height, whose shadow has no end.
    fn cast(&self, p: [f64; 3]) -> Option<([f64; 2], f64)> {
        let z = p[2];
        match self.lamp {
            None => Some((
                [p[0] + z * self.cot * self.ca, p[1] + z * self.cot * self.sa],
                1.0,
            )),
            Some(l) => {
                if l[2] <= z + 1e-6 {
                    return None;
                }
                let k = l[2] / (l[2] - z);
                Some(([l[0] + (p[0] - l[0]) * k, l[1] + (p[1] - l[1]) * k], k))
            }
        }
    }
}

/// The cells (columns `i0..i1`, rows `j0..j1`) of `g` that an ellipse of centre `c` and
/// half-axes `rx`, `ry` can touch.
fn disc_box(
    g: &super::shadow::Grid,
    c: [f64; 2],
    rx: f64,
    ry: f64,
) -> (usize, usize, usize, usize) {
    let i0 = (((c[0] - rx - g.origin[0]) / g.cell).floor().max(0.0)) as usize;
    let i1 = (((c[0] + rx - g.origin[0]) / g.cell).ceil().max(0.0) as usize).min(g.width);
    let j0 = (((c[1] - ry - g.origin[1]) / g.cell).floor().max(0.0)) as usize;
    let j1 = (((c[1] + ry - g.origin[1]) / g.cell).ceil().max(0.0) as usize).min(g.height);
    (i0, i1, j0, j1)
}

/// Intersection over union of `a` and `b` over the cells in `region` and not in `object`.
fn iou(a: &[bool], b: &[bool], object: &[bool], region: &[bool]) -> f64 {
    let (mut inter, mut union) = (0usize, 0usize);
    // Branch-free, so that the loop vectorises: the fit scores some 600 shadows.
    for (((&a, &b), &o), &r) in a.iter().zip(b).zip(object).zip(region) {
        let counted = !o & r;
        inter += (a & b & counted) as usize;
        union += ((a | b) & counted) as usize;
    }
    if union == 0 {
        0.0
    } else {
        inter as f64 / union as f64
    }
}

/// The light whose straight shadow of `body` best matches the shadow in `sh`.
pub fn fit(body: &Body, sh: &ShadowEstimate, _quad: &Quad, _tilt: f64) -> LightFit {
    let (lo, hi) = ELEVATION_RANGE;
    let (lo, hi) = (lo.to_radians(), hi.to_radians());
    let light = |az: f64, el: f64, distance: f64| LightFit {
        azimuth: az.rem_euclid(std::f64::consts::TAU),
        elevation: el.clamp(lo, hi),
        iou: -1.0,
        distance,
    };
    let start = light(
        std::f64::consts::FRAC_PI_2,
        45f64.to_radians(),
        f64::INFINITY,
    );
    // With the cast shadow's direction in the image, the floor azimuth is searched within
    // ±PRIOR_SPAN of the one the camera's tilt maps it to; else all round.
    let azimuths: Vec<f64> = match sh.direction_deg {
        Some(d) => {
            let centre = floor_azimuth(d, body.sin_t);
            (-6..=6)
                .map(|k| centre + (k as f64 * PRIOR_SPAN_DEG / 6.0).to_radians())
                .collect()
        }
        // 15° steps; the refinement below brings it to 1.5°.
        None => (0..24).map(|a| (a as f64 * 15.0).to_radians()).collect(),
    };
    let mut coarse = Vec::new();
    for &az in &azimuths {
        let mut e = ELEVATION_RANGE.0;
        while e <= ELEVATION_RANGE.1 + 1e-9 {
            coarse.push(light(az, e.to_radians(), f64::INFINITY));
            e += 6.0;
        }
    }
    let mut best = best_of(body, sh, &coarse, start);
    // Around a light: `span` steps of `step` degrees either way in elevation, two in
    // azimuth, at the light's distance or at `distance`.
    let around = |l: &LightFit, step: f64, span: i32, distance: f64| -> Vec<LightFit> {
        let mut v = Vec::new();
        for da in -2..=2 {
            for de in -span..=span {
                v.push(light(
                    l.azimuth + (da as f64 * step).to_radians(),
                    l.elevation + (de as f64 * step).to_radians(),
                    distance,
                ));
            }
        }
        v
    };
    for step in [4.0f64, 1.5] {
        best = best_of(body, sh, &around(&best, step, 2, f64::INFINITY), best);
    }
    // The light's distance: around the parallel fit (a near light seen from the middle
    // casts its shadow steeper at the foot and shallower at the top, so the elevation
    // moves), each distance with its direction searched in 3° steps, then the best near
    // light refined in 1.5° steps.
    let parallel = best;
    let mut at_distances = Vec::new();
    for d in DISTANCES {
        at_distances.extend(around(&parallel, 3.0, 4, d));
    }
    let near = best_of(
        body,
        sh,
        &at_distances,
        LightFit {
            iou: -1.0,
            ..parallel
        },
    );
    let near = best_of(body, sh, &around(&near, 1.5, 2, near.distance), near);
    if near.iou > parallel.iou + NEAR_MARGIN {
        best = near;
    }
    best = plateau_centre(body, sh, best);
    best.iou = best.iou.max(0.0);
    best
}

/// `best` with its elevation moved to the middle of the unbroken run of elevations (in
/// [`PLATEAU_STEP_DEG`] steps within [`ELEVATION_RANGE`], at `best`'s azimuth and distance)
/// round it whose straight shadows match within [`ELEVATION_TOLERANCE`] of the best match
/// seen; its IoU the one at that middle. The run is scored outwards from `best`,
/// [`PLATEAU_BATCH`] elevations a side at a time, so the long shadows of the lowest lights
/// are rasterised only when the run reaches them.
fn plateau_centre(body: &Body, sh: &ShadowEstimate, best: LightFit) -> LightFit {
    let (lo, hi) = ELEVATION_RANGE;
    let n = ((hi - lo) / PLATEAU_STEP_DEG).round() as usize + 1;
    let elevation = |k: usize| (lo + k as f64 * PLATEAU_STEP_DEG).to_radians();
    let kb = ((best.elevation.to_degrees() - lo) / PLATEAU_STEP_DEG)
        .round()
        .clamp(0.0, (n - 1) as f64) as usize;
    // NaN: not scored yet.
    let mut scored = vec![f64::NAN; n];
    let mut todo: Vec<usize> =
        (kb.saturating_sub(PLATEAU_BATCH)..(kb + PLATEAU_BATCH + 1).min(n)).collect();
    let (mut a, mut b) = (kb, kb);
    while !todo.is_empty() {
        let candidates: Vec<LightFit> = todo
            .iter()
            .map(|&k| LightFit {
                elevation: elevation(k),
                ..best
            })
            .collect();
        for (&k, v) in todo.iter().zip(scores(body, sh, &candidates)) {
            scored[k] = v;
        }
        let top = scored
            .iter()
            .filter(|v| !v.is_nan())
            .fold(best.iou, |m, &v| m.max(v));
        // NaN compares false: the run stops at the first elevation not scored yet.
        let within = |k: usize| scored[k] >= top - ELEVATION_TOLERANCE;
        (a, b) = (kb, kb);
        while a > 0 && within(a - 1) {
            a -= 1;
        }
        while b + 1 < n && within(b + 1) {
            b += 1;
        }
        todo.clear();
        if a > 0 && scored[a - 1].is_nan() {
            todo.extend(a.saturating_sub(PLATEAU_BATCH)..a);
        }
        if b + 1 < n && scored[b + 1].is_nan() {
            todo.extend(b + 1..(b + 1 + PLATEAU_BATCH).min(n));
        }
    }
    // Rounded down, so that an even run's middle is a scanned elevation.
    let k = (a + b) / 2;
    LightFit {
        elevation: elevation(k),
        iou: scored[k],
        ..best
    }
}

/// How well the straight shadow of `body` under `light` matches the shadow in `sh`
/// (intersection over union, inside the quad and outside the object): what the editor
/// shows for a light set by hand.
pub fn overlap(body: &Body, sh: &ShadowEstimate, light: &LightFit) -> f64 {
    scores(body, sh, std::slice::from_ref(light))[0]
}

/// Each candidate's IoU against the shadow, in parallel, in the candidates' order.
fn scores(body: &Body, sh: &ShadowEstimate, candidates: &[LightFit]) -> Vec<f64> {
    use rayon::prelude::*;
    candidates
        .par_iter()
        .map_init(
            || vec![false; sh.shadow.len()],
            |buf, l| {
                footprint(body, sh, l, buf);
                iou(buf, &sh.shadow, &sh.object, &sh.in_quad)
            },
        )
        .collect()
}

/// The best of `incumbent` and `candidates` (each scored by its shadow's IoU, in parallel),
/// the earliest of equals, so the fit does not depend on the threads.
fn best_of(
    body: &Body,
    sh: &ShadowEstimate,
    candidates: &[LightFit],
    incumbent: LightFit,
) -> LightFit {
    let scored = scores(body, sh, candidates);
    let mut best = incumbent;
    for (l, s) in candidates.iter().zip(scored) {
        if s > best.iou {
            best = LightFit { iou: s, ..*l };
        }
    }
    best
}

#[cfg(test)]
pub(crate) mod tests {
    use super::super::shadow::Grid;
    use super::*;
    use crate::raster::Plane;

    /// A ball's body (a disc mask 80 px across) and a shadow grid of 2 px cells round it.
    pub(crate) fn ball() -> (Body, ShadowEstimate) {
        let mask = Plane::from_fn(480, 320, |x, y| {
            let (dx, dy) = (x as f64 + 0.5 - 200.0, y as f64 + 0.5 - 120.0);
            ((dx * dx + dy * dy).sqrt() < 40.0) as u8 as f32
        });
        let body = Body::from_mask(&mask, super::super::CAMERA_TILT_DEG.to_radians()).unwrap();
        let grid = Grid {
            origin: [0.0, 0.0],
            cell: 2.0,
            width: 240,
            height: 160,
        };
        let n = grid.width * grid.height;
        let object = (0..n)
            .map(|k| {
                let c = grid.centre(k % grid.width, k / grid.width);
                mask.get(c[0] as usize, c[1] as usize) > 0.0
            })
            .collect();
        let sh = ShadowEstimate {
            grid,
            shadow: vec![false; n],
            object,
            in_quad: vec![true; n],
            direction_deg: None,
            lit: 0.6,
            withheld: 0.4,
            warning: None,
        };
        (body, sh)
    }

    /// The tests' light: 20° round, 35° high, at `distance` (body heights).
    pub(crate) fn light_at(distance: f64) -> LightFit {
        LightFit {
            azimuth: 20f64.to_radians(),
            elevation: 35f64.to_radians(),
            iou: 1.0,
            distance,
        }
    }

    /// The straight shadow cell by cell: every cell of each slice's box whose centre lies in
    /// its ellipse (what [`footprint`] fills row by row).
    fn footprint_direct(body: &Body, sh: &ShadowEstimate, light: &LightFit) -> Vec<bool> {
        let g = &sh.grid;
        let mut out = vec![false; g.width * g.height];
        for (c, rx, ry) in slice_discs(body, light) {
            let (i0, i1, j0, j1) = disc_box(g, c, rx, ry);
            for j in j0..j1 {
                for i in i0..i1 {
                    let p = g.centre(i, j);
                    let (dx, dy) = ((p[0] - c[0]) / rx, (p[1] - c[1]) / ry.max(1e-9));
                    if dx * dx + dy * dy <= 1.0 {
                        out[j * g.width + i] = true;
                    }
                }
            }
        }
        out
    }

    #[test]
    fn the_footprint_fills_exactly_the_cells_a_cell_by_cell_scan_finds() {
        let (body, sh) = ball();
        let mut filled = vec![false; sh.shadow.len()];
        let mut cells = 0;
        for az in (0..360).step_by(7) {
            for el in (12..=78).step_by(3) {
                for distance in [f64::INFINITY, 6.0, 2.3, 1.8] {
                    let l = LightFit {
                        azimuth: (az as f64 + 0.37).to_radians(),
                        elevation: (el as f64 + 0.13).to_radians(),
                        iou: 0.0,
                        distance,
                    };
                    footprint(&body, &sh, &l, &mut filled);
                    let direct = footprint_direct(&body, &sh, &l);
                    assert!(filled == direct, "{l:?}");
                    cells += direct.iter().filter(|&&v| v).count();
                }
            }
        }
        // The lights' shadows cover cells, some reaching past the grid's edge.
        assert!(cells > 1_000_000, "{cells}");
    }

    #[test]
    fn a_cut_off_shadows_elevation_is_the_middle_of_those_that_explain_it() {
        let (body, mut sh) = ball();
        let truth = light_at(f64::INFINITY);
        let mut shadow = vec![false; sh.shadow.len()];
        footprint(&body, &sh, &truth, &mut shadow);
        sh.shadow = shadow;
        // The quad ends 50 px from the ball's centre: the shadow's far end is cut off, and
        // every lower light's longer shadow matches as well as the true one.
        for k in 0..sh.in_quad.len() {
            let c = sh.grid.centre(k % sh.grid.width, k / sh.grid.width);
            sh.in_quad[k] = (c[0] - 200.0).hypot(c[1] - 120.0) < 50.0;
        }
        let quad = [[0.0; 2]; 4];
        let fit = fit(&body, &sh, &quad, 0.0);
        let (lo, hi) = ELEVATION_RANGE;
        let n = ((hi - lo) / PLATEAU_STEP_DEG).round() as usize + 1;
        let candidates: Vec<LightFit> = (0..n)
            .map(|k| LightFit {
                elevation: (lo + k as f64 * PLATEAU_STEP_DEG).to_radians(),
                ..fit
            })
            .collect();
        let scored = scores(&body, &sh, &candidates);
        let top = scored.iter().copied().fold(0.0, f64::max);
        let run: Vec<f64> = candidates
            .iter()
            .zip(&scored)
            .filter(|(_, &s)| s >= top - ELEVATION_TOLERANCE)
            .map(|(l, _)| l.elevation.to_degrees())
            .collect();
        let (a, b) = (run[0], run[run.len() - 1]);
        assert!(b - a >= 8.0, "no plateau to test: {a}..{b}");
        let steps = ((b - a) / PLATEAU_STEP_DEG).round() as usize;
        assert_eq!(run.len(), steps + 1, "not one unbroken run: {run:?}");
        let e = fit.elevation.to_degrees();
        assert!(
            (e - 0.5 * (a + b)).abs() <= PLATEAU_STEP_DEG,
            "{e} in {a}..{b}"
        );
        // From either end of the run, the middle.
        for end in [a, b] {
            let k = ((end - lo) / PLATEAU_STEP_DEG).round() as usize;
            let moved = plateau_centre(
                &body,
                &sh,
                LightFit {
                    iou: scored[k],
                    ..candidates[k]
                },
            );
            let e = moved.elevation.to_degrees();
            assert!(
                (e - 0.5 * (a + b)).abs() <= PLATEAU_STEP_DEG,
                "{end}: {e} in {a}..{b}"
            );
        }
    }

    /// The light fitted to `body`'s own straight shadow under `truth`, made `sh`'s shadow.
    fn fit_own_shadow(body: &Body, sh: &mut ShadowEstimate, truth: &LightFit) -> LightFit {
        let mut shadow = vec![false; sh.shadow.len()];
        footprint(body, sh, truth, &mut shadow);
        sh.shadow = shadow;
        fit(body, sh, &[[0.0; 2]; 4], 0.0)
    }

    #[test]
    fn a_near_lights_shadow_is_fitted_near_and_a_parallel_ones_parallel() {
        let (body, mut sh) = ball();
        for distance in [f64::INFINITY, 2.5] {
            let truth = light_at(distance);
            let fit = fit_own_shadow(&body, &mut sh, &truth);
            assert!(fit.iou > 0.9, "{distance}: {fit:?}");
            let de = (fit.elevation - truth.elevation).to_degrees().abs();
            assert!(de < 4.0, "{distance}: {fit:?}");
            if distance.is_finite() {
                assert!((2.0..=3.2).contains(&fit.distance), "{fit:?}");
            } else {
                assert!(fit.distance >= 6.0, "{fit:?}");
            }
        }
    }

    /// A block's body (a box 120 × 80 × 90 px yawed 35°) and a shadow grid of 2 px cells.
    pub(crate) fn block() -> (Body, ShadowEstimate) {
        let t = super::super::CAMERA_TILT_DEG.to_radians();
        let truth = super::super::cuboid::Cuboid {
            centre: [200.0, 0.0],
            yaw: 35f64.to_radians(),
            half: [60.0, 40.0],
            height: 90.0,
        };
        let mask = super::super::cuboid::tests::box_mask(&truth, 200.0, t, 480, 320);
        let body = Body::for_light(&mask, t, super::super::BodyShape::Auto).unwrap();
        assert!(body.cuboid.is_some(), "a box's mask is taken for a block");
        let (_, mut sh) = ball();
        sh.object = (0..sh.shadow.len())
            .map(|k| {
                let c = sh.grid.centre(k % sh.grid.width, k / sh.grid.width);
                mask.get(c[0] as usize, c[1] as usize) > 0.0
            })
            .collect();
        (body, sh)
    }

    /// Whether the floor point `f` (x, depth) lies in the straight shadow of `cub`, cut at
    /// `top`: the ray from it towards the light meets the box (slabs in the box's frame).
    fn shades(cub: &super::super::cuboid::Cuboid, top: f64, f: [f64; 2], to: [f64; 3]) -> bool {
        let (c, s) = (cub.yaw.cos(), cub.yaw.sin());
        let (dx, dd) = (f[0] - cub.centre[0], f[1] - cub.centre[1]);
        let p = [dx * c + dd * s, -dx * s + dd * c, 0.0];
        let d = [to[0] * c + to[1] * s, -to[0] * s + to[1] * c, to[2]];
        let (lo, hi) = (
            [-cub.half[0], -cub.half[1], 0.0],
            [cub.half[0], cub.half[1], top],
        );
        let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
        for k in 0..3 {
            if d[k].abs() < 1e-12 {
                if p[k] < lo[k] || p[k] > hi[k] {
                    return false;
                }
                continue;
            }
            let (a, b) = ((lo[k] - p[k]) / d[k], (hi[k] - p[k]) / d[k]);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
        t0 <= t1
    }

    #[test]
    fn a_blocks_footprint_is_the_shadow_its_rays_cast() {
        let (body, sh) = block();
        let cub = body.cuboid.unwrap();
        let g = &sh.grid;
        let mut filled = vec![false; sh.shadow.len()];
        let mut cells = 0;
        for az in (0..360).step_by(30) {
            for el in [15.0, 35.0, 60.0] {
                for distance in [f64::INFINITY, 3.0, 1.8] {
                    let l = LightFit {
                        azimuth: (az as f64 + 0.37).to_radians(),
                        elevation: f64::to_radians(el),
                        iou: 0.0,
                        distance,
                    };
                    footprint(&body, &sh, &l, &mut filled);
                    let lamp = l.position(&body);
                    let top = lamp.map_or(cub.height, |p| cub.height.min(0.9 * p[2]));
                    let (mut differ, mut shadow) = (0, 0);
                    for j in 0..g.height {
                        for i in 0..g.width {
                            let f = body.image_to_floor(g.centre(i, j));
                            let to = match lamp {
                                None => {
                                    let v = l.ray_direction();
                                    [-v[0], -v[1], -v[2]]
                                }
                                Some(p) => [p[0] - f[0], p[1] - f[1], p[2]],
                            };
                            let direct = shades(&cub, top, f, to);
                            shadow += direct as usize;
                            differ += (direct != filled[j * g.width + i]) as usize;
                        }
                    }
                    // Only cells whose centres lie on the outline may go either way.
                    assert!(shadow > 500, "{l:?}: {shadow}");
                    assert!(differ * 100 <= shadow, "{l:?}: {differ} of {shadow}");
                    cells += shadow;
                }
            }
        }
        assert!(cells > 100_000, "{cells}");
    }

    #[test]
    fn a_blocks_shadow_gives_back_its_light() {
        let (body, mut sh) = block();
        for truth in [light_at(f64::INFINITY), light_at(3.0)] {
            let fit = fit_own_shadow(&body, &mut sh, &truth);
            assert!(fit.iou > 0.9, "{fit:?}");
            let de = (fit.elevation - truth.elevation).to_degrees().abs();
            let da = (fit.azimuth - truth.azimuth).to_degrees().abs();
            assert!(de < 4.0 && da < 4.0, "{truth:?}: {fit:?}");
        }
    }
}
