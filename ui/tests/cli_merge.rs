//! `caustics render IMAGE --layer A.caustics --layer B.caustics`: several single-object
//! projects composited over one photo into one edit, as a script builds a multi-layer edit.

mod cli_support;

use caustics::io::{self, ExportOptions};
use caustics::project::Project;
use cli_support::{ball_scene, s};
use std::path::Path;

/// `caustics ARGS`: its status, what it printed and what it said on stderr.
fn run(args: &[&str]) -> (i32, String, String) {
    let o = cli_support::run(args);
    (o.code, o.stdout, o.stderr)
}

/// A 240×140 floor with two balls, each with its own mask, written into `dir`.
fn write_two_objects(dir: &Path) {
    let (w, h) = (240, 140);
    let (a, ma) = ball_scene(w, h, 60.0, 50.0, 24.0);
    let (b, mb) = ball_scene(w, h, 170.0, 55.0, 20.0);
    // The photo: the first ball's scene with the second ball pasted in.
    let photo = caustics::Image::from_fn(w, h, |x, y| {
        if mb.get(x, y) > 0.0 {
            b.get(x, y)
        } else {
            a.get(x, y)
        }
    });
    io::save_image(&dir.join("photo.png"), &photo, &ExportOptions::default()).unwrap();
    io::save_mask_png(&dir.join("glass.png"), &ma).unwrap();
    io::save_mask_png(&dir.join("bottle.png"), &mb).unwrap();
}

#[test]
fn merged_layers_add_the_light_of_the_parts_and_save_as_one_project() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    write_two_objects(dir);
    let photo = dir.join("photo.png");
    let (a, b) = (dir.join("glass.caustics"), dir.join("bottle.caustics"));
    // Each object on its own, rendered and saved as a one-layer project. The quads overlap,
    // so the merged edit must add light where both fall.
    for (mask, quad, extra, proj, out) in [
        (
            "glass.png",
            "70,70 160,74 170,130 60,126",
            "--d1=4",
            &a,
            "glass.exr",
        ),
        (
            "bottle.png",
            "120,72 230,78 235,135 110,132",
            "--d1=12",
            &b,
            "bottle.exr",
        ),
    ] {
        let (code, _, err) = run(&[
            "render",
            s(&photo),
            "--mask",
            s(&dir.join(mask)),
            "--quad",
            quad,
            "--mode",
            "paper",
            extra,
            "--theta",
            "30",
            "-o",
            s(&dir.join(out)),
            "--save-project",
            s(proj),
        ]);
        assert_eq!(code, 0, "{err}");
    }
    let ab = dir.join("ab.caustics");
    let out = dir.join("ab.exr");
    let (code, stdout, err) = run(&[
        "render",
        s(&photo),
        "--layer",
        s(&a),
        "--layer",
        s(&b),
        "-o",
        s(&out),
        "--save-project",
        s(&ab),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("layer: glass") && stdout.contains("layer: bottle"),
        "{stdout}"
    );
    // The added light of the merged edit is the sum of the parts'.
    let load = |name: &str| io::load_image(&dir.join(name)).unwrap().0;
    let (merged, ga, gb) = (load("ab.exr"), load("glass.exr"), load("bottle.exr"));
    let (src, _) = io::load_image(&photo).unwrap();
    let (mut worst, mut both) = (0.0f32, 0);
    for i in 0..src.pixels.len() {
        for c in 0..3 {
            let l = src.pixels[i][c];
            let (da, db) = (ga.pixels[i][c] - l, gb.pixels[i][c] - l);
            worst = worst.max((merged.pixels[i][c] - l - (da + db)).abs());
            both += (da > 1e-3 && db > 1e-3) as usize;
        }
    }
    assert!(both > 100, "the two caustics must overlap ({both} samples)");
    assert!(
        worst <= 1e-5,
        "merged light differs from the sum by {worst}"
    );
    // The merged project: both layers, named after their files, with their own masks and
    // looks; rendered again it gives the same pixels.
    let p = Project::load(&ab).unwrap();
    let names: Vec<&str> = p.layers.iter().map(|l| l.name.as_str()).collect();
    assert_eq!(names, ["glass", "bottle"]);
    assert_eq!(p.layers[0].mask, dir.join("glass.png"));
    assert_eq!(p.layers[1].params.maps[0].d, 12);
    let again = dir.join("again.exr");
    let (code, _, err) = run(&["render", "--project", s(&ab), "-o", s(&again)]);
    assert_eq!(code, 0, "{err}");
    let bits = |img: &caustics::Image| -> Vec<u32> {
        img.pixels.iter().flatten().map(|v| v.to_bits()).collect()
    };
    assert!(bits(&load("again.exr")) == bits(&merged));
    // A hidden layer adds nothing: the merged project with the bottle hidden is the glass.
    let mut hidden = p.clone();
    hidden.layers[1].visible = false;
    let hp = dir.join("hidden.caustics");
    hidden.save(&hp).unwrap();
    let (code, _, err) = run(&["render", "--project", s(&hp), "-o", s(&again)]);
    assert_eq!(code, 0, "{err}");
    assert!(bits(&load("again.exr")) == bits(&ga));
    // The caustic alone of the merged edit, and the named EXR layers of each.
    let light = dir.join("light.exr");
    let layers = dir.join("layers.exr");
    let (code, _, err) = run(&[
        "render",
        "--project",
        s(&ab),
        "-o",
        s(&layers),
        "--exr-layers",
        "--caustic-out",
        s(&light),
    ]);
    assert_eq!(code, 0, "{err}");
    let caustic = load("light.exr");
    for i in 0..src.pixels.len() {
        for c in 0..3 {
            assert_eq!(
                (src.pixels[i][c] + caustic.pixels[i][c]).to_bits(),
                merged.pixels[i][c].to_bits()
            );
        }
    }
    for name in ["layer1_mask", "layer2_mask", "layer2_map1"] {
        io::load_plane_layer(&layers, Some(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    let second = io::load_plane_layer(&layers, Some("layer2_mask")).unwrap();
    assert!(second.get(170, 55) > 0.99 && second.get(60, 50) == 0.0);
}

#[test]
fn layers_with_different_depth_sources_or_without_a_quad_are_refused_by_name() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    write_two_objects(dir);
    let photo = dir.join("photo.png");
    let mk = |name: &str, mask: &str, depth: Option<&Path>, quad: bool| {
        let mut p = Project::single(
            photo.clone(),
            depth.map(Path::to_path_buf),
            dir.join(mask),
            Default::default(),
        );
        if quad {
            p.layers[0].params.projection.quad =
                Some([[70.0, 70.0], [160.0, 74.0], [170.0, 130.0], [60.0, 126.0]]);
        }
        let path = dir.join(name);
        p.save(&path).unwrap();
        path
    };
    let a = mk("a.caustics", "glass.png", None, true);
    let b = mk("b.caustics", "bottle.png", Some(&photo), true);
    let c = mk("c.caustics", "bottle.png", None, false);
    let out = dir.join("x.png");
    let (code, _, err) = run(&[
        "render",
        s(&photo),
        "--layer",
        s(&a),
        "--layer",
        s(&b),
        "-o",
        s(&out),
    ]);
    assert_ne!(code, 0);
    assert!(
        err.contains("b.caustics") && err.contains("depth source"),
        "{err}"
    );
    let (code, _, err) = run(&[
        "render",
        s(&photo),
        "--layer",
        s(&a),
        "--layer",
        s(&c),
        "-o",
        s(&out),
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("layer 2 (c)") && err.contains("quad"), "{err}");
    assert!(!out.exists());
    // --layer needs the photo, and takes no mask of its own.
    let (code, _, _) = run(&["render", "--layer", s(&a), "-o", s(&out)]);
    assert_ne!(code, 0);
    let (code, _, _) = run(&[
        "render",
        s(&photo),
        "--layer",
        s(&a),
        "--mask",
        s(&dir.join("glass.png")),
        "-o",
        s(&out),
    ]);
    assert_ne!(code, 0);
}
