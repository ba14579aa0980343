//! The reduced model as the control law reads it (eq. 66–67): `B`, `Ḃq̇`, `ν` and `M` formed,
//! `Γ` and `Υ` applied, not formed.
//!
//! With [`ObjectTwist`], `Γ = [J⁺Lᵀ, N]` and `Υ = J⁺Mᵀ` with the block-diagonal
//! `J⁺ = Jᵀ(JJᵀ)⁻¹` (see the parent module). The law needs them only in
//! `Γτ_pˢ − (ΥȦ + ΓḂ)q̇`; per arm that is `J_i⁺ x_i + N_i z_i` for 6-vectors `x_i` and the arm's
//! self-motion rows `z_i`, and `J_i⁺ x = J_iᵀ (J_iJ_iᵀ)⁻¹ x` is one solve with the Cholesky factor
//! of the 6×6 `J_iJ_iᵀ` (as are the `J⁺` products of the null-space tracking and of `Ḃq̇`).
//! That replaces the explicit `(J_iJ_iᵀ)⁻¹`, `J_i⁺`, `Γ` (N×p) and `Υ` (N×6(k−1)) and their
//! products: the numbers are those of [`super::reduced_after_model`] to rounding.

use nalgebra::DVector;

use super::{ObjectTwist, ReducedData};
use crate::chain::{ClosedChainData, ClosedChainModel};
use crate::error::DynamicsError;
use crate::math::linalg::dot6;

/// `B`, `Ḃq̇`, `ν = Bq̇` and `M` into `red` for the state whose joint-space model is in `chain`
/// (as [`super::reduced_after_model`] fills them; `Γ`, `Υ` and the bias are left to
/// [`gamma_products`]). Fails as it does on a singular arm Jacobian.
pub(crate) fn reduced_for_control(
    model: &ClosedChainModel,
    chain: &ClosedChainData,
    pv: &mut ObjectTwist,
    red: &mut ReducedData,
    qd: &[f64],
) -> Result<(), DynamicsError> {
    pv.rows(model, chain, red)?;
    // ν = Bq̇: the object twist ΦᵀJq̇, then N_iᵀq̇_i per redundant arm.
    let qdv = nalgebra::DVectorView::from_slice(qd, qd.len());
    red.nu.rows_mut(0, 6).gemv(1.0, &chain.phi_t_j, &qdv, 0.0);
    let mut row = 6;
    for (i, arm) in model.arms().iter().enumerate() {
        let off = model.offset(i);
        for (c, n_c) in pv.null[i].as_slice().chunks_exact(arm.dof()).enumerate() {
            red.nu[row + c] = n_c.iter().zip(&qd[off..off + arm.dof()]).map(|(x, y)| x * y).sum();
        }
        row += arm.dof() - 6;
    }
    super::fill_m(chain, red)?;
    Ok(())
}

/// After [`reduced_for_control`]: the bias `(ΥȦ + ΓḂ)q̇` into `red.bias` and `Γτ_p − bias` into
/// `w` (N), arm by arm: `J_i⁺[L_iᵀ x_obj + M_iᵀ y] + N_i x_i,null` with `J_i⁺` applied by one
/// two-column solve (`x = Ḃq̇`, `y = Ȧq̇` for the bias; `x = τ_p`, `y = 0` for `Γτ_p`).
pub(crate) fn gamma_products(
    model: &ClosedChainModel,
    chain: &ClosedChainData,
    pv: &ObjectTwist,
    red: &mut ReducedData,
    tau_p: &DVector<f64>,
    w: &mut DVector<f64>,
) {
    let (c, m_rows) = (model.constraint_dim(), red.m.nrows());
    let m = red.m.as_slice();
    let mut row = 6;
    for (i, arm) in model.arms().iter().enumerate() {
        let (off, n) = (model.offset(i), arm.dof());
        let lever = &chain.grasp[i];
        // Column 0: L_iᵀ(Ḃq̇)_obj + M_iᵀȦq̇; column 1: L_iᵀ τ_p,obj.
        let mut x = [0.0; 12];
        for (col, src) in [red.bdot_qdot.as_slice(), tau_p.as_slice()].into_iter().enumerate() {
            x[6 * col..6 * col + 6].copy_from_slice(&lever.l_t_times(src));
        }
        for q in 0..6 {
            let m_col = &m[(6 * i + q) * m_rows..(6 * i + q) * m_rows + c];
            x[q] += m_col.iter().zip(chain.adot_qdot.iter()).map(|(a, b)| a * b).sum::<f64>();
        }
        pv.jjt_solve(i, &mut x, 2);
        let js = chain.arms[i].jacobian.as_slice();
        for (k, jk) in js.chunks_exact(6).enumerate() {
            red.bias[off + k] = dot6(jk, &x[..6]);
            w[off + k] = dot6(jk, &x[6..]);
        }
        for (cn, n_c) in pv.null[i].as_slice().chunks_exact(n).enumerate() {
            let (zb, zt) = (red.bdot_qdot[row + cn], tau_p[row + cn]);
            for (k, v) in n_c.iter().enumerate() {
                red.bias[off + k] += v * zb;
                w[off + k] += v * zt;
            }
        }
        row += n - 6;
    }
    for (x, b) in w.iter_mut().zip(red.bias.iter()) {
        *x -= b;
    }
}
