//! The θ* search variants against the exhaustive full-frame search.

use super::ms;
use super::scenes::Scene;
use caustics::control::Control;
use caustics::pipeline;
use caustics::raster::Plane;
use caustics::symmetry::{self, FilterParams, Spectrum, ThetaSearch};
use caustics::Result;
use std::time::Instant;

/// θ* search variants: time, angle error and score ratio against the exhaustive full-frame
/// search (when `reference` is set; it is the slow part of the benchmark).
pub(super) fn theta_table(scene: &Scene, reference: bool) -> Result<()> {
    let params = &scene.params;
    let full = pipeline::frame_geometry(&scene.inputs.mask, params, 1)?;
    println!("\n### {}: θ* search\n", scene.name);
    let prep = |factor: usize| -> Result<(Spectrum, Plane, FilterParams)> {
        let geom = full.at_factor(factor);
        let prepared = pipeline::prepare(&scene.inputs, &geom);
        let depth = caustics::depth::recover_depth(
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
