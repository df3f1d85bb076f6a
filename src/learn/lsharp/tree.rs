//! The observation tree of L#: every answer the system gave, as one prefix tree.
//!
//! A flat arena: node `n`'s child on input `i` is `children[n * k + i]` and the output seen on
//! that edge is `edge_out[n * k + i]`. Nodes never move or disappear, so a node id is a stable
//! name for "the state reached by this word" and words are never hashed.

use crate::automata::SymbolIdx;

/// No node / no output.
pub(crate) const NONE: u32 = u32::MAX;

/// A prefix tree of observed input/output words.
#[derive(Clone, Debug)]
pub(crate) struct ObservationTree {
    k: usize,
    children: Vec<u32>,
    edge_out: Vec<u32>,
    parent: Vec<u32>,
    parent_input: Vec<u32>,
    /// The initial output (DFA/Moore), `NONE` for Mealy machines.
    root_output: u32,
    /// Whether a node's own output (the output on the edge into it) separates it (DFA/Moore).
    state_outputs: bool,
    /// Per node, the version at which its subtree last grew: what is computed from subtrees
    /// can be kept while they do not grow.
    stamp: Vec<u32>,
    /// Counts the insertions that added nodes.
    version: u32,
}

/// A word whose answer disagrees with what the tree already holds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Conflict {
    /// The position (0-based) of the first disagreeing output.
    pub(crate) position: usize,
    /// The output the tree holds there.
    pub(crate) known: u32,
}

impl ObservationTree {
    /// A tree with only the root.
    pub(crate) fn new(k: usize, root_output: u32, state_outputs: bool) -> Self {
        Self {
            k,
            children: vec![NONE; k],
            edge_out: vec![NONE; k],
            parent: vec![NONE],
            parent_input: vec![NONE],
            root_output,
            state_outputs,
            stamp: vec![0],
            version: 0,
        }
    }

    /// The current version (see [`Self::grown_since`]).
    #[inline]
    pub(crate) fn version(&self) -> u32 {
        self.version
    }

    /// Whether the subtree of `node` gained nodes after `version`.
    #[inline]
    pub(crate) fn grown_since(&self, node: u32, version: u32) -> bool {
        self.stamp[node as usize] > version
    }

    /// Number of inputs.
    #[inline]
    pub(crate) fn inputs(&self) -> usize {
        self.k
    }

    /// Number of nodes.
    #[inline]
    pub(crate) fn len(&self) -> usize {
        self.parent.len()
    }

    /// The child of `node` on `input`, or `NONE`.
    #[inline]
    pub(crate) fn child(&self, node: u32, input: usize) -> u32 {
        self.children[node as usize * self.k + input]
    }

    /// The output on the edge from `node` on `input` (`NONE` when the edge does not exist).
    #[inline]
    pub(crate) fn output(&self, node: u32, input: usize) -> u32 {
        self.edge_out[node as usize * self.k + input]
    }

    /// The node's own output: the output on the edge into it (the initial output for the root).
    #[inline]
    pub(crate) fn own_output(&self, node: u32) -> u32 {
        let p = self.parent[node as usize];
        if p == NONE {
            self.root_output
        } else {
            self.output(p, self.parent_input[node as usize] as usize)
        }
    }

    /// Whether own outputs separate nodes (DFA/Moore).
    #[inline]
    pub(crate) fn state_outputs(&self) -> bool {
        self.state_outputs
    }

    /// The node reached from `from` by `word`, or `NONE` if the tree does not hold it.
    pub(crate) fn walk(&self, from: u32, word: &[SymbolIdx]) -> u32 {
        let mut n = from;
        for &i in word {
            n = self.child(n, i.index());
            if n == NONE {
                return NONE;
            }
        }
        n
    }

    /// The word from the root to `node`.
    pub(crate) fn access(&self, node: u32) -> Vec<SymbolIdx> {
        self.word_from(0, node)
    }

    /// The word from `ancestor` down to `node` (`ancestor` must be an ancestor of `node`).
    pub(crate) fn word_from(&self, ancestor: u32, node: u32) -> Vec<SymbolIdx> {
        let mut w = Vec::new();
        let mut n = node;
        while n != ancestor {
            w.push(SymbolIdx(self.parent_input[n as usize]));
            n = self.parent[n as usize];
        }
        w.reverse();
        w
    }

    /// The outputs along `word` from the root (the tree must hold `word`).
    pub(crate) fn outputs_along(&self, word: &[SymbolIdx]) -> Vec<u32> {
        let mut n = 0;
        word.iter()
            .map(|&i| {
                let o = self.output(n, i.index());
                n = self.child(n, i.index());
                o
            })
            .collect()
    }

    fn add_node(&mut self, parent: u32, input: usize, output: u32) -> u32 {
        let id = self.parent.len() as u32;
        self.parent.push(parent);
        self.parent_input.push(input as u32);
        self.stamp.push(self.version);
        self.children.extend(std::iter::repeat_n(NONE, self.k));
        self.edge_out.extend(std::iter::repeat_n(NONE, self.k));
        let e = parent as usize * self.k + input;
        self.children[e] = id;
        self.edge_out[e] = output;
        id
    }

    /// Adds the observation `word / outputs`. Returns how many leading edges were already in the
    /// tree (the first new edge's position; `word.len()` when nothing was new), or the first
    /// position where the answer contradicts the tree.
    pub(crate) fn insert(&mut self, word: &[SymbolIdx], outputs: &[u32]) -> Result<usize, Conflict> {
        debug_assert_eq!(word.len(), outputs.len());
        let mut n = 0u32;
        let mut first_new = word.len();
        for (pos, (&i, &o)) in word.iter().zip(outputs).enumerate() {
            let c = self.child(n, i.index());
            if c == NONE {
                if first_new == word.len() {
                    first_new = pos;
                    // Every ancestor's subtree grows.
                    self.version += 1;
                    let mut a = n;
                    while a != NONE {
                        self.stamp[a as usize] = self.version;
                        a = self.parent[a as usize];
                    }
                }
                n = self.add_node(n, i.index(), o);
            } else {
                let known = self.output(n, i.index());
                if known != o {
                    return Err(Conflict { position: pos, known });
                }
                n = c;
            }
        }
        Ok(first_new)
    }

    /// Whether the tree shows `a` and `b` to be different states: some word defined below both
    /// gives different outputs (or, with state outputs, their own outputs differ).
    pub(crate) fn apart(&self, a: u32, b: u32, stack: &mut Vec<(u32, u32)>) -> bool {
        if self.state_outputs && self.own_output(a) != self.own_output(b) {
            return true;
        }
        stack.clear();
        stack.push((a, b));
        while let Some((x, y)) = stack.pop() {
            let (bx, by) = (x as usize * self.k, y as usize * self.k);
            for i in 0..self.k {
                let cx = self.children[bx + i];
                if cx == NONE {
                    continue;
                }
                let cy = self.children[by + i];
                if cy == NONE {
                    continue;
                }
                if self.edge_out[bx + i] != self.edge_out[by + i] {
                    return true;
                }
                stack.push((cx, cy));
            }
        }
        false
    }

    /// A shortest word on which `a` and `b` give different outputs (empty when their own outputs
    /// differ), or `None` when the tree does not show them apart.
    pub(crate) fn witness(&self, a: u32, b: u32) -> Option<Vec<SymbolIdx>> {
        if self.state_outputs && self.own_output(a) != self.own_output(b) {
            return Some(Vec::new());
        }
        let mut queue = vec![(a, b)];
        let mut head = 0;
        while head < queue.len() {
            let (x, y) = queue[head];
            head += 1;
            for i in 0..self.k {
                let (cx, cy) = (self.child(x, i), self.child(y, i));
                if cx == NONE || cy == NONE {
                    continue;
                }
                if self.output(x, i) != self.output(y, i) {
                    let mut w = self.word_from(a, x);
                    w.push(SymbolIdx(i as u32));
                    return Some(w);
                }
                queue.push((cx, cy));
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn w(v: &[u32]) -> Vec<SymbolIdx> {
        v.iter().map(|&i| SymbolIdx(i)).collect()
    }

    #[test]
    fn insert_reports_new_edges_and_conflicts() {
        let mut t = ObservationTree::new(2, NONE, false);
        assert_eq!(t.insert(&w(&[0, 1]), &[5, 6]), Ok(0));
        assert_eq!(t.insert(&w(&[0, 1, 1]), &[5, 6, 7]), Ok(2));
        assert_eq!(t.insert(&w(&[0]), &[5]), Ok(1));
        assert_eq!(t.insert(&w(&[0, 0]), &[5, 9]), Ok(1));
        assert_eq!(t.insert(&w(&[0, 1]), &[5, 8]), Err(Conflict { position: 1, known: 6 }));
        assert_eq!(t.len(), 5);
        assert_eq!(t.access(t.walk(0, &w(&[0, 1, 1]))), w(&[0, 1, 1]));
        assert_eq!(t.outputs_along(&w(&[0, 1, 1])), vec![5, 6, 7]);
    }

    #[test]
    fn apartness_and_shortest_witness() {
        let mut t = ObservationTree::new(2, NONE, false);
        // Below node a = [0]: 1/x then 0/y. Below node b = [1]: 1/x then 0/z.
        t.insert(&w(&[0, 1, 0]), &[0, 1, 2]).unwrap();
        t.insert(&w(&[1, 1, 0]), &[0, 1, 3]).unwrap();
        t.insert(&w(&[1, 0]), &[0, 4]).unwrap();
        let (a, b) = (t.walk(0, &w(&[0])), t.walk(0, &w(&[1])));
        let mut stack = Vec::new();
        assert!(t.apart(a, b, &mut stack));
        assert_eq!(t.witness(a, b), Some(w(&[1, 0])));
        // [0,1] and [1,1] differ on input 0; [0,1,0] and [1,0] share no defined word.
        let (c, d) = (t.walk(0, &w(&[0, 1, 0])), t.walk(0, &w(&[1, 0])));
        assert!(!t.apart(c, d, &mut stack));
        assert_eq!(t.witness(c, d), None);
    }

    #[test]
    fn state_outputs_separate_on_the_empty_word() {
        let mut t = ObservationTree::new(1, 0, true);
        t.insert(&w(&[0, 0]), &[1, 0]).unwrap();
        let (a, b) = (t.walk(0, &w(&[0])), t.walk(0, &w(&[0, 0])));
        assert_eq!(t.witness(0, a), Some(Vec::new()));
        assert!(!t.apart(0, b, &mut Vec::new()));
        assert_eq!(t.own_output(0), 0);
        assert_eq!(t.own_output(a), 1);
    }
}
