//! The inpainting's tests: what each kind of background looks like rebuilt.

use super::*;

#[test]
fn a_wall_edge_is_rebuilt_at_its_height_though_the_wall_borders_most_of_the_hole() {
    // A vase-like hole standing on the floor against a wall: wall on three sides of
    // most of its height, floor around its foot only. Without the edge's line the wall
    // floods the hole and the edge comes out 3 px too high.
    let (w, h, edge) = (140usize, 120usize, 92usize);
    let mut rgb = vec![[0f32; 3]; w * h];
    let mut role = vec![Role::Known; w * h];
    for y in 0..h {
        for x in 0..w {
            let wood = 0.05 * ((x as f32 * 0.7).sin() + 1.0);
            // A soft edge, 6 px from wall to floor, and little change of brightness.
            let t = ((y as f32 - edge as f32 + 3.0) / 6.0).clamp(0.0, 1.0);
            let (wall, floor) = ([0.6, 0.6, 0.62], [0.7 + wood, 0.55 + wood, 0.3]);
            rgb[y * w + x] = [0, 1, 2].map(|c| wall[c] * (1.0 - t) + floor[c] * t);
            if (50..90).contains(&x) && (15..105).contains(&y) {
                role[y * w + x] = Role::Hole;
            }
        }
    }
    let out = inpaint(w, h, &rgb, &role, &Control::default()).unwrap();
    for x in [55usize, 70, 85] {
        // The first row, down the column, whose blue is nearer the floor's than the wall's.
        let y = (15..105).find(|&y| out[y * w + x][2] < 0.46).unwrap_or(105);
        assert!(
            y.abs_diff(edge) <= 2,
            "column {x}: the edge at row {y}, not {edge}"
        );
    }
}

fn run(
    w: usize,
    h: usize,
    f: impl Fn(usize, usize) -> [f32; 3],
    hole: impl Fn(usize, usize) -> bool,
) -> (Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<Role>) {
    let truth: Vec<[f32; 3]> = (0..w * h).map(|i| f(i % w, i / w)).collect();
    let role: Vec<Role> = (0..w * h)
        .map(|i| {
            if hole(i % w, i / w) {
                Role::Hole
            } else {
                Role::Known
            }
        })
        .collect();
    let input: Vec<[f32; 3]> = truth
        .iter()
        .zip(&role)
        .map(|(v, r)| {
            if *r == Role::Hole {
                [1.0, 0.0, 1.0]
            } else {
                *v
            }
        })
        .collect();
    let out = inpaint(w, h, &input, &role, &Control::default()).unwrap();
    for i in 0..w * h {
        if role[i] != Role::Hole {
            assert_eq!(out[i].map(f32::to_bits), input[i].map(f32::to_bits));
        }
    }
    (truth, out, role)
}

fn disc(cx: f64, cy: f64, r: f64) -> impl Fn(usize, usize) -> bool {
    move |x, y| ((x as f64 - cx).powi(2) + (y as f64 - cy).powi(2)).sqrt() < r
}

fn hole_mae(truth: &[[f32; 3]], out: &[[f32; 3]], role: &[Role]) -> f64 {
    let (mut s, mut n) = (0.0, 0);
    for i in 0..truth.len() {
        if role[i] == Role::Hole {
            s += (0..3)
                .map(|c| (truth[i][c] - out[i][c]).abs() as f64)
                .sum::<f64>()
                / 3.0;
            n += 1;
        }
    }
    s / n as f64
}

#[test]
fn a_constant_background_stays_constant() {
    let (_, out, role) = run(96, 80, |_, _| [0.3, 0.4, 0.5], disc(48.0, 40.0, 20.0));
    for i in 0..out.len() {
        if role[i] == Role::Hole {
            for c in 0..3 {
                assert!(
                    (out[i][c] - [0.3, 0.4, 0.5][c]).abs() < 1e-5,
                    "{:?}",
                    out[i]
                );
            }
        }
    }
}

#[test]
fn stripes_continue_behind_the_hole() {
    // Vertical stripes 6 px wide: the truth is recovered, not a grey smear.
    let stripes = |x: usize, _y: usize| {
        if (x / 6).is_multiple_of(2) {
            [0.8; 3]
        } else {
            [0.1; 3]
        }
    };
    let (truth, out, role) = run(128, 96, stripes, disc(64.0, 48.0, 22.0));
    let mae = hole_mae(&truth, &out, &role);
    // A mean fill would be off by 0.35 everywhere.
    assert!(mae < 0.06, "stripes: hole MAE {mae}");
}

#[test]
fn a_checker_continues_behind_the_hole() {
    let checker = |x: usize, y: usize| {
        if ((x / 8) + (y / 8)).is_multiple_of(2) {
            [0.7, 0.6, 0.5]
        } else {
            [0.2, 0.15, 0.1]
        }
    };
    let (truth, out, role) = run(128, 112, checker, disc(60.0, 52.0, 20.0));
    let mae = hole_mae(&truth, &out, &role);
    assert!(mae < 0.08, "checker: hole MAE {mae}");
}

#[test]
fn a_straight_edge_behind_the_hole_stays_straight() {
    // A wall (dark) over a floor (bright), the edge at y = 40, a disc hole across it.
    let edge = |_x: usize, y: usize| {
        if y < 40 {
            [0.1, 0.1, 0.12]
        } else {
            [0.6, 0.55, 0.5]
        }
    };
    let (w, h) = (120, 90);
    let (_, out, role) = run(w, h, edge, disc(60.0, 42.0, 18.0));
    // In every column through the hole, the edge (where luminance crosses the middle)
    // stays within 1.5 px of y = 40, and no pixel is far from either side's value.
    for x in 43..78 {
        if !(0..h).any(|y| role[y * w + x] == Role::Hole) {
            continue;
        }
        let lum = |y: usize| out[y * w + x][1];
        let cross = (1..h)
            .find(|&y| lum(y) >= 0.325 && lum(y - 1) < 0.325)
            .unwrap();
        assert!(
            (cross as f64 - 40.0).abs() <= 1.5,
            "column {x}: edge at {cross}"
        );
        let mut blurred = 0;
        for y in 0..h {
            let l = lum(y);
            if l > 0.15 && l < 0.5 {
                blurred += 1;
            }
        }
        assert!(blurred <= 2, "column {x}: {blurred} px of smear");
    }
}

#[test]
fn a_hole_touching_the_border_is_filled_and_a_full_hole_is_an_error() {
    let (_, out, role) = run(80, 60, |x, _| [x as f32 / 80.0; 3], |x, _| x < 20);
    assert!(role
        .iter()
        .zip(&out)
        .all(|(r, v)| *r != Role::Hole || v[0].is_finite()));
    let w = 40;
    let rgb = vec![[0.5f32; 3]; w * w];
    let role = vec![Role::Hole; w * w];
    let e = inpaint(w, w, &rgb, &role, &Control::default()).unwrap_err();
    assert!(e.to_string().contains("nothing to rebuild"), "{e}");
    // Outside pixels are neither filled nor sources.
    let mut role = vec![Role::Known; w * w];
    for (i, r) in role.iter_mut().enumerate() {
        if i % w < 5 {
            *r = Role::Outside;
        } else if disc(20.0, 20.0, 6.0)(i % w, i / w) {
            *r = Role::Hole;
        }
    }
    let mut rgb = vec![[0.5f32; 3]; w * w];
    for (i, v) in rgb.iter_mut().enumerate() {
        if i % w < 5 {
            *v = [9.0; 3];
        }
    }
    let out = inpaint(w, w, &rgb, &role, &Control::default()).unwrap();
    for i in 0..w * w {
        if role[i] == Role::Hole {
            assert!((out[i][0] - 0.5).abs() < 1e-5);
        }
    }
}
