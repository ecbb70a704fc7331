//! The plausibility measures (issue 11), on planes over the photo, inside the visible shadow.
//!
//! Definitions: the caustic `C` is the traced image's luminance blurred by a Gaussian of
//! σ = 1.5 px, less its median inside the shadow, floored at 0; the added light `A` is the
//! output's luminance less the input's, floored at 0, inside the shadow.
//! - concentration: the share of the light in the brightest 5 % of the shadow's pixels;
//! - r: Pearson's correlation of `A` and `C` over the shadow's pixels;
//! - offset: the distance between the brightest pixels of `A` and `C`, over the shadow's
//!   bounding-box diagonal;
//! - silhouette: the share of all added light within 3 % of the map frame's size of the
//!   object's outline as the projection carries it onto the quad (the outline artefact);
//! - edge share: the share of a light within 2 px of the shadow's edge, which tells a
//!   scene whose shadow holds no caustic to measure.
//!
//! The traced caustic's own silhouette share (of `C` inside the shadow) is the reference for
//! the silhouette: where the real caustic hugs the base, the outline band can hold much of
//! it, and light put where it belongs counts there too.

use caustics::edit::EditParams;
use caustics::pipeline::frame_geometry;
use caustics::projection::{Homography, Quad};
use caustics::raster::{Image, Plane};
use caustics::Result;

/// A separable Gaussian of σ pixels (radius 3σ), edges clamped.
pub fn gaussian(p: &Plane, sigma: f64) -> Plane {
    let r = (3.0 * sigma).ceil() as i64;
    let k: Vec<f64> = (-r..=r)
        .map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp())
        .collect();
    let s: f64 = k.iter().sum();
    let k: Vec<f32> = k.iter().map(|v| (v / s) as f32).collect();
    let (w, h) = (p.width as i64, p.height as i64);
    let mut tmp = Plane::new(p.width, p.height);
    for y in 0..h {
        for x in 0..w {
            let mut a = 0.0;
            for (i, kv) in k.iter().enumerate() {
                let xx = (x + i as i64 - r).clamp(0, w - 1);
                a += kv * p.get(xx as usize, y as usize);
            }
            tmp.set(x as usize, y as usize, a);
        }
    }
    let mut out = Plane::new(p.width, p.height);
    for y in 0..h {
        for x in 0..w {
            let mut a = 0.0;
            for (i, kv) in k.iter().enumerate() {
                let yy = (y + i as i64 - r).clamp(0, h - 1);
                a += kv * tmp.get(x as usize, yy as usize);
            }
            out.set(x as usize, y as usize, a);
        }
    }
    out
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let k = v.len() / 2;
    v.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
    v[k]
}

/// How near the shadow's edge light must lie to count as on it, pixels ([`edge_share`]).
pub const EDGE_PX: i64 = 2;

/// The share of `light`'s sum inside `shadow` that lies within [`EDGE_PX`] of the shadow's
/// edge (of a pixel outside it, or of the image's border). A traced scene whose caustic is
/// mostly there has no caustic to measure in its shadow: what it shows is the glass's
/// shadow, lighter or narrower than the opaque object's, spilling over the edge of the
/// shadow found on the opaque render, and r and the offset then follow that edge.
pub fn edge_share(light: &Plane, shadow: &Plane) -> f64 {
    let (w, h) = (shadow.width as i64, shadow.height as i64);
    let inside = |x: i64, y: i64| {
        x >= 0 && y >= 0 && x < w && y < h && shadow.data[(y * w + x) as usize] > 0.5
    };
    let (mut edge, mut all) = (0.0f64, 0.0f64);
    for y in 0..h {
        for x in 0..w {
            if !inside(x, y) {
                continue;
            }
            let v = light.data[(y * w + x) as usize].max(0.0) as f64;
            all += v;
            let r = EDGE_PX;
            let near = (-r..=r)
                .any(|dy| (-r..=r).any(|dx| dx * dx + dy * dy <= r * r && !inside(x + dx, y + dy)));
            if near {
                edge += v;
            }
        }
    }
    if all > 0.0 {
        edge / all
    } else {
        0.0
    }
}

/// The traced caustics' [`edge_share`] past which a scene is flagged as measuring its
/// shadow's edge. Of the scenes rendered for this work up to 2026-12-24, two pass it: a
/// sphere lit from the camera's side (0.69: its caustic falls behind it) and a torus whose
/// visible shadow is a sliver beside its base (0.60); the next are a bowl whose shadow
/// hides mostly behind it (0.42), another sphere lit from the camera's side (0.40) and a
/// torus whose quad was a strip along the horizon (0.37).
pub const EDGE_FLAG: f64 = 0.5;

/// Whether `shadow` reaches the object's base by `render_reference.py`'s rule (this
/// repository's copy, which takes the shadow that does): some of it lies within the ellipse
/// round the mask's lowest row, at its mean column, as wide either way as the mask is tall
/// and two thirds as high. A shadow that does not is something else taken for it: the
/// original script took the largest dark floor region anywhere, and for a light on the
/// camera's side that was the far floor, dimmed by the light's distance, along the horizon;
/// such a scene's quad and figures measure nothing. An empty mask or shadow does not reach.
pub fn shadow_reaches_base(mask: &Plane, shadow: &Plane) -> bool {
    let w = mask.width;
    let (mut n, mut sx, mut y0, mut y1) = (0usize, 0.0f64, usize::MAX, 0usize);
    for (k, &v) in mask.data.iter().enumerate() {
        if v > 0.5 {
            n += 1;
            sx += (k % w) as f64;
            y0 = y0.min(k / w);
            y1 = y1.max(k / w);
        }
    }
    if n == 0 {
        return false;
    }
    let (cx, reach) = (sx / n as f64, (y1 - y0) as f64);
    shadow.data.iter().enumerate().any(|(k, &v)| {
        let (x, y) = ((k % w) as f64, (k / w) as f64);
        v > 0.5 && (x - cx).hypot((y - y1 as f64) * 1.5) < reach
    })
}

/// The caustic `C` of the definitions: blurred, less its median in the shadow, floored.
pub fn traced_caustic(caustic: &Plane, shadow: &Plane) -> Plane {
    let g = gaussian(caustic, 1.5);
    let inside: Vec<f64> = (0..g.data.len())
        .filter(|&k| shadow.data[k] > 0.5)
        .map(|k| g.data[k] as f64)
        .collect();
    let m = median(inside) as f32;
    Plane {
        data: g.data.iter().map(|v| (v - m).max(0.0)).collect(),
        ..g
    }
}

/// The added light `A`: output luminance less input luminance, floored at 0.
pub fn added_light(input: &Image, output: &Image) -> Plane {
    Plane {
        width: input.width,
        height: input.height,
        data: input
            .pixels
            .iter()
            .zip(&output.pixels)
            .map(|(a, b)| {
                let la = caustics::raster::luminance([a[0], a[1], a[2]]);
                let lb = caustics::raster::luminance([b[0], b[1], b[2]]);
                (lb - la).max(0.0)
            })
            .collect(),
    }
}

/// Concentration: the share of `v`'s sum in the brightest 5 % of the shadow's pixels.
pub fn concentration(v: &Plane, shadow: &Plane) -> f64 {
    let mut inside: Vec<f64> = (0..v.data.len())
        .filter(|&k| shadow.data[k] > 0.5)
        .map(|k| v.data[k] as f64)
        .collect();
    let total: f64 = inside.iter().sum();
    if total <= 0.0 {
        return 0.0;
    }
    inside.sort_by(|a, b| b.total_cmp(a));
    let n = ((inside.len() as f64 * 0.05).ceil() as usize).max(1);
    inside[..n].iter().sum::<f64>() / total
}

/// Pearson's r of `a` and `b` over the shadow's pixels (0 when either is constant).
pub fn pearson(a: &Plane, b: &Plane, shadow: &Plane) -> f64 {
    let idx: Vec<usize> = (0..a.data.len())
        .filter(|&k| shadow.data[k] > 0.5)
        .collect();
    let n = idx.len() as f64;
    if n < 2.0 {
        return 0.0;
    }
    let ma = idx.iter().map(|&k| a.data[k] as f64).sum::<f64>() / n;
    let mb = idx.iter().map(|&k| b.data[k] as f64).sum::<f64>() / n;
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for &k in &idx {
        let (da, db) = (a.data[k] as f64 - ma, b.data[k] as f64 - mb);
        sab += da * db;
        saa += da * da;
        sbb += db * db;
    }
    if saa <= 0.0 || sbb <= 0.0 {
        0.0
    } else {
        sab / (saa * sbb).sqrt()
    }
}

/// The distance between the brightest shadow pixels of `a` and `b`, over the diagonal of the
/// shadow's bounding box.
pub fn peak_offset(a: &Plane, b: &Plane, shadow: &Plane) -> f64 {
    let argmax = |p: &Plane| {
        (0..p.data.len())
            .filter(|&k| shadow.data[k] > 0.5)
            .max_by(|&i, &j| p.data[i].total_cmp(&p.data[j]))
    };
    let Some(bbox) = caustics::raster::bounding_box(shadow, 0.5) else {
        return f64::NAN;
    };
    let (Some(i), Some(j)) = (argmax(a), argmax(b)) else {
        return f64::NAN;
    };
    let w = a.width;
    let (dx, dy) = (
        (i % w) as f64 - (j % w) as f64,
        (i / w) as f64 - (j / w) as f64,
    );
    let diag = ((bbox.width * bbox.width + bbox.height * bbox.height) as f64).sqrt();
    (dx * dx + dy * dy).sqrt() / diag.max(1.0)
}

/// The share of `added` within 3 % of the frame's size of the object's outline carried by
/// the projection onto `quad`.
pub fn silhouette_share(
    added: &Plane,
    mask: &Plane,
    quad: &Quad,
    params: &EditParams,
) -> Result<f64> {
    let geom = frame_geometry(mask, params, 1)?;
    let f = geom.frame;
    let band = 0.03 * f.width.max(f.height) as f64;
    // The outline: mask pixels with a neighbour outside, in frame coordinates.
    let inside = |x: i64, y: i64| {
        x >= 0
            && y >= 0
            && (x as usize) < mask.width
            && (y as usize) < mask.height
            && mask.get(x as usize, y as usize) > 0.5
    };
    let mut outline = Vec::new();
    for y in f.y..f.y + f.height as i64 {
        for x in f.x..f.x + f.width as i64 {
            if inside(x, y)
                && !(inside(x - 1, y) && inside(x + 1, y) && inside(x, y - 1) && inside(x, y + 1))
            {
                outline.push(((x - f.x) as f64 + 0.5, (y - f.y) as f64 + 0.5));
            }
        }
    }
    // Distance to the outline on a grid of the frame (cells of a quarter band).
    let cell = (band / 4.0).max(1.0);
    let (gw, gh) = (
        (f.width as f64 / cell).ceil() as usize,
        (f.height as f64 / cell).ceil() as usize,
    );
    let mut near = vec![false; gw * gh];
    let reach = (band / cell).ceil() as i64 + 1;
    for &(x, y) in &outline {
        let (ci, cj) = ((x / cell) as i64, (y / cell) as i64);
        for dj in -reach..=reach {
            for di in -reach..=reach {
                let (i, j) = (ci + di, cj + dj);
                if i < 0 || j < 0 || i as usize >= gw || j as usize >= gh {
                    continue;
                }
                let (px, py) = ((i as f64 + 0.5) * cell, (j as f64 + 0.5) * cell);
                if ((px - x).powi(2) + (py - y).powi(2)).sqrt() <= band {
                    near[j as usize * gw + i as usize] = true;
                }
            }
        }
    }
    let inv = Homography::unit_square_to(quad)?.inverse();
    let (mut on, mut total) = (0.0, 0.0);
    for y in 0..added.height {
        for x in 0..added.width {
            let a = added.get(x, y) as f64;
            if a <= 0.0 {
                continue;
            }
            total += a;
            let Some((u, v)) = inv.apply(x as f64 + 0.5, y as f64 + 0.5) else {
                continue;
            };
            if !(0.0..=1.0).contains(&u) || !(0.0..=1.0).contains(&v) {
                continue;
            }
            let (i, j) = (
                ((u * f.width as f64) / cell) as usize,
                ((v * f.height as f64) / cell) as usize,
            );
            if i < gw && j < gh && near[j * gw + i] {
                on += a;
            }
        }
    }
    Ok(if total > 0.0 { on / total } else { 0.0 })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shadow(w: usize, h: usize) -> Plane {
        Plane::filled(w, h, 1.0)
    }

    #[test]
    fn concentration_of_a_point_is_1_and_of_a_flat_light_is_the_top_share() {
        let s = shadow(20, 10);
        let mut p = Plane::new(20, 10);
        p.set(3, 4, 2.0);
        assert!((concentration(&p, &s) - 1.0).abs() < 1e-12);
        let flat = Plane::filled(20, 10, 0.3);
        // 5 % of 200 pixels: 10 of them hold 10/200 of the light.
        assert!((concentration(&flat, &s) - 0.05).abs() < 1e-9);
        // Light outside the shadow does not count.
        let mut half = Plane::new(20, 10);
        for x in 0..10 {
            half.set(x, 0, 1.0);
        }
        assert_eq!(concentration(&p, &half), 0.0);
    }

    #[test]
    fn pearson_and_peak_offset_have_their_known_values() {
        let s = shadow(30, 20);
        let a = Plane::from_fn(30, 20, |x, y| (x + 2 * y) as f32);
        let neg = Plane::from_fn(30, 20, |x, y| -((x + 2 * y) as f32));
        assert!((pearson(&a, &a, &s) - 1.0).abs() < 1e-9);
        assert!((pearson(&a, &neg, &s) + 1.0).abs() < 1e-9);
        assert_eq!(pearson(&a, &Plane::filled(30, 20, 1.0), &s), 0.0);
        let mut p = Plane::new(30, 20);
        p.set(5, 5, 1.0);
        let mut q = Plane::new(30, 20);
        q.set(8, 9, 1.0);
        assert_eq!(peak_offset(&p, &p, &s), 0.0);
        let diag = (30.0f64 * 30.0 + 20.0 * 20.0).sqrt();
        assert!((peak_offset(&p, &q, &s) - 5.0 / diag).abs() < 1e-12);
    }

    #[test]
    fn the_edge_share_counts_the_light_within_two_pixels_of_the_shadows_edge() {
        // A 20 × 20 shadow in a 40 × 40 image: light on its rim, one pixel in (2 px from
        // the first pixel outside), and at its heart.
        let s = Plane::from_fn(40, 40, |x, y| {
            ((10..30).contains(&x) && (10..30).contains(&y)) as u8 as f32
        });
        let mut l = Plane::new(40, 40);
        l.set(10, 20, 1.0);
        l.set(11, 20, 1.0);
        l.set(20, 20, 2.0);
        // Outside the shadow: not counted at all.
        l.set(5, 5, 100.0);
        assert!((edge_share(&l, &s) - 0.5).abs() < 1e-12);
        // Two pixels in (3 px from outside): not on the edge.
        l.set(12, 20, 4.0);
        assert!((edge_share(&l, &s) - 2.0 / 8.0).abs() < 1e-12);
        // A shadow at the image's border: the border is an edge.
        let mut corner = Plane::new(40, 40);
        corner.set(0, 0, 1.0);
        assert_eq!(edge_share(&corner, &Plane::filled(40, 40, 1.0)), 1.0);
        assert_eq!(edge_share(&Plane::new(40, 40), &s), 0.0);
    }

    #[test]
    fn a_shadow_along_the_horizon_does_not_reach_the_objects_base() {
        // A disc 40 px tall whose lowest row is y = 100, on a 200 × 160 image.
        let mask = Plane::from_fn(200, 160, |x, y| {
            ((x as f64 - 100.0).hypot(y as f64 - 80.0) <= 20.0) as u8 as f32
        });
        let band = |y0: usize, y1: usize, x0: usize, x1: usize| {
            Plane::from_fn(200, 160, |x, y| {
                (y >= y0 && y < y1 && x >= x0 && x < x1) as u8 as f32
            })
        };
        // Beside the base, to its right: it reaches.
        assert!(shadow_reaches_base(&mask, &band(90, 110, 115, 180)));
        // A strip along the top of the image, 60 rows above the base: it does not.
        assert!(!shadow_reaches_base(&mask, &band(10, 40, 0, 200)));
        // The ellipse's edge: 39 px to the right of the base's column reaches, 41 does not;
        // 25 rows below the base is 37.5 of the ellipse's 40, 27 rows 40.5.
        assert!(shadow_reaches_base(&mask, &band(100, 101, 139, 140)));
        assert!(!shadow_reaches_base(&mask, &band(100, 101, 141, 142)));
        assert!(shadow_reaches_base(&mask, &band(125, 126, 100, 101)));
        assert!(!shadow_reaches_base(&mask, &band(127, 128, 100, 101)));
        assert!(!shadow_reaches_base(
            &Plane::new(200, 160),
            &band(90, 110, 115, 180)
        ));
    }

    #[test]
    fn the_traced_caustic_is_floored_above_its_shadow_median() {
        let s = shadow(40, 40);
        let mut c = Plane::filled(40, 40, 0.5);
        c.set(20, 20, 100.0);
        let t = traced_caustic(&c, &s);
        assert!(t.get(0, 0).abs() < 1e-6);
        assert!(t.get(20, 20) > 5.0);
        assert!(t.data.iter().all(|v| *v >= 0.0));
    }

    #[test]
    fn the_silhouette_share_is_1_on_the_carried_outline_and_0_far_from_it() {
        // A square object; the quad is the frame itself, so the projection is the identity.
        let (w, h) = (200, 200);
        let mask = Plane::from_fn(w, h, |x, y| {
            ((60..140).contains(&x) && (60..140).contains(&y)) as u8 as f32
        });
        let mut params = EditParams::default();
        params.frame.margin = 0.25;
        let g = frame_geometry(&mask, &params, 1).unwrap().frame;
        let (x0, y0) = (g.x as f64, g.y as f64);
        let (x1, y1) = (x0 + g.width as f64, y0 + g.height as f64);
        let quad = [[x0, y0], [x1, y0], [x1, y1], [x0, y1]];
        let mut on = Plane::new(w, h);
        for y in 60..140 {
            on.set(60, y, 1.0);
        }
        assert!((silhouette_share(&on, &mask, &quad, &params).unwrap() - 1.0).abs() < 1e-9);
        let mut off = Plane::new(w, h);
        off.set(100, 100, 1.0);
        assert_eq!(silhouette_share(&off, &mask, &quad, &params).unwrap(), 0.0);
    }
}
