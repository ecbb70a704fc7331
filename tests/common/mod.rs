//! Shared by the integration tests: an independent f64 evaluation of the paper's eq. 1 /
//! appendix A (Kovesi's phase symmetry) with a pluggable DFT, and small helpers.
//!
//! Nothing here calls the engine's numerics: the filters are built from their closed forms at
//! each DFT frequency, the transforms are either the DFT by its definition (`NaiveDft`) or
//! `rustfft` in f64 (`RustFft64`), and the noise statistics are recomputed from scratch. Only
//! the parameter structs (`FilterParams`, `Spread`) are borrowed from the crate, as plain data.
#![allow(dead_code)]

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

/// A small deterministic PRNG (xorshift64*), so tests need no extra dependency.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u = self.uniform().max(1e-300);
        let v = self.uniform();
        (-2.0 * u.ln()).sqrt() * (2.0 * PI * v).cos()
    }
}

/// An ellipsoidal height field `sqrt(1 − (u/a)² − (v/b)²)` centred at (cx, cy), its `a` axis
/// at `angle_deg` anticlockwise from +x *as displayed* (y down in the raster, so up on screen
/// is −y).
pub fn ellipsoid(w: usize, h: usize, cx: f64, cy: f64, a: f64, b: f64, angle_deg: f64) -> Vec<f64> {
    let (s, c) = angle_deg.to_radians().sin_cos();
    let mut out = vec![0.0; w * h];
    for y in 0..h {
        for x in 0..w {
            let dx = x as f64 + 0.5 - cx;
            let dy_up = -(y as f64 + 0.5 - cy);
            let u = dx * c + dy_up * s;
            let v = -dx * s + dy_up * c;
            let q = 1.0 - (u / a).powi(2) - (v / b).powi(2);
            out[y * w + x] = q.max(0.0).sqrt();
        }
    }
    out
}

/// A photo-like test scene: a shaded ball (radius `r`, centre `(cx, cy)`) with an off-centre
/// highlight and a slight texture, on a warm grey floor with a soft gradient; and its mask
/// (1 inside the disc, 0 outside). Linear RGB.
pub fn ball_scene(
    w: usize,
    h: usize,
    cx: f64,
    cy: f64,
    r: f64,
) -> (caustics::Image, caustics::Plane) {
    let image = caustics::Image::from_fn(w, h, |x, y| {
        let dx = (x as f64 + 0.5 - cx) / r;
        let dy = (y as f64 + 0.5 - cy) / r;
        let rho2 = dx * dx + dy * dy;
        if rho2 < 1.0 {
            let z = (1.0 - rho2).sqrt();
            let hl = (-((dx + 0.35).powi(2) + (dy + 0.3).powi(2)) / 0.05).exp();
            // Texture relative to the centre, so moving the scene moves it too.
            let tex = 0.03 * ((dx * r * 0.9).sin() * (dy * r * 1.3).cos());
            let v = (0.15 + 0.6 * z + 0.5 * hl + tex) as f32;
            [v * 0.9, v, v * 0.8, 1.0]
        } else {
            let g = (0.25 + 0.1 * y as f64 / h as f64) as f32;
            [g * 1.1, g, g * 0.85, 1.0]
        }
    });
    let mask = caustics::Plane::from_fn(w, h, |x, y| {
        let dx = x as f64 + 0.5 - cx;
        let dy = y as f64 + 0.5 - cy;
        ((dx * dx + dy * dy) < r * r) as u8 as f32
    });
    (image, mask)
}

/// Bit-level equality of two images' pixels.
pub fn same_bits(a: &caustics::Image, b: &caustics::Image) -> bool {
    a.width == b.width
        && a.height == b.height
        && a.pixels
            .iter()
            .zip(&b.pixels)
            .all(|(p, q)| p.iter().zip(q).all(|(x, y)| x.to_bits() == y.to_bits()))
}

/// Whether (x, y) lies inside the convex polygon `q` (either winding), with `margin` ≥ 0
/// meaning "at least that far inside" and < 0 "no further than that outside".
pub fn inside_convex(q: &[[f64; 2]; 4], x: f64, y: f64, margin: f64) -> bool {
    let mut sign = 0.0;
    for i in 0..4 {
        let (a, b) = (q[i], q[(i + 1) % 4]);
        let c = (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0]);
        sign += c.signum();
    }
    let s = if sign >= 0.0 { 1.0 } else { -1.0 };
    (0..4).all(|i| {
        let (a, b) = (q[i], q[(i + 1) % 4]);
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        let c = s * ((b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0])) / len;
        c >= margin
    })
}
