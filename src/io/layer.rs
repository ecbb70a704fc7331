//! Layers for other software: the caustic alone as a file of its own (an additive layer
//! over the original photo), and one OpenEXR file holding named layers.
//!
//! # The caustic alone
//!
//! - **OpenEXR**: the added light in linear `f32` (or `f16` with `exr_half`), values above 1
//!   kept: exactly [`caustic_layer`](crate::composite::caustic_layer)'s samples, so the
//!   original (decoded to linear) plus this layer, added in `f32`, is the float export bit
//!   for bit.
//! - **PNG / TIFF**, always 16 bits: per channel `H(composite) − H(original)` in linear
//!   light, `H` the export's [`Highlights`](super::Highlights) treatment (clip to 1 by
//!   default), stored **sRGB-encoded** like the photo, no alpha. Decoding both files to
//!   linear light and adding them gives the 8/16-bit export of the composite within
//!   quantisation; with the default clip and an 8/16-bit original, `H(original)` is the
//!   original itself. Light the export clips away is not in the layer either, so the sum
//!   never exceeds 1.
//! - **JPEG** is refused: its loss would not add back to the export.
//!
//! # Named layers in one OpenEXR file
//!
//! [`save_exr_layers`]: one part, scan lines, PIZ, the channels named `layer.channel` as
//! Nuke, Krita and OpenEXR's own multi-view/layer convention read them (`caustic.R`,
//! `depth.Y`…), the main image unprefixed (`R, G, B[, A]`) so any reader shows it first.
//! [`load_image_layer`](super::load_image_layer) and
//! [`load_plane_layer`](super::load_plane_layer) read one back by name.

use std::path::Path;

use super::codecs;
use super::export::ExportOptions;
use super::format::FileFormat;
use super::save::save_image;
use crate::error::{Error, Result};
use crate::raster::{Image, Plane};

/// The format a caustic layer at `path` is written in, refused before any work when the
/// extension is unknown or names JPEG.
pub fn caustic_layer_format(path: &Path) -> Result<FileFormat> {
    let f = FileFormat::from_path(path)?;
    if f == FileFormat::Jpeg {
        return Err(Error::UnsupportedFormat {
            path: path.to_path_buf(),
            reason: "a caustic layer is not written as JPEG (its loss would not add back to \
                     the export): use .exr, .png or .tif"
                .into(),
        });
    }
    Ok(f)
}

/// Writes the caustic layer to `path` (see the [module documentation](self)): `layer` is
/// [`caustic_layer`](crate::composite::caustic_layer) of `original`, whose composite is
/// `composite`; `opts` are the export's (its highlights and EXR precision). Atomic.
pub fn save_caustic_layer(
    path: &Path,
    original: &Image,
    composite: &Image,
    layer: &Image,
    opts: &ExportOptions,
) -> Result<()> {
    let format = caustic_layer_format(path)?;
    if original.size() != layer.size() || composite.size() != layer.size() {
        return Err(Error::param(
            "caustic layer",
            format!("{}×{}", layer.width, layer.height),
            "must be the size of the original and of the composite",
        ));
    }
    let exr = ExportOptions {
        bits: None,
        ..*opts
    };
    if format == FileFormat::Exr {
        return save_image(path, layer, &exr);
    }
    let h = opts.highlights;
    let n = layer.pixels.len();
    let mut pixels = Vec::new();
    pixels.try_reserve_exact(n).map_err(|_| Error::Stage {
        stage: "caustic layer",
        reason: format!("cannot allocate {}×{} pixels", layer.width, layer.height),
    })?;
    pixels.extend(original.pixels.iter().zip(&composite.pixels).map(|(o, c)| {
        let d = |k: usize| (h.apply(c[k]) - h.apply(o[k])).max(0.0);
        [d(0), d(1), d(2), 1.0]
    }));
    let ldr = Image {
        width: layer.width,
        height: layer.height,
        pixels,
        has_alpha: false,
    };
    save_image(
        path,
        &ldr,
        &ExportOptions {
            bits: Some(16),
            highlights: super::Highlights::Clip,
            ..*opts
        },
    )
}

/// Writes `colour` layers (`NAME.R/G/B`; the empty name: unprefixed `R, G, B` and `A` when
/// that image has alpha) and `planes` (`NAME.Y`) into one OpenEXR file at `path`, in `f32`
/// (`f16` with `half_float`); see the [module documentation](self). Refused before
/// anything is written: an extension other than `.exr`, no raster, rasters of different
/// or empty sizes, a name that is empty (for a plane), repeated, or not made of ASCII
/// letters, digits and `_`. Atomic.
pub fn save_exr_layers(
    path: &Path,
    colour: &[(&str, &Image)],
    planes: &[(&str, &Plane)],
    half_float: bool,
) -> Result<()> {
    if FileFormat::from_path(path)? != FileFormat::Exr {
        return Err(Error::UnsupportedFormat {
            path: path.to_path_buf(),
            reason: "layers are written only into OpenEXR files: use .exr".into(),
        });
    }
    let sizes = colour
        .iter()
        .map(|(_, i)| i.size())
        .chain(planes.iter().map(|(_, p)| (p.width, p.height)));
    let mut size = None;
    for s in sizes {
        match size {
            None => size = Some(s),
            Some(t) if t != s => {
                return Err(Error::param(
                    "layers",
                    format!("{}×{} and {}×{}", t.0, t.1, s.0, s.1),
                    "every layer must have the image's size",
                ))
            }
            _ => {}
        }
    }
    let size = match size {
        Some(s) if s.0 > 0 && s.1 > 0 => s,
        _ => return Err(Error::param("layers", "none or empty", "nothing to write")),
    };
    let mut names: Vec<&str> = Vec::new();
    for (i, name) in colour
        .iter()
        .map(|(n, _)| *n)
        .chain(planes.iter().map(|(n, _)| *n))
        .enumerate()
    {
        let valid = name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
            && (!name.is_empty() || i < colour.len());
        if !valid || names.contains(&name) {
            return Err(Error::param(
                "layer name",
                format!("{name:?}"),
                "must be unique and made of ASCII letters, digits and _",
            ));
        }
        names.push(name);
    }
    codecs::exr::save_layers(path, size, colour, planes, half_float)
}
