//! Colour: Beer–Lambert absorption with the body's thickness, and the frosting blur.

use crate::error::try_vec;
use crate::raster::Plane;
use crate::Result;
use rayon::prelude::*;

const STAGE: &str = "glass";

/// Transmittance through depth `d` (0 at the silhouette, 1 at the thickest part) of glass
/// whose transmittance at the thickest part is `tint`: `tint^d` per channel (Beer–Lambert:
/// `e^{−σ d}` with `σ = −ln tint`). A channel of 1 absorbs nothing, exactly.
pub fn beer_lambert(tint: [f32; 3], d: f32) -> [f32; 3] {
    let d = d.max(0.0);
    tint.map(|t| if t >= 1.0 { 1.0 } else { t.max(1e-6).powf(d) })
}

/// A Gaussian blur of σ pixels, approximated by three box passes each way (Wells 1986), edges
/// clamped; σ < 0.5 returns a copy. Rows run in parallel; the vertical passes slide a
/// row-wide window down the image, so every pass reads memory in order.
pub fn frost(v: &[[f32; 3]], w: usize, h: usize, sigma: f64) -> Result<Vec<[f32; 3]>> {
    blur(v, w, h, sigma)
}

/// [`frost`] of a plane (one channel, so a third of the colour blur's work).
pub fn blur_plane(p: &Plane, sigma: f64) -> Result<Plane> {
    let mut v = try_vec(STAGE, p.data.len(), [0f32; 1])?;
    for (a, b) in v.iter_mut().zip(&p.data) {
        a[0] = *b;
    }
    let b = blur(&v, p.width, p.height, sigma)?;
    let mut data = try_vec(STAGE, p.data.len(), 0f32)?;
    for (a, b) in data.iter_mut().zip(&b) {
        *a = b[0];
    }
    Ok(Plane { data, ..*p })
}

/// The radius `r` of the three boxes that make a blur of σ: a pixel of the result depends
/// only on the input within `3r` of it.
pub fn box_radius(sigma: f64) -> usize {
    // Three boxes of width 2r + 1 have variance 3 · ((2r + 1)² − 1) / 12 = r (r + 1).
    ((-1.0 + (1.0 + 4.0 * sigma * sigma).sqrt()) / 2.0)
        .round()
        .max(1.0) as usize
}

/// [`frost`] of pixels of `C` channels.
pub fn blur<const C: usize>(
    v: &[[f32; C]],
    w: usize,
    h: usize,
    sigma: f64,
) -> Result<Vec<[f32; C]>> {
    let mut a = try_vec(STAGE, w * h, [0f32; C])?;
    a.copy_from_slice(v);
    if sigma < 0.5 || w == 0 || h == 0 {
        return Ok(a);
    }
    let r = box_radius(sigma);
    let mut b = try_vec(STAGE, w * h, [0f32; C])?;
    for _ in 0..3 {
        a.par_chunks_mut(w)
            .zip(b.par_chunks_mut(w))
            .for_each(|(row, tmp)| box_row(row, tmp, r));
        box_columns(&a, &mut b, w, h, r)?;
        std::mem::swap(&mut a, &mut b);
    }
    Ok(a)
}

/// A running box mean of radius `r` along one row (edges clamped), in place; `tmp` is a
/// row of scratch.
fn box_row<const C: usize>(row: &mut [[f32; C]], tmp: &mut [[f32; C]], r: usize) {
    let n = row.len();
    tmp.copy_from_slice(row);
    let at = |i: i64| tmp[i.clamp(0, n as i64 - 1) as usize];
    let mut s = [0f64; C];
    for i in -(r as i64)..=(r as i64) {
        for (s, v) in s.iter_mut().zip(at(i)) {
            *s += v as f64;
        }
    }
    let k = (2 * r + 1) as f64;
    for i in 0..n as i64 {
        row[i as usize] = s.map(|v| (v / k) as f32);
        let (add, sub) = (at(i + r as i64 + 1), at(i - r as i64));
        for c in 0..C {
            s[c] += add[c] as f64 - sub[c] as f64;
        }
    }
}

/// The box mean of radius `r` down the columns of `src` into `dst` (edges clamped): a
/// window of rows summed in `f64` and slid one row at a time, bands of columns in parallel.
fn box_columns<const C: usize>(
    src: &[[f32; C]],
    dst: &mut [[f32; C]],
    w: usize,
    h: usize,
    r: usize,
) -> Result<()> {
    const BAND: usize = 256;
    let k = (2 * r + 1) as f64;
    let bands = w.div_ceil(BAND);
    // Each band writes its own columns of every row: split `dst` into per-row slices of the
    // band through raw indices is not possible safely, so each band fills a band-sized
    // buffer that is copied back.
    let outs: Vec<Result<Vec<[f32; C]>>> = (0..bands)
        .into_par_iter()
        .map(|bi| {
            let x0 = bi * BAND;
            let bw = BAND.min(w - x0);
            let mut out = try_vec(STAGE, bw * h, [0f32; C])?;
            let mut acc = try_vec(STAGE, bw, [0f64; C])?;
            let row = |y: i64| &src[y.clamp(0, h as i64 - 1) as usize * w + x0..][..bw];
            for i in -(r as i64)..=(r as i64) {
                for (a, v) in acc.iter_mut().zip(row(i)) {
                    for c in 0..C {
                        a[c] += v[c] as f64;
                    }
                }
            }
            for y in 0..h as i64 {
                let o = &mut out[y as usize * bw..][..bw];
                for (ov, a) in o.iter_mut().zip(&acc) {
                    *ov = a.map(|v| (v / k) as f32);
                }
                let (add, sub) = (row(y + r as i64 + 1), row(y - r as i64));
                for ((a, p), m) in acc.iter_mut().zip(add).zip(sub) {
                    for c in 0..C {
                        a[c] += p[c] as f64 - m[c] as f64;
                    }
                }
            }
            Ok(out)
        })
        .collect();
    for (bi, out) in outs.into_iter().enumerate() {
        let out = out?;
        let x0 = bi * BAND;
        let bw = BAND.min(w - x0);
        for y in 0..h {
            dst[y * w + x0..][..bw].copy_from_slice(&out[y * bw..][..bw]);
        }
    }
    Ok(())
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
