//! Forward dynamics of the closed chain (report §4, eq. 47–51): `q̈` and `ε` from `τ` through
//! the structure of the KKT system (Cholesky of `D`, then the Schur complement `A D⁻¹ Aᵀ`),
//! the object's acceleration and `Y`, and the true contact wrenches `f = ΦY + Ψε` (eq. 14)
//! with their motion-inducing and internal parts; and the analysis forms of eq. (49)–(51).

use nalgebra::{DMatrix, DVector, Vector6};

use crate::chain::grasp::GraspLever;
use crate::chain::joint_space::{ClosedChainData, joint_space_model_unchecked};
use crate::chain::model::ClosedChainModel;
use crate::error::{DynamicsError, check_vector};
use crate::math::linalg::{
    cholesky_condition_estimate, cholesky_in_place, cholesky_solve_columns, cholesky_solve_in_place,
    cholesky_solve_slice, dot,
};

/// `ΦY` (6k) for load shares `c`: `c_i L_i⁻¹ Y` per arm (eq. 14, 25–28).
pub(crate) fn shares_motion_wrenches(c: &[f64], grasp: &[GraspLever], y: &Vector6<f64>, out: &mut DVector<f64>) {
    for ((block, gi), ci) in out.as_mut_slice().chunks_exact_mut(6).zip(grasp).zip(c) {
        block.copy_from_slice(&gi.l_inv_times(y.as_slice(), *ci));
    }
}

/// `Ψε` (6k) for Ψ of eq. (13): `L_{j+1}⁻¹ ε_j` on arm j+1 and `−L_1⁻¹ Σ_j ε_j` on arm 1.
pub(crate) fn eq13_internal_wrenches(grasp: &[GraspLever], eps: &DVector<f64>, out: &mut DVector<f64>) {
    let mut sum = [0.0; 6];
    let out = out.as_mut_slice();
    for (j, e) in eps.as_slice().chunks_exact(6).enumerate() {
        for (s, v) in sum.iter_mut().zip(e) {
            *s += v;
        }
        out[6 * (j + 1)..6 * (j + 2)].copy_from_slice(&grasp[j + 1].l_inv_times(e, 1.0));
    }
    out[..6].copy_from_slice(&grasp[0].l_inv_times(&sum, -1.0));
}

/// Forward dynamics of the closed chain (eq. 48), solved through its structure: Cholesky of
/// `D`, then the 6(k−1)×6(k−1) Schur complement `A D⁻¹ Aᵀ` (eq. 49–50). Fills `data.qdd`,
/// `data.eps`, the object acceleration, `Y`, and the true contact wrenches
/// `f = ΦY + Ψε` with their motion-inducing and internal parts.
pub fn forward_dynamics(
    model: &ClosedChainModel,
    data: &mut ClosedChainData,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<(), DynamicsError> {
    check_vector("q", q, model.dof)?;
    check_vector("qd", qd, model.dof)?;
    check_vector("tau", tau, model.dof)?;
    joint_space_model_unchecked(model, data, q, qd);
    solve_after_model(model, data, tau)
}

/// Eq. (48)–(50) and the wrenches, after [`joint_space_model`](crate::chain::joint_space_model): fills `qdd`, `eps`, the
/// factors `chol_d`, `chol_schur`, `D⁻¹Aᵀ`, the condition estimate, the object acceleration,
/// `Y` and the wrenches. `D` is factored block by block when the model's distribution makes it
/// block-diagonal ([`ClosedChainModel::structure`]); the results are the dense path's.
pub fn solve_after_model(
    model: &ClosedChainModel,
    data: &mut ClosedChainData,
    tau: &[f64],
) -> Result<(), DynamicsError> {
    let (n, m) = (model.dof, model.constraint_dim());
    factor_and_forward(model, data, tau)?;
    // Back: D⁻¹Aᵀ and z = D⁻¹ rhs.
    let w = data.work.as_mut_slice();
    model.structure.back_many(data.chol_d.as_slice(), w, m + 1);
    data.d_inv_at.as_mut_slice().copy_from_slice(&w[..n * m]);
    data.rhs.as_mut_slice().copy_from_slice(&w[n * m..]);
    cholesky_in_place(&mut data.chol_schur).map_err(|pivot| DynamicsError::SingularConstraint { pivot })?;
    data.schur_condition_estimate = cholesky_condition_estimate(&data.chol_schur);
    // ε = (AD⁻¹Aᵀ)⁻¹ (A z + Ȧq̇); q̈ = z − D⁻¹Aᵀ ε.
    cholesky_solve_slice(data.chol_schur.as_slice(), m, data.r.as_mut_slice());
    data.eps.as_mut_slice().copy_from_slice(data.r.as_slice());
    let qdd = data.qdd.as_mut_slice();
    qdd.copy_from_slice(data.rhs.as_slice());
    for (col, e) in data.d_inv_at.as_slice().chunks_exact(n).zip(data.eps.iter()) {
        for (x, v) in qdd.iter_mut().zip(col) {
            *x -= v * e;
        }
    }
    wrenches_after_solve(model, data);
    Ok(())
}

/// The object acceleration `ΦᵀJq̈ + bias`, `Y = Λ ν̇ + y_bias` and the wrenches `f = ΦY + Ψε`
/// (eq. 14) with their two parts, after `qdd` and `eps` are solved.
fn wrenches_after_solve(model: &ClosedChainModel, data: &mut ClosedChainData) {
    let mut acc = data.object_bias;
    acc.gemv(1.0, &data.phi_t_j, &data.qdd, 1.0);
    data.object_acceleration = acc;
    data.y = data.lambda * acc + data.y_bias;
    match model.structure.shares_with_eq13() {
        Some(c) => {
            shares_motion_wrenches(c, &data.grasp, &data.y, &mut data.motion_wrenches);
            eq13_internal_wrenches(&data.grasp, &data.eps, &mut data.internal_wrenches);
        }
        None => {
            data.motion_wrenches.gemv(1.0, &data.dist.phi, &data.y, 0.0);
            data.internal_wrenches.gemv(1.0, &data.dist.psi, &data.eps, 0.0);
        }
    }
    data.wrenches.copy_from(&data.motion_wrenches);
    data.wrenches += &data.internal_wrenches;
}

/// The common first half of the solves: `chol_d` ← the Cholesky factor of `D`; `work` ←
/// `[L⁻¹Aᵀ, L⁻¹(τ − C − H_m q̇ − H_v)]` (one forward sweep); `chol_schur` ← `A D⁻¹ Aᵀ = YᵀY`
/// (both triangles, unfactored); `r` ← `A D⁻¹ rhs + Ȧq̇ = Yᵀy + Ȧq̇`.
fn factor_and_forward(model: &ClosedChainModel, data: &mut ClosedChainData, tau: &[f64]) -> Result<(), DynamicsError> {
    let (n, m) = (model.dof, model.constraint_dim());
    let w = data.work.as_mut_slice();
    let a = data.a.as_slice();
    let (at, rhs) = w.split_at_mut(n * m);
    for (r, col) in at.chunks_exact_mut(n).enumerate() {
        for (c, v) in col.iter_mut().enumerate() {
            *v = a[c * m + r];
        }
    }
    for (i, v) in rhs.iter_mut().enumerate() {
        *v = tau[i] - data.c[i] - data.hm_qdot[i] - data.hv[i];
    }
    data.chol_d.as_mut_slice().copy_from_slice(data.d.as_slice());
    model.structure.factor(&mut data.chol_d).map_err(|pivot| DynamicsError::SingularInertia { pivot })?;
    model.structure.forward_many(data.chol_d.as_slice(), w, m + 1);
    let s = data.chol_schur.as_mut_slice();
    let y = &w[n * m..];
    for c in 0..m {
        let y_c = &w[c * n..c * n + n];
        for r in c..m {
            let v = dot(&w[r * n..r * n + n], y_c);
            s[c * m + r] = v;
            s[r * m + c] = v;
        }
        data.r[c] = dot(y_c, y) + data.adot_qdot[c];
    }
    Ok(())
}

/// `Δ = I − Aᵀ(AD⁻¹Aᵀ)⁻¹AD⁻¹` (eq. 51), N×N, idempotent with rank `N − 6(k−1)`, after
/// [`forward_dynamics`] (it reuses the factors). Allocates: for analysis.
pub fn delta(model: &ClosedChainModel, data: &ClosedChainData) -> DMatrix<f64> {
    let mut x = data.d_inv_at.transpose(); // A D⁻¹
    cholesky_solve_columns(&data.chol_schur, &mut x); // (AD⁻¹Aᵀ)⁻¹ A D⁻¹
    DMatrix::identity(model.dof, model.dof) - data.a.transpose() * x
}

/// `q̈` by eq. (49), `D⁻¹Δ(τ − C − H_m q̇ − H_v) − D⁻¹Aᵀ(AD⁻¹Aᵀ)⁻¹Ȧq̇`, after
/// [`forward_dynamics`] with the same `τ`. Equal to `data.qdd`; for analysis.
pub fn qdd_eq49(model: &ClosedChainModel, data: &ClosedChainData, tau: &[f64]) -> DVector<f64> {
    let rhs = DVector::from_column_slice(tau) - &data.c - &data.hm_qdot - &data.hv;
    let mut t = delta(model, data) * rhs;
    cholesky_solve_in_place(&data.chol_d, &mut t);
    let mut s_inv = data.adot_qdot.clone();
    cholesky_solve_in_place(&data.chol_schur, &mut s_inv);
    t - &data.d_inv_at * s_inv
}

/// `ε` by eq. (50) — equal to `data.eps`; for analysis.
pub fn eps_eq50(data: &ClosedChainData, tau: &[f64]) -> DVector<f64> {
    let mut rhs = DVector::from_column_slice(tau) - &data.c - &data.hm_qdot - &data.hv;
    cholesky_solve_in_place(&data.chol_d, &mut rhs);
    let mut r = &data.a * rhs + &data.adot_qdot;
    cholesky_solve_in_place(&data.chol_schur, &mut r);
    r
}
