//! Extremes of size and the precision they cost: degenerate frames (1×1, 1×n, n×1) through
//! the maps, the files and the pipeline, prime sizes (1021×997) against the f64 reference,
//! an 8000×6000 photo with a small object, and the f32 pipeline against an f64 evaluation
//! on 256×256. Every result is checked finite and, where it is a computation, deterministic
//! (run twice, same bits).

mod common;
mod extremes_support;

use caustics::composite::{self, CompositeParams, Layer};
use caustics::depth;
use caustics::io::{self, ExportOptions};
use caustics::pipeline;
use caustics::projection;
use caustics::symmetry::{self, FilterParams, Spectrum, Spread};
use caustics::{Image, Plane, Rect};
use common::*;
use extremes_support::*;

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
