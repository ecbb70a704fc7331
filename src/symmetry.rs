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
use std::sync::{Arc, Mutex};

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

/// The radial banks built last, for [`radial_bank`].
static BANKS: Mutex<VecDeque<(BankKey, Arc<RadialBank>)>> = Mutex::new(VecDeque::new());

/// Empties the radial bank cache and drops the spare product buffer (the pipeline's reset).
pub fn clear_caches() {
    BANKS.lock().unwrap_or_else(|e| e.into_inner()).clear();
    *SPARE_PRODUCTS.lock().unwrap_or_else(|e| e.into_inner()) = Vec::new();
}

/// The cached radial bank for a padded size and filter.
pub fn radial_bank(w: usize, h: usize, p: &FilterParams) -> Arc<RadialBank> {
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
        return b.clone();
    }
    let bank = Arc::new(build_radial_bank(w, h, p));
    let mut c = BANKS.lock().unwrap_or_else(|e| e.into_inner());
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
    // Radius and angle depend on |fx| and |fy| up to signs, and bins k and n − k have the
    // same |f|: the transcendental functions run once per bin of the quadrant kx ≤ w/2,
    // ky ≤ h/2, and the rest is mirrored (the radial copies are bit-identical to a direct
    // evaluation; angles agree to f64 rounding). ln r and the low-pass serve every scale.
    let (qw, qh) = (w / 2 + 1, h / 2 + 1);
    let mirror = |k: usize, n: usize, q: usize| if k < q { k } else { n - k };
    let quadrant: Vec<(f64, f64, f64)> = (0..qw * qh)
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
        .collect();
    let mut angle = vec![0.0f32; n];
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
            let mut plane = vec![0.0f32; n];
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
            plane
        })
        .collect();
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
    RadialBank {
        radial,
        angle,
        row_peak,
        row_arc,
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

/// Bytes of filtered spectra an orientation holds between its two passes: every full-size
/// scale at once while they fit (the second pass then reads each product once and keeps the
/// orientation's sums in cache), fewer per group on very large frames.
pub const PRODUCT_BUDGET: usize = 256 << 20;

/// Frame rows per task of the second pass: its transposed lines (16 × width complex) stay
/// in L2 while every scale's rows are transformed and accumulated.
const BLOCK_ROWS: usize = 16;

/// A decimated scale's response for the current orientation, interpolated along x already:
/// `hd` rows of `frame_width` samples, with the y taps of every frame row.
struct Decimated {
    scale: usize,
    q: usize,
    x: Vec<C32>,
    y_taps: Vec<([usize; 4], [f32; 4])>,
}

/// Computes the symmetry map of eq. 1 with `d` orientations starting at `theta_deg`.
///
/// Per orientation, pass 1 multiplies the spectrum by each scale's filter and transforms the
/// columns (`kx` rows of the transposed layout) into one product per scale; pass 2 walks the
/// frame in blocks of [`BLOCK_ROWS`] rows, gathers each scale's block transposed, transforms
/// it along x and accumulates `|e| − |o|` and A in cache. So each product is written once
/// and read once, and the totals are touched once per orientation, not once per filter.
/// The noise threshold is subtracted after the sum (`Σ_o (E_o − T_o) = Σ_o E_o − Σ_o T_o`),
/// as it is only known once the orientation's smallest scale is done.
pub fn phase_symmetry(
    spec: &Spectrum,
    p: &FilterParams,
    d: u32,
    theta_deg: f64,
    ctl: &Control,
) -> Result<SymmetryMap> {
    phase_symmetry_within(spec, p, d, theta_deg, ctl, PRODUCT_BUDGET)
}

/// [`phase_symmetry`] holding at most `budget` bytes of products (at least one scale's).
fn phase_symmetry_within(
    spec: &Spectrum,
    p: &FilterParams,
    d: u32,
    theta_deg: f64,
    ctl: &Control,
    budget: usize,
) -> Result<SymmetryMap> {
    validate_d(d)?;
    p.validate()?;
    let (w, h) = spec.padded_size();
    let bank = radial_bank(w, h, p);
    let (fw, fh) = (spec.frame_width, spec.frame_height);
    let m = fw * fh;
    let full: Vec<usize> = (0..p.nscale as usize)
        .filter(|&s| decimation(w, h, p, s) == 1)
        .collect();
    let mut decimated: Vec<Decimated> = (0..p.nscale as usize)
        .filter_map(|s| {
            let q = decimation(w, h, p, s);
            (q > 1).then(|| Decimated {
                scale: s,
                q,
                x: Vec::new(),
                y_taps: cubic_taps(spec.offset_y, fh, q, h / q),
            })
        })
        .collect();
    // One scale's product: the frame's rows only, tiled in blocks of BLOCK_ROWS rows.
    let plane = fh.div_ceil(BLOCK_ROWS) * BLOCK_ROWS * w;
    let per_group =
        (budget / (plane * std::mem::size_of::<C32>()).max(1)).clamp(1, full.len().max(1));
    let groups: Vec<&[usize]> = if full.is_empty() {
        vec![&[]]
    } else {
        full.chunks(per_group).collect()
    };
    let stride = per_group.min(full.len());
    let mut prod = take_products(stride * plane);
    let mut zero = vec![true; stride * w];
    let mut scratch = (Vec::new(), Vec::new());
    // Only needed when an orientation's scales span several groups.
    let mut energy_o = if groups.len() > 1 {
        vec![0.0f32; m]
    } else {
        Vec::new()
    };
    let mut a0 = vec![0.0f32; m];
    let mut total_energy = vec![0.0f32; m];
    let mut total_an = vec![0.0f32; m];
    let mut thresholds = Vec::with_capacity(d as usize);
    let mut orientations = Vec::with_capacity(d as usize);
    let mut max_energy = 0.0f64;
    let steps = (decimated.len() + groups.len()) as f32;
    let units = d as f32 * steps;
    for o in 0..d {
        let angle = theta_deg.to_radians() + o as f64 * PI / d as f64;
        orientations.push((angle.to_degrees()).rem_euclid(360.0));
        // The inverse transforms' 1/(w·h) rides on the filter, not on every response.
        let spread = SpreadFn::new(angle, d, p).with_gain(1.0 / (w * h) as f32);
        let mut step = 0.0;
        for dec in decimated.iter_mut() {
            ctl.check()?;
            ctl.progress("symmetry", (o as f32 * steps + step) / units);
            decimated_response(
                spec,
                &bank.radial[dec.scale],
                &bank.angle,
                &spread,
                dec,
                &mut scratch,
            );
            step += 1.0;
        }
        for (gi, group) in groups.iter().enumerate() {
            ctl.check()?;
            ctl.progress("symmetry", (o as f32 * steps + step) / units);
            step += 1.0;
            if !group.is_empty() {
                filter_columns(spec, &bank, group, plane, &spread, &mut prod, &mut zero);
            }
            let last = gi + 1 == groups.len();
            let pass = RowPass {
                spec,
                group,
                stride,
                plane,
                prod: &prod,
                zero: &zero,
                decimated: if last { &decimated } else { &[] },
                polarity: p.polarity,
                first: gi == 0,
                last,
            };
            let mx = pass.run(&mut total_energy, &mut total_an, &mut a0, &mut energy_o);
            max_energy = max_energy.max(mx as f64);
        }
        let t = match p.noise_threshold {
            Some(t) => t,
            None => {
                let tau = median(&a0) / (4.0f64).ln().sqrt();
                let total_tau =
                    tau * (1.0 - (1.0 / p.mult).powi(p.nscale as i32)) / (1.0 - 1.0 / p.mult);
                let mean = total_tau * (PI / 2.0).sqrt();
                let sigma = total_tau * ((4.0 - PI) / 2.0).sqrt();
                mean + p.k * sigma
            }
        };
        thresholds.push(t);
    }
    let t_sum: f64 = thresholds.iter().sum();
    let eps = p.epsilon;
    let data: Vec<f32> = {
        use rayon::prelude::*;
        total_energy
            .par_iter()
            .zip(&total_an)
            .map(|(&e, &a)| {
                (((e as f64 - t_sum).max(0.0) / (a as f64 + eps)) as f32).clamp(0.0, 1.0)
            })
            .collect()
    };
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
    give_back_products(prod);
    ctl.progress("symmetry", 1.0);
    Ok(SymmetryMap {
        map,
        thresholds,
        orientations,
        empty,
        fft_count: (d * p.nscale) as usize,
    })
}

/// Largest product buffer kept from one map for the next.
const SPARE_PRODUCTS_MAX: usize = 64 << 20;

/// The product buffer of the previous map, when it was small. Reusing it spares a fresh
/// allocation's page faults: 8192 for a 1024² frame's 32 MB, about 5 % of its map. Its old
/// contents need no clearing, as pass 2 reads only slots pass 1 wrote (see
/// `filter_columns`).
static SPARE_PRODUCTS: Mutex<Vec<C32>> = Mutex::new(Vec::new());

fn take_products(n: usize) -> Vec<C32> {
    let mut v = std::mem::take(&mut *SPARE_PRODUCTS.lock().unwrap_or_else(|e| e.into_inner()));
    v.resize(n, C32::default());
    v
}

fn give_back_products(v: Vec<C32>) {
    if v.capacity() * std::mem::size_of::<C32>() <= SPARE_PRODUCTS_MAX {
        *SPARE_PRODUCTS.lock().unwrap_or_else(|e| e.into_inner()) = v;
    }
}

/// One orientation's angular spread, evaluated per frequency from its angle.
#[derive(Clone, Copy)]
struct SpreadFn {
    /// Orientation in [0, 2π).
    a: f32,
    inv2s2: f32,
    /// Multiplies every weight.
    gain: f32,
    half_d: f32,
    kind: Spread,
}

impl SpreadFn {
    fn new(a: f64, d: u32, p: &FilterParams) -> SpreadFn {
        let sigma = ((PI / d as f64) / p.dtheta_on_sigma) as f32;
        SpreadFn {
            a: a.rem_euclid(2.0 * PI) as f32,
            inv2s2: 1.0 / (2.0 * sigma * sigma),
            gain: 1.0,
            half_d: d as f32 / 2.0,
            kind: p.spread,
        }
    }

    fn with_gain(self, gain: f32) -> SpreadFn {
        SpreadFn { gain, ..self }
    }

    /// The weight at frequency angle `phi` ∈ [-π, π] (one at a time: the tests' view of
    /// [`SpreadFn::fill`]).
    #[cfg(test)]
    fn at(&self, phi: f32) -> f32 {
        match self.kind {
            Spread::Gaussian => self.gaussian(phi),
            Spread::Cosine => self.cosine(phi),
        }
    }

    /// `phi − a` wrapped into [-π, π]: x − 2π·round(x / 2π), rounding by the 1.5·2²³ trick.
    #[inline(always)]
    fn difference(&self, phi: f32) -> f32 {
        use std::f32::consts::TAU;
        let x = phi - self.a;
        x - TAU * ((x * (1.0 / TAU) + ROUNDER) - ROUNDER)
    }

    #[inline(always)]
    fn gaussian(&self, phi: f32) -> f32 {
        self.gaussian_of(self.difference(phi))
    }

    #[inline(always)]
    fn cosine(&self, phi: f32) -> f32 {
        self.cosine_of(self.difference(phi))
    }

    /// The Gaussian weight at angle difference `x` (either sign).
    #[inline(always)]
    fn gaussian_of(&self, x: f32) -> f32 {
        // Past 17 (e⁻¹⁷ ≈ 4e-8) the weight is below NEGLIGIBLE_FILTER anyway.
        // Selects, not f32::min, whose NaN rules keep the loop scalar.
        let a = x * x * self.inv2s2;
        let v = exp_neg(if a < 17.0 { -a } else { -17.0 }) * self.gain;
        if a > 17.0 {
            0.0
        } else {
            v
        }
    }

    /// The raised-cosine weight at angle difference `x` (either sign).
    #[inline(always)]
    fn cosine_of(&self, x: f32) -> f32 {
        ((x.abs() * self.half_d).min(std::f32::consts::PI).cos() + 1.0) * (0.5 * self.gain)
    }

    /// An upper bound of the weight over the arc `centre ± half_width`: the weight at the
    /// arc's nearest point (the spreads fall off monotonically with the angle difference).
    fn bound(&self, centre: f32, half_width: f32) -> f32 {
        let x = (self.difference(centre).abs() - half_width).max(0.0);
        match self.kind {
            Spread::Gaussian => self.gaussian_of(x),
            Spread::Cosine => self.cosine_of(x),
        }
    }

    /// The weights of a run of angles into `out`; returns their largest.
    fn fill(&self, phi: &[f32], out: &mut [f32]) -> f32 {
        match self.kind {
            Spread::Gaussian => {
                #[cfg(target_arch = "x86_64")]
                if has_avx2() {
                    #[target_feature(enable = "avx2")]
                    unsafe fn avx2(s: &SpreadFn, phi: &[f32], out: &mut [f32]) -> f32 {
                        fill_with(phi, out, |p| s.gaussian(p))
                    }
                    // SAFETY: the CPU has AVX2.
                    return unsafe { avx2(self, phi, out) };
                }
                fill_with(phi, out, |p| self.gaussian(p))
            }
            Spread::Cosine => fill_with(phi, out, |p| self.cosine(p)),
        }
    }
}

/// [`SpreadFn::fill`]'s loop; inlined into each build of it.
#[inline(always)]
fn fill_with(phi: &[f32], out: &mut [f32], f: impl Fn(f32) -> f32) -> f32 {
    for (o, &p) in out.iter_mut().zip(phi) {
        *o = f(p);
    }
    peak(out)
}

/// The largest of non-negative values (0 for none), eight lanes at a time: a plain fold
/// over f32::max stays scalar for NaN's sake.
#[inline(always)]
fn peak(v: &[f32]) -> f32 {
    let mut m = [0.0f32; 8];
    let mut c = v.chunks_exact(8);
    for x in &mut c {
        let x: &[f32; 8] = x.try_into().expect("chunks of 8");
        for l in 0..8 {
            m[l] = if x[l] > m[l] { x[l] } else { m[l] };
        }
    }
    for &x in c.remainder() {
        m[0] = if x > m[0] { x } else { m[0] };
    }
    m.into_iter().fold(0.0, f32::max)
}

/// Whether the CPU runs AVX2: the few loops that dominate the symmetry stage are also
/// compiled for it and chosen at run time (no FMA contraction, so both builds give the
/// same bits).
#[cfg(target_arch = "x86_64")]
#[inline]
fn has_avx2() -> bool {
    #[cfg(test)]
    if tests::GENERIC_ONLY.with(|g| g.get()) {
        return false;
    }
    std::arch::is_x86_feature_detected!("avx2")
}

/// `out = f · (r · s)`: one column of the spectrum times the filter's radial and angular
/// parts.
fn filter_column(out: &mut [C32], f: &[C32], r: &[f32], s: &[f32]) {
    #[inline(always)]
    fn body(out: &mut [C32], f: &[C32], r: &[f32], s: &[f32]) {
        for (((o, &f), &r), &s) in out.iter_mut().zip(f).zip(r).zip(s) {
            *o = f * (r * s);
        }
    }
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        #[target_feature(enable = "avx2")]
        unsafe fn avx2(out: &mut [C32], f: &[C32], r: &[f32], s: &[f32]) {
            body(out, f, r, s)
        }
        // SAFETY: the CPU has AVX2.
        return unsafe { avx2(out, f, r, s) };
    }
    body(out, f, r, s)
}

/// 1.5·2²³: adding and subtracting it rounds an f32 of magnitude below 2²² to an integer.
const ROUNDER: f32 = 12_582_912.0;

/// `e^x` for x in [-87, 0] without branches or calls, so that loops over it vectorise;
/// relative error below 4e-7 (tested against f64).
#[inline(always)]
pub fn exp_neg(x: f32) -> f32 {
    // x = n·ln 2 + f, |f| ≤ ln 2 / 2, with ln 2 split in two (Cody–Waite) so f is exact.
    const LN2_HI: f32 = 0.693_359_4;
    const LN2_LO: f32 = -2.121_944_4e-4;
    let r = x * std::f32::consts::LOG2_E + ROUNDER;
    let n = r - ROUNDER;
    let f = (x - n * LN2_HI) - n * LN2_LO;
    // e^f: Taylor to degree 6, error f⁷/7! < 1.3e-7.
    let p = 1.0 / 720.0f32;
    let p = p * f + 1.0 / 120.0;
    let p = p * f + 1.0 / 24.0;
    let p = p * f + 1.0 / 6.0;
    let p = p * f + 0.5;
    let p = p * f + 1.0;
    let p = p * f + 1.0;
    // 2^n from the bits of r, whose low mantissa bits hold n: integer ops only, where
    // `n as i32` would saturate with scalar fix-ups.
    let n_bits = r.to_bits().wrapping_sub(ROUNDER.to_bits());
    p * f32::from_bits(n_bits.wrapping_add(127) << 23)
}

/// One filter's response `e + i·o` at a pixel: the polarity's symmetry energy
/// (`|e| − |o|`, `e − |o|` or `−e − |o|`) and the amplitude A.
#[inline(always)]
fn response<const P: i32>(v: C32) -> (f32, f32) {
    let (e, o) = (v.re, v.im);
    let energy = match P {
        0 => e.abs() - o.abs(),
        1 => e - o.abs(),
        _ => -e - o.abs(),
    };
    (energy, (e * e + o * o).sqrt())
}

/// Adds a row of responses `src` (already scaled by 1/(w·h) through the filter) to its
/// energy and amplitude sums, and records the amplitudes in `a0` for the smallest scale.
/// One loop per polarity, so each vectorises.
fn accumulate(
    src: &[C32],
    polarity: i32,
    energy: &mut [f32],
    an: &mut [f32],
    a0: Option<&mut [f32]>,
) {
    #[inline(always)]
    fn run<const P: i32>(src: &[C32], energy: &mut [f32], an: &mut [f32], a0: Option<&mut [f32]>) {
        let rows = src.iter().zip(energy.iter_mut()).zip(an.iter_mut());
        match a0 {
            Some(a0) => {
                for (((&v, en), an), a0) in rows.zip(a0.iter_mut()) {
                    let (e, a) = response::<P>(v);
                    *en += e;
                    *an += a;
                    *a0 = a;
                }
            }
            None => {
                for ((&v, en), an) in rows {
                    let (e, a) = response::<P>(v);
                    *en += e;
                    *an += a;
                }
            }
        }
    }
    #[inline(always)]
    fn by_polarity(
        src: &[C32],
        polarity: i32,
        energy: &mut [f32],
        an: &mut [f32],
        a0: Option<&mut [f32]>,
    ) {
        match polarity {
            0 => run::<0>(src, energy, an, a0),
            1 => run::<1>(src, energy, an, a0),
            _ => run::<-1>(src, energy, an, a0),
        }
    }
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        #[target_feature(enable = "avx2")]
        unsafe fn avx2(
            src: &[C32],
            polarity: i32,
            energy: &mut [f32],
            an: &mut [f32],
            a0: Option<&mut [f32]>,
        ) {
            by_polarity(src, polarity, energy, an, a0)
        }
        // SAFETY: the CPU has AVX2.
        return unsafe { avx2(src, polarity, energy, an, a0) };
    }
    by_polarity(src, polarity, energy, an, a0)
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

/// A frequency row whose filter weight never exceeds this (relative to the filter's peak
/// of 1) is left out of the inverse transform: its contribution is below f32 round-off of
/// the response. Large scales and narrow orientations make most rows negligible.
pub const NEGLIGIBLE_FILTER: f32 = 1e-7;

thread_local! {
    static COLUMN: std::cell::RefCell<(Vec<f32>, Vec<C32>)> =
        const { std::cell::RefCell::new((Vec::new(), Vec::new())) };
    static BLOCK: std::cell::RefCell<(Vec<C32>, Vec<f32>, Vec<f32>)> =
        const { std::cell::RefCell::new((Vec::new(), Vec::new(), Vec::new())) };
}

/// Pass 1: for every frequency row `kx`, the spectrum times each scale's filter in `group`,
/// inverse-transformed along `ky`. Only the frame's rows are kept, tiled so that pass 2 reads
/// each block of rows contiguously: scale `k`'s product starts at `k · plane`, and frame row
/// `16b + j` of column `kx` sits at `b·16·w + kx·16 + j` (16 = [`BLOCK_ROWS`]). A task
/// transforms 16 columns, so it writes 2 KiB runs rather than scattered 128-byte ones.
/// Columns whose filter is negligible are flagged in `zero` (`kx · stride + k`) and skipped.
fn filter_columns(
    spec: &Spectrum,
    bank: &RadialBank,
    group: &[usize],
    plane: usize,
    spread: &SpreadFn,
    prod: &mut [C32],
    zero: &mut [bool],
) {
    use rayon::prelude::*;
    const B: usize = BLOCK_ROWS;
    /// Lets the tasks write their disjoint, interleaved runs of `prod`.
    struct Tiles(*mut C32, usize);
    // SAFETY: the task of columns 16c..16c+16 writes only the slots of those columns
    // (`k·plane + b·16·w + kx·16 + j`), which no other task touches; `prod` outlives the loop.
    unsafe impl Sync for Tiles {}
    let (w, h) = spec.padded_size();
    let (fh, oy) = (spec.frame_height, spec.offset_y);
    let stride = zero.len() / w;
    let tiles = Tiles(prod.as_mut_ptr(), prod.len());
    let tiles = &tiles;
    let col = spec.plan.column_inverse();
    zero.par_chunks_mut(B * stride)
        .enumerate()
        .for_each(|(c, z)| {
            let kx0 = c * B;
            let ncols = z.len() / stride;
            z.fill(true);
            COLUMN.with(|buf| {
                let mut buf = buf.borrow_mut();
                let (sb, out) = &mut *buf;
                sb.resize(B * h, 0.0);
                out.resize(B * h, C32::default());
                let mut peak = [0.0f32; B];
                for i in 0..ncols {
                    let kx = kx0 + i;
                    // Skip the weights of a row that no filter of the group can reach.
                    let radial_peak = group
                        .iter()
                        .map(|&s| bank.row_peak[s][kx])
                        .fold(0.0f32, f32::max);
                    let (c, hw) = bank.row_arc[kx];
                    if radial_peak * spread.bound(c, hw) < NEGLIGIBLE_FILTER * spread.gain {
                        continue;
                    }
                    let phi = &bank.angle[kx * h..(kx + 1) * h];
                    peak[i] = spread.fill(phi, &mut sb[i * h..(i + 1) * h]);
                }
                for (k, &s) in group.iter().enumerate() {
                    let mut any = false;
                    for i in 0..ncols {
                        let kx = kx0 + i;
                        let out = &mut out[i * h..(i + 1) * h];
                        if bank.row_peak[s][kx] * peak[i] < NEGLIGIBLE_FILTER * spread.gain {
                            continue;
                        }
                        any = true;
                        z[i * stride + k] = false;
                        let f = &spec.data[kx * h..(kx + 1) * h];
                        let r = &bank.radial[s][kx * h..(kx + 1) * h];
                        let sb = &sb[i * h..(i + 1) * h];
                        filter_column(out, f, r, sb);
                        fft::process_row(col, out);
                    }
                    if !any {
                        continue;
                    }
                    for (b, y) in (0..fh).step_by(B).enumerate() {
                        let n = B.min(fh - y);
                        let at = k * plane + b * B * w + kx0 * B;
                        assert!(at + ncols * B <= tiles.1);
                        for i in (0..ncols).filter(|&i| !z[i * stride + k]) {
                            let src = &out[i * h + oy + y..i * h + oy + y + n];
                            // SAFETY: in bounds (checked) and owned by this task (see `Tiles`).
                            let dst = unsafe {
                                std::slice::from_raw_parts_mut(tiles.0.add(at + i * B), n)
                            };
                            if n == B {
                                // A fixed-size copy: inline moves, not a memcpy call.
                                let dst: &mut [C32; B] = dst.try_into().expect("n == B");
                                *dst = src.try_into().expect("n == B");
                            } else {
                                dst.copy_from_slice(src);
                            }
                        }
                    }
                }
            });
        });
}

/// Pass 2 of one group of scales (see [`phase_symmetry`]).
struct RowPass<'a> {
    spec: &'a Spectrum,
    group: &'a [usize],
    stride: usize,
    plane: usize,
    prod: &'a [C32],
    zero: &'a [bool],
    /// The decimated scales, added with the orientation's last group.
    decimated: &'a [Decimated],
    polarity: i32,
    /// First group of the orientation: its energy starts at 0, not from `energy_o`.
    first: bool,
    /// Last group: the orientation's energy goes to the total (and its maximum is returned)
    /// instead of back to `energy_o`.
    last: bool,
}

impl RowPass<'_> {
    /// Adds the group's responses; returns the largest orientation energy when `last`.
    fn run(
        &self,
        total_energy: &mut [f32],
        total_an: &mut [f32],
        a0: &mut [f32],
        energy_o: &mut [f32],
    ) -> f32 {
        use rayon::prelude::*;
        let fw = self.spec.frame_width;
        let chunk = BLOCK_ROWS * fw;
        let blocks = total_energy.len().div_ceil(chunk);
        let eo: Vec<&mut [f32]> = if energy_o.is_empty() {
            (0..blocks).map(|_| &mut [][..]).collect()
        } else {
            energy_o.chunks_mut(chunk).collect()
        };
        total_energy
            .par_chunks_mut(chunk)
            .zip(total_an.par_chunks_mut(chunk))
            .zip(a0.par_chunks_mut(chunk))
            .zip(eo.into_par_iter())
            .enumerate()
            .map(|(b, (((te, ta), a0), eo))| self.block(b * BLOCK_ROWS, te, ta, a0, eo))
            .reduce(|| 0.0f32, f32::max)
    }

    fn block(
        &self,
        fy0: usize,
        total_energy: &mut [f32],
        total_an: &mut [f32],
        a0: &mut [f32],
        energy_o: &mut [f32],
    ) -> f32 {
        let spec = self.spec;
        let (w, _) = spec.padded_size();
        let fw = spec.frame_width;
        let rows = total_energy.len() / fw;
        let ox = spec.offset_x;
        let row_fft = spec.plan.row_inverse();
        let polarity = self.polarity;
        BLOCK.with(|buf| {
            let mut buf = buf.borrow_mut();
            let (lines, en, an) = &mut *buf;
            // A line stride off the power of two keeps the 16 lines of a column out of
            // one cache set.
            let ls = w + 8;
            lines.resize((rows * ls).max(fw), C32::default());
            en.resize(rows * fw, 0.0);
            an.resize(rows * fw, 0.0);
            if self.first {
                en.fill(0.0);
            } else {
                en.copy_from_slice(energy_o);
            }
            an.fill(0.0);
            for (k, &s) in self.group.iter().enumerate() {
                let tile = &self.prod[k * self.plane + fy0 * w..][..BLOCK_ROWS * w];
                untile(
                    tile,
                    |kx| self.zero[kx * self.stride + k],
                    w,
                    rows,
                    ls,
                    lines,
                );
                for j in 0..rows {
                    let line = &mut lines[j * ls..j * ls + w];
                    fft::process_row(row_fft, line);
                    let a0 = (s == 0).then(|| &mut a0[j * fw..(j + 1) * fw]);
                    accumulate(
                        &line[ox..ox + fw],
                        polarity,
                        &mut en[j * fw..(j + 1) * fw],
                        &mut an[j * fw..(j + 1) * fw],
                        a0,
                    );
                }
            }
            for dec in self.decimated {
                for j in 0..rows {
                    let (idx, wt) = &dec.y_taps[fy0 + j];
                    let [r0, r1, r2, r3] = idx.map(|i| &dec.x[i * fw..(i + 1) * fw]);
                    let line = &mut lines[..fw];
                    let taps = line.iter_mut().zip(r0).zip(r1).zip(r2).zip(r3);
                    for ((((o, &a), &b), &c), &d) in taps {
                        *o = a * wt[0] + b * wt[1] + c * wt[2] + d * wt[3];
                    }
                    let a0 = (dec.scale == 0).then(|| &mut a0[j * fw..(j + 1) * fw]);
                    accumulate(
                        line,
                        polarity,
                        &mut en[j * fw..(j + 1) * fw],
                        &mut an[j * fw..(j + 1) * fw],
                        a0,
                    );
                }
            }
            for (t, &a) in total_an.iter_mut().zip(an.iter()) {
                *t += a;
            }
            if self.last {
                for (t, &e) in total_energy.iter_mut().zip(en.iter()) {
                    *t += e;
                }
                peak(en)
            } else {
                energy_o.copy_from_slice(en);
                0.0
            }
        })
    }
}

/// Transposes one block's tile (`w` columns of [`BLOCK_ROWS`] samples, see
/// [`filter_columns`]) into `rows` lines of stride `ls`, 16 columns at a time so both sides
/// move whole cache lines; columns flagged `zero` (never written by pass 1) read as 0.
fn untile(
    tile: &[C32],
    zero: impl Fn(usize) -> bool,
    w: usize,
    rows: usize,
    ls: usize,
    lines: &mut [C32],
) {
    const B: usize = BLOCK_ROWS;
    for kc in (0..w).step_by(B) {
        let n = B.min(w - kc);
        let flags: [bool; B] = std::array::from_fn(|i| i >= n || zero(kc + i));
        if flags.iter().all(|&z| z) {
            for j in 0..rows {
                lines[j * ls + kc..j * ls + kc + n].fill(C32::default());
            }
            continue;
        }
        let src = &tile[kc * B..kc * B + n * B];
        if n == B && !flags.iter().any(|&z| z) {
            let src: &[C32; B * B] = src.try_into().expect("a full chunk");
            for j in 0..rows {
                let out: &mut [C32; B] = (&mut lines[j * ls + kc..j * ls + kc + B])
                    .try_into()
                    .expect("a full chunk");
                for i in 0..B {
                    out[i] = src[i * B + j];
                }
            }
            continue;
        }
        for j in 0..rows {
            let out = &mut lines[j * ls + kc..j * ls + kc + n];
            for (i, o) in out.iter_mut().enumerate() {
                *o = if flags[i] {
                    C32::default()
                } else {
                    src[i * B + j]
                };
            }
        }
    }
}

/// A decimated scale's response for one orientation (see [`decimation`]): the product is
/// cropped to the scale's band, inverse-transformed on a grid `q` times coarser and
/// interpolated along x with Catmull-Rom cubics; pass 2 interpolates along y.
fn decimated_response(
    spec: &Spectrum,
    radial: &[f32],
    angle: &[f32],
    spread: &SpreadFn,
    dec: &mut Decimated,
    scratch: &mut (Vec<C32>, Vec<C32>),
) {
    use rayon::prelude::*;
    let (w, h) = spec.padded_size();
    let q = dec.q;
    let (wd, hd) = (w / q, h / q);
    let plan = fft::plan(wd, hd);
    let (a, b) = scratch;
    a.resize(wd * hd, C32::default());
    b.resize(wd * hd, C32::default());
    // Cropped product, transposed layout (wd rows of hd), inverse along ky.
    // Bins 0..c of a decimated column are the full column's first c, the rest its last
    // hd − c (see `full_bin`): two contiguous runs.
    let c = hd.div_ceil(2);
    a.par_chunks_mut(hd).enumerate().for_each(|(kxd, out)| {
        let base = full_bin(kxd, wd, w) * h;
        COLUMN.with(|buf| {
            let sb = &mut buf.borrow_mut().0;
            sb.resize(hd, 0.0);
            let mut peak = 0.0f32;
            for (run, at) in [(0..c, base), (c..hd, base + h - hd)] {
                let (o, n) = (run.start, run.len());
                let (src, r, phi) = (
                    &spec.data[at + o..at + o + n],
                    &radial[at + o..at + o + n],
                    &angle[at + o..at + o + n],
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
    dec.x.resize(hd * fw, C32::default());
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
}

/// Median of non-negative values (amplitudes), the mean of the two middle values for an
/// even count as numpy's and MATLAB's. Exact, by a two-pass radix selection on the f32 bit
/// patterns (which order like the values for v ≥ 0): O(n), no copy of the data.
pub fn median(v: &[f32]) -> f64 {
    let n = v.len();
    if n == 0 {
        return 0.0;
    }
    let (k0, k1) = if n % 2 == 1 {
        (n / 2, n / 2)
    } else {
        (n / 2 - 1, n / 2)
    };
    if let Some((a, b)) = select_by_sample(v, k0, k1) {
        return (a as f64 + b as f64) / 2.0;
    }
    if n % 2 == 1 {
        select_nonneg(v, n / 2) as f64
    } else {
        (select_nonneg(v, n / 2 - 1) as f64 + select_nonneg(v, n / 2) as f64) / 2.0
    }
}

/// The `k0`-th and `k1`-th smallest (`k1` = `k0` or `k0 + 1`) of `v` (negatives read as 0,
/// as in [`select_nonneg`]) in one parallel pass: a sorted sample brackets the ranks, the
/// pass counts the values below the bracket and gathers those inside, and the ranks are
/// selected among the few gathered. `None` when the input is small or the bracket missed
/// (the caller then runs the exact radix selection), so the result is always exact.
fn select_by_sample(v: &[f32], k0: usize, k1: usize) -> Option<(f32, f32)> {
    use rayon::prelude::*;
    const SAMPLE: usize = 8192;
    let n = v.len();
    if n < 32 * SAMPLE {
        return None;
    }
    let key = |x: f32| x.max(0.0);
    // Golden-ratio steps spread the sample over the frame without lining up with its rows
    // (a regular stride samples the same columns of every row: a biased sample).
    let step = ((n as f64 * 0.618_033_988_749_894_9) as usize) | 1;
    let mut sample: Vec<f32> = (0..SAMPLE).map(|i| key(v[(i * step) % n])).collect();
    // A sample rank's spread is √(S·p·(1−p)) ≤ 46 for S = 8192: ±5 of those either side.
    let centre = (k0 as f64 + 0.5) / n as f64 * SAMPLE as f64;
    let margin = 5.0 * (SAMPLE as f64 * 0.25).sqrt();
    let (r_lo, r_hi) = (
        (centre - margin).max(0.0) as usize,
        ((centre + margin) as usize).min(SAMPLE - 1),
    );
    let (_, &mut lo, upper) = sample.select_nth_unstable_by(r_lo, f32::total_cmp);
    let hi = if r_hi > r_lo {
        *upper
            .select_nth_unstable_by(r_hi - r_lo - 1, f32::total_cmp)
            .1
    } else {
        lo
    };
    let (below, mut inside) = v
        .par_chunks(1 << 16)
        .map(|c| {
            // Counting without a branch (x < lo is unpredictable near the median); the
            // gather's branch is taken for ~5% of the values.
            let mut below = 0usize;
            let mut inside = Vec::new();
            for &x in c {
                let x = key(x);
                below += (x < lo) as usize;
                if x >= lo && x <= hi {
                    inside.push(x);
                }
            }
            (below, inside)
        })
        .reduce(
            || (0, Vec::new()),
            |(a, mut x), (b, y)| {
                x.extend(y);
                (a + b, x)
            },
        );
    if below > k0 || below + inside.len() <= k1 {
        return None;
    }
    let (_, &mut a, rest) = inside.select_nth_unstable_by(k0 - below, f32::total_cmp);
    let b = if k1 == k0 {
        a
    } else {
        rest.iter().copied().fold(f32::INFINITY, f32::min)
    };
    Some((a, b))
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

    thread_local! {
        /// Makes this thread's calls take the generic builds (see `has_avx2`).
        pub static GENERIC_ONLY: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
    }

    /// The largest |a − b| between two maps of one frame.
    fn max_abs_diff(a: &SymmetryMap, b: &SymmetryMap) -> f32 {
        a.map
            .data
            .iter()
            .zip(&b.map.data)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0f32, f32::max)
    }

    /// The median by sorting (numpy's and MATLAB's for an even count): the reference.
    fn median_by_sorting(v: &[f32]) -> f64 {
        let mut s = v.to_vec();
        s.sort_by(f32::total_cmp);
        let n = s.len();
        if n % 2 == 1 {
            s[n / 2] as f64
        } else {
            (s[n / 2 - 1] as f64 + s[n / 2] as f64) / 2.0
        }
    }

    #[test]
    fn vector_builds_give_the_same_bits() {
        let generic = |on: bool| GENERIC_ONLY.with(|g| g.set(on));
        let n = 1003;
        let phi: Vec<f32> = (0..n).map(|i| -3.2 + 6.4 * i as f32 / n as f32).collect();
        let src: Vec<C32> = (0..n)
            .map(|i| C32::new((i as f32 * 0.37).sin(), (i as f32 * 0.11).cos() - 0.5))
            .collect();
        let run = |on: bool| {
            generic(on);
            let mut out = Vec::new();
            for kind in [Spread::Gaussian, Spread::Cosine] {
                let p = FilterParams {
                    spread: kind,
                    ..FilterParams::default()
                };
                let f = SpreadFn::new(1.0, 7, &p);
                let mut s = vec![0.0f32; n];
                let peak = f.fill(&phi, &mut s);
                out.extend(s.iter().map(|v| v.to_bits()));
                out.push(peak.to_bits());
            }
            let r: Vec<f32> = (0..n).map(|i| i as f32 / n as f32).collect();
            let mut col = vec![C32::default(); n];
            filter_column(&mut col, &src, &r, &phi);
            out.extend(col.iter().flat_map(|c| [c.re.to_bits(), c.im.to_bits()]));
            for polarity in [-1, 0, 1] {
                let (mut e, mut a, mut a0) = (vec![0.5f32; n], vec![0.25f32; n], vec![0.0; n]);
                accumulate(&src, polarity, &mut e, &mut a, Some(&mut a0));
                accumulate(&src, polarity, &mut e, &mut a, None);
                for v in [e, a, a0] {
                    out.extend(v.iter().map(|v| v.to_bits()));
                }
            }
            generic(false);
            out
        };
        assert_eq!(run(true), run(false));
    }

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
    fn fast_exp_matches_f64() {
        let mut worst = 0.0f64;
        for i in 0..=200_000 {
            let x = -87.0 * i as f64 / 200_000.0;
            let got = exp_neg(x as f32) as f64;
            let want = (x as f32 as f64).exp();
            worst = worst.max((got - want).abs() / want);
        }
        assert!(worst < 4e-7, "relative error {worst:e}");
        assert_eq!(exp_neg(0.0), 1.0);
    }

    #[test]
    fn spread_matches_its_closed_form() {
        // The vectorised spread (wrapping, fast exp, cut-off) against angular_spread in f64.
        for d in [1, 3, 20] {
            for kind in [Spread::Gaussian, Spread::Cosine] {
                let p = FilterParams {
                    spread: kind,
                    ..FilterParams::default()
                };
                for a_deg in [0.0, 37.0, 179.0, 271.5] {
                    let a = f64::to_radians(a_deg);
                    let f = SpreadFn::new(a, d, &p);
                    let phi: Vec<f32> = (0..997)
                        .map(|i| (-PI + 2.0 * PI * i as f64 / 996.0) as f32)
                        .collect();
                    let mut got = vec![0.0f32; phi.len()];
                    let peak = f.fill(&phi, &mut got);
                    let mut want_peak = 0.0f64;
                    for (&ph, &g) in phi.iter().zip(&got) {
                        let dt = angle_difference(ph as f64, a);
                        let want = angular_spread(dt, d, p.dtheta_on_sigma, kind);
                        want_peak = want_peak.max(g as f64);
                        // f32 angles: |φ − a| is rounded to ~5e-7 rad, which moves a d = 20
                        // Gaussian by ~4e-6 relative, a d = 20 raised cosine by ~3e-6.
                        let tol = 5e-6 + 1e-5 * want;
                        assert!(
                            (g as f64 - want).abs() <= tol,
                            "d {d} {kind:?} a {a_deg}: φ {ph}: {g} vs {want}"
                        );
                        assert_eq!(g, f.at(ph), "fill and at disagree");
                    }
                    assert_eq!(peak as f64, want_peak);
                }
            }
        }
    }

    #[test]
    fn scale_groups_match_one_pass() {
        // A budget of one scale's products runs each orientation in nscale groups through
        // the orientation energy plane: the same map as all scales in one pass.
        let depth = Plane::from_fn(90, 70, |x, y| {
            let (u, v) = ((x as f64 - 45.0) / 30.0, (y as f64 - 35.0) / 25.0);
            (1.0 - u * u - v * v).max(0.0).sqrt() as f32
        });
        let p = FilterParams {
            min_wavelength: 4.0,
            ..FilterParams::default()
        };
        let spec = Spectrum::new(&depth, 12);
        let ctl = Control::default();
        for d in [1, 5] {
            let one = phase_symmetry(&spec, &p, d, 10.0, &ctl).unwrap();
            let split = phase_symmetry_within(&spec, &p, d, 10.0, &ctl, 1).unwrap();
            assert_eq!(one.thresholds, split.thresholds);
            let worst = max_abs_diff(&one, &split);
            assert!(worst < 1e-6, "d = {d}: groups differ by {worst}");
            assert!(one.map.sum() > 1.0);
        }
    }

    #[test]
    fn sampled_median_is_exact_on_hard_inputs() {
        // Large enough for the sampled path; sorted, tied, periodic and spiky inputs.
        let n = 300_001;
        let cases: Vec<(&str, Vec<f32>)> = vec![
            ("sorted", (0..n).map(|i| i as f32).collect()),
            ("reversed", (0..n).map(|i| (n - i) as f32).collect()),
            ("all equal", vec![0.25; n]),
            ("two values", (0..n).map(|i| (i % 2) as f32).collect()),
            (
                "row-periodic",
                (0..n).map(|i| ((i % 1024) as f32).sqrt()).collect(),
            ),
            (
                "mostly zero",
                (0..n)
                    .map(|i| if i % 3 == 0 { i as f32 } else { 0.0 })
                    .collect(),
            ),
            (
                "hashed",
                (0..n)
                    .map(|i| ((i as u64 * 2654435761) % 1_000_003) as f32 * 1e-6)
                    .collect(),
            ),
        ];
        for (name, mut v) in cases {
            for len in [n, n - 1] {
                v.truncate(len);
                assert_eq!(median(&v), median_by_sorting(&v), "{name}, n = {len}");
            }
        }
    }

    #[test]
    fn row_arcs_bound_the_angular_weights() {
        // The skip test of pass 1 must never drop a row that has a weight: the bound of a
        // row's arc is at least the largest weight its angles get.
        for &(w, h) in &[(64usize, 48usize), (33, 31), (16, 16)] {
            let p = FilterParams::default();
            let bank = radial_bank(w, h, &p);
            for kind in [Spread::Gaussian, Spread::Cosine] {
                for d in [1, 4, 20] {
                    for a_deg in (0..360).step_by(7) {
                        let f = SpreadFn::new(
                            (a_deg as f64).to_radians(),
                            d,
                            &FilterParams { spread: kind, ..p },
                        );
                        for kx in 0..w {
                            let mut out = vec![0.0f32; h];
                            let peak = f.fill(&bank.angle[kx * h..(kx + 1) * h], &mut out);
                            let (c, hw) = bank.row_arc[kx];
                            let bound = f.bound(c, hw);
                            assert!(
                                peak <= bound * (1.0 + 1e-5) + 1e-30,
                                "{w}×{h} {kind:?} d {d} a {a_deg}° row {kx}: peak {peak} > bound {bound} (arc {c} ± {hw})"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn a_reused_product_buffer_leaves_no_trace() {
        // The spare buffer holds the last map's products: a map computed after another
        // one, of another frame and direction count, equals the same map computed first.
        let ellipse = |w: usize, h: usize| {
            Plane::from_fn(w, h, |x, y| {
                let (u, v) = (
                    (x as f64 / w as f64 - 0.5) * 2.5,
                    (y as f64 / h as f64 - 0.5) * 2.2,
                );
                (1.0 - u * u - v * v).max(0.0).sqrt() as f32
            })
        };
        let p = FilterParams {
            min_wavelength: 4.0,
            ..FilterParams::default()
        };
        let ctl = Control::default();
        let a = Spectrum::new(&ellipse(70, 50), 10);
        let b = Spectrum::new(&ellipse(96, 90), 0);
        let first = phase_symmetry(&a, &p, 3, 15.0, &ctl).unwrap();
        let other = phase_symmetry(&b, &p, 7, 40.0, &ctl).unwrap();
        let again = phase_symmetry(&a, &p, 3, 15.0, &ctl).unwrap();
        assert!(other.map.sum() > 1.0);
        assert_eq!(first.map.data, again.map.data);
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

    #[test]
    fn radix_median_matches_sorting() {
        for n in [1usize, 2, 5, 1000, 4097] {
            let v: Vec<f32> = (0..n)
                .map(|i| ((i * 2654435761usize) % 1000) as f32 * 1e-3 + (i % 7) as f32 * 1e-9)
                .collect();
            assert_eq!(median(&v), median_by_sorting(&v), "n = {n}");
        }
    }

    #[test]
    fn median_of_even_and_odd() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
    }
}
