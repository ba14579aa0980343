//! Closed chains for the tests: two (or three) shipped arms facing each other holding a box,
//! assembled by inverse kinematics at random object poses, with joint rates in null(A).

use std::f64::consts::PI;

use cc_core::arm::ik::{self, IkOptions};
use cc_core::arm::model::DEFAULT_GRAVITY;
use cc_core::chain::{ClosedChainData, ClosedChainModel, joint_space_model};
use cc_core::spatial::{rotation_about, rotation_from_rpy};
use cc_core::{ArmModel, DistributionSpec, Grasp, RigidObject, Se3};
use nalgebra::{DMatrix, DVector, Vector3};

use crate::{Rng, shipped};

/// The nominal object pose in the world.
pub fn nominal_object_pose() -> Se3 {
    Se3::new(rotation_about(&Vector3::z(), 0.0), Vector3::new(0.0, 0.0, 0.45))
}

/// Arm names → a chain of those arms, spaced around the object, each gripping a face whose
/// normal points at its base. Grasp i's tool z-axis points into the object.
pub fn chain_of(names: &[&str], distribution: DistributionSpec) -> ClosedChainModel {
    let k = names.len();
    let mut arms = Vec::new();
    let mut grasps = Vec::new();
    for (i, name) in names.iter().enumerate() {
        let yaw = 2.0 * PI * i as f64 / k as f64; // arm i stands at angle yaw + π around the object
        let dir = Vector3::new(yaw.cos(), yaw.sin(), 0.0); // from arm i's base toward the object
        let base = Se3::new(rotation_about(&Vector3::z(), yaw), -dir * 0.75);
        let arm: ArmModel = shipped(name).with_base_pose(base).unwrap();
        arms.push(arm);
        // Tool point on the object's face nearest the base, tool z pointing into the object and
        // 45° down (comfortable for both shipped arms, far from their joint limits).
        let r_obj_tool = rotation_about(&Vector3::z(), yaw)
            * rotation_from_rpy([0.0, 3.0 * PI / 4.0, 0.0])
            * rotation_about(&Vector3::z(), PI);
        let x_obj_tool = Se3::new(r_obj_tool, -dir * 0.15);
        grasps.push(Grasp::new(x_obj_tool.inverse()).unwrap());
    }
    let object = RigidObject::solid_box(3.0, Vector3::new(0.3, 0.3, 0.2)).unwrap();
    ClosedChainModel::new(arms, object, grasps, DEFAULT_GRAVITY, distribution).unwrap()
}

/// Joint vector that puts every tool at its grasp for object pose `x_w_obj`, by IK from `q0`.
pub fn assemble(model: &ClosedChainModel, x_w_obj: &Se3, q0: &[f64]) -> Vec<f64> {
    ik::assemble(model, x_w_obj, Some(q0), 0, &IkOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// The nominal configuration: for each arm, the IK solution at the nominal object pose that is
/// farthest from joint limits and singularities, over seeded random restarts.
pub fn nominal_configuration(model: &ClosedChainModel) -> Vec<f64> {
    ik::assemble(model, &nominal_object_pose(), None, 40, &IkOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// `q̇0` projected onto null(A): `q̇ = (I − Aᵀ(AAᵀ)⁻¹A) q̇0`.
pub fn consistent_velocity(
    model: &ClosedChainModel,
    data: &mut ClosedChainData,
    q: &[f64],
    rng: &mut Rng,
    scale: f64,
) -> Vec<f64> {
    let n = model.dof();
    let zero = vec![0.0; n];
    let a: DMatrix<f64> = joint_space_model(model, data, q, &zero).unwrap().a().clone();
    let v0 = DVector::from_vec(rng.vector(n, -scale, scale));
    let aat = &a * a.transpose();
    let y = aat.cholesky().expect("A has full rank").solve(&(&a * &v0));
    let v = v0 - a.transpose() * y;
    v.as_slice().to_vec()
}

/// `count` random consistent states `(q, q̇)` around the nominal object pose.
pub fn random_states(model: &ClosedChainModel, count: usize, seed: u64) -> Vec<(Vec<f64>, Vec<f64>)> {
    let mut rng = Rng::new(seed);
    let mut data = ClosedChainData::new(model);
    let q0 = nominal_configuration(model);
    let nominal = nominal_object_pose();
    let mut out = Vec::new();
    for _ in 0..count {
        let dp = rng.vec3(-0.05, 0.05);
        let dr = rotation_from_rpy([rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2)]);
        let x = Se3::new(dr * nominal.rotation, nominal.translation + dp);
        let q = assemble(model, &x, &q0);
        let qd = consistent_velocity(model, &mut data, &q, &mut rng, 1.0);
        out.push((q, qd));
    }
    out
}
