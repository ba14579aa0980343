//! The workspace of the optimal load distribution and its solve.

use std::time::Instant;

use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus};
use nalgebra::{DMatrix, DVector, DVectorView, Matrix3, Vector6};

use crate::chain::joint_space::{ClosedChainData, joint_space_model};
use crate::chain::model::ClosedChainModel;
use crate::chain::optimal::dense::{Dense, Outcome};
use crate::chain::optimal::error::OptimalError;
use crate::chain::optimal::problem::{Cost, GraspModel, OptimalProblem};
use crate::chain::optimal::program::{ConeKind, Constraint, Program, StateTerms};
use crate::chain::optimal::relaxed::{least_violating, status_name};
use crate::chain::optimal::result::{OptimalResult, OptimalStatus, SolveRoute};
use crate::error::check_vector;
use crate::math::linalg::dot6;

/// Relative tolerance of a constraint reported active.
const ACTIVE_TOLERANCE: f64 = 1e-6;

/// The optimal load distribution of one chain and one problem: the program laid out once, its
/// buffers, a closed-chain workspace and the clarabel solver (built at the first solve, then
/// refilled in place with `update_P/q/A/b`).
pub struct OptimalDistribution {
    program: Program,
    chain: ClosedChainData,
    h: DMatrix<f64>,
    tau_a: DVector<f64>,
    phi_y: DVector<f64>,
    jt_phi_y: DVector<f64>,
    r_tool: Vec<Matrix3<f64>>,
    settings: DefaultSettings<f64>,
    solver: Option<DefaultSolver<f64>>,
    /// The dense interior point (`None` if the program does not split into its groups).
    dense: Option<Dense>,
    /// Only clarabel (the dense solver skipped), for comparisons.
    clarabel_only: bool,
    /// Whether a solve may start from the previous answer ([`OptimalDistribution::set_warm_start`]).
    warm_start: bool,
    /// Which solver gave the last answer.
    answered_by: Backend,
    result: OptimalResult,
}

/// A copy of the workspace without its solver: the copy builds its own clarabel solver at its
/// first solve (a controller that is cloned carries its optimal reference along).
impl Clone for OptimalDistribution {
    fn clone(&self) -> Self {
        Self {
            program: self.program.clone(),
            chain: self.chain.clone(),
            h: self.h.clone(),
            tau_a: self.tau_a.clone(),
            phi_y: self.phi_y.clone(),
            jt_phi_y: self.jt_phi_y.clone(),
            r_tool: self.r_tool.clone(),
            settings: self.settings.clone(),
            solver: None,
            dense: self.dense.clone(),
            clarabel_only: self.clarabel_only,
            warm_start: self.warm_start,
            answered_by: self.answered_by,
            result: self.result.clone(),
        }
    }
}

/// Which interior point answered a solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Backend {
    /// The dense, allocation-free solver of this crate (every feasible program it converges on).
    Dense,
    /// Clarabel: infeasible programs (with their least-violating answer), programs the dense
    /// solver did not converge on, or every program after [`OptimalDistribution::use_clarabel_only`].
    Clarabel,
}

impl std::fmt::Debug for OptimalDistribution {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OptimalDistribution")
            .field("variables", &self.program.n)
            .field("rows", &self.program.m)
            .field("solver_built", &self.solver.is_some())
            .finish()
    }
}

impl OptimalDistribution {
    /// Validates `problem` against `model` and lays out its program.
    pub fn new(model: &ClosedChainModel, problem: OptimalProblem) -> Result<Self, OptimalError> {
        problem.validate(model)?;
        let (k, n, c) = (model.k(), model.dof(), model.constraint_dim());
        let limits = problem.torque_limits.clone().unwrap_or_else(|| vec![f64::INFINITY; n]);
        let weights = problem.torque_weights(model);
        let program = Program::new(&problem, limits, weights, c, k);
        let per_grasp: Vec<usize> = (0..k).map(|i| program.contacts(i).len()).collect();
        let result = OptimalResult::new(k, n, &per_grasp, program.blocks.len());
        let settings = DefaultSettings::<f64> {
            verbose: false,
            presolve_enable: false,
            input_sparse_dropzeros: false,
            tol_gap_abs: 1e-10,
            tol_gap_rel: 1e-10,
            tol_feas: 1e-10,
            tol_ktratio: 1e-8,
            max_iter: 100,
            ..DefaultSettings::default()
        };
        let dense = Dense::new(&program);
        Ok(Self {
            program,
            chain: ClosedChainData::new(model),
            h: DMatrix::zeros(n, c),
            tau_a: DVector::zeros(n),
            phi_y: DVector::zeros(6 * k),
            jt_phi_y: DVector::zeros(n),
            r_tool: vec![Matrix3::identity(); k],
            settings,
            solver: None,
            dense,
            clarabel_only: false,
            warm_start: true,
            answered_by: Backend::Dense,
            result,
        })
    }

    /// Skips the dense solver and lets clarabel answer every solve (`true`), or routes as
    /// usual (`false`, the default): the comparison of the two in the tests.
    pub fn use_clarabel_only(&mut self, on: bool) {
        self.clarabel_only = on;
    }

    /// Lets each solve start from the previous answer when there is one (`true`, the default),
    /// or makes every solve start cold (`false`). A warm start is tried only when the previous
    /// solve was answered by the dense solver (so it is an optimum of a program of this
    /// workspace's layout, the one fixed by [`OptimalDistribution::new`]); when the warm-started
    /// iteration does not converge, the cold one runs, so the answer is the same optimum to the
    /// solver's tolerances either way ([`OptimalResult::warm_started`] says which start gave
    /// it, [`OptimalResult::iterations`] counts both).
    pub fn set_warm_start(&mut self, on: bool) {
        self.warm_start = on;
    }

    /// Forgets the previous answer: the next solve starts cold (then warm starts resume).
    pub fn reset_warm_start(&mut self) {
        if let Some(d) = self.dense.as_mut() {
            d.forget_warm_point();
        }
    }

    /// Which solver gave the last answer.
    pub fn answered_by(&self) -> Backend {
        self.answered_by
    }

    /// The problem being solved.
    pub fn problem(&self) -> &OptimalProblem {
        &self.program.problem
    }

    /// The answer of the last solve.
    pub fn result(&self) -> &OptimalResult {
        &self.result
    }

    /// The closed-chain workspace of the last solve (its joint-space model at `(q, q̇)`).
    pub fn chain_data(&self) -> &ClosedChainData {
        &self.chain
    }

    /// Sets `ε_ref` of the `"internal"` cost (length 6(k−1), finite); an error for another cost.
    pub fn set_eps_ref(&mut self, eps_ref: &[f64]) -> Result<(), OptimalError> {
        let c = self.program.c;
        match &mut self.program.problem.cost {
            Cost::Internal { eps_ref: e } => {
                check_vector("eps_ref", eps_ref, c)?;
                e.copy_from_slice(eps_ref);
                Ok(())
            }
            _ => Err(OptimalError::problem("eps_ref", "only the \"internal\" cost has a reference ε")),
        }
    }

    /// Chooses `ε` at the state `(q, q̇)` with joint accelerations `q̈` consistent with the
    /// grasps (`Aq̈ + Ȧq̇ = 0`, eq. 47).
    ///
    /// `Y` (eq. 4–5) comes from the object acceleration `ΦᵀJq̈ + (ΦᵀJ̇ + Φ̇ᵀJ)q̇` (eq. 41); every
    /// admissible wrench set is `f = ΦY + Ψε` (eq. 14, `L_i` of eq. 7–8 inside `Φ`, `Ψ`) and
    /// the joint torques `τ = blockdiag(D_i)q̈ + C + Jᵀf` (eq. 2). An infeasible problem returns
    /// [`OptimalStatus::Infeasible`] with the least-violating answer (module docs); an error only
    /// for bad input or a solver that stopped without an answer.
    pub fn solve(
        &mut self,
        model: &ClosedChainModel,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
    ) -> Result<&OptimalResult, OptimalError> {
        let start = Instant::now();
        let n = model.dof();
        if model.k() != self.r_tool.len() || n != self.tau_a.len() {
            return Err(OptimalError::problem("model", "is not the chain this workspace was built for"));
        }
        check_vector("qdd", qdd, n)?;
        joint_space_model(model, &mut self.chain, q, qd)?;
        self.state_terms(model, qdd);
        let terms = StateTerms {
            h: &self.h,
            tau_a: &self.tau_a,
            psi: &self.chain.dist.psi,
            phi_y: &self.phi_y,
            r_tool: &self.r_tool,
        };
        // The program's rows are these terms and the (validated) contacts' fixed numbers, so
        // finite terms make a finite A (checked so rather than A's every entry, which took a
        // tenth of a warm solve); b (with τ_a) and P are checked as filled.
        let all_finite = |x: &[f64]| x.iter().all(|v| v.is_finite());
        let terms_finite = all_finite(self.h.as_slice())
            && all_finite(self.phi_y.as_slice())
            && all_finite(self.chain.dist.psi.as_slice())
            && self.r_tool.iter().all(|r| all_finite(r.as_slice()));
        if terms_finite {
            self.program.fill(&terms);
        }
        if !(terms_finite && all_finite(&self.program.b) && all_finite(self.program.p.as_slice())) {
            return Err(OptimalError::Input(crate::error::InputError::NonFiniteResult {
                what: "optimal distribution",
            }));
        }

        // The dense solver answers every program it converges on; clarabel the rest (it
        // certifies infeasibility and computes the least-violating answer).
        let dense_outcome = match (&mut self.dense, self.clarabel_only) {
            (Some(d), false) => d.solve(&self.program, self.warm_start),
            (Some(d), true) => {
                d.forget_warm_point();
                Outcome::NotSolved("dense solver not used")
            }
            _ => Outcome::NotSolved("dense solver not used"),
        };
        let mut warm_started = false;
        let mut route = SolveRoute::Clarabel;
        let z: Vec<f64>;
        let (zs, iterations, violation, st) = match (dense_outcome, &self.dense) {
            (Outcome::Solved, Some(d)) => {
                self.answered_by = Backend::Dense;
                warm_started = d.warm_started;
                route = d.route;
                (d.z.as_slice(), d.iterations, 0.0, OptimalStatus::Optimal)
            }
            _ => {
                self.answered_by = Backend::Clarabel;
                let dense_iterations =
                    self.dense.as_ref().map_or(0, |d| if self.clarabel_only { 0 } else { d.iterations });
                let status = self.run_solver()?;
                match status {
                    SolverStatus::Solved | SolverStatus::AlmostSolved => {
                        let s = self.solver.as_ref().map(|s| (&s.solution.x, s.solution.iterations));
                        match s {
                            Some((x, it)) => (x.as_slice(), dense_iterations + it, 0.0, OptimalStatus::Optimal),
                            None => return Err(OptimalError::Solver { status: "unsolved" }),
                        }
                    }
                    SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                        let first = self.solver.as_ref().map_or(0, |s| s.solution.iterations);
                        let (x, v, it) = least_violating(&self.program, &self.settings)?;
                        z = x;
                        (z.as_slice(), dense_iterations + first + it, v, OptimalStatus::Infeasible)
                    }
                    other => return Err(OptimalError::Solver { status: status_name(other) }),
                }
            }
        };
        let psi = &self.chain.dist.psi;
        let res = &mut self.result;
        let c = self.program.c;
        res.status = st;
        res.iterations = iterations;
        res.warm_started = warm_started;
        res.route = route;
        res.violation = violation;
        res.eps.as_mut_slice().copy_from_slice(&zs[..c]);
        psi.mul_to(&res.eps, &mut res.wrenches);
        res.wrenches += &self.phi_y;
        self.h.mul_to(&res.eps, &mut res.tau);
        res.tau += &self.tau_a;
        for (i, forces) in res.contact_forces.iter_mut().enumerate() {
            if let Some(x0) = self.program.x_offset[i] {
                for (j, f) in forces.iter_mut().enumerate() {
                    f.copy_from_slice(&zs[x0 + 3 * j..x0 + 3 * j + 3]);
                }
            }
        }
        res.cost = self.program.cost_at(zs);
        res.active.clear();
        self.program.fill_slack(zs);
        for blk in &self.program.blocks {
            if blk.kind == ConeKind::Zero {
                continue;
            }
            let margin = self.program.margin(blk);
            let scale = 1.0 + self.program.b[blk.start].abs() + force_scale(&self.program, blk, zs);
            if margin <= ACTIVE_TOLERANCE * scale {
                res.active.push(blk.tag);
            }
        }
        res.y = self.chain.y;
        crate::error::check_result("optimal distribution: tau", res.tau.as_slice())?;
        res.solve_time = start.elapsed().as_secs_f64();
        Ok(&self.result)
    }

    /// Builds the solver at the first call, refills it afterwards; runs it.
    fn run_solver(&mut self) -> Result<SolverStatus, OptimalError> {
        self.program.fill_sparse();
        let p = &self.program;
        match &mut self.solver {
            Some(s) => {
                let ok = s
                    .update_P(&p.p_csc.nzval)
                    .and_then(|_| s.update_q(&p.q))
                    .and_then(|_| s.update_A(&p.a_csc.nzval))
                    .and_then(|_| s.update_b(&p.b));
                ok.map_err(|_| OptimalError::Solver { status: "data update refused" })?;
            }
            None => {
                let s = DefaultSolver::new(&p.p_csc, &p.q, &p.a_csc, &p.b, &p.cones, self.settings.clone())
                    .map_err(|_| OptimalError::Solver { status: "setup failed" })?;
                self.solver = Some(s);
            }
        }
        let s = self.solver.as_mut().ok_or(OptimalError::Solver { status: "unsolved" })?;
        s.solve();
        Ok(s.solution.status)
    }

    /// `Y`, `ΦY`, `H = JᵀΨ`, `τ_a = blockdiag(D_i)q̈ + C + JᵀΦY` and the tool rotations.
    fn state_terms(&mut self, model: &ClosedChainModel, qdd: &[f64]) {
        let cd = &mut self.chain;
        let qv = DVectorView::from_slice(qdd, qdd.len());
        let mut acc = Vector6::zeros();
        cd.phi_t_j.mul_to(&qv, &mut acc);
        acc += cd.object_bias;
        let y = cd.lambda * acc + cd.y_bias;
        cd.y = y;
        cd.object_acceleration = acc;
        cd.dist.phi.mul_to(&y, &mut self.phi_y);
        // H = JᵀΨ and JᵀΦY arm by arm (J is block-diagonal: arm i's rows of H are J_iᵀΨ_i).
        let rows = cd.dist.psi.nrows();
        let (psi, phi_y) = (cd.dist.psi.as_slice(), self.phi_y.as_slice());
        for (i, arm) in model.arms().iter().enumerate() {
            let off = model.offset(i);
            for (r, jc) in cd.arms[i].jacobian.as_slice().chunks_exact(6).enumerate().take(arm.dof()) {
                for (l, psi_l) in psi.chunks_exact(rows).enumerate() {
                    self.h[(off + r, l)] = dot6(jc, &psi_l[6 * i..6 * i + 6]);
                }
                self.jt_phi_y[off + r] = dot6(jc, &phi_y[6 * i..6 * i + 6]);
            }
        }
        for (i, arm) in model.arms().iter().enumerate() {
            let (off, ni) = (model.offset(i), arm.dof());
            let d = &cd.arms[i].mass_matrix;
            for r in 0..ni {
                let mut v = cd.c[off + r] + self.jt_phi_y[off + r];
                for s in 0..ni {
                    v += d[(r, s)] * qdd[off + s];
                }
                self.tau_a[off + r] = v;
            }
            self.r_tool[i] = cd.arms[i].o_m_tool.rotation;
        }
    }
}

/// The size of the force a cone bounds (for the activity test of a friction cone, whose `b` is 0).
fn force_scale(program: &Program, blk: &crate::chain::optimal::program::Block, z: &[f64]) -> f64 {
    match blk.tag {
        Constraint::Friction { grasp, contact } => {
            let x0 = program.x_offset[grasp].unwrap_or(0) + 3 * contact;
            (z[x0].powi(2) + z[x0 + 1].powi(2) + z[x0 + 2].powi(2)).sqrt()
        }
        _ => 0.0,
    }
}

/// Number of contacts of each grasp of a problem.
pub fn contacts_per_grasp(problem: &OptimalProblem) -> Vec<usize> {
    problem
        .grasps
        .iter()
        .map(|g| match g {
            GraspModel::Contacts(cs) => cs.len(),
            GraspModel::Rigid { .. } => 0,
        })
        .collect()
}
