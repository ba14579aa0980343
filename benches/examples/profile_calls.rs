//! Runs one benchmarked call a fixed number of times, for profilers (`perf stat -e
//! instructions,cycles`, `perf record`, `valgrind --tool=callgrind`), whose counts — unlike
//! wall time on a shared machine — repeat from run to run.
//!
//!   cargo run --release -p cc-benches --example profile_calls -- panda/crba 1000000
//!
//! Calls: `ARM/{fk,rnea,crba,jacobian,jdot_qdot}` for `ur5`, `panda`, and
//! `PAIR/{joint_space_model,forward_dynamics,solve,control_step}` for `ur5+ur5`, `panda+panda`
//! (`solve`: [`solve_after_model`] alone, on joint-space models computed beforehand), and
//! `PAIR/forward_dynamics_example1` (Example 1 with Ψ of eq. 13: the arm-by-arm strategy),
//! `PAIR/forward_dynamics{,_derivatives}_example{2,3}` with Example 2's equal shares and
//! Moore–Penrose (`PAIR/forward_dynamics_derivatives` is Example 2's), and
//! `pads/optimal_{warm,cold}`: the optimal load distribution of `scenarios/heavy_box_pads.toml`
//! along its first 500 control instants (forward and back), warm-started from the previous solve
//! as the controller's are, or cold at every solve; `pads/optimal_rigid_{warm,cold}` the same
//! with rigid grasps and torque limits a third of the URDF's (the active-set route when warm).
//! With `--time` it prints the minimum and median ns per call over batches of 100 calls (the
//! minimum is what a loaded machine disturbs least); `--json` prints them as
//! `{"call": .., "min_ns": .., "median_ns": ..}` (benches/pinocchio/run.sh).

use std::hint::black_box;

use cc_benches::pair::{self, chain};
use cc_benches::timed;
use cc_benches::{POOL, SEED, random_states};
use cc_core::DistributionSpec;
use cc_core::chain::{
    ClosedChainData, ForwardDynamicsDerivatives, forward_dynamics, forward_dynamics_derivatives, joint_space_model,
    solve_after_model,
};
use cc_core::control::trajectory::ObjectReference;
use cc_core::control::{Controller, ControllerOptions};
use cc_core::{ArmData, arm};
use cc_tests::chain::nominal_object_pose;

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let json = args.iter().any(|a| a == "--json");
    let time = json || args.iter().any(|a| a == "--time");
    args.retain(|a| a != "--time" && a != "--json");
    let (Some(call), Some(count)) = (args.first(), args.get(1).and_then(|c| c.parse::<usize>().ok())) else {
        eprintln!("usage: profile_calls ARM/CALL|PAIR/CALL COUNT");
        std::process::exit(2);
    };
    let Some((who, what)) = call.split_once('/') else {
        eprintln!("'{call}': expected ARM/CALL or PAIR/CALL");
        std::process::exit(2);
    };
    if who == "pads" {
        optimal_along_pads_run(call, what, time, json, count);
        return;
    }
    if let Some((a, b)) = who.split_once('+') {
        let model = chain([a, b]).expect("the benchmark pair builds");
        let p = pair::pool(&model);
        let mut data = ClosedChainData::new(&model);
        // One joint-space model per state, for timing the solve alone.
        let mut models: Vec<ClosedChainData> = (0..pair::POOL)
            .map(|i| {
                let mut d = ClosedChainData::new(&model);
                joint_space_model(&model, &mut d, &p.q[i], &p.qd[i]).expect("joint-space model");
                d
            })
            .collect();
        let mut controller = Controller::new(model.clone(), ControllerOptions::default()).expect("controller");
        let reference = ObjectReference::hold(nominal_object_pose());
        let eps_d = vec![0.0; model.constraint_dim()];
        // The derivatives (issue 15) on the same pair with Example 2's load shares: q̈ and its
        // derivatives on the grasp manifold do not depend on the distribution.
        let ex2 = model.with_distribution(DistributionSpec::example2(vec![0.5, 0.5])).expect("valid spec");
        let mut ex2_data = ClosedChainData::new(&ex2);
        let mut fdd = ForwardDynamicsDerivatives::new(&ex2).expect("load shares are supported");
        // And with Moore–Penrose (Example 3, the default of the Python `ClosedChain`).
        let ex3 = model.with_distribution(DistributionSpec::example3()).expect("valid spec");
        let mut ex3_data = ClosedChainData::new(&ex3);
        let mut fdd3 = ForwardDynamicsDerivatives::new(&ex3).expect("Moore–Penrose is supported");
        // Example 1 with Ψ of eq. (13): the arm-by-arm strategy.
        let ex1 = model.with_distribution(DistributionSpec::example1(2)).expect("valid spec");
        let mut ex1_data = ClosedChainData::new(&ex1);
        let mut run = |k: usize| {
            let i = k % pair::POOL;
            let ok = match what {
                "joint_space_model" => joint_space_model(&model, &mut data, &p.q[i], &p.qd[i]).is_ok(),
                "forward_dynamics" => forward_dynamics(&model, &mut data, &p.q[i], &p.qd[i], &p.tau[i]).is_ok(),
                "solve" => solve_after_model(&model, &mut models[i], &p.tau[i]).is_ok(),
                "control_step" => controller.step(&p.q[i], &p.qd[i], &reference, &eps_d, None, 1e-3).is_ok(),
                "forward_dynamics_example2" => {
                    forward_dynamics(&ex2, &mut ex2_data, &p.q[i], &p.qd[i], &p.tau[i]).is_ok()
                }
                "forward_dynamics_example1" => {
                    forward_dynamics(&ex1, &mut ex1_data, &p.q[i], &p.qd[i], &p.tau[i]).is_ok()
                }
                "forward_dynamics_example3" => {
                    forward_dynamics(&ex3, &mut ex3_data, &p.q[i], &p.qd[i], &p.tau[i]).is_ok()
                }
                "forward_dynamics_derivatives" => {
                    forward_dynamics_derivatives(&ex2, &mut ex2_data, &mut fdd, &p.q[i], &p.qd[i], &p.tau[i]).is_ok()
                }
                "forward_dynamics_derivatives_example3" => {
                    forward_dynamics_derivatives(&ex3, &mut ex3_data, &mut fdd3, &p.q[i], &p.qd[i], &p.tau[i]).is_ok()
                }
                other => {
                    eprintln!("unknown closed-chain call '{other}'");
                    std::process::exit(2);
                }
            };
            black_box(ok);
        };
        report(call, time, json, count, &mut run);
        black_box(&data);
        return;
    }
    let Some(arm) = pair::shipped_arm(who) else {
        eprintln!("no shipped arm '{who}'");
        std::process::exit(2);
    };
    let model = arm.load().expect("shipped arm loads");
    let states = random_states(model.dof(), POOL, SEED);
    let mut data = ArmData::new(&model);
    let mut deriv = arm::rnea_derivatives::RneaDerivatives::new(&model);
    let mut run = |k: usize| {
        let s = &states[k % POOL];
        let ok = match what {
            "fk" => arm::kinematics::forward_kinematics(&model, &mut data, black_box(&s.q)).is_ok(),
            "rnea" => arm::rnea::rnea(&model, &mut data, black_box(&s.q), &s.qd, &s.qdd).is_ok(),
            "crba" => arm::crba::crba(&model, &mut data, black_box(&s.q)).is_ok(),
            "jacobian" => arm::jacobian::jacobian(&model, &mut data, black_box(&s.q)).is_ok(),
            "jdot_qdot" => arm::jacobian::jdot_qdot(&model, &mut data, black_box(&s.q), &s.qd).is_ok(),
            "rnea_derivatives" => arm::rnea_derivatives::rnea_derivatives(
                &model,
                &mut data,
                &mut deriv,
                black_box(&s.q),
                &s.qd,
                &s.qdd,
                None,
            )
            .is_ok(),
            other => {
                eprintln!("unknown single-arm call '{other}'");
                std::process::exit(2);
            }
        };
        black_box(ok);
    };
    report(call, time, json, count, &mut run);
    black_box(&data);
}

fn report(call: &str, time: bool, json: bool, count: usize, run: &mut dyn FnMut(usize)) {
    if time {
        let (min, median) = timed(count, run);
        if json {
            println!("{{\"call\": \"{call}\", \"min_ns\": {min:.1}, \"median_ns\": {median:.1}}}");
        } else {
            println!("{call:32} min {min:8.1} ns  median {median:8.1} ns");
        }
    } else {
        for k in 0..count {
            run(k);
        }
    }
}

/// `pads/optimal_{warm,cold}`: the scenario's own optimal program (its cost, limits, contacts)
/// along its closed-loop run.
fn optimal_along_pads_run(call: &str, what: &str, time: bool, json: bool, count: usize) {
    use cc_core::chain::optimal::OptimalDistribution;
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/heavy_box_pads.toml");
    let sc = cc_core::io::scenario::Scenario::from_file(path).expect("the pads scenario loads");
    let (warm, rigid) = match what {
        "optimal_warm" => (true, false),
        "optimal_cold" => (false, false),
        "optimal_rigid_warm" => (true, true),
        "optimal_rigid_cold" => (false, true),
        other => {
            eprintln!("unknown pads call '{other}'");
            std::process::exit(2);
        }
    };
    let mut problem =
        sc.internal_force.optimal_problem().expect("the pads scenario's internal force is optimal").clone();
    let model = &sc.truth;
    if rigid {
        // Rigid grasps, torque limits a third of the URDF's (they bind along the run).
        problem.grasps = vec![cc_core::chain::optimal::GraspModel::rigid(); model.k()];
        let limits = cc_core::chain::optimal::OptimalProblem::urdf_torque_limits(model);
        problem.torque_limits = Some(limits.iter().map(|l| 0.33 * l).collect());
    }
    let states = cc_core::io::run::run_states(&sc, 500).expect("the pads run");
    let mut opt = OptimalDistribution::new(model, problem).expect("problem");
    opt.set_warm_start(warm);
    for s in &states {
        opt.solve(model, &s.q, &s.qd, &s.qdd).expect("solves");
    }
    let period = 2 * states.len() - 2;
    let mut k = 0usize;
    let mut run = |_| {
        k = (k + 1) % period;
        let s = &states[if k < states.len() { k } else { period - k }];
        black_box(opt.solve(model, black_box(&s.q), &s.qd, &s.qdd).map(|r| r.tau[0]).is_ok());
    };
    report(call, time, json, count, &mut run);
}
