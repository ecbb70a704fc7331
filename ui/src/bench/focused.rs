//! The focused look's cost: a full-resolution export, and the preview after each of its
//! controls on a warm pipeline, against the paper mode in the same run; and the preview's
//! accuracy against that export (the light is fitted and traced on each scale's own pipe).

use super::ms;
use super::scenes::Scene;
use caustics::control::Control;
use caustics::lens::Mode;
use caustics::pipeline::{self, MapsOutput, Pipeline, RenderOutput};
use caustics::Result;
use std::time::Instant;

/// Prints the focused mode's export and preview times on `scene`.
pub(super) fn focused_table(scene: &Scene, preview_factor: usize) -> Result<()> {
    println!("\n### {}: the focused look\n", scene.name);
    println!(
        "| edit | paper (ms) | focused (ms) | stages computed (focused, ms) |\n|---|---:|---:|---|"
    );
    let time_export = |mode: Mode| -> Result<(f64, Vec<String>, RenderOutput)> {
        let mut p = scene.params.clone();
        p.mode = mode;
        let t = Instant::now();
        let r = Pipeline::new().render(&scene.inputs, &p, &Control::default())?;
        Ok((
            ms(t.elapsed()),
            r.maps
                .stats
                .computed
                .iter()
                .map(|(n, d)| format!("{n} {:.0}", ms(*d)))
                .collect(),
            r,
        ))
    };
    let (paper, _, _) = time_export(Mode::Paper)?;
    let (focused, stages, exact) = time_export(Mode::Focused)?;
    println!(
        "| export, full resolution (cold) | {paper:.0} | {focused:.0} | {} |",
        stages.join(", ")
    );
    // The preview pipe, warm, after one change of each kind.
    let mut pipes = [Pipeline::new(), Pipeline::new()];
    let base = |mode: Mode| {
        let mut p = scene.params.clone();
        p.mode = mode;
        p
    };
    for (k, mode) in [Mode::Paper, Mode::Focused].into_iter().enumerate() {
        pipes[k].maps(
            &scene.inputs,
            &base(mode),
            preview_factor,
            &Control::default(),
        )?;
    }
    type Change = fn(&mut caustics::edit::EditParams, usize);
    let changes: [(&str, Change); 5] = [
        // Values never seen before, so each run computes what the change invalidates.
        ("focus", |p, i| p.lens.focus = 0.3 + 0.1 * i as f64),
        ("strength", |p, i| p.lens.strength = 0.5 + 0.1 * i as f64),
        ("map d", |p, i| p.maps[0].d = 5 + i as u32),
        // The light set by hand: traced again, not fitted.
        ("hand-set light elevation", |p, i| {
            p.lens.light = Some(caustics::lens::LightSetting {
                elevation: 30.0 + 5.0 * i as f64,
                ..Default::default()
            })
        }),
        // Last: each new quad evicts the cached light of the one before.
        ("quad corner", |p, i| {
            if let Some(q) = p.projection.quad.as_mut() {
                q[2][0] += 3.0 * (i + 1) as f64;
            }
        }),
    ];
    for (name, change) in changes {
        let mut row = [0.0f64; 2];
        // The worst of four: each is a first computation.
        let mut stages = String::new();
        for (k, mode) in [Mode::Paper, Mode::Focused].into_iter().enumerate() {
            let mut worst = 0.0f64;
            for i in 0..4 {
                let mut p = base(mode);
                change(&mut p, i);
                let t = Instant::now();
                let m = pipes[k].maps(&scene.inputs, &p, preview_factor, &Control::default())?;
                worst = worst.max(ms(t.elapsed()));
                if k == 1 {
                    stages = m
                        .stats
                        .computed
                        .iter()
                        .map(|(n, d)| format!("{n} {:.1}", ms(*d)))
                        .collect::<Vec<_>>()
                        .join(", ");
                }
            }
            row[k] = worst;
        }
        println!(
            "| preview 1/{preview_factor} after a {name} change (warm) | {:.1} | {:.1} | {stages} |",
            row[0], row[1]
        );
    }
    accuracy_table(scene, &exact)
}

/// The focused preview at each scale against the focused export: the composite's PSNR over
/// the quad's box, and the light each scale fitted.
fn accuracy_table(scene: &Scene, exact: &RenderOutput) -> Result<()> {
    let mut params = scene.params.clone();
    params.mode = Mode::Focused;
    params.theta = Some(exact.maps.theta);
    let rect = super::export::quad_box(exact);
    let light = |m: &MapsOutput| match &m.light {
        Some(l) => format!(
            "elevation {:.1}°, {}, IoU {:.2}",
            l.light.elevation.to_degrees(),
            l.light.distance_label(),
            l.light.iou
        ),
        None => "none".to_string(),
    };
    println!(
        "\n### {}: the focused preview against its export (θ* fixed at {}°)\n",
        scene.name, exact.maps.theta
    );
    println!(
        "| preview | maps time (ms) | composite PSNR (dB) | light fitted |\n|---|---:|---:|---|"
    );
    println!("| 1/1 (the export) | | ∞ | {} |", light(&exact.maps));
    for factor in [2usize, 4, 8] {
        let mut pipe = Pipeline::new();
        let t = Instant::now();
        let maps = pipe.maps(&scene.inputs, &params, factor, &Control::default())?;
        let tm = ms(t.elapsed());
        let mut stats = Default::default();
        let projected = pipe.project(&scene.inputs, &params, &maps, &mut stats)?;
        let image = pipeline::composite_projected(&scene.inputs.image, &projected, &params);
        let p = super::export::psnr(&image, &exact.image, rect);
        println!(
            "| 1/{} | {tm:.1} | {p:.1} | {} |",
            maps.geometry.factor,
            light(&maps)
        );
    }
    Ok(())
}
