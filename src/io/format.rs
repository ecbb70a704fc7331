//! The file formats, recognised by their signature when reading and named by the extension
//! when writing.

use std::path::Path;

use crate::error::{Error, Result};

/// The file formats read and written.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FileFormat {
    Png,
    Jpeg,
    Tiff,
    Exr,
}

impl FileFormat {
    pub const ALL: [FileFormat; 4] = [
        FileFormat::Png,
        FileFormat::Jpeg,
        FileFormat::Tiff,
        FileFormat::Exr,
    ];

    /// The format named by the path's extension, case-insensitive: `png`, `jpg`/`jpeg`,
    /// `tif`/`tiff`, `exr`. Used to choose the output format; input files are recognised by
    /// their content instead.
    pub fn from_path(path: &Path) -> Result<FileFormat> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase());
        match ext.as_deref() {
            Some("png") => Ok(FileFormat::Png),
            Some("jpg") | Some("jpeg") => Ok(FileFormat::Jpeg),
            Some("tif") | Some("tiff") => Ok(FileFormat::Tiff),
            Some("exr") => Ok(FileFormat::Exr),
            Some(other) => Err(Error::UnsupportedFormat {
                path: path.to_path_buf(),
                reason: format!("unknown extension .{other}: use .png, .jpg, .tif or .exr"),
            }),
            None => Err(Error::UnsupportedFormat {
                path: path.to_path_buf(),
                reason: "no file extension: use .png, .jpg, .tif or .exr".into(),
            }),
        }
    }

    /// The format whose signature starts `bytes`, if any.
    pub fn from_signature(bytes: &[u8]) -> Option<FileFormat> {
        const PNG: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A];
        if bytes.starts_with(&PNG) {
            Some(FileFormat::Png)
        } else if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) {
            Some(FileFormat::Jpeg)
        } else if bytes.starts_with(b"II*\0")
            || bytes.starts_with(b"MM\0*")
            || bytes.starts_with(b"II+\0")
            || bytes.starts_with(b"MM\0+")
        {
            Some(FileFormat::Tiff)
        } else if bytes.starts_with(&[0x76, 0x2F, 0x31, 0x01]) {
            Some(FileFormat::Exr)
        } else {
            None
        }
    }

    /// The usual extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            FileFormat::Png => "png",
            FileFormat::Jpeg => "jpg",
            FileFormat::Tiff => "tif",
            FileFormat::Exr => "exr",
        }
    }

    /// A human name, as used in error messages.
    pub fn name(self) -> &'static str {
        match self {
            FileFormat::Png => "PNG",
            FileFormat::Jpeg => "JPEG",
            FileFormat::Tiff => "TIFF",
            FileFormat::Exr => "OpenEXR",
        }
    }
}
