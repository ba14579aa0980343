//! The signals of a run: one row per recorded instant ([`Sample`]), by name. This is the one
//! list of their names, row widths and how each row is read from a sample; Python's
//! `SimulationResult` arrays are recorded by it (`crates/cc-py/src/run.rs`), the MCAP log copies
//! each instant by it and writes its own topics from these rows (`io::log::fields`),
//! and the names are `closedchain._native.SIGNALS`.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion};

use crate::io::sample::Sample;

/// The width of one row of a signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Width {
    /// One number per instant: an array of shape (T,).
    One,
    /// A fixed width `w`: (T, w).
    Fixed(usize),
    /// One per joint: (T, N).
    Joints,
    /// A wrench per arm: (T, k, 6).
    Wrenches,
    /// The internal-force coordinates: (T, 6(k−1)).
    Eps,
    /// One per declared point contact: (T, m).
    Contacts,
}

/// One recorded signal.
#[derive(Debug, Clone, Copy)]
pub struct Signal {
    /// Its name (Python's `SimulationResult` attribute and `simulate`'s array).
    pub name: &'static str,
    /// The width of a row.
    pub width: Width,
    /// A count (recorded as integers), not a measurement.
    pub count: bool,
    /// Appends this instant's row (its width's number of values) to `out`.
    pub push: fn(&Sample<'_>, &mut Vec<f64>),
}

impl Width {
    /// The shape of `t` rows for `n` joints, `k` arms and `m` declared contacts.
    pub fn shape(self, t: usize, n: usize, k: usize, m: usize) -> Vec<usize> {
        match self {
            Width::One => vec![t],
            Width::Fixed(w) => vec![t, w],
            Width::Joints => vec![t, n],
            Width::Wrenches => vec![t, k, 6],
            Width::Eps => vec![t, 6 * (k - 1)],
            Width::Contacts => vec![t, m],
        }
    }

    /// The number of values in one row for `n` joints, `k` arms and `m` declared contacts.
    pub fn row_len(self, n: usize, k: usize, m: usize) -> usize {
        match self {
            Width::One => 1,
            Width::Fixed(w) => w,
            Width::Joints => n,
            Width::Wrenches => 6 * k,
            Width::Eps => 6 * (k - 1),
            Width::Contacts => m,
        }
    }
}

/// The index in [`SIGNALS`] of the signal called `name`. It is evaluated in constants (the
/// log's field tables), where a name that is not a signal's is a compile error.
#[allow(clippy::panic)] // only in constant evaluation: the build fails, never a run
#[cfg_attr(not(feature = "mcap"), allow(dead_code))] // the log's tables use it
pub(crate) const fn signal_index(name: &str) -> usize {
    let mut i = 0;
    while i < SIGNALS.len() {
        if const_str_eq(SIGNALS[i].name, name) {
            return i;
        }
        i += 1;
    }
    panic!("no signal of this name in SIGNALS");
}

#[cfg_attr(not(feature = "mcap"), allow(dead_code))]
const fn const_str_eq(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// `(x, y, z, w)` of a rotation, the sign chosen so that `w ≥ 0` (as in the log).
pub fn quaternion_xyzw(r: &Matrix3<f64>) -> [f64; 4] {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    let s = if q.w < 0.0 { -1.0 } else { 1.0 };
    [s * q.i, s * q.j, s * q.k, s * q.w]
}

const fn signal(name: &'static str, width: Width, push: fn(&Sample<'_>, &mut Vec<f64>)) -> Signal {
    Signal { name, width, count: false, push }
}

const fn count(name: &'static str, push: fn(&Sample<'_>, &mut Vec<f64>)) -> Signal {
    Signal { name, width: Width::One, count: true, push }
}

/// Every signal of a run, in order: the vectors, then the scalar diagnostics from
/// `grasp_error_m` on (world axes; wrenches `f_ci` on the object at tool i,
/// `[f; n]`; quaternions `(x, y, z, w)` with `w ≥ 0`).
pub const SIGNALS: &[Signal] = &[
    signal("t", Width::One, |s, o| o.push(s.time)),
    signal("q", Width::Joints, |s, o| o.extend_from_slice(s.q)),
    signal("qd", Width::Joints, |s, o| o.extend_from_slice(s.qd)),
    signal("tau_commanded", Width::Joints, |s, o| o.extend_from_slice(s.tau_commanded)),
    signal("tau_applied", Width::Joints, |s, o| o.extend_from_slice(s.tau_applied)),
    signal("object_position", Width::Fixed(3), |s, o| o.extend_from_slice(s.truth.object_pose.translation.as_slice())),
    signal("object_orientation", Width::Fixed(4), |s, o| {
        o.extend_from_slice(&quaternion_xyzw(&s.truth.object_pose.rotation))
    }),
    signal("object_twist", Width::Fixed(6), |s, o| o.extend_from_slice(s.truth.object_twist.as_slice())),
    signal("desired_position", Width::Fixed(3), |s, o| o.extend_from_slice(s.reference.pose.translation.as_slice())),
    signal("desired_orientation", Width::Fixed(4), |s, o| {
        o.extend_from_slice(&quaternion_xyzw(&s.reference.pose.rotation))
    }),
    signal("desired_twist", Width::Fixed(6), |s, o| o.extend_from_slice(s.reference.twist.as_slice())),
    signal("desired_acceleration", Width::Fixed(6), |s, o| o.extend_from_slice(s.reference.acceleration.as_slice())),
    signal("pose_error", Width::Fixed(6), |s, o| o.extend_from_slice(s.pose_error.as_slice())),
    signal("wrenches", Width::Wrenches, |s, o| o.extend_from_slice(s.truth.wrenches.as_slice())),
    signal("motion_wrenches", Width::Wrenches, |s, o| o.extend_from_slice(s.truth.motion_wrenches.as_slice())),
    signal("internal_wrenches", Width::Wrenches, |s, o| o.extend_from_slice(s.truth.internal_wrenches.as_slice())),
    signal("eps", Width::Eps, |s, o| o.extend_from_slice(s.eps)),
    signal("eps_desired", Width::Eps, |s, o| o.extend_from_slice(s.eps_desired)),
    signal("friction_margins", Width::Contacts, |s, o| o.extend_from_slice(s.friction_margins)),
    signal("grasp_error_m", Width::One, |s, o| o.push(s.diagnostics.grasp_error_m)),
    signal("grasp_error_rad", Width::One, |s, o| o.push(s.diagnostics.grasp_error_rad)),
    signal("a_qdot_norm", Width::One, |s, o| o.push(s.diagnostics.a_qdot_norm)),
    signal("energy_balance", Width::One, |s, o| o.push(s.diagnostics.energy_balance)),
    signal("energy", Width::One, |s, o| o.push(s.diagnostics.energy)),
    signal("schur_condition", Width::One, |s, o| o.push(s.diagnostics.schur_condition)),
    signal("control_step_ns", Width::One, |s, o| o.push(s.diagnostics.control_step_ns)),
    count("torque_limit_violations", |s, o| o.push(s.diagnostics.torque_limit_violations as f64)),
    signal("torque_ratio", Width::One, |s, o| o.push(s.diagnostics.torque_ratio)),
    count("optimal_infeasible_steps", |s, o| o.push(s.diagnostics.optimal_infeasible_steps as f64)),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_quaternions_have_w_at_least_zero() {
        let mut names: Vec<&str> = SIGNALS.iter().map(|s| s.name).collect();
        names.sort_unstable();
        let before = names.len();
        names.dedup();
        assert_eq!(before, names.len(), "duplicate signal names");
        let half_turn = Matrix3::new(-1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0);
        let q = quaternion_xyzw(&half_turn);
        assert!(q[3] >= 0.0 && (q[2].abs() - 1.0).abs() < 1e-12, "{q:?}");
    }

    #[test]
    fn signal_index_finds_every_signal_and_rows_have_their_shape() {
        for (i, s) in SIGNALS.iter().enumerate() {
            assert_eq!(signal_index(s.name), i, "{}", s.name);
            let (n, k, m) = (12, 3, 5);
            assert_eq!(s.width.row_len(n, k, m), s.width.shape(1, n, k, m).iter().product::<usize>(), "{}", s.name);
        }
    }
}
