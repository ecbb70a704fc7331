//! The light's direction in the image from the region's extent, the object's shading as a
//! second cue, the elevation where the shadow's length allows, and the confidence.

use super::cues::{Grid, Object};
use super::region::Region;

/// The direction found, in the grid's cells (x right, y down).
#[derive(Clone, Copy, Debug)]
pub struct Direction {
    /// Unit vector from the base along the shadow, image axes (y down).
    pub u: [f64; 2],
    pub elevation_deg: Option<f64>,
    /// −1 (the object's lit side says the light is where the shadow is) to 1 (the lit side
    /// faces away from the shadow, as it should); 0 when the shading says nothing.
    pub shading_agreement: f64,
}

impl Direction {
    /// Degrees anticlockwise from +x as displayed, in [0, 360).
    pub fn direction_deg(&self) -> f64 {
        (-self.u[1]).atan2(self.u[0]).to_degrees().rem_euclid(360.0)
    }
}

/// Shadows running within this angle of the image's horizontal give the elevation: their
/// length is barely foreshortened by the camera's tilt.
const ELEVATION_MAX_TILT_DEG: f64 = 35.0;

pub fn estimate(grid: &Grid, object: &Object, region: &Region) -> Direction {
    let w = grid.width;
    let b = object.base;
    // Centroid and covariance of the region's cells.
    let (mut n, mut sx, mut sy) = (0.0f64, 0.0, 0.0);
    for (i, _) in region.cells.iter().enumerate().filter(|c| *c.1) {
        n += 1.0;
        sx += (i % w) as f64 + 0.5;
        sy += (i / w) as f64 + 0.5;
    }
    let c = [sx / n, sy / n];
    let (mut cxx, mut cxy, mut cyy) = (0.0f64, 0.0, 0.0);
    for (i, _) in region.cells.iter().enumerate().filter(|c| *c.1) {
        let dx = (i % w) as f64 + 0.5 - c[0];
        let dy = (i / w) as f64 + 0.5 - c[1];
        cxx += dx * dx;
        cxy += dx * dy;
        cyy += dy * dy;
    }
    let (cxx, cxy, cyy) = (cxx / n, cxy / n, cyy / n);
    // From the base to the centroid: where the shadow lies.
    let mut d = [c[0] - b[0], c[1] - b[1]];
    let dn = d[0].hypot(d[1]);
    if dn < 1e-9 {
        d = [0.0, -1.0];
    } else {
        d = [d[0] / dn, d[1] / dn];
    }
    // The principal axis, turned to agree with it; it refines the direction by how
    // elongated the region is (a round blob's axis says nothing).
    let tr = cxx + cyy;
    let disc = ((cxx - cyy).powi(2) / 4.0 + cxy * cxy).sqrt();
    let (l1, l2) = (tr / 2.0 + disc, (tr / 2.0 - disc).max(1e-12));
    let mut e = if cxy.abs() > 1e-12 {
        [l1 - cyy, cxy]
    } else if cxx >= cyy {
        [1.0, 0.0]
    } else {
        [0.0, 1.0]
    };
    let en = e[0].hypot(e[1]);
    e = [e[0] / en, e[1] / en];
    if e[0] * d[0] + e[1] * d[1] < 0.0 {
        e = [-e[0], -e[1]];
    }
    let k = (((l1 / l2).sqrt() - 1.0) / 2.0).clamp(0.0, 1.0);
    let mut u = [d[0] + k * e[0], d[1] + k * e[1]];
    let un = u[0].hypot(u[1]);
    u = if un > 1e-9 { [u[0] / un, u[1] / un] } else { d };

    // Shading: the lit side is where the luminance-weighted centroid leans.
    let [x0, _, x1, _] = object.bbox;
    let lean = (object.lit_centroid[0] - object.centroid[0]) / (x1 - x0 + 1) as f64;
    let shading_agreement = (-lean.signum() * u[0].signum())
        * (lean.abs() / 0.03).min(1.0)
        * (u[0].abs() / 0.3).min(1.0);

    let elevation_deg = (u[1].abs() < ELEVATION_MAX_TILT_DEG.to_radians().sin()).then(|| {
        let mut len = 0.0f64;
        for (i, _) in region.cells.iter().enumerate().filter(|c| *c.1) {
            let q = [(i % w) as f64 + 0.5 - b[0], (i / w) as f64 + 0.5 - b[1]];
            len = len.max(q[0] * u[0] + q[1] * u[1]);
        }
        object.height().atan2(len.max(1.0)).to_degrees()
    });
    Direction {
        u,
        elevation_deg,
        shading_agreement,
    }
}

/// 0 to 1: the region's contrast against the floor, its size against the object's, and the
/// shading's agreement.
pub fn confidence(region: &Region, object: &Object, dir: &Direction) -> f64 {
    let contrast = ((1.0 - region.mean_ratio) / 0.6).clamp(0.0, 1.0);
    let size = (region.area as f64 / (0.15 * object.area as f64)).clamp(0.0, 1.0);
    (contrast * size * (0.8 + 0.2 * dir.shading_agreement)).clamp(0.0, 1.0)
}
