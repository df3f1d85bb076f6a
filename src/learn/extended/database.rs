//! The embedding database ℋ: every history embedding of the dataset, the representatives 𝒰, and
//! for every row its nearest representative.
//!
//! The naive closedness check compares every embedding with every representative in every round
//! (O(rounds · N · |𝒰| · d)). Here each row is compared with each representative exactly once, when
//! the representative is added: the database keeps, per row, the best cosine so far and its
//! representative. Rows are stored sorted by group, so a new representative is compared only with
//! the rows of its own group (a contiguous slice), in parallel, with an 8-lane f32 dot product.
//! The updates are element-wise, so the result does not depend on the thread count.

use rayon::prelude::*;

use super::encoder::{dot, HistoryEmbeddings};

/// Index of a representative in 𝒰 (node `rep + 1` of the hypothesis; node 0 is the empty history).
pub type RepId = u32;

/// No representative yet.
pub const NO_REP: RepId = RepId::MAX;

/// Rows per parallel task when updating best matches.
const CHUNK: usize = 16 * 1024;

/// Embeddings sorted by group, with the nearest representative of every row.
#[derive(Debug)]
pub struct EmbeddingDatabase {
    dim: usize,
    /// Unit vectors in position order (`pos_of[row]`).
    vectors: Vec<f32>,
    /// Position -> row, and row -> position (empty when the identity).
    row_of: Vec<u32>,
    pos_of: Vec<u32>,
    /// Group of each row.
    groups: Vec<u32>,
    /// Per group: its contiguous position range.
    group_start: Vec<usize>,
    /// Best cosine with any representative, per position.
    best: Vec<f32>,
    /// That representative, per position.
    best_rep: Vec<RepId>,
    /// Representative rows, in the order they were added.
    reps: Vec<u32>,
}

impl EmbeddingDatabase {
    /// Builds the database (sorting rows by group when there is more than one).
    pub fn new(emb: HistoryEmbeddings) -> Self {
        let n = emb.len();
        let (groups, dim, data) = emb.into_parts();
        let num_groups = groups.iter().copied().max().map_or(0, |g| g as usize + 1);
        let mut counts = vec![0usize; num_groups + 1];
        for &g in &groups {
            counts[g as usize + 1] += 1;
        }
        for i in 1..counts.len() {
            counts[i] += counts[i - 1];
        }
        let group_start = counts;
        let sorted = groups.windows(2).all(|w| w[0] <= w[1]);
        let (vectors, row_of, pos_of) = if sorted {
            (data, Vec::new(), Vec::new())
        } else {
            let mut next = group_start.clone();
            let mut row_of = vec![0u32; n];
            let mut pos_of = vec![0u32; n];
            for (r, &g) in groups.iter().enumerate() {
                let p = next[g as usize];
                next[g as usize] += 1;
                row_of[p] = r as u32;
                pos_of[r] = p as u32;
            }
            let mut v = vec![0.0f32; n * dim];
            v.par_chunks_mut(dim).enumerate().for_each(|(p, dst)| {
                let r = row_of[p] as usize;
                dst.copy_from_slice(&data[r * dim..(r + 1) * dim]);
            });
            (v, row_of, pos_of)
        };
        Self {
            dim,
            vectors,
            row_of,
            pos_of,
            groups,
            group_start,
            best: vec![f32::NEG_INFINITY; n],
            best_rep: vec![NO_REP; n],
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

    #[inline]
    fn pos(&self, row: usize) -> usize {
        if self.pos_of.is_empty() {
            row
        } else {
            self.pos_of[row] as usize
        }
    }

    #[inline]
    fn vector_at(&self, pos: usize) -> &[f32] {
        &self.vectors[pos * self.dim..(pos + 1) * self.dim]
    }

    /// The unit embedding of `row`.
    pub fn vector(&self, row: usize) -> &[f32] {
        self.vector_at(self.pos(row))
    }

    /// Representative rows, in order of addition.
    pub fn representatives(&self) -> &[u32] {
        &self.reps
    }

    /// Best cosine of `row` with any representative (−∞ before the first one of its group).
    #[inline]
    pub fn best_similarity(&self, row: usize) -> f32 {
        self.best[self.pos(row)]
    }

    /// Nearest representative of `row` if its cosine is at least `tau`; ties go to the earlier one.
    #[inline]
    pub fn nearest(&self, row: usize, tau: f32) -> Option<RepId> {
        let p = self.pos(row);
        (self.best[p] >= tau && self.best_rep[p] != NO_REP).then_some(self.best_rep[p])
    }

    /// Nearest representative of every row, regardless of threshold (`NO_REP` if none in its group).
    pub fn nearest_all(&self) -> Vec<RepId> {
        if self.pos_of.is_empty() {
            self.best_rep.clone()
        } else {
            self.pos_of.iter().map(|&p| self.best_rep[p as usize]).collect()
        }
    }

    /// Whether some representative has exactly the direction of `row` (adding it would change nothing).
    pub fn is_duplicate(&self, row: usize) -> bool {
        self.best_similarity(row) >= 1.0 - 1e-6
    }

    /// Adds `row` as a representative and updates every row of its group.
    pub fn add_representative(&mut self, row: usize) -> RepId {
        let id = self.reps.len() as RepId;
        self.reps.push(row as u32);
        let g = self.groups[row] as usize;
        let (lo, hi) = (self.group_start[g], self.group_start[g + 1]);
        let dim = self.dim;
        let u: Vec<f32> = self.vector(row).to_vec();
        let vectors = &self.vectors[lo * dim..hi * dim];
        self.best[lo..hi]
            .par_chunks_mut(CHUNK)
            .zip(self.best_rep[lo..hi].par_chunks_mut(CHUNK))
            .zip(vectors.par_chunks(CHUNK * dim))
            .for_each(|((best, rep), vecs)| {
                for (i, v) in vecs.chunks_exact(dim).enumerate() {
                    let c = dot(v, &u);
                    if c > best[i] {
                        best[i] = c;
                        rep[i] = id;
                    }
                }
            });
        // The representative is its own nearest (ties with an identical earlier one stay earlier).
        let p = self.pos(row);
        if self.best_rep[p] != id && self.best[p] < 1.0 {
            self.best[p] = 1.0;
            self.best_rep[p] = id;
        }
        id
    }

    /// MQ_D(u): the rows whose cosine with representative `rep` is at least `tau` (ascending).
    pub fn similar_rows(&self, rep: RepId, tau: f32) -> Vec<usize> {
        let row = self.reps[rep as usize] as usize;
        let g = self.groups[row] as usize;
        let (lo, hi) = (self.group_start[g], self.group_start[g + 1]);
        let u = self.vector(row);
        let mut out: Vec<usize> = (lo..hi)
            .filter(|&p| dot(self.vector_at(p), u) >= tau)
            .map(|p| if self.row_of.is_empty() { p } else { self.row_of[p] as usize })
            .collect();
        out.sort_unstable();
        out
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
        assert_eq!(db.nearest(2, 0.6), Some(a));
        assert_eq!(db.nearest(3, 0.6), None);
        assert_eq!(db.nearest(0, 0.6), None, "another group never matches");
        let b = db.add_representative(3);
        assert_eq!(db.nearest(2, 0.6), Some(a), "0.8 > 0.6");
        assert_eq!(db.nearest(3, 0.6), Some(b));
        assert_eq!(db.similar_rows(a, 0.6), vec![1, 2]);
        assert_eq!(db.similar_rows(b, 0.6), vec![2, 3]);
        assert!(db.is_duplicate(1));
        assert!(!db.is_duplicate(2));
    }
}
