//! `caustics bench --plausibility`: each mode's added light against particle-traced
//! caustics (assets/references), inside the visible shadow, by the measures of
//! [`super::metrics`]. The traced rows give the traced caustic's own concentration,
//! silhouette share and share on the shadow's edge.

use super::metrics::*;
use caustics::control::Control;
use caustics::edit::EditParams;
use caustics::lens::{LightSetting, Mode};
use caustics::pipeline::{Inputs, Pipeline};
use caustics::projection::Quad;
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

/// The scene's own light as the engine's hand-set light ([`LightSetting`], what
/// `caustics render --light` takes): the shadow's direction in the image under the
/// engine's camera ([`caustics::lens::CAMERA_TILT_DEG`]), and the elevation and distance
/// (in object heights) of the point light seen from the object's middle; `None` for a shape
/// of unknown height.
pub fn scene_light(r: &Reference) -> Option<LightSetting> {
    let h = shape_height(&r.shape)?;
    let (a, e) = (r.light.0.to_radians(), r.light.1.to_radians());
    // The shadow runs along (−sin A, cos A) on the floor (x right, depth away).
    let floor = a.cos().atan2(-a.sin());
    let sin_t = caustics::lens::CAMERA_TILT_DEG.to_radians().sin();
    let direction = (floor.sin() * sin_t)
        .atan2(floor.cos())
        .to_degrees()
        .rem_euclid(360.0);
    let (run, rise) = (5.0 * e.cos(), 5.0 * e.sin() - h / 2.0);
    Some(LightSetting {
        direction,
        elevation: rise.atan2(run).to_degrees(),
        distance: Some(run.hypot(rise) / h),
    })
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

/// `TAG.jpg`: the traced caustic, the paper's and the focused edit (and the focused edit
/// under the true light, with `--true-light`), tone-mapped alike; `TAG_heat.png`: C and
/// each edit's added light around the shadow, each to its own maximum.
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
/// the outline band falls (the share the measure gives light that is where it should be);
/// with its [`edge_share`].
pub fn traced_measures(r: &Reference) -> Result<(Measures, f64)> {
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
    let m = Measures {
        concentration: concentration(&c, &r.shadow),
        r: 1.0,
        offset: 0.0,
        silhouette: silhouette_share(&c, &r.mask, &r.quad, &p)?,
    };
    Ok((m, edge_share(&c, &r.shadow)))
}

/// Runs the plausibility table over `dir`, writing pictures to `images` when given.
pub fn run(dir: &Path, images: Option<&Path>, true_light: bool) -> Result<()> {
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
    let mut astray: Vec<String> = Vec::new();
    for r in &refs {
        let mut renders = Vec::new();
        let mut by_mode = Vec::new();
        let (traced, edge) = traced_measures(r)?;
        if edge > EDGE_FLAG {
            flagged.push((r.tag.clone(), edge));
        }
        // A shadow away from the base is not the object's: the scene's rows are printed
        // but not counted.
        let counted = shadow_reaches_base(&r.mask, &r.shadow);
        if !counted {
            astray.push(r.tag.clone());
        }
        println!(
            "| {} | {} | traced | {:.2} | 1 | 0 | {:.3} | on the shadow's edge: {edge:.2}{} |",
            r.tag,
            r.split,
            traced.concentration,
            traced.silhouette,
            if counted {
                ""
            } else {
                "; its shadow does not reach the base: not counted"
            }
        );
        let group = if is_revolution(&r.shape) {
            "revolution"
        } else {
            "complex"
        };
        let mut add = |mode: &'static str, m: &Measures| {
            if !counted {
                return;
            }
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
        // The focused look under the scene's own light, set by hand: what the lens gives
        // when the light's fit is taken out of it. Not counted in the targets.
        if let Some(set) = scene_light(r).filter(|_| true_light) {
            let mut p = EditParams::default();
            p.lens.light = Some(set);
            let (m, img, added, light) = measure(r, &p)?;
            // How well the true light's straight shadow covers the shadow found, under the
            // engine's camera, against the fitted light's.
            let iou = light
                .find("IoU ")
                .map_or("", |k| light[k..].split(';').next().unwrap_or(""));
            println!(
                "| {} | {} | true light | {:.2} | {:.2} | {:.3} | {:.3} | set by hand: \
                 --light {:.0},{:.0},{:.1}, {iou} |",
                r.tag,
                r.split,
                m.concentration,
                m.r,
                m.offset,
                m.silhouette,
                set.direction,
                set.elevation,
                set.distance.unwrap_or(f64::INFINITY)
            );
            add("true light", &m);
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
        if counted {
            let e = pass.entry(r.split.clone()).or_default();
            e.0 += ok as usize;
            e.1 += 1;
        }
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
    for tag in &astray {
        println!(
            "\n{tag}: its shadow mask does not reach the object's base (taken from elsewhere: \
             the far floor, dimmed by the light's distance, by the original script's rule), so \
             its quad and its figures measure nothing and are not counted: render it with \
             assets/references/render_reference.py"
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use caustics::pipeline::frame_geometry;

    #[test]
    fn the_light_seen_from_mid_height_is_lower_than_from_the_foot() {
        // Sphere (1.8 tall) under a light at 45° from the foot: 5 sin 45° − 0.9 over 5 cos 45°.
        let e = mid_height_elevation("sphere", 45.0).unwrap();
        assert!((e - 36.7).abs() < 0.1, "{e}");
        // The flatter the object, the nearer the foot's elevation.
        assert!(mid_height_elevation("torus", 45.0).unwrap() > 41.0);
        assert!(mid_height_elevation("knot", 45.0).is_none());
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
        let (hugging, _) = traced_measures(&scene(58)).unwrap();
        // The σ = 1.5 px blur spreads a little of it past the band.
        assert!(hugging.silhouette > 0.7, "{hugging:?}");
        let (away, _) = traced_measures(&scene(35)).unwrap();
        assert!(away.silhouette < 1e-9, "{away:?}");
        assert_eq!((away.r, away.offset), (1.0, 0.0));
    }

    #[test]
    fn the_scenes_own_light_is_the_point_light_seen_from_the_objects_middle() {
        let sphere = |az: f64| Reference {
            tag: "sphere".into(),
            light: (az, 45.0),
            shape: "sphere".into(),
            split: "tune".into(),
            photo: Image::new(1, 1),
            mask: Plane::new(1, 1),
            shadow: Plane::new(1, 1),
            quad: [[0.0; 2]; 4],
            caustic: Plane::new(1, 1),
        };
        // A light to the right throws the shadow to the left; one behind the camera, away.
        let right = scene_light(&sphere(90.0)).unwrap();
        assert!((right.direction - 180.0).abs() < 1e-9, "{right:?}");
        let behind = scene_light(&sphere(0.0)).unwrap();
        assert!((behind.direction - 90.0).abs() < 1e-9, "{behind:?}");
        // 5 units from the foot at 45°, seen from 0.9 up: 36.7°, 4.41 units = 2.45 heights.
        assert!((right.elevation - 36.7).abs() < 0.05, "{right:?}");
        assert!((right.distance.unwrap() - 2.45).abs() < 0.01, "{right:?}");
        // What the engine makes of it: the floor azimuth of the shadow, the same elevation.
        let tilt = caustics::lens::CAMERA_TILT_DEG.to_radians();
        let fit = right.to_fit(tilt);
        assert!((fit.azimuth - std::f64::consts::PI).abs() < 1e-9, "{fit:?}");
        let oblique = scene_light(&sphere(-130.0)).unwrap().to_fit(tilt);
        let floor = (-130f64)
            .to_radians()
            .cos()
            .atan2(130f64.to_radians().sin());
        let d = (oblique.azimuth - floor).rem_euclid(std::f64::consts::TAU);
        assert!(
            d.min(std::f64::consts::TAU - d) < 1e-9,
            "{oblique:?} against {floor}"
        );
        let knot = Reference {
            shape: "knot".into(),
            ..sphere(0.0)
        };
        assert!(scene_light(&knot).is_none());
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
