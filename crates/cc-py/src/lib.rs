//! Python bindings of closedchain: the extension module `closedchain._native`.
//!
//! Thin by design — one file per concept: [`arm`] the `Arm` class, [`object`] `RigidObject`,
//! [`distribution`] `Distribution` (the load-distribution recipe), [`chain`] `ClosedChain`,
//! [`results`] its result objects, [`optimal`] `Contact` and the optimal load distribution's result, [`control`] `Gains` and `Controller` (eq. 66–69),
//! [`sim`] `Simulator`, [`trajectory`] `MinimumJerk`, [`scenario`] `Scenario` and the loaders,
//! [`run`] the scenario runner behind `simulate` and `simulate_many` (a recording sink, the MCAP
//! tee, Ctrl-C, the rayon pool),
//! [`batch`] the batch calls' rows, chunks and threads,
//! [`convert`] numpy ⇄ Rust conversions and argument checks, [`errors`] core errors → Python
//! exceptions and the GIL-free, panic-free call boundary. All the mathematics is in `cc-core`;
//! nothing here computes.

mod arm;
mod batch;
mod chain;
mod control;
mod convert;
mod derivatives;
mod distribution;
mod errors;
mod object;
mod optimal;
mod results;
mod run;
mod scenario;
mod sim;
mod trajectory;

use pyo3::prelude::*;

/// closedchain's native extension (see the `closedchain` package for the public API).
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<arm::Arm>()?;
    m.add_class::<object::RigidObject>()?;
    m.add_class::<distribution::Distribution>()?;
    m.add_class::<chain::ClosedChain>()?;
    m.add_class::<results::DynamicsResult>()?;
    m.add_class::<results::DynamicsBatch>()?;
    m.add_class::<derivatives::DynamicsDerivatives>()?;
    m.add_class::<results::ChainMatrices>()?;
    m.add_class::<optimal::Contact>()?;
    m.add_class::<optimal::OptimalDistributionResult>()?;
    m.add_class::<control::Gains>()?;
    m.add_class::<control::Controller>()?;
    m.add_class::<sim::Simulator>()?;
    m.add_class::<trajectory::MinimumJerk>()?;
    m.add_class::<scenario::Scenario>()?;
    m.add_function(wrap_pyfunction!(scenario::load_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::load_scenario_string, m)?)?;
    m.add_function(wrap_pyfunction!(run::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(run::simulate_many, m)?)?;
    m.add_function(wrap_pyfunction!(run::summary_table_of, m)?)?;
    m.add("ClosedChainError", py.get_type::<errors::ClosedChainError>())?;
    m.add("ModelError", py.get_type::<errors::ModelError>())?;
    m.add("DynamicsError", py.get_type::<errors::DynamicsError>())?;
    let simulation_error = py.get_type::<errors::SimulationError>();
    // Class-level defaults of the attributes every raised instance sets.
    for name in ["step", "time", "reason", "result"] {
        simulation_error.setattr(name, py.None())?;
    }
    m.add("SimulationError", simulation_error)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // The run summary's field names, in order: the one list (cc-core's `Summary::fields`) that
    // `read_log`'s recomputed summary follows.
    m.add("SUMMARY_FIELDS", pyo3::types::PyTuple::new(py, run::summary_fields())?)?;
    // The recorded signals' names, in order (cc-core's `io::signals::SIGNALS`).
    m.add("SIGNALS", pyo3::types::PyTuple::new(py, run::signal_names())?)?;
    // The log's fields that hold a signal: `(topic, key, signal, kind, optional)` (cc-core's
    // `io::log::fields`, from which the log is written): what `read_log` reads.
    m.add("LOG_FIELDS", pyo3::types::PyTuple::new(py, run::log_fields())?)?;
    Ok(())
}
