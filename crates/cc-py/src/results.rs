//! Result objects of the closed chain: `DynamicsResult` (forward dynamics, eq. 48–50 and the
//! contact wrenches, eq. 14) and `ChainMatrices` (every matrix of the joint-space and
//! reduced-order models at one state, by the report's names).
//!
//! Both are frozen; their numpy arrays are read-only (copy one to change it). They are built
//! from plain Rust values computed with the GIL released ([`FdValues`], [`MatrixValues`]).

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector6};
use numpy::PyUntypedArrayMethods;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use cc_core::Se3;
use cc_core::chain::ForwardDynamics;
use cc_core::sim::Evaluation;

use crate::convert::{read_only, to_py_matrix, to_py_pose, to_py_vector, to_py_wrenches};

/// The values of one forward-dynamics call, copied out of the workspace.
pub struct FdValues {
    pub qdd: DVector<f64>,
    pub eps: DVector<f64>,
    pub wrenches: DVector<f64>,
    pub motion_wrenches: DVector<f64>,
    pub internal_wrenches: DVector<f64>,
    pub object_acceleration: Vector6<f64>,
    pub y: Vector6<f64>,
    pub schur_condition: f64,
}

impl FdValues {
    /// The results of a closed-chain forward dynamics.
    pub fn of(d: ForwardDynamics<'_>) -> Self {
        Self {
            qdd: d.qdd().clone(),
            eps: d.eps().clone(),
            wrenches: d.wrenches().clone(),
            motion_wrenches: d.motion_wrenches().clone(),
            internal_wrenches: d.internal_wrenches().clone(),
            object_acceleration: *d.object_acceleration(),
            y: *d.y(),
            schur_condition: d.schur_condition_estimate(),
        }
    }

    /// The results of a simulator's evaluation (ε of its truth; the split by the chain's own
    /// distribution).
    pub fn of_evaluation(e: Evaluation<'_>) -> Self {
        Self {
            qdd: e.qdd().clone(),
            eps: e.eps().clone(),
            wrenches: e.wrenches().clone(),
            motion_wrenches: e.motion_wrenches().clone(),
            internal_wrenches: e.internal_wrenches().clone(),
            object_acceleration: *e.object_acceleration(),
            y: *e.y(),
            schur_condition: e.schur_condition_estimate(),
        }
    }
}

/// Forward dynamics of the closed chain at one state (eq. 48–50): joint accelerations, the
/// internal-force vector ε of the chosen distribution, and the true contact wrenches
/// f = ΦY + Ψε (eq. 14) split into their motion-inducing and internal parts.
///
/// The values are kept as computed; each array is made on its first access and the same
/// (read-only) array is returned after that, so a call whose caller reads only `qdd` pays for
/// one array, not seven.
#[pyclass(frozen, module = "closedchain._native", name = "DynamicsResult")]
pub struct DynamicsResult {
    v: FdValues,
    arrays: [std::sync::OnceLock<Py<PyAny>>; 7],
}

/// The fields of [`DynamicsResult`] that are arrays, in the order of its cache.
#[derive(Clone, Copy)]
enum Field {
    Qdd,
    Eps,
    Wrenches,
    MotionWrenches,
    InternalWrenches,
    ObjectAcceleration,
    Y,
}

impl DynamicsResult {
    /// The result of one evaluation.
    pub fn new(_py: Python<'_>, v: FdValues) -> Self {
        Self { v, arrays: Default::default() }
    }

    /// The array of `field`, made once.
    fn array(&self, py: Python<'_>, field: Field) -> Py<PyAny> {
        let v = &self.v;
        self.arrays[field as usize]
            .get_or_init(|| {
                let vec = |x: &[f64]| read_only(to_py_vector(py, x)).into_any().unbind();
                let rows = |x: &[f64]| read_only(to_py_wrenches(py, x)).into_any().unbind();
                match field {
                    Field::Qdd => vec(v.qdd.as_slice()),
                    Field::Eps => vec(v.eps.as_slice()),
                    Field::Wrenches => rows(v.wrenches.as_slice()),
                    Field::MotionWrenches => rows(v.motion_wrenches.as_slice()),
                    Field::InternalWrenches => rows(v.internal_wrenches.as_slice()),
                    Field::ObjectAcceleration => vec(v.object_acceleration.as_slice()),
                    Field::Y => vec(v.y.as_slice()),
                }
            })
            .clone_ref(py)
    }
}

#[pymethods]
impl DynamicsResult {
    /// q̈, (N,).
    #[getter]
    fn qdd(&self, py: Python<'_>) -> Py<PyAny> {
        self.array(py, Field::Qdd)
    }

    /// ε, (6(k−1),): eq. (50); depends on the distribution (ε = M f).
    #[getter]
    fn eps(&self, py: Python<'_>) -> Py<PyAny> {
        self.array(py, Field::Eps)
    }

    /// f, (k, 6): row i is f_ci = [f; n], the wrench arm i applies ON the object at tool point
    /// i, world axes, moment about the tool point. Independent of the distribution.
    #[getter]
    fn wrenches(&self, py: Python<'_>) -> Py<PyAny> {
        self.array(py, Field::Wrenches)
    }

    /// ΦY, (k, 6): the motion-inducing part of the wrenches (eq. 14).
    #[getter]
    fn motion_wrenches(&self, py: Python<'_>) -> Py<PyAny> {
        self.array(py, Field::MotionWrenches)
    }

    /// Ψε, (k, 6): the internal part (eq. 14); sums to no net wrench on the object.
    #[getter]
    fn internal_wrenches(&self, py: Python<'_>) -> Py<PyAny> {
        self.array(py, Field::InternalWrenches)
    }

    /// [a_c; α], (6,): the object's CoM acceleration and angular acceleration, world axes.
    #[getter]
    fn object_acceleration(&self, py: Python<'_>) -> Py<PyAny> {
        self.array(py, Field::ObjectAcceleration)
    }

    /// Y, (6,): the net wrench on the object at its CoM, world axes (eq. 5) — L f.
    #[getter(Y)]
    fn y(&self, py: Python<'_>) -> Py<PyAny> {
        self.array(py, Field::Y)
    }

    /// A lower bound of cond(A D⁻¹ Aᵀ) (eq. 50) from its Cholesky factor.
    #[getter]
    fn schur_condition(&self) -> f64 {
        self.v.schur_condition
    }

    fn __repr__(&self) -> String {
        format!(
            "DynamicsResult(N={}, k={}, eps=({},), schur_condition={})",
            self.v.qdd.len(),
            self.v.wrenches.len() / 6,
            self.v.eps.len(),
            crate::object::g(self.v.schur_condition)
        )
    }
}

/// Forward dynamics of B states ([`crate::chain::ClosedChain`]'s `forward_dynamics_batch`):
/// each field of [`DynamicsResult`] with a leading batch axis, row b the result at state b.
#[pyclass(frozen, module = "closedchain._native", name = "DynamicsBatch")]
pub struct DynamicsBatch {
    /// q̈, (B, N).
    #[pyo3(get)]
    qdd: Py<PyAny>,
    /// ε, (B, 6(k−1)).
    #[pyo3(get)]
    eps: Py<PyAny>,
    /// f, (B, k, 6): the wrenches on the object at the tool points, world axes.
    #[pyo3(get)]
    wrenches: Py<PyAny>,
    /// ΦY, (B, k, 6).
    #[pyo3(get)]
    motion_wrenches: Py<PyAny>,
    /// Ψε, (B, k, 6).
    #[pyo3(get)]
    internal_wrenches: Py<PyAny>,
    /// [a_c; α], (B, 6).
    #[pyo3(get)]
    object_acceleration: Py<PyAny>,
    /// Y, (B, 6).
    #[pyo3(get, name = "Y")]
    y: Py<PyAny>,
    /// Lower bound of cond(A D⁻¹ Aᵀ), (B,).
    #[pyo3(get)]
    schur_condition: Py<PyAny>,
    rows: usize,
}

impl DynamicsBatch {
    /// The arrays of `b` results of a chain of `n` joints, `k` arms, from the batch's flat
    /// outputs in the order qdd, eps, wrenches, motion, internal, object acceleration, Y, Schur.
    pub fn new(py: Python<'_>, b: usize, n: usize, k: usize, out: [Vec<f64>; 8]) -> PyResult<Self> {
        use crate::batch::array;
        let c = 6 * (k - 1);
        let any = |a: Bound<'_, numpy::PyArrayDyn<f64>>| a.into_any().unbind();
        let [qdd, eps, f, fm, fi, acc, y, schur] = out;
        Ok(Self {
            qdd: any(array(py, &[b, n], qdd)?),
            eps: any(array(py, &[b, c], eps)?),
            wrenches: any(array(py, &[b, k, 6], f)?),
            motion_wrenches: any(array(py, &[b, k, 6], fm)?),
            internal_wrenches: any(array(py, &[b, k, 6], fi)?),
            object_acceleration: any(array(py, &[b, 6], acc)?),
            y: any(array(py, &[b, 6], y)?),
            schur_condition: any(array(py, &[b], schur)?),
            rows: b,
        })
    }
}

#[pymethods]
impl DynamicsBatch {
    /// B, the number of states.
    fn __len__(&self) -> usize {
        self.rows
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let shape = |a: &Py<PyAny>| -> PyResult<String> { Ok(a.bind(py).getattr("shape")?.repr()?.to_string()) };
        Ok(format!("DynamicsBatch(B={}, qdd={}, wrenches={})", self.rows, shape(&self.qdd)?, shape(&self.wrenches)?))
    }
}

/// Every matrix of one state, copied out of the workspaces.
pub struct MatrixValues {
    pub l: DMatrix<f64>,
    pub l_dot: DMatrix<f64>,
    pub phi: DMatrix<f64>,
    pub phi_dot: DMatrix<f64>,
    pub psi: DMatrix<f64>,
    pub psi_dot: DMatrix<f64>,
    pub m: DMatrix<f64>,
    pub j: DMatrix<f64>,
    pub j_qdot: DVector<f64>,
    pub jdot_qdot: DVector<f64>,
    pub lambda: Matrix6<f64>,
    pub k_c: Matrix3<f64>,
    pub d: DMatrix<f64>,
    pub c: DVector<f64>,
    pub hm_qdot: DVector<f64>,
    pub hv: DVector<f64>,
    pub a: DMatrix<f64>,
    pub adot_qdot: DVector<f64>,
    pub object_pose: Se3,
    pub object_twist: Vector6<f64>,
    pub reduced: Option<ReducedValues>,
}

/// The reduced-order model's matrices (eq. 52–64).
pub struct ReducedValues {
    pub b: DMatrix<f64>,
    pub bdot_qdot: DVector<f64>,
    pub gamma: DMatrix<f64>,
    pub upsilon: DMatrix<f64>,
    pub nu: DVector<f64>,
    pub reduced_mass: DMatrix<f64>,
}

/// The matrices of the closed-chain model at one state (q, q̇), by the report's names. Shapes
/// with N = Σ N_i joints, k arms, p = N − 6(k−1) pseudovelocities. All world axes.
#[pyclass(frozen, module = "closedchain._native", name = "ChainMatrices")]
pub struct ChainMatrices {
    /// L = [L_1 … L_k], (6, 6k), eq. (7–8).
    #[pyo3(get, name = "L")]
    l: Py<PyAny>,
    /// L̇, (6, 6k).
    #[pyo3(get, name = "L_dot")]
    l_dot: Py<PyAny>,
    /// Φ, (6k, 6): the load distribution, L Φ = I.
    #[pyo3(get, name = "Phi")]
    phi: Py<PyAny>,
    /// Φ̇, (6k, 6).
    #[pyo3(get, name = "Phi_dot")]
    phi_dot: Py<PyAny>,
    /// Ψ, (6k, 6(k−1)): basis of null(L), eq. (13) or (21), times the post-multiplier.
    #[pyo3(get, name = "Psi")]
    psi: Py<PyAny>,
    /// Ψ̇, (6k, 6(k−1)).
    #[pyo3(get, name = "Psi_dot")]
    psi_dot: Py<PyAny>,
    /// M, (6(k−1), 6k): ε = M f (eq. 9), the unique M with [L; M]⁻¹ = [Φ Ψ].
    #[pyo3(get, name = "M")]
    m: Py<PyAny>,
    /// S = [L; M], (6k, 6k), eq. (10); S⁻¹ = [Φ Ψ] (eq. 11–12).
    #[pyo3(get, name = "S")]
    s: Py<PyAny>,
    /// J = blockdiag(J_1w, …, J_kw), (6k, N), eq. (36).
    #[pyo3(get, name = "J")]
    j: Py<PyAny>,
    /// J q̇, (6k,): the tool twists [v_i; ω_i].
    #[pyo3(get, name = "J_qdot")]
    j_qdot: Py<PyAny>,
    /// J̇ q̇, (6k,): the tools' classical acceleration bias.
    #[pyo3(get, name = "Jdot_qdot")]
    jdot_qdot: Py<PyAny>,
    /// Λ = blockdiag(m_c I₃, K_c), (6, 6), eq. (5).
    #[pyo3(get, name = "Lambda")]
    lambda: Py<PyAny>,
    /// K_c = R_o K_body R_oᵀ, (3, 3): the object's world-frame inertia about its CoM.
    #[pyo3(get, name = "K_c")]
    k_c: Py<PyAny>,
    /// D, (N, N), eq. (43): blockdiag(D_i) + JᵀΦΛΦᵀJ.
    #[pyo3(get, name = "D")]
    d: Py<PyAny>,
    /// C, (N,), eq. (44): the arms' C_i = RNEA(q, q̇, 0), gravity included.
    #[pyo3(get, name = "C")]
    c: Py<PyAny>,
    /// H_m q̇, (N,), eq. (45).
    #[pyo3(get, name = "Hm_qdot")]
    hm_qdot: Py<PyAny>,
    /// H_v, (N,), eq. (46).
    #[pyo3(get, name = "Hv")]
    hv: Py<PyAny>,
    /// A = ΨᵀJ, (6(k−1), N), eq. (38): A q̇ = 0.
    #[pyo3(get, name = "A")]
    a: Py<PyAny>,
    /// Ȧ q̇, (6(k−1),), eq. (47).
    #[pyo3(get, name = "Adot_qdot")]
    adot_qdot: Py<PyAny>,
    /// X_W_obj, (4, 4): the object pose (from arm 1's tool and grasp).
    #[pyo3(get)]
    object_pose: Py<PyAny>,
    /// [v_c; ω_c] = ΦᵀJq̇, (6,), eq. (36): the object twist at its CoM.
    #[pyo3(get)]
    object_twist: Py<PyAny>,
    /// B, (p, N), eq. (52): the built-in pseudovelocities (object twist, then self-motion).
    #[pyo3(get, name = "B")]
    b: Option<Py<PyAny>>,
    /// Ḃ q̇, (p,).
    #[pyo3(get, name = "Bdot_qdot")]
    bdot_qdot: Option<Py<PyAny>>,
    /// Γ, (N, p), eq. (54): spans null(A); q̇ = Γν.
    #[pyo3(get, name = "Gamma")]
    gamma: Option<Py<PyAny>>,
    /// Υ, (N, 6(k−1)), eq. (54): [A; B]⁻¹ = [Υ Γ].
    #[pyo3(get, name = "Upsilon")]
    upsilon: Option<Py<PyAny>>,
    /// ν = B q̇, (p,).
    #[pyo3(get)]
    nu: Option<Py<PyAny>>,
    /// ΓᵀDΓ, (p, p), eq. (64): the reduced-order inertia.
    #[pyo3(get)]
    reduced_mass: Option<Py<PyAny>>,
}

/// The attribute names, in declaration order (for `as_dict` and repr).
const NAMES: [&str; 27] = [
    "L",
    "L_dot",
    "Phi",
    "Phi_dot",
    "Psi",
    "Psi_dot",
    "M",
    "S",
    "J",
    "J_qdot",
    "Jdot_qdot",
    "Lambda",
    "K_c",
    "D",
    "C",
    "Hm_qdot",
    "Hv",
    "A",
    "Adot_qdot",
    "object_pose",
    "object_twist",
    "B",
    "Bdot_qdot",
    "Gamma",
    "Upsilon",
    "nu",
    "reduced_mass",
];

impl ChainMatrices {
    pub fn new(py: Python<'_>, v: MatrixValues) -> Self {
        let mat = |m: &DMatrix<f64>| read_only(to_py_matrix(py, m)).into_any().unbind();
        let vec = |x: &[f64]| read_only(to_py_vector(py, x)).into_any().unbind();
        let mut s = DMatrix::zeros(v.l.ncols(), v.l.ncols());
        s.rows_mut(0, 6).copy_from(&v.l);
        s.rows_mut(6, v.m.nrows()).copy_from(&v.m);
        let r = v.reduced.as_ref();
        Self {
            l: mat(&v.l),
            l_dot: mat(&v.l_dot),
            phi: mat(&v.phi),
            phi_dot: mat(&v.phi_dot),
            psi: mat(&v.psi),
            psi_dot: mat(&v.psi_dot),
            m: mat(&v.m),
            s: mat(&s),
            j: mat(&v.j),
            j_qdot: vec(v.j_qdot.as_slice()),
            jdot_qdot: vec(v.jdot_qdot.as_slice()),
            lambda: read_only(to_py_matrix(py, &v.lambda)).into_any().unbind(),
            k_c: read_only(to_py_matrix(py, &v.k_c)).into_any().unbind(),
            d: mat(&v.d),
            c: vec(v.c.as_slice()),
            hm_qdot: vec(v.hm_qdot.as_slice()),
            hv: vec(v.hv.as_slice()),
            a: mat(&v.a),
            adot_qdot: vec(v.adot_qdot.as_slice()),
            object_pose: read_only(to_py_pose(py, &v.object_pose)).into_any().unbind(),
            object_twist: vec(v.object_twist.as_slice()),
            b: r.map(|r| mat(&r.b)),
            bdot_qdot: r.map(|r| vec(r.bdot_qdot.as_slice())),
            gamma: r.map(|r| mat(&r.gamma)),
            upsilon: r.map(|r| mat(&r.upsilon)),
            nu: r.map(|r| vec(r.nu.as_slice())),
            reduced_mass: r.map(|r| mat(&r.reduced_mass)),
        }
    }

    fn all(&self) -> [Option<&Py<PyAny>>; 27] {
        [
            Some(&self.l),
            Some(&self.l_dot),
            Some(&self.phi),
            Some(&self.phi_dot),
            Some(&self.psi),
            Some(&self.psi_dot),
            Some(&self.m),
            Some(&self.s),
            Some(&self.j),
            Some(&self.j_qdot),
            Some(&self.jdot_qdot),
            Some(&self.lambda),
            Some(&self.k_c),
            Some(&self.d),
            Some(&self.c),
            Some(&self.hm_qdot),
            Some(&self.hv),
            Some(&self.a),
            Some(&self.adot_qdot),
            Some(&self.object_pose),
            Some(&self.object_twist),
            self.b.as_ref(),
            self.bdot_qdot.as_ref(),
            self.gamma.as_ref(),
            self.upsilon.as_ref(),
            self.nu.as_ref(),
            self.reduced_mass.as_ref(),
        ]
    }
}

#[pymethods]
impl ChainMatrices {
    /// Every matrix by name (the reduced-order ones only when they were computed).
    fn as_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, value) in NAMES.iter().zip(self.all()) {
            if let Some(v) = value {
                d.set_item(name, v.clone_ref(py))?;
            }
        }
        Ok(d)
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let mut parts = Vec::new();
        for (name, value) in NAMES.iter().zip(self.all()) {
            if let Some(v) = value {
                let a = v.bind(py).cast::<numpy::PyUntypedArray>()?;
                let shape = a.shape().iter().map(|d| d.to_string()).collect::<Vec<_>>().join("×");
                parts.push(format!("{name}: {shape}"));
            }
        }
        Ok(format!("ChainMatrices({})", parts.join(", ")))
    }
}
