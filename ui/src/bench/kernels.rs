//! The kernels on fixed frames: one map against its FFT floor, the θ* search, and
//! phasepack's `phasesym` on the same input (through python3, when installed).

use super::{inverse_fft_ms, ms};
use caustics::control::Control;
use caustics::raster::Plane;
use caustics::symmetry::{self, FilterParams, Spectrum, ThetaSearch};
use caustics::Result;
use std::time::Instant;

/// One map on a 1024² frame (d = 20, 4 scales, θ given) against its FFT floor, and the
/// θ* search on a 512² frame.
pub(super) fn kernel_table(quick: bool) -> Result<()> {
    println!("\n### Kernels\n");
    let n = 1024;
    let depth = Plane::from_fn(n, n, |x, y| {
        let (u, v) = ((x as f64 - 512.0) / 300.0, (y as f64 - 480.0) / 260.0);
        let r2 = u * u + v * v;
        if r2 < 1.0 {
            ((1.0 - r2).sqrt() * (1.0 + 0.1 * (7.0 * u).sin())) as f32
        } else {
            0.0
        }
    });
    let p = FilterParams {
        min_wavelength: 12.0,
        ..FilterParams::default()
    };
    // The first run warms the FFT plans, the radial bank and the thread pool; then each side
    // is the best of `reps` runs, interleaved so that load on the shared machine hits both.
    let reps = if quick { 3 } else { 7 };
    let (mut fwd, mut map, mut inv) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let mut fft_count = 0;
    symmetry::phase_symmetry(&Spectrum::new(&depth, 0), &p, 20, 0.0, &Control::default())?;
    for _ in 0..reps {
        let t = Instant::now();
        let spec = Spectrum::new(&depth, 0);
        fwd = fwd.min(ms(t.elapsed()));
        let t = Instant::now();
        let m = symmetry::phase_symmetry(&spec, &p, 20, 0.0, &Control::default())?;
        map = map.min(ms(t.elapsed()));
        fft_count = m.fft_count;
        inv = inv.min(inverse_fft_ms(n, n, 2));
    }
    let floor = fwd + (fft_count as f64) * inv;
    println!("| kernel | time (ms) | FFT floor (ms) | ratio |\n|---|---:|---:|---:|");
    println!(
        "| one map 1024² d = 20, 4 scales (forward + {fft_count} inverse; best of {reps}) | {:.0} | {floor:.0} | {:.2} |",
        fwd + map,
        (fwd + map) / floor
    );
    let small = depth.downscale(2);
    let spec = Spectrum::new(&small, 0);
    let p2 = FilterParams {
        min_wavelength: 6.0,
        ..p
    };
    let t = Instant::now();
    let r = symmetry::search_theta(
        &spec,
        &p2,
        None,
        ThetaSearch::CoarseToFine,
        &Control::default(),
    )?;
    let search_ms = ms(t.elapsed());
    // The exhaustive 1° search is the reference for the angle and its score (full bench only).
    let reference = if quick {
        None
    } else {
        let t = Instant::now();
        let e = symmetry::search_theta(
            &spec,
            &p2,
            None,
            ThetaSearch::Exhaustive,
            &Control::default(),
        )?;
        Some((e, ms(t.elapsed())))
    };
    let versus = match &reference {
        Some((e, _)) => format!(
            "θ* = {}°, exhaustive {}°; score {:.4} of the best",
            r.theta_deg,
            e.theta_deg,
            r.score / e.score
        ),
        None => format!("θ* = {}°", r.theta_deg),
    };
    println!(
        "| θ* search 512² coarse-to-fine ({} angles; {versus}) | {search_ms:.0} | | |",
        r.evaluations
    );
    if let Some((e, t)) = &reference {
        println!(
            "| θ* search 512² exhaustive 1° ({} angles, reference) | {t:.0} | | |",
            e.evaluations
        );
    }
    if let Some(pp) = phasepack_ms(&depth) {
        println!(
            "| phasepack 1.5 phasesym 1024², 4 scales, 20 orientations (Python, float64; best of 2) | {pp:.0} | | ours {:.1}× faster |",
            pp / (fwd + map)
        );
    } else {
        println!("| phasepack | not installed (`pip install phasepack`) | | |");
    }
    Ok(())
}

/// Times phasepack's `phasesym` on the same input through python3, when available.
fn phasepack_ms(depth: &Plane) -> Option<f64> {
    let dir = std::env::temp_dir().join(format!("caustics-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).ok()?;
    let raw = dir.join("depth.f32");
    let bytes: Vec<u8> = depth.data.iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(&raw, bytes).ok()?;
    let script = format!(
        "import numpy as np, time, phasepack\n\
         a = np.fromfile(r'{}', dtype='<f4').reshape({}, {}).astype(np.float64)\n\
         best = float('inf')\n\
         for _ in range(2):\n\
         \x20   t = time.perf_counter()\n\
         \x20   phasepack.phasesym(a, nscale=4, norient=20, minWaveLength=12, mult=2.1, sigmaOnf=0.55, k=2.0)\n\
         \x20   best = min(best, time.perf_counter() - t)\n\
         print(best * 1e3)\n",
        raw.display(),
        depth.height,
        depth.width
    );
    let out = std::process::Command::new("python3")
        .arg("-c")
        .arg(script)
        .output()
        .ok();
    let _ = std::fs::remove_dir_all(&dir);
    let out = out?;
    if !out.status.success() {
        return None;
    }
    String::from_utf8_lossy(&out.stdout).trim().parse().ok()
}
