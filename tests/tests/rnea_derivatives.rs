//! The analytic derivatives of RNEA and of the tool motion (`arm::rnea_derivatives`) against
//! central finite differences with one Richardson step (error O(h⁴)), on the shipped arms,
//! the edge-case URDFs of `tests/urdfs` and random chains (revolute and prismatic joints,
//! general axes), with and without a tool wrench, at random states.

use cc_core::arm::rnea_derivatives::{
    RneaDerivatives, ToolMotionDerivatives, rnea_derivatives, tool_motion_derivatives_after_velocities,
};
use cc_core::arm::{jacobian, rnea};
use cc_core::{ArmData, ArmModel, UrdfOptions, crba};
use cc_tests::{Rng, assert_close, repo_root, test_models};
use nalgebra::{DMatrix, Vector6};

/// Central difference with step `h`, then Richardson: `(4 D(h/2) − D(h)) / 3`.
fn richardson(f: &mut dyn FnMut(f64) -> Vec<f64>, h: f64) -> Vec<f64> {
    let d = |f: &mut dyn FnMut(f64) -> Vec<f64>, h: f64| -> Vec<f64> {
        let (p, m) = (f(h), f(-h));
        p.iter().zip(&m).map(|(a, b)| (a - b) / (2.0 * h)).collect()
    };
    let (d1, d2) = (d(f, h), d(f, h / 2.0));
    d1.iter().zip(&d2).map(|(a, b)| (4.0 * b - a) / 3.0).collect()
}

const H: f64 = 1e-3;
const TOL: f64 = 1e-8;

fn edge_case_models() -> Vec<ArmModel> {
    let dir = repo_root().join("tests/urdfs");
    let mut out = Vec::new();
    for file in ["fixed_mid_chain", "rotated_inertials", "prismatic", "nonunit_axis", "side_branch"] {
        out.push(ArmModel::from_urdf_file(dir.join(format!("{file}.urdf")), "tool", &UrdfOptions::default()).unwrap());
    }
    for tip in ["left_tool", "right_tool"] {
        out.push(ArmModel::from_urdf_file(dir.join("two_arm_one_file.urdf"), tip, &UrdfOptions::default()).unwrap());
    }
    out
}

fn all_models() -> Vec<ArmModel> {
    let mut m = test_models();
    m.extend(edge_case_models());
    m
}

fn column(m: &DMatrix<f64>, c: usize) -> Vec<f64> {
    m.column(c).iter().copied().collect()
}

#[test]
fn rnea_derivatives_equal_finite_differences_of_rnea() {
    let mut rng = Rng::new(15);
    for model in all_models() {
        let n = model.dof();
        let mut data = ArmData::new(&model);
        let mut fd_data = ArmData::new(&model);
        let mut out = RneaDerivatives::new(&model);
        for trial in 0..4 {
            let q = rng.vector(n, -3.0, 3.0);
            let qd = rng.vector(n, -2.0, 2.0);
            let qdd = rng.vector(n, -5.0, 5.0);
            let f_c = if trial % 2 == 1 { Some(Vector6::from_column_slice(&rng.vector(6, -20.0, 20.0))) } else { None };
            rnea_derivatives(&model, &mut data, &mut out, &q, &qd, &qdd, f_c.as_ref()).unwrap();
            let name = format!("{} trial {trial}", model.name());
            let mut tau = |q: &[f64], qd: &[f64], qdd: &[f64]| -> Vec<f64> {
                match &f_c {
                    Some(f) => rnea::rnea_with_tool_wrench(&model, &mut fd_data, q, qd, qdd, f),
                    None => rnea::rnea(&model, &mut fd_data, q, qd, qdd),
                }
                .unwrap()
                .as_slice()
                .to_vec()
            };
            // τ itself is RNEA's.
            assert_close(&format!("{name}: tau"), data.tau.as_slice(), &tau(&q, &qd, &qdd), 1e-13);
            for k in 0..n {
                let shift = |x: &[f64], h: f64| {
                    let mut y = x.to_vec();
                    y[k] += h;
                    y
                };
                let fd_q = richardson(&mut |h| tau(&shift(&q, h), &qd, &qdd), H);
                assert_close(&format!("{name}: dtau/dq col {k}"), &column(&out.dtau_dq, k), &fd_q, TOL);
                let fd_qd = richardson(&mut |h| tau(&q, &shift(&qd, h), &qdd), H);
                assert_close(&format!("{name}: dtau/dqd col {k}"), &column(&out.dtau_dqd, k), &fd_qd, TOL);
            }
            let d = crba(&model, &mut fd_data, &q).unwrap();
            assert_close(&format!("{name}: dtau/dqdd = D"), out.mass_matrix.as_slice(), d.as_slice(), 1e-13);
        }
    }
}

#[test]
fn tool_motion_derivatives_equal_finite_differences() {
    let mut rng = Rng::new(16);
    for model in all_models() {
        let n = model.dof();
        let mut data = ArmData::new(&model);
        let mut fd_data = ArmData::new(&model);
        let mut out = RneaDerivatives::new(&model);
        let mut tool = ToolMotionDerivatives::new(&model);
        for trial in 0..3 {
            let q = rng.vector(n, -3.0, 3.0);
            let qd = rng.vector(n, -2.0, 2.0);
            let qdd = rng.vector(n, -5.0, 5.0);
            rnea_derivatives(&model, &mut data, &mut out, &q, &qd, &qdd, None).unwrap();
            tool_motion_derivatives_after_velocities(&model, &data, true, &mut tool);
            let name = format!("{} trial {trial}", model.name());
            // twist = J q̇ and acceleration = J q̈ + J̇ q̇.
            let mut motion = |q: &[f64], qd: &[f64]| -> (Vec<f64>, Vec<f64>) {
                let jdqd = *jacobian::jdot_qdot(&model, &mut fd_data, q, qd).unwrap();
                let j = jacobian::jacobian(&model, &mut fd_data, q).unwrap();
                let twist = j * nalgebra::DVector::from_column_slice(qd);
                let acc = j * nalgebra::DVector::from_column_slice(&qdd) + jdqd;
                (twist.as_slice().to_vec(), acc.as_slice().to_vec())
            };
            let (t0, a0) = motion(&q, &qd);
            assert_close(&format!("{name}: twist"), tool.twist.as_slice(), &t0, 1e-13);
            assert_close(&format!("{name}: acc"), tool.acc.as_slice(), &a0, 1e-12);
            for k in 0..n {
                let shift = |x: &[f64], h: f64| {
                    let mut y = x.to_vec();
                    y[k] += h;
                    y
                };
                let fd = richardson(&mut |h| motion(&shift(&q, h), &qd).0, H);
                assert_close(&format!("{name}: dtwist/dq col {k}"), tool.dtwist_dq.column(k).as_slice(), &fd, TOL);
                let fd = richardson(&mut |h| motion(&shift(&q, h), &qd).1, H);
                assert_close(&format!("{name}: dacc/dq col {k}"), tool.dacc_dq.column(k).as_slice(), &fd, TOL);
                let fd = richardson(&mut |h| motion(&q, &shift(&qd, h)).1, H);
                assert_close(&format!("{name}: dacc/dqd col {k}"), tool.dacc_dqd.column(k).as_slice(), &fd, TOL);
            }
        }
    }
}

#[test]
fn wrong_sizes_and_non_finite_inputs_are_refused() {
    let model = cc_tests::shipped("panda");
    let other = cc_tests::shipped("ur5");
    let mut data = ArmData::new(&model);
    let mut out = RneaDerivatives::new(&model);
    let z = vec![0.0; 7];
    assert!(rnea_derivatives(&model, &mut data, &mut out, &z[..6], &z, &z, None).is_err());
    let mut bad = z.clone();
    bad[3] = f64::NAN;
    assert!(rnea_derivatives(&model, &mut data, &mut out, &z, &bad, &z, None).is_err());
    let f = Vector6::new(0.0, f64::INFINITY, 0.0, 0.0, 0.0, 0.0);
    assert!(rnea_derivatives(&model, &mut data, &mut out, &z, &z, &z, Some(&f)).is_err());
    let mut small = RneaDerivatives::new(&other);
    assert!(rnea_derivatives(&model, &mut data, &mut small, &z, &z, &z, None).is_err());
    assert!(rnea_derivatives(&model, &mut data, &mut out, &z, &z, &z, None).is_ok());
}
