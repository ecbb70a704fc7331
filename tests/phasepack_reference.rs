//! The raised-cosine variant of `phase_symmetry` against phasepack 1.5's `phasesym`
//! (Kovesi's code in Python, float64). Reference numbers come from
//! `tests/data/make_phasepack_reference.py` and are committed as small f32 fixtures, so this
//! test needs no Python.
//!
//! How the two are lined up:
//! - ε = 1e-4 (phasepack's hard-coded epsilon) is passed to ours;
//! - phasepack's orientations are `i·π/norient` from 0: ours with θ* = 0;
//! - even sizes only (32×32, 48×40): for odd sizes phasepack's frequency grid is k/(n−1),
//!   ours k/n;
//! - pad = 0: phasepack analyses the image periodically and takes the noise median over the
//!   whole image; with pad 0 our analysed frame is the whole (periodic) image too;
//! - the median is numpy's (mean of the two middle values), as ours.
//!
//! phasepack also floors its automatic T at ε (ours does not); every automatic case here has
//! T > 1e-2, so that floor never acts (checked below).

use caustics::control::Control;
use caustics::symmetry::{phase_symmetry, FilterParams, Spectrum, Spread};
use caustics::Plane;
use serde_json::Value;
use std::path::PathBuf;

fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

fn read_f32(name: &str) -> Vec<f32> {
    let bytes = std::fs::read(data_dir().join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(bytes.len() % 4, 0, "{name}: not whole f32s");
    bytes
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

fn manifest() -> Value {
    let text = std::fs::read_to_string(data_dir().join("phasepack_reference.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// Tolerance on S (values in [0, 1]). phasepack is float64; ours runs f32 filters and FFTs
/// and accumulates in f32, giving S errors of ~1e-7..1e-6 on these frames (the f64 reference
/// of tests/symmetry_reference.rs measures ≤ 5e-7 on similar ones). The brief expects
/// "~1e-5 with f32"; measured here: 1.4e-6 worst over the 8 cases (b_s3_o2_fixed; printed
/// with --nocapture). 1e-5 keeps a ×7 margin and is 1000× below any formula difference (e.g. Gaussian instead
/// of cosine spread, a k/(n−1) grid, or T per scale, each move S by > 1e-2).
const S_TOL: f64 = 1e-5;

/// Relative tolerance on phasepack's returned T (its last orientation's threshold): the
/// medians of f32 and f64 amplitudes differ by ~1e-6 relative.
const T_REL_TOL: f64 = 1e-4;

#[test]
fn cosine_spread_matches_phasepack_phasesym() {
    let m = manifest();
    assert_eq!(m["epsilon"].as_f64(), Some(1e-4));
    let mut worst_overall = 0.0f64;
    let cases = m["cases"].as_array().unwrap();
    assert!(cases.len() >= 8);
    let mut seen_orients = std::collections::BTreeSet::new();
    let mut seen_scales = std::collections::BTreeSet::new();
    let (mut fixed, mut auto) = (0, 0);
    for case in cases {
        let name = case["name"].as_str().unwrap();
        let input = &m["inputs"][case["input"].as_str().unwrap()];
        let (w, h) = (
            input["width"].as_u64().unwrap() as usize,
            input["height"].as_u64().unwrap() as usize,
        );
        assert!(
            w % 2 == 0 && h % 2 == 0,
            "phasepack's grid matches ours for even sizes only"
        );
        let depth = Plane {
            width: w,
            height: h,
            data: read_f32(input["file"].as_str().unwrap()),
        };
        assert_eq!(depth.data.len(), w * h);
        let want = read_f32(case["output"].as_str().unwrap());
        let nscale = case["nscale"].as_u64().unwrap() as u32;
        let norient = case["norient"].as_u64().unwrap() as u32;
        let noise = case["noise_method"].as_f64().unwrap();
        let p = FilterParams {
            nscale,
            min_wavelength: m["min_wavelength"].as_f64().unwrap(),
            mult: m["mult"].as_f64().unwrap(),
            sigma_onf: m["sigma_onf"].as_f64().unwrap(),
            spread: Spread::Cosine,
            k: case["k"].as_f64().unwrap(),
            noise_threshold: (noise >= 0.0).then_some(noise),
            epsilon: 1e-4,
            polarity: case["polarity"].as_i64().unwrap() as i32,
            ..FilterParams::default()
        };
        seen_orients.insert(norient);
        seen_scales.insert(nscale);
        if noise >= 0.0 {
            fixed += 1
        } else {
            auto += 1
        }
        let spec = Spectrum::new(&depth, 0);
        assert_eq!(
            spec.padded_size(),
            (w, h),
            "pad 0 must analyse the image as it is"
        );
        let got = phase_symmetry(&spec, &p, norient, 0.0, &Control::default()).unwrap();
        let t_ref = case["last_threshold"].as_f64().unwrap();
        let t = *got.thresholds.last().unwrap();
        if noise < 0.0 {
            assert!(
                t_ref > 1e-3,
                "{name}: phasepack's ε floor on the automatic T would act"
            );
        }
        assert!(
            (t - t_ref).abs() <= T_REL_TOL * t_ref,
            "{name}: T = {t}, phasepack {t_ref}"
        );
        let mut worst = (0.0f64, 0usize);
        for (i, (&a, &b)) in got.map.data.iter().zip(&want).enumerate() {
            let e = (a as f64 - b as f64).abs();
            if e > worst.0 {
                worst = (e, i);
            }
        }
        let nonzero = want.iter().filter(|&&v| v > 1e-3).count();
        eprintln!(
            "MEASURED {name} ({w}×{h}, nscale {nscale}, norient {norient}): max |ΔS| = {:.2e}, \
             T {t:.6} vs {t_ref:.6}, {nonzero} pixels > 1e-3",
            worst.0
        );
        assert!(
            nonzero * 20 > w * h,
            "{name}: the reference is nearly empty"
        );
        assert!(
            worst.0 <= S_TOL,
            "{name}: S differs from phasepack by {:.3e} at ({}, {}): ours {}, phasepack {}",
            worst.0,
            worst.1 % w,
            worst.1 / w,
            got.map.data[worst.1],
            want[worst.1]
        );
        worst_overall = worst_overall.max(worst.0);
    }
    // The fixture covers what the brief asks for.
    assert!(seen_scales.contains(&3) && seen_scales.contains(&4));
    assert!([1, 2, 6].iter().all(|o| seen_orients.contains(o)));
    assert!(fixed >= 2 && auto >= 2);
    eprintln!("MEASURED worst over all phasepack cases: {worst_overall:.2e}");
}

#[test]
fn gaussian_spread_is_not_phasepacks() {
    // The check above can fail: the paper's Gaussian spread on the same input differs from
    // phasepack's cosine by far more than the tolerance.
    let m = manifest();
    let case = &m["cases"][2];
    let input = &m["inputs"][case["input"].as_str().unwrap()];
    let (w, h) = (
        input["width"].as_u64().unwrap() as usize,
        input["height"].as_u64().unwrap() as usize,
    );
    let depth = Plane {
        width: w,
        height: h,
        data: read_f32(input["file"].as_str().unwrap()),
    };
    let want = read_f32(case["output"].as_str().unwrap());
    let p = FilterParams {
        nscale: case["nscale"].as_u64().unwrap() as u32,
        min_wavelength: 3.0,
        spread: Spread::Gaussian,
        epsilon: 1e-4,
        ..FilterParams::default()
    };
    let got = phase_symmetry(
        &Spectrum::new(&depth, 0),
        &p,
        case["norient"].as_u64().unwrap() as u32,
        0.0,
        &Control::default(),
    )
    .unwrap();
    let worst = got
        .map
        .data
        .iter()
        .zip(&want)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(
        worst > 1e-2,
        "Gaussian spread unexpectedly matches phasepack ({worst})"
    );
}
