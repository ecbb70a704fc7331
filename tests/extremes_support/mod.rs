//! Helpers of the extremes integration tests (`extremes_params`, `extremes_inputs`,
//! `extremes_sizes`): a symmetry map and a render, each run twice (same bits) and checked
//! finite and within its range, and a render's inputs and parameters.
#![allow(dead_code)]
// `base_params` starts from the defaults and changes what it sets.
#![allow(clippy::field_reassign_with_default)]

use crate::common::same_bits;
use caustics::control::Control;
use caustics::edit::EditParams;
use caustics::lens::Mode;
use caustics::pipeline::{Inputs, Pipeline, RenderOutput};
use caustics::projection::Quad;
use caustics::symmetry::{phase_symmetry, FilterParams, Spectrum, SymmetryMap};
use caustics::{Image, Plane};
use std::sync::Arc;

fn bits(p: &Plane) -> Vec<u32> {
    p.data.iter().map(|v| v.to_bits()).collect()
}

/// Runs `phase_symmetry` twice (same bits) and checks S is finite and within [0, 1].
pub fn sym_checked(depth: &Plane, pad: usize, p: &FilterParams, d: u32, theta: f64) -> SymmetryMap {
    let a = phase_symmetry(&Spectrum::new(depth, pad), p, d, theta, &Control::default()).unwrap();
    let b = phase_symmetry(&Spectrum::new(depth, pad), p, d, theta, &Control::default()).unwrap();
    assert_eq!(
        bits(&a.map),
        bits(&b.map),
        "phase_symmetry is not deterministic"
    );
    assert_eq!(a.thresholds, b.thresholds);
    assert!(
        a.map
            .data
            .iter()
            .all(|v| v.is_finite() && (0.0..=1.0).contains(v)),
        "S outside [0, 1] or not finite"
    );
    assert!(a.thresholds.iter().all(|t| t.is_finite() && *t >= 0.0));
    a
}

pub fn inputs(image: Image, mask: Plane) -> Inputs {
    Inputs::new(Arc::new(image), None, Arc::new(mask)).unwrap()
}

/// Renders twice with fresh pipelines (same bits) and checks the output is finite: the
/// maps within [0, 1] in the paper's mode, finite and ≥ 0 (light) in the focused one. The
/// other mode is rendered and checked too, so every extreme meets both looks.
pub fn render_checked(inp: &Inputs, p: &EditParams) -> RenderOutput {
    let check = |p: &EditParams| {
        let a = Pipeline::new().render(inp, p, &Control::default()).unwrap();
        let b = Pipeline::new().render(inp, p, &Control::default()).unwrap();
        assert!(
            same_bits(&a.image, &b.image),
            "render is not deterministic ({:?})",
            p.mode
        );
        assert!(
            a.image.pixels.iter().flatten().all(|v| v.is_finite()),
            "non-finite output ({:?})",
            p.mode
        );
        let range = match p.mode {
            Mode::Paper => 0.0..=1.0,
            Mode::Focused => 0.0..=f32::MAX,
        };
        for m in a.maps.maps.iter().flatten() {
            assert!(m
                .map
                .data
                .iter()
                .all(|v| v.is_finite() && range.contains(v)));
        }
        a
    };
    let mut other = p.clone();
    other.mode = match p.mode {
        Mode::Paper => Mode::Focused,
        Mode::Focused => Mode::Paper,
    };
    check(&other);
    check(p)
}

pub fn base_params(quad: Quad) -> EditParams {
    let mut p = EditParams::default();
    p.theta = Some(25.0);
    p.projection.quad = Some(quad);
    p
}
