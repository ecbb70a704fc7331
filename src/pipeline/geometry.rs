//! Where a pipe analyses the object: the map's frame around it, the pipe's downscale factor,
//! the filter and the zero padding in the pipe's pixels.

use crate::edit::{EditParams, FrameParams};
use crate::raster::{bounding_box, Plane, Rect};
use crate::symmetry::{self, FilterParams, Padding};
use crate::{Error, Result};

/// The frame's sides are rounded up to a multiple of this, so every preview factor
/// (1, 2, 4, 8) divides the frame exactly and all pipes map the same frame onto the quad.
pub const FRAME_ALIGN: usize = 8;

/// The smallest wavelength a pipe may analyse, in its pixels: 1.5 × Nyquist's 2. Below it the
/// finest log-Gabor is cut by the sampling (its upper half-band passes Nyquist) and the
/// noise estimate, read off that scale, collapses. A preview factor keeps at least this
/// ([`effective_factor`]); at full resolution [`filter_in_pixels`] raises a smaller one to it,
/// and the pipeline warns naming the object's size.
pub const MIN_WAVELENGTH_PX: f64 = 3.0;

/// The θ* search runs on a frame whose larger side is at most this many pixels.
pub const THETA_SEARCH_SIZE: usize = 256;

/// Where the analysed frame lies, for one pipe.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameGeometry {
    /// The object's bounding box, full-resolution image pixels.
    pub bbox: Rect,
    /// The map's frame (bbox + margin, sides a multiple of [`FRAME_ALIGN`]), full resolution.
    /// Its corners are what the quad's corners receive.
    pub frame: Rect,
    /// Downscale factor of this pipe (1 = full resolution).
    pub factor: usize,
    /// The object's size (larger bbox side) in this pipe's pixels.
    pub object_size: f64,
}

impl FrameGeometry {
    /// Frame size in this pipe's pixels.
    pub fn size(&self) -> (usize, usize) {
        (
            self.frame.width / self.factor,
            self.frame.height / self.factor,
        )
    }

    /// The same frame for a pipe downscaled by `factor`.
    pub fn at_factor(&self, factor: usize) -> FrameGeometry {
        FrameGeometry {
            factor,
            object_size: self.object_size * self.factor as f64 / factor as f64,
            ..*self
        }
    }
}

/// The frame of the object in `mask` for a pipe of `factor`.
pub fn frame_geometry(mask: &Plane, params: &EditParams, factor: usize) -> Result<FrameGeometry> {
    let bbox = bounding_box(mask, 0.0).ok_or(Error::EmptyMask)?;
    Ok(geometry_from_bbox(bbox, params).at_factor(factor))
}

/// The full-resolution frame around the object's bounding box `bbox`.
pub(super) fn geometry_from_bbox(bbox: Rect, params: &EditParams) -> FrameGeometry {
    let size = bbox.width.max(bbox.height) as f64;
    let margin = (params.frame.margin * size).ceil() as usize;
    let grown = bbox.expand(margin);
    let aw = grown.width.div_ceil(FRAME_ALIGN) * FRAME_ALIGN;
    let ah = grown.height.div_ceil(FRAME_ALIGN) * FRAME_ALIGN;
    let frame = Rect::new(
        grown.x - ((aw - grown.width) / 2) as i64,
        grown.y - ((ah - grown.height) / 2) as i64,
        aw,
        ah,
    );
    FrameGeometry {
        bbox,
        frame,
        factor: 1,
        object_size: size,
    }
}

/// The largest factor ≤ `requested` among 1, 2, 4, 8 that keeps the smallest wavelength at
/// least [`MIN_WAVELENGTH_PX`] pixels: a preview that cannot resolve the finest scale would
/// show a different pattern.
pub fn effective_factor(requested: usize, object_size_full: f64, params: &EditParams) -> usize {
    let wl_full = params.filter.min_wavelength * object_size_full;
    let mut f = 1;
    for cand in [2usize, 4, 8] {
        if cand <= requested && wl_full / cand as f64 >= MIN_WAVELENGTH_PX {
            f = cand;
        }
    }
    f
}

/// The factor of the θ* search's pipe: the frame's larger side at most
/// [`THETA_SEARCH_SIZE`], as far as the finest filter allows.
pub fn theta_search_factor(full: &FrameGeometry, params: &EditParams) -> usize {
    let side = full.frame.width.max(full.frame.height);
    let mut want = 1;
    while side / want > THETA_SEARCH_SIZE && want < 8 {
        want *= 2;
    }
    effective_factor(want, full.object_size, params)
}

/// The zero padding of a preview's (and the θ* search's) FFT frame, in its pixels, for
/// `filter` in those pixels: `frame.pad` largest wavelengths.
pub fn pad_pixels(frame: &FrameParams, filter: &FilterParams) -> usize {
    (frame.pad * filter.max_wavelength()).ceil() as usize
}

/// The side, in FFT samples, past which the exact padding is not pursued: a filter whose
/// wavelengths dwarf the frame (a few px object with the largest scales) would otherwise
/// ask for frames of millions of samples a side. A scale capped here is padded as much as
/// this allows, and never less than the preview's rule ([`pad_pixels`]).
pub const EXACT_PAD_MAX_SIDE: usize = 4096;

/// The padding of the export's (full-resolution) map of `d` directions on a `width × height`
/// frame: the exact rule, [`symmetry::exact_padding`], each scale's at most what keeps the
/// padded side within [`EXACT_PAD_MAX_SIDE`], the largest scale's at least [`pad_pixels`],
/// fitted to the frame ([`Padding::fitted`]). The one rule for the pipeline's export and
/// `caustics symmetry`.
pub fn export_padding(
    frame: &FrameParams,
    filter: &FilterParams,
    d: u32,
    (width, height): (usize, usize),
) -> Padding {
    let mut pad = symmetry::exact_padding(filter, d);
    let floor = pad_pixels(frame, filter);
    let cap = EXACT_PAD_MAX_SIDE.saturating_sub(width.max(height)) / 2;
    for p in &mut pad.per_scale {
        *p = (*p).min(cap.max(floor));
    }
    if let Some(top) = pad.per_scale.last_mut() {
        *top = (*top).max(floor);
    }
    pad.fitted(width, height, filter)
}

/// The filter in a pipe's pixels, its smallest wavelength at least [`MIN_WAVELENGTH_PX`].
pub fn filter_in_pixels(params: &EditParams, object_size: f64) -> FilterParams {
    FilterParams {
        min_wavelength: (params.filter.min_wavelength * object_size).max(MIN_WAVELENGTH_PX),
        ..params.filter
    }
}

/// The warning for a smallest wavelength [`filter_in_pixels`] raised to the floor, naming the
/// object's size; `None` when the object is large enough.
pub fn wavelength_floor_warning(params: &EditParams, object_size: f64) -> Option<String> {
    let wl = params.filter.min_wavelength * object_size;
    (wl < MIN_WAVELENGTH_PX).then(|| {
        format!(
            "the object is {object_size:.0} px across, so the smallest wavelength \
             ({} of it, {wl:.2} px) is below {MIN_WAVELENGTH_PX} px, the finest the pixels \
             resolve: raised to {MIN_WAVELENGTH_PX} px (the finest scale is coarser than asked); \
             mask a larger object or raise filter.min_wavelength",
            params.filter.min_wavelength
        )
    })
}
