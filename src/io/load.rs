//! The public loaders: a photo as linear light, a mask as coverage, a depth map as data.

use std::path::Path;

use super::decode::{decode_raw, decode_raw_layer, ImageInfo};
use super::metadata::Metadata;
use super::quantise::unit;
use super::raw::{colour_is_constant, luma_of, raw_to_image, raw_to_plane, sanitize_plane};
use crate::error::{Error, Result};
use crate::raster::{Image, Plane};

/// Loads a photo as linear-light RGBA (see the [module documentation](crate::io) for the rules).
pub fn load_image(path: &Path) -> Result<(Image, ImageInfo)> {
    load_image_layer(path, None)
}

/// [`load_image`] with the file's [`Metadata`] (ICC profile, EXIF, XMP), for
/// [`save_image_with_metadata`](super::save_image_with_metadata) to write again.
pub fn load_image_with_metadata(path: &Path) -> Result<(Image, ImageInfo, Metadata)> {
    raw_to_image(decode_raw(path)?)
}

/// [`load_image`] of the OpenEXR layer `layer` (its `layer.R/G/B[/A]` or `layer.Y`
/// channels; `None`: the unprefixed ones); a layer asked of another format is refused.
pub fn load_image_layer(path: &Path, layer: Option<&str>) -> Result<(Image, ImageInfo)> {
    let raw = decode_raw_layer(path, layer)?;
    raw_to_image(raw).map(|(image, info, _)| (image, info))
}

/// Loads a mask: white (1) = object, anti-aliased edges allowed, values in [0, 1].
///
/// A mask is **coverage, not light**: 8/16-bit samples are normalised (`v / 255`, `v / 65535`)
/// without sRGB decoding, so a painted 50 % gray (128) means half coverage. Which samples:
/// - gray: the gray value; RGB: Rec. 709 luminance of the stored values;
/// - with alpha, when the colour is the same at every pixel (white paint on transparency):
///   the alpha; otherwise the gray/luminance multiplied by alpha;
/// - EXR / float: the values clamped to [0, 1], NaN as 0.
///
/// `expected`: the image's (width, height); a different size is [`Error::SizeMismatch`].
pub fn load_mask(path: &Path, expected: Option<(usize, usize)>) -> Result<Plane> {
    let raw = decode_raw(path)?;
    if let Some((want_w, want_h)) = expected {
        if (raw.width, raw.height) != (want_w, want_h) {
            return Err(Error::SizeMismatch {
                what: format!("mask {}", path.display()),
                got_w: raw.width,
                got_h: raw.height,
                want_w,
                want_h,
            });
        }
    }
    let use_alpha = colour_is_constant(&raw);
    let mut plane = raw_to_plane(&raw, |px| {
        let v = if use_alpha {
            px[px.len() - 1]
        } else if px.len() == 2 || px.len() == 4 {
            luma_of(px) * px[px.len() - 1]
        } else {
            luma_of(px)
        };
        unit(v)
    })?;
    sanitize_plane(&mut plane);
    Ok(plane)
}

/// Loads a depth map (or any data raster) "as is".
///
/// A depth map is **data, not light**: 8/16-bit samples are normalised to [0, 1] (`v / 255`,
/// `v / 65535`) without sRGB decoding; float samples (EXR, float TIFF) are kept as they are.
/// A single channel (gray, or gray + alpha) gives its value; colour gives the Rec. 709
/// luminance of the stored (normalised) values. Alpha is ignored. NaN becomes 0, +Inf the
/// largest finite value, −Inf 0.
pub fn load_plane(path: &Path) -> Result<Plane> {
    load_plane_layer(path, None)
}

/// [`load_plane`] of the OpenEXR layer `layer` (as [`load_image_layer`] chooses channels).
pub fn load_plane_layer(path: &Path, layer: Option<&str>) -> Result<Plane> {
    let raw = decode_raw_layer(path, layer)?;
    let mut plane = raw_to_plane(&raw, luma_of)?;
    sanitize_plane(&mut plane);
    Ok(plane)
}
