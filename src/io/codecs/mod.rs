//! One module per codec, as the `image` crate has: each file holds its format's own checks,
//! options and encoder. PNG, JPEG and TIFF decode through the `image` crate's common path
//! ([`decode_via_image`], EXIF orientation included); OpenEXR reads and writes through the
//! `exr` crate.

pub(super) mod exr;
pub(super) mod jpeg;
pub(super) mod png;
pub(super) mod tiff;

use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use image::{DynamicImage, ImageDecoder, ImageError};

use super::decode::{decode_error, Raw, Samples};
use super::format::FileFormat;
use super::limits::{check_dimensions, check_plausible, MAX_PIXELS};
use crate::error::{Error, Result};

/// Decodes `file` (positioned at its start, `file_len` bytes long) in the `format` its
/// signature `head` names; `layer` names an OpenEXR layer (refused for other formats).
pub(super) fn decode(
    path: &Path,
    file: File,
    file_len: u64,
    head: &[u8],
    format: FileFormat,
    layer: Option<&str>,
) -> Result<Raw> {
    use image::ImageFormat as F;
    if let (Some(l), false) = (layer, format == FileFormat::Exr) {
        return Err(Error::UnsupportedFormat {
            path: path.to_path_buf(),
            reason: format!(
                "layer \"{l}\" asked for, but only OpenEXR files have layers (this is {})",
                format.name()
            ),
        });
    }
    match format {
        FileFormat::Png => {
            png::check_header(path, head, file_len)?;
            decode_via_image(path, file, file_len, format, F::Png)
        }
        FileFormat::Jpeg => decode_via_image(path, file, file_len, format, F::Jpeg),
        FileFormat::Tiff => {
            let mut raw = decode_via_image(path, file, file_len, format, F::Tiff)?;
            let (icc, xmp) = tiff::read_icc_xmp(path)?;
            raw.meta.icc = raw.meta.icc.or(icc);
            raw.meta.xmp = raw.meta.xmp.or(xmp);
            Ok(raw)
        }
        FileFormat::Exr => exr::decode(path, file, file_len, layer),
    }
}

fn map_image_error(
    path: &Path,
    format: FileFormat,
    dims: Option<(u32, u32)>,
    err: ImageError,
) -> Error {
    match err {
        ImageError::Limits(l) => match dims {
            Some((w, h)) => Error::TooLarge {
                path: path.to_path_buf(),
                width: w as u64,
                height: h as u64,
                limit: MAX_PIXELS,
            },
            None => decode_error(path, format.name(), format!("decoder limit exceeded: {l}")),
        },
        ImageError::Unsupported(u) => Error::UnsupportedFormat {
            path: path.to_path_buf(),
            reason: u.to_string(),
        },
        ImageError::IoError(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => decode_error(
            path,
            format.name(),
            "the file is truncated (unexpected end of data)",
        ),
        ImageError::IoError(e) if e.kind() == std::io::ErrorKind::InvalidData => {
            decode_error(path, format.name(), e.to_string())
        }
        ImageError::IoError(e) => Error::io(path, e),
        other => decode_error(path, format.name(), other.to_string()),
    }
}

/// PNG, JPEG or TIFF through the `image` crate: the header's size is checked before the
/// pixels are decoded, the EXIF orientation applied, and the samples kept at their stored
/// depth (8 or 16 bits; float TIFF as `f32`); the ICC profile (bounded), EXIF and XMP kept.
fn decode_via_image(
    path: &Path,
    file: File,
    file_len: u64,
    format: FileFormat,
    image_format: image::ImageFormat,
) -> Result<Raw> {
    let mut reader =
        image::ImageReader::with_format(BufReader::with_capacity(1 << 16, file), image_format);
    let mut limits = image::Limits::default();
    limits.max_image_width = None;
    limits.max_image_height = None;
    // Room for the largest accepted image at 4 × 16 bits plus the decoders' working buffers.
    limits.max_alloc = Some(MAX_PIXELS * 8 + (256 << 20));
    reader.limits(limits);
    let mut decoder = reader
        .into_decoder()
        .map_err(|e| map_image_error(path, format, None, e))?;
    let (w, h) = decoder.dimensions();
    check_dimensions(path, w as u64, h as u64)?;
    check_plausible(path, w as u64, h as u64, file_len)?;
    let icc = super::metadata::read_icc(&mut decoder)
        .map_err(|reason| decode_error(path, format.name(), reason))?;
    let (exif, xmp) = super::metadata::read_exif_xmp(&mut decoder);
    // A broken EXIF block must not prevent loading the pixels: ignore it.
    let orientation = decoder
        .orientation()
        .unwrap_or(image::metadata::Orientation::NoTransforms);
    let mut img = DynamicImage::from_decoder(decoder)
        .map_err(|e| map_image_error(path, format, Some((w, h)), e))?;
    img.apply_orientation(orientation);
    let (width, height) = (img.width() as usize, img.height() as usize);
    let (channels, bits, samples) = match img {
        DynamicImage::ImageLuma8(b) => (1, 8, Samples::U8(b.into_raw())),
        DynamicImage::ImageLumaA8(b) => (2, 8, Samples::U8(b.into_raw())),
        DynamicImage::ImageRgb8(b) => (3, 8, Samples::U8(b.into_raw())),
        DynamicImage::ImageRgba8(b) => (4, 8, Samples::U8(b.into_raw())),
        DynamicImage::ImageLuma16(b) => (1, 16, Samples::U16(b.into_raw())),
        DynamicImage::ImageLumaA16(b) => (2, 16, Samples::U16(b.into_raw())),
        DynamicImage::ImageRgb16(b) => (3, 16, Samples::U16(b.into_raw())),
        DynamicImage::ImageRgba16(b) => (4, 16, Samples::U16(b.into_raw())),
        DynamicImage::ImageRgb32F(b) => (3, 32, Samples::F32(b.into_raw())),
        DynamicImage::ImageRgba32F(b) => (4, 32, Samples::F32(b.into_raw())),
        other => (4, 32, Samples::F32(other.into_rgba32f().into_raw())),
    };
    Ok(Raw {
        width,
        height,
        channels,
        samples,
        format,
        bits,
        meta: super::metadata::Metadata { icc, exif, xmp },
    })
}

/// How an LDR export encodes colour and what it embeds: `profile` converts from linear
/// sRGB (`None`: the sRGB curve); `icc`, `exif`, `xmp` are written where the format can hold
/// them (see [`super::metadata`]).
#[derive(Default)]
pub(in crate::io) struct Encoding<'a> {
    pub profile: Option<super::colour::FromLinear>,
    pub icc: Option<&'a [u8]>,
    pub exif: Option<&'a [u8]>,
    pub xmp: Option<&'a [u8]>,
}

/// An `image` crate encoder's error: an I/O failure stays one, the rest is
/// [`Error::Encode`].
fn map_encode_error(path: &Path, format: FileFormat, err: ImageError) -> Error {
    match err {
        ImageError::IoError(e) => Error::io(path, e),
        other => encode_error(path, format, other),
    }
}

pub(super) fn encode_error(
    path: &Path,
    format: FileFormat,
    reason: impl std::fmt::Display,
) -> Error {
    Error::Encode {
        path: path.to_path_buf(),
        format: format.name(),
        reason: reason.to_string(),
    }
}
