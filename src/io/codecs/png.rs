//! PNG: the header checked before the decoder sets up; RGB(A) written at 8 or 16 bits of
//! sRGB or the photo's ICC profile (`iCCP`, with `eXIf` and the XMP `iTXt`), gray planes
//! (masks, depth) at 8 or 16 bits stored linearly.

use std::borrow::Cow;
use std::path::Path;

use super::{encode_error, Encoding};
use crate::error::{Error, Result};
use crate::io::atomic::write_atomic;
use crate::io::format::FileFormat;
use crate::io::limits::{check_dimensions, check_plausible};
use crate::io::quantise::{q16, q8, quantise_colour, quantise_plane, unit};
use crate::io::Highlights;
use crate::raster::{Image, Plane};

/// The iTXt keyword XMP packets are stored under (Adobe's XMP specification, part 3).
const XMP_KEYWORD: &str = "XML:com.adobe.xmp";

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

/// Writes `bytes` (big-endian for 16 bits) through the `png` crate, with the profile, EXIF
/// and XMP of `enc`.
fn write(
    path: &Path,
    (w, h): (u32, u32),
    bytes: &[u8],
    (colour, depth): (png::ColorType, png::BitDepth),
    enc: &Encoding,
) -> Result<()> {
    let err = |e: png::EncodingError| match e {
        png::EncodingError::IoError(e) => Error::io(path, e),
        other => encode_error(path, FileFormat::Png, other),
    };
    write_atomic(path, |out| {
        let mut info = png::Info::with_size(w, h);
        info.color_type = colour;
        info.bit_depth = depth;
        info.icc_profile = enc.icc.map(Cow::Borrowed);
        info.exif_metadata = enc.exif.map(Cow::Borrowed);
        if let Some(xmp) = enc.xmp.and_then(|x| std::str::from_utf8(x).ok()) {
            info.utf8_text
                .push(png::text_metadata::ITXtChunk::new(XMP_KEYWORD, xmp));
        }
        let mut encoder = png::Encoder::with_info(out, info).map_err(err)?;
        encoder.set_compression(png::Compression::Balanced);
        encoder.set_filter(png::Filter::Adaptive);
        let mut writer = encoder.write_header().map_err(err)?;
        writer.write_image_data(bytes).map_err(err)?;
        writer.finish().map_err(err)
    })
}

/// Writes `image` as RGB, or RGBA when it has alpha, at `bits` (8 or 16) per sample, in the
/// colour encoding of `enc` (sRGB or an ICC profile).
pub(in crate::io) fn save(
    path: &Path,
    image: &Image,
    size: (u32, u32),
    bits: u8,
    hl: Highlights,
    enc: &Encoding,
) -> Result<()> {
    use png::{BitDepth as D, ColorType as C};
    let alpha = image.has_alpha;
    let ch = if alpha { 4 } else { 3 };
    let colour = if alpha { C::Rgba } else { C::Rgb };
    let profile = enc.profile.as_ref();
    if bits == 8 {
        let buf = quantise_colour(image, ch, profile, hl, q8, |a| q8(unit(a)))?;
        write(path, size, &buf, (colour, D::Eight), enc)
    } else {
        let buf = quantise_colour(
            image,
            ch,
            profile,
            hl,
            |v| q16(v).to_be_bytes(),
            |a| q16(unit(a)).to_be_bytes(),
        )?;
        write(path, size, buf.as_flattened(), (colour, D::Sixteen), enc)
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
    use png::{BitDepth as D, ColorType as C};
    let none = Encoding::default();
    if bits == 8 {
        let buf = quantise_plane(plane, |v| q8(unit(v)))?;
        write(path, size, &buf, (C::Grayscale, D::Eight), &none)
    } else {
        let buf = quantise_plane(plane, |v| q16(unit(v)).to_be_bytes())?;
        write(
            path,
            size,
            buf.as_flattened(),
            (C::Grayscale, D::Sixteen),
            &none,
        )
    }
}
