//! `caustics bench --glass`: the glass stage against path-traced glass (assets/references).
//!
//! Per scene, inside the object's mask (coverage > 0.5), each of three images against the
//! traced `TAG_glass.exr` (the same scene with the object glass, IOR 1.5, no caustic):
//! - **ours**: the opaque photo through the glass stage (defaults, depth from the photo);
//! - **background**: the photo with only what the object hides rebuilt;
//! - **opaque**: the photo as it is.
//!
//! Measures, on linear light: SSIM of the luminance (Gaussian window σ = 1.5 px, the
//! constants `(0.01 W)²` and `(0.03 W)²` with `W` the photo's white, its 99.5th luminance
//! percentile), the mean absolute error of the luminance, and the colour error (the mean
//! absolute error over R, G and B), the last two over `W` so scenes of any exposure compare.

use super::metrics::gaussian;
use super::plausibility::{load_references, Reference};
use caustics::control::Control;
use caustics::edit::EditParams;
use caustics::lens::Mode;
use caustics::pipeline::{Inputs, Pipeline, RunStats};
use caustics::raster::{Image, Plane};
use caustics::{io, Error, Result};
use std::path::Path;
use std::sync::Arc;

/// The three measures of one image against the traced glass.
#[derive(Clone, Copy, Debug, Default)]
pub struct Score {
    pub ssim: f64,
    pub mae: f64,
    pub colour: f64,
}

/// The photo's white: its 99.5th luminance percentile.
pub fn white(img: &Image) -> f64 {
    let mut v: Vec<f32> = img.luminance().data;
    v.sort_by(|a, b| a.total_cmp(b));
    (v[((v.len() as f64 * 0.995) as usize).min(v.len() - 1)] as f64).max(1e-6)
}

/// SSIM, luminance MAE and colour MAE of `a` against `b` over the pixels where `mask > 0.5`.
pub fn score(a: &Image, b: &Image, mask: &Plane, white: f64) -> Score {
    let (la, lb) = (a.luminance(), b.luminance());
    let prod = |p: &Plane, q: &Plane| Plane {
        data: p.data.iter().zip(&q.data).map(|(x, y)| x * y).collect(),
        ..*p
    };
    let (ma, mb) = (gaussian(&la, 1.5), gaussian(&lb, 1.5));
    let (saa, sbb, sab) = (
        gaussian(&prod(&la, &la), 1.5),
        gaussian(&prod(&lb, &lb), 1.5),
        gaussian(&prod(&la, &lb), 1.5),
    );
    let c1 = (0.01 * white).powi(2);
    let c2 = (0.03 * white).powi(2);
    let mut s = Score::default();
    let mut n = 0usize;
    for i in 0..mask.data.len() {
        if mask.data[i] <= 0.5 {
            continue;
        }
        let (mx, my) = (ma.data[i] as f64, mb.data[i] as f64);
        let vx = (saa.data[i] as f64 - mx * mx).max(0.0);
        let vy = (sbb.data[i] as f64 - my * my).max(0.0);
        let cxy = sab.data[i] as f64 - mx * my;
        s.ssim +=
            ((2.0 * mx * my + c1) * (2.0 * cxy + c2)) / ((mx * mx + my * my + c1) * (vx + vy + c2));
        s.mae += (la.data[i] - lb.data[i]).abs() as f64;
        let (pa, pb) = (a.pixels[i], b.pixels[i]);
        s.colour += (0..3).map(|c| (pa[c] - pb[c]).abs() as f64).sum::<f64>() / 3.0;
        n += 1;
    }
    let k = n.max(1) as f64;
    Score {
        ssim: s.ssim / k,
        mae: s.mae / k / white,
        colour: s.colour / k / white,
    }
}

/// The edit the bench measures: the defaults with the glass on.
pub fn glass_params() -> EditParams {
    let mut p = EditParams {
        mode: Mode::Paper,
        ..EditParams::default()
    };
    p.glass.enabled = true;
    p
}

/// Ours, the background alone, and the scene's traced glass.
pub fn render(r: &Reference, dir: &Path, params: &EditParams) -> Result<(Image, Image, Image)> {
    let (traced, _) = io::load_image(&dir.join(format!("{}_glass.exr", r.tag)))?;
    let inputs = Inputs::new(Arc::new(r.photo.clone()), None, Arc::new(r.mask.clone()))?;
    let mut pipe = Pipeline::new();
    let ctl = Control::default();
    let maps = pipe.maps(&inputs, params, 1, &ctl)?;
    let g = pipe
        .glass(&inputs, params, &maps, &mut RunStats::default(), &ctl)?
        .ok_or_else(|| Error::param("glass.enabled", false, "the bench needs the glass on"))?;
    Ok((g.pasted(&inputs)?, g.background_image(&inputs)?, traced))
}

/// `TAG_glass.png`: opaque, traced glass, the background alone, ours, cropped around the object, tone-mapped alike.
fn write_picture(dir: &Path, r: &Reference, imgs: [&Image; 4], white: f64) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::Io {
        path: dir.to_path_buf(),
        source: e,
    })?;
    let (w, h) = r.photo.size();
    let b = caustics::raster::bounding_box(&r.mask, 0.5).unwrap_or(caustics::Rect::new(0, 0, w, h));
    let m = (b.width.max(b.height) / 5) as i64;
    let side = b.width.max(b.height) + 2 * m as usize;
    let (cx, cy) = (b.x + b.width as i64 / 2, b.y + b.height as i64 / 2);
    let (x0, y0) = (cx - side as i64 / 2, cy - side as i64 / 2);
    let n = imgs.len();
    let mut row = Image::new(side * n, side);
    for (k, img) in imgs.iter().enumerate() {
        for y in 0..side {
            for x in 0..side {
                let (ix, iy) = (x0 + x as i64, y0 + y as i64);
                let p = if ix >= 0 && iy >= 0 && (ix as usize) < w && (iy as usize) < h {
                    img.get(ix as usize, iy as usize)
                } else {
                    [0.0, 0.0, 0.0, 1.0]
                };
                let wf = white as f32;
                row.pixels[y * side * n + k * side + x] = [
                    (p[0] / wf).min(1.0),
                    (p[1] / wf).min(1.0),
                    (p[2] / wf).min(1.0),
                    1.0,
                ];
            }
        }
    }
    // Each panel reduced to at most PANEL pixels a side (whole box factors), 8-bit: small
    // files for the README.
    const PANEL: usize = 160;
    let f = side.div_ceil(PANEL);
    let (rw, rh) = (row.width / f, row.height / f);
    let small = Image::from_fn(rw, rh, |x, y| {
        let mut s = [0f32; 4];
        for dy in 0..f {
            for dx in 0..f {
                let p = row.get(x * f + dx, y * f + dy);
                for c in 0..4 {
                    s[c] += p[c] / (f * f) as f32;
                }
            }
        }
        s
    });
    io::save_image(
        &dir.join(format!("{}_glass.png", r.tag)),
        &small,
        &io::ExportOptions {
            bits: Some(8),
            ..io::ExportOptions::default()
        },
    )
}

/// Runs the glass table over `dir`, writing pictures to `images` when given.
pub fn run(dir: &Path, images: Option<&Path>) -> Result<()> {
    run_with(dir, images, &glass_params())
}

/// [`run`] with the edit's parameters given.
pub fn run_with(dir: &Path, images: Option<&Path>, params: &EditParams) -> Result<()> {
    let refs = load_references(dir)?;
    println!(
        "\n## The glass stage against path-traced glass ({} scenes in {})\n",
        refs.len(),
        dir.display()
    );
    println!("inside the object's mask; SSIM of linear luminance (higher is closer), MAE of luminance and of R, G, B over the photo's white (lower is closer)\n");
    println!("| scene | split | SSIM ours | background | opaque | MAE ours | background | opaque | colour ours | background | opaque | closest |");
    println!("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|");
    let mut sums: std::collections::BTreeMap<String, ([Score; 3], usize, usize)> =
        Default::default();
    for r in &refs {
        let (ours, bg, traced) = render(r, dir, params)?;
        let wt = white(&r.photo);
        let s = [
            score(&ours, &traced, &r.mask, wt),
            score(&bg, &traced, &r.mask, wt),
            score(&r.photo, &traced, &r.mask, wt),
        ];
        let closest = s[0].ssim > s[1].ssim.max(s[2].ssim) && s[0].mae < s[1].mae.min(s[2].mae);
        println!(
            "| {} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {} |",
            r.tag,
            r.split,
            s[0].ssim,
            s[1].ssim,
            s[2].ssim,
            s[0].mae,
            s[1].mae,
            s[2].mae,
            s[0].colour,
            s[1].colour,
            s[2].colour,
            if closest { "ours" } else { "no" }
        );
        let e = sums.entry(r.split.clone()).or_default();
        for (sum, s) in e.0.iter_mut().zip(&s) {
            sum.ssim += s.ssim;
            sum.mae += s.mae;
            sum.colour += s.colour;
        }
        e.1 += 1;
        e.2 += closest as usize;
        if let Some(d) = images {
            write_picture(d, r, [&r.photo, &traced, &bg, &ours], wt)?;
        }
    }
    println!("\n| split | scenes | SSIM ours | background | opaque | MAE ours | background | opaque | colour ours | background | opaque | ours closest (SSIM and MAE) |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for (split, (s, n, ok)) in sums.iter().rev() {
        let k = *n as f64;
        println!(
            "| {split} | {n} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {ok} of {n} |",
            s[0].ssim / k,
            s[1].ssim / k,
            s[2].ssim / k,
            s[0].mae / k,
            s[1].mae / k,
            s[2].mae / k,
            s[0].colour / k,
            s[1].colour / k,
            s[2].colour / k,
        );
    }
    Ok(())
}

/// The glass's cost on `scene` (the opaque photo made glass, the edit's two maps): the
/// export with its stage times, then in a warm preview pipe of `factor` the time from a
/// change of each glass control to the glass image (maps and glass stages; the GPU
/// composite after it is not counted).
pub fn speed_table(scene: &super::scenes::Scene, factor: usize) -> Result<f64> {
    // The glass is made from the opaque photo: the depth source where the scene has one.
    let photo = scene
        .inputs
        .depth_source
        .clone()
        .unwrap_or_else(|| scene.inputs.image.clone());
    let inputs = Inputs::new(photo, None, scene.inputs.mask.clone())?;
    let mut params = scene.params.clone();
    params.glass.enabled = true;
    let ctl = Control::default();
    let t = std::time::Instant::now();
    let r = Pipeline::new().render(&inputs, &params, &ctl)?;
    let total = super::ms(t.elapsed());
    println!(
        "\n### {}: glass export (full resolution, two maps)\n",
        scene.name
    );
    println!("| stage | time (ms) |\n|---|---:|");
    for (name, d) in &r.maps.stats.computed {
        println!("| {name} | {:.1} |", super::ms(*d));
    }
    println!("| **export total with glass** (wall) | {total:.1} |");
    drop(r);
    println!(
        "\n### {}: glass controls in the preview (1/{factor}, warm caches)\n",
        scene.name
    );
    println!("| edit | time (ms) | stages run |\n|---|---:|---|");
    let mut pipe = Pipeline::new();
    let preview = |pipe: &mut Pipeline, p: &EditParams| -> Result<(f64, Vec<String>)> {
        let t = std::time::Instant::now();
        let mut maps = pipe.maps(&inputs, p, factor, &ctl)?;
        let mut stats = std::mem::take(&mut maps.stats);
        pipe.glass(&inputs, p, &maps, &mut stats, &ctl)?;
        Ok((
            super::ms(t.elapsed()),
            stats.computed.iter().map(|(n, _)| n.clone()).collect(),
        ))
    };
    let (first, _) = preview(&mut pipe, &params)?;
    println!("| first preview (background, depth, maps, glass) | {first:.1} | all |");
    type GlassEdit = (&'static str, fn(&mut EditParams));
    let edits: [GlassEdit; 5] = [
        ("index of refraction 1.5 → 1.3", |p| p.lens.ior = 1.3),
        ("glass tint → 0.8, 0.9, 1", |p| {
            p.glass.tint = Some([0.8, 0.9, 1.0])
        }),
        ("frost 0 → 0.5", |p| p.glass.frost = 0.5),
        ("highlights kept 1 → 0.5", |p| p.glass.highlights = 0.5),
        ("glass off → on (cached)", |p| p.glass.enabled = true),
    ];
    for (name, change) in edits {
        change(&mut params);
        let (ms, ran) = preview(&mut pipe, &params)?;
        println!("| {name} | {ms:.1} | {} |", ran.join(", "));
    }
    Ok(total)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_image_scores_perfectly_against_itself_and_worse_against_another() {
        let a = Image::from_fn(40, 30, |x, y| {
            let v = ((x * 7 + y * 3) % 11) as f32 / 11.0;
            [v, v * 0.8, v * 0.6, 1.0]
        });
        let mask = Plane::filled(40, 30, 1.0);
        let s = score(&a, &a, &mask, 1.0);
        assert!((s.ssim - 1.0).abs() < 1e-9 && s.mae == 0.0 && s.colour == 0.0);
        let b = Image::from_fn(40, 30, |_, _| [0.5, 0.4, 0.3, 1.0]);
        let t = score(&a, &b, &mask, 1.0);
        assert!(t.ssim < 0.5 && t.mae > 0.1 && t.colour > 0.1, "{t:?}");
    }
}
