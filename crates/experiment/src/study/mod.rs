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
pub mod budget_answer;
pub mod budget_grid;
pub mod fidelity;
pub mod posteval;
pub mod reproduce;
pub mod sweep;
pub mod team_size;
pub mod transfer;

use std::path::{Path, PathBuf};

use serde::Serialize;
use sim::Role;

use crate::config::{ConfigFileError, Setup};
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
    /// A report the study was given to write (e.g. a sweep cell's) failed; the study layer
    /// knows reports only through this boxed error.
    #[error("cannot write the report of {0}: {1}")]
    Report(PathBuf, Box<dyn std::error::Error + Send + Sync>),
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
    /// Not a study folder: the folder and why.
    #[error("{0} is not a study folder ({1}); create one with `atta reproduce`")]
    NotAStudy(PathBuf, String),
    /// Resume with other settings than the folder's manifest holds, or a damaged manifest.
    #[error("cannot resume study {dir}: its {name} {what}")]
    ManifestDiffers {
        /// The folder.
        dir: PathBuf,
        /// The manifest's file name.
        name: String,
        /// "differs from the current settings: key: … in the folder, … now" or why it
        /// cannot be read.
        what: String,
    },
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
    /// Whether a lockstep step may mix behaviours ([`Evaluators::step_evaluator`] gives an
    /// evaluator); `false` (the default): the behaviours advance one after another.
    fn mixed_steps(&self) -> bool {
        false
    }
    /// The evaluator of `spec` under `setup`.
    fn evaluator<'s>(
        &'s mut self,
        setup: &Setup,
        spec: &RunSpec,
    ) -> Result<Box<dyn evo::Evaluator + 's>, StudyError>;
    /// The evaluator of a lockstep step mixing the behaviours of `setup` under master seed
    /// `master` ([`crate::behaviour::StepFitness`]: tasks tagged with their behaviour), when
    /// these evaluators take such steps; `None` (the default): the behaviours of a study
    /// advance one after another. Asked only when [`Evaluators::mixed_steps`] holds.
    fn step_evaluator<'s>(
        &'s mut self,
        _setup: &Setup,
        _master: u64,
    ) -> Result<Option<Box<dyn evo::Evaluator + 's>>, StudyError> {
        Ok(None)
    }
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
    /// The evaluator of coevolution's pair tasks under `setup` and master seed `master`
    /// (a [`crate::behaviour::StepFitness`] evaluator: pair tasks are tagged); by default
    /// [`Evaluators::step_evaluator`]'s.
    fn pair_evaluator<'s>(
        &'s mut self,
        setup: &Setup,
        master: u64,
    ) -> Result<Box<dyn evo::Evaluator + 's>, StudyError> {
        self.step_evaluator(setup, master)?.ok_or_else(|| {
            StudyError::Evaluator("these evaluators cannot evaluate coevolution's pairs".into())
        })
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

    fn pair_evaluator<'s>(
        &'s mut self,
        setup: &Setup,
        master: u64,
    ) -> Result<Box<dyn evo::Evaluator + 's>, StudyError> {
        local_step_evaluator(setup, master, self.threads)
    }
}

/// A [`crate::behaviour::StepFitness`] evaluator on `threads` local threads.
pub fn local_step_evaluator(
    setup: &Setup,
    master: u64,
    threads: usize,
) -> Result<Box<dyn evo::Evaluator>, StudyError> {
    let fitness = crate::behaviour::StepFitness::new(setup, master);
    let local = evo::LocalEvaluator::new(fitness, threads)
        .map_err(|e| StudyError::Evaluator(e.to_string()))?;
    Ok(Box::new(local))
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
    /// Work units of one generation: evaluations × evaluation time.
    pub fn units_per_generation(&self) -> u64 {
        let evaluations = self.setup.ea.evaluations_per_generation() as f64;
        if self.spec.coevolved {
            // A pair evaluation: two robots for `coevolution.eval_time`.
            return (evaluations * 2.0 * self.setup.config.coevolution.eval_time) as u64;
        }
        (evaluations * self.setup.behaviour(self.spec.role).params.eval_time) as u64
    }

    /// Work units of the whole run.
    pub fn units(&self) -> u64 {
        self.units_per_generation() * self.setup.ea.generations as u64
    }

    fn label(&self) -> String {
        if self.spec.coevolved {
            return format!("coevolution run {}", self.spec.run);
        }
        format!("{} run {}", self.spec.role, self.spec.run)
    }
}

/// Path of run `k` (1-based) of `role` below `dir`.
pub fn run_dir(dir: &Path, role: Role, k: u64) -> PathBuf {
    spec_dir(dir, &RunSpec::new(role, k, 0))
}

/// Path of run `spec` below `dir`: `evolution/<behaviour>/run-<k>`, with
/// `coevolved-dropper` and `coevolved-collector` for the populations of coevolution runs.
pub fn spec_dir(dir: &Path, spec: &RunSpec) -> PathBuf {
    dir.join("evolution")
        .join(spec.kind_name())
        .join(format!("run-{}", spec.run))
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
            return Err(StudyError::ManifestDiffers {
                dir: dir.into(),
                name: manifest_name.into(),
                what: manifest_differences(&found, &manifest),
            });
        }
        clean(dir)?;
    } else if !names.is_empty() {
        if !only_startup_leftovers(&names) {
            return Err(if resume {
                let shown: Vec<&str> = names.iter().take(3).map(String::as_str).collect();
                StudyError::NotAStudy(
                    dir.into(),
                    format!(
                        "no {manifest_name}; it holds {}{}",
                        shown.join(", "),
                        if names.len() > 3 { ", …" } else { "" }
                    ),
                )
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

/// What differs between a manifest found in a folder and the one of the current settings
/// (both JSON): the keys with both values, or that the found one does not read.
fn manifest_differences(found: &[u8], now: &[u8]) -> String {
    fn walk(prefix: &str, a: &serde_json::Value, b: &serde_json::Value, out: &mut Vec<String>) {
        use serde_json::Value;
        match (a, b) {
            (Value::Object(x), Value::Object(y)) => {
                let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
                keys.sort();
                keys.dedup();
                for k in keys {
                    let sub = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    match (x.get(k), y.get(k)) {
                        (Some(p), Some(q)) => walk(&sub, p, q, out),
                        (p, q) => out.push(format!(
                            "{sub}: {} in the folder, {} now",
                            p.map_or("(missing)".into(), Value::to_string),
                            q.map_or("(missing)".into(), Value::to_string)
                        )),
                    }
                }
            }
            _ if a != b => out.push(format!("{prefix}: {a} in the folder, {b} now")),
            _ => {}
        }
    }
    let found: serde_json::Value = match serde_json::from_slice(found) {
        Ok(v) => v,
        Err(e) => return format!("cannot be read ({e}); restore it or start a new folder"),
    };
    let Ok(now) = serde_json::from_slice::<serde_json::Value>(now) else {
        return "differs from the current settings".into();
    };
    let mut out = Vec::new();
    walk("", &found, &now, &mut out);
    if out.is_empty() {
        return "differs from the current settings in its layout; restore it or start a new folder"
            .into();
    }
    format!(
        "differs from the current settings (use the same --config, flags and options as when it was started): {}",
        out.join("; ")
    )
}

/// Locks an existing study folder for writing (post-evaluation).
pub fn lock(dir: &Path) -> Result<FolderLock, StudyError> {
    if !dir.join("config.toml").is_file() {
        return Err(StudyError::NotAStudy(dir.into(), "no config.toml".into()));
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
    finished_of(setup, dir, role, false)
}

/// [`finished_runs`] of `role`'s runs alone (`coevolved` false) or of `role`'s populations
/// of the coevolution runs.
pub fn finished_of(
    setup: &Setup,
    dir: &Path,
    role: Role,
    coevolved: bool,
) -> Result<Vec<run::Finished>, StudyError> {
    let seed = setup.config.study.seed;
    (1..=setup.config.study.runs as u64)
        .map(|k| {
            let spec = RunSpec {
                coevolved,
                ..RunSpec::new(role, k, seed)
            };
            Ok(run::verify(&spec_dir(dir, &spec), setup, &spec)?)
        })
        .collect()
}

/// Every run of the study in `dir`, in the order they are evolved, with its history as far
/// as it is committed, checked ([`run::checked_history`]; `None`: the run has not
/// started): how the Python package reads a study's histories.
pub fn run_histories(
    setup: &Setup,
    dir: &Path,
) -> Result<Vec<(RunSpec, Option<run::CheckedHistory>)>, StudyError> {
    runs(setup)
        .into_iter()
        .map(|spec| {
            let d = spec_dir(dir, &spec);
            Ok((spec, run::checked_history(&d, setup, &spec)?))
        })
        .collect()
}

/// Evolves (or resumes) every job, in order; finished runs are skipped. Alone, runs go
/// one after another; with [`Evaluators::lockstep`], consecutive runs of the same
/// behaviour, seed and generation count advance in lockstep, and when the evaluators
/// also take mixed steps ([`Evaluators::step_evaluator`]) consecutive runs of the same
/// setup and seed advance in lockstep whatever their behaviour (a study's generalist,
/// dropper and collector runs: one batch per step). Reports one phase per run (or
/// lockstep group) to `progress`, whose total should include [`evolution_units`].
pub fn evolve_runs(
    jobs: &[RunJob],
    evaluators: &mut dyn Evaluators,
    progress: &dyn Progress,
) -> Result<(), StudyError> {
    let lockstep = evaluators.lockstep();
    let mixed = lockstep && evaluators.mixed_steps();
    let mut groups: Vec<Vec<&RunJob>> = Vec::new();
    for job in jobs {
        // A coevolution run's two populations are one group (and only they).
        let coevolved = |g: &Vec<&RunJob>| g[0].spec.coevolved || job.spec.coevolved;
        let pairs = |g: &Vec<&RunJob>| {
            let f = g[0].spec;
            g.len() == 1 && f.coevolved && job.spec.coevolved && f.run == job.spec.run
        };
        let joins = groups.last().is_some_and(pairs)
            || lockstep
                && groups.last().is_some_and(|g: &Vec<&RunJob>| {
                    !coevolved(g) && {
                        let f = g[0];
                        let same = (f.spec.seed, f.setup.ea.generations)
                            == (job.spec.seed, job.setup.ea.generations);
                        same && if f.spec.role == job.spec.role {
                            true
                        } else {
                            mixed && f.setup.config == job.setup.config
                        }
                    }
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
        if first.spec.coevolved {
            // Both populations (a finished one is opened and left as it is).
            let [d, c] = [group[0], group[group.len() - 1]];
            if group.len() != 2 || d.spec.role != Role::Dropper || c.spec.role != Role::Collector {
                return Err(StudyError::Invalid(format!(
                    "coevolution run {}: its dropper and collector populations must be evolved together",
                    first.spec.run
                )));
            }
            let mut bar = RunBar::new(progress, d.label(), &group);
            let mut evaluator = evaluators.pair_evaluator(&first.setup, first.spec.seed)?;
            run::coevolve(
                &first.setup,
                d.spec.run,
                d.spec.seed,
                [&d.dir, &c.dir],
                evaluator.as_mut(),
                Existing::Resume,
                &mut bar,
            )?;
            continue;
        }
        let roles = todo.iter().any(|j| j.spec.role != first.spec.role);
        let label = match todo.len() {
            1 => first.label(),
            n if roles => format!("all behaviours, {n} runs"),
            n => format!("{} {n} runs", first.spec.role),
        };
        let mut bar = RunBar::new(progress, label, &todo);
        let setup = &first.setup;
        if todo.len() == 1 {
            let mut evaluator = evaluators.evaluator(setup, &first.spec)?;
            run::evolve(
                setup,
                &first.spec,
                &first.dir,
                evaluator.as_mut(),
                Existing::Resume,
                &mut bar,
            )?;
            continue;
        }
        let mut evaluator = if roles {
            evaluators
                .step_evaluator(setup, first.spec.seed)?
                .ok_or_else(|| {
                    StudyError::Evaluator("the evaluators refused a mixed lockstep step".into())
                })?
        } else {
            evaluators.evaluator(setup, &first.spec)?
        };
        let runs: Vec<(RunSpec, PathBuf)> = todo.iter().map(|j| (j.spec, j.dir.clone())).collect();
        run::evolve_lockstep(setup, &runs, evaluator.as_mut(), Existing::Resume, &mut bar)?;
    }
    progress.message(&format!("runs {}/{}", jobs.len(), jobs.len()));
    Ok(())
}

/// Work units of evolving every job.
pub fn evolution_units(jobs: &[RunJob]) -> u64 {
    jobs.iter().map(RunJob::units).sum()
}

/// A run's generations as a [`Progress`] phase (a lockstep group counts one step per run
/// and generation; runs whose generations are worth different units, e.g. behaviours of
/// different evaluation times in one group, count them in multiples of the smallest
/// common unit so that the overall bar still adds up).
struct RunBar<'a> {
    progress: &'a dyn Progress,
    label: String,
    /// Units of one phase step.
    weight: u64,
    /// Phase steps of one generation of each behaviour (by role index).
    steps: [u64; 3],
    /// Phase steps of one generation of every run together.
    per_generation: u64,
    runs: usize,
}

impl<'a> RunBar<'a> {
    fn new(progress: &'a dyn Progress, label: String, jobs: &[&RunJob]) -> Self {
        fn gcd(a: u64, b: u64) -> u64 {
            if b == 0 {
                a
            } else {
                gcd(b, a % b)
            }
        }
        let weight = jobs
            .iter()
            .map(|j| j.units_per_generation())
            .fold(0, gcd)
            .max(1);
        let mut steps = [1; 3];
        for j in jobs {
            steps[crate::behaviour::role_index(j.spec.role) as usize] =
                j.units_per_generation() / weight;
        }
        let per_generation = jobs.iter().map(|j| j.units_per_generation() / weight).sum();
        RunBar {
            progress,
            label,
            weight,
            steps,
            per_generation,
            runs: jobs.len(),
        }
    }
}

impl run::Progress for RunBar<'_> {
    fn start(&mut self, first: usize, total: usize) {
        let step = if self.runs == 1 { "gen" } else { "run-gens" };
        self.progress.phase(
            &self.label,
            step,
            total as u64 * self.per_generation,
            self.weight,
            first as u64 * self.per_generation,
        );
    }

    fn generation(&mut self, s: &evo::GenerationStats) {
        self.progress.advance(self.per_generation);
        self.detail(s);
    }

    fn run_generation(&mut self, spec: &RunSpec, s: &evo::GenerationStats) {
        self.progress
            .advance(self.steps[crate::behaviour::role_index(spec.role) as usize]);
        self.detail(s);
    }

    fn note(&mut self, msg: &str) {
        self.progress.note(msg);
    }
}

impl RunBar<'_> {
    fn detail(&self, s: &evo::GenerationStats) {
        self.progress
            .detail(&format!("best {} mean {:.2}", s.best, s.mean));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::{Arc, Mutex};

    /// The behaviours of every batch the evaluators were given, in order.
    type Batches = Arc<Mutex<Vec<Vec<Role>>>>;

    /// Evaluates with the real fitness functions and records each batch's behaviours.
    struct Recording<F> {
        local: evo::LocalEvaluator<F>,
        role: Option<Role>,
        batches: Batches,
    }

    impl<F: evo::FitnessFn> evo::Evaluator for Recording<F> {
        fn evaluate(&mut self, tasks: &[evo::Task<'_>]) -> Result<Vec<f64>, evo::EvalError> {
            let roles = tasks
                .iter()
                .map(|t| match self.role {
                    Some(r) => r,
                    None => crate::behaviour::untag_key(t.key).unwrap().0,
                })
                .collect();
            self.batches.lock().unwrap().push(roles);
            self.local.evaluate(tasks)
        }

        fn parallelism(&self) -> usize {
            self.local.parallelism()
        }
    }

    /// Lockstep evaluators (as under MPI) that take mixed steps when `mixed`.
    struct Lockstep {
        mixed: bool,
        batches: Batches,
    }

    impl Evaluators for Lockstep {
        fn lockstep(&self) -> bool {
            true
        }

        fn mixed_steps(&self) -> bool {
            self.mixed
        }

        fn evaluator<'s>(
            &'s mut self,
            setup: &Setup,
            spec: &RunSpec,
        ) -> Result<Box<dyn evo::Evaluator + 's>, StudyError> {
            let f = crate::behaviour::BehaviourFitness::new(setup, spec.role, spec.seed);
            Ok(Box::new(Recording {
                local: evo::LocalEvaluator::new(f, 2).unwrap(),
                role: Some(spec.role),
                batches: self.batches.clone(),
            }))
        }

        fn step_evaluator<'s>(
            &'s mut self,
            setup: &Setup,
            master: u64,
        ) -> Result<Option<Box<dyn evo::Evaluator + 's>>, StudyError> {
            if !self.mixed {
                return Ok(None);
            }
            let f = crate::behaviour::StepFitness::new(setup, master);
            Ok(Some(Box::new(Recording {
                local: evo::LocalEvaluator::new(f, 2).unwrap(),
                role: None,
                batches: self.batches.clone(),
            })))
        }
    }

    fn files_of(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
        let mut out = Vec::new();
        let mut todo = vec![dir.to_path_buf()];
        while let Some(d) = todo.pop() {
            for e in std::fs::read_dir(&d).unwrap().flatten() {
                let p = e.path();
                if p.is_dir() {
                    todo.push(p);
                } else if e.file_name() != "timing.csv" {
                    out.push((
                        p.strip_prefix(dir).unwrap().into(),
                        std::fs::read(&p).unwrap(),
                    ));
                }
            }
        }
        out.sort();
        out
    }

    #[test]
    fn a_lockstep_study_evaluates_all_behaviours_as_one_batch_per_step() {
        let mut c = crate::Config::default();
        c.evolution.population = 4;
        c.evolution.generations = 3;
        c.study.runs = 2;
        for b in [&mut c.generalist, &mut c.dropper, &mut c.collector] {
            b.eval_time = 2.0;
        }
        let setup = c.validate("test", None).unwrap();
        let d = tempfile::tempdir().unwrap();
        let mut folders = Vec::new();
        for (name, mixed) in [
            ("mixed", Some(true)),
            ("per-behaviour", Some(false)),
            ("alone", None),
        ] {
            let dir = d.path().join(name);
            let jobs = reproduce::jobs(&setup, &dir);
            let batches = Batches::default();
            match mixed {
                Some(mixed) => {
                    let mut ev = Lockstep {
                        mixed,
                        batches: batches.clone(),
                    };
                    evolve_runs(&jobs, &mut ev, &()).unwrap();
                }
                None => evolve_runs(&jobs, &mut LocalEvaluators { threads: 1 }, &()).unwrap(),
            }
            let batches = batches.lock().unwrap().clone();
            match mixed {
                // 3 steps, each of 2 runs x 3 behaviours x 4 individuals, interleaved.
                Some(true) => {
                    assert_eq!(batches.len(), 3);
                    for b in &batches {
                        assert_eq!(b.len(), 24);
                        assert_eq!(
                            &b[..6],
                            &[
                                Role::Generalist,
                                Role::Generalist,
                                Role::Dropper,
                                Role::Dropper,
                                Role::Collector,
                                Role::Collector
                            ]
                        );
                    }
                }
                // 3 steps per behaviour, each of 2 runs x 4 individuals of one behaviour.
                Some(false) => {
                    assert_eq!(batches.len(), 9);
                    for b in &batches {
                        assert_eq!(b.len(), 8);
                        assert!(b.iter().all(|&r| r == b[0]));
                    }
                }
                None => assert!(batches.is_empty()),
            }
            folders.push(files_of(&dir));
        }
        assert_eq!(
            folders[0].len(),
            6 * (3 + 6),
            "{:?}",
            folders[0].iter().map(|f| &f.0).collect::<Vec<_>>()
        );
        assert!(folders[0] == folders[1], "mixed steps changed a file");
        assert!(folders[0] == folders[2], "lockstep changed a file");
    }
}
