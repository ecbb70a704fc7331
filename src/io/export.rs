//! Options of [`save_image`](super::save_image): bits, EXR precision, JPEG quality, the
//! treatment of linear values above 1 in 8/16-bit files and their colour encoding.

pub use super::colour::ExportColour;

/// How linear values above 1 are brought into an 8/16-bit (LDR) file.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum Highlights {
    /// Clamp to [0, 1]: values up to 1 are written exactly as they are (the default, so that
    /// untouched pixels of a photo survive a round trip).
    #[default]
    Clip,
    /// A smooth shoulder on each linear channel before sRGB encoding, with knee `k = 0.8`:
    /// `y = x` for `x ≤ k`, `y = k + (1 − k)·(1 − exp(−(x − k)/(1 − k)))` above. Continuous
    /// with slope 1 at the knee, increasing, asymptote 1 (so 1.0 maps to ≈ 0.926, 2.0 to
    /// ≈ 0.9995). Compresses the top of the range instead of flattening it.
    Rolloff,
}

/// The knee of [`Highlights::Rolloff`].
pub const ROLLOFF_KNEE: f32 = 0.8;

impl Highlights {
    /// The treatment applied to one linear channel value (NaN and negatives give 0; the result
    /// is in [0, 1]).
    #[inline]
    pub fn apply(self, x: f32) -> f32 {
        if x.is_nan() || x <= 0.0 {
            return 0.0;
        }
        match self {
            Highlights::Clip => x.min(1.0),
            Highlights::Rolloff => {
                let k = ROLLOFF_KNEE;
                if x <= k {
                    x
                } else {
                    (k + (1.0 - k) * (1.0 - (-(x - k) / (1.0 - k)).exp())).min(1.0)
                }
            }
        }
    }
}

/// Options of [`save_image`](super::save_image).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct ExportOptions {
    /// Bits per sample for PNG and TIFF: `Some(8)` or `Some(16)`; `None` takes the format's
    /// default, PNG 8 and TIFF 16 (writing 16 when the source was 16-bit is the caller's
    /// choice). JPEG is always 8 (`Some(16)` is refused); ignored for EXR (see `exr_half`).
    pub bits: Option<u8>,
    /// EXR samples as `f16` (values beyond ±65504 clamp to it) instead of `f32`.
    pub exr_half: bool,
    /// JPEG quality, 1 to 100.
    pub jpeg_quality: u8,
    /// Treatment of linear values above 1 in LDR formats (applied in the output's own
    /// primaries when it is written in the photo's ICC profile).
    pub highlights: Highlights,
    /// The colour encoding of PNG, JPEG and TIFF: the photo's embedded profile (default) or
    /// sRGB; see [`ExportColour`]. Only [`save_image_with_metadata`] knows a photo's
    /// profile; [`save_image`] always writes sRGB.
    ///
    /// [`save_image_with_metadata`]: super::save_image_with_metadata
    /// [`save_image`]: super::save_image
    pub colour: ExportColour,
}

impl Default for ExportOptions {
    fn default() -> Self {
        ExportOptions {
            bits: None,
            exr_half: false,
            jpeg_quality: 92,
            highlights: Highlights::Clip,
            colour: ExportColour::Source,
        }
    }
}
