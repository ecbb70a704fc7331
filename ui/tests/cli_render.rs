//! `caustics render` on small generated images in a temporary folder: a render saved as a
//! project and rendered again from it, edit flags applied on top of a project, a project's
//! save–load–save round trip, non-finite pixels sanitised with a warning, and the glass
//! (`--glass`, `--ior`, `--glass-tint`, `--frost`, `--glass-body`) kept in the project, the
//! mask grown by `--mask-grow`, the glass body's shape chosen by `--shape`. Run as the binary where a test reads what it prints
//! (status, stdout, stderr), and in-process through `caustics_editor::cli::main_with_args`
//! to check that both agree.

// Tests start from the defaults and change what they exercise.
#![allow(clippy::field_reassign_with_default)]

mod cli_support;

use caustics::edit::EditParams;
use caustics::io::{self, ExportOptions};
use caustics::project::Project;
use caustics::Plane;
use cli_support::*;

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
            "--glass-body",
            "lying",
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
    assert_eq!(
        p.layers[0].params.glass.body,
        caustics::glass::BodyPose::Lying
    );
    assert_project_renders(&proj, &again, &b, "the glass project renders differently");
    // The body standing shows something else through the object.
    let standing = dir.path().join("standing.exr");
    let o = run(&[
        "render",
        "--project",
        s(&proj),
        "--glass-body",
        "standing",
        "-o",
        s(&standing),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let (d, _) = io::load_image(&standing).unwrap();
    let moved = (0..d.pixels.len())
        .filter(|&i| mask.data[i] > 0.5 && (d.pixels[i][1] - b.pixels[i][1]).abs() > 0.01)
        .count();
    assert!(
        moved > n / 10,
        "standing and lying look alike: {moved} of {n}"
    );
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
    assert_fails_cleanly(
        dir.path(),
        &[
            &base[..],
            &[
                "--glass-body",
                "sideways",
                "-o",
                s(&dir.path().join("x.png")),
            ],
        ]
        .concat(),
        &["--glass-body", "sideways"],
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

#[test]
fn mask_grow_takes_in_the_objects_edge_and_is_refused_past_its_bound() {
    // --mask-grow 2 and -2 change the glass render, and the grown one is the render of the
    // mask grown by the engine and written to disk; 65 px is refused by name, leaving
    // nothing behind.
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (ip, mp) = write_scene(d);
    let out = |n: &str| d.join(n);
    let render = |extra: &[&str], o: &str| {
        let mut args = vec![
            "render",
            s(&ip),
            "--mask",
            s(&mp),
            "--quad",
            QUAD,
            "--glass",
        ];
        args.extend_from_slice(extra);
        let p = out(o);
        let code = run_here(&[&args[..], &["-o", s(&p)]].concat());
        assert_eq!(code, 0, "{extra:?}");
        io::load_image(&p).unwrap().0
    };
    let plain = render(&[], "plain.exr");
    let grown = render(&["--mask-grow", "2"], "grown.exr");
    let shrunk = render(&["--mask-grow", "-2"], "shrunk.exr");
    assert!(!same_bits(&plain, &grown) && !same_bits(&plain, &shrunk));
    // The grown mask's render equals a render from the engine-grown mask written to disk.
    let mask = io::load_mask(&mp, Some((160, 120))).unwrap();
    let (r, v) = caustics::raster::grow_mask(&mask, 2).unwrap().unwrap();
    let mut g = mask.clone();
    g.write_rect(r, &v);
    let gp = d.join("grown.mask.png");
    io::save_mask_png(&gp, &g).unwrap();
    let p = out("from_disk.exr");
    let code = run_here(&[
        "render",
        s(&ip),
        "--mask",
        s(&gp),
        "--quad",
        QUAD,
        "--glass",
        "-o",
        s(&p),
    ]);
    assert_eq!(code, 0);
    assert!(same_bits(&io::load_image(&p).unwrap().0, &grown));
    assert_fails_cleanly(
        d,
        &[
            "render",
            s(&ip),
            "--mask",
            s(&mp),
            "--quad",
            QUAD,
            "--mask-grow",
            "65",
            "-o",
            s(&out("refused.png")),
        ],
        &["mask-grow", "64"],
    );
}

#[test]
fn render_light_sets_the_light_by_hand_and_the_project_keeps_it() {
    let dir = tempfile::tempdir().unwrap();
    let (ip, mp) = write_scene(dir.path());
    let fitted = dir.path().join("fitted.exr");
    let hand = dir.path().join("hand.exr");
    let again = dir.path().join("again.exr");
    let proj = dir.path().join("light.caustics");
    let base = ["render", s(&ip), "--mask", s(&mp), "--quad", QUAD];
    let o = run(&[&base[..], &["-o", s(&fitted)]].concat());
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stdout.contains("(fit IoU"), "{}", o.stdout);
    let o = run(&[
        &base[..],
        &[
            "--light",
            "-20,35,3",
            "-o",
            s(&hand),
            "--save-project",
            s(&proj),
        ],
    ]
    .concat());
    assert_eq!(o.code, 0, "{}", o.stderr);
    // The light printed is the one set: the direction wrapped to 340°.
    assert!(
        o.stdout.contains(
            "light: shadow towards 340° elevation 35°, 3.0 object heights away (set by hand"
        ),
        "{}",
        o.stdout
    );
    let (a, _) = io::load_image(&fitted).unwrap();
    let (b, _) = io::load_image(&hand).unwrap();
    assert!(!same_bits(&a, &b), "the hand-set light changed nothing");
    let p = Project::load(&proj).unwrap();
    let l = p.layers[0].params.lens.light.expect("the light kept");
    assert_eq!(
        (l.direction, l.elevation, l.distance),
        (-20.0, 35.0, Some(3.0))
    );
    assert_project_renders(&proj, &again, &b, "the project renders another light");
    // Out of range or malformed: refused by name, nothing written.
    for (light, needle) in [
        ("10,90", "lens.light.elevation"),
        ("10,40,0.5", "lens.light.distance"),
        ("10", "direction,elevation"),
        ("10,40,near", "direction,elevation"),
    ] {
        assert_fails_cleanly(
            dir.path(),
            &[
                &base[..],
                &["--light", light, "-o", s(&dir.path().join("x.exr"))],
            ]
            .concat(),
            &[needle],
        );
    }
}

/// A committed reference scene's opaque photo, mask and quad (its first line, as
/// `--quad` takes it).
fn reference(tag: &str) -> (std::path::PathBuf, std::path::PathBuf, String) {
    let refs = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/references");
    let scene = |f: &str| refs.join(format!("{tag}_{f}"));
    let quad = std::fs::read_to_string(scene("quad.txt")).unwrap();
    let quad = quad.lines().next().unwrap().trim().to_string();
    (scene("opaque.exr"), scene("mask.png"), quad)
}

#[test]
fn render_shape_chooses_the_glass_body_and_the_project_keeps_it() {
    // The committed reference cube: its silhouette is a box's.
    let (ip, mp, quad) = reference("cube_az-120_el45_checker");
    let dir = tempfile::tempdir().unwrap();
    let out = |n: &str| dir.path().join(n);
    let base = ["render", s(&ip), "--mask", s(&mp), "--quad", &quad];
    let o = run(&[&base[..], &["-o", s(&out("auto.exr"))]].concat());
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stdout.contains("body: a block 13"), "{}", o.stdout);
    let proj = out("turned.caustics");
    let o = run(&[
        &base[..],
        &[
            "--shape",
            "turned",
            "-o",
            s(&out("turned.exr")),
            "--save-project",
            s(&proj),
        ],
    ]
    .concat());
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stdout.contains("body: a body of revolution"),
        "{}",
        o.stdout
    );
    let (a, _) = io::load_image(&out("auto.exr")).unwrap();
    let (b, _) = io::load_image(&out("turned.exr")).unwrap();
    assert!(!same_bits(&a, &b), "the body chosen changed nothing");
    let p = Project::load(&proj).unwrap();
    assert_eq!(
        p.layers[0].params.lens.shape,
        caustics::lens::BodyShape::Turned
    );
    assert_project_renders(
        &proj,
        &out("again.exr"),
        &b,
        "the project renders another body",
    );
    // The object is one glass: what is seen through it goes through the body chosen too.
    let glass = |shape: &str| {
        let name = format!("glass_{shape}.exr");
        let o = run(&[
            &base[..],
            &["--glass", "--shape", shape, "-o", s(&out(&name))],
        ]
        .concat());
        assert_eq!(o.code, 0, "{}", o.stderr);
        io::load_image(&out(&name)).unwrap().0
    };
    let (block, turned) = (glass("block"), glass("turned"));
    let mask = io::load_mask(&mp, Some(block.size())).unwrap();
    let inside = (0..mask.data.len()).filter(|&i| mask.data[i] >= 1.0);
    let differ = inside
        .filter(|&i| block.pixels[i] != turned.pixels[i])
        .count();
    assert!(
        differ * 2 > mask.data.iter().filter(|&&v| v >= 1.0).count(),
        "the glass seen through the object ignored the body: {differ} pixels differ"
    );
    assert_fails_cleanly(
        dir.path(),
        &[&base[..], &["--shape", "cylinder", "-o", s(&out("x.exr"))]].concat(),
        &["--shape", "turned"],
    );
}

#[test]
fn render_takes_a_discs_silhouette_for_a_sphere_and_a_block_when_asked() {
    // The committed held-out sphere: its mask is a disc of radius 82 px.
    let (ip, mp, quad) = reference("sphere_az-50_el45_plain");
    let dir = tempfile::tempdir().unwrap();
    let base = ["render", s(&ip), "--mask", s(&mp), "--quad", &quad];
    for (shape, body) in [
        ("auto", "body: a sphere of radius 82 px"),
        ("turned", "body: a sphere of radius 82 px"),
        ("block", "body: a block"),
    ] {
        let out = dir.path().join(format!("{shape}.exr"));
        let o = run(&[&base[..], &["--shape", shape, "-o", s(&out)]].concat());
        assert_eq!(o.code, 0, "{}", o.stderr);
        assert!(o.stdout.contains(body), "--shape {shape}: {}", o.stdout);
    }
}
