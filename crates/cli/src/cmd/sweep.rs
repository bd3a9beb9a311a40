//! `atta sweep`: the `reproduce` protocol for every cell of a grid of `--set KEY=V1,V2,...`
//! overrides, one study folder per cell, plus a table, a summary and a figure over cells.

use std::path::PathBuf;

use anyhow::{bail, Result};
use experiment::overrides::Grid;
use experiment::study::sweep::Plan;

use super::{ArrayArgs, CellMode, ConfigArgs, RunnerArgs, StudyEvaluators};
use crate::{cluster, progress};

/// Run the reproduce study for every combination of configuration values.
#[derive(clap::Args)]
pub struct Args {
    /// A key and its values, as in a configuration file: `--set robot.grasp_reach=0.01,0.02`
    /// (any key `atta config` prints; repeat for a grid over several keys).
    #[arg(long = "set", value_name = "KEY=V1,V2,...", required = true)]
    set: Vec<String>,
    /// Sweep folder (default: results/sweep-<UTC date-time>; never overwritten).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Runs per behaviour in every cell (overrides `study.runs`).
    #[arg(long)]
    runs: Option<usize>,
    #[command(flatten)]
    cfg: ConfigArgs,
    #[command(flatten)]
    runner: RunnerArgs,
    #[command(flatten)]
    array: ArrayArgs,
}

pub fn run(a: Args) -> Result<()> {
    a.runner.check()?;
    let mut base = a.cfg.setup()?;
    if let Some(k) = a.runs {
        if k == 0 {
            bail!("--runs must be at least 1");
        }
        base.config.study.runs = k;
        base = base.config.validate("command line", None)?;
    }
    let grid = Grid::parse(&a.set)?;
    let cells = grid.setups(&base.config)?;
    let mode = a.array.mode(
        cells.len(),
        &format!("the sweep has {} cells", cells.len()),
        a.out.as_deref(),
    )?;
    let setups: Vec<experiment::Setup> = cells.iter().map(|(_, s)| s.clone()).collect();
    let node = cluster::join_cells(a.runner.mpi, &setups, a.runner.threads)?;
    let Some((master, dir)) = a.runner.start(node, a.out, "sweep-", "sweep")? else {
        return Ok(());
    };
    let y_top = base.config.posteval.objects as f64;
    let plan = Plan::new(base, grid, cells, &dir);
    match mode {
        CellMode::All => sweep(
            &plan,
            &dir,
            a.runner.threads,
            a.runner.resume,
            master,
            y_top,
        ),
        CellMode::Some(selected) => run_cells(
            &plan,
            &dir,
            &selected,
            a.runner.threads,
            a.runner.resume,
            master,
        ),
        CellMode::Merge => merge(&plan, &dir, y_top),
    }
}

/// The cells of `selected` only (a job-array task).
fn run_cells(
    plan: &Plan,
    dir: &std::path::Path,
    selected: &[usize],
    threads: usize,
    resume: bool,
    master: Option<cluster::Master>,
) -> Result<()> {
    use experiment::{report, study};
    let start = std::time::Instant::now();
    let bars = progress::StudyBars::new("sweep cells");
    let mut evaluators = StudyEvaluators { threads, master };
    let result = study::sweep::run_cells(
        plan,
        dir,
        selected,
        resume,
        report::reproduce::FILES,
        &mut evaluators,
        &bars,
        &mut |setup, cdir, summary, p| Ok(report::reproduce::write(setup, cdir, summary, p)?),
    );
    bars.finish();
    result?;
    let list: Vec<String> = selected.iter().map(|c| c.to_string()).collect();
    outln!(
        "sweep cell(s) {} of {} done in {:.1} s; in {}; when every cell is done, the same command with --merge instead of --cells/--array-task writes sweep.csv and the summary",
        list.join(","),
        plan.cells.len(),
        start.elapsed().as_secs_f64(),
        dir.display()
    );
    Ok(())
}

/// The tables, summary and figure from the finished cells.
fn merge(plan: &Plan, dir: &std::path::Path, y_top: f64) -> Result<()> {
    use experiment::{report, study};
    let bars = progress::StudyBars::new("sweep merge");
    let result = study::sweep::merge(plan, dir, report::reproduce::FILES, &bars)
        .map_err(report::ReportError::from)
        .and_then(|s| {
            report::sweep::write(dir, &s, y_top, &bars)?;
            Ok(s)
        });
    bars.finish();
    let summary = result?;
    out!(
        "{}",
        report::wrap_long_lines(
            &report::sweep::summary_table(&summary),
            super::SUMMARY_WIDTH
        )
    );
    outln!(
        "sweep of {} cells merged; results in {} (sweep.csv, summary.md, summary.json, figures/, cells/)",
        plan.cells.len(),
        dir.display()
    );
    Ok(())
}

fn sweep(
    plan: &Plan,
    dir: &std::path::Path,
    threads: usize,
    resume: bool,
    master: Option<cluster::Master>,
    y_top: f64,
) -> Result<()> {
    use experiment::{report, study};
    let start = std::time::Instant::now();
    let bars = progress::StudyBars::new("sweep");
    let mut evaluators = StudyEvaluators { threads, master };
    let result = study::sweep::run(
        plan,
        dir,
        resume,
        &mut evaluators,
        &bars,
        &mut |setup, cdir, summary, p| Ok(report::reproduce::write(setup, cdir, summary, p)?),
    )
    .map_err(report::ReportError::from)
    .and_then(|s| {
        report::sweep::write(dir, &s, y_top, &bars)?;
        Ok(s)
    });
    let n = plan.cells.len();
    let what = format!("sweep of {n} cell{}", if n == 1 { "" } else { "s" });
    super::finish_study(
        &bars,
        result,
        report::sweep::summary_table,
        &what,
        start,
        dir,
        "sweep.csv, summary.md, summary.json, figures/, cells/",
    )
}
