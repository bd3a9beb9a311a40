//! A run folder's identity and housekeeping: `manifest.json`, the check of `config.toml`
//! against the current configuration, the names an interrupted start-up leaves, what
//! `--force` may delete, the paths and reading of best genomes, and the traces of a
//! deleted checkpoint.
//!
//! It reads and checks; the only writes are [`write_if_changed`]'s atomic replacements. It
//! never decides what a generation holds (that is `commit.rs` and `state.rs`) and never
//! deletes a file.

use std::path::{Path, PathBuf};

use evo::Genome;
use serde::{Deserialize, Serialize};
use sim::Role;

use super::history::{HISTORY, HISTORY_MAGIC, HISTORY_RECORD};
use super::{RunError, RunSpec, FORMAT};
use crate::config::{Config, Setup};
use crate::files::{self, FileError};

/// `manifest.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Run-folder format version.
    pub format: u32,
    /// atta version that made the run.
    pub atta_version: String,
    /// Behaviour.
    pub behaviour: Role,
    /// Run number.
    pub run: u64,
    /// Master seed.
    pub seed: u64,
    /// One population of a coevolution run (written only when true).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub coevolved: bool,
    /// Genome length.
    pub genome_length: usize,
    /// Gene order.
    pub genome_layout: String,
    /// Population size.
    pub population: usize,
    /// Generations.
    pub generations: usize,
}

/// Path of the best genome of generation `g` in a run folder.
pub fn best_path(dir: &Path, g: usize) -> PathBuf {
    dir.join("best").join(format!("gen-{g:04}.genome"))
}

/// The manifest of `spec` under `setup`.
pub fn manifest(setup: &Setup, spec: &RunSpec) -> Manifest {
    Manifest {
        format: FORMAT,
        atta_version: env!("CARGO_PKG_VERSION").to_string(),
        behaviour: spec.role,
        run: spec.run,
        seed: spec.seed,
        coevolved: spec.coevolved,
        genome_length: setup.layout.genome_len(),
        genome_layout: setup.layout.describe(),
        population: setup.ea.population,
        generations: setup.ea.generations,
    }
}

pub(super) fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, RunError> {
    let text = std::fs::read_to_string(path).map_err(|e| RunError::BadCheckpoint {
        path: path.into(),
        why: e.to_string(),
    })?;
    serde_json::from_str(&text).map_err(|e| RunError::BadCheckpoint {
        path: path.into(),
        why: e.to_string(),
    })
}

/// The best genome of the last generation of a finished run folder (unchecked; see
/// [`verify`]).
pub fn final_best(dir: &Path, setup: &Setup) -> Result<Genome, RunError> {
    let g = setup.ea.generations - 1;
    read_best(dir, g, setup.layout.genome_len()).map(|(genome, _)| genome)
}

/// Reads `best/gen-g.genome`: the genome and the file's bytes.
pub(super) fn read_best(dir: &Path, g: usize, len: usize) -> Result<(Genome, Vec<u8>), RunError> {
    let path = best_path(dir, g);
    let bytes = std::fs::read(&path).map_err(|e| RunError::BadCheckpoint {
        path: path.clone(),
        why: e.to_string(),
    })?;
    let genome = std::str::from_utf8(&bytes)
        .map_err(|e| e.to_string())
        .and_then(|t| Genome::parse(t, len).map_err(|e| e.to_string()))
        .map_err(|why| RunError::BadCheckpoint { path, why })?;
    Ok((genome, bytes))
}

/// Names a run folder may hold before its `manifest.json` is in place (the start-up
/// window): such a folder counts as empty.
const STARTUP_NAMES: [&str; 4] = [
    "config.toml",
    "history.bin",
    "generations.csv",
    "timing.csv",
];

/// Whether the names of a folder are only what an interrupted start-up leaves behind.
pub(super) fn only_startup_leftovers(names: &[String]) -> bool {
    names
        .iter()
        .all(|n| STARTUP_NAMES.contains(&n.as_str()) || files::is_temp_name(n))
}

/// Whether `dir` is a folder atta made (a run, a study, or the left-over of an
/// interrupted start-up of either): what `--force` may delete.
pub fn check_atta_folder(dir: &Path) -> Result<(), String> {
    let names = files::entries(dir);
    if names.is_empty() || only_startup_leftovers(&names) {
        return Ok(());
    }
    if read_json::<Manifest>(&dir.join("manifest.json")).is_ok() {
        return Ok(());
    }
    // A study folder: its manifest (`study.json`, `budget.json`) is a JSON object.
    for name in ["study.json", "budget.json", "sweep.json"] {
        if read_json::<serde_json::Map<String, serde_json::Value>>(&dir.join(name)).is_ok() {
            return Ok(());
        }
    }
    let shown: Vec<&str> = names.iter().take(3).map(String::as_str).collect();
    Err(format!(
        "no valid manifest.json, study.json, budget.json or sweep.json; it holds {}{}",
        shown.join(", "),
        if names.len() > 3 { ", …" } else { "" }
    ))
}

/// Best-genome files of generations `from` and later (written after the last commit).
pub(super) fn stray_best_files(dir: &Path, from: usize) -> Vec<PathBuf> {
    files::entries(&dir.join("best"))
        .into_iter()
        .filter(|n| {
            n.strip_prefix("gen-")
                .and_then(|r| r.strip_suffix(".genome"))
                .and_then(|g| g.parse::<usize>().ok())
                .is_some_and(|g| g >= from)
        })
        .map(|n| dir.join("best").join(n))
        .collect()
}

/// Refuses a started run folder without `checkpoint.json` that shows a generation was
/// committed (a line of `timing.csv`, written after a commit; a best genome or a row
/// beyond the first generation): its checkpoint was deleted, and starting over would
/// silently drop the committed generations. Without such traces the run was stopped
/// before its first commit and starts from generation 0.
pub(super) fn refuse_lost_checkpoint(dir: &Path) -> Result<(), RunError> {
    let lines = |name: &str| {
        std::fs::read(dir.join(name))
            .map(|b| b.iter().filter(|&&c| c == b'\n').count())
            .unwrap_or(0)
    };
    let history_records = std::fs::metadata(dir.join(HISTORY))
        .map(|m| (m.len() as usize).saturating_sub(HISTORY_MAGIC.len()) / HISTORY_RECORD)
        .unwrap_or(0);
    let trace = if lines("timing.csv") > 1 {
        Some("timing.csv has a line of a committed generation")
    } else if !stray_best_files(dir, 1).is_empty() {
        Some("best/ holds genomes of generations after the first")
    } else if lines("generations.csv") > 2 || history_records > 1 {
        Some("the history has rows of generations after the first")
    } else {
        None
    };
    match trace {
        Some(t) => Err(RunError::Damaged {
            path: dir.join("checkpoint.json"),
            why: format!("it is missing, but generations were committed: {t}"),
        }),
        None => Ok(()),
    }
}

/// Checks that the folder's manifest is this run's and its configuration this one's
/// (apart from the generation count when `extendable`).
pub(super) fn check_identity(
    setup: &Setup,
    spec: &RunSpec,
    dir: &Path,
    extendable: bool,
) -> Result<(), RunError> {
    let m: Manifest = read_json(&dir.join("manifest.json"))?;
    let found = RunSpec {
        role: m.behaviour,
        run: m.run,
        seed: m.seed,
        coevolved: m.coevolved,
    };
    if found != *spec {
        return Err(RunError::Mismatch {
            dir: dir.into(),
            why: format!(
                "it holds {} run {} with seed {}, not {} run {} with seed {}",
                found.kind_name(),
                m.run,
                m.seed,
                spec.kind_name(),
                spec.run,
                spec.seed
            ),
        });
    }
    let cpath = dir.join("config.toml");
    let found = std::fs::read_to_string(&cpath).map_err(|e| RunError::BadCheckpoint {
        path: cpath.clone(),
        why: e.to_string(),
    })?;
    let mut c = Config::from_toml(&found, &cpath.display().to_string()).map_err(|e| {
        RunError::BadCheckpoint {
            path: cpath.clone(),
            why: e.to_string(),
        }
    })?;
    if extendable {
        c.evolution.generations = setup.config.evolution.generations;
    }
    let diffs = crate::config::differences(&c, &setup.config);
    if !diffs.is_empty() {
        return Err(RunError::Mismatch {
            dir: dir.into(),
            why: format!(
                "its config.toml differs from the current configuration: {}{}",
                diffs.join("; "),
                if extendable {
                    " (a resumed run keeps its configuration; only --generations may grow)"
                } else {
                    ""
                }
            ),
        });
    }
    let expected = manifest(setup, spec);
    if !extendable && m != expected {
        return Err(RunError::Mismatch {
            dir: dir.into(),
            why: "its manifest.json does not match its configuration".into(),
        });
    }
    Ok(())
}

/// Writes `bytes` to `path` atomically unless it already holds exactly them.
pub(super) fn write_if_changed(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    if std::fs::read(path).is_ok_and(|old| old == bytes) {
        return Ok(());
    }
    files::write_atomic(path, bytes)
}
