//! The Python package's native module, `enap._native` (cargo feature `python`, built by
//! maturin from `pyproject.toml`).
//!
//! Python users import `enap` (the package in `src/python/enap/`), which re-exports what is
//! defined here. This layer only converts: Python objects and NumPy arrays in, the library's
//! types in between, Python objects out. Learning, checking and control are the library's.
//!
//! - [`active`]: `learn(sul, inputs, ...)` drives any object with AALpy's `pre`/`post`/`step`.
//! - [`model`]: the `Model` class (DFA, Mealy, Moore, PMM) and `load`.
//! - [`pmm`]: `learn_pmm` and `symbolize` from NumPy arrays, the `Symbolizer` and the
//!   `Controller` that runs a PMM step by step.
//! - [`check`]: the `CheckResult` class returned by `Model.check*`.
//! - [`policy`]: `Policy`, a saved BC or ENAP policy file acting step by step.

use pyo3::create_exception;
use pyo3::prelude::*;

mod active;
mod check;
mod model;
mod pmm;
mod policy;

create_exception!(
    enap,
    EnapError,
    pyo3::exceptions::PyException,
    "Bad input to enap (a malformed file, formula, option or array): the message is the command line's."
);
create_exception!(
    enap,
    NondeterminismError,
    EnapError,
    "The system answered the same input word in two different ways: it is not deterministic. \
     `word`, `first` and `second` hold the word and both answers."
);

/// Turns any displayable library error into an `EnapError` with the same message as the CLI's.
pub(crate) fn enap_err(e: impl std::fmt::Display) -> PyErr {
    EnapError::new_err(e.to_string())
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    crate::robot::nn::prefer_inline_elementwise();
    m.add("EnapError", py.get_type::<EnapError>())?;
    m.add("NondeterminismError", py.get_type::<NondeterminismError>())?;
    m.add_class::<model::Model>()?;
    m.add_class::<check::CheckResult>()?;
    m.add_class::<pmm::Symbolizer>()?;
    m.add_class::<pmm::Controller>()?;
    m.add_class::<policy::Policy>()?;
    m.add_function(wrap_pyfunction!(active::learn, m)?)?;
    m.add_function(wrap_pyfunction!(model::load, m)?)?;
    m.add_function(wrap_pyfunction!(pmm::learn_pmm, m)?)?;
    m.add_function(wrap_pyfunction!(pmm::symbolize, m)?)?;
    m.add_function(wrap_pyfunction!(pmm::load_dataset, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
