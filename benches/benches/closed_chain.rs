//! Closed-chain calls on two shipped arms holding a box (DESIGN §8): the joint-space model
//! (eq. 36–47), forward dynamics (eq. 48–50), one decoupled control step (eq. 66–69) and one
//! RK4 simulation step.
//!
//! Ids are `PAIR/CALL` (`panda+panda/forward_dynamics`). The pair is the tests' (`cc-tests`'
//! `chain_of`: bases 0.75 m from a 3 kg box, tools 45° down into its faces), with the
//! non-squeezing load distribution (equal shares), the most expensive built-in one. Each
//! iteration takes the next of a pool of consistent states (assembled by IK at random object
//! poses near the nominal one, `q̇` in null(A)) with random torques from a fixed seed.
//! `…/forward_dynamics_example2` is the same call with the default scenario's distribution,
//! `…/forward_dynamics_derivatives` its analytic derivatives (issue 15) and
//! `…/forward_dynamics_derivatives_example3` those with Moore–Penrose (Example 3).
//! Pinocchio's `constraintDynamics` on the same pair is timed by `benches/pinocchio/`.

use std::hint::black_box;

use cc_benches::pair::{POOL, chain, pool};
use cc_core::DistributionSpec;
use cc_core::chain::{
    ClosedChainData, ForwardDynamicsDerivatives, forward_dynamics, forward_dynamics_derivatives, joint_space_model,
};
use cc_core::control::trajectory::ObjectReference;
use cc_core::control::{Controller, ControllerOptions};
use cc_core::sim::{SimOptions, Simulator};
use cc_tests::chain::nominal_object_pose;
use criterion::{Criterion, criterion_group, criterion_main};

fn bench_pair(c: &mut Criterion, names: [&str; 2]) {
    let model = chain(names).expect("the benchmark pair builds");
    let example2 = model.with_distribution(DistributionSpec::example2(vec![0.5, 0.5])).expect("valid spec");
    let p = pool(&model);
    let mut data = ClosedChainData::new(&model);
    let mut data2 = ClosedChainData::new(&example2);
    let mut controller = Controller::new(model.clone(), ControllerOptions::default()).expect("controller");
    let reference = ObjectReference::hold(nominal_object_pose());
    let eps_d = vec![0.0; model.constraint_dim()];
    let mut group = c.benchmark_group(format!("{}+{}", names[0], names[1]));
    let mut k = 0usize;
    let mut next = move || {
        k = (k + 1) % POOL;
        k
    };

    group.bench_function("joint_space_model", |b| {
        b.iter(|| {
            let i = next();
            black_box(joint_space_model(&model, &mut data, black_box(&p.q[i]), black_box(&p.qd[i])).is_ok());
        })
    });
    group.bench_function("forward_dynamics", |b| {
        b.iter(|| {
            let i = next();
            let r = forward_dynamics(&model, &mut data, black_box(&p.q[i]), black_box(&p.qd[i]), black_box(&p.tau[i]));
            black_box(r.map(|s| s.qdd()[0]).is_ok());
        })
    });
    group.bench_function("forward_dynamics_example2", |b| {
        b.iter(|| {
            let i = next();
            let r =
                forward_dynamics(&example2, &mut data2, black_box(&p.q[i]), black_box(&p.qd[i]), black_box(&p.tau[i]));
            black_box(r.map(|s| s.qdd()[0]).is_ok());
        })
    });
    // The derivatives (issue 15) with Example 2's distribution (q̈ and its derivatives on the
    // manifold do not depend on it); Pinocchio's peer is constraintDynamics +
    // computeConstraintDynamicsDerivatives.
    let mut fdd = ForwardDynamicsDerivatives::new(&example2).expect("load shares are supported");
    group.bench_function("forward_dynamics_derivatives", |b| {
        b.iter(|| {
            let i = next();
            let r = forward_dynamics_derivatives(
                &example2,
                &mut data2,
                &mut fdd,
                black_box(&p.q[i]),
                black_box(&p.qd[i]),
                black_box(&p.tau[i]),
            );
            black_box((r.is_ok(), &fdd.dqdd_dq));
        })
    });
    // The same with Moore–Penrose (Example 3, the Python `ClosedChain`'s default), whose Φ = L⁺
    // turns with the levers.
    let example3 = model.with_distribution(DistributionSpec::example3()).expect("valid spec");
    let mut data3 = ClosedChainData::new(&example3);
    let mut fdd3 = ForwardDynamicsDerivatives::new(&example3).expect("Moore–Penrose is supported");
    group.bench_function("forward_dynamics_derivatives_example3", |b| {
        b.iter(|| {
            let i = next();
            let r = forward_dynamics_derivatives(
                &example3,
                &mut data3,
                &mut fdd3,
                black_box(&p.q[i]),
                black_box(&p.qd[i]),
                black_box(&p.tau[i]),
            );
            black_box((r.is_ok(), &fdd3.dqdd_dq));
        })
    });
    group.bench_function("control_step", |b| {
        b.iter(|| {
            let i = next();
            let r = controller.step(black_box(&p.q[i]), black_box(&p.qd[i]), &reference, &eps_d, None, 1e-3);
            black_box(r.is_ok());
        })
    });
    // One simulation step (RK4, 2 ms, Baumgarte), torques that hold the object; the simulator is
    // reset to the pool state each iteration, which costs one energy evaluation and is counted.
    let mut sim =
        Simulator::new(&model, &p.q[0], &p.qd[0], SimOptions { dt: 2e-3, ..SimOptions::default() }).expect("simulator");
    let hold = controller.step(&p.q[0], &p.qd[0], &reference, &eps_d, None, 2e-3).expect("torque").clone();
    group.bench_function("sim_step_rk4", |b| {
        b.iter(|| {
            let i = next();
            let _ = sim.reset(&p.q[i], &p.qd[i]);
            black_box(sim.step(black_box(hold.as_slice())).is_ok());
        })
    });
    group.finish();
}

fn closed_chain(c: &mut Criterion) {
    bench_pair(c, ["panda", "panda"]);
    bench_pair(c, ["ur5", "ur5"]);
}

criterion_group!(benches, closed_chain);
criterion_main!(benches);
