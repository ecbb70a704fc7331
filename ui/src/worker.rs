//! The background worker: owns the engine's cached pipelines (one per caustic layer) and
//! runs every FFT and filter off the UI thread.
//!
//! - **Layers**: a request carries every layer; the selected one (being edited) is computed
//!   first and always (hidden or not: its maps are what the panels show), the other
//!   visible layers after it, each through its own pipeline, so a change to one layer
//!   recomputes that layer only.
//! - **Mailbox**: one slot for the latest preview request (a newer one replaces it: requests
//!   coalesce, the queue never grows) and one for an export.
//! - **Cancellation**: submitting a request cancels the running preview job (its inputs
//!   changed); the engine checks the flag between units of work.
//! - **Generations**: every result carries the generation of the request it was computed
//!   for; the app shows a result only if it is for the newest generation it sent.
//! - **Preview, then refine**: a request is computed at a reduced resolution first; when no
//!   newer request came for [`REFINE_DELAY`], the same request is computed at full resolution.
//! - **Glass**: a visible layer whose object is made glass gets its glass after its maps,
//!   on the same pipe (the engine caches the background by photo and mask, so a change of
//!   index, tint or frosting reuses it, and a change of d or α reuses the glass); the
//!   selected layer's rebuilt background also comes when the request asks for it (the
//!   "Background" view).
//! - **Panics**: each job runs under `catch_unwind`; a panic becomes an error result, the
//!   engine's caches are dropped, and the worker goes on.

use caustics::control::Control;
use caustics::edit::EditParams;
use caustics::glass::Background;
use caustics::io::ExportOptions;
use caustics::pipeline::{GlassOutput, Inputs, LayerEdit, LayeredPipeline, MapsOutput, RunStats};
use caustics::raster::{Image, Plane, Rect};
use std::panic::AssertUnwindSafe;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, Sender};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

/// How long the artist must pause before the full-resolution refine starts.
pub const REFINE_DELAY: Duration = Duration::from_millis(300);

/// What the worker runs the edit with; the real one is the engine's [`LayeredPipeline`],
/// tests inject slow, failing or panicking ones.
pub trait Engine: Send + 'static {
    /// The maps of layer `layer` (through that layer's caches).
    fn maps(
        &mut self,
        layer: u64,
        inputs: &Inputs,
        params: &EditParams,
        factor: usize,
        ctl: &Control,
    ) -> caustics::Result<MapsOutput>;
    /// Layer `layer`'s object made glass on the pipe of `maps` (`None`: its glass is off).
    /// Engines without glass (test doubles) keep the default.
    fn glass(
        &mut self,
        _layer: u64,
        _inputs: &Inputs,
        _params: &EditParams,
        _maps: &MapsOutput,
        _stats: &mut RunStats,
        _ctl: &Control,
    ) -> caustics::Result<Option<GlassOutput>> {
        Ok(None)
    }
    /// Layer `layer`'s rebuilt background on the pipe of `maps`, glass on or off.
    fn background(
        &mut self,
        _layer: u64,
        _inputs: &Inputs,
        _maps: &MapsOutput,
        _stats: &mut RunStats,
        _ctl: &Control,
    ) -> caustics::Result<Option<Arc<Background>>> {
        Ok(None)
    }
    /// Every visible layer at full resolution, composited (the export).
    fn render(
        &mut self,
        layers: &[LayerEdit],
        first: u64,
        ctl: &Control,
    ) -> caustics::Result<Image>;
    /// Drops the caches of the layers not in `ids` (deleted layers).
    fn retain(&mut self, _ids: &[u64]) {}
    /// Drops every cache (after a panic left them in an unknown state).
    fn reset(&mut self);
}

impl Engine for LayeredPipeline {
    fn maps(
        &mut self,
        layer: u64,
        inputs: &Inputs,
        params: &EditParams,
        factor: usize,
        ctl: &Control,
    ) -> caustics::Result<MapsOutput> {
        self.pipe(layer).maps(inputs, params, factor, ctl)
    }

    fn glass(
        &mut self,
        layer: u64,
        inputs: &Inputs,
        params: &EditParams,
        maps: &MapsOutput,
        stats: &mut RunStats,
        ctl: &Control,
    ) -> caustics::Result<Option<GlassOutput>> {
        self.pipe(layer).glass(inputs, params, maps, stats, ctl)
    }

    fn background(
        &mut self,
        layer: u64,
        inputs: &Inputs,
        maps: &MapsOutput,
        stats: &mut RunStats,
        ctl: &Control,
    ) -> caustics::Result<Option<Arc<Background>>> {
        self.pipe(layer)
            .background(inputs, maps, stats, ctl)
            .map(Some)
    }

    fn render(
        &mut self,
        layers: &[LayerEdit],
        first: u64,
        ctl: &Control,
    ) -> caustics::Result<Image> {
        Ok(LayeredPipeline::render(self, layers, Some(first), false, ctl)?.image)
    }

    fn retain(&mut self, ids: &[u64]) {
        LayeredPipeline::retain(self, |id| ids.contains(&id));
    }

    fn reset(&mut self) {
        self.clear();
    }
}

/// One layer of a job.
#[derive(Clone)]
pub struct JobLayer {
    pub id: u64,
    pub name: String,
    pub visible: bool,
    /// The document's keys: its image generations, and as `mask_key` the layer's mask
    /// generation, which the worker replaces by the mask's content key (see `MaskKeys`).
    pub inputs: Inputs,
    pub params: EditParams,
}

/// The document state a job is computed for: every layer, and which is selected.
#[derive(Clone)]
pub struct JobInputs {
    pub layers: Vec<JobLayer>,
    pub selected: usize,
}

impl JobInputs {
    /// The selected layer.
    pub fn selected(&self) -> &JobLayer {
        &self.layers[self.selected]
    }
}

/// A preview's maps: the selected layer's, and every visible layer's by id (for the GPU).
#[derive(Clone, Debug)]
pub struct LayersMaps {
    pub selected: Arc<MapsOutput>,
    pub selected_id: u64,
    pub layers: Vec<(u64, Arc<MapsOutput>)>,
    /// Every visible layer's glass, by layer id, in the layers' order (what the GPU pastes
    /// into the photo before it adds the light, as the export does).
    pub glass: Vec<(u64, Arc<GlassOutput>)>,
    /// The selected layer's rebuilt background, when its glass is on or the request asked
    /// for it.
    pub background: Option<Arc<Rebuilt>>,
}

/// A layer's rebuilt background and where it lies: the "Background" view.
#[derive(Clone, Debug)]
pub struct Rebuilt {
    /// The maps' frame (full-resolution pixels); the background's region is this grown by
    /// `background.margin` pipe pixels on every side.
    pub frame: Rect,
    /// The pipe's factor: the background is on its grid.
    pub factor: usize,
    pub background: Arc<Background>,
}

/// A preview request.
#[derive(Clone)]
pub struct Request {
    pub generation: u64,
    pub inputs: JobInputs,
    /// The reduced resolution the preview starts at (the engine may lower it); `None`:
    /// chosen by the worker from the object's size ([`preview_factor_for`]).
    pub preview_factor: Option<usize>,
    /// Also rebuild the selected layer's background when its glass is off (the
    /// "Background" view is shown).
    pub background: bool,
}

/// An export: the full-resolution edit through the engine's exact path, then written out.
#[derive(Clone)]
pub struct ExportJob {
    pub inputs: JobInputs,
    pub path: PathBuf,
    pub options: ExportOptions,
    /// The photo's profile, EXIF and XMP, written with it.
    pub meta: Arc<caustics::io::Metadata>,
}

/// Which kind of job.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JobKind {
    Preview,
    Refine,
    Export,
}

/// A job's result.
pub enum Response {
    Maps {
        generation: u64,
        kind: JobKind,
        result: Result<Arc<LayersMaps>, JobError>,
        elapsed: Duration,
    },
    Export {
        path: PathBuf,
        result: Result<(), JobError>,
        elapsed: Duration,
    },
}

/// Why a job gave no result.
#[derive(Clone, Debug, PartialEq)]
pub enum JobError {
    Cancelled,
    /// Nothing to compute yet (an empty mask): a hint, not a failure.
    Hint(String),
    /// The engine's error, as the message the user reads.
    Failed(String),
    /// The job panicked; the worker survived.
    Panicked(String),
}

impl std::fmt::Display for JobError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            JobError::Cancelled => write!(f, "cancelled"),
            JobError::Hint(m) | JobError::Failed(m) => write!(f, "{m}"),
            JobError::Panicked(m) => write!(
                f,
                "internal error (the computation panicked: {m}); the editor goes on"
            ),
        }
    }
}

/// What the worker is doing, for the status bar.
#[derive(Clone, Debug, Default)]
pub struct Status {
    pub running: Option<JobKind>,
    pub stage: String,
    pub fraction: f32,
    pub started: Option<Instant>,
    /// The last stage computed and its time.
    pub last_stage: Option<(String, Duration)>,
    /// The factor of the job running or last run.
    pub factor: usize,
}

#[derive(Default)]
struct Slots {
    latest: Option<Request>,
    export: Option<ExportJob>,
    /// A preview that finished, waiting for the pause before its refine.
    refine: Option<(Request, Instant)>,
    shutdown: bool,
}

struct Shared {
    slots: Mutex<Slots>,
    cv: Condvar,
    /// Cancel flag of the running preview/refine job.
    running: Mutex<Option<Arc<AtomicBool>>>,
    export_cancel: Mutex<Option<Arc<AtomicBool>>>,
    status: Mutex<Status>,
    /// Requests submitted, jobs started (for tests and diagnostics).
    submitted: AtomicUsize,
    started: AtomicUsize,
    repaint: Box<dyn Fn() + Send + Sync>,
}

/// The handle the app holds. Dropping it stops the thread.
pub struct Worker {
    shared: Arc<Shared>,
    rx: Receiver<Response>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Worker {
    /// Starts the worker thread over the engine's pipeline.
    pub fn spawn(repaint: impl Fn() + Send + Sync + 'static) -> Worker {
        Self::with_engine(Box::new(LayeredPipeline::new()), repaint)
    }

    pub fn with_engine(
        engine: Box<dyn Engine>,
        repaint: impl Fn() + Send + Sync + 'static,
    ) -> Worker {
        let shared = Arc::new(Shared {
            slots: Mutex::new(Slots::default()),
            cv: Condvar::new(),
            running: Mutex::new(None),
            export_cancel: Mutex::new(None),
            status: Mutex::new(Status::default()),
            submitted: AtomicUsize::new(0),
            started: AtomicUsize::new(0),
            repaint: Box::new(repaint),
        });
        let (tx, rx) = std::sync::mpsc::channel();
        let s = shared.clone();
        let thread = std::thread::Builder::new()
            .name("caustics-worker".into())
            .spawn(move || run(s, engine, tx))
            .expect("spawn worker thread");
        Worker {
            shared,
            rx,
            thread: Some(thread),
        }
    }

    /// Replaces any pending request with `req` and cancels the running preview job.
    pub fn submit(&self, req: Request) {
        {
            let mut s = self.shared.slots.lock().unwrap();
            s.latest = Some(req);
            s.refine = None;
        }
        if let Some(c) = self.shared.running.lock().unwrap().as_ref() {
            c.store(true, Ordering::Relaxed);
        }
        self.shared.submitted.fetch_add(1, Ordering::Relaxed);
        self.shared.cv.notify_all();
    }

    /// Queues an export (replacing one not yet started).
    pub fn export(&self, job: ExportJob) {
        self.shared.slots.lock().unwrap().export = Some(job);
        self.shared.cv.notify_all();
    }

    /// Cancels the running or pending export.
    pub fn cancel_export(&self) {
        self.shared.slots.lock().unwrap().export = None;
        if let Some(c) = self.shared.export_cancel.lock().unwrap().as_ref() {
            c.store(true, Ordering::Relaxed);
        }
    }

    /// Results that arrived since the last call.
    pub fn poll(&self) -> Vec<Response> {
        self.rx.try_iter().collect()
    }

    /// Blocks for the next result (tests).
    pub fn recv_timeout(&self, t: Duration) -> Option<Response> {
        self.rx.recv_timeout(t).ok()
    }

    pub fn status(&self) -> Status {
        self.shared.status.lock().unwrap().clone()
    }

    /// Requests waiting in the mailbox: never more than one.
    pub fn pending(&self) -> usize {
        let s = self.shared.slots.lock().unwrap();
        s.latest.is_some() as usize
    }

    /// (requests submitted, jobs started).
    pub fn counters(&self) -> (usize, usize) {
        (
            self.shared.submitted.load(Ordering::Relaxed),
            self.shared.started.load(Ordering::Relaxed),
        )
    }

    pub fn is_busy(&self) -> bool {
        self.shared.status.lock().unwrap().running.is_some() || {
            let s = self.shared.slots.lock().unwrap();
            s.latest.is_some() || s.export.is_some() || s.refine.is_some()
        }
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        self.shared.slots.lock().unwrap().shutdown = true;
        for c in [&self.shared.running, &self.shared.export_cancel] {
            if let Some(c) = c.lock().unwrap().as_ref() {
                c.store(true, Ordering::Relaxed);
            }
        }
        self.shared.cv.notify_all();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

enum Job {
    Maps(Request, JobKind),
    Export(ExportJob),
}

/// The preview factor: the one `caustics bench` chose from its speed/accuracy table (the
/// engine lowers it where the finest filter would not be resolved on a small object).
pub fn preview_factor_for(_mask: &Plane, _params: &EditParams) -> usize {
    caustics::pipeline::DEFAULT_PREVIEW_FACTOR
}

fn next_job(shared: &Shared) -> Option<Job> {
    let mut s = shared.slots.lock().unwrap();
    loop {
        if s.shutdown {
            return None;
        }
        if let Some(e) = s.export.take() {
            return Some(Job::Export(e));
        }
        if let Some(r) = s.latest.take() {
            return Some(Job::Maps(r, JobKind::Preview));
        }
        match &s.refine {
            Some((_, at)) => {
                let wait = REFINE_DELAY.saturating_sub(at.elapsed());
                if wait.is_zero() {
                    let (r, _) = s.refine.take().unwrap();
                    return Some(Job::Maps(r, JobKind::Refine));
                }
                s = shared.cv.wait_timeout(s, wait).unwrap().0;
            }
            None => s = shared.cv.wait(s).unwrap(),
        }
    }
}

fn to_job_error(e: caustics::Error) -> JobError {
    if e.is_cancelled() {
        JobError::Cancelled
    } else if matches!(e, caustics::Error::EmptyMask) {
        JobError::Hint(e.to_string())
    } else {
        JobError::Failed(e.to_string())
    }
}

/// The masks' content keys, hashed here rather than on the UI thread (so an undo back to an
/// earlier mask finds its cached stages); hashed once per mask generation, for the last
/// [`MASK_KEYS`] generations (every layer's current mask fits).
struct MaskKeys {
    /// (generation, content key), most recent last.
    last: Vec<(u64, u64)>,
}

/// How many mask generations [`MaskKeys`] remembers: more than a project has layers.
const MASK_KEYS: usize = 2 * caustics::project::MAX_LAYERS;

impl MaskKeys {
    /// The engine's inputs for a layer: the job's, with the mask's generation replaced by its
    /// content key.
    fn engine_inputs(&mut self, i: &Inputs) -> Inputs {
        let generation = i.mask_key;
        let mask_key = match self.last.iter().position(|(g, _)| *g == generation) {
            Some(n) => {
                let e = self.last.remove(n);
                self.last.push(e);
                e.1
            }
            None => {
                let k = caustics::pipeline::plane_key(&i.mask);
                if self.last.len() >= MASK_KEYS {
                    self.last.remove(0);
                }
                self.last.push((generation, k));
                k
            }
        };
        Inputs {
            mask_key,
            ..i.clone()
        }
    }
}

/// The maps of every layer a preview shows: the selected layer first (its error is the
/// job's), then each other visible layer (an empty mask there is skipped, another error
/// becomes a warning of the selected layer's naming the layer). Each visible layer's glass
/// follows its maps; a glass that fails (a mask over the whole photo leaves nothing to
/// rebuild from) is a warning too: the caustic is still shown.
fn layers_maps(
    engine: &mut dyn Engine,
    keys: &mut MaskKeys,
    job: &JobInputs,
    factor: usize,
    want_background: bool,
    ctl: &Control,
) -> caustics::Result<LayersMaps> {
    let sel = job.selected();
    let sel_inputs = keys.engine_inputs(&sel.inputs);
    let mut selected = engine.maps(sel.id, &sel_inputs, &sel.params, factor, ctl)?;
    let mut stats = std::mem::take(&mut selected.stats);
    let mut notes = Vec::new();
    let mut glass = Vec::new();
    let mut background = None;
    if sel.visible {
        let r = engine.glass(sel.id, &sel_inputs, &sel.params, &selected, &mut stats, ctl);
        if let Some(g) = glass_of(r, &sel.name, &mut notes)? {
            glass.push((job.selected, sel.id, Arc::new(g)));
        }
    }
    if let Some((_, _, g)) = glass.first() {
        background = Some(Rebuilt {
            frame: g.frame,
            factor: g.factor,
            background: g.background.clone(),
        });
    } else if want_background {
        match engine.background(sel.id, &sel_inputs, &selected, &mut stats, ctl) {
            Ok(b) => {
                background = b.map(|b| Rebuilt {
                    frame: selected.geometry.frame,
                    factor: selected.geometry.factor,
                    background: b,
                })
            }
            Err(e) if e.is_cancelled() => return Err(e),
            Err(e) => notes.push(format!("background: {e}")),
        }
    }
    selected.stats = stats;
    let mut layers = Vec::new();
    for (i, l) in job.layers.iter().enumerate() {
        if i == job.selected || !l.visible {
            continue;
        }
        let inputs = keys.engine_inputs(&l.inputs);
        match engine.maps(l.id, &inputs, &l.params, factor, ctl) {
            Ok(mut m) => {
                let mut stats = std::mem::take(&mut m.stats);
                let r = engine.glass(l.id, &inputs, &l.params, &m, &mut stats, ctl);
                if let Some(g) = glass_of(r, &l.name, &mut notes)? {
                    glass.push((i, l.id, Arc::new(g)));
                }
                m.stats = stats;
                layers.push((i, l.id, Arc::new(m)));
            }
            Err(e) if e.is_cancelled() => return Err(e),
            Err(caustics::Error::EmptyMask) => {}
            Err(e) => notes.push(format!("layer {}: {e}", l.name)),
        }
    }
    selected.warnings.extend(notes);
    let selected = Arc::new(selected);
    if sel.visible {
        layers.push((job.selected, sel.id, selected.clone()));
    }
    layers.sort_by_key(|(i, _, _)| *i);
    glass.sort_by_key(|(i, _, _)| *i);
    Ok(LayersMaps {
        selected,
        selected_id: sel.id,
        layers: layers.into_iter().map(|(_, id, m)| (id, m)).collect(),
        glass: glass.into_iter().map(|(_, id, g)| (id, g)).collect(),
        background: background.map(Arc::new),
    })
}

/// What a glass stage gave: the glass, or `None` with a note naming the layer (a
/// cancellation goes up).
fn glass_of(
    r: caustics::Result<Option<GlassOutput>>,
    name: &str,
    notes: &mut Vec<String>,
) -> caustics::Result<Option<GlassOutput>> {
    match r {
        Ok(g) => Ok(g),
        Err(e) if e.is_cancelled() => Err(e),
        Err(e) => {
            notes.push(format!("layer {name}: glass: {e}"));
            Ok(None)
        }
    }
}

fn control(shared: &Arc<Shared>, cancel: Arc<AtomicBool>) -> Control {
    let s = shared.clone();
    let last_emit = Mutex::new(Instant::now());
    let progress = Arc::new(move |stage: &str, f: f32| {
        {
            let mut st = s.status.lock().unwrap();
            if st.stage != stage {
                st.stage = stage.to_string();
            }
            st.fraction = f;
        }
        let mut l = last_emit.lock().unwrap();
        if l.elapsed() > Duration::from_millis(30) {
            *l = Instant::now();
            (s.repaint)();
        }
    });
    Control::new(Some(cancel), Some(progress))
}

fn run(shared: Arc<Shared>, mut engine: Box<dyn Engine>, tx: Sender<Response>) {
    let mut keys = MaskKeys { last: Vec::new() };
    while let Some(job) = next_job(&shared) {
        shared.started.fetch_add(1, Ordering::Relaxed);
        let cancel = Arc::new(AtomicBool::new(false));
        let t0 = Instant::now();
        let kind = match &job {
            Job::Maps(_, k) => *k,
            Job::Export(_) => JobKind::Export,
        };
        match kind {
            JobKind::Export => *shared.export_cancel.lock().unwrap() = Some(cancel.clone()),
            _ => *shared.running.lock().unwrap() = Some(cancel.clone()),
        }
        // A request that arrived between taking this job and publishing its flag.
        if kind != JobKind::Export && shared.slots.lock().unwrap().latest.is_some() {
            cancel.store(true, Ordering::Relaxed);
        }
        {
            let mut st = shared.status.lock().unwrap();
            st.running = Some(kind);
            st.stage = match kind {
                JobKind::Export => "export".into(),
                _ => "preparing".into(),
            };
            st.fraction = 0.0;
            st.started = Some(t0);
        }
        (shared.repaint)();
        let ctl = control(&shared, cancel.clone());
        let response = match job {
            Job::Maps(req, kind) => {
                let factor = match kind {
                    JobKind::Refine => 1,
                    _ => req.preview_factor.unwrap_or_else(|| {
                        let sel = req.inputs.selected();
                        preview_factor_for(&sel.inputs.mask, &sel.params)
                    }),
                };
                shared.status.lock().unwrap().factor = factor;
                let ids: Vec<u64> = req.inputs.layers.iter().map(|l| l.id).collect();
                engine.retain(&ids);
                let r = std::panic::catch_unwind(AssertUnwindSafe(|| {
                    layers_maps(
                        &mut *engine,
                        &mut keys,
                        &req.inputs,
                        factor,
                        req.background,
                        &ctl,
                    )
                }));
                let result = match r {
                    Ok(Ok(m)) => {
                        let st = &mut shared.status.lock().unwrap();
                        if let Some((name, d)) = m.selected.stats.computed.last() {
                            st.last_stage = Some((name.clone(), *d));
                        }
                        st.factor = m.selected.geometry.factor;
                        Ok(Arc::new(m))
                    }
                    Ok(Err(e)) => Err(to_job_error(e)),
                    Err(p) => {
                        engine.reset();
                        keys.last.clear();
                        Err(JobError::Panicked(caustics::error::panic_message(&*p)))
                    }
                };
                // Schedule the refine of a successful preview unless it already was full size.
                if kind == JobKind::Preview {
                    if let Ok(m) = &result {
                        if m.selected.geometry.factor > 1 {
                            let mut s = shared.slots.lock().unwrap();
                            if s.latest.is_none() {
                                s.refine = Some((req.clone(), Instant::now()));
                            }
                        }
                    }
                }
                Response::Maps {
                    generation: req.generation,
                    kind,
                    result,
                    elapsed: t0.elapsed(),
                }
            }
            Job::Export(job) => {
                let r = std::panic::catch_unwind(AssertUnwindSafe(|| -> caustics::Result<()> {
                    let inputs: Vec<Inputs> = job
                        .inputs
                        .layers
                        .iter()
                        .map(|l| keys.engine_inputs(&l.inputs))
                        .collect();
                    let edits: Vec<LayerEdit> = job
                        .inputs
                        .layers
                        .iter()
                        .zip(&inputs)
                        .map(|(l, inputs)| LayerEdit {
                            id: l.id,
                            visible: l.visible,
                            inputs,
                            params: &l.params,
                        })
                        .collect();
                    let image = engine.render(&edits, job.inputs.selected().id, &ctl)?;
                    ctl.check()?;
                    ctl.progress("writing file", 0.0);
                    caustics::io::save_image_with_metadata(
                        &job.path,
                        &image,
                        &job.options,
                        &job.meta,
                    )
                }));
                let result = match r {
                    Ok(r) => r.map_err(to_job_error),
                    Err(p) => {
                        engine.reset();
                        keys.last.clear();
                        Err(JobError::Panicked(caustics::error::panic_message(&*p)))
                    }
                };
                Response::Export {
                    path: job.path,
                    result,
                    elapsed: t0.elapsed(),
                }
            }
        };
        match kind {
            JobKind::Export => *shared.export_cancel.lock().unwrap() = None,
            _ => *shared.running.lock().unwrap() = None,
        }
        {
            let mut st = shared.status.lock().unwrap();
            st.running = None;
            st.stage.clear();
        }
        if tx.send(response).is_err() {
            return;
        }
        (shared.repaint)();
    }
}
