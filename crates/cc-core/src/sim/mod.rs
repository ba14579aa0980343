//! The simulator (DESIGN §5): the truth model of eq. (48), fixed-step integration with substeps,
//! Baumgarte stabilisation of the grasp error, optional projection of q and q̇, energy
//! bookkeeping and divergence detection.
//!
//! The truth is integrated with Example 1's `Φ = [L_1⁻¹; 0; …; 0]` (eq. 24: arm 1 carries the
//! load) and Ψ of eq. (13) — `q̈` and the true wrenches do not depend on the choice (§3). With
//! Ψ of eq. (13), `A q̇` is exactly the rate of the grasp error
//! `e_j = [p_obj(j+1) − p_obj(1); log(R_obj(j+1) R_obj(1)ᵀ)]` (object pose implied by arm j+1
//! minus that implied by arm 1). Baumgarte replaces eq. (47) by
//! `A q̈ + Ȧ q̇ = −2ζω₀ A q̇ − ω₀² e`. With Example 1, `ΦᵀJ` has zero columns for arms 2…k, so
//! `D = blockdiag(D_1 + J_1ᵀL_1⁻ᵀΛL_1⁻¹J_1, D_2, …, D_k)` (eq. 43) is block-diagonal, and every
//! evaluation solves eq. (48)–(50) arm by arm without assembling `D` or `A` — the strategy
//! [`crate::chain::forward_dynamics`] itself takes for this structure
//! ([`BlockStructure::solves_per_arm`](crate::chain::BlockStructure::solves_per_arm),
//! `chain/per_arm.rs`), here with the stabilisation and without the wrenches in the stages.
//!
//! The motion-inducing / internal split of the wrenches is the chain's own distribution's
//! (`Φ_user`): [`Simulator::evaluate`] computes it once per control step. The integration
//! stages compute `q̈` and ε alone.

use nalgebra::{DVector, Vector3};

use crate::arm::data::ArmData;
use crate::arm::energy::{kinetic_energy_after_velocities, potential_energy_after_fk};
use crate::arm::kinematics::forward_kinematics_unchecked;
use crate::chain::distribution::{self, DistributionData, DistributionSpec, LoadDistribution, NullBasis};
use crate::chain::{
    ClosedChainData, ClosedChainModel, PerArmSolve, grasp_error_from_vector, joint_space_model, shares_motion_wrenches,
    solve_after_model,
};
pub use crate::chain::{GraspError, grasp_error_of, grasp_error_vector};
use crate::error::{DynamicsError, InputError, ModelError, check_vector};
use crate::math::linalg::cholesky_solve_in_place;

mod evaluation;

pub use evaluation::{Evaluation, TruthState};

/// Fixed-step integrators.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integrator {
    /// `q̇ ← q̇ + h q̈(q, q̇)`, then `q ← q + h q̇` (symplectic-flavoured, first order).
    SemiImplicitEuler,
    /// Classical fourth-order Runge–Kutta on `(q, q̇)`, τ held over the step.
    Rk4,
}

/// Simulation settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimOptions {
    /// Control period, s: one [`Simulator::step`] advances this much. Default 1 ms — the one
    /// default of the library: a scenario without `simulation.dt`, Python's `Simulator(dt=…)`
    /// and `Controller.step(dt=…)` use the same.
    pub dt: f64,
    /// Integration substeps per control period.
    pub substeps: usize,
    /// Integrator.
    pub integrator: Integrator,
    /// Baumgarte natural frequency ω₀ (rad/s) and damping ζ on the grasp error; `None` = off.
    pub baumgarte: Option<(f64, f64)>,
    /// After each substep, project q back onto the grasp (Gauss–Newton, mass-weighted).
    pub project_q: bool,
    /// After each substep, project q̇ onto null(A) (mass-weighted).
    pub project_qd: bool,
    /// Stop when the grasp error exceeds this, m.
    pub max_grasp_error_m: f64,
    /// Stop when the grasp error exceeds this, rad.
    pub max_grasp_error_rad: f64,
    /// Stop when a joint rate exceeds this, rad/s or m/s.
    pub max_joint_rate: f64,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            dt: 1e-3,
            substeps: 1,
            integrator: Integrator::Rk4,
            baumgarte: Some((20.0, 1.0)),
            project_q: false,
            project_qd: false,
            max_grasp_error_m: 0.01,
            max_grasp_error_rad: 0.1,
            max_joint_rate: 50.0,
        }
    }
}

impl SimOptions {
    /// Checks the settings.
    pub fn validate(&self) -> Result<(), ModelError> {
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(ModelError::new("simulation dt", format!("{} must be finite and > 0", self.dt)));
        }
        if self.substeps == 0 {
            return Err(ModelError::new("simulation substeps", "must be ≥ 1"));
        }
        if let Some((w, z)) = self.baumgarte {
            if !(w.is_finite() && w >= 0.0 && z.is_finite() && z >= 0.0) {
                return Err(ModelError::new("baumgarte", "ω₀ and ζ must be finite and ≥ 0"));
            }
        }
        Ok(())
    }
}

/// Why a simulation stopped early.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum SimError {
    /// The state left the physical range.
    #[error("simulation diverged at step {step} (t = {time:.6} s): {reason}")]
    Diverged {
        /// Control step index.
        step: usize,
        /// Simulated time, s.
        time: f64,
        /// What was out of range.
        reason: String,
    },
    /// The dynamics could not be solved.
    #[error("simulation stopped at step {step} (t = {time:.6} s): {source}")]
    Dynamics {
        /// Control step index.
        step: usize,
        /// Simulated time, s.
        time: f64,
        /// The cause.
        source: DynamicsError,
    },
    /// A bad argument.
    #[error(transparent)]
    Input(#[from] InputError),
}

impl SimError {
    /// The control step at which the simulation stopped (None for a bad argument).
    pub fn step(&self) -> Option<usize> {
        match self {
            Self::Diverged { step, .. } | Self::Dynamics { step, .. } => Some(*step),
            Self::Input(_) => None,
        }
    }

    /// The simulated time at which it stopped, s (None for a bad argument).
    pub fn time(&self) -> Option<f64> {
        match self {
            Self::Diverged { time, .. } | Self::Dynamics { time, .. } => Some(*time),
            Self::Input(_) => None,
        }
    }

    /// Why, without the step and time.
    pub fn reason(&self) -> String {
        match self {
            Self::Diverged { reason, .. } => reason.clone(),
            Self::Dynamics { source, .. } => source.to_string(),
            Self::Input(e) => e.to_string(),
        }
    }
}

/// The simulator: state, truth model, workspaces.
#[derive(Debug, Clone)]
pub struct Simulator {
    truth: ClosedChainModel,
    /// The chain's own distribution: that of the motion / internal split.
    split: DistributionSpec,
    /// `Some(c)` when the split's `Φ_user,i = c_i L_i⁻¹` (load shares), decided with the chain.
    split_shares: Option<Vec<f64>>,
    split_data: DistributionData,
    options: SimOptions,
    data: ClosedChainData,
    q: DVector<f64>,
    qd: DVector<f64>,
    time: f64,
    steps: usize,
    energy0: f64,
    work: f64,
    // RK4 stages and scratch.
    k_q: [DVector<f64>; 4],
    k_v: [DVector<f64>; 4],
    q_tmp: DVector<f64>,
    v_tmp: DVector<f64>,
    q_start: DVector<f64>,
    /// `τ` of the last [`Simulator::evaluate`] while `data.qdd` still belongs to the current state.
    evaluated_tau: DVector<f64>,
    /// `q̇` of the state the per-arm terms in `data` belong to (the last evaluation or stage).
    evaluated_qd: DVector<f64>,
    fresh: bool,
    err: DVector<f64>,
    corr: DVector<f64>,
    /// `data` holds an evaluation ([`Simulator::evaluate`]) at the current state.
    evaluated: bool,
    /// The truth's forward dynamics arm by arm (eq. 48–50), taken from the truth's workspace.
    stage: PerArmSolve,
}

impl Simulator {
    /// A simulator of `truth` from `(q0, q̇0)`. It integrates `truth` with Example 1's Φ and Ψ
    /// of eq. (13) (physics unchanged; see the module doc) and splits the wrenches by `truth`'s
    /// own distribution.
    pub fn new(truth: &ClosedChainModel, q0: &[f64], qd0: &[f64], options: SimOptions) -> Result<Self, ModelError> {
        options.validate()?;
        let n = truth.dof();
        check_vector("q0", q0, n).map_err(|e| ModelError::new("initial state", e.to_string()))?;
        check_vector("qd0", qd0, n).map_err(|e| ModelError::new("initial state", e.to_string()))?;
        let split = truth.distribution().clone();
        let split_shares = truth.structure().shares().map(<[f64]>::to_vec);
        let split_data = DistributionData::new(truth.k());
        // Example 1's Φ (D block-diagonal) with Ψ of eq. (13) and no post-multiplier, whose A q̇
        // is the grasp-error rate.
        let mut shares = vec![0.0; truth.k()];
        shares[0] = 1.0;
        let truth = truth.with_distribution(DistributionSpec {
            phi: LoadDistribution::Shares(shares),
            psi: NullBasis::Eq13,
            psi_post: None,
        })?;
        let c = truth.constraint_dim();
        let z = || DVector::zeros(n);
        let mut data = ClosedChainData::new(&truth);
        let stage = data.per_arm.take().ok_or_else(|| {
            ModelError::new("truth", "Example 1's Φ with Ψ of eq. (13) is not solved arm by arm (a bug)")
        })?;
        let mut sim = Self {
            data,
            evaluated: false,
            stage,
            truth,
            split,
            split_shares,
            split_data,
            options,
            q: DVector::from_column_slice(q0),
            qd: DVector::from_column_slice(qd0),
            time: 0.0,
            steps: 0,
            energy0: 0.0,
            work: 0.0,
            k_q: [z(), z(), z(), z()],
            k_v: [z(), z(), z(), z()],
            q_tmp: z(),
            v_tmp: z(),
            q_start: z(),
            evaluated_tau: z(),
            evaluated_qd: z(),
            fresh: false,
            err: DVector::zeros(c),
            corr: DVector::zeros(c),
        };
        sim.energy0 = sim.energy();
        Ok(sim)
    }

    /// The truth model as integrated: the given chain with Example 1's Φ (arm 1 carries the
    /// load, eq. 24) and Ψ of eq. (13).
    pub fn truth(&self) -> &ClosedChainModel {
        &self.truth
    }
    /// The given chain's distribution: that of the motion / internal split in
    /// [`Simulator::evaluation`].
    pub fn split_distribution(&self) -> &DistributionSpec {
        &self.split
    }
    /// Settings.
    pub fn options(&self) -> &SimOptions {
        &self.options
    }
    /// Joint positions.
    pub fn q(&self) -> &DVector<f64> {
        &self.q
    }
    /// Joint rates.
    pub fn qd(&self) -> &DVector<f64> {
        &self.qd
    }
    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Control steps taken.
    pub fn steps(&self) -> usize {
        self.steps
    }
    /// The last [`Simulator::evaluate`], while the state is the one it evaluated (`None` after
    /// [`Simulator::step`] or [`Simulator::reset`], and before the first evaluation): `q̈`, the
    /// true wrenches and their split, ε, `Y`, the object's motion, the per-arm terms, the grasp
    /// error, `A q̇` and the energy balance — all of that one state.
    pub fn evaluation(&self) -> Option<Evaluation<'_>> {
        self.evaluated.then_some(Evaluation { sim: self })
    }

    /// Forward dynamics at the current state with `tau`, with stabilisation: `q̈`, the true
    /// contact wrenches and their split by the chain's own distribution, ε, the object
    /// acceleration, `Y`, conditioning ([`Evaluation`]).
    pub fn evaluate(&mut self, tau: &[f64]) -> Result<Evaluation<'_>, DynamicsError> {
        self.evaluate_sharing(tau, None)
    }

    /// [`Simulator::evaluate`] with the per-arm terms (kinematics, `D_i`, `C_i`, `J_iw`,
    /// `J̇_iq̇_i`) taken from `arms` when given: another chain's per-arm workspaces for equal arm
    /// models at the current state (the run loop passes the controller's). They are exchanged
    /// with this simulator's, not copied: afterwards `arms` holds the simulator's previous ones
    /// (of its last integration stage), which their owner must recompute before reading.
    pub(crate) fn evaluate_sharing(
        &mut self,
        tau: &[f64],
        arms: Option<&mut Vec<ArmData>>,
    ) -> Result<Evaluation<'_>, DynamicsError> {
        check_vector("tau", tau, self.truth.dof())?;
        self.forget_evaluation();
        match arms {
            Some(arms) => {
                std::mem::swap(&mut self.data.arms, arms);
                self.evaluated_qd.copy_from(&self.qd);
                self.stage.accelerations_after_arms(
                    &self.truth,
                    &mut self.data,
                    tau,
                    self.options.baumgarte,
                    &mut self.err,
                )?;
            }
            None => self.accelerations_at(false, tau)?,
        }
        self.stage.wrenches(&self.truth, &mut self.data);
        self.split_wrenches();
        self.evaluated_tau.copy_from_slice(tau);
        self.fresh = true;
        self.evaluated = true;
        Ok(Evaluation { sim: self })
    }

    /// `motion = Φ_user Y` (`Y = L f`, eq. 14 with `LΨ = 0`) and `internal = f − motion`, with
    /// `Φ_user` of the chain's own distribution at the current grasp geometry.
    fn split_wrenches(&mut self) {
        let d = &mut self.data;
        if let Some(c) = &self.split_shares {
            // Φ_user,i = c_i L_i⁻¹ (eq. 25–28): no need to form Φ.
            shares_motion_wrenches(c, &d.grasp, &d.y, &mut d.motion_wrenches);
        } else {
            distribution::evaluate(&self.split, &d.grasp, &d.object_pose.rotation, &mut self.split_data);
            d.motion_wrenches.gemv(1.0, &self.split_data.phi, &d.y, 0.0);
        }
        d.internal_wrenches.copy_from(&d.wrenches);
        d.internal_wrenches -= &d.motion_wrenches;
    }

    /// `q̈` of eq. (48) with stabilisation at the current state, or (with `stage`) at the RK4
    /// stage state `(q_tmp, v_tmp)`, into `data` (the integrator's fast path: no wrenches).
    fn accelerations_at(&mut self, stage: bool, tau: &[f64]) -> Result<(), DynamicsError> {
        self.evaluated = false;
        let (q, qd) = if stage { (&self.q_tmp, &self.v_tmp) } else { (&self.q, &self.qd) };
        self.evaluated_qd.copy_from(qd);
        self.stage.accelerations(
            &self.truth,
            &mut self.data,
            (q.as_slice(), qd.as_slice()),
            tau,
            self.options.baumgarte,
            &mut self.err,
        )
    }

    fn forget_evaluation(&mut self) {
        self.fresh = false;
        self.evaluated = false;
    }

    /// True when `data.qdd` holds the accelerations at the current state for `tau` (a preceding
    /// [`Simulator::evaluate`]); the first integration stage then reuses them.
    fn can_reuse(&self, tau: &[f64]) -> bool {
        self.fresh && self.evaluated_tau.as_slice() == tau
    }

    /// Restarts from `(q, q̇)` at time 0: energy reference, work and step count are reset.
    pub fn reset(&mut self, q: &[f64], qd: &[f64]) -> Result<(), InputError> {
        let n = self.truth.dof();
        check_vector("q", q, n)?;
        check_vector("qd", qd, n)?;
        self.q.copy_from_slice(q);
        self.qd.copy_from_slice(qd);
        self.time = 0.0;
        self.steps = 0;
        self.work = 0.0;
        self.forget_evaluation();
        self.energy0 = self.energy();
        Ok(())
    }

    /// Total mechanical energy `T + V` of arms and object at the current state, J.
    pub fn energy(&mut self) -> f64 {
        if joint_space_model(&self.truth, &mut self.data, self.q.as_slice(), self.qd.as_slice()).is_err() {
            return f64::NAN;
        }
        mechanical_energy(&self.truth, &self.data)
    }

    /// `E(t) − E(0) − ∫τᵀq̇ dt`, J: zero for an exact integration without stabilisation.
    pub fn energy_balance(&mut self) -> f64 {
        self.energy() - self.energy0 - self.work
    }

    /// Work done by the joint torques so far, J.
    pub fn work(&self) -> f64 {
        self.work
    }

    /// Grasp error at the current state (runs forward kinematics of each arm only).
    pub fn grasp_error(&mut self) -> GraspError {
        for (i, arm) in self.truth.arms().iter().enumerate() {
            let off = self.truth.offset(i);
            forward_kinematics_unchecked(arm, &mut self.data.arms[i], &self.q.as_slice()[off..off + arm.dof()]);
        }
        grasp_error_of(&self.truth, &self.data)
    }

    /// The grasp error at the state of the last dynamics evaluation — [`Simulator::evaluate`],
    /// or after [`Simulator::step`] its last integration stage — from its stabilisation error
    /// vector when Baumgarte is on, else from its kinematics (no extra work either way).
    fn grasp_error_of_last_stage(&self) -> GraspError {
        match self.options.baumgarte {
            Some(_) => grasp_error_from_vector(&self.err),
            None => grasp_error_of(&self.truth, &self.data),
        }
    }

    /// Updates every arm's frame poses (`evaluation().arms()[i].frame_poses`) from the
    /// kinematics of the last evaluation.
    pub fn update_frame_poses(&mut self) {
        for (arm, ad) in self.truth.arms().iter().zip(self.data.arms.iter_mut()) {
            crate::arm::kinematics::update_frame_poses(arm, ad);
        }
    }

    /// Advances one control period with torques `tau` held constant.
    ///
    /// Divergence is checked on every state the step integrates from (its grasp error, from
    /// the first stage's kinematics, which a preceding [`Simulator::evaluate`] provides) and on
    /// the state it ends in (finite, joint rates in range); the grasp error of the end state is
    /// checked by the next step, with the same step count and time in the error.
    pub fn step(&mut self, tau: &[f64]) -> Result<(), SimError> {
        let n = self.truth.dof();
        check_vector("tau", tau, n)?;
        let h = self.options.dt / self.options.substeps as f64;
        for _ in 0..self.options.substeps {
            self.q_start.copy_from(&self.q);
            if !self.can_reuse(tau) {
                self.accelerations_at(false, tau).map_err(|source| SimError::Dynamics {
                    step: self.steps,
                    time: self.time,
                    source,
                })?;
                self.evaluated_tau.copy_from_slice(tau);
                self.fresh = true;
            }
            self.check_grasp()?;
            match self.options.integrator {
                Integrator::SemiImplicitEuler => self.euler(tau, h),
                Integrator::Rk4 => self.rk4(tau, h),
            }
            .map_err(|source| SimError::Dynamics { step: self.steps, time: self.time, source })?;
            self.forget_evaluation();
            // ∫τᵀq̇ dt = τᵀΔq exactly for τ held over the substep.
            self.work += (0..n).map(|i| tau[i] * (self.q[i] - self.q_start[i])).sum::<f64>();
            if self.options.project_q {
                self.project_positions().map_err(|source| SimError::Dynamics {
                    step: self.steps,
                    time: self.time,
                    source,
                })?;
            }
            if self.options.project_qd {
                self.project_velocities().map_err(|source| SimError::Dynamics {
                    step: self.steps,
                    time: self.time,
                    source,
                })?;
            }
            self.time += h;
        }
        self.steps += 1;
        self.check_divergence()
    }

    fn euler(&mut self, tau: &[f64], h: f64) -> Result<(), DynamicsError> {
        if !self.can_reuse(tau) {
            self.accelerations_at(false, tau)?;
        }
        self.qd.axpy(h, &self.data.qdd, 1.0);
        self.q.axpy(h, &self.qd, 1.0);
        Ok(())
    }

    fn rk4(&mut self, tau: &[f64], h: f64) -> Result<(), DynamicsError> {
        let weights = [0.0, 0.5, 0.5, 1.0];
        for s in 0..4 {
            self.q_tmp.copy_from(&self.q);
            self.v_tmp.copy_from(&self.qd);
            if s > 0 {
                self.q_tmp.axpy(weights[s] * h, &self.k_q[s - 1], 1.0);
                self.v_tmp.axpy(weights[s] * h, &self.k_v[s - 1], 1.0);
            }
            if s > 0 || !self.can_reuse(tau) {
                self.accelerations_at(true, tau)?;
            }
            self.k_q[s].copy_from(&self.v_tmp);
            self.k_v[s].copy_from(&self.data.qdd);
        }
        for (x, k) in [(&mut self.q, &self.k_q), (&mut self.qd, &self.k_v)] {
            x.axpy(h / 6.0, &k[0], 1.0);
            x.axpy(h / 3.0, &k[1], 1.0);
            x.axpy(h / 3.0, &k[2], 1.0);
            x.axpy(h / 6.0, &k[3], 1.0);
        }
        Ok(())
    }

    /// Gauss–Newton, mass-weighted: `q ← q − D⁻¹Aᵀ(AD⁻¹Aᵀ)⁻¹ e`, three iterations at most.
    fn project_positions(&mut self) -> Result<(), DynamicsError> {
        for _ in 0..3 {
            prepare_projection(&self.truth, &mut self.data, self.q.as_slice(), self.qd.as_slice(), &mut self.v_tmp)?;
            grasp_error_vector(&self.truth, &self.data, &mut self.err);
            if self.err.amax() < 1e-13 {
                break;
            }
            self.corr.copy_from(&self.err);
            cholesky_solve_in_place(&self.data.chol_schur, &mut self.corr);
            self.q.gemv(-1.0, &self.data.d_inv_at, &self.corr, 1.0);
        }
        Ok(())
    }

    /// `q̇ ← q̇ − D⁻¹Aᵀ(AD⁻¹Aᵀ)⁻¹ A q̇`.
    fn project_velocities(&mut self) -> Result<(), DynamicsError> {
        prepare_projection(&self.truth, &mut self.data, self.q.as_slice(), self.qd.as_slice(), &mut self.v_tmp)?;
        self.corr.gemv(1.0, &self.data.a, &self.qd, 0.0);
        cholesky_solve_in_place(&self.data.chol_schur, &mut self.corr);
        self.qd.gemv(-1.0, &self.data.d_inv_at, &self.corr, 1.0);
        Ok(())
    }

    /// The end state of a step: finite, joint rates within the limit.
    fn check_divergence(&self) -> Result<(), SimError> {
        let fail = |reason: String| Err(SimError::Diverged { step: self.steps, time: self.time, reason });
        if let Some(i) = self.q.iter().chain(self.qd.iter()).position(|x| !x.is_finite()) {
            return fail(format!("state entry {i} is not finite"));
        }
        if let Some(i) = self.qd.iter().position(|x| x.abs() > self.options.max_joint_rate) {
            return fail(format!("joint {i} rate {:.3} exceeds {}", self.qd[i], self.options.max_joint_rate));
        }
        Ok(())
    }

    /// The grasp error of the current state within the limits, from `data` (which holds an
    /// evaluation at the current state: the stabilisation's error vector when it is on).
    fn check_grasp(&self) -> Result<(), SimError> {
        let e = self.grasp_error_of_last_stage();
        if e.translation > self.options.max_grasp_error_m || e.rotation > self.options.max_grasp_error_rad {
            let reason = format!("grasp error {:.3e} m / {:.3e} rad exceeds the limit", e.translation, e.rotation);
            return Err(SimError::Diverged { step: self.steps, time: self.time, reason });
        }
        Ok(())
    }
}

/// Fills the Cholesky factors and `D⁻¹Aᵀ` at `(q, q̇)` for the projections, by running the
/// solver with `τ = C + H_m q̇ + H_v` (`scratch`, length N).
fn prepare_projection(
    model: &ClosedChainModel,
    data: &mut ClosedChainData,
    q: &[f64],
    qd: &[f64],
    scratch: &mut DVector<f64>,
) -> Result<(), DynamicsError> {
    joint_space_model(model, data, q, qd)?;
    scratch.copy_from(&data.c);
    *scratch += &data.hm_qdot;
    *scratch += &data.hv;
    solve_after_model(model, data, scratch.as_slice()).map(|_| ())
}

/// `T + V` of the arms and the object, after [`joint_space_model`] (which leaves body
/// velocities from its RNEA pass), J.
pub fn mechanical_energy(model: &ClosedChainModel, data: &ClosedChainData) -> f64 {
    let mut e = 0.0;
    for (arm, ad) in model.arms().iter().zip(&data.arms) {
        e += kinetic_energy_after_velocities(ad) + potential_energy_after_fk(arm, ad);
    }
    e + object_energy(model, data)
}

/// [`mechanical_energy`] from each arm's `D_i` and the joint rates `qd` (N) of the state the
/// per-arm terms belong to: `T_i = ½ q̇_iᵀ D_i q̇_i`, and `V_i = −g · Σ_k m_k c_k` from the first
/// moments of the world inertias (equal to rounding; ≈ 5× cheaper than the sums over bodies).
fn mechanical_energy_from_mass_matrices(model: &ClosedChainModel, data: &ClosedChainData, qd: &[f64]) -> f64 {
    let mut e = 0.0;
    for (i, ad) in data.arms.iter().enumerate() {
        let n = ad.mass_matrix.nrows();
        let qd_i = &qd[model.offset(i)..model.offset(i) + n];
        let twice_t: f64 = ad
            .mass_matrix
            .as_slice()
            .chunks_exact(n)
            .zip(qd_i)
            .map(|(col, v)| v * col.iter().zip(qd_i).map(|(m, w)| m * w).sum::<f64>())
            .sum();
        let first_moment = ad.inertia.iter().fold(Vector3::zeros(), |acc, x| acc + x.h);
        e += 0.5 * twice_t - model.gravity().dot(&first_moment);
    }
    e + object_energy(model, data)
}

/// `T + V` of the object from its twist, pose and `K_c` in `data`, J.
fn object_energy(model: &ClosedChainModel, data: &ClosedChainData) -> f64 {
    let mut e = 0.0;
    let obj = model.object();
    let nu = &data.dist.object_twist;
    let v = nu.fixed_rows::<3>(0).into_owned();
    let w: Vector3<f64> = nu.fixed_rows::<3>(3).into_owned();
    e += 0.5 * obj.mass() * v.norm_squared() + 0.5 * w.dot(&(data.k_c * w));
    e -= obj.mass() * model.gravity().dot(&data.object_pose.translation);
    e
}

#[cfg(all(test, feature = "scenario"))]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::control::{Controller, InternalForceReference};
    use crate::io::scenario::Scenario;

    /// The energy of an evaluation (from `D_i` and `q̇`) equals [`Simulator::energy`] (sums over
    /// the bodies at the current state) along a controlled run; after a step there is no
    /// evaluation until the next one (its per-arm terms are then the last RK4 stage's).
    #[test]
    fn the_energy_of_the_last_evaluation_is_the_mechanical_energy() {
        let sc = Scenario::default_scenario().unwrap();
        let qd0 = vec![0.0; sc.truth.dof()];
        let mut sim = Simulator::new(&sc.truth, &sc.q0, &qd0, sc.sim).unwrap();
        let mut ctrl = Controller::new(sc.controller_model.clone(), sc.controller.clone()).unwrap();
        let eps_d = vec![5.0; sc.truth.constraint_dim()];
        for step in 0..200 {
            let (q, qd) = (sim.q().clone(), sim.qd().clone());
            let reference = sc.trajectory.sample(sim.time());
            let eps = InternalForceReference::Eps(&eps_d);
            let tau = ctrl.step_with(q.as_slice(), qd.as_slice(), &reference, eps, None, sc.sim.dt).unwrap().clone();
            let (_, e) = sim.evaluate(tau.as_slice()).unwrap().energy_balance();
            let want = sim.clone().energy();
            assert!((e - want).abs() <= 1e-12 * want.abs().max(1.0), "step {step}: {e} vs {want}");
            assert!(sim.evaluation().is_some());
            sim.step(tau.as_slice()).unwrap();
            assert!(sim.evaluation().is_none(), "after step {step}: no evaluation of the new state yet");
        }
    }

    /// The truth evaluated with the controller's per-arm terms equals its own evaluation, bit
    /// for bit, along a short controlled run of the default scenario.
    #[test]
    fn sharing_the_controllers_arm_terms_changes_nothing() {
        let sc = Scenario::default_scenario().unwrap();
        let n = sc.truth.dof();
        let qd0 = vec![0.0; n];
        let mut own = Simulator::new(&sc.truth, &sc.q0, &qd0, sc.sim).unwrap();
        let mut shared = own.clone();
        let mut ctrl = Controller::new(sc.controller_model.clone(), sc.controller.clone()).unwrap();
        assert!(own.truth().arms() == ctrl.model().arms());
        let eps_d = vec![1.0; sc.truth.constraint_dim()];
        for step in 0..50 {
            let t = own.time();
            let (q, qd) = (own.q().clone(), own.qd().clone());
            let reference = sc.trajectory.sample(t);
            let eps = InternalForceReference::Eps(&eps_d);
            let tau = ctrl.step_with(q.as_slice(), qd.as_slice(), &reference, eps, None, sc.sim.dt).unwrap().clone();
            let a = own.evaluate(tau.as_slice()).unwrap();
            let b = shared.evaluate_sharing(tau.as_slice(), Some(ctrl.arms_mut())).unwrap();
            for (what, x, y) in [
                ("qdd", a.qdd(), b.qdd()),
                ("wrenches", a.wrenches(), b.wrenches()),
                ("motion_wrenches", a.motion_wrenches(), b.motion_wrenches()),
                ("eps", a.eps(), b.eps()),
                ("internal_wrenches", a.internal_wrenches(), b.internal_wrenches()),
            ] {
                assert_eq!(x.as_slice(), y.as_slice(), "{what} at step {step}");
            }
            assert_eq!(a.y(), b.y(), "Y at step {step}");
            assert_eq!(a.constraint_rate(), b.constraint_rate());
            assert_eq!(
                own.data.chol_schur.as_slice(),
                shared.data.chol_schur.as_slice(),
                "factor of AD⁻¹Aᵀ at step {step}"
            );
            own.step(tau.as_slice()).unwrap();
            shared.step(tau.as_slice()).unwrap();
            assert_eq!(own.q().as_slice(), shared.q().as_slice(), "q after step {step}");
        }
    }
}
