//! `atta budget`: does specialisation pay off when the evaluation budget grows? K runs
//! per behaviour and budget (snapshots of shared runs, or `--independent` fresh runs),
//! the `reproduce` post-evaluation per budget, tests on team means with Holm's
//! correction across budgets, figures.

use std::path::PathBuf;

use anyhow::{bail, Result};
use experiment::study::budget::{self, Plan, Unit, DEFAULT_BUDGETS};
use sim::Role;

use super::{global_threads, ArrayArgs, CellMode, ConfigArgs, RunnerArgs, StudyEvaluators};
use crate::{cluster, progress};

/// What a budget counts.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum UnitArg {
    /// Genome evaluations.
    Evaluations,
    /// Simulated robot-seconds (an evaluation costs its behaviour's eval_time).
    SimSeconds,
}

/// Team performance against evaluation budget: generalists get the whole budget, droppers
/// and collectors F and 1 − F of it.
#[derive(clap::Args)]
pub struct Args {
    /// Study folder (default: results/budget-<UTC date-time>; never overwritten).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Budgets, comma-separated, increasing (default 1000,2000,5000,10000,20000
    /// evaluations; with --unit sim-seconds those times the generalist's eval_time).
    #[arg(long, value_delimiter = ',')]
    budgets: Option<Vec<u64>>,
    /// Runs per behaviour and budget.
    #[arg(long, default_value_t = 10)]
    runs: usize,
    /// What a budget counts.
    #[arg(long, value_enum, default_value = "evaluations")]
    unit: UnitArg,
    /// The dropper's share F of a budget (the collector gets 1 − F).
    #[arg(long, default_value_t = 0.5)]
    split: f64,
    /// Fresh runs for every budget instead of snapshots of runs shared by all budgets.
    #[arg(long)]
    independent: bool,
    #[command(flatten)]
    cfg: ConfigArgs,
    #[command(flatten)]
    runner: RunnerArgs,
    #[command(flatten)]
    array: ArrayArgs,
}

pub fn run(a: Args) -> Result<()> {
    use experiment::report;
    a.runner.check()?;
    if a.cfg.generations.is_some() {
        bail!("--generations: `atta budget` derives the generations of every run from --budgets");
    }
    let setup = a.cfg.setup()?;
    let unit = match a.unit {
        UnitArg::Evaluations => Unit::Evaluations,
        UnitArg::SimSeconds => Unit::SimSeconds,
    };
    let budgets = a.budgets.unwrap_or_else(|| {
        let scale = unit.cost(&setup, Role::Generalist);
        DEFAULT_BUDGETS
            .iter()
            .map(|&b| (b as f64 * scale).round() as u64)
            .collect()
    });
    let plan = Plan {
        budgets,
        unit,
        split: a.split,
        runs: a.runs,
        independent: a.independent,
    };
    plan.check()?;
    let cells = budget::jobs(&setup, &plan, std::path::Path::new(""))?.len();
    let mode = a.array.mode(
        cells,
        &budget::describe_cells(&setup, &plan)?,
        a.out.as_deref(),
    )?;
    let master = match cluster::join(a.runner.mpi, &setup, a.runner.threads)? {
        cluster::Node::Worker => return Ok(()),
        cluster::Node::Master(m) => Some(m),
        cluster::Node::Alone => None,
    };
    let dir = match a.out {
        Some(d) => d,
        None if a.runner.resume => bail!("--resume needs --out DIR (the study folder to continue)"),
        None => PathBuf::from("results").join(format!("budget-{}", super::reproduce::utc_stamp())),
    };
    global_threads(a.runner.threads)?;
    for note in budget::rounding_notes(&setup, &plan) {
        println!("note: {note}");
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
        println!(
            "budget run(s) {} of {cells} done in {:.1} s; in {}; when every run is done, the same command with --merge instead of --cells/--array-task post-evaluates every budget and writes the results",
            list.join(","),
            start.elapsed().as_secs_f64(),
            dir.display()
        );
        return Ok(());
    }
    let result = match mode {
        CellMode::Merge => budget::merge(&setup, &plan, &dir, &bars),
        _ => budget::run(&setup, &plan, &dir, resume, &mut evaluators, &bars),
    }
    .and_then(|r| {
        report::budget::write(&setup, &dir, &r, &bars)?;
        Ok(r)
    });
    bars.finish();
    let r = result?;
    print!("{}", report::budget::summary_table(&r));
    println!(
        "budget study of {} budgets done in {:.1} s; results in {} (budget.csv, summary.md, summary.json, cells/, figures/)",
        plan.budgets.len(),
        start.elapsed().as_secs_f64(),
        dir.display()
    );
    Ok(())
}
