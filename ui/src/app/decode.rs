//! The slow half of opening, off the UI thread: reading a project and decoding its image,
//! mask and depth source, or an image; and the background thread that runs it.

use crate::settings::FoundRecovery;
use crate::state::Modal;
use caustics::io::FileFormat;
use caustics::project::Project;
use caustics::project::PROJECT_EXTENSION;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, TryRecvError};

/// The decoded files of a project.
pub struct ProjectFiles {
    pub image: caustics::Image,
    pub info: caustics::io::ImageInfo,
    pub meta: caustics::io::Metadata,
    /// Each layer's mask, in the project's order.
    pub masks: Vec<caustics::Result<caustics::Plane>>,
    pub depth: Option<caustics::Result<(caustics::Image, caustics::io::ImageInfo)>>,
}

/// What opening a path found, decoded and ready for the UI thread to install.
// One value per open, moved once: the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
pub enum Decoded {
    Image {
        path: PathBuf,
        image: caustics::Image,
        info: caustics::io::ImageInfo,
        meta: caustics::io::Metadata,
    },
    Project {
        path: PathBuf,
        project: Project,
        files: Box<ProjectFiles>,
    },
    /// A project whose image has moved: the UI offers to locate it.
    MissingImage {
        path: PathBuf,
        project: Box<Project>,
    },
}

/// Reads the project at `path` and decodes its files, or decodes the image at `path`.
pub fn decode_for_open(path: &Path) -> Result<Decoded, String> {
    let is_project = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case(PROJECT_EXTENSION))
        || FileFormat::from_path(path).is_err();
    if is_project {
        let project = Project::load(path).map_err(|e| e.to_string())?;
        if !project.image.exists() {
            return Ok(Decoded::MissingImage {
                path: path.to_path_buf(),
                project: Box::new(project),
            });
        }
        let files = Box::new(decode_project_files(&project)?);
        Ok(Decoded::Project {
            path: path.to_path_buf(),
            project,
            files,
        })
    } else {
        let (image, info, meta) =
            caustics::io::load_image_with_metadata(path).map_err(|e| e.to_string())?;
        Ok(Decoded::Image {
            path: path.to_path_buf(),
            image,
            info,
            meta,
        })
    }
}

/// Decodes the image, masks and depth source `project` names. Only the image must load: a
/// mask or depth source that does not is reported when the project is installed.
pub fn decode_project_files(project: &Project) -> Result<ProjectFiles, String> {
    let (image, info, meta) =
        caustics::io::load_image_with_metadata(&project.image).map_err(|e| e.to_string())?;
    let masks = project
        .layers
        .iter()
        .map(|l| caustics::io::load_mask(&l.mask, Some(image.size())))
        .collect();
    let depth = project
        .depth_source
        .as_deref()
        .map(caustics::io::load_image);
    Ok(ProjectFiles {
        image,
        info,
        meta,
        masks,
        depth,
    })
}

/// Why a file is decoded, so that the decode finishes the right way.
pub enum OpenPurpose {
    /// Menu, drag and drop, recent files, the command line, the demo scene.
    Open,
    /// A crash-recovery copy: installed, then pointed back at the project it came from.
    Recover(FoundRecovery),
    /// The locate prompt's project with its image at a new path; the prompt as it was, to
    /// show again if the new path does not load.
    Locate(Modal),
}

/// A decode running on a background thread, and what to do with its result.
pub struct Opening {
    /// Shown in the status bar.
    pub path: PathBuf,
    pub purpose: OpenPurpose,
    rx: Receiver<Result<Decoded, String>>,
}

impl Opening {
    /// Runs `job` on a new thread, which asks `ctx` for a frame when it is done. A panic in a
    /// decoder becomes an error message.
    pub fn start(
        path: &Path,
        purpose: OpenPurpose,
        ctx: &egui::Context,
        job: impl FnOnce() -> Result<Decoded, String> + Send + 'static,
    ) -> std::io::Result<Opening> {
        let (tx, rx) = std::sync::mpsc::channel();
        let ctx = ctx.clone();
        let shown = path.display().to_string();
        std::thread::Builder::new()
            .name("caustics-open".into())
            .spawn(move || {
                let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(job))
                    .unwrap_or_else(|_| Err(format!("{shown}: the decoder failed")));
                let _ = tx.send(r);
                ctx.request_repaint();
            })?;
        Ok(Opening {
            path: path.to_path_buf(),
            purpose,
            rx,
        })
    }

    /// The result, once the thread is done.
    pub fn result(&self) -> Option<Result<Decoded, String>> {
        match self.rx.try_recv() {
            Ok(r) => Some(r),
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => {
                Some(Err(format!("{}: loading stopped", self.path.display())))
            }
        }
    }
}
