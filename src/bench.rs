//! `caustics bench`: the time of each stage, the symmetry stage against its FFT floor, and
//! the speed/accuracy trade of the preview pipe and of the θ* search, in one run so the
//! ratios are comparable on a shared, noisy machine.

use crate::control::Control;
use crate::fft::{self, C32};
use crate::io;
use crate::edit::EditParams;
use crate::pipeline::{self, Inputs, MapsOutput, Pipeline};
use crate::projection::{PlacedPlane, Quad};
use crate::raster::{Image, Plane, Rect};
use crate::symmetry::{self, FilterParams, Spectrum, ThetaSearch};
use crate::{Error, Result};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

#[derive(clap::Args, Debug)]
pub struct BenchCmd {
    /// The demo scene and the small cases only: under a minute.
    #[arg(long)]
    pub quick: bool,
    /// Folder of the demo scene (scene.png, scene-transparent.png, mask.png, quad.json).
    #[arg(long, value_name = "DIR")]
    pub scene: Option<PathBuf>,
}

/// The demo scene bundled in the repository.
pub fn demo_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/demo")
}

/// Loads `quad.json` (`{"quad": [[x, y], ×4]}`).
pub fn load_quad_json(path: &Path) -> Result<Quad> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    #[derive(serde::Deserialize)]
    struct Q {
        quad: Quad,
    }
    let q: Q = serde_json::from_str(&text).map_err(|e| Error::Project {
        path: path.into(),
        reason: e.to_string(),
    })?;
    Ok(q.quad)
}

/// The benchmark's edit: the two maps, d = 4 and d = 20.
fn two_map_edit(quad: Quad) -> EditParams {
    let mut params = EditParams::default();
    params.projection.quad = Some(quad);
    params.maps[0].d = 4;
    params.maps[0].alpha = 0.6;
    params.maps[1].enabled = true;
    params.maps[1].d = 20;
    params.maps[1].alpha = 0.4;
    params
}

struct Scene {
    name: String,
    inputs: Inputs,
    params: EditParams,
}

fn demo_scene(dir: &Path) -> Result<Scene> {
    let mut target = dir.join("scene-transparent.png");
    if !target.exists() {
        target = dir.join("scene.png");
    }
    let (image, _) = io::load_image(&target)?;
    let (source, _) = io::load_image(&dir.join("scene.png"))?;
    let mask = io::load_mask(&dir.join("mask.png"), Some(image.size()))?;
    let params = two_map_edit(load_quad_json(&dir.join("quad.json"))?);
    Ok(Scene {
        name: format!("demo {}×{}", image.width, image.height),
        inputs: Inputs::new(Arc::new(image), Some(Arc::new(source)), Arc::new(mask))?,
        params,
    })
}

/// A synthetic photograph: a textured table and a shaded, rippled glass-like object
/// covering about a megapixel for 12 MP (scaled with the image).
pub fn synthetic_scene(width: usize, height: usize) -> (Image, Plane, Quad) {
    let s = (width as f64 / 4000.0).min(height as f64 / 3000.0);
    let (cx, cy) = (0.4 * width as f64, 0.45 * height as f64);
    let (rx, ry) = (575.0 * s, 560.0 * s);
    let cover = |x: f64, y: f64| -> f64 {
        let r = (((x - cx) / rx).powi(2) + ((y - cy) / ry).powi(2)).sqrt();
        // One pixel of anti-aliasing at the silhouette.
        ((1.0 - r) * rx.min(ry) + 0.5).clamp(0.0, 1.0)
    };
    let mut mask = Plane::new(width, height);
    let mut image = Image::new(width, height);
    use rayon::prelude::*;
    image
        .pixels
        .par_chunks_mut(width)
        .zip(mask.data.par_chunks_mut(width))
        .enumerate()
        .for_each(|(y, (row, mrow))| {
            for x in 0..width {
                let (fx, fy) = (x as f64 + 0.5, y as f64 + 0.5);
                let grain = 0.04 * ((fx * 0.05 + (fy * 0.003).sin() * 20.0).sin());
                let table = 0.35 + 0.1 * fy / height as f64 + grain;
                let m = cover(fx, fy);
                let (u, v) = ((fx - cx) / rx, (fy - cy) / ry);
                let r2 = (u * u + v * v).min(1.0);
                let dome = (1.0 - r2).sqrt();
                let ripple = 0.08 * (9.0 * u + 4.0 * v).sin() * (7.0 * v).cos();
                let obj = (0.15 + 0.7 * dome + ripple - 0.2 * u).clamp(0.02, 1.0);
                let l = m * obj + (1.0 - m) * table;
                row[x] = [(l * 1.05) as f32, l as f32, (l * 0.9) as f32, 1.0];
                mrow[x] = m as f32;
            }
        });
    let q = [
        [cx + 0.6 * rx, cy + 0.3 * ry],
        [cx + 2.6 * rx, cy + 0.5 * ry],
        [cx + 2.2 * rx, cy + 1.6 * ry],
        [cx + 0.2 * rx, cy + 1.3 * ry],
    ];
    (image, mask, q)
}

fn synthetic(width: usize, height: usize) -> Result<Scene> {
    let (image, mask, quad) = synthetic_scene(width, height);
    let params = two_map_edit(quad);
    Ok(Scene {
        name: format!(
            "synthetic {}×{} ({:.0} MP)",
            width,
            height,
            (width * height) as f64 / 1e6
        ),
        inputs: Inputs::new(Arc::new(image), None, Arc::new(mask))?,
        params,
    })
}

fn ms(d: std::time::Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// Time of one full inverse 2-D FFT of `w × h` (best of `reps`).
fn inverse_fft_ms(w: usize, h: usize, reps: usize) -> f64 {
    let plan = fft::plan(w, h);
    let mut a = vec![C32::new(0.1, 0.2); w * h];
    let mut b = vec![C32::default(); w * h];
    plan.inverse_transposed(&mut a, &mut b);
    (0..reps)
        .map(|_| {
            let t = Instant::now();
            plan.inverse_transposed(&mut a, &mut b);
            ms(t.elapsed())
        })
        .fold(f64::INFINITY, f64::min)
}

/// Peak resident memory of this process so far (Linux), MiB.
pub fn peak_rss_mib() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// Stage times of an export, and each map against its FFT floor.
fn stage_table(scene: &Scene) -> Result<(crate::pipeline::RenderOutput, f64)> {
    let t = Instant::now();
    let r = Pipeline::new().render(&scene.inputs, &scene.params, &Control::default())?;
    let total = ms(t.elapsed());
    let g = r.maps.geometry;
    let filter = pipeline::filter_in_pixels(&scene.params, g.object_size);
    let pad = pipeline::pad_pixels(&scene.params.frame, &filter);
    let (fw, fh) = (
        symmetry::padded_side(g.frame.width, pad),
        symmetry::padded_side(g.frame.height, pad),
    );
    let inv = inverse_fft_ms(fw, fh, 3);
    println!("\n### {}: export stages (full resolution)\n", scene.name);
    println!(
        "object {}×{} px, map frame {}×{}, padded FFT frame {fw}×{fh}, θ* = {}°",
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
fn psnr(a: &Image, b: &Image, rect: Rect) -> f64 {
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

struct PreviewRow {
    factor: usize,
    ms: f64,
    psnr: f64,
    max_err: f64,
    mean_err: f64,
}

/// The speed/accuracy table of the preview pipe against the exact export.
fn preview_table(scene: &Scene, exact: &crate::pipeline::RenderOutput) -> Result<Vec<PreviewRow>> {
    let mut params = scene.params.clone();
    params.theta = Some(exact.maps.theta);
    let quad_rect = exact
        .projected
        .iter()
        .flatten()
        .map(|p| p.rect)
        .next()
        .unwrap_or(Rect::new(0, 0, 1, 1));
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

/// θ* search variants: time, angle error and score ratio against the exhaustive full-frame
/// search (when `reference` is set; it is the slow part of the benchmark).
fn theta_table(scene: &Scene, reference: bool) -> Result<()> {
    let params = &scene.params;
    let full = pipeline::frame_geometry(&scene.inputs.mask, params, 1)?;
    println!("\n### {}: θ* search\n", scene.name);
    let prep = |factor: usize| -> Result<(Spectrum, Plane, FilterParams)> {
        let geom = full.at_factor(factor);
        let prepared = pipeline::prepare(&scene.inputs, &geom);
        let depth = crate::depth::recover_depth(
            &prepared.luminance,
            &prepared.mask,
            geom.object_size,
            1.0 / factor as f64,
            &params.depth,
        )?;
        let filter = pipeline::filter_in_pixels(params, geom.object_size);
        let pad = pipeline::pad_pixels(&params.frame, &filter);
        Ok((Spectrum::new(&depth, pad), prepared.mask, filter))
    };
    let (spec1, mask1, filter1) = prep(1)?;
    let best_full = if reference {
        let t = Instant::now();
        let r = symmetry::search_theta(
            &spec1,
            &filter1,
            Some(&mask1),
            ThetaSearch::Exhaustive,
            &Control::default(),
        )?;
        Some((r, ms(t.elapsed())))
    } else {
        None
    };
    println!("| variant | frame | evaluations | time (ms) | θ* (°) | θ* error (°) | score / best score |\n|---|---|---:|---:|---:|---:|---:|");
    let score_full = |theta: f64| -> Result<f64> {
        Ok(symmetry::theta_score(&spec1, &filter1, Some(&mask1), theta, &Control::default())?.0)
    };
    if let Some((r, t)) = &best_full {
        let (w, h) = spec1.padded_size();
        println!(
            "| exhaustive 1° (reference) | 1/1 ({w}×{h}) | {} | {t:.0} | {} | 0 | 1.0000 |",
            r.evaluations, r.theta_deg
        );
    }
    let mut factors = vec![1usize];
    let f = pipeline::theta_search_factor(&full, params);
    if f > 1 {
        factors.push(f);
    }
    for &factor in &factors {
        let (spec, mask, filter) = prep(factor)?;
        let (w, h) = spec.padded_size();
        for method in [ThetaSearch::CoarseToFine, ThetaSearch::Exhaustive] {
            // The exhaustive full-frame search is the reference row (slow), printed above.
            if factor == 1 && method == ThetaSearch::Exhaustive {
                continue;
            }
            let t = Instant::now();
            let r =
                symmetry::search_theta(&spec, &filter, Some(&mask), method, &Control::default())?;
            let tm = ms(t.elapsed());
            let (err, ratio) = match &best_full {
                Some((b, _)) => {
                    let d = (r.theta_deg - b.theta_deg).rem_euclid(180.0);
                    (
                        format!("{:.0}", d.min(180.0 - d)),
                        format!("{:.4}", score_full(r.theta_deg)? / b.score),
                    )
                }
                None => ("–".into(), "–".into()),
            };
            println!(
                "| {} | 1/{factor} ({w}×{h}) | {} | {tm:.0} | {} | {err} | {ratio} |",
                match method {
                    ThetaSearch::CoarseToFine => "coarse-to-fine",
                    ThetaSearch::Exhaustive => "exhaustive 1°",
                },
                r.evaluations,
                r.theta_deg
            );
        }
    }
    Ok(())
}

/// One map on a 1024² frame (d = 20, 4 scales, θ given) against its FFT floor, and the
/// θ* search on a 512² frame.
fn kernel_table(quick: bool) -> Result<()> {
    println!("\n### Kernels\n");
    let n = 1024;
    let depth = Plane::from_fn(n, n, |x, y| {
        let (u, v) = ((x as f64 - 512.0) / 300.0, (y as f64 - 480.0) / 260.0);
        let r2 = u * u + v * v;
        if r2 < 1.0 {
            ((1.0 - r2).sqrt() * (1.0 + 0.1 * (7.0 * u).sin())) as f32
        } else {
            0.0
        }
    });
    let p = FilterParams {
        min_wavelength: 12.0,
        ..FilterParams::default()
    };
    // The first run warms the FFT plans, the radial bank and the thread pool; then each side
    // is the best of `reps` runs, interleaved so that load on the shared machine hits both.
    let reps = if quick { 3 } else { 7 };
    let (mut fwd, mut map, mut inv) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let mut fft_count = 0;
    symmetry::phase_symmetry(&Spectrum::new(&depth, 0), &p, 20, 0.0, &Control::default())?;
    for _ in 0..reps {
        let t = Instant::now();
        let spec = Spectrum::new(&depth, 0);
        fwd = fwd.min(ms(t.elapsed()));
        let t = Instant::now();
        let m = symmetry::phase_symmetry(&spec, &p, 20, 0.0, &Control::default())?;
        map = map.min(ms(t.elapsed()));
        fft_count = m.fft_count;
        inv = inv.min(inverse_fft_ms(n, n, 2));
    }
    let floor = fwd + (fft_count as f64) * inv;
    println!("| kernel | time (ms) | FFT floor (ms) | ratio |\n|---|---:|---:|---:|");
    println!(
        "| one map 1024² d = 20, 4 scales (forward + {fft_count} inverse; best of {reps}) | {:.0} | {floor:.0} | {:.2} |",
        fwd + map,
        (fwd + map) / floor
    );
    let small = depth.downscale(2);
    let spec = Spectrum::new(&small, 0);
    let p2 = FilterParams {
        min_wavelength: 6.0,
        ..p
    };
    let t = Instant::now();
    let r = symmetry::search_theta(
        &spec,
        &p2,
        None,
        ThetaSearch::CoarseToFine,
        &Control::default(),
    )?;
    let search_ms = ms(t.elapsed());
    // The exhaustive 1° search is the reference for the angle and its score (full bench only).
    let reference = if quick {
        None
    } else {
        let t = Instant::now();
        let e = symmetry::search_theta(
            &spec,
            &p2,
            None,
            ThetaSearch::Exhaustive,
            &Control::default(),
        )?;
        Some((e, ms(t.elapsed())))
    };
    let versus = match &reference {
        Some((e, _)) => format!(
            "θ* = {}°, exhaustive {}°; score {:.4} of the best",
            r.theta_deg,
            e.theta_deg,
            r.score / e.score
        ),
        None => format!("θ* = {}°", r.theta_deg),
    };
    println!(
        "| θ* search 512² coarse-to-fine ({} angles; {versus}) | {search_ms:.0} | | |",
        r.evaluations
    );
    if let Some((e, t)) = &reference {
        println!(
            "| θ* search 512² exhaustive 1° ({} angles, reference) | {t:.0} | | |",
            e.evaluations
        );
    }
    if let Some(pp) = phasepack_ms(&depth) {
        println!(
            "| phasepack 1.5 phasesym 1024², 4 scales, 20 orientations (Python, float64; best of 2) | {pp:.0} | | ours {:.1}× faster |",
            pp / (fwd + map)
        );
    } else {
        println!("| phasepack | not installed (`pip install phasepack`) | | |");
    }
    Ok(())
}

/// Times phasepack's `phasesym` on the same input through python3, when available.
fn phasepack_ms(depth: &Plane) -> Option<f64> {
    let dir = std::env::temp_dir().join(format!("caustics-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).ok()?;
    let raw = dir.join("depth.f32");
    let bytes: Vec<u8> = depth.data.iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(&raw, bytes).ok()?;
    let script = format!(
        "import numpy as np, time, phasepack\n\
         a = np.fromfile(r'{}', dtype='<f4').reshape({}, {}).astype(np.float64)\n\
         best = float('inf')\n\
         for _ in range(2):\n\
         \x20   t = time.perf_counter()\n\
         \x20   phasepack.phasesym(a, nscale=4, norient=20, minWaveLength=12, mult=2.1, sigmaOnf=0.55, k=2.0)\n\
         \x20   best = min(best, time.perf_counter() - t)\n\
         print(best * 1e3)\n",
        raw.display(),
        depth.height,
        depth.width
    );
    let out = std::process::Command::new("python3")
        .arg("-c")
        .arg(script)
        .output()
        .ok();
    let _ = std::fs::remove_dir_all(&dir);
    let out = out?;
    if !out.status.success() {
        return None;
    }
    String::from_utf8_lossy(&out.stdout).trim().parse().ok()
}

/// Interactive timings: a change of d at the preview factor, and of α / a corner.
fn interactive_table(scene: &Scene, factor: usize) -> Result<()> {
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

pub fn run(c: &BenchCmd) -> Result<()> {
    let t0 = Instant::now();
    println!(
        "caustics bench{} — {} threads, {}",
        if c.quick { " --quick" } else { "" },
        rayon::current_num_threads(),
        std::env::consts::ARCH
    );
    let demo = demo_scene(&c.scene.clone().unwrap_or_else(demo_dir))?;
    let (exact, _) = stage_table(&demo)?;
    let rows = preview_table(&demo, &exact)?;
    // The default: the coarsest preview whose composite stays above 40 dB PSNR (differences
    // below what one sees on a display at a glance) — the fastest faithful one.
    let chosen = rows
        .iter()
        .filter(|r| r.psnr >= 40.0)
        .max_by_key(|r| r.factor)
        .map(|r| r.factor)
        .unwrap_or(1);
    let row = rows.iter().find(|r| r.factor == chosen).unwrap();
    println!(
        "\n**Default preview scale: 1/{chosen}** — the coarsest with composite PSNR ≥ 40 dB on the demo \
         ({:.1} dB, max |ΔS'| {:.3}, mean {:.4}); its maps take {:.0} ms against {:.0} ms at full resolution \
         (the editor uses `pipeline::DEFAULT_PREVIEW_FACTOR` = {}).",
        row.psnr,
        row.max_err,
        row.mean_err,
        row.ms,
        rows[0].ms,
        pipeline::DEFAULT_PREVIEW_FACTOR
    );
    interactive_table(&demo, pipeline::DEFAULT_PREVIEW_FACTOR)?;
    theta_table(&demo, !c.quick)?;
    kernel_table(c.quick)?;
    if !c.quick {
        let big = synthetic(4000, 3000)?;
        let (exact, _) = stage_table(&big)?;
        preview_table(&big, &exact)?;
        interactive_table(&big, pipeline::DEFAULT_PREVIEW_FACTOR)?;
        theta_table(&big, false)?;
        drop(exact);
        drop(big);
        let before = peak_rss_mib();
        let huge = synthetic(6000, 4000)?;
        let t = Instant::now();
        let r = Pipeline::new().render(&huge.inputs, &huge.params, &Control::default())?;
        let out = std::env::temp_dir().join(format!("caustics-bench-{}.exr", std::process::id()));
        io::save_image(&out, &r.image, &io::ExportOptions::default())?;
        let _ = std::fs::remove_file(&out);
        println!(
            "\n### {}: export to EXR {:.1} s, peak resident memory {:.0} MiB (before this case: {:.0} MiB)",
            huge.name,
            t.elapsed().as_secs_f64(),
            peak_rss_mib().unwrap_or(f64::NAN),
            before.unwrap_or(f64::NAN)
        );
    }
    println!("\nbench finished in {:.1} s", t0.elapsed().as_secs_f64());
    Ok(())
}
