//! An owned copy of what the log's messages need from one [`Sample`]: the simulation hands it
//! to the writer thread and goes on while the thread encodes and compresses.

use nalgebra::{DVector, Vector3, Vector6};

use super::layout::Layout;
use crate::arm::kinematics::frame_pose;
use crate::control::trajectory::ObjectReference;
use crate::io::sample::{Diagnostics, Sample};
use crate::spatial::Se3;

/// One instant, sized once for a [`Layout`] and refilled by [`Snapshot::copy_from`] (no
/// allocation: the log recycles snapshots).
#[derive(Debug, Clone)]
pub(super) struct Snapshot {
    /// Simulated time, s, and the same in ns (log time of every message).
    pub time: f64,
    pub ns: u64,
    /// `q, q̇`, commanded and applied `τ` (N each).
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub tau_commanded: Vec<f64>,
    pub tau_applied: Vec<f64>,
    /// Per arm: the world poses of its bodies (`ArmData::o_m_i`), copied from the sample.
    pub body_poses: Vec<Vec<Se3>>,
    /// Per arm: the world poses of its frames, placed from `body_poses` by
    /// [`Snapshot::place_frames`] on the writer thread.
    pub frame_poses: Vec<Vec<Se3>>,
    /// Per arm: the tool point `ʷp_tool`, m (tails of the force arrows).
    pub tool_points: Vec<Vector3<f64>>,
    /// `X_W_obj` and the object twist `[v_c; ω]` of the truth.
    pub object_pose: Se3,
    pub object_twist: Vector6<f64>,
    /// True contact wrenches: total, motion-inducing, internal (6k each).
    pub wrenches: DVector<f64>,
    pub motion_wrenches: DVector<f64>,
    pub internal_wrenches: DVector<f64>,
    /// The object reference and the pose error `[p_d − p; log(R_d Rᵀ)]`.
    pub reference: ObjectReference,
    pub pose_error: Vector6<f64>,
    /// `ε` and `ε_d` (6(k−1) each).
    pub eps: Vec<f64>,
    pub eps_desired: Vec<f64>,
    pub diagnostics: Diagnostics,
    /// The friction margins of the declared contacts (their number is the scenario's, not the
    /// model's: reserved for [`RESERVED_CONTACTS`], grown once beyond).
    pub friction_margins: Vec<f64>,
}

/// Contacts a snapshot has room for without allocating (eight pad corners per grasp of four
/// arms).
const RESERVED_CONTACTS: usize = 32;

impl Snapshot {
    /// A snapshot sized for `layout`, zeroed.
    pub fn new(layout: &Layout) -> Self {
        let (n, k) = (layout.dof, layout.k);
        Self {
            time: 0.0,
            ns: 0,
            q: vec![0.0; n],
            qd: vec![0.0; n],
            tau_commanded: vec![0.0; n],
            tau_applied: vec![0.0; n],
            body_poses: layout.bodies_per_arm.iter().map(|&b| vec![Se3::identity(); b]).collect(),
            frame_poses: layout.frames_per_arm.iter().map(|&f| vec![Se3::identity(); f]).collect(),
            tool_points: vec![Vector3::zeros(); k],
            object_pose: Se3::identity(),
            object_twist: Vector6::zeros(),
            wrenches: DVector::zeros(6 * k),
            motion_wrenches: DVector::zeros(6 * k),
            internal_wrenches: DVector::zeros(6 * k),
            reference: ObjectReference::hold(Se3::identity()),
            pose_error: Vector6::zeros(),
            eps: vec![0.0; 6 * (k - 1)],
            eps_desired: vec![0.0; 6 * (k - 1)],
            diagnostics: Diagnostics::default(),
            friction_margins: Vec::with_capacity(RESERVED_CONTACTS),
        }
    }

    /// Copies `s` (whose sizes [`Layout::check`] has accepted) at `ns`.
    pub fn copy_from(&mut self, s: &Sample<'_>, ns: u64) {
        self.time = s.time;
        self.ns = ns;
        self.q.copy_from_slice(s.q);
        self.qd.copy_from_slice(s.qd);
        self.tau_commanded.copy_from_slice(s.tau_commanded);
        self.tau_applied.copy_from_slice(s.tau_applied);
        for ((poses, point), arm) in self.body_poses.iter_mut().zip(&mut self.tool_points).zip(s.truth.arms) {
            poses.copy_from_slice(&arm.o_m_i);
            *point = arm.o_m_tool.translation;
        }
        self.object_pose = *s.truth.object_pose;
        self.object_twist = *s.truth.object_twist;
        self.wrenches.copy_from(&s.truth.wrenches);
        self.motion_wrenches.copy_from(&s.truth.motion_wrenches);
        self.internal_wrenches.copy_from(&s.truth.internal_wrenches);
        self.reference = *s.reference;
        self.pose_error = s.pose_error;
        self.eps.copy_from_slice(s.eps);
        self.eps_desired.copy_from_slice(s.eps_desired);
        self.diagnostics = s.diagnostics;
        self.friction_margins.clear();
        self.friction_margins.extend_from_slice(s.friction_margins);
    }

    /// The frame poses from the body poses: `X_W_body · placement` (`X_W_base` for frames on
    /// the base), as [`crate::arm::kinematics::update_frame_poses`] places them.
    pub fn place_frames(&mut self, layout: &Layout) {
        for (((frames, bodies), placements), base) in
            self.frame_poses.iter_mut().zip(&self.body_poses).zip(&layout.frame_placements).zip(&layout.base_poses)
        {
            for (x, (body, placement)) in frames.iter_mut().zip(placements) {
                *x = frame_pose(bodies, base, *body, placement);
            }
        }
    }

    /// True when every number is finite — then every message of the instant can be written
    /// (the encoders name the field of any that is not).
    pub fn all_finite(&self) -> bool {
        let se3 = |x: &Se3| x.rotation.iter().chain(x.translation.iter()).all(|v| v.is_finite());
        let d = &self.diagnostics;
        let scalars = [
            d.grasp_error_m,
            d.grasp_error_rad,
            d.a_qdot_norm,
            d.energy_balance,
            d.energy,
            d.schur_condition,
            d.control_step_ns,
            d.torque_ratio,
        ];
        let vectors: [&[f64]; 15] = [
            &self.q,
            &self.qd,
            &self.tau_commanded,
            &self.tau_applied,
            self.object_twist.as_slice(),
            self.wrenches.as_slice(),
            self.motion_wrenches.as_slice(),
            self.internal_wrenches.as_slice(),
            self.reference.twist.as_slice(),
            self.pose_error.as_slice(),
            &self.eps,
            &self.eps_desired,
            &scalars,
            &[self.time],
            &self.friction_margins,
        ];
        vectors.iter().all(|v| v.iter().all(|x| x.is_finite()))
            && self.tool_points.iter().all(|p| p.iter().all(|x| x.is_finite()))
            && self.body_poses.iter().flatten().all(se3)
            && se3(&self.object_pose)
            && se3(&self.reference.pose)
    }
}
