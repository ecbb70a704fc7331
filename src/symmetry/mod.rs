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
//!
//! One file per part of the computation: `params` ([`FilterParams`]), `spectrum` (the padded
//! frame's [`Spectrum`]), `padding` (the exact padding, [`exact_padding`]), `bank` ([`radial_bank`] and its cache), `spread` (the angular
//! spread, with the loops built for AVX2), `kernel` ([`phase_symmetry`]) and `passes` (its
//! two passes), `multirate` ([`decimation`] and the interpolation back), `median` (of the
//! noise estimate) and `theta` ([`search_theta`]).

mod bank;
mod kernel;
mod median;
mod multirate;
mod padding;
mod params;
mod passes;
mod spectrum;
mod spread;
mod theta;

pub use bank::{log_gabor, lowpass, radial_bank, try_radial_bank, RadialBank};
pub use kernel::{phase_symmetry, phase_symmetry_scales, EmptyReason, SymmetryMap, PRODUCT_BUDGET};
pub use median::median;
pub use multirate::{decimation, DECIMATED_MAX_F0, DECIMATION_DROP};
pub use padding::{exact_pad_wavelengths, exact_padding, Padding};
pub use params::{validate_d, FilterParams, Spread, MAX_DIRECTIONS, MAX_SCALES};
pub use passes::NEGLIGIBLE_FILTER;
pub use spectrum::{fft_size, padded_side, Spectrum, MAX_DECIMATION, MAX_FFT_PIXELS};
pub use spread::{angle_difference, angular_spread, exp_neg};
pub use theta::{search_theta, theta_score, ThetaResult, ThetaSearch};

/// Empties the radial bank cache and drops the spare product buffer (the pipeline's reset).
pub fn clear_caches() {
    bank::clear_banks();
    kernel::clear_spare_products();
}

/// The largest |a − b| between two maps of one frame (the padding rules' accuracy, and the
/// kernel's and the multirate tests').
pub fn max_abs_diff(a: &SymmetryMap, b: &SymmetryMap) -> f32 {
    a.map
        .data
        .iter()
        .zip(&b.map.data)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0f32, f32::max)
}
