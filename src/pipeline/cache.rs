//! The pipeline's one caching mechanism: each stage's results kept under a hash of everything
//! they depend on, and the one function every stage runs through (look up, or compute, time,
//! count the FFTs and store).

use super::inputs::Prepared;
use super::RunStats;
use crate::glass::{Background, GlassFrame};
use crate::glass::{GlassBody, TracedViews};
use crate::lens::{FocusedLight, LensScene};
use crate::projection::PlacedPlane;
use crate::raster::{bounding_box, Plane, Rect};
use crate::symmetry::{Spectrum, SymmetryMap, ThetaResult};
use crate::{fft, symmetry, Result};
use serde::Serialize;
use std::collections::VecDeque;
use std::hash::{Hash, Hasher};
use std::sync::Arc;

/// One stage's most recent results, by key, least recently used first.
pub(super) struct StageCache<T> {
    entries: VecDeque<(u64, Arc<T>)>,
    cap: usize,
    /// The FFTs one computation of the stage ran, read off its result.
    ffts: fn(&T) -> usize,
}

impl<T> StageCache<T> {
    fn new(cap: usize, ffts: fn(&T) -> usize) -> Self {
        StageCache {
            entries: VecDeque::new(),
            cap,
            ffts,
        }
    }

    /// The stage `name` under `key`: reused from the cache, or computed (timed, its FFTs
    /// counted) and stored. Every stage of the pipeline runs through here.
    pub(super) fn run(
        &mut self,
        key: u64,
        name: &str,
        stats: &mut RunStats,
        compute: impl FnOnce() -> Result<T>,
    ) -> Result<Arc<T>> {
        if let Some(v) = self.get(key) {
            stats.reused.push(name.to_string());
            return Ok(v);
        }
        let v = Arc::new(stats.timed(name, compute)?);
        stats.fft_count += (self.ffts)(&v);
        self.put(key, v.clone());
        Ok(v)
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

/// Everything the pipeline caches: one [`StageCache`] per stage, the last mask's bounding
/// box, and (through [`Cache::clear`]) the process-wide FFT plans and filter banks the
/// stages build on.
pub(super) struct Cache {
    pub prepared: StageCache<Prepared>,
    pub depth: StageCache<Plane>,
    /// One forward FFT each.
    pub spectrum: StageCache<Spectrum>,
    pub theta: StageCache<ThetaResult>,
    pub maps: StageCache<SymmetryMap>,
    pub projected: StageCache<PlacedPlane>,
    /// The focused mode's gathered light, and that light blurred by the focus.
    pub lens_scene: StageCache<LensScene>,
    pub lens: StageCache<FocusedLight>,
    pub shaped: StageCache<Plane>,
    /// What the object hides, and the object made glass.
    pub background: StageCache<Background>,
    pub glass: StageCache<GlassFrame>,
    /// The glass body the view is traced through (the mask's and the pose's only), and the
    /// view traced through it (the index's too).
    pub glass_body: StageCache<GlassBody>,
    pub glass_view: StageCache<TracedViews>,
    /// The object's bounding box for the last mask: scanning a 24 MP mask costs more than
    /// a whole α edit.
    bbox: Option<(u64, Option<Rect>)>,
}

impl Cache {
    pub fn new() -> Self {
        Cache {
            prepared: StageCache::new(4, |_| 0),
            depth: StageCache::new(4, |_| 0),
            spectrum: StageCache::new(12, |_| 1),
            theta: StageCache::new(8, |t| t.fft_count),
            maps: StageCache::new(8, |m| m.fft_count),
            projected: StageCache::new(4, |_| 0),
            lens_scene: StageCache::new(2, |_| 0),
            lens: StageCache::new(2, |_| 0),
            shaped: StageCache::new(2, |_| 0),
            background: StageCache::new(2, |_| 0),
            glass: StageCache::new(2, |_| 0),
            glass_body: StageCache::new(2, |_| 0),
            glass_view: StageCache::new(2, |_| 0),
            bbox: None,
        }
    }

    /// The bounding box of the mask with key `mask_key`, scanned once per mask.
    pub fn bounding_box(&mut self, mask_key: u64, mask: &Plane) -> Option<Rect> {
        match self.bbox {
            Some((k, b)) if k == mask_key => b,
            _ => {
                let b = bounding_box(mask, 0.0);
                self.bbox = Some((mask_key, b));
                b
            }
        }
    }

    /// Drops everything cached: every stage, the bounding box, and the FFT plans, filter
    /// banks and spare buffers that `fft` and `symmetry` keep for the whole process (so the
    /// next run starts as the first did; other pipelines simply rebuild what they use).
    pub fn clear(&mut self) {
        self.prepared.clear();
        self.depth.clear();
        self.spectrum.clear();
        self.theta.clear();
        self.maps.clear();
        self.projected.clear();
        self.lens_scene.clear();
        self.lens.clear();
        self.shaped.clear();
        self.background.clear();
        self.glass.clear();
        self.glass_body.clear();
        self.glass_view.clear();
        self.bbox = None;
        fft::clear_plans();
        symmetry::clear_caches();
    }
}

/// A stage's cache key from its parts.
pub(super) fn key_of(parts: &[&dyn KeyPart]) -> u64 {
    let mut h = std::hash::DefaultHasher::new();
    for p in parts {
        p.feed(&mut h);
    }
    h.finish()
}

/// Something that goes into a stage's cache key.
pub(super) trait KeyPart {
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

impl KeyPart for Vec<usize> {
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
pub(super) struct Json<'a, T: Serialize>(pub &'a T);

impl<T: Serialize> KeyPart for Json<'_, T> {
    fn feed(&self, h: &mut std::hash::DefaultHasher) {
        serde_json::to_string(self.0)
            .expect("parameters serialise")
            .hash(h)
    }
}
