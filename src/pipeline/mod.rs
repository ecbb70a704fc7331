//! The edit as a chain of cached stages (darktable's pixelpipe is the model).
//!
//! ```text
//! frame ─► prepare (luminance + mask of the frame, downscaled by the pipe's factor)
//!       ─► depth ─► spectrum (one forward FFT, shared) ─┬─► θ* search (own small pipe)
//!                                                        ├─► map 1 (d₁ orientations)
//!                                                        └─► map 2 (d₂ orientations)
//!       ─► projection S'ᵢ (full resolution) ─► composite Lc = L + Σ αᵢ S'ᵢ
//! image, mask ─► background ─┐ (glass on: the composite's L is the glass inside the mask)
//! depth ─────────────────────┴► glass
//! ```
//!
//! Each stage is cached under a hash of everything it depends on, so changing α or a quad
//! corner recomputes no map, changing d recomputes that map only, and a mask stroke
//! recomputes from depth on. A preview pipe runs the same stages on a frame downscaled by an
//! integer factor with every length (filter wavelengths, bilateral σ, margins) expressed
//! relative to the object, so it computes the same pattern as the full pipe, only coarser.
//!
//! - [`inputs`](Inputs): the images and mask with their keys, and the prepare stage;
//! - [`geometry`](FrameGeometry): the frame, the pipe's factor, the filter and padding in its
//!   pixels;
//! - `cache`: the stage caches and the one function every stage runs through;
//! - `glass`: the object made glass ([`GlassOutput`]), before the composite;
//! - `layers`: several caustic layers over one photo, one pipeline each
//!   ([`LayeredPipeline`]);
//! - `memory`: the stated bound on a render's working memory ([`render_memory_bound`]).
//!
//! The edit's parameters are [`crate::edit`]'s.

mod cache;
mod focus;
mod geometry;
mod glass;
mod inputs;
mod layers;
mod memory;

pub use geometry::{
    effective_factor, export_padding, filter_in_pixels, frame_geometry, pad_pixels,
    theta_search_factor, wavelength_floor_warning, FrameGeometry, FRAME_ALIGN, MIN_WAVELENGTH_PX,
    THETA_SEARCH_SIZE,
};
pub use glass::GlassOutput;
pub use inputs::{content_key, image_key, plane_key, prepare, try_prepare, Inputs, Prepared};
pub use layers::{LayerEdit, LayerRender, LayeredPipeline, LayeredRender};
pub use memory::{
    render_memory_bound, FFT_BYTES, FFT_BYTES_PER_SCALE, FIXED_BYTES, FRAME_BYTES, IMAGE_BYTES,
};

use crate::composite::{self, Layer};
use crate::control::Control;
use crate::depth;
use crate::edit::EditParams;
use crate::lens::{FocusedLight, Mode};
use crate::projection::{self, PlacedPlane};
use crate::raster::{Image, Plane};
use crate::symmetry::{self, Padding, Spectrum, SymmetryMap, ThetaResult};
use crate::{Error, Result};
use cache::{key_of, Cache, Json};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The preview factor the editor starts with, chosen from `caustics bench`'s table (README).
pub const DEFAULT_PREVIEW_FACTOR: usize = 8;

/// What one run computed and what it reused.
#[derive(Clone, Debug, Default)]
pub struct RunStats {
    /// Stages computed, with their time.
    pub computed: Vec<(String, Duration)>,
    /// Stages served from the cache.
    pub reused: Vec<String>,
    /// FFTs run (forward and inverse).
    pub fft_count: usize,
}

impl RunStats {
    pub fn total(&self) -> Duration {
        self.computed.iter().map(|(_, d)| *d).sum()
    }

    pub fn ran(&self, stage: &str) -> bool {
        self.computed.iter().any(|(s, _)| s == stage)
    }

    /// Runs `f` and records it as the computed stage `name` with its time, if it succeeds.
    fn timed<T>(&mut self, name: &str, f: impl FnOnce() -> Result<T>) -> Result<T> {
        let t = Instant::now();
        let v = f()?;
        self.computed.push((name.to_string(), t.elapsed()));
        Ok(v)
    }
}

/// The maps of one pipe.
#[derive(Clone, Debug)]
pub struct MapsOutput {
    pub geometry: FrameGeometry,
    pub depth: Arc<Plane>,
    /// The depth's cache key (the glass stage downstream is keyed by it).
    pub depth_key: u64,
    /// θ* used, degrees.
    pub theta: f64,
    /// The search's result when θ* was searched.
    pub theta_search: Option<ThetaResult>,
    pub maps: [Option<Arc<SymmetryMap>>; 2],
    /// The maps' cache keys (content keys: the same key means the same map), for the stages
    /// downstream.
    pub map_keys: [Option<u64>; 2],
    /// The focused mode's gathered light (`None` in the paper mode or without a quad); the
    /// maps above are then its textures.
    pub light: Option<Arc<FocusedLight>>,
    pub stats: RunStats,
    /// Human-readable notes (an emptied map, a reduced preview factor...).
    pub warnings: Vec<String>,
}

/// A whole edit at full resolution.
pub struct RenderOutput {
    pub maps: MapsOutput,
    pub projected: [Option<Arc<PlacedPlane>>; 2],
    /// The object made glass, when the edit asks for it; `image` is then the caustic added
    /// to the glass.
    pub glass: Option<GlassOutput>,
    pub image: Image,
}

/// The cached pipeline. One per document; the editor's worker owns it.
pub struct Pipeline {
    cache: Cache,
}

impl Default for Pipeline {
    fn default() -> Self {
        Self::new()
    }
}

impl Pipeline {
    pub fn new() -> Self {
        Pipeline {
            cache: Cache::new(),
        }
    }

    /// [`frame_geometry`] at full resolution, with the mask's bounding box cached by key.
    fn full_geometry(&mut self, inputs: &Inputs, params: &EditParams) -> Result<FrameGeometry> {
        let bbox = self
            .cache
            .bounding_box(inputs.mask_key, &inputs.mask)
            .ok_or(Error::EmptyMask)?;
        Ok(geometry::geometry_from_bbox(bbox, params))
    }

    /// Drops everything cached, this pipeline's stages and the FFT plans and filter banks
    /// they built on (memory pressure, a new document, or a panic that left them unknown).
    pub fn clear(&mut self) {
        self.cache.clear();
    }

    /// The prepared frame and depth of a pipe, cached, with the depth's cache key. The FFT
    /// frames of `pads` are checked first: a padding the spectrum would refuse allocates
    /// nothing frame-sized.
    #[allow(clippy::type_complexity)]
    fn depth(
        &mut self,
        inputs: &Inputs,
        params: &EditParams,
        geom: &FrameGeometry,
        stats: &mut RunStats,
        ctl: &Control,
        pads: &[&Padding],
    ) -> Result<(Arc<Prepared>, Arc<Plane>, u64)> {
        let (_, src_key) = inputs.depth_image();
        let f = geom.factor;
        let (fw, fh) = geom.size();
        let filter = filter_in_pixels(params, geom.object_size);
        for pad in pads {
            pad.bands(fw, fh, &filter)?;
        }
        let prep_key = key_of(&[&"prep", &src_key, &inputs.mask_key, &geom.frame, &f]);
        let prepared = self
            .cache
            .prepared
            .run(prep_key, "prepare", stats, || try_prepare(inputs, geom))?;
        ctl.check()?;
        let depth_key = key_of(&[&prep_key, &Json(&params.depth)]);
        let depth = self.cache.depth.run(depth_key, "depth", stats, || {
            ctl.progress("depth", 0.0);
            depth::recover_depth(
                &prepared.luminance,
                &prepared.mask,
                geom.object_size,
                1.0 / f as f64,
                &params.depth,
            )
        })?;
        ctl.check()?;
        Ok((prepared, depth, depth_key))
    }

    /// Each scale's spectrum of `depth` padded by `pad` (one transform per distinct
    /// padding, a decimated scale alone on its padding cropped to its band; see
    /// [`Padding::bands`]), cached; with their joint cache key for the stages downstream.
    fn spectra(
        &mut self,
        depth_key: u64,
        depth: &Plane,
        filter: &symmetry::FilterParams,
        pad: &Padding,
        stats: &mut RunStats,
        ctl: &Control,
    ) -> Result<(u64, Vec<Arc<Spectrum>>)> {
        let bands = pad.bands(depth.width, depth.height, filter)?;
        let spec_key = key_of(&[&depth_key, &pad.per_scale]);
        let mut spectra: Vec<Arc<Spectrum>> = Vec::with_capacity(bands.len());
        for (s, (&p, &band)) in pad.per_scale.iter().zip(&bands).enumerate() {
            if let Some(i) = (0..s).find(|&i| pad.per_scale[i] == p) {
                spectra.push(spectra[i].clone());
                continue;
            }
            ctl.check()?;
            let key = key_of(&[&depth_key, &p, &band]);
            let name = if s == 0 {
                "spectrum".to_string()
            } else {
                format!("spectrum (scale {})", s + 1)
            };
            spectra.push(self.cache.spectrum.run(key, &name, stats, || {
                Spectrum::try_new(depth, p)?.into_band(band)
            })?);
        }
        Ok((spec_key, spectra))
    }

    /// θ*: given, or searched on a small pipe of its own (shared by preview and full pipes,
    /// so both use the same θ*).
    fn theta(
        &mut self,
        inputs: &Inputs,
        params: &EditParams,
        full: &FrameGeometry,
        stats: &mut RunStats,
        ctl: &Control,
    ) -> Result<(f64, Option<ThetaResult>)> {
        if let Some(t) = params.theta {
            return Ok((t.rem_euclid(180.0), None));
        }
        let geom = full.at_factor(theta_search_factor(full, params));
        let filter = filter_in_pixels(params, geom.object_size);
        let pad = Padding::uniform(pad_pixels(&params.frame, &filter), filter.nscale);
        let (prepared, depth, depth_key) =
            self.depth(inputs, params, &geom, stats, ctl, &[&pad])?;
        let (spec_key, spectra) = self.spectra(depth_key, &depth, &filter, &pad, stats, ctl)?;
        let spectrum = spectra[0].clone();
        let key = key_of(&[
            &"theta",
            &spec_key,
            &Json(&filter),
            &Json(&params.theta_search),
        ]);
        let t = self.cache.theta.run(key, "theta", stats, || {
            symmetry::search_theta(
                &spectrum,
                &filter,
                Some(&prepared.mask),
                params.theta_search,
                ctl,
            )
        })?;
        Ok((t.theta_deg, Some((*t).clone())))
    }

    /// Depth, θ* and the enabled symmetry maps on a pipe downscaled by `factor` (1 = full
    /// resolution; reduced where the filter would not be resolved, see [`effective_factor`]).
    pub fn maps(
        &mut self,
        inputs: &Inputs,
        params: &EditParams,
        factor: usize,
        ctl: &Control,
    ) -> Result<MapsOutput> {
        params.validate()?;
        let mut stats = RunStats::default();
        let mut warnings = Vec::new();
        let full = self.full_geometry(inputs, params)?;
        let f = effective_factor(factor, full.object_size, params);
        if f < factor {
            warnings.push(format!(
                "preview at 1/{f} instead of 1/{factor}: the finest filter would not be resolved"
            ));
        }
        if let Some(w) = wavelength_floor_warning(params, full.object_size) {
            warnings.push(w);
        }
        let (theta, theta_search) = self.theta(inputs, params, &full, &mut stats, ctl)?;
        if let Some(t) = &theta_search {
            if t.score <= 0.0 {
                warnings.push(format!(
                    "θ* had nothing to measure: every d = 1 map was empty over the object (the \
                     noise threshold removed every response, or the depth is flat), so \
                     θ* = {:.0}° is arbitrary; lower k or the noise threshold, or set θ by hand",
                    t.theta_deg
                ));
            }
        }
        let geom = full.at_factor(f);
        let filter = filter_in_pixels(params, geom.object_size);
        // Each map is padded for its own d (so changing one map's d leaves the other's
        // spectra and map as they were); maps of the same padding share the spectra.
        let pads: Vec<(usize, Padding)> = params
            .enabled_maps()
            .map(|(i, m)| (i, maps_padding(params, &filter, f, m.d, geom.size())))
            .collect();
        let (_, depth, depth_key) = self.depth(
            inputs,
            params,
            &geom,
            &mut stats,
            ctl,
            &pads.iter().map(|(_, p)| p).collect::<Vec<_>>(),
        )?;
        let mut maps: [Option<Arc<SymmetryMap>>; 2] = [None, None];
        let mut map_keys = [None, None];
        let mut done: Vec<(Padding, u64, Vec<Arc<Spectrum>>)> = Vec::new();
        for (i, m) in params.enabled_maps() {
            let pad = &pads.iter().find(|(j, _)| *j == i).expect("padded above").1;
            let k = match done.iter().position(|(p, _, _)| p == pad) {
                Some(k) => k,
                None => {
                    let (key, sp) =
                        self.spectra(depth_key, &depth, &filter, pad, &mut stats, ctl)?;
                    done.push((pad.clone(), key, sp));
                    done.len() - 1
                }
            };
            let (_, spec_key, spectra) = &done[k];
            let spectra: Vec<&Spectrum> = spectra.iter().map(|s| &**s).collect();
            let key = key_of(&[
                &"map",
                spec_key,
                &Json(&filter),
                &(m.d as usize),
                &theta.to_bits(),
            ]);
            let name = format!("map{}", i + 1);
            let map = self.cache.maps.run(key, &name, &mut stats, || {
                symmetry::phase_symmetry_scales(&spectra, &filter, m.d, theta, ctl)
            })?;
            if let Some(reason) = &map.empty {
                warnings.push(format!("map {} (d = {}) is empty: {reason}", i + 1, m.d));
            }
            maps[i] = Some(map);
            map_keys[i] = Some(key);
        }
        let light = match params.mode {
            Mode::Paper => None,
            Mode::Focused => {
                let light = self.focus(
                    inputs,
                    params,
                    &geom,
                    &mut maps,
                    &mut map_keys,
                    &mut stats,
                    ctl,
                )?;
                if let Some(l) = &light {
                    warnings.extend(l.warnings.iter().cloned());
                }
                light
            }
        };
        Ok(MapsOutput {
            geometry: geom,
            depth,
            depth_key,
            theta,
            theta_search,
            maps,
            map_keys,
            light,
            stats,
            warnings,
        })
    }

    /// S'ᵢ for the enabled maps at full resolution, cached on (map, quad, options, mask).
    pub fn project(
        &mut self,
        inputs: &Inputs,
        params: &EditParams,
        maps: &MapsOutput,
        stats: &mut RunStats,
    ) -> Result<[Option<Arc<PlacedPlane>>; 2]> {
        let quad = params.projection.quad.ok_or_else(no_quad)?;
        let mut out: [Option<Arc<PlacedPlane>>; 2] = [None, None];
        for (i, m) in maps.maps.iter().enumerate() {
            let (Some(m), Some(map_key)) = (m, maps.map_keys[i]) else {
                continue;
            };
            // Keyed by the map's content key, never its address: a freed map's address can
            // be reused by a different one.
            let key = key_of(&[
                &"proj",
                &map_key,
                &Json(&params.projection),
                &inputs.mask_key,
                &inputs.image.width,
                &inputs.image.height,
            ]);
            let object = (!params.projection.on_object).then_some(&*inputs.mask);
            let name = format!("projection{}", i + 1);
            let p = self.cache.projected.run(key, &name, stats, || {
                projection::project(
                    &m.map,
                    &quad,
                    params.projection.feather,
                    object,
                    inputs.image.width,
                    inputs.image.height,
                )
            })?;
            out[i] = Some(p);
        }
        Ok(out)
    }

    /// The whole edit at full resolution: the exact export path.
    pub fn render(
        &mut self,
        inputs: &Inputs,
        params: &EditParams,
        ctl: &Control,
    ) -> Result<RenderOutput> {
        if params.projection.quad.is_none() {
            return Err(no_quad());
        }
        let mut maps = self.maps(inputs, params, 1, ctl)?;
        let mut stats = std::mem::take(&mut maps.stats);
        let projected = self.project(inputs, params, &maps, &mut stats)?;
        ctl.check()?;
        let glass = self.glass(inputs, params, &maps, &mut stats, ctl)?;
        ctl.check()?;
        // The composite is cheap next to its inputs and changes with every α: not cached.
        let image = stats.timed("composite", || match &glass {
            Some(g) => try_composite_projected(&g.pasted(inputs)?, &projected, params),
            None => try_composite_projected(&inputs.image, &projected, params),
        })?;
        maps.stats = stats;
        Ok(RenderOutput {
            maps,
            projected,
            glass,
            image,
        })
    }
}

/// The padding of a pipe's map of `d` directions: at full resolution (the export) the exact
/// rule, [`export_padding`]; a preview keeps the cheaper `frame.pad` largest wavelengths
/// ([`pad_pixels`]; README, "Padding").
pub fn maps_padding(
    params: &EditParams,
    filter: &symmetry::FilterParams,
    factor: usize,
    d: u32,
    frame_size: (usize, usize),
) -> Padding {
    if factor == 1 {
        export_padding(&params.frame, filter, d, frame_size)
    } else {
        Padding::uniform(pad_pixels(&params.frame, filter), filter.nscale)
    }
}

fn no_quad() -> Error {
    Error::param("quad", "none", "place the four corners of the quad first")
}

/// The projected maps as eq. 3's terms, weighted by [`EditParams::composite_alphas`].
fn weighted_layers<'a>(
    projected: &'a [Option<Arc<PlacedPlane>>; 2],
    params: &EditParams,
) -> Vec<Layer<'a>> {
    let alphas = params.composite_alphas();
    projected
        .iter()
        .enumerate()
        .filter_map(|(i, p)| {
            p.as_deref().map(|map| Layer {
                alpha: alphas[i] as f32,
                map,
            })
        })
        .collect()
}

/// Eq. 3 over the projected maps with the edit's weights ([`EditParams::composite_alphas`]).
pub fn composite_projected(
    image: &Image,
    projected: &[Option<Arc<PlacedPlane>>; 2],
    params: &EditParams,
) -> Image {
    try_composite_projected(image, projected, params).unwrap_or_else(|e| panic!("{e}"))
}

/// [`composite_projected`] with the output reserved fallibly (the pipeline's path).
pub fn try_composite_projected(
    image: &Image,
    projected: &[Option<Arc<PlacedPlane>>; 2],
    params: &EditParams,
) -> Result<Image> {
    composite::try_composite(
        image,
        &weighted_layers(projected, params),
        &params.composite,
    )
}

/// The light [`composite_projected`] adds, alone ([`composite::caustic_layer`]): `image`
/// plus it, in `f32`, is the composite bit for bit.
pub fn caustic_layer(
    image: &Image,
    projected: &[Option<Arc<PlacedPlane>>; 2],
    params: &EditParams,
) -> Result<Image> {
    composite::caustic_layer(
        image,
        &weighted_layers(projected, params),
        &params.composite,
    )
}

#[cfg(test)]
mod tests;
