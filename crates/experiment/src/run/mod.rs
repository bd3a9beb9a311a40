//! One evolutionary run and its folder: configuration, manifest, per-generation results,
//! checkpoints and resumption.
//!
//! Folder layout (all but `timing.csv` byte-identical between reruns with the same
//! configuration and seed, whatever the thread count and however often it was resumed):
//!
//! | file | content |
//! |---|---|
//! | `config.toml` | the full resolved configuration |
//! | `manifest.json` | format, atta version, behaviour, seed, run, genome layout |
//! | `history.bin` | the per-generation statistics, exact (append-only binary; see [`HISTORY_MAGIC`]) |
//! | `generations.csv` | `generation,best,mean,median,worst,evaluations` (append-only; derived: the readable form of `history.bin`) |
//! | `best/gen-XXXX.genome` | best genome of each generation (text, see `evo::genome`) |
//! | `population.json` | the last evaluated generation: genomes and fitnesses |
//! | `checkpoint.json` | the commit record: the last evaluated generation (`population.json`'s content; the next population is bred from it), seals of `generations.csv` and the best genomes |
//! | `timing.csv` | wall time per generation, threads, host (differs between reruns) |
//! | `.atta.lock` | while a process writes the folder: its lock, naming the holder |
//!
//! A run starts by writing `config.toml`, the headers of `history.bin`,
//! `generations.csv` and `timing.csv`, and `manifest.json` last: a folder without a
//! manifest counts as empty. Each generation then writes its files in the table's order,
//! each durably (atomic replacement or an fsynced append), and the checkpoint last: a
//! generation counts once its checkpoint is in place.
//!
//! A run killed at any moment resumes from the last checkpoint: it checks the sealed
//! files, drops what was written after the commit (rows, records, best genomes), rebuilds
//! `population.json` from the checkpoint, and rewrites the same bytes. The statistics are
//! held twice, both sealed by the one seal of `generations.csv` (`history.bin` renders to
//! it): a changed `generations.csv` (or `history.bin`) is rebuilt from the other, and the
//! rebuild is reported; damaged primary files (the best genomes, the checkpoint, both
//! copies of the history) are refused by name.
//!
//! A generation's bookkeeping does not grow with the run (rows are appended, seals
//! extended). A generation's files are written on another thread while the next
//! generation is evaluated (they do not influence it), so this serial work stays off the
//! critical path; runs advanced in lockstep write their files in parallel.
//!
//! The module is split by concern, and everything public is re-exported here:
//!
//! | file | concern |
//! |---|---|
//! | `folder.rs` | the folder's identity: manifest, `config.toml` check, start-up leftovers, what `--force` may delete, best-genome paths |
//! | `history.rs` | the two forms of the statistics: `generations.csv` rows and `history.bin` records |
//! | `commit.rs` | the checkpoint: what it seals, checking a folder against it, breeding from it, rebuilding derived files |
//! | `verify.rs` | read-only checked reads of a run (how studies read their runs) |
//! | `state.rs` | [`RunState`], a run advanced a generation at a time, and the [`GenerationFiles`] it hands out |
//! | `evolve.rs` | [`evolve`], one run's loop, and the writer that overlaps file work with evaluation |
//! | `lockstep.rs` | [`evolve_lockstep`], several runs of one seed evaluated as one batch per step |
//! | `coevolve.rs` | [`coevolve`], the two populations of a coevolution run, evaluated as pairs |
//!
//! This module never decides a fitness (the evaluator does) and never writes outside a
//! run folder; a run's files depend only on its configuration and seed.

mod coevolve;
mod commit;
mod evolve;
mod folder;
mod history;
mod lockstep;
mod state;
#[cfg(test)]
mod tests;
mod verify;

use std::path::PathBuf;

use evo::GenerationStats;
use evo::Genome;
use sim::Role;

use crate::files::{FileError, FolderError};

pub use coevolve::{coevolve, coevolved_specs};
pub use commit::{rebuilt_note, Checkpoint, Derived, Individual, PopulationFile};
pub use evolve::evolve;
pub use folder::{best_path, check_atta_folder, final_best, manifest, Manifest};
pub use history::{
    generations_csv, generations_row, history_bin, history_record, parse_history, read_generations,
    Levels, GENERATIONS_HEADER, GENERATIONS_HEADER_LEVEL, HISTORY, HISTORY_MAGIC, HISTORY_RECORD,
};
pub use lockstep::evolve_lockstep;
pub use state::{GenerationFiles, RunState};
pub use verify::{
    checked_history, is_complete, stale_note, verify, verify_locked, CheckedHistory, Finished,
};

/// Version of the run-folder format.
pub const FORMAT: u32 = 2;

/// What identifies a run: behaviour, run number (1-based), master seed, and whether it is
/// one population of a coevolution run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RunSpec {
    /// Behaviour evolved.
    pub role: Role,
    /// Run number within the study (1-based).
    pub run: u64,
    /// Master seed.
    pub seed: u64,
    /// The dropper or collector population of a coevolution run ([`crate::coevolution`]):
    /// its own random streams, folder and manifest entry.
    pub coevolved: bool,
}

impl RunSpec {
    /// Run `run` of `role` under master seed `seed`, evolved alone.
    pub fn new(role: Role, run: u64, seed: u64) -> RunSpec {
        RunSpec {
            role,
            run,
            seed,
            coevolved: false,
        }
    }

    /// The population of `role` (dropper or collector) of coevolution run `run`.
    pub fn coevolved(role: Role, run: u64, seed: u64) -> RunSpec {
        RunSpec {
            coevolved: true,
            ..RunSpec::new(role, run, seed)
        }
    }

    /// The index of the run's random streams: the role's index
    /// ([`crate::behaviour::role_index`]), plus 3 for a coevolved population.
    pub fn stream(&self) -> u64 {
        crate::behaviour::role_index(self.role) + if self.coevolved { 3 } else { 0 }
    }

    /// What the run evolves, as folders and genome headers name it: `dropper`, or
    /// `coevolved-dropper` for a coevolved population.
    pub fn kind_name(&self) -> String {
        if self.coevolved {
            format!("coevolved-{}", self.role.name())
        } else {
            self.role.name().to_string()
        }
    }
}

/// How to treat an existing output folder.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Existing {
    /// Refuse a non-empty folder.
    #[default]
    Refuse,
    /// Continue from its checkpoint (or start if it is empty).
    Resume,
    /// Delete it and start over.
    Overwrite,
}

/// Errors of a run.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// File-system problem.
    #[error(transparent)]
    File(#[from] FileError),
    /// The folder is locked by another process, or `--force` met a foreign folder.
    #[error(transparent)]
    Folder(#[from] FolderError),
    /// `--resume` on a folder that holds files but no run.
    #[error(
        "cannot resume {dir}: it is not an atta run folder (no manifest.json; it holds {found})"
    )]
    NotARun {
        /// The folder.
        dir: PathBuf,
        /// Some of the names it holds.
        found: String,
    },
    /// A file the checkpoint committed is not what was committed.
    #[error("{path} was changed after the run wrote it: {what}; restore it or delete the run folder to redo the run")]
    Changed {
        /// The file (or folder of best genomes).
        path: PathBuf,
        /// What differs.
        what: String,
    },
    /// A primary file (one that nothing else rebuilds) is missing or unreadable.
    #[error("{path} is damaged ({why}); it cannot be rebuilt: restore it from a copy or delete the run folder to redo the run")]
    Damaged {
        /// The file.
        path: PathBuf,
        /// Why it cannot be read.
        why: String,
    },
    /// A study needs a finished run that is not.
    #[error("run folder {dir} is not a finished run: {why}")]
    Unfinished {
        /// The folder.
        dir: PathBuf,
        /// Why.
        why: String,
    },
    /// The folder is not empty and neither resume nor overwrite was asked for.
    #[error("output folder {0} exists and is not empty; pass --resume to continue it or --force to overwrite it")]
    NotEmpty(PathBuf),
    /// The folder holds a different run.
    #[error("cannot resume {dir}: {why}")]
    Mismatch {
        /// The folder.
        dir: PathBuf,
        /// What differs.
        why: String,
    },
    /// A checkpoint or manifest could not be read.
    #[error("cannot read {path}: {why}")]
    BadCheckpoint {
        /// The file.
        path: PathBuf,
        /// Why.
        why: String,
    },
    /// Evaluation failed (remote workers).
    #[error(transparent)]
    Eval(#[from] evo::EvalError),
    /// An evaluator returned the wrong number of fitnesses.
    #[error("evaluation returned {found} fitnesses for {expected} tasks")]
    FitnessCount {
        /// Tasks given.
        expected: usize,
        /// Fitnesses returned.
        found: usize,
    },
    /// Runs of different master seeds cannot share an evaluator in lockstep.
    #[error("runs evolved in lockstep must share their master seed: {first} vs {other}")]
    MixedLockstep {
        /// The first run's behaviour and seed.
        first: String,
        /// The first that differs.
        other: String,
    },
}

/// Outcome of a finished run.
#[derive(Clone, Debug)]
pub struct RunResult {
    /// Per-generation statistics.
    pub history: Vec<GenerationStats>,
    /// Best genome of the last generation.
    pub best: Genome,
    /// Generations actually evaluated by this call (0 if it was already complete).
    pub evaluated_now: usize,
}

/// Progress reports from a run.
pub trait Progress {
    /// Called once before the first generation evaluated by this call.
    fn start(&mut self, _first: usize, _total: usize) {}
    /// Called after each generation.
    fn generation(&mut self, _stats: &GenerationStats) {}
    /// Called after each generation of run `spec` (runs in lockstep); by default
    /// [`Progress::generation`].
    fn run_generation(&mut self, _spec: &RunSpec, stats: &GenerationStats) {
        self.generation(stats);
    }
    /// Something the user should hear of (e.g. a derived file rebuilt on resume).
    fn note(&mut self, _msg: &str) {}
}

impl Progress for () {}
