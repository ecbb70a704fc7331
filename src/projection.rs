//! Projection (paper 3.3): the perspective transform that carries the symmetry map S onto
//! the user's quadrilateral on the receiving surface, giving S'.
//!
//! The map's frame (the object's bounding box grown by a margin, see `pipeline`) is the unit
//! square `(u, v) ∈ [0, 1]²`, u right and v down; its corners top-left, top-right,
//! bottom-right, bottom-left go to the quad's corners in that order (image pixels, x right,
//! y down). Output pixels are sampled at their centres through the inverse homography with
//! bilinear interpolation, and the map fades out over `feather` (a fraction of the frame)
//! inside the quad's edge, because a hard cut looks painted.

use crate::raster::{Plane, Rect};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};

pub type Quad = [[f64; 2]; 4];

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ProjectionParams {
    /// Corners in image pixels: top-left, top-right, bottom-right, bottom-left of the map.
    pub quad: Option<Quad>,
    /// Width of the fade inside the quad's edge, as a fraction of the map's frame.
    pub feather: f64,
    /// Add light on the object's own pixels too (normally the object hides the surface).
    pub on_object: bool,
}

impl Default for ProjectionParams {
    fn default() -> Self {
        ProjectionParams {
            quad: None,
            feather: 0.1,
            on_object: false,
        }
    }
}

impl ProjectionParams {
    pub fn validate(&self) -> Result<()> {
        if !(self.feather.is_finite() && (0.0..=0.5).contains(&self.feather)) {
            return Err(Error::param(
                "projection.feather",
                self.feather,
                "must be in [0, 0.5]",
            ));
        }
        if let Some(q) = &self.quad {
            validate_quad(q)?;
        }
        Ok(())
    }
}

/// A 3×3 projective transform, row-major, acting on column vectors `(x, y, 1)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Homography(pub [f64; 9]);

impl Homography {
    /// The transform taking the unit square's corners (0,0), (1,0), (1,1), (0,1) to `q`
    /// (Heckbert's closed form for square-to-quad).
    pub fn unit_square_to(q: &Quad) -> Result<Homography> {
        validate_quad(q)?;
        let [[x0, y0], [x1, y1], [x2, y2], [x3, y3]] = *q;
        let sx = x0 - x1 + x2 - x3;
        let sy = y0 - y1 + y2 - y3;
        let (a, b, c, d, e, f, g, h);
        if sx.abs() < 1e-12 && sy.abs() < 1e-12 {
            // Affine.
            a = x1 - x0;
            b = x2 - x1;
            c = x0;
            d = y1 - y0;
            e = y2 - y1;
            f = y0;
            g = 0.0;
            h = 0.0;
        } else {
            let dx1 = x1 - x2;
            let dx2 = x3 - x2;
            let dy1 = y1 - y2;
            let dy2 = y3 - y2;
            let den = dx1 * dy2 - dx2 * dy1;
            g = (sx * dy2 - dx2 * sy) / den;
            h = (dx1 * sy - sx * dy1) / den;
            a = x1 - x0 + g * x1;
            b = x3 - x0 + h * x3;
            c = x0;
            d = y1 - y0 + g * y1;
            e = y3 - y0 + h * y3;
            f = y0;
        }
        Ok(Homography([a, b, c, d, e, f, g, h, 1.0]))
    }

    /// Applies the transform; `None` where the point maps to infinity.
    #[inline]
    pub fn apply(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        let m = &self.0;
        let w = m[6] * x + m[7] * y + m[8];
        if w.abs() < 1e-15 {
            return None;
        }
        Some((
            (m[0] * x + m[1] * y + m[2]) / w,
            (m[3] * x + m[4] * y + m[5]) / w,
        ))
    }

    /// The inverse transform (adjugate; the scale is irrelevant for a homography).
    pub fn inverse(&self) -> Homography {
        let [a, b, c, d, e, f, g, h, i] = self.0;
        Homography([
            e * i - f * h,
            c * h - b * i,
            b * f - c * e,
            f * g - d * i,
            a * i - c * g,
            c * d - a * f,
            d * h - e * g,
            b * g - a * h,
            a * e - b * d,
        ])
    }
}

fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// Refuses quads no perspective view of a rectangle can give: non-finite, repeated or
/// collinear corners, self-intersecting (a "bow tie") or concave outlines. Any convex quad,
/// however small, large or far outside the image, is accepted.
pub fn validate_quad(q: &Quad) -> Result<()> {
    if q.iter().flatten().any(|v| !v.is_finite()) {
        return Err(Error::DegenerateQuad(
            "a corner is not a finite number".into(),
        ));
    }
    let scale = q
        .iter()
        .flat_map(|a| q.iter().map(move |b| (a[0] - b[0]).hypot(a[1] - b[1])))
        .fold(0.0f64, f64::max);
    for i in 0..4 {
        for j in i + 1..4 {
            if (q[i][0] - q[j][0]).hypot(q[i][1] - q[j][1]) <= 1e-9 * scale.max(1.0) {
                return Err(Error::DegenerateQuad(format!(
                    "corners {} and {} are the same point",
                    i + 1,
                    j + 1
                )));
            }
        }
    }
    let turns: Vec<f64> = (0..4)
        .map(|i| cross(q[i], q[(i + 1) % 4], q[(i + 2) % 4]))
        .collect();
    let tol = 1e-9 * scale * scale;
    if let Some(i) = turns.iter().position(|t| t.abs() <= tol) {
        return Err(Error::DegenerateQuad(format!(
            "corners {}, {} and {} are collinear",
            i + 1,
            (i + 1) % 4 + 1,
            (i + 2) % 4 + 1
        )));
    }
    let pos = turns.iter().filter(|&&t| t > 0.0).count();
    if pos != 0 && pos != 4 {
        // Either a bow tie (edges cross) or a concave outline.
        let crosses = |a: usize, b: usize, c: usize, d: usize| {
            let (p1, p2, p3, p4) = (q[a], q[b], q[c], q[d]);
            cross(p1, p2, p3).signum() != cross(p1, p2, p4).signum()
                && cross(p3, p4, p1).signum() != cross(p3, p4, p2).signum()
        };
        if crosses(0, 1, 2, 3) || crosses(1, 2, 3, 0) {
            return Err(Error::DegenerateQuad(
                "the outline crosses itself: click the corners in order around the quad \
                 (top-left, top-right, bottom-right, bottom-left)"
                    .into(),
            ));
        }
        return Err(Error::DegenerateQuad(
            "the quad is concave; a perspective view of a flat rectangle is always convex".into(),
        ));
    }
    Ok(())
}

/// A plane placed at `rect` (image pixels) in a larger image: the projected map S'.
#[derive(Clone, Debug, PartialEq)]
pub struct PlacedPlane {
    pub rect: Rect,
    pub plane: Plane,
}

impl PlacedPlane {
    /// Value at image pixel (x, y), zero outside.
    #[inline]
    pub fn at(&self, x: usize, y: usize) -> f32 {
        self.plane
            .get_or_zero(x as i64 - self.rect.x, y as i64 - self.rect.y)
    }
}

/// The feather weight at `(u, v)` of the unit square: smoothstep over `feather` from each
/// edge.
#[inline]
pub fn feather_weight(u: f64, v: f64, feather: f64) -> f64 {
    if feather <= 0.0 {
        return 1.0;
    }
    let e = u.min(1.0 - u).min(v).min(1.0 - v);
    let t = (e / feather).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Warps `map` (its frame is the unit square) onto `quad` in an image of `width × height`.
/// Only the quad's bounding box within the image is computed. Where `object` is given (the
/// mask at image size), S' is multiplied by `1 − mask` so no light lands on the object.
pub fn project(
    map: &Plane,
    quad: &Quad,
    feather: f64,
    object: Option<&Plane>,
    width: usize,
    height: usize,
) -> Result<PlacedPlane> {
    use rayon::prelude::*;
    let h = Homography::unit_square_to(quad)?;
    let inv = h.inverse();
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for c in quad {
        x0 = x0.min(c[0]);
        y0 = y0.min(c[1]);
        x1 = x1.max(c[0]);
        y1 = y1.max(c[1]);
    }
    let bx0 = x0.floor().max(0.0).min(width as f64) as usize;
    let by0 = y0.floor().max(0.0).min(height as f64) as usize;
    let bx1 = x1.ceil().max(0.0).min(width as f64) as usize;
    let by1 = y1.ceil().max(0.0).min(height as f64) as usize;
    let rect = Rect::new(bx0 as i64, by0 as i64, bx1 - bx0, by1 - by0);
    // At most the image's size: the box is clipped to it above.
    let mut out = Plane::try_new("projection", rect.width, rect.height)?;
    let (mw, mh) = (map.width as f32, map.height as f32);
    if rect.width > 0 {
        out.data
            .par_chunks_mut(rect.width)
            .enumerate()
            .for_each(|(j, row)| {
                let y = by0 + j;
                for (i, o) in row.iter_mut().enumerate() {
                    let x = bx0 + i;
                    let Some((u, v)) = inv.apply(x as f64 + 0.5, y as f64 + 0.5) else {
                        continue;
                    };
                    if !(0.0..=1.0).contains(&u) || !(0.0..=1.0).contains(&v) {
                        continue;
                    }
                    let mut s = map.sample_bilinear(u as f32 * mw, v as f32 * mh)
                        * feather_weight(u, v, feather) as f32;
                    if let Some(m) = object {
                        s *= 1.0 - m.get(x, y).clamp(0.0, 1.0);
                    }
                    *o = s;
                }
            });
    }
    Ok(PlacedPlane { rect, plane: out })
}

#[cfg(test)]
mod tests {
    use super::*;

    const Q: Quad = [[10.0, 20.0], [90.0, 25.0], [110.0, 80.0], [0.0, 70.0]];

    #[test]
    fn homography_maps_corners_and_inverts() {
        let h = Homography::unit_square_to(&Q).unwrap();
        for (i, (u, v)) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
            .into_iter()
            .enumerate()
        {
            let (x, y) = h.apply(u, v).unwrap();
            assert!((x - Q[i][0]).abs() < 1e-9 && (y - Q[i][1]).abs() < 1e-9);
        }
        let (x, y) = h.apply(0.3, 0.6).unwrap();
        let (u, v) = h.inverse().apply(x, y).unwrap();
        assert!((u - 0.3).abs() < 1e-9 && (v - 0.6).abs() < 1e-9);
    }

    #[test]
    fn degenerate_quads_are_refused_with_reasons() {
        let repeated = [[0.0, 0.0], [0.0, 0.0], [5.0, 5.0], [0.0, 5.0]];
        let collinear = [[0.0, 0.0], [5.0, 0.0], [10.0, 0.0], [0.0, 5.0]];
        let bowtie = [[0.0, 0.0], [10.0, 0.0], [0.0, 10.0], [10.0, 10.0]];
        let concave = [[0.0, 0.0], [10.0, 0.0], [3.0, 3.0], [0.0, 10.0]];
        let msg = |q: Quad| validate_quad(&q).unwrap_err().to_string();
        assert!(msg(repeated).contains("same point"));
        assert!(msg(collinear).contains("collinear"));
        assert!(msg(bowtie).contains("crosses itself"));
        assert!(msg(concave).contains("concave"));
        // Either winding is fine, and so is a sub-pixel quad.
        let mut rev = Q;
        rev.reverse();
        assert!(validate_quad(&rev).is_ok());
        assert!(validate_quad(&[[0.1, 0.1], [0.4, 0.1], [0.4, 0.3], [0.1, 0.3]]).is_ok());
    }

    #[test]
    fn projection_is_zero_outside_quad_and_respects_object() {
        let map = Plane::filled(16, 16, 1.0);
        let mut object = Plane::new(120, 100);
        object.set(55, 50, 1.0);
        let p = project(&map, &Q, 0.0, Some(&object), 120, 100).unwrap();
        let h = Homography::unit_square_to(&Q).unwrap().inverse();
        for y in 0..100 {
            for x in 0..120 {
                let (u, v) = h.apply(x as f64 + 0.5, y as f64 + 0.5).unwrap();
                let inside = (0.0..=1.0).contains(&u) && (0.0..=1.0).contains(&v);
                let s = p.at(x, y);
                if !inside {
                    assert_eq!(s, 0.0);
                }
            }
        }
        assert_eq!(p.at(55, 50), 0.0);
        assert!(p.at(56, 50) > 0.5);
    }

    #[test]
    fn quad_outside_image_gives_empty_rect() {
        let map = Plane::filled(4, 4, 1.0);
        let q = [
            [-50.0, -50.0],
            [-10.0, -50.0],
            [-10.0, -10.0],
            [-50.0, -10.0],
        ];
        let p = project(&map, &q, 0.1, None, 20, 20).unwrap();
        assert_eq!(p.rect.area(), 0);
    }
}
