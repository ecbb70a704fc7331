//! The public writers: the options and the raster are checked before anything is written,
//! then the codec of the format named by the extension writes through
//! [`write_atomic`](super::write_atomic).

use std::path::Path;

use super::codecs::{self, encode_error, Encoding};
use super::colour::{self, Embedded, ExportColour, FromLinear};
use super::export::ExportOptions;
use super::format::FileFormat;
use super::metadata::Metadata;
use crate::error::{Error, Result};
use crate::raster::{Image, Plane};

/// Saves `image` (linear RGBA) to `path`, in the format named by its extension; see the
/// [module documentation](crate::io) and [`ExportOptions`]. Writes RGBA when
/// `image.has_alpha` (except JPEG, which has no alpha: it is dropped), RGB otherwise.
/// Atomic ([`write_atomic`](super::write_atomic)).
pub fn save_image(path: &Path, image: &Image, opts: &ExportOptions) -> Result<()> {
    save_image_with_metadata(path, image, opts, &Metadata::default())
}

/// [`save_image`] of a photo loaded with `meta`
/// ([`load_image_with_metadata`](super::load_image_with_metadata)): PNG, JPEG and TIFF are
/// encoded in its ICC profile and carry it (or sRGB without a profile, as
/// [`ExportOptions::colour`] says), with its EXIF and XMP where the format holds them
/// (see [`super::metadata`]). EXR stays linear sRGB without metadata.
pub fn save_image_with_metadata(
    path: &Path,
    image: &Image,
    opts: &ExportOptions,
    meta: &Metadata,
) -> Result<()> {
    let format = FileFormat::from_path(path)?;
    // The options first: a bad option is refused whatever the image.
    let bits = match format {
        FileFormat::Png => integer_bits(opts.bits, codecs::png::DEFAULT_BITS)?,
        FileFormat::Tiff => integer_bits(opts.bits, codecs::tiff::DEFAULT_BITS)?,
        FileFormat::Jpeg => {
            codecs::jpeg::check_options(opts)?;
            8
        }
        FileFormat::Exr => 32,
    };
    let size = check_raster(path, format, image.width, image.height, image.pixels.len())?;
    let hl = opts.highlights;
    let enc = if format == FileFormat::Exr {
        Encoding::default()
    } else {
        encoding(path, format, opts.colour, meta)?
    };
    match format {
        FileFormat::Png => codecs::png::save(path, image, size, bits, hl, &enc),
        FileFormat::Jpeg => codecs::jpeg::save(path, image, size, opts, &enc),
        FileFormat::Tiff => codecs::tiff::save(path, image, size, bits, hl, &enc),
        FileFormat::Exr => codecs::exr::save(path, image, opts.exr_half),
    }
}

/// Saves a plane as a single-channel `Y`, `f32` OpenEXR file (values as they are). Atomic.
pub fn save_plane_exr(path: &Path, plane: &Plane) -> Result<()> {
    check_plane(path, FileFormat::Exr, plane)?;
    codecs::exr::save_plane(path, plane)
}

/// Saves a plane as a 16-bit gray PNG: values clamped to [0, 1], stored linearly
/// (`round(v · 65535)`, no sRGB curve), so [`load_plane`](super::load_plane) gives them back
/// within 1/131070.
pub fn save_plane_png16(path: &Path, plane: &Plane) -> Result<()> {
    let size = check_plane(path, FileFormat::Png, plane)?;
    codecs::png::save_gray(path, plane, size, 16)
}

/// Saves a mask as an 8-bit gray PNG: coverage clamped to [0, 1], stored linearly
/// (`round(v · 255)`, no sRGB curve), the convention [`load_mask`](super::load_mask) reads
/// back.
pub fn save_mask_png(path: &Path, plane: &Plane) -> Result<()> {
    let size = check_plane(path, FileFormat::Png, plane)?;
    codecs::png::save_gray(path, plane, size, 8)
}

/// `plane` as [`save_mask_png`] then [`load_mask`](super::load_mask) give it back: each
/// coverage on its 8-bit code. An editor that saves a mask takes this in place of its own,
/// so the open document renders as the saved project does.
pub fn mask_as_saved(plane: &Plane) -> Plane {
    Plane {
        data: plane
            .data
            .iter()
            .map(|&v| super::quantise::q8(super::quantise::unit(v)) as f32 / 255.0)
            .collect(),
        ..*plane
    }
}

/// The colour encoding and embedded metadata of an LDR export of a photo with `meta`.
fn encoding<'a>(
    path: &Path,
    format: FileFormat,
    colour: ExportColour,
    meta: &'a Metadata,
) -> Result<Encoding<'a>> {
    let icc = match colour {
        ExportColour::Source => meta.icc.as_deref(),
        ExportColour::Srgb => None,
    };
    let refused = |reason: String| {
        encode_error(
            path,
            format,
            format!("the photo's ICC profile cannot encode the export ({reason}); export as sRGB"),
        )
    };
    let profile = match icc.map(colour::parse) {
        Some(Embedded::Other(p)) => Some(FromLinear::new(&p).map_err(refused)?),
        Some(Embedded::Unusable(r)) => return Err(refused(r)),
        Some(Embedded::Srgb) | None => None,
    };
    Ok(Encoding {
        profile,
        icc,
        exif: meta.exif.as_deref(),
        xmp: meta.xmp.as_deref(),
    })
}

/// PNG and TIFF: 8 or 16 bits per sample, `default` when the options leave it open.
fn integer_bits(bits: Option<u8>, default: u8) -> Result<u8> {
    match bits {
        None => Ok(default),
        Some(b @ (8 | 16)) => Ok(b),
        Some(b) => Err(Error::param("bits", b, "must be 8 or 16")),
    }
}

fn check_plane(path: &Path, format: FileFormat, plane: &Plane) -> Result<(u32, u32)> {
    check_raster(path, format, plane.width, plane.height, plane.data.len())
}

/// Refuses a raster the format cannot hold: empty, with a sample count that does not match
/// its size, or past the format's largest side. Returns the size as the encoders take it.
fn check_raster(
    path: &Path,
    format: FileFormat,
    width: usize,
    height: usize,
    len: usize,
) -> Result<(u32, u32)> {
    if width == 0 || height == 0 {
        return Err(encode_error(
            path,
            format,
            format!("cannot write an empty image ({width}×{height})"),
        ));
    }
    if width.checked_mul(height) != Some(len) {
        return Err(encode_error(
            path,
            format,
            format!("{len} samples for a {width}×{height} raster"),
        ));
    }
    let limit = if format == FileFormat::Jpeg {
        codecs::jpeg::MAX_SIDE
    } else {
        u32::MAX as usize
    };
    if width > limit || height > limit {
        return Err(encode_error(
            path,
            format,
            format!("{width}×{height} exceeds the format's limit of {limit} per side"),
        ));
    }
    Ok((width as u32, height as u32))
}
