//! The `sweep` protocol: the `reproduce` protocol for every cell of a grid of `--set`
//! overrides ([`crate::overrides::Grid`]), then one comparison per cell of generalist
//! pairs with in-order dropper–collector pairs on team means, Holm-corrected across the
//! cells. The summary and the figure are written by [`crate::report::sweep`].
//!
//! ```text
//! DIR/config.toml                      the base configuration (before the overrides)
//! DIR/sweep.json                       atta version, seed, runs, the axes, every cell's folder
//! DIR/cells/<NN-key=value+…>/          one full study folder per cell (as `atta reproduce`)
//! DIR/cells/<NN-key=value+…>/posteval.json   the cell's commit: seals of its genomes and posteval/
//! DIR/sweep.csv                        one row per cell
//! DIR/summary.md, DIR/summary.json     the sweep's tables
//! DIR/figures/sweep.{png,svg}          team score per cell
//! ```
//!
//! Every cell uses the same master seed, so cells differ only by their overrides (common
//! random numbers). A cell's folder is byte-identical to what `atta reproduce` writes with
//! the cell's configuration, plus `posteval.json`, which seals the cell's post-evaluation
//! as a budget cell's does: a resumed or merged sweep reads a cell back only if it
//! matches (otherwise the post-evaluation is computed again, or the merge refuses).

use std::path::{Path, PathBuf};

use serde::Serialize;
use sim::Role;

use super::posteval::{self, Comparison, MAIN_COMPARISON};
use super::reproduce::{self, Summary};
use super::{Evaluators, Progress, StudyError};
use crate::config::Setup;
use crate::files::{self, FolderLock};
use crate::overrides::{Cell, Grid};

/// Significance level of the per-cell verdict (after Holm correction).
pub const ALPHA: f64 = 0.05;

/// One axis in `sweep.json`: a key and its values as written in a configuration file.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AxisManifest {
    /// `section.key`.
    pub key: String,
    /// The values.
    pub values: Vec<String>,
}

/// One cell in `sweep.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CellManifest {
    /// 1-based cell number.
    pub cell: usize,
    /// Folder below `cells/`.
    pub folder: String,
    /// (key, value), one per axis.
    pub values: Vec<(String, String)>,
}

/// `sweep.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepManifest {
    /// atta version.
    pub atta_version: String,
    /// Master seed (the same in every cell unless an axis sets `study.seed`).
    pub seed: u64,
    /// Runs per behaviour (unless an axis sets `study.runs`).
    pub runs: usize,
    /// The axes, in flag order.
    pub axes: Vec<AxisManifest>,
    /// The cells, the first axis varying slowest.
    pub cells: Vec<CellManifest>,
}

/// The cells of a sweep with their validated setups and folders.
pub struct Plan {
    /// The base setup (configuration file and flags, before the overrides).
    pub base: Setup,
    /// The grid.
    pub grid: Grid,
    /// Per cell: the cell, its setup and its folder.
    pub cells: Vec<(Cell, Setup, PathBuf)>,
}

impl Plan {
    /// The plan of a sweep into `dir`: `cells` are the grid's validated cells
    /// ([`Grid::setups`]).
    pub fn new(base: Setup, grid: Grid, cells: Vec<(Cell, Setup)>, dir: &Path) -> Plan {
        let width = grid.index_width();
        let cells = cells
            .into_iter()
            .map(|(c, s)| {
                let folder = dir.join("cells").join(c.folder_name(width));
                (c, s, folder)
            })
            .collect();
        Plan { base, grid, cells }
    }

    /// `sweep.json`.
    pub fn manifest(&self) -> SweepManifest {
        SweepManifest {
            atta_version: env!("CARGO_PKG_VERSION").into(),
            seed: self.base.config.study.seed,
            runs: self.base.config.study.runs,
            axes: self
                .grid
                .axes
                .iter()
                .map(|a| AxisManifest {
                    key: a.key.clone(),
                    values: a.values.iter().map(|v| v.text.clone()).collect(),
                })
                .collect(),
            cells: self
                .cells
                .iter()
                .map(|(c, _, folder)| CellManifest {
                    cell: c.index,
                    folder: folder
                        .file_name()
                        .map(|n| n.to_string_lossy().into_owned())
                        .unwrap_or_default(),
                    values: c.values.clone(),
                })
                .collect(),
        }
    }

    /// Work units of the whole sweep (every cell's evolution and post-evaluation).
    pub fn units(&self) -> u64 {
        self.cells
            .iter()
            .map(|(_, s, dir)| reproduce::units(s, dir))
            .sum()
    }
}

/// The first generation from which a run's best fitness is above zero in every later
/// generation (`None` if the last generation scores zero, or there is none).
pub fn first_scoring_generation(best: &[f64]) -> Option<usize> {
    match best.iter().rposition(|&b| b <= 0.0) {
        None if best.is_empty() => None,
        None => Some(0),
        Some(i) if i + 1 < best.len() => Some(i + 1),
        Some(_) => None,
    }
}

/// Median of values where `None` means "later than any value" (a run that never
/// scores): `None` when the median falls on such a value.
fn censored_median(v: &[Option<usize>]) -> Option<f64> {
    let mut s: Vec<Option<usize>> = v.to_vec();
    s.sort_by_key(|x| x.unwrap_or(usize::MAX));
    let n = s.len();
    if n == 0 {
        return None;
    }
    let (a, b) = (s[(n - 1) / 2]?, s[n / 2]?);
    Some((a + b) as f64 / 2.0)
}

/// Mean of the final best fitness over the runs of a behaviour.
#[derive(Clone, Debug, Serialize)]
pub struct FinalBest {
    /// Behaviour.
    pub behaviour: Role,
    /// Mean over runs.
    pub mean: f64,
    /// Per run.
    pub runs: Vec<f64>,
}

/// One cell's result: the three questions of a sensitivity study.
#[derive(Clone, Debug, Serialize)]
pub struct CellSummary {
    /// 1-based cell number.
    pub cell: usize,
    /// Folder below `cells/`.
    pub folder: String,
    /// (key, value), one per axis.
    pub values: Vec<(String, String)>,
    /// Generations of the cell's runs.
    pub generations: usize,
    /// Per generalist run: the first generation from which its best fitness is above zero
    /// in every later generation (`null`: not by the last generation).
    pub generalist_first_scoring: Vec<Option<usize>>,
    /// Median of `generalist_first_scoring` (a run that never scores counts as later than
    /// all; `null` when the median is such a run).
    pub generalist_first_scoring_median: Option<f64>,
    /// The first generation from which every generalist run scores (`null`: not all do).
    pub generalist_first_scoring_all: Option<usize>,
    /// Final best fitness per behaviour.
    pub final_best: Vec<FinalBest>,
    /// Team score (mean over its trials) of each generalist pair, in run order.
    pub generalist_pairs: Vec<f64>,
    /// Team score of each in-order dropper–collector pair, in run order.
    pub dropper_collector_pairs: Vec<f64>,
    /// Generalist pairs vs in-order dropper–collector pairs on team means; `p_holm` is
    /// Holm-corrected across the cells of the sweep.
    pub comparison: Comparison,
    /// `generalists better`, `specialists better`, `no significant difference` or
    /// `too few runs to tell` (Holm-adjusted p vs [`ALPHA`]).
    pub verdict: String,
    /// Robots per post-evaluated team (`posteval.team_size`; for the summaries' words,
    /// not written to `summary.json`).
    #[serde(skip)]
    pub team_size: usize,
    /// Droppers per specialist team (`posteval.droppers`; likewise).
    #[serde(skip)]
    pub droppers: usize,
}

/// The verdict of a comparison after Holm correction.
pub fn verdict(c: &Comparison) -> &'static str {
    if !c.can_reach_significance {
        "too few runs to tell"
    } else if c.p_holm < ALPHA && c.mean_difference > 0.0 {
        "generalists better"
    } else if c.p_holm < ALPHA && c.mean_difference < 0.0 {
        "specialists better"
    } else {
        "no significant difference"
    }
}

/// `summary.json` of a sweep.
#[derive(Clone, Debug, Serialize)]
pub struct SweepSummary {
    /// The manifest (axes and cells).
    pub sweep: SweepManifest,
    /// Significance level of the verdicts.
    pub alpha: f64,
    /// One entry per cell, in grid order.
    pub cells: Vec<CellSummary>,
}

fn cell_summary(c: &Cell, folder: &str, setup: &Setup, s: &Summary) -> CellSummary {
    let generalist = s.evolution.iter().find(|e| e.behaviour == Role::Generalist);
    let first: Vec<Option<usize>> = generalist
        .map(|e| {
            e.histories
                .iter()
                .map(|h| first_scoring_generation(h))
                .collect()
        })
        .unwrap_or_default();
    let all = first
        .iter()
        .try_fold(0usize, |m, f| f.map(|f| m.max(f)))
        .filter(|_| !first.is_empty());
    let means = |kind: &str| -> Vec<f64> {
        s.teams
            .iter()
            .filter(|t| t.kind == kind)
            .map(|t| t.stats.mean)
            .collect()
    };
    let comparison = s
        .comparisons
        .iter()
        .find(|c| c.label == MAIN_COMPARISON)
        .cloned()
        .expect("a study summary has the main comparison");
    CellSummary {
        cell: c.index,
        folder: folder.to_string(),
        values: c.values.clone(),
        generations: setup.ea.generations,
        generalist_first_scoring_median: censored_median(&first),
        generalist_first_scoring_all: all,
        generalist_first_scoring: first,
        final_best: s
            .evolution
            .iter()
            .map(|e| FinalBest {
                behaviour: e.behaviour,
                mean: e.final_mean,
                runs: e.final_best.clone(),
            })
            .collect(),
        generalist_pairs: means("generalist"),
        dropper_collector_pairs: means("in-order"),
        verdict: verdict(&comparison).into(),
        comparison,
        team_size: setup.config.posteval.team_size,
        droppers: setup
            .config
            .posteval
            .droppers
            .of(setup.config.posteval.team_size),
    }
}

/// Creates (or checks, on resume) the sweep folder: `config.toml` (the base
/// configuration) and `sweep.json` must match on resume. The returned lock must be held
/// while the sweep is written.
pub fn prepare(plan: &Plan, dir: &Path, resume: bool) -> Result<FolderLock, StudyError> {
    super::prepare(&plan.base, dir, resume, "sweep.json", &plan.manifest())
}

/// [`prepare`] for a folder that job-array tasks share ([`super::array::prepare_shared`]:
/// leftover temporary files are removed only in the sweep's own files and `figures/`,
/// never inside the cells, which running tasks may be writing).
fn prepare_shared(plan: &Plan, dir: &Path) -> Result<FolderLock, StudyError> {
    super::array::prepare_shared(
        &plan.base,
        dir,
        true,
        "sweep.json",
        &plan.manifest(),
        &[PathBuf::from("figures")],
    )
}

/// Evolutions keep the evaluators between cells: only the end of the sweep releases
/// remote workers.
struct KeepWorkers<'a>(&'a mut dyn Evaluators);

impl Evaluators for KeepWorkers<'_> {
    fn lockstep(&self) -> bool {
        self.0.lockstep()
    }

    fn mixed_steps(&self) -> bool {
        self.0.mixed_steps()
    }

    fn evaluator<'s>(
        &'s mut self,
        setup: &Setup,
        spec: &crate::run::RunSpec,
    ) -> Result<Box<dyn evo::Evaluator + 's>, StudyError> {
        self.0.evaluator(setup, spec)
    }

    fn step_evaluator<'s>(
        &'s mut self,
        setup: &Setup,
        master: u64,
    ) -> Result<Option<Box<dyn evo::Evaluator + 's>>, StudyError> {
        self.0.step_evaluator(setup, master)
    }

    fn pair_evaluator<'s>(
        &'s mut self,
        setup: &Setup,
        master: u64,
    ) -> Result<Box<dyn evo::Evaluator + 's>, StudyError> {
        self.0.pair_evaluator(setup, master)
    }

    fn trials<'s>(
        &'s mut self,
        setup: &Setup,
        master: u64,
    ) -> Result<Option<Box<dyn evo::Evaluator + 's>>, StudyError> {
        self.0.trials(setup, master)
    }
}

/// A cell's progress inside the sweep's: the sweep's total stays, messages name the cell.
struct CellProgress<'a> {
    inner: &'a dyn Progress,
    cell: String,
}

impl Progress for CellProgress<'_> {
    fn phase(&self, label: &str, step_name: &str, steps: u64, weight: u64, done: u64) {
        self.inner.phase(label, step_name, steps, weight, done);
    }
    fn advance(&self, n: u64) {
        self.inner.advance(n);
    }
    fn detail(&self, msg: &str) {
        self.inner.detail(msg);
    }
    fn message(&self, msg: &str) {
        self.inner.message(&format!("{}: {msg}", self.cell));
    }
    fn skip(&self, units: u64) {
        self.inner.skip(units);
    }
    fn note(&self, msg: &str) {
        self.inner.note(&format!("{}: {msg}", self.cell));
    }
}

/// A report's own error, as the study layer sees it (it knows nothing of figures).
pub type ReportFailure = Box<dyn std::error::Error + Send + Sync>;

/// Writes a finished cell's report: (cell setup, cell folder, its summary, progress); a
/// failure becomes [`StudyError::Report`] naming the cell's folder.
pub type WriteCell<'a> =
    dyn FnMut(&Setup, &Path, &Summary, &dyn Progress) -> Result<(), ReportFailure> + 'a;

/// Runs (or resumes) the whole sweep into `dir`: every cell's study (evolution,
/// post-evaluation, then `write_cell` writes the cell's report, e.g.
/// [`crate::report::reproduce::write`]), then `sweep.csv` and `summary.json`. The caller
/// writes the sweep's report ([`crate::report::sweep::write`]).
pub fn run(
    plan: &Plan,
    dir: &Path,
    resume: bool,
    evaluators: &mut dyn Evaluators,
    progress: &dyn Progress,
    write_cell: &mut WriteCell<'_>,
) -> Result<SweepSummary, StudyError> {
    let _lock = prepare(plan, dir, resume)?;
    progress.total(plan.units());
    let mut cells = Vec::with_capacity(plan.cells.len());
    for (cell, setup, cdir) in &plan.cells {
        let summary = run_cell(plan, cell, setup, cdir, resume, evaluators, progress)?;
        write_cell(setup, cdir, &summary, &cell_progress(plan, cell, progress))
            .map_err(|e| StudyError::Report(cdir.to_path_buf(), e))?;
        commit_cell(setup, cdir)?;
        cells.push(cell_summary(cell, &folder_name(cdir), setup, &summary));
    }
    evaluators.finish();
    finish(plan, dir, cells)
}

fn folder_name(cdir: &Path) -> String {
    cdir.file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default()
}

fn cell_progress<'a>(plan: &Plan, cell: &Cell, progress: &'a dyn Progress) -> CellProgress<'a> {
    CellProgress {
        inner: progress,
        cell: format!("cell {}/{}", cell.index, plan.cells.len()),
    }
}

fn run_cell(
    plan: &Plan,
    cell: &Cell,
    setup: &Setup,
    cdir: &Path,
    resume: bool,
    evaluators: &mut dyn Evaluators,
    progress: &dyn Progress,
) -> Result<Summary, StudyError> {
    let p = cell_progress(plan, cell, progress);
    reproduce::run(setup, cdir, resume, &mut KeepWorkers(evaluators), &p)
}

/// Holm across the cells, then `sweep.csv` and `summary.json`.
fn finish(
    plan: &Plan,
    dir: &Path,
    mut cells: Vec<CellSummary>,
) -> Result<SweepSummary, StudyError> {
    let mut comparisons: Vec<Vec<Comparison>> =
        cells.iter().map(|c| vec![c.comparison.clone()]).collect();
    posteval::holm_across(comparisons.iter_mut(), MAIN_COMPARISON);
    for (c, mut cmp) in cells.iter_mut().zip(comparisons) {
        c.comparison = cmp.remove(0);
        c.verdict = verdict(&c.comparison).into();
    }
    let summary = SweepSummary {
        sweep: plan.manifest(),
        alpha: ALPHA,
        cells,
    };
    files::write_atomic(&dir.join("sweep.csv"), sweep_csv(&summary).as_bytes())?;
    files::write_atomic(&dir.join("summary.json"), &files::pretty_json(&summary))?;
    Ok(summary)
}

/// What the array cells of a sweep are, for messages: "the sweep has 6 cells".
pub fn describe_cells(plan: &Plan) -> String {
    format!("the sweep has {} cells", plan.cells.len())
}

/// Runs (or resumes, with `resume`) only the cells numbered `selected` (1-based, from
/// [`super::array::parse_cells`]): one task of a job array. The sweep folder is created
/// or checked (its `config.toml` and `sweep.json` must be this plan's; other tasks may be
/// doing the same at the same moment) and then left unlocked: the task writes only its
/// cells' folders, each under its own lock, so tasks of one array run concurrently. A
/// cell that has files needs `resume`; with `resume`, a cell already finished (as
/// [`merge`] checks it, `report_files` included) is checked and left as it is, so a
/// resubmitted array redoes only unfinished cells. `sweep.csv` and the summary are
/// written by [`merge`] once every cell is finished.
#[allow(clippy::too_many_arguments)]
pub fn run_cells(
    plan: &Plan,
    dir: &Path,
    selected: &[usize],
    resume: bool,
    report_files: &[&str],
    evaluators: &mut dyn Evaluators,
    progress: &dyn Progress,
    write_cell: &mut WriteCell<'_>,
) -> Result<(), StudyError> {
    let _inside = super::array::join(|| prepare_shared(plan, dir))?;
    let chosen: Vec<&(Cell, Setup, PathBuf)> = plan
        .cells
        .iter()
        .filter(|(c, _, _)| selected.contains(&c.index))
        .collect();
    progress.total(
        chosen
            .iter()
            .map(|(_, s, cdir)| reproduce::units(s, cdir))
            .sum(),
    );
    for (cell, setup, cdir) in chosen {
        if resume {
            match finished_cell(setup, cdir, report_files)? {
                Ok(_) => {
                    progress.message(&format!("cell {} already finished", cell.index));
                    progress.skip(reproduce::units(setup, cdir));
                    continue;
                }
                Err(why) if why.starts_with(UNCOMMITTED) => progress.note(&format!(
                    "cell {}: {why}; computing its post-evaluation again",
                    cell.index
                )),
                Err(_) => {}
            }
        }
        let summary = run_cell(plan, cell, setup, cdir, resume, evaluators, progress)?;
        write_cell(setup, cdir, &summary, &cell_progress(plan, cell, progress))
            .map_err(|e| StudyError::Report(cdir.to_path_buf(), e))?;
        commit_cell(setup, cdir)?;
    }
    evaluators.finish();
    Ok(())
}

/// Seals a finished cell's post-evaluation (`posteval.json` in the cell folder, as a
/// budget cell's: the genomes evaluated and `posteval/selection.csv`, `scores.csv`),
/// written after the cell's report: a cell counts as finished once it is in place.
fn commit_cell(setup: &Setup, cdir: &Path) -> Result<(), StudyError> {
    let _lock = super::lock(cdir)?;
    super::budget::commit_cell(cdir, &reproduce::genomes(setup, cdir)?)
}

/// The start of the reason a finished-looking cell is not: its post-evaluation is not
/// what its `posteval.json` sealed.
const UNCOMMITTED: &str = "its post-evaluation";

/// Whether the cell study in `cdir` is finished, and its summary if so (read back from
/// its files: the runs' sealed histories, `posteval/selection.csv` and `scores.csv`;
/// the comparisons recomputed from them, which gives the same numbers as when the cell
/// was run). `report_files` (relative to the cell) must exist: the cell's report,
/// written last. The cell's lock is held while it is read.
fn finished_cell(
    setup: &Setup,
    cdir: &Path,
    report_files: &[&str],
) -> Result<Result<Summary, String>, StudyError> {
    if !cdir.join("study.json").is_file() {
        return Ok(Err("not started".into()));
    }
    let _lock = match reproduce::prepare(setup, cdir, true) {
        Err(StudyError::Folder(files::FolderError::Busy { holder, .. })) => {
            return Ok(Err(format!("in progress: {holder}")))
        }
        r => r?,
    };
    for (spec, run_dir) in reproduce::jobs(setup, cdir)
        .iter()
        .map(|j| (j.spec, &j.dir))
    {
        if !crate::run::is_complete(run_dir, setup) {
            return Ok(Err(format!("{} run {} not finished", spec.role, spec.run)));
        }
    }
    for f in ["posteval/selection.csv", "posteval/scores.csv"]
        .iter()
        .chain(report_files)
    {
        if !cdir.join(f).is_file() {
            return Ok(Err(format!("{f} not written yet")));
        }
    }
    if !cdir.join("posteval.json").is_file() {
        return Ok(Err("posteval.json not written yet".into()));
    }
    if !super::budget::cell_is_committed(cdir, &reproduce::genomes(setup, cdir)?) {
        return Ok(Err(format!(
            "{UNCOMMITTED} (posteval/selection.csv, scores.csv) is not what posteval.json sealed"
        )));
    }
    let seed = setup.config.study.seed;
    let cell = super::budget::load_cell(setup, &cdir.join("posteval"))?;
    let comparisons = posteval::comparisons(&cell, seed);
    let evolution = Role::ALL
        .iter()
        .map(|&role| {
            Ok(reproduce::evolution_summary(
                role,
                reproduce::histories(setup, cdir, role)?,
            ))
        })
        .collect::<Result<_, StudyError>>()?;
    Ok(Ok(Summary {
        seed,
        runs: setup.config.study.runs,
        evolution,
        dropper_selection: cell.dropper_selection,
        collector_selection: cell.collector_selection,
        best_pair: cell.best_pair,
        teams: cell.teams,
        comparisons,
        partition: Vec::new(),
    }))
}

/// Builds `sweep.csv` and `summary.json` of the sweep in `dir` from its finished cells
/// (the merge of a job array; the caller writes the report,
/// [`crate::report::sweep::write`]): the same bytes as a sweep run in one process. The
/// folder's configuration and `sweep.json` must be this plan's. Refuses, listing them,
/// when cells are not finished (not started, locked by a running task, runs or the
/// post-evaluation or `report_files` missing); a cell counts as finished only when every
/// file its report writes is there.
pub fn merge(
    plan: &Plan,
    dir: &Path,
    report_files: &[&str],
    progress: &dyn Progress,
) -> Result<SweepSummary, StudyError> {
    if !dir.join("sweep.json").is_file() {
        return Err(StudyError::Invalid(format!(
            "cannot merge {}: not a sweep folder (no sweep.json); start the cells with `atta sweep … --cells I-J` first",
            dir.display()
        )));
    }
    let _lock = prepare_shared(plan, dir)?;
    progress.total(plan.cells.len() as u64);
    progress.phase("reading cells", "cells", plan.cells.len() as u64, 1, 0);
    let mut cells = Vec::with_capacity(plan.cells.len());
    let mut missing = Vec::new();
    for (cell, setup, cdir) in &plan.cells {
        match finished_cell(setup, cdir, report_files)? {
            Ok(summary) => cells.push(cell_summary(cell, &folder_name(cdir), setup, &summary)),
            Err(why) => missing.push(super::array::Unfinished {
                cell: cell.index,
                folder: format!("cells/{}", folder_name(cdir)),
                why,
            }),
        }
        progress.advance(1);
    }
    if !missing.is_empty() {
        return Err(super::array::refuse_merge(dir, plan.cells.len(), &missing));
    }
    finish(plan, dir, cells)
}

fn opt<T: std::fmt::Display>(v: Option<T>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}

/// `sweep.csv`: one row per cell — its values, (a) when generalists start to score, (b)
/// the final best fitness per behaviour, (c) the generalist vs specialist comparison.
pub fn sweep_csv(s: &SweepSummary) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = vec!["cell".into(), "folder".into()];
    header.extend(s.sweep.axes.iter().map(|a| a.key.clone()));
    header.extend(
        [
            "generations",
            "generalist_first_scoring_gen_median",
            "generalist_first_scoring_gen_all_runs",
            "generalist_runs_scoring",
            "final_best_generalist_mean",
            "final_best_dropper_mean",
            "final_best_collector_mean",
            "generalist_pairs_mean",
            "dropper_collector_pairs_mean",
            "mean_difference",
            "ci95_low",
            "ci95_high",
            "mann_whitney_u",
            "p_value",
            "p_holm",
            "a12",
            "verdict",
        ]
        .map(String::from),
    );
    w.write_record(&header).expect("in-memory csv");
    for c in &s.cells {
        let fb = |r: Role| {
            c.final_best
                .iter()
                .find(|f| f.behaviour == r)
                .map(|f| f.mean.to_string())
                .unwrap_or_default()
        };
        let cmp = &c.comparison;
        let mut row: Vec<String> = vec![c.cell.to_string(), c.folder.clone()];
        row.extend(c.values.iter().map(|(_, v)| v.clone()));
        row.extend([
            c.generations.to_string(),
            opt(c.generalist_first_scoring_median),
            opt(c.generalist_first_scoring_all),
            format!(
                "{}/{}",
                c.generalist_first_scoring.iter().flatten().count(),
                c.generalist_first_scoring.len()
            ),
            fb(Role::Generalist),
            fb(Role::Dropper),
            fb(Role::Collector),
            cmp.a.mean.to_string(),
            cmp.b.mean.to_string(),
            cmp.mean_difference.to_string(),
            cmp.ci95[0].to_string(),
            cmp.ci95[1].to_string(),
            cmp.mann_whitney.u_x.to_string(),
            cmp.mann_whitney.p_value.to_string(),
            cmp.p_holm.to_string(),
            cmp.a12.to_string(),
            c.verdict.clone(),
        ]);
        w.write_record(&row).expect("in-memory csv");
    }
    String::from_utf8(w.into_inner().expect("in-memory csv")).expect("csv is UTF-8")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_scoring_generation_is_the_start_of_the_last_scoring_stretch() {
        assert_eq!(first_scoring_generation(&[0., 1., 0., 2., 3.]), Some(3));
        assert_eq!(first_scoring_generation(&[1., 1., 2.]), Some(0));
        assert_eq!(first_scoring_generation(&[1., 2., 0.]), None);
        assert_eq!(first_scoring_generation(&[]), None);
    }

    #[test]
    fn censored_median_counts_never_as_latest() {
        assert_eq!(censored_median(&[Some(4), Some(2), Some(9)]), Some(4.0));
        assert_eq!(censored_median(&[Some(4), None, Some(2)]), Some(4.0));
        assert_eq!(censored_median(&[Some(4), None, None]), None);
        assert_eq!(
            censored_median(&[Some(1), Some(3), Some(5), Some(7)]),
            Some(4.0)
        );
        assert_eq!(censored_median(&[]), None);
    }
}
