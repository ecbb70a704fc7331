//! Phase symmetry (paper 3.2, eq. 1 and appendix A; Kovesi 1997, 1999).
//!
//! The depth frame is transformed once ([`Spectrum`]); each map multiplies that spectrum by
//! a bank of log-Gabor filters, `nscale` scales times `d` orientations, and inverse-transforms
//! each product: the real part is the even response `e`, the imaginary part the odd response
//! `o`. Per pixel and orientation the energy is `Σ_n (|e| − |o|)` (polarity 0), from which the
//! noise threshold `T` is subtracted once per orientation (as Kovesi's code does; the paper's
//! eq. 1a reads as once per scale). The orientations are summed, floored at 0 and divided by
//! `Σ_i Σ_n A + ε`.
//!
//! Angles are in degrees, anticlockwise from the image's +x axis as displayed (y up on screen,
//! so the frequency-plane angle is `atan2(-fy, fx)`, Kovesi's convention).

use crate::control::Control;
use crate::fft::{self, bin_frequency, Fft2d, C32};
use crate::raster::Plane;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::f64::consts::PI;
use std::sync::{Arc, Mutex, OnceLock};

/// The angular spread of each filter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Spread {
    /// The paper's Gaussian, `exp(-dθ² / 2σθ²)` with `σθ = (π/d) / (θ/σθ)`.
    #[default]
    Gaussian,
    /// Kovesi's newer raised cosine (as in `phasepack`): `(1 + cos(min(dθ·d/2, π))) / 2`.
    Cosine,
}

/// Filter-bank and symmetry parameters (paper names; Kovesi's `phasesym` defaults where the
/// paper gives none).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FilterParams {
    /// Number of wavelet scales n.
    pub nscale: u32,
    /// Wavelength of the smallest scale. In pixels of the analysed frame for [`phase_symmetry`];
    /// the pipeline stores it as a fraction of the object's size (see `pipeline`).
    pub min_wavelength: f64,
    /// Ratio between successive scales' wavelengths.
    pub mult: f64,
    /// σ of the log-Gabor's Gaussian on log frequency, relative to the centre frequency.
    pub sigma_onf: f64,
    /// Angular overlap θ/σθ: orientation spacing over the angular Gaussian's σ (paper: 1.2).
    pub dtheta_on_sigma: f64,
    /// Angular spread shape.
    pub spread: Spread,
    /// Noise: T = μR + k σR from Kovesi's median estimate (paper: k = 2 or 3)...
    pub k: f64,
    /// ...unless a fixed threshold T is given.
    pub noise_threshold: Option<f64>,
    /// ε in the denominator of eq. 1 (paper: 0.01, relative to depth in [0, 1]).
    pub epsilon: f64,
    /// 0: symmetric features of both polarities; +1: bright only (`e − |o|`); −1: dark only.
    pub polarity: i32,
    /// Run each large-wavelength scale on a decimated grid (its filter is band-limited) and
    /// interpolate the response back (see [`decimation`]); off = every scale at full size.
    pub multirate: bool,
}

impl Default for FilterParams {
    fn default() -> Self {
        FilterParams {
            nscale: 4,
            min_wavelength: 3.0,
            mult: 2.1,
            sigma_onf: 0.55,
            dtheta_on_sigma: 1.2,
            spread: Spread::Gaussian,
            k: 2.0,
            noise_threshold: None,
            epsilon: 0.01,
            polarity: 0,
            multirate: true,
        }
    }
}

pub const MAX_DIRECTIONS: u32 = 20;
pub const MAX_SCALES: u32 = 8;

impl FilterParams {
    /// Largest filter wavelength, `min_wavelength · mult^(nscale−1)`.
    pub fn max_wavelength(&self) -> f64 {
        self.min_wavelength * self.mult.powi(self.nscale as i32 - 1)
    }

    /// Checks every field's range; the message names the field.
    pub fn validate(&self) -> Result<()> {
        let finite_pos = |name, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::param(name, v, "must be a finite number above 0"))
            }
        };
        if self.nscale == 0 || self.nscale > MAX_SCALES {
            return Err(Error::param(
                "nscale",
                self.nscale,
                format!("must be 1..={MAX_SCALES}"),
            ));
        }
        finite_pos("min_wavelength", self.min_wavelength)?;
        if !(self.mult.is_finite() && self.mult > 1.0 && self.mult <= 10.0) {
            return Err(Error::param("mult", self.mult, "must be in (1, 10]"));
        }
        if !(self.sigma_onf.is_finite() && self.sigma_onf > 0.05 && self.sigma_onf < 1.0) {
            return Err(Error::param(
                "sigma_onf",
                self.sigma_onf,
                "must be in (0.05, 1)",
            ));
        }
        if !(self.dtheta_on_sigma.is_finite()
            && self.dtheta_on_sigma >= 0.1
            && self.dtheta_on_sigma <= 10.0)
        {
            return Err(Error::param(
                "dtheta_on_sigma",
                self.dtheta_on_sigma,
                "must be in [0.1, 10]",
            ));
        }
        if !(self.k.is_finite() && (0.0..=100.0).contains(&self.k)) {
            return Err(Error::param("k", self.k, "must be in [0, 100]"));
        }
        if let Some(t) = self.noise_threshold {
            if !(t.is_finite() && t >= 0.0) {
                return Err(Error::param("noise_threshold", t, "must be finite and ≥ 0"));
            }
        }
        if !(self.epsilon.is_finite() && self.epsilon > 0.0) {
            return Err(Error::param(
                "epsilon",
                self.epsilon,
                "must be finite and > 0",
            ));
        }
        if ![-1, 0, 1].contains(&self.polarity) {
            return Err(Error::param(
                "polarity",
                self.polarity,
                "must be -1, 0 or 1",
            ));
        }
        Ok(())
    }
}

/// Checks the number of directions d.
pub fn validate_d(d: u32) -> Result<()> {
    if (1..=MAX_DIRECTIONS).contains(&d) {
        Ok(())
    } else {
        Err(Error::param(
            "d",
            d,
            format!("the number of directions must be 1..={MAX_DIRECTIONS}"),
        ))
    }
}

/// The side of the FFT frame for a frame side `n` padded by `pad` on each side: a padded
/// frame is also made divisible by 8 so large scales can run decimated; an unpadded one
/// keeps its size (it is analysed periodically, as Kovesi's code does).
pub fn padded_side(n: usize, pad: usize) -> usize {
    if pad == 0 {
        n
    } else {
        fft::next_fast_multiple(n + 2 * pad, MAX_DECIMATION)
    }
}

/// The largest padded frame analysed (8192² complex samples: 512 MiB per buffer).
pub const MAX_FFT_PIXELS: u64 = 1 << 26;

/// The forward transform of a zero-padded depth frame, shared by every map and by the θ*
/// search.
pub struct Spectrum {
    plan: Arc<Fft2d>,
    /// Transposed layout, see [`crate::fft`].
    data: Vec<C32>,
    /// Size of the analysed (un-padded) frame and where it sits in the padded one.
    pub frame_width: usize,
    pub frame_height: usize,
    pub offset_x: usize,
    pub offset_y: usize,
}

impl Spectrum {
    /// Pads `depth` by `pad` zero pixels on every side (zero = background depth, so the
    /// FFT's periodic copies of the object stay `2·pad` apart), rounds up to a fast FFT size
    /// and transforms it.
    /// [`Spectrum::new`], refusing a padded frame above [`MAX_FFT_PIXELS`] (a wavelength or
    /// padding too large for the machine) with an error instead of an allocation failure.
    pub fn try_new(depth: &Plane, pad: usize) -> Result<Spectrum> {
        let side = |n: usize| n.checked_add(pad.checked_mul(2)?);
        let too_big = || {
            Error::param(
                "pad",
                pad,
                format!(
                    "the padded {}×{} frame plus padding exceeds {MAX_FFT_PIXELS} FFT samples; \
                     lower the wavelengths or the padding",
                    depth.width, depth.height
                ),
            )
        };
        let (w, h) = (
            side(depth.width).ok_or_else(too_big)?,
            side(depth.height).ok_or_else(too_big)?,
        );
        match w.checked_mul(h) {
            Some(n) if n as u64 <= MAX_FFT_PIXELS => Ok(Spectrum::new(depth, pad)),
            _ => Err(too_big()),
        }
    }

    /// Transforms `depth` padded by `pad` (see below). Panics on frames past
    /// [`MAX_FFT_PIXELS`]; use [`Spectrum::try_new`] for sizes from users.
    pub fn new(depth: &Plane, pad: usize) -> Spectrum {
        let fw = padded_side(depth.width, pad);
        let fh = padded_side(depth.height, pad);
        let mut frame = vec![0.0f32; fw * fh];
        for y in 0..depth.height {
            let dst = (y + pad) * fw + pad;
            frame[dst..dst + depth.width]
                .copy_from_slice(&depth.data[y * depth.width..(y + 1) * depth.width]);
        }
        let plan = fft::plan(fw, fh);
        let data = plan.forward_real(&frame);
        Spectrum {
            plan,
            data,
            frame_width: depth.width,
            frame_height: depth.height,
            offset_x: pad,
            offset_y: pad,
        }
    }

    pub fn padded_size(&self) -> (usize, usize) {
        (self.plan.width, self.plan.height)
    }
}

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

/// The angular spread for an angle difference `dtheta` in [0, π].
#[inline]
pub fn angular_spread(dtheta: f64, d: u32, dtheta_on_sigma: f64, spread: Spread) -> f64 {
    match spread {
        Spread::Gaussian => {
            let sigma = (PI / d as f64) / dtheta_on_sigma;
            (-(dtheta * dtheta) / (2.0 * sigma * sigma)).exp()
        }
        Spread::Cosine => {
            let t = (dtheta * d as f64 / 2.0).min(PI);
            (t.cos() + 1.0) / 2.0
        }
    }
}

/// `|φ − a|` wrapped into [0, π].
#[inline]
pub fn angle_difference(phi: f64, a: f64) -> f64 {
    let mut x = (phi - a) % (2.0 * PI);
    if x > PI {
        x -= 2.0 * PI;
    } else if x < -PI {
        x += 2.0 * PI;
    }
    x.abs()
}

/// The cached radial bank for a padded size and filter.
pub fn radial_bank(w: usize, h: usize, p: &FilterParams) -> Arc<RadialBank> {
    type Entries = Mutex<VecDeque<(BankKey, Arc<RadialBank>)>>;
    static CACHE: OnceLock<Entries> = OnceLock::new();
    let key = BankKey {
        w,
        h,
        nscale: p.nscale,
        min_wavelength: p.min_wavelength.to_bits(),
        mult: p.mult.to_bits(),
        sigma_onf: p.sigma_onf.to_bits(),
    };
    let cache = CACHE.get_or_init(Default::default);
    if let Some((_, b)) = cache
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .iter()
        .find(|(k, _)| *k == key)
    {
        return b.clone();
    }
    let bank = Arc::new(build_radial_bank(w, h, p));
    let mut c = cache.lock().unwrap_or_else(|e| e.into_inner());
    // A handful of frames (preview, full, θ search, two documents) is all a session needs.
    if c.len() >= 6 {
        c.pop_front();
    }
    c.push_back((key, bank.clone()));
    bank
}

fn build_radial_bank(w: usize, h: usize, p: &FilterParams) -> RadialBank {
    use rayon::prelude::*;
    let n = w * h;
    let mut angle = vec![0.0f32; n];
    let mut radius = vec![0.0f64; n];
    angle
        .par_chunks_mut(h)
        .zip(radius.par_chunks_mut(h))
        .enumerate()
        .for_each(|(kx, (a, r))| {
            let fx = bin_frequency(kx, w);
            for ky in 0..h {
                let fy = bin_frequency(ky, h);
                r[ky] = (fx * fx + fy * fy).sqrt();
                a[ky] = (-fy).atan2(fx) as f32;
            }
        });
    let radial: Vec<Vec<f32>> = (0..p.nscale)
        .map(|s| {
            let f0 = 1.0 / (p.min_wavelength * p.mult.powi(s as i32));
            radius
                .par_iter()
                .map(|&r| (log_gabor(r, f0, p.sigma_onf) * lowpass(r)) as f32)
                .collect()
        })
        .collect();
    let row_peak = radial
        .iter()
        .map(|r| {
            r.par_chunks(h)
                .map(|row| row.iter().copied().fold(0.0f32, f32::max))
                .collect()
        })
        .collect();
    RadialBank {
        radial,
        angle,
        row_peak,
    }
}

/// Why a map came out all zero.
#[derive(Clone, Debug, PartialEq)]
pub enum EmptyReason {
    /// The depth frame is constant: there is nothing to be symmetric about.
    FlatDepth,
    /// The noise threshold removed every response.
    Threshold { max_energy: f64, min_threshold: f64 },
}

impl std::fmt::Display for EmptyReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EmptyReason::FlatDepth => write!(f, "the depth map is flat, so no symmetry was found"),
            EmptyReason::Threshold {
                max_energy,
                min_threshold,
            } => write!(
                f,
                "the noise threshold T = {min_threshold:.3e} exceeds the largest symmetry energy \
                 {max_energy:.3e}; lower k or the fixed noise threshold"
            ),
        }
    }
}

/// One symmetry map S over the analysed frame.
#[derive(Clone, Debug)]
pub struct SymmetryMap {
    /// S in [0, 1], the size of the analysed frame.
    pub map: Plane,
    /// The noise threshold subtracted for each orientation.
    pub thresholds: Vec<f64>,
    /// The orientations used, degrees.
    pub orientations: Vec<f64>,
    /// `Some` when the map is zero everywhere, with the reason.
    pub empty: Option<EmptyReason>,
    /// Inverse FFTs this map cost.
    pub fft_count: usize,
}

/// Reusable per-map buffers (the spectrum product and the inverse output), so a map of
/// `nscale·d` filters allocates them once.
struct Work {
    product: Vec<C32>,
    out: Vec<C32>,
    spread: Vec<f32>,
    /// Buffers of the decimated scales (sized on first use).
    dec_a: Vec<C32>,
    dec_b: Vec<C32>,
    dec_x: Vec<C32>,
}

/// Computes the symmetry map of eq. 1 with `d` orientations starting at `theta_deg`.
pub fn phase_symmetry(
    spec: &Spectrum,
    p: &FilterParams,
    d: u32,
    theta_deg: f64,
    ctl: &Control,
) -> Result<SymmetryMap> {
    validate_d(d)?;
    p.validate()?;
    let (w, h) = spec.padded_size();
    let bank = radial_bank(w, h, p);
    let fw = spec.frame_width;
    let fh = spec.frame_height;
    let m = fw * fh;
    let mut work = Work {
        product: vec![C32::default(); w * h],
        out: vec![C32::default(); w * spec.frame_height],
        spread: vec![0.0; w * h],
        dec_a: Vec::new(),
        dec_b: Vec::new(),
        dec_x: Vec::new(),
    };
    let decim: Vec<usize> = (0..p.nscale as usize)
        .map(|s| decimation(w, h, p, s))
        .collect();
    let mut total_energy = vec![0.0f32; m];
    let mut total_an = vec![0.0f32; m];
    let mut energy_o = vec![0.0f32; m];
    let mut an_o = vec![0.0f32; m];
    let mut thresholds = Vec::with_capacity(d as usize);
    let mut orientations = Vec::with_capacity(d as usize);
    let mut fft_count = 0;
    let mut max_energy = 0.0f64;
    let units = (d * p.nscale) as f32;
    for o in 0..d {
        let angle = theta_deg.to_radians() + o as f64 * PI / d as f64;
        orientations.push((angle.to_degrees()).rem_euclid(360.0));
        let spread_peak = fill_spread(&mut work.spread, &bank.angle, h, angle, d, p);
        energy_o.fill(0.0);
        an_o.fill(0.0);
        let mut tau = 0.0f64;
        for (s, &q) in decim.iter().enumerate() {
            ctl.check()?;
            ctl.progress("symmetry", (o * p.nscale + s as u32) as f32 / units);
            if q > 1 {
                decimated_invert_accumulate(
                    spec,
                    &bank.radial[s],
                    q,
                    &mut work,
                    p.polarity,
                    &mut energy_o,
                    &mut an_o,
                );
            } else {
                filter_invert_accumulate(
                    spec,
                    &bank.radial[s],
                    &bank.row_peak[s],
                    &spread_peak,
                    &mut work,
                    p.polarity,
                    &mut energy_o,
                    &mut an_o,
                );
            }
            fft_count += 1;
            if s == 0 && p.noise_threshold.is_none() {
                tau = median(&an_o) / (4.0f64).ln().sqrt();
            }
        }
        let t = match p.noise_threshold {
            Some(t) => t,
            None => {
                let total_tau =
                    tau * (1.0 - (1.0 / p.mult).powi(p.nscale as i32)) / (1.0 - 1.0 / p.mult);
                let mean = total_tau * (PI / 2.0).sqrt();
                let sigma = total_tau * ((4.0 - PI) / 2.0).sqrt();
                mean + p.k * sigma
            }
        };
        thresholds.push(t);
        let tf = t as f32;
        for i in 0..m {
            max_energy = max_energy.max(energy_o[i] as f64);
            total_energy[i] += energy_o[i] - tf;
            total_an[i] += an_o[i];
        }
    }
    let eps = p.epsilon as f32;
    let data: Vec<f32> = total_energy
        .iter()
        .zip(&total_an)
        .map(|(&e, &a)| (e.max(0.0) / (a + eps)).clamp(0.0, 1.0))
        .collect();
    let map = Plane {
        width: fw,
        height: fh,
        data,
    };
    let empty = if map.data.iter().all(|&v| v == 0.0) {
        if total_an.iter().all(|&a| a < 1e-6) {
            Some(EmptyReason::FlatDepth)
        } else {
            Some(EmptyReason::Threshold {
                max_energy,
                min_threshold: thresholds.iter().copied().fold(f64::INFINITY, f64::min),
            })
        }
    } else {
        None
    };
    ctl.progress("symmetry", 1.0);
    Ok(SymmetryMap {
        map,
        thresholds,
        orientations,
        empty,
        fft_count,
    })
}

/// Fills the orientation's angular spread and returns each frequency row's peak.
fn fill_spread(
    spread: &mut [f32],
    angle: &[f32],
    h: usize,
    a: f64,
    d: u32,
    p: &FilterParams,
) -> Vec<f32> {
    use rayon::prelude::*;
    use std::f32::consts::PI as PI32;
    let a = a.rem_euclid(2.0 * PI) as f32;
    let sigma = ((PI / d as f64) / p.dtheta_on_sigma) as f32;
    let inv2s2 = 1.0 / (2.0 * sigma * sigma);
    let half_d = d as f32 / 2.0;
    let spread_kind = p.spread;
    spread
        .par_chunks_mut(h)
        .zip(angle.par_chunks(h))
        .map(|(s, phi)| {
            let mut peak = 0.0f32;
            for (s, &phi) in s.iter_mut().zip(phi) {
                // phi ∈ [-π, π], a ∈ [0, 2π): one or two corrections wrap the difference.
                let mut x = phi - a;
                if x < -PI32 {
                    x += 2.0 * PI32;
                }
                if x < -PI32 {
                    x += 2.0 * PI32;
                }
                if x > PI32 {
                    x -= 2.0 * PI32;
                }
                let dt = x.abs();
                let v = match spread_kind {
                    // Past 17 (e⁻¹⁷ ≈ 4e-8) the weight is below NEGLIGIBLE_FILTER anyway.
                    Spread::Gaussian => {
                        let a = dt * dt * inv2s2;
                        if a > 17.0 {
                            0.0
                        } else {
                            (-a).exp()
                        }
                    }
                    Spread::Cosine => ((dt * half_d).min(PI32).cos() + 1.0) * 0.5,
                };
                *s = v;
                peak = peak.max(v);
            }
            peak
        })
        .collect()
}

/// Adds one filter's response `e + i·o` at a pixel: amplitude A to `an`, and the
/// polarity's symmetry energy (`|e| − |o|`, `e − |o|` or `−e − |o|`) to `energy`.
#[inline]
fn add_response(v: C32, polarity: i32, energy: &mut f32, an: &mut f32) {
    let (e, o) = (v.re, v.im);
    *an += (e * e + o * o).sqrt();
    *energy += match polarity {
        0 => e.abs() - o.abs(),
        1 => e - o.abs(),
        _ => -e - o.abs(),
    };
}

/// The coarsest decimation of a scale's grid.
pub const MAX_DECIMATION: usize = 8;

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
fn cubic_taps(offset: usize, n: usize, q: usize, m: usize) -> Vec<([usize; 4], [f32; 4])> {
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

/// Maps bin `k` of an `m`-point decimated axis to the bin of the same frequency on the
/// full `n`-point axis.
#[inline]
fn full_bin(k: usize, m: usize, n: usize) -> usize {
    if 2 * k < m {
        k
    } else {
        k + n - m
    }
}

/// The decimated counterpart of [`filter_invert_accumulate`]: the product is cropped to the
/// scale's band, inverse-transformed on a grid `q` times coarser, and interpolated back to
/// the frame's pixels with separable Catmull-Rom cubics before |e|, |o| and A are taken.
#[allow(clippy::too_many_arguments)]
fn decimated_invert_accumulate(
    spec: &Spectrum,
    radial: &[f32],
    q: usize,
    work: &mut Work,
    polarity: i32,
    energy: &mut [f32],
    an: &mut [f32],
) {
    use rayon::prelude::*;
    let (w, h) = spec.padded_size();
    let (wd, hd) = (w / q, h / q);
    let plan = fft::plan(wd, hd);
    let spread = &work.spread;
    work.dec_a.resize(wd * hd, C32::default());
    work.dec_b.resize(wd * hd, C32::default());
    // Pass 1: cropped product, transposed layout (wd rows of hd), inverse along ky.
    work.dec_a
        .par_chunks_mut(hd)
        .enumerate()
        .for_each(|(kxd, out)| {
            let kx = full_bin(kxd, wd, w);
            let base = kx * h;
            for (kyd, o) in out.iter_mut().enumerate() {
                let i = base + full_bin(kyd, hd, h);
                *o = spec.data[i] * (radial[i] * spread[i]);
            }
            fft::process_row(plan.column_inverse(), out);
        });
    // Pass 2: transpose to (hd rows of wd) and inverse along x.
    fft::transpose(&work.dec_a, &mut work.dec_b, hd, wd);
    work.dec_b
        .par_chunks_mut(wd)
        .for_each(|line| fft::process_row(plan.row_inverse(), line));
    // Interpolate along x for every decimated row, then along y per frame row.
    let (fw, fh) = (spec.frame_width, spec.frame_height);
    let xt = cubic_taps(spec.offset_x, fw, q, wd);
    let yt = cubic_taps(spec.offset_y, fh, q, hd);
    work.dec_x.resize(hd * fw, C32::default());
    let src = &work.dec_b;
    work.dec_x
        .par_chunks_mut(fw)
        .enumerate()
        .for_each(|(yd, out)| {
            let row = &src[yd * wd..(yd + 1) * wd];
            for (o, (idx, wt)) in out.iter_mut().zip(&xt) {
                *o = row[idx[0]] * wt[0]
                    + row[idx[1]] * wt[1]
                    + row[idx[2]] * wt[2]
                    + row[idx[3]] * wt[3];
            }
        });
    let inv = 1.0 / (w * h) as f32;
    let xs = &work.dec_x;
    energy
        .par_chunks_mut(fw)
        .zip(an.par_chunks_mut(fw))
        .zip(yt.par_iter())
        .for_each(|((erow, arow), (idx, wt))| {
            let rows = idx.map(|i| &xs[i * fw..(i + 1) * fw]);
            for x in 0..fw {
                let v = (rows[0][x] * wt[0]
                    + rows[1][x] * wt[1]
                    + rows[2][x] * wt[2]
                    + rows[3][x] * wt[3])
                    * inv;
                add_response(v, polarity, &mut erow[x], &mut arow[x]);
            }
        });
}

/// A frequency row whose filter weight never exceeds this (relative to the filter's peak
/// of 1) is left out of the inverse transform: its contribution is below f32 round-off of
/// the response. Large scales and narrow orientations make most rows negligible.
pub const NEGLIGIBLE_FILTER: f32 = 1e-7;

/// Multiplies the spectrum by one filter and inverse-transforms it, fused so each row is
/// touched while it is in cache, skipping negligible frequency rows and computing only the
/// output rows inside the analysed frame; adds the responses to the orientation's sums.
#[allow(clippy::too_many_arguments)]
fn filter_invert_accumulate(
    spec: &Spectrum,
    radial: &[f32],
    radial_peak: &[f32],
    spread_peak: &[f32],
    work: &mut Work,
    polarity: i32,
    energy: &mut [f32],
    an: &mut [f32],
) {
    use rayon::prelude::*;
    let (w, h) = spec.padded_size();
    let col = spec.plan.column_inverse();
    let row = spec.plan.row_inverse();
    // Pass 1: rows of the transposed spectrum (fixed kx), inverse along ky.
    work.product
        .par_chunks_mut(h)
        .zip(spec.data.par_chunks(h))
        .zip(radial.par_chunks(h).zip(work.spread.par_chunks(h)))
        .zip(radial_peak.par_iter().zip(spread_peak.par_iter()))
        .for_each(|(((out, f), (r, s)), (&rp, &sp))| {
            if rp * sp < NEGLIGIBLE_FILTER {
                out.fill(C32::default());
                return;
            }
            for i in 0..h {
                out[i] = f[i] * (r[i] * s[i]);
            }
            fft::process_row(col, out);
        });
    // Pass 2: only the frame's rows, inverse along x, accumulated straight away.
    let (y0, fh, fw) = (spec.offset_y, spec.frame_height, spec.frame_width);
    let out = &mut work.out[..fh * w];
    fft::transpose_rows(&work.product, out, w, h, y0, y0 + fh);
    let inv = 1.0 / (w * h) as f32;
    let x0 = spec.offset_x;
    out.par_chunks_mut(w)
        .zip(energy.par_chunks_mut(fw).zip(an.par_chunks_mut(fw)))
        .for_each(|(line, (erow, arow))| {
            fft::process_row(row, line);
            let src = &line[x0..x0 + fw];
            for x in 0..fw {
                add_response(src[x] * inv, polarity, &mut erow[x], &mut arow[x]);
            }
        });
}

/// Median of non-negative values (amplitudes), the mean of the two middle values for an
/// even count as numpy's and MATLAB's. Exact, by a two-pass radix selection on the f32 bit
/// patterns (which order like the values for v ≥ 0): O(n), no copy of the data.
pub fn median(v: &[f32]) -> f64 {
    let n = v.len();
    if n == 0 {
        return 0.0;
    }
    if n % 2 == 1 {
        select_nonneg(v, n / 2) as f64
    } else {
        (select_nonneg(v, n / 2 - 1) as f64 + select_nonneg(v, n / 2) as f64) / 2.0
    }
}

/// The `k`-th smallest (0-based) of non-negative floats.
fn select_nonneg(v: &[f32], k: usize) -> f32 {
    let key = |x: f32| x.max(0.0).to_bits();
    let mut hist = vec![0usize; 1 << 16];
    for &x in v {
        hist[(key(x) >> 16) as usize] += 1;
    }
    let (mut hi, mut seen) = (0usize, 0usize);
    while seen + hist[hi] <= k {
        seen += hist[hi];
        hi += 1;
    }
    let rank = k - seen;
    hist.fill(0);
    for &x in v {
        let b = key(x);
        if (b >> 16) as usize == hi {
            hist[(b & 0xffff) as usize] += 1;
        }
    }
    let (mut lo, mut seen) = (0usize, 0usize);
    while seen + hist[lo] <= rank {
        seen += hist[lo];
        lo += 1;
    }
    f32::from_bits(((hi as u32) << 16) | lo as u32)
}

/// How θ* is searched.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ThetaSearch {
    /// Every whole degree 0..179: the paper's search, 180 d = 1 maps.
    Exhaustive,
    /// Every 12° then golden-section refinement to the degree around the two best: about 30
    /// d = 1 maps. The d = 1 angular Gaussian is broad, so the score is smooth in θ.
    #[default]
    CoarseToFine,
}

/// The result of a θ* search.
#[derive(Clone, Debug, PartialEq)]
pub struct ThetaResult {
    pub theta_deg: f64,
    /// Σ over the frame of `weight · S` for the d = 1 map at θ*.
    pub score: f64,
    /// Distinct angles evaluated.
    pub evaluations: usize,
    pub fft_count: usize,
}

/// The score of one candidate: Σ weight · S for d = 1 at `theta_deg`.
pub fn theta_score(
    spec: &Spectrum,
    p: &FilterParams,
    weight: Option<&Plane>,
    theta_deg: f64,
    ctl: &Control,
) -> Result<(f64, usize)> {
    let m = phase_symmetry(spec, p, 1, theta_deg, ctl)?;
    let s = match weight {
        Some(wt) => m
            .map
            .data
            .iter()
            .zip(&wt.data)
            .map(|(&s, &w)| s as f64 * w as f64)
            .sum(),
        None => m.map.sum(),
    };
    Ok((s, m.fft_count))
}

/// Finds θ*, the d = 1 direction of highest summed symmetry over `weight` (the object's
/// mask in frame coordinates; the whole frame when `None`), at whole degrees in [0, 180).
pub fn search_theta(
    spec: &Spectrum,
    p: &FilterParams,
    weight: Option<&Plane>,
    method: ThetaSearch,
    ctl: &Control,
) -> Result<ThetaResult> {
    use std::collections::BTreeMap;
    let mut scores: BTreeMap<i32, f64> = BTreeMap::new();
    let mut ffts = 0;
    let sub = ctl.clone();
    let mut eval = |deg: i32, scores: &mut BTreeMap<i32, f64>| -> Result<f64> {
        let deg = deg.rem_euclid(180);
        if let Some(&s) = scores.get(&deg) {
            return Ok(s);
        }
        let (s, f) = theta_score(spec, p, weight, deg as f64, &Control::default())?;
        sub.check()?;
        ffts += f;
        scores.insert(deg, s);
        Ok(s)
    };
    match method {
        ThetaSearch::Exhaustive => {
            for deg in 0..180 {
                ctl.progress("θ* search", deg as f32 / 180.0);
                eval(deg, &mut scores)?;
            }
        }
        ThetaSearch::CoarseToFine => {
            const STEP: i32 = 12;
            for deg in (0..180).step_by(STEP as usize) {
                ctl.progress("θ* search", deg as f32 / 360.0);
                eval(deg, &mut scores)?;
            }
            let mut coarse: Vec<(i32, f64)> = scores.iter().map(|(&k, &v)| (k, v)).collect();
            coarse.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
            for (i, &(c, _)) in coarse.iter().take(2).enumerate() {
                ctl.progress("θ* search", 0.5 + 0.25 * i as f32);
                // Golden-section on whole degrees over the bracket [c − STEP, c + STEP].
                let (mut lo, mut hi) = (c - STEP, c + STEP);
                while hi - lo > 3 {
                    let m1 = lo + ((hi - lo) as f64 * 0.382).round() as i32;
                    let m2 = hi - ((hi - lo) as f64 * 0.382).round() as i32;
                    if eval(m1, &mut scores)? >= eval(m2, &mut scores)? {
                        hi = m2;
                    } else {
                        lo = m1;
                    }
                }
                for deg in lo..=hi {
                    eval(deg, &mut scores)?;
                }
            }
        }
    }
    // Highest score; ties go to the smallest angle so the result is deterministic.
    let (&best, &score) = scores
        .iter()
        .max_by(|a, b| a.1.total_cmp(b.1).then(b.0.cmp(a.0)))
        .expect("at least one angle evaluated");
    ctl.progress("θ* search", 1.0);
    Ok(ThetaResult {
        theta_deg: best as f64,
        score,
        evaluations: scores.len(),
        fft_count: ffts,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_forms() {
        // log-Gabor peaks at f0 with value 1 and is zero at DC.
        assert_eq!(log_gabor(0.1, 0.1, 0.55), 1.0);
        assert_eq!(log_gabor(0.0, 0.1, 0.55), 0.0);
        // One σ (in log frequency) away: exp(-1/2).
        let r = 0.1 * 0.55f64.ln().abs().exp();
        assert!((log_gabor(r, 0.1, 0.55) - (-0.5f64).exp()).abs() < 1e-12);
        assert!((lowpass(0.4) - 0.5).abs() < 1e-12);
        // Gaussian spread: σθ = (π/d)/1.2, value exp(-1/2) one σ away.
        let sigma = (PI / 4.0) / 1.2;
        assert!((angular_spread(sigma, 4, 1.2, Spread::Gaussian) - (-0.5f64).exp()).abs() < 1e-12);
        // Cosine spread is zero from π/(d/2)... i.e. dθ ≥ 2π/d.
        assert_eq!(angular_spread(2.0 * PI / 4.0, 4, 1.2, Spread::Cosine), 0.0);
        assert_eq!(angular_spread(0.0, 4, 1.2, Spread::Cosine), 1.0);
        assert!((angle_difference(0.1, 2.0 * PI - 0.1) - 0.2).abs() < 1e-12);
        assert!((angle_difference(-3.0, 3.0) - (2.0 * PI - 6.0)).abs() < 1e-12);
    }

    #[test]
    fn d_out_of_range_is_refused() {
        let depth = Plane::filled(8, 8, 0.5);
        let spec = Spectrum::new(&depth, 0);
        for d in [0, 21] {
            let err = phase_symmetry(&spec, &FilterParams::default(), d, 0.0, &Control::default())
                .unwrap_err();
            assert!(err.to_string().contains("number of directions"), "{err}");
        }
    }

    #[test]
    fn flat_depth_gives_empty_map_with_reason() {
        let depth = Plane::filled(32, 32, 0.0);
        let spec = Spectrum::new(&depth, 4);
        let m =
            phase_symmetry(&spec, &FilterParams::default(), 4, 0.0, &Control::default()).unwrap();
        assert_eq!(m.empty, Some(EmptyReason::FlatDepth));
    }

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
            let worst = a
                .map
                .data
                .iter()
                .zip(&b.map.data)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0f32, f32::max);
            // Interpolating a response sampled ≥ 40× per period errs by ~1e-5 of its
            // amplitude, and the dropped band tail weighs < 1e-5: S (in [0, 1]) moves < 1e-3.
            assert!(
                worst < 1e-3,
                "d = {d}: multirate differs by {worst} (q = {q:?})"
            );
        }
    }

    #[test]
    fn radix_median_matches_sorting() {
        for n in [1usize, 2, 5, 1000, 4097] {
            let v: Vec<f32> = (0..n)
                .map(|i| ((i * 2654435761usize) % 1000) as f32 * 1e-3 + (i % 7) as f32 * 1e-9)
                .collect();
            let mut s = v.clone();
            s.sort_by(f32::total_cmp);
            let want = if n % 2 == 1 {
                s[n / 2] as f64
            } else {
                (s[n / 2 - 1] as f64 + s[n / 2] as f64) / 2.0
            };
            assert_eq!(median(&v), want, "n = {n}");
        }
    }

    #[test]
    fn median_of_even_and_odd() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
    }
}
