//! Flat sparse MDPs (CSR arrays): the representation every probabilistic engine works on.
//!
//! States own a contiguous range of *choices* (an input picked by the adversary), choices own
//! a contiguous range of *branches* (successor, probability). Indices are `u32`, probabilities
//! `f64`; a million-state, six-million-branch model takes about 100 MB. A Markov chain is a
//! sparse MDP with one choice per state. Build one with [`SparseMdpBuilder`], or let
//! [`crate::check::prob::evaluate`] build it from a PMM and a query.

use std::io::Write;

/// No input: the choice of a deadlocked state (a self-loop added so runs go on) or of a
/// Markov chain state.
pub const NO_LABEL: u32 = u32::MAX;

/// A sparse MDP in CSR form.
#[derive(Clone, Debug, PartialEq)]
pub struct SparseMdp {
    /// `state_start[s]..state_start[s + 1]` are the choices of state `s`.
    pub state_start: Vec<u32>,
    /// `choice_start[c]..choice_start[c + 1]` are the branches of choice `c`.
    pub choice_start: Vec<u32>,
    /// Successor of each branch.
    pub succ: Vec<u32>,
    /// Probability of each branch.
    pub prob: Vec<f64>,
    /// Label of each choice (an input index, or [`NO_LABEL`]).
    pub choice_label: Vec<u32>,
    /// Number of observations behind each branch (learned models), when known.
    pub count: Option<Vec<u64>>,
    /// The initial state.
    pub initial: u32,
}

impl SparseMdp {
    /// Number of states.
    #[inline]
    pub fn num_states(&self) -> usize {
        self.state_start.len() - 1
    }
    /// Number of choices.
    #[inline]
    pub fn num_choices(&self) -> usize {
        self.choice_start.len() - 1
    }
    /// Number of branches (transitions).
    #[inline]
    pub fn num_branches(&self) -> usize {
        self.succ.len()
    }
    /// The choices of `s`.
    #[inline]
    pub fn choices(&self, s: u32) -> std::ops::Range<usize> {
        self.state_start[s as usize] as usize..self.state_start[s as usize + 1] as usize
    }
    /// The branches of choice `c`.
    #[inline]
    pub fn branches(&self, c: usize) -> std::ops::Range<usize> {
        self.choice_start[c] as usize..self.choice_start[c + 1] as usize
    }
    /// Whether every state has exactly one choice (the model is a Markov chain).
    pub fn is_chain(&self) -> bool {
        self.state_start.windows(2).all(|w| w[1] - w[0] == 1)
    }

    /// The owner state of every choice.
    pub fn choice_owners(&self) -> Vec<u32> {
        let mut owner = vec![0u32; self.num_choices()];
        for s in 0..self.num_states() {
            for c in self.choices(s as u32) {
                owner[c] = s as u32;
            }
        }
        owner
    }

    /// Predecessor lists: for every state `t`, the choices with a branch to `t` (each choice once
    /// per distinct successor).
    pub fn predecessors(&self) -> Predecessors {
        let n = self.num_states();
        let mut start = vec![0u32; n + 1];
        for c in 0..self.num_choices() {
            for b in self.branches(c) {
                start[self.succ[b] as usize + 1] += 1;
            }
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut choice = vec![0u32; self.succ.len()];
        for c in 0..self.num_choices() {
            for b in self.branches(c) {
                let t = self.succ[b] as usize;
                choice[fill[t] as usize] = c as u32;
                fill[t] += 1;
            }
        }
        Predecessors { start, choice, owner: self.choice_owners() }
    }

    /// Writes the model in the explicit format Storm reads (`storm --explicit m.tra m.lab`,
    /// `stormpy.build_model_from_explicit`): PRISM's explicit layout (`src [choice] dst prob`
    /// lines, `#DECLARATION` label file) with a first line `mdp` or `dtmc` naming the model type.
    /// `labels` are `(name, states)` pairs; the initial state is labelled `init`.
    pub fn write_prism_explicit(
        &self,
        tra: &mut impl Write,
        lab: &mut impl Write,
        labels: &[(&str, Vec<u32>)],
    ) -> std::io::Result<()> {
        let mut w = std::io::BufWriter::with_capacity(1 << 20, tra);
        if self.is_chain() {
            writeln!(w, "dtmc")?;
            for s in 0..self.num_states() as u32 {
                for c in self.choices(s) {
                    for b in self.branches(c) {
                        writeln!(w, "{s} {} {}", self.succ[b], self.prob[b])?;
                    }
                }
            }
        } else {
            writeln!(w, "mdp")?;
            for s in 0..self.num_states() as u32 {
                for (k, c) in self.choices(s).enumerate() {
                    for b in self.branches(c) {
                        writeln!(w, "{s} {k} {} {}", self.succ[b], self.prob[b])?;
                    }
                }
            }
        }
        w.flush()?;
        let mut l = std::io::BufWriter::new(lab);
        write!(l, "#DECLARATION\ninit")?;
        for (name, _) in labels {
            write!(l, " {name}")?;
        }
        writeln!(l, "\n#END")?;
        let mut per_state: Vec<Vec<&str>> = vec![Vec::new(); self.num_states()];
        per_state[self.initial as usize].push("init");
        for (name, states) in labels {
            for &s in states {
                per_state[s as usize].push(name);
            }
        }
        for (s, names) in per_state.iter().enumerate() {
            if !names.is_empty() {
                writeln!(l, "{s} {}", names.join(" "))?;
            }
        }
        l.flush()
    }
}

/// Reverse edges of a [`SparseMdp`], at choice granularity.
#[derive(Clone, Debug)]
pub struct Predecessors {
    /// `start[t]..start[t + 1]` index `choice`.
    pub start: Vec<u32>,
    /// Choices with a branch into `t`.
    pub choice: Vec<u32>,
    /// The owner state of every choice.
    pub owner: Vec<u32>,
}

impl Predecessors {
    /// The choices with a branch into `t`.
    #[inline]
    pub fn of(&self, t: u32) -> &[u32] {
        &self.choice[self.start[t as usize] as usize..self.start[t as usize + 1] as usize]
    }
}

/// Builds a [`SparseMdp`] state by state, choice by choice.
///
/// Branches of one choice that go to the same successor are merged (their probabilities and
/// counts added), so engines see each (choice, successor) once.
#[derive(Clone, Debug, Default)]
pub struct SparseMdpBuilder {
    mdp: Option<SparseMdp>,
    open_choice: bool,
    pending: Vec<(u32, f64, u64)>,
    with_counts: bool,
}

impl SparseMdpBuilder {
    /// An empty builder; `with_counts` keeps per-branch observation counts.
    pub fn new(with_counts: bool) -> Self {
        let mdp = SparseMdp {
            state_start: vec![0],
            choice_start: vec![0],
            succ: Vec::new(),
            prob: Vec::new(),
            choice_label: Vec::new(),
            count: with_counts.then(Vec::new),
            initial: 0,
        };
        Self { mdp: Some(mdp), open_choice: false, pending: Vec::new(), with_counts }
    }

    fn m(&mut self) -> &mut SparseMdp {
        self.mdp.as_mut().expect("builder used after finish")
    }

    fn close_choice(&mut self) {
        if !self.open_choice {
            return;
        }
        self.open_choice = false;
        let mut pending = std::mem::take(&mut self.pending);
        pending.sort_by_key(|b| b.0);
        let with_counts = self.with_counts;
        let m = self.m();
        let mut i = 0;
        while i < pending.len() {
            let (t, mut p, mut n) = pending[i];
            i += 1;
            while i < pending.len() && pending[i].0 == t {
                p += pending[i].1;
                n += pending[i].2;
                i += 1;
            }
            m.succ.push(t);
            m.prob.push(p);
            if with_counts {
                m.count.as_mut().expect("counts").push(n);
            }
        }
        m.choice_start.push(m.succ.len() as u32);
        pending.clear();
        self.pending = pending;
    }

    /// Starts a new choice (of the current state) with the given label.
    pub fn choice(&mut self, label: u32) {
        self.close_choice();
        self.m().choice_label.push(label);
        self.open_choice = true;
    }

    /// Adds a branch to the current choice.
    pub fn branch(&mut self, succ: u32, prob: f64, count: u64) {
        debug_assert!(self.open_choice, "branch outside a choice");
        self.pending.push((succ, prob, count));
    }

    /// Ends the current state (its choices are those added since the previous call).
    pub fn end_state(&mut self) {
        self.close_choice();
        let m = self.m();
        let c = m.choice_label.len() as u32;
        m.state_start.push(c);
    }

    /// Finishes the model with the given initial state.
    pub fn finish(mut self, initial: u32) -> SparseMdp {
        self.close_choice();
        let mut m = self.mdp.take().expect("builder used after finish");
        m.initial = initial;
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builder_merges_branches_and_exports_prism_explicit() {
        let mut b = SparseMdpBuilder::new(true);
        b.choice(0);
        b.branch(1, 0.25, 1);
        b.branch(0, 0.5, 2);
        b.branch(1, 0.25, 3);
        b.choice(1);
        b.branch(1, 1.0, 0);
        b.end_state();
        b.choice(NO_LABEL);
        b.branch(1, 1.0, 0);
        b.end_state();
        let m = b.finish(0);
        assert_eq!(m.num_states(), 2);
        assert_eq!(m.num_choices(), 3);
        assert_eq!(m.succ, vec![0, 1, 1, 1]);
        assert_eq!(m.prob, vec![0.5, 0.5, 1.0, 1.0]);
        assert_eq!(m.count, Some(vec![2, 4, 0, 0]));
        let p = m.predecessors();
        assert_eq!(p.of(1), &[0, 1, 2]);
        assert_eq!(p.of(0), &[0]);
        let (mut tra, mut lab) = (Vec::new(), Vec::new());
        m.write_prism_explicit(&mut tra, &mut lab, &[("goal", vec![1])]).unwrap();
        assert_eq!(String::from_utf8(tra).unwrap(), "mdp\n0 0 0 0.5\n0 0 1 0.5\n0 1 1 1\n1 0 1 1\n");
        assert_eq!(String::from_utf8(lab).unwrap(), "#DECLARATION\ninit goal\n#END\n0 init\n1 goal\n");
    }
}
