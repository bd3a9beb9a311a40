//! `atta budget`: does specialisation pay off when the evaluation budget grows? K runs
//! per behaviour and budget (snapshots of shared runs, or `--independent` fresh runs),
//! the `reproduce` post-evaluation per budget, tests on team means with Holm's
//! correction across budgets, figures.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use experiment::study::budget::{self, Plan, Unit, DEFAULT_BUDGETS};
use experiment::study::budget_answer;
use experiment::study::budget_grid::{self, Grid};
use sim::Role;

use super::{ArrayArgs, CellMode, ConfigArgs, RunnerArgs, StudyEvaluators};
use crate::{cluster, progress};

/// What a budget counts.
#[derive(Clone, Copy, Debug, PartialEq, clap::ValueEnum)]
pub enum UnitArg {
    /// Both accountings from the same runs: budgets in evaluations, and the same budgets
    /// times the generalist's eval_time in simulated robot-seconds.
    Both,
    /// Genome evaluations.
    Evaluations,
    /// Simulated robot-seconds (an evaluation costs its behaviour's eval_time).
    SimSeconds,
}

/// Team performance against evaluation budget: generalists get the whole budget, droppers
/// and collectors F and 1 − F of it.
#[derive(clap::Args)]
// The generations of every run follow from --budgets: the shared flag is refused, so not
// offered.
#[command(mut_arg("generations", |a| a.hide(true)))]
pub struct Args {
    /// Study folder (default: results/budget-<UTC date-time>; never overwritten).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Budgets, comma-separated, increasing (default 1000,2000,5000,10000,20000
    /// evaluations; with --unit sim-seconds those times the generalist's eval_time).
    #[arg(long, value_delimiter = ',')]
    budgets: Option<Vec<u64>>,
    /// Runs per behaviour and budget [default: `study.runs` of --config if it sets it,
    /// else 10].
    #[arg(long)]
    runs: Option<usize>,
    /// What a budget counts; `both` answers in evaluations and in sim-seconds from the
    /// same runs (budgets given in evaluations) [default: both].
    #[arg(long, value_enum)]
    unit: Option<UnitArg>,
    /// The dropper's share F of a budget (the collector gets 1 − F) [default: 0.5].
    /// Several, comma-separated (e.g. 0.3,0.5,0.7): a complete study per share in
    /// `split-F/` and a summary comparing their answers.
    #[arg(long, value_delimiter = ',')]
    split: Option<Vec<f64>>,
    /// Master seeds, comma-separated (e.g. 1,2,3): a complete study per seed in `seed-S/`
    /// (with several --split values, `split-F/seed-S/`) and a summary of the spread of the
    /// answer between seeds. Instead of --seed.
    #[arg(long, value_delimiter = ',', conflicts_with = "seed")]
    seeds: Option<Vec<u64>>,
    /// Fresh runs for every budget instead of snapshots of runs shared by all budgets.
    #[arg(long)]
    independent: bool,
    /// Candidates per role of the best pair: the top K dropper and top K collector runs by
    /// single-robot selection fitness are re-evaluated as K² pairs on `posteval.trials`
    /// selection trials of their own, and the pair with the best mean is the best pair;
    /// 1: the best single-robot dropper with the best single-robot collector [default: 3].
    #[arg(long)]
    candidates: Option<usize>,
    /// Equivalence margin of the TOST that decides whether specialists catch up, in
    /// objects in the nest (team mean over its trials). Not part of the study's plan: a
    /// resumed study may be answered with another margin [default: 0.5].
    #[arg(long)]
    margin: Option<f64>,
    #[command(flatten)]
    cfg: ConfigArgs,
    #[command(flatten)]
    runner: RunnerArgs,
    #[command(flatten)]
    array: ArrayArgs,
}

pub fn run(a: Args) -> Result<()> {
    use experiment::report;
    if a.cfg.generations.is_some() {
        bail!("--generations: `atta budget` derives the generations of every run from --budgets");
    }
    // Several seeds or splits (or a resumed grid folder): a grid of sub-studies.
    let folder_grid = match a
        .out
        .as_deref()
        .filter(|_| a.runner.resume || a.array.merge)
    {
        Some(d) => budget_grid::read(d)?,
        None => None,
    };
    let grid = Grid {
        seeds: a
            .seeds
            .clone()
            .or_else(|| folder_grid.as_ref().map(|g| g.seeds.clone()))
            .unwrap_or_default(),
        splits: a
            .split
            .clone()
            .or_else(|| folder_grid.as_ref().map(|g| g.splits.clone()))
            .unwrap_or_else(|| vec![0.5]),
    };
    if grid.is_grid() || folder_grid.is_some() {
        // Said before anything else about these flags (also in a build without MPI).
        if a.array.cells.is_some() || a.array.array_task || a.array.merge || a.runner.mpi {
            bail!(
                "--seeds/--split with several values run their sub-studies one after another in this process: not with --cells, --array-task, --merge or --mpi (run each sub-study on its own with --seed and --split instead)"
            );
        }
        a.runner.check()?;
        return run_grid(a, grid);
    }
    a.runner.check()?;
    let split = grid.splits.first().copied();
    let split = a.split.as_ref().and(split);
    let unit = a.unit.map(|u| match u {
        UnitArg::Evaluations | UnitArg::Both => Unit::Evaluations,
        UnitArg::SimSeconds => Unit::SimSeconds,
    });
    let both = a.unit.map(|u| u == UnitArg::Both);
    let resumed = a
        .out
        .as_ref()
        .filter(|d| (a.runner.resume || a.array.merge) && d.join("budget.json").is_file());
    let (setup, plan) = match resumed {
        // A resumed (or merged) study keeps the configuration and the plan of its folder.
        Some(d) => {
            let setup = a.cfg.setup_resumed(&d.join("config.toml"), false)?;
            let plan = resumed_plan(
                d,
                &a.budgets,
                a.runs,
                (unit, both),
                split,
                a.independent,
                a.candidates,
            )?;
            (setup, plan)
        }
        None => {
            let setup = a.cfg.setup()?;
            let plan = new_plan(&a, &setup, unit, both, split.unwrap_or(0.5));
            (setup, plan)
        }
    };
    check_plan(&setup, &plan)?;
    let margin = margin_of(&a)?;
    let cells = budget::array_cell_count(&setup, &plan)?;
    let mode = a.array.mode(
        cells,
        &budget::describe_cells(&setup, &plan)?,
        a.out.as_deref(),
    )?;
    let node = cluster::join(a.runner.mpi, &setup, a.runner.threads)?;
    let Some((master, dir)) = a.runner.start(node, a.out, "budget-", "study")? else {
        return Ok(());
    };
    for p in plan.accountings(&setup) {
        for note in budget::rounding_notes(&setup, &p) {
            let line = format!("note: {note}");
            outln!(
                "{}",
                report::wrap_long_lines(&line, super::SUMMARY_WIDTH).trim_end()
            );
        }
    }
    let start = std::time::Instant::now();
    let bars = progress::StudyBars::new("budget");
    let mut evaluators = StudyEvaluators {
        threads: a.runner.threads,
        master,
    };
    let resume = a.runner.resume;
    if let CellMode::Some(selected) = &mode {
        let result = budget::run_cells(
            &setup,
            &plan,
            &dir,
            selected,
            resume,
            &mut evaluators,
            &bars,
        );
        bars.finish();
        result?;
        let list: Vec<String> = selected.iter().map(|c| c.to_string()).collect();
        outln!(
            "budget run(s) {} of {cells} done in {:.1} s; in {}; when every run is done, the same command with --merge instead of --cells/--array-task post-evaluates every budget and writes the results",
            list.join(","),
            start.elapsed().as_secs_f64(),
            dir.display()
        );
        return Ok(());
    }
    let result = match mode {
        CellMode::Merge => budget::merge(&setup, &plan, margin, &dir, &bars),
        _ => budget::run(&setup, &plan, margin, &dir, resume, &mut evaluators, &bars),
    }
    .map_err(report::ReportError::from)
    .and_then(|r| {
        report::budget::write(&setup, &dir, &r, &bars)?;
        Ok(r)
    });
    let what = format!("budget study of {} budgets", plan.budgets.len());
    super::finish_study(
        &bars,
        result,
        report::budget::summary_table,
        &what,
        start,
        &dir,
        "budget.csv, summary.md, summary.json, cells/, figures/",
    )
}

/// Checks a plan, and that no budget buys more generations than a run may have (the
/// budget's fault).
fn check_plan(setup: &experiment::Setup, plan: &Plan) -> Result<()> {
    plan.check()?;
    let (_, max_gens) = experiment::config::limits::GENERATIONS;
    for p in plan.accountings(setup) {
        for &b in &p.budgets {
            if let Some(a) = budget::allocate(setup, &p, b)
                .iter()
                .find(|a| a.generations > max_gens)
            {
                bail!(
                    "--budgets: budget {b} {} buys the {} {} generations (population {}); a run may have at most {max_gens}: give smaller budgets",
                    p.unit.name(),
                    a.behaviour,
                    a.generations,
                    setup.ea.population
                );
            }
            if let Some(a) =
                budget::allocate_coevolution(setup, &p, b).filter(|a| a.generations > max_gens)
            {
                bail!(
                    "--budgets: budget {b} {} buys the coevolution runs {} generations (population {}); a run may have at most {max_gens}: give smaller budgets",
                    p.unit.name(),
                    a.generations,
                    setup.ea.population
                );
            }
        }
    }
    Ok(())
}

/// --runs, else `study.runs` when the --config file sets it, else 10.
fn runs_of(a: &Args, setup: &experiment::Setup) -> usize {
    a.runs.unwrap_or_else(|| {
        let sets_runs = a.cfg.config.as_ref().is_some_and(|p| {
            std::fs::read_to_string(p)
                .is_ok_and(|text| experiment::config::locate_key(&text, "study.runs").is_some())
        });
        if sets_runs {
            setup.config.study.runs
        } else {
            10
        }
    })
}

fn margin_of(a: &Args) -> Result<f64> {
    let margin = a.margin.unwrap_or(budget_answer::DEFAULT_MARGIN);
    if !(margin.is_finite() && margin > 0.0) {
        bail!("--margin must be a positive number of objects, got {margin}");
    }
    Ok(margin)
}

/// The plan of a new budget study from the flags: the default budgets (in the unit's
/// cost of a generalist evaluation) unless `--budgets`, both accountings unless `--unit`.
fn new_plan(
    a: &Args,
    setup: &experiment::Setup,
    unit: Option<Unit>,
    both: Option<bool>,
    split: f64,
) -> Plan {
    let unit = unit.unwrap_or(Unit::Evaluations);
    let budgets = a.budgets.clone().unwrap_or_else(|| {
        let scale = unit.cost(setup, Role::Generalist);
        DEFAULT_BUDGETS
            .iter()
            .map(|&b| (b as f64 * scale).round() as u64)
            .collect()
    });
    Plan {
        budgets,
        unit,
        split,
        runs: runs_of(a, setup),
        independent: a.independent,
        both: both.unwrap_or(true),
        candidates: a.candidates.unwrap_or(budget::DEFAULT_CANDIDATES),
    }
}

/// `atta budget` with several seeds or splits: every sub-study of the grid in turn into
/// its folder (each resumable, with its own progress bars and report), then the grid's
/// summary.
fn run_grid(a: Args, grid: Grid) -> Result<()> {
    use experiment::report;
    grid.check()?;
    let margin = margin_of(&a)?;
    let unit = a.unit.map(|u| match u {
        UnitArg::Evaluations | UnitArg::Both => Unit::Evaluations,
        UnitArg::SimSeconds => Unit::SimSeconds,
    });
    let both = a.unit.map(|u| u == UnitArg::Both);
    let resume = a.runner.resume;
    let chosen = a.out.is_none();
    let dir = match a.out.clone() {
        Some(d) => d,
        None if resume => bail!("--resume needs --out DIR (the study folder to continue)"),
        None => PathBuf::from("results").join(format!(
            "budget-{}",
            crate::provenance::stamp(std::time::SystemTime::now())
        )),
    };
    if chosen {
        crate::interrupt::use_out(&dir);
    }
    // Every sub-study's configuration and plan is checked before anything is written.
    budget_grid::check_folder(&grid, &dir, resume)?;
    let cells = grid.cells();
    let mut studies = Vec::new();
    for cell in &cells {
        let sub = dir.join(&cell.folder);
        let (setup, plan) = if resume && sub.join("budget.json").is_file() {
            let setup = a.cfg.setup_resumed(&sub.join("config.toml"), false)?;
            let plan = resumed_plan(
                &sub,
                &a.budgets,
                a.runs,
                (unit, both),
                Some(cell.split),
                a.independent,
                a.candidates,
            )?;
            (setup, plan)
        } else {
            // The sub-study's master seed as `--seed` would give it.
            let setup = ConfigArgs {
                seed: cell.seed.or(a.cfg.seed),
                ..a.cfg.clone()
            }
            .setup()?;
            let plan = new_plan(&a, &setup, unit, both, cell.split);
            (setup, plan)
        };
        check_plan(&setup, &plan)?;
        studies.push((sub, setup, plan));
    }
    super::note_new_folder(resume, &dir);
    budget_grid::prepare(&grid, &dir, resume)?;
    super::global_threads(a.runner.threads)?;
    let start = std::time::Instant::now();
    let mut results = Vec::new();
    for (i, (cell, (sub, setup, plan))) in cells.iter().zip(studies).enumerate() {
        for p in plan.accountings(&setup) {
            for note in budget::rounding_notes(&setup, &p) {
                let line = format!("note: {}: {note}", cell.folder.display());
                outln!(
                    "{}",
                    report::wrap_long_lines(&line, super::SUMMARY_WIDTH).trim_end()
                );
            }
        }
        crate::provenance::folder(&sub);
        let bars = progress::StudyBars::new(&format!(
            "budget {} ({} of {})",
            cell.folder.display(),
            i + 1,
            cells.len()
        ));
        let mut evaluators = StudyEvaluators {
            threads: a.runner.threads,
            master: None,
        };
        let result = budget::run(&setup, &plan, margin, &sub, resume, &mut evaluators, &bars)
            .map_err(report::ReportError::from)
            .and_then(|r| {
                report::budget::write(&setup, &sub, &r, &bars)?;
                Ok(r)
            });
        bars.finish();
        let r = result?;
        outln!(
            "{}: {} (results in {})",
            cell.folder.display(),
            report::budget::conclusion_text(&r),
            sub.display()
        );
        results.push(r);
    }
    let summary = budget_grid::summarise(&grid, margin, &results);
    report::budget_grid::write(&dir, &summary)?;
    crate::provenance::folder(&dir);
    out!(
        "{}",
        report::wrap_long_lines(
            &report::budget_grid::markdown(&summary),
            super::SUMMARY_WIDTH
        )
    );
    outln!(
        "budget grid of {} studies done in {:.1} s; results in {} (grid.json, summary.md, summary.json, and a complete budget study in each of {})",
        cells.len(),
        start.elapsed().as_secs_f64(),
        dir.display(),
        cells
            .iter()
            .map(|c| c.folder.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}

/// The plan of the budget study in `dir` (its `budget.json`); a flag given that
/// contradicts it is an error naming the flag and both values.
fn resumed_plan(
    dir: &Path,
    budgets: &Option<Vec<u64>>,
    runs: Option<usize>,
    (unit, both): (Option<Unit>, Option<bool>),
    split: Option<f64>,
    independent: bool,
    candidates: Option<usize>,
) -> Result<Plan> {
    let path = dir.join("budget.json");
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("cannot read {}", path.display()))?;
    let manifest: budget::BudgetManifest =
        serde_json::from_str(&text).with_context(|| format!("cannot read {}", path.display()))?;
    let plan = manifest.plan;
    let list = |b: &[u64]| b.iter().map(u64::to_string).collect::<Vec<_>>().join(",");
    let mut conflicts = Vec::new();
    if let Some(b) = budgets.as_ref().filter(|b| **b != plan.budgets) {
        conflicts.push(format!(
            "--budgets {} but the folder has budgets {}",
            list(b),
            list(&plan.budgets)
        ));
    }
    if let Some(k) = runs.filter(|&k| k != plan.runs) {
        conflicts.push(format!("--runs {k} but the folder has runs {}", plan.runs));
    }
    let name = |u: Unit, both: bool| if both { "both" } else { u.name() };
    if let Some(u) = unit.filter(|&u| u != plan.unit || both != Some(plan.both)) {
        conflicts.push(format!(
            "--unit {} but the folder has unit {}",
            name(u, both == Some(true)),
            name(plan.unit, plan.both)
        ));
    }
    if let Some(f) = split.filter(|&f| f != plan.split) {
        conflicts.push(format!(
            "--split {f} but the folder has split {}",
            plan.split
        ));
    }
    if let Some(k) = candidates.filter(|&k| k != plan.candidates) {
        conflicts.push(format!(
            "--candidates {k} but the folder has candidates {}",
            plan.candidates
        ));
    }
    if independent && !plan.independent {
        conflicts.push("--independent but the folder's cells share runs".into());
    }
    if !conflicts.is_empty() {
        bail!(
            "a resumed folder keeps its configuration ({}); these contradict it: {}",
            path.display(),
            conflicts.join("; ")
        );
    }
    Ok(plan)
}
