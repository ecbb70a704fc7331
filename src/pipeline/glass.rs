//! The glass stages ([`crate::glass`]): the object made glass before the caustic is added.
//!
//! ```text
//! image, mask ─► background (what the object hides, rebuilt) ─┐
//! depth ──────────────────────────────────────────────────────┴► glass (ior, tint, frost, …)
//! glass ─► pasted into the photo inside the mask ─► composite Lc = L + Σ αᵢ S'ᵢ
//! ```
//!
//! The background is keyed by the photo, the mask and the pipe's frame and factor only, so a
//! change of index, tint or frosting reuses it; the view traced through the body by the
//! background and the index, so tint, frosting and the highlights reuse it too; the glass by
//! the background, the depth and the glass's own parameters, so a change of d or α (maps
//! and composite) reuses all three.

use super::cache::{key_of, Json};
use super::{Inputs, MapsOutput, Pipeline, RunStats};
use crate::control::Control;
use crate::edit::EditParams;
use crate::glass::{self, Background, GlassFrame};
use crate::raster::{Image, Rect};
use crate::Result;
use std::sync::Arc;

/// The glass of one pipe.
#[derive(Clone, Debug)]
pub struct GlassOutput {
    /// The frame the glass covers, full-resolution image pixels (the maps' frame).
    pub frame: Rect,
    /// The pipe's factor: `glass` and `background` are on its grid.
    pub factor: usize,
    pub background: Arc<Background>,
    pub glass: Arc<GlassFrame>,
    /// The body the view was traced through lay ([`glass::BodyPose`]): what the editor
    /// says "auto" chose.
    pub lying: bool,
}

impl GlassOutput {
    /// The photo with the glass put in inside the mask (a full-resolution pipe's).
    pub fn pasted(&self, inputs: &Inputs) -> Result<Image> {
        glass::paste_glass(&inputs.image, &inputs.mask, self.frame, &self.glass)
    }

    /// The photo with only the background rebuilt under the mask (a full-resolution pipe's).
    pub fn background_image(&self, inputs: &Inputs) -> Result<Image> {
        glass::paste_background(&inputs.image, self.frame, &self.background)
    }
}

impl Pipeline {
    /// The background alone on the pipe of `maps` (what the object hides, rebuilt), whether
    /// or not the glass is on: the editor's "Background" view. The same cached stage as
    /// [`Pipeline::glass`]'s, so switching the glass on afterwards reuses it.
    pub fn background(
        &mut self,
        inputs: &Inputs,
        maps: &MapsOutput,
        stats: &mut RunStats,
        ctl: &Control,
    ) -> Result<Arc<Background>> {
        Ok(self.background_keyed(inputs, maps, stats, ctl)?.0)
    }

    /// The background stage and its cache key (the glass stage's key builds on it).
    fn background_keyed(
        &mut self,
        inputs: &Inputs,
        maps: &MapsOutput,
        stats: &mut RunStats,
        ctl: &Control,
    ) -> Result<(Arc<Background>, u64)> {
        let geom = &maps.geometry;
        let f = geom.factor;
        let context = glass::context_pixels(geom.object_size * f as f64);
        let bg_key = key_of(&[
            &"background",
            &inputs.image_key,
            &inputs.mask_key,
            &geom.frame,
            &f,
            &context,
        ]);
        let background = self.cache.background.run(bg_key, "background", stats, || {
            ctl.progress("background", 0.0);
            glass::reconstruct(&inputs.image, &inputs.mask, geom.frame, context, f, ctl)
        })?;
        ctl.check()?;
        Ok((background, bg_key))
    }

    /// The background and the glass on the pipe of `maps` (its frame, factor and depth);
    /// `None` when the glass is off.
    pub fn glass(
        &mut self,
        inputs: &Inputs,
        params: &EditParams,
        maps: &MapsOutput,
        stats: &mut RunStats,
        ctl: &Control,
    ) -> Result<Option<GlassOutput>> {
        if !params.glass.enabled {
            return Ok(None);
        }
        let geom = &maps.geometry;
        let (background, bg_key) = self.background_keyed(inputs, maps, stats, ctl)?;
        let tint = params.glass.tint.unwrap_or(params.composite.tint);
        let tint_bits: Vec<u32> = tint.iter().map(|v| v.to_bits()).collect();
        let key = key_of(&[
            &"glass",
            &bg_key,
            &maps.depth_key,
            &Json(&params.glass),
            &params.lens.ior.to_bits(),
            &Json(&tint_bits),
            &Json(&params.lens.shape),
        ]);
        let (fw, fh) = (maps.depth.width, maps.depth.height);
        let body_key = key_of(&[
            &"glass body",
            &bg_key,
            &Json(&params.glass.body),
            &Json(&params.lens.shape),
        ]);
        let view_key = key_of(&[&body_key, &fw, &fh, &params.lens.ior.to_bits()]);
        // The caches hold two entries each and a new glass touches one view and one body,
        // so whenever the glass is cached its view and body are too: asking for them first
        // costs a look-up. A change of index traces the view again through the same body.
        let body = self
            .cache
            .glass_body
            .run(body_key, "glass body", stats, || {
                glass::glass_body(&background, params.glass.body, params.lens.shape)
            })?;
        let views = self
            .cache
            .glass_view
            .run(view_key, "glass view", stats, || {
                glass::trace_views(&background, &body, fw, fh, params.lens.ior)
            })?;
        ctl.check()?;
        let glass = self.cache.glass.run(key, "glass", stats, || {
            glass::make_glass_with(
                &background,
                &maps.depth,
                geom.object_size,
                params.lens.ior,
                tint,
                &params.glass,
                views.views.as_deref(),
            )
        })?;
        Ok(Some(GlassOutput {
            frame: geom.frame,
            factor: geom.factor,
            background,
            glass,
            lying: views.lying,
        }))
    }
}
