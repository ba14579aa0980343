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
#[pyclass(frozen, module = "closedchain._native", name = "DynamicsDerivatives")]
pub struct DynamicsDerivatives {
    /// q̈, (N,).
    #[pyo3(get)]
    qdd: Py<PyAny>,
    /// ε, (6(k−1),).
    #[pyo3(get)]
    eps: Py<PyAny>,
    /// f, (k, 6): f_ci on the object at tool point i, world axes.
    #[pyo3(get)]
    wrenches: Py<PyAny>,
    /// ∂q̈/∂q, (N, N).
    #[pyo3(get)]
    dqdd_dq: Py<PyAny>,
    /// ∂q̈/∂q̇, (N, N).
    #[pyo3(get)]
    dqdd_dqd: Py<PyAny>,
    /// ∂q̈/∂τ = D⁻¹Δ, (N, N).
    #[pyo3(get)]
    dqdd_dtau: Py<PyAny>,
    /// ∂ε/∂q, (6(k−1), N).
    #[pyo3(get)]
    deps_dq: Py<PyAny>,
    /// ∂ε/∂q̇, (6(k−1), N).
    #[pyo3(get)]
    deps_dqd: Py<PyAny>,
    /// ∂ε/∂τ, (6(k−1), N).
    #[pyo3(get)]
    deps_dtau: Py<PyAny>,
    /// ∂f/∂q, (6k, N).
    #[pyo3(get)]
    dwrenches_dq: Py<PyAny>,
    /// ∂f/∂q̇, (6k, N).
    #[pyo3(get)]
    dwrenches_dqd: Py<PyAny>,
    /// ∂f/∂τ, (6k, N).
    #[pyo3(get)]
    dwrenches_dtau: Py<PyAny>,
}

impl DynamicsDerivatives {
    pub fn new(py: Python<'_>, v: DerivativeValues) -> Self {
        let vec = |x: &[f64]| read_only(to_py_vector(py, x)).into_any().unbind();
        let mat = |x: &DMatrix<f64>| read_only(to_py_matrix(py, x)).into_any().unbind();
        let [a, b, c, d, e, f, g, h, i] = &v.m;
        Self {
            qdd: vec(&v.qdd),
            eps: vec(&v.eps),
            wrenches: read_only(to_py_wrenches(py, &v.wrenches)).into_any().unbind(),
            dqdd_dq: mat(a),
            dqdd_dqd: mat(b),
            dqdd_dtau: mat(c),
            deps_dq: mat(d),
            deps_dqd: mat(e),
            deps_dtau: mat(f),
            dwrenches_dq: mat(g),
            dwrenches_dqd: mat(h),
            dwrenches_dtau: mat(i),
        }
    }
}

#[pymethods]
impl DynamicsDerivatives {
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let n = self.dqdd_dq.bind(py).getattr("shape")?.get_item(0)?.extract::<usize>()?;
        Ok(format!("DynamicsDerivatives(N={n})"))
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
