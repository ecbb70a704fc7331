//! The sRGB transfer curve (IEC 61966-2-1) and its decoding tables for 8- and 16-bit codes.

use std::sync::OnceLock;

/// The exact sRGB decoding curve (IEC 61966-2-1): encoded value in [0, 1] to linear light.
#[inline]
pub fn srgb_to_linear(v: f32) -> f32 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// The exact sRGB encoding curve: linear light to encoded value (1 → 1; not clamped).
#[inline]
pub fn linear_to_srgb(v: f32) -> f32 {
    if v <= 0.003_130_8 {
        v * 12.92
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

fn srgb_to_linear_f64(v: f64) -> f64 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear value of each 8-bit sRGB code (computed in `f64`, rounded once).
pub fn srgb8_lut() -> &'static [f32; 256] {
    static LUT: OnceLock<[f32; 256]> = OnceLock::new();
    LUT.get_or_init(|| std::array::from_fn(|i| srgb_to_linear_f64(i as f64 / 255.0) as f32))
}

/// Linear value of each 16-bit sRGB code (256 KiB, built on first use).
pub fn srgb16_lut() -> &'static [f32] {
    static LUT: OnceLock<Vec<f32>> = OnceLock::new();
    LUT.get_or_init(|| {
        (0..65536u32)
            .map(|i| srgb_to_linear_f64(i as f64 / 65535.0) as f32)
            .collect()
    })
}
