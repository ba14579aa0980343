//! `chain::forward_dynamics_derivatives` against central finite differences (one Richardson
//! step, error O(h⁴)) of the library's own forward dynamics (eq. 48): `∂q̈`, `∂ε`, `∂f` with
//! respect to `q`, `q̇` and `τ`, on 2- and 3-arm chains, for load shares with Ψ of eq. (13)
//! (Example 2), eq. (21) (Example 1), a post-multiplied Ψ and a block-diagonal `D`, Moore–Penrose
//! (Example 3) and the β family (also with a post-multiplied Ψ), at random
//! assembled states and off the grasp manifold (q perturbed, q̇ not in null(A)).

use cc_core::chain::{
    ClosedChainData, ClosedChainModel, ForwardDynamicsDerivatives, forward_dynamics, forward_dynamics_derivatives,
};
use cc_core::{DistributionSpec, NullBasis};
use cc_tests::chain::{chain_of, random_states};
use cc_tests::{Rng, assert_close};
use nalgebra::DMatrix;

/// Steps: q̈ is quadratic in q̇ and affine in τ, so the central difference is exact there up to
/// rounding and a large step keeps the rounding (∝ cond(KKT)/h) small; in q the Richardson
/// truncation error is O(h⁴).
const H_Q: f64 = 1e-3;
const H_QD: f64 = 1e-2;
const H_TAU: f64 = 1.0;
const TOL: f64 = 1e-8;

/// `(q̈, ε, f)` stacked.
fn outputs(model: &ClosedChainModel, data: &mut ClosedChainData, q: &[f64], qd: &[f64], tau: &[f64]) -> Vec<f64> {
    forward_dynamics(model, data, q, qd, tau).unwrap();
    let mut v = data.solution().unwrap().qdd().as_slice().to_vec();
    v.extend_from_slice(data.solution().unwrap().eps().as_slice());
    v.extend_from_slice(data.solution().unwrap().wrenches().as_slice());
    v
}

fn richardson(f: &mut dyn FnMut(f64) -> Vec<f64>, h: f64) -> Vec<f64> {
    let d = |f: &mut dyn FnMut(f64) -> Vec<f64>, h: f64| -> Vec<f64> {
        let (p, m) = (f(h), f(-h));
        p.iter().zip(&m).map(|(a, b)| (a - b) / (2.0 * h)).collect()
    };
    let (d1, d2) = (d(f, h), d(f, h / 2.0));
    d1.iter().zip(&d2).map(|(a, b)| (4.0 * b - a) / 3.0).collect()
}

fn stacked_column(a: &DMatrix<f64>, b: &DMatrix<f64>, c: &DMatrix<f64>, k: usize) -> Vec<f64> {
    let mut v: Vec<f64> = a.column(k).iter().copied().collect();
    v.extend(b.column(k).iter());
    v.extend(c.column(k).iter());
    v
}

fn check(model: &ClosedChainModel, label: &str, seed: u64, states: usize) {
    let n = model.dof();
    let mut rng = Rng::new(seed);
    let mut data = ClosedChainData::new(model);
    let mut fd_data = ClosedChainData::new(model);
    let mut out = ForwardDynamicsDerivatives::new(model).unwrap();
    for (s, (q0, qd0)) in random_states(model, states, seed).into_iter().enumerate() {
        for off_manifold in [false, true] {
            let (q, qd) = if off_manifold {
                let q: Vec<f64> = q0.iter().map(|x| x + rng.uniform(-0.03, 0.03)).collect();
                let qd: Vec<f64> = qd0.iter().map(|x| x + rng.uniform(-0.3, 0.3)).collect();
                (q, qd)
            } else {
                (q0.clone(), qd0.clone())
            };
            let tau = rng.vector(n, -20.0, 20.0);
            forward_dynamics_derivatives(model, &mut data, &mut out, &q, &qd, &tau).unwrap();
            let name = format!("{label} state {s} off-manifold {off_manifold}");
            let base = outputs(model, &mut fd_data, &q, &qd, &tau);
            let mut ours: Vec<f64> = out.qdd.as_slice().to_vec();
            ours.extend_from_slice(out.eps.as_slice());
            ours.extend_from_slice(out.wrenches.as_slice());
            assert_close(&format!("{name}: values"), &ours, &base, 1e-14);
            for k in 0..n {
                let shift = |x: &[f64], h: f64| {
                    let mut y = x.to_vec();
                    y[k] += h;
                    y
                };
                let fd = richardson(&mut |h| outputs(model, &mut fd_data, &shift(&q, h), &qd, &tau), H_Q);
                let an = stacked_column(&out.dqdd_dq, &out.deps_dq, &out.dwrenches_dq, k);
                assert_close(&format!("{name}: d/dq col {k}"), &an, &fd, TOL);
                let fd = richardson(&mut |h| outputs(model, &mut fd_data, &q, &shift(&qd, h), &tau), H_QD);
                let an = stacked_column(&out.dqdd_dqd, &out.deps_dqd, &out.dwrenches_dqd, k);
                assert_close(&format!("{name}: d/dqd col {k}"), &an, &fd, TOL);
                let fd = richardson(&mut |h| outputs(model, &mut fd_data, &q, &qd, &shift(&tau, h)), H_TAU);
                let an = stacked_column(&out.dqdd_dtau, &out.deps_dtau, &out.dwrenches_dtau, k);
                assert_close(&format!("{name}: d/dtau col {k}"), &an, &fd, TOL);
            }
        }
    }
}

#[test]
fn two_arms_example2_equal_finite_differences() {
    check(&chain_of(&["ur5", "panda"], DistributionSpec::example2(vec![0.3, 0.7])), "ur5+panda ex2", 1, 3);
}

#[test]
fn two_arms_example1_eq21_block_diagonal_equal_finite_differences() {
    let model = chain_of(&["panda", "ur5"], DistributionSpec::example1(2));
    assert!(model.structure().is_block_diagonal());
    check(&model, "panda+ur5 ex1", 2, 3);
}

#[test]
fn two_arms_post_multiplied_psi_equal_finite_differences() {
    let mut rng = Rng::new(9);
    let post = DMatrix::from_fn(6, 6, |r, c| if r == c { 2.0 } else { 0.0 } + rng.uniform(-0.3, 0.3));
    for basis in [NullBasis::Eq13, NullBasis::Eq21] {
        let spec = DistributionSpec {
            phi: cc_core::LoadDistribution::Shares(vec![0.5, 0.5]),
            psi: basis,
            psi_post: Some(post.clone()),
        };
        check(&chain_of(&["ur5", "ur5"], spec), &format!("ur5+ur5 post {basis:?}"), 3, 2);
    }
}

#[test]
fn three_arms_equal_finite_differences() {
    check(&chain_of(&["ur5", "panda", "ur5"], DistributionSpec::example2(vec![0.2, 0.5, 0.3])), "3 arms ex2", 4, 2);
    check(&chain_of(&["panda", "ur5", "panda"], DistributionSpec::example1(3)), "3 arms ex1", 5, 2);
}

#[test]
fn moore_penrose_and_beta_equal_finite_differences() {
    check(&chain_of(&["ur5", "panda"], DistributionSpec::example3()), "ur5+panda ex3", 6, 2);
    let mut rng = Rng::new(11);
    let beta = DMatrix::from_fn(6, 6, |_, _| rng.uniform(-0.3, 0.3));
    let mut spec = DistributionSpec::example3();
    spec.phi = cc_core::LoadDistribution::Beta(beta);
    spec.psi = NullBasis::Eq21;
    check(&chain_of(&["panda", "ur5"], spec), "panda+ur5 beta eq21", 7, 2);
    check(&chain_of(&["ur5", "panda", "panda"], DistributionSpec::example3()), "3 arms ex3", 8, 1);
    // Moore–Penrose's Φ through the levers with a Ψ that is not eq. (13)'s (ε changes, f not).
    let post = DMatrix::from_fn(6, 6, |r, c| if r == c { 1.5 } else { 0.0 } + rng.uniform(-0.2, 0.2));
    let spec = DistributionSpec { psi: NullBasis::Eq21, psi_post: Some(post), ..DistributionSpec::example3() };
    check(&chain_of(&["panda", "ur5"], spec), "panda+ur5 ex3 eq21 post", 9, 1);
}

/// The β family with a post-multiplied Ψ (its `Ψ_lin(·)β` terms go through `Qβ`), on 2 and 3
/// arms and both bases.
#[test]
fn beta_with_post_multiplied_psi_equal_finite_differences() {
    for (names, basis, seed) in
        [(vec!["ur5", "panda"], NullBasis::Eq13, 12), (vec!["panda", "ur5", "ur5"], NullBasis::Eq21, 13)]
    {
        let m = 6 * (names.len() - 1);
        let mut rng = Rng::new(seed);
        let beta = DMatrix::from_fn(m, 6, |_, _| rng.uniform(-0.3, 0.3));
        let post = DMatrix::from_fn(m, m, |r, c| if r == c { 1.5 } else { 0.0 } + rng.uniform(-0.2, 0.2));
        let spec = DistributionSpec { phi: cc_core::LoadDistribution::Beta(beta), psi: basis, psi_post: Some(post) };
        check(&chain_of(&names, spec), &format!("{} beta post {basis:?}", names.join("+")), seed, 1);
    }
}

#[test]
fn unsupported_distributions_are_refused() {
    let model = chain_of(&["ur5", "ur5"], DistributionSpec::example3());
    let spec = DistributionSpec::non_squeezing(&[0.5, 0.5], model.object().inertia(), model.object().mass());
    assert!(ForwardDynamicsDerivatives::new(&chain_of(&["ur5", "ur5"], spec)).is_err());
}
