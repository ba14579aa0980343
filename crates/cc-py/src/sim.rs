//! `closedchain.Simulator`: the truth model of eq. (48) integrated at a fixed step (DESIGN §5) —
//! a [`cc_core::sim::Simulator`] behind a lock.

use std::sync::{Mutex, MutexGuard};

use numpy::PyArray1;
use pyo3::prelude::*;

use cc_core::sim::{self as core, Integrator, SimOptions};

use crate::chain::ClosedChain;
use crate::convert::{scalar, to_py_vector, vector};
use crate::errors::{Error, guard, run};
use crate::results::{DynamicsResult, FdValues};

/// `"rk4"` or `"semi_implicit_euler"`.
pub fn parse_integrator(name: &str) -> PyResult<Integrator> {
    match name {
        "rk4" => Ok(Integrator::Rk4),
        "semi_implicit_euler" => Ok(Integrator::SemiImplicitEuler),
        _ => Err(Error::value(format!("integrator: expected 'rk4' or 'semi_implicit_euler', got {name:?}")).into()),
    }
}

/// The Python name of an integrator.
pub fn integrator_name(i: Integrator) -> &'static str {
    match i {
        Integrator::Rk4 => "rk4",
        Integrator::SemiImplicitEuler => "semi_implicit_euler",
    }
}

/// The simulated closed chain: state (q, q̇, t), fixed-step integration with substeps,
/// Baumgarte stabilisation of the grasp error and optional projections, energy bookkeeping
/// and divergence detection.
#[pyclass(frozen, module = "closedchain._native", name = "Simulator")]
pub struct Simulator {
    dof: usize,
    options: SimOptions,
    inner: Mutex<core::Simulator>,
}

impl Simulator {
    /// A simulator of `truth` from `(q0, q̇0)` with checked `options`.
    pub(crate) fn from_parts(
        truth: &cc_core::ClosedChainModel,
        q0: &[f64],
        qd0: &[f64],
        options: SimOptions,
    ) -> PyResult<Self> {
        options.validate().map_err(|e| Error::value(e.to_string()))?;
        let inner = guard(|| Ok(core::Simulator::new(truth, q0, qd0, options)?))?;
        Ok(Self { dof: truth.dof(), options, inner: Mutex::new(inner) })
    }

    fn inner(&self) -> MutexGuard<'_, core::Simulator> {
        self.inner.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
    }
}

#[pymethods]
impl Simulator {
    /// A simulator of `chain` (the truth) from q0 (N,) and qd0 (N,; default zero; it should
    /// satisfy A q̇ = 0, see `ClosedChain.consistent_velocity`). One `step` advances `dt` s in
    /// `substeps` integration steps; `baumgarte` = (ω₀ rad/s, ζ) on the grasp error, or None;
    /// `project_q` / `project_qd` project q onto the grasp and q̇ onto null(A) after each
    /// substep. The run stops (SimulationError) when a joint rate exceeds `max_joint_rate` or the
    /// grasp error exceeds `max_grasp_error_m` / `max_grasp_error_rad`.
    #[new]
    #[pyo3(signature = (chain, q0, qd0=None, *, dt=0.001, substeps=1, integrator="rk4", baumgarte=Some((20.0, 1.0)),
                        project_q=false, project_qd=false, max_grasp_error_m=0.01, max_grasp_error_rad=0.1,
                        max_joint_rate=50.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        chain: PyRef<'_, ClosedChain>,
        q0: &Bound<'_, PyAny>,
        qd0: Option<&Bound<'_, PyAny>>,
        dt: f64,
        substeps: i64,
        integrator: &str,
        baumgarte: Option<(f64, f64)>,
        project_q: bool,
        project_qd: bool,
        max_grasp_error_m: f64,
        max_grasp_error_rad: f64,
        max_joint_rate: f64,
    ) -> PyResult<Self> {
        let model = chain.model();
        let n = model.dof();
        let q0 = vector("q0", q0, n)?;
        let qd0 = match qd0 {
            Some(v) => vector("qd0", v, n)?,
            None => vec![0.0; n],
        };
        let substeps =
            usize::try_from(substeps).map_err(|_| Error::value(format!("substeps is {substeps}; it must be ≥ 1")))?;
        for (what, x) in [
            ("max_grasp_error_m", max_grasp_error_m),
            ("max_grasp_error_rad", max_grasp_error_rad),
            ("max_joint_rate", max_joint_rate),
        ] {
            if x.is_nan() || x <= 0.0 {
                return Err(Error::value(format!("{what} is {x}; it must be > 0 (inf: no limit)")).into());
            }
        }
        let options = SimOptions {
            dt: scalar("dt", dt)?,
            substeps,
            integrator: parse_integrator(integrator)?,
            baumgarte,
            project_q,
            project_qd,
            max_grasp_error_m,
            max_grasp_error_rad,
            max_joint_rate,
        };
        Self::from_parts(model, &q0, &qd0, options)
    }

    /// Advances one control period `dt` with the joint torques `tau` (N,) held constant.
    /// Raises SimulationError (with `step`, `time`, `reason`) when the state diverges or the
    /// dynamics cannot be solved; the state is then the diverged one.
    fn step(&self, py: Python<'_>, tau: &Bound<'_, PyAny>) -> PyResult<()> {
        let tau = vector("tau", tau, self.dof)?;
        Ok(run(py, || Ok(self.inner().step(&tau)?))?)
    }

    /// Forward dynamics of the truth at the current state under `tau` (N,), with the
    /// stabilisation the integrator uses: q̈, ε and the true contact wrenches (eq. 48–50, 14).
    /// q̈, the wrenches, Y and the object acceleration are physical. The motion / internal
    /// split is by the chain's own distribution (motion ΦY, internal f − ΦY: Ψε for any Ψ).
    /// ε is that of the simulator's truth (arm 1 carries, Ψ of eq. 13): ε_j = L_{j+1} f_{j+1},
    /// arm j+1's wrench moved to the CoM.
    fn evaluate(&self, py: Python<'_>, tau: &Bound<'_, PyAny>) -> PyResult<DynamicsResult> {
        let tau = vector("tau", tau, self.dof)?;
        let v = run(py, || {
            let mut sim = self.inner();
            Ok(FdValues::of_evaluation(sim.evaluate(&tau)?))
        })?;
        Ok(DynamicsResult::new(py, v))
    }

    /// Restarts from (q, q̇) (N,) each (q̇ default zero) at t = 0: the step count, the work and
    /// the energy reference E(0) are reset.
    #[pyo3(signature = (q, qd=None))]
    fn reset(&self, py: Python<'_>, q: &Bound<'_, PyAny>, qd: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let q = vector("q", q, self.dof)?;
        let qd = match qd {
            Some(v) => vector("qd", v, self.dof)?,
            None => vec![0.0; self.dof],
        };
        Ok(run(py, || Ok(self.inner().reset(&q, &qd)?))?)
    }

    /// Joint positions q, (N,).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let q = self.inner().q().as_slice().to_vec();
        to_py_vector(py, &q)
    }

    /// Joint rates q̇, (N,).
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let qd = self.inner().qd().as_slice().to_vec();
        to_py_vector(py, &qd)
    }

    /// Simulated time, s.
    #[getter]
    fn time(&self) -> f64 {
        self.inner().time()
    }

    /// Control steps taken.
    #[getter]
    fn steps(&self) -> usize {
        self.inner().steps()
    }

    /// Total mechanical energy T + V of the arms and the object at the current state, J.
    #[getter]
    fn energy(&self, py: Python<'_>) -> PyResult<f64> {
        Ok(run(py, || Ok(self.inner().energy()))?)
    }

    /// E(t) − E(0) − ∫τᵀq̇ dt, J: zero for an exact integration without stabilisation.
    #[getter]
    fn energy_balance(&self, py: Python<'_>) -> PyResult<f64> {
        Ok(run(py, || Ok(self.inner().energy_balance()))?)
    }

    /// ∫τᵀq̇ dt, the work done by the joint torques so far, J.
    #[getter]
    fn work(&self) -> f64 {
        self.inner().work()
    }

    /// (m, rad): the largest translation and rotation between the object pose implied by
    /// arm 1's grasp and by any other arm's, at the current state.
    #[getter]
    fn grasp_error(&self, py: Python<'_>) -> PyResult<(f64, f64)> {
        let e = run(py, || Ok(self.inner().grasp_error()))?;
        Ok((e.translation, e.rotation))
    }

    /// N, the length of q, q̇ and τ.
    #[getter]
    fn dof(&self) -> usize {
        self.dof
    }

    /// The control period, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.options.dt
    }

    /// Integration substeps per control period.
    #[getter]
    fn substeps(&self) -> usize {
        self.options.substeps
    }

    /// 'rk4' or 'semi_implicit_euler'.
    #[getter]
    fn integrator(&self) -> &'static str {
        integrator_name(self.options.integrator)
    }

    /// (ω₀ rad/s, ζ) of the Baumgarte stabilisation, or None.
    #[getter]
    fn baumgarte(&self) -> Option<(f64, f64)> {
        self.options.baumgarte
    }

    fn __repr__(&self) -> String {
        let sim = self.inner();
        let b = self.options.baumgarte.map_or_else(|| "None".to_string(), |(w, z)| format!("({w}, {z})"));
        format!(
            "Simulator(dof={}, t={:.6}, steps={}, dt={}, substeps={}, integrator='{}', baumgarte={b})",
            self.dof,
            sim.time(),
            sim.steps(),
            self.options.dt,
            self.options.substeps,
            integrator_name(self.options.integrator)
        )
    }
}
