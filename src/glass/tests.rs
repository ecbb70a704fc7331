use super::*;
use crate::lens::BodyShape;

/// A disc object on a textured floor, with a dome depth.
fn scene(w: usize, h: usize) -> (Image, Plane, Rect, Plane) {
    let image = Image::from_fn(w, h, |x, y| {
        let r = ((x as f32 - 48.0).powi(2) + (y as f32 - 40.0).powi(2)).sqrt();
        if r < 16.0 {
            [0.9, 0.9, 0.9, 1.0]
        } else {
            let v = if (x / 6 + y / 6) % 2 == 0 { 0.6 } else { 0.2 };
            [v, v * 0.9, v * 0.8, 1.0]
        }
    });
    let mask = Plane::from_fn(w, h, |x, y| {
        let r = ((x as f32 - 48.0).powi(2) + (y as f32 - 40.0).powi(2)).sqrt();
        (r < 16.0) as u8 as f32
    });
    let frame = Rect::new(24, 16, 48, 48);
    let depth = Plane::from_fn(48, 48, |x, y| {
        let r = ((x as f32 + 24.0 - 48.0).powi(2) + (y as f32 + 16.0 - 40.0).powi(2)).sqrt() / 16.0;
        if r < 1.0 {
            (1.0 - r * r).sqrt()
        } else {
            0.0
        }
    });
    (image, mask, frame, depth)
}

#[test]
fn auto_lays_a_ring_down_and_stands_a_ball_and_the_pose_is_obeyed() {
    let (image, mask, frame, _) = scene(96, 80);
    // The same disc with a dark hole in its middle: a ring.
    let ring = Image::from_fn(96, 80, |x, y| {
        let r = ((x as f32 - 48.0).powi(2) + (y as f32 - 40.0).powi(2)).sqrt();
        if r < 6.0 {
            [0.3, 0.3, 0.3, 1.0]
        } else {
            image.get(x, y)
        }
    });
    let ball = reconstruct(&image, &mask, frame, 8, 1, &Control::default()).unwrap();
    let ring = reconstruct(&ring, &mask, frame, 8, 1, &Control::default()).unwrap();
    let lies = |bg: &Background, pose| {
        glass_body(bg, pose, crate::lens::BodyShape::Auto)
            .unwrap()
            .lying
    };
    assert!(!lies(&ball, BodyPose::Auto) && lies(&ring, BodyPose::Auto));
    assert!(lies(&ball, BodyPose::Lying) && !lies(&ring, BodyPose::Standing));
    for p in BodyPose::ALL {
        assert_eq!(BodyPose::parse(p.name()), Some(p));
    }
    assert_eq!(BodyPose::parse("sideways"), None);
}

#[test]
fn the_fringe_the_mask_missed_is_rebuilt_for_the_glass_and_kept_in_the_photo() {
    // A grey floor, a white disc of radius 14, a mask of radius 11: a 3 px fringe of
    // the object's white left outside the mask.
    let (w, h) = (64, 64);
    let r = |x: usize, y: usize| ((x as f32 - 32.0).powi(2) + (y as f32 - 32.0).powi(2)).sqrt();
    let image = Image::from_fn(w, h, |x, y| {
        if r(x, y) < 14.0 {
            [1.0; 4]
        } else {
            [0.3, 0.3, 0.3, 1.0]
        }
    });
    let mask = Plane::from_fn(w, h, |x, y| (r(x, y) < 11.0) as u8 as f32);
    let frame = Rect::new(16, 16, 32, 32);
    let bg = reconstruct(&image, &mask, frame, 8, 1, &Control::default()).unwrap();
    let seen = bg.seen().unwrap();
    let origin = frame.x - bg.margin as i64;
    let (mut fringe, mut far) = (0, 0);
    for y in 0..bg.height {
        for x in 0..bg.width {
            let i = y * bg.width + x;
            let (ix, iy) = ((x as i64 + origin) as usize, (y as i64 + origin) as usize);
            let d = r(ix, iy);
            if bg.role[i] == Role::Known {
                // The reconstruction keeps the photo outside the mask, bit for bit.
                assert_eq!(bg.filled[i], bg.photo[i]);
            }
            if (11.5..13.5).contains(&d) {
                // The white fringe: floor grey for the glass.
                assert!((seen[i][0] - 0.3).abs() < 0.05, "{:?} at {d}", seen[i]);
                fringe += 1;
            } else if d > 18.0 {
                assert_eq!(seen[i], bg.photo[i]);
                far += 1;
            }
        }
    }
    assert!(fringe > 50 && far > 100, "{fringe} {far}");
}

#[test]
fn index_one_clear_and_no_highlights_gives_the_reconstruction_itself() {
    let (image, mask, frame, depth) = scene(96, 80);
    let bg = reconstruct(&image, &mask, frame, 8, 1, &Control::default()).unwrap();
    let p = GlassParams {
        enabled: true,
        highlights: 0.0,
        ..GlassParams::default()
    };
    let g = make_glass(&bg, &depth, 32.0, 1.0, [1.0; 3], &p, BodyShape::Auto).unwrap();
    // What the glass sees is the reconstruction with its fringe rebuilt: the
    // reconstruction itself under the mask, where the glass is pasted.
    let seen = bg.seen().unwrap();
    for y in 0..48 {
        for x in 0..48 {
            let i = (y + bg.margin) * bg.width + x + bg.margin;
            assert_eq!(g.rgb[y * 48 + x], seen[i], "({x}, {y})");
            if bg.coverage[i] > 0.0 {
                assert_eq!(seen[i], bg.filled[i], "({x}, {y})");
            }
        }
    }
    // Outside the mask the pasted glass is the photo, bit for bit.
    let out = paste_glass(&image, &mask, frame, &g).unwrap();
    for (i, (a, b)) in image.pixels.iter().zip(&out.pixels).enumerate() {
        if mask.data[i] == 0.0 {
            assert_eq!(a.map(f32::to_bits), b.map(f32::to_bits));
        }
    }
}

#[test]
fn glass_bends_tints_and_frosts_what_it_shows() {
    let (image, mask, frame, depth) = scene(96, 80);
    let bg = reconstruct(&image, &mask, frame, 8, 1, &Control::default()).unwrap();
    let p = GlassParams {
        enabled: true,
        highlights: 0.0,
        reflection: 0.0,
        ..GlassParams::default()
    };
    let clear = make_glass(&bg, &depth, 32.0, 1.0, [1.0; 3], &p, BodyShape::Auto).unwrap();
    let bent = make_glass(&bg, &depth, 32.0, 1.5, [1.0; 3], &p, BodyShape::Auto).unwrap();
    let inside: Vec<usize> = (0..48 * 48).filter(|&i| depth.data[i] > 0.3).collect();
    let diff: f64 = inside
        .iter()
        .map(|&i| (bent.rgb[i][0] - clear.rgb[i][0]).abs() as f64)
        .sum::<f64>()
        / inside.len() as f64;
    assert!(diff > 0.02, "IOR 1.5 should move the checker: {diff}");
    let red = make_glass(&bg, &depth, 32.0, 1.0, [1.0, 0.2, 0.2], &p, BodyShape::Auto).unwrap();
    let c = inside[inside.len() / 2];
    assert!(red.rgb[c][1] < 0.5 * clear.rgb[c][1] && red.rgb[c][0] == clear.rgb[c][0]);
    let frosted = make_glass(
        &bg,
        &depth,
        32.0,
        1.0,
        [1.0; 3],
        &GlassParams { frost: 1.0, ..p },
        BodyShape::Auto,
    )
    .unwrap();
    let var = |g: &GlassFrame| {
        let m = inside.iter().map(|&i| g.rgb[i][0] as f64).sum::<f64>() / inside.len() as f64;
        inside
            .iter()
            .map(|&i| (g.rgb[i][0] as f64 - m).powi(2))
            .sum::<f64>()
    };
    assert!(var(&frosted) < 0.5 * var(&clear));
}

#[test]
fn a_mask_over_the_whole_image_is_a_clear_error() {
    let image = Image::from_fn(40, 30, |_, _| [0.5, 0.5, 0.5, 1.0]);
    let mask = Plane::filled(40, 30, 1.0);
    let e = reconstruct(
        &image,
        &mask,
        Rect::new(0, 0, 40, 32),
        8,
        1,
        &Control::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("nothing to rebuild"), "{e}");
}
