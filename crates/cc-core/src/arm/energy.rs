//! Kinetic and potential energy of one arm.

use crate::arm::data::ArmData;
use crate::arm::kinematics::{forward_kinematics_unchecked, forward_kinematics_with_inertias};
use crate::arm::model::ArmModel;
use crate::arm::rnea::rnea_after_fk;
use crate::error::{InputError, check_result, check_vector};

/// Kinetic energy `T = ½ q̇ᵀ D(q) q̇ = ½ Σ v_iᵀ I_i v_i`, J.
pub fn kinetic_energy(model: &ArmModel, data: &mut ArmData, q: &[f64], qd: &[f64]) -> Result<f64, InputError> {
    check_vector("q", q, model.dof())?;
    check_vector("qd", qd, model.dof())?;
    forward_kinematics_with_inertias(model, data, q);
    rnea_after_fk(model, data, Some(qd), None, false, None);
    let t = kinetic_energy_after_velocities(data);
    check_result("kinetic_energy: T", &[t])?;
    Ok(t)
}

/// `T` from the body velocities `data.v` and inertias `data.inertia` already computed.
pub fn kinetic_energy_after_velocities(data: &ArmData) -> f64 {
    0.5 * data.v.iter().zip(&data.inertia).map(|(v, i)| v.dot(&i.mul_motion(v))).sum::<f64>()
}

/// Potential energy `V = −Σ m_i gᵀ c_i` (zero at the world origin), J.
pub fn potential_energy(model: &ArmModel, data: &mut ArmData, q: &[f64]) -> Result<f64, InputError> {
    check_vector("q", q, model.dof())?;
    forward_kinematics_unchecked(model, data, q);
    let v = potential_energy_after_fk(model, data);
    check_result("potential_energy: V", &[v])?;
    Ok(v)
}

/// `V` after forward kinematics (from the body poses: `c_i = R_i c_B,i + p_i`).
pub fn potential_energy_after_fk(model: &ArmModel, data: &ArmData) -> f64 {
    let g = model.gravity();
    -model.bodies().iter().zip(&data.o_m_i).map(|(b, x)| b.mass * g.dot(&x.act_point(&b.com))).sum::<f64>()
}
