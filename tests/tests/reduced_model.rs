//! The reduced-order model (report §6): eq. (55) identities, eq. (60) ≡ eq. (61), eq. (64)–(65)
//! reproduce the joint-space model, invariance under B, and finite differences of Ḃq̇ and the
//! null-space basis.

use cc_core::DistributionSpec;
use cc_core::chain::distribution::NullBasis;
use cc_core::chain::distribution::m_matrix;
use cc_core::chain::{ClosedChainData, ClosedChainModel, analysis_forms, joint_space_model};
use cc_core::reduced::{ObjectTwist, ReducedData, nu_dot_eq64, qdd_eq60, reduced_after_model, reduced_mass};
use cc_tests::chain::{chain_of, random_states};
use cc_tests::pseudovelocity::Mixed;
use cc_tests::{Rng, assert_close};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

fn chains() -> Vec<ClosedChainModel> {
    vec![
        chain_of(&["ur5", "ur5"], DistributionSpec::example3()),
        chain_of(&["panda", "panda"], DistributionSpec::example2(vec![0.4, 0.6])),
        chain_of(&["ur5", "panda"], DistributionSpec::example1(2)),
        chain_of(&["panda", "ur5", "panda"], DistributionSpec::example3()),
        chain_of(&["ur5", "panda", "ur5"], DistributionSpec::example2(vec![0.5, 0.2, 0.3])),
    ]
}

#[test]
fn m_of_the_reduced_model_is_psi_pinv_times_i_minus_phi_l() {
    // Each route of the reduced model's M — the closed form for load shares with Ψ of eq. (13),
    // Ψ's left inverse for any other Φ with an unmultiplied Ψ (eq. 13 or 21), the Gram route for
    // a post-multiplied Ψ — against M = Ψ⁺(I − ΦL) computed from its definition; MΨ = I and
    // MΦ = 0.
    let inertia = Matrix3::from_diagonal(&Vector3::new(0.03, 0.04, 0.05));
    let mut rng = Rng::new(42);
    let post = DMatrix::from_vec(6, 6, rng.vector(36, -1.0, 1.0)) + DMatrix::identity(6, 6) * 2.0;
    let beta = DMatrix::from_vec(6, 6, rng.vector(36, -0.5, 0.5));
    let with_basis = |mut spec: DistributionSpec, psi| {
        spec.psi = psi;
        spec
    };
    let mut post_multiplied = DistributionSpec::example3();
    post_multiplied.psi_post = Some(post);
    let more = [
        with_basis(DistributionSpec::example3(), NullBasis::Eq21),
        DistributionSpec::non_squeezing(&[0.5, 0.5], &inertia, 3.0),
        DistributionSpec::beta(beta),
        with_basis(DistributionSpec::example2(vec![0.3, 0.7]), NullBasis::Eq21),
        post_multiplied,
    ];
    let extra = more.into_iter().map(|spec| chain_of(&["ur5", "panda"], spec));
    for model in chains().into_iter().chain(extra) {
        let mut chain = ClosedChainData::new(&model);
        let mut red = ReducedData::new(&model);
        let mut pv = ObjectTwist::new(&model);
        let (k, c) = (model.k(), model.constraint_dim());
        let what = format!("{:?}", model.distribution());
        for (q, qd) in random_states(&model, 3, 41) {
            joint_space_model(&model, &mut chain, &q, &qd).unwrap();
            reduced_after_model(&model, &chain, &mut pv, &mut red, &qd).unwrap();
            let d = chain.joint_space().unwrap().distribution();
            let m = m_matrix(d);
            assert_close(&format!("{what}: M"), red.m.as_slice(), m.as_slice(), 1e-12);
            let eye = DMatrix::<f64>::identity(c, c);
            assert_close(&format!("{what}: MΨ = I"), (&red.m * &d.psi).as_slice(), eye.as_slice(), 1e-12);
            let zero = DMatrix::<f64>::zeros(c, 6);
            assert_close(&format!("{what}: MΦ = 0"), (&red.m * &d.phi).as_slice(), zero.as_slice(), 1e-12);
            assert_eq!(red.m.shape(), (c, 6 * k));
        }
    }
}

#[test]
fn eq55_identities_and_positive_definite_blocks() {
    for model in chains() {
        let mut chain = ClosedChainData::new(&model);
        let mut red = ReducedData::new(&model);
        let mut pv = ObjectTwist::new(&model);
        let (n, c) = (model.dof(), model.constraint_dim());
        let p = n - c;
        for (q, qd) in random_states(&model, 3, 40) {
            joint_space_model(&model, &mut chain, &q, &qd).unwrap();
            reduced_after_model(&model, &chain, &mut pv, &mut red, &qd).unwrap();
            assert_close(
                "AΥ = I",
                (chain.joint_space().unwrap().a() * &red.upsilon).as_slice(),
                DMatrix::<f64>::identity(c, c).as_slice(),
                1e-10,
            );
            assert_close(
                "AΓ = 0",
                (chain.joint_space().unwrap().a() * &red.gamma).as_slice(),
                DMatrix::<f64>::zeros(c, p).as_slice(),
                1e-10,
            );
            assert_close("BΥ = 0", (&red.b * &red.upsilon).as_slice(), DMatrix::<f64>::zeros(p, c).as_slice(), 1e-10);
            assert_close("BΓ = I", (&red.b * &red.gamma).as_slice(), DMatrix::<f64>::identity(p, p).as_slice(), 1e-10);
            let sum = &red.upsilon * chain.joint_space().unwrap().a() + &red.gamma * &red.b;
            assert_close("ΥA + ΓB = I", sum.as_slice(), DMatrix::<f64>::identity(n, n).as_slice(), 1e-10);
            assert!(reduced_mass(chain.joint_space().unwrap(), &red).cholesky().is_some(), "ΓᵀDΓ positive definite");
            // q̇ = Γν (eq. 58) for consistent rates.
            assert_close("q̇ = Γν", (&red.gamma * &red.nu).as_slice(), &qd, 1e-10);
        }
    }
}

#[test]
fn reduced_equations_reproduce_the_joint_space_model() {
    let mut rng = Rng::new(41);
    for model in chains() {
        let mut chain = ClosedChainData::new(&model);
        let mut red = ReducedData::new(&model);
        let mut pv = ObjectTwist::new(&model);
        for (q, qd) in random_states(&model, 3, 42) {
            let tau = rng.vector(model.dof(), -20.0, 20.0);
            // Eq. (65) is eq. (50) term by term on the manifold: the one solve of analysis_forms.
            let eps_eq65 = analysis_forms(&model, &mut chain, &q, &qd, &tau).unwrap().eps;
            reduced_after_model(&model, &chain, &mut pv, &mut red, &qd).unwrap();
            let (js, fd) = (chain.joint_space().unwrap(), chain.solution().unwrap());
            let nu_dot = nu_dot_eq64(js, &red, &tau).unwrap();
            assert_close("eq. (64) → eq. (60) q̈", qdd_eq60(&red, &nu_dot).as_slice(), fd.qdd().as_slice(), 1e-8);
            assert_close("eq. (65) ε", eps_eq65.as_slice(), fd.eps().as_slice(), 1e-8);
        }
    }
}

#[test]
fn qdd_does_not_depend_on_b() {
    let mut rng = Rng::new(43);
    for model in chains() {
        let (n, c) = (model.dof(), model.constraint_dim());
        let p = n - c;
        let mut chain = ClosedChainData::new(&model);
        let (mut red1, mut red2) = (ReducedData::new(&model), ReducedData::new(&model));
        let mut builtin = ObjectTwist::new(&model);
        let t = DMatrix::from_vec(p, p, rng.vector(p * p, -1.0, 1.0)) + DMatrix::identity(p, p) * 3.0;
        // Another B: the built-in one premultiplied by a constant nonsingular matrix, Γ and Υ
        // then found by inverting U (the generic path).
        let mut mixed = Mixed::new(&model, t, false);
        for (q, qd) in random_states(&model, 2, 44) {
            let tau = rng.vector(n, -20.0, 20.0);
            joint_space_model(&model, &mut chain, &q, &qd).unwrap();
            reduced_after_model(&model, &chain, &mut builtin, &mut red1, &qd).unwrap();
            reduced_after_model(&model, &chain, &mut mixed, &mut red2, &qd).unwrap();
            assert_close(
                "BΓ = I (generic inverse)",
                (&red2.b * &red2.gamma).as_slice(),
                DMatrix::<f64>::identity(p, p).as_slice(),
                1e-9,
            );
            let q1 = qdd_eq60(&red1, &nu_dot_eq64(chain.joint_space().unwrap(), &red1, &tau).unwrap());
            let q2 = qdd_eq60(&red2, &nu_dot_eq64(chain.joint_space().unwrap(), &red2, &tau).unwrap());
            assert_close("q̈ under another B", q2.as_slice(), q1.as_slice(), 1e-8);
        }
    }
}

/// Along q(t) = q + t q̇: Ḃq̇ = d/dt(B q̇), Γ̇ν = d/dt(Γ)ν equals −(ΥȦ + ΓḂ)Γν (eq. 62, so eq.
/// 60 ≡ eq. 61), and the tracked null-space basis moves as Ṅ = −J⁺J̇N.
#[test]
fn rates_of_the_reduced_model_match_finite_differences() {
    let h = 1e-6;
    for model in chains() {
        let mut chain = ClosedChainData::new(&model);
        let mut red = ReducedData::new(&model);
        for (q, qd) in random_states(&model, 2, 45) {
            let mut pv = ObjectTwist::new(&model);
            let qdv = DVector::from_column_slice(&qd);
            joint_space_model(&model, &mut chain, &q, &qd).unwrap();
            reduced_after_model(&model, &chain, &mut pv, &mut red, &qd).unwrap();
            let (bdot, bias, nu) = (red.bdot_qdot.clone(), red.bias.clone(), red.nu.clone());
            let at = |t: f64| {
                // Track the basis from q to q + t q̇ as a simulation would.
                let mut tracked = pv.clone();
                let qt: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + t * b).collect();
                let mut c2 = ClosedChainData::new(&model);
                let mut r2 = ReducedData::new(&model);
                joint_space_model(&model, &mut c2, &qt, &qd).unwrap();
                reduced_after_model(&model, &c2, &mut tracked, &mut r2, &qd).unwrap();
                (&r2.b * &qdv, &r2.gamma * &nu)
            };
            let (bp, gp) = at(h);
            let (bm, gm) = at(-h);
            assert_close("Ḃq̇", bdot.as_slice(), ((bp - bm) / (2.0 * h)).as_slice(), 1e-5);
            assert_close("Γ̇ν = −(ΥȦ + ΓḂ)Γν (eq. 62)", (-bias).as_slice(), ((gp - gm) / (2.0 * h)).as_slice(), 1e-5);
        }
    }
}
