//! `q̈` and `ε` of eq. (48) for the simulator's truth, arm by arm: the integrator's stages.
//!
//! The truth uses Example 1's `Φ = [L_1⁻¹; 0; …; 0]` (eq. 24) and Ψ of eq. (13). With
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
//! These are the numbers of [`crate::closed_chain::forward_dynamics`] on the truth (to
//! rounding), without forming the N×N `D` and the 6(k−1)×N `A` or copying them: each arm's
//! blocks are small and contiguous, with sizes the kernels know at compile time.

use nalgebra::DVector;

use crate::closed_chain::{ClosedChainData, ClosedChainModel, arm_terms, com_point_bias, com_point_twist};
use crate::error::{DynamicsError, check_vector};
use crate::linalg::{
    PIVOT_TOLERANCE, back_substitute, cholesky_slice, cholesky_slice_with_threshold, cholesky_solve_many,
    cholesky_solve_slice, dot6, gram,
};

use super::grasp_error_vector;

/// Per-arm and Schur buffers of the stage dynamics, sized once for the truth.
#[derive(Debug, Clone)]
pub(crate) struct StageDynamics {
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
    /// The columns of `U_1` (6 each).
    u1: Vec<[f64; 6]>,
    /// Per arm: `U_i q̇_i` (the CoM point's twist carried by tool i) and `w_i`.
    twist: Vec<[f64; 6]>,
    bias: Vec<[f64; 6]>,
}

impl StageDynamics {
    /// Buffers for `truth` (Example 1's Φ with Ψ of eq. 13, as [`super::Simulator::new`]
    /// builds it).
    pub(crate) fn new(truth: &ClosedChainModel) -> Self {
        let (k, m) = (truth.k(), truth.constraint_dim());
        let dofs: Vec<usize> = truth.arms().iter().map(|a| a.dof()).collect();
        Self {
            factor: dofs.iter().map(|&n| vec![0.0; n * n]).collect(),
            sweep: dofs.iter().map(|&n| vec![0.0; 7 * n]).collect(),
            schur: vec![0.0; m * m],
            gram: vec![[0.0; 49]; k],
            u1: vec![[0.0; 6]; dofs[0]],
            r: vec![0.0; m],
            twist: vec![[0.0; 6]; k],
            bias: vec![[0.0; 6]; k],
        }
    }

    /// `q̈` and `ε` (into `data.qdd`, `data.eps`) at `(q, q̇, τ)`, with Baumgarte `(ω₀, ζ)`
    /// (`Ȧq̇ → Ȧq̇ + 2ζω₀ Aq̇ + ω₀² e`, `e` into `err`). Also fills the per-arm terms, the grasp
    /// geometry and the object pose of `data`; its other fields are left as they were.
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
        for (i, arm) in truth.arms().iter().enumerate() {
            let (off, n) = (truth.offset(i), arm.dof());
            arm_terms(arm, &mut data.arms[i], &q[off..off + n], &qd[off..off + n]);
        }
        self.assemble(truth, data, tau);
        if let Some((w0, zeta)) = baumgarte {
            grasp_error_vector(truth, data, err);
            for (j, (r, e)) in self.r.chunks_exact_mut(6).zip(err.as_slice().chunks_exact(6)).enumerate() {
                for x in 0..6 {
                    let a_qdot = self.twist[j + 1][x] - self.twist[0][x];
                    r[x] += 2.0 * zeta * w0 * a_qdot + w0 * w0 * e[x];
                }
            }
        }
        self.solve(truth, data)
    }

    /// The per-arm blocks `D_1 + U_1ᵀΛU_1`, `D_i`, `[U_iᵀ, b_i]`, and `r ← Ȧq̇`.
    fn assemble(&mut self, truth: &ClosedChainModel, data: &mut ClosedChainData, tau: &[f64]) {
        for (i, ad) in data.arms.iter().enumerate() {
            let r_world = ad.o_m_tool.rotation * truth.grasps()[i].r_tool();
            data.grasp[i].r_world = r_world;
            data.grasp[i].twist = ad.tool_twist;
            self.twist[i] = com_point_twist(ad.tool_twist.as_slice(), &r_world);
            self.bias[i] = com_point_bias(&ad.jdot_qdot, &ad.tool_twist, &r_world);
            let (off, n) = (truth.offset(i), ad.jacobian.ncols());
            let sweep = &mut self.sweep[i];
            for (c, jc) in ad.jacobian.as_slice().chunks_exact(6).enumerate() {
                let u = com_point_twist(jc, &r_world);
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
        let (m_c, k_c) = (object.mass(), object.world_inertia(&data.object_pose.rotation));
        let omega = nalgebra::Vector3::new(self.twist[0][3], self.twist[0][4], self.twist[0][5]);
        let gyro = omega.cross(&(k_c * omega));
        let g = -truth.gravity() * m_c;
        let alpha = nalgebra::Vector3::new(self.bias[0][3], self.bias[0][4], self.bias[0][5]);
        let k_alpha = k_c * alpha;
        let w1 = &self.bias[0];
        let load = [
            m_c * w1[0] + g.x,
            m_c * w1[1] + g.y,
            m_c * w1[2] + g.z,
            k_alpha.x + gyro.x,
            k_alpha.y + gyro.y,
            k_alpha.z + gyro.z,
        ];
        let n1 = self.u1.len();
        let b1 = &mut self.sweep[0][6 * n1..];
        let d1 = &mut self.factor[0];
        // Lower triangle only: the factorisation and the sweeps read no other.
        for (c, u_c) in self.u1.iter().enumerate() {
            let k_u = k_c * nalgebra::Vector3::new(u_c[3], u_c[4], u_c[5]);
            let lu = [m_c * u_c[0], m_c * u_c[1], m_c * u_c[2], k_u.x, k_u.y, k_u.z];
            b1[c] -= dot6(u_c, &load);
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
        for (col, s_col) in self.schur.chunks_exact_mut(m).enumerate() {
            for (row, x) in s_col.iter_mut().enumerate() {
                *x = g1[(col % 6) * 7 + row % 6];
            }
        }
        for (j, g) in self.gram[1..].iter().enumerate() {
            for a in 0..6 {
                for b in 0..6 {
                    self.schur[(6 * j + b) * m + 6 * j + a] += g[b * 7 + a];
                }
                self.r[6 * j + a] += g[6 * 7 + a] - g1[6 * 7 + a];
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
