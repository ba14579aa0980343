//! The error newtype of the binding: every core error becomes a Python exception here, and
//! nowhere else.
//!
//! - [`cc_core::InputError`] (wrong length, NaN/inf) and the binding's own argument checks →
//!   `ValueError`, with the message "what: expected …, got …".
//! - [`cc_core::ModelError`] (URDF or model rejected) → `closedchain.ModelError`, a subclass of
//!   `closedchain.ClosedChainError`, with the core's message (file, element, reason).
//! - [`cc_core::DynamicsError`]: its `Input` case → `ValueError`; a singular inertia, Jacobian,
//!   `U` or `A D⁻¹ Aᵀ` → `closedchain.DynamicsError` (under `ClosedChainError`), core message.
//! - [`cc_core::sim::SimError`]: a diverging or unsolvable simulation step →
//!   `closedchain.SimulationError` (under `ClosedChainError`) whose message has the step, the
//!   time and the reason, also set as the attributes `step`, `time` and `reason`; its `Input`
//!   case → `ValueError`.
//! - The optimal distribution's solver stopping without an answer → `closedchain.ClosedChainError`
//!   with the solver's status.
//! - A panic inside the core (a bug) is caught at the boundary ([`crate::run`]) and raised as
//!   `closedchain.ClosedChainError("internal error …")`, never as a `PanicException`.

use pyo3::PyErr;
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::types::PyAnyMethods;

create_exception!(
    closedchain,
    ClosedChainError,
    PyException,
    "Base class of every error closedchain raises (other than ValueError for bad arguments)."
);
create_exception!(
    closedchain,
    ModelError,
    ClosedChainError,
    "A model cannot be built: a malformed or unsupported URDF, a tip not below the base, a locked \
     joint that does not exist, non-physical inertia, ... The message names the file, the element \
     and the reason."
);

create_exception!(
    closedchain,
    DynamicsError,
    ClosedChainError,
    "A closed-chain dynamics call has no physical answer at this state: D (eq. 43) not positive \
     definite, an arm at a kinematic singularity (J_iw J_iwᵀ or A D⁻¹ Aᵀ, eq. 50, singular), or \
     U = [A; B] (eq. 53) singular. The message names the matrix and the failing pivot."
);

create_exception!(
    closedchain,
    SimulationError,
    ClosedChainError,
    "A simulation stopped early: the state diverged (a joint rate, the grasp error or a \
     non-finite value out of range) or the dynamics could not be solved at a step. The message \
     has the step, the simulated time and the reason; so do the attributes `step` (control \
     steps completed), `time` (s) and `reason`. Raised by `closedchain.simulate`, its \
     attribute `result` holds the run up to that point (the log, if any, is complete)."
);

/// An error on its way to Python.
#[derive(Debug)]
pub enum Error {
    /// A bad argument: raised as `ValueError`.
    Value(String),
    /// A model that cannot be built: raised as `closedchain.ModelError`.
    Model(cc_core::ModelError),
    /// A singular state: raised as `closedchain.DynamicsError`.
    Dynamics(cc_core::DynamicsError),
    /// A simulation that stopped early: raised as `closedchain.SimulationError`.
    Simulation {
        /// The core's message (step, time and reason).
        message: String,
        /// Control steps completed.
        step: usize,
        /// Simulated time, s.
        time: f64,
        /// What went wrong.
        reason: String,
    },
    /// A numerical method that stopped without an answer (the optimal distribution's conic
    /// solver at its iteration limit): raised as `closedchain.ClosedChainError` with the message.
    Numerical(String),
    /// A panic caught at the boundary (a bug): raised as `closedchain.ClosedChainError`.
    Internal(String),
    /// The error of row `row` of a batch: raised as that error, its message prefixed `row N: `.
    Row {
        /// 0-based row of the batch.
        row: usize,
        /// The single call's error.
        source: Box<Error>,
    },
}

impl Error {
    /// A `ValueError` with this message.
    pub fn value(message: impl Into<String>) -> Self {
        Self::Value(message.into())
    }

    /// `e`, as the error of row `row` of a batch.
    pub fn at_row(row: usize, e: Error) -> Self {
        Self::Row { row, source: Box::new(e) }
    }
}

impl From<cc_core::InputError> for Error {
    fn from(e: cc_core::InputError) -> Self {
        Self::Value(e.to_string())
    }
}

impl From<cc_core::ModelError> for Error {
    fn from(e: cc_core::ModelError) -> Self {
        Self::Model(e)
    }
}

impl From<cc_core::DynamicsError> for Error {
    fn from(e: cc_core::DynamicsError) -> Self {
        match e {
            cc_core::DynamicsError::Input(e) => Self::from(e),
            e => Self::Dynamics(e),
        }
    }
}

impl From<cc_core::sim::SimError> for Error {
    fn from(e: cc_core::sim::SimError) -> Self {
        use cc_core::sim::SimError;
        let message = e.to_string();
        match e {
            SimError::Diverged { step, time, reason } => Self::Simulation { message, step, time, reason },
            SimError::Dynamics { step, time, source } => {
                Self::Simulation { message, step, time, reason: source.to_string() }
            }
            SimError::Input(e) => Self::from(e),
        }
    }
}

/// A `closedchain.SimulationError` with its attributes set.
pub fn simulation_error(message: String, step: Option<usize>, time: Option<f64>, reason: String) -> PyErr {
    pyo3::Python::attach(|py| {
        let err = SimulationError::new_err(message);
        let value = err.value(py);
        let set = || -> pyo3::PyResult<()> {
            value.setattr("step", step)?;
            value.setattr("time", time)?;
            value.setattr("reason", reason)?;
            Ok(())
        };
        match set() {
            Ok(()) => err,
            Err(e) => e,
        }
    })
}

impl From<Error> for PyErr {
    fn from(e: Error) -> Self {
        match e {
            Error::Value(m) => PyValueError::new_err(m),
            Error::Model(m) => ModelError::new_err(m.to_string()),
            Error::Dynamics(d) => DynamicsError::new_err(d.to_string()),
            Error::Simulation { message, step, time, reason } => {
                simulation_error(message, Some(step), Some(time), reason)
            }
            Error::Row { row, source } => {
                let inner = PyErr::from(*source);
                pyo3::Python::attach(|py| {
                    let message = inner.value(py).to_string();
                    PyErr::from_type(inner.get_type(py), format!("row {row}: {message}"))
                })
            }
            Error::Numerical(m) => ClosedChainError::new_err(m),
            Error::Internal(m) => ClosedChainError::new_err(format!(
                "internal error in closedchain's core (a bug; please report it with the inputs): {m}"
            )),
        }
    }
}

/// The message of a caught panic's payload.
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "panic with a non-string payload".to_string())
}

/// Runs a (short) core computation with the GIL held, converting a panic (a bug in the core —
/// the arguments were all checked before) into [`Error::Internal`]. For calls of a few
/// microseconds (an `Arm` algorithm), where releasing the GIL would cost more than it frees.
pub fn guard<T, F>(f: F) -> Result<T, Error>
where
    F: FnOnce() -> Result<T, Error>,
{
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f))
        .unwrap_or_else(|payload| Err(Error::Internal(panic_message(&*payload))))
}

/// Runs a core computation with the GIL released, converting a panic (a bug in the core — the
/// arguments were all checked before) into [`Error::Internal`], so no panic reaches Python.
pub fn run<T, F>(py: pyo3::Python<'_>, f: F) -> Result<T, Error>
where
    T: Send,
    F: FnOnce() -> Result<T, Error> + Send,
{
    py.detach(|| guard(f))
}
