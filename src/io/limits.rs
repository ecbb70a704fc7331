//! Size limits, checked against a file's header before any pixel buffer is allocated.

use std::path::Path;

use crate::error::{Error, Result};

/// The largest image accepted, in pixels: 16384 × 16384 = 268 435 456 (256 Mpx).
///
/// Checked against the file's header before anything is allocated (decompression bombs).
/// An [`Image`](crate::Image) of that size holds 4 GiB of `f32` RGBA, which is about what a
/// 24 GiB machine can edit with the pipeline's working copies; an 8000 × 6000 photo (48 Mpx)
/// is far below it.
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
