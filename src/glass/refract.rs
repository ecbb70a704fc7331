//! The background seen through the body: each pixel looks along the view ray refracted at
//! the front surface (Snell) and carried through the body's thickness there, so the lookup
//! moves by `refraction · thickness · r_xy / |r_z|`. The surface's normal and thickness come
//! from the recovered depth `D` (paper 3.1, "dark is deep"): the front surface's height is
//! `D · thickness · width`, the ray's path inside twice that (front to back of a body as
//! deep as it is high). An index of 1 leaves the ray straight, and where `D` is small (thin
//! parts, the silhouette) the lookup barely moves.

use super::{Background, GlassParams};
use crate::error::try_vec;
use crate::raster::Plane;
use crate::Result;

const STAGE: &str = "glass";

/// The front surface's unit normals (x right, y down, z towards the viewer) for a height of
/// `relief` pipe pixels per unit of depth (central differences, one-sided at the frame's
/// border).
pub fn normals(depth: &Plane, relief: f64) -> Result<Vec<[f32; 3]>> {
    let (w, h) = (depth.width, depth.height);
    let mut n = try_vec(STAGE, w * h, [0f32, 0.0, 1.0])?;
    let k = relief as f32;
    for y in 0..h {
        for x in 0..w {
            let at = |xx: usize, yy: usize| depth.data[yy * w + xx];
            let (x0, x1) = (x.saturating_sub(1), (x + 1).min(w - 1));
            let (y0, y1) = (y.saturating_sub(1), (y + 1).min(h - 1));
            let gx = if x1 > x0 {
                (at(x1, y) - at(x0, y)) / (x1 - x0) as f32
            } else {
                0.0
            };
            let gy = if y1 > y0 {
                (at(x, y1) - at(x, y0)) / (y1 - y0) as f32
            } else {
                0.0
            };
            let v = [-k * gx, -k * gy, 1.0];
            let len = (v[0] * v[0] + v[1] * v[1] + 1.0).sqrt();
            n[y * w + x] = [v[0] / len, v[1] / len, 1.0 / len];
        }
    }
    Ok(n)
}

/// The view ray `(0, 0, −1)` refracted into a medium of index `ior` at a surface of normal
/// `n` (facing the viewer): its direction inside.
pub fn refract_view(n: [f32; 3], ior: f64) -> [f32; 3] {
    let eta = 1.0 / ior as f32;
    let cos_i = n[2].clamp(0.0, 1.0);
    let k = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
    // Entering a denser medium never reflects totally (k ≥ 1 − η² > 0).
    let a = eta * cos_i - k.max(0.0).sqrt();
    [a * n[0], a * n[1], -eta + a * n[2]]
}

/// The lookup offset (pipe pixels) at a pixel of depth `d` and normal `n`, for a body
/// `width` pipe pixels wide.
pub fn offset(n: [f32; 3], d: f32, width: f64, ior: f64, p: &GlassParams) -> [f32; 2] {
    if ior == 1.0 || d <= 0.0 || p.refraction == 0.0 {
        return [0.0, 0.0];
    }
    let r = refract_view(n, ior);
    let path = (2.0 * p.thickness * width) as f32 * d;
    let s = p.refraction as f32 * path / r[2].abs().max(0.05);
    [s * r[0], s * r[1]]
}

/// What each frame pixel sees through the body: `seen` (the region's background, possibly
/// frosted) sampled bilinearly at the refracted lookup, clamped to the region.
pub fn refracted(
    seen: &[[f32; 3]],
    bg: &Background,
    depth: &Plane,
    normals: &[[f32; 3]],
    width: f64,
    ior: f64,
    p: &GlassParams,
) -> Result<Vec<[f32; 3]>> {
    let (fw, fh) = (depth.width, depth.height);
    let mut out = try_vec(STAGE, fw * fh, [0f32; 3])?;
    let m = bg.margin;
    for y in 0..fh {
        for x in 0..fw {
            let i = y * fw + x;
            let [dx, dy] = offset(normals[i], depth.data[i], width, ior, p);
            let (rx, ry) = (x + m, y + m);
            out[i] = if dx == 0.0 && dy == 0.0 {
                seen[ry * bg.width + rx]
            } else {
                bilinear(seen, bg.width, bg.height, rx as f32 + dx, ry as f32 + dy)
            };
        }
    }
    Ok(out)
}

/// Bilinear sample of a colour grid at (x, y), clamped to its edges.
pub fn bilinear(v: &[[f32; 3]], w: usize, h: usize, x: f32, y: f32) -> [f32; 3] {
    let x = x.clamp(0.0, (w - 1) as f32);
    let y = y.clamp(0.0, (h - 1) as f32);
    let (x0, y0) = (x.floor() as usize, y.floor() as usize);
    let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
    let (fx, fy) = (x - x0 as f32, y - y0 as f32);
    let mut o = [0f32; 3];
    for (c, oc) in o.iter_mut().enumerate() {
        let a = v[y0 * w + x0][c] * (1.0 - fx) + v[y0 * w + x1][c] * fx;
        let b = v[y1 * w + x0][c] * (1.0 - fx) + v[y1 * w + x1][c] * fx;
        *oc = a * (1.0 - fy) + b * fy;
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn snell_holds_and_index_one_goes_straight() {
        let n = [0.6f32, 0.0, 0.8];
        let r = refract_view(n, 1.5);
        let len = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
        assert!((len - 1.0).abs() < 1e-5);
        // sin θi = 0.6, sin θt = |r × n| = 0.4.
        let cross = (r[1] * n[2] - r[2] * n[1]).hypot(r[2] * n[0] - r[0] * n[2]);
        assert!((cross - 0.4).abs() < 1e-5, "{cross}");
        let s = refract_view(n, 1.0);
        assert!(s[0].abs() < 1e-6 && (s[2] + 1.0).abs() < 1e-6);
        // Bent towards the inside: against the normal's sideways part.
        assert!(r[0] < 0.0);
    }

    #[test]
    fn thin_parts_bend_less_than_thick_ones() {
        let p = GlassParams::default();
        let n = [0.3f32, 0.0, (1.0f32 - 0.09).sqrt()];
        let thin = offset(n, 0.1, 100.0, 1.5, &p);
        let thick = offset(n, 0.8, 100.0, 1.5, &p);
        assert!(thin[0].abs() < thick[0].abs() && thin[0].abs() > 0.0);
        assert_eq!(offset(n, 0.8, 100.0, 1.0, &p), [0.0, 0.0]);
    }
}
