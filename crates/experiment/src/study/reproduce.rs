//! The `reproduce` protocol: K evolution runs of every behaviour, then the post-evaluation
//! of their final genomes ([`super::posteval`]), all in one folder. The summary and the
//! figures are written by [`crate::report::reproduce`].
//!
//! ```text
//! DIR/config.toml                          resolved configuration of the study
//! DIR/study.json                           seed, runs per behaviour, atta version
//! DIR/evolution/<behaviour>/run-<k>/       run folders (see `run`)
//! DIR/posteval/selection.csv               mean single-robot fitness of droppers/collectors
//! DIR/posteval/scores.csv                  one row per (team, trial), with start poses
//! DIR/summary.md, DIR/summary.json         tables and the generalist vs specialist test
//! DIR/figures/fitness.{png,svg}            best fitness per generation
//! DIR/figures/posteval.{png,svg}           score distribution per team
//! ```

use std::path::Path;

use evo::Genome;
use serde::{Deserialize, Serialize};
use sim::Role;

use super::posteval::{self, Comparison, Genomes, TeamSummary};
use super::{Evaluators, Progress, RunJob, StudyError};
use crate::config::{Config, Setup};
use crate::post_eval::Team;
use crate::run::RunSpec;

/// `study.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudyManifest {
    /// atta version.
    pub atta_version: String,
    /// Master seed.
    pub seed: u64,
    /// Runs per behaviour.
    pub runs: usize,
}

/// All runs of a study, in the order they are evolved: every behaviour's runs, then (with
/// `coevolution.enabled`) each coevolution run's dropper and collector populations.
pub fn runs(setup: &Setup) -> Vec<RunSpec> {
    let seed = setup.config.study.seed;
    let k = setup.config.study.runs as u64;
    let mut runs: Vec<RunSpec> = Role::ALL
        .iter()
        .flat_map(|&role| (1..=k).map(move |run| RunSpec::new(role, run, seed)))
        .collect();
    if setup.config.coevolution.enabled {
        runs.extend((1..=k).flat_map(|run| crate::run::coevolved_specs(run, seed)));
    }
    runs
}

/// The run jobs of a study in `dir`.
pub fn jobs(setup: &Setup, dir: &Path) -> Vec<RunJob> {
    runs(setup)
        .into_iter()
        .map(|spec| RunJob {
            spec,
            dir: super::spec_dir(dir, &spec),
            setup: setup.clone(),
        })
        .collect()
}

/// Locks, creates (or checks, on resume) the study folder and writes its config and
/// manifest (see [`super::prepare`]); the lock is held while it lives.
pub fn prepare(
    setup: &Setup,
    dir: &Path,
    resume: bool,
) -> Result<crate::files::FolderLock, StudyError> {
    let m = StudyManifest {
        atta_version: env!("CARGO_PKG_VERSION").into(),
        seed: setup.config.study.seed,
        runs: setup.config.study.runs,
    };
    super::prepare(setup, dir, resume, "study.json", &m)
}

/// Work units of the whole study (evolution, then post-evaluation).
pub fn units(setup: &Setup, dir: &Path) -> u64 {
    super::evolution_units(&jobs(setup, dir)) + posteval::units(setup, setup.config.study.runs)
}

/// The whole study into `dir`: evolve (or resume) every run, then post-evaluate. The
/// caller writes the report ([`crate::report::reproduce::write`]).
pub fn run(
    setup: &Setup,
    dir: &Path,
    resume: bool,
    evaluators: &mut dyn Evaluators,
    progress: &dyn Progress,
) -> Result<Summary, StudyError> {
    let _lock = prepare(setup, dir, resume)?;
    progress.total(units(setup, dir));
    super::evolve_runs(&jobs(setup, dir), evaluators, progress)?;
    let summary = {
        let trials = evaluators.trials(setup, setup.config.study.seed)?;
        post_evaluate_on(setup, dir, true, progress, trials)?
    };
    evaluators.finish();
    Ok(summary)
}

/// Loads the setup of an existing study folder.
pub fn load(dir: &Path) -> Result<Setup, StudyError> {
    let path = dir.join("config.toml");
    if !path.is_file() {
        return Err(StudyError::NotAStudy(dir.into(), "no config.toml".into()));
    }
    let (cfg, text) = Config::load(&path)?;
    Ok(cfg.validate(&path.display().to_string(), Some(&text))?)
}

/// The final best genomes of `role`'s runs (or of its coevolved populations), each run
/// checked ([`super::finished_of`]).
fn final_genomes(
    setup: &Setup,
    dir: &Path,
    role: Role,
    coevolved: bool,
) -> Result<Vec<Genome>, StudyError> {
    Ok(super::finished_of(setup, dir, role, coevolved)?
        .into_iter()
        .map(|f| f.best)
        .collect())
}

/// The final best genomes of a study's runs (with coevolution, each coevolution run's
/// dropper and collector too).
pub fn genomes(setup: &Setup, dir: &Path) -> Result<Genomes, StudyError> {
    let coevolved = if setup.config.coevolution.enabled {
        let d = final_genomes(setup, dir, Role::Dropper, true)?;
        let c = final_genomes(setup, dir, Role::Collector, true)?;
        d.into_iter().zip(c).map(|(d, c)| [d, c]).collect()
    } else {
        Vec::new()
    };
    Ok(Genomes {
        generalist: final_genomes(setup, dir, Role::Generalist, false)?,
        dropper: final_genomes(setup, dir, Role::Dropper, false)?,
        collector: final_genomes(setup, dir, Role::Collector, false)?,
        coevolved,
    })
}

/// The teams of a study (needs its finished runs).
pub fn teams(setup: &Setup, dir: &Path) -> Result<Vec<Team>, StudyError> {
    Ok(super::posteval::study_teams(setup, &genomes(setup, dir)?))
}

/// Per-behaviour evolution summary.
#[derive(Clone, Debug, Serialize)]
pub struct EvolutionSummary {
    /// Behaviour.
    pub behaviour: Role,
    /// The coevolved populations of this behaviour (written only when true).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub coevolved: bool,
    /// Per generation: mean, min and max over runs of the best fitness.
    pub per_generation: Vec<GenerationSpread>,
    /// Final best fitness of each run.
    pub final_best: Vec<f64>,
    /// Mean / min / max of `final_best`.
    pub final_mean: f64,
    /// Minimum of `final_best`.
    pub final_min: f64,
    /// Maximum of `final_best`.
    pub final_max: f64,
    /// Best fitness of every generation, per run (for the figure; not in `summary.json`).
    #[serde(skip)]
    pub histories: Vec<Vec<f64>>,
    /// The population's mean fitness of every generation, per run (for the figure; not
    /// in `summary.json`; may be empty).
    #[serde(skip)]
    pub population_means: Vec<Vec<f64>>,
}

/// Spread over runs of one generation's best fitness.
#[derive(Clone, Debug, Serialize)]
pub struct GenerationSpread {
    /// Generation.
    pub generation: usize,
    /// Mean over runs.
    pub mean: f64,
    /// Minimum over runs.
    pub min: f64,
    /// Maximum over runs.
    pub max: f64,
}

/// `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// Master seed.
    pub seed: u64,
    /// Runs per behaviour.
    pub runs: usize,
    /// Evolution, per behaviour.
    pub evolution: Vec<EvolutionSummary>,
    /// Mean single-robot fitness of each dropper run over the selection trials.
    pub dropper_selection: Vec<f64>,
    /// Same for collectors.
    pub collector_selection: Vec<f64>,
    /// Name of the best-dropper + best-collector team.
    pub best_pair: String,
    /// Teams in evaluation order.
    pub teams: Vec<TeamSummary>,
    /// Generalist pairs vs in-order dropper–collector pairs (the study's question), then
    /// vs the best pair and vs all combinations; on team means.
    pub comparisons: Vec<Comparison>,
    /// With `evolution.team_size` > 1: whether each generalist run's team of clones
    /// partitions the task ([`crate::partition`]); absent otherwise.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub partition: Vec<crate::partition::RunPartition>,
}

/// The evolution summary of the runs of `role` (best fitness per generation, per run).
pub fn evolution_summary(role: Role, histories: Vec<Vec<f64>>) -> EvolutionSummary {
    let gens = histories.iter().map(Vec::len).min().unwrap_or(0);
    let per_generation = (0..gens)
        .map(|g| {
            let v: Vec<f64> = histories.iter().map(|h| h[g]).collect();
            GenerationSpread {
                generation: g,
                mean: v.iter().sum::<f64>() / v.len() as f64,
                min: v.iter().copied().fold(f64::INFINITY, f64::min),
                max: v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            }
        })
        .collect();
    let final_best: Vec<f64> = histories.iter().filter_map(|h| h.last().copied()).collect();
    EvolutionSummary {
        behaviour: role,
        coevolved: false,
        per_generation,
        final_mean: final_best.iter().sum::<f64>() / final_best.len().max(1) as f64,
        final_min: final_best.iter().copied().fold(f64::INFINITY, f64::min),
        final_max: final_best.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        final_best,
        histories,
        population_means: Vec::new(),
    }
}

/// Best fitness per generation of the runs of `role` below `dir`, from each run's checked
/// (sealed) `generations.csv` ([`super::finished_runs`]).
pub fn histories(setup: &Setup, dir: &Path, role: Role) -> Result<Vec<Vec<f64>>, StudyError> {
    Ok(super::finished_runs(setup, dir, role)?
        .iter()
        .map(|f| f.history.iter().map(|s| s.best).collect())
        .collect())
}

/// Post-evaluates a study whose runs are finished, writes `posteval/` and returns the
/// summary (the report is written by [`crate::report::reproduce::write`]).
pub fn post_evaluate(
    setup: &Setup,
    dir: &Path,
    force: bool,
    progress: &dyn Progress,
) -> Result<Summary, StudyError> {
    post_evaluate_on(setup, dir, force, progress, None)
}

/// [`post_evaluate`] with the trials on `trials` ([`posteval::post_evaluate_on`]).
pub fn post_evaluate_on(
    setup: &Setup,
    dir: &Path,
    force: bool,
    progress: &dyn Progress,
    trials: Option<Box<dyn evo::Evaluator + '_>>,
) -> Result<Summary, StudyError> {
    let scores_path = dir.join("posteval").join("scores.csv");
    if scores_path.exists() && !force {
        return Err(StudyError::PostEvalExists(scores_path));
    }
    let seed = setup.config.study.seed;
    let k = setup.config.study.runs;
    progress.message("post-evaluation");
    let mut trials = trials;
    let genomes = genomes(setup, dir)?;
    let partition = crate::partition::runs(setup, &genomes.generalist);
    let cell = posteval::post_evaluate_on(
        setup,
        &genomes,
        seed,
        "",
        progress,
        trials.as_deref_mut().map(|e| e as &mut dyn evo::Evaluator),
    )?;
    posteval::write_cell(&dir.join("posteval"), &cell)?;
    let comparisons = posteval::comparisons(&cell, seed);
    let coevolved = [Role::Dropper, Role::Collector].map(|r| (r, true));
    let kinds = Role::ALL.map(|r| (r, false));
    let kinds = kinds.iter().chain(
        coevolved
            .iter()
            .filter(|_| setup.config.coevolution.enabled),
    );
    let evolution = kinds
        .map(|&(role, coevolved)| {
            let runs = super::finished_of(setup, dir, role, coevolved)?;
            let of = |f: fn(&evo::ea::GenerationStats) -> f64| -> Vec<Vec<f64>> {
                runs.iter()
                    .map(|r| r.history.iter().map(f).collect())
                    .collect()
            };
            Ok(EvolutionSummary {
                population_means: of(|s| s.mean),
                coevolved,
                ..evolution_summary(role, of(|s| s.best))
            })
        })
        .collect::<Result<_, StudyError>>()?;
    Ok(Summary {
        seed,
        runs: k,
        evolution,
        dropper_selection: cell.dropper_selection,
        collector_selection: cell.collector_selection,
        best_pair: cell.best_pair,
        teams: cell.teams,
        comparisons,
        partition,
    })
}
