//! The `budget` protocol: does specialisation pay off when the evaluation budget grows?
//!
//! For every budget B of a list, each behaviour gets K runs: the generalist spends B, the
//! dropper F·B and the collector (1 − F)·B. A budget counts genome evaluations
//! ([`Unit::Evaluations`]) or simulated robot-seconds ([`Unit::SimSeconds`]: an
//! evaluation costs its behaviour's `eval_time`, so specialists get more evaluations for
//! the same share). The population stays at `evolution.population`; a share buys
//! ⌊share / (population × cost)⌋ generations, at least 1 ([`allocate`]).
//!
//! A run's generations do not depend on how many follow, so the best genome of generation
//! g of a long run is exactly the final best of a run of g generations with the same seed.
//! By default each run is therefore evolved once, to the largest budget, and every budget
//! cell post-evaluates the snapshot at its generation count: cells share runs. With
//! `independent`, every cell evolves fresh runs (run numbers (cell index)·K + k, so no two
//! cells share a run).
//!
//! ```text
//! DIR/config.toml, DIR/budget.json         configuration; plan and per-cell allocations
//! DIR/evolution/<behaviour>/run-<k>/       shared runs (evolved to the largest budget)
//! DIR/cells/budget-<B>/evolution/…         the runs of one cell (with `independent`)
//! DIR/cells/budget-<B>/posteval/           selection.csv, scores.csv of the cell
//! DIR/cells/budget-<B>/posteval.json       the cell's commit: seals of its genomes and files
//! DIR/budget.csv                           one row per (budget, team) and (budget, run)
//! DIR/summary.md, DIR/summary.json         per-budget tests, Holm-corrected, conclusion
//! DIR/figures/budget.{png,svg}             team score against budget
//! DIR/figures/budget-fitness.{png,svg}     best fitness against evaluations used (a panel per behaviour)
//! ```
//! (the last four are written by [`crate::report::budget`]).
//!
//! On resume every run is checked as `reproduce` checks them ([`run::verify`]; a changed
//! derived file is rebuilt, the snapshot fitness comes from the sealed history), and a
//! cell's post-evaluation is read back only if `posteval.json` seals exactly its files and
//! the genomes it evaluated; otherwise it is computed again (and said).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use evo::Genome;
use serde::{Deserialize, Serialize};
use sim::{Pose, Role};

use super::budget_answer::{self, Answer, CellTeams};
use super::posteval::{self, Cell, Genomes, TeamSummary};
use super::{Evaluators, Progress, RunJob, StudyError};
use crate::config::Setup;
use crate::files::{self, Seal};
use crate::post_eval::TrialScore;
use crate::run::{self, RunSpec};
use crate::stats::Describe;

/// Budgets of `atta budget` without `--budgets`, in genome evaluations (with
/// `--unit sim-seconds` they are multiplied by the generalist's evaluation time, so the
/// generalist gets the same evaluations in both units).
pub const DEFAULT_BUDGETS: [u64; 5] = [1000, 2000, 5000, 10000, 20000];

/// What a budget counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Unit {
    /// Genome evaluations (one evaluation = one episode of one genome).
    Evaluations,
    /// Simulated robot-seconds (an evaluation costs its behaviour's `eval_time`).
    SimSeconds,
}

impl Unit {
    /// Name as on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Unit::Evaluations => "evaluations",
            Unit::SimSeconds => "sim-seconds",
        }
    }

    /// What one evaluation of `role` costs in this unit.
    pub fn cost(self, setup: &Setup, role: Role) -> f64 {
        match self {
            Unit::Evaluations => 1.0,
            Unit::SimSeconds => setup.behaviour(role).params.eval_time,
        }
    }

    /// What one evaluation of a coevolution run's member costs in this unit: one
    /// evaluation, or the pair's two robots for `coevolution.eval_time`.
    pub fn pair_cost(self, setup: &Setup) -> f64 {
        match self {
            Unit::Evaluations => 1.0,
            Unit::SimSeconds => 2.0 * setup.config.coevolution.eval_time,
        }
    }
}

/// The design of a budget study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// Budgets, increasing, in `unit`.
    pub budgets: Vec<u64>,
    /// What a budget counts.
    pub unit: Unit,
    /// Dropper's share F of a budget (the collector gets 1 − F).
    pub split: f64,
    /// Runs per behaviour and budget cell.
    pub runs: usize,
    /// Fresh runs per cell instead of snapshots of shared runs.
    pub independent: bool,
    /// Both accountings from one study: `budgets` count evaluations, and the same runs
    /// also answer in simulated robot-seconds at the budgets times the generalist's
    /// `eval_time` ([`Plan::sim_seconds`]). Absent in a single-accounting plan.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub both: bool,
    /// Candidates per role of the best pair: the top `candidates` dropper and collector
    /// runs by single-robot selection fitness are re-evaluated as pairs on their own
    /// selection trials and the pair with the best mean is picked
    /// ([`posteval::reevaluate_pairs`]). 1: the pick of the single-robot fitness alone
    /// (absent from budget.json, as in studies made before candidates existed).
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub candidates: usize,
}

fn one() -> usize {
    1
}

fn is_one(k: &usize) -> bool {
    *k == 1
}

/// Candidates per role of the best pair's re-evaluation without `--candidates`.
pub const DEFAULT_CANDIDATES: usize = 3;

/// Selection trials of each candidate pair of the best pair's re-evaluation: as many as
/// its test trials (`posteval.trials`), on trial streams of their own
/// ([`posteval::PAIR_SELECTION_TRIAL0`]).
pub fn pair_selection_trials(setup: &Setup) -> usize {
    setup.config.posteval.trials
}

impl Plan {
    /// Checks the plan: budgets positive and strictly increasing, 0 < F < 1, K ≥ 1.
    pub fn check(&self) -> Result<(), StudyError> {
        let bad = |m: String| Err(StudyError::Invalid(m));
        if self.budgets.is_empty() {
            return bad("--budgets: give at least one budget".into());
        }
        if self.budgets[0] == 0 || self.budgets.windows(2).any(|w| w[0] >= w[1]) {
            return bad(format!(
                "--budgets must be positive and strictly increasing, got {:?}",
                self.budgets
            ));
        }
        if !(self.split > 0.0 && self.split < 1.0) {
            return bad(format!(
                "--split must be strictly between 0 and 1 (the dropper's share), got {}",
                self.split
            ));
        }
        if self.runs == 0 {
            return bad("--runs must be at least 1".into());
        }
        if self.candidates == 0 {
            return bad(
                "--candidates must be at least 1 (1: the best pair by single-robot fitness alone)"
                    .into(),
            );
        }
        if self.both && self.unit != Unit::Evaluations {
            return bad("--unit both: the budgets count evaluations (the sim-seconds budgets follow from them)".into());
        }
        Ok(())
    }

    /// The study's accountings: the plan itself (single accounting), or with `both` the
    /// evaluations plan and its [`Plan::sim_seconds`] twin.
    pub fn accountings(&self, setup: &Setup) -> Vec<Plan> {
        if self.both {
            let own = Plan {
                both: false,
                ..self.clone()
            };
            vec![own, self.sim_seconds(setup)]
        } else {
            vec![self.clone()]
        }
    }

    /// The sim-seconds twin of an evaluations plan: every budget times the generalist's
    /// `eval_time`, so the generalist gets the same evaluations (the same runs and
    /// snapshots) in both accountings and each specialist its cheaper episodes' worth.
    pub fn sim_seconds(&self, setup: &Setup) -> Plan {
        let scale = Unit::SimSeconds.cost(setup, Role::Generalist);
        Plan {
            budgets: self
                .budgets
                .iter()
                .map(|&b| (b as f64 * scale).round() as u64)
                .collect(),
            unit: Unit::SimSeconds,
            both: false,
            ..self.clone()
        }
    }

    /// Folder of the cells of this (single-accounting) plan inside a study of `both`:
    /// the evaluations cells at `DIR/cells/budget-B`, the sim-seconds twin's at
    /// `DIR/cells/sim-seconds/budget-B`.
    fn cells_base(&self, dir: &Path, both: bool) -> PathBuf {
        if both && self.unit == Unit::SimSeconds {
            dir.join("cells").join("sim-seconds")
        } else {
            dir.join("cells")
        }
    }
}

/// What one behaviour gets of one budget.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Allocation {
    /// Behaviour.
    pub behaviour: Role,
    /// Its share of the budget, in the budget's unit.
    pub share: f64,
    /// Generations: ⌊share / (population × cost)⌋, at least 1.
    pub generations: usize,
    /// Evaluations actually used: generations × population.
    pub evaluations: u64,
    /// The same in the budget's unit.
    pub used: f64,
    /// Whether rounding made `used` differ from `share`.
    pub rounded: bool,
}

/// What a study's coevolution runs get of one budget (with `coevolution.enabled`): the
/// coevolved pair gets the whole budget, as the generalist does and as the dropper and
/// collector do together; a generation of its two populations costs
/// 2 × `evolution.population` member evaluations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairAllocation {
    /// The pair's share of the budget (all of it), in the budget's unit.
    pub share: f64,
    /// Generations of both populations: ⌊share / (2 × population × cost)⌋, at least 1.
    pub generations: usize,
    /// Member evaluations used by both populations: generations × 2 × population.
    pub evaluations: u64,
    /// The same in the budget's unit ([`Unit::pair_cost`] each).
    pub used: f64,
    /// Whether rounding made `used` differ from `share`.
    pub rounded: bool,
}

/// What the coevolution runs get of `budget` (`None` without `coevolution.enabled`).
pub fn allocate_coevolution(setup: &Setup, plan: &Plan, budget: u64) -> Option<PairAllocation> {
    if !setup.config.coevolution.enabled {
        return None;
    }
    let per_generation = 2 * setup.ea.evaluations_per_generation();
    let share = budget as f64;
    let cost = plan.unit.pair_cost(setup);
    let generations = ((share / (per_generation as f64 * cost) + 1e-9).floor() as usize).max(1);
    let evaluations = (generations * per_generation) as u64;
    let used = evaluations as f64 * cost;
    Some(PairAllocation {
        share,
        generations,
        evaluations,
        used,
        rounded: (used - share).abs() > 1e-9 * share.max(1.0),
    })
}

/// What each behaviour (in [`Role::ALL`] order) gets of `budget`.
pub fn allocate(setup: &Setup, plan: &Plan, budget: u64) -> Vec<Allocation> {
    let pop = setup.ea.evaluations_per_generation() as f64;
    Role::ALL
        .iter()
        .map(|&role| {
            let fraction = match role {
                Role::Generalist => 1.0,
                Role::Dropper => plan.split,
                Role::Collector => 1.0 - plan.split,
            };
            let share = budget as f64 * fraction;
            let cost = plan.unit.cost(setup, role);
            let generations = ((share / (pop * cost) + 1e-9).floor() as usize).max(1);
            let evaluations = (generations * setup.ea.evaluations_per_generation()) as u64;
            let used = evaluations as f64 * cost;
            Allocation {
                behaviour: role,
                share,
                generations,
                evaluations,
                used,
                rounded: (used - share).abs() > 1e-9 * share.max(1.0),
            }
        })
        .collect()
}

/// One line per (budget, behaviour) whose share is not a whole number of generations.
pub fn rounding_notes(setup: &Setup, plan: &Plan) -> Vec<String> {
    let unit = plan.unit.name();
    let mut out = Vec::new();
    for &b in &plan.budgets {
        for a in allocate(setup, plan, b) {
            if a.rounded {
                let used = match plan.unit {
                    Unit::Evaluations => format!("{} evaluations", a.evaluations),
                    Unit::SimSeconds => {
                        format!("{} evaluations = {} {unit}", a.evaluations, a.used)
                    }
                };
                out.push(format!(
                    "budget {b} {unit}: the {} share of {} {unit} buys {} generation(s) of {} ({used}, rounded {})",
                    a.behaviour,
                    a.share,
                    a.generations,
                    setup.ea.evaluations_per_generation(),
                    if a.used < a.share { "down" } else { "up to the minimum of one generation" }
                ));
            }
        }
        if let Some(a) = allocate_coevolution(setup, plan, b).filter(|a| a.rounded) {
            out.push(format!(
                "budget {b} {unit}: the coevolution runs' share of {} {unit} buys {} generation(s) of 2 × {} member evaluations ({} evaluations = {} {unit}, rounded {})",
                a.share,
                a.generations,
                setup.ea.evaluations_per_generation(),
                a.evaluations,
                a.used,
                if a.used < a.share { "down" } else { "up to the minimum of one generation" }
            ));
        }
    }
    out
}

/// One budget cell of `budget.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CellPlan {
    /// Budget.
    pub budget: u64,
    /// Per behaviour.
    pub allocations: Vec<Allocation>,
    /// The coevolution runs' (with `coevolution.enabled`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coevolution: Option<PairAllocation>,
}

/// `budget.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BudgetManifest {
    /// atta version.
    pub atta_version: String,
    /// Master seed.
    pub seed: u64,
    /// The design.
    pub plan: Plan,
    /// Allocations per budget.
    pub cells: Vec<CellPlan>,
    /// Allocations per budget of the sim-seconds accounting (with `plan.both`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sim_seconds_cells: Vec<CellPlan>,
}

/// Folder of the cell of `budget`.
pub fn cell_dir(dir: &Path, budget: u64) -> PathBuf {
    dir.join("cells").join(format!("budget-{budget}"))
}

fn setup_with(setup: &Setup, generations: usize) -> Result<Setup, StudyError> {
    let mut c = setup.config.clone();
    c.evolution.generations = generations;
    Ok(c.validate("budget study", None)?)
}

/// Where the runs of a cell are and which generation each behaviour's snapshot is.
struct CellRuns {
    /// Per behaviour (Role::ALL order): the K run folders and the generation count.
    runs: Vec<(Role, Vec<PathBuf>, usize)>,
    /// With coevolution: the K coevolution runs' (dropper, collector) population folders
    /// and their generation count.
    coevolved: Option<(Vec<[PathBuf; 2]>, usize)>,
}

/// The two populations of coevolution run `run` below `dir` (dropper, collector).
fn coevolved_dirs(dir: &Path, run: u64, seed: u64) -> [PathBuf; 2] {
    run::coevolved_specs(run, seed).map(|spec| super::spec_dir(dir, &spec))
}

/// The runs of cell `ci` of `plan` (one accounting of `study`): with `independent` they
/// live in the study's (evaluations) cell of the same index, shared by both accountings.
fn cell_runs(setup: &Setup, study: &Plan, plan: &Plan, dir: &Path, ci: usize) -> CellRuns {
    let b = plan.budgets[ci];
    let base = if plan.independent {
        cell_dir(dir, study.budgets[ci])
    } else {
        dir.to_path_buf()
    };
    let runs = allocate(setup, plan, b)
        .into_iter()
        .map(|a| {
            let dirs = (1..=plan.runs as u64)
                .map(|k| super::run_dir(&base, a.behaviour, k))
                .collect();
            (a.behaviour, dirs, a.generations)
        })
        .collect();
    let coevolved = allocate_coevolution(setup, plan, b).map(|a| {
        let dirs = (1..=plan.runs as u64)
            .map(|k| coevolved_dirs(&base, k, 0))
            .collect();
        (dirs, a.generations)
    });
    CellRuns { runs, coevolved }
}

/// The runs to evolve, in order.
pub fn jobs(setup: &Setup, plan: &Plan, dir: &Path) -> Result<Vec<RunJob>, StudyError> {
    let seed = setup.config.study.seed;
    let k = plan.runs as u64;
    let mut out = Vec::new();
    let accountings = plan.accountings(setup);
    // Generations of `role` (Role::ALL index) at cell `ci`: the most any accounting needs
    // (each accounting post-evaluates its own snapshot of the same run).
    let most_at = |ci: usize, i: usize| {
        accountings
            .iter()
            .map(|p| allocate(setup, p, p.budgets[ci])[i].generations)
            .max()
            .unwrap_or(1)
    };
    // The coevolution runs' generations at cell `ci`, the most any accounting needs.
    let pair_most_at = |ci: usize| {
        accountings
            .iter()
            .filter_map(|p| allocate_coevolution(setup, p, p.budgets[ci]))
            .map(|a| a.generations)
            .max()
    };
    // Coevolution run `run` (folder number `folder`) below `base`: its two populations,
    // dropper first (evolved together, [`super::evolve_runs`]).
    let pair = |base: &Path, folder: u64, run: u64, s: &Setup| {
        run::coevolved_specs(run, seed).map(|spec| RunJob {
            dir: super::spec_dir(
                base,
                &RunSpec {
                    run: folder,
                    ..spec
                },
            ),
            spec,
            setup: s.clone(),
        })
    };
    if plan.independent {
        for (ci, &b) in plan.budgets.iter().enumerate() {
            for (i, a) in allocate(setup, plan, b).into_iter().enumerate() {
                let s = setup_with(setup, most_at(ci, i))?;
                for r in 1..=k {
                    out.push(RunJob {
                        spec: RunSpec::new(a.behaviour, ci as u64 * k + r, seed),
                        dir: super::run_dir(&cell_dir(dir, b), a.behaviour, r),
                        setup: s.clone(),
                    });
                }
            }
            if let Some(g) = pair_most_at(ci) {
                let s = setup_with(setup, g)?;
                for r in 1..=k {
                    out.extend(pair(&cell_dir(dir, b), r, ci as u64 * k + r, &s));
                }
            }
        }
    } else {
        for (i, &role) in Role::ALL.iter().enumerate() {
            let most = (0..plan.budgets.len())
                .map(|ci| most_at(ci, i))
                .max()
                .unwrap_or(1);
            let s = setup_with(setup, most)?;
            for r in 1..=k {
                out.push(RunJob {
                    spec: RunSpec::new(role, r, seed),
                    dir: super::run_dir(dir, role, r),
                    setup: s.clone(),
                });
            }
        }
        if let Some(most) = (0..plan.budgets.len()).filter_map(pair_most_at).max() {
            let s = setup_with(setup, most)?;
            for r in 1..=k {
                out.extend(pair(dir, r, r, &s));
            }
        }
    }
    Ok(out)
}

/// How many array cells a budget study has ([`describe_cells`]).
pub fn array_cell_count(setup: &Setup, plan: &Plan) -> Result<usize, StudyError> {
    Ok(array_cells(jobs(setup, plan, Path::new(""))?).len())
}

/// The array cells of a budget study: one per evolutionary run, in [`jobs`] order, a
/// coevolution run's two populations being one cell (they are evolved together).
fn array_cells(jobs: Vec<RunJob>) -> Vec<Vec<RunJob>> {
    let mut out: Vec<Vec<RunJob>> = Vec::new();
    for j in jobs {
        match out.last_mut() {
            Some(g)
                if g.len() == 1
                    && g[0].spec.coevolved
                    && j.spec.coevolved
                    && g[0].spec.run == j.spec.run =>
            {
                g.push(j)
            }
            _ => out.push(vec![j]),
        }
    }
    out
}

/// The manifest of a plan.
pub fn manifest(setup: &Setup, plan: &Plan) -> BudgetManifest {
    BudgetManifest {
        atta_version: env!("CARGO_PKG_VERSION").into(),
        seed: setup.config.study.seed,
        plan: plan.clone(),
        cells: plan
            .budgets
            .iter()
            .map(|&b| CellPlan {
                budget: b,
                allocations: allocate(setup, plan, b),
                coevolution: allocate_coevolution(setup, plan, b),
            })
            .collect(),
        sim_seconds_cells: if plan.both {
            let twin = plan.sim_seconds(setup);
            twin.budgets
                .iter()
                .map(|&b| CellPlan {
                    budget: b,
                    allocations: allocate(setup, &twin, b),
                    coevolution: allocate_coevolution(setup, &twin, b),
                })
                .collect()
        } else {
            Vec::new()
        },
    }
}

/// Work units of the whole study.
pub fn units(setup: &Setup, plan: &Plan, dir: &Path) -> Result<u64, StudyError> {
    Ok(super::evolution_units(&jobs(setup, plan, dir)?) + posteval_units(setup, plan))
}

/// Work units of the post-evaluation of every cell of every accounting.
fn posteval_units(setup: &Setup, plan: &Plan) -> u64 {
    plan.accountings(setup).len() as u64 * plan.budgets.len() as u64 * cell_units(setup, plan)
}

/// Work units of one cell's post-evaluation: [`posteval::units`] and the best pair's
/// re-evaluation (with more than one candidate).
fn cell_units(setup: &Setup, plan: &Plan) -> u64 {
    posteval::units(setup, plan.runs)
        + if plan.candidates > 1 {
            posteval::reevaluation_units(
                setup,
                plan.runs,
                plan.candidates,
                pair_selection_trials(setup),
            )
        } else {
            0
        }
}

/// The results of one budget cell.
#[derive(Clone, Debug, Serialize)]
pub struct CellResult {
    /// Budget.
    pub budget: u64,
    /// What each behaviour got.
    pub allocations: Vec<Allocation>,
    /// Best fitness of each run's snapshot, per behaviour (Role::ALL order).
    pub snapshot_fitness: Vec<Vec<f64>>,
    /// What the coevolution runs got (with `coevolution.enabled`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coevolution: Option<PairAllocation>,
    /// Best fitness of each coevolution run's snapshot: the dropper populations', then
    /// the collector populations' (empty without coevolution).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub coevolved_fitness: Vec<Vec<f64>>,
    /// Best pair of the cell.
    pub best_pair: String,
    /// The cell's teams.
    #[serde(skip)]
    pub teams: Vec<TeamSummary>,
    /// Selection fitness of the dropper and the collector runs (which picked the best
    /// pair).
    #[serde(skip)]
    pub selection: (Vec<f64>, Vec<f64>),
    /// The re-evaluation of the best pair's candidates (with `plan.candidates` > 1).
    #[serde(skip)]
    pub reevaluation: Option<posteval::Reevaluation>,
}

/// Everything a budget study found (`summary.json`).
#[derive(Clone, Debug, Serialize)]
pub struct BudgetResults {
    /// Master seed.
    pub seed: u64,
    /// The design.
    pub plan: Plan,
    /// Population size.
    pub population: usize,
    /// Per budget.
    pub cells: Vec<CellResult>,
    /// What the specialists get against the generalist in both accountings.
    pub accounting: Accounting,
    /// The answer: per-budget tests, break-even budgets and cost ratios, catch-up
    /// ([`budget_answer`]).
    pub answer: Answer,
    /// With both accountings (`plan.both`): the same runs answered in simulated
    /// robot-seconds (its own cells, tests, Holm families and break-even).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sim_seconds: Option<Box<BudgetResults>>,
}

impl BudgetResults {
    /// Every accounting's results: this one, then the sim-seconds twin if any.
    pub fn accountings(&self) -> Vec<&BudgetResults> {
        std::iter::once(self)
            .chain(self.sim_seconds.as_deref())
            .collect()
    }
}

/// What the dropper and the collector together get, relative to the generalist, at the
/// largest budget, counted in both accountings (whatever the study's unit).
#[derive(Clone, Debug, Serialize)]
pub struct Accounting {
    /// Specialists' evaluations / the generalist's.
    pub evaluations_ratio: f64,
    /// Specialists' simulated robot-seconds / the generalist's.
    pub sim_seconds_ratio: f64,
}

impl Accounting {
    /// Of the allocations of one budget (Role::ALL order).
    pub fn of(setup: &Setup, allocations: &[Allocation]) -> Accounting {
        let evals = |a: &Allocation| a.evaluations as f64;
        let secs =
            |a: &Allocation| a.evaluations as f64 * Unit::SimSeconds.cost(setup, a.behaviour);
        let (g, s) = allocations
            .split_first()
            .map_or((&[][..], &[][..]), |(g, s)| (std::slice::from_ref(g), s));
        let ratio = |f: &dyn Fn(&Allocation) -> f64| {
            s.iter().map(f).sum::<f64>() / g.iter().map(f).sum::<f64>()
        };
        Accounting {
            evaluations_ratio: ratio(&evals),
            sim_seconds_ratio: ratio(&secs),
        }
    }
}

fn read_genome(dir: &Path, generation: usize, len: usize) -> Result<Genome, StudyError> {
    let path = run::best_path(dir, generation);
    let text = std::fs::read_to_string(&path)
        .map_err(|e| StudyError::BadResult(path.clone(), e.to_string()))?;
    Genome::parse(&text, len).map_err(|e| StudyError::BadResult(path, e.to_string()))
}

/// The checked history of every run of the study, by folder ([`run::verify`]: manifest,
/// configuration, seals; the history from the sealed copy).
fn verified_histories(
    jobs: &[RunJob],
) -> Result<HashMap<PathBuf, Vec<evo::GenerationStats>>, StudyError> {
    jobs.iter()
        .map(|j| {
            Ok((
                j.dir.clone(),
                run::verify(&j.dir, &j.setup, &j.spec)?.history,
            ))
        })
        .collect()
}

/// Best fitness per behaviour (or population), per run.
type Fitness = Vec<Vec<f64>>;

/// The snapshot genomes of a cell (best of generation `generations − 1` of each run, whose
/// files [`verified_histories`] checked), their best fitness (from the checked history)
/// and that of the coevolution runs' populations (droppers, then collectors).
fn snapshots(
    setup: &Setup,
    runs: &CellRuns,
    histories: &HashMap<PathBuf, Vec<evo::GenerationStats>>,
) -> Result<(Genomes, Fitness, Fitness), StudyError> {
    let len = setup.layout.genome_len();
    let mut g = Genomes::default();
    let mut fitness = Vec::new();
    let best_of = |d: &PathBuf, gens: usize| {
        let h = histories
            .get(d)
            .ok_or_else(|| StudyError::BadResult(d.clone(), "not a run of this study".into()))?;
        h.get(gens - 1).map(|s| s.best).ok_or_else(|| {
            StudyError::BadResult(
                d.join("generations.csv"),
                format!("no generation {}", gens - 1),
            )
        })
    };
    for (role, dirs, gens) in &runs.runs {
        let genomes = dirs
            .iter()
            .map(|d| read_genome(d, gens - 1, len))
            .collect::<Result<Vec<_>, _>>()?;
        let f = dirs
            .iter()
            .map(|d| best_of(d, *gens))
            .collect::<Result<Vec<_>, StudyError>>()?;
        fitness.push(f);
        match role {
            Role::Generalist => g.generalist = genomes,
            Role::Dropper => g.dropper = genomes,
            Role::Collector => g.collector = genomes,
        }
    }
    let mut coevolved = Vec::new();
    if let Some((pairs, gens)) = &runs.coevolved {
        for [d, c] in pairs {
            g.coevolved.push([
                read_genome(d, gens - 1, len)?,
                read_genome(c, gens - 1, len)?,
            ]);
        }
        for i in 0..2 {
            coevolved.push(
                pairs
                    .iter()
                    .map(|p| best_of(&p[i], *gens))
                    .collect::<Result<Vec<_>, StudyError>>()?,
            );
        }
    }
    Ok((g, fitness, coevolved))
}

/// `posteval.json` of a budget cell (and of a sweep cell): the commit record of its
/// post-evaluation, written after `posteval/`. It seals the genomes evaluated (their
/// text, generalists, droppers, collectors in run order) and both result files.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellSeal {
    /// The snapshot genomes post-evaluated.
    pub genomes: Seal,
    /// `posteval/selection.csv`.
    pub selection_csv: Seal,
    /// `posteval/scores.csv`.
    pub scores_csv: Seal,
    /// `posteval/pair-selection.csv` (a budget cell whose best pair was re-evaluated).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pair_selection_csv: Option<Seal>,
}

/// File of a cell's best-pair re-evaluation, in its `posteval/`.
pub const PAIR_SELECTION_CSV: &str = "pair-selection.csv";

fn genomes_seal(g: &Genomes) -> Seal {
    let mut seal = Seal::default();
    for genome in g
        .generalist
        .iter()
        .chain(&g.dropper)
        .chain(&g.collector)
        .chain(g.coevolved.iter().flatten())
    {
        seal.extend(genome.to_text("").as_bytes());
    }
    seal
}

/// The seal of a cell folder's post-evaluation as it is on disk.
pub(crate) fn cell_seal(cdir: &Path, genomes: &Genomes) -> Option<CellSeal> {
    let seal = |name: &str| {
        std::fs::read(cdir.join("posteval").join(name))
            .ok()
            .map(|b| Seal::of(&b))
    };
    Some(CellSeal {
        genomes: genomes_seal(genomes),
        selection_csv: seal("selection.csv")?,
        scores_csv: seal("scores.csv")?,
        pair_selection_csv: seal(PAIR_SELECTION_CSV),
    })
}

/// Whether the cell's `posteval/` is what its `posteval.json` committed for `genomes`.
pub fn cell_is_committed(cdir: &Path, genomes: &Genomes) -> bool {
    let committed = std::fs::read(cdir.join("posteval.json"))
        .ok()
        .and_then(|b| serde_json::from_slice::<CellSeal>(&b).ok());
    committed.is_some() && committed == cell_seal(cdir, genomes)
}

/// Writes the cell's `posteval.json` sealing its `posteval/` as it is on disk now (the
/// commit of the cell's post-evaluation).
pub fn commit_cell(cdir: &Path, genomes: &Genomes) -> Result<(), StudyError> {
    let seal = cell_seal(cdir, genomes).ok_or_else(|| {
        StudyError::BadResult(
            cdir.join("posteval"),
            "cannot read back what was written".into(),
        )
    })?;
    files::write_atomic(&cdir.join("posteval.json"), &files::pretty_json(&seal))?;
    Ok(())
}

/// Reads a cell's post-evaluation back from its `selection.csv` and `scores.csv` (Rust
/// prints floats so that they parse back to the same bits).
pub(crate) fn load_cell(setup: &Setup, dir: &Path) -> Result<Cell, StudyError> {
    let read = |name: &str| -> Result<(PathBuf, Vec<Vec<String>>), StudyError> {
        let path = dir.join(name);
        let text = std::fs::read_to_string(&path)
            .map_err(|e| StudyError::BadResult(path.clone(), e.to_string()))?;
        let rows = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect();
        Ok((path, rows))
    };
    let num = |path: &Path, v: &str| -> Result<f64, StudyError> {
        v.parse()
            .map_err(|_| StudyError::BadResult(path.into(), format!("not a number: {v:?}")))
    };
    let (path, sel) = read("selection.csv")?;
    let (mut d, mut c) = (Vec::new(), Vec::new());
    let (mut bd, mut bc) = (0, 0);
    for r in &sel {
        if r.len() != 4 {
            return Err(StudyError::BadResult(path, "expected 4 columns".into()));
        }
        let (v, best) = (num(&path, &r[2])?, r[3] == "true");
        match r[0].as_str() {
            "dropper" => {
                if best {
                    bd = d.len();
                }
                d.push(v);
            }
            _ => {
                if best {
                    bc = c.len();
                }
                c.push(v);
            }
        }
    }
    let best_pair = crate::post_eval::specialist_name(setup, bd + 1, bc + 1);
    let (path, scores) = read("scores.csv")?;
    let mut rows = Vec::new();
    for r in &scores {
        // team, trial, score, then x, y, θ per robot.
        if r.len() < 3 || (r.len() - 3) % 3 != 0 {
            return Err(StudyError::BadResult(
                path,
                "expected team, trial, score and three start-pose columns per robot".into(),
            ));
        }
        let f: Vec<f64> = r[2..]
            .iter()
            .map(|v| num(&path, v))
            .collect::<Result<_, _>>()?;
        rows.push(TrialScore {
            team: r[0].clone(),
            trial: r[1]
                .parse()
                .map_err(|_| StudyError::BadResult(path.clone(), "bad trial".into()))?,
            score: f[0],
            starts: f[1..]
                .chunks_exact(3)
                .map(|p| Pose {
                    x: p[0],
                    y: p[1],
                    theta: p[2],
                })
                .collect(),
        });
    }
    let mut teams: Vec<TeamSummary> = Vec::new();
    for r in &rows {
        if teams.last().is_none_or(|t| t.team != r.team) {
            teams.push(TeamSummary {
                team: r.team.clone(),
                kind: posteval::team_kind(&r.team).into(),
                best_pair: r.team == best_pair,
                stats: Describe::of(&[]),
                scores: Vec::new(),
            });
        }
        if let Some(t) = teams.last_mut() {
            t.scores.push(r.score);
        }
    }
    for t in &mut teams {
        t.stats = Describe::of(&t.scores);
    }
    Ok(Cell {
        dropper_selection: d,
        collector_selection: c,
        best_pair,
        teams,
        rows,
    })
}

/// The whole budget study into `dir`: evolve (or resume) the runs, post-evaluate every
/// cell (cells already post-evaluated are read back), test per cell, Holm across cells.
/// The caller writes the report ([`crate::report::budget::write`]).
pub fn run(
    setup: &Setup,
    plan: &Plan,
    margin: f64,
    dir: &Path,
    resume: bool,
    evaluators: &mut dyn Evaluators,
    progress: &dyn Progress,
) -> Result<BudgetResults, StudyError> {
    plan.check()?;
    let _lock = prepare(setup, plan, dir, resume)?;
    progress.total(units(setup, plan, dir)?);
    super::evolve_runs(&jobs(setup, plan, dir)?, evaluators, progress)?;
    let results = post_evaluate_budgets(setup, plan, margin, dir, progress, evaluators);
    evaluators.finish();
    results
}

fn prepare(
    setup: &Setup,
    plan: &Plan,
    dir: &Path,
    resume: bool,
) -> Result<crate::files::FolderLock, StudyError> {
    super::prepare(setup, dir, resume, "budget.json", &manifest(setup, plan))
}

/// [`prepare`] for a folder that job-array tasks share ([`super::array::prepare_shared`]):
/// leftover temporary files are removed only in the study's own files, `figures/` and
/// each budget's `cells/budget-B/` and `posteval/` — never inside run folders, which
/// running tasks may be writing.
fn prepare_shared(
    setup: &Setup,
    plan: &Plan,
    dir: &Path,
) -> Result<crate::files::FolderLock, StudyError> {
    let mut own = vec![PathBuf::from("figures")];
    for p in plan.accountings(setup) {
        for &b in &p.budgets {
            let cell = p
                .cells_base(Path::new(""), plan.both)
                .join(format!("budget-{b}"));
            own.push(cell.join("posteval"));
            own.push(cell);
        }
    }
    super::array::prepare_shared(
        setup,
        dir,
        true,
        "budget.json",
        &manifest(setup, plan),
        &own,
    )
}

/// What the array cells of a budget study are, for messages: one per evolutionary run
/// (a coevolution run's two populations are one), numbered in the order [`jobs`] evolves
/// them ("the budget study has 6 array cells, one per evolutionary run: 1-2 generalist,
/// 3-4 dropper, 5-6 collector").
pub fn describe_cells(setup: &Setup, plan: &Plan) -> Result<String, StudyError> {
    let cells = array_cells(jobs(setup, plan, Path::new(""))?);
    let mut groups: Vec<(usize, usize, String)> = Vec::new();
    for (i, j) in cells.iter().map(|c| &c[0]).enumerate() {
        let what = if j.spec.coevolved {
            "coevolution".to_string()
        } else {
            j.spec.role.to_string()
        };
        let name = if plan.independent {
            let b = plan.budgets[((j.spec.run - 1) / plan.runs as u64) as usize];
            format!("{what} budget {b}")
        } else {
            what
        };
        match groups.last_mut() {
            Some(g) if g.2 == name => g.1 = i + 1,
            _ => groups.push((i + 1, i + 1, name)),
        }
    }
    let list: Vec<String> = groups
        .iter()
        .map(|(a, b, n)| {
            if a == b {
                format!("{a} {n}")
            } else {
                format!("{a}-{b} {n}")
            }
        })
        .collect();
    Ok(format!(
        "the budget study has {} array cells, one per evolutionary run: {}",
        cells.len(),
        list.join(", ")
    ))
}

/// Evolves (or resumes, with `resume`) only the runs numbered `selected` (1-based, in
/// [`jobs`] order: the array cells of a budget study, see [`describe_cells`]): one task of
/// a job array. The study folder is created or checked (other tasks may be doing the
/// same at the same moment) and then left unlocked: each run is written under its own
/// folder's lock. A run folder that has files needs `resume`. The post-evaluation of every
/// budget and the tables are [`merge`]'s, once every run is finished.
pub fn run_cells(
    setup: &Setup,
    plan: &Plan,
    dir: &Path,
    selected: &[usize],
    resume: bool,
    evaluators: &mut dyn Evaluators,
    progress: &dyn Progress,
) -> Result<(), StudyError> {
    plan.check()?;
    let _inside = super::array::join(|| prepare_shared(setup, plan, dir))?;
    let chosen: Vec<RunJob> = array_cells(jobs(setup, plan, dir)?)
        .into_iter()
        .enumerate()
        .filter(|(i, _)| selected.contains(&(i + 1)))
        .flat_map(|(_, j)| j)
        .collect();
    if !resume {
        if let Some(j) = chosen
            .iter()
            .find(|j| crate::files::is_non_empty_dir(&j.dir))
        {
            return Err(StudyError::Invalid(format!(
                "run folder {} exists and is not empty; pass --resume to continue it",
                j.dir.display()
            )));
        }
    }
    progress.total(super::evolution_units(&chosen));
    super::evolve_runs(&chosen, evaluators, progress)?;
    evaluators.finish();
    Ok(())
}

/// The post-evaluation of every budget and the study's results from runs evolved by the
/// tasks of a job array ([`run_cells`]): the same files as [`run`] in one process (the
/// caller writes the report). Refuses, listing them, while runs are not finished (not
/// started, locked by a running task, or short of their generations). Resumable: budgets
/// already post-evaluated are read back.
pub fn merge(
    setup: &Setup,
    plan: &Plan,
    margin: f64,
    dir: &Path,
    progress: &dyn Progress,
) -> Result<BudgetResults, StudyError> {
    plan.check()?;
    if !dir.join("budget.json").is_file() {
        return Err(StudyError::Invalid(format!(
            "cannot merge {}: not a budget study folder (no budget.json); evolve its runs with `atta budget … --cells I-J` first",
            dir.display()
        )));
    }
    let _lock = prepare_shared(setup, plan, dir)?;
    let cells = array_cells(jobs(setup, plan, dir)?);
    let mut missing = Vec::new();
    for (i, j) in cells
        .iter()
        .enumerate()
        .flat_map(|(i, c)| c.iter().map(move |j| (i, j)))
    {
        let why = if !crate::files::is_non_empty_dir(&j.dir) {
            Some("not started".to_string())
        } else {
            match crate::files::FolderLock::acquire(&j.dir) {
                Err(crate::files::FolderError::Busy { holder, .. }) => {
                    Some(format!("in progress: {holder}"))
                }
                Err(e) => return Err(e.into()),
                Ok(_lock) if !run::is_complete(&j.dir, &j.setup) => {
                    let done = run::read_generations(&j.dir).map_or(0, |h| h.len());
                    Some(format!("{done} of {} generations", j.setup.ea.generations))
                }
                Ok(_lock) => None,
            }
        };
        if let Some(why) = why {
            missing.push(super::array::Unfinished {
                cell: i + 1,
                folder: j
                    .dir
                    .strip_prefix(dir)
                    .unwrap_or(&j.dir)
                    .display()
                    .to_string(),
                why,
            });
        }
    }
    if !missing.is_empty() {
        return Err(super::array::refuse_merge(dir, cells.len(), &missing));
    }
    progress.total(posteval_units(setup, plan));
    post_evaluate_budgets(
        setup,
        plan,
        margin,
        dir,
        progress,
        &mut super::LocalEvaluators { threads: 0 },
    )
}

/// Post-evaluates every budget cell of every accounting of a study whose runs are
/// finished (cells already post-evaluated are read back), tests per cell, Holm across the
/// cells of each accounting.
fn post_evaluate_budgets(
    setup: &Setup,
    plan: &Plan,
    margin: f64,
    dir: &Path,
    progress: &dyn Progress,
    evaluators: &mut dyn Evaluators,
) -> Result<BudgetResults, StudyError> {
    // Every run checked like a resumed run: manifest, configuration and files.
    let histories = verified_histories(&jobs(setup, plan, dir)?)?;
    let mut out: Option<BudgetResults> = None;
    for p in plan.accountings(setup) {
        let r = post_evaluate_accounting(
            setup, plan, &p, margin, dir, &histories, progress, evaluators,
        )?;
        match out.as_mut() {
            // The first accounting's results carry the study's plan (`both` says a twin
            // follows).
            None => {
                out = Some(BudgetResults {
                    plan: plan.clone(),
                    ..r
                })
            }
            Some(first) => first.sim_seconds = Some(Box::new(r)),
        }
    }
    out.ok_or_else(|| StudyError::Invalid("a budget study needs an accounting".into()))
}

/// [`post_evaluate_budgets`] for one accounting `plan` of the study `study`.
#[allow(clippy::too_many_arguments)]
fn post_evaluate_accounting(
    setup: &Setup,
    study: &Plan,
    plan: &Plan,
    margin: f64,
    dir: &Path,
    histories: &HashMap<PathBuf, Vec<evo::GenerationStats>>,
    progress: &dyn Progress,
    evaluators: &mut dyn Evaluators,
) -> Result<BudgetResults, StudyError> {
    let seed = setup.config.study.seed;
    let unit = plan.unit.name();
    let base = plan.cells_base(dir, study.both);
    let mut cells = Vec::new();
    for (ci, &b) in plan.budgets.iter().enumerate() {
        let runs = cell_runs(setup, study, plan, dir, ci);
        let (genomes, snapshot_fitness, coevolved_fitness) = snapshots(setup, &runs, histories)?;
        let cdir = base.join(format!("budget-{b}"));
        let pdir = cdir.join("posteval");
        // One accounting keeps the messages of a single-accounting study.
        let name = if study.both {
            format!("budget {b} {unit}")
        } else {
            format!("budget {b}")
        };
        let reevaluated = plan.candidates > 1;
        let committed = cell_is_committed(&cdir, &genomes)
            && pdir.join(PAIR_SELECTION_CSV).is_file() == reevaluated;
        let (mut cell, reevaluation) = if committed {
            progress.skip(cell_units(setup, plan));
            let cell = load_cell(setup, &pdir)?;
            let r = posteval::read_reevaluation(&pdir.join(PAIR_SELECTION_CSV))?;
            (cell, r)
        } else {
            if pdir.join("scores.csv").is_file() {
                progress.note(&format!(
                    "{name}: {} is not what its post-evaluation committed (posteval.json); computing it again",
                    pdir.display()
                ));
            }
            progress.message(&format!("{name}: post-evaluation"));
            let mut trials = evaluators.trials(setup, seed)?;
            let cell = posteval::post_evaluate_on(
                setup,
                &genomes,
                seed,
                &name,
                progress,
                trials.as_deref_mut().map(|e| e as &mut dyn evo::Evaluator),
            )?;
            let r = if reevaluated {
                Some(posteval::reevaluate_pairs(
                    setup,
                    &genomes,
                    (&cell.dropper_selection, &cell.collector_selection),
                    plan.candidates,
                    pair_selection_trials(setup),
                    seed,
                    &name,
                    progress,
                    trials.as_deref_mut().map(|e| e as &mut dyn evo::Evaluator),
                )?)
            } else {
                None
            };
            posteval::write_cell(&pdir, &cell)?;
            let pair_csv = pdir.join(PAIR_SELECTION_CSV);
            match &r {
                Some(r) => {
                    files::write_atomic(&pair_csv, posteval::reevaluation_csv(setup, r).as_bytes())?
                }
                None => {
                    if pair_csv.is_file() {
                        std::fs::remove_file(&pair_csv)
                            .map_err(|e| StudyError::BadResult(pair_csv.clone(), e.to_string()))?;
                    }
                }
            }
            commit_cell(&cdir, &genomes)?;
            (cell, r)
        };
        // The re-evaluated pick replaces the single-robot one.
        if let Some((d, c)) = reevaluation.as_ref().and_then(|r| r.pick()) {
            cell.best_pair = crate::post_eval::specialist_name(setup, d + 1, c + 1);
            for t in &mut cell.teams {
                t.best_pair = t.team == cell.best_pair;
            }
        }
        cells.push(CellResult {
            budget: b,
            allocations: allocate(setup, plan, b),
            snapshot_fitness,
            coevolution: allocate_coevolution(setup, plan, b),
            coevolved_fitness,
            best_pair: cell.best_pair,
            teams: cell.teams,
            selection: (cell.dropper_selection, cell.collector_selection),
            reevaluation,
        });
    }
    let teams: Vec<CellTeams<'_>> = cells
        .iter()
        .map(|c| CellTeams {
            budget: c.budget,
            teams: &c.teams,
            selection: Some((&c.selection.0, &c.selection.1)),
            reevaluation: c.reevaluation.as_ref(),
        })
        .collect();
    let answer = budget_answer::answer(&teams, margin, plan.independent, seed);
    let accounting = Accounting::of(setup, cells.last().map_or(&[][..], |c| &c.allocations[..]));
    Ok(BudgetResults {
        seed,
        plan: plan.clone(),
        population: setup.ea.population,
        cells,
        accounting,
        answer,
        sim_seconds: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup(population: usize) -> Setup {
        let mut c = crate::Config::default();
        c.evolution.population = population;
        c.validate("test", None).unwrap()
    }

    fn plan(budgets: &[u64], unit: Unit, split: f64) -> Plan {
        Plan {
            budgets: budgets.to_vec(),
            unit,
            split,
            runs: 2,
            independent: false,
            both: false,
            candidates: 1,
        }
    }

    fn generations(s: &Setup, p: &Plan, b: u64) -> Vec<usize> {
        allocate(s, p, b).iter().map(|a| a.generations).collect()
    }

    #[test]
    fn evaluation_budgets_give_generations_per_behaviour() {
        let s = setup(100);
        let p = plan(&[1000, 2000, 5000, 10000, 20000], Unit::Evaluations, 0.5);
        assert_eq!(generations(&s, &p, 1000), [10, 5, 5]);
        assert_eq!(generations(&s, &p, 20000), [200, 100, 100]);
        // F = 0.25: the dropper gets a quarter, the collector three quarters.
        let q = plan(&[10000], Unit::Evaluations, 0.25);
        assert_eq!(generations(&s, &q, 10000), [100, 25, 75]);
        let a = allocate(&s, &q, 10000);
        assert_eq!(
            (a[1].share, a[1].evaluations, a[1].rounded),
            (2500.0, 2500, false)
        );
        assert!(rounding_notes(&s, &q).is_empty());
    }

    #[test]
    fn reevaluations_count_against_the_budget() {
        // Population 100 plus 5 candidates × 2 fresh trials: 110 evaluations a generation.
        let mut c = crate::Config::default();
        c.evolution.reevaluate = 2;
        let s = c.validate("test", None).unwrap();
        assert_eq!(s.ea.evaluations_per_generation(), 110);
        let p = plan(&[2200], Unit::Evaluations, 0.5);
        assert_eq!(generations(&s, &p, 2200), [20, 10, 10]);
        let a = allocate(&s, &p, 2200);
        assert_eq!((a[0].evaluations, a[1].evaluations), (2200, 1100));
        // In simulated seconds each fresh trial costs its behaviour's evaluation time.
        let t = plan(&[264_000], Unit::SimSeconds, 0.5);
        assert_eq!(generations(&s, &t, 264_000), [10, 20, 20]);
    }

    #[test]
    fn sim_second_budgets_give_specialists_four_times_the_evaluations() {
        // Generalist evaluations cost 240 s, specialist ones 60 s (the defaults).
        let s = setup(100);
        let p = plan(&[2_400_000], Unit::SimSeconds, 0.5);
        assert_eq!(generations(&s, &p, 2_400_000), [100, 200, 200]);
        let a = allocate(&s, &p, 2_400_000);
        assert_eq!((a[0].evaluations, a[1].evaluations), (10_000, 20_000));
        assert_eq!((a[0].used, a[2].used), (2_400_000.0, 1_200_000.0));
        assert!(a.iter().all(|a| !a.rounded));
    }

    #[test]
    fn rounding_is_down_to_whole_generations_at_least_one_and_said() {
        let s = setup(100);
        let p = plan(&[1050, 150], Unit::Evaluations, 0.5);
        // 1050 → 10 generations (1000 evaluations); 525 → 5 (500).
        assert_eq!(generations(&s, &p, 1050), [10, 5, 5]);
        // 150 → 1; 75 → below one generation: still 1 (rounded up to the minimum).
        assert_eq!(generations(&s, &p, 150), [1, 1, 1]);
        let notes = rounding_notes(&s, &p);
        assert_eq!(notes.len(), 6, "{notes:?}");
        assert!(notes[0].contains("budget 1050 evaluations: the generalist share of 1050 evaluations buys 10 generation(s) of 100 (1000 evaluations, rounded down)"), "{}", notes[0]);
        assert!(
            notes[4].contains("dropper share of 75 evaluations buys 1 generation(s)")
                && notes[4].contains("rounded up"),
            "{}",
            notes[4]
        );
        let t = plan(&[1000], Unit::SimSeconds, 0.5);
        assert_eq!(generations(&s, &t, 30_000), [1, 2, 2]);
        let notes = rounding_notes(&s, &plan(&[30_000], Unit::SimSeconds, 0.5));
        assert!(
            notes[0].contains("(100 evaluations = 24000 sim-seconds, rounded down)"),
            "{notes:?}"
        );
    }

    #[test]
    fn coevolution_runs_get_the_whole_budget_at_two_member_evaluations_per_pair() {
        let mut c = crate::Config::default();
        c.evolution.population = 10;
        c.coevolution.enabled = true;
        let s = c.validate("test", None).unwrap();
        assert_eq!(
            allocate_coevolution(&setup(10), &plan(&[100], Unit::Evaluations, 0.5), 100),
            None
        );
        // Evaluations: a generation of both populations is 2 × 10 member evaluations.
        let p = plan(&[100, 400], Unit::Evaluations, 0.5);
        let a = allocate_coevolution(&s, &p, 400).unwrap();
        assert_eq!(
            (a.share, a.generations, a.evaluations, a.used),
            (400.0, 20, 400, 400.0)
        );
        assert!(!a.rounded);
        // Sim-seconds: each member evaluation is two robots for 240 s (480 robot-seconds).
        let t = plan(&[96_000, 1000], Unit::SimSeconds, 0.5);
        let a = allocate_coevolution(&s, &t, 96_000).unwrap();
        assert_eq!((a.generations, a.evaluations, a.used), (10, 200, 96_000.0));
        let a = allocate_coevolution(&s, &t, 1000).unwrap();
        assert_eq!((a.generations, a.rounded), (1, true));
        let notes = rounding_notes(&s, &t);
        assert!(
            notes.iter().any(|n| n.contains("budget 1000 sim-seconds: the coevolution runs' share of 1000 sim-seconds buys 1 generation(s) of 2 × 10 member evaluations (20 evaluations = 9600 sim-seconds, rounded up")),
            "{notes:?}"
        );
        // Shared runs: each coevolution run's two populations follow the three behaviours,
        // dropper first, evolved to the largest budget; array cells count a pair once.
        let j = jobs(&s, &p, Path::new("D")).unwrap();
        assert_eq!(j.len(), 10);
        let pairs: Vec<(bool, Role, u64, usize)> = j[6..]
            .iter()
            .map(|j| {
                (
                    j.spec.coevolved,
                    j.spec.role,
                    j.spec.run,
                    j.setup.ea.generations,
                )
            })
            .collect();
        assert_eq!(
            pairs,
            [
                (true, Role::Dropper, 1, 20),
                (true, Role::Collector, 1, 20),
                (true, Role::Dropper, 2, 20),
                (true, Role::Collector, 2, 20)
            ]
        );
        assert_eq!(j[9].dir, Path::new("D/evolution/coevolved-collector/run-2"));
        assert_eq!(array_cell_count(&s, &p).unwrap(), 8);
        assert_eq!(
            describe_cells(&s, &p).unwrap(),
            "the budget study has 8 array cells, one per evolutionary run: 1-2 generalist, 3-4 dropper, 5-6 collector, 7-8 coevolution"
        );
        let runs = cell_runs(&s, &p, &p, Path::new("D"), 0);
        let (dirs, gens) = runs.coevolved.unwrap();
        assert_eq!(gens, 5);
        assert_eq!(dirs[1][0], Path::new("D/evolution/coevolved-dropper/run-2"));
        // Independent: per cell, numbered as the other runs are, in the cell's folder.
        let mut q = p.clone();
        q.independent = true;
        let j = jobs(&s, &q, Path::new("D")).unwrap();
        assert_eq!(j.len(), 20);
        assert_eq!((j[19].spec.run, j[19].spec.coevolved), (4, true));
        assert_eq!(
            j[19].dir,
            Path::new("D/cells/budget-400/evolution/coevolved-collector/run-2")
        );
        assert_eq!(
            (j[6].setup.ea.generations, j[19].setup.ea.generations),
            (5, 20)
        );
        assert!(describe_cells(&s, &q)
            .unwrap()
            .ends_with("13-14 collector budget 400, 15-16 coevolution budget 400"));
        let m = manifest(&s, &p);
        assert_eq!(
            m.cells[1].coevolution.as_ref().map(|a| a.generations),
            Some(20)
        );
        assert!(manifest(&setup(10), &p).cells[1].coevolution.is_none());
    }

    #[test]
    fn bad_plans_are_refused_with_the_flag_named() {
        let bad = |p: Plan, flag: &str| {
            let e = p.check().unwrap_err().to_string();
            assert!(e.contains(flag), "{e}");
        };
        bad(plan(&[], Unit::Evaluations, 0.5), "--budgets");
        bad(plan(&[5, 3], Unit::Evaluations, 0.5), "--budgets");
        bad(plan(&[0, 3], Unit::Evaluations, 0.5), "--budgets");
        bad(plan(&[5], Unit::Evaluations, 1.0), "--split");
        bad(plan(&[5], Unit::Evaluations, f64::NAN), "--split");
        let mut p = plan(&[5], Unit::Evaluations, 0.5);
        p.runs = 0;
        bad(p, "--runs");
    }

    #[test]
    fn shared_runs_go_to_the_largest_budget_and_independent_cells_use_distinct_runs() {
        let s = setup(10);
        let mut p = plan(&[100, 400], Unit::Evaluations, 0.5);
        let j = jobs(&s, &p, Path::new("D")).unwrap();
        assert_eq!(j.len(), 6);
        assert_eq!(j[0].setup.ea.generations, 40);
        assert_eq!(j[2].setup.ea.generations, 20);
        assert_eq!(j[1].dir, Path::new("D/evolution/generalist/run-2"));
        p.independent = true;
        let j = jobs(&s, &p, Path::new("D")).unwrap();
        assert_eq!(j.len(), 12);
        let runs: Vec<u64> = j
            .iter()
            .filter(|j| j.spec.role == Role::Dropper)
            .map(|j| j.spec.run)
            .collect();
        assert_eq!(runs, [1, 2, 3, 4]);
        assert_eq!(
            j[6].dir,
            Path::new("D/cells/budget-400/evolution/generalist/run-1")
        );
        assert_eq!(j[6].setup.ea.generations, 40);
    }

    #[test]
    fn both_accountings_share_the_runs_evolved_to_what_either_needs() {
        // Defaults: generalist evaluations 240 s, specialist ones 60 s; population 100.
        let s = setup(100);
        let mut p = plan(&[1000, 2000], Unit::Evaluations, 0.5);
        p.both = true;
        let acc = p.accountings(&s);
        assert_eq!(acc.len(), 2);
        assert_eq!(acc[0].unit, Unit::Evaluations);
        assert_eq!(acc[1].unit, Unit::SimSeconds);
        assert_eq!(acc[1].budgets, [240_000, 480_000]);
        assert!(!acc[0].both && !acc[1].both);
        // The generalist gets the same generations in both; each specialist 4× (half of
        // 480 000 s at 60 s an evaluation = 4000 evaluations = 40 generations).
        assert_eq!(generations(&s, &acc[0], 2000), [20, 10, 10]);
        assert_eq!(generations(&s, &acc[1], 480_000), [20, 40, 40]);
        let j = jobs(&s, &p, Path::new("D")).unwrap();
        assert_eq!(j.len(), 6, "no extra runs: the accountings share them");
        let gens: Vec<usize> = j.iter().map(|j| j.setup.ea.generations).collect();
        assert_eq!(gens, [20, 20, 40, 40, 40, 40]);
        // Independent: each cell's runs are evolved to what either accounting needs there,
        // under the evaluations cell; the sim-seconds cells only post-evaluate.
        p.independent = true;
        let j = jobs(&s, &p, Path::new("D")).unwrap();
        assert_eq!(j.len(), 12);
        let first: Vec<(u64, usize)> = j[..6]
            .iter()
            .map(|j| (j.spec.run, j.setup.ea.generations))
            .collect();
        assert_eq!(
            first,
            [(1, 10), (2, 10), (1, 20), (2, 20), (1, 20), (2, 20)]
        );
        assert_eq!(
            j[11].dir,
            Path::new("D/cells/budget-2000/evolution/collector/run-2")
        );
        let acc = p.accountings(&s);
        let runs = cell_runs(&s, &p, &acc[1], Path::new("D"), 1);
        assert_eq!(
            runs.runs[1],
            (
                Role::Dropper,
                vec![
                    PathBuf::from("D/cells/budget-2000/evolution/dropper/run-1"),
                    PathBuf::from("D/cells/budget-2000/evolution/dropper/run-2")
                ],
                40
            )
        );
        assert_eq!(
            acc[1].cells_base(Path::new("D"), true),
            Path::new("D/cells/sim-seconds")
        );
        let m = manifest(&s, &p);
        assert_eq!(m.sim_seconds_cells.len(), 2);
        assert_eq!(m.sim_seconds_cells[1].budget, 480_000);
        // A plan of one accounting keeps its budget.json without the new keys.
        p.both = false;
        let text = String::from_utf8(crate::files::pretty_json(&manifest(&s, &p))).unwrap();
        assert!(
            !text.contains("both") && !text.contains("sim_seconds_cells"),
            "{text}"
        );
        // Both accountings need budgets in evaluations.
        let mut q = plan(&[1000], Unit::SimSeconds, 0.5);
        q.both = true;
        assert!(q.check().unwrap_err().to_string().contains("--unit both"));
    }
}
