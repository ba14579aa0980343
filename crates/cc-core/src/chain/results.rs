//! The typed results of the closed-chain entry points: what each call computed, for the state
//! it was called with, and nothing else.
//!
//! [`ClosedChainData`] is the workspace; its buffers are private. Each entry point records
//! which of its parts it filled ([`Current`]) and hands out a borrowed view of them:
//!
//! | entry point | returns | also current |
//! |---|---|---|
//! | [`joint_space_model`](crate::chain::joint_space_model) | [`JointSpaceModel`] (eq. 36–47) | the per-arm terms |
//! | [`forward_dynamics`](crate::chain::forward_dynamics) | [`ForwardDynamics`] (eq. 48–50, 14) | the per-arm terms; the joint-space model when the solve assembled it |
//!
//! A view borrows the workspace, so it cannot outlive the next call; and
//! [`ClosedChainData::joint_space`] / [`ClosedChainData::solution`] return `None` for a part
//! the last call did not compute — e.g. after a forward dynamics solved arm by arm (the
//! model's [`BlockStructure::solves_per_arm`](crate::chain::BlockStructure::solves_per_arm)),
//! which never forms `D`, `A`, `Φ` or `Ψ`.

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector6};

use crate::arm::data::ArmData;
use crate::chain::distribution::DistributionData;
use crate::chain::grasp::GraspLever;
use crate::chain::joint_space::ClosedChainData;
use crate::spatial::Se3;

/// Which parts of a [`ClosedChainData`] belong to the state of its last call.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct Current {
    /// The per-arm terms (`arms`), the grasp levers, the object pose, `K_c` and the object twist.
    pub arms: bool,
    /// Every term of the joint-space model (eq. 36–47), `D`, `L`, `Φ`, `Ψ` and rates included.
    pub joint_space: bool,
    /// `q̈`, `ε`, `Y`, the object acceleration, the wrenches and the condition estimate.
    pub solution: bool,
    /// The factors of the assembled solve: `chol_d`, `D⁻¹Aᵀ`, `chol_schur`.
    pub factors: bool,
}

impl ClosedChainData {
    /// The per-arm terms (kinematics, `D_i`, `C_i`, `J_iw`, `J̇_iq̇_i`) of the last call, `None`
    /// before one (or after the workspaces were lent out).
    pub fn arms(&self) -> Option<&[ArmData]> {
        self.current.arms.then_some(self.arms.as_slice())
    }

    /// The joint-space model of the last call when it formed all of it
    /// ([`joint_space_model`](crate::chain::joint_space_model), or a forward dynamics that
    /// assembled `D` and `A`).
    pub fn joint_space(&self) -> Option<JointSpaceModel<'_>> {
        self.current.joint_space.then_some(JointSpaceModel { data: self })
    }

    /// The forward-dynamics solution of the last call, when it was a forward dynamics.
    pub fn solution(&self) -> Option<ForwardDynamics<'_>> {
        self.current.solution.then_some(ForwardDynamics { data: self })
    }

    /// A view of the joint-space model, after the caller has made it current.
    pub(crate) fn joint_space_view(&self) -> JointSpaceModel<'_> {
        debug_assert!(self.current.joint_space);
        JointSpaceModel { data: self }
    }

    /// A view of the solution, after the caller has made it current.
    pub(crate) fn solution_view(&self) -> ForwardDynamics<'_> {
        debug_assert!(self.current.solution);
        ForwardDynamics { data: self }
    }
}

/// The joint-space model of the closed chain at one state (report §4, eq. 36–47), every term
/// current. World axes; `N` joints, `k` arms.
#[derive(Debug, Clone, Copy)]
pub struct JointSpaceModel<'a> {
    data: &'a ClosedChainData,
}

impl<'a> JointSpaceModel<'a> {
    /// Per-arm terms: kinematics with world inertias, `D_i`, `C_i` (RNEA at `q̈ = 0`, with
    /// gravity), `J_iw`, `J̇_iq̇_i`.
    pub fn arms(&self) -> &'a [ArmData] {
        &self.data.arms
    }
    /// The grasp levers `ʷr_i` and tool twists (eq. 7–8), one per arm.
    pub fn grasp(&self) -> &'a [GraspLever] {
        &self.data.grasp
    }
    /// `L, Φ, Ψ` and their rates (eq. 7–31), and the object twist.
    pub fn distribution(&self) -> &'a DistributionData {
        &self.data.dist
    }
    /// `X_W_obj`: the object pose implied by arm 1.
    pub fn object_pose(&self) -> &'a Se3 {
        &self.data.object_pose
    }
    /// The object twist `ν_c = ΦᵀJq̇` (eq. 36), `[v_c; ω_c]`.
    pub fn object_twist(&self) -> &'a Vector6<f64> {
        &self.data.dist.object_twist
    }
    /// `K_c`: the object's inertia about its CoM, world axes.
    pub fn k_c(&self) -> &'a Matrix3<f64> {
        &self.data.k_c
    }
    /// `Λ = blockdiag(m_c I, K_c)` (eq. 5).
    pub fn lambda(&self) -> &'a Matrix6<f64> {
        &self.data.lambda
    }
    /// `J = blockdiag(J_1w, …, J_kw)` (6k×N, eq. 36).
    pub fn j(&self) -> &'a DMatrix<f64> {
        &self.data.j
    }
    /// `J q̇`: the stacked tool twists (6k).
    pub fn j_qdot(&self) -> &'a DVector<f64> {
        &self.data.j_qdot
    }
    /// `J̇ q̇` stacked (6k).
    pub fn jdot_qdot(&self) -> &'a DVector<f64> {
        &self.data.jdot_qdot
    }
    /// `ΦᵀJ` (6×N): the object twist per joint rate (eq. 36).
    pub fn phi_t_j(&self) -> &'a DMatrix<f64> {
        &self.data.phi_t_j
    }
    /// `ΦᵀJ̇q̇ + Φ̇ᵀJq̇`: the object acceleration at `q̈ = 0` (eq. 41).
    pub fn object_bias(&self) -> &'a Vector6<f64> {
        &self.data.object_bias
    }
    /// `[−m_c g; Ω_c K_c ω_c]` (eq. 5).
    pub fn y_bias(&self) -> &'a Vector6<f64> {
        &self.data.y_bias
    }
    /// `D` (N×N, eq. 43).
    pub fn d(&self) -> &'a DMatrix<f64> {
        &self.data.d
    }
    /// `C` (N, eq. 44).
    pub fn c(&self) -> &'a DVector<f64> {
        &self.data.c
    }
    /// `H_m q̇` (N, eq. 45).
    pub fn hm_qdot(&self) -> &'a DVector<f64> {
        &self.data.hm_qdot
    }
    /// `H_v` (N, eq. 46).
    pub fn hv(&self) -> &'a DVector<f64> {
        &self.data.hv
    }
    /// `A = ΨᵀJ` (6(k−1)×N, eq. 38).
    pub fn a(&self) -> &'a DMatrix<f64> {
        &self.data.a
    }
    /// `Ȧ q̇` (6(k−1), eq. 47).
    pub fn adot_qdot(&self) -> &'a DVector<f64> {
        &self.data.adot_qdot
    }
}

/// The forward dynamics of the closed chain at one state and torque (eq. 48–50, 14), every
/// value current. World axes; wrenches `[f; n]` on the object at the tool points, 6 per arm.
#[derive(Debug, Clone, Copy)]
pub struct ForwardDynamics<'a> {
    data: &'a ClosedChainData,
}

impl<'a> ForwardDynamics<'a> {
    /// `q̈` (N, eq. 48).
    pub fn qdd(&self) -> &'a DVector<f64> {
        &self.data.qdd
    }
    /// `ε` (6(k−1), eq. 50) of the model's distribution: `f = ΦY + Ψε`.
    pub fn eps(&self) -> &'a DVector<f64> {
        &self.data.eps
    }
    /// `Y = Λ ν̇_c + [−m_c g; Ω_c K_c ω_c]` (eq. 5) at the computed acceleration (`= L f`).
    pub fn y(&self) -> &'a Vector6<f64> {
        &self.data.y
    }
    /// The object acceleration `ν̇_c = [v̇_c; ω̇_c]`.
    pub fn object_acceleration(&self) -> &'a Vector6<f64> {
        &self.data.object_acceleration
    }
    /// The true contact wrenches `f = ΦY + Ψε` (6k, eq. 14): `f_ci` on the object at tool i.
    /// Independent of the distribution.
    pub fn wrenches(&self) -> &'a DVector<f64> {
        &self.data.wrenches
    }
    /// The motion-inducing part `ΦY` (6k) by the model's distribution.
    pub fn motion_wrenches(&self) -> &'a DVector<f64> {
        &self.data.motion_wrenches
    }
    /// The internal part `Ψε` (6k) by the model's distribution.
    pub fn internal_wrenches(&self) -> &'a DVector<f64> {
        &self.data.internal_wrenches
    }
    /// A lower bound of cond(A D⁻¹ Aᵀ) from its Cholesky factor (eq. 50).
    pub fn schur_condition_estimate(&self) -> f64 {
        self.data.schur_condition_estimate
    }
}
