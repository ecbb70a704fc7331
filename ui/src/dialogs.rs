//! File dialogs behind a trait: the native ones (rfd's asynchronous dialogs, through the
//! XDG desktop portal on Linux) in the app; the tests answer from a script of their own.
//! A dialog runs on a helper thread ([`DialogRunner`]), so the window keeps drawing while it
//! is open; its answer is polled each frame.

use caustics::project::PROJECT_EXTENSION;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, Receiver, TryRecvError};
use std::sync::{Arc, Mutex};

/// The dialogs the editor shows. Each call may block until the user answers: the editor
/// makes it on a helper thread ([`DialogRunner`]), never on the UI thread.
pub trait FileDialogs: Send {
    /// An image or a project to open.
    fn open(&mut self) -> Option<PathBuf>;
    /// Where to save the project.
    fn save_project(&mut self, suggested: &Path) -> Option<PathBuf>;
    /// Where to export the composite.
    fn export(&mut self, suggested: &Path) -> Option<PathBuf>;
    /// A replacement for an image a project refers to that no longer exists.
    fn locate(&mut self, missing: &Path) -> Option<PathBuf>;
    /// Why the last dialog could not be shown at all (rather than being cancelled), once.
    fn take_unavailable(&mut self) -> Option<String> {
        None
    }
}

pub const IMAGE_EXTENSIONS: &[&str] = &["png", "jpg", "jpeg", "tif", "tiff", "exr"];

/// Native dialogs.
#[derive(Default)]
pub struct NativeDialogs {
    unavailable: Option<String>,
}

impl NativeDialogs {
    /// Runs an asynchronous rfd dialog to its answer (on the runner's helper thread); one
    /// that comes back empty at once was never shown (on Linux: no XDG desktop portal
    /// answered), which the app reports and replaces by a path field.
    fn run<F>(&mut self, dialog: F) -> Option<PathBuf>
    where
        F: std::future::Future<Output = Option<rfd::FileHandle>>,
    {
        let t = std::time::Instant::now();
        let r = pollster::block_on(dialog).map(|h| h.path().to_path_buf());
        if r.is_none() && t.elapsed() < std::time::Duration::from_millis(250) {
            self.unavailable = Some(
                "No file dialog could be shown (on Linux it needs a running xdg-desktop-portal): \
                 type the path instead, or drop the file on the window."
                    .into(),
            );
        }
        r
    }
}

fn dir_and_name(p: &Path) -> (Option<PathBuf>, String) {
    (
        p.parent().filter(|d| d.is_dir()).map(Path::to_path_buf),
        p.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
    )
}

impl FileDialogs for NativeDialogs {
    fn open(&mut self) -> Option<PathBuf> {
        let mut all: Vec<&str> = IMAGE_EXTENSIONS.to_vec();
        all.push(PROJECT_EXTENSION);
        self.run(
            rfd::AsyncFileDialog::new()
                .set_title("Open an image or a project")
                .add_filter("Images and projects", &all)
                .add_filter("Images", IMAGE_EXTENSIONS)
                .add_filter("Projects", &[PROJECT_EXTENSION])
                .pick_file(),
        )
    }

    fn save_project(&mut self, suggested: &Path) -> Option<PathBuf> {
        let (dir, name) = dir_and_name(suggested);
        let mut d = rfd::AsyncFileDialog::new()
            .set_title("Save the project")
            .add_filter("Project", &[PROJECT_EXTENSION])
            .set_file_name(name);
        if let Some(dir) = dir {
            d = d.set_directory(dir);
        }
        self.run(d.save_file())
    }

    fn export(&mut self, suggested: &Path) -> Option<PathBuf> {
        let (dir, name) = dir_and_name(suggested);
        let mut d = rfd::AsyncFileDialog::new()
            .set_title("Export the composite")
            .add_filter("PNG", &["png"])
            .add_filter("JPEG", &["jpg", "jpeg"])
            .add_filter("TIFF", &["tif", "tiff"])
            .add_filter("OpenEXR", &["exr"])
            .set_file_name(name);
        if let Some(dir) = dir {
            d = d.set_directory(dir);
        }
        self.run(d.save_file())
    }

    fn locate(&mut self, missing: &Path) -> Option<PathBuf> {
        let name = missing
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        self.run(
            rfd::AsyncFileDialog::new()
                .set_title(format!("Locate {name}"))
                .add_filter("Images", IMAGE_EXTENSIONS)
                .pick_file(),
        )
    }

    fn take_unavailable(&mut self) -> Option<String> {
        self.unavailable.take()
    }
}

/// Which dialog to show, with what it suggests.
#[derive(Clone, Debug, PartialEq)]
pub enum DialogKind {
    Open,
    SaveProject(PathBuf),
    Export(PathBuf),
    Locate(PathBuf),
}

/// A dialog's answer: the path picked (`None`: cancelled) and, when no dialog could be
/// shown at all, why; `tag` is what the caller started it for.
#[derive(Debug)]
pub struct DialogAnswer<T> {
    pub tag: T,
    pub path: Option<PathBuf>,
    pub unavailable: Option<String>,
}

/// Runs one dialog at a time on a helper thread and hands its answer back to the frame
/// that polls for it, so the UI thread never waits on a dialog.
pub struct DialogRunner<T> {
    dialogs: Arc<Mutex<Box<dyn FileDialogs>>>,
    pending: Option<(T, Receiver<Answer>)>,
}

/// A dialog's answer: the path picked (`None`: cancelled), and why no dialog could be shown.
type Answer = (Option<PathBuf>, Option<String>);

impl<T> DialogRunner<T> {
    pub fn new(dialogs: Box<dyn FileDialogs>) -> Self {
        DialogRunner {
            dialogs: Arc::new(Mutex::new(dialogs)),
            pending: None,
        }
    }

    /// Whether a dialog is open (its answer not yet polled).
    pub fn is_pending(&self) -> bool {
        self.pending.is_some()
    }

    /// Shows `kind` on a helper thread, `wake` called when it is answered (a repaint, so
    /// the answer is polled at once). Refused (false, nothing shown) while another dialog
    /// is open: there is one answer at a time to wait for.
    pub fn start(
        &mut self,
        kind: DialogKind,
        tag: T,
        wake: impl FnOnce() + Send + 'static,
    ) -> bool {
        if self.pending.is_some() {
            return false;
        }
        let (tx, rx) = mpsc::channel();
        let dialogs = self.dialogs.clone();
        let spawned = std::thread::Builder::new()
            .name("file dialog".into())
            .spawn(move || {
                // A dialog that panicked poisons nothing the next one needs.
                let mut d = dialogs.lock().unwrap_or_else(|e| e.into_inner());
                let path = match &kind {
                    DialogKind::Open => d.open(),
                    DialogKind::SaveProject(s) => d.save_project(s),
                    DialogKind::Export(s) => d.export(s),
                    DialogKind::Locate(m) => d.locate(m),
                };
                let unavailable = d.take_unavailable();
                drop(d);
                let _ = tx.send((path, unavailable));
                wake();
            });
        match spawned {
            Ok(_) => {
                self.pending = Some((tag, rx));
                true
            }
            Err(_) => false,
        }
    }

    /// The open dialog's answer, once it has come (else `None`, at once). A dialog whose
    /// thread died answers as one that could not be shown.
    pub fn poll(&mut self) -> Option<DialogAnswer<T>> {
        let (_, rx) = self.pending.as_ref()?;
        let (path, unavailable) = match rx.try_recv() {
            Ok(answer) => answer,
            Err(TryRecvError::Empty) => return None,
            Err(TryRecvError::Disconnected) => (
                None,
                Some("the file dialog failed: type the path instead".to_string()),
            ),
        };
        let (tag, _) = self.pending.take()?;
        Some(DialogAnswer {
            tag,
            path,
            unavailable,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, Instant};

    /// Answers after a delay, or panics.
    struct Slow(Duration, bool);

    impl FileDialogs for Slow {
        fn open(&mut self) -> Option<PathBuf> {
            std::thread::sleep(self.0);
            assert!(!self.1, "the dialog broke");
            Some(PathBuf::from("picked.png"))
        }
        fn save_project(&mut self, s: &Path) -> Option<PathBuf> {
            Some(s.to_path_buf())
        }
        fn export(&mut self, _: &Path) -> Option<PathBuf> {
            None
        }
        fn locate(&mut self, _: &Path) -> Option<PathBuf> {
            None
        }
    }

    fn wait<T>(r: &mut DialogRunner<T>) -> DialogAnswer<T> {
        let t0 = Instant::now();
        loop {
            if let Some(a) = r.poll() {
                return a;
            }
            assert!(t0.elapsed() < Duration::from_secs(10));
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    #[test]
    fn the_answer_comes_back_later_with_its_tag_one_dialog_at_a_time() {
        let mut r = DialogRunner::new(Box::new(Slow(Duration::from_millis(200), false)));
        let t0 = Instant::now();
        assert!(r.start(DialogKind::Open, 7, || {}));
        assert!(t0.elapsed() < Duration::from_millis(100), "start waited");
        assert!(r.poll().is_none() && r.is_pending());
        assert!(
            !r.start(DialogKind::Open, 8, || {}),
            "a second dialog at once"
        );
        let a = wait(&mut r);
        assert_eq!((a.tag, a.path), (7, Some(PathBuf::from("picked.png"))));
        assert!(!r.is_pending());
        assert!(r.start(DialogKind::SaveProject("x.caustics".into()), 9, || {}));
        let a = wait(&mut r);
        assert_eq!((a.tag, a.path), (9, Some(PathBuf::from("x.caustics"))));
    }

    #[test]
    fn a_dialog_that_panics_answers_unavailable_and_the_next_one_runs() {
        let mut r = DialogRunner::new(Box::new(Slow(Duration::ZERO, true)));
        assert!(r.start(DialogKind::Open, (), || {}));
        let a = wait(&mut r);
        assert!(a.path.is_none() && a.unavailable.is_some());
        assert!(r.start(DialogKind::SaveProject("y".into()), (), || {}));
        assert_eq!(wait(&mut r).path, Some(PathBuf::from("y")));
    }
}
