//! `closedchain.Arm`: one serial arm — an immutable [`ArmModel`] and its [`ArmData`] workspace.
//!
//! Every method converts and checks its arguments first (see [`crate::convert`]), then locks the
//! workspace, runs one core algorithm and copies the result out, and only then builds numpy
//! arrays. No Python code runs while the lock is held, so the lock can never be re-entered
//! from the same thread (e.g. by a `__del__` during an allocation) and never deadlocks.

use std::path::PathBuf;
use std::sync::{Mutex, MutexGuard};

use nalgebra::{DMatrix, Matrix6xX, Vector6};
use numpy::{PyArray1, PyArray2, PyArrayDyn};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};

use cc_core::arm::rnea_derivatives::{
    RneaDerivatives, ToolMotionDerivatives, rnea_derivatives, tool_motion_derivatives_after_velocities,
};
use cc_core::arm::{crba, energy, jacobian, kinematics, rnea};
use cc_core::{ArmData, ArmModel, InertiaPolicy, Se3, UrdfOptions};

use crate::batch;
use crate::convert::{rigid_pose, to_py_matrix, to_py_pose, to_py_vector, vector, vector6};
use crate::errors::{Error, guard, run};

/// One serial arm from a URDF: base link → tip (tool) link, N movable joints.
///
/// Conventions: SI units; 6-vectors linear first (twist [v; ω], wrench [f; n]); world axes;
/// Jacobians at the tool point. A method may be called from one thread at a time per Arm
/// (calls from several threads are serialised by an internal lock).
#[pyclass(frozen, module = "closedchain._native", name = "Arm")]
pub struct Arm {
    model: ArmModel,
    data: Mutex<ArmData>,
    /// The workspace of `rnea_derivatives` (issue 15), sized once.
    deriv: Mutex<RneaDerivatives>,
    /// The URDF document and options it was read with, for pickling; None for an arm the core
    /// built (e.g. one of a scenario's chain).
    source: Option<ArmSource>,
}

/// What an [`Arm`] pickles as: the URDF text, the tip and the reading options (base pose and
/// gravity are read back from the model).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ArmSource {
    xml: String,
    tip_link: String,
    base_link: Option<String>,
    locked_joints: Vec<(String, f64)>,
    inertia: InertiaPolicy,
}

impl Arm {
    /// A per-configuration call over the rows of q (B, N): `f` gives each row's matrix of
    /// `shape` in row-major order; the rows are stacked to (B, shape…). See [`batch`].
    fn configuration_batch<'py, F>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        workers: Option<usize>,
        shape: [usize; 2],
        f: F,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>>
    where
        F: Fn(&ArmModel, &mut ArmData, &[f64], &mut [f64]) -> Result<(), Error> + Sync + Send,
    {
        let model = &self.model;
        let (b, [out]) = batch::map_rows(
            py,
            [("q", q)],
            model.dof(),
            [shape[0] * shape[1]],
            workers,
            || ArmData::new(model),
            |d, [q], [out]| f(model, d, q, out),
        )?;
        batch::array(py, &[b, shape[0], shape[1]], out)
    }

    /// An Arm over `model`, with a fresh workspace.
    pub(crate) fn new(model: ArmModel, source: Option<ArmSource>) -> Self {
        let data = Mutex::new(ArmData::new(&model));
        let deriv = Mutex::new(RneaDerivatives::new(&model));
        Self { model, data, deriv, source }
    }

    /// The source of an arm read from `xml` to `tip_link` with these options.
    pub(crate) fn source_of(
        xml: String,
        tip_link: String,
        base_link: Option<String>,
        locked_joints: Vec<(String, f64)>,
        inertia: InertiaPolicy,
    ) -> ArmSource {
        ArmSource { xml, tip_link, base_link, locked_joints, inertia }
    }

    /// The URDF text and options it was read with, if known.
    pub(crate) fn source(&self) -> Option<&ArmSource> {
        self.source.as_ref()
    }

    /// The immutable arm description.
    pub(crate) fn model(&self) -> &ArmModel {
        &self.model
    }

    /// The workspace. A poisoned lock is taken over: the data is scratch that every algorithm
    /// overwrites before reading.
    fn data(&self) -> MutexGuard<'_, ArmData> {
        self.data.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    fn q(&self, q: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
        vector("q", q, self.model.dof())
    }

    fn qd(&self, qd: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
        vector("qd", qd, self.model.dof())
    }

    fn qdd(&self, qdd: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
        vector("qdd", qdd, self.model.dof())
    }
}

/// Issues each of the model's build warnings as a Python `UserWarning`.
fn warn_all(py: Python<'_>, model: &ArmModel) -> PyResult<()> {
    let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
    for w in model.warnings() {
        let text = std::ffi::CString::new(w.replace('\0', " ")).unwrap_or_default();
        PyErr::warn(py, &category, &text, 1)?;
    }
    Ok(())
}

/// The URDF options from the keyword arguments, all checked.
fn options(
    base_link: Option<String>,
    base_pose: Option<&Bound<'_, PyAny>>,
    locked_joints: Option<&Bound<'_, PyDict>>,
    inertia: &str,
) -> PyResult<UrdfOptions> {
    let mut o = UrdfOptions { base_link, ..UrdfOptions::default() };
    o.inertia = inertia.parse().map_err(|r: String| Error::value(format!("inertia: {r}")))?;
    if let Some(p) = base_pose {
        o.base_pose = rigid_pose("base_pose", p)?;
    }
    if let Some(d) = locked_joints {
        for (k, v) in d.iter() {
            let name: String = k.extract().map_err(|_| {
                pyo3::exceptions::PyTypeError::new_err(format!(
                    "locked_joints: keys must be joint names (str), got {}",
                    k.repr().map_or_else(|_| "?".to_string(), |r| r.to_string())
                ))
            })?;
            let value: f64 = v.extract().map_err(|_| {
                pyo3::exceptions::PyTypeError::new_err(format!(
                    "locked_joints['{name}']: expected a float, got {}",
                    v.repr().map_or_else(|_| "?".to_string(), |r| r.to_string())
                ))
            })?;
            if !value.is_finite() {
                return Err(Error::value(format!("locked_joints['{name}'] is {value}; it must be finite")).into());
            }
            o.locked_joints.push((name, value));
        }
    }
    Ok(o)
}

#[pymethods]
impl Arm {
    /// Reads the arm from `base_link` (default: the URDF root) to `tip_link` in a URDF file.
    ///
    /// Fixed joints are merged into their parent body; movable joints off the base → tip path,
    /// and those named in `locked_joints` (name → value, rad or m; default 0), are locked and
    /// their bodies merged. `base_pose` (4×4) is X_W_base, the pose of the base link in the
    /// world. `inertia` ("refuse", "warn" or "fix") says what to do with a moving body whose
    /// inertia is not physical; "warn" and "fix" issue a `UserWarning`. Raises `ModelError` for
    /// a malformed or unsupported URDF.
    #[staticmethod]
    #[pyo3(signature = (path, tip_link, *, base_link=None, base_pose=None, locked_joints=None, inertia="refuse"))]
    fn from_urdf(
        py: Python<'_>,
        path: PathBuf,
        tip_link: String,
        base_link: Option<String>,
        base_pose: Option<&Bound<'_, PyAny>>,
        locked_joints: Option<&Bound<'_, PyDict>>,
        inertia: &str,
    ) -> PyResult<Self> {
        let o = options(base_link, base_pose, locked_joints, inertia)?;
        let model = run(py, || Ok(ArmModel::from_urdf_file(&path, &tip_link, &o)?))?;
        warn_all(py, &model)?;
        // The text was readable a moment ago; if it is not any more, the arm just won't pickle.
        let source = cc_core::arm::urdf_document::read_text(&path).ok().map(|xml| ArmSource {
            xml,
            tip_link,
            base_link: o.base_link.clone(),
            locked_joints: o.locked_joints.clone(),
            inertia: o.inertia,
        });
        Ok(Self::new(model, source))
    }

    /// Like `from_urdf`, from a URDF document in a string (messages say `<string>`).
    #[staticmethod]
    #[pyo3(signature = (xml, tip_link, *, base_link=None, base_pose=None, locked_joints=None, inertia="refuse"))]
    fn from_urdf_string(
        py: Python<'_>,
        xml: String,
        tip_link: String,
        base_link: Option<String>,
        base_pose: Option<&Bound<'_, PyAny>>,
        locked_joints: Option<&Bound<'_, PyDict>>,
        inertia: &str,
    ) -> PyResult<Self> {
        let o = options(base_link, base_pose, locked_joints, inertia)?;
        let model = run(py, || Ok(ArmModel::from_urdf_str(&xml, &tip_link, &o)?))?;
        warn_all(py, &model)?;
        let source = ArmSource {
            xml,
            tip_link,
            base_link: o.base_link.clone(),
            locked_joints: o.locked_joints.clone(),
            inertia: o.inertia,
        };
        Ok(Self::new(model, Some(source)))
    }

    /// What was accepted or changed with a warning when the arm was read (an inertia under the
    /// "warn" or "fix" policy); empty for a clean URDF.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.model.warnings().to_vec()
    }

    /// Number of movable joints N.
    #[getter]
    fn dof(&self) -> usize {
        self.model.dof()
    }

    /// Names of the N movable joints, base to tip (the order of q).
    #[getter]
    fn joint_names<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        PyList::new(py, self.model.joint_names())
    }

    /// Joint limits: dict of (N,) arrays `lower`, `upper` (rad or m), `velocity`, `effort`;
    /// ±inf where the URDF gives none.
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let l: Vec<_> = self.model.joints().iter().map(|j| j.limits).collect();
        let d = PyDict::new(py);
        let column = |f: fn(&cc_core::JointLimits) -> f64| l.iter().map(f).collect::<Vec<f64>>();
        d.set_item("lower", to_py_vector(py, &column(|l| l.lower)))?;
        d.set_item("upper", to_py_vector(py, &column(|l| l.upper)))?;
        d.set_item("velocity", to_py_vector(py, &column(|l| l.velocity)))?;
        d.set_item("effort", to_py_vector(py, &column(|l| l.effort)))?;
        Ok(d)
    }

    /// The robot name from the URDF.
    #[getter]
    fn name(&self) -> &str {
        self.model.name()
    }

    /// The base link name.
    #[getter]
    fn base_link(&self) -> &str {
        self.model.base_link()
    }

    /// The tip (tool) link name.
    #[getter]
    fn tip_link(&self) -> &str {
        self.model.tip_link()
    }

    /// X_W_base (4×4): the pose of the base link in the world.
    #[getter]
    fn base_pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_py_pose(py, self.model.base_pose())
    }

    /// Gravity vector, (3,), m/s², world axes.
    #[getter]
    fn gravity_vector<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_py_vector(py, self.model.gravity().as_slice())
    }

    /// Total mass of the moving bodies (everything below the first movable joint), kg.
    #[getter]
    fn total_mass(&self) -> f64 {
        self.model.total_mass()
    }

    /// Inverse dynamics τ = D(q) q̈ + C(q, q̇) + J_iwᵀ f_tool (eq. 2), (N,).
    #[pyo3(signature = (q, qd, qdd, f_tool=None))]
    fn rnea<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        f_tool: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, qd, qdd) = (self.q(q)?, self.qd(qd)?, self.qdd(qdd)?);
        let f = f_tool.map(|f| vector6("f_tool", f)).transpose()?;
        let tau = guard(|| {
            let mut data = self.data();
            Ok(match &f {
                Some(f) => rnea::rnea_with_tool_wrench(&self.model, &mut data, &q, &qd, &qdd, f),
                None => rnea::rnea(&self.model, &mut data, &q, &qd, &qdd),
            }?
            .as_slice()
            .to_vec())
        })?;
        Ok(to_py_vector(py, &tau))
    }

    /// Analytic derivatives of `rnea(q, qd, qdd, f_tool)` (eq. 2): `(dtau_dq, dtau_dqd)`, each
    /// (N, N), row i = τ_i, column k = q_k (q̇_k). `∂τ/∂q̈` is `crba(q)`. `f_tool` as in
    /// `rnea`, held constant in world axes. Continuous joints are differentiated in their angle.
    #[pyo3(signature = (q, qd, qdd, f_tool=None))]
    fn rnea_derivatives<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        f_tool: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>)> {
        let (q, qd, qdd) = (self.q(q)?, self.qd(qd)?, self.qdd(qdd)?);
        let f = f_tool.map(|f| vector6("f_tool", f)).transpose()?;
        let (dq, dqd) = guard(|| {
            let mut data = self.data();
            let mut deriv = self.deriv.lock().unwrap_or_else(|e| e.into_inner());
            let out = rnea_derivatives(&self.model, &mut data, &mut deriv, &q, &qd, &qdd, f.as_ref())?;
            Ok((out.dtau_dq.clone(), out.dtau_dqd.clone()))
        })?;
        Ok((to_py_matrix(py, &dq), to_py_matrix(py, &dqd)))
    }

    /// Derivatives of the tool motion at (q, q̇, q̈): `(dtwist_dq, dacc_dq, dacc_dqd)`, each
    /// (6, N), of the tool twist `J q̇` and the classical tool acceleration `J q̈ + J̇ q̇` (world
    /// axes, tool point, linear rows first). `∂(J q̇)/∂q̇ = ∂(J q̈ + J̇q̇)/∂q̈ = jacobian(q)`.
    fn tool_motion_derivatives<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>)> {
        let (q, qd, qdd) = (self.q(q)?, self.qd(qd)?, self.qdd(qdd)?);
        let t = guard(|| {
            let mut data = self.data();
            let mut deriv = self.deriv.lock().unwrap_or_else(|e| e.into_inner());
            rnea_derivatives(&self.model, &mut data, &mut deriv, &q, &qd, &qdd, None)?;
            let mut t = ToolMotionDerivatives::new(&self.model);
            tool_motion_derivatives_after_velocities(&self.model, &data, true, &mut t);
            Ok(t)
        })?;
        Ok((to_py_matrix(py, &t.dtwist_dq), to_py_matrix(py, &t.dacc_dq), to_py_matrix(py, &t.dacc_dqd)))
    }

    /// Nonlinear effects C(q, q̇) = RNEA(q, q̇, 0), gravity included (eq. 2's C_i), (N,).
    fn nle<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, qd) = (self.q(q)?, self.qd(qd)?);
        let c = guard(|| Ok(rnea::nle(&self.model, &mut self.data(), &q, &qd)?.as_slice().to_vec()))?;
        Ok(to_py_vector(py, &c))
    }

    /// Gravity torques G(q) = RNEA(q, 0, 0) = ∂V/∂q, (N,).
    fn gravity<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.q(q)?;
        let g = guard(|| Ok(rnea::gravity_torques(&self.model, &mut self.data(), &q)?.as_slice().to_vec()))?;
        Ok(to_py_vector(py, &g))
    }

    /// The same as `gravity(q)` (cc-core's name, `rnea::gravity_torques`).
    fn gravity_torques<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.gravity(py, q)
    }

    /// Joint-space inertia matrix D(q) (eq. 2), (N, N), symmetric positive definite.
    fn crba<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.q(q)?;
        let d: DMatrix<f64> = guard(|| Ok(crba::crba(&self.model, &mut self.data(), &q)?.clone()))?;
        Ok(to_py_matrix(py, &d))
    }

    /// `rnea` of B states at once: row b of q, qd, qdd, each (B, N), is one state (no tool
    /// wrench); τ (B, N), bit for bit a loop of `rnea` calls. The GIL is released and the rows
    /// are spread over `workers` threads (None: one per core).
    #[pyo3(signature = (q, qd, qdd, *, workers=None))]
    fn rnea_batch<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        workers: Option<usize>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (model, n) = (&self.model, self.model.dof());
        let args = [("q", q), ("qd", qd), ("qdd", qdd)];
        let (b, [tau]) = batch::map_rows(
            py,
            args,
            n,
            [n],
            workers,
            || ArmData::new(model),
            |d, [q, qd, qdd], [out]| {
                out.copy_from_slice(rnea::rnea(model, d, q, qd, qdd)?.as_slice());
                Ok::<_, Error>(())
            },
        )?;
        batch::array(py, &[b, n], tau)
    }

    /// `crba` of B configurations at once: q (B, N) → D (B, N, N), bit for bit a loop of `crba`
    /// calls; GIL released, rows over `workers` threads (None: one per core).
    #[pyo3(signature = (q, *, workers=None))]
    fn crba_batch<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        workers: Option<usize>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.model.dof();
        self.configuration_batch(py, q, workers, [n, n], |m, d, q, out| {
            // D is symmetric, but copied as the single call reads it.
            row_major(crba::crba(m, d, q)?, out);
            Ok(())
        })
    }

    /// `jacobian` of B configurations at once: q (B, N) → J (B, 6, N), bit for bit a loop of
    /// `jacobian` calls; GIL released, rows over `workers` threads (None: one per core).
    #[pyo3(signature = (q, *, workers=None))]
    fn jacobian_batch<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        workers: Option<usize>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.model.dof();
        self.configuration_batch(py, q, workers, [6, n], |m, d, q, out| {
            row_major(jacobian::jacobian(m, d, q)?, out);
            Ok(())
        })
    }

    /// Tool Jacobian J_iw(q) (eq. 2, 35), (6, N): linear rows first, world axes, at the tool
    /// point; [v_tool; ω] = J q̇.
    fn jacobian<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.q(q)?;
        let j: Matrix6xX<f64> = guard(|| Ok(jacobian::jacobian(&self.model, &mut self.data(), &q)?.clone()))?;
        Ok(to_py_matrix(py, &j))
    }

    /// J̇ q̇, (6,): [p̈_tool; ω̇] at q̈ = 0 without gravity, world axes (classical acceleration
    /// of the tool point).
    fn jdot_qdot<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, qd) = (self.q(q)?, self.qd(qd)?);
        let a: Vector6<f64> = guard(|| Ok(*jacobian::jdot_qdot(&self.model, &mut self.data(), &q, &qd)?))?;
        Ok(to_py_vector(py, a.as_slice()))
    }

    /// X_W_tool(q), (4, 4): the pose of the tool frame in the world.
    fn tool_pose<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.q(q)?;
        let x = guard(|| Ok(kinematics::tool_pose(&self.model, &mut self.data(), &q)?))?;
        Ok(to_py_pose(py, &x))
    }

    /// World poses X_W_link (4, 4) of every link of the model (base, bodies, fixed and
    /// merged links, tool), keyed by link name.
    fn link_poses<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
        let q = self.q(q)?;
        let poses: Vec<Se3> = guard(|| {
            let mut data = self.data();
            kinematics::forward_kinematics(&self.model, &mut data, &q)?;
            kinematics::update_frame_poses(&self.model, &mut data);
            Ok(data.frame_poses.clone())
        })?;
        let d = PyDict::new(py);
        for (f, x) in self.model.frames().iter().zip(&poses) {
            d.set_item(&f.name, to_py_pose(py, x))?;
        }
        Ok(d)
    }

    /// Kinetic energy T = ½ q̇ᵀ D(q) q̇, J.
    fn kinetic_energy(&self, q: &Bound<'_, PyAny>, qd: &Bound<'_, PyAny>) -> PyResult<f64> {
        let (q, qd) = (self.q(q)?, self.qd(qd)?);
        Ok(guard(|| Ok(energy::kinetic_energy(&self.model, &mut self.data(), &q, &qd)?))?)
    }

    /// Potential energy V = −Σ m_i gᵀ c_i (zero at the world origin), J.
    fn potential_energy(&self, q: &Bound<'_, PyAny>) -> PyResult<f64> {
        let q = self.q(q)?;
        Ok(guard(|| Ok(energy::potential_energy(&self.model, &mut self.data(), &q)?))?)
    }

    /// Rebuilds a pickled arm: the URDF text, tip, base link, X_W_base (4, 4), locked joints
    /// and gravity (3,).
    #[staticmethod]
    #[pyo3(name = "_restore")]
    fn restore(
        py: Python<'_>,
        xml: String,
        tip_link: String,
        base_link: Option<String>,
        base_pose: &Bound<'_, PyAny>,
        locked_joints: Vec<(String, f64)>,
        gravity: &Bound<'_, PyAny>,
        inertia: &str,
    ) -> PyResult<Self> {
        let mut o = UrdfOptions { base_link, locked_joints, ..UrdfOptions::default() };
        o.base_pose = rigid_pose("base_pose", base_pose)?;
        o.gravity = crate::convert::vector3("gravity", gravity)?;
        o.inertia = inertia.parse().map_err(|r: String| Error::value(format!("inertia: {r}")))?;
        let model = run(py, || Ok(ArmModel::from_urdf_str(&xml, &tip_link, &o)?))?;
        let source = ArmSource {
            xml,
            tip_link,
            base_link: o.base_link.clone(),
            locked_joints: o.locked_joints.clone(),
            inertia: o.inertia,
        };
        Ok(Self::new(model, Some(source)))
    }

    /// Pickles as the URDF text, the tip and the options (base link, base pose, locked joints,
    /// gravity). An arm whose URDF text is unknown here (a scenario's arm whose `[[arms]]`
    /// entry cannot be matched to its URDFs) raises TypeError: pickle the Scenario instead.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let a = slf.get();
        let s = a.source.as_ref().ok_or_else(|| {
            pyo3::exceptions::PyTypeError::new_err(format!(
                "cannot pickle Arm {:?}: its URDF text is not known here (pickle its Scenario instead)",
                a.model.name()
            ))
        })?;
        let args = (
            s.xml.clone(),
            s.tip_link.clone(),
            s.base_link.clone(),
            to_py_pose(py, a.model.base_pose()),
            s.locked_joints.clone(),
            to_py_vector(py, a.model.gravity().as_slice()),
            s.inertia.name(),
        )
            .into_pyobject(py)?;
        Ok((slf.get_type().getattr("_restore")?, args))
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let r = |s: &str| PyString::new(py, s).repr().map(|r| r.to_string());
        Ok(format!(
            "Arm(name={}, dof={}, base_link={}, tip_link={})",
            r(self.model.name())?,
            self.model.dof(),
            r(self.model.base_link())?,
            r(self.model.tip_link())?
        ))
    }
}

/// `out[i·c + j] = a[(i, j)]`: the matrix `a` (r×c, column-major) into a row-major batch row.
fn row_major<R: nalgebra::Dim, C: nalgebra::Dim, S: nalgebra::RawStorage<f64, R, C>>(
    a: &nalgebra::Matrix<f64, R, C, S>,
    out: &mut [f64],
) {
    for (i, row) in out.chunks_exact_mut(a.ncols()).enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = a[(i, j)];
        }
    }
}
