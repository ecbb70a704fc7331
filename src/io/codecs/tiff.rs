//! TIFF: RGB(A) at 8 or 16 bits of sRGB, deflate-compressed with the horizontal predictor,
//! alpha marked as straight (unassociated).

use std::path::Path;

use ::tiff::encoder::colortype::{ColorType, RGB16, RGB8, RGBA16, RGBA8};
use ::tiff::encoder::{Compression, DeflateLevel, Predictor, TiffEncoder, TiffValue};
use ::tiff::tags::{ExtraSamples, Tag};
use ::tiff::TiffError;

use super::encode_error;
use crate::error::{Error, Result};
use crate::io::atomic::write_atomic;
use crate::io::format::FileFormat;
use crate::io::quantise::{encode_colour, q16, q8, quantise, unit};
use crate::io::Highlights;
use crate::raster::Image;

/// Bits per sample when the export options leave it open.
pub(in crate::io) const DEFAULT_BITS: u8 = 16;

fn tiff_error(path: &Path, err: TiffError) -> Error {
    match err {
        TiffError::IoError(e) => Error::io(path, e),
        other => encode_error(path, FileFormat::Tiff, other),
    }
}

fn write<C>(path: &Path, (w, h): (u32, u32), data: &[C::Inner], alpha: bool) -> Result<()>
where
    C: ColorType,
    [C::Inner]: TiffValue,
{
    write_atomic(path, |out| {
        let mut enc = TiffEncoder::new(out)
            .map_err(|e| tiff_error(path, e))?
            .with_compression(Compression::Deflate(DeflateLevel::Fast))
            .with_predictor(Predictor::Horizontal);
        let mut img = enc.new_image::<C>(w, h).map_err(|e| tiff_error(path, e))?;
        if alpha {
            // Straight (unassociated) alpha, so other readers do not take it for a 4th colour.
            img.encoder()
                .write_tag(Tag::ExtraSamples, ExtraSamples::UnassociatedAlpha.to_u16())
                .map_err(|e| tiff_error(path, e))?;
        }
        img.write_data(data).map_err(|e| tiff_error(path, e))
    })
}

/// Writes `image` as RGB, or RGBA when it has alpha, at `bits` (8 or 16) per sample.
pub(in crate::io) fn save(
    path: &Path,
    image: &Image,
    size: (u32, u32),
    bits: u8,
    hl: Highlights,
) -> Result<()> {
    let c8 = |v| q8(encode_colour(v, hl));
    let c16 = |v| q16(encode_colour(v, hl));
    match (bits, image.has_alpha) {
        (8, false) => write::<RGB8>(path, size, &quantise(image, 3, c8, |_| 0)?, false),
        (8, true) => write::<RGBA8>(path, size, &quantise(image, 4, c8, |a| q8(unit(a)))?, true),
        (_, false) => write::<RGB16>(path, size, &quantise(image, 3, c16, |_| 0)?, false),
        (_, true) => write::<RGBA16>(
            path,
            size,
            &quantise(image, 4, c16, |a| q16(unit(a)))?,
            true,
        ),
    }
}
