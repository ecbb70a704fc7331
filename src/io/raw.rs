//! Raw samples to engine rasters: colour through the sRGB tables or an ICC profile, or data (masks, depth)
//! normalised without a transfer curve; rows in parallel.

use rayon::prelude::*;

use super::colour::{self, ColourSource, Embedded, ToLinear};
use super::decode::{ImageInfo, Raw, Samples};
use super::metadata::Metadata;
use super::srgb::{srgb16_lut, srgb8_lut};
use crate::error::try_vec;
use crate::raster::{Image, Plane, LUMA};
use crate::Result;

/// The stage named when a decoded image's buffer cannot be reserved.
const STAGE: &str = "decode";

/// Fills `pixels` row by row (in parallel) from interleaved samples.
fn expand_rows<T: Copy + Sync>(
    raw: &[T],
    width: usize,
    channels: usize,
    colour: impl Fn(T) -> f32 + Sync,
    alpha: impl Fn(T) -> f32 + Sync,
) -> Result<Vec<[f32; 4]>> {
    let mut pixels = try_vec(STAGE, raw.len() / channels, [0.0f32; 4])?;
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
    Ok(pixels)
}

/// Fills `pixels` row by row (in parallel) through an ICC profile: each row's colour samples
/// normalised by `norm`, converted by `to`, alpha normalised by `norm` too.
fn expand_rows_profile<T: Copy + Sync>(
    raw: &[T],
    width: usize,
    channels: usize,
    norm: impl Fn(T) -> f32 + Sync,
    to: &ToLinear,
) -> Result<Vec<[f32; 4]>> {
    let w = width.max(1);
    let cc = if to.gray { 1 } else { 3 };
    let mut pixels = try_vec(STAGE, raw.len() / channels, [0.0f32; 4])?;
    pixels
        .par_chunks_mut(w)
        .zip(raw.par_chunks(w * channels))
        .for_each_init(
            // Two rows of colour samples per thread, next to the image's own buffer.
            || (vec![0.0f32; w * cc], vec![0.0f32; w * cc]),
            |(src_c, dst_c), (out, src)| {
                let n = out.len() * cc;
                for (c, s) in src_c.chunks_exact_mut(cc).zip(src.chunks_exact(channels)) {
                    for (c, &v) in c.iter_mut().zip(s) {
                        *c = norm(v);
                    }
                }
                to.row(&src_c[..n], &mut dst_c[..n]);
                for ((p, s), c) in out
                    .iter_mut()
                    .zip(src.chunks_exact(channels))
                    .zip(dst_c.chunks_exact(cc))
                {
                    let a = if channels == 2 || channels == 4 {
                        norm(s[channels - 1])
                    } else {
                        1.0
                    };
                    *p = if cc == 1 {
                        [c[0], c[0], c[0], a]
                    } else {
                        [c[0], c[1], c[2], a]
                    };
                }
            },
        );
    Ok(pixels)
}

/// How a file's embedded profile (if any) decodes its colour: the conversion, or `None` for
/// the sRGB curve; the profile's bytes when they were applied (kept for the export).
fn profile_decoding(raw: &mut Raw) -> (Option<ToLinear>, ColourSource) {
    let Some(bytes) = raw.meta.icc.take() else {
        return (None, ColourSource::Untagged);
    };
    let colour_channels = if raw.channels <= 2 { 1 } else { 3 };
    match colour::parse(&bytes) {
        Embedded::Srgb => {
            if colour_channels == 3 {
                raw.meta.icc = Some(bytes);
            }
            // Float samples tagged sRGB are encoded ones (untagged floats are linear).
            let to = matches!(raw.samples, Samples::F32(_))
                .then(|| ToLinear::new(&moxcms::ColorProfile::new_srgb(), colour_channels).ok())
                .flatten();
            (to, ColourSource::SrgbProfile)
        }
        Embedded::Other(p) => match ToLinear::new(&p, colour_channels) {
            Ok(to) => {
                // Only an RGB profile can tag the (RGB) export; a gray one decodes and goes.
                if !to.gray {
                    raw.meta.icc = Some(bytes);
                }
                (Some(to), ColourSource::Profile)
            }
            Err(_) => (None, ColourSource::ProfileIgnored),
        },
        Embedded::Unusable(_) => (None, ColourSource::ProfileIgnored),
    }
}

/// A photo's samples as linear-light RGBA: integer colour through the sRGB tables (or the
/// embedded ICC profile, [`super::colour`]), alpha normalised linearly, floats as they are
/// (non-finite values sanitised and counted); and the metadata to write on export.
pub(super) fn raw_to_image(mut raw: Raw) -> Result<(Image, ImageInfo, Metadata)> {
    let (w, c) = (raw.width, raw.channels);
    let (profile, colour) = profile_decoding(&mut raw);
    let pixels = match (&raw.samples, &profile) {
        (Samples::U8(s), Some(to)) => expand_rows_profile(s, w, c, |v| v as f32 / 255.0, to),
        (Samples::U16(s), Some(to)) => expand_rows_profile(s, w, c, |v| v as f32 / 65535.0, to),
        (Samples::F32(s), Some(to)) => expand_rows_profile(s, w, c, |v| v, to),
        (Samples::U8(s), None) => {
            let lut = srgb8_lut();
            expand_rows(s, w, c, |v| lut[v as usize], |v| v as f32 / 255.0)
        }
        (Samples::U16(s), None) => {
            let lut = srgb16_lut();
            expand_rows(s, w, c, |v| lut[v as usize], |v| v as f32 / 65535.0)
        }
        (Samples::F32(s), None) => expand_rows(s, w, c, |v| v, |v| v),
    }?;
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
    let mut info = raw.info(non_finite);
    info.colour = colour;
    Ok((image, info, raw.meta))
}

/// One value per pixel from interleaved samples: `f` sees the pixel's samples normalised
/// (integers to [0, 1], no transfer curve; floats as they are).
pub(super) fn raw_to_plane(raw: &Raw, f: impl Fn(&[f32]) -> f32 + Sync) -> Result<Plane> {
    fn go<T: Copy + Sync>(
        s: &[T],
        width: usize,
        channels: usize,
        norm: impl Fn(T) -> f32 + Sync,
        f: impl Fn(&[f32]) -> f32 + Sync,
    ) -> Result<Vec<f32>> {
        let mut data = try_vec(STAGE, s.len() / channels, 0.0f32)?;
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
        Ok(data)
    }
    let data = match &raw.samples {
        Samples::U8(s) => go(s, raw.width, raw.channels, |v| v as f32 / 255.0, f),
        Samples::U16(s) => go(s, raw.width, raw.channels, |v| v as f32 / 65535.0, f),
        Samples::F32(s) => go(s, raw.width, raw.channels, |v| v, f),
    }?;
    Ok(Plane {
        width: raw.width,
        height: raw.height,
        data,
    })
}

/// NaN → 0, +Inf → the largest finite value, −Inf → 0 (as [`Image::sanitize`]).
pub(super) fn sanitize_plane(plane: &mut Plane) -> usize {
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
pub(super) fn colour_is_constant(raw: &Raw) -> bool {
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

/// A pixel's gray value, or the Rec. 709 luminance of its colour (alpha ignored).
#[inline]
pub(super) fn luma_of(px: &[f32]) -> f32 {
    match px.len() {
        1 | 2 => px[0],
        _ => LUMA[0] * px[0] + LUMA[1] * px[1] + LUMA[2] * px[2],
    }
}
