//! The decoupled controller (eq. 66–69) and the simulator (DESIGN §5): exact decoupling with a
//! perfect model, tracking, force feedback under payload error, energy conservation of the
//! passive chain, the integrator's order, and grasp stabilisation.

use cc_core::chain::{Baumgarte, ClosedChainData, forward_dynamics, forward_dynamics_stabilised, joint_space_model};
use cc_core::control::trajectory::{MinimumJerk, ObjectReference};
use cc_core::control::{Controller, ControllerOptions, Gains};
use cc_core::reduced::{ObjectTwist, ReducedData, reduced_after_model};
use cc_core::sim::{Integrator, SimError, SimOptions, Simulator};
use cc_core::spatial::rotation_about;
use cc_core::{ClosedChainModel, DistributionSpec, RigidObject, Se3};
use cc_tests::chain::{chain_of, nominal_configuration, nominal_object_pose, random_states};
use cc_tests::pseudovelocity::Mixed;
use cc_tests::{Rng, assert_close};
use nalgebra::{DMatrix, DVector, Vector3};

/// With the controller's model equal to the truth, the closed loop is ν̇ = τ_pˢ and ε = τ_fˢ.
#[test]
fn perfect_model_decouples_exactly() {
    let mut rng = Rng::new(50);
    for names in [vec!["ur5", "ur5"], vec!["panda", "panda"], vec!["ur5", "panda", "panda"]] {
        let k = names.len();
        for spec in [
            DistributionSpec::example1(k),
            DistributionSpec::example3(),
            DistributionSpec::example2(vec![1.0 / k as f64; k]),
        ] {
            let model = chain_of(&names, spec);
            let mut ctrl = Controller::new(
                model.clone(),
                ControllerOptions {
                    gains: Gains { k_posture: 5.0, ..Gains::default() },
                    posture: Some(vec![0.1; model.dof()]),
                    ..Default::default()
                },
            )
            .unwrap();
            let mut truth = ClosedChainData::new(&model);
            for (q, qd) in random_states(&model, 3, 51) {
                let reference = ObjectReference {
                    pose: Se3::new(
                        rotation_about(&Vector3::new(0.3, 0.2, 1.0).normalize(), 0.2),
                        Vector3::new(0.02, -0.01, 0.5),
                    ),
                    twist: nalgebra::Vector6::from_vec(rng.vector(6, -0.2, 0.2)),
                    acceleration: nalgebra::Vector6::from_vec(rng.vector(6, -1.0, 1.0)),
                };
                let eps_d = rng.vector(model.constraint_dim(), -10.0, 10.0);
                let tau = ctrl.step(&q, &qd, &reference, &eps_d, None, 1e-3).unwrap().clone();
                let truth = forward_dynamics(&model, &mut truth, &q, &qd, tau.as_slice()).unwrap();
                let red = ctrl.reduced_data().unwrap();
                let nu_dot = red.b() * truth.qdd() + red.bdot_qdot();
                assert_close(
                    &format!("{names:?}: ν̇ = τ_pˢ (eq. 68)"),
                    nu_dot.as_slice(),
                    ctrl.tau_p().unwrap().as_slice(),
                    1e-9,
                );
                assert_close(
                    &format!("{names:?}: ε = τ_fˢ (eq. 69)"),
                    truth.eps().as_slice(),
                    ctrl.tau_f().unwrap().as_slice(),
                    1e-9,
                );
            }
        }
    }
}

/// The simulator solves eq. (48)–(50) arm by arm, without assembling `D` and `A`: the `q̈`,
/// `ε`, wrenches and `Y` of its evaluation equal [`forward_dynamics_stabilised`] on the truth
/// with `D` assembled and dense (the other strategy), and its `A q̇` the assembled `A` times
/// `q̇`. Two and three arms, the carrying arm first with 6 or 7 joints, at states off the grasp
/// (perturbed `q`) with `q̇` not in null(A). One semi-implicit Euler step from a state without
/// an evaluation runs exactly one stage there: `q̇ ← q̇ + h q̈`.
#[test]
fn the_simulator_solves_the_assembled_equations() {
    let mut rng = Rng::new(77);
    for names in [vec!["ur5", "panda"], vec!["panda", "ur5"], vec!["ur5", "panda", "panda"]] {
        let model = chain_of(&names, DistributionSpec::example2(vec![1.0 / names.len() as f64; names.len()]));
        let n = model.dof();
        for (q, qd) in random_states(&model, 3, 78) {
            let q: Vec<f64> = q.iter().map(|x| x + rng.uniform(-2e-3, 2e-3)).collect();
            let qd: Vec<f64> = qd.iter().map(|x| x + rng.uniform(-0.05, 0.05)).collect();
            let tau = rng.vector(n, -20.0, 20.0);
            for baumgarte in [None, Some((20.0, 1.0))] {
                let options =
                    SimOptions { integrator: Integrator::SemiImplicitEuler, baumgarte, ..SimOptions::default() };
                let mut evaluated = Simulator::new(&model, &q, &qd, options).unwrap();
                let mut staged = evaluated.clone();
                staged.step(&tau).unwrap();
                // The reference: the truth with D assembled (dense), Baumgarte as given.
                let truth = evaluated.truth().without_block_structure();
                let mut data = ClosedChainData::new(&truth);
                let a_qdot =
                    joint_space_model(&truth, &mut data, &q, &qd).unwrap().a() * DVector::from_column_slice(&qd);
                let fd = match baumgarte {
                    Some((omega0, zeta)) => {
                        forward_dynamics_stabilised(&truth, &mut data, &q, &qd, &tau, Baumgarte { omega0, zeta })
                    }
                    None => forward_dynamics(&truth, &mut data, &q, &qd, &tau),
                }
                .unwrap();
                let what = format!("{names:?}, Baumgarte {baumgarte:?}");
                let s = evaluated.evaluate(&tau).unwrap();
                assert_close(&format!("{what}: q̈"), s.qdd().as_slice(), fd.qdd().as_slice(), 1e-10);
                assert_close(&format!("{what}: ε"), s.eps().as_slice(), fd.eps().as_slice(), 1e-10);
                assert_close(&format!("{what}: A q̇"), s.constraint_rate(), a_qdot.as_slice(), 1e-12);
                assert_close(&format!("{what}: f"), s.wrenches().as_slice(), fd.wrenches().as_slice(), 1e-10);
                assert_close(&format!("{what}: Y"), s.y().as_slice(), fd.y().as_slice(), 1e-10);
                let (c1, c2) = (s.schur_condition_estimate(), fd.schur_condition_estimate());
                assert!((c1 - c2).abs() <= 1e-8 * c2, "{what}: condition estimate {c1} vs {c2}");
                let h = options.dt;
                let want: Vec<f64> = qd.iter().zip(fd.qdd().iter()).map(|(v, a)| v + h * a).collect();
                assert_close(&format!("{what}: one Euler stage"), staged.qd().as_slice(), &want, 1e-12);
            }
        }
    }
}

/// The controller applies `Γ` and `Υ` without forming them (through the Cholesky factor of
/// `J_iJ_iᵀ`): its `B`, `Ḃq̇`, `ν`, `M` and bias equal [`reduced_after_model`]'s, and its torque
/// eq. (66)–(67) with that `Γ`: `C + H_v + H_m q̇ + D(Γτ_pˢ − bias) + Aᵀτ_fˢ`. Along a short
/// sequence of states both track their null-space bases from the same first one; five chains,
/// three distributions.
#[test]
fn the_control_law_equals_eq_66_67_with_the_formed_gamma() {
    let mut rng = Rng::new(91);
    for (names, spec) in [
        (vec!["ur5", "panda"], DistributionSpec::example2(vec![0.5, 0.5])),
        (vec!["panda", "panda"], DistributionSpec::example3()),
        (vec!["panda", "ur5"], DistributionSpec::example1(2)),
        (vec!["ur5", "panda", "panda"], DistributionSpec::example2(vec![0.2, 0.3, 0.5])),
        (vec!["panda", "ur5", "panda"], DistributionSpec::example3()),
    ] {
        let model = chain_of(&names, spec);
        let options = ControllerOptions {
            gains: Gains { k_posture: 5.0, ..Gains::default() },
            posture: Some(vec![0.1; model.dof()]),
            ..Default::default()
        };
        let mut ctrl = Controller::new(model.clone(), options.clone()).unwrap();
        let mut pv = ObjectTwist::new(&model);
        let (q0, qd) = random_states(&model, 1, 92).remove(0);
        for k in 0..4 {
            let q: Vec<f64> = q0.iter().zip(&qd).map(|(x, v)| x + 0.02 * k as f64 * v).collect();
            let reference = ObjectReference {
                pose: Se3::new(rotation_about(&Vector3::z(), 0.1), Vector3::new(0.01, 0.02, 0.47)),
                twist: nalgebra::Vector6::from_vec(rng.vector(6, -0.2, 0.2)),
                acceleration: nalgebra::Vector6::from_vec(rng.vector(6, -1.0, 1.0)),
            };
            let eps_d = rng.vector(model.constraint_dim(), -10.0, 10.0);
            let tau = ctrl.step(&q, &qd, &reference, &eps_d, None, 1e-3).unwrap().clone();
            // The assembled model at the same state, independently of the controller's lean one
            // (which does not form D).
            let mut full = ClosedChainData::new(&model);
            joint_space_model(&model, &mut full, &q, &qd).unwrap();
            let chain = &full;
            let mut want = ReducedData::new(&model);
            reduced_after_model(&model, chain, &mut pv, &mut want, &qd).unwrap();
            let got = ctrl.reduced_data().unwrap();
            let what = format!("{names:?} {:?}, state {k}", model.distribution().phi);
            for (x, a, b) in [
                ("B", got.b().as_slice(), want.b.as_slice()),
                ("Ḃq̇", got.bdot_qdot().as_slice(), want.bdot_qdot.as_slice()),
                ("ν", got.nu().as_slice(), want.nu.as_slice()),
                ("M", got.m().as_slice(), want.m.as_slice()),
                ("(ΥȦ + ΓḂ)q̇", got.bias().as_slice(), want.bias.as_slice()),
            ] {
                assert_close(&format!("{what}: {x}"), a, b, 1e-10);
            }
            // The built-in pseudovelocities apply Γ and Υ without forming them: not reachable.
            assert!(got.gamma().is_none() && got.upsilon().is_none());
            let w = &want.gamma * ctrl.tau_p().unwrap() - &want.bias;
            let js = chain.joint_space().unwrap();
            let expected = js.c() + js.hv() + js.hm_qdot() + js.d() * w + js.a().transpose() * ctrl.tau_f().unwrap();
            assert_close(&format!("{what}: τ (eq. 66–67)"), tau.as_slice(), expected.as_slice(), 1e-10);
        }
    }
}

fn tracked_states(model: &ClosedChainModel, seed: u64) -> Vec<(Vec<f64>, Vec<f64>)> {
    let (q0, qd) = random_states(model, 1, seed).remove(0);
    (0..4).map(|k| (q0.iter().zip(&qd).map(|(x, v)| x + 0.02 * k as f64 * v).collect(), qd.clone())).collect()
}

/// The controller drives a user's pseudovelocities through the general route (the whole
/// joint-space model, Γ and Υ formed, by the closed form or by inverting U); with the built-in
/// B it computes the torque of the built-in per-arm route.
#[test]
fn a_user_pseudovelocity_takes_the_general_route_to_the_same_torque() {
    let mut rng = Rng::new(93);
    for (names, spec) in [
        (vec!["ur5", "panda"], DistributionSpec::example2(vec![0.5, 0.5])),
        (vec!["panda", "panda"], DistributionSpec::example3()),
        (vec!["ur5", "panda", "panda"], DistributionSpec::example1(3)),
    ] {
        let model = chain_of(&names, spec);
        let options = ControllerOptions {
            gains: Gains { k_posture: 5.0, ..Gains::default() },
            posture: Some(vec![0.1; model.dof()]),
            ..Default::default()
        };
        let redundant = model.dof() - model.constraint_dim() - 6;
        let identity = DMatrix::identity(redundant, redundant);
        let mut built_in = Controller::new(model.clone(), options.clone()).unwrap();
        let mut by_closed_form = Controller::with_pseudovelocity(
            model.clone(),
            options.clone(),
            Mixed::self_motion(&model, identity.clone(), true),
        )
        .unwrap();
        let mut by_inversion = Controller::with_pseudovelocity(
            model.clone(),
            options.clone(),
            Mixed::self_motion(&model, identity, false),
        )
        .unwrap();
        for (k, (q, qd)) in tracked_states(&model, 94).into_iter().enumerate() {
            let reference = ObjectReference {
                pose: Se3::new(rotation_about(&Vector3::z(), 0.1), Vector3::new(0.01, 0.02, 0.47)),
                twist: nalgebra::Vector6::from_vec(rng.vector(6, -0.2, 0.2)),
                acceleration: nalgebra::Vector6::from_vec(rng.vector(6, -1.0, 1.0)),
            };
            let eps_d = rng.vector(model.constraint_dim(), -10.0, 10.0);
            let want = built_in.step(&q, &qd, &reference, &eps_d, None, 1e-3).unwrap().clone();
            let what = format!("{names:?}, state {k}");
            for (route, ctrl) in [("closed form", &mut by_closed_form), ("inverted U", &mut by_inversion)] {
                let got = ctrl.step(&q, &qd, &reference, &eps_d, None, 1e-3).unwrap();
                assert_close(&format!("{what}, {route}: τ"), got.as_slice(), want.as_slice(), 1e-9);
                assert_close(
                    &format!("{what}, {route}: ν"),
                    ctrl.reduced_data().unwrap().nu().as_slice(),
                    built_in.reduced_data().unwrap().nu().as_slice(),
                    1e-10,
                );
                // A user's B goes through the default path, which forms Γ and Υ: BΓ = I.
                let red = ctrl.reduced_data().unwrap();
                let b_gamma = red.b() * red.gamma().expect("Γ formed for a user's B");
                assert!((b_gamma - DMatrix::<f64>::identity(red.nu().len(), red.nu().len())).amax() < 1e-9);
            }
        }
    }
}

/// With a user's B that mixes the self-motion coordinates, the closed loop with a perfect model
/// is still ν̇ = τ_pˢ (eq. 68) and ε = τ_fˢ (eq. 69) in that B's coordinates.
#[test]
fn a_user_pseudovelocity_decouples_the_closed_loop() {
    let mut rng = Rng::new(95);
    let model = chain_of(&["panda", "panda", "panda"], DistributionSpec::example3());
    let t_self = DMatrix::from_row_slice(3, 3, &[1.0, 0.5, 0.0, -0.3, 2.0, 0.1, 0.0, 0.4, 0.8]);
    let options = ControllerOptions {
        gains: Gains { k_posture: 5.0, ..Gains::default() },
        posture: Some(vec![0.1; model.dof()]),
        ..Default::default()
    };
    let mut ctrl =
        Controller::with_pseudovelocity(model.clone(), options, Mixed::self_motion(&model, t_self, false)).unwrap();
    let mut truth = ClosedChainData::new(&model);
    for (q, qd) in tracked_states(&model, 96) {
        let reference = ObjectReference {
            pose: Se3::new(rotation_about(&Vector3::x(), 0.1), Vector3::new(0.0, 0.03, 0.5)),
            twist: nalgebra::Vector6::from_vec(rng.vector(6, -0.2, 0.2)),
            acceleration: nalgebra::Vector6::from_vec(rng.vector(6, -1.0, 1.0)),
        };
        let eps_d = rng.vector(model.constraint_dim(), -10.0, 10.0);
        let tau = ctrl.step(&q, &qd, &reference, &eps_d, None, 1e-3).unwrap().clone();
        let truth = forward_dynamics(&model, &mut truth, &q, &qd, tau.as_slice()).unwrap();
        let red = ctrl.reduced_data().unwrap();
        let nu_dot = red.b() * truth.qdd() + red.bdot_qdot();
        assert_close("ν̇ = τ_pˢ (eq. 68)", nu_dot.as_slice(), ctrl.tau_p().unwrap().as_slice(), 1e-9);
        assert_close("ε = τ_fˢ (eq. 69)", truth.eps().as_slice(), ctrl.tau_f().unwrap().as_slice(), 1e-8);
    }
}

fn carry_path() -> MinimumJerk {
    let start = nominal_object_pose();
    let a = Se3::new(
        rotation_about(&Vector3::z(), 0.3) * start.rotation,
        start.translation + Vector3::new(0.05, 0.08, 0.1),
    );
    let b = Se3::new(start.rotation, start.translation + Vector3::new(-0.05, -0.05, 0.05));
    MinimumJerk::new(start, vec![(a, 1.0), (b, 1.0)]).unwrap()
}

/// Runs controller + simulator for `t_end`; returns (max pose error over the last 0.2 s,
/// max |ε − ε_d| over the last 0.2 s, max grasp drift).
fn run(
    truth: &ClosedChainModel,
    ctrl_model: &ClosedChainModel,
    gains: Gains,
    t_end: f64,
    eps_d: &[f64],
) -> (f64, f64, f64) {
    let q0 = nominal_configuration(truth);
    let qd0 = vec![0.0; truth.dof()];
    let opts = SimOptions { dt: 1e-3, substeps: 1, integrator: Integrator::Rk4, ..Default::default() };
    let mut sim = Simulator::new(truth, &q0, &qd0, opts).unwrap();
    let mut ctrl = Controller::new(ctrl_model.clone(), ControllerOptions { gains, ..Default::default() }).unwrap();
    let path = carry_path();
    let mut wrenches = DVector::zeros(6 * truth.k());
    let (mut track, mut force, mut drift) = (0.0f64, 0.0f64, 0.0f64);
    let steps = (t_end / opts.dt).round() as usize;
    for s in 0..steps {
        let t = sim.time();
        let reference = path.sample(t);
        let q = sim.q().clone();
        let qd = sim.qd().clone();
        let tau = ctrl
            .step(q.as_slice(), qd.as_slice(), &reference, eps_d, Some(wrenches.as_slice()), opts.dt)
            .unwrap()
            .clone();
        // The wrist sensors read the true wrenches at this state and torque.
        wrenches.copy_from(sim.evaluate(tau.as_slice()).unwrap().wrenches());
        if t > t_end - 0.2 {
            track = track.max(ctrl.report().unwrap().pose_error.amax());
            let eps_true = ctrl.eps_measured().unwrap();
            let e: f64 = eps_true.iter().zip(eps_d).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            force = force.max(e);
        }
        sim.step(tau.as_slice()).unwrap_or_else(|e| panic!("step {s}: {e}"));
        drift = drift.max(sim.grasp_error().translation);
    }
    (track, force, drift)
}

#[test]
fn tracking_converges_along_a_carry() {
    let model = chain_of(&["ur5", "panda"], DistributionSpec::example2(vec![0.5, 0.5]));
    let mut eps_d = vec![0.0; 6];
    eps_d[0] = 5.0;
    let (track, force, drift) = run(&model, &model, Gains::default(), 3.0, &eps_d);
    eprintln!("carry: pose error {track:.3e}, ε error {force:.3e}, grasp drift {drift:.3e} m");
    assert!(track < 1e-4, "pose error at rest after the carry: {track:.3e}");
    assert!(force < 1e-3, "internal force error with a perfect model: {force:.3e}");
    assert!(drift < 1e-6, "grasp drift: {drift:.3e} m");
}

#[test]
fn payload_error_needs_the_internal_force_integral() {
    let truth = chain_of(&["ur5", "ur5"], DistributionSpec::example2(vec![0.5, 0.5]));
    // The controller believes the box is 20 % lighter.
    let light = RigidObject::solid_box(truth.object().mass() * 0.8, Vector3::new(0.3, 0.3, 0.2)).unwrap();
    let wrong = ClosedChainModel::new(
        truth.arms().to_vec(),
        light,
        truth.grasps().to_vec(),
        *truth.gravity(),
        truth.distribution().clone(),
    )
    .unwrap();
    let mut eps_d = vec![0.0; 6];
    eps_d[0] = 5.0;
    let (_, open_loop, _) = run(&truth, &wrong, Gains::default(), 3.0, &eps_d);
    let (_, with_pi, _) = run(&truth, &wrong, Gains { kp_force: 0.5, ki_force: 20.0, ..Gains::default() }, 3.0, &eps_d);
    eprintln!("20 % payload error: ε error {open_loop:.3e} without PI, {with_pi:.3e} with PI");
    assert!(open_loop > 0.5, "a 20 % payload error should bias ε without feedback: {open_loop:.3e}");
    assert!(with_pi < 0.05 * open_loop, "the PI should remove most of it: {with_pi:.3e} vs {open_loop:.3e}");
}

/// The passive chain (τ = 0) from a consistent state. Over seconds it coasts in zero gravity
/// (with gravity, τ = 0 lets it fall through singular configurations within half a second,
/// which tests nothing about the integrator); for the convergence order it falls under gravity
/// for 0.2 s.
fn passive(integrator: Integrator, dt: f64, t_end: f64, baumgarte: Option<(f64, f64)>, gravity: bool) -> Simulator {
    let g = chain_of(&["ur5", "panda"], DistributionSpec::example3());
    let gvec = if gravity { *g.gravity() } else { Vector3::zeros() };
    let model = ClosedChainModel::new(
        g.arms().to_vec(),
        g.object().clone(),
        g.grasps().to_vec(),
        gvec,
        g.distribution().clone(),
    )
    .unwrap();
    let (q0, qd0) = random_states(&model, 1, 60).remove(0);
    let opts = SimOptions {
        dt,
        substeps: 1,
        integrator,
        baumgarte,
        max_grasp_error_m: 1.0,
        max_grasp_error_rad: 1.0,
        ..Default::default()
    };
    let mut sim = Simulator::new(&model, &q0, &qd0, opts).unwrap();
    let tau = vec![0.0; model.dof()];
    for _ in 0..(t_end / dt).round() as usize {
        sim.step(&tau).unwrap();
    }
    sim
}

#[test]
fn passive_chain_conserves_energy_with_rk4() {
    let mut sim = passive(Integrator::Rk4, 1e-3, 5.0, None, false);
    let e0 = sim.energy() - sim.energy_balance(); // E(0)
    let drift = sim.energy_balance().abs() / e0.abs().max(1.0);
    eprintln!("passive RK4 1 ms, 5 s: relative energy drift {drift:.3e}");
    assert!(drift < 1e-6, "relative energy drift over 5 s: {drift:.3e}");
}

#[test]
fn rk4_error_falls_as_dt_to_the_fourth() {
    let t = 0.2;
    let reference = passive(Integrator::Rk4, 2.5e-4, t, None, true).q().clone();
    let errs: Vec<f64> = [1e-2, 5e-3, 2.5e-3]
        .iter()
        .map(|&dt| (passive(Integrator::Rk4, dt, t, None, true).q() - &reference).amax())
        .collect();
    eprintln!("RK4 errors at dt = 10, 5, 2.5 ms: {errs:?}");
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!((3.5..4.6).contains(&order), "observed order {order:.2} (errors {errs:?})");
    }
}

#[test]
fn stabilisation_keeps_the_grasp_for_a_minute() {
    let model = chain_of(&["ur5", "ur5"], DistributionSpec::example3());
    let q0 = nominal_configuration(&model);
    let opts = SimOptions {
        dt: 2e-3,
        substeps: 1,
        integrator: Integrator::Rk4,
        baumgarte: Some((20.0, 1.0)),
        ..Default::default()
    };
    let mut sim = Simulator::new(&model, &q0, &vec![0.0; model.dof()], opts).unwrap();
    let mut ctrl = Controller::new(model.clone(), ControllerOptions::default()).unwrap();
    let hold = ObjectReference::hold(nominal_object_pose());
    let eps_d = [0.0; 6];
    let mut drift = 0.0f64;
    for _ in 0..30_000 {
        let (q, qd) = (sim.q().clone(), sim.qd().clone());
        let tau = ctrl.step(q.as_slice(), qd.as_slice(), &hold, &eps_d, None, opts.dt).unwrap().clone();
        sim.step(tau.as_slice()).unwrap();
        drift = drift.max(sim.grasp_error().translation);
    }
    eprintln!("60 s hold with Baumgarte: grasp drift {drift:.3e} m");
    assert!(drift < 1e-9, "grasp drift over 60 s: {drift:.3e} m");
}

#[test]
fn projections_put_the_state_back_on_the_grasp() {
    use cc_core::chain::joint_space_model;
    use cc_core::sim::grasp_error_of;
    let model = chain_of(&["ur5", "panda"], DistributionSpec::example3());
    let (mut q, mut qd) = random_states(&model, 1, 61).remove(0);
    // Knock the state off the manifold: 1 mm-ish in q, and a velocity that breaks A q̇ = 0.
    for (i, x) in q.iter_mut().enumerate() {
        *x += 1e-3 * ((i as f64) * 0.7).sin();
    }
    for (i, x) in qd.iter_mut().enumerate() {
        *x += 0.05 * ((i as f64) * 1.3).cos();
    }
    let opts = SimOptions {
        dt: 1e-3,
        baumgarte: None,
        project_q: true,
        project_qd: true,
        max_grasp_error_m: 1.0,
        ..Default::default()
    };
    let mut sim = Simulator::new(&model, &q, &qd, opts).unwrap();
    sim.step(&vec![0.0; model.dof()]).unwrap();
    let mut data = ClosedChainData::new(&model);
    let a_qd =
        (joint_space_model(&model, &mut data, sim.q().as_slice(), sim.qd().as_slice()).unwrap().a() * sim.qd()).amax();
    let g = grasp_error_of(&model, &data);
    assert!(g.translation < 1e-10 && g.rotation < 1e-10, "after projection: {g:?}");
    assert!(a_qd < 1e-10, "‖A q̇‖ after projection: {a_qd:.3e}");
}

#[test]
fn a_grasp_past_its_limit_stops_the_step_with_step_time_and_reason() {
    // A state 1e-4 rad off the grasp in one joint, against a 1e-5 m limit: the step checks the
    // state it integrates from, with stabilisation (the first stage's error vector) and without
    // (the grasp error of the first stage's kinematics), and integrates nothing.
    let model = chain_of(&["ur5", "panda"], DistributionSpec::example3());
    let (mut q, qd) = random_states(&model, 1, 62).remove(0);
    q[2] += 1e-4;
    let tau = vec![0.0; model.dof()];
    for baumgarte in [None, Some((20.0, 1.0))] {
        let opts = SimOptions { dt: 1e-3, baumgarte, max_grasp_error_m: 1e-5, ..Default::default() };
        let mut sim = Simulator::new(&model, &q, &qd, opts).unwrap();
        for _ in 0..2 {
            match sim.step(&tau).unwrap_err() {
                SimError::Diverged { step, time, reason } => {
                    assert_eq!((step, time), (0, 0.0), "{reason}");
                    assert!(reason.contains("grasp error") && reason.contains("exceeds the limit"), "{reason}");
                }
                other => panic!("expected a divergence, got {other}"),
            }
            assert_eq!(sim.q().as_slice(), q.as_slice(), "nothing is integrated");
        }
        // Within a looser limit the same state steps.
        let opts = SimOptions { max_grasp_error_m: 1e-3, ..opts };
        Simulator::new(&model, &q, &qd, opts).unwrap().step(&tau).unwrap();
    }
}

/// UR5 + Panda with Example 2's equal shares, a controller with the default options and the
/// reference that holds the object at its nominal pose.
fn ur5_panda_controller_holding() -> (ClosedChainModel, Controller, ObjectReference) {
    let model = chain_of(&["ur5", "panda"], DistributionSpec::example2(vec![0.5, 0.5]));
    let ctrl = Controller::new(model.clone(), ControllerOptions::default()).unwrap();
    let reference = ObjectReference {
        pose: nominal_object_pose(),
        twist: nalgebra::Vector6::zeros(),
        acceleration: nalgebra::Vector6::zeros(),
    };
    (model, ctrl, reference)
}

/// At a wrist singularity of arm 1 (the UR5's wrist 2 at 0 aligns the axes of wrists 1 and 3, so
/// J_1w has rank 5) the controller reports the singular Jacobian of that arm, naming it, instead
/// of returning torques built from a meaningless J⁺; away from it the same state works.
#[test]
fn a_singular_arm_jacobian_is_reported_by_the_controller() {
    let (model, mut ctrl, reference) = ur5_panda_controller_holding();
    let (n, c) = (model.dof(), model.constraint_dim());
    let mut q = nominal_configuration(&model);
    let (qd, eps_d) = (vec![0.0; n], vec![0.0; c]);
    assert!(ctrl.step(&q, &qd, &reference, &eps_d, None, 1e-3).is_ok(), "the nominal configuration is regular");
    q[4] = 0.0;
    let err = ctrl.step(&q, &qd, &reference, &eps_d, None, 1e-3).unwrap_err();
    assert!(matches!(err, cc_core::DynamicsError::SingularJacobian { arm: 0 }), "{err:?}");
    assert!(err.to_string().contains("arm 0") && err.to_string().contains("singular"), "{err}");
}

/// A step that returns an error leaves no output, never one of two states: refused for the
/// length of q, at arm 1's wrist singularity (found after the arms' terms are updated) and with
/// a non-finite torque (found last), every accessor of the step's values is None and the
/// workspace has neither per-arm terms nor a joint-space model, until a step succeeds again —
/// which then gives what it gave before.
#[test]
fn after_a_step_that_fails_the_accessors_give_none() {
    let (model, mut ctrl, reference) = ur5_panda_controller_holding();
    let (n, c) = (model.dof(), model.constraint_dim());
    let nominal = nominal_configuration(&model);
    let (qd, eps_d) = (vec![0.0; n], vec![0.5; c]);
    let tau = ctrl.step(&nominal, &qd, &reference, &eps_d, None, 1e-3).unwrap().clone();
    let tau_p = ctrl.tau_p().unwrap().clone();

    let none_of_the_step = |ctrl: &Controller, why: &str| {
        assert!(ctrl.tau_p().is_none() && ctrl.tau_f().is_none(), "{why}: τ_p, τ_f");
        assert!(ctrl.eps_desired().is_none() && ctrl.eps_measured().is_none(), "{why}: ε_d, ε_m");
        assert!(ctrl.qdd_desired().is_none() && ctrl.tau_unsaturated().is_none(), "{why}: q̈_d, τ");
        assert!(ctrl.report().is_none() && ctrl.reduced_data().is_none(), "{why}: report, reduced terms");
        let data = ctrl.chain_data();
        assert!(data.arms().is_none() && data.joint_space().is_none(), "{why}: the workspace");
    };
    assert!(ctrl.step(&nominal[..n - 1], &qd, &reference, &eps_d, None, 1e-3).is_err());
    none_of_the_step(&ctrl, "after a step refused for the length of q");
    assert!(ctrl.step(&nominal, &qd, &reference, &eps_d, None, 1e-3).is_ok());
    assert_eq!(ctrl.tau_p(), Some(&tau_p));

    let mut singular = nominal.clone();
    singular[4] = 0.0;
    assert!(ctrl.step(&singular, &qd, &reference, &eps_d, None, 1e-3).is_err());
    none_of_the_step(&ctrl, "after a singular Jacobian");

    let mut diverging = reference;
    diverging.acceleration[0] = f64::NAN;
    let err = ctrl.step(&nominal, &qd, &diverging, &eps_d, None, 1e-3).unwrap_err();
    assert!(matches!(err, cc_core::DynamicsError::NonFiniteResult { .. }), "{err:?}");
    none_of_the_step(&ctrl, "after a non-finite torque");

    // The next step that succeeds has every value again: a fresh controller's at that state.
    assert_eq!(ctrl.step(&nominal, &qd, &reference, &eps_d, None, 1e-3).unwrap(), &tau);
    assert_eq!(ctrl.tau_p(), Some(&tau_p));
    assert_eq!(ctrl.eps_desired().map(|e| e.as_slice()), Some(eps_d.as_slice()));
    assert!(ctrl.reduced_data().is_some() && ctrl.chain_data().arms().is_some());
}
