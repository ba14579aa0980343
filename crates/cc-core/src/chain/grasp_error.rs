//! The grasp error of the closed chain: how far the object poses implied by the arms are
//! apart (DESIGN §5). With Ψ of eq. (13), `A q̇` (eq. 38) is exactly its rate, which is what
//! the simulator's Baumgarte stabilisation acts on.

use nalgebra::DVector;

use crate::chain::joint_space::ClosedChainData;
use crate::chain::model::ClosedChainModel;

/// Grasp error of the current state: the largest translation (m) and rotation (rad) between the
/// object pose implied by arm 1 and by any other arm.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GraspError {
    /// m.
    pub translation: f64,
    /// rad.
    pub rotation: f64,
}

/// `e_j = [p_obj(j+1) − p_obj(1); log(R_obj(j+1) R_obj(1)ᵀ)]` stacked (6(k−1)), after the per-arm terms
/// (any entry point of [`crate::chain`]).
pub fn grasp_error_vector(model: &ClosedChainModel, data: &ClosedChainData, out: &mut DVector<f64>) {
    // The object pose implied by arm 1 is the model's object pose.
    let x1 = data.object_pose;
    for j in 1..model.k() {
        let xj = data.arms[j].o_m_tool.compose(&model.grasps()[j].x_tool_object);
        let e = x1.error_to(&xj);
        out.fixed_rows_mut::<6>(6 * (j - 1)).copy_from(&e);
    }
}

/// The largest translation and rotation of a stacked grasp error (of [`grasp_error_vector`]).
pub(crate) fn grasp_error_from_vector(e: &DVector<f64>) -> GraspError {
    let mut g = GraspError::default();
    for ej in e.as_slice().chunks_exact(6) {
        g.translation = g.translation.max((ej[0] * ej[0] + ej[1] * ej[1] + ej[2] * ej[2]).sqrt());
        g.rotation = g.rotation.max((ej[3] * ej[3] + ej[4] * ej[4] + ej[5] * ej[5]).sqrt());
    }
    g
}

/// The largest grasp error over the arms, after the per-arm terms (any entry point).
pub fn grasp_error_of(model: &ClosedChainModel, data: &ClosedChainData) -> GraspError {
    let x1 = data.arms[0].o_m_tool.compose(&model.grasps()[0].x_tool_object);
    let mut g = GraspError::default();
    for j in 1..model.k() {
        let xj = data.arms[j].o_m_tool.compose(&model.grasps()[j].x_tool_object);
        let e = x1.error_to(&xj);
        g.translation = g.translation.max(e.fixed_rows::<3>(0).norm());
        g.rotation = g.rotation.max(e.fixed_rows::<3>(3).norm());
    }
    g
}
