//! A photo's metadata carried from its file to the export: the ICC profile, EXIF (camera,
//! date… with the orientation tag reset to 1, since the loader has already turned the
//! pixels upright) and XMP.
//!
//! Where each is written:
//!
//! | | PNG | JPEG | TIFF | EXR |
//! |---|---|---|---|---|
//! | ICC profile | `iCCP` | `APP2` | tag 34675 | — (linear sRGB) |
//! | EXIF | `eXIf` | `APP1` (up to 65 527 bytes) | — | — |
//! | XMP | `iTXt` `XML:com.adobe.xmp` (UTF-8) | `APP1` (up to 65 502 bytes) | tag 700 | — |
//!
//! An EXIF or XMP block larger than the format can hold in one segment, or a PNG XMP that is
//! not UTF-8, is left out of that export (the pixels and the rest are written).

use image::metadata::Orientation;
use image::ImageDecoder;

use super::colour::MAX_ICC_BYTES;

/// The largest EXIF or XMP block read from a file, in bytes (JPEG holds at most 64 KiB of
/// each; other formats' blocks are rarely larger). A larger block is not kept.
pub const MAX_METADATA_BYTES: usize = 1 << 20;

/// Metadata read with a photo, written again by
/// [`save_image_with_metadata`](super::save_image_with_metadata).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Metadata {
    /// The embedded ICC profile, as stored; only when it was applied on load (see
    /// [`ColourSource`](super::ColourSource)), so an export never tags pixels with a profile
    /// they were not decoded through.
    pub icc: Option<Vec<u8>>,
    /// The EXIF block (a TIFF structure, without JPEG's `Exif\0\0` header), its orientation
    /// tag set to 1.
    pub exif: Option<Vec<u8>>,
    /// The XMP packet.
    pub xmp: Option<Vec<u8>>,
}

impl Metadata {
    /// No metadata at all.
    pub fn is_empty(&self) -> bool {
        self.icc.is_none() && self.exif.is_none() && self.xmp.is_none()
    }
}

/// The profile's bytes (bounded), or why it is refused.
pub(super) fn read_icc(decoder: &mut impl ImageDecoder) -> Result<Option<Vec<u8>>, String> {
    // A broken profile block is treated as none, like a broken EXIF block.
    match decoder.icc_profile().ok().flatten() {
        Some(b) if b.len() > MAX_ICC_BYTES => Err(format!(
            "the embedded ICC profile is {} bytes, more than the {} bytes this program reads",
            b.len(),
            MAX_ICC_BYTES
        )),
        Some(b) if b.is_empty() => Ok(None),
        other => Ok(other),
    }
}

/// EXIF (orientation reset) and XMP; blocks that cannot be read or are past
/// [`MAX_METADATA_BYTES`] are left out, as they never prevent loading the pixels.
pub(super) fn read_exif_xmp(decoder: &mut impl ImageDecoder) -> (Option<Vec<u8>>, Option<Vec<u8>>) {
    let bounded = |b: Option<Vec<u8>>| b.filter(|b| !b.is_empty() && b.len() <= MAX_METADATA_BYTES);
    let exif = bounded(decoder.exif_metadata().ok().flatten()).map(|mut e| {
        // The pixels are turned upright on load; a tag left at 6 would turn them again.
        let _ = Orientation::remove_from_exif_chunk(&mut e);
        e
    });
    let xmp = bounded(decoder.xmp_metadata().ok().flatten());
    (exif, xmp)
}

/// The signature that opens an XMP packet in a JPEG `APP1` segment.
const JPEG_XMP_HEADER: &[u8] = b"http://ns.adobe.com/xap/1.0/\0";

/// The largest EXIF block one JPEG `APP1` segment holds (65 533 bytes less `Exif\0\0`).
pub(super) const JPEG_MAX_EXIF: usize = 65533 - 6;

/// The largest XMP packet one JPEG `APP1` segment holds.
pub(super) const JPEG_MAX_XMP: usize = 65533 - JPEG_XMP_HEADER.len();

/// Inserts an XMP `APP1` segment into an encoded JPEG after its leading `APPn` segments
/// (JFIF, EXIF, ICC), where readers look for it. `xmp` is at most [`JPEG_MAX_XMP`] bytes;
/// a stream that does not start as a JPEG is returned unchanged.
pub(super) fn jpeg_insert_xmp(jpeg: Vec<u8>, xmp: &[u8]) -> Vec<u8> {
    if xmp.len() > JPEG_MAX_XMP || jpeg.len() < 4 || jpeg[..2] != [0xFF, 0xD8] {
        return jpeg;
    }
    // Walk the APPn segments (FF E0 … FF EF), each a marker and a big-endian length.
    let mut at = 2;
    while at + 4 <= jpeg.len() && jpeg[at] == 0xFF && (0xE0..=0xEF).contains(&jpeg[at + 1]) {
        let len = u16::from_be_bytes([jpeg[at + 2], jpeg[at + 3]]) as usize;
        if at + 2 + len > jpeg.len() {
            return jpeg;
        }
        at += 2 + len;
    }
    let seg_len = (2 + JPEG_XMP_HEADER.len() + xmp.len()) as u16;
    let mut out = Vec::with_capacity(jpeg.len() + 2 + seg_len as usize);
    out.extend_from_slice(&jpeg[..at]);
    out.extend_from_slice(&[0xFF, 0xE1]);
    out.extend_from_slice(&seg_len.to_be_bytes());
    out.extend_from_slice(JPEG_XMP_HEADER);
    out.extend_from_slice(xmp);
    out.extend_from_slice(&jpeg[at..]);
    out
}
