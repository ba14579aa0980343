//! The single-arm layer (report eq. 1–2): the immutable [`ArmModel`] (built from parts or a
//! URDF), its [`ArmData`] workspace sized once, and the algorithms, one per file, each
//! `algorithm(model, data, inputs) -> result in data`:
//!
//! | file | computes |
//! |---|---|
//! | [`kinematics`] | forward kinematics, world inertias, frame poses |
//! | [`rnea`] | inverse dynamics `τ = D q̈ + C` (RNEA), `C_i` of eq. (2), gravity torques |
//! | [`rnea_derivatives`] | `∂τ/∂q`, `∂τ/∂q̇` of RNEA; derivatives of the tool twist and acceleration |
//! | [`crba`] | `D_i(q)` of eq. (2) (CRBA) |
//! | [`jacobian`] | `J_iw` (world axes, tool point), `J̇_i q̇_i`, `J̇_i` |
//! | [`energy`] | kinetic and potential energy |
//! | [`ik`] | damped least-squares inverse kinematics (assembling a chain from an object pose) |
//!
//! Every public function checks its inputs (length `N`, finite) and runs forward kinematics
//! itself, so it is safe to call alone. The `*_after_fk` forms skip both and are for callers that
//! have just run [`kinematics::forward_kinematics`] (the closed-chain model).

pub mod crba;
pub mod data;
pub mod energy;
pub mod ik;
pub mod jacobian;
pub mod kinematics;
pub mod model;
pub mod physical;
pub mod rnea;
pub mod rnea_derivatives;
#[cfg(feature = "urdf")]
pub mod urdf;
#[cfg(feature = "urdf")]
pub mod urdf_document;

pub use data::ArmData;
pub use model::{ArmModel, ArmParts, Frame, Joint, JointKind, JointLimits};
pub use physical::InertiaPolicy;
#[cfg(feature = "urdf")]
pub use urdf::UrdfOptions;
