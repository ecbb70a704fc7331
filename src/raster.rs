//! In-memory rasters: linear-light RGBA images and single-channel planes.
//!
//! Everything the engine computes on is `f32` in linear light; sRGB exists only at file
//! boundaries ([`crate::io`]). Pixel (x, y) has its centre at (x + 0.5, y + 0.5), x right, y down.

/// Rec. 709 / sRGB luminance weights on linear RGB.
pub const LUMA: [f32; 3] = [0.2126, 0.7152, 0.0722];

#[inline]
pub fn luminance(rgb: [f32; 3]) -> f32 {
    LUMA[0] * rgb[0] + LUMA[1] * rgb[1] + LUMA[2] * rgb[2]
}

/// A single-channel raster (mask, depth, symmetry map, projected map), row-major.
#[derive(Clone, PartialEq)]
pub struct Plane {
    pub width: usize,
    pub height: usize,
    pub data: Vec<f32>,
}

impl std::fmt::Debug for Plane {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Plane({}×{})", self.width, self.height)
    }
}

impl Plane {
    pub fn new(width: usize, height: usize) -> Self {
        Self::filled(width, height, 0.0)
    }

    pub fn filled(width: usize, height: usize, value: f32) -> Self {
        Plane {
            width,
            height,
            data: vec![value; width * height],
        }
    }

    /// A zero plane for stage `stage`, reserved fallibly: a size the system refuses (or
    /// whose pixel count overflows) is [`crate::Error::OutOfMemory`] naming the stage.
    pub fn try_new(stage: &'static str, width: usize, height: usize) -> crate::Result<Self> {
        let n = width.checked_mul(height).ok_or(crate::Error::OutOfMemory {
            stage,
            bytes: u64::MAX,
        })?;
        Ok(Plane {
            width,
            height,
            data: crate::error::try_vec(stage, n, 0.0)?,
        })
    }

    pub fn from_fn(width: usize, height: usize, mut f: impl FnMut(usize, usize) -> f32) -> Self {
        let mut data = Vec::with_capacity(width * height);
        for y in 0..height {
            for x in 0..width {
                data.push(f(x, y));
            }
        }
        Plane {
            width,
            height,
            data,
        }
    }

    /// [`Plane::from_fn`] reserved fallibly for `stage` (see [`Plane::try_new`]).
    pub fn try_from_fn(
        stage: &'static str,
        width: usize,
        height: usize,
        mut f: impl FnMut(usize, usize) -> f32,
    ) -> crate::Result<Self> {
        let n = width.checked_mul(height).ok_or(crate::Error::OutOfMemory {
            stage,
            bytes: u64::MAX,
        })?;
        let mut data = crate::error::try_with_capacity(stage, n)?;
        for y in 0..height {
            for x in 0..width {
                data.push(f(x, y));
            }
        }
        Ok(Plane {
            width,
            height,
            data,
        })
    }

    /// A copy, reserved fallibly for `stage`.
    pub fn try_clone(&self, stage: &'static str) -> crate::Result<Plane> {
        let mut data = crate::error::try_with_capacity(stage, self.data.len())?;
        data.extend_from_slice(&self.data);
        Ok(Plane { data, ..*self })
    }

    /// [`Plane::crop`] reserved fallibly for `stage`.
    pub fn try_crop(&self, stage: &'static str, rect: Rect) -> crate::Result<Plane> {
        Plane::try_from_fn(stage, rect.width, rect.height, |x, y| {
            self.get_or_zero(rect.x + x as i64, rect.y + y as i64)
        })
    }

    /// [`Plane::downscale`] reserved fallibly for `stage`; a factor of 1 moves `self` through.
    pub fn try_downscale(self, stage: &'static str, factor: usize) -> crate::Result<Plane> {
        if factor <= 1 {
            return Ok(self);
        }
        let w = self.width.div_ceil(factor);
        let h = self.height.div_ceil(factor);
        Plane::try_from_fn(stage, w, h, |x, y| self.block_mean(factor, x, y))
    }

    #[inline]
    pub fn get(&self, x: usize, y: usize) -> f32 {
        self.data[y * self.width + x]
    }

    #[inline]
    pub fn set(&mut self, x: usize, y: usize, v: f32) {
        self.data[y * self.width + x] = v;
    }

    /// Value at (x, y), 0 outside the raster (the background of masks and depth maps).
    #[inline]
    pub fn get_or_zero(&self, x: i64, y: i64) -> f32 {
        if x < 0 || y < 0 || x >= self.width as i64 || y >= self.height as i64 {
            0.0
        } else {
            self.data[y as usize * self.width + x as usize]
        }
    }

    /// Bilinear sample at continuous coordinates (pixel centres at +0.5), zero outside.
    #[inline]
    pub fn sample_bilinear(&self, x: f32, y: f32) -> f32 {
        let fx = x - 0.5;
        let fy = y - 0.5;
        let x0 = fx.floor();
        let y0 = fy.floor();
        let tx = fx - x0;
        let ty = fy - y0;
        let (x0, y0) = (x0 as i64, y0 as i64);
        let a = self.get_or_zero(x0, y0);
        let b = self.get_or_zero(x0 + 1, y0);
        let c = self.get_or_zero(x0, y0 + 1);
        let d = self.get_or_zero(x0 + 1, y0 + 1);
        (a * (1.0 - tx) + b * tx) * (1.0 - ty) + (c * (1.0 - tx) + d * tx) * ty
    }

    /// The sub-raster `rect`, zero where it leaves this raster.
    pub fn crop(&self, rect: Rect) -> Plane {
        Plane::from_fn(rect.width, rect.height, |x, y| {
            self.get_or_zero(rect.x + x as i64, rect.y + y as i64)
        })
    }

    /// This raster placed with its top-left at `(x0, y0)` in a `width × height` raster, 0
    /// elsewhere; what leaves it is dropped. The buffer is allocated fallibly (a raster of
    /// the image's size, bounded by the loader's [`MAX_PIXELS`](crate::io::MAX_PIXELS)).
    pub fn placed(&self, x0: i64, y0: i64, width: usize, height: usize) -> crate::Result<Plane> {
        let n = width.checked_mul(height).ok_or_else(|| {
            crate::Error::param("raster", format!("{width}×{height}"), "too large")
        })?;
        let mut data = Vec::new();
        data.try_reserve_exact(n).map_err(|_| crate::Error::Stage {
            stage: "place",
            reason: format!("cannot allocate a {width}×{height} raster"),
        })?;
        data.resize(n, 0.0);
        let mut out = Plane {
            width,
            height,
            data,
        };
        for y in 0..self.height {
            let iy = y0 + y as i64;
            if iy < 0 || iy >= height as i64 {
                continue;
            }
            for x in 0..self.width {
                let ix = x0 + x as i64;
                if ix >= 0 && ix < width as i64 {
                    out.data[iy as usize * width + ix as usize] = self.data[y * self.width + x];
                }
            }
        }
        Ok(out)
    }

    /// The pixels of `rect` (which lies inside this raster) set to `values`, row-major:
    /// what [`Plane::crop`] of `rect` would give back afterwards.
    pub fn write_rect(&mut self, rect: Rect, values: &[f32]) {
        let (x0, y0, w) = (rect.x as usize, rect.y as usize, self.width);
        for (j, row) in values.chunks(rect.width).take(rect.height).enumerate() {
            let i = (y0 + j) * w + x0;
            self.data[i..i + rect.width].copy_from_slice(row);
        }
    }

    pub fn max(&self) -> f32 {
        self.data.iter().copied().fold(0.0f32, f32::max)
    }

    pub fn sum(&self) -> f64 {
        self.data.iter().map(|&v| v as f64).sum()
    }

    /// Box-filtered downscale by an integer factor (partial blocks at the edge are averaged
    /// over the pixels they hold), used to build the preview pipe.
    pub fn downscale(&self, factor: usize) -> Plane {
        if factor <= 1 {
            return self.clone();
        }
        let w = self.width.div_ceil(factor);
        let h = self.height.div_ceil(factor);
        Plane::from_fn(w, h, |x, y| self.block_mean(factor, x, y))
    }

    /// Pixel (x, y) of [`Plane::downscale`] by `factor`: the mean of its block.
    pub fn block_mean(&self, factor: usize, x: usize, y: usize) -> f32 {
        let (x0, y0) = (x * factor, y * factor);
        let (x1, y1) = (
            (x0 + factor).min(self.width),
            (y0 + factor).min(self.height),
        );
        let mut s = 0.0f64;
        for row in self.data[y0 * self.width..y1 * self.width].chunks(self.width) {
            for &v in &row[x0..x1] {
                s += v as f64;
            }
        }
        (s / ((x1 - x0) * (y1 - y0)) as f64) as f32
    }
}

/// A linear-light RGBA image, straight (not premultiplied) alpha.
#[derive(Clone, PartialEq)]
pub struct Image {
    pub width: usize,
    pub height: usize,
    pub pixels: Vec<[f32; 4]>,
    /// Whether the source had an alpha channel worth writing back out.
    pub has_alpha: bool,
}

impl std::fmt::Debug for Image {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Image({}×{}, alpha: {})",
            self.width, self.height, self.has_alpha
        )
    }
}

impl Image {
    pub fn new(width: usize, height: usize) -> Self {
        Image {
            width,
            height,
            pixels: vec![[0.0, 0.0, 0.0, 1.0]; width * height],
            has_alpha: false,
        }
    }

    pub fn from_fn(
        width: usize,
        height: usize,
        mut f: impl FnMut(usize, usize) -> [f32; 4],
    ) -> Self {
        let mut pixels = Vec::with_capacity(width * height);
        for y in 0..height {
            for x in 0..width {
                pixels.push(f(x, y));
            }
        }
        Image {
            width,
            height,
            pixels,
            has_alpha: false,
        }
    }

    #[inline]
    pub fn get(&self, x: usize, y: usize) -> [f32; 4] {
        self.pixels[y * self.width + x]
    }

    /// Linear luminance of every pixel.
    pub fn luminance(&self) -> Plane {
        Plane {
            width: self.width,
            height: self.height,
            data: self
                .pixels
                .iter()
                .map(|p| luminance([p[0], p[1], p[2]]))
                .collect(),
        }
    }

    /// Luminance of the sub-rectangle `rect`, zero outside the image.
    pub fn luminance_in(&self, rect: Rect) -> Plane {
        self.try_luminance_in("luminance", rect)
            .unwrap_or_else(|e| panic!("{e}"))
    }

    /// [`Image::luminance_in`] reserved fallibly for `stage`.
    pub fn try_luminance_in(&self, stage: &'static str, rect: Rect) -> crate::Result<Plane> {
        Plane::try_from_fn(stage, rect.width, rect.height, |x, y| {
            let (ix, iy) = (rect.x + x as i64, rect.y + y as i64);
            if ix < 0 || iy < 0 || ix >= self.width as i64 || iy >= self.height as i64 {
                0.0
            } else {
                let p = self.get(ix as usize, iy as usize);
                luminance([p[0], p[1], p[2]])
            }
        })
    }

    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// A copy, reserved fallibly for `stage`.
    pub fn try_clone(&self, stage: &'static str) -> crate::Result<Image> {
        let mut pixels = crate::error::try_with_capacity(stage, self.pixels.len())?;
        pixels.extend_from_slice(&self.pixels);
        Ok(Image { pixels, ..*self })
    }

    /// Replaces non-finite values (see below); returns how many pixels were changed so the
    /// caller can warn.
    pub fn sanitize(&mut self) -> usize {
        // +Inf becomes the brightest finite colour value (alpha does not count: it is
        // coverage, not light); NaN and −Inf become 0; a non-finite alpha becomes opaque.
        let mut max_finite = 0.0f32;
        for p in &self.pixels {
            for &c in &p[..3] {
                if c.is_finite() {
                    max_finite = max_finite.max(c);
                }
            }
        }
        let mut bad = 0;
        for p in &mut self.pixels {
            let mut pixel_bad = false;
            for c in p[..3].iter_mut() {
                if !c.is_finite() {
                    pixel_bad = true;
                    *c = if *c == f32::INFINITY { max_finite } else { 0.0 };
                }
            }
            if !p[3].is_finite() {
                pixel_bad = true;
                p[3] = 1.0;
            }
            bad += pixel_bad as usize;
        }
        bad
    }
}

/// An axis-aligned rectangle of whole pixels; may extend beyond the image (x, y negative).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Rect {
    pub x: i64,
    pub y: i64,
    pub width: usize,
    pub height: usize,
}

impl Rect {
    pub fn new(x: i64, y: i64, width: usize, height: usize) -> Self {
        Rect {
            x,
            y,
            width,
            height,
        }
    }

    /// Grown by `margin` pixels on every side.
    pub fn expand(self, margin: usize) -> Rect {
        Rect {
            x: self.x - margin as i64,
            y: self.y - margin as i64,
            width: self.width + 2 * margin,
            height: self.height + 2 * margin,
        }
    }

    /// Intersection with `[0, w) × [0, h)`; `None` when empty.
    pub fn clip(self, w: usize, h: usize) -> Option<Rect> {
        let x0 = self.x.max(0);
        let y0 = self.y.max(0);
        let x1 = (self.x + self.width as i64).min(w as i64);
        let y1 = (self.y + self.height as i64).min(h as i64);
        (x1 > x0 && y1 > y0).then(|| Rect::new(x0, y0, (x1 - x0) as usize, (y1 - y0) as usize))
    }

    pub fn area(&self) -> usize {
        self.width * self.height
    }
}

/// The 4-connected neighbours of pixel `i` of a `w × h` grid (row-major) that lie on it.
pub fn neighbours4(i: usize, w: usize, h: usize) -> impl Iterator<Item = usize> {
    let (x, y) = (i % w, i / w);
    [
        (x > 0).then(|| i - 1),
        (x + 1 < w).then(|| i + 1),
        (y > 0).then(|| i - w),
        (y + 1 < h).then(|| i + w),
    ]
    .into_iter()
    .flatten()
}

/// Bounding box of the pixels where `mask > threshold`; `None` for an empty mask.
pub fn bounding_box(mask: &Plane, threshold: f32) -> Option<Rect> {
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0usize, 0usize);
    for y in 0..mask.height {
        let row = &mask.data[y * mask.width..(y + 1) * mask.width];
        if let Some(first) = row.iter().position(|&v| v > threshold) {
            let last = row.iter().rposition(|&v| v > threshold).unwrap();
            x0 = x0.min(first);
            x1 = x1.max(last);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    (x0 != usize::MAX).then(|| Rect::new(x0 as i64, y0 as i64, x1 - x0 + 1, y1 - y0 + 1))
}

/// The most pixels [`grow_mask`] grows or shrinks a mask by in one call.
pub const MAX_MASK_GROW: usize = 64;

/// `mask` grown (`by > 0`) or shrunk (`by < 0`) by `|by|` pixels (at most
/// [`MAX_MASK_GROW`]): each of `|by|` passes takes every pixel's greatest (growing) or least
/// (shrinking) value over itself and its neighbours, the 4 of them on odd passes and the 8
/// on even ones, so the reach is an octagon within 6 % of a disc of radius `|by|` and a soft
/// edge keeps its ramp. Neighbours off the image are not taken into account, so a mask that
/// touches the border still does after shrinking. What changes lies in the mask's bounding
/// box grown by `|by|`: that rectangle (clipped to the image) and its new values, row-major;
/// `None` when nothing would change (an empty mask, `by == 0`). Used by the editor's Grow
/// and Shrink, for the edge of an object a hand-drawn mask misses by a pixel or two.
pub fn grow_mask(mask: &Plane, by: i32) -> crate::Result<Option<(Rect, Vec<f32>)>> {
    use rayon::prelude::*;
    const STAGE: &str = "mask";
    let n = by.unsigned_abs() as usize;
    if n == 0 {
        return Ok(None);
    }
    if n > MAX_MASK_GROW {
        return Err(crate::Error::Stage {
            stage: STAGE,
            reason: format!("a mask grows or shrinks by at most {MAX_MASK_GROW} px, not {n}"),
        });
    }
    let Some(bbox) = bounding_box(mask, 0.0) else {
        return Ok(None);
    };
    let grow = by > 0;
    let reach = if grow { n } else { 0 };
    let Some(r) = bbox.expand(reach).clip(mask.width, mask.height) else {
        return Ok(None);
    };
    let (w, h) = (r.width, r.height);
    let (ox, oy) = (r.x as usize, r.y as usize);
    let mut cur = mask.try_crop(STAGE, r)?.data;
    let mut next = crate::error::try_vec(STAGE, w * h, 0f32)?;
    // Pixels of the image beyond the rectangle are 0 (it holds the whole mask), those off
    // the image are skipped.
    let (iw, ih) = (mask.width as i64, mask.height as i64);
    for pass in 0..n {
        let diagonal = pass % 2 == 1;
        let src = &cur;
        next.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
            for (x, out) in row.iter_mut().enumerate() {
                let mut v = src[y * w + x];
                for dy in -1i64..=1 {
                    for dx in -1i64..=1 {
                        if (dx == 0 && dy == 0) || (!diagonal && dx != 0 && dy != 0) {
                            continue;
                        }
                        let (gx, gy) = (ox as i64 + x as i64 + dx, oy as i64 + y as i64 + dy);
                        if gx < 0 || gy < 0 || gx >= iw || gy >= ih {
                            continue;
                        }
                        let (lx, ly) = (x as i64 + dx, y as i64 + dy);
                        let u = if lx < 0 || ly < 0 || lx >= w as i64 || ly >= h as i64 {
                            0.0
                        } else {
                            src[ly as usize * w + lx as usize]
                        };
                        v = if grow { v.max(u) } else { v.min(u) };
                    }
                }
                *out = v;
            }
        });
        std::mem::swap(&mut cur, &mut next);
    }
    Ok(Some((r, cur)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The direct definition: the greatest (least) value within Euclidean distance `n`.
    fn disc(mask: &Plane, n: usize, grow: bool, x: usize, y: usize) -> f32 {
        let mut v = mask.get(x, y);
        let r = n as i64;
        for dy in -r..=r {
            for dx in -r..=r {
                let (gx, gy) = (x as i64 + dx, y as i64 + dy);
                if dx * dx + dy * dy > r * r
                    || gx < 0
                    || gy < 0
                    || gx >= mask.width as i64
                    || gy >= mask.height as i64
                {
                    continue;
                }
                let u = mask.get(gx as usize, gy as usize);
                v = if grow { v.max(u) } else { v.min(u) };
            }
        }
        v
    }

    #[test]
    fn a_grown_mask_reaches_about_a_disc_and_a_shrunk_one_gives_its_edge_back() {
        // A soft-edged disc of radius 12 on 64 × 48, touching nothing.
        let m = Plane::from_fn(64, 48, |x, y| {
            let d = ((x as f32 + 0.5 - 30.0).powi(2) + (y as f32 + 0.5 - 24.0).powi(2)).sqrt();
            (12.0 - d).clamp(0.0, 1.0)
        });
        for n in [1usize, 3, 6] {
            let (r, v) = grow_mask(&m, n as i32).unwrap().unwrap();
            let b = bounding_box(&m, 0.0).unwrap().expand(n);
            assert_eq!(r, b);
            let mut g = m.clone();
            g.write_rect(r, &v);
            assert_eq!(g.crop(r).data, v);
            // Every value lies between the disc of radius n·0.94 and that of n·1.06, and
            // growing never lowers a value.
            let (inner, outer) = (
                (n as f64 * 0.94) as usize,
                (n as f64 * 1.06).ceil() as usize,
            );
            for y in 0..48 {
                for x in 0..64 {
                    let got = g.get(x, y);
                    assert!(got >= m.get(x, y));
                    assert!(got >= disc(&m, inner, true, x, y) - 1e-6, "{n} {x} {y}");
                    assert!(got <= disc(&m, outer, true, x, y) + 1e-6, "{n} {x} {y}");
                }
            }
            // Shrinking the grown mask by as much never leaves more than the original's
            // support grown by a pixel, and keeps its core.
            let (sr, sv) = grow_mask(&g, -(n as i32)).unwrap().unwrap();
            for y in 0..sr.height {
                for x in 0..sr.width {
                    let (gx, gy) = (sr.x as usize + x, sr.y as usize + y);
                    let s = sv[y * sr.width + x];
                    assert!(s <= g.get(gx, gy));
                    if disc(&m, 1, true, gx, gy) == 0.0 {
                        assert_eq!(s, 0.0, "{n} {gx} {gy}");
                    }
                    if m.get(gx, gy) == 1.0 && disc(&m, n, false, gx, gy) == 1.0 {
                        assert_eq!(s, 1.0);
                    }
                }
            }
        }
        // An empty mask, no step and too large a step.
        assert!(grow_mask(&Plane::new(8, 8), 3).unwrap().is_none());
        assert!(grow_mask(&m, 0).unwrap().is_none());
        assert!(grow_mask(&m, MAX_MASK_GROW as i32 + 1).is_err());
        // A mask filling the image stays full when shrunk (the border is not a hole).
        let full = Plane::filled(16, 12, 1.0);
        let (_, v) = grow_mask(&full, -4).unwrap().unwrap();
        assert!(v.iter().all(|&v| v == 1.0));
    }

    #[test]
    fn bounding_box_finds_extent_and_rejects_empty() {
        let mut m = Plane::new(10, 8);
        assert_eq!(bounding_box(&m, 0.0), None);
        m.set(2, 3, 1.0);
        m.set(7, 5, 0.5);
        assert_eq!(bounding_box(&m, 0.0), Some(Rect::new(2, 3, 6, 3)));
    }

    #[test]
    fn bilinear_sampling_hits_pixel_centres_exactly() {
        let p = Plane::from_fn(4, 3, |x, y| (x + 10 * y) as f32);
        assert_eq!(p.sample_bilinear(2.5, 1.5), 12.0);
        assert!((p.sample_bilinear(2.0, 1.5) - 11.5).abs() < 1e-6);
        assert_eq!(p.sample_bilinear(-3.0, 1.5), 0.0);
    }

    #[test]
    fn downscale_averages_blocks_including_partial_edges() {
        let p = Plane::from_fn(5, 3, |x, _| x as f32);
        let d = p.downscale(2);
        assert_eq!((d.width, d.height), (3, 2));
        assert_eq!(d.get(0, 0), 0.5);
        assert_eq!(d.get(2, 1), 4.0);
    }

    #[test]
    fn sanitize_counts_and_replaces_non_finite() {
        let mut img = Image::from_fn(3, 1, |x, _| match x {
            0 => [f32::NAN, 0.5, 0.5, 1.0],
            1 => [f32::INFINITY, 2.0, 0.0, 1.0],
            _ => [0.1, 0.2, 0.3, 1.0],
        });
        assert_eq!(img.sanitize(), 2);
        assert_eq!(img.get(0, 0)[0], 0.0);
        assert_eq!(img.get(1, 0)[0], 2.0);
        assert!(img.pixels.iter().flatten().all(|c| c.is_finite()));
    }
}
