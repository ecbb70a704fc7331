//! The command line on small generated images in a temporary folder: run as the `caustics`
//! binary where a test reads what it prints (status, stdout, stderr), and in-process through
//! `caustics_editor::cli::main_with_args` to check that both agree.

// Tests start from the defaults and change what they exercise.
#![allow(clippy::field_reassign_with_default)]

#[path = "../../tests/common/scenes.rs"]
mod scenes;

use caustics::control::Control;
use caustics::edit::EditParams;
use caustics::io::{self, ExportOptions};
use caustics::pipeline;
use caustics::project::Project;
use caustics::symmetry::{FilterParams, Spectrum};
use caustics::Plane;
use caustics_editor::cli::main_with_args;
use scenes::*;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

struct Outcome {
    code: i32,
    stdout: String,
    stderr: String,
}

/// Runs the binary, `caustics ARGS`.
fn run(args: &[&str]) -> Outcome {
    let out = Command::new(env!("CARGO_BIN_EXE_caustics"))
        .args(args)
        .output()
        .unwrap();
    Outcome {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// Runs `caustics ARGS` in this process; returns the exit status.
fn run_here(args: &[&str]) -> i32 {
    main_with_args(std::iter::once("caustics").chain(args.iter().copied()))
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn listing(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect()
}

const QUAD: &str = "70,60 150,64 156,112 66,108";

/// A 160×120 ball on a floor as an 8-bit sRGB PNG, and its mask.
fn write_scene(dir: &Path) -> (PathBuf, PathBuf) {
    let (img, mask) = ball_scene(160, 120, 55.0, 45.0, 24.0);
    let ip = dir.join("photo.png");
    let mp = dir.join("photo.mask.png");
    io::save_image(&ip, &img, &ExportOptions::default()).unwrap();
    io::save_mask_png(&mp, &mask).unwrap();
    (ip, mp)
}

fn theta_line(stdout: &str) -> f64 {
    let line = stdout
        .lines()
        .find_map(|l| l.strip_prefix("theta: "))
        .unwrap_or_else(|| panic!("no 'theta: ' line in {stdout:?}"));
    line.trim().parse().unwrap()
}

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
fn render_with_saved_project_reproduces_the_same_pixels() {
    let dir = tempfile::tempdir().unwrap();
    let (ip, mp) = write_scene(dir.path());
    let out1 = dir.path().join("out1.exr");
    let out2 = dir.path().join("out2.exr");
    let proj = dir.path().join("edit.caustics");
    let o = run(&[
        "render",
        s(&ip),
        "--mask",
        s(&mp),
        "--quad",
        QUAD,
        "--d1",
        "6",
        "--alpha1",
        "0.7",
        "--d2",
        "16",
        "-o",
        s(&out1),
        "--save-project",
        s(&proj),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let theta1 = theta_line(&o.stdout);
    let o = run(&["render", "--project", s(&proj), "-o", s(&out2)]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert_eq!(theta_line(&o.stdout), theta1);
    let (a, _) = io::load_image(&out1).unwrap();
    let (b, _) = io::load_image(&out2).unwrap();
    assert!(
        same_bits(&a, &b),
        "render --project differs from the original render"
    );
    let (src, _) = io::load_image(&ip).unwrap();
    assert!(!same_bits(&a, &src), "the render changed nothing");
    // The project holds what the flags said.
    let p = Project::load(&proj).unwrap();
    let params = &p.layers[0].params;
    assert_eq!(params.maps[0].d, 6);
    assert_eq!(params.maps[0].alpha, 0.7);
    assert!(params.maps[1].enabled && params.maps[1].d == 16);
    assert_eq!(p.image, ip, "the project stores the image's absolute path");
    // In-process, the same command succeeds too.
    let out3 = dir.path().join("out3.png");
    assert_eq!(
        run_here(&["render", "--project", s(&proj), "-o", s(&out3)]),
        0
    );
    assert!(out3.exists());
}

/// Runs a failing command and checks: non-zero status, the message names `needle`, no
/// output (image or project) and no temporary file left in the folder.
fn assert_fails_cleanly(dir: &Path, args: &[&str], needles: &[&str]) {
    let before = listing(dir);
    let o = run(args);
    assert_ne!(o.code, 0, "{args:?} succeeded: {}", o.stdout);
    for n in needles {
        assert!(
            o.stderr.contains(n),
            "{args:?}: message {:?} does not name {n:?}",
            o.stderr
        );
    }
    assert_eq!(listing(dir), before, "{args:?} left files behind");
    // The in-process call fails the same way.
    assert_eq!(
        run_here(args),
        o.code,
        "{args:?}: in-process status differs"
    );
    assert_eq!(
        listing(dir),
        before,
        "{args:?} (in-process) left files behind"
    );
}

#[test]
fn errors_name_the_culprit_and_leave_nothing_behind() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (ip, mp) = write_scene(d);
    let out = d.join("out.png");
    let proj = d.join("p.caustics");
    let o = |p: &Path| s(p).to_string();
    let (ips, mps, outs, projs) = (o(&ip), o(&mp), o(&out), o(&proj));
    let render = |image: &str, mask: &str, extra: &[&str]| -> Vec<String> {
        let mut v: Vec<String> = [
            "render",
            image,
            "--mask",
            mask,
            "--quad",
            QUAD,
            "-o",
            &outs,
            "--save-project",
            &projs,
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    let call = |v: &[String], needles: &[&str]| {
        let args: Vec<&str> = v.iter().map(String::as_str).collect();
        assert_fails_cleanly(d, &args, needles);
    };

    // Missing image.
    let missing = d.join("nothere.png");
    call(&render(s(&missing), &mps, &[]), &["nothere.png"]);
    // Corrupted image: a PNG signature followed by garbage.
    let bad = d.join("corrupt.png");
    let mut bytes = vec![0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A];
    bytes.extend((0..200u32).map(|i| (i * 37 % 251) as u8));
    std::fs::write(&bad, bytes).unwrap();
    call(&render(s(&bad), &mps, &[]), &["corrupt.png"]);
    // A text file given as the image.
    let txt = d.join("notes.png");
    std::fs::write(&txt, "not an image").unwrap();
    call(&render(s(&txt), &mps, &[]), &["notes.png"]);
    // Mask of the wrong size.
    let small_mask = d.join("small.mask.png");
    io::save_mask_png(&small_mask, &Plane::filled(80, 60, 1.0)).unwrap();
    call(
        &render(&ips, s(&small_mask), &[]),
        &["small.mask.png", "80×60", "160×120"],
    );
    // Empty mask (without --save-project: see `a_failed_render_writes_no_project`).
    let empty = d.join("empty.mask.png");
    io::save_mask_png(&empty, &Plane::new(160, 120)).unwrap();
    call(
        &[
            "render",
            &ips,
            "--mask",
            s(&empty),
            "--quad",
            QUAD,
            "-o",
            &outs,
        ]
        .map(String::from),
        &["mask is empty"],
    );
    // Degenerate quads: repeated corner, collinear corners, bow tie, concave.
    for (q, why) in [
        ("10,10 10,10 50,50 10,50", "same point"),
        ("0,0 50,0 100,0 0,50", "collinear"),
        ("0,0 100,0 0,100 100,100", "crosses itself"),
        ("0,0 100,0 30,30 0,100", "concave"),
    ] {
        let mut v = render(&ips, &mps, &[]);
        let i = v.iter().position(|a| a == QUAD).unwrap();
        v[i] = q.to_string();
        call(&v, &["quad", why]);
    }
    // d out of range, on either map.
    call(
        &render(&ips, &mps, &["--d1", "0"]),
        &["maps[0].d", "1..=20"],
    );
    call(
        &render(&ips, &mps, &["--d1", "21"]),
        &["maps[0].d", "1..=20"],
    );
    call(
        &render(&ips, &mps, &["--d2", "21"]),
        &["maps[1].d", "1..=20"],
    );
    // And on `symmetry`.
    let depth = d.join("depth.exr");
    io::save_plane_exr(
        &depth,
        &Plane::from_fn(24, 20, |x, y| ((x * y) % 7) as f32 / 7.0),
    )
    .unwrap();
    let sym_out = d.join("s.exr");
    for dd in ["0", "21"] {
        call(
            &["symmetry", s(&depth), "-o", s(&sym_out), "-d", dd].map(String::from),
            &["number of directions", dd],
        );
    }
    // An output format we do not write.
    let mut v = render(&ips, &mps, &[]);
    let i = v.iter().position(|a| *a == outs).unwrap();
    v[i] = o(&d.join("out.bmp"));
    call(&v, &[".bmp"]);
}

#[test]
fn a_failed_render_writes_no_project() {
    // `render … -o OUT --save-project P` whose render fails (here: an empty mask, found only
    // when the pipeline runs) must not leave P behind: the command failed, and a project
    // that cannot render is not what the user asked to save (with -o, the project is saved
    // only after the render succeeded).
    let dir = tempfile::tempdir().unwrap();
    let (ip, _) = write_scene(dir.path());
    let empty = dir.path().join("empty.mask.png");
    io::save_mask_png(&empty, &Plane::new(160, 120)).unwrap();
    let out = dir.path().join("out.png");
    let proj = dir.path().join("p.caustics");
    assert_fails_cleanly(
        dir.path(),
        &[
            "render",
            s(&ip),
            "--mask",
            s(&empty),
            "--quad",
            QUAD,
            "-o",
            s(&out),
            "--save-project",
            s(&proj),
        ],
        &["mask is empty"],
    );
}

#[test]
fn flags_given_with_a_project_are_not_silently_ignored() {
    // `render --project P --d1 21 -o OUT`: d = 21 is out of range and is refused, as it is
    // without --project. Every edit flag (--d1, --alpha1, --d2, --theta, --scales, --k,
    // --tint, …) applies on top of the project's parameters and is validated with them;
    // ignored, this would render the project's d and exit 0.
    let dir = tempfile::tempdir().unwrap();
    let (ip, mp) = write_scene(dir.path());
    let proj = dir.path().join("p.caustics");
    let o = run(&[
        "render",
        s(&ip),
        "--mask",
        s(&mp),
        "--quad",
        QUAD,
        "--theta",
        "10",
        "--save-project",
        s(&proj),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let out = dir.path().join("out.png");
    let o = run(&["render", "--project", s(&proj), "--d1", "21", "-o", s(&out)]);
    assert_ne!(o.code, 0, "--d1 21 with --project was accepted");
    assert!(!out.exists());
}

#[test]
fn non_finite_pixels_are_sanitised_with_a_warning_naming_how_many() {
    let dir = tempfile::tempdir().unwrap();
    let (mut img, mask) = ball_scene(160, 120, 55.0, 45.0, 24.0);
    img.pixels[10] = [f32::NAN, 0.1, 0.1, 1.0];
    img.pixels[11] = [f32::INFINITY, f32::NAN, 0.1, 1.0];
    img.pixels[5000] = [0.1, f32::NEG_INFINITY, 0.1, 1.0];
    let ip = dir.path().join("hdr.exr");
    let mp = dir.path().join("m.png");
    io::save_image(&ip, &img, &ExportOptions::default()).unwrap();
    io::save_mask_png(&mp, &mask).unwrap();
    let out = dir.path().join("out.exr");
    let o = run(&[
        "render",
        s(&ip),
        "--mask",
        s(&mp),
        "--quad",
        QUAD,
        "--theta",
        "5",
        "-o",
        s(&out),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stderr.contains("warning")
            && o.stderr.contains("hdr.exr")
            && o.stderr.contains("3 pixels"),
        "no warning naming the file and the count: {:?}",
        o.stderr
    );
    let (r, _) = io::load_image(&out).unwrap();
    assert!(r.pixels.iter().flatten().all(|v| v.is_finite()));
    let o = run(&[
        "depth",
        s(&ip),
        "--mask",
        s(&mp),
        "-o",
        s(&dir.path().join("d.exr")),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stderr.contains("3 pixels"), "{:?}", o.stderr);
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

#[test]
fn a_failed_render_keeps_the_previous_output() {
    // Atomic writes: an earlier output survives a later failing run untouched.
    let dir = tempfile::tempdir().unwrap();
    let (ip, mp) = write_scene(dir.path());
    let out = dir.path().join("out.png");
    std::fs::write(&out, b"previous").unwrap();
    let o = run(&[
        "render",
        s(&ip),
        "--mask",
        s(&mp),
        "--quad",
        QUAD,
        "--d1",
        "21",
        "-o",
        s(&out),
    ]);
    assert_ne!(o.code, 0);
    assert_eq!(std::fs::read(&out).unwrap(), b"previous");
}

#[test]
fn project_save_load_save_is_byte_identical() {
    let dir = tempfile::tempdir().unwrap();
    let (ip, mp) = write_scene(dir.path());
    let mut params = EditParams::default();
    params.theta = Some(12.5);
    params.maps[1].enabled = true;
    params.maps[1].d = 9;
    params.maps[1].alpha = 0.123456789;
    params.filter.k = 2.75;
    params.filter.noise_threshold = Some(1e-3);
    params.projection.quad = Some([[1.5, 2.25], [100.0, 3.0], [99.0, 80.125], [0.5, 79.0]]);
    params.composite.tint = [1.0, 0.9, 0.7];
    let p = Project::single(ip.clone(), Some(ip.clone()), mp.clone(), params);
    let f1 = dir.path().join("a.caustics");
    let f2 = dir.path().join("b.caustics");
    p.save(&f1).unwrap();
    let loaded = Project::load(&f1).unwrap();
    assert_eq!(
        loaded.layers[0].params, p.layers[0].params,
        "parameters changed in a round trip"
    );
    loaded.save(&f2).unwrap();
    assert_eq!(std::fs::read(&f1).unwrap(), std::fs::read(&f2).unwrap());
    // A third generation, and a project saved in a sub-folder, are stable too.
    let sub = dir.path().join("sub");
    std::fs::create_dir(&sub).unwrap();
    let f3 = sub.join("c.caustics");
    Project::load(&f2).unwrap().save(&f3).unwrap();
    let f4 = sub.join("d.caustics");
    Project::load(&f3).unwrap().save(&f4).unwrap();
    assert_eq!(std::fs::read(&f3).unwrap(), std::fs::read(&f4).unwrap());
    assert_eq!(Project::load(&f4).unwrap(), loaded);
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
    Outcome {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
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

#[test]
fn render_glass_makes_the_object_glass_and_the_project_keeps_it() {
    let dir = tempfile::tempdir().unwrap();
    let (ip, mp) = write_scene(dir.path());
    let plain = dir.path().join("plain.exr");
    let glass = dir.path().join("glass.exr");
    let again = dir.path().join("again.exr");
    let proj = dir.path().join("glass.caustics");
    let base = ["render", s(&ip), "--mask", s(&mp), "--quad", QUAD];
    let o = run(&[&base[..], &["-o", s(&plain)]].concat());
    assert_eq!(o.code, 0, "{}", o.stderr);
    let o = run(&[
        &base[..],
        &[
            "--glass",
            "--ior",
            "1.4",
            "--glass-tint",
            "0.9,0.95,1",
            "--frost",
            "0.2",
            "-o",
            s(&glass),
            "--save-project",
            s(&proj),
        ],
    ]
    .concat());
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stdout.contains("glass: ior 1.4"), "{}", o.stdout);
    let (a, _) = io::load_image(&plain).unwrap();
    let (b, _) = io::load_image(&glass).unwrap();
    let mask = io::load_mask(&mp, Some(a.size())).unwrap();
    // The object changed; the floor around it holds the same caustic (the index changes
    // the focused light too, so only pixels far from the quad are compared bit for bit).
    let (mut inside, mut n) = (0.0, 0);
    for (i, (pa, pb)) in a.pixels.iter().zip(&b.pixels).enumerate() {
        if mask.data[i] > 0.5 {
            inside += (pa[0] - pb[0]).abs() as f64;
            n += 1;
        } else if mask.data[i] == 0.0 && (i % a.width) < 30 {
            assert_eq!(pa.map(f32::to_bits), pb.map(f32::to_bits), "pixel {i}");
        }
    }
    assert!(
        inside / n as f64 > 0.05,
        "object unchanged: {}",
        inside / n as f64
    );
    let p = Project::load(&proj).unwrap();
    assert!(p.layers[0].params.glass.enabled && p.layers[0].params.glass.frost == 0.2);
    assert_eq!(p.layers[0].params.glass.tint, Some([0.9, 0.95, 1.0]));
    assert_eq!(p.layers[0].params.lens.ior, 1.4);
    let o = run(&["render", "--project", s(&proj), "-o", s(&again)]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let (c, _) = io::load_image(&again).unwrap();
    assert!(same_bits(&b, &c), "the glass project renders differently");
    // Bad glass flags are refused by name.
    assert_fails_cleanly(
        dir.path(),
        &[
            &base[..],
            &[
                "--glass",
                "--frost",
                "3",
                "-o",
                s(&dir.path().join("x.png")),
            ],
        ]
        .concat(),
        &["glass.frost"],
    );
}

#[test]
fn render_glass_with_a_mask_over_the_whole_image_fails_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let (ip, _) = write_scene(dir.path());
    let full = dir.path().join("full.png");
    io::save_mask_png(&full, &Plane::filled(160, 120, 1.0)).unwrap();
    assert_fails_cleanly(
        dir.path(),
        &[
            "render",
            s(&ip),
            "--mask",
            s(&full),
            "--quad",
            QUAD,
            "--mode",
            "paper",
            "--glass",
            "-o",
            s(&dir.path().join("out.png")),
        ],
        &["nothing to rebuild"],
    );
}
