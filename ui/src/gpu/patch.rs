//! The glass in the live preview: the rectangles of the GPU's copy of the photo that the
//! visible layers' glass (or the selected layer's rebuilt background, in the "Background"
//! view) replace, computed on the CPU from the worker's result.
//!
//! The engine's export pastes a full-resolution glass into the photo
//! ([`caustics::glass::paste_glass`]); the preview's glass is on a reduced pipe's grid, so
//! here it is sampled bilinearly at each full-resolution pixel, weighted by the layer's
//! current mask, and block-averaged to the texture's reduction. At factor 1 and reduction 1
//! this is the engine's paste, bit for bit (a test checks it), so the GPU composite over the
//! patched texture is the export's.
//!
//! Only the glass frames are written, and a patch that goes away is undone by writing the
//! photo back over its rectangle: a change of the glass costs the object's area, never the
//! photo's.

use caustics::glass::background::Role;
use caustics::glass::{Background, GlassFrame};
use caustics::raster::{Image, Plane, Rect};
use std::sync::Arc;

/// One thing pasted into the photo.
#[derive(Clone, Debug)]
pub enum Patch {
    /// A layer's glass over `frame` (full-resolution pixels), on a pipe of factor `factor`,
    /// put in where `mask` covers.
    Glass {
        frame: Rect,
        factor: usize,
        glass: Arc<GlassFrame>,
        mask: Arc<Plane>,
    },
    /// A layer's rebuilt background (the hole only) around `frame`.
    Background {
        frame: Rect,
        factor: usize,
        background: Arc<Background>,
    },
}

impl Patch {
    /// The full-resolution rectangle the patch may change, clipped to a `w × h` image.
    pub fn rect(&self, w: usize, h: usize) -> Option<Rect> {
        let r = match self {
            Patch::Glass { frame, .. } => *frame,
            Patch::Background {
                frame,
                factor,
                background,
            } => {
                let m = (background.margin * factor) as i64;
                Rect::new(
                    frame.x - m,
                    frame.y - m,
                    background.width * factor,
                    background.height * factor,
                )
            }
        };
        r.clip(w, h)
    }

    /// The patch's origin (full-resolution pixels) and its grid.
    fn grid(&self) -> ((i64, i64), usize, usize, usize, &[[f32; 3]]) {
        match self {
            Patch::Glass {
                frame,
                factor,
                glass,
                ..
            } => (
                (frame.x, frame.y),
                *factor,
                glass.width,
                glass.height,
                &glass.rgb,
            ),
            Patch::Background {
                frame,
                factor,
                background: b,
            } => {
                let m = (b.margin * factor) as i64;
                (
                    (frame.x - m, frame.y - m),
                    *factor,
                    b.width,
                    b.height,
                    &b.filled,
                )
            }
        }
    }

    /// The patch at full-resolution pixel `(x, y)`: its colour and weight (0: the photo's).
    fn at(&self, x: usize, y: usize) -> ([f32; 3], f32) {
        let ((ox, oy), f, gw, gh, rgb) = self.grid();
        if gw == 0 || gh == 0 {
            return ([0.0; 3], 0.0);
        }
        let (rx, ry) = (x as i64 - ox, y as i64 - oy);
        if rx < 0 || ry < 0 {
            return ([0.0; 3], 0.0);
        }
        let w = match self {
            Patch::Glass { mask, .. } => mask.get(x, y).clamp(0.0, 1.0),
            Patch::Background { background, .. } => {
                let (cx, cy) = (rx as usize / f, ry as usize / f);
                if cx >= gw || cy >= gh {
                    return ([0.0; 3], 0.0);
                }
                (background.role[cy * gw + cx] == Role::Hole) as u8 as f32
            }
        };
        if w <= 0.0 {
            return ([0.0; 3], 0.0);
        }
        if f == 1 {
            let (cx, cy) = (rx as usize, ry as usize);
            if cx >= gw || cy >= gh {
                return ([0.0; 3], 0.0);
            }
            return (rgb[cy * gw + cx], w);
        }
        // Pixel centres on the pipe's grid, bilinear, clamped at its edges.
        let u = ((rx as f32 + 0.5) / f as f32 - 0.5).clamp(0.0, (gw - 1) as f32);
        let v = ((ry as f32 + 0.5) / f as f32 - 0.5).clamp(0.0, (gh - 1) as f32);
        let (x0, y0) = (u.floor() as usize, v.floor() as usize);
        let (x1, y1) = ((x0 + 1).min(gw - 1), (y0 + 1).min(gh - 1));
        let (a, b) = (u - x0 as f32, v - y0 as f32);
        let p = |x: usize, y: usize| rgb[y * gw + x];
        let mut c = [0.0f32; 3];
        for (k, c) in c.iter_mut().enumerate() {
            let top = p(x0, y0)[k] * (1.0 - a) + p(x1, y0)[k] * a;
            let bottom = p(x0, y1)[k] * (1.0 - a) + p(x1, y1)[k] * a;
            *c = top * (1.0 - b) + bottom * b;
        }
        (c, w)
    }
}

/// The photo at full-resolution pixel `(x, y)` with `patches` pasted in order (as the
/// engine's paste: `w · patch + (1 − w) · photo`, the photo's own bits where no patch
/// covers; alpha kept).
fn composed(image: &Image, patches: &[Patch], x: usize, y: usize) -> [f32; 4] {
    let mut px = image.pixels[y * image.width + x];
    for p in patches {
        let (g, m) = p.at(x, y);
        if m <= 0.0 {
            continue;
        }
        for c in 0..3 {
            px[c] = if m >= 1.0 {
                g[c]
            } else {
                m * g[c] + (1.0 - m) * px[c]
            };
        }
    }
    px
}

/// A texture's rectangle of texels: x, y, width, height.
pub type TexelRect = (usize, usize, usize, usize);

/// The texels of `rect` (full-resolution pixels) of a texture that holds `image` reduced
/// by `k` (each texel the mean of its k × k block, as the upload has it): the texel
/// rectangle `(x, y, w, h)` and its row-major values. At most the texture's size (16 bytes
/// a texel); `None` when that much memory cannot be had.
pub fn texels(
    image: &Image,
    patches: &[Patch],
    rect: Rect,
    k: usize,
) -> Option<(TexelRect, Vec<[f32; 4]>)> {
    let k = k.max(1);
    let (tw, th) = (image.width.div_ceil(k), image.height.div_ceil(k));
    let x0 = rect.x.max(0) as usize / k;
    let y0 = rect.y.max(0) as usize / k;
    let x1 = ((rect.x.max(0) as usize + rect.width).div_ceil(k)).min(tw);
    let y1 = ((rect.y.max(0) as usize + rect.height).div_ceil(k)).min(th);
    let (w, h) = (x1.saturating_sub(x0), y1.saturating_sub(y0));
    let mut out = Vec::new();
    out.try_reserve_exact(w * h).ok()?;
    for ty in y0..y0 + h {
        for tx in x0..x0 + w {
            if k == 1 {
                out.push(composed(image, patches, tx, ty));
                continue;
            }
            let mut s = [0.0f32; 4];
            let mut n = 0;
            for y in ty * k..((ty + 1) * k).min(image.height) {
                for x in tx * k..((tx + 1) * k).min(image.width) {
                    let p = composed(image, patches, x, y);
                    for c in 0..4 {
                        s[c] += p[c];
                    }
                    n += 1;
                }
            }
            out.push(s.map(|v| v / n.max(1) as f32));
        }
    }
    Some(((x0, y0, w, h), out))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> (Image, Plane) {
        let image = Image::from_fn(40, 30, |x, y| [x as f32 / 40.0, y as f32 / 30.0, 0.25, 1.0]);
        let mask = Plane::from_fn(40, 30, |x, y| {
            let d = ((x as f32 - 20.0).powi(2) + (y as f32 - 15.0).powi(2)).sqrt();
            (8.0 - d).clamp(0.0, 1.0)
        });
        (image, mask)
    }

    fn glass(w: usize, h: usize) -> GlassFrame {
        GlassFrame {
            width: w,
            height: h,
            rgb: (0..w * h)
                .map(|i| [0.9, (i % 7) as f32 / 7.0, 0.1])
                .collect(),
        }
    }

    #[test]
    fn at_full_resolution_it_is_the_engines_paste() {
        let (image, mask) = scene();
        let frame = Rect::new(10, 5, 20, 20);
        let g = glass(20, 20);
        let pasted = caustics::glass::paste_glass(&image, &mask, frame, &g).unwrap();
        let patch = Patch::Glass {
            frame,
            factor: 1,
            glass: Arc::new(g),
            mask: Arc::new(mask),
        };
        let ((x0, y0, w, h), t) = texels(&image, &[patch], frame, 1).unwrap();
        assert_eq!((x0, y0, w, h), (10, 5, 20, 20));
        for y in 0..h {
            for x in 0..w {
                let a = t[y * w + x].map(f32::to_bits);
                let b = pasted.get(x0 + x, y0 + y).map(f32::to_bits);
                assert_eq!(a, b, "({x}, {y})");
            }
        }
    }

    #[test]
    fn outside_the_mask_and_where_nothing_is_pasted_the_photo_stays() {
        let (image, mask) = scene();
        let frame = Rect::new(8, 4, 24, 22);
        let patch = Patch::Glass {
            frame,
            factor: 3,
            glass: Arc::new(glass(8, 8)),
            mask: Arc::new(mask.clone()),
        };
        let ((x0, y0, w, _), t) = texels(&image, std::slice::from_ref(&patch), frame, 1).unwrap();
        for (i, v) in t.iter().enumerate() {
            let (x, y) = (x0 + i % w, y0 + i / w);
            if mask.get(x, y) == 0.0 {
                assert_eq!(v.map(f32::to_bits), image.get(x, y).map(f32::to_bits));
            } else if mask.get(x, y) >= 1.0 {
                assert_eq!(v[0], 0.9, "the glass's red, sampled from a constant");
            }
        }
        // Nothing pasted: the photo (a patch that goes away writes this back).
        let ((_, _, _, _), t0) = texels(&image, &[], frame, 1).unwrap();
        for (i, v) in t0.iter().enumerate() {
            let (x, y) = (x0 + i % w, y0 + i / w);
            assert_eq!(*v, image.get(x, y));
        }
        // Reduced by 2: each texel the mean of its block, as the upload reduces the photo.
        let ((rx, ry, rw, rh), t2) = texels(&image, &[], Rect::new(0, 0, 40, 30), 2).unwrap();
        assert_eq!((rx, ry, rw, rh), (0, 0, 20, 15));
        let want =
            image.get(2, 2)[0] + image.get(3, 2)[0] + image.get(2, 3)[0] + image.get(3, 3)[0];
        assert!((t2[rw + 1][0] - want / 4.0).abs() < 1e-6);
    }
}
