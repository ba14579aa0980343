//! Analytic derivatives of the closed chain's forward dynamics (eq. 48): `∂q̈/∂(q, q̇, τ)`,
//! `∂ε/∂(q, q̇, τ)` and `∂f/∂(q, q̇, τ)` for the true contact wrenches `f = ΦY + Ψε` (eq. 14),
//! by differentiating the structured solve — the Cholesky factor of `D` and the Schur
//! complement `A D⁻¹ Aᵀ` of [`forward_dynamics`] are reused; no finite differences and no
//! dense KKT inverse.
//!
//! Eq. (48) is the root of two residuals in `(q̈, ε)`:
//!
//! ```text
//! R₁ = Σ_i [RNEA_i(q_i, q̇_i, q̈_i) + J_iwᵀ f_i] − τ,   f = Φ Y + Ψ ε,   Y = Λ ν̇_c + [−m_c g; ω_c × K_c ω_c]
//! R₂ = A q̈ + Ȧ q̇ = Ψᵀ α + Ψ̇ᵀ t
//! ```
//!
//! (`R₁` is eq. 40 written out: `D q̈ + C + H_m q̇ + H_v + Aᵀε`; `t`, `α` stack the tool twists
//! `J_iw q̇_i` and classical tool accelerations `J_iw q̈_i + J̇_iw q̇_i`; `ν̇_c = Σ c_i b_i` with
//! `b_i = L_i⁻ᵀα_i + (d/dt L_i⁻¹)ᵀ t_i` the acceleration of the CoM point carried by tool i).
//! Along a direction `x` of `(q, q̇, τ)`, by the implicit-function theorem,
//!
//! ```text
//! [D Aᵀ; A 0] [δq̈; δε] = −[∂R₁/∂x; ∂R₂/∂x]   (at fixed q̈, ε)
//! δε = (A D⁻¹ Aᵀ)⁻¹ (A D⁻¹ b₁ − b₂),   δq̈ = D⁻¹ b₁ − D⁻¹Aᵀ δε,   (b₁, b₂) = −(∂R₁, ∂R₂)
//! δf = ∂f/∂x + Φ Λ ΦᵀJ δq̈ + Ψ δε
//! ```
//!
//! `∂R₁/∂x` is the arms' RNEA derivatives with `f_i` held ([`crate::arm::rnea_derivatives`])
//! plus `Jᵀ ∂f/∂x`; `∂f/∂x` and `∂R₂/∂x` follow from each arm's tool-motion derivatives
//! ([`ToolMotionDerivatives`]) and the levers, `δʷr_i = δθ_i × ʷr_i` with `δθ_i` the tool's
//! rotation (`J_iω δq_i`). A direction in arm i's coordinates moves only arm i's tool (and the
//! object's orientation, taken from arm 1, when i = 1).
//!
//! Supported distributions: load shares (`Φ_i = c_i L_i⁻¹`, eq. 25–28: Examples 1 and 2) in
//! closed form, Moore–Penrose (Example 3, eq. 29–31) and the β family (eq. 20) through the
//! derivatives of `L⁺ = LᵀP⁻¹` (see `General`): a direction of arm i changes only `L_i`, so
//! `δP` comes from arm i's lever alone and `δL⁺`, `δL̇⁺` are applied to the few vectors the
//! derivatives need (6-vectors and products with the 6×6 `P⁻¹`, `Ṗ`), never formed as 6k×6
//! matrices; each with Ψ of eq. (13) or (21) and any constant post-multiplier. The weighted (non-squeezing) distribution, whose weights turn with the
//! object, is refused by [`ForwardDynamicsDerivatives::new`].
//!
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector3, Vector6};

use crate::arm::data::ArmData;
use crate::arm::rnea_derivatives::{
    RneaDerivatives, ToolMotionDerivatives, rnea_derivatives_after_fk, tool_motion_derivatives_after_velocities,
};
use crate::chain::distribution::{LoadDistribution, NullBasis};
use crate::chain::forward_dynamics::forward_dynamics_assembled;
use crate::chain::joint_space::ClosedChainData;
use crate::chain::model::ClosedChainModel;
use crate::error::{DynamicsError, ModelError};
use crate::math::linalg::{cholesky_solve_many, dot};
use crate::spatial::skew;

/// Workspace and results of [`forward_dynamics_derivatives`], sized once for a model.
/// Columns are the coordinates `q_k`, `q̇_k` or `τ_k` (k = 0…N−1, arm order).
#[derive(Debug, Clone)]
pub struct ForwardDynamicsDerivatives {
    /// `q̈` (N).
    pub qdd: DVector<f64>,
    /// `ε` (6(k−1)).
    pub eps: DVector<f64>,
    /// `f = ΦY + Ψε` (6k).
    pub wrenches: DVector<f64>,
    /// `∂q̈/∂q` (N×N).
    pub dqdd_dq: DMatrix<f64>,
    /// `∂q̈/∂q̇` (N×N).
    pub dqdd_dqd: DMatrix<f64>,
    /// `∂q̈/∂τ` (N×N) `= D⁻¹ − D⁻¹Aᵀ(AD⁻¹Aᵀ)⁻¹AD⁻¹ = D⁻¹Δ` (eq. 49, 51).
    pub dqdd_dtau: DMatrix<f64>,
    /// `∂ε/∂q` (6(k−1)×N).
    pub deps_dq: DMatrix<f64>,
    /// `∂ε/∂q̇` (6(k−1)×N).
    pub deps_dqd: DMatrix<f64>,
    /// `∂ε/∂τ` (6(k−1)×N).
    pub deps_dtau: DMatrix<f64>,
    /// `∂f/∂q` (6k×N).
    pub dwrenches_dq: DMatrix<f64>,
    /// `∂f/∂q̇` (6k×N).
    pub dwrenches_dqd: DMatrix<f64>,
    /// `∂f/∂τ` (6k×N).
    pub dwrenches_dtau: DMatrix<f64>,
    /// Per arm: a copy of the chain's arm workspace for the derivative passes.
    arm_data: Vec<ArmData>,
    arm_deriv: Vec<RneaDerivatives>,
    tool: Vec<ToolMotionDerivatives>,
    /// `[b₁]` for the 2N directions (q, q̇), column-major N×3N (the τ columns unused).
    b1: DMatrix<f64>,
    /// `[b₂]`, 6(k−1)×3N (the τ columns unused).
    b2: DMatrix<f64>,
    /// `δq̈` for the 3N directions (q, q̇, τ), N×3N: the τ columns are `T = D⁻¹Δ`.
    dq: DMatrix<f64>,
    /// `δε`, 6(k−1)×3N: the τ columns are `Gᵀ = S⁻¹(D⁻¹Aᵀ)ᵀ`.
    de: DMatrix<f64>,
    /// `G = D⁻¹Aᵀ S⁻¹`, N×6(k−1).
    g: DMatrix<f64>,
    /// `Λ ΦᵀJ`, 6×N (`P⁻¹ Λ ΦᵀJ` for Moore–Penrose, whose `Φ = LᵀP⁻¹`).
    lpj: DMatrix<f64>,
    /// `S⁻¹ = (A D⁻¹ Aᵀ)⁻¹`, 6(k−1)×6(k−1).
    s_inv: DMatrix<f64>,
    /// `W = L⁻¹` (N×N) for `D⁻¹ = WᵀW`, and the reciprocal pivots of `L`.
    w: DMatrix<f64>,
    recip: DVector<f64>,
    /// `∂f/∂x` at fixed `q̈, ε`, 6k×2N.
    df: DMatrix<f64>,
    /// Scratch 6×3N: `Λ ΦᵀJ δq̈`.
    obj: DMatrix<f64>,
    /// Load shares `c` (zeros for the other distributions).
    shares: Vec<f64>,
    /// Moore–Penrose and β: the scratch of `δΦ`, `δΦ̇` (`None` for load shares).
    general: Option<General>,
    /// Ψ's basis and post-multiplier.
    basis: NullBasis,
    post: Option<DMatrix<f64>>,
    /// Scratch: `Q ε` and a 6(k−1) column.
    eps_raw: DVector<f64>,
    col: DVector<f64>,
}

impl ForwardDynamicsDerivatives {
    /// A workspace for `model`; fails for a distribution whose `Φ(q)` is not differentiated
    /// (the weighted, non-squeezing one).
    pub fn new(model: &ClosedChainModel) -> Result<Self, ModelError> {
        let (k, m) = (model.k(), model.constraint_dim());
        let (shares, general) = match &model.distribution.phi {
            LoadDistribution::Shares(c) => (c.clone(), None),
            LoadDistribution::MoorePenrose => (vec![0.0; k], Some(General::new(k, m, None, None))),
            LoadDistribution::Beta(beta) => {
                (vec![0.0; k], Some(General::new(k, m, Some(beta), model.distribution.psi_post.as_ref())))
            }
            other => {
                return Err(ModelError::new(
                    "forward_dynamics_derivatives",
                    format!("the load distribution {other:?} is not supported (load shares, Moore–Penrose and β are)"),
                ));
            }
        };
        let (k, n, m) = (model.k(), model.dof(), model.constraint_dim());
        Ok(Self {
            qdd: DVector::zeros(n),
            eps: DVector::zeros(m),
            wrenches: DVector::zeros(6 * k),
            dqdd_dq: DMatrix::zeros(n, n),
            dqdd_dqd: DMatrix::zeros(n, n),
            dqdd_dtau: DMatrix::zeros(n, n),
            deps_dq: DMatrix::zeros(m, n),
            deps_dqd: DMatrix::zeros(m, n),
            deps_dtau: DMatrix::zeros(m, n),
            dwrenches_dq: DMatrix::zeros(6 * k, n),
            dwrenches_dqd: DMatrix::zeros(6 * k, n),
            dwrenches_dtau: DMatrix::zeros(6 * k, n),
            arm_data: model.arms.iter().map(ArmData::new).collect(),
            arm_deriv: model.arms.iter().map(RneaDerivatives::new).collect(),
            tool: model.arms.iter().map(ToolMotionDerivatives::new).collect(),
            b1: DMatrix::zeros(n, 3 * n),
            b2: DMatrix::zeros(m, 3 * n),
            dq: DMatrix::zeros(n, 3 * n),
            de: DMatrix::zeros(m, 3 * n),
            g: DMatrix::zeros(n, m),
            w: DMatrix::zeros(n, n),
            s_inv: DMatrix::zeros(m, m),
            lpj: DMatrix::zeros(6, n),
            recip: DVector::zeros(n),
            df: DMatrix::zeros(6 * k, 2 * n),
            obj: DMatrix::zeros(6, 3 * n),
            shares,
            general,
            basis: model.distribution.psi,
            post: model.distribution.psi_post.clone(),
            eps_raw: DVector::zeros(m),
            col: DVector::zeros(m),
        })
    }
}

fn v3(x: &[f64]) -> Vector3<f64> {
    Vector3::new(x[0], x[1], x[2])
}

fn lin(x: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(x[0], x[1], x[2])
}

fn ang(x: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(x[3], x[4], x[5])
}

fn six(a: Vector3<f64>, b: Vector3<f64>) -> Vector6<f64> {
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

/// One direction's change of arm i's tool: rotation `δθ`, lever `δʷr = δθ × ʷr`, twist `δt`,
/// classical acceleration `δα`.
struct ToolChange {
    dr: Vector3<f64>,
    dtheta: Vector3<f64>,
    dt: Vector6<f64>,
    da: Vector6<f64>,
}

/// The per-arm state the derivative formulas read: `ʷr_i`, `t_i`, `α_i`.
struct ToolState {
    r: Vector3<f64>,
    t: Vector6<f64>,
    a: Vector6<f64>,
}

/// `b = [a − r × α − (ω × r) × ω; α]` and its change along `ch`.
fn com_bias_change(s: &ToolState, ch: &ToolChange) -> Vector6<f64> {
    let (w, dw) = (ang(&s.t), ang(&ch.dt));
    let (al, dal) = (ang(&s.a), ang(&ch.da));
    let r_dot = w.cross(&s.r);
    let dr_dot = dw.cross(&s.r) + w.cross(&ch.dr);
    let top = lin(&ch.da) - ch.dr.cross(&al) - s.r.cross(&dal) - dr_dot.cross(&w) - r_dot.cross(&dw);
    six(top, dal)
}

/// `u = L⁻ᵀ t = [v − r × ω; ω]` and its change.
fn com_twist(s: &ToolState) -> Vector6<f64> {
    let w = ang(&s.t);
    six(lin(&s.t) - s.r.cross(&w), w)
}

fn com_twist_change(s: &ToolState, ch: &ToolChange) -> Vector6<f64> {
    let (w, dw) = (ang(&s.t), ang(&ch.dt));
    six(lin(&ch.dt) - ch.dr.cross(&w) - s.r.cross(&dw), dw)
}

fn com_bias(s: &ToolState) -> Vector6<f64> {
    let w = ang(&s.t);
    let al = ang(&s.a);
    six(lin(&s.a) - s.r.cross(&al) - w.cross(&s.r).cross(&w), al)
}

/// Forward dynamics (eq. 48, by the assembled route of [`crate::chain::forward_dynamics`], which
/// fills `data`: its factors are what the derivatives reuse) and its derivatives
/// with respect to `q`, `q̇` and `τ`, into `out` (see the module doc). After the call the
/// per-arm workspaces of `data` hold what forward dynamics left; `out` holds copies with the
/// derivative passes.
pub fn forward_dynamics_derivatives(
    model: &ClosedChainModel,
    data: &mut ClosedChainData,
    out: &mut ForwardDynamicsDerivatives,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<(), DynamicsError> {
    crate::error::check_vector("q", q, model.dof())?;
    crate::error::check_vector("qd", qd, model.dof())?;
    crate::error::check_vector("tau", tau, model.dof())?;
    forward_dynamics_assembled(model, data, q, qd, tau)?;
    if out.arm_data.len() != model.k() || out.qdd.len() != model.dof() {
        return Err(DynamicsError::Input(crate::error::InputError::Length {
            what: "ForwardDynamicsDerivatives workspace",
            expected: model.dof(),
            got: out.qdd.len(),
        }));
    }
    derivatives_after_solve(model, data, out, qd);
    for (what, x) in [
        ("forward_dynamics_derivatives: dqdd_dq", out.dqdd_dq.as_slice()),
        ("forward_dynamics_derivatives: dqdd_dqd", out.dqdd_dqd.as_slice()),
        ("forward_dynamics_derivatives: dwrenches_dq", out.dwrenches_dq.as_slice()),
    ] {
        crate::error::check_result(what, x)?;
    }
    Ok(())
}

fn derivatives_after_solve(
    model: &ClosedChainModel,
    data: &ClosedChainData,
    out: &mut ForwardDynamicsDerivatives,
    qd: &[f64],
) {
    let (k, n, m) = (model.k(), model.dof(), model.constraint_dim());
    out.qdd.copy_from(&data.qdd);
    out.eps.copy_from(&data.eps);
    out.wrenches.copy_from(&data.wrenches);
    // Q ε for the raw Ψ (eq. 13 or 21 before the post-multiplier).
    match &out.post {
        Some(qm) => out.eps_raw.gemv(1.0, qm, &data.eps, 0.0),
        None => out.eps_raw.copy_from(&data.eps),
    }
    // Per arm: RNEA derivatives at (q_i, q̇_i, q̈_i) with f_i held, and the tool motion.
    for (i, arm) in model.arms.iter().enumerate() {
        let (off, ni) = (model.offsets[i], arm.dof());
        let ad = &mut out.arm_data[i];
        ad.copy_from(&data.arms[i]);
        let f_i = Vector6::from_column_slice(&data.wrenches.as_slice()[6 * i..6 * i + 6]);
        rnea_derivatives_after_fk(
            arm,
            ad,
            &mut out.arm_deriv[i],
            &qd[off..off + ni],
            &data.qdd.as_slice()[off..off + ni],
            true,
            Some(&f_i),
        );
        tool_motion_derivatives_after_velocities(arm, ad, true, &mut out.tool[i]);
    }
    let m_c = model.object.mass();
    let k_c = data.k_c;
    let y = data.y;
    let acc = data.object_acceleration;
    let omega_c = ang(&data.dist.object_twist);
    let k_omega = k_c * omega_c;
    // Only the q, q̇ columns of b₁, b₂ are used.
    out.b1.as_mut_slice()[..2 * n * n].fill(0.0);
    out.b2.as_mut_slice()[..2 * n * m].fill(0.0);
    out.df.as_mut_slice().fill(0.0);
    if let Some(g) = &mut out.general {
        g.prepare(data, &out.tool);
    }
    for i in 0..k {
        let (off, ni) = (model.offsets[i], model.arms[i].dof());
        let s_i = ToolState { r: data.grasp[i].r_world, t: out.tool[i].twist, a: out.tool[i].acc };
        for kl in 0..ni {
            for pass in 0..2 {
                // pass 0: q_k, pass 1: q̇_k.
                let col = off + kl;
                let jac = data.arms[i].jacobian.column(kl);
                let ch = if pass == 0 {
                    let dtheta = v3(&jac.as_slice()[3..6]);
                    ToolChange {
                        dr: dtheta.cross(&s_i.r),
                        dtheta,
                        dt: out.tool[i].dtwist_dq.column(kl).into_owned(),
                        da: out.tool[i].dacc_dq.column(kl).into_owned(),
                    }
                } else {
                    ToolChange {
                        dr: Vector3::zeros(),
                        dtheta: Vector3::zeros(),
                        dt: Vector6::from_column_slice(jac.as_slice()),
                        da: out.tool[i].dacc_dqd.column(kl).into_owned(),
                    }
                };
                // δY at fixed q̈ (eq. 5).
                let c_i = out.shares[i];
                let db = com_bias_change(&s_i, &ch);
                let (dacc, dw_c) = match &mut out.general {
                    None => (db * c_i, ang(&ch.dt) * c_i),
                    Some(g) => {
                        let z = ang(&ch.dt).cross(&s_i.r) + ang(&s_i.t).cross(&ch.dr);
                        g.object_changes(data, out.basis, i, &ch, pass == 0, &ch.dr, &z)
                    }
                };
                let dk = if i == 0 && pass == 0 {
                    let t = skew(&ch.dtheta) * k_c;
                    t - k_c * skew(&ch.dtheta)
                } else {
                    Matrix3::zeros()
                };
                let dy_lin = lin(&dacc) * m_c;
                let dy_ang = dk * ang(&acc)
                    + k_c * ang(&dacc)
                    + dw_c.cross(&k_omega)
                    + omega_c.cross(&(dk * omega_c + k_c * dw_c));
                // δf = δΦ Y + Φ δY + δΨ ε.
                let dcol = col + pass * n;
                {
                    let mut df = out.df.column_mut(dcol);
                    if let Some(g) = &out.general {
                        g.add_wrench_change(
                            data,
                            out.basis,
                            df.as_mut_slice(),
                            i,
                            pass == 0,
                            &ch.dr,
                            &six(dy_lin, dy_ang),
                        );
                    }
                    for l in 0..k {
                        let lever = &data.grasp[l];
                        let c_l = out.shares[l];
                        if c_l != 0.0 {
                            let w = lever.l_inv_times(six(dy_lin, dy_ang).as_slice(), c_l);
                            for (x, v) in df.as_mut_slice()[6 * l..6 * l + 6].iter_mut().zip(&w) {
                                *x += v;
                            }
                        }
                    }
                    if c_i != 0.0 {
                        let t = ch.dr.cross(&lin(&y)) * c_i;
                        for (x, v) in df.as_mut_slice()[6 * i + 3..6 * i + 6].iter_mut().zip(t.iter()) {
                            *x += v;
                        }
                    }
                    let e = out.eps_raw.as_slice();
                    let mut add_moment = |arm: usize, mom: Vector3<f64>| {
                        for (x, v) in df.as_mut_slice()[6 * arm + 3..6 * arm + 6].iter_mut().zip(mom.iter()) {
                            *x += v;
                        }
                    };
                    match out.basis {
                        // Ψ of eq. (13): f_1 −= L_1⁻¹ Σ ε_j, f_{j+1} += L_{j+1}⁻¹ ε_j.
                        NullBasis::Eq13 => {
                            if i == 0 {
                                let mut sum = Vector3::zeros();
                                for j in 0..k - 1 {
                                    sum += v3(&e[6 * j..6 * j + 3]);
                                }
                                add_moment(0, -ch.dr.cross(&sum));
                            } else {
                                add_moment(i, ch.dr.cross(&v3(&e[6 * (i - 1)..6 * (i - 1) + 3])));
                            }
                        }
                        // Ψ of eq. (21): f_1 += Σ_j [[−I, 0], [−[r_1 − r_j]×, −I]] ε_j, f_j += ε_j.
                        NullBasis::Eq21 => {
                            if i == 0 {
                                let mut sum = Vector3::zeros();
                                for j in 0..k - 1 {
                                    sum += v3(&e[6 * j..6 * j + 3]);
                                }
                                add_moment(0, -ch.dr.cross(&sum));
                            } else {
                                add_moment(0, ch.dr.cross(&v3(&e[6 * (i - 1)..6 * (i - 1) + 3])));
                            }
                        }
                    }
                }
                // b₁ = −(∂RNEA_i/∂x + Jᵀ δf).
                let deriv = if pass == 0 { &out.arm_deriv[i].dtau_dq } else { &out.arm_deriv[i].dtau_dqd };
                {
                    let b1 = out.b1.as_mut_slice();
                    let bcol = &mut b1[dcol * n..dcol * n + n];
                    for (r, x) in bcol[off..off + ni].iter_mut().enumerate() {
                        *x = -deriv[(r, kl)];
                    }
                    let df = &out.df.as_slice()[dcol * 6 * k..dcol * 6 * k + 6 * k];
                    for l in 0..k {
                        let (offl, nl) = (model.offsets[l], model.arms[l].dof());
                        let jl = data.arms[l].jacobian.as_slice();
                        let fl = &df[6 * l..6 * l + 6];
                        for c in 0..nl {
                            let jc = &jl[6 * c..6 * c + 6];
                            bcol[offl + c] -= jc.iter().zip(fl).map(|(a, b)| a * b).sum::<f64>();
                        }
                    }
                }
                // b₂ = −∂R₂/∂x (raw Ψ), then Qᵀ.
                {
                    let b2 = out.b2.as_mut_slice();
                    let bcol = &mut b2[dcol * m..dcol * m + m];
                    match out.basis {
                        NullBasis::Eq13 => {
                            // R₂_j = b_{j+1} − b_1.
                            if i == 0 {
                                for blk in bcol.chunks_exact_mut(6) {
                                    for (x, v) in blk.iter_mut().zip(db.iter()) {
                                        *x += v;
                                    }
                                }
                            } else {
                                for (x, v) in bcol[6 * (i - 1)..6 * i].iter_mut().zip(db.iter()) {
                                    *x -= v;
                                }
                            }
                        }
                        NullBasis::Eq21 => {
                            // R₂_j = L_aᵀ(b_a − b_1) + L̇_aᵀ(u_a − u_1), a = j+1.
                            let s_1 = ToolState { r: data.grasp[0].r_world, t: out.tool[0].twist, a: out.tool[0].acc };
                            let (b_1, u_1) = (com_bias(&s_1), com_twist(&s_1));
                            let du = com_twist_change(&s_i, &ch);
                            for j in 0..k - 1 {
                                let a = j + 1;
                                if i != 0 && i != a {
                                    continue;
                                }
                                let s_a =
                                    ToolState { r: data.grasp[a].r_world, t: out.tool[a].twist, a: out.tool[a].acc };
                                let (b_a, u_a) = (com_bias(&s_a), com_twist(&s_a));
                                let (sign, dr_a, dw_a) = if i == a {
                                    (1.0, ch.dr, ang(&ch.dt))
                                } else {
                                    (-1.0, Vector3::zeros(), Vector3::zeros())
                                };
                                let w_a = ang(&s_a.t);
                                let rdot_a = w_a.cross(&s_a.r);
                                let drdot_a = dw_a.cross(&s_a.r) + w_a.cross(&dr_a);
                                let (db_diff, du_diff) = (db * sign, du * sign);
                                let (bd, ud) = (b_a - b_1, u_a - u_1);
                                // δ(L_aᵀ x) = [δr_a × x_ang; 0] + L_aᵀ δx; δ(L̇_aᵀ x) likewise.
                                let top = dr_a.cross(&ang(&bd))
                                    + lin(&db_diff)
                                    + s_a.r.cross(&ang(&db_diff))
                                    + drdot_a.cross(&ang(&ud))
                                    + rdot_a.cross(&ang(&du_diff));
                                let d = six(top, ang(&db_diff));
                                for (x, v) in bcol[6 * j..6 * j + 6].iter_mut().zip(d.iter()) {
                                    *x -= v;
                                }
                            }
                        }
                    }
                    if let Some(qm) = &out.post {
                        out.col.copy_from_slice(bcol);
                        for (r, x) in bcol.iter_mut().enumerate() {
                            *x = qm.column(r).dot(&out.col);
                        }
                    }
                }
            }
        }
    }
    // The solve (eq. 49–51), with X = D⁻¹Aᵀ and S = A D⁻¹ Aᵀ from forward dynamics:
    //   ∂q̈/∂τ = T = D⁻¹Δ = D⁻¹ − X S⁻¹ Xᵀ,   ∂ε/∂τ = Gᵀ = S⁻¹ Xᵀ,   G = X S⁻¹,
    // and for the q, q̇ directions (b₁, b₂ above)
    //   δε = S⁻¹(Xᵀ b₁ − b₂) = Gᵀ b₁ − S⁻¹ b₂,   δq̈ = D⁻¹ b₁ − X δε = T b₁ + G b₂,
    // as dense products with T and G instead of 3N triangular solves through the KKT route.
    let dinv_at = data.d_inv_at.as_slice();
    let schur = data.chol_schur.as_slice();
    let l = data.chol_d.as_slice();
    let nd = 2 * n;
    {
        // D⁻¹ = WᵀW into the τ columns of dq, W = L⁻¹ (lower triangular: column c of W solves
        // L w = e_c from row c on) in `w`. The factor is zero outside D's diagonal blocks, so
        // this holds for every block structure.
        let (w, recip) = (out.w.as_mut_slice(), out.recip.as_mut_slice());
        for (k, x) in recip.iter_mut().enumerate() {
            *x = 1.0 / l[k * n + k];
        }
        for c in 0..n {
            let wc = &mut w[c * n..c * n + n];
            wc[..c].fill(0.0);
            wc[c] = 1.0;
            wc[c + 1..].fill(0.0);
            for k in c..n {
                let y = wc[k] * recip[k];
                wc[k] = y;
                for (x, a) in wc[k + 1..].iter_mut().zip(&l[k * n + k + 1..k * n + n]) {
                    *x -= a * y;
                }
            }
        }
        let t = &mut out.dq.as_mut_slice()[nd * n..];
        for c in 0..n {
            for r in c..n {
                let v = dot(&w[r * n + r..r * n + n], &w[c * n + r..c * n + n]);
                t[c * n + r] = v;
                t[r * n + c] = v;
            }
        }
    }
    {
        // S⁻¹ (m×m, m right-hand sides), G = X S⁻¹ and Gᵀ = S⁻¹ Xᵀ into the τ columns of de.
        let si = out.s_inv.as_mut_slice();
        si.fill(0.0);
        for c in 0..m {
            si[c * m + c] = 1.0;
        }
        cholesky_solve_many(schur, m, si, m, false);
        let g = out.g.as_mut_slice();
        mat_mul(g, dinv_at, si, n, m, m, 1.0, 0.0);
        let gt = &mut out.de.as_mut_slice()[nd * m..];
        for c in 0..n {
            for r in 0..m {
                gt[c * m + r] = g[r * n + c];
            }
        }
        // T = D⁻¹ − X Gᵀ.
        let t = &mut out.dq.as_mut_slice()[nd * n..];
        mat_mul(t, dinv_at, gt, n, m, n, -1.0, 1.0);
    }
    {
        let (dq, de) = (out.dq.as_mut_slice(), out.de.as_mut_slice());
        let (dqx, t) = dq.split_at_mut(nd * n);
        let (dex, gt) = de.split_at_mut(nd * m);
        let b1 = &out.b1.as_slice()[..nd * n];
        let b2 = &out.b2.as_slice()[..nd * m];
        // δε = Gᵀ b₁ − S⁻¹ b₂.
        mat_mul(dex, out.s_inv.as_slice(), b2, m, m, nd, -1.0, 0.0);
        mat_mul(dex, gt, b1, m, n, nd, 1.0, 1.0);
        // δq̈ = T b₁ + G b₂.
        mat_mul(dqx, t, b1, n, n, nd, 1.0, 0.0);
        mat_mul(dqx, out.g.as_slice(), b2, n, m, nd, 1.0, 1.0);
    }
    // δf = ∂f/∂x + Φ Λ (ΦᵀJ δq̈) + Ψ δε.
    // (Λ ΦᵀJ) δq̈, with Λ ΦᵀJ (6×N) formed once; for Moore–Penrose (P⁻¹Λ ΦᵀJ) δq̈, so that Φ
    // applied to it below is Lᵀ alone.
    let mp = out.general.as_ref().filter(|g| g.q_beta.is_none());
    match mp {
        Some(g) => {
            let pl = g.p_inv * nalgebra::Matrix6::from_column_slice(data.lambda.as_slice());
            mat_mul(out.lpj.as_mut_slice(), pl.as_slice(), data.phi_t_j.as_slice(), 6, 6, n, 1.0, 0.0);
        }
        None => mat_mul(out.lpj.as_mut_slice(), data.lambda.as_slice(), data.phi_t_j.as_slice(), 6, 6, n, 1.0, 0.0),
    }
    mat_mul(out.obj.as_mut_slice(), out.lpj.as_slice(), out.dq.as_slice(), 6, n, 3 * n, 1.0, 0.0);
    // Column blocks of column-major matrices are contiguous: slice copies.
    let (dq, de) = (out.dq.as_slice(), out.de.as_slice());
    out.dqdd_dq.as_mut_slice().copy_from_slice(&dq[..n * n]);
    out.dqdd_dqd.as_mut_slice().copy_from_slice(&dq[n * n..2 * n * n]);
    out.dqdd_dtau.as_mut_slice().copy_from_slice(&dq[2 * n * n..]);
    out.deps_dq.as_mut_slice().copy_from_slice(&de[..m * n]);
    out.deps_dqd.as_mut_slice().copy_from_slice(&de[m * n..2 * m * n]);
    out.deps_dtau.as_mut_slice().copy_from_slice(&de[2 * m * n..]);
    for (target, start) in [(&mut out.dwrenches_dq, 0), (&mut out.dwrenches_dqd, n), (&mut out.dwrenches_dtau, 2 * n)] {
        if start < 2 * n {
            let rows = 6 * k;
            target.as_mut_slice().copy_from_slice(&out.df.as_slice()[start * rows..(start + n) * rows]);
        } else {
            target.as_mut_slice().fill(0.0);
        }
        let (obj, de) = (out.obj.as_slice(), out.de.as_slice());
        // Φ (Λ ΦᵀJ δq̈): with the levers for load shares (Φ_l = c_l L_l⁻¹, eq. 25–28) and
        // Moore–Penrose (Φ_l = L_lᵀP⁻¹, eq. 29, P⁻¹ already applied), as a matrix product
        // otherwise.
        match (model.structure.shares(), mp) {
            (Some(c), _) => {
                for (col, tc) in target.as_mut_slice().chunks_exact_mut(6 * k).enumerate() {
                    let y = &obj[6 * (start + col)..6 * (start + col) + 6];
                    for (l, &c_l) in c.iter().enumerate() {
                        if c_l != 0.0 {
                            let w = data.grasp[l].l_inv_times(y, c_l);
                            for (x, v) in tc[6 * l..6 * l + 6].iter_mut().zip(&w) {
                                *x += v;
                            }
                        }
                    }
                }
            }
            (None, Some(_)) => {
                for (col, tc) in target.as_mut_slice().chunks_exact_mut(6 * k).enumerate() {
                    let p = Vector6::from_column_slice(&obj[6 * (start + col)..6 * (start + col) + 6]);
                    add_levers_t_times(data, tc, &p);
                }
            }
            (None, None) => gemm(target, 1.0, &data.dist.phi, &out.obj, start, 1.0),
        }
        // Ψ δε: for Ψ of eq. (13), f_1 −= L_1⁻¹ Σ δε_j, f_{j+1} += L_{j+1}⁻¹ δε_j.
        if model.structure.psi_eq13() {
            for (col, tc) in target.as_mut_slice().chunks_exact_mut(6 * k).enumerate() {
                let e = &de[m * (start + col)..m * (start + col) + m];
                let mut sum = [0.0; 6];
                for (j, ej) in e.chunks_exact(6).enumerate() {
                    for (s, v) in sum.iter_mut().zip(ej) {
                        *s += v;
                    }
                    let w = data.grasp[j + 1].l_inv_times(ej, 1.0);
                    for (x, v) in tc[6 * (j + 1)..6 * (j + 2)].iter_mut().zip(&w) {
                        *x += v;
                    }
                }
                let w = data.grasp[0].l_inv_times(&sum, -1.0);
                for (x, v) in tc[..6].iter_mut().zip(&w) {
                    *x += v;
                }
            }
        } else {
            gemm(target, 1.0, &data.dist.psi, &out.de, start, 1.0);
        }
    }
}

/// `c = alpha · a b + beta · c` for column-major slices, `a` r×p, `b` p×q, `c` r×q (axpy form:
/// a column of `c` is accumulated in registers down the columns of `a`; the common row counts
/// are fixed at compile time).
#[allow(clippy::too_many_arguments)]
fn mat_mul(c: &mut [f64], a: &[f64], b: &[f64], r: usize, p: usize, q: usize, alpha: f64, beta: f64) {
    match r {
        6 => mat_mul_kernel::<6>(c, a, b, r, p, q, alpha, beta),
        7 => mat_mul_kernel::<7>(c, a, b, r, p, q, alpha, beta),
        12 => mat_mul_kernel::<12>(c, a, b, r, p, q, alpha, beta),
        13 => mat_mul_kernel::<13>(c, a, b, r, p, q, alpha, beta),
        14 => mat_mul_kernel::<14>(c, a, b, r, p, q, alpha, beta),
        18 => mat_mul_kernel::<18>(c, a, b, r, p, q, alpha, beta),
        19 => mat_mul_kernel::<19>(c, a, b, r, p, q, alpha, beta),
        20 => mat_mul_kernel::<20>(c, a, b, r, p, q, alpha, beta),
        21 => mat_mul_kernel::<21>(c, a, b, r, p, q, alpha, beta),
        _ => mat_mul_kernel::<0>(c, a, b, r, p, q, alpha, beta),
    }
}

/// [`mat_mul`] with `R` rows when `R > 0` (else `r`).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn mat_mul_kernel<const R: usize>(
    c: &mut [f64],
    a: &[f64],
    b: &[f64],
    r: usize,
    p: usize,
    q: usize,
    alpha: f64,
    beta: f64,
) {
    if R == 0 {
        let (a, b, c) = (&a[..r * p], &b[..p * q], &mut c[..r * q]);
        for (cj, bj) in c.chunks_exact_mut(r).zip(b.chunks_exact(p)) {
            if beta == 0.0 {
                cj.fill(0.0);
            } else if beta != 1.0 {
                for x in cj.iter_mut() {
                    *x *= beta;
                }
            }
            for (ak, &bk) in a.chunks_exact(r).zip(bj) {
                let s = alpha * bk;
                for (x, y) in cj.iter_mut().zip(ak) {
                    *x += s * y;
                }
            }
        }
        return;
    }
    let (a, b, c) = (&a[..R * p], &b[..p * q], &mut c[..R * q]);
    for (cj, bj) in c.chunks_exact_mut(R).zip(b.chunks_exact(p)) {
        let mut acc = [0.0; R];
        for (ak, &bk) in a.chunks_exact(R).zip(bj) {
            let s = alpha * bk;
            for (x, y) in acc.iter_mut().zip(ak) {
                *x += s * y;
            }
        }
        if beta == 0.0 {
            cj.copy_from_slice(&acc);
        } else {
            for (x, v) in cj.iter_mut().zip(&acc) {
                *x = beta * *x + v;
            }
        }
    }
}

/// Moore–Penrose's `Φ = L⁺ = Lᵀ P⁻¹`, `P = L Lᵀ` (eq. 29–31), and the β family's
/// `Φ = L⁺ − Ψβ` (eq. 20): the changes of `Φ` and `Φ̇` (6k×6) along one direction, applied to
/// the vectors the derivatives read — `δΦ Y`, `δΦᵀα`, `δΦᵀt`, `δΦ̇ᵀt` — without forming them.
///
/// `L` is affine in the levers, and a direction of arm i's coordinates changes arm i's lever
/// only: `δʷr_i = y` changes block i of `L` by `L_y = [[0, 0], [−[y]×, 0]]` (eq. 8). With
/// `P_y = L_y Lᵀ + L L_yᵀ` (6×6, from arm i alone), `Ṗ = P_ṙ` (every arm's `ṙ_l = ω_l × ʷr_l`),
/// `P_ṙy = L_ṙ L_yᵀ + L_y L_ṙᵀ` and `DL⁺[y] = (L_yᵀ − L⁺P_y) P⁻¹`, `L̇⁺ = DL⁺[ṙ]`:
///
/// ```text
/// δΦ Y   = DL⁺[y] Y  = L_yᵀ z − L⁺ P_y z,                       z = P⁻¹ Y
/// δΦᵀ v  = DL⁺[y]ᵀ v = P⁻¹ (L_y v − P_y L⁺ᵀv),                  L⁺ᵀv = P⁻¹ L v   (v = α, t)
/// δΦ̇ᵀ t = D_y(DL⁺[ṙ])ᵀ t + DL⁺[δṙ]ᵀ t
///        = P⁻¹ (L_δṙ t − P_δṙ L⁺ᵀt − P_y L̇⁺ᵀt − Ṗ DL⁺[y]ᵀt − P_ṙy L⁺ᵀt),
/// L̇⁺ᵀ t = P⁻¹ (L̇ t − Ṗ L⁺ᵀt)
/// ```
///
/// (`y = δʷr_i = δθ_i × ʷr_i`, zero along `q̇`; `δṙ_i = δω_i × ʷr_i + ω_i × y`). In 3-vectors,
/// for `w = [w_t; w_b]` and a stacked 6k `v`: `L_y v = [0; −y × v_i,t]`, `L_yᵀ w` is block i
/// `[y × w_b; 0]`, `P_y w = [u; −ʷr_i × u − y × (w_t + ʷr_i × w_b)]` with `u = y × w_b`,
/// `P_ṙy w = [0; −ṙ_i × (y × w_b) − y × (ṙ_i × w_b)]`; and in closed form
/// `P = [[k I, [s]×], [−[s]×, k I + Σ (|ʷr_l|² I − ʷr_l ʷr_lᵀ)]]`, `s = Σ ʷr_l`,
/// `Ṗ = [[0, [ṡ]×], [−[ṡ]×, −Σ ([ṙ_l]×[ʷr_l]× + [ʷr_l]×[ṙ_l]×)]]`. For β, `δΦ = DL⁺[y] − Ψ_lin(y)β`
/// and `δΦ̇ = … − Ψ_lin(δṙ)β`, with `Ψ_lin` the part of Ψ (eq. 13 or 21, post-multiplied by Q)
/// linear in the levers, applied block by block ([`psi_lin_block`]).
/// A direction costs a few cross products and three 6×6 products ([`General::object_changes`],
/// [`General::add_wrench_change`]).
#[derive(Debug, Clone)]
struct General {
    /// `β` and `Q β` (6(k−1)×6) for the β family, `None` for Moore–Penrose.
    beta: Option<DMatrix<f64>>,
    q_beta: Option<DMatrix<f64>>,
    /// `P⁻¹`, `Ṗ` (6×6).
    p_inv: Matrix6<f64>,
    p_dot: Matrix6<f64>,
    /// `P⁻¹Y`, `L⁺ᵀt`, `L⁺ᵀα`, `L̇⁺ᵀt` (6).
    z_y: Vector6<f64>,
    lp_t: Vector6<f64>,
    lp_a: Vector6<f64>,
    lpdot_t: Vector6<f64>,
    /// β: `QβY` and two 6(k−1) scratch columns.
    qb_y: DVector<f64>,
    scratch: DVector<f64>,
    scratch2: DVector<f64>,
    /// Stacked tool twists `t` and classical accelerations `α` (6k).
    twist: DVector<f64>,
    acc: DVector<f64>,
}

fn cross3(a: &Vector3<f64>, b: &[f64]) -> Vector3<f64> {
    a.cross(&v3(b))
}

/// `P_y w = (L_y Lᵀ + L L_yᵀ) w` for a lever change `y` of the arm with lever `r`.
#[inline]
fn p_change(r: &Vector3<f64>, y: &Vector3<f64>, w: &Vector6<f64>) -> Vector6<f64> {
    let (wt, wb) = (lin(w), ang(w));
    let u = y.cross(&wb);
    six(u, -r.cross(&u) - y.cross(&(wt + r.cross(&wb))))
}

/// `out += Lᵀ p` (6k): block l is `L_lᵀ p = [p_t + ʷr_l × p_b; p_b]` (eq. 8).
#[inline]
fn add_levers_t_times(data: &ClosedChainData, out: &mut [f64], p: &Vector6<f64>) {
    let (pt, pb) = (lin(p), ang(p));
    for (g, blk) in data.grasp.iter().zip(out.chunks_exact_mut(6)) {
        let top = pt + g.r_world.cross(&pb);
        for (o, v) in blk.iter_mut().zip(top.iter().chain(pb.iter())) {
            *o += v;
        }
    }
}

/// `(L_x L_yᵀ + L_y L_xᵀ) w = [0; −x × (y × w_b) − y × (x × w_b)]` for two lever changes of one arm.
#[inline]
fn p_second(x: &Vector3<f64>, y: &Vector3<f64>, w: &Vector6<f64>) -> Vector6<f64> {
    let wb = ang(w);
    six(Vector3::zeros(), -x.cross(&y.cross(&wb)) - y.cross(&x.cross(&wb)))
}

/// Where `Ψ_lin(x)` (the part of Ψ before its post-multiplier that is linear in the levers)
/// has its one nonzero 3×3 block `sign · [x]×` in column block `j` (rows `row + 3..row + 6`,
/// columns `6j..6j + 3`) for a lever change `x` of arm `i`: eq. (13) `−[[0,0],[[x_1]×,0]]` on
/// arm 1 and `[[0,0],[[x_a]×,0]]` on arm `a = j + 1`; eq. (21) `[[0,0],[−[x_1 − x_a]×,0]]` on
/// arm 1.
#[inline]
fn psi_lin_block(basis: NullBasis, i: usize, j: usize) -> Option<(usize, f64)> {
    let a = j + 1;
    match (basis, i) {
        (_, 0) => Some((0, -1.0)),
        (NullBasis::Eq13, _) if i == a => Some((6 * a, 1.0)),
        (NullBasis::Eq21, _) if i == a => Some((0, 1.0)),
        _ => None,
    }
}

/// `out += scale · Ψ_lin(x) w` (6k) for the raw (not post-multiplied) `Ψ_lin` of arm `i`.
fn psi_lin_times(basis: NullBasis, i: usize, x: &Vector3<f64>, w: &[f64], out: &mut [f64], scale: f64) {
    for j in 0..w.len() / 6 {
        if let Some((row, sign)) = psi_lin_block(basis, i, j) {
            let v = cross3(x, &w[6 * j..6 * j + 3]) * (scale * sign);
            for (o, v) in out[row + 3..row + 6].iter_mut().zip(v.iter()) {
                *o += v;
            }
        }
    }
}

/// `out += Ψ_lin(x)ᵀ v` (6(k−1)) for the raw `Ψ_lin` of arm `i`: `[x]×ᵀ b = b × x`.
fn psi_lin_t_times(basis: NullBasis, i: usize, x: &Vector3<f64>, v: &[f64], out: &mut [f64]) {
    for j in 0..out.len() / 6 {
        if let Some((row, sign)) = psi_lin_block(basis, i, j) {
            let w = v3(&v[row + 3..row + 6]).cross(x) * sign;
            for (o, w) in out[6 * j..6 * j + 3].iter_mut().zip(w.iter()) {
                *o += w;
            }
        }
    }
}

impl General {
    fn new(k: usize, m: usize, beta: Option<&DMatrix<f64>>, post: Option<&DMatrix<f64>>) -> Self {
        let q_beta = beta.map(|b| match post {
            Some(q) => q * b,
            None => b.clone(),
        });
        Self {
            beta: beta.cloned(),
            q_beta,
            p_inv: Matrix6::zeros(),
            p_dot: Matrix6::zeros(),
            z_y: Vector6::zeros(),
            lp_t: Vector6::zeros(),
            lp_a: Vector6::zeros(),
            lpdot_t: Vector6::zeros(),
            qb_y: DVector::zeros(m),
            scratch: DVector::zeros(m),
            scratch2: DVector::zeros(m),
            twist: DVector::zeros(6 * k),
            acc: DVector::zeros(6 * k),
        }
    }

    /// Once per call: `P⁻¹`, `Ṗ`, `P⁻¹Y`, `L⁺ᵀt`, `L⁺ᵀα`, `L̇⁺ᵀt`, `QβY` and the stacked tool
    /// motion.
    fn prepare(&mut self, data: &ClosedChainData, tool: &[ToolMotionDerivatives]) {
        let k = data.grasp.len() as f64;
        let (mut s, mut s_dot) = (Vector3::zeros(), Vector3::zeros());
        let (mut p22, mut p22_dot) = (Matrix3::identity() * k, Matrix3::zeros());
        let (mut l_t, mut l_a, mut ldot_t) = (Vector6::zeros(), Vector6::zeros(), Vector6::zeros());
        for (i, g) in data.grasp.iter().enumerate() {
            let (r, u) = (g.r_world, g.r_dot());
            let (sr, su) = (skew(&r), skew(&u));
            s += r;
            s_dot += u;
            p22 -= sr * sr;
            p22_dot -= su * sr + sr * su;
            let (t, a) = (&tool[i].twist, &tool[i].acc);
            l_t += six(lin(t), ang(t) - r.cross(&lin(t)));
            l_a += six(lin(a), ang(a) - r.cross(&lin(a)));
            ldot_t += six(Vector3::zeros(), -u.cross(&lin(t)));
            self.twist.as_mut_slice()[6 * i..6 * i + 6].copy_from_slice(t.as_slice());
            self.acc.as_mut_slice()[6 * i..6 * i + 6].copy_from_slice(a.as_slice());
        }
        let (ss, sd) = (skew(&s), skew(&s_dot));
        let mut p = Matrix6::zeros();
        let mut p_dot = Matrix6::zeros();
        for a in 0..3 {
            p[(a, a)] = k;
            for b in 0..3 {
                p[(a, 3 + b)] = ss[(a, b)];
                p[(3 + a, b)] = -ss[(a, b)];
                p[(3 + a, 3 + b)] = p22[(a, b)];
                p_dot[(a, 3 + b)] = sd[(a, b)];
                p_dot[(3 + a, b)] = -sd[(a, b)];
                p_dot[(3 + a, 3 + b)] = p22_dot[(a, b)];
            }
        }
        // P = Σ L_i L_iᵀ is positive definite (each L_i has det 1).
        self.p_inv = p.cholesky().map(|c| c.inverse()).unwrap_or_else(Matrix6::zeros);
        self.p_dot = p_dot;
        self.z_y = self.p_inv * data.y;
        self.lp_t = self.p_inv * l_t;
        self.lp_a = self.p_inv * l_a;
        self.lpdot_t = self.p_inv * (ldot_t - self.p_dot * self.lp_t);
        if let Some(qb) = &self.q_beta {
            self.qb_y.gemv(1.0, qb, &data.y, 0.0);
        }
    }

    /// `δν̇_c = Φ_iᵀδα_i + Φ̇_iᵀδt_i + δΦᵀα + δΦ̇ᵀt` and `δω_c` (angular part of
    /// `δν_c = Φ_iᵀδt_i + δΦᵀt`) for a direction `ch` of arm `i` with lever change `y` (zero
    /// unless `position`) and lever-rate change `z = δṙ_i`. With `Φ_iᵀx = P⁻¹L_i x` and
    /// `Φ̇_iᵀx = P⁻¹(L̇_i x − Ṗ Φ_iᵀx)` (Moore–Penrose) both collapse onto two products with
    /// `P⁻¹` and one with `Ṗ`:
    ///
    /// ```text
    /// δν_c = P⁻¹ (L_i δt_i + L_y t − P_y L⁺ᵀt)
    /// δν̇_c = P⁻¹ (L_i δα_i + L̇_i δt_i + L_y α − P_y L⁺ᵀα + L_z t − P_z L⁺ᵀt − P_y L̇⁺ᵀt − P_ṙy L⁺ᵀt − Ṗ δν_c)
    /// ```
    ///
    /// and for β, `Φ = L⁺ − Ψβ` adds `−βᵀ(Ψ_iᵀδα_i + Ψ̇_iᵀδt_i) − (Qβ)ᵀ(Ψ_lin(y)ᵀα + Ψ_lin(z)ᵀt)`
    /// to `δν̇_c` and `−βᵀΨ_iᵀδt_i − (Qβ)ᵀΨ_lin(y)ᵀt` to `δν_c` (after the `Ṗ δν_c` above,
    /// which is L⁺'s).
    #[allow(clippy::too_many_arguments)]
    fn object_changes(
        &mut self,
        data: &ClosedChainData,
        basis: NullBasis,
        i: usize,
        ch: &ToolChange,
        position: bool,
        y: &Vector3<f64>,
        z: &Vector3<f64>,
    ) -> (Vector6<f64>, Vector3<f64>) {
        let g = &data.grasp[i];
        let (r, rd) = (g.r_world, g.r_dot());
        let (dv, da) = (lin(&ch.dt), lin(&ch.da));
        let v_i = v3(&self.twist.as_slice()[6 * i..6 * i + 3]);
        let mut nu_rhs = six(dv, ang(&ch.dt) - r.cross(&dv));
        let mut acc_rhs =
            six(da, ang(&ch.da) - r.cross(&da) - rd.cross(&dv) - z.cross(&v_i)) - p_change(&r, z, &self.lp_t);
        if position {
            let a_i = v3(&self.acc.as_slice()[6 * i..6 * i + 3]);
            nu_rhs += six(Vector3::zeros(), -y.cross(&v_i)) - p_change(&r, y, &self.lp_t);
            acc_rhs += six(Vector3::zeros(), -y.cross(&a_i))
                - p_change(&r, y, &(self.lp_a + self.lpdot_t))
                - p_second(&rd, y, &self.lp_t);
        }
        let mut dnu = self.p_inv * nu_rhs;
        let mut dacc = self.p_inv * (acc_rhs - self.p_dot * dnu);
        if let (Some(beta), Some(qb)) = (&self.beta, &self.q_beta) {
            let (psi, psi_dot) = (data.dist.psi.as_slice(), data.dist.psi_dot.as_slice());
            let rows = 6 * data.grasp.len();
            // Ψ_iᵀδα_i + Ψ̇_iᵀδt_i and Ψ_iᵀδt_i (Ψ post-multiplied), then the products with βᵀ.
            for (c, (u, w)) in self.scratch.iter_mut().zip(self.scratch2.iter_mut()).enumerate() {
                let at = c * rows + 6 * i;
                let (pc, pdc) = (&psi[at..at + 6], &psi_dot[at..at + 6]);
                *u = dot(pc, ch.da.as_slice()) + dot(pdc, ch.dt.as_slice());
                *w = dot(pc, ch.dt.as_slice());
            }
            for c in 0..6 {
                dacc[c] -= dot(beta.column(c).as_slice(), self.scratch.as_slice());
                dnu[c] -= dot(beta.column(c).as_slice(), self.scratch2.as_slice());
            }
            // The raw Ψ_lin terms, then the products with (Qβ)ᵀ.
            let (u, w) = (self.scratch.as_mut_slice(), self.scratch2.as_mut_slice());
            u.fill(0.0);
            w.fill(0.0);
            if position {
                psi_lin_t_times(basis, i, y, self.acc.as_slice(), u);
                psi_lin_t_times(basis, i, y, self.twist.as_slice(), w);
            }
            psi_lin_t_times(basis, i, z, self.twist.as_slice(), u);
            for c in 0..6 {
                dacc[c] -= dot(qb.column(c).as_slice(), u);
                dnu[c] -= dot(qb.column(c).as_slice(), w);
            }
        }
        (dacc, ang(&dnu))
    }

    /// `out += L⁺ x = Lᵀ P⁻¹ x` (6k).
    #[inline]
    fn add_lplus_times(&self, data: &ClosedChainData, out: &mut [f64], x: &Vector6<f64>) {
        add_levers_t_times(data, out, &(self.p_inv * x));
    }

    /// `df += Φ δY + δΦ Y` (6k) for a direction of arm `i` with lever change `y` (zero unless
    /// `position`): `δΦ Y = L_yᵀ z − L⁺ P_y z (− Ψ_lin(y) QβY)`, `z = P⁻¹Y`; for Moore–Penrose
    /// `Φ δY − L⁺P_y z = L⁺(δY − P_y z)`.
    #[allow(clippy::too_many_arguments)]
    fn add_wrench_change(
        &self,
        data: &ClosedChainData,
        basis: NullBasis,
        df: &mut [f64],
        i: usize,
        position: bool,
        y: &Vector3<f64>,
        dy: &Vector6<f64>,
    ) {
        let w = if position { p_change(&data.grasp[i].r_world, y, &self.z_y) } else { Vector6::zeros() };
        if self.q_beta.is_none() {
            self.add_lplus_times(data, df, &(dy - w));
        } else {
            // Φ = L⁺ − Ψβ, given as a matrix.
            let (phi, rows) = (data.dist.phi.as_slice(), df.len());
            for (c, &xc) in dy.iter().enumerate() {
                for (o, a) in df.iter_mut().zip(&phi[c * rows..c * rows + rows]) {
                    *o += a * xc;
                }
            }
            if position {
                self.add_lplus_times(data, df, &-w);
                psi_lin_times(basis, i, y, self.qb_y.as_slice(), df, -1.0);
            }
        }
        if position {
            let top = y.cross(&ang(&self.z_y));
            for (o, v) in df[6 * i..6 * i + 3].iter_mut().zip(top.iter()) {
                *o += v;
            }
        }
    }
}
/// `out = alpha · a · b[:, c0..c0 + out.ncols()] + beta · out`, column by column (gemv): nalgebra's
/// `gemm` on dynamic matrices packs through a heap buffer, and these run in the hot path.
fn gemm(out: &mut DMatrix<f64>, alpha: f64, a: &DMatrix<f64>, b: &DMatrix<f64>, c0: usize, beta: f64) {
    let (r, p, q) = (out.nrows(), a.ncols(), out.ncols());
    debug_assert!(a.nrows() == r && b.nrows() == p && c0 + q <= b.ncols());
    mat_mul(out.as_mut_slice(), a.as_slice(), &b.as_slice()[c0 * p..], r, p, q, alpha, beta);
}
