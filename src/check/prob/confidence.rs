//! Confidence from data: PMMs learned from trajectories carry, per edge, how many steps took
//! it. Instead of trusting the point estimates, put a confidence interval around every
//! transition probability and check the resulting **interval MDP** robustly, so the answer
//! reads "P(F unsafe) ≤ 0.013 with 95% confidence".
//!
//! What is estimated: for each (state, input) with `N` observed steps, the probability of each
//! successor of the checked model (`n` of the `N` steps went there; branches of the PMM that
//! lead to the same successor are one event). Intervals:
//!
//! - **Hoeffding**: `n/N ± sqrt(ln(2/α) / (2N))`, clipped to [0, 1];
//! - **Clopper–Pearson** (exact binomial): `[B⁻¹(α/2; n, N−n+1), B⁻¹(1−α/2; n+1, N−n)]`,
//!   tighter for small counts and strictly positive for every observed successor (preferred).
//!
//! With confidence level `1 − δ` and `m` estimated probabilities, each interval is built at level
//! `1 − δ/m` (Bonferroni), so all hold simultaneously with probability at least `1 − δ`; `m`
//! counts the successors of every (state, input) with two or more successors (a single successor
//! has probability 1 whatever the data). Assumptions, stated in the book: the support is known
//! (an unobserved successor has probability 0, an observed one a positive probability), and the
//! counts of a (state, input) are independent draws.
//!
//! The check: graph analysis on the support (exact for every model with that support), end
//! components collapsed for `Pmax`, then robust value iteration — the lower bound from 0 with
//! nature picking the distribution within the intervals that minimises, the upper bound from 1
//! with nature maximising (interval order: sort successors by value, give the best ones as much
//! mass as their upper bounds allow). Both bounds are sound at every sweep; the interval reported
//! is as wide as the uncertainty of the data (plus at most `precision`). Under an input
//! distribution the chain's interval for a successor is the weighted sum of the inputs'
//! intervals (sound, slightly conservative).

use super::graph;
use super::interval::{forward_region, qualitative, Opt, Qualitative};
use super::sparse::{SparseMdp, NO_LABEL};
use super::{flatten_chain, ProbError, Reduced};
use crate::automata::Pmm;

/// Which confidence interval to put around each estimated probability.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum IntervalMethod {
    /// Hoeffding's inequality (simple; zero lower bounds for rare successors).
    Hoeffding,
    /// Clopper–Pearson exact binomial intervals.
    ClopperPearson,
}

/// Confidence-interval checking of a learned PMM.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Confidence {
    /// The simultaneous confidence level, e.g. 0.95.
    pub level: f64,
    /// The interval per transition.
    pub method: IntervalMethod,
}

/// Sound bounds from the interval MDP.
#[derive(Clone, Debug, PartialEq)]
pub struct RobustBounds {
    /// Lower bound over all models in the intervals.
    pub lower: f64,
    /// Upper bound over all models in the intervals.
    pub upper: f64,
    /// Single-state updates performed.
    pub sweeps: u64,
    /// Whether the bounds reached their fixed points (or `precision` apart).
    pub converged: bool,
    /// Number of estimated probabilities (the Bonferroni divisor).
    pub estimates: usize,
}

pub use crate::special::ln_gamma;

/// Continued fraction of the incomplete beta function (modified Lentz).
fn beta_cf(a: f64, b: f64, x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..=10_000 {
        let m = m as f64;
        let m2 = 2.0 * m;
        let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 + aa * d;
        if d.abs() < TINY {
            d = TINY;
        }
        c = 1.0 + aa / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        h *= d * c;
        let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 + aa * d;
        if d.abs() < TINY {
            d = TINY;
        }
        c = 1.0 + aa / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        let del = d * c;
        h *= del;
        if (del - 1.0).abs() < 1e-15 {
            break;
        }
    }
    h
}

/// The regularised incomplete beta function `I_x(a, b)` (the CDF of Beta(a, b) at `x`).
pub fn beta_cdf(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln();
    let front = ln_front.exp();
    if x < (a + 1.0) / (a + b + 2.0) {
        front * beta_cf(a, b, x) / a
    } else {
        1.0 - front * beta_cf(b, a, 1.0 - x) / b
    }
}

/// The `q`-quantile of Beta(a, b), by bisection (to about 1e-15).
pub fn beta_quantile(q: f64, a: f64, b: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if beta_cdf(mid, a, b) < q {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// A two-sided confidence interval, at level `1 − alpha`, for a binomial proportion with `n`
/// successes in `total` trials.
pub fn binomial_interval(method: IntervalMethod, n: u64, total: u64, alpha: f64) -> (f64, f64) {
    debug_assert!(total > 0 && n <= total);
    let (n_f, t_f) = (n as f64, total as f64);
    match method {
        IntervalMethod::Hoeffding => {
            let eps = ((2.0 / alpha).ln() / (2.0 * t_f)).sqrt();
            let p = n_f / t_f;
            ((p - eps).max(0.0), (p + eps).min(1.0))
        }
        IntervalMethod::ClopperPearson => {
            // Widen by 1e-12 to cover the bisection's and the beta function's own error.
            let lo = if n == 0 { 0.0 } else { (beta_quantile(alpha / 2.0, n_f, t_f - n_f + 1.0) - 1e-12).max(0.0) };
            let hi = if n == total {
                1.0
            } else {
                (beta_quantile(1.0 - alpha / 2.0, n_f + 1.0, t_f - n_f) + 1e-12).min(1.0)
            };
            (lo, hi)
        }
    }
}

/// Per-branch intervals of `mdp` (built with counts). Choices without an input (added
/// self-loops) and single-successor choices are exact. [`validate`] has checked the level and
/// the counts.
fn branch_intervals(mdp: &SparseMdp, conf: &Confidence) -> (Vec<f64>, Vec<f64>, usize) {
    let counts = mdp.count.as_ref().expect("model built with counts");
    let estimated = |c: usize| mdp.choice_label[c] != NO_LABEL && mdp.branches(c).len() > 1;
    let m: usize = (0..mdp.num_choices()).filter(|&c| estimated(c)).map(|c| mdp.branches(c).len()).sum();
    let alpha = (1.0 - conf.level) / m.max(1) as f64;
    let mut lo = vec![1.0; mdp.num_branches()];
    let mut hi = vec![1.0; mdp.num_branches()];
    for c in 0..mdp.num_choices() {
        if !estimated(c) {
            continue;
        }
        let total: u64 = mdp.branches(c).map(|b| counts[b]).sum();
        debug_assert!(mdp.branches(c).all(|b| counts[b] > 0), "validate() rejects outcomes without counts");
        for b in mdp.branches(c) {
            let (l, h) = binomial_interval(conf.method, counts[b], total, alpha);
            lo[b] = l;
            hi[b] = h;
        }
    }
    (lo, hi, m)
}

/// Interval version of [`flatten_chain`]: weighted sums of the inputs' intervals.
fn flatten_intervals(
    mdp: &SparseMdp,
    lo: &[f64],
    hi: &[f64],
    weights: &[Vec<(crate::automata::SymbolIdx, f64)>],
) -> (SparseMdp, Vec<f64>, Vec<f64>) {
    let chain = flatten_chain(mdp, weights);
    let mut clo = vec![0.0; chain.num_branches()];
    let mut chi = vec![0.0; chain.num_branches()];
    for s in 0..mdp.num_states() as u32 {
        let cc = chain.choices(s).start;
        let range = chain.branches(cc);
        let w = weights.get(s as usize);
        for c in mdp.choices(s) {
            let label = mdp.choice_label[c];
            let weight = if label == NO_LABEL {
                1.0
            } else {
                w.and_then(|w| w.iter().find(|x| x.0 .0 == label)).map_or(0.0, |x| x.1)
            };
            if weight <= 0.0 {
                continue;
            }
            for b in mdp.branches(c) {
                let t = mdp.succ[b];
                let pos = range.start + chain.succ[range.clone()].binary_search(&t).expect("successor in chain");
                clo[pos] += weight * lo[b];
                chi[pos] += weight * hi[b];
            }
        }
    }
    for h in &mut chi {
        *h = h.min(1.0);
    }
    (chain, clo, chi)
}

/// Nature's choice within the intervals: the expected value of `vals` when mass goes first to
/// the highest values (`maximise`) or the lowest.
#[inline]
fn robust_choice(lo: &[f64], hi: &[f64], vals: &mut [(f64, usize)], maximise: bool) -> f64 {
    if maximise {
        vals.sort_by(|a, b| b.0.total_cmp(&a.0));
    } else {
        vals.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    let mut remaining = 1.0 - vals.iter().map(|&(_, j)| lo[j]).sum::<f64>();
    let mut e = 0.0;
    for &(v, j) in vals.iter() {
        let extra = (hi[j] - lo[j]).min(remaining.max(0.0));
        remaining -= extra;
        e += (lo[j] + extra) * v;
    }
    e
}

/// Evaluates one choice for the lower (`k = 0`, nature minimising) or upper (`k = 1`, nature
/// maximising) bound; `value(t)` gives the current bound of state `t`.
fn eval_choice(
    mdp: &SparseMdp,
    lo: &[f64],
    hi: &[f64],
    c: usize,
    upper: bool,
    value: impl Fn(u32) -> f64,
    scratch: &mut Vec<(f64, usize)>,
) -> f64 {
    scratch.clear();
    let r = mdp.branches(c);
    for b in r.clone() {
        scratch.push((value(mdp.succ[b]), b - r.start));
    }
    robust_choice(&lo[r.clone()], &hi[r], scratch, upper)
}

fn robust_unbounded(
    mdp: &SparseMdp,
    lo: &[f64],
    hi: &[f64],
    target: &[bool],
    opt: Opt,
    precision: f64,
    max_sweeps: u64,
) -> (f64, f64, u64, bool) {
    let Qualitative { one, maybe } = qualitative(mdp, target, opt);
    let s0 = mdp.initial as usize;
    if one[s0] {
        return (1.0, 1.0, 0, true);
    }
    if !maybe[s0] {
        return (0.0, 0.0, 0, true);
    }
    let region = forward_region(mdp, mdp.initial, &maybe);
    let n = mdp.num_states();
    let (mec, _, internal) = match opt {
        Opt::Max => graph::mecs(mdp, &region),
        Opt::Min => (vec![u32::MAX; n], 0, vec![false; mdp.num_choices()]),
    };
    // Representative state of each MEC; values are stored at representatives.
    let mut rep: Vec<u32> = (0..n as u32).collect();
    let mut first: std::collections::HashMap<u32, u32> = Default::default();
    for s in 0..n as u32 {
        if region[s as usize] && mec[s as usize] != u32::MAX {
            rep[s as usize] = *first.entry(mec[s as usize]).or_insert(s);
        }
    }
    let mut members: Vec<Vec<u32>> = vec![Vec::new(); n];
    let mut nodes: Vec<u32> = Vec::new();
    for s in 0..n as u32 {
        if region[s as usize] {
            let r = rep[s as usize];
            if members[r as usize].is_empty() {
                nodes.push(r);
            }
            members[r as usize].push(s);
        }
    }
    let mut x = vec![[0.0f64, 1.0f64]; n];
    for s in 0..n {
        if one[s] {
            x[s] = [1.0, 1.0];
        } else if !region[s] {
            x[s] = [0.0, 0.0];
        }
    }
    let mut scratch = Vec::new();
    let mut sweeps = 0u64;
    loop {
        let mut change = 0.0f64;
        for &v in &nodes {
            let mut best = match opt {
                Opt::Max => [0.0f64, 0.0],
                Opt::Min => [f64::INFINITY, f64::INFINITY],
            };
            let mut any = false;
            for &s in &members[v as usize] {
                for c in mdp.choices(s) {
                    if internal[c] {
                        continue;
                    }
                    any = true;
                    for (k, upper) in [(0usize, false), (1, true)] {
                        let val = eval_choice(mdp, lo, hi, c, upper, |t| x[rep[t as usize] as usize][k], &mut scratch);
                        best[k] = match opt {
                            Opt::Max => best[k].max(val),
                            Opt::Min => best[k].min(val),
                        };
                    }
                }
            }
            if !any {
                continue;
            }
            let old = x[v as usize];
            let new = [old[0].max(best[0].min(1.0)), old[1].min(best[1].max(0.0))];
            change = change.max(new[0] - old[0]).max(old[1] - new[1]);
            x[v as usize] = new;
        }
        sweeps += nodes.len() as u64;
        let r = x[rep[s0] as usize];
        if r[1] - r[0] <= precision {
            return (r[0], r[1], sweeps, true);
        }
        // Both bounds are sound at every sweep; stop when they no longer move.
        if change <= 1e-14 {
            return (r[0], r[1], sweeps, true);
        }
        if sweeps >= max_sweeps {
            return (r[0], r[1], sweeps, false);
        }
    }
}

/// Robust backward induction over `steps` rounds, stopping at a fixed point or after
/// `max_rounds` rounds. Returns the bounds after the rounds done, the rounds and whether they are
/// the answer for the full bound (else the bounds are lower bounds: values only grow with it).
fn robust_bounded(
    mdp: &SparseMdp,
    lo: &[f64],
    hi: &[f64],
    target: &[bool],
    opt: Opt,
    steps: u64,
    max_rounds: u64,
) -> (f64, f64, u64, bool) {
    let n = mdp.num_states();
    let mut cur: Vec<[f64; 2]> = target.iter().map(|&t| if t { [1.0, 1.0] } else { [0.0, 0.0] }).collect();
    let mut next = cur.clone();
    let mut scratch = Vec::new();
    let mut rounds = 0;
    while rounds < steps {
        if rounds >= max_rounds {
            let r = cur[mdp.initial as usize];
            return (r[0], r[1], rounds, false);
        }
        rounds += 1;
        let mut changed = false;
        for s in 0..n {
            if target[s] {
                continue;
            }
            let mut best = match opt {
                Opt::Max => [0.0f64, 0.0],
                Opt::Min => [f64::INFINITY, f64::INFINITY],
            };
            for c in mdp.choices(s as u32) {
                for (k, upper) in [(0usize, false), (1, true)] {
                    let val = eval_choice(mdp, lo, hi, c, upper, |t| cur[t as usize][k], &mut scratch);
                    best[k] = match opt {
                        Opt::Max => best[k].max(val),
                        Opt::Min => best[k].min(val),
                    };
                }
            }
            if mdp.choices(s as u32).is_empty() {
                best = [0.0, 0.0];
            }
            next[s] = [best[0].clamp(0.0, 1.0), best[1].clamp(0.0, 1.0)];
            changed |= next[s] != cur[s];
        }
        std::mem::swap(&mut cur, &mut next);
        if !changed {
            break;
        }
    }
    let r = cur[mdp.initial as usize];
    (r[0], r[1], rounds, true)
}

/// Checks a reduced reachability problem as an interval MDP of confidence intervals (after
/// [`validate`]).
pub(crate) fn check(
    reduced: &Reduced,
    conf: &Confidence,
    opt: Opt,
    steps: Option<u64>,
    precision: f64,
    max_sweeps: u64,
) -> RobustBounds {
    let (lo, hi, m) = branch_intervals(&reduced.mdp, conf);
    let flat;
    let (mdp, lo, hi) = match &reduced.chain_weights {
        Some(w) => {
            flat = flatten_intervals(&reduced.mdp, &lo, &hi, w);
            (&flat.0, flat.1.clone(), flat.2.clone())
        }
        None => (&reduced.mdp, lo, hi),
    };
    let (lower, upper, sweeps, converged) = match steps {
        Some(k) => {
            let n = (mdp.num_states() as u64).max(1);
            let (l, u, rounds, settled) = robust_bounded(mdp, &lo, &hi, &reduced.target, opt, k, max_sweeps / n);
            if settled {
                (l, u, rounds.saturating_mul(n), true)
            } else {
                // Stopped early: the bounded value lies between the rounds done and the
                // unbounded value (bounded reachability only grows with the bound).
                let (_, ub, s, _) = robust_unbounded(mdp, &lo, &hi, &reduced.target, opt, precision, max_sweeps);
                (l, ub.max(u), rounds.saturating_mul(n).saturating_add(s), false)
            }
        }
        None => robust_unbounded(mdp, &lo, &hi, &reduced.target, opt, precision, max_sweeps),
    };
    RobustBounds { lower, upper, sweeps, converged, estimates: m }
}

/// Checks, before any query is evaluated, that `conf` can be applied to `pmm`: the level lies in
/// (0, 1) and every random choice (a state and input with more than one outcome) carries an
/// observation count on each outcome.
///
/// # Errors
/// [`ProbError::Unsupported`] for a level outside (0, 1), [`ProbError::Model`] naming the first
/// state and input without counts.
pub fn validate(pmm: &Pmm, conf: &Confidence) -> Result<(), ProbError> {
    if !(conf.level > 0.0 && conf.level < 1.0) {
        return Err(ProbError::Unsupported(format!("confidence level {} is not in (0, 1)", conf.level)));
    }
    for s in pmm.state_ids() {
        for i in pmm.enabled(s) {
            let d = pmm.distribution(s, i);
            if d.len() > 1 && d.iter().any(|b| b.stats.as_ref().is_none_or(|st| st.count == 0)) {
                return Err(ProbError::Model(format!(
                    "confidence intervals need observation counts, but state {} on input {} has a transition \
                     without one (learn the PMM from data, or drop the confidence option)",
                    pmm.state(s).label,
                    pmm.inputs().symbol(i)
                )));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn binom_tail_ge(x: u64, n: u64, p: f64) -> f64 {
        // P(X >= x) for X ~ Bin(n, p), by direct summation.
        (x..=n)
            .map(|k| {
                let ln_c = ln_gamma(n as f64 + 1.0) - ln_gamma(k as f64 + 1.0) - ln_gamma((n - k) as f64 + 1.0);
                (ln_c + k as f64 * p.ln() + (n - k) as f64 * (1.0 - p).ln()).exp()
            })
            .sum()
    }

    #[test]
    fn special_functions() {
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-12);
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-12);
        // Beta(1, 1) is uniform; Beta(2, 1) has CDF x^2.
        assert!((beta_cdf(0.3, 1.0, 1.0) - 0.3).abs() < 1e-14);
        assert!((beta_cdf(0.3, 2.0, 1.0) - 0.09).abs() < 1e-14);
        assert!((beta_quantile(0.25, 2.0, 1.0) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn clopper_pearson_matches_its_definition() {
        let alpha = 0.05;
        // Closed forms at the edges.
        let (lo, hi) = binomial_interval(IntervalMethod::ClopperPearson, 0, 20, alpha);
        assert_eq!(lo, 0.0);
        assert!((hi - (1.0 - 0.025f64.powf(1.0 / 20.0))).abs() < 1e-10);
        let (lo, hi) = binomial_interval(IntervalMethod::ClopperPearson, 20, 20, alpha);
        assert!((lo - 0.025f64.powf(1.0 / 20.0)).abs() < 1e-10);
        assert_eq!(hi, 1.0);
        // Interior: the lower end is the p at which P(X >= n) = alpha/2, the upper end the p at
        // which P(X <= n) = alpha/2.
        let (lo, hi) = binomial_interval(IntervalMethod::ClopperPearson, 30, 40, alpha);
        assert!((binom_tail_ge(30, 40, lo) - 0.025).abs() < 1e-9, "{lo}");
        assert!((1.0 - binom_tail_ge(31, 40, hi) - 0.025).abs() < 1e-9, "{hi}");
        // Symmetry.
        let (lo2, hi2) = binomial_interval(IntervalMethod::ClopperPearson, 10, 40, alpha);
        assert!((lo2 - (1.0 - hi)).abs() < 1e-9 && (hi2 - (1.0 - lo)).abs() < 1e-9);
        let (l, h) = binomial_interval(IntervalMethod::Hoeffding, 30, 40, alpha);
        let eps = (40f64.ln() / 80.0).sqrt();
        assert!((l - (0.75 - eps)).abs() < 1e-15 && (h - (0.75 + eps).min(1.0)).abs() < 1e-15);
    }

    #[test]
    fn nature_puts_mass_on_the_best_successors() {
        let lo = [0.1, 0.2, 0.3];
        let hi = [0.5, 0.6, 0.7];
        let mut v = vec![(1.0, 0), (0.0, 1), (0.5, 2)];
        // Max: lows 0.1+0.2+0.3 = 0.6, 0.4 left: +0.4 to successor 0 (value 1) -> 0.5*1 + 0.2*0 + 0.3*0.5.
        assert!((robust_choice(&lo, &hi, &mut v, true) - 0.65).abs() < 1e-15);
        // Min: +0.4 to successor 1 (value 0) -> 0.1*1 + 0.6*0 + 0.3*0.5.
        assert!((robust_choice(&lo, &hi, &mut v, false) - 0.25).abs() < 1e-15);
    }
}
