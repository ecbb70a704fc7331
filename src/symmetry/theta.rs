//! The θ* search: the d = 1 direction of highest summed symmetry over the object, at whole
//! degrees.

use super::kernel::phase_symmetry;
use super::params::FilterParams;
use super::spectrum::Spectrum;
use crate::control::Control;
use crate::raster::Plane;
use crate::Result;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// How θ* is searched.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ThetaSearch {
    /// Every whole degree 0..179: the paper's search, 180 d = 1 maps.
    Exhaustive,
    /// Every 12° then golden-section refinement to the degree around the two best: about 30
    /// d = 1 maps. The d = 1 angular Gaussian is broad, so the score is smooth in θ.
    #[default]
    CoarseToFine,
}

/// The result of a θ* search.
#[derive(Clone, Debug, PartialEq)]
pub struct ThetaResult {
    pub theta_deg: f64,
    /// Σ over the frame of `weight · S` for the d = 1 map at θ*.
    pub score: f64,
    /// Distinct angles evaluated.
    pub evaluations: usize,
    pub fft_count: usize,
}

/// The score of one candidate: Σ weight · S for d = 1 at `theta_deg`.
pub fn theta_score(
    spec: &Spectrum,
    p: &FilterParams,
    weight: Option<&Plane>,
    theta_deg: f64,
    ctl: &Control,
) -> Result<(f64, usize)> {
    let m = phase_symmetry(spec, p, 1, theta_deg, ctl)?;
    let s = match weight {
        Some(wt) => m
            .map
            .data
            .iter()
            .zip(&wt.data)
            .map(|(&s, &w)| s as f64 * w as f64)
            .sum(),
        None => m.map.sum(),
    };
    Ok((s, m.fft_count))
}

/// Finds θ*, the d = 1 direction of highest summed symmetry over `weight` (the object's
/// mask in frame coordinates; the whole frame when `None`), at whole degrees in [0, 180).
pub fn search_theta(
    spec: &Spectrum,
    p: &FilterParams,
    weight: Option<&Plane>,
    method: ThetaSearch,
    ctl: &Control,
) -> Result<ThetaResult> {
    let mut ffts = 0;
    let (best, score, evaluations) = search_degrees(method, ctl, |deg| {
        let (s, f) = theta_score(spec, p, weight, deg as f64, &Control::default())?;
        ffts += f;
        Ok(s)
    })?;
    Ok(ThetaResult {
        theta_deg: best as f64,
        score,
        evaluations,
        fft_count: ffts,
    })
}

/// The search of `method` for the whole degree in [0, 180) of highest `score` (which sees
/// each angle at most once): the best angle, its score, and how many angles were scored.
fn search_degrees(
    method: ThetaSearch,
    ctl: &Control,
    mut score: impl FnMut(i32) -> Result<f64>,
) -> Result<(i32, f64, usize)> {
    let mut scores: BTreeMap<i32, f64> = BTreeMap::new();
    let mut eval = |deg: i32, scores: &mut BTreeMap<i32, f64>| -> Result<f64> {
        let deg = deg.rem_euclid(180);
        if let Some(&s) = scores.get(&deg) {
            return Ok(s);
        }
        let s = score(deg)?;
        ctl.check()?;
        scores.insert(deg, s);
        Ok(s)
    };
    match method {
        ThetaSearch::Exhaustive => {
            for deg in 0..180 {
                ctl.progress("θ* search", deg as f32 / 180.0);
                eval(deg, &mut scores)?;
            }
        }
        ThetaSearch::CoarseToFine => {
            const STEP: i32 = 12;
            for deg in (0..180).step_by(STEP as usize) {
                ctl.progress("θ* search", deg as f32 / 360.0);
                eval(deg, &mut scores)?;
            }
            let mut coarse: Vec<(i32, f64)> = scores.iter().map(|(&k, &v)| (k, v)).collect();
            coarse.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
            for (i, &(c, _)) in coarse.iter().take(2).enumerate() {
                ctl.progress("θ* search", 0.5 + 0.25 * i as f32);
                // Golden-section on whole degrees over the bracket [c − STEP, c + STEP],
                // down to 4°, whose five angles are all scored: at that width both probes
                // round to lo + 2, and narrowing on them would drop lo + 3 unseen.
                let (mut lo, mut hi) = (c - STEP, c + STEP);
                while hi - lo > 4 {
                    let m1 = lo + ((hi - lo) as f64 * 0.382).round() as i32;
                    let m2 = hi - ((hi - lo) as f64 * 0.382).round() as i32;
                    if eval(m1, &mut scores)? >= eval(m2, &mut scores)? {
                        hi = m2;
                    } else {
                        lo = m1;
                    }
                }
                for deg in lo..=hi {
                    eval(deg, &mut scores)?;
                }
            }
        }
    }
    // Highest score; ties go to the smallest angle so the result is deterministic.
    let (&best, &score) = scores
        .iter()
        .max_by(|a, b| a.1.total_cmp(b.1).then(b.0.cmp(a.0)))
        .expect("at least one angle evaluated");
    ctl.progress("θ* search", 1.0);
    Ok((best, score, scores.len()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A score as a function of the signed difference from its peak, in degrees.
    type Shape = fn(f64) -> f64;

    #[test]
    fn coarse_to_fine_finds_the_exhaustive_best_of_a_unimodal_score() {
        // Scores with one peak, at every whole degree in turn: a tent, a lopsided tent
        // (rising 1 per degree, falling 2: the peak sits off the middle of the brackets that
        // close on it) and the d = 1 map's shape, a cosine of period 180°. The coarse grid
        // brackets the peak, and the golden-section refinement must never lose it.
        let ctl = Control::default();
        let signed = |deg: i32, peak: i32| {
            let x = (deg - peak).rem_euclid(180);
            (if x > 90 { x - 180 } else { x }) as f64
        };
        let shapes: [(&str, Shape); 3] = [
            ("tent", |x| -x.abs()),
            ("lopsided tent", |x| if x > 0.0 { -2.0 * x } else { x }),
            ("cosine", |x| (x * 2.0).to_radians().cos()),
        ];
        for (name, shape) in shapes {
            for peak in 0..180 {
                let score = |deg| Ok(shape(signed(deg, peak)));
                let (exhaustive, _, n) =
                    search_degrees(ThetaSearch::Exhaustive, &ctl, score).unwrap();
                assert_eq!((exhaustive, n), (peak, 180), "{name}");
                let (best, _, evaluations) =
                    search_degrees(ThetaSearch::CoarseToFine, &ctl, score).unwrap();
                assert_eq!(best, peak, "{name} peaking at {peak}°: found {best}°");
                assert!(evaluations < 60, "{name}: {evaluations} angles scored");
            }
        }
    }

    #[test]
    fn every_angle_is_scored_once() {
        let ctl = Control::default();
        for method in [ThetaSearch::Exhaustive, ThetaSearch::CoarseToFine] {
            let mut seen = std::collections::BTreeSet::new();
            let (_, _, evaluations) = search_degrees(method, &ctl, |deg| {
                assert!((0..180).contains(&deg), "{deg}° is outside [0, 180)");
                assert!(seen.insert(deg), "{deg}° scored twice");
                Ok(-((deg - 77) as f64).abs())
            })
            .unwrap();
            assert_eq!(evaluations, seen.len());
        }
    }
}
