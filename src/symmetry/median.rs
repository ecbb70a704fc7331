//! The exact median of the smallest scale's amplitudes, from which Kovesi's noise estimate
//! starts.

/// Median of amplitudes (non-negative values; a negative one counts as 0), the mean of the
/// two middle values for an even count as numpy's and MATLAB's, 0 for no value. Exact and
/// O(n), without sorting or copying the input: from 32 × 8192 values on, one parallel pass
/// picks the middle ranks among the few values a sorted sample brackets
/// (`select_by_sample`); below that, or when the bracket misses them, a radix selection on
/// the f32 bit patterns (which order like the values for v ≥ 0) takes two passes per middle
/// rank (`select_nonneg`).
pub fn median(v: &[f32]) -> f64 {
    let n = v.len();
    if n == 0 {
        return 0.0;
    }
    let (k0, k1) = if n % 2 == 1 {
        (n / 2, n / 2)
    } else {
        (n / 2 - 1, n / 2)
    };
    if let Some((a, b)) = select_by_sample(v, k0, k1) {
        return (a as f64 + b as f64) / 2.0;
    }
    if n % 2 == 1 {
        select_nonneg(v, n / 2) as f64
    } else {
        (select_nonneg(v, n / 2 - 1) as f64 + select_nonneg(v, n / 2) as f64) / 2.0
    }
}

/// The `k0`-th and `k1`-th smallest (`k1` = `k0` or `k0 + 1`) of `v` (negatives read as 0,
/// as in [`select_nonneg`]) in one parallel pass: a sorted sample brackets the ranks, the
/// pass counts the values below the bracket and gathers those inside, and the ranks are
/// selected among the few gathered. `None` when the input is small or the bracket missed
/// (the caller then runs the exact radix selection), so the result is always exact.
fn select_by_sample(v: &[f32], k0: usize, k1: usize) -> Option<(f32, f32)> {
    use rayon::prelude::*;
    const SAMPLE: usize = 8192;
    let n = v.len();
    if n < 32 * SAMPLE {
        return None;
    }
    let key = |x: f32| x.max(0.0);
    // Golden-ratio steps spread the sample over the frame without lining up with its rows
    // (a regular stride samples the same columns of every row: a biased sample).
    let step = ((n as f64 * 0.618_033_988_749_894_9) as usize) | 1;
    let mut sample: Vec<f32> = (0..SAMPLE).map(|i| key(v[(i * step) % n])).collect();
    // A sample rank's spread is √(S·p·(1−p)) ≤ 46 for S = 8192: ±5 of those either side.
    let centre = (k0 as f64 + 0.5) / n as f64 * SAMPLE as f64;
    let margin = 5.0 * (SAMPLE as f64 * 0.25).sqrt();
    let (r_lo, r_hi) = (
        (centre - margin).max(0.0) as usize,
        ((centre + margin) as usize).min(SAMPLE - 1),
    );
    let (_, &mut lo, upper) = sample.select_nth_unstable_by(r_lo, f32::total_cmp);
    let hi = if r_hi > r_lo {
        *upper
            .select_nth_unstable_by(r_hi - r_lo - 1, f32::total_cmp)
            .1
    } else {
        lo
    };
    let (below, mut inside) = v
        .par_chunks(1 << 16)
        .map(|c| {
            // Counting without a branch (x < lo is unpredictable near the median); the
            // gather's branch is taken for ~5% of the values.
            let mut below = 0usize;
            let mut inside = Vec::new();
            for &x in c {
                let x = key(x);
                below += (x < lo) as usize;
                if x >= lo && x <= hi {
                    inside.push(x);
                }
            }
            (below, inside)
        })
        .reduce(
            || (0, Vec::new()),
            |(a, mut x), (b, y)| {
                x.extend(y);
                (a + b, x)
            },
        );
    if below > k0 || below + inside.len() <= k1 {
        return None;
    }
    let (_, &mut a, rest) = inside.select_nth_unstable_by(k0 - below, f32::total_cmp);
    let b = if k1 == k0 {
        a
    } else {
        rest.iter().copied().fold(f32::INFINITY, f32::min)
    };
    Some((a, b))
}

/// The `k`-th smallest (0-based) of non-negative floats.
fn select_nonneg(v: &[f32], k: usize) -> f32 {
    let key = |x: f32| x.max(0.0).to_bits();
    let mut hist = vec![0usize; 1 << 16];
    for &x in v {
        hist[(key(x) >> 16) as usize] += 1;
    }
    let (mut hi, mut seen) = (0usize, 0usize);
    while seen + hist[hi] <= k {
        seen += hist[hi];
        hi += 1;
    }
    let rank = k - seen;
    hist.fill(0);
    for &x in v {
        let b = key(x);
        if (b >> 16) as usize == hi {
            hist[(b & 0xffff) as usize] += 1;
        }
    }
    let (mut lo, mut seen) = (0usize, 0usize);
    while seen + hist[lo] <= rank {
        seen += hist[lo];
        lo += 1;
    }
    f32::from_bits(((hi as u32) << 16) | lo as u32)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The median by sorting (numpy's and MATLAB's for an even count): the reference.
    fn median_by_sorting(v: &[f32]) -> f64 {
        let mut s = v.to_vec();
        s.sort_by(f32::total_cmp);
        let n = s.len();
        if n % 2 == 1 {
            s[n / 2] as f64
        } else {
            (s[n / 2 - 1] as f64 + s[n / 2] as f64) / 2.0
        }
    }

    #[test]
    fn sampled_median_is_exact_on_hard_inputs() {
        // Large enough for the sampled path; sorted, tied, periodic and spiky inputs.
        let n = 300_001;
        let cases: Vec<(&str, Vec<f32>)> = vec![
            ("sorted", (0..n).map(|i| i as f32).collect()),
            ("reversed", (0..n).map(|i| (n - i) as f32).collect()),
            ("all equal", vec![0.25; n]),
            ("two values", (0..n).map(|i| (i % 2) as f32).collect()),
            (
                "row-periodic",
                (0..n).map(|i| ((i % 1024) as f32).sqrt()).collect(),
            ),
            (
                "mostly zero",
                (0..n)
                    .map(|i| if i % 3 == 0 { i as f32 } else { 0.0 })
                    .collect(),
            ),
            (
                "hashed",
                (0..n)
                    .map(|i| ((i as u64 * 2654435761) % 1_000_003) as f32 * 1e-6)
                    .collect(),
            ),
        ];
        for (name, mut v) in cases {
            for len in [n, n - 1] {
                v.truncate(len);
                assert_eq!(median(&v), median_by_sorting(&v), "{name}, n = {len}");
            }
        }
    }

    #[test]
    fn radix_median_matches_sorting() {
        for n in [1usize, 2, 5, 1000, 4097] {
            let v: Vec<f32> = (0..n)
                .map(|i| ((i * 2654435761usize) % 1000) as f32 * 1e-3 + (i % 7) as f32 * 1e-9)
                .collect();
            assert_eq!(median(&v), median_by_sorting(&v), "n = {n}");
        }
    }

    #[test]
    fn median_of_even_and_odd() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
    }
}
