//! The tool Jacobian `J_iw` (eq. 2, 35) and the acceleration bias `J̇ q̇`.
//!
//! `J_iw` is 6×N, linear rows first, world axes, at the tool point (Pinocchio's
//! `LOCAL_WORLD_ALIGNED`): `[v_tool; ω] = J_iw q̇`. Column `j` is the velocity of the tool point
//! from `S_j`: `[S_j,v + S_j,ω × p_tool; S_j,ω]`.

use nalgebra::{Matrix6xX, Vector6};

use crate::arm::data::ArmData;
use crate::arm::kinematics::{forward_kinematics, forward_kinematics_unchecked};
use crate::arm::model::ArmModel;
use crate::error::{InputError, check_result, check_vector};
use crate::spatial::Motion;

/// `J_iw(q)`, result in `data.jacobian`.
pub fn jacobian<'a>(model: &ArmModel, data: &'a mut ArmData, q: &[f64]) -> Result<&'a Matrix6xX<f64>, InputError> {
    forward_kinematics(model, data, q)?;
    jacobian_after_fk(model, data);
    check_result("jacobian: J", data.jacobian.as_slice())?;
    Ok(&data.jacobian)
}

/// [`jacobian`] after forward kinematics.
pub fn jacobian_after_fk(model: &ArmModel, data: &mut ArmData) {
    let p = data.o_m_tool.translation;
    for j in 0..model.dof() {
        let s = &data.s[j];
        let v = s.point_velocity(&p);
        let mut col = data.jacobian.column_mut(j);
        col[0] = v.x;
        col[1] = v.y;
        col[2] = v.z;
        col[3] = s.w.x;
        col[4] = s.w.y;
        col[5] = s.w.z;
    }
}

/// `J̇ q̇` (6-vector): `[p̈_tool; ω̇]` at `q̈ = 0` without gravity — the classical acceleration of
/// the tool point, world axes. Also leaves the tool twist in `data.tool_twist`. Result in
/// `data.jdot_qdot`.
pub fn jdot_qdot<'a>(
    model: &ArmModel,
    data: &'a mut ArmData,
    q: &[f64],
    qd: &[f64],
) -> Result<&'a Vector6<f64>, InputError> {
    check_vector("q", q, model.dof())?;
    check_vector("qd", qd, model.dof())?;
    forward_kinematics_unchecked(model, data, q);
    jdot_qdot_after_fk(model, data, qd);
    check_result("jdot_qdot: J̇q̇", data.jdot_qdot.as_slice())?;
    Ok(&data.jdot_qdot)
}

/// [`jdot_qdot`] after forward kinematics: the velocity and bias-acceleration recursion of RNEA
/// without forces, `v_i = v_{i−1} + S_i q̇_i`, `a_i = a_{i−1} + v_i × S_i q̇_i` (`q̈ = 0`, no
/// gravity), which leaves `data.v` and `data.a` as [`crate::arm::rnea::rnea_after_fk`] would.
pub fn jdot_qdot_after_fk(model: &ArmModel, data: &mut ArmData, qd: &[f64]) {
    let (mut v, mut a) = (Motion::ZERO, Motion::ZERO);
    for (((s, &qd_i), v_out), a_out) in data.s.iter().zip(qd).zip(data.v.iter_mut()).zip(data.a.iter_mut()) {
        let vj = s.scale(qd_i);
        v = v.add(&vj);
        a = a.add(&v.cross_motion(&vj));
        *v_out = v;
        *a_out = a;
    }
    jdot_qdot_from_velocity_pass(model, data, false);
}

/// `J̇ q̇` and the tool twist from the body velocities and accelerations that an RNEA pass with
/// `q̈ = 0` left in `data` (e.g. [`crate::arm::rnea::nle`]'s), so the closed-chain model needs one
/// pass for both. With `gravity_included`, the pass had `a_0 = [−g; 0]`, which shifts every
/// spatial acceleration by the same constant; it is removed here.
pub fn jdot_qdot_from_velocity_pass(model: &ArmModel, data: &mut ArmData, gravity_included: bool) {
    let n = model.dof();
    let (v, mut a) = (data.v[n - 1], data.a[n - 1]);
    if gravity_included {
        a.v += model.gravity();
    }
    let p = data.o_m_tool.translation;
    let v_tool = v.point_velocity(&p);
    let acc = a.v + a.w.cross(&p) + v.w.cross(&v_tool);
    data.jdot_qdot = Vector6::new(acc.x, acc.y, acc.z, a.w.x, a.w.y, a.w.z);
    data.tool_twist = Vector6::new(v_tool.x, v_tool.y, v_tool.z, v.w.x, v.w.y, v.w.z);
}

/// `J̇_iw` (6×N) — the time derivative of the tool Jacobian — from the body velocities of an
/// RNEA pass at the same `(q, q̇)` (e.g. [`crate::arm::rnea::nle`]'s), into `out`.
/// Column `j`: with `Ṡ_j = v_j × S_j` and `ṗ_tool` the tool point velocity,
/// `[Ṡ_j,v + Ṡ_j,ω × p + S_j,ω × ṗ; Ṡ_j,ω]`. `J̇ q̇` equals [`jdot_qdot`].
pub fn jacobian_time_derivative_after_velocities(model: &ArmModel, data: &ArmData, out: &mut Matrix6xX<f64>) {
    let n = model.dof();
    let p = data.o_m_tool.translation;
    let p_dot = data.v[n - 1].point_velocity(&p);
    for j in 0..n {
        let s = &data.s[j];
        let sd = data.v[j].cross_motion(s);
        let lin = sd.v + sd.w.cross(&p) + s.w.cross(&p_dot);
        let mut col = out.column_mut(j);
        col[0] = lin.x;
        col[1] = lin.y;
        col[2] = lin.z;
        col[3] = sd.w.x;
        col[4] = sd.w.y;
        col[5] = sd.w.z;
    }
}
