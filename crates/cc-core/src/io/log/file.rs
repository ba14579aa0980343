//! Where a log is written: a temporary file beside the target, renamed over it once the log is
//! finished, so that a log being written never destroys the file it will replace (a second run
//! on the same path, a run killed half-way) and a reader never sees a half-written file under
//! the target's name.
//!
//! A target that exists and is not a regular file (`/dev/null`, `/dev/full`, a FIFO) is written
//! directly: renaming over a device would replace the device. A symbolic link is written
//! through (its target is replaced), as a plain `open` would.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Temporary files made by this process, to give each its own name.
static TEMPORARIES: AtomicU64 = AtomicU64::new(0);

/// The file a log writes into, and where it goes when finished.
#[derive(Debug)]
pub(crate) struct Destination {
    /// The path the user named (for messages).
    pub target: PathBuf,
    /// The path renamed over when finished: `target`, or a symbolic link's target.
    final_path: PathBuf,
    /// The temporary file beside `final_path`; `None`: written directly (not a regular file).
    temporary: Option<PathBuf>,
}

impl Destination {
    /// Opens the file to write: a new temporary file `.<name>.<pid>-<n>.partial` beside the
    /// target, or the target itself when it exists and is not a regular file.
    pub fn open(target: &Path) -> std::io::Result<(Self, File)> {
        let meta = std::fs::metadata(target).ok();
        if meta.as_ref().is_some_and(|m| !m.is_file()) {
            if meta.as_ref().is_some_and(std::fs::Metadata::is_dir) {
                return Err(std::io::Error::new(std::io::ErrorKind::IsADirectory, "it is a directory"));
            }
            let file = std::fs::OpenOptions::new().write(true).open(target)?;
            let d = Self { target: target.to_path_buf(), final_path: target.to_path_buf(), temporary: None };
            return Ok((d, file));
        }
        // Through a symbolic link (also a dangling one) to the file it names.
        let final_path = match std::fs::read_link(target) {
            Ok(link) => match target.parent() {
                Some(dir) => dir.join(link),
                None => link,
            },
            Err(_) => target.to_path_buf(),
        };
        let name = final_path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "log".into());
        let dir = final_path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        loop {
            let n = TEMPORARIES.fetch_add(1, Ordering::Relaxed);
            let temporary = dir.join(format!(".{name}.{}-{n}.partial", std::process::id()));
            match std::fs::OpenOptions::new().write(true).create_new(true).open(&temporary) {
                Ok(file) => {
                    let d = Self { target: target.to_path_buf(), final_path, temporary: Some(temporary) };
                    return Ok((d, file));
                }
                // Left by an earlier process with our pid: take the next name.
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
                Err(e) => return Err(e),
            }
        }
    }

    /// The file being written (the temporary one until [`Destination::commit`]).
    pub fn writing(&self) -> &Path {
        self.temporary.as_deref().unwrap_or(&self.final_path)
    }

    /// Renames the temporary file over the target. Idempotent.
    pub fn commit(&mut self) -> std::io::Result<()> {
        match self.temporary.take() {
            Some(t) => std::fs::rename(&t, &self.final_path).inspect_err(|_| self.temporary = Some(t)),
            None => Ok(()),
        }
    }

    /// Removes the temporary file (the log could not even be started). Idempotent.
    pub fn discard(&mut self) {
        if let Some(t) = self.temporary.take() {
            let _ = std::fs::remove_file(t);
        }
    }
}

/// True when `a` and `b` name the same existing file (same device and inode on Unix; the same
/// canonical path elsewhere), whatever the spelling (`./x`, `x`, a link).
pub fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        match (std::fs::metadata(a), std::fs::metadata(b)) {
            (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    {
        match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
            (Ok(x), Ok(y)) => x == y,
            _ => false,
        }
    }
}

/// Refuses a log `path` that is one of the run's `inputs` (the scenario file, its URDFs):
/// writing the log there would destroy it.
pub fn refuse_overwriting_inputs(path: &Path, inputs: &[PathBuf]) -> Result<(), super::LogError> {
    match inputs.iter().find(|input| same_file(path, input)) {
        Some(input) => Err(super::LogError::unwritable(
            path,
            None,
            format!(
                "refused: it is the input file {} (the log would replace it); choose another output",
                input.display()
            ),
        )),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("cc-log-file-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).expect("scratch dir");
        d
    }

    #[test]
    fn the_target_is_replaced_only_when_committed() {
        let d = scratch("commit");
        let target = d.join("run.mcap");
        std::fs::write(&target, b"first run").expect("write");
        let (mut dest, _file) = Destination::open(&target).expect("open");
        assert_ne!(dest.writing(), target.as_path());
        std::fs::write(dest.writing(), b"second run").expect("write");
        assert_eq!(std::fs::read(&target).expect("read"), b"first run", "replaced before the commit");
        dest.commit().expect("commit");
        assert_eq!(std::fs::read(&target).expect("read"), b"second run");
        assert_eq!(std::fs::read_dir(&d).expect("dir").count(), 1, "a temporary file is left");
        dest.commit().expect("idempotent");
    }

    #[test]
    fn a_discarded_log_leaves_the_old_file() {
        let d = scratch("discard");
        let target = d.join("run.mcap");
        std::fs::write(&target, b"first run").expect("write");
        let (mut dest, _file) = Destination::open(&target).expect("open");
        dest.discard();
        assert_eq!(std::fs::read(&target).expect("read"), b"first run");
        assert_eq!(std::fs::read_dir(&d).expect("dir").count(), 1);
    }

    #[test]
    fn a_device_is_written_directly() {
        let (dest, _file) = Destination::open(Path::new("/dev/null")).expect("open /dev/null");
        assert_eq!(dest.writing(), Path::new("/dev/null"));
        assert!(Destination::open(&std::env::temp_dir()).is_err(), "a directory is not a log");
    }

    #[test]
    fn same_file_sees_through_spellings() {
        let d = scratch("same");
        let a = d.join("a.toml");
        std::fs::write(&a, b"x").expect("write");
        let spelled = d.join(".").join("a.toml");
        assert!(same_file(&a, &spelled));
        assert!(!same_file(&a, &d.join("b.toml")), "a missing file is no input");
        assert!(refuse_overwriting_inputs(&spelled, std::slice::from_ref(&a)).is_err());
        assert!(refuse_overwriting_inputs(&d.join("b.mcap"), &[a]).is_ok());
    }
}
