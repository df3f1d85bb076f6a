//! Core distances: each point's distance to its k-th nearest point (itself counted), exactly
//! as the per-point k-d tree search [`KdTree::kth_distance`] gives it, but fast for the large k
//! of enap's defaults (k = min_samples ≈ 0.9 % of the steps: 875 at 100,000 steps).
//!
//! In 10 dimensions with k that large a k-d tree cannot prune inside a cluster: every query
//! looks at nearly its whole cluster. So the work is made cheap instead of small. The points
//! are processed a leaf at a time (its points are the queries), in three steps:
//!
//! 1. **A window from a sample.** Against every 16th point in tree order (a stratified sample),
//!    each query's sample ranks around k/16 give a window `[lo, hi]` of squared distances that
//!    holds the k-th nearest with high probability.
//! 2. **One pass over the candidates** (the leaves whose boxes are near enough to the query
//!    leaf's box), in f32 with SIMD ([`super::kernel`]): a pair below the window is counted,
//!    one inside it kept, one above it dropped. Pairs are never sorted, only counted.
//! 3. **Exactly the k-th.** With `below` counted and the kept values, the k-th smallest
//!    approximate value `t` is a selection among a few hundred. The f32 error is bounded
//!    ([`ErrorBound`]), so every pair more than 2E below `t` is surely below the exact k-th,
//!    every pair more than 2E above surely above it; the few in between (usually one) are
//!    recomputed in f64 with the reference arithmetic and the k-th picked among them.
//!
//! When the window misses (the sample was unlucky, about one query in 500) or cannot prove the
//! answer, that query falls back on the exact per-point search. Either way the value is the
//! same float the per-point search gives.

use std::ops::Range;

use rayon::prelude::*;

use super::kdtree::KdTree;
use super::kernel::{self, Blocks, Kernel, Window, LANES, QUERIES};

/// Below this k the per-point k-d tree search is fast (its pruning works) and used instead.
const WINDOWED_FROM_K: usize = 128;
/// Every `SAMPLE_STRIDE`-th point (in tree order) is in the sample.
const SAMPLE_STRIDE: usize = 16;
/// Half-width of a window, in standard deviations of a sample rank.
const WINDOW_SIGMAS: f64 = 2.5;
/// Leaves per parallel task (consecutive leaves share the triangle bound).
const LEAVES_PER_TASK: usize = 32;
/// Sample blocks under one bounding box.
const SAMPLE_GROUP: usize = 2;

/// Core distances in tree order: each point's distance to its `min_samples`-th nearest point
/// (itself included), as the crate's k-d tree query gives it.
pub(super) fn core_distances(tree: &KdTree, min_samples: usize) -> Vec<f64> {
    let k = min_samples.min(tree.len()).max(1);
    if k < WINDOWED_FROM_K {
        per_point(tree, k)
    } else {
        windowed(tree, k, SAMPLE_STRIDE, Kernel::detect())
    }
}

/// The per-point search for every point.
fn per_point(tree: &KdTree, k: usize) -> Vec<f64> {
    (0..tree.len())
        .into_par_iter()
        .map_init(|| (Vec::with_capacity(4 * k.max(32)), Vec::new()), |scratch, pos| tree.kth_distance(pos, k, scratch))
        .collect()
}

/// A bound on |approximate − exact| squared distance, in the scaled units of the f32 pass, for
/// pairs whose exact squared distance is at most `v` ([`ErrorBound::at`]).
///
/// With u = 2⁻²⁴ and η the smallest f32 subnormal: each coordinate (|x| ≤ m) is off by at
/// most u·m + η after conversion, so a difference t̂ = fl(x̂ − ŷ) is off from t by at most
/// α + u|t| with α = 2(u·m + η)(1 + u); summed over the dimensions, |Σt̂² − Σt²| ≤
/// α(2 + 2u)√n·d + nα² + u(2 + u)d² =: e₁; the accumulation (at most two roundings per step)
/// adds γ₂ₙ(d² + e₁). The bound returned is twice that, for the rounding of its own arithmetic.
#[derive(Clone, Copy, Debug)]
struct ErrorBound {
    alpha: f64,
    dim: f64,
    gamma: f64,
}

impl ErrorBound {
    const U: f64 = f32::EPSILON as f64 / 2.0;

    fn new(m: f64, dim: usize) -> Self {
        let eta = f32::from_bits(1) as f64;
        let alpha = 2.0 * (Self::U * m + eta) * (1.0 + Self::U);
        let steps = 2.0 * dim as f64;
        ErrorBound { alpha, dim: dim as f64, gamma: steps * Self::U / (1.0 - steps * Self::U) }
    }

    fn at(&self, v: f64) -> f64 {
        let (u, a) = (Self::U, self.alpha);
        let d = v.max(0.0).sqrt();
        let e1 = a * (2.0 + 2.0 * u) * self.dim.sqrt() * d + self.dim * a * a + u * (2.0 + u) * v;
        2.0 * (e1 + self.gamma * (v + e1) + self.dim * f32::from_bits(1) as f64) + f64::MIN_POSITIVE
    }
}

/// What every leaf's search shares.
struct Context<'a> {
    tree: &'a KdTree,
    k: usize,
    kernel: Kernel,
    /// All points, scaled, in tree order.
    all: Blocks,
    /// The sample (every `stride`-th point), scaled, with a bounding box (unscaled) per
    /// [`SAMPLE_GROUP`] blocks.
    sample: Blocks,
    sample_lo: Vec<f64>,
    sample_hi: Vec<f64>,
    stride: usize,
    /// A power of two that brings every coordinate into [−1, 1] (exact in f64, and safe from
    /// f32 overflow).
    scale: f64,
    error: ErrorBound,
}

/// One task's buffers, reused from leaf to leaf.
#[derive(Default)]
struct Scratch {
    queries: Vec<f32>,
    lo: Vec<f32>,
    hi: Vec<f32>,
    below: Vec<usize>,
    kept: Vec<Vec<u64>>,
    candidates: Vec<Range<usize>>,
    stack: Vec<usize>,
    band: Vec<f64>,
    fallback: (Vec<f64>, Vec<f64>),
}

/// Core distances (tree order) by the windowed method with sample `stride` (1: no sample, the
/// window holds everything) and the given kernel.
fn windowed(tree: &KdTree, k: usize, stride: usize, kernel: Kernel) -> Vec<f64> {
    let dim = tree.dim;
    let m = tree.points.iter().fold(0.0f64, |m, &x| m.max(x.abs()));
    let scale = if m > 0.0 { 2f64.powi(-(m.log2().ceil() as i32)) } else { 1.0 };
    let rows: Vec<usize> = (0..tree.len()).step_by(stride.max(1)).collect();
    let (mut sample_lo, mut sample_hi) = (Vec::new(), Vec::new());
    for group in rows.chunks(SAMPLE_GROUP * LANES) {
        let (mut lo, mut hi) = (vec![f64::INFINITY; dim], vec![f64::NEG_INFINITY; dim]);
        for &p in group {
            for (c, &x) in tree.point(p).iter().enumerate() {
                lo[c] = lo[c].min(x);
                hi[c] = hi[c].max(x);
            }
        }
        sample_lo.extend(lo);
        sample_hi.extend(hi);
    }
    let cx = Context {
        tree,
        k,
        kernel,
        all: Blocks::new(dim, 0..tree.len(), &tree.points, scale),
        sample: Blocks::new(dim, rows.iter().copied(), &tree.points, scale),
        sample_lo,
        sample_hi,
        stride: stride.max(1),
        scale,
        error: ErrorBound::new(m * scale, dim),
    };
    let parts: Vec<Vec<f64>> = tree
        .leaves
        .par_chunks(LEAVES_PER_TASK)
        .map_init(Scratch::default, |s, leaves| {
            let mut out: Vec<f64> = Vec::new();
            let mut prev: Option<(usize, usize)> = None;
            for &leaf in leaves {
                let solved = prev.map(|(id, at)| (id, &out[at..]));
                let found = cx.leaf(leaf, solved, s);
                prev = Some((leaf, out.len()));
                out.extend(found);
            }
            out
        })
        .collect();
    parts.concat()
}

/// The squared distance with the reference arithmetic (summed in dimension order).
fn exact_square(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).fold(0.0, |s, v| s + v)
}

/// The squared distance between two boxes (a lower bound on any of their points' computed
/// squared distances: rounding is monotone).
fn box_gap(lo_a: &[f64], hi_a: &[f64], lo_b: &[f64], hi_b: &[f64]) -> f64 {
    let mut s = 0.0;
    for c in 0..lo_a.len() {
        // Branch-free: at most one of the two differences is positive.
        let gap = (lo_b[c] - hi_a[c]).max(lo_a[c] - hi_b[c]).max(0.0);
        s += gap * gap;
    }
    s
}

/// Keeps the `keep` smallest keys; returns the largest of them.
fn shrink(keys: &mut Vec<u64>, keep: usize) -> u64 {
    keys.select_nth_unstable(keep - 1);
    keys.truncate(keep);
    keys[keep - 1]
}

impl Context<'_> {
    /// The core distances of `leaf`'s points; `solved` is an earlier leaf and its core
    /// distances, for the triangle bound.
    fn leaf(&self, leaf: usize, solved: Option<(usize, &[f64])>, s: &mut Scratch) -> Vec<f64> {
        let tree = self.tree;
        let (dim, k) = (tree.dim, self.k);
        let node = tree.nodes[leaf];
        let b = node.end - node.start;
        let padded = b.div_ceil(QUERIES) * QUERIES;
        s.queries.clear();
        s.queries.extend(tree.points[node.start * dim..node.end * dim].iter().map(|&x| (x * self.scale) as f32));
        s.queries.resize(padded * dim, f32::NAN);
        s.kept.resize_with(padded, Vec::new);
        s.kept.iter_mut().for_each(Vec::clear);
        s.below.clear();
        s.below.resize(padded, 0);
        s.lo.clear();
        s.lo.resize(padded, f32::NEG_INFINITY);
        s.hi.clear();
        s.hi.resize(padded, f32::INFINITY);

        // d_k(q) ≤ d(q, p) + d_k(p) for the solved leaf's points p: no point farther than the
        // largest such bound (exact units, with room for rounding) can be a k-th nearest.
        let mut reach = f64::INFINITY;
        if let Some((p, core)) = solved {
            let start = tree.nodes[p].start;
            let mut worst = 0.0f64;
            for r in 0..b {
                let x = tree.point(node.start + r);
                let best = core
                    .iter()
                    .enumerate()
                    .map(|(j, &c)| exact_square(x, tree.point(start + j)).sqrt() + c)
                    .fold(f64::INFINITY, f64::min);
                worst = worst.max(best);
            }
            let worst = worst * (1.0 + 1e-9) + f64::MIN_POSITIVE;
            reach = worst * worst;
        }
        let (alo, ahi) = tree.node_box(leaf);

        // 1. The window, from the sample ranks around k / stride.
        if self.stride > 1 {
            let mu = k as f64 / self.stride as f64;
            let rank_hi = (mu + WINDOW_SIGMAS * mu.sqrt()).ceil() as usize + 1;
            let rank_lo = (mu - WINDOW_SIGMAS * mu.sqrt()).floor();
            let groups = self.sample_lo.len() / dim;
            for g in 0..groups {
                let (glo, ghi) = (&self.sample_lo[g * dim..(g + 1) * dim], &self.sample_hi[g * dim..(g + 1) * dim]);
                if box_gap(alo, ahi, glo, ghi) > reach {
                    continue;
                }
                let blocks = g * SAMPLE_GROUP..((g + 1) * SAMPLE_GROUP).min(self.sample.len());
                let mut w = Window { lo: &s.lo, hi: &s.hi, below: &mut s.below, kept: &mut s.kept };
                kernel::scan(self.kernel, &s.queries, padded, &self.sample, blocks, &mut w);
                // Only the rank_hi + 1 smallest matter: keep the lists short.
                for r in 0..b {
                    if s.kept[r].len() >= 4 * rank_hi.max(16) {
                        s.hi[r] = kernel::key_value(shrink(&mut s.kept[r], rank_hi + 1));
                    }
                }
            }
            for r in 0..b {
                let keys = &mut s.kept[r];
                let m = keys.len();
                let (mut lo, mut hi) = (f32::NEG_INFINITY, f32::INFINITY);
                if rank_hi < m {
                    keys.select_nth_unstable(rank_hi);
                    hi = kernel::key_value(keys[rank_hi]);
                }
                if rank_lo >= 1.0 && (rank_lo as usize) < rank_hi.min(m) {
                    let at = rank_lo as usize;
                    keys[..rank_hi.min(m)].select_nth_unstable(at);
                    lo = kernel::key_value(keys[at]);
                }
                keys.clear();
                s.lo[r] = lo;
                s.hi[r] = hi;
            }
        }
        // The padding rows keep nothing (NaN compares false).
        s.lo[b..].fill(f32::NAN);
        s.hi[b..].fill(f32::NAN);

        // 2. One pass over the leaves that can hold a pair inside some query's window.
        let widest = s.hi[..b].iter().fold(0.0f64, |m, &h| m.max(h as f64));
        let s2 = self.scale * self.scale;
        let limit = ((widest + self.error.at(2.0 * widest)) / s2 * (1.0 + 1e-9)).min(reach);
        self.candidate_blocks(leaf, limit, &mut s.candidates, &mut s.stack);
        {
            let mut w = Window { lo: &s.lo, hi: &s.hi, below: &mut s.below, kept: &mut s.kept };
            for blocks in &s.candidates {
                kernel::scan(self.kernel, &s.queries, padded, &self.all, blocks.clone(), &mut w);
            }
        }

        // 3. The exact k-th.
        (0..b)
            .map(|r| {
                let pos = node.start + r;
                self.settle(pos, s.below[r], &mut s.kept[r], s.lo[r], s.hi[r], &mut s.band)
                    .unwrap_or_else(|| tree.kth_distance(pos, k, &mut s.fallback))
            })
            .collect()
    }

    /// The blocks (of [`LANES`] points in tree order) that cover the leaves whose boxes are
    /// within squared distance `limit` of `leaf`'s box, as merged ranges. Points the ranges
    /// hold beyond those leaves are harmless: each block is scanned once, and counting a point
    /// that could have been skipped changes nothing.
    fn candidate_blocks(&self, leaf: usize, limit: f64, out: &mut Vec<Range<usize>>, stack: &mut Vec<usize>) {
        let tree = self.tree;
        let (alo, ahi) = tree.node_box(leaf);
        out.clear();
        stack.clear();
        stack.push(0);
        while let Some(id) = stack.pop() {
            let (blo, bhi) = tree.node_box(id);
            if box_gap(alo, ahi, blo, bhi) > limit {
                continue;
            }
            let node = tree.nodes[id];
            if node.left != 0 {
                stack.push(node.right);
                stack.push(node.left);
                continue;
            }
            let (first, end) = (node.start / LANES, node.end.div_ceil(LANES));
            match out.last_mut() {
                Some(last) if first <= last.end => last.end = last.end.max(end),
                _ => out.push(first..end),
            }
        }
    }

    /// The exact core distance of tree position `pos` from its window, or None when the
    /// window does not settle it.
    ///
    /// Let t be the (k − below)-th smallest kept value: the k-th smallest approximate value.
    /// Order statistics move no more than the values, so the exact k-th is within E of t;
    /// a pair whose approximate value is below t − 2E is exactly below the k-th, one above
    /// t + 2E exactly above it. The pairs in between are recomputed exactly and the k-th is
    /// picked among them, after the surely-below ones.
    fn settle(&self, pos: usize, below: usize, kept: &mut [u64], lo: f32, hi: f32, band: &mut Vec<f64>) -> Option<f64> {
        let k = self.k;
        if below >= k || below + kept.len() < k {
            return None;
        }
        let at = k - below - 1;
        kept.select_nth_unstable(at);
        let t = kernel::key_value(kept[at]) as f64;
        let e = self.error.at(2.0 * t);
        let (from, to) = (t - 2.0 * e, t + 2.0 * e);
        // The counted pairs must be surely below, the dropped ones surely above.
        if (lo as f64) > from || (hi as f64) < to {
            return None;
        }
        let x = self.tree.point(pos);
        band.clear();
        let mut surely_below = below;
        for &key in kept.iter() {
            let a = kernel::key_value(key) as f64;
            if a < from {
                surely_below += 1;
            } else if a <= to {
                band.push(exact_square(x, self.tree.point(kernel::key_point(key))));
            }
        }
        if surely_below >= k || surely_below + band.len() < k {
            return None;
        }
        let (_, v, _) = band.select_nth_unstable_by(k - surely_below - 1, f64::total_cmp);
        Some(v.sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Brute force: every pair, the reference arithmetic, the k-th smallest.
    fn brute(data: &[f64], dim: usize, k: usize) -> Vec<f64> {
        let n = data.len() / dim;
        (0..n)
            .map(|i| {
                let x = &data[i * dim..(i + 1) * dim];
                let mut d: Vec<f64> = (0..n).map(|j| exact_square(x, &data[j * dim..(j + 1) * dim]).sqrt()).collect();
                d.sort_by(f64::total_cmp);
                d[k.min(n) - 1]
            })
            .collect()
    }

    /// Blobs on a coarse grid (ties), duplicated points, and a few far outliers.
    fn awkward(n: usize, dim: usize, seed: u64, grid: f64) -> Vec<f64> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut data: Vec<f64> = Vec::with_capacity(n * dim);
        for i in 0..n {
            if i % 9 == 4 {
                // A copy of an earlier point.
                let j = rng.random_range(0..i);
                let row: Vec<f64> = data[j * dim..(j + 1) * dim].to_vec();
                data.extend(row);
                continue;
            }
            let centre = (i % 3) as f64 * 4.0;
            let far = if i % 97 == 0 { 1e3 } else { 1.0 };
            for _ in 0..dim {
                let v = far * (centre + rng.random_range(-2.0..2.0));
                data.push((v / grid).round() * grid);
            }
        }
        data
    }

    /// The windowed core distances are the brute-force ones, float for float, with every
    /// kernel, with and without a sample (stride 1 keeps every pair), on ties and duplicates.
    #[test]
    fn windowed_core_distances_are_the_brute_force_ones() {
        for (seed, dim, grid, k) in [(1u64, 3usize, 0.25, 20usize), (2, 5, 1e-9, 33), (3, 2, 0.5, 40)] {
            let data = awkward(360, dim, seed, grid);
            let tree = KdTree::new(&data, dim);
            let want = brute(&data, dim, k);
            for kernel in Kernel::available() {
                for stride in [1, 3, 8] {
                    let got = windowed(&tree, k, stride, kernel);
                    for (pos, &i) in tree.index.iter().enumerate() {
                        assert_eq!(got[pos], want[i as usize], "seed {seed} {kernel:?} stride {stride} point {i}");
                    }
                }
            }
        }
    }

    /// The error bound holds on a worst case by hand (coordinates near ±1, ten dimensions)
    /// and is narrow enough to leave about one pair per query to recompute.
    #[test]
    fn the_error_bound_covers_the_f32_rounding() {
        let e = ErrorBound::new(1.0, 10);
        let (x, y) = (vec![0.999_999_9f64; 10], vec![-0.999_999_7f64; 10]);
        let exact = exact_square(&x, &y);
        let approx: f32 = x.iter().zip(&y).map(|(&a, &b)| ((a as f32) - (b as f32)).powi(2)).sum();
        assert!(((approx as f64) - exact).abs() <= e.at(exact), "{approx} vs {exact}");
        assert!(e.at(exact) < 1e-4 * exact, "the bound is tight enough to be useful");
    }
}
