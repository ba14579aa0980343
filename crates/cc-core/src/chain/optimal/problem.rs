//! What the optimal load distribution chooses and under which constraints: the cost, the joint
//! torque limits, the model of each grasp (rigid, or point contacts with Coulomb friction) and
//! optional bounds on `ε`. Validated once, when the workspace is built.

use nalgebra::Vector3;

use crate::chain::model::ClosedChainModel;
use crate::chain::optimal::error::OptimalError;

/// A point contact of a grasp with Coulomb friction.
///
/// `point` and `normal` are in the **tool frame** of the grasp's arm; `normal` is a unit vector,
/// the direction in which the gripper pushes on the object. The contact force `f_j` (world axes,
/// on the object) lies in the exact second-order cone `‖f_j − (n·f_j)n‖ ≤ μ (n·f_j)` (not a
/// pyramid), with `min_normal ≤ n·f_j ≤ max_normal`.
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    /// Contact point in the tool frame (m).
    pub point: Vector3<f64>,
    /// Unit push direction in the tool frame.
    pub normal: Vector3<f64>,
    /// Friction coefficient μ ≥ 0.
    pub mu: f64,
    /// Smallest normal force (N), ≥ 0: a grip margin.
    pub min_normal: f64,
    /// Largest normal force (N), ≥ `min_normal`; `f64::INFINITY` for none.
    pub max_normal: f64,
}

impl Contact {
    /// A contact without normal-force bounds (`min_normal = 0`, `max_normal = ∞`).
    pub fn new(point: Vector3<f64>, normal: Vector3<f64>, mu: f64) -> Self {
        Self { point, normal, mu, min_normal: 0.0, max_normal: f64::INFINITY }
    }
}

/// Two parallel-jaw pads at tool-frame `y = ±half_gap` pushing towards each other (normals
/// `∓y`), each a square of side `2 half_side` in the tool's x–z plane given by its four corners:
/// eight contacts with friction `mu` and normal forces ≥ `min_normal`.
pub fn parallel_jaw_pads(half_gap: f64, half_side: f64, mu: f64, min_normal: f64) -> Vec<Contact> {
    let mut out = Vec::with_capacity(8);
    for side in [1.0, -1.0] {
        for (dx, dz) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
            let mut c = Contact::new(
                Vector3::new(half_side * dx, half_gap * side, half_side * dz),
                Vector3::new(0.0, -side, 0.0),
                mu,
            );
            c.min_normal = min_normal;
            out.push(c);
        }
    }
    out
}

/// How one grasp may push on the object.
#[derive(Debug, Clone, PartialEq)]
pub enum GraspModel {
    /// A rigid grasp: any wrench `f_ci = [f; n]` (eq. 3) with `‖f‖ ≤ max_force` and
    /// `‖n‖ ≤ max_moment` (moment about the tool point); `f64::INFINITY` for no bound.
    Rigid {
        /// Largest force (N).
        max_force: f64,
        /// Largest moment about the tool point (N·m).
        max_moment: f64,
    },
    /// Point contacts: `f_ci = Σ_j [f_j; (R_i p_j) × f_j]`, each `f_j` in its friction cone.
    Contacts(Vec<Contact>),
}

impl GraspModel {
    /// A rigid grasp without bounds.
    pub fn rigid() -> Self {
        GraspModel::Rigid { max_force: f64::INFINITY, max_moment: f64::INFINITY }
    }
}

/// The objective, a convex quadratic in `ε`.
#[derive(Debug, Clone, PartialEq)]
pub enum Cost {
    /// `½ Σ_j w_j τ_j²`. `None`: `w_j = 1/τ_max,j²` where a limit is known (the problem's
    /// `torque_limits`, else the URDF effort limit), else `w_j = 1`.
    Torque {
        /// One non-negative weight per joint (N), or `None` for the default.
        weights: Option<Vec<f64>>,
    },
    /// `½ Σ_i (‖f_i‖² + ‖n_i‖²/ℓ²)` over the grasp wrenches `f_ci = [f_i; n_i]`.
    Wrench {
        /// The length ℓ > 0 (m) that makes moments comparable with forces.
        length: f64,
    },
    /// `½ ‖ε − ε_ref‖²` (ε as defined by the chain's distribution, eq. 9).
    Internal {
        /// `ε_ref`, length `6(k−1)`.
        eps_ref: Vec<f64>,
    },
}

/// The optimal-distribution problem (issue 14); see the module docs for the program it poses.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimalProblem {
    /// The objective.
    pub cost: Cost,
    /// `|τ_j| ≤ limit_j`, one per joint (N), `f64::INFINITY` for none; `None`: no limits.
    pub torque_limits: Option<Vec<f64>>,
    /// One per grasp (k).
    pub grasps: Vec<GraspModel>,
    /// `ε ≥ eps_lower` (6(k−1)), `-∞` entries for none.
    pub eps_lower: Option<Vec<f64>>,
    /// `ε ≤ eps_upper` (6(k−1)), `+∞` entries for none.
    pub eps_upper: Option<Vec<f64>>,
}

/// The relative tolerance on `‖normal‖ = 1`.
const UNIT_TOLERANCE: f64 = 1e-6;

impl OptimalProblem {
    /// The default problem for `model`: torque cost with default weights, no limits, rigid
    /// unbounded grasps, no bounds on `ε`.
    pub fn new(model: &ClosedChainModel) -> Self {
        Self {
            cost: Cost::Torque { weights: None },
            torque_limits: None,
            grasps: vec![GraspModel::rigid(); model.k()],
            eps_lower: None,
            eps_upper: None,
        }
    }

    /// The arms' URDF effort limits, in joint order (`f64::INFINITY` where a joint has none).
    pub fn urdf_torque_limits(model: &ClosedChainModel) -> Vec<f64> {
        model.arms().iter().flat_map(|a| a.joints().iter().map(|j| j.limits.effort)).collect()
    }

    /// Checks every length, sign and unit vector; the error names the entry and the reason.
    pub fn validate(&self, model: &ClosedChainModel) -> Result<(), OptimalError> {
        let (n, c, k) = (model.dof(), model.constraint_dim(), model.k());
        match &self.cost {
            Cost::Torque { weights: Some(w) } => {
                check_len("torque_weights", w, n)?;
                check_each("torque_weights", w, |v| v.is_finite() && v >= 0.0, "must be finite and ≥ 0")?;
            }
            Cost::Torque { weights: None } => {}
            Cost::Wrench { length } => {
                if !(length.is_finite() && *length > 0.0) {
                    return Err(OptimalError::problem(
                        "wrench cost length",
                        format!("is {length}; must be finite and > 0"),
                    ));
                }
            }
            Cost::Internal { eps_ref } => {
                check_len("eps_ref", eps_ref, c)?;
                check_each("eps_ref", eps_ref, f64::is_finite, "must be finite")?;
            }
        }
        if let Some(l) = &self.torque_limits {
            check_len("torque_limits", l, n)?;
            check_each("torque_limits", l, |v| v >= 0.0, "must be ≥ 0 (or inf for none)")?;
        }
        if self.grasps.len() != k {
            return Err(OptimalError::problem(
                "grasps",
                format!("expected one per arm ({k}), got {}", self.grasps.len()),
            ));
        }
        for (i, g) in self.grasps.iter().enumerate() {
            match g {
                GraspModel::Rigid { max_force, max_moment } => {
                    for (what, v) in [("max_force", max_force), ("max_moment", max_moment)] {
                        if !(*v >= 0.0) {
                            return Err(OptimalError::problem(
                                format!("grasp {i} {what}"),
                                format!("is {v}; must be ≥ 0 (or inf for none)"),
                            ));
                        }
                    }
                }
                GraspModel::Contacts(cs) => {
                    if cs.is_empty() {
                        return Err(OptimalError::problem(
                            format!("grasp {i} contacts"),
                            "is empty; give at least one contact (or a rigid grasp)",
                        ));
                    }
                    for (j, ct) in cs.iter().enumerate() {
                        validate_contact(ct).map_err(|(what, reason)| {
                            OptimalError::problem(format!("grasp {i} contact {j} {what}"), reason)
                        })?;
                    }
                }
            }
        }
        for (what, b) in [("eps_lower", &self.eps_lower), ("eps_upper", &self.eps_upper)] {
            if let Some(b) = b {
                check_len(what, b, c)?;
                check_each(what, b, |v| !v.is_nan(), "is NaN")?;
            }
        }
        if let (Some(lo), Some(hi)) = (&self.eps_lower, &self.eps_upper)
            && let Some(l) = (0..c).find(|&l| lo[l] > hi[l])
        {
            return Err(OptimalError::problem(
                format!("eps bounds [{l}]"),
                format!("lower {} > upper {}", lo[l], hi[l]),
            ));
        }
        Ok(())
    }

    /// The torque weights `w_j` of the torque cost (the default rule when `weights` is `None`).
    pub(crate) fn torque_weights(&self, model: &ClosedChainModel) -> Vec<f64> {
        if let Cost::Torque { weights: Some(w) } = &self.cost {
            return w.clone();
        }
        let urdf = Self::urdf_torque_limits(model);
        let limits = self.torque_limits.as_ref().unwrap_or(&urdf);
        limits.iter().map(|&l| if l.is_finite() && l > 0.0 { 1.0 / (l * l) } else { 1.0 }).collect()
    }
}

pub(crate) fn validate_contact(ct: &Contact) -> Result<(), (&'static str, String)> {
    if !ct.point.iter().all(|v| v.is_finite()) {
        return Err(("point", format!("{:?} must be finite", ct.point.as_slice())));
    }
    if !ct.normal.iter().all(|v| v.is_finite()) {
        return Err(("normal", format!("{:?} must be finite", ct.normal.as_slice())));
    }
    let norm = ct.normal.norm();
    if (norm - 1.0).abs() > UNIT_TOLERANCE {
        return Err(("normal", format!("has length {norm}; must be a unit vector")));
    }
    if !(ct.mu.is_finite() && ct.mu >= 0.0) {
        return Err(("mu", format!("is {}; must be finite and ≥ 0", ct.mu)));
    }
    if !(ct.min_normal.is_finite() && ct.min_normal >= 0.0) {
        return Err(("min_normal", format!("is {}; must be finite and ≥ 0", ct.min_normal)));
    }
    if !(ct.max_normal >= ct.min_normal) {
        return Err(("max_normal", format!("is {}; must be ≥ min_normal ({})", ct.max_normal, ct.min_normal)));
    }
    Ok(())
}

fn check_len(what: &str, v: &[f64], expected: usize) -> Result<(), OptimalError> {
    if v.len() == expected {
        Ok(())
    } else {
        Err(OptimalError::problem(what, format!("expected length {expected}, got {}", v.len())))
    }
}

fn check_each(what: &str, v: &[f64], ok: impl Fn(f64) -> bool, reason: &str) -> Result<(), OptimalError> {
    match v.iter().position(|&x| !ok(x)) {
        Some(i) => Err(OptimalError::problem(format!("{what}[{i}]"), format!("is {}; {reason}", v[i]))),
        None => Ok(()),
    }
}
