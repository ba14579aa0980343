//! An owned copy of what the log's messages need from one [`Sample`]: the simulation hands it
//! to the writer thread and goes on while the thread encodes and compresses.

use nalgebra::Vector3;

use super::fields::SignalRows;
use super::layout::Layout;
use crate::arm::kinematics::frame_pose;
use crate::io::sample::Sample;
use crate::io::signals::{SIGNALS, Width};
use crate::spatial::Se3;

/// One instant, sized once for a [`Layout`] and refilled by [`Snapshot::copy_from`] (no
/// allocation: the log recycles snapshots).
#[derive(Debug, Clone)]
pub(super) struct Snapshot {
    /// Simulated time, s, and the same in ns (log time of every message).
    pub time: f64,
    pub ns: u64,
    /// The row of every signal of [`SIGNALS`], one after another (what the own topics'
    /// fields are written from, [`super::fields`]); `starts` says where each begins.
    values: Vec<f64>,
    starts: [usize; SIGNALS.len() + 1],
    /// Per arm: the world poses of its bodies (`ArmData::o_m_i`), copied from the sample.
    pub body_poses: Vec<Vec<Se3>>,
    /// Per arm: the world poses of its frames, placed from `body_poses` by
    /// [`Snapshot::place_frames`] on the writer thread.
    pub frame_poses: Vec<Vec<Se3>>,
    /// Per arm: the tool point `ʷp_tool`, m (tails of the force arrows).
    pub tool_points: Vec<Vector3<f64>>,
    /// `X_W_obj` of the truth and the reference pose (`/tf` and `/scene`).
    pub object_pose: Se3,
    pub reference_pose: Se3,
}

/// Contacts a snapshot has room for without allocating (eight pad corners per grasp of four
/// arms); beyond, its rows grow once.
const RESERVED_CONTACTS: usize = 32;

impl Snapshot {
    /// A snapshot sized for `layout`, zeroed.
    pub fn new(layout: &Layout) -> Self {
        let (n, k) = (layout.dof, layout.k);
        let room = SIGNALS.iter().map(|s| s.width.row_len(n, k, RESERVED_CONTACTS)).sum();
        Self {
            time: 0.0,
            ns: 0,
            values: Vec::with_capacity(room),
            starts: [0; SIGNALS.len() + 1],
            body_poses: layout.bodies_per_arm.iter().map(|&b| vec![Se3::identity(); b]).collect(),
            frame_poses: layout.frames_per_arm.iter().map(|&f| vec![Se3::identity(); f]).collect(),
            tool_points: vec![Vector3::zeros(); k],
            object_pose: Se3::identity(),
            reference_pose: Se3::identity(),
        }
    }

    /// Copies `s` (whose arms [`Layout::check`] has accepted) at `ns`; then every signal's row
    /// must have its width for `layout` (an error names the first that has not).
    pub fn copy_from(&mut self, layout: &Layout, s: &Sample<'_>, ns: u64) -> Result<(), String> {
        self.time = s.time;
        self.ns = ns;
        self.values.clear();
        for (start, signal) in self.starts.iter_mut().zip(SIGNALS) {
            *start = self.values.len();
            (signal.push)(s, &mut self.values);
        }
        self.starts[SIGNALS.len()] = self.values.len();
        for ((poses, point), arm) in self.body_poses.iter_mut().zip(&mut self.tool_points).zip(s.truth.arms) {
            poses.copy_from_slice(&arm.o_m_i);
            *point = arm.o_m_tool.translation;
        }
        self.object_pose = *s.truth.object_pose;
        self.reference_pose = s.reference.pose;
        let rows = self.rows();
        for (i, signal) in SIGNALS.iter().enumerate() {
            let (got, want) = (rows.row(i).len(), signal.width.row_len(layout.dof, layout.k, 0));
            if got != want && signal.width != Width::Contacts {
                return Err(format!("sample.{} has length {got}, expected {want}", signal.name));
            }
        }
        Ok(())
    }

    /// The rows of every signal.
    pub fn rows(&self) -> SignalRows<'_> {
        SignalRows::new(&self.values, &self.starts)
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
        self.values.iter().all(|x| x.is_finite())
            && self.time.is_finite()
            && self.tool_points.iter().all(|p| p.iter().all(|x| x.is_finite()))
            && self.body_poses.iter().flatten().all(se3)
            && se3(&self.object_pose)
            && se3(&self.reference_pose)
    }
}
