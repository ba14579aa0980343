//! Why an optimal-distribution call gives no answer. An infeasible problem is not an error: it
//! is a status with the least-violating answer.

use thiserror::Error;

use crate::error::InputError;

/// A bad problem or state, or a solver that stopped without an answer.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum OptimalError {
    /// A bad state argument (`q`, `qd`, `qdd`: wrong length or non-finite).
    #[error(transparent)]
    Input(#[from] InputError),
    /// A bad problem entry: `what` names it (e.g. `grasp 1 contact 2 normal`), `reason` says why.
    #[error("{what}: {reason}")]
    Problem {
        /// The entry at fault.
        what: String,
        /// Why it is rejected.
        reason: String,
    },
    /// The conic solver stopped without a solution or an infeasibility certificate (iteration
    /// limit, numerical trouble); `status` is its own word for it.
    #[error("the conic solver (clarabel) stopped without an answer: {status}")]
    Solver {
        /// Clarabel's status.
        status: &'static str,
    },
}

impl OptimalError {
    pub(crate) fn problem(what: impl Into<String>, reason: impl Into<String>) -> Self {
        OptimalError::Problem { what: what.into(), reason: reason.into() }
    }
}
