//! The decoupled position / internal-force controller (report §7, eq. 66–69; DESIGN §5).
//!
//! `τ = τᵖ + τˢ` with `τᵖ = −(D[ΥȦ + ΓḂ] − H_m)Γν + C + H_v` (eq. 66) and
//! `τˢ = Aᵀτ_fˢ + DΓτ_pˢ` (eq. 67). With a perfect model the closed loop is `ν̇ = τ_pˢ`,
//! `ε = τ_fˢ` (eq. 68–69). Here `Γν` is the measured `q̇` (equal on the constraint manifold).
//!
//! Servo laws: `τ_pˢ` = [object acceleration command; self-motion command], where the object
//! command is PD in SE(3) with feedforward, `a_d + K_d(ν_d − ν) + K_p [p_d − p; log(R_d Rᵀ)]`, and
//! the self-motion command damps `Nᵀq̇` and pulls toward a posture, `−K_null Nᵀq̇ + K_posture
//! Nᵀ(q_posture − q)`; `τ_fˢ = ε_d + K_f,p (ε_d − ε_m) + K_f,i ∫(ε_d − ε_m) dt` with `ε_m = M f_m` the
//! internal-force coordinates of the measured wrist wrenches (the PI terms are optional).

mod optimal_reference;
pub mod trajectory;

use nalgebra::{DVector, DVectorView, Vector6};

use crate::arm::data::ArmData;
use crate::chain::optimal::{OptimalDistribution, OptimalError, OptimalProblem, OptimalResult};
use crate::chain::{
    ClosedChainData, ClosedChainModel, add_mass_matrix_times, joint_space_model, joint_space_model_for_control,
};
use crate::error::{DynamicsError, InputError, check_vector};
use crate::reduced::{ObjectTwist, Pseudovelocity, ReducedData, ReducedTerms};
use trajectory::ObjectReference;

/// Gains of the servo laws (per unit of mass-normalised acceleration: the controller already
/// cancels the dynamics, so these are `ω²` and `2ζω`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// Position stiffness, 1/s².
    pub kp_position: f64,
    /// Position damping, 1/s.
    pub kd_position: f64,
    /// Orientation stiffness, 1/s².
    pub kp_orientation: f64,
    /// Orientation damping, 1/s.
    pub kd_orientation: f64,
    /// Self-motion damping, 1/s (redundant arms).
    pub k_null: f64,
    /// Self-motion posture stiffness, 1/s² (0 = none).
    pub k_posture: f64,
    /// Internal-force proportional feedback on the measured ε (dimensionless, 0 = open loop).
    pub kp_force: f64,
    /// Internal-force integral feedback on the measured ε, 1/s (0 = none).
    pub ki_force: f64,
}

impl Default for Gains {
    fn default() -> Self {
        // ω = 10 rad/s, ζ = 1.
        Self {
            kp_position: 100.0,
            kd_position: 20.0,
            kp_orientation: 100.0,
            kd_orientation: 20.0,
            k_null: 10.0,
            k_posture: 0.0,
            kp_force: 0.0,
            ki_force: 0.0,
        }
    }
}

/// Controller settings.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerOptions {
    /// Servo gains.
    pub gains: Gains,
    /// Clamp torques to the URDF effort limits (otherwise only report).
    pub saturate: bool,
    /// Posture for the self-motion servo (length N), if any.
    pub posture: Option<Vec<f64>>,
    /// Bound on each integral term of the internal-force servo (anti-windup).
    pub integral_limit: f64,
}

impl Default for ControllerOptions {
    fn default() -> Self {
        Self { gains: Gains::default(), saturate: false, posture: None, integral_limit: 1e3 }
    }
}

/// The internal-force reference of a step.
#[derive(Debug, Clone, Copy)]
pub enum InternalForceReference<'a> {
    /// `ε_d` directly, in the controller's coordinates (6(k−1)).
    Eps(&'a [f64]),
    /// A desired internal wrench set (6k, e.g. from [`crate::chain::internal::squeeze_wrenches`]);
    /// the controller commands `ε_d = M f_d` at the current state.
    Wrenches(&'a [f64]),
    /// `ε_d` chosen by the controller's optimal load distribution ([`Controller::set_optimal`])
    /// at this step's state and commanded motion `q̈_d = Γτ_pˢ − (ΥȦ + ΓḂ)q̇` (issue 14; the
    /// previous `ε_d` when the program is infeasible): see the `optimal_reference` module docs.
    Optimal,
}

/// What the last step did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlReport {
    /// Object pose error `[p_d − p; log(R_d Rᵀ)]`.
    pub pose_error: Vector6<f64>,
    /// Joints whose command exceeded the effort limit.
    pub limit_violations: usize,
    /// Largest `|τ_i| / effort_i`.
    pub max_effort_ratio: f64,
    /// The step's internal-force reference was [`InternalForceReference::Optimal`] and its
    /// program was infeasible (or unsolved): `ε_d` is the previous step's.
    pub optimal_infeasible: bool,
}

/// The decoupled controller with its own (possibly imperfect) model, for the pseudovelocities
/// `P` (the built-in [`ObjectTwist`] by default; any [`Pseudovelocity`] whose first six rows of
/// `B` are `ΦᵀJ`). Steps allocate nothing with the built-in `P` (a user's `P` allocates what its
/// own methods allocate), except a step of [`InternalForceReference::Optimal`]: one allocation
/// per feasible solve (clarabel's), freely when infeasible (`optimal_reference` module docs).
#[derive(Debug, Clone)]
pub struct Controller<P: Pseudovelocity = ObjectTwist> {
    model: ClosedChainModel,
    options: ControllerOptions,
    chain: ClosedChainData,
    red: ReducedData,
    pv: P,
    tau_p: DVector<f64>,
    tau_f: DVector<f64>,
    eps_measured: DVector<f64>,
    eps_desired: DVector<f64>,
    integral: DVector<f64>,
    w: DVector<f64>,
    tau: DVector<f64>,
    tau_unsaturated: DVector<f64>,
    effort: Vec<f64>,
    report: ControlReport,
    optimal: Option<OptimalDistribution>,
    optimal_infeasible_steps: usize,
    /// The last step returned an error: its workspaces and outputs may be of no one state, and
    /// the accessors give None.
    failed: bool,
}

impl Controller {
    /// A controller for `model` (its payload may differ from the simulated truth) with the
    /// built-in pseudovelocities.
    pub fn new(model: ClosedChainModel, options: ControllerOptions) -> Result<Self, InputError> {
        let pv = ObjectTwist::new(&model);
        Self::with_pseudovelocity(model, options, pv)
    }
}

impl<P: Pseudovelocity> Controller<P> {
    /// A controller for `model` with the pseudovelocities `pv` (eq. 52): the servo acts on
    /// `ν = Bq̇`, its first six rows the object twist and the others self-motion coordinates.
    pub fn with_pseudovelocity(model: ClosedChainModel, options: ControllerOptions, pv: P) -> Result<Self, InputError> {
        let (n, c) = (model.dof(), model.constraint_dim());
        if let Some(p) = &options.posture {
            check_vector("posture", p, n)?;
        }
        let effort = model.arms().iter().flat_map(|a| a.joints().iter().map(|j| j.limits.effort)).collect();
        Ok(Self {
            chain: ClosedChainData::new(&model),
            red: ReducedData::new(&model),
            pv,
            tau_p: DVector::zeros(n - c),
            tau_f: DVector::zeros(c),
            eps_measured: DVector::zeros(c),
            eps_desired: DVector::zeros(c),
            integral: DVector::zeros(c),
            w: DVector::zeros(n),
            tau: DVector::zeros(n),
            tau_unsaturated: DVector::zeros(n),
            effort,
            report: ControlReport::default(),
            optimal: None,
            optimal_infeasible_steps: 0,
            failed: false,
            model,
            options,
        })
    }

    /// The controller's model.
    pub fn model(&self) -> &ClosedChainModel {
        &self.model
    }
    /// Settings.
    pub fn options(&self) -> &ControllerOptions {
        &self.options
    }
    /// Clears the integral, the null-space basis, `ε_d` and the count of optimal fallbacks (for
    /// a new run).
    pub fn reset(&mut self) {
        self.integral.fill(0.0);
        self.eps_desired.fill(0.0);
        self.optimal_infeasible_steps = 0;
        self.pv.reset();
    }

    /// Sets the optimal-distribution problem that [`InternalForceReference::Optimal`] solves at
    /// every step (on this controller's model); validated here, the error names the entry.
    pub fn set_optimal(&mut self, problem: OptimalProblem) -> Result<(), OptimalError> {
        self.optimal = Some(OptimalDistribution::new(&self.model, problem)?);
        Ok(())
    }

    /// The optimal problem set by [`Controller::set_optimal`], if any.
    pub fn optimal_problem(&self) -> Option<&OptimalProblem> {
        self.optimal.as_ref().map(OptimalDistribution::problem)
    }

    /// The optimal distribution's answer at the last [`InternalForceReference::Optimal`] step
    /// (None before one, and after a step that failed).
    pub fn optimal_result(&self) -> Option<&OptimalResult> {
        self.optimal.as_ref().filter(|o| !self.failed && o.result().cost.is_finite()).map(OptimalDistribution::result)
    }

    /// The value of the last step, or None when that step failed (see [`Controller::step`]).
    fn of_last_step<T>(&self, value: T) -> Option<T> {
        (!self.failed).then_some(value)
    }

    /// Steps of [`InternalForceReference::Optimal`] whose program was infeasible (or unsolved)
    /// and which kept the previous `ε_d`, since the controller was built or reset.
    pub fn optimal_infeasible_steps(&self) -> usize {
        self.optimal_infeasible_steps
    }

    /// `q̈_d = Γτ_pˢ − (ΥȦ + ΓḂ)q̇` of the last step (N): the joint acceleration the law
    /// commands, at which [`InternalForceReference::Optimal`] solves.
    ///
    /// This and every other output of a step ([`Controller::reduced_data`], `τ_pˢ`, `τ_fˢ`,
    /// `ε_m`, `ε_d`, the unsaturated torque, the report) is zero before the first step and None
    /// after a step that failed: such a step leaves its workspaces half-way between two states.
    pub fn qdd_desired(&self) -> Option<&DVector<f64>> {
        self.of_last_step(&self.w)
    }
    /// The closed-chain workspace of the last step. The law applies `D` as
    /// `blockdiag(D_i) + JᵀΦΛΦᵀJ` (eq. 43) from its terms; with the built-in pseudovelocities
    /// ([`Pseudovelocity::lean_control`]) it does not form `D` (nor, for load shares with Ψ of
    /// eq. 13, `Φ`, `Ψ` or their rates), so [`ClosedChainData::joint_space`] is `None` then and
    /// only [`ClosedChainData::arms`] is current; with a user's `P` the whole joint-space model
    /// is. After a run lent the per-arm workspaces to the simulator, and after a step that
    /// failed, neither is.
    pub fn chain_data(&self) -> &ClosedChainData {
        &self.chain
    }
    /// The per-arm workspaces of the last step, lent to the simulator's evaluation at the same
    /// state, which exchanges them for its own (the run loop): every step recomputes all the
    /// per-arm terms it reads, so what comes back needs no care.
    pub(crate) fn arms_mut(&mut self) -> &mut Vec<ArmData> {
        self.chain.current = Default::default();
        &mut self.chain.arms
    }
    /// The reduced model at the last step: `B`, `Ḃq̇`, `ν`, `M` and the bias `(ΥȦ + ΓḂ)q̇`;
    /// `Γ` and `Υ` only when the step formed them. The built-in pseudovelocities apply them arm
    /// by arm (through the Cholesky factor of `J_iwJ_iwᵀ`) without forming them (`None`); a
    /// user's `P` forms them by default. [`crate::reduced::reduced_after_model`] after
    /// [`crate::chain::joint_space_model`] gives them for any state.
    /// None after a step that failed.
    pub fn reduced_data(&self) -> Option<ReducedTerms<'_>> {
        self.of_last_step(ReducedTerms { red: &self.red })
    }
    /// `τ_pˢ` of the last step (pseudo-acceleration command, eq. 68); None after a failed step.
    pub fn tau_p(&self) -> Option<&DVector<f64>> {
        self.of_last_step(&self.tau_p)
    }
    /// `τ_fˢ` of the last step (internal-force command, eq. 69); None after a failed step.
    pub fn tau_f(&self) -> Option<&DVector<f64>> {
        self.of_last_step(&self.tau_f)
    }
    /// `ε_m = M f_m` of the measured wrenches at the last step (zero without measurement); None
    /// after a failed step.
    pub fn eps_measured(&self) -> Option<&DVector<f64>> {
        self.of_last_step(&self.eps_measured)
    }
    /// `ε_d` of the last step (6(k−1)); None after a failed step.
    pub fn eps_desired(&self) -> Option<&DVector<f64>> {
        self.of_last_step(&self.eps_desired)
    }
    /// The torque of the last step before saturation (equal to the returned one without
    /// `saturate`); None after a failed step.
    pub fn tau_unsaturated(&self) -> Option<&DVector<f64>> {
        self.of_last_step(&self.tau_unsaturated)
    }
    /// The last step's report; None after a failed step.
    pub fn report(&self) -> Option<&ControlReport> {
        self.of_last_step(&self.report)
    }

    /// One control step at state `(q, q̇)`: object reference, internal-force reference `ε_d`
    /// (6(k−1)), measured contact wrenches `f_m` (6k, `[f; n]` per grasp, for the force PI), and
    /// the control period `dt` (for the integral). Returns the joint torques (N).
    ///
    /// A step that returns an error leaves no output — it may have stopped half-way (a
    /// singular matrix, a non-finite torque), or been refused for its arguments: until the next
    /// step that succeeds, the accessors of the step's values give None and
    /// [`Controller::chain_data`] has neither per-arm terms nor a joint-space model.
    pub fn step(
        &mut self,
        q: &[f64],
        qd: &[f64],
        reference: &ObjectReference,
        eps_d: &[f64],
        measured_wrenches: Option<&[f64]>,
        dt: f64,
    ) -> Result<&DVector<f64>, DynamicsError> {
        self.step_with(q, qd, reference, InternalForceReference::Eps(eps_d), measured_wrenches, dt)
    }

    /// [`Controller::step`] with the internal-force reference in either form.
    pub fn step_with(
        &mut self,
        q: &[f64],
        qd: &[f64],
        reference: &ObjectReference,
        internal: InternalForceReference<'_>,
        measured_wrenches: Option<&[f64]>,
        dt: f64,
    ) -> Result<&DVector<f64>, DynamicsError> {
        // No output until the step succeeds (it may stop half-way): the joint-space model is
        // made current only once it is complete, and undone if a later part fails.
        self.failed = true;
        self.chain.current = Default::default();
        let (n, c) = (self.model.dof(), self.model.constraint_dim());
        match internal {
            InternalForceReference::Eps(e) => check_vector("eps_d", e, c)?,
            InternalForceReference::Wrenches(f) => check_vector("internal wrenches", f, 6 * self.model.k())?,
            InternalForceReference::Optimal if self.optimal.is_none() => {
                return Err(DynamicsError::NoOptimalProblem);
            }
            InternalForceReference::Optimal => {}
        }
        if let Some(f) = measured_wrenches {
            check_vector("measured_wrenches", f, 6 * self.model.k())?;
        }
        if self.pv.lean_control() {
            joint_space_model_for_control(&self.model, &mut self.chain, q, qd)?;
        } else {
            joint_space_model(&self.model, &mut self.chain, q, qd)?;
        }
        self.red.gamma_current = false;
        if let Err(e) = self.pv.for_control(&self.model, &self.chain, qd, &mut self.red) {
            return Err(self.stopped_half_way(e));
        }

        // Object servo: PD in SE(3) with feedforward.
        let g = &self.options.gains;
        let e = self.chain.object_pose.error_to(&reference.pose);
        self.report.pose_error = e;
        for i in 0..6 {
            let (kp, kd) = if i < 3 { (g.kp_position, g.kd_position) } else { (g.kp_orientation, g.kd_orientation) };
            self.tau_p[i] = reference.acceleration[i] + kd * (reference.twist[i] - self.red.nu[i]) + kp * e[i];
        }
        // Self-motion servo: rows 6.. of ν are Nᵀq̇; the posture term projects through the same rows.
        for r in 6..n - c {
            let mut posture = 0.0;
            if let (Some(p), true) = (&self.options.posture, g.k_posture != 0.0) {
                for k in 0..n {
                    posture += self.red.b[(r, k)] * (p[k] - q[k]);
                }
            }
            self.tau_p[r] = -g.k_null * self.red.nu[r] + g.k_posture * posture;
        }
        // q̈_d = Γτ_p − (ΥȦ + ΓḂ)q̇, the joint acceleration of eq. (68)'s closed loop.
        self.pv.control_products(&self.model, &self.chain, &mut self.red, &self.tau_p, &mut self.w);
        // Internal-force servo: ε_d, plus optional PI on ε_m = M f_m.
        self.report.optimal_infeasible = false;
        match internal {
            InternalForceReference::Eps(e) => self.eps_desired.copy_from_slice(e),
            InternalForceReference::Wrenches(f) => {
                self.eps_desired.gemv(1.0, &self.red.m, &DVectorView::from_slice(f, f.len()), 0.0);
            }
            InternalForceReference::Optimal => {
                if let Some(opt) = self.optimal.as_mut() {
                    let (model, w) = (&self.model, self.w.as_slice());
                    if !optimal_reference::optimal_eps(opt, model, q, qd, w, &mut self.eps_desired) {
                        self.optimal_infeasible_steps += 1;
                        self.report.optimal_infeasible = true;
                    }
                }
            }
        }
        self.eps_measured.fill(0.0);
        if let Some(f) = measured_wrenches {
            self.eps_measured.gemv(1.0, &self.red.m, &DVectorView::from_slice(f, f.len()), 0.0);
        }
        for r in 0..c {
            let mut cmd = self.eps_desired[r];
            if measured_wrenches.is_some() {
                let err = self.eps_desired[r] - self.eps_measured[r];
                let lim = self.options.integral_limit;
                self.integral[r] = (self.integral[r] + err * dt).clamp(-lim, lim);
                cmd += g.kp_force * err + g.ki_force * self.integral[r];
            }
            self.tau_f[r] = cmd;
        }
        // τ = C + H_v + H_m q̇ + D(Γτ_p − (ΥȦ + ΓḂ)q̇) + Aᵀτ_f   (eq. 66–67)
        self.tau.copy_from(&self.chain.c);
        self.tau += &self.chain.hv;
        self.tau += &self.chain.hm_qdot;
        add_mass_matrix_times(&self.model, &self.chain, self.w.as_slice(), self.tau.as_mut_slice());
        self.tau.gemv_tr(1.0, &self.chain.a, &self.tau_f, 1.0);

        self.tau_unsaturated.copy_from(&self.tau);
        let (mut violations, mut ratio) = (0, 0.0f64);
        for (t, &lim) in self.tau.iter_mut().zip(&self.effort) {
            if lim.is_finite() && lim > 0.0 {
                ratio = ratio.max(t.abs() / lim);
                if t.abs() > lim {
                    violations += 1;
                    if self.options.saturate {
                        *t = t.clamp(-lim, lim);
                    }
                }
            }
        }
        self.report.limit_violations = violations;
        self.report.max_effort_ratio = ratio;
        if !self.tau.iter().all(|x| x.is_finite()) {
            return Err(self.stopped_half_way(DynamicsError::NonFiniteResult { what: "the controller torque" }));
        }
        self.failed = false;
        Ok(&self.tau)
    }

    /// `e`, after undoing the currency of the joint-space model that a step made before it
    /// failed.
    fn stopped_half_way(&mut self, e: DynamicsError) -> DynamicsError {
        self.chain.current = Default::default();
        e
    }
}
