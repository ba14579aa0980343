//! The `optimal` internal-force reference (issue 14, item 3): at every control step `ε_d` is
//! the optimal load distribution's `ε` ([`crate::chain::optimal`]) at the motion the law
//! commands, then tracked by eq. (69) like any `ε_d`.
//!
//! **Which motion.** The state's `(q, q̇)` and the joint acceleration the law commands,
//!
//! ```text
//! q̈_d = Γ τ_pˢ − (ΥȦ + ΓḂ) q̇            (N; the vector the law multiplies by D in eq. 66–67)
//! ```
//!
//! which is what the closed loop of eq. (68) realises with a perfect model: `Bq̈_d + Ḃq̇ = τ_pˢ`
//! (`ΓB`… `BΓ = I`, `BΥ = 0`), so the object acceleration is the commanded one, the first six
//! rows of `τ_pˢ` (feedforward `a_d` plus the PD terms, not `a_d` alone), and `Aq̈_d + Ȧq̇ = 0`
//! (`AΓ = 0`, `AΥ = I`), so `q̈_d` is consistent with the grasps as the program requires
//! (eq. 47). The program is posed on the controller's own model (its payload and grasps).
//!
//! **Fallback.** A step whose program is infeasible (or whose solver stops without an answer)
//! keeps the previous `ε_d` (zero before the first feasible step) and is counted
//! ([`crate::control::Controller::optimal_infeasible_steps`]).
//!
//! **Warm start.** The workspace lives in the controller, so each step's solve starts from the
//! previous step's answer ([`OptimalDistribution::set_warm_start`]; after an infeasible step,
//! and after [`crate::control::Controller::set_optimal`] builds a new workspace, the next
//! starts cold): along the pads scenario's run ≈ 8.6 iterations per step against ≈ 17.6 cold;
//! with rigid grasps (a QP in `ε` alone) one pass of the dense solver's active-set route per
//! step while the active set holds (`chain/optimal/dense.rs`).
//!
//! **Allocation.** A step of this kind runs the full joint-space model once more inside the
//! solve; with the dense solver's answer (every feasible program it converges on) the step
//! allocates nothing (`tests/tests/no_allocation.rs`). A step handed to clarabel allocates (see
//! [`crate::chain::optimal`]), an infeasible one freely.

use nalgebra::DVector;

use crate::chain::ClosedChainModel;
use crate::chain::optimal::{OptimalDistribution, OptimalStatus};

/// Solves the program at `(q, q̇, q̈_d)` and writes its `ε` into `eps_desired` when optimal;
/// returns false (and leaves `eps_desired` as it was) when the step falls back.
pub(super) fn optimal_eps(
    workspace: &mut OptimalDistribution,
    model: &ClosedChainModel,
    q: &[f64],
    qd: &[f64],
    qdd_d: &[f64],
    eps_desired: &mut DVector<f64>,
) -> bool {
    match workspace.solve(model, q, qd, qdd_d) {
        Ok(r) if r.status == OptimalStatus::Optimal => {
            eps_desired.copy_from(&r.eps);
            true
        }
        _ => false,
    }
}
