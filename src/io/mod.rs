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
//!   [`load_image_layer`] and [`load_plane_layer`] read the channels of one named layer
//!   instead (`LAYER.R`… or `LAYER.Y`, the `layer.channel` convention).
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
//!
//! # Layout
//!
//! One file per step, one per codec (as the `image` crate has): `format` (detection by
//! signature or extension), `limits` (checked on the header), `decode` (open, sniff, run the
//! codec under `catch_unwind`), `codecs/{png,jpeg,tiff,exr}` (PNG, JPEG and TIFF share the
//! `image` crate's decoder in `codecs/mod.rs`; each format's own checks, options and encoder
//! sit in its file), `raw` (stored samples to rasters), `load` and `save` (the public entry
//! points), `srgb`, `export` (the options), `quantise` (rasters to 8/16-bit codes), `layer`
//! (the caustic alone as an additive layer; named layers in one EXR) and
//! [`atomic`] (how every file here, and the project file, is written).
//!
//! [`Error`]: crate::Error
//! [`Error::UnsupportedFormat`]: crate::Error::UnsupportedFormat
//! [`Error::TooLarge`]: crate::Error::TooLarge
//! [`Error::Decode`]: crate::Error::Decode
//! [`Image::sanitize`]: crate::Image::sanitize

pub mod atomic;
mod codecs;
mod colour;
mod decode;
mod export;
mod format;
mod layer;
mod limits;
mod load;
mod metadata;
mod quantise;
mod raw;
mod save;
mod srgb;

pub use atomic::write_atomic;
pub use colour::{ColourSource, ExportColour, MAX_ICC_BYTES};
pub use decode::ImageInfo;
pub use export::{ExportOptions, Highlights, ROLLOFF_KNEE};
pub use format::FileFormat;
pub use layer::{caustic_layer_format, save_caustic_layer, save_exr_layers};
pub use limits::{
    check_dimensions, check_plausible, MAX_PIXELS, MAX_PIXELS_PER_BYTE, PLAUSIBILITY_SLACK_PIXELS,
};
pub use load::{
    load_image, load_image_layer, load_image_with_metadata, load_mask, load_plane, load_plane_layer,
};
pub use metadata::{Metadata, MAX_METADATA_BYTES};
pub use save::{
    mask_as_saved, save_image, save_image_with_metadata, save_mask_png, save_plane_exr,
    save_plane_png16,
};
pub use srgb::{linear_to_srgb, srgb16_lut, srgb8_lut, srgb_to_linear};
