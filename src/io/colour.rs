//! Colour management through `moxcms`: a photo's embedded ICC profile (PNG `iCCP`, JPEG
//! `APP2`, TIFF tag 34675) converts its samples to the working space, **linear sRGB**
//! (Rec. 709 primaries, D65, no transfer curve, unbounded: a Display P3 red outside the sRGB
//! gamut keeps its negative green and blue); an export converts back into the same profile
//! and embeds it ([`ExportColour::Source`]) or writes plain sRGB ([`ExportColour::Srgb`]).
//!
//! A profile that describes sRGB itself (the common `sRGB IEC61966-2.1` of cameras and
//! browsers) takes the exact sRGB tables of [`super::srgb`], as a file without a profile
//! does, so such photos decode bit for bit as before. A profile `moxcms` cannot read or use
//! (broken, CMYK, a gray profile on colour samples) is not applied: the samples are read as
//! sRGB and [`ImageInfo::colour`](super::ImageInfo::colour) says so
//! ([`ColourSource::ProfileIgnored`]); nor is it written on export.

use std::sync::Arc;

use moxcms::{
    ColorProfile, DataColorSpace, Layout, ToneReprCurve, TransformF32Executor, TransformOptions,
};

use super::srgb::srgb_to_linear;

/// The largest embedded ICC profile read from a file, in bytes. Real profiles are a few
/// hundred bytes (matrix/curve) to about a megabyte (large device-link tables); a larger
/// one is refused with a clear error rather than held and parsed.
pub const MAX_ICC_BYTES: usize = 4 << 20;

/// How an 8/16-bit export encodes colour (EXR is always linear sRGB).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum ExportColour {
    /// In the source photo's own profile, embedded in the file (the default: the artist's
    /// pipeline gets back the colour space it gave, and untouched pixels keep their codes);
    /// sRGB without a profile when the photo had none.
    #[default]
    Source,
    /// Converted to sRGB, no profile embedded (for the web and for readers that ignore
    /// profiles); colours outside the sRGB gamut are clipped.
    Srgb,
}

/// What colour interpretation a loaded photo got.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ColourSource {
    /// No profile (or data, or a linear float file): sRGB, the convention for untagged files.
    #[default]
    Untagged,
    /// An embedded profile describing sRGB: decoded with the exact sRGB curve.
    SrgbProfile,
    /// An embedded profile other than sRGB, converted to linear sRGB through it.
    Profile,
    /// An embedded profile that could not be read or used: the samples were taken as sRGB.
    ProfileIgnored,
}

/// A parsed embedded profile and what it means for decoding.
pub(super) enum Embedded {
    /// Describes sRGB: the sRGB tables are exact.
    Srgb,
    /// Any other usable profile (boxed: a profile is large, the other variants small).
    Other(Box<ColorProfile>),
    /// Not readable; the reason.
    Unusable(String),
}

/// Reads an embedded profile's bytes (already bounded by [`MAX_ICC_BYTES`]).
pub(super) fn parse(bytes: &[u8]) -> Embedded {
    match ColorProfile::new_from_slice(bytes) {
        Ok(p) if describes_srgb(&p) => Embedded::Srgb,
        Ok(p) => Embedded::Other(Box::new(p)),
        Err(e) => Embedded::Unusable(e.to_string()),
    }
}

/// Whether `p` is an RGB matrix/curve profile with sRGB's colorants and curve (within what
/// the ICC's s15.16 and 16-bit curve encodings round to).
fn describes_srgb(p: &ColorProfile) -> bool {
    if !is_pure_matrix_shaper(p) {
        return false;
    }
    let (m, s) = (
        p.colorant_matrix(),
        ColorProfile::new_srgb().colorant_matrix(),
    );
    let close =
        m.v.iter()
            .flatten()
            .zip(s.v.iter().flatten())
            .all(|(a, b)| (a - b).abs() < 2e-3);
    let curve_is_srgb = |c: &Option<ToneReprCurve>| {
        c.as_ref()
            .and_then(|c| c.make_linear_evaluator().ok())
            .is_some_and(|e| {
                (0..=64).all(|i| {
                    let x = i as f32 / 64.0;
                    (e.evaluate_value(x) - srgb_to_linear(x)).abs() < 1e-3
                })
            })
    };
    close && curve_is_srgb(&p.red_trc) && curve_is_srgb(&p.green_trc) && curve_is_srgb(&p.blue_trc)
}

/// An RGB profile of colorants and curves only (no A2B/B2A tables, which `moxcms` would
/// prefer to them).
fn is_pure_matrix_shaper(p: &ColorProfile) -> bool {
    p.is_matrix_shaper()
        && p.lut_a_to_b_perceptual.is_none()
        && p.lut_a_to_b_colorimetric.is_none()
        && p.lut_a_to_b_saturation.is_none()
        && p.lut_b_to_a_perceptual.is_none()
        && p.lut_b_to_a_colorimetric.is_none()
        && p.lut_b_to_a_saturation.is_none()
}

fn options() -> TransformOptions {
    TransformOptions {
        // Floats in and out, the curves evaluated as functions where the profile has them:
        // no clamping to [0, 1] of the linear values (out-of-gamut colours survive).
        allow_extended_range_rgb_xyz: true,
        ..TransformOptions::default()
    }
}

/// `base` with its transfer curves replaced by the identity (and no CICP transfer, which
/// would take precedence): the same primaries, in linear light.
fn linear_of(base: ColorProfile) -> ColorProfile {
    let mut p = base;
    p.cicp = None;
    if p.color_space == DataColorSpace::Gray {
        p.gray_trc = Some(ToneReprCurve::Lut(Vec::new()));
    } else {
        p.red_trc = Some(ToneReprCurve::Lut(Vec::new()));
        p.green_trc = Some(ToneReprCurve::Lut(Vec::new()));
        p.blue_trc = Some(ToneReprCurve::Lut(Vec::new()));
    }
    p
}

/// The working space: linear sRGB.
pub(super) fn linear_srgb() -> ColorProfile {
    linear_of(ColorProfile::new_srgb())
}

/// A transform of a file's colour samples (normalised to [0, 1]) to the working space.
pub(super) struct ToLinear {
    xf: Arc<TransformF32Executor>,
    /// Gray samples (one per pixel) to linear gray; else RGB to linear sRGB.
    pub gray: bool,
}

impl ToLinear {
    /// The decoding of samples with `channels` colour channels (1 gray, 3 RGB) through
    /// `profile`; the reason when the profile does not fit them.
    pub fn new(profile: &ColorProfile, colour_channels: usize) -> Result<Self, String> {
        let gray = colour_channels == 1;
        let xf = match (gray, profile.color_space) {
            (true, DataColorSpace::Gray) => profile.create_transform_f32(
                Layout::Gray,
                &linear_of(profile.clone()),
                Layout::Gray,
                options(),
            ),
            (false, DataColorSpace::Rgb) => {
                profile.create_transform_f32(Layout::Rgb, &linear_srgb(), Layout::Rgb, options())
            }
            (_, cs) => {
                return Err(format!(
                    "a {cs:?} profile on {} samples",
                    if gray { "gray" } else { "RGB" }
                ))
            }
        }
        .map_err(|e| e.to_string())?;
        Ok(ToLinear { xf, gray })
    }

    /// Converts one row: `src` and `dst` hold the same number of samples (1 or 3 per pixel).
    pub fn row(&self, src: &[f32], dst: &mut [f32]) {
        if self.xf.transform(src, dst).is_err() {
            // Only a length mismatch fails, which the callers rule out; keep the samples
            // rather than leave zeros.
            dst.copy_from_slice(src);
        }
    }
}

/// A transform from the working space to a file's encoding in an RGB profile: first to the
/// profile's own primaries in linear light (where the export's highlight treatment clips),
/// then through its curves.
pub(super) struct FromLinear {
    /// Linear sRGB to the profile's primaries, linear; `None` for a table (LUT) profile,
    /// which is reached in one step from linear sRGB.
    to_primaries: Option<Arc<TransformF32Executor>>,
    encode: Arc<TransformF32Executor>,
}

impl FromLinear {
    pub fn new(profile: &ColorProfile) -> Result<Self, String> {
        if profile.color_space != DataColorSpace::Rgb {
            return Err(format!(
                "a {:?} profile cannot encode RGB",
                profile.color_space
            ));
        }
        let e = |e: moxcms::CmsError| e.to_string();
        let src = linear_srgb();
        if is_pure_matrix_shaper(profile) {
            let lin = linear_of(profile.clone());
            let to_primaries = src
                .create_transform_f32(Layout::Rgb, &lin, Layout::Rgb, options())
                .map_err(e)?;
            let encode = lin
                .create_transform_f32(Layout::Rgb, profile, Layout::Rgb, options())
                .map_err(e)?;
            Ok(FromLinear {
                to_primaries: Some(to_primaries),
                encode,
            })
        } else {
            let encode = src
                .create_transform_f32(Layout::Rgb, profile, Layout::Rgb, options())
                .map_err(e)?;
            Ok(FromLinear {
                to_primaries: None,
                encode,
            })
        }
    }

    /// Encodes a row of linear sRGB (`buf`, 3 per pixel, in place, `tmp` as long): the
    /// profile's linear values through `h` (the highlight treatment, giving [0, 1]), then
    /// its curves; the results clamped to [0, 1].
    pub fn row(&self, buf: &mut [f32], tmp: &mut [f32], h: impl Fn(f32) -> f32) {
        if let Some(t) = &self.to_primaries {
            if t.transform(buf, tmp).is_ok() {
                buf.copy_from_slice(tmp);
            }
        }
        for v in buf.iter_mut() {
            *v = h(*v);
        }
        if self.encode.transform(buf, tmp).is_ok() {
            buf.copy_from_slice(tmp);
        }
        for v in buf.iter_mut() {
            *v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_profiles_are_recognised_and_others_not() {
        let srgb = ColorProfile::new_srgb().encode().unwrap();
        assert!(matches!(parse(&srgb), Embedded::Srgb));
        for p in [
            ColorProfile::new_display_p3(),
            ColorProfile::new_adobe_rgb(),
        ] {
            assert!(matches!(parse(&p.encode().unwrap()), Embedded::Other(_)));
        }
        assert!(matches!(parse(b"not a profile"), Embedded::Unusable(_)));
    }

    #[test]
    fn out_of_gamut_colour_keeps_its_negative_components_and_comes_back() {
        let p3 = ColorProfile::new_display_p3();
        let to = ToLinear::new(&p3, 3).unwrap();
        let mut lin = [0.0f32; 3];
        to.row(&[1.0, 0.0, 0.0], &mut lin);
        // P3 red in linear sRGB is about (1.2249, −0.0421, −0.0196).
        assert!((lin[0] - 1.2249).abs() < 2e-3, "{lin:?}");
        assert!((lin[1] + 0.0421).abs() < 2e-3, "{lin:?}");
        assert!((lin[2] + 0.0196).abs() < 2e-3, "{lin:?}");
        let from = FromLinear::new(&p3).unwrap();
        let (mut buf, mut tmp) = (lin, [0.0f32; 3]);
        from.row(&mut buf, &mut tmp, |v| v.clamp(0.0, 1.0));
        for (a, b) in buf.iter().zip([1.0, 0.0, 0.0]) {
            assert!((a - b).abs() < 1e-3, "{buf:?}");
        }
    }
}
