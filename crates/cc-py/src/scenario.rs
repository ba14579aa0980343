//! `closedchain.Scenario`, `load_scenario` and `load_scenario_string`: a scenario file (TOML,
//! DESIGN §5) loaded and validated by [`cc_core::io::scenario::Scenario`] — arms, object, grasps,
//! distribution, gains, internal-force reference, trajectory, simulation and log settings, and
//! the initial configuration assembled by IK.
//!
//! A scenario pickles as its text, the folder its URDF paths are relative to (or "the embedded
//! models") and its label; unpickling loads it again.

use std::path::{Path, PathBuf};

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple};

use cc_core::chain::optimal::Cost;
use cc_core::io::scenario::{self as core, EMBEDDED_URDFS, InternalForce};

use crate::arm::{Arm, ArmSource};
use crate::chain::ClosedChain;
use crate::control::{Controller, Gains};
use crate::convert::{to_py_pose, to_py_vector};
use crate::errors::run;
use crate::sim::{Simulator, integrator_name};
use crate::trajectory::MinimumJerk;

/// The label of the embedded default scenario in messages.
const EMBEDDED_LABEL: &str = "<embedded default>";

/// A loaded, validated scenario: everything a run needs.
#[pyclass(frozen, module = "closedchain._native", name = "Scenario")]
pub struct Scenario {
    pub(crate) scenario: core::Scenario,
    /// Where `urdf = "…"` paths resolve: a folder, or `None` for the embedded models.
    base_dir: Option<PathBuf>,
    label: String,
    truth: Py<ClosedChain>,
    controller_chain: Py<ClosedChain>,
}

/// Resolves a `urdf = "…"` entry against the embedded models, by file name.
fn embedded(path: &str) -> Result<(String, String), String> {
    let file = Path::new(path).file_name().and_then(|f| f.to_str()).unwrap_or(path);
    EMBEDDED_URDFS.iter().find(|(n, _)| *n == file).map(|(n, t)| (n.to_string(), t.to_string())).ok_or_else(|| {
        let names: Vec<&str> = EMBEDDED_URDFS.iter().map(|(n, _)| *n).collect();
        format!("no embedded URDF named '{file}' (embedded: {})", names.join(", "))
    })
}

/// Resolves a `urdf = "…"` entry relative to `dir`.
fn in_dir(dir: &Path, path: &str) -> Result<(String, String), String> {
    let full = dir.join(path);
    let name = full.file_name().and_then(|f| f.to_str()).unwrap_or(path).to_string();
    cc_core::arm::urdf_document::read_text(&full).map(|t| (name, t)).map_err(|e| e.to_string())
}

fn absolute(p: &Path) -> PathBuf {
    let p = if p.as_os_str().is_empty() { Path::new(".") } else { p };
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}

/// Per arm of a loaded scenario, the URDF text and options it was read with (so that its chains
/// pickle): the `[[arms]]` of its text, their URDFs found by file name among `urdfs`. None for
/// an arm that cannot be matched.
fn arm_sources(sc: &core::Scenario) -> Vec<Option<ArmSource>> {
    let k = sc.truth.k();
    let Ok(doc) = sc.text.parse::<toml::Table>() else { return vec![None; k] };
    let Some(arms) = doc.get("arms").and_then(|a| a.as_array()) else { return vec![None; k] };
    let models = sc.truth.arms();
    (0..k)
        .map(|i| {
            let spec = arms.get(i)?.as_table()?;
            let path = spec.get("urdf")?.as_str()?;
            let file = Path::new(path).file_name()?.to_str()?;
            let xml = sc.urdfs.iter().find(|(n, _)| n == file)?.1.clone();
            let mut locked = Vec::new();
            if let Some(t) = spec.get("locked").and_then(|l| l.as_table()) {
                for (name, v) in t {
                    locked.push((name.clone(), v.as_float().or_else(|| v.as_integer().map(|x| x as f64))?));
                }
            }
            let m = models.get(i)?;
            let base_link = spec.get("base_link").and_then(|b| b.as_str()).map(str::to_string);
            Some(Arm::source_of(xml, m.tip_link().to_string(), base_link, locked, m.inertia_policy()))
        })
        .collect()
}

impl Scenario {
    fn wrap(py: Python<'_>, scenario: core::Scenario, base_dir: Option<PathBuf>, label: String) -> PyResult<Self> {
        let sources = arm_sources(&scenario);
        let truth = Py::new(py, ClosedChain::from_model(scenario.truth.clone(), sources.clone()))?;
        let controller_chain = Py::new(py, ClosedChain::from_model(scenario.controller_model.clone(), sources))?;
        Ok(Self { scenario, base_dir, label, truth, controller_chain })
    }

    /// Parses `text`; URDF paths relative to `base_dir` (None: the embedded models).
    fn parse(py: Python<'_>, text: String, base_dir: Option<PathBuf>, label: String) -> PyResult<Self> {
        let base_dir = base_dir.map(|d| absolute(&d));
        let sc = run(py, || {
            let r = match &base_dir {
                Some(dir) => {
                    // The URDF files it reads: a log must not be written over them.
                    let read = std::cell::RefCell::new(Vec::new());
                    let r = core::Scenario::from_str_with(&text, &label, &|p: &str| {
                        read.borrow_mut().push(dir.join(p));
                        in_dir(dir, p)
                    });
                    r.map(|mut sc| {
                        sc.sources = read.into_inner();
                        sc
                    })
                }
                None => core::Scenario::from_str_with(&text, &label, &embedded),
            };
            Ok(r?)
        })?;
        Self::wrap(py, sc, base_dir, label)
    }
}

#[pymethods]
impl Scenario {
    /// Parses a scenario from its TOML `text`. `urdf = "…"` paths are relative to `base_dir`;
    /// None resolves them by file name against the models embedded in the package
    /// (ur5.urdf, panda.urdf). `label` names the scenario in error messages (default
    /// `<string>`). Raises ModelError naming the key and the reason.
    #[new]
    #[pyo3(signature = (text, base_dir=Some(PathBuf::from(".")), label=None))]
    fn new(py: Python<'_>, text: String, base_dir: Option<PathBuf>, label: Option<String>) -> PyResult<Self> {
        Self::parse(py, text, base_dir, label.unwrap_or_else(|| "<string>".to_string()))
    }

    /// The scenario's `name`.
    #[getter]
    fn name(&self) -> &str {
        &self.scenario.name
    }

    /// The scenario text (TOML), as logged in the MCAP metadata.
    #[getter]
    fn text(&self) -> &str {
        &self.scenario.text
    }

    /// Where it came from, as error messages name it: the file path, `<string>` or
    /// `<embedded default>`.
    #[getter]
    fn label(&self) -> &str {
        &self.label
    }

    /// The folder `urdf = "…"` paths are relative to (absolute), or None for the embedded models.
    #[getter]
    fn base_dir(&self) -> Option<String> {
        self.base_dir.as_ref().map(|d| d.display().to_string())
    }

    /// The simulated truth.
    #[getter]
    fn truth(&self, py: Python<'_>) -> Py<ClosedChain> {
        self.truth.clone_ref(py)
    }

    /// The controller's model of the chain: the truth with the scenario's payload error
    /// (`[controller.model_error]`) applied.
    #[getter]
    fn controller_chain(&self, py: Python<'_>) -> Py<ClosedChain> {
        self.controller_chain.clone_ref(py)
    }

    /// The initial configuration, (N,): assembled by IK at the object's start pose (grasp
    /// satisfied to 1e-10 or better).
    #[getter]
    fn q0<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_py_vector(py, &self.scenario.q0)
    }

    /// X_W_obj at the start, (4, 4).
    #[getter]
    fn start_pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_py_pose(py, &self.scenario.start_pose)
    }

    /// The object path (starts at `start_pose`).
    #[getter]
    fn trajectory(&self) -> MinimumJerk {
        MinimumJerk::from_core(self.scenario.trajectory.clone())
    }

    /// The internal-force reference: `{"eps": (6(k−1),)}` (constant ε_d in the controller's
    /// coordinates), `{"squeeze": N, "between": (i, j)}` (1-based grasps; negative: tension) or
    /// `{"optimal": cost, "torque_limits": (N,) or None}` (ε_d chosen at every step by the optimal
    /// load distribution).
    #[getter]
    fn internal_force<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        match &self.scenario.internal_force {
            InternalForce::Eps(e) => d.set_item("eps", to_py_vector(py, e))?,
            InternalForce::Squeeze { newtons, i, j } => {
                d.set_item("squeeze", *newtons)?;
                d.set_item("between", (i + 1, j + 1))?;
            }
            InternalForce::Optimal(p) => {
                let cost = match &p.cost {
                    Cost::Torque { .. } => "torque",
                    Cost::Wrench { .. } => "wrench",
                    Cost::Internal { .. } => "internal",
                };
                d.set_item("optimal", cost)?;
                d.set_item("torque_limits", p.torque_limits.as_ref().map(|l| to_py_vector(py, l)))?;
            }
        }
        Ok(d)
    }

    /// The servo gains.
    #[getter]
    fn gains(&self) -> Gains {
        Gains { gains: self.scenario.controller.gains }
    }

    /// Whether the controller clamps torques to the URDF effort limits.
    #[getter]
    fn saturate(&self) -> bool {
        self.scenario.controller.saturate
    }

    /// Simulated duration, s.
    #[getter]
    fn duration(&self) -> f64 {
        self.scenario.duration
    }

    /// Control period, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.scenario.sim.dt
    }

    /// Integration substeps per control period.
    #[getter]
    fn substeps(&self) -> usize {
        self.scenario.sim.substeps
    }

    /// 'rk4' or 'semi_implicit_euler'.
    #[getter]
    fn integrator(&self) -> &'static str {
        integrator_name(self.scenario.sim.integrator)
    }

    /// (ω₀ rad/s, ζ) of the Baumgarte stabilisation, or None.
    #[getter]
    fn baumgarte(&self) -> Option<(f64, f64)> {
        self.scenario.sim.baumgarte
    }

    /// Log rate, Hz (samples of `simulate` and messages per topic of the MCAP log).
    #[getter]
    fn log_rate(&self) -> f64 {
        self.scenario.log_rate
    }

    /// The URDFs used, file name → text (the log's attachments).
    #[getter]
    fn urdfs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, text) in &self.scenario.urdfs {
            d.set_item(name, text)?;
        }
        Ok(d)
    }

    /// A controller set up as the scenario's: its model, gains, saturation, posture q0, and for
    /// `[internal_force] kind = "optimal"` its optimal problem (`step(..., optimal=True)`).
    fn controller(&self) -> PyResult<Controller> {
        let inner = crate::errors::guard(|| Ok(self.scenario.new_controller()?))?;
        Ok(Controller::from_core(inner))
    }

    /// A simulator of the truth at (q0, 0) with the scenario's simulation settings.
    fn simulator(&self) -> PyResult<Simulator> {
        let sc = &self.scenario;
        Simulator::from_parts(&sc.truth, &sc.q0, &vec![0.0; sc.truth.dof()], sc.sim)
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let s = slf.get();
        let base = s.base_dir.as_ref().map(|d| d.display().to_string());
        let args = (s.scenario.text.clone(), base, s.label.clone()).into_pyobject(py)?;
        Ok((slf.get_type().into_any(), args))
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let sc = &self.scenario;
        Ok(format!(
            "Scenario(name={}, k={}, dof={}, duration={}, dt={}, log_rate={})",
            PyString::new(py, &sc.name).repr()?,
            sc.truth.k(),
            sc.truth.dof(),
            crate::object::g(sc.duration),
            crate::object::g(sc.sim.dt),
            crate::object::g(sc.log_rate)
        ))
    }
}

/// Loads a scenario file (TOML; URDF paths relative to its folder), or the embedded default
/// (the UR5 and Panda carrying a 3 kg box) when `path` is None.
#[pyfunction]
#[pyo3(signature = (path=None))]
pub fn load_scenario(py: Python<'_>, path: Option<PathBuf>) -> PyResult<Scenario> {
    match path {
        None => {
            let sc = run(py, || Ok(core::Scenario::default_scenario()?))?;
            Scenario::wrap(py, sc, None, EMBEDDED_LABEL.to_string())
        }
        Some(path) => {
            let label = path.display().to_string();
            let sc = run(py, || Ok(core::Scenario::from_file(&path)?))?;
            let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
            Scenario::wrap(py, sc, Some(absolute(&dir)), label)
        }
    }
}

/// Parses a scenario from its TOML `text`, URDF paths relative to `base_dir` (None: the
/// embedded models, by file name). The same as `Scenario(text, base_dir)`.
#[pyfunction]
#[pyo3(signature = (text, base_dir=Some(PathBuf::from("."))))]
pub fn load_scenario_string(py: Python<'_>, text: String, base_dir: Option<PathBuf>) -> PyResult<Scenario> {
    Scenario::parse(py, text, base_dir, "<string>".to_string())
}
