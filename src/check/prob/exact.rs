//! Exact reachability probabilities with rational arithmetic, for small models.
//!
//! Use it when a threshold sits right at the value (`P<=1/2` on a model whose value is exactly
//! 1/2), to cross-check the numeric engines, and in tests. Probabilities are read as the
//! simplest fraction within 1e-13 of the stored `f64` (so `0.1` is `1/10` and `0.3333333333333333`
//! is `1/3`); should the fractions of a distribution not sum to 1, the largest takes the
//! difference (at most 1e-9 by model validation). Unbounded reachability: graph analysis,
//! maximal end components collapsed for `Pmax`, then policy iteration whose every policy is
//! evaluated by Gaussian elimination — each step exact, so the result is the exact optimum.
//! Bounded reachability: backward induction over exactly `k` steps. Cost grows quickly with
//! the size of the numbers: meant for up to a few hundred states.

use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{One, Signed, Zero};

use super::graph;
use super::interval::{forward_region, qualitative, Opt};
use super::sparse::SparseMdp;

/// The simplest fraction within 1e-13 of `x` (continued-fraction convergents, denominators up
/// to 10^13).
pub fn rationalize(x: f64) -> BigRational {
    if x == x.trunc() {
        return BigRational::from_integer(BigInt::from(x as i64));
    }
    let (mut h0, mut h1) = (BigInt::zero(), BigInt::one());
    let (mut k0, mut k1) = (BigInt::one(), BigInt::zero());
    let mut r = x;
    for _ in 0..64 {
        let a = r.floor();
        let ai = BigInt::from(a as i64);
        let h2 = &ai * &h1 + &h0;
        let k2 = &ai * &k1 + &k0;
        (h0, h1) = (h1, h2);
        (k0, k1) = (k1, k2);
        let approx = BigRational::new(h1.clone(), k1.clone());
        let err = (num_traits::ToPrimitive::to_f64(&approx).unwrap_or(f64::NAN) - x).abs();
        if err <= 1e-13 || k1 > BigInt::from(10_000_000_000_000i64) {
            return approx;
        }
        let frac = r - a;
        if frac == 0.0 {
            return approx;
        }
        r = 1.0 / frac;
    }
    BigRational::new(h1, k1)
}

/// The rational probabilities of every branch, each choice summing to exactly 1.
fn rational_probs(mdp: &SparseMdp) -> Vec<BigRational> {
    let mut out: Vec<BigRational> = mdp.prob.iter().map(|&p| rationalize(p)).collect();
    for c in 0..mdp.num_choices() {
        let r = mdp.branches(c);
        if r.is_empty() {
            continue;
        }
        let sum: BigRational = out[r.clone()].iter().sum();
        if !sum.is_one() {
            let largest = r.clone().max_by(|&a, &b| out[a].cmp(&out[b])).expect("non-empty");
            out[largest] += BigRational::one() - sum;
        }
    }
    out
}

/// Solves `a x = b` (dense, square, non-singular) by Gaussian elimination with exact pivots.
fn solve(mut a: Vec<Vec<BigRational>>, mut b: Vec<BigRational>) -> Vec<BigRational> {
    let n = b.len();
    for col in 0..n {
        let piv = (col..n).find(|&r| !a[r][col].is_zero()).expect("policy evaluation system is non-singular");
        a.swap(col, piv);
        b.swap(col, piv);
        let inv = BigRational::one() / &a[col][col];
        for r in 0..n {
            if r == col || a[r][col].is_zero() {
                continue;
            }
            let f = &a[r][col] * &inv;
            for k in col..n {
                if !a[col][k].is_zero() {
                    let d = &f * &a[col][k];
                    a[r][k] -= d;
                }
            }
            let d = &f * &b[col];
            b[r] -= d;
        }
    }
    (0..n).map(|i| &b[i] / &a[i][i]).collect()
}

struct RatChoice {
    constant: BigRational,
    branches: Vec<(usize, BigRational)>,
}

/// Exact `Pmax`/`Pmin` of eventually reaching `target` from the initial state.
pub fn reach_exact(mdp: &SparseMdp, target: &[bool], opt: Opt) -> BigRational {
    const NONE: u32 = u32::MAX;
    let q = qualitative(mdp, target, opt);
    let s0 = mdp.initial as usize;
    if !q.maybe[s0] {
        return if q.one[s0] { BigRational::one() } else { BigRational::zero() };
    }
    let probs = rational_probs(mdp);
    let region = forward_region(mdp, mdp.initial, &q.maybe);
    let n = mdp.num_states();
    let (mec, _, internal) = match opt {
        Opt::Max => graph::mecs(mdp, &region),
        Opt::Min => (vec![NONE; n], 0, vec![false; mdp.num_choices()]),
    };
    let mut node_of = vec![usize::MAX; n];
    let mut nodes = 0usize;
    let mut mec_node = std::collections::HashMap::new();
    for s in 0..n {
        if region[s] {
            node_of[s] = if mec[s] == NONE {
                nodes += 1;
                nodes - 1
            } else {
                *mec_node.entry(mec[s]).or_insert_with(|| {
                    nodes += 1;
                    nodes - 1
                })
            };
        }
    }
    let mut choices: Vec<Vec<RatChoice>> = (0..nodes).map(|_| Vec::new()).collect();
    for s in 0..n {
        if !region[s] {
            continue;
        }
        for c in mdp.choices(s as u32) {
            if internal[c] {
                continue;
            }
            let mut rc = RatChoice { constant: BigRational::zero(), branches: Vec::new() };
            for b in mdp.branches(c) {
                let t = mdp.succ[b] as usize;
                if q.one[t] {
                    rc.constant += &probs[b];
                } else if node_of[t] != usize::MAX {
                    rc.branches.push((node_of[t], probs[b].clone()));
                }
            }
            choices[node_of[s]].push(rc);
        }
    }
    let value = |c: &RatChoice, x: &[BigRational]| -> BigRational {
        let mut v = c.constant.clone();
        for (t, p) in &c.branches {
            v += p * &x[*t];
        }
        v
    };
    let better = |a: &BigRational, b: &BigRational| match opt {
        Opt::Max => a > b,
        Opt::Min => a < b,
    };
    let mut policy = vec![0usize; nodes];
    loop {
        let mut a = vec![vec![BigRational::zero(); nodes]; nodes];
        let mut b = vec![BigRational::zero(); nodes];
        for v in 0..nodes {
            let c = &choices[v][policy[v]];
            a[v][v] += BigRational::one();
            for (t, p) in &c.branches {
                a[v][*t] -= p;
            }
            b[v] = c.constant.clone();
        }
        let x = solve(a, b);
        let mut changed = false;
        for v in 0..nodes {
            let mut best = value(&choices[v][policy[v]], &x);
            for (k, c) in choices[v].iter().enumerate() {
                let val = value(c, &x);
                if better(&val, &best) {
                    best = val;
                    policy[v] = k;
                    changed = true;
                }
            }
        }
        if !changed {
            return x[node_of[s0]].clone();
        }
    }
}

/// Exact `Pmax`/`Pmin` of reaching `target` within `steps` steps. Stops early at a fixed point
/// (a round that changes no value); without one the numbers grow with every round, so callers
/// with a user-supplied bound use [`reach_bounded_exact_capped`].
pub fn reach_bounded_exact(mdp: &SparseMdp, target: &[bool], opt: Opt, steps: u64) -> BigRational {
    reach_bounded_exact_capped(mdp, target, opt, steps, steps).expect("the cap is the bound")
}

/// [`reach_bounded_exact`] doing at most `max_rounds` rounds: `None` when the values still change
/// after `max_rounds` rounds and the bound asks for more.
pub fn reach_bounded_exact_capped(
    mdp: &SparseMdp,
    target: &[bool],
    opt: Opt,
    steps: u64,
    max_rounds: u64,
) -> Option<BigRational> {
    let probs = rational_probs(mdp);
    let mut cur: Vec<BigRational> =
        target.iter().map(|&t| if t { BigRational::one() } else { BigRational::zero() }).collect();
    let mut rounds = 0;
    while rounds < steps {
        if rounds >= max_rounds {
            return None;
        }
        rounds += 1;
        let mut next = cur.clone();
        for (s, slot) in next.iter_mut().enumerate() {
            if target[s] {
                continue;
            }
            let mut best: Option<BigRational> = None;
            for c in mdp.choices(s as u32) {
                let mut v = BigRational::zero();
                for b in mdp.branches(c) {
                    let x = &cur[mdp.succ[b] as usize];
                    if !x.is_zero() {
                        v += &probs[b] * x;
                    }
                }
                best = Some(match best {
                    None => v,
                    Some(old) => match opt {
                        Opt::Max if v > old => v,
                        Opt::Min if v < old => v,
                        _ => old,
                    },
                });
            }
            *slot = best.unwrap_or_else(BigRational::zero);
        }
        let settled = next == cur;
        cur = next;
        if settled {
            break;
        }
    }
    let v = cur.swap_remove(mdp.initial as usize);
    debug_assert!(!v.is_negative());
    Some(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rationalize_recovers_simple_fractions() {
        let r = |n: i64, d: i64| BigRational::new(n.into(), d.into());
        assert_eq!(rationalize(0.1), r(1, 10));
        assert_eq!(rationalize(1.0 / 3.0), r(1, 3));
        assert_eq!(rationalize(0.625), r(5, 8));
        assert_eq!(rationalize(1.0), r(1, 1));
        assert_eq!(rationalize(0.0), r(0, 1));
        assert_eq!(rationalize(2.0 / 7.0), r(2, 7));
    }

    #[test]
    fn gaussian_elimination_solves_exactly() {
        let r = |n: i64, d: i64| BigRational::new(n.into(), d.into());
        // x - y/2 = 1/4, -x/3 + y = 1/3  =>  x = 1/2, y = 1/2.
        let x = solve(vec![vec![r(1, 1), r(-1, 2)], vec![r(-1, 3), r(1, 1)]], vec![r(1, 4), r(1, 2) - r(1, 6)]);
        assert_eq!(x, vec![r(1, 2), r(1, 2)]);
    }
}
