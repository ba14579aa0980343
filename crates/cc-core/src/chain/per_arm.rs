//! The forward dynamics of eq. (48) arm by arm: the strategy [`crate::chain::forward_dynamics`]
//! takes when the model's structure allows it
//! ([`BlockStructure::solves_per_arm`](crate::chain::BlockStructure::solves_per_arm)), and every
//! evaluation of the simulator's truth, which is built with that structure.
//!
//! The model uses Example 1's `Φ = [L_1⁻¹; 0; …; 0]` (eq. 24) and Ψ of eq. (13). With
//! `U_i = L_i⁻ᵀ J_iw` (6×N_i, eq. 8: the twist of the object's CoM point carried by tool i per
//! joint rate) and `b_i = τ_i − C_i` (minus `H_m q̇ + H_v` on arm 1):
//!
//! - `D = blockdiag(D_1 + U_1ᵀΛU_1, D_2, …, D_k)` (eq. 43), factored per arm, `L_i L_iᵀ`;
//! - `A = ΨᵀJ` (eq. 38): block row j is `−U_1` on arm 1's joints and `U_{j+1}` on arm j+1's;
//! - `H_m q̇ + H_v = U_1ᵀ(Λ w_1 + y_bias)` on arm 1 (eq. 45–46), zero elsewhere, with `w_i` the
//!   CoM point's acceleration at `q̈ = 0` carried by tool i and `y_bias = [−m_c g; Ω_c K_c ω_c]`;
//! - with `Y_i = L_i⁻¹U_iᵀ` (N_i×6) and `y_i = L_i⁻¹b_i` (one forward sweep per arm),
//!   `A D⁻¹ Aᵀ` has blocks `(j, l) = Y_1ᵀY_1 + δ_jl Y_{j+1}ᵀY_{j+1}` and
//!   `r_j = (A D⁻¹ b + Ȧq̇)_j = −Y_1ᵀy_1 + Y_{j+1}ᵀy_{j+1} + (w_{j+1} − w_1)` (eq. 47, 50);
//! - `ε = (AD⁻¹Aᵀ)⁻¹ r`, `q̈_1 = L_1⁻ᵀ(y_1 + Y_1 Σ_j ε_j)`, `q̈_{j+1} = L_{j+1}⁻ᵀ(y_{j+1} − Y_{j+1} ε_j)`.
//!
//! These are the numbers of the assembled solve (`forward_dynamics.rs`) to rounding, without
//! forming the N×N `D` and the 6(k−1)×N `A` or copying them: each arm's blocks are small and
//! contiguous, with sizes the kernels know at compile time. A test asserts both routes agree
//! (`tests/tests/block_structure.rs`).
//!
//! Baumgarte stabilisation (the simulator's) replaces eq. (47) by
//! `A q̈ + Ȧ q̇ = −2ζω₀ A q̇ − ω₀² e` with `e` the grasp error vector
//! ([`crate::chain::grasp_error_vector`]), whose rate `A q̇` is with Ψ of eq. (13).

use nalgebra::DVector;

use crate::chain::forward_dynamics::{eq13_internal_wrenches, shares_motion_wrenches};
use crate::chain::grasp::GraspLever;
use crate::chain::grasp_error::grasp_error_vector;
use crate::chain::joint_space::{ClosedChainData, arm_terms};
use crate::chain::model::ClosedChainModel;
use crate::chain::results::Current;
use crate::error::{DynamicsError, check_vector};
use crate::math::linalg::{
    PIVOT_TOLERANCE, back_substitute, cholesky_condition_estimate, cholesky_slice, cholesky_slice_with_threshold,
    cholesky_solve_many, cholesky_solve_slice, dot6, gram,
};

/// Per-arm and Schur buffers of the arm-by-arm solve, sized once for a model whose structure
/// [`solves_per_arm`](crate::chain::BlockStructure::solves_per_arm).
#[derive(Debug, Clone)]
pub(crate) struct PerArmSolve {
    /// Per arm: `D_1 + U_1ᵀΛU_1`, then `D_i`, overwritten by its Cholesky factor (N_i×N_i,
    /// column-major).
    factor: Vec<Vec<f64>>,
    /// Per arm: `[U_iᵀ, b_i]` (N_i×7, column-major), overwritten by `[Y_i, y_i]`.
    sweep: Vec<Vec<f64>>,
    /// `A D⁻¹ Aᵀ` (6(k−1)×6(k−1)), overwritten by its Cholesky factor.
    schur: Vec<f64>,
    /// Per arm: `[Y_i, y_i]ᵀ[Y_i, y_i]` (7×7, column-major).
    gram: Vec<[f64; 49]>,
    /// `r`, overwritten by `ε`.
    r: Vec<f64>,
    /// `A q̇` (6(k−1)).
    a_qdot: Vec<f64>,
    /// The truth's load shares `[1, 0, …, 0]` (Example 1, eq. 24).
    carrier: Vec<f64>,
    /// The columns of `U_1` (6 each).
    u1: Vec<[f64; 6]>,
    /// Per arm: `U_i q̇_i` (the CoM point's twist carried by tool i) and `w_i`.
    twist: Vec<[f64; 6]>,
    bias: Vec<[f64; 6]>,
}

impl PerArmSolve {
    /// Buffers for `truth` (Example 1's Φ with Ψ of eq. 13).
    pub(crate) fn new(truth: &ClosedChainModel) -> Self {
        let (k, m) = (truth.k(), truth.constraint_dim());
        let dofs: Vec<usize> = truth.arms().iter().map(|a| a.dof()).collect();
        Self {
            factor: dofs.iter().map(|&n| vec![0.0; n * n]).collect(),
            sweep: dofs.iter().map(|&n| vec![0.0; 7 * n]).collect(),
            schur: vec![0.0; m * m],
            gram: vec![[0.0; 49]; k],
            u1: vec![[0.0; 6]; dofs[0]],
            a_qdot: vec![0.0; m],
            carrier: (0..k).map(|i| if i == 0 { 1.0 } else { 0.0 }).collect(),
            r: vec![0.0; m],
            twist: vec![[0.0; 6]; k],
            bias: vec![[0.0; 6]; k],
        }
    }

    /// `q̈` and `ε` (into `data.qdd`, `data.eps`) at `(q, q̇, τ)`, with Baumgarte `(ω₀, ζ)`
    /// (`Ȧq̇ → Ȧq̇ + 2ζω₀ Aq̇ + ω₀² e`, `e` into `err`). Also fills the per-arm terms, the grasp
    /// geometry, the object pose, twist and `K_c` of `data`; its other fields are left as
    /// they were.
    pub(crate) fn accelerations(
        &mut self,
        truth: &ClosedChainModel,
        data: &mut ClosedChainData,
        state: (&[f64], &[f64]),
        tau: &[f64],
        baumgarte: Option<(f64, f64)>,
        err: &mut DVector<f64>,
    ) -> Result<(), DynamicsError> {
        let (q, qd) = state;
        check_vector("q", q, truth.dof())?;
        check_vector("qd", qd, truth.dof())?;
        data.current = Current::default();
        for (i, arm) in truth.arms().iter().enumerate() {
            let (off, n) = (truth.offset(i), arm.dof());
            arm_terms(arm, &mut data.arms[i], &q[off..off + n], &qd[off..off + n]);
        }
        data.current.arms = true;
        self.accelerations_after_arms(truth, data, tau, baumgarte, err)
    }

    /// [`PerArmSolve::accelerations`] with the per-arm terms already in `data.arms` (at the
    /// state the caller means).
    pub(crate) fn accelerations_after_arms(
        &mut self,
        truth: &ClosedChainModel,
        data: &mut ClosedChainData,
        tau: &[f64],
        baumgarte: Option<(f64, f64)>,
        err: &mut DVector<f64>,
    ) -> Result<(), DynamicsError> {
        data.current = Current { arms: true, ..Current::default() };
        self.assemble(truth, data, tau);
        for (j, a) in self.a_qdot.chunks_exact_mut(6).enumerate() {
            for (x, v) in a.iter_mut().enumerate() {
                *v = self.twist[j + 1][x] - self.twist[0][x];
            }
        }
        if let Some((w0, zeta)) = baumgarte {
            grasp_error_vector(truth, data, err);
            for ((r, e), a) in
                self.r.chunks_exact_mut(6).zip(err.as_slice().chunks_exact(6)).zip(self.a_qdot.chunks_exact(6))
            {
                for x in 0..6 {
                    r[x] += 2.0 * zeta * w0 * a[x] + w0 * w0 * e[x];
                }
            }
        }
        self.solve(truth, data)
    }

    /// `A q̇` (6(k−1)) of the last [`PerArmSolve::accelerations`]: with Ψ of eq. (13), the rate
    /// of the grasp error.
    pub(crate) fn a_qdot(&self) -> &[f64] {
        &self.a_qdot
    }

    /// After [`PerArmSolve::accelerations`]: the object acceleration `U_1q̈_1 + w_1`,
    /// `Y = Λ ν̇ + [−m_c g; Ω_c K_c ω_c]` (eq. 5, [`crate::chain::object::RigidObject::y`]), the true wrenches `f = ΦY + Ψε` (eq. 14) with their parts by
    /// the truth's Φ and Ψ (`L_1⁻¹Y` on arm 1; `−L_1⁻¹Σε_j` on arm 1 and `L_{j+1}⁻¹ε_j`), the
    /// Cholesky factor of `AD⁻¹Aᵀ` (`chol_schur`) and its condition estimate.
    pub(crate) fn wrenches(&self, truth: &ClosedChainModel, data: &mut ClosedChainData) {
        let n1 = self.u1.len();
        let mut acc = nalgebra::Vector6::from_column_slice(&self.bias[0]);
        for (u_c, qdd) in self.u1.iter().zip(&data.qdd.as_slice()[..n1]) {
            for (a, u) in acc.iter_mut().zip(u_c) {
                *a += u * qdd;
            }
        }
        data.object_acceleration = acc;
        let object = truth.object();
        data.lambda = object.lambda(&data.k_c);
        let omega = data.dist.object_twist.fixed_rows::<3>(3).into_owned();
        data.y = object.y(&data.k_c, &acc, &omega, truth.gravity());
        shares_motion_wrenches(&self.carrier, &data.grasp, &data.y, &mut data.motion_wrenches);
        eq13_internal_wrenches(&data.grasp, &data.eps, &mut data.internal_wrenches);
        data.wrenches.copy_from(&data.motion_wrenches);
        data.wrenches += &data.internal_wrenches;
        data.chol_schur.as_mut_slice().copy_from_slice(&self.schur);
        data.schur_condition_estimate = cholesky_condition_estimate(&data.chol_schur);
        data.current.solution = true;
    }

    /// The per-arm blocks `D_1 + U_1ᵀΛU_1`, `D_i`, `[U_iᵀ, b_i]`, and `r ← Ȧq̇`.
    fn assemble(&mut self, truth: &ClosedChainModel, data: &mut ClosedChainData, tau: &[f64]) {
        for (i, ad) in data.arms.iter().enumerate() {
            let lever = GraspLever::new(&truth.grasps()[i], &ad.o_m_tool.rotation, ad.tool_twist);
            data.grasp[i] = lever;
            self.twist[i] = lever.l_inv_t_times(ad.tool_twist.as_slice());
            self.bias[i] = lever.l_inv_t_bias(&ad.jdot_qdot);
            let (off, n) = (truth.offset(i), ad.jacobian.ncols());
            let sweep = &mut self.sweep[i];
            for (c, jc) in ad.jacobian.as_slice().chunks_exact(6).enumerate() {
                let u = lever.l_inv_t_times(jc);
                for (x, v) in u.into_iter().enumerate() {
                    sweep[x * n + c] = v;
                }
                if i == 0 {
                    self.u1[c] = u;
                }
            }
            for (c, b) in sweep[6 * n..].iter_mut().enumerate() {
                *b = tau[off + c] - ad.tau[c];
            }
            self.factor[i].copy_from_slice(ad.mass_matrix.as_slice());
        }
        data.object_pose = data.arms[0].o_m_tool.compose(&truth.grasps()[0].x_tool_object);
        // Arm 1 carries the object: D_1 + U_1ᵀΛU_1 and b_1 − U_1ᵀ(Λw_1 + y_bias), Λ = blockdiag(m_c I, K_c).
        let object = truth.object();
        let k_c = object.world_inertia(&data.object_pose.rotation);
        data.dist.object_twist = nalgebra::Vector6::from_column_slice(&self.twist[0]);
        data.k_c = k_c;
        // Λw_1 + y_bias = Y at the object acceleration w_1 (eq. 5).
        let w1 = nalgebra::Vector6::from_column_slice(&self.bias[0]);
        let omega = data.dist.object_twist.fixed_rows::<3>(3).into_owned();
        let load = object.y(&k_c, &w1, &omega, truth.gravity());
        let n1 = self.u1.len();
        let b1 = &mut self.sweep[0][6 * n1..];
        let d1 = &mut self.factor[0];
        // Lower triangle only: the factorisation and the sweeps read no other.
        for (c, u_c) in self.u1.iter().enumerate() {
            let lu = object.lambda_times(&k_c, u_c);
            b1[c] -= dot6(u_c, load.as_slice());
            for (d, u_r) in d1[c * n1 + c..c * n1 + n1].iter_mut().zip(&self.u1[c..]) {
                *d += dot6(u_r, &lu);
            }
        }
        for (j, r) in self.r.chunks_exact_mut(6).enumerate() {
            for x in 0..6 {
                r[x] = self.bias[j + 1][x] - self.bias[0][x];
            }
        }
    }

    /// Factors, sweeps, the Schur complement and `ε`, then `q̈` per arm.
    fn solve(&mut self, truth: &ClosedChainModel, data: &mut ClosedChainData) -> Result<(), DynamicsError> {
        let m = self.r.len();
        // The block factorisation's pivot test: relative to the largest diagonal entry of D.
        let scale = self
            .factor
            .iter()
            .zip(truth.arms())
            .flat_map(|(f, arm)| (0..arm.dof()).map(move |c| f[c * arm.dof() + c].abs()))
            .fold(0.0, f64::max);
        for (i, (f, s)) in self.factor.iter_mut().zip(self.sweep.iter_mut()).enumerate() {
            let n = s.len() / 7;
            cholesky_slice_with_threshold(f, n, PIVOT_TOLERANCE * scale)
                .map_err(|p| DynamicsError::SingularInertia { pivot: truth.offset(i) + p })?;
            cholesky_solve_many(f, n, s, 7, true);
        }
        // [Y_i, y_i]ᵀ[Y_i, y_i] per arm: Y_iᵀY_i and Y_iᵀy_i.
        for ((s, g), arm) in self.sweep.iter().zip(self.gram.iter_mut()).zip(truth.arms()) {
            gram(s, arm.dof(), 7, g);
        }
        // A D⁻¹ Aᵀ = Y_1ᵀY_1 in every block, plus Y_{j+1}ᵀY_{j+1} on the diagonal blocks;
        // r_j += Y_{j+1}ᵀy_{j+1} − Y_1ᵀy_1.
        let g1 = &self.gram[0];
        for (bc, block_col) in self.schur.chunks_exact_mut(6 * m).enumerate() {
            let g = &self.gram[bc + 1];
            for (b, col) in block_col.chunks_exact_mut(m).enumerate() {
                for (br, block) in col.chunks_exact_mut(6).enumerate() {
                    let diagonal = br == bc;
                    for (a, x) in block.iter_mut().enumerate() {
                        *x = g1[b * 7 + a] + if diagonal { g[b * 7 + a] } else { 0.0 };
                    }
                }
            }
            for a in 0..6 {
                self.r[6 * bc + a] += g[6 * 7 + a] - g1[6 * 7 + a];
            }
        }
        cholesky_slice(&mut self.schur, m, PIVOT_TOLERANCE)
            .map_err(|pivot| DynamicsError::SingularConstraint { pivot })?;
        cholesky_solve_slice(&self.schur, m, &mut self.r);
        data.eps.as_mut_slice().copy_from_slice(&self.r);
        // q̈_i = L_i⁻ᵀ(y_i − Y_i λ_i): λ_1 = −Σ_j ε_j, λ_{j+1} = ε_j.
        let mut sum = [0.0; 6];
        for e in self.r.chunks_exact(6) {
            for (s, v) in sum.iter_mut().zip(e) {
                *s -= v;
            }
        }
        let qdd = data.qdd.as_mut_slice();
        for (i, (f, s)) in self.factor.iter().zip(&self.sweep).enumerate() {
            let (off, n) = (truth.offset(i), s.len() / 7);
            let lambda = if i == 0 { &sum[..] } else { &self.r[6 * (i - 1)..6 * i] };
            let out = &mut qdd[off..off + n];
            out.copy_from_slice(&s[6 * n..]);
            for (col, l) in s[..6 * n].chunks_exact(n).zip(lambda) {
                for (x, y) in out.iter_mut().zip(col) {
                    *x -= y * l;
                }
            }
            back_substitute(f, n, out);
        }
        Ok(())
    }
}
