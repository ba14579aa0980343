//! The closed-chain layer (report §2–5): k arms, one rigid object, rigid grasps.
//!
//! | file | report | computes |
//! |---|---|---|
//! | [`object`] | eq. 4–6 | the payload's Newton–Euler terms `Y`, `Λ`, `Ω_c` |
//! | [`grasp`] | eq. 7–8 | the rigid grasp and its lever `L_i`, `L_i⁻¹`, `L̇_i` ([`GraspLever`]) |
//! | [`distribution`] | eq. 9–31 | `M, S, Φ, Ψ` and rates: Examples 1–3, the β family, weighted |
//! | [`internal`] | §3, DESIGN §4 | internal loads in physical terms (split, projection, squeeze) |
//! | [`structure`] | eq. 43 | which arms carry load, the block structure of `D` it implies |
//! | `model.rs` | §2 | [`ClosedChainModel`], immutable |
//! | `joint_space.rs` | eq. 36–47 | [`ClosedChainData`] (the workspace) and [`joint_space_model`] |
//! | `results.rs` | eq. 36–50 | the typed results [`JointSpaceModel`], [`ForwardDynamics`]: only what a call computed |
//! | `forward_dynamics.rs` | eq. 47–51, 14 | [`forward_dynamics`] (the one entry point), the wrenches and their split, [`analysis_forms`] |
//! | `per_arm.rs` | eq. 43, 47–50 | its arm-by-arm strategy, chosen by [`BlockStructure::solves_per_arm`] |
//! | `grasp_error.rs` | DESIGN §5 | [`GraspError`]: how far apart the arms put the object |
//! | `derivatives.rs` | eq. 48, 14 | [`forward_dynamics_derivatives`]: `∂(q̈, ε, f)/∂(q, q̇, τ)` |
//! | `consistent_velocity.rs` | eq. 38 | [`consistent_velocity`]: q̇ projected onto null(A) |
//! | [`optimal`] | eq. 4–5, 7–8, 14 | the optimal load distribution: `ε` by a QP/SOCP under torque limits and friction cones |

mod consistent_velocity;
mod derivatives;
mod forward_dynamics;
mod grasp_error;
mod joint_space;
mod model;
mod per_arm;
mod results;

pub mod distribution;
pub mod grasp;
pub mod internal;
pub mod object;
pub mod optimal;
pub mod structure;

pub use consistent_velocity::consistent_velocity;
pub use derivatives::{ForwardDynamicsDerivatives, forward_dynamics_derivatives};
pub(crate) use forward_dynamics::shares_motion_wrenches;
pub use forward_dynamics::{
    AnalysisForms, Baumgarte, analysis_forms, forward_dynamics, forward_dynamics_stabilised, solve_after_model,
};
pub use grasp::{Grasp, GraspLever};
pub(crate) use grasp_error::grasp_error_from_vector;
pub use grasp_error::{GraspError, grasp_error_of, grasp_error_vector};
pub use joint_space::{ClosedChainData, joint_space_model};
pub(crate) use joint_space::{add_mass_matrix_times, joint_space_model_for_control};
pub use model::ClosedChainModel;
pub use object::RigidObject;
pub(crate) use per_arm::PerArmSolve;
pub use results::{ForwardDynamics, JointSpaceModel};
pub use structure::BlockStructure;
