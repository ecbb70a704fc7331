//! The edit as a chain of cached stages (darktable's pixelpipe is the model).
//!
//! ```text
//! frame ─► prepare (luminance + mask of the frame, downscaled by the pipe's factor)
//!       ─► depth ─► spectrum (one forward FFT, shared) ─┬─► θ* search (own small pipe)
//!                                                        ├─► map 1 (d₁ orientations)
//!                                                        └─► map 2 (d₂ orientations)
//!       ─► projection S'ᵢ (full resolution) ─► composite Lc = L + Σ αᵢ S'ᵢ
//! ```
//!
//! Each stage is cached under a hash of everything it depends on, so changing α or a quad
//! corner recomputes no map, changing d recomputes that map only, and a mask stroke
//! recomputes from depth on. A preview pipe runs the same stages on a frame downscaled by an
//! integer factor with every length (filter wavelengths, bilateral σ, margins) expressed
//! relative to the object, so it computes the same pattern as the full pipe, only coarser.

use crate::composite::{self, CompositeParams, Layer};
use crate::control::Control;
use crate::depth::{self, DepthParams};
use crate::projection::{self, PlacedPlane, ProjectionParams};
use crate::raster::{bounding_box, Image, Plane, Rect};
use crate::symmetry::{self, FilterParams, Spectrum, SymmetryMap, ThetaResult, ThetaSearch};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::hash::{Hash, Hasher};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The default smallest wavelength, as a fraction of the object's size. With 4 scales and
/// mult 2.1 the largest is ≈ 0.56 of the object: wavelengths comparable to the object give
/// the focused spot plus rings one expects of glass (NOTES: "scale is relative to the
/// object"); 0.04 gave mostly rings at the silhouette on the demo, 0.1 a blur.
pub const DEFAULT_MIN_WAVELENGTH: f64 = 0.06;

/// The frame's sides are rounded up to a multiple of this, so every preview factor
/// (1, 2, 4, 8) divides the frame exactly and all pipes map the same frame onto the quad.
pub const FRAME_ALIGN: usize = 8;

/// The smallest wavelength a pipe may analyse, in its pixels (Nyquist is 2).
pub const MIN_WAVELENGTH_PX: f64 = 2.5;

/// The preview factor the editor starts with, chosen from `caustics bench`'s table (README).
pub const DEFAULT_PREVIEW_FACTOR: usize = 8;

/// The θ* search runs on a frame whose larger side is at most this many pixels.
pub const THETA_SEARCH_SIZE: usize = 256;

/// One symmetry map of eq. 3: on/off, d directions, strength α.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapParams {
    pub enabled: bool,
    /// Number of directions, 1..=20.
    pub d: u32,
    /// Strength α (linear luminance units per unit of S').
    pub alpha: f64,
}

/// Where the map's frame lies around the object and how far the FFT frame is padded.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FrameParams {
    /// The map's frame is the object's bounding box grown by this fraction of the object's
    /// size on every side (the symmetry response extends beyond the silhouette).
    pub margin: f64,
    /// Zero padding around the frame for the FFT, in units of the largest wavelength.
    pub pad: f64,
}

impl Default for FrameParams {
    fn default() -> Self {
        FrameParams {
            margin: 0.15,
            pad: 1.0,
        }
    }
}

/// Everything an edit needs besides the images and the mask.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EditParams {
    pub depth: DepthParams,
    /// `filter.min_wavelength` is a fraction of the object's size here.
    pub filter: FilterParams,
    /// θ* in degrees; `None` searches it (paper 3.2).
    pub theta: Option<f64>,
    pub theta_search: ThetaSearch,
    pub maps: [MapParams; 2],
    pub frame: FrameParams,
    pub projection: ProjectionParams,
    pub composite: CompositeParams,
}

impl Default for EditParams {
    fn default() -> Self {
        EditParams {
            depth: DepthParams::default(),
            filter: FilterParams {
                min_wavelength: DEFAULT_MIN_WAVELENGTH,
                ..FilterParams::default()
            },
            theta: None,
            theta_search: ThetaSearch::default(),
            maps: [
                MapParams {
                    enabled: true,
                    d: 4,
                    alpha: 0.5,
                },
                MapParams {
                    enabled: false,
                    d: 20,
                    alpha: 0.3,
                },
            ],
            frame: FrameParams::default(),
            projection: ProjectionParams::default(),
            composite: CompositeParams::default(),
        }
    }
}

impl EditParams {
    /// Checks every field; the error names it.
    pub fn validate(&self) -> Result<()> {
        self.depth.validate()?;
        self.filter.validate()?;
        if self.filter.min_wavelength > 1.0 {
            return Err(Error::param(
                "filter.min_wavelength",
                self.filter.min_wavelength,
                "is a fraction of the object's size and must be in (0, 1]",
            ));
        }
        if let Some(t) = self.theta {
            if !t.is_finite() {
                return Err(Error::param(
                    "theta",
                    t,
                    "must be a finite angle in degrees",
                ));
            }
        }
        for (i, m) in self.maps.iter().enumerate() {
            symmetry::validate_d(m.d).map_err(|_| {
                Error::param(
                    ["maps[0].d", "maps[1].d"][i],
                    m.d,
                    "the number of directions must be 1..=20",
                )
            })?;
            composite::validate_alpha(["maps[0].alpha", "maps[1].alpha"][i], m.alpha)?;
        }
        if !(self.frame.margin.is_finite() && (0.0..=2.0).contains(&self.frame.margin)) {
            return Err(Error::param(
                "frame.margin",
                self.frame.margin,
                "must be in [0, 2]",
            ));
        }
        if !(self.frame.pad.is_finite() && (0.0..=10.0).contains(&self.frame.pad)) {
            return Err(Error::param(
                "frame.pad",
                self.frame.pad,
                "must be in [0, 10]",
            ));
        }
        self.projection.validate()?;
        self.composite.validate()?;
        Ok(())
    }

    /// The maps that are switched on, with their index.
    pub fn enabled_maps(&self) -> impl Iterator<Item = (usize, &MapParams)> {
        self.maps.iter().enumerate().filter(|(_, m)| m.enabled)
    }
}

/// The images and mask of an edit, each with a key that changes when its content does
/// (a content hash, or the editor's own generation counter).
#[derive(Clone)]
pub struct Inputs {
    pub image: Arc<Image>,
    pub image_key: u64,
    /// The opaque original depth is recovered from, when the target is a transparent version.
    pub depth_source: Option<Arc<Image>>,
    pub depth_source_key: u64,
    /// Coverage of the object, image size, in [0, 1].
    pub mask: Arc<Plane>,
    pub mask_key: u64,
}

/// A fast 64-bit hash of raster content (FNV-style over the bits; not cryptographic).
pub fn content_key(words: impl Iterator<Item = u32>) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for w in words {
        h = (h ^ w as u64).wrapping_mul(0x0000_0100_0000_01b3);
        h ^= h >> 29;
    }
    h
}

pub fn image_key(img: &Image) -> u64 {
    content_key(
        [img.width as u32, img.height as u32]
            .into_iter()
            .chain(img.pixels.iter().flatten().map(|v| v.to_bits())),
    )
}

pub fn plane_key(p: &Plane) -> u64 {
    content_key(
        [p.width as u32, p.height as u32]
            .into_iter()
            .chain(p.data.iter().map(|v| v.to_bits())),
    )
}

impl Inputs {
    /// Checks sizes and computes content keys.
    pub fn new(
        image: Arc<Image>,
        depth_source: Option<Arc<Image>>,
        mask: Arc<Plane>,
    ) -> Result<Self> {
        let (w, h) = image.size();
        if (mask.width, mask.height) != (w, h) {
            return Err(Error::SizeMismatch {
                what: "mask".into(),
                got_w: mask.width,
                got_h: mask.height,
                want_w: w,
                want_h: h,
            });
        }
        if let Some(d) = &depth_source {
            if d.size() != (w, h) {
                return Err(Error::SizeMismatch {
                    what: "depth source".into(),
                    got_w: d.width,
                    got_h: d.height,
                    want_w: w,
                    want_h: h,
                });
            }
        }
        Ok(Inputs {
            image_key: image_key(&image),
            depth_source_key: depth_source.as_deref().map_or(0, image_key),
            mask_key: plane_key(&mask),
            image,
            depth_source,
            mask,
        })
    }

    fn depth_image(&self) -> (&Image, u64) {
        match &self.depth_source {
            Some(d) => (d, self.depth_source_key),
            None => (&self.image, self.image_key),
        }
    }
}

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
}

/// The frame of the object in `mask` for a pipe of `factor`.
pub fn frame_geometry(mask: &Plane, params: &EditParams, factor: usize) -> Result<FrameGeometry> {
    geometry_from_bbox(
        bounding_box(mask, 0.0).ok_or(Error::EmptyMask)?,
        params,
        factor,
    )
}

fn geometry_from_bbox(bbox: Rect, params: &EditParams, factor: usize) -> Result<FrameGeometry> {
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
    Ok(FrameGeometry {
        bbox,
        frame,
        factor,
        object_size: size / factor as f64,
    })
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

/// The zero padding of a pipe's FFT frame, in its pixels, for `filter` in those pixels.
pub fn pad_pixels(params: &EditParams, filter: &FilterParams) -> usize {
    (params.frame.pad * filter.max_wavelength()).ceil() as usize
}

/// The prepare stage: the frame's luminance (of the depth source when there is one) and
/// mask, downscaled by the pipe's factor.
pub fn prepare(inputs: &Inputs, geom: &FrameGeometry) -> Prepared {
    let (src, _) = inputs.depth_image();
    Prepared {
        luminance: src.luminance_in(geom.frame).downscale(geom.factor),
        mask: inputs.mask.crop(geom.frame).downscale(geom.factor),
    }
}

/// The filter in a pipe's pixels.
pub fn filter_in_pixels(params: &EditParams, object_size: f64) -> FilterParams {
    FilterParams {
        min_wavelength: params.filter.min_wavelength * object_size,
        ..params.filter
    }
}

/// The frame's luminance and mask, downscaled by the pipe's factor.
pub struct Prepared {
    pub luminance: Plane,
    pub mask: Plane,
}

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
}

/// The maps of one pipe.
#[derive(Clone, Debug)]
pub struct MapsOutput {
    pub geometry: FrameGeometry,
    pub depth: Arc<Plane>,
    /// θ* used, degrees.
    pub theta: f64,
    /// The search's result when θ* was searched.
    pub theta_search: Option<ThetaResult>,
    pub maps: [Option<Arc<SymmetryMap>>; 2],
    /// The maps' cache keys (content keys: the same key means the same map), for the stages
    /// downstream.
    pub map_keys: [Option<u64>; 2],
    pub stats: RunStats,
    /// Human-readable notes (an emptied map, a reduced preview factor...).
    pub warnings: Vec<String>,
}

/// A whole edit at full resolution.
pub struct RenderOutput {
    pub maps: MapsOutput,
    pub projected: [Option<Arc<PlacedPlane>>; 2],
    pub image: Image,
}

struct StageCache<T> {
    entries: VecDeque<(u64, Arc<T>)>,
    cap: usize,
}

impl<T> StageCache<T> {
    fn new(cap: usize) -> Self {
        StageCache {
            entries: VecDeque::new(),
            cap,
        }
    }

    fn get(&mut self, key: u64) -> Option<Arc<T>> {
        let i = self.entries.iter().position(|(k, _)| *k == key)?;
        let e = self.entries.remove(i)?;
        let v = e.1.clone();
        self.entries.push_back(e);
        Some(v)
    }

    fn put(&mut self, key: u64, v: Arc<T>) {
        if self.entries.len() >= self.cap {
            self.entries.pop_front();
        }
        self.entries.push_back((key, v));
    }

    fn clear(&mut self) {
        self.entries.clear();
    }
}

fn key_of(parts: &[&dyn KeyPart]) -> u64 {
    let mut h = std::hash::DefaultHasher::new();
    for p in parts {
        p.feed(&mut h);
    }
    h.finish()
}

/// Something that goes into a stage's cache key.
trait KeyPart {
    fn feed(&self, h: &mut std::hash::DefaultHasher);
}

impl KeyPart for u64 {
    fn feed(&self, h: &mut std::hash::DefaultHasher) {
        self.hash(h)
    }
}

impl KeyPart for usize {
    fn feed(&self, h: &mut std::hash::DefaultHasher) {
        self.hash(h)
    }
}

impl KeyPart for &str {
    fn feed(&self, h: &mut std::hash::DefaultHasher) {
        self.hash(h)
    }
}

impl KeyPart for Rect {
    fn feed(&self, h: &mut std::hash::DefaultHasher) {
        self.hash(h)
    }
}

/// Parameters enter keys through their canonical JSON, so a new field can never be forgotten.
struct Json<'a, T: Serialize>(&'a T);

impl<T: Serialize> KeyPart for Json<'_, T> {
    fn feed(&self, h: &mut std::hash::DefaultHasher) {
        serde_json::to_string(self.0)
            .expect("parameters serialise")
            .hash(h)
    }
}

/// The cached pipeline. One per document; the editor's worker owns it.
pub struct Pipeline {
    prepared: StageCache<Prepared>,
    depth: StageCache<Plane>,
    spectrum: StageCache<Spectrum>,
    theta: StageCache<ThetaResult>,
    maps: StageCache<SymmetryMap>,
    projected: StageCache<PlacedPlane>,
    /// The object's bounding box for the last mask: scanning a 24 MP mask costs more than
    /// a whole α edit.
    bbox: Option<(u64, Option<Rect>)>,
}

impl Default for Pipeline {
    fn default() -> Self {
        Self::new()
    }
}

struct Timer<'a> {
    stats: &'a mut RunStats,
}

impl Timer<'_> {
    fn run<T>(&mut self, name: &str, f: impl FnOnce() -> Result<T>) -> Result<T> {
        let t = Instant::now();
        let v = f()?;
        self.stats.computed.push((name.to_string(), t.elapsed()));
        Ok(v)
    }
}

impl Pipeline {
    pub fn new() -> Self {
        Pipeline {
            prepared: StageCache::new(4),
            depth: StageCache::new(4),
            spectrum: StageCache::new(3),
            theta: StageCache::new(8),
            maps: StageCache::new(8),
            projected: StageCache::new(4),
            bbox: None,
        }
    }

    /// [`frame_geometry`] at full resolution, with the mask's bounding box cached by key.
    fn full_geometry(&mut self, inputs: &Inputs, params: &EditParams) -> Result<FrameGeometry> {
        let bbox = match self.bbox {
            Some((k, b)) if k == inputs.mask_key => b,
            _ => {
                let b = bounding_box(&inputs.mask, 0.0);
                self.bbox = Some((inputs.mask_key, b));
                b
            }
        };
        geometry_from_bbox(bbox.ok_or(Error::EmptyMask)?, params, 1)
    }

    /// Drops every cached stage (memory pressure, or a new document).
    pub fn clear(&mut self) {
        self.prepared.clear();
        self.depth.clear();
        self.spectrum.clear();
        self.theta.clear();
        self.maps.clear();
        self.projected.clear();
        self.bbox = None;
    }

    /// The prepared frame, depth and spectrum of a pipe, cached; the spectrum's cache key
    /// comes with it for the stages downstream.
    #[allow(clippy::type_complexity)]
    fn depth_and_spectrum(
        &mut self,
        inputs: &Inputs,
        params: &EditParams,
        geom: &FrameGeometry,
        stats: &mut RunStats,
        ctl: &Control,
    ) -> Result<(Arc<Prepared>, Arc<Plane>, u64, Arc<Spectrum>)> {
        let (_, src_key) = inputs.depth_image();
        let f = geom.factor;
        let prep_key = key_of(&[&"prep", &src_key, &inputs.mask_key, &geom.frame, &f]);
        let prepared = match self.prepared.get(prep_key) {
            Some(p) => {
                stats.reused.push("prepare".into());
                p
            }
            None => {
                let p = Timer { stats }.run("prepare", || Ok(Arc::new(prepare(inputs, geom))))?;
                self.prepared.put(prep_key, p.clone());
                p
            }
        };
        ctl.check()?;
        let depth_key = key_of(&[&prep_key, &Json(&params.depth)]);
        let depth = match self.depth.get(depth_key) {
            Some(d) => {
                stats.reused.push("depth".into());
                d
            }
            None => {
                ctl.progress("depth", 0.0);
                let d = Timer { stats }.run("depth", || {
                    depth::recover_depth(
                        &prepared.luminance,
                        &prepared.mask,
                        geom.object_size,
                        1.0 / f as f64,
                        &params.depth,
                    )
                    .map(Arc::new)
                })?;
                self.depth.put(depth_key, d.clone());
                d
            }
        };
        ctl.check()?;
        let filter = filter_in_pixels(params, geom.object_size);
        let pad = pad_pixels(params, &filter);
        let spec_key = key_of(&[&depth_key, &pad]);
        let spectrum = match self.spectrum.get(spec_key) {
            Some(s) => {
                stats.reused.push("spectrum".into());
                s
            }
            None => {
                let s = Timer { stats }
                    .run("spectrum", || Ok(Arc::new(Spectrum::try_new(&depth, pad)?)))?;
                stats.fft_count += 1;
                self.spectrum.put(spec_key, s.clone());
                s
            }
        };
        Ok((prepared, depth, spec_key, spectrum))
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
        let factor = theta_search_factor(full, params);
        let geom = FrameGeometry {
            factor,
            object_size: full.object_size / factor as f64,
            ..*full
        };
        let (prepared, _, spec_key, spectrum) =
            self.depth_and_spectrum(inputs, params, &geom, stats, ctl)?;
        let filter = filter_in_pixels(params, geom.object_size);
        let key = key_of(&[
            &"theta",
            &spec_key,
            &Json(&filter),
            &Json(&params.theta_search),
        ]);
        if let Some(t) = self.theta.get(key) {
            stats.reused.push("theta".into());
            return Ok((t.theta_deg, Some((*t).clone())));
        }
        let t = Timer { stats }.run("theta", || {
            symmetry::search_theta(
                &spectrum,
                &filter,
                Some(&prepared.mask),
                params.theta_search,
                ctl,
            )
        })?;
        stats.fft_count += t.fft_count;
        self.theta.put(key, Arc::new(t.clone()));
        Ok((t.theta_deg, Some(t)))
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
        let (theta, theta_search) = self.theta(inputs, params, &full, &mut stats, ctl)?;
        let geom = FrameGeometry {
            factor: f,
            object_size: full.object_size / f as f64,
            ..full
        };
        let (_, depth, spec_key, spectrum) =
            self.depth_and_spectrum(inputs, params, &geom, &mut stats, ctl)?;
        let filter = filter_in_pixels(params, geom.object_size);
        let mut maps: [Option<Arc<SymmetryMap>>; 2] = [None, None];
        let mut map_keys = [None, None];
        for (i, m) in params.enabled_maps() {
            let key = key_of(&[
                &"map",
                &spec_key,
                &Json(&filter),
                &(m.d as usize),
                &theta.to_bits(),
            ]);
            let map = match self.maps.get(key) {
                Some(s) => {
                    stats.reused.push(format!("map{}", i + 1));
                    s
                }
                None => {
                    let s = Timer { stats: &mut stats }.run(&format!("map{}", i + 1), || {
                        symmetry::phase_symmetry(&spectrum, &filter, m.d, theta, ctl).map(Arc::new)
                    })?;
                    stats.fft_count += s.fft_count;
                    self.maps.put(key, s.clone());
                    s
                }
            };
            if let Some(reason) = &map.empty {
                warnings.push(format!("map {} (d = {}) is empty: {reason}", i + 1, m.d));
            }
            maps[i] = Some(map);
            map_keys[i] = Some(key);
        }
        Ok(MapsOutput {
            geometry: geom,
            depth,
            theta,
            theta_search,
            maps,
            map_keys,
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
        let quad = params.projection.quad.ok_or_else(|| {
            Error::param("quad", "none", "place the four corners of the quad first")
        })?;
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
            let p = match self.projected.get(key) {
                Some(p) => {
                    stats.reused.push(format!("projection{}", i + 1));
                    p
                }
                None => {
                    let object = (!params.projection.on_object).then_some(&*inputs.mask);
                    let p = Timer { stats }.run(&format!("projection{}", i + 1), || {
                        projection::project(
                            &m.map,
                            &quad,
                            params.projection.feather,
                            object,
                            inputs.image.width,
                            inputs.image.height,
                        )
                        .map(Arc::new)
                    })?;
                    self.projected.put(key, p.clone());
                    p
                }
            };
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
            return Err(Error::param(
                "quad",
                "none",
                "place the four corners of the quad first",
            ));
        }
        let mut maps = self.maps(inputs, params, 1, ctl)?;
        let mut stats = std::mem::take(&mut maps.stats);
        let projected = self.project(inputs, params, &maps, &mut stats)?;
        ctl.check()?;
        let image = Timer { stats: &mut stats }.run("composite", || {
            Ok(composite_projected(&inputs.image, &projected, params))
        })?;
        maps.stats = stats;
        Ok(RenderOutput {
            maps,
            projected,
            image,
        })
    }
}

/// Eq. 3 over the projected maps with the edit's α's.
pub fn composite_projected(
    image: &Image,
    projected: &[Option<Arc<PlacedPlane>>; 2],
    params: &EditParams,
) -> Image {
    let layers: Vec<Layer> = projected
        .iter()
        .enumerate()
        .filter_map(|(i, p)| {
            p.as_deref().map(|map| Layer {
                alpha: params.maps[i].alpha as f32,
                map,
            })
        })
        .collect();
    composite::composite(image, &layers, &params.composite)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> Inputs {
        let (w, h) = (160, 120);
        let image = Image::from_fn(w, h, |x, y| {
            let dx = x as f32 - 60.0;
            let dy = y as f32 - 50.0;
            let r = (dx * dx + dy * dy).sqrt() / 25.0;
            let v = if r < 1.0 {
                0.2 + 0.7 * (1.0 - r * r).sqrt()
            } else {
                0.3
            };
            [v, v * 0.9, v * 0.8, 1.0]
        });
        let mask = Plane::from_fn(w, h, |x, y| {
            let dx = x as f32 - 60.0;
            let dy = y as f32 - 50.0;
            ((dx * dx + dy * dy).sqrt() < 25.0) as u8 as f32
        });
        Inputs::new(Arc::new(image), None, Arc::new(mask)).unwrap()
    }

    fn params() -> EditParams {
        let mut p = EditParams::default();
        p.projection.quad = Some([[90.0, 70.0], [150.0, 72.0], [158.0, 115.0], [85.0, 112.0]]);
        p.maps[1].enabled = true;
        p.maps[1].d = 8;
        p.theta = Some(30.0);
        p
    }

    #[test]
    fn alpha_and_quad_changes_run_no_fft_d_change_runs_one_map() {
        let inputs = scene();
        let mut pipe = Pipeline::new();
        let mut p = params();
        let first = pipe.render(&inputs, &p, &Control::default()).unwrap();
        assert!(first.maps.stats.fft_count > 0);
        p.maps[0].alpha = 1.5;
        let r = pipe.render(&inputs, &p, &Control::default()).unwrap();
        assert_eq!(r.maps.stats.fft_count, 0, "{:?}", r.maps.stats);
        p.projection.quad.as_mut().unwrap()[2] = [155.0, 118.0];
        let r = pipe.render(&inputs, &p, &Control::default()).unwrap();
        assert_eq!(r.maps.stats.fft_count, 0);
        assert!(r.maps.stats.ran("projection1"));
        p.maps[1].d = 12;
        let r = pipe.render(&inputs, &p, &Control::default()).unwrap();
        assert!(!r.maps.stats.ran("depth") && !r.maps.stats.ran("spectrum"));
        assert!(!r.maps.stats.ran("map1") && r.maps.stats.ran("map2"));
        assert_eq!(r.maps.stats.fft_count, (12 * p.filter.nscale) as usize);
    }

    #[test]
    fn cancelled_run_reports_cancelled() {
        let inputs = scene();
        let flag = Arc::new(std::sync::atomic::AtomicBool::new(true));
        let err = Pipeline::new()
            .maps(&inputs, &params(), 1, &Control::with_cancel(flag))
            .unwrap_err();
        assert!(err.is_cancelled());
    }

    #[test]
    fn preview_factor_is_limited_by_the_finest_wavelength() {
        let p = EditParams::default();
        // 0.06 × 60 px = 3.6 px at full resolution: only a factor of 1 keeps ≥ 2.5 px.
        assert_eq!(effective_factor(8, 60.0, &p), 1);
        assert_eq!(effective_factor(8, 1000.0, &p), 8);
        assert_eq!(effective_factor(4, 1000.0, &p), 4);
    }
}
