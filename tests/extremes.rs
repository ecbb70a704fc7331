//! Extremes of every parameter, input and size, the f32 pipeline against an f64 evaluation
//! on large frames, and property tests. Every result is checked finite and, where it is a
//! computation, deterministic (run twice, same bits).

// Tests start from the defaults and change what they exercise.
#![allow(clippy::field_reassign_with_default)]

mod common;

use caustics::composite::{self, validate_alpha, CompositeParams, Layer};
use caustics::control::Control;
use caustics::depth::{self, DepthParams};
use caustics::edit::{EditParams, MapParams};
use caustics::io::{self, ExportOptions, Highlights};
use caustics::lens::Mode;
use caustics::pipeline::{self, Inputs, Pipeline, RenderOutput};
use caustics::projection::{self, validate_quad, PlacedPlane, Quad};
use caustics::raster::luminance;
use caustics::symmetry::{
    self, phase_symmetry, EmptyReason, FilterParams, Spectrum, Spread, SymmetryMap,
};
use caustics::{Error, Image, Plane, Rect};
use common::*;
use proptest::prelude::*;
use std::sync::Arc;

// ----------------------------------------------------------------------------------------
// Helpers
// ----------------------------------------------------------------------------------------

fn bits(p: &Plane) -> Vec<u32> {
    p.data.iter().map(|v| v.to_bits()).collect()
}

/// Runs `phase_symmetry` twice (same bits) and checks S is finite and within [0, 1].
fn sym_checked(depth: &Plane, pad: usize, p: &FilterParams, d: u32, theta: f64) -> SymmetryMap {
    let a = phase_symmetry(&Spectrum::new(depth, pad), p, d, theta, &Control::default()).unwrap();
    let b = phase_symmetry(&Spectrum::new(depth, pad), p, d, theta, &Control::default()).unwrap();
    assert_eq!(
        bits(&a.map),
        bits(&b.map),
        "phase_symmetry is not deterministic"
    );
    assert_eq!(a.thresholds, b.thresholds);
    assert!(
        a.map
            .data
            .iter()
            .all(|v| v.is_finite() && (0.0..=1.0).contains(v)),
        "S outside [0, 1] or not finite"
    );
    assert!(a.thresholds.iter().all(|t| t.is_finite() && *t >= 0.0));
    a
}

fn inputs(image: Image, mask: Plane) -> Inputs {
    Inputs::new(Arc::new(image), None, Arc::new(mask)).unwrap()
}

/// Renders twice with fresh pipelines (same bits) and checks the output is finite: the
/// maps within [0, 1] in the paper's mode, finite and ≥ 0 (light) in the focused one. The
/// other mode is rendered and checked too, so every extreme meets both looks.
fn render_checked(inp: &Inputs, p: &EditParams) -> RenderOutput {
    let check = |p: &EditParams| {
        let a = Pipeline::new().render(inp, p, &Control::default()).unwrap();
        let b = Pipeline::new().render(inp, p, &Control::default()).unwrap();
        assert!(
            same_bits(&a.image, &b.image),
            "render is not deterministic ({:?})",
            p.mode
        );
        assert!(
            a.image.pixels.iter().flatten().all(|v| v.is_finite()),
            "non-finite output ({:?})",
            p.mode
        );
        let range = match p.mode {
            Mode::Paper => 0.0..=1.0,
            Mode::Focused => 0.0..=f32::MAX,
        };
        for m in a.maps.maps.iter().flatten() {
            assert!(m
                .map
                .data
                .iter()
                .all(|v| v.is_finite() && range.contains(v)));
        }
        a
    };
    let mut other = p.clone();
    other.mode = match p.mode {
        Mode::Paper => Mode::Focused,
        Mode::Focused => Mode::Paper,
    };
    check(&other);
    check(p)
}

fn base_params(quad: Quad) -> EditParams {
    let mut p = EditParams::default();
    p.theta = Some(25.0);
    p.projection.quad = Some(quad);
    p
}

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

#[test]
fn nan_and_inf_in_files_are_sanitised_and_counted() {
    let dir = tempfile::tempdir().unwrap();
    let mut img = Image::from_fn(8, 6, |x, y| [0.1 * x as f32, 0.05 * y as f32, 0.3, 1.0]);
    img.pixels[3] = [f32::NAN, 0.5, 0.5, 1.0];
    img.pixels[10] = [f32::INFINITY, f32::NAN, 0.0, 1.0]; // two bad samples, one pixel
    img.pixels[20] = [0.2, f32::NEG_INFINITY, 0.1, 1.0];
    img.pixels[47] = [f32::INFINITY, f32::INFINITY, f32::INFINITY, 1.0];
    let path = dir.path().join("bad.exr");
    io::save_image(&path, &img, &ExportOptions::default()).unwrap();
    let (back, info) = io::load_image(&path).unwrap();
    assert_eq!(info.non_finite, 4, "pixels, not samples, are counted");
    assert!(back.pixels.iter().flatten().all(|v| v.is_finite()));
    // Documented replacements: NaN → 0, −Inf → 0, +Inf → a finite value (see
    // `inf_becomes_the_largest_colour_value` for which one).
    assert_eq!(back.pixels[3][0], 0.0);
    assert_eq!(back.pixels[10][1], 0.0);
    assert_eq!(back.pixels[20][1], 0.0);
    assert!(
        back.pixels[47][0] >= 0.7,
        "+Inf must become at least the largest finite colour"
    );
    assert_eq!(back.pixels[0], img.pixels[0]);
    // As a mask and as a depth map, too.
    let m = io::load_mask(&path, Some((8, 6))).unwrap();
    assert!(m.data.iter().all(|v| (0.0..=1.0).contains(v)));
    let d = io::load_plane(&path).unwrap();
    assert!(d.data.iter().all(|v| v.is_finite()));
}

#[test]
fn inf_becomes_the_largest_colour_value() {
    // A dark HDR frame (colours ≤ 0.05) with one +Inf sample: +Inf becomes the largest
    // finite *colour* value, 0.05. The maximum is taken over the colour channels only: with
    // alpha in it, +Inf would become 1.0 (the alpha of an opaque pixel), a pure-white speck
    // 20× brighter than anything in the frame and, in the lit quad, extra caustic light.
    let mut img = Image::from_fn(4, 4, |x, y| [0.01 * x as f32, 0.05, 0.002 * y as f32, 1.0]);
    img.pixels[5][0] = f32::INFINITY;
    let n = img.sanitize();
    assert_eq!(n, 1);
    assert_eq!(
        img.pixels[5][0], 0.05,
        "+Inf became {}, not the largest colour value",
        img.pixels[5][0]
    );
}

#[test]
fn unsanitised_non_finite_pixels_given_to_the_library_stay_contained() {
    // A caller that skips `Image::sanitize` and hands NaN/±Inf straight to the pipeline:
    // the maps must stay finite (depth ignores non-finite luminance), and every pixel that
    // was finite must stay finite.
    let (mut img, mask) = ball_scene(96, 80, 40.0, 36.0, 20.0);
    img.pixels[36 * 96 + 40] = [f32::NAN, 0.2, 0.2, 1.0]; // on the object
    img.pixels[30 * 96 + 35] = [f32::INFINITY; 4]; // on the object
    img.pixels[70 * 96 + 60] = [f32::NAN, f32::NAN, f32::NAN, 1.0]; // in the quad
    img.pixels[72 * 96 + 62] = [f32::INFINITY, 0.1, 0.1, 1.0]; // in the quad
    let p = base_params([[10.0, 60.0], [90.0, 60.0], [90.0, 78.0], [10.0, 78.0]]);
    let r = Pipeline::new()
        .render(&inputs(img.clone(), mask), &p, &Control::default())
        .unwrap();
    assert!(r.maps.depth.data.iter().all(|v| v.is_finite()));
    assert!(r.maps.maps[0]
        .as_ref()
        .unwrap()
        .map
        .data
        .iter()
        .all(|v| v.is_finite()));
    for (i, (a, b)) in img.pixels.iter().zip(&r.image.pixels).enumerate() {
        for c in 0..3 {
            if a[c].is_finite() {
                assert!(
                    b[c].is_finite(),
                    "pixel {i} channel {c}: {} became {}",
                    a[c],
                    b[c]
                );
            }
        }
    }
}

#[test]
fn negative_values_in_exr_are_kept_and_handled() {
    let dir = tempfile::tempdir().unwrap();
    let (mut img, mask) = ball_scene(96, 80, 40.0, 36.0, 20.0);
    for (i, p) in img.pixels.iter_mut().enumerate() {
        if i % 3 == 0 {
            p[0] = -0.25; // out-of-gamut colour
        }
        if i % 17 == 0 {
            *p = [-1.0, -2.0, -0.5, 1.0]; // negative luminance
        }
    }
    let path = dir.path().join("neg.exr");
    io::save_image(&path, &img, &ExportOptions::default()).unwrap();
    let (back, info) = io::load_image(&path).unwrap();
    assert_eq!(info.non_finite, 0);
    assert!(
        same_bits(&back, &img),
        "EXR must keep negative values as they are"
    );
    let p = base_params([[10.0, 60.0], [90.0, 60.0], [90.0, 78.0], [10.0, 78.0]]);
    let r = render_checked(&inputs(back, mask), &p);
    // LDR export clamps negatives to 0.
    let png = dir.path().join("neg.png");
    io::save_image(&png, &r.image, &ExportOptions::default()).unwrap();
    let (ldr, _) = io::load_image(&png).unwrap();
    assert_eq!(ldr.pixels[0][0], 0.0);
    assert!(ldr.pixels.iter().flatten().all(|v| (0.0..=1.0).contains(v)));
}

#[test]
fn light_added_to_a_negative_pixel_stays_bounded() {
    // Adding ΔL of light to a pixel adds ΔL·c with luminance(c) = 1. For a colour with no
    // negative component, no component of c can exceed 1/0.0722 ≈ 13.9 (all the luminance in
    // blue), and none is negative: light never darkens a channel. A pixel with negative
    // values (EXR from a colour-matrix conversion) has no meaningful chromaticity, so it
    // gets light within those bounds too. Extrapolating the blend below black_level,
    // c = (rgb + (b − L)) / b, to L < 0 would not: [-1, -2, -0.5] would get c ≈ [137, −63,
    // 237], and α·S' = 0.5 would raise blue by 118 and lower green by 32.
    let cp = CompositeParams::default();
    for rgb in [
        [-1.0f32, -2.0, -0.5],
        [-0.01, -0.02, -0.03],
        [-0.25, 0.3, 0.3],
        [0.0, 0.0, 0.0],
    ] {
        let c = composite::added_colour(rgb, &cp);
        assert!(
            (luminance(c) - 1.0).abs() < 1e-4,
            "{rgb:?}: luminance(c) = {}",
            luminance(c)
        );
        assert!(
            c.iter()
                .all(|&v| v.is_finite() && (-1e-6..=1.0 / 0.0722 + 1e-4).contains(&v)),
            "{rgb:?}: added colour {c:?} is outside the bounds of a unit-luminance colour"
        );
    }
}

// ----------------------------------------------------------------------------------------
// Sizes
// ----------------------------------------------------------------------------------------

#[test]
fn degenerate_sizes_1x1_1xn_nx1() {
    let dir = tempfile::tempdir().unwrap();
    let p = FilterParams::default();
    for &(w, h) in &[(1usize, 1usize), (1, 9), (9, 1), (1, 64), (64, 1)] {
        let depth = Plane::from_fn(w, h, |x, y| ((x + y) % 3) as f32 * 0.3);
        for pad in [0, 5] {
            for d in [1, 7] {
                sym_checked(&depth, pad, &p, d, 0.0);
            }
        }
        // Files of that size round-trip.
        let img = Image::from_fn(w, h, |x, y| {
            [0.1 + 0.01 * x as f32, 0.2 + 0.01 * y as f32, 0.3, 1.0]
        });
        for ext in ["png", "tif", "exr", "jpg"] {
            let f = dir.path().join(format!("i{w}x{h}.{ext}"));
            io::save_image(&f, &img, &ExportOptions::default()).unwrap();
            let (back, _) = io::load_image(&f).unwrap();
            assert_eq!(back.size(), (w, h), "{ext}");
        }
        // The whole pipeline on an image of that size with the object filling it.
        let mask = Plane::filled(w, h, 1.0);
        let quad = [
            [0.0, 0.0],
            [w as f64, 0.0],
            [w as f64, h as f64],
            [0.0, h as f64],
        ];
        let mut ep = base_params(quad);
        ep.projection.on_object = true;
        ep.maps[1].enabled = true;
        render_checked(&inputs(img, mask), &ep);
    }
}

#[test]
fn prime_sizes_1021x997_match_the_f64_reference() {
    // Without padding a 1021×997 frame is analysed at that size: two prime-length FFTs.
    let (w, h) = (1021, 997);
    let depth = Plane::from_fn(w, h, |x, y| {
        let (u, v) = ((x as f32 - 500.0) / 300.0, (y as f32 - 480.0) / 250.0);
        (1.0 - u * u - v * v).max(0.0).sqrt() + 0.05 * ((x * 7 + y * 13) % 11) as f32 / 11.0
    });
    let p = FilterParams {
        nscale: 2,
        min_wavelength: 4.0,
        ..FilterParams::default()
    };
    let spec = Spectrum::new(&depth, 0);
    assert_eq!(spec.padded_size(), (w, h));
    let m = sym_checked(&depth, 0, &p, 1, 30.0);
    let d64: Vec<f64> = depth.data.iter().map(|&v| v as f64).collect();
    let r = reference_symmetry(&d64, w, h, 0, (w, h), &p, 1, 30.0, &RustFft64);
    let (max, mean) = max_mean_abs(m.map.data.iter().map(|&v| v as f64), r.map.iter().copied());
    eprintln!("MEASURED 1021×997 (prime FFTs) f32 vs f64: max |ΔS| = {max:.2e}, mean {mean:.2e}");
    // Bluestein's algorithm for prime lengths runs 2048-point f32 transforms and chirp
    // multiplications: error ~ ε·log2(2048)·√2 relative, on a million-pixel frame; measured
    // 1.6e-5 max. 1e-4 keeps a ×6 margin.
    assert!(
        max < 1e-4 && mean < 1e-6,
        "prime-size S differs by {max} (mean {mean})"
    );
    // The pipeline on a prime-sized photo with a small object, and a file of that size.
    let (img, mask) = ball_scene(w, h, 600.0, 500.0, 40.0);
    let ep = base_params([
        [560.0, 560.0],
        [720.0, 565.0],
        [730.0, 640.0],
        [550.0, 630.0],
    ]);
    let r = render_checked(&inputs(img, mask), &ep);
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("prime.png");
    io::save_image(&f, &r.image, &ExportOptions::default()).unwrap();
    assert_eq!(io::load_image(&f).unwrap().0.size(), (w, h));
}

#[test]
fn an_8000x6000_photo_runs_the_cheap_stages_with_a_small_object() {
    // Only the frame, depth, maps of the (small) frame, projection and composite: the maps
    // cost what the object costs, and projection/composite touch only the quad's bounding
    // box. Memory: one 768 MB image and one 192 MB mask; nothing else at image size.
    let (w, h) = (8000usize, 6000usize);
    let mut mask = Plane::new(w, h);
    for y in 3000..3060 {
        for x in 7000..7050 {
            if (x as f64 - 7025.0).powi(2) / 625.0 + (y as f64 - 3030.0).powi(2) / 900.0 < 1.0 {
                mask.set(x, y, 1.0);
            }
        }
    }
    let p = base_params([
        [6900.0, 3100.0],
        [7200.0, 3110.0],
        [7210.0, 3200.0],
        [6890.0, 3190.0],
    ]);
    let geom = pipeline::frame_geometry(&mask, &p, 1).unwrap();
    assert_eq!(geom.bbox, Rect::new(7001, 3001, 49, 59));
    assert!(
        geom.frame.width <= 100 && geom.frame.height <= 100,
        "{:?}",
        geom.frame
    );
    let mut image = Image::new(w, h);
    for y in geom.frame.y as usize..(geom.frame.y as usize + geom.frame.height) {
        for x in geom.frame.x as usize..(geom.frame.x as usize + geom.frame.width) {
            let v = 0.2 + 0.6 * mask.get(x, y);
            image.pixels[y * w + x] = [v, v, v, 1.0];
        }
    }
    let lum = image.luminance_in(geom.frame);
    let m = mask.crop(geom.frame);
    let depth = depth::recover_depth(&lum, &m, geom.object_size, 1.0, &p.depth).unwrap();
    let filter = pipeline::filter_in_pixels(&p, geom.object_size);
    let pad = (p.frame.pad * filter.max_wavelength()).ceil() as usize;
    let map = sym_checked(&depth, pad, &filter, 4, 25.0);
    let quad = p.projection.quad.unwrap();
    let placed = projection::project(&map.map, &quad, 0.1, Some(&mask), w, h).unwrap();
    assert!(
        placed.rect.width <= 322 && placed.rect.height <= 102,
        "{:?}",
        placed.rect
    );
    let before = image.pixels[3150 * w + 7050];
    composite::composite_in_place(
        &mut image,
        &[Layer {
            alpha: 0.5,
            map: &placed,
        }],
        &CompositeParams::default(),
    );
    assert!(
        image.pixels[3150 * w + 7050][0] > before[0],
        "the quad's centre is lit"
    );
    assert_eq!(image.pixels[0], [0.0, 0.0, 0.0, 1.0]);
    assert_eq!(image.pixels[w * h - 1], [0.0, 0.0, 0.0, 1.0]);
}

// ----------------------------------------------------------------------------------------
// Masks
// ----------------------------------------------------------------------------------------

#[test]
fn masks_empty_single_pixel_line_whole_and_at_the_border() {
    let (w, h) = (96usize, 80usize);
    let (img, _) = ball_scene(w, h, 40.0, 36.0, 20.0);
    let quad: Quad = [[5.0, 50.0], [90.0, 52.0], [92.0, 78.0], [3.0, 76.0]];
    let p = base_params(quad);
    // Empty: refused, with the reason.
    let e = Pipeline::new()
        .render(
            &inputs(img.clone(), Plane::new(w, h)),
            &p,
            &Control::default(),
        )
        .err()
        .expect("an empty mask must be refused");
    assert!(matches!(e, Error::EmptyMask), "{e}");
    assert!(e.to_string().contains("mask is empty"));
    let mut cases: Vec<(&str, Plane)> = vec![];
    let mut single = Plane::new(w, h);
    single.set(40, 30, 1.0);
    cases.push(("single pixel", single));
    let mut hline = Plane::new(w, h);
    (20..70).for_each(|x| hline.set(x, 30, 1.0));
    cases.push(("horizontal line", hline));
    let mut vline = Plane::new(w, h);
    (5..45).for_each(|y| vline.set(50, y, 1.0));
    cases.push(("vertical line", vline));
    let mut diag = Plane::new(w, h);
    (0..40).for_each(|i| diag.set(20 + i, 5 + i, 1.0));
    cases.push(("diagonal line", diag));
    let mut corner = Plane::new(w, h);
    for y in 0..25 {
        for x in 0..30 {
            corner.set(x, y, 1.0);
        }
    }
    cases.push(("touching two borders", corner));
    let mut soft = Plane::new(w, h);
    for y in 0..h {
        soft.set(w - 1, y, 0.5); // the rightmost column, half coverage
    }
    cases.push(("right border column, half coverage", soft));
    for (name, mask) in cases {
        let r = render_checked(&inputs(img.clone(), mask.clone()), &p);
        for y in 0..h {
            for x in 0..w {
                let outside = !inside_convex(&quad, x as f64 + 0.5, y as f64 + 0.5, -1e-6);
                if outside || mask.get(x, y) >= 1.0 {
                    assert_eq!(
                        r.image.get(x, y),
                        img.get(x, y),
                        "{name}: ({x},{y}) changed"
                    );
                }
            }
        }
    }
    // The whole image as the object: every pixel is on the object, so nothing is lit unless
    // on_object, and then it renders finite.
    let whole = Plane::filled(w, h, 1.0);
    let r = render_checked(&inputs(img.clone(), whole.clone()), &p);
    assert!(same_bits(&r.image, &img));
    let mut po = p.clone();
    po.projection.on_object = true;
    let r = render_checked(&inputs(img.clone(), whole), &po);
    assert!(!same_bits(&r.image, &img));
}

// ----------------------------------------------------------------------------------------
// Quads
// ----------------------------------------------------------------------------------------

#[test]
fn bad_quads_are_refused_with_the_reason() {
    let cases: [(Quad, &str); 8] = [
        (
            [[0.0, 0.0], [0.0, 0.0], [5.0, 5.0], [0.0, 5.0]],
            "same point",
        ),
        (
            [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [10.0, 10.0]],
            "same point",
        ),
        (
            [[0.0, 0.0], [5.0, 0.0], [10.0, 0.0], [0.0, 5.0]],
            "collinear",
        ),
        (
            [[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [3.0, 3.0]],
            "collinear",
        ),
        (
            [[0.0, 0.0], [10.0, 0.0], [0.0, 10.0], [10.0, 10.0]],
            "crosses itself",
        ),
        (
            [[0.0, 0.0], [10.0, 10.0], [10.0, 0.0], [0.0, 10.0]],
            "crosses itself",
        ),
        (
            [[0.0, 0.0], [10.0, 0.0], [3.0, 3.0], [0.0, 10.0]],
            "concave",
        ),
        (
            [[0.0, 0.0], [f64::NAN, 0.0], [3.0, 3.0], [0.0, 10.0]],
            "not a finite number",
        ),
    ];
    let (img, mask) = ball_scene(64, 48, 30.0, 20.0, 10.0);
    let inp = inputs(img, mask);
    for (q, why) in cases {
        let e = validate_quad(&q).unwrap_err();
        assert!(matches!(e, Error::DegenerateQuad(_)), "{q:?}: {e}");
        let msg = e.to_string();
        assert!(
            msg.contains("degenerate quad") && msg.contains(why),
            "{q:?}: {msg}"
        );
        let e = Pipeline::new()
            .render(&inp, &base_params(q), &Control::default())
            .err()
            .expect("a bad quad must be refused");
        assert!(e.to_string().contains(why), "{e}");
    }
}

#[test]
fn quads_outside_tiny_and_enormous() {
    let (w, h) = (96usize, 80usize);
    let (img, mask) = ball_scene(w, h, 40.0, 30.0, 16.0);
    let inp = inputs(img.clone(), mask);
    let lit = |r: &RenderOutput| {
        (0..w * h)
            .filter(|&i| r.image.pixels[i] != img.pixels[i])
            .count()
    };
    // Partly outside: renders, lights only pixels inside both.
    let q: Quad = [[60.0, 50.0], [140.0, 55.0], [150.0, 120.0], [55.0, 110.0]];
    let r = render_checked(&inp, &base_params(q));
    assert!(lit(&r) > 200);
    for i in 0..w * h {
        if r.image.pixels[i] != img.pixels[i] {
            let (x, y) = ((i % w) as f64 + 0.5, (i / w) as f64 + 0.5);
            assert!(inside_convex(&q, x, y, -1e-6));
        }
    }
    // Wholly outside, on every side: nothing changes.
    for q in [
        [
            [-50.0, -50.0],
            [-10.0, -50.0],
            [-10.0, -10.0],
            [-50.0, -10.0],
        ],
        [[100.0, 10.0], [200.0, 10.0], [200.0, 70.0], [100.0, 70.0]],
        [[10.0, 85.0], [80.0, 85.0], [80.0, 300.0], [10.0, 300.0]],
    ] {
        let r = render_checked(&inp, &base_params(q));
        assert!(same_bits(&r.image, &img), "{q:?}");
        assert_eq!(r.projected[0].as_ref().unwrap().rect.area(), 0);
    }
    // Under one pixel in area: accepted; lights at most the pixel whose centre it covers.
    for q in [
        [[70.2, 60.2], [70.8, 60.3], [70.7, 60.9], [70.3, 60.8]], // covers centre (70.5, 60.5)
        [[70.6, 60.6], [70.9, 60.6], [70.9, 60.9], [70.6, 60.9]], // covers no centre
    ] {
        let mut p = base_params(q);
        p.projection.feather = 0.0;
        let r = render_checked(&inp, &p);
        assert!(lit(&r) <= 1, "{q:?} lit {} pixels", lit(&r));
    }
    // Enormous: corners a million pixels out, and 1e12 out. The map is stretched so far that
    // the image sees a sliver of it; it must render finite, deterministic, within the image.
    for s in [1e6, 1e12] {
        let q = [[-s, -s], [s, -s * 0.9], [s * 1.1, s], [-s, s * 0.95]];
        let r = render_checked(&inp, &base_params(q));
        let rect = r.projected[0].as_ref().unwrap().rect;
        assert_eq!(
            rect,
            Rect::new(0, 0, w, h),
            "projection clipped to the image"
        );
    }
}

// ----------------------------------------------------------------------------------------
// Precision: the f32 engine against an f64 evaluation on 256×256
// ----------------------------------------------------------------------------------------

fn large_depth() -> Plane {
    let (w, h) = (256, 256);
    let e = ellipsoid(w, h, 120.0, 130.0, 80.0, 60.0, 25.0);
    let mut rng = Rng(77);
    Plane {
        width: w,
        height: h,
        data: e
            .iter()
            .enumerate()
            .map(|(i, &v)| {
                let (x, y) = ((i % w) as f64, (i / w) as f64);
                (v * (1.0 + 0.1 * (x / 9.0).sin() * (y / 13.0).cos()) + 0.003 * rng.normal()) as f32
            })
            .collect(),
    }
}

/// f32 vs f64 on 256×256, exact path (multirate off). Bound: every filter and FFT is f32;
/// errors grow with log2 N (16 for 256², vs ~10 on the small frames of
/// symmetry_reference.rs, ≤ 5e-7 there) and with the number of filters summed (up to 80).
/// Measured (MEASURED lines): worst 1.2e-5 (pad 0, d = 1, λmin 3 px: the finest filters,
/// where ΣA + ε is smallest between features), mean 7e-7; elsewhere ≤ 3.5e-6. Bound 5e-5.
const F32_BOUND: f64 = 5e-5;
/// With the default multirate bank, large scales run on a decimated grid and are
/// interpolated back: an approximation the engine documents at |ΔS| < 1e-3 (its own test)
/// and measured < 2e-4 in its commit. Measured here: max 5.2e-5, mean 1.3e-6 (d = 1, pad
/// 64); held to 5e-4 max and 1e-5 mean.
const MULTIRATE_BOUND: f64 = 5e-4;

#[test]
fn f32_pipeline_against_f64_on_256x256() {
    let depth = large_depth();
    let d64: Vec<f64> = depth.data.iter().map(|&v| v as f64).collect();
    // min_wavelength 10 px: λ up to 93 px, so the multirate bank decimates the largest scale.
    for &(pad, d, spread, lambda) in &[
        (0usize, 1u32, Spread::Gaussian, 3.0f64),
        (32, 4, Spread::Gaussian, 10.0),
        (32, 20, Spread::Cosine, 10.0),
        (64, 1, Spread::Cosine, 10.0),
    ] {
        let exact = FilterParams {
            min_wavelength: lambda,
            spread,
            multirate: false,
            ..FilterParams::default()
        };
        let fast = FilterParams {
            multirate: true,
            ..exact
        };
        let spec = Spectrum::new(&depth, pad);
        let (pw, ph) = spec.padded_size();
        let decimated = (0..4)
            .filter(|&s| symmetry::decimation(pw, ph, &fast, s) > 1)
            .count();
        let r = reference_symmetry(&d64, 256, 256, pad, (pw, ph), &exact, d, 15.0, &RustFft64);
        let a = sym_checked(&depth, pad, &exact, d, 15.0);
        let b = sym_checked(&depth, pad, &fast, d, 15.0);
        let (ea, ma) = max_mean_abs(a.map.data.iter().map(|&v| v as f64), r.map.iter().copied());
        let (eb, mb) = max_mean_abs(b.map.data.iter().map(|&v| v as f64), r.map.iter().copied());
        eprintln!(
            "MEASURED 256×256 pad {pad} d {d} {spread:?} λmin {lambda}: f32 exact max {ea:.2e} \
             mean {ma:.2e}; multirate ({decimated} scales decimated) max {eb:.2e} mean {mb:.2e}"
        );
        assert!(ea < F32_BOUND, "f32 exact path: {ea}");
        assert!(
            eb < MULTIRATE_BOUND && mb < 1e-5,
            "multirate: max {eb}, mean {mb}"
        );
        for (t, tr) in a.thresholds.iter().zip(&r.thresholds) {
            assert!((t - tr).abs() < 1e-4 * tr, "T {t} vs {tr}");
        }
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
