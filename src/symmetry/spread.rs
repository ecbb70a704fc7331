//! The angular spread of a filter (the paper's Gaussian or Kovesi's raised cosine): its
//! closed form in `f64`, and the vectorised `f32` evaluation per frequency angle that the
//! kernel uses, with the other hot loops (the filter product and the accumulation of
//! responses) compiled twice, generic and AVX2, and chosen at run time.

use super::params::{FilterParams, Spread};
use crate::fft::C32;
use std::f64::consts::PI;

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

/// One orientation's angular spread, evaluated per frequency from its angle.
#[derive(Clone, Copy)]
pub(super) struct SpreadFn {
    /// Orientation in [0, 2π).
    a: f32,
    inv2s2: f32,
    /// Multiplies every weight.
    pub gain: f32,
    half_d: f32,
    kind: Spread,
}

impl SpreadFn {
    pub fn new(a: f64, d: u32, p: &FilterParams) -> SpreadFn {
        let sigma = ((PI / d as f64) / p.dtheta_on_sigma) as f32;
        SpreadFn {
            a: a.rem_euclid(2.0 * PI) as f32,
            inv2s2: 1.0 / (2.0 * sigma * sigma),
            gain: 1.0,
            half_d: d as f32 / 2.0,
            kind: p.spread,
        }
    }

    pub fn with_gain(self, gain: f32) -> SpreadFn {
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
    pub fn bound(&self, centre: f32, half_width: f32) -> f32 {
        let x = (self.difference(centre).abs() - half_width).max(0.0);
        match self.kind {
            Spread::Gaussian => self.gaussian_of(x),
            Spread::Cosine => self.cosine_of(x),
        }
    }

    /// The weights of a run of angles into `out`; returns their largest.
    pub fn fill(&self, phi: &[f32], out: &mut [f32]) -> f32 {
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
pub(super) fn peak(v: &[f32]) -> f32 {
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
pub(super) fn filter_column(out: &mut [C32], f: &[C32], r: &[f32], s: &[f32]) {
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
pub(super) fn accumulate(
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

thread_local! {
    /// This thread's buffers for a run of spread weights and the filtered column they make
    /// (pass 1 and the decimated response), kept from one call to the next.
    pub(super) static COLUMN: std::cell::RefCell<(Vec<f32>, Vec<C32>)> =
        const { std::cell::RefCell::new((Vec::new(), Vec::new())) };
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::symmetry::radial_bank;

    thread_local! {
        /// Makes this thread's calls take the generic builds (see `has_avx2`).
        pub static GENERIC_ONLY: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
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
    fn spread_closed_forms() {
        // Gaussian spread: σθ = (π/d)/1.2, value exp(-1/2) one σ away.
        let sigma = (PI / 4.0) / 1.2;
        assert!((angular_spread(sigma, 4, 1.2, Spread::Gaussian) - (-0.5f64).exp()).abs() < 1e-12);
        // The raised cosine is 0 from dθ = 2π/d on, 1 at dθ = 0.
        assert_eq!(angular_spread(2.0 * PI / 4.0, 4, 1.2, Spread::Cosine), 0.0);
        assert_eq!(angular_spread(0.0, 4, 1.2, Spread::Cosine), 1.0);
        assert!((angle_difference(0.1, 2.0 * PI - 0.1) - 0.2).abs() < 1e-12);
        assert!((angle_difference(-3.0, 3.0) - (2.0 * PI - 6.0)).abs() < 1e-12);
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
}
