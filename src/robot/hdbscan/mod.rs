//! HDBSCAN for the symbolizer: core distances from a k-d tree, the mutual-reachability minimum
//! spanning tree by Borůvka's algorithm over the same tree, then the condensed tree and the
//! cluster selection.
//!
//! Use it through [`crate::robot::SymbolizerConfig::fit`]. It gives the labels the `hdbscan`
//! crate (0.12, which enap used before) gives, in O(n log n)-ish time instead of that crate's
//! O(n²) Prim's algorithm: 100,000 steps take seconds, not minutes. How it keeps the crate's
//! answer:
//!
//! - core distances and edge weights are computed with the same arithmetic (Euclidean distance
//!   summed in dimension order; mutual reachability `max(core_a, core_b, d(a, b))`), so every
//!   weight is the same float;
//! - the crate builds its single-linkage tree from the order in which Prim's algorithm, started
//!   at step 0 and taking the lowest step number among equal keys, adds the steps. Here Prim's
//!   algorithm runs on the Borůvka tree (n − 1 edges instead of n² pairs) with the same rule,
//!   which visits the steps in the same order unless a step at the current minimum key is
//!   reachable at exactly that key only through a pair that is not a tree edge (an exact tie in
//!   mutual reachability between two different pairs). Such ties change the result only when
//!   several merges happen at exactly the same distance and decide which side a tied step falls
//!   into (see the book's robot-logs chapter);
//! - the condensed tree, the stabilities (summed in the same order) and the ε rule are the
//!   crate's, with one difference: the crate walks its selected clusters in hash-map order
//!   before applying ε, which, when two selected clusters below ε sit in one branch, can keep
//!   a different set from run to run; here they are walked by cluster number, so the answer is
//!   always the same.

use std::cmp::Ordering;
use std::collections::{BinaryHeap, VecDeque};
use std::sync::atomic::{AtomicU64, Ordering as AtomicOrdering};

use rayon::prelude::*;

use core_distance::core_distances;
use kdtree::KdTree;

mod core_distance;
mod kdtree;
mod kernel;

/// HDBSCAN's parameters (no single cluster, no maximum cluster size).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Params {
    /// Smallest cluster reported.
    pub min_cluster_size: usize,
    /// Neighbours (the point itself included) behind a core distance.
    pub min_samples: usize,
    /// Cluster selection ε (0: none).
    pub epsilon: f64,
}

/// The Euclidean distance, summed exactly as the `hdbscan` crate sums it (the reference
/// [`KdTree::leaf_squares`] keeps to).
#[cfg(test)]
fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).fold(0.0, |s, v| s + v).sqrt()
}

/// A float ordered by `total_cmp` (the values here are finite and non-negative).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Key(f64);
impl Eq for Key {}
impl PartialOrd for Key {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Key {
    fn cmp(&self, other: &Self) -> Ordering {
        self.0.total_cmp(&other.0)
    }
}

/// For each query point, the index of its nearest point of `data` (`n × dim`, row-major;
/// ties: the lower index).
pub(crate) fn nearest<'q>(data: &[f64], dim: usize, queries: impl Iterator<Item = &'q [f64]>) -> Vec<usize> {
    let tree = KdTree::new(data, dim);
    let queries: Vec<&[f64]> = queries.collect();
    queries.par_iter().map_init(|| vec![0.0; tree.max_leaf], |squares, x| tree.nearest(x, squares)).collect()
}

/// A mutual-reachability edge between two input indices.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Edge {
    pub a: u32,
    pub b: u32,
    pub weight: f64,
}

/// Union-find over tree positions (path halving, union by size).
struct Components {
    parent: Vec<u32>,
    size: Vec<u32>,
}

impl Components {
    fn new(n: usize) -> Self {
        Components { parent: (0..n as u32).collect(), size: vec![1; n] }
    }
    fn find(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let p = self.parent[x as usize];
            self.parent[x as usize] = self.parent[p as usize];
            x = self.parent[x as usize];
        }
        x
    }
    fn union(&mut self, a: u32, b: u32) -> bool {
        let (mut a, mut b) = (self.find(a), self.find(b));
        if a == b {
            return false;
        }
        if self.size[a as usize] < self.size[b as usize] {
            std::mem::swap(&mut a, &mut b);
        }
        self.parent[b as usize] = a;
        self.size[a as usize] += self.size[b as usize];
        true
    }
}

/// The best edge a search has found: weight, then the partner's input index.
#[derive(Clone, Copy, Debug)]
struct Best {
    weight: f64,
    partner: u32,
    pos: usize,
}

/// The minimum spanning tree of the mutual reachability graph, by Borůvka's algorithm: every
/// round, each component takes its lightest edge out. A point's search stops at the first edge
/// of weight `core_p` in its (fixed) search order, else takes its lightest by (weight, partner
/// index); a component takes its points' lightest by (weight, smaller index, larger index).
/// No choice depends on thread timing, so the tree is always the same one.
fn boruvka(tree: &KdTree, core: &[f64]) -> Vec<Edge> {
    let n = tree.len();
    let mut comps = Components::new(n);
    let mut edges = Vec::with_capacity(n.saturating_sub(1));
    // The smallest core distance under each node: no edge into it is lighter.
    let mut min_core = vec![f64::INFINITY; tree.nodes.len()];
    for id in (0..tree.nodes.len()).rev() {
        let node = tree.nodes[id];
        min_core[id] = if node.left == 0 {
            core[node.start..node.end].iter().copied().fold(f64::INFINITY, f64::min)
        } else {
            min_core[node.left].min(min_core[node.right])
        };
    }
    const MIXED: u32 = u32::MAX;
    while edges.len() + 1 < n {
        let comp: Vec<u32> = (0..n as u32).map(|p| comps.find(p)).collect();
        // A node whose points are all in one component is skipped by that component's searches.
        let mut node_comp = vec![MIXED; tree.nodes.len()];
        for id in (0..tree.nodes.len()).rev() {
            let node = tree.nodes[id];
            node_comp[id] = if node.left == 0 {
                let c = comp[node.start];
                if comp[node.start..node.end].iter().all(|&x| x == c) {
                    c
                } else {
                    MIXED
                }
            } else if node_comp[node.left] == node_comp[node.right] {
                node_comp[node.left]
            } else {
                MIXED
            };
        }
        // Each component's lightest edge so far (f64 bits; non-negative floats order as integers).
        let bound: Vec<AtomicU64> = (0..n).map(|_| AtomicU64::new(f64::INFINITY.to_bits())).collect();
        let search = Search { tree, core, comp: &comp, node_comp: &node_comp, min_core: &min_core, bound: &bound };
        let found: Vec<Option<Best>> = (0..n)
            .into_par_iter()
            .map_init(
                || vec![0.0; tree.max_leaf],
                |squares, p| {
                    let c = comp[p];
                    let mut best: Option<Best> = None;
                    search.run(0, p, &mut best, squares);
                    if let Some(b) = best {
                        bound[c as usize].fetch_min(b.weight.to_bits(), AtomicOrdering::Relaxed);
                    }
                    best
                },
            )
            .collect();
        // Per component: the lightest edge by (weight, smaller index, larger index), with the
        // tree positions of its ends.
        let mut pick: Vec<Option<Pick>> = vec![None; n];
        for (p, b) in found.iter().enumerate() {
            let Some(b) = b else { continue };
            let (i, j) = (tree.index[p], b.partner);
            let cand = (b.weight, i.min(j), i.max(j), p, b.pos);
            let slot = &mut pick[comp[p] as usize];
            let better = match slot {
                None => true,
                Some(cur) => (Key(cand.0), cand.1, cand.2) < (Key(cur.0), cur.1, cur.2),
            };
            if better {
                *slot = Some(cand);
            }
        }
        let before = edges.len();
        for (w, a, b, p, q) in pick.into_iter().flatten() {
            if comps.union(p as u32, q as u32) {
                edges.push(Edge { a, b, weight: w });
            }
        }
        assert!(edges.len() > before, "Borůvka adds an edge every round while the graph is split");
    }
    edges
}

/// A component's lightest edge: weight, smaller and larger input index, the ends' tree positions.
type Pick = (f64, u32, u32, usize, usize);

/// One point's search for its lightest edge to another component.
struct Search<'a> {
    tree: &'a KdTree,
    core: &'a [f64],
    comp: &'a [u32],
    node_comp: &'a [u32],
    min_core: &'a [f64],
    bound: &'a [AtomicU64],
}

impl Search<'_> {
    fn limit(&self, c: u32, best: &Option<Best>) -> f64 {
        let shared = f64::from_bits(self.bound[c as usize].load(AtomicOrdering::Relaxed));
        best.map_or(shared, |b| b.weight.min(shared))
    }

    /// Searches `node` for `p`'s lightest edge out of its component; true once an edge of
    /// weight `core_p` (the least any edge of `p` can weigh) is found, which ends the search.
    fn run(&self, node: usize, p: usize, best: &mut Option<Best>, squares: &mut [f64]) -> bool {
        let tree = self.tree;
        let c = self.comp[p];
        let x = tree.point(p);
        let core_p = self.core[p];
        let n = tree.nodes[node];
        if n.left == 0 {
            let squares = tree.leaf_squares(n, x, squares);
            for (j, &d2) in squares.iter().enumerate() {
                let q = n.start + j;
                if self.comp[q] == c {
                    continue;
                }
                let core_q = self.core[q];
                let limit = self.limit(c, best);
                // Strictly above the limit cannot win; equal can (a lower index breaks the tie).
                if core_q > limit {
                    continue;
                }
                let w = core_p.max(core_q).max(d2.sqrt());
                let partner = tree.index[q];
                let better = match best {
                    None => w <= limit,
                    Some(b) => w < b.weight || (w == b.weight && partner < b.partner),
                };
                if better {
                    *best = Some(Best { weight: w, partner, pos: q });
                    if w == core_p {
                        return true;
                    }
                }
            }
            return false;
        }
        let lower = |child: usize| core_p.max(self.min_core[child]).max(tree.box_distance(child, x));
        let (a, b) = (lower(n.left), lower(n.right));
        let (first, fa, second, fb) = if a <= b { (n.left, a, n.right, b) } else { (n.right, b, n.left, a) };
        for (child, bound) in [(first, fa), (second, fb)] {
            if self.node_comp[child] != c && bound <= self.limit(c, best) && self.run(child, p, best, squares) {
                return true;
            }
        }
        false
    }
}

/// The order in which Prim's algorithm, started at input 0 and taking the lowest input index
/// among equal keys, adds the points, run over the spanning tree `edges`: the edges
/// (previously added point, added point, its key), as the `hdbscan` crate records them.
fn prim_order(n: usize, edges: &[Edge]) -> Vec<Edge> {
    let mut degree = vec![0usize; n + 1];
    for e in edges {
        degree[e.a as usize + 1] += 1;
        degree[e.b as usize + 1] += 1;
    }
    for i in 0..n {
        degree[i + 1] += degree[i];
    }
    let mut fill = degree.clone();
    let mut adjacent = vec![(0u32, 0.0f64); 2 * edges.len()];
    for e in edges {
        adjacent[fill[e.a as usize]] = (e.b, e.weight);
        fill[e.a as usize] += 1;
        adjacent[fill[e.b as usize]] = (e.a, e.weight);
        fill[e.b as usize] += 1;
    }
    let mut added = vec![false; n];
    let mut heap: BinaryHeap<std::cmp::Reverse<(Key, u32)>> = BinaryHeap::new();
    let mut path = Vec::with_capacity(n.saturating_sub(1));
    let mut last = 0u32;
    added[0] = true;
    let push_from = |v: u32, heap: &mut BinaryHeap<std::cmp::Reverse<(Key, u32)>>, added: &[bool]| {
        for &(u, w) in &adjacent[degree[v as usize]..degree[v as usize + 1]] {
            if !added[u as usize] {
                heap.push(std::cmp::Reverse((Key(w), u)));
            }
        }
    };
    push_from(0, &mut heap, &added);
    while let Some(std::cmp::Reverse((Key(w), v))) = heap.pop() {
        if added[v as usize] {
            continue;
        }
        added[v as usize] = true;
        path.push(Edge { a: last, b: v, weight: w });
        last = v;
        push_from(v, &mut heap, &added);
    }
    path
}

/// The minimum spanning tree's edges (input indices) of the mutual reachability graph of
/// `data` (`n × dim`, row-major) with core distances from `min_samples` neighbours.
pub(crate) fn spanning_tree(data: &[f64], dim: usize, min_samples: usize) -> Vec<Edge> {
    let tree = KdTree::new(data, dim);
    let core = core_distances(&tree, min_samples);
    boruvka(&tree, &core)
}

/// HDBSCAN labels of `data` (`n × dim`, row-major, n ≥ 2): a cluster number per point, −1 for
/// noise, numbered like the `hdbscan` crate numbers them.
pub(crate) fn labels(data: &[f64], dim: usize, params: &Params) -> Vec<i32> {
    let n = data.len() / dim;
    assert!(n >= 2 && params.min_cluster_size >= 2 && params.min_samples >= 1);
    let mst = spanning_tree(data, dim, params.min_samples);
    let mut path = prim_order(n, &mst);
    path.sort_by(|a, b| a.weight.total_cmp(&b.weight));
    let linkage = single_linkage(n, &path);
    let condensed = condense(n, &linkage, params.min_cluster_size);
    let winners = select(n, &condensed, params.epsilon);
    label(n, &condensed, &winners)
}

/// A merge of the single-linkage tree: node `n + i` for the i-th merge.
struct Merge {
    left: usize,
    right: usize,
    distance: f64,
    size: usize,
}

/// The single-linkage tree from edges sorted by weight (equal weights in the given order).
fn single_linkage(n: usize, sorted: &[Edge]) -> Vec<Merge> {
    // Every node's current top-most ancestor label: 0..n points, n.. merges.
    let mut parent: Vec<usize> = (0..2 * n - 1).collect();
    let mut size = vec![1usize; 2 * n - 1];
    let root = |parent: &mut [usize], mut x: usize| {
        let mut r = x;
        while parent[r] != r {
            r = parent[r];
        }
        while parent[x] != r {
            let next = parent[x];
            parent[x] = r;
            x = next;
        }
        r
    };
    let mut merges = Vec::with_capacity(n - 1);
    for (i, e) in sorted.iter().enumerate() {
        let (l, r) = (root(&mut parent, e.a as usize), root(&mut parent, e.b as usize));
        let label = n + i;
        size[label] = size[l] + size[r];
        parent[l] = label;
        parent[r] = label;
        merges.push(Merge { left: l, right: r, distance: e.weight, size: size[label] });
    }
    merges
}

/// A node of the condensed tree: a point (id < n) or a cluster (id > n) and the cluster it
/// leaves, at λ = 1 / distance.
#[derive(Clone, Copy, Debug)]
struct Condensed {
    id: usize,
    parent: usize,
    lambda: f64,
    size: usize,
}

/// The node ids under `root` of the single-linkage tree, breadth first.
fn breadth_first(n: usize, linkage: &[Merge], root: usize, out: &mut Vec<usize>) {
    out.clear();
    let mut queue = VecDeque::from([root]);
    while let Some(id) = queue.pop_front() {
        out.push(id);
        if id >= n {
            queue.push_back(linkage[id - n].left);
            queue.push_back(linkage[id - n].right);
        }
    }
}

/// The condensed tree, in the crate's order: the single-linkage tree walked breadth first from
/// the root (cluster n); a split into two parts of at least `min_cluster_size` makes two new
/// clusters, a smaller part's points fall out of the cluster at that λ.
fn condense(n: usize, linkage: &[Merge], min_cluster_size: usize) -> Vec<Condensed> {
    let top = 2 * (n - 1);
    let mut order = Vec::new();
    breadth_first(n, linkage, top, &mut order);
    let mut relabel = vec![0usize; top + 1];
    relabel[top] = n;
    let mut next = n + 1;
    let mut visited = vec![false; top + 1];
    let mut tree = Vec::with_capacity(2 * n);
    let mut below = Vec::new();
    let size = |id: usize| if id < n { 1 } else { linkage[id - n].size };
    for &id in &order {
        if visited[id] || id < n {
            continue;
        }
        let m = &linkage[id - n];
        let lambda = if m.distance > 0.0 { 1.0 / m.distance } else { f64::INFINITY };
        let (ls, rs) = (size(m.left), size(m.right));
        let cluster = relabel[id];
        let mut fall_out = |child: usize, tree: &mut Vec<Condensed>, visited: &mut [bool]| {
            breadth_first(n, linkage, child, &mut below);
            for &c in &below {
                if c < n {
                    tree.push(Condensed { id: c, parent: cluster, lambda, size: 1 });
                }
                visited[c] = true;
            }
        };
        match (ls >= min_cluster_size, rs >= min_cluster_size) {
            (true, true) => {
                for (child, s) in [(m.left, ls), (m.right, rs)] {
                    relabel[child] = next;
                    next += 1;
                    tree.push(Condensed { id: relabel[child], parent: cluster, lambda, size: s });
                }
            }
            (false, false) => {
                fall_out(m.left, &mut tree, &mut visited);
                fall_out(m.right, &mut tree, &mut visited);
            }
            (false, true) => {
                relabel[m.right] = cluster;
                fall_out(m.left, &mut tree, &mut visited);
            }
            (true, false) => {
                relabel[m.left] = cluster;
                fall_out(m.right, &mut tree, &mut visited);
            }
        }
    }
    tree
}

/// The selected clusters (sorted by id), by excess of mass, then the ε rule.
fn select(n: usize, tree: &[Condensed], epsilon: f64) -> Vec<usize> {
    let lower = n + 1;
    let clusters = tree.len() - n;
    let upper = lower + clusters;
    // Per cluster (id − n): birth λ, parent, children clusters in tree order.
    let slots = clusters + 1;
    let mut birth = vec![None; slots];
    let mut parent = vec![None; slots];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); slots];
    for node in tree.iter().filter(|t| t.id >= n) {
        birth[node.id - n] = Some(node.lambda);
        parent[node.id - n] = Some(node.parent);
        children[node.parent - n].push(node.id);
    }
    let birth_of = |c: usize| if c == n { 0.0 } else { birth[c - n].unwrap_or(0.0) };
    let mut stability = vec![0.0f64; slots];
    for node in tree {
        stability[node.parent - n] += (node.lambda - birth_of(node.parent)) * node.size as f64;
    }
    let mut chosen = vec![false; slots];
    let descendants = |c: usize, out: &mut Vec<usize>| {
        out.clear();
        let mut queue = VecDeque::from([c]);
        while let Some(x) = queue.pop_front() {
            for &child in &children[x - n] {
                out.push(child);
                queue.push_back(child);
            }
        }
    };
    let mut below = Vec::new();
    for c in (lower..upper).rev() {
        let combined = children[c - n].iter().map(|&k| stability[k - n]).fold(0.0, |s, v| s + v);
        if stability[c - n] > combined {
            chosen[c - n] = true;
            descendants(c, &mut below);
            for &d in &below {
                chosen[d - n] = false;
            }
        } else {
            stability[c - n] = combined;
        }
    }
    let mut winners: Vec<usize> = (lower..upper).filter(|&c| chosen[c - n]).collect();
    if epsilon != 0.0 && clusters > 0 {
        // A cluster born below ε (1/λ < ε) gives way to its first ancestor born above ε.
        let eps_of = |c: usize| birth[c - n].map_or(epsilon - 1.0, |l| 1.0 / l);
        let mut processed = vec![false; slots];
        let mut kept = Vec::with_capacity(winners.len());
        for &c in &winners {
            if eps_of(c) < epsilon {
                if processed[c - n] {
                    continue;
                }
                let mut current = c;
                let winner = loop {
                    let up = parent[current - n].unwrap_or(n);
                    if up == n {
                        break current;
                    }
                    if eps_of(up) > epsilon {
                        break up;
                    }
                    current = up;
                };
                kept.push(winner);
                descendants(winner, &mut below);
                for &d in &below {
                    if d != winner {
                        processed[d - n] = true;
                    }
                }
            } else {
                kept.push(c);
            }
        }
        winners = kept;
    }
    winners.sort_unstable();
    winners
}

/// Labels: the i-th winner's points get i (a later winner overwrites an earlier one's), the
/// rest −1.
fn label(n: usize, tree: &[Condensed], winners: &[usize]) -> Vec<i32> {
    let slots = tree.len() - n + 1;
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); slots];
    for node in tree {
        children[node.parent - n].push(node.id);
    }
    let mut labels = vec![-1i32; n];
    for (i, &w) in winners.iter().enumerate() {
        let mut queue = VecDeque::from([w]);
        while let Some(c) = queue.pop_front() {
            for &x in &children[c - n] {
                if x < n {
                    labels[x] = i as i32;
                } else {
                    queue.push_back(x);
                }
            }
        }
    }
    labels
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::{Rng, SeedableRng};

    /// `n` points in `dim` dimensions: a few Gaussian-ish blobs plus uniform scatter, rounded
    /// to a grid of `grid` so that equal distances (ties) occur.
    fn points(n: usize, dim: usize, seed: u64, grid: f64) -> Vec<f64> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let centres: Vec<Vec<f64>> = (0..3).map(|_| (0..dim).map(|_| rng.random_range(-6.0..6.0)).collect()).collect();
        let mut data = Vec::with_capacity(n * dim);
        for i in 0..n {
            let scatter = i % 7 == 0;
            let c = &centres[i % 3];
            for &x in c {
                let v = if scatter { rng.random_range(-9.0..9.0) } else { x + rng.random_range(-1.0..1.0) };
                data.push((v / grid).round() * grid);
            }
        }
        data
    }

    /// Labels renumbered by first appearance (the symbolizer's numbering; the crate numbers
    /// clusters by their place in its condensed tree, which follows its Prim order).
    fn first_appearance(labels: &[i32]) -> Vec<i32> {
        let mut seen: Vec<i32> = Vec::new();
        labels
            .iter()
            .map(|&l| {
                if l < 0 {
                    return -1;
                }
                match seen.iter().position(|&s| s == l) {
                    Some(i) => i as i32,
                    None => {
                        seen.push(l);
                        seen.len() as i32 - 1
                    }
                }
            })
            .collect()
    }

    /// Prim's algorithm over all pairs, exactly as the `hdbscan` crate runs it.
    fn prim_all_pairs(data: &[f64], dim: usize, core: &[f64]) -> Vec<Edge> {
        let n = data.len() / dim;
        let row = |i: usize| &data[i * dim..(i + 1) * dim];
        let mut added = vec![false; n];
        let mut key = vec![f64::INFINITY; n];
        let (mut last, mut path) = (0usize, Vec::new());
        for _ in 1..n {
            added[last] = true;
            let mut best = (f64::INFINITY, usize::MAX);
            for i in 0..n {
                if added[i] {
                    continue;
                }
                let w = core[last].max(core[i]).max(distance(row(last), row(i)));
                if w < key[i] {
                    key[i] = w;
                }
                if key[i] < best.0 || best.1 == usize::MAX {
                    best = (key[i], i);
                }
            }
            path.push(Edge { a: last as u32, b: best.1 as u32, weight: best.0 });
            last = best.1;
        }
        path
    }

    fn brute_core(data: &[f64], dim: usize, k: usize) -> Vec<f64> {
        let n = data.len() / dim;
        (0..n)
            .map(|i| {
                let mut d: Vec<f64> =
                    (0..n).map(|j| distance(&data[i * dim..(i + 1) * dim], &data[j * dim..(j + 1) * dim])).collect();
                d.sort_by(f64::total_cmp);
                d[k.min(n) - 1]
            })
            .collect()
    }

    #[test]
    fn core_distances_match_a_brute_force_search() {
        let data = points(400, 4, 1, 0.25);
        let tree = KdTree::new(&data, 4);
        let core = core_distances(&tree, 7);
        let brute = brute_core(&data, 4, 7);
        for (pos, &i) in tree.index.iter().enumerate() {
            assert_eq!(core[pos], brute[i as usize]);
        }
    }

    /// Given the crate's own Prim order (all pairs), the single-linkage tree, condensed tree
    /// and selection here give the crate's labels exactly, numbering included.
    #[test]
    fn on_the_crates_prim_order_the_labels_are_the_crates_exactly() {
        for (seed, grid, eps) in [(656u64, 1e-9, 0.0), (956, 0.5, 0.0), (3, 0.5, 0.8), (4, 1e-9, 0.05)] {
            let (dim, n) = (2usize, 300usize);
            let data = points(n, dim, seed, grid);
            let core = brute_core(&data, dim, 4);
            let mut path = prim_all_pairs(&data, dim, &core);
            path.sort_by(|a, b| a.weight.total_cmp(&b.weight));
            let linkage = single_linkage(n, &path);
            let condensed = condense(n, &linkage, 12);
            let ours = label(n, &condensed, &select(n, &condensed, eps));
            let rows: Vec<Vec<f64>> = data.chunks(dim).map(<[f64]>::to_vec).collect();
            let hp = hdbscan::HdbscanHyperParams::builder().min_cluster_size(12).min_samples(4).epsilon(eps).build();
            assert_eq!(ours, hdbscan::Hdbscan::new(&rows, hp).cluster_par().unwrap(), "seed {seed}");
        }
    }

    /// The clusters are the `hdbscan` crate's, ties included (the 0.5 grid makes many), on
    /// fixed cases: Prim's order over the spanning tree can differ from the crate's all-pairs
    /// one at exact ties (about one point in 45,000 over 300 random cases; see the module docs).
    #[test]
    fn labels_are_the_hdbscan_crates() {
        let cases =
            [(1u64, 2usize, 1e-9, 0.0), (2, 3, 0.5, 0.05), (3, 4, 0.5, 0.8), (4, 2, 0.5, 0.0), (5, 3, 1e-9, 0.05)];
        for (seed, dim, grid, eps) in cases {
            let n = 300;
            let data = points(n, dim, seed, grid);
            let params = Params { min_cluster_size: 12, min_samples: 4, epsilon: eps };
            let ours = labels(&data, dim, &params);
            let rows: Vec<Vec<f64>> = data.chunks(dim).map(<[f64]>::to_vec).collect();
            let hp = hdbscan::HdbscanHyperParams::builder().min_cluster_size(12).min_samples(4).epsilon(eps).build();
            let theirs = hdbscan::Hdbscan::new(&rows, hp).cluster_par().unwrap();
            assert!(ours.iter().any(|&l| l > 0), "seed {seed}: more than one cluster");
            assert_eq!(first_appearance(&ours), first_appearance(&theirs), "seed {seed}");
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 6, ..ProptestConfig::default() })]

        /// Borůvka's tree weighs what Prim's does on 500 points (up to rounding of the sum:
        /// on ties the trees may differ, their weights do not).
        #[test]
        fn the_spanning_tree_is_minimal(seed in 0u64..1000, dim in 2usize..6, k in 1usize..12, grid in prop::sample::select(vec![1e-9, 0.5])) {
            let data = points(500, dim, seed, grid);
            let mst = spanning_tree(&data, dim, k);
            prop_assert_eq!(mst.len(), 499);
            let core = brute_core(&data, dim, k);
            let prim = prim_all_pairs(&data, dim, &core);
            let total = |es: &[Edge]| es.iter().map(|e| e.weight).sum::<f64>();
            prop_assert!((total(&mst) - total(&prim)).abs() <= 1e-9 * total(&prim));
            // Every tree edge's weight is the mutual reachability of its ends.
            for e in &mst {
                let (a, b) = (e.a as usize, e.b as usize);
                let w = core[a].max(core[b]).max(distance(&data[a * dim..(a + 1) * dim], &data[b * dim..(b + 1) * dim]));
                prop_assert_eq!(e.weight, w);
            }
        }

    }
}
