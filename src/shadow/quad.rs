//! The quad over the shadow: a trapezoid along the shadow's direction, edge 4–3 (BL, BR) at
//! the object's base, edge 1–2 (TL, TR) beyond the far end. Its two parallel sides make it
//! convex whatever the widths, so the projection takes it as it is.

use super::cues::{Grid, Object};
use super::direction::Direction;
use super::region::Region;
use crate::projection::Quad;

/// Corners in the grid's cells: TL, TR, BR, BL.
pub fn fit(grid: &Grid, object: &Object, region: &Region, dir: &Direction) -> Quad {
    let w = grid.width;
    let b = object.base;
    let u = dir.u;
    // Across the shadow: the perpendicular pointing to the image's left (x < 0), upwards
    // for a shadow running straight across; the map's left side goes there.
    let mut p = [-u[1], u[0]];
    if p[0] > 1e-9 || (p[0].abs() <= 1e-9 && p[1] > 0.0) {
        p = [-p[0], -p[1]];
    }
    let along = |q: [f64; 2]| (q[0] - b[0]) * u[0] + (q[1] - b[1]) * u[1];
    let across = |q: [f64; 2]| (q[0] - b[0]) * p[0] + (q[1] - b[1]) * p[1];
    // Each cell's four corners, so the quad covers whole cells.
    let corners = |i: usize| {
        let (x, y) = ((i % w) as f64, (i / w) as f64);
        [[x, y], [x + 1.0, y], [x + 1.0, y + 1.0], [x, y + 1.0]]
    };
    let (mut t0, mut t1) = (0.0f64, 0.0f64);
    for (i, _) in region.cells.iter().enumerate().filter(|c| *c.1) {
        for q in corners(i) {
            let t = along(q);
            t0 = t0.min(t);
            t1 = t1.max(t);
        }
    }
    // The far end is at least a tenth of the object's size away, so the quad never
    // collapses onto its base edge.
    t1 = t1.max(t0 + 0.1 * object.size()).max(t0 + 2.0);
    let mid = 0.5 * (t0 + t1);
    // Widths: the visible shadow in each half, and at the base the object's own foot (the
    // shadow hidden behind the object is at least that wide).
    let mut near = [f64::INFINITY, f64::NEG_INFINITY];
    let mut far = [f64::INFINITY, f64::NEG_INFINITY];
    for (i, _) in region.cells.iter().enumerate().filter(|c| *c.1) {
        for q in corners(i) {
            let s = across(q);
            let half = if along(q) <= mid { &mut near } else { &mut far };
            half[0] = half[0].min(s);
            half[1] = half[1].max(s);
        }
    }
    for x in [object.base_span[0], object.base_span[1]] {
        let s = across([x, b[1]]);
        near[0] = near[0].min(s);
        near[1] = near[1].max(s);
    }
    if !far[0].is_finite() {
        far = near;
    }
    // Both ends at least a fifth of the object's size wide, around their middle.
    let min_w = (0.2 * object.size()).max(2.0);
    for e in [&mut near, &mut far] {
        if e[1] - e[0] < min_w {
            let m = 0.5 * (e[0] + e[1]);
            *e = [m - 0.5 * min_w, m + 0.5 * min_w];
        }
    }
    let at = |t: f64, s: f64| [b[0] + t * u[0] + s * p[0], b[1] + t * u[1] + s * p[1]];
    // `p` points to the left: larger `s` is the left corner.
    [
        at(t1, far[1]),
        at(t1, far[0]),
        at(t0, near[0]),
        at(t0, near[1]),
    ]
}
