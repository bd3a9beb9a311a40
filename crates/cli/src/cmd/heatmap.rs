//! `atta heatmap`: occupancy of a study team's robots over all its trials.

use std::path::PathBuf;

use anyhow::Result;

/// Occupancy heatmap of a study team's robots over all its post-evaluation trials.
#[derive(clap::Args)]
pub struct Args {
    /// Study folder.
    #[arg(long)]
    study: PathBuf,
    /// Team in team notation (G1, D1+C2, G1x4, D2x3+C1x5, …; P2, a coevolved pair), built
    /// from the study's final genomes.
    #[arg(long)]
    team: String,
    /// Objects in the source at the start (default: the study's posteval.objects).
    #[arg(long)]
    objects: Option<usize>,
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
    super::team::check_objects(a.objects)?;
    let t = replay::find_team(&experiment::study::genomes(&setup, &a.study)?, &a.team)?;
    let objects = a.objects.unwrap_or(setup.config.posteval.objects);
    super::team::check_fits(&setup, &t, objects)?;
    let trials = replay::write_team_heatmap(&setup, &t, Some(objects), &a.out)?;
    let what = format!("team {}, {trials} post-evaluation trials", t.name);
    outln!(
        "wrote {} and {} ({what})",
        a.out.with_extension("png").display(),
        a.out.with_extension("svg").display()
    );
    Ok(())
}
