//! Colour management and metadata (`caustics::io`): photos tagged Display P3 or Adobe RGB
//! (PNG `iCCP`, JPEG `APP2`, TIFF tag 34675) come out in linear sRGB within ΔE 1 of
//! references computed here from the colour spaces' published matrices (not through
//! `moxcms`); an export keeps the profile (or converts to sRGB); EXIF (orientation reset to
//! 1) and XMP survive; oversized or unusable profiles are handled as documented.
//!
//! ΔE is CIE76 (Euclidean distance in CIE L\*a\*b\*, D65 white), L\* from 0 to 100.

use std::io::Write;
use std::path::Path;

use caustics::io::{
    load_image, load_image_with_metadata, save_image, save_image_with_metadata, ColourSource,
    ExportColour, ExportOptions, Metadata, MAX_ICC_BYTES,
};
use caustics::{Error, Image};
use image::{ImageDecoder, ImageEncoder};
use moxcms::ColorProfile;

// --- references, independent of the code under test ------------------------------------------

/// XYZ (D65) of linear Display P3 (SMPTE EG 432-1).
const P3_TO_XYZ: [[f64; 3]; 3] = [
    [0.486_570_9, 0.265_667_7, 0.198_217_3],
    [0.228_974_6, 0.691_738_5, 0.079_286_9],
    [0.0, 0.045_113_4, 1.043_944_4],
];
/// XYZ (D65) of linear Adobe RGB (1998) (Adobe RGB (1998) Color Image Encoding, 2005).
const ADOBE_TO_XYZ: [[f64; 3]; 3] = [
    [0.576_730_9, 0.185_554_0, 0.188_185_2],
    [0.297_376_9, 0.627_349_1, 0.075_274_1],
    [0.027_034_3, 0.070_687_2, 0.991_108_5],
];
/// Linear sRGB of XYZ (D65) (IEC 61966-2-1).
const XYZ_TO_SRGB: [[f64; 3]; 3] = [
    [3.240_454_2, -1.537_138_5, -0.498_531_4],
    [-0.969_266_0, 1.876_010_8, 0.041_556_0],
    [0.055_643_4, -0.204_025_9, 1.057_225_2],
];
/// XYZ (D65) of linear sRGB.
const SRGB_TO_XYZ: [[f64; 3]; 3] = [
    [0.412_456_4, 0.357_576_1, 0.180_437_5],
    [0.212_672_9, 0.715_152_2, 0.072_175_0],
    [0.019_333_9, 0.119_192_0, 0.950_304_1],
];

fn mul(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
}

fn srgb_curve(v: f64) -> f64 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

#[derive(Clone, Copy, Debug)]
enum Space {
    P3,
    Adobe,
}

impl Space {
    fn profile(self) -> Vec<u8> {
        match self {
            Space::P3 => ColorProfile::new_display_p3(),
            Space::Adobe => ColorProfile::new_adobe_rgb(),
        }
        .encode()
        .unwrap()
    }

    /// The linear sRGB of an encoded value (each channel in [0, 1]) of this space.
    fn reference(self, e: [f64; 3]) -> [f64; 3] {
        let (lin, m) = match self {
            Space::P3 => (e.map(srgb_curve), &P3_TO_XYZ),
            // Adobe RGB's gamma, 563/256.
            Space::Adobe => (e.map(|v| v.powf(2.199_218_75)), &ADOBE_TO_XYZ),
        };
        mul(&XYZ_TO_SRGB, mul(m, lin))
    }
}

/// CIE L*a*b* (D65) of linear sRGB.
fn lab(rgb: [f64; 3]) -> [f64; 3] {
    let xyz = mul(&SRGB_TO_XYZ, rgb);
    let white = mul(&SRGB_TO_XYZ, [1.0, 1.0, 1.0]);
    let f = |t: f64| {
        if t > (6.0f64 / 29.0).powi(3) {
            t.cbrt()
        } else {
            t / (3.0 * (6.0f64 / 29.0).powi(2)) + 4.0 / 29.0
        }
    };
    let [fx, fy, fz] = [0, 1, 2].map(|i| f(xyz[i] / white[i]));
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}

fn delta_e76(a: [f64; 3], b: [f64; 3]) -> f64 {
    let (la, lb) = (lab(a), lab(b));
    ((la[0] - lb[0]).powi(2) + (la[1] - lb[1]).powi(2) + (la[2] - lb[2]).powi(2)).sqrt()
}

// --- test images ---------------------------------------------------------------------------

/// Encoded 8-bit patches: white, grays, the primaries (outside sRGB's gamut for both
/// spaces), skin, sky, a dark olive.
const PATCHES: [[u8; 3]; 10] = [
    [255, 255, 255],
    [128, 128, 128],
    [30, 30, 30],
    [255, 0, 0],
    [0, 255, 0],
    [0, 0, 255],
    [224, 172, 140],
    [90, 150, 210],
    [96, 104, 40],
    [250, 200, 20],
];
/// Each patch a 16×16 square (one JPEG MCU), side by side.
const SIDE: u32 = 16;

fn patch_image() -> (u32, u32, Vec<u8>) {
    let (w, h) = (SIDE * PATCHES.len() as u32, SIDE);
    let mut px = Vec::new();
    for _ in 0..h {
        for x in 0..w {
            px.extend_from_slice(&PATCHES[(x / SIDE) as usize]);
        }
    }
    (w, h, px)
}

fn png_with_profile(path: &Path, icc: Vec<u8>, sixteen: bool) {
    let (w, h, px) = patch_image();
    let f = std::fs::File::create(path).unwrap();
    let mut enc = image::codecs::png::PngEncoder::new(f);
    enc.set_icc_profile(icc).unwrap();
    if sixteen {
        // 8-bit code c as the 16-bit code 257·c: the same encoded value.
        let px16: Vec<u8> = px
            .iter()
            .flat_map(|&c| (c as u16 * 257).to_ne_bytes())
            .collect();
        enc.write_image(&px16, w, h, image::ExtendedColorType::Rgb16)
            .unwrap();
    } else {
        enc.write_image(&px, w, h, image::ExtendedColorType::Rgb8)
            .unwrap();
    }
}

fn jpeg_with(path: &Path, icc: Option<Vec<u8>>, exif: Option<Vec<u8>>) {
    let (w, h, px) = patch_image();
    let f = std::fs::File::create(path).unwrap();
    let mut enc = image::codecs::jpeg::JpegEncoder::new_with_quality(f, 100);
    if let Some(icc) = icc {
        enc.set_icc_profile(icc).unwrap();
    }
    if let Some(exif) = exif {
        enc.set_exif_metadata(exif).unwrap();
    }
    enc.write_image(&px, w, h, image::ExtendedColorType::Rgb8)
        .unwrap();
}

fn tiff16_with_profile(path: &Path, icc: &[u8]) {
    use tiff::encoder::{colortype::RGB16, TiffEncoder};
    let (w, h, px) = patch_image();
    let px16: Vec<u16> = px.iter().map(|&c| c as u16 * 257).collect();
    let f = std::fs::File::create(path).unwrap();
    let mut enc = TiffEncoder::new(f).unwrap();
    let mut img = enc.new_image::<RGB16>(w, h).unwrap();
    img.encoder()
        .write_tag(tiff::tags::Tag::IccProfile, icc)
        .unwrap();
    img.write_data(&px16).unwrap();
}

/// The centre pixel of each patch, in linear sRGB.
fn patch_values(img: &Image) -> Vec<[f64; 3]> {
    (0..PATCHES.len())
        .map(|i| {
            let x = i * SIDE as usize + SIDE as usize / 2;
            let p = img.pixels[(SIDE as usize / 2) * img.width + x];
            [p[0] as f64, p[1] as f64, p[2] as f64]
        })
        .collect()
}

/// The largest ΔE76 of the loaded patches against the space's references.
fn worst_delta_e(space: Space, img: &Image) -> f64 {
    patch_values(img)
        .iter()
        .zip(PATCHES)
        .map(|(&got, code)| {
            let want = space.reference(code.map(|c| c as f64 / 255.0));
            delta_e76(got, want)
        })
        .fold(0.0, f64::max)
}

// --- loading -------------------------------------------------------------------------------

#[test]
fn tagged_photos_come_out_in_linear_srgb_within_delta_e_1() {
    let dir = tempfile::tempdir().unwrap();
    for space in [Space::P3, Space::Adobe] {
        let icc = space.profile();
        let files = [
            ("png8.png", 0),
            ("png16.png", 1),
            ("jpeg.jpg", 2),
            ("tiff16.tif", 3),
        ];
        for (name, kind) in files {
            let p = dir.path().join(format!("{space:?}-{name}"));
            match kind {
                0 => png_with_profile(&p, icc.clone(), false),
                1 => png_with_profile(&p, icc.clone(), true),
                2 => jpeg_with(&p, Some(icc.clone()), None),
                _ => tiff16_with_profile(&p, &icc),
            }
            let (img, info, meta) = load_image_with_metadata(&p).unwrap();
            assert_eq!(info.colour, ColourSource::Profile, "{space:?} {name}");
            assert_eq!(meta.icc.as_deref(), Some(&icc[..]), "{space:?} {name}");
            let worst = worst_delta_e(space, &img);
            println!("{space:?} {name}: worst ΔE76 {worst:.4}");
            // JPEG's own loss (a code or so at quality 100) is inside the same bound.
            assert!(worst < 1.0, "{space:?} {name}: ΔE76 {worst}");
        }
    }
}

#[test]
fn decoding_as_srgb_would_be_far_off() {
    // The test can fail: the same codes read as sRGB miss the references by far.
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("p3.png");
    png_with_profile(&p, Space::P3.profile(), false);
    let (tagged, _) = load_image(&p).unwrap();
    let mut untagged = tagged.clone();
    for (px, code) in untagged
        .pixels
        .iter_mut()
        .zip(patch_image().2.chunks_exact(3))
    {
        for k in 0..3 {
            px[k] = srgb_curve(code[k] as f64 / 255.0) as f32;
        }
    }
    assert!(worst_delta_e(Space::P3, &untagged) > 5.0);
    assert!(worst_delta_e(Space::P3, &tagged) < 1.0);
}

#[test]
fn out_of_gamut_colours_keep_negative_components() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("p3.png");
    png_with_profile(&p, Space::P3.profile(), false);
    let (img, _) = load_image(&p).unwrap();
    let red = patch_values(&img)[3];
    assert!(red[0] > 1.2 && red[1] < -0.03 && red[2] < -0.01, "{red:?}");
}

#[test]
fn an_srgb_profile_decodes_exactly_as_an_untagged_file() {
    let dir = tempfile::tempdir().unwrap();
    let (tagged, plain) = (dir.path().join("t.png"), dir.path().join("u.png"));
    png_with_profile(&tagged, ColorProfile::new_srgb().encode().unwrap(), false);
    let (w, h, px) = patch_image();
    image::save_buffer(&plain, &px, w, h, image::ExtendedColorType::Rgb8).unwrap();
    let (a, info) = load_image(&tagged).unwrap();
    let (b, binfo) = load_image(&plain).unwrap();
    assert_eq!(info.colour, ColourSource::SrgbProfile);
    assert_eq!(binfo.colour, ColourSource::Untagged);
    assert_eq!(a.pixels, b.pixels);
}

#[test]
fn a_broken_profile_is_ignored_and_said_so() {
    let dir = tempfile::tempdir().unwrap();
    let (bad, plain) = (dir.path().join("bad.png"), dir.path().join("u.png"));
    png_with_profile(&bad, b"this is not an ICC profile at all".to_vec(), false);
    let (w, h, px) = patch_image();
    image::save_buffer(&plain, &px, w, h, image::ExtendedColorType::Rgb8).unwrap();
    let (a, info, meta) = load_image_with_metadata(&bad).unwrap();
    assert_eq!(info.colour, ColourSource::ProfileIgnored);
    // Not applied, so not written again either.
    assert_eq!(meta.icc, None);
    assert_eq!(a.pixels, load_image(&plain).unwrap().0.pixels);
}

#[test]
fn a_profile_past_the_bound_is_refused_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("huge.png");
    // Zeros compress to a few kilobytes in the iCCP chunk.
    png_with_profile(&p, vec![0u8; MAX_ICC_BYTES + 1], false);
    match load_image(&p) {
        Err(Error::Decode { reason, .. }) => {
            assert!(reason.contains("ICC profile"), "{reason}");
            assert!(reason.contains(&MAX_ICC_BYTES.to_string()), "{reason}");
        }
        other => panic!("expected a decode error, got {other:?}"),
    }
}

// --- export --------------------------------------------------------------------------------

/// A TIFF's tag as bytes, read with the `tiff` crate (the `image` crate's TIFF decoder
/// returns no profile).
fn tiff_tag(path: &Path, tag: tiff::tags::Tag) -> Option<Vec<u8>> {
    let mut d = tiff::decoder::Decoder::new(std::fs::File::open(path).unwrap()).unwrap();
    d.get_tag_u8_vec(tag).ok()
}

fn is_tiff(path: &Path) -> bool {
    path.extension().is_some_and(|e| e == "tif")
}

fn embedded_icc(path: &Path) -> Option<Vec<u8>> {
    if is_tiff(path) {
        return tiff_tag(path, tiff::tags::Tag::IccProfile);
    }
    let mut d = image::ImageReader::open(path)
        .unwrap()
        .with_guessed_format()
        .unwrap()
        .into_decoder()
        .unwrap();
    d.icc_profile().unwrap()
}

fn rgb8_codes(path: &Path) -> Vec<u8> {
    image::open(path).unwrap().to_rgb8().into_raw()
}

#[test]
fn round_trip_keeps_the_profile_and_the_colours() {
    let dir = tempfile::tempdir().unwrap();
    for space in [Space::P3, Space::Adobe] {
        let src = dir.path().join(format!("{space:?}.png"));
        let icc = space.profile();
        png_with_profile(&src, icc.clone(), false);
        let (img, _, meta) = load_image_with_metadata(&src).unwrap();
        for ext in ["png", "jpg", "tif"] {
            let out = dir.path().join(format!("{space:?}-out.{ext}"));
            let opts = ExportOptions {
                bits: (ext != "jpg").then_some(8),
                jpeg_quality: 100,
                ..ExportOptions::default()
            };
            save_image_with_metadata(&out, &img, &opts, &meta).unwrap();
            assert_eq!(embedded_icc(&out).as_deref(), Some(&icc[..]), "{ext}");
            let (back, info, meta2) = load_image_with_metadata(&out).unwrap();
            assert_eq!(info.colour, ColourSource::Profile);
            assert_eq!(meta2.icc.as_deref(), Some(&icc[..]));
            let worst = worst_delta_e(space, &back);
            assert!(worst < 1.0, "{space:?} {ext}: ΔE76 {worst}");
            if ext != "jpg" {
                // Untouched pixels keep their codes, out-of-gamut primaries included.
                assert_eq!(rgb8_codes(&out), patch_image().2, "{space:?} {ext}");
            }
        }
    }
}

#[test]
fn srgb_export_converts_and_writes_no_profile() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("p3.png");
    png_with_profile(&src, Space::P3.profile(), false);
    let (img, _, meta) = load_image_with_metadata(&src).unwrap();
    let out = dir.path().join("srgb.png");
    let opts = ExportOptions {
        bits: Some(16),
        colour: ExportColour::Srgb,
        ..ExportOptions::default()
    };
    save_image_with_metadata(&out, &img, &opts, &meta).unwrap();
    assert_eq!(embedded_icc(&out), None);
    let (back, info) = load_image(&out).unwrap();
    assert_eq!(info.colour, ColourSource::Untagged);
    // In-gamut patches (all but the three primaries and the yellow) survive within ΔE 1.
    for (i, (&got, code)) in patch_values(&back).iter().zip(PATCHES).enumerate() {
        if (3..=5).contains(&i) || i == 9 {
            continue;
        }
        let want = Space::P3.reference(code.map(|c| c as f64 / 255.0));
        assert!(delta_e76(got, want) < 1.0, "patch {i}");
    }
    // `save_image` without metadata writes sRGB too.
    let plain = dir.path().join("plain.png");
    save_image(&plain, &img, &ExportOptions::default()).unwrap();
    assert_eq!(embedded_icc(&plain), None);
}

// --- metadata ------------------------------------------------------------------------------

/// A little-endian EXIF block (TIFF structure): Make, Model, Orientation, DateTime.
fn exif_block(orientation: u16) -> Vec<u8> {
    let make = b"Canon\0";
    let model = b"Canon EOS 5D\0";
    let date = b"2024:05:01 12:34:56\0";
    let n = 4u16;
    let data_at = 8 + 2 + 12 * n as u32 + 4;
    let mut e = b"II*\0".to_vec();
    e.extend_from_slice(&8u32.to_le_bytes());
    e.extend_from_slice(&n.to_le_bytes());
    let mut data = Vec::new();
    let mut ascii = |e: &mut Vec<u8>, tag: u16, s: &[u8]| {
        e.extend_from_slice(&tag.to_le_bytes());
        e.extend_from_slice(&2u16.to_le_bytes());
        e.extend_from_slice(&(s.len() as u32).to_le_bytes());
        e.extend_from_slice(&(data_at + data.len() as u32).to_le_bytes());
        data.extend_from_slice(s);
    };
    ascii(&mut e, 0x010F, make);
    ascii(&mut e, 0x0110, model);
    e.extend_from_slice(&0x0112u16.to_le_bytes());
    e.extend_from_slice(&3u16.to_le_bytes());
    e.extend_from_slice(&1u32.to_le_bytes());
    e.extend_from_slice(&orientation.to_le_bytes());
    e.extend_from_slice(&[0, 0]);
    ascii(&mut e, 0x0132, date);
    e.extend_from_slice(&0u32.to_le_bytes());
    e.extend_from_slice(&data);
    e
}

const XMP: &str = "<?xpacket begin=\"\u{feff}\" id=\"W5M0MpCehiHzreSzNTczkc9d\"?>\
<x:xmpmeta xmlns:x=\"adobe:ns:meta/\"><rdf:RDF xmlns:rdf=\"http://www.w3.org/1999/02/22-rdf-syntax-ns#\">\
<rdf:Description xmlns:dc=\"http://purl.org/dc/elements/1.1/\" dc:creator=\"A. Photographer\"/>\
</rdf:RDF></x:xmpmeta><?xpacket end=\"w\"?>";

/// A JPEG with an XMP `APP1` segment placed right after SOI, written here byte by byte.
fn with_xmp_segment(jpeg: &[u8]) -> Vec<u8> {
    let header = b"http://ns.adobe.com/xap/1.0/\0";
    let len = (2 + header.len() + XMP.len()) as u16;
    let mut out = jpeg[..2].to_vec();
    out.extend_from_slice(&[0xFF, 0xE1]);
    out.extend_from_slice(&len.to_be_bytes());
    out.extend_from_slice(header);
    out.extend_from_slice(XMP.as_bytes());
    out.extend_from_slice(&jpeg[2..]);
    out
}

struct Read {
    icc: Option<Vec<u8>>,
    exif: Option<Vec<u8>>,
    xmp: Option<Vec<u8>>,
}

fn read_back(path: &Path) -> Read {
    if is_tiff(path) {
        return Read {
            icc: embedded_icc(path),
            exif: None,
            xmp: tiff_tag(path, tiff::tags::Tag::Unknown(700)),
        };
    }
    let mut d = image::ImageReader::open(path)
        .unwrap()
        .with_guessed_format()
        .unwrap()
        .into_decoder()
        .unwrap();
    Read {
        icc: d.icc_profile().unwrap(),
        exif: d.exif_metadata().unwrap(),
        xmp: d.xmp_metadata().unwrap(),
    }
}

fn contains(hay: &[u8], needle: &[u8]) -> bool {
    hay.windows(needle.len()).any(|w| w == needle)
}

#[test]
fn exif_xmp_and_profile_survive_an_export() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("camera.jpg");
    let icc = Space::Adobe.profile();
    jpeg_with(&src, Some(icc.clone()), Some(exif_block(6)));
    let bytes = std::fs::read(&src).unwrap();
    std::fs::File::create(&src)
        .unwrap()
        .write_all(&with_xmp_segment(&bytes))
        .unwrap();

    let (img, _, meta) = load_image_with_metadata(&src).unwrap();
    // Orientation 6 (90° clockwise) turned the 160×16 strip upright.
    assert_eq!((img.width, img.height), (16, 160));
    let exif = meta.exif.as_deref().expect("EXIF kept");
    assert_eq!(
        image::metadata::Orientation::from_exif_chunk(exif),
        Some(image::metadata::Orientation::NoTransforms)
    );
    assert!(meta
        .xmp
        .as_deref()
        .is_some_and(|x| contains(x, b"A. Photographer")));

    for ext in ["jpg", "png", "tif"] {
        let out = dir.path().join(format!("out.{ext}"));
        save_image_with_metadata(&out, &img, &ExportOptions::default(), &meta).unwrap();
        let r = read_back(&out);
        assert_eq!(r.icc.as_deref(), Some(&icc[..]), "{ext}: ICC");
        let xmp = r.xmp.unwrap_or_else(|| panic!("{ext}: no XMP"));
        assert!(contains(&xmp, b"A. Photographer"), "{ext}: XMP");
        if ext == "tif" {
            // The TIFF writer keeps no EXIF directory (documented).
            continue;
        }
        let exif = r.exif.unwrap_or_else(|| panic!("{ext}: no EXIF"));
        assert!(contains(&exif, b"Canon EOS 5D"), "{ext}: camera");
        assert!(contains(&exif, b"2024:05:01 12:34:56"), "{ext}: date");
        assert_eq!(
            image::metadata::Orientation::from_exif_chunk(&exif),
            Some(image::metadata::Orientation::NoTransforms),
            "{ext}: orientation"
        );
        // A reader that honours the tag sees the pixels as exported.
        let back = load_image(&out).unwrap().0;
        assert_eq!((back.width, back.height), (16, 160), "{ext}");
    }
}

#[test]
fn no_metadata_in_gives_none_out() {
    let dir = tempfile::tempdir().unwrap();
    let (w, h, px) = patch_image();
    let src = dir.path().join("plain.png");
    image::save_buffer(&src, &px, w, h, image::ExtendedColorType::Rgb8).unwrap();
    let (img, _, meta) = load_image_with_metadata(&src).unwrap();
    assert_eq!(meta, Metadata::default());
    for ext in ["jpg", "png", "tif"] {
        let out = dir.path().join(format!("out.{ext}"));
        save_image_with_metadata(&out, &img, &ExportOptions::default(), &meta).unwrap();
        let r = read_back(&out);
        assert!(
            r.icc.is_none() && r.exif.is_none() && r.xmp.is_none(),
            "{ext}"
        );
    }
}
