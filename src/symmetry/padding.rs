//! How far a frame is zero-padded for its map to match the unbounded-padding result (the
//! export's rule, shared by the pipeline and `caustics symmetry`).
//!
//! The FFT makes the frame periodic: a filter's response to the object's copies one padded
//! frame away leaks into the frame. A scale's filter reaches about its own wavelength λ
//! radially; across its orientation the angular Gaussian of σθ = (π/d)/(θ/σθ) reaches
//! `σt = λ / (2π σθ) = λ d (θ/σθ) / (2π²)` (1.2 λ at d = 20). So a scale needs a padding of
//! a few λ plus σt, and the padding that makes the largest scale exact is far more than the
//! smallest needs. So each scale gets its own: the full-size scales (the costly ones) share
//! one spectrum padded for the largest of them, each decimated scale (cheap on its coarse
//! grid) reads its own spectrum padded for its wavelength and cropped to its band (see
//! [`phase_symmetry_scales`](super::phase_symmetry_scales)).
//!
//! The constants were measured on the demo vase's depth against a padding of 6 largest
//! wavelengths (`tests/export_padding.rs`, d = 1..20): 1.25 λ + σt keeps max |ΔS| under
//! 2.5e-3 for d ≥ 2, half the 5e-3 the export promises. Where σθ passes a quarter turn
//! (d = 1 with the paper's 1.2) the filter is nearly a ring, whose response decays slowly
//! (a Bessel function's r^-1/2): 2.5 λ.

use super::multirate::decimation;
use super::params::{FilterParams, Spread};
use super::spectrum::{fft_size, Spectrum, MAX_DECIMATION};
use crate::raster::Plane;
use crate::Result;
use std::f64::consts::PI;
use std::sync::Arc;

/// The padding of each scale's spectrum, pixels on each side; the full-size scales all have
/// the same.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Padding {
    pub per_scale: Vec<usize>,
}

impl Padding {
    /// One padding for every scale.
    pub fn uniform(pad: usize, nscale: u32) -> Padding {
        Padding {
            per_scale: vec![pad; nscale as usize],
        }
    }

    /// Whether every scale has the same padding (one spectrum serves them all).
    pub fn is_uniform(&self) -> bool {
        self.per_scale.windows(2).all(|w| w[0] == w[1])
    }

    /// The largest padding.
    pub fn largest(&self) -> usize {
        self.per_scale.iter().copied().max().unwrap_or(0)
    }
}

/// The scales below the largest are padded this much over what each alone needs: the
/// scales' leaks add up (1.0 doubled the demo's error at d = 20 against a uniform padding's;
/// 1.5 gave the same as it).
const SCALE_MARGIN: f64 = 1.5;

/// The padding, in units of a scale's wavelength, that makes a map of `d` directions
/// exact to 2.5e-3 (see the module's notes).
pub fn exact_pad_wavelengths(p: &FilterParams, d: u32) -> f64 {
    // The raised cosine's half-maximum (π/d) is the Gaussian's at θ/σθ ≈ 1.2.
    let ratio = match p.spread {
        Spread::Gaussian => p.dtheta_on_sigma,
        Spread::Cosine => 1.2,
    };
    let sigma_theta = PI / (d.max(1) as f64 * ratio);
    if sigma_theta > PI / 2.0 {
        2.5
    } else {
        1.25 + 1.0 / (2.0 * PI * sigma_theta)
    }
}

/// The exact padding of a map of `d` directions with `p` (wavelengths in the frame's
/// pixels): [`exact_pad_wavelengths`] `k` of the largest wavelength for the largest scale;
/// `SCALE_MARGIN · k` of its own wavelength (at most the largest scale's padding) for each
/// decimated scale below it, and of the largest full-size scale's for the full-size ones.
pub fn exact_padding(p: &FilterParams, d: u32) -> Padding {
    let k = exact_pad_wavelengths(p, d);
    let n = p.nscale as usize;
    let wavelength = |s: usize| p.min_wavelength * p.mult.powi(s as i32);
    let top = (k * p.max_wavelength()).ceil() as usize;
    // Padded frames are multiples of MAX_DECIMATION, so only the wavelength decides.
    let m = MAX_DECIMATION;
    let full_top = (0..n).rev().find(|&s| decimation(m, m, p, s) == 1);
    let per_scale = (0..n)
        .map(|s| {
            let own = match full_top {
                Some(f) if s <= f => wavelength(f),
                _ => wavelength(s),
            };
            if s + 1 == n || full_top == Some(n - 1) {
                top
            } else {
                ((SCALE_MARGIN * k * own).ceil() as usize).min(top)
            }
        })
        .collect();
    Padding { per_scale }
}

impl Padding {
    /// This padding as a `width × height` frame's spectra can take it. Which scales stay at
    /// full size depends on the padded frame's divisibility, which [`exact_padding`] cannot
    /// know; the full-size scales share one spectrum, so each of them takes the largest of
    /// their paddings (repeated while that turns another scale full-size; at worst one
    /// padding for all). A padding no FFT frame can hold is returned as it is, for
    /// [`Padding::bands`] to refuse.
    pub fn fitted(mut self, width: usize, height: usize, p: &FilterParams) -> Padding {
        let n = self.per_scale.len();
        for _ in 0..=n {
            let mut full = Vec::with_capacity(n);
            for (s, &pad) in self.per_scale.iter().enumerate() {
                match fft_size(width, height, pad) {
                    Ok((pw, ph)) if decimation(pw, ph, p, s) == 1 => full.push(s),
                    Ok(_) => {}
                    Err(_) => return self,
                }
            }
            let top = full.iter().map(|&s| self.per_scale[s]).max().unwrap_or(0);
            let mut changed = false;
            for &s in &full {
                changed |= self.per_scale[s] != top;
                self.per_scale[s] = top;
            }
            if !changed {
                return self;
            }
        }
        Padding::uniform(self.largest(), n as u32)
    }

    /// For a `width × height` frame, the band each scale's spectrum keeps
    /// ([`Spectrum::into_band`]): a scale alone on its padding keeps only its decimation's
    /// band, the scales sharing one (the full-size ones) the whole spectrum. Refused with
    /// an error naming `pad` where an FFT frame would be too large ([`fft_size`]).
    pub fn bands(&self, width: usize, height: usize, p: &FilterParams) -> Result<Vec<usize>> {
        let mut bands = Vec::with_capacity(self.per_scale.len());
        for (s, &pad) in self.per_scale.iter().enumerate() {
            let (pw, ph) = fft_size(width, height, pad)?;
            let alone = self.per_scale.iter().filter(|&&o| o == pad).count() == 1;
            bands.push(if alone { decimation(pw, ph, p, s) } else { 1 });
        }
        Ok(bands)
    }

    /// Each scale's spectrum of `depth`, for [`phase_symmetry_scales`](super::phase_symmetry_scales):
    /// one transform per distinct padding (for sizes from users: fallible, bounded).
    pub fn spectra(&self, depth: &Plane, p: &FilterParams) -> Result<Vec<Arc<Spectrum>>> {
        let bands = self.bands(depth.width, depth.height, p)?;
        let mut out: Vec<Arc<Spectrum>> = Vec::with_capacity(bands.len());
        for (s, (&pad, &band)) in self.per_scale.iter().zip(&bands).enumerate() {
            match (0..s).find(|&i| self.per_scale[i] == pad) {
                Some(i) => out.push(out[i].clone()),
                None => out.push(Arc::new(Spectrum::try_new(depth, pad)?.into_band(band)?)),
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn padding_grows_with_d_and_with_each_scale_s_wavelength() {
        let p = FilterParams {
            min_wavelength: 70.0,
            ..FilterParams::default()
        };
        let k: Vec<f64> = (1..=20).map(|d| exact_pad_wavelengths(&p, d)).collect();
        assert_eq!(k[0], 2.5);
        assert!(k[1..].windows(2).all(|w| w[0] < w[1]), "{k:?}");
        assert!((k[19] - (1.25 + 20.0 * 1.2 / (2.0 * PI * PI))).abs() < 1e-12);
        // 70 px: scale 0 at full size, the rest decimated, each padded for itself.
        let pad = exact_padding(&p, 20).per_scale;
        let w = |s: i32| 70.0 * 2.1f64.powi(s);
        for (s, &pad) in pad.iter().enumerate().take(3) {
            assert_eq!(pad, (SCALE_MARGIN * k[19] * w(s as i32)).ceil() as usize);
        }
        assert_eq!(pad[3], (k[19] * p.max_wavelength()).ceil() as usize);
        assert!(pad.windows(2).all(|w| w[0] < w[1]), "{pad:?}");
        // Without multirate every scale is full-size: one padding.
        let one = exact_padding(
            &FilterParams {
                multirate: false,
                ..p
            },
            20,
        );
        assert!(one.is_uniform(), "{one:?}");
        assert_eq!(one.largest(), pad[3]);
    }
}
