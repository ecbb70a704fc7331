//! Hostile inputs: NaN, ±Inf and negative values in files and handed to the library
//! unsanitised, masks (empty, one pixel, lines, touching the border, the whole image) and
//! quads (degenerate, partly or wholly outside the image, under a pixel, enormous). Every
//! result is checked finite and, where it is a computation, deterministic (run twice, same
//! bits); what is refused is refused with the reason.

mod common;
mod extremes_support;

use caustics::composite::{self, CompositeParams};
use caustics::control::Control;
use caustics::io::{self, ExportOptions};
use caustics::pipeline::{Pipeline, RenderOutput};
use caustics::projection::{validate_quad, Quad};
use caustics::raster::luminance;
use caustics::{Error, Image, Plane, Rect};
use common::*;
use extremes_support::*;

// ----------------------------------------------------------------------------------------
// Non-finite and negative values
// ----------------------------------------------------------------------------------------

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
