//! TIFF: RGB(A) at 8 or 16 bits of sRGB or the photo's ICC profile (tag 34675, XMP in 700), deflate-compressed with the horizontal predictor,
//! alpha marked as straight (unassociated).

use std::path::Path;

use ::tiff::encoder::colortype::{ColorType, RGB16, RGB8, RGBA16, RGBA8};
use ::tiff::encoder::{Compression, DeflateLevel, Predictor, TiffEncoder, TiffValue};
use ::tiff::tags::{ExtraSamples, Tag};
use ::tiff::TiffError;

use super::{encode_error, Encoding};
use crate::error::{Error, Result};
use crate::io::atomic::write_atomic;
use crate::io::format::FileFormat;
use crate::io::quantise::{q16, q8, quantise_colour, unit};
use crate::io::{Highlights, MAX_ICC_BYTES, MAX_METADATA_BYTES};
use crate::raster::Image;

/// Bits per sample when the export options leave it open.
pub(in crate::io) const DEFAULT_BITS: u8 = 16;

fn tiff_error(path: &Path, err: TiffError) -> Error {
    match err {
        TiffError::IoError(e) => Error::io(path, e),
        other => encode_error(path, FileFormat::Tiff, other),
    }
}

fn write<C>(
    path: &Path,
    (w, h): (u32, u32),
    data: &[C::Inner],
    alpha: bool,
    enc: &Encoding,
) -> Result<()>
where
    C: ColorType,
    [C::Inner]: TiffValue,
{
    write_atomic(path, |out| {
        let mut tiff = TiffEncoder::new(out)
            .map_err(|e| tiff_error(path, e))?
            .with_compression(Compression::Deflate(DeflateLevel::Fast))
            .with_predictor(Predictor::Horizontal);
        let mut img = tiff.new_image::<C>(w, h).map_err(|e| tiff_error(path, e))?;
        if alpha {
            // Straight (unassociated) alpha, so other readers do not take it for a 4th colour.
            img.encoder()
                .write_tag(Tag::ExtraSamples, ExtraSamples::UnassociatedAlpha.to_u16())
                .map_err(|e| tiff_error(path, e))?;
        }
        if let Some(icc) = enc.icc {
            // UNDEFINED bytes, as the TIFF/EP and ICC specifications store the profile.
            img.encoder()
                .write_tag(Tag::IccProfile, TiffUndefined(icc))
                .map_err(|e| tiff_error(path, e))?;
        }
        if let Some(xmp) = enc.xmp {
            img.encoder()
                .write_tag(Tag::Unknown(TAG_XMP), xmp)
                .map_err(|e| tiff_error(path, e))?;
        }
        img.write_data(data).map_err(|e| tiff_error(path, e))
    })
}

/// Writes `image` as RGB, or RGBA when it has alpha, at `bits` (8 or 16) per sample, in the
/// colour encoding of `enc`, with its profile and XMP (`libtiff` keeps EXIF in a separate
/// directory, which the `tiff` crate does not write: left out).
pub(in crate::io) fn save(
    path: &Path,
    image: &Image,
    size: (u32, u32),
    bits: u8,
    hl: Highlights,
    enc: &Encoding,
) -> Result<()> {
    let p = enc.profile.as_ref();
    let (a8, a16) = (|a| q8(unit(a)), |a| q16(unit(a)));
    match (bits, image.has_alpha) {
        (8, false) => {
            let buf = quantise_colour(image, 3, p, hl, q8, |_| 0)?;
            write::<RGB8>(path, size, &buf, false, enc)
        }
        (8, true) => {
            let buf = quantise_colour(image, 4, p, hl, q8, a8)?;
            write::<RGBA8>(path, size, &buf, true, enc)
        }
        (_, false) => {
            let buf = quantise_colour(image, 3, p, hl, q16, |_| 0)?;
            write::<RGB16>(path, size, &buf, false, enc)
        }
        (_, true) => {
            let buf = quantise_colour(image, 4, p, hl, q16, a16)?;
            write::<RGBA16>(path, size, &buf, true, enc)
        }
    }
}

/// A file's embedded ICC profile and XMP packet, each if present.
type IccXmp = (Option<Vec<u8>>, Option<Vec<u8>>);

/// The ICC profile and XMP packet of the TIFF at `path`, read with the `tiff` crate (the
/// `image` crate's TIFF decoder gives none back here): each bounded by the decoder's limit on
/// one tag's size, [`MAX_ICC_BYTES`] for the profile (a larger one is an error naming the
/// bound), [`MAX_METADATA_BYTES`] for XMP (a larger one is left out).
pub(in crate::io) fn read_icc_xmp(path: &Path) -> Result<IccXmp> {
    use ::tiff::decoder::{Decoder, Limits};
    let open = |limit: usize| -> Option<Decoder<std::io::BufReader<std::fs::File>>> {
        let f = std::fs::File::open(path).ok()?;
        let mut limits = Limits::default();
        limits.ifd_value_size = limit;
        Decoder::new(std::io::BufReader::new(f))
            .ok()
            .map(|d| d.with_limits(limits))
    };
    let icc = match open(MAX_ICC_BYTES).map(|mut d| d.get_tag_u8_vec(Tag::IccProfile)) {
        Some(Ok(v)) if !v.is_empty() => Some(v),
        Some(Err(TiffError::LimitsExceeded)) => {
            return Err(crate::io::decode::decode_error(
                path,
                FileFormat::Tiff.name(),
                format!(
                    "the embedded ICC profile is more than the {MAX_ICC_BYTES} bytes this \
                     program reads"
                ),
            ))
        }
        _ => None,
    };
    let xmp = open(MAX_METADATA_BYTES)
        .and_then(|mut d| d.get_tag_u8_vec(Tag::Unknown(TAG_XMP)).ok())
        .filter(|v| !v.is_empty());
    Ok((icc, xmp))
}

/// The XMP tag (Adobe's XMP specification, part 3: `XMLPacket`, BYTE).
const TAG_XMP: u16 = 700;

/// Bytes written with the TIFF type UNDEFINED (7) rather than BYTE.
struct TiffUndefined<'a>(&'a [u8]);

impl TiffValue for TiffUndefined<'_> {
    const BYTE_LEN: u8 = 1;
    const FIELD_TYPE: ::tiff::tags::Type = ::tiff::tags::Type::UNDEFINED;

    fn count(&self) -> usize {
        self.0.len()
    }

    fn data(&self) -> std::borrow::Cow<'_, [u8]> {
        std::borrow::Cow::Borrowed(self.0)
    }
}
