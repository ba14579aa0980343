//! Joint rates that keep the grasps rigid: the orthogonal projection onto null(A) (eq. 38).

use nalgebra::DVector;

use crate::chain::{ClosedChainData, ClosedChainModel, joint_space_model};
use crate::error::{DynamicsError, check_vector};

/// The joint rates closest to `qd0` (Euclidean norm) that satisfy `A(q) q̇ = 0` (eq. 38): the
/// orthogonal projection `(I − A⁺A) qd0` onto null(A), (N). Directions of `A` whose singular
/// value is below `1e-12 · σ_max · N` count as lost (at a kinematic singularity the projection
/// keeps what no constraint can see). Evaluates the joint-space model at `q` into `data` (at
/// `q̇ = 0`); `data` then holds it.
///
/// For a simulator's start, as [`crate::Simulator::new`] wants `A q̇₀ = 0`. Allocates (an SVD of
/// the c×N matrix `A`): not for a control loop.
pub fn consistent_velocity(
    model: &ClosedChainModel,
    data: &mut ClosedChainData,
    q: &[f64],
    qd0: &[f64],
) -> Result<DVector<f64>, DynamicsError> {
    let n = model.dof();
    check_vector("qd0", qd0, n)?;
    joint_space_model(model, data, q, &vec![0.0; n])?;
    let v0 = DVector::from_column_slice(qd0);
    let svd = data.a.clone().svd(false, true);
    let mut v = v0.clone();
    if let Some(vt) = svd.v_t {
        let tol = 1e-12 * svd.singular_values.max() * n as f64;
        for (r, s) in svd.singular_values.iter().enumerate() {
            if *s > tol {
                let row = vt.row(r);
                v -= row.transpose() * row.dot(&v0.transpose());
            }
        }
    }
    Ok(v)
}

#[cfg(all(test, feature = "scenario"))]
mod tests {
    use super::*;
    use crate::io::scenario::Scenario;

    #[test]
    fn the_projection_satisfies_the_constraint_and_keeps_what_it_allows() {
        let sc = Scenario::default_scenario().expect("default scenario");
        let model = &sc.truth;
        let mut data = ClosedChainData::new(model);
        let n = model.dof();
        let qd0: Vec<f64> = (0..n).map(|j| (0.7 * j as f64).sin()).collect();
        let v = consistent_velocity(model, &mut data, &sc.q0, &qd0).expect("regular state");
        assert!((&data.a * &v).amax() < 1e-12 * qd0.iter().fold(0.0f64, |m, x| m.max(x.abs())), "A q̇ ≠ 0");
        // Orthogonal: the removed part is in the row space of A, so it is orthogonal to v; and
        // projecting again changes nothing.
        let removed = DVector::from_column_slice(&qd0) - &v;
        assert!(removed.dot(&v).abs() < 1e-12, "not orthogonal: {}", removed.dot(&v));
        let again = consistent_velocity(model, &mut data, &sc.q0, v.as_slice()).expect("regular state");
        assert!((again - &v).amax() < 1e-13);
        let e = consistent_velocity(model, &mut data, &sc.q0, &qd0[1..]).expect_err("a short qd0");
        assert!(e.to_string().contains("qd0"), "{e}");
    }
}
