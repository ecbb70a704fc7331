//! Failing commands on small generated images in a temporary folder: a missing or corrupt
//! image, a text file given as the image, a mask of the wrong size or empty, degenerate
//! quads, d out of range (on `render` and `symmetry`) and an output format not written are
//! refused with a message naming the culprit and a non-zero status, the same status from the
//! binary and in-process (`caustics_editor::cli::main_with_args`). Nothing is left behind (no
//! image, no project, no temporary file), and an earlier output survives a failed run
//! untouched.

mod cli_support;

use caustics::io;
use caustics::Plane;
use cli_support::*;
use std::path::Path;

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
