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
//! | `generations.csv` | `generation,best,mean,median,worst,evaluations` |
//! | `best/gen-XXXX.genome` | best genome of each generation (text, see `evo::genome`) |
//! | `population.json` | the last evaluated generation: genomes and fitnesses |
//! | `checkpoint.json` | the population to evaluate next and the history so far |
//! | `timing.csv` | wall time per generation, threads, host (differs between reruns) |
//!
//! Each generation writes its files in that order, each atomically, and the checkpoint
//! last; a run killed at any moment resumes from the last checkpoint and rewrites the same
//! bytes.

use std::path::{Path, PathBuf};
use std::time::Instant;

use evo::seed::{self, Purpose};
use evo::{ea, EvalKey, Evaluator, GenerationStats, Genome, Task};
use serde::{Deserialize, Serialize};
use sim::Role;

use crate::behaviour::role_index;
use crate::config::{Config, Setup};
use crate::files::{self, FileError};

/// Version of the run-folder format.
pub const FORMAT: u32 = 1;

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
    #[error("cannot resume {path}: {why}")]
    BadCheckpoint {
        /// The file.
        path: PathBuf,
        /// Why.
        why: String,
    },
    /// Evaluation failed (remote workers).
    #[error(transparent)]
    Eval(#[from] evo::EvalError),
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

/// `checkpoint.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// Run-folder format version.
    pub format: u32,
    /// The generation `population` belongs to (not evaluated yet).
    pub next_generation: usize,
    /// Genomes of generation `next_generation`.
    pub population: Vec<Genome>,
    /// Statistics of generations 0..next_generation.
    pub history: Vec<GenerationStats>,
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

fn json<T: Serialize>(v: &T) -> Vec<u8> {
    let mut s = serde_json::to_vec_pretty(v).expect("serialisable");
    s.push(b'\n');
    s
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

/// `generations.csv` for a history.
pub fn generations_csv(history: &[GenerationStats]) -> String {
    let mut s = String::from("generation,best,mean,median,worst,evaluations\n");
    for h in history {
        s.push_str(&format!(
            "{},{},{},{},{},{}\n",
            h.generation, h.best, h.mean, h.median, h.worst, h.evaluations
        ));
    }
    s
}

/// Reads a run folder's `generations.csv`.
pub fn read_generations(dir: &Path) -> Result<Vec<GenerationStats>, RunError> {
    let path = dir.join("generations.csv");
    let bad = |why: String| RunError::BadCheckpoint {
        path: path.clone(),
        why,
    };
    let mut r = csv::Reader::from_path(&path).map_err(|e| bad(e.to_string()))?;
    let mut out = Vec::new();
    for rec in r.deserialize() {
        out.push(rec.map_err(|e: csv::Error| bad(e.to_string()))?);
    }
    Ok(out)
}

/// The best genome of the last generation of a finished run folder.
pub fn final_best(dir: &Path, setup: &Setup) -> Result<Genome, RunError> {
    let g = setup.ea.generations - 1;
    let path = best_path(dir, g);
    let text = std::fs::read_to_string(&path).map_err(|e| RunError::BadCheckpoint {
        path: path.clone(),
        why: e.to_string(),
    })?;
    Genome::parse(&text, setup.layout.genome_len()).map_err(|e| RunError::BadCheckpoint {
        path,
        why: e.to_string(),
    })
}

/// Whether the run folder holds a finished run of `setup`.
pub fn is_complete(dir: &Path, setup: &Setup) -> bool {
    read_json::<Checkpoint>(&dir.join("checkpoint.json"))
        .map(|c| c.next_generation >= setup.ea.generations)
        .unwrap_or(false)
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
    let config_text = setup.config.to_toml();
    let man = manifest(setup, spec);
    let mut checkpoint = None;
    if files::is_non_empty_dir(dir) {
        match existing {
            Existing::Refuse => return Err(RunError::NotEmpty(dir.into())),
            Existing::Overwrite => {
                std::fs::remove_dir_all(dir)
                    .map_err(|e| FileError::new("cannot remove", dir, e))?;
            }
            Existing::Resume => {
                let m: Manifest = read_json(&dir.join("manifest.json"))?;
                if (m.behaviour, m.run, m.seed) != (man.behaviour, man.run, man.seed) {
                    return Err(RunError::Mismatch {
                        dir: dir.into(),
                        why: format!(
                            "it holds {} run {} with seed {}, not {} run {} with seed {}",
                            m.behaviour, m.run, m.seed, spec.role, spec.run, spec.seed
                        ),
                    });
                }
                // The run may be extended: everything but the generation count must match.
                let found = std::fs::read_to_string(dir.join("config.toml")).unwrap_or_default();
                let same = Config::from_toml(&found, "config.toml")
                    .ok()
                    .is_some_and(|mut c| {
                        c.evolution.generations = setup.config.evolution.generations;
                        c == setup.config
                    });
                if !same {
                    return Err(RunError::Mismatch {
                        dir: dir.into(),
                        why: "its config.toml differs from the current configuration (use the same --config and flags; only --generations may grow)".into(),
                    });
                }
                files::remove_temp_files(dir)?;
                let cp_path = dir.join("checkpoint.json");
                if cp_path.exists() {
                    let c: Checkpoint = read_json(&cp_path)?;
                    if c.format != FORMAT
                        || c.population.len() != setup.ea.population
                        || c.population
                            .iter()
                            .any(|g| g.len() != setup.layout.genome_len())
                        || c.history.len() != c.next_generation
                    {
                        return Err(RunError::BadCheckpoint {
                            path: cp_path,
                            why: "inconsistent with the configuration".into(),
                        });
                    }
                    if c.next_generation > setup.ea.generations {
                        return Err(RunError::Mismatch {
                            dir: dir.into(),
                            why: format!(
                                "it already has {} generations, more than the {} asked for",
                                c.next_generation, setup.ea.generations
                            ),
                        });
                    }
                    checkpoint = Some(c);
                }
            }
        }
    }
    std::fs::create_dir_all(dir).map_err(|e| FileError::new("cannot create folder", dir, e))?;
    files::write_atomic(&dir.join("config.toml"), config_text.as_bytes())?;
    files::write_atomic(&dir.join("manifest.json"), &json(&man))?;

    let p = &setup.ea;
    let r = role_index(spec.role);
    let (mut generation, mut population, mut history) = match checkpoint {
        Some(c) => (c.next_generation, c.population, c.history),
        None => {
            let mut rng = seed::rng(spec.seed, Purpose::Init, &[r, spec.run]);
            (
                0,
                ea::initial_population(p, setup.layout.genome_len(), &mut rng),
                Vec::new(),
            )
        }
    };
    files::write_atomic(
        &dir.join("generations.csv"),
        generations_csv(&history).as_bytes(),
    )?;
    let timing = dir.join("timing.csv");
    if !timing.exists() {
        files::append_line(&timing, "generation,wall_s,evaluations,threads,host")?;
    }
    let host = files::host_name();
    let header = |g: usize, f: f64| {
        format!(
            "atta genome\n{} run {}, seed {}, generation {g}, fitness {f}\n{}",
            spec.role,
            spec.run,
            spec.seed,
            setup.layout.describe()
        )
    };
    let first = generation;
    progress.start(first, p.generations);
    while generation < p.generations {
        let t0 = Instant::now();
        let tasks: Vec<Task> = population
            .iter()
            .enumerate()
            .map(|(i, g)| Task {
                genome: g,
                key: EvalKey {
                    run: spec.run,
                    generation: generation as u64,
                    individual: i as u64,
                    trial: 0,
                },
            })
            .collect();
        let fitness = evaluator.evaluate(&tasks)?;
        let evaluations = tasks.len();
        drop(tasks);
        let stats = GenerationStats::of(generation, &fitness);
        let best = ea::ranking(&fitness)[0];
        files::write_atomic(
            &best_path(dir, generation),
            population[best]
                .to_text(&header(generation, fitness[best]))
                .as_bytes(),
        )?;
        history.push(stats.clone());
        files::write_atomic(
            &dir.join("generations.csv"),
            generations_csv(&history).as_bytes(),
        )?;
        let pop_file = PopulationFile {
            generation,
            individuals: population
                .iter()
                .zip(&fitness)
                .map(|(g, &f)| Individual {
                    fitness: f,
                    genome: g.clone(),
                })
                .collect(),
        };
        files::write_atomic(&dir.join("population.json"), &json(&pop_file))?;
        let mut rng = seed::rng(
            spec.seed,
            Purpose::Breed,
            &[r, spec.run, generation as u64 + 1],
        );
        population = ea::breed(&population, &fitness, p, &mut rng);
        generation += 1;
        let cp = Checkpoint {
            format: FORMAT,
            next_generation: generation,
            population,
            history,
        };
        files::write_durable(&dir.join("checkpoint.json"), &json(&cp))?;
        (population, history) = (cp.population, cp.history);
        files::append_line(
            &timing,
            &format!(
                "{},{:.6},{},{},{}",
                generation - 1,
                t0.elapsed().as_secs_f64(),
                evaluations,
                evaluator.parallelism(),
                host
            ),
        )?;
        progress.generation(&stats);
    }
    let best = final_best(dir, setup)?;
    Ok(RunResult {
        history,
        best,
        evaluated_now: generation - first,
    })
}
