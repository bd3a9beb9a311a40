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
//! `generations.csv` and `timing.csv`, and `manifest.json` last: a folder without a manifest counts as empty.
//! Each generation then writes its files in the table's order, each durably (atomic
//! replacement or an fsynced append), and the checkpoint last: a generation counts once
//! its checkpoint is in place. A run killed at any moment resumes from the last
//! checkpoint: it checks the sealed files, drops what was written after the commit
//! (rows, records, best genomes), rebuilds `population.json` from the checkpoint, and
//! rewrites the same bytes. The statistics are held twice, both sealed by the one seal of
//! `generations.csv` (`history.bin` renders to it): a changed `generations.csv` (or
//! `history.bin`) is rebuilt from the other, and the rebuild is reported; damaged primary
//! files (the best genomes, the checkpoint, both copies of the history) are refused by
//! name. A generation's bookkeeping does not grow with the run (rows are appended,
//! seals extended). A generation's files are written on another thread while the next
//! generation is evaluated (they do not influence it), so this serial work stays off the
//! critical path; runs advanced in lockstep write their files in parallel.

use std::path::{Path, PathBuf};
use std::time::Instant;

use evo::seed::{self, Purpose};
use evo::{ea, EvalKey, Evaluator, GenerationStats, Genome, Task};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sim::Role;

use crate::behaviour::role_index;
use crate::config::{Config, Setup};
use crate::files::{self, FileError, FolderError, FolderLock, Seal};

/// Version of the run-folder format.
pub const FORMAT: u32 = 2;

/// What identifies a run: behaviour, run number (1-based) and master seed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RunSpec {
    /// Behaviour evolved.
    pub role: Role,
    /// Run number within the study (1-based).
    pub run: u64,
    /// Master seed.
    pub seed: u64,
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
    /// Genome length.
    pub genome_length: usize,
    /// Gene order.
    pub genome_layout: String,
    /// Population size.
    pub population: usize,
    /// Generations.
    pub generations: usize,
}

/// `checkpoint.json`: the commit record of a run. A generation counts as done once its
/// checkpoint is in place; the checkpoint holds the last evaluated generation (what
/// `population.json` must hold, and what the next population is bred from, with the
/// generation's own random stream) and seals (length and hash) of the append-only
/// `generations.csv` and of the best genome files, so a resume checks the files it trusts
/// and drops what was written after the commit. Its size does not grow with the number
/// of generations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Checkpoint {
    /// Run-folder format version.
    pub format: u32,
    /// The generation evaluated next (= generations done).
    pub next_generation: usize,
    /// Generation `next_generation - 1` as evaluated (the content of `population.json`).
    pub evaluated: PopulationFile,
    /// `generations.csv` up to the row of generation `next_generation - 1`.
    pub generations_csv: Seal,
    /// `best/gen-0000.genome` … `best/gen-(next_generation - 1).genome`, one after another.
    pub best_genomes: Seal,
    /// The optimiser's state that sampled generation `next_generation - 1` (`cmaes`,
    /// `openai-es`; absent for `ga` and `mu-plus-lambda`): sealed by the checkpoint like
    /// the rest of the commit; the next population is sampled from it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optimiser: Option<evo::OptimiserState>,
    /// The seal of this record itself ([`Checkpoint::own_seal`]), so that a changed value
    /// (a fitness, a gene, a seal) is refused. Checkpoints of older atta versions lack it
    /// and are trusted as they are.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seal: Option<Seal>,
}

impl Checkpoint {
    /// The seal of the record's other fields: `population.json`'s content (the evaluated
    /// generation as pretty JSON), then one line `format next_generation` and the two seals,
    /// then the optimiser's state as pretty JSON when there is one.
    pub fn own_seal(&self, population_json: &[u8]) -> Seal {
        let mut seal = Seal::of(population_json);
        seal.extend(
            format!(
                "{} {} {} {:016x} {} {:016x}\n",
                self.format,
                self.next_generation,
                self.generations_csv.bytes,
                self.generations_csv.fnv1a,
                self.best_genomes.bytes,
                self.best_genomes.fnv1a
            )
            .as_bytes(),
        );
        // The optimiser's state, when there is one (so checkpoints without it keep
        // their seal).
        if let Some(o) = &self.optimiser {
            seal.extend(&files::pretty_json(o));
        }
        seal
    }
}

/// `population.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PopulationFile {
    /// Generation.
    pub generation: usize,
    /// Individuals in index order.
    pub individuals: Vec<Individual>,
}

/// One evaluated individual.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Individual {
    /// Fitness.
    pub fitness: f64,
    /// Genome.
    pub genome: Genome,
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
        genome_length: setup.layout.genome_len(),
        genome_layout: setup.layout.describe(),
        population: setup.ea.population,
        generations: setup.ea.generations,
    }
}

fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, RunError> {
    let text = std::fs::read_to_string(path).map_err(|e| RunError::BadCheckpoint {
        path: path.into(),
        why: e.to_string(),
    })?;
    serde_json::from_str(&text).map_err(|e| RunError::BadCheckpoint {
        path: path.into(),
        why: e.to_string(),
    })
}

/// Header of `generations.csv` at the kinematic level.
pub const GENERATIONS_HEADER: &str = "generation,best,mean,median,worst,evaluations\n";

/// Header of `generations.csv` of a run with the dynamic level in it
/// (`model.fidelity = "dynamic"`, with or without `evolution.fidelity_switch`): the
/// kinematic header and the level each generation was evaluated at.
pub const GENERATIONS_HEADER_LEVEL: &str = "generation,best,mean,median,worst,evaluations,level\n";

/// The levels of a run's generations, as `generations.csv` records them: a run wholly at
/// the kinematic level has no `level` column (its files are those of a kinematic run),
/// any other run a `level` column naming each generation's level ([`Setup::level_at`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Levels {
    /// Whether `generations.csv` has the `level` column.
    column: bool,
    /// `evolution.fidelity_switch`.
    switch: Option<usize>,
}

impl Levels {
    /// The levels of `setup`'s runs.
    pub fn of(setup: &Setup) -> Self {
        Levels {
            column: setup.config.model.fidelity != crate::level::Fidelity::Kinematic,
            switch: setup.config.evolution.fidelity_switch,
        }
    }

    /// A run wholly at the kinematic level (no `level` column).
    pub fn kinematic() -> Self {
        Levels {
            column: false,
            switch: None,
        }
    }

    /// The header of `generations.csv`.
    pub fn header(self) -> &'static str {
        if self.column {
            GENERATIONS_HEADER_LEVEL
        } else {
            GENERATIONS_HEADER
        }
    }

    /// The level generation `generation` is evaluated at (without a column: kinematic).
    pub fn at(self, generation: usize) -> crate::level::Fidelity {
        match self.switch {
            _ if !self.column => crate::level::Fidelity::Kinematic,
            Some(g) if generation < g => crate::level::Fidelity::Kinematic,
            _ => crate::level::Fidelity::Dynamic,
        }
    }
}

/// The `generations.csv` row of one generation.
pub fn generations_row(h: &GenerationStats, levels: Levels) -> String {
    let level = if levels.column {
        format!(",{}", levels.at(h.generation))
    } else {
        String::new()
    };
    format!(
        "{},{},{},{},{},{}{level}\n",
        h.generation, h.best, h.mean, h.median, h.worst, h.evaluations
    )
}

/// `generations.csv` for a history.
pub fn generations_csv(history: &[GenerationStats], levels: Levels) -> String {
    let mut s = String::from(levels.header());
    for h in history {
        s.push_str(&generations_row(h, levels));
    }
    s
}

/// File name of a run's binary history.
pub const HISTORY: &str = "history.bin";

/// First bytes of `history.bin`. Then one record of [`HISTORY_RECORD`] bytes per
/// generation, little-endian: generation (u64), best, mean, median, worst (f64 bits),
/// evaluations (u64). `generations.csv` is this history rendered as text
/// ([`generations_csv`]), so the checkpoint's one seal of `generations.csv` covers both.
pub const HISTORY_MAGIC: &[u8; 16] = b"atta history v1\n";

/// Bytes of one generation's record in `history.bin`.
pub const HISTORY_RECORD: usize = 48;

/// The `history.bin` record of one generation.
pub fn history_record(h: &GenerationStats) -> [u8; HISTORY_RECORD] {
    let mut r = [0u8; HISTORY_RECORD];
    let words = [
        h.generation as u64,
        h.best.to_bits(),
        h.mean.to_bits(),
        h.median.to_bits(),
        h.worst.to_bits(),
        h.evaluations as u64,
    ];
    for (chunk, w) in r.chunks_exact_mut(8).zip(words) {
        chunk.copy_from_slice(&w.to_le_bytes());
    }
    r
}

/// `history.bin` for a history.
pub fn history_bin(history: &[GenerationStats]) -> Vec<u8> {
    let mut out = HISTORY_MAGIC.to_vec();
    for h in history {
        out.extend_from_slice(&history_record(h));
    }
    out
}

/// The first `n` records of `history.bin` bytes (`None` if the magic is wrong, there are
/// fewer, or a record is not generation `g` at position `g`). Bytes after them are
/// ignored (written after the commit).
pub fn parse_history(bytes: &[u8], n: usize) -> Option<Vec<GenerationStats>> {
    let body = bytes.strip_prefix(HISTORY_MAGIC.as_slice())?;
    if body.len() / HISTORY_RECORD < n {
        return None;
    }
    let word =
        |r: &[u8], i: usize| u64::from_le_bytes(r[8 * i..8 * i + 8].try_into().expect("8 bytes"));
    let out: Vec<GenerationStats> = body
        .chunks_exact(HISTORY_RECORD)
        .take(n)
        .map(|r| GenerationStats {
            generation: word(r, 0) as usize,
            best: f64::from_bits(word(r, 1)),
            mean: f64::from_bits(word(r, 2)),
            median: f64::from_bits(word(r, 3)),
            worst: f64::from_bits(word(r, 4)),
            evaluations: word(r, 5) as usize,
        })
        .collect();
    out.iter()
        .enumerate()
        .all(|(g, h)| h.generation == g)
        .then_some(out)
}

fn parse_generations(path: &Path, bytes: &[u8]) -> Result<Vec<GenerationStats>, RunError> {
    let bad = |why: String| RunError::BadCheckpoint {
        path: path.to_path_buf(),
        why,
    };
    let mut r = csv::Reader::from_reader(bytes);
    let mut out = Vec::new();
    for rec in r.deserialize() {
        out.push(rec.map_err(|e: csv::Error| bad(e.to_string()))?);
    }
    Ok(out)
}

/// Reads a run folder's `generations.csv` as it is (unchecked; for progress displays —
/// results come from [`verify`]).
pub fn read_generations(dir: &Path) -> Result<Vec<GenerationStats>, RunError> {
    let path = dir.join("generations.csv");
    let bytes = std::fs::read(&path).map_err(|e| RunError::BadCheckpoint {
        path: path.clone(),
        why: e.to_string(),
    })?;
    parse_generations(&path, &bytes)
}

/// The best genome of the last generation of a finished run folder (unchecked; see
/// [`verify`]).
pub fn final_best(dir: &Path, setup: &Setup) -> Result<Genome, RunError> {
    let g = setup.ea.generations - 1;
    read_best(dir, g, setup.layout.genome_len()).map(|(genome, _)| genome)
}

/// Reads `best/gen-g.genome`: the genome and the file's bytes.
fn read_best(dir: &Path, g: usize, len: usize) -> Result<(Genome, Vec<u8>), RunError> {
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

/// Whether the run folder holds a finished run of `setup` (by its checkpoint alone; see
/// [`verify`] for a checked read).
pub fn is_complete(dir: &Path, setup: &Setup) -> bool {
    read_json::<Checkpoint>(&dir.join("checkpoint.json"))
        .map(|c| c.next_generation >= setup.ea.generations)
        .unwrap_or(false)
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
fn only_startup_leftovers(names: &[String]) -> bool {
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

/// What a checkpoint commits, checked against the folder.
struct Committed {
    next_generation: usize,
    population: Vec<Genome>,
    /// The optimiser's state that sampled `population`.
    optimiser: Option<evo::OptimiserState>,
    /// `None` before the first generation.
    evaluated: Option<PopulationFile>,
    history: Vec<GenerationStats>,
    generations_seal: Seal,
    best_seal: Seal,
    /// Bytes of `generations.csv` beyond the sealed length (written after the commit).
    generations_extra: bool,
    /// Bytes of `history.bin` beyond the committed records.
    history_extra: bool,
    /// Derived files that are not what the commit implies (rebuilt on resume).
    stale: Vec<Derived>,
}

/// A file of a run folder that is rebuilt from the commit when it is not what the commit
/// implies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Derived {
    /// `generations.csv` (from `history.bin`).
    GenerationsCsv,
    /// `history.bin` (from `generations.csv`; missing in folders of older atta versions).
    History,
    /// `population.json` (from `checkpoint.json`).
    Population,
}

impl Derived {
    /// The file's name in the run folder.
    pub fn name(self) -> &'static str {
        match self {
            Derived::GenerationsCsv => "generations.csv",
            Derived::History => HISTORY,
            Derived::Population => "population.json",
        }
    }

    /// What it is rebuilt from.
    pub fn source(self) -> &'static str {
        match self {
            Derived::GenerationsCsv => "history.bin, which the checkpoint seals",
            Derived::History => "generations.csv, which the checkpoint seals",
            Derived::Population => "checkpoint.json",
        }
    }
}

/// The message of a rebuilt file.
pub fn rebuilt_note(dir: &Path, d: Derived) -> String {
    format!(
        "rebuilt {} from {}: it was missing or changed after the run wrote it",
        dir.join(d.name()).display(),
        d.source()
    )
}

/// Checks the folder against checkpoint `c` (read-only): the sealed history
/// (`generations.csv` and `history.bin`, at least one of them intact; the other is
/// marked stale) and every committed best genome.
fn check_committed(
    dir: &Path,
    setup: &Setup,
    spec: &RunSpec,
    c: Checkpoint,
) -> Result<Committed, RunError> {
    let cp_path = dir.join("checkpoint.json");
    let len = setup.layout.genome_len();
    if c.format != FORMAT
        || c.next_generation == 0
        || c.evaluated.generation + 1 != c.next_generation
        || c.evaluated.individuals.len() != setup.ea.population
        || c.evaluated
            .individuals
            .iter()
            .any(|i| i.genome.len() != len)
    {
        return Err(RunError::BadCheckpoint {
            path: cp_path,
            why: "inconsistent with the configuration".into(),
        });
    }
    if let Some(seal) = c.seal {
        if c.own_seal(&files::pretty_json(&c.evaluated)) != seal {
            return Err(RunError::Damaged {
                path: cp_path,
                why: "its content is not what its seal says was written (a value was changed)"
                    .into(),
            });
        }
    }
    if let Err(e) = evo::optimiser::check_state(&setup.ea, len, c.optimiser.as_ref()) {
        return Err(RunError::BadCheckpoint {
            path: cp_path,
            why: e.to_string(),
        });
    }
    let n = c.next_generation;
    let changed = |path: PathBuf, what: String| RunError::Changed { path, what };
    let gpath = dir.join("generations.csv");
    let hpath = dir.join(HISTORY);
    let sealed = c.generations_csv.bytes as usize;
    // generations.csv: the sealed prefix, one row per generation, in the exact text.
    let csv_bytes = std::fs::read(&gpath).unwrap_or_default();
    let csv_sealed =
        csv_bytes.len() >= sealed && Seal::of(&csv_bytes[..sealed]) == c.generations_csv;
    let from_csv = if csv_sealed {
        let history = parse_generations(&gpath, &csv_bytes[..sealed])?;
        if history.len() != n
            || history.iter().enumerate().any(|(g, h)| h.generation != g)
            || generations_csv(&history, Levels::of(setup)).as_bytes() != &csv_bytes[..sealed]
        {
            return Err(RunError::BadCheckpoint {
                path: cp_path,
                why: "its generations.csv seal does not cover one row per generation".into(),
            });
        }
        Some(history)
    } else {
        None
    };
    // history.bin: n records that render to the sealed generations.csv.
    let bin_bytes = std::fs::read(&hpath).unwrap_or_default();
    let from_bin = parse_history(&bin_bytes, n).filter(|h| {
        Seal::of(generations_csv(h, Levels::of(setup)).as_bytes()) == c.generations_csv
    });
    let bin_len = HISTORY_MAGIC.len() + n * HISTORY_RECORD;
    let mut stale = Vec::new();
    let (history, generations_extra, history_extra) = match (from_csv, from_bin) {
        (Some(h), Some(_)) => (h, csv_bytes.len() > sealed, bin_bytes.len() > bin_len),
        (Some(h), None) => {
            stale.push(Derived::History);
            (h, csv_bytes.len() > sealed, false)
        }
        (None, Some(h)) => {
            stale.push(Derived::GenerationsCsv);
            (h, false, bin_bytes.len() > bin_len)
        }
        (None, None) => {
            return Err(changed(
                gpath,
                format!(
                    "it does not start with the {n} rows checkpoint.json committed, and {HISTORY} \
                     (the copy it is rebuilt from) is missing or changed too"
                ),
            ))
        }
    };
    let mut best = Seal::default();
    for g in 0..n {
        let (_, b) = read_best(dir, g, len).map_err(|e| match e {
            RunError::BadCheckpoint { path, why } => RunError::Damaged { path, why },
            e => e,
        })?;
        best.extend(&b);
    }
    if best != c.best_genomes {
        // The last one can be told apart: the checkpoint holds its generation (not its
        // re-evaluated champion: with `evolution.reevaluate` every file is suspect).
        let last = best_path(dir, n - 1);
        let expected = best_genome_text(setup, spec, &c.evaluated);
        let reevaluated = setup.ea.reevaluate > 0;
        if !reevaluated && std::fs::read(&last).ok().as_deref() != Some(expected.as_bytes()) {
            return Err(changed(
                last,
                "it is not the best genome of its generation as checkpoint.json committed it"
                    .into(),
            ));
        }
        return Err(changed(
            dir.join("best"),
            format!(
                "one of gen-0000.genome … gen-{:04}.genome is not the file checkpoint.json committed",
                if reevaluated { n - 1 } else { n.saturating_sub(2) }
            ),
        ));
    }
    let genomes: Vec<Genome> = c
        .evaluated
        .individuals
        .iter()
        .map(|i| i.genome.clone())
        .collect();
    let fitness: Vec<f64> = c.evaluated.individuals.iter().map(|i| i.fitness).collect();
    let (population, optimiser) = breed(
        setup,
        spec,
        c.evaluated.generation,
        c.optimiser.as_ref(),
        &genomes,
        &fitness,
    );
    Ok(Committed {
        next_generation: n,
        population,
        optimiser,
        evaluated: Some(c.evaluated),
        history,
        generations_seal: c.generations_csv,
        best_seal: c.best_genomes,
        generations_extra,
        history_extra,
        stale,
    })
}

/// The text of `best/gen-XXXX.genome` of `generation` (its best individual, with the
/// header naming it).
fn best_text(
    setup: &Setup,
    spec: &RunSpec,
    generation: usize,
    population: &[Genome],
    fitness: &[f64],
) -> String {
    let best = ea::ranking(fitness)[0];
    let header = format!(
        "atta genome\n{} run {}, seed {}, generation {generation}, individual {best}, fitness {}\n{}",
        spec.role,
        spec.run,
        spec.seed,
        fitness[best],
        setup.genome_layout()
    );
    population[best].to_text(&header)
}

/// [`best_text`] of an evaluated generation as a checkpoint holds it.
fn best_genome_text(setup: &Setup, spec: &RunSpec, p: &PopulationFile) -> String {
    let genomes: Vec<Genome> = p.individuals.iter().map(|i| i.genome.clone()).collect();
    let fitness: Vec<f64> = p.individuals.iter().map(|i| i.fitness).collect();
    best_text(setup, spec, p.generation, &genomes, &fitness)
}

/// The population of generation `generation + 1` and the optimiser's state that sampled
/// it, bred from generation `generation` (its genomes and fitnesses, and the state that
/// sampled it, checked by the caller) with that step's own random stream.
fn breed(
    setup: &Setup,
    spec: &RunSpec,
    generation: usize,
    state: Option<&evo::OptimiserState>,
    population: &[Genome],
    fitness: &[f64],
) -> (Vec<Genome>, Option<evo::OptimiserState>) {
    let mut rng = seed::rng(
        spec.seed,
        Purpose::Breed,
        &[role_index(spec.role), spec.run, generation as u64 + 1],
    );
    evo::optimiser::next(&setup.ea, state, population, fitness, &mut rng)
        .expect("the optimiser state was checked when the run was opened")
}

/// The start of a run (nothing committed yet).
fn fresh(setup: &Setup, spec: &RunSpec) -> Committed {
    let r = role_index(spec.role);
    let mut rng = seed::rng(spec.seed, Purpose::Init, &[r, spec.run]);
    let (population, optimiser) =
        evo::optimiser::initial(&setup.ea, setup.layout.genome_len(), &mut rng);
    Committed {
        next_generation: 0,
        population,
        optimiser,
        evaluated: None,
        history: Vec::new(),
        generations_seal: Seal::of(Levels::of(setup).header().as_bytes()),
        best_seal: Seal::default(),
        generations_extra: false,
        history_extra: false,
        stale: Vec::new(),
    }
}

/// Best-genome files of generations `from` and later (written after the last commit).
fn stray_best_files(dir: &Path, from: usize) -> Vec<PathBuf> {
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
fn refuse_lost_checkpoint(dir: &Path) -> Result<(), RunError> {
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
fn check_identity(
    setup: &Setup,
    spec: &RunSpec,
    dir: &Path,
    extendable: bool,
) -> Result<(), RunError> {
    let m: Manifest = read_json(&dir.join("manifest.json"))?;
    if (m.behaviour, m.run, m.seed) != (spec.role, spec.run, spec.seed) {
        return Err(RunError::Mismatch {
            dir: dir.into(),
            why: format!(
                "it holds {} run {} with seed {}, not {} run {} with seed {}",
                m.behaviour, m.run, m.seed, spec.role, spec.run, spec.seed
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

fn verify_committed(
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

/// Rewrites the derived file `d` of run folder `dir` from the commit.
fn rebuild(dir: &Path, d: Derived, c: &Committed, levels: Levels) -> Result<(), FileError> {
    let bytes = match d {
        Derived::GenerationsCsv => generations_csv(&c.history, levels).into_bytes(),
        Derived::History => history_bin(&c.history),
        Derived::Population => match &c.evaluated {
            Some(p) => files::pretty_json(p),
            None => return files::remove_file(&dir.join(d.name())),
        },
    };
    files::write_atomic(&dir.join(d.name()), &bytes)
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

/// A run in progress, advanced one generation at a time: [`RunState::tasks`] gives the
/// next generation's evaluations, [`RunState::absorb`] takes their fitnesses, breeds the
/// next generation and returns the generation's [`GenerationFiles`] to write. [`evolve`]
/// is this loop (writing each generation's files while the next one is evaluated); a
/// caller may also advance several runs in lockstep ([`evolve_lockstep`]) and evaluate
/// their generations as one batch — each run's files are the same either way.
///
/// The state holds the folder's lock ([`FolderLock`]) until it is finished or dropped.
pub struct RunState<'a> {
    setup: &'a Setup,
    spec: RunSpec,
    dir: PathBuf,
    first: usize,
    generation: usize,
    population: Vec<Genome>,
    /// The optimiser's state that sampled `population`.
    optimiser: Option<evo::OptimiserState>,
    /// With `evolution.reevaluate`: the generation's fitnesses, its candidates (the best
    /// individuals, best first) and when its evaluation began, while their fresh trials
    /// are evaluated.
    reevaluating: Option<(Vec<f64>, Vec<usize>, Instant)>,
    history: Vec<GenerationStats>,
    generations_seal: Seal,
    best_seal: Seal,
    timing: PathBuf,
    host: String,
    rebuilt: Vec<Derived>,
    _lock: FolderLock,
}

impl<'a> RunState<'a> {
    /// Opens (or, with [`Existing::Resume`], resumes) the run `spec` in folder `dir`:
    /// locks the folder, checks it, and either starts the run (writes `config.toml`,
    /// `generations.csv` with its header, the header of `timing.csv`, and `manifest.json`
    /// last: a folder without a manifest counts as empty) or resumes it from its checkpoint
    /// after checking what the checkpoint committed (and dropping what was written after
    /// it, rebuilding `population.json` from it).
    pub fn open(
        setup: &'a Setup,
        spec: &RunSpec,
        dir: &Path,
        existing: Existing,
    ) -> Result<Self, RunError> {
        if existing == Existing::Overwrite {
            files::replace_folder(dir, check_atta_folder)?;
        }
        let lock = FolderLock::acquire(dir)?;
        let names = files::entries(dir);
        let started = dir.join("manifest.json").is_file();
        if !started && !names.is_empty() {
            if !only_startup_leftovers(&names) {
                return Err(match existing {
                    Existing::Resume => RunError::NotARun {
                        dir: dir.into(),
                        found: names.into_iter().take(3).collect::<Vec<_>>().join(", "),
                    },
                    _ => RunError::NotEmpty(dir.into()),
                });
            }
            // An interrupted start-up: the folder counts as empty.
            for n in &names {
                files::remove_file(&dir.join(n))?;
            }
        }
        let committed = if started {
            match existing {
                Existing::Resume => {
                    check_identity(setup, spec, dir, true)?;
                    files::remove_temp_files(dir)?;
                    let cp_path = dir.join("checkpoint.json");
                    if cp_path.exists() {
                        let c = check_committed(dir, setup, spec, read_json(&cp_path)?)?;
                        if c.next_generation > setup.ea.generations {
                            return Err(RunError::Mismatch {
                                dir: dir.into(),
                                why: format!(
                                    "it already has {} generations, more than the {} asked for",
                                    c.next_generation, setup.ea.generations
                                ),
                            });
                        }
                        c
                    } else {
                        refuse_lost_checkpoint(dir)?;
                        fresh(setup, spec)
                    }
                }
                _ => return Err(RunError::NotEmpty(dir.into())),
            }
        } else {
            fresh(setup, spec)
        };

        let config_text = setup.config.to_toml();
        let man = files::pretty_json(&manifest(setup, spec));
        write_if_changed(&dir.join("config.toml"), config_text.as_bytes())?;
        // Drop what was written after the last commit; rebuild what the commit holds.
        let gpath = dir.join("generations.csv");
        let hpath = dir.join(HISTORY);
        let mut rebuilt = Vec::new();
        if committed.evaluated.is_none() {
            write_if_changed(&hpath, HISTORY_MAGIC)?;
            write_if_changed(&gpath, Levels::of(setup).header().as_bytes())?;
        } else {
            for &d in &committed.stale {
                rebuild(dir, d, &committed, Levels::of(setup))?;
                rebuilt.push(d);
            }
            if committed.history_extra {
                let n = committed.next_generation;
                files::truncate(&hpath, (HISTORY_MAGIC.len() + n * HISTORY_RECORD) as u64)?;
            }
            if committed.generations_extra {
                files::truncate(&gpath, committed.generations_seal.bytes)?;
            }
        }
        for stray in stray_best_files(dir, committed.next_generation) {
            files::remove_file(&stray)?;
        }
        let ppath = dir.join("population.json");
        match &committed.evaluated {
            Some(p) => write_if_changed(&ppath, &files::pretty_json(p))?,
            None => files::remove_file(&ppath)?,
        }
        let timing = dir.join("timing.csv");
        if !timing.exists() {
            files::append(&timing, b"generation,wall_s,evaluations,threads,host\n")?;
        }
        write_if_changed(&dir.join("manifest.json"), &man)?;
        Ok(RunState {
            setup,
            spec: *spec,
            dir: dir.to_path_buf(),
            first: committed.next_generation,
            generation: committed.next_generation,
            population: committed.population,
            optimiser: committed.optimiser,
            reevaluating: None,
            history: committed.history,
            generations_seal: committed.generations_seal,
            best_seal: committed.best_seal,
            timing,
            host: files::host_name(),
            rebuilt,
            _lock: lock,
        })
    }

    /// The derived files opening the run rebuilt from its commit (see [`rebuilt_note`]).
    pub fn rebuilt(&self) -> &[Derived] {
        &self.rebuilt
    }

    /// The run folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The run.
    pub fn spec(&self) -> &RunSpec {
        &self.spec
    }

    /// The generation evaluated next (= generations done).
    pub fn generation(&self) -> usize {
        self.generation
    }

    /// The generation this state was opened at.
    pub fn first_generation(&self) -> usize {
        self.first
    }

    /// Whether every configured generation is done.
    pub fn is_done(&self) -> bool {
        self.generation >= self.setup.ea.generations
    }

    /// The evaluations of the next generation, in individual order (empty when done);
    /// with `evolution.reevaluate = K`, after [`RunState::absorb`] took the generation's
    /// fitnesses, its candidates' fresh trials (candidate by candidate, trials 1..=K).
    pub fn tasks(&self) -> Vec<Task<'_>> {
        if self.is_done() {
            return Vec::new();
        }
        if let Some((_, candidates, _)) = &self.reevaluating {
            let k = self.setup.ea.reevaluate as u64;
            return candidates
                .iter()
                .flat_map(|&i| {
                    (1..=k).map(move |trial| Task {
                        genome: &self.population[i],
                        key: EvalKey {
                            run: self.spec.run,
                            generation: self.generation as u64,
                            individual: i as u64,
                            trial,
                        },
                    })
                })
                .collect();
        }
        self.population
            .iter()
            .enumerate()
            .map(|(i, g)| Task {
                genome: g,
                key: EvalKey {
                    run: self.spec.run,
                    generation: self.generation as u64,
                    individual: i as u64,
                    trial: 0,
                },
            })
            .collect()
    }

    /// Takes the fitnesses of the tasks [`RunState::tasks`] gave (in its order). For a
    /// generation's evaluations: breeds the next generation (the state moves on to it)
    /// and returns that generation's files, to be written with
    /// [`GenerationFiles::write`] — possibly while the next generation is being
    /// evaluated; with `evolution.reevaluate = K` it returns `None` instead and
    /// [`RunState::tasks`] then gives the fresh trials of the generation's best
    /// `reevaluate_top` candidates, whose fitnesses complete the generation (its champion,
    /// the best genome written, is the candidate with the best mean over the K trials,
    /// ties by the generation's ranking). `started` (when the generation's evaluation
    /// began) and `parallelism` go to `timing.csv`. The work does not grow with the
    /// number of generations done.
    pub fn absorb(
        &mut self,
        fitness: &[f64],
        started: Instant,
        parallelism: usize,
    ) -> Result<Option<GenerationFiles>, RunError> {
        let k = self.setup.ea.reevaluate;
        let expected = match &self.reevaluating {
            _ if self.is_done() => 0,
            Some((_, candidates, _)) => candidates.len() * k,
            None => self.population.len(),
        };
        if self.is_done() || fitness.len() != expected {
            return Err(RunError::FitnessCount {
                expected,
                found: fitness.len(),
            });
        }
        if let Some((population_fitness, candidates, started)) = self.reevaluating.take() {
            // The best mean over the fresh trials; ties by the generation's ranking.
            let mut champion = (candidates[0], f64::NEG_INFINITY);
            for (c, trials) in candidates.iter().zip(fitness.chunks_exact(k)) {
                let mean = trials.iter().sum::<f64>() / k as f64;
                if mean > champion.1 {
                    champion = (*c, mean);
                }
            }
            let note = format!(
                "champion: mean fitness {} over {k} fresh trials (the best of the generation's {} best)",
                champion.1,
                candidates.len()
            );
            return self
                .complete(
                    &population_fitness,
                    champion.0,
                    Some(&note),
                    fitness.len(),
                    started,
                    parallelism,
                )
                .map(Some);
        }
        if k > 0 {
            let top = self.setup.ea.reevaluate_top.clamp(1, fitness.len());
            let candidates = ea::ranking(fitness)[..top].to_vec();
            self.reevaluating = Some((fitness.to_vec(), candidates, started));
            return Ok(None);
        }
        let best = ea::ranking(fitness)[0];
        self.complete(fitness, best, None, 0, started, parallelism)
            .map(Some)
    }

    /// Completes the generation: `best` is the individual written as its best genome
    /// (with `note` as a header line), `extra` the evaluations beyond the population's.
    fn complete(
        &mut self,
        fitness: &[f64],
        best: usize,
        note: Option<&str>,
        extra: usize,
        started: Instant,
        parallelism: usize,
    ) -> Result<GenerationFiles, RunError> {
        let (setup, spec, generation) = (self.setup, self.spec, self.generation);
        let mut stats = GenerationStats::of(generation, fitness);
        stats.evaluations += extra;
        let header = format!(
            "atta genome\n{} run {}, seed {}, generation {generation}, individual {best}, fitness {}\n{}{}",
            spec.role,
            spec.run,
            spec.seed,
            fitness[best],
            note.map(|n| format!("{n}\n")).unwrap_or_default(),
            setup.genome_layout()
        );
        let best_text = self.population[best].to_text(&header);
        let row = generations_row(&stats, Levels::of(setup));
        self.generations_seal.extend(row.as_bytes());
        self.best_seal.extend(best_text.as_bytes());
        self.history.push(stats.clone());
        let (next, next_state) = breed(
            setup,
            &spec,
            generation,
            self.optimiser.as_ref(),
            &self.population,
            fitness,
        );
        let evaluated = std::mem::replace(&mut self.population, next);
        let evaluated_state = std::mem::replace(&mut self.optimiser, next_state);
        self.generation += 1;
        let population = PopulationFile {
            generation,
            individuals: evaluated
                .into_iter()
                .zip(fitness)
                .map(|(genome, &fitness)| Individual { fitness, genome })
                .collect(),
        };
        let population_json = files::pretty_json(&population);
        let mut checkpoint = Checkpoint {
            format: FORMAT,
            next_generation: self.generation,
            evaluated: population,
            generations_csv: self.generations_seal,
            best_genomes: self.best_seal,
            optimiser: evaluated_state,
            seal: None,
        };
        checkpoint.seal = Some(checkpoint.own_seal(&population_json));
        Ok(GenerationFiles {
            dir: self.dir.clone(),
            generation,
            best_text,
            history_record: history_record(&stats),
            generations_row: row,
            population: population_json,
            checkpoint: files::pretty_json(&checkpoint),
            timing: self.timing.clone(),
            timing_line: format!(",{},{},{}", stats.evaluations, parallelism, self.host),
            started,
            stats,
        })
    }

    /// The outcome, read back from the run folder (and the folder's lock released).
    pub fn finish(self) -> Result<RunResult, RunError> {
        let best = final_best(&self.dir, self.setup)?;
        Ok(RunResult {
            history: self.history,
            best,
            evaluated_now: self.generation - self.first,
        })
    }
}

/// Writes `bytes` to `path` atomically unless it already holds exactly them.
fn write_if_changed(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    if std::fs::read(path).is_ok_and(|old| old == bytes) {
        return Ok(());
    }
    files::write_atomic(path, bytes)
}

/// The files of one evaluated generation, made by [`RunState::absorb`] and not written
/// yet. [`GenerationFiles::write`] writes `best/gen-XXXX.genome`, appends the record to
/// `history.bin` and the row to `generations.csv`, writes `population.json`, then the checkpoint (the commit), then
/// appends to `timing.csv`; each write is durable.
#[must_use = "a generation's files must be written"]
pub struct GenerationFiles {
    dir: PathBuf,
    generation: usize,
    best_text: String,
    history_record: [u8; HISTORY_RECORD],
    generations_row: String,
    population: Vec<u8>,
    checkpoint: Vec<u8>,
    timing: PathBuf,
    /// `timing.csv` line after the generation and wall time.
    timing_line: String,
    started: Instant,
    stats: GenerationStats,
}

impl GenerationFiles {
    /// The generation's statistics.
    pub fn stats(&self) -> &GenerationStats {
        &self.stats
    }

    /// Writes the files in order (the checkpoint, the commit, last) and returns the
    /// generation's statistics.
    pub fn write(self) -> Result<GenerationStats, RunError> {
        let (dir, g) = (&self.dir, self.generation);
        files::write_atomic(&best_path(dir, g), self.best_text.as_bytes())?;
        files::append(&dir.join(HISTORY), &self.history_record)?;
        files::append(
            &dir.join("generations.csv"),
            self.generations_row.as_bytes(),
        )?;
        files::write_atomic(&dir.join("population.json"), &self.population)?;
        files::write_atomic(&dir.join("checkpoint.json"), &self.checkpoint)?;
        files::append(
            &self.timing,
            format!(
                "{g},{:.6}{}\n",
                self.started.elapsed().as_secs_f64(),
                self.timing_line
            )
            .as_bytes(),
        )?;
        Ok(self.stats)
    }
}

/// Runs `evaluate` on this thread while `pending` files are written on another one (so a
/// generation's serial file work overlaps the next generation's evaluation); returns
/// both outcomes.
fn overlapped<R>(
    pending: Vec<GenerationFiles>,
    evaluate: impl FnOnce() -> R,
) -> (R, Result<Vec<GenerationStats>, RunError>) {
    if pending.is_empty() {
        return (evaluate(), Ok(Vec::new()));
    }
    std::thread::scope(|s| {
        let writer = s.spawn(move || write_all(pending));
        let r = evaluate();
        let written = writer
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        (r, written)
    })
}

/// Writes the files of several runs, runs in parallel (up to one thread per core; each
/// run's files in their order), and returns their statistics in the given order. The
/// first error in that order wins.
fn write_all(pending: Vec<GenerationFiles>) -> Result<Vec<GenerationStats>, RunError> {
    let n = pending.len();
    let threads = std::thread::available_parallelism()
        .map_or(1, |p| p.get())
        .min(n);
    if threads <= 1 {
        return pending.into_iter().map(GenerationFiles::write).collect();
    }
    let mut groups: Vec<Vec<(usize, GenerationFiles)>> = (0..threads).map(|_| Vec::new()).collect();
    for (i, files) in pending.into_iter().enumerate() {
        groups[i % threads].push((i, files));
    }
    let mut results: Vec<Option<Result<GenerationStats, RunError>>> =
        (0..n).map(|_| None).collect();
    std::thread::scope(|s| {
        let handles: Vec<_> = groups
            .into_iter()
            .map(|group| {
                s.spawn(move || {
                    group
                        .into_iter()
                        .map(|(i, files)| (i, files.write()))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for h in handles {
            let done = h
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
            for (i, r) in done {
                results[i] = Some(r);
            }
        }
    });
    results.into_iter().flatten().collect()
}

/// Runs (or resumes) the evolution `spec` in folder `dir`.
pub fn evolve(
    setup: &Setup,
    spec: &RunSpec,
    dir: &Path,
    evaluator: &mut dyn Evaluator,
    existing: Existing,
    progress: &mut dyn Progress,
) -> Result<RunResult, RunError> {
    let mut state = RunState::open(setup, spec, dir, existing)?;
    for &d in state.rebuilt() {
        progress.note(&rebuilt_note(dir, d));
    }
    progress.start(state.generation(), setup.ea.generations);
    let mut pending = Vec::new();
    while !state.is_done() {
        let t0 = Instant::now();
        let tasks = state.tasks();
        let (fitness, written) = overlapped(pending, || evaluator.evaluate(&tasks));
        drop(tasks);
        for stats in written? {
            progress.generation(&stats);
        }
        pending = state
            .absorb(&fitness?, t0, evaluator.parallelism())?
            .into_iter()
            .collect();
    }
    for files in pending {
        progress.generation(&files.write()?);
    }
    state.finish()
}

/// Runs (or resumes) several runs of one master seed in lockstep: each step evaluates the
/// next generation of every unfinished run as one batch (runs in the given order,
/// individuals in order; [`EvalKey::run`] tells them apart), then absorbs each run's share.
/// When the runs are of more than one behaviour, every task's key is tagged with its run's
/// behaviour ([`crate::behaviour::tag_key`]) and `evaluator` must evaluate such keys
/// ([`crate::behaviour::StepFitness`]): the three behaviours of a study then take one
/// batch per step instead of three. Each run's folder ends up byte-identical to
/// [`evolve`]'s (apart from `timing.csv`, whose `wall_s` is the wall time of the whole step
/// up to that run's files). Bigger batches balance better over many workers.
///
/// `progress` hears `start` once (with the earliest first generation and the largest
/// generation count) and `run_generation` for every run and generation.
pub fn evolve_lockstep(
    setup: &Setup,
    runs: &[(RunSpec, PathBuf)],
    evaluator: &mut dyn Evaluator,
    existing: Existing,
    progress: &mut dyn Progress,
) -> Result<Vec<RunResult>, RunError> {
    if let Some((first, _)) = runs.first() {
        if let Some((other, _)) = runs.iter().find(|(s, _)| s.seed != first.seed) {
            return Err(RunError::MixedLockstep {
                first: format!("{} with seed {}", first.role, first.seed),
                other: format!("{} with seed {}", other.role, other.seed),
            });
        }
    }
    let mixed = runs.iter().any(|(s, _)| s.role != runs[0].0.role);
    let mut states = runs
        .iter()
        .map(|(spec, dir)| RunState::open(setup, spec, dir, existing))
        .collect::<Result<Vec<_>, _>>()?;
    for state in &states {
        for &d in state.rebuilt() {
            progress.note(&rebuilt_note(state.dir(), d));
        }
    }
    let start = states.iter().map(RunState::generation).min().unwrap_or(0);
    progress.start(start, setup.ea.generations);
    // The files being written while the next step is evaluated, and their runs.
    let mut pending: Vec<GenerationFiles> = Vec::new();
    let mut pending_runs: Vec<RunSpec> = Vec::new();
    loop {
        let t0 = Instant::now();
        let per_run: Vec<Vec<Task>> = states.iter().map(RunState::tasks).collect();
        if per_run.iter().all(Vec::is_empty) {
            break;
        }
        let counts: Vec<usize> = per_run.iter().map(Vec::len).collect();
        // Mixed behaviours are interleaved individual by individual (run r's individual i
        // at `order` position), so a contiguous split over workers gives each a similar
        // mix of cheap and expensive evaluations; one behaviour keeps run order.
        let mut order: Vec<(usize, usize)> = Vec::new();
        let batch: Vec<Task> = if mixed {
            let longest = counts.iter().copied().max().unwrap_or(0);
            let mut slots: Vec<std::vec::IntoIter<Task>> =
                per_run.into_iter().map(Vec::into_iter).collect();
            let mut batch = Vec::with_capacity(counts.iter().sum());
            for i in 0..longest {
                for (r, tasks) in slots.iter_mut().enumerate() {
                    if let Some(t) = tasks.next() {
                        let role = states[r].spec().role;
                        order.push((r, i));
                        batch.push(Task {
                            key: crate::behaviour::tag_key(t.key, role),
                            ..t
                        });
                    }
                }
            }
            batch
        } else {
            per_run.into_iter().flatten().collect()
        };
        let (fitness, written) = overlapped(pending, || evaluator.evaluate(&batch));
        drop(batch);
        for (stats, spec) in written?.iter().zip(&pending_runs) {
            progress.run_generation(spec, stats);
        }
        let fitness = fitness?;
        if fitness.len() != counts.iter().sum::<usize>() {
            return Err(RunError::FitnessCount {
                expected: counts.iter().sum(),
                found: fitness.len(),
            });
        }
        // Each run's share of the batch; the runs absorb (rank statistics, breed) in
        // parallel, which keeps this serial step short when many runs share a batch.
        let shares: Vec<Vec<f64>> = if mixed {
            let mut shares: Vec<Vec<f64>> = counts.iter().map(|&n| vec![0.0; n]).collect();
            for (&(r, i), &f) in order.iter().zip(&fitness) {
                shares[r][i] = f;
            }
            shares
        } else {
            let mut shares = Vec::with_capacity(counts.len());
            let mut at = 0;
            for n in counts {
                shares.push(fitness[at..at + n].to_vec());
                at += n;
            }
            shares
        };
        let parallelism = evaluator.parallelism();
        let absorbed = states
            .par_iter_mut()
            .zip(shares)
            .filter(|(_, share)| !share.is_empty())
            .map(|(state, share)| {
                let spec = *state.spec();
                state.absorb(&share, t0, parallelism).map(|f| (spec, f))
            })
            .collect::<Result<Vec<_>, _>>()?;
        // Runs between a generation's evaluation and its fresh trials write nothing yet.
        (pending_runs, pending) = absorbed
            .into_iter()
            .filter_map(|(spec, f)| f.map(|f| (spec, f)))
            .unzip();
    }
    for (files, spec) in pending.into_iter().zip(&pending_runs) {
        progress.run_generation(spec, &files.write()?);
    }
    states.into_iter().map(RunState::finish).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    fn setup(generations: usize) -> Setup {
        let mut c = Config::default();
        c.evolution.population = 6;
        c.evolution.generations = generations;
        c.dropper.eval_time = 5.0;
        c.validate("test", None).unwrap()
    }

    fn evaluator(setup: &Setup, threads: usize) -> impl Evaluator {
        let f = crate::behaviour::BehaviourFitness::new(setup, Role::Dropper, 5);
        evo::LocalEvaluator::new(f, threads).unwrap()
    }

    fn spec(run: u64) -> RunSpec {
        RunSpec {
            role: Role::Dropper,
            run,
            seed: 5,
        }
    }

    /// Every file below `dir` but `timing.csv`, by relative path.
    fn files_of(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
        fn walk(base: &Path, d: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
            for e in std::fs::read_dir(d).unwrap().flatten() {
                let p = e.path();
                if p.is_dir() {
                    walk(base, &p, out);
                } else if e.file_name() != "timing.csv" {
                    let rel = p.strip_prefix(base).unwrap().to_path_buf();
                    out.insert(rel, std::fs::read(&p).unwrap());
                }
            }
        }
        let mut out = BTreeMap::new();
        walk(dir, dir, &mut out);
        out
    }

    #[test]
    fn lockstep_runs_write_the_same_files_as_runs_one_after_another() {
        let d = tempfile::tempdir().unwrap();
        let s3 = setup(3);
        let mut ev = evaluator(&s3, 2);
        for k in 1..=3 {
            let dir = d.path().join(format!("seq/run-{k}"));
            evolve(&s3, &spec(k), &dir, &mut ev, Existing::Refuse, &mut ()).unwrap();
        }
        // Run 2 is one generation ahead when the lockstep starts (as after a kill).
        let s1 = setup(1);
        let runs: Vec<(RunSpec, PathBuf)> = (1..=3)
            .map(|k| (spec(k), d.path().join(format!("lock/run-{k}"))))
            .collect();
        evolve(
            &s1,
            &runs[1].0,
            &runs[1].1,
            &mut ev,
            Existing::Refuse,
            &mut (),
        )
        .unwrap();

        struct Count(Vec<(u64, usize)>);
        impl Progress for Count {
            fn start(&mut self, first: usize, total: usize) {
                self.0.push((first as u64, total));
            }
            fn generation(&mut self, s: &GenerationStats) {
                self.0.push((u64::MAX, s.generation));
            }
        }
        let mut seen = Count(Vec::new());
        let results = evolve_lockstep(&s3, &runs, &mut ev, Existing::Resume, &mut seen).unwrap();
        assert_eq!(
            results.iter().map(|r| r.evaluated_now).collect::<Vec<_>>(),
            vec![3, 2, 3]
        );
        // start once, then 3 + 2 + 3 generations.
        assert_eq!(seen.0[0], (0, 3));
        assert_eq!(seen.0.len(), 1 + 8);
        for k in 1..=3 {
            let (a, b) = (
                d.path().join(format!("seq/run-{k}")),
                d.path().join(format!("lock/run-{k}")),
            );
            let (fa, fb) = (files_of(&a), files_of(&b));
            assert_eq!(fa.keys().collect::<Vec<_>>(), fb.keys().collect::<Vec<_>>());
            for (name, bytes) in &fa {
                assert!(bytes == &fb[name], "run {k}: {} differs", name.display());
            }
        }
        // The runs are really different runs (the keys carry the run number).
        let best = |k: u64| std::fs::read(d.path().join(format!("seq/run-{k}/population.json")));
        assert_ne!(best(1).unwrap(), best(2).unwrap());
        // Finished runs in lockstep: nothing to do, nothing changes.
        let before = files_of(&d.path().join("lock"));
        let again = evolve_lockstep(&s3, &runs, &mut ev, Existing::Resume, &mut ()).unwrap();
        assert!(again.iter().all(|r| r.evaluated_now == 0));
        assert_eq!(before, files_of(&d.path().join("lock")));
    }

    #[test]
    fn history_bin_holds_the_exact_statistics_and_renders_to_generations_csv() {
        let h: Vec<GenerationStats> = [0.1 + 0.2, -0.0, 1e-300, f64::MAX]
            .iter()
            .enumerate()
            .map(|(g, &v)| GenerationStats {
                generation: g,
                best: v,
                mean: v / 3.0,
                median: -v,
                worst: 0.0,
                evaluations: 7 + g,
            })
            .collect();
        let bin = history_bin(&h);
        assert_eq!(bin.len(), 16 + 4 * HISTORY_RECORD);
        let back = parse_history(&bin, 4).unwrap();
        for (a, b) in h.iter().zip(&back) {
            assert_eq!(a.best.to_bits(), b.best.to_bits());
            assert_eq!(a.median.to_bits(), b.median.to_bits());
            assert_eq!(a.mean.to_bits(), b.mean.to_bits());
        }
        assert_eq!(
            generations_csv(&back, Levels::kinematic()),
            generations_csv(&h, Levels::kinematic())
        );
        // A prefix: the first records only; too few, a wrong magic or a record out of
        // place: none.
        assert_eq!(parse_history(&bin, 2).unwrap(), h[..2].to_vec());
        assert!(parse_history(&bin[..bin.len() - 1], 4).is_none());
        assert!(parse_history(&bin[1..], 1).is_none());
        let mut swapped = bin.clone();
        swapped[16] = 1;
        assert!(parse_history(&swapped, 1).is_none());
    }

    #[test]
    fn lockstep_refuses_runs_of_different_seeds() {
        let d = tempfile::tempdir().unwrap();
        let s = setup(1);
        let mut ev = evaluator(&s, 1);
        let other = RunSpec { seed: 6, ..spec(2) };
        let runs = vec![(spec(1), d.path().join("a")), (other, d.path().join("b"))];
        let err = evolve_lockstep(&s, &runs, &mut ev, Existing::Refuse, &mut ()).unwrap_err();
        assert!(matches!(err, RunError::MixedLockstep { .. }), "{err}");
        assert!(err.to_string().contains("seed 6"), "{err}");
        assert!(!d.path().join("a").exists());
    }

    /// A cheap fitness that depends on the genome, the run, the generation and the
    /// behaviour: of `Some(role)`, or (`None`) of the behaviour a tagged key names.
    struct Synthetic(Option<Role>);

    impl evo::FitnessFn for Synthetic {
        fn fitness(&self, genome: &Genome, key: EvalKey) -> f64 {
            let (role, key) = match self.0 {
                Some(r) => (r, key),
                None => crate::behaviour::untag_key(key).expect("a tagged key"),
            };
            let sum: f64 = genome.0.iter().take(5).sum();
            sum * (1.0 + crate::behaviour::role_index(role) as f64)
                + key.run as f64 * 0.01
                + key.generation as f64 * 0.001
        }
    }

    #[test]
    fn a_lockstep_of_all_behaviours_writes_the_files_of_each_behaviour_alone() {
        let d = tempfile::tempdir().unwrap();
        let mut c = Config::default();
        c.evolution.population = 5;
        c.evolution.generations = 3;
        let s3 = c.validate("test", None).unwrap();
        let run = |role, run| RunSpec { role, run, seed: 5 };
        let specs = [
            run(Role::Generalist, 1),
            run(Role::Dropper, 1),
            run(Role::Dropper, 2),
            run(Role::Collector, 1),
        ];
        let name = |sp: &RunSpec| format!("{}-{}", sp.role, sp.run);
        for sp in &specs {
            let mut ev = evo::LocalEvaluator::new(Synthetic(Some(sp.role)), 1).unwrap();
            let dir = d.path().join("seq").join(name(sp));
            evolve(&s3, sp, &dir, &mut ev, Existing::Refuse, &mut ()).unwrap();
        }
        let runs: Vec<(RunSpec, PathBuf)> = specs
            .iter()
            .map(|sp| (*sp, d.path().join("lock").join(name(sp))))
            .collect();
        // The second dropper run is one generation ahead (as after a kill).
        let mut c1 = c.clone();
        c1.evolution.generations = 1;
        let s1 = c1.validate("test", None).unwrap();
        let mut ev = evo::LocalEvaluator::new(Synthetic(Some(Role::Dropper)), 1).unwrap();
        evolve(
            &s1,
            &runs[2].0,
            &runs[2].1,
            &mut ev,
            Existing::Refuse,
            &mut (),
        )
        .unwrap();

        struct Count(Vec<(Role, usize)>);
        impl Progress for Count {
            fn run_generation(&mut self, spec: &RunSpec, s: &GenerationStats) {
                self.0.push((spec.role, s.generation));
            }
        }
        let mut seen = Count(Vec::new());
        let mut ev = evo::LocalEvaluator::new(Synthetic(None), 2).unwrap();
        let results = evolve_lockstep(&s3, &runs, &mut ev, Existing::Resume, &mut seen).unwrap();
        assert_eq!(
            results.iter().map(|r| r.evaluated_now).collect::<Vec<_>>(),
            vec![3, 3, 2, 3]
        );
        assert_eq!(seen.0.len(), 11);
        let droppers = seen.0.iter().filter(|(r, _)| *r == Role::Dropper).count();
        assert_eq!(droppers, 5);
        for sp in &specs {
            let (a, b) = (
                files_of(&d.path().join("seq").join(name(sp))),
                files_of(&d.path().join("lock").join(name(sp))),
            );
            assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
            for (k, v) in &a {
                assert!(b[k] == *v, "{}: {} differs", name(sp), k.display());
            }
        }
        // The behaviours' statistics differ: each task reached its own behaviour's fitness.
        let csv = |n: &str| std::fs::read(d.path().join("lock").join(n).join("generations.csv"));
        assert_ne!(csv("generalist-1").unwrap(), csv("collector-1").unwrap());
    }

    #[test]
    fn a_wrong_fitness_count_is_an_error_not_a_panic() {
        struct Short;
        impl Evaluator for Short {
            fn evaluate(&mut self, tasks: &[Task<'_>]) -> Result<Vec<f64>, evo::EvalError> {
                Ok(vec![0.0; tasks.len() - 1])
            }
            fn parallelism(&self) -> usize {
                1
            }
        }
        let d = tempfile::tempdir().unwrap();
        let s = setup(2);
        let err = evolve(
            &s,
            &spec(1),
            d.path(),
            &mut Short,
            Existing::Refuse,
            &mut (),
        )
        .unwrap_err();
        assert_eq!(
            err.to_string(),
            "evaluation returned 5 fitnesses for 6 tasks"
        );
    }

    #[test]
    fn a_checked_history_reads_around_an_edited_generations_csv_and_names_it() {
        let d = tempfile::tempdir().unwrap();
        let s = setup(2);
        let dir = d.path().join("run-1");
        assert!(checked_history(&dir, &s, &spec(1)).unwrap().is_none());
        evolve(
            &s,
            &spec(1),
            &dir,
            &mut evaluator(&s, 1),
            Existing::Refuse,
            &mut (),
        )
        .unwrap();
        let h = checked_history(&dir, &s, &spec(1)).unwrap().unwrap();
        assert!(h.finished && h.stale.is_empty());
        assert_eq!(h.history, verify(&dir, &s, &spec(1)).unwrap().history);
        assert_eq!(h.history.len(), 2);
        // Edited: the sealed copy is read, and the edited file named.
        let csv = dir.join("generations.csv");
        let text = std::fs::read_to_string(&csv).unwrap();
        std::fs::write(&csv, text.replacen("\n1,", "\n1,99", 1)).unwrap();
        let edited = checked_history(&dir, &s, &spec(1)).unwrap().unwrap();
        assert_eq!(edited.history, h.history);
        assert_eq!(edited.stale, vec![Derived::GenerationsCsv]);
        let note = stale_note(&dir, Derived::GenerationsCsv);
        assert!(
            note.contains("run-1/generations.csv was changed") && note.contains("history.bin"),
            "{note}"
        );
        // Nothing left to trust: an error naming the file.
        std::fs::write(dir.join(HISTORY), b"atta history v1\n").unwrap();
        let err = checked_history(&dir, &s, &spec(1)).unwrap_err().to_string();
        assert!(
            err.contains("run-1/generations.csv was changed after the run wrote it"),
            "{err}"
        );
        // Another run's folder is refused.
        assert!(checked_history(&dir, &s, &spec(2)).is_err());
    }

    #[test]
    fn reevaluated_champions_are_the_best_mean_over_fresh_trials() {
        let d = tempfile::tempdir().unwrap();
        let setup_of = |generations: usize| {
            let mut c = Config::default();
            c.evolution.population = 6;
            c.evolution.generations = generations;
            c.evolution.reevaluate = 3;
            c.evolution.reevaluate_top = 3;
            c.collector.eval_time = 40.0;
            c.validate("test", None).unwrap()
        };
        let s3 = setup_of(3);
        let f = crate::behaviour::BehaviourFitness::new(&s3, Role::Collector, 5);
        let mut ev = evo::LocalEvaluator::new(f.clone(), 2).unwrap();
        let spec = |run| RunSpec {
            role: Role::Collector,
            run,
            seed: 5,
        };
        let a = d.path().join("a");
        evolve(&s3, &spec(1), &a, &mut ev, Existing::Refuse, &mut ()).unwrap();
        // Each generation counts its population and the candidates' fresh trials.
        let csv = std::fs::read_to_string(a.join("generations.csv")).unwrap();
        assert!(csv.lines().skip(1).all(|l| l.ends_with(",15")), "{csv}");
        // The final champion, recomputed: the 3 best of the last generation, each on
        // trials 1..=3 of its own key; the best mean (first on ties) is the best genome.
        let cp: Checkpoint = read_json(&a.join("checkpoint.json")).unwrap();
        let fitness: Vec<f64> = cp.evaluated.individuals.iter().map(|i| i.fitness).collect();
        let mut order: Vec<usize> = (0..6).collect();
        order.sort_by(|&x, &y| fitness[y].total_cmp(&fitness[x]).then(x.cmp(&y)));
        let means: Vec<(usize, f64)> = order[..3]
            .iter()
            .map(|&i| {
                let g = &cp.evaluated.individuals[i].genome;
                let sum: f64 = (1..=3)
                    .map(|trial| {
                        let key = EvalKey {
                            run: 1,
                            generation: 2,
                            individual: i as u64,
                            trial,
                        };
                        evo::FitnessFn::fitness(&f, g, key)
                    })
                    .sum();
                (i, sum / 3.0)
            })
            .collect();
        let (champion, mean) = means
            .iter()
            .fold((usize::MAX, f64::NEG_INFINITY), |b, &(i, m)| {
                if m > b.1 {
                    (i, m)
                } else {
                    b
                }
            });
        // With this seed the re-evaluation changes the champion (not the first ranked).
        assert_ne!(champion, order[0], "{means:?}");
        let (best, text) = read_best(&a, 2, s3.layout.genome_len()).unwrap();
        assert_eq!(best, cp.evaluated.individuals[champion].genome);
        let text = String::from_utf8(text).unwrap();
        assert!(
            text.contains(&format!(
                "individual {champion}, fitness {}",
                fitness[champion]
            )) && text.contains(&format!(
                "champion: mean fitness {mean} over 3 fresh trials"
            )),
            "{text}"
        );
        // Fresh trials draw their own initial conditions.
        let key = |trial| EvalKey {
            run: 1,
            generation: 2,
            individual: 0,
            trial,
        };
        let seeds = |t| crate::behaviour::evolution_seeds(5, Role::Collector, key(t));
        assert_ne!(seeds(0).0, seeds(1).0);
        assert_ne!(seeds(1).0, seeds(2).0);
        // One thread, lockstep with another run, and a resume give the same files.
        let mut one = evo::LocalEvaluator::new(f.clone(), 1).unwrap();
        let runs: Vec<(RunSpec, PathBuf)> =
            vec![(spec(1), d.path().join("b")), (spec(2), d.path().join("c"))];
        evolve(
            &setup_of(1),
            &spec(1),
            &runs[0].1,
            &mut one,
            Existing::Refuse,
            &mut (),
        )
        .unwrap();
        evolve_lockstep(&s3, &runs, &mut one, Existing::Resume, &mut ()).unwrap();
        assert_eq!(files_of(&a), files_of(&runs[0].1));
        assert_ne!(files_of(&a), files_of(&runs[1].1));
        // Without re-evaluation the best is the best single evaluation, as before.
        let mut c = setup_of(3).config;
        c.evolution.reevaluate = 0;
        let plain = c.validate("test", None).unwrap();
        let p = d.path().join("plain");
        evolve(&plain, &spec(1), &p, &mut ev, Existing::Refuse, &mut ()).unwrap();
        let csv = std::fs::read_to_string(p.join("generations.csv")).unwrap();
        assert!(csv.lines().skip(1).all(|l| l.ends_with(",6")), "{csv}");
        let text = std::fs::read_to_string(p.join("best/gen-0000.genome")).unwrap();
        assert!(!text.contains("champion"));
    }
}
