//! The joint-space model of the closed chain (report §4, eq. 36–47) and its workspace:
//! per-arm `D_i, C_i, J_iw, J̇_iq̇_i`, the grasp levers, `L, Φ, Ψ` and their rates,
//! `D = blockdiag(D_i) + JᵀΦΛΦᵀJ`, `C`, `H_m q̇`, `H_v`, `A = ΨᵀJ` and `Ȧq̇`.

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector6};

use crate::arm::data::ArmData;
use crate::arm::model::ArmModel;
use crate::arm::{crba::crba_after_fk, jacobian, kinematics::forward_kinematics_with_inertias, rnea::rnea_after_fk};
use crate::chain::distribution::{DistributionData, evaluate, evaluate_phi};
use crate::chain::grasp::GraspLever;
use crate::chain::model::ClosedChainModel;
use crate::chain::per_arm::PerArmSolve;
use crate::chain::results::{Current, JointSpaceModel};
use crate::error::{InputError, check_vector};
use crate::math::linalg::{dot6, get_block6, put_block};
use crate::spatial::Se3;

/// The workspace of the closed-chain algorithms, sized once for a model. Its buffers are
/// private: the entry points return typed views of what they computed
/// ([`JointSpaceModel`](crate::chain::JointSpaceModel),
/// [`ForwardDynamics`](crate::chain::ForwardDynamics)), and [`ClosedChainData::joint_space`],
/// [`ClosedChainData::solution`] and [`ClosedChainData::arms`] give them again until the next
/// call — only the parts that call made current (`chain/results.rs`).
#[derive(Debug, Clone)]
pub struct ClosedChainData {
    /// Per-arm workspaces.
    pub(crate) arms: Vec<ArmData>,
    /// `L, Φ, Ψ` and their rates, and the object twist.
    pub(crate) dist: DistributionData,
    /// Per-grasp `ʷr_i` and tool twists.
    pub(crate) grasp: Vec<GraspLever>,
    /// `X_W_obj`: object pose (from arm 1).
    pub(crate) object_pose: Se3,
    /// `K_c`: world-frame object inertia about the CoM.
    pub(crate) k_c: Matrix3<f64>,
    /// `Λ` (eq. 5).
    pub(crate) lambda: Matrix6<f64>,
    /// `J = blockdiag(J_1w, …, J_kw)` (6k×N, eq. 36).
    pub(crate) j: DMatrix<f64>,
    /// `J q̇`: stacked tool twists (6k).
    pub(crate) j_qdot: DVector<f64>,
    /// `J̇ q̇` stacked (6k).
    pub(crate) jdot_qdot: DVector<f64>,
    /// `ΦᵀJ` (6×N): object twist from joint rates (eq. 36).
    pub(crate) phi_t_j: DMatrix<f64>,
    /// `ΦᵀJ̇q̇ + Φ̇ᵀJq̇`: object acceleration at `q̈ = 0` (eq. 41).
    pub(crate) object_bias: Vector6<f64>,
    /// `[−m_c g; Ω_c K_c ω_c]` (eq. 5).
    pub(crate) y_bias: Vector6<f64>,
    /// `D` (N×N, eq. 43).
    pub(crate) d: DMatrix<f64>,
    /// `C` (N, eq. 44).
    pub(crate) c: DVector<f64>,
    /// `H_m q̇` (N, eq. 45).
    pub(crate) hm_qdot: DVector<f64>,
    /// `H_v` (N, eq. 46).
    pub(crate) hv: DVector<f64>,
    /// `A = ΨᵀJ` (6(k−1)×N, eq. 38).
    pub(crate) a: DMatrix<f64>,
    /// `Ȧ q̇` (6(k−1), eq. 47).
    pub(crate) adot_qdot: DVector<f64>,
    /// Forward dynamics: `q̈` (N).
    pub(crate) qdd: DVector<f64>,
    /// Forward dynamics: `ε` (6(k−1), eq. 50).
    pub(crate) eps: DVector<f64>,
    /// `Y` (eq. 5) at the computed acceleration.
    pub(crate) y: Vector6<f64>,
    /// Object acceleration `[v̇_c; ω̇_c]`, world axes.
    pub(crate) object_acceleration: Vector6<f64>,
    /// True contact wrenches `f = ΦY + Ψε` (6k): `f_ci` on the object at tool i, `[f; n]`.
    pub(crate) wrenches: DVector<f64>,
    /// Motion-inducing part `ΦY` (6k).
    pub(crate) motion_wrenches: DVector<f64>,
    /// Internal part `Ψε` (6k).
    pub(crate) internal_wrenches: DVector<f64>,
    /// Lower bound of cond(A D⁻¹ Aᵀ) from its Cholesky factor.
    pub(crate) schur_condition_estimate: f64,
    /// Cholesky factor of `D` (lower triangle).
    pub(crate) chol_d: DMatrix<f64>,
    /// `D⁻¹Aᵀ` (N×6(k−1)).
    pub(crate) d_inv_at: DMatrix<f64>,
    /// Cholesky factor of `A D⁻¹ Aᵀ`.
    pub(crate) chol_schur: DMatrix<f64>,
    pub(crate) rhs: DVector<f64>,
    pub(crate) r: DVector<f64>,
    /// Scratch `[Aᵀ, rhs]` (N×(6(k−1)+1)), solved with `D` in one sweep.
    pub(crate) work: DMatrix<f64>,
    /// The buffers of the arm-by-arm solve, when the model's structure chooses it
    /// ([`BlockStructure::solves_per_arm`](crate::chain::BlockStructure::solves_per_arm)).
    pub(crate) per_arm: Option<PerArmSolve>,
    /// The grasp error vector of a stabilised solve (6(k−1)).
    pub(crate) grasp_error: DVector<f64>,
    /// Which parts belong to the state of the last call.
    pub(crate) current: Current,
}

impl ClosedChainData {
    /// A workspace for `model`.
    pub fn new(model: &ClosedChainModel) -> Self {
        let (k, n, m) = (model.k(), model.dof(), model.constraint_dim());
        Self {
            arms: model.arms.iter().map(ArmData::new).collect(),
            dist: DistributionData::new(k),
            grasp: vec![GraspLever::zero(); k],
            object_pose: Se3::identity(),
            k_c: Matrix3::zeros(),
            lambda: Matrix6::zeros(),
            j: DMatrix::zeros(6 * k, n),
            j_qdot: DVector::zeros(6 * k),
            jdot_qdot: DVector::zeros(6 * k),
            phi_t_j: DMatrix::zeros(6, n),
            object_bias: Vector6::zeros(),
            y_bias: Vector6::zeros(),
            d: DMatrix::zeros(n, n),
            c: DVector::zeros(n),
            hm_qdot: DVector::zeros(n),
            hv: DVector::zeros(n),
            a: DMatrix::zeros(m, n),
            adot_qdot: DVector::zeros(m),
            qdd: DVector::zeros(n),
            eps: DVector::zeros(m),
            y: Vector6::zeros(),
            object_acceleration: Vector6::zeros(),
            wrenches: DVector::zeros(6 * k),
            motion_wrenches: DVector::zeros(6 * k),
            internal_wrenches: DVector::zeros(6 * k),
            schur_condition_estimate: f64::NAN,
            chol_d: DMatrix::zeros(n, n),
            d_inv_at: DMatrix::zeros(n, m),
            chol_schur: DMatrix::zeros(m, m),
            rhs: DVector::zeros(n),
            r: DVector::zeros(m),
            work: DMatrix::zeros(n, m + 1),
            per_arm: model.structure.solves_per_arm().then(|| PerArmSolve::new(model)),
            grasp_error: DVector::zeros(m),
            current: Current::default(),
        }
    }
}

/// Builds every term of the joint-space model (eq. 36–47) at `(q, q̇)`: per-arm `D_i, C_i,
/// J_iw, J̇q̇`, the grasp geometry, `L, Φ, Ψ` and rates, `D, C, H_m q̇, H_v, A, Ȧq̇`.
pub fn joint_space_model<'d>(
    model: &ClosedChainModel,
    data: &'d mut ClosedChainData,
    q: &[f64],
    qd: &[f64],
) -> Result<JointSpaceModel<'d>, InputError> {
    checked_model(model, data, q, qd, true)?;
    Ok(data.joint_space_view())
}

pub(super) fn joint_space_model_unchecked(model: &ClosedChainModel, data: &mut ClosedChainData, q: &[f64], qd: &[f64]) {
    arm_terms_and_assembly(model, data, q, qd, true);
}

/// [`joint_space_model`] without the matrices the control law does without: `D` is not
/// assembled (`data.d` keeps an earlier state's; [`add_mass_matrix_times`] applies it from its
/// terms), and when the closed forms cover the distribution
/// ([`BlockStructure::shares_with_eq13`](crate::chain::BlockStructure::shares_with_eq13)), `L, Φ,
/// Ψ` and their rates in `data.dist` are not formed either (they keep an earlier state's); the
/// object twist is.
pub(crate) fn joint_space_model_lean(
    model: &ClosedChainModel,
    data: &mut ClosedChainData,
    q: &[f64],
    qd: &[f64],
) -> Result<(), InputError> {
    checked_model(model, data, q, qd, false)
}

/// The joint-space model after checking `q` and `q̇`; `matrices` as in [`assemble_after_arms`].
fn checked_model(
    model: &ClosedChainModel,
    data: &mut ClosedChainData,
    q: &[f64],
    qd: &[f64],
    matrices: bool,
) -> Result<(), InputError> {
    check_vector("q", q, model.dof)?;
    check_vector("qd", qd, model.dof)?;
    arm_terms_and_assembly(model, data, q, qd, matrices);
    Ok(())
}

fn arm_terms_and_assembly(model: &ClosedChainModel, data: &mut ClosedChainData, q: &[f64], qd: &[f64], matrices: bool) {
    data.current = Current::default();
    for (i, arm) in model.arms.iter().enumerate() {
        let (off, n) = (model.offsets[i], arm.dof());
        arm_terms(arm, &mut data.arms[i], &q[off..off + n], &qd[off..off + n]);
    }
    assemble_after_arms(model, data, matrices);
    data.current = Current { arms: true, joint_space: matrices, ..Current::default() };
}

/// One arm's terms of the joint-space model at `(q_i, q̇_i)`: forward kinematics with world
/// inertias, `D_i` (CRBA), `J_iw`, `C_i` (RNEA at `q̈ = 0`, with gravity) and `J̇_i q̇_i`.
pub(crate) fn arm_terms(arm: &ArmModel, ad: &mut ArmData, qi: &[f64], qdi: &[f64]) {
    forward_kinematics_with_inertias(arm, ad, qi);
    crba_after_fk(arm, ad);
    jacobian::jacobian_after_fk(arm, ad);
    rnea_after_fk(arm, ad, Some(qdi), None, true, None);
    jacobian::jdot_qdot_from_velocity_pass(arm, ad, true);
}

/// [`joint_space_model_lean`] with `L` (eq. 8) formed: what the controller's reduced model
/// reads (`M` from `L` for load shares with Ψ of eq. 13).
pub(crate) fn joint_space_model_for_control(
    model: &ClosedChainModel,
    data: &mut ClosedChainData,
    q: &[f64],
    qd: &[f64],
) -> Result<(), InputError> {
    joint_space_model_lean(model, data, q, qd)?;
    if model.structure.shares_with_eq13().is_some() {
        crate::chain::distribution::fill_l(&data.grasp, &mut data.dist);
    }
    Ok(())
}

/// Everything of the joint-space model after the per-arm terms (eq. 36–47): the grasp
/// geometry, `L, Φ, Ψ` and their rates (unless `matrices` is false and the closed forms below
/// cover the distribution), `D` (unless `matrices` is false), `C, H_m q̇, H_v, A, Ȧq̇`.
fn assemble_after_arms(model: &ClosedChainModel, data: &mut ClosedChainData, matrices: bool) {
    let m = model.constraint_dim();
    if matrices {
        data.d.as_mut_slice().fill(0.0);
    }
    for (i, arm) in model.arms.iter().enumerate() {
        let (off, n) = (model.offsets[i], arm.dof());
        let ad = &data.arms[i];
        if matrices {
            put_block(&mut data.d, off, off, ad.mass_matrix.as_slice(), n);
        }
        data.c.as_mut_slice()[off..off + n].copy_from_slice(ad.tau.as_slice());
        put_block(&mut data.j, 6 * i, off, ad.jacobian.as_slice(), 6);
        data.j_qdot.as_mut_slice()[6 * i..6 * i + 6].copy_from_slice(ad.tool_twist.as_slice());
        data.jdot_qdot.as_mut_slice()[6 * i..6 * i + 6].copy_from_slice(ad.jdot_qdot.as_slice());
        data.grasp[i] = GraspLever::new(&model.grasps[i], &ad.o_m_tool.rotation, ad.tool_twist);
    }
    data.object_pose = data.arms[0].o_m_tool.compose(&model.grasps[0].x_tool_object);
    data.k_c = model.object.world_inertia(&data.object_pose.rotation);
    data.lambda = model.object.lambda(&data.k_c);
    // Closed forms through L_i⁻ᵀ J_i,c for the distributions built from L_i⁻¹ (decided by the
    // definition when the model was built: model.structure).
    let psi_eq13 = model.structure.psi_eq13();
    let shares = model.structure.shares();
    match model.structure.shares_with_eq13() {
        // The object twist Σ c_i L_i⁻ᵀ [v_i; ω_i] (eq. 36) is all the closed forms need.
        Some(c) if !matrices => {
            let mut nu = [0.0; 6];
            for (gi, ci) in data.grasp.iter().zip(c) {
                for (x, v) in nu.iter_mut().zip(gi.l_inv_t_times(gi.twist.as_slice())) {
                    *x += ci * v;
                }
            }
            data.dist.object_twist = Vector6::from_column_slice(&nu);
        }
        // Ψ of eq. (13): A, Ȧq̇ and M (reduced model) are written in closed form; Φ and Φ̇ remain.
        _ if !matrices && psi_eq13 => {
            evaluate_phi(&model.distribution, &data.grasp, &data.object_pose.rotation, &mut data.dist)
        }
        _ => evaluate(&model.distribution, &data.grasp, &data.object_pose.rotation, &mut data.dist),
    }

    // ΦᵀJ, the object acceleration bias and the constraint terms, block by block:
    // column c of arm i's block of ΦᵀJ is Φ_iᵀ J_i,c; of A = ΨᵀJ, the dot products of Ψ_i's
    // columns with J_i,c. An arm with Φ_i ≡ 0 (model.structure) has zero columns in ΦᵀJ and adds
    // nothing to the bias.
    let rows = 6 * model.k();
    let mut bias = Vector6::zeros();
    data.adot_qdot.fill(0.0);
    let psi = data.dist.psi.as_slice();
    let psi_dot = data.dist.psi_dot.as_slice();
    let a = data.a.as_mut_slice();
    let ptj = data.phi_t_j.as_mut_slice();
    for i in 0..model.k() {
        let off = model.offsets[i];
        let ad = &data.arms[i];
        let carries = model.structure.carries(i);
        let (t_i, jd_i) = (&ad.tool_twist, &ad.jdot_qdot);
        let lever = &data.grasp[i];
        // w_i = d/dt(L_i⁻ᵀ J_i q̇) at q̈ = 0, for the closed forms.
        let w_i = lever.l_inv_t_bias(jd_i);
        if psi_eq13 {
            // (Ψ̇ᵀJq̇ + ΨᵀJ̇q̇)_j = w_{j+1} − w_1.
            let adot = data.adot_qdot.as_mut_slice();
            if i == 0 {
                for block in adot.chunks_exact_mut(6) {
                    for (x, v) in block.iter_mut().zip(&w_i) {
                        *x = -v;
                    }
                }
            } else {
                for (x, v) in adot[6 * (i - 1)..6 * i].iter_mut().zip(&w_i) {
                    *x += v;
                }
            }
        } else {
            for r in 0..m {
                let (p, pd) =
                    (&psi[r * rows + 6 * i..r * rows + 6 * i + 6], &psi_dot[r * rows + 6 * i..r * rows + 6 * i + 6]);
                data.adot_qdot[r] += dot6(pd, t_i.as_slice()) + dot6(p, jd_i.as_slice());
            }
        }
        for (c, jc) in ad.jacobian.as_slice().chunks_exact(6).enumerate() {
            let col = off + c;
            let a_col = &mut a[col * m..col * m + m];
            if psi_eq13 {
                // Ψ of eq. (13): column block j is −L_1⁻¹ on arm 1 and L_{j+1}⁻¹ on arm j+1.
                let u = lever.l_inv_t_times(jc);
                if i == 0 {
                    for block in a_col.chunks_exact_mut(6) {
                        for (x, v) in block.iter_mut().zip(&u) {
                            *x = -v;
                        }
                    }
                } else {
                    a_col.fill(0.0);
                    a_col[6 * (i - 1)..6 * i].copy_from_slice(&u);
                }
            } else {
                for (r, a_rc) in a_col.iter_mut().enumerate() {
                    *a_rc = dot6(&psi[r * rows + 6 * i..r * rows + 6 * i + 6], jc);
                }
            }
        }
        let ptj_i = &mut ptj[6 * off..6 * (off + arm_dof(model, i))];
        if carries {
            match shares {
                // Φ_i = c_i L_i⁻¹ (eq. 25–28): Φ_iᵀJ_i = c_i L_i⁻ᵀJ_i, Φ_iᵀJ̇q̇ + Φ̇_iᵀJq̇ = c_i w_i.
                Some(c) => {
                    for (b, v) in bias.iter_mut().zip(&w_i) {
                        *b += c[i] * v;
                    }
                    for (p_c, jc) in ptj_i.chunks_exact_mut(6).zip(ad.jacobian.as_slice().chunks_exact(6)) {
                        let u = lever.l_inv_t_times(jc);
                        for (x, v) in p_c.iter_mut().zip(&u) {
                            *x = c[i] * v;
                        }
                    }
                }
                None => {
                    let phi_i = get_block6(&data.dist.phi, 6 * i, 0);
                    let phi_dot_i = get_block6(&data.dist.phi_dot, 6 * i, 0);
                    bias += phi_i.tr_mul(jd_i) + phi_dot_i.tr_mul(t_i);
                    for (p_c, jc) in ptj_i.chunks_exact_mut(6).zip(ad.jacobian.as_slice().chunks_exact(6)) {
                        p_c.copy_from_slice(phi_i.tr_mul(&Vector6::from_column_slice(jc)).as_slice());
                    }
                }
            }
        } else {
            ptj_i.fill(0.0);
        }
    }
    data.object_bias = bias;
    let omega_c = data.dist.object_twist.fixed_rows::<3>(3).into_owned();
    let mg = -model.gravity * model.object.mass();
    let gyro = omega_c.cross(&(data.k_c * omega_c));
    data.y_bias = Vector6::new(mg.x, mg.y, mg.z, gyro.x, gyro.y, gyro.z);

    // D = blockdiag(D_i) + JᵀΦ Λ ΦᵀJ (eq. 43); H_m q̇ = JᵀΦΛ(bias) (eq. 45); H_v = JᵀΦ y_bias (eq. 46),
    // on the joints the rank-6 term couples (zero elsewhere: those columns of ΦᵀJ vanish).
    let (c0, c1) = model.structure.coupled();
    let lambda_bias = data.lambda * data.object_bias;
    let ptj = data.phi_t_j.as_slice();
    data.hm_qdot.fill(0.0);
    data.hv.fill(0.0);
    for c in c0..c1 {
        let p_c = &ptj[6 * c..6 * c + 6];
        data.hm_qdot[c] = dot6(p_c, lambda_bias.as_slice());
        data.hv[c] = dot6(p_c, data.y_bias.as_slice());
    }
    if matrices {
        add_object_term(model, data);
    }
}

/// `D += JᵀΦ Λ ΦᵀJ` (eq. 43) on the coupled joints: the upper triangle column by column with
/// `Λ = blockdiag(m_c I, K_c)`, then the mirror.
fn add_object_term(model: &ClosedChainModel, data: &mut ClosedChainData) {
    let (c0, c1) = model.structure.coupled();
    let n = model.dof;
    let ptj = data.phi_t_j.as_slice();
    let d = data.d.as_mut_slice();
    for c in c0..c1 {
        let g = model.object.lambda_times(&data.k_c, &ptj[6 * c..6 * c + 6]);
        for (d_rc, p_r) in d[c * n + c0..c * n + c + 1].iter_mut().zip(ptj[6 * c0..].chunks_exact(6)) {
            *d_rc += dot6(p_r, &g);
        }
    }
    for c in c0..c1 {
        for r in c0..c {
            d[r * n + c] = d[c * n + r];
        }
    }
}

/// `out += D w` (N) without `D` formed: `blockdiag(D_i) w + JᵀΦ Λ (ΦᵀJ w)` (eq. 43), with the
/// per-arm `D_i`, `ΦᵀJ` (6×N) and `K_c` of the last assembly of `data` (any of them: the lean
/// one the controller runs does not form `D`). `Λ = blockdiag(m_c I, K_c)`; the rank-6 term
/// acts on the coupled joints only, as in the assembled `D`.
pub(crate) fn add_mass_matrix_times(model: &ClosedChainModel, data: &ClosedChainData, w: &[f64], out: &mut [f64]) {
    for (i, ad) in data.arms.iter().enumerate() {
        let (off, n) = (model.offsets[i], ad.mass_matrix.nrows());
        let (wi, oi) = (&w[off..off + n], &mut out[off..off + n]);
        for (col, wc) in ad.mass_matrix.as_slice().chunks_exact(n).zip(wi) {
            for (o, d) in oi.iter_mut().zip(col) {
                *o += d * wc;
            }
        }
    }
    let (c0, c1) = model.structure.coupled();
    let ptj = data.phi_t_j.as_slice();
    let mut x = [0.0; 6];
    for (p_c, wc) in ptj[6 * c0..6 * c1].chunks_exact(6).zip(&w[c0..c1]) {
        for (a, p) in x.iter_mut().zip(p_c) {
            *a += p * wc;
        }
    }
    let g = model.object.lambda_times(&data.k_c, &x);
    for (o, p_c) in out[c0..c1].iter_mut().zip(ptj[6 * c0..6 * c1].chunks_exact(6)) {
        *o += dot6(p_c, &g);
    }
}

/// `N_i`.
#[inline]
fn arm_dof(model: &ClosedChainModel, i: usize) -> usize {
    model.arms[i].dof()
}

#[cfg(all(test, feature = "scenario"))]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::chain::distribution::DistributionSpec;
    use crate::io::scenario::Scenario;

    /// `D w` applied from its terms by [`add_mass_matrix_times`] after the lean assembly (which
    /// does not form `D`) equals the assembled `D` times `w`, for distributions whose rank-6 term
    /// couples all joints or only arm 1's (Example 1), at states off the default's.
    #[test]
    fn d_applied_from_its_terms_equals_the_assembled_d() {
        let sc = Scenario::default_scenario().unwrap();
        let t = &sc.truth;
        let beta = DMatrix::from_fn(6, 6, |r, c| if c == r { 0.5 } else { 0.01 * (r + 2 * c) as f64 });
        for spec in [
            DistributionSpec::example1(2),
            DistributionSpec::example2(vec![0.3, 0.7]),
            DistributionSpec::example3(),
            DistributionSpec::beta(beta),
        ] {
            let what = format!("{:?}", spec.phi);
            let model =
                ClosedChainModel::new(t.arms().to_vec(), t.object().clone(), t.grasps().to_vec(), *t.gravity(), spec)
                    .unwrap();
            let n = model.dof();
            let (mut full, mut lean) = (ClosedChainData::new(&model), ClosedChainData::new(&model));
            for k in 0..3 {
                let q: Vec<f64> = sc.q0.iter().enumerate().map(|(i, x)| x + 0.05 * ((i + k) as f64).sin()).collect();
                let qd: Vec<f64> = (0..n).map(|i| 0.3 * ((2 * i + k) as f64).cos()).collect();
                let w: Vec<f64> = (0..n).map(|i| 1.0 + 0.7 * ((3 * i + k) as f64).sin()).collect();
                joint_space_model(&model, &mut full, &q, &qd).unwrap();
                joint_space_model_lean(&model, &mut lean, &q, &qd).unwrap();
                let want = &full.d * DVector::from_column_slice(&w);
                let mut got = vec![0.5; n];
                add_mass_matrix_times(&model, &lean, &w, &mut got);
                for (i, (g, x)) in got.iter().zip(want.iter()).enumerate() {
                    assert!(
                        (g - 0.5 - x).abs() <= 1e-12 * x.abs().max(1.0),
                        "{what}, state {k}, row {i}: {g} − 0.5 vs {x}"
                    );
                }
            }
        }
    }
}
