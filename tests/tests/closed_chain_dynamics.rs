//! The closed-chain joint-space model and forward dynamics (report §4–5): physical invariance
//! under the designer's choices, consistency with the arm and object equations, eq. (49)–(51),
//! finite differences of the rates, and k = 3.

use cc_core::arm::rnea;
use cc_core::chain::distribution::m_matrix;
use cc_core::chain::{ClosedChainData, ClosedChainModel, analysis_forms, forward_dynamics, joint_space_model};
use cc_core::{ArmData, DistributionSpec, NullBasis};
use cc_tests::chain::{chain_of, random_states};
use cc_tests::{Rng, assert_close};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3, Vector6};

fn pairs() -> Vec<Vec<&'static str>> {
    vec![vec!["ur5", "ur5"], vec!["panda", "panda"], vec!["ur5", "panda"]]
}

fn torques(rng: &mut Rng, n: usize) -> Vec<f64> {
    rng.vector(n, -20.0, 20.0)
}

fn all_specs(k: usize, rng: &mut Rng) -> Vec<(&'static str, DistributionSpec)> {
    let beta = DMatrix::from_vec(6 * (k - 1), 6, rng.vector(36 * (k - 1), -0.5, 0.5));
    let inertia = Matrix3::from_diagonal(&Vector3::new(0.03, 0.04, 0.05));
    let shares: Vec<f64> = vec![1.0 / k as f64; k];
    let mut post = DistributionSpec::example2(shares.clone());
    post.psi_post = Some(
        DMatrix::from_vec(6 * (k - 1), 6 * (k - 1), rng.vector(36 * (k - 1) * (k - 1), -1.0, 1.0))
            + DMatrix::identity(6 * (k - 1), 6 * (k - 1)) * 2.0,
    );
    vec![
        ("example 1", DistributionSpec::example1(k)),
        ("example 2", DistributionSpec::example2(shares.clone())),
        ("example 3", DistributionSpec::example3()),
        ("non-squeezing", DistributionSpec::non_squeezing(&shares, &inertia, 3.0)),
        ("random β", DistributionSpec::beta(beta.clone())),
        ("random β, Ψ eq. 21", DistributionSpec { psi: NullBasis::Eq21, ..DistributionSpec::beta(beta) }),
        ("Ψ post-multiplied", post),
    ]
}

#[test]
fn qdd_and_true_wrenches_do_not_depend_on_the_distribution() {
    let mut rng = Rng::new(30);
    for names in pairs().into_iter().chain([vec!["ur5", "ur5", "panda"]]) {
        let k = names.len();
        let base = chain_of(&names, DistributionSpec::example3());
        let states = random_states(&base, 4, 31);
        let mut reference = ClosedChainData::new(&base);
        let specs = all_specs(k, &mut rng);
        for (q, qd) in &states {
            let tau = torques(&mut rng, base.dof());
            let reference = forward_dynamics(&base, &mut reference, q, qd, &tau).unwrap();
            let mut eps_differ = false;
            for (name, spec) in &specs {
                let model = base.with_distribution(spec.clone()).unwrap();
                let mut data = ClosedChainData::new(&model);
                forward_dynamics(&model, &mut data, q, qd, &tau).unwrap();
                let (fd, js) = (data.solution().unwrap(), data.joint_space().unwrap());
                let what = format!("{names:?} {name}");
                assert_close(&format!("{what}: q̈"), fd.qdd().as_slice(), reference.qdd().as_slice(), 1e-8);
                assert_close(&format!("{what}: f"), fd.wrenches().as_slice(), reference.wrenches().as_slice(), 1e-8);
                assert_close(
                    &format!("{what}: object acceleration"),
                    fd.object_acceleration().as_slice(),
                    reference.object_acceleration().as_slice(),
                    1e-8,
                );
                eps_differ |= (fd.eps() - reference.eps()).amax() > 1e-6;
                // ε = M f for this M (eq. 9).
                let m = m_matrix(js.distribution());
                assert_close(&format!("{what}: ε = Mf"), (&m * fd.wrenches()).as_slice(), fd.eps().as_slice(), 1e-8);
            }
            assert!(eps_differ, "ε should depend on the distribution");
        }
    }
}

/// `A = ΨᵀJ` (eq. 38), `ΦᵀJ` (eq. 36), `Ȧq̇ = Ψ̇ᵀJq̇ + ΨᵀJ̇q̇` (eq. 47) and the object bias
/// `ΦᵀJ̇q̇ + Φ̇ᵀJq̇` (eq. 41) as assembled (closed forms through `L_i⁻ᵀ` for Ψ of eq. 13 and for
/// load shares, products otherwise) equal the products of their definitions.
#[test]
fn constraint_and_object_terms_equal_their_definitions() {
    let mut rng = Rng::new(36);
    for names in [vec!["ur5", "panda"], vec!["ur5", "ur5", "panda"]] {
        let k = names.len();
        let base = chain_of(&names, DistributionSpec::example3());
        let states = random_states(&base, 2, 37);
        let mut specs = all_specs(k, &mut rng);
        specs.push(("example 2, Ψ eq. 13", DistributionSpec::example2(vec![1.0 / k as f64; k])));
        let mut e1 = DistributionSpec::example1(k);
        e1.psi = NullBasis::Eq13;
        specs.push(("example 1, Ψ eq. 13", e1));
        for (name, spec) in specs {
            let model = base.with_distribution(spec).unwrap();
            let mut data = ClosedChainData::new(&model);
            for (q, qd) in &states {
                let js = joint_space_model(&model, &mut data, q, qd).unwrap();
                let a = js.distribution().psi.transpose() * js.j();
                let ptj = js.distribution().phi.transpose() * js.j();
                assert_close(&format!("{names:?} {name}: A = ΨᵀJ"), js.a().as_slice(), a.as_slice(), 1e-13);
                assert_close(&format!("{names:?} {name}: ΦᵀJ"), js.phi_t_j().as_slice(), ptj.as_slice(), 1e-13);
                let (d, t, jd) = (js.distribution(), js.j_qdot(), js.jdot_qdot());
                let adot_qdot = d.psi_dot.transpose() * t + d.psi.transpose() * jd;
                let bias = d.phi_dot.transpose() * t + d.phi.transpose() * jd;
                assert_close(&format!("{names:?} {name}: Ȧq̇"), js.adot_qdot().as_slice(), adot_qdot.as_slice(), 1e-13);
                assert_close(&format!("{names:?} {name}: bias"), js.object_bias().as_slice(), bias.as_slice(), 1e-13);
            }
        }
    }
}

#[test]
fn wrenches_satisfy_each_arm_and_the_object() {
    let mut rng = Rng::new(32);
    for names in pairs().into_iter().chain([vec!["panda", "ur5", "ur5"]]) {
        let model = chain_of(&names, DistributionSpec::example2(vec![1.0 / names.len() as f64; names.len()]));
        let mut data = ClosedChainData::new(&model);
        for (q, qd) in random_states(&model, 4, 33) {
            let tau = torques(&mut rng, model.dof());
            forward_dynamics(&model, &mut data, &q, &qd, &tau).unwrap();
            let (fd, js) = (data.solution().unwrap(), data.joint_space().unwrap());
            // Each arm: τ_i = D_i q̈_i + C_i + J_iwᵀ f_ci (eq. 2).
            let mut tool_acc = Vec::new();
            for (i, arm) in model.arms().iter().enumerate() {
                let (off, n) = (model.offset(i), arm.dof());
                let mut ad = ArmData::new(arm);
                let f = Vector6::from_column_slice(&fd.wrenches().as_slice()[6 * i..6 * i + 6]);
                let t = rnea::rnea_with_tool_wrench(
                    arm,
                    &mut ad,
                    &q[off..off + n],
                    &qd[off..off + n],
                    &fd.qdd().as_slice()[off..off + n],
                    &f,
                )
                .unwrap();
                assert_close(&format!("{names:?} arm {i} eq. (2)"), t.as_slice(), &tau[off..off + n], 1e-8);
                let j = cc_core::arm::jacobian::jacobian(arm, &mut ad, &q[off..off + n]).unwrap().clone();
                let bias =
                    *cc_core::arm::jacobian::jdot_qdot(arm, &mut ad, &q[off..off + n], &qd[off..off + n]).unwrap();
                tool_acc.push(j * DVector::from_column_slice(&fd.qdd().as_slice()[off..off + n]) + bias);
            }
            // The object: every tool's acceleration implies the same CoM acceleration, and
            // Σ f = m(a_c − g), Σ n_c = K α + ω × Kω about the CoM.
            let omega = js.distribution().object_twist.fixed_rows::<3>(3).into_owned();
            let alpha = fd.object_acceleration().fixed_rows::<3>(3).into_owned();
            let a_c = fd.object_acceleration().fixed_rows::<3>(0).into_owned();
            let (mut force, mut moment) = (Vector3::zeros(), Vector3::zeros());
            for i in 0..model.k() {
                let r = js.grasp()[i].r_world;
                let a_t = tool_acc[i].fixed_rows::<3>(0).into_owned();
                let implied = a_t + alpha.cross(&r) + omega.cross(&omega.cross(&r));
                assert_close(
                    &format!("{names:?} CoM acceleration from tool {i}"),
                    implied.as_slice(),
                    a_c.as_slice(),
                    1e-7,
                );
                assert_close(
                    &format!("{names:?} ω̇ from tool {i}"),
                    tool_acc[i].fixed_rows::<3>(3).into_owned().as_slice(),
                    alpha.as_slice(),
                    1e-7,
                );
                let f = fd.wrenches().fixed_rows::<3>(6 * i).into_owned();
                let n = fd.wrenches().fixed_rows::<3>(6 * i + 3).into_owned();
                force += f;
                moment += n - r.cross(&f);
            }
            let m = model.object().mass();
            assert_close("Newton", force.as_slice(), ((a_c - model.gravity()) * m).as_slice(), 1e-8);
            let k_c = *js.k_c();
            assert_close("Euler", moment.as_slice(), (k_c * alpha + omega.cross(&(k_c * omega))).as_slice(), 1e-8);
        }
    }
}

#[test]
fn explicit_solution_eq49_eq50_and_delta() {
    let mut rng = Rng::new(34);
    for names in pairs() {
        let model = chain_of(&names, DistributionSpec::example3());
        let mut data = ClosedChainData::new(&model);
        for (q, qd) in random_states(&model, 3, 35) {
            let tau = torques(&mut rng, model.dof());
            let forms = analysis_forms(&model, &mut data, &q, &qd, &tau).unwrap();
            let (fd, js) = (data.solution().unwrap(), data.joint_space().unwrap());
            assert_close("eq. (49)", forms.qdd.as_slice(), fd.qdd().as_slice(), 1e-9);
            assert_close("eq. (50)", forms.eps.as_slice(), fd.eps().as_slice(), 1e-9);
            let d = &forms.delta;
            assert_close("Δ² = Δ", (d * d).as_slice(), d.as_slice(), 1e-9);
            let rank = d.clone().svd(false, false).rank(1e-8);
            assert_eq!(rank, model.dof() - 6, "rank Δ = N₁₂ − 6");
            // A q̈ + Ȧ q̇ = 0 (eq. 47) and D is positive definite (eq. 43).
            let acc = js.a() * fd.qdd() + js.adot_qdot();
            assert!(acc.amax() < 1e-9, "eq. (47) residual {}", acc.amax());
            assert!(js.d().clone().cholesky().is_some());
            assert!(fd.schur_condition_estimate().is_finite() && fd.schur_condition_estimate() >= 1.0);
        }
    }
}

/// Finite differences along q(t) = q + t q̇ for Φ̇ (every distribution), Ψ̇ and Ȧq̇.
#[test]
fn rates_match_finite_differences() {
    let h = 1e-6;
    let mut rng = Rng::new(36);
    for names in [vec!["ur5", "panda"], vec!["panda", "ur5", "ur5"]] {
        let k = names.len();
        let base = chain_of(&names, DistributionSpec::example3());
        for (name, spec) in all_specs(k, &mut rng) {
            let model = base.with_distribution(spec).unwrap();
            let mut data = ClosedChainData::new(&model);
            for (q, qd) in random_states(&model, 2, 37) {
                let at = |t: f64, data: &mut ClosedChainData| {
                    let qt: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + t * b).collect();
                    let js = joint_space_model(&model, data, &qt, &qd).unwrap();
                    (
                        js.distribution().phi.clone(),
                        js.distribution().psi.clone(),
                        js.a().clone() * DVector::from_column_slice(&qd),
                    )
                };
                let (pp, sp, ap) = at(h, &mut data);
                let (pm, sm, am) = at(-h, &mut data);
                let js = joint_space_model(&model, &mut data, &q, &qd).unwrap();
                let what = format!("{names:?} {name}");
                assert_close(
                    &format!("{what}: Φ̇"),
                    js.distribution().phi_dot.as_slice(),
                    ((pp - pm) / (2.0 * h)).as_slice(),
                    1e-6,
                );
                assert_close(
                    &format!("{what}: Ψ̇"),
                    js.distribution().psi_dot.as_slice(),
                    ((sp - sm) / (2.0 * h)).as_slice(),
                    1e-6,
                );
                assert_close(
                    &format!("{what}: Ȧq̇"),
                    js.adot_qdot().as_slice(),
                    ((ap - am) / (2.0 * h)).as_slice(),
                    1e-6,
                );
            }
        }
    }
}

#[test]
fn object_twist_is_the_same_from_every_tool() {
    for names in pairs() {
        let model = chain_of(&names, DistributionSpec::example1(2));
        let mut data = ClosedChainData::new(&model);
        for (q, qd) in random_states(&model, 3, 38) {
            let js = joint_space_model(&model, &mut data, &q, &qd).unwrap();
            assert!((js.a() * DVector::from_column_slice(&qd)).amax() < 1e-10, "A q̇ = 0 (eq. 38)");
            for i in 0..model.k() {
                // eq. (32): [v_i; ω_i] = L_iᵀ [v_c; ω_c]
                let want = js.grasp()[i].l().transpose() * js.distribution().object_twist;
                assert_close("eq. (32)", js.grasp()[i].twist.as_slice(), want.as_slice(), 1e-10);
            }
        }
    }
}

#[test]
fn bad_inputs_are_reported_not_panicked() {
    let model: ClosedChainModel = chain_of(&["ur5", "ur5"], DistributionSpec::example3());
    let mut data = ClosedChainData::new(&model);
    let n = model.dof();
    let err = forward_dynamics(&model, &mut data, &vec![0.0; n - 1], &vec![0.0; n], &vec![0.0; n]).unwrap_err();
    assert_eq!(err.to_string(), "q: expected length 12, got 11");
    let mut tau = vec![0.0; n];
    tau[3] = f64::NAN;
    let err = forward_dynamics(&model, &mut data, &vec![0.0; n], &vec![0.0; n], &tau).unwrap_err();
    assert!(err.to_string().contains("tau[3] is NaN"), "{err}");
    // Both UR5s fully stretched (q = 0), facing each other: A = ΨᵀJ has rank 5, and the call
    // says so instead of returning ε from a 1e-29 pivot.
    let err = forward_dynamics(&model, &mut data, &vec![0.0; n], &vec![0.0; n], &vec![0.0; n]).unwrap_err();
    assert!(err.to_string().contains("A·D⁻¹·Aᵀ (eq. 50) is singular"), "{err}");
    // Two identical arms on the same base, gripping the same point, both stretched out: their
    // Jacobians lose rank in the same direction, so A = [−L⁻ᵀJ, L⁻ᵀJ] does too.
    let arm = cc_tests::shipped("ur5");
    let grasp = cc_core::Grasp::new(cc_core::Se3::identity()).unwrap();
    let object = cc_core::RigidObject::solid_box(1.0, Vector3::new(0.1, 0.1, 0.1)).unwrap();
    let twins = ClosedChainModel::new(
        vec![arm.clone(), arm],
        object,
        vec![grasp; 2],
        *model.gravity(),
        DistributionSpec::example3(),
    )
    .unwrap();
    let mut twin_data = ClosedChainData::new(&twins);
    let q = [0.0; 12];
    let err = forward_dynamics(&twins, &mut twin_data, &q, &[0.0; 12], &[0.0; 12]).unwrap_err();
    assert!(err.to_string().contains("A·D⁻¹·Aᵀ (eq. 50) is singular"), "{err}");
}
