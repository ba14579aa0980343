//! The closed-chain model (report §2): `k ≥ 2` arms, one rigid object, one rigid grasp per arm,
//! gravity and the load distribution; immutable once built, with its block structure
//! ([`BlockStructure`], decided once from the distribution).
//!
//! `q`, `q̇`, `τ` are the arms' vectors concatenated in arm order (length `N = Σ N_i`).
//! The object pose is taken from arm 1's tool and grasp: `X_W_obj = X_W_tool1 · X_tool1_obj`.

use nalgebra::Vector3;

use crate::arm::model::ArmModel;
use crate::chain::distribution::{DistributionSpec, LoadDistribution};
use crate::chain::grasp::Grasp;
use crate::chain::object::RigidObject;
use crate::chain::structure::BlockStructure;
use crate::error::ModelError;

/// An immutable closed chain of `k ≥ 2` arms holding one object.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedChainModel {
    pub(super) arms: Vec<ArmModel>,
    pub(super) object: RigidObject,
    pub(super) grasps: Vec<Grasp>,
    pub(super) gravity: Vector3<f64>,
    pub(super) distribution: DistributionSpec,
    pub(super) offsets: Vec<usize>,
    pub(super) dof: usize,
    pub(super) structure: BlockStructure,
}

impl ClosedChainModel {
    /// Builds the chain. Each arm's gravity is replaced by `gravity`; grasp `i` belongs to arm `i`.
    pub fn new(
        arms: Vec<ArmModel>,
        object: RigidObject,
        grasps: Vec<Grasp>,
        gravity: Vector3<f64>,
        distribution: DistributionSpec,
    ) -> Result<Self, ModelError> {
        let k = arms.len();
        if k < 2 {
            return Err(ModelError::new("closed chain", format!("needs at least 2 arms, got {k}")));
        }
        if grasps.len() != k {
            return Err(ModelError::new(
                "closed chain",
                format!("needs one grasp per arm: {k} arms, {} grasps", grasps.len()),
            ));
        }
        if !gravity.iter().all(|g| g.is_finite()) {
            return Err(ModelError::new("gravity", "must be finite"));
        }
        distribution.validate(k)?;
        let arms = arms.iter().map(|a| a.with_gravity(gravity)).collect::<Result<Vec<_>, _>>()?;
        let mut offsets = Vec::with_capacity(k);
        let mut dof = 0;
        for a in &arms {
            if a.dof() < 6 {
                return Err(ModelError::new(
                    format!("arm '{}'", a.name()),
                    format!("has {} joints; a rigid grasp needs N_i ≥ 6 (report §2)", a.dof()),
                ));
            }
            offsets.push(dof);
            dof += a.dof();
        }
        let dofs: Vec<usize> = arms.iter().map(ArmModel::dof).collect();
        let structure = BlockStructure::new(&distribution, &dofs);
        Ok(Self { arms, object, grasps, gravity, distribution, offsets, dof, structure })
    }

    /// The same chain with another load distribution.
    pub fn with_distribution(&self, distribution: DistributionSpec) -> Result<Self, ModelError> {
        Self::new(self.arms.clone(), self.object.clone(), self.grasps.clone(), self.gravity, distribution)
    }

    /// The same chain with [`BlockStructure::dense`]: every arm's `Φ_i` treated as nonzero and
    /// `D` factored as one dense matrix, whatever the distribution. The results are the same to
    /// rounding; for comparisons and benchmarks of the structured path.
    pub fn without_block_structure(&self) -> Self {
        let dofs: Vec<usize> = self.arms.iter().map(ArmModel::dof).collect();
        Self { structure: BlockStructure::dense(&self.distribution, &dofs), ..self.clone() }
    }

    /// Number of arms `k`.
    pub fn k(&self) -> usize {
        self.arms.len()
    }
    /// Total joints `N = Σ N_i` (the report's `N₁₂` for k = 2).
    pub fn dof(&self) -> usize {
        self.dof
    }
    /// Number of rigid-grasp constraints and of internal-force coordinates: `6(k−1)`.
    pub fn constraint_dim(&self) -> usize {
        6 * (self.k() - 1)
    }
    /// The arms (gravity set to the chain's).
    pub fn arms(&self) -> &[ArmModel] {
        &self.arms
    }
    /// The held object.
    pub fn object(&self) -> &RigidObject {
        &self.object
    }
    /// The grasps, one per arm.
    pub fn grasps(&self) -> &[Grasp] {
        &self.grasps
    }
    /// Gravity, world axes.
    pub fn gravity(&self) -> &Vector3<f64> {
        &self.gravity
    }
    /// The load distribution.
    pub fn distribution(&self) -> &DistributionSpec {
        &self.distribution
    }
    /// Which arms carry load (`Φ_i ≢ 0`) and the diagonal blocks of `D` (eq. 43) that follow,
    /// decided from the distribution when the model is built; [`joint_space_model`](crate::chain::joint_space_model) and
    /// [`solve_after_model`](crate::chain::solve_after_model) skip what is zero by it.
    pub fn structure(&self) -> &BlockStructure {
        &self.structure
    }
    /// Index of arm `i`'s first joint in `q`.
    pub fn offset(&self, i: usize) -> usize {
        self.offsets[i]
    }

    /// Tool points in the object frame (constant: the grasps are rigid).
    pub fn grasp_points_in_object(&self) -> Vec<Vector3<f64>> {
        self.grasps.iter().map(|g| g.x_tool_object.inverse().translation).collect()
    }

    /// Warnings about the chosen distribution; today: Moore–Penrose with the CoM off the grasp
    /// centroid, which squeezes the object and changes with the length unit (DESIGN §4).
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        if matches!(self.distribution.phi, LoadDistribution::MoorePenrose) {
            let pts = self.grasp_points_in_object();
            let centroid = pts.iter().fold(Vector3::zeros(), |s, p| s + p) / pts.len() as f64;
            let spread = pts.iter().map(|p| (p - centroid).norm()).fold(0.0, f64::max);
            if centroid.norm() > 1e-9 * spread.max(1e-3) {
                out.push(format!(
                    "Moore–Penrose load distribution with the CoM {:.4} m off the grasp centroid: its \
                     motion-inducing wrenches squeeze the object and depend on the length unit; \
                     use the non-squeezing (weighted) distribution",
                    centroid.norm()
                ));
            }
        }
        out
    }
}
