//! What follows the state at the end of a frame: the worker's requests and results, and
//! the GPU's copy of the image, the mask and the maps.

use super::{EditorApp, STROKE_PREVIEW_INTERVAL};
use crate::gpu::GpuCompositor;
use crate::state::Level;
use crate::worker::{JobError, JobInputs, Request, Response};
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
                        self.preview.maps = Some(m);
                        self.preview.error = None;
                        self.preview.elapsed = Some(elapsed);
                        self.gpu_maps_uploaded = false;
                    }
                    Err(JobError::Cancelled) => {}
                    Err(e) => {
                        self.preview.generation = generation;
                        self.preview.kind = Some(kind);
                        self.preview.maps = None;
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
        Some(JobInputs {
            inputs: caustics::pipeline::Inputs {
                image: d.image.clone(),
                image_key: d.image_key,
                depth_source: d.depth_source.clone(),
                depth_source_key: d.depth_source_key,
                mask: d.mask.clone(),
                mask_key: d.mask_gen,
            },
            params: d.params.clone(),
        })
    }

    /// Sends the document's state when something the maps depend on changed.
    ///
    /// While a stroke is painted the caustic follows it: the mask is sent again once the
    /// preview of the last one is shown, and at most every [`STROKE_PREVIEW_INTERVAL`], so
    /// the worker always finishes a preview instead of being cancelled at every dab.
    pub fn sync_worker(&mut self) {
        let Some(doc) = &self.doc else { return };
        let key = doc.maps_key();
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
        });
    }

    /// Whether the newest request's result is shown and nothing is computing.
    pub fn is_settled(&self) -> bool {
        self.preview.generation == self.sent_generation && !self.worker.is_busy()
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
            comp.mask_gen = 0;
            self.gpu_maps_uploaded = false;
        }
        if comp.mask_gen != doc.mask_gen {
            let damage = doc.take_mask_damage();
            // A fresh texture (after a new image) gets the whole mask.
            let rect = if comp.mask_gen == 0 { None } else { damage };
            comp.update_mask(&rs.queue, &doc.mask, rect, doc.mask_gen);
        }
        if !self.gpu_maps_uploaded {
            for i in 0..2 {
                let m = self.preview.maps.as_ref().and_then(|m| m.maps[i].clone());
                comp.set_map(&rs.device, &rs.queue, i, m.as_ref().map(|m| &m.map));
            }
            self.gpu_maps_uploaded = true;
        }
        drop(renderer);
        if let Some(text) = reduced {
            self.notify(Level::Info, text);
        }
    }
}
