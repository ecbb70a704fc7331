//! JPEG: always 8-bit RGB (alpha is dropped), at a quality of 1 to 100.

use std::path::Path;

use image::ImageEncoder;

use super::map_encode_error;
use crate::error::{Error, Result};
use crate::io::atomic::write_atomic;
use crate::io::format::FileFormat;
use crate::io::quantise::{encode_colour, q8, quantise};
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

/// Writes the colour of `image` at `opts.jpeg_quality` (checked by [`check_options`]).
pub(in crate::io) fn save(
    path: &Path,
    image: &Image,
    (w, h): (u32, u32),
    opts: &ExportOptions,
) -> Result<()> {
    let hl = opts.highlights;
    let buf = quantise(image, 3, |v| q8(encode_colour(v, hl)), |_| 0)?;
    write_atomic(path, |out| {
        image::codecs::jpeg::JpegEncoder::new_with_quality(out, opts.jpeg_quality)
            .write_image(&buf, w, h, image::ExtendedColorType::Rgb8)
            .map_err(|e| map_encode_error(path, FileFormat::Jpeg, e))
    })
}
