//! `enap.CheckResult`: one property's verdict, value and counterexample as Python objects.

use pyo3::prelude::*;
use pyo3::types::PyModule;

use super::enap_err;
use super::model::Model;
use crate::check::report::{CheckOptions, Checker, PropertyReport, Verdict};
use crate::check::spec::Property;

/// The outcome of checking one property.
///
/// `verdict` is `"holds"`, `"violated"`, `"unknown"` or, for a value query (`Pmax=?`),
/// `"value"`; `value` is the sound probability interval `(lower, upper)` of a probabilistic
/// query; `counterexample` is the same object `enap check --json` prints (a run whose PMM
/// steps name the demonstrations behind each edge: `{"episode", "step", "id"}`), or `None`.
/// `bool(result)` is `True` only when the property holds.
#[pyclass(module = "enap", name = "CheckResult", frozen, get_all)]
pub struct CheckResult {
    /// The formula or query as given.
    property: String,
    /// The property's name in a spec file, else `None`.
    name: Option<String>,
    /// `"ltl"`, `"ltlf"` or `"prob"`.
    kind: String,
    /// `"holds"`, `"violated"`, `"unknown"` or `"value"`.
    verdict: String,
    /// The probability interval of a probabilistic query.
    value: Option<(f64, f64)>,
    /// The counterexample (violated LTL/LTLf, violated bound), as JSON-like Python objects.
    counterexample: Option<Py<PyAny>>,
    /// The scheduler and most probable path of a violated query, when computed.
    witness: Option<Py<PyAny>>,
    /// The text `enap check` prints under the verdict (counterexample table, probabilities).
    details: String,
}

impl CheckResult {
    fn from_report(py: Python<'_>, report: &PropertyReport) -> PyResult<Self> {
        let json = PyModule::import(py, "json")?;
        let to_py = |v: &Option<serde_json::Value>| -> PyResult<Option<Py<PyAny>>> {
            match v {
                None | Some(serde_json::Value::Null) => Ok(None),
                Some(v) => Ok(Some(json.call_method1("loads", (v.to_string(),))?.unbind())),
            }
        };
        Ok(Self {
            property: report.property.clone(),
            name: report.name.clone(),
            kind: report.kind.keyword().to_string(),
            verdict: report.result.name().to_string(),
            value: report.value.map(|[lo, hi]| (lo, hi)),
            counterexample: to_py(&report.counterexample)?,
            witness: to_py(&report.witness)?,
            details: report.details.clone(),
        })
    }
}

#[pymethods]
impl CheckResult {
    /// `True` when the property holds, `False` when violated, `None` when undecided or a value.
    #[getter]
    fn holds(&self) -> Option<bool> {
        match self.verdict.as_str() {
            "holds" => Some(true),
            "violated" => Some(false),
            _ => None,
        }
    }

    fn __bool__(&self) -> bool {
        self.verdict == Verdict::Holds.name()
    }

    fn __repr__(&self) -> String {
        let value = self.value.map(|(lo, hi)| format!(", value=[{lo:.6}, {hi:.6}]")).unwrap_or_default();
        format!("<enap.CheckResult {} {}: {}{value}>", self.verdict, self.kind, self.property)
    }

    /// What `enap check` prints for this property.
    fn __str__(&self) -> String {
        let name = self.name.as_ref().map(|n| format!("{n}: ")).unwrap_or_default();
        let mut s = format!("{:<9} {name}{}: {}", self.verdict, self.kind, self.property);
        for line in self.details.lines() {
            s.push_str("\n    ");
            s.push_str(line);
        }
        s
    }
}

/// Validates every property first (as the command line does), then checks each.
pub(crate) fn check_properties(py: Python<'_>, model: &Model, properties: &[Property]) -> PyResult<Vec<CheckResult>> {
    let checker = Checker::new(&model.model);
    let options = CheckOptions::default();
    for p in properties {
        checker.validate(p, &options).map_err(enap_err)?;
    }
    let reports: Vec<PropertyReport> = py
        .detach(|| properties.iter().map(|p| checker.check(p, &options).map(|(r, _)| r)).collect::<Result<_, _>>())
        .map_err(enap_err)?;
    reports.iter().map(|r| CheckResult::from_report(py, r)).collect()
}
