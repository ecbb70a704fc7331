//! What `caustics render` hands over to other software: the caustic alone as an additive
//! layer (`--caustic-out`), checked by adding it back to the original in linear light, and
//! every layer in one OpenEXR file (`--exr-layers`), read back by name.

mod cli_support;

use caustics::io::{self, FileFormat};
use caustics::Image;
use cli_support::*;
use std::path::Path;
use std::process::Command;

/// `caustics render` of the scene in the paper's mode with a strong α (so some of the
/// composite goes past 1), plus `extra`.
fn render(ip: &Path, mp: &Path, extra: &[&str]) -> Outcome {
    let mut args = vec![
        "render",
        s(ip),
        "--mask",
        s(mp),
        "--quad",
        QUAD,
        "--mode",
        "paper",
        "--d1",
        "6",
        "--alpha1",
        "6",
    ];
    args.extend_from_slice(extra);
    run(&args)
}

fn load(p: &Path) -> Image {
    io::load_image(p).unwrap().0
}

#[test]
fn exr_layer_adds_back_to_the_float_export_bit_for_bit_and_keeps_values_above_one() {
    let dir = tempfile::tempdir().unwrap();
    let (ip, mp) = write_scene(dir.path());
    let out = dir.path().join("out.exr");
    let layer = dir.path().join("caustic.exr");
    let o = render(&ip, &mp, &["-o", s(&out), "--caustic-out", s(&layer)]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let (orig, export, add) = (load(&ip), load(&out), load(&layer));
    let (_, info) = io::load_image(&layer).unwrap();
    assert_eq!(info.format, FileFormat::Exr);
    assert_eq!((info.bits_per_sample, info.has_alpha), (32, false));
    let mut lit = 0;
    let mut max = 0f32;
    for ((o, a), e) in orig.pixels.iter().zip(&add.pixels).zip(&export.pixels) {
        for c in 0..3 {
            assert_eq!(
                (o[c] + a[c]).to_bits(),
                e[c].to_bits(),
                "{o:?} + {a:?} ≠ {e:?}"
            );
            max = max.max(a[c]);
        }
        lit += (a[1] > 0.0) as usize;
    }
    assert!(lit > 100, "only {lit} pixels lit");
    assert!(max > 1.0, "no value above 1 kept (max {max})");
    assert!(!o.stdout.is_empty());
}

/// The largest slope of the sRGB decoding curve (at code 1): a half-step of a 16-bit code
/// moves the linear value by at most `SLOPE / 131070`.
const SLOPE: f32 = 2.4 / 1.055;

#[test]
fn png_and_tiff_layers_add_back_to_the_16_bit_export_within_quantisation() {
    let dir = tempfile::tempdir().unwrap();
    let (ip, mp) = write_scene(dir.path());
    for ext in ["png", "tif"] {
        let out = dir.path().join(format!("out.{ext}"));
        let layer = dir.path().join(format!("caustic.{ext}"));
        let o = render(
            &ip,
            &mp,
            &["-o", s(&out), "--bits", "16", "--caustic-out", s(&layer)],
        );
        assert_eq!(o.code, 0, "{}", o.stderr);
        let (_, info) = io::load_image(&layer).unwrap();
        assert_eq!((info.bits_per_sample, info.has_alpha), (16, false), "{ext}");
        let (orig, export, add) = (load(&ip), load(&out), load(&layer));
        // One quantisation of the layer, one of the export, each at most half a code.
        let bound = 2.0 * SLOPE * 1.0000001 / 131070.0 + 1e-7;
        let mut worst = 0f32;
        let mut clipped = 0;
        let mut lit = 0;
        for ((o, a), e) in orig.pixels.iter().zip(&add.pixels).zip(&export.pixels) {
            for c in 0..3 {
                let err = (o[c] + a[c] - e[c]).abs();
                worst = worst.max(err);
                assert!(err <= bound, "{ext}: {o:?} + {a:?} vs {e:?}: {err}");
            }
            clipped += (e[1] == 1.0 && a[1] > 0.0) as usize;
            lit += (a[1] > 0.0) as usize;
        }
        assert!(lit > 100, "{ext}: only {lit} pixels lit");
        assert!(clipped > 0, "{ext}: the test never reaches the clip");
        eprintln!(
            "{ext}: worst |original + layer − export| = {:.3} codes",
            worst * 65535.0
        );
    }
}

#[test]
fn a_jpeg_layer_or_a_layer_without_output_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let (ip, mp) = write_scene(dir.path());
    let out = dir.path().join("out.png");
    let layer = dir.path().join("caustic.jpg");
    let o = render(&ip, &mp, &["-o", s(&out), "--caustic-out", s(&layer)]);
    assert_eq!(o.code, 1, "{}", o.stderr);
    assert!(
        o.stderr.contains("caustic.jpg") && o.stderr.contains("JPEG"),
        "{}",
        o.stderr
    );
    assert!(!out.exists() && !layer.exists());
    let layer = dir.path().join("caustic.png");
    let o = render(&ip, &mp, &["--caustic-out", s(&layer)]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(!layer.exists());
}

/// The channel names of an OpenEXR file's first part, as any reader lists them.
fn channel_names(p: &Path) -> Vec<String> {
    let meta = exr::meta::MetaData::read_from_file(p, false).unwrap();
    assert_eq!(meta.headers.len(), 1, "one part");
    meta.headers[0]
        .channels
        .list
        .iter()
        .map(|c| c.name.to_string())
        .collect()
}

#[test]
fn exr_layers_hold_every_layer_by_name_and_depth_and_symmetry_read_them() {
    let dir = tempfile::tempdir().unwrap();
    let (ip, mp) = write_scene(dir.path());
    let plain = dir.path().join("plain.exr");
    let caustic = dir.path().join("caustic.exr");
    let layered = dir.path().join("layers.exr");
    let o = render(
        &ip,
        &mp,
        &["-o", s(&plain), "--caustic-out", s(&caustic), "--d2", "12"],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let o = render(&ip, &mp, &["-o", s(&layered), "--exr-layers", "--d2", "12"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let mut names = channel_names(&layered);
    names.sort();
    assert_eq!(
        names,
        [
            "B",
            "G",
            "R",
            "caustic.B",
            "caustic.G",
            "caustic.R",
            "depth.Y",
            "map1.Y",
            "map2.Y",
            "mask.Y"
        ]
    );
    // The main channels are the composite, as a plain export; `caustic` the layer.
    assert!(same_bits(&load(&layered), &load(&plain)));
    let by_name = |l: &str| io::load_image_layer(&layered, Some(l)).unwrap().0;
    assert!(same_bits(&by_name("caustic"), &load(&caustic)));
    let plane = |l: &str| io::load_plane_layer(&layered, Some(l)).unwrap();
    let mask = io::load_mask(&mp, None).unwrap();
    assert_eq!(plane("mask").data, mask.data);
    // Depth: what `caustics depth` writes at the image's size, inside the mask only.
    let depth_out = dir.path().join("depth.exr");
    let o = run(&["depth", s(&ip), "--mask", s(&mp), "-o", s(&depth_out)]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let depth = plane("depth");
    assert_eq!((depth.width, depth.height), (160, 120));
    assert_eq!(depth.data, io::load_plane(&depth_out).unwrap().data);
    assert!(depth.max() > 0.5);
    // The maps are S'ᵢ: in the paper's mode the caustic's luminance is α₁S'₁ + α₂S'₂.
    let (m1, m2, c) = (plane("map1"), plane("map2"), by_name("caustic"));
    assert!(m1.max() > 0.0 && m2.max() > 0.0);
    let alpha2 = caustics::edit::EditParams::default().maps[1].alpha as f32;
    for i in 0..c.pixels.len() {
        let p = c.pixels[i];
        let l = caustics::raster::luminance([p[0], p[1], p[2]]);
        let want = 6.0 * m1.data[i] + alpha2 * m2.data[i];
        assert!(
            (l - want).abs() <= 1e-4 * want.max(1.0),
            "{i}: {l} vs {want}"
        );
    }
    // `symmetry --layer depth` reads the depth layer as `symmetry` reads the depth file.
    let s1 = dir.path().join("s1.exr");
    let s2 = dir.path().join("s2.exr");
    for (input, out, layer) in [(&layered, &s1, Some("depth")), (&depth_out, &s2, None)] {
        let mut args = vec!["symmetry", s(input), "-o", s(out), "--theta", "30"];
        if let Some(l) = layer {
            args.extend(["--layer", l]);
        }
        let o = run(&args);
        assert_eq!(o.code, 0, "{}", o.stderr);
    }
    assert_eq!(
        io::load_plane(&s1).unwrap().data,
        io::load_plane(&s2).unwrap().data
    );
    // `depth --layer` reads an RGB layer as the image.
    let d2 = dir.path().join("depth2.exr");
    let o = run(&[
        "depth",
        s(&layered),
        "--layer",
        "caustic",
        "--mask",
        s(&mp),
        "-o",
        s(&d2),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    // A missing layer, or a layer of a PNG, is an error naming what there is.
    let o = run(&["symmetry", s(&layered), "--layer", "nope", "-o", s(&s1)]);
    assert_eq!(o.code, 1);
    assert!(
        o.stderr.contains("nope") && o.stderr.contains("depth"),
        "{}",
        o.stderr
    );
    let o = run(&["symmetry", s(&ip), "--layer", "depth", "-o", s(&s1)]);
    assert_eq!(o.code, 1);
    assert!(o.stderr.contains("only OpenEXR"), "{}", o.stderr);
    // --exr-layers wants an EXR output, said before any work.
    let png = dir.path().join("out.png");
    let o = render(&ip, &mp, &["-o", s(&png), "--exr-layers"]);
    assert_eq!(o.code, 1);
    assert!(
        o.stderr.contains("exr-layers") && !png.exists(),
        "{}",
        o.stderr
    );
}

/// GIMP 2.10 in batch mode puts the 16-bit PNG layer of the demo over the original in
/// *Addition* mode (linear blend and composite space, a 32-bit float linear image) and
/// exports 16-bit sRGB; the result must match the 16-bit export within quantisation (with
/// a perceptual blend space instead it is off by up to 20585 codes: the test can fail).
/// Needs `gimp` (Debian: `apt-get install gimp`), so not run by default:
/// `cargo test --release -p caustics-editor --test cli_layers gimp -- --ignored --nocapture`.
#[test]
#[ignore = "needs GIMP (gimp-console)"]
fn gimp_addition_of_the_layer_over_the_original_matches_the_export() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let demo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/demo");
    let (full, layer, gimp) = (
        d.join("full.png"),
        d.join("caustic.png"),
        d.join("gimp.png"),
    );
    let o = run(&[
        "render",
        "--project",
        s(&demo.join("demo.caustics")),
        "-o",
        s(&full),
        "--bits",
        "16",
        "--caustic-out",
        s(&layer),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let original = std::fs::canonicalize(demo.join("scene-transparent.png")).unwrap();
    let script = format!(
        r#"(let* ((img (car (gimp-file-load RUN-NONINTERACTIVE "{orig}" "orig"))))
  (gimp-image-convert-precision img PRECISION-FLOAT-LINEAR)
  (let ((layer (car (gimp-file-load-layer RUN-NONINTERACTIVE img "{layer}"))))
    (gimp-image-insert-layer img layer 0 -1)
    (gimp-layer-set-mode layer LAYER-MODE-ADDITION)
    (gimp-layer-set-blend-space layer LAYER-COLOR-SPACE-RGB-LINEAR)
    (gimp-layer-set-composite-space layer LAYER-COLOR-SPACE-RGB-LINEAR)
    (gimp-image-flatten img)
    (gimp-image-convert-precision img PRECISION-U16-GAMMA)
    (file-png-save2 RUN-NONINTERACTIVE img (car (gimp-image-get-active-drawable img))
                    "{out}" "gimp.png" 0 9 0 0 0 0 0 0 0)))
(gimp-quit 0)
"#,
        orig = original.display(),
        layer = layer.display(),
        out = gimp.display()
    );
    let mut child = Command::new("gimp-console")
        .args(["-i", "-d", "-f", "-b", "-"])
        .env("HOME", d)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("gimp-console (apt-get install gimp)");
    use std::io::Write;
    child
        .stdin
        .take()
        .unwrap()
        .write_all(script.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        gimp.exists(),
        "GIMP wrote nothing: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let (a, info) = io::load_image(&gimp).unwrap();
    assert_eq!(info.bits_per_sample, 16);
    let b = load(&full);
    let lit = load(&layer).pixels.iter().filter(|p| p[1] > 0.0).count();
    // Compared as 16-bit sRGB codes, the files' own unit.
    let code = |v: f32| io::linear_to_srgb(v) * 65535.0;
    let (mut worst, mut sum, mut over1) = (0f32, 0f64, 0usize);
    for (p, q) in a.pixels.iter().zip(&b.pixels) {
        for c in 0..3 {
            let e = (code(p[c]) - code(q[c])).abs();
            worst = worst.max(e);
            sum += e as f64;
            over1 += (e > 1.5) as usize;
        }
    }
    let n = (a.pixels.len() * 3) as f64;
    let version = Command::new("gimp-console")
        .arg("--version")
        .output()
        .unwrap();
    eprintln!(
        "{}: original + caustic layer (Addition, linear) vs the 16-bit export over {} px \
         ({lit} lit): max {worst:.2} codes of 65535, mean {:.4}, {over1} samples off by 2+",
        String::from_utf8_lossy(&version.stdout).trim(),
        a.pixels.len(),
        sum / n
    );
    assert!(lit > 1000, "only {lit} pixels lit");
    assert!(worst <= 4.0, "max {worst} codes");
}
