//! Extremes of the parameters and of the depth: d, α and k at and past the ends of their
//! ranges (a huge α also through the LDR export's clip and roll-off and through EXR), a noise
//! threshold that empties the map, degenerate depth maps (constant, one pixel, a step,
//! noise), luminance over 16 decades, and property tests over random filter parameters and
//! random edits. Every result is checked finite and, where it is a computation,
//! deterministic (run twice, same bits). Hostile inputs are in `extremes_inputs.rs`, sizes
//! and precision in `extremes_sizes.rs`.

// Tests start from the defaults and change what they exercise.
#![allow(clippy::field_reassign_with_default)]

mod common;
mod extremes_support;

use caustics::composite::{self, validate_alpha, CompositeParams, Layer};
use caustics::control::Control;
use caustics::depth::{self, DepthParams};
use caustics::edit::{EditParams, MapParams};
use caustics::io::{self, ExportOptions, Highlights};
use caustics::lens::Mode;
use caustics::pipeline;
use caustics::projection::{validate_quad, PlacedPlane, Quad};
use caustics::raster::luminance;
use caustics::symmetry::{self, phase_symmetry, EmptyReason, FilterParams, Spectrum, Spread};
use caustics::{Error, Image, Plane, Rect};
use common::*;
use extremes_support::*;
use proptest::prelude::*;

// ----------------------------------------------------------------------------------------
// Helpers
// ----------------------------------------------------------------------------------------

fn blob(w: usize, h: usize) -> Plane {
    let e = ellipsoid(
        w,
        h,
        w as f64 * 0.45,
        h as f64 * 0.5,
        w as f64 * 0.3,
        h as f64 * 0.2,
        20.0,
    );
    Plane {
        width: w,
        height: h,
        data: e.iter().map(|&v| v as f32).collect(),
    }
}

// ----------------------------------------------------------------------------------------
// d, α, k and thresholds
// ----------------------------------------------------------------------------------------

#[test]
fn d_1_and_20_work_0_and_21_are_refused_clearly() {
    let depth = blob(40, 32);
    let p = FilterParams::default();
    for d in [1, 20] {
        let m = sym_checked(&depth, 12, &p, d, 0.0);
        assert_eq!(m.orientations.len(), d as usize);
        assert!(m.map.max() > 0.1, "d = {d}: empty map");
    }
    for d in [0, 21] {
        let e =
            phase_symmetry(&Spectrum::new(&depth, 4), &p, d, 0.0, &Control::default()).unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, Error::Parameter { name: "d", .. }), "{msg}");
        assert!(
            msg.contains("number of directions") && msg.contains("1..=20"),
            "{msg}"
        );
        assert!(symmetry::validate_d(d).is_err());
        let mut ep = EditParams::default();
        ep.maps[0].d = d;
        let msg = ep.validate().unwrap_err().to_string();
        assert!(
            msg.contains("maps[0].d") && msg.contains(&d.to_string()),
            "{msg}"
        );
    }
}

#[test]
fn alpha_zero_tiny_and_huge() {
    let mut rng = Rng(9);
    let img = Image::from_fn(24, 16, |_, _| {
        [
            rng.uniform() as f32,
            rng.uniform() as f32,
            rng.uniform() as f32,
            1.0,
        ]
    });
    let pl = PlacedPlane {
        rect: Rect::new(2, 2, 20, 12),
        plane: Plane::from_fn(20, 12, |x, y| ((x + 3 * y) % 5) as f32 / 4.0),
    };
    let cp = CompositeParams::default();
    // α = 0: bit-identical.
    let out = composite::composite(
        &img,
        &[Layer {
            alpha: 0.0,
            map: &pl,
        }],
        &cp,
    );
    assert!(same_bits(&out, &img));
    // α = 1e-6: ΔL = α·S' to f32 precision: the pixel's own rounding (≤ 1.2e-7·L per channel,
    // L ≤ 1 here) dominates, so a change of 1e-6 is resolved to ~30%.
    // α = 1e3: the added light dominates; the relative error of f32 rounding is ≈ 4e-7.
    for alpha in [1e-6f32, 1e3] {
        let out = composite::composite(&img, &[Layer { alpha, map: &pl }], &cp);
        for y in 0..16 {
            for x in 0..24 {
                let a = img.get(x, y);
                let b = out.get(x, y);
                assert!(b.iter().all(|v| v.is_finite()));
                let dl =
                    luminance([b[0], b[1], b[2]]) as f64 - luminance([a[0], a[1], a[2]]) as f64;
                let want = alpha as f64 * pl.at(x, y) as f64;
                // Three channels of ≤ 1 + α·S', each rounded to f32 (≤ 1.2e-7 relative, with
                // the luminance computed in f32 too).
                let tol = 3.0 * 1.2e-7 * (1.0 + want);
                assert!(
                    (dl - want).abs() <= tol,
                    "α {alpha} ({x},{y}): ΔL {dl} vs {want}"
                );
            }
        }
    }
    // The documented range: finite and in [0, 1e6].
    assert!(validate_alpha("alpha", 1e6).is_ok() && validate_alpha("alpha", 0.0).is_ok());
    for bad in [-1e-9, 1e6 * 1.0001, f64::NAN, f64::INFINITY] {
        let msg = validate_alpha("maps[0].alpha", bad)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("maps[0].alpha"), "{msg}");
    }
}

#[test]
fn huge_alpha_ldr_export_clips_or_rolls_off_and_exr_keeps_the_value() {
    let dir = tempfile::tempdir().unwrap();
    // Linear values below, at and above 1, up to what α = 1e3 produces.
    let vals = [0.25f32, 0.8, 1.0, 2.0, 1000.0, 1e3 + 0.3];
    let img = Image::from_fn(vals.len(), 1, |x, _| [vals[x], vals[x], vals[x], 1.0]);
    // EXR (float) keeps every value exactly.
    let exr = dir.path().join("hdr.exr");
    io::save_image(&exr, &img, &ExportOptions::default()).unwrap();
    assert!(same_bits(&io::load_image(&exr).unwrap().0, &img));
    // Documented roll-off: y = x up to the knee 0.8, then 0.8 + 0.2·(1 − e^{−(x−0.8)/0.2}),
    // so 1 → ≈0.926, 2 → ≈0.9995, asymptote 1; continuous and increasing.
    let roll = |x: f64| {
        if x <= 0.8 {
            x
        } else {
            0.8 + 0.2 * (1.0 - (-(x - 0.8) / 0.2).exp())
        }
    };
    assert!((Highlights::Rolloff.apply(1.0) as f64 - 0.926).abs() < 5e-4);
    assert!((Highlights::Rolloff.apply(2.0) as f64 - 0.9995).abs() < 1e-4);
    let mut prev = -1.0f32;
    for i in 0..4000 {
        let x = i as f32 * 0.001;
        let y = Highlights::Rolloff.apply(x);
        assert!(y >= prev && y <= 1.0, "roll-off not increasing at {x}");
        assert!((y as f64 - roll(x as f64)).abs() < 2e-6, "roll-off at {x}");
        prev = y;
        assert_eq!(Highlights::Clip.apply(x), x.min(1.0));
    }
    // 16-bit PNG: the decoded linear value equals the treated value to the 16-bit step
    // (≤ 1/65535 of the encoded value, ×2.4 slope of the sRGB curve near 1: 4e-5).
    for (hl, f) in [
        (Highlights::Clip, (|x: f64| x.min(1.0)) as fn(f64) -> f64),
        (Highlights::Rolloff, roll),
    ] {
        let png = dir.path().join(format!("ldr-{hl:?}.png"));
        let opts = ExportOptions {
            bits: Some(16),
            highlights: hl,
            ..Default::default()
        };
        io::save_image(&png, &img, &opts).unwrap();
        let (back, info) = io::load_image(&png).unwrap();
        assert_eq!(info.bits_per_sample, 16);
        for (x, &v) in vals.iter().enumerate() {
            let got = back.get(x, 0)[1] as f64;
            assert!(
                (got - f(v as f64)).abs() < 4e-5,
                "{hl:?} {v}: {got} vs {}",
                f(v as f64)
            );
        }
    }
}

#[test]
fn k_zero_and_twenty_scale_the_threshold_as_kovesi() {
    // T = μR + k σR with μR = τ'√(π/2), σR = τ'√((4−π)/2): T(k) is affine in k with
    // T(20)/T(0) = 1 + 20·√((4−π)/π) exactly (the same median in both runs).
    let mut rng = Rng(3);
    let mut depth = blob(48, 40);
    depth
        .data
        .iter_mut()
        .for_each(|v| *v += 0.01 * rng.normal() as f32);
    let p0 = FilterParams {
        k: 0.0,
        ..FilterParams::default()
    };
    let p20 = FilterParams { k: 20.0, ..p0 };
    let m0 = sym_checked(&depth, 12, &p0, 4, 10.0);
    let m20 = sym_checked(&depth, 12, &p20, 4, 10.0);
    let ratio = 1.0 + 20.0 * ((4.0 - std::f64::consts::PI) / std::f64::consts::PI).sqrt();
    for (a, b) in m0.thresholds.iter().zip(&m20.thresholds) {
        // f64 arithmetic on the same median: 1e-12 relative.
        assert!(
            (b / a - ratio).abs() < 1e-12 * ratio,
            "T ratio {} vs {ratio}",
            b / a
        );
    }
    // A higher threshold can only lower S.
    assert!(m0.map.data.iter().zip(&m20.map.data).all(|(a, b)| b <= a));
    assert!(m0.map.max() > m20.map.max());
}

#[test]
fn a_threshold_that_empties_the_map_says_so_and_why() {
    let depth = blob(48, 40);
    let p = FilterParams {
        noise_threshold: Some(50.0),
        ..FilterParams::default()
    };
    let m = sym_checked(&depth, 12, &p, 4, 0.0);
    assert!(m.map.data.iter().all(|&v| v == 0.0));
    let max_energy = match &m.empty {
        Some(EmptyReason::Threshold {
            max_energy,
            threshold,
        }) => {
            // Summed over the 4 orientations.
            assert_eq!(*threshold, 200.0);
            assert!(*max_energy > 0.0 && max_energy < threshold);
            *max_energy
        }
        other => panic!("expected a threshold reason, got {other:?}"),
    };
    let msg = m.empty.as_ref().unwrap().to_string();
    assert!(
        msg.contains("noise threshold") && msg.contains("lower k"),
        "{msg}"
    );
    // The reported energy is the per-pixel criterion itself: a threshold 1 % under it per
    // orientation leaves a pixel lit, 1 % over it empties the map.
    for (factor, empty) in [(0.99, false), (1.01, true)] {
        let p = FilterParams {
            noise_threshold: Some(factor * max_energy / 4.0),
            ..FilterParams::default()
        };
        let m = sym_checked(&depth, 12, &p, 4, 0.0);
        assert_eq!(m.empty.is_some(), empty, "T = {factor} × ΣE/4");
    }
    // A high k with 20 directions on a noisy depth, where the noise threshold can erase the
    // whole map. Whether or not it empties, the result is finite and, when empty, explained.
    let mut rng = Rng(17);
    let noisy = Plane::from_fn(48, 40, |x, y| {
        blob(48, 40).get(x, y) + 0.05 * rng.normal() as f32
    });
    let p = FilterParams {
        k: 20.0,
        ..FilterParams::default()
    };
    let m = sym_checked(&noisy, 12, &p, 20, 0.0);
    assert_eq!(m.empty.is_some(), m.map.data.iter().all(|&v| v == 0.0));
    // Through the pipeline, the caller is told in the warnings.
    let (image, mask) = ball_scene(96, 80, 40.0, 36.0, 20.0);
    let mut ep = base_params([[10.0, 60.0], [90.0, 60.0], [90.0, 78.0], [10.0, 78.0]]);
    ep.filter.noise_threshold = Some(50.0);
    // Eq. 1's own warning and its empty map (the focused mode lights the shadow without
    // a texture then).
    ep.mode = Mode::Paper;
    let r = render_checked(&inputs(image.clone(), mask), &ep);
    let w = r.maps.warnings.join("\n");
    assert!(
        w.contains("map 1 (d = 4) is empty") && w.contains("noise threshold"),
        "{w}"
    );
    assert!(same_bits(&r.image, &image), "an empty map must add nothing");
}

// ----------------------------------------------------------------------------------------
// Depth maps
// ----------------------------------------------------------------------------------------

#[test]
fn constant_depth_is_flat_without_padding_and_a_box_with_it() {
    let c = Plane::filled(32, 24, 0.7);
    let p = FilterParams::default();
    // Unpadded and periodic: only DC, which every filter removes.
    let m = sym_checked(&c, 0, &p, 4, 0.0);
    assert_eq!(m.empty, Some(EmptyReason::FlatDepth));
    assert!(m.map.data.iter().all(|&v| v == 0.0));
    // Zero-padded, the constant frame is a box on a zero background: edges, not flat.
    let m = sym_checked(&c, 10, &p, 4, 0.0);
    assert_ne!(m.empty, Some(EmptyReason::FlatDepth));
    // All zero, padded or not: flat.
    assert_eq!(
        sym_checked(&Plane::new(32, 24), 8, &p, 1, 0.0).empty,
        Some(EmptyReason::FlatDepth)
    );
}

#[test]
fn single_pixel_step_and_noise_depths() {
    let p = FilterParams::default();
    let mut spike = Plane::new(33, 27);
    spike.set(16, 13, 1.0);
    let step = Plane::from_fn(33, 27, |x, _| (x >= 16) as u8 as f32);
    let mut rng = Rng(23);
    let noise = Plane::from_fn(33, 27, |_, _| rng.normal() as f32);
    for (name, depth) in [("spike", &spike), ("step", &step), ("noise", &noise)] {
        for &(d, pad) in &[(1u32, 0usize), (4, 9), (20, 9)] {
            let m = sym_checked(depth, pad, &p, d, 33.0);
            let _ = (name, m);
        }
    }
    // A single bright pixel is a perfectly symmetric point: with T = 0 the pixel itself
    // scores high, and polarity −1 (dark only) scores nothing there.
    let p0 = FilterParams {
        noise_threshold: Some(0.0),
        ..p
    };
    let m = sym_checked(&spike, 9, &p0, 4, 0.0);
    assert!(m.map.get(16, 13) > 0.5, "spike: S = {}", m.map.get(16, 13));
    let dark = FilterParams { polarity: -1, ..p0 };
    assert_eq!(sym_checked(&spike, 9, &dark, 4, 0.0).map.get(16, 13), 0.0);
    // A step is odd-symmetric about its edge, while the zero-padded frame turns its bright
    // half into a box (x = 16..32) that is even about its centre: along x (θ = 0) S at the
    // edge stays below S at the box's centre.
    let m = sym_checked(&step, 9, &p0, 1, 0.0);
    let (edge, centre) = (m.map.get(16, 13).max(m.map.get(15, 13)), m.map.get(24, 13));
    assert!(
        edge < centre,
        "step: S at the edge {edge} ≥ S at the box centre {centre}"
    );
}

#[test]
fn hdr_luminance_from_1e_minus_8_to_1e8() {
    // An object whose luminance spans 16 decades, on a floor of 1e-8..1e8 too.
    let (w, h) = (96, 80);
    let (_, mask) = ball_scene(w, h, 44.0, 38.0, 22.0);
    let img = Image::from_fn(w, h, |x, y| {
        let t = ((x as f64 + 0.5) / w as f64 + (y as f64 + 0.5) / h as f64) / 2.0;
        let v = 10f64.powf(-8.0 + 16.0 * t) as f32;
        [v, v * 0.5, v * 2.0, 1.0]
    });
    let mut p = base_params([[40.0, 55.0], [92.0, 55.0], [95.0, 78.0], [35.0, 78.0]]);
    p.maps[1].enabled = true;
    let r = render_checked(&inputs(img.clone(), mask.clone()), &p);
    assert!(r.maps.depth.data.iter().all(|v| (0.0..=1.0).contains(v)));
    assert!(
        r.maps.maps[0].as_ref().unwrap().map.max() > 0.05,
        "HDR object gave an empty map"
    );
    // Depth does not depend on exposure (sigmoid around the log-average, range σ relative to
    // the spread): scaling the image by 1e-6 or 1e6 changes depth by f32 rounding only,
    // measured < 1e-6; 1e-4 allows for the bilateral grid's f32 inputs.
    let geom = pipeline::frame_geometry(&mask, &p, 1).unwrap();
    let m = mask.crop(geom.frame);
    let d0 = depth::recover_depth(
        &img.luminance_in(geom.frame),
        &m,
        geom.object_size,
        1.0,
        &p.depth,
    )
    .unwrap();
    for scale in [1e-6f32, 1e6] {
        let scaled = Image::from_fn(w, h, |x, y| {
            let q = img.get(x, y);
            [q[0] * scale, q[1] * scale, q[2] * scale, 1.0]
        });
        let ds = depth::recover_depth(
            &scaled.luminance_in(geom.frame),
            &m,
            geom.object_size,
            1.0,
            &p.depth,
        )
        .unwrap();
        let (max, _) = max_mean_abs(
            d0.data.iter().map(|&v| v as f64),
            ds.data.iter().map(|&v| v as f64),
        );
        assert!(max < 1e-4, "exposure ×{scale} changed depth by {max}");
    }
}

// ----------------------------------------------------------------------------------------
// Property tests
// ----------------------------------------------------------------------------------------

fn filter_strategy() -> impl Strategy<Value = (FilterParams, u32, f64)> {
    (
        (
            1u32..=8,
            0.5f64..40.0,
            1.05f64..10.0,
            0.06f64..0.99,
            0.1f64..10.0,
        ),
        (
            any::<bool>(),
            0.0f64..100.0,
            prop::option::of(0.0f64..2.0),
            1e-6f64..10.0,
            -1i32..=1,
        ),
        (any::<bool>(), 1u32..=20, -720.0f64..720.0),
    )
        .prop_map(
            |(
                (nscale, min_wavelength, mult, sigma_onf, dts),
                (cos, k, t, eps, pol),
                (mr, d, theta),
            )| {
                (
                    FilterParams {
                        nscale,
                        min_wavelength,
                        mult,
                        sigma_onf,
                        dtheta_on_sigma: dts,
                        spread: if cos {
                            Spread::Cosine
                        } else {
                            Spread::Gaussian
                        },
                        k,
                        noise_threshold: t,
                        epsilon: eps,
                        polarity: pol,
                        multirate: mr,
                    },
                    d,
                    theta,
                )
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn phase_symmetry_is_finite_bounded_and_deterministic(
        (p, d, theta) in filter_strategy(),
        (w, h, pad, seed) in (1usize..40, 1usize..40, 0usize..24, any::<u64>()),
        kind in 0u8..4,
    ) {
        prop_assume!(p.validate().is_ok());
        let mut rng = Rng(seed | 1);
        let depth = Plane::from_fn(w, h, |x, y| match kind {
            0 => rng.uniform() as f32,
            1 => (rng.normal() * 1e3) as f32,
            2 => ((x + y) % 2) as f32,
            _ => (x as f32 * 0.1).sin() * (y as f32 * 0.2).cos(),
        });
        let m = sym_checked(&depth, pad, &p, d, theta);
        prop_assert_eq!(m.map.width, w);
        prop_assert_eq!(m.map.height, h);
        prop_assert_eq!(m.empty.is_some(), m.map.data.iter().all(|&v| v == 0.0));
    }

    #[test]
    fn render_is_finite_and_deterministic_for_random_edits(
        (d1, d2, a1, a2, theta) in (1u32..=20, 1u32..=20, 0.0f64..1e3, 0.0f64..10.0, prop::option::of(0.0f64..360.0)),
        (k, lam, margin, pad) in (0.0f64..20.0, 0.01f64..0.3, 0.0f64..0.5, 0.0f64..3.0),
        (comp, gamma, lift, feather, on_object) in (0.0f64..4.0, 0.2f64..5.0, 0.0f64..0.9, 0.0f64..0.5, any::<bool>()),
        corners in prop::array::uniform4((-40.0f64..120.0, -40.0f64..100.0)),
    ) {
        let quad: Quad = corners.map(|(x, y)| [x, y]);
        prop_assume!(validate_quad(&quad).is_ok());
        let (img, mask) = ball_scene(80, 64, 34.0, 30.0, 14.0);
        let mut p = EditParams::default();
        p.maps[0].d = d1;
        p.maps[0].alpha = a1;
        p.maps[1] = MapParams { enabled: true, d: d2, alpha: a2 };
        p.theta = theta;
        p.theta_search = symmetry::ThetaSearch::CoarseToFine;
        p.filter.k = k;
        p.filter.min_wavelength = lam;
        p.frame.margin = margin;
        p.frame.pad = pad;
        p.depth = DepthParams { compression: comp, gamma, lift, ..DepthParams::default() };
        p.projection.quad = Some(quad);
        p.projection.feather = feather;
        p.projection.on_object = on_object;
        prop_assume!(p.validate().is_ok());
        let r = render_checked(&inputs(img, mask), &p);
        prop_assert!(r.maps.theta.is_finite() && (0.0..180.0).contains(&r.maps.theta));
    }
}
