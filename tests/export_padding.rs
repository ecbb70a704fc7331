//! Exact exports: a map padded by the export's rule (`pipeline::export_padding`, shared
//! with `caustics symmetry`) against the same map padded by 6 largest wavelengths (past
//! which nothing changes in f32), for d = 1, 2, 4, 8, 12, 20: max |ΔS| ≤ 5e-3 (the promise)
//! on the demo vase's depth, and through the pipeline's full-resolution path on a synthetic
//! vase. `PADDING_SURVEY=1 cargo test --release -p caustics --test export_padding --
//! --ignored --nocapture` prints the survey the rule's constants were read from.

// Tests start from the defaults and change what they exercise.
#![allow(clippy::field_reassign_with_default)]

use caustics::control::Control;
use caustics::edit::EditParams;
use caustics::io::{load_image, load_mask};
use caustics::lens::Mode;
use caustics::pipeline::{self, Inputs, Pipeline};
use caustics::symmetry::{self, FilterParams, Padding, Spectrum, SymmetryMap};
use caustics::{Image, Plane};
use std::path::Path;
use std::sync::Arc;

const DIRECTIONS: [u32; 6] = [1, 2, 4, 8, 12, 20];
const TOLERANCE: f32 = 5e-3;
const THETA: f64 = 57.0;

fn params() -> EditParams {
    let mut p = EditParams::default();
    p.theta = Some(THETA);
    p.mode = Mode::Paper;
    p
}

/// The demo's depth frame at 1/`factor` with its filter in the frame's pixels.
fn demo_depth(factor: usize) -> (Plane, FilterParams) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/demo");
    let (image, _) = load_image(&dir.join("scene.png")).unwrap();
    let mask = load_mask(&dir.join("mask.png"), Some((image.width, image.height))).unwrap();
    let inputs = Inputs::new(Arc::new(image), None, Arc::new(mask)).unwrap();
    let p = params();
    let out = Pipeline::new()
        .maps(&inputs, &p, factor, &Control::default())
        .unwrap();
    assert_eq!(out.geometry.factor, factor);
    let filter = pipeline::filter_in_pixels(&p, out.geometry.object_size);
    ((*out.depth).clone(), filter)
}

/// The unbounded-padding reference: one spectrum padded by 6 largest wavelengths.
fn reference(depth: &Plane, filter: &FilterParams, d: u32) -> SymmetryMap {
    let spec = Spectrum::new(depth, (6.0 * filter.max_wavelength()).ceil() as usize);
    symmetry::phase_symmetry(&spec, filter, d, THETA, &Control::default()).unwrap()
}

fn padded(depth: &Plane, filter: &FilterParams, pad: &Padding, d: u32) -> SymmetryMap {
    let spectra = pad.spectra(depth, filter).unwrap();
    let spectra: Vec<&Spectrum> = spectra.iter().map(|s| &**s).collect();
    symmetry::phase_symmetry_scales(&spectra, filter, d, THETA, &Control::default()).unwrap()
}

#[test]
fn the_export_rule_matches_unbounded_padding_on_the_demo_depth() {
    // At 1/2 the demo's largest wavelength is 137 px: the frames stay small enough for a
    // test, and the error depends on the padding in wavelengths, not on the pixel count
    // (the survey gives the same numbers at 1/4).
    let (depth, filter) = demo_depth(2);
    let frame = params().frame;
    let mut worst = Vec::new();
    for d in DIRECTIONS {
        let pad = pipeline::export_padding(&frame, &filter, d, (depth.width, depth.height));
        assert!(
            !pad.is_uniform(),
            "the demo's small scales run on smaller frames"
        );
        let e = symmetry::max_abs_diff(
            &padded(&depth, &filter, &pad, d),
            &reference(&depth, &filter, d),
        );
        worst.push((d, e));
    }
    eprintln!("max |ΔS| per d: {worst:?}");
    assert!(worst.iter().all(|&(_, e)| e <= TOLERANCE), "{worst:?}");
    // The test can fail: the preview's padding (1 largest wavelength) does not meet it.
    let cheap = Padding::uniform(pipeline::pad_pixels(&frame, &filter), filter.nscale);
    let e = symmetry::max_abs_diff(
        &padded(&depth, &filter, &cheap, 20),
        &reference(&depth, &filter, 20),
    );
    assert!(e > TOLERANCE, "the preview's padding is within {e}");
}

#[test]
fn the_largest_scale_capped_as_on_the_12_mp_scene_stays_within_the_promise() {
    // On the bench's 12 MP scene (a 1152×1120 object) the largest scale reaches
    // `EXACT_PAD_MAX_SIDE` and is padded by 2.02 of its wavelengths instead of up to 2.47.
    // The error depends on the padding in wavelengths: the same cap on the demo's depth.
    let (depth, filter) = demo_depth(2);
    let frame = params().frame;
    let cap = (2.02 * filter.max_wavelength()).ceil() as usize;
    let mut worst = Vec::new();
    for d in DIRECTIONS {
        let mut pad = pipeline::export_padding(&frame, &filter, d, (depth.width, depth.height));
        for p in &mut pad.per_scale {
            *p = (*p).min(cap);
        }
        let pad = pad.fitted(depth.width, depth.height, &filter);
        let e = symmetry::max_abs_diff(
            &padded(&depth, &filter, &pad, d),
            &reference(&depth, &filter, d),
        );
        worst.push((d, e));
    }
    eprintln!("max |ΔS| per d, largest scale capped at 2.02 λ: {worst:?}");
    assert!(worst.iter().all(|&(_, e)| e <= TOLERANCE), "{worst:?}");
}

/// A vase: a tall body with a neck, lit from the left, on a grey table.
fn vase() -> (Image, Plane) {
    let (w, h) = (150, 170);
    let radius = |y: f64| {
        let t = (y - 20.0) / 130.0;
        if !(0.0..=1.0).contains(&t) {
            return 0.0;
        }
        18.0 + 30.0 * (std::f64::consts::PI * t).sin()
            - 10.0 * (t * 9.0).cos().max(0.0) * (t < 0.3) as u8 as f64
    };
    let inside = |x: usize, y: usize| (x as f64 + 0.5 - 75.0).abs() < radius(y as f64 + 0.5);
    let image = Image::from_fn(w, h, |x, y| {
        if inside(x, y) {
            let r = radius(y as f64 + 0.5).max(1.0);
            let u = (x as f64 + 0.5 - 75.0) / r;
            let v = (0.25 + 0.6 * (1.0 - u * u).max(0.0).sqrt() * (1.0 - 0.4 * u)) as f32;
            [v, v * 0.95, v * 0.9, 1.0]
        } else {
            [0.35, 0.33, 0.3, 1.0]
        }
    });
    let mask = Plane::from_fn(w, h, |x, y| inside(x, y) as u8 as f32);
    (image, mask)
}

#[test]
fn the_pipeline_s_full_resolution_maps_match_unbounded_padding() {
    let (image, mask) = vase();
    let inputs = Inputs::new(Arc::new(image), None, Arc::new(mask)).unwrap();
    let mut pipe = Pipeline::new();
    let mut worst = Vec::new();
    for d in DIRECTIONS {
        let mut p = params();
        p.maps[0].d = d;
        p.maps[1].enabled = false;
        let out = pipe.maps(&inputs, &p, 1, &Control::default()).unwrap();
        assert_eq!(out.geometry.factor, 1);
        let filter = pipeline::filter_in_pixels(&p, out.geometry.object_size);
        let map = out.maps[0].as_ref().unwrap();
        assert!(map.map.sum() > 1.0, "d = {d}: an empty map proves nothing");
        worst.push((
            d,
            symmetry::max_abs_diff(map, &reference(&out.depth, &filter, d)),
        ));
    }
    eprintln!("max |ΔS| per d: {worst:?}");
    assert!(worst.iter().all(|&(_, e)| e <= TOLERANCE), "{worst:?}");
}

#[test]
#[ignore]
fn survey() {
    if std::env::var_os("PADDING_SURVEY").is_none() {
        return;
    }
    let factor: usize = std::env::var("FACTOR")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(4);
    let (depth, filter) = demo_depth(factor);
    let lmax = filter.max_wavelength();
    let ks = [1.0, 1.25, 1.5, 1.75, 2.0, 2.5, 3.0];
    eprintln!(
        "demo depth at 1/{factor}: frame {}×{}, largest wavelength {lmax:.1} px",
        depth.width, depth.height
    );
    eprintln!("max |ΔS| against 6 λmax, uniform padding of k λmax for k = {ks:?}, then the rule:");
    for d in 1..=20u32 {
        let r = reference(&depth, &filter, d);
        let mut line = format!("d = {d:2}:");
        for k in ks {
            let pad = Padding::uniform((k * lmax).ceil() as usize, filter.nscale);
            line += &format!(
                " {:.4}",
                symmetry::max_abs_diff(&padded(&depth, &filter, &pad, d), &r)
            );
        }
        let pad =
            pipeline::export_padding(&params().frame, &filter, d, (depth.width, depth.height));
        line += &format!(
            " | rule {:.2} λ: {:.4}",
            symmetry::exact_pad_wavelengths(&filter, d),
            symmetry::max_abs_diff(&padded(&depth, &filter, &pad, d), &r)
        );
        eprintln!("{line}");
    }
}
