//! Reading an input file as text, bounded: the one way cc-core opens a URDF or a scenario.
//!
//! Only a regular file is read (a FIFO, `/dev/zero` or a directory is refused before it is
//! opened, so nothing blocks or reads forever), at most a given number of bytes, as UTF-8.

use std::io::Read;
use std::path::Path;

use crate::error::ModelError;

/// Reads `path` as UTF-8 text of at most `max_bytes`. `what` names the kind of file in the
/// errors ("a URDF", "a scenario"); every error names `path` (`ModelError` key `file`).
pub fn read_bounded(path: &Path, what: &str, max_bytes: u64) -> Result<String, ModelError> {
    let label = path.display().to_string();
    let err = |reason: String| ModelError::new("file", reason).in_source(label.clone());
    let meta = std::fs::metadata(path).map_err(|e| err(format!("cannot be read: {e}")))?;
    if !meta.is_file() {
        let kind = if meta.is_dir() { "a directory" } else { "not a regular file (a device, FIFO or socket)" };
        return Err(err(format!("cannot be read: it is {kind}")));
    }
    if meta.len() > max_bytes {
        return Err(err(format!("is {} bytes; {what} may have at most {max_bytes}", meta.len())));
    }
    let file = std::fs::File::open(path).map_err(|e| err(format!("cannot be read: {e}")))?;
    let mut bytes = Vec::new();
    // The size may change between the look and the read: read one byte past the cap at most.
    file.take(max_bytes + 1).read_to_end(&mut bytes).map_err(|e| err(format!("cannot be read: {e}")))?;
    if bytes.len() as u64 > max_bytes {
        return Err(err(format!("has more than {max_bytes} bytes, the most {what} may have")));
    }
    String::from_utf8(bytes)
        .map_err(|e| err(format!("is not UTF-8 text (invalid byte at offset {})", e.utf8_error().valid_up_to())))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_what_is_not_a_bounded_regular_utf8_file() {
        let dir = std::env::temp_dir().join(format!("cc-text-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let e = read_bounded(&dir, "a scenario", 10).expect_err("a directory");
        assert!(e.to_string().contains("it is a directory"), "{e}");
        #[cfg(unix)]
        {
            let e = read_bounded(Path::new("/dev/zero"), "a scenario", 10).expect_err("a device");
            assert!(e.to_string().contains("not a regular file") && e.to_string().contains("/dev/zero"), "{e}");
        }
        let big = dir.join("big.toml");
        std::fs::write(&big, "x".repeat(11)).expect("write");
        let e = read_bounded(&big, "a scenario", 10).expect_err("too big");
        assert!(e.to_string().contains("is 11 bytes; a scenario may have at most 10"), "{e}");
        let bad = dir.join("bad.toml");
        std::fs::write(&bad, b"ab\xffcd").expect("write");
        let e = read_bounded(&bad, "a scenario", 10).expect_err("not UTF-8");
        assert!(e.to_string().contains("invalid byte at offset 2"), "{e}");
        std::fs::write(&bad, "a = 1").expect("write");
        assert_eq!(read_bounded(&bad, "a scenario", 10).expect("fits"), "a = 1");
        let e = read_bounded(&dir.join("missing.toml"), "a scenario", 10).expect_err("missing");
        assert!(e.to_string().contains("missing.toml") && e.to_string().contains("cannot be read"), "{e}");
        std::fs::remove_dir_all(&dir).expect("clean up");
    }
}
