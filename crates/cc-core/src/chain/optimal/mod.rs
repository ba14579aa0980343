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
//! A QP (rigid grasps) or an SOCP (contacts), solved by the interior-point solver of the
//! `clarabel` crate. When no `ε` meets the constraints the status is
//! [`OptimalStatus::Infeasible`] and the answer the least-violating one: phase 1 minimises the
//! sum of the slacks that make every constraint hold (`aᵀz ≤ b + σ`, `‖s₁..‖ ≤ s₀ + σ`,
//! `|aᵀz − b| ≤ σ⁺ + σ⁻` for the contact balance; N and N·m, unweighted), phase 2 the cost
//! with that sum held (to 10⁻⁸ relative). Never a panic, never a NaN.
//!
//! **Allocation.** [`OptimalDistribution::new`] lays the program out once (its rows, cones and
//! sparsity pattern) and sizes every buffer; the first solve builds the clarabel solver (which
//! copies the data, orders and allocates its KKT factorisation) and later solves refill it in
//! place (`update_P/q/A/b`, same pattern). After that a feasible solve makes **one** heap
//! allocation, inside clarabel's `solve()` (its timer bookkeeping, by reading clarabel 0.11.1),
//! measured by `tests/tests/no_allocation.rs`: a controller that calls it every step breaks
//! the no-allocation rule of the control step by that one allocation. An infeasible solve builds
//! two fresh solvers for the relaxed programs and allocates freely.
//!
//! The controller's `optimal` internal-force reference solves this program at every step
//! ([`crate::control::InternalForceReference::Optimal`]); a run reports the friction margins of
//! declared contacts under the true wrenches ([`FrictionMargins`], the most favourable split of
//! a grasp wrench into its contact forces).
//!
//! Warm start: none. An interior-point method starts from its own central point; the
//! workspace reuses the factorisation's ordering and the equilibration, not the previous answer.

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
pub use result::{OptimalResult, OptimalStatus};
pub use solve::{OptimalDistribution, contacts_per_grasp};
