//! The focused look ([`caustics::lens`]): energy against the light the object withholds,
//! exposure invariance, placement inside the shadow away from the outline, a block's box
//! and light found back from its photo, and the paper mode left exactly as eq. 1's pipeline
//! computes it.

// Tests start from the defaults and change what they exercise.
#![allow(clippy::field_reassign_with_default)]

use caustics::control::Control;
use caustics::edit::EditParams;
use caustics::lens::{self, Mode};
use caustics::pipeline::{composite_projected, Inputs, Pipeline};
use caustics::projection::Quad;
use caustics::raster::luminance;
use caustics::{Image, Plane};
use std::sync::Arc;

const W: usize = 360;
const H: usize = 260;
/// A ball of radius 40 standing at (130, 150): the silhouette is a disc.
const CENTRE: (f64, f64) = (130.0, 110.0);
const R: f64 = 40.0;
/// The lit floor and the shadow's luminance.
const LIT: f32 = 0.6;
const DARK: f32 = 0.15;

fn in_ball(x: f64, y: f64) -> bool {
    ((x - CENTRE.0).powi(2) + (y - CENTRE.1).powi(2)).sqrt() < R
}

/// The ball's shadow: an ellipse to its right on the floor, starting at its base.
fn in_shadow(x: f64, y: f64) -> bool {
    let (cx, cy) = (CENTRE.0 + 70.0, CENTRE.1 + 28.0);
    ((x - cx) / 75.0).powi(2) + ((y - cy) / 22.0).powi(2) < 1.0
}

/// The photo: a ball shaded from the left over a floor with its shadow, times `exposure`.
fn scene(exposure: f32) -> (Image, Plane) {
    let image = Image::from_fn(W, H, |x, y| {
        let (fx, fy) = (x as f64 + 0.5, y as f64 + 0.5);
        let v = if in_ball(fx, fy) {
            0.2 + 0.6 * (1.0 - (fx - CENTRE.0 + R) / (2.0 * R)) as f32
        } else if in_shadow(fx, fy) {
            DARK
        } else {
            LIT
        };
        let v = v * exposure;
        [v, v * 0.95, v * 0.9, 1.0]
    });
    let mask = Plane::from_fn(W, H, |x, y| {
        in_ball(x as f64 + 0.5, y as f64 + 0.5) as u8 as f32
    });
    (image, mask)
}

/// The artist's quad over the visible shadow, generous enough to hold all the light.
const QUAD: Quad = [
    [110.0, 100.0],
    [300.0, 100.0],
    [300.0, 175.0],
    [110.0, 175.0],
];

fn params(mode: Mode) -> EditParams {
    let mut p = EditParams::default();
    p.mode = mode;
    p.theta = Some(30.0);
    p.projection.quad = Some(QUAD);
    p
}

fn inputs(image: Image, mask: Plane) -> Inputs {
    Inputs::new(Arc::new(image), None, Arc::new(mask)).unwrap()
}

fn added(input: &Image, output: &Image) -> Plane {
    Plane::from_fn(input.width, input.height, |x, y| {
        let (a, b) = (input.get(x, y), output.get(x, y));
        luminance([b[0], b[1], b[2]]) - luminance([a[0], a[1], a[2]])
    })
}

#[test]
fn the_light_gathered_is_the_withheld_light_less_the_glass_losses() {
    let (image, mask) = scene(1.0);
    let mut p = lens::LensParams::default();
    p.glow = 1.0;
    let light = lens::gather(&image, &mask, &QUAD, &p, 1.0, &Control::default()).unwrap();
    // The shadow's deficit, as the photo shows it.
    assert!(
        (light.withheld - (LIT - DARK) as f64).abs() < 0.02,
        "{}",
        light.withheld
    );
    // Every ray that met the body carried its tube's share of that deficit: what lands is
    // that, less the Fresnel reflections (≈ 4 % a face at normal incidence, more at grazing)
    // and the light that leaves upwards. A ball bends the rays below its axis upwards, and
    // under a light 30° high about a third of them leave the floor (measured: 0.50 lands).
    let withheld_total = light.withheld * light.footprint_area;
    let ratio = light.total / withheld_total;
    assert!((0.4..0.96).contains(&ratio), "transmitted {ratio}");
    // The grid holds it all (nothing landed off the grid in this scene).
    let grid_sum = light.sharp.sum() * light.cell * light.cell;
    assert!(
        (grid_sum / light.total - 1.0).abs() < 1e-3,
        "{grid_sum} {}",
        light.total
    );
}

#[test]
fn the_added_light_is_what_the_glass_returns_at_any_exposure() {
    let mut sums = Vec::new();
    for exposure in [1.0f32, 8.0] {
        let (image, mask) = scene(exposure);
        let mut p = params(Mode::Focused);
        p.lens.glow = 1.0;
        p.lens.texture = 0.0;
        p.projection.feather = 0.0;
        let inp = inputs(image.clone(), mask);
        let r = Pipeline::new()
            .render(&inp, &p, &Control::default())
            .unwrap();
        let a = added(&image, &r.image);
        let light = r.maps.light.as_ref().unwrap();
        // Strength 1: the image receives what was gathered, up to the frame's resampling.
        let ratio = a.sum() / light.total;
        assert!((0.85..1.1).contains(&ratio), "added/gathered {ratio}");
        sums.push(a.sum());
    }
    // The light scales with the photo: strength reads as transmittance.
    assert!((sums[1] / sums[0] / 8.0 - 1.0).abs() < 1e-3, "{sums:?}");
}

#[test]
fn strength_scales_the_light_linearly_without_recomputing_the_rays() {
    let (image, mask) = scene(1.0);
    let inp = inputs(image.clone(), mask);
    let mut pipe = Pipeline::new();
    let p = params(Mode::Focused);
    let a1 = added(
        &image,
        &pipe.render(&inp, &p, &Control::default()).unwrap().image,
    );
    let mut q = p.clone();
    q.lens.strength = 0.5;
    let r = pipe.render(&inp, &q, &Control::default()).unwrap();
    assert!(!r.maps.stats.ran("lens") && r.maps.stats.fft_count == 0);
    let a2 = added(&image, &r.image);
    assert!((a2.sum() / a1.sum() - 0.5).abs() < 1e-3);
}

#[test]
fn the_light_is_focused_inside_the_shadow_and_not_along_the_outline() {
    let (image, mask) = scene(1.0);
    let r = Pipeline::new()
        .render(
            &inputs(image.clone(), mask),
            &params(Mode::Focused),
            &Control::default(),
        )
        .unwrap();
    let a = added(&image, &r.image);
    let (mut best, mut at) = (0.0f32, (0, 0));
    let (mut in_sh, mut near_outline, mut total) = (0.0, 0.0, 0.0);
    for y in 0..H {
        for x in 0..W {
            let v = a.get(x, y).max(0.0);
            let (fx, fy) = (x as f64 + 0.5, y as f64 + 0.5);
            total += v as f64;
            if in_shadow(fx, fy) {
                in_sh += v as f64;
            }
            let d = ((fx - CENTRE.0).powi(2) + (fy - CENTRE.1).powi(2)).sqrt();
            if (d - R).abs() < 3.0 {
                near_outline += v as f64;
            }
            if v > best {
                best = v;
                at = (x, y);
            }
        }
    }
    assert!(total > 0.0);
    assert!(
        in_shadow(at.0 as f64 + 0.5, at.1 as f64 + 0.5),
        "brightest point {at:?} outside the shadow"
    );
    assert!(
        in_sh / total > 0.8,
        "only {:.2} of the light in the shadow",
        in_sh / total
    );
    // The base touches the shadow, so some light lies by the outline there; none rings it.
    assert!(
        near_outline / total < 0.1,
        "outline share {}",
        near_outline / total
    );
    // The light found is to the left: the shadow runs to the right (0° ± 20°).
    let l = r.maps.light.as_ref().unwrap();
    let dir = l
        .light
        .image_direction_deg(lens::CAMERA_TILT_DEG.to_radians().sin());
    assert!(!(20.0..340.0).contains(&dir), "shadow direction {dir}");
}

#[test]
fn the_paper_mode_is_eq_1_unchanged() {
    let (image, mask) = scene(1.0);
    let inp = inputs(image.clone(), mask);
    let p = params(Mode::Paper);
    let mut pipe = Pipeline::new();
    let r = pipe.render(&inp, &p, &Control::default()).unwrap();
    assert!(r.maps.light.is_none());
    assert!(!r.maps.stats.ran("lens"));
    // The map is the symmetry stage's own output on the pipeline's depth, bit for bit.
    let g = r.maps.geometry;
    let filter = caustics::pipeline::filter_in_pixels(&p, g.object_size);
    let depth = &r.maps.depth;
    let pad = caustics::pipeline::export_padding(
        &p.frame,
        &filter,
        p.maps[0].d,
        (depth.width, depth.height),
    );
    let spectra = pad.spectra(depth, &filter).unwrap();
    let spectra: Vec<&caustics::symmetry::Spectrum> = spectra.iter().map(|s| &**s).collect();
    let direct = caustics::symmetry::phase_symmetry_scales(
        &spectra,
        &filter,
        p.maps[0].d,
        r.maps.theta,
        &Control::default(),
    )
    .unwrap();
    assert_eq!(r.maps.maps[0].as_ref().unwrap().map.data, direct.map.data);
    // And the composite is eq. 3 with the α's themselves.
    assert_eq!(p.composite_alphas(), [p.maps[0].alpha, 0.0]);
    let again = composite_projected(&inp.image, &r.projected, &p);
    assert_eq!(again.pixels, r.image.pixels);
}

#[test]
fn without_a_shadow_the_light_still_lands_and_the_artist_is_told() {
    // A floor with no shadow in the quad.
    let (mut image, mask) = scene(1.0);
    for y in 0..H {
        for x in 0..W {
            if in_shadow(x as f64 + 0.5, y as f64 + 0.5) {
                image.pixels[y * W + x] = [LIT, LIT * 0.95, LIT * 0.9, 1.0];
            }
        }
    }
    let r = Pipeline::new()
        .render(
            &inputs(image, mask),
            &params(Mode::Focused),
            &Control::default(),
        )
        .unwrap();
    assert!(
        r.maps.warnings.iter().any(|w| w.contains("no shadow")),
        "{:?}",
        r.maps.warnings
    );
    assert!(r
        .image
        .pixels
        .iter()
        .all(|p| p.iter().all(|c| c.is_finite())));
}

#[test]
fn every_lens_parameter_out_of_range_is_refused_by_name() {
    for (name, change) in [
        (
            "lens.focus",
            (|p: &mut EditParams| p.lens.focus = 1.5) as fn(&mut EditParams),
        ),
        ("lens.strength", |p| p.lens.strength = -1.0),
        ("lens.ior", |p| p.lens.ior = 0.9),
        ("lens.texture", |p| p.lens.texture = f64::NAN),
        ("lens.glow", |p| p.lens.glow = 2.0),
        ("lens.light.elevation", |p| {
            p.lens.light = Some(lens::LightSetting {
                elevation: 88.0,
                ..Default::default()
            })
        }),
        ("lens.light.direction", |p| {
            p.lens.light = Some(lens::LightSetting {
                direction: f64::INFINITY,
                ..Default::default()
            })
        }),
        ("lens.light.distance", |p| {
            p.lens.light = Some(lens::LightSetting {
                distance: Some(1.0),
                ..Default::default()
            })
        }),
    ] {
        let mut p = EditParams::default();
        change(&mut p);
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains(name), "{e}");
    }
}

#[test]
fn a_light_set_by_hand_is_the_light_traced_and_the_fitted_one_set_by_hand_changes_nothing() {
    let (image, mask) = scene(1.0);
    let ctl = Control::default();
    let fitted = lens::gather(&image, &mask, &QUAD, &Default::default(), 1.0, &ctl).unwrap();
    // The fitted light, set by hand: the same rays, the same light.
    let tilt = lens::CAMERA_TILT_DEG.to_radians();
    let same = lens::LensParams {
        light: Some(lens::LightSetting::from_fit(&fitted.light, tilt)),
        ..Default::default()
    };
    let again = lens::gather(&image, &mask, &QUAD, &same, 1.0, &ctl).unwrap();
    assert!((again.light.azimuth - fitted.light.azimuth).abs() < 1e-9);
    assert_eq!(again.light.elevation, fitted.light.elevation);
    assert_eq!(again.light.distance, fitted.light.distance);
    assert!(
        (again.light.iou - fitted.light.iou).abs() < 1e-9,
        "its overlap is the fit's"
    );
    let diff = again
        .sharp
        .data
        .iter()
        .zip(&fitted.sharp.data)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(diff < 1e-5 * fitted.sharp.data.iter().fold(0.0f32, |m, v| m.max(*v)));
    // A light from the other side throws its shadow, and its light, away from the one in
    // the photo: the overlap says so.
    let opposite = lens::LensParams {
        light: Some(lens::LightSetting {
            direction: fitted.light.image_direction_deg(tilt.sin()) + 180.0,
            elevation: 40.0,
            distance: None,
        }),
        ..Default::default()
    };
    let other = lens::gather(&image, &mask, &QUAD, &opposite, 1.0, &ctl).unwrap();
    assert!(
        other.light.iou < 0.2 * fitted.light.iou,
        "{} {}",
        other.light.iou,
        fitted.light.iou
    );
    // The direction is the image's: the shadow runs where it was set.
    let d = other.light.image_direction_deg(tilt.sin());
    let want = (fitted.light.image_direction_deg(tilt.sin()) + 180.0).rem_euclid(360.0);
    assert!(
        ((d - want + 540.0).rem_euclid(360.0) - 180.0).abs() < 1e-6,
        "{d} {want}"
    );
    // And no warning that the light is uncertain: the artist chose it.
    assert!(
        other.warnings.iter().all(|w| !w.contains("uncertain")),
        "{:?}",
        other.warnings
    );
}

/// A glass block's photo: a box 100 × 70 × 80 px turned 35°, standing with its floor
/// centre on image row 190, lit from 20° round and 35° up (its shadow traced by rays on the
/// floor), under the engine's camera. The box, its shadow and the light's ray direction.
fn block_scene() -> (Image, Plane, [f64; 3]) {
    let t = lens::CAMERA_TILT_DEG.to_radians();
    let (st, ct) = (t.sin(), t.cos());
    let cub = lens::cuboid::Cuboid {
        centre: [150.0, 0.0],
        yaw: 35f64.to_radians(),
        half: [50.0, 35.0],
        height: 80.0,
    };
    let foot_y = 190.0;
    let (az, el) = (20f64.to_radians(), 35f64.to_radians());
    let v = [el.cos() * az.cos(), el.cos() * az.sin(), -el.sin()];
    // On the camera's line through (x, y): the floor at z = 0 up to the box's top.
    let on_box = |x: f64, y: f64| {
        (0..=160).any(|k| {
            let z = cub.height * k as f64 / 160.0;
            let d = (foot_y - y - z * ct) / st;
            cub.sdf([x, d, z]) <= 0.0
        })
    };
    let shaded = |x: f64, y: f64| {
        let d = (foot_y - y) / st;
        (1..=400).any(|k| {
            let s = k as f64 * 0.75;
            cub.sdf([x - v[0] * s, d - v[1] * s, -v[2] * s]) <= 0.0
        })
    };
    let mask = Plane::from_fn(W, H, |x, y| {
        on_box(x as f64 + 0.5, y as f64 + 0.5) as u8 as f32
    });
    let image = Image::from_fn(W, H, |x, y| {
        let (fx, fy) = (x as f64 + 0.5, y as f64 + 0.5);
        let l = if mask.get(x, y) > 0.0 {
            0.45
        } else if shaded(fx, fy) {
            DARK
        } else {
            LIT
        };
        [l, l, l, 1.0]
    });
    (image, mask, v)
}

#[test]
fn a_blocks_light_goes_through_a_box_and_returns_no_more_than_it_withholds() {
    let (image, mask, v) = block_scene();
    // The quad over the shadow, which runs right and up the image from the base.
    let quad: Quad = [[120.0, 40.0], [350.0, 40.0], [350.0, 215.0], [120.0, 215.0]];
    let p = lens::LensParams::default();
    let light = lens::gather(&image, &mask, &quad, &p, 1.0, &Control::default()).unwrap();
    let block = light
        .block
        .expect("a box's silhouette is taken for a block");
    assert!((block.height - 80.0).abs() < 3.0, "{block:?}");
    let yaw = block.yaw.to_degrees();
    assert!(
        (yaw - 35.0).abs() < 3.0 || (yaw - 125.0).abs() < 3.0,
        "{block:?}"
    );
    assert!(light.light.iou > 0.8, "{:?}", light.light);
    let e = light.light.elevation.to_degrees();
    // The shadow lies whole in the quad: the light found is the one that cast it.
    assert!((e - 35.0).abs() < 4.0, "elevation {e}");
    let da = (light.light.azimuth - v[1].atan2(v[0])).to_degrees().abs();
    assert!(da < 3.0, "azimuth off by {da}°");
    // Energy: every ray carries its share of the withheld light; the faces reflect some
    // and the base some more (totally), so less lands, never more.
    assert!((light.withheld - (LIT - DARK) as f64).abs() < 0.02);
    let ratio = light.total / (light.withheld * light.footprint_area);
    assert!((0.3..0.95).contains(&ratio), "transmitted {ratio}");
    // A turned body from the same mask is no block.
    let turned = lens::LensParams {
        shape: lens::BodyShape::Turned,
        ..p
    };
    let l2 = lens::gather(&image, &mask, &quad, &turned, 1.0, &Control::default()).unwrap();
    assert!(l2.block.is_none());
}
