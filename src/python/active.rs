//! `enap.learn`: active learning of a Python system with L*, KV or L#.
//!
//! The system is any object with AALpy's `SUL` protocol: `pre()` resets it, `step(input)`
//! returns the output, `post()` (optional) cleans up, and for DFAs and Moore machines
//! `step(None)` right after `pre()` returns the initial state's output (as AALpy asks it for the
//! empty word). Inputs are interned once: the learner, its cache and the equivalence oracle
//! work on indices, and only `step` crosses into Python.

use pyo3::exceptions::{PyKeyboardInterrupt, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyModule};

use super::model::Model;
use super::{enap_err, NondeterminismError};
use crate::automata::{Alphabet, AnyModel, DetMachine, Dfa, Mealy, Moore, StateId, SymbolIdx};
use crate::learn::{
    Algorithm, Experiment, LearnedMachine, LearnerConfig, LearningStats, OracleError, OracleSpec, Sul, SulError,
    SulOracle,
};

/// Output values seen so far: Python value → index, and back.
struct Interner<'py> {
    index: Bound<'py, PyDict>,
    values: Vec<Py<PyAny>>,
}

impl<'py> Interner<'py> {
    fn intern(&mut self, value: &Bound<'py, PyAny>) -> PyResult<u32> {
        if let Some(i) = self.index.get_item(value)? {
            return i.extract();
        }
        let i = u32::try_from(self.values.len()).map_err(|_| enap_err("more than 2^32 distinct outputs"))?;
        self.index.set_item(value, i)?;
        self.values.push(value.clone().unbind());
        Ok(i)
    }
}

/// Turns a Python output into the learner's output symbol.
trait PyOutput: crate::automata::Symbol + Sized {
    fn convert<'py>(interner: &mut Interner<'py>, value: &Bound<'py, PyAny>) -> PyResult<Self>;
}

impl PyOutput for u32 {
    fn convert<'py>(interner: &mut Interner<'py>, value: &Bound<'py, PyAny>) -> PyResult<Self> {
        interner.intern(value)
    }
}

impl PyOutput for bool {
    fn convert<'py>(_: &mut Interner<'py>, value: &Bound<'py, PyAny>) -> PyResult<Self> {
        value.is_truthy()
    }
}

/// The Python system as a [`Sul`] over input indices.
struct PySystem<'py, O> {
    sul: Bound<'py, PyAny>,
    has_post: bool,
    inputs: Vec<Bound<'py, PyAny>>,
    outputs: Interner<'py>,
    /// Whether the initial state's output is asked with `step(None)` (DFA, Moore).
    initial_output: bool,
    /// The first Python exception raised; once set, every step fails.
    error: Option<PyErr>,
    /// The word being asked (for the note on an exception).
    word: Vec<u32>,
    resets: u64,
    steps: u64,
    _output: std::marker::PhantomData<O>,
}

impl<'py, O: PyOutput> PySystem<'py, O> {
    fn fail(&mut self, e: PyErr) -> SulError {
        if self.error.is_none() {
            self.error = Some(e);
        }
        SulError::new("the Python system raised an exception")
    }

    fn call_step(&mut self, arg: Option<u32>) -> Result<O, SulError> {
        if self.error.is_some() {
            return Err(SulError::new("the Python system raised an exception"));
        }
        self.steps += 1;
        if self.steps.is_multiple_of(4096) {
            if let Err(e) = self.sul.py().check_signals() {
                return Err(self.fail(e));
            }
        }
        let result = match arg {
            Some(i) => self.sul.call_method1("step", (&self.inputs[i as usize],)),
            None => self.sul.call_method1("step", (self.sul.py().None(),)),
        };
        match result.and_then(|out| O::convert(&mut self.outputs, &out)) {
            Ok(o) => Ok(o),
            Err(e) => Err(self.fail(e)),
        }
    }
}

impl<'py, O: PyOutput> Sul for PySystem<'py, O> {
    type Input = u32;
    type Output = O;

    fn pre(&mut self) {
        if self.error.is_some() {
            return; // keep the word that failed for the note
        }
        self.word.clear();
        self.resets += 1;
        if let Err(e) = self.sul.call_method0("pre") {
            self.fail(e);
        }
    }

    fn post(&mut self) {
        if self.has_post && self.error.is_none() {
            if let Err(e) = self.sul.call_method0("post") {
                self.fail(e);
            }
        }
    }

    fn step(&mut self, input: &u32) -> Result<O, SulError> {
        if self.error.is_none() {
            self.word.push(*input);
        }
        self.call_step(Some(*input))
    }

    fn initial_output(&mut self) -> Result<Option<O>, SulError> {
        if self.initial_output {
            self.call_step(None).map(Some)
        } else {
            Ok(None)
        }
    }
}

/// Names for Python values: their `str()`, or their `repr()` when two `str()`s coincide
/// (`1` and `"1"`); an error when even those do.
fn names_of(py: Python<'_>, values: &[Py<PyAny>], what: &str) -> PyResult<Vec<String>> {
    let strs: Vec<String> = values.iter().map(|v| v.bind(py).str().map(|s| s.to_string())).collect::<PyResult<_>>()?;
    if unique(&strs) {
        return Ok(strs);
    }
    let reprs: Vec<String> =
        values.iter().map(|v| v.bind(py).repr().map(|s| s.to_string())).collect::<PyResult<_>>()?;
    if unique(&reprs) {
        return Ok(reprs);
    }
    Err(enap_err(format!("two different {what} have the same repr(): give every symbol a distinct repr()")))
}

fn unique(names: &[String]) -> bool {
    let mut seen = std::collections::HashSet::new();
    names.iter().all(|n| seen.insert(n.as_str()))
}

/// `successor(s, i)` for every state and input, row by row (what `from_parts` takes).
fn successor_table<M: DetMachine>(m: &M) -> Vec<Option<StateId>> {
    let k = m.inputs().len() as u32;
    m.states().flat_map(|s| (0..k).map(move |i| m.successor(s, SymbolIdx(i)))).collect()
}

fn state_names<M: DetMachine>(m: &M) -> Vec<String> {
    m.states().map(|s| m.state_name(s).to_string()).collect()
}

/// The learned machine over indices, renamed with the symbols' names.
trait Rename: LearnedMachine<Input = u32> {
    fn rename(&self, inputs: Alphabet<String>, outputs: &[String]) -> PyResult<AnyModel>;
    /// The output ids in the order of the machine's output alphabet (empty for a DFA).
    fn output_ids(&self) -> Vec<u32>;
}

/// The alphabet of names for a machine over `u32` ids: the id `v` is `names[v]`.
fn renamed(alphabet: &Alphabet<u32>, names: &[String]) -> Alphabet<String> {
    Alphabet::new(alphabet.symbols().iter().map(|&v| names[v as usize].clone()))
}

impl Rename for Mealy<u32, u32> {
    fn output_ids(&self) -> Vec<u32> {
        self.outputs().symbols().to_vec()
    }
    fn rename(&self, inputs: Alphabet<String>, outputs: &[String]) -> PyResult<AnyModel> {
        let k = self.inputs().len();
        let mut table = Vec::with_capacity(self.num_states() * k);
        for s in self.states() {
            for i in 0..k {
                table.push(self.transition(s, SymbolIdx(i as u32)));
            }
        }
        let outs = renamed(self.outputs(), outputs);
        Mealy::from_parts(inputs, outs, self.initial(), table, state_names(self)).map(AnyModel::Mealy).map_err(enap_err)
    }
}

impl Rename for Moore<u32, u32> {
    fn output_ids(&self) -> Vec<u32> {
        self.outputs().symbols().to_vec()
    }
    fn rename(&self, inputs: Alphabet<String>, outputs: &[String]) -> PyResult<AnyModel> {
        let succ = successor_table(self);
        let outs: Vec<SymbolIdx> = self.states().map(|s| self.state_output(s).unwrap_or_default()).collect();
        let alphabet = renamed(self.outputs(), outputs);
        Moore::from_parts(inputs, alphabet, self.initial(), outs, succ, state_names(self))
            .map(AnyModel::Moore)
            .map_err(enap_err)
    }
}

impl Rename for Dfa<u32> {
    fn output_ids(&self) -> Vec<u32> {
        Vec::new()
    }
    fn rename(&self, inputs: Alphabet<String>, _: &[String]) -> PyResult<AnyModel> {
        let succ = successor_table(self);
        let accepting: Vec<bool> = self.states().map(|s| self.is_accepting(s)).collect();
        Dfa::from_parts(inputs, self.initial(), accepting, succ, state_names(self)).map(AnyModel::Dfa).map_err(enap_err)
    }
}

struct Settings {
    algorithm: Algorithm,
    oracle: OracleSpec,
    seed: u64,
    cache: bool,
}

fn run<'py, H>(
    py: Python<'py>,
    sul: &Bound<'py, PyAny>,
    inputs: Vec<Bound<'py, PyAny>>,
    settings: &Settings,
) -> PyResult<Model>
where
    H: Rename + Clone + 'static,
    H::Output: PyOutput,
{
    let k = u32::try_from(inputs.len()).map_err(|_| enap_err("too many inputs"))?;
    if k == 0 {
        return Err(PyValueError::new_err("inputs is empty: give the system's input alphabet"));
    }
    let alphabet = Alphabet::new(0..k);
    let learner = settings.algorithm.learner::<H>(alphabet.clone(), &LearnerConfig::default());
    let oracle = settings.oracle.build_black_box::<H>(settings.seed).ok_or_else(|| {
        PyValueError::new_err(
            "oracle 'perfect' compares with a known target model; a Python system is a black box: \
             use None (the default), 'wp:K', 'random-wp:N', 'random-walk:N', ...",
        )
    })?;
    let system: PySystem<'py, H::Output> = PySystem {
        sul: sul.clone(),
        has_post: sul.hasattr("post")?,
        inputs: inputs.clone(),
        outputs: Interner { index: PyDict::new(py), values: Vec::new() },
        initial_output: H::outputs_on_states(),
        error: None,
        word: Vec::new(),
        resets: 0,
        steps: 0,
        _output: std::marker::PhantomData,
    };
    let mut oracle_of_system = SulOracle::new(system, alphabet);
    let outcome = Experiment::builder(learner, oracle)
        .cache(settings.cache)
        .names(settings.algorithm.name(), settings.oracle.describe())
        .run(&mut oracle_of_system);
    let mut system = oracle_of_system.into_inner();
    let input_values: Vec<Py<PyAny>> = inputs.iter().map(|v| v.clone().unbind()).collect();
    if let Some(err) = system.error.take() {
        let word: Vec<String> =
            system.word.iter().map(|&i| inputs[i as usize].repr().map(|r| r.to_string())).collect::<PyResult<_>>()?;
        if !err.is_instance_of::<PyKeyboardInterrupt>(py) {
            let note = format!("enap: raised by the system while asking the word [{}]", word.join(", "));
            // add_note exists from Python 3.11; older versions keep the exception as it is.
            let _ = err.value(py).call_method1("add_note", (note,));
        }
        return Err(err);
    }
    let outcome = match outcome {
        Ok(o) => o,
        Err(e) => return Err(learning_error(py, e, &input_values, &system.outputs.values, H::outputs_on_states())),
    };
    let input_names = names_of(py, &input_values, "inputs")?;
    let output_names: Vec<String> = if H::KIND == crate::automata::MachineKind::Dfa {
        Vec::new()
    } else {
        names_of(py, &system.outputs.values, "outputs")?
    };
    let named = outcome.hypothesis.rename(Alphabet::new(input_names), &output_names)?;
    let outputs: Vec<Py<PyAny>> = match &named {
        AnyModel::Dfa(_) => super::model::bools(py),
        // The renamed machine's output alphabet follows the hypothesis's order of output ids.
        _ => outcome.hypothesis.output_ids().iter().map(|&v| system.outputs.values[v as usize].clone_ref(py)).collect(),
    };
    let stats = stats_dict(py, &outcome.stats, system.resets, system.steps)?;
    Ok(Model::with_symbols(py, named, input_values, outputs)?.with_stats(stats))
}

fn stats_dict(py: Python<'_>, stats: &LearningStats, resets: u64, steps: u64) -> PyResult<Py<PyAny>> {
    let json = PyModule::import(py, "json")?;
    let text = serde_json::to_string(stats).map_err(enap_err)?;
    let dict = json.call_method1("loads", (text,))?;
    dict.set_item("sul_resets", resets)?;
    dict.set_item("sul_steps", steps)?;
    Ok(dict.unbind())
}

/// A learning failure as a Python exception: `NondeterminismError` with the word and both
/// answers as the system's own values, else `EnapError`.
fn learning_error(py: Python<'_>, e: OracleError, inputs: &[Py<PyAny>], outputs: &[Py<PyAny>], bools: bool) -> PyErr {
    let message = e.to_string();
    let OracleError::NonDeterministic { input, first, second } = &e else {
        return enap_err(format!("learning failed: {message}"));
    };
    let values = |names: &[String], table: &[Py<PyAny>], as_bool: bool| -> Vec<Py<PyAny>> {
        names
            .iter()
            .map(|n| {
                if as_bool {
                    if let Ok(b) = n.parse::<bool>() {
                        return pyo3::types::PyBool::new(py, b).to_owned().into_any().unbind();
                    }
                }
                match n.parse::<usize>().ok().and_then(|i| table.get(i)) {
                    Some(v) => v.clone_ref(py),
                    None => pyo3::types::PyString::new(py, n).into_any().unbind(),
                }
            })
            .collect()
    };
    let err = NondeterminismError::new_err(message);
    let value = err.value(py);
    let _ = value.setattr("word", values(input, inputs, false));
    let _ = value.setattr("first", values(first, outputs, bools));
    let _ = value.setattr("second", values(second, outputs, bools));
    err
}

/// Learns a model of a Python system.
///
/// `sul` has `pre()`, `step(input)` and optionally `post()` (AALpy's `SUL` protocol);
/// `inputs` is the input alphabet (any hashable values). `kind` is `"mealy"`, `"moore"` or
/// `"dfa"`; `algorithm` `"lsharp"`, `"lstar"` or `"kv"`; `oracle` an equivalence oracle as
/// `enap learn active --oracle` spells it (`None`: the default, which learns every public
/// benchmark model exactly). Raises the system's own exception (with a note naming the word
/// being asked) and `NondeterminismError` when two answers to one word differ.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (sul, inputs, algorithm = "lsharp", oracle = None, seed = 0, kind = "mealy", cache = true))]
pub fn learn<'py>(
    py: Python<'py>,
    sul: &Bound<'py, PyAny>,
    inputs: &Bound<'py, PyAny>,
    algorithm: &str,
    oracle: Option<&str>,
    seed: u64,
    kind: &str,
    cache: bool,
) -> PyResult<Model> {
    for method in ["pre", "step"] {
        if !sul.hasattr(method)? {
            return Err(PyValueError::new_err(format!(
                "sul has no `{method}` method: a system needs pre() and step(input) (AALpy's SUL protocol)"
            )));
        }
    }
    let inputs: Vec<Bound<'py, PyAny>> = inputs.try_iter()?.collect::<PyResult<_>>()?;
    let distinct = PyDict::new(py);
    for v in &inputs {
        if distinct.contains(v)? {
            return Err(PyValueError::new_err(format!("input {} is listed twice", v.repr()?)));
        }
        distinct.set_item(v, true)?;
    }
    let algorithm: Algorithm =
        algorithm.parse().map_err(|e: String| PyValueError::new_err(format!("algorithm: {e}")))?;
    let oracle = match oracle {
        None => OracleSpec::Default,
        Some(s) => s.parse().map_err(|e: String| PyValueError::new_err(format!("oracle: {e}")))?,
    };
    let settings = Settings { algorithm, oracle, seed, cache };
    match kind {
        "mealy" => run::<Mealy<u32, u32>>(py, sul, inputs, &settings),
        "moore" => run::<Moore<u32, u32>>(py, sul, inputs, &settings),
        "dfa" => run::<Dfa<u32>>(py, sul, inputs, &settings),
        other => {
            Err(PyValueError::new_err(format!("unknown kind {other:?}: expected \"mealy\", \"moore\" or \"dfa\"")))
        }
    }
}
