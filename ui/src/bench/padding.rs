//! The padding rules' cost and accuracy: the export's exact rule
//! ([`pipeline::export_padding`]) against the preview's (`frame.pad` largest wavelengths),
//! timed on a scene's export depth in the same run, and both rules' max |ΔS| against a
//! padding of 6 largest wavelengths for d = 1..20 (`caustics bench --padding`).

use super::ms;
use super::scenes::Scene;
use caustics::control::Control;
use caustics::pipeline::{self, RenderOutput};
use caustics::symmetry::{self, FilterParams, Padding, Spectrum, SymmetryMap};
use caustics::{Plane, Result};
use std::time::Instant;

/// The spectra and the maps of `ds` on `depth`, each map padded by `pad(d)` (maps of one
/// padding sharing the spectra, as in the pipeline); the time of it all.
fn maps_with(
    depth: &Plane,
    filter: &FilterParams,
    pad: impl Fn(u32) -> Padding,
    ds: &[u32],
    theta: f64,
) -> Result<(Vec<SymmetryMap>, f64)> {
    symmetry::clear_caches();
    let t = Instant::now();
    let ctl = Control::default();
    let mut done: Vec<(Padding, Vec<std::sync::Arc<Spectrum>>)> = Vec::new();
    let mut maps = Vec::new();
    for &d in ds {
        let p = pad(d);
        let k = match done.iter().position(|(q, _)| *q == p) {
            Some(k) => k,
            None => {
                let sp = p.spectra(depth, filter)?;
                done.push((p, sp));
                done.len() - 1
            }
        };
        let spectra: Vec<&Spectrum> = done[k].1.iter().map(|s| &**s).collect();
        maps.push(symmetry::phase_symmetry_scales(
            &spectra, filter, d, theta, &ctl,
        )?);
    }
    Ok((maps, ms(t.elapsed())))
}

/// The FFT frames of `pad`'s distinct paddings, smallest first.
fn frames_of(depth: &Plane, pad: &Padding) -> String {
    let mut pads = pad.per_scale.clone();
    pads.dedup();
    pads.iter()
        .map(|&p| {
            format!(
                "{}×{}",
                symmetry::padded_side(depth.width, p),
                symmetry::padded_side(depth.height, p)
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The export's spectra and maps with each rule, on the export's own depth (filter banks
/// built afresh for both).
pub(super) fn cost_table(scene: &Scene, exact: &RenderOutput) -> Result<()> {
    let g = exact.maps.geometry;
    let filter = pipeline::filter_in_pixels(&scene.params, g.object_size);
    let ds: Vec<u32> = scene.params.enabled_maps().map(|(_, m)| m.d).collect();
    let depth = &exact.maps.depth;
    let preview = Padding::uniform(
        pipeline::pad_pixels(&scene.params.frame, &filter),
        filter.nscale,
    );
    let export =
        |d| pipeline::export_padding(&scene.params.frame, &filter, d, (depth.width, depth.height));
    let d_max = ds.iter().copied().max().unwrap_or(1);
    println!(
        "\n### {}: the maps (d = {ds:?}) with each padding rule, spectra + filter banks + maps\n",
        scene.name
    );
    println!("| rule | FFT frames | time (ms) |\n|---|---|---:|");
    let (_, t_preview) = maps_with(depth, &filter, |_| preview.clone(), &ds, exact.maps.theta)?;
    println!(
        "| preview: {} largest wavelength(s) | {} | {t_preview:.0} |",
        scene.params.frame.pad,
        frames_of(depth, &preview)
    );
    let (_, t_export) = maps_with(depth, &filter, export, &ds, exact.maps.theta)?;
    println!(
        "| export: exact per d ({:.2} λ per scale at d = {d_max}) | {} (d = {d_max}) | {t_export:.0} |",
        symmetry::exact_pad_wavelengths(&filter, d_max),
        frames_of(depth, &export(d_max))
    );
    symmetry::clear_caches();
    Ok(())
}

/// Both rules' max |ΔS| against 6 largest wavelengths, d = 1..20, on the demo's depth at
/// 1/2 (the error depends on the padding in wavelengths; `tests/export_padding.rs` checks
/// the export rule the same way).
pub(super) fn accuracy_table(demo: &Scene) -> Result<()> {
    let mut params = demo.params.clone();
    params.theta = Some(57.0);
    params.mode = caustics::lens::Mode::Paper;
    let out = pipeline::Pipeline::new().maps(&demo.inputs, &params, 2, &Control::default())?;
    let filter = pipeline::filter_in_pixels(&params, out.geometry.object_size);
    let depth = &out.depth;
    let lmax = filter.max_wavelength();
    println!(
        "\n### {}: padding against 6 largest wavelengths (depth at 1/2: frame {}×{}, λmax {lmax:.0} px, θ = 57°)\n",
        demo.name, depth.width, depth.height
    );
    println!(
        "| d | preview rule ({} λmax) max abs ΔS | export rule (padding per scale, px) | export max abs ΔS |\n|---:|---:|---|---:|",
        params.frame.pad
    );
    let preview = Padding::uniform(pipeline::pad_pixels(&params.frame, &filter), filter.nscale);
    let mut worst = 0.0f32;
    for d in 1..=20u32 {
        let reference = maps_with(
            depth,
            &filter,
            |_| Padding::uniform((6.0 * lmax).ceil() as usize, filter.nscale),
            &[d],
            57.0,
        )?
        .0
        .remove(0);
        let p = maps_with(depth, &filter, |_| preview.clone(), &[d], 57.0)?
            .0
            .remove(0);
        let pad = pipeline::export_padding(&params.frame, &filter, d, (depth.width, depth.height));
        let e = maps_with(depth, &filter, |_| pad.clone(), &[d], 57.0)?
            .0
            .remove(0);
        let err = symmetry::max_abs_diff(&e, &reference);
        worst = worst.max(err);
        println!(
            "| {d} | {:.4} | {:?} | {err:.4} |",
            symmetry::max_abs_diff(&p, &reference),
            pad.per_scale
        );
    }
    println!("\nexport rule: worst max |ΔS| {worst:.4} over d = 1..20 (promise: 5e-3)");
    symmetry::clear_caches();
    Ok(())
}
