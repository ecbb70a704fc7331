//! JPEG: always 8-bit RGB (alpha is dropped), at a quality of 1 to 100.

use std::path::Path;

use std::io::Write;

use image::ImageEncoder;

use super::{encode_error, map_encode_error, Encoding};
use crate::error::{Error, Result};
use crate::io::atomic::write_atomic;
use crate::io::format::FileFormat;
use crate::io::metadata::{jpeg_insert_xmp, JPEG_MAX_EXIF};
use crate::io::quantise::{q8, quantise_colour};
use crate::io::ExportOptions;
use crate::raster::Image;

/// The largest side a JPEG can hold (its header stores sides in 16 bits).
pub(in crate::io) const MAX_SIDE: usize = 65535;

/// Refuses options a JPEG cannot honour: other than 8 bits, a quality outside 1 to 100.
pub(in crate::io) fn check_options(opts: &ExportOptions) -> Result<()> {
    if let Some(b) = opts.bits.filter(|&b| b != 8) {
        return Err(Error::param("bits", b, "JPEG is always 8 bits per sample"));
    }
    if !(1..=100).contains(&opts.jpeg_quality) {
        return Err(Error::param(
            "jpeg_quality",
            opts.jpeg_quality,
            "must be 1 to 100",
        ));
    }
    Ok(())
}

/// Writes the colour of `image` at `opts.jpeg_quality` (checked by [`check_options`]), in
/// the colour encoding of `enc`, with its profile (`APP2`), EXIF and XMP (`APP1`).
pub(in crate::io) fn save(
    path: &Path,
    image: &Image,
    (w, h): (u32, u32),
    opts: &ExportOptions,
    enc: &Encoding,
) -> Result<()> {
    let hl = opts.highlights;
    let buf = quantise_colour(image, 3, enc.profile.as_ref(), hl, q8, |_| 0)?;
    let mut jpeg = Vec::new();
    let mut encoder =
        image::codecs::jpeg::JpegEncoder::new_with_quality(&mut jpeg, opts.jpeg_quality);
    let unsupported = |e: image::error::UnsupportedError| encode_error(path, FileFormat::Jpeg, e);
    if let Some(icc) = enc.icc {
        encoder.set_icc_profile(icc.to_vec()).map_err(unsupported)?;
    }
    // A larger block would overflow the segment's 16-bit length: left out.
    if let Some(exif) = enc.exif.filter(|e| e.len() <= JPEG_MAX_EXIF) {
        encoder
            .set_exif_metadata(exif.to_vec())
            .map_err(unsupported)?;
    }
    encoder
        .write_image(&buf, w, h, image::ExtendedColorType::Rgb8)
        .map_err(|e| map_encode_error(path, FileFormat::Jpeg, e))?;
    let jpeg = match enc.xmp {
        Some(xmp) => jpeg_insert_xmp(jpeg, xmp),
        None => jpeg,
    };
    write_atomic(path, |out| {
        out.write_all(&jpeg).map_err(|e| Error::io(path, e))
    })
}
