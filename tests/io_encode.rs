//! Writing image files (`caustics::io::save_image` and the plane writers): options, round
//! trips through every format and depth, the treatment of values outside [0, 1], and rasters
//! or options refused before anything is written.

mod io_support;

use caustics::io::{
    linear_to_srgb, load_image, load_mask, load_plane, save_image, save_mask_png, save_plane_exr,
    save_plane_png16, ExportColour, ExportOptions, FileFormat, Highlights, ROLLOFF_KNEE,
};
use caustics::{Error, Image, Plane};
use io_support::*;
use std::path::{Path, PathBuf};

// --- formats and options -------------------------------------------------------------------

#[test]
fn file_format_from_path_and_names() {
    let f = |s: &str| FileFormat::from_path(Path::new(s));
    assert_eq!(f("a/b.png").unwrap(), FileFormat::Png);
    assert_eq!(f("B.PNG").unwrap(), FileFormat::Png);
    assert_eq!(f("x.jpg").unwrap(), FileFormat::Jpeg);
    assert_eq!(f("x.JPEG").unwrap(), FileFormat::Jpeg);
    assert_eq!(f("x.tif").unwrap(), FileFormat::Tiff);
    assert_eq!(f("x.Tiff").unwrap(), FileFormat::Tiff);
    assert_eq!(f("x.exr").unwrap(), FileFormat::Exr);
    assert!(matches!(f("x.bmp"), Err(Error::UnsupportedFormat { .. })));
    assert!(matches!(f("noext"), Err(Error::UnsupportedFormat { .. })));
    for fmt in FileFormat::ALL {
        let p = PathBuf::from(format!("out.{}", fmt.extension()));
        assert_eq!(FileFormat::from_path(&p).unwrap(), fmt);
    }
    assert_eq!(
        serde_json::to_string(&FileFormat::Jpeg).unwrap(),
        "\"jpeg\""
    );
    assert_eq!(
        serde_json::from_str::<FileFormat>("\"exr\"").unwrap(),
        FileFormat::Exr
    );
}

#[test]
fn export_options_default_and_serde() {
    let d = ExportOptions::default();
    assert_eq!(d.bits, None);
    assert!(!d.exr_half);
    assert_eq!(d.jpeg_quality, 92);
    assert_eq!(d.highlights, Highlights::Clip);
    assert_eq!(d.colour, ExportColour::Source);
    let o = ExportOptions {
        bits: Some(16),
        exr_half: true,
        jpeg_quality: 80,
        highlights: Highlights::Rolloff,
        colour: ExportColour::Srgb,
    };
    let s = serde_json::to_string(&o).unwrap();
    assert!(s.contains("\"rolloff\""), "{s}");
    assert!(s.contains("\"srgb\""), "{s}");
    assert_eq!(serde_json::from_str::<ExportOptions>(&s).unwrap(), o);
    let partial: ExportOptions = serde_json::from_str(r#"{"bits": 8}"#).unwrap();
    assert_eq!(partial.bits, Some(8));
    assert_eq!(partial.jpeg_quality, 92);
}

#[test]
fn highlight_treatments() {
    let r = Highlights::Rolloff;
    assert_eq!(r.apply(0.5), 0.5);
    assert_eq!(r.apply(ROLLOFF_KNEE), ROLLOFF_KNEE);
    // Slope 1 just above the knee, then compressive, increasing, asymptote 1.
    let e = 1e-3;
    let slope = (r.apply(ROLLOFF_KNEE + e) - r.apply(ROLLOFF_KNEE)) / e;
    assert!((slope - 1.0).abs() < 3e-3, "slope {slope}");
    assert!((r.apply(1.0) - (0.8 + 0.2 * (1.0 - (-1.0f32).exp()))).abs() < 1e-6);
    assert!((r.apply(1.0) - 0.926_424).abs() < 1e-5);
    let mut prev = 0.0;
    for i in 0..400 {
        let y = r.apply(i as f32 * 0.01);
        assert!(y >= prev && y <= 1.0);
        prev = y;
    }
    assert!(r.apply(10.0) > 0.9999);
    assert_eq!(r.apply(f32::INFINITY), 1.0);
    assert_eq!(Highlights::Clip.apply(0.9), 0.9);
    assert_eq!(Highlights::Clip.apply(3.0), 1.0);
    for h in [Highlights::Clip, Highlights::Rolloff] {
        assert_eq!(h.apply(-0.5), 0.0);
        assert_eq!(h.apply(f32::NAN), 0.0);
    }
}

// --- round trips ---------------------------------------------------------------------------

#[test]
fn png8_round_trip_rgb_and_rgba_exact() {
    let d = dir();
    for alpha in [false, true] {
        let img = coded_image(23, 17, alpha);
        let p = d.path().join(format!("a{alpha}.png"));
        save_image(&p, &img, &ExportOptions::default()).unwrap();
        let (back, info) = load_image(&p).unwrap();
        assert_eq!(back, img, "alpha {alpha}");
        assert_eq!(info.format, FileFormat::Png);
        assert_eq!(info.bits_per_sample, 8);
        assert_eq!(info.has_alpha, alpha);
        assert_eq!(info.channels, if alpha { 4 } else { 3 });
        assert!(!info.hdr);
        assert_eq!(info.non_finite, 0);
    }
}

#[test]
fn png16_round_trip_rgb_and_rgba() {
    let d = dir();
    let opts = ExportOptions {
        bits: Some(16),
        ..Default::default()
    };
    for alpha in [false, true] {
        let mut img = smooth_image(31, 9);
        img.has_alpha = alpha;
        if alpha {
            for (i, p) in img.pixels.iter_mut().enumerate() {
                p[3] = (i % 17) as f32 / 16.0;
            }
        }
        let p = d.path().join(format!("b{alpha}.png"));
        save_image(&p, &img, &opts).unwrap();
        let (back, info) = load_image(&p).unwrap();
        assert_eq!(info.bits_per_sample, 16);
        assert_eq!(info.has_alpha, alpha);
        let e = max_diff(&back, &img);
        assert!(e < 3e-5, "max error {e}");
        assert!(
            e > 0.0 || !alpha,
            "16-bit quantisation should show somewhere"
        );
    }
}

#[test]
fn jpeg_round_trip_within_tolerance_and_drops_alpha() {
    let d = dir();
    let mut img = smooth_image(64, 48);
    img.has_alpha = true;
    let p = d.path().join("c.jpg");
    save_image(&p, &img, &ExportOptions::default()).unwrap();
    let (back, info) = load_image(&p).unwrap();
    assert_eq!(info.format, FileFormat::Jpeg);
    assert!(!info.has_alpha && !back.has_alpha);
    assert_eq!(info.channels, 3);
    let mean: f32 = back
        .pixels
        .iter()
        .zip(&img.pixels)
        .map(|(a, b)| (0..3).map(|c| (a[c] - b[c]).abs()).sum::<f32>())
        .sum::<f32>()
        / (3 * img.pixels.len()) as f32;
    assert!(mean < 0.01, "mean error {mean}");
    assert!(back.pixels.iter().all(|p| p[3] == 1.0));
    // Options are checked.
    let bad = ExportOptions {
        jpeg_quality: 0,
        ..Default::default()
    };
    assert!(matches!(
        save_image(&p, &img, &bad),
        Err(Error::Parameter { .. })
    ));
    let bad = ExportOptions {
        bits: Some(16),
        ..Default::default()
    };
    assert!(matches!(
        save_image(&p, &img, &bad),
        Err(Error::Parameter { .. })
    ));
}

#[test]
fn tiff_round_trip_8_and_16_bits() {
    let d = dir();
    for alpha in [false, true] {
        let img = coded_image(19, 11, alpha);
        let p8 = d.path().join(format!("d{alpha}.tif"));
        save_image(
            &p8,
            &img,
            &ExportOptions {
                bits: Some(8),
                ..Default::default()
            },
        )
        .unwrap();
        let (back, info) = load_image(&p8).unwrap();
        assert_eq!(info.format, FileFormat::Tiff);
        assert_eq!(info.bits_per_sample, 8);
        assert_eq!(back, img);

        let p16 = d.path().join(format!("e{alpha}.tiff"));
        let smooth = Image {
            has_alpha: alpha,
            ..smooth_image(40, 7)
        };
        save_image(&p16, &smooth, &ExportOptions::default()).unwrap();
        let (back, info) = load_image(&p16).unwrap();
        assert_eq!(info.bits_per_sample, 16, "TIFF defaults to 16 bits");
        assert_eq!(info.has_alpha, alpha);
        assert_eq!(info.channels, if alpha { 4 } else { 3 });
        assert!(max_diff(&back, &smooth) < 3e-5);
    }
}

#[test]
fn exr_float_round_trip_keeps_values_above_one_and_negatives() {
    let d = dir();
    for alpha in [false, true] {
        let img = hdr_image(alpha);
        let p = d.path().join(format!("f{alpha}.exr"));
        save_image(&p, &img, &ExportOptions::default()).unwrap();
        let (back, info) = load_image(&p).unwrap();
        assert_eq!(back, img);
        assert_eq!(
            back.get(0, 0),
            [5.0, -0.25, 1e-3, if alpha { 0.5 } else { 1.0 }]
        );
        assert_eq!(info.format, FileFormat::Exr);
        assert_eq!(info.bits_per_sample, 32);
        assert!(info.hdr);
        assert_eq!(info.has_alpha, alpha);
        assert_eq!(info.channels, if alpha { 4 } else { 3 });
    }
}

#[test]
fn exr_half_round_trip() {
    let d = dir();
    let opts = ExportOptions {
        exr_half: true,
        ..Default::default()
    };
    for alpha in [false, true] {
        let mut img = hdr_image(alpha);
        img.pixels[1] = [1e6, 0.1, 0.3, 1.0];
        let p = d.path().join(format!("g{alpha}.exr"));
        save_image(&p, &img, &opts).unwrap();
        let (back, info) = load_image(&p).unwrap();
        assert_eq!(info.bits_per_sample, 16);
        assert_eq!(back.get(0, 0)[0], 5.0);
        assert_eq!(back.get(0, 0)[1], -0.25);
        // Out of half range: clamped, not infinite.
        assert_eq!(back.get(1, 0)[0], 65504.0);
        assert_eq!(info.non_finite, 0);
        for (a, b) in back.pixels.iter().zip(&img.pixels).skip(2) {
            for c in 0..4 {
                assert!(
                    (a[c] - b[c]).abs() <= b[c].abs() * 1e-3 + 1e-6,
                    "{a:?} vs {b:?}"
                );
            }
        }
    }
}

#[test]
fn exr_single_channel_planes() {
    let d = dir();
    let plane = Plane::from_fn(9, 4, |x, y| x as f32 * 1.5 - y as f32);
    let p = d.path().join("depth.exr");
    save_plane_exr(&p, &plane).unwrap();
    assert_eq!(load_plane(&p).unwrap(), plane);
    let (img, info) = load_image(&p).unwrap();
    assert_eq!(info.channels, 1);
    assert!(!img.has_alpha);
    assert_eq!(img.get(3, 1), [3.5, 3.5, 3.5, 1.0]);
}

#[test]
fn exr_non_finite_values_are_counted_and_sanitised() {
    let d = dir();
    let mut img = hdr_image(false);
    img.pixels[2] = [f32::NAN, 0.5, 0.5, 1.0];
    img.pixels[3] = [f32::INFINITY, f32::NAN, 0.0, 1.0];
    img.pixels[4] = [0.1, f32::NEG_INFINITY, 0.0, 1.0];
    let p = d.path().join("nan.exr");
    save_image(&p, &img, &ExportOptions::default()).unwrap();
    let (back, info) = load_image(&p).unwrap();
    assert_eq!(info.non_finite, 3);
    assert!(back.pixels.iter().flatten().all(|v| v.is_finite()));
    assert_eq!(back.pixels[2][0], 0.0);
    // +Inf becomes the largest finite value of the image (6.0 here), -Inf 0.
    assert_eq!(back.pixels[3][0], 6.0);
    assert_eq!(back.pixels[3][1], 0.0);
    assert_eq!(back.pixels[4][1], 0.0);
    assert_eq!(back.pixels[5], img.pixels[5]);
    // Planes are sanitised too.
    let plane = load_plane(&p).unwrap();
    assert!(plane.data.iter().all(|v| v.is_finite()));
}

// --- masks and planes ----------------------------------------------------------------------

#[test]
fn mask_png_round_trip() {
    let d = dir();
    let m = Plane::from_fn(16, 4, |x, y| ((x + y * 16) * 4) as f32 / 255.0);
    let p = d.path().join("mask.png");
    save_mask_png(&p, &m).unwrap();
    assert_eq!(load_mask(&p, Some((16, 4))).unwrap(), m);
    let (_, info) = load_image(&p).unwrap();
    assert_eq!((info.channels, info.bits_per_sample), (1, 8));
    // Out of range values clamp.
    save_mask_png(&p, &Plane::from_fn(2, 1, |x, _| x as f32 * 3.0 - 1.0)).unwrap();
    assert_eq!(load_mask(&p, None).unwrap().data, vec![0.0, 1.0]);
}

#[test]
fn planes_are_data_not_light() {
    let d = dir();
    let plane = Plane::from_fn(20, 3, |x, y| {
        (x as f32 / 19.0) * (0.999 - y as f32 * 0.3) + 1e-4
    });
    let p = d.path().join("depth16.png");
    save_plane_png16(&p, &plane).unwrap();
    let back = load_plane(&p).unwrap();
    let err = back
        .data
        .iter()
        .zip(&plane.data)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f32::max);
    assert!(err <= 0.5 / 65535.0 + 1e-7, "error {err}");
    assert!(err > 0.0);
    let (_, info) = load_image(&p).unwrap();
    assert_eq!((info.channels, info.bits_per_sample), (1, 16));

    // Colour depth maps: Rec. 709 weights on the stored values.
    use image::ExtendedColorType as C;
    let p = d.path().join("rgbdepth.png");
    save_raw(
        &p,
        &[255, 0, 0, 0, 255, 0, 0, 0, 255, 128, 128, 128],
        4,
        1,
        C::Rgb8,
    );
    let pl = load_plane(&p).unwrap();
    assert!((pl.data[0] - 0.2126).abs() < 1e-6);
    assert!((pl.data[1] - 0.7152).abs() < 1e-6);
    assert!((pl.data[2] - 0.0722).abs() < 1e-6);
    assert!((pl.data[3] - 128.0 / 255.0).abs() < 1e-6);
}

/// The nearest 8-bit code of a value in [0, 1].
fn q8(v: f32) -> u8 {
    (v * 255.0 + 0.5) as u8
}

// --- LDR export of out-of-range values -----------------------------------------------------

#[test]
fn ldr_export_clips_or_rolls_off() {
    let d = dir();
    let img = Image::from_fn(4, 1, |x, _| {
        let v = [2.0, -0.5, 0.9, 0.5][x];
        [v, v, v, 1.0]
    });
    let p = d.path().join("hl.png");
    let raw8 = |p: &Path| image::open(p).unwrap().into_rgb8().into_raw();
    save_image(&p, &img, &ExportOptions::default()).unwrap();
    let clip = raw8(&p);
    assert_eq!(clip[0], 255);
    assert_eq!(clip[3], 0);
    assert_eq!(clip[6], q8(linear_to_srgb(0.9)));
    assert_eq!(clip[9], 188);
    save_image(
        &p,
        &img,
        &ExportOptions {
            highlights: Highlights::Rolloff,
            ..Default::default()
        },
    )
    .unwrap();
    let roll = raw8(&p);
    assert_eq!(roll[0], q8(linear_to_srgb(Highlights::Rolloff.apply(2.0))));
    assert_eq!(roll[0], 255, "2.0 rolls off to 0.9995, 255 after rounding");
    assert_eq!(
        roll[6],
        q8(linear_to_srgb(0.8 + 0.2 * (1.0 - (-0.5f32).exp())))
    );
    assert!(roll[6] < clip[6]);
    assert_eq!(roll[9], clip[9], "below the knee nothing changes");
    assert_eq!(roll[3], 0);
}

#[test]
fn save_checks_rasters_and_bits() {
    let d = dir();
    let p = d.path().join("x.png");
    let mut img = Image::new(3, 3);
    assert!(matches!(
        save_image(
            &p,
            &img,
            &ExportOptions {
                bits: Some(12),
                ..Default::default()
            }
        ),
        Err(Error::Parameter { name: "bits", .. })
    ));
    img.pixels.pop();
    assert!(matches!(
        save_image(&p, &img, &ExportOptions::default()),
        Err(Error::Encode { .. })
    ));
    assert!(matches!(
        save_image(&p, &Image::new(0, 0), &ExportOptions::default()),
        Err(Error::Encode { .. })
    ));
    assert!(matches!(
        save_image(
            &d.path().join("x.bmp"),
            &Image::new(2, 2),
            &ExportOptions::default()
        ),
        Err(Error::UnsupportedFormat { .. })
    ));
    assert!(!p.exists());
    let e = save_image(
        &d.path().join("no/such/dir/x.png"),
        &Image::new(2, 2),
        &ExportOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(e, Error::Io { .. }), "{e:?}");
    assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 0);
}

#[test]
fn mask_as_saved_is_what_a_saved_mask_loads_back_as() {
    let dir = tempfile::tempdir().unwrap();
    let mask = Plane::from_fn(67, 41, |x, y| {
        let v = ((x * 37 + y * 101) % 997) as f32 / 900.0 - 0.05;
        if (x + y) % 53 == 0 {
            f32::NAN
        } else {
            v
        }
    });
    let path = dir.path().join("m.png");
    caustics::io::save_mask_png(&path, &mask).unwrap();
    let back = caustics::io::load_mask(&path, Some((67, 41))).unwrap();
    let q = caustics::io::mask_as_saved(&mask);
    assert_eq!(
        q.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        back.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
    assert!(q.data != mask.data, "the test quantises something");
}
