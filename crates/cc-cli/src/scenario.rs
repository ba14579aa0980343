//! What `simulate`, `check` and `bench SCENARIO` share: loading a scenario (a file, or the
//! embedded default when none is given) and evaluating its initial state — the object reference
//! at t = 0, the internal-force reference, the controller's first command at rest (the torque
//! that holds the chain) and the truth's forward dynamics under that torque.

use std::path::Path;

use cc_core::chain::{GraspError, forward_dynamics, grasp_error_of, joint_space_model};
use cc_core::control::trajectory::ObjectReference;
use cc_core::control::{Controller, InternalForceReference};
use cc_core::io::scenario::Scenario;
use cc_core::{ClosedChainData, Se3};
use nalgebra::{DMatrix, DVector, Rotation3, Vector6};

use crate::Failure;

/// How the embedded default is named in messages.
pub const DEFAULT_LABEL: &str = "<embedded default>";

/// Reads the scenario at `path`, or the embedded default. Errors are the core's: they name the
/// file, the key and the reason.
pub fn load(path: Option<&Path>) -> Result<Scenario, Failure> {
    let sc = match path {
        Some(p) => Scenario::from_file(p)?,
        None => Scenario::default_scenario()?,
    };
    for arm in sc.truth.arms() {
        crate::arm::print_warnings(arm);
    }
    Ok(sc)
}

/// The internal-force reference of a scenario at one instant, owned.
#[derive(Debug, Clone)]
pub enum Internal {
    /// `ε_d` directly.
    Eps(Vec<f64>),
    /// A desired internal wrench set (6k): the squeeze along the desired grasp line.
    Wrenches(Vec<f64>),
    /// `ε_d` chosen by the controller's optimal load distribution at each step.
    Optimal,
}

impl Internal {
    /// The scenario's internal-force reference when the desired object orientation is
    /// `reference.rotation` — the same construction as [`cc_core::io::run::run`].
    pub fn at(scenario: &Scenario, reference: &Se3) -> Result<Self, Failure> {
        let points = scenario.truth.grasp_points_in_object();
        let mut f = vec![0.0; 6 * scenario.truth.k()];
        Ok(match scenario.internal_force.reference_at(&reference.rotation, &points, &mut f) {
            InternalForceReference::Eps(e) => Internal::Eps(e.to_vec()),
            InternalForceReference::Wrenches(w) => Internal::Wrenches(w.to_vec()),
            InternalForceReference::Optimal => Internal::Optimal,
        })
    }

    /// The controller's view of it.
    pub fn as_reference(&self) -> InternalForceReference<'_> {
        match self {
            Internal::Eps(e) => InternalForceReference::Eps(e),
            Internal::Wrenches(f) => InternalForceReference::Wrenches(f),
            Internal::Optimal => InternalForceReference::Optimal,
        }
    }
}

/// A scenario's initial state, evaluated.
#[derive(Debug, Clone)]
pub struct Initial {
    /// `q̇ = 0` (N).
    pub qd0: Vec<f64>,
    /// The object reference at t = 0.
    pub reference: ObjectReference,
    /// The internal-force reference at t = 0.
    pub internal: Internal,
    /// The controller after its first step (at `q0`, `q̇ = 0`, no wrench measurement).
    pub controller: Controller,
    /// The controller's first command: the torque that holds the chain at rest (N).
    pub tau_hold: DVector<f64>,
    /// The truth's forward dynamics at `(q0, 0, tau_hold)` with the scenario's load
    /// distribution.
    pub truth: TruthAtStart,
}

/// What `check` and `bench` read of the truth at the initial state.
#[derive(Debug, Clone)]
pub struct TruthAtStart {
    /// `q̈` (N).
    pub qdd: DVector<f64>,
    /// The true contact wrenches (6k).
    pub wrenches: DVector<f64>,
    /// `[v̇_c; ω̇_c]`.
    pub object_acceleration: Vector6<f64>,
    /// The solver's lower bound of cond(A D⁻¹ Aᵀ).
    pub schur_condition_estimate: f64,
    /// `A D⁻¹ Aᵀ` (6(k−1)×6(k−1), eq. 50), from the joint-space model.
    pub schur: DMatrix<f64>,
    /// The grasp residual of `q0`.
    pub grasp_residual: GraspError,
}

impl Initial {
    /// Runs one controller step and one forward-dynamics evaluation at the initial state.
    pub fn evaluate(scenario: &Scenario) -> Result<Self, Failure> {
        let n = scenario.truth.dof();
        let qd0 = vec![0.0; n];
        let reference = scenario.trajectory.sample(0.0);
        let internal = Internal::at(scenario, &reference.pose)?;
        let mut controller = scenario.new_controller()?;
        let tau_hold = controller
            .step_with(&scenario.q0, &qd0, &reference, internal.as_reference(), None, scenario.sim.dt)
            .map_err(|e| Failure(format!("the controller fails at the initial state: {e}")))?
            .clone();
        let model = &scenario.truth;
        let mut data = ClosedChainData::new(model);
        let fd = forward_dynamics(model, &mut data, &scenario.q0, &qd0, tau_hold.as_slice())
            .map_err(|e| Failure(format!("the closed-chain dynamics fail at the initial state: {e}")))?;
        let (qdd, wrenches, object_acceleration) = (fd.qdd().clone(), fd.wrenches().clone(), *fd.object_acceleration());
        let schur_condition_estimate = fd.schur_condition_estimate();
        let grasp_residual = grasp_error_of(model, &data);
        let js = joint_space_model(model, &mut data, &scenario.q0, &qd0)?;
        let d_inv_at = js.d().clone().cholesky().map(|c| c.solve(&js.a().transpose())).ok_or_else(|| {
            Failure("the closed-chain inertia D is not positive definite at the initial state".into())
        })?;
        let schur = js.a() * d_inv_at;
        let truth =
            TruthAtStart { qdd, wrenches, object_acceleration, schur_condition_estimate, schur, grasp_residual };
        Ok(Self { qd0, reference, internal, controller, tau_hold, truth })
    }
}

/// `(xyz, rpy)` of a pose, rpy fixed-axis X-Y-Z as in URDF (`R = Rz(yaw)·Ry(pitch)·Rx(roll)`).
pub fn xyz_rpy(x: &Se3) -> ([f64; 3], [f64; 3]) {
    let (r, p, y) = Rotation3::from_matrix_unchecked(x.rotation).euler_angles();
    ([x.translation.x, x.translation.y, x.translation.z], [r, p, y])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rpy_round_trips_through_se3() {
        let x = Se3::from_xyz_rpy([0.1, -0.2, 0.3], [0.4, -0.5, 2.5]);
        let (xyz, rpy) = xyz_rpy(&x);
        let y = Se3::from_xyz_rpy(xyz, rpy);
        assert!((x.rotation - y.rotation).abs().max() < 1e-12);
        assert!((x.translation - y.translation).abs().max() < 1e-15);
    }
}
