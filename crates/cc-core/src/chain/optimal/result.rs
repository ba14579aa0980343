//! The answer of one optimal-distribution solve.

use nalgebra::{DVector, Vector3, Vector6};

use crate::chain::optimal::program::Constraint;

/// Whether the constraints could be met.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OptimalStatus {
    /// Every constraint holds and the cost is minimal.
    Optimal,
    /// No `ε` meets every constraint. The answer is the least-violating one: it minimises the
    /// sum of the violations (module docs), and among those, the cost.
    Infeasible,
}

impl OptimalStatus {
    /// `"optimal"` or `"infeasible"`.
    pub fn as_str(self) -> &'static str {
        match self {
            OptimalStatus::Optimal => "optimal",
            OptimalStatus::Infeasible => "infeasible",
        }
    }
}

/// Which method answered a solve: what a real-time user watches (the warm routes take one to
/// three factorisations, the interior point ~8–20 iterations).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolveRoute {
    /// The dense solver's active-set route (rigid grasps, warm): the equality-constrained QP on
    /// the previous answer's active set, `iterations` its passes.
    ActiveSet,
    /// The dense solver's face route (contacts, warm): Newton's method on the previous answer's
    /// face (which contacts slip, stick or carry nothing, which rows bind), `iterations` its
    /// Newton steps.
    Face,
    /// The dense solver's interior point, cold or warm from the previous answer (after a warm
    /// route that did not end in an optimum: its steps are counted in `iterations` too).
    InteriorPoint,
    /// Clarabel: infeasible programs (the least-violating answer) and what the dense solver did
    /// not converge on.
    Clarabel,
}

impl SolveRoute {
    /// `"active_set"`, `"face"`, `"interior_point"` or `"clarabel"`.
    pub fn as_str(self) -> &'static str {
        match self {
            SolveRoute::ActiveSet => "active_set",
            SolveRoute::Face => "face",
            SolveRoute::InteriorPoint => "interior_point",
            SolveRoute::Clarabel => "clarabel",
        }
    }
}

/// The chosen internal force and everything that follows from it (world axes).
#[derive(Debug, Clone, PartialEq)]
pub struct OptimalResult {
    /// Optimal, or infeasible with the least-violating answer.
    pub status: OptimalStatus,
    /// `ε` (6(k−1), eq. 9 with the chain's `Φ, Ψ`).
    pub eps: DVector<f64>,
    /// `f = ΦY + Ψε` (eq. 14), 6k: `f_ci = [f; n]` on the object at tool point i.
    pub wrenches: DVector<f64>,
    /// `τ = blockdiag(D_i) q̈ + C + Jᵀf` (eq. 2 stacked), N.
    pub tau: DVector<f64>,
    /// `Y` (eq. 4–5) at the given motion, at the CoM.
    pub y: Vector6<f64>,
    /// Per grasp, its contact forces on the object (empty for a rigid grasp).
    pub contact_forces: Vec<Vec<Vector3<f64>>>,
    /// The constraints that hold with equality (to 1e-6 relative), and, when infeasible, those
    /// violated. The contact balance of a contact grasp, always tight, is not listed.
    pub active: Vec<Constraint>,
    /// The cost at the answer.
    pub cost: f64,
    /// The sum of the violations (N, N·m; 0 when optimal).
    pub violation: f64,
    /// Iterations of the route that answered and of those tried before it: interior-point
    /// iterations (the dense solver's, plus clarabel's, all phases, when it answered), an
    /// active-set route's passes (one factorisation each; 1 while the active set holds), a face
    /// route's Newton steps (2–3 while the face holds).
    pub iterations: u32,
    /// Which method answered.
    pub route: SolveRoute,
    /// Whether the answer came from an iteration started at the previous answer (the dense
    /// solver's warm start, [`OptimalDistribution::set_warm_start`](super::OptimalDistribution::set_warm_start),
    /// or its active-set and face routes from the previous answer's active set or face); `false` for a cold start,
    /// a warm start that fell back to the cold one, and clarabel.
    pub warm_started: bool,
    /// Wall time of the solve (assembly + solver), seconds.
    pub solve_time: f64,
}

impl OptimalResult {
    pub(crate) fn new(k: usize, n: usize, contacts_per_grasp: &[usize], constraints: usize) -> Self {
        let c = 6 * (k - 1);
        Self {
            status: OptimalStatus::Optimal,
            eps: DVector::zeros(c),
            wrenches: DVector::zeros(6 * k),
            tau: DVector::zeros(n),
            y: Vector6::zeros(),
            contact_forces: contacts_per_grasp.iter().map(|&m| vec![Vector3::zeros(); m]).collect(),
            active: Vec::with_capacity(constraints),
            cost: f64::NAN,
            violation: 0.0,
            iterations: 0,
            route: SolveRoute::InteriorPoint,
            warm_started: false,
            solve_time: 0.0,
        }
    }
}
