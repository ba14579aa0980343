//! Writes a closed-chain benchmark pair — both arms, their base poses, the grasps, the object,
//! the joint names and the states of `benches/benches/closed_chain.rs`, with closedchain's `q̈`
//! at each — as text for `benches/pinocchio/bench_pinocchio --closed-chain`, which builds the
//! same chain in Pinocchio, checks its `constraintDynamics` against our `q̈` and times it.
//!
//!   cargo run --release -p cc-benches --example closed_chain_pair -- panda panda > pair.txt
//!
//! Format, whitespace-separated: per arm `arm URDF TIP X_W_base X_tool_obj` (each pose 12
//! numbers: R row by row, then t); `object MASS K_body` (9 numbers, row by row); `joints N` and
//! N lines `ARM_INDEX NAME`; `states COUNT` and per state `q`, `q̇`, `τ`, `q̈` (N numbers each).

use cc_benches::pair::{chain, pool, se3_numbers, shipped_arm};
use cc_core::chain::{ClosedChainData, forward_dynamics};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let names: [&str; 2] = match args.as_slice() {
        [a, b] => [a.as_str(), b.as_str()],
        _ => {
            eprintln!("usage: closed_chain_pair ARM ARM   (ur5 or panda)");
            std::process::exit(2);
        }
    };
    let model = chain(names).expect("the benchmark pair builds");
    let states = pool(&model);
    let mut out = String::new();
    let nums = |x: &[f64]| x.iter().map(|v| format!("{v:.17e}")).collect::<Vec<_>>().join(" ");
    for (i, name) in names.iter().enumerate() {
        let Some(arm) = shipped_arm(name) else {
            eprintln!("no shipped arm '{name}'");
            std::process::exit(2);
        };
        let base = se3_numbers(model.arms()[i].base_pose());
        let grasp = se3_numbers(&model.grasps()[i].x_tool_object);
        out += &format!("arm {} {} {} {}\n", arm.path().display(), arm.tip, nums(&base), nums(&grasp));
    }
    let obj = model.object();
    let k = obj.inertia();
    let k_rows: Vec<f64> = (0..3).flat_map(|r| (0..3).map(move |c| k[(r, c)])).collect();
    out += &format!("object {:.17e} {}\n", obj.mass(), nums(&k_rows));
    out += &format!("joints {}\n", model.dof());
    for (i, arm) in model.arms().iter().enumerate() {
        for j in arm.joint_names() {
            out += &format!("{i} {j}\n");
        }
    }
    let mut data = ClosedChainData::new(&model);
    out += &format!("states {}\n", states.q.len());
    for s in 0..states.q.len() {
        let qdd = match forward_dynamics(&model, &mut data, &states.q[s], &states.qd[s], &states.tau[s]) {
            Ok(fd) => nums(fd.qdd().as_slice()),
            Err(e) => {
                eprintln!("forward dynamics failed at state {s}: {e}");
                std::process::exit(1);
            }
        };
        out += &format!("{}\n{}\n{}\n{}\n", nums(&states.q[s]), nums(&states.qd[s]), nums(&states.tau[s]), qdd);
    }
    print!("{out}");
}
