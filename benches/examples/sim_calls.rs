//! Times the simulator's calls on the embedded default scenario (UR5 + Panda), at its initial
//! state with the controller's first torque:
//!
//! - `sim_evaluate`: one [`Simulator::evaluate`] (the truth once per control step: q̈, the
//!   contact wrenches and their motion / internal split, with stabilisation);
//! - `sim_step`: one [`Simulator::step`] without a preceding evaluation (all RK4 stages);
//! - `evaluate+step`: both, as the run loop calls them (the first stage reuses the evaluation);
//! - `control_step`: one [`Controller::step_with`] at the same state, with the measured wrist
//!   wrenches (the PI term) as the run loop calls it;
//! - `run`: the whole default run without a log and with the MCAP log (to a temporary file), as
//!   `closedchain simulate` writes it (wall time, real-time factor).
//!
//!   cargo run --release -p cc-benches --example sim_calls [-- COUNT]
//!
//! Minimum and median ns per call over batches of 100 calls; the simulator is put back at the
//! initial state every 1000 steps (the clone is counted).

use std::hint::black_box;
use std::sync::atomic::AtomicBool;

use cc_benches::timed;
use cc_core::control::{Controller, InternalForceReference};
use cc_core::io::log::McapLog;
use cc_core::io::run::run;
use cc_core::io::scenario::Scenario;
use cc_core::sim::Simulator;

fn main() {
    let count = std::env::args().nth(1).and_then(|c| c.parse::<usize>().ok()).unwrap_or(20_000);
    let sc = Scenario::default_scenario().expect("the embedded default scenario loads");
    let n = sc.truth.dof();
    let qd0 = vec![0.0; n];
    let reference = sc.trajectory.sample(0.0);
    let eps_d = vec![0.0; sc.truth.constraint_dim()];
    let mut ctrl = Controller::new(sc.controller_model.clone(), sc.controller.clone()).expect("controller");
    let tau = ctrl
        .step_with(&sc.q0, &qd0, &reference, InternalForceReference::Eps(&eps_d), None, sc.sim.dt)
        .expect("the controller holds the initial state")
        .clone();
    let tau = tau.as_slice();
    let start = Simulator::new(&sc.truth, &sc.q0, &qd0, sc.sim).expect("simulator");

    let mut sim = start.clone();
    sim.evaluate(tau).expect("evaluation at the initial state");
    let ev = timed(count, |_| {
        black_box(sim.evaluate(black_box(tau)).is_ok());
    });
    let mut sim = start.clone();
    let st = timed(count, |k| {
        if k % 1000 == 0 {
            sim = start.clone();
        }
        black_box(sim.step(black_box(tau)).is_ok());
    });
    let mut sim = start.clone();
    let both = timed(count, |k| {
        if k % 1000 == 0 {
            sim = start.clone();
        }
        black_box(sim.evaluate(black_box(tau)).is_ok());
        black_box(sim.step(black_box(tau)).is_ok());
    });
    let mut probe = start.clone();
    let wrenches = probe.evaluate(tau).expect("evaluation at the initial state").wrenches().clone();
    let ctl = timed(count, |_| {
        let r = ctrl.step_with(
            black_box(&sc.q0),
            &qd0,
            &reference,
            InternalForceReference::Eps(&eps_d),
            Some(wrenches.as_slice()),
            sc.sim.dt,
        );
        black_box(r.is_ok());
    });
    println!("{:<16} {:>10} {:>10}", "call", "min", "median");
    for (name, (min, median)) in
        [("sim_evaluate", ev), ("sim_step", st), ("evaluate+step", both), ("control_step", ctl)]
    {
        println!("{name:<16} {min:>10.1} {median:>10.1}");
    }
    let stop = AtomicBool::new(false);
    let mut walls: Vec<f64> = (0..5)
        .map(|_| {
            let s = run(&sc, None, None, &stop, &mut |_| {});
            assert!(s.stopped.is_none(), "the default run stopped: {:?}", s.stopped);
            s.wall_time
        })
        .collect();
    walls.sort_by(f64::total_cmp);
    println!(
        "run (no log): {:.1} ms min, {:.0}× real time ({} s simulated)",
        walls[0] * 1e3,
        sc.duration / walls[0],
        sc.duration
    );
    // The same with the MCAP log, as `closedchain simulate` writes it (to a temporary file).
    let path = std::env::temp_dir().join(format!("closedchain-sim-calls-{}.mcap", std::process::id()));
    let attachments: Vec<(String, Vec<u8>)> =
        sc.urdfs.iter().map(|(name, text)| (name.clone(), text.as_bytes().to_vec())).collect();
    let mut walls: Vec<f64> = (0..5)
        .map(|_| {
            let mut log = McapLog::create(&path, &sc.truth, &sc.text, &attachments).expect("the log opens");
            let s = run(&sc, None, Some(&mut log), &stop, &mut |_| {});
            assert!(s.stopped.is_none(), "the default run stopped: {:?}", s.stopped);
            s.wall_time
        })
        .collect();
    let _ = std::fs::remove_file(&path);
    walls.sort_by(f64::total_cmp);
    println!("run (log): {:.1} ms min, {:.0}× real time", walls[0] * 1e3, sc.duration / walls[0]);
}
