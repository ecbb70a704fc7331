//! The edit model: every parameter of an edit besides its images and mask, as the project
//! file stores it, the editor changes it and the [`pipeline`](crate::pipeline) computes it.
//!
//! The stages' own parameters live with their stage ([`DepthParams`], [`FilterParams`],
//! [`ProjectionParams`], [`CompositeParams`]); this module gathers them with what only the
//! whole edit has: θ*, the two maps of eq. 3 and the map's frame. Lengths are fractions of
//! the object's size, so one edit computes the same pattern at every preview factor.

use crate::composite::{self, CompositeParams};
use crate::depth::DepthParams;
use crate::glass::GlassParams;
use crate::lens::{LensParams, Mode};
use crate::projection::ProjectionParams;
use crate::symmetry::{self, FilterParams, ThetaSearch};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// The default smallest wavelength, as a fraction of the object's size. With 4 scales and
/// mult 2.1 the largest is ≈ 0.56 of the object: wavelengths comparable to the object give
/// the focused spot plus rings one expects of glass, while wavelengths fixed in pixels give
/// rings at the silhouette of a large object; 0.04 gave mostly rings at the silhouette on the
/// demo, 0.1 a blur.
pub const DEFAULT_MIN_WAVELENGTH: f64 = 0.06;

/// One symmetry map of eq. 3: on/off, d directions, strength α.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapParams {
    pub enabled: bool,
    /// Number of directions, 1..=20.
    pub d: u32,
    /// Strength α (linear luminance units per unit of S').
    pub alpha: f64,
}

/// One configuration of the paper's Table 1: which maps, with how many directions, the
/// authors used for a kind of object, named by what it looks like.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Preset {
    pub name: &'static str,
    /// The paper's objects made with it.
    pub objects: &'static str,
    /// d of map 1 and, for two maps, of map 2.
    pub d: &'static [u32],
}

/// The seven configurations of the paper's Table 1 (one or two maps and their d). Few
/// directions give broad lobes around a focused core, many give fine rings and ripples.
pub const TABLE_1: [Preset; 7] = [
    Preset {
        name: "Focused core, fine ripples",
        objects: "mill",
        d: &[1, 20],
    },
    Preset {
        name: "Focused core with rings",
        objects: "vase, doll, car",
        d: &[1, 12],
    },
    Preset {
        name: "Focused core, soft petals",
        objects: "phone",
        d: &[1, 4],
    },
    Preset {
        name: "Petals and ripples",
        objects: "skull, vertebrae, dolphin, bull",
        d: &[4, 20],
    },
    Preset {
        name: "Twin lobes",
        objects: "can",
        d: &[2],
    },
    Preset {
        name: "Soft petals",
        objects: "horse, sphere",
        d: &[4],
    },
    Preset {
        name: "Fine ripples",
        objects: "elephant",
        d: &[20],
    },
];

/// Where the map's frame lies around the object and how far the FFT frame is padded.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FrameParams {
    /// The map's frame is the object's bounding box grown by this fraction of the object's
    /// size on every side (the symmetry response extends beyond the silhouette).
    pub margin: f64,
    /// Zero padding around the frame for the FFT, in units of the largest wavelength.
    pub pad: f64,
}

impl Default for FrameParams {
    fn default() -> Self {
        FrameParams {
            margin: 0.15,
            pad: 1.0,
        }
    }
}

/// Everything an edit needs besides the images and the mask.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EditParams {
    pub depth: DepthParams,
    /// `filter.min_wavelength` is a fraction of the object's size here.
    pub filter: FilterParams,
    /// θ* in degrees; `None` searches it (paper 3.2).
    pub theta: Option<f64>,
    pub theta_search: ThetaSearch,
    pub maps: [MapParams; 2],
    pub frame: FrameParams,
    pub projection: ProjectionParams,
    pub composite: CompositeParams,
    /// Which look: the paper's eq. 1 maps, or the light focused through the glass.
    pub mode: Mode,
    /// The focused mode's controls (ignored in the paper mode). `lens.ior` is also the
    /// glass's index: one object, one index.
    pub lens: LensParams,
    /// Make the photographed object glass before the caustic is added (off by default, so a
    /// project from before version 3 renders as it did).
    #[serde(default)]
    pub glass: GlassParams,
}

impl Default for EditParams {
    fn default() -> Self {
        EditParams {
            depth: DepthParams::default(),
            filter: FilterParams {
                min_wavelength: DEFAULT_MIN_WAVELENGTH,
                ..FilterParams::default()
            },
            theta: None,
            theta_search: ThetaSearch::default(),
            maps: [
                MapParams {
                    enabled: true,
                    d: 4,
                    alpha: 0.5,
                },
                MapParams {
                    enabled: false,
                    d: 20,
                    alpha: 0.3,
                },
            ],
            frame: FrameParams::default(),
            projection: ProjectionParams::default(),
            composite: CompositeParams::default(),
            mode: Mode::default(),
            lens: LensParams::default(),
            glass: GlassParams::default(),
        }
    }
}

impl EditParams {
    /// Checks every field; the error names it.
    pub fn validate(&self) -> Result<()> {
        self.depth.validate()?;
        self.filter.validate()?;
        if self.filter.min_wavelength > 1.0 {
            return Err(Error::param(
                "filter.min_wavelength",
                self.filter.min_wavelength,
                "is a fraction of the object's size and must be in (0, 1]",
            ));
        }
        if let Some(t) = self.theta {
            if !t.is_finite() {
                return Err(Error::param(
                    "theta",
                    t,
                    "must be a finite angle in degrees",
                ));
            }
        }
        for (i, m) in self.maps.iter().enumerate() {
            symmetry::validate_d(m.d).map_err(|_| {
                Error::param(
                    ["maps[0].d", "maps[1].d"][i],
                    m.d,
                    "the number of directions must be 1..=20",
                )
            })?;
            composite::validate_alpha(["maps[0].alpha", "maps[1].alpha"][i], m.alpha)?;
        }
        if !(self.frame.margin.is_finite() && (0.0..=2.0).contains(&self.frame.margin)) {
            return Err(Error::param(
                "frame.margin",
                self.frame.margin,
                "must be in [0, 2]",
            ));
        }
        if !(self.frame.pad.is_finite() && (0.0..=10.0).contains(&self.frame.pad)) {
            return Err(Error::param(
                "frame.pad",
                self.frame.pad,
                "must be in [0, 10]",
            ));
        }
        self.projection.validate()?;
        self.composite.validate()?;
        self.lens.validate()?;
        self.glass.validate()?;
        Ok(())
    }

    /// The weight each map's projected plane is composited with. In the paper mode, α as
    /// eq. 3 has it. In the focused mode each map already carries the gathered light, so
    /// the α's only mix the two textures and `lens.strength` sets the amount:
    /// `strength · αᵢ / Σ α` over the enabled maps.
    pub fn composite_alphas(&self) -> [f64; 2] {
        let on = |i: usize| {
            if self.maps[i].enabled {
                self.maps[i].alpha
            } else {
                0.0
            }
        };
        match self.mode {
            Mode::Paper => [on(0), on(1)],
            Mode::Focused => {
                let sum = on(0) + on(1);
                if sum > 0.0 {
                    [
                        self.lens.strength * on(0) / sum,
                        self.lens.strength * on(1) / sum,
                    ]
                } else {
                    [0.0, 0.0]
                }
            }
        }
    }

    /// These parameters with the maps of `preset`: map 1 (and map 2 for two maps) switched
    /// on with the preset's d, map 2 off for one map; α and everything else kept.
    pub fn with_preset(&self, preset: &Preset) -> EditParams {
        let mut p = self.clone();
        for (i, m) in p.maps.iter_mut().enumerate() {
            match preset.d.get(i) {
                Some(&d) => {
                    m.enabled = true;
                    m.d = d;
                }
                None => m.enabled = false,
            }
        }
        p
    }

    /// The maps that are switched on, with their index.
    pub fn enabled_maps(&self) -> impl Iterator<Item = (usize, &MapParams)> {
        self.maps.iter().enumerate().filter(|(_, m)| m.enabled)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_each_bad_field_is_named() {
        EditParams::default().validate().unwrap();
        let named = |change: fn(&mut EditParams), field: &str| {
            let mut p = EditParams::default();
            change(&mut p);
            let msg = p.validate().unwrap_err().to_string();
            assert!(msg.contains(field), "{msg:?} does not name {field}");
        };
        named(|p| p.maps[1].d = 21, "maps[1].d");
        named(|p| p.maps[0].d = 0, "maps[0].d");
        named(|p| p.theta = Some(f64::NAN), "theta");
        named(|p| p.filter.min_wavelength = 1.5, "filter.min_wavelength");
        named(|p| p.frame.margin = -0.1, "frame.margin");
        named(|p| p.frame.pad = 11.0, "frame.pad");
        named(|p| p.glass.frost = 2.0, "glass.frost");
        named(|p| p.glass.tint = Some([0.0; 3]), "glass.tint");
    }

    #[test]
    fn focused_weights_mix_the_maps_and_sum_to_the_strength() {
        let mut p = EditParams {
            mode: Mode::Paper,
            ..EditParams::default()
        };
        p.maps[1].enabled = true;
        assert_eq!(p.composite_alphas(), [0.5, 0.3]);
        p.mode = Mode::Focused;
        p.lens.strength = 0.8;
        let [a, b] = p.composite_alphas();
        assert!((a + b - 0.8).abs() < 1e-12 && (a / b - 0.5 / 0.3).abs() < 1e-12);
        p.maps[1].enabled = false;
        assert_eq!(p.composite_alphas(), [0.8, 0.0]);
    }

    #[test]
    fn the_table_1_presets_are_valid_and_set_only_the_maps() {
        let mut base = EditParams::default();
        base.maps[0].alpha = 0.7;
        base.theta = Some(12.0);
        let mut seen = Vec::new();
        for preset in &TABLE_1 {
            let p = base.with_preset(preset);
            p.validate().unwrap();
            let on: Vec<u32> = p.enabled_maps().map(|(_, m)| m.d).collect();
            assert_eq!(on, preset.d, "{}", preset.name);
            assert_eq!(p.maps[0].alpha, 0.7);
            assert_eq!(p.theta, Some(12.0));
            assert!(
                !seen.contains(&preset.name),
                "two presets named {}",
                preset.name
            );
            seen.push(preset.name);
        }
        // Table 1's configurations, each once.
        let mut ds: Vec<&[u32]> = TABLE_1.iter().map(|p| p.d).collect();
        ds.sort();
        assert_eq!(
            ds,
            [&[1, 4][..], &[1, 12], &[1, 20], &[2], &[4], &[4, 20], &[20]]
        );
    }

    #[test]
    fn enabled_maps_skips_the_switched_off_map() {
        let mut p = EditParams::default();
        assert_eq!(p.enabled_maps().map(|(i, _)| i).collect::<Vec<_>>(), [0]);
        p.maps[1].enabled = true;
        p.maps[0].enabled = false;
        assert_eq!(p.enabled_maps().map(|(i, _)| i).collect::<Vec<_>>(), [1]);
    }
}
