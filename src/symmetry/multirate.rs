//! Multirate scales: a scale whose filter is band-limited runs on a grid `q` times coarser
//! (decimation), and its response is brought back to the frame by Catmull-Rom cubics.

use super::bank::{log_gabor, lowpass};
use super::params::FilterParams;
use super::spectrum::{band_column, Spectrum};
use super::spread::{filter_column, SpreadFn, COLUMN};
use crate::error::try_resize;
use crate::fft::{self, C32};
use crate::Result;

/// Highest centre frequency of a decimated scale, in cycles per decimated sample: the
/// response is then sampled ≥ 40 times per period, where cubic interpolation errs by ~1e-5.
pub const DECIMATED_MAX_F0: f64 = 0.025;

/// Largest radial weight a decimated scale may drop outside its band.
pub const DECIMATION_DROP: f64 = 1e-5;

/// The decimation factor q (1, 2, 4 or 8) of scale `s` on a `w × h` padded frame: the
/// largest that divides both sides, keeps the scale's centre frequency below
/// [`DECIMATED_MAX_F0`] per decimated sample, and drops only radial weights below
/// [`DECIMATION_DROP`] (the band edge 0.5/q is far out on the log-Gabor's tail).
pub fn decimation(w: usize, h: usize, p: &FilterParams, s: usize) -> usize {
    if !p.multirate {
        return 1;
    }
    let f0 = 1.0 / (p.min_wavelength * p.mult.powi(s as i32));
    let mut q = 1;
    for cand in [2usize, 4, 8] {
        let edge = 0.5 / cand as f64;
        if w.is_multiple_of(cand)
            && h.is_multiple_of(cand)
            && f0 * cand as f64 <= DECIMATED_MAX_F0
            && log_gabor(edge, f0, p.sigma_onf) * lowpass(edge) <= DECIMATION_DROP
        {
            q = cand;
        }
    }
    q
}

/// Catmull-Rom weights for the four samples around fractional offset `u` ∈ [0, 1).
#[inline]
fn cubic_weights(u: f32) -> [f32; 4] {
    let u2 = u * u;
    let u3 = u2 * u;
    [
        0.5 * (-u3 + 2.0 * u2 - u),
        0.5 * (3.0 * u3 - 5.0 * u2 + 2.0),
        0.5 * (-3.0 * u3 + 4.0 * u2 + u),
        0.5 * (u3 - u2),
    ]
}

/// For output pixels `offset..offset+n` of a periodic axis sampled every `q` pixels on a
/// grid of `m` samples: the four sample indices and weights of each.
pub(super) fn cubic_taps(
    offset: usize,
    n: usize,
    q: usize,
    m: usize,
) -> Vec<([usize; 4], [f32; 4])> {
    (0..n)
        .map(|i| {
            let t = (offset + i) as f64 / q as f64;
            let i0 = t.floor() as i64;
            let u = (t - i0 as f64) as f32;
            let idx = [-1i64, 0, 1, 2].map(|d| (i0 + d).rem_euclid(m as i64) as usize);
            (idx, cubic_weights(u))
        })
        .collect()
}

/// The radial bank a scale decimated by `q` reads, for a `w × h` padded frame: the bank of
/// the `w/q × h/q` grid with the wavelengths in its samples (`λ/q`). Its bin `(kx, ky)` has
/// the frequency of the frame's bin [`band_column`](super::spectrum::band_column) maps it to, so the log-Gabor (a function of
/// f/f0) and the angle are the frame's; only the low-pass is read at the decimated grid's
/// radius: it departs from 1 past 0.3 cycles per decimated sample, 12 f0 or more, where the
/// log-Gabor weighs at most 2e-4 (2e-5 where the low-pass has halved). A q²-th of the
/// frame's bank, and cached like it.
pub(super) fn decimated_bank(
    w: usize,
    h: usize,
    p: &FilterParams,
    q: usize,
) -> Result<std::sync::Arc<super::bank::RadialBank>> {
    let scaled = FilterParams {
        min_wavelength: p.min_wavelength / q as f64,
        ..*p
    };
    super::bank::try_radial_bank(w / q, h / q, &scaled)
}

/// A decimated scale's response for the current orientation, interpolated along x already:
/// `hd` rows of `frame_width` samples, with the y taps of every frame row.
pub(super) struct Decimated {
    pub scale: usize,
    pub q: usize,
    pub x: Vec<C32>,
    pub y_taps: Vec<([usize; 4], [f32; 4])>,
}

/// A decimated scale's response for one orientation (see [`decimation`]): the product is
/// cropped to the scale's band, inverse-transformed on a grid `q` times coarser and
/// interpolated along x with Catmull-Rom cubics; pass 2 interpolates along y. `radial` and
/// `angle` are the decimated grid's ([`decimated_bank`]).
pub(super) fn decimated_response(
    spec: &Spectrum,
    radial: &[f32],
    angle: &[f32],
    spread: &SpreadFn,
    dec: &mut Decimated,
    scratch: &mut (Vec<C32>, Vec<C32>),
) -> Result<()> {
    const STAGE: &str = "symmetry (map, decimated scales)";
    use rayon::prelude::*;
    let (w, h) = spec.padded_size();
    let q = dec.q;
    let (wd, hd) = (w / q, h / q);
    let plan = fft::plan(wd, hd);
    let (a, b) = scratch;
    try_resize(STAGE, a, wd * hd, C32::default())?;
    try_resize(STAGE, b, wd * hd, C32::default())?;
    // Cropped product, transposed layout (wd rows of hd), inverse along ky.
    // Bins 0..c of a decimated column are the full column's first c, the rest its last
    // hd − c (see `band_column`): two contiguous runs.
    let c = hd.div_ceil(2);
    // A spectrum cropped to this band (`Spectrum::into_band`) is read in the decimated
    // layout, a whole one in its own.
    let cropped = spec.band == q;
    debug_assert!(cropped || spec.band == 1, "a band of another decimation");
    a.par_chunks_mut(hd).enumerate().for_each(|(kxd, out)| {
        let base = if cropped {
            kxd * hd
        } else {
            band_column(kxd, wd, w) * h
        };
        let tail = if cropped { base } else { base + h - hd };
        let (radial, angle) = (
            &radial[kxd * hd..(kxd + 1) * hd],
            &angle[kxd * hd..(kxd + 1) * hd],
        );
        COLUMN.with(|buf| {
            let sb = &mut buf.borrow_mut().0;
            sb.resize(hd, 0.0);
            let mut peak = 0.0f32;
            for (run, at) in [(0..c, base), (c..hd, tail)] {
                let (o, n) = (run.start, run.len());
                let (src, r, phi) = (
                    &spec.data[at + o..at + o + n],
                    &radial[run.clone()],
                    &angle[run.clone()],
                );
                peak = peak.max(spread.fill(phi, &mut sb[run.clone()]));
                filter_column(&mut out[run.clone()], src, r, &sb[run]);
            }
            if peak == 0.0 {
                // Nothing but zeros to transform.
                return;
            }
            fft::process_row(plan.column_inverse(), out);
        });
    });
    // Transpose to (hd rows of wd), inverse along x, interpolate along x.
    fft::transpose(a, b, hd, wd);
    let fw = spec.frame_width;
    let xt = cubic_taps(spec.offset_x, fw, q, wd);
    try_resize(STAGE, &mut dec.x, hd * fw, C32::default())?;
    dec.x
        .par_chunks_mut(fw)
        .zip(b.par_chunks_mut(wd))
        .for_each(|(out, row)| {
            fft::process_row(plan.row_inverse(), row);
            for (o, (idx, wt)) in out.iter_mut().zip(&xt) {
                *o = row[idx[0]] * wt[0]
                    + row[idx[1]] * wt[1]
                    + row[idx[2]] * wt[2]
                    + row[idx[3]] * wt[3];
            }
        });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::Control;
    use crate::raster::Plane;
    use crate::symmetry::{max_abs_diff, phase_symmetry};

    #[test]
    fn multirate_scales_match_full_size_ones() {
        let depth = Plane::from_fn(160, 140, |x, y| {
            let (u, v) = ((x as f64 - 80.0) / 55.0, (y as f64 - 70.0) / 45.0);
            let r2 = u * u + v * v;
            if r2 < 1.0 {
                ((1.0 - r2).sqrt() * (1.0 + 0.2 * (5.0 * u).sin())) as f32
            } else {
                0.0
            }
        });
        let exact = FilterParams {
            min_wavelength: 20.0,
            multirate: false,
            ..FilterParams::default()
        };
        let fast = FilterParams {
            multirate: true,
            ..exact
        };
        let spec = Spectrum::new(&depth, (exact.max_wavelength()).ceil() as usize);
        let (w, h) = spec.padded_size();
        let q: Vec<usize> = (0..4).map(|s| decimation(w, h, &fast, s)).collect();
        assert!(
            q.iter().any(|&q| q > 1),
            "the test must exercise decimation: {q:?}"
        );
        for d in [1, 6] {
            let a = phase_symmetry(&spec, &exact, d, 20.0, &Control::default()).unwrap();
            let b = phase_symmetry(&spec, &fast, d, 20.0, &Control::default()).unwrap();
            let worst = max_abs_diff(&a, &b);
            // Interpolating a response sampled ≥ 40× per period errs by ~1e-5 of its
            // amplitude, and the dropped band tail weighs < 1e-5: S (in [0, 1]) moves < 1e-3.
            assert!(
                worst < 1e-3,
                "d = {d}: multirate differs by {worst} (q = {q:?})"
            );
        }
    }

    #[test]
    fn every_scale_decimated() {
        // Wavelengths long against the pixel: no scale runs at full size, so pass 2 sees an
        // empty group and only interpolated responses (a 24 MP export once panicked here).
        let depth = Plane::from_fn(200, 180, |x, y| {
            let (u, v) = ((x as f64 - 100.0) / 70.0, (y as f64 - 90.0) / 60.0);
            (1.0 - u * u - v * v).max(0.0).sqrt() as f32
        });
        let exact = FilterParams {
            min_wavelength: 90.0,
            nscale: 2,
            multirate: false,
            ..FilterParams::default()
        };
        let fast = FilterParams {
            multirate: true,
            ..exact
        };
        let spec = Spectrum::new(&depth, 100);
        let (w, h) = spec.padded_size();
        let q: Vec<usize> = (0..2).map(|s| decimation(w, h, &fast, s)).collect();
        assert!(q.iter().all(|&q| q > 1), "all scales decimated: {q:?}");
        let a = phase_symmetry(&spec, &exact, 3, 0.0, &Control::default()).unwrap();
        let b = phase_symmetry(&spec, &fast, 3, 0.0, &Control::default()).unwrap();
        let worst = max_abs_diff(&a, &b);
        assert!(worst < 1e-3, "{worst}");
        assert!(a.map.sum() > 1.0);
    }
}
