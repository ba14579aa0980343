//! Forward dynamics of the closed chain (report §4, eq. 47–51): `q̈` and `ε` from `τ` through
//! the structure of the KKT system (Cholesky of `D`, then the Schur complement `A D⁻¹ Aᵀ`),
//! the object's acceleration and `Y`, and the true contact wrenches `f = ΦY + Ψε` (eq. 14)
//! with their motion-inducing and internal parts; and the analysis forms of eq. (49)–(51).
//! The arm-by-arm strategy is `per_arm.rs`.

use nalgebra::{DMatrix, DVector, Vector6};

use crate::chain::grasp::GraspLever;
use crate::chain::grasp_error::grasp_error_vector;
use crate::chain::joint_space::{ClosedChainData, joint_space_model_unchecked};
use crate::chain::model::ClosedChainModel;
use crate::chain::results::ForwardDynamics;
use crate::error::{DynamicsError, InputError, check_vector};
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

/// Forward dynamics of the closed chain (eq. 48) at `(q, q̇, τ)`: `q̈`, `ε` (eq. 50), the object
/// acceleration, `Y` (eq. 5) and the true contact wrenches `f = ΦY + Ψε` (eq. 14) with their
/// motion-inducing and internal parts.
///
/// The KKT system is solved through its structure — Cholesky of `D`, then the 6(k−1)×6(k−1)
/// Schur complement `A D⁻¹ Aᵀ` (eq. 49–50) — by one of two strategies chosen from the model's
/// [`BlockStructure`](crate::chain::BlockStructure), with the same results to rounding:
/// arm by arm without forming `D` or `A` when it
/// [`solves_per_arm`](crate::chain::BlockStructure::solves_per_arm) (Example 1 with Ψ of
/// eq. 13; `chain/per_arm.rs`), else assembled (`D` factored block by block when it is
/// block-diagonal). After the assembled route [`ClosedChainData::joint_space`] is current too.
pub fn forward_dynamics<'d>(
    model: &ClosedChainModel,
    data: &'d mut ClosedChainData,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<ForwardDynamics<'d>, DynamicsError> {
    check_vector("q", q, model.dof)?;
    check_vector("qd", qd, model.dof)?;
    check_vector("tau", tau, model.dof)?;
    solve_by_strategy(model, data, q, qd, tau, None)?;
    Ok(data.solution_view())
}

/// Baumgarte stabilisation of the grasps (DESIGN §5): eq. (47) becomes
/// `A q̈ + Ȧ q̇ = −2ζω₀ A q̇ − ω₀² e`, with `e` the grasp error vector
/// ([`grasp_error_vector`]) whose rate `A q̇` is with Ψ of eq. (13).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Baumgarte {
    /// Natural frequency ω₀, rad/s.
    pub omega0: f64,
    /// Damping ratio ζ.
    pub zeta: f64,
}

/// [`forward_dynamics`] with [`Baumgarte`] stabilisation — what an integrator of the closed
/// chain uses to keep the grasps from drifting (the simulator's truth). Needs Ψ of eq. (13)
/// without a post-multiplier ([`BlockStructure::psi_eq13`](crate::chain::BlockStructure::psi_eq13)),
/// whose `A q̇` is the rate of `e`. The same two strategies as [`forward_dynamics`].
pub fn forward_dynamics_stabilised<'d>(
    model: &ClosedChainModel,
    data: &'d mut ClosedChainData,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    baumgarte: Baumgarte,
) -> Result<ForwardDynamics<'d>, DynamicsError> {
    check_vector("q", q, model.dof)?;
    check_vector("qd", qd, model.dof)?;
    check_vector("tau", tau, model.dof)?;
    if !model.structure.psi_eq13() {
        return Err(DynamicsError::Unsupported {
            what: "Baumgarte stabilisation",
            reason: "it needs Ψ of eq. (13) without a post-multiplier (its A q̇ is the grasp-error rate)",
        });
    }
    solve_by_strategy(model, data, q, qd, tau, Some(baumgarte))?;
    Ok(data.solution_view())
}

/// The one solve behind [`forward_dynamics`] and [`forward_dynamics_stabilised`]: arm by arm when
/// the structure [`solves_per_arm`](crate::chain::BlockStructure::solves_per_arm) (and `data`
/// was made for such a model), else assembled. Inputs checked by the caller.
fn solve_by_strategy(
    model: &ClosedChainModel,
    data: &mut ClosedChainData,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    baumgarte: Option<Baumgarte>,
) -> Result<(), DynamicsError> {
    match data.per_arm.take() {
        Some(mut per_arm) if model.structure.solves_per_arm() => {
            let mut e = std::mem::take(&mut data.grasp_error);
            let stabilise = baumgarte.map(|b| (b.omega0, b.zeta));
            let solved = per_arm.accelerations(model, data, (q, qd), tau, stabilise, &mut e);
            data.grasp_error = e;
            if solved.is_ok() {
                per_arm.wrenches(model, data);
            }
            data.per_arm = Some(per_arm);
            solved
        }
        other => {
            data.per_arm = other;
            joint_space_model_unchecked(model, data, q, qd);
            solve_assembled_stabilised(model, data, tau, baumgarte.map(|b| (b.omega0, b.zeta, qd)))
        }
    }
}

/// [`forward_dynamics`] by the assembled route whatever the structure: the joint-space model
/// (eq. 36–47), then the solve with its factors (`chol_d`, `D⁻¹Aᵀ`, `chol_schur`) kept — what
/// the derivatives and the simulator's projections read. Inputs checked by the caller.
pub(crate) fn forward_dynamics_assembled(
    model: &ClosedChainModel,
    data: &mut ClosedChainData,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<(), DynamicsError> {
    joint_space_model_unchecked(model, data, q, qd);
    solve_assembled(model, data, tau)
}

/// The second half of the assembled route: eq. (48)–(50) and the wrenches for `τ`, after
/// [`joint_space_model`](crate::chain::joint_space_model) at the state meant (an error when the
/// workspace holds none). `D` is factored block by block when the model's distribution makes
/// it block-diagonal ([`ClosedChainModel::structure`]); the results are the dense path's.
pub fn solve_after_model<'d>(
    model: &ClosedChainModel,
    data: &'d mut ClosedChainData,
    tau: &[f64],
) -> Result<ForwardDynamics<'d>, DynamicsError> {
    check_vector("tau", tau, model.dof)?;
    if !data.current.joint_space {
        return Err(InputError::NotCurrent { what: "the joint-space model", call: "joint_space_model" }.into());
    }
    solve_assembled(model, data, tau)?;
    Ok(data.solution_view())
}

/// [`solve_after_model`] with its preconditions held by the caller: fills `qdd`, `eps`, the
/// factors `chol_d`, `chol_schur`, `D⁻¹Aᵀ`, the condition estimate, the object acceleration,
/// `Y` and the wrenches.
fn solve_assembled(model: &ClosedChainModel, data: &mut ClosedChainData, tau: &[f64]) -> Result<(), DynamicsError> {
    solve_assembled_stabilised(model, data, tau, None)
}

/// [`solve_assembled`] with Baumgarte `(ω₀, ζ, q̇)`: `r += 2ζω₀ A q̇ + ω₀² e` (Ψ of eq. 13).
fn solve_assembled_stabilised(
    model: &ClosedChainModel,
    data: &mut ClosedChainData,
    tau: &[f64],
    baumgarte: Option<(f64, f64, &[f64])>,
) -> Result<(), DynamicsError> {
    debug_assert!(data.current.joint_space);
    data.current.solution = false;
    data.current.factors = false;
    let (n, m) = (model.dof, model.constraint_dim());
    factor_and_forward(model, data, tau)?;
    if let Some((w0, zeta, qd)) = baumgarte {
        let mut e = std::mem::take(&mut data.grasp_error);
        grasp_error_vector(model, data, &mut e);
        let qd = nalgebra::DVectorView::from_slice(qd, n);
        data.r.gemv(2.0 * zeta * w0, &data.a, &qd, 1.0);
        data.r.axpy(w0 * w0, &e, 1.0);
        data.grasp_error = e;
    }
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
    data.current.solution = true;
    data.current.factors = true;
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

/// The analysis forms of eq. (49)–(51) at `(q, q̇, τ)`, from the assembled solve's factors
/// (whatever strategy [`forward_dynamics`] would take): `Δ`, `q̈` by eq. (49) and `ε` by
/// eq. (50) — equal to the solve's `q̈` and `ε`. Allocates: for analysis.
#[derive(Debug, Clone)]
pub struct AnalysisForms {
    /// `Δ = I − Aᵀ(AD⁻¹Aᵀ)⁻¹AD⁻¹` (N×N, eq. 51), idempotent with rank `N − 6(k−1)`.
    pub delta: DMatrix<f64>,
    /// `q̈ = D⁻¹Δ(τ − C − H_m q̇ − H_v) − D⁻¹Aᵀ(AD⁻¹Aᵀ)⁻¹Ȧq̇` (N, eq. 49).
    pub qdd: DVector<f64>,
    /// `ε = (AD⁻¹Aᵀ)⁻¹(AD⁻¹(τ − C − H_m q̇ − H_v) + Ȧq̇)` (6(k−1), eq. 50; eq. 65 on the grasp
    /// manifold, where `q̇ = Γν` makes it eq. 50 term by term).
    pub eps: DVector<f64>,
}

/// [`AnalysisForms`] at `(q, q̇, τ)`. Overwrites `data` with the assembled solve at that state.
pub fn analysis_forms(
    model: &ClosedChainModel,
    data: &mut ClosedChainData,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<AnalysisForms, DynamicsError> {
    check_vector("q", q, model.dof)?;
    check_vector("qd", qd, model.dof)?;
    check_vector("tau", tau, model.dof)?;
    forward_dynamics_assembled(model, data, q, qd, tau)?;
    let rhs = DVector::from_column_slice(tau) - &data.c - &data.hm_qdot - &data.hv;
    // Δ = I − Aᵀ X with X = (AD⁻¹Aᵀ)⁻¹ A D⁻¹.
    let mut x = data.d_inv_at.transpose();
    cholesky_solve_columns(&data.chol_schur, &mut x);
    let delta = DMatrix::identity(model.dof, model.dof) - data.a.transpose() * x;
    let mut qdd = &delta * &rhs;
    cholesky_solve_in_place(&data.chol_d, &mut qdd);
    let mut s_inv = data.adot_qdot.clone();
    cholesky_solve_in_place(&data.chol_schur, &mut s_inv);
    qdd -= &data.d_inv_at * s_inv;
    let mut z = rhs;
    cholesky_solve_in_place(&data.chol_d, &mut z);
    let mut eps = &data.a * z + &data.adot_qdot;
    cholesky_solve_in_place(&data.chol_schur, &mut eps);
    Ok(AnalysisForms { delta, qdd, eps })
}

#[cfg(all(test, feature = "scenario"))]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::chain::distribution::{DistributionSpec, LoadDistribution, NullBasis};
    use crate::chain::joint_space::joint_space_model;
    use crate::io::scenario::Scenario;

    /// The assembled route on a block-diagonal `D` (arm 1 carries, Ψ of eq. 21: not the
    /// arm-by-arm strategy) factors it block by block: the factor is zero below the blocks, and
    /// it and `D⁻¹Aᵀ` equal the dense factorisation's.
    #[test]
    fn the_block_factor_is_block_diagonal_and_equals_the_dense_one() {
        let sc = Scenario::default_scenario().unwrap();
        let t = &sc.truth;
        let spec =
            DistributionSpec { phi: LoadDistribution::Shares(vec![1.0, 0.0]), psi: NullBasis::Eq21, psi_post: None };
        let model =
            ClosedChainModel::new(t.arms().to_vec(), t.object().clone(), t.grasps().to_vec(), *t.gravity(), spec)
                .unwrap();
        assert!(model.structure().is_block_diagonal() && !model.structure().solves_per_arm());
        let dense = model.without_block_structure();
        let (mut a, mut b) = (ClosedChainData::new(&model), ClosedChainData::new(&dense));
        let n = model.dof();
        let qd: Vec<f64> = (0..n).map(|i| 0.1 * (i as f64).sin()).collect();
        let tau: Vec<f64> = (0..n).map(|i| 3.0 * (i as f64).cos()).collect();
        forward_dynamics(&model, &mut a, &sc.q0, &qd, &tau).unwrap();
        forward_dynamics(&dense, &mut b, &sc.q0, &qd, &tau).unwrap();
        assert!(a.current.factors && b.current.factors);
        for &(off, size) in model.structure().blocks() {
            for c in off..off + size {
                assert!((off + size..n).all(|r| a.chol_d[(r, c)] == 0.0), "factor below block ({off}, {size})");
            }
        }
        let close = |x: &DMatrix<f64>, y: &DMatrix<f64>| (x - y).amax() <= 1e-12 * y.amax().max(1.0);
        assert!(close(&a.chol_d.lower_triangle(), &b.chol_d.lower_triangle()), "chol D");
        assert!(close(&a.d_inv_at, &b.d_inv_at), "D⁻¹Aᵀ");
    }

    /// A result is reachable only while it is current: after a joint-space model there is no
    /// solution, after the arm-by-arm solve no joint-space model, and a failed solve leaves none.
    #[test]
    fn only_current_results_are_reachable() {
        let sc = Scenario::default_scenario().unwrap();
        let t = &sc.truth;
        let spec =
            DistributionSpec { phi: LoadDistribution::Shares(vec![1.0, 0.0]), psi: NullBasis::Eq13, psi_post: None };
        let model =
            ClosedChainModel::new(t.arms().to_vec(), t.object().clone(), t.grasps().to_vec(), *t.gravity(), spec)
                .unwrap();
        let n = model.dof();
        let mut data = ClosedChainData::new(&model);
        assert!(data.arms().is_none() && data.joint_space().is_none() && data.solution().is_none());
        let zero = vec![0.0; n];
        forward_dynamics(&model, &mut data, &sc.q0, &zero, &zero).unwrap();
        assert!(data.solution().is_some() && data.joint_space().is_none() && data.arms().is_some());
        joint_space_model(&model, &mut data, &sc.q0, &zero).unwrap();
        assert!(data.solution().is_none() && data.joint_space().is_some());
        let err = solve_after_model(&model, &mut data, &zero[1..]).unwrap_err();
        assert!(err.to_string().contains("tau"), "{err}");
        solve_after_model(&model, &mut data, &zero).unwrap();
        assert!(data.solution().is_some() && data.joint_space().is_some());
        // A refused input leaves the workspace as it was (the last call's results, consistent).
        let q_nan = vec![f64::NAN; n];
        assert!(forward_dynamics(&model, &mut data, &q_nan, &zero, &zero).is_err());
        assert!(data.solution().is_some() && data.joint_space().is_some());
        let mut fresh = ClosedChainData::new(&model);
        joint_space_model(&model, &mut fresh, &sc.q0, &zero).unwrap();
        fresh.current.joint_space = false;
        let err = solve_after_model(&model, &mut fresh, &zero).unwrap_err();
        assert!(err.to_string().contains("joint_space_model first"), "{err}");
    }
}
