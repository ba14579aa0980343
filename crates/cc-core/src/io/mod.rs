//! The I/O layer: scenario files (TOML), running a scenario (simulator + controller + a
//! recorder), the recorded instant, and the MCAP log. Nothing below this layer imports it.

#[cfg(feature = "mcap")]
pub mod log;
pub mod log_error;
#[cfg(feature = "scenario")]
pub mod run;
pub mod sample;
#[cfg(feature = "scenario")]
pub mod scenario;
pub mod signals;
