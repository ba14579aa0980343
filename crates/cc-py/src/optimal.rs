//! The optimal load distribution (issue 14): `closedchain.Contact`, the arguments of
//! `ClosedChain.optimal_distribution` turned into a core [`OptimalProblem`], and its result
//! `OptimalDistributionResult`.

use nalgebra::{DVector, Vector3, Vector6};
use numpy::IntoPyArray;
use numpy::PyArray2;
use numpy::ndarray::Array2;
use pyo3::prelude::*;
use pyo3::types::PyList;

use cc_core::chain::ClosedChainModel;
use cc_core::chain::optimal::{self as opt, Constraint, Cost, GraspModel, OptimalError, OptimalProblem, OptimalResult};

use crate::convert::{read_only, scalar, to_py_vector, to_py_wrenches, vector, vector3};
use crate::errors::Error;

impl From<OptimalError> for Error {
    fn from(e: OptimalError) -> Self {
        match e {
            OptimalError::Input(e) => Self::from(e),
            OptimalError::Problem { .. } => Self::value(e.to_string()),
            OptimalError::Solver { .. } => Self::Numerical(e.to_string()),
        }
    }
}

/// A point contact of a grasp with Coulomb friction: `point` and unit `normal` (the direction
/// of the push on the object) in the tool frame, friction coefficient `mu`, and bounds on the
/// normal force (N). The force lies in the exact cone ‖f − (n·f)n‖ ≤ μ n·f.
#[pyclass(frozen, module = "closedchain._native", name = "Contact")]
#[derive(Clone)]
pub struct Contact {
    pub(crate) inner: opt::Contact,
}

#[pymethods]
impl Contact {
    #[new]
    #[pyo3(signature = (point, normal, mu, min_normal=0.0, max_normal=None))]
    fn new(
        point: &Bound<'_, PyAny>,
        normal: &Bound<'_, PyAny>,
        mu: f64,
        min_normal: f64,
        max_normal: Option<f64>,
    ) -> PyResult<Self> {
        let point = vector3("point", point)?;
        let normal = vector3("normal", normal)?;
        let norm = normal.norm();
        if !((norm - 1.0).abs() <= 1e-6) {
            return Err(Error::value(format!("normal: has length {norm}; must be a unit vector")).into());
        }
        let mu = scalar("mu", mu)?;
        if mu < 0.0 {
            return Err(Error::value(format!("mu: is {mu}; must be ≥ 0")).into());
        }
        let min_normal = scalar("min_normal", min_normal)?;
        if min_normal < 0.0 {
            return Err(Error::value(format!("min_normal: is {min_normal}; must be ≥ 0")).into());
        }
        let max_normal = max_normal.unwrap_or(f64::INFINITY);
        if !(max_normal >= min_normal) {
            return Err(
                Error::value(format!("max_normal: is {max_normal}; must be ≥ min_normal ({min_normal})")).into()
            );
        }
        Ok(Self { inner: opt::Contact { point, normal, mu, min_normal, max_normal } })
    }

    /// Contact point, tool frame (3,).
    #[getter]
    fn point<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        read_only(to_py_vector(py, self.inner.point.as_slice()))
    }
    /// Unit push direction, tool frame (3,).
    #[getter]
    fn normal<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        read_only(to_py_vector(py, self.inner.normal.as_slice()))
    }
    /// Friction coefficient μ.
    #[getter]
    fn mu(&self) -> f64 {
        self.inner.mu
    }
    /// Smallest normal force (N).
    #[getter]
    fn min_normal(&self) -> f64 {
        self.inner.min_normal
    }
    /// Largest normal force (N), or None.
    #[getter]
    fn max_normal(&self) -> Option<f64> {
        self.inner.max_normal.is_finite().then_some(self.inner.max_normal)
    }

    fn __repr__(&self) -> String {
        let c = &self.inner;
        let max = if c.max_normal.is_finite() { format!("{}", c.max_normal) } else { "None".into() };
        format!(
            "Contact(point={:?}, normal={:?}, mu={}, min_normal={}, max_normal={max})",
            c.point.as_slice(),
            c.normal.as_slice(),
            c.mu,
            c.min_normal
        )
    }
}

/// The keyword arguments of `ClosedChain.optimal_distribution`, checked and converted.
pub(crate) struct ProblemArgs<'a, 'py> {
    pub cost: &'a str,
    pub torque_weights: Option<&'a Bound<'py, PyAny>>,
    pub torque_limits: Option<&'a Bound<'py, PyAny>>,
    pub contacts: Option<&'a Bound<'py, PyAny>>,
    pub wrench_length: f64,
    pub eps_ref: Option<&'a Bound<'py, PyAny>>,
    pub eps_lower: Option<&'a Bound<'py, PyAny>>,
    pub eps_upper: Option<&'a Bound<'py, PyAny>>,
    pub max_force: Option<f64>,
    pub max_moment: Option<f64>,
}

/// The core problem from the Python arguments (lengths checked here; signs, unit normals and
/// the rest by [`OptimalProblem::validate`]).
pub(crate) fn problem_of(model: &ClosedChainModel, a: &ProblemArgs<'_, '_>) -> PyResult<OptimalProblem> {
    let (n, c, k) = (model.dof(), model.constraint_dim(), model.k());
    let mut p = OptimalProblem::new(model);
    p.cost = match a.cost {
        "torque" => Cost::Torque { weights: a.torque_weights.map(|w| vector("torque_weights", w, n)).transpose()? },
        "wrench" => Cost::Wrench { length: a.wrench_length },
        "internal" => Cost::Internal {
            eps_ref: match a.eps_ref {
                Some(e) => vector("eps_ref", e, c)?,
                None => vec![0.0; c],
            },
        },
        other => {
            return Err(
                Error::value(format!("cost: expected \"torque\", \"wrench\" or \"internal\", got {other:?}")).into()
            );
        }
    };
    if a.cost != "torque" && a.torque_weights.is_some() {
        return Err(Error::value("torque_weights: only for cost=\"torque\"").into());
    }
    p.torque_limits = match a.torque_limits {
        None => None,
        Some(t) if t.extract::<String>().is_ok() => {
            let s: String = t.extract()?;
            if s != "urdf" {
                return Err(
                    Error::value(format!("torque_limits: expected None, \"urdf\" or {n} limits, got {s:?}")).into()
                );
            }
            Some(OptimalProblem::urdf_torque_limits(model))
        }
        Some(t) => Some(vector_allowing_inf("torque_limits", t, n)?),
    };
    let (max_force, max_moment) = (a.max_force.unwrap_or(f64::INFINITY), a.max_moment.unwrap_or(f64::INFINITY));
    p.grasps = vec![GraspModel::Rigid { max_force, max_moment }; k];
    if let Some(cs) = a.contacts {
        let list =
            cs.cast::<PyList>().map_err(|_| Error::value("contacts: expected None or a list (one entry per grasp)"))?;
        if list.len() != k {
            return Err(
                Error::value(format!("contacts: expected one entry per grasp ({k}), got {}", list.len())).into()
            );
        }
        for (i, g) in list.iter().enumerate() {
            if g.is_none() {
                continue;
            }
            let items = g
                .cast::<PyList>()
                .map_err(|_| Error::value(format!("contacts[{i}]: expected None (rigid) or a list of Contact")))?;
            let mut out = Vec::with_capacity(items.len());
            for (j, item) in items.iter().enumerate() {
                let ct = item
                    .extract::<PyRef<'_, Contact>>()
                    .map_err(|_| Error::value(format!("contacts[{i}][{j}]: expected a closedchain.Contact")))?;
                out.push(ct.inner.clone());
            }
            p.grasps[i] = GraspModel::Contacts(out);
        }
    }
    p.eps_lower = a.eps_lower.map(|e| vector_allowing_inf("eps_lower", e, c)).transpose()?;
    p.eps_upper = a.eps_upper.map(|e| vector_allowing_inf("eps_upper", e, c)).transpose()?;
    Ok(p)
}

/// A float vector of length `n` whose entries may be ±inf (no bound) but not NaN.
fn vector_allowing_inf(what: &str, x: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<f64>> {
    let v: Vec<f64> = x.extract().map_err(|_| Error::value(format!("{what}: expected a sequence of {n} floats")))?;
    if v.len() != n {
        return Err(Error::value(format!("{what}: expected length {n}, got {}", v.len())).into());
    }
    if let Some(i) = v.iter().position(|x| x.is_nan()) {
        return Err(Error::value(format!("{what}[{i}] is NaN")).into());
    }
    Ok(v)
}

/// The plain values of one solve, copied out with the GIL released.
pub(crate) struct OptimalValues {
    result: OptimalResult,
}

impl OptimalValues {
    pub(crate) fn of(r: &OptimalResult) -> Self {
        Self { result: r.clone() }
    }
}

/// The optimal load distribution at one state (issue 14). Frozen; the arrays are read-only.
#[pyclass(frozen, module = "closedchain._native", name = "OptimalDistributionResult")]
pub struct OptimalDistributionResult {
    /// "optimal", or "infeasible" (then the least-violating answer: the smallest sum of
    /// violations, N and N·m, and among those the smallest cost).
    #[pyo3(get)]
    status: String,
    /// f, (k, 6): row i is f_ci = [f; n] on the object at tool point i, world axes (eq. 14).
    #[pyo3(get)]
    wrenches: Py<PyAny>,
    /// ε, (6(k−1),) of the chain's distribution (f = ΦY + Ψε).
    #[pyo3(get)]
    eps: Py<PyAny>,
    /// τ = blockdiag(D_i) q̈ + C + Jᵀ f, (N,).
    #[pyo3(get)]
    tau: Py<PyAny>,
    /// Y, (6,): the net wrench on the object at its CoM (eq. 5).
    #[pyo3(get, name = "Y")]
    y: Py<PyAny>,
    /// Per grasp, its contact forces on the object, (n_i, 3), world axes ((0, 3) if rigid).
    #[pyo3(get)]
    contact_forces: Vec<Py<PyAny>>,
    /// The constraints that hold with equality (and, when infeasible, those violated), e.g.
    /// "torque_upper(joint=3)", "friction(grasp=0, contact=2)", "eps_lower(index=5)".
    #[pyo3(get)]
    active_constraints: Vec<String>,
    /// The cost at the answer.
    #[pyo3(get)]
    cost: f64,
    /// Sum of the violations (0 when optimal).
    #[pyo3(get)]
    violation: f64,
    /// Interior-point iterations (all phases).
    #[pyo3(get)]
    iterations: u32,
    /// Wall time of the core's solve, seconds.
    #[pyo3(get)]
    solve_time: f64,
}

impl OptimalDistributionResult {
    pub(crate) fn new(py: Python<'_>, v: OptimalValues) -> Self {
        let r = v.result;
        let vec = |x: &DVector<f64>| read_only(to_py_vector(py, x.as_slice())).into_any().unbind();
        let forces = |f: &[Vector3<f64>]| -> Py<PyAny> {
            let a: Bound<'_, PyArray2<f64>> = Array2::from_shape_fn((f.len(), 3), |(i, j)| f[i][j]).into_pyarray(py);
            read_only(a).into_any().unbind()
        };
        let y: Vector6<f64> = r.y;
        Self {
            status: r.status.as_str().to_string(),
            wrenches: read_only(to_py_wrenches(py, r.wrenches.as_slice())).into_any().unbind(),
            eps: vec(&r.eps),
            tau: vec(&r.tau),
            y: read_only(to_py_vector(py, y.as_slice())).into_any().unbind(),
            contact_forces: r.contact_forces.iter().map(|f| forces(f)).collect(),
            active_constraints: r.active.iter().map(constraint_name).collect(),
            cost: r.cost,
            violation: r.violation,
            iterations: r.iterations,
            solve_time: r.solve_time,
        }
    }
}

#[pymethods]
impl OptimalDistributionResult {
    fn __repr__(&self) -> String {
        format!(
            "OptimalDistributionResult(status={:?}, cost={:.6e}, violation={:.3e}, iterations={}, active={})",
            self.status,
            self.cost,
            self.violation,
            self.iterations,
            self.active_constraints.len()
        )
    }
}

/// A constraint as a short string.
fn constraint_name(c: &Constraint) -> String {
    match *c {
        Constraint::ContactBalance { grasp } => format!("contact_balance(grasp={grasp})"),
        Constraint::TorqueUpper { joint } => format!("torque_upper(joint={joint})"),
        Constraint::TorqueLower { joint } => format!("torque_lower(joint={joint})"),
        Constraint::MinNormal { grasp, contact } => format!("min_normal(grasp={grasp}, contact={contact})"),
        Constraint::MaxNormal { grasp, contact } => format!("max_normal(grasp={grasp}, contact={contact})"),
        Constraint::EpsUpper { index } => format!("eps_upper(index={index})"),
        Constraint::EpsLower { index } => format!("eps_lower(index={index})"),
        Constraint::Friction { grasp, contact } => format!("friction(grasp={grasp}, contact={contact})"),
        Constraint::MaxForce { grasp } => format!("max_force(grasp={grasp})"),
        Constraint::MaxMoment { grasp } => format!("max_moment(grasp={grasp})"),
    }
}
