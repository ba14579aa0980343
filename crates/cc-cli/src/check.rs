//! `closedchain check`: validate a scenario, assemble it and print its initial state.
//!
//! Loading validates every key and assembles the chain by inverse kinematics at the object's
//! start pose; then one controller step at rest gives the torque that holds the chain, and the
//! truth's forward dynamics under that torque give the contact wrenches and the residual object
//! acceleration (zero when the controller's model is the truth). Printed: the arms (name, dof,
//! base, tip, base pose), the object, the grasps, the load distribution, the internal-force
//! reference, the simulation settings, the initial `q` per arm, the grasp residual (m, rad),
//! cond(A D⁻¹ Aᵀ), the holding torques and the model's warnings.

use std::fmt::Write as _;
use std::path::PathBuf;

use cc_core::chain::distribution::{LoadDistribution, NullBasis};
use cc_core::chain::optimal::Cost;
use cc_core::io::scenario::{InternalForce, Scenario};
use cc_core::sim::Integrator;
use cc_core::{ArmModel, ClosedChainModel, Se3};
use clap::Args;
use nalgebra::SymmetricEigen;

use crate::info::num;
use crate::scenario::{self, DEFAULT_LABEL, Initial, TruthAtStart, xyz_rpy};
use crate::{Failure, emit};

/// Arguments of `closedchain check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// Scenario file (TOML); without it, the embedded default.
    #[arg(value_name = "SCENARIO")]
    pub scenario: Option<PathBuf>,
}

/// `closedchain check`.
pub fn run(args: &CheckArgs) -> Result<(), Failure> {
    let sc = scenario::load(args.scenario.as_deref())?;
    let init = Initial::evaluate(&sc)?;
    let label = args.scenario.as_ref().map_or(DEFAULT_LABEL.to_string(), |p| p.display().to_string());
    emit(&describe(&sc, &init, &label))
}

fn describe(sc: &Scenario, init: &Initial, label: &str) -> String {
    let truth = &sc.truth;
    let mut out = String::new();
    let _ = writeln!(out, "scenario '{}' ({label}): valid, assembled", sc.name);
    let _ = writeln!(
        out,
        "chain {} arms, {} joints, {} grasp constraints, gravity {} m/s²",
        truth.k(),
        truth.dof(),
        truth.constraint_dim(),
        short_list(truth.gravity().as_slice())
    );
    for (i, arm) in truth.arms().iter().enumerate() {
        let _ = writeln!(
            out,
            "  arm {} {}: {} dof, base {}, tip {}, base pose {}",
            i + 1,
            arm.name(),
            arm.dof(),
            arm.base_link(),
            arm.tip_link(),
            pose(arm.base_pose())
        );
    }
    describe_object(&mut out, sc);
    let _ = writeln!(out, "grasps (tool frame in the object frame)");
    for (i, g) in truth.grasps().iter().enumerate() {
        let _ = writeln!(out, "  grasp {}: {}", i + 1, pose(&g.x_tool_object.inverse()));
    }
    let _ = writeln!(out, "distribution {}", distribution(truth));
    let _ = writeln!(out, "internal force {}", internal_force(sc));
    let s = &sc.sim;
    let integrator = match s.integrator {
        Integrator::Rk4 => "rk4",
        Integrator::SemiImplicitEuler => "semi-implicit Euler",
    };
    let baumgarte = match s.baumgarte {
        Some((w, z)) => format!("Baumgarte ω₀ {} rad/s, ζ {}", num(w), num(z)),
        None => "no Baumgarte".to_string(),
    };
    let _ = writeln!(
        out,
        "simulation {} s, {integrator}, dt {} s, {} substep(s), {baumgarte}; log {} Hz",
        num(sc.duration),
        num(s.dt),
        s.substeps,
        num(sc.log_rate)
    );
    if let Ok(length) = sc.run_length(None) {
        let _ = writeln!(
            out,
            "run length {} control steps × {} substep(s) = {} integration steps (limit {})",
            length.control_steps,
            length.substeps,
            length.integration_steps(),
            sc.max_steps
        );
    }

    let _ = writeln!(out, "initial q (rad or m, base to tip)");
    for (i, arm) in truth.arms().iter().enumerate() {
        let off = truth.offset(i);
        let _ = writeln!(out, "  arm {} {}: {}", i + 1, arm.name(), list(&sc.q0[off..off + arm.dof()], 6));
    }
    let residual = init.truth.grasp_residual;
    let _ = writeln!(out, "grasp residual {:.3e} m, {:.3e} rad", residual.translation, residual.rotation);
    let (cond, estimate) = schur_condition(&init.truth);
    let _ = writeln!(out, "cond(A D⁻¹ Aᵀ) {cond:.4e} (Cholesky lower bound {estimate:.4e})");

    let _ = writeln!(out, "torques to hold at rest (one controller step; N·m or N)");
    for (i, arm) in truth.arms().iter().enumerate() {
        let off = truth.offset(i);
        let tau = &init.tau_hold.as_slice()[off..off + arm.dof()];
        let _ = writeln!(out, "  arm {} {}: {}{}", i + 1, arm.name(), list(tau, 3), effort_note(arm, tau));
    }
    let acc = &init.truth.object_acceleration;
    let _ = writeln!(
        out,
        "object acceleration under them {:.3e} m/s², {:.3e} rad/s² (truth model)",
        acc.fixed_rows::<3>(0).norm(),
        acc.fixed_rows::<3>(3).norm()
    );
    let w = &init.truth.wrenches;
    for i in 0..truth.k() {
        let f = w.fixed_rows::<3>(6 * i);
        let n = w.fixed_rows::<3>(6 * i + 3);
        let _ = writeln!(
            out,
            "  grasp {} wrench on the object: force {}, moment {}",
            i + 1,
            vector(f.as_slice(), "N"),
            vector(n.as_slice(), "N·m")
        );
    }

    let mut warnings = truth.warnings();
    if let Some(w) = sc.run_length(None).ok().and_then(|l| l.warning()) {
        warnings.push(w);
    }
    // The initial step succeeded (`init` holds its torque): it has a report.
    let over = init.controller.report().map_or(0, |r| r.limit_violations);
    if over > 0 {
        warnings.push(format!("{over} joint(s) need more torque than their effort limit just to hold the object"));
    }
    if warnings.is_empty() {
        let _ = writeln!(out, "warnings none");
    } else {
        let _ = writeln!(out, "warnings");
        for w in warnings {
            let _ = writeln!(out, "  {w}");
        }
    }
    out
}

fn describe_object(out: &mut String, sc: &Scenario) {
    let o = sc.truth.object();
    let i = o.inertia();
    let size = match o.box_size() {
        Some(b) => format!(", box {} × {} × {} m", num(b.x), num(b.y), num(b.z)),
        None => String::new(),
    };
    let _ = writeln!(
        out,
        "object {} kg{size}, inertia about the CoM (object axes) diag {} kg·m², start pose {}",
        num(o.mass()),
        short_list(&[i[(0, 0)], i[(1, 1)], i[(2, 2)]]),
        pose(&sc.start_pose)
    );
    let believed = sc.controller_model.object();
    if believed.mass() != o.mass() || believed.inertia() != o.inertia() {
        let _ = writeln!(
            out,
            "  the controller believes {} kg, inertia diag {} kg·m²",
            num(believed.mass()),
            short_list(&[believed.inertia()[(0, 0)], believed.inertia()[(1, 1)], believed.inertia()[(2, 2)]])
        );
    }
}

fn distribution(model: &ClosedChainModel) -> String {
    let d = model.distribution();
    let psi = match d.psi {
        NullBasis::Eq13 => "Ψ of eq. 13",
        NullBasis::Eq21 => "Ψ of eq. 21",
    };
    let post = if d.psi_post.is_some() { " times a constant matrix" } else { "" };
    let phi = match &d.phi {
        LoadDistribution::Shares(c) if d.psi == NullBasis::Eq21 && c.first() == Some(&1.0) => {
            "example 1 (arm 1 carries the load, eq. 21–24)".to_string()
        }
        LoadDistribution::Shares(c) => format!("example 2 (eq. 25–28), shares {}", short_list(c)),
        LoadDistribution::MoorePenrose => "example 3 (Moore–Penrose, eq. 29–31)".to_string(),
        LoadDistribution::Weighted { masses, .. } => {
            format!("weighted, non-squeezing: virtual masses {} kg", short_list(masses))
        }
        LoadDistribution::Beta(_) => "the β family of eq. 20".to_string(),
    };
    format!("{phi}; {psi}{post}")
}

fn internal_force(sc: &Scenario) -> String {
    match &sc.internal_force {
        InternalForce::Squeeze { newtons, i, j } => {
            format!("squeeze {} N between grasps {} and {}", num(*newtons), i + 1, j + 1)
        }
        InternalForce::Eps(e) if e.iter().all(|x| *x == 0.0) => "ε_d = 0".to_string(),
        InternalForce::Eps(e) => format!("ε_d = {}", list(e, 6)),
        InternalForce::Optimal(p) => {
            let cost = match &p.cost {
                Cost::Torque { .. } => "torque",
                Cost::Wrench { .. } => "wrench",
                Cost::Internal { .. } => "internal",
            };
            let limits = if p.torque_limits.is_some() { "with torque limits" } else { "without torque limits" };
            let contacts: usize = sc.contacts.iter().map(Vec::len).sum();
            format!("optimal ε_d at each step ({cost} cost, {limits}, {contacts} point contacts)")
        }
    }
}

/// cond(A D⁻¹ Aᵀ) from its eigenvalues, and the solver's lower bound, after forward dynamics.
fn schur_condition(truth: &TruthAtStart) -> (f64, f64) {
    let s = &truth.schur;
    let s = (s + s.transpose()) * 0.5;
    let eig = SymmetricEigen::new(s).eigenvalues;
    let (lo, hi) = (eig.min(), eig.max());
    let cond = if lo > 0.0 { hi / lo } else { f64::INFINITY };
    (cond, truth.schur_condition_estimate)
}

/// `, largest 34 % of its limit (shoulder_lift_joint)` when the arm has effort limits.
fn effort_note(arm: &ArmModel, tau: &[f64]) -> String {
    let worst = arm
        .joints()
        .iter()
        .zip(tau)
        .filter(|(j, _)| j.limits.effort.is_finite() && j.limits.effort > 0.0)
        .map(|(j, t)| (t.abs() / j.limits.effort, j.name.as_str()))
        .max_by(|a, b| a.0.total_cmp(&b.0));
    match worst {
        Some((ratio, name)) => format!("; largest {:.0} % of its limit ({name})", 100.0 * ratio),
        None => String::new(),
    }
}

fn pose(x: &Se3) -> String {
    let (xyz, rpy) = xyz_rpy(x);
    format!("xyz {} m, rpy {} rad", short_list(&xyz), short_list(&rpy))
}

/// `[a, b, c]`, each to 6 significant digits in its shortest form; round-off (< 1e-12) shown as 0.
fn short_list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|&x| num(if x.abs() < 1e-12 { 0.0 } else { x })).collect();
    format!("[{}]", items.join(", "))
}

fn vector(v: &[f64], unit: &str) -> String {
    format!("{} {unit}", list(v, 4))
}

/// `[a, b, c]` with `decimals` after the point; tiny values (round-off) shown as 0.
fn list(v: &[f64], decimals: usize) -> String {
    let tiny = 0.5 * 10f64.powi(-(decimals as i32));
    let items: Vec<String> =
        v.iter().map(|&x| if x.abs() < tiny { "0".to_string() } else { format!("{x:.decimals$}") }).collect();
    format!("[{}]", items.join(", "))
}

#[cfg(test)]
#[allow(clippy::panic)]
mod tests {
    use super::*;

    #[test]
    fn lists_hide_round_off() {
        assert_eq!(list(&[1.0, -2.5e-17, 0.123456789], 3), "[1.000, 0, 0.123]");
        assert_eq!(short_list(&[-0.75, 3e-17, std::f64::consts::PI]), "[-0.75, 0, 3.14159]");
    }

    #[test]
    fn default_scenario_is_described_in_full() {
        let sc = scenario::load(None).unwrap_or_else(|e| panic!("{e}"));
        let init = Initial::evaluate(&sc).unwrap_or_else(|e| panic!("{e}"));
        let text = describe(&sc, &init, DEFAULT_LABEL);
        for key in ["arm 1 ", "arm 2 ", "object 3 kg", "grasp 2:", "distribution example 2", "squeeze 20 N"] {
            assert!(text.contains(key), "no '{key}' in:\n{text}");
        }
        for key in ["grasp residual", "cond(A D⁻¹ Aᵀ)", "torques to hold", "warnings"] {
            assert!(text.lines().any(|l| l.starts_with(key)), "no '{key}' line in:\n{text}");
        }
    }
}
