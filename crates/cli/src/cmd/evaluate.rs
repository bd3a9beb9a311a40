//! `atta evaluate`: score a genome file in its behaviour's single-robot setup. The
//! behaviour defaults to the one the genome's header names, the configuration to the run
//! folder's for a genome in `<run>/best/` (as for `atta replay --genome`).

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use experiment::replay::GenomeHeader;
use sim::Role;

use super::{load_genome, Behaviour, EvalConfigArgs};

/// Evaluate a genome file in its behaviour's single-robot setup over fresh trials.
#[derive(clap::Args)]
pub struct Args {
    /// Genome file (text, one weight per line; see docs/formats.md).
    #[arg(long)]
    genome: PathBuf,
    /// Behaviour whose setup to use (default: the one the genome file's header names).
    #[arg(long, value_enum)]
    behaviour: Option<Behaviour>,
    /// Number of trials (default: `posteval.selection_trials`).
    #[arg(long)]
    trials: Option<usize>,
    #[command(flatten)]
    cfg: EvalConfigArgs,
}

pub fn run(a: Args) -> Result<()> {
    // A genome inside a run folder is evaluated with that run's configuration.
    let mut cfg = a.cfg.clone();
    if cfg.config.is_none() {
        if let Some(c) = super::replay::run_config_of(&a.genome) {
            eprintln!("using the run's configuration {}", c.display());
            cfg.config = Some(c);
        }
    }
    let mut setup = cfg.setup()?;
    if let Some(t) = a.trials {
        let (lo, hi) = experiment::config::limits::TRIALS;
        if !(lo..=hi).contains(&t) {
            bail!("--trials {t}: must be in {lo}..={hi}");
        }
        setup.config.posteval.selection_trials = t;
    }
    let text = std::fs::read_to_string(&a.genome)
        .with_context(|| format!("cannot read genome file {}", a.genome.display()))?;
    let header = GenomeHeader::parse(&text);
    let g = load_genome(&a.genome, &setup)?;
    let role: Role = match (a.behaviour.map(Role::from), header.as_ref().map(|h| h.role)) {
        (Some(b), Some(h)) => {
            if b != h {
                eprintln!(
                    "warning: {} was evolved as a {h} (its header says so); evaluating it as a {b}",
                    a.genome.display()
                );
            }
            b
        }
        (Some(b), None) => b,
        (None, Some(h)) => h,
        (None, None) => bail!(
            "--genome {}: the file has no atta header naming its behaviour; give --behaviour",
            a.genome.display()
        ),
    };
    let scores =
        experiment::post_eval::selection_scores(&setup, role, &[g], setup.config.study.seed);
    let scores = &scores[0];
    outln!("trial,fitness");
    for (t, f) in scores.iter().enumerate() {
        outln!("{t},{f}");
    }
    let mean = scores.iter().sum::<f64>() / scores.len() as f64;
    outln!("# {role} mean fitness over {} trials: {mean}", scores.len());
    Ok(())
}
