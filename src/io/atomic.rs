//! Atomic file output: every file enap writes goes through [`write_atomic`] or
//! [`write_atomic_with`], so a write that fails part-way (full disk, killed process) leaves the
//! old file, or none, never a truncated one.
//!
//! The bytes go to a temporary file beside the target (same directory, so the same file
//! system), which is renamed over the target once complete. A target that exists and is not a
//! regular file (`/dev/null`, a named pipe, a terminal) is written directly: renaming over it
//! would replace the device.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Writes `bytes` to `path` atomically (see the module docs).
///
/// # Errors
/// The I/O error of creating, writing or renaming the temporary file; the target is then
/// unchanged and the temporary file removed.
pub fn write_atomic(path: impl AsRef<Path>, bytes: impl AsRef<[u8]>) -> io::Result<()> {
    write_atomic_with(path, |w| w.write_all(bytes.as_ref()))
}

/// Writes to `path` atomically through `write`, which gets a buffered writer on the temporary
/// file (for outputs produced piece by piece).
///
/// # Errors
/// As [`write_atomic`], or the error `write` returns.
pub fn write_atomic_with(
    path: impl AsRef<Path>,
    write: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
) -> io::Result<()> {
    let path = path.as_ref();
    if fs::metadata(path).is_ok_and(|m| !m.is_file()) {
        let mut w = BufWriter::new(File::create(path)?);
        write(&mut w)?;
        return w.flush();
    }
    let tmp = temp_path(path);
    let result = write_and_rename(&tmp, path, write);
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

fn write_and_rename(
    tmp: &Path,
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
) -> io::Result<()> {
    let mut w = BufWriter::new(File::create(tmp)?);
    write(&mut w)?;
    let f = w.into_inner().map_err(|e| e.into_error())?;
    f.sync_all()?;
    drop(f);
    fs::rename(tmp, path)
}

/// A fresh name beside `path`: `.NAME.PID.N.tmp` in the same directory.
fn temp_path(path: &Path) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let name = path.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "out".into());
    path.with_file_name(format!(".{name}.{}.{n}.tmp", std::process::id()))
}

/// Whether two paths name the same file: compared after resolving `.`, `..` and symbolic links
/// (an output that does not exist yet is resolved through its directory).
pub fn same_file(a: &Path, b: &Path) -> bool {
    match (resolve(a), resolve(b)) {
        (Some(x), Some(y)) => x == y,
        _ => false,
    }
}

fn resolve(p: &Path) -> Option<PathBuf> {
    if let Ok(c) = fs::canonicalize(p) {
        return Some(c);
    }
    let name = p.file_name()?;
    let parent = match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    Some(fs::canonicalize(parent).ok()?.join(name))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("enap-atomic-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_failed_write_keeps_the_old_file_and_leaves_no_temporary() {
        let d = dir("fail");
        let target = d.join("model.json");
        fs::write(&target, "old").unwrap();
        let err = write_atomic_with(&target, |w| {
            w.write_all(b"half")?;
            Err(io::Error::other("disk full"))
        })
        .unwrap_err();
        assert_eq!(err.to_string(), "disk full");
        assert_eq!(fs::read_to_string(&target).unwrap(), "old");
        assert_eq!(fs::read_dir(&d).unwrap().count(), 1, "only the target is left");
        write_atomic(&target, "new").unwrap();
        assert_eq!(fs::read_to_string(&target).unwrap(), "new");
        assert_eq!(fs::read_dir(&d).unwrap().count(), 1);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn same_file_sees_through_dots_and_missing_outputs() {
        let d = dir("same");
        let a = d.join("a.dot");
        fs::write(&a, "x").unwrap();
        assert!(same_file(&a, &d.join(".").join("a.dot")));
        assert!(same_file(&d.join("new.dot"), &d.join(".").join("new.dot")));
        assert!(!same_file(&a, &d.join("b.dot")));
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn devices_are_written_in_place() {
        use std::os::unix::fs::FileTypeExt;
        write_atomic("/dev/null", "discarded").unwrap();
        assert!(fs::metadata("/dev/null").unwrap().file_type().is_char_device());
        let err = write_atomic("/dev/full", "x").unwrap_err();
        assert_eq!(err.raw_os_error(), Some(28), "ENOSPC: {err}");
    }
}
