//! `atta evaluate`: score a genome file in its behaviour's single-robot setup.

use std::path::PathBuf;

use anyhow::{bail, Result};
use sim::Role;

use super::{load_genome, Behaviour, ConfigArgs};

/// Evaluate a genome file in its behaviour's single-robot setup over fresh trials.
#[derive(clap::Args)]
pub struct Args {
    /// Genome file (text, one weight per line; see docs/formats.md).
    #[arg(long)]
    genome: PathBuf,
    /// Behaviour whose setup to use.
    #[arg(long, value_enum)]
    behaviour: Behaviour,
    /// Number of trials (default: `posteval.selection_trials`).
    #[arg(long)]
    trials: Option<usize>,
    #[command(flatten)]
    cfg: ConfigArgs,
}

pub fn run(a: Args) -> Result<()> {
    let mut setup = a.cfg.setup()?;
    if let Some(t) = a.trials {
        if t == 0 {
            bail!("--trials must be at least 1");
        }
        setup.config.posteval.selection_trials = t;
    }
    let g = load_genome(&a.genome, &setup)?;
    let role: Role = a.behaviour.into();
    let scores =
        experiment::post_eval::selection_scores(&setup, role, &[g], setup.config.study.seed);
    let scores = &scores[0];
    println!("trial,fitness");
    for (t, f) in scores.iter().enumerate() {
        println!("{t},{f}");
    }
    let mean = scores.iter().sum::<f64>() / scores.len() as f64;
    println!("# {role} mean fitness over {} trials: {mean}", scores.len());
    Ok(())
}
