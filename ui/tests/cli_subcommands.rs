//! The analysis subcommands on small generated images in a temporary folder: `caustics
//! symmetry` (θ*, the map's file and size, an absurd padding refused), `caustics depth` (the
//! depth map's file, a uniform disc with one highlight under a 1 GiB address space) and
//! `caustics suggest-quad` (the quad and the shadow's direction, and no shadow). Run as the
//! binary where a test reads what it prints (status, stdout, stderr), and in-process through
//! `caustics_editor::cli::main_with_args` to check that both agree.

mod cli_support;

use caustics::control::Control;
use caustics::edit::EditParams;
use caustics::io::{self, ExportOptions};
use caustics::pipeline;
use caustics::symmetry::{FilterParams, Spectrum};
use caustics::Plane;
use cli_support::*;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

#[test]
fn symmetry_prints_theta_and_writes_an_exr_of_the_input_size() {
    let dir = tempfile::tempdir().unwrap();
    // A non-7-smooth size (37×29) so the padding's rounding is exercised.
    let (w, h) = (37, 29);
    let e = ellipsoid(w, h, 18.0, 15.0, 13.0, 6.0, 40.0);
    let depth = Plane {
        width: w,
        height: h,
        data: e.iter().map(|&v| v as f32).collect(),
    };
    let input = dir.path().join("depth.exr");
    io::save_plane_exr(&input, &depth).unwrap();
    let out = dir.path().join("s.exr");
    let o = run(&["symmetry", s(&input), "-o", s(&out), "-d", "4"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let theta = theta_line(&o.stdout);
    assert!(
        (0.0..180.0).contains(&theta) && theta.fract() == 0.0,
        "θ* = {theta}"
    );
    let map = io::load_plane(&out).unwrap();
    assert_eq!((map.width, map.height), (w, h));
    assert!(map.data.iter().all(|v| (0.0..=1.0).contains(v)));
    // The file holds exactly the library's map for that θ*, padded as the pipeline's export
    // pads a map of d = 4 (`export_padding`).
    let p = FilterParams::default();
    let pad = pipeline::export_padding(&EditParams::default().frame, &p, 4, (w, h));
    let spectra = pad.spectra(&depth, &p).unwrap();
    let spectra: Vec<&Spectrum> = spectra.iter().map(|s| &**s).collect();
    let lib =
        caustics::symmetry::phase_symmetry_scales(&spectra, &p, 4, theta, &Control::default())
            .unwrap();
    assert!(map
        .data
        .iter()
        .zip(&lib.map.data)
        .all(|(a, b)| a.to_bits() == b.to_bits()));
    assert!(map.max() > 0.2);

    // A given θ is printed as given, and the in-process run agrees on the status.
    let o = run(&[
        "symmetry",
        s(&input),
        "-o",
        s(&out),
        "-d",
        "2",
        "--theta",
        "30",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert_eq!(theta_line(&o.stdout), 30.0);
    assert_eq!(
        run_here(&[
            "symmetry",
            s(&input),
            "-o",
            s(&out),
            "-d",
            "2",
            "--theta",
            "30"
        ]),
        0
    );
    assert_eq!(
        listing(dir.path()),
        BTreeSet::from(["depth.exr".into(), "s.exr".into()])
    );
}

#[test]
fn depth_writes_a_depth_map_of_the_image_size() {
    let dir = tempfile::tempdir().unwrap();
    let (ip, mp) = write_scene(dir.path());
    let exr = dir.path().join("depth.exr");
    let png = dir.path().join("depth.png");
    assert_eq!(
        run_here(&["depth", s(&ip), "--mask", s(&mp), "-o", s(&exr)]),
        0
    );
    assert_eq!(
        run_here(&["depth", s(&ip), "--mask", s(&mp), "-o", s(&png)]),
        0
    );
    let d = io::load_plane(&exr).unwrap();
    let d16 = io::load_plane(&png).unwrap();
    let mask = io::load_mask(&mp, None).unwrap();
    assert_eq!((d.width, d.height), (160, 120));
    let mut inside = 0;
    for i in 0..d.data.len() {
        assert!((0.0..=1.0).contains(&d.data[i]));
        if mask.data[i] == 0.0 {
            assert_eq!(d.data[i], 0.0, "depth outside the mask at {i}");
        } else {
            inside += 1;
            assert!(d.data[i] > 0.0, "no depth inside the mask at {i}");
        }
        // 16-bit PNG: round(v·65535), so within half a step (plus f32 rounding).
        assert!((d.data[i] - d16.data[i]).abs() <= 0.5 / 65535.0 + 1e-7);
    }
    assert!(inside > 1500);
    // The ball's highlight is nearer (brighter) than its rim.
    assert!(d.get(47, 38) > d.get(55, 67));
}

#[test]
fn symmetry_refuses_an_absurd_padding_instead_of_aborting() {
    // A 24×20 depth padded by 1e8 pixels (given with `--pad`, or the default pad of 1 largest
    // wavelength after a huge `--min-wavelength`) would ask for a 2e8 × 2e8 frame (1.6e17
    // bytes, beyond any address space). `Spectrum::try_new` refuses a padded frame above
    // `symmetry::MAX_FFT_PIXELS`, in checked arithmetic, with an error naming the padding and
    // the wavelengths: status 1 and a message, never an allocation failure's abort.
    let dir = tempfile::tempdir().unwrap();
    let depth = dir.path().join("depth.exr");
    io::save_plane_exr(
        &depth,
        &Plane::from_fn(24, 20, |x, y| ((x * y) % 7) as f32 / 7.0),
    )
    .unwrap();
    let out = dir.path().join("s.exr");
    for (flag, value, name) in [
        ("--pad", "100000000", "pad"),
        ("--min-wavelength", "10000000", "wavelength"),
    ] {
        let o = run(&[
            "symmetry",
            s(&depth),
            "-o",
            s(&out),
            "--theta",
            "0",
            flag,
            value,
        ]);
        assert_eq!(
            o.code,
            1,
            "{flag} {value}: expected a clean error (status 1), got status {}: {}",
            o.code,
            o.stderr
                .lines()
                .filter(|l| !l.trim().is_empty())
                .take(3)
                .collect::<Vec<_>>()
                .join(" | ")
        );
        assert!(o.stderr.contains(name), "{flag} {value}: {:?}", o.stderr);
        assert!(!out.exists());
    }
}

/// A 320×240 ball whose shadow runs towards 30° (display convention), as an 8-bit PNG and
/// its mask; with `darkness` 1 there is no shadow.
fn write_shadow_scene(dir: &Path, darkness: f64) -> (PathBuf, PathBuf) {
    let sc = shadow_scene(
        320, 240, 160.0, 100.0, 30.0, 30.0, 100.0, 35.0, darkness, 0.2,
    );
    let ip = dir.join("shadowed.png");
    let mp = dir.join("shadowed.mask.png");
    io::save_image(&ip, &sc.image, &ExportOptions::default()).unwrap();
    io::save_mask_png(&mp, &sc.mask).unwrap();
    (ip, mp)
}

#[test]
fn suggest_quad_prints_a_quad_render_accepts_and_the_shadow_direction() {
    let d = tempfile::tempdir().unwrap();
    let (ip, mp) = write_shadow_scene(d.path(), 0.3);
    let o = run(&["suggest-quad", s(&ip), "--mask", s(&mp)]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let lines: Vec<&str> = o.stdout.lines().collect();
    assert_eq!(lines.len(), 2, "{:?}", o.stdout);
    let quad = lines[0].strip_prefix("quad: ").expect("a quad line");
    // Exactly the --quad format: four "x,y" corners.
    assert_eq!(quad.split(' ').count(), 4, "{quad}");
    let shadow: Vec<&str> = lines[1]
        .strip_prefix("shadow: ")
        .expect("a shadow line")
        .split(' ')
        .collect();
    assert_eq!(shadow[1], "confidence", "{shadow:?}");
    assert!(shadow.len() == 3 || (shadow.len() == 5 && shadow[3] == "elevation"));
    let dir: f64 = shadow[0].parse().unwrap();
    assert!((dir - 30.0).abs() < 10.0, "direction {dir}");
    let conf: f64 = shadow[2].parse().unwrap();
    assert!((0.0..=1.0).contains(&conf));
    // The printed quad renders as --quad, and --auto-quad gives the same picture.
    let a = d.path().join("a.png");
    let b = d.path().join("b.png");
    let o = run(&[
        "render",
        s(&ip),
        "--mask",
        s(&mp),
        "--quad",
        quad,
        "-o",
        s(&a),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let o = run(&[
        "render",
        s(&ip),
        "--mask",
        s(&mp),
        "--auto-quad",
        "-o",
        s(&b),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stdout.contains(&format!("quad: {quad}")), "{}", o.stdout);
    let (ia, _) = io::load_image(&a).unwrap();
    let (ib, _) = io::load_image(&b).unwrap();
    assert!(same_bits(&ia, &ib));
}

#[test]
fn suggest_quad_without_a_shadow_says_why_and_fails() {
    let d = tempfile::tempdir().unwrap();
    let (ip, mp) = write_shadow_scene(d.path(), 1.0);
    let o = run(&["suggest-quad", s(&ip), "--mask", s(&mp)]);
    assert_eq!(o.code, 1);
    assert!(o.stdout.is_empty(), "{}", o.stdout);
    assert!(o.stderr.contains("no shadow found"), "{}", o.stderr);
    // render --auto-quad fails the same way and writes nothing.
    let out = d.path().join("out.png");
    assert_fails_cleanly(
        d.path(),
        &[
            "render",
            s(&ip),
            "--mask",
            s(&mp),
            "--auto-quad",
            "-o",
            s(&out),
        ],
        &["no shadow found"],
    );
    // Both --quad and --auto-quad is a usage error.
    let o = run(&[
        "render",
        s(&ip),
        "--mask",
        s(&mp),
        "--quad",
        QUAD,
        "--auto-quad",
        "-o",
        s(&out),
    ]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(!out.exists());
}

/// Runs the binary, `caustics ARGS`, with its address space limited to `limit_mib` (the
/// shell's `ulimit -v`): an allocation past it fails, which aborts unless it was fallible.
fn run_limited(limit_mib: u64, args: &[&str]) -> Outcome {
    let out = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v {}; exec \"$0\" \"$@\"",
            limit_mib * 1024
        ))
        .arg(env!("CARGO_BIN_EXE_caustics"))
        .args(args)
        .output()
        .unwrap();
    out.into()
}

#[test]
fn depth_of_a_uniform_disc_with_one_highlight_runs_in_bounded_memory() {
    // Issue 10: a 1200² float EXR of a uniform disc (0.5, noise 1e-5) with one pixel at 5000
    // and one at 0 made `caustics depth --compression 0` allocate 12.5 TB and abort (signal
    // 6), and the default compression take 9.5 GB. Now both finish within a 1 GiB address
    // space (the binary's own mappings and thread arenas included).
    let dir = tempfile::tempdir().unwrap();
    let (img, mask) = highlight_disc(1200);
    let ip = dir.path().join("disc.exr");
    let mp = dir.path().join("disc.mask.png");
    io::save_image(&ip, &img, &ExportOptions::default()).unwrap();
    io::save_mask_png(&mp, &mask).unwrap();
    let out = dir.path().join("depth.exr");
    for extra in [&["--compression", "0"][..], &[]] {
        let mut args = vec!["depth", s(&ip), "--mask", s(&mp), "-o", s(&out)];
        args.extend_from_slice(extra);
        let o = run_limited(1024, &args);
        assert_eq!(o.code, 0, "{extra:?}: status {}: {}", o.code, o.stderr);
        let d = io::load_plane(&out).unwrap();
        assert_eq!((d.width, d.height), (1200, 1200));
        assert!(d
            .data
            .iter()
            .all(|v| v.is_finite() && (0.0..=1.0).contains(v)));
        assert!(d.get(800, 800) > 0.0 && d.get(5, 5) == 0.0);
        std::fs::remove_file(&out).unwrap();
    }
}
