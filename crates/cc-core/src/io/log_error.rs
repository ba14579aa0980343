//! Why a record of a run (an MCAP log, [`crate::io::sample::SampleSink`]) could not be written.

use std::path::{Path, PathBuf};

/// What went wrong with a record of a run: an MCAP log (`io::log::McapLog`) or another
/// [`crate::io::sample::SampleSink`], typed so a caller can tell a full
/// disk from a refused instant without reading the text. Every message begins with
/// `MCAP log <path>:` and names the instant (`t = … s`) when the failure concerns one.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LogError {
    /// The operating system (or the MCAP writer over it) refused an operation on the file:
    /// creating, writing, flushing, renaming it into place. `os` is the OS's own message, e.g.
    /// `No space left on device (os error 28)`; `code` its error number when there is one.
    #[error("MCAP log {}: {}{doing}: {os}", .path.display(), at(.time))]
    Io {
        /// The log's target path.
        path: PathBuf,
        /// The instant being written, s (None: the file's header, schemas or footer).
        time: Option<f64>,
        /// What was being done (`cannot write /tf`).
        doing: String,
        /// The OS's message, with every cause below it.
        os: String,
        /// The OS error number (`errno`), when the cause is an OS error.
        code: Option<i32>,
    },
    /// An instant refused before anything of it was written (the file stays valid up to the
    /// previous one): a non-finite value (the reason names the topic and the field), a sample
    /// that does not fit the model the log was made for, a time out of range.
    #[error("MCAP log {}: t = {time} s: {reason}", .path.display())]
    Instant {
        /// The log's target path.
        path: PathBuf,
        /// The instant, s.
        time: f64,
        /// Why it is refused.
        reason: String,
    },
    /// The log cannot be written (any more): it is finished, its writer thread stopped or
    /// could not start, an earlier write failed, the model's names or a schema cannot be
    /// encoded, or the path is one of the run's input files.
    #[error("MCAP log {}: {}{reason}", .path.display(), at(.time))]
    Unwritable {
        /// The log's target path.
        path: PathBuf,
        /// The instant concerned, s, if any.
        time: Option<f64>,
        /// Why.
        reason: String,
    },
}

fn at(time: &Option<f64>) -> String {
    time.map(|t| format!("t = {t} s: ")).unwrap_or_default()
}

impl LogError {
    /// An [`LogError::Io`] for `doing` on `path` from the error `e` (its chain of causes is
    /// kept in the message; the OS error number is found among them).
    pub(crate) fn io(
        path: &Path,
        time: Option<f64>,
        doing: impl Into<String>,
        e: &(dyn std::error::Error + 'static),
    ) -> Self {
        Self::Io { path: path.to_path_buf(), time, doing: doing.into(), os: describe(e), code: os_code(e) }
    }

    /// An [`LogError::Unwritable`] about `path`.
    pub(crate) fn unwritable(path: &Path, time: Option<f64>, reason: impl Into<String>) -> Self {
        Self::Unwritable { path: path.to_path_buf(), time, reason: reason.into() }
    }

    /// An [`LogError::Instant`] of `path` at `time`.
    pub(crate) fn instant(path: &Path, time: f64, reason: impl Into<String>) -> Self {
        Self::Instant { path: path.to_path_buf(), time, reason: reason.into() }
    }

    /// The log's target path.
    pub fn path(&self) -> &Path {
        match self {
            Self::Io { path, .. } | Self::Instant { path, .. } | Self::Unwritable { path, .. } => path,
        }
    }

    /// The OS error number, when the OS refused.
    pub fn os_code(&self) -> Option<i32> {
        match self {
            Self::Io { code, .. } => *code,
            _ => None,
        }
    }
}

/// `e` and every error below it (`source()`), joined by `: ` — the OS error (`No space left on
/// device (os error 28)`) that a wrapper's message (mcap's "I/O error from writing…") hides.
pub(crate) fn describe(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        let s_text = s.to_string();
        if !text.contains(&s_text) {
            text.push_str(": ");
            text.push_str(&s_text);
        }
        source = s.source();
    }
    text
}

/// The raw OS error number of `e` or of an error below it. Some wrappers (mcap's binrw
/// record errors) keep the `std::io::Error` only in their message, not as a `source()`: then
/// the number is read from std's own `(os error N)` suffix, the one part of that text std
/// guarantees.
fn os_code(e: &(dyn std::error::Error + 'static)) -> Option<i32> {
    let mut current = Some(e);
    while let Some(err) = current {
        if let Some(code) = err.downcast_ref::<std::io::Error>().and_then(std::io::Error::raw_os_error) {
            return Some(code);
        }
        current = err.source();
    }
    let text = describe(e);
    let start = text.rfind("(os error ")? + "(os error ".len();
    let end = start + text[start..].find(')')?;
    text[start..end].parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_path_the_instant_and_the_os_error() {
        let p = Path::new("/tmp/run.mcap");
        let e = std::io::Error::from_raw_os_error(28);
        let io = LogError::io(p, Some(0.5), "cannot write /tf", &e);
        assert_eq!(io.os_code(), Some(28));
        let text = io.to_string();
        assert!(text.starts_with("MCAP log /tmp/run.mcap: t = 0.5 s: cannot write /tf: "), "{text}");
        assert!(text.contains("os error 28"), "{text}");
        let header = LogError::io(p, None, "cannot write the header", &e);
        assert!(header.to_string().starts_with("MCAP log /tmp/run.mcap: cannot write the header: "), "{header}");
        let i = LogError::instant(p, 1.25, "/wrenches total[3] is NaN");
        assert_eq!(i.to_string(), "MCAP log /tmp/run.mcap: t = 1.25 s: /wrenches total[3] is NaN");
        assert_eq!(i.os_code(), None);
        assert_eq!(i.path(), p);
        // An OS error that a wrapper keeps only in its message.
        #[derive(Debug)]
        struct Wrapped;
        impl std::fmt::Display for Wrapped {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "Record parse failed: {}", std::io::Error::from_raw_os_error(28))
            }
        }
        impl std::error::Error for Wrapped {}
        assert_eq!(LogError::io(p, None, "cannot write", &Wrapped).os_code(), Some(28));
        let u = LogError::unwritable(p, None, "the log is already finished");
        assert_eq!(u.to_string(), "MCAP log /tmp/run.mcap: the log is already finished");
    }
}
