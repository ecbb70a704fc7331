//! The stated bound on a render's working memory, as a function of the image's pixels N, each
//! pipe's frame pixels F and FFT frame samples P (README, "Memory"). The engine's buffers
//! are sized by these and nothing else (the bilateral grid included, see
//! [`crate::depth::max_grid_cells`]); `tests/bounded_memory.rs` checks the bound under an
//! allocation cap over random inputs and parameters.

use super::geometry::{
    effective_factor, filter_in_pixels, geometry_from_bbox, pad_pixels, theta_search_factor,
    FrameGeometry,
};
use super::inputs::Inputs;
use super::maps_padding;
use crate::edit::EditParams;
use crate::raster::bounding_box;
use crate::symmetry::fft_size;
use crate::{Error, Result};

/// Bytes per image pixel: the two projected maps S' (4 each, at most the image's size) and
/// the composite's output image (16).
pub const IMAGE_BYTES: u64 = 24;

/// Bytes per frame pixel of a pipe: prepare's luminance and mask (8), depth's working planes
/// (the inside list 8, compressed, percentile copy, feathered mask, filtered and output
/// planes 4 each, the distance transform 12; the bilateral grid 32, see
/// [`crate::depth::max_grid_cells`]), the map's sums and noise estimate (12, the median's
/// gather 4) and the two maps (4 each), with room to spare.
pub const FRAME_BYTES: u64 = 128;

/// Bytes per FFT sample of a pipe, fixed part: the spectrum (8 kept, 8 more while it is
/// transformed, plus the real frame's 4), the bank's angles (4) and the radial bank's
/// quadrant table (24 per quarter sample: 6), and the decimated scales' scratch (at most 2 ×
/// 8 over a 2× decimated grid: 4) and responses (8 per decimated frame row: 4).
pub const FFT_BYTES: u64 = 40;

/// Bytes per FFT sample of a pipe and scale: the radial bank (4) and the orientation's
/// filtered products (8, at most [`crate::symmetry::PRODUCT_BUDGET`] in all).
pub const FFT_BYTES_PER_SCALE: u64 = 12;

/// The focused mode's light: per cell of its gathering grid (at most
/// [`crate::lens::trace::MAX_GRID_SIDE`]² cells over the quad), one plane per ray chunk and
/// the sum (4 each, [`crate::lens::trace::CHUNKS`] + 1), the blurred copy and the blur's
/// scratch (8).
pub const LENS_BYTES_PER_CELL: u64 = 4 * (crate::lens::trace::CHUNKS as u64 + 1) + 8;

/// The focused mode's fixed part: the shadow's raster over the quad (a few bytes per cell
/// of at most 161²) and the shadow finder's reduced copy (at most 512² pixels, 64 bytes each).
pub const LENS_FIXED_BYTES: u64 = 20 << 20;

/// The glass stage (when the object is made glass), per pixel of the background's region
/// (the frame grown by the context on every side, at the pipe's scale): the photo, its
/// rebuilt copy, the coverage and the roles (29), the inpainting's pyramid (a third more)
/// and, at each level, its matching field, distances, votes and lookup tables (about 40),
/// the straight edges' search (a distance and a gradient, 20, and the Hough accumulator
/// over the region's diagonal) and the coverage the view is traced over (4), with room to
/// spare.
pub const GLASS_REGION_BYTES: u64 = 192;

/// The glass stage per frame pixel: the body's depth and normals, the refracted lookups,
/// the view traced through the body (16), the absorption, frosting's two passes, the
/// highlights and the glass itself.
pub const GLASS_FRAME_BYTES: u64 = 144;

/// The glass per image pixel: the photo with the glass pasted in (the composite's base).
pub const GLASS_IMAGE_BYTES: u64 = 16;

/// Bytes independent of the sizes: FFT plans, the bilateral grid's minimum, thread-local
/// scratch rows, the stages' small tables.
pub const FIXED_BYTES: u64 = 16 << 20;

/// The most bytes [`super::Pipeline::render`] allocates for `inputs` and `params`, beyond
/// the inputs themselves, starting from an empty pipeline: `IMAGE_BYTES·N + Σ_pipes
/// (FRAME_BYTES·F + (FFT_BYTES + FFT_BYTES_PER_SCALE·nscale)·P) + FIXED_BYTES`, over the θ*
/// search's pipe (when θ* is searched) and the full-resolution pipe; with glass,
/// `GLASS_REGION_BYTES·G + GLASS_FRAME_BYTES·F + GLASS_IMAGE_BYTES·N` more (G the
/// background's region); in the focused mode, the light's grid. An error where the
/// render itself would refuse the sizes (an empty mask, an FFT frame past its bound).
pub fn render_memory_bound(inputs: &Inputs, params: &EditParams) -> Result<u64> {
    let bbox = bounding_box(&inputs.mask, 0.0).ok_or(Error::EmptyMask)?;
    let full = geometry_from_bbox(bbox, params);
    let mut pipes = vec![(
        full.at_factor(effective_factor(1, full.object_size, params)),
        true,
    )];
    if params.theta.is_none() {
        pipes.push((full.at_factor(theta_search_factor(&full, params)), false));
    }
    let n = (inputs.image.width * inputs.image.height) as u64;
    let mut bytes = IMAGE_BYTES * n + FIXED_BYTES;
    if params.glass.enabled {
        let g = &pipes[0].0;
        let (fw, fh) = g.size();
        let f = g.factor.max(1);
        let context = crate::glass::context_pixels(g.object_size * f as f64).div_ceil(f);
        let region = ((fw + 2 * context) * (fh + 2 * context)) as u64;
        bytes = bytes
            .saturating_add(GLASS_REGION_BYTES * region)
            .saturating_add(GLASS_FRAME_BYTES * (fw * fh) as u64)
            .saturating_add(GLASS_IMAGE_BYTES * n);
    }
    for (g, maps) in pipes {
        bytes = bytes.saturating_add(pipe_bytes(&g, params, maps)?);
    }
    if let (crate::lens::Mode::Focused, Some(q)) = (params.mode, params.projection.quad) {
        let cells = crate::lens::trace::grid_cells(&q, 1.0) as u64;
        bytes = bytes.saturating_add(LENS_BYTES_PER_CELL * cells + LENS_FIXED_BYTES);
    }
    Ok(bytes)
}

/// One pipe's share of [`render_memory_bound`]: the maps' pipe pads as
/// [`maps_padding`] says for each map (a spectrum and bank per distinct padding, counted
/// whole though a decimated scale keeps only its band), the θ* search's by `frame.pad`.
fn pipe_bytes(g: &FrameGeometry, params: &EditParams, maps: bool) -> Result<u64> {
    let (fw, fh) = g.size();
    let filter = filter_in_pixels(params, g.object_size);
    let mut pads: Vec<usize> = if maps {
        params
            .enabled_maps()
            .flat_map(|(_, m)| maps_padding(params, &filter, g.factor, m.d, (fw, fh)).per_scale)
            .collect()
    } else {
        vec![pad_pixels(&params.frame, &filter)]
    };
    pads.sort_unstable();
    pads.dedup();
    let per_sample = FFT_BYTES + FFT_BYTES_PER_SCALE * params.filter.nscale as u64;
    let mut bytes = FRAME_BYTES * (fw * fh) as u64;
    for pad in pads {
        let (pw, ph) = fft_size(fw, fh, pad)?;
        // The products are tiled in blocks of 16 frame rows over the padded width.
        let p = (pw * ph) as u64 + 16 * pw as u64;
        bytes = bytes.saturating_add(per_sample * p);
    }
    Ok(bytes)
}
