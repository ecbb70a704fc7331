//! PNG: the header checked before the decoder sets up; RGB(A) written at 8 or 16 bits of
//! sRGB, gray planes (masks, depth) at 8 or 16 bits stored linearly.

use std::path::Path;

use image::ImageEncoder;

use super::map_encode_error;
use crate::error::Result;
use crate::io::atomic::write_atomic;
use crate::io::format::FileFormat;
use crate::io::limits::{check_dimensions, check_plausible};
use crate::io::quantise::{encode_colour, q16, q8, quantise, quantise_plane, unit};
use crate::io::Highlights;
use crate::raster::{Image, Plane};

/// Bits per sample when the export options leave it open.
pub(in crate::io) const DEFAULT_BITS: u8 = 8;

/// Refuses a bomb from the file's first bytes `head`: the IHDR chunk, which holds the size,
/// sits at a fixed offset, so this runs before the decoder allocates anything.
pub(in crate::io) fn check_header(path: &Path, head: &[u8], file_len: u64) -> Result<()> {
    if head.len() >= 24 && &head[12..16] == b"IHDR" {
        let w = u32::from_be_bytes([head[16], head[17], head[18], head[19]]);
        let h = u32::from_be_bytes([head[20], head[21], head[22], head[23]]);
        check_dimensions(path, w as u64, h as u64)?;
        check_plausible(path, w as u64, h as u64, file_len)?;
    }
    Ok(())
}

fn write(
    path: &Path,
    (w, h): (u32, u32),
    bytes: &[u8],
    colour: image::ExtendedColorType,
) -> Result<()> {
    write_atomic(path, |out| {
        image::codecs::png::PngEncoder::new(out)
            .write_image(bytes, w, h, colour)
            .map_err(|e| map_encode_error(path, FileFormat::Png, e))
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
    use image::ExtendedColorType as C;
    let alpha = image.has_alpha;
    let ch = if alpha { 4 } else { 3 };
    if bits == 8 {
        let buf = quantise(image, ch, |v| q8(encode_colour(v, hl)), |a| q8(unit(a)))?;
        write(path, size, &buf, if alpha { C::Rgba8 } else { C::Rgb8 })
    } else {
        let buf = quantise(
            image,
            ch,
            |v| q16(encode_colour(v, hl)).to_ne_bytes(),
            |a| q16(unit(a)).to_ne_bytes(),
        )?;
        write(
            path,
            size,
            buf.as_flattened(),
            if alpha { C::Rgba16 } else { C::Rgb16 },
        )
    }
}

/// Writes `plane` as gray at `bits` (8 or 16) per sample: values clamped to [0, 1] and stored
/// linearly, without the sRGB curve (coverage and depth are data, not light).
pub(in crate::io) fn save_gray(
    path: &Path,
    plane: &Plane,
    size: (u32, u32),
    bits: u8,
) -> Result<()> {
    use image::ExtendedColorType as C;
    if bits == 8 {
        write(path, size, &quantise_plane(plane, |v| q8(unit(v)))?, C::L8)
    } else {
        let buf = quantise_plane(plane, |v| q16(unit(v)).to_ne_bytes())?;
        write(path, size, buf.as_flattened(), C::L16)
    }
}
