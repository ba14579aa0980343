//! # cc-core
//!
//! Dynamics of two (or more) serial arms rigidly holding one object: the method of
//! M. A. Unseren, *ORNL/TM-13429* (1997) — dynamic load distribution, the closed-chain
//! joint-space and reduced-order models, and decoupled position / internal-force control.
//!
//! This crate is the Rust core of `closedchain`. Its single-arm layer follows Pinocchio's
//! model/data split: an immutable [`ArmModel`] (from a URDF or from parts) and an [`ArmData`]
//! workspace sized once; every algorithm writes into the data and allocates nothing.
//!
//! Conventions (see `docs/notation.md`): SI units; 6-vectors linear first (`[v; ω]`, `[f; n]`);
//! Jacobians in world axes at the tool point; gravity a world vector, default `(0, 0, −9.81)`.
//!
//! ```
//! use cc_core::{ArmModel, ArmData, UrdfOptions};
//! let xml = r#"<robot name="pendulum">
//!   <link name="base"/>
//!   <link name="arm"><inertial><origin xyz="0 0 -0.5"/><mass value="2"/>
//!     <inertia ixx="0.01" iyy="0.01" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
//!   <joint name="hinge" type="continuous"><parent link="base"/><child link="arm"/>
//!     <axis xyz="1 0 0"/></joint>
//! </robot>"#;
//! let model = ArmModel::from_urdf_str(xml, "arm", &UrdfOptions::default()).unwrap();
//! let mut data = ArmData::new(&model);
//! // Hanging straight down, gravity exerts no torque.
//! let g = cc_core::gravity_torques(&model, &mut data, &[0.0]).unwrap();
//! assert!(g[0].abs() < 1e-12);
//! // D = I_xx + m l² about the hinge.
//! let d = cc_core::crba(&model, &mut data, &[0.3]).unwrap();
//! assert!((d[(0, 0)] - (0.01 + 2.0 * 0.25)).abs() < 1e-12);
//! ```

//! ## Layers
//!
//! One folder a layer, each building only on those above it in this list; one file a concept
//! of the report (see `docs/architecture.md` for the picture and the data flow of one control
//! step and one simulation step):
//!
//! | module | report | what it owns |
//! |---|---|---|
//! | [`spatial`] | — | spatial algebra: [`Motion`], [`Force`], [`SpatialInertia`], [`Se3`] |
//! | [`arm`] | eq. 1–2 | one arm: [`ArmModel`], [`ArmData`], URDF, FK, RNEA, CRBA, `J_iw`, `J̇q̇`, IK |
//! | [`chain`] | §2–5, eq. 4–51 | object, grasps, load distribution, the joint-space model, forward dynamics |
//! | [`reduced`] | §6, eq. 52–65 | pseudovelocities `ν = Bq̇`, `Γ`, `Υ`, the reduced-order model |
//! | [`control`] | §7, eq. 66–69 | the decoupled position / internal-force control law, object references |
//! | [`sim`] | DESIGN §5 | the simulator: integrators, stabilisation, energy |
//! | [`io`] | — | scenarios (TOML), runs, recorded samples, MCAP logs |
//!
//! The crate root re-exports what a user needs most: the model and data types of each layer
//! and the per-arm and closed-chain algorithms (`cc_core::rnea(&arm, &mut data, q, qd, qdd)`,
//! `cc_core::forward_dynamics(&chain, &mut data, q, qd, tau)`).

pub mod arm;
pub mod chain;
pub mod control;
pub mod error;
pub mod io;
pub(crate) mod math;
pub mod reduced;
pub mod sim;
pub mod spatial;
#[cfg(feature = "urdf")]
pub(crate) mod text_file;

#[cfg(feature = "urdf")]
pub use arm::UrdfOptions;
pub use arm::crba::crba;
pub use arm::jacobian::{jacobian, jdot_qdot};
pub use arm::kinematics::forward_kinematics;
pub use arm::rnea::{gravity_torques, nle, rnea, rnea_with_tool_wrench};
pub use arm::{ArmData, ArmModel, ArmParts, Frame, InertiaPolicy, Joint, JointKind, JointLimits};
pub use chain::distribution::{DistributionSpec, LoadDistribution, NullBasis};
pub use chain::optimal::{OptimalDistribution, OptimalProblem};
pub use chain::{
    ClosedChainData, ClosedChainModel, Grasp, GraspLever, RigidObject, forward_dynamics, joint_space_model,
};
pub use control::Controller;
pub use error::{DynamicsError, InertiaError, InputError, ModelError};
pub use reduced::{ObjectTwist, Pseudovelocity, ReducedData};
pub use sim::Simulator;
pub use spatial::{Force, Inertia, Motion, Se3, SpatialInertia};

/// The crate README's example, compiled and run as a doc test.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
