//! `caustics bench`: the time of each stage, the symmetry stage against its FFT floor, and
//! the speed/accuracy trade of the preview pipe and of the θ* search, in one run so the
//! ratios are comparable on a shared, noisy machine.
//!
//! - [`scenes`]: the demo scene and the synthetic photographs;
//! - [`export`]: the export's stage table, the preview table, the interactive edits;
//! - [`focused`]: the focused look's export and preview against the paper mode's;
//! - [`plausibility`]: each mode against the particle-traced reference scenes;
//! - [`glass`]: the glass stage against the path-traced glass of the same scenes;
//! - [`theta`]: the θ* search variants;
//! - [`layers`]: three caustic layers at 12 MP: their export, the preview after one's change;
//! - [`kernels`]: one map and the θ* search on fixed frames, and phasepack for comparison;
//! - [`shadow`]: the draft quad from the shadow on the demo and at 12 MP.

mod export;
mod focused;
pub mod glass;
mod kernels;
mod layers;
pub mod metrics;
mod padding;
pub mod plausibility;
mod scenes;
mod shadow;
mod theta;

use caustics::control::Control;
use caustics::fft::{self, C32};
use caustics::pipeline::{self, Pipeline};
use caustics::{io, Result};
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args, Debug)]
pub struct BenchCmd {
    /// The demo scene and the small cases only: under a minute.
    #[arg(long)]
    pub quick: bool,
    /// Folder of the demo scene (scene.png, scene-transparent.png, mask.png, quad.json).
    #[arg(long, value_name = "DIR")]
    pub scene: Option<PathBuf>,
    /// Only the plausibility table: each mode's added light against the particle-traced
    /// caustics of the reference scenes.
    #[arg(long)]
    pub plausibility: bool,
    /// Only the glass table: the glass stage, the background alone and the opaque photo
    /// against the path-traced glass of the reference scenes.
    #[arg(long, conflicts_with = "plausibility")]
    pub glass: bool,
    /// Folder of the reference scenes (scenes.txt and its files); default assets/references.
    #[arg(long, value_name = "DIR")]
    pub references: Option<PathBuf>,
    /// With --plausibility: write each scene's pictures (TAG.jpg, TAG_heat.png) here; with
    /// --glass, TAG_glass.png (opaque, traced glass, background alone, ours).
    #[arg(long, value_name = "DIR")]
    pub images: Option<PathBuf>,
    /// With --plausibility: also the focused look under each scene's own light, set by hand
    /// as `caustics render --light` would (rows "true light"): the lens without the light's
    /// fit, so that the two errors can be told apart.
    #[arg(long, requires = "plausibility")]
    pub true_light: bool,
    /// Only the padding table: the preview's and the export's padding rules against a
    /// padding of 6 largest wavelengths, d = 1..20, on the demo's depth.
    #[arg(long)]
    pub padding: bool,
    /// Only the three-layer table on the 12 MP scene.
    #[arg(long)]
    pub layers: bool,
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
fn peak_rss_mib() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// Runs `caustics bench`.
pub fn run(c: &BenchCmd) -> Result<()> {
    let t0 = Instant::now();
    println!(
        "caustics bench{} — {} threads, {}",
        if c.quick { " --quick" } else { "" },
        rayon::current_num_threads(),
        std::env::consts::ARCH
    );
    if c.plausibility || c.glass {
        let refs = c
            .references
            .clone()
            .or_else(|| crate::demo::demo_dir().map(|d| d.with_file_name("references")))
            .ok_or_else(|| {
                caustics::Error::param(
                    "references",
                    "none",
                    "assets/references not found; give --references DIR",
                )
            })?;
        if c.glass {
            glass::run(&refs, c.images.as_deref())?;
        } else {
            plausibility::run(&refs, c.images.as_deref(), c.true_light)?;
        }
        println!("\nbench finished in {:.1} s", t0.elapsed().as_secs_f64());
        return Ok(());
    }
    if c.layers {
        let big = scenes::synthetic(4000, 3000)?;
        layers::layers_table(&big, pipeline::DEFAULT_PREVIEW_FACTOR)?;
        println!("\nbench finished in {:.1} s", t0.elapsed().as_secs_f64());
        return Ok(());
    }
    let dir = c
        .scene
        .clone()
        .or_else(crate::demo::demo_dir)
        .ok_or_else(|| {
            caustics::Error::param(
                "scene",
                "none",
                "assets/demo not found next to the executable or the sources; give --scene DIR",
            )
        })?;
    let demo = scenes::demo_scene(&dir)?;
    if c.padding {
        padding::accuracy_table(&demo)?;
        println!("\nbench finished in {:.1} s", t0.elapsed().as_secs_f64());
        return Ok(());
    }
    let (exact, _) = export::stage_table(&demo)?;
    padding::cost_table(&demo, &exact)?;
    let rows = export::preview_table(&demo, &exact)?;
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
    export::interactive_table(&demo, pipeline::DEFAULT_PREVIEW_FACTOR)?;
    focused::focused_table(&demo, pipeline::DEFAULT_PREVIEW_FACTOR)?;
    glass::speed_table(&demo, pipeline::DEFAULT_PREVIEW_FACTOR)?;
    theta::theta_table(&demo, !c.quick)?;
    kernels::kernel_table(c.quick)?;
    // The shadow is looked for in the opaque photograph, as the editor would.
    let photo = demo
        .inputs
        .depth_source
        .as_deref()
        .unwrap_or(&demo.inputs.image);
    shadow::shadow_table(Some((photo, &demo.inputs.mask)))?;
    if !c.quick {
        let big = scenes::synthetic(4000, 3000)?;
        let (exact, _) = export::stage_table(&big)?;
        padding::cost_table(&big, &exact)?;
        export::preview_table(&big, &exact)?;
        export::interactive_table(&big, pipeline::DEFAULT_PREVIEW_FACTOR)?;
        focused::focused_table(&big, pipeline::DEFAULT_PREVIEW_FACTOR)?;
        layers::layers_table(&big, pipeline::DEFAULT_PREVIEW_FACTOR)?;
        let glass_ms = glass::speed_table(&big, pipeline::DEFAULT_PREVIEW_FACTOR)?;
        println!(
            "\n12 MP export with glass and two maps: {:.2} s (target < 6 s)",
            glass_ms / 1e3
        );
        theta::theta_table(&big, false)?;
        drop(exact);
        drop(big);
        let before = peak_rss_mib();
        let huge = scenes::synthetic(6000, 4000)?;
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
