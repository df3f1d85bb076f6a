//! The k-d tree behind enap's HDBSCAN: points in tree order, bounding boxes per node, and the
//! exact per-point searches (k-th nearest distance, nearest point) that the faster passes in
//! [`super::core_distance`] fall back on.

/// Points per k-d tree leaf.
const LEAF_SIZE: usize = 24;

/// A k-d tree over the points, which it holds in its own (tree) order.
pub(super) struct KdTree {
    pub(super) dim: usize,
    /// The points, row-major, in tree order.
    pub(super) points: Vec<f64>,
    /// Tree position → the point's index in the input.
    pub(super) index: Vec<u32>,
    /// Nodes; 0 is the root.
    pub(super) nodes: Vec<Node>,
    /// Bounding boxes, `dim` values per node.
    pub(super) lo: Vec<f64>,
    pub(super) hi: Vec<f64>,
    /// The points again, each leaf's block dimension-major (coordinate c of the leaf's j-th
    /// point at `start·dim + c·len + j`), so a leaf's distances are computed side by side.
    pub(super) columns: Vec<f64>,
    /// The largest leaf.
    pub(super) max_leaf: usize,
    /// The leaves (node numbers) in tree order.
    pub(super) leaves: Vec<usize>,
    /// The widest vector instructions [`KdTree::leaf_squares`] may use.
    wide: Wide,
}

/// Vector instructions for the exact leaf distances (the same floats with any of them: no
/// fused multiply-add, the same sum order).
#[derive(Clone, Copy, Debug)]
enum Wide {
    No,
    #[cfg(target_arch = "x86_64")]
    Avx2,
}

impl Wide {
    fn detect() -> Wide {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                return Wide::Avx2;
            }
        }
        Wide::No
    }
}

/// `out[j]` = the squared distance from `x` to the j-th point of a dimension-major `block`.
#[inline(always)]
fn squares(x: &[f64], block: &[f64], out: &mut [f64]) {
    let len = out.len();
    out.fill(0.0);
    for (c, &v) in x.iter().enumerate() {
        for (o, &y) in out.iter_mut().zip(&block[c * len..(c + 1) * len]) {
            let t = v - y;
            *o += t * t;
        }
    }
}

/// [`squares`] compiled for AVX2.
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn squares_avx2(x: &[f64], block: &[f64], out: &mut [f64]) {
    squares(x, block, out)
}

#[derive(Clone, Copy, Debug)]
pub(super) struct Node {
    /// The node's points are tree positions `start..end`.
    pub(super) start: usize,
    pub(super) end: usize,
    /// Children (0: a leaf).
    pub(super) left: usize,
    pub(super) right: usize,
}

impl KdTree {
    pub(super) fn new(data: &[f64], dim: usize) -> Self {
        let n = data.len() / dim;
        let mut order: Vec<u32> = (0..n as u32).collect();
        let mut tree = KdTree {
            dim,
            points: Vec::new(),
            index: Vec::new(),
            nodes: Vec::new(),
            lo: Vec::new(),
            hi: Vec::new(),
            columns: Vec::new(),
            max_leaf: 0,
            leaves: Vec::new(),
            wide: Wide::detect(),
        };
        tree.build(data, &mut order, 0, n);
        tree.points = order.iter().flat_map(|&i| &data[i as usize * dim..(i as usize + 1) * dim]).copied().collect();
        tree.index = order;
        tree.columns = vec![0.0; tree.points.len()];
        for node in tree.nodes.iter().filter(|node| node.left == 0) {
            let len = node.end - node.start;
            tree.max_leaf = tree.max_leaf.max(len);
            for j in 0..len {
                for c in 0..dim {
                    tree.columns[node.start * dim + c * len + j] = tree.points[(node.start + j) * dim + c];
                }
            }
        }
        // Nodes are numbered depth first, so the leaves come in tree order.
        tree.leaves = (0..tree.nodes.len()).filter(|&id| tree.nodes[id].left == 0).collect();
        tree
    }

    /// Node `id`'s bounding box: its low and high corners.
    pub(super) fn node_box(&self, id: usize) -> (&[f64], &[f64]) {
        (&self.lo[id * self.dim..(id + 1) * self.dim], &self.hi[id * self.dim..(id + 1) * self.dim])
    }

    /// Builds the node for input indices `order[start..end]`, splitting at the median of the
    /// widest dimension; returns its number.
    fn build(&mut self, data: &[f64], order: &mut [u32], start: usize, end: usize) -> usize {
        let d = self.dim;
        let id = self.nodes.len();
        self.nodes.push(Node { start, end, left: 0, right: 0 });
        let (mut lo, mut hi) = (vec![f64::INFINITY; d], vec![f64::NEG_INFINITY; d]);
        for &i in &order[start..end] {
            for (c, &x) in data[i as usize * d..(i as usize + 1) * d].iter().enumerate() {
                lo[c] = lo[c].min(x);
                hi[c] = hi[c].max(x);
            }
        }
        let widest = (0..d).max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])).then(b.cmp(&a))).unwrap_or(0);
        let spread = hi[widest] - lo[widest];
        self.lo.extend(&lo);
        self.hi.extend(&hi);
        if end - start > LEAF_SIZE && spread > 0.0 {
            let mid = start + (end - start) / 2;
            let coord = |i: &u32| data[*i as usize * d + widest];
            order[start..end].select_nth_unstable_by(mid - start, |a, b| coord(a).total_cmp(&coord(b)).then(a.cmp(b)));
            let left = self.build(data, order, start, mid);
            let right = self.build(data, order, mid, end);
            self.nodes[id].left = left;
            self.nodes[id].right = right;
        }
        id
    }

    pub(super) fn len(&self) -> usize {
        self.index.len()
    }

    pub(super) fn point(&self, pos: usize) -> &[f64] {
        &self.points[pos * self.dim..(pos + 1) * self.dim]
    }

    /// The squared distances from `x` to the points of leaf `node`, into `out`, each summed in
    /// dimension order (as the `hdbscan` crate sums them, so the square roots are its distances).
    pub(super) fn leaf_squares<'b>(&self, node: Node, x: &[f64], out: &'b mut [f64]) -> &'b [f64] {
        let len = node.end - node.start;
        let block = &self.columns[node.start * self.dim..node.end * self.dim];
        let out = &mut out[..len];
        match self.wide {
            // SAFETY: `wide` is set only where the CPU has the feature.
            #[cfg(target_arch = "x86_64")]
            Wide::Avx2 => unsafe { squares_avx2(x, block, out) },
            Wide::No => squares(x, block, out),
        }
        out
    }

    /// The square of [`KdTree::box_distance`].
    pub(super) fn box_square(&self, node: usize, x: &[f64]) -> f64 {
        let (lo, hi) = (&self.lo[node * self.dim..][..self.dim], &self.hi[node * self.dim..][..self.dim]);
        let mut s = 0.0;
        for ((&v, &l), &h) in x.iter().zip(lo).zip(hi) {
            // l − v where v < l, v − h where v > h, else 0 (branch-free, the same floats).
            let gap = (l - v).max(v - h).max(0.0);
            s += gap * gap;
        }
        s
    }

    /// A lower bound on the distance from `x` to any point of `node` (never above the computed
    /// distance: rounding is monotone, so pruning on it loses no tie).
    pub(super) fn box_distance(&self, node: usize, x: &[f64]) -> f64 {
        self.box_square(node, x).sqrt()
    }

    /// The distance from tree position `pos` to its `k`-th nearest point, itself counted.
    pub(super) fn kth_distance(&self, pos: usize, k: usize, scratch: &mut (Vec<f64>, Vec<f64>)) -> f64 {
        let (kept, squares) = scratch;
        kept.clear();
        squares.resize(self.max_leaf, 0.0);
        let mut limit = f64::INFINITY;
        self.knn(0, self.point(pos), k, kept, &mut limit, squares);
        // The k-th smallest square root is the square root of the k-th smallest square.
        let (_, kth, _) = kept.select_nth_unstable_by(k - 1, f64::total_cmp);
        kth.sqrt()
    }

    /// Gathers squared distances from `x` below `limit` into `kept`; whenever `kept` holds
    /// 2k of them it is cut to its k smallest and `limit` drops to the largest of those (a
    /// selection instead of a heap: O(1) per distance).
    fn knn(&self, node: usize, x: &[f64], k: usize, kept: &mut Vec<f64>, limit: &mut f64, squares: &mut [f64]) {
        let n = self.nodes[node];
        if n.left == 0 {
            for &d in self.leaf_squares(n, x, squares) {
                if d < *limit {
                    kept.push(d);
                }
            }
            if kept.len() >= 2 * k.max(32) {
                kept.select_nth_unstable_by(k - 1, f64::total_cmp);
                kept.truncate(k);
                *limit = kept[..k].iter().copied().fold(f64::NEG_INFINITY, f64::max);
            }
            return;
        }
        let (a, b) = (self.box_square(n.left, x), self.box_square(n.right, x));
        let (first, fa, second, fb) = if a <= b { (n.left, a, n.right, b) } else { (n.right, b, n.left, a) };
        for (child, bound) in [(first, fa), (second, fb)] {
            if bound < *limit {
                self.knn(child, x, k, kept, limit, squares);
            }
        }
    }
}

impl KdTree {
    /// The input index of the point nearest to `x` (ties: the lower index).
    pub(super) fn nearest(&self, x: &[f64], squares: &mut [f64]) -> usize {
        let mut best = (f64::INFINITY, u32::MAX);
        self.nearest_in(0, x, &mut best, squares);
        best.1 as usize
    }

    fn nearest_in(&self, node: usize, x: &[f64], best: &mut (f64, u32), squares: &mut [f64]) {
        let n = self.nodes[node];
        if n.left == 0 {
            for (j, &d) in self.leaf_squares(n, x, squares).iter().enumerate() {
                let i = self.index[n.start + j];
                if d < best.0 || (d == best.0 && i < best.1) {
                    *best = (d, i);
                }
            }
            return;
        }
        let (a, b) = (self.box_square(n.left, x), self.box_square(n.right, x));
        let (first, fa, second, fb) = if a <= b { (n.left, a, n.right, b) } else { (n.right, b, n.left, a) };
        for (child, bound) in [(first, fa), (second, fb)] {
            if bound <= best.0 {
                self.nearest_in(child, x, best, squares);
            }
        }
    }
}
