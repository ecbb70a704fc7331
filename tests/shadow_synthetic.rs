//! `shadow::find_shadow` on synthetic scenes whose shadow is known: a ball on a textured
//! floor with an elliptic shadow from its base (`common::shadow_scene`).
//!
//! Tolerances: direction within 10° of the ellipse's axis, IoU of the found region with the
//! visible shadow ≥ 0.7, the quad covering ≥ 90 % of the visible shadow with its edge 4–3
//! (BL, BR) nearer the base than edge 1–2; a uniform floor is refused; the edge cases (mask
//! on the border, shadow leaving the image, dark texture next to the base) return either a
//! refusal or a quad the projection accepts.

mod common;

use caustics::projection::validate_quad;
use caustics::shadow::{find_shadow, NoShadow, ShadowEstimate, ShadowParams};
use common::{inside_convex, shadow_scene, ShadowScene};

fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

fn iou(scene: &ShadowScene, est: &ShadowEstimate, w: usize, h: usize) -> f64 {
    let (mut inter, mut union) = (0usize, 0usize);
    for y in 0..h {
        for x in 0..w {
            let a = scene.shadow[y * w + x];
            let b = est.mask.contains(x, y);
            inter += (a && b) as usize;
            union += (a || b) as usize;
        }
    }
    inter as f64 / union.max(1) as f64
}

fn coverage(shadow: &[bool], q: &[[f64; 2]; 4], w: usize) -> f64 {
    let (mut n, mut inside) = (0usize, 0usize);
    for (i, _) in shadow.iter().enumerate().filter(|s| *s.1) {
        n += 1;
        let (x, y) = ((i % w) as f64 + 0.5, (i / w) as f64 + 0.5);
        inside += inside_convex(q, x, y, -1e-9) as usize;
    }
    inside as f64 / n.max(1) as f64
}

/// Edge 4–3 (BL, BR) nearer the base than edge 1–2 (TL, TR).
fn oriented(q: &[[f64; 2]; 4], base: [f64; 2]) -> bool {
    let mid = |a: [f64; 2], b: [f64; 2]| [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
    let dist = |p: [f64; 2]| (p[0] - base[0]).hypot(p[1] - base[1]);
    dist(mid(q[3], q[2])) < dist(mid(q[0], q[1]))
}

fn run(scene: &ShadowScene) -> Result<ShadowEstimate, NoShadow> {
    find_shadow(&scene.image, &scene.mask, &ShadowParams::default()).unwrap()
}

#[test]
fn an_ellipse_shadow_on_a_textured_floor_is_recovered() {
    let (w, h) = (640, 480);
    for dir in [20.0, 100.0, 150.0, 200.0, 250.0, 290.0, 330.0] {
        let scene = shadow_scene(w, h, 320.0, 200.0, 60.0, dir, 200.0, 70.0, 0.3, 0.2);
        let est = run(&scene).unwrap_or_else(|e| panic!("direction {dir}: refused: {e}"));
        let err = angle_diff(est.direction_deg, dir);
        let iou = iou(&scene, &est, w, h);
        let cov = coverage(&scene.shadow, &est.quad, w);
        eprintln!(
            "direction {dir}: found {:.1} (error {err:.1}°), IoU {iou:.3}, coverage {cov:.3}, \
             confidence {:.2}, quad {:?}",
            est.direction_deg, est.confidence, est.quad
        );
        assert!(err <= 10.0, "direction {dir}: found {}", est.direction_deg);
        assert!(iou >= 0.7, "direction {dir}: IoU {iou}");
        assert!(cov >= 0.9, "direction {dir}: coverage {cov}");
        validate_quad(&est.quad).unwrap();
        assert!(
            oriented(&est.quad, scene.base),
            "direction {dir}: {:?}",
            est.quad
        );
        assert!((est.base[0] - 320.0).abs() < 8.0 && (est.base[1] - 260.0).abs() < 8.0);
        assert!(
            est.confidence > 0.5,
            "direction {dir}: confidence {}",
            est.confidence
        );
    }
}

#[test]
fn a_uniform_floor_is_refused_with_the_reason() {
    // Darkness 1: no shadow at all, on a textured and on a plain floor.
    for texture in [0.0, 0.2] {
        let scene = shadow_scene(
            640, 480, 320.0, 200.0, 60.0, 30.0, 200.0, 70.0, 1.0, texture,
        );
        match run(&scene) {
            Err(NoShadow::NoDarkRegion { darkest_ratio }) => {
                assert!(darkest_ratio > 0.55, "darkest {darkest_ratio}")
            }
            other => panic!("texture {texture}: expected a refusal, got {other:?}"),
        }
        let msg = run(&scene).unwrap_err().to_string();
        assert!(msg.contains("no shadow found"), "{msg}");
    }
}

#[test]
fn a_faint_shadow_above_the_margin_is_refused_and_a_clear_one_found() {
    // The margin is the seed ratio: a floor keeping 80 % of its light is no shadow, one
    // keeping 40 % is.
    let faint = shadow_scene(640, 480, 320.0, 200.0, 60.0, 30.0, 200.0, 70.0, 0.8, 0.1);
    assert!(run(&faint).is_err());
    let clear = shadow_scene(640, 480, 320.0, 200.0, 60.0, 30.0, 200.0, 70.0, 0.4, 0.1);
    assert!(run(&clear).is_ok());
}

fn accepted_or_refused(scene: &ShadowScene, what: &str) -> Option<ShadowEstimate> {
    match run(scene) {
        Ok(est) => {
            eprintln!(
                "{what}: found {:.1}°, confidence {:.2}",
                est.direction_deg, est.confidence
            );
            validate_quad(&est.quad).unwrap_or_else(|e| panic!("{what}: invalid quad: {e}"));
            assert!(est.direction_deg.is_finite() && est.confidence.is_finite());
            Some(est)
        }
        Err(why) => {
            eprintln!("{what}: refused: {why}");
            None
        }
    }
}

#[test]
fn a_mask_touching_the_image_border_gives_a_valid_quad() {
    // The ball cut by the bottom edge, its shadow running right; and cut by the left edge.
    let (w, h) = (640, 480);
    let bottom = shadow_scene(w, h, 320.0, 450.0, 60.0, 10.0, 200.0, 70.0, 0.3, 0.2);
    accepted_or_refused(&bottom, "bottom border");
    let left = shadow_scene(w, h, 20.0, 200.0, 60.0, 60.0, 200.0, 70.0, 0.3, 0.2);
    let est = accepted_or_refused(&left, "left border").expect("the shadow is in view");
    assert!(
        angle_diff(est.direction_deg, 60.0) < 20.0,
        "{}",
        est.direction_deg
    );
}

#[test]
fn a_shadow_leaving_the_image_gives_a_valid_quad_reaching_out() {
    let (w, h) = (640, 480);
    let scene = shadow_scene(w, h, 200.0, 200.0, 60.0, 170.0, 500.0, 80.0, 0.3, 0.2);
    let est = accepted_or_refused(&scene, "leaving").expect("the shadow is in view");
    assert!(
        angle_diff(est.direction_deg, 170.0) < 10.0,
        "{}",
        est.direction_deg
    );
    assert!(coverage(&scene.shadow, &est.quad, w) >= 0.9);
    // Its far edge lies at or beyond the image's left side.
    assert!(est.quad[0][0].min(est.quad[1][0]) <= 1.0, "{:?}", est.quad);
}

#[test]
fn dark_texture_next_to_the_base_does_not_break_the_quad() {
    // No cast shadow, but a dark patch of the floor's colour touching the base; and the same
    // patch beside a real shadow running the other way, which must win.
    let (w, h) = (640, 480);
    let patch = |scene: &mut ShadowScene| {
        for y in 250..300 {
            for x in 200..290 {
                let p = &mut scene.image.pixels[y * w + x];
                if scene.mask.data[y * w + x] == 0.0 {
                    for c in &mut p[..3] {
                        *c *= 0.45;
                    }
                }
            }
        }
    };
    let mut alone = shadow_scene(w, h, 320.0, 200.0, 60.0, 30.0, 200.0, 70.0, 1.0, 0.2);
    patch(&mut alone);
    // Taken for a shadow, the patch runs towards the ball's lit side: the shading cue
    // disagrees and the confidence drops (0.55 when measured, against 1.00 for the shadows).
    if let Some(est) = accepted_or_refused(&alone, "patch alone") {
        assert!(est.confidence < 0.7, "confidence {}", est.confidence);
    }
    let mut beside = shadow_scene(w, h, 320.0, 200.0, 60.0, 20.0, 220.0, 80.0, 0.25, 0.2);
    patch(&mut beside);
    let est = accepted_or_refused(&beside, "patch beside").expect("the shadow is in view");
    assert!(est.confidence > 0.9, "confidence {}", est.confidence);
    assert!(
        angle_diff(est.direction_deg, 20.0) < 20.0,
        "{}",
        est.direction_deg
    );
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let scene = shadow_scene(64, 48, 32.0, 20.0, 8.0, 30.0, 20.0, 8.0, 0.3, 0.2);
    let wrong = caustics::Plane::new(10, 10);
    assert!(find_shadow(&scene.image, &wrong, &ShadowParams::default()).is_err());
    let empty = caustics::Plane::new(64, 48);
    assert!(matches!(
        find_shadow(&scene.image, &empty, &ShadowParams::default()),
        Err(caustics::Error::EmptyMask)
    ));
    let full = caustics::Plane::filled(64, 48, 1.0);
    assert_eq!(
        find_shadow(&scene.image, &full, &ShadowParams::default()).unwrap(),
        Err(NoShadow::NoFloor)
    );
    let bad = ShadowParams {
        seed_ratio: 1.5,
        ..Default::default()
    };
    assert!(find_shadow(&scene.image, &scene.mask, &bad).is_err());
    // Non-finite pixels (an EXR loaded without sanitising) on the object and in the
    // shadow: a refusal or finite numbers, no panic.
    let mut odd = shadow_scene(640, 480, 320.0, 200.0, 60.0, 30.0, 200.0, 70.0, 0.3, 0.2);
    odd.image.pixels[200 * 640 + 320] = [f32::INFINITY, f32::NAN, 1.0, 1.0];
    odd.image.pixels[230 * 640 + 420] = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 1.0];
    // Two bad pixels do not hide a clear shadow: the floor's fit skips them.
    let e = find_shadow(&odd.image, &odd.mask, &ShadowParams::default())
        .unwrap()
        .expect("the shadow is still found");
    validate_quad(&e.quad).unwrap();
    assert!(e.confidence.is_finite() && angle_diff(e.direction_deg, 30.0) < 10.0);
    // A one-pixel image with a one-pixel object.
    let one = caustics::Image::new(1, 1);
    let m = caustics::Plane::filled(1, 1, 1.0);
    assert!(find_shadow(&one, &m, &ShadowParams::default())
        .unwrap()
        .is_err());
}

/// `scene` with the floor in the box `[x0, x1) × [y0, y1)` darkened to `darkness` of its
/// light, as a shadow is (a dim far floor, a dark wall beside the object), the ball's own
/// pixels left alone; the box's floor pixels.
fn darken(scene: &mut ShadowScene, [x0, x1, y0, y1]: [usize; 4], darkness: f32) -> Vec<bool> {
    let w = scene.image.width;
    let mut patch = vec![false; w * scene.image.height];
    for y in y0..y1 {
        for x in x0..x1 {
            if scene.mask.get(x, y) > 0.5 {
                continue;
            }
            let k = y * w + x;
            patch[k] = true;
            let p = &mut scene.image.pixels[k];
            for c in &mut p[..3] {
                *c *= darkness;
            }
        }
    }
    patch
}

#[test]
fn a_dark_patch_beside_the_object_on_its_shadows_side_is_not_taken_in() {
    // A ball (centre 320, 200, radius 60) whose shadow runs left and a little down from its
    // base; a dark patch beside its left flank, above the shadow and apart from it, a third
    // of the shadow's size: the dim far floor a tall object's flank touches.
    let (w, h) = (640, 480);
    let mut scene = shadow_scene(w, h, 320.0, 200.0, 60.0, 200.0, 200.0, 70.0, 0.3, 0.2);
    let patch = darken(&mut scene, [150, 262, 172, 212], 0.3);
    let est = run(&scene).expect("the shadow is found");
    let err = angle_diff(est.direction_deg, 200.0);
    let taken = patch
        .iter()
        .enumerate()
        .filter(|(k, p)| **p && est.mask.contains(k % w, k / w))
        .count();
    let n = patch.iter().filter(|p| **p).count();
    eprintln!(
        "direction {:.1} (error {err:.1}°), patch taken {taken} of {n}, IoU {:.3}",
        est.direction_deg,
        iou(&scene, &est, w, h)
    );
    assert!(err <= 10.0, "direction found {}", est.direction_deg);
    assert!(taken * 20 < n, "{taken} of the patch's {n} pixels taken in");
    assert!(iou(&scene, &est, w, h) >= 0.7);
}

#[test]
fn a_shadow_the_object_splits_keeps_both_its_flanks() {
    // The shadow runs straight away from the camera, behind the ball, and is wider than
    // it (170 px for a ball 120 across) but too short to emerge above it: the ball splits it
    // into two slivers, one on each side. Both are the shadow.
    let (w, h) = (640, 480);
    let scene = shadow_scene(w, h, 320.0, 200.0, 60.0, 90.0, 110.0, 170.0, 0.3, 0.2);
    let est = run(&scene).expect("the shadow is found");
    let side = |left: bool| {
        scene
            .shadow
            .iter()
            .enumerate()
            .filter(|(k, s)| **s && ((k % w) < 320) == left)
            .filter(|(k, _)| est.mask.contains(k % w, k / w))
            .count() as f64
            / scene
                .shadow
                .iter()
                .enumerate()
                .filter(|(k, s)| **s && ((k % w) < 320) == left)
                .count()
                .max(1) as f64
    };
    let (l, r) = (side(true), side(false));
    eprintln!("left flank {l:.2} found, right flank {r:.2}");
    assert!(l >= 0.6 && r >= 0.6, "left {l:.2}, right {r:.2}");
}
