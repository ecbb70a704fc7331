//! OpenEXR through the `exr` crate: half, float or uint samples read as linear `f32`, the
//! channels chosen by name; written as half or float RGB(A), or as one `Y` channel for
//! planes, PIZ-compressed scan lines.

use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use super::encode_error;
use crate::error::{Error, Result};
use crate::io::atomic::write_atomic;
use crate::io::decode::{decode_error, Raw, Samples};
use crate::io::format::FileFormat;
use crate::io::limits::{check_dimensions, check_plausible};
use crate::raster::{Image, Plane};

fn map_exr_error(path: &Path, err: ::exr::error::Error) -> Error {
    use ::exr::error::Error as E;
    match err {
        E::NotSupported(what) => Error::UnsupportedFormat {
            path: path.to_path_buf(),
            reason: format!("OpenEXR feature not supported: {what}"),
        },
        E::Io(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => decode_error(
            path,
            "OpenEXR",
            "the file is truncated (unexpected end of data)",
        ),
        E::Io(e) if e.kind() == std::io::ErrorKind::InvalidData => {
            decode_error(path, "OpenEXR", e.to_string())
        }
        E::Io(e) => Error::io(path, e),
        other => decode_error(path, "OpenEXR", other.to_string()),
    }
}

/// Interleaved `f32` storage filled by the EXR reader.
struct ExrBuf {
    width: usize,
    channels: usize,
    data: Vec<f32>,
}

impl ExrBuf {
    /// The reader's buffer for `size`: `reserved` when it was reserved beforehand for that
    /// size (the reader's callback cannot return an error), else allocated here.
    fn new(
        size: ::exr::math::Vec2<usize>,
        channels: usize,
        reserved: &std::sync::Mutex<Option<Vec<f32>>>,
    ) -> Self {
        let n = size.width() * size.height() * channels;
        let data = match reserved.lock().map(|mut r| r.take()) {
            Ok(Some(v)) if v.len() == n => v,
            _ => vec![0.0; n],
        };
        ExrBuf {
            width: size.width(),
            channels,
            data,
        }
    }

    #[inline]
    fn set(&mut self, pos: ::exr::math::Vec2<usize>, values: &[f32]) {
        let i = (pos.y() * self.width + pos.x()) * self.channels;
        self.data[i..i + values.len()].copy_from_slice(values);
    }
}

/// Reads the first flat part's chosen channels (see the [module documentation](crate::io))
/// after checking every part's size against the limits and the `file_len` bytes it came in.
/// `layer`: the channels named `LAYER.*` (`LAYER.R`, `.G`, `.B`, `.A` or `LAYER.Y`, else the
/// layer's first channel), the `layer.channel` naming Nuke and Krita use; `None`: the
/// unprefixed channels.
pub(in crate::io) fn decode(
    path: &Path,
    file: File,
    file_len: u64,
    layer: Option<&str>,
) -> Result<Raw> {
    use crate::error::Error;
    use ::exr::prelude::*;

    let meta = ::exr::meta::MetaData::read_from_buffered(BufReader::new(file), false)
        .map_err(|e| map_exr_error(path, e))?;
    for header in meta.headers.iter() {
        let (w, h) = (
            header.layer_size.width() as u64,
            header.layer_size.height() as u64,
        );
        check_dimensions(path, w, h)?;
        check_plausible(path, w, h, file_len)?;
    }
    let header = meta
        .headers
        .iter()
        .find(|h| !h.deep)
        .ok_or_else(|| Error::UnsupportedFormat {
            path: path.to_path_buf(),
            reason: "the OpenEXR file holds only deep data".into(),
        })?;
    let list = &header.channels.list;
    let prefix = layer.map(|l| format!("{l}."));
    let find = |name: &str| {
        list.iter().find(|c| {
            let full = c.name.to_string();
            match &prefix {
                None => full.eq_ignore_ascii_case(name),
                Some(p) => {
                    full.len() == p.len() + name.len()
                        && full.is_char_boundary(p.len())
                        && full[..p.len()].eq_ignore_ascii_case(p)
                        && full[p.len()..].eq_ignore_ascii_case(name)
                }
            }
        })
    };
    let first = || match &prefix {
        None => list.first(),
        Some(p) => list.iter().find(|c| {
            let full = c.name.to_string();
            full.len() > p.len()
                && full.is_char_boundary(p.len())
                && full[..p.len()].eq_ignore_ascii_case(p)
        }),
    };
    let chosen: Vec<&::exr::meta::attribute::ChannelDescription> =
        match (find("R"), find("G"), find("B"), find("Y"), find("A")) {
            (Some(r), Some(g), Some(b), _, a) => [Some(r), Some(g), Some(b), a]
                .into_iter()
                .flatten()
                .collect(),
            (_, _, _, Some(y), a) => [Some(y), a].into_iter().flatten().collect(),
            _ => first().into_iter().collect(),
        };
    if let (Some(l), true) = (layer, chosen.is_empty()) {
        return Err(decode_error(
            path,
            "OpenEXR",
            format!(
                "no layer \"{l}\" (no channel named {l}.*); the layers are: {}",
                layer_names(list)
            ),
        ));
    }
    if chosen.is_empty() {
        return Err(decode_error(path, "OpenEXR", "the file has no channel"));
    }
    if let Some(c) = chosen.iter().find(|c| c.sampling != Vec2(1, 1)) {
        return Err(Error::UnsupportedFormat {
            path: path.to_path_buf(),
            reason: format!(
                "OpenEXR channel {} is subsampled, which is not supported",
                c.name
            ),
        });
    }
    let bits = match chosen[0].sample_type {
        SampleType::F16 => 16,
        SampleType::F32 | SampleType::U32 => 32,
    };
    let names: Vec<Text> = chosen.iter().map(|c| c.name.clone()).collect();
    let n = names.len();
    let (width, height) = (header.layer_size.width(), header.layer_size.height());

    // Reserved fallibly here, where a refusal can still be an error naming the stage.
    let reserved = std::sync::Mutex::new(Some(crate::error::try_vec(
        "decode",
        width.saturating_mul(height).saturating_mul(n),
        0.0f32,
    )?));
    let base = read()
        .no_deep_data()
        .largest_resolution_level()
        .specific_channels();
    let buf: ExrBuf = match n {
        4 => base
            .required(names[0].clone())
            .required(names[1].clone())
            .required(names[2].clone())
            .required(names[3].clone())
            .collect_pixels(
                |size, _| ExrBuf::new(size, 4, &reserved),
                |b: &mut ExrBuf, p, (r, g, bl, a): (f32, f32, f32, f32)| b.set(p, &[r, g, bl, a]),
            )
            .first_valid_layer()
            .all_attributes()
            .from_file(path)
            .map(|img| img.layer_data.channel_data.pixels),
        3 => base
            .required(names[0].clone())
            .required(names[1].clone())
            .required(names[2].clone())
            .collect_pixels(
                |size, _| ExrBuf::new(size, 3, &reserved),
                |b: &mut ExrBuf, p, (r, g, bl): (f32, f32, f32)| b.set(p, &[r, g, bl]),
            )
            .first_valid_layer()
            .all_attributes()
            .from_file(path)
            .map(|img| img.layer_data.channel_data.pixels),
        2 => base
            .required(names[0].clone())
            .required(names[1].clone())
            .collect_pixels(
                |size, _| ExrBuf::new(size, 2, &reserved),
                |b: &mut ExrBuf, p, (y, a): (f32, f32)| b.set(p, &[y, a]),
            )
            .first_valid_layer()
            .all_attributes()
            .from_file(path)
            .map(|img| img.layer_data.channel_data.pixels),
        _ => base
            .required(names[0].clone())
            .collect_pixels(
                |size, _| ExrBuf::new(size, 1, &reserved),
                |b: &mut ExrBuf, p, (y,): (f32,)| b.set(p, &[y]),
            )
            .first_valid_layer()
            .all_attributes()
            .from_file(path)
            .map(|img| img.layer_data.channel_data.pixels),
    }
    .map_err(|e| map_exr_error(path, e))?;
    if buf.data.len() != width * height * n {
        return Err(decode_error(
            path,
            "OpenEXR",
            "the layer read does not match the header's size",
        ));
    }
    Ok(Raw {
        width,
        height,
        channels: n,
        samples: Samples::F32(buf.data),
        format: FileFormat::Exr,
        bits,
        meta: Default::default(),
    })
}

/// The layers of a channel list (the part of each name before its last `.`; `(none)` for
/// unprefixed channels), for an error message.
fn layer_names(list: &[::exr::meta::attribute::ChannelDescription]) -> String {
    let mut names: Vec<String> = list
        .iter()
        .map(|c| {
            let n = c.name.to_string();
            n.rsplit_once('.')
                .map_or_else(|| "(none)".to_string(), |(l, _)| l.to_string())
        })
        .collect();
    names.dedup();
    names.join(", ")
}

fn exr_write_error(path: &Path, err: ::exr::error::Error) -> Error {
    match err {
        ::exr::error::Error::Io(e) => Error::io(path, e),
        other => encode_error(path, FileFormat::Exr, other),
    }
}

#[inline]
fn to_half(v: f32) -> half::f16 {
    // Finite values beyond the half range clamp instead of turning into infinities.
    if v.is_finite() {
        half::f16::from_f32(v.clamp(-65504.0, 65504.0))
    } else {
        half::f16::from_f32(v)
    }
}

/// PIZ (lossless wavelet) on scan lines: on 24 Mpx float RGB about 3× faster to write and 3×
/// smaller than ZIP, and scan lines are read by every OpenEXR reader.
fn exr_encoding() -> ::exr::prelude::Encoding {
    use ::exr::prelude::{Blocks, Compression, Encoding, LineOrder};
    Encoding {
        compression: Compression::PIZ,
        blocks: Blocks::ScanLines,
        line_order: LineOrder::Increasing,
    }
}

/// Writes `image` as RGB, or RGBA when it has alpha, in `f16` (`half_float`) or `f32`.
pub(in crate::io) fn save(path: &Path, image: &Image, half_float: bool) -> Result<()> {
    use ::exr::prelude::{SpecificChannels, Vec2, WritableImage};
    let (w, h) = (image.width, image.height);
    let px = &image.pixels;
    let at = move |p: Vec2<usize>| px[p.y() * w + p.x()];
    let enc = exr_encoding();
    write_atomic(path, |out| {
        let result = match (image.has_alpha, half_float) {
            (true, true) => ::exr::image::Image::from_encoded_channels(
                (w, h),
                enc,
                SpecificChannels::rgba(|p| {
                    let v = at(p);
                    (to_half(v[0]), to_half(v[1]), to_half(v[2]), to_half(v[3]))
                }),
            )
            .write()
            .to_buffered(out),
            (true, false) => ::exr::image::Image::from_encoded_channels(
                (w, h),
                enc,
                SpecificChannels::rgba(|p| {
                    let v = at(p);
                    (v[0], v[1], v[2], v[3])
                }),
            )
            .write()
            .to_buffered(out),
            (false, true) => ::exr::image::Image::from_encoded_channels(
                (w, h),
                enc,
                SpecificChannels::rgb(|p| {
                    let v = at(p);
                    (to_half(v[0]), to_half(v[1]), to_half(v[2]))
                }),
            )
            .write()
            .to_buffered(out),
            (false, false) => ::exr::image::Image::from_encoded_channels(
                (w, h),
                enc,
                SpecificChannels::rgb(|p| {
                    let v = at(p);
                    (v[0], v[1], v[2])
                }),
            )
            .write()
            .to_buffered(out),
        };
        result.map_err(|e| exr_write_error(path, e))
    })
}

/// Writes `plane` as one `Y` channel of `f32`, values as they are.
pub(in crate::io) fn save_plane(path: &Path, plane: &Plane) -> Result<()> {
    use ::exr::prelude::{SpecificChannels, Vec2, WritableImage};
    let (w, h) = (plane.width, plane.height);
    let data = &plane.data;
    write_atomic(path, |out| {
        ::exr::image::Image::from_encoded_channels(
            (w, h),
            exr_encoding(),
            SpecificChannels::build()
                .with_channel("Y")
                .with_pixel_fn(|p: Vec2<usize>| (data[p.y() * w + p.x()],)),
        )
        .write()
        .to_buffered(out)
        .map_err(|e| exr_write_error(path, e))
    })
}

/// Writes named layers into one OpenEXR part, channels named `layer.channel` (sorted, as the
/// format wants): `colour` layers as `NAME.R/G/B` (an empty name: unprefixed `R, G, B`, and
/// `A` when that image has alpha), `planes` as `NAME.Y`. Every raster must have the size
/// `(w, h)`. `f16` samples with `half_float`, `f32` otherwise. Atomic.
pub(in crate::io) fn save_layers(
    path: &Path,
    (w, h): (usize, usize),
    colour: &[(&str, &Image)],
    planes: &[(&str, &Plane)],
    half_float: bool,
) -> Result<()> {
    use crate::error::{Error, Result};
    use ::exr::prelude::{AnyChannel, AnyChannels, FlatSamples, Layer, LayerAttributes};
    use ::exr::prelude::{SmallVec, WritableImage};
    let n = w * h;
    let buffer = |values: &mut dyn Iterator<Item = f32>| -> Result<FlatSamples> {
        let alloc = || Error::Stage {
            stage: "OpenEXR layers",
            reason: format!("cannot allocate a {w}×{h} channel"),
        };
        if half_float {
            let mut v = Vec::new();
            v.try_reserve_exact(n).map_err(|_| alloc())?;
            v.extend(values.map(to_half));
            Ok(FlatSamples::F16(v))
        } else {
            let mut v = Vec::new();
            v.try_reserve_exact(n).map_err(|_| alloc())?;
            v.extend(values);
            Ok(FlatSamples::F32(v))
        }
    };
    let name = |layer: &str, ch: &str| {
        if layer.is_empty() {
            ch.to_string()
        } else {
            format!("{layer}.{ch}")
        }
    };
    let mut channels: Vec<AnyChannel<FlatSamples>> = Vec::new();
    for (layer, image) in colour {
        let chs: &[&str] = if layer.is_empty() && image.has_alpha {
            &["R", "G", "B", "A"]
        } else {
            &["R", "G", "B"]
        };
        for (k, ch) in chs.iter().enumerate() {
            let samples = buffer(&mut image.pixels.iter().map(|p| p[k]))?;
            channels.push(AnyChannel::new(name(layer, ch).as_str(), samples));
        }
    }
    for (layer, plane) in planes {
        let samples = buffer(&mut plane.data.iter().copied())?;
        channels.push(AnyChannel::new(name(layer, "Y").as_str(), samples));
    }
    let image = ::exr::image::Image::from_layer(Layer::new(
        (w, h),
        LayerAttributes::default(),
        exr_encoding(),
        AnyChannels::sort(SmallVec::from_vec(channels)),
    ));
    write_atomic(path, |out| {
        image
            .write()
            .to_buffered(out)
            .map_err(|e| exr_write_error(path, e))
    })
}
