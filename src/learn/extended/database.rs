//! The embedding database ℋ: every history embedding of the dataset, the representatives 𝒰, and
//! for every row its nearest representative.
//!
//! The naive closedness check compares every embedding with every representative in every round
//! (O(rounds · N · |𝒰| · d)). Here each row is compared with each representative of its group
//! exactly once: the database keeps, per row, the best cosine so far, its representative and how
//! many representatives of the group it has seen. Updates are lazy — a row catches up with the
//! representatives added since it was last looked at — so the closedness scan reads the
//! embeddings once, block by block in parallel, and a final parallel pass brings every row up to
//! date ([`EmbeddingDatabase::refresh`]). Rows of different groups are never compared. The
//! 8-lane f32 dot product and the element-wise updates make the result independent of the
//! thread count.

use rayon::prelude::*;

use super::encoder::{dot_product, HistoryEmbeddings};

/// Index of a representative in 𝒰 (node `rep + 1` of the hypothesis; node 0 is the empty history).
pub type RepId = u32;

/// No representative yet.
pub const NO_REP: RepId = RepId::MAX;

/// Rows per parallel task when updating best matches.
const CHUNK: usize = 16 * 1024;

/// Embeddings with the nearest representative of every row.
#[derive(Debug)]
pub struct EmbeddingDatabase {
    dim: usize,
    /// Unit vectors, row-major in row order.
    vectors: Vec<f32>,
    /// Group of each row.
    groups: Vec<u32>,
    /// Best cosine with a representative seen so far, per row.
    best: Vec<f32>,
    /// That representative, per row.
    best_rep: Vec<RepId>,
    /// How many representatives of its group each row has been compared with.
    seen: Vec<u32>,
    /// Representatives of each group, in order of addition.
    group_reps: Vec<Vec<RepId>>,
    /// Representative rows, in the order they were added.
    reps: Vec<u32>,
}

impl EmbeddingDatabase {
    /// Builds the database.
    pub fn new(emb: HistoryEmbeddings) -> Self {
        let n = emb.len();
        let (groups, dim, vectors) = emb.into_parts();
        let num_groups = groups.iter().copied().max().map_or(0, |g| g as usize + 1);
        Self {
            dim,
            vectors,
            groups,
            best: vec![f32::NEG_INFINITY; n],
            best_rep: vec![NO_REP; n],
            seen: vec![0; n],
            group_reps: vec![Vec::new(); num_groups],
            reps: Vec::new(),
        }
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.groups.len()
    }
    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.groups.is_empty()
    }

    /// The unit embedding of `row`.
    pub fn vector(&self, row: usize) -> &[f32] {
        &self.vectors[row * self.dim..(row + 1) * self.dim]
    }

    /// Representative rows, in order of addition.
    pub fn representatives(&self) -> &[u32] {
        &self.reps
    }

    /// Compares one row with the representatives of its group it has not seen yet.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn catch_up(
        vectors: &[f32],
        dim: usize,
        reps: &[u32],
        group_reps: &[RepId],
        row: usize,
        best: &mut f32,
        best_rep: &mut RepId,
        seen: &mut u32,
    ) {
        let v = &vectors[row * dim..(row + 1) * dim];
        for &id in &group_reps[*seen as usize..] {
            let u = reps[id as usize] as usize;
            let c = if u == row { 1.0 } else { dot_product(v, &vectors[u * dim..(u + 1) * dim]) };
            if c > *best {
                *best = c;
                *best_rep = id;
            }
        }
        *seen = group_reps.len() as u32;
    }

    fn update_row(&mut self, row: usize) {
        let g = self.groups[row] as usize;
        Self::catch_up(
            &self.vectors,
            self.dim,
            &self.reps,
            &self.group_reps[g],
            row,
            &mut self.best[row],
            &mut self.best_rep[row],
            &mut self.seen[row],
        );
    }

    /// Brings the rows `range` up to date, in parallel.
    fn update_range(&mut self, range: std::ops::Range<usize>) {
        let (dim, vectors, reps, group_reps, groups) =
            (self.dim, &self.vectors, &self.reps, &self.group_reps, &self.groups);
        let lo = range.start;
        self.best[range.clone()]
            .par_chunks_mut(CHUNK)
            .zip(self.best_rep[range.clone()].par_chunks_mut(CHUNK))
            .zip(self.seen[range].par_chunks_mut(CHUNK))
            .enumerate()
            .for_each(|(c, ((best, rep), seen))| {
                for i in 0..best.len() {
                    let row = lo + c * CHUNK + i;
                    let g = groups[row] as usize;
                    Self::catch_up(vectors, dim, reps, &group_reps[g], row, &mut best[i], &mut rep[i], &mut seen[i]);
                }
            });
    }

    /// Brings every row up to date with every representative (call before reading matches).
    pub fn refresh(&mut self) {
        self.update_range(0..self.len());
    }

    /// Best cosine of `row` with any representative (−∞ before the first one of its group), as of
    /// the last [`refresh`](Self::refresh).
    #[inline]
    pub fn best_similarity(&self, row: usize) -> f32 {
        self.best[row]
    }

    /// Nearest representative of `row` if its cosine is at least `tau`; ties go to the earlier one
    /// (as of the last [`refresh`](Self::refresh)).
    #[inline]
    pub fn nearest(&self, row: usize, tau: f32) -> Option<RepId> {
        (self.best[row] >= tau && self.best_rep[row] != NO_REP).then_some(self.best_rep[row])
    }

    /// Nearest representative of every row, regardless of threshold (`NO_REP` if none in its group).
    pub fn nearest_all(&mut self) -> Vec<RepId> {
        self.refresh();
        self.best_rep.clone()
    }

    /// [`nearest_all`](Self::nearest_all) without the copy: the database's own table.
    pub fn nearest_all_ref(&mut self) -> &[RepId] {
        self.refresh();
        &self.best_rep
    }

    /// Whether some representative has exactly the direction of `row` (adding it would change nothing).
    pub fn is_duplicate(&mut self, row: usize) -> bool {
        self.update_row(row);
        self.best[row] >= 1.0 - 1e-6
    }

    /// Adds `row` as a representative. Other rows see it at their next update.
    pub fn add_representative(&mut self, row: usize) -> RepId {
        self.update_row(row);
        let id = self.reps.len() as RepId;
        self.reps.push(row as u32);
        let g = self.groups[row] as usize;
        self.group_reps[g].push(id);
        // The representative is its own nearest (ties with an identical earlier one stay earlier).
        if self.best[row] < 1.0 {
            self.best[row] = 1.0;
            self.best_rep[row] = id;
        }
        self.seen[row] = self.group_reps[g].len() as u32;
        id
    }

    /// The closedness scan: in row order, a row whose best cosine is below `tau` becomes a
    /// representative. Blocks of rows are compared in parallel; after each new representative
    /// the rest of the block only catches up with it. Ends with every row up to date.
    /// Returns how many representatives were added.
    pub fn close(&mut self, tau: f32) -> usize {
        let before = self.reps.len();
        let n = self.len();
        let mut lo = 0;
        while lo < n {
            let hi = (lo + 4 * CHUNK).min(n);
            let mut from = lo;
            while from < hi {
                self.update_range(from..hi);
                match (from..hi).find(|&r| self.best[r] < tau) {
                    Some(r) => {
                        self.add_representative(r);
                        from = r + 1;
                    }
                    None => from = hi,
                }
            }
            lo = hi;
        }
        self.refresh();
        self.reps.len() - before
    }

    /// The closedness scan restricted to `rows` (ascending): each row whose best cosine is below
    /// `tau` becomes a representative, in order. Ends with every row up to date. Returns how many
    /// representatives were added. ([`Closedness::Initial`](super::Closedness::Initial) passes
    /// the first row of every episode.)
    pub fn close_rows(&mut self, tau: f32, rows: &[usize]) -> usize {
        let before = self.reps.len();
        for &r in rows {
            self.update_row(r);
            if self.best[r] < tau {
                self.add_representative(r);
            }
        }
        self.refresh();
        self.reps.len() - before
    }

    /// Best cosine of `row` with any representative of its group, brought up to date first
    /// (−∞ when its group has none).
    pub fn best_similarity_now(&mut self, row: usize) -> f32 {
        self.update_row(row);
        self.best[row]
    }

    /// Cosine of `row` with representative `rep` (0 across groups).
    fn cosine_with(&self, row: usize, rep: RepId) -> f32 {
        let u = self.reps[rep as usize] as usize;
        if self.groups[u] != self.groups[row] {
            0.0
        } else if u == row {
            1.0
        } else {
            dot_product(self.vector(row), self.vector(u))
        }
    }

    /// The representatives whose cosine with `row` is at least `tau` (rows of different groups
    /// have cosine 0), ascending: the nodes whose MQ_D (Eq. 2) contains the step after `row`.
    pub fn similar_reps(&self, row: usize, tau: f32) -> Vec<RepId> {
        (0..self.reps.len() as RepId).filter(|&id| self.cosine_with(row, id) >= tau).collect()
    }

    /// Nearest representative of every row over *all* representatives (cosine 0 across groups;
    /// ties: the earlier one), whatever the threshold; `NO_REP` only when 𝒰 is empty. Unlike
    /// [`nearest_all`](Self::nearest_all) a row whose group has no representative still gets one.
    pub fn nearest_any(&mut self) -> Vec<RepId> {
        self.refresh();
        if self.reps.is_empty() {
            return vec![NO_REP; self.len()];
        }
        let g0 = self.groups[self.reps[0] as usize];
        // The earliest representative outside group g: 0 unless g is rep 0's group.
        let other = (0..self.reps.len() as RepId).find(|&id| self.groups[self.reps[id as usize] as usize] != g0);
        (0..self.len())
            .map(|r| {
                let g = self.groups[r];
                let out = if g != g0 { Some(0) } else { other };
                let inside = (self.best_rep[r] != NO_REP).then_some((self.best[r], self.best_rep[r]));
                match (inside, out) {
                    (Some((b, i)), Some(o)) => {
                        if b > 0.0 || (b == 0.0 && i < o) {
                            i
                        } else {
                            o
                        }
                    }
                    (Some((_, i)), None) => i,
                    (None, Some(o)) => o,
                    (None, None) => NO_REP,
                }
            })
            .collect()
    }

    /// MQ_D(u): the rows whose cosine with representative `rep` is at least `tau` (ascending).
    pub fn similar_rows(&self, rep: RepId, tau: f32) -> Vec<usize> {
        let row = self.reps[rep as usize] as usize;
        let g = self.groups[row];
        let u = self.vector(row);
        (0..self.len()).filter(|&r| self.groups[r] == g && dot_product(self.vector(r), u) >= tau).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_is_updated_incrementally_and_groups_are_orthogonal() {
        // rows: group 1 [1,0], group 0 [1,0], group 0 [0.8,0.6], group 0 [0,1]
        let emb = HistoryEmbeddings::grouped(vec![1, 0, 0, 0], 2, vec![1.0, 0.0, 1.0, 0.0, 0.8, 0.6, 0.0, 1.0]);
        let mut db = EmbeddingDatabase::new(emb);
        assert_eq!(db.nearest(2, 0.6), None);
        let a = db.add_representative(1);
        db.refresh();
        assert_eq!(db.nearest(2, 0.6), Some(a));
        assert_eq!(db.nearest(3, 0.6), None);
        assert_eq!(db.nearest(0, 0.6), None, "another group never matches");
        let b = db.add_representative(3);
        db.refresh();
        assert_eq!(db.nearest(2, 0.6), Some(a), "0.8 > 0.6");
        assert_eq!(db.nearest(3, 0.6), Some(b));
        assert_eq!(db.similar_rows(a, 0.6), vec![1, 2]);
        assert_eq!(db.similar_rows(b, 0.6), vec![2, 3]);
        assert!(db.is_duplicate(1));
        assert!(!db.is_duplicate(2));
    }

    #[test]
    fn close_is_the_leader_scan_in_row_order() {
        // [1,0], [0.8,0.6], [0,1], [0.6,0.8]: row 0 leads; row 1 (0.8) joins it; row 2 (0) leads;
        // row 3 has 0.6 with row 0 and 0.8 with row 2: nearest is row 2's representative.
        let emb = HistoryEmbeddings::dense(2, vec![1.0, 0.0, 0.8, 0.6, 0.0, 1.0, 0.6, 0.8]);
        let mut db = EmbeddingDatabase::new(emb);
        assert_eq!(db.close(0.7), 2);
        assert_eq!(db.representatives(), &[0, 2]);
        assert_eq!((0..4).map(|r| db.nearest(r, 0.7)).collect::<Vec<_>>(), vec![Some(0), Some(0), Some(1), Some(1)]);
        assert_eq!(db.close(0.7), 0, "closed");
    }
}
