//! The kernel's two passes over one orientation (see [`phase_symmetry`](super::phase_symmetry)):
//! pass 1 filters the spectrum's columns by each full-size scale and transforms them into
//! tiled products; pass 2 transforms the frame's rows block by block and accumulates the
//! responses, the decimated scales' interpolated ones included.

use super::bank::RadialBank;
use super::multirate::Decimated;
use super::spectrum::Spectrum;
use super::spread::{accumulate, filter_column, peak, SpreadFn, COLUMN};
use crate::fft::{self, C32};

/// Frame rows per task of the second pass: its transposed lines (16 × width complex) stay
/// in L2 while every scale's rows are transformed and accumulated.
pub(super) const BLOCK_ROWS: usize = 16;

/// A frequency row whose filter weight never exceeds this (relative to the filter's peak
/// of 1) is left out of the inverse transform: its contribution is below f32 round-off of
/// the response. Large scales and narrow orientations make most rows negligible.
pub const NEGLIGIBLE_FILTER: f32 = 1e-7;

thread_local! {
    /// This thread's lines, energies and amplitudes of a block of pass 2.
    static BLOCK: std::cell::RefCell<(Vec<C32>, Vec<f32>, Vec<f32>)> =
        const { std::cell::RefCell::new((Vec::new(), Vec::new(), Vec::new())) };
}

/// Pass 1: for every frequency row `kx`, the spectrum times each scale's filter in `group`,
/// inverse-transformed along `ky`. Only the frame's rows are kept, tiled so that pass 2 reads
/// each block of rows contiguously: scale `k`'s product starts at `k · plane`, and frame row
/// `16b + j` of column `kx` sits at `b·16·w + kx·16 + j` (16 = [`BLOCK_ROWS`]). A task
/// transforms 16 columns, so it writes 2 KiB runs rather than scattered 128-byte ones.
/// Columns whose filter is negligible are flagged in `zero` (`kx · stride + k`) and skipped.
pub(super) fn filter_columns(
    spec: &Spectrum,
    bank: &RadialBank,
    group: &[usize],
    plane: usize,
    spread: &SpreadFn,
    prod: &mut [C32],
    zero: &mut [bool],
) {
    use rayon::prelude::*;
    const B: usize = BLOCK_ROWS;
    /// Lets the tasks write their disjoint, interleaved runs of `prod`.
    struct Tiles(*mut C32, usize);
    // SAFETY: the task of columns 16c..16c+16 writes only the slots of those columns
    // (`k·plane + b·16·w + kx·16 + j`), which no other task touches; `prod` outlives the loop.
    unsafe impl Sync for Tiles {}
    let (w, h) = spec.padded_size();
    let (fh, oy) = (spec.frame_height, spec.offset_y);
    let stride = zero.len() / w;
    let tiles = Tiles(prod.as_mut_ptr(), prod.len());
    let tiles = &tiles;
    let col = spec.plan.column_inverse();
    zero.par_chunks_mut(B * stride)
        .enumerate()
        .for_each(|(c, z)| {
            let kx0 = c * B;
            let ncols = z.len() / stride;
            z.fill(true);
            COLUMN.with(|buf| {
                let mut buf = buf.borrow_mut();
                let (sb, out) = &mut *buf;
                sb.resize(B * h, 0.0);
                out.resize(B * h, C32::default());
                let mut peak = [0.0f32; B];
                for i in 0..ncols {
                    let kx = kx0 + i;
                    // Skip the weights of a row that no filter of the group can reach.
                    let radial_peak = group
                        .iter()
                        .map(|&s| bank.row_peak[s][kx])
                        .fold(0.0f32, f32::max);
                    let (c, hw) = bank.row_arc[kx];
                    if radial_peak * spread.bound(c, hw) < NEGLIGIBLE_FILTER * spread.gain {
                        continue;
                    }
                    let phi = &bank.angle[kx * h..(kx + 1) * h];
                    peak[i] = spread.fill(phi, &mut sb[i * h..(i + 1) * h]);
                }
                for (k, &s) in group.iter().enumerate() {
                    let mut any = false;
                    for i in 0..ncols {
                        let kx = kx0 + i;
                        let out = &mut out[i * h..(i + 1) * h];
                        if bank.row_peak[s][kx] * peak[i] < NEGLIGIBLE_FILTER * spread.gain {
                            continue;
                        }
                        any = true;
                        z[i * stride + k] = false;
                        let f = &spec.data[kx * h..(kx + 1) * h];
                        let r = &bank.radial[s][kx * h..(kx + 1) * h];
                        let sb = &sb[i * h..(i + 1) * h];
                        filter_column(out, f, r, sb);
                        fft::process_row(col, out);
                    }
                    if !any {
                        continue;
                    }
                    for (b, y) in (0..fh).step_by(B).enumerate() {
                        let n = B.min(fh - y);
                        let at = k * plane + b * B * w + kx0 * B;
                        assert!(at + ncols * B <= tiles.1);
                        for i in (0..ncols).filter(|&i| !z[i * stride + k]) {
                            let src = &out[i * h + oy + y..i * h + oy + y + n];
                            // SAFETY: in bounds (checked) and owned by this task (see `Tiles`).
                            let dst = unsafe {
                                std::slice::from_raw_parts_mut(tiles.0.add(at + i * B), n)
                            };
                            if n == B {
                                // A fixed-size copy: inline moves, not a memcpy call.
                                let dst: &mut [C32; B] = dst.try_into().expect("n == B");
                                *dst = src.try_into().expect("n == B");
                            } else {
                                dst.copy_from_slice(src);
                            }
                        }
                    }
                }
            });
        });
}

/// Pass 2 of one group of scales (see [`phase_symmetry`](super::phase_symmetry)).
pub(super) struct RowPass<'a> {
    pub spec: &'a Spectrum,
    pub group: &'a [usize],
    pub stride: usize,
    pub plane: usize,
    pub prod: &'a [C32],
    pub zero: &'a [bool],
    /// The decimated scales, added with the orientation's last group.
    pub decimated: &'a [Decimated],
    pub polarity: i32,
    /// First group of the orientation: its energy starts at 0, not from `energy_o`.
    pub first: bool,
    /// Last group: the orientation's energy goes to the total (and its maximum is returned)
    /// instead of back to `energy_o`.
    pub last: bool,
}

impl RowPass<'_> {
    /// Adds the group's responses; returns the largest orientation energy when `last`.
    pub fn run(
        &self,
        total_energy: &mut [f32],
        total_an: &mut [f32],
        a0: &mut [f32],
        energy_o: &mut [f32],
    ) -> f32 {
        use rayon::prelude::*;
        let fw = self.spec.frame_width;
        let chunk = BLOCK_ROWS * fw;
        let blocks = total_energy.len().div_ceil(chunk);
        let eo: Vec<&mut [f32]> = if energy_o.is_empty() {
            (0..blocks).map(|_| &mut [][..]).collect()
        } else {
            energy_o.chunks_mut(chunk).collect()
        };
        total_energy
            .par_chunks_mut(chunk)
            .zip(total_an.par_chunks_mut(chunk))
            .zip(a0.par_chunks_mut(chunk))
            .zip(eo.into_par_iter())
            .enumerate()
            .map(|(b, (((te, ta), a0), eo))| self.block(b * BLOCK_ROWS, te, ta, a0, eo))
            .reduce(|| 0.0f32, f32::max)
    }

    fn block(
        &self,
        fy0: usize,
        total_energy: &mut [f32],
        total_an: &mut [f32],
        a0: &mut [f32],
        energy_o: &mut [f32],
    ) -> f32 {
        let spec = self.spec;
        let (w, _) = spec.padded_size();
        let fw = spec.frame_width;
        let rows = total_energy.len() / fw;
        let ox = spec.offset_x;
        let row_fft = spec.plan.row_inverse();
        let polarity = self.polarity;
        BLOCK.with(|buf| {
            let mut buf = buf.borrow_mut();
            let (lines, en, an) = &mut *buf;
            // A line stride off the power of two keeps the 16 lines of a column out of
            // one cache set.
            let ls = w + 8;
            lines.resize((rows * ls).max(fw), C32::default());
            en.resize(rows * fw, 0.0);
            an.resize(rows * fw, 0.0);
            if self.first {
                en.fill(0.0);
            } else {
                en.copy_from_slice(energy_o);
            }
            an.fill(0.0);
            for (k, &s) in self.group.iter().enumerate() {
                let tile = &self.prod[k * self.plane + fy0 * w..][..BLOCK_ROWS * w];
                untile(
                    tile,
                    |kx| self.zero[kx * self.stride + k],
                    w,
                    rows,
                    ls,
                    lines,
                );
                for j in 0..rows {
                    let line = &mut lines[j * ls..j * ls + w];
                    fft::process_row(row_fft, line);
                    let a0 = (s == 0).then(|| &mut a0[j * fw..(j + 1) * fw]);
                    accumulate(
                        &line[ox..ox + fw],
                        polarity,
                        &mut en[j * fw..(j + 1) * fw],
                        &mut an[j * fw..(j + 1) * fw],
                        a0,
                    );
                }
            }
            for dec in self.decimated {
                for j in 0..rows {
                    let (idx, wt) = &dec.y_taps[fy0 + j];
                    let [r0, r1, r2, r3] = idx.map(|i| &dec.x[i * fw..(i + 1) * fw]);
                    let line = &mut lines[..fw];
                    let taps = line.iter_mut().zip(r0).zip(r1).zip(r2).zip(r3);
                    for ((((o, &a), &b), &c), &d) in taps {
                        *o = a * wt[0] + b * wt[1] + c * wt[2] + d * wt[3];
                    }
                    let a0 = (dec.scale == 0).then(|| &mut a0[j * fw..(j + 1) * fw]);
                    accumulate(
                        line,
                        polarity,
                        &mut en[j * fw..(j + 1) * fw],
                        &mut an[j * fw..(j + 1) * fw],
                        a0,
                    );
                }
            }
            for (t, &a) in total_an.iter_mut().zip(an.iter()) {
                *t += a;
            }
            if self.last {
                for (t, &e) in total_energy.iter_mut().zip(en.iter()) {
                    *t += e;
                }
                peak(en)
            } else {
                energy_o.copy_from_slice(en);
                0.0
            }
        })
    }
}

/// Transposes one block's tile (`w` columns of [`BLOCK_ROWS`] samples, see
/// [`filter_columns`]) into `rows` lines of stride `ls`, 16 columns at a time so both sides
/// move whole cache lines; columns flagged `zero` (never written by pass 1) read as 0.
fn untile(
    tile: &[C32],
    zero: impl Fn(usize) -> bool,
    w: usize,
    rows: usize,
    ls: usize,
    lines: &mut [C32],
) {
    const B: usize = BLOCK_ROWS;
    for kc in (0..w).step_by(B) {
        let n = B.min(w - kc);
        let flags: [bool; B] = std::array::from_fn(|i| i >= n || zero(kc + i));
        if flags.iter().all(|&z| z) {
            for j in 0..rows {
                lines[j * ls + kc..j * ls + kc + n].fill(C32::default());
            }
            continue;
        }
        let src = &tile[kc * B..kc * B + n * B];
        if n == B && !flags.iter().any(|&z| z) {
            let src: &[C32; B * B] = src.try_into().expect("a full chunk");
            for j in 0..rows {
                let out: &mut [C32; B] = (&mut lines[j * ls + kc..j * ls + kc + B])
                    .try_into()
                    .expect("a full chunk");
                for i in 0..B {
                    out[i] = src[i * B + j];
                }
            }
            continue;
        }
        for j in 0..rows {
            let out = &mut lines[j * ls + kc..j * ls + kc + n];
            for (i, o) in out.iter_mut().enumerate() {
                *o = if flags[i] {
                    C32::default()
                } else {
                    src[i * B + j]
                };
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn untile_is_a_transpose_that_reads_flagged_columns_as_zero() {
        // Against the definition: line j, column kx is the tile's `kx·16 + j`, or 0 where kx
        // is flagged. The flagged columns hold stale values (pass 1 never writes them) and
        // the lines start out holding garbage: neither may show through.
        const B: usize = BLOCK_ROWS;
        let garbage = C32::new(f32::NAN, 7.0);
        for w in [16, 37, 64] {
            let tile: Vec<C32> = (0..w * B)
                .map(|i| C32::new(i as f32, -(i as f32) * 0.5))
                .collect();
            let flag_sets: [&dyn Fn(usize) -> bool; 4] =
                [&|_| false, &|_| true, &|kx| kx % 3 == 1, &|kx| kx < 16];
            for zero in flag_sets {
                for rows in [B, 5] {
                    let ls = w + 8;
                    let mut lines = vec![garbage; rows * ls];
                    untile(&tile, zero, w, rows, ls, &mut lines);
                    for j in 0..rows {
                        for kx in 0..w {
                            let want = if zero(kx) {
                                C32::default()
                            } else {
                                tile[kx * B + j]
                            };
                            let got = lines[j * ls + kx];
                            assert!(
                                got == want,
                                "w {w}, {rows} rows: line {j}, column {kx}: {got} vs {want}"
                            );
                        }
                        // The stride's tail is not the transpose's to write.
                        assert!(lines[j * ls + w..(j + 1) * ls]
                            .iter()
                            .all(|v| v.re.is_nan()));
                    }
                }
            }
        }
    }
}
