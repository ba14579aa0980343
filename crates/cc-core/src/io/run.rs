//! Running a scenario: controller and simulator in a loop, samples to a sink at the log rate,
//! and the summary a user reads at the end (DESIGN §5).

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use nalgebra::DVector;

use crate::chain::optimal::FrictionMargins;
use crate::error::{DynamicsError, ModelError};
use crate::io::log_error::LogError;
use crate::io::sample::{Diagnostics, Sample, SampleSink};
use crate::io::scenario::Scenario;
use crate::sim::{SimError, Simulator};

/// Longest wall time between two calls of the progress callback of [`run`] (when a control
/// step is shorter).
pub const PROGRESS_PERIOD: std::time::Duration = std::time::Duration::from_millis(100);

/// Statistics of a run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Summary {
    /// Scenario name.
    pub name: String,
    /// Control steps taken.
    pub steps: usize,
    /// Simulated time, s.
    pub sim_time: f64,
    /// Wall time, s.
    pub wall_time: f64,
    /// Object position tracking error, RMS and max, m.
    pub position_error_rms: f64,
    /// Max position error, m.
    pub position_error_max: f64,
    /// Object orientation tracking error, RMS, rad.
    pub rotation_error_rms: f64,
    /// Max orientation error, rad.
    pub rotation_error_max: f64,
    /// `‖ε − ε_d‖` (true wrenches, controller's M), RMS.
    pub eps_error_rms: f64,
    /// Max `‖ε − ε_d‖`.
    pub eps_error_max: f64,
    /// Largest grasp drift, m.
    pub grasp_drift_m: f64,
    /// Largest grasp drift, rad.
    pub grasp_drift_rad: f64,
    /// `E(t) − E(0) − ∫τᵀq̇` at the end, J.
    pub energy_balance_final: f64,
    /// Largest `|E(t) − E(0) − ∫τᵀq̇|`, J.
    pub energy_balance_max: f64,
    /// Work done by the joint torques, J.
    pub work: f64,
    /// Per arm: largest `|τ_i|` (N·m) and largest `|τ_i| / effort_i`.
    pub torque_peaks: Vec<(f64, f64)>,
    /// Control steps in which some joint exceeded its effort limit.
    pub steps_over_limit: usize,
    /// Largest `|τ_j| / limit_j` of the applied torques over every joint with an effort limit
    /// and every instant (1 = at the limit).
    pub torque_ratio_max: f64,
    /// The smallest friction margin (N) over every declared contact and every instant at the
    /// log rate (None
    /// when no grasp declares contacts): negative means that, with the truth's rigid grasps
    /// realised by these contacts, some contact would have slipped
    /// ([`crate::chain::optimal::FrictionMargins`]).
    pub friction_margin_min: Option<f64>,
    /// Control steps of the `optimal` internal-force reference whose program was infeasible
    /// (or unsolved) and which kept the previous `ε_d`.
    pub optimal_infeasible_steps: usize,
    /// Mean and max wall time of a control step, ns.
    pub control_step_ns_mean: f64,
    /// Max control step time, ns.
    pub control_step_ns_max: f64,
    /// Why the run ended early, if it did.
    pub stopped: Option<RunStop>,
}

/// Why a run ended before its duration, with the step and the simulated time where there are
/// any. The message of each says the same in words (`… at step 12 (t = 0.0240 s): …`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunStop {
    /// The scenario cannot be run as given, before its first step: its length
    /// ([`Scenario::run_length`]), its initial state or its controller is refused (the error
    /// names the key).
    #[error("{0}")]
    Refused(ModelError),
    /// The caller's stop flag was raised (Ctrl-C, a signal, an exception in a progress callback).
    #[error("interrupted at step {step} (t = {time:.3} s)")]
    Interrupted {
        /// Control steps completed.
        step: usize,
        /// Simulated time, s.
        time: f64,
    },
    /// The controller has no answer at this state (e.g. an arm at a singularity).
    #[error("the controller failed at step {step} (t = {time:.4} s): {source}")]
    Controller {
        /// Control steps completed.
        step: usize,
        /// Simulated time, s.
        time: f64,
        /// The controller's error.
        source: DynamicsError,
    },
    /// The truth's dynamics have no answer at this state and torque.
    #[error("the dynamics failed at step {step} (t = {time:.4} s): {source}")]
    Dynamics {
        /// Control steps completed.
        step: usize,
        /// Simulated time, s.
        time: f64,
        /// The dynamics' error.
        source: DynamicsError,
    },
    /// The simulator stopped: the state diverged or a step could not be solved (the error has
    /// its step and time).
    #[error(transparent)]
    Simulation(SimError),
    /// Recording an instant failed (the record up to the previous instant is kept).
    #[error("logging failed at step {step} (t = {time:.4} s): {source}")]
    Log {
        /// Control steps completed.
        step: usize,
        /// Simulated time, s.
        time: f64,
        /// The record's error.
        source: LogError,
    },
    /// The record could not be finished (its summary and footer); the run itself ended.
    #[error("the log could not be finished: {0}")]
    LogUnfinished(LogError),
    /// A bug: the run panicked (caught at a binding's boundary). Please report it.
    #[error("internal error in closedchain's core (a bug; please report it): {0}")]
    Internal(String),
}

impl RunStop {
    /// Control steps completed when the run stopped (None: before it started or after it ended).
    pub fn step(&self) -> Option<usize> {
        match self {
            Self::Interrupted { step, .. }
            | Self::Controller { step, .. }
            | Self::Dynamics { step, .. }
            | Self::Log { step, .. } => Some(*step),
            Self::Simulation(e) => e.step(),
            Self::Refused(_) | Self::LogUnfinished(_) | Self::Internal(_) => None,
        }
    }

    /// Simulated time when the run stopped, s.
    pub fn time(&self) -> Option<f64> {
        match self {
            Self::Interrupted { time, .. }
            | Self::Controller { time, .. }
            | Self::Dynamics { time, .. }
            | Self::Log { time, .. } => Some(*time),
            Self::Simulation(e) => e.time(),
            Self::Refused(_) | Self::LogUnfinished(_) | Self::Internal(_) => None,
        }
    }

    /// Why, without the step and time: the underlying error's message.
    pub fn reason(&self) -> String {
        match self {
            Self::Interrupted { .. } => "interrupted".to_owned(),
            Self::Controller { source, .. } | Self::Dynamics { source, .. } => source.to_string(),
            Self::Log { source, .. } | Self::LogUnfinished(source) => source.to_string(),
            Self::Simulation(e) => e.reason(),
            Self::Refused(e) => e.to_string(),
            Self::Internal(m) => m.clone(),
        }
    }

    /// True for [`RunStop::Interrupted`].
    pub fn is_interrupt(&self) -> bool {
        matches!(self, Self::Interrupted { .. })
    }
}

impl Summary {
    /// Simulated seconds per wall second.
    pub fn real_time_factor(&self) -> f64 {
        if self.wall_time > 0.0 { self.sim_time / self.wall_time } else { f64::INFINITY }
    }
}

/// One value of a [`Summary`] field, as the fronts receive it ([`Summary::fields`]).
#[derive(Debug, Clone, PartialEq)]
pub enum SummaryValue<'a> {
    /// Text (the scenario's name).
    Text(&'a str),
    /// A count.
    Count(usize),
    /// A number (SI units as the field's doc says).
    Number(f64),
    /// A number that may be absent (`None`: nothing to report, e.g. no contacts declared).
    Maybe(Option<f64>),
    /// Per arm: `(peak |τ|, peak |τ|/limit)`.
    Peaks(&'a [(f64, f64)]),
    /// Why the run stopped early, in words, if it did.
    Stop(Option<String>),
}

impl Summary {
    /// Every field by the name the fronts use (Python's `summary` dict, its recomputation from a
    /// log, the tests), in this order: the one list of them.
    pub fn fields(&self) -> [(&'static str, SummaryValue<'_>); 24] {
        use SummaryValue::{Count, Maybe, Number, Peaks, Stop, Text};
        [
            ("name", Text(&self.name)),
            ("steps", Count(self.steps)),
            ("sim_time", Number(self.sim_time)),
            ("wall_time", Number(self.wall_time)),
            ("real_time_factor", Number(self.real_time_factor())),
            ("position_error_rms", Number(self.position_error_rms)),
            ("position_error_max", Number(self.position_error_max)),
            ("rotation_error_rms", Number(self.rotation_error_rms)),
            ("rotation_error_max", Number(self.rotation_error_max)),
            ("eps_error_rms", Number(self.eps_error_rms)),
            ("eps_error_max", Number(self.eps_error_max)),
            ("grasp_drift_m", Number(self.grasp_drift_m)),
            ("grasp_drift_rad", Number(self.grasp_drift_rad)),
            ("energy_balance_final", Number(self.energy_balance_final)),
            ("energy_balance_max", Number(self.energy_balance_max)),
            ("work", Number(self.work)),
            ("torque_peaks", Peaks(&self.torque_peaks)),
            ("steps_over_limit", Count(self.steps_over_limit)),
            ("torque_ratio_max", Number(self.torque_ratio_max)),
            ("friction_margin_min", Maybe(self.friction_margin_min)),
            ("optimal_infeasible_steps", Count(self.optimal_infeasible_steps)),
            ("control_step_ns_mean", Number(self.control_step_ns_mean)),
            ("control_step_ns_max", Number(self.control_step_ns_max)),
            ("stopped", Stop(self.stopped.as_ref().map(ToString::to_string))),
        ]
    }
}

impl std::fmt::Display for Summary {
    /// The table of [`summary_table`].
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&summary_table(&self.fields(), None))
    }
}

/// The summary table the command-line program prints (a [`Summary`]'s `Display`), from a
/// summary's fields by name as [`Summary::fields`] gives them: the one text of a summary, also
/// Python's `summary_table` (for a run's summary and one recomputed from a log). A field that
/// is not among `fields` reads `n/a` (a summary recomputed from a log has no step count), the
/// wall-time row is left out when it is not known (absent or NaN), and `source`, when given,
/// says where the numbers come from in a row of its own. Every line ends with a newline.
pub fn summary_table(fields: &[(&str, SummaryValue<'_>)], source: Option<&str>) -> String {
    use SummaryValue::{Count, Maybe, Number, Peaks, Stop, Text};
    use std::fmt::Write;
    let get = |name: &str| fields.iter().find(|(n, _)| *n == name).map(|(_, v)| v);
    let number = |name: &str| match get(name) {
        Some(Number(x)) => Some(*x),
        Some(Maybe(x)) => *x,
        Some(Count(n)) => Some(*n as f64),
        _ => None,
    };
    // `name`'s value written by `show`, or `n/a`.
    let shown = |name: &str, show: &dyn Fn(f64) -> String| number(name).map_or_else(|| "n/a".to_owned(), show);
    let e3 = |name: &str| shown(name, &|x| format!("{x:.3e}"));
    let count = |name: &str| match get(name) {
        Some(Count(n)) => Some(*n),
        _ => None,
    };
    let mut rows: Vec<(String, String)> = Vec::new();
    let mut row = |k: &str, v: String| rows.push((k.to_owned(), v));
    let steps = count("steps").map_or_else(String::new, |n| format!(" in {n} control steps"));
    row("simulated", format!("{} s{steps}", shown("sim_time", &|x| format!("{x:.3}"))));
    row("tracking error, position", format!("RMS {} m, max {} m", e3("position_error_rms"), e3("position_error_max")));
    row(
        "tracking error, rotation",
        format!("RMS {} rad, max {} rad", e3("rotation_error_rms"), e3("rotation_error_max")),
    );
    row("internal force error ‖ε−ε_d‖", format!("RMS {}, max {}", e3("eps_error_rms"), e3("eps_error_max")));
    row("max grasp drift", format!("{} m, {} rad", e3("grasp_drift_m"), e3("grasp_drift_rad")));
    row(
        "energy balance E−E₀−∫τᵀq̇",
        format!(
            "final {} J, max |…| {} J (work {} J)",
            e3("energy_balance_final"),
            e3("energy_balance_max"),
            shown("work", &|x| format!("{x:.3}"))
        ),
    );
    if let Some(Peaks(peaks)) = get("torque_peaks") {
        for (i, (peak, ratio)) in peaks.iter().enumerate() {
            row(&format!("torque peak, arm {}", i + 1), format!("{peak:.2} N·m ({:.0} % of its limit)", 100.0 * ratio));
        }
    }
    row("steps over a torque limit", count("steps_over_limit").map_or_else(|| "n/a".to_owned(), |n| n.to_string()));
    row("worst torque ratio", format!("{} % of a limit", shown("torque_ratio_max", &|x| format!("{:.0}", 100.0 * x))));
    if let Some(m) = number("friction_margin_min") {
        let verdict = if m < 0.0 { "would slip" } else { "holds" };
        row("smallest friction margin", format!("{m:.2} N ({verdict})"));
    }
    if let Some(n) = count("optimal_infeasible_steps").filter(|&n| n > 0) {
        row("optimal ε infeasible", format!("{n} steps (kept the previous ε_d)"));
    }
    let ns = |name: &str| shown(name, &|x| format!("{x:.0}"));
    row("control step", format!("mean {} ns, max {} ns", ns("control_step_ns_mean"), ns("control_step_ns_max")));
    if let Some(wall) = number("wall_time").filter(|w| !w.is_nan()) {
        row("wall time", format!("{wall:.3} s ({}× real time)", shown("real_time_factor", &|x| format!("{x:.1}"))));
    }
    if let Some(source) = source {
        row("summary", crate::error::printable(source).into_owned());
    }
    if let Some(Stop(Some(why))) = get("stopped") {
        row("STOPPED EARLY", crate::error::printable(why).into_owned());
    }
    let name = match get("name") {
        Some(Text(t)) => t,
        _ => "",
    };
    // A name from a file: no raw control characters on the user's terminal.
    let mut out = format!("{}\n", crate::error::printable(name));
    for (k, v) in rows {
        let _ = writeln!(out, "  {k:<28} {v}");
    }
    out
}

/// Runs `scenario` for `duration` s (default: the scenario's), recording samples at the log rate
/// into `sink` (when given) and the final instant `t = duration` too, calling `progress` with
/// the completed fraction about 100 times and at least every [`PROGRESS_PERIOD`] of wall time
/// (so that a caller can poll for Ctrl-C between control periods however long the run), and
/// stopping cleanly when `stop` becomes true. The sink is finished on every path. The summary
/// is returned even when the run stops early (`stopped` says why); a run the scenario's
/// [`Scenario::run_length`] refuses (`dt` longer than the duration, more than
/// `simulation.max_steps` integration steps) stops before its first step.
///
/// The statistics cover every evaluated instant, the final one included; `steps` counts the
/// control steps integrated (the final instant is evaluated, not stepped).
pub fn run(
    scenario: &Scenario,
    duration: Option<f64>,
    mut sink: Option<&mut dyn SampleSink>,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(f64),
) -> Summary {
    let wall = Instant::now();
    let mut summary = Summary { name: scenario.name.clone(), ..Summary::default() };
    let mut sums = Sums::default();
    let result = run_inner(scenario, duration, &mut sink, stop, progress, &mut summary, &mut sums);
    // RMS and means from whatever ran, also after an early stop.
    let s = sums.instants.max(1) as f64;
    summary.position_error_rms = (sums.position / s).sqrt();
    summary.rotation_error_rms = (sums.rotation / s).sqrt();
    summary.eps_error_rms = (sums.eps / s).sqrt();
    summary.control_step_ns_mean = sums.control_ns / s;
    if let Some(s) = sink.as_mut() {
        if let Err(e) = s.finish() {
            summary.stopped.get_or_insert(RunStop::LogUnfinished(e));
        }
    }
    if let Err(e) = result {
        summary.stopped = Some(e);
    }
    summary.wall_time = wall.elapsed().as_secs_f64();
    summary
}

/// Running sums of squares (and of step times) for the summary's RMS values and means.
#[derive(Debug, Default)]
struct Sums {
    position: f64,
    rotation: f64,
    eps: f64,
    control_ns: f64,
    /// Instants evaluated (the control steps and the final instant).
    instants: usize,
}

fn run_inner(
    sc: &Scenario,
    duration: Option<f64>,
    sink: &mut Option<&mut dyn SampleSink>,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(f64),
    out: &mut Summary,
    sums: &mut Sums,
) -> Result<(), RunStop> {
    let length = sc.run_length(duration).map_err(RunStop::Refused)?;
    let duration = duration.unwrap_or(sc.duration);
    let truth = &sc.truth;
    let (n, k) = (truth.dof(), truth.k());
    let c = truth.constraint_dim();
    let qd0 = vec![0.0; n];
    let mut sim = Simulator::new(truth, &sc.q0, &qd0, sc.sim).map_err(RunStop::Refused)?;
    let mut ctrl = sc.new_controller().map_err(RunStop::Refused)?;
    let mut friction = FrictionMargins::new(&sc.contacts)
        .map_err(|e| RunStop::Refused(ModelError::new("grasps.contacts", e.to_string())))?;
    // With equal arm models (the model error is in the payload and the grasps), the truth's
    // evaluation at the controller's state reuses the controller's per-arm terms.
    let share_arms = sim.truth().arms() == ctrl.model().arms();
    let dt = sc.sim.dt;
    let steps = usize::try_from(length.control_steps).map_err(|_| {
        RunStop::Refused(ModelError::new(
            "duration",
            format!("{duration} s is more control steps than this machine can count"),
        ))
    })?;
    let log_every = ((1.0 / sc.log_rate) / dt).round().max(1.0) as usize;
    let progress_every = (steps / 100).max(1);
    let mut last_progress = Instant::now();

    // Squeeze geometry: tool points in the object frame (constant).
    let points_obj = truth.grasp_points_in_object();
    let mut f_internal = DVector::zeros(6 * k);
    let mut measured = DVector::zeros(6 * k);
    let mut have_measurement = false;
    let mut eps_true = DVector::zeros(c);
    let mut tau = DVector::zeros(n);
    let (mut q, mut qd) = (DVector::zeros(n), DVector::zeros(n));
    let effort: Vec<f64> = truth.arms().iter().flat_map(|a| a.joints().iter().map(|j| j.limits.effort)).collect();
    out.torque_peaks = vec![(0.0, 0.0); k];

    // The last pass evaluates and logs the final instant (t = duration) without stepping.
    for step in 0..=steps {
        let last = step == steps;
        if stop.load(Ordering::Relaxed) {
            return Err(RunStop::Interrupted { step, time: sim.time() });
        }
        let t = sim.time();
        let reference = sc.trajectory.sample(t);
        let internal = sc.internal_force.reference_at(&reference.pose.rotation, &points_obj, f_internal.as_mut_slice());
        let t0 = Instant::now();
        q.copy_from(sim.q());
        qd.copy_from(sim.qd());
        let meas = if have_measurement { Some(measured.as_slice()) } else { None };
        let cmd = ctrl
            .step_with(q.as_slice(), qd.as_slice(), &reference, internal, meas, dt)
            .map_err(|source| RunStop::Controller { step, time: t, source })?;
        tau.copy_from(cmd);
        let step_ns = t0.elapsed().as_nanos() as f64;
        // The truth at this state and torque: the wrist sensors, the log.
        let arms = if share_arms { Some(ctrl.arms_mut()) } else { None };
        let truth_now =
            sim.evaluate_sharing(tau.as_slice(), arms).map_err(|source| RunStop::Dynamics { step, time: t, source })?;
        measured.copy_from(truth_now.wrenches());
        have_measurement = true;
        // The step succeeded: it has every output.
        let (Some(red), Some(eps_desired), Some(report), Some(tau_commanded)) =
            (ctrl.reduced_data(), ctrl.eps_desired(), ctrl.report(), ctrl.tau_unsaturated())
        else {
            return Err(RunStop::Internal("a control step that succeeded left no output".to_owned()));
        };
        eps_true.gemv(1.0, red.m(), &measured, 0.0);
        let eps_err = eps_true.iter().zip(eps_desired.iter()).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
        let pe = report.pose_error;
        let (ep, er) = (pe.fixed_rows::<3>(0).norm(), pe.fixed_rows::<3>(3).norm());
        let grasp = truth_now.grasp_error();
        let (balance, energy) = truth_now.energy_balance();
        sums.position += ep * ep;
        sums.rotation += er * er;
        sums.eps += eps_err * eps_err;
        sums.control_ns += step_ns;
        sums.instants += 1;
        out.position_error_max = out.position_error_max.max(ep);
        out.rotation_error_max = out.rotation_error_max.max(er);
        out.eps_error_max = out.eps_error_max.max(eps_err);
        out.grasp_drift_m = out.grasp_drift_m.max(grasp.translation);
        out.grasp_drift_rad = out.grasp_drift_rad.max(grasp.rotation);
        out.energy_balance_max = out.energy_balance_max.max(balance.abs());
        out.energy_balance_final = balance;
        out.control_step_ns_max = out.control_step_ns_max.max(step_ns);
        if report.limit_violations > 0 {
            out.steps_over_limit += 1;
        }
        // Friction margins at the log rate (a small SOCP per grasp with contacts), with a sink
        // or without: the summary is the same either way.
        let sampled = step % log_every == 0 || last;
        if sampled && !friction.is_empty() {
            let margins = friction.update(truth_now.wrenches().as_slice(), |i| truth_now.arms()[i].o_m_tool.rotation);
            if let Some(m) = margins.iter().copied().reduce(f64::min) {
                out.friction_margin_min = Some(out.friction_margin_min.map_or(m, |x| x.min(m)));
            }
        }
        out.optimal_infeasible_steps = ctrl.optimal_infeasible_steps();
        let mut torque_ratio = 0.0f64;
        for (i, arm) in truth.arms().iter().enumerate() {
            let off = truth.offset(i);
            for j in 0..arm.dof() {
                let t_abs = tau[off + j].abs();
                let peak = &mut out.torque_peaks[i];
                peak.0 = peak.0.max(t_abs);
                if effort[off + j].is_finite() && effort[off + j] > 0.0 {
                    peak.1 = peak.1.max(t_abs / effort[off + j]);
                    torque_ratio = torque_ratio.max(t_abs / effort[off + j]);
                }
            }
        }
        out.torque_ratio_max = out.torque_ratio_max.max(torque_ratio);
        if let Some(s) = sink.as_mut()
            && sampled
        {
            let a_qdot = truth_now.constraint_rate().iter().map(|v| v * v).sum::<f64>().sqrt();
            let sample = Sample {
                time: t,
                q: q.as_slice(),
                qd: qd.as_slice(),
                tau_commanded: tau_commanded.as_slice(),
                tau_applied: tau.as_slice(),
                truth: truth_now.state(),
                reference: &reference,
                pose_error: pe,
                eps: eps_true.as_slice(),
                eps_desired: eps_desired.as_slice(),
                diagnostics: Diagnostics {
                    grasp_error_m: grasp.translation,
                    grasp_error_rad: grasp.rotation,
                    a_qdot_norm: a_qdot,
                    energy_balance: balance,
                    energy,
                    schur_condition: truth_now.schur_condition_estimate(),
                    control_step_ns: step_ns,
                    torque_limit_violations: report.limit_violations,
                    torque_ratio,
                    optimal_infeasible_steps: ctrl.optimal_infeasible_steps(),
                },
                friction_margins: friction.margins(),
            };
            s.record(truth, &sample).map_err(|source| RunStop::Log { step, time: t, source })?;
        }
        if last {
            break;
        }
        let stepped = sim.step(tau.as_slice());
        out.steps = step + 1;
        out.sim_time = sim.time();
        out.work = sim.work();
        stepped.map_err(RunStop::Simulation)?;
        if step % progress_every == 0 || last_progress.elapsed() >= PROGRESS_PERIOD {
            last_progress = Instant::now();
            progress((step + 1) as f64 / steps as f64);
        }
    }
    progress(1.0);
    Ok(())
}

/// One instant of a closed-loop run: the state and the truth's joint acceleration under the
/// commanded torque.
#[derive(Debug, Clone, PartialEq)]
pub struct RunState {
    /// Joint positions.
    pub q: Vec<f64>,
    /// Joint velocities.
    pub qd: Vec<f64>,
    /// The truth's `q̈` at `(q, q̇)` under the controller's torque (consistent with the grasps).
    pub qdd: Vec<f64>,
}

/// The first `steps` control instants of `scenario`'s closed-loop run, as [`run`] steps them
/// (its controller with the measured wrenches fed back, its simulator), without logging: the
/// smooth sequence of nearby states a controller sees, e.g. to time or test a warm-started solve
/// along it.
pub fn run_states(scenario: &Scenario, steps: usize) -> Result<Vec<RunState>, RunStop> {
    let truth = &scenario.truth;
    let n = truth.dof();
    let mut sim = Simulator::new(truth, &scenario.q0, &vec![0.0; n], scenario.sim).map_err(RunStop::Refused)?;
    let mut ctrl = scenario.new_controller().map_err(RunStop::Refused)?;
    let points_obj = truth.grasp_points_in_object();
    let mut f_internal = DVector::zeros(6 * truth.k());
    let mut measured: Option<DVector<f64>> = None;
    let mut out = Vec::with_capacity(steps);
    for step in 0..steps {
        let t = sim.time();
        let reference = scenario.trajectory.sample(t);
        let internal =
            scenario.internal_force.reference_at(&reference.pose.rotation, &points_obj, f_internal.as_mut_slice());
        let (q, qd) = (sim.q().as_slice().to_vec(), sim.qd().as_slice().to_vec());
        let tau = ctrl
            .step_with(&q, &qd, &reference, internal, measured.as_ref().map(|m| m.as_slice()), scenario.sim.dt)
            .map_err(|source| RunStop::Controller { step, time: t, source })?
            .clone_owned();
        let now = sim.evaluate(tau.as_slice()).map_err(|source| RunStop::Dynamics { step, time: t, source })?;
        measured = Some(now.wrenches().clone_owned());
        out.push(RunState { q, qd, qdd: now.qdd().as_slice().to_vec() });
        sim.step(tau.as_slice()).map_err(RunStop::Simulation)?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn example() -> Summary {
        Summary {
            name: "carry\u{1b}".to_owned(),
            steps: 150,
            sim_time: 0.3,
            wall_time: 0.25,
            position_error_rms: 5.011e-6,
            position_error_max: 6.657e-6,
            rotation_error_rms: 2.165e-6,
            rotation_error_max: 5.588e-6,
            eps_error_rms: 4.347e-9,
            eps_error_max: 1.059e-8,
            grasp_drift_m: 1.658e-12,
            grasp_drift_rad: 2.132e-12,
            energy_balance_final: 3.331e-11,
            energy_balance_max: 3.331e-11,
            work: 0.724,
            torque_peaks: vec![(28.0, 0.19), (29.04, 0.6)],
            steps_over_limit: 2,
            torque_ratio_max: 0.6,
            friction_margin_min: Some(-0.5),
            optimal_infeasible_steps: 3,
            control_step_ns_mean: 4778.4,
            control_step_ns_max: 8263.6,
            stopped: Some(RunStop::Interrupted { step: 150, time: 0.3 }),
        }
    }

    #[test]
    fn the_summary_table_of_a_run() {
        let text = example().to_string();
        let expected = "\
carry\\u{1b}
  simulated                    0.300 s in 150 control steps
  tracking error, position     RMS 5.011e-6 m, max 6.657e-6 m
  tracking error, rotation     RMS 2.165e-6 rad, max 5.588e-6 rad
  internal force error ‖ε−ε_d‖ RMS 4.347e-9, max 1.059e-8
  max grasp drift              1.658e-12 m, 2.132e-12 rad
  energy balance E−E₀−∫τᵀq̇    final 3.331e-11 J, max |…| 3.331e-11 J (work 0.724 J)
  torque peak, arm 1           28.00 N·m (19 % of its limit)
  torque peak, arm 2           29.04 N·m (60 % of its limit)
  steps over a torque limit    2
  worst torque ratio           60 % of a limit
  smallest friction margin     -0.50 N (would slip)
  optimal ε infeasible         3 steps (kept the previous ε_d)
  control step                 mean 4778 ns, max 8264 ns
  wall time                    0.250 s (1.2× real time)
  STOPPED EARLY                interrupted at step 150 (t = 0.300 s)
";
        assert_eq!(text, expected);
        assert_eq!(summary_table(&example().fields(), None), expected, "Display is the table of the fields");
    }

    #[test]
    fn a_table_of_fields_that_are_not_known_says_so() {
        let s = example();
        // A summary recomputed from a log: no step count, no wall time, and where it comes from.
        let fields: Vec<_> = s
            .fields()
            .into_iter()
            .filter(|(name, _)| !["steps", "position_error_max"].contains(name))
            .map(|(name, v)| if name == "wall_time" { (name, SummaryValue::Number(f64::NAN)) } else { (name, v) })
            .collect();
        let text = summary_table(&fields, Some("recomputed from the logged samples"));
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[1], "  simulated                    0.300 s");
        assert_eq!(lines[2], "  tracking error, position     RMS 5.011e-6 m, max n/a m");
        assert!(!text.contains("wall time"), "{text}");
        assert_eq!(lines[lines.len() - 2], "  summary                      recomputed from the logged samples");
        assert_eq!(lines.len(), example().to_string().lines().count(), "one row less, one more");
    }
}
