//! Writing results safely: atomic, durable file replacement, append-only logs sealed by
//! the checkpoint, folder locks and output-folder guards. All file operations of a run or
//! study go through here.
//!
//! Every result file is written to a hidden temporary file in the same folder, flushed to
//! disk, renamed over the target, and the folder is flushed too, so a reader (or a crash
//! or power loss at any moment) sees either the old or the new complete file, never a
//! partial or empty one.
//!
//! Test hook: with the environment variable `ATTA_FAILPOINT=N` the process stops (exit
//! code [`FAILPOINT_EXIT`], no clean-up, like `kill -9`) just before its N-th file
//! operation (each create, write, fsync, rename, truncate, unlink). The test suite uses it
//! to interrupt runs and studies at every file operation in turn, with `ATTA_NO_FSYNC=1`
//! (fsyncs still count as operations but are skipped: they matter only on a power loss).

use std::cell::Cell;
use std::fs;
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::OnceLock;

/// Exit code of a process stopped by `ATTA_FAILPOINT`.
pub const FAILPOINT_EXIT: i32 = 86;

/// Name of the lock file in a locked run or study folder.
pub const LOCK_FILE: &str = ".atta.lock";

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

/// Problems with a run or study folder as a whole.
#[derive(Debug, thiserror::Error)]
pub enum FolderError {
    /// File-system problem.
    #[error(transparent)]
    File(#[from] FileError),
    /// Another process holds the folder's lock.
    #[error("{dir} is in use by another atta process ({holder}); wait for it to finish or stop it first")]
    Busy {
        /// The folder.
        dir: PathBuf,
        /// Who holds it (from the lock file).
        holder: String,
    },
    /// `--force` on a folder that holds the working directory.
    #[error("refusing to replace {dir}: it holds the working directory; run atta from outside it")]
    HoldsWorkingDir {
        /// The folder.
        dir: PathBuf,
    },
    /// `--force` on a folder atta did not make.
    #[error("refusing to delete {dir}: it is not an atta run or study folder ({why})")]
    NotAtta {
        /// The folder.
        dir: PathBuf,
        /// Why it does not look like one.
        why: String,
    },
}

/// Stops the process before the N-th file operation when `ATTA_FAILPOINT=N` is set (a
/// test hook, see the module docs).
fn failpoint() {
    static LIMIT: OnceLock<Option<u64>> = OnceLock::new();
    static COUNT: AtomicU64 = AtomicU64::new(0);
    let limit = LIMIT.get_or_init(|| {
        std::env::var("ATTA_FAILPOINT")
            .ok()
            .and_then(|v| v.trim().parse().ok())
    });
    if let Some(n) = *limit {
        if COUNT.fetch_add(1, Ordering::SeqCst) + 1 == n {
            std::process::exit(FAILPOINT_EXIT);
        }
    }
}

/// Whether fsyncs are skipped (`ATTA_NO_FSYNC=1`, a test hook: a flush only matters on a
/// power loss, which a test cannot cause, and skipping it keeps the kill-point harness
/// fast; the operation still counts as a kill point).
fn skip_sync() -> bool {
    static SKIP: OnceLock<bool> = OnceLock::new();
    *SKIP.get_or_init(|| std::env::var_os("ATTA_NO_FSYNC").is_some_and(|v| v == "1"))
}

/// Flushes `f` to disk (see [`skip_sync`]).
fn sync(f: &fs::File, data_only: bool) -> std::io::Result<()> {
    if skip_sync() {
        Ok(())
    } else if data_only {
        f.sync_data()
    } else {
        f.sync_all()
    }
}

static IN_FLIGHT: AtomicU64 = AtomicU64::new(0);
static STOPPING: AtomicBool = AtomicBool::new(false);
thread_local! {
    static DEPTH: Cell<u32> = const { Cell::new(0) };
}

/// A file operation in flight (see [`stop_writes`]).
struct InFlight;

/// Marks a file operation as in flight; once [`stop_writes`] was called, a new (not
/// nested) operation waits forever instead (the process is about to exit).
fn in_flight() -> InFlight {
    if DEPTH.get() == 0 {
        IN_FLIGHT.fetch_add(1, Ordering::SeqCst);
        if STOPPING.load(Ordering::SeqCst) {
            IN_FLIGHT.fetch_sub(1, Ordering::SeqCst);
            loop {
                std::thread::park();
            }
        }
    }
    DEPTH.set(DEPTH.get() + 1);
    InFlight
}

impl Drop for InFlight {
    fn drop(&mut self) {
        DEPTH.set(DEPTH.get() - 1);
        if DEPTH.get() == 0 {
            IN_FLIGHT.fetch_sub(1, Ordering::SeqCst);
        }
    }
}

/// Lets the file operations in flight (a whole atomic write, append, …) finish and holds
/// back any new one, so the process can exit on a signal without leaving a half-done
/// operation. Returns once none is in flight (or after `patience`).
pub fn stop_writes(patience: std::time::Duration) {
    STOPPING.store(true, Ordering::SeqCst);
    let start = std::time::Instant::now();
    while IN_FLIGHT.load(Ordering::SeqCst) > 0 && start.elapsed() < patience {
        std::thread::sleep(std::time::Duration::from_millis(1));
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

/// Whether `name` is one of atta's temporary files (`.NAME.tmp`, `.NAME.tmp.png`).
pub fn is_temp_name(name: &str) -> bool {
    name.starts_with('.') && (name.ends_with(".tmp") || name.contains(".tmp."))
}

/// Flushes a folder's entries (new names, renames) to disk.
pub fn sync_dir(dir: &Path) -> Result<(), FileError> {
    let _op = in_flight();
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    failpoint();
    fs::File::open(dir)
        .and_then(|d| sync(&d, false))
        .map_err(|e| FileError::new("cannot sync folder", dir, e))
}

/// Creates `dir` (and missing parents) if needed, durably.
pub fn ensure_dir(dir: &Path) -> Result<(), FileError> {
    let _op = in_flight();
    if dir.as_os_str().is_empty() || dir.is_dir() {
        return Ok(());
    }
    if let Some(parent) = dir.parent() {
        ensure_dir(parent)?;
    }
    failpoint();
    match fs::create_dir(dir) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && dir.is_dir() => return Ok(()),
        Err(e) => return Err(FileError::new("cannot create folder", dir, e)),
    }
    sync_dir(dir.parent().unwrap_or(Path::new(".")))
}

/// Writes `bytes` to `path` atomically and durably: temporary file, fsync, rename, fsync
/// of the folder. A crash, kill or power loss at any moment leaves either the old or the
/// new complete file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    let _op = in_flight();
    let parent = path.parent().unwrap_or(Path::new(""));
    ensure_dir(parent)?;
    let tmp = temp_path(path);
    failpoint();
    let mut f = fs::File::create(&tmp).map_err(|e| FileError::new("cannot create", &tmp, e))?;
    failpoint();
    f.write_all(bytes)
        .map_err(|e| FileError::new("cannot write", &tmp, e))?;
    failpoint();
    sync(&f, false).map_err(|e| FileError::new("cannot sync", &tmp, e))?;
    drop(f);
    rename_into_place(&tmp, path)
}

/// The buffered writer of an [`AtomicFile`].
pub type FileWriter = std::io::BufWriter<fs::File>;

/// Temporary files of the [`AtomicFile`]s being written, for [`remove_open_temp_files`].
static OPEN_TEMPS: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

fn forget_temp(tmp: &Path) {
    if let Ok(mut open) = OPEN_TEMPS.lock() {
        open.retain(|t| t != tmp);
    }
}

/// Removes the temporary files of the [`AtomicFile`]s still being written (a process
/// stopping on a signal, after [`stop_writes`]: no drop runs then), so an interrupted
/// long write (a replay written while it runs) leaves nothing behind.
pub fn remove_open_temp_files() {
    if let Ok(mut open) = OPEN_TEMPS.lock() {
        for t in open.drain(..) {
            let _ = fs::remove_file(t);
        }
    }
}

/// A file being written atomically, piece by piece: [`AtomicFile::create`] makes a
/// temporary file next to `path` and hands out its writer; [`AtomicFile::commit`] takes
/// the writer back, syncs the file and renames it over `path`. Dropped without a commit,
/// the temporary file is removed and `path` is left as it was. For files fed by a
/// long computation (a replay's page and trajectory, written while it is simulated).
pub struct AtomicFile {
    path: PathBuf,
    tmp: PathBuf,
    done: bool,
}

impl AtomicFile {
    /// Creates the temporary file of `path` (and `path`'s folder if needed).
    pub fn create(path: &Path) -> Result<(AtomicFile, FileWriter), FileError> {
        let _op = in_flight();
        ensure_dir(path.parent().unwrap_or(Path::new("")))?;
        let tmp = temp_path(path);
        failpoint();
        let f = fs::File::create(&tmp).map_err(|e| FileError::new("cannot create", &tmp, e))?;
        if let Ok(mut open) = OPEN_TEMPS.lock() {
            open.push(tmp.clone());
        }
        let file = AtomicFile {
            path: path.to_path_buf(),
            tmp,
            done: false,
        };
        Ok((file, std::io::BufWriter::with_capacity(1 << 20, f)))
    }

    /// The error of a failed write to this file; the temporary file is removed.
    pub fn fail(self, e: std::io::Error) -> FileError {
        FileError::new("cannot write", &self.tmp, e)
    }

    /// Flushes and syncs the temporary file (written through `w`) and renames it over the
    /// target.
    pub fn commit(mut self, w: FileWriter) -> Result<(), FileError> {
        let _op = in_flight();
        failpoint();
        let synced = w
            .into_inner()
            .map_err(|e| e.into_error())
            .and_then(|f| sync(&f, false));
        if let Err(e) = synced {
            return Err(self.fail(e));
        }
        self.done = true;
        let renamed = rename_into_place(&self.tmp, &self.path);
        forget_temp(&self.tmp);
        renamed
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if !self.done {
            let _ = fs::remove_file(&self.tmp);
            forget_temp(&self.tmp);
        }
    }
}

/// Renames a complete, synced temporary file `tmp` over `path` and syncs the folder.
pub fn rename_into_place(tmp: &Path, path: &Path) -> Result<(), FileError> {
    let _op = in_flight();
    failpoint();
    fs::rename(tmp, path).map_err(|e| FileError::new("cannot rename into place", path, e))?;
    sync_dir(path.parent().unwrap_or(Path::new("")))
}

/// Flushes an existing file's content to disk (for files written by other libraries
/// before [`rename_into_place`]).
pub fn sync_file(path: &Path) -> Result<(), FileError> {
    let _op = in_flight();
    failpoint();
    fs::File::open(path)
        .and_then(|f| sync(&f, false))
        .map_err(|e| FileError::new("cannot sync", path, e))
}

/// `v` as pretty-printed JSON with a final newline (the form of every JSON result file).
pub fn pretty_json<T: serde::Serialize>(v: &T) -> Vec<u8> {
    let mut s = serde_json::to_vec_pretty(v).expect("result types serialise");
    s.push(b'\n');
    s
}

/// Appends `bytes` to `path` (created if missing) and flushes them to disk. An append is
/// not atomic: a file grown this way is trusted only up to the length a checkpoint
/// sealed (see [`Seal`]), or is a log that may differ between reruns (timings).
pub fn append(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    let _op = in_flight();
    let new = !path.exists();
    failpoint();
    let mut f = fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(|e| FileError::new("cannot open", path, e))?;
    failpoint();
    f.write_all(bytes)
        .map_err(|e| FileError::new("cannot write", path, e))?;
    failpoint();
    sync(&f, true).map_err(|e| FileError::new("cannot sync", path, e))?;
    if new {
        sync_dir(path.parent().unwrap_or(Path::new("")))?;
    }
    Ok(())
}

/// Cuts `path` to its first `len` bytes, durably.
pub fn truncate(path: &Path, len: u64) -> Result<(), FileError> {
    let _op = in_flight();
    failpoint();
    let f = fs::OpenOptions::new()
        .write(true)
        .open(path)
        .map_err(|e| FileError::new("cannot open", path, e))?;
    f.set_len(len)
        .and_then(|()| sync(&f, false))
        .map_err(|e| FileError::new("cannot truncate", path, e))
}

/// Removes a file (missing is fine).
pub fn remove_file(path: &Path) -> Result<(), FileError> {
    let _op = in_flight();
    failpoint();
    match fs::remove_file(path) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(FileError::new("cannot remove", path, e)),
    }
}

/// Removes temporary files left by an interrupted [`write_atomic`] below `dir`. Symbolic
/// links are never followed (a link to a folder elsewhere is left alone).
pub fn remove_temp_files(dir: &Path) -> Result<(), FileError> {
    let Ok(entries) = fs::read_dir(dir) else {
        return Ok(());
    };
    for e in entries.flatten() {
        let p = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        let Ok(kind) = e.file_type() else { continue };
        if kind.is_dir() {
            remove_temp_files(&p)?;
        } else if kind.is_file() && is_temp_name(&name) {
            remove_file(&p)?;
        }
    }
    Ok(())
}

/// Names in `dir` (not recursive), without the lock file; empty if `dir` does not exist.
pub fn entries(dir: &Path) -> Vec<String> {
    let Ok(rd) = fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut names: Vec<String> = rd
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n != LOCK_FILE)
        .collect();
    names.sort();
    names
}

/// Whether `dir` exists and holds anything (apart from a lock file).
pub fn is_non_empty_dir(dir: &Path) -> bool {
    !entries(dir).is_empty()
}

/// An exclusive lock on a run or study folder, held while this value lives (an OS file
/// lock on `DIR/.atta.lock`, which names the holder; the kernel releases it when the
/// process ends, however it ends), and a shared lock on every folder above it (so
/// `--force` of a folder that holds it is refused, [`replace_folder`]). Dropping it
/// removes the lock file.
#[derive(Debug)]
pub struct FolderLock {
    file: fs::File,
    path: PathBuf,
    _above: Above,
}

impl FolderLock {
    /// Locks `dir` (created if missing) or fails with [`FolderError::Busy`] naming the
    /// holder.
    pub fn acquire(dir: &Path) -> Result<FolderLock, FolderError> {
        let _op = in_flight();
        use std::os::unix::fs::MetadataExt;
        ensure_dir(dir)?;
        let path = dir.join(LOCK_FILE);
        loop {
            failpoint();
            let mut file = fs::OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(|e| FileError::new("cannot create lock file", &path, e))?;
            match file.try_lock() {
                Ok(()) => {}
                Err(fs::TryLockError::WouldBlock) => {
                    let mut holder = String::new();
                    let _ = file.read_to_string(&mut holder);
                    let holder = holder.trim();
                    return Err(FolderError::Busy {
                        dir: dir.to_path_buf(),
                        holder: if holder.is_empty() {
                            "holder unknown".into()
                        } else {
                            holder.to_string()
                        },
                    });
                }
                Err(fs::TryLockError::Error(e)) => {
                    return Err(FileError::new("cannot lock", &path, e).into())
                }
            }
            // The previous holder may have removed the file between our open and lock:
            // then we hold a lock on a file nobody else sees; try again.
            let ours = file.metadata().ok();
            let current = fs::metadata(&path).ok();
            let same = matches!((ours, current), (Some(a), Some(b)) if a.ino() == b.ino() && a.dev() == b.dev());
            if !same {
                continue;
            }
            let me = format!("pid {} on {}\n", std::process::id(), host_name());
            file.set_len(0)
                .and_then(|()| file.rewind())
                .and_then(|()| file.write_all(me.as_bytes()))
                .map_err(|e| FileError::new("cannot write", &path, e))?;
            return Ok(FolderLock {
                file,
                path,
                _above: Above::lock(dir),
            });
        }
    }

    /// The folder this lock is on.
    pub fn dir(&self) -> &Path {
        self.path.parent().unwrap_or(Path::new(""))
    }
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        let _op = in_flight();
        // Remove the name while still holding the lock, then release it by closing.
        failpoint();
        let _ = fs::remove_file(&self.path);
        let _ = self.file.unlock();
    }
}

/// Replaces the atta folder `dir` by an empty one so it can be made anew (`--force`).
/// `dir` is resolved first (a symbolic link is followed: the folder it points to is
/// replaced and the link kept). Refused, with nothing touched: a folder that holds the
/// working directory, one `is_atta` says atta did not make ([`FolderError::NotAtta`]), one
/// another process writes ([`FolderError::Busy`]: its own lock, or the lock of any folder
/// inside it, see [`FolderLock`]). The empty replacement is made beside it first
/// (`.NAME.atta-new`); then the old folder is moved aside (`.NAME.atta-old`), the new one
/// moved into its place, and only then the old one deleted. Killed before the first move
/// the folder is untouched; after it, the old content is whole under the hidden name until
/// it is deleted (a later `--force` of the same folder removes left-overs of both names).
pub fn replace_folder(
    dir: &Path,
    is_atta: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), FolderError> {
    let _op = in_flight();
    let refuse = |why: &str| FolderError::NotAtta {
        dir: dir.into(),
        why: why.into(),
    };
    let target = match fs::canonicalize(dir) {
        Ok(c) => c,
        Err(_) if fs::symlink_metadata(dir).is_ok() => {
            return Err(refuse("it is a symbolic link to nothing"))
        }
        Err(_) => {
            // Nothing there: only left-overs of a `--force` killed half-way to clear.
            if let (Some(parent), Some(name)) = (dir.parent(), dir.file_name()) {
                let parent = if parent.as_os_str().is_empty() {
                    Path::new(".")
                } else {
                    parent
                };
                remove_leftovers(parent, &name.to_string_lossy())?;
            }
            return Ok(());
        }
    };
    let (Some(parent), Some(name)) = (target.parent(), target.file_name()) else {
        return Err(refuse("it is a file-system root"));
    };
    let name = name.to_string_lossy().into_owned();
    if !target.is_dir() {
        return Err(refuse("it is not a folder"));
    }
    is_atta(&target).map_err(|why| refuse(&why))?;
    if let Ok(cwd) = std::env::current_dir().and_then(fs::canonicalize) {
        if cwd.starts_with(&target) {
            return Err(FolderError::HoldsWorkingDir { dir: dir.into() });
        }
    }
    let mut lock = FolderLock::acquire(&target)?;
    check_no_writers_inside(&target)?;
    remove_leftovers(parent, &name)?;
    if entries(&target).is_empty() {
        // Nothing to delete (and an empty folder stays where it is).
        return Ok(());
    }
    let new = parent.join(format!(".{name}.atta-new"));
    let aside = parent.join(format!(".{name}.atta-old"));
    failpoint();
    fs::create_dir(&new).map_err(|e| FileError::new("cannot create folder", &new, e))?;
    failpoint();
    fs::rename(&target, &aside).map_err(|e| FileError::new("cannot move aside", dir, e))?;
    failpoint();
    if let Err(e) = fs::rename(&new, &target) {
        // Put the old folder back: nothing is lost.
        let _ = fs::rename(&aside, &target);
        let _ = fs::remove_dir(&new);
        return Err(FileError::new("cannot move into place", dir, e).into());
    }
    sync_dir(parent)?;
    // The lock file moved with the old folder: release it there.
    lock.path = aside.join(LOCK_FILE);
    drop(lock);
    failpoint();
    fs::remove_dir_all(&aside).map_err(|e| FileError::new("cannot remove", &aside, e))?;
    Ok(sync_dir(parent)?)
}

/// Removes what a `--force` of `parent/name` killed half-way left: the old folder moved
/// aside (whole, being deleted), an empty replacement not yet moved into place.
fn remove_leftovers(parent: &Path, name: &str) -> Result<(), FileError> {
    let aside = parent.join(format!(".{name}.atta-old"));
    if aside.is_dir() {
        failpoint();
        fs::remove_dir_all(&aside).map_err(|e| FileError::new("cannot remove", &aside, e))?;
    }
    let new = parent.join(format!(".{name}.atta-new"));
    if new.is_dir() && entries(&new).is_empty() {
        failpoint();
        fs::remove_dir_all(&new).map_err(|e| FileError::new("cannot remove", &new, e))?;
    }
    Ok(())
}

/// Refuses a folder inside which a process holds a folder lock (a job-array task writing
/// its cell, a run being evolved): such writers hold a shared lock on every folder above
/// theirs ([`FolderLock`]).
fn check_no_writers_inside(dir: &Path) -> Result<(), FolderError> {
    let d = fs::File::open(dir).map_err(|e| FileError::new("cannot open", dir, e))?;
    match d.try_lock() {
        Ok(()) => {
            let _ = d.unlock();
            Ok(())
        }
        Err(fs::TryLockError::WouldBlock) => Err(FolderError::Busy {
            dir: dir.into(),
            holder: "writing a folder inside it, e.g. a job-array task".into(),
        }),
        // Folder locks not supported here (some network file systems): cannot tell.
        Err(fs::TryLockError::Error(_)) => Ok(()),
    }
}

/// Shared locks on the folders above a locked folder, one open folder per path per
/// process however many of its locks are below it, so `--force` of a folder sees that
/// something inside is being written ([`replace_folder`]).
#[derive(Debug, Default)]
struct Above(Vec<PathBuf>);

static ABOVE: std::sync::Mutex<Vec<(PathBuf, fs::File, usize)>> = std::sync::Mutex::new(Vec::new());

impl Above {
    /// Holds a shared lock on every folder above `dir` (best effort: a folder that cannot
    /// be opened or locked is skipped).
    fn lock(dir: &Path) -> Above {
        let Ok(canonical) = fs::canonicalize(dir) else {
            return Above::default();
        };
        let Ok(mut held) = ABOVE.lock() else {
            return Above::default();
        };
        let mut mine = Vec::new();
        for a in canonical.ancestors().skip(1) {
            if let Some(entry) = held.iter_mut().find(|(p, _, _)| p == a) {
                entry.2 += 1;
            } else {
                let Ok(f) = fs::File::open(a) else { continue };
                if f.try_lock_shared().is_err() {
                    continue;
                }
                held.push((a.to_path_buf(), f, 1));
            }
            mine.push(a.to_path_buf());
        }
        Above(mine)
    }
}

impl Drop for Above {
    fn drop(&mut self) {
        if let Ok(mut held) = ABOVE.lock() {
            for p in &self.0 {
                if let Some(i) = held.iter().position(|(q, _, _)| q == p) {
                    held[i].2 -= 1;
                    if held[i].2 == 0 {
                        held.swap_remove(i);
                    }
                }
            }
        }
    }
}

/// A process writing inside `dir` without holding its [`FolderLock`] (a job-array task in
/// a study folder other tasks share): while it lives, `--force` of `dir` or any folder
/// above it is refused as busy ([`replace_folder`]).
#[derive(Debug)]
pub struct WritingInside {
    _dir: fs::File,
    _above: Above,
}

impl WritingInside {
    /// Marks `dir` as written inside (best effort, as [`FolderLock`]'s locks above it: on a
    /// file system without folder locks nothing is marked).
    pub fn mark(dir: &Path) -> Result<WritingInside, FileError> {
        let d = fs::File::open(dir).map_err(|e| FileError::new("cannot open", dir, e))?;
        let _ = d.try_lock_shared();
        Ok(WritingInside {
            _dir: d,
            _above: Above::lock(dir),
        })
    }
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

/// Size and FNV-1a hash of a file's content (or of a prefix of an append-only file, or of
/// several files one after another): what a checkpoint records of the files it covers, so
/// a resume can tell that they are still what was committed. Extending a seal with more
/// bytes costs only those bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Seal {
    /// Length in bytes.
    pub bytes: u64,
    /// 64-bit FNV-1a of the content, as 16 hex digits.
    #[serde(with = "hex64")]
    pub fnv1a: u64,
}

impl Default for Seal {
    fn default() -> Self {
        Seal {
            bytes: 0,
            fnv1a: evo::seed::FNV1A_START,
        }
    }
}

impl Seal {
    /// The seal of `bytes`.
    pub fn of(bytes: &[u8]) -> Seal {
        let mut s = Seal::default();
        s.extend(bytes);
        s
    }

    /// Extends the seal by `bytes` appended to the content.
    pub fn extend(&mut self, bytes: &[u8]) {
        self.bytes += bytes.len() as u64;
        self.fnv1a = evo::seed::fnv1a_extend(self.fnv1a, bytes.iter().copied());
    }
}

mod hex64 {
    pub fn serialize<S: serde::Serializer>(v: &u64, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&format!("{v:016x}"))
    }
    pub fn deserialize<'de, D: serde::Deserializer<'de>>(d: D) -> Result<u64, D::Error> {
        let s: String = serde::Deserialize::deserialize(d)?;
        if s.len() != 16 {
            return Err(serde::de::Error::custom("expected 16 hex digits"));
        }
        u64::from_str_radix(&s, 16).map_err(serde::de::Error::custom)
    }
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
        assert_eq!(entries(&d.path().join("sub")), vec!["x.txt".to_string()]);
        fs::write(d.path().join("sub/.y.tmp"), b"partial").unwrap();
        remove_temp_files(d.path()).unwrap();
        assert!(!d.path().join("sub/.y.tmp").exists());
    }

    #[test]
    fn a_file_fed_piece_by_piece_replaces_the_old_one_only_when_committed() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("page.html");
        let (f, mut w) = AtomicFile::create(&p).unwrap();
        w.write_all(b"old").unwrap();
        f.commit(w).unwrap();
        assert_eq!(fs::read_to_string(&p).unwrap(), "old");
        // Failed or dropped before the commit: the old file, no temporary one.
        let (f, mut w) = AtomicFile::create(&p).unwrap();
        w.write_all(b"half a new").unwrap();
        let err = f.fail(std::io::Error::other("disk full"));
        assert!(err.to_string().contains("disk full"), "{err}");
        drop(w);
        let (f, mut w) = AtomicFile::create(&p).unwrap();
        w.write_all(b"half a new").unwrap();
        w.flush().unwrap();
        drop((f, w));
        assert_eq!(fs::read_to_string(&p).unwrap(), "old");
        assert_eq!(entries(d.path()), vec!["page.html".to_string()]);
        // (Interrupted: `remove_open_temp_files`, tested through the binary in
        // crates/cli/tests/integration/signals.rs, as it removes every open file of the process.)
        // More than the buffer: the whole content arrives.
        let big = vec![b'x'; 3 << 20];
        let (f, mut w) = AtomicFile::create(&p).unwrap();
        w.write_all(&big).unwrap();
        f.commit(w).unwrap();
        assert_eq!(fs::read(&p).unwrap(), big);
    }

    #[test]
    fn cleaning_temp_files_never_follows_a_symlink_out_of_the_folder() {
        let d = tempfile::tempdir().unwrap();
        let outside = d.path().join("outside");
        fs::create_dir_all(&outside).unwrap();
        fs::write(outside.join(".precious.tmp"), b"keep").unwrap();
        let run = d.path().join("run");
        fs::create_dir_all(&run).unwrap();
        std::os::unix::fs::symlink(&outside, run.join("link")).unwrap();
        std::os::unix::fs::symlink(outside.join(".precious.tmp"), run.join(".l.tmp")).unwrap();
        remove_temp_files(&run).unwrap();
        assert_eq!(fs::read(outside.join(".precious.tmp")).unwrap(), b"keep");
    }

    #[test]
    fn a_second_lock_on_a_folder_is_refused_naming_the_holder_and_freed_on_drop() {
        let d = tempfile::tempdir().unwrap();
        let first = FolderLock::acquire(d.path()).unwrap();
        let err = FolderLock::acquire(d.path()).unwrap_err().to_string();
        assert!(
            err.contains("in use by another atta process")
                && err.contains(&format!("pid {}", std::process::id())),
            "{err}"
        );
        drop(first);
        assert!(!d.path().join(LOCK_FILE).exists());
        let again = FolderLock::acquire(d.path()).unwrap();
        assert_eq!(again.dir(), d.path());
    }

    #[test]
    fn replace_folder_refuses_foreign_folders_and_leaves_them_whole() {
        let d = tempfile::tempdir().unwrap();
        let thesis = d.path().join("thesis");
        fs::create_dir_all(&thesis).unwrap();
        fs::write(thesis.join("chapter1.tex"), b"\\chapter{One}").unwrap();
        let err = replace_folder(&thesis, |_| Err("no manifest.json".into())).unwrap_err();
        assert!(
            err.to_string().contains("not an atta run or study folder"),
            "{err}"
        );
        assert_eq!(
            fs::read(thesis.join("chapter1.tex")).unwrap(),
            b"\\chapter{One}"
        );
        // Replaced by an empty folder, nothing left beside it.
        replace_folder(&thesis, |_| Ok(())).unwrap();
        assert!(thesis.is_dir() && entries(&thesis).is_empty());
        assert_eq!(entries(d.path()), vec!["thesis".to_string()]);
    }

    #[test]
    fn seals_extend_like_hashing_the_whole() {
        let mut s = Seal::of(b"generation,best\n");
        s.extend(b"0,1.5\n");
        assert_eq!(s, Seal::of(b"generation,best\n0,1.5\n"));
        assert_ne!(s, Seal::of(b"generation,best\n0,1.6\n"));
        let json = serde_json::to_string(&s).unwrap();
        assert_eq!(serde_json::from_str::<Seal>(&json).unwrap(), s);
    }
}
