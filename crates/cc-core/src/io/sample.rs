//! One logged instant of a simulation, and the trait of whatever records it (an MCAP file, a
//! Python result, a test). Everything is borrowed: recording copies only what it keeps.

use nalgebra::Vector6;

use crate::chain::ClosedChainModel;
use crate::control::trajectory::ObjectReference;
use crate::io::log_error::LogError;
pub use crate::sim::TruthState;

/// Scalar health signals of one instant (DESIGN §5–6).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Diagnostics {
    /// Largest grasp translation error between arm 1's and another arm's object pose, m.
    pub grasp_error_m: f64,
    /// Largest grasp rotation error, rad.
    pub grasp_error_rad: f64,
    /// `‖A q̇‖` (eq. 38), the velocity-level constraint residual.
    pub a_qdot_norm: f64,
    /// `E(t) − E(0) − ∫τᵀq̇ dt`, J.
    pub energy_balance: f64,
    /// Total mechanical energy `E(t)`, J.
    pub energy: f64,
    /// Lower bound of cond(A D⁻¹ Aᵀ) of the truth model.
    pub schur_condition: f64,
    /// Wall time of the last control step, ns.
    pub control_step_ns: f64,
    /// Joints whose commanded torque exceeded the effort limit.
    pub torque_limit_violations: usize,
    /// Largest `|τ_j| / limit_j` of the applied torques over the joints with an effort limit
    /// (1 = at the limit; 0 without limits).
    pub torque_ratio: f64,
    /// Control steps so far whose optimal internal-force program was infeasible and kept the
    /// previous `ε_d` (0 for the other kinds).
    pub optimal_infeasible_steps: usize,
}

/// One instant of a run.
#[derive(Debug, Clone, Copy)]
pub struct Sample<'a> {
    /// Simulated time, s.
    pub time: f64,
    /// Joint positions (N).
    pub q: &'a [f64],
    /// Joint rates (N).
    pub qd: &'a [f64],
    /// Torques the controller asked for (N).
    pub tau_commanded: &'a [f64],
    /// Torques applied to the truth (after saturation) (N).
    pub tau_applied: &'a [f64],
    /// The truth's state: object pose and twist, true wrenches (total, motion, internal), and
    /// each arm's body and tool poses.
    pub truth: TruthState<'a>,
    /// The object reference at this time.
    pub reference: &'a ObjectReference,
    /// `[p_d − p; log(R_d Rᵀ)]` of the object.
    pub pose_error: Vector6<f64>,
    /// `ε = M f` of the true wrenches in the controller's coordinates (6(k−1)).
    pub eps: &'a [f64],
    /// `ε_d` (6(k−1)).
    pub eps_desired: &'a [f64],
    /// Scalar diagnostics.
    pub diagnostics: Diagnostics,
    /// The friction margin of every declared contact under the true wrenches, N, grasp then
    /// contact order (empty when no grasp declares contacts; see
    /// [`crate::chain::optimal::FrictionMargins`]): negative would slip.
    pub friction_margins: &'a [f64],
}

/// Something that records samples. `finish` is called once, on every exit path (normal end,
/// error, interrupt); after it the record must be complete and readable.
pub trait SampleSink {
    /// Records one instant. `model` is the truth model.
    fn record(&mut self, model: &ClosedChainModel, sample: &Sample<'_>) -> Result<(), LogError>;
    /// Completes the record.
    fn finish(&mut self) -> Result<(), LogError>;
}
