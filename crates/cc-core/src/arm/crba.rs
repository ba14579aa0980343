//! Composite-rigid-body algorithm: the joint-space inertia matrix `D_i(q)` of eq. (2).
//!
//! With world-frame spatial inertias the composite of bodies `j..N` is a plain sum,
//! `I^c_j = Σ_{k≥j} I_k`, and for a serial chain `D_ij = S_iᵀ I^c_j S_j` for `i ≤ j`.

use nalgebra::DMatrix;

use crate::arm::data::ArmData;
use crate::arm::kinematics::{forward_kinematics_with_inertias, world_inertias};
use crate::arm::model::ArmModel;
use crate::error::{InputError, check_result, check_vector};
use crate::spatial::SpatialInertia;

/// `D(q)` (N×N, symmetric positive definite, both triangles filled). Result in
/// `data.mass_matrix`.
pub fn crba<'a>(model: &ArmModel, data: &'a mut ArmData, q: &[f64]) -> Result<&'a DMatrix<f64>, InputError> {
    check_vector("q", q, model.dof())?;
    forward_kinematics_with_inertias(model, data, q);
    crba_after_fk(model, data);
    check_result("crba: D(q)", data.mass_matrix.as_slice())?;
    Ok(&data.mass_matrix)
}

/// [`crba`] after forward kinematics (computes the world inertias when they are not current).
///
/// Column `j` of the upper triangle is `S_iᵀ (I^c_j S_j)`, `i ≤ j`: one momentum per joint and
/// one 6-D dot product per entry; the lower triangle is the mirror.
pub fn crba_after_fk(model: &ArmModel, data: &mut ArmData) {
    world_inertias(model, data);
    let n = model.dof();
    let m = data.mass_matrix.as_mut_slice();
    // Backward: I^c_j = I_j + I^c_{j+1}, then column j of the upper triangle at once.
    let mut c = SpatialInertia::ZERO;
    for (j, (inertia, composite)) in data.inertia.iter().zip(data.composite.iter_mut()).enumerate().rev() {
        c.add_assign(inertia);
        *composite = c;
        let f = c.mul_motion(&data.s[j]);
        for (d, s_i) in m[j * n..j * n + j + 1].iter_mut().zip(&data.s) {
            *d = s_i.dot(&f);
        }
    }
    for j in 0..n {
        for i in 0..j {
            m[i * n + j] = m[j * n + i];
        }
    }
}
