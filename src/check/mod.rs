//! Checking learned machines: specifications (LTL, LTLf, probabilistic queries), explicit-state
//! and probabilistic engines, bounded model checking (feature `smt`) and property oracles.
//!
//! Use [`prob`] for probabilistic reachability on PMMs (read as MDPs or, with an input
//! distribution, Markov chains).

pub mod prob;
