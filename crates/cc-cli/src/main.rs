//! `closedchain`: the command-line program.
//!
//! This file holds the command-line definitions (clap derive) and the error and exit-code
//! policy; each subcommand lives in its own module:
//!
//! - `simulate` — [`simulate`]: run a scenario, write its MCAP log, print the summary;
//! - `check`    — [`check`]: validate and assemble a scenario, print its initial state;
//! - `info`     — [`info`]: the chain a URDF gives for a base and a tip;
//! - `bench`    — [`bench`]: ns per call on a user's scenario or robot.
//!
//! Exit codes: 0 success, 1 failure (bad scenario or model, unknown link, I/O, a run that
//! stopped early), 2 usage, 130 a simulation interrupted by Ctrl-C, SIGTERM or SIGHUP (its log
//! finished). Errors go
//! to stderr as `closedchain: error: …` naming the thing at fault and why; nothing panics.

mod arm;
mod bench;
mod check;
mod info;
mod scenario;
mod simulate;
mod timing;

use std::io::Write;
use std::process::ExitCode;

use clap::{CommandFactory, Parser, Subcommand};

/// Two (or more) robot arms rigidly holding one object: models, benchmarks, simulations.
#[derive(Debug, Parser)]
#[command(name = "closedchain", version, about, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a scenario (default: the embedded one) and write its MCAP log; print the summary.
    ///
    /// Exit status: 0 when the run completes; 1 for a bad scenario, a log that cannot be
    /// written, or a run that stops early (the log up to then is finished); 130 when
    /// interrupted by Ctrl-C, SIGTERM or SIGHUP (the log is finished first).
    Simulate(simulate::SimulateArgs),
    /// Validate and assemble a scenario (default: the embedded one) and print its initial state:
    /// arms, object, grasps, distribution, q, grasp residual, cond(A D⁻¹ Aᵀ), holding torques.
    Check(check::CheckArgs),
    /// Print the chain a URDF gives: base, joints (type, axis, limits), bodies and their merged
    /// masses, tip, degrees of freedom, total mass.
    Info(info::InfoArgs),
    /// Time closed-chain forward dynamics, a control step and a simulation step at a scenario's
    /// initial state (default: the embedded one); or, with --urdf, FK, RNEA, CRBA, the tool
    /// Jacobian and J̇q̇ of one arm on random states. ns per call, min and median over batches.
    Bench(bench::BenchArgs),
}

/// Exit code of a simulation stopped by Ctrl-C, SIGTERM or SIGHUP (128 + SIGINT, as shells
/// report Ctrl-C; the log is finished either way).
pub const EXIT_INTERRUPTED: u8 = 130;

/// Why a subcommand failed; printed to stderr, exit code 1.
#[derive(Debug)]
pub struct Failure(pub String);

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl From<cc_core::ModelError> for Failure {
    fn from(e: cc_core::ModelError) -> Self {
        Failure(e.to_string())
    }
}

impl From<cc_core::InputError> for Failure {
    fn from(e: cc_core::InputError) -> Self {
        Failure(e.to_string())
    }
}

/// A usage error found after parsing (options that do not go together): printed like clap's
/// own, exit code 2.
pub fn usage_error(message: &str) -> ! {
    Cli::command().error(clap::error::ErrorKind::ArgumentConflict, message).exit()
}

/// Writes `text` to stdout, control characters from names in files escaped
/// ([`cc_core::error::printable`]). A closed pipe (`closedchain info … | head`) is not an error.
pub fn emit(text: &str) -> Result<(), Failure> {
    let mut out = std::io::stdout().lock();
    let text = cc_core::error::printable(text);
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(Failure(format!("cannot write to stdout: {e}"))),
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // Help and version go to stdout with 0; usage errors to stderr with 2.
            let _ = e.print();
            return if e.use_stderr() { ExitCode::from(2) } else { ExitCode::SUCCESS };
        }
    };
    let result = match cli.command {
        Command::Simulate(args) => simulate::run(&args),
        Command::Check(args) => check::run(&args).map(|()| ExitCode::SUCCESS),
        Command::Info(args) => info::run(&args).map(|()| ExitCode::SUCCESS),
        Command::Bench(args) => bench::run(&args).map(|()| ExitCode::SUCCESS),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            let _ = writeln!(std::io::stderr(), "closedchain: error: {}", cc_core::error::printable(&e.0));
            ExitCode::FAILURE
        }
    }
}
