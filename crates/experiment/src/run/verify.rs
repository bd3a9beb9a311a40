//! Checked reads of a run folder, as a resume would check it: a finished run
//! ([`verify`], and [`verify_locked`], which also rebuilds stale derived files under the
//! folder's lock), a run's committed history ([`checked_history`]), and whether a run is
//! finished by its checkpoint alone ([`is_complete`]). Studies read their runs through these.
//!
//! [`verify`] and [`checked_history`] never write; a stale derived file is listed, never
//! used. Only [`verify_locked`] writes, and only derived files rebuilt from the commit.

use std::path::Path;

use evo::{GenerationStats, Genome};

use super::commit::{check_committed, rebuild, Checkpoint, Committed, Derived};
use super::folder::{check_identity, final_best, read_json, refuse_lost_checkpoint};
use super::history::Levels;
use super::{RunError, RunSpec};
use crate::config::Setup;
use crate::files::{self, FolderLock};

/// Whether the run folder holds a finished run of `setup` (by its checkpoint alone; see
/// [`verify`] for a checked read).
pub fn is_complete(dir: &Path, setup: &Setup) -> bool {
    read_json::<Checkpoint>(&dir.join("checkpoint.json"))
        .map(|c| c.next_generation >= setup.ea.generations)
        .unwrap_or(false)
}

/// A finished run, read and checked.
#[derive(Clone, Debug)]
pub struct Finished {
    /// Per-generation statistics (from the sealed history).
    pub history: Vec<GenerationStats>,
    /// Best genome of the last generation.
    pub best: Genome,
    /// Derived files found not to be what the commit implies ([`verify`] leaves them
    /// alone and reads the sealed data instead; [`verify_locked`] rebuilds them).
    pub stale: Vec<Derived>,
    /// Derived files [`verify_locked`] rebuilt.
    pub rebuilt: Vec<Derived>,
}

/// Reads the finished run `spec` of `setup` from `dir` after checking it as a resume
/// would (read-only): its manifest is this run's, its configuration is `setup`'s, its
/// checkpoint is final, the best genomes are what the checkpoint committed, and the
/// history is read from whichever of `generations.csv` and `history.bin` is intact
/// (a derived file that is not what the commit implies is listed in
/// [`Finished::stale`], never used). Studies read their runs through this.
pub fn verify(dir: &Path, setup: &Setup, spec: &RunSpec) -> Result<Finished, RunError> {
    let (finished, _) = verify_committed(dir, setup, spec)?;
    Ok(finished)
}

pub(super) fn verify_committed(
    dir: &Path,
    setup: &Setup,
    spec: &RunSpec,
) -> Result<(Finished, Committed), RunError> {
    if !dir.join("manifest.json").exists() {
        return Err(RunError::Unfinished {
            dir: dir.into(),
            why: "it has no manifest.json".into(),
        });
    }
    check_identity(setup, spec, dir, false)?;
    let cp_path = dir.join("checkpoint.json");
    if !cp_path.exists() {
        refuse_lost_checkpoint(dir)?;
        return Err(RunError::Unfinished {
            dir: dir.into(),
            why: "no generation is done".into(),
        });
    }
    let c: Checkpoint = read_json(&cp_path)?;
    if c.next_generation != setup.ea.generations {
        return Err(RunError::Unfinished {
            dir: dir.into(),
            why: format!(
                "{} of {} generations are done",
                c.next_generation, setup.ea.generations
            ),
        });
    }
    let mut committed = check_committed(dir, setup, spec, c)?;
    // Nothing is appended after a run's last commit: extra bytes were put there.
    for (extra, d) in [
        (committed.generations_extra, Derived::GenerationsCsv),
        (committed.history_extra, Derived::History),
    ] {
        if extra && !committed.stale.contains(&d) {
            committed.stale.push(d);
        }
    }
    let expected = committed.evaluated.as_ref().map(files::pretty_json);
    if std::fs::read(dir.join("population.json")).ok() != expected {
        committed.stale.push(Derived::Population);
    }
    let best = final_best(dir, setup)?;
    Ok((
        Finished {
            history: committed.history.clone(),
            best,
            stale: committed.stale.clone(),
            rebuilt: Vec::new(),
        },
        committed,
    ))
}

/// A run's history as far as its checkpoint committed it, checked ([`checked_history`]).
#[derive(Clone, Debug)]
pub struct CheckedHistory {
    /// Per-generation statistics of the committed generations (from the sealed history).
    pub history: Vec<GenerationStats>,
    /// Derived files found not to be what the commit implies (not used; see
    /// [`stale_note`]).
    pub stale: Vec<Derived>,
    /// Whether the run is finished.
    pub finished: bool,
}

/// The history of run `spec` in `dir` as far as it is committed, checked read-only as a
/// resume checks it: `None` if the run has not started (no `manifest.json`); for a
/// finished run what [`verify`] reads; for a run in progress its manifest and
/// configuration are checked and the committed generations read from whichever of
/// `generations.csv` and `history.bin` is intact (rows written after the last commit are
/// left out, as a resume drops them). A copy that was changed is listed in
/// [`CheckedHistory::stale`], never used; both copies changed is an error naming the file.
pub fn checked_history(
    dir: &Path,
    setup: &Setup,
    spec: &RunSpec,
) -> Result<Option<CheckedHistory>, RunError> {
    if !dir.join("manifest.json").exists() {
        return Ok(None);
    }
    if is_complete(dir, setup) {
        let f = verify(dir, setup, spec)?;
        return Ok(Some(CheckedHistory {
            history: f.history,
            stale: f
                .stale
                .into_iter()
                .filter(|&d| d != Derived::Population)
                .collect(),
            finished: true,
        }));
    }
    check_identity(setup, spec, dir, false)?;
    let cp_path = dir.join("checkpoint.json");
    if !cp_path.exists() {
        refuse_lost_checkpoint(dir)?;
        return Ok(Some(CheckedHistory {
            history: Vec::new(),
            stale: Vec::new(),
            finished: false,
        }));
    }
    let c: Checkpoint = read_json(&cp_path)?;
    let committed = check_committed(dir, setup, spec, c)?;
    Ok(Some(CheckedHistory {
        history: committed.history,
        stale: committed.stale,
        finished: false,
    }))
}

/// The message of a derived file that was read around because it is stale.
pub fn stale_note(dir: &Path, d: Derived) -> String {
    format!(
        "{} was changed after the run wrote it (it is not what checkpoint.json committed); \
         the history was read from {}",
        dir.join(d.name()).display(),
        d.source()
    )
}

/// As [`verify`], holding the run folder's lock meanwhile (so no other process writes
/// it, and a lock file left by a killed process is cleared), and rebuilding the stale
/// derived files from the commit (listed in [`Finished::rebuilt`]): how a study resumes
/// a finished run.
pub fn verify_locked(dir: &Path, setup: &Setup, spec: &RunSpec) -> Result<Finished, RunError> {
    if !dir.join("manifest.json").exists() {
        return verify(dir, setup, spec);
    }
    let _lock = FolderLock::acquire(dir)?;
    let (mut finished, committed) = verify_committed(dir, setup, spec)?;
    for &d in &finished.stale {
        rebuild(dir, d, &committed, Levels::of(setup))?;
    }
    finished.rebuilt = std::mem::take(&mut finished.stale);
    Ok(finished)
}
