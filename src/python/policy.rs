//! `enap.Policy`: a saved policy file (behaviour cloning or ENAP) acting in a Python loop.

use std::path::PathBuf;

use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;

use super::enap_err;
use crate::robot::bc::BcPolicy;
use crate::robot::enap::EnapPolicy;
use crate::robot::eval::policy_file_format;
use crate::robot::Observation;

enum Saved {
    Bc(Box<BcPolicy>),
    Enap(Box<EnapPolicy>),
}

/// A saved policy — `enap train bc` (`enap.policy.bc`) or `enap train enap`
/// (`enap.policy.enap`: symbolizer, PMM and residual network) — with Gymnasium's loop in mind:
/// `reset()` at the start of an episode, `act(observation)` at every step, taking and
/// returning float64 NumPy arrays.
#[pyclass(module = "enap", name = "Policy")]
pub struct Policy {
    saved: Saved,
}

impl Policy {
    fn inner(&mut self) -> &mut dyn crate::robot::Policy {
        match &mut self.saved {
            Saved::Bc(p) => p.as_mut(),
            Saved::Enap(p) => p.as_mut(),
        }
    }
}

#[pymethods]
impl Policy {
    /// Reads a policy file; its `"format"` field says which kind it is.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let format = policy_file_format(&path).map_err(enap_err)?;
        let saved = match format.as_str() {
            "enap.policy.bc" => Saved::Bc(Box::new(BcPolicy::load(&path).map_err(enap_err)?)),
            "enap.policy.enap" => Saved::Enap(Box::new(EnapPolicy::load(&path).map_err(enap_err)?)),
            other => {
                return Err(enap_err(format!(
                    "{}: `{other}` is not a policy format (expected enap.policy.bc or enap.policy.enap)",
                    path.display()
                )))
            }
        };
        Ok(Self { saved })
    }

    /// `"bc-mlp"`, `"bc-gru"` or `"enap"`.
    #[getter]
    fn name(&mut self) -> String {
        self.inner().name().to_string()
    }

    /// The width of the observations it takes.
    #[getter]
    fn observation_dim(&self) -> usize {
        match &self.saved {
            Saved::Bc(p) => p.observation_dim(),
            Saved::Enap(p) => p.observation_dim(),
        }
    }

    /// The width of the actions it returns.
    #[getter]
    fn action_dim(&self) -> usize {
        match &self.saved {
            Saved::Bc(p) => p.action_dim(),
            Saved::Enap(p) => p.action_dim(),
        }
    }

    /// Forgets the previous episode (history, PMM state); `seed` seeds any randomness.
    #[pyo3(signature = (seed = 0))]
    fn reset(&mut self, seed: u64) {
        self.inner().reset(seed);
    }

    /// The action for one observation (a 1-D float64 array of `observation_dim` values).
    fn act<'py>(
        &mut self,
        py: Python<'py>,
        observation: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let features: Vec<f64> = observation.as_array().iter().copied().collect();
        if features.len() != self.observation_dim() {
            return Err(enap_err(format!(
                "the policy takes {}-d observations, got {}",
                self.observation_dim(),
                features.len()
            )));
        }
        let action = self.inner().act(&Observation { features, image: None }).map_err(|e| enap_err(e.message))?;
        Ok(PyArray1::from_vec(py, action))
    }

    fn __repr__(&mut self) -> String {
        let (o, a) = (self.observation_dim(), self.action_dim());
        format!("<enap.Policy {} ({o}-d observations, {a}-d actions)>", self.name())
    }
}
