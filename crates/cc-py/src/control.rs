//! `closedchain.Gains` and `closedchain.Controller`: the report's decoupled position /
//! internal-force controller (§7, eq. 66–69) with its servo laws — a
//! [`cc_core::control::Controller`] behind a lock.
//!
//! As elsewhere in the binding, every argument is checked and copied first, the core runs with
//! the GIL released ([`run`]), and the numpy arrays are built afterwards.

use std::sync::{Mutex, MutexGuard};

use nalgebra::{DVector, Vector6};
use numpy::PyArray1;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use cc_core::control::trajectory::ObjectReference;
use cc_core::control::{self as core, ControllerOptions, InternalForceReference};

use crate::chain::ClosedChain;
use crate::convert::{rigid_pose, scalar, to_py_vector, vector, vector6, wrench_set};
use crate::errors::{Error, guard, run};
use crate::object::g;

/// The names of the gains, in declaration order.
pub const GAIN_NAMES: [&str; 8] =
    ["kp_position", "kd_position", "kp_orientation", "kd_orientation", "k_null", "k_posture", "kp_force", "ki_force"];

fn gain_values(x: &core::Gains) -> [f64; 8] {
    [x.kp_position, x.kd_position, x.kp_orientation, x.kd_orientation, x.k_null, x.k_posture, x.kp_force, x.ki_force]
}

fn gains_from(v: [f64; 8]) -> PyResult<core::Gains> {
    for (name, x) in GAIN_NAMES.iter().zip(v) {
        if !(x.is_finite() && x >= 0.0) {
            return Err(Error::value(format!("gains: {name} is {x}; it must be finite and ≥ 0")).into());
        }
    }
    Ok(core::Gains {
        kp_position: v[0],
        kd_position: v[1],
        kp_orientation: v[2],
        kd_orientation: v[3],
        k_null: v[4],
        k_posture: v[5],
        kp_force: v[6],
        ki_force: v[7],
    })
}

/// The gains of the servo laws (per unit of mass-normalised acceleration: the controller
/// cancels the dynamics, so these are ω² and 2ζω). Immutable; the defaults are ω = 10 rad/s,
/// ζ = 1 for the object pose, self-motion damping 10/s, no posture and no force feedback.
#[pyclass(frozen, eq, module = "closedchain._native", name = "Gains")]
#[derive(Debug, Clone, PartialEq)]
pub struct Gains {
    pub(crate) gains: core::Gains,
}

impl Gains {
    /// `None` → the defaults; a `Gains`; or a dict of some of the field names (the rest keep
    /// their defaults).
    pub(crate) fn from_arg(x: Option<&Bound<'_, PyAny>>) -> PyResult<core::Gains> {
        let Some(x) = x else { return Ok(core::Gains::default()) };
        if let Ok(g) = x.cast::<Gains>() {
            return Ok(g.get().gains);
        }
        let d = x.cast::<PyDict>().map_err(|_| {
            PyTypeError::new_err(format!(
                "gains: expected a closedchain.Gains, a dict or None, got {}",
                x.get_type().name().map_or_else(|_| "?".to_string(), |n| format!("'{n}'"))
            ))
        })?;
        let mut v = gain_values(&core::Gains::default());
        for (k, value) in d.iter() {
            let key: String = k.extract().map_err(|_| PyTypeError::new_err("gains: dict keys must be str"))?;
            let Some(i) = GAIN_NAMES.iter().position(|n| *n == key) else {
                return Err(Error::value(format!(
                    "gains: unknown gain '{key}'; expected some of {}",
                    GAIN_NAMES.join(", ")
                ))
                .into());
            };
            v[i] = value.extract().map_err(|_| {
                PyTypeError::new_err(format!(
                    "gains['{key}']: expected a float, got {}",
                    value.repr().map_or_else(|_| "?".to_string(), |r| r.to_string())
                ))
            })?;
        }
        gains_from(v)
    }
}

#[pymethods]
impl Gains {
    /// Gains by name; each finite and ≥ 0 (else ValueError).
    #[new]
    #[pyo3(signature = (*, kp_position=100.0, kd_position=20.0, kp_orientation=100.0, kd_orientation=20.0,
                        k_null=10.0, k_posture=0.0, kp_force=0.0, ki_force=0.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        kp_position: f64,
        kd_position: f64,
        kp_orientation: f64,
        kd_orientation: f64,
        k_null: f64,
        k_posture: f64,
        kp_force: f64,
        ki_force: f64,
    ) -> PyResult<Self> {
        let v = [kp_position, kd_position, kp_orientation, kd_orientation, k_null, k_posture, kp_force, ki_force];
        Ok(Self { gains: gains_from(v)? })
    }

    /// Position stiffness K_p, 1/s².
    #[getter]
    fn kp_position(&self) -> f64 {
        self.gains.kp_position
    }
    /// Position damping K_d, 1/s.
    #[getter]
    fn kd_position(&self) -> f64 {
        self.gains.kd_position
    }
    /// Orientation stiffness, 1/s².
    #[getter]
    fn kp_orientation(&self) -> f64 {
        self.gains.kp_orientation
    }
    /// Orientation damping, 1/s.
    #[getter]
    fn kd_orientation(&self) -> f64 {
        self.gains.kd_orientation
    }
    /// Self-motion damping, 1/s (redundant arms).
    #[getter]
    fn k_null(&self) -> f64 {
        self.gains.k_null
    }
    /// Self-motion posture stiffness, 1/s² (0: none).
    #[getter]
    fn k_posture(&self) -> f64 {
        self.gains.k_posture
    }
    /// Proportional feedback on the measured ε (dimensionless; 0: open loop).
    #[getter]
    fn kp_force(&self) -> f64 {
        self.gains.kp_force
    }
    /// Integral feedback on the measured ε, 1/s (0: none).
    #[getter]
    fn ki_force(&self) -> f64 {
        self.gains.ki_force
    }

    /// Every gain by name.
    fn as_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, v) in GAIN_NAMES.iter().zip(gain_values(&self.gains)) {
            d.set_item(name, v)?;
        }
        Ok(d)
    }

    /// A copy with some gains changed, e.g. `gains.replace(kp_force=0.5)`.
    #[pyo3(signature = (**changes))]
    fn replace(&self, py: Python<'_>, changes: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let d = self.as_dict(py)?;
        if let Some(c) = changes {
            for (k, v) in c.iter() {
                d.set_item(k, v)?;
            }
        }
        Ok(Self { gains: Gains::from_arg(Some(d.as_any()))? })
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let partial = py.import("functools")?.getattr("partial")?;
        let make = partial.call((slf.get_type(),), Some(&slf.get().as_dict(py)?))?;
        Ok((make, PyTuple::empty(py)))
    }

    fn __repr__(&self) -> String {
        let parts: Vec<String> =
            GAIN_NAMES.iter().zip(gain_values(&self.gains)).map(|(n, v)| format!("{n}={}", g(v))).collect();
        format!("Gains({})", parts.join(", "))
    }
}

/// The decoupled controller of the report (§7, eq. 66–69) over its own model of the chain.
///
/// τ = τᵖ + τˢ with τᵖ = −(D[ΥȦ + ΓḂ] − H_m)Γν + C + H_v (eq. 66) and τˢ = Aᵀτ_fˢ + DΓτ_pˢ
/// (eq. 67); with a perfect model the closed loop is ν̇ = τ_pˢ (eq. 68) and ε = τ_fˢ (eq. 69).
/// Servo laws: τ_pˢ = [a_d + K_d(ν_d − ν) + K_p e; −k_null Nᵀq̇ + k_posture Nᵀ(q_posture − q)]
/// with e = [p_d − p; log(R_d Rᵀ)]; τ_fˢ = ε_d + kp_force (ε_d − ε_m) + ki_force ∫(ε_d − ε_m) dt
/// with ε_m = M f_m of the measured wrenches.
#[pyclass(frozen, module = "closedchain._native", name = "Controller")]
pub struct Controller {
    dof: usize,
    k: usize,
    inner: Mutex<core::Controller>,
}

impl Controller {
    /// A controller over `model` with `options`.
    pub(crate) fn from_parts(model: cc_core::ClosedChainModel, options: ControllerOptions) -> PyResult<Self> {
        let (dof, k) = (model.dof(), model.k());
        let inner = guard(|| Ok(core::Controller::new(model, options)?))?;
        Ok(Self { dof, k, inner: Mutex::new(inner) })
    }

    /// Wraps a core controller (e.g. a scenario's, with its optimal problem).
    pub(crate) fn from_core(inner: core::Controller) -> Self {
        let (dof, k) = (inner.model().dof(), inner.model().k());
        Self { dof, k, inner: Mutex::new(inner) }
    }

    fn inner(&self) -> MutexGuard<'_, core::Controller> {
        self.inner.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// One of the last step's vectors as an array; None after a step that failed.
    fn vector_of<'py>(
        &self,
        py: Python<'py>,
        f: impl Fn(&core::Controller) -> Option<&DVector<f64>>,
    ) -> Option<Bound<'py, PyArray1<f64>>> {
        let v = f(&self.inner()).map(|v| v.as_slice().to_vec());
        v.map(|v| to_py_vector(py, &v))
    }
}

#[pymethods]
impl Controller {
    /// A controller whose model is `chain` (it may differ from the simulated truth: a wrong
    /// payload shows why force feedback on ε matters).
    #[new]
    #[pyo3(signature = (chain, *, gains=None, saturate=false, posture=None, integral_limit=1000.0))]
    fn new(
        chain: PyRef<'_, ClosedChain>,
        gains: Option<&Bound<'_, PyAny>>,
        saturate: bool,
        posture: Option<&Bound<'_, PyAny>>,
        integral_limit: f64,
    ) -> PyResult<Self> {
        let model = chain.model().clone();
        let gains = Gains::from_arg(gains)?;
        let posture = posture.map(|p| vector("posture", p, model.dof())).transpose()?;
        let integral_limit = scalar("integral_limit", integral_limit)?;
        if integral_limit < 0.0 {
            return Err(Error::value(format!("integral_limit is {integral_limit}; it must be ≥ 0")).into());
        }
        Self::from_parts(model, ControllerOptions { gains, saturate, posture, integral_limit })
    }

    /// One control step at the state (q, q̇), each (N,), toward the object reference `pose`
    /// (4×4 X_W_obj), `twist` and `acceleration` ([v; ω] and [v̇; ω̇] of the CoM, (6,), world
    /// axes; default zero), with the internal-force reference `eps_d` (6(k−1),) or
    /// `internal_wrenches` ((k, 6), commanded as ε_d = M f_d; default ε_d = 0) or `optimal`
    /// (ε_d from the controller's optimal problem, as `[internal_force] kind = "optimal"`) and,
    /// for the force PI, the `measured_wrenches` (k, 6) over the control period `dt` (s).
    /// Returns τ, (N,).
    #[pyo3(signature = (q, qd, pose, twist=None, acceleration=None, *, eps_d=None, internal_wrenches=None,
                        measured_wrenches=None, dt=0.001, optimal=false))]
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        pose: &Bound<'py, PyAny>,
        twist: Option<&Bound<'py, PyAny>>,
        acceleration: Option<&Bound<'py, PyAny>>,
        eps_d: Option<&Bound<'py, PyAny>>,
        internal_wrenches: Option<&Bound<'py, PyAny>>,
        measured_wrenches: Option<&Bound<'py, PyAny>>,
        dt: f64,
        optimal: bool,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        if optimal && (eps_d.is_some() || internal_wrenches.is_some()) {
            return Err(Error::value("give optimal=True or eps_d / internal_wrenches, not both").into());
        }
        let (q, qd) = (vector("q", q, self.dof)?, vector("qd", qd, self.dof)?);
        let reference = ObjectReference {
            pose: rigid_pose("pose", pose)?,
            twist: twist.map(|t| vector6("twist", t)).transpose()?.unwrap_or_else(Vector6::zeros),
            acceleration: acceleration.map(|a| vector6("acceleration", a)).transpose()?.unwrap_or_else(Vector6::zeros),
        };
        let c = 6 * (self.k - 1);
        let internal: Vec<f64> = match (eps_d, internal_wrenches) {
            (Some(_), Some(_)) => {
                return Err(Error::value("give eps_d or internal_wrenches, not both").into());
            }
            (Some(e), None) => vector("eps_d", e, c)?,
            (None, Some(f)) => wrench_set("internal_wrenches", f, self.k)?.as_slice().to_vec(),
            (None, None) => vec![0.0; c],
        };
        let wrenches = internal_wrenches.is_some();
        let measured = measured_wrenches.map(|f| wrench_set("measured_wrenches", f, self.k)).transpose()?;
        let dt = scalar("dt", dt)?;
        if dt <= 0.0 {
            return Err(Error::value(format!("dt is {dt}; it must be > 0")).into());
        }
        let tau = run(py, || {
            let mut ctrl = self.inner();
            let r = if optimal {
                InternalForceReference::Optimal
            } else if wrenches {
                InternalForceReference::Wrenches(&internal)
            } else {
                InternalForceReference::Eps(&internal)
            };
            let tau = ctrl.step_with(&q, &qd, &reference, r, measured.as_ref().map(|m| m.as_slice()), dt)?;
            Ok(tau.as_slice().to_vec())
        })?;
        Ok(to_py_vector(py, &tau))
    }

    /// Clears the integral of the force servo and the null-space basis (for a new run).
    fn reset(&self) -> PyResult<()> {
        guard(|| {
            self.inner().reset();
            Ok(())
        })?;
        Ok(())
    }

    /// τ_pˢ of the last step, (p,) with p = N − 6(k−1): the pseudo-acceleration command of
    /// eq. (68) — [object acceleration [a; α]; self-motion command]. Zero before the first step;
    /// None after a step that raised (as every value of the last step: it has none).
    #[getter]
    fn tau_p<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.vector_of(py, |c| c.tau_p())
    }

    /// τ_fˢ of the last step, (6(k−1),): the internal-force command of eq. (69).
    #[getter]
    fn tau_f<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.vector_of(py, |c| c.tau_f())
    }

    /// Steps with `optimal=True` whose program was infeasible (they kept the previous ε_d),
    /// since the controller was built or reset.
    #[getter]
    fn optimal_infeasible_steps(&self) -> usize {
        self.inner().optimal_infeasible_steps()
    }

    /// ε_d of the last step, (6(k−1),), in the controller's coordinates (ε = M f, eq. 9).
    #[getter]
    fn eps_desired<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.vector_of(py, |c| c.eps_desired())
    }

    /// ε_m = M f_m of the last step's measured wrenches, (6(k−1),); zero without measurement.
    #[getter]
    fn eps_measured<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.vector_of(py, |c| c.eps_measured())
    }

    /// The object pose error of the last step, [p_d − p; log(R_d Rᵀ)], (6,), m and rad, world
    /// axes.
    #[getter]
    fn pose_error<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        let e = self.inner().report().map(|r| r.pose_error);
        e.map(|e| to_py_vector(py, e.as_slice()))
    }

    /// Joints whose torque exceeded the URDF effort limit at the last step.
    #[getter]
    fn limit_violations(&self) -> Option<usize> {
        self.inner().report().map(|r| r.limit_violations)
    }

    /// The largest |τ_i| / effort_i of the last step.
    #[getter]
    fn max_effort_ratio(&self) -> Option<f64> {
        self.inner().report().map(|r| r.max_effort_ratio)
    }

    /// The servo gains.
    #[getter]
    fn gains(&self) -> Gains {
        Gains { gains: self.inner().options().gains }
    }

    /// Whether torques are clamped to the URDF effort limits (otherwise only counted).
    #[getter]
    fn saturate(&self) -> bool {
        self.inner().options().saturate
    }

    /// The posture of the self-motion servo, (N,), or None.
    #[getter]
    fn posture<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        let p = self.inner().options().posture.clone();
        p.map(|p| to_py_vector(py, &p))
    }

    /// The bound on each integral term of the force servo (anti-windup).
    #[getter]
    fn integral_limit(&self) -> f64 {
        self.inner().options().integral_limit
    }

    /// N, the length of q and τ.
    #[getter]
    fn dof(&self) -> usize {
        self.dof
    }

    /// k, the number of arms.
    #[getter]
    fn k(&self) -> usize {
        self.k
    }

    fn __repr__(&self) -> String {
        let ctrl = self.inner();
        let o = ctrl.options();
        format!(
            "Controller(k={}, dof={}, saturate={}, posture={}, {})",
            self.k,
            self.dof,
            if o.saturate { "True" } else { "False" },
            if o.posture.is_some() { "set" } else { "None" },
            Gains { gains: o.gains }.__repr__()
        )
    }
}
