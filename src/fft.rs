//! 2-D FFTs over `rustfft`, planned once per size and cached (RustFFT's own planner caches
//! the 1-D algorithms; we cache the 2-D plan that holds them).
//!
//! Layout: a forward transform leaves the spectrum *transposed* (`kx`-major: index
//! `kx * height + ky`), because the second 1-D pass runs along rows of the transposed data.
//! The filter bank is built in the same layout, and the inverse transform brings the result
//! back to the natural row-major layout. That saves one transpose per transform, and the
//! inverse transforms are what the symmetry stage spends its time on.

use rayon::prelude::*;
use rustfft::num_complex::Complex32;
use rustfft::{Fft, FftPlanner};
use std::cell::RefCell;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

pub use rustfft::num_complex::Complex32 as C32;

/// Frame sizes whose FFT is fast: products of 2, 3, 5 and 7 only.
pub fn is_fast_size(mut n: usize) -> bool {
    if n == 0 {
        return false;
    }
    for p in [2, 3, 5, 7] {
        while n.is_multiple_of(p) {
            n /= p;
        }
    }
    n == 1
}

/// The smallest fast size at least `n`.
pub fn next_fast_size(n: usize) -> usize {
    let mut m = n.max(1);
    while !is_fast_size(m) {
        m += 1;
    }
    m
}

/// The smallest fast size at least `n` that is a multiple of `k`.
pub fn next_fast_multiple(n: usize, k: usize) -> usize {
    let mut m = n.max(1).div_ceil(k) * k;
    while !is_fast_size(m) {
        m += k;
    }
    m
}

/// The 1-D DFT frequency (cycles per pixel) of bin `k` of an `n`-point transform, in
/// `[-0.5, 0.5)`: bins past the middle are negative frequencies.
#[inline]
pub fn bin_frequency(k: usize, n: usize) -> f64 {
    if 2 * k < n {
        k as f64 / n as f64
    } else {
        (k as f64 - n as f64) / n as f64
    }
}

/// A planned 2-D transform of `width × height`.
pub struct Fft2d {
    pub width: usize,
    pub height: usize,
    row_fwd: Arc<dyn Fft<f32>>,
    row_inv: Arc<dyn Fft<f32>>,
    col_fwd: Arc<dyn Fft<f32>>,
    col_inv: Arc<dyn Fft<f32>>,
}

type PlanCache = Mutex<HashMap<(usize, usize), Arc<Fft2d>>>;

fn plans() -> &'static PlanCache {
    static PLANS: OnceLock<PlanCache> = OnceLock::new();
    PLANS.get_or_init(Default::default)
}

/// Empties the plan cache (the pipeline's reset; plans in use stay valid).
pub fn clear_plans() {
    plans().lock().unwrap_or_else(|e| e.into_inner()).clear();
}

/// The cached plan for `width × height`.
pub fn plan(width: usize, height: usize) -> Arc<Fft2d> {
    let mut map = plans().lock().unwrap_or_else(|e| e.into_inner());
    map.entry((width, height))
        .or_insert_with(|| {
            let mut planner = FftPlanner::<f32>::new();
            Arc::new(Fft2d {
                width,
                height,
                row_fwd: planner.plan_fft_forward(width),
                row_inv: planner.plan_fft_inverse(width),
                col_fwd: planner.plan_fft_forward(height),
                col_inv: planner.plan_fft_inverse(height),
            })
        })
        .clone()
}

thread_local! {
    static SCRATCH: RefCell<Vec<Complex32>> = const { RefCell::new(Vec::new()) };
}

/// Runs `fft` in place on `row` with this thread's scratch buffer.
pub fn process_row(fft: &Arc<dyn Fft<f32>>, row: &mut [Complex32]) {
    SCRATCH.with(|s| {
        let mut s = s.borrow_mut();
        let need = fft.get_inplace_scratch_len();
        if s.len() < need {
            s.resize(need, Complex32::default());
        }
        fft.process_with_scratch(row, &mut s[..need]);
    })
}

/// Runs `fft` over every `len`-long row of `data`, rows split across threads.
fn rows(fft: &Arc<dyn Fft<f32>>, data: &mut [Complex32], len: usize) {
    let rows = data.len() / len;
    // Enough rows per task to amortise the task, few enough to balance two or more cores.
    let per_task = (rows / (4 * rayon::current_num_threads()).max(1)).max(1);
    data.par_chunks_mut(per_task * len).for_each(|chunk| {
        SCRATCH.with(|s| {
            let mut s = s.borrow_mut();
            let need = fft.get_inplace_scratch_len();
            if s.len() < need {
                s.resize(need, Complex32::default());
            }
            fft.process_with_scratch(chunk, &mut s[..need]);
        })
    });
}

/// Blocked transpose of a `w × h` row-major matrix into `dst` (`h × w`).
pub fn transpose(src: &[Complex32], dst: &mut [Complex32], w: usize, h: usize) {
    const B: usize = 32;
    // Parallel over blocks of destination rows (= source columns).
    dst.par_chunks_mut(B * h).enumerate().for_each(|(bi, out)| {
        let x0 = bi * B;
        let x1 = (x0 + B).min(w);
        for y0 in (0..h).step_by(B) {
            let y1 = (y0 + B).min(h);
            for x in x0..x1 {
                let o = &mut out[(x - x0) * h..(x - x0 + 1) * h];
                for y in y0..y1 {
                    o[y] = src[y * w + x];
                }
            }
        }
    });
}

impl Fft2d {
    /// Number of complex samples.
    pub fn len(&self) -> usize {
        self.width * self.height
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The 1-D inverse transform along the transposed layout's rows (the `ky` axis).
    pub fn column_inverse(&self) -> &Arc<dyn Fft<f32>> {
        &self.col_inv
    }

    /// The 1-D inverse transform along the natural layout's rows (the `x` axis).
    pub fn row_inverse(&self) -> &Arc<dyn Fft<f32>> {
        &self.row_inv
    }

    /// Forward transform of a real `width × height` frame; returns the transposed spectrum.
    ///
    /// Real input: the row pass transforms two rows at once, `a + i·b`, and separates them
    /// by Hermitian symmetry (`A[k] = (Z[k] + Z̄[−k]) / 2`, `B[k] = (Z[k] − Z̄[−k]) / 2i`),
    /// so it runs half the row transforms a complex input would.
    pub fn forward_real(&self, data: &[f32]) -> Vec<Complex32> {
        self.try_forward_real("fft", data)
            .unwrap_or_else(|e| panic!("{e}"))
    }

    /// [`Fft2d::forward_real`] with its two frame-sized buffers reserved fallibly for `stage`.
    pub fn try_forward_real(
        &self,
        stage: &'static str,
        data: &[f32],
    ) -> crate::Result<Vec<Complex32>> {
        assert_eq!(data.len(), self.len());
        let w = self.width;
        let mut buf = crate::error::try_vec(stage, self.len(), Complex32::default())?;
        buf.par_chunks_mut(2 * w)
            .zip(data.par_chunks(2 * w))
            .for_each(|(out, rows)| {
                let (z, rest) = out.split_at_mut(w);
                match rows.len() / w {
                    2 => {
                        for (z, (&a, &b)) in z.iter_mut().zip(rows[..w].iter().zip(&rows[w..])) {
                            *z = Complex32::new(a, b);
                        }
                        process_row(&self.row_fwd, z);
                        for k in 0..=w / 2 {
                            let m = (w - k) % w;
                            let (zk, zm) = (z[k], z[m].conj());
                            let a = (zk + zm) * 0.5;
                            // (zk − zm) / 2i
                            let d = (zk - zm) * 0.5;
                            let b = Complex32::new(d.im, -d.re);
                            z[k] = a;
                            z[m] = a.conj();
                            rest[k] = b;
                            rest[m] = b.conj();
                        }
                    }
                    _ => {
                        // An odd height's last row, alone.
                        for (z, &a) in z.iter_mut().zip(rows) {
                            *z = Complex32::new(a, 0.0);
                        }
                        process_row(&self.row_fwd, z);
                    }
                }
            });
        let mut t = crate::error::try_vec(stage, self.len(), Complex32::default())?;
        transpose(&buf, &mut t, self.width, self.height);
        rows(&self.col_fwd, &mut t, self.height);
        Ok(t)
    }

    /// Inverse transform of a transposed spectrum held in `spec_t` (destroyed), written in
    /// natural layout into `out`. Unnormalised, like RustFFT: divide by `len()`.
    pub fn inverse_transposed(&self, spec_t: &mut [Complex32], out: &mut [Complex32]) {
        assert_eq!(spec_t.len(), self.len());
        assert_eq!(out.len(), self.len());
        rows(&self.col_inv, spec_t, self.height);
        transpose(spec_t, out, self.height, self.width);
        rows(&self.row_inv, out, self.width);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The DFT by its definition, in f64: the independent reference.
    fn naive_dft2(data: &[f64], w: usize, h: usize) -> Vec<(f64, f64)> {
        let mut out = vec![(0.0, 0.0); w * h];
        for ky in 0..h {
            for kx in 0..w {
                let (mut re, mut im) = (0.0, 0.0);
                for y in 0..h {
                    for x in 0..w {
                        let a = -2.0
                            * std::f64::consts::PI
                            * ((kx * x) as f64 / w as f64 + (ky * y) as f64 / h as f64);
                        re += data[y * w + x] * a.cos();
                        im += data[y * w + x] * a.sin();
                    }
                }
                out[ky * w + kx] = (re, im);
            }
        }
        out
    }

    #[test]
    fn forward_matches_naive_dft_at_many_sizes() {
        for &(w, h) in &[
            (1, 1),
            (1, 7),
            (8, 1),
            (4, 4),
            (6, 10),
            (9, 5),
            (16, 12),
            (13, 11),
        ] {
            let data: Vec<f64> = (0..w * h)
                .map(|i| ((i * 7919) % 13) as f64 / 13.0 - 0.3)
                .collect();
            let f32data: Vec<f32> = data.iter().map(|&v| v as f32).collect();
            let spec_t = plan(w, h).forward_real(&f32data);
            let want = naive_dft2(&data, w, h);
            for ky in 0..h {
                for kx in 0..w {
                    let got = spec_t[kx * h + ky];
                    let (re, im) = want[ky * w + kx];
                    assert!(
                        (got.re as f64 - re).abs() < 1e-4 && (got.im as f64 - im).abs() < 1e-4,
                        "{w}×{h} bin ({kx},{ky}): got {got}, want {re}+{im}i"
                    );
                }
            }
        }
    }

    #[test]
    fn inverse_undoes_forward() {
        for &(w, h) in &[(1, 1), (5, 3), (32, 24), (17, 64)] {
            let data: Vec<f32> = (0..w * h).map(|i| (i as f32 * 0.37).sin()).collect();
            let p = plan(w, h);
            let mut spec = p.forward_real(&data);
            let mut out = vec![Complex32::default(); w * h];
            p.inverse_transposed(&mut spec, &mut out);
            let n = (w * h) as f32;
            for (a, b) in data.iter().zip(&out) {
                assert!((a - b.re / n).abs() < 1e-5 && (b.im / n).abs() < 1e-5);
            }
        }
    }

    #[test]
    fn fast_sizes() {
        assert_eq!(next_fast_size(1021), 1024);
        assert_eq!(next_fast_size(997), 1000);
        assert!(!is_fast_size(11));
        assert_eq!(bin_frequency(2, 4), -0.5);
        assert_eq!(bin_frequency(1, 3), 1.0 / 3.0);
        assert_eq!(bin_frequency(2, 3), -1.0 / 3.0);
    }
}
