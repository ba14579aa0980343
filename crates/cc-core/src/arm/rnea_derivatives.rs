//! Analytic derivatives of inverse dynamics (report eq. 2 for one arm): `∂τ/∂q`, `∂τ/∂q̇` of
//! `τ = RNEA(q, q̇, q̈) + J_iwᵀ f_c` (with `∂τ/∂q̈ = D_i`), and the derivatives of the tool
//! quantities the closed chain needs: the tool twist `J_iw q̇` and the classical tool
//! acceleration `J_iw q̈ + J̇_iw q̇` with respect to `q` and `q̇`.
//!
//! The algorithm is the world-frame form of Carpentier & Mansard (RSS 2018, Pinocchio's
//! `computeRNEADerivatives`), specialised to a serial chain in the absolute Plücker coordinates
//! of [`crate::spatial`] (world axes, at the world origin). There a joint `k` moves every body
//! `j ≥ k` rigidly: `∂S_j/∂q_k = S_k × S_j` and `∂I_j/∂q_k = S_k ×* I_j − I_j S_k×`. With
//! `ψ_k = v_{k−1} × S_k` and `ā_k = a_{k−1} × S_k − ψ_k × v_{k−1}` (one per joint), for `j ≥ k`
//!
//! ```text
//! ∂v_j/∂q_k = S_k × v_j + ψ_k            ∂v_j/∂q̇_k = S_k
//! ∂a_j/∂q_k = S_k × a_j + ā_k + ψ_k × v_j ∂a_j/∂q̇_k = S_k × v_j + 2ψ_k
//! ```
//!
//! and the body force `f_j = I_j a_j + v_j ×* I_j v_j` changes by `S_k ×* f_j` (the rigid
//! motion) plus `I_j ā_k + K_j ψ_k` (for `q_k`) or `K_j S_k + 2 I_j ψ_k` (for `q̇_k`), where
//! `K_j δ = v_j ×* I_j δ + δ ×* I_j v_j − I_j(v_j × δ)`. `K_j` acts on the angular part only:
//! with `h_j = I_j v_j = [h_f; h_n]`, `I_j = [[m, −[c]×], [[c]×, I_O]]` (`c` the first moment),
//! `v_j = [ν; ω]`,
//!
//! ```text
//! K_j = [[0, −2[h_f]×], [0, K₂₂]],   K₂₂ = [ω]× I_O − I_O [ω]× − c νᵀ − ν cᵀ + 2(ν·c) I₃ − [h_n]×
//! ```
//!
//! so the subtree sums `I^c_i = Σ_{j≥i} I_j`, `K^c_i = Σ_{j≥i} K_j` cost a 3×3 sum per body.
//! With the joint torque `τ_i = S_i · F_i`, `F_i = Σ_{j≥i} f_j (+ f_c)`:
//!
//! ```text
//! k ≤ i:  ∂τ_i/∂q_k = (I^c_i S_i)·ā_k + (K^c_iᵀ S_i)·ψ_k + S_i·T_k
//!         ∂τ_i/∂q̇_k = (K^c_iᵀ S_i)·S_k + 2 (I^c_i S_i)·ψ_k
//! k > i:  ∂τ_i/∂q_k = S_i·(S_k ×* F^b_k + I^c_k ā_k + K^c_k ψ_k + [0; J_v,k × f])
//!         ∂τ_i/∂q̇_k = S_i·(K^c_k S_k + 2 I^c_k ψ_k)
//! ```
//!
//! `F^b` is the bodies' part of `F`; the tool wrench `f_c = [f; n]` (at the tool point `p`,
//! fixed in world axes) adds `T_k = −[ω_k × f; ω_k × n + p × (ω_k × f)]` (it does not turn with
//! the arm while `S_i` does) and the moment of its moving point of application,
//! `J_v,k = S_k,v + S_k,ω × p`. Every entry is a 6-D dot product, so the `N²` part costs what
//! CRBA's does; `D_ik = (I^c_i S_i)·S_k` comes for free. Continuous joints are differentiated
//! in their angle (Pinocchio's tangent coordinate), prismatic joints in their displacement.

use nalgebra::{DMatrix, Matrix3, Matrix6xX, Vector3, Vector6};

use crate::arm::data::ArmData;
use crate::arm::kinematics::{forward_kinematics_with_inertias, world_inertias};
use crate::arm::model::ArmModel;
use crate::error::{InputError, check_finite, check_result, check_vector};
use crate::spatial::{Force, Motion, skew};

/// The workspace and results of [`rnea_derivatives`], sized once for a model (no allocation
/// per call).
#[derive(Debug, Clone)]
pub struct RneaDerivatives {
    /// `∂τ/∂q` (N×N): row `i` is joint torque `i`, column `k` the coordinate `q_k`.
    pub dtau_dq: DMatrix<f64>,
    /// `∂τ/∂q̇` (N×N).
    pub dtau_dqd: DMatrix<f64>,
    /// `∂τ/∂q̈ = D(q)` (N×N, both triangles filled, eq. 2).
    pub mass_matrix: DMatrix<f64>,
    /// Per joint: `ψ_k = v_{k−1} × S_k`.
    psi: Vec<Motion>,
    /// Per joint: `ā_k = a_{k−1} × S_k − ψ_k × v_{k−1}`.
    abar: Vec<Motion>,
    /// Per joint: the tool wrench's correction `T_k` (zero without a tool wrench).
    tool: Vec<Force>,
    /// Per joint: `h_f` of its body (the linear momentum), for `K_j`.
    hf: Vec<Vector3<f64>>,
    /// Per joint: `K₂₂` of its body.
    k22: Vec<Matrix3<f64>>,
}

impl RneaDerivatives {
    /// A workspace sized for `model`.
    pub fn new(model: &ArmModel) -> Self {
        let n = model.dof();
        Self {
            dtau_dq: DMatrix::zeros(n, n),
            dtau_dqd: DMatrix::zeros(n, n),
            mass_matrix: DMatrix::zeros(n, n),
            psi: vec![Motion::ZERO; n],
            abar: vec![Motion::ZERO; n],
            tool: vec![Force::ZERO; n],
            hf: vec![Vector3::zeros(); n],
            k22: vec![Matrix3::zeros(); n],
        }
    }
}

/// `∂τ/∂q`, `∂τ/∂q̇` and `∂τ/∂q̈ = D` of `τ = D(q) q̈ + C(q, q̇) + J_iwᵀ f_c` (eq. 2, gravity from
/// the model), with `f_c` (`[f; n]`, world axes, moment about the tool point) the wrench the
/// arm applies ON its environment, as in [`crate::arm::rnea::rnea_with_tool_wrench`], held
/// constant in world axes. Also leaves `τ` in `data.tau`, the body velocities and accelerations
/// in `data.v`, `data.a` (gravity included, `a_0 = [−g; 0]`) and the joint forces in `data.f`.
pub fn rnea_derivatives<'a>(
    model: &ArmModel,
    data: &mut ArmData,
    out: &'a mut RneaDerivatives,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    f_c: Option<&Vector6<f64>>,
) -> Result<&'a RneaDerivatives, InputError> {
    let n = model.dof();
    check_vector("q", q, n)?;
    check_vector("qd", qd, n)?;
    check_vector("qdd", qdd, n)?;
    if let Some(f) = f_c {
        check_finite("f_c", f.as_slice())?;
    }
    check_size(model, out)?;
    forward_kinematics_with_inertias(model, data, q);
    rnea_derivatives_after_fk(model, data, out, qd, qdd, true, f_c);
    check_result("rnea_derivatives: dtau_dq", out.dtau_dq.as_slice())?;
    check_result("rnea_derivatives: dtau_dqd", out.dtau_dqd.as_slice())?;
    Ok(out)
}

fn check_size(model: &ArmModel, out: &RneaDerivatives) -> Result<(), InputError> {
    if out.psi.len() != model.dof() {
        return Err(InputError::Length {
            what: "RneaDerivatives workspace",
            expected: model.dof(),
            got: out.psi.len(),
        });
    }
    Ok(())
}

/// [`rnea_derivatives`] after forward kinematics (the world inertias are computed when not
/// current); `gravity = false` drops gravity. The results are those of [`rnea_derivatives`].
pub fn rnea_derivatives_after_fk(
    model: &ArmModel,
    data: &mut ArmData,
    out: &mut RneaDerivatives,
    qd: &[f64],
    qdd: &[f64],
    gravity: bool,
    f_c: Option<&Vector6<f64>>,
) {
    world_inertias(model, data);
    let n = model.dof();
    let g = if gravity { *model.gravity() } else { Vector3::zeros() };
    let p = data.o_m_tool.translation;
    // Forward: v, a, f of every body; ψ_k, ā_k, K_j's parts, T_k.
    let mut v_prev = Motion::ZERO;
    let mut a_prev = Motion::new(-g, Vector3::zeros());
    for i in 0..n {
        let s = data.s[i];
        let vj = s.scale(qd[i]);
        let v = v_prev.add(&vj);
        let mut a = a_prev.add(&v.cross_motion(&vj));
        a.add_scaled(&s, qdd[i]);
        let psi = v_prev.cross_motion(&s);
        out.psi[i] = psi;
        let mut abar = a_prev.cross_motion(&s);
        let pv = psi.cross_motion(&v_prev);
        abar.v -= pv.v;
        abar.w -= pv.w;
        out.abar[i] = abar;
        let inertia = &data.inertia[i];
        let h = inertia.mul_motion(&v);
        data.f[i] = inertia.mul_motion(&a).add(&v.cross_force(&h));
        // K₂₂ = [ω]× I_O − I_O [ω]× − c νᵀ − ν cᵀ + 2(ν·c) I₃ − [h_n]×.
        let (nu, w, c) = (&v.v, &v.w, &inertia.h);
        let om = skew(w);
        let io_om = inertia.i_o * om;
        let mut k22 = -io_om.transpose() - io_om - c * nu.transpose() - nu * c.transpose() - skew(&h.n);
        let d = 2.0 * nu.dot(c);
        k22[(0, 0)] += d;
        k22[(1, 1)] += d;
        k22[(2, 2)] += d;
        out.k22[i] = k22;
        out.hf[i] = h.f;
        if let Some(fc) = f_c {
            let (f, m) = (fc.fixed_rows::<3>(0).into_owned(), fc.fixed_rows::<3>(3).into_owned());
            let wf = s.w.cross(&f);
            out.tool[i] = Force::new(-wf, -(s.w.cross(&m) + p.cross(&wf)));
        }
        data.v[i] = v;
        data.a[i] = a;
        v_prev = v;
        a_prev = a;
    }
    // Backward: subtree sums I^c, h_f^c, K₂₂^c and the bodies' force F^b; then row i (k ≤ i)
    // and column i (rows j < i) of the three matrices.
    let tool_force =
        f_c.map(|fc| Force::from_point(fc.fixed_rows::<3>(0).into_owned(), fc.fixed_rows::<3>(3).into_owned(), &p));
    let mut ic = crate::spatial::SpatialInertia::ZERO;
    let mut hf_c = Vector3::zeros();
    let mut k22_c = Matrix3::zeros();
    let mut fb = Force::ZERO;
    let dq = out.dtau_dq.as_mut_slice();
    let dqd = out.dtau_dqd.as_mut_slice();
    let mm = out.mass_matrix.as_mut_slice();
    for i in (0..n).rev() {
        ic.add_assign(&data.inertia[i]);
        hf_c += out.hf[i];
        k22_c += out.k22[i];
        fb = fb.add(&data.f[i]);
        let s = data.s[i];
        let total = match &tool_force {
            Some(t) => fb.add(t),
            None => fb,
        };
        data.f[i] = total;
        data.tau[i] = s.dot(&total);
        // u_i = I^c_i S_i, w_i = K^c_iᵀ S_i (angular part only: 2 h_f^c × S_v + K₂₂^cᵀ S_ω).
        let u = ic.mul_motion(&s);
        let w = hf_c.cross(&s.v) * 2.0 + k22_c.tr_mul(&s.w);
        for k in 0..=i {
            let (psi, abar, sk) = (&out.psi[k], &out.abar[k], &data.s[k]);
            let mut x = abar.dot(&u) + w.dot(&psi.w);
            if f_c.is_some() {
                x += s.dot(&out.tool[k]);
            }
            dq[k * n + i] = x;
            dqd[k * n + i] = w.dot(&sk.w) + 2.0 * psi.dot(&u);
            let m = sk.dot(&u);
            mm[k * n + i] = m;
            mm[i * n + k] = m;
        }
        if i > 0 {
            // Column i, rows j < i: S_j · ∂F_i/∂q_i and S_j · ∂F_i/∂q̇_i.
            let (psi, abar) = (&out.psi[i], &out.abar[i]);
            let kc = |x: &Motion| Force::new(hf_c.cross(&x.w) * -2.0, k22_c * x.w);
            let mut gq = s.cross_force(&fb).add(&ic.mul_motion(abar)).add(&kc(psi));
            if let Some(fc) = f_c {
                let jv = s.point_velocity(&p);
                gq.n += jv.cross(&fc.fixed_rows::<3>(0).into_owned());
            }
            let mut gqd = kc(&s);
            let ip = ic.mul_motion(psi);
            gqd.f += ip.f * 2.0;
            gqd.n += ip.n * 2.0;
            for j in 0..i {
                let sj = &data.s[j];
                dq[i * n + j] = sj.dot(&gq);
                dqd[i * n + j] = sj.dot(&gqd);
            }
        }
    }
}

/// Derivatives of the tool's motion (world axes, tool point, linear rows first), the terms of
/// the closed chain's constraint rows (eq. 35, 41, 47) and object acceleration:
/// the twist `t = J_iw q̇` and the classical acceleration `α = J_iw q̈ + J̇_iw q̇`
/// (`[p̈_tool; ω̇]`, no gravity) with respect to `q` and `q̇`. `∂t/∂q̇ = ∂α/∂q̈ = J_iw`, and the
/// pose's derivative is `J_iw` too (`[δp; δθ] = J_iw δq`).
#[derive(Debug, Clone)]
pub struct ToolMotionDerivatives {
    /// `∂(J_iw q̇)/∂q` (6×N).
    pub dtwist_dq: Matrix6xX<f64>,
    /// `∂(J_iw q̈ + J̇_iw q̇)/∂q` (6×N).
    pub dacc_dq: Matrix6xX<f64>,
    /// `∂(J_iw q̈ + J̇_iw q̇)/∂q̇ = ∂(J̇_iw q̇)/∂q̇` (6×N).
    pub dacc_dqd: Matrix6xX<f64>,
    /// The twist `J_iw q̇` (6).
    pub twist: Vector6<f64>,
    /// The classical acceleration `J_iw q̈ + J̇_iw q̇` (6).
    pub acc: Vector6<f64>,
}

impl ToolMotionDerivatives {
    /// A workspace sized for `model`.
    pub fn new(model: &ArmModel) -> Self {
        let n = model.dof();
        Self {
            dtwist_dq: Matrix6xX::zeros(n),
            dacc_dq: Matrix6xX::zeros(n),
            dacc_dqd: Matrix6xX::zeros(n),
            twist: Vector6::zeros(),
            acc: Vector6::zeros(),
        }
    }
}

/// [`ToolMotionDerivatives`] from the body velocities and accelerations a velocity pass at
/// `(q, q̇, q̈)` left in `data` (e.g. [`rnea_derivatives`]'s; with `gravity_included`, `a_0` was
/// `[−g; 0]`, removed here). With `ν_j, a_j` the last body's spatial velocity and acceleration,
/// `p` the tool point: `t = [ν + ω × p; ω]`, `α = [a_v + a_ω × p + ω × t_v; a_ω]`, and by the
/// chain rule through the module's `∂v/∂q_k`, `∂a/∂q_k`, `∂p/∂q_k = J_v,k`.
pub fn tool_motion_derivatives_after_velocities(
    model: &ArmModel,
    data: &ArmData,
    gravity_included: bool,
    out: &mut ToolMotionDerivatives,
) {
    let n = model.dof();
    let p = data.o_m_tool.translation;
    let v = data.v[n - 1];
    let mut a = data.a[n - 1];
    if gravity_included {
        a.v += model.gravity();
    }
    let tv = v.point_velocity(&p);
    let acc_v = a.v + a.w.cross(&p) + v.w.cross(&tv);
    out.twist = Vector6::new(tv.x, tv.y, tv.z, v.w.x, v.w.y, v.w.z);
    out.acc = Vector6::new(acc_v.x, acc_v.y, acc_v.z, a.w.x, a.w.y, a.w.z);
    let put = |m: &mut Matrix6xX<f64>, k: usize, lin: Vector3<f64>, ang: Vector3<f64>| {
        let mut col = m.column_mut(k);
        col[0] = lin.x;
        col[1] = lin.y;
        col[2] = lin.z;
        col[3] = ang.x;
        col[4] = ang.y;
        col[5] = ang.z;
    };
    let (mut v_prev, mut a_prev) = (Motion::ZERO, Motion::ZERO);
    for k in 0..n {
        let s = data.s[k];
        let psi = v_prev.cross_motion(&s);
        let jv = s.point_velocity(&p);
        // With respect to q_k (module doc, gravity-free a): ∂v = S_k × v + ψ_k,
        // ∂a = S_k × a + ā_k + ψ_k × v.
        let mut dv = s.cross_motion(&v);
        dv.v += psi.v;
        dv.w += psi.w;
        let mut abar = a_prev.cross_motion(&s);
        let pv = psi.cross_motion(&v_prev);
        abar.v -= pv.v;
        abar.w -= pv.w;
        let da = s.cross_motion(&a).add(&abar).add(&psi.cross_motion(&v));
        let dtv = dv.v + dv.w.cross(&p) + v.w.cross(&jv);
        put(&mut out.dtwist_dq, k, dtv, dv.w);
        let dacc = da.v + da.w.cross(&p) + a.w.cross(&jv) + dv.w.cross(&tv) + v.w.cross(&dtv);
        put(&mut out.dacc_dq, k, dacc, da.w);
        // With respect to q̇_k: ∂v = S_k, ∂a = S_k × v + 2ψ_k, p fixed.
        let mut da = s.cross_motion(&v);
        da.v += psi.v * 2.0;
        da.w += psi.w * 2.0;
        let dacc = da.v + da.w.cross(&p) + s.w.cross(&tv) + v.w.cross(&jv);
        put(&mut out.dacc_dqd, k, dacc, da.w);
        v_prev = data.v[k];
        a_prev = data.a[k];
        if gravity_included {
            a_prev.v += model.gravity();
        }
    }
}
