//! Colour: Beer–Lambert absorption with the body's thickness, and the frosting blur.

use crate::error::try_vec;
use crate::raster::Plane;
use crate::Result;

const STAGE: &str = "glass";

/// Transmittance through depth `d` (0 at the silhouette, 1 at the thickest part) of glass
/// whose transmittance at the thickest part is `tint`: `tint^d` per channel (Beer–Lambert:
/// `e^{−σ d}` with `σ = −ln tint`). A channel of 1 absorbs nothing, exactly.
pub fn beer_lambert(tint: [f32; 3], d: f32) -> [f32; 3] {
    let d = d.max(0.0);
    tint.map(|t| if t >= 1.0 { 1.0 } else { t.max(1e-6).powf(d) })
}

/// A Gaussian blur of σ pixels, approximated by three box passes each way (Wells 1986), edges
/// clamped; σ < 0.5 returns a copy.
pub fn frost(v: &[[f32; 3]], w: usize, h: usize, sigma: f64) -> Result<Vec<[f32; 3]>> {
    let mut a = try_vec(STAGE, w * h, [0f32; 3])?;
    a.copy_from_slice(v);
    if sigma < 0.5 || w == 0 || h == 0 {
        return Ok(a);
    }
    // Three boxes of width 2r + 1 have variance 3 · ((2r + 1)² − 1) / 12 = r (r + 1).
    let r = ((-1.0 + (1.0 + 4.0 * sigma * sigma).sqrt()) / 2.0)
        .round()
        .max(1.0) as usize;
    let mut line = try_vec(STAGE, w.max(h), [0f32; 3])?;
    for _ in 0..3 {
        for y in 0..h {
            box_line(&mut a, y * w, 1, w, r, &mut line);
        }
        for x in 0..w {
            box_line(&mut a, x, w, h, r, &mut line);
        }
    }
    Ok(a)
}

/// [`frost`] of a plane.
pub fn blur_plane(p: &Plane, sigma: f64) -> Result<Plane> {
    let mut v = try_vec(STAGE, p.data.len(), [0f32; 3])?;
    for (a, b) in v.iter_mut().zip(&p.data) {
        a[0] = *b;
    }
    let b = frost(&v, p.width, p.height, sigma)?;
    let mut data = try_vec(STAGE, p.data.len(), 0f32)?;
    for (a, b) in data.iter_mut().zip(&b) {
        *a = b[0];
    }
    Ok(Plane { data, ..*p })
}

/// A running box mean of radius `r` over `n` samples of `a` starting at `start`, `stride`
/// apart, edges clamped.
fn box_line(
    a: &mut [[f32; 3]],
    start: usize,
    stride: usize,
    n: usize,
    r: usize,
    line: &mut [[f32; 3]],
) {
    for i in 0..n {
        line[i] = a[start + i * stride];
    }
    let at = |i: i64| line[i.clamp(0, n as i64 - 1) as usize];
    let mut s = [0f64; 3];
    for i in -(r as i64)..=(r as i64) {
        for c in 0..3 {
            s[c] += at(i)[c] as f64;
        }
    }
    let k = (2 * r + 1) as f64;
    for i in 0..n as i64 {
        a[start + i as usize * stride] = s.map(|v| (v / k) as f32);
        let (add, sub) = (at(i + r as i64 + 1), at(i - r as i64));
        for c in 0..3 {
            s[c] += add[c] as f64 - sub[c] as f64;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn beer_lambert_darkens_with_thickness_and_white_absorbs_nothing() {
        let t = [0.9, 0.5, 0.2];
        let thin = beer_lambert(t, 0.2);
        let thick = beer_lambert(t, 1.0);
        assert!((thick[2] - 0.2).abs() < 1e-6);
        assert!(thin[2] > thick[2] && thin[1] > thick[1]);
        assert_eq!(beer_lambert([1.0; 3], 0.7), [1.0; 3]);
        // Twice the thickness is the square (e^{−2σd}).
        assert!((beer_lambert(t, 0.8)[1] - beer_lambert(t, 0.4)[1].powi(2)).abs() < 1e-6);
    }

    #[test]
    fn frost_keeps_a_constant_and_the_mean_and_spreads_a_point() {
        let (w, h) = (41, 41);
        let c = frost(&vec![[0.25; 3]; w * h], w, h, 3.0).unwrap();
        assert!(c.iter().all(|v| (v[0] - 0.25).abs() < 1e-6));
        let mut p = vec![[0f32; 3]; w * h];
        p[20 * w + 20] = [1.0; 3];
        let b = frost(&p, w, h, 3.0).unwrap();
        let sum: f32 = b.iter().map(|v| v[0]).sum();
        assert!((sum - 1.0).abs() < 1e-4, "{sum}");
        // Spread like a Gaussian of σ ≈ 3: variance along x.
        let var: f32 = (0..w * h)
            .map(|i| b[i][0] * ((i % w) as f32 - 20.0).powi(2))
            .sum();
        assert!((var.sqrt() - 3.0).abs() < 0.6, "σ {}", var.sqrt());
    }
}
