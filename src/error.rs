//! Precise errors: each variant says what failed and where (a file, a parameter, a stage),
//! and [`panic_message`], which turns a caught panic into the text of one.

use std::path::PathBuf;

pub type Result<T, E = Error> = std::result::Result<T, E>;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The file could not be opened, read or written at the OS level.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The file exists but its contents could not be decoded.
    #[error("{}: cannot decode {format} image: {reason}", path.display())]
    Decode {
        path: PathBuf,
        format: &'static str,
        reason: String,
    },
    /// The file's extension or signature names no format we read or write.
    #[error("{}: unsupported format: {reason}", path.display())]
    UnsupportedFormat { path: PathBuf, reason: String },
    /// The header announces more pixels than [`crate::io::MAX_PIXELS`] (decompression bombs).
    #[error("{}: image of {width}×{height} exceeds the limit of {limit} pixels", path.display())]
    TooLarge {
        path: PathBuf,
        width: u64,
        height: u64,
        limit: u64,
    },
    /// Encoding an output file failed; nothing was left at the destination.
    #[error("{}: cannot encode {format}: {reason}", path.display())]
    Encode {
        path: PathBuf,
        format: &'static str,
        reason: String,
    },
    /// A mask, depth source or other companion raster does not match the image.
    #[error("{what} is {got_w}×{got_h} but the image is {want_w}×{want_h}")]
    SizeMismatch {
        what: String,
        got_w: usize,
        got_h: usize,
        want_w: usize,
        want_h: usize,
    },
    /// A parameter is outside its documented range.
    #[error("parameter {name} = {value}: {reason}")]
    Parameter {
        name: &'static str,
        value: String,
        reason: String,
    },
    /// The mask selects no pixel.
    #[error("the mask is empty: paint the object first")]
    EmptyMask,
    /// The four corners do not span a usable quadrilateral.
    #[error("degenerate quad: {0}")]
    DegenerateQuad(String),
    /// A project file could not be understood; `reason` names the field.
    #[error("{}: {reason}", path.display())]
    Project { path: PathBuf, reason: String },
    /// A project written by a newer version of this program.
    #[error("{}: project version {found} is newer than this program understands (up to {supported}); update caustics", path.display())]
    ProjectVersion {
        path: PathBuf,
        found: u32,
        supported: u32,
    },
    /// The job was cancelled because its inputs changed.
    #[error("cancelled")]
    Cancelled,
    /// Anything else from a stage, with the stage named.
    #[error("{stage}: {reason}")]
    Stage { stage: &'static str, reason: String },
    /// The system refused a working buffer (see [`try_vec`]): the stage, and how much it asked.
    #[error("{stage}: out of memory: a working buffer of {} MB could not be allocated; close other programs or use a smaller image", bytes.div_ceil(1 << 20))]
    OutOfMemory { stage: &'static str, bytes: u64 },
}

/// A vector of `len` copies of `value` for stage `stage`, reserved fallibly: where the system
/// refuses the memory this is [`Error::OutOfMemory`] naming the stage, not an abort (an
/// infallible allocation that fails aborts the process, which no `catch_unwind` catches).
/// Every working buffer whose size an image or a parameter controls goes through here or
/// [`try_with_capacity`].
pub fn try_vec<T: Clone>(stage: &'static str, len: usize, value: T) -> Result<Vec<T>> {
    let mut v = try_with_capacity(stage, len)?;
    v.resize(len, value);
    Ok(v)
}

/// `v.resize(len, value)` with any growth reserved fallibly as [`try_vec`] does (for the
/// scratch buffers a stage keeps between calls).
pub fn try_resize<T: Clone>(
    stage: &'static str,
    v: &mut Vec<T>,
    len: usize,
    value: T,
) -> Result<()> {
    if len > v.len() {
        v.try_reserve_exact(len - v.len())
            .map_err(|_| Error::OutOfMemory {
                stage,
                bytes: (len as u64).saturating_mul(std::mem::size_of::<T>() as u64),
            })?;
    }
    v.resize(len, value);
    Ok(())
}

/// An empty vector with room for `cap` elements, reserved fallibly as [`try_vec`] does.
pub fn try_with_capacity<T>(stage: &'static str, cap: usize) -> Result<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(cap).map_err(|_| Error::OutOfMemory {
        stage,
        bytes: (cap as u64).saturating_mul(std::mem::size_of::<T>() as u64),
    })?;
    Ok(v)
}

impl Error {
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    pub fn param(
        name: &'static str,
        value: impl std::fmt::Display,
        reason: impl Into<String>,
    ) -> Self {
        Error::Parameter {
            name,
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    pub fn is_cancelled(&self) -> bool {
        matches!(self, Error::Cancelled)
    }
}

/// The message a panic was raised with, from the payload `catch_unwind` returns: `panic!`
/// with a literal carries a `&str`, with format arguments a `String`; anything else (a
/// `panic_any` value) has no text to show.
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".into()
    }
}

#[cfg(test)]
mod tests {
    use super::{panic_message, try_vec, Error};
    use std::panic::catch_unwind;

    #[test]
    fn panic_message_reads_literal_formatted_and_other_payloads() {
        let caught = |f: fn()| panic_message(&*catch_unwind(f).unwrap_err());
        assert_eq!(caught(|| panic!("a literal")), "a literal");
        assert_eq!(
            caught(|| panic!("formatted {}", 42)),
            "formatted 42",
            "a formatted message is a String payload"
        );
        assert_eq!(caught(|| std::panic::panic_any(7u32)), "unknown panic");
    }

    #[test]
    fn an_impossible_buffer_is_an_error_naming_the_stage() {
        // 2⁶² f64 is past any address space: the reservation fails, nothing aborts.
        let err = try_vec("depth", 1usize << 62, 0.0f64).unwrap_err();
        assert!(
            matches!(err, Error::OutOfMemory { stage: "depth", .. }),
            "{err}"
        );
        let msg = err.to_string();
        assert!(msg.starts_with("depth: out of memory"), "{msg}");
        assert_eq!(try_vec("depth", 3, 1u8).unwrap(), vec![1, 1, 1]);
    }
}
