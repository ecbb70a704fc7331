//! The draft quad from the shadow (`caustics::shadow::find_shadow`) on the demo and on a
//! 12 MP photograph-sized scene: the target is under 200 ms at 12 MP.

use super::ms;
use caustics::raster::{Image, Plane};
use caustics::shadow::{find_shadow, ShadowParams};
use caustics::Result;
use std::time::Instant;

/// A `width × height` scene: a shaded ball on a textured, unevenly lit floor, its elliptic
/// shadow running up and to the right from its base; and the ball's mask.
fn shadow_scene(width: usize, height: usize) -> (Image, Plane) {
    let (w, h) = (width as f64, height as f64);
    let (cx, cy, r) = (0.45 * w, 0.45 * h, 0.12 * h);
    let (s, c) = 25f64.to_radians().sin_cos();
    let u = [c, -s];
    let (len, across) = (2.5 * r, 1.1 * r);
    let centre = [cx + u[0] * len / 2.0, cy + r + u[1] * len / 2.0];
    let image = Image::from_fn(width, height, |x, y| {
        let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
        let (dx, dy) = ((px - cx) / r, (py - cy) / r);
        if dx * dx + dy * dy < 1.0 {
            let v = (0.1 + 0.5 * (1.0 - dx * dx - dy * dy).sqrt() - 0.2 * dx) as f32;
            return [v, v, v, 1.0];
        }
        let tex = 1.0 + 0.15 * (px * 0.03).sin() * (py * 0.025).cos();
        let light = 0.5 + 0.3 * py / h;
        let (ex, ey) = (px - centre[0], py - centre[1]);
        let (a, b) = (ex * u[0] + ey * u[1], -ex * u[1] + ey * u[0]);
        let dark = if (a / (len / 2.0)).powi(2) + (b / (across / 2.0)).powi(2) < 1.0 {
            0.3
        } else {
            1.0
        };
        let v = tex * light * dark;
        [(0.62 * v) as f32, (0.55 * v) as f32, (0.45 * v) as f32, 1.0]
    });
    let mask = Plane::from_fn(width, height, |x, y| {
        let (dx, dy) = ((x as f64 + 0.5 - cx) / r, (y as f64 + 0.5 - cy) / r);
        (dx * dx + dy * dy < 1.0) as u8 as f32
    });
    (image, mask)
}

/// Best of `reps` runs after one warm-up, and the direction found.
fn time_find(image: &Image, mask: &Plane, reps: usize) -> Result<(f64, String)> {
    let p = ShadowParams::default();
    let found = find_shadow(image, mask, &p)?;
    let what = match &found {
        Ok(e) => format!(
            "direction {:.0}°, confidence {:.2}",
            e.direction_deg, e.confidence
        ),
        Err(why) => why.to_string(),
    };
    let mut best = f64::INFINITY;
    for _ in 0..reps {
        let t = Instant::now();
        let _ = find_shadow(image, mask, &p)?;
        best = best.min(ms(t.elapsed()));
    }
    Ok((best, what))
}

/// The table: the demo, and the synthetic 12 MP scene.
pub(super) fn shadow_table(demo: Option<(&Image, &Plane)>) -> Result<()> {
    println!("\n### Draft quad from the shadow (`find_shadow`, best of 5)\n");
    println!("| image | time (ms) | found |\n|---|---:|---|");
    if let Some((image, mask)) = demo {
        let (t, what) = time_find(image, mask, 5)?;
        println!(
            "| demo {}×{} | {t:.1} | {what} |",
            image.width, image.height
        );
    }
    let (image, mask) = shadow_scene(4000, 3000);
    let (t, what) = time_find(&image, &mask, 5)?;
    println!("| synthetic 4000×3000 (12 MP), target < 200 ms | {t:.1} | {what} (true 25°) |");
    Ok(())
}
