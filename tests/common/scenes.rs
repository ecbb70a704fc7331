//! Synthetic inputs for the integration tests (height fields, a photo-like scene, a PRNG)
//! and comparisons; nothing here computes what a test checks. Shared with the command line's
//! tests in `ui/tests/` (`cli_*.rs`, through `#[path]`), so it needs nothing but the engine
//! and std.
#![allow(dead_code)]

use std::f64::consts::PI;

/// A small deterministic PRNG (xorshift64*), so tests need no extra dependency.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u = self.uniform().max(1e-300);
        let v = self.uniform();
        (-2.0 * u.ln()).sqrt() * (2.0 * PI * v).cos()
    }
}

/// An ellipsoidal height field `sqrt(1 − (u/a)² − (v/b)²)` centred at (cx, cy), its `a` axis
/// at `angle_deg` anticlockwise from +x *as displayed* (y down in the raster, so up on screen
/// is −y).
pub fn ellipsoid(w: usize, h: usize, cx: f64, cy: f64, a: f64, b: f64, angle_deg: f64) -> Vec<f64> {
    let (s, c) = angle_deg.to_radians().sin_cos();
    let mut out = vec![0.0; w * h];
    for y in 0..h {
        for x in 0..w {
            let dx = x as f64 + 0.5 - cx;
            let dy_up = -(y as f64 + 0.5 - cy);
            let u = dx * c + dy_up * s;
            let v = -dx * s + dy_up * c;
            let q = 1.0 - (u / a).powi(2) - (v / b).powi(2);
            out[y * w + x] = q.max(0.0).sqrt();
        }
    }
    out
}

/// A photo-like test scene: a shaded ball (radius `r`, centre `(cx, cy)`) with an off-centre
/// highlight and a slight texture, on a warm grey floor with a soft gradient; and its mask
/// (1 inside the disc, 0 outside). Linear RGB.
pub fn ball_scene(
    w: usize,
    h: usize,
    cx: f64,
    cy: f64,
    r: f64,
) -> (caustics::Image, caustics::Plane) {
    let image = caustics::Image::from_fn(w, h, |x, y| {
        let dx = (x as f64 + 0.5 - cx) / r;
        let dy = (y as f64 + 0.5 - cy) / r;
        let rho2 = dx * dx + dy * dy;
        if rho2 < 1.0 {
            let z = (1.0 - rho2).sqrt();
            let hl = (-((dx + 0.35).powi(2) + (dy + 0.3).powi(2)) / 0.05).exp();
            // Texture relative to the centre, so moving the scene moves it too.
            let tex = 0.03 * ((dx * r * 0.9).sin() * (dy * r * 1.3).cos());
            let v = (0.15 + 0.6 * z + 0.5 * hl + tex) as f32;
            [v * 0.9, v, v * 0.8, 1.0]
        } else {
            let g = (0.25 + 0.1 * y as f64 / h as f64) as f32;
            [g * 1.1, g, g * 0.85, 1.0]
        }
    });
    let mask = caustics::Plane::from_fn(w, h, |x, y| {
        let dx = x as f64 + 0.5 - cx;
        let dy = y as f64 + 0.5 - cy;
        ((dx * dx + dy * dy) < r * r) as u8 as f32
    });
    (image, mask)
}

/// Issue 10's abort: an `n` × `n` grey image holding a disc (radius 0.4 n, centred) of
/// constant luminance 0.5 with Gaussian noise of σ = 1e-5, one pixel at 5000 (a specular
/// highlight) and one at 0, on a background of 0.25; and the disc's mask. Linear values, for
/// a float EXR: what a CG render of a plain object with a highlight looks like.
pub fn highlight_disc(n: usize) -> (caustics::Image, caustics::Plane) {
    let c = n as f64 / 2.0;
    let r = 0.4 * n as f64;
    let inside = |x: usize, y: usize| {
        let (dx, dy) = (x as f64 + 0.5 - c, y as f64 + 0.5 - c);
        dx * dx + dy * dy < r * r
    };
    let (hot, cold) = ((n / 2, n / 2), (n / 2 + n / 8, n / 2));
    let mut rng = Rng(0x10);
    let image = caustics::Image::from_fn(n, n, |x, y| {
        let v = if (x, y) == hot {
            5000.0
        } else if (x, y) == cold {
            0.0
        } else if inside(x, y) {
            (0.5 + 1e-5 * rng.normal()) as f32
        } else {
            0.25
        };
        [v, v, v, 1.0]
    });
    let mask = caustics::Plane::from_fn(n, n, |x, y| inside(x, y) as u8 as f32);
    (image, mask)
}

/// Bit-level equality of two images' pixels.
pub fn same_bits(a: &caustics::Image, b: &caustics::Image) -> bool {
    a.width == b.width
        && a.height == b.height
        && a.pixels
            .iter()
            .zip(&b.pixels)
            .all(|(p, q)| p.iter().zip(q).all(|(x, y)| x.to_bits() == y.to_bits()))
}

/// Whether (x, y) lies inside the convex polygon `q` (either winding), with `margin` ≥ 0
/// meaning "at least that far inside" and < 0 "no further than that outside".
pub fn inside_convex(q: &[[f64; 2]; 4], x: f64, y: f64, margin: f64) -> bool {
    let mut sign = 0.0;
    for i in 0..4 {
        let (a, b) = (q[i], q[(i + 1) % 4]);
        let c = (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0]);
        sign += c.signum();
    }
    let s = if sign >= 0.0 { 1.0 } else { -1.0 };
    (0..4).all(|i| {
        let (a, b) = (q[i], q[(i + 1) % 4]);
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        let c = s * ((b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0])) / len;
        c >= margin
    })
}

/// A scene with a known cast shadow (see [`shadow_scene`]).
pub struct ShadowScene {
    pub image: caustics::Image,
    pub mask: caustics::Plane,
    /// The visible shadow: the shadow's ellipse less the ball's pixels.
    pub shadow: Vec<bool>,
    /// The ball's base (lowest point), image pixels.
    pub base: [f64; 2],
}

/// A shaded ball (radius `r`, centre `(cx, cy)`, lit from the side opposite its shadow) on a
/// textured floor (smooth waves of ±`texture` of the albedo over a soft light gradient), and
/// an elliptic cast shadow from the ball's base, `length` px long towards `direction_deg`
/// (anticlockwise from +x as displayed) and `width` px across, in which the floor keeps
/// `darkness` of its light and turns a little bluer (ambient light). Linear RGB.
#[allow(clippy::too_many_arguments)]
pub fn shadow_scene(
    w: usize,
    h: usize,
    cx: f64,
    cy: f64,
    r: f64,
    direction_deg: f64,
    length: f64,
    width: f64,
    darkness: f64,
    texture: f64,
) -> ShadowScene {
    let (s, c) = direction_deg.to_radians().sin_cos();
    let u = [c, -s]; // image axes, y down
    let base = [cx, cy + r];
    let centre = [base[0] + u[0] * length / 2.0, base[1] + u[1] * length / 2.0];
    let in_ball = |x: f64, y: f64| (x - cx).powi(2) + (y - cy).powi(2) < r * r;
    let in_shadow = |x: f64, y: f64| {
        let (dx, dy) = (x - centre[0], y - centre[1]);
        let a = dx * u[0] + dy * u[1];
        let b = -dx * u[1] + dy * u[0];
        (a / (length / 2.0)).powi(2) + (b / (width / 2.0)).powi(2) < 1.0
    };
    let image = caustics::Image::from_fn(w, h, |x, y| {
        let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
        if in_ball(px, py) {
            let (dx, dy) = ((px - cx) / r, (py - cy) / r);
            let z = (1.0 - dx * dx - dy * dy).max(0.0).sqrt();
            // Lambert with the light opposite the shadow, a little above.
            let lit = (-u[0] * dx - u[1] * dy) * 0.7 + z * 0.7;
            let v = (0.08 + 0.6 * lit.max(0.0)) as f32;
            return [v * 0.7, v * 0.8, v, 1.0];
        }
        let tex = 1.0
            + texture
                * ((px * 0.23 + 2.0 * (py * 0.031).sin()).sin() * (py * 0.19).cos()
                    + 0.5 * (px * 0.061 - py * 0.047).sin())
                / 1.5;
        let light = 0.55 + 0.25 * py / h as f64 - 0.1 * px / w as f64;
        let mut rgb = [0.62 * tex * light, 0.55 * tex * light, 0.45 * tex * light];
        if in_shadow(px, py) {
            rgb = [
                rgb[0] * darkness,
                rgb[1] * darkness,
                rgb[2] * darkness * 1.15,
            ];
        }
        [rgb[0] as f32, rgb[1] as f32, rgb[2] as f32, 1.0]
    });
    let mask = caustics::Plane::from_fn(w, h, |x, y| {
        in_ball(x as f64 + 0.5, y as f64 + 0.5) as u8 as f32
    });
    let mut shadow = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
            shadow[y * w + x] = in_shadow(px, py) && !in_ball(px, py);
        }
    }
    ShadowScene {
        image,
        mask,
        shadow,
        base,
    }
}
