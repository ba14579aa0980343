//! `closedchain simulate`: run a scenario and write its MCAP log.
//!
//! The scenario is a TOML file or, without one, the embedded default. The log goes to `-o FILE`,
//! else `default.mcap` (embedded default) or `<scenario file stem>.mcap`, in the current
//! directory. While the run goes, a progress bar is drawn on stderr when stderr is a terminal.
//! At the end the run's summary table and the log's path and size are printed on stdout.
//!
//! Exit codes: 0 when the run completes; 1 when the scenario is bad (the message names the file
//! and the key), the log cannot be written (the OS error is given), or the run stops early (the
//! message says why, and whether the log up to that instant is complete); 130 when interrupted
//! by Ctrl-C (SIGINT), SIGTERM or SIGHUP: the run stops at the next control step, the log is
//! finished, the summary is printed. A second signal exits at once, without finishing the log
//! (the target is then left as it was, beside a `.partial` file).
//!
//! The log is written beside the target and renamed over it when finished
//! ([`cc_core::io::log`]); an output that is one of the run's input files (the scenario, a URDF) is
//! refused before anything is written. A run the scenario's step bound refuses
//! ([`cc_core::io::scenario::Scenario::run_length`]) fails before the log is created; a long one is
//! warned about with its step count.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use cc_core::io::log::{McapLog, refuse_overwriting_inputs};
use cc_core::io::run::{RunStop, run as run_scenario};
use cc_core::io::sample::SampleSink;
use clap::Args;

use crate::scenario::{self, DEFAULT_LABEL};
use crate::{EXIT_INTERRUPTED, Failure, emit};

/// Arguments of `closedchain simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Scenario file (TOML); without it, the embedded default (the shipped UR5 and Panda
    /// carrying a 3 kg box while squeezing it with 20 N).
    #[arg(value_name = "SCENARIO")]
    pub scenario: Option<PathBuf>,
    /// The MCAP log to write (replaced if it exists). Default: `default.mcap` for the embedded
    /// default, `<scenario file stem>.mcap` for a file, in the current directory.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Simulated seconds (default: the scenario's `simulation.duration`).
    #[arg(long, value_name = "S", value_parser = positive_seconds)]
    pub duration: Option<f64>,
    /// Draw no progress bar (it is drawn on stderr only when stderr is a terminal).
    #[arg(long)]
    pub no_progress: bool,
}

/// Set by the SIGINT/SIGTERM/SIGHUP handler; the run checks it before every control step.
static STOP: AtomicBool = AtomicBool::new(false);

/// `closedchain simulate`.
pub fn run(args: &SimulateArgs) -> Result<ExitCode, Failure> {
    // First, so that a Ctrl-C during loading and assembly is already a clean stop.
    install_interrupt_handler();
    let sc = scenario::load(args.scenario.as_deref())?;
    let output = args.output.clone().unwrap_or_else(|| default_output(args.scenario.as_deref()));
    refuse_overwriting_inputs(&output, &sc.sources).map_err(|e| Failure(e.to_string()))?;
    let length = sc.run_length(args.duration)?;
    if let Some(warning) = length.warning() {
        let _ = writeln!(std::io::stderr(), "closedchain: warning: {warning}");
    }
    let attachments: Vec<(String, Vec<u8>)> =
        sc.urdfs.iter().map(|(name, text)| (name.clone(), text.as_bytes().to_vec())).collect();
    let mut log = McapLog::create(&output, &sc.truth, &sc.text, &attachments).map_err(|e| Failure(e.to_string()))?;

    let duration = args.duration.unwrap_or(sc.duration);
    let show = !args.no_progress && std::io::stderr().is_terminal();
    let mut bar = ProgressBar::new(show, duration);
    if show {
        let label = args.scenario.as_ref().map_or(DEFAULT_LABEL.to_string(), |p| p.display().to_string());
        let line = format!("simulating '{}' ({label}) for {duration} s → {}", sc.name, output.display());
        let _ = writeln!(std::io::stderr(), "{}", cc_core::error::printable(&line));
    }
    let summary = {
        let sink: &mut dyn SampleSink = &mut log;
        run_scenario(&sc, Some(duration), Some(sink), &STOP, &mut |f| bar.draw(f))
    };
    bar.clear();
    // The run finished the log on every path (finishing again is a no-op); whether its summary
    // and footer were written and it is in place decides what is said about it below.
    let complete = log.is_complete();
    drop(log);
    let interrupted = summary.stopped.as_ref().is_some_and(RunStop::is_interrupt);

    let size = std::fs::metadata(&output).map(|m| m.len()).unwrap_or(0);
    let state = if complete { "" } else { ", INCOMPLETE: no summary or footer" };
    emit(&format!("{summary}log {} ({}{state})\n", output.display(), human_size(size)))?;
    let log_state = match complete {
        true => format!("the log up to then is complete: {}", output.display()),
        false => format!(
            "the log is INCOMPLETE (its summary and footer were not written): {}; read_log recovers its complete chunks",
            output.display()
        ),
    };
    match &summary.stopped {
        None if complete => Ok(ExitCode::SUCCESS),
        None => Err(Failure(log_state)),
        Some(reason) if interrupted => {
            let message = format!("closedchain: {reason} (Ctrl-C, SIGTERM or SIGHUP); {log_state}");
            let _ = writeln!(std::io::stderr(), "{}", cc_core::error::printable(&message));
            Ok(ExitCode::from(EXIT_INTERRUPTED))
        }
        Some(reason) => Err(Failure(format!("the run stopped early: {reason}; {log_state}"))),
    }
}

/// `default.mcap`, or `<stem>.mcap` of the scenario file, in the current directory.
fn default_output(scenario: Option<&Path>) -> PathBuf {
    let stem = scenario.and_then(Path::file_stem).and_then(|s| s.to_str()).filter(|s| !s.is_empty());
    PathBuf::from(format!("{}.mcap", stem.unwrap_or("default")))
}

/// The first Ctrl-C, SIGTERM or SIGHUP asks the run to stop (it finishes the log); a second one
/// exits at once. If no handler can be installed, they keep their default effect (the log is
/// then cut short: the target is left as it was, beside the `.partial` file).
fn install_interrupt_handler() {
    let installed = ctrlc::set_handler(|| {
        if STOP.swap(true, Ordering::SeqCst) {
            let _ = writeln!(std::io::stderr(), "\nclosedchain: interrupted twice; exiting without finishing the log");
            std::process::exit(i32::from(EXIT_INTERRUPTED));
        }
    });
    if let Err(e) = installed {
        let _ = writeln!(
            std::io::stderr(),
            "closedchain: warning: cannot handle Ctrl-C/SIGTERM ({e}); they will cut the log short"
        );
    }
}

/// `--duration`: a finite number of seconds > 0.
fn positive_seconds(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("'{s}' is not a finite number of seconds > 0")),
    }
}

/// `1234` → `1.2 kB (1234 bytes)`.
fn human_size(bytes: u64) -> String {
    let b = bytes as f64;
    let (value, unit) = match bytes {
        0..1_000 => return format!("{bytes} bytes"),
        1_000..1_000_000 => (b / 1e3, "kB"),
        1_000_000..1_000_000_000 => (b / 1e6, "MB"),
        _ => (b / 1e9, "GB"),
    };
    format!("{value:.1} {unit}, {bytes} bytes")
}

/// A one-line progress bar on stderr, redrawn with `\r` at most every [`ProgressBar::PERIOD_S`]
/// (a run of the default scenario takes about 30 ms: redrawing at each of the run's 100
/// progress calls would cost the terminal more than the bar tells).
struct ProgressBar {
    enabled: bool,
    duration: f64,
    start: Instant,
    /// Wall time of the last redraw, s since `start` (negative: none yet).
    last: f64,
    /// Characters of the line on screen (0: none).
    drawn: usize,
}

impl ProgressBar {
    const WIDTH: usize = 30;
    const PERIOD_S: f64 = 0.05;

    fn new(enabled: bool, duration: f64) -> Self {
        Self { enabled, duration, start: Instant::now(), last: f64::NEG_INFINITY, drawn: 0 }
    }

    /// Draws the bar at `fraction` (0–1) of the run, unless it was drawn less than
    /// [`ProgressBar::PERIOD_S`] ago.
    fn draw(&mut self, fraction: f64) {
        if !self.enabled {
            return;
        }
        let f = fraction.clamp(0.0, 1.0);
        let elapsed = self.start.elapsed().as_secs_f64();
        if elapsed - self.last < Self::PERIOD_S {
            return;
        }
        self.last = elapsed;
        let line = bar_line(f, self.duration, elapsed);
        // Pad over a longer previous line.
        let _ = write!(std::io::stderr(), "\r{line:<width$}", width = self.drawn);
        self.drawn = self.drawn.max(line.chars().count());
    }

    /// Erases the bar (the summary follows on stdout), and a `^C` the terminal echoed after it.
    fn clear(&mut self) {
        if self.drawn > 0 {
            let _ = write!(std::io::stderr(), "\r{}\r", " ".repeat(self.drawn + 4));
            self.drawn = 0;
        }
    }
}

/// `[#########---------------------]  30 %  1.80 / 6.00 s  ETA 0.4 s`.
fn bar_line(fraction: f64, duration: f64, elapsed: f64) -> String {
    let filled = ((fraction * ProgressBar::WIDTH as f64).round() as usize).min(ProgressBar::WIDTH);
    let eta = if fraction > 0.0 { elapsed * (1.0 - fraction) / fraction } else { f64::NAN };
    let eta = if eta.is_finite() { format!("ETA {eta:.1} s") } else { "ETA …".to_string() };
    format!(
        "[{}{}] {:>3.0} %  {:.2} / {:.2} s  {eta}",
        "#".repeat(filled),
        "-".repeat(ProgressBar::WIDTH - filled),
        100.0 * fraction,
        fraction * duration,
        duration
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn output_is_named_after_the_scenario() {
        assert_eq!(default_output(None), PathBuf::from("default.mcap"));
        assert_eq!(default_output(Some(Path::new("scenarios/lift.toml"))), PathBuf::from("lift.mcap"));
        assert_eq!(default_output(Some(Path::new("/tmp/a.b.toml"))), PathBuf::from("a.b.mcap"));
    }

    #[test]
    fn durations_must_be_positive_and_finite() {
        assert_eq!(positive_seconds("0.5"), Ok(0.5));
        for bad in ["0", "-1", "nan", "inf", "soon"] {
            assert!(positive_seconds(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn sizes_and_bars_read_well() {
        assert_eq!(human_size(999), "999 bytes");
        assert_eq!(human_size(1_234_567), "1.2 MB, 1234567 bytes");
        let half = bar_line(0.5, 6.0, 1.0);
        assert!(half.starts_with(&format!("[{}{}]", "#".repeat(15), "-".repeat(15))), "{half}");
        assert!(half.contains("50 %") && half.contains("3.00 / 6.00 s") && half.contains("ETA 1.0 s"), "{half}");
        assert!(bar_line(0.0, 6.0, 0.0).contains("ETA …"));
    }
}
