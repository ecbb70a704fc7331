//! Invariances of the engine: translation, α = 0, linearity in α, nothing outside the quad,
//! preview against full resolution, and the θ* search against the exhaustive one.

// Tests start from the defaults and change what they exercise.
#![allow(clippy::field_reassign_with_default)]

mod common;

use caustics::composite::{self, CompositeParams, Layer};
use caustics::control::Control;
use caustics::edit::EditParams;
use caustics::io::{self, ExportOptions};
use caustics::pipeline::{Inputs, Pipeline};
use caustics::projection::{PlacedPlane, Quad};
use caustics::raster::luminance;
use caustics::symmetry::{phase_symmetry, search_theta, FilterParams, Spectrum, ThetaSearch};
use caustics::{Image, Plane, Rect};
use common::*;
use std::sync::Arc;

/// The invariances of eq. 1's pipeline: the paper's mode (the focused mode has its own in
/// `tests/lens.rs`).
fn paper_params() -> EditParams {
    EditParams {
        mode: caustics::lens::Mode::Paper,
        ..EditParams::default()
    }
}

fn inputs(image: Image, mask: Plane) -> Inputs {
    Inputs::new(Arc::new(image), None, Arc::new(mask)).unwrap()
}

/// An asymmetric object: an ellipsoid with a bump on one side, at (ox, oy) in a canvas.
fn object_in_canvas(cw: usize, ch: usize, ox: usize, oy: usize) -> Plane {
    let (ow, oh) = (30, 24);
    let e = ellipsoid(ow, oh, 14.0, 12.0, 12.0, 7.0, 25.0);
    let bump = ellipsoid(ow, oh, 22.0, 8.0, 4.0, 4.0, 0.0);
    let mut p = Plane::new(cw, ch);
    for y in 0..oh {
        for x in 0..ow {
            p.set(
                ox + x,
                oy + y,
                (0.8 * e[y * ow + x] + 0.3 * bump[y * ow + x]) as f32,
            );
        }
    }
    p
}

fn filter() -> FilterParams {
    FilterParams {
        min_wavelength: 3.0,
        noise_threshold: Some(0.002),
        ..FilterParams::default()
    }
}

#[test]
fn translation_in_the_same_frame_translates_the_map() {
    // Same canvas and padding, object moved by (13, 7): the padded frames are circular shifts
    // of each other, so every response, and S, is the same shifted, up to f32 rounding of
    // the FFTs (the f64 reference in symmetry_reference.rs puts that at < 1e-6; 1e-5 here).
    let (cw, ch) = (72, 60);
    let (dx, dy) = (13usize, 7usize);
    let a = object_in_canvas(cw, ch, 6, 5);
    let b = object_in_canvas(cw, ch, 6 + dx, 5 + dy);
    let p = filter();
    let pad = (2.0 * p.max_wavelength()).ceil() as usize;
    for d in [1, 6] {
        let sa = phase_symmetry(&Spectrum::new(&a, pad), &p, d, 30.0, &Control::default()).unwrap();
        let sb = phase_symmetry(&Spectrum::new(&b, pad), &p, d, 30.0, &Control::default()).unwrap();
        let mut worst = 0.0f32;
        for y in 0..ch - dy {
            for x in 0..cw - dx {
                worst = worst.max((sa.map.get(x, y) - sb.map.get(x + dx, y + dy)).abs());
            }
        }
        eprintln!("MEASURED same-frame translation, d = {d}: max |ΔS| = {worst:.2e}");
        assert!(worst < 1e-5, "d = {d}: shifted map differs by {worst}");
        assert!(sa.map.max() > 0.3, "the map must hold something");
    }
}

#[test]
fn translation_into_a_larger_canvas_translates_the_map() {
    // The object alone in a tight canvas, and the same object at (40, 33) in a canvas 2.5×
    // as large: the padded frames differ in size, so the FFT's periodic copies of the object
    // sit at different distances and only the zero padding keeps them from mattering.
    // Measured max |ΔS| at a padding of 6× the largest wavelength on each side: 7.3e-6
    // (d = 1, the broadest filter) and 6.4e-7 (d = 8); the tolerances are ~7× those. At
    // 1.35× the difference is printed for information and bounded by 8e-3, the error measured
    // there against non-periodic filtering before the first line of code.
    let small = object_in_canvas(40, 32, 5, 4);
    let large = object_in_canvas(100, 90, 45, 37);
    let p = filter();
    let diff = |pad_factor: f64, d: u32| {
        let pad = (pad_factor * p.max_wavelength()).ceil() as usize;
        let ss = phase_symmetry(
            &Spectrum::new(&small, pad),
            &p,
            d,
            10.0,
            &Control::default(),
        )
        .unwrap();
        let sl = phase_symmetry(
            &Spectrum::new(&large, pad),
            &p,
            d,
            10.0,
            &Control::default(),
        )
        .unwrap();
        let mut worst = 0.0f32;
        for y in 0..32 {
            for x in 0..40 {
                worst = worst.max((ss.map.get(x, y) - sl.map.get(x + 40, y + 33)).abs());
            }
        }
        eprintln!("MEASURED larger-canvas translation, pad {pad_factor}×λmax, d = {d}: max |ΔS| = {worst:.2e}");
        worst
    };
    for (d, tol) in [(1u32, 5e-5f32), (8, 5e-6)] {
        let worst = diff(6.0, d);
        assert!(worst < tol, "d = {d}: {worst} ≥ {tol}");
        let worst = diff(1.35, d);
        assert!(worst < 8e-3, "d = {d}, default padding: {worst}");
    }
}

#[test]
fn pipeline_translation_moves_the_caustic_with_the_object_and_quad() {
    // The object and the quad moved by (17, 9) on a uniform floor: the pipeline's frame
    // follows the object's bounding box, so depth and maps are bit-identical, and the
    // composited pixels are the same moved, up to f64 rounding in the homography (≪ 1e-6).
    let (w, h) = (200, 150);
    let (dx, dy) = (17usize, 9usize);
    let make = |ox: f64, oy: f64| {
        let (mut img, mask) = ball_scene(w, h, ox, oy, 22.0);
        // A uniform floor (the scene's has a vertical gradient), so a shift changes nothing
        // but the position.
        for (p, &m) in img.pixels.iter_mut().zip(&mask.data) {
            if m == 0.0 {
                *p = [0.3, 0.28, 0.25, 1.0];
            }
        }
        (img, mask)
    };
    let (ia, ma) = make(60.0, 50.0);
    let (ib, mb) = make(60.0 + dx as f64, 50.0 + dy as f64);
    let qa: Quad = [[85.0, 60.0], [150.0, 64.0], [160.0, 115.0], [80.0, 110.0]];
    let qb: Quad = qa.map(|[x, y]| [x + dx as f64, y + dy as f64]);
    let mut p = paper_params();
    p.theta = Some(20.0);
    p.maps[1].enabled = true;
    p.maps[1].d = 12;
    p.projection.quad = Some(qa);
    let ra = Pipeline::new()
        .render(&inputs(ia.clone(), ma), &p, &Control::default())
        .unwrap();
    p.projection.quad = Some(qb);
    let rb = Pipeline::new()
        .render(&inputs(ib.clone(), mb), &p, &Control::default())
        .unwrap();
    assert_eq!(
        ra.maps.geometry.frame.x + dx as i64,
        rb.maps.geometry.frame.x
    );
    for i in 0..2 {
        let (a, b) = (
            ra.maps.maps[i].as_ref().unwrap(),
            rb.maps.maps[i].as_ref().unwrap(),
        );
        assert!(
            a.map
                .data
                .iter()
                .zip(&b.map.data)
                .all(|(x, y)| x.to_bits() == y.to_bits()),
            "map {i} changed with a pure translation"
        );
    }
    let mut worst = 0.0f32;
    let mut changed = 0;
    for y in 0..h - dy {
        for x in 0..w - dx {
            let pa = ra.image.get(x, y);
            let pb = rb.image.get(x + dx, y + dy);
            for c in 0..3 {
                worst = worst.max((pa[c] - pb[c]).abs());
            }
            changed += (pa != ia.get(x, y)) as usize;
        }
    }
    eprintln!("MEASURED pipeline translation: max |Δ| = {worst:.2e} over {changed} lit pixels");
    assert!(
        changed > 500,
        "the caustic must light the floor ({changed} pixels)"
    );
    assert!(worst < 1e-6, "translated render differs by {worst}");
}

fn scene_and_params() -> (Inputs, EditParams, Image) {
    let (image, mask) = ball_scene(160, 120, 55.0, 48.0, 24.0);
    let mut p = paper_params();
    p.theta = Some(35.0);
    p.maps[1].enabled = true;
    p.maps[1].d = 20;
    p.projection.quad = Some([[78.0, 66.0], [150.0, 70.0], [156.0, 116.0], [70.0, 112.0]]);
    (inputs(image.clone(), mask), p, image)
}

#[test]
fn alpha_zero_leaves_the_image_bit_identical() {
    let (inp, mut p, image) = scene_and_params();
    p.maps[0].alpha = 0.0;
    p.maps[1].alpha = 0.0;
    let r = Pipeline::new()
        .render(&inp, &p, &Control::default())
        .unwrap();
    assert!(
        r.maps.maps[0].as_ref().unwrap().map.max() > 0.1,
        "the maps are not empty"
    );
    assert!(same_bits(&r.image, &image), "α = 0 changed pixels");
    // And the same edit with α > 0 does change it (the check above can fail).
    p.maps[0].alpha = 0.5;
    let r = Pipeline::new()
        .render(&inp, &p, &Control::default())
        .unwrap();
    assert!(!same_bits(&r.image, &image));
}

/// ΔL = L(out) − L(in) per pixel, in f64 from the f32 channels.
fn added_luminance(out: &Image, inp: &Image) -> Vec<f64> {
    out.pixels
        .iter()
        .zip(&inp.pixels)
        .map(|(a, b)| {
            let la = 0.2126 * a[0] as f64 + 0.7152 * a[1] as f64 + 0.0722 * a[2] as f64;
            let lb = 0.2126 * b[0] as f64 + 0.7152 * b[1] as f64 + 0.0722 * b[2] as f64;
            la - lb
        })
        .collect()
}

/// |ΔL(2α) − 2·ΔL(α)| bound. Each output channel `c + ΔL·k` is rounded to f32 (half an ulp,
/// ≤ 6e-8 of the channel); ΔL(2α) − 2ΔL(α) combines three rounded luminances (Lc(2α), twice
/// Lc(α), and L), each ≤ 3 channel roundings ≈ 1.8e-7·|Lc|, ≈ 5.4e-7·|Lc| in all if every
/// channel were ≈ Lc; saturated colours have channels above Lc (up to Lc/0.0722 in blue), so
/// ×2.7 gives 1.44e-6·|Lc|. And luminance(k) = 1 only to f32 rounding: + 1e-6·|ΔL|.
fn linearity_bound(lc: f64, dl: f64) -> f64 {
    1.44e-6 * lc.abs() + 1e-6 * dl.abs()
}

#[test]
fn doubling_alpha_doubles_the_added_luminance() {
    // Through `composite` on a random image (colours, near-black pixels, HDR values) and a
    // random S'.
    let mut rng = Rng(42);
    let (w, h) = (40, 30);
    let img = Image::from_fn(w, h, |x, _| {
        let s = if x % 7 == 0 {
            1e-4
        } else if x % 11 == 0 {
            40.0
        } else {
            1.0
        };
        [
            (rng.uniform() * s) as f32,
            (rng.uniform() * s) as f32,
            (rng.uniform() * s) as f32,
            1.0,
        ]
    });
    let pl = PlacedPlane {
        rect: Rect::new(3, 2, 30, 25),
        plane: Plane::from_fn(30, 25, |x, y| ((x * 7 + y * 13) % 17) as f32 / 16.0),
    };
    for alpha in [0.01f32, 0.5, 3.0, 1e3] {
        let o1 = composite::composite(
            &img,
            &[Layer { alpha, map: &pl }],
            &CompositeParams::default(),
        );
        let o2 = composite::composite(
            &img,
            &[Layer {
                alpha: 2.0 * alpha,
                map: &pl,
            }],
            &CompositeParams::default(),
        );
        let d1 = added_luminance(&o1, &img);
        let d2 = added_luminance(&o2, &img);
        for i in 0..w * h {
            let (x, y) = (i % w, i / w);
            let want = alpha as f64 * pl.at(x, y) as f64;
            let lc = luminance([o2.pixels[i][0], o2.pixels[i][1], o2.pixels[i][2]]) as f64;
            assert!(
                (d2[i] - 2.0 * d1[i]).abs() <= linearity_bound(lc, d2[i]),
                "α {alpha} at ({x},{y}): ΔL(2α) = {}, 2ΔL(α) = {}",
                d2[i],
                2.0 * d1[i]
            );
            // And ΔL is α·S' itself (eq. 2).
            assert!(
                (d1[i] - want).abs() <= linearity_bound(lc, want),
                "eq. 2 at ({x},{y})"
            );
        }
    }
}

#[test]
fn doubling_alpha_through_the_pipeline_and_exr_files() {
    // The render with α and with 2α, each saved as float EXR and loaded back: the EXR keeps
    // every f32 bit, so (Lc − L) doubles within the rounding bound above.
    let (inp, mut p, image) = scene_and_params();
    p.maps[1].enabled = false;
    let dir = tempfile::tempdir().unwrap();
    let mut deltas = vec![];
    for (i, alpha) in [0.4, 0.8].into_iter().enumerate() {
        p.maps[0].alpha = alpha;
        let r = Pipeline::new()
            .render(&inp, &p, &Control::default())
            .unwrap();
        let path = dir.path().join(format!("out{i}.exr"));
        io::save_image(&path, &r.image, &ExportOptions::default()).unwrap();
        let (back, info) = io::load_image(&path).unwrap();
        assert!(info.hdr && info.bits_per_sample == 32);
        assert!(
            same_bits(&back, &r.image),
            "a float EXR round trip changed bits"
        );
        deltas.push((added_luminance(&back, &image), back));
    }
    let mut lit = 0;
    for i in 0..image.pixels.len() {
        let (d1, d2) = (deltas[0].0[i], deltas[1].0[i]);
        let q = deltas[1].1.pixels[i];
        let lc = luminance([q[0], q[1], q[2]]) as f64;
        assert!(
            (d2 - 2.0 * d1).abs() <= linearity_bound(lc, d2),
            "pixel {i}: {d2} vs 2×{d1}"
        );
        lit += (d1 > 1e-4) as usize;
    }
    assert!(lit > 500, "only {lit} pixels lit");
}

#[test]
fn nothing_changes_outside_the_quad_or_on_the_object() {
    let (inp, p, image) = scene_and_params();
    let q = p.projection.quad.unwrap();
    let r = Pipeline::new()
        .render(&inp, &p, &Control::default())
        .unwrap();
    let (mut inside_changed, mut outside) = (0, 0);
    for y in 0..image.height {
        for x in 0..image.width {
            let (cx, cy) = (x as f64 + 0.5, y as f64 + 0.5);
            let a = image.get(x, y);
            let b = r.image.get(x, y);
            let same = a.iter().zip(&b).all(|(u, v)| u.to_bits() == v.to_bits());
            // A pixel whose centre is outside the quad (by more than 1e-6 px, far beyond the
            // homography's f64 rounding) must be untouched, bit for bit.
            if !inside_convex(&q, cx, cy, -1e-6) {
                outside += 1;
                assert!(
                    same,
                    "pixel ({x},{y}) outside the quad changed: {a:?} → {b:?}"
                );
            } else if !same {
                inside_changed += 1;
            }
            // The object's own pixels are not lit (projection.on_object is off).
            if inp.mask.get(x, y) >= 1.0 {
                assert!(same, "pixel ({x},{y}) on the object changed");
            }
        }
    }
    assert!(
        outside > 10_000 && inside_changed > 500,
        "{outside} outside, {inside_changed} lit"
    );
}

#[test]
fn preview_at_a_quarter_agrees_with_full_resolution() {
    // Object of 264 px so a factor of 4 keeps the finest wavelength (0.06 × 264 / 4 = 4.0 px)
    // above the engine's 3 px floor. Every length is relative to the object, so the preview
    // computes the same pattern, only coarser; compared as S' (both maps projected onto the
    // same quad at full resolution, the preview's bilinearly upsampled by the projection).
    let (image, mask) = ball_scene(360, 320, 170.0, 150.0, 132.0);
    let inp = inputs(image, mask);
    let mut p = paper_params();
    p.theta = Some(15.0);
    p.maps[1].enabled = true;
    p.maps[1].d = 12;
    p.projection.quad = Some([[20.0, 180.0], [340.0, 190.0], [355.0, 315.0], [5.0, 312.0]]);
    p.projection.on_object = true;
    let mut pipe = Pipeline::new();
    let full = pipe.maps(&inp, &p, 1, &Control::default()).unwrap();
    let prev = pipe.maps(&inp, &p, 4, &Control::default()).unwrap();
    assert_eq!(prev.geometry.factor, 4, "{:?}", prev.warnings);
    let mut stats = Default::default();
    let sf = pipe.project(&inp, &p, &full, &mut stats).unwrap();
    let sp = pipe.project(&inp, &p, &prev, &mut stats).unwrap();
    for i in 0..2 {
        let (a, b) = (sf[i].as_ref().unwrap(), sp[i].as_ref().unwrap());
        assert_eq!(a.rect, b.rect);
        let (max, mean) = max_mean_abs(
            a.plane.data.iter().map(|&v| v as f64),
            b.plane.data.iter().map(|&v| v as f64),
        );
        let mean_s =
            a.plane.data.iter().map(|&v| v as f64).sum::<f64>() / a.plane.data.len() as f64;
        eprintln!(
            "MEASURED preview 1/4 vs full, map {} (d = {}): S' max |Δ| = {max:.3e}, mean |Δ| = \
             {mean:.3e} (mean S' = {mean_s:.3e})",
            i + 1,
            p.maps[i].d
        );
        assert!(mean < PREVIEW_MEAN_TOL, "map {i}: mean |ΔS'| = {mean}");
        assert!(max < PREVIEW_MAX_TOL, "map {i}: max |ΔS'| = {max}");
    }
}

/// Preview tolerances. The preview box-filters the frame by 4 (so depth, and the highest
/// frequencies of S, are smoothed), runs the same relative filters, and is upsampled
/// bilinearly: the difference is a resampling error, largest at the narrow rings of the
/// pattern. Measured on this scene (S' in [0, 1], mean S' 0.15 and 0.07): mean |ΔS'| 5.8e-3
/// (d = 4) and 6.6e-3 (d = 12), max |ΔS'| 0.098 and 0.085. Bounds at about 2× those; a
/// preview whose wavelengths were fixed in pixels instead of following the object differs by
/// ≥ 0.3.
const PREVIEW_MEAN_TOL: f64 = 0.015;
const PREVIEW_MAX_TOL: f64 = 0.2;

/// An ellipsoid's depth and its support as a weight.
fn ellipse_frame(angle_deg: f64, minor_radius: f64) -> (Plane, Plane) {
    let (w, h) = (96, 96);
    let e = ellipsoid(w, h, 48.0, 48.0, 30.0, minor_radius, angle_deg);
    let depth = Plane {
        width: w,
        height: h,
        data: e.iter().map(|&v| v as f32).collect(),
    };
    let weight = Plane {
        width: w,
        height: h,
        data: e.iter().map(|&v| (v > 0.0) as u8 as f32).collect(),
    };
    (depth, weight)
}

#[test]
fn theta_search_coarse_to_fine_matches_exhaustive_on_ellipses() {
    // θ* of an ellipse, d = 1: measured, θ* is the direction of the ellipse's MAJOR axis (mod
    // 180°, anticlockwise from +x as displayed). The d = 1 filter at θ looks along θ; along the
    // major axis the profile is one wide even bump, which fills the object with symmetric
    // response, while across it the narrow profile gives rings. Checked within 3° (1° grid;
    // the pixel grid shifts a 60×24 px ellipse's optimum by about 1°). The coarse-to-fine
    // search must score within 0.5% of the exhaustive one (measured: it finds the same angle,
    // ratio 1.000000, with 22–25 instead of 180 evaluations).
    let p = FilterParams {
        min_wavelength: 4.0,
        ..FilterParams::default()
    };
    let pad = (1.35 * p.max_wavelength()).ceil() as usize;
    let mut results = vec![];
    for (major, b) in [
        (0.0, 12.0),
        (30.0, 12.0),
        (47.0, 20.0),
        (75.0, 16.0),
        (120.0, 12.0),
        (163.0, 20.0),
    ] {
        let (depth, weight) = ellipse_frame(major, b);
        let spec = Spectrum::new(&depth, pad);
        let ctl = Control::default();
        let ex = search_theta(&spec, &p, Some(&weight), ThetaSearch::Exhaustive, &ctl).unwrap();
        let cf = search_theta(&spec, &p, Some(&weight), ThetaSearch::CoarseToFine, &ctl).unwrap();
        let ratio = cf.score / ex.score;
        eprintln!(
            "MEASURED ellipse 60×{} px, major axis {major}°: exhaustive θ* = {} (score {:.4}), \
             coarse-to-fine θ* = {} (score {:.4}, ratio {ratio:.6}, {} vs {} evaluations)",
            2.0 * b,
            ex.theta_deg,
            ex.score,
            cf.theta_deg,
            cf.score,
            cf.evaluations,
            ex.evaluations
        );
        assert_eq!(ex.evaluations, 180);
        assert!(
            cf.evaluations < 60,
            "coarse-to-fine took {} evaluations",
            cf.evaluations
        );
        results.push((major, ex.theta_deg, cf.theta_deg, ratio));
    }
    for (major, ex, cf, ratio) in results {
        let off = |t: f64| {
            let d = (t - major).rem_euclid(180.0);
            d.min(180.0 - d)
        };
        assert!(
            (0.995..=1.0 + 1e-12).contains(&ratio),
            "score ratio {ratio}"
        );
        assert!(off(ex) <= 3.0, "exhaustive θ* {ex} vs major axis {major}");
        assert!(off(cf) <= 3.0, "coarse θ* {cf} vs major axis {major}");
    }
}

#[test]
fn a_warm_pipeline_renders_exactly_like_a_fresh_one() {
    // The stage caches must never serve a stale result: after every edit, the warm
    // pipeline's render equals a fresh pipeline's, bit for bit.
    let (inp, mut p, _) = scene_and_params();
    let mut warm = Pipeline::new();
    type Edit = fn(&mut EditParams);
    let edits: [(&str, Edit); 12] = [
        ("alpha", |p| p.maps[0].alpha = 1.3),
        ("d2", |p| p.maps[1].d = 7),
        ("quad", |p| {
            p.projection.quad.as_mut().unwrap()[1] = [152.0, 64.0]
        }),
        ("feather", |p| p.projection.feather = 0.25),
        ("on_object", |p| p.projection.on_object = true),
        ("polarity", |p| p.filter.polarity = 1),
        ("epsilon", |p| p.filter.epsilon = 0.05),
        ("spread", |p| {
            p.filter.spread = caustics::symmetry::Spread::Cosine
        }),
        ("margin", |p| p.frame.margin = 0.3),
        ("depth gamma", |p| p.depth.gamma = 2.0),
        ("theta searched", |p| p.theta = None),
        ("tint", |p| p.composite.tint = [1.0, 0.8, 0.6]),
    ];
    for (name, edit) in edits {
        edit(&mut p);
        let a = warm.render(&inp, &p, &Control::default()).unwrap();
        let b = Pipeline::new()
            .render(&inp, &p, &Control::default())
            .unwrap();
        assert!(
            same_bits(&a.image, &b.image),
            "after editing {name} the warm pipeline differs"
        );
    }
}

#[test]
fn projection_cache_is_not_fooled_by_a_reused_map_address() {
    // The projection cache is keyed on the map's content key (`MapsOutput::map_keys`), never
    // its address. The map cache holds 8 maps and the projection cache 4 projections, so a
    // caller that computes maps without projecting them (the editor's preview; here `maps()`)
    // evicts and frees a map whose projection is still cached, and the allocator may hand the
    // freed block to the next map: keyed by address, `project` would then return the old
    // map's S' for a different map.
    let (inp, mut p, _) = scene_and_params();
    p.maps[1].enabled = false;
    let mut pipe = Pipeline::new();
    p.maps[0].d = 4;
    let first = pipe.render(&inp, &p, &Control::default()).unwrap();
    let old_addr = Arc::as_ptr(first.maps.maps[0].as_ref().unwrap()) as usize;
    drop(first);
    let mut reused = false;
    for d in 5..=19 {
        p.maps[0].d = d;
        // Maps only (no projection), then a full render of the next d.
        let m = pipe.maps(&inp, &p, 1, &Control::default()).unwrap();
        let addr = Arc::as_ptr(m.maps[0].as_ref().unwrap()) as usize;
        drop(m);
        if addr == old_addr {
            reused = true;
            p.maps[0].d = d;
            let warm = pipe.render(&inp, &p, &Control::default()).unwrap();
            let fresh = Pipeline::new()
                .render(&inp, &p, &Control::default())
                .unwrap();
            let mut p4 = p.clone();
            p4.maps[0].d = 4;
            let stale = Pipeline::new()
                .render(&inp, &p4, &Control::default())
                .unwrap();
            eprintln!(
                "MEASURED reused address at d = {d}: warm render equals the d = 4 render: {}",
                same_bits(&warm.image, &stale.image)
            );
            assert!(
                same_bits(&warm.image, &fresh.image),
                "d = {d}: the map landed at the address of the evicted d = 4 map and its \
                 render shows the stale d = 4 projection"
            );
            break;
        }
    }
    if !reused {
        // The allocator did not reuse the block this time; nothing to conclude.
        eprintln!("NOTE: no map reused the evicted map's address; the hazard was not exercised");
    }
}
