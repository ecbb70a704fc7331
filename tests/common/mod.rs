//! Shared by the integration tests: an independent f64 evaluation of the paper's eq. 1 /
//! appendix A (Kovesi's phase symmetry) with a pluggable DFT, and small helpers.
//!
//! Nothing here calls the engine's numerics: the filters are built from their closed forms at
//! each DFT frequency, the transforms are either the DFT by its definition (`NaiveDft`) or
//! `rustfft` in f64 (`RustFft64`), and the noise statistics are recomputed from scratch. Only
//! the parameter structs (`FilterParams`, `Spread`) are borrowed from the crate, as plain data.
//! The synthetic inputs are in [`scenes`], which the command line's tests in `ui/` share.
#![allow(dead_code)]

pub mod scenes;
pub use scenes::*;

use caustics::symmetry::{FilterParams, Spread};
use rustfft::num_complex::Complex64;
use std::f64::consts::PI;

pub type C64 = Complex64;

/// A 2-D DFT on a row-major `w × h` buffer: forward `X[k] = Σ x[n] e^{-2πi k·n/N}` and the
/// *unnormalised* inverse (`e^{+2πi…}`, no 1/N).
pub trait Dft2 {
    fn forward(&self, data: &mut [C64], w: usize, h: usize);
    fn inverse(&self, data: &mut [C64], w: usize, h: usize);
}

/// The DFT by its definition along each axis (separable, so O(N·(w + h)) per transform but
/// with nothing clever in it): exact twiddles `e^{∓2πi (k·n mod N)/N}` from a table.
pub struct NaiveDft;

fn naive_1d(input: &[C64], out: &mut [C64], sign: f64) {
    let n = input.len();
    let tw: Vec<C64> = (0..n)
        .map(|j| C64::from_polar(1.0, sign * 2.0 * PI * j as f64 / n as f64))
        .collect();
    for (k, o) in out.iter_mut().enumerate() {
        let mut acc = C64::new(0.0, 0.0);
        for (x, v) in input.iter().enumerate() {
            acc += v * tw[(k * x) % n];
        }
        *o = acc;
    }
}

fn separable(data: &mut [C64], w: usize, h: usize, line: impl Fn(&[C64], &mut [C64])) {
    let mut out = vec![C64::default(); w.max(h)];
    for y in 0..h {
        line(&data[y * w..(y + 1) * w], &mut out[..w]);
        data[y * w..(y + 1) * w].copy_from_slice(&out[..w]);
    }
    let mut col = vec![C64::default(); h];
    for x in 0..w {
        for y in 0..h {
            col[y] = data[y * w + x];
        }
        line(&col, &mut out[..h]);
        for y in 0..h {
            data[y * w + x] = out[y];
        }
    }
}

impl Dft2 for NaiveDft {
    fn forward(&self, data: &mut [C64], w: usize, h: usize) {
        separable(data, w, h, |i, o| naive_1d(i, o, -1.0));
    }
    fn inverse(&self, data: &mut [C64], w: usize, h: usize) {
        separable(data, w, h, |i, o| naive_1d(i, o, 1.0));
    }
}

/// The full 2-D DFT by its definition, O(N²): only used to check [`NaiveDft`].
pub fn dft2_definition(data: &[C64], w: usize, h: usize, sign: f64) -> Vec<C64> {
    let mut out = vec![C64::default(); w * h];
    for ky in 0..h {
        for kx in 0..w {
            let mut acc = C64::new(0.0, 0.0);
            for y in 0..h {
                for x in 0..w {
                    let a = sign
                        * 2.0
                        * PI
                        * (((kx * x) % w) as f64 / w as f64 + ((ky * y) % h) as f64 / h as f64);
                    acc += data[y * w + x] * C64::from_polar(1.0, a);
                }
            }
            out[ky * w + kx] = acc;
        }
    }
    out
}

/// `rustfft` in f64 (rows, then columns): the f64 reference for frames too large for the
/// naive DFT.
pub struct RustFft64;

impl Dft2 for RustFft64 {
    fn forward(&self, data: &mut [C64], w: usize, h: usize) {
        rustfft_2d(data, w, h, rustfft::FftDirection::Forward);
    }
    fn inverse(&self, data: &mut [C64], w: usize, h: usize) {
        rustfft_2d(data, w, h, rustfft::FftDirection::Inverse);
    }
}

fn rustfft_2d(data: &mut [C64], w: usize, h: usize, dir: rustfft::FftDirection) {
    let mut planner = rustfft::FftPlanner::<f64>::new();
    let row = planner.plan_fft(w, dir);
    let col = planner.plan_fft(h, dir);
    for r in data.chunks_exact_mut(w) {
        row.process(r);
    }
    let mut c = vec![C64::default(); h];
    for x in 0..w {
        for y in 0..h {
            c[y] = data[y * w + x];
        }
        col.process(&mut c);
        for y in 0..h {
            data[y * w + x] = c[y];
        }
    }
}

/// Whether `n`'s only prime factors are 2, 3, 5 and 7 (by trial division, independently of
/// the engine's own helper).
pub fn is_smooth(n: usize) -> bool {
    if n == 0 {
        return false;
    }
    let mut m = n;
    for p in [2, 3, 5, 7] {
        while (m / p) * p == m {
            m /= p;
        }
    }
    m == 1
}

/// The smallest 7-smooth size ≥ n.
pub fn smooth_at_least(n: usize) -> usize {
    (n.max(1)..).find(|&m| is_smooth(m)).unwrap()
}

/// The padded side `Spectrum::new` documents: a side analysed without padding keeps its size
/// (periodic analysis, as Kovesi's code); a padded one is `n + 2·pad` rounded up to the
/// smallest 7-smooth multiple of 8 (so large scales can run decimated).
pub fn documented_padded_side(n: usize, pad: usize) -> usize {
    if pad == 0 {
        n
    } else {
        (n + 2 * pad..)
            .find(|&m| m % 8 == 0 && is_smooth(m))
            .unwrap()
    }
}

/// DFT bin `k` of `n` as a frequency in cycles per pixel, in [-0.5, 0.5).
pub fn freq(k: usize, n: usize) -> f64 {
    let k = k as f64;
    let n = n as f64;
    if k < n / 2.0 {
        k / n
    } else {
        k / n - 1.0
    }
}

/// Closed-form log-Gabor × Butterworth low-pass (`1 / (1 + (r/0.4)^20)`), zero at DC.
pub fn radial_closed_form(r: f64, f0: f64, sigma_onf: f64) -> f64 {
    if r == 0.0 {
        return 0.0;
    }
    let lg = (-(r / f0).ln().powi(2) / (2.0 * sigma_onf.ln().powi(2))).exp();
    lg / (1.0 + (r / 0.4).powi(20))
}

/// Absolute angular distance in [0, π] (Kovesi's `|atan2(ds, dc)|` form).
pub fn angular_distance(phi: f64, theta: f64) -> f64 {
    let ds = phi.sin() * theta.cos() - phi.cos() * theta.sin();
    let dc = phi.cos() * theta.cos() + phi.sin() * theta.sin();
    ds.atan2(dc).abs()
}

/// The angular spread: the paper's Gaussian with `σθ = (π/d) / (θ/σθ)`, or Kovesi's raised
/// cosine `(1 + cos(min(dθ·d/2, π))) / 2`.
pub fn spread_closed_form(dtheta: f64, d: u32, dtheta_on_sigma: f64, spread: Spread) -> f64 {
    match spread {
        Spread::Gaussian => {
            let sigma = (PI / d as f64) / dtheta_on_sigma;
            (-dtheta * dtheta / (2.0 * sigma * sigma)).exp()
        }
        Spread::Cosine => ((dtheta * d as f64 / 2.0).min(PI).cos() + 1.0) / 2.0,
    }
}

/// numpy's median: the middle value, or the mean of the two middle values.
pub fn median_f64(v: &[f64]) -> f64 {
    let mut c = v.to_vec();
    c.sort_by(f64::total_cmp);
    let n = c.len();
    if n % 2 == 1 {
        c[n / 2]
    } else {
        (c[n / 2 - 1] + c[n / 2]) / 2.0
    }
}

/// Kovesi's noise threshold from the median of the smallest scale's amplitude.
pub fn kovesi_threshold(median_a0: f64, p: &FilterParams) -> f64 {
    let tau = median_a0 / 4f64.ln().sqrt();
    let total_tau = tau * (1.0 - (1.0 / p.mult).powi(p.nscale as i32)) / (1.0 - 1.0 / p.mult);
    total_tau * (PI / 2.0).sqrt() + p.k * total_tau * ((4.0 - PI) / 2.0).sqrt()
}

/// What the reference computes, over the analysed (un-padded) frame.
pub struct Reference {
    pub width: usize,
    pub height: usize,
    pub padded: (usize, usize),
    /// S, row-major.
    pub map: Vec<f64>,
    /// T per orientation.
    pub thresholds: Vec<f64>,
    /// Σ_i Σ_n A per pixel.
    pub total_amplitude: Vec<f64>,
    /// Σ_n (|e| − |o|) (or the polarity's form) per orientation, before T.
    pub energy: Vec<Vec<f64>>,
}

/// Phase symmetry of `depth` (`w × h`, row-major), placed at (pad, pad) in a zero frame of
/// `padded` = (pw, ph), with `d` orientations starting at `theta_deg`: eq. 1 with T
/// subtracted once per orientation (Kovesi), the total floored at 0 and divided by ΣA + ε;
/// the noise median is over the `w × h` analysed pixels only.
#[allow(clippy::too_many_arguments)]
pub fn reference_symmetry(
    depth: &[f64],
    w: usize,
    h: usize,
    pad: usize,
    padded: (usize, usize),
    p: &FilterParams,
    d: u32,
    theta_deg: f64,
    dft: &dyn Dft2,
) -> Reference {
    assert_eq!(depth.len(), w * h);
    let (pw, ph) = padded;
    assert!(
        pw >= w + 2 * pad && ph >= h + 2 * pad,
        "padded frame too small"
    );
    let n = pw * ph;
    let mut spec = vec![C64::default(); n];
    for y in 0..h {
        for x in 0..w {
            spec[(y + pad) * pw + x + pad] = C64::new(depth[y * w + x], 0.0);
        }
    }
    dft.forward(&mut spec, pw, ph);
    // Radius and angle of every bin.
    let mut radius = vec![0.0; n];
    let mut phi = vec![0.0; n];
    for ky in 0..ph {
        for kx in 0..pw {
            let (fx, fy) = (freq(kx, pw), freq(ky, ph));
            radius[ky * pw + kx] = fx.hypot(fy);
            phi[ky * pw + kx] = (-fy).atan2(fx);
        }
    }
    let m = w * h;
    let mut total_e = vec![0.0; m];
    let mut total_a = vec![0.0; m];
    let mut thresholds = vec![];
    let mut energies = vec![];
    let mut buf = vec![C64::default(); n];
    for o in 0..d {
        let angle = theta_deg.to_radians() + o as f64 * PI / d as f64;
        let spread: Vec<f64> = phi
            .iter()
            .map(|&f| {
                spread_closed_form(angular_distance(f, angle), d, p.dtheta_on_sigma, p.spread)
            })
            .collect();
        let mut e_o = vec![0.0; m];
        let mut a_o = vec![0.0; m];
        let mut median_a0 = 0.0;
        for s in 0..p.nscale {
            let f0 = 1.0 / (p.min_wavelength * p.mult.powi(s as i32));
            for i in 0..n {
                buf[i] = spec[i] * (radial_closed_form(radius[i], f0, p.sigma_onf) * spread[i]);
            }
            dft.inverse(&mut buf, pw, ph);
            for y in 0..h {
                for x in 0..w {
                    let v = buf[(y + pad) * pw + x + pad] / n as f64;
                    let (e, od) = (v.re, v.im);
                    a_o[y * w + x] += e.hypot(od);
                    e_o[y * w + x] += match p.polarity {
                        0 => e.abs() - od.abs(),
                        1 => e - od.abs(),
                        _ => -e - od.abs(),
                    };
                }
            }
            if s == 0 {
                median_a0 = median_f64(&a_o);
            }
        }
        let t = p
            .noise_threshold
            .unwrap_or_else(|| kovesi_threshold(median_a0, p));
        for i in 0..m {
            total_e[i] += e_o[i] - t;
            total_a[i] += a_o[i];
        }
        thresholds.push(t);
        energies.push(e_o);
    }
    let map = total_e
        .iter()
        .zip(&total_a)
        .map(|(&e, &a)| e.max(0.0) / (a + p.epsilon))
        .collect();
    Reference {
        width: w,
        height: h,
        padded: (pw, ph),
        map,
        thresholds,
        total_amplitude: total_a,
        energy: energies,
    }
}

/// Largest and mean absolute difference of two equally long sequences.
pub fn max_mean_abs(
    a: impl IntoIterator<Item = f64>,
    b: impl IntoIterator<Item = f64>,
) -> (f64, f64) {
    let (mut max, mut sum, mut n) = (0.0f64, 0.0, 0usize);
    for (x, y) in a.into_iter().zip(b) {
        let e = (x - y).abs();
        max = max.max(e);
        sum += e;
        n += 1;
    }
    (max, sum / n.max(1) as f64)
}
