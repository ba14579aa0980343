//! Issue 14, items 3–5: the controller's `optimal` internal-force reference, the scenario keys
//! that set it up (`[internal_force] kind = "optimal"`, `[[grasps]] contacts`), and the friction
//! margins a run reports for declared contacts.

#![allow(clippy::unwrap_used)]

use std::sync::atomic::AtomicBool;

use cc_core::chain::ClosedChainData;
use cc_core::chain::joint_space_model;
use cc_core::chain::optimal::{
    Contact, Cost, FrictionMargins, GraspModel, OptimalDistribution, OptimalProblem, OptimalStatus,
};
use cc_core::control::InternalForceReference;
use cc_core::error::DynamicsError;
use cc_core::io::run::run;
use cc_core::io::scenario::{InternalForce, Scenario};
use cc_tests::{Rng, assert_close, repo_root};
use nalgebra::{DVector, Matrix3, Vector3};

const PADS: &str = "scenarios/heavy_box_pads.toml";

fn pads_text() -> String {
    std::fs::read_to_string(repo_root().join(PADS)).unwrap()
}

fn from_text(text: &str) -> Result<Scenario, String> {
    cc_tests::scenario_from_text(text)
}

/// The pads scenario with `[internal_force]` replaced by `table` (its lines).
fn with_internal(table: &str) -> String {
    let text = pads_text();
    let start = text.find("\n[internal_force]\n").unwrap() + 1;
    let end = start + text[start..].find("\n[trajectory]").unwrap();
    format!("{}[internal_force]\n{table}\n{}", &text[..start], &text[end..])
}

#[test]
fn the_pads_scenario_parses_into_an_optimal_problem_with_its_contacts() {
    let sc = Scenario::from_file(repo_root().join(PADS)).unwrap();
    assert_eq!(sc.contacts.len(), 2);
    for cs in &sc.contacts {
        assert_eq!(cs.len(), 4);
        for c in cs {
            assert_eq!(c.mu, 0.5);
            assert_eq!(c.min_normal, 2.0);
            assert_eq!(c.max_normal, f64::INFINITY);
            assert!((c.normal.norm() - 1.0).abs() < 1e-12);
        }
    }
    let InternalForce::Optimal(p) = &sc.internal_force else { panic!("not optimal: {:?}", sc.internal_force) };
    assert_eq!(p.cost, Cost::Torque { weights: None });
    assert_eq!(p.torque_limits.as_deref(), Some(OptimalProblem::urdf_torque_limits(&sc.controller_model).as_slice()));
    // The program plans with μ × friction_safety; the run's margins use the declared μ.
    for (g, cs) in p.grasps.iter().zip(&sc.contacts) {
        let GraspModel::Contacts(planned) = g else { panic!("rigid grasp") };
        for (a, b) in planned.iter().zip(cs) {
            assert!((a.mu - 0.8 * b.mu).abs() < 1e-15);
            assert_eq!((a.point, a.normal, a.min_normal), (b.point, b.normal, b.min_normal));
        }
    }
    let ctrl = sc.new_controller().unwrap();
    assert_eq!(ctrl.optimal_problem(), Some(p));
}

#[test]
fn optimal_keys_parse_every_cost_and_limit_form() {
    let n = 13;
    let limits = vec![50.0; n];
    let list = format!("{limits:?}");
    for (table, check) in [
        (
            "kind = \"optimal\"",
            Box::new(|p: &OptimalProblem| p.torque_limits.is_none()) as Box<dyn Fn(&OptimalProblem) -> bool>,
        ),
        (
            &*format!("kind = \"optimal\"\ntorque_limits = {list}\ntorque_weights = {list}"),
            Box::new(move |p: &OptimalProblem| {
                p.torque_limits.as_deref() == Some(&[50.0; 13][..])
                    && p.cost == Cost::Torque { weights: Some(vec![50.0; 13]) }
            }),
        ),
        (
            "kind = \"optimal\"\ncost = \"wrench\"\nlength = 0.2",
            Box::new(|p: &OptimalProblem| p.cost == Cost::Wrench { length: 0.2 }),
        ),
        (
            "kind = \"optimal\"\ncost = \"wrench\"",
            Box::new(|p: &OptimalProblem| p.cost == Cost::Wrench { length: 0.1 }),
        ),
        (
            "kind = \"optimal\"\ncost = \"internal\"",
            Box::new(|p: &OptimalProblem| p.cost == Cost::Internal { eps_ref: vec![0.0; 6] }),
        ),
    ] {
        let sc = from_text(&with_internal(table)).unwrap_or_else(|e| panic!("{table}: {e}"));
        let p = sc.internal_force.optimal_problem().unwrap();
        assert!(check(p), "{table}: {p:?}");
    }
    // Without `kind`, the old keys keep their meaning, and contacts only feed the margins.
    let sc = from_text(&with_internal("squeeze = 20.0")).unwrap();
    assert_eq!(sc.internal_force, InternalForce::Squeeze { newtons: 20.0, i: 0, j: 1 });
    assert_eq!(sc.contacts[1].len(), 4);
    let sc = from_text(&with_internal("kind = \"squeeze\"\nsqueeze = 20.0")).unwrap();
    assert!(matches!(sc.internal_force, InternalForce::Squeeze { .. }));
}

#[test]
fn bad_optimal_keys_name_the_key_and_the_reason() {
    let pads = pads_text();
    let contact = "{ point = [-0.0212132034, 0.03, 0.0212132034], normal = [0.7071067811865476, 0.0, 0.7071067811865476], mu = 0.5, min_normal = 2.0 }";
    // The last contact line of grasp 2 is contacts[3]; of grasp 1 the same text, first match.
    let last = pads.rfind(contact).unwrap();
    let edit_last = |new: &str| format!("{}{new}{}", &pads[..last], &pads[last + contact.len()..]);
    let first = pads.find("{ point = [0.0212132034, -0.03").unwrap();
    let first_end = first + pads[first..].find('}').unwrap() + 1;
    let edit_first = |new: &str| format!("{}{new}{}", &pads[..first], &pads[first_end..]);
    let cases: Vec<(String, &str)> = vec![
        (
            edit_last(&contact.replace("mu = 0.5", "mu = -0.1")),
            "grasps[1].contacts[3].mu: is -0.1; must be finite and ≥ 0",
        ),
        (edit_first("{ point = [0, 0, 0], normal = [1, 1, 0], mu = 0.5 }"), "grasps[0].contacts[0].normal: has length"),
        (
            edit_first("{ point = [0, 0, 0], normal = [1, 0, 0], mu = 0.5, min_normal = -1 }"),
            "grasps[0].contacts[0].min_normal: is -1",
        ),
        (
            edit_first("{ point = [0, 0, 0], normal = [1, 0, 0], mu = 0.5, min_normal = 5, max_normal = 2 }"),
            "grasps[0].contacts[0].max_normal: is 2; must be ≥ min_normal (5)",
        ),
        (edit_first("{ point = [0, 0, nan], normal = [1, 0, 0], mu = 0.5 }"), "grasps[0].contacts[0].point"),
        (edit_first("{ point = [0, 0, 0], normal = [1, 0, 0], mu = 0.5, spin = 1 }"), "unknown field `spin`"),
        (pads.replacen("contacts = [", "contacts = []\nold_contacts = [", 1), "unknown field `old_contacts`"),
        (with_internal("kind = \"magic\""), "internal_force.kind: 'magic' is not one of squeeze, eps, optimal"),
        (
            with_internal("kind = \"optimal\"\ncost = \"effort\""),
            "internal_force.cost: 'effort' is not one of torque, wrench, internal",
        ),
        (
            with_internal("kind = \"optimal\"\ntorque_limits = \"spec\""),
            "internal_force.torque_limits: 'spec' is not \"urdf\"",
        ),
        (
            with_internal("kind = \"optimal\"\ntorque_limits = [1.0, 2.0]"),
            "internal_force.torque_limits: needs 13 numbers, got 2",
        ),
        (
            with_internal(&format!(
                "kind = \"optimal\"\ntorque_limits = {:?}",
                [[1.0; 12].as_slice(), &[-3.0]].concat()
            )),
            "internal_force.torque_limits[12]: is -3; must be ≥ 0",
        ),
        (
            with_internal("kind = \"optimal\"\ntorque_weights = [1.0]"),
            "internal_force.torque_weights: needs 13 numbers, got 1",
        ),
        (
            with_internal("kind = \"optimal\"\ncost = \"wrench\"\nlength = 0.0"),
            "internal_force.length: is 0; must be finite and > 0",
        ),
        (
            with_internal("kind = \"optimal\"\ncost = \"internal\"\neps_ref = [1.0]"),
            "internal_force.eps_ref: needs 6 numbers, got 1",
        ),
        (with_internal("kind = \"optimal\"\nlength = 0.2"), "internal_force.length: is not read by this cost"),
        (
            with_internal("kind = \"optimal\"\nfriction_safety = 1.5"),
            "internal_force.friction_safety: is 1.5; must be in (0, 1]",
        ),
        (
            with_internal("kind = \"optimal\"\nsqueeze = 20.0"),
            "internal_force.squeeze: is not read by kind = \"optimal\"",
        ),
        (with_internal("squeeze = 20.0\ncost = \"torque\""), "internal_force.cost: is read only by kind = \"optimal\""),
        (
            with_internal("kind = \"squeeze\"\neps = [0, 0, 0, 0, 0, 0]"),
            "internal_force.eps: is not read by kind = \"squeeze\"",
        ),
        (with_internal("kind = \"eps\"\nsqueeze = 20.0"), "internal_force.squeeze: is not read by kind = \"eps\""),
        (with_internal("kind = \"squeeze\""), "internal_force.squeeze: is missing"),
    ];
    for (text, needle) in cases {
        let err = from_text(&text).expect_err(needle);
        assert!(err.contains(needle), "expected «{needle}» in «{err}»");
        assert!(err.contains("test.toml"), "the file is named: {err}");
    }
    let empty = pads.replacen(
        &pads[pads.find("contacts = [").unwrap()..pads.find("]\n\n[[grasps]]").unwrap() + 1],
        "contacts = []",
        1,
    );
    let err = from_text(&empty).unwrap_err();
    assert!(err.contains("grasps[0].contacts: is empty"), "{err}");
}

/// The controller at the pads scenario's initial state, after `steps` steps along its path.
fn controller_at(sc: &Scenario, problem: Option<OptimalProblem>) -> cc_core::control::Controller {
    let mut ctrl = sc.new_controller().unwrap();
    if let Some(p) = problem {
        ctrl.set_optimal(p).unwrap();
    }
    ctrl
}

#[test]
fn the_controller_tracks_the_optimal_eps_of_a_direct_solve_at_its_commanded_motion() {
    let sc = Scenario::from_file(repo_root().join(PADS)).unwrap();
    let problem = sc.internal_force.optimal_problem().unwrap().clone();
    let mut ctrl = controller_at(&sc, None);
    let model = sc.controller_model.clone();
    let mut direct = OptimalDistribution::new(&model, problem).unwrap();
    let mut rng = Rng::new(14);
    for (i, t) in [0.0, 0.4, 0.9, 2.3].into_iter().enumerate() {
        // A state near the path (q0 moved along the null space would need IK: q0 and small
        // consistent rates are enough for the law's terms), the reference at t.
        let reference = sc.trajectory.sample(t);
        let mut scratch = ClosedChainData::new(&model);
        let qd = cc_tests::chain::consistent_velocity(&model, &mut scratch, &sc.q0, &mut rng, 0.3);
        let tau =
            ctrl.step_with(&sc.q0, &qd, &reference, InternalForceReference::Optimal, None, sc.sim.dt).unwrap().clone();
        assert!(!ctrl.report().unwrap().optimal_infeasible, "step {i}");
        let qdd = ctrl.qdd_desired().unwrap().clone();
        let r = direct.solve(&model, &sc.q0, &qd, qdd.as_slice()).unwrap();
        assert_eq!(r.status, OptimalStatus::Optimal);
        assert_close(&format!("step {i}: ε_d"), ctrl.eps_desired().unwrap().as_slice(), r.eps.as_slice(), 1e-9);
        // q̈_d is consistent with the grasps and gives the commanded object acceleration.
        let mut data = ClosedChainData::new(&model);
        let js = joint_space_model(&model, &mut data, &sc.q0, &qd).unwrap();
        let residual = js.a() * &qdd + js.adot_qdot();
        assert!(residual.amax() < 1e-8, "step {i}: A q̈_d + Ȧq̇ = {residual}");
        let acc = js.phi_t_j() * &qdd + js.object_bias();
        assert_close(
            &format!("step {i}: object acceleration"),
            acc.as_slice(),
            &ctrl.tau_p().unwrap().as_slice()[..6],
            1e-8,
        );
        // With the controller's own model and no force feedback, its torque is the program's.
        assert_close(&format!("step {i}: τ"), tau.as_slice(), r.tau.as_slice(), 1e-7);
    }
    assert_eq!(ctrl.optimal_infeasible_steps(), 0);
    assert!(ctrl.optimal_result().is_some());
}

#[test]
fn infeasible_steps_keep_the_previous_eps_and_are_counted() {
    let sc = Scenario::from_file(repo_root().join(PADS)).unwrap();
    let feasible = sc.internal_force.optimal_problem().unwrap().clone();
    let impossible = OptimalProblem { torque_limits: Some(vec![1e-3; sc.controller_model.dof()]), ..feasible.clone() };
    let qd = vec![0.0; sc.truth.dof()];
    let reference = sc.trajectory.sample(0.0);
    let step = |ctrl: &mut cc_core::control::Controller| {
        ctrl.step_with(&sc.q0, &qd, &reference, InternalForceReference::Optimal, None, sc.sim.dt).unwrap();
        ctrl.eps_desired().unwrap().clone()
    };
    // Before any feasible step the previous ε_d is zero.
    let mut ctrl = controller_at(&sc, Some(impossible.clone()));
    assert_eq!(step(&mut ctrl), DVector::zeros(6));
    assert!(ctrl.report().unwrap().optimal_infeasible);
    assert_eq!(ctrl.optimal_infeasible_steps(), 1);
    // After a feasible one, its ε_d is held through infeasible steps.
    let mut ctrl = controller_at(&sc, Some(feasible.clone()));
    let eps1 = step(&mut ctrl);
    assert!(eps1.norm() > 10.0 && !ctrl.report().unwrap().optimal_infeasible);
    ctrl.set_optimal(impossible).unwrap();
    for k in 1..=3 {
        assert_eq!(step(&mut ctrl), eps1);
        assert!(ctrl.report().unwrap().optimal_infeasible);
        assert_eq!(ctrl.optimal_infeasible_steps(), k);
    }
    ctrl.set_optimal(feasible).unwrap();
    step(&mut ctrl);
    assert!(!ctrl.report().unwrap().optimal_infeasible && ctrl.optimal_infeasible_steps() == 3);
    ctrl.reset();
    assert_eq!(ctrl.optimal_infeasible_steps(), 0);
    // The other kinds never count; asking for `Optimal` without a problem is an error.
    let mut plain = cc_core::control::Controller::new(sc.controller_model.clone(), sc.controller.clone()).unwrap();
    let err = plain.step_with(&sc.q0, &qd, &reference, InternalForceReference::Optimal, None, sc.sim.dt).unwrap_err();
    assert_eq!(err, DynamicsError::NoOptimalProblem);
}

fn contact(point: [f64; 3], normal: [f64; 3], mu: f64) -> Contact {
    Contact::new(Vector3::from(point), Vector3::from(normal), mu)
}

/// A random rotation `R` and the wrench `[R f; R n]` of a tool-frame wrench.
fn rotated(rng: &mut Rng, f: [f64; 3], n: [f64; 3]) -> (Matrix3<f64>, Vec<f64>) {
    let r = rng.rotation();
    let (wf, wn) = (r * Vector3::from(f), r * Vector3::from(n));
    (r, [wf.as_slice(), wn.as_slice()].concat())
}

#[test]
fn friction_margins_match_hand_computations() {
    let mut rng = Rng::new(7);
    let a = 0.02;
    // A square pad of four corners pushing along tool z: a force [F_t, 0, F_n] splits evenly,
    // so every corner's margin is (μ F_n − |F_t|)/4.
    let pad: Vec<Contact> = [[a, a], [a, -a], [-a, a], [-a, -a]]
        .iter()
        .map(|[x, y]| contact([*x, *y, 0.0], [0.0, 0.0, 1.0], 0.5))
        .collect();
    let mut fm = FrictionMargins::new(&[pad.clone(), vec![]]).unwrap();
    assert_eq!(fm.len(), 4);
    for (ft, want) in [(8.0, (0.5 * 40.0 - 8.0) / 4.0), (30.0, (0.5 * 40.0 - 30.0) / 4.0)] {
        let (r, w) = rotated(&mut rng, [ft, 0.0, 40.0], [0.0; 3]);
        let wrenches = [w, vec![0.0; 6]].concat();
        let m = fm.update(&wrenches, |i| if i == 0 { r } else { Matrix3::identity() }).to_vec();
        assert_close(&format!("F_t = {ft}: margins"), &m, &[want; 4], 1e-6);
        let total: Vector3<f64> = fm.forces().iter().sum();
        assert_close("forces sum to the grasp force", total.as_slice(), &wrenches[..3], 1e-6);
    }
    assert!(fm.smallest().unwrap() < 0.0);
    // Two contacts on a line along y: a moment M about x is made by the normal forces,
    // f_z = (F_n ± M/a)/2; nothing else pulls, so the margins are μ f_z.
    let line = vec![contact([0.0, a, 0.0], [0.0, 0.0, 1.0], 0.4), contact([0.0, -a, 0.0], [0.0, 0.0, 1.0], 0.4)];
    let mut fm = FrictionMargins::new(&[line]).unwrap();
    let (fn_, moment) = (30.0, 0.2);
    let (r, w) = rotated(&mut rng, [0.0, 0.0, fn_], [moment, 0.0, 0.0]);
    let m = fm.update(&w, |_| r).to_vec();
    let want = [0.4 * (fn_ + moment / a) / 2.0, 0.4 * (fn_ - moment / a) / 2.0];
    assert_close("line contacts", &m, &want, 1e-6);
    // Opposed jaws press the object between themselves: with max_normal the best grip is the
    // largest one, 50 N each against 15 N of weight each: margins 0.5·50 − 15 = 10 N.
    let mut jaws =
        vec![contact([0.0, 0.03, 0.0], [0.0, -1.0, 0.0], 0.5), contact([0.0, -0.03, 0.0], [0.0, 1.0, 0.0], 0.5)];
    let err = FrictionMargins::new(&[jaws.clone()]).unwrap_err().to_string();
    assert!(err.contains("grasp 0 contacts") && err.contains("max_normal"), "{err}");
    for c in &mut jaws {
        c.max_normal = 50.0;
    }
    let mut fm = FrictionMargins::new(&[jaws]).unwrap();
    let m = fm.update(&[0.0, 0.0, 30.0, 0.0, 0.0, 0.0], |_| Matrix3::identity()).to_vec();
    assert_close("jaws", &m, &[10.0, 10.0], 1e-6);
    // A bad contact is named.
    let err = FrictionMargins::new(&[vec![], vec![contact([0.0; 3], [0.0, 0.0, 2.0], 0.5)]]).unwrap_err().to_string();
    assert!(err.starts_with("grasp 1 contact 0 normal"), "{err}");
}

#[test]
fn a_fixed_squeeze_slips_where_the_optimal_one_holds() {
    let stop = AtomicBool::new(false);
    let duration = Some(0.6);
    let optimal = Scenario::from_file(repo_root().join(PADS)).unwrap();
    let s = run(&optimal, duration, None, &stop, &mut |_| {});
    assert!(s.stopped.is_none(), "{:?}", s.stopped);
    let margin = s.friction_margin_min.unwrap();
    assert!(margin > 0.0, "optimal: smallest margin {margin} N");
    assert!(s.torque_ratio_max > 0.0 && s.torque_ratio_max <= 1.0, "{}", s.torque_ratio_max);
    assert_eq!(s.optimal_infeasible_steps, 0);
    assert_eq!(s.steps_over_limit, 0);
    let peak = s.torque_peaks.iter().map(|p| p.1).fold(0.0, f64::max);
    assert_eq!(s.torque_ratio_max, peak);
    let text = s.to_string();
    assert!(text.contains("smallest friction margin") && text.contains("holds"), "{text}");

    let squeeze = from_text(&with_internal("squeeze = 20.0")).unwrap();
    let s = run(&squeeze, duration, None, &stop, &mut |_| {});
    assert!(s.stopped.is_none());
    let margin = s.friction_margin_min.unwrap();
    assert!(margin < -5.0, "20 N squeeze: smallest margin {margin} N");
    assert!(s.to_string().contains("would slip"));
    // Without contacts there is no margin.
    let plain = Scenario::default_scenario().unwrap();
    let s = run(&plain, Some(0.1), None, &stop, &mut |_| {});
    assert_eq!(s.friction_margin_min, None);
    assert!(!s.to_string().contains("friction margin"));
}

#[test]
fn every_shipped_scenario_loads_and_runs() {
    let stop = AtomicBool::new(false);
    let mut names = Vec::new();
    for entry in std::fs::read_dir(repo_root().join("scenarios")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let sc = Scenario::from_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let s = run(&sc, Some(0.2), None, &stop, &mut |_| {});
        assert!(s.stopped.is_none(), "{}: {:?}", path.display(), s.stopped);
        names.push(path.file_name().unwrap().to_string_lossy().into_owned());
    }
    names.sort();
    assert!(
        names.contains(&"default.toml".to_string()) && names.contains(&"heavy_box_pads.toml".to_string()),
        "{names:?}"
    );
}
