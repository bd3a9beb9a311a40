//! A run in progress ([`RunState`]): opening (starting or resuming) its folder under the
//! folder's lock, the next generation's tasks, absorbing their fitnesses (with the fresh
//! trials of `evolution.reevaluate`), and the [`GenerationFiles`] of each evaluated
//! generation, written in commit order.
//!
//! It never evaluates (the caller hands it fitnesses) and its files never depend on how
//! the caller batches or schedules evaluations; it writes only inside its own folder.

use std::path::{Path, PathBuf};
use std::time::Instant;

use evo::{ea, EvalKey, GenerationStats, Genome, Task};

use super::commit::{
    breed, check_committed, fresh, rebuild, Checkpoint, Derived, Individual, PopulationFile,
};
use super::folder::{
    best_path, check_atta_folder, check_identity, final_best, manifest, only_startup_leftovers,
    read_json, refuse_lost_checkpoint, stray_best_files, write_if_changed,
};
use super::history::{
    generations_row, history_record, Levels, HISTORY, HISTORY_MAGIC, HISTORY_RECORD,
};
use super::{Existing, RunError, RunResult, RunSpec, FORMAT};
use crate::config::Setup;
use crate::files::{self, FolderLock, Seal};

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
            spec.kind_name(),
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
        let note = restart_note(&spec, evaluated_state.as_ref(), self.optimiser.as_ref());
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
            note,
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

/// With `evolution.cmaes_restarts`: the line telling of a restart between the state that
/// sampled a generation and the one that samples the next, if there was one.
fn restart_note(
    spec: &RunSpec,
    evaluated: Option<&evo::OptimiserState>,
    next: Option<&evo::OptimiserState>,
) -> Option<String> {
    let before = evaluated?.cmaes_restarts()?.count;
    let r = next?.cmaes_restarts()?;
    let last = r.last.filter(|_| r.count > before)?;
    Some(format!(
        "{} run {}: CMA-ES restart {} ({}) after generation {}: generation {} is sampled around a new mean",
        spec.kind_name(),
        spec.run,
        r.count,
        last.criterion,
        last.generation - 1,
        last.generation
    ))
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
    /// Something to tell the user about the step (a CMA-ES restart).
    note: Option<String>,
}

impl GenerationFiles {
    /// The generation's statistics.
    pub fn stats(&self) -> &GenerationStats {
        &self.stats
    }

    /// What the user should hear of the step from this generation to the next (a
    /// CMA-ES restart, [`super::Progress::note`]).
    pub fn note(&self) -> Option<&str> {
        self.note.as_deref()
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
