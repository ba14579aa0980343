//! Internal loads in physical terms (DESIGN §4): splitting a set of contact wrenches into its
//! motion-inducing and internal parts, and commanding or reading a squeeze along a grasp line.
//!
//! Three definitions, each stated:
//! * **ε** (eq. 9): `ε = M f` for the chosen distribution — what the controller servos.
//! * **Split by the distribution** (eq. 14): `f = Φ(Lf) + Ψ(Mf)`; motion part `ΦLf`, internal
//!   part `(I − ΦL)f`.
//! * **Null-space projection**: `f_int = (I − L⁺L) f` with `L⁺ = Lᵀ(LLᵀ)⁻¹` — the component of the
//!   measured wrenches in `null(L)` orthogonal to `range(Lᵀ)`, independent of the distribution.
//! * **Squeeze** between grasps i and j: `s` newtons pushing each tool toward the other along
//!   the line between the tool points: `f_ci = s·u`, `f_cj = −s·u`, `u = (p_j − p_i)/‖p_j − p_i‖`,
//!   no moments. It lies in `null(L)`. Negative `s` is tension.

use nalgebra::{DMatrix, DVector, Vector3};

use crate::error::ModelError;

/// Splits the wrench set `f` (6k) by the distribution: `motion = ΦLf`, `internal = f − motion`
/// (= ΨMf, eq. 12, 14).
pub fn split_by_distribution(
    phi: &DMatrix<f64>,
    l: &DMatrix<f64>,
    f: &DVector<f64>,
    motion: &mut DVector<f64>,
    internal: &mut DVector<f64>,
) {
    let y = l * f; // 6-vector, small; DMatrix·DVector allocates only in this analysis helper
    motion.gemv(1.0, phi, &y, 0.0);
    internal.copy_from(f);
    *internal -= &*motion;
}

/// `(I − L⁺L) f`: the internal component of a measured wrench set by orthogonal projection
/// onto `null(L)`. Allocates.
pub fn null_space_projection(l: &DMatrix<f64>, f: &DVector<f64>) -> DVector<f64> {
    let llt = l * l.transpose();
    let y = l * f;
    let z = llt.cholesky().map(|c| c.solve(&y)).unwrap_or_else(|| DVector::zeros(y.len()));
    f - l.transpose() * z
}

/// The wrench set (6k) of a squeeze of `s` newtons between grasps `i` and `j`, whose tool points
/// are `points` (world). Fails when `i == j`, an index is out of range, or the points coincide.
pub fn squeeze_wrenches(points: &[Vector3<f64>], i: usize, j: usize, s: f64) -> Result<DVector<f64>, ModelError> {
    let u = grasp_line(points, i, j)?;
    let mut f = DVector::zeros(6 * points.len());
    f.fixed_rows_mut::<3>(6 * i).copy_from(&(u * s));
    f.fixed_rows_mut::<3>(6 * j).copy_from(&(u * -s));
    Ok(f)
}

/// The squeeze (N, positive pushes the tools together) in a wrench set: the least-squares
/// coefficient of `f` on the unit squeeze between `i` and `j`, `s = ½ (f_ci − f_cj)·u`.
pub fn squeeze_of(points: &[Vector3<f64>], f: &DVector<f64>, i: usize, j: usize) -> Result<f64, ModelError> {
    let u = grasp_line(points, i, j)?;
    let fi = f.fixed_rows::<3>(6 * i).into_owned();
    let fj = f.fixed_rows::<3>(6 * j).into_owned();
    Ok(0.5 * (fi - fj).dot(&u))
}

fn grasp_line(points: &[Vector3<f64>], i: usize, j: usize) -> Result<Vector3<f64>, ModelError> {
    let k = points.len();
    if i >= k || j >= k || i == j {
        return Err(ModelError::new(
            "squeeze",
            format!("needs two different grasps out of 1..={k} (counted from 1), got {} and {}", i + 1, j + 1),
        ));
    }
    let d = points[j] - points[i];
    let n = d.norm();
    if !(n > 1e-9) {
        return Err(ModelError::new(
            "squeeze",
            format!("tool points of grasps {} and {} (counted from 1) coincide", i + 1, j + 1),
        ));
    }
    Ok(d / n)
}
