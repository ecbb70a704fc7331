//! Cancellation and progress for long stages, so the editor's worker can drop stale work
//! and show what is computing.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

pub type ProgressFn = dyn Fn(&str, f32) + Send + Sync;

/// Handed to every long stage. Cheap to clone; the default never cancels and reports nothing.
#[derive(Clone, Default)]
pub struct Control {
    cancel: Option<Arc<AtomicBool>>,
    progress: Option<Arc<ProgressFn>>,
}

impl Control {
    pub fn new(cancel: Option<Arc<AtomicBool>>, progress: Option<Arc<ProgressFn>>) -> Self {
        Control { cancel, progress }
    }

    pub fn with_cancel(cancel: Arc<AtomicBool>) -> Self {
        Control {
            cancel: Some(cancel),
            progress: None,
        }
    }

    pub fn with_progress(mut self, f: Arc<ProgressFn>) -> Self {
        self.progress = Some(f);
        self
    }

    /// `Err(Cancelled)` once the flag is set; stages call this between units of work.
    pub fn check(&self) -> crate::Result<()> {
        match &self.cancel {
            Some(c) if c.load(Ordering::Relaxed) => Err(crate::Error::Cancelled),
            _ => Ok(()),
        }
    }

    /// Reports `fraction` (0..=1) of `stage` done.
    pub fn progress(&self, stage: &str, fraction: f32) {
        if let Some(p) = &self.progress {
            p(stage, fraction.clamp(0.0, 1.0));
        }
    }
}
