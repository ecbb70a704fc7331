//! The view through the body: each pixel's view ray traced through the glass body the
//! focused light uses ([`crate::lens::proxy::Body`], a solid of revolution from the
//! silhouette, or the box of a block's, standing on the floor), refracted in and out (Snell,
//! Fresnel, total internal reflection), to where it meets the floor behind the object, or,
//! leaving upwards, to the far background above it.
//!
//! A glass body is a thick lens: a bottle or a tumbler shows the floor behind it inverted and
//! squeezed from side to side, gathered from a strip wider than itself; a sphere shows it
//! upside down; the rays trapped by total internal reflection show dark bands. How far
//! behind the object the floor lies grows with the height of the pixel above the floor, so
//! the same body magnifies near its foot and inverts higher up. The camera is the lens
//! module's: orthographic, tilted down by [`crate::lens::CAMERA_TILT_DEG`].

use crate::error::try_vec;
use crate::lens::proxy::Body;
use crate::lens::trace;
use crate::raster::Plane;
use crate::Result;

const STAGE: &str = "glass";

/// What one pixel sees through the glass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// The point of the region's grid (pixel centres at `i + 0.5`) whose background shows
    /// through.
    pub at: [f32; 2],
    /// The share of that background's light that comes through both surfaces (0 for a ray
    /// trapped inside).
    pub transmitted: f32,
    /// The front surface's Fresnel reflectance.
    pub reflected: f32,
}

/// The view through the body for every pixel of the frame (`fw × fh`, at `margin` pixels
/// inside the region of `coverage`): `None` where the mask is empty. Pixels outside the
/// mask, and view rays that miss the body, look straight through.
pub fn trace_view(
    coverage: &Plane,
    margin: usize,
    fw: usize,
    fh: usize,
    ior: f64,
    pose: Pose,
) -> Result<Option<Vec<View>>> {
    let Some(body) = pose.traced_body(coverage) else {
        return Ok(None);
    };
    trace_through(&body, coverage, margin, fw, fh, ior).map(Some)
}

/// [`trace_view`] through a body already made ([`Pose::traced_body`]): the body depends on
/// the mask and the pose only, the view on the index too.
pub fn trace_through(
    body: &Body,
    coverage: &Plane,
    margin: usize,
    fw: usize,
    fh: usize,
    ior: f64,
) -> Result<Vec<View>> {
    let covered = coverage.data.iter().filter(|c| **c > 0.0).count();
    trace_body_every(body, coverage, margin, fw, fh, ior, view_step(covered))
}

/// How the body stands before the camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// The camera's downward tilt, radians.
    pub tilt: f64,
    /// The body lies on the floor (a ring, [`super::opening`]): the lowest body the
    /// silhouette allows ([`Body::fitted`]), not the standing one the focused light's
    /// silhouette gives, one slice per row or a block's box ([`Body::for_light`]).
    pub lying: bool,
    /// A standing body's shape, the focused look's `lens.shape`: the object is one glass,
    /// so the view through it and the light through it go through the same body.
    pub shape: crate::lens::BodyShape,
}

impl Pose {
    /// The body of `coverage` in this pose.
    pub fn body(&self, coverage: &Plane) -> Option<Body> {
        if self.lying {
            Body::fitted(coverage, self.tilt)
        } else {
            Body::for_light(coverage, self.tilt, self.shape)
        }
    }

    /// [`Pose::body`] made ready for the view ([`Body::smoothed`]): a body of revolution's
    /// profile resampled as the focused light's is ([`crate::lens::PROFILE_UPSAMPLE`]) and
    /// smoothed over 3 of its samples, so that neither the silhouette's staircase nor the
    /// profile's facets show as bands through the glass.
    pub fn traced_body(&self, coverage: &Plane) -> Option<Body> {
        Some(
            self.body(coverage)?
                .smoothed(crate::lens::PROFILE_UPSAMPLE, 3.0),
        )
    }
}

/// [`trace_view`] with the rays traced every `step` pixels and interpolated between.
pub fn trace_view_every(
    coverage: &Plane,
    margin: usize,
    fw: usize,
    fh: usize,
    ior: f64,
    pose: Pose,
    step: usize,
) -> Result<Option<Vec<View>>> {
    let Some(body) = pose.traced_body(coverage) else {
        return Ok(None);
    };
    trace_body_every(&body, coverage, margin, fw, fh, ior, step).map(Some)
}

/// [`trace_through`] every `step` pixels, interpolated between.
fn trace_body_every(
    body: &Body,
    coverage: &Plane,
    margin: usize,
    fw: usize,
    fh: usize,
    ior: f64,
    step: usize,
) -> Result<Vec<View>> {
    let step = step.max(1);
    let (ct, st) = (body.cos_t, body.sin_t);
    let v = [0.0, ct, -st];
    let front = -(2.0 * body.max_radius + body.height + 10.0);
    let limit = 4.0 * (body.height + 2.0 * body.max_radius + 10.0);
    let far = 2.0 * (body.height + 2.0 * body.max_radius);
    let eps = 0.01;
    let image_y = |p: [f64; 3]| body.foot[1] - p[1] * st - p[2] * ct;
    let (rw, rh) = (coverage.width as i64, coverage.height as i64);
    // The view at region pixel (x, y), which may lie outside the region.
    let one = |x: i64, y: i64| -> View {
        let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
        let mut o = View {
            at: [px as f32, py as f32],
            transmitted: 1.0,
            reflected: 0.0,
        };
        let inside = x >= 0 && y >= 0 && x < rw && y < rh;
        if !inside || coverage.data[(y * rw + x) as usize] <= 0.0 || ior == 1.0 {
            return o;
        }
        let z = (body.foot[1] - py - front * st) / ct;
        let Some(p) = trace::entry(body, [px, front, z], v, eps) else {
            return o;
        };
        let Some((inside, t_in)) = trace::enter(body, p, v, ior) else {
            return o;
        };
        o.reflected = (1.0 - t_in) as f32;
        let Some((q, d, w)) = trace::leave(body, p, inside, t_in, ior, eps, limit) else {
            o.transmitted = 0.0;
            return o;
        };
        o.transmitted = w as f32;
        let seen = if d[2] < -1e-9 {
            let s = -q[2].max(0.0) / d[2];
            [q[0] + d[0] * s, q[1] + d[1] * s, 0.0]
        } else {
            [q[0] + d[0] * far, q[1] + d[1] * far, q[2] + d[2] * far]
        };
        o.at = [seen[0] as f32, image_y(seen) as f32];
        o
    };
    let m = margin as i64;
    let mut out = try_vec(STAGE, fw * fh, one(-1, -1))?;
    use rayon::prelude::*;
    if step == 1 {
        out.par_chunks_mut(fw).enumerate().for_each(|(y, row)| {
            for (x, o) in row.iter_mut().enumerate() {
                *o = one(x as i64 + m, y as i64 + m);
            }
        });
        return Ok(out);
    }
    // Traced on a grid of `step` pixels and interpolated between its nodes: the view moves
    // smoothly over a turned body, and the export's cost stays bounded.
    let (nw, nh) = (fw.div_ceil(step) + 1, fh.div_ceil(step) + 1);
    let mut nodes = try_vec(STAGE, nw * nh, one(-1, -1))?;
    nodes.par_chunks_mut(nw).enumerate().for_each(|(j, row)| {
        for (i, o) in row.iter_mut().enumerate() {
            *o = one((i * step) as i64 + m, (j * step) as i64 + m);
        }
    });
    out.par_chunks_mut(fw).enumerate().for_each(|(y, row)| {
        let (j, fy) = (y / step, (y % step) as f32 / step as f32);
        for (x, o) in row.iter_mut().enumerate() {
            let (i, fx) = (x / step, (x % step) as f32 / step as f32);
            let at = |a: usize, b: usize| nodes[b * nw + a];
            let (n00, n10, n01, n11) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
            let mix = |f: &dyn Fn(&View) -> f32| {
                (f(&n00) * (1.0 - fx) + f(&n10) * fx) * (1.0 - fy)
                    + (f(&n01) * (1.0 - fx) + f(&n11) * fx) * fy
            };
            *o = View {
                at: [mix(&|v| v.at[0]), mix(&|v| v.at[1])],
                transmitted: mix(&|v| v.transmitted),
                reflected: mix(&|v| v.reflected),
            };
        }
    });
    Ok(out)
}

/// View rays traced per image, at most: past it the view is traced on a coarser grid and
/// interpolated ([`view_step`]). 2¹⁶ rays take about a tenth of a second on two cores.
pub const MAX_VIEW_RAYS: usize = 1 << 16;

/// The grid step (pixels) that keeps the rays over `covered` pixels within
/// [`MAX_VIEW_RAYS`].
pub fn view_step(covered: usize) -> usize {
    ((covered as f64 / MAX_VIEW_RAYS as f64).sqrt().ceil() as usize).max(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    const STANDING: Pose = Pose {
        tilt: 0.5,
        lying: false,
        shape: crate::lens::BodyShape::Auto,
    };

    /// A tall solid cylinder's silhouette on a 120 × 160 grid, seen from STANDING's tilt: its
    /// sides and its caps' ellipses (a plain rectangle would be a box seen face on, and
    /// taken for a block).
    fn cylinder() -> Plane {
        let b = 20.0 * STANDING.tilt.sin();
        Plane::from_fn(120, 160, |x, y| {
            let (dx, fy) = ((x as f64 + 0.5 - 60.0) / 20.0, y as f64 + 0.5);
            let cap = |c: f64| dx * dx + ((fy - c) / b).powi(2) < 1.0;
            ((dx.abs() < 1.0 && (20.0..140.0).contains(&fy)) || cap(20.0) || cap(140.0)) as u8
                as f32
        })
    }

    #[test]
    fn index_one_looks_straight_and_glass_inverts_a_cylinder_from_side_to_side() {
        let c = cylinder();
        let straight = trace_view(&c, 0, 120, 160, 1.0, STANDING).unwrap().unwrap();
        assert!(straight
            .iter()
            .enumerate()
            .all(|(i, v)| v.at == [(i % 120) as f32 + 0.5, (i / 120) as f32 + 0.5]));
        let glass = trace_view(&c, 0, 120, 160, 1.5, STANDING).unwrap().unwrap();
        // Halfway up, left of the axis, the floor behind shows from right of it, and from
        // further out than the pixel itself (squeezed): a thick lens past its focus.
        let v = glass[60 * 120 + 50];
        assert!(v.at[0] > 62.0, "{:?}", v.at);
        assert!(v.transmitted > 0.8 && v.transmitted < 1.0 && v.reflected < 0.1);
        // Outside the mask: straight.
        assert_eq!(glass[60 * 120 + 10].at, [10.5, 60.5]);
        // Traced every 3 pixels and interpolated: close to every pixel's own ray away from
        // the silhouette's and the caps' edges.
        let coarse = trace_view_every(&c, 0, 120, 160, 1.5, STANDING, 3)
            .unwrap()
            .unwrap();
        let mut worst = 0f32;
        for y in 40..120 {
            for x in 46..74 {
                let (a, b) = (glass[y * 120 + x], coarse[y * 120 + x]);
                worst = worst.max((a.at[0] - b.at[0]).abs().max((a.at[1] - b.at[1]).abs()));
            }
        }
        assert!(worst < 2.0, "{worst}");
        assert_eq!(view_step(1000), 1);
        assert_eq!(view_step(4 * MAX_VIEW_RAYS), 2);
    }

    #[test]
    fn a_lying_body_traces_any_mask_without_failing_and_bends_less_than_a_standing_one() {
        let lying = Pose {
            lying: true,
            ..STANDING
        };
        // One pixel, one row, one column, the whole region.
        for (w, h, f) in [
            (
                9usize,
                9usize,
                &(|x: usize, y: usize| x == 4 && y == 4) as &dyn Fn(usize, usize) -> bool,
            ),
            (40, 20, &|_, y| y == 10),
            (20, 40, &|x, _| x == 10),
            (16, 16, &|_, _| true),
        ] {
            let m = Plane::from_fn(w, h, |x, y| f(x, y) as u8 as f32);
            let v = trace_view(&m, 0, w, h, 1.5, lying).unwrap();
            assert!(v.is_some_and(|v| v.iter().all(|o| o.at.iter().all(|c| c.is_finite()))));
        }
        // A wide, low ellipse (a ring's outline): lying, the floor seen through its middle
        // moves less than through the tall body one slice per row makes of it.
        let ring = Plane::from_fn(200, 100, |x, y| {
            let (dx, dy) = (
                (x as f64 + 0.5 - 100.0) / 90.0,
                (y as f64 + 0.5 - 50.0) / 40.0,
            );
            (dx * dx + dy * dy < 1.0) as u8 as f32
        });
        let shift = |pose: Pose| {
            let v = trace_view(&ring, 0, 200, 100, 1.5, pose).unwrap().unwrap();
            let o = v[50 * 200 + 100];
            ((o.at[0] - 100.5).powi(2) + (o.at[1] - 50.5).powi(2)).sqrt()
        };
        assert!(
            shift(lying) < shift(STANDING),
            "{} {}",
            shift(lying),
            shift(STANDING)
        );
    }
}
