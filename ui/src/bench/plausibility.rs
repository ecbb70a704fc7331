//! `caustics bench --plausibility`: each mode's added light against particle-traced
//! caustics (assets/references), inside the visible shadow.
//!
//! Definitions (issue 11): the caustic `C` is the traced image's luminance blurred by a
//! Gaussian of σ = 1.5 px, less its median inside the shadow, floored at 0; the added light
//! `A` is the output's luminance less the input's, floored at 0, inside the shadow.
//! - concentration: the share of the light in the brightest 5 % of the shadow's pixels;
//! - r: Pearson's correlation of `A` and `C` over the shadow's pixels;
//! - offset: the distance between the brightest pixels of `A` and `C`, over the shadow's
//!   bounding-box diagonal;
//! - silhouette: the share of all added light within 3 % of the map frame's size of the
//!   object's outline as the projection carries it onto the quad (the outline artefact).
//!
//! The traced rows give `C`'s own concentration and silhouette share (of `C` inside the
//! shadow): where the real caustic hugs the base, the outline band can hold much of it, and
//! light put where it belongs counts there too.

use caustics::control::Control;
use caustics::edit::EditParams;
use caustics::lens::Mode;
use caustics::pipeline::{frame_geometry, Inputs, Pipeline};
use caustics::projection::{Homography, Quad};
use caustics::raster::{Image, Plane};
use caustics::{io, Error, Result};
use std::path::Path;
use std::sync::Arc;

/// One reference scene.
pub struct Reference {
    pub tag: String,
    /// The light's azimuth and elevation in the scene, degrees (README's convention).
    pub light: (f64, f64),
    pub shape: String,
    pub split: String,
    pub photo: Image,
    pub mask: Plane,
    pub shadow: Plane,
    pub quad: Quad,
    pub caustic: Plane,
}

/// The measures of one edit of one scene.
#[derive(Clone, Copy, Debug, Default)]
pub struct Measures {
    pub concentration: f64,
    pub r: f64,
    pub offset: f64,
    pub silhouette: f64,
}

/// Shapes of revolution (the targets' first group); the rest are "complex".
pub fn is_revolution(shape: &str) -> bool {
    matches!(
        shape,
        "sphere" | "egg" | "tumbler" | "bottle" | "bowl" | "vase" | "glass"
    )
}

/// The objects' heights in `render_reference.py`'s units (its meshes and shapes).
fn shape_height(shape: &str) -> Option<f64> {
    Some(match shape {
        "sphere" => 1.8,
        "egg" => 2.1,
        "tumbler" => 1.6,
        "bowl" => 1.0,
        "bottle" => 2.6,
        "torus" => 0.64,
        "cube" => 1.4,
        _ => return None,
    })
}

/// The elevation, degrees, of the reference scene's point light (5 units from the foot at
/// `foot_deg` above the floor) seen from the middle of `shape`'s height: the direction of
/// the light that reaches the object's middle.
pub fn mid_height_elevation(shape: &str, foot_deg: f64) -> Option<f64> {
    let half = shape_height(shape)? / 2.0;
    let e = foot_deg.to_radians();
    Some((5.0 * e.sin() - half).atan2(5.0 * e.cos()).to_degrees())
}

pub fn parse_quad(text: &str) -> Option<Quad> {
    let mut q = [[0.0; 2]; 4];
    let parts: Vec<&str> = text.split_whitespace().collect();
    if parts.len() != 4 {
        return None;
    }
    for (c, p) in q.iter_mut().zip(parts) {
        let (x, y) = p.split_once(',')?;
        *c = [x.trim().parse().ok()?, y.trim().parse().ok()?];
    }
    Some(q)
}

/// The scenes listed in `dir/scenes.txt`.
pub fn load_references(dir: &Path) -> Result<Vec<Reference>> {
    let list = dir.join("scenes.txt");
    let text = std::fs::read_to_string(&list).map_err(|e| Error::Io {
        path: list.clone(),
        source: e,
    })?;
    let mut out = Vec::new();
    for line in text.lines() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let f: Vec<&str> = line.split_whitespace().collect();
        if f.len() < 5 {
            continue;
        }
        let tag = format!("{}_az{}_el{}_{}", f[0], f[1], f[2], f[3]);
        let path = |k: &str| dir.join(format!("{tag}_{k}"));
        let (photo, _) = io::load_image(&path("opaque.exr"))?;
        let size = Some(photo.size());
        let mask = io::load_mask(&path("mask.png"), size)?;
        let shadow = io::load_mask(&path("shadow.png"), size)?;
        let (caustic, _) = io::load_image(&path("caustic.exr"))?;
        let qtext = std::fs::read_to_string(path("quad.txt")).map_err(|e| Error::Io {
            path: path("quad.txt"),
            source: e,
        })?;
        let quad = parse_quad(&qtext)
            .ok_or_else(|| Error::param("quad.txt", qtext.trim().to_string(), "x,y ×4"))?;
        let light = (
            f[1].parse().unwrap_or(f64::NAN),
            f[2].parse().unwrap_or(f64::NAN),
        );
        out.push(Reference {
            light,
            tag,
            shape: f[0].to_string(),
            split: f[4].to_string(),
            photo,
            mask,
            shadow,
            quad,
            caustic: caustic.luminance(),
        });
    }
    Ok(out)
}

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
/// shadow's edge. Of the 26 scenes rendered for this work, one passes it (a sphere lit from
/// the camera's side, 0.69: its caustic falls behind it); the next are a torus whose quad
/// was a strip along the horizon (0.37) and two whose caustics do hug their bases (0.23).
pub const EDGE_FLAG: f64 = 0.5;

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

/// Measures the edit `params` (its quad replaced by the scene's) on `r`; the output image
/// with the measures.
///
/// The scenes' light is a point 5 units from the object's foot (`render_reference.py`), so
/// the scene's elevation is the one seen from the foot; the rays that cast the shadow and
/// the caustic leave the light lower, and the parallel light the engine fits is to be
/// compared with the elevation seen from the object's mid-height
/// ([`mid_height_elevation`]).
pub fn measure(r: &Reference, params: &EditParams) -> Result<(Measures, Image, Plane, String)> {
    let mut p = params.clone();
    p.projection.quad = Some(r.quad);
    let inputs = Inputs::new(Arc::new(r.photo.clone()), None, Arc::new(r.mask.clone()))?;
    let out = Pipeline::new().render(&inputs, &p, &Control::default())?;
    let added = added_light(&r.photo, &out.image);
    let c = traced_caustic(&r.caustic, &r.shadow);
    let m = Measures {
        concentration: concentration(&added, &r.shadow),
        r: pearson(&added, &c, &r.shadow),
        offset: peak_offset(&added, &c, &r.shadow),
        silhouette: silhouette_share(&added, &r.mask, &r.quad, &p)?,
    };
    // The fitted light against the scene's: the shadow runs along (−sin A, cos A) on the
    // floor (x right, depth away from the camera).
    let light = match &out.maps.light {
        Some(l) => {
            let (a, e) = (r.light.0.to_radians(), r.light.1);
            let truth = (a.cos()).atan2(-a.sin()).to_degrees().rem_euclid(360.0);
            let fit = l.light.azimuth.to_degrees();
            let err = ((fit - truth + 540.0).rem_euclid(360.0) - 180.0).abs();
            let mid = match mid_height_elevation(&r.shape, e) {
                Some(m) => format!(", {m:.0}° at mid-height"),
                None => String::new(),
            };
            let dist = format!(", {}", l.light.distance_label());
            let truth_dist = shape_height(&r.shape)
                .map(|h| format!(" (true {:.1})", 5.0 / h))
                .unwrap_or_default();
            format!(
                "ψ {fit:.0}° (true {truth:.0}°, error {err:.0}°), E {:.0}° (true {e:.0}° at the \
                 foot{mid}){dist}{truth_dist}, IoU {:.2}; {}",
                l.light.elevation.to_degrees(),
                l.light.iou,
                l.body_label()
            )
        }
        None => String::new(),
    };
    Ok((m, out.image, added, light))
}

fn heat(p: &Plane, rect: caustics::Rect, shadow: &Plane) -> Vec<[f32; 4]> {
    let mut max = 0.0f32;
    for y in 0..rect.height {
        for x in 0..rect.width {
            let (xx, yy) = (rect.x as usize + x, rect.y as usize + y);
            if shadow.get(xx, yy) > 0.5 {
                max = max.max(p.get(xx, yy));
            }
        }
    }
    let mut out = Vec::with_capacity(rect.area());
    for y in 0..rect.height {
        for x in 0..rect.width {
            let (xx, yy) = (rect.x as usize + x, rect.y as usize + y);
            let v = if max > 0.0 {
                (p.get(xx, yy) / max).min(1.0)
            } else {
                0.0
            };
            let edge = shadow.get(xx, yy) > 0.5
                && [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)]
                    .iter()
                    .any(|(dx, dy)| shadow.get_or_zero(xx as i64 + dx, yy as i64 + dy) <= 0.5);
            out.push(if edge {
                [0.0, 0.25, 0.6, 1.0]
            } else {
                [v, v * v, v * v * v * 0.6, 1.0]
            });
        }
    }
    out
}

/// `TAG.jpg`: the traced caustic, the paper's and the focused edit, tone-mapped alike;
/// `TAG_heat.png`: C, A(paper), A(focused) around the shadow, each to its own maximum.
fn write_pictures(dir: &Path, r: &Reference, renders: &[(Image, Plane)]) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::Io {
        path: dir.to_path_buf(),
        source: e,
    })?;
    let lum = r.photo.luminance();
    let mut v: Vec<f64> = lum.data.iter().map(|&x| x as f64).collect();
    v.sort_by(|a, b| a.total_cmp(b));
    let white = v[(v.len() as f64 * 0.995) as usize].max(1e-6) as f32;
    let (w, h) = r.photo.size();
    let n = 1 + renders.len();
    let mut row = Image::new(w * n, h);
    let put = |row: &mut Image, k: usize, img: &Image| {
        for y in 0..h {
            for x in 0..w {
                let p = img.get(x, y);
                row.pixels[y * w * n + k * w + x] = [
                    (p[0] / white).min(1.0),
                    (p[1] / white).min(1.0),
                    (p[2] / white).min(1.0),
                    1.0,
                ];
            }
        }
    };
    // The traced glass scene's floor light, in the photo's exposure.
    let traced = Image::from_fn(w, h, |x, y| {
        let c = r.caustic.get(x, y);
        [c, c, c, 1.0]
    });
    put(&mut row, 0, &traced);
    for (k, (img, _)) in renders.iter().enumerate() {
        put(&mut row, k + 1, img);
    }
    io::save_image(
        &dir.join(format!("{}.jpg", r.tag)),
        &row,
        &io::ExportOptions::default(),
    )?;
    let bbox = caustics::raster::bounding_box(&r.shadow, 0.5)
        .unwrap_or(caustics::Rect::new(0, 0, w, h))
        .expand(8)
        .clip(w, h)
        .unwrap_or(caustics::Rect::new(0, 0, w, h));
    let c = traced_caustic(&r.caustic, &r.shadow);
    let mut planes = vec![heat(&c, bbox, &r.shadow)];
    for (_, a) in renders {
        planes.push(heat(a, bbox, &r.shadow));
    }
    let (bw, bh) = (bbox.width, bbox.height);
    let mut hm = Image::new(bw * planes.len(), bh);
    for (k, p) in planes.iter().enumerate() {
        for y in 0..bh {
            for x in 0..bw {
                hm.pixels[y * bw * planes.len() + k * bw + x] = p[y * bw + x];
            }
        }
    }
    let heat_opts = io::ExportOptions::default();
    io::save_image(&dir.join(format!("{}_heat.png", r.tag)), &hm, &heat_opts)?;
    Ok(())
}

/// The edits measured: the paper's eq. 1 and the focused default, each with defaults.
pub fn modes() -> Vec<(&'static str, EditParams)> {
    let paper = EditParams {
        mode: Mode::Paper,
        ..EditParams::default()
    };
    vec![("paper", paper), ("focused", EditParams::default())]
}

/// The traced caustic's own measures, against itself (r 1, offset 0): its concentration,
/// and its silhouette share, the part of the real light inside the shadow that lies where
/// the outline band falls (the share the measure gives light that is where it should be).
pub fn traced_measures(r: &Reference) -> Result<Measures> {
    let mut c = traced_caustic(&r.caustic, &r.shadow);
    for (v, s) in c.data.iter_mut().zip(&r.shadow.data) {
        if *s <= 0.5 {
            *v = 0.0;
        }
    }
    let mut p = EditParams {
        mode: Mode::Paper,
        ..EditParams::default()
    };
    p.projection.quad = Some(r.quad);
    Ok(Measures {
        concentration: concentration(&c, &r.shadow),
        r: 1.0,
        offset: 0.0,
        silhouette: silhouette_share(&c, &r.mask, &r.quad, &p)?,
    })
}

/// Runs the plausibility table over `dir`, writing pictures to `images` when given.
pub fn run(dir: &Path, images: Option<&Path>) -> Result<()> {
    let refs = load_references(dir)?;
    println!(
        "\n## Plausibility against particle-traced caustics ({} scenes in {})\n",
        refs.len(),
        dir.display()
    );
    println!("| scene | split | mode | concentration | r | offset | silhouette | light fitted |");
    println!("|---|---|---|---|---|---|---|---|");
    let modes = modes();
    // (split, group, mode) → sums
    let mut sums: std::collections::BTreeMap<
        (String, &'static str, &'static str),
        (Measures, usize),
    > = Default::default();
    let mut pass: std::collections::BTreeMap<String, (usize, usize)> = Default::default();
    let mut flagged: Vec<(String, f64)> = Vec::new();
    for r in &refs {
        let mut renders = Vec::new();
        let mut by_mode = Vec::new();
        let traced = traced_measures(r)?;
        let edge = edge_share(&traced_caustic(&r.caustic, &r.shadow), &r.shadow);
        if edge > EDGE_FLAG {
            flagged.push((r.tag.clone(), edge));
        }
        println!(
            "| {} | {} | traced | {:.2} | 1 | 0 | {:.3} | on the shadow's edge: {edge:.2} |",
            r.tag, r.split, traced.concentration, traced.silhouette
        );
        let group = if is_revolution(&r.shape) {
            "revolution"
        } else {
            "complex"
        };
        let mut add = |mode: &'static str, m: &Measures| {
            let e = sums.entry((r.split.clone(), group, mode)).or_default();
            e.0.concentration += m.concentration;
            e.0.r += m.r;
            e.0.offset += m.offset;
            e.0.silhouette += m.silhouette;
            e.1 += 1;
        };
        add("traced", &traced);
        for (name, p) in &modes {
            let (m, img, added, light) = measure(r, p)?;
            println!(
                "| {} | {} | {} | {:.2} | {:.2} | {:.3} | {:.3} | {light} |",
                r.tag, r.split, name, m.concentration, m.r, m.offset, m.silhouette
            );
            add(name, &m);
            by_mode.push(m);
            renders.push((img, added));
        }
        let (paper, focused) = (by_mode[0], by_mode[1]);
        let ok = if group == "revolution" {
            focused.concentration >= 0.6
                && focused.r >= 0.3
                && focused.offset <= 0.1
                && focused.silhouette < paper.silhouette
        } else {
            focused.concentration >= paper.concentration - 1e-9
                && focused.r >= paper.r - 1e-9
                && focused.offset <= paper.offset + 1e-9
        };
        let e = pass.entry(r.split.clone()).or_default();
        e.0 += ok as usize;
        e.1 += 1;
        if let Some(d) = images {
            write_pictures(d, r, &renders)?;
        }
    }
    println!("\n| split | shapes | mode | scenes | concentration | r | offset | silhouette |");
    println!("|---|---|---|---|---|---|---|---|");
    for ((split, group, mode), (m, n)) in &sums {
        let k = *n as f64;
        println!(
            "| {split} | {group} | {mode} | {n} | {:.2} | {:.2} | {:.3} | {:.3} |",
            m.concentration / k,
            m.r / k,
            m.offset / k,
            m.silhouette / k
        );
    }
    for (split, (ok, n)) in &pass {
        println!("\n{split}: the focused mode meets the issue's targets on {ok} of {n} scenes");
    }
    for (tag, e) in &flagged {
        println!(
            "\n{tag}: {:.0} % of the traced caustic in the shadow lies within {EDGE_PX} px of \
             its edge: the glass's own shadow spills over it, and this scene's r and offset \
             measure that edge, not a caustic",
            100.0 * e
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_light_seen_from_mid_height_is_lower_than_from_the_foot() {
        // Sphere (1.8 tall) under a light at 45° from the foot: 5 sin 45° − 0.9 over 5 cos 45°.
        let e = mid_height_elevation("sphere", 45.0).unwrap();
        assert!((e - 36.7).abs() < 0.1, "{e}");
        // The flatter the object, the nearer the foot's elevation.
        assert!(mid_height_elevation("torus", 45.0).unwrap() > 41.0);
        assert!(mid_height_elevation("knot", 45.0).is_none());
    }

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

    #[test]
    fn the_traced_caustics_own_share_counts_its_light_in_the_shadow_by_the_outline() {
        // The square object of the test above, its shadow a band to its left; the quad is
        // the default frame itself, so the projection is the identity.
        let (w, h) = (200, 200);
        let mask = Plane::from_fn(w, h, |x, y| {
            ((60..140).contains(&x) && (60..140).contains(&y)) as u8 as f32
        });
        let g = frame_geometry(&mask, &EditParams::default(), 1)
            .unwrap()
            .frame;
        let (x0, y0) = (g.x as f64, g.y as f64);
        let (x1, y1) = (x0 + g.width as f64, y0 + g.height as f64);
        let shadow = Plane::from_fn(w, h, |x, y| {
            ((30..60).contains(&x) && (60..140).contains(&y)) as u8 as f32
        });
        let scene = |spot_x: usize| {
            let mut caustic = Plane::new(w, h);
            for y in 90..110 {
                caustic.set(spot_x, y, 50.0);
            }
            // Lit floor outside the shadow: not the caustic.
            for y in 0..20 {
                caustic.set(100, y, 80.0);
            }
            Reference {
                tag: "square".into(),
                light: (0.0, 45.0),
                shape: "cube".into(),
                split: "tune".into(),
                photo: Image::new(w, h),
                mask: mask.clone(),
                shadow: shadow.clone(),
                quad: [[x0, y0], [x1, y0], [x1, y1], [x0, y1]],
                caustic,
            }
        };
        let hugging = traced_measures(&scene(58)).unwrap();
        // The σ = 1.5 px blur spreads a little of it past the band.
        assert!(hugging.silhouette > 0.7, "{hugging:?}");
        let away = traced_measures(&scene(35)).unwrap();
        assert!(away.silhouette < 1e-9, "{away:?}");
        assert_eq!((away.r, away.offset), (1.0, 0.0));
    }

    #[test]
    fn quads_parse_in_the_reference_format() {
        assert_eq!(
            parse_quad("1,2 3,4 5.5,6 7,8\n"),
            Some([[1.0, 2.0], [3.0, 4.0], [5.5, 6.0], [7.0, 8.0]])
        );
        assert_eq!(parse_quad("1,2 3,4"), None);
    }
}
