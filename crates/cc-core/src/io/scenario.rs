//! Scenario files (TOML, DESIGN §5; feature `scenario`): arms, object, grasps, load
//! distribution, gains, internal-force reference, trajectory, simulation and logging settings.
//! Errors name the key and the reason.
//!
//! ```toml
//! name = "carry"
//! [[arms]]                       # one table per arm, in order
//! urdf = "../models/ur5.urdf"    # relative to the scenario file
//! tip = "tool0"
//! base_link = "base_link"        # optional (default: the URDF root)
//! base_pose = { xyz = [-0.75, 0, 0], rpy = [0, 0, 0] }
//! locked = { }                   # optional: joint name = value
//! [object]
//! mass = 3.0
//! box = [0.3, 0.3, 0.2]          # solid-box inertia unless `inertia` (3×3, object axes) is given
//! pose = { xyz = [0, 0, 0.45], rpy = [0, 0, 0] }   # where the object starts (assembly by IK)
//! [[grasps]]                     # one per arm: the TOOL frame's pose in the OBJECT frame
//! xyz = [-0.15, 0, 0]
//! rpy = [3.14159265, -0.78539816, 0]
//! contacts = [                   # optional: the pad's point contacts (tool frame), see below
//!   { point = [0.02, 0.03, 0], normal = [0, 0, 1], mu = 0.5, min_normal = 2.0, max_normal = 200.0 },
//! ]
//! [distribution]                 # example1 | example2 (shares) | example3 | non_squeezing (shares?)
//! kind = "example2"
//! shares = [0.5, 0.5]
//! [controller]                   # gains (see control::Gains), saturate, model_error
//! kp_position = 100.0
//! [controller.model_error]        # what the controller believes, against the truth
//! mass_scale = 0.8               # payload mass (and inertia) scale
//! inertia_scale = 1.0            # extra inertia scale
//! grasp_offset = [[0.003, 0, 0], [0, 0, 0]]   # per grasp, tool point offset (m, object frame)
//! [internal_force]               # squeeze (N, between grasps 1 and 2) or eps = [...]
//! squeeze = 20.0                 # or: kind = "optimal" (below)
//! [trajectory]                   # minimum-jerk through absolute world poses
//! waypoints = [ { xyz = [0.05, 0, 0.55], rpy = [0, 0, 0.3], duration = 2.0 } ]
//! [simulation]
//! duration = 6.0
//! dt = 0.002                     # control period, s (default 0.001, as SimOptions)
//! substeps = 1
//! integrator = "rk4"             # or "semi_implicit_euler"
//! baumgarte = { omega = 20.0, zeta = 1.0 }
//! max_steps = 10_000_000         # refuse runs of more integration steps (duration/dt × substeps)
//! [log]
//! rate = 100.0                   # Hz
//! ```
//!
//! **Contacts and the optimal internal force** (issue 14). A grasp may declare the point
//! contacts of its pad ([`Contact`]: `point` and unit push direction `normal` in the tool frame,
//! `mu ≥ 0`, optional `min_normal ≥ 0` and `max_normal ≥ min_normal`, N). The simulated grasps
//! stay rigid; a run reports each contact's friction margin under the true wrenches
//! ([`crate::chain::optimal::FrictionMargins`]). `[internal_force] kind = "optimal"` chooses
//! `ε_d` at every control step by the optimal load distribution
//! ([`crate::control::InternalForceReference::Optimal`]) on the controller's model, with
//! `cost = "torque"` (default; `torque_weights = [..]` optional), `"wrench"` (`length`, m,
//! default [`DEFAULT_WRENCH_LENGTH`]) or `"internal"` (`eps_ref`, default 0), `torque_limits =
//! "urdf"` or one limit per joint (absent: none), `friction_safety` (the program plans with
//! `μ × friction_safety`, 0 < s ≤ 1, default 1), and the declared contacts as point-contact
//! grasps (the others rigid). `kind = "squeeze"` / `"eps"` (or no `kind`) read `squeeze` /
//! `eps` as before; a key the chosen kind does not read is refused.
//!
//! **Run length.** A run takes `round(duration / dt)` control steps of `substeps` integration
//! steps each. `dt` larger than the duration is refused (the run would be less than one step),
//! and so is a run of more than `simulation.max_steps` integration steps (default
//! [`MAX_STEPS`], about 100 s of wall time for two 6–7-joint arms): `dt = 1e-12` or
//! `substeps = 1000000` would otherwise pass and then never end. Raise the key to run such a
//! run anyway; above [`LONG_RUN_STEPS`] `check` and `simulate` warn with the step count
//! ([`RunLength::warning`]).

use std::cell::RefCell;
use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Vector3};
use serde::Deserialize;

use crate::arm::ik::{IkOptions, assemble};
use crate::arm::model::{ArmModel, DEFAULT_GRAVITY};
use crate::arm::urdf::UrdfOptions;
use crate::chain::ClosedChainModel;
use crate::chain::distribution::{DistributionSpec, centroid_shares};
use crate::chain::grasp::Grasp;
use crate::chain::object::RigidObject;
use crate::chain::optimal::{Contact, Cost, GraspModel, OptimalProblem, validate_contact};
use crate::control::trajectory::MinimumJerk;
use crate::control::{Controller, ControllerOptions, Gains};
use crate::error::ModelError;
use crate::sim::{Integrator, SimOptions};
use crate::spatial::Se3;

/// Largest scenario file read, bytes (a scenario is a page of TOML; its URDFs are read
/// separately, each under [`crate::arm::urdf_document::MAX_FILE_BYTES`]).
pub const MAX_SCENARIO_BYTES: u64 = 4 << 20;

/// The embedded default scenario: the shipped UR5 and Panda carrying a 3 kg box along a path
/// while squeezing it with 20 N.
pub const DEFAULT_SCENARIO: &str = include_str!("../../embedded/default.toml");

/// The URDFs the embedded default refers to, by file name.
pub const EMBEDDED_URDFS: [(&str, &str); 2] =
    [("ur5.urdf", include_str!("../../embedded/ur5.urdf")), ("panda.urdf", include_str!("../../embedded/panda.urdf"))];

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    name: Option<String>,
    gravity: Option<[f64; 3]>,
    arms: Vec<ArmSpec>,
    object: ObjectSpec,
    grasps: Vec<GraspSpec>,
    distribution: Option<DistSpec>,
    controller: Option<ControllerSpec>,
    internal_force: Option<InternalSpec>,
    trajectory: Option<TrajectorySpec>,
    simulation: Option<SimSpec>,
    log: Option<LogSpec>,
}

#[derive(Debug, Deserialize, Clone, Copy, Default)]
#[serde(deny_unknown_fields)]
struct PoseSpec {
    #[serde(default)]
    xyz: [f64; 3],
    #[serde(default)]
    rpy: [f64; 3],
}

impl PoseSpec {
    fn se3(&self, key: &str) -> Result<Se3, ModelError> {
        if !self.xyz.iter().chain(&self.rpy).all(|x| x.is_finite()) {
            return Err(ModelError::new(key, "xyz and rpy must be finite"));
        }
        Ok(Se3::from_xyz_rpy(self.xyz, self.rpy))
    }
}

/// One `[[grasps]]` table: the tool frame's pose in the object frame and, optionally, the
/// point contacts of its pads.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GraspSpec {
    #[serde(default)]
    xyz: [f64; 3],
    #[serde(default)]
    rpy: [f64; 3],
    contacts: Option<Vec<ContactSpec>>,
}

/// One point contact of a grasp (tool frame), as [`Contact`].
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ContactSpec {
    point: [f64; 3],
    normal: [f64; 3],
    mu: f64,
    #[serde(default)]
    min_normal: f64,
    max_normal: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ArmSpec {
    urdf: String,
    tip: String,
    base_link: Option<String>,
    base_pose: Option<PoseSpec>,
    #[serde(default)]
    locked: std::collections::BTreeMap<String, f64>,
    /// `"refuse"` (default), `"warn"` or `"fix"`: see [`crate::InertiaPolicy`].
    inertia: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectSpec {
    mass: f64,
    #[serde(rename = "box")]
    box_size: Option<[f64; 3]>,
    inertia: Option<[[f64; 3]; 3]>,
    pose: Option<PoseSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DistSpec {
    kind: String,
    shares: Option<Vec<f64>>,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct ControllerSpec {
    kp_position: Option<f64>,
    kd_position: Option<f64>,
    kp_orientation: Option<f64>,
    kd_orientation: Option<f64>,
    k_null: Option<f64>,
    k_posture: Option<f64>,
    kp_force: Option<f64>,
    ki_force: Option<f64>,
    #[serde(default)]
    saturate: bool,
    model_error: Option<ModelErrorSpec>,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct ModelErrorSpec {
    mass_scale: Option<f64>,
    inertia_scale: Option<f64>,
    /// Per grasp: where the controller believes the tool point is, minus where it is (m,
    /// object frame).
    grasp_offset: Option<Vec<[f64; 3]>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct InternalSpec {
    /// `"squeeze"`, `"eps"` or `"optimal"`; absent: `squeeze` or `eps` by which key is given.
    kind: Option<String>,
    squeeze: Option<f64>,
    eps: Option<Vec<f64>>,
    between: Option<[usize; 2]>,
    /// Optimal kind: `"torque"` (default), `"wrench"` or `"internal"`.
    cost: Option<String>,
    /// Optimal kind: `"urdf"` or one limit per joint (N·m or N); absent: no limits.
    torque_limits: Option<LimitsSpec>,
    /// Optimal kind, torque cost: one weight per joint.
    torque_weights: Option<Vec<f64>>,
    /// Optimal kind, wrench cost: the length ℓ (m).
    length: Option<f64>,
    /// Optimal kind, internal cost: `ε_ref` (6(k−1)); absent: zero.
    eps_ref: Option<Vec<f64>>,
    /// Optimal kind: the program plans with `μ × friction_safety` (0 < s ≤ 1, default 1), so
    /// that the true contacts keep a share of their friction in reserve.
    friction_safety: Option<f64>,
}

/// `torque_limits = "urdf"` or `torque_limits = [..]`.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum LimitsSpec {
    Named(String),
    Values(Vec<f64>),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TrajectorySpec {
    #[serde(default)]
    waypoints: Vec<WaypointSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct WaypointSpec {
    #[serde(default)]
    xyz: [f64; 3],
    #[serde(default)]
    rpy: [f64; 3],
    duration: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SimSpec {
    duration: Option<f64>,
    dt: Option<f64>,
    substeps: Option<usize>,
    integrator: Option<String>,
    baumgarte: Option<BaumgarteSpec>,
    #[serde(default)]
    project_q: bool,
    #[serde(default)]
    project_qd: bool,
    max_steps: Option<u64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct BaumgarteSpec {
    omega: f64,
    zeta: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LogSpec {
    rate: Option<f64>,
}

/// The internal-force reference of a scenario.
#[derive(Debug, Clone, PartialEq)]
pub enum InternalForce {
    /// `ε_d` in the controller's coordinates, constant.
    Eps(Vec<f64>),
    /// A squeeze of `newtons` between grasps `i` and `j` (0-based) along their grasp line, which
    /// turns with the desired object orientation.
    Squeeze {
        /// N (negative: tension).
        newtons: f64,
        /// First grasp.
        i: usize,
        /// Second grasp.
        j: usize,
    },
    /// `ε_d` chosen at every control step by the optimal load distribution (issue 14) at the
    /// commanded motion, under this problem (its grasps rigid or the scenario's contacts):
    /// see [`crate::control::InternalForceReference::Optimal`].
    Optimal(OptimalProblem),
}

impl InternalForce {
    /// The reference at an instant whose desired object orientation is `rotation` (world):
    /// `ε_d` itself, or the squeeze's wrench set written into `wrenches` (6k) — `±newtons`
    /// along the unit grasp line `R (p_j − p_i)` at grasps i and j, `points_obj` the tool points
    /// in the object frame ([`ClosedChainModel::grasp_points_in_object`]). The one
    /// construction the run, `closedchain check` and the bindings use; it allocates nothing.
    /// (The scenario's loader has refused a squeeze between grasps with one tool point.)
    pub fn reference_at<'a>(
        &'a self,
        rotation: &Matrix3<f64>,
        points_obj: &[Vector3<f64>],
        wrenches: &'a mut [f64],
    ) -> crate::control::InternalForceReference<'a> {
        use crate::control::InternalForceReference;
        match self {
            Self::Eps(e) => InternalForceReference::Eps(e),
            Self::Squeeze { newtons, i, j } => {
                let d = rotation * (points_obj[*j] - points_obj[*i]);
                let u = d / d.norm();
                wrenches.fill(0.0);
                for r in 0..3 {
                    wrenches[6 * i + r] = u[r] * newtons;
                    wrenches[6 * j + r] = -u[r] * newtons;
                }
                InternalForceReference::Wrenches(wrenches)
            }
            Self::Optimal(_) => InternalForceReference::Optimal,
        }
    }

    /// The optimal problem of the `optimal` kind (None for the others).
    pub fn optimal_problem(&self) -> Option<&OptimalProblem> {
        match self {
            Self::Optimal(p) => Some(p),
            _ => None,
        }
    }
}

/// A loaded, validated scenario: everything a run needs.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The scenario text (logged as metadata).
    pub text: String,
    /// Its name.
    pub name: String,
    /// The simulated truth.
    pub truth: ClosedChainModel,
    /// The controller's model (the truth with the model error applied).
    pub controller_model: ClosedChainModel,
    /// Controller settings.
    pub controller: ControllerOptions,
    /// Internal-force reference.
    pub internal_force: InternalForce,
    /// Per grasp, its declared point contacts (`[[grasps]] contacts`; empty: none). The truth
    /// keeps rigid grasps; a run reports the friction margins of these contacts under the true
    /// wrenches ([`crate::chain::optimal::FrictionMargins`]).
    pub contacts: Vec<Vec<Contact>>,
    /// The object path (starts at the initial object pose).
    pub trajectory: MinimumJerk,
    /// Initial object pose.
    pub start_pose: Se3,
    /// Initial joint positions (assembled by IK; grasp satisfied to 1e-10 or better).
    pub q0: Vec<f64>,
    /// Simulation settings.
    pub sim: SimOptions,
    /// Simulated duration, s.
    pub duration: f64,
    /// Log rate, Hz.
    pub log_rate: f64,
    /// The URDF files used, `(file name, text)`, for log attachments.
    pub urdfs: Vec<(String, String)>,
    /// The files it was read from (the scenario file, then its URDFs; empty for a text or the
    /// embedded default): a log must not be written over them.
    pub sources: Vec<PathBuf>,
    /// Most integration steps a run may take (`simulation.max_steps`).
    pub max_steps: u64,
}

/// Default of `simulation.max_steps`: integration steps (control steps × substeps) above which
/// a run is refused, about 100 s of wall time for the default scenario's arms (≈ 10 µs per
/// step).
pub const MAX_STEPS: u64 = 10_000_000;

/// Integration steps above which a run is long enough (≈ 10 s) to be warned about.
pub const LONG_RUN_STEPS: u64 = 1_000_000;

/// Largest `object.mass`, kg: far beyond any payload two arms lift, and small enough that the
/// closed-chain mass matrix stays numerically positive definite next to arm links of grams.
pub const MAX_OBJECT_MASS: f64 = 1e6;

/// Largest entry of the object's inertia (given, or of its box), kg·m²: a 10⁶ kg object about
/// a metre across; beyond about 10¹¹ the closed-chain mass matrix is no longer numerically
/// positive definite next to the arms' links.
pub const MAX_OBJECT_INERTIA: f64 = 1e6;

/// How many steps a run takes: see [`Scenario::run_length`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunLength {
    /// Control steps, `round(duration / dt)`.
    pub control_steps: u64,
    /// Integration steps per control step.
    pub substeps: u64,
}

impl RunLength {
    /// Control steps × substeps.
    pub fn integration_steps(&self) -> u64 {
        self.control_steps.saturating_mul(self.substeps)
    }

    /// A warning for a run above [`LONG_RUN_STEPS`] integration steps, with the count.
    pub fn warning(&self) -> Option<String> {
        let total = self.integration_steps();
        (total > LONG_RUN_STEPS).then(|| {
            format!(
                "a long run: {} control steps × {} substeps = {total} integration steps (≈ {:.0} s of wall time at 10 µs per step)",
                self.control_steps,
                self.substeps,
                total as f64 * 1e-5
            )
        })
    }
}

impl Scenario {
    /// The embedded default scenario.
    pub fn default_scenario() -> Result<Self, ModelError> {
        Self::from_str_with(DEFAULT_SCENARIO, "<embedded default>", &|path: &str| {
            let file = Path::new(path).file_name().and_then(|f| f.to_str()).unwrap_or(path);
            EMBEDDED_URDFS
                .iter()
                .find(|(n, _)| *n == file)
                .map(|(n, t)| (n.to_string(), t.to_string()))
                .ok_or_else(|| format!("no embedded URDF named '{file}'"))
        })
    }

    /// Reads a scenario file (a regular file of at most [`MAX_SCENARIO_BYTES`], UTF-8); URDF
    /// paths are relative to its folder.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, ModelError> {
        let path = path.as_ref();
        let label = path.display().to_string();
        let text = crate::text_file::read_bounded(path, "a scenario", MAX_SCENARIO_BYTES)?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let sources = RefCell::new(vec![path.to_path_buf()]);
        let mut scenario = Self::from_str_with(&text, &label, &|p: &str| {
            let full = dir.join(p);
            let name = full.file_name().and_then(|f| f.to_str()).unwrap_or(p).to_string();
            sources.borrow_mut().push(full.clone());
            crate::arm::urdf_document::read_text(&full).map(|t| (name, t)).map_err(|e| e.to_string())
        })?;
        scenario.sources = sources.into_inner();
        Ok(scenario)
    }

    /// The steps a run of `duration` s (None: the scenario's) takes. Errors (naming
    /// `simulation.dt` or `simulation.max_steps`) when `dt` is larger than the duration or the
    /// run would take more than `simulation.max_steps` integration steps.
    pub fn run_length(&self, duration: Option<f64>) -> Result<RunLength, ModelError> {
        run_length(duration.unwrap_or(self.duration), &self.sim, self.max_steps)
    }

    /// The scenario's controller: its model and settings, and for `[internal_force] kind =
    /// "optimal"` the optimal load distribution's workspace ([`Controller::set_optimal`]). The
    /// run, `closedchain check` and `bench`, and the bindings build it here.
    pub fn new_controller(&self) -> Result<Controller, ModelError> {
        let mut ctrl = Controller::new(self.controller_model.clone(), self.controller.clone())
            .map_err(|e| key_err("controller", e.to_string()))?;
        if let Some(p) = self.internal_force.optimal_problem() {
            ctrl.set_optimal(p.clone()).map_err(|e| key_err("internal_force", e.to_string()))?;
        }
        Ok(ctrl)
    }

    /// Parses scenario `text` (`label` names it in errors); `resolve` maps a `urdf = "…"` entry to
    /// `(file name, URDF text)`.
    pub fn from_str_with(
        text: &str,
        label: &str,
        resolve: &dyn Fn(&str) -> Result<(String, String), String>,
    ) -> Result<Self, ModelError> {
        build(text, resolve).map_err(|e| e.in_source(label))
    }
}

fn key_err(key: impl Into<String>, reason: impl Into<String>) -> ModelError {
    ModelError::new(key, reason)
}

/// A step count for a message: `3.000e9`, or `more than 1.8e308` when it overflowed.
fn count(x: f64) -> String {
    if x.is_finite() { format!("{x:.3e}") } else { "more than 1.8e308".to_string() }
}

/// A number of seconds for a message: as written up to 10⁶, else in `e` notation (not 300
/// digits).
fn short(x: f64) -> String {
    if x.abs() < 1e6 { format!("{x}") } else { format!("{x:e}") }
}

/// See [`Scenario::run_length`].
fn run_length(duration: f64, sim: &SimOptions, max_steps: u64) -> Result<RunLength, ModelError> {
    if !(duration.is_finite() && duration > 0.0) {
        return Err(key_err("simulation.duration", format!("{duration} must be finite and > 0 (s)")));
    }
    let steps = (duration / sim.dt).round();
    if sim.dt > duration {
        return Err(key_err(
            "simulation.dt",
            format!(
                "{} s is longer than the run's duration {} s: the run would be less than one step",
                short(sim.dt),
                short(duration)
            ),
        ));
    }
    let length = RunLength { control_steps: steps.min(u64::MAX as f64) as u64, substeps: sim.substeps as u64 };
    if length.integration_steps() > max_steps {
        return Err(key_err(
            "simulation.max_steps",
            format!(
                "the run would take {} integration steps (duration {} s / dt {} s = {} control steps × {} substeps), more than the limit {max_steps}; raise `simulation.max_steps` to run it anyway",
                count(steps * sim.substeps as f64),
                short(duration),
                short(sim.dt),
                count(steps),
                sim.substeps
            ),
        ));
    }
    Ok(length)
}

fn build(text: &str, resolve: &dyn Fn(&str) -> Result<(String, String), String>) -> Result<Scenario, ModelError> {
    let file: File = toml::from_str(text).map_err(|e| key_err("scenario", format!("is not a valid scenario: {e}")))?;
    let gravity = match file.gravity {
        Some(g) if !g.iter().all(|x| x.is_finite()) => {
            return Err(key_err("gravity", format!("{g:?} must be three finite numbers (m/s²)")));
        }
        Some(g) => Vector3::from(g),
        None => DEFAULT_GRAVITY,
    };
    if file.arms.len() < 2 {
        return Err(key_err("arms", format!("needs at least 2 [[arms]] tables, got {}", file.arms.len())));
    }
    let mut arms = Vec::new();
    let mut urdfs = Vec::new();
    for (i, a) in file.arms.iter().enumerate() {
        let key = format!("arms[{i}]");
        let (name, xml) = resolve(&a.urdf).map_err(|r| key_err(format!("{key}.urdf"), r))?;
        let base_pose = a.base_pose.unwrap_or_default().se3(&format!("{key}.base_pose"))?;
        let inertia = match &a.inertia {
            Some(p) => p.parse().map_err(|r| key_err(format!("{key}.inertia"), r))?,
            None => crate::InertiaPolicy::Refuse,
        };
        let opts = UrdfOptions {
            base_link: a.base_link.clone(),
            base_pose,
            locked_joints: a.locked.iter().map(|(k, v)| (k.clone(), *v)).collect(),
            gravity,
            inertia,
        };
        let arm = ArmModel::from_urdf_text(&xml, &name, &a.tip, &opts).map_err(|e| {
            let line = e.line.map_or_else(String::new, |l| format!(":{l}"));
            key_err(key.clone(), format!("{name}{line}: {}: {}", e.element, e.reason))
        })?;
        arms.push(arm);
        if !urdfs.iter().any(|(n, _): &(String, String)| *n == name) {
            urdfs.push((name, xml));
        }
    }
    let o = &file.object;
    if !(o.mass.is_finite() && o.mass > 0.0 && o.mass <= MAX_OBJECT_MASS) {
        return Err(key_err(
            "object.mass",
            format!("{} kg must be finite, > 0 and at most {MAX_OBJECT_MASS:e} kg", o.mass),
        ));
    }
    let mut object = match (o.inertia, o.box_size) {
        (Some(i), _) => RigidObject::new(o.mass, Matrix3::from_row_slice(&i.concat()))?,
        (None, Some(b)) => RigidObject::solid_box(o.mass, Vector3::from(b))?,
        (None, None) => return Err(key_err("object", "needs `inertia` (3×3) or `box` (edge lengths)")),
    };
    if let (Some(b), Some(_)) = (o.box_size, o.inertia) {
        object = object.with_box_size(Vector3::from(b))?;
    }
    let largest = object.inertia().amax();
    if largest > MAX_OBJECT_INERTIA {
        let key = if o.inertia.is_some() { "object.inertia" } else { "object.box" };
        return Err(key_err(
            key,
            format!("gives an inertia entry of {largest:e} kg·m², more than {MAX_OBJECT_INERTIA:e} kg·m²"),
        ));
    }
    let start_pose = o.pose.unwrap_or_default().se3("object.pose")?;
    if file.grasps.len() != arms.len() {
        return Err(key_err(
            "grasps",
            format!("needs one [[grasps]] table per arm: {} arms, {} grasps", arms.len(), file.grasps.len()),
        ));
    }
    let mut grasps = Vec::new();
    let mut contacts = Vec::with_capacity(file.grasps.len());
    for (i, g) in file.grasps.iter().enumerate() {
        let x_obj_tool = PoseSpec { xyz: g.xyz, rpy: g.rpy }.se3(&format!("grasps[{i}]"))?;
        grasps.push(Grasp::new(x_obj_tool.inverse()).map_err(|e| key_err(format!("grasps[{i}]"), e.reason))?);
        contacts.push(grasp_contacts(g, i)?);
    }
    let k = arms.len();
    let distribution = match &file.distribution {
        None => DistributionSpec::example2(vec![1.0 / k as f64; k]),
        Some(d) => {
            let shares = || d.shares.clone().unwrap_or_else(|| vec![1.0 / k as f64; k]);
            match d.kind.as_str() {
                "example1" => DistributionSpec::example1(k),
                "example2" => DistributionSpec::example2(shares()),
                "example3" | "moore_penrose" => DistributionSpec::example3(),
                "non_squeezing" => {
                    let s = match &d.shares {
                        Some(s) => s.clone(),
                        None => {
                            let pts: Vec<Vector3<f64>> =
                                grasps.iter().map(|g| g.x_tool_object.inverse().translation).collect();
                            centroid_shares(&pts).map_err(|e| key_err("distribution.shares", e.reason))?.0
                        }
                    };
                    DistributionSpec::non_squeezing(&s, object.inertia(), object.mass())
                }
                other => {
                    return Err(key_err(
                        "distribution.kind",
                        format!("'{other}' is not one of example1, example2, example3, moore_penrose, non_squeezing"),
                    ));
                }
            }
        }
    };
    distribution.validate(k).map_err(|e| key_err(format!("distribution ({})", e.element), e.reason))?;
    let truth = ClosedChainModel::new(arms.clone(), object.clone(), grasps.clone(), gravity, distribution.clone())?;

    let c = file.controller.unwrap_or_default();
    let d = Gains::default();
    let gains = Gains {
        kp_position: c.kp_position.unwrap_or(d.kp_position),
        kd_position: c.kd_position.unwrap_or(d.kd_position),
        kp_orientation: c.kp_orientation.unwrap_or(d.kp_orientation),
        kd_orientation: c.kd_orientation.unwrap_or(d.kd_orientation),
        k_null: c.k_null.unwrap_or(d.k_null),
        k_posture: c.k_posture.unwrap_or(d.k_posture),
        kp_force: c.kp_force.unwrap_or(d.kp_force),
        ki_force: c.ki_force.unwrap_or(d.ki_force),
    };
    for (name, v) in [
        ("kp_position", gains.kp_position),
        ("kd_position", gains.kd_position),
        ("kp_orientation", gains.kp_orientation),
        ("kd_orientation", gains.kd_orientation),
        ("k_null", gains.k_null),
        ("k_posture", gains.k_posture),
        ("kp_force", gains.kp_force),
        ("ki_force", gains.ki_force),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(key_err(format!("controller.{name}"), format!("{v} must be finite and ≥ 0")));
        }
    }
    let me = c.model_error.unwrap_or_default();
    let (ms, is) = (me.mass_scale.unwrap_or(1.0), me.inertia_scale.unwrap_or(1.0));
    if !(ms.is_finite() && ms > 0.0 && is.is_finite() && is > 0.0) {
        return Err(key_err("controller.model_error", "mass_scale and inertia_scale must be finite and > 0"));
    }
    let mut believed = RigidObject::new(object.mass() * ms, object.inertia() * (ms * is))?;
    if let Some(b) = object.box_size() {
        believed = believed.with_box_size(*b)?;
    }
    let mut believed_grasps = grasps.clone();
    if let Some(offsets) = &me.grasp_offset {
        if offsets.len() != k || !offsets.iter().flatten().all(|x| x.is_finite()) {
            return Err(key_err(
                "controller.model_error.grasp_offset",
                format!("needs {k} finite [dx, dy, dz] offsets (one per grasp), got {}", offsets.len()),
            ));
        }
        for (g, d) in believed_grasps.iter_mut().zip(offsets) {
            let mut x_obj_tool = g.x_tool_object.inverse();
            x_obj_tool.translation += Vector3::from(*d);
            *g = Grasp::new(x_obj_tool.inverse())?;
        }
    }
    let controller_model = ClosedChainModel::new(arms, believed, believed_grasps, gravity, distribution)?;

    let optimal_kind = match file.internal_force.as_ref().and_then(|f| f.kind.as_deref()) {
        None | Some("squeeze") | Some("eps") => false,
        Some("optimal") => true,
        Some(other) => {
            return Err(key_err("internal_force.kind", format!("'{other}' is not one of squeeze, eps, optimal")));
        }
    };
    if let Some(f) = &file.internal_force {
        check_internal_keys(f, f.kind.as_deref())?;
    }
    let internal_force = match &file.internal_force {
        None => InternalForce::Eps(vec![0.0; 6 * (k - 1)]),
        Some(f) if optimal_kind => InternalForce::Optimal(optimal_problem(f, &controller_model, &contacts)?),
        Some(f) => match (f.squeeze, &f.eps) {
            (Some(_), Some(_)) => return Err(key_err("internal_force", "give either `squeeze` or `eps`, not both")),
            (Some(s), None) => {
                let [i, j] = f.between.unwrap_or([1, 2]);
                if i == 0 || j == 0 || i > k || j > k || i == j {
                    return Err(key_err(
                        "internal_force.between",
                        format!("must name two different grasps in 1..={k}"),
                    ));
                }
                if !s.is_finite() {
                    return Err(key_err("internal_force.squeeze", "must be finite"));
                }
                let points = truth.grasp_points_in_object();
                if !((points[j - 1] - points[i - 1]).norm() > 1e-9) {
                    return Err(key_err(
                        "internal_force.between",
                        format!("grasps {i} and {j} have the same tool point: a squeeze needs a line between them"),
                    ));
                }
                InternalForce::Squeeze { newtons: s, i: i - 1, j: j - 1 }
            }
            (None, Some(e)) => {
                if e.len() != 6 * (k - 1) || !e.iter().all(|x| x.is_finite()) {
                    return Err(key_err(
                        "internal_force.eps",
                        format!("needs {} finite numbers, got {}", 6 * (k - 1), e.len()),
                    ));
                }
                InternalForce::Eps(e.clone())
            }
            (None, None) => InternalForce::Eps(vec![0.0; 6 * (k - 1)]),
        },
    };

    let mut waypoints = Vec::new();
    if let Some(t) = &file.trajectory {
        for (i, w) in t.waypoints.iter().enumerate() {
            let pose = PoseSpec { xyz: w.xyz, rpy: w.rpy }.se3(&format!("trajectory.waypoints[{i}]"))?;
            if !(w.duration.is_finite() && w.duration > 0.0) {
                return Err(key_err(
                    format!("trajectory.waypoints[{i}].duration"),
                    format!("{} must be finite and > 0 (s)", w.duration),
                ));
            }
            waypoints.push((pose, w.duration));
        }
    }
    let trajectory = MinimumJerk::new(start_pose, waypoints)
        .map_err(|e| key_err(e.element.replace("trajectory waypoint ", "trajectory.waypoints["), e.reason))?;

    let s = file.simulation.as_ref();
    let defaults = SimOptions::default();
    let integrator = match s.and_then(|s| s.integrator.as_deref()) {
        None | Some("rk4") => Integrator::Rk4,
        Some("semi_implicit_euler") | Some("euler") => Integrator::SemiImplicitEuler,
        Some(other) => {
            return Err(key_err("simulation.integrator", format!("'{other}' is not rk4 or semi_implicit_euler")));
        }
    };
    let sim = SimOptions {
        dt: s.and_then(|s| s.dt).unwrap_or(defaults.dt),
        substeps: s.and_then(|s| s.substeps).unwrap_or(1),
        integrator,
        baumgarte: match s.and_then(|s| s.baumgarte.as_ref()) {
            Some(b) => Some((b.omega, b.zeta)),
            None => defaults.baumgarte,
        },
        project_q: s.is_some_and(|s| s.project_q),
        project_qd: s.is_some_and(|s| s.project_qd),
        ..defaults
    };
    sim.validate().map_err(|e| key_err(format!("simulation ({})", e.element), e.reason))?;
    let duration = s.and_then(|s| s.duration).unwrap_or_else(|| trajectory.duration() + 1.0);
    if !(duration.is_finite() && duration > 0.0) {
        return Err(key_err("simulation.duration", format!("{duration} must be finite and > 0")));
    }
    let max_steps = s.and_then(|s| s.max_steps).unwrap_or(MAX_STEPS);
    run_length(duration, &sim, max_steps)?;
    let log_rate = file.log.and_then(|l| l.rate).unwrap_or(100.0);
    if !(log_rate.is_finite() && log_rate > 0.0) {
        return Err(key_err("log.rate", format!("{log_rate} must be finite and > 0 (Hz)")));
    }

    let q0 = assemble(&truth, &start_pose, None, 60, &IkOptions::default())
        .map_err(|e| key_err(format!("initial assembly at object.pose ({})", e.element), e.reason))?;
    let controller =
        ControllerOptions { gains, saturate: c.saturate, posture: Some(q0.clone()), ..ControllerOptions::default() };
    Ok(Scenario {
        text: text.to_string(),
        name: file.name.unwrap_or_else(|| "scenario".into()),
        truth,
        controller_model,
        controller,
        internal_force,
        contacts,
        trajectory,
        start_pose,
        q0,
        sim,
        duration,
        log_rate,
        urdfs,
        sources: Vec::new(),
        max_steps,
    })
}

/// The contacts of `[[grasps]]` table `i`, each checked (the error names
/// `grasps[i].contacts[j].<key>`).
fn grasp_contacts(g: &GraspSpec, i: usize) -> Result<Vec<Contact>, ModelError> {
    let Some(specs) = &g.contacts else { return Ok(Vec::new()) };
    if specs.is_empty() {
        return Err(key_err(
            format!("grasps[{i}].contacts"),
            "is empty; give at least one contact or leave the key out",
        ));
    }
    let mut out = Vec::with_capacity(specs.len());
    for (j, c) in specs.iter().enumerate() {
        let contact = Contact {
            point: Vector3::from(c.point),
            normal: Vector3::from(c.normal),
            mu: c.mu,
            min_normal: c.min_normal,
            max_normal: c.max_normal.unwrap_or(f64::INFINITY),
        };
        validate_contact(&contact)
            .map_err(|(what, reason)| key_err(format!("grasps[{i}].contacts[{j}].{what}"), reason))?;
        out.push(contact);
    }
    Ok(out)
}

/// Refuses keys of `[internal_force]` that the chosen kind (`None`: squeeze or eps, by key)
/// does not read.
fn check_internal_keys(f: &InternalSpec, kind: Option<&str>) -> Result<(), ModelError> {
    let optimal_keys = [
        ("cost", f.cost.is_some()),
        ("torque_limits", f.torque_limits.is_some()),
        ("torque_weights", f.torque_weights.is_some()),
        ("length", f.length.is_some()),
        ("eps_ref", f.eps_ref.is_some()),
        ("friction_safety", f.friction_safety.is_some()),
    ];
    let squeeze_keys = [("squeeze", f.squeeze.is_some()), ("between", f.between.is_some())];
    let eps_keys = [("eps", f.eps.is_some())];
    let unread: Vec<&(&str, bool)> = match kind {
        Some("optimal") => squeeze_keys.iter().chain(&eps_keys).collect(),
        Some("squeeze") => optimal_keys.iter().chain(&eps_keys).collect(),
        Some("eps") => optimal_keys.iter().chain(&squeeze_keys).collect(),
        _ => optimal_keys.iter().collect(),
    };
    match unread.iter().find(|(_, given)| *given) {
        Some((key, _)) if kind.is_none() && optimal_keys.iter().any(|(k, _)| k == key) => {
            Err(key_err(format!("internal_force.{key}"), "is read only by kind = \"optimal\""))
        }
        Some((key, _)) => Err(key_err(
            format!("internal_force.{key}"),
            format!("is not read by kind = \"{}\"", kind.unwrap_or_default()),
        )),
        None if kind == Some("squeeze") && f.squeeze.is_none() => {
            Err(key_err("internal_force.squeeze", "is missing: kind = \"squeeze\" needs it (N)"))
        }
        None if kind == Some("eps") && f.eps.is_none() => {
            Err(key_err("internal_force.eps", "is missing: kind = \"eps\" needs it"))
        }
        None => Ok(()),
    }
}

/// The problem of `[internal_force] kind = "optimal"` for the controller's model; the grasps
/// with contacts are point-contact grasps, the others rigid.
fn optimal_problem(
    f: &InternalSpec,
    model: &ClosedChainModel,
    contacts: &[Vec<Contact>],
) -> Result<OptimalProblem, ModelError> {
    let (n, c) = (model.dof(), model.constraint_dim());
    let finite_list = |key: &str, v: &[f64], len: usize, ok: &dyn Fn(f64) -> bool, reason: &str| {
        if v.len() != len {
            return Err(key_err(format!("internal_force.{key}"), format!("needs {len} numbers, got {}", v.len())));
        }
        match v.iter().position(|&x| !ok(x)) {
            Some(i) => Err(key_err(format!("internal_force.{key}[{i}]"), format!("is {}; {reason}", v[i]))),
            None => Ok(()),
        }
    };
    let cost = match f.cost.as_deref() {
        None | Some("torque") => {
            if let Some(w) = &f.torque_weights {
                finite_list("torque_weights", w, n, &|x| x.is_finite() && x >= 0.0, "must be finite and ≥ 0")?;
            }
            Cost::Torque { weights: f.torque_weights.clone() }
        }
        Some("wrench") => {
            let length = f.length.unwrap_or(DEFAULT_WRENCH_LENGTH);
            if !(length.is_finite() && length > 0.0) {
                return Err(key_err("internal_force.length", format!("is {length}; must be finite and > 0 (m)")));
            }
            Cost::Wrench { length }
        }
        Some("internal") => {
            let eps_ref = f.eps_ref.clone().unwrap_or_else(|| vec![0.0; c]);
            finite_list("eps_ref", &eps_ref, c, &|x| x.is_finite(), "must be finite")?;
            Cost::Internal { eps_ref }
        }
        Some(other) => {
            return Err(key_err("internal_force.cost", format!("'{other}' is not one of torque, wrench, internal")));
        }
    };
    for (key, given, wanted) in [
        ("torque_weights", f.torque_weights.is_some(), matches!(cost, Cost::Torque { .. })),
        ("length", f.length.is_some(), matches!(cost, Cost::Wrench { .. })),
        ("eps_ref", f.eps_ref.is_some(), matches!(cost, Cost::Internal { .. })),
    ] {
        if given && !wanted {
            return Err(key_err(format!("internal_force.{key}"), "is not read by this cost"));
        }
    }
    let torque_limits = match &f.torque_limits {
        None => None,
        Some(LimitsSpec::Named(name)) if name == "urdf" => Some(OptimalProblem::urdf_torque_limits(model)),
        Some(LimitsSpec::Named(other)) => {
            return Err(key_err(
                "internal_force.torque_limits",
                format!("'{other}' is not \"urdf\" or a list of {n} limits"),
            ));
        }
        Some(LimitsSpec::Values(v)) => {
            finite_list("torque_limits", v, n, &|x| x >= 0.0, "must be ≥ 0 (or inf for none)")?;
            Some(v.clone())
        }
    };
    let safety = f.friction_safety.unwrap_or(1.0);
    if !(safety.is_finite() && safety > 0.0 && safety <= 1.0) {
        return Err(key_err("internal_force.friction_safety", format!("is {safety}; must be in (0, 1]")));
    }
    let grasps = contacts
        .iter()
        .map(|cs| {
            if cs.is_empty() {
                GraspModel::rigid()
            } else {
                GraspModel::Contacts(cs.iter().map(|c| Contact { mu: c.mu * safety, ..c.clone() }).collect())
            }
        })
        .collect();
    let problem = OptimalProblem { cost, torque_limits, grasps, eps_lower: None, eps_upper: None };
    problem.validate(model).map_err(|e| key_err("internal_force", e.to_string()))?;
    Ok(problem)
}

/// The default length ℓ of the `"wrench"` cost, m (a gripper's size).
pub const DEFAULT_WRENCH_LENGTH: f64 = 0.1;
