//! The images and mask of an edit, with the keys the stage caches know them by, and the
//! prepare stage that cuts a pipe's frame out of them.

use super::geometry::FrameGeometry;
use crate::raster::{Image, Plane};
use crate::{Error, Result};
use std::sync::Arc;

/// The images and mask of an edit, each with a key that changes when its content does.
///
/// [`Inputs::new`] computes content keys. A caller that tracks changes itself may fill in
/// the fields with keys of its own instead: the editor passes its generation counters (and
/// its worker replaces the mask's by a content key, once per generation, so an undo back to
/// an earlier mask finds that mask's cached stages). Equal keys must mean equal content.
#[derive(Clone)]
pub struct Inputs {
    pub image: Arc<Image>,
    pub image_key: u64,
    /// The opaque original depth is recovered from, when the target is a transparent version.
    pub depth_source: Option<Arc<Image>>,
    pub depth_source_key: u64,
    /// Coverage of the object, image size, in [0, 1].
    pub mask: Arc<Plane>,
    pub mask_key: u64,
}

/// A fast 64-bit hash of raster content (FNV-style over the bits; not cryptographic).
pub fn content_key(words: impl Iterator<Item = u32>) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for w in words {
        h = (h ^ w as u64).wrapping_mul(0x0000_0100_0000_01b3);
        h ^= h >> 29;
    }
    h
}

pub fn image_key(img: &Image) -> u64 {
    content_key(
        [img.width as u32, img.height as u32]
            .into_iter()
            .chain(img.pixels.iter().flatten().map(|v| v.to_bits())),
    )
}

pub fn plane_key(p: &Plane) -> u64 {
    content_key(
        [p.width as u32, p.height as u32]
            .into_iter()
            .chain(p.data.iter().map(|v| v.to_bits())),
    )
}

impl Inputs {
    /// Checks sizes and computes content keys.
    pub fn new(
        image: Arc<Image>,
        depth_source: Option<Arc<Image>>,
        mask: Arc<Plane>,
    ) -> Result<Self> {
        let (w, h) = image.size();
        if (mask.width, mask.height) != (w, h) {
            return Err(Error::SizeMismatch {
                what: "mask".into(),
                got_w: mask.width,
                got_h: mask.height,
                want_w: w,
                want_h: h,
            });
        }
        if let Some(d) = &depth_source {
            if d.size() != (w, h) {
                return Err(Error::SizeMismatch {
                    what: "depth source".into(),
                    got_w: d.width,
                    got_h: d.height,
                    want_w: w,
                    want_h: h,
                });
            }
        }
        Ok(Inputs {
            image_key: image_key(&image),
            depth_source_key: depth_source.as_deref().map_or(0, image_key),
            mask_key: plane_key(&mask),
            image,
            depth_source,
            mask,
        })
    }

    /// The image depth is recovered from, and its key.
    pub(super) fn depth_image(&self) -> (&Image, u64) {
        match &self.depth_source {
            Some(d) => (d, self.depth_source_key),
            None => (&self.image, self.image_key),
        }
    }
}

/// The frame's luminance and mask, downscaled by the pipe's factor.
pub struct Prepared {
    pub luminance: Plane,
    pub mask: Plane,
}

/// The prepare stage: the frame's luminance (of the depth source when there is one) and
/// mask, downscaled by the pipe's factor.
pub fn prepare(inputs: &Inputs, geom: &FrameGeometry) -> Prepared {
    try_prepare(inputs, geom).unwrap_or_else(|e| panic!("{e}"))
}

/// [`prepare`] with its frame-sized planes reserved fallibly (the pipeline's path).
pub fn try_prepare(inputs: &Inputs, geom: &FrameGeometry) -> Result<Prepared> {
    const STAGE: &str = "prepare";
    let (src, _) = inputs.depth_image();
    Ok(Prepared {
        luminance: src
            .try_luminance_in(STAGE, geom.frame)?
            .try_downscale(STAGE, geom.factor)?,
        mask: inputs
            .mask
            .try_crop(STAGE, geom.frame)?
            .try_downscale(STAGE, geom.factor)?,
    })
}
