//! Writing results safely: atomic file replacement and output-folder guards.
//!
//! Every result file is written to a hidden temporary file in the same folder and renamed
//! over the target, so a reader (or a crash at any moment) sees either the old or the new
//! complete file, never a partial one.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

/// A file-system operation that failed, with the path it was about.
#[derive(Debug, thiserror::Error)]
#[error("{action} {path}: {error}")]
pub struct FileError {
    /// What was being done ("cannot write", …).
    pub action: &'static str,
    /// The path.
    pub path: PathBuf,
    /// The OS error (part of the message, not a separate `source`, so error chains do not
    /// repeat it).
    pub error: std::io::Error,
}

impl FileError {
    /// Wraps an IO error.
    pub fn new(action: &'static str, path: &Path, error: std::io::Error) -> Self {
        FileError {
            action,
            path: path.to_path_buf(),
            error,
        }
    }
}

/// Temporary name used while writing `path`.
fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp"))
}

/// Writes `bytes` to `path` atomically (temp file, rename): a crash or kill at any moment
/// leaves either the old or the new complete file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    write_atomic_impl(path, bytes, false)
}

/// As [`write_atomic`], and flushed to disk before the rename, so the new content also
/// survives a power loss (used for checkpoints).
pub fn write_durable(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    write_atomic_impl(path, bytes, true)
}

fn write_atomic_impl(path: &Path, bytes: &[u8], sync: bool) -> Result<(), FileError> {
    if let Some(parent) = path.parent() {
        if !parent.as_os_str().is_empty() {
            fs::create_dir_all(parent)
                .map_err(|e| FileError::new("cannot create folder", parent, e))?;
        }
    }
    let tmp = temp_path(path);
    let mut f = fs::File::create(&tmp).map_err(|e| FileError::new("cannot create", &tmp, e))?;
    f.write_all(bytes)
        .map_err(|e| FileError::new("cannot write", &tmp, e))?;
    if sync {
        f.sync_all()
            .map_err(|e| FileError::new("cannot sync", &tmp, e))?;
    }
    drop(f);
    fs::rename(&tmp, path).map_err(|e| FileError::new("cannot rename into place", path, e))
}

/// `v` as pretty-printed JSON with a final newline (the form of every JSON result file).
pub fn pretty_json<T: serde::Serialize>(v: &T) -> Vec<u8> {
    let mut s = serde_json::to_vec_pretty(v).expect("result types serialise");
    s.push(b'\n');
    s
}

/// Appends a line to `path` (for logs that may differ between reruns, like timings).
pub fn append_line(path: &Path, line: &str) -> Result<(), FileError> {
    let mut f = fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(|e| FileError::new("cannot open", path, e))?;
    writeln!(f, "{line}").map_err(|e| FileError::new("cannot write", path, e))
}

/// Removes temporary files left by an interrupted [`write_atomic`] below `dir`.
pub fn remove_temp_files(dir: &Path) -> Result<(), FileError> {
    let Ok(entries) = fs::read_dir(dir) else {
        return Ok(());
    };
    for e in entries.flatten() {
        let p = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        if p.is_dir() {
            remove_temp_files(&p)?;
        } else if name.starts_with('.') && name.ends_with(".tmp") {
            fs::remove_file(&p).map_err(|err| FileError::new("cannot remove", &p, err))?;
        }
    }
    Ok(())
}

/// Whether `dir` exists and holds anything.
pub fn is_non_empty_dir(dir: &Path) -> bool {
    fs::read_dir(dir)
        .map(|mut d| d.next().is_some())
        .unwrap_or(false)
}

/// The host name, for timing logs.
pub fn host_name() -> String {
    fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp_file() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("sub/x.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(fs::read_to_string(&p).unwrap(), "two");
        let names: Vec<_> = fs::read_dir(d.path().join("sub"))
            .unwrap()
            .flatten()
            .map(|e| e.file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("x.txt")]);
        fs::write(d.path().join("sub/.y.tmp"), b"partial").unwrap();
        remove_temp_files(d.path()).unwrap();
        assert!(!d.path().join("sub/.y.tmp").exists());
    }
}
