//! Trajectory datasets: recorded episodes of (input symbol, continuous action) steps, the data
//! the extended L* ([`crate::learn::extended`]), the symbolizer and the passive learners learn
//! from. Files are read by [`crate::io::dataset`] (JSON Lines and NumPy `.npz`).
//!
//! The [`Dataset`] is stored column-wise (one flat array per field, episodes as offsets), so a
//! million steps cost a few flat allocations. Build one in code with [`Dataset::from_episodes`]
//! (row form, validated like a file) or [`Dataset::from_columns`].
//!
//! Every validation error is an [`IoError`] naming the source and, with [`Location::Episode`],
//! the episode (its id) and step: non-finite numbers, ragged dimensions, unknown symbols, empty
//! episodes, missing fields, an empty dataset.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::{IoError, Location};
use crate::automata::{Alphabet, SymbolIdx};

/// One step of an episode in row form (see [`Dataset::from_episodes`]).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Step {
    /// The input symbol observed at this step (`None` when only features are given).
    pub input: Option<String>,
    /// The continuous action taken.
    pub action: Vec<f64>,
    /// Raw features, to be symbolized.
    pub features: Option<Vec<f64>>,
    /// A history embedding computed elsewhere (of the history up to and including this step).
    pub embedding: Option<Vec<f32>>,
    /// The ground-truth phase of the step (recorded by a simulator). Only metrics and tests
    /// read it; no learner does.
    pub phase: Option<String>,
}

/// One episode in row form.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Episode {
    /// Episode id (as written in the file; the index for `.npz`).
    pub id: String,
    /// The steps, in time order.
    pub steps: Vec<Step>,
}

/// A dense row-major matrix of `rows × dim` values.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Columns<T> {
    /// Number of values per row.
    pub dim: usize,
    /// `rows * dim` values, row after row.
    pub data: Vec<T>,
}

impl<T> Columns<T> {
    /// Row `r`.
    #[inline]
    pub fn row(&self, r: usize) -> &[T] {
        &self.data[r * self.dim..(r + 1) * self.dim]
    }
}

/// A trajectory dataset, stored column-wise over all steps of all episodes.
///
/// Steps are numbered globally (`0..num_steps()`, episode after episode); episode `e` owns the
/// rows [`Dataset::episode_range`]`(e)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Dataset {
    pub(crate) source: PathBuf,
    pub(crate) inputs: Alphabet<String>,
    pub(crate) episode_ids: Vec<String>,
    pub(crate) offsets: Vec<usize>,
    pub(crate) actions: Columns<f64>,
    pub(crate) symbols: Option<Vec<SymbolIdx>>,
    pub(crate) features: Option<Columns<f64>>,
    pub(crate) embeddings: Option<Columns<f32>>,
    /// Ground-truth phase names and the phase of every step (never read by learners).
    pub(crate) phase_names: Alphabet<String>,
    pub(crate) phases: Option<Vec<SymbolIdx>>,
}

/// A view of one episode of a [`Dataset`].
#[derive(Clone, Copy, Debug)]
pub struct EpisodeRef<'a> {
    data: &'a Dataset,
    index: usize,
}

impl<'a> EpisodeRef<'a> {
    /// Episode index in the dataset.
    pub fn index(&self) -> usize {
        self.index
    }
    /// Episode id.
    pub fn id(&self) -> &'a str {
        &self.data.episode_ids[self.index]
    }
    /// Global step rows of this episode.
    pub fn rows(&self) -> std::ops::Range<usize> {
        self.data.episode_range(self.index)
    }
    /// Number of steps.
    pub fn len(&self) -> usize {
        self.rows().len()
    }
    /// Whether the episode has no steps (never true for a validated dataset).
    pub fn is_empty(&self) -> bool {
        self.rows().is_empty()
    }
    /// The input symbols of the episode, if the dataset has symbols.
    pub fn symbols(&self) -> Option<&'a [SymbolIdx]> {
        self.data.symbols.as_deref().map(|s| &s[self.rows()])
    }
    /// The action of step `t` of this episode.
    pub fn action(&self, t: usize) -> &'a [f64] {
        self.data.action(self.rows().start + t)
    }
}

pub(crate) fn err_at(path: &Path, episode: &str, step: Option<usize>, message: impl Into<String>) -> IoError {
    IoError::new(path, Location::Episode { line: None, episode: episode.to_string(), step }, message)
}

/// Why [`Dataset::split_held_out`] cannot split.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum SplitError {
    /// The fraction is not strictly between 0 and 1 (or is NaN).
    Fraction(f64),
    /// The dataset has fewer than two episodes (the count), so one cannot be held out and one kept.
    TooFewEpisodes(usize),
}

impl std::fmt::Display for SplitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SplitError::Fraction(x) => write!(f, "the held-out fraction must be strictly between 0 and 1, got {x}"),
            SplitError::TooFewEpisodes(n) => {
                write!(f, "holding episodes out needs at least 2 episodes, the dataset has {n}")
            }
        }
    }
}

impl std::error::Error for SplitError {}

impl Dataset {
    /// Builds a dataset from episodes in row form, validating it as if read from `source`
    /// (the name used in error messages).
    pub fn from_episodes(episodes: Vec<Episode>, source: impl AsRef<Path>) -> Result<Self, IoError> {
        let path = source.as_ref();
        let mut b = ColumnBuilder::new(path);
        for ep in episodes {
            b.begin_episode(ep.id, None)?;
            for (t, s) in ep.steps.into_iter().enumerate() {
                b.push_step(t, s.input.as_deref(), &s.action, s.features.as_deref(), s.embedding.as_deref())?;
                b.push_phase(t, s.phase.as_deref())?;
            }
            b.end_episode()?;
        }
        b.finish()
    }

    /// Builds a dataset from columns: `offsets` has one entry per episode plus the total step
    /// count (`offsets[e]..offsets[e+1]` are episode `e`'s rows); `symbols` index `inputs`.
    /// Validated like a file read from `source`.
    #[allow(clippy::too_many_arguments)]
    pub fn from_columns(
        source: impl AsRef<Path>,
        inputs: Alphabet<String>,
        episode_ids: Vec<String>,
        offsets: Vec<usize>,
        actions: Columns<f64>,
        symbols: Option<Vec<SymbolIdx>>,
        features: Option<Columns<f64>>,
        embeddings: Option<Columns<f32>>,
    ) -> Result<Self, IoError> {
        let path = source.as_ref().to_path_buf();
        let file_err = |m: String| IoError::new(&path, Location::File, m);
        if episode_ids.is_empty() {
            return Err(file_err("dataset has no episodes".into()));
        }
        if offsets.len() != episode_ids.len() + 1 || offsets[0] != 0 {
            return Err(file_err(format!(
                "episode offsets must start at 0 and have {} entries, found {}",
                episode_ids.len() + 1,
                offsets.len()
            )));
        }
        let n = *offsets.last().unwrap_or(&0);
        for e in 0..episode_ids.len() {
            if offsets[e + 1] <= offsets[e] {
                if offsets[e + 1] < offsets[e] {
                    return Err(file_err(format!("episode offsets decrease at episode {e}")));
                }
                return Err(err_at(&path, &episode_ids[e], None, "episode has no steps"));
            }
        }
        let check_len = |what: &str, len: usize, dim: usize| {
            if len != n * dim {
                Err(file_err(format!("{what} has {len} values, expected {n} steps × {dim}")))
            } else {
                Ok(())
            }
        };
        check_len("actions", actions.data.len(), actions.dim)?;
        if let Some(f) = &features {
            check_len("features", f.data.len(), f.dim)?;
        }
        if let Some(f) = &embeddings {
            check_len("embeddings", f.data.len(), f.dim)?;
        }
        if symbols.is_none() && features.is_none() {
            return Err(file_err("dataset has neither input symbols nor features".into()));
        }
        let ds = Self {
            source: path,
            inputs,
            episode_ids,
            offsets,
            actions,
            symbols,
            features,
            embeddings,
            phase_names: Alphabet::default(),
            phases: None,
        };
        ds.validate_values()?;
        Ok(ds)
    }

    fn validate_values(&self) -> Result<(), IoError> {
        let find_bad = |cols: &Columns<f64>| cols.data.iter().position(|x| !x.is_finite());
        let report = |what: &str, pos: usize, dim: usize, x: f64| {
            let row = pos / dim.max(1);
            let (e, t) = self.locate(row);
            err_at(
                &self.source,
                &self.episode_ids[e],
                Some(t),
                format!("`{what}[{}]` is {x}: expected a finite number", pos % dim.max(1)),
            )
        };
        if let Some(p) = find_bad(&self.actions) {
            return Err(report("action", p, self.actions.dim, self.actions.data[p]));
        }
        if let Some(f) = &self.features {
            if let Some(p) = find_bad(f) {
                return Err(report("features", p, f.dim, f.data[p]));
            }
        }
        if let Some(f) = &self.embeddings {
            if let Some(p) = f.data.iter().position(|x| !x.is_finite()) {
                return Err(report("embedding", p, f.dim, f.data[p] as f64));
            }
        }
        if let Some(s) = &self.symbols {
            if let Some(p) = s.iter().position(|x| x.index() >= self.inputs.len()) {
                let (e, t) = self.locate(p);
                return Err(err_at(
                    &self.source,
                    &self.episode_ids[e],
                    Some(t),
                    format!("unknown symbol {}: the input alphabet has {} symbols", s[p].0, self.inputs.len()),
                ));
            }
        }
        Ok(())
    }

    /// The file the dataset was read from (or the name given when built in code).
    pub fn source(&self) -> &Path {
        &self.source
    }
    /// The input alphabet (JSON Lines: order of first appearance; `.npz`: symbol id order).
    pub fn inputs(&self) -> &Alphabet<String> {
        &self.inputs
    }
    /// Number of episodes.
    pub fn num_episodes(&self) -> usize {
        self.episode_ids.len()
    }
    /// Total number of steps.
    pub fn num_steps(&self) -> usize {
        *self.offsets.last().unwrap_or(&0)
    }
    /// Action dimension.
    pub fn action_dim(&self) -> usize {
        self.actions.dim
    }
    /// Episode `e`.
    pub fn episode(&self, e: usize) -> EpisodeRef<'_> {
        EpisodeRef { data: self, index: e }
    }
    /// All episodes in order.
    pub fn episodes(&self) -> impl ExactSizeIterator<Item = EpisodeRef<'_>> {
        (0..self.num_episodes()).map(move |e| self.episode(e))
    }
    /// The global rows of episode `e`.
    pub fn episode_range(&self, e: usize) -> std::ops::Range<usize> {
        self.offsets[e]..self.offsets[e + 1]
    }
    /// Episode offsets: `num_episodes() + 1` entries, the last is `num_steps()`.
    pub fn offsets(&self) -> &[usize] {
        &self.offsets
    }
    /// Episode ids.
    pub fn episode_ids(&self) -> &[String] {
        &self.episode_ids
    }
    /// `(episode, step)` of global row `row`.
    pub fn locate(&self, row: usize) -> (usize, usize) {
        let e = self.offsets.partition_point(|&o| o <= row) - 1;
        (e, row - self.offsets[e])
    }
    /// The action of global row `row`.
    #[inline]
    pub fn action(&self, row: usize) -> &[f64] {
        self.actions.row(row)
    }
    /// All actions.
    pub fn actions(&self) -> &Columns<f64> {
        &self.actions
    }
    /// The input symbols of all steps (`None` when the dataset carries only features).
    pub fn symbols(&self) -> Option<&[SymbolIdx]> {
        self.symbols.as_deref()
    }
    /// Raw features of all steps, if present.
    pub fn features(&self) -> Option<&Columns<f64>> {
        self.features.as_ref()
    }
    /// History embeddings of all steps, if present (row `r`: the history through step `r`).
    pub fn embeddings(&self) -> Option<&Columns<f32>> {
        self.embeddings.as_ref()
    }
    /// Moves the embedding column out of the dataset (to hand it to an encoder without a copy).
    pub fn take_embeddings(&mut self) -> Option<Columns<f32>> {
        self.embeddings.take()
    }
    /// The ground-truth phase names and each step's phase (index into the names), when the
    /// dataset was recorded with them. For metrics and tests: learners must not read it.
    pub fn phases(&self) -> Option<(&Alphabet<String>, &[SymbolIdx])> {
        self.phases.as_deref().map(|p| (&self.phase_names, p))
    }

    /// Sets the ground-truth phases (readers of recorded files call this).
    pub(crate) fn set_phases(&mut self, names: Alphabet<String>, phases: Vec<SymbolIdx>) {
        self.phase_names = names;
        self.phases = Some(phases);
    }

    /// The dataset without its ground-truth phases.
    pub fn without_phases(mut self) -> Self {
        self.phases = None;
        self.phase_names = Alphabet::default();
        self
    }

    /// The dataset with the given symbols in place of its own (e.g. after symbolizing features).
    pub fn with_symbols(mut self, inputs: Alphabet<String>, symbols: Vec<SymbolIdx>) -> Result<Self, IoError> {
        if symbols.len() != self.num_steps() {
            return Err(IoError::new(
                &self.source,
                Location::File,
                format!("{} symbols given for {} steps", symbols.len(), self.num_steps()),
            ));
        }
        self.inputs = inputs;
        self.symbols = Some(symbols);
        self.validate_values()?;
        Ok(self)
    }

    /// The episodes `which` (indices, in that order) as a dataset of their own, with the same
    /// input alphabet and columns.
    pub fn select(&self, which: &[usize]) -> Dataset {
        fn rows_of<T: Copy>(cols: &Columns<T>, ranges: &[std::ops::Range<usize>]) -> Columns<T> {
            let data =
                ranges.iter().flat_map(|r| cols.data[r.start * cols.dim..r.end * cols.dim].iter().copied()).collect();
            Columns { dim: cols.dim, data }
        }
        let ranges: Vec<std::ops::Range<usize>> = which.iter().map(|&e| self.episode_range(e)).collect();
        let mut offsets = vec![0];
        for r in &ranges {
            offsets.push(offsets.last().copied().unwrap_or(0) + r.len());
        }
        Dataset {
            source: self.source.clone(),
            inputs: self.inputs.clone(),
            episode_ids: which.iter().map(|&e| self.episode_ids[e].clone()).collect(),
            offsets,
            actions: rows_of(&self.actions, &ranges),
            symbols: self.symbols.as_ref().map(|s| ranges.iter().flat_map(|r| s[r.clone()].iter().copied()).collect()),
            features: self.features.as_ref().map(|f| rows_of(f, &ranges)),
            embeddings: self.embeddings.as_ref().map(|f| rows_of(f, &ranges)),
            phase_names: self.phase_names.clone(),
            phases: self.phases.as_ref().map(|s| ranges.iter().flat_map(|r| s[r.clone()].iter().copied()).collect()),
        }
    }

    /// Splits the episodes into a training and a held-out dataset: `fraction` of them (rounded,
    /// at least one, and leaving at least one to train on) are drawn at random with `seed`; both
    /// parts keep the file's episode order and its input alphabet.
    ///
    /// # Errors
    /// [`SplitError`] when `fraction` is not in (0, 1) or there are fewer than two episodes.
    pub fn split_held_out(&self, fraction: f64, seed: u64) -> Result<(Dataset, Dataset), SplitError> {
        use rand::seq::SliceRandom;
        use rand::SeedableRng;
        if !(fraction > 0.0 && fraction < 1.0) {
            return Err(SplitError::Fraction(fraction));
        }
        let n = self.num_episodes();
        if n < 2 {
            return Err(SplitError::TooFewEpisodes(n));
        }
        let count = ((fraction * n as f64).round() as usize).clamp(1, n - 1);
        let mut order: Vec<usize> = (0..n).collect();
        order.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(seed));
        let mut held: Vec<usize> = order[..count].to_vec();
        let mut train: Vec<usize> = order[count..].to_vec();
        held.sort_unstable();
        train.sort_unstable();
        Ok((self.select(&train), self.select(&held)))
    }

    /// The episodes in row form.
    pub fn to_episodes(&self) -> Vec<Episode> {
        self.episodes()
            .map(|ep| Episode {
                id: ep.id().to_string(),
                steps: ep
                    .rows()
                    .map(|r| Step {
                        input: self.symbols.as_ref().map(|s| self.inputs.symbol(s[r]).clone()),
                        action: self.action(r).to_vec(),
                        features: self.features.as_ref().map(|f| f.row(r).to_vec()),
                        embedding: self.embeddings.as_ref().map(|f| f.row(r).to_vec()),
                        phase: self.phases.as_ref().map(|p| self.phase_names.symbol(p[r]).clone()),
                    })
                    .collect(),
            })
            .collect()
    }
}

/// Accumulates validated columns, step by step, with errors naming episode and step.
pub(crate) struct ColumnBuilder<'p> {
    path: &'p Path,
    inputs: Alphabet<String>,
    pub(crate) ids: Vec<String>,
    /// The line of the current episode, when read from text.
    line: Option<usize>,
    offsets: Vec<usize>,
    actions: Columns<f64>,
    symbols: Vec<SymbolIdx>,
    features: Columns<f64>,
    embeddings: Columns<f32>,
    phase_names: Alphabet<String>,
    phases: Vec<SymbolIdx>,
    /// Whether the steps carry a phase, fixed by the first step.
    has_phase: Option<bool>,
    /// Which optional fields the dataset has, fixed by its first step.
    shape: Option<StepShape>,
    /// Where the shape was fixed (for error messages).
    shape_origin: String,
    rows: usize,
}

#[derive(Clone, Copy, PartialEq, Eq)]
struct StepShape {
    has_input: bool,
    features: Option<usize>,
    embedding: Option<usize>,
    action_dim: usize,
}

impl<'p> ColumnBuilder<'p> {
    pub(crate) fn new(path: &'p Path) -> Self {
        Self {
            path,
            inputs: Alphabet::default(),
            ids: Vec::new(),
            line: None,
            offsets: vec![0],
            actions: Columns::default(),
            symbols: Vec::new(),
            features: Columns::default(),
            embeddings: Columns::default(),
            phase_names: Alphabet::default(),
            phases: Vec::new(),
            has_phase: None,
            shape: None,
            shape_origin: String::new(),
            rows: 0,
        }
    }

    pub(crate) fn current(&self) -> &str {
        self.ids.last().map(String::as_str).unwrap_or("?")
    }

    /// Starts an episode; `line` is where it is in the file, when read from text.
    pub(crate) fn begin_episode(&mut self, id: String, line: Option<usize>) -> Result<(), IoError> {
        self.ids.push(id);
        self.line = line;
        Ok(())
    }

    /// An error at step `step` (or the whole episode) of the current episode.
    pub(crate) fn err(&self, step: Option<usize>, message: impl Into<String>) -> IoError {
        let episode = self.current().to_string();
        IoError::new(self.path, Location::Episode { line: self.line, episode, step }, message)
    }

    pub(crate) fn end_episode(&mut self) -> Result<(), IoError> {
        if self.rows == *self.offsets.last().unwrap_or(&0) {
            return Err(self.err(None, "episode has no steps"));
        }
        self.offsets.push(self.rows);
        Ok(())
    }

    fn finite<T: Copy + Into<f64>>(&self, t: usize, what: &str, xs: &[T]) -> Result<(), IoError> {
        if let Some(i) = xs.iter().position(|&x| !x.into().is_finite()) {
            let x: f64 = xs[i].into();
            return Err(self.err(Some(t), format!("`{what}[{i}]` is {x}: expected a finite number")));
        }
        Ok(())
    }

    pub(crate) fn push_step(
        &mut self,
        t: usize,
        input: Option<&str>,
        action: &[f64],
        features: Option<&[f64]>,
        embedding: Option<&[f32]>,
    ) -> Result<(), IoError> {
        if input.is_none() && features.is_none() {
            return Err(self.err(Some(t), "missing field `input` (or `features`)"));
        }
        let shape = StepShape {
            has_input: input.is_some(),
            features: features.map(<[f64]>::len),
            embedding: embedding.map(<[f32]>::len),
            action_dim: action.len(),
        };
        match self.shape {
            None => {
                self.shape = Some(shape);
                self.shape_origin = format!("episode {}, step {t}", self.current());
                self.actions.dim = shape.action_dim;
                self.features.dim = shape.features.unwrap_or(0);
                self.embeddings.dim = shape.embedding.unwrap_or(0);
            }
            Some(first) if first != shape => {
                let msg = self.shape_mismatch(first, shape);
                return Err(self.err(Some(t), msg));
            }
            Some(_) => {}
        }
        self.finite(t, "action", action)?;
        self.actions.data.extend_from_slice(action);
        if let Some(i) = input {
            let idx = self.inputs.insert(i.to_string());
            self.symbols.push(idx);
        }
        if let Some(f) = features {
            self.finite(t, "features", f)?;
            self.features.data.extend_from_slice(f);
        }
        if let Some(f) = embedding {
            self.finite(t, "embedding", f)?;
            self.embeddings.data.extend_from_slice(f);
        }
        self.rows += 1;
        Ok(())
    }

    /// Records the ground-truth phase of the step just pushed (all steps or none carry one).
    pub(crate) fn push_phase(&mut self, t: usize, phase: Option<&str>) -> Result<(), IoError> {
        match self.has_phase {
            None => self.has_phase = Some(phase.is_some()),
            Some(h) if h != phase.is_some() => {
                let msg = if h {
                    "missing field `phase` (the first step has one)"
                } else {
                    "unexpected field `phase` (the first step has none)"
                };
                return Err(self.err(Some(t), msg));
            }
            Some(_) => {}
        }
        if let Some(p) = phase {
            let idx = self.phase_names.insert(p.to_string());
            self.phases.push(idx);
        }
        Ok(())
    }

    fn shape_mismatch(&self, first: StepShape, now: StepShape) -> String {
        let origin = &self.shape_origin;
        if first.action_dim != now.action_dim {
            return format!(
                "ragged actions: action has {} dimensions, expected {} (as in {origin})",
                now.action_dim, first.action_dim
            );
        }
        let presence = |name: &str, a: bool, b: bool| {
            if a && !b {
                Some(format!("missing field `{name}` (present in {origin})"))
            } else if !a && b {
                Some(format!("unexpected field `{name}` (absent in {origin}; every step must have the same fields)"))
            } else {
                None
            }
        };
        if let Some(m) = presence("input", first.has_input, now.has_input) {
            return m;
        }
        if let Some(m) = presence("features", first.features.is_some(), now.features.is_some()) {
            return m;
        }
        if let Some(m) = presence("embedding", first.embedding.is_some(), now.embedding.is_some()) {
            return m;
        }
        let (what, a, b) = if first.features != now.features {
            ("features", first.features, now.features)
        } else {
            ("embedding", first.embedding, now.embedding)
        };
        format!("ragged {what}: {} dimensions, expected {} (as in {origin})", b.unwrap_or(0), a.unwrap_or(0))
    }

    pub(crate) fn finish(self) -> Result<Dataset, IoError> {
        if self.ids.is_empty() {
            return Err(IoError::new(self.path, Location::File, "dataset has no episodes"));
        }
        let shape = self.shape.expect("a non-empty dataset has a first step");
        Ok(Dataset {
            source: self.path.to_path_buf(),
            inputs: self.inputs,
            episode_ids: self.ids,
            offsets: self.offsets,
            actions: self.actions,
            symbols: shape.has_input.then_some(self.symbols),
            features: shape.features.map(|_| self.features),
            embeddings: shape.embedding.map(|_| self.embeddings),
            phase_names: self.phase_names,
            phases: (self.has_phase == Some(true)).then_some(self.phases),
        })
    }
}

/// Counts of each input symbol (sorted by symbol index), for summaries.
pub fn symbol_counts(data: &Dataset) -> BTreeMap<SymbolIdx, usize> {
    let mut m = BTreeMap::new();
    for &s in data.symbols().unwrap_or(&[]) {
        *m.entry(s).or_default() += 1;
    }
    m
}
