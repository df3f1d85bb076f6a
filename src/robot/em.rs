//! EM structure–policy co-training (the paper's Algorithm 2, Eqs. 5–6): a trainable feature
//! encoder φ_θ ([`FeatureEncoder`]) and the ENAP structure are refined in turns.
//!
//! Use it through [`crate::robot::enap::train_enap`] with [`EnapConfig::em`] set (`enap train
//! enap --em-rounds K`); [`EmReport`] says what every round found.
//!
//! Round k (from 0) does:
//! 1. **E-step.** φ_k = φ_θ(o) for every step (φ_0 is the raw features: the encoder starts as
//!    the identity), symbolize φ_k (HDBSCAN, or K-means at HDBSCAN's count with
//!    [`crate::robot::SymbolizerConfig::kmeans`]), train the history encoder if
//!    [`EnapConfig::encoder`] asks for one (`rnn:train`), learn the PMM with the extended L*,
//!    and replay the demonstrations through the PMM controller (state q_t, a_base).
//! 2. **Stop rule.** Round k is the last one when k = [`EmConfig::rounds`], or when k ≥ 1 and
//!    the structure stopped changing: the same number of symbols and of PMM states as round
//!    k − 1 and an adjusted Rand index of at least [`EmConfig::stop_ari`] between the two
//!    rounds' symbols. The last round's structure is kept, and the residual is trained on it
//!    with φ frozen, exactly as without EM but on φ_k (so the saved symbolizer, PMM and residual
//!    all see the saved encoder's features).
//! 3. **M-step** (not in the last round). A fresh residual π_ψ (the paper's inputs: one-hot
//!    q_t, f_t, standardised a_base) and the encoder are trained together on
//!    J = ‖((a_t − a_base) / scale) − π_ψ(q_t, f_t, a_base)‖² / |A| + λ · ½‖f_t − μ_{c_t}‖²
//!    (Eq. 5), where f_t = (φ_θ(o_t) − m) / s is the encoded feature in standardised units,
//!    c_t the step's E-step symbol and μ_c the mean of f over the training steps with symbol c
//!    at the E-step (fixed during the M-step; noise steps have no centre and add nothing). The
//!    gradient of both terms reaches θ; the PMM is frozen. Adam, [`EmConfig::epochs`] passes,
//!    minibatches of [`EmConfig::batch_size`] steps, on the same training episodes as the final
//!    residual (the held-out ones only report).
//!
//! The per-round report has the symbols, HDBSCAN's noise steps, the PMM states, the BC loss
//! (the M-step's last epoch, or the final residual's for the last round, both in the residual's
//! scaled units), and, when the dataset has ground-truth phases, the adjusted Rand index between
//! the symbols (noise as one more label) and the phases and structure recovery against the task
//! automaton ([`crate::robot::metrics::data_structure`]).
//!
//! Seeded and deterministic: the same data, settings and seed give the same policy bytes.

use candle_core::{DType, Device, Tensor};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use serde_json::{json, Value};

use super::enap::{
    check_data, extract, fit_residual, held_out_episodes, replay_controller, residual_scale, EnapConfig, EnapError,
    EnapTraining,
};
use super::feature_encoder::FeatureEncoder;
use super::metrics::{adjusted_rand_index, data_structure, Structure};
use super::nn::{shuffled_batches, Adam, Dense, Mlp, Optimizer as _, ParamStore, Standardizer};
use super::sim::Task;
use crate::data::{Columns, Dataset};

/// Mixed into the seed for the encoder's initial weights.
const ENCODER_SALT: u64 = 0xE4C0_0000;
/// Mixed into the seed (plus the round) for each M-step's residual and batch order.
const M_STEP_SALT: u64 = 0x4D57_0000;

/// Settings of EM co-training. [`Default`] is the documented setting.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct EmConfig {
    /// Most M-steps K (the structure is extracted K + 1 times). Default 3; at least 1.
    pub rounds: usize,
    /// Hidden width of the encoder's MLP. Default 64.
    pub hidden: usize,
    /// λ_reg, the weight of L_center. Default 0.1 (the paper gives no value).
    pub lambda_center: f64,
    /// Passes over the training steps in each M-step. Default 20.
    pub epochs: usize,
    /// Minibatch size of the M-step in steps. Default 256.
    pub batch_size: usize,
    /// The M-step's optimizer. Default Adam, lr 1e-3.
    pub adam: Adam,
    /// Stop early when two rounds' symbols agree at least this well (adjusted Rand index) and
    /// their symbol and state counts are equal. Default 0.99; above 1: never stop early.
    pub stop_ari: f64,
    /// The task whose automaton structure recovery compares with; `None`: the one task whose
    /// phases include every phase the dataset records (none without phases).
    pub task: Option<Task>,
}

impl Default for EmConfig {
    fn default() -> Self {
        Self {
            rounds: 3,
            hidden: 64,
            lambda_center: 0.1,
            epochs: 20,
            batch_size: 256,
            adam: Adam::default(),
            stop_ari: 0.99,
            task: None,
        }
    }
}

impl EmConfig {
    pub(crate) fn validate(&self) -> Result<(), String> {
        if self.rounds == 0 || self.hidden == 0 || self.epochs == 0 || self.batch_size == 0 {
            return Err("EM: the rounds, encoder width, epochs and batch size must each be at least 1".into());
        }
        if !(self.lambda_center >= 0.0 && self.lambda_center.is_finite()) {
            return Err(format!("EM: λ_center must be a non-negative number, got {}", self.lambda_center));
        }
        if !(self.adam.lr > 0.0 && self.adam.lr.is_finite()) {
            return Err(format!("EM: the learning rate must be a positive number, got {}", self.adam.lr));
        }
        if self.stop_ari.is_nan() {
            return Err("EM: the stopping ARI must be a number".into());
        }
        Ok(())
    }
}

/// What one EM round found.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EmRound {
    /// The round, from 0 (round 0 symbolizes the raw features).
    pub round: usize,
    /// Symbols of the E-step (noise included when it is a symbol).
    pub symbols: usize,
    /// Steps HDBSCAN left as noise.
    pub noise_steps: usize,
    /// States of the learned PMM.
    pub states: usize,
    /// Adjusted Rand index between the symbols and the ground-truth phases (`None` without phases).
    pub ari: Option<f64>,
    /// Adjusted Rand index between these symbols and the previous round's (`None` in round 0).
    pub ari_previous: Option<f64>,
    /// Structure recovery against the task automaton (`None` without phases or task).
    pub structure: Option<Structure>,
    /// BC loss (mean squared scaled residual error) on the training steps: the M-step's last
    /// epoch, or the final residual's kept epoch in the last round.
    pub bc_loss: f64,
    /// The same on the held-out episodes (`None` when nothing is held out).
    pub held_out_bc_loss: Option<f64>,
    /// ½‖f − μ_c‖² averaged over the training steps in the M-step's last epoch (`None` in the
    /// last round, which has no M-step).
    pub center_loss: Option<f64>,
}

/// Why EM stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EmStop {
    /// Two rounds in a row gave the same structure ([`EmConfig::stop_ari`]).
    Converged,
    /// [`EmConfig::rounds`] M-steps were run.
    Rounds,
}

/// The rounds of an EM run.
#[derive(Clone, Debug, PartialEq)]
pub struct EmReport {
    /// Every round, the last one being the structure the policy keeps.
    pub rounds: Vec<EmRound>,
    /// Why it stopped.
    pub stopped: EmStop,
    /// The task structure recovery compared with.
    pub task: Option<Task>,
}

impl EmReport {
    /// The report as JSON (as in the policy file's `training.em` and `--json`).
    pub fn to_json(&self, config: &EmConfig) -> Value {
        json!({
            "rounds_max": config.rounds,
            "hidden": config.hidden,
            "lambda_center": config.lambda_center,
            "epochs": config.epochs,
            "batch_size": config.batch_size,
            "lr": config.adam.lr,
            "stop_ari": config.stop_ari,
            "task": self.task.map(Task::name),
            "stopped": self.stopped,
            "rounds": self.rounds,
        })
    }
}

impl EmReport {
    /// The rounds as a text table (one header line, one line per round), for people.
    pub fn table(&self) -> String {
        let opt = |x: Option<f64>| x.map_or("-".to_string(), |x| format!("{x:.3}"));
        let mut out = format!(
            "EM round  symbols  noise  states  ARI(phases)  ARI(prev)  structure  BC loss  held-out  L_center{}\n",
            self.task.map_or(String::new(), |t| format!("  (task {})", t.name()))
        );
        for r in &self.rounds {
            let s = r.structure.as_ref().map_or("-".to_string(), |s| {
                let q = if s.quotient_isomorphic {
                    " q=task"
                } else if s.quotient_demonstrated {
                    " q=demos"
                } else {
                    ""
                };
                format!("{}{}{q}", s.skeleton_states, if s.isomorphic { " iso" } else { "" })
            });
            out += &format!(
                "{:>8}  {:>7}  {:>5}  {:>6}  {:>11}  {:>9}  {:>9}  {:>7.4}  {:>8}  {:>8}\n",
                r.round,
                r.symbols,
                r.noise_steps,
                r.states,
                opt(r.ari),
                opt(r.ari_previous),
                s,
                r.bc_loss,
                opt(r.held_out_bc_loss),
                opt(r.center_loss)
            );
        }
        out += &format!(
            "EM stopped: {}\n",
            match self.stopped {
                EmStop::Converged => "the structure stopped changing",
                EmStop::Rounds => "all rounds run",
            }
        );
        out
    }
}

/// The one task whose phase names include every phase `data` records.
fn truth_task(data: &Dataset) -> Option<Task> {
    let (names, _) = data.phases()?;
    let mut fits = Task::ALL.into_iter().filter(|t| names.symbols().iter().all(|n| t.phases().contains(&n.as_str())));
    match (fits.next(), fits.next()) {
        (Some(t), None) => Some(t),
        _ => None,
    }
}

/// `data` with its features replaced.
fn with_features(data: &Dataset, features: Columns<f64>) -> Dataset {
    let mut d = data.clone();
    d.features = Some(features);
    d
}

/// What one M-step left: the losses of its last epoch.
struct MStep {
    bc: f64,
    held_out_bc: Option<f64>,
    center: f64,
}

/// Runs EM co-training and then the residual on the kept structure (called by `train_enap`).
pub(crate) fn train_em(data: &Dataset, config: &EnapConfig, em: &EmConfig) -> Result<EnapTraining, EnapError> {
    let features = check_data(data)?;
    let d = features.dim;
    let episodes = data.num_episodes();
    let held = held_out_episodes(data, config);
    let rows_of = |want: bool| -> Vec<usize> {
        (0..episodes).filter(|&e| held[e] == want).flat_map(|e| data.episode_range(e)).collect()
    };
    let (train_rows, held_rows) = (rows_of(false), rows_of(true));
    let gather = |rows: &[usize], src: &[f64], dim: usize| -> Vec<f64> {
        rows.iter().flat_map(|&r| src[r * dim..(r + 1) * dim].iter().copied()).collect()
    };
    let input = Standardizer::fit(&gather(&train_rows, &features.data, d), d);
    let task = em.task.or_else(|| truth_task(data));
    let phases: Option<Vec<usize>> = data.phases().map(|(_, p)| p.iter().map(|x| x.index()).collect());

    // φ_θ: the identity plus an MLP whose last layer starts at zero.
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed ^ ENCODER_SALT);
    let mut enc_params = ParamStore::new();
    let zeros = |shape: &[usize]| Tensor::zeros(shape, DType::F32, &Device::Cpu);
    let first = Dense::new(&mut enc_params, "encoder.0", d, em.hidden, &mut rng)?;
    let last = Dense {
        weight: enc_params.push("encoder.1.weight", zeros(&[d, em.hidden])?)?,
        bias: enc_params.push("encoder.1.bias", zeros(&[d])?)?,
    };
    let net = Mlp { layers: vec![first, last] };
    let as_encoder = |p: &ParamStore| -> Result<FeatureEncoder, EnapError> {
        FeatureEncoder::from_parts(input.clone(), p.to_safetensors()?).map_err(EnapError::Backend)
    };
    let mut encoder = as_encoder(&enc_params)?;

    let mut rounds: Vec<EmRound> = Vec::new();
    let mut previous: Option<Vec<usize>> = None;
    for k in 0..=em.rounds {
        let phi = if k == 0 { features.clone() } else { encoder.encode_rows(features) };
        let dk = with_features(data, phi);
        let ex = extract(&dk, config)?;
        let symbols: Vec<usize> = ex.fit.symbols.iter().map(|s| s.index()).collect();
        let structure = match task {
            Some(t) => data_structure(&ex.pmm, &ex.symbolized, t).map_err(|e| EnapError::Config(e.to_string()))?,
            None => None,
        };
        let mut round = EmRound {
            round: k,
            symbols: ex.fit.symbolizer.inputs().len(),
            noise_steps: ex.fit.noise_steps,
            states: ex.pmm.num_states(),
            ari: phases.as_ref().map(|p| adjusted_rand_index(&symbols, p)),
            ari_previous: previous.as_ref().map(|p| adjusted_rand_index(&symbols, p)),
            structure,
            bc_loss: f64::NAN,
            held_out_bc_loss: None,
            center_loss: None,
        };
        let converged = rounds.last().is_some_and(|p: &EmRound| {
            p.symbols == round.symbols && p.states == round.states && round.ari_previous >= Some(em.stop_ari)
        });
        if converged || k == em.rounds {
            let stopped = if converged { EmStop::Converged } else { EmStop::Rounds };
            // The final residual, trained as without EM on φ_k; its loss is the round's.
            let mut report = EmReport { rounds: rounds.clone(), stopped, task };
            let mut placeholder = round.clone();
            placeholder.bc_loss = 0.0;
            report.rounds.push(placeholder);
            let mut run = fit_residual(&dk, config, ex, Some((encoder, report.to_json(em))))?;
            round.bc_loss = run.train_loss;
            round.held_out_bc_loss = run.held_out_loss;
            *report.rounds.last_mut().expect("pushed") = round;
            run.policy.set_em_json(report.to_json(em));
            run.em = Some(report);
            return Ok(run);
        }
        // M-step.
        // The encoder's input is the raw features o, not φ_k: φ_θ is applied inside the graph.
        let m = m_step(&dk, config, em, &ex, &net, &enc_params, &input, features, (&train_rows, &held_rows), k)?;
        round.bc_loss = m.bc;
        round.held_out_bc_loss = m.held_out_bc;
        round.center_loss = Some(m.center);
        rounds.push(round);
        previous = Some(symbols);
        encoder = as_encoder(&enc_params)?;
    }
    unreachable!("the last round returns")
}

/// The tensors of one M-step over `rows`.
struct Batchable {
    z: Tensor,
    q: Tensor,
    a_base: Tensor,
    target: Tensor,
    centre: Tensor,
    mask: Tensor,
}

/// L_center = ½‖f − μ_c‖² per row (`f`, `centre`: `[n, d]`), times `mask` (`[n, 1]`: 0 for
/// noise steps), averaged over the n rows.
fn center_loss(f: &Tensor, centre: &Tensor, mask: &Tensor) -> Result<Tensor, candle_core::Error> {
    (f - centre)?.sqr()?.broadcast_mul(mask)?.sum(1)?.mean_all()? * 0.5
}

#[allow(clippy::too_many_arguments)]
fn m_step(
    dk: &Dataset,
    config: &EnapConfig,
    em: &EmConfig,
    ex: &super::enap::Extracted,
    net: &Mlp,
    enc_params: &ParamStore,
    input: &Standardizer,
    o: &Columns<f64>,
    (train_rows, held_rows): (&[usize], &[usize]),
    round: usize,
) -> Result<MStep, EnapError> {
    let phi = dk.features().expect("checked"); // φ_k, what the E-step symbolized
    let (d, act_dim) = (phi.dim, dk.action_dim());
    let (a_base, replay) = replay_controller(dk, phi, ex)?;
    let actions = &dk.actions().data;
    let states = ex.pmm.num_states();
    let scale = residual_scale(train_rows, actions, &a_base, act_dim);
    let gather = |rows: &[usize], src: &[f64], dim: usize| -> Vec<f64> {
        rows.iter().flat_map(|&r| src[r * dim..(r + 1) * dim].iter().copied()).collect()
    };
    let action_std = Standardizer::fit(&gather(train_rows, actions, act_dim), act_dim);
    let clusters = ex.fit.symbolizer.clusters();
    // μ_c: the mean standardised feature f = (φ − m) / s of each cluster's training steps.
    let f_of = |r: usize| phi.row(r).iter().zip(&input.mean).zip(&input.std).map(|((x, m), s)| (x - m) / s);
    let mut sums = vec![vec![0.0f64; d]; clusters];
    let mut counts = vec![0usize; clusters];
    for &r in train_rows {
        let c = ex.fit.symbols[r].index();
        if c < clusters {
            counts[c] += 1;
            sums[c].iter_mut().zip(f_of(r)).for_each(|(s, x)| *s += x);
        }
    }
    let centres: Vec<Vec<f64>> =
        sums.into_iter().zip(&counts).map(|(s, &n)| s.into_iter().map(|x| x / n.max(1) as f64).collect()).collect();

    let build = |rows: &[usize]| -> Result<Batchable, EnapError> {
        let n = rows.len();
        let t = |v: Vec<f32>, cols: usize| Tensor::from_vec(v, (n, cols), &Device::Cpu);
        let z = input.apply_rows(&gather(rows, &o.data, d));
        let mut q = vec![0.0f32; n * states];
        let mut centre = vec![0.0f32; n * d];
        let mut mask = vec![0.0f32; n];
        let mut target = Vec::with_capacity(n * act_dim);
        for (i, &r) in rows.iter().enumerate() {
            q[i * states + replay[r].0] = 1.0;
            let c = ex.fit.symbols[r].index();
            if c < clusters {
                mask[i] = 1.0;
                centre[i * d..(i + 1) * d].iter_mut().zip(&centres[c]).for_each(|(y, x)| *y = *x as f32);
            }
            for k in 0..act_dim {
                target.push(((actions[r * act_dim + k] - a_base[r * act_dim + k]) / scale[k]) as f32);
            }
        }
        Ok(Batchable {
            z: t(z, d)?,
            q: t(q, states)?,
            a_base: t(action_std.apply_rows(&gather(rows, &a_base, act_dim)), act_dim)?,
            target: t(target, act_dim)?,
            centre: t(centre, d)?,
            mask: t(mask, 1)?,
        })
    };
    let train = build(train_rows)?;
    let held = if held_rows.is_empty() { None } else { Some(build(held_rows)?) };

    // A fresh residual (Algorithm 2, line 9), the paper's inputs.
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed ^ (M_STEP_SALT + round as u64));
    let mut res_params = ParamStore::new();
    let first = Dense::new(&mut res_params, "residual.0", states + d + act_dim, config.hidden, &mut rng)?;
    let last = Dense {
        weight: res_params.uniform("residual.1.weight", &[act_dim, config.hidden], config.init_scale, &mut rng)?,
        bias: res_params.push("residual.1.bias", Tensor::zeros(act_dim, DType::F32, &Device::Cpu)?)?,
    };
    let residual = Mlp { layers: vec![first, last] };
    let mut vars = enc_params.vars();
    vars.extend(res_params.vars());
    let mut opt = em.adam.build(vars)?;
    let losses = |b: &Batchable| -> Result<(Tensor, Tensor), EnapError> {
        let f = (&b.z + net.forward(&b.z)?)?;
        let x = Tensor::cat(&[&b.q, &f, &b.a_base], 1)?;
        let bc = (residual.forward(&x)? - &b.target)?.sqr()?.mean_all()?;
        Ok((bc, center_loss(&f, &b.centre, &b.mask)?))
    };
    let nt = train_rows.len();
    let (mut bc_sum, mut center_sum) = (0.0, 0.0);
    for _ in 0..em.epochs {
        (bc_sum, center_sum) = (0.0, 0.0);
        for batch in shuffled_batches(nt, em.batch_size, &mut rng) {
            let idx = Tensor::from_slice(&batch, batch.len(), &Device::Cpu)?;
            let b = Batchable {
                z: train.z.index_select(&idx, 0)?,
                q: train.q.index_select(&idx, 0)?,
                a_base: train.a_base.index_select(&idx, 0)?,
                target: train.target.index_select(&idx, 0)?,
                centre: train.centre.index_select(&idx, 0)?,
                mask: train.mask.index_select(&idx, 0)?,
            };
            let (bc, center) = losses(&b)?;
            let loss = (&bc + (&center * em.lambda_center)?)?;
            opt.backward_step(&loss)?;
            bc_sum += f64::from(bc.to_scalar::<f32>()?) * batch.len() as f64;
            center_sum += f64::from(center.to_scalar::<f32>()?) * batch.len() as f64;
        }
    }
    let held_out_bc = match &held {
        Some(h) => Some(f64::from(losses(h)?.0.to_scalar::<f32>()?)),
        None => None,
    };
    Ok(MStep { bc: bc_sum / nt.max(1) as f64, held_out_bc, center: center_sum / nt.max(1) as f64 })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::enap::{train_enap, EnapPolicy};
    use crate::robot::eval::record;
    use crate::robot::{Observation, Policy};
    use candle_core::Var;

    #[test]
    fn the_centre_loss_and_its_gradient_on_a_hand_example() {
        // Rows f = [1, 2] (centre [0, 0]) and [3, 3] (centre [1, 1]); a third, noise row [9, 9]
        // is masked out. ½(1 + 4) = 2.5, ½(4 + 4) = 4, 0 → mean (2.5 + 4 + 0) / 3 = 6.5 / 3.
        let dev = &Device::Cpu;
        let f = Var::from_tensor(&Tensor::new(&[[1.0f32, 2.0], [3.0, 3.0], [9.0, 9.0]], dev).unwrap()).unwrap();
        let centre = Tensor::new(&[[0.0f32, 0.0], [1.0, 1.0], [0.0, 0.0]], dev).unwrap();
        let mask = Tensor::new(&[[1.0f32], [1.0], [0.0]], dev).unwrap();
        let loss = center_loss(f.as_tensor(), &centre, &mask).unwrap();
        assert!((loss.to_scalar::<f32>().unwrap() - 6.5 / 3.0).abs() < 1e-6);
        // ∂/∂f = mask · (f − μ) / n: [[1, 2], [2, 2], [0, 0]] / 3.
        let grads = loss.backward().unwrap();
        let g: Vec<Vec<f32>> = grads.get(f.as_tensor()).unwrap().to_vec2().unwrap();
        let want = [[1.0, 2.0], [2.0, 2.0], [0.0, 0.0]];
        for (row, w) in g.iter().zip(want) {
            for (x, y) in row.iter().zip(w) {
                assert!((x - y / 3.0).abs() < 1e-6, "{g:?}");
            }
        }
    }

    fn tiny(em: Option<EmConfig>) -> EnapConfig {
        EnapConfig { hidden: 16, epochs: 3, seed: 1, em, ..EnapConfig::default() }
    }

    fn em(rounds: usize) -> EmConfig {
        EmConfig { rounds, hidden: 8, epochs: 2, stop_ari: 2.0, ..EmConfig::default() }
    }

    #[test]
    fn one_round_starts_from_the_raw_structure_and_the_policy_carries_its_encoder() {
        let (data, _) = record(Task::PegInsert, 12, 4, |_| {}).unwrap();
        let off = train_enap(&data, &tiny(None)).unwrap();
        let on = train_enap(&data, &tiny(Some(em(1)))).unwrap();
        assert!(off.em.is_none() && off.policy.feature_encoder().is_none());
        let report = on.em.as_ref().unwrap();
        assert_eq!((report.rounds.len(), report.stopped, report.task), (2, EmStop::Rounds, Some(Task::PegInsert)));
        // Round 0 symbolizes the raw features: the structure without EM.
        let r0 = &report.rounds[0];
        assert_eq!((r0.round, r0.symbols, r0.states), (0, off.symbols, off.states));
        assert!(r0.ari.is_some() && r0.structure.is_some() && r0.ari_previous.is_none());
        assert!(r0.center_loss.is_some_and(|c| c.is_finite() && c >= 0.0) && r0.bc_loss.is_finite());
        // The last round is the kept structure: its counts and loss are the policy's.
        let r1 = &report.rounds[1];
        assert_eq!((r1.round, r1.symbols, r1.states, r1.center_loss), (1, on.symbols, on.states, None));
        assert_eq!((r1.bc_loss, r1.held_out_bc_loss), (on.train_loss, on.held_out_loss));
        assert!(r1.ari_previous.is_some());
        // The encoder moved away from the identity in the M-step.
        let enc = on.policy.feature_encoder().unwrap();
        let eps = data.to_episodes();
        let o = eps[0].steps[5].features.clone().unwrap();
        let mut phi = vec![0.0; o.len()];
        enc.encode_into(&o, &mut phi, &mut Default::default());
        assert_ne!(phi, o);
        // Files: without EM version 1 and no encoder; with EM version 2, the encoder and the rounds.
        let (t_off, t_on) = (off.policy.to_json_string(), on.policy.to_json_string());
        let v: Value = serde_json::from_str(&t_on).unwrap();
        assert_eq!((v["version"].as_u64(), v["feature_encoder"]["hidden"].as_u64()), (Some(2), Some(8)));
        assert_eq!(v["training"]["em"]["rounds"][1]["bc_loss"].as_f64(), Some(on.train_loss));
        let v: Value = serde_json::from_str(&t_off).unwrap();
        assert!(v["version"] == 1 && v.get("feature_encoder").is_none() && v["training"].get("em").is_none());
        // Deterministic, and the file acts as the trained policy does.
        assert_eq!(train_enap(&data, &tiny(Some(em(1)))).unwrap().policy.to_json_string(), t_on);
        let mut loaded = EnapPolicy::from_json_str(&t_on, "p.enap").unwrap();
        assert_eq!(loaded.to_json_string(), t_on);
        let mut trained = on.policy.clone();
        trained.reset(0);
        loaded.reset(0);
        for s in &eps[1].steps {
            let obs = Observation { features: s.features.clone().unwrap(), image: None };
            assert_eq!(trained.act(&obs).unwrap(), loaded.act(&obs).unwrap());
        }
        // A replay symbolizes as the policy does online: through φ_θ, then the nearest centroid.
        let symbolized = on.policy.symbolize(data.clone()).unwrap();
        trained.reset(0);
        for (s, r) in eps[2].steps.iter().zip(data.episode_range(2)) {
            trained.act(&Observation { features: s.features.clone().unwrap(), image: None }).unwrap();
            assert_eq!(trained.base().last_symbol(), symbolized.symbols().unwrap()[r], "step {r}");
        }
    }

    #[test]
    fn a_structure_that_stops_changing_ends_the_rounds() {
        let (data, _) = record(Task::PegInsert, 12, 4, |_| {}).unwrap();
        // With stop_ari −1 any round with the previous round's symbol and state counts stops.
        let e = EmConfig { stop_ari: -1.0, ..em(3) };
        let run = train_enap(&data, &tiny(Some(e))).unwrap();
        let r = &run.em.unwrap();
        let last = r.rounds.last().unwrap();
        let prev = &r.rounds[r.rounds.len() - 2];
        match r.stopped {
            EmStop::Converged => {
                assert!(r.rounds.len() <= 4 && (prev.symbols, prev.states) == (last.symbols, last.states))
            }
            EmStop::Rounds => assert_eq!(r.rounds.len(), 4),
        }
        assert!(r.rounds.windows(2).all(|w| w[1].round == w[0].round + 1));
    }

    #[test]
    fn a_nan_in_the_encoder_weights_names_the_tensor() {
        use base64::Engine as _;
        let (data, _) = record(Task::PegInsert, 8, 4, |_| {}).unwrap();
        let text = train_enap(&data, &tiny(Some(em(1)))).unwrap().policy.to_json_string();
        let mut v: Value = serde_json::from_str(&text).unwrap();
        let b64 = &base64::engine::general_purpose::STANDARD;
        let enc = &v["feature_encoder"];
        let tensors =
            crate::robot::nn::safetensors_to_tensors(&b64.decode(enc["weights"]["data"].as_str().unwrap()).unwrap())
                .unwrap();
        let mut named: Vec<(String, Tensor)> = tensors.into_iter().collect();
        named.sort_by(|a, b| a.0.cmp(&b.0));
        for (name, t) in &mut named {
            if name == "encoder.0.bias" {
                let mut x = t.to_vec1::<f32>().unwrap();
                x[2] = f32::NAN;
                *t = Tensor::new(x, &Device::Cpu).unwrap();
            }
        }
        let bytes = crate::robot::nn::tensors_to_safetensors(named).unwrap();
        v["feature_encoder"]["weights"]["data"] = json!(b64.encode(bytes));
        let err = EnapPolicy::from_json_str(&v.to_string(), "p.enap").unwrap_err().to_string();
        assert_eq!(
            err,
            "p.enap: at $.feature_encoder.weights.data: tensor `encoder.0`: a weight is not a finite number \
             (value 2 of a tensor of shape [8])"
        );
    }
}
