//! Optimal load distribution (issue 14; the report's second way to settle internal forces, §1
//! and after eq. 28): `ε` chosen by a convex program under joint-torque limits and friction
//! cones, instead of commanded.
//!
//! At a state `(q, q̇)` with joint accelerations `q̈` consistent with the grasps, the object's
//! motion fixes `Y` (eq. 4–5); every admissible wrench set is `f = ΦY + Ψε` (eq. 14, with the
//! chain's own `Φ`, `Ψ` and the levers `L_i` of eq. 7–8), `ε` (6(k−1)) free; the joint torques
//! are `τ = blockdiag(D_i)q̈ + C + Jᵀf` (eq. 2, each arm feels `−f_ci`). Everything is in world
//! axes; wrenches are `[f; n]` at the tool points.
//!
//! The program ([`program`](self) module docs list its rows) is over `z = [ε; x]`, `x` the
//! contact forces of the grasps given as point contacts:
//! - **cost** ([`Cost`]): `½Σ w_j τ_j²`, `½Σ_i(‖f_i‖² + ‖n_i‖²/ℓ²)` or `½‖ε − ε_ref‖²`;
//! - **constraints**: `|τ_j| ≤ τ_max,j`; per grasp ([`GraspModel`]) rigid (optional `‖f‖`,
//!   `‖n‖` bounds) or point contacts ([`Contact`]) with `f_ci = Σ_j [f_j; (R_i p_j) × f_j]`,
//!   each `f_j` in its exact second-order Coulomb cone `‖f_j − (n·f_j)n‖ ≤ μ n·f_j`, with
//!   `min_normal ≤ n·f_j ≤ max_normal`; optional bounds on `ε`.
//!
//! A QP (rigid grasps) or an SOCP (contacts). Two interior points solve it, chosen per solve
//! by [`OptimalDistribution::solve`] ([`Backend`] says which answered):
//! - the **dense** one of this crate ([`dense`](self) module docs: Nesterov–Todd scaling,
//!   Mehrotra predictor–corrector, the Newton system reduced to a block-diagonal `M = P + GᵀW⁻²G`
//!   — one block for `ε`, one `3×3` per contact — factored by Householder QR of its square root
//!   and a small Schur complement over the contact balance rows, refined against the full system
//!   late in the iteration) answers every program it converges on, stopping at relative
//!   residuals and gap ≤ 10⁻¹⁰ and going on towards 10⁻¹³ while that makes progress;
//! - **clarabel** (sparse, homogeneous embedding) answers the rest: programs the dense solver
//!   finds infeasible (an infeasibility certificate in sight) or does not converge on. It
//!   certifies infeasibility, and then the answer is the least-violating one: phase 1
//!   minimises the sum of the slacks that make every constraint hold (`aᵀz ≤ b + σ`,
//!   `‖s₁..‖ ≤ s₀ + σ`, `|aᵀz − b| ≤ σ⁺ + σ⁻` for the contact balance; N and N·m, unweighted),
//!   phase 2 the cost with that sum held (to 10⁻⁸ relative), status
//!   [`OptimalStatus::Infeasible`]. Never a panic, never a NaN.
//!
//! `tests/tests/optimal_distribution.rs` solves 300 random problems both ways
//! ([`OptimalDistribution::use_clarabel_only`]): same status, every feasible one answered by
//! the dense solver, feasible and never above clarabel's objective.
//!
//! The controller's `optimal` internal-force reference solves this program at every step
//! ([`crate::control::InternalForceReference::Optimal`]); a run reports the friction margins of
//! declared contacts under the true wrenches ([`FrictionMargins`], the most favourable split of
//! a grasp wrench into its contact forces).
//!
//! **Allocation.** [`OptimalDistribution::new`] lays the program out once (its rows, cones,
//! sparsity pattern and the dense solver's blocks) and sizes every buffer; a solve the dense
//! solver answers allocates **nothing** (`tests/tests/no_allocation.rs`). A solve handed to
//! clarabel builds its solver at the first such call (it copies the data, orders and allocates
//! its KKT factorisation; one allocation per later call, in its timer bookkeeping), and an
//! infeasible one builds two fresh solvers for the relaxed programs and allocates freely.
//!
//! **Warm start.** [`OptimalDistribution::solve`] starts the dense solver from the previous
//! answer when the previous solve was answered by it (an optimum of this workspace's program
//! layout): the point pushed back into the cone interior with a modest complementarity
//! ([`dense`](self) module docs), the cold start as the fallback when that iteration does not
//! converge, so the answer is the same optimum to the solver's tolerances.
//! [`OptimalResult::warm_started`] says which start gave it, [`OptimalResult::iterations`]
//! counts both; [`OptimalDistribution::set_warm_start`]`(false)` makes every solve start cold
//! and [`OptimalDistribution::reset_warm_start`] the next one. Clarabel always starts from its
//! own central point. Tests: warm against cold along the pads scenario's closed-loop run
//! (across active-set changes, an infeasible program and a reset) and between unrelated
//! states (`tests/tests/optimal_distribution.rs`), and on a synthetic sequence (dense.rs).

mod dense;
mod error;
mod friction_margin;
mod problem;
mod program;
mod relaxed;
mod result;
mod solve;

pub use error::OptimalError;
pub use friction_margin::FrictionMargins;
pub(crate) use problem::validate_contact;
pub use problem::{Contact, Cost, GraspModel, OptimalProblem, parallel_jaw_pads};
pub use program::Constraint;
pub use result::{OptimalResult, OptimalStatus, SolveRoute};
pub use solve::{Backend, OptimalDistribution, contacts_per_grasp};
