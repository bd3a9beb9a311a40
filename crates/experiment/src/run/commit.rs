//! The commit of a run: `checkpoint.json` (what it seals, its own seal), checking a
//! folder against it read-only, the population bred from it (and the fresh start before
//! the first commit), and rebuilding the derived files (`generations.csv`, `history.bin`,
//! `population.json`) from it.
//!
//! Checking never changes the folder; the one write is [`rebuild`] of a derived file. It
//! never trusts a file the checkpoint does not seal, and never rebuilds a primary file
//! (the best genomes, the checkpoint): those are refused by name when damaged.

use std::path::{Path, PathBuf};

use evo::seed::{self, Purpose};
use evo::{ea, GenerationStats, Genome};
use serde::{Deserialize, Serialize};

use super::folder::{best_path, read_best};
use super::history::{
    generations_csv, history_bin, parse_generations, parse_history, Levels, HISTORY, HISTORY_MAGIC,
    HISTORY_RECORD,
};
use super::{RunError, RunSpec, FORMAT};
use crate::config::Setup;
use crate::files::{self, FileError, Seal};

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

/// What a checkpoint commits, checked against the folder.
pub(super) struct Committed {
    pub(super) next_generation: usize,
    pub(super) population: Vec<Genome>,
    /// The optimiser's state that sampled `population`.
    pub(super) optimiser: Option<evo::OptimiserState>,
    /// `None` before the first generation.
    pub(super) evaluated: Option<PopulationFile>,
    pub(super) history: Vec<GenerationStats>,
    pub(super) generations_seal: Seal,
    pub(super) best_seal: Seal,
    /// Bytes of `generations.csv` beyond the sealed length (written after the commit).
    pub(super) generations_extra: bool,
    /// Bytes of `history.bin` beyond the committed records.
    pub(super) history_extra: bool,
    /// Derived files that are not what the commit implies (rebuilt on resume).
    pub(super) stale: Vec<Derived>,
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
pub(super) fn check_committed(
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
pub(super) fn best_text(
    setup: &Setup,
    spec: &RunSpec,
    generation: usize,
    population: &[Genome],
    fitness: &[f64],
) -> String {
    let best = ea::ranking(fitness)[0];
    let header = format!(
        "atta genome\n{} run {}, seed {}, generation {generation}, individual {best}, fitness {}\n{}",
        spec.kind_name(),
        spec.run,
        spec.seed,
        fitness[best],
        setup.genome_layout()
    );
    population[best].to_text(&header)
}

/// [`best_text`] of an evaluated generation as a checkpoint holds it.
pub(super) fn best_genome_text(setup: &Setup, spec: &RunSpec, p: &PopulationFile) -> String {
    let genomes: Vec<Genome> = p.individuals.iter().map(|i| i.genome.clone()).collect();
    let fitness: Vec<f64> = p.individuals.iter().map(|i| i.fitness).collect();
    best_text(setup, spec, p.generation, &genomes, &fitness)
}

/// The population of generation `generation + 1` and the optimiser's state that sampled
/// it, bred from generation `generation` (its genomes and fitnesses, and the state that
/// sampled it, checked by the caller) with that step's own random stream.
pub(super) fn breed(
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
        &[spec.stream(), spec.run, generation as u64 + 1],
    );
    evo::optimiser::next(&setup.ea, state, population, fitness, &mut rng)
        .expect("the optimiser state was checked when the run was opened")
}

/// The start of a run (nothing committed yet).
pub(super) fn fresh(setup: &Setup, spec: &RunSpec) -> Committed {
    let r = spec.stream();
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

/// Rewrites the derived file `d` of run folder `dir` from the commit.
pub(super) fn rebuild(
    dir: &Path,
    d: Derived,
    c: &Committed,
    levels: Levels,
) -> Result<(), FileError> {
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
