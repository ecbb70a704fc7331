//! What follows the state at the end of a frame: the worker's requests and results, and
//! the GPU's copy of the image, the mask and the maps.

use super::{EditorApp, STROKE_PREVIEW_INTERVAL};
use crate::gpu::{GpuCompositor, Patch, GPU_LAYERS};
use crate::state::{Level, ViewMode};
use crate::worker::{JobError, JobInputs, JobLayer, Request, Response};
use std::collections::hash_map::DefaultHasher;
use std::hash::{Hash, Hasher};
use std::sync::Arc;
use std::time::Instant;

impl EditorApp {
    /// Takes the worker's results; a result for an older generation than the last sent is
    /// dropped and counted.
    pub fn process_worker_results(&mut self) {
        for r in self.worker.poll() {
            self.accept(r);
        }
    }

    fn accept(&mut self, r: Response) {
        match r {
            Response::Maps {
                generation,
                kind,
                result,
                elapsed,
            } => {
                if generation != self.sent_generation {
                    self.stale_discarded += 1;
                    return;
                }
                match result {
                    Ok(m) => {
                        self.preview.generation = generation;
                        self.preview.kind = Some(kind);
                        self.preview.maps = Some(m.selected.clone());
                        self.preview.maps_layer = m.selected_id;
                        self.preview.layers = m.layers.clone();
                        self.preview.glass = m.glass.clone();
                        self.preview.background = m.background.clone();
                        self.preview.error = None;
                        self.preview.elapsed = Some(elapsed);
                        self.gpu_maps_uploaded = false;
                    }
                    Err(JobError::Cancelled) => {}
                    Err(e) => {
                        self.preview.generation = generation;
                        self.preview.kind = Some(kind);
                        self.preview.maps = None;
                        self.preview.layers.clear();
                        self.preview.glass.clear();
                        self.preview.background = None;
                        self.preview.error_is_hint = matches!(e, JobError::Hint(_));
                        self.preview.error = Some(e.to_string());
                        self.gpu_maps_uploaded = false;
                    }
                }
            }
            Response::Export {
                path,
                result,
                elapsed,
            } => {
                self.exporting = None;
                match result {
                    Ok(()) => self.notify(
                        Level::Info,
                        format!(
                            "exported {} in {:.1} s",
                            path.display(),
                            elapsed.as_secs_f64()
                        ),
                    ),
                    Err(JobError::Cancelled) => self.notify(Level::Info, "export cancelled"),
                    Err(e) => self.notify(Level::Error, format!("export failed: {e}")),
                }
            }
        }
    }

    pub(super) fn job_inputs(&self) -> Option<JobInputs> {
        let d = self.doc.as_ref()?;
        let layers = d
            .layers()
            .into_iter()
            .map(|l| JobLayer {
                id: l.id,
                name: l.name,
                visible: l.visible,
                inputs: caustics::pipeline::Inputs {
                    image: d.image.clone(),
                    image_key: d.image_key,
                    depth_source: d.depth_source.clone(),
                    depth_source_key: d.depth_source_key,
                    mask: l.mask,
                    mask_key: l.mask_gen,
                },
                params: l.params,
            })
            .collect();
        Some(JobInputs {
            layers,
            selected: d.selected_layer(),
        })
    }

    /// Sends the document's state when something the maps depend on changed.
    ///
    /// While a stroke is painted the caustic follows it: the mask is sent again once the
    /// preview of the last one is shown, and at most every [`STROKE_PREVIEW_INTERVAL`], so
    /// the worker always finishes a preview instead of being cancelled at every dab.
    pub fn sync_worker(&mut self) {
        let Some(doc) = &self.doc else { return };
        // The "Background" view asks for the selected layer's reconstruction even while its
        // glass is off.
        let background = self.ui_state.view == ViewMode::Background;
        let key = doc.maps_key() ^ (background as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        if self.sent_maps_key == Some(key) {
            return;
        }
        if doc.stroke_active() {
            let shown = self.preview.generation == self.sent_generation;
            let since = self.stroke_sent_at.map(|t| t.elapsed());
            if !shown {
                // The worker's result asks for the next frame.
                return;
            }
            if let Some(wait) = since.and_then(|s| STROKE_PREVIEW_INTERVAL.checked_sub(s)) {
                self.ctx.request_repaint_after(wait);
                return;
            }
            self.stroke_sent_at = Some(Instant::now());
        } else {
            self.stroke_sent_at = None;
        }
        self.sent_maps_key = Some(key);
        self.sent_generation += 1;
        let inputs = self.job_inputs().expect("document");
        self.worker.submit(Request {
            generation: self.sent_generation,
            inputs,
            preview_factor: None,
            background,
        });
    }

    /// Whether the newest request's result is shown and nothing is computing.
    pub fn is_settled(&self) -> bool {
        self.preview.generation == self.sent_generation && !self.worker.is_busy()
    }

    /// What the GPU's copy of the photo has pasted in, and its key (0: nothing): every
    /// visible layer's glass in the layers' order (the export's base), the selected layer's
    /// rebuilt background in the "Background" view, nothing in the "Original" view or
    /// while `\` shows the original.
    fn patches(&self) -> (Vec<Patch>, u64) {
        let Some(doc) = self.doc.as_ref() else {
            return (Vec::new(), 0);
        };
        let compare = crate::canvas::showing_original(&self.ctx);
        let mut h = DefaultHasher::new();
        let mut patches = Vec::new();
        match self.ui_state.view {
            _ if compare => {}
            ViewMode::Original => {}
            ViewMode::Background => {
                if let Some(b) = &self.preview.background {
                    (1u8, Arc::as_ptr(&b.background) as usize).hash(&mut h);
                    patches.push(Patch::Background {
                        frame: b.frame,
                        factor: b.factor,
                        background: b.background.clone(),
                    });
                }
            }
            _ => {
                for (id, g) in &self.preview.glass {
                    let Some(i) = (0..doc.layer_count()).find(|&i| doc.layer_id(i) == *id) else {
                        continue;
                    };
                    if !doc.layer_visible(i) {
                        continue;
                    }
                    let (mask, mask_gen) = doc.layer_mask(i);
                    (2u8, Arc::as_ptr(&g.glass) as usize, mask_gen).hash(&mut h);
                    patches.push(Patch::Glass {
                        frame: g.frame,
                        factor: g.factor,
                        glass: g.glass.clone(),
                        mask,
                    });
                }
            }
        }
        if patches.is_empty() {
            return (patches, 0);
        }
        (patches, h.finish().max(1))
    }

    /// Uploads what changed to the GPU: a new image, the mask's changed rectangle, new maps.
    pub(super) fn sync_gpu(&mut self) {
        let (Some(rs), Some(doc)) = (self.gpu.as_ref(), self.doc.as_mut()) else {
            return;
        };
        let mut renderer = rs.renderer.write();
        let Some(comp) = renderer.callback_resources.get_mut::<GpuCompositor>() else {
            return;
        };
        let mut reduced = None;
        if comp.image_key != doc.image_key {
            let k = comp.set_image(&rs.device, &rs.queue, &doc.image, doc.image_key);
            if k > 1 {
                reduced = Some(format!(
                    "the image ({}×{}) is larger than this GPU's textures ({} px a side): \
                     the live preview shows it at 1/{k} resolution; export is full resolution",
                    doc.image.width, doc.image.height, comp.max_side
                ));
            }
            self.gpu_maps_uploaded = false;
        }
        let sel = doc.selected_layer();
        let slots = doc.preview_order(GPU_LAYERS);
        for (slot, &i) in slots.iter().enumerate() {
            let l = doc.layer(i);
            if comp.mask_keys[slot] == (l.id, l.mask_gen) {
                continue;
            }
            // The selected layer's strokes upload their rectangle; anything else (another
            // layer in this slot, a fresh texture) the whole mask.
            let rect = if i == sel && comp.mask_keys[slot].0 == l.id {
                doc.take_mask_damage()
            } else {
                None
            };
            comp.update_mask(&rs.queue, slot, &l.mask, rect, (l.id, l.mask_gen));
            self.gpu_maps_uploaded = false;
        }
        if !self.gpu_maps_uploaded {
            for slot in 0..GPU_LAYERS {
                let id = slots.get(slot).map(|&i| doc.layer_id(i));
                let maps = id.and_then(|id| {
                    if id == self.preview.maps_layer {
                        self.preview.maps.clone()
                    } else {
                        self.preview
                            .layers
                            .iter()
                            .find(|(k, _)| *k == id)
                            .map(|(_, m)| m.clone())
                    }
                });
                for i in 0..2 {
                    let m = maps.as_ref().and_then(|m| m.maps[i].clone());
                    comp.set_map(&rs.device, &rs.queue, slot, i, m.as_ref().map(|m| &m.map));
                }
            }
            self.gpu_maps_uploaded = true;
        }
        let (patches, key) = self.patches();
        if comp.patch_key != key {
            let doc = self.doc.as_ref().expect("document");
            comp.set_patches(&rs.queue, &doc.image, &patches, key);
            self.ctx.request_repaint();
        }
        drop(renderer);
        if let Some(text) = reduced {
            self.notify(Level::Info, text);
        }
    }
}
