//! The least-violating answer of an infeasible program, in two solves:
//!
//! 1. **phase 1**: every constraint gets a slack `σ ≥ 0` — each nonneg row `aᵀz ≤ b + σ`, each
//!    cone `‖s₁..‖ ≤ s₀ + σ` (for a friction cone `‖f_t‖ ≤ μ f_n + σ`), each equality row
//!    `|aᵀz − b| ≤ σ⁺ + σ⁻` — and `Σσ` (N and N·m, unweighted) is minimised: `v*`;
//! 2. **phase 2**: the original cost is minimised under the same relaxed constraints with
//!    `Σσ ≤ v*(1 + 10⁻⁸) + 10⁻⁹`.
//!
//! Both build a fresh clarabel solver (they allocate): infeasible steps are the exception.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use crate::chain::optimal::error::OptimalError;
use crate::chain::optimal::program::{ConeKind, Program};

/// The least-violating `z` of `program` (its dense `A`, `b`, `P`, `q` as filled), `Σσ` and the
/// iterations of both phases.
pub(crate) fn least_violating(
    program: &Program,
    settings: &DefaultSettings<f64>,
) -> Result<(Vec<f64>, f64, u32), OptimalError> {
    let (n, a, b) = (program.n, &program.a, &program.b);
    // Slack count and the rows of the relaxed program.
    let mut ns = 0;
    for blk in &program.blocks {
        ns += match blk.kind {
            ConeKind::Zero => 2 * blk.len,
            ConeKind::Nonneg => blk.len,
            ConeKind::Soc => 1,
        };
    }
    let nv = n + ns;
    let mut t = Triplets::default();
    // Nonneg part: relaxed equalities and inequalities, σ ≥ 0, the budget row (phase 2).
    let mut sigma = n;
    for blk in program.blocks.iter().filter(|b| b.kind != ConeKind::Soc) {
        for r in blk.start..blk.start + blk.len {
            let signs: &[f64] = if blk.kind == ConeKind::Zero { &[1.0, -1.0] } else { &[1.0] };
            for &sg in signs {
                let mut it = (0..n).map(|j| (j, sg * a[(r, j)])).chain(std::iter::once((sigma, -1.0)));
                t.push(&mut it, sg * b[r]);
                sigma += 1;
            }
        }
    }
    for s in n..nv {
        t.push(&mut std::iter::once((s, -1.0)), 0.0);
    }
    let budget_row = t.row;
    t.push(&mut (n..nv).map(|s| (s, 1.0)), 0.0);
    let nonneg_rows = t.row;
    let mut cones = vec![SupportedConeT::NonnegativeConeT(nonneg_rows)];
    for blk in program.blocks.iter().filter(|b| b.kind == ConeKind::Soc) {
        for r in blk.start..blk.start + blk.len {
            let slack = (r == blk.start).then_some((sigma, -1.0));
            let mut it = (0..n).map(|j| (j, a[(r, j)])).chain(slack);
            t.push(&mut it, b[r]);
        }
        sigma += 1;
        cones.push(SupportedConeT::SecondOrderConeT(blk.len));
    }
    let Triplets { ri, ci, vals, rhs, row: m } = t;
    let a_rel = CscMatrix::new_from_triplets(m, nv, ri, ci, vals);

    // Phase 1: min Σσ (the budget row is made slack).
    let mut q1 = vec![0.0; nv];
    q1[n..].fill(1.0);
    let mut rhs1 = rhs.clone();
    let scale: f64 = 1.0 + b.iter().map(|v| v.abs()).sum::<f64>();
    rhs1[budget_row] = 1e3 * scale;
    let p1 = CscMatrix::zeros((nv, nv));
    let (x1, it1) = solve_once(&p1, &q1, &a_rel, &rhs1, &cones, settings)?;
    let v_star: f64 = x1[n..].iter().sum::<f64>().max(0.0);

    // Phase 2: min cost with Σσ ≤ v*(1 + 1e-8) + 1e-9.
    let c = program.c;
    let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..c {
        for i in 0..=j {
            pi.push(i);
            pj.push(j);
            pv.push(program.p[(i, j)]);
        }
    }
    let p2 = CscMatrix::new_from_triplets(nv, nv, pi, pj, pv);
    let mut q2 = vec![0.0; nv];
    q2[..n].copy_from_slice(&program.q);
    let mut rhs2 = rhs;
    rhs2[budget_row] = v_star * (1.0 + 1e-8) + 1e-9;
    let (x2, it2) = solve_once(&p2, &q2, &a_rel, &rhs2, &cones, settings)?;
    let v: f64 = x2[n..].iter().sum::<f64>().max(0.0);
    Ok((x2[..n].to_vec(), v, it1 + it2))
}

/// The relaxed constraint matrix as triplets, row by row, and its right-hand side.
#[derive(Default)]
struct Triplets {
    ri: Vec<usize>,
    ci: Vec<usize>,
    vals: Vec<f64>,
    rhs: Vec<f64>,
    row: usize,
}

impl Triplets {
    fn push(&mut self, coeffs: &mut dyn Iterator<Item = (usize, f64)>, bound: f64) {
        for (col, v) in coeffs {
            if v != 0.0 {
                self.ri.push(self.row);
                self.ci.push(col);
                self.vals.push(v);
            }
        }
        self.rhs.push(bound);
        self.row += 1;
    }
}

fn solve_once(
    p: &CscMatrix<f64>,
    q: &[f64],
    a: &CscMatrix<f64>,
    b: &[f64],
    cones: &[SupportedConeT<f64>],
    settings: &DefaultSettings<f64>,
) -> Result<(Vec<f64>, u32), OptimalError> {
    let mut solver = DefaultSolver::new(p, q, a, b, cones, settings.clone())
        .map_err(|_| OptimalError::Solver { status: "setup of the relaxed program failed" })?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            Ok((solver.solution.x.clone(), solver.solution.iterations))
        }
        other => Err(OptimalError::Solver { status: status_name(other) }),
    }
}

/// Clarabel's status as a static word.
pub(crate) fn status_name(s: SolverStatus) -> &'static str {
    match s {
        SolverStatus::Unsolved => "unsolved",
        SolverStatus::Solved => "solved",
        SolverStatus::PrimalInfeasible => "primal infeasible",
        SolverStatus::DualInfeasible => "dual infeasible",
        SolverStatus::AlmostSolved => "almost solved",
        SolverStatus::AlmostPrimalInfeasible => "almost primal infeasible",
        SolverStatus::AlmostDualInfeasible => "almost dual infeasible",
        SolverStatus::MaxIterations => "iteration limit",
        SolverStatus::MaxTime => "time limit",
        SolverStatus::NumericalError => "numerical error",
        SolverStatus::InsufficientProgress => "insufficient progress",
        SolverStatus::CallbackTerminated => "terminated by callback",
    }
}
