//! What a physical parameter may be: the bounds every model is checked against when it is
//! built, and the policy for a moving body whose inertia no real body has.
//!
//! The bounds are far beyond any robot (a 1000 t body, a 1 km offset) and far inside the range
//! where the dynamics' products (`m·r²`, `m·g·r`, `I·q̇²`) stay finite and well conditioned: a
//! URDF mass of 1e308 or an offset of 1e200 is a typo or an attack, and without a bound it
//! gives NaN torques or an inertia matrix with eigenvalue −2e44 instead of an error.

use std::fmt;
use std::str::FromStr;

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

/// Largest mass of a body, kg.
pub const MAX_MASS: f64 = 1e6;
/// Largest coordinate of an offset (joint origin, centre of mass, base pose), m.
pub const MAX_LENGTH: f64 = 1e3;
/// Largest entry of a rotational inertia, kg·m² (a body of [`MAX_MASS`] with a radius of
/// gyration of 30 m).
pub const MAX_INERTIA: f64 = 1e9;

/// What to do with a moving body (after merging) whose rotational inertia is not positive
/// semi-definite or violates the triangle inequality `I₁ + I₂ ≥ I₃` — MuJoCo's
/// `balanceinertia`, with a choice.
///
/// Links that never move (the base, links welded to it, links not below the base) are never
/// checked: their inertia enters no equation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum InertiaPolicy {
    /// Refuse the model, with the principal moments (the default).
    #[default]
    Refuse,
    /// Accept it as it is, with a warning ([`crate::ArmModel::warnings`]).
    Warn,
    /// Replace it by the nearest physical inertia ([`nearest_physical_inertia`]), with a warning
    /// that gives both.
    Fix,
}

impl InertiaPolicy {
    /// The names `from_str` accepts, for messages.
    pub const NAMES: &'static str = "refuse, warn, fix";

    /// The policy's name (`refuse`, `warn`, `fix`).
    pub fn name(self) -> &'static str {
        match self {
            InertiaPolicy::Refuse => "refuse",
            InertiaPolicy::Warn => "warn",
            InertiaPolicy::Fix => "fix",
        }
    }
}

impl fmt::Display for InertiaPolicy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for InertiaPolicy {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "refuse" => Ok(InertiaPolicy::Refuse),
            "warn" => Ok(InertiaPolicy::Warn),
            "fix" => Ok(InertiaPolicy::Fix),
            _ => Err(format!("'{s}' is not an inertia policy (one of {})", Self::NAMES)),
        }
    }
}

/// The physical rotational inertia nearest to `i` in the Frobenius norm.
///
/// The set of physical inertias (positive semi-definite, principal moments satisfying the
/// triangle inequality) is convex and invariant under rotations, so its Frobenius-nearest point
/// keeps `i`'s principal axes and projects the principal moments `λ` onto the cone
/// `{λ : λ_a + λ_b ≥ λ_c for every permutation}` (which implies `λ ≥ 0`). That cone is spanned
/// by `(0,1,1)`, `(1,0,1)`, `(1,1,0)` (the moments of three thin rods), so the projection is a
/// 3-variable non-negative least-squares problem, solved exactly by trying each active set.
/// A physical `i` is returned unchanged (up to rounding).
pub fn nearest_physical_inertia(i: &Matrix3<f64>) -> Matrix3<f64> {
    let sym = (i + i.transpose()) * 0.5;
    let eig = SymmetricEigen::new(sym);
    let lambda = eig.eigenvalues;
    let rays = [Vector3::new(0.0, 1.0, 1.0), Vector3::new(1.0, 0.0, 1.0), Vector3::new(1.0, 1.0, 0.0)];
    let mut best = Vector3::zeros();
    let mut best_dist = lambda.norm_squared();
    for subset in 1..8u32 {
        let cols: Vec<&Vector3<f64>> = (0..3).filter(|k| subset & (1 << k) != 0).map(|k| &rays[k]).collect();
        // Least squares on the chosen rays: (AᵀA) c = Aᵀλ.
        let n = cols.len();
        let mut ata = nalgebra::DMatrix::<f64>::zeros(n, n);
        let mut atb = nalgebra::DVector::<f64>::zeros(n);
        for (r, a) in cols.iter().enumerate() {
            atb[r] = a.dot(&lambda);
            for (c, b) in cols.iter().enumerate() {
                ata[(r, c)] = a.dot(b);
            }
        }
        let Some(coef) = ata.lu().solve(&atb) else { continue };
        if coef.iter().any(|&c| c < 0.0) {
            continue;
        }
        let point = cols.iter().zip(coef.iter()).fold(Vector3::zeros(), |acc, (a, &c)| acc + *a * c);
        let dist = (lambda - point).norm_squared();
        if dist < best_dist {
            best = point;
            best_dist = dist;
        }
    }
    let v = eig.eigenvectors;
    v * Matrix3::from_diagonal(&best) * v.transpose()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::model::validate_inertia;
    use crate::error::InertiaError;
    use crate::spatial::rotation_from_rpy;

    fn good_inertia() -> Matrix3<f64> {
        Matrix3::from_diagonal(&Vector3::new(0.2, 0.3, 0.4))
    }

    #[test]
    fn nearest_physical_inertia_fixes_the_triangle_and_keeps_good_ones() {
        let r = rotation_from_rpy([0.3, -0.2, 1.1]);
        // Principal moments (1, 1, 3): 1 + 1 < 3.
        let bad = r * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 3.0)) * r.transpose();
        let err = validate_inertia(1.0, &bad).unwrap_err();
        assert!(matches!(err, InertiaError::Triangle { moments } if (moments[2] - 3.0).abs() < 1e-12), "{err:?}");
        assert!(err.policy_applies() && err.to_string().contains("triangle inequality"), "{err}");
        let fixed = nearest_physical_inertia(&bad);
        assert!(validate_inertia(1.0, &fixed).is_ok(), "{fixed}");
        // The projection of (1, 1, 3) onto the plane λ₁ + λ₂ = λ₃ is (4/3, 4/3, 8/3), same axes.
        let expect = r * Matrix3::from_diagonal(&Vector3::new(4.0 / 3.0, 4.0 / 3.0, 8.0 / 3.0)) * r.transpose();
        assert!((fixed - expect).amax() < 1e-12, "{fixed} vs {expect}");
        // A negative moment (not PSD) is fixed too.
        let neg = Matrix3::from_diagonal(&Vector3::new(-0.5, 2.0, 2.0));
        assert!(matches!(validate_inertia(1.0, &neg), Err(InertiaError::NotPositive { .. })));
        assert!(validate_inertia(1.0, &nearest_physical_inertia(&neg)).is_ok());
        // A bad mass or a non-finite entry is never a matter of policy.
        let mass = validate_inertia(-1.0, &good_inertia()).unwrap_err();
        assert_eq!(mass, InertiaError::Mass { mass: -1.0 });
        assert!(!mass.policy_applies());
        let mut nan = good_inertia();
        nan[(0, 1)] = f64::NAN;
        assert!(!validate_inertia(1.0, &nan).unwrap_err().policy_applies());
        // A physical inertia is its own nearest.
        let good = r * Matrix3::from_diagonal(&Vector3::new(0.2, 0.3, 0.4)) * r.transpose();
        assert!((nearest_physical_inertia(&good) - good).amax() < 1e-15);
        assert_eq!("fix".parse::<InertiaPolicy>(), Ok(InertiaPolicy::Fix));
        assert!("balance".parse::<InertiaPolicy>().unwrap_err().contains("refuse, warn, fix"));
    }
}
