//! Studies: protocols over shared parts.
//!
//! A study design (`reproduce`, `budget`, …) is a small module that decides *which* runs
//! to evolve and *which* genomes to post-evaluate together; everything else is shared
//! and lives here or in [`posteval`]:
//!
//! - the study folder: [`prepare`] (refuse a used folder unless resuming, and then only
//!   with the same configuration and manifest), [`run_dir`];
//! - running many runs: [`RunJob`]s evolved by [`evolve_runs`] with the evaluators an
//!   [`Evaluators`] hands out (local threads, or MPI ranks in lockstep) — resumable, and
//!   each run's files independent of how it was evaluated;
//! - post-evaluating one set of genomes ([`posteval::post_evaluate`]: selection trials,
//!   team trials, per-team summaries) and comparing team means ([`posteval::Comparison`]);
//! - progress: every phase reports through [`Progress`] (the binary draws bars; this crate
//!   never does).
//!
//! Reporting (summary tables, markdown, figures) is a layer above, in [`crate::report`];
//! nothing here depends on it.

pub mod array;
pub mod budget;
pub mod posteval;
pub mod reproduce;
pub mod sweep;

use std::path::{Path, PathBuf};

use serde::Serialize;
use sim::Role;

use crate::config::{ConfigFileError, Setup};
use crate::figures::FigureError;
use crate::files::{self, FileError, FolderLock};
use crate::run::{self, Existing, RunError, RunSpec};

pub use reproduce::{genomes, load, runs, teams};

/// Errors of a study.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// File problem.
    #[error(transparent)]
    File(#[from] FileError),
    /// A run failed or is missing.
    #[error(transparent)]
    Run(#[from] RunError),
    /// The study's configuration is unusable.
    #[error(transparent)]
    Config(#[from] ConfigFileError),
    /// Figure problem.
    #[error(transparent)]
    Figure(#[from] FigureError),
    /// Folder already in use.
    #[error("study folder {0} exists and is not empty; pass --resume to continue it")]
    NotEmpty(PathBuf),
    /// Resume with another configuration.
    #[error("cannot resume study {0}: its {1} differs from the current settings (use the same --config, flags and options as when it was started)")]
    Mismatch(PathBuf, &'static str),
    /// Resume with another configuration, by key.
    #[error("cannot resume study {0}: its config.toml differs from the current configuration: {1} (a resumed study keeps its configuration)")]
    Differs(PathBuf, String),
    /// The folder is locked by another process.
    #[error(transparent)]
    Folder(#[from] files::FolderError),
    /// Not a study folder.
    #[error("{0} is not a study folder (no config.toml); create one with `atta reproduce`")]
    NotAStudy(PathBuf),
    /// A placement failed (cannot happen after validation).
    #[error("post-evaluation start placement failed: {0}")]
    Placement(#[from] sim::PlacementError),
    /// Post-evaluation results already exist.
    #[error("{0} already exists; pass --force to recompute the post-evaluation")]
    PostEvalExists(PathBuf),
    /// The study's own settings are unusable (e.g. an empty budget list).
    #[error("{0}")]
    Invalid(String),
    /// An evaluator could not be made (thread pool, cluster).
    #[error("cannot start the evaluation: {0}")]
    Evaluator(String),
    /// A result file of the study could not be read back.
    #[error("cannot read {0}: {1}")]
    BadResult(PathBuf, String),
}

/// Progress of a study, reported phase by phase (evolution of a run, selection trials,
/// team trials, figures). Work is counted in *units* (simulated robot-seconds) so one
/// overall bar over every phase can show a meaningful ETA. Methods take `&self` and the
/// trait is `Sync`: post-evaluation reports from worker threads.
pub trait Progress: Sync {
    /// The whole study is `units` of work (called once, before any phase).
    fn total(&self, _units: u64) {}
    /// A phase starts: `label` (e.g. "generalist run 3"), `steps` counted in `step_name`
    /// ("gen", "trials"), each worth `weight` units; the phase bar starts at `done` steps
    /// (found done on resume; the overall total hears of them through [`Progress::skip`]).
    fn phase(&self, _label: &str, _step_name: &str, _steps: u64, _weight: u64, _done: u64) {}
    /// `n` steps of the current phase are done.
    fn advance(&self, _n: u64) {}
    /// A short status of the current phase (e.g. "best 5 mean 1.20").
    fn detail(&self, _msg: &str) {}
    /// Where the study is overall (e.g. "runs 3/30", "budget 5000: team trials").
    fn message(&self, _msg: &str) {}
    /// `units` of the total are already done (found on resume), without skewing the ETA.
    fn skip(&self, _units: u64) {}
    /// Something the user should hear of, printed as a line of its own (e.g. a derived
    /// file rebuilt on resume).
    fn note(&self, _msg: &str) {}
}

impl Progress for () {}

/// Hands out the evaluators of runs: local threads, or (with MPI) the other ranks too.
pub trait Evaluators {
    /// Whether the runs of one behaviour should advance in lockstep (one batch per
    /// generation for all of them, so many workers have work). The files are the same
    /// either way.
    fn lockstep(&self) -> bool;
    /// The evaluator of `spec` under `setup`.
    fn evaluator<'s>(
        &'s mut self,
        setup: &Setup,
        spec: &RunSpec,
    ) -> Result<Box<dyn evo::Evaluator + 's>, StudyError>;
    /// The evaluator of post-evaluation trials ([`posteval::TrialFitness`] of `setup`
    /// under master seed `master`) when they should not run on this process's threads
    /// alone (e.g. over every MPI rank); `None`: the local post-evaluation.
    fn trials<'s>(
        &'s mut self,
        _setup: &Setup,
        _master: u64,
    ) -> Result<Option<Box<dyn evo::Evaluator + 's>>, StudyError> {
        Ok(None)
    }
    /// The study's evaluations are over: release remote workers, if any.
    fn finish(&mut self) {}
}

/// Local evaluation on `threads` threads (0 = all cores).
pub struct LocalEvaluators {
    /// Worker threads (0 = all cores).
    pub threads: usize,
}

impl Evaluators for LocalEvaluators {
    fn lockstep(&self) -> bool {
        false
    }

    fn evaluator<'s>(
        &'s mut self,
        setup: &Setup,
        spec: &RunSpec,
    ) -> Result<Box<dyn evo::Evaluator + 's>, StudyError> {
        let fitness = crate::behaviour::BehaviourFitness::new(setup, spec.role, spec.seed);
        let local = evo::LocalEvaluator::new(fitness, self.threads)
            .map_err(|e| StudyError::Evaluator(e.to_string()))?;
        Ok(Box::new(local))
    }
}

/// One run of a study: what it is, where it lives and the setup it evolves under (its
/// generation count may differ from the study's, e.g. per behaviour in `budget`).
#[derive(Clone, Debug)]
pub struct RunJob {
    /// The run.
    pub spec: RunSpec,
    /// Its folder.
    pub dir: PathBuf,
    /// Its setup (generations included).
    pub setup: Setup,
}

impl RunJob {
    /// Work units of one generation: population × evaluation time.
    pub fn units_per_generation(&self) -> u64 {
        (self.setup.ea.population as f64 * self.setup.behaviour(self.spec.role).params.eval_time)
            as u64
    }

    /// Work units of the whole run.
    pub fn units(&self) -> u64 {
        self.units_per_generation() * self.setup.ea.generations as u64
    }

    fn label(&self) -> String {
        format!("{} run {}", self.spec.role, self.spec.run)
    }
}

/// Path of run `k` (1-based) of `role` below `dir`.
pub fn run_dir(dir: &Path, role: Role, k: u64) -> PathBuf {
    dir.join("evolution")
        .join(role.name())
        .join(format!("run-{k}"))
}

/// Names a study folder may hold before its manifest is in place (the start-up window):
/// such a folder counts as empty.
fn only_startup_leftovers(names: &[String]) -> bool {
    names
        .iter()
        .all(|n| n == "config.toml" || files::is_temp_name(n))
}

/// Locks the study folder `dir`, creates it (or checks it, on resume) and writes its
/// `config.toml` and the study's manifest (`manifest_name`, e.g. `study.json`; written
/// last: a folder without it counts as empty). On resume both must be what is found
/// (configuration differences are named by key). The returned lock must be held while the
/// study is written; a second writer gets an error naming the holder.
pub fn prepare(
    setup: &Setup,
    dir: &Path,
    resume: bool,
    manifest_name: &str,
    manifest: &impl Serialize,
) -> Result<FolderLock, StudyError> {
    prepare_with(
        setup,
        dir,
        resume,
        manifest_name,
        manifest,
        files::remove_temp_files,
    )
}

/// [`prepare`] with `clean` removing leftover temporary files on resume (a job array's
/// folder is shared: there only the files the caller owns, see [`array`]).
fn prepare_with(
    setup: &Setup,
    dir: &Path,
    resume: bool,
    manifest_name: &str,
    manifest: &impl Serialize,
    clean: impl Fn(&Path) -> Result<(), FileError>,
) -> Result<FolderLock, StudyError> {
    let text = setup.config.to_toml();
    let manifest = files::pretty_json(manifest);
    let lock = FolderLock::acquire(dir)?;
    let names = files::entries(dir);
    if dir.join(manifest_name).is_file() {
        if !resume {
            return Err(StudyError::NotEmpty(dir.into()));
        }
        let path = dir.join("config.toml");
        let found =
            std::fs::read_to_string(&path).map_err(|e| FileError::new("cannot read", &path, e))?;
        let parsed = crate::Config::from_toml(&found, &path.display().to_string())?;
        let diffs = crate::config::differences(&parsed, &setup.config);
        if !diffs.is_empty() {
            return Err(StudyError::Differs(dir.into(), diffs.join("; ")));
        }
        if found != text {
            return Err(StudyError::Mismatch(dir.into(), "config.toml"));
        }
        let found = std::fs::read(dir.join(manifest_name)).unwrap_or_default();
        if found != manifest {
            return Err(StudyError::Mismatch(dir.into(), "manifest"));
        }
        clean(dir)?;
    } else if !names.is_empty() {
        if !only_startup_leftovers(&names) {
            return Err(if resume {
                StudyError::NotAStudy(dir.into())
            } else {
                StudyError::NotEmpty(dir.into())
            });
        }
        // An interrupted start-up: the folder counts as empty.
        for n in &names {
            files::remove_file(&dir.join(n))?;
        }
    }
    for (name, bytes) in [
        ("config.toml", text.into_bytes()),
        (manifest_name, manifest),
    ] {
        let path = dir.join(name);
        if std::fs::read(&path).ok().as_ref() != Some(&bytes) {
            files::write_atomic(&path, &bytes)?;
        }
    }
    Ok(lock)
}

/// Locks an existing study folder for writing (post-evaluation).
pub fn lock(dir: &Path) -> Result<FolderLock, StudyError> {
    if !dir.join("config.toml").is_file() {
        return Err(StudyError::NotAStudy(dir.into()));
    }
    Ok(FolderLock::acquire(dir)?)
}

/// The finished runs of `role` (1..=runs of `setup`) below study `dir`, each checked
/// ([`run::verify`]: its manifest, its configuration and the files its checkpoint
/// committed).
pub fn finished_runs(
    setup: &Setup,
    dir: &Path,
    role: Role,
) -> Result<Vec<run::Finished>, StudyError> {
    let seed = setup.config.study.seed;
    (1..=setup.config.study.runs as u64)
        .map(|k| {
            let spec = RunSpec { role, run: k, seed };
            Ok(run::verify(&run_dir(dir, role, k), setup, &spec)?)
        })
        .collect()
}

/// Evolves (or resumes) every job, in order; finished runs are skipped. Alone, runs go
/// one after another; with [`Evaluators::lockstep`], consecutive runs of the same
/// behaviour, seed and generation count advance in lockstep. Reports one phase per run
/// (or lockstep group) to `progress`, whose total should include [`evolution_units`].
pub fn evolve_runs(
    jobs: &[RunJob],
    evaluators: &mut dyn Evaluators,
    progress: &dyn Progress,
) -> Result<(), StudyError> {
    let mut groups: Vec<Vec<&RunJob>> = Vec::new();
    for job in jobs {
        let joins = evaluators.lockstep()
            && groups.last().is_some_and(|g: &Vec<&RunJob>| {
                let f = g[0];
                (f.spec.role, f.spec.seed, f.setup.ea.generations)
                    == (job.spec.role, job.spec.seed, job.setup.ea.generations)
            });
        match groups.last_mut() {
            Some(g) if joins => g.push(job),
            _ => groups.push(vec![job]),
        }
    }
    let mut started = 0;
    for group in groups {
        progress.message(&format!("runs {}/{}", started + 1, jobs.len()));
        started += group.len();
        let mut todo = Vec::new();
        for job in &group {
            if run::is_complete(&job.dir, &job.setup) {
                // Checked like a resumed run: its manifest, configuration and files (a
                // changed derived file is rebuilt from the commit, and said).
                let f = run::verify_locked(&job.dir, &job.setup, &job.spec)?;
                for &d in &f.rebuilt {
                    progress.note(&run::rebuilt_note(&job.dir, d));
                }
                progress.skip(job.units());
                continue;
            }
            let done = run::read_generations(&job.dir).map_or(0, |h| h.len());
            progress.skip(job.units_per_generation() * done as u64);
            todo.push(*job);
        }
        let Some(first) = todo.first() else {
            continue;
        };
        let label = match todo.len() {
            1 => first.label(),
            n => format!("{} {n} runs", first.spec.role),
        };
        let mut bar = RunBar {
            progress,
            label,
            weight: first.units_per_generation(),
            runs: todo.len() as u64,
        };
        let setup = &first.setup;
        let mut evaluator = evaluators.evaluator(setup, &first.spec)?;
        if todo.len() == 1 {
            run::evolve(
                setup,
                &first.spec,
                &first.dir,
                evaluator.as_mut(),
                Existing::Resume,
                &mut bar,
            )?;
        } else {
            let runs: Vec<(RunSpec, PathBuf)> =
                todo.iter().map(|j| (j.spec, j.dir.clone())).collect();
            run::evolve_lockstep(setup, &runs, evaluator.as_mut(), Existing::Resume, &mut bar)?;
        }
    }
    progress.message(&format!("runs {}/{}", jobs.len(), jobs.len()));
    Ok(())
}

/// Work units of evolving every job.
pub fn evolution_units(jobs: &[RunJob]) -> u64 {
    jobs.iter().map(RunJob::units).sum()
}

/// A run's generations as a [`Progress`] phase (a lockstep group counts one step per run
/// and generation).
struct RunBar<'a> {
    progress: &'a dyn Progress,
    label: String,
    weight: u64,
    runs: u64,
}

impl run::Progress for RunBar<'_> {
    fn start(&mut self, first: usize, total: usize) {
        let step = if self.runs == 1 { "gen" } else { "run-gens" };
        self.progress.phase(
            &self.label,
            step,
            total as u64 * self.runs,
            self.weight,
            first as u64 * self.runs,
        );
    }

    fn generation(&mut self, s: &evo::GenerationStats) {
        self.progress.advance(1);
        self.progress
            .detail(&format!("best {} mean {:.2}", s.best, s.mean));
    }

    fn note(&mut self, msg: &str) {
        self.progress.note(msg);
    }
}
