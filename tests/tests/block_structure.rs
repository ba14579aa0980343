//! The structured truth path: a load distribution with zero shares makes `D` (eq. 43)
//! block-diagonal, and the joint-space model and the solve skip the zeros
//! (`cc_core::chain::structure`). Its results equal the dense path's; the simulator, which now
//! integrates with Example 1's Φ (`D` block-diagonal) and a fast path for the RK4 stages,
//! follows the trajectory of the former truth (the chain's own Φ, Ψ of eq. 13, dense); and the
//! motion / internal split it reports is the chain's own distribution's.

use cc_core::chain::{
    Baumgarte, ClosedChainData, ClosedChainModel, forward_dynamics, forward_dynamics_stabilised, joint_space_model,
};
use cc_core::control::trajectory::MinimumJerk;
use cc_core::control::{Controller, ControllerOptions};
use cc_core::sim::{SimOptions, Simulator};
use cc_core::spatial::rotation_about;
use cc_core::{DistributionSpec, LoadDistribution, NullBasis, Se3};
use cc_tests::chain::{chain_of, nominal_configuration, nominal_object_pose, random_states};
use cc_tests::{Rng, assert_close};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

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
                // The strategy: arm by arm (no D, A, Φ or Ψ formed) exactly when the structure
                // says so; the dense model always assembles.
                let per_arm = model.structure().solves_per_arm();
                assert_eq!(per_arm, name.contains("the simulator's"), "{}", what("per-arm strategy"));
                assert_eq!(a.joint_space().is_none(), per_arm, "{}", what("joint-space model formed"));
                assert!(b.joint_space().is_some());
                let tol = 1e-12;
                let (x, y) = (a.solution().unwrap(), b.solution().unwrap());
                assert_close(&what("q̈"), x.qdd().as_slice(), y.qdd().as_slice(), tol);
                assert_close(&what("ε"), x.eps().as_slice(), y.eps().as_slice(), tol);
                assert_close(&what("f"), x.wrenches().as_slice(), y.wrenches().as_slice(), tol);
                assert_close(&what("ΦY"), x.motion_wrenches().as_slice(), y.motion_wrenches().as_slice(), tol);
                assert_close(&what("Ψε"), x.internal_wrenches().as_slice(), y.internal_wrenches().as_slice(), tol);
                assert_close(&what("Y"), x.y().as_slice(), y.y().as_slice(), tol);
                assert_close(
                    &what("object acceleration"),
                    x.object_acceleration().as_slice(),
                    y.object_acceleration().as_slice(),
                    tol,
                );
                assert_close(
                    &what("cond(AD⁻¹Aᵀ)"),
                    &[x.schur_condition_estimate()],
                    &[y.schur_condition_estimate()],
                    tol,
                );
                // The joint-space model of the block structure equals the dense one.
                joint_space_model(&model, &mut a, q, qd).unwrap();
                joint_space_model(&dense, &mut b, q, qd).unwrap();
                let (x, y) = (a.joint_space().unwrap(), b.joint_space().unwrap());
                assert_close(&what("D"), x.d().as_slice(), y.d().as_slice(), tol);
                assert_close(&what("H_m q̇"), x.hm_qdot().as_slice(), y.hm_qdot().as_slice(), tol);
                assert_close(&what("H_v"), x.hv().as_slice(), y.hv().as_slice(), tol);
                assert_close(&what("ΦᵀJ"), x.phi_t_j().as_slice(), y.phi_t_j().as_slice(), tol);
                assert_close(&what("ΦᵀJ̇q̇ + Φ̇ᵀJq̇"), x.object_bias().as_slice(), y.object_bias().as_slice(), tol);
                assert_close(&what("A"), x.a().as_slice(), y.a().as_slice(), tol);
                // Stabilised: both strategies again, when Ψ is eq. (13)'s.
                if model.structure().psi_eq13() {
                    let bg = Baumgarte { omega0: 30.0, zeta: 1.0 };
                    let x = forward_dynamics_stabilised(&model, &mut a, q, qd, &tau, bg).unwrap().qdd().clone();
                    let y = forward_dynamics_stabilised(&dense, &mut b, q, qd, &tau, bg).unwrap();
                    assert_close(&what("stabilised q̈"), x.as_slice(), y.qdd().as_slice(), 1e-11);
                }
            }
        }
    }
}

fn carry_path() -> MinimumJerk {
    let start = nominal_object_pose();
    let a = Se3::new(
        rotation_about(&Vector3::z(), 0.3) * start.rotation,
        start.translation + Vector3::new(0.05, 0.08, 0.1),
    );
    MinimumJerk::new(start, vec![(a, 0.5)]).unwrap()
}

/// A reference integrator: `chain` with the load distribution `phi` and Ψ of eq. (13), `D`
/// dense, every stage through [`forward_dynamics_stabilised`] (the assembled route), Baumgarte
/// as the simulator applies it.
/// With the chain's own Φ it is the simulator's former truth.
struct FormerTruth {
    model: ClosedChainModel,
    data: ClosedChainData,
    baumgarte: (f64, f64),
}

impl FormerTruth {
    fn new(chain: &ClosedChainModel, phi: LoadDistribution, baumgarte: (f64, f64)) -> Self {
        let spec = DistributionSpec { phi, psi: NullBasis::Eq13, psi_post: None };
        let model = chain.with_distribution(spec).unwrap().without_block_structure();
        let data = ClosedChainData::new(&model);
        Self { model, data, baumgarte }
    }

    fn qdd(&mut self, q: &DVector<f64>, qd: &DVector<f64>, tau: &[f64]) -> DVector<f64> {
        let (omega0, zeta) = self.baumgarte;
        let bg = Baumgarte { omega0, zeta };
        let fd = forward_dynamics_stabilised(&self.model, &mut self.data, q.as_slice(), qd.as_slice(), tau, bg);
        fd.unwrap().qdd().clone()
    }

    /// One classical RK4 step of length `h` with `tau` held.
    fn rk4(&mut self, q: &mut DVector<f64>, qd: &mut DVector<f64>, tau: &[f64], h: f64) {
        let (k1q, k1v) = (qd.clone(), self.qdd(q, qd, tau));
        let (q2, v2) = (&*q + &k1q * (h / 2.0), &*qd + &k1v * (h / 2.0));
        let (k2q, k2v) = (v2.clone(), self.qdd(&q2, &v2, tau));
        let (q3, v3) = (&*q + &k2q * (h / 2.0), &*qd + &k2v * (h / 2.0));
        let (k3q, k3v) = (v3.clone(), self.qdd(&q3, &v3, tau));
        let (q4, v4) = (&*q + &k3q * h, &*qd + &k3v * h);
        let (k4q, k4v) = (v4.clone(), self.qdd(&q4, &v4, tau));
        *q += (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * (h / 6.0);
        *qd += (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0);
    }
}

/// A controlled carry (0.5 s, 1 ms RK4, Baumgarte): the simulator, run as the scenario loop
/// runs it (evaluate, then step), follows the former truth's trajectory under the same torques
/// to 1e-9 — off the grasp manifold (drift ~1e-11) q̈ depends on Φ at that level — and the
/// dense, full-solve integration of its own truth (Example 1's Φ) to rounding.
#[test]
fn simulator_trajectory_equals_the_former_truth() {
    for (names, spec) in [
        (vec!["ur5", "panda"], DistributionSpec::example2(vec![0.5, 0.5])),
        (vec!["ur5", "panda"], DistributionSpec::example3()),
        (vec!["ur5", "panda", "panda"], DistributionSpec::example2(vec![0.2, 0.5, 0.3])),
    ] {
        let model = chain_of(&names, spec);
        let q0 = nominal_configuration(&model);
        let qd0 = vec![0.0; model.dof()];
        let opts = SimOptions { dt: 1e-3, ..SimOptions::default() };
        let mut sim = Simulator::new(&model, &q0, &qd0, opts).unwrap();
        assert!(sim.truth().structure().is_block_diagonal(), "the simulator's D is block-diagonal");
        let baumgarte = opts.baumgarte.unwrap();
        let mut former = FormerTruth::new(&model, model.distribution().phi.clone(), baumgarte);
        let mut first = vec![0.0; model.k()];
        first[0] = 1.0;
        let mut dense = FormerTruth::new(&model, LoadDistribution::Shares(first), baumgarte);
        let (mut q, mut qd) = (DVector::from_vec(q0.clone()), DVector::from_vec(qd0.clone()));
        let (mut q_dense, mut qd_dense) = (q.clone(), qd.clone());
        let mut ctrl = Controller::new(model.clone(), ControllerOptions::default()).unwrap();
        let path = carry_path();
        let eps_d = vec![0.0; model.constraint_dim()];
        let mut moved = 0.0f64;
        for step in 0..500 {
            let reference = path.sample(sim.time());
            let (sq, sqd) = (sim.q().clone(), sim.qd().clone());
            let tau = ctrl.step(sq.as_slice(), sqd.as_slice(), &reference, &eps_d, None, opts.dt).unwrap().clone();
            sim.evaluate(tau.as_slice()).unwrap();
            sim.step(tau.as_slice()).unwrap();
            former.rk4(&mut q, &mut qd, tau.as_slice(), opts.dt);
            dense.rk4(&mut q_dense, &mut qd_dense, tau.as_slice(), opts.dt);
            let what = format!("{names:?} {:?}, step {step}", model.distribution().phi);
            assert_close(&format!("{what}: q"), sim.q().as_slice(), q.as_slice(), 1e-9);
            assert_close(&format!("{what}: q̇"), sim.qd().as_slice(), qd.as_slice(), 1e-9);
            assert_close(&format!("{what}: q, dense"), sim.q().as_slice(), q_dense.as_slice(), 1e-11);
            assert_close(&format!("{what}: q̇, dense"), sim.qd().as_slice(), qd_dense.as_slice(), 1e-11);
            moved = moved.max((&q - DVector::from_vec(q0.clone())).amax());
        }
        assert!(moved > 0.05, "{names:?}: the carry should move the joints, moved {moved:.3e} rad");
    }
}

/// `Simulator::evaluate`'s wrenches and their split equal `forward_dynamics` with the chain's
/// own distribution (any Φ, Ψ, post-multiplier), and its ε is `ε_j = L_{j+1} f_{c,j+1}`.
#[test]
fn simulator_split_is_the_chains_own_distribution() {
    let mut rng = Rng::new(72);
    for names in [vec!["ur5", "panda"], vec!["ur5", "panda", "panda"]] {
        let k = names.len();
        let base = chain_of(&names, DistributionSpec::example3());
        let states = random_states(&base, 3, 73);
        let mut all = specs(k, &mut rng);
        let mut post = DistributionSpec::example3();
        post.psi_post = Some(DMatrix::identity(6 * (k - 1), 6 * (k - 1)) * 3.0);
        all.push(("example 3, Ψ post-multiplied".into(), post, false));
        for (name, spec, _) in all {
            let model = base.with_distribution(spec).unwrap();
            let opts = SimOptions { baumgarte: None, ..SimOptions::default() };
            let mut sim = Simulator::new(&model, &states[0].0, &states[0].1, opts).unwrap();
            assert_eq!(sim.split_distribution(), model.distribution());
            let truth = sim.truth().clone();
            let mut data = ClosedChainData::new(&model);
            for (q, qd) in &states {
                let tau = rng.vector(model.dof(), -20.0, 20.0);
                sim.reset(q, qd).unwrap();
                let s = sim.evaluate(&tau).unwrap();
                let data = forward_dynamics(&model, &mut data, q, qd, &tau).unwrap();
                let what = |x: &str| format!("{names:?} {name}: {x}");
                let tol = 1e-11;
                assert_close(&what("q̈"), s.qdd().as_slice(), data.qdd().as_slice(), tol);
                assert_close(&what("f"), s.wrenches().as_slice(), data.wrenches().as_slice(), tol);
                assert_close(
                    &what("motion ΦY"),
                    s.motion_wrenches().as_slice(),
                    data.motion_wrenches().as_slice(),
                    tol,
                );
                assert_close(
                    &what("internal Ψε"),
                    s.internal_wrenches().as_slice(),
                    data.internal_wrenches().as_slice(),
                    tol,
                );
                assert_close(&what("Y"), s.y().as_slice(), data.y().as_slice(), tol);
                assert_close(
                    &what("object acceleration"),
                    s.object_acceleration().as_slice(),
                    data.object_acceleration().as_slice(),
                    tol,
                );
                // ε of the simulator's truth (Example 1's Φ, Ψ of eq. 13): arm j+1's wrench at the CoM.
                let mut probe = ClosedChainData::new(&truth);
                let split_l = joint_space_model(&truth, &mut probe, q, qd).unwrap().distribution().l.clone();
                for j in 0..k - 1 {
                    let l = split_l.columns(6 * (j + 1), 6);
                    let f = s.wrenches().rows(6 * (j + 1), 6);
                    assert_close(
                        &what("ε_j = L_{j+1} f_{j+1}"),
                        (l * f).as_slice(),
                        &s.eps().as_slice()[6 * j..6 * j + 6],
                        1e-12,
                    );
                }
            }
        }
    }
}

/// For load shares with Ψ of eq. (13) the solve forms `ΦY` and `Ψε` by the closed forms
/// `c_i L_i⁻¹ Y` and `±L_i⁻¹ ε_j`; they equal the products with the formed `Φ` and `Ψ`.
#[test]
fn closed_form_wrenches_equal_the_products_with_phi_and_psi() {
    let mut rng = Rng::new(72);
    for names in [vec!["ur5", "panda"], vec!["ur5", "panda", "panda"]] {
        let k = names.len();
        let base = chain_of(&names, DistributionSpec::example3());
        let states = random_states(&base, 3, 73);
        let mut first = vec![0.0; k];
        first[0] = 1.0;
        let mut uneven: Vec<f64> = (1..=k).map(|i| i as f64).collect();
        let total: f64 = uneven.iter().sum();
        uneven.iter_mut().for_each(|c| *c /= total);
        for c in [first, vec![1.0 / k as f64; k], uneven] {
            let model = base.with_distribution(shares(&c, NullBasis::Eq13)).unwrap();
            let mut d = ClosedChainData::new(&model);
            for (q, qd) in &states {
                let tau = rng.vector(model.dof(), -20.0, 20.0);
                forward_dynamics(&model, &mut d, q, qd, &tau).unwrap();
                let what = |x: &str| format!("{names:?} shares {c:?}: {x}");
                // Arm 1 carrying is solved arm by arm: Φ and Ψ from the joint-space model.
                let (phi, psi) = {
                    let mut probe = ClosedChainData::new(&model);
                    let js = joint_space_model(&model, &mut probe, q, qd).unwrap();
                    (js.distribution().phi.clone(), js.distribution().psi.clone())
                };
                let d = d.solution().unwrap();
                let motion = &phi * d.y();
                let internal = &psi * d.eps();
                assert!(d.wrenches().norm() > 1.0, "{}", what("the wrenches are not trivial"));
                assert_close(&what("ΦY"), d.motion_wrenches().as_slice(), motion.as_slice(), 1e-12);
                assert_close(&what("Ψε"), d.internal_wrenches().as_slice(), internal.as_slice(), 1e-12);
                assert_close(&what("f"), d.wrenches().as_slice(), (motion + internal).as_slice(), 1e-12);
            }
        }
    }
}
