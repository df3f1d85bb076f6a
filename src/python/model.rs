//! `enap.Model`: one class for every model enap learns or reads, and `enap.load`.

use std::path::PathBuf;

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};

use super::check::{check_properties, CheckResult};
use super::enap_err;
use super::pmm::Symbolizer;
use crate::automata::ops::equivalent;
use crate::automata::{AnyModel, DetMachine, SymbolIdx};
use crate::check::spec::{parse_spec_file, Property, PropertyKind};
use crate::io::{load_model, save_model, to_dot_string, to_json_string};

/// A learned or loaded model: a DFA, a Mealy or Moore machine, or a probabilistic Mealy machine.
///
/// Symbols are the Python values the system used (for a model learned from a Python `sul`) or
/// the names in the file (strings). In DOT and JSON, a symbol is written as its `str()`.
#[pyclass(module = "enap", name = "Model", frozen)]
pub struct Model {
    pub(crate) model: AnyModel,
    /// The Python value of each input index.
    inputs: Vec<Py<PyAny>>,
    /// The Python value of each output index (`[False, True]` for a DFA).
    outputs: Vec<Py<PyAny>>,
    /// Python value → input index, for `run`.
    input_index: Py<PyDict>,
    stats: Option<Py<PyAny>>,
    symbolizer: Option<Py<Symbolizer>>,
}

fn names_to_py(py: Python<'_>, names: &[String]) -> Vec<Py<PyAny>> {
    names.iter().map(|n| PyString::new(py, n).into_any().unbind()).collect()
}

impl Model {
    /// A model whose symbols are its own names (a file, or a PMM learned from data).
    pub(crate) fn from_names(py: Python<'_>, model: AnyModel) -> PyResult<Self> {
        let (inputs, outputs) = match &model {
            AnyModel::Dfa(m) => (names_to_py(py, m.inputs().symbols()), bools(py)),
            AnyModel::Mealy(m) => (names_to_py(py, m.inputs().symbols()), names_to_py(py, m.outputs().symbols())),
            AnyModel::Moore(m) => (names_to_py(py, m.inputs().symbols()), names_to_py(py, m.outputs().symbols())),
            AnyModel::Pmm(m) => (names_to_py(py, m.inputs().symbols()), names_to_py(py, m.outputs().symbols())),
        };
        Self::with_symbols(py, model, inputs, outputs)
    }

    /// A model whose input/output indices stand for these Python values.
    pub(crate) fn with_symbols(
        py: Python<'_>,
        model: AnyModel,
        inputs: Vec<Py<PyAny>>,
        outputs: Vec<Py<PyAny>>,
    ) -> PyResult<Self> {
        let index = PyDict::new(py);
        for (i, v) in inputs.iter().enumerate() {
            index.set_item(v.bind(py), i)?;
        }
        Ok(Self { model, inputs, outputs, input_index: index.unbind(), stats: None, symbolizer: None })
    }

    pub(crate) fn with_stats(mut self, stats: Py<PyAny>) -> Self {
        self.stats = Some(stats);
        self
    }

    pub(crate) fn with_symbolizer(mut self, symbolizer: Option<Py<Symbolizer>>) -> Self {
        self.symbolizer = symbolizer;
        self
    }

    /// The input index of a Python value, or an error naming it and its position.
    pub(crate) fn input_of(&self, value: &Bound<'_, PyAny>, pos: usize) -> PyResult<SymbolIdx> {
        match self.input_index.bind(value.py()).get_item(value)? {
            Some(i) => Ok(SymbolIdx(i.extract::<u32>()?)),
            None => Err(enap_err(format!(
                "unknown input {} at position {pos}: the model's inputs are {}",
                value.repr()?,
                self.inputs_repr(value.py())?
            ))),
        }
    }

    fn inputs_repr(&self, py: Python<'_>) -> PyResult<String> {
        let reprs: PyResult<Vec<String>> = self.inputs.iter().map(|v| Ok(v.bind(py).repr()?.to_string())).collect();
        Ok(reprs?.join(", "))
    }

    fn det_run<M: DetMachine>(&self, py: Python<'_>, m: &M, word: &Bound<'_, PyAny>) -> PyResult<Vec<Py<PyAny>>> {
        let mut state = m.initial();
        let mut out = Vec::new();
        for (pos, item) in word.try_iter()?.enumerate() {
            let i = self.input_of(&item?, pos)?;
            let (Some(o), Some(next)) = (m.step_output(state, i), m.successor(state, i)) else {
                return Err(enap_err(format!(
                    "state {} has no transition on input {} (position {pos})",
                    m.state_name(state),
                    self.inputs[i.index()].bind(py).repr()?
                )));
            };
            out.push(self.outputs[o.index()].clone_ref(py));
            state = next;
        }
        Ok(out)
    }

    pub(crate) fn pmm(&self) -> Option<&crate::automata::Pmm> {
        match &self.model {
            AnyModel::Pmm(p) => Some(p),
            _ => None,
        }
    }

    pub(crate) fn symbolizer_ref(&self) -> Option<&Py<Symbolizer>> {
        self.symbolizer.as_ref()
    }
}

/// The Python values of a DFA's outputs, `[False, True]` (by output index).
pub(crate) fn bools(py: Python<'_>) -> Vec<Py<PyAny>> {
    [false, true].iter().map(|b| pyo3::types::PyBool::new(py, *b).to_owned().into_any().unbind()).collect()
}

#[pymethods]
impl Model {
    /// `"dfa"`, `"mealy"`, `"moore"` or `"pmm"`.
    #[getter]
    fn kind(&self) -> &'static str {
        self.model.kind().name()
    }

    /// The state names, the initial state first.
    #[getter]
    fn states(&self) -> Vec<String> {
        let names: Vec<String> = match &self.model {
            AnyModel::Dfa(m) => m.states().map(|s| m.state_name(s).to_string()).collect(),
            AnyModel::Mealy(m) => m.states().map(|s| m.state_name(s).to_string()).collect(),
            AnyModel::Moore(m) => m.states().map(|s| m.state_name(s).to_string()).collect(),
            AnyModel::Pmm(m) => m.states().iter().map(|s| s.label.clone()).collect(),
        };
        let initial = match &self.model {
            AnyModel::Dfa(m) => m.initial().index(),
            AnyModel::Mealy(m) => m.initial().index(),
            AnyModel::Moore(m) => m.initial().index(),
            AnyModel::Pmm(m) => m.initial().index(),
        };
        let mut ordered = vec![names[initial].clone()];
        ordered.extend(names.into_iter().enumerate().filter(|&(i, _)| i != initial).map(|(_, n)| n));
        ordered
    }

    /// The number of states (AALpy's `model.size`).
    #[getter]
    fn size(&self) -> usize {
        match &self.model {
            AnyModel::Dfa(m) => m.num_states(),
            AnyModel::Mealy(m) => m.num_states(),
            AnyModel::Moore(m) => m.num_states(),
            AnyModel::Pmm(m) => m.num_states(),
        }
    }

    fn __len__(&self) -> usize {
        self.size()
    }

    /// The input alphabet, as the Python values the system used.
    #[getter]
    fn inputs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        PyList::new(py, self.inputs.iter().map(|v| v.clone_ref(py)))
    }

    /// The output alphabet (`[False, True]` for a DFA).
    #[getter]
    fn outputs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        PyList::new(py, self.outputs.iter().map(|v| v.clone_ref(py)))
    }

    /// What learning cost (a dict: queries, steps, rounds, seconds), `None` for a loaded model.
    #[getter]
    fn stats(&self, py: Python<'_>) -> Option<Py<PyAny>> {
        self.stats.as_ref().map(|s| s.clone_ref(py))
    }

    /// The symbolizer fitted by `learn_pmm` when it turned features into symbols, else `None`.
    #[getter]
    fn symbolizer(&self, py: Python<'_>) -> Option<Py<Symbolizer>> {
        self.symbolizer.as_ref().map(|s| s.clone_ref(py))
    }

    /// Runs `word` from the initial state and returns one output per input: the transition's
    /// output (Mealy) or the entered state's (Moore; `True`/`False` for a DFA).
    fn run(&self, py: Python<'_>, word: &Bound<'_, PyAny>) -> PyResult<Vec<Py<PyAny>>> {
        match &self.model {
            AnyModel::Dfa(m) => self.det_run(py, m, word),
            AnyModel::Mealy(m) => self.det_run(py, m, word),
            AnyModel::Moore(m) => self.det_run(py, m, word),
            AnyModel::Pmm(_) => {
                Err(PyTypeError::new_err("a PMM is stochastic: drive it with enap.Controller, or check it"))
            }
        }
    }

    /// Whether a DFA accepts `word` (the state it ends in accepts; the empty word asks the
    /// initial state).
    fn accepts(&self, py: Python<'_>, word: &Bound<'_, PyAny>) -> PyResult<bool> {
        let AnyModel::Dfa(m) = &self.model else {
            return Err(PyTypeError::new_err(format!("accepts() is for DFAs; this model is a {}", self.kind())));
        };
        let outputs = self.det_run(py, m, word)?;
        match outputs.last() {
            Some(o) => o.bind(py).is_truthy(),
            None => Ok(m.is_accepting(m.initial())),
        }
    }

    /// Whether `other` has the same behaviour (same kind, same symbols by name, same outputs on
    /// every word).
    fn equivalent(&self, other: &Model) -> PyResult<bool> {
        let result = match (&self.model, &other.model) {
            (AnyModel::Dfa(a), AnyModel::Dfa(b)) => equivalent(a, b),
            (AnyModel::Mealy(a), AnyModel::Mealy(b)) => equivalent(a, b),
            (AnyModel::Moore(a), AnyModel::Moore(b)) => equivalent(a, b),
            (AnyModel::Pmm(_), _) | (_, AnyModel::Pmm(_)) => {
                return Err(PyTypeError::new_err("equivalent() compares deterministic machines, not PMMs"))
            }
            _ => return Ok(false),
        };
        result.map_err(enap_err)
    }

    /// The model in Graphviz DOT (AALpy's dialect, which `enap` and AALpy read back).
    fn to_dot(&self) -> String {
        to_dot_string(&self.model)
    }

    /// The model in enap's JSON format.
    fn to_json(&self) -> String {
        to_json_string(&self.model)
    }

    /// Writes the model; the format follows the extension (`.dot`, `.json`, `.prism`). The file
    /// is written whole or not at all.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        save_model(&self.model, &path).map_err(enap_err)
    }

    /// Checks a probabilistic query (`P>=0.9 [ F "goal" ]`, `Pmax=? [ F<=10 "done" ]`).
    fn check(&self, py: Python<'_>, query: &str) -> PyResult<CheckResult> {
        let p = Property::from_option(PropertyKind::Prob, query).map_err(enap_err)?;
        one(check_properties(py, self, &[p])?)
    }

    /// Checks an LTL formula on the model's infinite runs.
    fn check_ltl(&self, py: Python<'_>, formula: &str) -> PyResult<CheckResult> {
        let p = Property::from_option(PropertyKind::Ltl, formula).map_err(enap_err)?;
        one(check_properties(py, self, &[p])?)
    }

    /// Checks an LTLf formula on the model's finite runs.
    fn check_ltlf(&self, py: Python<'_>, formula: &str) -> PyResult<CheckResult> {
        let p = Property::from_option(PropertyKind::Ltlf, formula).map_err(enap_err)?;
        one(check_properties(py, self, &[p])?)
    }

    /// Checks every property of a spec file (the format `enap check --spec` reads), in order.
    fn check_spec(&self, py: Python<'_>, path: PathBuf) -> PyResult<Vec<CheckResult>> {
        let text = std::fs::read_to_string(&path)
            .map_err(|e| enap_err(format!("{}: cannot read the spec file: {e}", path.display())))?;
        let properties = parse_spec_file(&path.display().to_string(), &text).map_err(enap_err)?;
        check_properties(py, self, &properties)
    }

    fn __repr__(&self) -> String {
        format!("<enap.Model {} with {} states and {} inputs>", self.kind(), self.size(), self.inputs.len())
    }
}

fn one(mut results: Vec<CheckResult>) -> PyResult<CheckResult> {
    results.pop().ok_or_else(|| enap_err("no property was checked"))
}

/// Reads whatever enap's command line reads: a model (AALpy DOT, enap JSON, PRISM) as a
/// `Model`, a saved symbolizer as a `Symbolizer`, a dataset (`.jsonl`, `.npz`) as the dict of
/// arrays `load_dataset` returns.
#[pyfunction]
pub fn load(py: Python<'_>, path: PathBuf) -> PyResult<Py<PyAny>> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    if ext == "jsonl" || ext == "npz" {
        return Ok(super::pmm::load_dataset(py, path, false)?.into_any().unbind());
    }
    match load_model(&path) {
        Ok(model) => Ok(Py::new(py, Model::from_names(py, model)?)?.into_any()),
        Err(model_error) => {
            let symbolizer = std::fs::read_to_string(&path)
                .ok()
                .filter(|text| text.contains("\"enap.symbolizer\""))
                .and_then(|text| crate::robot::Symbolizer::from_json_str(&text).ok());
            match symbolizer {
                Some(inner) => Ok(Py::new(py, Symbolizer { inner })?.into_any()),
                None => Err(enap_err(model_error)),
            }
        }
    }
}
