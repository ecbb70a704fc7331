//! The radial part of the log-Gabor bank (appendix A) for one padded size, with the angle of
//! every frequency, built once and kept in a small global cache.

use super::params::FilterParams;
use super::spread::peak;
use crate::error::{try_vec, try_with_capacity};
use crate::fft::bin_frequency;
use crate::Result;
use std::collections::VecDeque;
use std::f64::consts::PI;
use std::sync::{Arc, Mutex};

/// Radial part of the bank (log-Gabor × Butterworth low-pass, zero at DC) for one padded
/// size, plus the angle of every frequency; cached because every map of a frame shares it.
pub struct RadialBank {
    /// `nscale` planes in the transposed spectrum layout.
    pub radial: Vec<Vec<f32>>,
    /// `atan2(-fy, fx)` per frequency, transposed layout.
    pub angle: Vec<f32>,
    /// Per scale, the largest radial weight in each frequency row (fixed kx): rows whose
    /// peak times the spread's is negligible are skipped without being read.
    pub row_peak: Vec<Vec<f32>>,
    /// Per frequency row, the arc its angles span, as (centre, half-width) in radians: a
    /// bound on how close any of them comes to an orientation, so a row whose every filter
    /// is negligible is skipped before its angular weights are computed.
    pub row_arc: Vec<(f32, f32)>,
}

#[derive(Clone, Copy, PartialEq)]
struct BankKey {
    w: usize,
    h: usize,
    nscale: u32,
    min_wavelength: u64,
    mult: u64,
    sigma_onf: u64,
}

/// Butterworth low-pass of Kovesi's code: `1 / (1 + (r / 0.4)^20)`.
#[inline]
pub fn lowpass(radius: f64) -> f64 {
    1.0 / (1.0 + (radius / 0.4).powi(20))
}

/// The log-Gabor transfer function at radial frequency `r` (cycles/pixel) for centre `f0`.
#[inline]
pub fn log_gabor(r: f64, f0: f64, sigma_onf: f64) -> f64 {
    if r <= 0.0 {
        return 0.0;
    }
    let l = (r / f0).ln();
    (-(l * l) / (2.0 * sigma_onf.ln().powi(2))).exp()
}

/// The radial banks built last, for [`radial_bank`].
static BANKS: Mutex<VecDeque<(BankKey, Arc<RadialBank>)>> = Mutex::new(VecDeque::new());

/// Empties the radial bank cache (part of the pipeline's reset, see [`super::clear_caches`]).
pub(super) fn clear_banks() {
    BANKS.lock().unwrap_or_else(|e| e.into_inner()).clear();
}

/// The cached radial bank for a padded size and filter.
pub fn radial_bank(w: usize, h: usize, p: &FilterParams) -> Arc<RadialBank> {
    try_radial_bank(w, h, p).unwrap_or_else(|e| panic!("{e}"))
}

/// [`radial_bank`] with the bank's planes reserved fallibly (the kernel's path).
pub fn try_radial_bank(w: usize, h: usize, p: &FilterParams) -> Result<Arc<RadialBank>> {
    let key = BankKey {
        w,
        h,
        nscale: p.nscale,
        min_wavelength: p.min_wavelength.to_bits(),
        mult: p.mult.to_bits(),
        sigma_onf: p.sigma_onf.to_bits(),
    };
    if let Some((_, b)) = BANKS
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .iter()
        .find(|(k, _)| *k == key)
    {
        return Ok(b.clone());
    }
    let bank = Arc::new(build_radial_bank(w, h, p)?);
    let mut c = BANKS.lock().unwrap_or_else(|e| e.into_inner());
    // A handful of frames (preview, full, θ search, two documents), each with the small
    // banks of its decimated scales, is all a session needs.
    if c.len() >= 16 {
        c.pop_front();
    }
    c.push_back((key, bank.clone()));
    Ok(bank)
}

fn build_radial_bank(w: usize, h: usize, p: &FilterParams) -> Result<RadialBank> {
    const STAGE: &str = "symmetry (filter bank)";
    use rayon::prelude::*;
    let n = w * h;
    // Radius and angle depend on |fx| and |fy| up to signs, and bins k and n − k have the
    // same |f|: the transcendental functions run once per bin of the quadrant kx ≤ w/2,
    // ky ≤ h/2, and the rest is mirrored (the radial copies are bit-identical to a direct
    // evaluation; angles agree to f64 rounding). ln r and the low-pass serve every scale.
    let (qw, qh) = (w / 2 + 1, h / 2 + 1);
    let mirror = |k: usize, n: usize, q: usize| if k < q { k } else { n - k };
    let mut quadrant: Vec<(f64, f64, f64)> = try_with_capacity(STAGE, qw * qh)?;
    (0..qw * qh)
        .into_par_iter()
        .map(|i| {
            let (fx, fy) = (
                bin_frequency(i / qh, w).abs(),
                bin_frequency(i % qh, h).abs(),
            );
            let r = (fx * fx + fy * fy).sqrt();
            let ln_r = if r > 0.0 { r.ln() } else { f64::NAN };
            (ln_r, lowpass(r), fy.atan2(fx))
        })
        .collect_into_vec(&mut quadrant);
    let mut angle = try_vec(STAGE, n, 0.0f32)?;
    angle.par_chunks_mut(h).enumerate().for_each(|(kx, a)| {
        let fx = bin_frequency(kx, w);
        let q = &quadrant[mirror(kx, w, qw) * qh..][..qh];
        for (ky, a) in a.iter_mut().enumerate() {
            // atan2(−fy, fx) from θ = atan2(|fy|, |fx|) ∈ [0, π/2]; −fy = −0 takes the
            // negative side, as atan2 does.
            let t = q[mirror(ky, h, qh)].2;
            let t = if fx < 0.0 { PI - t } else { t };
            let minus_fy = -bin_frequency(ky, h);
            *a = (if minus_fy.is_sign_negative() { -t } else { t }) as f32;
        }
    });
    let inv_two_var = 1.0 / (2.0 * p.sigma_onf.ln().powi(2));
    let radial: Vec<Vec<f32>> = (0..p.nscale)
        .map(|s| {
            let ln_f0 = (1.0 / (p.min_wavelength * p.mult.powi(s as i32))).ln();
            let mut plane = try_vec(STAGE, n, 0.0f32)?;
            let (left, right) = plane.split_at_mut(qw.min(w) * h);
            left.par_chunks_mut(h).enumerate().for_each(|(kx, col)| {
                let q = &quadrant[kx * qh..(kx + 1) * qh];
                for (v, &(ln_r, lp, _)) in col.iter_mut().zip(q) {
                    // r = 0 (DC): the log-Gabor is 0 there (NaN ln r marks it).
                    *v = if ln_r.is_nan() {
                        0.0
                    } else {
                        let l = ln_r - ln_f0;
                        ((-(l * l) * inv_two_var).exp() * lp) as f32
                    };
                }
                for ky in qh.min(h)..h {
                    col[ky] = col[h - ky];
                }
            });
            // Columns past w/2 mirror columns w − kx, which lie in `left`.
            let left = &*left;
            right.par_chunks_mut(h).enumerate().for_each(|(j, col)| {
                let kx = qw + j;
                col.copy_from_slice(&left[(w - kx) * h..(w - kx + 1) * h]);
            });
            Ok(plane)
        })
        .collect::<Result<_>>()?;
    use std::f32::consts::PI as PI32;
    let row_arc = angle
        .par_chunks(h)
        .enumerate()
        .map(|(kx, a)| {
            // fx ≥ 0: angles in [−π/2, π/2] around 0; fx < 0: around π (through ±π).
            let (lo, hi) = a.iter().fold((PI32, 0.0f32), |(lo, hi), &v| {
                (lo.min(v.abs()), hi.max(v.abs()))
            });
            // 1e-5 rad of slack against f32 rounding of the stored angles.
            if bin_frequency(kx, w) >= 0.0 {
                (0.0, hi + 1e-5)
            } else {
                (PI32, PI32 - lo + 1e-5)
            }
        })
        .collect();
    let row_peak = radial
        .iter()
        .map(|r| r.par_chunks(h).map(peak).collect())
        .collect();
    Ok(RadialBank {
        radial,
        angle,
        row_peak,
        row_arc,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radial_closed_forms() {
        // log-Gabor peaks at f0 with value 1 and is zero at DC.
        assert_eq!(log_gabor(0.1, 0.1, 0.55), 1.0);
        assert_eq!(log_gabor(0.0, 0.1, 0.55), 0.0);
        // One σ (in log frequency) away: exp(-1/2).
        let r = 0.1 * 0.55f64.ln().abs().exp();
        assert!((log_gabor(r, 0.1, 0.55) - (-0.5f64).exp()).abs() < 1e-12);
        assert!((lowpass(0.4) - 0.5).abs() < 1e-12);
    }
}
