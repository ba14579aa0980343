//! The optimal load distribution (issue 14) against one control step of the same chain, for 2
//! and 3 arms, torque cost and the URDF torque limits: with parallel-jaw pad contacts (8
//! contacts per grasp, μ = 0.5, ≥ 1 N each; `optimal_distribution_pads`) and with rigid grasps
//! (`optimal_distribution_rigid`), each also with clarabel alone (`…_clarabel`: the route
//! infeasible programs take), so one run gives the dense solver's ratio to both. These start
//! cold at every solve; `optimal_distribution_pads_warm` solves the pads program along a
//! simulated run of the chain (1 ms steps), each solve warm-started from the previous one, as
//! the controller's are.
//!
//! Ids are `CHAIN/CALL` (`ur5+panda/optimal_distribution_pads`, `ur5+panda/control_step`). The
//! chains are the tests' (`cc-tests`' `chain_of`, a 3 kg box); each iteration takes the next of
//! a pool of consistent states with `q̈` from forward dynamics under random torques.

use std::hint::black_box;

use cc_core::DistributionSpec;
use cc_core::chain::optimal::{GraspModel, OptimalDistribution, OptimalProblem, parallel_jaw_pads};
use cc_core::chain::{ClosedChainData, forward_dynamics};
use cc_core::control::trajectory::ObjectReference;
use cc_core::control::{Controller, ControllerOptions};
use cc_core::sim::{SimOptions, Simulator};
use cc_tests::Rng;
use cc_tests::chain::{chain_of, nominal_object_pose, random_states};
use criterion::{Criterion, criterion_group, criterion_main};

const POOL: usize = 16;
/// Steps of the simulated run the warm case solves along.
const RUN: usize = 200;

fn bench_chain(c: &mut Criterion, names: &[&str]) {
    let shares = vec![1.0 / names.len() as f64; names.len()];
    let model = chain_of(names, DistributionSpec::example2(shares));
    let mut data = ClosedChainData::new(&model);
    let mut rng = Rng::new(0x5EED);
    let states: Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> = random_states(&model, POOL, 0x5EED)
        .into_iter()
        .map(|(q, qd)| {
            let tau = rng.vector(model.dof(), -5.0, 5.0);
            let qdd =
                forward_dynamics(&model, &mut data, &q, &qd, &tau).expect("forward dynamics").qdd().as_slice().to_vec();
            (q, qd, qdd)
        })
        .collect();
    let mut limited = OptimalProblem::new(&model);
    limited.torque_limits = Some(OptimalProblem::urdf_torque_limits(&model));
    let mut pads = limited.clone();
    pads.grasps = vec![GraspModel::Contacts(parallel_jaw_pads(0.04, 0.015, 0.5, 1.0)); model.k()];
    // A smooth sequence for the warm case: 1 ms steps of the simulated chain under the first
    // state's torque, from the first state.
    let mut sim = Simulator::new(&model, &states[0].0, &states[0].1, SimOptions::default()).expect("simulator");
    let tau0 = Rng::new(0x5EED).vector(model.dof(), -5.0, 5.0);
    let run: Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> = (0..RUN)
        .map(|_| {
            let (q, qd) = (sim.q().as_slice().to_vec(), sim.qd().as_slice().to_vec());
            let qdd = sim.evaluate(&tau0).expect("evaluation").qdd().as_slice().to_vec();
            sim.step(&tau0).expect("step");
            (q, qd, qdd)
        })
        .collect();
    let mut warm = OptimalDistribution::new(&model, pads.clone()).expect("problem");
    for (q, qd, qdd) in &run {
        warm.solve(&model, q, qd, qdd).expect("solves");
    }
    let mut cases = Vec::new();
    for (name, problem) in [("pads", pads), ("rigid", limited)] {
        for clarabel in [false, true] {
            let mut opt = OptimalDistribution::new(&model, problem.clone()).expect("problem");
            opt.use_clarabel_only(clarabel);
            opt.set_warm_start(false);
            for (q, qd, qdd) in &states {
                opt.solve(&model, q, qd, qdd).expect("solves");
            }
            let suffix = if clarabel { "_clarabel" } else { "" };
            cases.push((format!("optimal_distribution_{name}{suffix}"), opt));
        }
    }
    let mut controller = Controller::new(model.clone(), ControllerOptions::default()).expect("controller");
    let reference = ObjectReference::hold(nominal_object_pose());
    let eps_d = vec![0.0; model.constraint_dim()];
    let mut group = c.benchmark_group(names.join("+"));
    let mut k = 0usize;
    let mut next = move || {
        k = (k + 1) % POOL;
        k
    };
    for (id, opt) in cases.iter_mut() {
        group.bench_function(id.as_str(), |b| {
            b.iter(|| {
                let (q, qd, qdd) = &states[next()];
                black_box(opt.solve(&model, black_box(q), black_box(qd), black_box(qdd)).map(|r| r.tau[0]).is_ok());
            })
        });
    }
    let mut j = 0usize;
    group.bench_function("optimal_distribution_pads_warm", |b| {
        b.iter(|| {
            // Forward and back along the run, so that consecutive solves are neighbours.
            j = (j + 1) % (2 * RUN - 2);
            let (q, qd, qdd) = &run[if j < RUN { j } else { 2 * RUN - 2 - j }];
            black_box(warm.solve(&model, black_box(q), black_box(qd), black_box(qdd)).map(|r| r.tau[0]).is_ok());
        })
    });
    group.bench_function("control_step", |b| {
        b.iter(|| {
            let (q, qd, _) = &states[next()];
            black_box(controller.step(black_box(q), black_box(qd), &reference, &eps_d, None, 1e-3).is_ok());
        })
    });
    group.finish();
}

fn optimal(c: &mut Criterion) {
    bench_chain(c, &["ur5", "panda"]);
    bench_chain(c, &["ur5", "panda", "ur5"]);
}

criterion_group!(benches, optimal);
criterion_main!(benches);
