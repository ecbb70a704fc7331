//! Three caustic layers over one photograph: the export of all three, and the preview after
//! a change of one layer (the others' pipelines reused: no FFT of theirs).

use super::ms;
use super::scenes::Scene;
use caustics::control::Control;
use caustics::edit::EditParams;
use caustics::pipeline::{plane_key, Inputs, LayerEdit, LayeredPipeline, Pipeline};
use caustics::raster::Plane;
use caustics::{io, Result};
use std::sync::Arc;
use std::time::Instant;

/// `mask` moved right by `dx` pixels (what falls off the image is dropped).
fn shifted(mask: &Plane, dx: i64) -> Plane {
    let (w, h) = (mask.width, mask.height);
    Plane::from_fn(w, h, |x, y| {
        let sx = x as i64 - dx;
        if sx < 0 || sx >= w as i64 {
            0.0
        } else {
            mask.get(sx as usize, y)
        }
    })
}

/// The scene's object and two copies of its mask moved across the photo, each layer with
/// its own maps (d = 4 and 20, 12, 2) and its quad moved with it.
fn three_layers(scene: &Scene) -> Vec<(Inputs, EditParams)> {
    let w = scene.inputs.image.width as i64;
    let shifts = [0, w * 17 / 40, -(w / 4)];
    let ds: [&[u32]; 3] = [&[4, 20], &[12], &[2]];
    shifts
        .iter()
        .zip(ds)
        .map(|(&dx, d)| {
            let mask = shifted(&scene.inputs.mask, dx);
            let inputs = Inputs {
                mask_key: plane_key(&mask),
                mask: Arc::new(mask),
                ..scene.inputs.clone()
            };
            let mut p = scene.params.with_preset(&caustics::edit::Preset {
                name: "",
                objects: "",
                d,
            });
            if let Some(q) = p.projection.quad.as_mut() {
                for c in q.iter_mut() {
                    c[0] += dx as f64;
                }
            }
            (inputs, p)
        })
        .collect()
}

fn edits(layers: &[(Inputs, EditParams)]) -> Vec<LayerEdit<'_>> {
    layers
        .iter()
        .enumerate()
        .map(|(i, (inputs, params))| LayerEdit {
            id: i as u64,
            visible: true,
            inputs,
            params,
        })
        .collect()
}

/// The three-layer rows on `scene`.
pub(super) fn layers_table(scene: &Scene, factor: usize) -> Result<()> {
    let ctl = Control::default();
    let mut layers = three_layers(scene);
    println!(
        "\n### {}: three caustic layers (preview 1/{factor})\n",
        scene.name
    );
    println!("| case | time (ms) | FFTs |\n|---|---:|---:|");
    let t = Instant::now();
    let one = Pipeline::new().render(&layers[0].0, &layers[0].1, &ctl)?;
    println!(
        "| export, one layer (for comparison) | {:.0} | {} |",
        ms(t.elapsed()),
        one.maps.stats.fft_count
    );
    drop(one);
    let mut pipe = LayeredPipeline::new();
    let t = Instant::now();
    let r = pipe.render(&edits(&layers), None, false, &ctl)?;
    let render_ms = ms(t.elapsed());
    let ffts: usize = r.layers.iter().map(|l| l.maps.stats.fft_count).sum();
    let out = std::env::temp_dir().join(format!("caustics-bench-{}.exr", std::process::id()));
    let t = Instant::now();
    io::save_image(&out, &r.image, &io::ExportOptions::default())?;
    let save_ms = ms(t.elapsed());
    let _ = std::fs::remove_file(&out);
    drop(r);
    println!("| export, three layers: render | {render_ms:.0} | {ffts} |");
    println!("| export, three layers: EXR written | {save_ms:.0} | 0 |");
    // The editor's preview: every layer's maps at the preview factor, warm, then a change
    // of d on the second layer: that layer recomputes its map, the others reuse all.
    let mut preview = LayeredPipeline::new();
    for (i, (inputs, p)) in layers.iter().enumerate() {
        preview.pipe(i as u64).maps(inputs, p, factor, &ctl)?;
    }
    layers[1].1.maps[0].d = 8;
    let t = Instant::now();
    let mut counts = Vec::new();
    // The edited layer first, as the worker computes it.
    for i in [1usize, 0, 2] {
        let (inputs, p) = &layers[i];
        counts.push(
            preview
                .pipe(i as u64)
                .maps(inputs, p, factor, &ctl)?
                .stats
                .fft_count,
        );
    }
    println!(
        "| preview after d 12 → 8 on layer 2 | {:.1} | {} (layer 2), {} and {} (the others) |",
        ms(t.elapsed()),
        counts[0],
        counts[1],
        counts[2]
    );
    if let Some(q) = layers[2].1.projection.quad.as_mut() {
        q[1][0] += 10.0;
    }
    let t = Instant::now();
    let mut ffts = 0;
    for i in [2usize, 0, 1] {
        let (inputs, p) = &layers[i];
        ffts += preview
            .pipe(i as u64)
            .maps(inputs, p, factor, &ctl)?
            .stats
            .fft_count;
    }
    println!(
        "| preview after a corner of layer 3's quad moved (maps only: the GPU projects) | {:.2} | {ffts} |",
        ms(t.elapsed())
    );
    Ok(())
}
