//! `shadow::find_shadow` measured on the physical reference scenes of `assets/references/`
//! (Mitsuba renders with the visible shadow's mask) and on the demo.
//!
//! Per scene: the share of the visible shadow the quad covers, the intersection over union
//! of the quad and the visible shadow (the quad's pixels inside the image and off the
//! object: the shadow hidden behind the object cannot be seen, so the quad's part over the
//! object is counted in neither), whether edge 4–3 (BL, BR) is the one nearer the object's
//! base, and the direction error against the scene's light. The true direction is the
//! image of a step along the floor away from the light, from the object's base at the
//! world origin, through the scenes' camera (README of the folder: camera at (0, 3.4, 7.6)
//! looking at (0, 0.7, 0), horizontal field of view 38°, light at azimuth A from the
//! camera's side, so the shadow runs along (−sin A, 0, −cos A)).

mod common;

use caustics::io::{load_image, load_mask};
use caustics::projection::validate_quad;
use caustics::shadow::{find_shadow, ShadowParams};
use common::inside_convex;
use std::path::{Path, PathBuf};

fn references() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/references")
}

/// Pinhole projection of a world point through the reference scenes' camera.
fn project(p: [f64; 3], w: f64, h: f64) -> [f64; 2] {
    let o = [0.0, 3.4, 7.6];
    let t = [0.0, 0.7, 0.0];
    let norm = |v: [f64; 3]| {
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        [v[0] / n, v[1] / n, v[2] / n]
    };
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let f = norm([t[0] - o[0], t[1] - o[1], t[2] - o[2]]);
    let r = norm(cross(f, [0.0, 1.0, 0.0]));
    let u = cross(r, f);
    let d = [p[0] - o[0], p[1] - o[1], p[2] - o[2]];
    let focal = (w / 2.0) / 19f64.to_radians().tan();
    let z = dot(d, f);
    [
        w / 2.0 + focal * dot(d, r) / z,
        h / 2.0 - focal * dot(d, u) / z,
    ]
}

fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

/// Edge 4–3 (BL, BR) nearer `base` than edge 1–2 (TL, TR).
fn oriented(q: &[[f64; 2]; 4], base: [f64; 2]) -> bool {
    let mid = |a: [f64; 2], b: [f64; 2]| [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
    let dist = |p: [f64; 2]| (p[0] - base[0]).hypot(p[1] - base[1]);
    dist(mid(q[3], q[2])) < dist(mid(q[0], q[1]))
}

struct Row {
    tag: String,
    split: String,
    coverage: f64,
    iou: f64,
    iou_raw: f64,
    oriented: bool,
    direction: f64,
    truth: f64,
    confidence: f64,
    elevation: Option<f64>,
    true_elevation: f64,
    artist_coverage: f64,
    artist_iou: f64,
}

/// Coverage of `shadow` by `q`, IoU off the object (`object` > 0.5 excluded from the quad)
/// and IoU counting every quad pixel in the image.
fn measure(
    q: &[[f64; 2]; 4],
    shadow: &caustics::Plane,
    object: &caustics::Plane,
) -> (f64, f64, f64) {
    let w = shadow.width;
    let (mut s, mut inter, mut quad_off, mut quad_all) = (0usize, 0usize, 0usize, 0usize);
    for (i, &v) in shadow.data.iter().enumerate() {
        let (x, y) = ((i % w) as f64 + 0.5, (i / w) as f64 + 0.5);
        let inq = inside_convex(q, x, y, -1e-9);
        let sh = v > 0.5;
        s += sh as usize;
        inter += (sh && inq) as usize;
        quad_all += inq as usize;
        quad_off += (inq && object.data[i] <= 0.5) as usize;
    }
    (
        inter as f64 / s.max(1) as f64,
        inter as f64 / (s + quad_off - inter).max(1) as f64,
        inter as f64 / (s + quad_all - inter).max(1) as f64,
    )
}

fn parse_quad(text: &str) -> [[f64; 2]; 4] {
    let v: Vec<[f64; 2]> = text
        .split_whitespace()
        .map(|p| {
            let (x, y) = p.split_once(',').unwrap();
            [x.parse().unwrap(), y.parse().unwrap()]
        })
        .collect();
    [v[0], v[1], v[2], v[3]]
}

#[test]
fn reference_scenes_shadow_quads() {
    let dir = references();
    let list = std::fs::read_to_string(dir.join("scenes.txt")).unwrap();
    let mut rows = Vec::new();
    for line in list
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
    {
        let f: Vec<&str> = line.split_whitespace().collect();
        let (shape, az, el, floor, split) = (f[0], f[1], f[2], f[3], f[4]);
        let tag = format!("{shape}_az{az}_el{el}_{floor}");
        let az: f64 = az.parse().unwrap();
        let (image, _) = load_image(&dir.join(format!("{tag}_opaque.exr"))).unwrap();
        let size = Some((image.width, image.height));
        let mask = load_mask(&dir.join(format!("{tag}_mask.png")), size).unwrap();
        let shadow = load_mask(&dir.join(format!("{tag}_shadow.png")), size).unwrap();
        let artist =
            parse_quad(&std::fs::read_to_string(dir.join(format!("{tag}_quad.txt"))).unwrap());
        let (w, h) = (image.width as f64, image.height as f64);
        let base = project([0.0; 3], w, h);
        let (s, c) = az.to_radians().sin_cos();
        let step = project([-0.5 * s, 0.0, -0.5 * c], w, h);
        let truth = (-(step[1] - base[1])).atan2(step[0] - base[0]).to_degrees();
        let (acov, aiou, _) = measure(&artist, &shadow, &mask);
        let est = find_shadow(&image, &mask, &ShadowParams::default()).unwrap();
        let row = match est {
            Ok(e) => {
                validate_quad(&e.quad).unwrap();
                let (cov, iou, iou_raw) = measure(&e.quad, &shadow, &mask);
                Row {
                    tag,
                    split: split.into(),
                    coverage: cov,
                    iou,
                    iou_raw,
                    oriented: oriented(&e.quad, base),
                    direction: e.direction_deg,
                    truth: truth.rem_euclid(360.0),
                    confidence: e.confidence,
                    elevation: e.elevation_deg,
                    true_elevation: el.parse().unwrap(),
                    artist_coverage: acov,
                    artist_iou: aiou,
                }
            }
            Err(why) => {
                eprintln!("{tag}: {why}");
                Row {
                    tag,
                    split: split.into(),
                    coverage: 0.0,
                    iou: 0.0,
                    iou_raw: 0.0,
                    oriented: false,
                    direction: f64::NAN,
                    truth: truth.rem_euclid(360.0),
                    confidence: 0.0,
                    elevation: None,
                    true_elevation: el.parse().unwrap(),
                    artist_coverage: acov,
                    artist_iou: aiou,
                }
            }
        };
        rows.push(row);
    }
    println!(
        "| scene | split | coverage | IoU | IoU (whole quad) | oriented | direction (°) | true (°) | error (°) | confidence | elevation (°) | true el. (°) | artist's box: coverage, IoU |"
    );
    println!("|---|---|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|");
    for r in &rows {
        println!(
            "| {} | {} | {:.2} | {:.3} | {:.3} | {} | {:.0} | {:.0} | {:.0} | {:.2} | {} | {:.0} | {:.2}, {:.2} |",
            r.tag,
            r.split,
            r.coverage,
            r.iou,
            r.iou_raw,
            if r.oriented { "yes" } else { "no" },
            r.direction,
            r.truth,
            angle_diff(r.direction, r.truth),
            r.confidence,
            r.elevation.map_or("–".into(), |e| format!("{e:.0}")),
            r.true_elevation,
            r.artist_coverage,
            r.artist_iou,
        );
    }
    let n = rows.len() as f64;
    let share = |f: &dyn Fn(&Row) -> bool| rows.iter().filter(|r| f(r)).count() as f64 / n;
    let cov = share(&|r| r.coverage >= 0.7);
    let iou = share(&|r| r.iou >= 0.45);
    let ori = share(&|r| r.oriented);
    let dir = share(&|r| angle_diff(r.direction, r.truth) <= 20.0);
    println!(
        "scenes: {n}; coverage ≥ 0.7: {:.0} %, IoU ≥ 0.45: {:.0} %, oriented: {:.0} %, direction within 20°: {:.0} %",
        cov * 100.0,
        iou * 100.0,
        ori * 100.0,
        dir * 100.0
    );
    let el: Vec<f64> = rows
        .iter()
        .filter_map(|r| r.elevation.map(|e| (e - r.true_elevation).abs()))
        .collect();
    let el_mean = el.iter().sum::<f64>() / el.len().max(1) as f64;
    let el_max = el.iter().copied().fold(0.0f64, f64::max);
    println!(
        "elevation given on {} scenes: mean error {el_mean:.1}°, worst {el_max:.1}°",
        el.len()
    );
    assert_eq!(n, 16.0);
    // Elevation from image lengths alone is rough; this bounds it where it was measured
    // (mean 10.5°, worst 23°).
    assert!(el_mean <= 15.0, "mean elevation error {el_mean}");
    // The targets: each on at least 90 % of the scenes.
    assert!(cov >= 0.9, "coverage ≥ 0.7 on {cov}");
    assert!(iou >= 0.9, "IoU ≥ 0.45 on {iou}");
    assert!(ori >= 0.9, "orientation right on {ori}");
    assert!(dir >= 0.9, "direction within 20° on {dir}");
}

#[test]
fn the_demo_shadow_quad() {
    // The demo has no shadow mask; its quad (`quad.json`, the table rectangle from the vase
    // along the key light's shadow, projected by `render_demo.py`) is the reference: the
    // direction of its axis, and the overlap of the two quads off the object.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/demo");
    let (image, _) = load_image(&dir.join("scene.png")).unwrap();
    let mask = load_mask(&dir.join("mask.png"), Some((image.width, image.height))).unwrap();
    let text = std::fs::read_to_string(dir.join("quad.json")).unwrap();
    let nums: Vec<f64> = text
        .split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-'))
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect();
    let demo = [
        [nums[0], nums[1]],
        [nums[2], nums[3]],
        [nums[4], nums[5]],
        [nums[6], nums[7]],
    ];
    let axis = [
        (demo[0][0] + demo[1][0] - demo[2][0] - demo[3][0]) / 2.0,
        (demo[0][1] + demo[1][1] - demo[2][1] - demo[3][1]) / 2.0,
    ];
    let truth = (-axis[1]).atan2(axis[0]).to_degrees().rem_euclid(360.0);
    let base = [
        (demo[2][0] + demo[3][0]) / 2.0,
        (demo[2][1] + demo[3][1]) / 2.0,
    ];
    let e = find_shadow(&image, &mask, &ShadowParams::default())
        .unwrap()
        .expect("the demo's vase casts a shadow");
    validate_quad(&e.quad).unwrap();
    // The demo quad as a "shadow" mask, to reuse `measure`.
    let demo_plane = caustics::Plane::from_fn(image.width, image.height, |x, y| {
        inside_convex(&demo, x as f64 + 0.5, y as f64 + 0.5, -1e-9) as u8 as f32
    });
    let (cov, iou, _) = measure(&e.quad, &demo_plane, &mask);
    let err = angle_diff(e.direction_deg, truth);
    println!(
        "demo: direction {:.1}° (demo quad's axis {truth:.1}°, error {err:.1}°), confidence {:.2}, \
         elevation {:?}, covers {:.2} of the demo quad, IoU {:.2}, oriented {}, quad {:?}",
        e.direction_deg,
        e.confidence,
        e.elevation_deg,
        cov,
        iou,
        oriented(&e.quad, base),
        e.quad
    );
    assert!(err <= 20.0);
    assert!(oriented(&e.quad, base));
    // The demo quad is the table rectangle 1.4 object widths across, wider than the shadow,
    // so the found quad covers less of it than of a visible shadow: 0.66 when measured.
    assert!(iou >= 0.45, "IoU with the demo quad {iou}");
    assert!(cov >= 0.6, "coverage of the demo quad {cov}");
}
