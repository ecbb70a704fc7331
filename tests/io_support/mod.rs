//! Helpers of the io integration tests (`io_decode`, `io_encode`, `io_atomic`): test images
//! whose values survive a round trip exactly or nearly, and files written by the `image` crate
//! directly, not through the engine.
#![allow(dead_code)]

use caustics::io::{srgb8_lut, FileFormat};
use caustics::{Error, Image};
use std::path::Path;

pub fn dir() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

/// A test image whose colour values are exact 8-bit sRGB codes (so 8-bit round trips are
/// exact), with an alpha ramp.
pub fn coded_image(w: usize, h: usize, alpha: bool) -> Image {
    let lut = srgb8_lut();
    let mut img = Image::from_fn(w, h, |x, y| {
        let c = |k: usize| lut[(x * 37 + y * 91 + k * 53) % 256];
        [c(0), c(1), c(2), ((x * 7 + y * 3) % 256) as f32 / 255.0]
    });
    img.has_alpha = alpha;
    if !alpha {
        for p in &mut img.pixels {
            p[3] = 1.0;
        }
    }
    img
}

pub fn smooth_image(w: usize, h: usize) -> Image {
    Image::from_fn(w, h, |x, y| {
        let u = x as f32 / w as f32;
        let v = y as f32 / h as f32;
        [u * u, v * 0.8, 0.25 + 0.5 * u * v, 1.0]
    })
}

pub fn hdr_image(alpha: bool) -> Image {
    let mut img = Image::from_fn(13, 5, |x, y| [x as f32 * 0.5, -0.25, 5.0, 0.125 * y as f32]);
    img.pixels[0] = [5.0, -0.25, 1e-3, 0.5];
    img.has_alpha = alpha;
    if !alpha {
        for p in &mut img.pixels {
            p[3] = 1.0;
        }
    }
    img
}

pub fn max_diff(a: &Image, b: &Image) -> f32 {
    assert_eq!((a.width, a.height), (b.width, b.height));
    a.pixels
        .iter()
        .zip(&b.pixels)
        .flat_map(|(p, q)| (0..4).map(move |c| (p[c] - q[c]).abs()))
        .fold(0.0, f32::max)
}

pub fn save_raw(path: &Path, buf: &[u8], w: u32, h: u32, colour: image::ExtendedColorType) {
    let fmt = match FileFormat::from_path(path).unwrap() {
        FileFormat::Png => image::ImageFormat::Png,
        FileFormat::Tiff => image::ImageFormat::Tiff,
        FileFormat::Jpeg => image::ImageFormat::Jpeg,
        FileFormat::Exr => unreachable!(),
    };
    image::save_buffer_with_format(path, buf, w, h, colour, fmt).unwrap();
}

pub fn assert_err_names_path(err: &Error, path: &Path) {
    let msg = err.to_string();
    assert!(
        msg.contains(&path.display().to_string()),
        "error message {msg:?} does not name {}",
        path.display()
    );
}
