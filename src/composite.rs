//! Luminance adjustment (eq. 2 and 3): `Lc = L + Σᵢ αᵢ S'ᵢ` on linear luminance.
//!
//! The added light `ΔL` is given the pixel's own chromaticity where the pixel has colour to
//! keep, so the surface looks lit rather than painted over: `rgb' = rgb + ΔL · c` with
//! `c = rgb / L` when `L ≥ black_level`. Below `black_level` the chromaticity is noise, so
//! `c` blends towards white: `c = (rgb + (black_level − L)·1) / black_level`, continuous at
//! the threshold and pure white at L = 0 (negative components, possible in EXR, count as 0
//! here). Either way `luminance(c) = 1`, so the output's
//! luminance is exactly `L + ΔL`. A tint (coloured glass) multiplies `c` and is renormalised
//! to unit luminance, so it changes hue, never the amount of light. Pixels with `ΔL = 0`
//! (α = 0, outside every quad) are left untouched, bit for bit.

use crate::projection::PlacedPlane;
use crate::raster::{luminance, Image};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CompositeParams {
    /// Colour of the light through the glass, linear RGB; `[1, 1, 1]` is clear glass.
    pub tint: [f32; 3],
    /// Luminance below which a pixel's chromaticity is not kept (see module docs).
    pub black_level: f32,
}

impl Default for CompositeParams {
    fn default() -> Self {
        CompositeParams {
            tint: [1.0, 1.0, 1.0],
            black_level: 0.005,
        }
    }
}

impl CompositeParams {
    pub fn validate(&self) -> Result<()> {
        if self.tint.iter().any(|c| !c.is_finite() || *c < 0.0) || luminance(self.tint) <= 0.0 {
            return Err(Error::param(
                "composite.tint",
                format!("{:?}", self.tint),
                "components must be finite, ≥ 0 and not all 0",
            ));
        }
        if !(self.black_level.is_finite() && self.black_level > 0.0) {
            return Err(Error::param(
                "composite.black_level",
                self.black_level,
                "must be finite and > 0",
            ));
        }
        Ok(())
    }
}

/// Checks an α: finite and ≥ 0 (negative light is not a caustic).
pub fn validate_alpha(name: &'static str, alpha: f64) -> Result<()> {
    if alpha.is_finite() && (0.0..=1e6).contains(&alpha) {
        Ok(())
    } else {
        Err(Error::param(
            name,
            alpha,
            "α must be a finite number in [0, 1e6]",
        ))
    }
}

/// One term `αᵢ S'ᵢ` of eq. 3.
#[derive(Clone, Copy)]
pub struct Layer<'a> {
    pub alpha: f32,
    pub map: &'a PlacedPlane,
}

/// The colour one unit of added luminance takes at a pixel of colour `rgb`.
#[inline]
pub fn added_colour(rgb: [f32; 3], p: &CompositeParams) -> [f32; 3] {
    // Negative components (EXR) carry no chromaticity light can take: blend from the
    // non-negative part, so the added colour is never negative and still of unit luminance.
    let rgb = [rgb[0].max(0.0), rgb[1].max(0.0), rgb[2].max(0.0)];
    let l = luminance(rgb);
    let b = p.black_level;
    let mut c = if l >= b {
        [rgb[0] / l, rgb[1] / l, rgb[2] / l]
    } else {
        let k = b - l;
        [(rgb[0] + k) / b, (rgb[1] + k) / b, (rgb[2] + k) / b]
    };
    if p.tint != [1.0, 1.0, 1.0] {
        let t = [c[0] * p.tint[0], c[1] * p.tint[1], c[2] * p.tint[2]];
        let lt = luminance(t);
        if lt > 0.0 {
            c = [t[0] / lt, t[1] / lt, t[2] / lt];
        }
    }
    c
}

/// The layers worth visiting (α ≠ 0, a non-empty rectangle) and the part of a `w × h`
/// image their rectangles cover, `(x0, x1, y0, y1)`, or `None` when nothing is added.
fn active<'a>(layers: &[Layer<'a>], w: usize, h: usize) -> Option<(Vec<Layer<'a>>, [usize; 4])> {
    let layers: Vec<Layer> = layers
        .iter()
        .copied()
        .filter(|l| l.alpha != 0.0 && l.map.rect.area() > 0)
        .collect();
    let y0 = layers.iter().map(|l| l.map.rect.y).min()?.max(0) as usize;
    let y1 = layers
        .iter()
        .map(|l| l.map.rect.y + l.map.rect.height as i64)
        .max()?
        .min(h as i64);
    let x0 = layers.iter().map(|l| l.map.rect.x).min()?.max(0) as usize;
    let x1 = layers
        .iter()
        .map(|l| l.map.rect.x + l.map.rect.width as i64)
        .max()?
        .min(w as i64);
    if y1 <= y0 as i64 || x1 <= x0 as i64 {
        return None;
    }
    Some((layers, [x0, x1 as usize, y0, y1 as usize]))
}

/// The light eq. 3 adds at image pixel `(x, y)` of colour `rgb`: `ΔL · c` per channel, or
/// `None` where `ΔL = 0`. The one place both [`composite_in_place`] and [`caustic_layer`]
/// take it from, so the two agree bit for bit.
#[inline]
fn added_at(
    layers: &[Layer],
    x: usize,
    y: usize,
    rgb: [f32; 3],
    p: &CompositeParams,
) -> Option<[f32; 3]> {
    let dl: f32 = layers.iter().map(|l| l.alpha * l.map.at(x, y)).sum();
    if dl == 0.0 {
        return None;
    }
    let c = added_colour(rgb, p);
    Some([dl * c[0], dl * c[1], dl * c[2]])
}

/// Adds the layers to `image` in place (eq. 3). Only the layers' rectangles are visited.
pub fn composite_in_place(image: &mut Image, layers: &[Layer], p: &CompositeParams) {
    use rayon::prelude::*;
    let w = image.width;
    let Some((layers, [x0, x1, y0, y1])) = active(layers, w, image.height) else {
        return;
    };
    image.pixels[y0 * w..y1 * w]
        .par_chunks_mut(w)
        .enumerate()
        .for_each(|(j, row)| {
            let y = y0 + j;
            for (x, px) in row.iter_mut().enumerate().take(x1).skip(x0) {
                if let Some(a) = added_at(&layers, x, y, [px[0], px[1], px[2]], p) {
                    px[0] += a[0];
                    px[1] += a[1];
                    px[2] += a[2];
                }
            }
        });
}

/// The caustic alone: the light eq. 3 adds to each pixel of `image`, as an image of its
/// size (RGB, alpha 1, no alpha channel; 0 where nothing is added). Each sample is the very
/// `f32` [`composite`] adds, so `image + layer`, channel by channel in `f32`, equals
/// `composite(image, layers, p)` bit for bit: the composite minus the input, without the
/// rounding a subtraction would bring. The buffer is allocated fallibly (an image-sized
/// RGBA `f32` buffer, bounded by the loader's [`MAX_PIXELS`](crate::io::MAX_PIXELS)).
pub fn caustic_layer(image: &Image, layers: &[Layer], p: &CompositeParams) -> Result<Image> {
    use rayon::prelude::*;
    let (w, h) = (image.width, image.height);
    let n = image.pixels.len();
    let mut pixels = Vec::new();
    pixels.try_reserve_exact(n).map_err(|_| Error::Stage {
        stage: "caustic layer",
        reason: format!("cannot allocate {w}×{h} pixels"),
    })?;
    pixels.resize(n, [0.0, 0.0, 0.0, 1.0]);
    let mut out = Image {
        width: w,
        height: h,
        pixels,
        has_alpha: false,
    };
    if let Some((layers, [x0, x1, y0, y1])) = active(layers, w, h) {
        out.pixels[y0 * w..y1 * w]
            .par_chunks_mut(w)
            .zip(image.pixels[y0 * w..y1 * w].par_chunks(w))
            .enumerate()
            .for_each(|(j, (row, src))| {
                let y = y0 + j;
                for x in x0..x1 {
                    let s = src[x];
                    if let Some(a) = added_at(&layers, x, y, [s[0], s[1], s[2]], p) {
                        row[x] = [a[0], a[1], a[2], 1.0];
                    }
                }
            });
    }
    Ok(out)
}

/// `image` with the layers added (eq. 3).
pub fn composite(image: &Image, layers: &[Layer], p: &CompositeParams) -> Image {
    let mut out = image.clone();
    composite_in_place(&mut out, layers, p);
    out
}

/// [`composite`] with the output image reserved fallibly (the pipeline's path).
pub fn try_composite(image: &Image, layers: &[Layer], p: &CompositeParams) -> crate::Result<Image> {
    let mut out = image.try_clone("composite")?;
    composite_in_place(&mut out, layers, p);
    Ok(out)
}

/// One caustic layer of an edit in eq. 3: its maps' terms and its own composite settings
/// (each layer's light takes its own tint).
#[derive(Clone)]
pub struct CausticTerms<'a> {
    pub layers: Vec<Layer<'a>>,
    pub params: CompositeParams,
}

/// The light of several caustic layers summed over one photo, a layer at a time, so a
/// layer's projected maps can be dropped once it is added: memory is this one image-sized
/// buffer (bounded by the loader's [`MAX_PIXELS`](crate::io::MAX_PIXELS)) besides one
/// layer's work. Each layer's colour comes from the photo's own pixel (a caustic lights the
/// surface, not another caustic); the sum runs in the order the layers are added.
pub struct LightSum {
    /// The summed light; alpha is 1 where some layer added light, 0 where none did yet.
    sum: Image,
    /// The union of the areas light was added to, `(x0, x1, y0, y1)`.
    area: Option<[usize; 4]>,
}

impl LightSum {
    /// No light yet over a `w × h` photo (allocated fallibly).
    pub fn new(w: usize, h: usize) -> Result<LightSum> {
        let mut pixels = crate::error::try_with_capacity("caustic layers", w * h)?;
        pixels.resize(w * h, [0.0; 4]);
        Ok(LightSum {
            sum: Image {
                width: w,
                height: h,
                pixels,
                has_alpha: false,
            },
            area: None,
        })
    }

    /// Adds one caustic layer's light over `photo` (of the sum's size).
    pub fn add(&mut self, photo: &Image, terms: &CausticTerms) {
        use rayon::prelude::*;
        let w = photo.width;
        assert_eq!(photo.size(), self.sum.size(), "photo size");
        let Some((layers, [x0, x1, y0, y1])) = active(&terms.layers, w, photo.height) else {
            return;
        };
        self.area = Some(match self.area {
            None => [x0, x1, y0, y1],
            Some(a) => [a[0].min(x0), a[1].max(x1), a[2].min(y0), a[3].max(y1)],
        });
        let p = &terms.params;
        self.sum.pixels[y0 * w..y1 * w]
            .par_chunks_mut(w)
            .zip(photo.pixels[y0 * w..y1 * w].par_chunks(w))
            .enumerate()
            .for_each(|(j, (row, src))| {
                let y = y0 + j;
                for x in x0..x1 {
                    let s = src[x];
                    if let Some(a) = added_at(&layers, x, y, [s[0], s[1], s[2]], p) {
                        let o = &mut row[x];
                        // The first light is stored as is, so one layer's sum is its own
                        // `f32` light and the composite below is `composite`'s bit for bit.
                        if o[3] == 0.0 {
                            *o = [a[0], a[1], a[2], 1.0];
                        } else {
                            *o = [o[0] + a[0], o[1] + a[1], o[2] + a[2], 1.0];
                        }
                    }
                }
            });
    }

    /// `photo` plus the summed light (`Lc = L + Σ layers Σ maps α S′`), reserved fallibly;
    /// pixels no layer lit are the photo's, bit for bit.
    pub fn composite(&self, photo: &Image) -> Result<Image> {
        use rayon::prelude::*;
        let mut out = photo.try_clone("composite")?;
        let w = photo.width;
        let Some([x0, x1, y0, y1]) = self.area else {
            return Ok(out);
        };
        out.pixels[y0 * w..y1 * w]
            .par_chunks_mut(w)
            .zip(self.sum.pixels[y0 * w..y1 * w].par_chunks(w))
            .for_each(|(row, light)| {
                for x in x0..x1 {
                    let a = light[x];
                    if a[3] != 0.0 {
                        let px = &mut row[x];
                        px[0] += a[0];
                        px[1] += a[1];
                        px[2] += a[2];
                    }
                }
            });
        Ok(out)
    }

    /// The summed light alone, as [`caustic_layer`] has it (RGB, alpha 1, 0 where nothing
    /// is added): `photo + ` it is [`LightSum::composite`] bit for bit.
    pub fn into_caustic(mut self) -> Image {
        for px in &mut self.sum.pixels {
            px[3] = 1.0;
        }
        self.sum
    }
}

/// `Lc = L + Σ layers Σ maps α S′` (eq. 3 over several caustic layers) through a
/// [`LightSum`]; with one layer it is [`try_composite`] bit for bit.
pub fn try_composite_layers(image: &Image, terms: &[CausticTerms]) -> Result<Image> {
    let mut sum = LightSum::new(image.width, image.height)?;
    for t in terms {
        sum.add(image, t);
    }
    sum.composite(image)
}

/// The light [`try_composite_layers`] adds, alone.
pub fn caustic_layers(image: &Image, terms: &[CausticTerms]) -> Result<Image> {
    let mut sum = LightSum::new(image.width, image.height)?;
    for t in terms {
        sum.add(image, t);
    }
    Ok(sum.into_caustic())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::raster::{Plane, Rect};

    fn layer_plane() -> PlacedPlane {
        PlacedPlane {
            rect: Rect::new(1, 1, 2, 2),
            plane: Plane::from_fn(2, 2, |x, y| 0.25 * (1 + x + 2 * y) as f32),
        }
    }

    fn test_image() -> Image {
        Image::from_fn(4, 4, |x, y| [0.1 * x as f32, 0.2, 0.05 * y as f32, 1.0])
    }

    #[test]
    fn alpha_zero_is_bit_identical() {
        let img = test_image();
        let pl = layer_plane();
        let out = composite(
            &img,
            &[Layer {
                alpha: 0.0,
                map: &pl,
            }],
            &Default::default(),
        );
        assert_eq!(out, img);
    }

    #[test]
    fn luminance_rises_by_exactly_alpha_s_and_chroma_is_kept() {
        let img = test_image();
        let pl = layer_plane();
        let out = composite(
            &img,
            &[Layer {
                alpha: 2.0,
                map: &pl,
            }],
            &Default::default(),
        );
        for y in 0..4 {
            for x in 0..4 {
                let a = img.get(x, y);
                let b = out.get(x, y);
                let dl = luminance([b[0], b[1], b[2]]) - luminance([a[0], a[1], a[2]]);
                assert!((dl - 2.0 * pl.at(x, y)).abs() < 1e-5, "({x},{y})");
                let la = luminance([a[0], a[1], a[2]]);
                if la >= 0.005 && pl.at(x, y) > 0.0 {
                    let lb = luminance([b[0], b[1], b[2]]);
                    for c in 0..3 {
                        assert!((a[c] / la - b[c] / lb).abs() < 1e-5);
                    }
                }
            }
        }
        assert_eq!(out.get(0, 0), img.get(0, 0));
    }

    #[test]
    fn input_plus_caustic_layer_is_the_composite_bit_for_bit() {
        let img = Image::from_fn(4, 4, |x, y| {
            [0.37 * x as f32, 1e-7, 0.9 + 0.05 * y as f32, 0.5]
        });
        let pl = layer_plane();
        let layers = [Layer {
            alpha: 1.7,
            map: &pl,
        }];
        let p = CompositeParams {
            tint: [1.0, 0.8, 0.3],
            ..Default::default()
        };
        let out = composite(&img, &layers, &p);
        let layer = caustic_layer(&img, &layers, &p).unwrap();
        assert!(!layer.has_alpha);
        let mut nonzero = 0;
        for (i, (a, l)) in img.pixels.iter().zip(&layer.pixels).enumerate() {
            for c in 0..3 {
                assert_eq!(
                    (a[c] + l[c]).to_bits(),
                    out.pixels[i][c].to_bits(),
                    "{i} {c}"
                );
                assert!(l[c] >= 0.0);
            }
            nonzero += (l[0] > 0.0) as usize;
        }
        assert!(nonzero >= 3, "{nonzero}");
        assert_eq!(layer.get(0, 0), [0.0, 0.0, 0.0, 1.0]);
    }

    #[test]
    fn black_gets_white_light_and_tint_keeps_luminance() {
        let black = Image::from_fn(1, 1, |_, _| [0.0, 0.0, 0.0, 1.0]);
        let pl = PlacedPlane {
            rect: Rect::new(0, 0, 1, 1),
            plane: Plane::filled(1, 1, 1.0),
        };
        let out = composite(
            &black,
            &[Layer {
                alpha: 0.5,
                map: &pl,
            }],
            &Default::default(),
        );
        assert_eq!(&out.get(0, 0)[..3], &[0.5, 0.5, 0.5]);
        let tinted = CompositeParams {
            tint: [1.0, 0.5, 0.2],
            ..Default::default()
        };
        let out = composite(
            &black,
            &[Layer {
                alpha: 0.5,
                map: &pl,
            }],
            &tinted,
        );
        let p = out.get(0, 0);
        assert!((luminance([p[0], p[1], p[2]]) - 0.5).abs() < 1e-6);
        assert!(p[0] > p[1] && p[1] > p[2]);
    }

    #[test]
    fn one_caustic_layer_is_the_single_composite_bit_for_bit_and_layers_add_up() {
        let img = test_image();
        let a = layer_plane();
        let b = PlacedPlane {
            rect: Rect::new(0, 2, 3, 2),
            plane: Plane::from_fn(3, 2, |x, y| 0.1 + 0.3 * (x * y) as f32),
        };
        let tinted = CompositeParams {
            tint: [1.0, 0.5, 0.2],
            ..Default::default()
        };
        let first = CausticTerms {
            layers: vec![Layer {
                alpha: 0.7,
                map: &a,
            }],
            params: Default::default(),
        };
        let second = CausticTerms {
            layers: vec![Layer {
                alpha: 1.3,
                map: &b,
            }],
            params: tinted,
        };
        let single = try_composite(&img, &first.layers, &first.params).unwrap();
        let one = try_composite_layers(&img, std::slice::from_ref(&first)).unwrap();
        assert_eq!(one, single);
        assert_eq!(
            caustic_layers(&img, std::slice::from_ref(&first)).unwrap(),
            caustic_layer(&img, &first.layers, &first.params).unwrap()
        );
        let both = [first.clone(), second.clone()];
        let out = try_composite_layers(&img, &both).unwrap();
        let light = caustic_layers(&img, &both).unwrap();
        let la = caustic_layer(&img, &first.layers, &first.params).unwrap();
        let lb = caustic_layer(&img, &second.layers, &second.params).unwrap();
        let mut overlap = 0;
        for i in 0..img.pixels.len() {
            for c in 0..3 {
                // The photo plus the summed light is the composite, bit for bit ...
                let touched = light.pixels[i][c] != 0.0;
                let expect = if touched {
                    img.pixels[i][c] + light.pixels[i][c]
                } else {
                    img.pixels[i][c]
                };
                assert_eq!(out.pixels[i][c].to_bits(), expect.to_bits());
                // ... and the light is each layer's, as computed alone, summed.
                let sum = la.pixels[i][c] + lb.pixels[i][c];
                assert!((light.pixels[i][c] - sum).abs() <= 1e-6);
                overlap += (la.pixels[i][c] > 0.0 && lb.pixels[i][c] > 0.0) as usize;
            }
        }
        assert!(overlap > 0, "the two layers must overlap somewhere");
        // A layer whose map falls outside the image adds nothing.
        assert_eq!(try_composite_layers(&img, &[]).unwrap(), img);
    }
}
