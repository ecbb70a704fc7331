//! A draft quad from the shadow: where the object's cast shadow lies, which way the light
//! comes from, and a quad over it oriented for the projection (paper 3.3, where the user's
//! four clicks follow the shadow because "no robust solution" was known).
//!
//! Classical image analysis on a copy reduced to at most [`ShadowParams::max_side`] pixels
//! (a box filter), so a 12 MP photo costs one pass over its pixels plus work on ≤ 512²
//! cells. The cues, in the order they are used:
//!
//! 1. **Darker than the floor, with the floor's colour** ([`cues`]). A cast shadow removes
//!    the direct light but not the surface's albedo, so against the lit floor next to it the
//!    ratio of luminances drops while the log-chromaticity `(ln R/G, ln B/G)` stays close (a
//!    little bluer under sky or ambient light, hence a tolerance, not equality). The lit
//!    floor is a smooth surface (a cubic in log-luminance) fitted around the object and
//!    refitted without what lies far below it, so a light's fall-off and hot spot are not
//!    taken for shadow, and a checkered or textured floor's darker patches, still lit, stay
//!    near the fit. A dark object of another colour fails the chromaticity test.
//! 2. **It touches the object's base** ([`region`]). Seeds are the clearly dark cells within
//!    a contact distance of the mask's outline beside its lower 60 %: a shadow on the floor
//!    meets the object where it stands or, running away from the camera, emerges from
//!    behind it; what touches the top of the object in the image lies behind it.
//! 3. **It is one connected region grown from there** ([`region`]): hysteresis region
//!    growing, a strict ratio for seeds and a looser one for growth (penumbrae), so dark
//!    texture or another object's shadow that does not touch the base is left out. A
//!    second region of comparable weight is kept only on the object's other side (the two
//!    flanks of a shadow the object splits); one on the same side as the main region is
//!    something else the object touches (a dim far floor beside a bottle's shoulder).
//! 4. **Its extent gives the light's direction** ([`direction`]): from the base to the
//!    region's centroid, refined by its principal axis when the region is elongated; the
//!    light comes from the opposite side. The elevation follows from the shadow's length
//!    against the object's height where the shadow runs across the image (little
//!    foreshortening), and is not given otherwise.
//! 5. **The object's shading as a second cue** ([`direction`]): its lit side (the
//!    luminance-weighted centroid of the object against its plain centroid) faces the light;
//!    agreement with the shadow's direction raises the confidence, disagreement lowers it.
//! 6. **A quad** ([`quad`]): a trapezoid along the direction, edge 4–3 (BL, BR) at the
//!    object's base, edge 1–2 (TL, TR) beyond the shadow's far end, wide enough for the
//!    visible shadow and for the object's base (the part hidden behind the object).
//!
//! When no region next to the base is darker than the floor by the margin
//! ([`ShadowParams::seed_ratio`]), or the region is negligible, the answer is a [`NoShadow`]
//! that says why, not a guess.

pub mod cues;
pub mod direction;
pub mod quad;
pub mod region;

use crate::projection::Quad;
use crate::raster::{Image, Plane};
use crate::{Error, Result};

/// The tunable thresholds. The defaults were set looking at all sixteen scenes of
/// `assets/references/` (both splits: for these thresholds the held-out split is not a
/// blind test) and at the synthetic tests.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowParams {
    /// Longest side of the reduced copy the analysis runs on, in cells.
    pub max_side: usize,
    /// A seed is darker than the local lit floor by this ratio or more (luminance / floor).
    pub seed_ratio: f64,
    /// The region grows through cells below this ratio.
    pub grow_ratio: f64,
    /// Largest distance of log-chromaticity `(ln R/G, ln B/G)` from the local floor's.
    pub chroma_tolerance: f64,
    /// Seeds lie within this distance of the mask, as a fraction of the object's size.
    pub contact: f64,
    /// A region smaller than this fraction of the object's area is not a shadow.
    pub min_area: f64,
}

impl Default for ShadowParams {
    fn default() -> Self {
        ShadowParams {
            max_side: 512,
            seed_ratio: 0.55,
            grow_ratio: 0.65,
            chroma_tolerance: 0.45,
            contact: 0.06,
            min_area: 0.02,
        }
    }
}

impl ShadowParams {
    pub fn validate(&self) -> Result<()> {
        if !(32..=4096).contains(&self.max_side) {
            return Err(Error::param(
                "shadow.max_side",
                self.max_side,
                "must be in [32, 4096]",
            ));
        }
        let unit = |name, v: f64| {
            if v.is_finite() && v > 0.0 && v < 1.0 {
                Ok(())
            } else {
                Err(Error::param(name, v, "must be in (0, 1)"))
            }
        };
        unit("shadow.seed_ratio", self.seed_ratio)?;
        unit("shadow.grow_ratio", self.grow_ratio)?;
        unit("shadow.contact", self.contact)?;
        unit("shadow.min_area", self.min_area)?;
        if self.grow_ratio < self.seed_ratio {
            return Err(Error::param(
                "shadow.grow_ratio",
                self.grow_ratio,
                "must not be below shadow.seed_ratio",
            ));
        }
        if !(self.chroma_tolerance.is_finite() && self.chroma_tolerance > 0.0) {
            return Err(Error::param(
                "shadow.chroma_tolerance",
                self.chroma_tolerance,
                "must be positive",
            ));
        }
        Ok(())
    }
}

/// The shadow region, addressed in image pixels but stored at the analysis' resolution:
/// cell (i, j) stands for the image's `factor × factor` block at (i·factor, j·factor).
#[derive(Clone, Debug, PartialEq)]
pub struct ShadowMask {
    /// The image's size.
    pub width: usize,
    pub height: usize,
    /// Image pixels per cell along each axis.
    pub factor: usize,
    /// Cells per row and rows.
    pub cells_w: usize,
    pub cells_h: usize,
    pub cells: Vec<bool>,
}

impl ShadowMask {
    /// Whether image pixel (x, y) lies in the shadow (false outside the image).
    pub fn contains(&self, x: usize, y: usize) -> bool {
        if x >= self.width || y >= self.height {
            return false;
        }
        self.cells[(y / self.factor) * self.cells_w + x / self.factor]
    }

    /// The shadow as rectangles of image pixels `[x0, y0, x1, y1)`, one per run of cells
    /// along a row of cells, clipped to the image: a few hundred at most, what an overlay
    /// draws.
    pub fn runs(&self) -> Vec<[usize; 4]> {
        let mut out = Vec::new();
        for j in 0..self.cells_h {
            let row = &self.cells[j * self.cells_w..(j + 1) * self.cells_w];
            let mut i = 0;
            while i < row.len() {
                if !row[i] {
                    i += 1;
                    continue;
                }
                let start = i;
                while i < row.len() && row[i] {
                    i += 1;
                }
                let f = self.factor;
                out.push([
                    start * f,
                    j * f,
                    (i * f).min(self.width),
                    ((j + 1) * f).min(self.height),
                ]);
            }
        }
        out
    }

    /// Number of cells in the shadow.
    pub fn cell_count(&self) -> usize {
        self.cells.iter().filter(|&&c| c).count()
    }

    /// The mask at the image's size (1 in the shadow), for an overlay or a file.
    pub fn to_plane(&self) -> Result<Plane> {
        let n = self.width * self.height;
        let mut data = try_buffer(n, 0.0f32)?;
        for y in 0..self.height {
            let row = &self.cells[(y / self.factor) * self.cells_w..][..self.cells_w];
            for (x, v) in data[y * self.width..(y + 1) * self.width]
                .iter_mut()
                .enumerate()
            {
                *v = row[x / self.factor] as u8 as f32;
            }
        }
        Ok(Plane {
            width: self.width,
            height: self.height,
            data,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::ShadowMask;

    #[test]
    fn runs_cover_exactly_the_shadow_pixels() {
        // 3 × 2 cells of 4 pixels over a 10 × 7 image (the last cells are partial).
        let m = ShadowMask {
            width: 10,
            height: 7,
            factor: 4,
            cells_w: 3,
            cells_h: 2,
            cells: vec![true, false, true, true, true, true],
        };
        let runs = m.runs();
        assert_eq!(runs, vec![[0, 0, 4, 4], [8, 0, 10, 4], [0, 4, 10, 7]]);
        for y in 0..7 {
            for x in 0..10 {
                let inside = runs
                    .iter()
                    .any(|r| (r[0]..r[2]).contains(&x) && (r[1]..r[3]).contains(&y));
                assert_eq!(inside, m.contains(x, y), "({x}, {y})");
            }
        }
        assert_eq!(m.to_plane().unwrap().sum(), 16.0 + 8.0 + 30.0);
    }
}

/// What was found: the shadow, the light's direction and a quad over it.
#[derive(Clone, Debug, PartialEq)]
pub struct ShadowEstimate {
    /// The shadow region.
    pub mask: ShadowMask,
    /// The object's base (where it stands), image pixels.
    pub base: [f64; 2],
    /// Where the shadow runs from the base, degrees anticlockwise from +x as displayed
    /// (the convention of θ; y points down in the image, so it is flipped), in [0, 360).
    /// The light comes from the opposite side.
    pub direction_deg: f64,
    /// 0 (a guess) to 1 (every cue agrees).
    pub confidence: f64,
    /// The light's elevation above the floor, where the shadow's length against the
    /// object's height gives it (shadows running across the image).
    pub elevation_deg: Option<f64>,
    /// TL, TR, BR, BL: edge TL–TR at the shadow's far end, BL–BR at the object's base.
    /// Convex, valid for [`crate::projection::validate_quad`]; may leave the image.
    pub quad: Quad,
}

/// Why no shadow was proposed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NoShadow {
    /// Too little floor around the object to compare with (the mask fills the image).
    NoFloor,
    /// Nothing next to the object's base is darker than the floor by the margin; the
    /// darkest cell there reached this ratio to the floor.
    NoDarkRegion { darkest_ratio: f64 },
    /// The dark region at the base is too small to be the object's shadow (its area as a
    /// fraction of the object's).
    TooSmall { area_fraction: f64 },
}

impl std::fmt::Display for NoShadow {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NoShadow::NoFloor => write!(
                f,
                "no shadow found: the mask leaves too little floor around the object to compare with"
            ),
            NoShadow::NoDarkRegion { darkest_ratio } => write!(
                f,
                "no shadow found: nothing next to the object's base is darker than the floor \
                 around it by the margin (darkest: {:.0} % of the floor's luminance)",
                darkest_ratio * 100.0
            ),
            NoShadow::TooSmall { area_fraction } => write!(
                f,
                "no shadow found: the dark region at the object's base is too small \
                 ({:.1} % of the object's area)",
                area_fraction * 100.0
            ),
        }
    }
}

/// A vector of `n` copies of `value`, or an error instead of an abort when memory is short.
pub(crate) fn try_buffer<T: Clone>(n: usize, value: T) -> Result<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| Error::Stage {
        stage: "shadow",
        reason: format!("cannot allocate a buffer of {n} elements"),
    })?;
    v.resize(n, value);
    Ok(v)
}

/// Finds the shadow `image`'s object (where `mask > 0.5`, image-sized) casts on the
/// surface it stands on, and proposes a quad over it. The outer error is for bad input (a
/// mask of another size, an empty mask, bad parameters) or memory; the inner one says why
/// no shadow was found.
pub fn find_shadow(
    image: &Image,
    mask: &Plane,
    params: &ShadowParams,
) -> Result<std::result::Result<ShadowEstimate, NoShadow>> {
    params.validate()?;
    if (mask.width, mask.height) != (image.width, image.height) {
        return Err(Error::SizeMismatch {
            what: "the mask".into(),
            got_w: mask.width,
            got_h: mask.height,
            want_w: image.width,
            want_h: image.height,
        });
    }
    let grid = cues::Grid::reduce(image, mask, params.max_side)?;
    let Some(object) = grid.object()? else {
        return Err(Error::EmptyMask);
    };
    let floor = match cues::FloorCues::estimate(&grid, &object)? {
        Some(f) => f,
        None => return Ok(Err(NoShadow::NoFloor)),
    };
    let region = match region::grow(&grid, &object, &floor, params)? {
        Ok(r) => r,
        Err(why) => return Ok(Err(why)),
    };
    let dir = direction::estimate(&grid, &object, &region);
    let quad = quad::fit(&grid, &object, &region, &dir);
    let f = grid.factor as f64;
    let conf = direction::confidence(&region, &object, &dir);
    Ok(Ok(ShadowEstimate {
        mask: ShadowMask {
            width: image.width,
            height: image.height,
            factor: grid.factor,
            cells_w: grid.width,
            cells_h: grid.height,
            cells: region.cells,
        },
        base: [object.base[0] * f, object.base[1] * f],
        direction_deg: dir.direction_deg(),
        confidence: conf,
        elevation_deg: dir.elevation_deg,
        quad: quad.map(|c| [c[0] * f, c[1] * f]),
    }))
}
