//! What stays of the opaque object: its highlights and reflections (separated from its
//! diffuse shading), and the Fresnel reflectance that makes the rim reflect more at grazing
//! angles.
//!
//! Diffuse shading varies slowly over a surface; a highlight is a small region much brighter
//! than the shading around it. So the shading is the object's luminance smoothed inside the
//! mask (a normalised Gaussian of σ = 4 % of the object, weighted by coverage), and the
//! highlight is what rises more than [`HIGHLIGHT_RATIO`] above it.

use super::tint::{blur, box_radius};
use super::Background;
use crate::error::try_vec;
use crate::raster::luminance;
use crate::Result;

const STAGE: &str = "glass";

/// A pixel brighter than this times its smoothed shading holds a highlight: the rest of a
/// matte object's grain and texture stays under it (path-traced noise on the reference
/// scenes' diffuse objects reaches about 1.3 at most).
pub const HIGHLIGHT_RATIO: f32 = 1.5;

/// Unpolarised Fresnel reflectance of a dielectric of index `ior` for a ray arriving with
/// `cos_i` to the normal: 0 for an index of 1, ((n − 1)/(n + 1))² head on, 1 at grazing.
pub fn fresnel(cos_i: f64, ior: f64) -> f64 {
    let ci = cos_i.clamp(0.0, 1.0);
    if ior == 1.0 {
        return 0.0;
    }
    let si2 = 1.0 - ci * ci;
    let st2 = si2 / (ior * ior);
    if st2 >= 1.0 {
        return 1.0;
    }
    let ct = (1.0 - st2).sqrt();
    let rs = (ci - ior * ct) / (ci + ior * ct);
    let rp = (ior * ci - ct) / (ior * ci + ct);
    0.5 * (rs * rs + rp * rp)
}

/// The highlight's luminance at each pixel of the frame (`fw × fh` inside `bg`'s region):
/// the photo's luminance above [`HIGHLIGHT_RATIO`] times the smoothed shading, inside the
/// mask, weighted by coverage.
pub fn highlights(bg: &Background, fw: usize, fh: usize, object_size: f64) -> Result<Vec<f32>> {
    let (w, h, m) = (bg.width, bg.height, bg.margin);
    let sigma = 0.04 * object_size;
    // Only the frame and the blur's reach round it (clipped to the region) are blurred: a
    // frame pixel sees no farther, so the result is the region's blur, at a fraction of it.
    let reach = 3 * box_radius(sigma) + 1;
    let (x0, y0) = (m.saturating_sub(reach), m.saturating_sub(reach));
    let (x1, y1) = ((m + fw + reach).min(w), (m + fh + reach).min(h));
    let (cw, ch) = (x1 - x0, y1 - y0);
    // Luminance × coverage and coverage, blurred together: a normalised convolution.
    let mut lc = try_vec(STAGE, cw * ch, [0f32; 2])?;
    for (y, row) in lc.chunks_mut(cw).enumerate() {
        let i0 = (y + y0) * w + x0;
        for ((out, &c), &px) in row
            .iter_mut()
            .zip(&bg.coverage[i0..i0 + cw])
            .zip(&bg.photo[i0..i0 + cw])
        {
            *out = [luminance(px) * c, c];
        }
    }
    let b = blur(&lc, cw, ch, sigma)?;
    let mut out = try_vec(STAGE, fw * fh, 0f32)?;
    for y in 0..fh {
        for x in 0..fw {
            let i = (y + m) * w + x + m;
            let c = bg.coverage[i];
            let bi = (y + m - y0) * cw + x + m - x0;
            if c <= 0.0 || b[bi][1] <= 1e-6 {
                continue;
            }
            let shading = b[bi][0] / b[bi][1];
            let l = luminance(bg.photo[i]);
            out[y * fw + x] = c * (l - HIGHLIGHT_RATIO * shading).max(0.0);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fresnel_rises_to_grazing_and_vanishes_at_index_one() {
        assert!((fresnel(1.0, 1.5) - 0.04).abs() < 1e-9);
        assert!(fresnel(0.5, 1.5) > fresnel(0.9, 1.5));
        assert!(fresnel(0.05, 1.5) > 0.5);
        assert_eq!(fresnel(0.3, 1.0), 0.0);
    }
}
