//! Quantisation: linear `f32` to the 8- and 16-bit sRGB (or linear, for masks and depth)
//! codes the LDR encoders write, rows in parallel.

use rayon::prelude::*;

use super::export::Highlights;
use super::srgb::linear_to_srgb;
use crate::raster::{Image, Plane};

/// A linear colour value to its sRGB code in [0, 1], after the `highlights` treatment.
#[inline]
pub(super) fn encode_colour(v: f32, highlights: Highlights) -> f32 {
    linear_to_srgb(highlights.apply(v)).clamp(0.0, 1.0)
}

/// Clamps to [0, 1], NaN to 0.
#[inline]
pub(super) fn unit(v: f32) -> f32 {
    if v.is_nan() {
        0.0
    } else {
        v.clamp(0.0, 1.0)
    }
}

/// A value in [0, 1] to the nearest 8-bit code.
#[inline]
pub(super) fn q8(v: f32) -> u8 {
    (v * 255.0 + 0.5) as u8
}

/// A value in [0, 1] to the nearest 16-bit code.
#[inline]
pub(super) fn q16(v: f32) -> u16 {
    (v * 65535.0 + 0.5) as u16
}

/// The stage named when an output file's samples cannot be reserved.
const STAGE: &str = "encode";

/// Quantises the image row by row (in parallel) into `channels` (3 or 4) samples per pixel.
pub(super) fn quantise<T: Copy + Default + Send>(
    image: &Image,
    channels: usize,
    colour: impl Fn(f32) -> T + Sync,
    alpha: impl Fn(f32) -> T + Sync,
) -> crate::Result<Vec<T>> {
    let mut out = crate::error::try_vec(STAGE, image.pixels.len() * channels, T::default())?;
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
    Ok(out)
}

/// One sample per value of `plane`, in parallel.
pub(super) fn quantise_plane<T: Copy + Default + Send>(
    plane: &Plane,
    f: impl Fn(f32) -> T + Sync,
) -> crate::Result<Vec<T>> {
    let mut out = crate::error::try_vec(STAGE, plane.data.len(), T::default())?;
    out.par_chunks_mut(1 << 16)
        .zip(plane.data.par_chunks(1 << 16))
        .for_each(|(o, s)| {
            for (o, &v) in o.iter_mut().zip(s) {
                *o = f(v);
            }
        });
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::{srgb16_lut, srgb8_lut};

    #[test]
    fn every_code_survives_decode_then_encode() {
        for (i, &v) in srgb8_lut().iter().enumerate() {
            assert_eq!(q8(encode_colour(v, Highlights::Clip)) as usize, i);
        }
        for (i, &v) in srgb16_lut().iter().enumerate() {
            assert_eq!(q16(encode_colour(v, Highlights::Clip)) as usize, i);
        }
    }
}
