//! The focused mode's stages ([`crate::lens`]): the light gathered through the glass body,
//! then each symmetry map turned into that light's texture in the map's own frame.
//!
//! ```text
//! mask, image ─► lens scene (proxy, cast shadow) ─┐
//! quad, ior, light set by hand ─► lens (shadow in the quad, light fit, trace) ─┐
//! map i ────────────────────────────────────────────────────────────────────────┴► focused map i
//! ```
//!
//! The gathering is keyed by what the rays depend on (the mask, the image, the quad, the
//! index of refraction, the grid's cell, the light when it is set by hand), so focus,
//! texture and glow only re-blur and resample, and strength (a composite weight) recomputes
//! nothing.

use super::cache::{key_of, Json};
use super::{Inputs, Pipeline, RunStats};
use crate::control::Control;
use crate::edit::EditParams;
use crate::lens::{self, FocusedLight};
use crate::pipeline::FrameGeometry;
use crate::symmetry::SymmetryMap;
use crate::Result;
use std::sync::Arc;

/// The gathering grid's finest cell is the object's size over this at full resolution...
pub const LENS_RESOLUTION: f64 = 300.0;
/// ...and over this in a preview pipe, so a quad drag re-traces a large photo's light in
/// well under 100 ms (`caustics bench`).
pub const PREVIEW_LENS_RESOLUTION: f64 = 100.0;

impl Pipeline {
    /// The focused maps of the enabled maps (replacing `maps` and their keys in place), and
    /// the gathered light; `None` without a quad (nothing to place the light by yet).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn focus(
        &mut self,
        inputs: &Inputs,
        params: &EditParams,
        geom: &FrameGeometry,
        maps: &mut [Option<Arc<SymmetryMap>>; 2],
        map_keys: &mut [Option<u64>; 2],
        stats: &mut RunStats,
        ctl: &Control,
    ) -> Result<Option<Arc<FocusedLight>>> {
        let Some(quad) = params.projection.quad else {
            return Ok(None);
        };
        // One grid cell per pixel of this pipe's frame (the focused map is sampled there),
        // and no finer than a fixed fraction of the object: the sharpest light is that much
        // blurred anyway, and the rays' cost follows the cells.
        let full_size = geom.object_size * geom.factor as f64;
        let resolution = if geom.factor > 1 {
            PREVIEW_LENS_RESOLUTION
        } else {
            LENS_RESOLUTION
        };
        let cell = (geom.factor as f64).max(full_size / resolution);
        let quad_bits: Vec<u64> = quad.iter().flatten().map(|v| v.to_bits()).collect();
        // The shadow is read where the depth is: a depth source is the opaque original,
        // whose shadow is the one the object really casts (a glass photo's is already lit).
        let (photo, photo_key) = inputs.depth_image();
        let lens_key = key_of(&[
            &"lens",
            &photo_key,
            &inputs.mask_key,
            &Json(&quad_bits),
            &params.lens.ior.to_bits(),
            &cell.to_bits(),
            &Json(&params.lens.light),
            &Json(&params.lens.shape),
        ]);
        // The body and the cast shadow do not depend on the quad: a corner drag reuses them.
        let scene_key = key_of(&[
            &"lens scene",
            &photo_key,
            &inputs.mask_key,
            &Json(&params.lens.shape),
        ]);
        let scene = self
            .cache
            .lens_scene
            .run(scene_key, "lens scene", stats, || {
                lens::scene(photo, &inputs.mask, params.lens.shape)
            })?;
        let light = self.cache.lens.run(lens_key, "lens", stats, || {
            ctl.progress("lens", 0.0);
            lens::gather_in(&scene, photo, &inputs.mask, &quad, &params.lens, cell, ctl)
        })?;
        ctl.check()?;
        let shape = (params.lens.focus, params.lens.glow);
        let shaped_key = key_of(&[&lens_key, &Json(&shape)]);
        let shaped = self.cache.shaped.run(shaped_key, "focus", stats, || {
            Ok(light.shaped(&params.lens, full_size))
        })?;
        for i in 0..2 {
            let (Some(m), Some(k)) = (maps[i].clone(), map_keys[i]) else {
                continue;
            };
            let key = key_of(&[&"focused", &k, &shaped_key, &params.lens.texture.to_bits()]);
            let name = format!("focused{}", i + 1);
            let f = self.cache.maps.run(key, &name, stats, || {
                let plane = lens::focused_map(&m.map, &light, &shaped, &quad, params.lens.texture)?;
                Ok(SymmetryMap {
                    map: plane,
                    fft_count: 0,
                    ..(*m).clone()
                })
            })?;
            maps[i] = Some(f);
            map_keys[i] = Some(key);
        }
        Ok(Some(light))
    }
}
