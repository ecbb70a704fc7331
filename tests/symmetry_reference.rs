//! `caustics::symmetry::phase_symmetry` against a slow, obvious f64 evaluation of the paper's
//! eq. 1 / appendix A (tests/common/mod.rs): every filter built from its closed form at each
//! DFT frequency, applied with the DFT by its definition, Kovesi's noise threshold recomputed
//! from scratch. Small frames (24×20, 16×16, odd 15×13), with and without zero padding.

mod common;

use caustics::control::Control;
use caustics::fft;
use caustics::symmetry::{
    self, angle_difference, angular_spread, log_gabor, lowpass, phase_symmetry, radial_bank,
    FilterParams, Spectrum, Spread,
};
use caustics::Plane;
use common::*;
use std::f64::consts::PI;

/// A frame with something for every orientation: an off-centre blob, a bright ridge at 30°,
/// a dark valley at 120°, a dark notch and a little noise; nothing in it is symmetric under transposition, so a
/// swapped axis anywhere shows. Values are rounded to f32 so the engine and the reference
/// analyse exactly the same numbers.
fn scene(w: usize, h: usize, seed: u64) -> Vec<f64> {
    let mut rng = Rng(seed);
    let mut v = vec![0.0; w * h];
    let (s, c) = 30f64.to_radians().sin_cos();
    for y in 0..h {
        for x in 0..w {
            let (fx, fy) = (x as f64, y as f64);
            let blob = 0.7
                * (-((fx - 0.35 * w as f64).powi(2) + (fy - 0.4 * h as f64).powi(2)) / 8.0).exp();
            let dist = -(fx - 0.6 * w as f64) * s - (fy - 0.6 * h as f64) * c;
            let ridge = 0.4 * (-dist * dist / 2.0).exp();
            let (s2, c2) = 120f64.to_radians().sin_cos();
            let dist2 = -(fx - 0.3 * w as f64) * s2 - (fy - 0.75 * h as f64) * c2;
            let valley = -0.35 * (-dist2 * dist2 / 1.5).exp();
            let notch = if (fx - 0.75 * w as f64).powi(2) + (fy - 0.25 * h as f64).powi(2) < 5.0 {
                -0.3
            } else {
                0.0
            };
            v[y * w + x] =
                ((0.3 + blob + ridge + valley + notch + 0.02 * rng.normal()) as f32) as f64;
        }
    }
    v
}

fn plane(v: &[f64], w: usize, h: usize) -> Plane {
    Plane {
        width: w,
        height: h,
        data: v.iter().map(|&x| x as f32).collect(),
    }
}

fn params(nscale: u32, spread: Spread, k: f64, fixed: Option<f64>, polarity: i32) -> FilterParams {
    FilterParams {
        nscale,
        min_wavelength: 3.0,
        mult: 2.1,
        sigma_onf: 0.55,
        dtheta_on_sigma: 1.2,
        spread,
        k,
        noise_threshold: fixed,
        epsilon: 0.01,
        polarity,
        // Any further option (e.g. multirate) at its default: on frames this small no scale
        // is decimated, so the default path is the exact one.
        ..FilterParams::default()
    }
}

struct Case {
    w: usize,
    h: usize,
    pad: usize,
    d: u32,
    theta: f64,
    p: FilterParams,
}

/// Tolerance on S. Sources of difference: the engine's filters are f32 (relative rounding
/// 6e-8), its FFT is f32 (error ≈ ε·log2 N ≈ 6e-8 × 10 relative to the signal's norm, per
/// transform), and it accumulates e, o and A in f32 over up to 80 filters. With depth values
/// ≈ 1 the responses carry absolute errors of about 1e-6, and S divides Σ(|e|−|o|) − T by
/// ΣA + ε with ε = 0.01, so an error of n·1e-6 in the sums is at most ≈ 1e-4 in S for the
/// 80-filter case and far less wherever ΣA ≫ ε. Measured worst case over all the cases below:
/// 4.8e-7 (15×13, pad 0, d = 1; see the `MEASURED` lines with --nocapture); 1e-5 leaves a
/// factor of 20 and still catches any formula mistake (a wrong σθ, frequency grid, sign,
/// crop offset or threshold moves S by more than 1e-3).
const S_TOL: f64 = 1e-5;

/// Relative tolerance on T: the median of f32 amplitudes (each within ~1e-6 relative of the
/// f64 ones) and a few f64 operations; a wrong constant (ln 4, √(π/2), the geometric sum) is
/// off by more than 1e-2.
const T_REL_TOL: f64 = 1e-4;

fn check(case: &Case) -> f64 {
    let Case {
        w,
        h,
        pad,
        d,
        theta,
        p,
    } = *case;
    let mut depth = scene(w, h, (w * 1000 + h * 10 + pad) as u64);
    if p.polarity == -1 {
        // Dark features: the negated scene has as many as the scene has bright ones.
        depth.iter_mut().for_each(|v| *v = 1.0 - *v);
    }
    let spec = Spectrum::new(&plane(&depth, w, h), pad);
    let (pw, ph) = spec.padded_size();
    for s in 0..p.nscale as usize {
        // Frames this small never run a scale decimated: the engine's path here is exact.
        assert_eq!(
            symmetry::decimation(pw, ph, &p, s),
            1,
            "scale {s} decimated"
        );
    }
    let got = phase_symmetry(&spec, &p, d, theta, &Control::default()).unwrap();
    // The reference analyses the frame the engine padded to (its size rule is checked in
    // `padded_and_unpadded_sizes`), with the depth at (pad, pad).
    let want = reference_symmetry(
        &depth,
        w,
        h,
        pad,
        spec.padded_size(),
        &p,
        d,
        theta,
        &NaiveDft,
    );
    assert_eq!((got.map.width, got.map.height), (w, h));
    assert_eq!(got.thresholds.len(), d as usize);
    for (o, (&t, &tr)) in got.thresholds.iter().zip(&want.thresholds).enumerate() {
        assert!(
            (t - tr).abs() <= T_REL_TOL * tr.abs().max(1e-12),
            "{w}×{h} pad {pad} d {d}: T[{o}] = {t}, reference {tr}"
        );
    }
    for (o, &a) in got.orientations.iter().enumerate() {
        let want_deg = (theta + o as f64 * 180.0 / d as f64).rem_euclid(360.0);
        assert!(
            (a - want_deg).abs() < 1e-9,
            "orientation {o}: {a} vs {want_deg}"
        );
    }
    let mut worst = (0.0f64, 0usize);
    for i in 0..w * h {
        let e = (got.map.data[i] as f64 - want.map[i]).abs();
        if e > worst.0 {
            worst = (e, i);
        }
    }
    assert!(
        worst.0 <= S_TOL,
        "{w}×{h} pad {pad} d {d} θ {theta} {:?} k {} T {:?} polarity {}: S differs by {:.3e} at \
         ({}, {}) (engine {}, reference {})",
        p.spread,
        p.k,
        p.noise_threshold,
        p.polarity,
        worst.0,
        worst.1 % w,
        worst.1 / w,
        got.map.data[worst.1],
        want.map[worst.1]
    );
    // The map must be non-trivial, or the comparison proves little.
    let nonzero = want.map.iter().filter(|&&v| v > 1e-3).count();
    assert!(
        nonzero * 50 >= w * h,
        "{w}×{h}: the reference map is almost empty ({nonzero} pixels); pick another case"
    );
    eprintln!(
        "MEASURED {w}×{h} pad {pad} d {d} {:?} polarity {} T {:?}: max |ΔS| = {:.2e} ({} of {} \
         pixels > 1e-3)",
        p.spread,
        p.polarity,
        p.noise_threshold,
        worst.0,
        nonzero,
        w * h
    );
    worst.0
}

#[test]
fn naive_dft_matches_its_definition_and_inverts() {
    // The reference's own transform against the O(N²) double sum (f64: agreement to 1e-12
    // relative to the signal's size, ~N·ε).
    let (w, h) = (7, 5);
    let mut rng = Rng(7);
    let data: Vec<C64> = (0..w * h)
        .map(|_| C64::new(rng.normal(), rng.normal()))
        .collect();
    let want = dft2_definition(&data, w, h, -1.0);
    let mut got = data.clone();
    NaiveDft.forward(&mut got, w, h);
    for (a, b) in got.iter().zip(&want) {
        assert!((a - b).norm() < 1e-11, "{a} vs {b}");
    }
    NaiveDft.inverse(&mut got, w, h);
    for (a, b) in got.iter().zip(&data) {
        assert!((a / (w * h) as f64 - b).norm() < 1e-12);
    }
    // And rustfft in f64 agrees with it (the f64 reference of tests/extremes_sizes.rs).
    let mut r = data.clone();
    RustFft64.forward(&mut r, w, h);
    for (a, b) in r.iter().zip(&want) {
        assert!((a - b).norm() < 1e-11);
    }
}

#[test]
fn closed_form_filters() {
    // Scalar filter functions against their closed forms, to f64 round-off (1e-12).
    for &f0 in &[1.0 / 3.0, 1.0 / 6.3, 0.02] {
        for i in 0..=100 {
            let r = i as f64 * 0.5 / 100.0 * std::f64::consts::SQRT_2;
            let want = radial_closed_form(r, f0, 0.55);
            let got = log_gabor(r, f0, 0.55) * lowpass(r);
            assert!((got - want).abs() < 1e-12, "r {r} f0 {f0}: {got} vs {want}");
        }
    }
    assert_eq!(log_gabor(0.0, 0.1, 0.55), 0.0, "zero at DC");
    assert!(
        (lowpass(0.4) - 0.5).abs() < 1e-15,
        "Butterworth: half at its cutoff 0.4"
    );
    // (0.5/0.4)^20 = 86.7: the corners of the spectrum are attenuated ~88×.
    assert!((lowpass(0.5) - 1.0 / (1.0 + 1.25f64.powi(20))).abs() < 1e-15);
    for d in [1u32, 3, 6, 20] {
        for i in 0..=64 {
            let dt = PI * i as f64 / 64.0;
            for spread in [Spread::Gaussian, Spread::Cosine] {
                let got = angular_spread(dt, d, 1.2, spread);
                let want = spread_closed_form(dt, d, 1.2, spread);
                assert!((got - want).abs() < 1e-12, "d {d} dθ {dt} {spread:?}");
            }
        }
        // The paper's σθ: one σ away the Gaussian is exp(-1/2).
        let sigma = (PI / d as f64) / 1.2;
        if sigma <= PI {
            assert!(
                (angular_spread(sigma, d, 1.2, Spread::Gaussian) - (-0.5f64).exp()).abs() < 1e-12
            );
        }
    }
    // Angle differences wrap to [0, π] and agree with the |atan2(ds, dc)| form.
    let mut rng = Rng(11);
    for _ in 0..1000 {
        let a = (rng.uniform() - 0.5) * 8.0 * PI;
        let b = (rng.uniform() - 0.5) * 8.0 * PI;
        let got = angle_difference(a, b);
        assert!((0.0..=PI + 1e-12).contains(&got));
        assert!((got - angular_distance(a, b)).abs() < 1e-9, "{a} {b}");
    }
}

#[test]
fn radial_bank_matches_closed_form_at_every_dft_frequency() {
    let p = params(4, Spread::Gaussian, 2.0, None, 0);
    for &(w, h) in &[(24usize, 20usize), (15, 14), (16, 16), (35, 30)] {
        let bank = radial_bank(w, h, &p);
        assert_eq!(bank.radial.len(), 4);
        for kx in 0..w {
            for ky in 0..h {
                // Transposed layout (kx-major), see caustics::fft.
                let i = kx * h + ky;
                let (fx, fy) = (freq(kx, w), freq(ky, h));
                let r = fx.hypot(fy);
                for s in 0..4 {
                    let f0 = 1.0 / (3.0 * 2.1f64.powi(s));
                    let want = radial_closed_form(r, f0, 0.55);
                    let got = bank.radial[s as usize][i] as f64;
                    // Stored as f32: half an ulp, 6e-8 relative (1.2e-7 allows a differently
                    // rounded f64 intermediate); 1e-38 covers f32 underflow of tiny tails.
                    assert!(
                        (got - want).abs() <= 1.2e-7 * want + 1e-38,
                        "{w}×{h} bin ({kx},{ky}) scale {s}: {got} vs {want}"
                    );
                }
                // Angle atan2(-fy, fx) stored as f32: |error| ≤ π·6e-8 ≈ 2e-7.
                let want = (-fy).atan2(fx);
                assert!(
                    (bank.angle[i] as f64 - want).abs() < 4e-7,
                    "{w}×{h} angle at ({kx},{ky}): {} vs {want}",
                    bank.angle[i]
                );
            }
        }
    }
}

#[test]
fn padded_and_unpadded_sizes() {
    // Without padding a side keeps its size (periodic analysis, even for a prime side); with
    // padding it is side + 2·pad rounded up to the smallest 7-smooth multiple of 8. The
    // analysed frame and the map keep the depth's size; the frame sits at (pad, pad).
    for &(w, h, pad) in &[
        (24usize, 20usize, 0usize),
        (24, 20, 5),
        (16, 16, 0),
        (16, 16, 4),
        (15, 13, 0),
        (15, 13, 3),
        (1, 1, 0),
        (1, 9, 2),
        (11, 17, 3),
    ] {
        let depth = plane(&scene(w, h, 3), w, h);
        let spec = Spectrum::new(&depth, pad);
        let want = (
            documented_padded_side(w, pad),
            documented_padded_side(h, pad),
        );
        assert_eq!(spec.padded_size(), want, "{w}×{h} pad {pad}");
        assert_eq!((spec.frame_width, spec.frame_height), (w, h));
        assert_eq!((spec.offset_x, spec.offset_y), (pad, pad));
        let m = phase_symmetry(
            &spec,
            &params(3, Spread::Gaussian, 2.0, None, 0),
            2,
            0.0,
            &Control::default(),
        )
        .unwrap();
        assert_eq!((m.map.width, m.map.height), (w, h));
        assert_eq!(m.fft_count, 2 * 3, "one inverse FFT per filter");
    }
    // 15×13 with pad 0 is analysed periodically as it is (13 is prime: no zero row added).
    assert_eq!(
        Spectrum::new(&Plane::new(15, 13), 0).padded_size(),
        (15, 13)
    );
    assert_eq!(
        Spectrum::new(&Plane::new(15, 13), 1).padded_size(),
        (24, 16)
    );
    for n in 1..3000 {
        assert_eq!(
            fft::next_fast_size(n),
            smooth_at_least(n),
            "next_fast_size({n})"
        );
        assert_eq!(fft::is_fast_size(n), is_smooth(n), "is_fast_size({n})");
    }
}

#[test]
fn unpadded_frames_match_reference() {
    // pad 0 on 7-smooth sizes: the periodic analysis of the frame itself.
    let g = Spread::Gaussian;
    let c = Spread::Cosine;
    for case in [
        Case {
            w: 24,
            h: 20,
            pad: 0,
            d: 1,
            theta: 0.0,
            p: params(4, g, 2.0, None, 0),
        },
        Case {
            w: 24,
            h: 20,
            pad: 0,
            d: 3,
            theta: 17.0,
            p: params(4, c, 2.0, None, 0),
        },
        Case {
            w: 16,
            h: 16,
            pad: 0,
            d: 20,
            theta: 5.0,
            p: params(3, g, 0.0, None, 0),
        },
        Case {
            w: 16,
            h: 16,
            pad: 0,
            d: 3,
            theta: 100.0,
            p: params(4, g, 2.0, Some(0.01), 1),
        },
        Case {
            w: 24,
            h: 20,
            pad: 0,
            d: 20,
            theta: 0.0,
            p: params(3, c, 2.0, Some(0.0), -1),
        },
    ] {
        check(&case);
    }
}

#[test]
fn padded_frames_match_reference() {
    // pad > 0: the reference analyses the zero-padded (and 7-smooth-rounded) frame and crops;
    // the noise median is over the analysed frame only.
    let g = Spread::Gaussian;
    let c = Spread::Cosine;
    for case in [
        Case {
            w: 24,
            h: 20,
            pad: 5,
            d: 1,
            theta: 42.0,
            p: params(4, g, 2.0, None, 0),
        },
        Case {
            w: 24,
            h: 20,
            pad: 5,
            d: 20,
            theta: 0.0,
            p: params(4, g, 2.0, Some(0.001), 1),
        },
        Case {
            w: 16,
            h: 16,
            pad: 4,
            d: 1,
            theta: 0.0,
            p: params(4, c, 0.0, None, -1),
        },
        Case {
            w: 16,
            h: 16,
            pad: 8,
            d: 1,
            theta: 90.0,
            p: params(3, c, 2.0, Some(0.005), 0),
        },
    ] {
        check(&case);
    }
}

#[test]
fn odd_sizes_match_reference() {
    // 15×13: odd sides, 13 is not 7-smooth (padded to 14 even with pad 0), frequencies k/n.
    let g = Spread::Gaussian;
    let c = Spread::Cosine;
    for case in [
        Case {
            w: 15,
            h: 13,
            pad: 0,
            d: 1,
            theta: 0.0,
            p: params(4, g, 2.0, None, 0),
        },
        Case {
            w: 15,
            h: 13,
            pad: 0,
            d: 3,
            theta: 60.0,
            p: params(3, c, 2.0, Some(0.01), 1),
        },
        Case {
            w: 15,
            h: 13,
            pad: 3,
            d: 20,
            theta: 0.0,
            p: params(4, c, 0.0, None, 0),
        },
        Case {
            w: 15,
            h: 13,
            pad: 3,
            d: 1,
            theta: 10.0,
            p: params(4, g, 2.0, Some(0.0), -1),
        },
    ] {
        check(&case);
    }
}

#[test]
fn threshold_is_subtracted_once_per_orientation() {
    // With a fixed T, raising T by δ lowers the un-floored total by d·δ (once per orientation,
    // Kovesi), not d·nscale·δ (once per scale, as eq. 1a reads). Checked where S stays > 0.
    let (w, h) = (24, 20);
    let depth = scene(w, h, 99);
    let spec = Spectrum::new(&plane(&depth, w, h), 4);
    let d = 3;
    let p1 = params(4, Spread::Gaussian, 2.0, Some(0.0), 0);
    let p2 = FilterParams {
        noise_threshold: Some(0.002),
        ..p1
    };
    let s1 = phase_symmetry(&spec, &p1, d, 0.0, &Control::default()).unwrap();
    let s2 = phase_symmetry(&spec, &p2, d, 0.0, &Control::default()).unwrap();
    let r = reference_symmetry(&depth, w, h, 4, spec.padded_size(), &p1, d, 0.0, &NaiveDft);
    let mut checked = 0;
    for i in 0..w * h {
        if s2.map.data[i] > 0.05 {
            let drop = (s1.map.data[i] - s2.map.data[i]) as f64;
            let want = d as f64 * 0.002 / (r.total_amplitude[i] + 0.01);
            // f32 S: 1e-6 absolute covers rounding of both maps (values ≤ 1).
            assert!(
                (drop - want).abs() < 2e-6,
                "pixel {i}: drop {drop} vs {want}"
            );
            checked += 1;
        }
    }
    assert!(checked > 10, "only {checked} pixels above 0.05");
}

#[test]
fn dark_polarity_of_depth_is_bright_polarity_of_its_negation() {
    // −e − |o| of D is e − |o| of −D: negation is exact in floating point and every step is
    // odd or even in the input, so the maps must agree bit for bit (and so must T).
    for &(w, h, pad) in &[(24usize, 20usize, 0usize), (15, 13, 3)] {
        let depth = scene(w, h, 4);
        let neg: Vec<f64> = depth.iter().map(|v| -v).collect();
        for fixed in [None, Some(0.003)] {
            let p_dark = params(4, Spread::Gaussian, 2.0, fixed, -1);
            let p_bright = FilterParams {
                polarity: 1,
                ..p_dark
            };
            let a = phase_symmetry(
                &Spectrum::new(&plane(&depth, w, h), pad),
                &p_dark,
                3,
                12.0,
                &Control::default(),
            )
            .unwrap();
            let b = phase_symmetry(
                &Spectrum::new(&plane(&neg, w, h), pad),
                &p_bright,
                3,
                12.0,
                &Control::default(),
            )
            .unwrap();
            assert_eq!(a.thresholds, b.thresholds);
            assert!(
                a.map
                    .data
                    .iter()
                    .zip(&b.map.data)
                    .all(|(x, y)| x.to_bits() == y.to_bits()),
                "{w}×{h} pad {pad}: polarity −1 of D differs from +1 of −D"
            );
        }
    }
}

#[test]
fn median_is_numpys() {
    // Kovesi's MATLAB median / numpy's: the mean of the two middle values for even counts.
    assert_eq!(symmetry::median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
    assert_eq!(symmetry::median(&[5.0, 1.0, 3.0]), 3.0);
    let mut rng = Rng(5);
    for n in [1usize, 2, 3, 10, 11, 480] {
        let v: Vec<f32> = (0..n).map(|_| rng.uniform() as f32).collect();
        let want = median_f64(&v.iter().map(|&x| x as f64).collect::<Vec<_>>());
        assert_eq!(symmetry::median(&v), want, "n = {n}");
    }
}
