//! The immutable description of one serial arm (Pinocchio's `Model`).
//!
//! An [`ArmModel`] is built once — from a URDF ([`crate::arm::urdf`]) or from parts
//! ([`ArmModel::from_parts`]) — validated, and never changed by an algorithm. Every buffer an
//! algorithm writes lives in an [`crate::ArmData`].
//!
//! Body `i` is the child link of movable joint `i` with everything rigidly attached to it
//! (fixed joints and locked joints merged). Its frame is that link's frame.

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use crate::arm::physical::{InertiaPolicy, MAX_INERTIA, MAX_LENGTH, MAX_MASS, nearest_physical_inertia};
use crate::error::{InertiaError, ModelError};
use crate::spatial::{Inertia, Se3, unit};

/// The type of a movable joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis; `q` in rad. `continuous` joints are revolute without position
    /// limits.
    Revolute,
    /// Translation along the axis; `q` in m.
    Prismatic,
}

/// Position, velocity and effort limits of a joint (URDF `<limit>`); infinite when absent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lower position limit (rad or m).
    pub lower: f64,
    /// Upper position limit (rad or m).
    pub upper: f64,
    /// Velocity limit (rad/s or m/s), ≥ 0.
    pub velocity: f64,
    /// Effort limit (N·m or N), ≥ 0.
    pub effort: f64,
}

impl Default for JointLimits {
    fn default() -> Self {
        Self { lower: f64::NEG_INFINITY, upper: f64::INFINITY, velocity: f64::INFINITY, effort: f64::INFINITY }
    }
}

/// One movable joint of the chain.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Joint name (URDF).
    pub name: String,
    /// Name of the body frame this joint moves (its child link).
    pub link: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Unit axis in the joint (= child body) frame.
    pub axis: Vector3<f64>,
    /// Pose of the joint frame at `q = 0` in the previous body's frame (the base link's for
    /// joint 0), fixed joints in between folded in.
    pub placement: Se3,
    /// Limits.
    pub limits: JointLimits,
}

/// A named frame rigidly attached to a body (or to the base): every URDF link of the arm,
/// the tool frame included.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Link name.
    pub name: String,
    /// The body it is fixed to: `None` for the base link, `Some(i)` for body `i`.
    pub body: Option<usize>,
    /// Pose of the frame in that body's frame.
    pub placement: Se3,
    /// Index (into [`ArmModel::frames`]) of the parent link in the URDF tree, `None` for the base
    /// link. Logs publish each link relative to its parent, as a URDF viewer expects.
    pub parent: Option<usize>,
}

/// The parts of an arm, before validation.
#[derive(Debug, Clone)]
pub struct ArmParts {
    /// A name for messages and logs.
    pub name: String,
    /// Base link name.
    pub base_link: String,
    /// Pose of the base link in the world (`X_W_base`).
    pub base_pose: Se3,
    /// The movable joints from base to tip.
    pub joints: Vec<Joint>,
    /// Body inertias in their body frames, one per joint.
    pub bodies: Vec<Inertia>,
    /// Frames of the arm; must contain the tool frame.
    pub frames: Vec<Frame>,
    /// Index into `frames` of the tool frame (the URDF tip link).
    pub tool_frame: usize,
    /// Gravity in world axes, m/s².
    pub gravity: Vector3<f64>,
}

/// The default gravity, `(0, 0, −9.81)` m/s² in world axes.
pub const DEFAULT_GRAVITY: Vector3<f64> = Vector3::new(0.0, 0.0, -9.81);

/// A joint axis as forward kinematics uses it: a coordinate axis of the joint frame, `±x`, `±y`
/// or `±z` (every shipped arm: `+z`), whose rotation is two columns mixed by `cos q`, `sin q`,
/// or a general unit vector (Rodrigues). Derived from [`Joint::axis`] when the model is built.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum AxisKind {
    /// `±x`; the flag is true for `−x`.
    X(bool),
    /// `±y`.
    Y(bool),
    /// `±z`.
    Z(bool),
    /// Any other unit axis.
    General,
}

impl AxisKind {
    fn of(axis: &Vector3<f64>) -> Self {
        let is = |v: f64, one: bool| if one { v.abs() == 1.0 } else { v == 0.0 };
        match (axis.x, axis.y, axis.z) {
            (x, y, z) if is(x, true) && is(y, false) && is(z, false) => AxisKind::X(x < 0.0),
            (x, y, z) if is(x, false) && is(y, true) && is(z, false) => AxisKind::Y(y < 0.0),
            (x, y, z) if is(x, false) && is(y, false) && is(z, true) => AxisKind::Z(z < 0.0),
            _ => AxisKind::General,
        }
    }
}

/// The rotation of a joint placement as forward kinematics uses it: a signed permutation (URDF
/// origins with `rpy` in multiples of π/2, the common case: `R · P` is then `R`'s columns
/// picked and signed, no arithmetic), or general.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum PlacementRotation {
    /// Column `k` of `P` is `sign_k · e_{index_k}`, so column `k` of `R · P` is
    /// `sign_k · R[:, index_k]`. Entries within 1e-14 of 0 or ±1 count as exact (rpy of
    /// ±π/2 gives cos = 6e-17): a rounding-level difference.
    SignedPermutation([(usize, f64); 3]),
    /// Anything else.
    General,
}

impl PlacementRotation {
    fn of(r: &Matrix3<f64>) -> Self {
        let mut cols = [(0, 0.0); 3];
        let mut used = [false; 3];
        for (k, col) in cols.iter_mut().enumerate() {
            let mut found = None;
            for i in 0..3 {
                let v = r[(i, k)];
                if (v.abs() - 1.0).abs() <= 1e-14 {
                    if found.is_some() {
                        return PlacementRotation::General;
                    }
                    found = Some((i, v.signum()));
                } else if v.abs() > 1e-14 {
                    return PlacementRotation::General;
                }
            }
            match found {
                Some((i, sign)) if !used[i] => {
                    used[i] = true;
                    *col = (i, sign);
                }
                _ => return PlacementRotation::General,
            }
        }
        PlacementRotation::SignedPermutation(cols)
    }
}

/// An immutable, validated serial arm: `N` movable joints, their bodies, the tool frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmModel {
    name: String,
    base_link: String,
    base_pose: Se3,
    joints: Vec<Joint>,
    bodies: Vec<Inertia>,
    frames: Vec<Frame>,
    tool_frame: usize,
    gravity: Vector3<f64>,
    /// One per joint, from its axis.
    axis_kinds: Vec<AxisKind>,
    /// One per body: its rotational inertia is diagonal in the body frame.
    diagonal_inertia: Vec<bool>,
    /// One per joint, from its placement's rotation.
    placement_rotations: Vec<PlacementRotation>,
    /// How a non-physical body inertia was treated when the model was built.
    inertia_policy: InertiaPolicy,
    /// What was accepted or changed with a warning when the model was built.
    warnings: Vec<String>,
}

/// `|x| ≤ max` for every entry.
fn within(x: &[f64], max: f64) -> bool {
    x.iter().all(|v| v.abs() <= max)
}

impl ArmModel {
    /// Validates the parts and builds the model.
    ///
    /// Rejected: no joints; `bodies` and `joints` of different lengths; zero or non-finite
    /// axes; a non-rigid placement or base pose; negative mass, non-physical inertia; a massless
    /// movable leaf (the last body has neither mass nor inertia, so `D(q)` is singular); a
    /// tool frame index out of range; non-finite gravity; a mass, offset or inertia beyond the
    /// bounds of [`crate::arm::physical`].
    pub fn from_parts(parts: ArmParts) -> Result<Self, ModelError> {
        Self::from_parts_with(parts, InertiaPolicy::Refuse)
    }

    /// [`ArmModel::from_parts`], with `inertia` saying what to do with a body whose rotational
    /// inertia is not physical: refuse, accept with a warning, or replace it by the nearest
    /// physical one with a warning ([`ArmModel::warnings`]).
    pub fn from_parts_with(mut parts: ArmParts, inertia: InertiaPolicy) -> Result<Self, ModelError> {
        if parts.joints.is_empty() {
            return Err(ModelError::new(format!("arm '{}'", parts.name), "has no movable joint between base and tip"));
        }
        if parts.bodies.len() != parts.joints.len() {
            return Err(ModelError::new(
                format!("arm '{}'", parts.name),
                format!("{} joints but {} bodies", parts.joints.len(), parts.bodies.len()),
            ));
        }
        if !parts.base_pose.is_rigid(1e-9) || !parts.base_pose.translation.iter().all(|x| x.is_finite()) {
            return Err(ModelError::new(
                "base pose",
                "is not a rigid transform (rotation must be orthonormal, det +1)",
            ));
        }
        if !within(parts.base_pose.translation.as_slice(), MAX_LENGTH) {
            return Err(ModelError::new(
                "base pose",
                format!("translation {:?} m is beyond ±{MAX_LENGTH:e} m", parts.base_pose.translation.as_slice()),
            ));
        }
        if !parts.gravity.iter().all(|x| x.is_finite()) {
            return Err(ModelError::new("gravity", "must be finite"));
        }
        for j in parts.joints.iter_mut() {
            let what = || format!("joint '{}'", j.name);
            j.axis = unit(&j.axis).ok_or_else(|| ModelError::new(what(), "axis is zero or not finite"))?.into_inner();
            if !j.placement.is_rigid(1e-9) || !j.placement.translation.iter().all(|x| x.is_finite()) {
                return Err(ModelError::new(what(), "origin is not a rigid transform"));
            }
            if !within(j.placement.translation.as_slice(), MAX_LENGTH) {
                return Err(ModelError::new(
                    what(),
                    format!("origin {:?} m is beyond ±{MAX_LENGTH:e} m", j.placement.translation.as_slice()),
                ));
            }
            let l = &j.limits;
            if l.lower.is_nan() || l.upper.is_nan() || l.lower > l.upper {
                return Err(ModelError::new(what(), format!("limit lower {} > upper {}", l.lower, l.upper)));
            }
            if !(l.velocity >= 0.0) || !(l.effort >= 0.0) {
                return Err(ModelError::new(what(), "velocity and effort limits must be ≥ 0"));
            }
        }
        let mut warnings = Vec::new();
        for (b, j) in parts.bodies.iter_mut().zip(&parts.joints) {
            let what = || format!("body of joint '{}'", j.name);
            if !b.com.iter().all(|x| x.is_finite()) {
                return Err(ModelError::new(what(), "centre of mass is not finite"));
            }
            if b.mass.is_finite() && b.mass > MAX_MASS {
                return Err(ModelError::new(what(), format!("mass {:e} kg is beyond {MAX_MASS:e} kg", b.mass)));
            }
            if !within(b.com.as_slice(), MAX_LENGTH) {
                return Err(ModelError::new(
                    what(),
                    format!("centre of mass {:?} m is beyond ±{MAX_LENGTH:e} m", b.com.as_slice()),
                ));
            }
            if b.inertia_com.iter().all(|x| x.is_finite()) && !within(b.inertia_com.as_slice(), MAX_INERTIA) {
                return Err(ModelError::new(
                    what(),
                    format!("inertia entry {:e} kg·m² is beyond ±{MAX_INERTIA:e}", b.inertia_com.amax()),
                ));
            }
            if let Err(r) = validate_inertia(b.mass, &b.inertia_com) {
                // Mass and finiteness are never a matter of policy.
                let physical_only = r.policy_applies();
                match inertia {
                    InertiaPolicy::Warn if physical_only => {
                        warnings.push(format!("{}: {r}; accepted as it is (inertia policy 'warn')", what()))
                    }
                    InertiaPolicy::Fix if physical_only => {
                        b.inertia_com = nearest_physical_inertia(&b.inertia_com);
                        warnings.push(format!("{}: {r}; replaced by the nearest physical inertia", what()));
                    }
                    _ => return Err(ModelError::new(what(), r.to_string())),
                }
            }
        }
        let (last_j, last_b) = (&parts.joints[parts.joints.len() - 1], &parts.bodies[parts.bodies.len() - 1]);
        let moves_mass = match last_j.kind {
            JointKind::Prismatic => last_b.mass > 0.0,
            JointKind::Revolute => last_j.axis.dot(&(last_b.inertia_about(&Vector3::zeros()) * last_j.axis)) > 0.0,
        };
        if !moves_mass {
            return Err(ModelError::new(
                format!("joint '{}'", last_j.name),
                "moves no mass or inertia (massless movable leaf): the inertia matrix would be singular",
            ));
        }
        if parts.tool_frame >= parts.frames.len() {
            return Err(ModelError::new("tool frame", "index out of range"));
        }
        for (k, f) in parts.frames.iter().enumerate() {
            if f.body.is_some_and(|b| b >= parts.joints.len()) {
                return Err(ModelError::new(format!("frame '{}'", f.name), "attached to a body that does not exist"));
            }
            if f.parent.is_some_and(|p| p >= k) {
                return Err(ModelError::new(format!("frame '{}'", f.name), "its parent frame must come before it"));
            }
        }
        let axis_kinds = parts.joints.iter().map(|j| AxisKind::of(&j.axis)).collect();
        let diagonal_inertia = parts
            .bodies
            .iter()
            .map(|b| {
                let i = &b.inertia_com;
                i[(0, 1)] == 0.0
                    && i[(0, 2)] == 0.0
                    && i[(1, 2)] == 0.0
                    && i[(1, 0)] == 0.0
                    && i[(2, 0)] == 0.0
                    && i[(2, 1)] == 0.0
            })
            .collect();
        let placement_rotations = parts.joints.iter().map(|j| PlacementRotation::of(&j.placement.rotation)).collect();
        Ok(Self {
            axis_kinds,
            diagonal_inertia,
            placement_rotations,
            inertia_policy: inertia,
            warnings,
            name: parts.name,
            base_link: parts.base_link,
            base_pose: parts.base_pose,
            joints: parts.joints,
            bodies: parts.bodies,
            frames: parts.frames,
            tool_frame: parts.tool_frame,
            gravity: parts.gravity,
        })
    }

    /// A copy with another base pose (`X_W_base`); fails when it is not rigid.
    pub fn with_base_pose(&self, base_pose: Se3) -> Result<Self, ModelError> {
        let mut p = self.to_parts();
        p.base_pose = base_pose;
        Ok(Self::from_parts_with(p, self.inertia_policy)?.with_warnings(self.warnings.clone()))
    }

    /// A copy with another gravity vector (world axes).
    pub fn with_gravity(&self, gravity: Vector3<f64>) -> Result<Self, ModelError> {
        let mut p = self.to_parts();
        p.gravity = gravity;
        Ok(Self::from_parts_with(p, self.inertia_policy)?.with_warnings(self.warnings.clone()))
    }

    /// The same model with `warnings` as its build warnings (the URDF reader's, which name
    /// the file, line and link, replace the generic ones).
    pub(crate) fn with_warnings(mut self, warnings: Vec<String>) -> Self {
        self.warnings = warnings;
        self
    }

    /// What was accepted or changed with a warning when the model was built (a non-physical
    /// inertia under the `warn` or `fix` policy); empty for a clean model. Front ends print
    /// them.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The inertia policy the model was built with.
    pub fn inertia_policy(&self) -> InertiaPolicy {
        self.inertia_policy
    }

    /// The parts this model was built from (validated, axes normalised).
    pub fn to_parts(&self) -> ArmParts {
        ArmParts {
            name: self.name.clone(),
            base_link: self.base_link.clone(),
            base_pose: self.base_pose,
            joints: self.joints.clone(),
            bodies: self.bodies.clone(),
            frames: self.frames.clone(),
            tool_frame: self.tool_frame,
            gravity: self.gravity,
        }
    }

    /// Number of movable joints `N`.
    #[inline]
    pub fn dof(&self) -> usize {
        self.joints.len()
    }
    /// Arm name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Base link name.
    pub fn base_link(&self) -> &str {
        &self.base_link
    }
    /// Tool (tip) link name.
    pub fn tip_link(&self) -> &str {
        &self.frames[self.tool_frame].name
    }
    /// Pose of the base link in the world.
    pub fn base_pose(&self) -> &Se3 {
        &self.base_pose
    }
    /// The movable joints, base to tip.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }
    /// Body inertias in body frames.
    pub fn bodies(&self) -> &[Inertia] {
        &self.bodies
    }
    /// All frames (links) of the arm.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }
    /// The tool frame.
    pub fn tool(&self) -> &Frame {
        &self.frames[self.tool_frame]
    }
    /// Gravity, world axes.
    pub fn gravity(&self) -> &Vector3<f64> {
        &self.gravity
    }
    /// Total mass of the moving bodies, kg.
    pub fn total_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.mass).sum()
    }
    /// How each joint's axis enters forward kinematics.
    #[inline]
    pub(crate) fn axis_kinds(&self) -> &[AxisKind] {
        &self.axis_kinds
    }
    /// How each joint placement's rotation enters forward kinematics.
    #[inline]
    pub(crate) fn placement_rotations(&self) -> &[PlacementRotation] {
        &self.placement_rotations
    }
    /// Which bodies have a rotational inertia that is diagonal in their frame.
    #[inline]
    pub(crate) fn diagonal_inertia(&self) -> &[bool] {
        &self.diagonal_inertia
    }
    /// Joint names, base to tip.
    pub fn joint_names(&self) -> impl Iterator<Item = &str> {
        self.joints.iter().map(|j| j.name.as_str())
    }
}

/// Rotational inertia below which a violation is rounding noise, kg·m² (a 1 g body of 1 mm has
/// 1e-9).
pub const INERTIA_NOISE: f64 = 1e-12;

/// Checks a body's mass and rotational inertia about its CoM: mass ≥ 0 and finite; inertia
/// symmetric, positive semi-definite, and its principal moments satisfy the triangle
/// inequality (`I₁ + I₂ ≥ I₃`), the condition for a real mass distribution — each to within
/// 1e-9 of the largest entry or [`INERTIA_NOISE`], whichever is larger.
pub fn validate_inertia(mass: f64, i: &Matrix3<f64>) -> Result<(), InertiaError> {
    if !mass.is_finite() || mass < 0.0 {
        return Err(InertiaError::Mass { mass });
    }
    if !i.iter().all(|x| x.is_finite()) {
        return Err(InertiaError::NonFinite);
    }
    let scale = i.amax().max(1e-300);
    if (i - i.transpose()).amax() > 1e-12 * scale {
        return Err(InertiaError::NotSymmetric);
    }
    let ev = SymmetricEigen::new(*i).eigenvalues;
    // Relative to the body's own scale, and never below 1e-12 kg·m²: a numerically zero inertia
    // written with rounding noise (iCub's −5e-20) is zero, not an unphysical body.
    let tol = (1e-9 * scale).max(INERTIA_NOISE);
    let mut moments = [ev[0], ev[1], ev[2]];
    moments.sort_by(f64::total_cmp);
    let [a, b, c] = moments;
    if ev.iter().any(|&e| e < -tol) {
        return Err(InertiaError::NotPositive { moments: [a, b, c] });
    }
    if a + b < c - tol || a + c < b - tol || b + c < a - tol {
        return Err(InertiaError::Triangle { moments: [a, b, c] });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::rotation_from_rpy;

    #[test]
    fn axis_kinds_and_right_angle_placements_are_recognised() {
        assert_eq!(AxisKind::of(&Vector3::new(0.0, 0.0, 1.0)), AxisKind::Z(false));
        assert_eq!(AxisKind::of(&Vector3::new(0.0, -1.0, 0.0)), AxisKind::Y(true));
        assert_eq!(AxisKind::of(&Vector3::new(-1.0, 0.0, 0.0)), AxisKind::X(true));
        assert_eq!(AxisKind::of(&Vector3::new(0.0, 0.6, 0.8)), AxisKind::General);
        let half_pi = std::f64::consts::FRAC_PI_2;
        assert_eq!(
            PlacementRotation::of(&Matrix3::identity()),
            PlacementRotation::SignedPermutation([(0, 1.0), (1, 1.0), (2, 1.0)])
        );
        // rpy (π/2, 0, 0): columns x, z, −y; cos(π/2) = 6e-17 counts as 0.
        assert_eq!(
            PlacementRotation::of(&rotation_from_rpy([half_pi, 0.0, 0.0])),
            PlacementRotation::SignedPermutation([(0, 1.0), (2, 1.0), (1, -1.0)])
        );
        assert_eq!(PlacementRotation::of(&rotation_from_rpy([0.1, 0.0, 0.0])), PlacementRotation::General);
    }
}
