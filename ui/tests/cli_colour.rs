//! `caustics render` of a colour-managed photo: a Display P3 photo renders the same light as
//! the sRGB photo of the same scene, and comes out in P3 with its profile (`--colour
//! source`, the default) or in sRGB without one (`--colour srgb`).

#[path = "../../tests/common/scenes.rs"]
mod scenes;

use caustics::io::{self, ColourSource, ExportOptions, Metadata};
use caustics::Image;
use scenes::*;
use std::path::Path;
use std::process::Command;

const QUAD: &str = "70,60 150,64 156,112 66,108";

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Display P3's ICC profile. Its header holds the time it was encoded, so a test encodes it
/// once and compares the bytes written back with those it wrote.
fn p3_profile() -> Vec<u8> {
    moxcms::ColorProfile::new_display_p3().encode().unwrap()
}

/// Renders `photo` in the paper's mode with a strong caustic, plus `extra`.
fn render(photo: &Path, mask: &Path, extra: &[&str]) {
    let mut args = vec![
        "render",
        s(photo),
        "--mask",
        s(mask),
        "--quad",
        QUAD,
        "--mode",
        "paper",
        "--d1",
        "6",
        "--alpha1",
        "3",
        // θ* fixed: its search may land a step apart on inputs a 16-bit code apart.
        "--theta",
        "30",
    ];
    args.extend_from_slice(extra);
    let out = Command::new(env!("CARGO_BIN_EXE_caustics"))
        .args(&args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn max_abs_diff(a: &Image, b: &Image) -> f32 {
    a.pixels
        .iter()
        .zip(&b.pixels)
        .flat_map(|(p, q)| (0..3).map(move |k| (p[k] - q[k]).abs()))
        .fold(0.0, f32::max)
}

#[test]
fn a_p3_photo_renders_the_same_light_and_keeps_its_profile() {
    let dir = tempfile::tempdir().unwrap();
    let (mut scene, mask) = ball_scene(160, 120, 55.0, 45.0, 24.0);
    // Within [0, 1]: an 8/16-bit file clips above 1 in its own space, so a highlight past 1
    // would clip differently in sRGB and in P3 (sRGB's [0, 1]³ lies inside P3's).
    for px in &mut scene.pixels {
        for c in &mut px[..3] {
            *c = c.min(1.0);
        }
    }
    let mp = dir.path().join("mask.png");
    io::save_mask_png(&mp, &mask).unwrap();
    let sixteen = ExportOptions {
        bits: Some(16),
        ..ExportOptions::default()
    };
    // The same linear scene stored twice: untagged sRGB, and Display P3 with its profile.
    let srgb = dir.path().join("srgb.png");
    io::save_image(&srgb, &scene, &sixteen).unwrap();
    let p3 = dir.path().join("p3.png");
    let profile = p3_profile();
    let meta = Metadata {
        icc: Some(profile.clone()),
        ..Metadata::default()
    };
    io::save_image_with_metadata(&p3, &scene, &sixteen, &meta).unwrap();
    let (p3_in, info, _) = io::load_image_with_metadata(&p3).unwrap();
    assert_eq!(info.colour, ColourSource::Profile);
    let (srgb_in, _) = io::load_image(&srgb).unwrap();
    let d = max_abs_diff(&p3_in, &srgb_in);
    assert!(d < 2e-4, "{d}");

    let (out_srgb, out_p3, out_p3_as_srgb) = (
        dir.path().join("out-srgb.png"),
        dir.path().join("out-p3.png"),
        dir.path().join("out-p3-as-srgb.png"),
    );
    render(&srgb, &mp, &["-o", s(&out_srgb), "--bits", "16"]);
    render(&p3, &mp, &["-o", s(&out_p3), "--bits", "16"]);
    render(
        &p3,
        &mp,
        &["-o", s(&out_p3_as_srgb), "--bits", "16", "--colour", "srgb"],
    );

    let (a, _, a_meta) = io::load_image_with_metadata(&out_srgb).unwrap();
    let (b, b_info, b_meta) = io::load_image_with_metadata(&out_p3).unwrap();
    let (c, c_info, c_meta) = io::load_image_with_metadata(&out_p3_as_srgb).unwrap();
    assert_eq!(a_meta.icc, None);
    assert_eq!(b_info.colour, ColourSource::Profile);
    assert_eq!(b_meta.icc, Some(profile), "the P3 profile written back");
    assert_eq!(c_info.colour, ColourSource::Untagged);
    assert_eq!(c_meta.icc, None, "--colour srgb writes no profile");
    // The caustic added the same light: the renders agree in linear light to a few
    // 16-bit codes. Where the light passes 1 each file clips in its own space (P3's cube
    // holds more than sRGB's), so the P3 export is compared where the sRGB one is below 1.
    let mut below = 0;
    for (p, q) in a.pixels.iter().zip(&b.pixels) {
        if p[..3].iter().all(|&v| v < 0.99) {
            below += 1;
            let d = (0..3).map(|k| (p[k] - q[k]).abs()).fold(0.0, f32::max);
            assert!(d < 1e-3, "{d}: {p:?} against {q:?}");
        }
    }
    assert!(below > a.pixels.len() / 2, "{below} pixels compared");
    // Both sRGB exports clip alike: equal everywhere.
    assert!(max_abs_diff(&a, &c) < 1e-3, "{}", max_abs_diff(&a, &c));
    // And the light was added at all (the test can fail).
    assert!(max_abs_diff(&a, &srgb_in) > 0.05);
}
