//! Spatial algebra: rigid transforms, twists, wrenches and rigid-body inertias.
//!
//! Every 6-vector is **linear first**, as in the report and in Pinocchio: a twist is
//! `[v; ω]`, a wrench `[f; n]`. The types below keep a twist from being added to a wrench.
//!
//! The dynamics algorithms work with spatial vectors expressed in world axes *at the world
//! origin* (Featherstone's "absolute" Plücker coordinates). That makes the recursions along a
//! serial chain plain sums — no coordinate change per link — and composite inertias additive.

use nalgebra::{Matrix3, Rotation3, Unit, UnitQuaternion, Vector3, Vector6};

/// The skew-symmetric matrix `[a]×` with `[a]× b = a × b` (the report's eq. 6 pattern).
#[inline]
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// URDF fixed-axis roll-pitch-yaw: `R = Rz(yaw) · Ry(pitch) · Rx(roll)`.
pub fn rotation_from_rpy(rpy: [f64; 3]) -> Matrix3<f64> {
    let [r, p, y] = rpy;
    (Rotation3::from_axis_angle(&Vector3::z_axis(), y)
        * Rotation3::from_axis_angle(&Vector3::y_axis(), p)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), r))
    .into_inner()
}

/// Rotation by `angle` about the unit vector `axis` (Rodrigues).
#[inline]
pub fn rotation_about(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    rotation_about_sin_cos(axis, s, c)
}

/// [`rotation_about`] from `(sin θ, cos θ)`.
#[inline]
pub(crate) fn rotation_about_sin_cos(axis: &Vector3<f64>, s: f64, c: f64) -> Matrix3<f64> {
    let k = skew(axis);
    Matrix3::identity() + k * s + k * k * (1.0 - c)
}

/// SO(3) logarithm: the rotation vector `θ·u` of `r` (‖θ‖ ≤ π).
///
/// Below π/2 (`tr R > 1`) from `w = vee(R − Rᵀ)/2 = sin θ · u` and `cos θ = (tr R − 1)/2`:
/// `θ·u = w · θ/sin θ`, with `θ/sin θ = asin(s)/s ≈ 1 + s²/6 + 3s⁴/40` for `s = ‖w‖ < 10⁻⁴`
/// (error below `s⁶`), else `atan2(s, cos θ)/s` — well conditioned there, and cheap for the
/// small rotations of grasp and tracking errors. At larger angles through the unit quaternion.
pub fn log_so3(r: &Matrix3<f64>) -> Vector3<f64> {
    let w = Vector3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]) * 0.5;
    let cos = 0.5 * (r[(0, 0)] + r[(1, 1)] + r[(2, 2)] - 1.0);
    if cos > 0.0 {
        let s2 = w.norm_squared();
        let scale = if s2 < 1e-8 {
            1.0 + s2 / 6.0 + 0.075 * s2 * s2
        } else {
            let s = s2.sqrt();
            s.atan2(cos) / s
        };
        return w * scale;
    }
    let rot = Rotation3::from_matrix_unchecked(*r);
    UnitQuaternion::from_rotation_matrix(&rot).scaled_axis()
}

/// A rigid transform `X_AB`: the pose of frame B in frame A (`p_A = R · p_B + t`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Se3 {
    /// Rotation of B's axes in A (3×3, orthonormal).
    pub rotation: Matrix3<f64>,
    /// Origin of B in A, metres.
    pub translation: Vector3<f64>,
}

impl Default for Se3 {
    fn default() -> Self {
        Self::identity()
    }
}

impl Se3 {
    /// The identity transform.
    pub fn identity() -> Self {
        Self { rotation: Matrix3::identity(), translation: Vector3::zeros() }
    }

    /// From a rotation and a translation.
    pub fn new(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Self {
        Self { rotation, translation }
    }

    /// From a URDF `<origin xyz rpy>`.
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        Self::new(rotation_from_rpy(rpy), Vector3::from(xyz))
    }

    /// From a 4×4 homogeneous matrix given row by row. The caller checks orthonormality.
    pub fn from_homogeneous(m: &nalgebra::Matrix4<f64>) -> Self {
        Self::new(m.fixed_view::<3, 3>(0, 0).into_owned(), m.fixed_view::<3, 1>(0, 3).into_owned())
    }

    /// The 4×4 homogeneous matrix.
    pub fn to_homogeneous(&self) -> nalgebra::Matrix4<f64> {
        let mut m = nalgebra::Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rotation);
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.translation);
        m
    }

    /// Composition `X_AC = X_AB · X_BC`.
    #[inline]
    pub fn compose(&self, other: &Se3) -> Se3 {
        Se3 {
            rotation: self.rotation * other.rotation,
            translation: self.rotation * other.translation + self.translation,
        }
    }

    /// Inverse `X_BA`.
    #[inline]
    pub fn inverse(&self) -> Se3 {
        let rt = self.rotation.transpose();
        Se3 { rotation: rt, translation: -(rt * self.translation) }
    }

    /// Maps a point given in B to A.
    #[inline]
    pub fn act_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p + self.translation
    }

    /// The 6-D error from `self` to `target` (both poses in the same frame, e.g. world):
    /// `[p_target − p; log(R_target · Rᵀ)]`, the rotation vector in that frame's axes.
    pub fn error_to(&self, target: &Se3) -> Vector6<f64> {
        let dp = target.translation - self.translation;
        let dr = log_so3(&(target.rotation * self.rotation.transpose()));
        Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
    }

    /// True when the rotation is orthonormal with determinant +1 to `tol`.
    pub fn is_rigid(&self, tol: f64) -> bool {
        let rtr = self.rotation.transpose() * self.rotation;
        (rtr - Matrix3::identity()).amax() <= tol && (self.rotation.determinant() - 1.0).abs() <= tol
    }
}

/// A twist (spatial velocity or acceleration), linear part first: `[v; ω]`.
///
/// In the dynamics algorithms, `v` is the velocity of the body-fixed point that is momentarily
/// at the world origin, in world axes.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Motion {
    /// Linear part, m/s (or m/s²).
    pub v: Vector3<f64>,
    /// Angular part, rad/s (or rad/s²).
    pub w: Vector3<f64>,
}

impl Motion {
    /// The zero twist.
    pub const ZERO: Motion = Motion { v: Vector3::new(0.0, 0.0, 0.0), w: Vector3::new(0.0, 0.0, 0.0) };

    /// From linear and angular parts.
    #[inline]
    pub fn new(v: Vector3<f64>, w: Vector3<f64>) -> Self {
        Self { v, w }
    }

    /// `self · s` for a scalar.
    #[inline]
    pub fn scale(&self, s: f64) -> Motion {
        Motion { v: self.v * s, w: self.w * s }
    }

    /// `self + other`.
    #[inline]
    pub fn add(&self, other: &Motion) -> Motion {
        Motion { v: self.v + other.v, w: self.w + other.w }
    }

    /// `self += other · s`.
    #[inline]
    pub fn add_scaled(&mut self, other: &Motion, s: f64) {
        self.v += other.v * s;
        self.w += other.w * s;
    }

    /// The motion cross product `self ×ₘ m` (derivative of a moving motion vector).
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion { v: self.w.cross(&m.v) + self.v.cross(&m.w), w: self.w.cross(&m.w) }
    }

    /// The force cross product `self ×* f`.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force { f: self.w.cross(&f.f), n: self.v.cross(&f.f) + self.w.cross(&f.n) }
    }

    /// Power pairing `self · f = v·f + ω·n`.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.v.dot(&f.f) + self.w.dot(&f.n)
    }

    /// Velocity of the point `p` (world) of the body moving with this twist (given at the
    /// origin): `v + ω × p`.
    #[inline]
    pub fn point_velocity(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.v + self.w.cross(p)
    }

    /// As a linear-first 6-vector.
    #[inline]
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(self.v.x, self.v.y, self.v.z, self.w.x, self.w.y, self.w.z)
    }
}

/// A wrench (spatial force), linear part first: `[f; n]`, moment about the world origin unless
/// stated otherwise.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Force {
    /// Force, N.
    pub f: Vector3<f64>,
    /// Moment, N·m.
    pub n: Vector3<f64>,
}

impl Force {
    /// The zero wrench.
    pub const ZERO: Force = Force { f: Vector3::new(0.0, 0.0, 0.0), n: Vector3::new(0.0, 0.0, 0.0) };

    /// From force and moment.
    #[inline]
    pub fn new(f: Vector3<f64>, n: Vector3<f64>) -> Self {
        Self { f, n }
    }

    /// A wrench given at point `p` (moment about `p`) re-expressed about the origin.
    #[inline]
    pub fn from_point(f: Vector3<f64>, n_at_p: Vector3<f64>, p: &Vector3<f64>) -> Self {
        Self { f, n: n_at_p + p.cross(&f) }
    }

    /// The moment of this wrench about point `p`.
    #[inline]
    pub fn moment_about(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.n - p.cross(&self.f)
    }

    /// `self + other`.
    #[inline]
    pub fn add(&self, other: &Force) -> Force {
        Force { f: self.f + other.f, n: self.n + other.n }
    }
}

/// Rigid-body inertia of one body: mass, centre of mass, rotational inertia about the CoM, all
/// in one frame (the body's own frame in a model; world axes in data).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass, m.
    pub com: Vector3<f64>,
    /// Rotational inertia about the CoM, kg·m² (symmetric).
    pub inertia_com: Matrix3<f64>,
}

impl Inertia {
    /// No mass, no inertia.
    pub fn zero() -> Self {
        Self { mass: 0.0, com: Vector3::zeros(), inertia_com: Matrix3::zeros() }
    }

    /// From its parts.
    pub fn new(mass: f64, com: Vector3<f64>, inertia_com: Matrix3<f64>) -> Self {
        Self { mass, com, inertia_com }
    }

    /// The same body seen from frame A, when this inertia is given in frame B and `x_ab` is
    /// the pose of B in A: the CoM moves, the inertia rotates as `R I Rᵀ`.
    pub fn transformed(&self, x_ab: &Se3) -> Inertia {
        Inertia {
            mass: self.mass,
            com: x_ab.act_point(&self.com),
            inertia_com: x_ab.rotation * self.inertia_com * x_ab.rotation.transpose(),
        }
    }

    /// The union of two bodies rigidly joined, both given in the same frame
    /// (parallel-axis theorem to the combined CoM).
    pub fn merged(&self, other: &Inertia) -> Inertia {
        let m = self.mass + other.mass;
        if m <= 0.0 {
            return Inertia { mass: 0.0, com: Vector3::zeros(), inertia_com: self.inertia_com + other.inertia_com };
        }
        let c = (self.com * self.mass + other.com * other.mass) / m;
        let shift = |b: &Inertia| {
            let d = b.com - c;
            let sd = skew(&d);
            b.inertia_com - sd * sd * b.mass
        };
        Inertia { mass: m, com: c, inertia_com: shift(self) + shift(other) }
    }

    /// Rotational inertia about point `p` (same frame): `I_c − m [p−c]×²`.
    pub fn inertia_about(&self, p: &Vector3<f64>) -> Matrix3<f64> {
        let sd = skew(&(self.com - p));
        self.inertia_com - sd * sd * self.mass
    }
}

/// A spatial inertia about the world origin in additive form: mass `m`, first moment
/// `h = m·c` and rotational inertia about the origin `I_O = I_c − m [c]×²`. Sums of these are
/// composite-body inertias (CRBA).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialInertia {
    /// Mass, kg.
    pub mass: f64,
    /// First moment of mass `m c`, kg·m.
    pub h: Vector3<f64>,
    /// Rotational inertia about the origin, kg·m².
    pub i_o: Matrix3<f64>,
}

impl SpatialInertia {
    /// Zero inertia.
    pub const ZERO: SpatialInertia = SpatialInertia {
        mass: 0.0,
        h: Vector3::new(0.0, 0.0, 0.0),
        i_o: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// From a body inertia given in world axes.
    #[inline]
    pub fn from_inertia(b: &Inertia) -> Self {
        let sc = skew(&b.com);
        SpatialInertia { mass: b.mass, h: b.com * b.mass, i_o: b.inertia_com - sc * sc * b.mass }
    }

    /// `self += other`.
    #[inline]
    pub fn add_assign(&mut self, other: &SpatialInertia) {
        self.mass += other.mass;
        self.h += other.h;
        self.i_o += other.i_o;
    }

    /// The momentum `I · m`: `[m v + ω × h; h × v + I_O ω]`.
    #[inline]
    pub fn mul_motion(&self, m: &Motion) -> Force {
        Force { f: m.v * self.mass + m.w.cross(&self.h), n: self.h.cross(&m.v) + self.i_o * m.w }
    }
}

/// A unit vector: normalises `v`, or `None` when it is (near) zero or not finite — or so large
/// that its norm overflows (`(0, 1e200, 0)` would otherwise normalise to the zero vector).
pub fn unit(v: &Vector3<f64>) -> Option<Unit<Vector3<f64>>> {
    if !v.iter().all(|x| x.is_finite()) || !v.norm().is_finite() {
        return None;
    }
    Unit::try_new(*v, 1e-12)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `log_so3(rotation_about(u, θ)) = θu` on both sides of the series' and of the quaternion
    /// path's thresholds, and equal to the quaternion path (the definition) everywhere.
    #[test]
    fn log_so3_inverts_rodrigues_at_every_angle() {
        let axes = [Vector3::new(0.3, -0.5, 0.8).normalize(), Vector3::x(), Vector3::new(-1.0, 2.0, 0.5).normalize()];
        let half_pi = std::f64::consts::FRAC_PI_2;
        let angles =
            [0.0, 1e-12, 3e-7, 9.9e-5, 1.01e-4, 1e-3, 0.3, 1.0, half_pi - 1e-9, half_pi + 1e-9, 2.5, 3.1, 3.14159];
        for u in &axes {
            for &theta in &angles {
                let r = rotation_about(u, theta);
                let got = log_so3(&r);
                let want = u * theta;
                assert!((got - want).amax() < 2e-15 * theta.max(1.0), "θ = {theta}: {got:?} vs {want:?}");
                let reference =
                    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)).scaled_axis();
                assert!(
                    (got - reference).amax() < 2e-15 * theta.max(1.0),
                    "θ = {theta}: {got:?} vs quaternion {reference:?}"
                );
            }
        }
    }
}
