//! Job arrays: a study split into numbered *cells* that separate processes (the tasks of
//! a Slurm job array, or any scheduler's) run independently into one study folder, and a
//! merge that builds the study's tables once every cell is finished.
//!
//! What a cell is belongs to the design: a grid cell of a `sweep` (a whole `reproduce`
//! study), one evolutionary run of a `budget` study (budgets are snapshots of shared
//! runs, so runs are what can run apart). This module has what the designs share: the
//! `--cells` list syntax ([`parse_cells`]) and joining a study folder other tasks may be
//! creating at the same moment ([`join`]).
//!
//! Concurrency: a task holds the study folder's lock only while it creates or checks the
//! folder's `config.toml` and manifest (other tasks wait for it, [`JOIN_PATIENCE`]); then
//! it writes only folders it owns — its cells' — each under that folder's own lock, and
//! keeps the study folder marked as written inside ([`WritingInside`]: `--force` of it is
//! refused while any task runs). The
//! merge holds the study folder's lock and each cell's while it reads it.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use super::StudyError;
use crate::files::{FolderError, FolderLock, WritingInside};

/// How long a task waits for another task that holds the study folder's lock while it
/// creates or checks the folder (milliseconds of work; a longer hold is a whole study
/// running in that folder, which is then reported as busy).
pub const JOIN_PATIENCE: Duration = Duration::from_secs(30);

/// Parses a `--cells` list against `n` cells: comma-separated cell numbers and ranges
/// `I-J` (inclusive, 1-based), e.g. `3`, `2-5`, `1,4-6`. Returns the cells in increasing
/// order without repeats. `what` names the cells for the out-of-range message ("the sweep
/// has 6 cells").
pub fn parse_cells(text: &str, n: usize, what: &str) -> Result<Vec<usize>, StudyError> {
    let bad = |m: String| StudyError::Invalid(format!("--cells {text}: {m}"));
    let number = |s: &str| -> Result<usize, StudyError> {
        let s = s.trim();
        match s.parse::<usize>() {
            Ok(0) => Err(bad("cells are numbered from 1".into())),
            Ok(v) => Ok(v),
            Err(_) => Err(bad(format!(
                "`{s}` is not a cell number; give numbers and ranges I-J separated by commas (e.g. 3, 2-5, 1,4-6)"
            ))),
        }
    };
    let mut cells = Vec::new();
    for part in text.split(',') {
        let (a, b) = match part.split_once('-') {
            Some((a, b)) => (number(a)?, number(b)?),
            None => {
                let v = number(part)?;
                (v, v)
            }
        };
        if a > b {
            return Err(bad(format!("the range {a}-{b} is empty ({a} > {b})")));
        }
        if b > n {
            return Err(bad(format!("cell {b} is out of range: {what} (1-{n})")));
        }
        cells.extend(a..=b);
    }
    cells.sort_unstable();
    cells.dedup();
    Ok(cells)
}

/// The cell of a job-array task: `SLURM_ARRAY_TASK_ID` (`value`, `None` when the variable
/// is not set) is the cell number, checked against `n` cells.
pub fn array_task_cell(value: Option<&str>, n: usize, what: &str) -> Result<usize, StudyError> {
    let Some(v) = value else {
        return Err(StudyError::Invalid(
            "--array-task: SLURM_ARRAY_TASK_ID is not set; run it as a task of `sbatch --array=1-N` (see docs/cluster.md) or give --cells".into(),
        ));
    };
    match v.trim().parse::<usize>() {
        Ok(c) if (1..=n).contains(&c) => Ok(c),
        Ok(c) => Err(StudyError::Invalid(format!(
            "--array-task: SLURM_ARRAY_TASK_ID={c} is out of range: {what} (1-{n}); submit with --array=1-{n}"
        ))),
        Err(_) => Err(StudyError::Invalid(format!(
            "--array-task: SLURM_ARRAY_TASK_ID={v} is not a cell number"
        ))),
    }
}

/// [`super::prepare`] for a folder that job-array tasks share: on resume it removes
/// leftover temporary files only directly in `dir` and in its `own` subfolders (relative
/// to `dir`, not below them), never in folders running tasks may be writing (their own
/// resume cleans those, under their locks).
pub fn prepare_shared(
    setup: &crate::config::Setup,
    dir: &Path,
    resume: bool,
    manifest_name: &str,
    manifest: &impl serde::Serialize,
    own: &[PathBuf],
) -> Result<FolderLock, StudyError> {
    super::prepare_with(setup, dir, resume, manifest_name, manifest, |d| {
        std::iter::once(d.to_path_buf())
            .chain(own.iter().map(|o| d.join(o)))
            .try_for_each(|f| remove_temp_files_in(&f))
    })
}

/// Removes atta's temporary files directly in `dir` (not below).
fn remove_temp_files_in(dir: &Path) -> Result<(), crate::files::FileError> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(());
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if e.file_type().is_ok_and(|k| k.is_file()) && crate::files::is_temp_name(&name) {
            crate::files::remove_file(&e.path())?;
        }
    }
    Ok(())
}

/// Runs `prepare` (which locks the study folder, creates or checks it and returns the
/// lock), waiting up to [`JOIN_PATIENCE`] while another process holds the lock, and
/// releases the lock at once: the task then writes only its own cells' folders. The
/// returned marker keeps the study folder busy for `--force` while the task writes
/// inside it (the task holds it until it ends).
pub fn join(
    prepare: impl Fn() -> Result<FolderLock, StudyError>,
) -> Result<WritingInside, StudyError> {
    let deadline = Instant::now() + JOIN_PATIENCE;
    loop {
        match prepare() {
            Err(StudyError::Folder(FolderError::Busy { .. })) if Instant::now() < deadline => {
                std::thread::sleep(Duration::from_millis(20));
            }
            Err(e) => return Err(e),
            Ok(lock) => {
                let inside = WritingInside::mark(lock.dir())?;
                return Ok(inside);
            }
        }
    }
}

/// A cell that the merge found not finished: its number, where it is and why.
#[derive(Clone, Debug, PartialEq)]
pub struct Unfinished {
    /// Cell number (1-based).
    pub cell: usize,
    /// Its folder.
    pub folder: String,
    /// "not started", "in progress (pid … on …)", "run 2 of dropper not finished", …
    pub why: String,
}

/// The merge's refusal: every unfinished cell, one per line, and the command that
/// finishes them.
pub fn refuse_merge(dir: &Path, total: usize, missing: &[Unfinished]) -> StudyError {
    let list: Vec<String> = missing
        .iter()
        .map(|m| format!("  cell {}: {} ({})", m.cell, m.folder, m.why))
        .collect();
    let cells: Vec<String> = missing.iter().map(|m| m.cell.to_string()).collect();
    StudyError::Invalid(format!(
        "cannot merge {}: {} of {total} cells are not finished:\n{}\nrun them first (the same command with `--cells {} --resume` instead of --merge), then merge again",
        dir.display(),
        missing.len(),
        list.join("\n"),
        cells.join(",")
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cells(t: &str, n: usize) -> Result<Vec<usize>, String> {
        parse_cells(t, n, "the sweep has 6 cells").map_err(|e| e.to_string())
    }

    #[test]
    fn cell_lists_take_numbers_and_ranges_sorted_without_repeats() {
        assert_eq!(cells("3", 6).unwrap(), [3]);
        assert_eq!(cells("2-5", 6).unwrap(), [2, 3, 4, 5]);
        assert_eq!(cells("5,1-2,2", 6).unwrap(), [1, 2, 5]);
        assert_eq!(cells(" 6 - 6 ", 6).unwrap(), [6]);
    }

    #[test]
    fn bad_cell_lists_name_the_flag_and_the_problem() {
        let e = cells("7", 6).unwrap_err();
        assert!(
            e.contains("--cells 7: cell 7 is out of range: the sweep has 6 cells (1-6)"),
            "{e}"
        );
        let e = cells("2-x", 6).unwrap_err();
        assert!(e.contains("--cells 2-x: `x` is not a cell number"), "{e}");
        assert!(cells("", 6).unwrap_err().contains("is not a cell number"));
        assert!(cells("1,,2", 6)
            .unwrap_err()
            .contains("is not a cell number"));
        assert!(cells("0-2", 6).unwrap_err().contains("numbered from 1"));
        let e = cells("5-2", 6).unwrap_err();
        assert!(e.contains("the range 5-2 is empty"), "{e}");
    }

    #[test]
    fn the_array_task_is_the_slurm_task_id() {
        let what = "the sweep has 4 cells";
        assert_eq!(array_task_cell(Some("3"), 4, what).unwrap(), 3);
        let e = array_task_cell(None, 4, what).unwrap_err().to_string();
        assert!(e.contains("SLURM_ARRAY_TASK_ID is not set"), "{e}");
        let e = array_task_cell(Some("0"), 4, what).unwrap_err().to_string();
        assert!(e.contains("SLURM_ARRAY_TASK_ID=0 is out of range"), "{e}");
        let e = array_task_cell(Some("5"), 4, what).unwrap_err().to_string();
        assert!(e.contains("--array=1-4"), "{e}");
        let e = array_task_cell(Some("x"), 4, what).unwrap_err().to_string();
        assert!(
            e.contains("SLURM_ARRAY_TASK_ID=x is not a cell number"),
            "{e}"
        );
    }

    #[test]
    fn join_waits_for_a_short_holder_and_releases_the_lock() {
        let d = tempfile::tempdir().unwrap();
        let dir = d.path().join("study");
        let held = FolderLock::acquire(&dir).unwrap();
        let releaser = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(100));
            drop(held);
        });
        join(|| Ok(FolderLock::acquire(&dir)?)).unwrap();
        releaser.join().unwrap();
        // Released: another process (here: another acquire) can take it.
        let again = FolderLock::acquire(&dir).unwrap();
        drop(again);
    }
}
