//! The symmetry map of eq. 1: per orientation, both passes over every scale (full-size or
//! decimated), the noise threshold, and the sum over orientations.

use super::bank::try_radial_bank;
use super::median::median;
use super::multirate::{cubic_taps, decimated_bank, decimated_response, decimation, Decimated};
use super::params::{validate_d, FilterParams};
use super::passes::{filter_columns, RowPass, BLOCK_ROWS};
use super::spectrum::Spectrum;
use super::spread::SpreadFn;
use crate::control::Control;
use crate::error::{try_resize, try_vec};
use crate::fft::C32;
use crate::raster::Plane;
use crate::Result;
use std::f64::consts::PI;
use std::sync::Mutex;

/// The stage named by the kernel's errors.
const STAGE: &str = "symmetry (map)";

/// Why a map came out all zero.
#[derive(Clone, Debug, PartialEq)]
pub enum EmptyReason {
    /// The depth frame is constant: there is nothing to be symmetric about.
    FlatDepth,
    /// The noise threshold removed every response: S is zero wherever `ΣE − ΣT ≤ 0`, so the
    /// map is empty exactly when the largest per-pixel energy summed over the orientations,
    /// `max_energy`, is at most the thresholds summed over them, `threshold`.
    Threshold { max_energy: f64, threshold: f64 },
}

impl std::fmt::Display for EmptyReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EmptyReason::FlatDepth => write!(f, "the depth map is flat, so no symmetry was found"),
            EmptyReason::Threshold {
                max_energy,
                threshold,
            } => write!(
                f,
                "the noise threshold summed over the orientations, ΣT = {threshold:.3e}, is at \
                 least the largest symmetry energy of any pixel, ΣE = {max_energy:.3e}; lower k \
                 or the fixed noise threshold"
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

/// Computes the symmetry map of eq. 1 with `d` orientations starting at `theta_deg`.
///
/// Per orientation, pass 1 multiplies the spectrum by each scale's filter and transforms the
/// columns (`kx` rows of the transposed layout) into one product per scale; pass 2 walks the
/// frame in blocks of `BLOCK_ROWS` (16) rows, gathers each scale's block transposed, transforms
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
    let spectra = vec![spec; p.nscale as usize];
    phase_symmetry_within(&spectra, p, d, theta_deg, ctl, PRODUCT_BUDGET)
}

/// [`phase_symmetry`] with a spectrum per scale, each padded for its own wavelength (see
/// [`Padding`](super::Padding)): `spectra[s]` is scale `s`'s. The full-size scales (the
/// costly ones) share one spectrum, padded for the largest of them; each decimated scale
/// (large wavelengths, cheap on their coarse grid) reads its own, which may be cropped to
/// its band ([`Spectrum::into_band`]). A scale's decimation is read off its spectrum's size.
/// All spectra must transform the same frame.
pub fn phase_symmetry_scales(
    spectra: &[&Spectrum],
    p: &FilterParams,
    d: u32,
    theta_deg: f64,
    ctl: &Control,
) -> Result<SymmetryMap> {
    phase_symmetry_within(spectra, p, d, theta_deg, ctl, PRODUCT_BUDGET)
}

/// [`phase_symmetry_scales`] holding at most `budget` bytes of products (at least one
/// scale's).
fn phase_symmetry_within(
    spectra: &[&Spectrum],
    p: &FilterParams,
    d: u32,
    theta_deg: f64,
    ctl: &Control,
    budget: usize,
) -> Result<SymmetryMap> {
    validate_d(d)?;
    p.validate()?;
    let spectra_error = |why: &str| {
        crate::Error::param(
            "spectra",
            spectra.len(),
            format!("{why} (phase_symmetry_scales)"),
        )
    };
    if spectra.len() != p.nscale as usize {
        return Err(spectra_error("one spectrum per scale is needed"));
    }
    let q_of = |s: usize| {
        let (ws, hs) = spectra[s].padded_size();
        decimation(ws, hs, p, s)
    };
    let full: Vec<usize> = (0..p.nscale as usize).filter(|&s| q_of(s) == 1).collect();
    // The full-size scales' spectrum (any one when every scale is decimated: it only gives
    // the frame's size).
    let spec = spectra[full.first().copied().unwrap_or(0)];
    let (w, h) = spec.padded_size();
    let (fw, fh) = (spec.frame_width, spec.frame_height);
    let m = fw * fh;
    for (s, sp) in spectra.iter().enumerate() {
        let q = q_of(s);
        if (sp.frame_width, sp.frame_height) != (fw, fh) {
            return Err(spectra_error("the spectra must transform the same frame"));
        }
        if (q == 1 && !std::ptr::eq(*sp, spec) && sp.padded_size() != (w, h))
            || (sp.band != 1 && sp.band != q)
        {
            return Err(spectra_error(
                "the full-size scales share one spectrum, a band is its scale's",
            ));
        }
    }
    let mut decimated: Vec<Decimated> = (0..p.nscale as usize)
        .filter_map(|s| {
            let q = q_of(s);
            let sp = spectra[s];
            (q > 1).then(|| Decimated {
                scale: s,
                q,
                x: Vec::new(),
                y_taps: cubic_taps(sp.offset_y, fh, q, sp.padded_size().1 / q),
            })
        })
        .collect();
    // The full-size scales' bank on their frame; each decimated scale's on its own
    // decimated grid (see `decimated_bank`), a q²-th of its frame.
    let bank = try_radial_bank(w, h, p)?;
    let dec_banks = decimated
        .iter()
        .map(|dec| {
            let (ws, hs) = spectra[dec.scale].padded_size();
            decimated_bank(ws, hs, p, dec.q)
        })
        .collect::<Result<Vec<_>>>()?;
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
    let mut prod = take_products(stride * plane)?;
    let mut zero = try_vec(STAGE, stride * w, true)?;
    let mut scratch = (Vec::new(), Vec::new());
    // Only needed when an orientation's scales span several groups.
    let mut energy_o = if groups.len() > 1 {
        try_vec(STAGE, m, 0.0f32)?
    } else {
        Vec::new()
    };
    let mut a0 = try_vec(STAGE, m, 0.0f32)?;
    let mut total_energy = try_vec(STAGE, m, 0.0f32)?;
    let mut total_an = try_vec(STAGE, m, 0.0f32)?;
    let mut thresholds = Vec::with_capacity(d as usize);
    let mut orientations = Vec::with_capacity(d as usize);
    let steps = (decimated.len() + groups.len()) as f32;
    let units = d as f32 * steps;
    for o in 0..d {
        let angle = theta_deg.to_radians() + o as f64 * PI / d as f64;
        orientations.push((angle.to_degrees()).rem_euclid(360.0));
        // The inverse transforms' 1/(w·h) rides on the filter, not on every response.
        let spread = SpreadFn::new(angle, d, p).with_gain(1.0 / (w * h) as f32);
        let mut step = 0.0;
        for (dec, db) in decimated.iter_mut().zip(&dec_banks) {
            ctl.check()?;
            ctl.progress("symmetry", (o as f32 * steps + step) / units);
            let sp = spectra[dec.scale];
            let (ws, hs) = sp.padded_size();
            decimated_response(
                sp,
                &db.radial[dec.scale],
                &db.angle,
                &SpreadFn::new(angle, d, p).with_gain(1.0 / (ws * hs) as f32),
                dec,
                &mut scratch,
            )?;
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
            pass.run(&mut total_energy, &mut total_an, &mut a0, &mut energy_o);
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
    // The per-pixel criterion of an empty map, read before the sums become S.
    let max_energy = total_energy
        .iter()
        .fold(f64::NEG_INFINITY, |m, &e| m.max(e as f64));
    let data: Vec<f32> = {
        use rayon::prelude::*;
        // In place: the energies are not needed past this point.
        total_energy
            .par_iter_mut()
            .zip(&total_an)
            .for_each(|(e, &a)| {
                *e = (((*e as f64 - t_sum).max(0.0) / (a as f64 + eps)) as f32).clamp(0.0, 1.0)
            });
        total_energy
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
                threshold: t_sum,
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

/// Drops the spare product buffer (part of the pipeline's reset, see [`super::clear_caches`]).
pub(super) fn clear_spare_products() {
    *SPARE_PRODUCTS.lock().unwrap_or_else(|e| e.into_inner()) = Vec::new();
}

fn take_products(n: usize) -> Result<Vec<C32>> {
    let mut v = std::mem::take(&mut *SPARE_PRODUCTS.lock().unwrap_or_else(|e| e.into_inner()));
    try_resize(STAGE, &mut v, n, C32::default())?;
    Ok(v)
}

fn give_back_products(v: Vec<C32>) {
    if v.capacity() * std::mem::size_of::<C32>() <= SPARE_PRODUCTS_MAX {
        *SPARE_PRODUCTS.lock().unwrap_or_else(|e| e.into_inner()) = v;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::symmetry::max_abs_diff;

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
            let split = phase_symmetry_within(&[&spec; 4], &p, d, 10.0, &ctl, 1).unwrap();
            assert_eq!(one.thresholds, split.thresholds);
            let worst = max_abs_diff(&one, &split);
            assert!(worst < 1e-6, "d = {d}: groups differ by {worst}");
            assert!(one.map.sum() > 1.0);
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
}
