//! Running a scenario from Python (`closedchain.simulate`, whose Python half is
//! `closedchain._simulation`): [`cc_core::io::run::run`] with the GIL released, recording every
//! sample into flat buffers ([`Recorder`], a [`SampleSink`]) and, when asked, into the same MCAP
//! log the command-line program writes ([`McapLog`]).
//!
//! [`record_run`] is the one way a scenario runs here, shared by `simulate` (one run, this
//! thread) and `simulate_many` (many runs on a local rayon pool, [`simulate_many`]).
//!
//! Ctrl-C: the progress callback (about 100 calls per run) takes the GIL for a moment to run
//! Python's signal handlers (`check_signals`) and the user's progress callable; an exception
//! from either sets the stop flag, the run ends at the next step, the log is finished, and the
//! exception is handed back to the Python half, which raises it after building the result.

use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Duration;

use numpy::IntoPyArray;
use numpy::ndarray::{ArrayD, IxDyn};
use pyo3::exceptions::PyOSError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use cc_core::ClosedChainModel;
use cc_core::io::log::fields::read_back_fields;
use cc_core::io::log::{LogError, McapLog};
use cc_core::io::run::{RunStop, Summary, SummaryValue, run, summary_table};
use cc_core::io::sample::{Sample, SampleSink};
use cc_core::io::scenario::Scenario as CoreScenario;
use cc_core::io::signals::SIGNALS;

use crate::convert::read_only;
use crate::errors::{Error, panic_message};
use crate::scenario::Scenario;

/// A [`SampleSink`] that keeps every sample in memory, one flat buffer per signal of
/// [`SIGNALS`] (the core's one list of them), and tees it into an MCAP log.
pub struct Recorder {
    n: usize,
    k: usize,
    /// Declared contacts (the width of `friction_margins`).
    contacts: usize,
    /// Per signal of [`SIGNALS`], its rows one after another.
    buffers: Vec<Vec<f64>>,
    /// Samples recorded.
    len: usize,
    log: Option<McapLog>,
}

impl Recorder {
    /// A recorder for `model` (N joints, k arms) and `contacts` declared point contacts,
    /// expecting about `capacity` samples.
    pub fn new(model: &ClosedChainModel, contacts: usize, capacity: usize, log: Option<McapLog>) -> Self {
        let (n, k) = (model.dof(), model.k());
        // Reserve for the expected run, up to 10⁴ samples (a long run grows as it goes).
        let c = capacity.min(10_000);
        let buffers =
            SIGNALS.iter().map(|s| Vec::with_capacity(s.width.shape(c, n, k, contacts).iter().product())).collect();
        Self { n, k, contacts, buffers, len: 0, log }
    }

    /// Every signal as a numpy array (read-only), by name, in the shape of its width: (T,),
    /// (T, N), (T, 3), (T, 4), (T, 6), (T, k, 6), (T, 6(k−1)) or (T, m) for the m declared
    /// contacts; the counts as integers.
    fn into_arrays<'py>(self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (t, n, k, m) = (self.len, self.n, self.k, self.contacts);
        let d = PyDict::new(py);
        for (signal, data) in SIGNALS.iter().zip(self.buffers) {
            let shape = signal.width.shape(t, n, k, m);
            let shape_error = |e: numpy::ndarray::ShapeError| Error::Internal(format!("{}: {e}", signal.name));
            if signal.count {
                let counts: Vec<i64> = data.iter().map(|&x| x as i64).collect();
                let a = ArrayD::from_shape_vec(IxDyn(&shape), counts).map_err(shape_error)?;
                d.set_item(signal.name, read_only(a.into_pyarray(py)))?;
            } else {
                let a = ArrayD::from_shape_vec(IxDyn(&shape), data).map_err(shape_error)?;
                d.set_item(signal.name, read_only(a.into_pyarray(py)))?;
            }
        }
        Ok(d)
    }
}

impl SampleSink for Recorder {
    fn record(&mut self, model: &ClosedChainModel, s: &Sample<'_>) -> Result<(), LogError> {
        // The log first: a sample it refuses (a NaN) is kept by neither, so both hold the same.
        if let Some(log) = self.log.as_mut() {
            log.record(model, s)?;
        }
        for (signal, buffer) in SIGNALS.iter().zip(self.buffers.iter_mut()) {
            (signal.push)(s, buffer);
        }
        self.len += 1;
        Ok(())
    }

    fn finish(&mut self) -> Result<(), LogError> {
        match self.log.as_mut() {
            Some(log) => log.finish(),
            None => Ok(()),
        }
    }
}

/// The names of the recorded signals, in order ([`SIGNALS`]): `_native.SIGNALS`.
pub(crate) fn signal_names() -> Vec<&'static str> {
    SIGNALS.iter().map(|s| s.name).collect()
}

/// Every field of the summary by name, and `real_time_factor`.
fn summary_dict<'py>(py: Python<'py>, s: &Summary) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, value) in s.fields() {
        match value {
            SummaryValue::Text(t) => d.set_item(name, t)?,
            SummaryValue::Count(n) => d.set_item(name, n)?,
            SummaryValue::Number(x) => d.set_item(name, x)?,
            SummaryValue::Maybe(x) => d.set_item(name, x)?,
            SummaryValue::Peaks(p) => d.set_item(name, PyList::new(py, p.iter().copied())?)?,
            SummaryValue::Stop(why) => d.set_item(name, why)?,
        }
    }
    Ok(d)
}

/// The names of a run summary's fields, in order ([`Summary::fields`]): `_native.SUMMARY_FIELDS`.
pub(crate) fn summary_fields() -> Vec<&'static str> {
    Summary::default().fields().iter().map(|(name, _)| *name).collect()
}

/// The fields of the log's own topics that hold a signal ([`read_back_fields`]):
/// `_native.LOG_FIELDS`, `(topic, key, signal, kind, optional)` each.
pub(crate) fn log_fields() -> Vec<(&'static str, &'static str, &'static str, &'static str, bool)> {
    read_back_fields().into_iter().map(|f| (f.topic, f.key, f.signal, f.kind, f.optional)).collect()
}

/// One summary field's value read from Python, owned (what a [`SummaryValue`] borrows).
enum Owned {
    Text(String),
    Count(usize),
    Number(f64),
    Maybe(Option<f64>),
    Peaks(Vec<(f64, f64)>),
    Stop(Option<String>),
}

impl Owned {
    fn value(&self) -> SummaryValue<'_> {
        match self {
            Owned::Text(t) => SummaryValue::Text(t),
            Owned::Count(n) => SummaryValue::Count(*n),
            Owned::Number(x) => SummaryValue::Number(*x),
            Owned::Maybe(x) => SummaryValue::Maybe(*x),
            Owned::Peaks(p) => SummaryValue::Peaks(p),
            Owned::Stop(s) => SummaryValue::Stop(s.clone()),
        }
    }
}

/// `_native._summary_table(summary)`: the core's summary table ([`summary_table`]) of a summary
/// dict (`SimulationResult.summary`: a run's, or one recomputed from a log with its `source`).
/// Each field is read as [`Summary::fields`] types it; a missing one (or None where a value is
/// required) reads `n/a`.
#[pyfunction]
#[pyo3(name = "_summary_table")]
pub(crate) fn summary_table_of(summary: &Bound<'_, PyAny>) -> PyResult<String> {
    let item = |name: &str| -> PyResult<Option<Bound<'_, PyAny>>> {
        match summary.get_item(name) {
            Ok(v) if v.is_none() => Ok(None),
            Ok(v) => Ok(Some(v)),
            Err(e) if e.is_instance_of::<pyo3::exceptions::PyKeyError>(summary.py()) => Ok(None),
            Err(e) => Err(e),
        }
    };
    let mut owned = Vec::new();
    for (name, template) in Summary::default().fields() {
        let v = item(name)?;
        let value = match (template, v) {
            (SummaryValue::Maybe(_), v) => Owned::Maybe(v.map(|v| v.extract()).transpose()?),
            (SummaryValue::Stop(_), v) => Owned::Stop(v.map(|v| v.str().map(|s| s.to_string())).transpose()?),
            (_, None) => continue,
            (SummaryValue::Text(_), Some(v)) => Owned::Text(v.str()?.to_string()),
            (SummaryValue::Count(_), Some(v)) => Owned::Count(v.extract()?),
            (SummaryValue::Number(_), Some(v)) => Owned::Number(v.extract()?),
            (SummaryValue::Peaks(_), Some(v)) => Owned::Peaks(v.extract()?),
        };
        owned.push((name, value));
    }
    let source = item("source")?.map(|v| v.str().map(|s| s.to_string())).transpose()?;
    let fields: Vec<_> = owned.iter().map(|(name, v)| (*name, v.value())).collect();
    Ok(summary_table(&fields, source.as_deref()))
}

/// Checks a `duration` argument (s): finite and > 0, or None for the scenario's own.
fn check_duration(duration: Option<f64>) -> PyResult<()> {
    match duration {
        Some(d) if !(d.is_finite() && d > 0.0) => {
            Err(Error::value(format!("duration is {d}; it must be finite and > 0 (s)")).into())
        }
        _ => Ok(()),
    }
}

/// Checks the run's length before it starts ([`CoreScenario::run_length`]: `dt` longer than the
/// duration, more than `simulation.max_steps` integration steps: `closedchain.ModelError`
/// naming the key) and warns (`RuntimeWarning`, with the step count) about a long one. `what`
/// prefixes the messages (`scenarios[3]: `).
fn check_run_length(py: Python<'_>, sc: &CoreScenario, duration: Option<f64>, what: &str) -> PyResult<()> {
    let length = sc.run_length(duration).map_err(|mut e| {
        e.element = format!("{what}{}", e.element);
        Error::Model(e)
    })?;
    if let Some(w) = length.warning() {
        let category = py.get_type::<pyo3::exceptions::PyRuntimeWarning>();
        py.import("warnings")?.call_method1("warn", (format!("{what}{w}"), category, 3))?;
    }
    Ok(())
}

/// Runs `sc` for `duration` s (None: its own) with [`cc_core::io::run::run`] — its own controller
/// and simulator — recording every logged sample into a [`Recorder`] (teed into `log` when
/// given). Call without the GIL. A panic in the core (a bug) is caught: the recorder keeps what
/// was recorded up to it and the first element is `Err(message)`.
pub(crate) fn record_run(
    sc: &CoreScenario,
    duration: Option<f64>,
    log: Option<McapLog>,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(f64),
) -> (Result<Summary, String>, Recorder) {
    let d = duration.unwrap_or(sc.duration);
    let steps = (d / sc.sim.dt).round().max(1.0);
    let log_every = ((1.0 / sc.log_rate) / sc.sim.dt).round().max(1.0);
    let capacity = (steps / log_every).ceil() as usize + 1;
    let mut recorder = Recorder::new(&sc.truth, sc.contacts.iter().map(Vec::len).sum(), capacity, log);
    let summary = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        run(sc, duration, Some(&mut recorder), stop, progress)
    }))
    .map_err(|payload| panic_message(&*payload));
    (summary, recorder)
}

/// What [`simulate`] hands the Python half: the signals, the summary as a dict, the summary
/// table, the exception that stopped the run from Python (Ctrl-C, or the progress callable's),
/// if any, and why the run stopped early as fields — `(step, time, reason)` of
/// [`cc_core::io::run::RunStop`], so `SimulationError`'s attributes come from the core's values,
/// not from its message.
type RunOutput<'py> =
    (Bound<'py, PyDict>, Bound<'py, PyDict>, String, Option<Py<PyAny>>, Option<(Option<usize>, Option<f64>, String)>);

/// Runs `scenario` for `duration` s (default: its own) and returns every sample at the log
/// rate; with `log`, writes the MCAP log (attachments: the scenario's URDFs). `progress` is
/// called with the completed fraction about 100 times. The GIL is released while the core runs.
#[pyfunction]
#[pyo3(name = "_simulate", signature = (scenario, duration=None, log=None, progress=None))]
pub fn simulate<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, Scenario>,
    duration: Option<f64>,
    log: Option<PathBuf>,
    progress: Option<Py<PyAny>>,
) -> PyResult<RunOutput<'py>> {
    let sc = &scenario.get().scenario;
    check_duration(duration)?;
    check_run_length(py, sc, duration, "")?;
    if let Some(path) = &log {
        cc_core::io::log::refuse_overwriting_inputs(path, &sc.sources).map_err(os_error)?;
    }
    let stop = AtomicBool::new(false);
    let pending: Mutex<Option<PyErr>> = Mutex::new(None);
    let outcome = py.detach(|| {
        let mcap = match &log {
            Some(path) => {
                let attachments: Vec<(String, Vec<u8>)> =
                    sc.urdfs.iter().map(|(n, t)| (n.clone(), t.as_bytes().to_vec())).collect();
                let created = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    McapLog::create(path, &sc.truth, &sc.text, &attachments)
                }));
                match created {
                    Ok(Ok(m)) => Some(m),
                    Ok(Err(e)) => return Err(os_error(e)),
                    Err(payload) => return Err(Error::Internal(panic_message(&*payload)).into()),
                }
            }
            None => None,
        };
        let mut on_progress = |fraction: f64| {
            if stop.load(Ordering::Relaxed) {
                return;
            }
            Python::attach(|py| {
                let r = py.check_signals().and_then(|()| match &progress {
                    Some(p) => p.call1(py, (fraction,)).map(drop),
                    None => Ok(()),
                });
                if let Err(e) = r {
                    *pending.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
                    stop.store(true, Ordering::Relaxed);
                }
            });
        };
        Ok(record_run(sc, duration, mcap, &stop, &mut on_progress))
    })?;
    let (summary, recorder) = match outcome {
        (Ok(summary), recorder) => (summary, recorder),
        (Err(message), _) => return Err(Error::Internal(message).into()),
    };
    let signals = recorder.into_arrays(py)?;
    let text = summary.to_string();
    let error = pending.into_inner().unwrap_or_else(|p| p.into_inner()).map(|e| e.into_value(py).into_any());
    let stop = summary.stopped.as_ref().map(|s| (s.step(), s.time(), s.reason()));
    Ok((signals, summary_dict(py, &summary)?, text, error, stop))
}

/// A log that cannot be created as an `OSError` with its `errno` when the OS gave one
/// (`e.errno == errno.ENOSPC`) and the whole message (path, what failed, the OS's words).
fn os_error(e: LogError) -> PyErr {
    match e.os_code() {
        Some(code) => PyOSError::new_err((code, e.to_string())),
        None => PyOSError::new_err(e.to_string()),
    }
}

/// What [`simulate_many`] hands the Python half: per run (in input order) its signals, summary
/// dict and summary table; and the exception that stopped the batch (Ctrl-C, or the progress
/// callable's), if any.
type ManyOutput<'py> = (Vec<(Bound<'py, PyDict>, Bound<'py, PyDict>, String)>, Option<Py<PyAny>>);

/// Runs every scenario of `scenarios` for `duration` s (None: each its own) on a local rayon
/// pool of `workers` threads (None: one per core), each run with its own controller and
/// simulator ([`record_run`]), and returns the runs in input order. The GIL is released for
/// the whole batch; this thread polls Python's signal handlers every 50 ms and calls
/// `progress` with the completed fraction of the batch when it has moved by 1 %. Ctrl-C (or an
/// exception from `progress`) stops every run at its next step. A run that fails (diverges, a
/// singular state, a panic of the core) keeps its samples up to then and says why in its
/// summary's `stopped`; it does not stop the others.
#[pyfunction]
#[pyo3(name = "_simulate_many", signature = (scenarios, workers=None, duration=None, progress=None))]
pub fn simulate_many<'py>(
    py: Python<'py>,
    scenarios: &Bound<'py, PyAny>,
    workers: Option<usize>,
    duration: Option<f64>,
    progress: Option<Py<PyAny>>,
) -> PyResult<ManyOutput<'py>> {
    check_duration(duration)?;
    if workers == Some(0) {
        return Err(Error::value("workers: expected a number of threads ≥ 1 (or None: all cores), got 0").into());
    }
    let mut bound: Vec<Bound<'py, Scenario>> = Vec::new();
    for (i, s) in scenarios.try_iter()?.enumerate() {
        let s = s?;
        let sc = s.cast_into::<Scenario>().map_err(|e| {
            let given = e.into_inner();
            let name = given.get_type().name().map_or_else(|_| "?".to_string(), |n| format!("'{n}'"));
            pyo3::exceptions::PyTypeError::new_err(format!(
                "scenarios[{i}]: expected a closedchain.Scenario, got {name}"
            ))
        })?;
        bound.push(sc);
    }
    let cores: Vec<&CoreScenario> = bound.iter().map(|b| &b.get().scenario).collect();
    for (i, sc) in cores.iter().enumerate() {
        check_run_length(py, sc, duration, &format!("scenarios[{i}]: "))?;
    }
    let n = cores.len();
    if n == 0 {
        return Ok((Vec::new(), None));
    }
    let threads = workers.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |p| p.get())).min(n);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("closedchain-sweep-{i}"))
        .build()
        .map_err(|e| Error::Internal(format!("cannot start {threads} worker threads: {e}")))?;

    let stop = AtomicBool::new(false);
    // Per run, the completed fraction as f64 bits (written by its worker, read by the poller).
    let fractions: Vec<AtomicU64> = (0..n).map(|_| AtomicU64::new(0.0f64.to_bits())).collect();
    let mut pending: Option<PyErr> = None;

    let outputs = py.detach(|| {
        std::thread::scope(|scope| {
            let (finished, wait) = std::sync::mpsc::channel::<()>();
            let (cores, fractions, stop, pool) = (&cores, &fractions, &stop, &pool);
            let batch = scope.spawn(move || {
                use rayon::prelude::*;
                let out = pool.install(|| {
                    cores
                        .par_iter()
                        .enumerate()
                        .map(|(i, sc)| {
                            let mut on_progress = |f: f64| fractions[i].store(f.to_bits(), Ordering::Relaxed);
                            let out = record_run(sc, duration, None, stop, &mut on_progress);
                            fractions[i].store(1.0f64.to_bits(), Ordering::Relaxed);
                            out
                        })
                        .collect::<Vec<_>>()
                });
                drop(finished);
                out
            });
            // Until the batch ends (the sender is dropped, also by a panic): every 50 ms, run
            // Python's signal handlers and the progress callable on this (the calling) thread.
            let mut shown = -1.0f64;
            while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) = wait.recv_timeout(Duration::from_millis(50)) {
                if stop.load(Ordering::Relaxed) {
                    continue;
                }
                let fraction =
                    fractions.iter().map(|f| f64::from_bits(f.load(Ordering::Relaxed))).sum::<f64>() / n as f64;
                Python::attach(|py| {
                    let mut r = py.check_signals();
                    if let (Ok(()), Some(p)) = (&r, &progress)
                        && fraction - shown >= 0.01
                    {
                        shown = fraction;
                        r = p.call1(py, (fraction,)).map(drop);
                    }
                    if let Err(e) = r {
                        pending = Some(e);
                        stop.store(true, Ordering::Relaxed);
                    }
                });
            }
            batch.join()
        })
    });
    let outputs = match outputs {
        Ok(v) => v,
        Err(payload) => return Err(Error::Internal(panic_message(&*payload)).into()),
    };
    // The last progress call may raise too: the finished runs are not lost, the exception is
    // raised with them (as `results`) like any other from `progress`.
    if pending.is_none()
        && let Some(p) = &progress
        && let Err(e) = p.call1(py, (1.0,))
    {
        pending = Some(e);
    }
    let mut results = Vec::with_capacity(n);
    for ((summary, recorder), sc) in outputs.into_iter().zip(&cores) {
        let summary = summary.unwrap_or_else(|message| Summary {
            name: sc.name.clone(),
            stopped: Some(RunStop::Internal(message)),
            ..Summary::default()
        });
        let signals = recorder.into_arrays(py)?;
        results.push((signals, summary_dict(py, &summary)?, summary.to_string()));
    }
    let error = pending.map(|e| e.into_value(py).into_any());
    Ok((results, error))
}
