//! Finite-difference checks of every derivative the single-arm layer computes analytically:
//! J from forward kinematics, J̇q̇ from d/dt(J q̇), gravity torques from ∂V/∂q.

use cc_core::ArmData;
use cc_core::arm::{energy, jacobian, kinematics, rnea};
use cc_core::spatial::log_so3;
use cc_tests::{Rng, assert_close, test_models};

const H: f64 = 1e-6;

fn perturbed(q: &[f64], dir: &[f64], t: f64) -> Vec<f64> {
    q.iter().zip(dir).map(|(a, d)| a + t * d).collect()
}

#[test]
fn jacobian_equals_derivative_of_tool_pose() {
    let mut rng = Rng::new(1);
    for model in test_models() {
        let mut data = ArmData::new(&model);
        let n = model.dof();
        for _ in 0..5 {
            let q = rng.vector(n, -3.0, 3.0);
            let j = jacobian::jacobian(&model, &mut data, &q).unwrap().clone();
            for c in 0..n {
                let mut e = vec![0.0; n];
                e[c] = 1.0;
                let xp = kinematics::tool_pose(&model, &mut data, &perturbed(&q, &e, H)).unwrap();
                let xm = kinematics::tool_pose(&model, &mut data, &perturbed(&q, &e, -H)).unwrap();
                let dp = (xp.translation - xm.translation) / (2.0 * H);
                let dw = log_so3(&(xp.rotation * xm.rotation.transpose())) / (2.0 * H);
                let fd = [dp.x, dp.y, dp.z, dw.x, dw.y, dw.z];
                assert_close(&format!("{} J column {c}", model.name()), j.column(c).as_slice(), &fd, 1e-7);
            }
        }
    }
}

#[test]
fn jdot_qdot_equals_derivative_of_jacobian_times_qdot() {
    let mut rng = Rng::new(2);
    for model in test_models() {
        let mut data = ArmData::new(&model);
        let n = model.dof();
        for _ in 0..5 {
            let q = rng.vector(n, -3.0, 3.0);
            let qd = rng.vector(n, -2.0, 2.0);
            let bias = *jacobian::jdot_qdot(&model, &mut data, &q, &qd).unwrap();
            let jp = jacobian::jacobian(&model, &mut data, &perturbed(&q, &qd, H)).unwrap()
                * nalgebra::DVector::from_column_slice(&qd);
            let jm = jacobian::jacobian(&model, &mut data, &perturbed(&q, &qd, -H)).unwrap()
                * nalgebra::DVector::from_column_slice(&qd);
            let fd = (jp - jm) / (2.0 * H);
            assert_close(&format!("{} J̇q̇", model.name()), bias.as_slice(), fd.as_slice(), 1e-6);
        }
    }
}

#[test]
fn tool_twist_equals_jacobian_times_qdot() {
    let mut rng = Rng::new(3);
    for model in test_models() {
        let mut data = ArmData::new(&model);
        let n = model.dof();
        let q = rng.vector(n, -3.0, 3.0);
        let qd = rng.vector(n, -2.0, 2.0);
        jacobian::jdot_qdot(&model, &mut data, &q, &qd).unwrap();
        let twist = data.tool_twist;
        let j = jacobian::jacobian(&model, &mut data, &q).unwrap() * nalgebra::DVector::from_column_slice(&qd);
        assert_close(&format!("{} tool twist", model.name()), twist.as_slice(), j.as_slice(), 1e-12);
    }
}

#[test]
fn gravity_torques_equal_gradient_of_potential_energy() {
    let mut rng = Rng::new(4);
    for model in test_models() {
        let mut data = ArmData::new(&model);
        let n = model.dof();
        for _ in 0..5 {
            let q = rng.vector(n, -3.0, 3.0);
            let g = rnea::gravity_torques(&model, &mut data, &q).unwrap().clone();
            let fd: Vec<f64> = (0..n)
                .map(|c| {
                    let mut e = vec![0.0; n];
                    e[c] = 1.0;
                    let vp = energy::potential_energy(&model, &mut data, &perturbed(&q, &e, H)).unwrap();
                    let vm = energy::potential_energy(&model, &mut data, &perturbed(&q, &e, -H)).unwrap();
                    (vp - vm) / (2.0 * H)
                })
                .collect();
            assert_close(&format!("{} gravity", model.name()), g.as_slice(), &fd, 1e-7);
        }
    }
}
