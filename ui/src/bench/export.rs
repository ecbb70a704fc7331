//! The export's stage table, the preview pipe against the exact export, and the
//! interactive edits on a warm pipeline.

use super::scenes::Scene;
use super::{inverse_fft_ms, ms};
use caustics::control::Control;
use caustics::pipeline::{self, MapsOutput, Pipeline, RenderOutput};
use caustics::projection::PlacedPlane;
use caustics::raster::{Image, Rect};
use caustics::{io, symmetry, Result};
use std::sync::Arc;
use std::time::Instant;

/// Stage times of an export, and each map against its FFT floor.
pub(super) fn stage_table(scene: &Scene) -> Result<(RenderOutput, f64)> {
    let t = Instant::now();
    let r = Pipeline::new().render(&scene.inputs, &scene.params, &Control::default())?;
    let total = ms(t.elapsed());
    let g = r.maps.geometry;
    let filter = pipeline::filter_in_pixels(&scene.params, g.object_size);
    let d_max = scene
        .params
        .enabled_maps()
        .map(|(_, m)| m.d)
        .max()
        .unwrap_or(1);
    let pad = pipeline::export_padding(&scene.params.frame, &filter, d_max, g.size());
    let side = |pad: usize| {
        (
            symmetry::padded_side(g.frame.width, pad),
            symmetry::padded_side(g.frame.height, pad),
        )
    };
    let (fw, fh) = side(pad.per_scale[0]);
    let (cw, ch) = side(pad.largest());
    let inv = inverse_fft_ms(fw, fh, 3);
    println!("\n### {}: export stages (full resolution)\n", scene.name);
    println!(
        "object {}×{} px, map frame {}×{}, padded FFT frames {fw}×{fh} (the full-size scales) \
         to {cw}×{ch} (the largest scale; the exact padding per scale, for d = {d_max}), θ* = \
         {}°; FFT floor: d·n inverse FFTs of the first",
        g.bbox.width, g.bbox.height, g.frame.width, g.frame.height, r.maps.theta
    );
    println!("\n| stage | time (ms) | FFT floor (ms) | ratio |\n|---|---:|---:|---:|");
    for (name, d) in &r.maps.stats.computed {
        let floor = match name.as_str() {
            "map1" => Some(scene.params.maps[0].d),
            "map2" => Some(scene.params.maps[1].d),
            _ => None,
        }
        .map(|d| (d * filter.nscale) as f64 * inv);
        match floor {
            Some(f) => println!("| {name} | {:.1} | {f:.1} | {:.2} |", ms(*d), ms(*d) / f),
            None => println!("| {name} | {:.1} | | |", ms(*d)),
        }
    }
    println!("| **export total** (wall, incl. projection and composite) | {total:.1} | | |");
    Ok((r, total))
}

/// PSNR (dB) of `a` against `b` over `rect`, on display values (sRGB-encoded, clipped).
pub(super) fn psnr(a: &Image, b: &Image, rect: Rect) -> f64 {
    let mut se = 0.0f64;
    let mut n = 0usize;
    for y in rect.y as usize..rect.y as usize + rect.height {
        for x in rect.x as usize..rect.x as usize + rect.width {
            let (p, q) = (a.get(x, y), b.get(x, y));
            for c in 0..3 {
                let d = io::linear_to_srgb(p[c].clamp(0.0, 1.0)) as f64
                    - io::linear_to_srgb(q[c].clamp(0.0, 1.0)) as f64;
                se += d * d;
                n += 1;
            }
        }
    }
    if se == 0.0 {
        return f64::INFINITY;
    }
    10.0 * (1.0 / (se / n as f64)).log10()
}

/// Max and mean |ΔS'| over the projected rectangles, α-weighted sum of both maps.
fn projected_error(
    a: &[Option<Arc<PlacedPlane>>; 2],
    b: &[Option<Arc<PlacedPlane>>; 2],
) -> (f64, f64) {
    let (mut max, mut sum, mut n) = (0.0f64, 0.0f64, 0usize);
    for i in 0..2 {
        if let (Some(pa), Some(pb)) = (&a[i], &b[i]) {
            let r = pb.rect;
            for y in 0..r.height {
                for x in 0..r.width {
                    let (ix, iy) = (r.x as usize + x, r.y as usize + y);
                    let d = (pa.at(ix, iy) - pb.at(ix, iy)).abs() as f64;
                    max = max.max(d);
                    sum += d;
                    n += 1;
                }
            }
        }
    }
    (max, if n > 0 { sum / n as f64 } else { 0.0 })
}

/// The box the export's first projected map covers: where previews are compared with it.
pub(super) fn quad_box(exact: &RenderOutput) -> Rect {
    exact
        .projected
        .iter()
        .flatten()
        .map(|p| p.rect)
        .next()
        .unwrap_or(Rect::new(0, 0, 1, 1))
}

pub(super) struct PreviewRow {
    pub factor: usize,
    pub ms: f64,
    pub psnr: f64,
    pub max_err: f64,
    pub mean_err: f64,
}

/// The speed/accuracy table of the preview pipe against the exact export.
pub(super) fn preview_table(scene: &Scene, exact: &RenderOutput) -> Result<Vec<PreviewRow>> {
    let mut params = scene.params.clone();
    params.theta = Some(exact.maps.theta);
    let quad_rect = quad_box(exact);
    let mut rows = Vec::new();
    println!(
        "\n### {}: preview scale vs exact export (θ* fixed at {}°)\n",
        scene.name, exact.maps.theta
    );
    println!("| preview | maps time (ms) | speed-up | composite PSNR (dB) | max abs err S' | mean abs err S' |\n|---|---:|---:|---:|---:|---:|");
    let mut full_ms = None;
    for factor in [1usize, 2, 4, 8] {
        let mut pipe = Pipeline::new();
        let t = Instant::now();
        let maps: MapsOutput = pipe.maps(&scene.inputs, &params, factor, &Control::default())?;
        let tm = ms(t.elapsed());
        let mut stats = Default::default();
        let projected = pipe.project(&scene.inputs, &params, &maps, &mut stats)?;
        let image = pipeline::composite_projected(&scene.inputs.image, &projected, &params);
        let p = psnr(&image, &exact.image, quad_rect);
        let (max_err, mean_err) = projected_error(&projected, &exact.projected);
        let f = maps.geometry.factor;
        full_ms.get_or_insert(tm);
        println!(
            "| 1/{f} | {tm:.1} | {:.1}× | {} | {max_err:.4} | {mean_err:.5} |",
            full_ms.unwrap() / tm,
            if p.is_finite() {
                format!("{p:.1}")
            } else {
                "∞ (exact)".into()
            }
        );
        rows.push(PreviewRow {
            factor: f,
            ms: tm,
            psnr: p,
            max_err,
            mean_err,
        });
    }
    Ok(rows)
}

/// Interactive timings: a change of d at the preview factor, and of α / a corner.
pub(super) fn interactive_table(scene: &Scene, factor: usize) -> Result<()> {
    let mut pipe = Pipeline::new();
    let mut p = scene.params.clone();
    pipe.maps(&scene.inputs, &p, factor, &Control::default())?;
    println!(
        "\n### {}: interactive edits (preview 1/{factor}, warm caches)\n",
        scene.name
    );
    println!("| edit | time (ms) | FFTs |\n|---|---:|---:|");
    p.maps[1].d = 12;
    let t = Instant::now();
    let m = pipe.maps(&scene.inputs, &p, factor, &Control::default())?;
    println!(
        "| d₂ 20 → 12 | {:.1} | {} |",
        ms(t.elapsed()),
        m.stats.fft_count
    );
    p.maps[0].alpha *= 1.5;
    let t = Instant::now();
    let m = pipe.maps(&scene.inputs, &p, factor, &Control::default())?;
    println!(
        "| α₁ × 1.5 | {:.2} | {} |",
        ms(t.elapsed()),
        m.stats.fft_count
    );
    if let Some(q) = p.projection.quad.as_mut() {
        q[2][0] += 10.0;
    }
    let t = Instant::now();
    let m = pipe.maps(&scene.inputs, &p, factor, &Control::default())?;
    println!(
        "| quad corner moved | {:.2} | {} |",
        ms(t.elapsed()),
        m.stats.fft_count
    );
    Ok(())
}
