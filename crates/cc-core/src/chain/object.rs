//! The rigid object both arms hold: its mass and inertia, and its Newton–Euler equations in the
//! report's compact form (eq. 4–6).
//!
//! The object frame has its origin at the centre of mass; `inertia` is about the CoM in object
//! axes. In eq. (5) the inertia is the world-frame `K_c = R_o K_body R_oᵀ`, which changes as the
//! object turns.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

use crate::arm::model::validate_inertia;
use crate::error::ModelError;
use crate::spatial::skew;

/// A rigid payload. Validated on construction: mass > 0, physical inertia.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidObject {
    mass: f64,
    inertia: Matrix3<f64>,
    box_size: Option<Vector3<f64>>,
}

impl RigidObject {
    /// An object of `mass` (kg) with rotational inertia `inertia` about its CoM in object axes
    /// (kg·m²).
    pub fn new(mass: f64, inertia: Matrix3<f64>) -> Result<Self, ModelError> {
        if !(mass > 0.0) || !mass.is_finite() {
            return Err(ModelError::new("object mass", format!("{mass} must be finite and > 0")));
        }
        validate_inertia(mass, &inertia).map_err(|r| ModelError::new("object inertia", r.to_string()))?;
        Ok(Self { mass, inertia, box_size: None })
    }

    /// A solid box of `mass` and edge lengths `size` (m), centred on its CoM, with its display
    /// size set.
    pub fn solid_box(mass: f64, size: Vector3<f64>) -> Result<Self, ModelError> {
        if !size.iter().all(|s| s.is_finite() && *s >= 0.0) {
            return Err(ModelError::new("object box size", "edge lengths must be finite and ≥ 0"));
        }
        let (x2, y2, z2) = (size.x * size.x, size.y * size.y, size.z * size.z);
        let i = Matrix3::from_diagonal(&Vector3::new(y2 + z2, x2 + z2, x2 + y2)) * (mass / 12.0);
        Ok(Self::new(mass, i)?.with_box_size(size)?)
    }

    /// The same object with a box size for display (m).
    pub fn with_box_size(mut self, size: Vector3<f64>) -> Result<Self, ModelError> {
        if !size.iter().all(|s| s.is_finite() && *s >= 0.0) {
            return Err(ModelError::new("object box size", "edge lengths must be finite and ≥ 0"));
        }
        self.box_size = Some(size);
        Ok(self)
    }

    /// `m_c`, kg.
    pub fn mass(&self) -> f64 {
        self.mass
    }
    /// `K_body`: inertia about the CoM in object axes, kg·m².
    pub fn inertia(&self) -> &Matrix3<f64> {
        &self.inertia
    }
    /// Display size of the box, if any.
    pub fn box_size(&self) -> Option<&Vector3<f64>> {
        self.box_size.as_ref()
    }

    /// `K_c = R_o K_body R_oᵀ`: the world-frame inertia about the CoM for object orientation
    /// `r_o` (eq. 5).
    pub fn world_inertia(&self, r_o: &Matrix3<f64>) -> Matrix3<f64> {
        r_o * self.inertia * r_o.transpose()
    }

    /// `Λ = blockdiag(m_c I₃, K_c)` (eq. 5), 6×6, world axes.
    pub fn lambda(&self, k_c: &Matrix3<f64>) -> Matrix6<f64> {
        let mut l = Matrix6::zeros();
        l.fixed_view_mut::<3, 3>(0, 0).fill_diagonal(self.mass);
        l.fixed_view_mut::<3, 3>(3, 3).copy_from(k_c);
        l
    }

    /// `Λ x = [m_c x_lin; K_c x_ang]` (eq. 5) for a 6-vector `x` (`x[..3]` linear), without
    /// forming `Λ`.
    #[inline]
    pub(crate) fn lambda_times(&self, k_c: &Matrix3<f64>, x: &[f64]) -> [f64; 6] {
        let m = self.mass;
        let bottom = k_c * Vector3::new(x[3], x[4], x[5]);
        [m * x[0], m * x[1], m * x[2], bottom.x, bottom.y, bottom.z]
    }

    /// `Y = Λ [v̇_c; ω̇_c] + [−m_c g; Ω_c K_c ω_c]` (eq. 5): the net wrench on the object at its
    /// CoM (world axes) needed for acceleration `acc = [v̇_c; ω̇_c]` at angular velocity `ω_c`.
    pub fn y(
        &self,
        k_c: &Matrix3<f64>,
        acc: &Vector6<f64>,
        omega_c: &Vector3<f64>,
        gravity: &Vector3<f64>,
    ) -> Vector6<f64> {
        let a = acc.fixed_rows::<3>(0);
        let alpha = acc.fixed_rows::<3>(3);
        let f = (a - gravity) * self.mass;
        let n = k_c * alpha + omega_c.cross(&(k_c * omega_c));
        Vector6::new(f.x, f.y, f.z, n.x, n.y, n.z)
    }
}

/// `Ω_c = [ω_c]×` (eq. 6).
pub fn omega_matrix(omega_c: &Vector3<f64>) -> Matrix3<f64> {
    skew(omega_c)
}
