//! PMMs from NumPy arrays (`learn_pmm`, `symbolize`), the fitted `Symbolizer`, and the
//! `Controller` that runs a PMM one control step at a time.
//!
//! Arrays come in LeRobot's layout: one row per step, flat over episodes, with the first row
//! of each episode in `episode_starts` (the Python side also accepts a per-step
//! `episode_index`). Float arrays are read in place when they are C-contiguous float64
//! (`enap` converts other dtypes once on the Python side) and copied once into the dataset.

use std::path::PathBuf;

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::enap_err;
use super::model::Model;
use crate::automata::{Alphabet, AnyModel, Pmm, StateId, SymbolIdx};
use crate::data::{Columns, Dataset};
use crate::learn::extended::{EncoderSpec, ExtendedConfig, PmmPipeline, Rules};
use crate::robot::{NoisePolicy, PmmController, SymbolizerConfig};

fn columns<'py>(name: &str, array: &PyReadonlyArray2<'py, f64>, rows: usize) -> PyResult<Columns<f64>> {
    let shape = array.shape();
    if shape[0] != rows {
        return Err(PyValueError::new_err(format!(
            "{name} has {} rows, but actions has {rows}: every array has one row per step",
            shape[0]
        )));
    }
    let data = match array.as_slice() {
        Ok(s) => s.to_vec(),
        Err(_) => array.as_array().iter().copied().collect(),
    };
    Ok(Columns { dim: shape[1], data })
}

fn offsets(starts: &PyReadonlyArray1<'_, i64>, rows: usize) -> PyResult<Vec<usize>> {
    let starts = starts.as_array();
    let mut out = Vec::with_capacity(starts.len() + 1);
    for (e, &s) in starts.iter().enumerate() {
        let ok = usize::try_from(s).ok().filter(|&s| s < rows && out.last().is_none_or(|&p| s > p));
        match ok {
            Some(s) => out.push(s),
            None => {
                return Err(PyValueError::new_err(format!(
                    "episode_starts[{e}] = {s}: expected increasing row numbers from 0 below {rows}"
                )))
            }
        }
    }
    if out.first() != Some(&0) {
        return Err(PyValueError::new_err("episode_starts must begin with 0 (the first episode's first row)"));
    }
    out.push(rows);
    Ok(out)
}

/// The options `learn_pmm` and `symbolize` take, named as `enap learn pmm` spells them (with
/// `_` for `-`).
struct Options<'a, 'py> {
    given: Option<&'a Bound<'py, PyDict>>,
    used: Vec<&'static str>,
}

impl<'py> Options<'_, 'py> {
    fn get<T: FromPyObjectOwned<'py>>(&mut self, name: &'static str) -> PyResult<Option<T>> {
        self.used.push(name);
        match self.given.map(|d| d.get_item(name)).transpose()?.flatten() {
            None => Ok(None),
            Some(v) if v.is_none() => Ok(None),
            Some(v) => v.extract::<T>().map(Some).map_err(|e| {
                let e: PyErr = e.into();
                PyTypeError::new_err(format!("option {name}: {e}"))
            }),
        }
    }

    fn parsed<T: std::str::FromStr<Err = String>>(&mut self, name: &'static str) -> PyResult<Option<T>> {
        match self.get::<String>(name)? {
            None => Ok(None),
            Some(s) => s.parse().map(Some).map_err(|e: String| PyValueError::new_err(format!("option {name}: {e}"))),
        }
    }

    /// Fails on an option nobody read, listing the known ones.
    fn finish(self) -> PyResult<()> {
        let Some(d) = self.given else { return Ok(()) };
        for key in d.keys() {
            let key: String = key.extract()?;
            if !self.used.contains(&key.as_str()) {
                return Err(PyTypeError::new_err(format!(
                    "unknown option {key:?}: expected one of {}",
                    self.used.join(", ")
                )));
            }
        }
        Ok(())
    }

    fn symbolizer(&mut self) -> PyResult<SymbolizerConfig> {
        let mut c = SymbolizerConfig::default();
        if let Some(v) = self.get("min_cluster_size")? {
            c.min_cluster_size = Some(v);
        }
        if let Some(v) = self.get("min_samples")? {
            c.min_samples = Some(v);
        }
        if let Some(v) = self.get("cluster_epsilon")? {
            c.epsilon = v;
        }
        if let Some(v) = self.get("pca_dims")? {
            c.pca_dims = v;
        }
        if let Some(v) = self.parsed::<NoisePolicy>("noise")? {
            c.noise = v;
        }
        Ok(c)
    }
}

/// Builds the dataset the pipeline learns from.
#[allow(clippy::too_many_arguments)]
fn dataset(
    actions: &PyReadonlyArray2<'_, f64>,
    inputs: Option<PyReadonlyArray1<'_, i64>>,
    input_names: Option<Vec<String>>,
    features: Option<PyReadonlyArray2<'_, f64>>,
    embeddings: Option<PyReadonlyArray2<'_, f64>>,
    episode_starts: &PyReadonlyArray1<'_, i64>,
    episode_ids: Option<Vec<String>>,
) -> PyResult<Dataset> {
    let rows = actions.shape()[0];
    let offsets = offsets(episode_starts, rows)?;
    let episodes = offsets.len() - 1;
    let ids = match episode_ids {
        Some(ids) if ids.len() != episodes => {
            return Err(PyValueError::new_err(format!("episode_ids has {} names for {episodes} episodes", ids.len())))
        }
        Some(ids) => ids,
        None => (0..episodes).map(|e| format!("ep{e}")).collect(),
    };
    let (alphabet, symbols) = match inputs {
        None => (Alphabet::default(), None),
        Some(ids) => {
            let ids = ids.as_array();
            if ids.len() != rows {
                return Err(PyValueError::new_err(format!("inputs has {} entries for {rows} steps", ids.len())));
            }
            let max = ids.iter().copied().max().unwrap_or(0);
            let names = match input_names {
                Some(n) => n,
                None => (0..=max.max(0)).map(|i| format!("c{i}")).collect(),
            };
            let mut symbols = Vec::with_capacity(rows);
            for (row, &id) in ids.iter().enumerate() {
                match u32::try_from(id).ok().filter(|&i| (i as usize) < names.len()) {
                    Some(i) => symbols.push(SymbolIdx(i)),
                    None => {
                        return Err(PyValueError::new_err(format!(
                            "inputs[{row}] = {id}: expected a symbol id from 0 to {}",
                            names.len().saturating_sub(1)
                        )))
                    }
                }
            }
            (Alphabet::new(names), Some(symbols))
        }
    };
    let features = features.map(|f| columns("features", &f, rows)).transpose()?;
    let embeddings = embeddings
        .map(|f| {
            columns("embeddings", &f, rows)
                .map(|c| Columns { dim: c.dim, data: c.data.iter().map(|&x| x as f32).collect() })
        })
        .transpose()?;
    let actions = columns("actions", actions, rows)?;
    Dataset::from_columns("<arrays>", alphabet, ids, offsets, actions, symbols, features, embeddings).map_err(enap_err)
}

/// Learns a probabilistic Mealy machine from demonstrations given as NumPy arrays (the
/// extended L* of `enap learn pmm`, with the same options).
#[pyfunction]
#[pyo3(signature = (actions, episode_starts, inputs = None, input_names = None, features = None, embeddings = None, episode_ids = None, **options))]
#[allow(clippy::too_many_arguments)]
pub fn learn_pmm<'py>(
    py: Python<'py>,
    actions: PyReadonlyArray2<'py, f64>,
    episode_starts: PyReadonlyArray1<'py, i64>,
    inputs: Option<PyReadonlyArray1<'py, i64>>,
    input_names: Option<Vec<String>>,
    features: Option<PyReadonlyArray2<'py, f64>>,
    embeddings: Option<PyReadonlyArray2<'py, f64>>,
    episode_ids: Option<Vec<String>>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Model> {
    let data = dataset(&actions, inputs, input_names, features, embeddings, &episode_starts, episode_ids)?;
    let mut opts = Options { given: options, used: Vec::new() };
    let rules: Rules = opts.parsed("rules")?.unwrap_or_default();
    let mut config = ExtendedConfig::with_rules(rules);
    if let Some(v) = opts.get("tau_sim")? {
        config.tau_sim = v;
    }
    if let Some(v) = opts.get("action_tol")? {
        config.action_tol = v;
    }
    if let Some(v) = opts.get("seed")? {
        config.seed = v;
    }
    if let Some(v) = opts.get("max_rounds")? {
        config.max_rounds = v;
    }
    if let Some(v) = opts.get::<bool>("prune")? {
        config.prune = v;
    }
    // The reading switches, named as `enap learn pmm` spells them; each overrides `rules`.
    if let Some(v) = opts.parsed("action_check")? {
        config.action_check = v;
    }
    if let Some(v) = opts.parsed("closedness")? {
        config.closedness = v;
    }
    if let Some(v) = opts.parsed("support")? {
        config.support = v;
    }
    if let Some(v) = opts.parsed("eq_order")? {
        config.eq_order = v;
    }
    if let Some(v) = opts.parsed("cex_rows")? {
        config.cex_rows = v;
    }
    if let Some(v) = opts.parsed("nis")? {
        config.nis = v;
    }
    if let Some(v) = opts.parsed("prune_rule")? {
        config.prune_rule = v;
    }
    let encoder: Option<EncoderSpec> = opts.parsed("encoder")?;
    let holdout: Option<f64> = opts.get("holdout")?;
    let symbolize = opts.get::<bool>("symbolize")?.unwrap_or(false);
    let symbolizer = opts.symbolizer()?;
    opts.finish()?;
    let pipeline =
        PmmPipeline { holdout, seed: config.seed, symbolize, symbolizer, encoder, ..PmmPipeline::new(config) };
    let (learned, fitted, held_out) = py
        .detach(|| -> Result<_, String> {
            let mut prepared = pipeline.prepare(data).map_err(|e| e.to_string())?;
            let learned = prepared.learn().map_err(|e| e.to_string())?;
            let held_out = prepared.held_out_check(&learned);
            Ok((learned, prepared.symbolization.take().map(|s| s.symbolizer), held_out))
        })
        .map_err(enap_err)?;
    let s = &learned.stats;
    let stats = PyDict::new(py);
    stats.set_item("encoder", &s.encoder)?;
    stats.set_item("episodes", s.episodes)?;
    stats.set_item("steps", s.steps)?;
    stats.set_item("rounds", s.rounds)?;
    stats.set_item("hypotheses", &s.hypotheses)?;
    stats.set_item("counterexamples", &s.counterexamples)?;
    stats.set_item("eq_passed", s.eq_passed)?;
    stats.set_item("states", s.states)?;
    stats.set_item("transitions", s.transitions)?;
    stats.set_item("learn_seconds", s.learn_seconds)?;
    if let Some(h) = held_out {
        stats.set_item("held_out_episodes", h.episodes())?;
        stats.set_item("held_out_explained", h.explained())?;
    }
    let symbolizer = fitted.map(|s| Py::new(py, Symbolizer { inner: s })).transpose()?;
    Ok(Model::from_names(py, AnyModel::Pmm(learned.pmm))?
        .with_stats(stats.into_any().unbind())
        .with_symbolizer(symbolizer))
}

/// Turns continuous features (one row per step) into symbols with HDBSCAN, as `enap symbolize`
/// does. Returns `(symbols, symbolizer)`: the symbol id of every row (indexing
/// `symbolizer.symbols`) and the fitted symbolizer for new steps.
#[pyfunction]
#[pyo3(signature = (features, **options))]
pub fn symbolize<'py>(
    py: Python<'py>,
    features: PyReadonlyArray2<'py, f64>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<(Bound<'py, PyArray1<i64>>, Symbolizer)> {
    let rows = features.shape()[0];
    let cols = columns("features", &features, rows)?;
    if let Some(p) = cols.data.iter().position(|x| !x.is_finite()) {
        return Err(enap_err(format!(
            "features[{}, {}] is not a finite number",
            p / cols.dim.max(1),
            p % cols.dim.max(1)
        )));
    }
    let mut opts = Options { given: options, used: Vec::new() };
    let config = opts.symbolizer()?;
    opts.finish()?;
    let fit = py.detach(|| config.fit(&cols)).map_err(enap_err)?;
    let ids: Vec<i64> = fit.symbols.iter().map(|s| s.0 as i64).collect();
    Ok((PyArray1::from_vec(py, ids), Symbolizer { inner: fit.symbolizer }))
}

/// Reads a dataset file (`.jsonl` or `.npz`, the formats of `enap learn pmm --data`) into a dict
/// of NumPy arrays whose keys are `learn_pmm`'s arguments (`actions`, `episode_starts`,
/// `episode_ids`, and `inputs` + `input_names`, `features`, `embeddings` when present), so that
/// `enap.learn_pmm(**enap.load_dataset(path))` learns what `enap learn pmm --data path` learns.
/// With `phases=True` it adds the ground-truth `phases` and `phase_names` (for metrics only).
#[pyfunction]
#[pyo3(signature = (path, phases = false))]
pub fn load_dataset(py: Python<'_>, path: PathBuf, phases: bool) -> PyResult<Bound<'_, PyDict>> {
    let data = Dataset::read(&path).map_err(enap_err)?;
    let d = PyDict::new(py);
    let rows = data.num_steps();
    let matrix = |cols: &Columns<f64>| -> PyResult<Bound<'_, PyAny>> {
        let a = PyArray1::from_slice(py, &cols.data);
        Ok(a.reshape([rows, cols.dim])?.into_any())
    };
    d.set_item("actions", matrix(data.actions())?)?;
    let starts: Vec<i64> = data.offsets()[..data.num_episodes()].iter().map(|&o| o as i64).collect();
    d.set_item("episode_starts", PyArray1::from_vec(py, starts))?;
    d.set_item("episode_ids", data.episode_ids().to_vec())?;
    if let Some(symbols) = data.symbols() {
        let ids: Vec<i64> = symbols.iter().map(|s| i64::from(s.0)).collect();
        d.set_item("inputs", PyArray1::from_vec(py, ids))?;
        d.set_item("input_names", data.inputs().symbols().to_vec())?;
    }
    if let Some(f) = data.features() {
        d.set_item("features", matrix(f)?)?;
    }
    if let Some(e) = data.embeddings() {
        let wide = Columns { dim: e.dim, data: e.data.iter().map(|&x| f64::from(x)).collect() };
        d.set_item("embeddings", matrix(&wide)?)?;
    }
    if phases {
        if let Some((names, ids)) = data.phases() {
            let ids: Vec<i64> = ids.iter().map(|s| i64::from(s.0)).collect();
            d.set_item("phases", PyArray1::from_vec(py, ids))?;
            d.set_item("phase_names", names.symbols().to_vec())?;
        }
    }
    Ok(d)
}

/// A fitted symbolizer: z-score normalisation, PCA and one centroid per HDBSCAN cluster; new
/// steps take the nearest centroid's symbol.
#[pyclass(module = "enap", name = "Symbolizer", frozen)]
pub struct Symbolizer {
    pub(crate) inner: crate::robot::Symbolizer,
}

#[pymethods]
impl Symbolizer {
    /// The symbol names, by id.
    #[getter]
    fn symbols(&self) -> Vec<String> {
        self.inner.inputs().symbols().to_vec()
    }

    /// The width of the feature vectors it takes.
    #[getter]
    fn feature_dim(&self) -> usize {
        self.inner.feature_dim()
    }

    /// The symbol (name) of one feature vector.
    fn assign(&self, features: PyReadonlyArray1<'_, f64>) -> PyResult<String> {
        let f = features.as_array();
        let row: Vec<f64> = f.iter().copied().collect();
        let s = self.inner.assign(&row).map_err(enap_err)?;
        Ok(self.inner.inputs().symbol(s).clone())
    }

    /// Writes the symbolizer as JSON (what `enap symbolize --save-symbolizer` writes).
    fn save(&self, path: PathBuf) -> PyResult<()> {
        crate::io::write_atomic(&path, self.inner.to_json_string())
            .map_err(|e| enap_err(format!("{}: cannot write the symbolizer: {e}", path.display())))
    }

    /// Reads a symbolizer saved by `save` or `enap symbolize --save-symbolizer`.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let text =
            std::fs::read_to_string(&path).map_err(|e| enap_err(format!("{}: cannot read: {e}", path.display())))?;
        let inner =
            crate::robot::Symbolizer::from_json_str(&text).map_err(|e| enap_err(format!("{}: {e}", path.display())))?;
        Ok(Self { inner })
    }

    fn __repr__(&self) -> String {
        format!("<enap.Symbolizer {} symbols over {} features>", self.inner.inputs().len(), self.inner.feature_dim())
    }
}

/// Runs a PMM as a reactive controller, one control step per `act` call.
///
/// `act(observation)` takes the step's input symbol (one of `model.inputs`), or, with a
/// `symbolizer`, the raw feature vector; it returns a_base, the demonstrations' mean action on
/// the current state's edge for that symbol, as a float64 array. The transition taken from the
/// previous step is chosen when this step's symbol is seen (the next-input set of the paper),
/// so online control follows the same states as replaying a whole episode.
#[pyclass(module = "enap", name = "Controller")]
pub struct Controller {
    pmm: Pmm,
    model: Py<Model>,
    symbolizer: Option<(crate::robot::Symbolizer, Vec<Option<SymbolIdx>>)>,
    state: StateId,
    /// The step taken last, whose successor waits for the next symbol.
    pending: Option<(StateId, SymbolIdx)>,
    fallbacks: usize,
}

#[pymethods]
impl Controller {
    /// A controller of `model` (a PMM) in its initial state; `symbolizer` (default: the one
    /// `learn_pmm` fitted, if any) turns feature vectors into symbols.
    #[new]
    #[pyo3(signature = (model, symbolizer = None))]
    fn new(py: Python<'_>, model: Py<Model>, symbolizer: Option<Py<Symbolizer>>) -> PyResult<Self> {
        let m = model.get();
        let Some(pmm) = m.pmm() else {
            return Err(PyTypeError::new_err(format!(
                "a Controller runs a PMM; this model is a {}",
                match &m.model {
                    AnyModel::Dfa(_) => "DFA",
                    AnyModel::Mealy(_) => "Mealy machine",
                    _ => "Moore machine",
                }
            )));
        };
        let pmm = pmm.clone();
        let symbolizer = symbolizer.or_else(|| m.symbolizer_ref().map(|s| s.clone_ref(py)));
        let symbolizer = symbolizer.map(|s| {
            let inner = s.get().inner.clone();
            let map = inner.inputs().symbols().iter().map(|n| pmm.inputs().index_of(n)).collect();
            (inner, map)
        });
        let state = pmm.initial();
        Ok(Self { pmm, model, symbolizer, state, pending: None, fallbacks: 0 })
    }

    /// Back to the initial state, for a new episode.
    fn reset(&mut self) {
        self.state = self.pmm.initial();
        self.pending = None;
    }

    /// The current state's name.
    #[getter]
    fn state(&self) -> String {
        self.pmm.state(self.state).label.clone()
    }

    /// Steps whose (state, symbol) pair the demonstrations never showed, so that the controller
    /// re-localised (moved to the state where that symbol was seen most).
    #[getter]
    fn fallbacks(&self) -> usize {
        self.fallbacks
    }

    /// One control step: the action prior a_base for this observation.
    fn act<'py>(&mut self, py: Python<'py>, observation: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let c = match &self.symbolizer {
            Some((sym, map)) => {
                let features: PyReadonlyArray1<'_, f64> = observation.extract().map_err(|_| {
                    PyTypeError::new_err("with a symbolizer, act() takes the feature vector (a 1-D float64 array)")
                })?;
                let f = features.as_array();
                let row: Vec<f64> = f.iter().copied().collect();
                let s = sym.assign(&row).map_err(enap_err)?;
                map[s.index()].ok_or_else(|| {
                    enap_err(format!("symbol {} never occurs in the PMM's demonstrations", sym.inputs().symbol(s)))
                })?
            }
            None => self.model.get().input_of(observation, 0)?,
        };
        let ctl = PmmController::at(&self.pmm, self.state);
        if let Some((q, prev)) = self.pending {
            self.state = ctl.successor(q, prev, Some(c)).unwrap_or(q);
        }
        let ctl = PmmController::at(&self.pmm, self.state);
        let (q, fallback) = ctl.localize(c).map_err(enap_err)?;
        self.fallbacks += usize::from(fallback);
        let a = ctl
            .action_prior_at(q, c)
            .ok_or_else(|| enap_err("the PMM carries no action statistics (action_mean), so it cannot act"))?;
        self.state = q;
        self.pending = Some((q, c));
        Ok(PyArray1::from_vec(py, a))
    }

    fn __repr__(&self) -> String {
        format!("<enap.Controller in state {} of a {}-state PMM>", self.state(), self.pmm.num_states())
    }
}
