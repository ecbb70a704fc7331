//! The edited document as plain state, and the one place it changes: [`Document::apply`].
//!
//! Every edit goes through `apply`, which records an undo entry and bumps the generation
//! counters the worker and the GPU preview watch. Strokes are recorded as mask diffs over the
//! stroke's bounding rectangle (before and after values), never as full-mask copies.
//!
//! A document holds one or more caustic layers ([`LayerSlot`]). The selected layer's mask
//! and parameters are the document's own `mask` and `params` (so painting, sliders and the
//! quad edit the selected layer); the other layers wait in their slots. Undoing a change of
//! a layer that is not selected selects it first, as image editors do. Adding, duplicating,
//! renaming, reordering, hiding and deleting layers are undoable list changes; the slots
//! share their masks (`Arc`), so such a change costs no mask copy.

use caustics::edit::EditParams;
use caustics::io::{ImageInfo, Metadata};
mod layers;

use caustics::project::FIRST_LAYER_NAME;
use caustics::projection::Quad;
use caustics::raster::{Image, Plane, Rect};
use caustics::shadow::ShadowMask;
use layers::LayerList;
pub use layers::LayerSlot;
use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Consecutive changes of one parameter (a slider drag) merge into one undo entry while
/// they come faster than this and no pointer release sealed the entry.
pub const MERGE_WINDOW: Duration = Duration::from_millis(1000);

/// Side of the square tiles a stroke backs up before it first touches them.
const TILE: usize = 64;

static NEXT_KEY: AtomicU64 = AtomicU64::new(1);

/// A process-unique number: keys images for the engine's caches, and numbers revisions.
fn unique_key() -> u64 {
    NEXT_KEY.fetch_add(1, Ordering::Relaxed)
}

/// The brush: radius in image pixels, hardness in [0, 1] (1: hard edge with one pixel of
/// anti-aliasing; 0: soft all the way from the centre).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Brush {
    pub radius: f32,
    pub hardness: f32,
    pub erase: bool,
}

impl Default for Brush {
    fn default() -> Self {
        Brush {
            radius: 20.0,
            hardness: 0.7,
            erase: false,
        }
    }
}

impl Brush {
    /// Coverage of a dab at distance `d` from its centre.
    #[inline]
    pub fn weight(&self, d: f32) -> f32 {
        let inner = self.radius * self.hardness;
        let ramp = (self.radius * (1.0 - self.hardness)).max(1.0);
        let t = ((d - inner) / ramp + if self.hardness >= 1.0 { 0.5 } else { 0.0 }).clamp(0.0, 1.0);
        1.0 - t * t * (3.0 - 2.0 * t)
    }
}

/// One user edit.
#[derive(Clone, Debug)]
pub enum Edit {
    /// New parameters (sliders, quad corners). `merge` names the control, so a drag
    /// of one slider becomes one undo step.
    SetParams {
        params: Box<EditParams>,
        merge: Option<&'static str>,
    },
    /// The quad: shorthand for `SetParams` with only the quad changed.
    SetQuad {
        quad: Option<Quad>,
        merge: Option<&'static str>,
    },
    /// The quad proposed from the shadow ("Find shadow"): set like `SetQuad`, and
    /// remembered as the draft (see [`Document::quad_is_draft`]) with the shadow found.
    SetDraftQuad {
        quad: Quad,
        shadow: Option<Arc<ShadowMask>>,
    },
    /// Starts a stroke at `at` (image pixel coordinates, pixel centres at +0.5).
    StrokeBegin {
        brush: Brush,
        at: [f32; 2],
    },
    /// Continues the stroke: dabs are laid along the segment from the last point.
    StrokeTo([f32; 2]),
    /// Ends the stroke and records it for undo.
    StrokeEnd,
    ClearMask,
    InvertMask,
    /// Grows the mask by this many pixels (shrinks it when negative; at most
    /// [`caustics::raster::MAX_MASK_GROW`]): the edge of the object a painted mask missed.
    GrowMask(i32),
    /// Selects layer `n` (not an undo step: the selection is not part of the edit).
    SelectLayer(usize),
    /// A new empty layer above the selected one, selected.
    AddLayer,
    /// A copy of the selected layer (mask and parameters) above it, selected.
    DuplicateLayer,
    /// Deletes the selected layer (never the last one).
    DeleteLayer,
    /// Moves the selected layer to position `n`.
    MoveLayer(usize),
    RenameLayer {
        index: usize,
        name: String,
    },
    SetLayerVisible {
        index: usize,
        visible: bool,
    },
}

/// A rectangle of mask values before and after a change.
#[derive(Clone, Debug)]
pub struct MaskPatch {
    pub rect: Rect,
    pub before: Vec<f32>,
    pub after: Vec<f32>,
}

#[derive(Clone, Debug)]
enum Change {
    Params {
        before: Box<EditParams>,
        after: Box<EditParams>,
        merge: Option<&'static str>,
        at: Instant,
        sealed: bool,
    },
    Mask(MaskPatch),
    InvertMask,
    Layers {
        before: Box<LayerList>,
        after: Box<LayerList>,
    },
}

/// The most the undo history holds, bytes: the oldest steps go past it (a 12 MP mask is
/// 46 MiB, so a full-image mask change costs 92 MiB: the budget keeps a few of those, or
/// hundreds of brush strokes).
pub const HISTORY_BUDGET: usize = 256 << 20;

/// What an undo step holds: its mask pixels, and the masks of a layer list change that no
/// one else shares (a deleted layer's).
fn entry_bytes(e: &Entry) -> usize {
    let list = |l: &LayerList| -> usize {
        l.slots
            .iter()
            .filter(|s| Arc::strong_count(&s.mask) == 1)
            .map(|s| s.mask.data.len() * 4)
            .sum()
    };
    match &e.change {
        Change::Mask(p) => (p.before.len() + p.after.len()) * 4,
        Change::Layers { before, after } => {
            list(before) + list(after) + std::mem::size_of::<EditParams>() * 2
        }
        _ => std::mem::size_of::<EditParams>() * 2,
    }
}

#[derive(Clone, Debug)]
struct Entry {
    change: Change,
    /// The layer selected when the change was made (the one a mask or parameter change
    /// belongs to).
    layer: u64,
    /// The revision the document is at once this entry is applied.
    revision: u64,
}

struct Stroke {
    brush: Brush,
    last: [f32; 2],
    /// Distance along the path still to go before the next dab.
    carry: f32,
    /// Original values of every tile the stroke touched.
    backup: HashMap<(usize, usize), Vec<f32>>,
    bbox: Option<Rect>,
}

/// The document: the image, the mask, the parameters, and the history.
pub struct Document {
    pub image_path: Option<PathBuf>,
    pub image: Arc<Image>,
    pub image_info: Option<ImageInfo>,
    /// The photo's ICC profile, EXIF and XMP, written again by an export.
    pub image_meta: Arc<Metadata>,
    /// Changes whenever `image` does (the engine's cache key for it).
    pub image_key: u64,
    pub depth_source_path: Option<PathBuf>,
    pub depth_source: Option<Arc<Image>>,
    pub depth_source_key: u64,
    /// Coverage of the object, image size.
    pub mask: Arc<Plane>,
    /// Bumped on every change of the mask.
    pub mask_gen: u64,
    /// Union of the mask's changed pixels since [`Self::take_mask_damage`] was last called.
    mask_damage: Option<Rect>,
    pub params: EditParams,
    /// Where the project was last saved or opened from.
    pub project_path: Option<PathBuf>,
    /// The quad "Find shadow" proposed last. Not part of the history: the quad is a draft
    /// exactly while it equals this one, so undo, redo and a dragged corner settle it.
    draft_quad: Option<Quad>,
    /// The shadow the draft was found from, for the overlay.
    draft_shadow: Option<Arc<ShadowMask>>,
    undo: Vec<Entry>,
    redo: Vec<Entry>,
    revision: u64,
    /// The revision undoing every step in the history returns to (0: the opened document;
    /// the oldest dropped step's once [`HISTORY_BUDGET`] dropped some).
    base_revision: u64,
    /// [`HISTORY_BUDGET`], unless a test sets it smaller.
    history_budget: usize,
    saved_revision: u64,
    stroke: Option<Stroke>,
    /// Every layer, in compositing order (at least one).
    layers: Vec<LayerSlot>,
    selected: usize,
}

impl Document {
    /// A new document over `image` with an empty mask and default parameters.
    pub fn new(image: Image, image_path: Option<PathBuf>) -> Self {
        let mask = Arc::new(Plane::new(image.width, image.height));
        let mask_gen = unique_key();
        let first = LayerSlot {
            id: unique_key(),
            name: FIRST_LAYER_NAME.into(),
            visible: true,
            mask: mask.clone(),
            mask_gen,
            params: EditParams::default(),
        };
        Document {
            image_path,
            image: Arc::new(image),
            image_info: None,
            image_meta: Arc::default(),
            image_key: unique_key(),
            depth_source_path: None,
            depth_source: None,
            depth_source_key: 0,
            mask,
            mask_gen,
            mask_damage: None,
            params: EditParams::default(),
            project_path: None,
            draft_quad: None,
            draft_shadow: None,
            undo: Vec::new(),
            redo: Vec::new(),
            revision: 0,
            base_revision: 0,
            history_budget: HISTORY_BUDGET,
            saved_revision: 0,
            stroke: None,
            layers: vec![first],
            selected: 0,
        }
    }

    pub fn size(&self) -> (usize, usize) {
        self.image.size()
    }

    /// Replaces the mask (on open; not an undoable edit). Must be image-sized.
    pub fn set_mask(&mut self, mask: Plane) {
        assert_eq!((mask.width, mask.height), self.size(), "mask size");
        self.mask = Arc::new(mask);
        self.mask_gen = unique_key();
        self.mask_damage = Some(self.full_rect());
    }

    pub fn set_depth_source(&mut self, path: Option<PathBuf>, img: Option<Image>) {
        self.depth_source_path = path;
        self.depth_source = img.map(Arc::new);
        self.depth_source_key = unique_key();
    }

    fn full_rect(&self) -> Rect {
        Rect::new(0, 0, self.image.width, self.image.height)
    }

    /// Whether the quad is still the draft "Find shadow" proposed (no corner moved since,
    /// nor undone): then it follows the mask when the mask changes.
    pub fn quad_is_draft(&self) -> bool {
        self.params.projection.quad.is_some() && self.params.projection.quad == self.draft_quad
    }

    /// The shadow the draft quad was found from, while the quad is still that draft.
    pub fn draft_shadow(&self) -> Option<&ShadowMask> {
        self.draft_shadow
            .as_deref()
            .filter(|_| self.quad_is_draft())
    }

    /// Unsaved changes?
    pub fn is_dirty(&self) -> bool {
        self.revision != self.saved_revision
    }

    /// Marks the current state as saved.
    pub fn mark_saved(&mut self) {
        self.revision_seal();
        self.saved_revision = self.revision;
    }

    /// Marks the document as changed with respect to any file (a recovered document).
    pub fn mark_unsaved(&mut self) {
        self.saved_revision = u64::MAX;
    }

    /// Identifies the current state: equal revisions mean equal documents.
    pub fn revision(&self) -> u64 {
        self.revision
    }

    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty() && self.stroke.is_none()
    }

    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty() && self.stroke.is_none()
    }

    pub fn undo_len(&self) -> usize {
        self.undo.len()
    }

    pub fn stroke_active(&self) -> bool {
        self.stroke.is_some()
    }

    /// The changed region of the mask since the last call (for partial texture uploads).
    pub fn take_mask_damage(&mut self) -> Option<Rect> {
        self.mask_damage.take()
    }

    /// Ends merging of the last parameter change into the next (a slider was released).
    pub fn seal(&mut self) {
        self.revision_seal();
    }

    fn revision_seal(&mut self) {
        if let Some(Entry {
            change: Change::Params { sealed, .. },
            ..
        }) = self.undo.last_mut()
        {
            *sealed = true;
        }
    }

    fn push(&mut self, change: Change) {
        self.revision = unique_key();
        self.undo.push(Entry {
            change,
            layer: self.layers[self.selected].id,
            revision: self.revision,
        });
        self.redo.clear();
        self.trim_history();
    }

    /// Drops the oldest undo steps while the history holds more than [`HISTORY_BUDGET`]
    /// (the newest step always stays). Undoing every step left then reaches the state the
    /// oldest dropped step made, not the opened document: `base_revision` says which.
    fn trim_history(&mut self) {
        let mut total = self.history_bytes();
        let mut drop = 0;
        while total > self.history_budget && drop + 1 < self.undo.len() {
            total -= entry_bytes(&self.undo[drop]);
            drop += 1;
        }
        if drop > 0 {
            self.base_revision = self.undo[drop - 1].revision;
            self.undo.drain(..drop);
        }
    }

    /// Applies one edit. Returns whether anything changed.
    pub fn apply(&mut self, edit: Edit) -> bool {
        match edit {
            Edit::SetDraftQuad { quad, shadow } => {
                self.draft_quad = Some(quad);
                self.draft_shadow = shadow;
                self.apply(Edit::SetQuad {
                    quad: Some(quad),
                    merge: None,
                })
            }
            Edit::SetQuad { quad, merge } => {
                let mut p = self.params.clone();
                p.projection.quad = quad;
                self.apply(Edit::SetParams {
                    params: Box::new(p),
                    merge,
                })
            }
            Edit::SetParams { params, merge } => {
                if *params == self.params {
                    return false;
                }
                let now = Instant::now();
                let layer = self.layers[self.selected].id;
                if let (Some(key), Some(top)) = (merge, self.undo.last_mut()) {
                    if let Change::Params {
                        after,
                        merge: Some(k),
                        at,
                        sealed: false,
                        ..
                    } = &mut top.change
                    {
                        if *k == key && now.duration_since(*at) < MERGE_WINDOW && top.layer == layer
                        {
                            *after = params.clone();
                            *at = now;
                            self.params = *params;
                            self.revision = unique_key();
                            top.revision = self.revision;
                            self.redo.clear();
                            return true;
                        }
                    }
                }
                self.revision_seal();
                let before = Box::new(std::mem::replace(&mut self.params, (*params).clone()));
                self.push(Change::Params {
                    before,
                    after: params,
                    merge,
                    at: now,
                    sealed: merge.is_none(),
                });
                true
            }
            Edit::StrokeBegin { brush, at } => {
                self.revision_seal();
                if self.stroke.is_some() {
                    self.apply(Edit::StrokeEnd);
                }
                self.stroke = Some(Stroke {
                    brush,
                    last: at,
                    carry: 0.0,
                    backup: HashMap::new(),
                    bbox: None,
                });
                self.dab(at);
                true
            }
            Edit::StrokeTo(p) => {
                let Some(s) = &self.stroke else { return false };
                let spacing = (s.brush.radius * 0.15).max(0.5);
                let (a, carry) = (s.last, s.carry);
                let (dx, dy) = (p[0] - a[0], p[1] - a[1]);
                let len = (dx * dx + dy * dy).sqrt();
                let mut t = spacing - carry;
                while t <= len {
                    let f = t / len;
                    self.dab([a[0] + dx * f, a[1] + dy * f]);
                    t += spacing;
                }
                let s = self.stroke.as_mut().expect("stroke");
                s.carry = len - (t - spacing);
                s.last = p;
                true
            }
            Edit::StrokeEnd => {
                let Some(s) = self.stroke.take() else {
                    return false;
                };
                let Some(rect) = s.bbox else { return false };
                let w = self.image.width;
                let mut before = Vec::with_capacity(rect.area());
                let mut after = Vec::with_capacity(rect.area());
                for y in rect.y as usize..rect.y as usize + rect.height {
                    for x in rect.x as usize..rect.x as usize + rect.width {
                        let now = self.mask.data[y * w + x];
                        let tile = (x / TILE, y / TILE);
                        let old = match s.backup.get(&tile) {
                            Some(b) => b[(y % TILE) * TILE + x % TILE],
                            None => now,
                        };
                        before.push(old);
                        after.push(now);
                    }
                }
                if before == after {
                    return false;
                }
                self.push(Change::Mask(MaskPatch {
                    rect,
                    before,
                    after,
                }));
                true
            }
            Edit::ClearMask => {
                let Some(rect) = caustics::raster::bounding_box(&self.mask, 0.0) else {
                    return false;
                };
                self.replace_rect(rect, vec![0.0; rect.area()])
            }
            Edit::InvertMask => {
                self.invert_mask();
                self.revision_seal();
                self.push(Change::InvertMask);
                true
            }
            Edit::GrowMask(by) => {
                // An out-of-range step or an allocation refused leaves the mask as it is.
                let Ok(Some((rect, after))) = caustics::raster::grow_mask(&self.mask, by) else {
                    return false;
                };
                self.replace_rect(rect, after)
            }
            e @ (Edit::SelectLayer(_)
            | Edit::AddLayer
            | Edit::DuplicateLayer
            | Edit::DeleteLayer
            | Edit::MoveLayer(_)
            | Edit::RenameLayer { .. }
            | Edit::SetLayerVisible { .. }) => self.apply_layer(e),
        }
    }

    /// The mask's `rect` set to `after` as one undo step; false (nothing recorded) when
    /// that changes nothing.
    fn replace_rect(&mut self, rect: Rect, after: Vec<f32>) -> bool {
        let before = self.read_rect(rect);
        if before == after {
            return false;
        }
        self.write_rect(rect, &after);
        self.revision_seal();
        self.push(Change::Mask(MaskPatch {
            rect,
            before,
            after,
        }));
        true
    }

    fn invert_mask(&mut self) {
        let m = Arc::make_mut(&mut self.mask);
        for v in &mut m.data {
            *v = 1.0 - *v;
        }
        self.touch_mask(self.full_rect());
    }

    fn touch_mask(&mut self, rect: Rect) {
        self.mask_gen = unique_key();
        self.mask_damage = Some(match self.mask_damage {
            Some(d) => union(d, rect),
            None => rect,
        });
    }

    fn read_rect(&self, r: Rect) -> Vec<f32> {
        let w = self.image.width;
        let mut out = Vec::with_capacity(r.area());
        for y in r.y as usize..r.y as usize + r.height {
            out.extend_from_slice(
                &self.mask.data[y * w + r.x as usize..y * w + r.x as usize + r.width],
            );
        }
        out
    }

    fn write_rect(&mut self, r: Rect, values: &[f32]) {
        Arc::make_mut(&mut self.mask).write_rect(r, values);
        self.touch_mask(r);
    }

    /// One dab of the active stroke's brush at `c`.
    fn dab(&mut self, c: [f32; 2]) {
        let (w, h) = self.size();
        let Some(s) = &mut self.stroke else { return };
        let r = s.brush.radius + 1.0;
        let x0 = ((c[0] - r).floor().max(0.0) as usize).min(w);
        let y0 = ((c[1] - r).floor().max(0.0) as usize).min(h);
        let x1 = ((c[0] + r).ceil().max(0.0) as usize).min(w);
        let y1 = ((c[1] + r).ceil().max(0.0) as usize).min(h);
        if x1 <= x0 || y1 <= y0 {
            return;
        }
        let rect = Rect::new(x0 as i64, y0 as i64, x1 - x0, y1 - y0);
        let mask = Arc::make_mut(&mut self.mask);
        for ty in y0 / TILE..=(y1 - 1) / TILE {
            for tx in x0 / TILE..=(x1 - 1) / TILE {
                s.backup.entry((tx, ty)).or_insert_with(|| {
                    let mut b = vec![0.0; TILE * TILE];
                    for yy in 0..TILE {
                        let y = ty * TILE + yy;
                        if y >= h {
                            break;
                        }
                        for xx in 0..TILE {
                            let x = tx * TILE + xx;
                            if x >= w {
                                break;
                            }
                            b[yy * TILE + xx] = mask.data[y * w + x];
                        }
                    }
                    b
                });
            }
        }
        let brush = s.brush;
        for y in y0..y1 {
            let dy = y as f32 + 0.5 - c[1];
            for x in x0..x1 {
                let dx = x as f32 + 0.5 - c[0];
                let wgt = brush.weight((dx * dx + dy * dy).sqrt());
                if wgt <= 0.0 {
                    continue;
                }
                let v = &mut mask.data[y * w + x];
                *v = if brush.erase {
                    v.min(1.0 - wgt)
                } else {
                    v.max(wgt)
                };
            }
        }
        s.bbox = Some(match s.bbox {
            Some(b) => union(b, rect),
            None => rect,
        });
        self.touch_mask(rect);
    }

    /// Undoes the last change; returns whether there was one.
    pub fn undo(&mut self) -> bool {
        if self.stroke.is_some() {
            return false;
        }
        let Some(e) = self.undo.pop() else {
            return false;
        };
        self.select_id(e.layer);
        self.revert(&e.change);
        self.revision = self.undo.last().map_or(self.base_revision, |e| e.revision);
        self.redo.push(e);
        true
    }

    /// Redoes the last undone change.
    pub fn redo(&mut self) -> bool {
        if self.stroke.is_some() {
            return false;
        }
        let Some(e) = self.redo.pop() else {
            return false;
        };
        if !matches!(e.change, Change::Layers { .. }) {
            self.select_id(e.layer);
        }
        match &e.change {
            Change::Params { after, .. } => self.params = (**after).clone(),
            Change::Mask(p) => self.write_rect(p.rect, &p.after),
            Change::InvertMask => self.invert_mask(),
            Change::Layers { after, .. } => self.install(after),
        }
        self.revision = e.revision;
        let mut e = e;
        if let Change::Params { sealed, .. } = &mut e.change {
            *sealed = true;
        }
        self.undo.push(e);
        true
    }

    fn revert(&mut self, c: &Change) {
        match c {
            Change::Params { before, .. } => self.params = (**before).clone(),
            Change::Mask(p) => self.write_rect(p.rect, &p.before),
            Change::InvertMask => self.invert_mask(),
            Change::Layers { before, .. } => self.install(before),
        }
    }

    /// Sets the history's budget (bytes) in place of [`HISTORY_BUDGET`].
    pub fn set_history_budget(&mut self, bytes: usize) {
        self.history_budget = bytes;
        self.trim_history();
    }

    /// Bytes held by the history (mask patches dominate), at most about
    /// [`HISTORY_BUDGET`] plus the newest step.
    pub fn history_bytes(&self) -> usize {
        self.undo.iter().chain(&self.redo).map(entry_bytes).sum()
    }

    /// A key of everything the maps of every visible layer depend on (and which layer is
    /// computed first): equal keys give equal maps.
    pub fn maps_key(&self) -> u64 {
        let mut h = std::hash::DefaultHasher::new();
        self.image_key.hash(&mut h);
        self.depth_source_key.hash(&mut h);
        self.layers[self.selected].id.hash(&mut h);
        for (i, l) in self.layers.iter().enumerate() {
            let (gen, params) = if i == self.selected {
                (self.mask_gen, &self.params)
            } else {
                (l.mask_gen, &l.params)
            };
            (l.id, l.visible, gen).hash(&mut h);
            if l.visible {
                maps_params_key(params).hash(&mut h);
            }
        }
        h.finish()
    }

    /// [`Document::maps_key`] of the selected layer alone: image, depth source, mask, and
    /// the parameters other than α, quad and composite.
    pub fn layer_maps_key(&self) -> u64 {
        let mut h = std::hash::DefaultHasher::new();
        self.image_key.hash(&mut h);
        self.depth_source_key.hash(&mut h);
        self.mask_gen.hash(&mut h);
        maps_params_key(&self.params).hash(&mut h);
        h.finish()
    }
}

/// The parameters the maps and the glass depend on, as a key: all but α, quad and composite.
fn maps_params_key(params: &EditParams) -> u64 {
    let mut p = params.clone();
    // The focused maps carry the light placed by the quad: there the quad is an input.
    let quad = p.projection.quad;
    p.projection = Default::default();
    if p.mode == caustics::lens::Mode::Focused {
        p.projection.quad = quad;
    }
    // A glass without a colour of its own takes the light's (`composite.tint`): then that
    // colour is an input of the glass, though the GPU draws the light's colour itself.
    if p.glass.enabled && p.glass.tint.is_none() {
        p.glass.tint = Some(p.composite.tint);
    }
    p.composite = Default::default();
    // Composite weights only (strength included), never inputs of the maps.
    p.lens.strength = 0.0;
    for m in &mut p.maps {
        m.alpha = 0.0;
    }
    let mut h = std::hash::DefaultHasher::new();
    serde_json::to_string(&p)
        .expect("params serialise")
        .hash(&mut h);
    h.finish()
}

fn union(a: Rect, b: Rect) -> Rect {
    let x0 = a.x.min(b.x);
    let y0 = a.y.min(b.y);
    let x1 = (a.x + a.width as i64).max(b.x + b.width as i64);
    let y1 = (a.y + a.height as i64).max(b.y + b.height as i64);
    Rect::new(x0, y0, (x1 - x0) as usize, (y1 - y0) as usize)
}

#[cfg(test)]
mod tests;
