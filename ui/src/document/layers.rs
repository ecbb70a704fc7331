//! The document's caustic layers: the slots of the layers not selected, selecting one,
//! and the undoable list changes (see the module docs of [`super`]).

use super::{unique_key, Change, Document, Edit};
use caustics::edit::EditParams;
use caustics::project::{layer_mask_path, Project, ProjectLayer, MAX_LAYERS, MAX_LAYER_NAME};
use caustics::raster::Plane;
use std::path::PathBuf;
use std::sync::Arc;

/// One caustic layer. For the selected layer, `mask`, `mask_gen` and `params` are stale
/// copies: the document's own fields are current (see [`Document::layer`]).
#[derive(Clone, Debug)]
pub struct LayerSlot {
    /// Unique in the process: names the layer's pipeline in the worker.
    pub id: u64,
    pub name: String,
    pub visible: bool,
    pub mask: Arc<Plane>,
    pub mask_gen: u64,
    pub params: EditParams,
}

/// The layers and which is selected: what a list change records.
#[derive(Clone, Debug)]
pub(super) struct LayerList {
    pub(super) slots: Vec<LayerSlot>,
    pub(super) selected: usize,
}

impl Document {
    /// Replaces every layer (on open; not an undoable edit) by `layers`, `(name, visible,
    /// mask, params)` each (`None`: an empty mask; a mask must be image-sized), and selects
    /// the first. At least one layer.
    pub fn set_layers(&mut self, layers: Vec<(String, bool, Option<Plane>, EditParams)>) {
        assert!(!layers.is_empty(), "a document has a layer");
        let (w, h) = self.size();
        self.layers = layers
            .into_iter()
            .map(|(name, visible, mask, params)| {
                let mask = mask.unwrap_or_else(|| Plane::new(w, h));
                assert_eq!((mask.width, mask.height), (w, h), "mask size");
                LayerSlot {
                    id: unique_key(),
                    name,
                    visible,
                    mask: Arc::new(mask),
                    mask_gen: unique_key(),
                    params,
                }
            })
            .collect();
        self.selected = 0;
        self.unstash();
    }

    /// Replaces layer `i`'s mask by the same mask as its saved file holds it (not an undoable
    /// edit: the history keeps its steps; the mask's generation changes, so the worker and
    /// the GPU take it).
    pub fn adopt_saved_mask(&mut self, i: usize, mask: Plane) {
        let (w, h) = self.size();
        assert_eq!((mask.width, mask.height), (w, h), "mask size");
        if i == self.selected {
            self.set_mask(mask);
        } else {
            self.layers[i].mask = Arc::new(mask);
            self.layers[i].mask_gen = unique_key();
        }
    }

    /// How many layers.
    pub fn layer_count(&self) -> usize {
        self.layers.len()
    }

    /// The index of the selected layer.
    pub fn selected_layer(&self) -> usize {
        self.selected
    }

    /// Layer `i` with its current mask and parameters (the document's own for the selected
    /// one).
    pub fn layer(&self, i: usize) -> LayerSlot {
        let mut l = self.layers[i].clone();
        if i == self.selected {
            l.mask = self.mask.clone();
            l.mask_gen = self.mask_gen;
            l.params = self.params.clone();
        }
        l
    }

    /// Layer `i`'s current mask and its generation, without copying the rest of the layer
    /// (the document's own for the selected one).
    pub fn layer_mask(&self, i: usize) -> (Arc<Plane>, u64) {
        if i == self.selected {
            (self.mask.clone(), self.mask_gen)
        } else {
            (self.layers[i].mask.clone(), self.layers[i].mask_gen)
        }
    }

    /// The id of layer `i`.
    pub fn layer_id(&self, i: usize) -> u64 {
        self.layers[i].id
    }

    /// Whether layer `i` is switched on.
    pub fn layer_visible(&self, i: usize) -> bool {
        self.layers[i].visible
    }

    /// The name of layer `i`.
    pub fn layer_name(&self, i: usize) -> &str {
        &self.layers[i].name
    }

    /// The layers the live preview composites, at most `n`: the selected one first (its
    /// mask is the one painted and shown), then the other visible layers in order.
    pub fn preview_order(&self, n: usize) -> Vec<usize> {
        std::iter::once(self.selected)
            .chain((0..self.layers.len()).filter(|&i| i != self.selected && self.layers[i].visible))
            .take(n)
            .collect()
    }

    /// The project of these layers over `image` (absolute), each mask at
    /// [`layer_mask_path`]`(base, n)` (`base`: the project file), with the masks to write there.
    pub fn project_of(
        layers: &[LayerSlot],
        image: PathBuf,
        depth_source: Option<PathBuf>,
        base: &std::path::Path,
    ) -> (Project, Vec<(PathBuf, Arc<Plane>)>) {
        let mut masks = Vec::new();
        let layers = layers
            .iter()
            .enumerate()
            .map(|(n, l)| {
                let mask = layer_mask_path(base, n);
                masks.push((mask.clone(), l.mask.clone()));
                ProjectLayer {
                    name: l.name.clone(),
                    visible: l.visible,
                    mask,
                    params: l.params.clone(),
                }
            })
            .collect();
        (
            Project {
                image,
                depth_source,
                layers,
            },
            masks,
        )
    }

    /// Every layer, current (see [`Document::layer`]).
    pub fn layers(&self) -> Vec<LayerSlot> {
        (0..self.layers.len()).map(|i| self.layer(i)).collect()
    }

    /// Writes the selected layer's live fields back into its slot.
    pub(super) fn stash(&mut self) {
        let l = &mut self.layers[self.selected];
        l.mask = self.mask.clone();
        l.mask_gen = self.mask_gen;
        l.params = self.params.clone();
    }

    /// Makes the selected slot's mask and parameters the document's live fields.
    pub(super) fn unstash(&mut self) {
        let l = &self.layers[self.selected];
        self.mask = l.mask.clone();
        self.mask_gen = l.mask_gen;
        self.params = l.params.clone();
        self.mask_damage = Some(self.full_rect());
        self.draft_quad = None;
        self.draft_shadow = None;
    }

    fn snapshot(&mut self) -> LayerList {
        self.stash();
        LayerList {
            slots: self.layers.clone(),
            selected: self.selected,
        }
    }

    pub(super) fn install(&mut self, list: &LayerList) {
        self.layers = list.slots.clone();
        self.selected = list.selected;
        self.unstash();
    }

    /// Selects the layer with id `id`, if there is one and it is not selected.
    pub(super) fn select_id(&mut self, id: u64) {
        if let Some(i) = self.layers.iter().position(|l| l.id == id) {
            if i != self.selected {
                self.stash();
                self.selected = i;
                self.unstash();
            }
        }
    }

    /// A list change: `change` edits a snapshot of the layers, which becomes current and
    /// one undo step (none when it changed nothing).
    fn change_layers(
        &mut self,
        change: impl FnOnce(&mut LayerList, (usize, usize)) -> bool,
    ) -> bool {
        if self.stroke.is_some() {
            return false;
        }
        let before = self.snapshot();
        let mut after = before.clone();
        if !change(&mut after, self.size()) {
            return false;
        }
        self.install(&after);
        self.revision_seal();
        self.push(Change::Layers {
            before: Box::new(before),
            after: Box::new(after),
        });
        true
    }

    /// The list edits of [`Document::apply`].
    pub(super) fn apply_layer(&mut self, edit: Edit) -> bool {
        match edit {
            Edit::SelectLayer(i) => {
                if i >= self.layers.len() || i == self.selected || self.stroke.is_some() {
                    return false;
                }
                self.revision_seal();
                self.stash();
                self.selected = i;
                self.unstash();
                true
            }
            Edit::AddLayer => self.change_layers(|l, (w, h)| {
                if l.slots.len() >= MAX_LAYERS {
                    return false;
                }
                let name = fresh_name(&l.slots, "Layer", l.slots.len() + 1);
                let at = l.selected + 1;
                l.slots.insert(
                    at,
                    LayerSlot {
                        id: unique_key(),
                        name,
                        visible: true,
                        mask: Arc::new(Plane::new(w, h)),
                        mask_gen: unique_key(),
                        params: EditParams::default(),
                    },
                );
                l.selected = at;
                true
            }),
            Edit::DuplicateLayer => self.change_layers(|l, _| {
                if l.slots.len() >= MAX_LAYERS {
                    return false;
                }
                let mut copy = l.slots[l.selected].clone();
                copy.id = unique_key();
                copy.name = truncate_name(format!("{} copy", copy.name));
                let at = l.selected + 1;
                l.slots.insert(at, copy);
                l.selected = at;
                true
            }),
            Edit::DeleteLayer => self.change_layers(|l, _| {
                if l.slots.len() <= 1 {
                    return false;
                }
                l.slots.remove(l.selected);
                l.selected = l.selected.min(l.slots.len() - 1);
                true
            }),
            Edit::MoveLayer(to) => self.change_layers(|l, _| {
                if to >= l.slots.len() || to == l.selected {
                    return false;
                }
                let s = l.slots.remove(l.selected);
                l.slots.insert(to, s);
                l.selected = to;
                true
            }),
            Edit::RenameLayer { index, name } => self.change_layers(|l, _| {
                let name = truncate_name(name.trim().to_string());
                match l.slots.get_mut(index) {
                    Some(s) if !name.is_empty() && s.name != name => {
                        s.name = name;
                        true
                    }
                    _ => false,
                }
            }),
            Edit::SetLayerVisible { index, visible } => {
                self.change_layers(|l, _| match l.slots.get_mut(index) {
                    Some(s) if s.visible != visible => {
                        s.visible = visible;
                        true
                    }
                    _ => false,
                })
            }
            _ => false,
        }
    }
}

/// `Layer N` for the first N from `n` no slot is named, so new layers are told apart.
fn fresh_name(slots: &[LayerSlot], stem: &str, n: usize) -> String {
    (n..)
        .map(|k| format!("{stem} {k}"))
        .find(|name| !slots.iter().any(|s| &s.name == name))
        .expect("unbounded")
}

/// A name cut to [`MAX_LAYER_NAME`] characters, so it saves.
fn truncate_name(name: String) -> String {
    if name.chars().count() <= MAX_LAYER_NAME {
        name
    } else {
        name.chars().take(MAX_LAYER_NAME).collect()
    }
}
