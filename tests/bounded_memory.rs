//! Memory bounded by the image: a counting global allocator measures each case's peak and
//! refuses (returns null) past a cap. A fallible reservation (`try_reserve`) that is refused
//! becomes an error naming the stage; an infallible one aborts the process
//! (`handle_alloc_error`), so a case passing under the cap means nothing large was
//! allocated infallibly.

// Tests start from the defaults and change what they exercise.
#![allow(clippy::field_reassign_with_default)]

mod common;

use caustics::control::Control;
use caustics::depth::{self, DepthParams};
use caustics::edit::EditParams;
use caustics::pipeline::{self, Inputs, Pipeline};
use caustics::{Image, Plane};
use common::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering::SeqCst};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// Bytes allocated now, the most since the last [`Measure`] began, and the cap.
static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);
static CAP: AtomicUsize = AtomicUsize::new(usize::MAX);

struct Counting;

impl Counting {
    /// Books `size` more bytes, or refuses them past the cap.
    fn book(size: usize) -> bool {
        let now = CURRENT.fetch_add(size, SeqCst).saturating_add(size);
        if now > CAP.load(SeqCst) {
            CURRENT.fetch_sub(size, SeqCst);
            return false;
        }
        PEAK.fetch_max(now, SeqCst);
        true
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if !Self::book(layout.size()) {
            return std::ptr::null_mut();
        }
        let p = System.alloc(layout);
        if p.is_null() {
            CURRENT.fetch_sub(layout.size(), SeqCst);
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if !Self::book(layout.size()) {
            return std::ptr::null_mut();
        }
        let p = System.alloc_zeroed(layout);
        if p.is_null() {
            CURRENT.fetch_sub(layout.size(), SeqCst);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout);
        CURRENT.fetch_sub(layout.size(), SeqCst);
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let old = layout.size();
        if new_size > old && !Self::book(new_size - old) {
            return std::ptr::null_mut();
        }
        let p = System.realloc(ptr, layout, new_size);
        if p.is_null() {
            if new_size > old {
                CURRENT.fetch_sub(new_size - old, SeqCst);
            }
        } else if new_size < old {
            CURRENT.fetch_sub(old - new_size, SeqCst);
        }
        p
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// One case at a time: the counters are the process's.
static SERIAL: Mutex<()> = Mutex::new(());

/// Held for a whole test, so no other test allocates while one measures.
fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

/// A measured case (within a test holding [`serial`]): allocations past `cap` bytes above
/// what was allocated when it began are refused until it ends; [`Measure::peak`] is the most
/// it held above that.
struct Measure {
    base: usize,
}

impl Measure {
    fn begin(cap: usize) -> Measure {
        let base = CURRENT.load(SeqCst);
        PEAK.store(base, SeqCst);
        CAP.store(base.saturating_add(cap), SeqCst);
        Measure { base }
    }

    fn peak(&self) -> usize {
        PEAK.load(SeqCst).saturating_sub(self.base)
    }
}

impl Drop for Measure {
    fn drop(&mut self) {
        CAP.store(usize::MAX, SeqCst);
    }
}

const MB: usize = 1 << 20;

/// Issue 10's case through the engine as `caustics depth` runs it: a uniform disc with one
/// hot pixel asked the bilateral grid for 12.5 TB (compression 0) or 9.5 GB (default
/// compression). Under a 300 MB cap both finish, with a finite depth in [0, 1].
#[test]
fn a_uniform_object_with_one_highlight_recovers_depth_in_bounded_memory() {
    let _serial = serial();
    let (image, mask) = highlight_disc(1200);
    let params = EditParams::default();
    let geom = pipeline::frame_geometry(&mask, &params, 1).unwrap();
    let lum = image.luminance_in(geom.frame);
    let m = mask.crop(geom.frame);
    for compression in [0.0, DepthParams::default().compression] {
        let p = DepthParams {
            compression,
            ..DepthParams::default()
        };
        let measure = Measure::begin(300 * MB);
        let t = Instant::now();
        let d = depth::recover_depth(&lum, &m, geom.object_size, 1.0, &p).unwrap();
        let (peak, secs) = (measure.peak(), t.elapsed().as_secs_f64());
        drop(measure);
        eprintln!(
            "compression {compression}: {}×{} frame, depth in {secs:.3} s, peak {:.1} MB",
            lum.width,
            lum.height,
            peak as f64 / MB as f64
        );
        assert!(peak < 300 * MB, "peak {peak} bytes");
        assert!(d
            .data
            .iter()
            .all(|v| v.is_finite() && (0.0..=1.0).contains(v)));
        // The hot pixel is the nearest point, and alone: the reshape still spreads the rest
        // (its noise, after filtering) over the depth range instead of flattening it.
        let (hx, hy) = ((600 - geom.frame.x) as usize, (600 - geom.frame.y) as usize);
        let nearest = d.max();
        assert_eq!(
            d.get(hx, hy),
            nearest,
            "the highlight is not the nearest point"
        );
        let inside = m.data.iter().filter(|&&v| v > 0.0).count();
        let near = d.data.iter().filter(|&&v| v >= 0.99 * nearest).count();
        assert!(
            near < inside / 20,
            "{near} of {inside} pixels at the nearest depth"
        );
    }
}

/// Clamping the outliers onto the grid's range axis leaves every other pixel's filtered
/// value where it was: against the direct filter (the definition), the grid on a small disc
/// with the hot and the cold pixel errs on the other pixels no more than on the same disc
/// without them (the grid's own approximation).
#[test]
fn the_grid_with_outliers_agrees_with_the_direct_filter_elsewhere() {
    let _serial = serial();
    let (image, mask) = highlight_disc(100);
    let with = image.luminance_in(caustics::Rect::new(0, 0, 100, 100));
    let outlier = |v: f32| !(0.0..1.0).contains(&v) || v == 0.0;
    let without = caustics::Plane {
        data: with
            .data
            .iter()
            .map(|&v| if outlier(v) { 0.5 } else { v })
            .collect(),
        ..with.clone()
    };
    let mut v: Vec<f32> = (0..with.data.len())
        .filter(|&i| mask.data[i] > 0.0)
        .map(|i| with.data[i])
        .collect();
    v.sort_by(f32::total_cmp);
    let spread = (v[v.len() * 98 / 100] - v[v.len() * 2 / 100]) as f64;
    let sigma_r = 0.25 * spread;
    let worst = |l: &caustics::Plane| {
        let direct = depth::bilateral_direct(l, &mask, 4.0, sigma_r).unwrap();
        let grid = depth::bilateral_grid(l, &mask, 4.0, sigma_r).unwrap();
        (0..l.data.len())
            .filter(|&i| mask.data[i] > 0.0 && !outlier(with.data[i]))
            .map(|i| (grid.data[i] as f64 - direct.data[i] as f64).abs())
            .fold(0.0, f64::max)
    };
    let (w_with, w_without) = (worst(&with), worst(&without));
    eprintln!("worst |grid − direct|: {w_with:.3e} with the outliers, {w_without:.3e} without");
    assert!(
        w_with <= 1.05 * w_without + 1e-3 * spread,
        "{w_with:.3e} with the outliers, {w_without:.3e} without, spread {spread:.3e}"
    );
}

/// The grid's bound holds for the case itself: the cells a grid of this frame may hold.
#[test]
fn the_bilateral_grid_is_bounded_by_the_frame_not_the_values() {
    let _serial = serial();
    let (image, mask) = highlight_disc(300);
    let lum = image.luminance_in(caustics::Rect::new(0, 0, 300, 300));
    // Values 1e-30 .. 1e30 with a range σ of 1e-12: σr-sized cells would be 10⁴² of them.
    let wild = caustics::Plane::from_fn(300, 300, |x, y| {
        if (x + y) % 2 == 0 {
            1e30
        } else {
            lum.get(x, y) * 1e-30
        }
    });
    let bound = 16 * depth::max_grid_cells(300, 300) + 8 * 300 * 300 * 4;
    let measure = Measure::begin(bound);
    let out = depth::bilateral_grid(&wild, &mask, 10.0, 1e-12).unwrap();
    let peak = measure.peak();
    drop(measure);
    assert!(peak <= bound, "peak {peak} > {bound}");
    assert!(out.data.iter().all(|v| v.is_finite()));
    // The output stays within the input's range, inside the mask.
    for i in 0..out.data.len() {
        if mask.data[i] > 0.0 {
            assert!((0.0..=1e30).contains(&out.data[i]), "{}", out.data[i]);
        }
    }
}

/// A padding the FFT frame's bound refuses is refused before any frame-sized plane is cut:
/// under a cap of 4 MB, far below the 2080² frame's 35 MB of prepare planes, the render of a
/// 2000² object with the largest padding fails naming `pad`, not out of memory.
#[test]
fn an_absurd_padding_is_refused_before_the_frame_is_cut() {
    let _serial = serial();
    let (image, mask) = highlight_disc(2000);
    let inputs = Inputs::new(Arc::new(image), None, Arc::new(mask)).unwrap();
    let mut p = EditParams::default();
    p.theta = Some(30.0);
    p.filter.min_wavelength = 1.0;
    p.frame.pad = 10.0;
    p.projection.quad = Some([[0.0, 0.0], [100.0, 0.0], [100.0, 100.0], [0.0, 100.0]]);
    let measure = Measure::begin(4 * MB);
    let result = Pipeline::new().render(&inputs, &p, &Control::default());
    let peak = measure.peak();
    drop(measure);
    let err = result.err().expect("refused");
    assert!(
        matches!(err, caustics::Error::Parameter { name: "pad", .. }),
        "{err}"
    );
    assert!(peak < 4 * MB, "{peak} bytes before the refusal");
}

// ----------------------------------------------------------------------------------------
// The whole render over random inputs and parameters, under the stated bound
// ----------------------------------------------------------------------------------------

/// A value of the image: ordinary, or one of the hazards (0, denormals, 1e30).
fn hdr_value(rng: &mut Rng, kind: usize) -> f32 {
    match kind {
        // LDR texture.
        0 => rng.uniform() as f32,
        // HDR over 16 decades.
        1 => 10f64.powf(-8.0 + 16.0 * rng.uniform()) as f32,
        // Black with denormals.
        2 => {
            if rng.uniform() < 0.5 {
                0.0
            } else {
                f32::from_bits(1 + (rng.next_u64() % 0x7f_ffff) as u32)
            }
        }
        // Enormous.
        3 => (1e30 * (0.5 + rng.uniform())) as f32,
        // Uniform grey (a hot pixel is added by the caller).
        _ => 0.5,
    }
}

/// A random scene: image, mask and a convex quad; `kind` picks the values.
fn random_scene(rng: &mut Rng) -> (Image, Plane, [[f64; 2]; 4], String) {
    let (w, h) = (
        24 + (rng.next_u64() % 100) as usize,
        24 + (rng.next_u64() % 100) as usize,
    );
    let kind = (rng.next_u64() % 5) as usize;
    let hot = rng.uniform() < 0.5 || kind == 4;
    let mut image = Image::from_fn(w, h, |_, _| [0.0, 0.0, 0.0, 1.0]);
    for p in image.pixels.iter_mut() {
        let v = hdr_value(rng, kind);
        let tint = [1.0, 0.5 + rng.uniform() as f32, rng.uniform() as f32];
        *p = [v * tint[0], v * tint[1], v * tint[2], 1.0];
    }
    if hot {
        let i = (rng.next_u64() as usize) % image.pixels.len();
        let v = [5000.0, 1e30, f32::MAX][(rng.next_u64() % 3) as usize];
        image.pixels[i] = [v, v, v, 1.0];
    }
    // The mask: an ellipse, a rectangle or a few discs; binary or soft; sometimes a sliver.
    let shape = rng.next_u64() % 4;
    let (cx, cy) = (w as f64 * rng.uniform(), h as f64 * rng.uniform());
    let (a, b) = (
        1.0 + w as f64 * 0.5 * rng.uniform(),
        1.0 + h as f64 * 0.5 * rng.uniform(),
    );
    let discs: Vec<(f64, f64, f64)> = (0..4)
        .map(|_| {
            (
                w as f64 * rng.uniform(),
                h as f64 * rng.uniform(),
                1.0 + 10.0 * rng.uniform(),
            )
        })
        .collect();
    let soft = rng.uniform() < 0.3;
    let mut mask = Plane::from_fn(w, h, |x, y| {
        let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
        let inside = match shape {
            0 => ((px - cx) / a).powi(2) + ((py - cy) / b).powi(2) < 1.0,
            1 => (px - cx).abs() < a && (py - cy).abs() < b,
            2 => discs
                .iter()
                .any(|&(x0, y0, r)| (px - x0).powi(2) + (py - y0).powi(2) < r * r),
            _ => (px - cx).abs() < 1.0 && (py - cy).abs() < b,
        };
        inside as u8 as f32
    });
    if soft {
        for v in mask.data.iter_mut() {
            *v *= rng.uniform() as f32;
        }
    }
    // Always one pixel of object, so the case reaches the stages.
    let i = (rng.next_u64() as usize) % mask.data.len();
    mask.data[i] = 1.0;
    // A convex quad: a rectangle anywhere around the image, its corners moved a little.
    let quad = loop {
        let (x0, y0) = (
            w as f64 * (1.5 * rng.uniform() - 0.25),
            h as f64 * (1.5 * rng.uniform() - 0.25),
        );
        let (qw, qh) = (
            2.0 + w as f64 * rng.uniform(),
            2.0 + h as f64 * rng.uniform(),
        );
        let mut jitter = || (rng.uniform() - 0.5) * 0.3;
        let q = [
            [x0 + qw * jitter(), y0 + qh * jitter()],
            [x0 + qw * (1.0 + jitter()), y0 + qh * jitter()],
            [x0 + qw * (1.0 + jitter()), y0 + qh * (1.0 + jitter())],
            [x0 + qw * jitter(), y0 + qh * (1.0 + jitter())],
        ];
        if caustics::projection::validate_quad(&q).is_ok() {
            break q;
        }
    };
    let what = format!("{w}×{h}, values {kind}, hot {hot}, mask {shape} soft {soft}");
    (image, mask, quad, what)
}

/// Parameters drawn over their documented ranges.
fn random_params(rng: &mut Rng, quad: [[f64; 2]; 4]) -> EditParams {
    let mut u = |lo: f64, hi: f64| lo + (hi - lo) * rng.uniform();
    let mut p = EditParams::default();
    p.depth.compression = [0.0, u(0.0, 4.0), 0.73][(u(0.0, 3.0)) as usize];
    p.depth.spatial_sigma = [0.0, u(0.0, 1.0), 0.03][(u(0.0, 3.0)) as usize];
    p.depth.range_sigma = [1e-3, 10f64.powf(u(-3.0, 2.0)), 100.0][(u(0.0, 3.0)) as usize];
    p.depth.gamma = 10f64.powf(u((0.05f64).log10(), (20f64).log10()));
    p.depth.lift = u(0.0, 0.99);
    p.depth.edge_falloff = u(0.0, 1.0);
    p.depth.invert = u(0.0, 1.0) < 0.5;
    p.depth.feather = [0.0, u(0.0, 5.0), 1000.0][(u(0.0, 3.0)) as usize];
    p.filter.nscale = 1 + (u(0.0, 8.0) as u32).min(7);
    p.filter.min_wavelength = 10f64.powf(u(-2.5, 0.0));
    p.filter.mult = u(1.01, 10.0);
    p.filter.sigma_onf = u(0.06, 0.99);
    p.filter.dtheta_on_sigma = u(0.1, 10.0);
    if u(0.0, 1.0) < 0.3 {
        p.filter.noise_threshold = Some([0.0, u(0.0, 1.0), 1e6][(u(0.0, 3.0)) as usize]);
    } else {
        p.filter.k = u(0.0, 100.0);
    }
    p.filter.epsilon = 10f64.powf(u(-6.0, 2.0));
    p.filter.polarity = [-1, 0, 1][(u(0.0, 3.0)) as usize];
    p.filter.spread = if u(0.0, 1.0) < 0.5 {
        caustics::symmetry::Spread::Gaussian
    } else {
        caustics::symmetry::Spread::Cosine
    };
    p.filter.multirate = u(0.0, 1.0) < 0.7;
    p.theta = (u(0.0, 1.0) < 0.5).then(|| u(-720.0, 720.0));
    for m in p.maps.iter_mut() {
        m.enabled = u(0.0, 1.0) < 0.8;
        m.d = 1 + (u(0.0, 20.0) as u32).min(19);
        m.alpha = [0.0, u(0.0, 2.0), 1e6][(u(0.0, 3.0)) as usize];
    }
    p.frame.margin = u(0.0, 2.0);
    p.frame.pad = [0.0, u(0.0, 10.0), 1.0][(u(0.0, 3.0)) as usize];
    p.projection.quad = Some(quad);
    p.projection.feather = u(0.0, 0.5);
    p.projection.on_object = u(0.0, 1.0) < 0.5;
    p.composite.tint = [u(0.0, 2.0) as f32, u(0.01, 2.0) as f32, u(0.0, 2.0) as f32];
    p.composite.black_level = 10f64.powf(u(-6.0, 0.0)) as f32;
    p.glass.enabled = u(0.0, 1.0) < 0.4;
    p.glass.frost = [0.0, u(0.0, 1.0), 1.0][(u(0.0, 3.0)) as usize];
    p.glass.highlights = u(0.0, 1.0);
    p.glass.tint = (u(0.0, 1.0) < 0.5).then(|| [u(0.01, 1.0) as f32, u(0.01, 1.0) as f32, 1.0]);
    p.lens.ior = u(1.0, 2.5);
    p
}

/// The whole render over 30 random scenes and parameter sets, under an allocation cap of
/// 1.5 × [`pipeline::render_memory_bound`]: it finishes (or refuses with an error) without
/// an abort or a panic, its output is finite, and its peak stays under the stated bound.
/// Cases whose stated bound passes 256 MB (an FFT frame the padding rule makes large for
/// these tiny images) are drawn again, so the test stays small; the refusals of the FFT
/// frame's size check are kept.
#[test]
fn the_whole_render_stays_under_its_stated_bound_for_random_inputs() {
    let _serial = serial();
    let mut rng = Rng(0x5eed_0010);
    let (mut rendered, mut refused, mut with_glass) = (0, 0, 0);
    let mut worst = 0.0f64;
    let mut case = 0;
    while case < 30 {
        let (image, mask, quad, what) = random_scene(&mut rng);
        let params = random_params(&mut rng, quad);
        let inputs = Inputs::new(Arc::new(image), None, Arc::new(mask)).unwrap();
        let bound = match pipeline::render_memory_bound(&inputs, &params) {
            Ok(b) if b > 256 * MB as u64 => continue,
            Ok(b) => Some(b as usize),
            Err(_) => None,
        };
        case += 1;
        let cap = bound.map_or(64 * MB, |b| b + b / 2);
        let measure = Measure::begin(cap);
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            Pipeline::new().render(&inputs, &params, &Control::default())
        }));
        let peak = measure.peak();
        drop(measure);
        let result = result.unwrap_or_else(|e| {
            panic!(
                "case {case} ({what}) panicked: {}\n{params:?}",
                caustics::error::panic_message(&*e)
            )
        });
        match (result, bound) {
            (Ok(out), Some(bound)) => {
                rendered += 1;
                with_glass += out.glass.is_some() as usize;
                assert!(
                    out.image.pixels.iter().flatten().all(|v| v.is_finite()),
                    "case {case} ({what}): non-finite output\n{params:?}"
                );
                assert!(
                    peak <= bound,
                    "case {case} ({what}): peak {peak} above the stated bound {bound}\n{params:?}"
                );
                worst = worst.max(peak as f64 / bound as f64);
            }
            (Ok(_), None) => panic!("case {case} ({what}): rendered what the bound refused"),
            (Err(e), _) => {
                refused += 1;
                eprintln!("case {case} ({what}) refused: {e}");
                assert!(
                    !matches!(e, caustics::Error::OutOfMemory { .. }),
                    "case {case} ({what}): {e} under a cap of {cap}\n{params:?}"
                );
            }
        }
    }
    eprintln!(
        "{rendered} rendered ({with_glass} with glass), {refused} refused; worst peak \
         {worst:.2} of the bound"
    );
    assert!(rendered >= 15, "only {rendered} of 30 cases rendered");
    assert!(
        with_glass >= 3,
        "only {with_glass} rendered cases made the object glass"
    );
}
