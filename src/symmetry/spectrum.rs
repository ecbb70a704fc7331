//! The forward transform of the padded depth frame, computed once per frame and shared by
//! every map and by the θ* search.

use crate::error::try_vec;
use crate::fft::{self, Fft2d, C32};
use crate::raster::Plane;
use crate::{Error, Result};
use std::sync::Arc;

/// The coarsest decimation of a scale's grid (see [`decimation`](super::decimation)): the
/// sides of a padded frame are multiples of it.
pub const MAX_DECIMATION: usize = 8;

/// The side of the FFT frame for a frame side `n` padded by `pad` on each side: a padded
/// frame is also made divisible by [`MAX_DECIMATION`] so large scales can run decimated; an
/// unpadded one keeps its size (it is analysed periodically, as Kovesi's code does).
pub fn padded_side(n: usize, pad: usize) -> usize {
    if pad == 0 {
        n
    } else {
        fft::next_fast_multiple(n + 2 * pad, MAX_DECIMATION)
    }
}

/// The largest padded frame analysed (8192² complex samples: 512 MiB per buffer).
pub const MAX_FFT_PIXELS: u64 = 1 << 26;

/// The stage named by the spectrum's errors.
const STAGE: &str = "symmetry (spectrum)";

/// The FFT frame's size for a `width` × `height` frame padded by `pad` on each side, after
/// [`padded_side`] rounds it up; refused with an error naming `pad` where it would hold more
/// than [`MAX_FFT_PIXELS`] samples. Checked arithmetic throughout; it allocates nothing, so
/// the pipeline checks it before it cuts the frame out.
pub fn fft_size(width: usize, height: usize, pad: usize) -> Result<(usize, usize)> {
    let too_big = || {
        Error::param(
            "pad",
            pad,
            format!(
                "the {width}×{height} frame padded by {pad} pixels on each side exceeds \
                 {MAX_FFT_PIXELS} FFT samples; lower the wavelengths or the padding"
            ),
        )
    };
    // A side past the whole bound cannot fit; below it, the rounding up cannot overflow.
    let side = |n: usize| {
        n.checked_add(pad.checked_mul(2)?)
            .filter(|&s| s as u64 <= MAX_FFT_PIXELS)
            .map(|_| padded_side(n, pad))
    };
    let (w, h) = (
        side(width).ok_or_else(too_big)?,
        side(height).ok_or_else(too_big)?,
    );
    match w.checked_mul(h) {
        Some(n) if n as u64 <= MAX_FFT_PIXELS => Ok((w, h)),
        _ => Err(too_big()),
    }
}

/// The forward transform of a zero-padded depth frame, shared by every map and by the θ*
/// search.
pub struct Spectrum {
    pub(super) plan: Arc<Fft2d>,
    /// Transposed layout, see [`crate::fft`].
    pub(super) data: Vec<C32>,
    /// Size of the analysed (un-padded) frame and where it sits in the padded one.
    pub frame_width: usize,
    pub frame_height: usize,
    pub offset_x: usize,
    pub offset_y: usize,
    /// 1: every bin kept; q > 1: only the band a scale decimated by q reads, in the
    /// decimated grid's layout (see [`Spectrum::into_band`]).
    pub band: usize,
}

impl Spectrum {
    /// [`Spectrum::new`] for sizes that come from users: a frame whose FFT frame
    /// ([`padded_side`] of each side) would hold more than [`MAX_FFT_PIXELS`] samples (a
    /// wavelength or padding too large for the machine) is refused with an error naming
    /// `pad` (see [`fft_size`]), before anything is allocated; the buffers are reserved
    /// fallibly.
    pub fn try_new(depth: &Plane, pad: usize) -> Result<Spectrum> {
        let (fw, fh) = fft_size(depth.width, depth.height, pad)?;
        let mut frame = try_vec(STAGE, fw * fh, 0.0f32)?;
        for y in 0..depth.height {
            let dst = (y + pad) * fw + pad;
            frame[dst..dst + depth.width]
                .copy_from_slice(&depth.data[y * depth.width..(y + 1) * depth.width]);
        }
        let plan = fft::plan(fw, fh);
        let data = plan.try_forward_real(STAGE, &frame)?;
        Ok(Spectrum {
            plan,
            data,
            frame_width: depth.width,
            frame_height: depth.height,
            offset_x: pad,
            offset_y: pad,
            band: 1,
        })
    }

    /// Keeps only the bins a scale decimated by `q` reads: the `w/q × h/q` lowest
    /// frequencies, stored as that grid's spectrum (transposed: its column `kx` holds the
    /// frame's column of the same frequency, bins `0..c` and the last `h/q − c`, c = ⌈h/2q⌉).
    /// A q²-th of the memory; `q` must divide both padded sides.
    pub fn into_band(self, q: usize) -> Result<Spectrum> {
        let (w, h) = self.padded_size();
        if q <= 1 || !w.is_multiple_of(q) || !h.is_multiple_of(q) || self.band != 1 {
            return Ok(self);
        }
        let (wd, hd) = (w / q, h / q);
        let c = hd.div_ceil(2);
        let mut data = try_vec(STAGE, wd * hd, C32::default())?;
        for (kxd, out) in data.chunks_mut(hd).enumerate() {
            let base = band_column(kxd, wd, w) * h;
            out[..c].copy_from_slice(&self.data[base..base + c]);
            out[c..].copy_from_slice(&self.data[base + h - hd + c..base + h]);
        }
        Ok(Spectrum {
            data,
            band: q,
            ..self
        })
    }

    /// Pads `depth` by `pad` zero pixels on every side (zero = background depth, so the
    /// FFT's periodic copies of the object stay `2·pad` apart), rounds the sides up as
    /// [`padded_side`] does and transforms the frame. For sizes the caller controls (tests,
    /// benches): it panics where [`Spectrum::try_new`] refuses.
    pub fn new(depth: &Plane, pad: usize) -> Spectrum {
        Spectrum::try_new(depth, pad).unwrap_or_else(|e| panic!("{e}"))
    }

    /// The size of the FFT frame, (width, height).
    pub fn padded_size(&self) -> (usize, usize) {
        (self.plan.width, self.plan.height)
    }
}

/// The frame's column (of `n`) with the frequency of column `k` of an `m`-column
/// decimated grid.
#[inline]
pub(super) fn band_column(k: usize, m: usize, n: usize) -> usize {
    if 2 * k < m {
        k
    } else {
        k + n - m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn try_new_bounds_the_frame_it_would_transform() {
        // 8191 × 8189 padded by 1 is 8193 × 8191 samples, just under the bound, but the FFT
        // frame is rounded up past it: refused. (The data is never read, so none is needed.)
        let depth = Plane {
            width: 8191,
            height: 8189,
            data: Vec::new(),
        };
        const { assert!(8193 * 8191 <= MAX_FFT_PIXELS) };
        assert!((padded_side(8191, 1) * padded_side(8189, 1)) as u64 > MAX_FFT_PIXELS);
        let err = Spectrum::try_new(&depth, 1).err().expect("refused");
        assert!(err.to_string().contains("pad"), "{err}");
        // A padding that overflows the side's arithmetic is refused the same way.
        let err = Spectrum::try_new(&Plane::new(4, 4), usize::MAX / 2)
            .err()
            .expect("refused");
        assert!(err.to_string().contains("FFT samples"), "{err}");
        // A small frame is accepted, padded on every side and rounded to multiples of 8.
        let spec = Spectrum::try_new(&Plane::new(30, 20), 5).unwrap();
        assert_eq!(spec.padded_size(), (40, 32));
        assert_eq!((spec.offset_x, spec.offset_y), (5, 5));
    }
}
