//! `atta team-size`: score per robot against team size over a finished study's genomes
//! (the generalist team `GixN` and the in-order specialist team `Dix(N/2)+Cix(N/2)` of
//! every run, in the study's arena and/or an arena widened with the team), resumable,
//! with a table and a figure (`experiment::study::team_size`, `report::team_size`).

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::ValueEnum;
use experiment::study::team_size::{self as design, Arena, Manifest, Plan};

use super::global_threads;

/// Which arenas to score the teams in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ArenaArg {
    /// The study's arena and objects (density grows with the team).
    Fixed,
    /// The arena N/2 times as wide with N/2 times the objects (constant density).
    Density,
    /// Both, fixed first.
    Both,
}

impl ArenaArg {
    fn arenas(self) -> Vec<Arena> {
        match self {
            ArenaArg::Fixed => vec![Arena::Fixed],
            ArenaArg::Density => vec![Arena::Density],
            ArenaArg::Both => vec![Arena::Fixed, Arena::Density],
        }
    }
}

/// Score per robot against team size over a study's genomes.
#[derive(clap::Args)]
pub struct Args {
    /// Study folder (its configuration, seed and final genomes are used).
    #[arg(long)]
    study: PathBuf,
    /// Team sizes, even (N/2 droppers and N/2 collectors in the specialist teams)
    /// [default: 2,4,8,16,32; on --resume the folder's].
    #[arg(long, value_delimiter = ',', value_name = "N,N,...")]
    sizes: Option<Vec<usize>>,
    /// Arenas [default: both; on --resume the folder's].
    #[arg(long, value_enum)]
    arena: Option<ArenaArg>,
    /// Trials per team [default: the study's posteval.trials; on --resume the folder's];
    /// trial k starts as the study's post-evaluation trial k.
    #[arg(long)]
    trials: Option<usize>,
    /// Output folder (never overwritten without --resume or --force).
    #[arg(long)]
    out: PathBuf,
    /// Continue an interrupted team-size study in --out (only missing cells are scored).
    #[arg(long, conflicts_with = "force")]
    resume: bool,
    /// Replace an existing team-size folder --out (only such a folder is deleted).
    #[arg(long)]
    force: bool,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
}

/// The default team sizes.
const SIZES: [usize; 5] = [2, 4, 8, 16, 32];

pub fn run(a: Args) -> Result<()> {
    use experiment::{report, study};
    global_threads(a.threads)?;
    let start = std::time::Instant::now();
    crate::provenance::folder(&a.out);
    // On resume, flags not given take the folder's values (given ones must agree).
    let found = if a.resume {
        Manifest::read(&a.out)?
    } else {
        None
    };
    let sizes = match (&a.sizes, &found) {
        (Some(s), _) => s.clone(),
        (None, Some(m)) => m.sizes.clone(),
        (None, None) => SIZES.to_vec(),
    };
    let arenas = match (a.arena, &found) {
        (Some(x), _) => x.arenas(),
        (None, Some(m)) => m.arenas.clone(),
        (None, None) => ArenaArg::Both.arenas(),
    };
    let setup = study::load(&a.study)?;
    let genomes = study::genomes(&setup, &a.study)?;
    let trials = match (a.trials, &found) {
        (Some(t), _) => t,
        (None, Some(m)) => m.trials,
        (None, None) => setup.config.posteval.trials,
    };
    let plan = Plan::new(&setup, &a.study, &genomes, &sizes, &arenas, trials)?;
    if a.force {
        experiment::files::replace_folder(&a.out, design::is_team_size_folder)?;
    } else if !a.resume && a.out.exists() && !a.out.is_dir() {
        bail!("--out {}: is a file; give a folder", a.out.display());
    }
    super::note_new_folder(a.resume, &a.out);
    let bars = crate::progress::StudyBars::new("team-size");
    let result = design::run(&plan, &a.out, a.resume, &bars)
        .map_err(report::ReportError::from)
        .and_then(|r| {
            report::team_size::write(&a.out, &r, &bars)?;
            Ok(r)
        });
    let what = format!(
        "team-size study of {} sizes in {} arena(s)",
        plan.manifest.sizes.len(),
        plan.manifest.arenas.len()
    );
    super::finish_study(
        &bars,
        result,
        report::team_size::summary_table,
        &what,
        start,
        &a.out,
        report::team_size::FILES,
    )
}
