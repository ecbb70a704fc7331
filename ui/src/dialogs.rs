//! File dialogs behind a trait: the native ones (rfd, through the XDG desktop portal on
//! Linux) in the app; the tests answer from a script of their own.

use caustics::project::PROJECT_EXTENSION;
use std::path::{Path, PathBuf};

pub trait FileDialogs {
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
    /// Runs a dialog; one that comes back empty at once was never shown (on Linux: no
    /// XDG desktop portal answered), which the app reports and replaces by a path field.
    fn run(&mut self, f: impl FnOnce() -> Option<PathBuf>) -> Option<PathBuf> {
        let t = std::time::Instant::now();
        let r = f();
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
        self.run(|| {
            rfd::FileDialog::new()
                .set_title("Open an image or a project")
                .add_filter("Images and projects", &all)
                .add_filter("Images", IMAGE_EXTENSIONS)
                .add_filter("Projects", &[PROJECT_EXTENSION])
                .pick_file()
        })
    }

    fn save_project(&mut self, suggested: &Path) -> Option<PathBuf> {
        let (dir, name) = dir_and_name(suggested);
        let mut d = rfd::FileDialog::new()
            .set_title("Save the project")
            .add_filter("Project", &[PROJECT_EXTENSION])
            .set_file_name(name);
        if let Some(dir) = dir {
            d = d.set_directory(dir);
        }
        self.run(|| d.save_file())
    }

    fn export(&mut self, suggested: &Path) -> Option<PathBuf> {
        let (dir, name) = dir_and_name(suggested);
        let mut d = rfd::FileDialog::new()
            .set_title("Export the composite")
            .add_filter("PNG", &["png"])
            .add_filter("JPEG", &["jpg", "jpeg"])
            .add_filter("TIFF", &["tif", "tiff"])
            .add_filter("OpenEXR", &["exr"])
            .set_file_name(name);
        if let Some(dir) = dir {
            d = d.set_directory(dir);
        }
        self.run(|| d.save_file())
    }

    fn locate(&mut self, missing: &Path) -> Option<PathBuf> {
        let name = missing
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        self.run(|| {
            rfd::FileDialog::new()
                .set_title(format!("Locate {name}"))
                .add_filter("Images", IMAGE_EXTENSIONS)
                .pick_file()
        })
    }

    fn take_unavailable(&mut self) -> Option<String> {
        self.unavailable.take()
    }
}
