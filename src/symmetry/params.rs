//! The parameters of the filter bank and of the symmetry measure, with their ranges.

use crate::{Error, Result};
use serde::{Deserialize, Serialize};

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
    /// Wavelength of the smallest scale. In pixels of the analysed frame for
    /// [`phase_symmetry`](super::phase_symmetry); the pipeline stores it as a fraction of the
    /// object's size (see `pipeline`).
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
    /// interpolate the response back (see [`decimation`](super::decimation)); off = every
    /// scale at full size.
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
