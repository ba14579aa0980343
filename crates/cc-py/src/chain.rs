//! `closedchain.ClosedChain`: k ≥ 2 arms rigidly holding one object (report §2–6) — an
//! immutable [`ClosedChainModel`] with its workspaces.
//!
//! As in [`crate::arm`], every method checks and copies its arguments first, then runs the core
//! with the GIL released ([`run`]) under the workspace lock, copies the results out, and only
//! then builds numpy arrays.

use std::sync::{Mutex, MutexGuard, TryLockError};

use nalgebra::{DVector, Vector3};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyList, PyTuple};

use cc_core::Grasp;
use cc_core::arm::ik::{self, IkOptions};
use cc_core::chain::distribution::m_matrix;
use cc_core::chain::internal;
use cc_core::chain::optimal::OptimalDistribution;
use cc_core::chain::{self, ClosedChainData, ClosedChainModel, JointSpaceModel};
use cc_core::reduced::{ObjectTwist, ReducedData, reduced_after_model, reduced_mass};

use crate::arm::{Arm, ArmSource};
use crate::batch;
use crate::convert::{rigid_pose, to_py_matrix, to_py_pose, to_py_vector, to_py_wrenches, vector, vector3, wrench_set};
use crate::derivatives::{DerivativeValues, DynamicsDerivatives, linearization};
use crate::distribution::Distribution;
use crate::errors::{Error, guard, run};
use crate::object::{RigidObject, repr as object_repr};
use crate::optimal::{OptimalDistributionResult, OptimalValues, ProblemArgs, problem_of};
use crate::results::{ChainMatrices, DynamicsBatch, DynamicsResult, FdValues, MatrixValues, ReducedValues};

/// (motion, internal) wrench sets, (k, 6) each.
type WrenchPair<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

/// Every buffer the chain's algorithms write.
struct Workspace {
    data: ClosedChainData,
    red: ReducedData,
    pv: ObjectTwist,
    /// The workspace of `forward_dynamics_derivatives`, or why the distribution has none.
    fdd: Result<chain::ForwardDynamicsDerivatives, String>,
}

/// A closed chain: k ≥ 2 arms, one rigid object, one rigid grasp per arm.
///
/// q, q̇, τ are the arms' vectors concatenated in arm order (length N = Σ N_i). Calls from
/// several threads are serialised by an internal lock; the GIL is released while the core runs
/// (`forward_dynamics`, a few microseconds, keeps it unless another thread holds the lock).
#[pyclass(frozen, module = "closedchain._native", name = "ClosedChain")]
pub struct ClosedChain {
    model: ClosedChainModel,
    distribution: Distribution,
    warnings: Vec<String>,
    ws: Mutex<Workspace>,
    /// Per arm, the URDF text and options it was read with (for pickling), if known.
    sources: Vec<Option<ArmSource>>,
}

impl ClosedChain {
    fn build(
        model: ClosedChainModel,
        distribution: Distribution,
        extra: Vec<String>,
        sources: Vec<Option<ArmSource>>,
    ) -> Self {
        let mut warnings = model.warnings();
        warnings.extend(extra);
        let ws = Workspace {
            data: ClosedChainData::new(&model),
            red: ReducedData::new(&model),
            pv: ObjectTwist::new(&model),
            fdd: chain::ForwardDynamicsDerivatives::new(&model).map_err(|e| e.to_string()),
        };
        Self { model, distribution, warnings, ws: Mutex::new(ws), sources }
    }

    /// A chain over a model built by the core (e.g. a scenario's), its recipe read back from
    /// the model's distribution.
    pub(crate) fn from_model(model: ClosedChainModel, sources: Vec<Option<ArmSource>>) -> Self {
        let recipe = Distribution::from_spec(model.distribution());
        let sources = if sources.len() == model.k() { sources } else { vec![None; model.k()] };
        Self::build(model, recipe, Vec::new(), sources)
    }

    /// The immutable closed-chain description.
    pub(crate) fn model(&self) -> &ClosedChainModel {
        &self.model
    }

    /// The workspace; a poisoned lock is taken over (every algorithm overwrites what it reads).
    fn ws(&self) -> MutexGuard<'_, Workspace> {
        self.ws.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    fn joints(&self, what: &str, x: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
        vector(what, x, self.model.dof())
    }

    fn grasp_index(what: &str, i: i64) -> PyResult<usize> {
        usize::try_from(i).map_err(|_| Error::value(format!("{what}: a grasp index must be ≥ 0, got {i}")).into())
    }

    /// Runs `f` on the joint-space model at (q, 0) — the geometry at q (L, Φ, Ψ, tool points).
    fn at_configuration<T: Send>(
        &self,
        py: Python<'_>,
        q: &[f64],
        f: impl for<'a> FnOnce(JointSpaceModel<'a>) -> Result<T, Error> + Send,
    ) -> PyResult<T> {
        let zero = vec![0.0; self.model.dof()];
        Ok(run(py, || {
            let mut ws = self.ws();
            f(chain::joint_space_model(&self.model, &mut ws.data, q, &zero)?)
        })?)
    }
}

/// The tool points (world) of the arms at the state of `js`.
fn tool_points(js: JointSpaceModel<'_>) -> Vec<Vector3<f64>> {
    js.arms().iter().map(|a| a.o_m_tool.translation).collect()
}

fn squeeze_error(e: cc_core::ModelError) -> Error {
    Error::value(e.to_string())
}

/// Builds a chain; `distribution` is resolved against the object and grasps.
fn new_chain(
    arms: Vec<cc_core::ArmModel>,
    object: cc_core::RigidObject,
    grasps: Vec<Grasp>,
    gravity: Vector3<f64>,
    distribution: &Distribution,
    sources: Vec<Option<ArmSource>>,
) -> PyResult<ClosedChain> {
    let k = arms.len();
    if k < 2 {
        return Err(Error::value(format!("arms: a closed chain needs at least 2 arms, got {k}")).into());
    }
    if grasps.len() != k {
        return Err(Error::value(format!("grasps: expected one per arm ({k}), got {}", grasps.len())).into());
    }
    let resolved = distribution.resolve(&object, &grasps)?;
    let model = guard(|| Ok(ClosedChainModel::new(arms, object, grasps, gravity, resolved.spec)?))?;
    Ok(ClosedChain::build(model, resolved.recipe, resolved.warnings, sources))
}

#[pymethods]
impl ClosedChain {
    /// A closed chain of `arms` (their models are copied, gravity replaced by `gravity`)
    /// holding `obj`; grasp i (4×4, X_tool_i_obj: the object frame in arm i's tool frame) is
    /// arm i's. Raises ValueError for malformed arguments or a distribution that does not fit,
    /// ModelError for a chain the core rejects (e.g. an arm with fewer than 6 joints).
    #[new]
    #[pyo3(signature = (arms, obj, grasps, gravity=None, distribution=None))]
    fn new(
        arms: &Bound<'_, PyAny>,
        obj: PyRef<'_, RigidObject>,
        grasps: &Bound<'_, PyAny>,
        gravity: Option<&Bound<'_, PyAny>>,
        distribution: Option<PyRef<'_, Distribution>>,
    ) -> PyResult<Self> {
        let mut models = Vec::new();
        let mut sources = Vec::new();
        for (i, a) in arms.try_iter()?.enumerate() {
            let a = a?;
            let arm = a.cast::<Arm>().map_err(|_| {
                PyTypeError::new_err(format!(
                    "arms[{i}]: expected a closedchain.Arm, got {}",
                    a.get_type().name().map_or_else(|_| "?".to_string(), |n| format!("'{n}'"))
                ))
            })?;
            models.push(arm.get().model().clone());
            sources.push(arm.get().source().cloned());
        }
        let mut gs = Vec::new();
        for (i, x) in grasps.try_iter()?.enumerate() {
            let what = format!("grasps[{i}]");
            let pose = rigid_pose(&what, &x?)?;
            gs.push(Grasp::new(pose).map_err(|e| Error::value(format!("{what}: {e}")))?);
        }
        let gravity = match gravity {
            Some(g) => vector3("gravity", g)?,
            None => cc_core::arm::model::DEFAULT_GRAVITY,
        };
        let default;
        let distribution = match &distribution {
            Some(d) => &**d,
            None => {
                default = Distribution::default_example3();
                &default
            }
        };
        new_chain(models, obj.object.clone(), gs, gravity, distribution, sources)
    }

    /// The same chain with another load distribution.
    fn with_distribution(&self, distribution: PyRef<'_, Distribution>) -> PyResult<Self> {
        let m = &self.model;
        let sources = self.sources.clone();
        new_chain(m.arms().to_vec(), m.object().clone(), m.grasps().to_vec(), *m.gravity(), &distribution, sources)
    }

    /// Number of arms k.
    #[getter]
    fn k(&self) -> usize {
        self.model.k()
    }

    /// Total joints N = Σ N_i (the report's N₁₂ for k = 2).
    #[getter]
    fn dof(&self) -> usize {
        self.model.dof()
    }

    /// Number of rigid-grasp constraints = length of ε: 6(k−1).
    #[getter]
    fn constraint_dim(&self) -> usize {
        self.model.constraint_dim()
    }

    /// Index of each arm's first joint in q, (k,) as a list.
    #[getter]
    fn offsets(&self) -> Vec<usize> {
        (0..self.model.k()).map(|i| self.model.offset(i)).collect()
    }

    /// The arms (copies, with the chain's gravity).
    #[getter]
    fn arms<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let arms = self
            .model
            .arms()
            .iter()
            .zip(&self.sources)
            .map(|(m, s)| Bound::new(py, Arm::new(m.clone(), s.clone())))
            .collect::<PyResult<Vec<_>>>()?;
        PyList::new(py, arms)
    }

    /// The held object.
    #[getter]
    fn object(&self) -> RigidObject {
        RigidObject { object: self.model.object().clone() }
    }

    /// The grasps X_tool_i_obj, (4, 4) each.
    #[getter]
    fn grasps<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        PyList::new(py, self.model.grasps().iter().map(|g| to_py_pose(py, &g.x_tool_object)))
    }

    /// Gravity, (3,), m/s², world axes.
    #[getter]
    fn gravity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_py_vector(py, self.model.gravity().as_slice())
    }

    /// The load distribution, resolved for this chain (non-squeezing shares filled in).
    #[getter]
    fn distribution(&self) -> Distribution {
        self.distribution.clone()
    }

    /// Warnings about the model: Moore–Penrose with the CoM off the grasp centroid (it squeezes
    /// and depends on the length unit); non-squeezing shares that cannot reach the lever rule.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.warnings.clone()
    }

    /// Forward dynamics (eq. 48, solved by eq. 49–50 through D's Cholesky factor and the
    /// Schur complement A D⁻¹ Aᵀ) at (q, q̇) under joint torques τ, each (N,). q̇ should satisfy
    /// A q̇ = 0 (see `consistent_velocity`). Raises DynamicsError at a singular state.
    fn forward_dynamics(
        &self,
        py: Python<'_>,
        q: &Bound<'_, PyAny>,
        qd: &Bound<'_, PyAny>,
        tau: &Bound<'_, PyAny>,
    ) -> PyResult<DynamicsResult> {
        let (q, qd, tau) = (self.joints("q", q)?, self.joints("qd", qd)?, self.joints("tau", tau)?);
        let fd =
            |ws: &mut Workspace| Ok(FdValues::of(chain::forward_dynamics(&self.model, &mut ws.data, &q, &qd, &tau)?));
        // A few microseconds: with the workspace free, the GIL is kept (releasing and taking it
        // back costs about as much as the call); only a caller that would wait for another
        // thread's call on this chain releases it.
        let v = match self.ws.try_lock() {
            Ok(mut ws) => guard(|| fd(&mut ws))?,
            Err(TryLockError::Poisoned(p)) => guard(|| fd(&mut p.into_inner()))?,
            Err(TryLockError::WouldBlock) => run(py, || fd(&mut self.ws()))?,
        };
        Ok(DynamicsResult::new(py, v))
    }

    /// Forward dynamics of B states at once: row b of q, qd, tau, each (B, N), is one state;
    /// the result holds each field of `forward_dynamics` with a leading axis of B, bit for bit
    /// a loop of `forward_dynamics` calls. The GIL is released and the rows are spread over
    /// `workers` threads (None: one per core). A state with no answer raises its
    /// `DynamicsError` prefixed with its row (`row 17: …`).
    #[pyo3(signature = (q, qd, tau, *, workers=None))]
    fn forward_dynamics_batch(
        &self,
        py: Python<'_>,
        q: &Bound<'_, PyAny>,
        qd: &Bound<'_, PyAny>,
        tau: &Bound<'_, PyAny>,
        workers: Option<usize>,
    ) -> PyResult<DynamicsBatch> {
        let (model, n) = (&self.model, self.model.dof());
        let args = [("q", q), ("qd", qd), ("tau", tau)];
        let k = model.k();
        let widths = [n, 6 * (k - 1), 6 * k, 6 * k, 6 * k, 6, 6, 1];
        let (b, out) = batch::map_rows(
            py,
            args,
            n,
            widths,
            workers,
            || ClosedChainData::new(model),
            |d, [q, qd, tau], o| {
                let r = chain::forward_dynamics(model, d, q, qd, tau)?;
                let [qdd, eps, f, fm, fi, a, y, schur] = o;
                qdd.copy_from_slice(r.qdd().as_slice());
                eps.copy_from_slice(r.eps().as_slice());
                f.copy_from_slice(r.wrenches().as_slice());
                fm.copy_from_slice(r.motion_wrenches().as_slice());
                fi.copy_from_slice(r.internal_wrenches().as_slice());
                a.copy_from_slice(r.object_acceleration().as_slice());
                y.copy_from_slice(r.y().as_slice());
                schur[0] = r.schur_condition_estimate();
                Ok::<_, Error>(())
            },
        )?;
        DynamicsBatch::new(py, b, n, k, out)
    }

    /// Forward dynamics (eq. 48) and its analytic derivatives with respect to q, q̇ and τ:
    /// a `DynamicsDerivatives` with `qdd`, `dqdd_dq`, `dqdd_dqd`, `dqdd_dtau` (N, N), `eps`,
    /// `deps_*` (6(k−1), N), `wrenches` (k, 6), `dwrenches_*` (6k, N). Load-share
    /// Examples 1–3 and the β family (any Ψ, any post-multiplier); ValueError for the
    /// weighted (non-squeezing) distribution.
    fn forward_dynamics_derivatives(
        &self,
        py: Python<'_>,
        q: &Bound<'_, PyAny>,
        qd: &Bound<'_, PyAny>,
        tau: &Bound<'_, PyAny>,
    ) -> PyResult<DynamicsDerivatives> {
        let (q, qd, tau) = (self.joints("q", q)?, self.joints("qd", qd)?, self.joints("tau", tau)?);
        let v = run(py, || {
            let mut guard = self.ws();
            let Workspace { data, fdd, .. } = &mut *guard;
            let fdd = fdd.as_mut().map_err(|e| Error::value(e.clone()))?;
            chain::forward_dynamics_derivatives(&self.model, data, fdd, &q, &qd, &tau)?;
            Ok(DerivativeValues::of(fdd))
        })?;
        Ok(DynamicsDerivatives::new(py, v))
    }

    /// The linearisation of eq. (48) at (q, q̇, τ) for the state x = [q; q̇]:
    /// `(A, B)` with δẋ = A δx + B δτ, A = [[0, I], [∂q̈/∂q, ∂q̈/∂q̇]] (2N, 2N),
    /// B = [[0], [∂q̈/∂τ]] (2N, N).
    #[allow(clippy::type_complexity)]
    fn linearize<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>)> {
        let (q, qd, tau) = (self.joints("q", q)?, self.joints("qd", qd)?, self.joints("tau", tau)?);
        let (a, b) = run(py, || {
            let mut guard = self.ws();
            let Workspace { data, fdd, .. } = &mut *guard;
            let fdd = fdd.as_mut().map_err(|e| Error::value(e.clone()))?;
            chain::forward_dynamics_derivatives(&self.model, data, fdd, &q, &qd, &tau)?;
            Ok(linearization(fdd))
        })?;
        Ok((to_py_matrix(py, &a), to_py_matrix(py, &b)))
    }

    /// The optimal load distribution (issue 14) at (q, q̇) with joint accelerations q̈
    /// consistent with the grasps: ε (f = ΦY + Ψε, eq. 14) minimising `cost` ("torque",
    /// "wrench" or "internal") under |τ_j| ≤ torque_limits (None, "urdf" or N limits), rigid
    /// bounds (max_force, max_moment) or per-grasp point contacts with exact friction cones,
    /// and optional ε bounds. See `OptimalDistributionResult`.
    #[pyo3(signature = (q, qd, qdd, *, cost="torque", torque_weights=None, torque_limits=None, contacts=None,
        wrench_length=0.1, eps_ref=None, eps_lower=None, eps_upper=None, max_force=None, max_moment=None))]
    #[allow(clippy::too_many_arguments)]
    fn optimal_distribution(
        &self,
        py: Python<'_>,
        q: &Bound<'_, PyAny>,
        qd: &Bound<'_, PyAny>,
        qdd: &Bound<'_, PyAny>,
        cost: &str,
        torque_weights: Option<&Bound<'_, PyAny>>,
        torque_limits: Option<&Bound<'_, PyAny>>,
        contacts: Option<&Bound<'_, PyAny>>,
        wrench_length: f64,
        eps_ref: Option<&Bound<'_, PyAny>>,
        eps_lower: Option<&Bound<'_, PyAny>>,
        eps_upper: Option<&Bound<'_, PyAny>>,
        max_force: Option<f64>,
        max_moment: Option<f64>,
    ) -> PyResult<OptimalDistributionResult> {
        let (q, qd, qdd) = (self.joints("q", q)?, self.joints("qd", qd)?, self.joints("qdd", qdd)?);
        let args = ProblemArgs {
            cost,
            torque_weights,
            torque_limits,
            contacts,
            wrench_length,
            eps_ref,
            eps_lower,
            eps_upper,
            max_force,
            max_moment,
        };
        let problem = problem_of(&self.model, &args)?;
        let v = run(py, || {
            let mut solver = OptimalDistribution::new(&self.model, problem)?;
            let r = solver.solve(&self.model, &q, &qd, &qdd)?;
            Ok(OptimalValues::of(r))
        })?;
        Ok(OptimalDistributionResult::new(py, v))
    }

    /// Every matrix of the joint-space model (eq. 7–47) at (q, q̇) and, with `reduced`, of the
    /// reduced-order model (eq. 52–64) with the built-in pseudovelocities (ν = [object twist;
    /// self-motion N_iᵀq̇_i], N_i picked afresh at this state). Raises DynamicsError when the
    /// reduced model is singular (an arm at a kinematic singularity); pass reduced=False then.
    #[pyo3(signature = (q, qd, *, reduced=true))]
    fn matrices(
        &self,
        py: Python<'_>,
        q: &Bound<'_, PyAny>,
        qd: &Bound<'_, PyAny>,
        reduced: bool,
    ) -> PyResult<ChainMatrices> {
        let (q, qd) = (self.joints("q", q)?, self.joints("qd", qd)?);
        let v = run(py, || {
            let mut guard = self.ws();
            let Workspace { data: d, red, pv, .. } = &mut *guard;
            chain::joint_space_model(&self.model, d, &q, &qd)?;
            let r = if reduced {
                pv.reset();
                reduced_after_model(&self.model, d, pv, red, &qd)?;
                Some(ReducedValues {
                    b: red.b.clone(),
                    bdot_qdot: red.bdot_qdot.clone(),
                    gamma: red.gamma.clone(),
                    upsilon: red.upsilon.clone(),
                    nu: red.nu.clone(),
                    reduced_mass: reduced_mass(
                        d.joint_space().ok_or_else(|| Error::value("the joint-space model is not current (a bug)"))?,
                        red,
                    ),
                })
            } else {
                None
            };
            // The reduced model reads the workspace without changing it: the joint-space model
            // is still that of (q, q̇).
            let js = d.joint_space().ok_or_else(|| Error::value("the joint-space model is not current (a bug)"))?;
            let dist = js.distribution();
            Ok(MatrixValues {
                l: dist.l.clone(),
                l_dot: dist.l_dot.clone(),
                phi: dist.phi.clone(),
                phi_dot: dist.phi_dot.clone(),
                psi: dist.psi.clone(),
                psi_dot: dist.psi_dot.clone(),
                m: m_matrix(dist),
                j: js.j().clone(),
                j_qdot: js.j_qdot().clone(),
                jdot_qdot: js.jdot_qdot().clone(),
                lambda: *js.lambda(),
                k_c: *js.k_c(),
                d: js.d().clone(),
                c: js.c().clone(),
                hm_qdot: js.hm_qdot().clone(),
                hv: js.hv().clone(),
                a: js.a().clone(),
                adot_qdot: js.adot_qdot().clone(),
                object_pose: *js.object_pose(),
                object_twist: *js.object_twist(),
                reduced: r,
            })
        })?;
        Ok(ChainMatrices::new(py, v))
    }

    /// Δ = I − Aᵀ(AD⁻¹Aᵀ)⁻¹AD⁻¹ (eq. 51), (N, N): idempotent, rank N − 6(k−1). It depends on q
    /// only; `qd` is accepted for symmetry with `matrices` and ignored.
    #[pyo3(signature = (q, qd=None))]
    fn delta<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.joints("q", q)?;
        if let Some(qd) = qd {
            self.joints("qd", qd)?;
        }
        let zero = vec![0.0; self.model.dof()];
        let delta = run(py, || {
            let mut ws = self.ws();
            Ok(chain::analysis_forms(&self.model, &mut ws.data, &q, &zero, &zero)?.delta)
        })?;
        Ok(to_py_matrix(py, &delta))
    }

    /// Joint positions q (N,) that put every tool at its grasp for the object pose
    /// `object_pose` (4×4, X_W_obj), to 1e-12 (m, rad), by damped least squares: each arm from
    /// its part of `q0` when given, then from `restarts` seeded random guesses inside the joint
    /// limits, keeping the one farthest from limits and singularities. Raises ModelError naming
    /// the arm and the residual when a grasp pose is unreachable.
    #[pyo3(signature = (object_pose, q0=None, restarts=20))]
    fn assemble<'py>(
        &self,
        py: Python<'py>,
        object_pose: &Bound<'py, PyAny>,
        q0: Option<&Bound<'py, PyAny>>,
        restarts: i64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let x = rigid_pose("object_pose", object_pose)?;
        let q0 = q0.map(|q| self.joints("q0", q)).transpose()?;
        let restarts =
            usize::try_from(restarts).map_err(|_| Error::value(format!("restarts: must be ≥ 0, got {restarts}")))?;
        let q = run(py, || Ok(ik::assemble(&self.model, &x, q0.as_deref(), restarts, &IkOptions::default())?))?;
        Ok(to_py_vector(py, &q))
    }

    /// The joint rates closest to `qd0` (Euclidean) that keep the grasps rigid: the orthogonal
    /// projection (I − A⁺A) qd0 onto null(A) (eq. 38) at q, (N,).
    fn consistent_velocity<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd0: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, v0) = (self.joints("q", q)?, self.joints("qd0", qd0)?);
        let v = run(py, || {
            let mut ws = self.ws();
            Ok(chain::consistent_velocity(&self.model, &mut ws.data, &q, &v0)?)
        })?;
        Ok(to_py_vector(py, v.as_slice()))
    }

    /// Splits a wrench set (k, 6) — f_ci on the object at tool i, world axes — by the chain's
    /// distribution at q: motion = Φ L f, internal = f − motion = Ψ M f (eq. 12, 14). Returns
    /// (motion, internal), each (k, 6).
    fn split<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        wrenches: &Bound<'py, PyAny>,
    ) -> PyResult<WrenchPair<'py>> {
        let q = self.joints("q", q)?;
        let f = wrench_set("wrenches", wrenches, self.model.k())?;
        let (motion, internal) = self.at_configuration(py, &q, |d| {
            let (mut m, mut i) = (DVector::zeros(f.len()), DVector::zeros(f.len()));
            internal::split_by_distribution(&d.distribution().phi, &d.distribution().l, &f, &mut m, &mut i);
            Ok((m, i))
        })?;
        Ok((to_py_wrenches(py, motion.as_slice()), to_py_wrenches(py, internal.as_slice())))
    }

    /// The internal part of a wrench set (k, 6) independent of the distribution: its orthogonal
    /// projection (I − L⁺L) f onto null(L) at q, (k, 6).
    fn null_space_projection<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        wrenches: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.joints("q", q)?;
        let f = wrench_set("wrenches", wrenches, self.model.k())?;
        let p = self.at_configuration(py, &q, |d| Ok(internal::null_space_projection(&d.distribution().l, &f)))?;
        Ok(to_py_wrenches(py, p.as_slice()))
    }

    /// The wrench set (k, 6) of a squeeze of `s` newtons between grasps i and j at q: f_ci = s·u,
    /// f_cj = −s·u with u the unit vector from tool point i to tool point j, no moments, zero
    /// elsewhere. It lies in null(L). Negative s is tension.
    #[pyo3(signature = (q, s, i=0, j=1))]
    fn squeeze_wrenches<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        s: f64,
        i: i64,
        j: i64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.joints("q", q)?;
        let s = crate::convert::scalar("s", s)?;
        let (i, j) = (Self::grasp_index("i", i)?, Self::grasp_index("j", j)?);
        let f = self.at_configuration(py, &q, |d| {
            internal::squeeze_wrenches(&tool_points(d), i, j, s).map_err(squeeze_error)
        })?;
        Ok(to_py_wrenches(py, f.as_slice()))
    }

    /// The squeeze (N; positive pushes tools i and j together) in a wrench set (k, 6) at q:
    /// s = ½ (f_ci − f_cj)·u, the least-squares coefficient on the unit squeeze.
    #[pyo3(signature = (q, wrenches, i=0, j=1))]
    fn squeeze_of(
        &self,
        py: Python<'_>,
        q: &Bound<'_, PyAny>,
        wrenches: &Bound<'_, PyAny>,
        i: i64,
        j: i64,
    ) -> PyResult<f64> {
        let q = self.joints("q", q)?;
        let f = wrench_set("wrenches", wrenches, self.model.k())?;
        let (i, j) = (Self::grasp_index("i", i)?, Self::grasp_index("j", j)?);
        self.at_configuration(py, &q, |d| internal::squeeze_of(&tool_points(d), &f, i, j).map_err(squeeze_error))
    }

    /// Pickles as its parts: `ClosedChain(arms, obj, grasps, gravity, distribution)` (the
    /// arms as their URDF text and options; a scenario's chains too, their arms read back from
    /// its `[[arms]]`). One with an arm whose URDF text is unknown raises TypeError.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let c = slf.get();
        if c.sources.iter().any(Option::is_none) {
            return Err(PyTypeError::new_err(
                "cannot pickle this ClosedChain: the URDF text of an arm is not known here (pickle the \
                 Scenario instead)",
            ));
        }
        let args = (c.arms(py)?, c.object(), c.grasps(py)?, c.gravity(py), c.distribution()).into_pyobject(py)?;
        Ok((slf.get_type().into_any(), args))
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let arms = self
            .model
            .arms()
            .iter()
            .map(|a| {
                let name = pyo3::types::PyString::new(py, a.name()).repr()?.to_string();
                Ok(format!("Arm(name={name}, dof={})", a.dof()))
            })
            .collect::<PyResult<Vec<_>>>()?;
        Ok(format!(
            "ClosedChain(k={}, dof={}, arms=[{}], object={}, distribution={})",
            self.model.k(),
            self.model.dof(),
            arms.join(", "),
            object_repr(self.model.object()),
            self.distribution.repr()
        ))
    }
}
