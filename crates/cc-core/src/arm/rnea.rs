//! Recursive Newton–Euler: inverse dynamics `τ = RNEA(q, q̇, q̈)` (the report's eq. 2 for one
//! arm, with `J_iwᵀ f_ci` when a tool wrench is given), `C(q, q̇) = RNEA(q, q̇, 0)` and the gravity
//! torques `RNEA(q, 0, 0)`.
//!
//! The recursion runs on world-frame spatial vectors at the world origin (see
//! [`crate::spatial`]): `v_i = v_{i−1} + S_i q̇_i`, `a_i = a_{i−1} + S_i q̈_i + v_i × S_i q̇_i`,
//! with `a_0 = [−g; 0]` so gravity costs nothing; `f_i = I_i a_i + v_i ×* I_i v_i`; then
//! `F_i = f_i + F_{i+1}` and `τ_i = S_iᵀ F_i`.

use nalgebra::{DVector, Vector6};

use crate::arm::data::ArmData;
use crate::arm::kinematics::{forward_kinematics_with_inertias, world_inertias};
use crate::arm::model::ArmModel;
use crate::error::{InputError, check_result, check_vector};
use crate::spatial::{Force, Motion};

/// `τ = D(q) q̈ + C(q, q̇)` (N-vector, N·m or N), gravity from the model. Result in `data.tau`.
pub fn rnea<'a>(
    model: &ArmModel,
    data: &'a mut ArmData,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> Result<&'a DVector<f64>, InputError> {
    check_inputs(model, q, Some(qd), Some(qdd))?;
    forward_kinematics_with_inertias(model, data, q);
    rnea_after_fk(model, data, Some(qd), Some(qdd), true, None);
    check_result("rnea: tau", data.tau.as_slice())?;
    Ok(&data.tau)
}

/// `τ = D q̈ + C + J_iwᵀ f_c` — eq. (2) for one arm: `f_c` (`[f; n]`, world axes, moment about
/// the tool point) is the wrench the arm applies ON its environment at the tool point, so the
/// arm itself feels `−f_c`.
pub fn rnea_with_tool_wrench<'a>(
    model: &ArmModel,
    data: &'a mut ArmData,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    f_c: &Vector6<f64>,
) -> Result<&'a DVector<f64>, InputError> {
    check_inputs(model, q, Some(qd), Some(qdd))?;
    crate::error::check_finite("f_c", f_c.as_slice())?;
    forward_kinematics_with_inertias(model, data, q);
    rnea_after_fk(model, data, Some(qd), Some(qdd), true, Some(f_c));
    check_result("rnea_with_tool_wrench: tau", data.tau.as_slice())?;
    Ok(&data.tau)
}

/// Nonlinear effects `C(q, q̇) = RNEA(q, q̇, 0)`: Coriolis, centripetal and gravity (eq. 2's
/// `C_i`). Result in `data.tau`.
pub fn nle<'a>(model: &ArmModel, data: &'a mut ArmData, q: &[f64], qd: &[f64]) -> Result<&'a DVector<f64>, InputError> {
    check_inputs(model, q, Some(qd), None)?;
    forward_kinematics_with_inertias(model, data, q);
    rnea_after_fk(model, data, Some(qd), None, true, None);
    check_result("nle: C(q, qd)", data.tau.as_slice())?;
    Ok(&data.tau)
}

/// Gravity torques `G(q) = RNEA(q, 0, 0) = ∂V/∂q`. Result in `data.tau`.
pub fn gravity_torques<'a>(model: &ArmModel, data: &'a mut ArmData, q: &[f64]) -> Result<&'a DVector<f64>, InputError> {
    check_inputs(model, q, None, None)?;
    forward_kinematics_with_inertias(model, data, q);
    rnea_after_fk(model, data, None, None, true, None);
    check_result("gravity_torques: G(q)", data.tau.as_slice())?;
    Ok(&data.tau)
}

fn check_inputs(model: &ArmModel, q: &[f64], qd: Option<&[f64]>, qdd: Option<&[f64]>) -> Result<(), InputError> {
    let n = model.dof();
    check_vector("q", q, n)?;
    if let Some(qd) = qd {
        check_vector("qd", qd, n)?;
    }
    if let Some(qdd) = qdd {
        check_vector("qdd", qdd, n)?;
    }
    Ok(())
}

/// The RNEA passes after [`crate::arm::kinematics::forward_kinematics`] (the world inertias are
/// computed here when they are not current). `None` for `qd` or `qdd` means zero;
/// `gravity = false` drops gravity; `f_c` as in [`rnea_with_tool_wrench`].
/// Leaves body velocities in `data.v`, accelerations in `data.a`, joint forces in `data.f`
/// and torques in `data.tau`.
pub fn rnea_after_fk(
    model: &ArmModel,
    data: &mut ArmData,
    qd: Option<&[f64]>,
    qdd: Option<&[f64]>,
    gravity: bool,
    f_c: Option<&Vector6<f64>>,
) {
    world_inertias(model, data);
    let n = model.dof();
    let g = if gravity { *model.gravity() } else { nalgebra::Vector3::zeros() };
    let mut v_prev = Motion::ZERO;
    let mut a_prev = Motion::new(-g, nalgebra::Vector3::zeros());
    for i in 0..n {
        let s = data.s[i];
        let qd_i = qd.map_or(0.0, |x| x[i]);
        let vj = s.scale(qd_i);
        let v = v_prev.add(&vj);
        let mut a = a_prev.add(&v.cross_motion(&vj));
        if let Some(qdd) = qdd {
            a.add_scaled(&s, qdd[i]);
        }
        let inertia = &data.inertia[i];
        data.f[i] = inertia.mul_motion(&a).add(&v.cross_force(&inertia.mul_motion(&v)));
        data.v[i] = v;
        data.a[i] = a;
        v_prev = v;
        a_prev = a;
    }
    if let Some(fc) = f_c {
        let p = data.o_m_tool.translation;
        let w = Force::from_point(fc.fixed_rows::<3>(0).into_owned(), fc.fixed_rows::<3>(3).into_owned(), &p);
        data.f[n - 1] = data.f[n - 1].add(&w);
    }
    for i in (0..n).rev() {
        if i + 1 < n {
            let child = data.f[i + 1];
            data.f[i] = data.f[i].add(&child);
        }
        data.tau[i] = data.s[i].dot(&data.f[i]);
    }
}
