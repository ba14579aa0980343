//! The single-arm algorithms allocate nothing once the data exists (DESIGN §1, §8).
//!
//! A counting global allocator wraps the system one; each algorithm runs once to warm up, then
//! the count must not move across many calls.
#![allow(unsafe_code)] // the GlobalAlloc impl below; it only forwards to `System`.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use cc_core::ArmData;
use cc_core::arm::{crba, energy, jacobian, kinematics, rnea};
use cc_core::chain::optimal::{
    Backend, Contact, GraspModel, OptimalDistribution, OptimalProblem, OptimalStatus, SolveRoute,
};
use cc_core::chain::{Baumgarte, ClosedChainData, forward_dynamics, forward_dynamics_stabilised};
use cc_core::reduced::{ObjectTwist, ReducedData, reduced_after_model};
use cc_core::{DistributionSpec, LoadDistribution, NullBasis};
use cc_tests::chain::{chain_of, random_states};
use cc_tests::{Rng, shipped};
use nalgebra::{Vector3, Vector6};

struct Counting;

thread_local! {
    // Counts only on the thread that asked, so tests running in parallel do not add up.
    static ACTIVE: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count_one() {
    let _ = ACTIVE.try_with(|a| {
        if a.get() {
            let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        }
    });
}

// SAFETY: forwards every call to the system allocator unchanged; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_one();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_one();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Heap allocations made by this thread during 100 calls of `f` after one warm-up call.
fn allocations_during(mut f: impl FnMut()) -> usize {
    f(); // warm-up
    ALLOCATIONS.with(|n| n.set(0));
    ACTIVE.with(|a| a.set(true));
    for _ in 0..100 {
        f();
    }
    ACTIVE.with(|a| a.set(false));
    ALLOCATIONS.with(|n| n.get())
}

#[test]
fn single_arm_algorithms_allocate_nothing_after_warm_up() {
    for name in ["ur5", "panda"] {
        let model = shipped(name);
        let mut data = ArmData::new(&model);
        let mut rng = Rng::new(99);
        let n = model.dof();
        let (q, qd, qdd) = (rng.vector(n, -2.0, 2.0), rng.vector(n, -1.0, 1.0), rng.vector(n, -1.0, 1.0));
        let f = Vector6::new(1.0, 2.0, 3.0, 0.1, 0.2, 0.3);
        let count = allocations_during(|| {
            kinematics::forward_kinematics(&model, &mut data, &q).unwrap();
            kinematics::update_frame_poses(&model, &mut data);
            rnea::rnea(&model, &mut data, &q, &qd, &qdd).unwrap();
            rnea::rnea_with_tool_wrench(&model, &mut data, &q, &qd, &qdd, &f).unwrap();
            rnea::nle(&model, &mut data, &q, &qd).unwrap();
            rnea::gravity_torques(&model, &mut data, &q).unwrap();
            crba::crba(&model, &mut data, &q).unwrap();
            jacobian::jacobian(&model, &mut data, &q).unwrap();
            jacobian::jdot_qdot(&model, &mut data, &q, &qd).unwrap();
            energy::kinetic_energy(&model, &mut data, &q, &qd).unwrap();
            energy::potential_energy(&model, &mut data, &q).unwrap();
        });
        assert_eq!(count, 0, "{name}: {count} heap allocations in 100 calls of each algorithm");
        // Bad input is reported without allocating either.
        let bad = allocations_during(|| {
            assert!(rnea::rnea(&model, &mut data, &q[..n - 1], &qd, &qdd).is_err());
        });
        assert_eq!(bad, 0, "{name}: error path allocated");
    }
}

#[test]
fn closed_chain_dynamics_and_reduced_model_allocate_nothing_after_warm_up() {
    let mut rng = Rng::new(98);
    for names in [vec!["ur5", "ur5"], vec!["panda", "panda"], vec!["panda", "ur5", "ur5"]] {
        let k = names.len();
        let inertia = nalgebra::Matrix3::identity() * 0.01;
        let shares = vec![1.0 / k as f64; k];
        for spec in [
            DistributionSpec::example1(k),
            DistributionSpec::example2(shares.clone()),
            DistributionSpec::example3(),
            DistributionSpec::non_squeezing(&shares, &inertia, 3.0),
            DistributionSpec::beta(nalgebra::DMatrix::from_element(6 * (k - 1), 6, 0.1)),
        ] {
            let model = chain_of(&names, spec);
            let (q, qd) = random_states(&model, 1, 7).remove(0);
            let tau = rng.vector(model.dof(), -5.0, 5.0);
            let mut data = ClosedChainData::new(&model);
            let mut red = ReducedData::new(&model);
            let mut pv = ObjectTwist::new(&model);
            let count = allocations_during(|| {
                forward_dynamics(&model, &mut data, &q, &qd, &tau).unwrap();
                reduced_after_model(&model, &data, &mut pv, &mut red, &qd).unwrap();
            });
            assert_eq!(count, 0, "{names:?} {:?}: {count} allocations in 100 steps", model.distribution().phi);
        }
        // Arm 1 carrying with Ψ of eq. (13): forward dynamics takes its arm-by-arm strategy.
        let mut first = vec![0.0; k];
        first[0] = 1.0;
        let spec = DistributionSpec { phi: LoadDistribution::Shares(first), psi: NullBasis::Eq13, psi_post: None };
        let model = chain_of(&names, spec);
        assert!(model.structure().solves_per_arm());
        let (q, qd) = random_states(&model, 1, 7).remove(0);
        let tau = rng.vector(model.dof(), -5.0, 5.0);
        let mut data = ClosedChainData::new(&model);
        let bg = Baumgarte { omega0: 20.0, zeta: 1.0 };
        let count = allocations_during(|| {
            forward_dynamics(&model, &mut data, &q, &qd, &tau).unwrap();
            forward_dynamics_stabilised(&model, &mut data, &q, &qd, &tau, bg).unwrap();
        });
        assert_eq!(count, 0, "{names:?} arm by arm: {count} allocations in 100 steps");
    }
}

#[test]
fn control_step_and_simulation_step_allocate_nothing_after_warm_up() {
    use cc_core::control::trajectory::ObjectReference;
    use cc_core::control::{Controller, ControllerOptions, Gains, InternalForceReference};
    use cc_core::sim::{Integrator, SimOptions, Simulator};
    use cc_tests::chain::nominal_object_pose;
    for names in [vec!["ur5", "panda"], vec!["panda", "panda"]] {
        let model = chain_of(&names, DistributionSpec::example2(vec![0.5, 0.5]));
        let (q, qd) = random_states(&model, 1, 9).remove(0);
        let gains = Gains { kp_force: 0.5, ki_force: 10.0, k_posture: 2.0, ..Gains::default() };
        let opts =
            ControllerOptions { gains, saturate: true, posture: Some(q.clone()), ..ControllerOptions::default() };
        let mut ctrl = Controller::new(model.clone(), opts).unwrap();
        let reference = ObjectReference::hold(nominal_object_pose());
        let f = vec![1.0; 12];
        let mut tau = nalgebra::DVector::zeros(model.dof());
        let count = allocations_during(|| {
            let t = ctrl.step_with(&q, &qd, &reference, InternalForceReference::Wrenches(&f), Some(&f), 1e-3).unwrap();
            tau.copy_from(t);
        });
        assert_eq!(count, 0, "{names:?}: control step allocated {count} times in 100 steps");
        for integrator in [Integrator::Rk4, Integrator::SemiImplicitEuler] {
            let sim_opts = SimOptions { integrator, project_q: true, project_qd: true, ..SimOptions::default() };
            let mut sim = Simulator::new(&model, &q, &qd, sim_opts).unwrap();
            let count = allocations_during(|| {
                sim.reset(&q, &qd).unwrap();
                sim.evaluate(tau.as_slice()).unwrap();
                sim.step(tau.as_slice()).unwrap();
            });
            assert_eq!(count, 0, "{names:?} {integrator:?}: simulation step allocated {count} times in 100 steps");
        }
    }
}

/// Recording into the MCAP log allocates nothing on the simulation's thread, from the first
/// instant on: the log makes every batch it can have in flight when it is created. The writer
/// thread's own work is not counted (the counter is per thread). The instants are paced (0.5 ms
/// apart, ten times what the writer needs for one) so that the queue does not fill: a blocked
/// `send` makes std's channel set up its waiting context once, an allocation that is not the
/// log's. 100 instants cycle through every batch.
#[test]
fn recording_into_the_mcap_log_allocates_nothing() {
    use cc_core::io::log::McapLog;
    use cc_core::io::sample::{Diagnostics, Sample, SampleSink};
    use cc_core::io::scenario::Scenario;
    use cc_core::sim::Simulator;
    let sc = Scenario::default_scenario().unwrap();
    let n = sc.truth.dof();
    let (qd, tau) = (vec![0.0; n], vec![0.0; n]);
    let mut sim = Simulator::new(&sc.truth, &sc.q0, &qd, sc.sim).unwrap();
    let truth = sim.evaluate(&tau).unwrap();
    let reference = sc.trajectory.sample(0.0);
    let eps = vec![0.0; sc.truth.constraint_dim()];
    let path = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("no_allocation_log.mcap");
    let mut log = McapLog::create(&path, &sc.truth, &sc.text, &[]).unwrap();
    ALLOCATIONS.with(|n| n.set(0));
    for k in 0..100 {
        let sample = Sample {
            time: k as f64 * 0.01,
            q: &sc.q0,
            qd: &qd,
            tau_commanded: &tau,
            tau_applied: &tau,
            truth: truth.state(),
            reference: &reference,
            pose_error: Vector6::zeros(),
            eps: &eps,
            eps_desired: &eps,
            diagnostics: Diagnostics::default(),
            friction_margins: &[0.5, -0.25, 1.0, 2.0],
        };
        ACTIVE.with(|a| a.set(true));
        log.record(&sc.truth, &sample).unwrap();
        ACTIVE.with(|a| a.set(false));
        std::thread::sleep(std::time::Duration::from_micros(500));
    }
    let count = ALLOCATIONS.with(|n| n.get());
    log.finish().unwrap();
    assert_eq!(count, 0, "recording 100 instants allocated {count} times");
}

/// The analytic derivatives (issue 15): per arm with and without a tool wrench, and of the
/// closed chain's forward dynamics for every distribution they support.
#[test]
fn derivatives_allocate_nothing_after_warm_up() {
    use cc_core::arm::rnea_derivatives::{
        RneaDerivatives, ToolMotionDerivatives, rnea_derivatives, tool_motion_derivatives_after_velocities,
    };
    use cc_core::chain::{ForwardDynamicsDerivatives, forward_dynamics_derivatives};
    let mut rng = Rng::new(97);
    for name in ["ur5", "panda"] {
        let model = shipped(name);
        let mut data = ArmData::new(&model);
        let mut deriv = RneaDerivatives::new(&model);
        let mut tool = ToolMotionDerivatives::new(&model);
        let n = model.dof();
        let (q, qd, qdd) = (rng.vector(n, -2.0, 2.0), rng.vector(n, -1.0, 1.0), rng.vector(n, -1.0, 1.0));
        let f = Vector6::new(1.0, 2.0, 3.0, 0.1, 0.2, 0.3);
        let count = allocations_during(|| {
            rnea_derivatives(&model, &mut data, &mut deriv, &q, &qd, &qdd, None).unwrap();
            rnea_derivatives(&model, &mut data, &mut deriv, &q, &qd, &qdd, Some(&f)).unwrap();
            tool_motion_derivatives_after_velocities(&model, &data, true, &mut tool);
        });
        assert_eq!(count, 0, "{name}: {count} heap allocations in 100 RNEA-derivative calls");
    }
    for names in [vec!["ur5", "panda"], vec!["panda", "ur5", "ur5"]] {
        let k = names.len();
        let shares = vec![1.0 / k as f64; k];
        for spec in [
            DistributionSpec::example1(k),
            DistributionSpec::example2(shares.clone()),
            DistributionSpec::example3(),
            DistributionSpec::beta(nalgebra::DMatrix::from_element(6 * (k - 1), 6, 0.1)),
        ] {
            let model = chain_of(&names, spec);
            let (q, qd) = random_states(&model, 1, 5).remove(0);
            let tau = rng.vector(model.dof(), -5.0, 5.0);
            let mut data = ClosedChainData::new(&model);
            let mut out = ForwardDynamicsDerivatives::new(&model).unwrap();
            let count = allocations_during(|| {
                forward_dynamics_derivatives(&model, &mut data, &mut out, &q, &qd, &tau).unwrap();
            });
            assert_eq!(count, 0, "{names:?} {:?}: {count} allocations in 100 calls", model.distribution().phi);
        }
    }
}

/// What one feasible optimal-distribution solve allocates once the workspace is built (the
/// module docs cite this test): nothing. The dense interior point answers it from buffers sized
/// by `OptimalDistribution::new` (clarabel, which made one allocation per solve in its timer
/// bookkeeping, only answers infeasible programs now). The bound fails if a change adds any.
#[test]
fn allocations_per_solve_after_warm_up() {
    let model = chain_of(&["ur5", "panda"], DistributionSpec::example2(vec![0.5, 0.5]));
    let mut data = ClosedChainData::new(&model);
    let (q, qd) = random_states(&model, 1, 3).remove(0);
    let qdd = forward_dynamics(&model, &mut data, &q, &qd, &vec![1.0; model.dof()]).unwrap().qdd().as_slice().to_vec();
    let mut problem = OptimalProblem::new(&model);
    problem.grasps = vec![
        GraspModel::Contacts(vec![
            Contact::new(Vector3::new(0.0, 0.04, 0.01), Vector3::new(0.0, -1.0, 0.0), 0.5),
            Contact::new(Vector3::new(0.0, 0.04, -0.01), Vector3::new(0.0, -1.0, 0.0), 0.5),
            Contact::new(Vector3::new(0.0, -0.04, 0.01), Vector3::new(0.0, 1.0, 0.0), 0.5),
            Contact::new(Vector3::new(0.0, -0.04, -0.01), Vector3::new(0.0, 1.0, 0.0), 0.5),
        ]);
        2
    ];
    problem.torque_limits = Some(OptimalProblem::urdf_torque_limits(&model));
    let mut solver = OptimalDistribution::new(&model, problem).unwrap();
    let mut statuses = Vec::with_capacity(200);
    let count = allocations_during(|| {
        let r = solver.solve(&model, &q, &qd, &qdd).unwrap();
        statuses.push(r.status);
    });
    assert!(statuses.iter().all(|s| *s == OptimalStatus::Optimal));
    assert_eq!(solver.answered_by(), Backend::Dense);
    assert_eq!(count, 0, "{count} allocations in 100 solves (none expected)");
}

/// Solves `problem` (built from the pads scenario's by `adapt`) along a stretch of the pads
/// scenario's run, there and back (the jump from its end to its start changes the active set
/// and the face), under the counting allocator; the results' routes, iterations and
/// binding-limit counts, and the allocations.
fn solves_along_the_pads_run(
    adapt: impl FnOnce(&mut OptimalProblem, &cc_core::chain::ClosedChainModel),
) -> (Vec<(SolveRoute, u32, bool)>, usize) {
    use cc_core::io::scenario::Scenario;
    let sc = Scenario::from_file(cc_tests::repo_root().join("scenarios/heavy_box_pads.toml")).unwrap();
    let model = &sc.truth;
    let mut problem = sc.internal_force.optimal_problem().unwrap().clone();
    adapt(&mut problem, model);
    let states: Vec<_> = cc_core::io::run::run_states(&sc, 1500).unwrap().into_iter().step_by(50).collect();
    let mut solver = OptimalDistribution::new(model, problem).unwrap();
    let mut out = Vec::with_capacity(2 * 100 * states.len());
    let count = allocations_during(|| {
        for s in &states {
            let r = solver.solve(model, &s.q, &s.qd, &s.qdd).unwrap();
            assert_eq!(r.status, OptimalStatus::Optimal);
            out.push((r.route, r.iterations, !r.active.is_empty()));
        }
    });
    (out, count)
}

/// The dense solver's active-set route (rigid grasps: a QP in ε alone, warm-started from the
/// previous answer's active set) allocates nothing, also where rows join and leave the active
/// set: torque limits low enough to bind along the pads scenario's run.
#[test]
fn the_active_set_route_allocates_nothing() {
    let (solves, count) = solves_along_the_pads_run(|problem, model| {
        problem.grasps = vec![GraspModel::rigid(); model.k()];
        problem.torque_limits = Some(OptimalProblem::urdf_torque_limits(model).iter().map(|l| 0.33 * l).collect());
    });
    let binding = solves.iter().filter(|s| s.2).count();
    let passes: u32 = solves.iter().map(|s| s.1).sum();
    assert!(binding > 0 && binding < solves.len(), "{binding} of {} solves with a binding limit", solves.len());
    assert!(
        (passes as usize) < 2 * solves.len(),
        "{passes} iterations in {} solves: not the active-set route",
        solves.len()
    );
    assert!(solves.iter().filter(|s| s.0 == SolveRoute::ActiveSet).count() * 10 >= 9 * solves.len());
    assert_eq!(count, 0, "{count} allocations in {} solves (none expected)", solves.len());
}

/// The face route (pad contacts: Newton's method on the previous answer's face) allocates
/// nothing either, nor does its fall-back to the interior point where the face changes (the
/// jumps between states 100 ms apart change it).
#[test]
fn the_face_route_allocates_nothing() {
    let (solves, count) = solves_along_the_pads_run(|_, _| {});
    let face = solves.iter().filter(|s| s.0 == SolveRoute::Face).count();
    let fallback = solves.iter().filter(|s| s.0 == SolveRoute::InteriorPoint).count();
    assert!(
        face > solves.len() / 2 && fallback > 1,
        "{face} face-route solves and {fallback} interior points of {}",
        solves.len()
    );
    assert_eq!(count, 0, "{count} allocations in {} solves (none expected)", solves.len());
}

/// A control step of the optimal internal-force reference allocates nothing once warmed up
/// (the `control::optimal_reference` docs cite this test): its feasible solves are the dense
/// solver's (see `allocations_per_solve_after_warm_up`); only a step whose program is infeasible
/// or defeats the dense solver goes to clarabel, which allocates.
#[test]
fn an_optimal_control_step_allocates_nothing() {
    use cc_core::control::InternalForceReference;
    use cc_core::io::scenario::Scenario;
    let sc = Scenario::from_file(cc_tests::repo_root().join("scenarios/heavy_box_pads.toml")).unwrap();
    let mut ctrl = sc.new_controller().unwrap();
    let qd = vec![0.0; sc.truth.dof()];
    let reference = sc.trajectory.sample(0.5);
    let f = vec![1.0; 12];
    let mut infeasible = 0;
    let count = allocations_during(|| {
        ctrl.step_with(&sc.q0, &qd, &reference, InternalForceReference::Optimal, Some(&f), 1e-3).unwrap();
        infeasible += usize::from(ctrl.report().unwrap().optimal_infeasible);
    });
    assert_eq!(infeasible, 0);
    assert_eq!(count, 0, "{count} allocations in 100 optimal control steps (none expected)");
}
