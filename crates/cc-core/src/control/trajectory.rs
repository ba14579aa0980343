//! Object trajectories: minimum-jerk (quintic) segments in SE(3) through waypoints (DESIGN §5).
//!
//! Between poses `X_a` and `X_b` over `T` seconds, with `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵`, `τ = t/T`:
//! `p = p_a + s Δp` and `R = exp(s φ) R_a`, `φ = log(R_b R_aᵀ)` (world axes). The axis of φ is
//! fixed, so `ω = ṡ φ` and `α = s̈ φ` exactly. Velocity and acceleration are zero at every
//! waypoint; after the last one the pose is held.

use nalgebra::{Vector3, Vector6};

use crate::error::ModelError;
use crate::spatial::{Se3, log_so3, rotation_about};

/// A reference for the object: pose, twist `[v_c; ω]` and acceleration `[v̇_c; ω̇]` of its CoM
/// frame, world axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectReference {
    /// `X_W_obj` desired.
    pub pose: Se3,
    /// Desired twist.
    pub twist: Vector6<f64>,
    /// Desired acceleration.
    pub acceleration: Vector6<f64>,
}

impl ObjectReference {
    /// Rest at `pose`.
    pub fn hold(pose: Se3) -> Self {
        Self { pose, twist: Vector6::zeros(), acceleration: Vector6::zeros() }
    }
}

/// A minimum-jerk path through waypoints.
#[derive(Debug, Clone, PartialEq)]
pub struct MinimumJerk {
    start: Se3,
    /// `(pose, duration of the segment that ends there)`.
    segments: Vec<(Se3, f64)>,
    /// Per segment: `log(R_to R_fromᵀ)`, the rotation it turns through (constant, kept).
    turns: Vec<Vector3<f64>>,
}

impl MinimumJerk {
    /// From the start pose and `(waypoint, seconds to reach it)` pairs. Durations must be > 0.
    pub fn new(start: Se3, waypoints: Vec<(Se3, f64)>) -> Result<Self, ModelError> {
        for (i, (_, d)) in waypoints.iter().enumerate() {
            if !(d.is_finite() && *d > 0.0) {
                return Err(ModelError::new(
                    format!("trajectory waypoint {i}"),
                    format!("duration {d} must be finite and > 0"),
                ));
            }
        }
        let mut from = start.rotation;
        let turns = waypoints
            .iter()
            .map(|(to, _)| {
                let phi = log_so3(&(to.rotation * from.transpose()));
                from = to.rotation;
                phi
            })
            .collect();
        Ok(Self { start, segments: waypoints, turns })
    }

    /// The start pose.
    pub fn start(&self) -> &Se3 {
        &self.start
    }

    /// The waypoints `(pose, seconds to reach it)`.
    pub fn segments(&self) -> &[(Se3, f64)] {
        &self.segments
    }

    /// Total duration, s.
    pub fn duration(&self) -> f64 {
        self.segments.iter().map(|(_, d)| d).sum()
    }

    /// The reference at time `t` (s from the start).
    pub fn sample(&self, t: f64) -> ObjectReference {
        let mut from = self.start;
        let mut t0 = 0.0;
        for ((to, d), phi) in self.segments.iter().zip(&self.turns) {
            if t < t0 + d {
                return segment(&from, to, phi, *d, (t - t0).max(0.0));
            }
            from = *to;
            t0 += d;
        }
        ObjectReference::hold(from)
    }
}

/// The minimum-jerk segment from `a` to `b` (turning through `phi = log(R_b R_aᵀ)`) at `t`.
fn segment(a: &Se3, b: &Se3, phi: &Vector3<f64>, duration: f64, t: f64) -> ObjectReference {
    let tau = t / duration;
    let s = tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau));
    let sd = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / duration;
    let sdd = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (duration * duration);
    let dp = b.translation - a.translation;
    let angle = phi.norm();
    let axis = if angle > 0.0 { phi / angle } else { Vector3::x() };
    let pose = Se3::new(rotation_about(&axis, s * angle) * a.rotation, a.translation + dp * s);
    let v = dp * sd;
    let w = phi * sd;
    let acc = dp * sdd;
    let alpha = phi * sdd;
    ObjectReference {
        pose,
        twist: Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z),
        acceleration: Vector6::new(acc.x, acc.y, acc.z, alpha.x, alpha.y, alpha.z),
    }
}
