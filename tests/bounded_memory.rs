//! Memory bounded by the image: a counting global allocator measures each case's peak and
//! refuses (returns null) past a cap. A fallible reservation (`try_reserve`) that is refused
//! becomes an error naming the stage; an infallible one aborts the process
//! (`handle_alloc_error`), so a case passing under the cap means nothing large was
//! allocated infallibly.

mod common;

use caustics::depth::{self, DepthParams};
use caustics::edit::EditParams;
use caustics::pipeline;
use common::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering::SeqCst};
use std::sync::Mutex;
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
