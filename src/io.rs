//! Image files in and out: PNG, JPEG, TIFF and OpenEXR, decoded to linear-light `f32`.
//!
//! # Reading
//!
//! [`load_image`] detects the format by the file's **content** (its signature), not its name,
//! so a `.png` that is really a JPEG still loads; a file matching no supported signature is
//! refused with [`Error::UnsupportedFormat`]. Before any pixel buffer is allocated the header
//! is read and the size checked against [`MAX_PIXELS`] ([`Error::TooLarge`]).
//!
//! - PNG, JPEG, TIFF (8 or 16 bits, gray, gray + alpha, RGB, RGBA): the EXIF orientation is
//!   applied, colour samples are decoded from sRGB to linear light with the exact sRGB curve
//!   ([`srgb_to_linear`], through lookup tables), alpha is normalised linearly. Float TIFFs
//!   are taken as linear already.
//! - OpenEXR (half, float or uint samples): values are linear already and kept as they are,
//!   including values above 1 and negative values. Channels are chosen by name (case-insensitive):
//!   `R`,`G`,`B` (+`A`), else `Y` (+`A`), else the first channel of the file, read as gray.
//!   NaN and ±Inf are replaced by [`Image::sanitize`]; [`ImageInfo::non_finite`] says how many
//!   pixels were touched.
//!
//! [`load_mask`] and [`load_plane`] read companion rasters (a mask, a depth map) as **data**:
//! 8/16-bit samples are normalised to [0, 1] without sRGB decoding.
//!
//! Every failure (missing file, directory, empty, truncated or corrupt file) is an [`Error`]
//! naming the path; decoders run under `catch_unwind`, so even a decoder bug surfaces as
//! [`Error::Decode`] rather than a crash.
//!
//! # Writing
//!
//! [`save_image`] picks the format from the extension ([`FileFormat::from_path`]). LDR formats
//! re-encode sRGB ([`linear_to_srgb`]) after the [`Highlights`] treatment of values above 1;
//! negative values clamp to 0. EXR keeps linear values as they are (half or float).
//! Every writer goes through [`write_atomic`]: a temporary file in the destination's folder,
//! fsynced, then renamed over the destination, so a failed export never leaves a half-written
//! file nor destroys the previous one.

use std::fs::{self, File};
use std::io::{BufReader, BufWriter, Read, Seek, SeekFrom};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

use image::{DynamicImage, ImageDecoder, ImageEncoder, ImageError};
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::raster::{Image, Plane, LUMA};

/// The largest image accepted, in pixels: 16384 × 16384 = 268 435 456 (256 Mpx).
///
/// Checked against the file's header before anything is allocated (decompression bombs).
/// An [`Image`] of that size holds 4 GiB of `f32` RGBA, which is about what a 24 GiB machine can
/// edit with the pipeline's working copies; an 8000 × 6000 photo (48 Mpx) is far below it.
pub const MAX_PIXELS: u64 = 16384 * 16384;

/// The most pixels one byte of a file can stand for: DEFLATE (PNG, TIFF, EXR zip) tops out
/// near 1032:1 on 8-bit samples, LZW and PIZ below that.
pub const MAX_PIXELS_PER_BYTE: u64 = 1100;

/// Images up to this many pixels are accepted whatever the file's length (small, very
/// compressible images), so the plausibility check below only bounds large announcements.
pub const PLAUSIBILITY_SLACK_PIXELS: u64 = 1 << 24;

/// Refuses a header announcing more pixels than a file of `file_len` bytes can hold at the
/// best compression any supported format achieves: a tiny file must not make the decoder
/// allocate gigabytes before it finds out that the data is missing.
pub fn check_plausible(path: &Path, width: u64, height: u64, file_len: u64) -> Result<()> {
    let pixels = width.saturating_mul(height);
    let limit = file_len
        .saturating_mul(MAX_PIXELS_PER_BYTE)
        .saturating_add(PLAUSIBILITY_SLACK_PIXELS);
    if pixels > limit {
        return Err(Error::Decode {
            path: path.to_path_buf(),
            format: "image",
            reason: format!(
                "the header announces {width}×{height} pixels but the file holds only {file_len} bytes: truncated or corrupt"
            ),
        });
    }
    Ok(())
}

/// Refuses an image of `width × height` before it is decoded: [`Error::TooLarge`] above
/// [`MAX_PIXELS`], [`Error::Decode`] for an image with no pixels.
pub fn check_dimensions(path: &Path, width: u64, height: u64) -> Result<()> {
    if width == 0 || height == 0 {
        return Err(Error::Decode {
            path: path.to_path_buf(),
            format: "image",
            reason: format!("the header announces an empty image ({width}×{height})"),
        });
    }
    match width.checked_mul(height) {
        Some(n) if n <= MAX_PIXELS => Ok(()),
        _ => Err(Error::TooLarge {
            path: path.to_path_buf(),
            width,
            height,
            limit: MAX_PIXELS,
        }),
    }
}

/// The file formats read and written.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FileFormat {
    Png,
    Jpeg,
    Tiff,
    Exr,
}

impl FileFormat {
    pub const ALL: [FileFormat; 4] = [
        FileFormat::Png,
        FileFormat::Jpeg,
        FileFormat::Tiff,
        FileFormat::Exr,
    ];

    /// The format named by the path's extension, case-insensitive: `png`, `jpg`/`jpeg`,
    /// `tif`/`tiff`, `exr`. Used to choose the output format; input files are recognised by
    /// their content instead.
    pub fn from_path(path: &Path) -> Result<FileFormat> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase());
        match ext.as_deref() {
            Some("png") => Ok(FileFormat::Png),
            Some("jpg") | Some("jpeg") => Ok(FileFormat::Jpeg),
            Some("tif") | Some("tiff") => Ok(FileFormat::Tiff),
            Some("exr") => Ok(FileFormat::Exr),
            Some(other) => Err(Error::UnsupportedFormat {
                path: path.to_path_buf(),
                reason: format!("unknown extension .{other}: use .png, .jpg, .tif or .exr"),
            }),
            None => Err(Error::UnsupportedFormat {
                path: path.to_path_buf(),
                reason: "no file extension: use .png, .jpg, .tif or .exr".into(),
            }),
        }
    }

    /// The format whose signature starts `bytes`, if any.
    pub fn from_signature(bytes: &[u8]) -> Option<FileFormat> {
        const PNG: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A];
        if bytes.starts_with(&PNG) {
            Some(FileFormat::Png)
        } else if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) {
            Some(FileFormat::Jpeg)
        } else if bytes.starts_with(b"II*\0")
            || bytes.starts_with(b"MM\0*")
            || bytes.starts_with(b"II+\0")
            || bytes.starts_with(b"MM\0+")
        {
            Some(FileFormat::Tiff)
        } else if bytes.starts_with(&[0x76, 0x2F, 0x31, 0x01]) {
            Some(FileFormat::Exr)
        } else {
            None
        }
    }

    /// The usual extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            FileFormat::Png => "png",
            FileFormat::Jpeg => "jpg",
            FileFormat::Tiff => "tif",
            FileFormat::Exr => "exr",
        }
    }

    /// A human name, as used in error messages.
    pub fn name(self) -> &'static str {
        match self {
            FileFormat::Png => "PNG",
            FileFormat::Jpeg => "JPEG",
            FileFormat::Tiff => "TIFF",
            FileFormat::Exr => "OpenEXR",
        }
    }

    /// Whether the format stores linear, unbounded values (EXR) rather than 8/16-bit sRGB.
    pub fn is_hdr(self) -> bool {
        self == FileFormat::Exr
    }

    fn image_format(self) -> image::ImageFormat {
        match self {
            FileFormat::Png => image::ImageFormat::Png,
            FileFormat::Jpeg => image::ImageFormat::Jpeg,
            FileFormat::Tiff => image::ImageFormat::Tiff,
            FileFormat::Exr => image::ImageFormat::OpenExr,
        }
    }
}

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
    /// (by [`Image::sanitize`]); always 0 for integer formats.
    pub non_finite: usize,
    /// Channels stored in the file that were read: 1 gray, 2 gray + alpha, 3 RGB, 4 RGBA.
    pub channels: u8,
}

// ---------------------------------------------------------------------------------------------
// sRGB transfer curve
// ---------------------------------------------------------------------------------------------

/// The exact sRGB decoding curve (IEC 61966-2-1): encoded value in [0, 1] to linear light.
#[inline]
pub fn srgb_to_linear(v: f32) -> f32 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// The exact sRGB encoding curve: linear light to encoded value (1 → 1; not clamped).
#[inline]
pub fn linear_to_srgb(v: f32) -> f32 {
    if v <= 0.003_130_8 {
        v * 12.92
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

fn srgb_to_linear_f64(v: f64) -> f64 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear value of each 8-bit sRGB code (computed in `f64`, rounded once).
pub fn srgb8_lut() -> &'static [f32; 256] {
    static LUT: OnceLock<[f32; 256]> = OnceLock::new();
    LUT.get_or_init(|| std::array::from_fn(|i| srgb_to_linear_f64(i as f64 / 255.0) as f32))
}

/// Linear value of each 16-bit sRGB code (256 KiB, built on first use).
pub fn srgb16_lut() -> &'static [f32] {
    static LUT: OnceLock<Vec<f32>> = OnceLock::new();
    LUT.get_or_init(|| {
        (0..65536u32)
            .map(|i| srgb_to_linear_f64(i as f64 / 65535.0) as f32)
            .collect()
    })
}

// ---------------------------------------------------------------------------------------------
// Export options
// ---------------------------------------------------------------------------------------------

/// How linear values above 1 are brought into an 8/16-bit (LDR) file.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum Highlights {
    /// Clamp to [0, 1]: values up to 1 are written exactly as they are (the default, so that
    /// untouched pixels of a photo survive a round trip).
    #[default]
    Clip,
    /// A smooth shoulder on each linear channel before sRGB encoding, with knee `k = 0.8`:
    /// `y = x` for `x ≤ k`, `y = k + (1 − k)·(1 − exp(−(x − k)/(1 − k)))` above. Continuous
    /// with slope 1 at the knee, increasing, asymptote 1 (so 1.0 maps to ≈ 0.926, 2.0 to
    /// ≈ 0.9995). Compresses the top of the range instead of flattening it.
    Rolloff,
}

/// The knee of [`Highlights::Rolloff`].
pub const ROLLOFF_KNEE: f32 = 0.8;

impl Highlights {
    /// The treatment applied to one linear channel value (NaN and negatives give 0; the result
    /// is in [0, 1]).
    #[inline]
    pub fn apply(self, x: f32) -> f32 {
        if x.is_nan() || x <= 0.0 {
            return 0.0;
        }
        match self {
            Highlights::Clip => x.min(1.0),
            Highlights::Rolloff => {
                let k = ROLLOFF_KNEE;
                if x <= k {
                    x
                } else {
                    (k + (1.0 - k) * (1.0 - (-(x - k) / (1.0 - k)).exp())).min(1.0)
                }
            }
        }
    }
}

/// Options of [`save_image`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct ExportOptions {
    /// Bits per sample for PNG and TIFF: `Some(8)` or `Some(16)`; `None` takes the format's
    /// default, PNG 8 and TIFF 16 (writing 16 when the source was 16-bit is the caller's
    /// choice). JPEG is always 8 (`Some(16)` is refused); ignored for EXR (see `exr_half`).
    pub bits: Option<u8>,
    /// EXR samples as `f16` (values beyond ±65504 clamp to it) instead of `f32`.
    pub exr_half: bool,
    /// JPEG quality, 1 to 100.
    pub jpeg_quality: u8,
    /// Treatment of linear values above 1 in LDR formats.
    pub highlights: Highlights,
}

impl Default for ExportOptions {
    fn default() -> Self {
        ExportOptions {
            bits: None,
            exr_half: false,
            jpeg_quality: 92,
            highlights: Highlights::Clip,
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Decoding to raw samples
// ---------------------------------------------------------------------------------------------

enum Samples {
    U8(Vec<u8>),
    U16(Vec<u16>),
    F32(Vec<f32>),
}

/// A decoded file before colour interpretation: interleaved samples, `channels` per pixel
/// (1 gray, 2 gray + alpha, 3 RGB, 4 RGBA), orientation already applied.
struct Raw {
    width: usize,
    height: usize,
    channels: usize,
    samples: Samples,
    format: FileFormat,
    bits: u8,
}

impl Raw {
    fn has_alpha(&self) -> bool {
        self.channels == 2 || self.channels == 4
    }

    fn info(&self, non_finite: usize) -> ImageInfo {
        ImageInfo {
            format: self.format,
            bits_per_sample: self.bits,
            has_alpha: self.has_alpha(),
            hdr: matches!(self.samples, Samples::F32(_)),
            non_finite,
            channels: self.channels as u8,
        }
    }
}

fn decode_error(path: &Path, format: &'static str, reason: impl Into<String>) -> Error {
    Error::Decode {
        path: path.to_path_buf(),
        format,
        reason: reason.into(),
    }
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".into()
    }
}

/// Opens `path` for reading, recognises its format from the first bytes and decodes it.
fn decode_raw(path: &Path) -> Result<Raw> {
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

    match catch_unwind(AssertUnwindSafe(|| match format {
        FileFormat::Exr => decode_exr(path, file),
        _ => decode_ldr(path, file, head, format),
    })) {
        Ok(result) => result,
        Err(payload) => Err(decode_error(
            path,
            format.name(),
            format!("the decoder failed: {}", panic_message(&*payload)),
        )),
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

fn decode_ldr(path: &Path, file: File, head: &[u8], format: FileFormat) -> Result<Raw> {
    let file_len = file.metadata().map_err(|e| Error::io(path, e))?.len();
    // PNG: the IHDR chunk sits at a fixed offset; refuse a bomb before the decoder sets up.
    if format == FileFormat::Png && head.len() >= 24 && &head[12..16] == b"IHDR" {
        let w = u32::from_be_bytes([head[16], head[17], head[18], head[19]]);
        let h = u32::from_be_bytes([head[20], head[21], head[22], head[23]]);
        check_dimensions(path, w as u64, h as u64)?;
        check_plausible(path, w as u64, h as u64, file_len)?;
    }
    let mut reader = image::ImageReader::with_format(
        BufReader::with_capacity(1 << 16, file),
        format.image_format(),
    );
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
    })
}

fn map_exr_error(path: &Path, err: exr::error::Error) -> Error {
    use exr::error::Error as E;
    match err {
        E::NotSupported(what) => Error::UnsupportedFormat {
            path: path.to_path_buf(),
            reason: format!("OpenEXR feature not supported: {what}"),
        },
        E::Io(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => decode_error(
            path,
            "OpenEXR",
            "the file is truncated (unexpected end of data)",
        ),
        E::Io(e) if e.kind() == std::io::ErrorKind::InvalidData => {
            decode_error(path, "OpenEXR", e.to_string())
        }
        E::Io(e) => Error::io(path, e),
        other => decode_error(path, "OpenEXR", other.to_string()),
    }
}

/// Interleaved `f32` storage filled by the EXR reader.
struct ExrBuf {
    width: usize,
    channels: usize,
    data: Vec<f32>,
}

impl ExrBuf {
    fn new(size: exr::math::Vec2<usize>, channels: usize) -> Self {
        ExrBuf {
            width: size.width(),
            channels,
            data: vec![0.0; size.width() * size.height() * channels],
        }
    }

    #[inline]
    fn set(&mut self, pos: exr::math::Vec2<usize>, values: &[f32]) {
        let i = (pos.y() * self.width + pos.x()) * self.channels;
        self.data[i..i + values.len()].copy_from_slice(values);
    }
}

fn decode_exr(path: &Path, file: File) -> Result<Raw> {
    use crate::error::Error;
    use exr::prelude::*;

    let file_len = file.metadata().map_err(|e| Error::io(path, e))?.len();
    let meta = exr::meta::MetaData::read_from_buffered(BufReader::new(file), false)
        .map_err(|e| map_exr_error(path, e))?;
    for header in meta.headers.iter() {
        let (w, h) = (
            header.layer_size.width() as u64,
            header.layer_size.height() as u64,
        );
        check_dimensions(path, w, h)?;
        check_plausible(path, w, h, file_len)?;
    }
    let header = meta
        .headers
        .iter()
        .find(|h| !h.deep)
        .ok_or_else(|| Error::UnsupportedFormat {
            path: path.to_path_buf(),
            reason: "the OpenEXR file holds only deep data".into(),
        })?;
    let list = &header.channels.list;
    let find = |name: &str| {
        list.iter()
            .find(|c| c.name.to_string().eq_ignore_ascii_case(name))
    };
    let chosen: Vec<&exr::meta::attribute::ChannelDescription> =
        match (find("R"), find("G"), find("B"), find("Y"), find("A")) {
            (Some(r), Some(g), Some(b), _, a) => [Some(r), Some(g), Some(b), a]
                .into_iter()
                .flatten()
                .collect(),
            (_, _, _, Some(y), a) => [Some(y), a].into_iter().flatten().collect(),
            _ => list.first().into_iter().collect(),
        };
    if chosen.is_empty() {
        return Err(decode_error(path, "OpenEXR", "the file has no channel"));
    }
    if let Some(c) = chosen.iter().find(|c| c.sampling != Vec2(1, 1)) {
        return Err(Error::UnsupportedFormat {
            path: path.to_path_buf(),
            reason: format!(
                "OpenEXR channel {} is subsampled, which is not supported",
                c.name
            ),
        });
    }
    let bits = match chosen[0].sample_type {
        SampleType::F16 => 16,
        SampleType::F32 | SampleType::U32 => 32,
    };
    let names: Vec<Text> = chosen.iter().map(|c| c.name.clone()).collect();
    let n = names.len();
    let (width, height) = (header.layer_size.width(), header.layer_size.height());

    let base = read()
        .no_deep_data()
        .largest_resolution_level()
        .specific_channels();
    let buf: ExrBuf = match n {
        4 => base
            .required(names[0].clone())
            .required(names[1].clone())
            .required(names[2].clone())
            .required(names[3].clone())
            .collect_pixels(
                |size, _| ExrBuf::new(size, 4),
                |b: &mut ExrBuf, p, (r, g, bl, a): (f32, f32, f32, f32)| b.set(p, &[r, g, bl, a]),
            )
            .first_valid_layer()
            .all_attributes()
            .from_file(path)
            .map(|img| img.layer_data.channel_data.pixels),
        3 => base
            .required(names[0].clone())
            .required(names[1].clone())
            .required(names[2].clone())
            .collect_pixels(
                |size, _| ExrBuf::new(size, 3),
                |b: &mut ExrBuf, p, (r, g, bl): (f32, f32, f32)| b.set(p, &[r, g, bl]),
            )
            .first_valid_layer()
            .all_attributes()
            .from_file(path)
            .map(|img| img.layer_data.channel_data.pixels),
        2 => base
            .required(names[0].clone())
            .required(names[1].clone())
            .collect_pixels(
                |size, _| ExrBuf::new(size, 2),
                |b: &mut ExrBuf, p, (y, a): (f32, f32)| b.set(p, &[y, a]),
            )
            .first_valid_layer()
            .all_attributes()
            .from_file(path)
            .map(|img| img.layer_data.channel_data.pixels),
        _ => base
            .required(names[0].clone())
            .collect_pixels(
                |size, _| ExrBuf::new(size, 1),
                |b: &mut ExrBuf, p, (y,): (f32,)| b.set(p, &[y]),
            )
            .first_valid_layer()
            .all_attributes()
            .from_file(path)
            .map(|img| img.layer_data.channel_data.pixels),
    }
    .map_err(|e| map_exr_error(path, e))?;
    if buf.data.len() != width * height * n {
        return Err(decode_error(
            path,
            "OpenEXR",
            "the layer read does not match the header's size",
        ));
    }
    Ok(Raw {
        width,
        height,
        channels: n,
        samples: Samples::F32(buf.data),
        format: FileFormat::Exr,
        bits,
    })
}

// ---------------------------------------------------------------------------------------------
// Raw samples to engine rasters
// ---------------------------------------------------------------------------------------------

/// Fills `pixels` row by row (in parallel) from interleaved samples.
fn expand_rows<T: Copy + Sync>(
    raw: &[T],
    width: usize,
    channels: usize,
    colour: impl Fn(T) -> f32 + Sync,
    alpha: impl Fn(T) -> f32 + Sync,
) -> Vec<[f32; 4]> {
    let mut pixels = vec![[0.0f32; 4]; raw.len() / channels];
    pixels
        .par_chunks_mut(width.max(1))
        .zip(raw.par_chunks(width.max(1) * channels))
        .for_each(|(out, src)| {
            for (p, s) in out.iter_mut().zip(src.chunks_exact(channels)) {
                *p = match channels {
                    1 => {
                        let g = colour(s[0]);
                        [g, g, g, 1.0]
                    }
                    2 => {
                        let g = colour(s[0]);
                        [g, g, g, alpha(s[1])]
                    }
                    3 => [colour(s[0]), colour(s[1]), colour(s[2]), 1.0],
                    _ => [colour(s[0]), colour(s[1]), colour(s[2]), alpha(s[3])],
                };
            }
        });
    pixels
}

fn raw_to_image(raw: Raw) -> (Image, ImageInfo) {
    let (w, c) = (raw.width, raw.channels);
    let pixels = match &raw.samples {
        Samples::U8(s) => {
            let lut = srgb8_lut();
            expand_rows(s, w, c, |v| lut[v as usize], |v| v as f32 / 255.0)
        }
        Samples::U16(s) => {
            let lut = srgb16_lut();
            expand_rows(s, w, c, |v| lut[v as usize], |v| v as f32 / 65535.0)
        }
        Samples::F32(s) => expand_rows(s, w, c, |v| v, |v| v),
    };
    let mut image = Image {
        width: raw.width,
        height: raw.height,
        pixels,
        has_alpha: raw.has_alpha(),
    };
    let non_finite = if matches!(raw.samples, Samples::F32(_)) {
        image.sanitize()
    } else {
        0
    };
    let info = raw.info(non_finite);
    (image, info)
}

/// One value per pixel from interleaved samples: `f` sees the pixel's samples normalised
/// (integers to [0, 1], no transfer curve; floats as they are).
fn raw_to_plane(raw: &Raw, f: impl Fn(&[f32]) -> f32 + Sync) -> Plane {
    fn go<T: Copy + Sync>(
        s: &[T],
        width: usize,
        channels: usize,
        norm: impl Fn(T) -> f32 + Sync,
        f: impl Fn(&[f32]) -> f32 + Sync,
    ) -> Vec<f32> {
        let mut data = vec![0.0f32; s.len() / channels];
        data.par_chunks_mut(width.max(1))
            .zip(s.par_chunks(width.max(1) * channels))
            .for_each(|(out, src)| {
                let mut px = [0.0f32; 4];
                for (o, s) in out.iter_mut().zip(src.chunks_exact(channels)) {
                    for (p, &v) in px.iter_mut().zip(s) {
                        *p = norm(v);
                    }
                    *o = f(&px[..channels]);
                }
            });
        data
    }
    let data = match &raw.samples {
        Samples::U8(s) => go(s, raw.width, raw.channels, |v| v as f32 / 255.0, f),
        Samples::U16(s) => go(s, raw.width, raw.channels, |v| v as f32 / 65535.0, f),
        Samples::F32(s) => go(s, raw.width, raw.channels, |v| v, f),
    };
    Plane {
        width: raw.width,
        height: raw.height,
        data,
    }
}

/// NaN → 0, +Inf → the largest finite value, −Inf → 0 (as [`Image::sanitize`]).
fn sanitize_plane(plane: &mut Plane) -> usize {
    let max_finite = plane
        .data
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0f32, f32::max);
    let mut bad = 0;
    for v in &mut plane.data {
        if !v.is_finite() {
            bad += 1;
            *v = if *v == f32::INFINITY { max_finite } else { 0.0 };
        }
    }
    bad
}

/// Whether the colour channels (all but alpha) are the same at every pixel.
fn colour_is_constant(raw: &Raw) -> bool {
    fn go<T: PartialEq + Copy + Sync>(s: &[T], channels: usize) -> bool {
        let colour = channels - 1;
        let first = &s[..colour];
        s.par_chunks(channels * 4096)
            .all(|block| block.chunks_exact(channels).all(|p| &p[..colour] == first))
    }
    if !raw.has_alpha() || raw.width * raw.height == 0 {
        return false;
    }
    match &raw.samples {
        Samples::U8(s) => go(s, raw.channels),
        Samples::U16(s) => go(s, raw.channels),
        Samples::F32(s) => go(s, raw.channels),
    }
}

#[inline]
fn luma_of(px: &[f32]) -> f32 {
    match px.len() {
        1 | 2 => px[0],
        _ => LUMA[0] * px[0] + LUMA[1] * px[1] + LUMA[2] * px[2],
    }
}

// ---------------------------------------------------------------------------------------------
// Public loaders
// ---------------------------------------------------------------------------------------------

/// Loads a photo as linear-light RGBA (see the [module documentation](self) for the rules).
pub fn load_image(path: &Path) -> Result<(Image, ImageInfo)> {
    let raw = decode_raw(path)?;
    Ok(raw_to_image(raw))
}

/// Loads a mask: white (1) = object, anti-aliased edges allowed, values in [0, 1].
///
/// A mask is **coverage, not light**: 8/16-bit samples are normalised (`v / 255`, `v / 65535`)
/// without sRGB decoding, so a painted 50 % gray (128) means half coverage. Which samples:
/// - gray: the gray value; RGB: Rec. 709 luminance of the stored values;
/// - with alpha, when the colour is the same at every pixel (white paint on transparency):
///   the alpha; otherwise the gray/luminance multiplied by alpha;
/// - EXR / float: the values clamped to [0, 1], NaN as 0.
///
/// `expected`: the image's (width, height); a different size is [`Error::SizeMismatch`].
pub fn load_mask(path: &Path, expected: Option<(usize, usize)>) -> Result<Plane> {
    let raw = decode_raw(path)?;
    if let Some((want_w, want_h)) = expected {
        if (raw.width, raw.height) != (want_w, want_h) {
            return Err(Error::SizeMismatch {
                what: format!("mask {}", path.display()),
                got_w: raw.width,
                got_h: raw.height,
                want_w,
                want_h,
            });
        }
    }
    let use_alpha = colour_is_constant(&raw);
    let mut plane = raw_to_plane(&raw, |px| {
        let v = if use_alpha {
            px[px.len() - 1]
        } else if px.len() == 2 || px.len() == 4 {
            luma_of(px) * px[px.len() - 1]
        } else {
            luma_of(px)
        };
        unit(v)
    });
    sanitize_plane(&mut plane);
    Ok(plane)
}

/// Loads a depth map (or any data raster) "as is".
///
/// A depth map is **data, not light**: 8/16-bit samples are normalised to [0, 1] (`v / 255`,
/// `v / 65535`) without sRGB decoding; float samples (EXR, float TIFF) are kept as they are.
/// A single channel (gray, or gray + alpha) gives its value; colour gives the Rec. 709
/// luminance of the stored (normalised) values. Alpha is ignored. NaN becomes 0, +Inf the
/// largest finite value, −Inf 0.
pub fn load_plane(path: &Path) -> Result<Plane> {
    let raw = decode_raw(path)?;
    let mut plane = raw_to_plane(&raw, luma_of);
    sanitize_plane(&mut plane);
    Ok(plane)
}

// ---------------------------------------------------------------------------------------------
// Atomic writes
// ---------------------------------------------------------------------------------------------

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Removes the temporary file unless disarmed (also on panic inside the writer).
struct TempGuard {
    path: Option<PathBuf>,
}

impl Drop for TempGuard {
    fn drop(&mut self) {
        if let Some(p) = self.path.take() {
            let _ = fs::remove_file(p);
        }
    }
}

/// Writes `path` atomically: `write` fills a temporary file `.{name}.tmp-{pid}-{n}` in the same
/// folder, which is flushed, fsynced and renamed over `path`. On any failure (including a panic
/// in `write`) the temporary file is removed and a previous file at `path` is left untouched.
/// The new file takes the permissions of the file it replaces. A symbolic link at `path` is
/// replaced by a regular file.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<()>,
) -> Result<()> {
    write_atomic_with_hook(path, write, |_| Ok(()))
}

/// [`write_atomic`] with `before_rename` called on the complete, fsynced temporary file just
/// before the rename: a test seam to inject failures at the last step.
#[doc(hidden)]
pub fn write_atomic_with_hook(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<()>,
    before_rename: impl FnOnce(&Path) -> Result<()>,
) -> Result<()> {
    let name = path.file_name().ok_or_else(|| {
        Error::io(
            path,
            std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file name"),
        )
    })?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let counter = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    let mut temp_name = std::ffi::OsString::from(".");
    temp_name.push(name);
    temp_name.push(format!(".tmp-{}-{}", std::process::id(), counter));
    let temp = dir.join(temp_name);

    let file = fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&temp)
        .map_err(|e| Error::io(path, e))?;
    let mut guard = TempGuard {
        path: Some(temp.clone()),
    };
    if let Ok(meta) = fs::metadata(path) {
        if meta.is_file() {
            let _ = fs::set_permissions(&temp, meta.permissions());
        }
    }
    let mut writer = BufWriter::with_capacity(1 << 20, file);
    write(&mut writer)?;
    let file = writer
        .into_inner()
        .map_err(|e| Error::io(path, e.into_error()))?;
    file.sync_all().map_err(|e| Error::io(path, e))?;
    drop(file);
    before_rename(&temp)?;
    fs::rename(&temp, path).map_err(|e| Error::io(path, e))?;
    guard.path = None;
    // Make the rename itself durable (best effort: not every platform can open a folder).
    #[cfg(unix)]
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Encoding
// ---------------------------------------------------------------------------------------------

#[inline]
fn encode_colour(v: f32, highlights: Highlights) -> f32 {
    linear_to_srgb(highlights.apply(v)).clamp(0.0, 1.0)
}

/// Clamps to [0, 1], NaN to 0.
#[inline]
fn unit(v: f32) -> f32 {
    if v.is_nan() {
        0.0
    } else {
        v.clamp(0.0, 1.0)
    }
}

#[inline]
fn q8(v: f32) -> u8 {
    (v * 255.0 + 0.5) as u8
}

#[inline]
fn q16(v: f32) -> u16 {
    (v * 65535.0 + 0.5) as u16
}

/// Quantises the image row by row (in parallel) into `channels` (3 or 4) samples per pixel.
fn quantise<T: Copy + Default + Send>(
    image: &Image,
    channels: usize,
    colour: impl Fn(f32) -> T + Sync,
    alpha: impl Fn(f32) -> T + Sync,
) -> Vec<T> {
    let mut out = vec![T::default(); image.pixels.len() * channels];
    out.par_chunks_mut(image.width.max(1) * channels)
        .zip(image.pixels.par_chunks(image.width.max(1)))
        .for_each(|(o, row)| {
            for (o, p) in o.chunks_exact_mut(channels).zip(row) {
                o[0] = colour(p[0]);
                o[1] = colour(p[1]);
                o[2] = colour(p[2]);
                if channels == 4 {
                    o[3] = alpha(p[3]);
                }
            }
        });
    out
}

fn quantise_plane<T: Copy + Default + Send>(plane: &Plane, f: impl Fn(f32) -> T + Sync) -> Vec<T> {
    let mut out = vec![T::default(); plane.data.len()];
    out.par_chunks_mut(1 << 16)
        .zip(plane.data.par_chunks(1 << 16))
        .for_each(|(o, s)| {
            for (o, &v) in o.iter_mut().zip(s) {
                *o = f(v);
            }
        });
    out
}

fn encode_error(path: &Path, format: FileFormat, reason: impl std::fmt::Display) -> Error {
    Error::Encode {
        path: path.to_path_buf(),
        format: format.name(),
        reason: reason.to_string(),
    }
}

fn map_encode_error(path: &Path, format: FileFormat, err: ImageError) -> Error {
    match err {
        ImageError::IoError(e) => Error::io(path, e),
        other => encode_error(path, format, other),
    }
}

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
        65535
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

fn write_png(
    path: &Path,
    w: u32,
    h: u32,
    bytes: &[u8],
    colour: image::ExtendedColorType,
) -> Result<()> {
    write_atomic(path, |out| {
        image::codecs::png::PngEncoder::new(out)
            .write_image(bytes, w, h, colour)
            .map_err(|e| map_encode_error(path, FileFormat::Png, e))
    })
}

fn tiff_error(path: &Path, err: tiff::TiffError) -> Error {
    match err {
        tiff::TiffError::IoError(e) => Error::io(path, e),
        other => encode_error(path, FileFormat::Tiff, other),
    }
}

fn write_tiff<C>(path: &Path, w: u32, h: u32, data: &[C::Inner], alpha: bool) -> Result<()>
where
    C: tiff::encoder::colortype::ColorType,
    [C::Inner]: tiff::encoder::TiffValue,
{
    use tiff::encoder::{Compression, DeflateLevel, Predictor, TiffEncoder};
    write_atomic(path, |out| {
        let mut enc = TiffEncoder::new(out)
            .map_err(|e| tiff_error(path, e))?
            .with_compression(Compression::Deflate(DeflateLevel::Fast))
            .with_predictor(Predictor::Horizontal);
        let mut img = enc.new_image::<C>(w, h).map_err(|e| tiff_error(path, e))?;
        if alpha {
            // Straight (unassociated) alpha, so other readers do not take it for a 4th colour.
            img.encoder()
                .write_tag(
                    tiff::tags::Tag::ExtraSamples,
                    tiff::tags::ExtraSamples::UnassociatedAlpha.to_u16(),
                )
                .map_err(|e| tiff_error(path, e))?;
        }
        img.write_data(data).map_err(|e| tiff_error(path, e))
    })
}

/// Saves `image` (linear RGBA) to `path`, in the format named by its extension; see the
/// [module documentation](self) and [`ExportOptions`]. Writes RGBA when `image.has_alpha`
/// (except JPEG, which has no alpha: it is dropped), RGB otherwise. Atomic ([`write_atomic`]).
pub fn save_image(path: &Path, image: &Image, opts: &ExportOptions) -> Result<()> {
    use image::ExtendedColorType as C;
    let format = FileFormat::from_path(path)?;
    let bits = match (format, opts.bits) {
        (FileFormat::Png, None) | (FileFormat::Jpeg, None) => 8,
        (FileFormat::Tiff, None) => 16,
        (FileFormat::Exr, _) => 32,
        (FileFormat::Jpeg, Some(8)) => 8,
        (FileFormat::Jpeg, Some(b)) => {
            return Err(Error::param("bits", b, "JPEG is always 8 bits per sample"));
        }
        (_, Some(b @ (8 | 16))) => b,
        (_, Some(b)) => return Err(Error::param("bits", b, "must be 8 or 16")),
    };
    if format == FileFormat::Jpeg && !(1..=100).contains(&opts.jpeg_quality) {
        return Err(Error::param(
            "jpeg_quality",
            opts.jpeg_quality,
            "must be 1 to 100",
        ));
    }
    let (w, h) = check_raster(path, format, image.width, image.height, image.pixels.len())?;
    let hl = opts.highlights;
    let alpha = image.has_alpha;
    let ch = if alpha { 4 } else { 3 };
    match format {
        FileFormat::Png => {
            if bits == 8 {
                let buf = quantise(image, ch, |v| q8(encode_colour(v, hl)), |a| q8(unit(a)));
                write_png(path, w, h, &buf, if alpha { C::Rgba8 } else { C::Rgb8 })
            } else {
                let buf = quantise(
                    image,
                    ch,
                    |v| q16(encode_colour(v, hl)).to_ne_bytes(),
                    |a| q16(unit(a)).to_ne_bytes(),
                );
                write_png(
                    path,
                    w,
                    h,
                    buf.as_flattened(),
                    if alpha { C::Rgba16 } else { C::Rgb16 },
                )
            }
        }
        FileFormat::Jpeg => {
            let buf = quantise(image, 3, |v| q8(encode_colour(v, hl)), |_| 0);
            write_atomic(path, |out| {
                image::codecs::jpeg::JpegEncoder::new_with_quality(out, opts.jpeg_quality)
                    .write_image(&buf, w, h, C::Rgb8)
                    .map_err(|e| map_encode_error(path, format, e))
            })
        }
        FileFormat::Tiff => {
            use tiff::encoder::colortype::{RGB16, RGB8, RGBA16, RGBA8};
            let c8 = |v| q8(encode_colour(v, hl));
            let c16 = |v| q16(encode_colour(v, hl));
            match (bits, alpha) {
                (8, false) => write_tiff::<RGB8>(path, w, h, &quantise(image, 3, c8, |_| 0), false),
                (8, true) => {
                    write_tiff::<RGBA8>(path, w, h, &quantise(image, 4, c8, |a| q8(unit(a))), true)
                }
                (_, false) => {
                    write_tiff::<RGB16>(path, w, h, &quantise(image, 3, c16, |_| 0), false)
                }
                (_, true) => write_tiff::<RGBA16>(
                    path,
                    w,
                    h,
                    &quantise(image, 4, c16, |a| q16(unit(a))),
                    true,
                ),
            }
        }
        FileFormat::Exr => write_exr(path, image, opts.exr_half),
    }
}

fn exr_write_error(path: &Path, err: exr::error::Error) -> Error {
    match err {
        exr::error::Error::Io(e) => Error::io(path, e),
        other => encode_error(path, FileFormat::Exr, other),
    }
}

#[inline]
fn to_half(v: f32) -> half::f16 {
    // Finite values beyond the half range clamp instead of turning into infinities.
    if v.is_finite() {
        half::f16::from_f32(v.clamp(-65504.0, 65504.0))
    } else {
        half::f16::from_f32(v)
    }
}

/// PIZ (lossless wavelet) on scan lines: on 24 Mpx float RGB about 3× faster to write and 3×
/// smaller than ZIP, and scan lines are read by every OpenEXR reader.
fn exr_encoding() -> exr::prelude::Encoding {
    use exr::prelude::{Blocks, Compression, Encoding, LineOrder};
    Encoding {
        compression: Compression::PIZ,
        blocks: Blocks::ScanLines,
        line_order: LineOrder::Increasing,
    }
}

fn write_exr(path: &Path, image: &Image, half_float: bool) -> Result<()> {
    use exr::prelude::{SpecificChannels, Vec2, WritableImage};
    let (w, h) = (image.width, image.height);
    let px = &image.pixels;
    let at = move |p: Vec2<usize>| px[p.y() * w + p.x()];
    let enc = exr_encoding();
    write_atomic(path, |out| {
        let result = match (image.has_alpha, half_float) {
            (true, true) => exr::image::Image::from_encoded_channels(
                (w, h),
                enc,
                SpecificChannels::rgba(|p| {
                    let v = at(p);
                    (to_half(v[0]), to_half(v[1]), to_half(v[2]), to_half(v[3]))
                }),
            )
            .write()
            .to_buffered(out),
            (true, false) => exr::image::Image::from_encoded_channels(
                (w, h),
                enc,
                SpecificChannels::rgba(|p| {
                    let v = at(p);
                    (v[0], v[1], v[2], v[3])
                }),
            )
            .write()
            .to_buffered(out),
            (false, true) => exr::image::Image::from_encoded_channels(
                (w, h),
                enc,
                SpecificChannels::rgb(|p| {
                    let v = at(p);
                    (to_half(v[0]), to_half(v[1]), to_half(v[2]))
                }),
            )
            .write()
            .to_buffered(out),
            (false, false) => exr::image::Image::from_encoded_channels(
                (w, h),
                enc,
                SpecificChannels::rgb(|p| {
                    let v = at(p);
                    (v[0], v[1], v[2])
                }),
            )
            .write()
            .to_buffered(out),
        };
        result.map_err(|e| exr_write_error(path, e))
    })
}

/// Saves a plane as a single-channel `Y`, `f32` OpenEXR file (values as they are). Atomic.
pub fn save_plane_exr(path: &Path, plane: &Plane) -> Result<()> {
    use exr::prelude::{SpecificChannels, Vec2, WritableImage};
    check_raster(
        path,
        FileFormat::Exr,
        plane.width,
        plane.height,
        plane.data.len(),
    )?;
    let (w, h) = (plane.width, plane.height);
    let data = &plane.data;
    write_atomic(path, |out| {
        exr::image::Image::from_encoded_channels(
            (w, h),
            exr_encoding(),
            SpecificChannels::build()
                .with_channel("Y")
                .with_pixel_fn(|p: Vec2<usize>| (data[p.y() * w + p.x()],)),
        )
        .write()
        .to_buffered(out)
        .map_err(|e| exr_write_error(path, e))
    })
}

/// Saves a plane as a 16-bit gray PNG: values clamped to [0, 1], stored linearly
/// (`round(v · 65535)`, no sRGB curve), so [`load_plane`] gives them back within 1/131070.
pub fn save_plane_png16(path: &Path, plane: &Plane) -> Result<()> {
    let (w, h) = check_raster(
        path,
        FileFormat::Png,
        plane.width,
        plane.height,
        plane.data.len(),
    )?;
    let buf = quantise_plane(plane, |v| q16(unit(v)).to_ne_bytes());
    write_png(
        path,
        w,
        h,
        buf.as_flattened(),
        image::ExtendedColorType::L16,
    )
}

/// Saves a mask as an 8-bit gray PNG: coverage clamped to [0, 1], stored linearly
/// (`round(v · 255)`, no sRGB curve), the convention [`load_mask`] reads back.
pub fn save_mask_png(path: &Path, plane: &Plane) -> Result<()> {
    let (w, h) = check_raster(
        path,
        FileFormat::Png,
        plane.width,
        plane.height,
        plane.data.len(),
    )?;
    let buf = quantise_plane(plane, |v| q8(unit(v)));
    write_png(path, w, h, &buf, image::ExtendedColorType::L8)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;
    use std::path::PathBuf;

    fn dir() -> tempfile::TempDir {
        tempfile::tempdir().unwrap()
    }

    /// A test image whose colour values are exact 8-bit sRGB codes (so 8-bit round trips are
    /// exact), with an alpha ramp.
    fn coded_image(w: usize, h: usize, alpha: bool) -> Image {
        let lut = srgb8_lut();
        let mut img = Image::from_fn(w, h, |x, y| {
            let c = |k: usize| lut[(x * 37 + y * 91 + k * 53) % 256];
            [c(0), c(1), c(2), ((x * 7 + y * 3) % 256) as f32 / 255.0]
        });
        img.has_alpha = alpha;
        if !alpha {
            for p in &mut img.pixels {
                p[3] = 1.0;
            }
        }
        img
    }

    fn smooth_image(w: usize, h: usize) -> Image {
        Image::from_fn(w, h, |x, y| {
            let u = x as f32 / w as f32;
            let v = y as f32 / h as f32;
            [u * u, v * 0.8, 0.25 + 0.5 * u * v, 1.0]
        })
    }

    fn max_diff(a: &Image, b: &Image) -> f32 {
        assert_eq!((a.width, a.height), (b.width, b.height));
        a.pixels
            .iter()
            .zip(&b.pixels)
            .flat_map(|(p, q)| (0..4).map(move |c| (p[c] - q[c]).abs()))
            .fold(0.0, f32::max)
    }

    fn crc32(bytes: &[u8]) -> u32 {
        let mut crc = 0xFFFF_FFFFu32;
        for &b in bytes {
            crc ^= b as u32;
            for _ in 0..8 {
                crc = if crc & 1 != 0 {
                    (crc >> 1) ^ 0xEDB8_8320
                } else {
                    crc >> 1
                };
            }
        }
        !crc
    }

    fn png_chunk(kind: &[u8; 4], data: &[u8]) -> Vec<u8> {
        let mut out = (data.len() as u32).to_be_bytes().to_vec();
        let mut body = kind.to_vec();
        body.extend_from_slice(data);
        out.extend_from_slice(&body);
        out.extend_from_slice(&crc32(&body).to_be_bytes());
        out
    }

    /// A big-endian TIFF/EXIF block holding only the orientation tag.
    fn exif_orientation(value: u16) -> Vec<u8> {
        let mut t = b"MM\0\x2a".to_vec();
        t.extend_from_slice(&8u32.to_be_bytes());
        t.extend_from_slice(&1u16.to_be_bytes());
        t.extend_from_slice(&0x0112u16.to_be_bytes());
        t.extend_from_slice(&3u16.to_be_bytes());
        t.extend_from_slice(&1u32.to_be_bytes());
        t.extend_from_slice(&value.to_be_bytes());
        t.extend_from_slice(&[0, 0]);
        t.extend_from_slice(&0u32.to_be_bytes());
        t
    }

    fn save_raw(path: &Path, buf: &[u8], w: u32, h: u32, colour: image::ExtendedColorType) {
        let fmt = match FileFormat::from_path(path).unwrap() {
            FileFormat::Png => image::ImageFormat::Png,
            FileFormat::Tiff => image::ImageFormat::Tiff,
            FileFormat::Jpeg => image::ImageFormat::Jpeg,
            FileFormat::Exr => unreachable!(),
        };
        image::save_buffer_with_format(path, buf, w, h, colour, fmt).unwrap();
    }

    fn assert_err_names_path(err: &Error, path: &Path) {
        let msg = err.to_string();
        assert!(
            msg.contains(&path.display().to_string()),
            "error message {msg:?} does not name {}",
            path.display()
        );
    }

    // --- sRGB ------------------------------------------------------------------------------

    #[test]
    fn srgb_curve_exact_values() {
        assert!((srgb_to_linear(0.5) - 0.214_041_14).abs() < 1e-7);
        assert!((linear_to_srgb(0.214_041_14) - 0.5).abs() < 1e-6);
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-7);
        assert!((linear_to_srgb(1.0) - 1.0).abs() < 1e-6);
        assert_eq!(srgb_to_linear(0.04045), 0.04045 / 12.92);
        assert_eq!(linear_to_srgb(0.002), 0.002 * 12.92);
        // Both branches meet at the threshold.
        let lo = 0.04045f32 / 12.92;
        let hi = ((0.04045f32 + 0.055) / 1.055).powf(2.4);
        assert!((lo - hi).abs() < 1e-7);
        assert!((srgb_to_linear(0.2) - 0.033_104_766).abs() < 1e-7);
        assert!((linear_to_srgb(0.18) - 0.461_356_1).abs() < 1e-6);
    }

    #[test]
    fn luts_match_the_formula() {
        let l8 = srgb8_lut();
        for (i, &v) in l8.iter().enumerate() {
            assert!(
                (v - srgb_to_linear(i as f32 / 255.0)).abs() < 2e-7,
                "8-bit code {i}"
            );
        }
        assert!((l8[128] - 0.215_860_53).abs() < 1e-7);
        let l16 = srgb16_lut();
        assert_eq!(l16.len(), 65536);
        for (i, &v) in l16.iter().enumerate() {
            assert!(
                (v - srgb_to_linear(i as f32 / 65535.0)).abs() < 4e-7,
                "16-bit code {i}"
            );
        }
    }

    #[test]
    fn every_code_survives_decode_then_encode() {
        for (i, &v) in srgb8_lut().iter().enumerate() {
            assert_eq!(q8(encode_colour(v, Highlights::Clip)) as usize, i);
        }
        for (i, &v) in srgb16_lut().iter().enumerate() {
            assert_eq!(q16(encode_colour(v, Highlights::Clip)) as usize, i);
        }
    }

    #[test]
    fn highlight_treatments() {
        let r = Highlights::Rolloff;
        assert_eq!(r.apply(0.5), 0.5);
        assert_eq!(r.apply(ROLLOFF_KNEE), ROLLOFF_KNEE);
        // Slope 1 just above the knee, then compressive, increasing, asymptote 1.
        let e = 1e-3;
        let slope = (r.apply(ROLLOFF_KNEE + e) - r.apply(ROLLOFF_KNEE)) / e;
        assert!((slope - 1.0).abs() < 3e-3, "slope {slope}");
        assert!((r.apply(1.0) - (0.8 + 0.2 * (1.0 - (-1.0f32).exp()))).abs() < 1e-6);
        assert!((r.apply(1.0) - 0.926_424).abs() < 1e-5);
        let mut prev = 0.0;
        for i in 0..400 {
            let y = r.apply(i as f32 * 0.01);
            assert!(y >= prev && y <= 1.0);
            prev = y;
        }
        assert!(r.apply(10.0) > 0.9999);
        assert_eq!(r.apply(f32::INFINITY), 1.0);
        assert_eq!(Highlights::Clip.apply(0.9), 0.9);
        assert_eq!(Highlights::Clip.apply(3.0), 1.0);
        for h in [Highlights::Clip, Highlights::Rolloff] {
            assert_eq!(h.apply(-0.5), 0.0);
            assert_eq!(h.apply(f32::NAN), 0.0);
        }
    }

    // --- formats and options -----------------------------------------------------------------

    #[test]
    fn file_format_from_path_and_names() {
        let f = |s: &str| FileFormat::from_path(Path::new(s));
        assert_eq!(f("a/b.png").unwrap(), FileFormat::Png);
        assert_eq!(f("B.PNG").unwrap(), FileFormat::Png);
        assert_eq!(f("x.jpg").unwrap(), FileFormat::Jpeg);
        assert_eq!(f("x.JPEG").unwrap(), FileFormat::Jpeg);
        assert_eq!(f("x.tif").unwrap(), FileFormat::Tiff);
        assert_eq!(f("x.Tiff").unwrap(), FileFormat::Tiff);
        assert_eq!(f("x.exr").unwrap(), FileFormat::Exr);
        assert!(matches!(f("x.bmp"), Err(Error::UnsupportedFormat { .. })));
        assert!(matches!(f("noext"), Err(Error::UnsupportedFormat { .. })));
        for fmt in FileFormat::ALL {
            let p = PathBuf::from(format!("out.{}", fmt.extension()));
            assert_eq!(FileFormat::from_path(&p).unwrap(), fmt);
        }
        assert_eq!(
            serde_json::to_string(&FileFormat::Jpeg).unwrap(),
            "\"jpeg\""
        );
        assert_eq!(
            serde_json::from_str::<FileFormat>("\"exr\"").unwrap(),
            FileFormat::Exr
        );
    }

    #[test]
    fn export_options_default_and_serde() {
        let d = ExportOptions::default();
        assert_eq!(d.bits, None);
        assert!(!d.exr_half);
        assert_eq!(d.jpeg_quality, 92);
        assert_eq!(d.highlights, Highlights::Clip);
        let o = ExportOptions {
            bits: Some(16),
            exr_half: true,
            jpeg_quality: 80,
            highlights: Highlights::Rolloff,
        };
        let s = serde_json::to_string(&o).unwrap();
        assert!(s.contains("\"rolloff\""), "{s}");
        assert_eq!(serde_json::from_str::<ExportOptions>(&s).unwrap(), o);
        let partial: ExportOptions = serde_json::from_str(r#"{"bits": 8}"#).unwrap();
        assert_eq!(partial.bits, Some(8));
        assert_eq!(partial.jpeg_quality, 92);
    }

    #[test]
    fn check_dimensions_limits() {
        let p = Path::new("x.png");
        assert!(check_dimensions(p, 8000, 6000).is_ok());
        assert!(check_dimensions(p, 16384, 16384).is_ok());
        assert!(matches!(
            check_dimensions(p, 16385, 16384),
            Err(Error::TooLarge {
                width: 16385,
                height: 16384,
                limit: MAX_PIXELS,
                ..
            })
        ));
        assert!(matches!(
            check_dimensions(p, u64::MAX, 2),
            Err(Error::TooLarge { .. })
        ));
        assert!(matches!(
            check_dimensions(p, 0, 5),
            Err(Error::Decode { .. })
        ));
    }

    // --- round trips ---------------------------------------------------------------------------

    #[test]
    fn png8_round_trip_rgb_and_rgba_exact() {
        let d = dir();
        for alpha in [false, true] {
            let img = coded_image(23, 17, alpha);
            let p = d.path().join(format!("a{alpha}.png"));
            save_image(&p, &img, &ExportOptions::default()).unwrap();
            let (back, info) = load_image(&p).unwrap();
            assert_eq!(back, img, "alpha {alpha}");
            assert_eq!(info.format, FileFormat::Png);
            assert_eq!(info.bits_per_sample, 8);
            assert_eq!(info.has_alpha, alpha);
            assert_eq!(info.channels, if alpha { 4 } else { 3 });
            assert!(!info.hdr);
            assert_eq!(info.non_finite, 0);
        }
    }

    #[test]
    fn png16_round_trip_rgb_and_rgba() {
        let d = dir();
        let opts = ExportOptions {
            bits: Some(16),
            ..Default::default()
        };
        for alpha in [false, true] {
            let mut img = smooth_image(31, 9);
            img.has_alpha = alpha;
            if alpha {
                for (i, p) in img.pixels.iter_mut().enumerate() {
                    p[3] = (i % 17) as f32 / 16.0;
                }
            }
            let p = d.path().join(format!("b{alpha}.png"));
            save_image(&p, &img, &opts).unwrap();
            let (back, info) = load_image(&p).unwrap();
            assert_eq!(info.bits_per_sample, 16);
            assert_eq!(info.has_alpha, alpha);
            let e = max_diff(&back, &img);
            assert!(e < 3e-5, "max error {e}");
            assert!(
                e > 0.0 || !alpha,
                "16-bit quantisation should show somewhere"
            );
        }
    }

    #[test]
    fn jpeg_round_trip_within_tolerance_and_drops_alpha() {
        let d = dir();
        let mut img = smooth_image(64, 48);
        img.has_alpha = true;
        let p = d.path().join("c.jpg");
        save_image(&p, &img, &ExportOptions::default()).unwrap();
        let (back, info) = load_image(&p).unwrap();
        assert_eq!(info.format, FileFormat::Jpeg);
        assert!(!info.has_alpha && !back.has_alpha);
        assert_eq!(info.channels, 3);
        let mean: f32 = back
            .pixels
            .iter()
            .zip(&img.pixels)
            .map(|(a, b)| (0..3).map(|c| (a[c] - b[c]).abs()).sum::<f32>())
            .sum::<f32>()
            / (3 * img.pixels.len()) as f32;
        assert!(mean < 0.01, "mean error {mean}");
        assert!(back.pixels.iter().all(|p| p[3] == 1.0));
        // Options are checked.
        let bad = ExportOptions {
            jpeg_quality: 0,
            ..Default::default()
        };
        assert!(matches!(
            save_image(&p, &img, &bad),
            Err(Error::Parameter { .. })
        ));
        let bad = ExportOptions {
            bits: Some(16),
            ..Default::default()
        };
        assert!(matches!(
            save_image(&p, &img, &bad),
            Err(Error::Parameter { .. })
        ));
    }

    #[test]
    fn tiff_round_trip_8_and_16_bits() {
        let d = dir();
        for alpha in [false, true] {
            let img = coded_image(19, 11, alpha);
            let p8 = d.path().join(format!("d{alpha}.tif"));
            save_image(
                &p8,
                &img,
                &ExportOptions {
                    bits: Some(8),
                    ..Default::default()
                },
            )
            .unwrap();
            let (back, info) = load_image(&p8).unwrap();
            assert_eq!(info.format, FileFormat::Tiff);
            assert_eq!(info.bits_per_sample, 8);
            assert_eq!(back, img);

            let p16 = d.path().join(format!("e{alpha}.tiff"));
            let smooth = Image {
                has_alpha: alpha,
                ..smooth_image(40, 7)
            };
            save_image(&p16, &smooth, &ExportOptions::default()).unwrap();
            let (back, info) = load_image(&p16).unwrap();
            assert_eq!(info.bits_per_sample, 16, "TIFF defaults to 16 bits");
            assert_eq!(info.has_alpha, alpha);
            assert_eq!(info.channels, if alpha { 4 } else { 3 });
            assert!(max_diff(&back, &smooth) < 3e-5);
        }
    }

    fn hdr_image(alpha: bool) -> Image {
        let mut img = Image::from_fn(13, 5, |x, y| [x as f32 * 0.5, -0.25, 5.0, 0.125 * y as f32]);
        img.pixels[0] = [5.0, -0.25, 1e-3, 0.5];
        img.has_alpha = alpha;
        if !alpha {
            for p in &mut img.pixels {
                p[3] = 1.0;
            }
        }
        img
    }

    #[test]
    fn exr_float_round_trip_keeps_values_above_one_and_negatives() {
        let d = dir();
        for alpha in [false, true] {
            let img = hdr_image(alpha);
            let p = d.path().join(format!("f{alpha}.exr"));
            save_image(&p, &img, &ExportOptions::default()).unwrap();
            let (back, info) = load_image(&p).unwrap();
            assert_eq!(back, img);
            assert_eq!(
                back.get(0, 0),
                [5.0, -0.25, 1e-3, if alpha { 0.5 } else { 1.0 }]
            );
            assert_eq!(info.format, FileFormat::Exr);
            assert_eq!(info.bits_per_sample, 32);
            assert!(info.hdr);
            assert_eq!(info.has_alpha, alpha);
            assert_eq!(info.channels, if alpha { 4 } else { 3 });
        }
    }

    #[test]
    fn exr_half_round_trip() {
        let d = dir();
        let opts = ExportOptions {
            exr_half: true,
            ..Default::default()
        };
        for alpha in [false, true] {
            let mut img = hdr_image(alpha);
            img.pixels[1] = [1e6, 0.1, 0.3, 1.0];
            let p = d.path().join(format!("g{alpha}.exr"));
            save_image(&p, &img, &opts).unwrap();
            let (back, info) = load_image(&p).unwrap();
            assert_eq!(info.bits_per_sample, 16);
            assert_eq!(back.get(0, 0)[0], 5.0);
            assert_eq!(back.get(0, 0)[1], -0.25);
            // Out of half range: clamped, not infinite.
            assert_eq!(back.get(1, 0)[0], 65504.0);
            assert_eq!(info.non_finite, 0);
            for (a, b) in back.pixels.iter().zip(&img.pixels).skip(2) {
                for c in 0..4 {
                    assert!(
                        (a[c] - b[c]).abs() <= b[c].abs() * 1e-3 + 1e-6,
                        "{a:?} vs {b:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn exr_single_channel_planes() {
        let d = dir();
        let plane = Plane::from_fn(9, 4, |x, y| x as f32 * 1.5 - y as f32);
        let p = d.path().join("depth.exr");
        save_plane_exr(&p, &plane).unwrap();
        assert_eq!(load_plane(&p).unwrap(), plane);
        let (img, info) = load_image(&p).unwrap();
        assert_eq!(info.channels, 1);
        assert!(!img.has_alpha);
        assert_eq!(img.get(3, 1), [3.5, 3.5, 3.5, 1.0]);
    }

    #[test]
    fn exr_gray_alpha_and_arbitrary_channels() {
        use exr::prelude::*;
        let d = dir();
        // Y + A
        let ya = d.path().join("ya.exr");
        exr::image::Image::from_channels(
            (4, 3),
            SpecificChannels::build()
                .with_channel("Y")
                .with_channel("A")
                .with_pixel_fn(|p: Vec2<usize>| (f16::from_f32(p.x() as f32 * 2.0), 0.25f32)),
        )
        .write()
        .to_file(&ya)
        .unwrap();
        let (img, info) = load_image(&ya).unwrap();
        assert_eq!(
            (info.channels, info.has_alpha, info.bits_per_sample),
            (2, true, 16)
        );
        assert_eq!(img.get(3, 2), [6.0, 6.0, 6.0, 0.25]);
        // A single oddly named uint channel reads as gray.
        let id = d.path().join("id.exr");
        exr::image::Image::from_channels(
            (5, 2),
            SpecificChannels::build()
                .with_channel("object_id")
                .with_pixel_fn(|p: Vec2<usize>| (p.x() as u32 + 10 * p.y() as u32,)),
        )
        .write()
        .to_file(&id)
        .unwrap();
        let plane = load_plane(&id).unwrap();
        assert_eq!((plane.width, plane.height), (5, 2));
        assert_eq!(plane.get(4, 1), 14.0);
        let (_, info) = load_image(&id).unwrap();
        assert_eq!((info.channels, info.bits_per_sample), (1, 32));
        // Lower-case rgb names are found too.
        let lower = d.path().join("lower.exr");
        exr::image::Image::from_channels(
            (2, 2),
            SpecificChannels::build()
                .with_channel("r")
                .with_channel("g")
                .with_channel("b")
                .with_pixel_fn(|_p: Vec2<usize>| (1.0f32, 2.0f32, 3.0f32)),
        )
        .write()
        .to_file(&lower)
        .unwrap();
        let (img, info) = load_image(&lower).unwrap();
        assert_eq!(info.channels, 3);
        assert_eq!(img.get(1, 1), [1.0, 2.0, 3.0, 1.0]);
    }

    #[test]
    fn exr_non_finite_values_are_counted_and_sanitised() {
        let d = dir();
        let mut img = hdr_image(false);
        img.pixels[2] = [f32::NAN, 0.5, 0.5, 1.0];
        img.pixels[3] = [f32::INFINITY, f32::NAN, 0.0, 1.0];
        img.pixels[4] = [0.1, f32::NEG_INFINITY, 0.0, 1.0];
        let p = d.path().join("nan.exr");
        save_image(&p, &img, &ExportOptions::default()).unwrap();
        let (back, info) = load_image(&p).unwrap();
        assert_eq!(info.non_finite, 3);
        assert!(back.pixels.iter().flatten().all(|v| v.is_finite()));
        assert_eq!(back.pixels[2][0], 0.0);
        // +Inf becomes the largest finite value of the image (6.0 here), -Inf 0.
        assert_eq!(back.pixels[3][0], 6.0);
        assert_eq!(back.pixels[3][1], 0.0);
        assert_eq!(back.pixels[4][1], 0.0);
        assert_eq!(back.pixels[5], img.pixels[5]);
        // Planes are sanitised too.
        let plane = load_plane(&p).unwrap();
        assert!(plane.data.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn gray_and_gray_alpha_ldr_sources() {
        use image::ExtendedColorType as C;
        let d = dir();
        let p = d.path().join("g8.png");
        save_raw(&p, &[0, 128, 255, 64], 2, 2, C::L8);
        let (img, info) = load_image(&p).unwrap();
        assert_eq!(
            (info.channels, info.has_alpha, info.bits_per_sample),
            (1, false, 8)
        );
        assert_eq!(
            img.get(1, 0),
            [srgb8_lut()[128]; 3]
                .map(|v| v)
                .into_iter()
                .chain([1.0])
                .collect::<Vec<_>>()[..]
        );

        let p = d.path().join("ga8.png");
        save_raw(&p, &[200, 51, 10, 255], 2, 1, C::La8);
        let (img, info) = load_image(&p).unwrap();
        assert_eq!((info.channels, info.has_alpha), (2, true));
        assert!(img.has_alpha);
        assert_eq!(img.get(0, 0)[3], 0.2);
        assert_eq!(img.get(1, 0)[0], srgb8_lut()[10]);

        let p = d.path().join("g16.tif");
        let v: Vec<u8> = [0u16, 30000, 65535]
            .iter()
            .flat_map(|v| v.to_ne_bytes())
            .collect();
        save_raw(&p, &v, 3, 1, C::L16);
        let (img, info) = load_image(&p).unwrap();
        assert_eq!(
            (info.format, info.channels, info.bits_per_sample),
            (FileFormat::Tiff, 1, 16)
        );
        assert_eq!(img.get(1, 0)[1], srgb16_lut()[30000]);
        assert_eq!(load_plane(&p).unwrap().get(1, 0), 30000.0 / 65535.0);
    }

    // --- masks and planes ----------------------------------------------------------------------

    #[test]
    fn masks_are_coverage_not_light() {
        use image::ExtendedColorType as C;
        let d = dir();
        let p = d.path().join("m.png");
        save_raw(&p, &[0, 128, 255, 255, 0, 64], 3, 2, C::L8);
        let m = load_mask(&p, Some((3, 2))).unwrap();
        assert_eq!(
            m.data,
            vec![0.0, 128.0 / 255.0, 1.0, 1.0, 0.0, 64.0 / 255.0]
        );

        // Size mismatch names the mask.
        match load_mask(&p, Some((4, 2))) {
            Err(Error::SizeMismatch {
                what,
                got_w: 3,
                got_h: 2,
                want_w: 4,
                want_h: 2,
            }) => {
                assert!(
                    what.starts_with("mask ") && what.contains("m.png"),
                    "{what}"
                )
            }
            other => panic!("{other:?}"),
        }

        // White paint on transparency: the alpha is the mask.
        let p = d.path().join("alpha.png");
        save_raw(
            &p,
            &[255, 255, 255, 0, 255, 255, 255, 102, 255, 255, 255, 255],
            3,
            1,
            C::Rgba8,
        );
        assert_eq!(load_mask(&p, None).unwrap().data, vec![0.0, 0.4, 1.0]);

        // Varying colour with alpha: luminance times alpha.
        let p = d.path().join("mixed.png");
        save_raw(
            &p,
            &[255, 255, 255, 255, 0, 0, 0, 255, 255, 255, 255, 51],
            3,
            1,
            C::Rgba8,
        );
        let m = load_mask(&p, None).unwrap();
        assert!(
            (m.data[0] - 1.0).abs() < 1e-6 && m.data[1] == 0.0 && (m.data[2] - 0.2).abs() < 1e-6
        );

        // RGB: luminance of the stored values, no sRGB decoding.
        let p = d.path().join("rgb.png");
        save_raw(&p, &[255, 0, 0, 128, 128, 128], 2, 1, C::Rgb8);
        let m = load_mask(&p, None).unwrap();
        assert!((m.data[0] - 0.2126).abs() < 1e-6);
        assert!((m.data[1] - 128.0 / 255.0).abs() < 1e-6);

        // Float masks clamp to [0, 1].
        let p = d.path().join("m.exr");
        save_plane_exr(&p, &Plane::from_fn(3, 1, |x, _| x as f32 - 0.5)).unwrap();
        assert_eq!(
            load_mask(&p, Some((3, 1))).unwrap().data,
            vec![0.0, 0.5, 1.0]
        );
    }

    #[test]
    fn mask_png_round_trip() {
        let d = dir();
        let m = Plane::from_fn(16, 4, |x, y| ((x + y * 16) * 4) as f32 / 255.0);
        let p = d.path().join("mask.png");
        save_mask_png(&p, &m).unwrap();
        assert_eq!(load_mask(&p, Some((16, 4))).unwrap(), m);
        let (_, info) = load_image(&p).unwrap();
        assert_eq!((info.channels, info.bits_per_sample), (1, 8));
        // Out of range values clamp.
        save_mask_png(&p, &Plane::from_fn(2, 1, |x, _| x as f32 * 3.0 - 1.0)).unwrap();
        assert_eq!(load_mask(&p, None).unwrap().data, vec![0.0, 1.0]);
    }

    #[test]
    fn planes_are_data_not_light() {
        let d = dir();
        let plane = Plane::from_fn(20, 3, |x, y| {
            (x as f32 / 19.0) * (0.999 - y as f32 * 0.3) + 1e-4
        });
        let p = d.path().join("depth16.png");
        save_plane_png16(&p, &plane).unwrap();
        let back = load_plane(&p).unwrap();
        let err = back
            .data
            .iter()
            .zip(&plane.data)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f32::max);
        assert!(err <= 0.5 / 65535.0 + 1e-7, "error {err}");
        assert!(err > 0.0);
        let (_, info) = load_image(&p).unwrap();
        assert_eq!((info.channels, info.bits_per_sample), (1, 16));

        // Colour depth maps: Rec. 709 weights on the stored values.
        use image::ExtendedColorType as C;
        let p = d.path().join("rgbdepth.png");
        save_raw(
            &p,
            &[255, 0, 0, 0, 255, 0, 0, 0, 255, 128, 128, 128],
            4,
            1,
            C::Rgb8,
        );
        let pl = load_plane(&p).unwrap();
        assert!((pl.data[0] - 0.2126).abs() < 1e-6);
        assert!((pl.data[1] - 0.7152).abs() < 1e-6);
        assert!((pl.data[2] - 0.0722).abs() < 1e-6);
        assert!((pl.data[3] - 128.0 / 255.0).abs() < 1e-6);
    }

    // --- LDR export of out-of-range values ---------------------------------------------------

    #[test]
    fn ldr_export_clips_or_rolls_off() {
        let d = dir();
        let img = Image::from_fn(4, 1, |x, _| {
            let v = [2.0, -0.5, 0.9, 0.5][x];
            [v, v, v, 1.0]
        });
        let p = d.path().join("hl.png");
        let raw8 = |p: &Path| image::open(p).unwrap().into_rgb8().into_raw();
        save_image(&p, &img, &ExportOptions::default()).unwrap();
        let clip = raw8(&p);
        assert_eq!(clip[0], 255);
        assert_eq!(clip[3], 0);
        assert_eq!(clip[6], q8(linear_to_srgb(0.9)));
        assert_eq!(clip[9], 188);
        save_image(
            &p,
            &img,
            &ExportOptions {
                highlights: Highlights::Rolloff,
                ..Default::default()
            },
        )
        .unwrap();
        let roll = raw8(&p);
        assert_eq!(roll[0], q8(linear_to_srgb(Highlights::Rolloff.apply(2.0))));
        assert_eq!(roll[0], 255, "2.0 rolls off to 0.9995, 255 after rounding");
        assert_eq!(
            roll[6],
            q8(linear_to_srgb(0.8 + 0.2 * (1.0 - (-0.5f32).exp())))
        );
        assert!(roll[6] < clip[6]);
        assert_eq!(roll[9], clip[9], "below the knee nothing changes");
        assert_eq!(roll[3], 0);
    }

    #[test]
    fn save_checks_rasters_and_bits() {
        let d = dir();
        let p = d.path().join("x.png");
        let mut img = Image::new(3, 3);
        assert!(matches!(
            save_image(
                &p,
                &img,
                &ExportOptions {
                    bits: Some(12),
                    ..Default::default()
                }
            ),
            Err(Error::Parameter { name: "bits", .. })
        ));
        img.pixels.pop();
        assert!(matches!(
            save_image(&p, &img, &ExportOptions::default()),
            Err(Error::Encode { .. })
        ));
        assert!(matches!(
            save_image(&p, &Image::new(0, 0), &ExportOptions::default()),
            Err(Error::Encode { .. })
        ));
        assert!(matches!(
            save_image(
                &d.path().join("x.bmp"),
                &Image::new(2, 2),
                &ExportOptions::default()
            ),
            Err(Error::UnsupportedFormat { .. })
        ));
        assert!(!p.exists());
        let e = save_image(
            &d.path().join("no/such/dir/x.png"),
            &Image::new(2, 2),
            &ExportOptions::default(),
        )
        .unwrap_err();
        assert!(matches!(e, Error::Io { .. }), "{e:?}");
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 0);
    }

    // --- orientation ---------------------------------------------------------------------------

    /// 16×8, left half red, right half blue.
    fn halves() -> Image {
        Image::from_fn(16, 8, |x, _| {
            if x < 8 {
                [1.0, 0.0, 0.0, 1.0]
            } else {
                [0.0, 0.0, 1.0, 1.0]
            }
        })
    }

    fn is_red(p: [f32; 4]) -> bool {
        p[0] > 0.6 && p[2] < 0.2
    }

    fn is_blue(p: [f32; 4]) -> bool {
        p[2] > 0.6 && p[0] < 0.2
    }

    #[test]
    fn jpeg_exif_orientation_is_applied() {
        let d = dir();
        let p = d.path().join("plain.jpg");
        save_image(
            &p,
            &halves(),
            &ExportOptions {
                jpeg_quality: 100,
                ..Default::default()
            },
        )
        .unwrap();
        let bytes = std::fs::read(&p).unwrap();
        assert_eq!(&bytes[..2], &[0xFF, 0xD8]);
        let tiff = exif_orientation(6); // rotate 90° clockwise to display
        let mut app1 = vec![0xFF, 0xE1];
        app1.extend_from_slice(&((2 + 6 + tiff.len()) as u16).to_be_bytes());
        app1.extend_from_slice(b"Exif\0\0");
        app1.extend_from_slice(&tiff);
        let mut oriented = bytes[..2].to_vec();
        oriented.extend_from_slice(&app1);
        oriented.extend_from_slice(&bytes[2..]);
        let q = d.path().join("oriented.jpg");
        std::fs::write(&q, oriented).unwrap();

        let (img, _) = load_image(&q).unwrap();
        assert_eq!((img.width, img.height), (8, 16));
        // The left (red) half is now on top, the right (blue) half at the bottom.
        assert!(is_red(img.get(4, 2)), "{:?}", img.get(4, 2));
        assert!(is_blue(img.get(4, 13)), "{:?}", img.get(4, 13));
        let (plain, _) = load_image(&p).unwrap();
        assert_eq!((plain.width, plain.height), (16, 8));
    }

    #[test]
    fn png_exif_orientation_is_applied() {
        let d = dir();
        let p = d.path().join("plain.png");
        save_image(&p, &halves(), &ExportOptions::default()).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        // Signature (8) + IHDR chunk (4 + 4 + 13 + 4): insert eXIf right after.
        let mut oriented = bytes[..33].to_vec();
        oriented.extend_from_slice(&png_chunk(b"eXIf", &exif_orientation(8))); // rotate 270° cw
        oriented.extend_from_slice(&bytes[33..]);
        let q = d.path().join("oriented.png");
        std::fs::write(&q, oriented).unwrap();
        let (img, _) = load_image(&q).unwrap();
        assert_eq!((img.width, img.height), (8, 16));
        // Rotating counter-clockwise puts the right (blue) half on top.
        assert!(is_blue(img.get(4, 2)));
        assert!(is_red(img.get(4, 13)));
        // Orientation 3: 180°, same size, halves swapped.
        let mut flipped = bytes[..33].to_vec();
        flipped.extend_from_slice(&png_chunk(b"eXIf", &exif_orientation(3)));
        flipped.extend_from_slice(&bytes[33..]);
        std::fs::write(&q, flipped).unwrap();
        let (img, _) = load_image(&q).unwrap();
        assert_eq!((img.width, img.height), (16, 8));
        assert!(is_blue(img.get(1, 1)) && is_red(img.get(14, 1)));
    }

    #[test]
    fn tiff_orientation_tag_is_applied() {
        use tiff::encoder::{colortype::RGB8, TiffEncoder};
        let d = dir();
        let p = d.path().join("oriented.tif");
        let buf = quantise(
            &halves(),
            3,
            |v| q8(encode_colour(v, Highlights::Clip)),
            |_| 0,
        );
        let mut file = std::fs::File::create(&p).unwrap();
        let mut enc = TiffEncoder::new(&mut file).unwrap();
        let mut img = enc.new_image::<RGB8>(16, 8).unwrap();
        img.encoder()
            .write_tag(tiff::tags::Tag::Orientation, 6u16)
            .unwrap();
        img.write_data(&buf).unwrap();
        drop(file);
        let (img, info) = load_image(&p).unwrap();
        assert_eq!(info.format, FileFormat::Tiff);
        assert_eq!((img.width, img.height), (8, 16));
        assert!(is_red(img.get(4, 2)) && is_blue(img.get(4, 13)));
    }

    #[test]
    fn float_tiff_is_linear_hdr() {
        let d = dir();
        let p = d.path().join("float.tif");
        let samples: Vec<f32> = vec![5.0, -0.25, 0.5, 0.0, 1.0, 2.0];
        let bytes: Vec<u8> = samples.iter().flat_map(|v| v.to_ne_bytes()).collect();
        save_raw(&p, &bytes, 2, 1, image::ExtendedColorType::Rgb32F);
        let (img, info) = load_image(&p).unwrap();
        assert!(info.hdr);
        assert_eq!((info.bits_per_sample, info.channels), (32, 3));
        assert_eq!(img.get(0, 0), [5.0, -0.25, 0.5, 1.0]);
        assert_eq!(img.get(1, 0), [0.0, 1.0, 2.0, 1.0]);
    }

    // --- broken inputs -------------------------------------------------------------------------

    fn noisy_png(d: &Path) -> PathBuf {
        let mut seed = 12345u32;
        let img = Image::from_fn(64, 64, |_, _| {
            let mut r = || {
                seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                (seed >> 8) as f32 / (1u32 << 24) as f32
            };
            [r(), r(), r(), 1.0]
        });
        let p = d.join("noise.png");
        save_image(&p, &img, &ExportOptions::default()).unwrap();
        p
    }

    #[test]
    fn empty_truncated_and_corrupted_files_are_decode_errors() {
        let d = dir();
        let good = noisy_png(d.path());
        let bytes = std::fs::read(&good).unwrap();

        let empty = d.path().join("empty.png");
        std::fs::write(&empty, b"").unwrap();
        let e = load_image(&empty).unwrap_err();
        assert!(matches!(e, Error::Decode { .. }), "{e:?}");
        assert_err_names_path(&e, &empty);

        let half = d.path().join("half.png");
        std::fs::write(&half, &bytes[..bytes.len() / 2]).unwrap();
        let e = load_image(&half).unwrap_err();
        assert!(matches!(e, Error::Decode { .. }), "{e:?}");
        assert_err_names_path(&e, &half);

        let bad = d.path().join("corrupt.png");
        let mut c = bytes.clone();
        let mid = c.len() / 2;
        for b in &mut c[mid..mid + 32] {
            *b ^= 0x5A;
        }
        std::fs::write(&bad, &c).unwrap();
        let e = load_image(&bad).unwrap_err();
        assert!(matches!(e, Error::Decode { .. }), "{e:?}");
        assert_err_names_path(&e, &bad);
        assert!(load_mask(&bad, None).is_err() && load_plane(&bad).is_err());

        // Other formats, truncated or damaged: errors or (lenient JPEG) pixels, never a panic.
        for (name, img) in [
            ("t.jpg", smooth_image(64, 64)),
            ("t.tif", smooth_image(64, 64)),
            ("t.exr", hdr_image(true)),
        ] {
            let p = d.path().join(name);
            save_image(&p, &img, &ExportOptions::default()).unwrap();
            let bytes = std::fs::read(&p).unwrap();
            std::fs::write(&p, &bytes[..bytes.len() / 2]).unwrap();
            if name != "t.jpg" {
                let e = load_image(&p).unwrap_err();
                assert!(matches!(e, Error::Decode { .. }), "{name}: {e:?}");
                assert_err_names_path(&e, &p);
            } else {
                let _ = load_image(&p);
            }
            let mut c = bytes.clone();
            let mid = c.len() / 2;
            for b in &mut c[mid..mid + 64] {
                *b = !*b;
            }
            std::fs::write(&p, &c).unwrap();
            let _ = load_image(&p);
            std::fs::write(&p, &bytes[..40.min(bytes.len())]).unwrap();
            assert!(load_image(&p).is_err(), "{name}: 40 bytes must not decode");
        }
    }

    #[test]
    fn content_decides_the_format_not_the_name() {
        let d = dir();
        let good = noisy_png(d.path());
        let renamed = d.path().join("really_png.jpg");
        std::fs::copy(&good, &renamed).unwrap();
        let (img, info) = load_image(&renamed).unwrap();
        assert_eq!(info.format, FileFormat::Png);
        assert_eq!((img.width, img.height), (64, 64));

        let unknown = d.path().join("unknown.png");
        std::fs::write(&unknown, b"GIF89a this is not a format we read").unwrap();
        let e = load_image(&unknown).unwrap_err();
        assert!(matches!(e, Error::UnsupportedFormat { .. }), "{e:?}");
        assert_err_names_path(&e, &unknown);
    }

    #[test]
    fn directories_and_missing_paths_are_io_errors() {
        let d = dir();
        let e = load_image(d.path()).unwrap_err();
        assert!(matches!(e, Error::Io { .. }), "{e:?}");
        assert_err_names_path(&e, d.path());
        let missing = d.path().join("nope.png");
        match load_image(&missing).unwrap_err() {
            e @ Error::Io { .. } => {
                assert_err_names_path(&e, &missing);
                if let Error::Io { source, .. } = e {
                    assert_eq!(source.kind(), std::io::ErrorKind::NotFound);
                }
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(load_mask(&missing, None), Err(Error::Io { .. })));
        assert!(matches!(load_plane(&missing), Err(Error::Io { .. })));
    }

    #[test]
    fn enormous_png_header_is_refused_before_allocation() {
        let d = dir();
        let mut ihdr = Vec::new();
        ihdr.extend_from_slice(&100_000u32.to_be_bytes());
        ihdr.extend_from_slice(&100_000u32.to_be_bytes());
        ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
        let mut bytes = vec![0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A];
        bytes.extend_from_slice(&png_chunk(b"IHDR", &ihdr));
        bytes.extend_from_slice(&png_chunk(
            b"IDAT",
            &[0x78, 0x9C, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01],
        ));
        bytes.extend_from_slice(&png_chunk(b"IEND", &[]));
        let p = d.path().join("bomb.png");
        std::fs::write(&p, &bytes).unwrap();
        match load_image(&p) {
            Err(Error::TooLarge {
                width: 100_000,
                height: 100_000,
                limit,
                ..
            }) => assert_eq!(limit, MAX_PIXELS),
            other => panic!("{other:?}"),
        }
        assert!(matches!(load_mask(&p, None), Err(Error::TooLarge { .. })));
    }

    #[test]
    fn enormous_exr_header_is_refused_before_allocation() {
        let d = dir();
        let p = d.path().join("bomb.exr");
        save_image(&p, &hdr_image(false), &ExportOptions::default()).unwrap();
        let mut bytes = std::fs::read(&p).unwrap();
        // dataWindow: name, "box2i", size 16, then xMin yMin xMax yMax (i32 LE).
        let key = b"dataWindow\0box2i\0";
        let at = bytes.windows(key.len()).position(|w| w == key).unwrap() + key.len() + 4;
        bytes[at + 8..at + 12].copy_from_slice(&199_999i32.to_le_bytes());
        bytes[at + 12..at + 16].copy_from_slice(&99_999i32.to_le_bytes());
        std::fs::write(&p, &bytes).unwrap();
        match load_image(&p) {
            Err(Error::TooLarge {
                width: 200_000,
                height: 100_000,
                ..
            }) => {}
            other => panic!("{other:?}"),
        }
    }

    // --- atomic writes -------------------------------------------------------------------------

    fn entries(d: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn atomic_write_failure_keeps_the_previous_file() {
        let d = dir();
        let p = d.path().join("out.bin");
        write_atomic(&p, |w| {
            w.write_all(b"first version")
                .map_err(|e| Error::io("out.bin", e))
        })
        .unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"first version");

        // Fails mid-write, after a partial (and larger than the buffer) write.
        let e = write_atomic(&p, |w| {
            w.write_all(&vec![7u8; 3 << 20]).unwrap();
            Err(Error::Stage {
                stage: "test",
                reason: "injected failure".into(),
            })
        })
        .unwrap_err();
        assert!(matches!(e, Error::Stage { stage: "test", .. }));
        assert_eq!(std::fs::read(&p).unwrap(), b"first version");
        assert_eq!(entries(d.path()), vec!["out.bin".to_string()]);

        // Fails at the last moment, after fsync, before the rename.
        let mut seen_temp = None;
        let e = write_atomic_with_hook(
            &p,
            |w| w.write_all(b"second").map_err(|e| Error::io("out.bin", e)),
            |temp| {
                let name = temp.file_name().unwrap().to_string_lossy().into_owned();
                assert!(name.starts_with(".out.bin.tmp-"), "{name}");
                assert_eq!(std::fs::read(temp).unwrap(), b"second");
                seen_temp = Some(temp.to_path_buf());
                Err(Error::Stage {
                    stage: "test",
                    reason: "rename refused".into(),
                })
            },
        )
        .unwrap_err();
        assert!(matches!(e, Error::Stage { .. }));
        assert!(!seen_temp.unwrap().exists());
        assert_eq!(std::fs::read(&p).unwrap(), b"first version");
        assert_eq!(entries(d.path()), vec!["out.bin".to_string()]);

        // A panic inside the writer leaves no temporary file either.
        let r = std::panic::catch_unwind(|| {
            let _ = write_atomic(&p, |w| {
                w.write_all(b"x").unwrap();
                panic!("writer bug");
            });
        });
        assert!(r.is_err());
        assert_eq!(std::fs::read(&p).unwrap(), b"first version");
        assert_eq!(entries(d.path()), vec!["out.bin".to_string()]);

        // And a success replaces the content.
        write_atomic(&p, |w| {
            w.write_all(b"third").map_err(|e| Error::io("out.bin", e))
        })
        .unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"third");
        assert_eq!(entries(d.path()), vec!["out.bin".to_string()]);
    }

    #[test]
    fn failed_export_leaves_previous_image_intact() {
        let d = dir();
        let p = d.path().join("photo.png");
        save_image(&p, &coded_image(8, 8, false), &ExportOptions::default()).unwrap();
        let before = std::fs::read(&p).unwrap();
        // An export that fails inside the encoder (TIFF refuses 5×0 only later: use a raster
        // that passes the checks but a writer that cannot rename over a directory).
        let sub = d.path().join("dir.png");
        std::fs::create_dir(&sub).unwrap();
        assert!(matches!(
            save_image(&sub, &coded_image(8, 8, false), &ExportOptions::default()),
            Err(Error::Io { .. })
        ));
        assert!(sub.is_dir());
        assert_eq!(std::fs::read(&p).unwrap(), before);
        assert_eq!(
            entries(d.path()),
            vec!["dir.png".to_string(), "photo.png".to_string()]
        );
    }

    #[test]
    fn atomic_write_keeps_permissions_of_replaced_file() {
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let d = dir();
            let p = d.path().join("perm.txt");
            std::fs::write(&p, b"a").unwrap();
            std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o640)).unwrap();
            write_atomic(&p, |w| w.write_all(b"b").map_err(|e| Error::io("perm", e))).unwrap();
            assert_eq!(
                std::fs::metadata(&p).unwrap().permissions().mode() & 0o777,
                0o640
            );
        }
    }
}
