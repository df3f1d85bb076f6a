//! The inner loop of the core-distance pass ([`super::core_distance`]): approximate (f32)
//! squared distances from a few query points to blocks of points, each compared on the spot
//! with the query's window `[lo, hi]`: below it is counted, inside it is kept, above it is
//! dropped.
//!
//! The approximation only decides which pairs are looked at exactly; the core-distance pass
//! bounds its error and recomputes the pairs that matter in f64, so the result never depends
//! on which kernel ran. The AVX2 (with FMA) version is picked at run time where the CPU has it
//! (AVX-512 measured no faster on the 2-core Zen 4 development machine, and its intrinsics need
//! Rust 1.89); the portable one gives the same windows up to rounding.

use std::ops::Range;

/// Points per block (two AVX2 registers of f32).
pub(super) const LANES: usize = 16;
/// Queries per pass over a block (the caller pads its queries to a multiple of this).
pub(super) const QUERIES: usize = 4;

/// Points in blocks of [`LANES`], f32, dimension-major inside a block (coordinate c of the
/// block's j-th point at `c·LANES + j`); the last block is padded with NaN, which no window
/// holds.
pub(super) struct Blocks {
    data: Vec<f32>,
    dim: usize,
}

impl Blocks {
    /// The rows `rows` of `points` (`dim` values each), multiplied by `scale`.
    pub(super) fn new(dim: usize, rows: impl ExactSizeIterator<Item = usize>, points: &[f64], scale: f64) -> Blocks {
        let blocks = rows.len().div_ceil(LANES);
        let mut data = vec![f32::NAN; blocks * dim * LANES];
        for (i, p) in rows.enumerate() {
            let (b, l) = (i / LANES, i % LANES);
            for c in 0..dim {
                data[b * dim * LANES + c * LANES + l] = (points[p * dim + c] * scale) as f32;
            }
        }
        Blocks { data, dim }
    }

    /// The number of blocks.
    pub(super) fn len(&self) -> usize {
        self.data.len() / (self.dim * LANES).max(1)
    }
}

/// The queries' windows and what the scan found: per query, the number of values below `lo`
/// and the values in `[lo, hi]`, each kept as `value bits << 32 | point` (the block position
/// times [`LANES`] plus the lane), so keys order as the values do.
pub(super) struct Window<'a> {
    pub(super) lo: &'a [f32],
    pub(super) hi: &'a [f32],
    pub(super) below: &'a mut [usize],
    pub(super) kept: &'a mut [Vec<u64>],
}

/// The value of a kept key.
pub(super) fn key_value(key: u64) -> f32 {
    f32::from_bits((key >> 32) as u32)
}

/// The point of a kept key.
pub(super) fn key_point(key: u64) -> usize {
    (key & 0xffff_ffff) as usize
}

fn push_lanes(kept: &mut Vec<u64>, values: &[f32; LANES], mut mask: u32, base: u32) {
    while mask != 0 {
        let l = mask.trailing_zeros();
        kept.push(((values[l as usize].to_bits() as u64) << 32) | (base + l) as u64);
        mask &= mask - 1;
    }
}

/// Which implementation [`scan`] runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Kernel {
    Portable,
    #[cfg(target_arch = "x86_64")]
    Avx2,
}

impl Kernel {
    /// The fastest one this CPU runs.
    pub(super) fn detect() -> Kernel {
        Kernel::available().pop().unwrap_or(Kernel::Portable)
    }

    /// Every one this CPU runs, slowest first.
    pub(super) fn available() -> Vec<Kernel> {
        #[allow(unused_mut)]
        let mut all = vec![Kernel::Portable];
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
                all.push(Kernel::Avx2);
            }
        }
        all
    }
}

/// Scans blocks `range` of `blocks` for the queries `q` (`queries × dim` f32, row-major,
/// `queries` a multiple of [`QUERIES`]), adding to `w`.
pub(super) fn scan(kernel: Kernel, q: &[f32], queries: usize, blocks: &Blocks, range: Range<usize>, w: &mut Window) {
    let dim = blocks.dim;
    assert!(queries.is_multiple_of(QUERIES) && q.len() >= queries * dim && range.end <= blocks.len());
    assert!(w.lo.len() >= queries && w.hi.len() >= queries && w.below.len() >= queries && w.kept.len() >= queries);
    match kernel {
        Kernel::Portable => scan_portable(dim, q, queries, blocks, range, w),
        // SAFETY: `Kernel::available` offers these only on CPUs with the features.
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx2 => unsafe { scan_avx2(dim, q, queries, blocks, range, w) },
    }
}

fn scan_portable(dim: usize, q: &[f32], queries: usize, blocks: &Blocks, range: Range<usize>, w: &mut Window) {
    for b in range {
        let block = &blocks.data[b * dim * LANES..(b + 1) * dim * LANES];
        for r in 0..queries {
            let x = &q[r * dim..(r + 1) * dim];
            let mut acc = [0.0f32; LANES];
            for (c, &xc) in x.iter().enumerate() {
                for (a, &y) in acc.iter_mut().zip(&block[c * LANES..(c + 1) * LANES]) {
                    let t = xc - y;
                    *a += t * t;
                }
            }
            let (lo, hi) = (w.lo[r], w.hi[r]);
            let (mut below, mut inside) = (0usize, 0u32);
            for (l, &d) in acc.iter().enumerate() {
                below += (d < lo) as usize;
                inside |= ((d >= lo && d <= hi) as u32) << l;
            }
            w.below[r] += below;
            push_lanes(&mut w.kept[r], &acc, inside, (b * LANES) as u32);
        }
    }
}

/// # Safety
/// The CPU must have AVX2 and FMA; the slices are as [`scan`] asserts.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn scan_avx2(dim: usize, q: &[f32], queries: usize, blocks: &Blocks, range: Range<usize>, w: &mut Window) {
    use std::arch::x86_64::*;
    let mut values = [0.0f32; LANES];
    for b in range {
        let block = blocks.data[b * dim * LANES..(b + 1) * dim * LANES].as_ptr();
        for qi in (0..queries).step_by(QUERIES) {
            let x = q[qi * dim..(qi + QUERIES) * dim].as_ptr();
            let mut acc = [_mm256_setzero_ps(); 2 * QUERIES];
            for c in 0..dim {
                // SAFETY: `block` holds dim·LANES floats and `x` QUERIES·dim (the slices above).
                unsafe {
                    let ya = _mm256_loadu_ps(block.add(c * LANES));
                    let yb = _mm256_loadu_ps(block.add(c * LANES + 8));
                    for r in 0..QUERIES {
                        let xr = _mm256_set1_ps(*x.add(r * dim + c));
                        let (ta, tb) = (_mm256_sub_ps(xr, ya), _mm256_sub_ps(xr, yb));
                        acc[2 * r] = _mm256_fmadd_ps(ta, ta, acc[2 * r]);
                        acc[2 * r + 1] = _mm256_fmadd_ps(tb, tb, acc[2 * r + 1]);
                    }
                }
            }
            for r in 0..QUERIES {
                let (lo, hi) = (_mm256_set1_ps(w.lo[qi + r]), _mm256_set1_ps(w.hi[qi + r]));
                let (mut below, mut inside) = (0u32, 0u32);
                for h in 0..2 {
                    let a = acc[2 * r + h];
                    let under = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(a, lo)) as u32;
                    let within = _mm256_and_ps(_mm256_cmp_ps::<_CMP_GE_OQ>(a, lo), _mm256_cmp_ps::<_CMP_LE_OQ>(a, hi));
                    below += under.count_ones();
                    inside |= (_mm256_movemask_ps(within) as u32) << (8 * h);
                }
                w.below[qi + r] += below as usize;
                if inside != 0 {
                    // SAFETY: `values` holds LANES floats.
                    unsafe {
                        _mm256_storeu_ps(values.as_mut_ptr(), acc[2 * r]);
                        _mm256_storeu_ps(values.as_mut_ptr().add(8), acc[2 * r + 1]);
                    }
                    push_lanes(&mut w.kept[qi + r], &values, inside, (b * LANES) as u32);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every kernel's values are the squared distances up to f32 rounding, and it counts and
    /// keeps by its values exactly; the points on a grid make many values sit on the windows'
    /// edges.
    #[test]
    fn every_kernel_counts_and_keeps_by_its_values() {
        let (dim, n, queries) = (5, 100, 8);
        let points: Vec<f64> = (0..n * dim).map(|i| ((i * 7919) % 101) as f64 / 13.0 - 3.0).collect();
        let blocks = Blocks::new(dim, 0..n, &points, 0.25);
        let q: Vec<f32> = (0..queries * dim).map(|i| (points[(i * 3) % (n * dim)] * 0.25) as f32).collect();
        for kernel in Kernel::available() {
            let run = |lo: &[f32], hi: &[f32]| {
                let (mut below, mut kept) = (vec![0usize; queries], vec![Vec::new(); queries]);
                let mut w = Window { lo, hi, below: &mut below, kept: &mut kept };
                scan(kernel, &q, queries, &blocks, 0..blocks.len(), &mut w);
                (below, kept)
            };
            // Everything first, to place each query's window between its 25th and 60th values.
            let (none, all) = run(&[f32::NEG_INFINITY; 8], &[f32::INFINITY; 8]);
            assert_eq!(none, vec![0; queries]);
            let (mut lo, mut hi) = (Vec::new(), Vec::new());
            for (r, keys) in all.iter().enumerate() {
                assert_eq!(keys.len(), n, "{kernel:?}: every point once, the padding never");
                for &key in keys {
                    let p = key_point(key);
                    let exact: f64 =
                        (0..dim).map(|c| (q[r * dim + c] as f64 - points[p * dim + c] * 0.25).powi(2)).sum();
                    assert!((key_value(key) as f64 - exact).abs() < 1e-5, "{kernel:?} query {r}, point {p}");
                }
                let mut values: Vec<f32> = keys.iter().map(|&k| key_value(k)).collect();
                values.sort_by(f32::total_cmp);
                lo.push(values[25]);
                hi.push(values[60]);
            }
            let (below, kept) = run(&lo, &hi);
            for r in 0..queries {
                assert_eq!(below[r], all[r].iter().filter(|&&k| key_value(k) < lo[r]).count(), "{kernel:?} query {r}");
                let mut want: Vec<u64> =
                    all[r].iter().copied().filter(|&k| (lo[r]..=hi[r]).contains(&key_value(k))).collect();
                let mut got = kept[r].clone();
                want.sort_unstable();
                got.sort_unstable();
                assert_eq!(got, want, "{kernel:?} query {r}");
            }
        }
    }
}
