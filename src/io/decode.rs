//! The decode core: a file is opened, its format recognised from its first bytes (not its
//! name), and the codec run under `catch_unwind`, giving the file's samples as they are
//! stored ([`Raw`]) for [`super::raw`] to interpret.

use std::fs::{self, File};
use std::io::{Read, Seek, SeekFrom};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

use super::codecs;
use super::colour::ColourSource;
use super::format::FileFormat;
use super::metadata::Metadata;
use crate::error::{panic_message, Error, Result};

/// What was found in a loaded file, beyond its pixels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ImageInfo {
    /// The format recognised from the content.
    pub format: FileFormat,
    /// Bits per stored sample: 8 or 16 (integer), 16 for EXR half, 32 for float (and EXR uint).
    pub bits_per_sample: u8,
    /// Whether the file has an alpha channel.
    pub has_alpha: bool,
    /// Linear, possibly unbounded values (EXR or float TIFF).
    pub hdr: bool,
    /// Number of pixels that held a NaN or ±Inf sample and were sanitised
    /// (by [`Image::sanitize`](crate::Image::sanitize)); always 0 for integer formats.
    pub non_finite: usize,
    /// Channels stored in the file that were read: 1 gray, 2 gray + alpha, 3 RGB, 4 RGBA.
    pub channels: u8,
    /// How the colour samples were interpreted (embedded ICC profile or sRGB).
    pub colour: ColourSource,
}

/// Interleaved samples as the file stores them: 8- or 16-bit integers, or floats.
pub(super) enum Samples {
    U8(Vec<u8>),
    U16(Vec<u16>),
    F32(Vec<f32>),
}

/// A decoded file before colour interpretation: interleaved samples, `channels` per pixel
/// (1 gray, 2 gray + alpha, 3 RGB, 4 RGBA), orientation already applied.
pub(super) struct Raw {
    pub width: usize,
    pub height: usize,
    pub channels: usize,
    pub samples: Samples,
    pub format: FileFormat,
    pub bits: u8,
    /// What the file carries besides its pixels; `icc` as found (bounded, not yet parsed).
    pub meta: Metadata,
}

impl Raw {
    pub fn has_alpha(&self) -> bool {
        self.channels == 2 || self.channels == 4
    }

    pub fn info(&self, non_finite: usize) -> ImageInfo {
        ImageInfo {
            format: self.format,
            bits_per_sample: self.bits,
            has_alpha: self.has_alpha(),
            hdr: matches!(self.samples, Samples::F32(_)),
            non_finite,
            channels: self.channels as u8,
            colour: ColourSource::Untagged,
        }
    }
}

pub(super) fn decode_error(path: &Path, format: &'static str, reason: impl Into<String>) -> Error {
    Error::Decode {
        path: path.to_path_buf(),
        format,
        reason: reason.into(),
    }
}

/// Opens `path` for reading, recognises its format from the first bytes and decodes it.
pub(super) fn decode_raw(path: &Path) -> Result<Raw> {
    decode_raw_layer(path, None)
}

/// [`decode_raw`] of one OpenEXR layer (`None`: the unprefixed channels).
pub(super) fn decode_raw_layer(path: &Path, layer: Option<&str>) -> Result<Raw> {
    let meta = fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if meta.is_dir() {
        return Err(Error::io(
            path,
            std::io::Error::new(
                std::io::ErrorKind::IsADirectory,
                "is a directory, not an image file",
            ),
        ));
    }
    let hint = FileFormat::from_path(path)
        .map(FileFormat::name)
        .unwrap_or("image");
    if meta.len() == 0 {
        return Err(decode_error(path, hint, "the file is empty (0 bytes)"));
    }
    let mut file = File::open(path).map_err(|e| Error::io(path, e))?;
    let mut head = [0u8; 32];
    let mut n = 0;
    while n < head.len() {
        match file.read(&mut head[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(Error::io(path, e)),
        }
    }
    let head = &head[..n];
    let format = FileFormat::from_signature(head).ok_or_else(|| Error::UnsupportedFormat {
        path: path.to_path_buf(),
        reason: "the content is not PNG, JPEG, TIFF or OpenEXR (no known signature)".into(),
    })?;
    file.seek(SeekFrom::Start(0))
        .map_err(|e| Error::io(path, e))?;
    // The length of the file opened, which the codecs' plausibility checks bound by.
    let file_len = file.metadata().map_err(|e| Error::io(path, e))?.len();

    match catch_unwind(AssertUnwindSafe(|| {
        codecs::decode(path, file, file_len, head, format, layer)
    })) {
        Ok(result) => result,
        Err(payload) => Err(decode_error(
            path,
            format.name(),
            format!("the decoder failed: {}", panic_message(&*payload)),
        )),
    }
}
