//! Rigid grasps and the contact force transmission matrices `L_i`, `L` (eq. 7–8).
//!
//! `r_i` (the report's ⁱr, eq. 1) is the vector from tool point `i` to the object's CoM, fixed in
//! tool frame `i`; `ʷr_i = R_i r_i` in world axes. `E_i = −[ʷr_i]×`, so
//! `L_i = [[I, 0], [E_i, I]]` maps a wrench at the tool point to the same wrench at the CoM.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

use crate::error::ModelError;
use crate::spatial::{Se3, skew};

/// A rigid grasp: the object frame sits at the constant pose `x_tool_object` in the tool frame
/// of the arm that holds it (grasp `i` belongs to arm `i` of the closed chain).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grasp {
    /// `X_tool_obj`: pose of the object frame (origin at its CoM) in the tool frame.
    pub x_tool_object: Se3,
}

impl Grasp {
    /// A grasp, validated (`x_tool_object` must be a finite rigid transform).
    pub fn new(x_tool_object: Se3) -> Result<Self, ModelError> {
        if !x_tool_object.is_rigid(1e-9) || !x_tool_object.translation.iter().all(|x| x.is_finite()) {
            return Err(ModelError::new("grasp", "is not a rigid transform (X_tool_obj)"));
        }
        Ok(Self { x_tool_object })
    }

    /// `ⁱr`: from the tool point to the CoM, tool axes (eq. 1).
    pub fn r_tool(&self) -> Vector3<f64> {
        self.x_tool_object.translation
    }
}

/// `E_i = −[ʷr_i]×` (eq. 8).
#[inline]
pub fn e_matrix(r_world: &Vector3<f64>) -> Matrix3<f64> {
    -skew(r_world)
}

/// `[[a I₃, 0], [X, b I₃]]` (6×6): the pattern of `L_i`, `L_i⁻¹`, `L̇_i`, their rates and
/// products (eq. 8).
#[inline]
pub(crate) fn lower_block(a: f64, x: &Matrix3<f64>, b: f64) -> Matrix6<f64> {
    let mut m = Matrix6::zeros();
    for k in 0..3 {
        m[(k, k)] = a;
        m[(k + 3, k + 3)] = b;
    }
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(x);
    m
}

/// `r × x` for 3-slices (the one cross product of the lever's products below).
#[inline(always)]
fn cross(r: &Vector3<f64>, x: &[f64]) -> [f64; 3] {
    [r.y * x[2] - r.z * x[1], r.z * x[0] - r.x * x[2], r.x * x[1] - r.y * x[0]]
}

/// The lever of grasp `i` at one state (eq. 7–8): `ʷr_i`, from tool point `i` to the object's
/// CoM in world axes, and the tool twist. Every product with `L_i`, `L_i⁻¹`, `L̇_i` and their
/// transposes in the crate goes through it, either as a 6×6 matrix (`l`, `l_inv`, `l_dot`,
/// `l_inv_dot`, for assembly and analysis) or applied to a 6-vector without forming it (the
/// `*_times` products, for the hot paths).
///
/// With `E_i = −[ʷr_i]×` and `ʷṙ_i = ω_i × ʷr_i` (`r_i` is fixed in tool frame i):
/// `L_i = [[I, 0], [E_i, I]]`, `L_i⁻¹ = [[I, 0], [−E_i, I]]`, `L̇_i = [[0, 0], [Ė_i, 0]]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspLever {
    /// `ʷr_i`: tool point → CoM, world axes.
    pub r_world: Vector3<f64>,
    /// Tool twist `[v_i; ω_i]` (eq. 35), world axes.
    pub twist: Vector6<f64>,
}

impl GraspLever {
    /// The lever of `grasp` held by a tool at orientation `r_tool` (world axes) moving with
    /// `twist`.
    #[inline]
    pub fn new(grasp: &Grasp, r_tool: &Matrix3<f64>, twist: Vector6<f64>) -> Self {
        Self { r_world: r_tool * grasp.r_tool(), twist }
    }

    /// At rest with `ʷr_i = 0` (a workspace's initial value).
    pub fn zero() -> Self {
        Self { r_world: Vector3::zeros(), twist: Vector6::zeros() }
    }

    /// The tool's angular velocity `ω_i`.
    #[inline]
    pub fn omega(&self) -> Vector3<f64> {
        Vector3::new(self.twist[3], self.twist[4], self.twist[5])
    }

    /// `ʷṙ_i = ω_i × ʷr_i`, so `Ė_i = −[ʷṙ_i]×`.
    #[inline]
    pub fn r_dot(&self) -> Vector3<f64> {
        self.omega().cross(&self.r_world)
    }

    /// `L_i` (6×6, eq. 8); `det L_i = 1`.
    #[inline]
    pub fn l(&self) -> Matrix6<f64> {
        lower_block(1.0, &e_matrix(&self.r_world), 1.0)
    }

    /// `L_i⁻¹ = [[I, 0], [[ʷr_i]×, I]]` (closed form).
    #[inline]
    pub fn l_inv(&self) -> Matrix6<f64> {
        lower_block(1.0, &skew(&self.r_world), 1.0)
    }

    /// `L̇_i = [[0, 0], [−[ʷṙ_i]×, 0]]`.
    #[inline]
    pub fn l_dot(&self) -> Matrix6<f64> {
        lower_block(0.0, &e_matrix(&self.r_dot()), 0.0)
    }

    /// `d(L_i⁻¹)/dt = [[0, 0], [[ʷṙ_i]×, 0]]`.
    #[inline]
    pub fn l_inv_dot(&self) -> Matrix6<f64> {
        lower_block(0.0, &skew(&self.r_dot()), 0.0)
    }

    /// `L_i [f; n] = [f; n − ʷr_i × f]`: a wrench at tool point i moved to the CoM.
    #[inline(always)]
    pub fn l_times(&self, w: &[f64]) -> [f64; 6] {
        let rxf = cross(&self.r_world, &w[..3]);
        [w[0], w[1], w[2], w[3] - rxf[0], w[4] - rxf[1], w[5] - rxf[2]]
    }

    /// `scale · L_i⁻¹ [f; n] = scale · [f; n + ʷr_i × f]`: a wrench at the CoM moved to tool
    /// point i (and scaled: the load shares `c_i L_i⁻¹` of eq. 25–28).
    #[inline(always)]
    pub fn l_inv_times(&self, w: &[f64], scale: f64) -> [f64; 6] {
        let rxf = cross(&self.r_world, &w[..3]);
        [
            scale * w[0],
            scale * w[1],
            scale * w[2],
            scale * (w[3] + rxf[0]),
            scale * (w[4] + rxf[1]),
            scale * (w[5] + rxf[2]),
        ]
    }

    /// `L_iᵀ [u; v] = [u + ʷr_i × v; v]`: the transpose of [`GraspLever::l_times`].
    #[inline(always)]
    pub fn l_t_times(&self, x: &[f64]) -> [f64; 6] {
        let rxv = cross(&self.r_world, &x[3..6]);
        [x[0] + rxv[0], x[1] + rxv[1], x[2] + rxv[2], x[3], x[4], x[5]]
    }

    /// `L_i⁻ᵀ [v; ω] = [v − ʷr_i × ω; ω]` for a twist (or a column of `J_iw`) of tool i: the
    /// twist of the object's CoM point carried rigidly by the tool.
    #[inline(always)]
    pub fn l_inv_t_times(&self, t: &[f64]) -> [f64; 6] {
        let rxw = cross(&self.r_world, &t[3..6]);
        [t[0] - rxw[0], t[1] - rxw[1], t[2] - rxw[2], t[3], t[4], t[5]]
    }

    /// `L_i⁻ᵀ J̇q̇ + (d/dt L_i⁻¹)ᵀ J q̇ = [a − ʷr_i × α − ʷṙ_i × ω; α]` for arm i's
    /// `J̇q̇ = [a; α]` and the tool twist `[v; ω]`: the acceleration at `q̈ = 0` of the CoM
    /// point carried by tool i.
    #[inline(always)]
    pub fn l_inv_t_bias(&self, jdot_qdot: &Vector6<f64>) -> [f64; 6] {
        let (a, alpha) = (jdot_qdot.fixed_rows::<3>(0), jdot_qdot.fixed_rows::<3>(3));
        let w = self.twist.fixed_rows::<3>(3).into_owned();
        let r_dot = w.cross(&self.r_world);
        let top = a - self.r_world.cross(&alpha) - r_dot.cross(&w);
        [top.x, top.y, top.z, alpha[0], alpha[1], alpha[2]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lever(k: f64) -> GraspLever {
        GraspLever {
            r_world: Vector3::new(0.3 * k, -0.7, 0.2 + k),
            twist: Vector6::new(0.1, -0.4, 0.9, 1.3 * k, -0.6, 0.8),
        }
    }

    fn close(what: &str, got: &[f64], want: &[f64], tol: f64) {
        for (i, (g, w)) in got.iter().zip(want).enumerate() {
            assert!((g - w).abs() <= tol * w.abs().max(1.0), "{what}[{i}]: {g} vs {w}");
        }
    }

    /// Each product applied without the matrix equals the matrix product, and the matrices are
    /// consistent: `L_i L_i⁻¹ = I`, `L_iᵀ = (L_i)ᵀ`, `L_i⁻ᵀ = (L_i⁻¹)ᵀ`.
    #[test]
    fn products_equal_the_matrix_forms() {
        for k in [0.0, 1.0, -2.5] {
            let g = lever(k);
            let x = Vector6::new(1.5, -2.0, 0.25, 3.0, 0.5, -1.25);
            close("L_i L_i⁻¹", (g.l() * g.l_inv()).as_slice(), Matrix6::identity().as_slice(), 1e-15);
            close("L_i x", &g.l_times(x.as_slice()), (g.l() * x).as_slice(), 1e-15);
            close("c L_i⁻¹ x", &g.l_inv_times(x.as_slice(), 0.3), (g.l_inv() * x * 0.3).as_slice(), 1e-15);
            close("L_iᵀ x", &g.l_t_times(x.as_slice()), (g.l().transpose() * x).as_slice(), 1e-15);
            close("L_i⁻ᵀ x", &g.l_inv_t_times(x.as_slice()), (g.l_inv().transpose() * x).as_slice(), 1e-15);
        }
    }

    /// `L̇_i`, `d(L_i⁻¹)/dt` and the bias `L_i⁻ᵀJ̇q̇ + (d/dt L_i⁻¹)ᵀJq̇` are the time derivatives
    /// of `L_i`, `L_i⁻¹` and `L_i⁻ᵀ t(t)` while `ʷr_i` turns with the tool (`ṙ = ω × r`) and the
    /// tool twist changes at the rate `J̇q̇` (central differences of the exact rotation).
    #[test]
    fn rates_are_the_time_derivatives() {
        let g = lever(1.0);
        let jdqd = Vector6::new(0.7, 0.2, -0.3, 0.5, -1.1, 0.4);
        let h = 1e-6;
        let at = |t: f64| {
            let rot = nalgebra::Rotation3::new(g.omega() * t);
            GraspLever { r_world: rot * g.r_world, twist: g.twist + jdqd * t }
        };
        let (p, m) = (at(h), at(-h));
        let fd = |a: Matrix6<f64>, b: Matrix6<f64>| (a - b) / (2.0 * h);
        close("L̇_i", g.l_dot().as_slice(), fd(p.l(), m.l()).as_slice(), 1e-8);
        close("d(L_i⁻¹)/dt", g.l_inv_dot().as_slice(), fd(p.l_inv(), m.l_inv()).as_slice(), 1e-8);
        let (tp, tm) = (p.l_inv_t_times(p.twist.as_slice()), m.l_inv_t_times(m.twist.as_slice()));
        let want: Vec<f64> = tp.iter().zip(&tm).map(|(a, b)| (a - b) / (2.0 * h)).collect();
        close("CoM point bias", &g.l_inv_t_bias(&jdqd), &want, 1e-8);
    }
}
