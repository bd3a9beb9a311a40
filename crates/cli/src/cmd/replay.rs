//! `atta replay`: re-simulate an evaluation or a post-evaluation trial as an HTML player.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use sim::Role;

use super::{check_output_file, load_genome, Behaviour, ConfigArgs};

/// Re-simulate an evaluation or a post-evaluation trial and write a self-contained HTML
/// player (plus the trajectory as CSV next to it).
#[derive(clap::Args)]
#[command(group(clap::ArgGroup::new("source").required(true).args(["genome", "study"])))]
pub struct Args {
    /// Genome file: replay one single-robot evaluation in its behaviour's setup.
    #[arg(long, requires = "behaviour")]
    genome: Option<PathBuf>,
    /// Behaviour whose setup to use (with --genome).
    #[arg(long, value_enum)]
    behaviour: Option<Behaviour>,
    /// Run number of the evaluation to replay (with --genome).
    #[arg(long, default_value_t = 1)]
    run: u64,
    /// Generation of the evaluation to replay (with --genome).
    #[arg(long, default_value_t = 0)]
    generation: u64,
    /// Individual index of the evaluation to replay (with --genome).
    #[arg(long, default_value_t = 0)]
    individual: u64,
    #[command(flatten)]
    cfg: ConfigArgs,
    /// Study folder: replay a post-evaluation trial exactly as it was scored.
    #[arg(long, requires_all = ["team", "trial"], conflicts_with_all = ["genome", "config"])]
    study: Option<PathBuf>,
    /// Team name in the study (G1, D1+C2, …).
    #[arg(long)]
    team: Option<String>,
    /// Trial index (0-based).
    #[arg(long)]
    trial: Option<usize>,
    /// Output page (HTML); the trajectory CSV goes next to it with `.csv`.
    #[arg(long)]
    out: PathBuf,
    /// Also write an occupancy heatmap of the robots (PNG).
    #[arg(long)]
    heatmap: Option<PathBuf>,
    /// Overwrite existing output files.
    #[arg(long)]
    force: bool,
}

pub fn run(a: Args) -> Result<()> {
    use experiment::replay;
    check_output_file(&a.out, "--out", a.force)?;
    check_output_file(
        &a.out.with_extension("csv"),
        "--out (its trajectory CSV)",
        a.force,
    )?;
    if let Some(h) = &a.heatmap {
        check_output_file(h, "--heatmap", a.force)?;
    }
    let rec = match (a.genome, a.study) {
        (Some(path), None) => {
            let setup = a.cfg.setup()?;
            let g = load_genome(&path, &setup)?;
            let role: Role = a.behaviour.context("--genome needs --behaviour")?.into();
            let key = evo::EvalKey {
                run: a.run,
                generation: a.generation,
                individual: a.individual,
                trial: 0,
            };
            replay::record_evaluation(&setup, role, &g, setup.config.study.seed, key)?
        }
        (None, Some(dir)) => {
            let setup = experiment::study::load(&dir)?;
            let name = a.team.context("--study needs --team")?;
            let trial = a.trial.context("--study needs --trial")?;
            replay::check_trial(&setup, trial)?;
            let t = replay::find_team(experiment::study::teams(&setup, &dir)?, &name)?;
            replay::record_team_trial(&setup, &t, trial)?
        }
        _ => bail!("give either --genome (with --behaviour) or --study (with --team and --trial)"),
    };
    let csv = replay::write(&rec, &a.out)?;
    if let Some(h) = &a.heatmap {
        replay::write_heatmap(std::slice::from_ref(&rec), h, "this trial")?;
    }
    println!(
        "{}: score {}; wrote {} ({} frames) and {}{}",
        rec.title,
        rec.score,
        a.out.display(),
        rec.frames.len(),
        csv.display(),
        a.heatmap
            .map(|h| format!(" and {}", h.display()))
            .unwrap_or_default()
    );
    Ok(())
}
