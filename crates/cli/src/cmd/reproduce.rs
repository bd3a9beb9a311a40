//! `atta reproduce`: the whole study (evolve every behaviour K times, post-evaluate teams,
//! summary and figures).

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use experiment::Setup;

use super::{validate_blaming_flags, ConfigArgs, RunnerArgs, StudyEvaluators};
use crate::{cluster, progress};

/// Run the whole study: evolve every behaviour K times, post-evaluate teams, write
/// summary tables and figures.
#[derive(clap::Args)]
pub struct Args {
    /// Study folder (default: results/<UTC date-time>; never overwritten).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Runs per behaviour (overrides `study.runs`).
    #[arg(long)]
    runs: Option<usize>,
    #[command(flatten)]
    cfg: ConfigArgs,
    #[command(flatten)]
    runner: RunnerArgs,
}

pub fn run(a: Args) -> Result<()> {
    a.runner.check()?;
    let resumed = a
        .out
        .as_ref()
        .filter(|d| a.runner.resume && d.join("study.json").is_file());
    let setup = match resumed {
        // A resumed study keeps the configuration of its folder.
        Some(d) => {
            let setup = a.cfg.setup_resumed(&d.join("config.toml"), false)?;
            if let Some(k) = a.runs.filter(|&k| k != setup.config.study.runs) {
                bail!(
                    "a resumed folder keeps its configuration ({}); these contradict it: --runs {k} but the folder has study.runs = {}",
                    d.join("config.toml").display(),
                    setup.config.study.runs
                );
            }
            setup
        }
        None => {
            let mut setup = a.cfg.setup()?;
            if let Some(k) = a.runs {
                let mut cfg = setup.config.clone();
                cfg.study.runs = k;
                setup = validate_blaming_flags(
                    &cfg,
                    "command line",
                    None,
                    &[("study.runs", "--runs", k.to_string())],
                )?;
            }
            setup
        }
    };
    let node = cluster::join(a.runner.mpi, &setup, a.runner.threads)?;
    let Some((master, dir)) = a.runner.start(node, a.out, "", "study")? else {
        return Ok(());
    };
    reproduce(&setup, &dir, a.runner.threads, a.runner.resume, master)
}

/// The whole study into `dir` (with `--mpi`, `master` lends the other ranks).
fn reproduce(
    setup: &Setup,
    dir: &Path,
    threads: usize,
    resume: bool,
    master: Option<cluster::Master>,
) -> Result<()> {
    use experiment::{report, study};
    let start = std::time::Instant::now();
    let bars = progress::StudyBars::new("study");
    let mut evaluators = StudyEvaluators { threads, master };
    let result = study::reproduce::run(setup, dir, resume, &mut evaluators, &bars)
        .map_err(report::ReportError::from)
        .and_then(|summary| {
            report::reproduce::write(setup, dir, &summary, &bars)?;
            Ok(summary)
        });
    let what = format!("study of {} runs", study::reproduce::runs(setup).len());
    super::finish_study(
        &bars,
        result,
        report::reproduce::summary_table,
        &what,
        start,
        dir,
        "summary.md, summary.json, posteval/, figures/",
    )
}
