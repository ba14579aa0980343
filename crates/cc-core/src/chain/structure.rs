//! The block structure of the closed chain's inertia `D = blockdiag(D_1, …, D_k) + JᵀΦΛΦᵀJ`
//! (eq. 43) implied by the load distribution, decided once per model from the distribution's
//! definition (never by testing numbers at run time), and the Cholesky factorisation and
//! triangular sweeps that exploit it.
//!
//! An arm whose block `Φ_i` (6×6, rows `6i..6i+6` of `Φ`) vanishes identically — a share of
//! exactly 0 in [`LoadDistribution::Shares`], e.g. arms 2…k of Example 1 (eq. 24) — has zero
//! columns in `ΦᵀJ` (6×N), so the rank-6 term `(ΦᵀJ)ᵀΛ(ΦᵀJ)` only couples the joints of the arms
//! that carry. `D` is then block-diagonal with contiguous diagonal blocks: one spanning the
//! arms from the first to the last carrying one, and one per other arm (its `D_i`). With one
//! block (every arm carries, or the carrying arms are first and last) it is dense.
//!
//! On a block-diagonal matrix the dense Cholesky factor is block-diagonal, and factoring and
//! solving block by block computes the same numbers (the dense algorithm's updates outside the
//! blocks only subtract products with zeros), with `Σ n_b³/3` instead of `N³/3` flops.
//!
//! The same definition decides the closed forms every layer may use, once: load shares
//! (`Φ_i = c_i L_i⁻¹`, eq. 25–28) make `ΦᵀJ`, `ΦY` and the object twist products with `L_i⁻¹`,
//! and Ψ of eq. (13) without a post-multiplier makes `A = ΨᵀJ`, `Ȧq̇` and `Ψε` differences of
//! the arms' levers ([`BlockStructure::shares`], [`BlockStructure::psi_eq13`],
//! [`BlockStructure::shares_with_eq13`]).

use nalgebra::DMatrix;

use crate::chain::distribution::{DistributionSpec, LoadDistribution, NullBasis};
use crate::math::linalg::{
    PIVOT_TOLERANCE, back_substitute_many, back_substitute_many_block, cholesky_block, cholesky_in_place,
    cholesky_solve_many, forward_substitute_many_block, max_diagonal,
};

/// Which arms carry load and the diagonal blocks of `D` (eq. 43) that follow.
#[derive(Debug, Clone, PartialEq)]
pub struct BlockStructure {
    /// Per arm: `Φ_i` may be nonzero (`false`: `Φ_i ≡ 0` and `Φ̇_i ≡ 0` by definition).
    carries: Vec<bool>,
    /// The joints `[start, end)` of the arms from the first to the last carrying one: the only
    /// rows and columns of `D` the rank-6 term `(ΦᵀJ)ᵀΛ(ΦᵀJ)` touches.
    coupled: (usize, usize),
    /// The diagonal blocks of `D`, `(first joint, size)`, in order, covering `0..N`.
    blocks: Vec<(usize, usize)>,
    /// `N`.
    dof: usize,
    /// `Some(c)` when `Φ_i = c_i L_i⁻¹` (load shares, eq. 25–28).
    shares: Option<Vec<f64>>,
    /// Ψ is eq. (13)'s with no post-multiplier.
    psi_eq13: bool,
    /// Example 1's Φ (arm 1 carries all, eq. 24) with Ψ of eq. (13) and a block-diagonal `D`.
    per_arm: bool,
}

impl BlockStructure {
    /// The structure of `distribution` for arms with `dofs[i]` joints each (validated spec).
    pub fn new(distribution: &DistributionSpec, dofs: &[usize]) -> Self {
        let carries: Vec<bool> = match &distribution.phi {
            // Φ_i = c_i L_i⁻¹ (eq. 25–28) and Φ̇_i = c_i d(L_i⁻¹)/dt: exactly zero for c_i = 0.
            LoadDistribution::Shares(c) => c.iter().map(|&ci| ci != 0.0).collect(),
            // Weighted (masses > 0), Moore–Penrose and the β family: every block may be nonzero.
            _ => vec![true; dofs.len()],
        };
        let mut offsets = Vec::with_capacity(dofs.len());
        let mut dof = 0;
        for &n in dofs {
            offsets.push(dof);
            dof += n;
        }
        let first = carries.iter().position(|&c| c).unwrap_or(0);
        let last = carries.iter().rposition(|&c| c).unwrap_or(dofs.len().saturating_sub(1));
        let coupled = (offsets[first], offsets[last] + dofs[last]);
        let mut blocks = Vec::new();
        for (i, (&off, &n)) in offsets.iter().zip(dofs).enumerate() {
            if i < first || i > last {
                blocks.push((off, n));
            } else if i == first {
                blocks.push((coupled.0, coupled.1 - coupled.0));
            }
        }
        let shares = match &distribution.phi {
            LoadDistribution::Shares(c) => Some(c.clone()),
            _ => None,
        };
        let psi_eq13 = distribution.psi == NullBasis::Eq13 && distribution.psi_post.is_none();
        let per_arm = psi_eq13
            && dofs.len() > 1
            && shares.as_deref().is_some_and(|c| c[0] == 1.0 && c[1..].iter().all(|&ci| ci == 0.0));
        Self { carries, coupled, blocks, dof, shares, psi_eq13, per_arm }
    }

    /// No block structure: every arm carries, `D` one dense block (valid for any distribution);
    /// the closed forms of `distribution` are kept.
    pub fn dense(distribution: &DistributionSpec, dofs: &[usize]) -> Self {
        let dof = dofs.iter().sum();
        Self {
            carries: vec![true; dofs.len()],
            coupled: (0, dof),
            blocks: vec![(0, dof)],
            per_arm: false,
            ..Self::new(distribution, dofs)
        }
    }

    /// The shares `c` when the distribution is load shares, `Φ_i = c_i L_i⁻¹` (eq. 25–28);
    /// `None` for the other distributions.
    pub fn shares(&self) -> Option<&[f64]> {
        self.shares.as_deref()
    }

    /// Ψ is eq. (13)'s, `[−L_1⁻¹ … ; L_{j+1}⁻¹]`, with no post-multiplier: `A = ΨᵀJ` and `Ψε`
    /// are differences of the arms' levers.
    pub fn psi_eq13(&self) -> bool {
        self.psi_eq13
    }

    /// The shares `c` when both closed forms hold — load shares with Ψ of eq. (13): then `ΦᵀJ`,
    /// `ΦY`, `Ψε`, `A`, the object twist and `M` all follow from the levers `L_i⁻¹` without
    /// forming `L`, `Φ` or `Ψ`.
    pub fn shares_with_eq13(&self) -> Option<&[f64]> {
        if self.psi_eq13 { self.shares() } else { None }
    }

    /// The forward dynamics (eq. 48–50) is solved arm by arm, without forming `D` or `A`:
    /// Example 1's `Φ = [L_1⁻¹; 0; …; 0]` (eq. 24) with Ψ of eq. (13), so that
    /// `D = blockdiag(D_1 + U_1ᵀΛU_1, D_2, …, D_k)` and `A`'s block row j is `−U_1` on arm 1's
    /// joints and `U_{j+1}` on arm j+1's (`U_i = L_i⁻ᵀJ_iw`; `chain/per_arm.rs`). The
    /// simulator's truth has this structure; [`BlockStructure::dense`] never does.
    pub fn solves_per_arm(&self) -> bool {
        self.per_arm
    }
    /// `Φ_i` of arm `i` may be nonzero; `false` when it vanishes by definition.
    pub fn carries(&self, i: usize) -> bool {
        self.carries[i]
    }

    /// The joints `[start, end)` coupled by the rank-6 term of `D` (eq. 43).
    pub fn coupled(&self) -> (usize, usize) {
        self.coupled
    }

    /// The diagonal blocks of `D`, `(first joint, size)`; one block `(0, N)` when `D` is dense.
    pub fn blocks(&self) -> &[(usize, usize)] {
        &self.blocks
    }

    /// `D` is block-diagonal with more than one block.
    pub fn is_block_diagonal(&self) -> bool {
        self.blocks.len() > 1
    }

    /// Overwrites the lower triangle of `d` (N×N, holding `D` with this structure: zero outside
    /// the blocks) with its Cholesky factor, block by block. Fails with the (global) index of
    /// the first pivot that is not positive or below [`PIVOT_TOLERANCE`] of the largest
    /// diagonal entry of `D` — the dense [`cholesky_in_place`]'s test.
    pub(crate) fn factor(&self, d: &mut DMatrix<f64>) -> Result<(), usize> {
        if !self.is_block_diagonal() {
            return cholesky_in_place(d);
        }
        let n = self.dof;
        let s = d.as_mut_slice();
        let threshold = PIVOT_TOLERANCE * max_diagonal(s, n, n);
        for &(off, size) in &self.blocks {
            cholesky_block(&mut s[off * n + off..], size, n, threshold).map_err(|j| off + j)?;
        }
        Ok(())
    }

    /// `B ← L⁻¹B` for the `m` columns of the column-major N×m `b`, `l` the factor from
    /// [`BlockStructure::factor`] (N×N, column-major).
    pub(crate) fn forward_many(&self, l: &[f64], b: &mut [f64], m: usize) {
        let n = self.dof;
        if !self.is_block_diagonal() {
            return cholesky_solve_many(l, n, b, m, true);
        }
        for &(off, size) in &self.blocks {
            forward_substitute_many_block(&l[off * n + off..], size, n, &mut b[off..], m);
        }
    }

    /// `B ← L⁻ᵀB`, as [`BlockStructure::forward_many`].
    pub(crate) fn back_many(&self, l: &[f64], b: &mut [f64], m: usize) {
        let n = self.dof;
        if !self.is_block_diagonal() {
            return back_substitute_many(l, n, b, m);
        }
        for &(off, size) in &self.blocks {
            back_substitute_many_block(&l[off * n + off..], size, n, &mut b[off..], m);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::distribution::NullBasis;

    fn shares(c: &[f64]) -> DistributionSpec {
        DistributionSpec { phi: LoadDistribution::Shares(c.to_vec()), psi: NullBasis::Eq13, psi_post: None }
    }

    #[test]
    fn blocks_follow_the_carrying_arms() {
        let s = BlockStructure::new(&shares(&[1.0, 0.0]), &[6, 7]);
        assert_eq!((s.blocks(), s.coupled(), s.is_block_diagonal()), (&[(0, 6), (6, 7)][..], (0, 6), true));
        let s = BlockStructure::new(&shares(&[0.0, 1.0, 0.0]), &[6, 7, 7]);
        assert_eq!(s.blocks(), &[(0, 6), (6, 7), (13, 7)]);
        assert_eq!(s.coupled(), (6, 13));
        let s = BlockStructure::new(&shares(&[0.5, 0.5, 0.0]), &[6, 7, 7]);
        assert_eq!(s.blocks(), &[(0, 13), (13, 7)]);
        let s = BlockStructure::new(&shares(&[0.5, 0.0, 0.5]), &[6, 7, 7]);
        assert_eq!((s.blocks(), s.is_block_diagonal()), (&[(0, 20)][..], false));
        assert!(!s.carries(1) && s.carries(2));
        let s = BlockStructure::new(&DistributionSpec::example3(), &[6, 7]);
        assert_eq!((s.blocks(), s.coupled(), s.is_block_diagonal()), (&[(0, 13)][..], (0, 13), false));
    }

    /// The closed forms follow the definition: load shares give `shares`, Ψ of eq. (13) without
    /// a post-multiplier gives `psi_eq13`, and both together `shares_with_eq13`; the dense
    /// structure keeps them.
    #[test]
    fn closed_forms_follow_the_definition() {
        let dofs = [6, 7];
        let ex2 = DistributionSpec::example2(vec![0.3, 0.7]);
        let s = BlockStructure::new(&ex2, &dofs);
        assert_eq!(
            (s.shares(), s.psi_eq13(), s.shares_with_eq13()),
            (Some(&[0.3, 0.7][..]), true, Some(&[0.3, 0.7][..]))
        );
        let d = BlockStructure::dense(&ex2, &dofs);
        assert_eq!((d.shares_with_eq13(), d.blocks()), (Some(&[0.3, 0.7][..]), &[(0, 13)][..]));
        // Example 1 is load shares with Ψ of eq. (21).
        let s = BlockStructure::new(&DistributionSpec::example1(2), &dofs);
        assert_eq!((s.shares(), s.psi_eq13(), s.shares_with_eq13()), (Some(&[1.0, 0.0][..]), false, None));
        let s = BlockStructure::new(&DistributionSpec::example3(), &dofs);
        assert_eq!((s.shares(), s.psi_eq13(), s.shares_with_eq13()), (None, true, None));
        let post = DistributionSpec { psi_post: Some(nalgebra::DMatrix::identity(6, 6)), ..ex2 };
        let s = BlockStructure::new(&post, &dofs);
        assert_eq!((s.psi_eq13(), s.shares_with_eq13()), (false, None));
    }
}
