//! The benchmark's scenes: the demo (the artist's edit on a rendered photograph) and
//! synthetic photographs of any size.

use crate::demo::load_quad_json;
use caustics::edit::EditParams;
use caustics::pipeline::Inputs;
use caustics::projection::Quad;
use caustics::raster::{Image, Plane};
use caustics::{io, Result};
use std::path::Path;
use std::sync::Arc;

/// The benchmark's edit: the two maps, d = 4 and d = 20, in the paper's mode (the
/// stage tables measure eq. 1's pipeline; the focused mode has rows of its own).
pub fn two_map_edit(quad: Quad) -> EditParams {
    let mut params = EditParams {
        mode: caustics::lens::Mode::Paper,
        ..EditParams::default()
    };
    params.projection.quad = Some(quad);
    params.maps[0].d = 4;
    params.maps[0].alpha = 0.6;
    params.maps[1].enabled = true;
    params.maps[1].d = 20;
    params.maps[1].alpha = 0.4;
    params
}

/// A scene and the edit benchmarked on it.
pub struct Scene {
    pub name: String,
    pub inputs: Inputs,
    pub params: EditParams,
}

/// The demo scene in `dir` (scene.png, scene-transparent.png, mask.png, quad.json).
pub fn demo_scene(dir: &Path) -> Result<Scene> {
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

/// [`synthetic_scene`] with the two-map edit.
pub fn synthetic(width: usize, height: usize) -> Result<Scene> {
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
