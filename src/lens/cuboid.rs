//! A glass block from the silhouette: a box standing on the floor, yawed about the vertical.
//!
//! A body of revolution ([`super::proxy`]) cannot hold a block's flat faces: it turns a
//! cube's hexagon into a spindle whose curved sides gather the light into one compact core,
//! where a real block's parallel faces shift the light of its top face aside as broad,
//! sharp-edged polygons. A box seen by the tilted orthographic camera shows as a hexagon (or
//! a rectangle face on), and its outline fixes its yaw φ, its two sides and its height up to
//! the one symmetry a box has (turned by 90° with its sides swapped). So the box is searched
//! over φ and the share of its width each side takes, each candidate's size set by the
//! silhouette's width and height, and kept only when its hexagon matches the mask closely,
//! as a whole ([`ACCEPT_IOU`]) and at its ends ([`ACCEPT_ENDS`]): a round silhouette, whose
//! best hexagon leaves its arcs out, keeps its body of revolution.

use crate::raster::Plane;
use rayon::prelude::*;

/// The intersection over union of the best box's silhouette with the mask above which the
/// object may be a block: midway between the tune half's cube (0.963; the renders'
/// perspective bends its outline a little) and its closest round object, the tumbler
/// (0.942). The other reference masks fall on the same sides (the held-out and unseen
/// cubes 0.963–0.967, a slab 0.957, the other tumblers 0.942, every other shape 0.90 or
/// less), but a tall, narrow cylinder passes it too (0.98 for one 40 px wide and 120 tall):
/// its sides fill most of its outline, and only its ends tell its rim's ellipse from a
/// box's corners, hence [`ACCEPT_ENDS`].
pub const ACCEPT_IOU: f64 = 0.953;

/// The intersection over union over the silhouette's ends ([`BoxFit::ends`]) above which
/// a silhouette that passes [`ACCEPT_IOU`] is taken for a block: midway between the tune
/// half's cube (0.956) and its tumbler (0.892). Held out and unseen: the cubes 0.956–0.965,
/// the slab 0.941; the tumblers 0.892, the tall cylinder above 0.893, every other shape
/// 0.892 or less.
pub const ACCEPT_ENDS: f64 = 0.92;

/// The side of the coarse raster the candidates' silhouettes are scored on, cells.
const COARSE_SIDE: usize = 64;
/// The side of the fine raster, cells (no finer than a pixel).
const FINE_SIDE: usize = 256;
/// The yaws searched, over [0°, 90°).
const YAW_STEPS: usize = 45;
/// The shares of the width the first side takes, over (0, 1).
const SHARE_STEPS: usize = 20;
/// The top face's foreshortening against the floor's, searched over this range. A
/// perspective camera above the table sees the top face, nearer its own height, flatter
/// than the floor (the references' cubes: about 0.6); 1 is the orthographic camera's.
const TOP_FORESHORTENING: (f64, f64) = (0.3, 1.0);
/// The foreshortenings searched.
const TOP_STEPS: usize = 8;
/// The fine search's steps each side of the coarse best, per coarse step.
const REFINE: i32 = 3;

/// A box: its floor centre (image x, depth measured as the body's floor frame), yaw, half
/// sides and height, in full-resolution image pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cuboid {
    /// The centre's x (image pixels) and depth (floor pixels, 0 at the body's foot).
    pub centre: [f64; 2],
    /// The yaw of the first side from image right, radians.
    pub yaw: f64,
    /// Half the first and the second side.
    pub half: [f64; 2],
    pub height: f64,
}

impl Cuboid {
    /// The box's corners (x, depth, z): the floor's four, then the top's four, each in order
    /// round the box.
    pub fn corners(&self) -> [[f64; 3]; 8] {
        let (c, s) = (self.yaw.cos(), self.yaw.sin());
        let [a, b] = self.half;
        let mut out = [[0.0; 3]; 8];
        for (k, (u, w)) in [(a, b), (-a, b), (-a, -b), (a, -b)].into_iter().enumerate() {
            let x = self.centre[0] + u * c - w * s;
            let d = self.centre[1] + u * s + w * c;
            out[k] = [x, d, 0.0];
            out[k + 4] = [x, d, self.height];
        }
        out
    }

    /// The exact signed distance to the box: negative inside.
    #[inline]
    pub fn sdf(&self, p: [f64; 3]) -> f64 {
        let (c, s) = (self.yaw.cos(), self.yaw.sin());
        let (dx, dd) = (p[0] - self.centre[0], p[1] - self.centre[1]);
        let u = dx * c + dd * s;
        let w = -dx * s + dd * c;
        let h = 0.5 * self.height;
        let q = [
            u.abs() - self.half[0],
            w.abs() - self.half[1],
            (p[2] - h).abs() - h,
        ];
        let outside = q.iter().map(|v| v.max(0.0).powi(2)).sum::<f64>().sqrt();
        outside + q[0].max(q[1]).max(q[2]).min(0.0)
    }

    /// The axis-aligned box that holds it, a pixel's margin all round.
    pub fn bounds(&self) -> [[f64; 3]; 2] {
        let mut b = [[f64::INFINITY; 3], [f64::NEG_INFINITY; 3]];
        for p in self.corners() {
            for k in 0..3 {
                b[0][k] = b[0][k].min(p[k] - 1.0);
                b[1][k] = b[1][k].max(p[k] + 1.0);
            }
        }
        b
    }

    /// The radius of the vertical cylinder about its centre that holds it.
    pub fn circumradius(&self) -> f64 {
        self.half[0].hypot(self.half[1])
    }
}

/// A box found for a silhouette.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxFit {
    pub cuboid: Cuboid,
    /// The image row of its floor centre (the body's foot).
    pub foot_y: f64,
    /// Intersection over union of its silhouette with the mask.
    pub score: f64,
    /// The same over the silhouette's ends only: the rows of its top face and of its floor
    /// corners.
    pub ends: f64,
}

impl BoxFit {
    /// Whether the silhouette is taken for a block's ([`ACCEPT_IOU`], [`ACCEPT_ENDS`]).
    pub fn is_block(&self) -> bool {
        self.score >= ACCEPT_IOU && self.ends >= ACCEPT_ENDS
    }
}

/// The box whose silhouette under a camera tilted down by `tilt` best matches `mask` (its
/// pixels over 0); `None` for an empty mask or one no box fits in. A coarse search over
/// the yaw, the sides' shares of the width and the top face's foreshortening, then a fine
/// one around the best on a finer raster.
pub fn fit(mask: &Plane, tilt: f64) -> Option<BoxFit> {
    let b = crate::raster::bounding_box(mask, 0.0)?;
    let (x0, y0) = (b.x as usize, b.y as usize);
    let (x1, y1) = (x0 + b.width, y0 + b.height);
    let frame = Frame {
        x0: x0 as f64,
        y0: y0 as f64,
        half_w: 0.5 * (x1 - x0) as f64,
        span: (y1 - y0) as f64,
        ct: tilt.cos(),
        st: tilt.sin(),
    };
    let coarse = Raster::of(mask, [x0, x1, y0, y1], COARSE_SIDE);
    let yaw_step = std::f64::consts::FRAC_PI_2 / YAW_STEPS as f64;
    let share_step = 1.0 / SHARE_STEPS as f64;
    let top_step = (TOP_FORESHORTENING.1 - TOP_FORESHORTENING.0) / (TOP_STEPS - 1) as f64;
    // The best of one yaw's candidates; the yaws are scored in parallel.
    let best_of = |yaw: f64, shares: &[f64], tops: &[f64], r: &Raster| {
        let mut best: Option<Candidate> = None;
        for &rho in shares {
            for &top in tops {
                if let Some(c) = frame.candidate(yaw, rho, top, r) {
                    if best.as_ref().is_none_or(|b| c.score > b.score) {
                        best = Some(c);
                    }
                }
            }
        }
        best
    };
    let pick = |a: Option<Candidate>, b: Option<Candidate>| match (a, b) {
        (Some(a), Some(b)) => Some(if b.score > a.score { b } else { a }),
        (a, b) => a.or(b),
    };
    let shares: Vec<f64> = (1..SHARE_STEPS).map(|i| i as f64 * share_step).collect();
    let tops: Vec<f64> = (0..TOP_STEPS)
        .map(|i| TOP_FORESHORTENING.0 + i as f64 * top_step)
        .collect();
    let c = (0..YAW_STEPS)
        .into_par_iter()
        .map(|i| best_of(i as f64 * yaw_step, &shares, &tops, &coarse))
        .reduce(|| None, pick)?;
    let fine = Raster::of(mask, [x0, x1, y0, y1], FINE_SIDE);
    let k = REFINE as f64;
    let around = |centre: f64, step: f64| -> Vec<f64> {
        (-REFINE..=REFINE)
            .map(|i| centre + i as f64 * step / k)
            .collect()
    };
    let shares: Vec<f64> = around(c.rho, share_step)
        .into_iter()
        .filter(|r| *r > 0.0 && *r < 1.0)
        .collect();
    let tops: Vec<f64> = around(c.top, top_step)
        .into_iter()
        .filter(|t| *t > 0.0)
        .collect();
    // The width's formula holds for yaws in [0°, 90°]; past either end lies the same box
    // turned by 90°, which the coarse search would have found instead.
    let best = around(c.yaw, yaw_step)
        .into_iter()
        .filter(|y| (0.0..=std::f64::consts::FRAC_PI_2).contains(y))
        .collect::<Vec<_>>()
        .into_par_iter()
        .map(|yaw| best_of(yaw, &shares, &tops, &fine))
        .reduce(|| None, pick);
    let c = best?;
    // The ends, where a box shows its top face and its floor corners and a turned body the
    // ellipses of its rim and base.
    let (yaw_s, yaw_c) = c.yaw.sin_cos();
    let e = c.cuboid.half[0] * yaw_s + c.cuboid.half[1] * yaw_c;
    let (top_band, bottom_band) = (2.0 * e * frame.st * c.top, 2.0 * e * frame.st);
    let (ya, yb) = (frame.y0, frame.y0 + frame.span);
    let mut poly = Vec::with_capacity(8);
    silhouette(&c.cuboid, c.foot_y, frame.st, frame.ct, c.top, &mut poly);
    let ends = fine.iou_where(&poly, |y| y <= ya + top_band || y >= yb - bottom_band);
    Some(BoxFit {
        cuboid: c.cuboid,
        foot_y: c.foot_y,
        score: c.score,
        ends,
    })
}

/// The mask's box and the camera, which set a candidate's size from its shape.
struct Frame {
    x0: f64,
    y0: f64,
    half_w: f64,
    span: f64,
    ct: f64,
    st: f64,
}

/// One box tried, and how well its silhouette matched.
struct Candidate {
    score: f64,
    yaw: f64,
    rho: f64,
    top: f64,
    cuboid: Cuboid,
    foot_y: f64,
}

impl Frame {
    /// The box of yaw `yaw` whose first side takes the share `rho` of its width and whose
    /// top face shows `top` times as foreshortened as its floor, sized to the mask's box,
    /// scored on `r`; `None` where no such box fits in the mask's height.
    fn candidate(&self, yaw: f64, rho: f64, top: f64, r: &Raster) -> Option<Candidate> {
        let (c, s) = (yaw.cos(), yaw.sin());
        // Sides a = ρ k, b = (1 − ρ) k whose width a cos φ + b sin φ is the mask's.
        let k = self.half_w / (rho * c + (1.0 - rho) * s);
        let (a, b) = (rho * k, (1.0 - rho) * k);
        // The depth's half-extent e: the mask's height is e (sin t + top · sin t) + h cos t.
        let e = a * s + b * c;
        let height = (self.span - e * self.st * (1.0 + top)) / self.ct;
        if height <= 0.0 || !height.is_finite() {
            return None;
        }
        // The floor centre's image row: the lowest corner lies at the mask's bottom.
        let foot_y = self.y0 + self.span - e * self.st;
        let cuboid = Cuboid {
            centre: [self.x0 + self.half_w, 0.0],
            yaw,
            half: [a, b],
            height,
        };
        let mut poly = Vec::with_capacity(8);
        silhouette(&cuboid, foot_y, self.st, self.ct, top, &mut poly);
        Some(Candidate {
            score: r.iou(&poly),
            yaw,
            rho,
            top,
            cuboid,
            foot_y,
        })
    }
}

/// The mask sampled on a raster over its box (a cell is in when its centre's pixel is).
struct Raster {
    origin: [f64; 2],
    cell: f64,
    width: usize,
    height: usize,
    inside: Vec<bool>,
}

impl Raster {
    fn of(mask: &Plane, [x0, x1, y0, y1]: [usize; 4], side: usize) -> Raster {
        let cell = ((x1 - x0).max(y1 - y0) as f64 / side as f64).max(1.0);
        let width = ((x1 - x0) as f64 / cell).ceil() as usize;
        let height = ((y1 - y0) as f64 / cell).ceil() as usize;
        let origin = [x0 as f64, y0 as f64];
        let inside = (0..width * height)
            .map(|k| {
                let x = origin[0] + ((k % width) as f64 + 0.5) * cell;
                let y = origin[1] + ((k / width) as f64 + 0.5) * cell;
                let (xi, yi) = (
                    (x as usize).min(mask.width - 1),
                    (y as usize).min(mask.height - 1),
                );
                mask.data[yi * mask.width + xi] > 0.0
            })
            .collect();
        Raster {
            origin,
            cell,
            width,
            height,
            inside,
        }
    }

    /// Intersection over union of the convex polygon `poly` with the raster's cells.
    fn iou(&self, poly: &[[f64; 2]]) -> f64 {
        self.iou_where(poly, |_| true)
    }

    /// [`Raster::iou`] over the rows whose centre's image y `rows` keeps.
    fn iou_where(&self, poly: &[[f64; 2]], rows: impl Fn(f64) -> bool) -> f64 {
        let (mut inter, mut union) = (0usize, 0usize);
        for j in 0..self.height {
            let y = self.origin[1] + (j as f64 + 0.5) * self.cell;
            if !rows(y) {
                continue;
            }
            let span = row_span(poly, y);
            let row = &self.inside[j * self.width..(j + 1) * self.width];
            for (i, &b) in row.iter().enumerate() {
                let x = self.origin[0] + (i as f64 + 0.5) * self.cell;
                let a = span.is_some_and(|(lo, hi)| x >= lo && x <= hi);
                inter += (a & b) as usize;
                union += (a | b) as usize;
            }
        }
        if union == 0 {
            0.0
        } else {
            inter as f64 / union as f64
        }
    }
}

/// The box's silhouette in the image: the convex hull of its corners, in order round it.
fn silhouette(cub: &Cuboid, foot_y: f64, st: f64, ct: f64, top: f64, out: &mut Vec<[f64; 2]>) {
    let pts: Vec<[f64; 2]> = cub
        .corners()
        .iter()
        .map(|p| {
            let s = if p[2] > 0.0 { st * top } else { st };
            [p[0], foot_y - p[1] * s - p[2] * ct]
        })
        .collect();
    convex_hull(&pts, out);
}

/// The convex hull of `pts` (Andrew's monotone chain), into `out`.
pub(crate) fn convex_hull(pts: &[[f64; 2]], out: &mut Vec<[f64; 2]>) {
    let mut p: Vec<[f64; 2]> = pts.to_vec();
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    out.clear();
    // The lower chain left to right, then the upper one back, each without its last point.
    for pass in 0..2 {
        let start = out.len();
        for k in 0..p.len() {
            let q = if pass == 0 { p[k] } else { p[p.len() - 1 - k] };
            while out.len() >= start + 2 && cross(out[out.len() - 2], out[out.len() - 1], q) <= 0.0
            {
                out.pop();
            }
            out.push(q);
        }
        out.pop();
    }
}

/// The span `[lo, hi]` of x where the convex polygon `poly` crosses the line y, if any.
pub(crate) fn row_span(poly: &[[f64; 2]], y: f64) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let n = poly.len();
    for k in 0..n {
        let (p, q) = (poly[k], poly[(k + 1) % n]);
        let (ya, yb) = (p[1].min(q[1]), p[1].max(q[1]));
        if y < ya || y > yb {
            continue;
        }
        // A horizontal edge holds the whole of its span; any other crosses y once.
        let (a, b) = if (q[1] - p[1]).abs() < 1e-12 {
            (p[0].min(q[0]), p[0].max(q[0]))
        } else {
            let x = p[0] + (y - p[1]) / (q[1] - p[1]) * (q[0] - p[0]);
            (x, x)
        };
        lo = lo.min(a);
        hi = hi.max(b);
    }
    (lo <= hi).then_some((lo, hi))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The mask of `cub` (its floor centre on row `foot_y`) under a camera tilted by `t`.
    pub(crate) fn box_mask(cub: &Cuboid, foot_y: f64, t: f64, w: usize, h: usize) -> Plane {
        let mut poly = Vec::new();
        silhouette(cub, foot_y, t.sin(), t.cos(), 1.0, &mut poly);
        Plane::from_fn(w, h, |x, y| {
            row_span(&poly, y as f64 + 0.5)
                .is_some_and(|(lo, hi)| (x as f64 + 0.5) >= lo && (x as f64 + 0.5) <= hi)
                as u8 as f32
        })
    }

    #[test]
    fn a_boxs_silhouette_gives_back_the_box() {
        let t = 30f64.to_radians();
        let truth = Cuboid {
            centre: [150.0, 0.0],
            yaw: 35f64.to_radians(),
            half: [60.0, 40.0],
            height: 90.0,
        };
        let mask = box_mask(&truth, 220.0, t, 300, 260);
        let f = fit(&mask, t).unwrap();
        assert!(f.is_block(), "a box's mask is taken for a box: {f:?}");
        let (got, foot_y) = (f.cuboid, f.foot_y);
        // The box turned by 90° with its sides swapped is the same box.
        let (yaw, half) = if (got.yaw - truth.yaw).abs() < 0.3 {
            (got.yaw, got.half)
        } else {
            (
                got.yaw + std::f64::consts::FRAC_PI_2,
                [got.half[1], got.half[0]],
            )
        };
        assert!((yaw - truth.yaw).abs() < 3f64.to_radians(), "{got:?}");
        assert!(
            (half[0] - 60.0).abs() < 4.0 && (half[1] - 40.0).abs() < 4.0,
            "{got:?}"
        );
        assert!((got.height - 90.0).abs() < 4.0, "{got:?}");
        assert!((foot_y - 220.0).abs() < 3.0, "{foot_y}");
        assert!((got.centre[0] - 150.0).abs() < 1.0);
    }

    #[test]
    fn a_disc_and_a_tall_cylinder_are_not_boxes() {
        let mask = Plane::from_fn(200, 200, |x, y| {
            let (dx, dy) = (x as f64 + 0.5 - 100.0, y as f64 + 0.5 - 100.0);
            ((dx * dx + dy * dy).sqrt() < 70.0) as u8 as f32
        });
        let f = fit(&mask, 30f64.to_radians()).unwrap();
        assert!(!f.is_block(), "{f:?}");
        // A tall, narrow cylinder: its outline is nearly all sides, and only its ends
        // tell its rim's ellipses from a box's corners.
        let t = 30f64.to_radians();
        let b = 20.0 * t.sin();
        let tall = Plane::from_fn(120, 200, |x, y| {
            let (dx, fy) = ((x as f64 + 0.5 - 60.0) / 20.0, y as f64 + 0.5);
            let cap = |c: f64| dx * dx + ((fy - c) / b).powi(2) < 1.0;
            ((dx.abs() < 1.0 && (20.0..160.0).contains(&fy)) || cap(20.0) || cap(160.0)) as u8
                as f32
        });
        let f = fit(&tall, t).unwrap();
        assert!(f.score >= ACCEPT_IOU && !f.is_block(), "{f:?}");
    }

    #[test]
    fn degenerate_masks_give_no_box_or_a_finite_one() {
        let t = 30f64.to_radians();
        let one = |w: usize, h: usize, f: &dyn Fn(usize, usize) -> bool| {
            Plane::from_fn(w, h, |x, y| f(x, y) as u8 as f32)
        };
        assert!(fit(&Plane::new(50, 40), t).is_none(), "empty");
        for mask in [
            one(50, 40, &|x, y| x == 20 && y == 10),
            one(50, 40, &|_, y| y == 10),
            one(50, 40, &|x, _| x == 20),
            one(50, 40, &|_, _| true),
            one(1, 1, &|_, _| true),
        ] {
            if let Some(f) = fit(&mask, t) {
                let c = f.cuboid;
                assert!(
                    f.score.is_finite()
                        && c.height > 0.0
                        && c.half.iter().all(|v| v.is_finite() && *v > 0.0)
                        && f.foot_y.is_finite(),
                    "{f:?}"
                );
            }
        }
    }

    #[test]
    fn the_distance_is_exact_inside_and_out() {
        let cub = Cuboid {
            centre: [10.0, 5.0],
            yaw: 0.5,
            half: [4.0, 2.0],
            height: 6.0,
        };
        assert!((cub.sdf([10.0, 5.0, 3.0]) + 2.0).abs() < 1e-12);
        assert!((cub.sdf([10.0, 5.0, 9.0]) - 3.0).abs() < 1e-12);
        // Every corner lies on the surface.
        for p in cub.corners() {
            assert!(cub.sdf(p).abs() < 1e-9, "{p:?}");
        }
    }
}
