//! Reading image files (`caustics::io::load_image`, `load_mask`, `load_plane`): the sRGB
//! decoding curve, formats recognised by content, channel layouts, orientation, masks and
//! depth maps as data, and broken, hostile or missing files refused with an error naming them.

mod io_support;

use caustics::io::{
    check_dimensions, linear_to_srgb, load_image, load_mask, load_plane, save_image,
    save_plane_exr, srgb16_lut, srgb8_lut, srgb_to_linear, ExportOptions, FileFormat, MAX_PIXELS,
};
use caustics::{Error, Image, Plane};
use io_support::*;
use std::path::{Path, PathBuf};

fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &b in bytes {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

fn png_chunk(kind: &[u8; 4], data: &[u8]) -> Vec<u8> {
    let mut out = (data.len() as u32).to_be_bytes().to_vec();
    let mut body = kind.to_vec();
    body.extend_from_slice(data);
    out.extend_from_slice(&body);
    out.extend_from_slice(&crc32(&body).to_be_bytes());
    out
}

/// A big-endian TIFF/EXIF block holding only the orientation tag.
fn exif_orientation(value: u16) -> Vec<u8> {
    let mut t = b"MM\0\x2a".to_vec();
    t.extend_from_slice(&8u32.to_be_bytes());
    t.extend_from_slice(&1u16.to_be_bytes());
    t.extend_from_slice(&0x0112u16.to_be_bytes());
    t.extend_from_slice(&3u16.to_be_bytes());
    t.extend_from_slice(&1u32.to_be_bytes());
    t.extend_from_slice(&value.to_be_bytes());
    t.extend_from_slice(&[0, 0]);
    t.extend_from_slice(&0u32.to_be_bytes());
    t
}

// --- sRGB ----------------------------------------------------------------------------------

#[test]
fn srgb_curve_exact_values() {
    assert!((srgb_to_linear(0.5) - 0.214_041_14).abs() < 1e-7);
    assert!((linear_to_srgb(0.214_041_14) - 0.5).abs() < 1e-6);
    assert_eq!(srgb_to_linear(0.0), 0.0);
    assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-7);
    assert!((linear_to_srgb(1.0) - 1.0).abs() < 1e-6);
    assert_eq!(srgb_to_linear(0.04045), 0.04045 / 12.92);
    assert_eq!(linear_to_srgb(0.002), 0.002 * 12.92);
    // Both branches meet at the threshold.
    let lo = 0.04045f32 / 12.92;
    let hi = ((0.04045f32 + 0.055) / 1.055).powf(2.4);
    assert!((lo - hi).abs() < 1e-7);
    assert!((srgb_to_linear(0.2) - 0.033_104_766).abs() < 1e-7);
    assert!((linear_to_srgb(0.18) - 0.461_356_1).abs() < 1e-6);
}

#[test]
fn luts_match_the_formula() {
    let l8 = srgb8_lut();
    for (i, &v) in l8.iter().enumerate() {
        assert!(
            (v - srgb_to_linear(i as f32 / 255.0)).abs() < 2e-7,
            "8-bit code {i}"
        );
    }
    assert!((l8[128] - 0.215_860_53).abs() < 1e-7);
    let l16 = srgb16_lut();
    assert_eq!(l16.len(), 65536);
    for (i, &v) in l16.iter().enumerate() {
        assert!(
            (v - srgb_to_linear(i as f32 / 65535.0)).abs() < 4e-7,
            "16-bit code {i}"
        );
    }
}

// --- limits --------------------------------------------------------------------------------

#[test]
fn check_dimensions_limits() {
    let p = Path::new("x.png");
    assert!(check_dimensions(p, 8000, 6000).is_ok());
    assert!(check_dimensions(p, 16384, 16384).is_ok());
    assert!(matches!(
        check_dimensions(p, 16385, 16384),
        Err(Error::TooLarge {
            width: 16385,
            height: 16384,
            limit: MAX_PIXELS,
            ..
        })
    ));
    assert!(matches!(
        check_dimensions(p, u64::MAX, 2),
        Err(Error::TooLarge { .. })
    ));
    assert!(matches!(
        check_dimensions(p, 0, 5),
        Err(Error::Decode { .. })
    ));
}

// --- channels ------------------------------------------------------------------------------

#[test]
fn gray_and_gray_alpha_ldr_sources() {
    use image::ExtendedColorType as C;
    let d = dir();
    let p = d.path().join("g8.png");
    save_raw(&p, &[0, 128, 255, 64], 2, 2, C::L8);
    let (img, info) = load_image(&p).unwrap();
    assert_eq!(
        (info.channels, info.has_alpha, info.bits_per_sample),
        (1, false, 8)
    );
    assert_eq!(
        img.get(1, 0),
        [srgb8_lut()[128]; 3]
            .map(|v| v)
            .into_iter()
            .chain([1.0])
            .collect::<Vec<_>>()[..]
    );

    let p = d.path().join("ga8.png");
    save_raw(&p, &[200, 51, 10, 255], 2, 1, C::La8);
    let (img, info) = load_image(&p).unwrap();
    assert_eq!((info.channels, info.has_alpha), (2, true));
    assert!(img.has_alpha);
    assert_eq!(img.get(0, 0)[3], 0.2);
    assert_eq!(img.get(1, 0)[0], srgb8_lut()[10]);

    let p = d.path().join("g16.tif");
    let v: Vec<u8> = [0u16, 30000, 65535]
        .iter()
        .flat_map(|v| v.to_ne_bytes())
        .collect();
    save_raw(&p, &v, 3, 1, C::L16);
    let (img, info) = load_image(&p).unwrap();
    assert_eq!(
        (info.format, info.channels, info.bits_per_sample),
        (FileFormat::Tiff, 1, 16)
    );
    assert_eq!(img.get(1, 0)[1], srgb16_lut()[30000]);
    assert_eq!(load_plane(&p).unwrap().get(1, 0), 30000.0 / 65535.0);
}

#[test]
fn exr_gray_alpha_and_arbitrary_channels() {
    use exr::prelude::*;
    let d = dir();
    // Y + A
    let ya = d.path().join("ya.exr");
    exr::image::Image::from_channels(
        (4, 3),
        SpecificChannels::build()
            .with_channel("Y")
            .with_channel("A")
            .with_pixel_fn(|p: Vec2<usize>| (f16::from_f32(p.x() as f32 * 2.0), 0.25f32)),
    )
    .write()
    .to_file(&ya)
    .unwrap();
    let (img, info) = load_image(&ya).unwrap();
    assert_eq!(
        (info.channels, info.has_alpha, info.bits_per_sample),
        (2, true, 16)
    );
    assert_eq!(img.get(3, 2), [6.0, 6.0, 6.0, 0.25]);
    // A single oddly named uint channel reads as gray.
    let id = d.path().join("id.exr");
    exr::image::Image::from_channels(
        (5, 2),
        SpecificChannels::build()
            .with_channel("object_id")
            .with_pixel_fn(|p: Vec2<usize>| (p.x() as u32 + 10 * p.y() as u32,)),
    )
    .write()
    .to_file(&id)
    .unwrap();
    let plane = load_plane(&id).unwrap();
    assert_eq!((plane.width, plane.height), (5, 2));
    assert_eq!(plane.get(4, 1), 14.0);
    let (_, info) = load_image(&id).unwrap();
    assert_eq!((info.channels, info.bits_per_sample), (1, 32));
    // Lower-case rgb names are found too.
    let lower = d.path().join("lower.exr");
    exr::image::Image::from_channels(
        (2, 2),
        SpecificChannels::build()
            .with_channel("r")
            .with_channel("g")
            .with_channel("b")
            .with_pixel_fn(|_p: Vec2<usize>| (1.0f32, 2.0f32, 3.0f32)),
    )
    .write()
    .to_file(&lower)
    .unwrap();
    let (img, info) = load_image(&lower).unwrap();
    assert_eq!(info.channels, 3);
    assert_eq!(img.get(1, 1), [1.0, 2.0, 3.0, 1.0]);
}

#[test]
fn float_tiff_is_linear_hdr() {
    let d = dir();
    let p = d.path().join("float.tif");
    let samples: Vec<f32> = vec![5.0, -0.25, 0.5, 0.0, 1.0, 2.0];
    let bytes: Vec<u8> = samples.iter().flat_map(|v| v.to_ne_bytes()).collect();
    save_raw(&p, &bytes, 2, 1, image::ExtendedColorType::Rgb32F);
    let (img, info) = load_image(&p).unwrap();
    assert!(info.hdr);
    assert_eq!((info.bits_per_sample, info.channels), (32, 3));
    assert_eq!(img.get(0, 0), [5.0, -0.25, 0.5, 1.0]);
    assert_eq!(img.get(1, 0), [0.0, 1.0, 2.0, 1.0]);
}

// --- masks ---------------------------------------------------------------------------------

#[test]
fn masks_are_coverage_not_light() {
    use image::ExtendedColorType as C;
    let d = dir();
    let p = d.path().join("m.png");
    save_raw(&p, &[0, 128, 255, 255, 0, 64], 3, 2, C::L8);
    let m = load_mask(&p, Some((3, 2))).unwrap();
    assert_eq!(
        m.data,
        vec![0.0, 128.0 / 255.0, 1.0, 1.0, 0.0, 64.0 / 255.0]
    );

    // Size mismatch names the mask.
    match load_mask(&p, Some((4, 2))) {
        Err(Error::SizeMismatch {
            what,
            got_w: 3,
            got_h: 2,
            want_w: 4,
            want_h: 2,
        }) => {
            assert!(
                what.starts_with("mask ") && what.contains("m.png"),
                "{what}"
            )
        }
        other => panic!("{other:?}"),
    }

    // White paint on transparency: the alpha is the mask.
    let p = d.path().join("alpha.png");
    save_raw(
        &p,
        &[255, 255, 255, 0, 255, 255, 255, 102, 255, 255, 255, 255],
        3,
        1,
        C::Rgba8,
    );
    assert_eq!(load_mask(&p, None).unwrap().data, vec![0.0, 0.4, 1.0]);

    // Varying colour with alpha: luminance times alpha.
    let p = d.path().join("mixed.png");
    save_raw(
        &p,
        &[255, 255, 255, 255, 0, 0, 0, 255, 255, 255, 255, 51],
        3,
        1,
        C::Rgba8,
    );
    let m = load_mask(&p, None).unwrap();
    assert!((m.data[0] - 1.0).abs() < 1e-6 && m.data[1] == 0.0 && (m.data[2] - 0.2).abs() < 1e-6);

    // RGB: luminance of the stored values, no sRGB decoding.
    let p = d.path().join("rgb.png");
    save_raw(&p, &[255, 0, 0, 128, 128, 128], 2, 1, C::Rgb8);
    let m = load_mask(&p, None).unwrap();
    assert!((m.data[0] - 0.2126).abs() < 1e-6);
    assert!((m.data[1] - 128.0 / 255.0).abs() < 1e-6);

    // Float masks clamp to [0, 1].
    let p = d.path().join("m.exr");
    save_plane_exr(&p, &Plane::from_fn(3, 1, |x, _| x as f32 - 0.5)).unwrap();
    assert_eq!(
        load_mask(&p, Some((3, 1))).unwrap().data,
        vec![0.0, 0.5, 1.0]
    );
}

// --- orientation ---------------------------------------------------------------------------

/// 16×8, left half red, right half blue.
fn halves() -> Image {
    Image::from_fn(16, 8, |x, _| {
        if x < 8 {
            [1.0, 0.0, 0.0, 1.0]
        } else {
            [0.0, 0.0, 1.0, 1.0]
        }
    })
}

fn is_red(p: [f32; 4]) -> bool {
    p[0] > 0.6 && p[2] < 0.2
}

fn is_blue(p: [f32; 4]) -> bool {
    p[2] > 0.6 && p[0] < 0.2
}

#[test]
fn jpeg_exif_orientation_is_applied() {
    let d = dir();
    let p = d.path().join("plain.jpg");
    save_image(
        &p,
        &halves(),
        &ExportOptions {
            jpeg_quality: 100,
            ..Default::default()
        },
    )
    .unwrap();
    let bytes = std::fs::read(&p).unwrap();
    assert_eq!(&bytes[..2], &[0xFF, 0xD8]);
    let tiff = exif_orientation(6); // rotate 90° clockwise to display
    let mut app1 = vec![0xFF, 0xE1];
    app1.extend_from_slice(&((2 + 6 + tiff.len()) as u16).to_be_bytes());
    app1.extend_from_slice(b"Exif\0\0");
    app1.extend_from_slice(&tiff);
    let mut oriented = bytes[..2].to_vec();
    oriented.extend_from_slice(&app1);
    oriented.extend_from_slice(&bytes[2..]);
    let q = d.path().join("oriented.jpg");
    std::fs::write(&q, oriented).unwrap();

    let (img, _) = load_image(&q).unwrap();
    assert_eq!((img.width, img.height), (8, 16));
    // The left (red) half is now on top, the right (blue) half at the bottom.
    assert!(is_red(img.get(4, 2)), "{:?}", img.get(4, 2));
    assert!(is_blue(img.get(4, 13)), "{:?}", img.get(4, 13));
    let (plain, _) = load_image(&p).unwrap();
    assert_eq!((plain.width, plain.height), (16, 8));
}

#[test]
fn png_exif_orientation_is_applied() {
    let d = dir();
    let p = d.path().join("plain.png");
    save_image(&p, &halves(), &ExportOptions::default()).unwrap();
    let bytes = std::fs::read(&p).unwrap();
    // Signature (8) + IHDR chunk (4 + 4 + 13 + 4): insert eXIf right after.
    let mut oriented = bytes[..33].to_vec();
    oriented.extend_from_slice(&png_chunk(b"eXIf", &exif_orientation(8))); // rotate 270° cw
    oriented.extend_from_slice(&bytes[33..]);
    let q = d.path().join("oriented.png");
    std::fs::write(&q, oriented).unwrap();
    let (img, _) = load_image(&q).unwrap();
    assert_eq!((img.width, img.height), (8, 16));
    // Rotating counter-clockwise puts the right (blue) half on top.
    assert!(is_blue(img.get(4, 2)));
    assert!(is_red(img.get(4, 13)));
    // Orientation 3: 180°, same size, halves swapped.
    let mut flipped = bytes[..33].to_vec();
    flipped.extend_from_slice(&png_chunk(b"eXIf", &exif_orientation(3)));
    flipped.extend_from_slice(&bytes[33..]);
    std::fs::write(&q, flipped).unwrap();
    let (img, _) = load_image(&q).unwrap();
    assert_eq!((img.width, img.height), (16, 8));
    assert!(is_blue(img.get(1, 1)) && is_red(img.get(14, 1)));
}

#[test]
fn tiff_orientation_tag_is_applied() {
    use tiff::encoder::{colortype::RGB8, TiffEncoder};
    let d = dir();
    let p = d.path().join("oriented.tif");
    // 0 and 1 are the codes 0 and 255 in sRGB as in linear light.
    let buf: Vec<u8> = halves()
        .pixels
        .iter()
        .flat_map(|p| p[..3].iter().map(|&v| (v * 255.0) as u8))
        .collect();
    let mut file = std::fs::File::create(&p).unwrap();
    let mut enc = TiffEncoder::new(&mut file).unwrap();
    let mut img = enc.new_image::<RGB8>(16, 8).unwrap();
    img.encoder()
        .write_tag(tiff::tags::Tag::Orientation, 6u16)
        .unwrap();
    img.write_data(&buf).unwrap();
    drop(file);
    let (img, info) = load_image(&p).unwrap();
    assert_eq!(info.format, FileFormat::Tiff);
    assert_eq!((img.width, img.height), (8, 16));
    assert!(is_red(img.get(4, 2)) && is_blue(img.get(4, 13)));
}

// --- broken inputs -------------------------------------------------------------------------

fn noisy_png(d: &Path) -> PathBuf {
    let mut seed = 12345u32;
    let img = Image::from_fn(64, 64, |_, _| {
        let mut r = || {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (seed >> 8) as f32 / (1u32 << 24) as f32
        };
        [r(), r(), r(), 1.0]
    });
    let p = d.join("noise.png");
    save_image(&p, &img, &ExportOptions::default()).unwrap();
    p
}

#[test]
fn empty_truncated_and_corrupted_files_are_decode_errors() {
    let d = dir();
    let good = noisy_png(d.path());
    let bytes = std::fs::read(&good).unwrap();

    let empty = d.path().join("empty.png");
    std::fs::write(&empty, b"").unwrap();
    let e = load_image(&empty).unwrap_err();
    assert!(matches!(e, Error::Decode { .. }), "{e:?}");
    assert_err_names_path(&e, &empty);

    let half = d.path().join("half.png");
    std::fs::write(&half, &bytes[..bytes.len() / 2]).unwrap();
    let e = load_image(&half).unwrap_err();
    assert!(matches!(e, Error::Decode { .. }), "{e:?}");
    assert_err_names_path(&e, &half);

    let bad = d.path().join("corrupt.png");
    let mut c = bytes.clone();
    let mid = c.len() / 2;
    for b in &mut c[mid..mid + 32] {
        *b ^= 0x5A;
    }
    std::fs::write(&bad, &c).unwrap();
    let e = load_image(&bad).unwrap_err();
    assert!(matches!(e, Error::Decode { .. }), "{e:?}");
    assert_err_names_path(&e, &bad);
    assert!(load_mask(&bad, None).is_err() && load_plane(&bad).is_err());

    // Other formats, truncated or damaged: errors or (lenient JPEG) pixels, never a panic.
    for (name, img) in [
        ("t.jpg", smooth_image(64, 64)),
        ("t.tif", smooth_image(64, 64)),
        ("t.exr", hdr_image(true)),
    ] {
        let p = d.path().join(name);
        save_image(&p, &img, &ExportOptions::default()).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        std::fs::write(&p, &bytes[..bytes.len() / 2]).unwrap();
        if name != "t.jpg" {
            let e = load_image(&p).unwrap_err();
            assert!(matches!(e, Error::Decode { .. }), "{name}: {e:?}");
            assert_err_names_path(&e, &p);
        } else {
            let _ = load_image(&p);
        }
        let mut c = bytes.clone();
        let mid = c.len() / 2;
        for b in &mut c[mid..mid + 64] {
            *b = !*b;
        }
        std::fs::write(&p, &c).unwrap();
        let _ = load_image(&p);
        std::fs::write(&p, &bytes[..40.min(bytes.len())]).unwrap();
        assert!(load_image(&p).is_err(), "{name}: 40 bytes must not decode");
    }
}

#[test]
fn content_decides_the_format_not_the_name() {
    let d = dir();
    let good = noisy_png(d.path());
    let renamed = d.path().join("really_png.jpg");
    std::fs::copy(&good, &renamed).unwrap();
    let (img, info) = load_image(&renamed).unwrap();
    assert_eq!(info.format, FileFormat::Png);
    assert_eq!((img.width, img.height), (64, 64));

    let unknown = d.path().join("unknown.png");
    std::fs::write(&unknown, b"GIF89a this is not a format we read").unwrap();
    let e = load_image(&unknown).unwrap_err();
    assert!(matches!(e, Error::UnsupportedFormat { .. }), "{e:?}");
    assert_err_names_path(&e, &unknown);
}

#[test]
fn directories_and_missing_paths_are_io_errors() {
    let d = dir();
    let e = load_image(d.path()).unwrap_err();
    assert!(matches!(e, Error::Io { .. }), "{e:?}");
    assert_err_names_path(&e, d.path());
    let missing = d.path().join("nope.png");
    match load_image(&missing).unwrap_err() {
        e @ Error::Io { .. } => {
            assert_err_names_path(&e, &missing);
            if let Error::Io { source, .. } = e {
                assert_eq!(source.kind(), std::io::ErrorKind::NotFound);
            }
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(load_mask(&missing, None), Err(Error::Io { .. })));
    assert!(matches!(load_plane(&missing), Err(Error::Io { .. })));
}

#[test]
fn enormous_png_header_is_refused_before_allocation() {
    let d = dir();
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&100_000u32.to_be_bytes());
    ihdr.extend_from_slice(&100_000u32.to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
    let mut bytes = vec![0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A];
    bytes.extend_from_slice(&png_chunk(b"IHDR", &ihdr));
    bytes.extend_from_slice(&png_chunk(
        b"IDAT",
        &[0x78, 0x9C, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01],
    ));
    bytes.extend_from_slice(&png_chunk(b"IEND", &[]));
    let p = d.path().join("bomb.png");
    std::fs::write(&p, &bytes).unwrap();
    match load_image(&p) {
        Err(Error::TooLarge {
            width: 100_000,
            height: 100_000,
            limit,
            ..
        }) => assert_eq!(limit, MAX_PIXELS),
        other => panic!("{other:?}"),
    }
    assert!(matches!(load_mask(&p, None), Err(Error::TooLarge { .. })));
}

#[test]
fn enormous_exr_header_is_refused_before_allocation() {
    let d = dir();
    let p = d.path().join("bomb.exr");
    save_image(&p, &hdr_image(false), &ExportOptions::default()).unwrap();
    let mut bytes = std::fs::read(&p).unwrap();
    // dataWindow: name, "box2i", size 16, then xMin yMin xMax yMax (i32 LE).
    let key = b"dataWindow\0box2i\0";
    let at = bytes.windows(key.len()).position(|w| w == key).unwrap() + key.len() + 4;
    bytes[at + 8..at + 12].copy_from_slice(&199_999i32.to_le_bytes());
    bytes[at + 12..at + 16].copy_from_slice(&99_999i32.to_le_bytes());
    std::fs::write(&p, &bytes).unwrap();
    match load_image(&p) {
        Err(Error::TooLarge {
            width: 200_000,
            height: 100_000,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
}
