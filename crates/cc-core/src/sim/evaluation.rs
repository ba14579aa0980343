//! One evaluation of the simulator's truth at its current state ([`Simulator::evaluate`]):
//! every value of the same state, the motion / internal split by the chain's own
//! distribution.

use nalgebra::{DVector, Vector6};

use super::{GraspError, Simulator, mechanical_energy_from_mass_matrices};
use crate::arm::data::ArmData;
use crate::spatial::Se3;

/// The truth's forward dynamics (eq. 48–50, 14) at the simulator's current state under the
/// torque of the last [`Simulator::evaluate`], with the stabilisation the integrator uses.
/// World axes; wrenches `[f; n]` on the object at the tool points, 6 per arm.
#[derive(Debug, Clone, Copy)]
pub struct Evaluation<'a> {
    pub(super) sim: &'a Simulator,
}

impl<'a> Evaluation<'a> {
    /// `q̈` (N): physical, independent of the distribution.
    pub fn qdd(&self) -> &'a DVector<f64> {
        &self.sim.data.qdd
    }
    /// The true contact wrenches `f_ci` (6k, eq. 14): physical.
    pub fn wrenches(&self) -> &'a DVector<f64> {
        &self.sim.data.wrenches
    }
    /// The motion-inducing part `Φ_user Y` (6k) by the chain's own distribution
    /// ([`Simulator::split_distribution`]) — [`crate::chain::forward_dynamics`]'s `ΦY` with it.
    pub fn motion_wrenches(&self) -> &'a DVector<f64> {
        &self.sim.data.motion_wrenches
    }
    /// The internal part `(I − Φ_user L) f` (6k) — [`crate::chain::forward_dynamics`]'s `Ψε`
    /// with the chain's own distribution, for any Ψ.
    pub fn internal_wrenches(&self) -> &'a DVector<f64> {
        &self.sim.data.internal_wrenches
    }
    /// ε (6(k−1)) of the truth's Φ and Ψ (Example 1, Ψ of eq. 13): `ε_j = L_{j+1} f_{c,j+1}`,
    /// arm j+1's wrench moved to the CoM (eq. 7–8). It is the chain's own ε only when the chain
    /// uses that same distribution; `ε = M f` for the chain's `M` follows from
    /// [`Evaluation::wrenches`].
    pub fn eps(&self) -> &'a DVector<f64> {
        &self.sim.data.eps
    }
    /// `Y = L f` (eq. 5).
    pub fn y(&self) -> &'a Vector6<f64> {
        &self.sim.data.y
    }
    /// The object acceleration `[v̇_c; ω̇_c]`.
    pub fn object_acceleration(&self) -> &'a Vector6<f64> {
        &self.sim.data.object_acceleration
    }
    /// `X_W_obj`, the object pose implied by arm 1.
    pub fn object_pose(&self) -> &'a Se3 {
        &self.sim.data.object_pose
    }
    /// The object twist `[v_c; ω_c]`.
    pub fn object_twist(&self) -> &'a Vector6<f64> {
        &self.sim.data.dist.object_twist
    }
    /// A lower bound of cond(A D⁻¹ Aᵀ) (eq. 50).
    pub fn schur_condition_estimate(&self) -> f64 {
        self.sim.data.schur_condition_estimate
    }
    /// The per-arm terms at this state (kinematics, `D_i`, `C_i`, `J_iw`, `J̇_iq̇_i`).
    pub fn arms(&self) -> &'a [ArmData] {
        &self.sim.data.arms
    }
    /// The grasp error (from the stabilisation's error vector when Baumgarte is on, else from
    /// the kinematics).
    pub fn grasp_error(&self) -> GraspError {
        self.sim.grasp_error_of_last_stage()
    }
    /// `A q̇` (6(k−1), eq. 38): with the truth's Ψ of eq. (13), the rate of the grasp error,
    /// `[v; ω]` of the object as carried by arm j+1 minus as carried by arm 1.
    pub fn constraint_rate(&self) -> &'a [f64] {
        self.sim.stage.a_qdot()
    }
    /// `(E − E(0) − ∫τᵀq̇, E)`, J, from this state's per-arm terms (no extra dynamics
    /// evaluation).
    pub fn energy_balance(&self) -> (f64, f64) {
        let sim = self.sim;
        let e = mechanical_energy_from_mass_matrices(&sim.truth, &sim.data, sim.evaluated_qd.as_slice());
        (e - sim.energy0 - sim.work, e)
    }
    /// What a log records of this state.
    pub fn state(&self) -> TruthState<'a> {
        let d = &self.sim.data;
        TruthState {
            arms: &d.arms,
            object_pose: &d.object_pose,
            object_twist: &d.dist.object_twist,
            wrenches: &d.wrenches,
            motion_wrenches: &d.motion_wrenches,
            internal_wrenches: &d.internal_wrenches,
        }
    }
}

/// The truth's state at one instant, as a sink records it
/// ([`Evaluation::state`] in a run). World axes; wrenches `[f; n]` on the object at
/// the tool points, 6 per arm.
#[derive(Debug, Clone, Copy)]
pub struct TruthState<'a> {
    /// Each arm's body and tool poses (`arms[i].o_m_i`, `o_m_tool`; a sink places the frames
    /// from them, e.g. by [`crate::arm::kinematics::update_frame_poses`]).
    pub arms: &'a [ArmData],
    /// `X_W_obj`.
    pub object_pose: &'a Se3,
    /// `[v_c; ω_c]`.
    pub object_twist: &'a Vector6<f64>,
    /// The true contact wrenches (6k).
    pub wrenches: &'a DVector<f64>,
    /// Their motion-inducing part (6k).
    pub motion_wrenches: &'a DVector<f64>,
    /// Their internal part (6k).
    pub internal_wrenches: &'a DVector<f64>,
}
