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
//! use cc_core::{ArmModel, ArmData, UrdfOptions, algo};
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
//! let g = algo::rnea::gravity_torques(&model, &mut data, &[0.0]).unwrap();
//! assert!(g[0].abs() < 1e-12);
//! // D = I_xx + m l² about the hinge.
//! let d = algo::crba::crba(&model, &mut data, &[0.3]).unwrap();
//! assert!((d[(0, 0)] - (0.01 + 2.0 * 0.25)).abs() < 1e-12);
//! ```

pub mod algo;
pub mod block_structure;
pub mod closed_chain;
pub mod control;
pub mod data;
pub mod distribution;
pub mod error;
pub mod grasp;
pub mod ik;
pub mod internal;
pub mod linalg;
#[cfg(feature = "mcap")]
pub mod log;
pub mod model;
pub mod object;
pub mod physical;
pub mod reduced;
#[cfg(feature = "scenario")]
pub mod run;
pub mod sample;
#[cfg(feature = "scenario")]
pub mod scenario;
pub mod sim;
pub mod spatial;
pub mod trajectory;
pub(crate) mod trig;
#[cfg(feature = "urdf")]
pub mod urdf;
#[cfg(feature = "urdf")]
pub mod urdf_document;

pub use closed_chain::{ClosedChainData, ClosedChainModel};
pub use data::ArmData;
pub use distribution::{DistributionSpec, LoadDistribution, NullBasis};
pub use error::{DynamicsError, InputError, ModelError};
pub use grasp::Grasp;
pub use model::{ArmModel, ArmParts, Frame, Joint, JointKind, JointLimits};
pub use object::RigidObject;
pub use physical::InertiaPolicy;
pub use spatial::{Force, Inertia, Motion, Se3, SpatialInertia};
#[cfg(feature = "urdf")]
pub use urdf::UrdfOptions;
