//! `closedchain bench`: ns per call of the hot paths, on a user's robot or scenario.
//!
//! Two forms:
//!
//! - `bench [SCENARIO]` (the embedded default without one) times, at the scenario's initial
//!   state (`q0`, `q̇ = 0`, the torque of the controller's first step, which holds the chain):
//!   `forward_dynamics` (the closed-chain forward dynamics of eq. 48 with the scenario's load
//!   distribution: joint-space model, both Cholesky factorisations, ε and the contact wrenches),
//!   `control_step` (one full decoupled control step, eq. 66–69, with the measured wrenches fed
//!   back as in a run) and `sim_step` (one `Simulator::step` with the holding torque: one control
//!   period of the scenario's integrator and substeps, stabilisation and divergence check), and
//!   `forward_dynamics_derivatives` (∂(q̈, ε, f)/∂(q, q̇, τ), issue 15) when the distribution has
//!   them. The
//!   simulator is put back at the initial state every [`SIM_RESET`] steps (and after a failed
//!   step) so that a long bench cannot drift away from it; the clone this costs is counted, once
//!   per `SIM_RESET` calls. `optimal_distribution` is one optimal load distribution (issue 14)
//!   at the initial state, started cold: torque cost, URDF torque limits, parallel-jaw pads on
//!   every grasp; `optimal_distribution_warm` the same program along the scenario's closed-loop
//!   run, each solve warm-started from the previous one (what the controller's `optimal`
//!   reference pays per step); `optimal_distribution_rigid_warm` the same along the run with
//!   rigid grasps (a QP in ε: the dense solver's active-set route).
//! - `bench --urdf FILE --tip LINK` times, on random joint states from a fixed seed, the public
//!   single-arm entry points of cc-core (each checks its inputs and runs forward kinematics
//!   itself): `fk` (forward kinematics: body poses, motion subspaces, world inertias, tool pose),
//!   `rnea` (τ for q, q̇, q̈), `crba` (D(q), both triangles), `jacobian` (J_iw, world axes at the
//!   tool point), `jdot_qdot` (J̇q̇) and `rnea_derivatives` (∂τ/∂q, ∂τ/∂q̇ and D). The states, the timing split and the JSON shape are those
//!   of `benches/pinocchio/bench_pinocchio.cpp`, the Pinocchio reference.
//!
//! Results are a list of `(name, Stats)` rendered as a table or as JSON ([`json`], [`table`]).

use std::hint::black_box;
use std::path::PathBuf;

use cc_core::arm::rnea_derivatives::{RneaDerivatives, rnea_derivatives};
use cc_core::chain::{ForwardDynamicsDerivatives, forward_dynamics, forward_dynamics_derivatives};
use cc_core::io::scenario::Scenario;
use cc_core::sim::{Integrator, Simulator};
use cc_core::{ArmData, ArmModel, ClosedChainData};
use clap::Args;

use crate::arm::{self, ArmSelection};
use crate::scenario::{self, Initial};
use crate::timing::{self, Plan, Stats};
use crate::{Failure, emit, usage_error};

/// Arguments of `closedchain bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Scenario file (TOML) to time the closed-chain calls on; without it (and without --urdf),
    /// the embedded default.
    #[arg(value_name = "SCENARIO", conflicts_with = "urdf")]
    pub scenario: Option<PathBuf>,
    /// Time the single-arm algorithms of this URDF instead (needs --tip).
    #[arg(long, value_name = "FILE", requires = "tip")]
    pub urdf: Option<PathBuf>,
    /// Tool (tip) link of the arm (with --urdf).
    #[arg(long, value_name = "LINK", requires = "urdf")]
    pub tip: Option<String>,
    /// With --urdf: which part of the URDF is the arm.
    #[command(flatten)]
    pub selection: ArmSelection,
    /// Timed calls per case, in batches; min and median are over batches. Default: 20000 for a
    /// scenario, 200000 for --urdf.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=1_000_000_000))]
    pub iterations: Option<u64>,
    /// Seed of the random joint states (with --urdf).
    #[arg(long, value_name = "S", default_value_t = SEED)]
    pub seed: u64,
    /// Print one JSON object on stdout and nothing else: for a scenario
    /// `{"forward_dynamics": {"min_ns": .., "median_ns": ..}, "control_step": .., "sim_step": ..,
    /// "optimal_distribution": .., "optimal_distribution_warm": .., "optimal_distribution_rigid_warm": ..}`;
    /// with --urdf `{"rnea": .., "crba": .., "jacobian": .., "jdot_qdot": .., "fk": ..}`.
    #[arg(long)]
    pub json: bool,
}

/// The default seed (the same as the criterion benches and the Pinocchio reference).
pub const SEED: u64 = 0x5EED;

/// How many random states a suite cycles through.
const POOL: usize = 64;

/// Keys of the JSON output, in order.
const JSON_ORDER: [&str; 5] = ["rnea", "crba", "jacobian", "jdot_qdot", "fk"];

/// Default `--iterations` with --urdf.
const ARM_ITERATIONS: u64 = 200_000;

/// Default `--iterations` for a scenario (its calls are 10–100× longer).
const SCENARIO_ITERATIONS: u64 = 20_000;

/// Control instants of the run that `optimal_distribution_warm` solves along (1 s at 500 Hz).
const WARM_STATES: usize = 500;

/// `sim_step` puts the simulator back at the initial state every this many steps.
pub const SIM_RESET: usize = 1000;

/// `closedchain bench`.
pub fn run(args: &BenchArgs) -> Result<(), Failure> {
    match (&args.urdf, &args.tip) {
        (Some(urdf), Some(tip)) => run_arm(args, urdf, tip),
        _ => {
            if args.selection.base.is_some() || !args.selection.locked.is_empty() {
                usage_error("--base and --locked pick an arm out of a URDF: they need --urdf FILE --tip LINK");
            }
            run_scenario(args)
        }
    }
}

fn plan(args: &BenchArgs, default: u64) -> Plan {
    Plan::for_iterations(usize::try_from(args.iterations.unwrap_or(default)).unwrap_or(usize::MAX))
}

/// `bench --urdf FILE --tip LINK`.
fn run_arm(args: &BenchArgs, urdf: &std::path::Path, tip: &str) -> Result<(), Failure> {
    let model = arm::load(urdf, tip, &args.selection)?;
    let plan = plan(args, ARM_ITERATIONS);
    let states = random_states(model.dof(), POOL, args.seed);
    let mut data = ArmData::new(&model);
    check_calls(&model, &mut data, &states)?;
    let results = time_single_arm(&plan, &model, &mut data, &states);
    let text = if args.json { json(&results) } else { table(&model, &plan, &results) };
    emit(&text)
}

/// `bench [SCENARIO]`.
fn run_scenario(args: &BenchArgs) -> Result<(), Failure> {
    let sc = scenario::load(args.scenario.as_deref())?;
    let init = Initial::evaluate(&sc)?;
    let plan = plan(args, SCENARIO_ITERATIONS);
    let results = time_closed_chain(&plan, &sc, &init)?;
    let text = if args.json { json(&results) } else { scenario_table(&sc, &plan, &results) };
    emit(&text)
}

/// Forward dynamics, one control step and one simulation step at the initial state, each
/// checked once before it is timed (so the timed loops cannot fail silently).
fn time_closed_chain(plan: &Plan, sc: &Scenario, init: &Initial) -> Result<Vec<(&'static str, Stats)>, Failure> {
    let model = &sc.truth;
    let (q0, qd0) = (sc.q0.as_slice(), init.qd0.as_slice());
    let tau = init.tau_hold.as_slice();

    let mut data = ClosedChainData::new(model);
    forward_dynamics(model, &mut data, q0, qd0, tau).map_err(|e| Failure(format!("forward dynamics: {e}")))?;
    let fd = timing::measure(plan, |_| {
        let r = forward_dynamics(model, &mut data, black_box(q0), black_box(qd0), black_box(tau));
        black_box(r.map(|s| s.qdd()[0]).is_ok());
    });

    // As in a run: the truth's wrenches at this state are the wrist measurement.
    let measured = init.truth.wrenches.as_slice();
    let mut ctrl = init.controller.clone();
    let internal = init.internal.as_reference();
    let dt = sc.sim.dt;
    ctrl.step_with(q0, qd0, &init.reference, internal, Some(measured), dt)
        .map_err(|e| Failure(format!("control step: {e}")))?;
    let cs = timing::measure(plan, |_| {
        let r = ctrl.step_with(black_box(q0), black_box(qd0), &init.reference, internal, Some(measured), dt);
        black_box(r.map(|t| t[0]).is_ok());
    });

    let start = Simulator::new(model, q0, qd0, sc.sim).map_err(|e| Failure(format!("simulator: {e}")))?;
    let mut sim = start.clone();
    sim.step(tau).map_err(|e| Failure(format!("simulation step at the initial state: {e}")))?;
    let mut ok = true;
    let ss = timing::measure(plan, |k| {
        if !ok || k % SIM_RESET == 0 {
            sim = start.clone();
        }
        ok = sim.step(black_box(tau)).is_ok();
        black_box((ok, sim.q()));
    });
    let mut out = vec![("forward_dynamics", fd), ("control_step", cs), ("sim_step", ss)];
    // The analytic derivatives of eq. (48) (issue 15), when the distribution has them (not the
    // weighted one).
    if let Ok(mut fdd) = ForwardDynamicsDerivatives::new(model) {
        forward_dynamics_derivatives(model, &mut data, &mut fdd, q0, qd0, tau)
            .map_err(|e| Failure(format!("forward dynamics derivatives: {e}")))?;
        let d = timing::measure(plan, |_| {
            let r =
                forward_dynamics_derivatives(model, &mut data, &mut fdd, black_box(q0), black_box(qd0), black_box(tau));
            black_box((r.is_ok(), &fdd.dqdd_dq));
        });
        out.push(("forward_dynamics_derivatives", d));
    }
    let [cold, warm, rigid] = time_optimal_distribution(plan, sc, init)?;
    out.push(("optimal_distribution", cold));
    out.push(("optimal_distribution_warm", warm));
    out.push(("optimal_distribution_rigid_warm", rigid));
    Ok(out)
}

/// One optimal load distribution (issue 14) at the initial state with the truth's `q̈`: torque
/// cost, the URDF torque limits, every grasp a pair of parallel-jaw pads (8 contacts, μ = 0.5,
/// ≥ 1 N each), started cold at every call (`optimal_distribution`); and the same program along
/// the first [`WARM_STATES`] control instants of the scenario's closed-loop run
/// (`io::run::run_states`), each solve warm-started from the previous one, as the controller's
/// are (`optimal_distribution_warm`; the run is walked forward and back so that consecutive
/// solves are always neighbours); and along the run with rigid grasps and the same limits
/// (`optimal_distribution_rigid_warm`: a QP in ε, the dense solver's active-set route). Each
/// checked once (it must solve, feasible or not) before it is timed.
fn time_optimal_distribution(plan: &Plan, sc: &Scenario, init: &Initial) -> Result<[Stats; 3], Failure> {
    use cc_core::chain::optimal::{GraspModel, OptimalDistribution, OptimalProblem, parallel_jaw_pads};
    let failure = |e: &dyn std::fmt::Display| Failure(format!("optimal distribution: {e}"));
    let model = &sc.truth;
    let (q0, qd0, qdd) = (sc.q0.as_slice(), init.qd0.as_slice(), init.truth.qdd.as_slice());
    let mut problem = OptimalProblem::new(model);
    problem.torque_limits = Some(OptimalProblem::urdf_torque_limits(model));
    let mut rigid = OptimalDistribution::new(model, problem.clone()).map_err(|e| failure(&e))?;
    problem.grasps = vec![GraspModel::Contacts(parallel_jaw_pads(0.04, 0.015, 0.5, 1.0)); model.k()];
    let mut opt = OptimalDistribution::new(model, problem).map_err(|e| failure(&e))?;
    let mut warm = opt.clone();
    opt.set_warm_start(false);
    opt.solve(model, q0, qd0, qdd).map_err(|e| failure(&e))?;
    let cold = timing::measure(plan, |_| {
        let r = opt.solve(model, black_box(q0), black_box(qd0), black_box(qdd));
        black_box(r.map(|r| r.tau[0]).is_ok());
    });
    let states = cc_core::io::run::run_states(sc, WARM_STATES).map_err(|e| failure(&e))?;
    let period = 2 * states.len().max(2) - 2;
    let along = |solver: &mut OptimalDistribution| -> Result<Stats, Failure> {
        for s in &states {
            solver.solve(model, &s.q, &s.qd, &s.qdd).map_err(|e| failure(&e))?;
        }
        Ok(timing::measure(plan, |k| {
            let i = k % period;
            let s = &states[if i < states.len() { i } else { period - i }];
            let r = solver.solve(model, black_box(&s.q), black_box(&s.qd), black_box(&s.qdd));
            black_box(r.map(|r| r.tau[0]).is_ok());
        }))
    };
    Ok([cold, along(&mut warm)?, along(&mut rigid)?])
}

fn scenario_table(sc: &Scenario, plan: &Plan, results: &[(&'static str, Stats)]) -> String {
    let m = &sc.truth;
    let arms: Vec<String> = m.arms().iter().map(|a| format!("{} ({} dof)", a.name(), a.dof())).collect();
    let integrator = match sc.sim.integrator {
        Integrator::Rk4 => "rk4",
        Integrator::SemiImplicitEuler => "semi-implicit Euler",
    };
    let mut out = format!(
        "scenario '{}': {}; {} joints\n\
         at the initial state (q0, q̇ = 0, holding torque); sim_step = one control period \
         (dt {} s, {} substep(s), {integrator})\n\
         {} calls per case in {} batches of {}; ns per call\n\n",
        sc.name,
        arms.join(" + "),
        m.dof(),
        sc.sim.dt,
        sc.sim.substeps,
        plan.calls(),
        plan.batches,
        plan.batch
    );
    out.push_str(&format!("{:<31} {:>10} {:>10}\n", "call", "min", "median"));
    for (name, s) in results {
        out.push_str(&format!("{name:<31} {:>10.1} {:>10.1}\n", s.min_ns, s.median_ns));
    }
    out
}

/// Each algorithm on every state once, so that the timed loops cannot fail (there their
/// results are only black-boxed).
fn check_calls(model: &ArmModel, data: &mut ArmData, states: &[State]) -> Result<(), Failure> {
    let mut deriv = RneaDerivatives::new(model);
    for s in states {
        cc_core::forward_kinematics(model, data, &s.q)?;
        cc_core::rnea(model, data, &s.q, &s.qd, &s.qdd)?;
        cc_core::crba(model, data, &s.q)?;
        cc_core::jacobian(model, data, &s.q)?;
        cc_core::jdot_qdot(model, data, &s.q, &s.qd)?;
        rnea_derivatives(model, data, &mut deriv, &s.q, &s.qd, &s.qdd, None)?;
    }
    Ok(())
}

/// FK, RNEA, CRBA, Jacobian, J̇q̇ of one arm, timed one after the other. Each closure is passed
/// to [`timing::measure`] directly, so the call under test is inlined into the timing loop, as
/// in the C++ reference.
fn time_single_arm(plan: &Plan, model: &ArmModel, data: &mut ArmData, states: &[State]) -> Vec<(&'static str, Stats)> {
    let n = states.len();
    let fk = timing::measure(plan, |k| {
        let s = &states[k % n];
        let r = cc_core::forward_kinematics(model, data, black_box(&s.q));
        black_box((r.is_ok(), &data.o_m_tool));
    });
    let rnea = timing::measure(plan, |k| {
        let s = &states[k % n];
        black_box(cc_core::rnea(model, data, black_box(&s.q), black_box(&s.qd), black_box(&s.qdd)).is_ok());
    });
    let crba = timing::measure(plan, |k| {
        let s = &states[k % n];
        black_box(cc_core::crba(model, data, black_box(&s.q)).is_ok());
    });
    let jacobian = timing::measure(plan, |k| {
        let s = &states[k % n];
        black_box(cc_core::jacobian(model, data, black_box(&s.q)).is_ok());
    });
    let jdot_qdot = timing::measure(plan, |k| {
        let s = &states[k % n];
        black_box(cc_core::jdot_qdot(model, data, black_box(&s.q), black_box(&s.qd)).is_ok());
    });
    let mut deriv = RneaDerivatives::new(model);
    let rnea_deriv = timing::measure(plan, |k| {
        let s = &states[k % n];
        let r = rnea_derivatives(model, data, &mut deriv, black_box(&s.q), black_box(&s.qd), black_box(&s.qdd), None);
        black_box(r.is_ok());
    });
    black_box(&*data);
    vec![
        ("fk", fk),
        ("rnea", rnea),
        ("crba", crba),
        ("jacobian", jacobian),
        ("jdot_qdot", jdot_qdot),
        ("rnea_derivatives", rnea_deriv),
    ]
}

/// The JSON document: `{"rnea": {"min_ns": …, "median_ns": …}, …}` in [`JSON_ORDER`], then
/// any other case.
fn json(results: &[(&'static str, Stats)]) -> String {
    let mut ordered: Vec<&(&str, Stats)> =
        JSON_ORDER.iter().filter_map(|key| results.iter().find(|(name, _)| name == key)).collect();
    ordered.extend(results.iter().filter(|(name, _)| !JSON_ORDER.contains(name)));
    let entries: Vec<String> = ordered
        .iter()
        .map(|(name, s)| format!("\"{name}\": {{\"min_ns\": {:.1}, \"median_ns\": {:.1}}}", s.min_ns, s.median_ns))
        .collect();
    format!("{{{}}}\n", entries.join(", "))
}

fn table(model: &ArmModel, plan: &Plan, results: &[(&'static str, Stats)]) -> String {
    let mut out = format!(
        "arm '{}': {} dof, base {}, tip {}\n{} calls per algorithm in {} batches of {}; ns per call\n\n",
        model.name(),
        model.dof(),
        model.base_link(),
        model.tip_link(),
        plan.calls(),
        plan.batches,
        plan.batch
    );
    out.push_str(&format!("{:<10} {:>10} {:>10}\n", "call", "min", "median"));
    for (name, s) in results {
        out.push_str(&format!("{name:<10} {:>10.1} {:>10.1}\n", s.min_ns, s.median_ns));
    }
    out
}

/// One joint state.
#[derive(Debug, Clone)]
struct State {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
}

/// `count` states of an `n`-joint arm from `seed`: per state, `q` uniform in `[−π, π)`, then
/// `q̇`, then `q̈` uniform in `[−1, 1)` — the draw order of `bench_pinocchio.cpp` and
/// `cc_benches::random_states`.
fn random_states(n: usize, count: usize, seed: u64) -> Vec<State> {
    let mut rng = SplitMix64(seed);
    let pi = std::f64::consts::PI;
    (0..count)
        .map(|_| State {
            q: (0..n).map(|_| rng.range(-pi, pi)).collect(),
            qd: (0..n).map(|_| rng.range(-1.0, 1.0)).collect(),
            qdd: (0..n).map(|_| rng.range(-1.0, 1.0)).collect(),
        })
        .collect()
}

/// SplitMix64 (Steele, Lea, Flood 2014).
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[lo, hi)`.
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_lists_the_five_calls_in_order() {
        let s = Stats { min_ns: 1.25, median_ns: 2.0 };
        let results = vec![("fk", s), ("rnea", s), ("crba", s), ("jacobian", s), ("jdot_qdot", s)];
        let text = json(&results);
        let keys: Vec<usize> = JSON_ORDER.iter().filter_map(|k| text.find(&format!("\"{k}\""))).collect();
        assert_eq!(keys.len(), 5);
        assert!(keys.windows(2).all(|w| w[0] < w[1]));
        assert!(text.starts_with("{\"rnea\": {\"min_ns\": 1.2"));
    }

    #[test]
    fn states_match_the_reference_generator() {
        // SplitMix64 seeded with 0 starts 0xE220A8397B1DCDAF (Vigna's reference).
        assert_eq!(SplitMix64(0).next_u64(), 0xE220_A839_7B1D_CDAF);
        let a = random_states(3, 2, SEED);
        assert_eq!(a.len(), 2);
        assert!(a.iter().all(|s| s.q.len() == 3 && s.qd.len() == 3 && s.qdd.len() == 3));
    }
}
