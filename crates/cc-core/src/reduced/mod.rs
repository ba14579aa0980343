//! The reduced-order model (report §6, eq. 52–65): pseudovelocities `ν = B q̇`, `U = [A; B]`,
//! `U⁻¹ = [Υ Γ]`, `q̇ = Γν`, `q̈ = Γν̇ − (ΥȦ + ΓḂ)Γν` and the separated equations of motion
//! (eq. 64) and of the internal force (eq. 65).
//!
//! `B` is the designer's choice, behind the [`Pseudovelocity`] trait. The built-in
//! [`ObjectTwist`] makes ν the object twist (B = ΦᵀJ; then Γ = J⁺Lᵀ, Υ = J⁺Mᵀ in closed form),
//! extended for redundant arms by an orthonormal basis N_i of null(J_iw) per arm, kept
//! continuous in time (Ṅ = −J⁺J̇N), so ν = [object twist; self-motion] and Γ = [J⁺Lᵀ, N].

use nalgebra::{DMatrix, DVector, Matrix6xX, Vector6};

use crate::arm::jacobian::jacobian_time_derivative_after_velocities;
use crate::chain::distribution::{DistributionSpec, NullBasis, m_matrix_into, m_matrix_left_inverse_into};
use crate::chain::{ClosedChainData, ClosedChainModel, JointSpaceModel};
use crate::error::{DynamicsError, InputError, check_vector};
use crate::math::linalg::{
    cholesky_in_place, cholesky_slice, cholesky_solve_in_place, cholesky_solve_many, cholesky_solve_slice, dot6,
    invert_in_place,
};

mod for_control;

use for_control::{gamma_products, reduced_for_control};

/// A choice of pseudovelocities `ν = B(q) q̇` (eq. 52), `p = N − 6(k−1)` of them.
pub trait Pseudovelocity {
    /// Writes `B` (p×N) into `red.b` and `Ḃq̇` (p) into `red.bdot_qdot` for the state whose
    /// joint-space model is in `chain`, with joint rates `qd`.
    fn evaluate(
        &mut self,
        model: &ClosedChainModel,
        chain: &ClosedChainData,
        qd: &[f64],
        red: &mut ReducedData,
    ) -> Result<(), DynamicsError>;

    /// Writes `Γ` and `Υ` in closed form and returns `true`, or returns `false` to have them
    /// computed by inverting `U` (the default).
    fn closed_form_inverse(
        &mut self,
        _model: &ClosedChainModel,
        _chain: &ClosedChainData,
        _red: &mut ReducedData,
    ) -> Result<bool, DynamicsError> {
        Ok(false)
    }

    /// For the control law (eq. 66–67): whether [`Pseudovelocity::for_control`] and
    /// [`Pseudovelocity::control_products`] need only the lean joint-space model (the per-arm
    /// terms, the object twist, `ΦᵀJ`, `C`, `H_m q̇`, `H_v`, `A`, `Ȧq̇`, and `L` for load shares
    /// with Ψ of eq. 13; `D` and `Φ`, `Ψ` not formed). The default, `false`, has the controller
    /// assemble the whole model ([`crate::chain::joint_space_model`]).
    fn lean_control(&self) -> bool {
        false
    }

    /// For the control law: `B`, `Ḃq̇`, `ν = Bq̇` and `M` into `red`, and whatever
    /// [`Pseudovelocity::control_products`] reads, at the state whose joint-space model is in
    /// `chain`. The default is the analysis path: [`reduced_after_model`] (forming `Γ`, `Υ` and
    /// the bias) and `M` from the distribution. The servo reads `ν`'s first six rows as the
    /// object twist `[v_c; ω_c]` and the others as self-motion coordinates, so a `B` for
    /// control keeps `ΦᵀJ` as its first six rows.
    fn for_control(
        &mut self,
        model: &ClosedChainModel,
        chain: &ClosedChainData,
        qd: &[f64],
        red: &mut ReducedData,
    ) -> Result<(), DynamicsError>
    where
        Self: Sized,
    {
        reduced_after_model(model, chain, self, red, qd)?;
        fill_m(chain, red)
    }

    /// For the control law, after [`Pseudovelocity::for_control`]: `red.bias = (ΥȦ + ΓḂ)q̇` and
    /// `w = Γτ_p − (ΥȦ + ΓḂ)q̇` (N), the joint accelerations the law asks for. The default
    /// multiplies by the formed `Γ`.
    fn control_products(
        &self,
        _model: &ClosedChainModel,
        _chain: &ClosedChainData,
        red: &mut ReducedData,
        tau_p: &DVector<f64>,
        w: &mut DVector<f64>,
    ) {
        w.gemv(1.0, &red.gamma, tau_p, 0.0);
        *w -= &red.bias;
    }

    /// Forgets state kept between calls (for instance a basis tracked in time); called when the
    /// controller is reset.
    fn reset(&mut self) {}
}

/// `M` (6(k−1)×6k) into `red.m` from the distribution formed in `chain`, by the route the
/// model's distribution allows (decided when `red` was made): the closed form for load shares
/// with Ψ of eq. (13); Ψ's left inverse for any other `Φ` with an unmultiplied Ψ
/// ([`m_matrix_left_inverse_into`]); else `Ψ⁺(I − ΦL)` by its Gram matrix. The same `M`.
fn fill_m(chain: &ClosedChainData, red: &mut ReducedData) -> Result<(), DynamicsError> {
    match (&red.shares_inverse, red.psi_left_inverse) {
        (Some(ci), _) => shares_m_matrix(ci, &chain.dist.l, &mut red.m),
        (None, Some(basis)) => m_matrix_left_inverse_into(basis, &chain.grasp, &chain.dist, &mut red.m),
        (None, None) => m_matrix_into(&chain.dist, &mut red.m, &mut red.ptp, &mut red.psi_t_phi)
            .map_err(|column| DynamicsError::SingularU { column })?,
    }
    Ok(())
}

/// Buffers and results of the reduced-order model, sized once.
#[derive(Debug, Clone)]
pub struct ReducedData {
    /// `B` (p×N, eq. 52).
    pub b: DMatrix<f64>,
    /// `Ḃ q̇` (p, eq. 59).
    pub bdot_qdot: DVector<f64>,
    /// `Γ` (N×p, eq. 54): spans null(A); `q̇ = Γν` (eq. 58).
    pub gamma: DMatrix<f64>,
    /// `Υ` (N×6(k−1), eq. 54).
    pub upsilon: DMatrix<f64>,
    /// `ν = B q̇` (p).
    pub nu: DVector<f64>,
    /// `(ΥȦ + ΓḂ) q̇` (N), so that `q̈ = Γν̇ − bias` (eq. 60).
    pub bias: DVector<f64>,
    /// `M` (6(k−1)×6k) at this state.
    pub m: DMatrix<f64>,
    u: DMatrix<f64>,
    swaps: Vec<usize>,
    ptp: DMatrix<f64>,
    psi_t_phi: DMatrix<f64>,
    /// For load shares `c` with Ψ of eq. (13): rows 2…k of `C⁻¹`, where `[Φ Ψ] =
    /// blockdiag(L_i⁻¹)(C ⊗ I₆)`, `C = [c, −e₁ + e₂, …, −e₁ + e_k]` (k×k, det C = Σ c_i = 1).
    /// Then `M = (C⁻¹[2…k, :] ⊗ I₆) blockdiag(L_i)` (the rows of `[Φ Ψ]⁻¹` with `MΨ = I`,
    /// `MΦ = 0`), a constant times `L_i` per block.
    shares_inverse: Option<DMatrix<f64>>,
    /// Ψ's basis when it has no post-multiplier: `M` through Ψ's left inverse.
    psi_left_inverse: Option<NullBasis>,
    /// `Γ` and `Υ` belong to the last state ([`reduced_after_model`] formed them).
    pub(crate) gamma_current: bool,
}

impl ReducedData {
    /// Buffers for `model`.
    pub fn new(model: &ClosedChainModel) -> Self {
        let (n, c, k) = (model.dof(), model.constraint_dim(), model.k());
        let p = n - c;
        Self {
            b: DMatrix::zeros(p, n),
            bdot_qdot: DVector::zeros(p),
            gamma: DMatrix::zeros(n, p),
            upsilon: DMatrix::zeros(n, c),
            nu: DVector::zeros(p),
            bias: DVector::zeros(n),
            m: DMatrix::zeros(c, 6 * k),
            u: DMatrix::zeros(n, n),
            swaps: vec![0; n],
            ptp: DMatrix::zeros(c, c),
            psi_t_phi: DMatrix::zeros(c, 6),
            shares_inverse: model.structure().shares_with_eq13().and_then(shares_inverse),
            psi_left_inverse: match model.distribution() {
                DistributionSpec { psi, psi_post: None, .. } => Some(*psi),
                _ => None,
            },
            gamma_current: false,
        }
    }

    /// Number of pseudovelocities `p = N − 6(k−1)`.
    pub fn dim(&self) -> usize {
        self.nu.len()
    }
}

/// The built-in pseudovelocities: the object twist `ΦᵀJq̇`, then for each redundant arm its
/// self-motion coordinates `N_iᵀ q̇_i`.
#[derive(Debug, Clone)]
pub struct ObjectTwist {
    /// Orthonormal bases of null(J_iw), N_i×(N_i − 6), one per arm (empty for 6-joint arms).
    pub null: Vec<DMatrix<f64>>,
    /// `J_iw⁺ = J_iwᵀ(J_iw J_iwᵀ)⁻¹` (N_i×6), formed by the analysis path
    /// ([`reduced_after_model`]'s closed-form inverse) at its last state; the control path
    /// applies it through `jjt` without forming it.
    pub j_pinv: Vec<DMatrix<f64>>,
    jdot: Vec<Matrix6xX<f64>>,
    scratch: Vec<DVector<f64>>,
    /// Per arm: the Cholesky factor of `J_iw J_iwᵀ` (6×6, column-major) at the last state, by
    /// which both paths apply `J⁺` (the analysis path also forms it, into `j_pinv`).
    jjt: Vec<[f64; 36]>,
    initialized: bool,
}

impl ObjectTwist {
    /// For `model`; the null-space bases are set on the first evaluation.
    pub fn new(model: &ClosedChainModel) -> Self {
        let arms = model.arms();
        Self {
            null: arms.iter().map(|a| DMatrix::zeros(a.dof(), a.dof() - 6)).collect(),
            j_pinv: arms.iter().map(|a| DMatrix::zeros(a.dof(), 6)).collect(),
            jdot: arms.iter().map(|a| Matrix6xX::zeros(a.dof())).collect(),
            scratch: arms.iter().map(|a| DVector::zeros(a.dof())).collect(),
            jjt: vec![[0.0; 36]; arms.len()],
            initialized: false,
        }
    }

    /// Forgets the null-space bases: the next evaluation picks fresh ones (by SVD, allocating).
    /// Call it when the state jumps (a new simulation, a re-assembly).
    pub fn reset(&mut self) {
        self.initialized = false;
    }

    /// `J_i⁺ = J_iᵀ(J_iJ_iᵀ)⁻¹` (N_i×6) into `self.j_pinv[i]` from the Cholesky factor of
    /// `J_iJ_iᵀ` that [`ObjectTwist::rows`] left in `self.jjt[i]`.
    fn form_pinv(&mut self, i: usize, j: &Matrix6xX<f64>) {
        let n = j.ncols();
        let mut inv = [0.0; 36];
        for k in 0..6 {
            inv[k * 6 + k] = 1.0;
        }
        self.jjt_solve(i, &mut inv, 6);
        // J⁺[r, c] = J[:, r] · (JJᵀ)⁻¹[:, c]
        let jp = self.j_pinv[i].as_mut_slice();
        for (c, out) in jp.chunks_exact_mut(n).enumerate() {
            let inv_c = &inv[c * 6..c * 6 + 6];
            for (x, jr) in out.iter_mut().zip(j.as_slice().chunks_exact(6)) {
                *x = dot6(jr, inv_c);
            }
        }
    }

    fn fresh_basis(&mut self, i: usize, j: &Matrix6xX<f64>) {
        let n = j.ncols();
        let mut full = DMatrix::zeros(n, n);
        full.view_mut((0, 0), (6, n)).copy_from(j);
        let svd = full.svd(false, true);
        let Some(vt) = svd.v_t else { return };
        // Right singular vectors of the zero singular values, sorted by value.
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b]));
        for (c, &idx) in order.iter().take(n - 6).enumerate() {
            let mut v = vt.row(idx).transpose();
            // Sign convention: largest entry positive.
            let imax = v.iamax();
            if v[imax] < 0.0 {
                v = -v;
            }
            self.null[i].column_mut(c).copy_from(&v);
        }
    }
}

/// The singularity test of [`ObjectTwist`]'s `J⁺`: `J_iJ_iᵀ` is singular to working precision
/// when the squared ratio of the largest to the smallest diagonal entry of its Cholesky factor
/// (a lower bound of its condition number) reaches this.
const JJT_CONDITION_LIMIT: f64 = 1e12;

impl ObjectTwist {
    /// The Cholesky factor of `J_iJ_iᵀ` (6×6) into `self.jjt[i]`; `SingularJacobian` when it is
    /// not positive definite or its condition estimate reaches [`JJT_CONDITION_LIMIT`].
    fn factor_jjt(&mut self, i: usize, j: &Matrix6xX<f64>) -> Result<(), DynamicsError> {
        let l = &mut self.jjt[i];
        l.fill(0.0);
        for col in j.as_slice().chunks_exact(6) {
            for b in 0..6 {
                for a in b..6 {
                    l[b * 6 + a] += col[a] * col[b];
                }
            }
        }
        cholesky_slice(l, 6, 0.0).map_err(|_| DynamicsError::SingularJacobian { arm: i })?;
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for k in 0..6 {
            lo = lo.min(l[k * 6 + k]);
            hi = hi.max(l[k * 6 + k]);
        }
        if !((hi / lo).powi(2) < JJT_CONDITION_LIMIT) {
            return Err(DynamicsError::SingularJacobian { arm: i });
        }
        Ok(())
    }

    /// `(J_iJ_iᵀ)⁻¹ x` for the `m` columns of the column-major 6×m `x`, in place.
    pub(super) fn jjt_solve(&self, i: usize, x: &mut [f64], m: usize) {
        cholesky_solve_many(&self.jjt[i], 6, x, m, false);
    }

    /// [`ObjectTwist::track`] with `J⁺(J n_c)` by a solve.
    fn track_by_solves(&mut self, i: usize, j: &Matrix6xX<f64>) -> bool {
        let n = j.ncols();
        for c in 0..self.null[i].ncols() {
            // w = (I − J⁺J) n_c = n_c − Jᵀ (JJᵀ)⁻¹ (J n_c)
            let mut jn = Vector6::zeros();
            for r in 0..n {
                jn += j.column(r) * self.null[i][(r, c)];
            }
            cholesky_solve_slice(&self.jjt[i], 6, jn.as_mut_slice());
            let (nb, w) = (&mut self.null[i], &mut self.scratch[i]);
            for (r, x) in w.iter_mut().enumerate() {
                *x = nb[(r, c)] - dot6(j.column(r).as_slice(), jn.as_slice());
            }
            if !replace_orthonormalised(nb, c, w) {
                return false;
            }
        }
        true
    }
}

impl ObjectTwist {
    /// `B` (p×N) and `Ḃq̇` (p) into `red`, with `J_iJ_iᵀ` factored per arm (into `self.jjt`)
    /// and the null-space bases tracked: the one evaluation of the built-in pseudovelocities,
    /// for the analysis path ([`super::Pseudovelocity::evaluate`]) and the control path
    /// ([`reduced_for_control`]). Fails with `SingularJacobian` by [`ObjectTwist::factor_jjt`]'s
    /// test.
    fn rows(
        &mut self,
        model: &ClosedChainModel,
        chain: &ClosedChainData,
        red: &mut ReducedData,
    ) -> Result<(), DynamicsError> {
        object_rows(chain, red);
        let mut row = 6;
        for (i, arm) in model.arms().iter().enumerate() {
            let j = &chain.arms[i].jacobian;
            self.factor_jjt(i, j)?;
            let r = arm.dof() - 6;
            if r == 0 {
                continue;
            }
            if !self.initialized || !self.track_by_solves(i, j) {
                self.fresh_basis(i, j);
            }
            let off = model.offset(i);
            null_rows(red, &self.null[i], off, row);
            // Ṅᵀq̇ = −Nᵀ J̇ᵀ J⁺ᵀ q̇, J⁺ᵀq̇ = (JJᵀ)⁻¹ J q̇ (the tool twist).
            jacobian_time_derivative_after_velocities(arm, &chain.arms[i], &mut self.jdot[i]);
            let mut y = chain.arms[i].tool_twist;
            self.jjt_solve(i, y.as_mut_slice(), 1);
            let w = &mut self.scratch[i];
            w.gemv_tr(1.0, &self.jdot[i], &y, 0.0);
            for c in 0..r {
                red.bdot_qdot[row + c] = -self.null[i].column(c).dot(w);
            }
            row += r;
        }
        self.initialized = true;
        Ok(())
    }
}

/// `B = [ΦᵀJ; 0]` and `Ḃq̇ = [ΦᵀJ̇q̇ + Φ̇ᵀJq̇; …]`: the object rows of the built-in
/// pseudovelocities (eq. 36, 41), the self-motion rows of `B` zeroed for [`null_rows`].
fn object_rows(chain: &ClosedChainData, red: &mut ReducedData) {
    let p = red.b.nrows();
    let b = red.b.as_mut_slice();
    b.fill(0.0);
    for (col, src) in b.chunks_exact_mut(p).zip(chain.phi_t_j.as_slice().chunks_exact(6)) {
        col[..6].copy_from_slice(src);
    }
    red.bdot_qdot.as_mut_slice()[..6].copy_from_slice(chain.object_bias.as_slice());
}

/// Rows `row..row + r` of `B`: `N_iᵀ` (`nb`, N_i×r) on the arm's joints `off..off + N_i`.
fn null_rows(red: &mut ReducedData, nb: &DMatrix<f64>, off: usize, row: usize) {
    let p = red.b.nrows();
    let b = red.b.as_mut_slice();
    for (c, n_c) in nb.as_slice().chunks_exact(nb.nrows()).enumerate() {
        for (k, v) in n_c.iter().enumerate() {
            b[(off + k) * p + row + c] = *v;
        }
    }
}

/// Column `c` of the basis `nb` ← `w` made orthogonal to columns `0..c` (modified Gram–Schmidt)
/// and normalised; `false` (column `c` unchanged) when less than half of `w` is left, i.e. the
/// tracked basis lost a direction and must be picked afresh.
fn replace_orthonormalised(nb: &mut DMatrix<f64>, c: usize, w: &mut DVector<f64>) -> bool {
    for prev in 0..c {
        let d = nb.column(prev).dot(w);
        w.axpy(-d, &nb.column(prev), 1.0);
    }
    let norm = w.norm();
    if !(norm > 0.5) {
        return false;
    }
    w.unscale_mut(norm);
    nb.column_mut(c).copy_from(w);
    true
}

impl Pseudovelocity for ObjectTwist {
    fn evaluate(
        &mut self,
        model: &ClosedChainModel,
        chain: &ClosedChainData,
        qd: &[f64],
        red: &mut ReducedData,
    ) -> Result<(), DynamicsError> {
        let _ = qd; // Ḃq̇ comes from the tool twists, which `chain` holds.
        self.rows(model, chain, red)
    }

    /// The built-in pseudovelocities' control route applies `Γ` and `Υ` arm by arm without
    /// forming them (`reduced/for_control.rs`); it needs only the lean joint-space model.
    fn lean_control(&self) -> bool {
        true
    }

    fn for_control(
        &mut self,
        model: &ClosedChainModel,
        chain: &ClosedChainData,
        qd: &[f64],
        red: &mut ReducedData,
    ) -> Result<(), DynamicsError> {
        reduced_for_control(model, chain, self, red, qd)
    }

    fn control_products(
        &self,
        model: &ClosedChainModel,
        chain: &ClosedChainData,
        red: &mut ReducedData,
        tau_p: &DVector<f64>,
        w: &mut DVector<f64>,
    ) {
        gamma_products(model, chain, self, red, tau_p, w);
    }

    fn reset(&mut self) {
        ObjectTwist::reset(self);
    }

    fn closed_form_inverse(
        &mut self,
        model: &ClosedChainModel,
        chain: &ClosedChainData,
        red: &mut ReducedData,
    ) -> Result<bool, DynamicsError> {
        // Γ = [J⁺Lᵀ, N], Υ = J⁺Mᵀ (block-diagonal J⁺).
        for i in 0..model.k() {
            self.form_pinv(i, &chain.arms[i].jacobian);
        }
        fill_m(chain, red)?;
        let c = model.constraint_dim();
        let rows = red.gamma.nrows();
        red.gamma.as_mut_slice().fill(0.0);
        let mut col = 6;
        for (i, arm) in model.arms().iter().enumerate() {
            let (off, n) = (model.offset(i), arm.dof());
            // J⁺L_iᵀ: row [a, b] of J⁺ becomes [a, b]L_iᵀ = (L_i[a; b])ᵀ.
            let lever = &chain.grasp[i];
            let jp = self.j_pinv[i].as_slice();
            let g = red.gamma.as_mut_slice();
            for k in 0..n {
                let row =
                    lever.l_times(&[jp[k], jp[n + k], jp[2 * n + k], jp[3 * n + k], jp[4 * n + k], jp[5 * n + k]]);
                for (q, v) in row.into_iter().enumerate() {
                    g[q * rows + off + k] = v;
                }
            }
            for (c_null, src) in self.null[i].as_slice().chunks_exact(n).enumerate() {
                let start = (col + c_null) * rows + off;
                g[start..start + n].copy_from_slice(src);
            }
            col += n - 6;
            let u = red.upsilon.as_mut_slice();
            if let Some(ci) = &red.shares_inverse {
                // Υ = J⁺Mᵀ, block (i, j) = (C⁻¹)_{j+1,i} J_i⁺L_iᵀ: a multiple of Γ's object columns.
                let g = red.gamma.as_slice();
                for j in 0..c / 6 {
                    let scale = ci[(j, i)];
                    for q in 0..6 {
                        let (dst, src) = ((6 * j + q) * rows + off, q * rows + off);
                        for k in 0..n {
                            u[dst + k] = scale * g[src + k];
                        }
                    }
                }
                continue;
            }
            // Υ = J⁺Mᵀ, block i: Υ[off + k, s] = J⁺[k, :] · M[s, 6i..6i + 6].
            let (m_rows, m) = (red.m.nrows(), red.m.as_slice());
            for s in 0..c {
                let out = &mut u[s * rows + off..s * rows + off + n];
                out.fill(0.0);
                for (q, jp_q) in jp.chunks_exact(n).enumerate() {
                    let m_sq = m[(6 * i + q) * m_rows + s];
                    for (x, j) in out.iter_mut().zip(jp_q) {
                        *x += j * m_sq;
                    }
                }
            }
        }
        Ok(true)
    }
}

/// Rows 2…k of `C⁻¹` (see [`ReducedData`]) for the load shares `c` of a distribution with Ψ of
/// eq. (13) and no post-multiplier ([`crate::chain::BlockStructure::shares_with_eq13`]); `None`
/// if `C` were singular (the general path then runs).
fn shares_inverse(c: &[f64]) -> Option<DMatrix<f64>> {
    let k = c.len();
    let mut big_c = DMatrix::zeros(k, k);
    for (i, ci) in c.iter().enumerate() {
        big_c[(i, 0)] = *ci;
    }
    for j in 1..k {
        big_c[(0, j)] = -1.0;
        big_c[(j, j)] = 1.0;
    }
    let inv = big_c.try_inverse()?;
    Some(inv.rows(1, k - 1).into_owned())
}

/// `M = (C⁻¹[2…k, :] ⊗ I₆) blockdiag(L_i)` (6(k−1)×6k) from `ci` (rows 2…k of `C⁻¹`) and
/// `L = [L_1 … L_k]` (6×6k).
fn shares_m_matrix(ci: &DMatrix<f64>, l: &DMatrix<f64>, m: &mut DMatrix<f64>) {
    let rows = m.nrows();
    let (l, out) = (l.as_slice(), m.as_mut_slice());
    for i in 0..ci.ncols() {
        for j in 0..ci.nrows() {
            let scale = ci[(j, i)];
            for col in 6 * i..6 * i + 6 {
                let (src, dst) = (&l[6 * col..6 * col + 6], &mut out[col * rows + 6 * j..col * rows + 6 * j + 6]);
                for (x, v) in dst.iter_mut().zip(src) {
                    *x = scale * v;
                }
            }
        }
    }
}

/// Fills `red` — `B`, `Ḃq̇`, `Γ`, `Υ`, `ν`, and the bias `(ΥȦ + ΓḂ)q̇` — for the state whose
/// joint-space model is in `chain` (call [`crate::chain::joint_space_model`] first with
/// the same `qd`).
pub fn reduced_after_model(
    model: &ClosedChainModel,
    chain: &ClosedChainData,
    pv: &mut dyn Pseudovelocity,
    red: &mut ReducedData,
    qd: &[f64],
) -> Result<(), DynamicsError> {
    red.gamma_current = false;
    if chain.joint_space().is_none() {
        return Err(InputError::NotCurrent { what: "the joint-space model", call: "joint_space_model" }.into());
    }
    pv.evaluate(model, chain, qd, red)?;
    if !pv.closed_form_inverse(model, chain, red)? {
        let c = model.constraint_dim();
        red.u.rows_mut(0, c).copy_from(&chain.a);
        red.u.rows_mut(c, red.b.nrows()).copy_from(&red.b);
        invert_in_place(&mut red.u, &mut red.swaps).map_err(|column| DynamicsError::SingularU { column })?;
        red.upsilon.copy_from(&red.u.columns(0, c));
        red.gamma.copy_from(&red.u.columns(c, red.b.nrows()));
    }
    let qdv = nalgebra::DVectorView::from_slice(qd, qd.len());
    red.nu.gemv(1.0, &red.b, &qdv, 0.0);
    red.bias.gemv(1.0, &red.upsilon, &chain.adot_qdot, 0.0);
    red.bias.gemv(1.0, &red.gamma, &red.bdot_qdot, 1.0);
    red.gamma_current = true;
    Ok(())
}

/// The reduced model a control step used ([`crate::control::Controller::reduced_data`]): what
/// every step computes, and `Γ`, `Υ` only when that step formed them.
#[derive(Debug, Clone, Copy)]
pub struct ReducedTerms<'a> {
    pub(crate) red: &'a ReducedData,
}

impl<'a> ReducedTerms<'a> {
    /// `B` (p×N, eq. 52).
    pub fn b(&self) -> &'a DMatrix<f64> {
        &self.red.b
    }
    /// `Ḃ q̇` (p, eq. 59).
    pub fn bdot_qdot(&self) -> &'a DVector<f64> {
        &self.red.bdot_qdot
    }
    /// `ν = B q̇` (p).
    pub fn nu(&self) -> &'a DVector<f64> {
        &self.red.nu
    }
    /// `(ΥȦ + ΓḂ) q̇` (N, eq. 60).
    pub fn bias(&self) -> &'a DVector<f64> {
        &self.red.bias
    }
    /// `M` (6(k−1)×6k).
    pub fn m(&self) -> &'a DMatrix<f64> {
        &self.red.m
    }
    /// `Γ` (N×p, eq. 54), when the step formed it: the built-in pseudovelocities apply it arm
    /// by arm without forming it (`None`); a user's `B` by the default path forms it.
    pub fn gamma(&self) -> Option<&'a DMatrix<f64>> {
        self.red.gamma_current.then_some(&self.red.gamma)
    }
    /// `Υ` (N×6(k−1), eq. 54), as [`ReducedTerms::gamma`].
    pub fn upsilon(&self) -> Option<&'a DMatrix<f64>> {
        self.red.gamma_current.then_some(&self.red.upsilon)
    }
}

/// `ΓᵀDΓ` (p×p, eq. 64), positive definite. Allocates: for analysis.
pub fn reduced_mass(chain: JointSpaceModel<'_>, red: &ReducedData) -> DMatrix<f64> {
    red.gamma.transpose() * chain.d() * &red.gamma
}

/// `ν̇` from eq. (64): `ΓᵀDΓν̇ = Γᵀ{τ − C − H_v + (D[ΥȦ + ΓḂ] − H_m)Γν}`. Allocates.
pub fn nu_dot_eq64(chain: JointSpaceModel<'_>, red: &ReducedData, tau: &[f64]) -> Result<DVector<f64>, DynamicsError> {
    check_vector("tau", tau, chain.c().len())?;
    let rhs = DVector::from_column_slice(tau) - chain.c() - chain.hv() + chain.d() * &red.bias - chain.hm_qdot();
    let mut mass = reduced_mass(chain, red);
    cholesky_in_place(&mut mass).map_err(|pivot| DynamicsError::SingularInertia { pivot })?;
    let mut x = red.gamma.transpose() * rhs;
    cholesky_solve_in_place(&mass, &mut x);
    Ok(x)
}

// `ε` from eq. (65) — `AD⁻¹Aᵀε = AD⁻¹{τ − C − H_v − H_mΓν} + ȦΓν` — is eq. (50) term by term on
// the grasp manifold (`q̇ = Γν`): the one solve is `crate::chain::analysis_forms`'s `eps`.

/// `q̈ = Γν̇ − (ΥȦ + ΓḂ)Γν` (eq. 60).
pub fn qdd_eq60(red: &ReducedData, nu_dot: &DVector<f64>) -> DVector<f64> {
    &red.gamma * nu_dot - &red.bias
}
