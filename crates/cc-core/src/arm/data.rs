//! The per-arm workspace (Pinocchio's `Data`): every buffer the algorithms write, sized once.

use nalgebra::{DMatrix, DVector, Matrix6xX, Vector6};

use crate::arm::model::ArmModel;
use crate::spatial::{Force, Motion, Se3, SpatialInertia};

/// Workspace and results for one [`ArmModel`]. Create it once with [`ArmData::new`]; no
/// algorithm allocates afterwards.
///
/// All spatial quantities are in world axes; motions and forces are taken at the world origin
/// (see [`crate::spatial`]).
#[derive(Debug, Clone)]
pub struct ArmData {
    /// `X_W_i`: world pose of each body frame (after forward kinematics).
    pub o_m_i: Vec<Se3>,
    /// `X_W_tool`: world pose of the tool frame.
    pub o_m_tool: Se3,
    /// Motion subspace of each joint: `[p × z; z]` (revolute) or `[z; 0]` (prismatic).
    pub s: Vec<Motion>,
    /// World-frame spatial inertia of each body (after
    /// [`crate::arm::kinematics::world_inertias`], which RNEA, CRBA and the energies run).
    pub inertia: Vec<SpatialInertia>,
    /// Spatial velocity of each body.
    pub v: Vec<Motion>,
    /// Spatial acceleration of each body (gravity included as a base acceleration in RNEA).
    pub a: Vec<Motion>,
    /// Force transmitted through each joint (RNEA backward pass), about the origin.
    pub f: Vec<Force>,
    /// Composite-body inertias (CRBA).
    pub composite: Vec<SpatialInertia>,
    /// Joint torques from the last RNEA (length N).
    pub tau: DVector<f64>,
    /// Joint-space inertia matrix `D(q)` from the last CRBA (N×N, both triangles filled).
    pub mass_matrix: DMatrix<f64>,
    /// Tool Jacobian `J_iw` (6×N, linear rows first, world axes, tool point).
    pub jacobian: Matrix6xX<f64>,
    /// `J̇ q̇`: classical acceleration of the tool point and angular acceleration at `q̈ = 0`.
    pub jdot_qdot: Vector6<f64>,
    /// Twist of the tool `[v_tool; ω]`, world axes, from the last velocity pass.
    pub tool_twist: Vector6<f64>,
    /// World poses of every frame of the model, in [`ArmModel::frames`] order.
    pub frame_poses: Vec<Se3>,
    /// `inertia` belongs to the last forward kinematics.
    pub(crate) inertia_current: bool,
    /// `(sin q_i, cos q_i)` of the last forward kinematics (scratch).
    pub(crate) sin_cos: Vec<(f64, f64)>,
}

impl ArmData {
    /// A workspace sized for `model`.
    pub fn new(model: &ArmModel) -> Self {
        let n = model.dof();
        Self {
            o_m_i: vec![Se3::identity(); n],
            o_m_tool: Se3::identity(),
            s: vec![Motion::ZERO; n],
            inertia: vec![SpatialInertia::ZERO; n],
            v: vec![Motion::ZERO; n],
            a: vec![Motion::ZERO; n],
            f: vec![Force::ZERO; n],
            composite: vec![SpatialInertia::ZERO; n],
            tau: DVector::zeros(n),
            mass_matrix: DMatrix::zeros(n, n),
            jacobian: Matrix6xX::zeros(n),
            jdot_qdot: Vector6::zeros(),
            tool_twist: Vector6::zeros(),
            frame_poses: vec![Se3::identity(); model.frames().len()],
            inertia_current: false,
            sin_cos: vec![(0.0, 1.0); n],
        }
    }

    /// Copies every result and workspace of `other`, a workspace of an equal model, without
    /// allocating. Sizes must match (`other` made by [`ArmData::new`] for a model with as many
    /// joints and frames); extra entries on either side are left alone.
    pub fn copy_from(&mut self, other: &ArmData) {
        fn copy<T: Copy>(dst: &mut [T], src: &[T]) {
            let n = dst.len().min(src.len());
            dst[..n].copy_from_slice(&src[..n]);
        }
        copy(&mut self.o_m_i, &other.o_m_i);
        self.o_m_tool = other.o_m_tool;
        copy(&mut self.s, &other.s);
        copy(&mut self.inertia, &other.inertia);
        copy(&mut self.v, &other.v);
        copy(&mut self.a, &other.a);
        copy(&mut self.f, &other.f);
        copy(&mut self.composite, &other.composite);
        copy(self.tau.as_mut_slice(), other.tau.as_slice());
        copy(self.mass_matrix.as_mut_slice(), other.mass_matrix.as_slice());
        copy(self.jacobian.as_mut_slice(), other.jacobian.as_slice());
        self.jdot_qdot = other.jdot_qdot;
        self.tool_twist = other.tool_twist;
        copy(&mut self.frame_poses, &other.frame_poses);
        self.inertia_current = other.inertia_current;
        copy(&mut self.sin_cos, &other.sin_cos);
    }
}
