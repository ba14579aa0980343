//! Cross-algorithm identities of the single-arm layer: RNEA against CRBA, kinetic energy
//! against D, the power balance d/dt(T + V) = q̇ᵀτ, and eq. (2)'s tool-wrench term Jᵀf.

use cc_core::ArmData;
use cc_core::arm::{crba, energy, jacobian, rnea};
use cc_tests::{Rng, assert_close, test_models};
use nalgebra::{DVector, Vector6};

#[test]
fn rnea_equals_mass_matrix_times_qdd_plus_nle() {
    let mut rng = Rng::new(10);
    for model in test_models() {
        let mut data = ArmData::new(&model);
        let n = model.dof();
        for _ in 0..5 {
            let (q, qd, qdd) = (rng.vector(n, -3.0, 3.0), rng.vector(n, -2.0, 2.0), rng.vector(n, -5.0, 5.0));
            let tau = rnea::rnea(&model, &mut data, &q, &qd, &qdd).unwrap().clone();
            let c = rnea::nle(&model, &mut data, &q, &qd).unwrap().clone();
            let d = crba::crba(&model, &mut data, &q).unwrap().clone();
            let want = &d * DVector::from_column_slice(&qdd) + c;
            assert_close(&format!("{} τ = Dq̈ + C", model.name()), tau.as_slice(), want.as_slice(), 1e-11);
        }
    }
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    let mut rng = Rng::new(11);
    for model in test_models() {
        let mut data = ArmData::new(&model);
        let q = rng.vector(model.dof(), -3.0, 3.0);
        let d = crba::crba(&model, &mut data, &q).unwrap().clone();
        assert_close("D symmetric", d.as_slice(), d.transpose().as_slice(), 1e-14);
        assert!(d.clone().cholesky().is_some(), "{}: D not positive definite", model.name());
    }
}

#[test]
fn kinetic_energy_equals_half_qdot_d_qdot() {
    let mut rng = Rng::new(12);
    for model in test_models() {
        let mut data = ArmData::new(&model);
        let n = model.dof();
        let (q, qd) = (rng.vector(n, -3.0, 3.0), DVector::from_vec(rng.vector(n, -2.0, 2.0)));
        let t = energy::kinetic_energy(&model, &mut data, &q, qd.as_slice()).unwrap();
        let d = crba::crba(&model, &mut data, &q).unwrap();
        let want = 0.5 * qd.dot(&(d * &qd));
        assert_close("T = ½q̇ᵀDq̇", &[t], &[want], 1e-12);
    }
}

/// Along q(t) = q + q̇t + ½q̈t², the work rate of τ = RNEA(q, q̇, q̈) is the rate of change of
/// the total energy: d/dt(T + V) = q̇ᵀτ.
#[test]
fn power_balance_holds_along_any_motion() {
    let mut rng = Rng::new(13);
    let h = 1e-5;
    for model in test_models() {
        let mut data = ArmData::new(&model);
        let n = model.dof();
        for _ in 0..3 {
            let (q, qd, qdd) = (rng.vector(n, -3.0, 3.0), rng.vector(n, -2.0, 2.0), rng.vector(n, -5.0, 5.0));
            let tau = rnea::rnea(&model, &mut data, &q, &qd, &qdd).unwrap().clone();
            let mut energy_at = |t: f64| {
                let qt: Vec<f64> = (0..n).map(|i| q[i] + qd[i] * t + 0.5 * qdd[i] * t * t).collect();
                let vt: Vec<f64> = (0..n).map(|i| qd[i] + qdd[i] * t).collect();
                energy::kinetic_energy(&model, &mut data, &qt, &vt).unwrap()
                    + energy::potential_energy(&model, &mut data, &qt).unwrap()
            };
            let rate = (energy_at(h) - energy_at(-h)) / (2.0 * h);
            let power: f64 = qd.iter().zip(tau.iter()).map(|(a, b)| a * b).sum();
            assert_close(&format!("{} d/dt(T+V) = q̇ᵀτ", model.name()), &[rate], &[power], 1e-6);
        }
    }
}

#[test]
fn tool_wrench_adds_jacobian_transpose_times_wrench() {
    let mut rng = Rng::new(14);
    for model in test_models() {
        let mut data = ArmData::new(&model);
        let n = model.dof();
        let (q, qd, qdd) = (rng.vector(n, -3.0, 3.0), rng.vector(n, -2.0, 2.0), rng.vector(n, -5.0, 5.0));
        let f = Vector6::from_vec(rng.vector(6, -50.0, 50.0));
        let with = rnea::rnea_with_tool_wrench(&model, &mut data, &q, &qd, &qdd, &f).unwrap().clone();
        let without = rnea::rnea(&model, &mut data, &q, &qd, &qdd).unwrap().clone();
        let j = jacobian::jacobian(&model, &mut data, &q).unwrap();
        let want = without + j.transpose() * f;
        assert_close("τ + J_iwᵀ f_ci (eq. 2)", with.as_slice(), want.as_slice(), 1e-11);
    }
}

#[test]
fn crba_columns_equal_rnea_differences() {
    let mut rng = Rng::new(15);
    for model in test_models() {
        let mut data = ArmData::new(&model);
        let n = model.dof();
        let q = rng.vector(n, -3.0, 3.0);
        let zero = vec![0.0; n];
        let g = rnea::gravity_torques(&model, &mut data, &q).unwrap().clone();
        let d = crba::crba(&model, &mut data, &q).unwrap().clone();
        for c in 0..n {
            let mut e = vec![0.0; n];
            e[c] = 1.0;
            let col = rnea::rnea(&model, &mut data, &q, &zero, &e).unwrap() - &g;
            assert_close("D column from RNEA", d.column(c).as_slice(), col.as_slice(), 1e-12);
        }
    }
}
