//! The optimal load distribution (issue 14): the answer satisfies the grasp equations (`Lf = Y`,
//! eq. 7), the torques are the arms' own inverse dynamics (eq. 2), the constraints hold, the
//! unconstrained optimum has a zero gradient, infeasible problems give the least-violating
//! answer, repeated solves in place equal fresh ones, and bad input is a typed error.

use cc_core::chain::optimal::{
    Backend, Constraint, Contact, Cost, GraspModel, OptimalDistribution, OptimalError, OptimalProblem, OptimalStatus,
    SolveRoute,
};
use cc_core::chain::{ClosedChainData, ClosedChainModel, forward_dynamics};
use cc_core::{DistributionSpec, rnea_with_tool_wrench};
use cc_tests::Rng;
use cc_tests::chain::{chain_of, random_states};
use nalgebra::{DVector, Vector3, Vector6};

/// Random consistent `(q, q̇, q̈)`: `q̈` from forward dynamics under random torques.
fn states(model: &ClosedChainModel, count: usize, seed: u64) -> Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let mut data = ClosedChainData::new(model);
    let mut rng = Rng::new(seed ^ 0x5eed);
    random_states(model, count, seed)
        .into_iter()
        .map(|(q, qd)| {
            let tau = rng.vector(model.dof(), -5.0, 5.0);
            forward_dynamics(model, &mut data, &q, &qd, &tau).unwrap();
            let qdd = data.solution().unwrap().qdd().as_slice().to_vec();
            (q, qd, qdd)
        })
        .collect()
}

/// Parallel-jaw pads: two pads at tool y = ±4 cm pushing towards each other, four corners each.
fn pads(mu: f64, min_normal: f64) -> Vec<Contact> {
    let mut out = Vec::new();
    for side in [1.0, -1.0] {
        for (dx, dz) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
            let mut c =
                Contact::new(Vector3::new(0.015 * dx, 0.04 * side, 0.015 * dz), Vector3::new(0.0, -side, 0.0), mu);
            c.min_normal = min_normal;
            out.push(c);
        }
    }
    out
}

fn chains() -> Vec<ClosedChainModel> {
    vec![
        chain_of(&["ur5", "panda"], DistributionSpec::example2(vec![0.5, 0.5])),
        chain_of(&["ur5", "panda", "ur5"], DistributionSpec::example3()),
    ]
}

fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    let num: f64 = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt();
    let den: f64 = b.iter().map(|y| y * y).sum::<f64>().sqrt().max(1.0);
    num / den
}

/// `Σ L_i f_i = Y` (eq. 7) and `τ_i = RNEA_i(q̈_i) + J_iᵀ f_ci` (eq. 2) from the arms' own RNEA.
fn check_physics(model: &ClosedChainModel, solver: &OptimalDistribution, q: &[f64], qd: &[f64], qdd: &[f64]) {
    let res = solver.result();
    let l = &solver.chain_data().joint_space().unwrap().distribution().l;
    let lf = l * &res.wrenches;
    assert!(rel_err(lf.as_slice(), res.y.as_slice()) < 1e-10, "L f = Y: {lf} vs {}", res.y);
    for (i, arm) in model.arms().iter().enumerate() {
        let (off, n) = (model.offset(i), arm.dof());
        let mut ad = cc_core::ArmData::new(arm);
        let f = Vector6::from_column_slice(&res.wrenches.as_slice()[6 * i..6 * i + 6]);
        let tau = rnea_with_tool_wrench(arm, &mut ad, &q[off..off + n], &qd[off..off + n], &qdd[off..off + n], &f)
            .unwrap()
            .clone();
        let got = &res.tau.as_slice()[off..off + n];
        assert!(rel_err(got, tau.as_slice()) < 1e-10, "arm {i} torques {got:?} vs RNEA {tau}");
    }
}

#[test]
fn unconstrained_torque_optimum_has_zero_gradient_and_obeys_the_grasp_equations() {
    for model in chains() {
        let mut solver = OptimalDistribution::new(&model, OptimalProblem::new(&model)).unwrap();
        for (q, qd, qdd) in states(&model, 3, 11) {
            let res = solver.solve(&model, &q, &qd, &qdd).unwrap().clone();
            assert_eq!(res.status, OptimalStatus::Optimal);
            assert!(res.active.is_empty());
            check_physics(&model, &solver, &q, &qd, &qdd);
            // ∇ = ΨᵀJ W τ = A W τ = 0, W the default 1/τ_max² of the URDF limits.
            let w =
                DVector::from_vec(OptimalProblem::urdf_torque_limits(&model).iter().map(|l| 1.0 / (l * l)).collect());
            let a = solver.chain_data().joint_space().unwrap().a();
            let grad = a * res.tau.component_mul(&w);
            let scale = (a.abs() * res.tau.abs().component_mul(&w)).max();
            assert!(grad.amax() <= 1e-8 * scale, "gradient {grad} (scale {scale})");
        }
    }
}

#[test]
fn torque_limits_hold_and_bind() {
    let mut optimal = 0;
    for model in chains() {
        let unit = Cost::Torque { weights: Some(vec![1.0; model.dof()]) };
        let mut free_problem = OptimalProblem::new(&model);
        free_problem.cost = unit.clone();
        let mut free = OptimalDistribution::new(&model, free_problem).unwrap();
        for (q, qd, qdd) in states(&model, 2, 21) {
            let tau_free = free.solve(&model, &q, &qd, &qdd).unwrap().tau.clone();
            // Limits at 90 % of the free optimum's peak on its largest joint, elsewhere loose.
            let j_max = tau_free.iamax();
            let mut limits = vec![1e4; model.dof()];
            limits[j_max] = 0.9 * tau_free[j_max].abs();
            let mut problem = OptimalProblem::new(&model);
            problem.torque_limits = Some(limits.clone());
            problem.cost = unit.clone();
            let mut s = OptimalDistribution::new(&model, problem).unwrap();
            let res = s.solve(&model, &q, &qd, &qdd).unwrap().clone();
            if res.status == OptimalStatus::Optimal {
                optimal += 1;
                for (j, (t, l)) in res.tau.iter().zip(&limits).enumerate() {
                    assert!(t.abs() <= l * (1.0 + 1e-7), "joint {j}: |{t}| > {l}");
                }
                assert!(
                    res.active.iter().any(|c| matches!(c,
                        Constraint::TorqueUpper { joint } | Constraint::TorqueLower { joint } if *joint == j_max)),
                    "the tightened limit is active: {:?}",
                    res.active
                );
            } else {
                assert!(res.violation > 0.0);
            }
            check_physics(&model, &s, &q, &qd, &qdd);
        }
    }
    assert!(optimal >= 3, "only {optimal} of 4 limited problems were feasible");
}

#[test]
fn pad_contacts_keep_every_force_in_its_cone_and_sum_to_the_grasp_wrench() {
    for model in chains() {
        let k = model.k();
        let mut problem = OptimalProblem::new(&model);
        problem.grasps = vec![GraspModel::Contacts(pads(0.5, 2.0)); k];
        problem.cost = Cost::Wrench { length: 0.1 };
        let mut solver = OptimalDistribution::new(&model, problem).unwrap();
        for (q, qd, qdd) in states(&model, 2, 31) {
            let res = solver.solve(&model, &q, &qd, &qdd).unwrap().clone();
            assert_eq!(res.status, OptimalStatus::Optimal, "violation {}", res.violation);
            check_physics(&model, &solver, &q, &qd, &qdd);
            for i in 0..k {
                let rot = solver.chain_data().arms().unwrap()[i].o_m_tool.rotation;
                let mut sum = Vector6::zeros();
                for (ct, f) in pads(0.5, 2.0).iter().zip(&res.contact_forces[i]) {
                    let nw = rot * ct.normal;
                    let fn_ = nw.dot(f);
                    let ft = (f - nw * fn_).norm();
                    assert!(fn_ >= 2.0 * (1.0 - 1e-7), "normal {fn_}");
                    assert!(ft <= 0.5 * fn_ + 1e-7 * fn_.max(1.0), "friction {ft} > μ {fn_}");
                    let p = rot * ct.point;
                    let m = p.cross(f);
                    sum += Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z);
                }
                let fi = &res.wrenches.as_slice()[6 * i..6 * i + 6];
                assert!(rel_err(sum.as_slice(), fi) < 1e-8, "grasp {i}: Σ contacts {sum} vs {fi:?}");
            }
        }
    }
}

#[test]
fn infeasible_limits_give_the_least_violating_finite_answer() {
    let model = &chains()[0];
    let mut problem = OptimalProblem::new(model);
    problem.torque_limits = Some(vec![1e-3; model.dof()]);
    let mut solver = OptimalDistribution::new(model, problem).unwrap();
    for (q, qd, qdd) in states(model, 2, 41) {
        let res = solver.solve(model, &q, &qd, &qdd).unwrap().clone();
        assert_eq!(res.status, OptimalStatus::Infeasible);
        assert!(res.violation > 0.0 && res.violation.is_finite());
        assert!(res.tau.iter().chain(res.eps.iter()).all(|v| v.is_finite()));
        // Σ_j max(0, |τ_j| − limit) is the violation (the torque rows are the only ones).
        let v: f64 = res.tau.iter().map(|t| (t.abs() - 1e-3).max(0.0)).sum();
        assert!((v - res.violation).abs() <= 1e-6 * v, "Σ violations {v} vs {}", res.violation);
        check_physics(model, &solver, &q, &qd, &qdd);
    }
}

#[test]
fn solving_in_place_equals_a_fresh_workspace() {
    let model = &chains()[1];
    let mut problem = OptimalProblem::new(model);
    problem.grasps[0] = GraspModel::Contacts(pads(0.5, 1.0));
    problem.grasps[2] = GraspModel::Rigid { max_force: 200.0, max_moment: 30.0 };
    let mut reused = OptimalDistribution::new(model, problem.clone()).unwrap();
    for (q, qd, qdd) in states(model, 4, 51) {
        let a = reused.solve(model, &q, &qd, &qdd).unwrap().tau.clone();
        let mut fresh = OptimalDistribution::new(model, problem.clone()).unwrap();
        let b = fresh.solve(model, &q, &qd, &qdd).unwrap().tau.clone();
        assert!(rel_err(a.as_slice(), b.as_slice()) < 1e-7, "{a} vs {b}");
    }
}

#[test]
fn internal_cost_without_constraints_returns_the_reference() {
    let model = &chains()[0];
    let eps_ref: Vec<f64> = (0..6).map(|i| i as f64 - 2.5).collect();
    let mut problem = OptimalProblem::new(model);
    problem.cost = Cost::Internal { eps_ref: eps_ref.clone() };
    let mut solver = OptimalDistribution::new(model, problem).unwrap();
    let (q, qd, qdd) = states(model, 1, 61).remove(0);
    let res = solver.solve(model, &q, &qd, &qdd).unwrap();
    assert!(rel_err(res.eps.as_slice(), &eps_ref) < 1e-8, "{} vs {eps_ref:?}", res.eps);
    let mut upper = vec![f64::INFINITY; 6];
    upper[5] = 1.0;
    let mut problem = solver.problem().clone();
    problem.eps_upper = Some(upper);
    let mut bounded = OptimalDistribution::new(model, problem).unwrap();
    let res = bounded.solve(model, &q, &qd, &qdd).unwrap();
    assert!((res.eps[5] - 1.0).abs() < 1e-7 && (res.eps[0] - eps_ref[0]).abs() < 1e-7, "{}", res.eps);
    assert_eq!(res.active, vec![Constraint::EpsUpper { index: 5 }]);
}

#[test]
fn bad_input_is_a_typed_error_naming_the_entry() {
    let model = &chains()[0];
    let n = model.dof();
    let msg = |p: OptimalProblem| OptimalDistribution::new(model, p).unwrap_err().to_string();
    let mut p = OptimalProblem::new(model);
    p.torque_limits = Some(vec![1.0; n - 1]);
    assert!(msg(p).contains("torque_limits: expected length"));
    let mut p = OptimalProblem::new(model);
    let mut cs = pads(0.5, 0.0);
    cs[2].mu = -0.1;
    p.grasps[1] = GraspModel::Contacts(cs);
    let m = msg(p);
    assert!(m.contains("grasp 1 contact 2 mu") && m.contains("≥ 0"), "{m}");
    let mut p = OptimalProblem::new(model);
    let mut cs = pads(0.5, 0.0);
    cs[0].normal = Vector3::zeros();
    p.grasps[0] = GraspModel::Contacts(cs);
    assert!(msg(p).contains("grasp 0 contact 0 normal: has length 0"));
    let mut p = OptimalProblem::new(model);
    let mut cs = pads(0.5, 0.0);
    cs[1].normal = Vector3::new(0.0, 2.0, 0.0);
    p.grasps[0] = GraspModel::Contacts(cs);
    assert!(msg(p).contains("must be a unit vector"));
    let mut p = OptimalProblem::new(model);
    let mut cs = pads(0.5, 0.0);
    cs[3].point.x = f64::NAN;
    p.grasps[0] = GraspModel::Contacts(cs);
    assert!(msg(p).contains("grasp 0 contact 3 point"));
    let mut p = OptimalProblem::new(model);
    p.grasps.pop();
    assert!(msg(p).contains("grasps: expected one per arm"));
    let mut p = OptimalProblem::new(model);
    p.cost = Cost::Wrench { length: 0.0 };
    assert!(msg(p).contains("wrench cost length"));
    let mut p = OptimalProblem::new(model);
    p.eps_lower = Some(vec![1.0; 6]);
    p.eps_upper = Some(vec![0.0; 6]);
    assert!(msg(p).contains("eps bounds [0]"));
    let mut s = OptimalDistribution::new(model, OptimalProblem::new(model)).unwrap();
    let (q, qd, mut qdd) = states(model, 1, 71).remove(0);
    qdd[3] = f64::NAN;
    assert!(matches!(s.solve(model, &q, &qd, &qdd), Err(OptimalError::Input(_))));
    assert!(s.solve(model, &q, &qd, &qdd[..n - 1]).unwrap_err().to_string().contains("qdd: expected length"));
}

/// A random problem for `model`: cost, torque limits, grasp models and `ε` bounds drawn so that
/// some are feasible with active limits and cones, some infeasible.
fn random_problem(model: &ClosedChainModel, rng: &mut Rng, tau_free: &DVector<f64>) -> OptimalProblem {
    let (n, c) = (model.dof(), model.constraint_dim());
    let mut p = OptimalProblem::new(model);
    p.cost = match rng.next_u64() % 4 {
        0 => Cost::Torque { weights: None },
        1 => Cost::Torque { weights: Some(rng.vector(n, 0.1, 2.0)) },
        2 => Cost::Wrench { length: rng.uniform(0.05, 0.5) },
        _ => Cost::Internal { eps_ref: rng.vector(c, -20.0, 20.0) },
    };
    p.torque_limits = match rng.next_u64() % 5 {
        0 | 1 => None,
        2 => Some(OptimalProblem::urdf_torque_limits(model)),
        // Limits at a fraction of the free optimum's torques: binding, sometimes infeasible.
        _ => {
            let f = rng.uniform(0.5, 1.1);
            Some(tau_free.iter().map(|t| (f * t.abs()).max(0.5) + rng.uniform(0.0, 2.0)).collect())
        }
    };
    for g in p.grasps.iter_mut() {
        *g = match rng.next_u64() % 4 {
            0 => GraspModel::rigid(),
            1 => GraspModel::Rigid { max_force: rng.uniform(5.0, 60.0), max_moment: rng.uniform(0.5, 8.0) },
            _ => {
                let mut cs = pads(rng.uniform(0.2, 0.9), rng.uniform(0.0, 4.0));
                if rng.next_u64() % 2 == 0 {
                    for ct in cs.iter_mut() {
                        ct.max_normal = ct.min_normal + rng.uniform(5.0, 60.0);
                    }
                }
                GraspModel::Contacts(cs)
            }
        };
    }
    if rng.next_u64() % 4 == 0 {
        let lo = rng.vector(c, -40.0, -2.0);
        p.eps_upper = Some(lo.iter().map(|l| l + rng.uniform(4.0, 60.0)).collect());
        p.eps_lower = Some(lo);
    }
    p
}

/// The largest violation of `problem`'s constraints by `res` (N, N·m), relative to the bound.
fn worst_violation(
    problem: &OptimalProblem,
    solver: &OptimalDistribution,
    res: &cc_core::chain::optimal::OptimalResult,
) -> f64 {
    let mut worst: f64 = 0.0;
    let mut viol = |v: f64, scale: f64| worst = worst.max(v / scale.abs().max(1.0));
    if let Some(l) = &problem.torque_limits {
        for (t, l) in res.tau.iter().zip(l) {
            viol(t.abs() - l, *l);
        }
    }
    for (i, g) in problem.grasps.iter().enumerate() {
        let w = &res.wrenches.as_slice()[6 * i..6 * i + 6];
        match g {
            GraspModel::Rigid { max_force, max_moment } => {
                viol((w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt() - max_force, *max_force);
                viol((w[3] * w[3] + w[4] * w[4] + w[5] * w[5]).sqrt() - max_moment, *max_moment);
            }
            GraspModel::Contacts(cs) => {
                let rot = solver.chain_data().arms().unwrap()[i].o_m_tool.rotation;
                for (ct, f) in cs.iter().zip(&res.contact_forces[i]) {
                    let nw = rot * ct.normal;
                    let fn_ = nw.dot(f);
                    viol((f - nw * fn_).norm() - ct.mu * fn_, fn_);
                    viol(ct.min_normal - fn_, ct.min_normal);
                    viol(fn_ - ct.max_normal, ct.max_normal);
                }
            }
        }
    }
    for (l, e) in res.eps.iter().enumerate() {
        if let Some(u) = &problem.eps_upper {
            viol(e - u[l], u[l]);
        }
        if let Some(lo) = &problem.eps_lower {
            viol(lo[l] - e, lo[l]);
        }
    }
    worst
}

/// Whether a second-order cone (friction, or a rigid force or moment bound) is active.
fn cone_active(res: &cc_core::chain::optimal::OptimalResult) -> bool {
    res.active
        .iter()
        .any(|c| matches!(c, Constraint::Friction { .. } | Constraint::MaxForce { .. } | Constraint::MaxMoment { .. }))
}

/// The dense interior point and clarabel (the two routes of `solve`) agree on random problems:
/// feasible ones with active torque limits, friction cones, normal-force, wrench and `ε`
/// bounds, and infeasible ones. Every feasible problem is answered by the dense solver, every
/// infeasible one by clarabel (its certificate, then the least-violating answer); the status is
/// the same, the objective agrees to 1e-9 relative (plus the solvers' absolute gap tolerance,
/// 1e-10), the dense answer meets every constraint (1e-9 relative) and its objective is never
/// above clarabel's. The torques agree to 1e-7 relative when no second-order cone is active;
/// with one active, clarabel stops (at its 1e-10 gap) with torques up to ~7e-6 off the
/// dense solver's tighter answer (which has the lower objective, feasible): there they are
/// compared at 1e-5, and the count of those above 1e-7 is printed.
#[test]
fn dense_solver_and_clarabel_agree_on_random_problems() {
    let mut rng = Rng::new(0xD15EA5E);
    let (mut total, mut infeasible, mut dense, mut friction, mut cones, mut loose) = (0, 0, 0, 0, 0, 0);
    let (mut above, mut worst_above) = (0, 0.0f64);
    for model in chains() {
        let mut free = OptimalDistribution::new(&model, OptimalProblem::new(&model)).unwrap();
        for (q, qd, qdd) in states(&model, 50, 81) {
            let tau_free = free.solve(&model, &q, &qd, &qdd).unwrap().tau.clone();
            for _ in 0..3 {
                let problem = random_problem(&model, &mut rng, &tau_free);
                let mut auto = OptimalDistribution::new(&model, problem.clone()).unwrap();
                let mut reference = OptimalDistribution::new(&model, problem.clone()).unwrap();
                reference.use_clarabel_only(true);
                let a = auto.solve(&model, &q, &qd, &qdd).unwrap().clone();
                let b = reference.solve(&model, &q, &qd, &qdd).unwrap().clone();
                assert_eq!(reference.answered_by(), Backend::Clarabel);
                assert_eq!(a.status, b.status, "status (violation {} vs {})", a.violation, b.violation);
                let tol = 1e-9 * b.cost.abs() + 1e-10;
                let e = rel_err(a.tau.as_slice(), b.tau.as_slice());
                total += 1;
                match a.status {
                    OptimalStatus::Optimal => {
                        assert_eq!(auto.answered_by(), Backend::Dense, "a feasible problem left to clarabel");
                        dense += 1;
                        check_physics(&model, &auto, &q, &qd, &qdd);
                        let v = worst_violation(&problem, &auto, &a);
                        assert!(v <= 1e-9, "dense answer violates a constraint by {v:e}");
                        // Equal to 1e-9, or clarabel stopped above the dense (feasible) optimum.
                        assert!(a.cost <= b.cost + tol, "dense objective {} above clarabel's {}", a.cost, b.cost);
                        if b.cost - a.cost > tol {
                            above += 1;
                            worst_above = worst_above.max((b.cost - a.cost) / b.cost.abs());
                        }
                        if a.active.iter().any(|c| matches!(c, Constraint::Friction { .. })) {
                            friction += 1;
                        }
                        if cone_active(&a) || cone_active(&b) {
                            cones += 1;
                            loose += usize::from(e > 1e-7);
                            assert!(e <= 1e-5, "τ {e:e} with a cone active: {} vs {}", a.tau, b.tau);
                        } else {
                            assert!(e <= 1e-7, "τ {e:e}: {} vs {}", a.tau, b.tau);
                        }
                    }
                    OptimalStatus::Infeasible => {
                        assert_eq!(auto.answered_by(), Backend::Clarabel);
                        assert!((a.cost - b.cost).abs() <= tol, "cost {} vs {}", a.cost, b.cost);
                        assert!(e <= 1e-7, "τ {e:e}: {} vs {}", a.tau, b.tau);
                        infeasible += 1;
                    }
                }
            }
        }
    }
    eprintln!(
        "{total} problems: {dense} feasible, all by the dense solver ({friction} with a friction cone active, \
         {cones} with a second-order cone active, {loose} of them with τ from clarabel > 1e-7 off; clarabel's \
         objective above the dense one by more than 1e-9 in {above}, at most {worst_above:.1e} relative), \
         {infeasible} infeasible"
    );
    assert!(infeasible >= 30 && dense >= 150 && friction >= 30, "{total} {dense} {friction} {infeasible}");
}

/// Warm and cold answers agree as the dense solver's answers and clarabel's do in
/// `dense_solver_and_clarabel_agree_on_random_problems`: the status, the cost to 1e-9 relative
/// (plus the absolute gap tolerance 1e-10), and τ, ε to 1e-7 relative (1e-5 with a second-order
/// cone active, where a 1e-10 gap leaves τ that loose); returns τ's relative difference.
fn assert_same_answer(a: &cc_core::chain::optimal::OptimalResult, b: &cc_core::chain::optimal::OptimalResult) -> f64 {
    assert_eq!(a.status, b.status);
    assert!((a.cost - b.cost).abs() <= 1e-9 * b.cost.abs() + 1e-10, "cost {} vs {}", a.cost, b.cost);
    let tol = if cone_active(a) || cone_active(b) { 1e-5 } else { 1e-7 };
    let (e_tau, e_eps) = (rel_err(a.tau.as_slice(), b.tau.as_slice()), rel_err(a.eps.as_slice(), b.eps.as_slice()));
    assert!(e_tau <= tol && e_eps <= tol, "τ {e_tau:e}, ε {e_eps:e}: {} vs {}", a.tau, b.tau);
    e_tau
}

/// Solves `problem` along `states` twice — warm-started (the default) and cold at every solve —
/// with 500× the acceleration (an infeasible program) at index `infeasible` and
/// `reset_warm_start` before index `reset`; the (warm, cold) answers in order, each pair with
/// the same status.
fn warm_and_cold_along(
    model: &ClosedChainModel,
    problem: OptimalProblem,
    states: &[cc_core::io::run::RunState],
    infeasible: usize,
    reset: usize,
) -> Vec<(cc_core::chain::optimal::OptimalResult, cc_core::chain::optimal::OptimalResult)> {
    let mut warm = OptimalDistribution::new(model, problem.clone()).unwrap();
    let mut cold = OptimalDistribution::new(model, problem).unwrap();
    cold.set_warm_start(false);
    let mut out = Vec::with_capacity(states.len());
    for (k, s) in states.iter().enumerate() {
        let qdd: Vec<f64> = s.qdd.iter().map(|v| if k == infeasible { 500.0 * v } else { *v }).collect();
        if k == reset {
            warm.reset_warm_start();
        }
        let a = warm.solve(model, &s.q, &s.qd, &qdd).unwrap().clone();
        let b = cold.solve(model, &s.q, &s.qd, &qdd).unwrap().clone();
        assert_eq!(a.status == OptimalStatus::Infeasible, k == infeasible, "step {k}");
        assert!(!b.warm_started);
        out.push((a, b));
    }
    out
}

/// Warm starts along the pads scenario's closed-loop run (`io::run::run_states`: the nearby
/// programs a 500 Hz controller solves, here every 12th of the 6 s run so that the friction cones and
/// normal-force bounds change activity) give the cold answers, with an infeasible program (500×
/// the acceleration) in between and after `reset_warm_start`: every solve after an optimal one
/// starts warm and converges so, the one after an infeasible one or a reset starts cold, and the
/// warm starts take fewer iterations in total.
#[test]
fn warm_starts_along_a_controlled_run_give_the_cold_answers() {
    let sc = cc_core::io::scenario::Scenario::from_file(cc_tests::repo_root().join("scenarios/heavy_box_pads.toml"))
        .unwrap();
    let model = &sc.truth;
    let problem = sc.internal_force.optimal_problem().unwrap().clone();
    let states: Vec<_> = cc_core::io::run::run_states(&sc, 3000).unwrap().into_iter().step_by(12).collect();
    let (mut it_warm, mut it_cold, mut changes, mut worst) = (0, 0, 0, 0.0f64);
    let (mut face, mut face_steps) = (0usize, 0u32);
    let mut previous: Option<&cc_core::chain::optimal::OptimalResult> = None;
    let pairs = warm_and_cold_along(model, problem, &states, 100, 180);
    for (k, (a, b)) in pairs.iter().enumerate() {
        worst = worst.max(assert_same_answer(a, b));
        let after_optimal = previous.is_some_and(|p| p.status == OptimalStatus::Optimal) && k != 180;
        assert_eq!(a.warm_started, after_optimal && k != 100, "step {k}");
        assert_eq!(b.route, if k == 100 { SolveRoute::Clarabel } else { SolveRoute::InteriorPoint }, "step {k}");
        if let Some(p) = previous {
            changes += usize::from(p.active != a.active);
        }
        if a.route == SolveRoute::Face {
            face += 1;
            face_steps += a.iterations;
        }
        it_warm += a.iterations;
        it_cold += b.iterations;
        previous = Some(a);
    }
    eprintln!(
        "{} solves: {it_warm} iterations warm, {it_cold} cold; {face} by the face route in {face_steps} Newton steps; \
         {changes} active-set changes; τ at most {worst:.1e} apart",
        states.len()
    );
    assert!(changes >= 5, "{changes} active-set changes");
    assert!(2 * it_warm < 2 * it_cold - it_cold / 4, "{it_warm} iterations warm against {it_cold} cold");
    // Every warm solve whose face held takes the face route; a face change falls back.
    assert!(face + changes + 4 >= states.len(), "{face} face-route solves, {changes} face changes");
    assert!(face_steps as usize <= 5 * face, "{face_steps} Newton steps in {face} face-route solves");
}

/// A warm start from an unrelated program (random states of the 2- and 3-arm chains one after
/// the other, pads with torque limits) still gives the cold answer: it converges from there or
/// falls back to the cold solve (`warm_started` false, both runs' iterations counted), and
/// the warm starts cost no more iterations in total.
#[test]
fn warm_starts_between_unrelated_states_give_the_cold_answers() {
    for model in chains() {
        let mut problem = OptimalProblem::new(&model);
        problem.torque_limits = Some(OptimalProblem::urdf_torque_limits(&model));
        problem.grasps = vec![GraspModel::Contacts(pads(0.5, 1.0)); model.k()];
        let mut warm = OptimalDistribution::new(&model, problem.clone()).unwrap();
        let mut cold = OptimalDistribution::new(&model, problem).unwrap();
        cold.set_warm_start(false);
        let (mut started, mut it_warm, mut it_cold) = (0, 0, 0);
        let list = states(&model, 40, 7);
        for (q, qd, qdd) in &list {
            let a = warm.solve(&model, q, qd, qdd).unwrap().clone();
            let b = cold.solve(&model, q, qd, qdd).unwrap().clone();
            assert_same_answer(&a, &b);
            started += usize::from(a.warm_started);
            it_warm += a.iterations;
            it_cold += b.iterations;
        }
        eprintln!(
            "{} arms: {started} of {} converged warm; {it_warm} iterations against {it_cold} cold",
            model.k(),
            list.len()
        );
        assert!(it_warm <= it_cold, "{it_warm} iterations warm against {it_cold} cold");
    }
}

/// With rigid grasps (a QP in ε alone) the warm solves along the pads scenario's run take the
/// dense solver's active-set route (one pass while the active set holds) and give the cold
/// interior point's answers, with torque limits low enough to bind and let go along the run,
/// an infeasible program in between and a reset (after each, a cold start).
#[test]
fn the_active_set_route_along_a_run_gives_the_cold_answers() {
    let sc = cc_core::io::scenario::Scenario::from_file(cc_tests::repo_root().join("scenarios/heavy_box_pads.toml"))
        .unwrap();
    let model = &sc.truth;
    let mut problem = sc.internal_force.optimal_problem().unwrap().clone();
    problem.grasps = vec![GraspModel::rigid(); model.k()];
    let limits: Vec<f64> = OptimalProblem::urdf_torque_limits(model).iter().map(|l| LIMIT_SHARE * l).collect();
    const LIMIT_SHARE: f64 = 0.33;
    problem.torque_limits = Some(limits);
    let states: Vec<_> = cc_core::io::run::run_states(&sc, 3000).unwrap().into_iter().step_by(4).collect();
    let (mut passes, mut warm_solves, mut binding, mut changes) = (0, 0, 0, 0);
    let mut last: &[_] = &[];
    // An infeasible program (500× the acceleration) at 300 and a reset at 500: the solve after
    // either starts cold (the interior point), then the route resumes.
    let pairs = warm_and_cold_along(model, problem, &states, 300, 500);
    for (k, (a, b)) in pairs.iter().enumerate() {
        assert_same_answer(a, b);
        assert_eq!(a.warm_started, ![0, 300, 301, 500].contains(&k), "step {k}");
        if a.warm_started {
            warm_solves += 1;
            passes += a.iterations;
        }
        binding += usize::from(!a.active.is_empty());
        changes += usize::from(a.active.as_slice() != last);
        last = &a.active;
    }
    eprintln!(
        "{} solves: {warm_solves} warm in {passes} passes; {binding} with a binding limit, {changes} active-set changes",
        states.len()
    );
    assert_eq!(warm_solves, states.len() - 4);
    assert!(passes as usize <= warm_solves + warm_solves / 4, "{passes} passes in {warm_solves} warm solves");
    assert!(binding >= 50 && changes >= 3, "{binding} solves with a binding limit, {changes} changes");
}

/// The warm routes on random problems of the 2- and 3-arm chains — every cost, torque limits
/// that bind, rigid grasps with force and moment bounds (cones in ε), pads with normal-force
/// bounds, ε bounds — along a smooth path of programs (forward dynamics under torques moving
/// step by step, so that q̈ stays consistent): each warm solve gives the cold solve's answer
/// (same status, cost to 1e-9, τ and ε as `assert_same_answer` compares), and most take the face
/// or active-set route, while faces change along the way.
#[test]
fn warm_routes_on_random_problems_along_a_path_give_the_cold_answers() {
    let mut rng = Rng::new(0xFACE);
    let (mut solves, mut routed, mut optimal) = (0, 0, 0);
    for model in chains() {
        let mut data = ClosedChainData::new(&model);
        let mut free = OptimalDistribution::new(&model, OptimalProblem::new(&model)).unwrap();
        for (q, qd, _) in states(&model, 12, 97) {
            let (tau0, dtau) = (rng.vector(model.dof(), -5.0, 5.0), rng.vector(model.dof(), -0.2, 0.2));
            let tau_at = |k: usize| -> Vec<f64> { tau0.iter().zip(&dtau).map(|(t, d)| t + k as f64 * d).collect() };
            let qdd0 = forward_dynamics(&model, &mut data, &q, &qd, &tau_at(0)).unwrap().qdd().as_slice().to_vec();
            let tau_free = free.solve(&model, &q, &qd, &qdd0).unwrap().tau.clone();
            let problem = random_problem(&model, &mut rng, &tau_free);
            let mut warm = OptimalDistribution::new(&model, problem.clone()).unwrap();
            let mut cold = OptimalDistribution::new(&model, problem).unwrap();
            cold.set_warm_start(false);
            for k in 0..30 {
                let qdd = forward_dynamics(&model, &mut data, &q, &qd, &tau_at(k)).unwrap().qdd().as_slice().to_vec();
                let a = warm.solve(&model, &q, &qd, &qdd).unwrap().clone();
                let b = cold.solve(&model, &q, &qd, &qdd).unwrap().clone();
                assert_same_answer(&a, &b);
                solves += 1;
                if a.status == OptimalStatus::Optimal {
                    optimal += 1;
                    routed += usize::from(matches!(a.route, SolveRoute::Face | SolveRoute::ActiveSet));
                }
            }
        }
    }
    eprintln!("{solves} solves along paths: {optimal} optimal, {routed} of them by the face or active-set route");
    assert!(optimal >= solves / 2 && routed >= optimal / 2, "{solves} solves, {optimal} optimal, {routed} routed");
}

/// The controller's solves start warm from its previous step's answer, and a layout-changing
/// call (`Controller::set_optimal` with rigid grasps instead of the pads: another program
/// layout, a new workspace) makes the next one start cold, with the same answer as a cold solve.
#[test]
fn the_controller_warm_starts_and_a_new_layout_starts_cold() {
    use cc_core::control::InternalForceReference;
    let sc = cc_core::io::scenario::Scenario::from_file(cc_tests::repo_root().join("scenarios/heavy_box_pads.toml"))
        .unwrap();
    let mut ctrl = sc.new_controller().unwrap();
    let qd = vec![0.0; sc.truth.dof()];
    let reference = sc.trajectory.sample(0.5);
    let mut started = Vec::new();
    let step = |ctrl: &mut cc_core::control::Controller| {
        ctrl.step_with(&sc.q0, &qd, &reference, InternalForceReference::Optimal, None, 2e-3).unwrap();
        ctrl.optimal_result().unwrap().clone()
    };
    for _ in 0..3 {
        started.push(step(&mut ctrl).warm_started);
    }
    let mut rigid = sc.internal_force.optimal_problem().unwrap().clone();
    rigid.grasps = vec![GraspModel::rigid(); sc.truth.k()];
    ctrl.set_optimal(rigid.clone()).unwrap();
    let after = step(&mut ctrl);
    started.push(after.warm_started);
    started.push(step(&mut ctrl).warm_started);
    assert_eq!(started, [false, true, true, false, true]);
    // Another new workspace of that layout at the same state: the same cold solve, bit for bit.
    ctrl.set_optimal(rigid).unwrap();
    let again = step(&mut ctrl);
    assert_eq!(again.eps, after.eps);
    assert!(!again.warm_started);
}
