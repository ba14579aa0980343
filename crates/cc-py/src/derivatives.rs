//! `closedchain.DynamicsDerivatives`: the result of `ClosedChain.forward_dynamics_derivatives`
//! (issue 15) — `∂(q̈, ε, f)/∂(q, q̇, τ)` of eq. (48), computed by
//! [`cc_core::chain::forward_dynamics_derivatives`].

use nalgebra::DMatrix;
use pyo3::prelude::*;

use cc_core::chain::ForwardDynamicsDerivatives;

use crate::convert::{read_only, to_py_matrix, to_py_vector, to_py_wrenches};

/// The values copied out of the core's workspace under the lock.
pub struct DerivativeValues {
    pub qdd: Vec<f64>,
    pub eps: Vec<f64>,
    pub wrenches: Vec<f64>,
    pub m: [DMatrix<f64>; 9],
}

impl DerivativeValues {
    pub fn of(d: &ForwardDynamicsDerivatives) -> Self {
        Self {
            qdd: d.qdd.as_slice().to_vec(),
            eps: d.eps.as_slice().to_vec(),
            wrenches: d.wrenches.as_slice().to_vec(),
            m: [
                d.dqdd_dq.clone(),
                d.dqdd_dqd.clone(),
                d.dqdd_dtau.clone(),
                d.deps_dq.clone(),
                d.deps_dqd.clone(),
                d.deps_dtau.clone(),
                d.dwrenches_dq.clone(),
                d.dwrenches_dqd.clone(),
                d.dwrenches_dtau.clone(),
            ],
        }
    }
}

/// Forward dynamics of the closed chain (eq. 48) at one state and its analytic derivatives.
/// Columns are the coordinates q_k, q̇_k or τ_k (arm order); `wrenches` rows are f_ci (k, 6)
/// and the `dwrenches_*` rows stack them (6k, N) in the same order.
///
/// The values are kept as computed; each array is made on its first access (then the same
/// read-only array is returned), so a caller who reads `dqdd_dq` pays for one array, not twelve.
#[pyclass(frozen, module = "closedchain._native", name = "DynamicsDerivatives")]
pub struct DynamicsDerivatives {
    v: DerivativeValues,
    arrays: [std::sync::OnceLock<Py<PyAny>>; 12],
}

impl DynamicsDerivatives {
    pub fn new(_py: Python<'_>, v: DerivativeValues) -> Self {
        Self { v, arrays: Default::default() }
    }

    /// Array `index`: 0 q̈, 1 ε, 2 f, then the nine derivative matrices in the order of
    /// [`DerivativeValues::m`]; made once.
    fn array(&self, py: Python<'_>, index: usize) -> Py<PyAny> {
        let v = &self.v;
        self.arrays[index]
            .get_or_init(|| match index {
                0 => read_only(to_py_vector(py, &v.qdd)).into_any().unbind(),
                1 => read_only(to_py_vector(py, &v.eps)).into_any().unbind(),
                2 => read_only(to_py_wrenches(py, &v.wrenches)).into_any().unbind(),
                m => read_only(to_py_matrix(py, &v.m[m - 3])).into_any().unbind(),
            })
            .clone_ref(py)
    }
}

#[pymethods]
impl DynamicsDerivatives {
    /// q̈, (N,).
    #[getter]
    fn qdd(&self, py: Python<'_>) -> Py<PyAny> {
        self.array(py, 0)
    }

    /// ε, (6(k−1),).
    #[getter]
    fn eps(&self, py: Python<'_>) -> Py<PyAny> {
        self.array(py, 1)
    }

    /// f, (k, 6): f_ci on the object at tool point i, world axes.
    #[getter]
    fn wrenches(&self, py: Python<'_>) -> Py<PyAny> {
        self.array(py, 2)
    }

    /// ∂q̈/∂q, (N, N).
    #[getter]
    fn dqdd_dq(&self, py: Python<'_>) -> Py<PyAny> {
        self.array(py, 3)
    }

    /// ∂q̈/∂q̇, (N, N).
    #[getter]
    fn dqdd_dqd(&self, py: Python<'_>) -> Py<PyAny> {
        self.array(py, 4)
    }

    /// ∂q̈/∂τ = D⁻¹Δ, (N, N).
    #[getter]
    fn dqdd_dtau(&self, py: Python<'_>) -> Py<PyAny> {
        self.array(py, 5)
    }

    /// ∂ε/∂q, (6(k−1), N).
    #[getter]
    fn deps_dq(&self, py: Python<'_>) -> Py<PyAny> {
        self.array(py, 6)
    }

    /// ∂ε/∂q̇, (6(k−1), N).
    #[getter]
    fn deps_dqd(&self, py: Python<'_>) -> Py<PyAny> {
        self.array(py, 7)
    }

    /// ∂ε/∂τ, (6(k−1), N).
    #[getter]
    fn deps_dtau(&self, py: Python<'_>) -> Py<PyAny> {
        self.array(py, 8)
    }

    /// ∂f/∂q, (6k, N).
    #[getter]
    fn dwrenches_dq(&self, py: Python<'_>) -> Py<PyAny> {
        self.array(py, 9)
    }

    /// ∂f/∂q̇, (6k, N).
    #[getter]
    fn dwrenches_dqd(&self, py: Python<'_>) -> Py<PyAny> {
        self.array(py, 10)
    }

    /// ∂f/∂τ, (6k, N).
    #[getter]
    fn dwrenches_dtau(&self, py: Python<'_>) -> Py<PyAny> {
        self.array(py, 11)
    }

    fn __repr__(&self) -> String {
        format!("DynamicsDerivatives(N={})", self.v.qdd.len())
    }
}

/// `(A, B)` of the linearisation `δẋ = A δx + B δτ` for the state `x = [q; q̇]`:
/// `A = [[0, I], [∂q̈/∂q, ∂q̈/∂q̇]]` (2N×2N), `B = [[0], [∂q̈/∂τ]]` (2N×N).
pub fn linearization(d: &ForwardDynamicsDerivatives) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = d.qdd.len();
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    for i in 0..n {
        a[(i, n + i)] = 1.0;
    }
    a.view_mut((n, 0), (n, n)).copy_from(&d.dqdd_dq);
    a.view_mut((n, n), (n, n)).copy_from(&d.dqdd_dqd);
    let mut b = DMatrix::zeros(2 * n, n);
    b.view_mut((n, 0), (n, n)).copy_from(&d.dqdd_dtau);
    (a, b)
}
