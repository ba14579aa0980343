//! The structured truth path: a load distribution with zero shares makes `D` (eq. 43)
//! block-diagonal, and the joint-space model and the solve skip the zeros
//! (`cc_core::block_structure`). Its results equal the dense path's.

use cc_core::closed_chain::{ClosedChainData, forward_dynamics};
use cc_core::{DistributionSpec, LoadDistribution, NullBasis};
use cc_tests::chain::{chain_of, random_states};
use cc_tests::{Rng, assert_close};
use nalgebra::{DMatrix, Matrix3, Vector3};

fn shares(c: &[f64], psi: NullBasis) -> DistributionSpec {
    DistributionSpec { phi: LoadDistribution::Shares(c.to_vec()), psi, psi_post: None }
}

/// Every kind of distribution for `k` arms, with whether it makes `D` block-diagonal.
fn specs(k: usize, rng: &mut Rng) -> Vec<(String, DistributionSpec, bool)> {
    let m = 6 * (k - 1);
    let equal = vec![1.0 / k as f64; k];
    let post = DMatrix::from_vec(m, m, rng.vector(m * m, -1.0, 1.0)) + DMatrix::identity(m, m) * 2.0;
    let beta = DMatrix::from_vec(m, 6, rng.vector(6 * m, -0.5, 0.5));
    let inertia = Matrix3::from_diagonal(&Vector3::new(0.03, 0.04, 0.05));
    let mut only_last = vec![0.0; k];
    only_last[k - 1] = 1.0;
    let mut first = vec![0.0; k];
    first[0] = 1.0;
    let mut e1_post = shares(&first, NullBasis::Eq13);
    e1_post.psi_post = Some(post.clone());
    let mut out = vec![
        ("example 1 (Ψ eq. 21)".to_string(), DistributionSpec::example1(k), true),
        ("arm 1 carries, Ψ eq. 13 (the simulator's)".to_string(), shares(&first, NullBasis::Eq13), true),
        ("arm 1 carries, Ψ post-multiplied".to_string(), e1_post, true),
        (format!("shares {only_last:?}"), shares(&only_last, NullBasis::Eq13), true),
        ("example 2".to_string(), DistributionSpec::example2(equal.clone()), false),
        ("example 3".to_string(), DistributionSpec::example3(), false),
        ("non-squeezing".to_string(), DistributionSpec::non_squeezing(&equal, &inertia, 3.0), false),
        ("random β".to_string(), DistributionSpec::beta(beta), false),
    ];
    if k == 3 {
        out.push(("shares [0.5, 0.5, 0]".into(), shares(&[0.5, 0.5, 0.0], NullBasis::Eq21), true));
        out.push(("shares [0, 0.4, 0.6]".into(), shares(&[0.0, 0.4, 0.6], NullBasis::Eq13), true));
        // The carrying arms are first and last: one coupled block, dense.
        out.push(("shares [0.7, 0, 0.3]".into(), shares(&[0.7, 0.0, 0.3], NullBasis::Eq13), false));
    }
    out
}

/// The lower triangle of the column-major n×n `s`, as a vector.
fn lower(s: &DMatrix<f64>) -> Vec<f64> {
    s.lower_triangle().as_slice().to_vec()
}

#[test]
fn block_diagonal_solve_equals_the_dense_solve() {
    let mut rng = Rng::new(70);
    for names in [vec!["ur5", "panda"], vec!["panda", "panda"], vec!["ur5", "panda", "panda"]] {
        let k = names.len();
        let base = chain_of(&names, DistributionSpec::example3());
        let states = random_states(&base, 3, 71);
        for (name, spec, block_diagonal) in specs(k, &mut rng) {
            let model = base.with_distribution(spec).unwrap();
            assert_eq!(model.structure().is_block_diagonal(), block_diagonal, "{names:?} {name}: structure");
            let dense = model.without_block_structure();
            let (mut a, mut b) = (ClosedChainData::new(&model), ClosedChainData::new(&dense));
            for (q, qd) in &states {
                let tau = rng.vector(model.dof(), -20.0, 20.0);
                forward_dynamics(&model, &mut a, q, qd, &tau).unwrap();
                forward_dynamics(&dense, &mut b, q, qd, &tau).unwrap();
                let what = |x: &str| format!("{names:?} {name}: {x}");
                let tol = 1e-12;
                assert_close(&what("D"), a.d.as_slice(), b.d.as_slice(), tol);
                assert_close(&what("H_m q̇"), a.hm_qdot.as_slice(), b.hm_qdot.as_slice(), tol);
                assert_close(&what("H_v"), a.hv.as_slice(), b.hv.as_slice(), tol);
                assert_close(&what("ΦᵀJ"), a.phi_t_j.as_slice(), b.phi_t_j.as_slice(), tol);
                assert_close(&what("ΦᵀJ̇q̇ + Φ̇ᵀJq̇"), a.object_bias.as_slice(), b.object_bias.as_slice(), tol);
                assert_close(&what("chol D"), &lower(&a.chol_d), &lower(&b.chol_d), tol);
                assert_close(&what("D⁻¹Aᵀ"), a.d_inv_at.as_slice(), b.d_inv_at.as_slice(), tol);
                assert_close(&what("q̈"), a.qdd.as_slice(), b.qdd.as_slice(), tol);
                assert_close(&what("ε"), a.eps.as_slice(), b.eps.as_slice(), tol);
                assert_close(&what("f"), a.wrenches.as_slice(), b.wrenches.as_slice(), tol);
                assert_close(&what("ΦY"), a.motion_wrenches.as_slice(), b.motion_wrenches.as_slice(), tol);
                assert_close(&what("Ψε"), a.internal_wrenches.as_slice(), b.internal_wrenches.as_slice(), tol);
                assert_close(&what("cond(AD⁻¹Aᵀ)"), &[a.schur_condition_estimate], &[b.schur_condition_estimate], tol);
                if block_diagonal {
                    // The factor really is block-diagonal: zero below the blocks.
                    let n = model.dof();
                    for &(off, size) in model.structure().blocks() {
                        for c in off..off + size {
                            assert!((off + size..n).all(|r| a.chol_d[(r, c)] == 0.0), "{}", what("chol D blocks"));
                        }
                    }
                }
            }
        }
    }
}
