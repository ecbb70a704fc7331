//! Quantisation: linear `f32` to the 8- and 16-bit sRGB or ICC-profile (or linear, for masks
//! and depth) codes the LDR encoders write, rows in parallel.

use rayon::prelude::*;

use super::colour::FromLinear;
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

/// The colour of the image (3 or 4 `channels`) as an LDR file stores it: through the sRGB
/// curve after the `hl` treatment, or, with `profile`, into that ICC profile's encoding
/// ([`FromLinear::row`]); each encoded value in [0, 1] quantised by `q`, alpha by `alpha`.
pub(super) fn quantise_colour<T: Copy + Default + Send>(
    image: &Image,
    channels: usize,
    profile: Option<&FromLinear>,
    hl: Highlights,
    q: impl Fn(f32) -> T + Sync,
    alpha: impl Fn(f32) -> T + Sync,
) -> crate::Result<Vec<T>> {
    let Some(profile) = profile else {
        return quantise(image, channels, |v| q(encode_colour(v, hl)), alpha);
    };
    let w = image.width.max(1);
    let mut out = crate::error::try_vec(STAGE, image.pixels.len() * channels, T::default())?;
    out.par_chunks_mut(w * channels)
        .zip(image.pixels.par_chunks(w))
        .for_each_init(
            // Two rows of colour per thread, next to the output's own buffer.
            || (vec![0.0f32; w * 3], vec![0.0f32; w * 3]),
            |(buf, tmp), (o, row)| {
                let n = row.len() * 3;
                for (b, p) in buf.chunks_exact_mut(3).zip(row) {
                    b.copy_from_slice(&p[..3]);
                }
                profile.row(&mut buf[..n], &mut tmp[..n], |v| hl.apply(v));
                for ((o, p), b) in o
                    .chunks_exact_mut(channels)
                    .zip(row)
                    .zip(buf.chunks_exact(3))
                {
                    o[0] = q(b[0]);
                    o[1] = q(b[1]);
                    o[2] = q(b[2]);
                    if channels == 4 {
                        o[3] = alpha(p[3]);
                    }
                }
            },
        );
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
