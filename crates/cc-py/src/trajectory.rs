//! `closedchain.MinimumJerk`: minimum-jerk (quintic) object paths in SE(3) through waypoints
//! (DESIGN §5) — a [`cc_core::control::trajectory::MinimumJerk`].

use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;

use cc_core::control::trajectory::{self as core, ObjectReference};

use crate::convert::{rigid_pose, scalar, to_py_pose, to_py_vector};
use crate::errors::{Error, guard};

/// (pose (4, 4), twist (6,), acceleration (6,)).
pub type Reference<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// A reference as Python arrays.
pub fn to_py_reference<'py>(py: Python<'py>, r: &ObjectReference) -> Reference<'py> {
    (to_py_pose(py, &r.pose), to_py_vector(py, r.twist.as_slice()), to_py_vector(py, r.acceleration.as_slice()))
}

/// A minimum-jerk path of the object's CoM frame through waypoints.
///
/// Between poses X_a and X_b over T seconds, s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ with τ = t/T:
/// p = p_a + s Δp and R = exp(s φ) R_a, φ = log(R_b R_aᵀ) (world axes), so ω = ṡφ and α = s̈φ.
/// Velocity and acceleration are zero at every waypoint; after the last one the pose is held.
#[pyclass(frozen, module = "closedchain._native", name = "MinimumJerk")]
pub struct MinimumJerk {
    inner: core::MinimumJerk,
}

impl MinimumJerk {
    /// Wraps a core path (e.g. a scenario's).
    pub(crate) fn from_core(inner: core::MinimumJerk) -> Self {
        Self { inner }
    }
}

#[pymethods]
impl MinimumJerk {
    /// From the start pose X_W_obj (4, 4) and `waypoints`, a sequence of (pose (4, 4),
    /// seconds to reach it from the previous one, > 0).
    #[new]
    #[pyo3(signature = (start_pose, waypoints=None))]
    fn new(start_pose: &Bound<'_, PyAny>, waypoints: Option<Vec<Bound<'_, PyAny>>>) -> PyResult<Self> {
        let waypoints = waypoints.unwrap_or_default();
        let start = rigid_pose("start_pose", start_pose)?;
        let mut w = Vec::new();
        for (i, item) in waypoints.iter().enumerate() {
            let (pose, duration): (Bound<'_, PyAny>, f64) = item.extract().map_err(|_| {
                PyTypeError::new_err(format!(
                    "waypoints[{i}]: expected a (pose (4, 4), duration s) pair, got {}",
                    item.repr().map_or_else(|_| "?".to_string(), |r| r.to_string())
                ))
            })?;
            let pose = rigid_pose(&format!("waypoints[{i}] pose"), &pose)?;
            if !(duration.is_finite() && duration > 0.0) {
                return Err(Error::value(format!(
                    "waypoints[{i}] duration is {duration}; it must be finite and > 0 (s)"
                ))
                .into());
            }
            w.push((pose, duration));
        }
        let inner = guard(|| core::MinimumJerk::new(start, w).map_err(|e| Error::value(e.to_string())))?;
        Ok(Self { inner })
    }

    /// The reference at time `t` (s from the start): (X_W_obj (4, 4), twist [v; ω] (6,),
    /// acceleration [v̇; ω̇] (6,)), world axes, at the CoM. Before 0 it is the start, after
    /// `duration` the last waypoint at rest.
    fn sample<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Reference<'py>> {
        let t = scalar("t", t)?;
        let r = guard(|| Ok(self.inner.sample(t)))?;
        Ok(to_py_reference(py, &r))
    }

    /// Total duration, s.
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }

    /// X_W_obj at t = 0, (4, 4).
    #[getter]
    fn start_pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_py_pose(py, &self.inner.sample(0.0).pose)
    }

    fn __repr__(&self) -> String {
        format!("MinimumJerk(duration={})", crate::object::g(self.inner.duration()))
    }
}
