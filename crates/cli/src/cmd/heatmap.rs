//! `atta heatmap`: occupancy of a study team's robots over all its trials.

use std::path::PathBuf;

use anyhow::Result;

/// Occupancy heatmap of a study team's robots over all its post-evaluation trials.
#[derive(clap::Args)]
pub struct Args {
    /// Study folder.
    #[arg(long)]
    study: PathBuf,
    /// Team name (G1, D1+C2, …).
    #[arg(long)]
    team: String,
    /// Output figure, H.png or H.svg: both are written, next to each other.
    #[arg(long)]
    out: PathBuf,
    /// Overwrite an existing output file.
    #[arg(long)]
    force: bool,
}

pub fn run(a: Args) -> Result<()> {
    use experiment::replay;
    super::replay::require_extension("--out", &a.out, &["png", "svg"])?;
    super::check_output_file(&a.out.with_extension("png"), "--out", a.force)?;
    super::check_output_file(&a.out.with_extension("svg"), "--out", a.force)?;
    let setup = experiment::study::load(&a.study)?;
    let t = replay::find_team(experiment::study::teams(&setup, &a.study)?, &a.team)?;
    let trials = replay::write_team_heatmap(&setup, &t, &a.out)?;
    let what = format!("team {}, {trials} post-evaluation trials", a.team);
    println!(
        "wrote {} and {} ({what})",
        a.out.with_extension("png").display(),
        a.out.with_extension("svg").display()
    );
    Ok(())
}
