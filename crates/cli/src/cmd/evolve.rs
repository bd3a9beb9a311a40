//! `atta evolve`: one evolutionary run into a run folder.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use experiment::run::{Existing, RunSpec};
use sim::Role;

use super::{check_mpi_flag, check_threads, evaluator, Behaviour, ConfigArgs};
use crate::{cluster, progress};

/// Evolve controllers for one behaviour (one run) into a run folder.
#[derive(clap::Args)]
pub struct Args {
    /// Behaviour to evolve (with --resume: the folder's, by default).
    #[arg(long, value_enum, required_unless_present = "resume")]
    behaviour: Option<Behaviour>,
    #[command(flatten)]
    cfg: ConfigArgs,
    /// Run number (1-based); a study's run k is reproduced by `--run k` [default: 1; with
    /// --resume the folder's].
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    run: Option<u64>,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
    /// Continue an interrupted run from its last checkpoint.
    #[arg(long, conflicts_with = "force")]
    resume: bool,
    /// Delete an existing run or study folder and start over (anything else is refused).
    #[arg(long)]
    force: bool,
    /// Distribute evaluations over MPI ranks (needs the `mpi` build feature).
    #[arg(long)]
    mpi: bool,
}

pub fn run(a: Args) -> Result<()> {
    check_mpi_flag(a.mpi)?;
    check_threads(a.threads)?;
    // A resumed run keeps the configuration of its folder (only --generations may grow).
    let setup = if a.resume && a.out.join("manifest.json").is_file() {
        a.cfg.setup_resumed(&a.out.join("config.toml"), true)?
    } else {
        a.cfg.setup()?
    };
    let mut master = match cluster::join(a.mpi, &setup, a.threads)? {
        cluster::Node::Worker => return Ok(()),
        cluster::Node::Master(m) => Some(m),
        cluster::Node::Alone => None,
    };
    // A resumed run's behaviour and run number come from its folder unless given (a given
    // one that differs is refused by the resume's checks, naming both).
    let recorded = if a.resume {
        std::fs::read_to_string(a.out.join("manifest.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<experiment::run::Manifest>(&t).ok())
    } else {
        None
    };
    let role: Role = match (a.behaviour, &recorded) {
        (Some(b), _) => b.into(),
        (None, Some(m)) => m.behaviour,
        (None, None) => bail!(
            "--behaviour: {} has no readable manifest.json to take it from; give --behaviour",
            a.out.display()
        ),
    };
    crate::provenance::folder(&a.out);
    let run = a.run.or(recorded.as_ref().map(|m| m.run)).unwrap_or(1);
    let spec = RunSpec::new(role, run, setup.config.study.seed);
    super::note_new_folder(a.resume, &a.out);
    let existing = if a.resume {
        Existing::Resume
    } else if a.force {
        Existing::Overwrite
    } else {
        Existing::Refuse
    };
    let mut evaluator = evaluator(&setup, &spec, a.threads, master.as_mut())?;
    let mut bar = progress::GenerationBar::new(format!("{role} run {run}"), setup.ea.generations);
    let result = experiment::run::evolve(
        &setup,
        &spec,
        &a.out,
        evaluator.as_mut(),
        existing,
        &mut bar,
    );
    bar.finish();
    let result = result?;
    let last = result.history.last().context("no generation")?;
    outln!(
        "{role} run {run}: {} generations ({} evaluated now), final best fitness {}, mean {:.3}; results in {}",
        result.history.len(),
        result.evaluated_now,
        last.best,
        last.mean,
        a.out.display()
    );
    Ok(())
}
